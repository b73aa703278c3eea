//! Interop of ferrobase's ROS 1 message types with Debian's ROS 1 Python message classes (genpy):
//! every md5sum and full definition equals the class's `_md5sum` / `_full_text`, the vendored
//! `msg/` files are verbatim copies of the installed ones, and sample messages serialise to
//! exactly the bytes genpy produces and decode back from them.
//!
//! Needs Debian's ROS 1 Python packages under `/usr/bin/python3` (`scripts/setup.sh`).
#![cfg(feature = "ros1")]

use ferrobase::ros::msgs::actionlib_msgs::*;
use ferrobase::ros::msgs::ferrobase_msgs::*;
use ferrobase::ros::msgs::geometry_msgs::*;
use ferrobase::ros::msgs::map_msgs::*;
use ferrobase::ros::msgs::move_base_msgs::*;
use ferrobase::ros::msgs::nav_msgs::*;
use ferrobase::ros::msgs::sensor_msgs::*;
use ferrobase::ros::msgs::std_msgs::{self, Empty, Float32MultiArray, Header, MultiArrayDimension, MultiArrayLayout};
use ferrobase::ros::msgs::tf2_msgs::*;
use ferrobase::ros::msgs::{dynamic_reconfigure as dr, rosgraph_msgs, visualization_msgs};
use ferrobase::ros::msgs::{genmsg, std_srvs, Time};
use ferrobase::ros::{RosMessage, RosService};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Debug;
use std::process::Command;

const PYTHON: &str = "/usr/bin/python3";
const SETUP: &str = "run scripts/setup.sh (installs Debian's ROS 1 packages)";

