#!/usr/bin/python3
"""Stops that must reach the wheels, seen on /cmd_vel by a real rospy subscriber while a real
actionlib.SimpleActionClient drives move_base: stale scan, odometry and tf (through the fake
robot's stall file, argv[1]), a goal in a frame tf does not know, a NaN goal, and shutdown (the
test sends move_base SIGINT after the 'moving' line and answers on stdin once it has exited).
Prints one JSON line per phase."""
import json
import os
import sys
import threading
import time

import actionlib
import rospy
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionResult, MoveBaseGoal

STALL_FILE = sys.argv[1]
lock = threading.Lock()
cmds = []  # (monotonic time, |vx| + |vy| + |wz|)
results = []  # move_base/result statuses, in order


def on_cmd(t):
    with lock:
        cmds.append((time.monotonic(), abs(t.linear.x) + abs(t.linear.y) + abs(t.angular.z)))


def on_result(r):
    with lock:
        results.append(r.status.status)


def since(t0):
    with lock:
        return [c for c in cmds if c[0] >= t0]


def wait_for(pred, timeout):
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        r = pred()
        if r:
            return r
        time.sleep(0.02)
    return None


def wait_moving(timeout=30.0):
    t0 = time.monotonic()
    return wait_for(lambda: any(s > 0.01 for _, s in since(t0)), timeout) is not None


def goal(x, y, frame="map"):
    g = MoveBaseGoal()
    g.target_pose.header.frame_id = frame
    g.target_pose.header.stamp = rospy.Time.now()
    g.target_pose.pose.position.x = x
    g.target_pose.pose.position.y = y
    g.target_pose.pose.orientation.w = 1.0
    return g


def held(window):
    """The commands after the last non-zero one of `window`: how long the robot stayed stopped."""
    last_nonzero = max((i for i, c in enumerate(window) if c[1] != 0.0), default=-1)
    return window[last_nonzero + 1:]


def report(**kw):
    print(json.dumps(kw), flush=True)


def stall(what):
    with lock:
        n = len(results)
    moving = wait_moving()
    t_stall = time.monotonic()
    with open(STALL_FILE, "w") as f:
        f.write(what)
    first_zero = wait_for(lambda: any(s == 0.0 for _, s in since(t_stall)), 10.0)
    time.sleep(2.0)
    t_release = time.monotonic()
    os.remove(STALL_FILE)
    window = [c for c in since(t_stall) if c[0] < t_release]
    stopped = held(window)
    resumed = wait_moving()
    with lock:
        ended = results[n:]  # a goal that ended during the phase (it should not) says why it did not resume
    report(phase="stall_" + what, moving_before=moving, zero_seen=bool(first_zero), commands=len(window),
           zeros_to_release=len(stopped), latency=(stopped[0][0] - t_stall) if stopped else None, resumed=resumed,
           goal_results=ended)


def replace_with_bad_goal(c, phase, bad):
    moving = wait_moving()
    with lock:
        n = len(results)
    t0 = time.monotonic()
    c.send_goal(bad)
    done = c.wait_for_result(rospy.Duration(10))
    time.sleep(1.5)
    window = since(t0)
    with lock:
        new_results = results[n:]
    report(phase=phase, moving_before=moving, done=done, state=c.get_state(), text=c.get_goal_status_text(),
           results=new_results, commands=len(window), last_cmd=window[-1][1] if window else None,
           zeros_at_end=len(held(window)))


def main():
    rospy.init_node("stop_client")
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=100)
    rospy.Subscriber("move_base/result", MoveBaseActionResult, on_result)
    c = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    if not c.wait_for_server(rospy.Duration(30)):
        report(phase="error", error="no action server")
        return
    c.send_goal(goal(8.5, 6.5))
    for what in ("scan", "odom", "tf"):
        stall(what)
    replace_with_bad_goal(c, "unknown_frame", goal(8.5, 1.0, frame="ghost_frame"))
    c.send_goal(goal(8.5, 1.0))
    replace_with_bad_goal(c, "nan_goal", goal(float("nan"), 1.0))
    c.send_goal(goal(8.5, 6.5))
    moving = wait_moving()
    report(phase="moving", moving_before=moving)
    sys.stdin.readline()  # the test: move_base has exited
    time.sleep(1.0)
    with lock:
        last = cmds[-1][1] if cmds else None
    report(phase="shutdown", last_cmd=last)


if __name__ == "__main__":
    main()
