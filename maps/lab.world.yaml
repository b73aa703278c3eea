# The lab (maps/lab.yaml, 11 x 9 m inside): benches, an island, a storage alcove behind a
# partition with a 1 m gap; one person walks between the benches and the island.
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
