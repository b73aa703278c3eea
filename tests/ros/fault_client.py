#!/usr/bin/python3
"""Watches /cmd_vel (a real rospy subscriber, as the base's driver is) and keeps move_base driving
through the faults tests/ros_faults.rs makes. Commands on stdin, one JSON line each in answer:
  drive    - wait for the action server, then keep a goal running: each time one ends, send the
             other end of the room; answer once the robot moves;
  mark     - note the time (the test makes a fault right after the answer);
  moving   - answer once a moving command arrives after now (30 s at most);
  stopped  - answer once a zero command has arrived after the mark (30 s at most);
  report   - answer what arrived since the mark: moving commands before the first zero, zeros in a
             row from it, whether the robot moved again after them, and the goals that ended."""
import json
import sys
import threading
import time

import actionlib
import rospy
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

lock = threading.Lock()
cmds = []  # (monotonic time, |vx| + |vy| + |wz|)
ended = []  # (monotonic time, terminal state)
ENDS = [(8.0, 4.0), (2.0, 4.0)]


def on_cmd(t):
    with lock:
        cmds.append((time.monotonic(), abs(t.linear.x) + abs(t.linear.y) + abs(t.angular.z)))


def goal(x, y):
    g = MoveBaseGoal()
    g.target_pose.header.frame_id = "map"
    g.target_pose.header.stamp = rospy.Time.now()
    g.target_pose.pose.position.x = x
    g.target_pose.pose.position.y = y
    g.target_pose.pose.orientation.w = 1.0
    return g


def keep_driving(client):
    k = 0
    while not rospy.is_shutdown():
        client.send_goal(goal(*ENDS[k % 2]))
        while not client.wait_for_result(rospy.Duration(0.5)):
            if rospy.is_shutdown():
                return
        with lock:
            ended.append((time.monotonic(), client.get_state()))
        k += 1


def wait_for(pred, timeout=30.0):
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        if pred():
            return True
        time.sleep(0.02)
    return False


def answer(**kw):
    print(json.dumps(kw), flush=True)


def main():
    rospy.init_node("fault_client", disable_signals=True)
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=1000)
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    mark = time.monotonic()
    for line in sys.stdin:
        words = line.split()
        if not words:
            continue
        now = time.monotonic()
        since = lambda t0: [c for c in cmds if c[0] >= t0]  # noqa: E731
        if words[0] == "drive":
            ok = client.wait_for_server(rospy.Duration(60))
            if ok:
                threading.Thread(target=keep_driving, args=(client,), daemon=True).start()
            moving = ok and wait_for(lambda: any(s > 0.01 for _, s in since(now)))
            answer(event="drive", server=ok, moving=moving)
        elif words[0] == "mark":
            mark = now
            answer(event="mark")
        elif words[0] == "moving":
            answer(event="moving", moving=wait_for(lambda: any(s > 0.01 for _, s in since(now))))
        elif words[0] == "stopped":
            answer(event="stopped", stopped=wait_for(lambda: any(s == 0.0 for _, s in since(mark))))
        elif words[0] == "report":
            with lock:
                window = since(mark)
                goals = [s for t, s in ended if t >= mark]
            first_zero = next((i for i, (_, s) in enumerate(window) if s == 0.0), None)
            zeros = 0
            if first_zero is not None:
                for _, s in window[first_zero:]:
                    if s != 0.0:
                        break
                    zeros += 1
            moved_after = first_zero is not None and any(s > 0.01 for _, s in window[first_zero + zeros:])
            answer(event="report", commands=len(window), moving_before_zero=first_zero, zeros_in_a_row=zeros,
                   moved_after=moved_after, goals_ended=goals)


if __name__ == "__main__":
    main()
