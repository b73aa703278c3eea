# dynamic_reconfigure description of costmap_2d's GenericPlugin.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/GenericPlugin.cfg; served by src/ros/reconfigure.rs.
name: GenericPlugin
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
