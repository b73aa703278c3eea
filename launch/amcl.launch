<launch>
  <!-- ferrobase's amcl with the usual parameters of an omni-wheel robot; same names as amcl's. -->
  <arg name="initial_pose_x" default="0.0"/>
  <arg name="initial_pose_y" default="0.0"/>
  <arg name="initial_pose_a" default="0.0"/>
  <node pkg="ferrobase" type="ferrobase" name="amcl" args="amcl" output="screen">
    <param name="odom_model_type" value="omni-corrected"/>
    <param name="min_particles" value="500"/>
    <param name="max_particles" value="5000"/>
    <param name="update_min_d" value="0.1"/>
    <param name="update_min_a" value="0.2"/>
    <param name="laser_max_beams" value="60"/>
    <param name="laser_model_type" value="likelihood_field"/>
    <param name="transform_tolerance" value="0.2"/>
    <param name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <param name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <param name="initial_pose_a" value="$(arg initial_pose_a)"/>
  </node>
</launch>
