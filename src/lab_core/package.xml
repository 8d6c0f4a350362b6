<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lab_core</name>
  <version>0.1.0</version>
  <description>What crosses AmphiBot II's devices: robot constants, gait parameters, worlds, the lockstep protocol and the tick's step order. ROS-free, except lab_core.ros (message conversions).</description>
  <maintainer email="amphibot-dev@example.com">AmphiBot emulator team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>python3-numpy</exec_depend>
  <!-- lab_core.ros only: message conversions -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>amphibot_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
