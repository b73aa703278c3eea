# dynamic_reconfigure description of costmap_2d's VoxelPlugin.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/VoxelPlugin.cfg; served by src/ros/reconfigure.rs.
name: VoxelPlugin
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
  - name: enabled
    type: bool
    level: 0
    description: "Whether to use this plugin or not"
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
    description: "Max Obstacle Height"
    default: 2.0
    min: 0.0
    max: 50.0
    group: 0
  - name: origin_z
    type: double
    level: 0
    description: "The z origin of the map in meters."
    default: 0.0
    min: 0.0
    max: .inf
    group: 0
  - name: z_resolution
    type: double
    level: 0
    description: "The z resolution of the map in meters/cell."
    default: 0.2
    min: 0.0
    max: 50.0
    group: 0
  - name: z_voxels
    type: int
    level: 0
    description: "The number of voxels to in each vertical column."
    default: 10
    min: 0
    max: 16
    group: 0
  - name: unknown_threshold
    type: int
    level: 0
    description: "The number of unknown cells allowed in a column considered to be known"
    default: 15
    min: 0
    max: 16
    group: 0
  - name: mark_threshold
    type: int
    level: 0
    description: "The maximum number of marked cells allowed in a column considered to be free"
    default: 0
    min: 0
    max: 16
    group: 0
  - name: combination_method
    type: int
    level: 0
    description: "Method for combining two layers"
    default: 1
    min: -2147483648
    max: 2147483647
    group: 0
    edit_method: "{'enum': [{'name': 'Overwrite', 'type': 'int', 'value': 0, 'srcline': 16, 'srcfile': 'VoxelPlugin.cfg', 'description': 'Overwrite values', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Maximum', 'type': 'int', 'value': 1, 'srcline': 17, 'srcfile': 'VoxelPlugin.cfg', 'description': 'Take the maximum of the values', 'ctype': 'int', 'cconsttype': 'const int'}, {'name': 'Nothing', 'type': 'int', 'value': 99, 'srcline': 18, 'srcfile': 'VoxelPlugin.cfg', 'description': 'Do nothing', 'ctype': 'int', 'cconsttype': 'const int'}], 'enum_description': 'Method for combining layers enum'}"
