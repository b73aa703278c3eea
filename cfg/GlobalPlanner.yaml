# dynamic_reconfigure description of global_planner's GlobalPlanner.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/GlobalPlanner.cfg; served by src/ros/reconfigure.rs.
name: GlobalPlanner
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
  - name: lethal_cost
    type: int
    level: 0
    description: "Lethal Cost"
    default: 253
    min: 1
    max: 255
    group: 0
  - name: neutral_cost
    type: int
    level: 0
    description: "Neutral Cost"
    default: 50
    min: 1
    max: 255
    group: 0
  - name: cost_factor
    type: double
    level: 0
    description: "Factor to multiply each cost from costmap by"
    default: 3.0
    min: 0.01
    max: 5.0
    group: 0
  - name: publish_potential
    type: bool
    level: 0
    description: "Publish Potential Costmap"
    default: true
    min: false
    max: true
    group: 0
  - name: orientation_mode
    type: int
    level: 0
    description: "How to set the orientation of each point"
    default: 1
    min: 0
    max: 6
    group: 0
    edit_method: "{'enum': [{'name': 'None', 'type': 'int', 'value': 0, 'srcline': 14, 'srcfile': 'GlobalPlanner.cfg', 'description': 'No orientations added except goal orientation', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Forward', 'type': 'int', 'value': 1, 'srcline': 15, 'srcfile': 'GlobalPlanner.cfg', 'description': 'Positive x axis points along path, except for the goal orientation', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Interpolate', 'type': 'int', 'value': 2, 'srcline': 17, 'srcfile': 'GlobalPlanner.cfg', 'description': 'Orientations are a linear blend of start and goal pose', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'ForwardThenInterpolate', 'type': 'int', 'value': 3, 'srcline': 18, 'srcfile': 'GlobalPlanner.cfg', 'description': 'Forward orientation until last straightaway, then a linear blend until the goal pose', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Backward', 'type': 'int', 'value': 4, 'srcline': 20, 'srcfile': 'GlobalPlanner.cfg', 'description': 'Negative x axis points along the path, except for the goal orientation', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Leftward', 'type': 'int', 'value': 5, 'srcline': 22, 'srcfile': 'GlobalPlanner.cfg', 'description': 'Positive y axis points along the path, except for the goal orientation', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Rightward', 'type': 'int', 'value': 6, 'srcline': 24, 'srcfile': 'GlobalPlanner.cfg', 'description': 'Negative y axis points along the path, except for the goal orientation', 'ctype': 'int', 'cconsttype': 'const int'}], 'enum_description': 'How to set the orientation of each point'}"
  - name: orientation_window_size
    type: int
    level: 0
    description: "What window to use to determine the orientation based on the position derivative specified by the orientation mode"
    default: 1
    min: 1
    max: 255
    group: 0
