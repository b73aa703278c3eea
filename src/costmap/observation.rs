//! Sensor observations as the obstacle layer consumes them: a point cloud in the costmap's global
//! frame with its sensor origin, made from laser scans (as laser_geometry projects them) or given
//! directly, and the per-source buffer that keeps them for `observation_persistence`.

use super::config::ObservationSourceConfig;
pub use crate::geometry::LaserScan;

/// A sensor origin or point, metres, in the costmap's global frame.
pub type Point3 = [f64; 3];

/// Where a sensor sits in the costmap's global frame when it took a reading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorPose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Height, metres.
    pub z: f64,
    /// Heading, radians.
    pub yaw: f64,
}

/// Points seen by one sensor at one time, in the costmap's global frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The sensor's origin.
    pub origin: Point3,
    /// The points (after the source's height filter).
    pub points: Vec<Point3>,
    /// Points farther than this from the origin are not marked, metres.
    pub obstacle_range: f64,
    /// Rays are cleared up to this length, metres.
    pub raytrace_range: f64,
}

impl Observation {
    /// Projects a scan as laser_geometry does: beams with `range_min ≤ r < range_max` become
    /// points; NaN, infinite and out-of-range beams are dropped — except that with `inf_is_valid`
    /// a +inf reading becomes `range_max − 0.0001`, so it clears along its ray (as costmap_2d's
    /// `laserScanValidInfCallback`). Points outside the source's height limits are dropped.
    pub fn from_scan(scan: &LaserScan, sensor: SensorPose, src: &ObservationSourceConfig) -> Self {
        let mut points = Vec::with_capacity(scan.ranges.len());
        let (s0, c0) = sensor.yaw.sin_cos();
        for (i, &raw) in scan.ranges.iter().enumerate() {
            let r = if src.inf_is_valid && raw.is_infinite() && raw > 0.0 { scan.range_max - 0.0001 } else { raw };
            if !(r >= scan.range_min && r < scan.range_max) {
                continue;
            }
            let a = (scan.angle_min + i as f32 * scan.angle_increment) as f64;
            let (lx, ly) = (r as f64 * a.cos(), r as f64 * a.sin());
            let p = [sensor.x + c0 * lx - s0 * ly, sensor.y + s0 * lx + c0 * ly, sensor.z];
            if p[2] >= src.min_obstacle_height && p[2] <= src.max_obstacle_height {
                points.push(p);
            }
        }
        Self {
            origin: [sensor.x, sensor.y, sensor.z],
            points,
            obstacle_range: src.obstacle_range,
            raytrace_range: src.raytrace_range,
        }
    }

    /// A cloud already in the global frame; non-finite points and points outside the source's
    /// height limits are dropped.
    pub fn from_cloud(origin: Point3, cloud: &[Point3], src: &ObservationSourceConfig) -> Self {
        let points = cloud
            .iter()
            .copied()
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .filter(|p| p[2] >= src.min_obstacle_height && p[2] <= src.max_obstacle_height)
            .collect();
        Self { origin, points, obstacle_range: src.obstacle_range, raytrace_range: src.raytrace_range }
    }
}

/// The observations of one source kept for `observation_persistence` seconds (only the latest
/// when it is 0), and whether the source is current (`expected_update_rate`).
#[derive(Debug, Clone)]
pub struct ObservationBuffer {
    /// The source's settings.
    pub config: ObservationSourceConfig,
    kept: Vec<(f64, Observation)>,
    last_update: Option<f64>,
}

impl ObservationBuffer {
    /// An empty buffer.
    pub fn new(config: ObservationSourceConfig) -> Self {
        Self { config, kept: Vec::new(), last_update: None }
    }

    /// Adds an observation stamped `stamp` (seconds).
    pub fn push(&mut self, stamp: f64, obs: Observation) {
        self.kept.push((stamp, obs));
        self.last_update = Some(stamp);
        self.purge(stamp);
    }

    /// Drops observations older than the persistence (all but the newest when it is 0).
    pub fn purge(&mut self, now: f64) {
        if self.kept.is_empty() {
            return;
        }
        if self.config.observation_persistence <= 0.0 {
            let newest = self.kept.len() - 1;
            self.kept.drain(..newest);
        } else {
            let keep = self.config.observation_persistence;
            let newest = self.kept.last().map(|(t, _)| *t).unwrap_or(now);
            self.kept.retain(|(t, _)| newest - *t <= keep && now - *t <= keep);
        }
    }

    /// The observations currently kept.
    pub fn observations(&self) -> impl Iterator<Item = &Observation> {
        self.kept.iter().map(|(_, o)| o)
    }

    /// Whether the source has reported within `expected_update_rate` (always, when that is 0).
    pub fn is_current(&self, now: f64) -> bool {
        if self.config.expected_update_rate <= 0.0 {
            return true;
        }
        matches!(self.last_update, Some(t) if now - t <= self.config.expected_update_rate)
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.kept.clear();
    }
}
