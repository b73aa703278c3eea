# ferrobase's fetch mission, loaded into ~fetch of ferrobase move_base (the ~fetch action and the
# ~command topic). Every key is optional; the values here are the defaults.

# Key-points (Yuan et al. §3.2): density range in m/point, optimisation, seed; visit order
# (euclidean: nearest first as the paper, or path: shortest planned path first).
density: "3.5-4.5"
optimize: true
seed: 0
order: euclidean
# Headings looked at on each key-point, degrees relative to its heading.
look_headings_deg: [0, 60, -60, 120, -120, 180]
keypoint_tolerance: 0.3
# Goal tolerance of the drive to the approach pose (m): with approach_radius it bounds how far
# from the object the robot ends (success: within 1 m).
approach_tolerance: 0.1
# Cut the matched object out of the depth image (points standing on the table or floor) before
# the box median, and check each match against the whole vocabulary on a closer look.
segment_objects: true
reject_lookalikes: true
# ... rejecting a match when another word fits it more than 1/lookalike_ratio times better.
lookalike_ratio: 0.5
# Approach ring (§3.4): radius R (arm reach), chassis disc r, candidate spacing, widening.
approach_radius: 0.75
chassis_radius: 0.2
approach_step_deg: 30.0
approach_widen_step: 0.1
approach_max_radius: 2.0
# Depth range used for the target (Kinect v2: 0.5-4.5 m).
min_depth: 0.5
max_depth: 4.5
# Bounds, seconds: the whole mission, one drive.
time_limit: 900
leg_timeout: 180
# RGB-D input: sensor_msgs/Image (rgb8/bgr8 colour; 16UC1 mm or 32FC1 m depth) + CameraInfo, each
# image in its optical frame (REP 103) with tf from the robot base to it.
color_topic: camera/color/image_raw
color_info_topic: camera/color/camera_info
depth_topic: camera/depth/image_raw
depth_info_topic: camera/depth/camera_info
# Images older than this are stale (s); a capture waits this long for frames newer than itself (s).
max_image_age: 1.0
capture_timeout: 2.0
# MACK knowledge and CNN weights (default: the vision cache's default knowledge and EfficientNet-Lite0).
# knowledge: /home/robot/.cache/ferrobase/vision/mack-default.json
# weights: /home/robot/.cache/ferrobase/vision/efficientnet-lite0.pth
# Named rooms for "… in the kitchen", global frame (default: none).
# rooms:
#   - {name: kitchen, polygon: [[0, 0], [4, 0], [4, 3], [0, 3]]}
#   - {name: conference room, polygon: [[4, 0], [9, 0], [9, 5], [4, 5]], synonyms: [boardroom]}
