//! People from a ROS laser scan, shared by `ferrobase people_tracker` and move_base's people
//! layers: a scan checked (typed [`ScanError`]s, a bad one skipped), placed by tf in the tracking
//! frame, run through [`PeopleTracker`]; and the tracks as messages every ROS 1 install has:
//! `geometry_msgs/PoseArray` (position, heading of the velocity) and
//! `visualization_msgs/MarkerArray` (a cylinder per person, an arrow of one second's walk, the
//! track id). No people message type ships in Debian (`people_msgs` is not packaged).

use super::msgs::{geometry_msgs as gm, sensor_msgs as sm, std_msgs, visualization_msgs as vm, Time};
use super::tf::{planar, TfBuffer, TfError};
use crate::geometry::{LaserScan, PersonEstimate, Point2, Pose2};
use crate::perception::people::{detect_people, Detection, PeopleError, PeopleTracker, ScanView};

/// Why a scan was skipped.
#[derive(Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScanError {
    /// The header names no frame.
    #[error("the scan's header has no frame_id")]
    NoFrame,
    /// A number of the scan's geometry is not usable.
    #[error("the scan's {field} is {value}")]
    BadGeometry {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f32,
    },
    /// tf cannot place the scan's frame in the tracking frame at its stamp.
    #[error("no transform {target} → {frame} at {stamp:.3}: {error}")]
    NoTransform {
        /// The tracking frame.
        target: String,
        /// The scan's frame.
        frame: String,
        /// The scan's stamp, seconds.
        stamp: f64,
        /// What tf said.
        error: Box<TfError>,
    },
    /// The tracker refused the update (a stamp older than the last one).
    #[error(transparent)]
    Tracker(#[from] PeopleError),
}

/// Checks what the tracker needs of a scan: a frame, a finite first angle, a finite nonzero
/// angle step, finite range limits. Non-finite ranges are beams without a return (as
/// costmap_2d and amcl read them), not an error.
pub fn check_scan(m: &sm::LaserScan) -> Result<(), ScanError> {
    if m.header.frame_id.trim().is_empty() {
        return Err(ScanError::NoFrame);
    }
    let bad = |field, value: f32, ok: bool| if ok { Ok(()) } else { Err(ScanError::BadGeometry { field, value }) };
    bad("angle_min", m.angle_min, m.angle_min.is_finite())?;
    bad("angle_increment", m.angle_increment, m.angle_increment.is_finite() && m.angle_increment != 0.0)?;
    bad("range_min", m.range_min, m.range_min.is_finite() && m.range_min >= 0.0)?;
    bad("range_max", m.range_max, m.range_max > m.range_min)
}

/// Counts occurrences of something worth reporting and says when to log: the 1st, 2nd, 4th, 8th…
#[derive(Debug, Default, Clone, Copy)]
pub struct Occurrences(u64);

impl Occurrences {
    /// One more; whether this one is logged.
    pub fn note(&mut self) -> bool {
        self.0 += 1;
        self.0.is_power_of_two()
    }

    /// How many so far.
    pub fn count(&self) -> u64 {
        self.0
    }
}

/// The tracker on ROS scans in one tracking frame.
pub struct LaserPeople {
    tracker: PeopleTracker,
    people: Vec<PersonEstimate>,
    /// Scans skipped, counted.
    pub skipped: Occurrences,
}

impl LaserPeople {
    /// A tracker with no tracks.
    pub fn new(tracker: PeopleTracker) -> Self {
        Self { tracker, people: Vec::new(), skipped: Occurrences::default() }
    }

    /// Forgets every track (time jumped back).
    pub fn reset(&mut self) {
        self.tracker.reset();
        self.people.clear();
    }

    /// The laser's pose in `target` at the scan's stamp, from tf (within `tolerance` s).
    pub fn sensor_pose(tf: &TfBuffer, target: &str, m: &sm::LaserScan, tolerance: f64) -> Result<Pose2, ScanError> {
        let stamp = m.header.stamp.to_secs_f64();
        let frame = m.header.frame_id.trim_start_matches('/');
        tf.lookup_with_tolerance(target, frame, Some(stamp), tolerance).map(|iso| planar(&iso)).map_err(|error| {
            ScanError::NoTransform { target: target.into(), frame: frame.into(), stamp, error: Box::new(error) }
        })
    }