/// Runs a Python script under Debian's python with `args`, returning its parsed JSON stdout.
fn python(script: &str, args: &[String]) -> Value {
    let probe = Command::new(PYTHON)
        .args([
            "-c",
            "import genpy, std_msgs.msg, geometry_msgs.msg, nav_msgs.srv, sensor_msgs.msg, map_msgs.msg, \
                      tf2_msgs.msg, actionlib_msgs.msg, move_base_msgs.msg, std_srvs.srv",
        ])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!("{PYTHON} lacks the ROS 1 message modules: {SETUP}\n{}", String::from_utf8_lossy(&o.stderr)),
        Err(e) => panic!("{PYTHON}: {e}: {SETUP}"),
    }
    let out = Command::new(PYTHON).arg("-c").arg(script).args(args).output().unwrap();
    assert!(out.status.success(), "python failed:\n{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Whether a type is one of ferrobase's own packages (not installed by any Debian package).
fn own(t: &str) -> bool {
    genmsg::OWN_PACKAGES.iter().any(|p| t.split('/').next() == Some(p))
}

/// (TYPE, md5, definition) of every Rust message type; services have no definition.
fn rust_types() -> Vec<(&'static str, &'static str, Option<&'static str>)> {
    fn m<T: RosMessage>() -> (&'static str, &'static str, Option<&'static str>) {
        (T::TYPE, T::md5(), Some(T::definition()))
    }
    fn s<T: RosService>() -> (&'static str, &'static str, Option<&'static str>) {
        (T::TYPE, T::md5(), None)
    }
    vec![
        m::<Header>(),
        m::<std_msgs::String>(),
        m::<std_msgs::Float64>(),
        m::<Empty>(),
        m::<Float32MultiArray>(),
        m::<MultiArrayLayout>(),
        m::<MultiArrayDimension>(),
        m::<Point>(),
        m::<Point32>(),
        m::<Vector3>(),
        m::<Quaternion>(),
        m::<Pose>(),
        m::<PoseStamped>(),
        m::<PoseArray>(),
        m::<PoseWithCovariance>(),
        m::<PoseWithCovarianceStamped>(),
        m::<Twist>(),
        m::<TwistStamped>(),
        m::<TwistWithCovariance>(),
        m::<Transform>(),
        m::<TransformStamped>(),
        m::<Polygon>(),
        m::<PolygonStamped>(),
        m::<MapMetaData>(),
        m::<OccupancyGrid>(),
        m::<Odometry>(),
        m::<Path>(),
        m::<GetPlanRequest>(),
        m::<GetPlanResponse>(),
        s::<GetPlan>(),
        m::<GetMapRequest>(),
        m::<GetMapResponse>(),
        s::<GetMap>(),
        m::<SetMapRequest>(),
        m::<SetMapResponse>(),
        s::<SetMap>(),
        m::<LoadMapRequest>(),
        m::<LoadMapResponse>(),
        s::<LoadMap>(),
        m::<OccupancyGridUpdate>(),
        m::<LaserScan>(),
        m::<PointField>(),
        m::<PointCloud2>(),
        m::<Image>(),
        m::<CameraInfo>(),
        m::<RegionOfInterest>(),
        m::<TFMessage>(),
        m::<GoalID>(),
        m::<GoalStatus>(),
        m::<GoalStatusArray>(),
        m::<MoveBaseGoal>(),
        m::<MoveBaseActionGoal>(),
        m::<MoveBaseFeedback>(),
        m::<MoveBaseActionFeedback>(),
        m::<MoveBaseResult>(),
        m::<MoveBaseActionResult>(),
        m::<RecoveryStatus>(),
        m::<std_srvs::EmptyRequest>(),
        m::<std_srvs::EmptyResponse>(),
        s::<std_srvs::Empty>(),
        m::<rosgraph_msgs::Clock>(),
        m::<std_msgs::ColorRGBA>(),
        m::<visualization_msgs::Marker>(),
        m::<visualization_msgs::MarkerArray>(),
        m::<dr::BoolParameter>(),
        m::<dr::IntParameter>(),
        m::<dr::StrParameter>(),
        m::<dr::DoubleParameter>(),
        m::<dr::GroupState>(),
        m::<dr::Config>(),
        m::<dr::ParamDescription>(),
        m::<dr::Group>(),
        m::<dr::ConfigDescription>(),
        m::<dr::ReconfigureRequest>(),
        m::<dr::ReconfigureResponse>(),
        s::<dr::Reconfigure>(),
    ]
}

const CLASSES: &str = r#"
import importlib, json, sys
out = {}
for arg in sys.argv[1:]:
    kind, name = arg.split(':')
    pkg, typ = name.split('/')
    cls = getattr(importlib.import_module(pkg + '.' + kind), typ)
    out[name] = {'type': cls._type, 'md5': cls._md5sum, 'full_text': getattr(cls, '_full_text', None)}
print(json.dumps(out))
"#;

#[test]
fn md5sums_and_definitions_equal_the_ros_python_classes() {
    let ours = rust_types();
    let services: BTreeSet<&str> = genmsg::service_types().iter().copied().collect();
    // every vendored definition has a Rust type and the other way round
    // (ferrobase's own packages are checked against genaction + genpy in `ferrobase_msgs_…` below)
    let mut vendored: BTreeSet<String> =
        genmsg::message_types().iter().filter(|t| !own(t)).map(|t| t.to_string()).collect();
    for s in &services {
        vendored.extend([s.to_string(), format!("{s}Request"), format!("{s}Response")]);
    }
    let implemented: BTreeSet<String> = ours.iter().map(|t| t.0.to_string()).collect();
    assert_eq!(implemented, vendored);

    let args: Vec<String> = ours
        .iter()
        .map(|(t, _, _)| {
            let srv = services.contains(t) || t.ends_with("Request") || t.ends_with("Response");
            format!("{}:{t}", if srv { "srv" } else { "msg" })
        })
        .collect();
    let py = python(CLASSES, &args);
    for (t, md5, def) in &ours {
        let c = &py[*t];
        assert_eq!(c["type"], *t);
        assert_eq!(c["md5"], *md5, "{t}: md5 text was\n{}", genmsg::md5_text(t).unwrap());
        assert_eq!(genmsg::md5sum(t), Some(*md5), "{t}");
        // The definitions are equal as they are, no whitespace normalisation needed: the vendored
        // files are verbatim and genpy embeds genmsg's compute_full_text unchanged (it only
        // escapes `"""`, which no vendored text contains).
        if let Some(def) = def {
            assert_eq!(c["full_text"].as_str(), Some(*def), "{t}: full text");
        }
    }
}

#[test]
fn vendored_definitions_are_verbatim_copies_of_the_installed_ones() {
    let probe = std::path::Path::new("/usr/share/std_msgs/msg/Header.msg");
    assert!(probe.exists(), "{} missing: {SETUP}", probe.display());
    let files = genmsg::message_types()
        .iter()
        .filter(|t| !own(t))
        .map(|t| (t, "msg"))
        .chain(genmsg::service_types().iter().map(|t| (t, "srv")));
    for (t, ext) in files {
        let (pkg, name) = t.split_once('/').unwrap();
        let installed = std::fs::read_to_string(format!("/usr/share/{pkg}/{ext}/{name}.{ext}")).unwrap();
        assert_eq!(genmsg::source(t), Some(installed.as_str()), "msg/{pkg}/{name}.{ext}");
    }
}

/// Builds the sample messages with genpy and prints `{name: hex of msg.serialize()}`. The Rust
/// side builds the same values in `samples_serialise_like_genpy`.
const SAMPLES: &str = r#"
import io, json, math
import genpy
from std_msgs.msg import Header, Float32MultiArray, MultiArrayLayout, MultiArrayDimension
from geometry_msgs.msg import (Point, Point32, Quaternion, Pose, PoseStamped, PoseArray, PoseWithCovariance,
    PoseWithCovarianceStamped, Vector3, Twist, TwistStamped, TwistWithCovariance, Transform, TransformStamped,
    Polygon, PolygonStamped)
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry, Path
from nav_msgs.srv import GetPlanRequest, GetPlanResponse, GetMapResponse
from map_msgs.msg import OccupancyGridUpdate
from sensor_msgs.msg import LaserScan, PointField, PointCloud2, Image, CameraInfo, RegionOfInterest
from tf2_msgs.msg import TFMessage
from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from move_base_msgs.msg import (MoveBaseGoal, MoveBaseActionGoal, MoveBaseFeedback, MoveBaseActionFeedback,
    MoveBaseResult, MoveBaseActionResult, RecoveryStatus)
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

nan, inf = float('nan'), float('inf')

def header(seq, frame):
    return Header(seq=seq, stamp=genpy.Time(1700000000 + seq, 999999999 - seq), frame_id=frame)

def pose(i):
    return Pose(position=Point(x=1.5 * i, y=-0.1 * i, z=-0.0),
                orientation=Quaternion(x=0.0, y=-0.0, z=0.125 * i, w=1.0 - 0.03 * i))

def pose_stamped(i):
    return PoseStamped(header=header(i, 'map'), pose=pose(i))

def covariance(special):
    c = [0.5 * k - 3.0 for k in range(36)]
    c[35] = special
    return c

def twist(i):
    return Twist(linear=Vector3(x=0.25 * i, y=-1e-3, z=1e300), angular=Vector3(x=-0.0, y=inf, z=-0.7))

def transform(i, child):
    return TransformStamped(header=header(i, 'odom'), child_frame_id=child,
        transform=Transform(translation=Vector3(x=1.0 * i, y=-2.0, z=0.125), rotation=pose(i).orientation))

def status(i, code, text):
    return GoalStatus(goal_id=GoalID(stamp=genpy.Time(100 + i, 5 * i), id='/move_base-%d-1.5' % i), status=code,
                      text=text)

path = Path(header=header(9, 'map'), poses=[pose_stamped(k) for k in range(3)])
grid = OccupancyGrid(header=header(3, 'map'),
    info=MapMetaData(map_load_time=genpy.Time(12, 34), resolution=0.05, width=7, height=5, origin=pose(-4)),
    data=[(k * 37) % 256 - 128 for k in range(35)])

samples = {
    'header': Header(seq=4294967295, stamp=genpy.Time(4294967295, 999999999), frame_id='base_link/\u00fc'),
    'float32_multi_array': Float32MultiArray(
        layout=MultiArrayLayout(dim=[MultiArrayDimension(label='wheel', size=4, stride=4)], data_offset=0),
        data=[0.1, -2.5, nan, -inf]),
    'point32': Point32(x=0.1, y=-0.2, z=3e38),
    'pose_array': PoseArray(header=header(1, 'map'), poses=[pose(1), pose(2)]),
    'marker_array': MarkerArray(markers=[Marker(header=header(7, 'odom'), ns='people', id=-3, type=Marker.ARROW,
        action=Marker.ADD, pose=pose(2), scale=Vector3(x=1.0, y=0.05, z=-0.0),
        color=ColorRGBA(r=0.25, g=1.0, b=0.0, a=0.5), lifetime=genpy.Duration(-2, 500000000), frame_locked=True,
        points=[Point(x=1.0, y=2.0, z=3.0)], colors=[ColorRGBA(r=1.0, g=0.0, b=0.5, a=1.0)], text='p\u00fc',
        mesh_resource='', mesh_use_embedded_materials=False), Marker(action=Marker.DELETEALL)]),
    'pose_with_covariance_stamped': PoseWithCovarianceStamped(header=header(2, 'map'),
        pose=PoseWithCovariance(pose=pose(3), covariance=covariance(nan))),
    'twist_stamped': TwistStamped(header=header(4, 'base_link'), twist=twist(4)),
    'laser_scan': LaserScan(header=header(5, 'base_laser'), angle_min=-2.356, angle_max=2.356,
        angle_increment=0.1, time_increment=1e-5, scan_time=0.1, range_min=0.05, range_max=30.0,
        ranges=[1.5, nan, inf, -inf, 0.25, 100.0, 0.1], intensities=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, -6.5]),
    'occupancy_grid': grid,
    'occupancy_grid_update': OccupancyGridUpdate(header=header(6, 'map'), x=-3, y=2147483647, width=2, height=2,
        data=[-1, 100, 0, -128]),
    'odometry': Odometry(header=header(7, 'odom'), child_frame_id='base_footprint',
        pose=PoseWithCovariance(pose=pose(7), covariance=covariance(nan)),
        twist=TwistWithCovariance(twist=twist(7), covariance=covariance(-inf))),
    'path': path,
    'tf_message': TFMessage(transforms=[transform(1, 'base_link'), transform(2, 'laser')]),
    'goal_status_array': GoalStatusArray(header=header(8, ''), status_list=[
        status(1, GoalStatus.PENDING, ''), status(2, GoalStatus.ABORTED, '\u00e9chec: no plan'),
        status(3, GoalStatus.LOST, 'lost')]),
    'move_base_action_goal': MoveBaseActionGoal(header=header(10, ''), goal_id=GoalID(stamp=genpy.Time(3, 4), id='g1'),
        goal=MoveBaseGoal(target_pose=pose_stamped(5))),
    'move_base_action_feedback': MoveBaseActionFeedback(header=header(11, ''),
        status=status(4, GoalStatus.ACTIVE, 'This goal is being processed'),
        feedback=MoveBaseFeedback(base_position=pose_stamped(6))),
    'move_base_action_result': MoveBaseActionResult(header=header(12, ''),
        status=status(5, GoalStatus.SUCCEEDED, 'Goal reached.'), result=MoveBaseResult()),
    'recovery_status': RecoveryStatus(pose_stamped=pose_stamped(2), current_recovery_number=1,
        total_number_of_recoveries=65535, recovery_behavior_name='rotate_recovery'),
    'point_cloud2': PointCloud2(header=header(13, 'camera'), height=1, width=3,
        fields=[PointField(name=n, offset=4 * k, datatype=PointField.FLOAT32, count=1) for k, n in enumerate('xyz')],
        is_bigendian=False, point_step=12, row_step=36, data=bytes((k * 7) % 256 for k in range(36)), is_dense=True),
    'image': Image(header=header(14, 'camera'), height=2, width=3, encoding='rgb8', is_bigendian=0, step=9,
        data=bytes(range(250, 256)) + bytes(range(12))),
    'camera_info': CameraInfo(header=header(15, 'camera'), height=480, width=640, distortion_model='plumb_bob',
        D=[-0.25, 0.1, 0.0, 0.001, nan], K=[525.0, 0, 319.5, 0, 525.0, 239.5, 0, 0, 1],
        R=[1, 0, 0, 0, 1, 0, 0, 0, 1], P=[525.0, 0, 319.5, -0.1, 0, 525.0, 239.5, 0, 0, 0, 1, 0], binning_x=2,
        binning_y=0, roi=RegionOfInterest(x_offset=10, y_offset=20, height=100, width=200, do_rectify=True)),
    'polygon_stamped': PolygonStamped(header=header(16, 'base_link'), polygon=Polygon(points=[
        Point32(x=0.3, y=0.25, z=0.0), Point32(x=-0.3, y=0.25, z=0.0), Point32(x=-0.3, y=-0.25, z=-0.0),
        Point32(x=0.3, y=-0.25, z=1e-40)])),
    'get_plan_request': GetPlanRequest(start=pose_stamped(0), goal=pose_stamped(8), tolerance=0.1),
    'get_plan_response': GetPlanResponse(plan=path),
    'get_map_response': GetMapResponse(map=grid),
}
out = {}
for name, msg in samples.items():
    buff = io.BytesIO()
    msg.serialize(buff)
    out[name] = buff.getvalue().hex()
