<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tipover_predictor</name>
  <version>0.1.0</version>
  <description>
    Tip-over predictor for a hydraulic log-loader: predictor and recorder nodes, bag tools
    and the tipover command line, on top of tipover_msgs_sim.
  </description>
  <maintainer email="tipover@example.com">tipover maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>tipover_core</exec_depend>
  <exec_depend>tipover_ros</exec_depend>
  <exec_depend>tipover_msgs_sim</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <!-- rosbags, mcap, rich and dask have no rosdep keys: pip install -r requirements.txt -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
