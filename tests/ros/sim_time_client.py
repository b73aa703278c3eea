#!/usr/bin/python3
"""move_base on simulated time, from a real actionlib client (run with /use_sim_time true, next to
fake_robot.py --clock-rate R --clock-file FILE). Three phases, one JSON line each:

reach   - a goal, reached on simulated time: the result's stamp is simulated time;
pause   - a goal; the clock is paused for PAUSE wall seconds (more than move_base's patience and
          oscillation timeouts would allow, had time not stood still), then runs again: the goal
          still succeeds; what move_base published while time stood still is reported;
restart - a goal; the clock jumps back (a bag played again): that goal ends, and a new goal after
          it succeeds.
Usage: sim_time_client.py CLOCK_FILE PAUSE_SECONDS"""
import json
import sys
import threading
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatusArray
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionResult, MoveBaseGoal


def goal(x, y):
    g = MoveBaseGoal()
    g.target_pose.header.frame_id = "map"
    g.target_pose.pose.position.x = x
    g.target_pose.pose.position.y = y
    g.target_pose.pose.orientation.w = 1.0
    return g


def wait_wall(client, secs):
    """Waits for the result on the wall clock (simulated time may stand still)."""
    end = time.time() + secs
    while time.time() < end:
        if client.get_state() not in (0, 1):  # PENDING, ACTIVE
            return True
        time.sleep(0.05)
    return False


def main():
    clock_file, pause = sys.argv[1], float(sys.argv[2])
    rospy.init_node("sim_time_client")
    lock = threading.Lock()
    seen = {"cmds": [], "status_stamps": [], "results": []}

    def on_cmd(m):
        with lock:
            seen["cmds"].append((time.time(), m.linear.x, m.linear.y, m.angular.z))

    def on_status(m):
        with lock:
            seen["status_stamps"].append((time.time(), m.header.stamp.to_sec()))

    def on_result(m):
        with lock:
            seen["results"].append((m.header.stamp.to_sec(), m.status.status, m.status.text))

    rospy.Subscriber("cmd_vel", Twist, on_cmd)
    rospy.Subscriber("move_base/status", GoalStatusArray, on_status)
    rospy.Subscriber("move_base/result", MoveBaseActionResult, on_result)
    c = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    t0 = time.time()
    while not c.wait_for_server(rospy.Duration(1.0)):
        if time.time() - t0 > 60:
            print(json.dumps({"phase": "start", "error": "no action server"}), flush=True)
            return

    # reach
    sim0, wall0 = rospy.get_time(), time.time()
    c.send_goal(goal(8.0, 4.0))
    done = wait_wall(c, 120)
    with lock:
        res = list(seen["results"])
    print(json.dumps({"phase": "reach", "done": done, "state": c.get_state(), "text": c.get_goal_status_text(),
                      "sim_start": sim0, "sim_end": rospy.get_time(), "wall": time.time() - wall0,
                      "result_stamp": res[-1][0] if res else None}), flush=True)

    # pause
    c.send_goal(goal(2.5, 6.5))
    time.sleep(1.5)
    with open(clock_file, "w") as f:
        f.write("pause")
    paused_at = time.time()
    sim_paused = rospy.get_time()
    time.sleep(pause)
    with lock:
        held_cmds = [x for x in seen["cmds"] if x[0] > paused_at + 1.0]
        stamps_in_pause = [s for (w, s) in seen["status_stamps"] if w > paused_at + 0.5]
    sim_after_pause = rospy.get_time()
    state_in_pause = c.get_state()
    with open(clock_file, "w") as f:
        f.write("run")
    done = wait_wall(c, 120)
    print(json.dumps({"phase": "pause", "done": done, "state": c.get_state(), "text": c.get_goal_status_text(),
                      "state_in_pause": state_in_pause, "sim_paused": sim_paused, "sim_after_pause": sim_after_pause,
                      "cmds_in_pause": len(held_cmds),
                      "moving_cmds_in_pause": sum(1 for x in held_cmds if abs(x[1]) + abs(x[2]) + abs(x[3]) > 1e-9),
                      "max_status_stamp_in_pause": max(stamps_in_pause) if stamps_in_pause else None}), flush=True)

    # restart
    c.send_goal(goal(8.0, 4.0))
    time.sleep(2.0)
    with open(clock_file, "w") as f:
        f.write("restart 1")
    done = wait_wall(c, 30)
    first = (done, c.get_state(), c.get_goal_status_text())
    c.send_goal(goal(3.0, 2.0))
    done = wait_wall(c, 120)
    print(json.dumps({"phase": "restart", "first_done": first[0], "first_state": first[1], "first_text": first[2],
                      "done": done, "state": c.get_state(), "text": c.get_goal_status_text(),
                      "sim_now": rospy.get_time()}), flush=True)


if __name__ == "__main__":
    main()