print(json.dumps(out))
"#;

fn header(seq: u32, frame: &str) -> Header {
    Header { seq, stamp: Time::new(1_700_000_000 + seq, 999_999_999 - seq), frame_id: frame.into() }
}

fn pose(i: i32) -> Pose {
    let i = i as f64;
    Pose {
        position: Point { x: 1.5 * i, y: -0.1 * i, z: -0.0 },
        orientation: Quaternion { x: 0.0, y: -0.0, z: 0.125 * i, w: 1.0 - 0.03 * i },
    }
}

fn pose_stamped(i: i32) -> PoseStamped {
    PoseStamped { header: header(i as u32, "map"), pose: pose(i) }
}

fn covariance(special: f64) -> [f64; 36] {
    let mut c: [f64; 36] = std::array::from_fn(|k| 0.5 * k as f64 - 3.0);
    c[35] = special;
    c
}

fn twist(i: i32) -> Twist {
    Twist {
        linear: Vector3 { x: 0.25 * i as f64, y: -1e-3, z: 1e300 },
        angular: Vector3 { x: -0.0, y: f64::INFINITY, z: -0.7 },
    }
}

fn transform(i: i32, child: &str) -> TransformStamped {
    TransformStamped {
        header: header(i as u32, "odom"),
        child_frame_id: child.into(),
        transform: Transform { translation: Vector3 { x: i as f64, y: -2.0, z: 0.125 }, rotation: pose(i).orientation },
    }
}

