#!/usr/bin/python3
"""An RGB-D camera on the fake robot, on real rospy: a colour camera (320x240, 70 deg) and a separate
depth camera (160x120, 70 deg, 2.5 cm to the right) on a mast 0.5 m high, 0.1 m ahead of base_link,
level; their optical frames (REP 103) on /tf_static. The scene is one object, a photograph (the
object's box in it given) shown as a billboard of the object's physical width facing the camera at
a map point; it is drawn, and seen by the depth camera at its true depth, when the point is within
30 deg of the optical axis and 0.6-3.8 m away; otherwise the camera sees a background photograph
and the depth camera sees nothing in range (no readings). The robot's pose comes from /odom (the
fake robot's map->odom is the identity).

usage: fake_camera.py --photo P.ppm --box X0 X1 Y0 Y1 --background B.ppm --object X Y Z --width W
       [--color-encoding rgb8|bgr8|OTHER] [--depth-encoding 16UC1|32FC1] [--stamp-age S]
(OTHER: rgb8 bytes under another encoding name; --stamp-age: images stamped S seconds in the past,
as a driver with a stuck clock or a lagging pipeline would)"""
import math
import struct
import sys
import threading

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image

GRAY = bytes((128, 128, 128))
HFOV = math.radians(70.0)
MOUNT = (0.1, 0.0, 0.5)  # camera_link in base_link
DEPTH_Y = -0.025  # the depth camera sits 2.5 cm to the right of the colour camera


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(None, 4)  # P6 W H 255 pixels
    if parts[0] != b"P6":
        raise SystemExit("%s: not a binary PPM" % path)
    w, h = int(parts[1]), int(parts[2])
    return w, h, parts[4][: w * h * 3]


class Cam:
    def __init__(self, w, h, frame, y_offset):
        self.w, self.h, self.frame, self.y_offset = w, h, frame, y_offset
        self.fx = self.fy = 0.5 * w / math.tan(HFOV / 2)
        self.cx, self.cy = 0.5 * (w - 1), 0.5 * (h - 1)

    def info(self, stamp):
        i = CameraInfo()
        i.header.stamp, i.header.frame_id = stamp, self.frame
        i.width, i.height = self.w, self.h
        i.distortion_model = "plumb_bob"
        i.D = [0.0] * 5
        i.K = [self.fx, 0, self.cx, 0, self.fy, self.cy, 0, 0, 1]
        i.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
        i.P = [self.fx, 0, self.cx, 0, 0, self.fy, self.cy, 0, 0, 0, 1, 0]
        return i

    def see(self, pose, obj):
        """(optical x, optical y, z) of the object point for a robot at pose (x, y, yaw)."""
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        cx = x + c * MOUNT[0] - s * (MOUNT[1] + self.y_offset)
        cy = y + s * MOUNT[0] + c * (MOUNT[1] + self.y_offset)
        dx, dy = obj[0] - cx, obj[1] - cy
        fwd, left = c * dx + s * dy, -s * dx + c * dy
        return -left, -(obj[2] - MOUNT[2]), fwd


