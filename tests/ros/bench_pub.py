#!/usr/bin/python3
"""The rospy publisher (the baseline) of `ferrobase bench ros` (embedded in the binary; kept here
to be read and run by hand). The messages are the ones the ferrobase side publishes: a 2000x2000
nav_msgs/OccupancyGrid, a 720-beam sensor_msgs/LaserScan, a geometry_msgs/Twist.

    bench_pub.py NAME=TOPIC:KIND:QUEUE [...]     then commands on stdin, one a line:
        wait NAME TIMEOUT_S        until NAME has a subscriber; answers {"connections": n}
        paced NAME N HZ FRAME      N messages under rospy.Rate(HZ); answers {"sent": N}
        burst NAME N FRAME         N messages back to back; answers {"sent": N}
    (header.stamp = rospy.Time.now() just before each publish, frame_id = FRAME); exits at EOF.
    Prints `ready` once advertised.

    bench_pub.py serialize REPS
        no node: median genpy serialize / deserialize time of the grid, as one JSON line
        {"serialize_ms": .., "deserialize_ms": .., "bytes": ..}.
"""
import io
import json
import sys
import time

GRID_SIDE = 2000
SCAN_BEAMS = 720


def grid_msg():
    from nav_msgs.msg import OccupancyGrid

    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.info.resolution = 0.05
    m.info.width = m.info.height = GRID_SIDE
    m.info.origin.orientation.w = 1.0
    # the same cells as the ferrobase side: per row 1900 free, 50 occupied, 50 unknown
    m.data = ([0] * (GRID_SIDE - 100) + [100] * 50 + [-1] * 50) * GRID_SIDE
    return m


def scan_msg():
    import math

    from sensor_msgs.msg import LaserScan

    m = LaserScan()
    m.header.frame_id = "base_laser"
    m.angle_min, m.angle_max = -math.pi, math.pi
    m.angle_increment = 2 * math.pi / SCAN_BEAMS
    m.scan_time, m.time_increment = 1.0 / 40, 1.0 / 40 / SCAN_BEAMS
    m.range_min, m.range_max = 0.05, 30.0
    m.ranges = [1.0 + (i % 100) * 0.01 for i in range(SCAN_BEAMS)]
    m.intensities = [float(i % 7) for i in range(SCAN_BEAMS)]
    return m


def twist_msg():
    from geometry_msgs.msg import Twist

    m = Twist()
    m.linear.x, m.angular.z = 0.3, 0.1
    return m


def serialize(reps):
    from nav_msgs.msg import OccupancyGrid

    m = grid_msg()
    ser, de, data = [], [], b""
    for _ in range(reps):
        b = io.BytesIO()
        t = time.perf_counter()
        m.serialize(b)
        ser.append(time.perf_counter() - t)
        data = b.getvalue()
    for _ in range(reps):
        t = time.perf_counter()
        OccupancyGrid().deserialize(data)
        de.append(time.perf_counter() - t)
    med = lambda v: sorted(v)[len(v) // 2] * 1e3
    print(json.dumps({"serialize_ms": med(ser), "deserialize_ms": med(de), "bytes": len(data)}), flush=True)


def main():
    argv = sys.argv[1:]
    if argv and argv[0] == "serialize":
        serialize(max(1, int(argv[1]) if len(argv) > 1 else 5))
        return
    import rospy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import OccupancyGrid
    from sensor_msgs.msg import LaserScan

    kinds = {"grid": (OccupancyGrid, grid_msg), "scan": (LaserScan, scan_msg), "twist": (Twist, twist_msg)}
    rospy.init_node("ferrobase_bench_pub", anonymous=True, disable_signals=True)
    pubs = {}
    for a in rospy.myargv(sys.argv)[1:]:
        name, spec = a.split("=", 1)
        topic, kind, queue = spec.rsplit(":", 2)
        cls, make = kinds[kind]
        pubs[name] = (rospy.Publisher(topic, cls, queue_size=int(queue)), make())
    print("ready", flush=True)

    def send(pub, msg, frame):
        if hasattr(msg, "header"):
            msg.header.frame_id = frame
            msg.header.stamp = rospy.Time.now()
        pub.publish(msg)

    for line in sys.stdin:
        cmd = line.split()
        if not cmd:
            continue
        pub, msg = pubs[cmd[1]]
        if cmd[0] == "wait":
            t_end = time.time() + float(cmd[2])
            while pub.get_num_connections() < 1 and time.time() < t_end:
                time.sleep(0.01)
            reply = {"connections": pub.get_num_connections()}
        elif cmd[0] == "paced":
            n, rate, frame = int(cmd[2]), rospy.Rate(float(cmd[3])), cmd[4]
            for _ in range(n):
                send(pub, msg, frame)
                rate.sleep()
            reply = {"sent": n}
        elif cmd[0] == "burst":
            n, frame = int(cmd[2]), cmd[3]
            for _ in range(n):
                send(pub, msg, frame)
            reply = {"sent": n}
        else:
            reply = {"error": "unknown command " + cmd[0]}
        print(json.dumps(reply), flush=True)
    rospy.signal_shutdown("bench done")


if __name__ == "__main__":
    main()