fn status(i: u32, code: u8, text: &str) -> GoalStatus {
    GoalStatus {
        goal_id: GoalID { stamp: Time::new(100 + i, 5 * i), id: format!("/move_base-{i}-1.5") },
        status: code,
        text: text.into(),
    }
}

/// genpy packs a Python float into `float32` by rounding the double: so does `as f32`.
fn f(x: f64) -> f32 {
    x as f32
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
}

/// Our bytes are genpy's, and genpy's decode to our value (compared through `Debug`, which
/// tells every float apart, -0.0 and NaN included, where `==` cannot).
fn same<T: RosMessage + Debug>(py: &Value, name: &str, ours: &T) {
    let theirs = hex(py[name].as_str().unwrap_or_else(|| panic!("no python sample {name}")));
    let mine = ours.to_bytes();
    if mine != theirs {
        let at = mine.iter().zip(&theirs).position(|(a, b)| a != b).unwrap_or(mine.len().min(theirs.len()));
        panic!("{name} ({}): bytes differ at {at} (ours {} bytes, genpy {})", T::TYPE, mine.len(), theirs.len());
    }
    let back = T::from_bytes(&theirs).unwrap_or_else(|e| panic!("{name}: decoding genpy's bytes: {e}"));
    assert_eq!(format!("{back:?}"), format!("{ours:?}"), "{name}");
    assert_eq!(back.to_bytes(), theirs, "{name}");
}

