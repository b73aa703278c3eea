//! The fuzz targets' bodies, one function per target: each takes the fuzzer's bytes, must not
//! panic (a panic is the finding), and keeps what it allocates within a bound linear in the input
//! (checked by [`crate::alloc::bounded`]). The fuzz binaries under `fuzz_targets/` call these, and
//! tests/fuzz_corpus.rs runs them over the committed corpus in `cargo test`.

use std::io::Cursor;
use std::path::Path;

use crate::alloc::bounded;

use ferrobase::costmap::config::{
    CostmapConfig, DataType, FootprintSpec, ObservationSourceConfig, ObstacleLayerConfig, PluginConfig,
    StaticLayerConfig,
};
use ferrobase::costmap::observation::{LaserScan as CmScan, Observation, SensorPose};
use ferrobase::costmap::LayeredCostmap;
use ferrobase::geometry::Pose2;
use ferrobase::map::{MapInfo, OccupancyGrid as Grid};
use ferrobase::ros::msgs::{
    actionlib_msgs, dynamic_reconfigure, ferrobase_msgs, geometry_msgs, map_msgs, move_base_msgs, nav_msgs,
    rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs,
};
use ferrobase::ros::xmlrpc;
use ferrobase::ros::{
    read_frame, ActionEvent, GoalId, GoalState, Header, RosMessage, SimpleActionServerCore, StampedTransform,
    StatusEntry, TfBuffer, MAX_FRAME, MAX_TRACKERS,
};

/// What every input may allocate besides its per-byte share.
const BASE: usize = 1 << 20;

/// XML-RPC documents: a method call, a method response and a bare value. A call that parses is
/// written back and must parse to the same document.
pub fn xmlrpc(data: &[u8]) {
    bounded("xmlrpc", data.len(), BASE, 64, || {
        if let Ok((method, params)) = xmlrpc::parse_method_call(data) {
            let xml = xmlrpc::method_call_xml(&method, &params);
            let (m2, p2) = xmlrpc::parse_method_call(xml.as_bytes())
                .unwrap_or_else(|e| panic!("a parsed call does not parse when written back: {e}\n{xml}"));
            assert_eq!(m2, method, "the method name changed when written back");
            assert_eq!(xmlrpc::method_call_xml(&m2, &p2), xml, "the parameters changed when written back");
        }
        let _ = xmlrpc::parse_method_response(data);
        let _ = xmlrpc::parse_value(data);
    });
}

/// HTTP request heads as the XML-RPC server checks them.
pub fn http_head(data: &[u8]) {
    bounded("http_head", data.len(), BASE, 16, || {
        if let Ok(end) = xmlrpc::check_request_head(data, xmlrpc::MAX_REQUEST_BYTES) {
            assert!(end <= data.len(), "head length {end} beyond the {} bytes given", data.len());
        }
    });
}

/// TCPROS connection headers (as a body and from a stream) and length-prefixed frames. A header
/// that decodes is encoded and must decode to the same fields.
pub fn tcpros(data: &[u8]) {
    bounded("tcpros", data.len(), BASE, 16, || {
        if let Ok(h) = Header::decode(data) {
            let again = Header::decode(&h.encode()[4..]).expect("an encoded header decodes");
            assert_eq!(again, h, "a header changed when encoded again");
        }
        let _ = Header::read(&mut Cursor::new(data));
        let mut c = Cursor::new(data);
        while let Ok(frame) = read_frame(&mut c, MAX_FRAME, "fuzz") {
            assert!(frame.len() <= data.len());
        }
    });
}

/// Decodes `b` as `M`; a message that decodes is encoded, decoded again, and must encode to the
/// same bytes.
fn decode<M: RosMessage>(b: &[u8]) -> Option<M> {
    let m = M::from_bytes(b).ok()?;
    let bytes = m.to_bytes();
    let again =
        M::from_bytes(&bytes).unwrap_or_else(|e| panic!("{}: an encoded message does not decode: {e}", M::TYPE));
    assert_eq!(again.to_bytes(), bytes, "{}: encoding is not stable", M::TYPE);
    Some(m)
}

