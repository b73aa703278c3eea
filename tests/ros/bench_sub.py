#!/usr/bin/python3
"""The rospy subscriber of `ferrobase bench ros` (embedded in the binary; kept here to be read and
run by hand).

    bench_sub.py TOPIC:KIND [TOPIC:KIND ...]      KIND is grid, scan or twist

Subscribes to every TOPIC (tcp_nodelay, as the ferrobase subscriber asks for) and prints one JSON
line per message on stdout, flushed:

    {"topic": "/t", "frame": "<header.frame_id>", "stamp": <header.stamp, s>, "recv": <time.time()>}

`recv` is the wall time at the start of the callback, i.e. after rospy has read and deserialised
the message (what a rospy node sees). Prints `ready` once subscribed and exits when stdin closes.
"""
import sys
import threading
import time

import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan

KINDS = {"grid": OccupancyGrid, "scan": LaserScan, "twist": Twist}


def main():
    specs = [a.rsplit(":", 1) for a in rospy.myargv(sys.argv)[1:]]
    rospy.init_node("ferrobase_bench_sub", anonymous=True, disable_signals=True)
    lock = threading.Lock()

    def callback(topic):
        def cb(msg):
            recv = time.time()
            if hasattr(msg, "header"):
                frame, stamp = msg.header.frame_id, msg.header.stamp.secs + msg.header.stamp.nsecs * 1e-9
            else:
                frame, stamp = "", recv
            line = '{"topic":"%s","frame":"%s","stamp":%.9f,"recv":%.9f}\n' % (topic, frame, stamp, recv)
            with lock:
                sys.stdout.write(line)
                sys.stdout.flush()

        return cb

    subs = [rospy.Subscriber(t, KINDS[k], callback(t), tcp_nodelay=True) for t, k in specs]
    print("ready", flush=True)
    sys.stdin.read()
    for s in subs:
        s.unregister()
    rospy.signal_shutdown("bench done")


if __name__ == "__main__":
    main()
