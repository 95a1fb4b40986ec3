<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>track_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the track-twin suite: rigid-body states, contact and joint forces of a
  tracked vehicle's track chain, and the dynamic stresses of its links. Body ids follow the paper:
  1 ground, 2 chassis, 3 sprocket, 4 idler, 5-11 lower rollers, 12 upper roller, 13-54 track links.</description>
  <maintainer email="track-twin@example.org">track-twin developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>std_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
