#!/usr/bin/python3
"""A standing robot with a person walking past, on real rospy: tf odom->base_link (identity, 20 Hz)
and base_link->base_laser (static), zero /odom, and /scan (10 Hz, 270 degrees, 720 beams) of a wall
at x = 5 m and two legs (radius 6 cm, 30 cm apart with a gait of +-8 cm) of a person walking along
+y at x = 2.5 m, 0.5 m/s, from y = -1.5 m (at the first scan's stamp).

Modes (first argument):
  tracker  -- listens to /people (PoseArray); after 5 s of walking (the median distance of the
              nearest track to the truth over the PoseArrays with a track) sends one second of bad scans
              (all ranges NaN, a NaN angle_increment, a frame tf does not know), then walks on for
              2.5 s; prints one JSON line: the best match of a track to the truth while walking, its
              heading, and how many PoseArrays and tracks came after the bad scans.
  costmap  -- listens to /move_base/local_costmap/costmap; after 3 s prints one JSON line with the
              share of cells 0.35-0.7 m from the person that have a cost, and the most costly cell
              further than 2 m from the person and the robot.
  With --posts the scans also show two leg-sized posts standing still (the report counts the poses
  near them as near_posts); with --map a latched /map (frame map, map->odom identity) has the posts
  in it.
  external -- as costmap, but the laser does not see the person (a wall only): the person's true
              position is published as a PoseArray on /people_external (frame odom, 10 Hz)."""
import json
import math
import sys
import threading

import rospy
import tf2_ros
from geometry_msgs.msg import Pose, PoseArray, TransformStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import LaserScan

N = 720
AMIN, AMAX = -0.75 * math.pi, 0.75 * math.pi
INC = (AMAX - AMIN) / (N - 1)
LEG_R, X, V, Y0 = 0.06, 2.5, 0.5, -1.5
# With --posts: two leg-sized posts that stand still (a coat stand), (1.5, -2.5 +- 0.15).
POSTS = [(1.5, -2.35), (1.5, -2.65)]
POSTS_AT = (1.5, -2.5)


def legs(t):
    y = Y0 + V * t
    g = 0.08 * math.sin(2.0 * math.pi * t)
    return [(X, y + 0.15 + g), (X, y - 0.15 - g)]


def ranges_at(t, with_legs=True, posts=False):
    out = []
    centres = (legs(t) if with_legs else []) + (POSTS if posts else [])
    for i in range(N):
        a = AMIN + INC * i
        c, s = math.cos(a), math.sin(a)
        r = 5.0 / c if c > 1e-6 else float("inf")
        if r > 9.0:
            r = float("inf")
        for (px, py) in centres:
            tt = px * c + py * s
            d2 = px * px + py * py - tt * tt
            if tt > 0 and d2 <= LEG_R * LEG_R:
                r = min(r, tt - math.sqrt(LEG_R * LEG_R - d2))
        out.append(r)
    return out


def transform(parent, child, stamp):
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
    t.transform.rotation.w = 1.0
    return t


