<launch>
  <!-- ferrobase's map_server: latched /map and /map_metadata, static_map and change_map. -->
  <arg name="map" default="$(find ferrobase)/maps/office.yaml"/>
  <node pkg="ferrobase" type="ferrobase" name="map_server" args="map_server $(arg map)" output="screen"/>
</launch>
