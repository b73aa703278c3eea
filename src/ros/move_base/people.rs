//! The people tracker inside move_base, as the simulator runs it: when a costmap has a people
//! layer (`ferrobase::PeopleLayer` or `social_navigation_layers::ProxemicLayer`), the scans of
//! one laser source are tracked in the global frame (returns on a static layer's lethal cells
//! dropped), and after each scan the tracks go to both costmaps' people layers and to the
//! executive (waiting, DWA), and out on `~people` and `~people_markers` for rviz. People from
//! another source (a camera, an external tracker, `ferrobase people_tracker`) given as
//! `geometry_msgs/PoseArray` on `~people_tracker/external_topic` enter the next scan's update as
//! detections of their own σ (the tracker estimates their velocity).

use super::super::msgs::{geometry_msgs as gm, sensor_msgs as sm, visualization_msgs as vm};
use super::super::node::{Node, NodeError};
use super::super::people::{check_scan, marker_array, pose_array, LaserPeople, ScanError};
use super::super::tcpros::Publisher;
use super::super::tf::TfBuffer;
use super::observe::Source;
use super::MoveBaseError;
use crate::costmap::config::DataType;
use crate::costmap::LayeredCostmap;
use crate::navigation::{Executive, StackConfig};
use crate::params::{Namespace, Value};
use crate::perception::people::{Detection, DetectionKind, PeopleTracker, PeopleTrackerConfig};
use crate::sync::LockExt;
use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::Mutex;

/// A return within this distance of a lethal cell of a static layer is the map's, metres (the
/// simulator's margin).
const STATIC_MARGIN_M: f64 = 0.1;

/// External PoseArrays queued between two tracked scans, at most (the oldest goes), and the
/// poses taken from one.
const MAX_EXTERNAL: (usize, usize) = (16, 256);

/// People from another source, queued until the next tracked scan.
struct External {
    queue: Arc<Mutex<VecDeque<gm::PoseArray>>>,
    sigma_m: f64,
}

/// The tracker, the source it reads and where its tracks go.
pub(super) struct People {
    tracking: LaserPeople,
    external: Option<External>,
    /// The observation source whose scans are tracked.
    pub source: String,
    poses: Publisher<gm::PoseArray>,
    markers: Publisher<vm::MarkerArray>,
}

/// Where one scan's tracks go.
pub(super) struct Targets<'a> {
    pub global: &'a mut LayeredCostmap,
    pub local: &'a mut LayeredCostmap,
    pub exec: &'a mut Executive,
    pub tf: &'a Mutex<TfBuffer>,
    pub frame: &'a str,
    pub tolerance: f64,
}

impl People {
    /// The tracker when a costmap of `stack` has a people layer, else `None`. Its settings are
    /// `~people_tracker/*` (named as [`PeopleTrackerConfig`]'s fields); it reads the laser source
    /// `~people_tracker/source` (default: the first `LaserScan` source of the costmaps).
    pub fn start(
        node: &Arc<Node>,
        params: &Value,
        stack: &StackConfig,
        sources: &[Source],
    ) -> Result<Option<Self>, MoveBaseError> {
        if !crate::sim::has_people_layer(stack) {
            return Ok(None);
        }
        let empty = Value::Null;
        let root = Namespace::new(&node.name, params)?;
        let ns = Namespace::new(&root.full("people_tracker"), params.get("people_tracker").unwrap_or(&empty))?;
        let cfg = PeopleTrackerConfig::from_params(&ns)?;
        let lasers: Vec<&Source> = sources.iter().filter(|s| s.data_type == DataType::LaserScan).collect();
        let source = match ns.get("source") {
            Some(p) => {
                let name = p.str()?;
                if !lasers.iter().any(|s| s.name == name) {
                    let known: Vec<&str> = lasers.iter().map(|s| s.name.as_str()).collect();
                    let why = format!("{name:?} is not a LaserScan observation source (those are {known:?})");
                    return Err(crate::params::ParamError::new(ns.full("source"), why).into());
                }
                name.to_string()
            }
            None => match lasers.first() {
                Some(s) => s.name.clone(),
                None => {
                    eprintln!("ferrobase {}: a people layer but no LaserScan source: no people tracked", node.name);
                    return Ok(None);
                }
            },
        };
        for p in ns.params() {
            let k = ns.key_of(&p);
            if !["source", "external_topic", "external_sigma_m"].contains(&k) && !PeopleTrackerConfig::KEYS.contains(&k)
            {
                eprintln!("ferrobase {}: {}", node.name, Namespace::unknown(&p, "a people tracker"));
            }
        }
        let tracking = LaserPeople::new(PeopleTracker::new(cfg)?);
        let (poses, markers) = advertise(node)?;
        eprintln!("ferrobase {}: tracking people on the {source} scans", node.name);
        let external = match ns.get("external_topic") {
            Some(p) => {
                let topic = p.str()?;
                let sigma_m = ns.f64_or("external_sigma_m", 0.1)?;
                if sigma_m <= 0.0 {
                    let why = format!("{sigma_m} must be > 0");
                    return Err(crate::params::ParamError::new(ns.full("external_sigma_m"), why).into());
                }
                let queue: Arc<Mutex<VecDeque<gm::PoseArray>>> = Arc::default();
                let q = queue.clone();
                node.subscribe::<gm::PoseArray>(topic, move |m| {
                    let mut q = q.locked();
                    if q.len() >= MAX_EXTERNAL.0 {
                        q.pop_front();
                    }
                    q.push_back(m);
                })?;
                eprintln!("ferrobase {}: people from {} fused (σ {sigma_m} m)", node.name, node.resolve(topic));
                Some(External { queue, sigma_m })
            }
            None => None,
        };
        Ok(Some(Self { tracking, external, source, poses, markers }))
    }

