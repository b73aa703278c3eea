//! `ferrobase map_server map.yaml`: map_server's topics and services — latched `map` and
//! `map_metadata`, `static_map` (nav_msgs/GetMap) and `change_map` (nav_msgs/LoadMap) — and
//! `ferrobase map save [-f base]`, map_saver's equivalent for a live `map` topic.

use super::msgs::{geometry_msgs as gm, nav_msgs as nm, std_msgs, Time};
use super::node::{install_signal_handlers, parse_ros_args, Node, NodeError};
use crate::map::{load_map, save_map, MapInfo, OccupancyGrid, SaveThresholds};
use crate::sync::LockExt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Why a map node stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapNodeError {
    /// Usage.
    #[error("usage: {0}")]
    Usage(&'static str),
    /// The node.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// Loading or saving the map.
    #[error(transparent)]
    Map(#[from] crate::map::MapError),
    /// No map arrived.
    #[error("no map on {0} within {1} s")]
    NoMap(String, u64),
}

/// The ROS message of a grid, in `frame`, stamped `stamp`.
pub fn grid_msg(g: &OccupancyGrid, frame: &str, stamp: Time) -> nm::OccupancyGrid {
    nm::OccupancyGrid {
        header: std_msgs::Header { seq: 0, stamp, frame_id: frame.into() },
        info: meta_msg(&g.info, stamp),
        data: g.data.clone(),
    }
}

fn meta_msg(i: &MapInfo, stamp: Time) -> nm::MapMetaData {
    let o = i.origin;
    nm::MapMetaData {
        map_load_time: stamp,
        resolution: i.resolution,
        width: i.width,
        height: i.height,
        origin: gm::Pose {
            position: gm::Point { x: o.x, y: o.y, z: 0.0 },
            orientation: gm::Quaternion { x: 0.0, y: 0.0, z: (o.yaw / 2.0).sin(), w: (o.yaw / 2.0).cos() },
        },
    }
}

/// A grid from its ROS message.
pub fn grid_of(m: &nm::OccupancyGrid) -> OccupancyGrid {
    let o = &m.info.origin;
    let q = &o.orientation;
    let yaw = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    OccupancyGrid {
        info: MapInfo {
            width: m.info.width,
            height: m.info.height,
            resolution: m.info.resolution,
            origin: crate::geometry::Pose2::new(o.position.x, o.position.y, yaw),
        },
        data: m.data.clone(),
    }
}

/// `file:///a/b.yaml` or a plain path → a path (`package://` is not resolved here).
fn url_path(url: &str) -> Option<PathBuf> {
    if let Some(p) = url.strip_prefix("file://") {
        Some(PathBuf::from(p))
    } else if url.contains("://") {
        None
    } else {
        Some(PathBuf::from(url))
    }
}

/// Runs map_server: `args` are what follows `map_server` (the map YAML and ROS arguments).
pub fn run(args: &[String]) -> Result<(), MapNodeError> {
    let ros = parse_ros_args(args);
    let Some(yaml) = ros.rest.first().cloned() else {
        return Err(MapNodeError::Usage("ferrobase map_server MAP.yaml [ROS args]"));
    };
    let loaded = load_map(Path::new(&yaml))?;
    let node = Node::init("map_server", &ros)?;
    install_signal_handlers();
    let frame = node.param("~frame_id").and_then(|v| v.as_str().map(str::to_string)).unwrap_or_else(|| "map".into());
    let map_pub = node.advertise::<nm::OccupancyGrid>("map", 1, true)?;
    let meta_pub = node.advertise::<nm::MapMetaData>("map_metadata", 1, true)?;
    let current = Arc::new(Mutex::new(grid_msg(&loaded.grid, &frame, node.now())));
    {
        let m = current.locked().clone();
        meta_pub.publish(&m.info);
        map_pub.publish(&m);
        eprintln!("ferrobase map_server: {yaml}: {}x{} at {} m/cell", m.info.width, m.info.height, m.info.resolution);
    }
    let c = current.clone();
    node.advertise_service::<nm::GetMap>("static_map", move |_| Ok(nm::GetMapResponse { map: c.locked().clone() }))?;
    let (c, mp, mt, fr, clock) =
        (current.clone(), map_pub.clone(), meta_pub.clone(), frame.clone(), node.clock().clone());
    node.advertise_service::<nm::LoadMap>("change_map", move |req| {
        let fail = |result| Ok(nm::LoadMapResponse { map: Default::default(), result });
        let Some(path) = url_path(&req.map_url) else {
            eprintln!("ferrobase map_server: change_map: cannot resolve {}", req.map_url);
            return fail(nm::LoadMapResponse::RESULT_UNDEFINED_FAILURE);
        };
        if !path.is_file() {
            return fail(nm::LoadMapResponse::RESULT_MAP_DOES_NOT_EXIST);
        }
        match load_map(&path) {
            Ok(l) => {
                let m = grid_msg(&l.grid, &fr, clock.now());
                mt.publish(&m.info);
                mp.publish(&m);
                *c.locked() = m.clone();
                Ok(nm::LoadMapResponse { map: m, result: nm::LoadMapResponse::RESULT_SUCCESS })
            }
            Err(e) => {
                eprintln!("ferrobase map_server: change_map {}: {e}", path.display());
                let code = match e {
                    crate::map::MapError::Yaml { .. }
                    | crate::map::MapError::MissingKey { .. }
                    | crate::map::MapError::InvalidKey { .. } => nm::LoadMapResponse::RESULT_INVALID_MAP_METADATA,
                    _ => nm::LoadMapResponse::RESULT_INVALID_MAP_DATA,
                };
                fail(code)
            }
        }
    })?;
    while !node.is_shutdown() {
        std::thread::sleep(Duration::from_millis(100));
    }
    node.shutdown();
    Ok(())
}

/// `ferrobase map save [-f base] [--occ 65] [--free 25] [ROS args]`: waits for one map on `map`
/// and writes `base.pgm` + `base.yaml` as map_saver does.
pub fn save(args: &[String]) -> Result<(), MapNodeError> {
    let ros = parse_ros_args(args);
    let mut base = PathBuf::from("map");
    let mut t = SaveThresholds::default();
    let mut it = ros.rest.iter();
    while let Some(a) = it.next() {
        let mut val = || it.next().ok_or(MapNodeError::Usage("ferrobase map save [-f base] [--occ N] [--free N]"));
        match a.as_str() {
            "-f" => base = PathBuf::from(val()?),
            "--occ" => t.occupied = val()?.parse().map_err(|_| MapNodeError::Usage("--occ takes 0..100"))?,
            "--free" => t.free = val()?.parse().map_err(|_| MapNodeError::Usage("--free takes 0..100"))?,
            _ => return Err(MapNodeError::Usage("ferrobase map save [-f base] [--occ N] [--free N]")),
        }
    }
    let node = Node::init("map_saver", &ros)?;
    let got: Arc<Mutex<Option<nm::OccupancyGrid>>> = Arc::new(Mutex::new(None));
    let g = got.clone();
    node.subscribe::<nm::OccupancyGrid>("map", move |m| *g.locked() = Some(m))?;
    let start = Instant::now();
    let timeout = 30;
    let msg = loop {
        if let Some(m) = got.locked().take() {
            break m;
        }
        if start.elapsed() > Duration::from_secs(timeout) || node.is_shutdown() {
            node.shutdown();
            return Err(MapNodeError::NoMap(node.resolve("map"), timeout));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    node.shutdown();
    let grid = grid_of(&msg);
    let (pgm, yaml) = save_map(&grid, &base, t)?;
    eprintln!(
        "ferrobase map save: {}x{} → {} and {}",
        grid.info.width,
        grid.info.height,
        pgm.display(),
        yaml.display()
    );
    Ok(())
}