    /// One checked scan taken at `sensor` (tracking frame): detections (returns for which
    /// `is_static` holds dropped) and `external` ones (a camera, another tracker; tracking
    /// frame), then the tracker at the scan's stamp. Returns the people reported after it.
    pub fn update(
        &mut self,
        m: sm::LaserScan,
        sensor: Pose2,
        is_static: &dyn Fn(Point2) -> bool,
        external: &[Detection],
    ) -> Result<&[PersonEstimate], ScanError> {
        let stamp = m.header.stamp.to_secs_f64();
        let scan = LaserScan::from(m);
        let cfg = self.tracker.config();
        let mut dets = detect_people(&scan, sensor, cfg, is_static);
        dets.extend_from_slice(external);
        let view = ScanView { scan: &scan, sensor, max_range_m: cfg.max_range_m };
        match self.tracker.update(stamp, &dets, Some(&view)) {
            // Stamps far in the past (a bag looped on wall time, a driver restarted): a new
            // timeline, so the tracks start again rather than every later scan being refused.
            Err(PeopleError::OutOfOrder { last, .. }) if last - stamp > RESTART_JUMP_S => {
                eprintln!(
                    "ferrobase: people tracker: scan stamps jumped back {:.1} s: every track forgotten",
                    last - stamp
                );
                self.tracker.reset();
                self.tracker.update(stamp, &dets, Some(&view))?;
            }
            r => r?,
        }
        self.people = self.tracker.people();
        Ok(&self.people)
    }

    /// The people reported after the last scan.
    pub fn people(&self) -> &[PersonEstimate] {
        &self.people
    }
}

/// A scan stamped this much before the last one starts the tracker again, seconds (a smaller step
/// back is refused: [`ScanError::Tracker`]).
const RESTART_JUMP_S: f64 = 1.0;

/// Below this speed (m/s) a person has no heading worth drawing.
const STANDING_SPEED: f64 = 0.05;

/// The people as poses: position, and the heading of their velocity (0 while standing).
pub fn pose_array(people: &[PersonEstimate], frame: &str, stamp: Time) -> gm::PoseArray {
    let poses = people
        .iter()
        .map(|p| {
            let yaw = if p.speed() < STANDING_SPEED { 0.0 } else { p.velocity.y.atan2(p.velocity.x) };
            gm::Pose {
                position: gm::Point { x: p.position.x, y: p.position.y, z: 0.0 },
                orientation: gm::Quaternion::from_yaw(yaw),
            }
        })
        .collect();
    gm::PoseArray { header: std_msgs::Header::new(frame, stamp), poses }
}