/// Every message type a node decodes from the network (the first byte picks the type), and what
/// the nodes then do with the ones they interpret themselves: scans and clouds into a costmap's
/// obstacle layer, transforms into a tf buffer and look-ups between all its frames.
pub fn ros_msgs(data: &[u8]) {
    let Some((&pick, b)) = data.split_first() else { return };
    bounded("ros_msgs", data.len(), BASE, 64, || match pick % 24 {
        0 => {
            if let Some(m) = decode::<sensor_msgs::LaserScan>(b) {
                scan_into_costmap(&m)
            }
        }
        1 => {
            if let Some(m) = decode::<sensor_msgs::PointCloud2>(b) {
                if let Ok(points) = ferrobase::ros::move_base::cloud_points(&m) {
                    assert!(points.len() <= m.data.len() / 12, "more points than the data holds");
                }
            }
        }
        2 => {
            if let Some(m) = decode::<tf2_msgs::TFMessage>(b) {
                transforms_into_tf(&m)
            }
        }
        3 => drop(decode::<nav_msgs::Odometry>(b)),
        4 => drop(decode::<nav_msgs::OccupancyGrid>(b)),
        5 => drop(decode::<map_msgs::OccupancyGridUpdate>(b)),
        6 => drop(decode::<move_base_msgs::MoveBaseActionGoal>(b)),
        7 => drop(decode::<actionlib_msgs::GoalID>(b)),
        8 => drop(decode::<actionlib_msgs::GoalStatusArray>(b)),
        9 => drop(decode::<geometry_msgs::PoseStamped>(b)),
        10 => drop(decode::<geometry_msgs::PoseWithCovarianceStamped>(b)),
        11 => drop(decode::<geometry_msgs::Polygon>(b)),
        12 => drop(decode::<geometry_msgs::Twist>(b)),
        13 => drop(decode::<sensor_msgs::Image>(b)),
        14 => drop(decode::<sensor_msgs::CameraInfo>(b)),
        15 => drop(decode::<nav_msgs::Path>(b)),
        16 => drop(decode::<nav_msgs::GetPlanRequest>(b)),
        17 => drop(decode::<nav_msgs::SetMapRequest>(b)),
        18 => drop(decode::<dynamic_reconfigure::ReconfigureRequest>(b)),
        19 => drop(decode::<rosgraph_msgs::Clock>(b)),
        20 => drop(decode::<ferrobase_msgs::FetchActionGoal>(b)),
        21 => drop(decode::<std_msgs::String>(b)),
        22 => drop(decode::<std_msgs::Float32MultiArray>(b)),
        _ => drop(decode::<nav_msgs::GetMapRequest>(b)),
    });
}

/// A scan through move_base's path: the obstacle layer of a 10 m × 5 m costmap, then an update.
fn scan_into_costmap(m: &sensor_msgs::LaserScan) {
    let source = ObservationSourceConfig {
        data_type: DataType::LaserScan,
        marking: true,
        clearing: true,
        inf_is_valid: m.header.seq % 2 == 1,
        ..ObservationSourceConfig::new("scan")
    };
    let cfg = CostmapConfig {
        footprint: FootprintSpec::Radius(0.2),
        plugins: vec![
            PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()),
            PluginConfig::Obstacle(
                "obstacle_layer".into(),
                ObstacleLayerConfig { sources: vec![source.clone()], ..Default::default() },
            ),
        ],
        ..Default::default()
    };
    let mut lc = LayeredCostmap::from_config(&cfg).expect("a fixed costmap configuration");
    let map = Grid {
        info: MapInfo { width: 200, height: 100, resolution: 0.05, origin: Pose2::default() },
        data: vec![0; 200 * 100],
    };
    lc.set_map(&map).expect("a fixed map");
    let scan = CmScan {
        angle_min: m.angle_min,
        angle_increment: m.angle_increment,
        range_min: m.range_min,
        range_max: m.range_max,
        ranges: m.ranges.clone(),
    };
    let sensor = SensorPose { x: 1.0, y: 2.5, z: 0.3, yaw: f64::from(m.time_increment) };
    let _ = lc.add_observation("scan", 0.0, Observation::from_scan(&scan, sensor, &source));
    let _ = lc.update_map(Pose2::new(1.0, 2.5, 0.0), 0.0);
}

/// Transforms as the tf listener takes them, then every look-up between the frames known.
fn transforms_into_tf(m: &tf2_msgs::TFMessage) {
    let mut buf = TfBuffer::new(10.0);
    for (i, t) in m.transforms.iter().enumerate() {
        let s = StampedTransform {
            parent: t.header.frame_id.clone(),
            child: t.child_frame_id.clone(),
            stamp: t.header.stamp.to_secs_f64(),
            translation: [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
            rotation: [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w],
        };
        let _ = buf.insert_received(s, i % 3 == 0, 100.0);
    }
    let frames = buf.frames();
    for a in frames.iter().take(8) {
        for b in frames.iter().take(8) {
            let _ = buf.lookup(a, b, None);
            let _ = buf.lookup(a, b, Some(100.0));
        }
    }
}

/// Legacy PyTorch checkpoints (the pickle reader).
pub fn pth(data: &[u8]) {
    bounded("pth", data.len(), BASE, 1024, || {
        let _ = ferrobase::vision::pth::parse_legacy_pth(data);
    });
}

/// rosparam YAML (costmap parameters) and map_server's map YAML.
pub fn rosyaml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    bounded("rosyaml", data.len(), BASE, 256, || {
        if let Ok(doc) = ferrobase::params::parse_ros_yaml(text) {
            let _ = ferrobase::costmap::params::costmap_config_from_yaml(&doc.value, "global_costmap");
        }
        let _ = ferrobase::map::MapMetadata::from_str(Path::new("/fuzz/map.yaml"), text);
    });
}

