<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>optimizer_node</name>
  <version>0.1.0</version>
  <description>Online gait optimization of AmphiBot II: ask/tell Powell and grid, evaluation protocols, run store.</description>
  <maintainer email="amphibot-dev@example.com">AmphiBot emulator team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>amphibot_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>lab_core</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-cma-pip</exec_depend>
  <exec_depend>python3-pdfo-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-smt-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