/// The people for rviz: a DELETEALL first (dead tracks vanish), then per person a cylinder of
/// its radius (namespace `people`, id the track's), an arrow as long as one second's walk
/// (`people_velocity`, when moving) and its id as text (`people_id`).
pub fn marker_array(people: &[PersonEstimate], frame: &str, stamp: Time) -> vm::MarkerArray {
    let header = std_msgs::Header::new(frame, stamp);
    let base = |ns: &str, id: u64, kind: i32| vm::Marker {
        header: header.clone(),
        ns: ns.into(),
        id: (id % (1 << 31)) as i32,
        r#type: kind,
        action: vm::Marker::ADD,
        ..Default::default()
    };
    let colour = |r, g, b| std_msgs::ColorRGBA { r, g, b, a: 0.8 };
    let mut markers = vec![vm::Marker { header: header.clone(), action: vm::Marker::DELETEALL, ..Default::default() }];
    for p in people {
        let at = |z| gm::Point { x: p.position.x, y: p.position.y, z };
        let d = 2.0 * p.radius;
        markers.push(vm::Marker {
            pose: gm::Pose { position: at(0.85), orientation: gm::Quaternion::from_yaw(0.0) },
            scale: gm::Vector3 { x: d, y: d, z: 1.7 },
            color: colour(1.0, 0.6, 0.0),
            ..base("people", p.id, vm::Marker::CYLINDER)
        });
        if p.speed() >= STANDING_SPEED {
            let yaw = p.velocity.y.atan2(p.velocity.x);
            markers.push(vm::Marker {
                pose: gm::Pose { position: at(1.0), orientation: gm::Quaternion::from_yaw(yaw) },
                scale: gm::Vector3 { x: p.speed(), y: 0.06, z: 0.06 },
                color: colour(1.0, 0.1, 0.1),
                ..base("people_velocity", p.id, vm::Marker::ARROW)
            });
        }
        markers.push(vm::Marker {
            pose: gm::Pose { position: at(1.9), orientation: gm::Quaternion::from_yaw(0.0) },
            scale: gm::Vector3 { x: 0.0, y: 0.0, z: 0.25 },
            color: colour(1.0, 1.0, 1.0),
            text: p.id.to_string(),
            ..base("people_id", p.id, vm::Marker::TEXT_VIEW_FACING)
        });
    }
    vm::MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan() -> sm::LaserScan {
        sm::LaserScan {
            header: std_msgs::Header::new("laser", Time::new(10, 0)),
            angle_min: -1.0,
            angle_max: 1.0,
            angle_increment: 0.01,
            range_min: 0.05,
            range_max: 10.0,
            ranges: vec![f32::NAN; 201],
            ..Default::default()
        }
    }

    #[test]
    fn bad_scans_are_named_and_nan_ranges_are_not_an_error() {
        assert_eq!(check_scan(&scan()), Ok(()));
        let mut s = scan();
        s.header.frame_id.clear();
        assert_eq!(check_scan(&s), Err(ScanError::NoFrame));
        let mut s = scan();
        s.angle_increment = f32::NAN;
        assert!(matches!(check_scan(&s), Err(ScanError::BadGeometry { field: "angle_increment", .. })));
        let mut s = scan();
        s.range_max = f32::INFINITY;
        assert_eq!(check_scan(&s), Ok(()), "an unbounded range_max is allowed");
        s.range_max = 0.0;
        assert!(check_scan(&s).is_err());
    }

    #[test]
    fn stamps_far_in_the_past_start_the_tracker_again_a_small_step_back_is_refused() {
        let tracker = PeopleTracker::new(crate::perception::people::PeopleTrackerConfig::default()).unwrap();
        let mut lp = LaserPeople::new(tracker);
        let at = |sec: u32, nsec: u32| sm::LaserScan {
            header: std_msgs::Header::new("laser", Time::new(sec, nsec)),
            ..scan()
        };
        let none = |_: Point2| false;
        assert!(lp.update(at(10, 0), Pose2::default(), &none, &[]).is_ok());
        let back = lp.update(at(9, 600_000_000), Pose2::default(), &none, &[]);
        assert!(matches!(back, Err(ScanError::Tracker(PeopleError::OutOfOrder { .. }))), "{back:?}");
        assert!(lp.update(at(3, 0), Pose2::default(), &none, &[]).is_ok(), "a new timeline");
        assert!(lp.update(at(3, 100_000_000), Pose2::default(), &none, &[]).is_ok());
    }

    #[test]
    fn tracks_become_poses_heading_along_the_walk_and_markers() {
        let p = PersonEstimate {
            id: 7,
            position: Point2::new(1.0, 2.0),
            velocity: Point2::new(0.0, 0.8),
            covariance: [0.01, 0.0, 0.01],
            radius: 0.25,
        };
        let a = pose_array(&[p], "odom", Time::new(3, 0));
        assert_eq!(a.header.frame_id, "odom");
        assert!((a.poses[0].orientation.yaw() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        let m = marker_array(&[p], "odom", Time::new(3, 0));
        assert_eq!(m.markers[0].action, vm::Marker::DELETEALL);
        let arrow = m.markers.iter().find(|m| m.ns == "people_velocity").expect("an arrow");
        assert_eq!((arrow.id, arrow.scale.x), (7, 0.8));
        let standing = PersonEstimate { velocity: Point2::new(0.0, 0.0), ..p };
        assert!(marker_array(&[standing], "odom", Time::new(3, 0)).markers.iter().all(|m| m.ns != "people_velocity"));
    }
}
