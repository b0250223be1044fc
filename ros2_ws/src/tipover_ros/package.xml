<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tipover_ros</name>
  <version>0.1.0</version>
  <description>
    The ROS 2 adapters that the tipover nodes share: conversion between tipover_core values
    and standard messages (time, joint states, IMU), QoS profiles, vetted parameter
    declaration, start gates and a node's main.
  </description>
  <maintainer email="tipover@example.com">tipover maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>tipover_core</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
