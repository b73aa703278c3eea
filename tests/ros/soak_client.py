#!/usr/bin/python3
"""The client of `ferrobase bench soak`: N goals through move_base's actionlib interface (raw
MoveBaseActionGoal / GoalID messages with this client's goal ids, so each result can be matched to
its goal), of seven kinds in a seeded order: reachable (0.5-1.5 m from the robot, in free space),
unreachable (inside the box), off the map, NaN, in an unknown frame, cancelled while driving, and
preempted by the next goal. Watches /cmd_vel as the base's driver does. argv: N SEED.
Prints 'ready', one JSON line per goal ({"goal": …}), then one summary line ({"summary": …})."""
import json
import math
import random
import sys
import threading
import time

import rospy
from actionlib_msgs.msg import GoalID
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult
from nav_msgs.msg import Odometry

KINDS = ["reachable", "unreachable", "off_map", "nan", "unknown_frame", "cancelled", "preempted"]
lock = threading.Lock()
cmds = []  # (monotonic, |vx| + |vy| + |wz|)
results = {}  # goal id -> [status, …]
pose = [2.0, 4.0]


def on_cmd(t):
    with lock:
        cmds.append((time.monotonic(), abs(t.linear.x) + abs(t.linear.y) + abs(t.angular.z)))


def on_result(r):
    with lock:
        results.setdefault(r.status.goal_id.id, []).append(r.status.status)


def on_odom(o):
    # fake_robot's odom frame is the map frame (map -> odom is the identity).
    with lock:
        pose[0], pose[1] = o.pose.pose.position.x, o.pose.pose.position.y


def free(x, y):
    return 0.6 < x < 9.4 and 0.6 < y < 7.4 and not (4.0 < x < 6.0 and 2.0 < y < 6.0)


def near_goal(rng):
    with lock:
        px, py = pose
    for _ in range(100):
        a, d = rng.uniform(-math.pi, math.pi), rng.uniform(0.5, 1.5)
        x, y = px + d * math.cos(a), py + d * math.sin(a)
        if free(x, y):
            return x, y
    return 2.0, 4.0


def wait_for(pred, timeout):
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        if pred():
            return True
        time.sleep(0.01)
    return False


def main():
    n, seed = int(sys.argv[1]), int(sys.argv[2])
    rng = random.Random(seed)
    rospy.init_node("soak_client", disable_signals=True)
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=1000)
    rospy.Subscriber("move_base/result", MoveBaseActionResult, on_result, queue_size=1000)
    rospy.Subscriber("odom", Odometry, on_odom, queue_size=10)
    goal_pub = rospy.Publisher("move_base/goal", MoveBaseActionGoal, queue_size=100)
    cancel_pub = rospy.Publisher("move_base/cancel", GoalID, queue_size=100)
    # The action server is up once move_base subscribes to the goal topic and publishes results.
    ok = wait_for(lambda: goal_pub.get_num_connections() > 0 and cancel_pub.get_num_connections() > 0, 120)
    time.sleep(1.0)
    print("ready" if ok else "no action server", flush=True)
    if not ok:
        return
    sent = []
    stop_violations = 0
    t_start = time.monotonic()
    active_intervals = []

    def send(gid, x, y, frame="map"):
        g = MoveBaseActionGoal()
        g.header.stamp = rospy.Time.now()
        g.goal_id.id = gid
        g.goal_id.stamp = g.header.stamp
        g.goal.target_pose.header.frame_id = frame
        g.goal.target_pose.header.stamp = rospy.Time(0)
        g.goal.target_pose.pose.position.x = x
        g.goal.target_pose.pose.position.y = y
        g.goal.target_pose.pose.orientation.w = 1.0
        goal_pub.publish(g)
        sent.append(gid)

    def moving_since(t0):
        with lock:
            return any(s > 0.01 for t, s in cmds if t >= t0)

    for k in range(n):
        kind = KINDS[rng.randrange(len(KINDS))] if k >= len(KINDS) else KINDS[k]
        gid = "soak-%d-%d" % (seed, k)
        t0 = time.monotonic()
        if kind == "reachable":
            send(gid, *near_goal(rng))
        elif kind == "unreachable":
            send(gid, 5.0, 4.0)
        elif kind == "off_map":
            send(gid, 50.0, -30.0)
        elif kind == "nan":
            send(gid, float("nan"), 1.0)
        elif kind == "unknown_frame":
            send(gid, 3.0, 3.0, frame="ghost_frame")
        elif kind in ("cancelled", "preempted"):
            send(gid, *near_goal(rng))
            wait_for(lambda: moving_since(t0), 5.0)
            if kind == "cancelled":
                cancel_pub.publish(GoalID(id=gid))
            else:
                send(gid + "-next", *near_goal(rng))
        ids = [gid, gid + "-next"] if kind == "preempted" else [gid]
        done = wait_for(lambda: all(i in results for i in ids), 60.0)
        with lock:
            ended_at = time.monotonic()
            window = [c for c in cmds if t0 <= c[0] <= ended_at]
        active_intervals.extend(b[0] - a[0] for a, b in zip(window, window[1:]))
        was_moving = any(s > 0.01 for _, s in window[-3:])
        # The robot must be stopped once the goal has ended: the last command is zero.
        time.sleep(0.5)
        with lock:
            last = cmds[-1][1] if cmds else 0.0
            status = {i: results.get(i) for i in ids}
        stopped = last == 0.0
        if not stopped:
            stop_violations += 1
        print(json.dumps({"goal": k, "kind": kind, "done": done, "status": status,
                          "ended_while_moving": was_moving, "stopped_after": stopped}), flush=True)
    time.sleep(2.0)
    with lock:
        counts = {i: len(results.get(i, [])) for i in sent}
    intervals = sorted(active_intervals)

    def pct(q):
        return intervals[min(len(intervals) - 1, int(q * len(intervals)))] if intervals else None

    print(json.dumps({"summary": True, "goals": len(sent), "without_result": sum(1 for c in counts.values() if c == 0),
                      "with_several_results": sum(1 for c in counts.values() if c > 1),
                      "not_stopped_after_end": stop_violations, "cmd_period_p50_s": pct(0.5),
                      "cmd_period_p99_s": pct(0.99), "cmd_periods": len(intervals),
                      "seconds": time.monotonic() - t_start}), flush=True)


if __name__ == "__main__":
    main()