#[test]
fn samples_serialise_like_genpy() {
    let py = python(SAMPLES, &[]);
    let nan = f64::NAN;
    let inf = f64::INFINITY;

    let path = Path { header: header(9, "map"), poses: (0..3).map(pose_stamped).collect() };
    let grid = OccupancyGrid {
        header: header(3, "map"),
        info: MapMetaData {
            map_load_time: Time::new(12, 34),
            resolution: f(0.05),
            width: 7,
            height: 5,
            origin: pose(-4),
        },
        data: (0..35).map(|k| ((k * 37) % 256 - 128) as i8).collect(),
    };
    let mut cases = BTreeMap::new();
    let mut add = |name: &str| assert!(cases.insert(name.to_string(), ()).is_none());

    add("header");
    same(
        &py,
        "header",
        &Header { seq: u32::MAX, stamp: Time::new(u32::MAX, 999_999_999), frame_id: "base_link/ü".into() },
    );
    add("float32_multi_array");
    same(
        &py,
        "float32_multi_array",
        &Float32MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension { label: "wheel".into(), size: 4, stride: 4 }],
                data_offset: 0,
            },
            data: vec![f(0.1), -2.5, f32::NAN, f32::NEG_INFINITY],
        },
    );
    add("point32");
    same(&py, "point32", &Point32 { x: f(0.1), y: f(-0.2), z: f(3e38) });
    add("marker_array");
    let color = |r, g, b, a| std_msgs::ColorRGBA { r, g, b, a };
    let arrow = visualization_msgs::Marker {
        header: header(7, "odom"),
        ns: "people".into(),
        id: -3,
        r#type: visualization_msgs::Marker::ARROW,
        action: visualization_msgs::Marker::ADD,
        pose: pose(2),
        scale: Vector3 { x: 1.0, y: 0.05, z: -0.0 },
        color: color(0.25, 1.0, 0.0, 0.5),
        lifetime: ferrobase::ros::msgs::Duration::new(-2, 500_000_000),
        frame_locked: true,
        points: vec![Point { x: 1.0, y: 2.0, z: 3.0 }],
        colors: vec![color(1.0, 0.0, 0.5, 1.0)],
        text: "pü".into(),
        mesh_resource: String::new(),
        mesh_use_embedded_materials: false,
    };
    let clear = visualization_msgs::Marker { action: visualization_msgs::Marker::DELETEALL, ..Default::default() };
    same(&py, "marker_array", &visualization_msgs::MarkerArray { markers: vec![arrow, clear] });
    add("pose_array");
    same(&py, "pose_array", &PoseArray { header: header(1, "map"), poses: vec![pose(1), pose(2)] });
    add("pose_with_covariance_stamped");
    same(
        &py,
        "pose_with_covariance_stamped",
        &PoseWithCovarianceStamped {
            header: header(2, "map"),
            pose: PoseWithCovariance { pose: pose(3), covariance: covariance(nan) },
        },
    );
    add("twist_stamped");
    same(&py, "twist_stamped", &TwistStamped { header: header(4, "base_link"), twist: twist(4) });
    add("laser_scan");
    same(
        &py,
        "laser_scan",
        &LaserScan {
            header: header(5, "base_laser"),
            angle_min: f(-2.356),
            angle_max: f(2.356),
            angle_increment: f(0.1),
            time_increment: f(1e-5),
            scan_time: f(0.1),
            range_min: f(0.05),
            range_max: 30.0,
            ranges: vec![1.5, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.25, 100.0, f(0.1)],
            intensities: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, -6.5],
        },
    );
    add("occupancy_grid");
    same(&py, "occupancy_grid", &grid);
    add("occupancy_grid_update");
    same(
        &py,
        "occupancy_grid_update",
        &OccupancyGridUpdate {
            header: header(6, "map"),
            x: -3,
            y: i32::MAX,
            width: 2,
            height: 2,
            data: vec![-1, 100, 0, -128],
        },
    );
    add("odometry");
    same(
        &py,
        "odometry",
        &Odometry {
            header: header(7, "odom"),
            child_frame_id: "base_footprint".into(),
            pose: PoseWithCovariance { pose: pose(7), covariance: covariance(nan) },
            twist: TwistWithCovariance { twist: twist(7), covariance: covariance(-inf) },
        },
    );
    add("path");
    same(&py, "path", &path);
    add("tf_message");
    same(&py, "tf_message", &TFMessage { transforms: vec![transform(1, "base_link"), transform(2, "laser")] });
    add("goal_status_array");
    same(
        &py,
        "goal_status_array",
        &GoalStatusArray {
            header: header(8, ""),
            status_list: vec![
                status(1, GoalStatus::PENDING, ""),
                status(2, GoalStatus::ABORTED, "échec: no plan"),
                status(3, GoalStatus::LOST, "lost"),
            ],
        },
    );
    add("move_base_action_goal");
    same(
        &py,
        "move_base_action_goal",
        &MoveBaseActionGoal {
            header: header(10, ""),
            goal_id: GoalID { stamp: Time::new(3, 4), id: "g1".into() },
            goal: MoveBaseGoal { target_pose: pose_stamped(5) },
        },
    );
    add("move_base_action_feedback");
    same(
        &py,
        "move_base_action_feedback",
        &MoveBaseActionFeedback {
            header: header(11, ""),
            status: status(4, GoalStatus::ACTIVE, "This goal is being processed"),
            feedback: MoveBaseFeedback { base_position: pose_stamped(6) },
        },
    );
    add("move_base_action_result");
    same(
        &py,
        "move_base_action_result",
        &MoveBaseActionResult {
            header: header(12, ""),
            status: status(5, GoalStatus::SUCCEEDED, "Goal reached."),
            result: MoveBaseResult {},
        },
    );
    add("recovery_status");
    same(
        &py,
        "recovery_status",
        &RecoveryStatus {
            pose_stamped: pose_stamped(2),
            current_recovery_number: 1,
            total_number_of_recoveries: u16::MAX,
            recovery_behavior_name: "rotate_recovery".into(),
        },
    );
    add("point_cloud2");
    same(
        &py,
        "point_cloud2",
        &PointCloud2 {
            header: header(13, "camera"),
            height: 1,
            width: 3,
            fields: ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(k, n)| PointField {
                    name: n.to_string(),
                    offset: 4 * k as u32,
                    datatype: PointField::FLOAT32,
                    count: 1,
                })
                .collect(),
            is_bigendian: false,
            point_step: 12,
            row_step: 36,
            data: (0..36u32).map(|k| (k * 7 % 256) as u8).collect(),
            is_dense: true,
        },
    );
    add("image");
    same(
        &py,
        "image",
        &Image {
            header: header(14, "camera"),
            height: 2,
            width: 3,
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: 9,
            data: (250..=255).chain(0..12).collect(),
        },
    );
    add("camera_info");
    same(
        &py,
        "camera_info",
        &CameraInfo {
            header: header(15, "camera"),
            height: 480,
            width: 640,
            distortion_model: "plumb_bob".into(),
            d: vec![-0.25, 0.1, 0.0, 0.001, nan],
            k: [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [525.0, 0.0, 319.5, -0.1, 0.0, 525.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0],
            binning_x: 2,
            binning_y: 0,
            roi: RegionOfInterest { x_offset: 10, y_offset: 20, height: 100, width: 200, do_rectify: true },
        },
    );
    add("polygon_stamped");
    same(
        &py,
        "polygon_stamped",
        &PolygonStamped {
            header: header(16, "base_link"),
            polygon: Polygon {
                points: vec![
                    Point32 { x: f(0.3), y: 0.25, z: 0.0 },
                    Point32 { x: f(-0.3), y: 0.25, z: 0.0 },
                    Point32 { x: f(-0.3), y: -0.25, z: -0.0 },
                    Point32 { x: f(0.3), y: -0.25, z: f(1e-40) },
                ],
            },
        },
    );
    add("get_plan_request");
    same(&py, "get_plan_request", &GetPlanRequest { start: pose_stamped(0), goal: pose_stamped(8), tolerance: f(0.1) });
    add("get_plan_response");
    same(&py, "get_plan_response", &GetPlanResponse { plan: path.clone() });
    add("get_map_response");
    same(&py, "get_map_response", &GetMapResponse { map: grid.clone() });

    // every python sample was checked
    let theirs: BTreeSet<&String> = py.as_object().unwrap().keys().collect();
    assert_eq!(theirs, cases.keys().collect());
}

