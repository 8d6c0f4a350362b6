<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amphibot</name>
  <version>0.1.0</version>
  <description>The amphibot entry script: launch the graph, optimize, sweep, bench.</description>
  <maintainer email="amphibot-dev@example.com">AmphiBot emulator team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>unique_identifier_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>amphibot_msgs</exec_depend>
  <exec_depend>lab_core</exec_depend>
  <exec_depend>cpg_node</exec_depend>
  <exec_depend>sim_bridge</exec_depend>
  <exec_depend>tracker_node</exec_depend>
  <exec_depend>optimizer_node</exec_depend>
  <exec_depend>viewer_node</exec_depend>
  <exec_depend>hr18</exec_depend>
  <exec_depend>nao</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rich-pip</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-imageio-ffmpeg-pip</exec_depend>
  <exec_depend>python3-dask-pip</exec_depend>
  <exec_depend>python3-cma-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
