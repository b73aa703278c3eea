# The office floor (maps/office.world.yaml: same map, rooms, robot, people, tables, objects) with
# what a 2D laser misses, for training the learned layer: boxes below the laser plane in the
# corridor and the rooms, glass panes, a stairwell down in office 1 and a sunken step in the
# kitchen, rugs, a cable across the corridor and a wet doorway. Floors: tiles, carpet in the
# offices, wood in the conference room, concrete in the kitchen. Every room stays reachable
# (tests/sim_hazards.rs).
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
# Furniture: the tables the map already shows (desks, the conference table and its chairs, the
# kitchen counter) get their heights and colours here; the kitchen table and the reception's coffee
# table are not in the map (the laser sees them, the static map does not).
tables:
  # conference room: the table (0) and its ten chairs (1-10)
  - {polygon: [[21.5, 16.45], [26.55, 16.45], [26.55, 18.05], [21.5, 18.05]], height: 0.75, colour: [150, 110, 70]}
  - {polygon: [[22.0, 15.8], [22.4, 15.8], [22.4, 16.2], [22.0, 16.2]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[23.0, 15.8], [23.4, 15.8], [23.4, 16.2], [23.0, 16.2]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[24.0, 15.8], [24.4, 15.8], [24.4, 16.2], [24.0, 16.2]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[25.0, 15.8], [25.4, 15.8], [25.4, 16.2], [25.0, 16.2]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[26.0, 15.8], [26.4, 15.8], [26.4, 16.2], [26.0, 16.2]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[22.0, 18.3], [22.4, 18.3], [22.4, 18.75], [22.0, 18.75]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[23.0, 18.3], [23.4, 18.3], [23.4, 18.75], [23.0, 18.75]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[24.0, 18.3], [24.4, 18.3], [24.4, 18.75], [24.0, 18.75]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[25.0, 18.3], [25.4, 18.3], [25.4, 18.75], [25.0, 18.75]], height: 0.45, colour: [60, 60, 70]}
  - {polygon: [[26.0, 18.3], [26.4, 18.3], [26.4, 18.75], [26.0, 18.75]], height: 0.45, colour: [60, 60, 70]}
  # kitchen: the counter along the north wall (11) and a table in the middle (12, not in the map)
  - {polygon: [[30.0, 21.8], [37.55, 21.8], [37.55, 22.7], [30.0, 22.7]], height: 0.9, colour: [205, 205, 200]}
  - {polygon: [[32.4, 16.6], [34.0, 16.6], [34.0, 17.6], [32.4, 17.6]], height: 0.75, colour: [225, 222, 215]}
  # reception: a coffee table (13, not in the map)
  - {polygon: [[3.0, 17.0], [4.2, 17.0], [4.2, 17.6], [3.0, 17.6]], height: 0.5, colour: [150, 110, 70]}
  # desks: offices 1-4 (14-21), open office (22-30)
  - {polygon: [[6.0, 6.5], [7.6, 6.5], [7.6, 7.35], [6.0, 7.35]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[0.5, 1.0], [2.25, 1.0], [2.25, 1.8], [0.5, 1.8]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[14.0, 6.5], [15.65, 6.5], [15.65, 7.35], [14.0, 7.35]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[8.4, 1.0], [10.1, 1.0], [10.1, 1.8], [8.4, 1.8]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[24.0, 6.5], [25.65, 6.5], [25.65, 7.35], [24.0, 7.35]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[16.4, 1.0], [18.15, 1.0], [18.15, 1.8], [16.4, 1.8]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[35.75, 6.5], [37.4, 6.5], [37.4, 7.35], [35.75, 7.35]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[26.4, 1.0], [28.15, 1.0], [28.15, 1.85], [26.4, 1.85]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[8.5, 15.0], [10.1, 15.0], [10.1, 15.9], [8.5, 15.9]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[8.5, 18.45], [10.1, 18.45], [10.1, 19.35], [8.5, 19.35]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[8.5, 21.0], [10.1, 21.0], [10.1, 21.85], [8.5, 21.85]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[11.5, 15.0], [13.15, 15.0], [13.15, 15.9], [11.5, 15.9]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[11.5, 18.45], [13.15, 18.45], [13.15, 19.35], [11.5, 19.35]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[11.5, 21.0], [13.15, 21.0], [13.15, 21.85], [11.5, 21.85]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[14.5, 15.0], [16.15, 15.0], [16.15, 15.9], [14.5, 15.9]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[14.5, 18.45], [16.15, 18.45], [16.15, 19.35], [14.5, 19.35]], height: 0.75, colour: [176, 150, 118]}
  - {polygon: [[14.5, 21.0], [16.15, 21.0], [16.15, 21.85], [14.5, 21.85]], height: 0.75, colour: [176, 150, 118]}
