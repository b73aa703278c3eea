//! `ferrobase amcl`: amcl's node on ferrobase's particle filter — subscribes `scan`,
//! `initialpose` and `map` (or calls `static_map` when `use_map_topic` is false), publishes
//! `amcl_pose`, `particlecloud` and the `map → odom` transform, and serves
//! `global_localization`, `request_nomotion_update` and `set_map`.

use super::map_server::grid_of;
use super::msgs::{geometry_msgs as gm, nav_msgs as nm, sensor_msgs as sm, std_msgs, std_srvs, tf2_msgs, Time};
use super::node::{install_signal_handlers, listen_tf, parse_ros_args, Node, NodeError};
use super::reconfigure::{ConfigSpec, ParamValue, ReconfigureServer};
use super::tcpros::call_service;
use super::tf::TfBuffer;
use crate::costmap::observation::LaserScan;
use crate::geometry::Pose2;
use crate::localization::{Amcl, AmclConfig};
use serde_yaml::Value;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Why the node stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AmclNodeError {
    /// The node.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// A parameter.
    #[error("parameter: {0}")]
    Param(String),
}

/// Why an `initialpose` message was ignored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InitialPoseError {
    /// Not in the global frame (amcl's check; an empty frame id is taken as the global frame,
    /// with amcl's warning).
    #[error("ignoring initial pose in frame \"{frame}\"; initial poses must be in the global frame, \"{global}\"")]
    Frame {
        /// The message's frame.
        frame: String,
        /// amcl's `global_frame_id`.
        global: String,
    },
    /// A position, orientation or covariance that is not finite (or an orientation of zero length).
    #[error("ignoring initial pose: {0} is not finite")]
    NotFinite(&'static str),
}

/// The pose and the (xx, yy, aa) variances an `initialpose` message sets, checked as amcl does
/// (the frame) and for finiteness (a NaN would spread over every particle).
pub fn initial_pose_of(
    m: &gm::PoseWithCovarianceStamped,
    global_frame: &str,
) -> Result<(Pose2, [f64; 3]), InitialPoseError> {
    let frame = m.header.frame_id.strip_prefix('/').unwrap_or(&m.header.frame_id);
    if frame.is_empty() {
        eprintln!("ferrobase amcl: received an initial pose with an empty frame_id; you should always supply one");
    } else if frame != global_frame.strip_prefix('/').unwrap_or(global_frame) {
        return Err(InitialPoseError::Frame { frame: m.header.frame_id.clone(), global: global_frame.into() });
    }
    let q = &m.pose.pose;
    if !(q.position.x.is_finite() && q.position.y.is_finite()) {
        return Err(InitialPoseError::NotFinite("the position"));
    }
    let yaw = q.orientation.yaw();
    if !yaw.is_finite() {
        return Err(InitialPoseError::NotFinite("the orientation"));
    }
    let cv = &m.pose.covariance;
    let cov = [cv[0], cv[7], cv[35]];
    if cov.iter().any(|c| !c.is_finite()) {
        return Err(InitialPoseError::NotFinite("the covariance"));
    }
    Ok((Pose2::new(q.position.x, q.position.y, yaw), cov))
}

fn pose_msg(p: Pose2) -> gm::Pose {
    gm::Pose { position: gm::Point { x: p.x, y: p.y, z: 0.0 }, orientation: gm::Quaternion::from_yaw(p.yaw) }
}

/// `a ∘ b` in SE(2).
fn compose(a: Pose2, b: Pose2) -> Pose2 {
    let (s, c) = a.yaw.sin_cos();
    Pose2::new(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, a.yaw + b.yaw)
}

/// The inverse in SE(2).
fn inverse(a: Pose2) -> Pose2 {
    let (s, c) = a.yaw.sin_cos();
    Pose2::new(-(c * a.x + s * a.y), s * a.x - c * a.y, -a.yaw)
}

#[derive(Default)]
struct Inbox {
    scan: Option<sm::LaserScan>,
    initial: Option<gm::PoseWithCovarianceStamped>,
    map: Option<nm::OccupancyGrid>,
    global: bool,
    nomotion: bool,
}

/// Runs the node until shutdown.
pub fn run(args: &[String]) -> Result<(), AmclNodeError> {
    let ros = parse_ros_args(args);
    let node = Node::init("amcl", &ros)?;
    install_signal_handlers();
    let r = run_node(&node);
    node.shutdown();
    r
}

