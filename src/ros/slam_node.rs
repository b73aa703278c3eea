//! `ferrobase slam_gmapping`: slam_gmapping's node on ferrobase's mapper — subscribes `scan` and
//! reads tf odom → base_link (and base_link → the laser's frame); publishes `map` and
//! `map_metadata` (latched), `~entropy` and the map → odom transform (future-dated by
//! `transform_publish_period`, as gmapping's `tf_delay`); serves `dynamic_map`. gmapping's
//! parameters are read with their meaning where one exists; the particle filter's own are accepted
//! and reported unused. A scan the mapper refuses (NaN ranges only, a changed beam count, a wrong
//! frame, tf missing) is reported and mapping goes on with the next. Simulated time jumping back
//! (a bag played again) starts a new map.

use super::map_server::grid_msg;
use super::msgs::{geometry_msgs as gm, nav_msgs as nm, std_msgs, tf2_msgs, Time};
use super::node::{install_signal_handlers, listen_tf, parse_ros_args, Node, NodeError};
use super::tf::{planar, TfBuffer};
use crate::geometry::LaserScan;
use crate::mapping::{LogOddsModel, MappingError, Slam, SlamConfig, Update};
use crate::params::Value;
use crate::sync::LockExt;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Why the node stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SlamNodeError {
    /// The node.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// A parameter.
    #[error(transparent)]
    Param(#[from] MappingError),
}

/// gmapping's parameters of its particle filter and likelihood search, which this mapper has no
/// use for: accepted, reported unused.
pub const RBPF_ONLY: &[&str] = &[
    "particles",
    "sigma",
    "kernelSize",
    "lstep",
    "astep",
    "iterations",
    "lsigma",
    "ogain",
    "lskip",
    "minimumScore",
    "srr",
    "srt",
    "str",
    "stt",
    "resampleThreshold",
    "llsamplerange",
    "llsamplestep",
    "lasamplerange",
    "lasamplestep",
];

/// The node's settings from gmapping's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct GmappingParams {
    /// The mapper's settings.
    pub slam: SlamConfig,
    /// Occupancy thresholds of the published map.
    pub model: LogOddsModel,
    /// `base_frame` (default: base_link).
    pub base_frame: String,
    /// `odom_frame` (default: odom).
    pub odom_frame: String,
    /// `map_frame` (default: map).
    pub map_frame: String,
    /// `map_update_interval`, s (default: 5.0).
    pub map_update_interval: f64,
    /// `transform_publish_period`, s; 0 publishes no transform (default: 0.05).
    pub transform_publish_period: f64,
    /// Keys read that have no effect here (the RBPF's), and keys not known at all.
    pub unused: Vec<String>,
}

/// Reads gmapping's private parameters.
pub fn gmapping_params(p: &Value) -> Result<GmappingParams, MappingError> {
    let f = |k: &str| p.get(k).and_then(|v| v.as_f64().or_else(|| v.as_i64().map(|i| i as f64)));
    let s = |k: &str, d: &str| p.get(k).and_then(Value::as_str).unwrap_or(d).trim_start_matches('/').to_string();
    // gmapping's own defaults where they differ from the mapper's.
    let mut slam = SlamConfig {
        linear_update: f("linearUpdate").unwrap_or(1.0),
        angular_update: f("angularUpdate").unwrap_or(0.5),
        temporal_update: f("temporalUpdate").unwrap_or(-1.0),
        delta: f("delta").unwrap_or(0.05),
        ..Default::default()
    };
    // maxUrange: the range used for the map; maxRange: beyond it a reading is no return. The
    // mapper clips to the scan's range_max as well.
    let max_range = f("maxRange");
    slam.max_urange = f("maxUrange").unwrap_or(80.0).min(max_range.unwrap_or(f64::INFINITY));
    let bounds = ["xmin", "ymin", "xmax", "ymax"].map(&f);
    if bounds.iter().any(Option::is_some) {
        let [x0, y0, x1, y1] = bounds;
        slam.bounds = Some([x0.unwrap_or(-100.0), y0.unwrap_or(-100.0), x1.unwrap_or(100.0), y1.unwrap_or(100.0)]);
    }
    slam.validate()?;
    let mut model = LogOddsModel::default();
    if let Some(t) = f("occ_thresh") {
        if !(0.0..1.0).contains(&t) {
            return Err(MappingError::Config { key: "occ_thresh", why: format!("{t} must be within 0..1") });
        }
        // gmapping's threshold is on a cell's hit ratio; here on its probability, which a cell
        // passed once (0.4) would exceed below one half.
        model.occupied = t.max(0.55) as f32;
    }
    let known = [
        "base_frame",
        "odom_frame",
        "map_frame",
        "map_update_interval",
        "maxUrange",
        "maxRange",
        "linearUpdate",
        "angularUpdate",
        "temporalUpdate",
        "delta",
        "xmin",
        "ymin",
        "xmax",
        "ymax",
        "occ_thresh",
        "transform_publish_period",
        "throttle_scans",
        "tf_delay",
    ];
    let mut unused = Vec::new();
    if let Value::Mapping(m) = p {
        for k in m.keys().filter_map(Value::as_str) {
            if RBPF_ONLY.contains(&k) {
                unused.push(format!("{k} (gmapping's particle filter; not used by this mapper)"));
            } else if !known.contains(&k) {
                unused.push(format!("{k} (not a slam_gmapping parameter)"));
            }
        }
    }
    let transform_publish_period = f("transform_publish_period").unwrap_or(0.05);
    let map_update_interval = f("map_update_interval").unwrap_or(5.0);
    for (key, v) in
        [("transform_publish_period", transform_publish_period), ("map_update_interval", map_update_interval)]
    {
        if !(v.is_finite() && v >= 0.0) {
            return Err(MappingError::Config { key, why: format!("{v} must be ≥ 0") });
        }
    }
    Ok(GmappingParams {
        slam,
        model,
        base_frame: s("base_frame", "base_link"),
        odom_frame: s("odom_frame", "odom"),
        map_frame: s("map_frame", "map"),
        map_update_interval,
        transform_publish_period,
        unused,
    })
}

