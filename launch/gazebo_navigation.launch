<launch>
  <!-- The whole navigation stack on simulated time, as for a robot in Gazebo (every TurtleBot
       tutorial) or a session replayed by rosbag play with its clock option: /use_sim_time is set before any
       node starts, so map_server, amcl and move_base take their time from /clock (time stands
       still while /clock does; a clock that jumps back clears tf and restarts amcl's filter).
       The simulator publishes /clock, odometry, tf odom -> base_link -> laser and /scan, and
       takes /cmd_vel. -->
  <arg name="map" default="$(find ferrobase)/maps/office.yaml"/>
  <arg name="initial_pose_x" default="0.0"/>
  <arg name="initial_pose_y" default="0.0"/>
  <arg name="initial_pose_a" default="0.0"/>
  <param name="/use_sim_time" value="true"/>
  <include file="$(find ferrobase)/launch/ferrobase_navigation.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <arg name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <arg name="initial_pose_a" value="$(arg initial_pose_a)"/>
  </include>
</launch>
