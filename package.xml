<?xml version="1.0"?>
<!-- So roslaunch finds ferrobase as a ROS package when this directory is on ROS_PACKAGE_PATH:
     <node pkg="ferrobase" type="ferrobase" name="move_base" args="move_base"/> runs
     target/release/ferrobase (build it with `cargo build release` first). -->
<package format="2">
  <name>ferrobase</name>
  <version>0.1.0</version>
  <description>A Rust drop-in for the ROS 1 navigation stack (move_base, costmap_2d, amcl, map_server).</description>
  <maintainer email="dev@ferrobase.invalid">ferrobase developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
</package>
