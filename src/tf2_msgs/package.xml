<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <!-- Jazzy's geometry2 is the 0.36 series; these messages are its tf2_msgs'. -->
  <version>0.36.0</version>
  <description>
    The messages TFMessage (the type of /tf and /tf_static) and TF2Error of ROS 2 Jazzy's
    tf2_msgs, built by `make setup` into .venv/ because no PyPI wheel provides them.
    Upstream's services and action (FrameGraph, LookupTransform) are left out.
  </description>
  <maintainer email="quadsim@example.com">quadsim team</maintainer>
  <!-- The message definitions are those of upstream geometry2/tf2_msgs, Apache-2.0. -->
  <license>Apache-2.0</license>
  <url type="repository">https://github.com/ros2/geometry2</url>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
