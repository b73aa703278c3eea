#!/usr/bin/python3
"""A real actionlib.SimpleActionClient against move_base: goal, feedback, result; then preemption
by a second goal and a cancel. Prints one JSON line per scenario."""
import json
import sys
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionResult, MoveBaseGoal


def goal(x, y, yaw_w=1.0):
    g = MoveBaseGoal()
    g.target_pose.header.frame_id = "map"
    g.target_pose.header.stamp = rospy.Time.now()
    g.target_pose.pose.position.x = x
    g.target_pose.pose.position.y = y
    g.target_pose.pose.orientation.w = yaw_w
    return g


def main():
    scenario = sys.argv[1]
    rospy.init_node("nav_client_" + scenario)
    # With /use_sim_time, rospy's time is zero until /clock arrives; timeouts start after it.
    while not rospy.is_shutdown() and rospy.Time.now().is_zero():
        time.sleep(0.05)
    c = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    if not c.wait_for_server(rospy.Duration(30)):
        print(json.dumps({"scenario": scenario, "error": "no action server"}))
        return
    fb = []
    results = []
    rospy.Subscriber("move_base/result", MoveBaseActionResult, lambda r: results.append(r.status.status))
    t0 = time.time()
    if scenario == "reach":
        c.send_goal(goal(float(sys.argv[2]), float(sys.argv[3])), feedback_cb=lambda f: fb.append(f.base_position.pose.position.x))
        done = c.wait_for_result(rospy.Duration(float(sys.argv[4])))
        print(json.dumps({"scenario": scenario, "done": done, "state": c.get_state(), "text": c.get_goal_status_text(),
                          "feedback": len(fb), "secs": time.time() - t0}))
    elif scenario == "preempt":
        c.send_goal(goal(8.0, 1.0))
        time.sleep(2.0)
        # The simple client tracks one goal; sending a second preempts the first on the server.
        c.send_goal(goal(2.5, 6.5))
        done = c.wait_for_result(rospy.Duration(float(sys.argv[2])))
        time.sleep(0.5)
        print(json.dumps({"scenario": scenario, "done": done, "state": c.get_state(), "text": c.get_goal_status_text(),
                          "results": results}))
    elif scenario == "cancel":
        cmds = []
        rospy.Subscriber("cmd_vel", Twist, lambda t: cmds.append(abs(t.linear.x) + abs(t.linear.y) + abs(t.angular.z)))
        c.send_goal(goal(8.0, 6.5))
        time.sleep(3.0)
        moving = max(cmds) if cmds else 0.0
        c.cancel_goal()
        done = c.wait_for_result(rospy.Duration(10))
        time.sleep(0.5)
        last_cmd = cmds[-1] if cmds else None
        print(json.dumps({"scenario": scenario, "done": done, "state": c.get_state(), "preempted": GoalStatus.PREEMPTED,
                          "results": results, "max_cmd_before": moving, "last_cmd": last_cmd}))


if __name__ == "__main__":
    main()