/// What amcl's node reads from its parameters besides the filter's settings (frames, outputs,
/// timing); read again after a dynamic_reconfigure change.
struct NodeSettings {
    global_frame: String,
    odom_frame: String,
    base_frame: String,
    tf_broadcast: bool,
    tolerance: f64,
    save_pose_rate: f64,
}

impl NodeSettings {
    fn from_params(params: &Value) -> Self {
        let s =
            |k: &str, d: &str| params.get(k).and_then(Value::as_str).unwrap_or(d).trim_start_matches('/').to_string();
        Self {
            global_frame: s("global_frame_id", "map"),
            odom_frame: s("odom_frame_id", "odom"),
            base_frame: s("base_frame_id", "base_link"),
            tf_broadcast: params.get("tf_broadcast").and_then(Value::as_bool).unwrap_or(true),
            tolerance: params.get("transform_tolerance").and_then(Value::as_f64).unwrap_or(0.1),
            // amcl writes its estimate back as ~initial_pose_* / ~initial_cov_* every
            // save_pose_rate s, so a restarted node starts where the robot is.
            save_pose_rate: params.get("save_pose_rate").and_then(Value::as_f64).unwrap_or(0.5),
        }
    }
}

fn run_node(node: &Arc<Node>) -> Result<(), AmclNodeError> {
    let mut params = node.param("~").unwrap_or(Value::Mapping(Default::default()));
    let (mut cfg, warnings) = AmclConfig::from_params(&params).map_err(|e| AmclNodeError::Param(e.to_string()))?;
    for w in warnings {
        eprintln!("ferrobase amcl: {w}");
    }
    let mut ns = NodeSettings::from_params(&params);
    let use_map_topic = params.get("use_map_topic").and_then(Value::as_bool).unwrap_or(false);
    let mut last_save = 0.0f64;
    // dynamic_reconfigure (AMCL.cfg) at ~: a request must still read as an amcl configuration.
    let tree = params.clone();
    let validate = Box::new(move |values: &[(String, ParamValue)]| {
        let mut t = tree.clone();
        for (k, v) in values {
            if let Value::Mapping(m) = &mut t {
                m.insert(Value::String(k.clone()), v.to_yaml());
            }
        }
        let min = values.iter().find(|(k, _)| k == "min_particles").map(|(_, v)| v.clone());
        let max = values.iter().find(|(k, _)| k == "max_particles").map(|(_, v)| v.clone());
        if let (Some(ParamValue::Int(lo)), Some(ParamValue::Int(hi))) = (min, max) {
            if lo > hi {
                return Err(format!("min_particles {lo} > max_particles {hi}"));
            }
        }
        AmclConfig::from_params(&t).map(|_| ()).map_err(|e| e.to_string())
    });
    let spec = ConfigSpec::shipped("AMCL").map_err(|e| AmclNodeError::Param(e.to_string()))?;
    let reconf = ReconfigureServer::start(node, "~", spec, Some(&params), validate)?;

    let inbox = Arc::new(Mutex::new(Inbox::default()));
    let tf = Arc::new(Mutex::new(TfBuffer::new(10.0)));
    listen_tf(node, &tf)?;
    let ib = inbox.clone();
    node.subscribe::<sm::LaserScan>("scan", move |m| ib.lock().unwrap_or_else(|e| e.into_inner()).scan = Some(m))?;
    let ib = inbox.clone();
    node.subscribe::<gm::PoseWithCovarianceStamped>("initialpose", move |m| {
        ib.lock().unwrap_or_else(|e| e.into_inner()).initial = Some(m)
    })?;
    if use_map_topic {
        let ib = inbox.clone();
        node.subscribe::<nm::OccupancyGrid>("map", move |m| {
            ib.lock().unwrap_or_else(|e| e.into_inner()).map = Some(m)
        })?;
    }
    let ib = inbox.clone();
    node.advertise_service::<std_srvs::Empty>("global_localization", move |_| {
        ib.lock().unwrap_or_else(|e| e.into_inner()).global = true;
        Ok(std_srvs::EmptyResponse {})
    })?;
    let ib = inbox.clone();
    node.advertise_service::<std_srvs::Empty>("request_nomotion_update", move |_| {
        ib.lock().unwrap_or_else(|e| e.into_inner()).nomotion = true;
        Ok(std_srvs::EmptyResponse {})
    })?;
    let ib = inbox.clone();
    node.advertise_service::<nm::SetMap>("set_map", move |req| {
        let mut i = ib.lock().unwrap_or_else(|e| e.into_inner());
        i.map = Some(req.map);
        i.initial = Some(req.initial_pose);
        Ok(nm::SetMapResponse { success: true })
    })?;
    let pose_pub = node.advertise::<gm::PoseWithCovarianceStamped>("amcl_pose", 2, true)?;
    let cloud_pub = node.advertise::<gm::PoseArray>("particlecloud", 2, true)?;
    let tf_pub = node.advertise::<tf2_msgs::TFMessage>("/tf", 100, false)?;

    let mut amcl: Option<Amcl> = None;
    let mut map_to_odom: Option<Pose2> = None;
    let mut last_service_try = f64::NEG_INFINITY;
    let mut last_grid = None;
    let clock = node.clock().clone();
    let mut jumps = clock.jumps();
    eprintln!("ferrobase amcl: {} up, waiting for the map", node.name);
    while !node.is_shutdown() {
        let mut ib = std::mem::take(&mut *inbox.lock().unwrap_or_else(|e| e.into_inner()));
        let elapsed = clock.steady();
        if clock.jumps() != jumps {
            // Time went backwards (a bag played again): the filter starts over from the initial
            // pose, as a freshly started amcl would; tf's buffer clears itself.
            jumps = clock.jumps();
            (last_save, last_service_try) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
            map_to_odom = None;
            if let Some(grid) = &last_grid {
                amcl = Some(Amcl::new(cfg.clone(), grid, 1));
                eprintln!("ferrobase amcl: time jumped back: the filter starts again from the initial pose");
            }
        }
        // The map: from the topic / set_map, or static_map until it answers.
        if ib.map.is_none() && amcl.is_none() && !use_map_topic && elapsed - last_service_try > 1.0 {
            last_service_try = elapsed;
            let name = node.resolve("static_map");
            match node.master().lookup_service(&name) {
                Ok(uri) => match call_service::<nm::GetMap>(&uri, &node.name, &name, &nm::GetMapRequest {}) {
                    Ok(r) => ib.map = Some(r.map),
                    Err(e) => eprintln!("ferrobase amcl: {name}: {e}"),
                },
                Err(_) => eprintln!("ferrobase amcl: waiting for the {name} service"),
            }
        }
        if let Some(m) = ib.map.take() {
            let grid = grid_of(&m);
            let mut c = cfg.clone();
            if let Some(e) = amcl.as_ref().and_then(Amcl::last_estimate) {
                c.initial_pose = e.pose;
            }
            eprintln!("ferrobase amcl: map {}x{} at {} m", grid.info.width, grid.info.height, grid.info.resolution);
            amcl = Some(Amcl::new(c, &grid, 1));
            last_grid = Some(grid);
        }
        // A dynamic_reconfigure change: as amcl, the filter is made again with the new settings
        // around the last estimate (whatever changed), and the frames are read again.
        if let Some(change) = reconf.take_change() {
            let mut t = params.clone();
            for (k, v) in change.values.iter().filter(|(k, _)| change.changed.contains(k)) {
                if let Value::Mapping(m) = &mut t {
                    m.insert(Value::String(k.clone()), v.to_yaml());
                }
            }
            match AmclConfig::from_params(&t) {
                Ok((c, _)) => {
                    (params, cfg, ns) = (t.clone(), c, NodeSettings::from_params(&t));
                    if let (Some(a), Some(grid)) = (amcl.as_ref(), &last_grid) {
                        let mut c = cfg.clone();
                        if let Some(e) = a.last_estimate() {
                            (c.initial_pose, c.initial_cov) = (e.pose, e.cov);
                        }
                        amcl = Some(Amcl::new(c, grid, 1));
                    }
                    eprintln!(
                        "ferrobase amcl: reconfigured ({}); the filter starts again from the estimate",
                        change.changed.join(", ")
                    );
                }
                Err(e) => eprintln!("ferrobase amcl: reconfiguration not applied: {e}"),
            }
        }
        let Some(a) = amcl.as_mut() else {
            std::thread::sleep(Duration::from_millis(50));
            continue;
        };
        if let Some(p) = ib.initial.take() {
            match initial_pose_of(&p, &ns.global_frame) {
                Ok((pose, cov)) => {
                    a.set_pose(pose, cov);
                    eprintln!("ferrobase amcl: initial pose ({:.2}, {:.2}, {:.2})", pose.x, pose.y, pose.yaw);
                }
                Err(e) => eprintln!("ferrobase amcl: {e}"),
            }
        }
        if ib.global {
            a.global_localization();
        }
        if ib.nomotion {
            a.request_nomotion_update();
        }
        let Some(scan) = ib.scan.take() else {
            std::thread::sleep(Duration::from_millis(10));
            continue;
        };
        let stamp = scan.header.stamp.to_secs_f64();
        let (odom, laser) = {
            let b = tf.lock().unwrap_or_else(|e| e.into_inner());
            let odom = b.lookup_with_tolerance(&ns.odom_frame, &ns.base_frame, Some(stamp), ns.tolerance);
            let laser = b.lookup_with_tolerance(&ns.base_frame, &scan.header.frame_id, Some(stamp), ns.tolerance);
            (odom, laser)
        };
        let (Ok(odom), Ok(laser)) = (odom, laser) else {
            continue;
        };
        let to2 = |iso: nalgebra::Isometry3<f64>| {
            let t = iso.translation.vector;
            Pose2::new(t.x, t.y, iso.rotation.euler_angles().2)
        };
        let (odom, laser) = (to2(odom), to2(laser));
        let ls = LaserScan {
            angle_min: scan.angle_min,
            angle_increment: scan.angle_increment,
            range_min: scan.range_min,
            range_max: scan.range_max,
            ranges: scan.ranges,
        };
        let updated = a.on_scan(&ls, laser, odom);
        if let Some(e) = a.pose(odom) {
            map_to_odom = Some(compose(e.pose, inverse(odom)));
            if ns.save_pose_rate > 0.0 && elapsed - last_save >= 1.0 / ns.save_pose_rate {
                last_save = elapsed;
                let m = node.master();
                for (k, v) in [
                    ("initial_pose_x", e.pose.x),
                    ("initial_pose_y", e.pose.y),
                    ("initial_pose_a", e.pose.yaw),
                    ("initial_cov_xx", e.cov[0]),
                    ("initial_cov_yy", e.cov[1]),
                    ("initial_cov_aa", e.cov[2]),
                ] {
                    let _ = m.set_param(&format!("{}/{k}", node.name), &super::xmlrpc::Value::Double(v));
                }
            }
            if updated {
                let mut cov = [0.0; 36];
                (cov[0], cov[7], cov[35]) = (e.cov[0], e.cov[1], e.cov[2]);
                pose_pub.publish(&gm::PoseWithCovarianceStamped {
                    header: std_msgs::Header { seq: 0, stamp: scan.header.stamp, frame_id: ns.global_frame.clone() },
                    pose: gm::PoseWithCovariance { pose: pose_msg(e.pose), covariance: cov },
                });
                cloud_pub.publish(&gm::PoseArray {
                    header: std_msgs::Header { seq: 0, stamp: clock.now(), frame_id: ns.global_frame.clone() },
                    poses: a.particles().iter().map(|(p, _)| pose_msg(*p)).collect(),
                });
            }
        }
        // map → odom, future-dated by transform_tolerance as amcl does.
        if let (true, Some(t)) = (ns.tf_broadcast, map_to_odom) {
            let stamp = Time::from_secs_f64(stamp + ns.tolerance);
            let tr = gm::TransformStamped::planar(&ns.global_frame, &ns.odom_frame, stamp, t.x, t.y, t.yaw);
            tf_pub.publish(&tf2_msgs::TFMessage { transforms: vec![tr] });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn se2_algebra() {
        let a = Pose2::new(1.0, 2.0, 0.5);
        let b = Pose2::new(-0.3, 0.7, -1.2);
        let id = compose(a, inverse(a));
        assert!(id.x.abs() < 1e-12 && id.y.abs() < 1e-12 && id.yaw.abs() < 1e-12);
        // map→odom ∘ odom→base = map→base
        let m2o = compose(a, inverse(b));
        let back = compose(m2o, b);
        assert!((back.x - a.x).abs() < 1e-12 && (back.y - a.y).abs() < 1e-12 && (back.yaw - a.yaw).abs() < 1e-12);
    }
}
