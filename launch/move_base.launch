<launch>
  <!-- Drop-in for a robot's existing move_base launch: the same node name, the same parameter
       files loaded the same way; only pkg/type/args differ from move_base's <node> line. -->
  <arg name="params" default="$(find ferrobase)/launch/params"/>
  <node pkg="ferrobase" type="ferrobase" name="move_base" args="move_base" respawn="false" output="screen">
    <rosparam file="$(arg params)/costmap_common_params.yaml" command="load" ns="global_costmap"/>
    <rosparam file="$(arg params)/costmap_common_params.yaml" command="load" ns="local_costmap"/>
    <rosparam file="$(arg params)/local_costmap_params.yaml" command="load"/>
    <rosparam file="$(arg params)/global_costmap_params.yaml" command="load"/>
    <rosparam file="$(arg params)/move_base_params.yaml" command="load"/>
    <rosparam file="$(arg params)/dwa_local_planner_params.yaml" command="load"/>
  </node>
</launch>
