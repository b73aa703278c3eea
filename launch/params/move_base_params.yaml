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
# ferrobase's additions (defaults): how far and how long the controller may escape when the
# footprint at the believed pose is in collision or in the inscribed zone, and the escape recovery.
# escape_max_distance: 0.5
# escape_max_time: 10.0
# recovery_behaviors:
#   - {name: escape, type: ferrobase/EscapeRecovery}
#   - {name: conservative_reset, type: clear_costmap_recovery/ClearCostmapRecovery}
#   - {name: rotate_recovery, type: rotate_recovery/RotateRecovery}
# escape: {max_distance: 0.5, max_time: 10.0, speed: 0.05}
