use super::actionlib_msgs::*;
use super::ferrobase_msgs::*;
use super::geometry_msgs::*;
use super::map_msgs::*;
use super::move_base_msgs::*;
use super::nav_msgs::*;
use super::sensor_msgs::*;
use super::std_msgs::{Empty, Float32MultiArray, Header, MultiArrayDimension, MultiArrayLayout};
use super::tf2_msgs::*;
use super::{genmsg, std_msgs, std_srvs, Duration, Field, Time};
use crate::ros::message::{RosMessage, RosService};
use crate::ros::wire::{Reader, WireError, Writer};
use std::fmt::Debug;

fn header(frame: &str) -> Header {
    Header { seq: 7, stamp: Time::new(1_700_000_000, 123_456_789), frame_id: frame.to_string() }
}

fn pose(x: f64) -> Pose {
    Pose { position: Point { x, y: -2.5, z: 0.0 }, orientation: Quaternion::from_yaw(0.3) }
}

fn pose_stamped(x: f64) -> PoseStamped {
    PoseStamped { header: header("map"), pose: pose(x) }
}

fn covariance() -> [f64; 36] {
    std::array::from_fn(|i| i as f64 * 0.25 - 3.0)
}

fn twist() -> Twist {
    Twist { linear: Vector3 { x: 0.5, y: -0.1, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: -1.25 } }
}

fn transform_stamped(child: &str) -> TransformStamped {
    TransformStamped {
        header: header("odom"),
        child_frame_id: child.to_string(),
        transform: Transform { translation: Vector3 { x: 1.0, y: 2.0, z: 3.0 }, rotation: Quaternion::IDENTITY },
    }
}

fn goal_status(status: u8) -> GoalStatus {
    GoalStatus { goal_id: GoalID { stamp: Time::new(5, 6), id: "goal-1".into() }, status, text: "ok é".into() }
}

fn grid(w: u32, h: u32) -> OccupancyGrid {
    OccupancyGrid {
        header: header("map"),
        info: MapMetaData {
            map_load_time: Time::new(9, 10),
            resolution: 0.05,
            width: w,
            height: h,
            origin: pose(-10.0),
        },
        data: (0..w * h).map(|i| [-1i8, 0, 100, 42][i as usize % 4]).collect(),
    }
}

fn scan() -> LaserScan {
    LaserScan {
        header: header("base_laser"),
        angle_min: -1.5,
        angle_max: 1.5,
        angle_increment: 0.75,
        time_increment: 0.0,
        scan_time: 0.1,
        range_min: 0.1,
        range_max: 30.0,
        ranges: vec![1.0, 2.5, 31.0, 0.05, 3.0],
        intensities: vec![],
    }
}

/// Encoding is exact-length, decoding gives the value back, every truncation and a trailing byte
/// are errors (never panics).
fn check<T: RosMessage + Field + PartialEq + Debug>(m: &T) {
    let b = m.to_bytes();
    assert_eq!(b.len(), m.encoded_len(), "{}", T::TYPE);
    let mut w = Writer::new();
    m.encode(&mut w);
    assert_eq!(w.buf, b, "{}", T::TYPE);
    assert_eq!(&T::from_bytes(&b).unwrap(), m, "{}", T::TYPE);
    assert!(b.len() >= T::MIN_LEN, "{}", T::TYPE);
    for k in 0..b.len() {
        assert!(T::from_bytes(&b[..k]).is_err(), "{} truncated at {k} of {}", T::TYPE, b.len());
    }
    let mut long = b.clone();
    long.push(0);
    assert_eq!(T::from_bytes(&long), Err(WireError::Trailing(1)), "{}", T::TYPE);
    // decode consumes exactly its bytes from a longer stream
    let mut r = Reader::new(&long);
    assert_eq!(&T::decode(&mut r).unwrap(), m);
    assert_eq!(r.remaining(), 1);
    // md5 and definition are available
    assert_eq!(T::md5().len(), 32, "{}", T::TYPE);
    assert!(T::definition().len() >= genmsg::source(T::TYPE).map_or(0, |s| s.trim_end().len()), "{}", T::TYPE);
}

