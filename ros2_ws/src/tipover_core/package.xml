<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tipover_core</name>
  <version>0.1.0</version>
  <description>
    The ROS-free model library of tipover: a hydraulic log-loader on a compliant base (virtual
    links, Lagrange-Euler dynamics, unilateral Kelvin-Voigt supports, valve-driven hydraulics),
    stability margins, prediction, estimation and the tip-over monitor. Plain Python: it also
    installs with pip into an environment without ROS.
  </description>
  <maintainer email="tipover@example.com">tipover maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
