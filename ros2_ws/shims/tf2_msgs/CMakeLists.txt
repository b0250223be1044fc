cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

# The standard interface of ROS 2's tf2_msgs, TFMessage only (what /tf and /tf_static carry),
# for environments without it (the PyPI ROS wheels). A full ROS install uses its own package.
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
