<?xml version="1.0"?>
<package format="3">
  <name>vorex_msgs</name>
  <version>0.1.0</version>
  <description>The vorex decision server's own messages (registration, goal requests, goals with
    step and Voronoi cell, outcomes, errors, bye) for ROS 2 robots that talk to vorexd over DDS
    with no bridge. README.md has the topics, their QoS and the session.</description>
  <maintainer email="maintainers@users.noreply.vorex.example">vorex maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