/// Map images (PGM P5/P2, PNG), then map_server's pixel conversion. A PNG may hold a thousand
/// times its size in pixels (deflate's ratio), so the bound is that, four channels deep.
pub fn map_image(data: &[u8]) {
    bounded("map_image", data.len(), BASE, 8 * 1100, || {
        let path = Path::new("/fuzz/map.pgm");
        if let Ok(px) = ferrobase::map::decode_image_bytes(path, data) {
            assert_eq!(px.data.len(), px.width as usize * px.height as usize * px.channels as usize);
            let meta = ferrobase::map::MapMetadata::from_str(
                Path::new("/fuzz/map.yaml"),
                "image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
            )
            .expect("a fixed map YAML");
            let cells = ferrobase::map::convert_pixels(&px, &meta);
            assert_eq!(cells.len(), px.width as usize * px.height as usize);
        }
    });
}

/// Sequences of actionlib operations on move_base's action server state machine: goals (stamps
/// from 0 to far in the future), cancels of one goal, of all or by stamp, the executor accepting,
/// succeeding, aborting and preempting, the clock moving on or jumping back. No goal gets two
/// results, results name only goals that were sent, the status list stays bounded, and an
/// accepted goal is the current one.
pub fn action_ops(data: &[u8]) {
    let mut server: SimpleActionServerCore<u32> = SimpleActionServerCore::new("/fuzz");
    let mut now = 1000.0f64;
    let mut sent = 0u32;
    let mut ended = std::collections::BTreeSet::new();
    let end = |e: &StatusEntry, ended: &mut std::collections::BTreeSet<String>, sent: u32| {
        assert!(e.state().is_some_and(GoalState::is_terminal), "a result that is not terminal: {e:?}");
        let known = e.goal_id.id.strip_prefix('g').and_then(|n| n.parse::<u32>().ok()).is_some_and(|n| n < sent)
            || e.goal_id.id.starts_with("/fuzz-");
        assert!(known, "a result for a goal never sent: {e:?}");
        assert!(ended.insert(e.goal_id.id.clone()), "a second result for {}", e.goal_id.id);
    };
    let stamp = |b: u8, now: f64| match b % 4 {
        0 => 0.0,
        1 => now - f64::from(b),
        2 => now + f64::from(b) / 10.0,
        _ => 4.1e9,
    };
    let handle = |evs: Vec<ActionEvent>, ended: &mut std::collections::BTreeSet<String>, sent: u32| {
        for e in evs {
            if let ActionEvent::Result(r) = e {
                end(&r, ended, sent)
            }
        }
    };
    for op in data.chunks(2) {
        let (a, b) = (op[0], op.get(1).copied().unwrap_or(0));
        match a % 9 {
            0 | 1 => {
                let id = if b % 16 == 0 { String::new() } else { format!("g{sent}") };
                sent += 1;
                let evs = server.on_goal(GoalId::new(id, stamp(b, now)), sent, now);
                handle(evs, &mut ended, sent);
            }
            2 => {
                let id = match b % 3 {
                    0 => String::new(),
                    _ => format!("g{}", u32::from(b) % sent.max(1)),
                };
                let evs = server.on_cancel(GoalId::new(id, stamp(b / 3, now)), now);
                handle(evs, &mut ended, sent);
            }
            3 => {
                if let Some(acc) = server.accept_new_goal(now) {
                    assert_eq!(server.current(), Some(&acc.id), "the accepted goal is not the current one");
                    handle(acc.events, &mut ended, sent);
                }
            }
            4 => {
                let r = match b % 3 {
                    0 => server.set_succeeded("done"),
                    1 => server.set_aborted("failed"),
                    _ => server.set_preempted("stopped"),
                };
                if let Ok(e) = r {
                    end(&e, &mut ended, sent)
                }
            }
            5 | 6 => now += f64::from(b) / 20.0,
            7 => {
                if b % 8 == 0 {
                    now -= f64::from(b);
                    server.forget_timeline();
                }
            }
            _ => {
                let list = server.status_list(now);
                assert!(list.len() <= MAX_TRACKERS + 2, "{} status entries", list.len());
            }
        }
    }
}
