# move_base's own parameters (the tutorial's values); load into the move_base node's namespace.
base_global_planner: navfn/NavfnROS
base_local_planner: dwa_local_planner/DWAPlannerROS
controller_frequency: 10.0
planner_frequency: 0.0
planner_patience: 5.0
controller_patience: 15.0
oscillation_timeout: 10.0
oscillation_distance: 0.2
shutdown_costmaps: false
