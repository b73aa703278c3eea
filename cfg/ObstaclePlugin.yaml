# dynamic_reconfigure description of costmap_2d's ObstaclePlugin.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/ObstaclePlugin.cfg; served by src/ros/reconfigure.rs.
name: ObstaclePlugin
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
  - name: enabled
    type: bool
    level: 0
    description: "Whether to apply this plugin or not"
    default: true
    min: false
    max: true
    group: 0
  - name: footprint_clearing_enabled
    type: bool
    level: 0
    description: "Whether to clear the robot's footprint of lethal obstacles"
    default: true
    min: false
    max: true
    group: 0
  - name: max_obstacle_height
    type: double
    level: 0
    description: "The maximum height of any obstacle to be inserted into the costmap in meters."
    default: 2.0
    min: 0.0
    max: 50.0
    group: 0
  - name: combination_method
    type: int
    level: 0
    description: "Method for combining two layers"
    default: 1
    min: -2147483648
    max: 2147483647
    group: 0
    edit_method: "{'enum': [{'name': 'Overwrite', 'type': 'int', 'value': 0, 'srcline': 11, 'srcfile': 'ObstaclePlugin.cfg', 'description': 'Overwrite values', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Maximum', 'type': 'int', 'value': 1, 'srcline': 12, 'srcfile': 'ObstaclePlugin.cfg', 'description': 'Take the maximum of the values', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Nothing', 'type': 'int', 'value': 99, 'srcline': 13, 'srcfile': 'ObstaclePlugin.cfg', 'description': 'Do nothing', 'ctype': 'int', 'cconsttype': 'const int'}], 'enum_description': 'Method for combining layers enum'}"
