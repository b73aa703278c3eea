#!/usr/bin/python3
"""Two static layers on two topics, on real rospy: a building map on /map and a keep-out mask on
/keepout (latched), the robot's pose on /tf_static, then OccupancyGridUpdates on /keepout_updates
(one that fits, one outside the grid, one that fits again). Watches
/move_base/global_costmap/costmap and prints one JSON line: what the published costmap showed at
each step, and the last costmap's data (to compare with the library's)."""
import json
import sys
import time

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid

W, H, RES = 100, 80, 0.05
WALL_X = 60
SOFT = (20, 50)  # a 5x5 patch of the mask at 50: trinary_costmap false scales it
UPDATE = (10, 10)  # a 5x5 patch the first update makes lethal
LATE = (30, 30)  # a 2x2 patch the update after the refused one makes lethal


def grid(data):
    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.header.stamp = rospy.Time.now()
    m.info.resolution = RES
    m.info.width, m.info.height = W, H
    m.info.origin.orientation.w = 1.0
    m.data = data
    return m


def update(x, y, w, h, v):
    u = OccupancyGridUpdate()
    u.header.frame_id = "map"
    u.header.stamp = rospy.Time.now()
    u.x, u.y, u.width, u.height = x, y, w, h
    u.data = [v] * (w * h)
    return u


def main():
    rospy.init_node("two_maps")
    building = [0] * (W * H)
    for y in range(10, 70):
        building[y * W + WALL_X] = 100
    mask = [0] * (W * H)
    for y in range(SOFT[1], SOFT[1] + 5):
        for x in range(SOFT[0], SOFT[0] + 5):
            mask[y * W + x] = 50

    tfb = tf2_ros.StaticTransformBroadcaster()
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = "map", "base_link"
    t.header.stamp = rospy.Time.now()
    t.transform.translation.x, t.transform.translation.y = 1.0, 1.0
    t.transform.rotation.w = 1.0
    tfb.sendTransform(t)

    map_pub = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
    mask_pub = rospy.Publisher("keepout", OccupancyGrid, queue_size=1, latch=True)
    upd_pub = rospy.Publisher("keepout_updates", OccupancyGridUpdate, queue_size=10)
    map_pub.publish(grid(building))
    mask_pub.publish(grid(mask))

    last = {}

    def on_costmap(m):
        last["m"] = m

    rospy.Subscriber("/move_base/global_costmap/costmap", OccupancyGrid, on_costmap)

    def cell(x, y):
        m = last.get("m")
        if m is None or m.info.width != W or m.info.height != H:
            return None
        return m.data[y * W + x]

    def wait_for(pred, timeout=30.0):
        t0 = time.time()
        while time.time() - t0 < timeout and not rospy.is_shutdown():
            if pred():
                return True
            time.sleep(0.05)
        return False

    out = {}
    out["both_maps"] = wait_for(lambda: cell(WALL_X, 40) == 100 and cell(SOFT[0] + 2, SOFT[1] + 2) not in (None, 0))
    out["wall"] = cell(WALL_X, 40)
    out["soft"] = cell(SOFT[0] + 2, SOFT[1] + 2)
    out["before_update"] = cell(UPDATE[0] + 2, UPDATE[1] + 2)
    while upd_pub.get_num_connections() == 0 and not rospy.is_shutdown():
        time.sleep(0.05)
    upd_pub.publish(update(UPDATE[0], UPDATE[1], 5, 5, 100))
    out["update_shown"] = wait_for(lambda: cell(UPDATE[0] + 2, UPDATE[1] + 2) == 100)
    upd_pub.publish(update(W - 2, 0, 5, 1, 100))  # runs 3 columns past the grid
    time.sleep(0.5)
    upd_pub.publish(update(LATE[0], LATE[1], 2, 2, 100))
    out["late_update_shown"] = wait_for(lambda: cell(LATE[0], LATE[1]) == 100)
    out["edge_after_refused"] = cell(W - 1, 0)
    time.sleep(0.5)
    out["data"] = list(last["m"].data) if "m" in last else []
    print(json.dumps(out))


if __name__ == "__main__":
    main()
    sys.exit(0)