/// Serialises ferrobase_msgs samples with the classes genpy generated (argv[1]: their directory).
const FETCH_SAMPLES: &str = r#"
import io, json, sys
sys.path.insert(0, sys.argv[1])
import genpy
from actionlib_msgs.msg import GoalID, GoalStatus
from ferrobase_msgs.msg import FetchActionGoal, FetchActionResult, FetchActionFeedback, FetchGoal, FetchResult, FetchFeedback
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Header

def ps(frame, x):
    p = PoseStamped()
    p.header.frame_id = frame
    p.header.stamp = genpy.Time(7, 8)
    p.pose.position.x = x
    p.pose.orientation.w = 1.0
    return p

status = GoalStatus(goal_id=GoalID(stamp=genpy.Time(3, 4), id='/move_base-1-3.4'), status=GoalStatus.SUCCEEDED,
                    text='reached the orange')
samples = {
    'goal': FetchActionGoal(header=Header(seq=1, stamp=genpy.Time(1, 2), frame_id=''),
                            goal_id=GoalID(stamp=genpy.Time(3, 4), id='g'), goal=FetchGoal(command='find an orange 橙子')),
    'result': FetchActionResult(header=Header(seq=2), status=status,
                                result=FetchResult(success=True, object_pose=ps('map', 2.5), approach_pose=ps('map', 1.5),
                                                   reason='reached the orange at (2.50, 7.00)')),
    'feedback': FetchActionFeedback(header=Header(seq=3), status=status,
                                    feedback=FetchFeedback(stage='match', keypoint=-1, s_max=float('nan'), text='no')),
}
out = {}
for name, msg in samples.items():
    b = io.BytesIO()
    msg.serialize(b)
    out[name] = b.getvalue().hex()
