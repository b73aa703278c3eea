<launch>
  <!-- The whole navigation stack from ferrobase alone: map_server + amcl + move_base. The robot's
       drivers (odometry, tf odom -> base_link -> laser, /scan, /cmd_vel) come from its bringup. -->
  <arg name="map" default="$(find ferrobase)/maps/office.yaml"/>
  <arg name="initial_pose_x" default="0.0"/>
  <arg name="initial_pose_y" default="0.0"/>
  <arg name="initial_pose_a" default="0.0"/>
  <include file="$(find ferrobase)/launch/map_server.launch">
    <arg name="map" value="$(arg map)"/>
  </include>
  <include file="$(find ferrobase)/launch/amcl.launch">
    <arg name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <arg name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <arg name="initial_pose_a" value="$(arg initial_pose_a)"/>
  </include>
  <include file="$(find ferrobase)/launch/move_base.launch"/>
</launch>
