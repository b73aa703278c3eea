# dynamic_reconfigure description of move_base's MoveBase.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/MoveBase.cfg; served by src/ros/reconfigure.rs.
name: MoveBase
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
  - name: base_global_planner
    type: str
    level: 0
    description: "The name of the plugin for the global planner to use with move_base."
    default: "navfn/NavfnROS"
    min: ""
    max: ""
    group: 0
  - name: base_local_planner
    type: str
    level: 0
    description: "The name of the plugin for the local planner to use with move_base."
    default: "base_local_planner/TrajectoryPlannerROS"
    min: ""
    max: ""
    group: 0
  - name: planner_frequency
    type: double
    level: 0
    description: "The rate in Hz at which to run the planning loop."
    default: 0.0
    min: 0.0
    max: 100.0
    group: 0
  - name: controller_frequency
    type: double
    level: 0
    description: "The rate in Hz at which to run the control loop and send velocity commands to the base."
    default: 20.0
    min: 0.0
    max: 100.0
    group: 0
  - name: planner_patience
    type: double
    level: 0
    description: "How long the planner will wait in seconds in an attempt to find a valid plan before space-clearing operations are performed."
    default: 5.0
    min: 0.0
    max: 100.0
    group: 0
  - name: controller_patience
    type: double
    level: 0
    description: "How long the controller will wait in seconds without receiving a valid control before space-clearing operations are performed."
    default: 5.0
    min: 0.0
    max: 100.0
    group: 0
  - name: max_planning_retries
    type: int
    level: 0
    description: "How many times we will recall the planner in an attempt to find a valid plan before space-clearing operations are performed"
    default: -1
    min: -1
    max: 1000
    group: 0
  - name: conservative_reset_dist
    type: double
    level: 0
    description: "The distance away from the robot in meters at which obstacles will be cleared from the costmap when attempting to clear space in the map."
    default: 3.0
    min: 0.0
    max: 50.0
    group: 0
  - name: recovery_behavior_enabled
    type: bool
    level: 0
    description: "Whether or not to enable the move_base recovery behaviors to attempt to clear out space."
    default: true
    min: false
    max: true
    group: 0
  - name: clearing_rotation_allowed
    type: bool
    level: 0
    description: "Determines whether or not the robot will attempt an in-place rotation when attempting to clear out space."
    default: true
    min: false
    max: true
    group: 0
  - name: shutdown_costmaps
    type: bool
    level: 0
    description: "Determines whether or not to shutdown the costmaps of the node when move_base is in an inactive state"
    default: false
    min: false
    max: true
    group: 0
  - name: oscillation_timeout
    type: double
    level: 0
    description: "How long in seconds to allow for oscillation before executing recovery behaviors."
    default: 0.0
    min: 0.0
    max: 60.0
    group: 0
  - name: oscillation_distance
    type: double
    level: 0
    description: "How far in meters the robot must move to be considered not to be oscillating."
    default: 0.5
    min: 0.0
    max: 10.0
    group: 0
  - name: make_plan_clear_costmap
    type: bool
    level: 0
    description: "Whether or not to clear the global costmap on make_plan service call."
    default: true
    min: false
    max: true
    group: 0
  - name: make_plan_add_unreachable_goal
    type: bool
    level: 0
    description: "Whether or not to add the original goal to the path if it is unreachable in the make_plan service call."
    default: true
    min: false
    max: true
    group: 0
  - name: restore_defaults
    type: bool
    level: 0
    description: "Restore to the original configuration"
    default: false
    min: false
    max: true
    group: 0
