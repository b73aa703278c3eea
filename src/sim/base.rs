//! The base's own safety sensors and what they record: a bumper (the first point of the footprint
//! that touches something solid, low obstacles and glass included), two front cliff sensors
//! (points just ahead of the footprint that see no floor over a drop), falls (the footprint's
//! centre or a wheel over a drop) and slow-zone incidents (a wheel or the centre over a slow zone
//! faster than its safe speed). A triggered bumper or cliff sensor stops the base for that step, as
//! a real base's firmware does; a fall ends the episode.

use super::hazards::SlowMaterial;
use super::truth::{Contact, ContactWith};
use super::world::BaseSpec;
use crate::geometry::Footprint;
use serde::Serialize;

/// Which cliff sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The left one (+y).
    Left,
    /// The right one (−y).
    Right,
}

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum HazardEventKind {
    /// The bumper touched something (counted once per contact, like `Simulator::collisions`).
    Bump {
        /// Where, metres, map frame.
        point: [f64; 2],
        /// What.
        what: ContactWith,
    },
    /// A cliff sensor saw no floor (once per trigger).
    Cliff {
        /// Which.
        side: Side,
    },
    /// The robot fell down a drop: the episode is over.
    Fall,
    /// Over a slow zone faster than its safe speed (once per visit of the zone).
    Slow {
        /// What the zone is.
        material: SlowMaterial,
        /// Ground speed, m/s.
        speed: f64,
        /// The zone's safe speed, m/s.
        safe_speed: f64,
    },
}

/// A hazard event, with when and where.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HazardEvent {
    /// Simulated time, s.
    pub t: f64,
    /// True pose [x, y, yaw] when it happened.
    pub pose: [f64; 3],
    /// What happened.
    #[serde(flatten)]
    pub kind: HazardEventKind,
}

/// The base's safety sensors after a step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BaseSensors {
    /// The bumper's contact when the step was refused because the footprint would touch something.
    pub bumper: Option<Contact>,
    /// [left, right] cliff sensor over a drop at the pose the step tried to reach (the step was
    /// then refused).
    pub cliff: [bool; 2],
    /// The robot has fallen (it no longer moves until teleported).
    pub fallen: bool,
}

/// Hazard events counted by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct HazardCounts {
    /// Bumper contacts (all: walls, people, low obstacles, glass).
    pub contacts: usize,
    /// Bumper contacts with what the laser cannot see (low obstacles, glass).
    pub hazard_contacts: usize,
    /// Cliff sensor triggers.
    pub cliffs: usize,
    /// Falls.
    pub falls: usize,
    /// Slow-zone incidents.
    pub slow_incidents: usize,
}

impl HazardCounts {
    /// Counts of `events`.
    pub fn of(events: &[HazardEvent]) -> Self {
        let mut c = Self::default();
        for e in events {
            match e.kind {
                HazardEventKind::Bump { what, .. } => {
                    c.contacts += 1;
                    if matches!(what, ContactWith::LowObstacle | ContactWith::Glass) {
                        c.hazard_contacts += 1;
                    }
                }
                HazardEventKind::Cliff { .. } => c.cliffs += 1,
                HazardEventKind::Fall => c.falls += 1,
                HazardEventKind::Slow { .. } => c.slow_incidents += 1,
            }
        }
        c
    }
}

/// The cliff sensors [left, right], robot frame: the world's, or 0.05 m ahead of the footprint's
/// foremost point, 0.15 m to each side (at most 3/4 of the footprint's half-width).
pub fn cliff_sensor_points(given: Option<[[f64; 2]; 2]>, footprint: &Footprint) -> [[f64; 2]; 2] {
    if let Some(g) = given {
        return g;
    }
    let pts = footprint.points();
    let front = pts.iter().map(|p| p.x).fold(f64::MIN, f64::max);
    let half = pts.iter().map(|p| p.y.abs()).fold(0.0, f64::max);
    let lateral = 0.15f64.min(0.75 * half);
    [[front + 0.05, lateral], [front + 0.05, -lateral]]
}

/// Where the wheels touch the floor, robot frame: a differential drive's at (0, ±track/2), a
/// three-wheel omni base's `wheel_distance` from the centre at 60°, 180° and 300°.
pub fn wheel_points(base: &BaseSpec) -> Vec<[f64; 2]> {
    match base {
        BaseSpec::Diff { track, .. } => vec![[0.0, track / 2.0], [0.0, -track / 2.0]],
        BaseSpec::Omni3 { wheel_distance, .. } => [60f64, 180.0, 300.0]
            .iter()
            .map(|a| [wheel_distance * a.to_radians().cos(), wheel_distance * a.to_radians().sin()])
            .collect(),
    }
}
