<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vizloc_vision</name>
  <version>0.1.0</version>
  <description>The camera front end: beacon detection in camera images into the paper's 80-pixel colour-id row, colour learning from bags with ground truth.</description>
  <maintainer email="maintainers@vizloc.example.org">vizloc maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>vizloc_msgs_py</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
