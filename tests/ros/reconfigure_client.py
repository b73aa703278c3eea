#!/usr/bin/python3
"""Debian's dynamic_reconfigure client against ferrobase move_base. Prints one JSON line:
the DWAPlannerROS descriptions as the client decodes them, then the results of changes:
an accepted one (and where it shows: reply, parameter server, parameter_updates), an out-of-range
one (clamped), a NaN, a sim_time clamped to 0 and an unknown planner (refused, with the reason), restore_defaults, and an
inflation_radius change on the global costmap with the number of inflated cells before and after."""
import json
import math
import threading
import time

import dynamic_reconfigure.client as drc
import rospy
from dynamic_reconfigure.msg import Config
from nav_msgs.msg import OccupancyGrid


def finite(v):
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def main():
    rospy.init_node("reconfigure_client")
    out = {}
    lock = threading.Lock()
    updates = []
    grids = []

    def on_update(m):
        with lock:
            updates.append({d.name: d.value for d in m.doubles})

    def on_grid(m):
        with lock:
            grids.append(sum(1 for v in m.data if 0 < v < 99))

    rospy.Subscriber("/move_base/DWAPlannerROS/parameter_updates", Config, on_update)
    rospy.Subscriber("/move_base/global_costmap/costmap", OccupancyGrid, on_grid)
    dwa = drc.Client("/move_base/DWAPlannerROS", timeout=60)
    out["descriptions"] = [{k: finite(p[k]) for k in ("name", "type", "default", "min", "max", "level", "edit_method")}
                           for p in dwa.get_parameter_descriptions()]
    start = dwa.get_configuration(timeout=10)
    out["start_max_vel_x"] = start["max_vel_x"]

    r = dwa.update_configuration({"max_vel_x": 0.3})
    out["reply_max_vel_x"] = r["max_vel_x"]
    out["server_max_vel_x"] = rospy.get_param("/move_base/DWAPlannerROS/max_vel_x")
    time.sleep(1.0)
    with lock:
        out["updates_max_vel_x"] = [u.get("max_vel_x") for u in updates]

    out["clamped_vx_samples"] = dwa.update_configuration({"vx_samples": -3})["vx_samples"]
    try:  # clamped to the .cfg's minimum 0, which the planner cannot run with
        dwa.update_configuration({"sim_time": -4.0})
        out["sim_time"] = "accepted"
    except Exception as e:
        out["sim_time"] = str(e.__context__ or e)
    try:
        dwa.update_configuration({"max_vel_x": float("nan")})
        out["nan"] = "accepted"
    except Exception as e:  # the service fails with the reason
        out["nan"] = str(e.__context__ or e)
    out["after_nan_max_vel_x"] = dwa.get_configuration(timeout=10)["max_vel_x"]
    restored = dwa.update_configuration({"restore_defaults": True})
    out["restored_max_vel_x"] = restored["max_vel_x"]
    out["restored_flag"] = restored["restore_defaults"]

    mb = drc.Client("/move_base", timeout=30)
    try:
        mb.update_configuration({"base_local_planner": "nope/NoSuchPlanner"})
        out["bad_planner"] = "accepted"
    except Exception as e:
        out["bad_planner"] = str(e.__context__ or e)
    out["planner_after"] = mb.get_configuration(timeout=10)["base_local_planner"]
    out["patience"] = mb.update_configuration({"planner_patience": 7.5})["planner_patience"]

    gc = drc.Client("/move_base/global_costmap", timeout=30)
    gc.update_configuration({"publish_frequency": 2.0})
    t0 = time.time()
    while time.time() - t0 < 30:
        with lock:
            if len(grids) >= 2:
                break
        time.sleep(0.1)
    with lock:
        out["inflated_before"] = grids[-1] if grids else None
        n = len(grids)
    infl = drc.Client("/move_base/global_costmap/inflation_layer", timeout=30)
    out["inflation_radius"] = infl.update_configuration({"inflation_radius": 1.0})["inflation_radius"]
    t0 = time.time()
    while time.time() - t0 < 30:
        with lock:
            if len(grids) > n + 2:
                break
        time.sleep(0.1)
    with lock:
        out["inflated_after"] = grids[-1] if grids else None
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
