<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vizloc_mcl</name>
  <version>0.1.0</version>
  <description>Monte Carlo localization (CONDENSATION, paper section 2.2), its ROS 2 node and offline bag processing.</description>
  <maintainer email="maintainers@vizloc.example.org">vizloc maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>vizloc_msgs_py</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
