<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nao</name>
  <version>0.1.0</version>
  <description>Seed 001's NAO humanoid (12 cuboids, tables 4.1-4.3): a MuJoCo model, the DC motor and gearbox model, the ten-point trajectory gait with its initialization state machine, the walking experiment and fitness eq. 4.1. ROS-free.</description>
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