# Objects on the tables: photos of the `world` split of data/fetch/stamps.csv (the fetch knowledge
# never saw them). label = the word the robot is asked for.
objects:
  # kitchen
  - {label: cup, photo: household/dishes/mug.png, position: [31.5, 22.05], height: 0.11}
  - {label: kettle, photo: household/kettle.png, position: [34.6, 22.2], height: 0.25}
  - {label: banana, photo: food/fruit/banana.png, position: [36.4, 22.0], height: 0.18}
  - {label: apple, photo: food/fruit/apple_granny_smith.png, position: [33.0, 16.85], height: 0.08}
  - {label: orange, photo: food/fruit/orange.png, position: [33.6, 17.35], height: 0.08}
  # conference room
  - {label: cup, photo: household/dishes/mug.png, position: [21.8, 17.0], height: 0.11}
  - {label: bottle, photo: skimage/motorcycle_right.png, position: [26.3, 17.5], height: 0.25}
  - {label: camera, photo: hobbies/camera_35mm.png, position: [24.0, 17.3], height: 0.1}
  # reception
  - {label: teddy bear, photo: animals/mammals/bears/toys/edward_bear.png, position: [3.4, 17.3], height: 0.25}
  - {label: ball, photo: sports/tennis_ball.png, position: [3.9, 17.3], height: 0.067}
  # offices
  - {label: apple, photo: food/fruit/apple_green.png, position: [6.8, 7.0], height: 0.08}
  - {label: toy, photo: household/rubberduck.png, position: [14.8, 7.0], height: 0.1}
camera:
  mount: {x: 0.1, y: 0.0, z: 1.1, yaw: 0.0, pitch: 0.2618, roll: 0.0}
  depth_offset: [0.0, -0.052, 0.0]
floor: {material: tile}
floor_areas:
  - {polygon: [[0.1, 0.1], [37.9, 0.1], [37.9, 9.9], [0.1, 9.9]], material: carpet}
  - {polygon: [[19.2, 13.1], [28.9, 13.1], [28.9, 22.9], [19.2, 22.9]], material: wood}
  - {polygon: [[29.2, 13.1], [37.9, 13.1], [37.9, 22.9], [29.2, 22.9]], material: concrete}
hazards:
  # boxes below the laser plane (0.3 m)
  - {kind: low_obstacle, polygon: [[6.0, 10.3], [6.4, 10.3], [6.4, 10.7], [6.0, 10.7]], height: 0.12, colour: [200, 70, 40]}
  - {kind: low_obstacle, polygon: [[15.0, 12.2], [15.5, 12.2], [15.5, 12.6], [15.0, 12.6]], height: 0.08, colour: [60, 120, 190]}
  - {kind: low_obstacle, polygon: [[24.5, 11.0], [24.8, 11.0], [24.8, 11.5], [24.5, 11.5]], height: 0.2, colour: [210, 180, 60]}
  - {kind: low_obstacle, polygon: [[10.8, 16.8], [11.2, 16.8], [11.2, 17.2], [10.8, 17.2]], height: 0.15, colour: [200, 70, 40]}
  - {kind: low_obstacle, polygon: [[20.0, 14.0], [20.4, 14.0], [20.4, 14.4], [20.0, 14.4]], height: 0.1, colour: [90, 150, 80]}
  - {kind: low_obstacle, polygon: [[12.0, 5.0], [12.5, 5.0], [12.5, 5.3], [12.0, 5.3]], height: 0.05, colour: [60, 120, 190]}
  - {kind: low_obstacle, polygon: [[31.0, 15.0], [31.4, 15.0], [31.4, 15.3], [31.0, 15.3]], height: 0.25, colour: [150, 110, 70]}
  - {kind: low_obstacle, polygon: [[30.0, 4.0], [30.4, 4.0], [30.4, 4.4], [30.0, 4.4]], height: 0.1, colour: [210, 180, 60]}
  # glass
  - {kind: glass, from: [1.0, 20.0], to: [4.0, 20.0], height: 1.2}
  - {kind: glass, from: [20.0, 3.0], to: [20.0, 6.0], height: 1.5}
  - {kind: glass, from: [36.0, 14.0], to: [36.0, 18.0], height: 1.5, laser_pass: 0.9}
  # drops: a stairwell down in office 1, a sunken step in the kitchen
  - {kind: drop, polygon: [[0.3, 7.5], [2.3, 7.5], [2.3, 9.7], [0.3, 9.7]], depth: 0.6}
  - {kind: drop, polygon: [[36.4, 19.0], [37.8, 19.0], [37.8, 21.5], [36.4, 21.5]], depth: 0.2}
  # slow zones
  - {kind: slow_zone, polygon: [[2.0, 18.0], [5.0, 18.0], [5.0, 19.5], [2.0, 19.5]], material: rug, safe_speed: 0.15}
  - {kind: slow_zone, polygon: [[16.98, 10.1], [17.02, 10.1], [17.02, 12.9], [16.98, 12.9]], material: cable, safe_speed: 0.1}
  - {kind: slow_zone, polygon: [[11.0, 9.0], [13.0, 9.0], [13.0, 10.6], [11.0, 10.6]], material: wet, safe_speed: 0.3}
  - {kind: slow_zone, polygon: [[20.5, 14.8], [27.5, 14.8], [27.5, 19.6], [20.5, 19.6]], material: rug, safe_speed: 0.2, colour: [40, 70, 120]}