def main():
    args = rospy.myargv(sys.argv)
    mode, posts, with_map = args[1], "--posts" in args, "--map" in args
    rospy.init_node("walker")
    static = tf2_ros.StaticTransformBroadcaster()
    statics = [transform("base_link", "base_laser", rospy.Time.now())]
    if with_map:
        statics.append(transform("map", "odom", rospy.Time.now()))
        grid = OccupancyGrid()
        grid.header.stamp, grid.header.frame_id = rospy.Time.now(), "map"
        grid.info.resolution, grid.info.width, grid.info.height = 0.05, 200, 200
        grid.info.origin.position.x, grid.info.origin.position.y = -5.0, -5.0
        grid.info.origin.orientation.w = 1.0
        data = [0] * (200 * 200)
        for j in range(200):
            for i in range(200):
                x, y = -5.0 + (i + 0.5) * 0.05, -5.0 + (j + 0.5) * 0.05
                if any(math.hypot(x - px, y - py) <= LEG_R + 0.03 for (px, py) in POSTS):
                    data[j * 200 + i] = 100
        grid.data = data
        map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        map_pub.publish(grid)
    static.sendTransform(statics)
    br = tf2_ros.TransformBroadcaster()
    scan_pub = rospy.Publisher("/scan", LaserScan, queue_size=10)
    odom_pub = rospy.Publisher("/odom", Odometry, queue_size=10)
    external_pub = rospy.Publisher("/people_external", PoseArray, queue_size=10)
    lock = threading.Lock()
    state = {"t0": None, "phase": "walk", "best": None, "near_posts": 0, "after_bad": 0, "tracks_after_bad": 0, "costmap": None,
             "errors": []}

    def truth(stamp):
        t = stamp.to_sec() - state["t0"]
        return X, Y0 + V * t

    def on_people(m):
        with lock:
            if state["t0"] is None:
                return
            tx, ty = truth(m.header.stamp)
            state["near_posts"] += sum(1 for p in m.poses
                                       if math.hypot(p.position.x - POSTS_AT[0], p.position.y - POSTS_AT[1]) < 0.3)
            if state["phase"] == "walk":
                if m.poses:
                    state["errors"].append(min(math.hypot(p.position.x - tx, p.position.y - ty) for p in m.poses))
                for p in m.poses:
                    e = math.hypot(p.position.x - tx, p.position.y - ty)
                    q = p.orientation
                    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                    if state["best"] is None or e < state["best"]["error"]:
                        state["best"] = {"error": e, "yaw": yaw, "frame": m.header.frame_id}
            elif state["phase"] == "after":
                state["after_bad"] += 1
                state["tracks_after_bad"] += len(m.poses)

    def on_costmap(m):
        with lock:
            if state["t0"] is not None:
                state["costmap"] = m

    if mode == "tracker":
        rospy.Subscriber("/people", PoseArray, on_people)
    else:
        rospy.Subscriber("/move_base/local_costmap/costmap", OccupancyGrid, on_costmap)

    rate = rospy.Rate(10)
    start = rospy.Time.now()
    duration = 8.5 if mode == "tracker" else 3.0
    while not rospy.is_shutdown():
        now = rospy.Time.now()
        el = (now - start).to_sec()
        with lock:
            if state["t0"] is None:
                state["t0"] = now.to_sec()
            t = now.to_sec() - state["t0"]
            if mode == "tracker":
                state["phase"] = "walk" if el < 5.0 else ("bad" if el < 6.0 else "after")
            phase = state["phase"]
        if el > duration:
            break
        br.sendTransform(transform("odom", "base_link", now))
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = now, "odom", "base_link"
        odom.pose.pose.orientation.w = 1.0
        odom_pub.publish(odom)
        scan = LaserScan()
        scan.header.stamp, scan.header.frame_id = now, "base_laser"
        scan.angle_min, scan.angle_max, scan.angle_increment = AMIN, AMAX, INC
        scan.scan_time, scan.range_min, scan.range_max = 0.1, 0.05, 10.0
        scan.ranges = ranges_at(t, mode != "external", posts)
        if mode == "external":
            seen = PoseArray()
            seen.header.stamp, seen.header.frame_id = now, "odom"
            seen.poses = [Pose()]
            seen.poses[0].position.x, seen.poses[0].position.y = X, Y0 + V * t
            seen.poses[0].orientation.w = 1.0
            external_pub.publish(seen)
        if phase == "bad":
            k = int(el * 10) % 3
            if k == 0:
                scan.ranges = [float("nan")] * N
            elif k == 1:
                scan.angle_increment = float("nan")
            else:
                scan.header.frame_id = "nowhere"
        scan_pub.publish(scan)
        rate.sleep()

    with lock:
        if mode == "tracker":
            errors = sorted(state["errors"])
            median = errors[len(errors) // 2] if errors else None
            print(json.dumps({"best": state["best"], "median_error": median, "tracked": len(errors),
                              "after_bad": state["after_bad"], "near_posts": state["near_posts"],
                              "tracks_after_bad": state["tracks_after_bad"]}), flush=True)
            return
        m = state["costmap"]
        if m is None:
            print(json.dumps({"costmap": None}), flush=True)
            return
        tx, ty = truth(m.header.stamp)
        info = m.info
        ring, ring_cost, far_max = 0, 0, 0
        for j in range(info.height):
            for i in range(info.width):
                x = info.origin.position.x + (i + 0.5) * info.resolution
                y = info.origin.position.y + (j + 0.5) * info.resolution
                d = math.hypot(x - tx, y - ty)
                v = m.data[j * info.width + i]
                if 0.35 <= d <= 0.7:
                    ring += 1
                    ring_cost += 1 if v > 0 else 0
                elif d > 2.0 and math.hypot(x, y) > 0.5:
                    far_max = max(far_max, v)
        print(json.dumps({"costmap": True, "ring": ring, "ring_share": ring_cost / max(ring, 1),
                          "far_max": far_max, "person": [tx, ty], "frame": m.header.frame_id}), flush=True)


if __name__ == "__main__":
    main()
