<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cpg_node</name>
  <version>0.1.0</version>
  <description>Head microcontroller of AmphiBot II: 14 coupled amplitude-controlled phase oscillators, fixed-point Euler at 10 ms.</description>
  <maintainer email="amphibot-dev@example.com">AmphiBot emulator team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>amphibot_msgs</exec_depend>
  <exec_depend>lab_core</exec_depend>
  <exec_depend>hr18</exec_depend>
  <exec_depend>nao</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
