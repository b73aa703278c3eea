//! The people_tracker node's inbox and one step: a new map, then every queued scan in order
//! (checked, placed by tf, tracked; a bad one reported and skipped), then the tracks published.

use super::super::map_server::grid_of;
use super::super::msgs::{geometry_msgs as gm, nav_msgs as nm, sensor_msgs as sm, visualization_msgs as vm};
use super::super::node::{listen_tf, Node};
use super::super::people::{check_scan, marker_array, pose_array, LaserPeople, Occurrences, ScanError};
use super::super::tcpros::Publisher;
use super::super::tf::{planar, TfBuffer};
use super::settings::Settings;
use super::PeopleTrackerNodeError;
use crate::geometry::{Point2, Pose2};
use crate::map::OccupancyGrid;
use crate::params::Value;
use crate::perception::people::PeopleTracker;
use crate::sync::LockExt;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Scans queued between two steps, at most, and their bytes of ranges and intensities; beyond
/// either the oldest goes (and is counted), the newest always stays.
pub(super) const MAX_QUEUED_SCANS: (usize, usize) = (16, 32 << 20);

fn scan_bytes(m: &sm::LaserScan) -> usize {
    4 * (m.ranges.len() + m.intensities.len())
}

/// What the subscriptions hand to the loop.
#[derive(Default)]
pub(super) struct Inbox {
    pub scans: VecDeque<sm::LaserScan>,
    pub dropped: u64,
    pub map: Option<nm::OccupancyGrid>,
}

impl Inbox {
    /// Queues a scan; the oldest goes when the queue is full.
    pub fn push_scan(&mut self, m: sm::LaserScan) {
        self.scans.push_back(m);
        let (n, bytes) = MAX_QUEUED_SCANS;
        while self.scans.len() > 1 && (self.scans.len() > n || self.scans.iter().map(scan_bytes).sum::<usize>() > bytes)
        {
            self.scans.pop_front();
            self.dropped += 1;
        }
    }
}

/// The map returns are checked against, in its own frame.
struct StaticMap {
    grid: OccupancyGrid,
    frame: String,
}

/// The running node.
pub(super) struct PeopleTrackerNode {
    node: Arc<Node>,
    s: Settings,
    inbox: Arc<Mutex<Inbox>>,
    tf: Arc<Mutex<TfBuffer>>,
    people: LaserPeople,
    map: Option<StaticMap>,
    poses: Publisher<gm::PoseArray>,
    markers: Option<Publisher<vm::MarkerArray>>,
    dropped: u64,
    no_map_transform: Occurrences,
    jumps: u64,
}

impl PeopleTrackerNode {
    /// Reads the parameters, subscribes and advertises.
    pub fn start(node: &Arc<Node>) -> Result<Self, PeopleTrackerNodeError> {
        let params = node.param("~").unwrap_or(Value::Null);
        let (s, warnings) = Settings::from_params(&node.name, &params)?;
        for w in warnings {
            eprintln!("ferrobase people_tracker: {w}");
        }
        let people = LaserPeople::new(PeopleTracker::new(s.tracker.clone())?);
        let inbox = Arc::new(Mutex::new(Inbox::default()));
        let ib = inbox.clone();
        node.subscribe::<sm::LaserScan>("scan", move |m| ib.locked().push_scan(m))?;
        if s.use_map {
            let ib = inbox.clone();
            node.subscribe::<nm::OccupancyGrid>("map", move |m| ib.locked().map = Some(m))?;
        }
        let tf = Arc::new(Mutex::new(TfBuffer::new(10.0)));
        listen_tf(node, &tf)?;
        let poses = node.advertise("people", 4, false)?;
        let markers = if s.publish_markers { Some(node.advertise("people_markers", 4, false)?) } else { None };
        eprintln!(
            "ferrobase people_tracker: {} up: {} → people in {}{}",
            node.name,
            node.resolve("scan"),
            s.fixed_frame,
            if s.use_map { format!(", returns on {} dropped", node.resolve("map")) } else { String::new() }
        );
        Ok(Self {
            node: node.clone(),
            s,
            inbox,
            tf,
            people,
            map: None,
            poses,
            markers,
            dropped: 0,
            no_map_transform: Occurrences::default(),
            jumps: node.clock().jumps(),
        })
    }

