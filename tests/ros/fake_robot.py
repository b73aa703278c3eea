#!/usr/bin/python3
"""A simulated robot for the interop tests, on real rospy: a 10 m x 8 m room with a box in it,
published as a latched /map; a holonomic base that integrates /cmd_vel; /odom, tf (map->odom
static identity, odom->base_link at 20 Hz, base_link->base_laser static) and /scan (raycast on
the map, 10 Hz, 270 degrees, 181 beams). Writes the true pose to /tmp-like file given by --pose-file
on exit and on every second so tests can check where the robot ended. With --stall-file PATH,
the words in that file (when it exists) name outputs to stop publishing: scan, odom, tf.

Simulated time (as Gazebo runs it; set /use_sim_time true before starting): with --clock-rate R the
robot publishes /clock itself, starting at 1000 s and running R times faster than the wall clock,
and everything else runs on that clock. With --clock-file PATH, the file's words control it:
"pause" stops the clock; "restart TOKEN" (a new TOKEN each time) sets it back to 1000 s and the
robot back to its start pose, as a bag played again. --beams N sets the laser's beam count."""
import os
import math
import sys
import threading
import time

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import LaserScan

RES = 0.05
W, H = 200, 160  # 10 m x 8 m


def make_map():
    grid = [0] * (W * H)

    def fill(x0, y0, x1, y1):
        for y in range(int(y0 / RES), int(y1 / RES)):
            for x in range(int(x0 / RES), int(x1 / RES)):
                grid[y * W + x] = 100

    fill(0, 0, 10, 0.1)
    fill(0, 7.9, 10, 8)
    fill(0, 0, 0.1, 8)
    fill(9.9, 0, 10, 8)
    fill(4.5, 2.5, 5.5, 5.5)  # a box in the middle
    return grid