/// Runs the node until shutdown.
pub fn run(args: &[String]) -> Result<(), SlamNodeError> {
    let ros = parse_ros_args(args);
    let node = Node::init("slam_gmapping", &ros)?;
    install_signal_handlers();
    let r = run_node(&node);
    node.shutdown();
    r
}

fn run_node(node: &Arc<Node>) -> Result<(), SlamNodeError> {
    let params = node.param("~").unwrap_or(Value::Mapping(Default::default()));
    let cfg = gmapping_params(&params)?;
    for u in &cfg.unused {
        eprintln!("ferrobase slam_gmapping: parameter {u}");
    }
    let mut slam = Slam::new(cfg.slam.clone())?;
    let queue: Arc<Mutex<VecDeque<super::msgs::sensor_msgs::LaserScan>>> = Arc::default();
    let tf = Arc::new(Mutex::new(TfBuffer::new(30.0)));
    listen_tf(node, &tf)?;
    let q = queue.clone();
    node.subscribe::<super::msgs::sensor_msgs::LaserScan>("scan", move |m| {
        let mut q = q.locked();
        q.push_back(m);
        // a mapper that falls behind drops the oldest scans, not the newest
        while q.len() > 50 {
            q.pop_front();
        }
    })?;
    let latest: Arc<Mutex<Option<nm::OccupancyGrid>>> = Arc::default();
    let l = latest.clone();
    node.advertise_service::<nm::GetMap>("dynamic_map", move |_| match l.locked().clone() {
        Some(map) => Ok(nm::GetMapResponse { map }),
        None => Err("no map yet".into()),
    })?;
    let map_pub = node.advertise::<nm::OccupancyGrid>("map", 1, true)?;
    let meta_pub = node.advertise::<nm::MapMetaData>("map_metadata", 1, true)?;
    // Latched, unlike gmapping's: a tool that subscribes between map updates still gets a value.
    let entropy_pub = node.advertise::<std_msgs::Float64>("~entropy", 1, true)?;
    let tf_pub = node.advertise::<tf2_msgs::TFMessage>("/tf", 100, false)?;

    let mut laser_frame: Option<String> = None;
    // map_update_interval and transform_publish_period run on the node's clock (simulated time
    // when a bag is played with --clock).
    let clock = node.clock().clone();
    let mut last_map: Option<f64> = None;
    let mut new_keyframes = false;
    let mut last_tf = f64::NEG_INFINITY;
    let mut last_warning = Instant::now() - Duration::from_secs(10);
    let mut warn = |text: String| {
        if last_warning.elapsed() >= Duration::from_secs(1) {
            last_warning = Instant::now();
            eprintln!("ferrobase slam_gmapping: {text}");
        }
    };
    eprintln!("ferrobase slam_gmapping: {} up, waiting for scans", node.name);
    let mut jumps = clock.jumps();
    while !node.is_shutdown() {
        // Time went backwards (a bag played again): what was mapped is on the old timeline, so a
        // new map starts, as a freshly started slam_gmapping would; tf's buffer clears itself.
        if clock.jumps() != jumps {
            jumps = clock.jumps();
            slam = Slam::new(cfg.slam.clone())?;
            laser_frame = None;
            queue.locked().clear();
            *latest.locked() = None;
            (last_map, new_keyframes, last_tf) = (None, false, f64::NEG_INFINITY);
            eprintln!("ferrobase slam_gmapping: time jumped back: the map starts over");
        }
        let next = queue.locked().pop_front();
        if let Some(scan) = next {
            let stamp = scan.header.stamp.to_secs_f64();
            let frame = scan.header.frame_id.trim_start_matches('/').to_string();
            match &laser_frame {
                Some(f) if *f != frame => {
                    warn(format!("scan in frame \"{frame}\", the first was in \"{f}\": ignored"));
                    continue;
                }
                _ => {}
            }
            let (odom, laser) = {
                let b = tf.locked();
                (
                    b.lookup_with_tolerance(&cfg.odom_frame, &cfg.base_frame, Some(stamp), 0.1),
                    b.lookup_with_tolerance(&cfg.base_frame, &frame, Some(stamp), 0.1),
                )
            };
            let (odom, laser) = match (odom, laser) {
                (Ok(o), Ok(l)) => (planar(&o), planar(&l)),
                (Err(e), _) => {
                    warn(format!("no tf {} → {} at {stamp:.3}: {e}", cfg.odom_frame, cfg.base_frame));
                    continue;
                }
                (_, Err(e)) => {
                    warn(format!("no tf {} → {frame} (the scan's frame) at {stamp:.3}: {e}", cfg.base_frame));
                    continue;
                }
            };
            if laser_frame.is_none() {
                slam.set_laser_pose(laser);
                laser_frame = Some(frame);
            }
            let ls = LaserScan::from(scan);
            match slam.add_scan(stamp, odom, &ls) {
                Ok(Update::Keyframe { .. }) => new_keyframes = true,
                Ok(Update::Skipped) => {}
                Err(e) => warn(format!("scan at {stamp:.3} refused: {e}")),
            }
        } else {
            std::thread::sleep(Duration::from_millis(5));
        }
        let now = clock.steady();
        let due = last_map.map_or(true, |t| now - t >= cfg.map_update_interval || now < t);
        if new_keyframes && due {
            new_keyframes = false;
            last_map = Some(now);
            let grid = slam.log_odds(cfg.model);
            let entropy = grid.entropy();
            let msg = grid_msg(&grid.to_grid(), &cfg.map_frame, node.now());
            meta_pub.publish(&msg.info);
            map_pub.publish(&msg);
            entropy_pub.publish(&std_msgs::Float64 { data: entropy });
            *latest.locked() = Some(msg);
        }
        if cfg.transform_publish_period > 0.0
            && laser_frame.is_some()
            && (now - last_tf >= cfg.transform_publish_period || now < last_tf)
        {
            last_tf = now;
            let t = slam.map_to_odom();
            let stamp = Time::from_secs_f64(node.now().to_secs_f64() + cfg.transform_publish_period);
            let tr = gm::TransformStamped::planar(&cfg.map_frame, &cfg.odom_frame, stamp, t.x, t.y, t.yaw);
            tf_pub.publish(&tf2_msgs::TFMessage { transforms: vec![tr] });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gmapping_parameters_keep_their_meaning() {
        let p: Value = crate::params::from_str(
            "{linearUpdate: 0.5, angularUpdate: 0.3, delta: 0.1, maxUrange: 6.0, maxRange: 8.0, particles: 30, \
             srr: 0.1, map_update_interval: 2.0, base_frame: base_footprint, occ_thresh: 0.25, bogus: 1}",
        )
        .unwrap();
        let g = gmapping_params(&p).unwrap();
        assert_eq!((g.slam.linear_update, g.slam.angular_update, g.slam.delta), (0.5, 0.3, 0.1));
        assert_eq!(g.slam.max_urange, 6.0);
        assert_eq!(g.base_frame, "base_footprint");
        assert_eq!(g.map_update_interval, 2.0);
        assert!(g.unused.iter().any(|u| u.starts_with("particles")));
        assert!(g.unused.iter().any(|u| u.starts_with("srr")));
        assert!(g.unused.iter().any(|u| u.starts_with("bogus (not a slam_gmapping parameter)")));
        let bad: Value = crate::params::from_str("{delta: -1}").unwrap();
        assert!(matches!(gmapping_params(&bad), Err(MappingError::Config { key: "delta", .. })));
    }
}
