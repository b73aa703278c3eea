<?xml version="1.0"?>
<package format="2">
  <name>ferrobase_msgs</name>
  <version>0.1.0</version>
  <description>
    ferrobase's own ROS 1 interfaces: the Fetch action ("find a coke in the conference room") that
    ferrobase's move_base node serves as ~fetch. The .msg files under msg/ are what actionlib's
    genaction.py generates from action/Fetch.action, vendored so no ROS build is needed.
  </description>
  <maintainer email="dev@ferrobase.invalid">ferrobase developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>actionlib_msgs</build_depend>
  <build_depend>geometry_msgs</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
</package>
