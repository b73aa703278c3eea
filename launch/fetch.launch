<launch>
  <!-- ferrobase move_base with the fetch mission: the move_base parameters as launch/move_base.launch,
       plus ~fetch/* (launch/params/fetch_params.yaml; ~fetch action, ~command topic). Remap the camera
       topics to the robot's driver, e.g. camera/color/image_raw:=/kinect2/qhd/image_color. -->
  <arg name="params" default="$(find ferrobase)/launch/params"/>
  <arg name="fetch_params" default="$(arg params)/fetch_params.yaml"/>
  <node pkg="ferrobase" type="ferrobase" name="move_base" args="move_base" respawn="false" output="screen">
    <rosparam file="$(arg params)/costmap_common_params.yaml" command="load" ns="global_costmap"/>
    <rosparam file="$(arg params)/costmap_common_params.yaml" command="load" ns="local_costmap"/>
    <rosparam file="$(arg params)/local_costmap_params.yaml" command="load"/>
    <rosparam file="$(arg params)/global_costmap_params.yaml" command="load"/>
    <rosparam file="$(arg params)/move_base_params.yaml" command="load"/>
    <rosparam file="$(arg params)/dwa_local_planner_params.yaml" command="load"/>
    <rosparam file="$(arg fetch_params)" command="load" ns="fetch"/>
  </node>
</launch>