def main():
    args = rospy.myargv(sys.argv)
    pose_file = None
    if "--pose-file" in args:
        pose_file = args[args.index("--pose-file") + 1]
    no_map = "--no-map" in args  # leave /map and map->odom to map_server and amcl
    write_map = args[args.index("--write-map") + 1] if "--write-map" in args else None
    stall_file = args[args.index("--stall-file") + 1] if "--stall-file" in args else None
    clock_rate = float(args[args.index("--clock-rate") + 1]) if "--clock-rate" in args else None
    clock_file = args[args.index("--clock-file") + 1] if "--clock-file" in args else None
    beams = int(args[args.index("--beams") + 1]) if "--beams" in args else 181
    rospy.init_node("fake_robot")
    grid = make_map()
    if write_map:
        # The room as map_server files: PGM (0 occupied, 254 free) + YAML.
        with open(write_map + ".pgm", "wb") as f:
            f.write(b"P5\n%d %d\n255\n" % (W, H))
            for y in range(H - 1, -1, -1):
                f.write(bytes(0 if grid[y * W + x] == 100 else 254 for x in range(W)))
        with open(write_map + ".yaml", "w") as f:
            f.write("image: %s.pgm\nresolution: %f\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n" % (write_map.split("/")[-1], RES))
    start = {"x": 2.0, "y": 4.0, "yaw": 0.0, "vx": 0.0, "vy": 0.0, "wz": 0.0, "last_cmd": 0.0}
    state = dict(start)
    lock = threading.Lock()

    if clock_rate:
        from rosgraph_msgs.msg import Clock
        clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)

        def run_clock():
            t, token, wall = 1000.0, None, time.time()
            while not rospy.is_shutdown():
                time.sleep(0.005)
                now = time.time()
                dt, wall = now - wall, now
                words = []
                if clock_file and os.path.exists(clock_file):
                    with open(clock_file) as f:
                        words = f.read().split()
                if words[:1] == ["restart"] and words[1:2] != [token]:
                    token = words[1] if len(words) > 1 else ""
                    t = 1000.0
                    with lock:
                        state.update(start)
                elif "pause" not in words:
                    t += dt * clock_rate
                clock_pub.publish(Clock(clock=rospy.Time.from_sec(t)))

        threading.Thread(target=run_clock, daemon=True).start()
        while not rospy.is_shutdown() and rospy.Time.now().is_zero():
            time.sleep(0.01)

    def on_cmd(msg):
        with lock:
            state["vx"], state["vy"], state["wz"] = msg.linear.x, msg.linear.y, msg.angular.z
            state["last_cmd"] = rospy.get_time()

    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=1)
    map_pub = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
    odom_pub = rospy.Publisher("odom", Odometry, queue_size=5)
    scan_pub = rospy.Publisher("scan", LaserScan, queue_size=5)
    br = tf2_ros.TransformBroadcaster()
    sbr = tf2_ros.StaticTransformBroadcaster()

    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.header.stamp = rospy.Time.now()
    m.info.resolution = RES
    m.info.width, m.info.height = W, H
    m.info.origin.orientation.w = 1.0
    m.data = grid
    if not no_map:
        map_pub.publish(m)

    statics = []
    links = (("base_link", "base_laser", 0.1),) if no_map else (("map", "odom", 0.0), ("base_link", "base_laser", 0.1))
    for parent, child, x in links:
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = parent, child
        t.transform.translation.x = x
        t.transform.rotation.w = 1.0
        statics.append(t)
    sbr.sendTransform(statics)

    def occupied(x, y):
        cx, cy = int(x / RES), int(y / RES)
        if cx < 0 or cy < 0 or cx >= W or cy >= H:
            return True
        return grid[cy * W + cx] == 100

    rate = rospy.Rate(20)
    tick = 0
    last = rospy.get_time()
    while not rospy.is_shutdown():
        now = rospy.get_time()
        dt = max(0.0, min(now - last, 0.2))
        last = now
        with lock:
            if now < state["last_cmd"]:  # time went back (restarted)
                state["last_cmd"] = now - 1.0
            if now - state["last_cmd"] > 0.5:  # a base stops without fresh commands
                state["vx"] = state["vy"] = state["wz"] = 0.0
            c, s = math.cos(state["yaw"]), math.sin(state["yaw"])
            nx = state["x"] + (c * state["vx"] - s * state["vy"]) * dt
            ny = state["y"] + (s * state["vx"] + c * state["vy"]) * dt
            if not occupied(nx, ny):
                state["x"], state["y"] = nx, ny
            state["yaw"] = math.atan2(math.sin(state["yaw"] + state["wz"] * dt), math.cos(state["yaw"] + state["wz"] * dt))
            x, y, yaw = state["x"], state["y"], state["yaw"]
            vx, vy, wz = state["vx"], state["vy"], state["wz"]
        stalled = set()
        if stall_file and os.path.exists(stall_file):
            with open(stall_file) as f:
                stalled = set(f.read().split())
        stamp = rospy.Time.now()
        t = TransformStamped()
        t.header.stamp = stamp
        t.header.frame_id, t.child_frame_id = "odom", "base_link"
        t.transform.translation.x, t.transform.translation.y = x, y
        t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        if "tf" not in stalled:
            br.sendTransform(t)
        o = Odometry()
        o.header.stamp = stamp
        o.header.frame_id, o.child_frame_id = "odom", "base_link"
        o.pose.pose.position.x, o.pose.pose.position.y = x, y
        o.pose.pose.orientation = t.transform.rotation
        o.twist.twist.linear.x, o.twist.twist.linear.y, o.twist.twist.angular.z = vx, vy, wz
        if "odom" not in stalled:
            odom_pub.publish(o)
        if tick % 2 == 0 and "scan" not in stalled:
            sc = LaserScan()
            sc.header.stamp = stamp
            sc.header.frame_id = "base_laser"
            sc.angle_min, sc.angle_max = -2.356, 2.356
            n = beams
            sc.angle_increment = (sc.angle_max - sc.angle_min) / (n - 1)
            sc.range_min, sc.range_max = 0.05, 6.0
            lx, ly = x + 0.1 * math.cos(yaw), y + 0.1 * math.sin(yaw)
            ranges = []
            for i in range(n):
                a = yaw + sc.angle_min + i * sc.angle_increment
                ca, sa = math.cos(a), math.sin(a)
                r = 0.0
                hit = float("inf")
                while r < sc.range_max:
                    r += RES * 0.7
                    if occupied(lx + r * ca, ly + r * sa):
                        hit = r
                        break
                ranges.append(hit)
            sc.ranges = ranges
            scan_pub.publish(sc)
        if pose_file and tick % 20 == 0:
            with open(pose_file, "w") as f:
                f.write("%f %f %f\n" % (x, y, yaw))
        tick += 1
        try:
            rate.sleep()
        except rospy.exceptions.ROSTimeMovedBackwardsException:
            rate = rospy.Rate(20)
            last = rospy.get_time()
    if pose_file:
        with open(pose_file, "w") as f:
            f.write("%f %f %f\n" % (state["x"], state["y"], state["yaw"]))


if __name__ == "__main__":
    main()
