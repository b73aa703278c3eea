# The office floor (maps/office.yaml, 38 x 23 m inside): four offices to the south, reception,
# open office, conference room and kitchen to the north, a corridor between them; two people walk
# the corridor and a cart stands in the open office (not in the map).
map: office.yaml
rooms:
  - {name: office 1, polygon: [[0.1, 0.1], [7.9, 0.1], [7.9, 9.9], [0.1, 9.9]]}
  - {name: office 2, polygon: [[8.2, 0.1], [15.9, 0.1], [15.9, 9.9], [8.2, 9.9]]}
  - {name: office 3, polygon: [[16.2, 0.1], [25.9, 0.1], [25.9, 9.9], [16.2, 9.9]]}
  - {name: office 4, polygon: [[26.2, 0.1], [37.9, 0.1], [37.9, 9.9], [26.2, 9.9]]}
  - {name: corridor, polygon: [[0.1, 10.1], [37.9, 10.1], [37.9, 12.9], [0.1, 12.9]]}
  - {name: reception, polygon: [[0.1, 13.1], [6.9, 13.1], [6.9, 22.9], [0.1, 22.9]]}
  - {name: open office, polygon: [[7.2, 13.1], [18.9, 13.1], [18.9, 22.9], [7.2, 22.9]]}
  - {name: conference room, polygon: [[19.2, 13.1], [28.9, 13.1], [28.9, 22.9], [19.2, 22.9]]}
  - {name: kitchen, polygon: [[29.2, 13.1], [37.9, 13.1], [37.9, 22.9], [29.2, 22.9]]}
robot:
  radius: 0.2
  base: {type: omni3, wheel_distance: 0.2, alpha_deg: 30, wheel_radius: 0.05}
  max_wheel_speed: 0.8
  max_wheel_accel: 2.0
  slip_noise: 0.01
laser: {angle_min: -2.356, angle_max: 2.356, beams: 181, range_min: 0.05, range_max: 8.0, noise: 0.01, rate_hz: 10, height: 0.3}
noise: {odom_translation: 0.02, odom_rotation: 0.02, pose_xy: 0.01, pose_yaw: 0.005}
start: [2.0, 11.5, 0.0]
obstacles:
  - polygon: [[12.0, 14.0], [12.6, 14.0], [12.6, 14.5], [12.0, 14.5]]
people:
  - {path: [[5.0, 12.2], [33.0, 12.2]], speed: 0.5, radius: 0.25}
  - {path: [[30.0, 10.8], [10.0, 10.8]], speed: 0.4, radius: 0.25}