def main():
    a = rospy.myargv(sys.argv)
    arg = lambda k, d=None: a[a.index(k) + 1] if k in a else d
    box = [float(v) for v in a[a.index("--box") + 1: a.index("--box") + 5]]
    obj = [float(v) for v in a[a.index("--object") + 1: a.index("--object") + 4]]
    width_m = float(arg("--width", "0.6"))
    color_enc, depth_enc = arg("--color-encoding", "rgb8"), arg("--depth-encoding", "16UC1")
    stamp_age = rospy.Duration.from_sec(float(arg("--stamp-age", "0")))
    pw, ph, photo = read_ppm(arg("--photo"))
    bw, bh, back = read_ppm(arg("--background"))
    rospy.init_node("fake_camera")
    color = Cam(320, 240, "camera_color_optical_frame", 0.0)
    depth = Cam(160, 120, "camera_depth_optical_frame", DEPTH_Y)

    pose = {"p": None}
    lock = threading.Lock()

    def on_odom(m):
        q = m.pose.pose.orientation
        with lock:
            pose["p"] = (m.pose.pose.position.x, m.pose.pose.position.y,
                         2 * math.atan2(q.z, q.w), m.header.stamp)

    rospy.Subscriber("odom", Odometry, on_odom, queue_size=1)
    pubs = {k: rospy.Publisher("camera/%s/image_raw" % k, Image, queue_size=1) for k in ("color", "depth")}
    infos = {k: rospy.Publisher("camera/%s/camera_info" % k, CameraInfo, queue_size=1) for k in ("color", "depth")}

    # optical frame: z forward, x right, y down = rpy(-90, 0, -90) from camera_link
    statics = []
    for child, parent, xyz, q in (
        ("camera_link", "base_link", MOUNT, (0, 0, 0, 1)),
        ("camera_color_optical_frame", "camera_link", (0, 0, 0), (-0.5, 0.5, -0.5, 0.5)),
        ("camera_depth_optical_frame", "camera_link", (0, DEPTH_Y, 0), (-0.5, 0.5, -0.5, 0.5)),
    ):
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = parent, child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = xyz
        (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w) = q
        statics.append(t)
    tf2_ros.StaticTransformBroadcaster().sendTransform(statics)

    # the object's box in photo pixels, and its centre
    bx0, bx1, by0, by1 = box[0] * pw, box[1] * pw, box[2] * ph, box[3] * ph
    bcx, bcy = 0.5 * (bx0 + bx1), 0.5 * (by0 + by1)

    def visible(cam, p):
        x, y, z = cam.see(p, obj)
        return 0.6 <= z <= 3.8 and abs(x / z) <= math.tan(math.radians(30)), (x, y, z)

    def render_color(p):
        vis, (x, y, z) = visible(color, p)
        if vis:
            src, sw, sh = photo, pw, ph
            s = color.fx * width_m / z / (bx1 - bx0)  # output pixels per photo pixel
            u0, v0 = color.fx * x / z + color.cx, color.fy * y / z + color.cy
            ox, oy = bcx, bcy
        else:
            src, sw, sh = back, bw, bh
            s = max(color.w / bw, color.h / bh)
            u0, v0, ox, oy = color.cx, color.cy, 0.5 * bw, 0.5 * bh
        cols = []
        for u in range(color.w):
            px = int(math.floor((u - u0) / s + ox))
            cols.append(px if 0 <= px < sw else -1)
        rows = []
        for v in range(color.h):
            py = int(math.floor((v - v0) / s + oy))
            if not 0 <= py < sh:
                rows.append(GRAY * color.w)
                continue
            base = py * sw * 3
            row = src[base: base + sw * 3]
            rows.append(b"".join(row[3 * c: 3 * c + 3] if c >= 0 else GRAY for c in cols))
        data = b"".join(rows)
        if color_enc == "bgr8":
            b = bytearray(data)
            b[0::3], b[2::3] = data[2::3], data[0::3]
            data = bytes(b)
        return data

    def render_depth(p):
        vis, (x, y, z) = visible(depth, p)
        zero = struct.pack("<H", 0) if depth_enc == "16UC1" else struct.pack("<f", float("nan"))
        rows = [zero * depth.w] * depth.h
        if vis:
            value = struct.pack("<H", int(round(z * 1000))) if depth_enc == "16UC1" else struct.pack("<f", z)
            s = depth.fx * width_m / z / (bx1 - bx0)
            u0, v0 = depth.fx * x / z + depth.cx, depth.fy * y / z + depth.cy
            ua, ub = u0 + (bx0 - bcx) * s, u0 + (bx1 - bcx) * s
            va, vb = v0 + (by0 - bcy) * s, v0 + (by1 - bcy) * s
            cols = [ua <= u < ub for u in range(depth.w)]
            row = b"".join(value if c else zero for c in cols)
            rows = [row if va <= v < vb else zero * depth.w for v in range(depth.h)]
        return b"".join(rows)

    rate = rospy.Rate(4)
    while not rospy.is_shutdown():
        with lock:
            p = pose["p"]
        if p is None:
            rate.sleep()
            continue
        stamp = p[3] - stamp_age
        for key, cam, enc, bpp, render in (("color", color, color_enc, 3, render_color),
                                           ("depth", depth, depth_enc, 2 if depth_enc == "16UC1" else 4,
                                            render_depth)):
            img = Image()
            img.header.stamp, img.header.frame_id = stamp, cam.frame
            img.width, img.height, img.encoding = cam.w, cam.h, enc
            img.is_bigendian, img.step = 0, cam.w * bpp
            img.data = render(p[:3])
            infos[key].publish(cam.info(stamp))
            pubs[key].publish(img)
        rate.sleep()


if __name__ == "__main__":
    main()
