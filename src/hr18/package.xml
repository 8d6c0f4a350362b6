<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hr18</name>
  <version>0.1.0</version>
  <description>The HR18 humanoid of seed 002 (55 cm, under 4 kg): its walking parameters (tables 1-2), leg kinematics, the SH7145 board's trajectory generator with gyro stabilization, a MuJoCo model and the speed-ramp experiment. ROS-free.</description>
  <maintainer email="amphibot-dev@example.com">AmphiBot emulator team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>lab_core</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
