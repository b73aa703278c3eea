# The calibration scene for the fetch knowledge's thresholds (δ): the lab map with two tables
# carrying the *knowledge-split* photos of data/fetch/stamps.csv (never the ones the office world
# shows). `ferrobase mack build --set fetch` renders it with the simulated RGB-D camera from 1.0 to
# 2.0 m and sets each word's A@S_max (mean S_max over the frames that show it) and δ = A@S_max − margin,
# so the thresholds hold for objects as the robot's camera sees them, not as photos show them.
map: lab.yaml
rooms:
  - {name: lab, polygon: [[0.1, 0.1], [7.4, 0.1], [7.4, 3.6], [10.9, 3.6], [10.9, 8.9], [0.1, 8.9]]}
robot:
  radius: 0.2
  base: {type: omni3, wheel_distance: 0.2, alpha_deg: 30, wheel_radius: 0.05}
  max_wheel_speed: 0.8
  max_wheel_accel: 2.0
  slip_noise: 0.01
laser: {angle_min: -2.356, angle_max: 2.356, beams: 181, range_min: 0.05, range_max: 8.0, noise: 0.01, rate_hz: 10, height: 0.3}
noise: {odom_translation: 0.02, odom_rotation: 0.02, pose_xy: 0.01, pose_yaw: 0.005}
start: [1.0, 0.6, 0.0]
tables:
  - {polygon: [[0.6, 2.6], [3.0, 2.6], [3.0, 3.3], [0.6, 3.3]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[0.6, 6.0], [3.0, 6.0], [3.0, 6.7], [0.6, 6.7]], height: 0.8, colour: [225, 222, 215]}
objects:
  - {label: apple, photo: food/fruit/apple_red.png, position: [0.9, 2.9], height: 0.08}
  - {label: orange, photo: food/fruit/orange_seville.png, position: [1.4, 2.9], height: 0.08}
  - {label: apple, photo: food/fruit/apple_fuji.png, position: [1.9, 2.9], height: 0.08}
  - {label: lemon, photo: food/fruit/lemon.png, position: [2.35, 2.9], height: 0.07}
  - {label: teapot, photo: household/dishes/teapot.png, position: [2.75, 2.9], height: 0.18}
  - {label: apple, photo: food/fruit/apple_sierra_beauty.png, position: [0.9, 6.3], height: 0.08}
  - {label: kiwi, photo: food/fruit/kiwi.png, position: [1.4, 6.3], height: 0.06}
  - {label: pear, photo: food/fruit/pear.png, position: [1.9, 6.3], height: 0.1}
  - {label: jug, photo: household/dishes/pitcher_small.png, position: [2.35, 6.3], height: 0.15}
  - {label: binoculars, photo: hobbies/binoculars.png, position: [2.75, 6.3], height: 0.08}
camera:
  mount: {x: 0.1, y: 0.0, z: 1.1, yaw: 0.0, pitch: 0.2618, roll: 0.0}
  depth_offset: [0.0, -0.052, 0.0]
