# tf2_msgs/TFMessage, built from its .msg as msgs/ builds amphibot_msgs: the ROS 2 Jazzy wheels on
# PyPI have no tf2_msgs, and /tf needs it. Skipped where a system ROS 2 provides tf2_msgs.
cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
