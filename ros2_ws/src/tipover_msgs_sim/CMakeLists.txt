cmake_minimum_required(VERSION 3.16)
project(tipover_msgs_sim)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

# Generates (among others) the Python package `tipover_msgs_sim`; that name is therefore
# taken, and the simulator's Python code lives in tipover_sim.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BaseState.msg"
  "msg/HydraulicState.msg"
  "msg/StabilityMargin.msg"
  "msg/TipoverAlert.msg"
  "msg/ValveCommand.msg"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_python_install_package(tipover_sim)

# Directories that may be empty (and therefore absent from a git checkout) are skipped.
foreach(share_dir launch config)
  if(IS_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/${share_dir}")
    install(DIRECTORY ${share_dir} DESTINATION share/${PROJECT_NAME})
  endif()
endforeach()

# Node launchers, where `ros2 run tipover_msgs_sim <name>` looks for them.
file(GLOB node_launchers "${CMAKE_CURRENT_SOURCE_DIR}/scripts/*")
if(node_launchers)
  install(PROGRAMS ${node_launchers} DESTINATION lib/${PROJECT_NAME})
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
