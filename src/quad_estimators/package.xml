<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_estimators</name>
  <version>0.1.0</version>
  <description>Baseline estimators for the localisation bench: AprilTags, RGB-D odometry (OpenCV), motion capture</description>
  <maintainer email="quadsim@example.com">quadsim team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>quad_msgs_bridge</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
