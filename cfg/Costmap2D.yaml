# dynamic_reconfigure description of costmap_2d's Costmap2D.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/Costmap2D.cfg; served by src/ros/reconfigure.rs.
name: Costmap2D
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
  - name: transform_tolerance
    type: double
    level: 0
    description: "Specifies the delay in transform (tf) data that is tolerable in seconds."
    default: 0.3
    min: 0.0
    max: 10.0
    group: 0
  - name: update_frequency
    type: double
    level: 0
    description: "The frequency in Hz for the map to be updated."
    default: 5.0
    min: 0.0
    max: 100.0
    group: 0
  - name: publish_frequency
    type: double
    level: 0
    description: "The frequency in Hz for the map to be publish display information."
    default: 0.0
    min: 0.0
    max: 100.0
    group: 0
  - name: width
    type: int
    level: 0
    description: "The width of the map in meters."
    default: 10
    min: 0
    max: 2147483647
    group: 0
  - name: height
    type: int
    level: 0
    description: "The height of the map in meters."
    default: 10
    min: 0
    max: 2147483647
    group: 0
  - name: resolution
    type: double
    level: 0
    description: "The resolution of the map in meters/cell."
    default: 0.05
    min: 0.0
    max: 50.0
    group: 0
  - name: origin_x
    type: double
    level: 0
    description: "The x origin of the map in the global frame in meters."
    default: 0.0
    min: -.inf
    max: .inf
    group: 0
  - name: origin_y
    type: double
    level: 0
    description: "The y origin of the map in the global frame in meters."
    default: 0.0
    min: -.inf
    max: .inf
    group: 0
  - name: footprint
    type: str
    level: 0
    description: "The footprint of the robot specified in the robot_base_frame coordinate frame as a list in the format: [ [x1, y1], [x2, y2], ...., [xn, yn] ]."
    default: "[]"
    min: ""
    max: ""
    group: 0
  - name: robot_radius
    type: double
    level: 0
    description: "The radius of the robot in meters, this parameter should only be set for circular robots, all others should use the footprint parameter described above."
    default: 0.46
    min: 0.0
    max: 10.0
    group: 0
  - name: footprint_padding
    type: double
    level: 0
    description: "How much to pad (increase the size of) the footprint, in meters."
    default: 0.01
    min: -.inf
    max: .inf
    group: 0
