# dynamic_reconfigure description of costmap_2d's InflationPlugin.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/InflationPlugin.cfg; served by src/ros/reconfigure.rs.
name: InflationPlugin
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
  - name: cost_scaling_factor
    type: double
    level: 0
    description: "A scaling factor to apply to cost values during inflation."
    default: 10.0
    min: 0.0
    max: 100.0
    group: 0
  - name: inflation_radius
    type: double
    level: 0
    description: "The radius in meters to which the map inflates obstacle cost values."
    default: 0.55
    min: 0.0
    max: 50.0
    group: 0
  - name: inflate_unknown
    type: bool
    level: 0
    description: "Whether to inflate unknown cells."
    default: false
    min: false
    max: true
    group: 0