    /// One step: a new map, every queued scan in order, or a short wait when there is none.
    pub fn step(&mut self) {
        let (scans, map, dropped) = {
            let mut ib = self.inbox.locked();
            (std::mem::take(&mut ib.scans), ib.map.take(), ib.dropped)
        };
        if dropped > self.dropped {
            eprintln!("ferrobase people_tracker: {} scans dropped so far (the tracker fell behind)", dropped);
            self.dropped = dropped;
        }
        let jumps = self.node.clock().jumps();
        if jumps != self.jumps {
            self.jumps = jumps;
            self.people.reset();
            eprintln!("ferrobase people_tracker: time jumped back: every track forgotten");
        }
        if let Some(m) = map {
            let grid = grid_of(&m);
            eprintln!(
                "ferrobase people_tracker: map {}x{} in {}",
                grid.info.width, grid.info.height, m.header.frame_id
            );
            self.map = Some(StaticMap { grid, frame: m.header.frame_id.trim_start_matches('/').to_string() });
        }
        if scans.is_empty() {
            return std::thread::sleep(Duration::from_millis(5));
        }
        for m in scans {
            let stamp = m.header.stamp;
            match self.on_scan(m) {
                Ok(()) => self.publish(stamp),
                Err(e) => {
                    if self.people.skipped.note() {
                        let n = self.people.skipped.count();
                        eprintln!("ferrobase people_tracker: scan skipped ({n} so far): {e}");
                    }
                }
            }
        }
    }

    /// One scan through the tracker.
    fn on_scan(&mut self, m: sm::LaserScan) -> Result<(), ScanError> {
        check_scan(&m)?;
        let s = &self.s;
        let (sensor, to_map) = {
            let tf = self.tf.locked();
            let sensor = LaserPeople::sensor_pose(&tf, &s.fixed_frame, &m, s.transform_tolerance)?;
            // Points in the fixed frame are carried into the map's frame for the static check.
            let t = Some(m.header.stamp.to_secs_f64());
            let to_map = self.map.as_ref().map(|map| {
                let same = map.frame == s.fixed_frame;
                let tol = s.transform_tolerance;
                same.then(Pose2::default)
                    .or_else(|| tf.lookup_with_tolerance(&map.frame, &s.fixed_frame, t, tol).ok().map(|i| planar(&i)))
            });
            (sensor, to_map)
        };
        let (map, margin) = (self.map.as_ref(), s.static_margin_m);
        if let (Some(None), Some(map)) = (to_map, map) {
            if self.no_map_transform.note() {
                let (frame, fixed) = (&map.frame, &s.fixed_frame);
                eprintln!(
                    "ferrobase people_tracker: no transform {frame} → {fixed}: the map is not used for this scan"
                );
            }
        }
        let to_map = to_map.flatten();
        let is_static = |p: Point2| match (map, to_map) {
            (Some(map), Some(t)) => crate::sim::near_occupied(&map.grid, t.transform_point(p), margin),
            _ => false,
        };
        self.people.update(m, sensor, &is_static, &[])?;
        Ok(())
    }

    /// The tracks after a scan stamped `stamp`.
    fn publish(&self, stamp: super::super::msgs::Time) {
        let people = self.people.people();
        self.poses.publish(&pose_array(people, &self.s.fixed_frame, stamp));
        if let Some(p) = &self.markers {
            p.publish(&marker_array(people, &self.s.fixed_frame, stamp));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scan_queue_is_bounded_keeping_the_newest() {
        let mut ib = Inbox::default();
        for k in 0..40u32 {
            let mut m = sm::LaserScan::default();
            m.header.seq = k;
            ib.push_scan(m);
        }
        let n = MAX_QUEUED_SCANS.0;
        assert_eq!((ib.scans.len(), ib.dropped), (n, 40 - n as u64));
        assert_eq!(ib.scans.back().map(|m| m.header.seq), Some(39));
        // Large scans: the byte budget decides; one larger than it still stays.
        let big = sm::LaserScan { ranges: vec![1.0; MAX_QUEUED_SCANS.1 / 4 / 3], ..Default::default() };
        for _ in 0..5 {
            ib.push_scan(big.clone());
        }
        assert_eq!(ib.scans.len(), 3);
        ib.push_scan(sm::LaserScan { ranges: vec![1.0; MAX_QUEUED_SCANS.1 / 2], ..Default::default() });
        assert_eq!(ib.scans.len(), 1);
    }
}
