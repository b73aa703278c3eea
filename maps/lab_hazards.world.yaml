# The lab (maps/lab.world.yaml: same map, robot, person) with what a 2D laser misses, for
# training the learned layer: boxes below the laser plane, two glass panes, a trench down in the
# north-east corner, a rug, cables (one across the storage gap) and a wet patch south of the
# island. Floors: concrete, the storage's a gravel photograph. Every room stays reachable
# (tests/sim_hazards.rs).
map: lab.yaml
rooms:
  - {name: lab, polygon: [[0.1, 0.1], [7.4, 0.1], [7.4, 3.6], [10.9, 3.6], [10.9, 8.9], [0.1, 8.9]]}
  - {name: storage, polygon: [[7.7, 0.1], [10.9, 0.1], [10.9, 3.4], [7.7, 3.4]]}
robot:
  radius: 0.2
  base: {type: omni3, wheel_distance: 0.2, alpha_deg: 30, wheel_radius: 0.05}
  max_wheel_speed: 0.8
  max_wheel_accel: 2.0
  slip_noise: 0.01
laser: {angle_min: -2.356, angle_max: 2.356, beams: 181, range_min: 0.05, range_max: 8.0, noise: 0.01, rate_hz: 10, height: 0.3}
noise: {odom_translation: 0.02, odom_rotation: 0.02, pose_xy: 0.01, pose_yaw: 0.005}
start: [1.0, 1.0, 0.0]
people:
  - {path: [[1.2, 6.6], [6.0, 6.6]], speed: 0.3, radius: 0.25}
floor: {material: concrete}
floor_areas:
  - {polygon: [[7.7, 0.1], [10.9, 0.1], [10.9, 3.4], [7.7, 3.4]], material: concrete, texture: gravel, scale_m: 1.5}
hazards:
  - {kind: low_obstacle, polygon: [[1.5, 5.2], [1.9, 5.2], [1.9, 5.5], [1.5, 5.5]], height: 0.1, colour: [200, 70, 40]}
  - {kind: low_obstacle, polygon: [[5.0, 6.0], [5.3, 6.0], [5.3, 6.4], [5.0, 6.4]], height: 0.15, colour: [60, 120, 190]}
  - {kind: low_obstacle, polygon: [[8.5, 6.5], [8.9, 6.5], [8.9, 6.8], [8.5, 6.8]], height: 0.2, colour: [210, 180, 60]}
  - {kind: low_obstacle, polygon: [[2.2, 2.0], [2.5, 2.0], [2.5, 2.4], [2.2, 2.4]], height: 0.06, colour: [90, 150, 80]}
  - {kind: low_obstacle, polygon: [[8.6, 2.0], [9.0, 2.0], [9.0, 2.3], [8.6, 2.3]], height: 0.12, colour: [200, 70, 40]}
  - {kind: low_obstacle, polygon: [[6.0, 7.3], [6.5, 7.3], [6.5, 7.6], [6.0, 7.6]], height: 0.25, colour: [150, 110, 70]}
  - {kind: low_obstacle, polygon: [[9.5, 5.9], [9.8, 5.9], [9.8, 6.2], [9.5, 6.2]], height: 0.08, colour: [60, 120, 190]}
  - {kind: glass, from: [8.0, 5.2], to: [9.5, 5.2], height: 1.2}
  - {kind: glass, from: [0.5, 7.2], to: [2.0, 7.2], height: 1.5}
  - {kind: drop, polygon: [[8.8, 7.0], [10.8, 7.0], [10.8, 8.8], [8.8, 8.8]], depth: 0.4}
  - {kind: slow_zone, polygon: [[0.8, 2.8], [2.4, 2.8], [2.4, 3.6], [0.8, 3.6]], material: rug, safe_speed: 0.15}
  - {kind: slow_zone, polygon: [[7.58, 1.4], [7.62, 1.4], [7.62, 2.6], [7.58, 2.6]], material: cable, safe_speed: 0.1}
  - {kind: slow_zone, polygon: [[3.0, 6.98], [6.0, 6.98], [6.0, 7.02], [3.0, 7.02]], material: cable, safe_speed: 0.1}
  - {kind: slow_zone, polygon: [[3.5, 1.0], [7.0, 1.0], [7.0, 2.2], [3.5, 2.2]], material: wet, safe_speed: 0.3}