#[test]
fn every_type_round_trips_and_refuses_truncations() {
    check(&header("base_link"));
    check(&std_msgs::String { data: "hello".into() });
    check(&Empty {});
    check(&FetchActionGoal {
        header: header(""),
        goal_id: GoalID { stamp: Time::new(5, 6), id: "fetch-1".into() },
        goal: FetchGoal { command: "找橙子".into() },
    });
    check(&FetchActionResult {
        header: header(""),
        status: goal_status(3),
        result: FetchResult {
            success: true,
            object_pose: pose_stamped(2.0),
            approach_pose: pose_stamped(1.0),
            reason: "reached the orange".into(),
        },
    });
    check(&FetchActionFeedback {
        header: header(""),
        status: goal_status(1),
        feedback: FetchFeedback { stage: "match".into(), keypoint: -1, s_max: 0.25, text: "heading 0°".into() },
    });
    check(&Float32MultiArray::vector("wheels", vec![1.0, -2.0, f32::INFINITY]));
    check(&Float32MultiArray {
        layout: MultiArrayLayout {
            dim: vec![
                MultiArrayDimension { label: "rows".into(), size: 2, stride: 4 },
                MultiArrayDimension { label: "cols".into(), size: 2, stride: 2 },
            ],
            data_offset: 1,
        },
        data: vec![0.0, 1.0, 2.0, 3.0, 4.0],
    });
    check(&Point { x: 1.0, y: 2.0, z: 3.0 });
    check(&Point32 { x: 1.0, y: -2.0, z: 0.5 });
    check(&Vector3 { x: 1.0, y: 2.0, z: 3.0 });
    check(&Quaternion::from_yaw(1.0));
    check(&pose(3.0));
    check(&pose_stamped(4.0));
    check(&PoseArray { header: header("map"), poses: vec![pose(1.0), pose(2.0)] });
    check(&PoseWithCovariance { pose: pose(1.0), covariance: covariance() });
    check(&PoseWithCovarianceStamped {
        header: header("map"),
        pose: PoseWithCovariance { pose: pose(1.0), covariance: covariance() },
    });
    check(&twist());
    check(&TwistStamped { header: header("base_link"), twist: twist() });
    check(&TwistWithCovariance { twist: twist(), covariance: covariance() });
    check(&Transform { translation: Vector3 { x: 1.0, y: 0.0, z: 0.0 }, rotation: Quaternion::from_yaw(-0.5) });
    check(&transform_stamped("base_link"));
    let polygon = Polygon { points: vec![Point32 { x: 0.3, y: 0.2, z: 0.0 }, Point32 { x: -0.3, y: 0.2, z: 0.0 }] };
    check(&polygon);
    check(&PolygonStamped { header: header("base_link"), polygon: polygon.clone() });
    let g = grid(3, 2);
    check(&g.info);
    check(&g);
    check(&Odometry {
        header: header("odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance { pose: pose(1.0), covariance: covariance() },
        twist: TwistWithCovariance { twist: twist(), covariance: covariance() },
    });
    let path = Path { header: header("map"), poses: vec![pose_stamped(0.0), pose_stamped(1.0)] };
    check(&path);
    check(&GetPlanRequest { start: pose_stamped(0.0), goal: pose_stamped(5.0), tolerance: 0.5 });
    check(&GetPlanResponse { plan: path.clone() });
    check(&GetMapRequest {});
    check(&GetMapResponse { map: g.clone() });
    check(&OccupancyGridUpdate { header: header("map"), x: -1, y: 2, width: 2, height: 1, data: vec![-1, 100] });
    check(&scan());
    let field = PointField { name: "x".into(), offset: 0, datatype: PointField::FLOAT32, count: 1 };
    check(&field);
    check(&PointCloud2 {
        header: header("camera"),
        height: 1,
        width: 2,
        fields: vec![field.clone(), PointField { name: "y".into(), offset: 4, ..field.clone() }],
        is_bigendian: false,
        point_step: 8,
        row_step: 16,
        data: (0..16).collect(),
        is_dense: true,
    });
    check(&Image {
        header: header("camera"),
        height: 2,
        width: 2,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: 2,
        data: vec![0, 255, 128, 7],
    });
    let roi = RegionOfInterest { x_offset: 1, y_offset: 2, height: 3, width: 4, do_rectify: true };
    check(&roi);
    check(&CameraInfo {
        header: header("camera"),
        height: 480,
        width: 640,
        distortion_model: "plumb_bob".into(),
        d: vec![0.1, -0.2, 0.0, 0.0, 0.01],
        k: [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [500.0, 0.0, 320.0, 0.0, 0.0, 500.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        binning_x: 1,
        binning_y: 2,
        roi,
    });
    check(&TFMessage { transforms: vec![transform_stamped("a"), transform_stamped("b")] });
    check(&GoalID { stamp: Time::new(1, 2), id: "x".into() });
    check(&goal_status(GoalStatus::ACTIVE));
    check(&GoalStatusArray {
        header: header(""),
        status_list: vec![goal_status(GoalStatus::PENDING), goal_status(GoalStatus::LOST)],
    });
    let goal_id = GoalID { stamp: Time::new(3, 4), id: "g".into() };
    check(&MoveBaseGoal { target_pose: pose_stamped(2.0) });
    check(&MoveBaseActionGoal {
        header: header(""),
        goal_id: goal_id.clone(),
        goal: MoveBaseGoal { target_pose: pose_stamped(2.0) },
    });
    check(&MoveBaseFeedback { base_position: pose_stamped(1.0) });
    check(&MoveBaseActionFeedback {
        header: header(""),
        status: goal_status(GoalStatus::ACTIVE),
        feedback: MoveBaseFeedback { base_position: pose_stamped(1.0) },
    });
    check(&MoveBaseResult {});
    check(&MoveBaseActionResult {
        header: header(""),
        status: goal_status(GoalStatus::SUCCEEDED),
        result: MoveBaseResult {},
    });
    check(&RecoveryStatus {
        pose_stamped: pose_stamped(1.0),
        current_recovery_number: 1,
        total_number_of_recoveries: 2,
        recovery_behavior_name: "clear_costmap_recovery".into(),
    });
    check(&std_srvs::EmptyRequest {});
    check(&std_srvs::EmptyResponse {});
}

#[test]
fn a_laser_scan_claiming_four_billion_ranges_in_60_bytes_is_an_error() {
    let mut s = scan();
    s.header.frame_id.clear();
    s.ranges.clear();
    let mut b = s.to_bytes();
    // header 16 bytes + 7 floats: the ranges length is at 44
    assert_eq!(&b[44..48], &[0, 0, 0, 0]);
    b[44..48].copy_from_slice(&u32::MAX.to_le_bytes());
    b.resize(60, 0);
    let e = LaserScan::from_bytes(&b).unwrap_err();
    assert!(
        matches!(e, WireError::Truncated { field: "sensor_msgs/LaserScan.ranges", needed, left: 12 }
            if needed == 4 * u32::MAX as u64),
        "{e:?}"
    );
}

#[test]
fn huge_nested_array_lengths_are_refused_before_allocating() {
    // Path header (empty frame) then poses length 0xFFFFFFFF with a few bytes left
    let mut b = Path::default().to_bytes();
    let n = b.len();
    b[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
    b.extend([0u8; 100]);
    assert!(matches!(Path::from_bytes(&b), Err(WireError::Truncated { field: "nav_msgs/Path.poses", .. })));
    // TFMessage: each TransformStamped takes at least 16 + 4 + 56 bytes
    assert_eq!(<TransformStamped as Field>::MIN_LEN, 76);
    let mut b = 2u32.to_le_bytes().to_vec();
    b.extend([0u8; 151]);
    assert!(TFMessage::from_bytes(&b).is_err());
    // a string length beyond the buffer
    let mut b = vec![0u8; 12];
    b.extend(u32::MAX.to_le_bytes());
    assert!(matches!(Header::from_bytes(&b), Err(WireError::Truncated { field: "std_msgs/Header.frame_id", .. })));
    // invalid UTF-8 in a string
    let mut b = vec![0u8; 12];
    b.extend(2u32.to_le_bytes());
    b.extend([0xff, 0xfe]);
    assert_eq!(Header::from_bytes(&b), Err(WireError::Utf8("std_msgs/Header.frame_id")));
}

#[test]
fn fixed_arrays_are_read_exactly() {
    let m = PoseWithCovariance { pose: pose(1.0), covariance: covariance() };
    let b = m.to_bytes();
    assert_eq!(b.len(), 56 + 36 * 8);
    assert_eq!(<PoseWithCovariance as Field>::MIN_LEN, 56 + 36 * 8);
    assert_eq!(<CameraInfo as Field>::MIN_LEN, 16 + 8 + 4 + 4 + (9 + 9 + 12) * 8 + 8 + 17);
    // no length prefix: the covariance starts right after the pose
    assert_eq!(&b[56..64], &(-3.0f64).to_le_bytes());
}

#[test]
fn random_bytes_never_panic() {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    for len in 0..400 {
        for _ in 0..20 {
            // small length fields are likelier to be accepted, which exercises deeper paths
            let b: Vec<u8> =
                (0..len).map(|_| if next() % 3 == 0 { (next() % 4) as u8 } else { next() as u8 }).collect();
            let _ = OccupancyGrid::from_bytes(&b);
            let _ = LaserScan::from_bytes(&b);
            let _ = TFMessage::from_bytes(&b);
            let _ = GoalStatusArray::from_bytes(&b);
            let _ = PointCloud2::from_bytes(&b);
            let _ = CameraInfo::from_bytes(&b);
            let _ = Float32MultiArray::from_bytes(&b);
            let _ = Path::from_bytes(&b);
        }
    }
}

#[test]
fn a_4_megabyte_map_encodes_in_one_allocation_and_round_trips() {
    let g = grid(2000, 2000);
    let t = std::time::Instant::now();
    let b = g.to_bytes();
    let encode = t.elapsed();
    assert_eq!(b.len(), g.encoded_len());
    assert_eq!(b.capacity(), b.len(), "to_bytes reserves the exact length");
    let t = std::time::Instant::now();
    let back = OccupancyGrid::from_bytes(&b).unwrap();
    let decode = t.elapsed();
    assert_eq!(back, g);
    // generous bounds (shared CI cores); a per-cell loop with reallocation is far slower
    assert!(encode.as_secs_f64() < 0.5 && decode.as_secs_f64() < 0.5, "encode {encode:?}, decode {decode:?}");
    let mut w = Writer::new();
    g.encode(&mut w);
    assert_eq!(w.buf, b);
}

#[test]
fn time_and_duration_conversions() {
    assert_eq!(Time::from_secs_f64(1.5), Time::new(1, 500_000_000));
    assert_eq!(Time::from_secs_f64(2.999_999_999_9), Time::new(3, 0));
    assert_eq!(Time::from_secs_f64(-1.0), Time::default());
    assert_eq!(Time::from_secs_f64(f64::NAN), Time::default());
    assert_eq!(Time::from_secs_f64(1e12), Time::new(u32::MAX, 999_999_999));
    assert!((Time::new(1_700_000_000, 250_000_000).to_secs_f64() - 1_700_000_000.25).abs() < 1e-6);
    assert_eq!(Duration::from_secs_f64(-1.5), Duration::new(-2, 500_000_000));
    assert_eq!(Duration::from_secs_f64(0.25), Duration::new(0, 250_000_000));
    assert_eq!(Duration::from_secs_f64(-1e12), Duration::new(i32::MIN, 0));
    assert_eq!(Duration::from_secs_f64(-1.5).to_secs_f64(), -1.5);
    for t in [0.0, 0.1, 12.345_678_9, 1e9 + 0.5] {
        assert!((Time::from_secs_f64(t).to_secs_f64() - t).abs() < 1e-9 * t.max(1.0));
        assert!((Duration::from_secs_f64(-t).to_secs_f64() + t).abs() < 1e-9 * t.max(1.0));
    }
    let d = Duration::new(-3, 7);
    let mut w = Writer::new();
    d.put(&mut w);
    assert_eq!(Duration::get(&mut Reader::new(&w.buf), "d").unwrap(), d);
}

#[test]
fn quaternion_yaw() {
    for yaw in [-3.0, -1.0, 0.0, 0.5, 3.1] {
        assert!((Quaternion::from_yaw(yaw).yaw() - yaw).abs() < 1e-12);
    }
    assert_eq!(Quaternion::IDENTITY.yaw(), 0.0);
}

#[test]
fn md5sums_and_definitions_follow_genmsg() {
    // values ROS publishes (rosmsg md5 / rossrv md5); tests/ros_msgs.rs checks every type
    assert_eq!(Header::md5(), "2176decaecbce78abc3b96ef049fabed");
    assert_eq!(Twist::md5(), "9f195f881246fdfa2798d1d3eebca84a");
    assert_eq!(OccupancyGrid::md5(), "3381f2d731d4076ec5c71b0759edbe4e");
    assert_eq!(GetPlan::md5(), "421c8ea4d21c6c9db7054b4bbdf1e024");
    assert_eq!(GetPlanRequest::md5(), "e25a43e0752bcca599a8c2eef8282df8");
    assert_eq!(GetPlanResponse::md5(), "0002bc113c0259d71f6cf8cbc9430e18");
    assert_eq!(std_srvs::Empty::md5(), "d41d8cd98f00b204e9800998ecf8427e");
    assert_eq!(std_msgs::Float64::md5(), "fdb28210bfa9d7c91146260178d9a584");
    // ferrobase's own action, as genaction + genmsg compute it (tests/ros_msgs.rs runs them)
    assert_eq!(FetchGoal::md5(), "cba5e21e920a3a2b7b375cb65b64cdea");
    assert_eq!(FetchActionGoal::md5(), "6ec1d63958f9b7973a45648b6d3c587b");
    assert_eq!(FetchActionResult::md5(), "9b0d2885945878dc0caec277517e1c1a");
    assert_eq!(FetchActionFeedback::md5(), "975a5f41f639208fafe793a38504b104");
    assert_eq!(<GetPlan as RosService>::TYPE, "nav_msgs/GetPlan");
    // constants come first in the md5 text, without their comments
    let text = genmsg::md5_text("actionlib_msgs/GoalStatus").unwrap();
    assert!(text.starts_with("uint8 PENDING=0\nuint8 ACTIVE=1\n"), "{text}");
    assert!(text.ends_with(&format!("{} goal_id\nuint8 status\nstring text", GoalID::md5())), "{text}");
    // nested types by md5, array suffix dropped
    assert_eq!(
        genmsg::md5_text("nav_msgs/Path").unwrap(),
        format!("{} header\n{} poses", Header::md5(), PoseStamped::md5())
    );
    // the full text: own text, then each dependency once, depth first
    let def = Odometry::definition();
    let deps: Vec<&str> = def.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
    assert_eq!(
        deps,
        [
            "std_msgs/Header",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ]
    );
    assert!(def.starts_with(genmsg::source("nav_msgs/Odometry").unwrap()));
    assert!(def.contains(&format!("\n{}\nMSG: std_msgs/Header\n", "=".repeat(80))));
    assert_eq!(Empty::definition(), "");
    assert_eq!(genmsg::definition("nav_msgs/GetPlan"), None, "services have no message_definition");
    assert_eq!(genmsg::md5sum("nav_msgs/Nope"), None);
    assert_eq!(genmsg::message_types().len(), 65);
    assert_eq!(
        genmsg::service_types(),
        [
            "nav_msgs/GetPlan",
            "nav_msgs/GetMap",
            "nav_msgs/SetMap",
            "nav_msgs/LoadMap",
            "std_srvs/Empty",
            "dynamic_reconfigure/Reconfigure"
        ]
    );
    for t in genmsg::message_types() {
        assert!(genmsg::md5sum(t).is_some() && genmsg::definition(t).is_some(), "{t}");
    }
}