print(json.dumps(out))
"#;

#[test]
fn ferrobase_msgs_equal_what_genaction_and_genpy_generate() {
    // actionlib's genaction.py splits Fetch.action into the .msg files, genmsg computes their md5,
    // genpy generates the Python classes a rospy client imports: all must agree with ours.
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(PYTHON)
        .arg("tests/ros/gen_ferrobase_msgs.py")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .arg(dir.path())
        .output()
        .unwrap_or_else(|e| panic!("{PYTHON}: {e}: {SETUP}"));
    assert!(out.status.success(), "gen_ferrobase_msgs.py failed ({SETUP}):\n{}", String::from_utf8_lossy(&out.stderr));
    let py: Value = serde_json::from_slice(&out.stdout).unwrap();
    let ours = [
        (FetchAction::TYPE, FetchAction::md5(), FetchAction::definition()),
        (FetchActionGoal::TYPE, FetchActionGoal::md5(), FetchActionGoal::definition()),
        (FetchActionResult::TYPE, FetchActionResult::md5(), FetchActionResult::definition()),
        (FetchActionFeedback::TYPE, FetchActionFeedback::md5(), FetchActionFeedback::definition()),
        (FetchGoal::TYPE, FetchGoal::md5(), FetchGoal::definition()),
        (FetchResult::TYPE, FetchResult::md5(), FetchResult::definition()),
        (FetchFeedback::TYPE, FetchFeedback::md5(), FetchFeedback::definition()),
    ];
    // genaction makes exactly the vendored files, byte for byte
    assert_eq!(py["names"], py["vendored"]);
    let made: BTreeSet<String> =
        py["names"].as_array().unwrap().iter().map(|n| format!("ferrobase_msgs/{}", n.as_str().unwrap())).collect();
    let vendored: BTreeSet<String> = genmsg::message_types().iter().filter(|t| own(t)).map(|t| t.to_string()).collect();
    assert_eq!(made, vendored);
    assert_eq!(made, ours.iter().map(|o| o.0.to_string()).collect::<BTreeSet<_>>());
    for (t, md5, def) in ours {
        let c = &py["types"][t];
        assert_eq!(c["same_as_vendored"], true, "msg/{t}.msg differs from what genaction.py generates");
        assert_eq!(c["type"], t);
        assert_eq!(c["genmsg_md5"], md5, "{t}: md5 text was\n{}", genmsg::md5_text(t).unwrap());
        assert_eq!(c["md5"], md5, "{t} (genpy)");
        assert_eq!(c["full_text"].as_str(), Some(def), "{t}: full text");
    }

    // and the generated classes serialise exactly as ours
    let out = Command::new(PYTHON).arg("-c").arg(FETCH_SAMPLES).arg(dir.path().join("py")).output().unwrap();
    assert!(out.status.success(), "python failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let py: Value = serde_json::from_slice(&out.stdout).unwrap();
    let ps = |frame: &str, x: f64| PoseStamped {
        header: Header { seq: 0, stamp: Time::new(7, 8), frame_id: frame.into() },
        pose: Pose {
            position: Point { x, y: 0.0, z: 0.0 },
            orientation: Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 },
        },
    };
    let st = GoalStatus {
        goal_id: GoalID { stamp: Time::new(3, 4), id: "/move_base-1-3.4".into() },
        status: GoalStatus::SUCCEEDED,
        text: "reached the orange".into(),
    };
    let h = |seq: u32, stamp: Time| Header { seq, stamp, frame_id: String::new() };
    same(
        &py,
        "goal",
        &FetchActionGoal {
            header: h(1, Time::new(1, 2)),
            goal_id: GoalID { stamp: Time::new(3, 4), id: "g".into() },
            goal: FetchGoal { command: "find an orange 橙子".into() },
        },
    );
    same(
        &py,
        "result",
        &FetchActionResult {
            header: h(2, Time::default()),
            status: st.clone(),
            result: FetchResult {
                success: true,
                object_pose: ps("map", 2.5),
                approach_pose: ps("map", 1.5),
                reason: "reached the orange at (2.50, 7.00)".into(),
            },
        },
    );
    same(
        &py,
        "feedback",
        &FetchActionFeedback {
            header: h(3, Time::default()),
            status: st,
            feedback: FetchFeedback { stage: "match".into(), keypoint: -1, s_max: f32::NAN, text: "no".into() },
        },
    );
}
