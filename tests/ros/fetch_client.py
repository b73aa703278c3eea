#!/usr/bin/python3
"""Clients of ferrobase's fetch interface on real rospy, with the ferrobase_msgs classes genpy
generated (on PYTHONPATH). Prints one JSON line.

  fetch_client.py action COMMAND TIMEOUT   a real actionlib.SimpleActionClient on move_base/fetch:
                                           goal, feedback (stages in order), result
  fetch_client.py command COMMAND TIMEOUT  publishes COMMAND on move_base/command (std_msgs/String),
                                           waits for the mission to travel, cancels it on
                                           move_base/fetch/cancel, reports the result and cmd_vel
  fetch_client.py preempt COMMAND TIMEOUT SECOND
                                           as command, but instead of cancelling publishes SECOND on
                                           move_base/command, and reports both results"""
import json
import sys
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalID
from ferrobase_msgs.msg import FetchAction, FetchActionFeedback, FetchActionResult, FetchGoal
from geometry_msgs.msg import Twist
from std_msgs.msg import String


def pose(p):
    return {"frame": p.header.frame_id, "x": p.pose.position.x, "y": p.pose.position.y}


def main():
    mode, command, timeout = sys.argv[1], sys.argv[2], float(sys.argv[3])
    rospy.init_node("fetch_client_" + mode)
    if mode == "action":
        c = actionlib.SimpleActionClient("move_base/fetch", FetchAction)
        if not c.wait_for_server(rospy.Duration(30)):
            print(json.dumps({"error": "no fetch action server"}))
            return
        feedback = []
        c.send_goal(FetchGoal(command=command),
                    feedback_cb=lambda f: feedback.append({"stage": f.stage, "keypoint": f.keypoint, "text": f.text}))
        done = c.wait_for_result(rospy.Duration(timeout))
        r = c.get_result()
        out = {"done": done, "state": c.get_state(), "text": c.get_goal_status_text(), "feedback": feedback}
        if r is not None:
            out["result"] = {"success": r.success, "reason": r.reason, "object": pose(r.object_pose),
                             "approach": pose(r.approach_pose)}
        print(json.dumps(out))
    elif mode in ("command", "preempt"):
        feedback, results, cmds = [], [], []
        subs = [rospy.Subscriber("move_base/fetch/feedback", FetchActionFeedback,
                                 lambda f: feedback.append({"stage": f.feedback.stage, "text": f.feedback.text})),
                rospy.Subscriber("move_base/fetch/result", FetchActionResult,
                         lambda r: results.append({"status": r.status.status, "text": r.status.text,
                                                   "reason": r.result.reason})),
                rospy.Subscriber("cmd_vel", Twist,
                                 lambda t: cmds.append(abs(t.linear.x) + abs(t.linear.y) + abs(t.angular.z)))]
        pub = rospy.Publisher("move_base/command", String, queue_size=1, latch=True)
        cancel = rospy.Publisher("move_base/fetch/cancel", GoalID, queue_size=1)
        t0 = time.time()
        # every connection up before the command, so no feedback is missed
        while (pub.get_num_connections() == 0 or any(sub.get_num_connections() == 0 for sub in subs)) \
                and time.time() - t0 < 20:
            time.sleep(0.05)
        pub.publish(String(data=command))
        while time.time() - t0 < timeout and not results:
            if any(f["stage"] == "travel" for f in feedback):
                break
            time.sleep(0.05)
        time.sleep(1.0)  # let it drive a little
        moving = max(cmds) if cmds else 0.0
        t1 = time.time()
        if mode == "command":
            while cancel.get_num_connections() == 0 and time.time() - t0 < timeout:
                time.sleep(0.05)
            cancel.publish(GoalID())  # empty id, stamp 0: cancel everything
            while not results and time.time() - t1 < 30:
                time.sleep(0.05)
        else:
            pub.publish(String(data=sys.argv[4]))
            while len(results) < 2 and time.time() - t1 < 60:
                time.sleep(0.05)
        time.sleep(0.5)
        print(json.dumps({"feedback": feedback, "results": results, "max_cmd_before": moving,
                          "last_cmd": cmds[-1] if cmds else None}))


if __name__ == "__main__":
    main()