    /// One scan of the tracked source: the tracks after it go to the costmaps and the
    /// executive, and are published.
    pub fn on_scan(&mut self, m: sm::LaserScan, to: &mut Targets<'_>) -> Result<(), ScanError> {
        check_scan(&m)?;
        let stamp = m.header.stamp;
        let sensor = LaserPeople::sensor_pose(&to.tf.locked(), to.frame, &m, to.tolerance)?;
        let external = self.external.as_ref().map_or_else(Vec::new, |e| e.detections(to));
        let global = &*to.global;
        let is_static = |p: crate::geometry::Point2| global.static_blocked(p.x, p.y, STATIC_MARGIN_M);
        let people = self.tracking.update(m, sensor, &is_static, &external)?;
        let t = stamp.to_secs_f64();
        to.global.set_people(people, t);
        to.local.set_people(people, t);
        to.exec.set_people(people, t);
        self.poses.publish(&pose_array(people, to.frame, stamp));
        self.markers.publish(&marker_array(people, to.frame, stamp));
        Ok(())
    }

    /// Reports a skipped scan (the 1st, 2nd, 4th… time).
    pub fn report(&mut self, node: &str, e: &ScanError) {
        if self.tracking.skipped.note() {
            eprintln!("ferrobase {node}: people tracker: scan skipped ({} so far): {e}", self.tracking.skipped.count());
        }
    }

    /// Time jumped back: every track is forgotten.
    pub fn reset(&mut self) {
        self.tracking.reset();
    }
}

impl External {
    /// The queued people in the global frame (tf at each message's stamp; a message tf cannot
    /// place is dropped, as are poses that are not finite).
    fn detections(&self, to: &Targets<'_>) -> Vec<Detection> {
        let msgs = std::mem::take(&mut *self.queue.locked());
        let tf = to.tf.locked();
        let mut out = Vec::new();
        for m in msgs {
            let frame = m.header.frame_id.trim_start_matches('/');
            let frame = if frame.is_empty() { to.frame } else { frame };
            let t = Some(m.header.stamp.to_secs_f64());
            let Ok(iso) = tf.lookup_with_tolerance(to.frame, frame, t, to.tolerance) else { continue };
            let at = super::super::tf::planar(&iso);
            for p in m.poses.iter().take(MAX_EXTERNAL.1) {
                let q = at.transform_point(crate::geometry::Point2::new(p.position.x, p.position.y));
                if q.x.is_finite() && q.y.is_finite() {
                    out.push(Detection { position: q, sigma_m: self.sigma_m, kind: DetectionKind::External });
                }
            }
        }
        out
    }
}

fn advertise(node: &Node) -> Result<(Publisher<gm::PoseArray>, Publisher<vm::MarkerArray>), NodeError> {
    Ok((node.advertise("~people", 4, false)?, node.advertise("~people_markers", 4, false)?))
}
