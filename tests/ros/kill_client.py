#!/usr/bin/python3
"""Watches /cmd_vel (a real rospy subscriber, as the base's driver is) across move_base processes
that the test ends while they drive. Commands on stdin, one JSON line each in answer:
  go X Y   - wait for the move_base action server, send a goal, answer once the robot moves;
  ended    - (after the test ended the process) wait 1 s, answer the last command received and
             whether any moving command came after the last zero."""
import json
import sys
import threading
import time

import actionlib
import rospy
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

lock = threading.Lock()
cmds = []


def on_cmd(t):
    with lock:
        cmds.append((time.monotonic(), abs(t.linear.x) + abs(t.linear.y) + abs(t.angular.z)))


def main():
    rospy.init_node("kill_client")
    rospy.Subscriber("cmd_vel", Twist, on_cmd)
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    for line in sys.stdin:
        words = line.split()
        if not words:
            continue
        if words[0] == "go":
            ok = client.wait_for_server(rospy.Duration(60))
            g = MoveBaseGoal()
            g.target_pose.header.frame_id = "map"
            g.target_pose.header.stamp = rospy.Time.now()
            g.target_pose.pose.position.x = float(words[1])
            g.target_pose.pose.position.y = float(words[2])
            g.target_pose.pose.orientation.w = 1.0
            t0 = time.monotonic()
            client.send_goal(g)
            moving = False
            while ok and time.monotonic() - t0 < 30 and not moving:
                with lock:
                    moving = any(s > 0.01 for (t, s) in cmds if t >= t0)
                time.sleep(0.02)
            print(json.dumps({"event": "go", "server": ok, "moving": moving}), flush=True)
        elif words[0] == "ended":
            time.sleep(1.0)
            with lock:
                last = cmds[-1][1] if cmds else None
                zeros = [t for (t, s) in cmds if s == 0.0]
                moving_after = bool(zeros) and any(s > 0.0 for (t, s) in cmds if t > zeros[-1])
            print(json.dumps({"event": "ended", "last": last, "moving_after_zero": moving_after}), flush=True)


if __name__ == "__main__":
    main()
