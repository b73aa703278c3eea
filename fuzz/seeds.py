#!/usr/bin/python3
"""Writes the seed corpus under fuzz/corpus/<target>/ (run with Debian's /usr/bin/python3, which has
rospy's message classes). The seeds are committed; run again only to change them."""
import collections, io, os, pickle, struct, sys, types, zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def put(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# XML-RPC documents.
put("xmlrpc", "register_publisher", """<?xml version="1.0"?><methodCall><methodName>registerPublisher</methodName>
<params><param><value><string>/move_base</string></value></param><param><value>/cmd_vel</value></param>
<param><value><string>geometry_msgs/Twist</string></value></param><param><value><string>http://h:1/</string></value></param></params></methodCall>""")
put("xmlrpc", "response", """<?xml version="1.0"?><methodResponse><params><param><value><array><data>
<value><i4>1</i4></value><value><string>ok</string></value><value><array><data><value>http://a:2/</value></data></array></value>
</data></array></value></param></params></methodResponse>""")
put("xmlrpc", "fault", """<methodResponse><fault><value><struct><member><name>faultCode</name><value><int>-1</int></value></member>
<member><name>faultString</name><value><string>no &amp; &lt;way&gt; &#65;</string></value></member></struct></value></fault></methodResponse>""")
put("xmlrpc", "values", """<methodCall><methodName>system.multicall</methodName><params><param><value><array><data>
<value><struct><member><name>methodName</name><value>getPid</value></member><member><name>params</name><value><array><data>
<value><double>-1.5e3</double></value><value><boolean>1</boolean></value><value><base64>aGVsbG8=</base64></value>
<value><dateTime.iso8601>19980717T14:08:55</dateTime.iso8601></value><value><i8>9000000000</i8></value><value><nil/></value>
</data></array></value></member></struct></value></data></array></value></param></params></methodCall>""")

# HTTP request heads.
put("http_head", "post", "POST /RPC2 HTTP/1.1\r\nHost: localhost:11311\r\nContent-Type: text/xml\r\nContent-Length: 120\r\n\r\n<?xml")
put("http_head", "chunked", "\r\nPOST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\nExpect: 100-continue\r\nConnection: keep-alive\r\n\r\n")
put("http_head", "http10", "POST / HTTP/1.0\nContent-Length: 0\nX-Folded: a\n  b\n\n")
put("http_head", "get", "GET / HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\n")


def header(fields):
    body = b"".join(struct.pack("<I", len(f)) + f for f in (("%s=%s" % kv).encode() for kv in fields))
    return struct.pack("<I", len(body)) + body


sub = header([("callerid", "/move_base"), ("topic", "/scan"), ("md5sum", "90c7ef2dc6895d81024acba2ac42f369"),
              ("type", "sensor_msgs/LaserScan"), ("tcp_nodelay", "1")])
put("tcpros", "subscriber_header", sub[4:])
put("tcpros", "header_and_frames", sub + struct.pack("<I", 3) + b"abc" + struct.pack("<I", 0))
put("tcpros", "service_header", header([("callerid", "/c"), ("service", "/move_base/make_plan"), ("md5sum", "*"), ("persistent", "1")]))

# ROS messages, serialised by genpy; the first byte picks the type (targets.rs).
sys.path.insert(0, "/usr/lib/python3/dist-packages")
import genpy  # noqa: E402
from sensor_msgs.msg import LaserScan, PointCloud2, PointField, Image, CameraInfo  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402
from geometry_msgs.msg import TransformStamped, PoseStamped, PoseWithCovarianceStamped, Polygon, Point32, Twist  # noqa: E402
from nav_msgs.msg import Odometry, OccupancyGrid, Path  # noqa: E402
from map_msgs.msg import OccupancyGridUpdate  # noqa: E402
from move_base_msgs.msg import MoveBaseActionGoal  # noqa: E402
from actionlib_msgs.msg import GoalID, GoalStatusArray, GoalStatus  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import String, Float32MultiArray  # noqa: E402


def ser(m):
    b = io.BytesIO()
    m.serialize(b)
    return b.getvalue()


scan = LaserScan(angle_min=-1.5, angle_max=1.5, angle_increment=0.5, range_min=0.1, range_max=8.0,
                 ranges=[1.0, float("nan"), float("inf"), 0.05, 3.0, 9.0, 2.0])
scan.header.frame_id = "base_laser"
pts = struct.pack("<9f", 1, 0, 0.2, 2, 1, 0.1, float("nan"), 0, 0)
cloud = PointCloud2(height=1, width=3, point_step=12, row_step=36, data=pts, is_dense=False,
                    fields=[PointField("x", 0, 7, 1), PointField("y", 4, 7, 1), PointField("z", 8, 7, 1)])
t1 = TransformStamped(child_frame_id="odom")
t1.header.frame_id = "map"
t1.transform.rotation.w = 1.0
t2 = TransformStamped(child_frame_id="base_link")
t2.header.frame_id = "odom"
t2.header.stamp = genpy.Time(100, 0)
t2.transform.translation.x = 1.0
t2.transform.rotation.z, t2.transform.rotation.w = 0.6, 0.8
grid = OccupancyGrid(data=[0, 100, -1, 50])
grid.info.width, grid.info.height, grid.info.resolution = 2, 2, 0.05
goal = MoveBaseActionGoal()
goal.goal.target_pose.header.frame_id = "map"
goal.goal.target_pose.pose.position.x = 2.0
goal.goal.target_pose.pose.orientation.w = 1.0
goal.goal_id.id = "g1"
for pick, m in [(0, scan), (1, cloud), (2, TFMessage([t1, t2])), (3, Odometry()), (4, grid),
                (5, OccupancyGridUpdate(x=1, y=1, width=1, height=1, data=[100])), (6, goal),
                (7, GoalID(id="g1")), (8, GoalStatusArray(status_list=[GoalStatus(status=1)])), (9, PoseStamped()),
                (10, PoseWithCovarianceStamped()), (11, Polygon([Point32(0.3, 0.3, 0), Point32(-0.3, 0.3, 0)])),
                (12, Twist()), (13, Image(height=1, width=2, encoding="mono8", step=2, data=b"\x00\xff")),
                (14, CameraInfo()), (15, Path(poses=[PoseStamped()])), (19, Clock()), (21, String("fetch a cup")),
                (22, Float32MultiArray(data=[1.0, 2.0]))]:
    put("ros_msgs", "%02d_%s" % (pick, type(m).__name__), bytes([pick]) + ser(m))

# A legacy torch.save file with one 2x2 float tensor, pickled through stand-ins for torch's globals.
torch = types.ModuleType("torch")
utils = types.ModuleType("torch._utils")
sys.modules["torch"], sys.modules["torch._utils"] = torch, utils


class FloatStorage:
    pass


FloatStorage.__module__, FloatStorage.__qualname__ = "torch", "FloatStorage"
torch.FloatStorage = FloatStorage


def _rebuild_tensor_v2(*a):
    pass


_rebuild_tensor_v2.__module__ = "torch._utils"
utils._rebuild_tensor_v2 = _rebuild_tensor_v2


class Tensor:
    def __reduce__(self):
        return (_rebuild_tensor_v2, (Storage(), 0, (2, 2), (2, 1), False, collections.OrderedDict()))


class Storage:
    pass


class P(pickle.Pickler):
    def persistent_id(self, obj):
        if isinstance(obj, Storage):
            return ("storage", FloatStorage, "0", "cpu", 4, None)
        return None


out = io.BytesIO()
for obj in [0x1950a86a20f9469cfc6c, 1001, {"protocol_version": 1001, "little_endian": True,
                                           "type_sizes": {"short": 2, "int": 4, "long": 4}}]:
    pickle.dump(obj, out, protocol=2)
P(out, protocol=2).dump(collections.OrderedDict([("w", Tensor())]))
pickle.dump(["0"], out, protocol=2)
out.write(struct.pack("<q", 4) + struct.pack("<4f", 1, 2, 3, 4))
put("pth", "one_tensor", out.getvalue())

# rosparam and map YAML.
for rel in ["launch/params/costmap_common_params.yaml", "launch/params/global_costmap_params.yaml",
            "launch/params/local_costmap_params.yaml", "maps/lab.yaml"]:
    with open(os.path.join(ROOT, rel), "rb") as f:
        put("rosyaml", os.path.basename(rel), f.read())
put("rosyaml", "anchors", "a: &x {b: [1, 2.5, true, ~, 'q']}\nc: *x\nd: *x\nplugins:\n  - {name: s, type: 'costmap_2d::StaticLayer'}\n")

# Map images: small PGMs (binary and ASCII) and PNGs (gray, gray+alpha, RGB).
put("map_image", "p5", b"P5\n# c\n4 2\n255\n" + bytes([0, 100, 205, 254, 255, 0, 50, 1]))
put("map_image", "p2", "P2\n3 2\n15\n0 5 15\n15 3 0\n")


def png(w, h, ctype, channels, rows):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    raw = b"".join(b"\x00" + r for r in rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, ctype, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


put("map_image", "png_gray", png(3, 2, 0, 1, [b"\x00\x80\xff", b"\xff\x80\x00"]))
put("map_image", "png_gray_alpha", png(2, 1, 4, 2, [b"\x00\xff\xff\x00"]))
put("map_image", "png_rgb", png(1, 2, 2, 3, [b"\x10\x20\x30", b"\xff\xff\xff"]))
