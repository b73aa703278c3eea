# costmap_common_params.yaml in the style of the ROS wiki navigation tutorial (pre-Hydro keys):
# move_base loads it twice, with ns="global_costmap" and ns="local_costmap".
obstacle_range: 2.5
raytrace_range: 3.0
robot_radius: 0.2
inflation_radius: 0.55
cost_scaling_factor: 10.0

observation_sources: laser_scan_sensor

laser_scan_sensor: {sensor_frame: base_laser, data_type: LaserScan, topic: scan, marking: true, clearing: true}
