//! The people tracker in the simulated stack: each scan is turned into detections (clusters on
//! the stack's map dropped), tracked on the stack's pose estimate, and the tracks handed to every
//! costmap layer that takes people. Also what the tracker is scored against: the people the laser
//! could see.

use super::Truth;
use crate::costmap::config::{PeopleLayerConfig, PluginConfig};
use crate::geometry::{LaserScan, PersonEstimate, Point2, Pose2};
use crate::map::OccupancyGrid;
use crate::navigation::StackConfig;
use crate::perception::people::{detect_people, PeopleError, PeopleTracker, PeopleTrackerConfig, ScanView};

/// Appends a people layer (`ferrobase::PeopleLayer`, named "people_layer") to both costmaps of
/// `cfg`, after their other layers.
pub fn add_people_layers(cfg: &mut StackConfig, layer: &PeopleLayerConfig) {
    for c in [&mut cfg.global_costmap, &mut cfg.local_costmap] {
        c.plugins.push(PluginConfig::People("people_layer".into(), layer.clone()));
    }
}

/// Whether a stack configuration has a people layer in either costmap.
pub fn has_people_layer(cfg: &StackConfig) -> bool {
    [&cfg.global_costmap, &cfg.local_costmap]
        .iter()
        .any(|c| c.plugins.iter().any(|p| matches!(p, PluginConfig::People(..))))
}

/// Whether an occupied cell of `map` lies within `radius` metres of `p` (off the map: no).
pub fn near_occupied(map: &OccupancyGrid, p: Point2, radius: f64) -> bool {
    let res = f64::from(map.info.resolution);
    let (w, h) = (map.info.width as i64, map.info.height as i64);
    let (fx, fy) = ((p.x - map.info.origin.x) / res, (p.y - map.info.origin.y) / res);
    if !(fx.is_finite() && fy.is_finite()) {
        return false;
    }
    let r = (radius / res).ceil() as i64;
    let (cx, cy) = (fx.floor() as i64, fy.floor() as i64);
    for y in (cy - r).max(0)..=(cy + r).min(h - 1) {
        for x in (cx - r).max(0)..=(cx + r).min(w - 1) {
            if map.data[(y * w + x) as usize] >= 65 {
                return true;
            }
        }
    }
    false
}

/// The tracker and the map it checks clusters against.
pub struct PeopleTracking {
    /// The tracker.
    pub tracker: PeopleTracker,
    map: OccupancyGrid,
    people: Vec<PersonEstimate>,
}

impl PeopleTracking {
    /// A tracker that drops clusters on `map`'s occupied cells.
    pub fn new(cfg: PeopleTrackerConfig, map: OccupancyGrid) -> Result<Self, PeopleError> {
        Ok(Self { tracker: PeopleTracker::new(cfg)?, map, people: Vec::new() })
    }

    /// One scan taken at `sensor` (map frame) at `t` seconds; returns the reported people.
    pub fn observe(&mut self, scan: &LaserScan, sensor: Pose2, t: f64) -> &[PersonEstimate] {
        let cfg = self.tracker.config().clone();
        let map = &self.map;
        let dets = detect_people(scan, sensor, &cfg, &|p| near_occupied(map, p, 0.1));
        let view = ScanView { scan, sensor, max_range_m: cfg.max_range_m };
        if self.tracker.update(t, &dets, Some(&view)).is_ok() {
            self.people = self.tracker.people();
        }
        &self.people
    }

    /// The people reported after the last scan.
    pub fn people(&self) -> &[PersonEstimate] {
        &self.people
    }
}

/// The true people (index, centre) within `range` of the sensor, inside the scan's angles, of
/// whom the sensor sees some part past the walls (a line of sight to the centre or to a point
/// 0.7 radii to either side of it): what a tracker is scored against.
pub fn visible_people(
    truth: &Truth,
    people: &[(Point2, f64)],
    sensor: Pose2,
    angle_min: f64,
    angle_max: f64,
    range: f64,
) -> Vec<(u64, Point2)> {
    let o = Point2::new(sensor.x, sensor.y);
    people
        .iter()
        .enumerate()
        .filter(|(_, (c, r))| {
            let d = (c.x - o.x).hypot(c.y - o.y);
            let a = crate::geometry::normalize_angle((c.y - o.y).atan2(c.x - o.x) - sensor.yaw);
            let (ux, uy) = ((c.x - o.x) / d.max(1e-9), (c.y - o.y) / d.max(1e-9));
            let walls_past = [0.0, 0.7, -0.7].iter().any(|k| {
                let q = Point2::new(c.x - k * r * uy, c.y + k * r * ux);
                let dq = (q.x - o.x).hypot(q.y - o.y);
                truth.cast(o, (q.y - o.y).atan2(q.x - o.x), dq, &[]) >= dq - r
            });
            d <= range && (angle_min..=angle_max).contains(&a) && walls_past
        })
        .map(|(i, (c, _))| (i as u64, *c))
        .collect()
}
