//! World files (`maps/*.world.yaml`): the map the world is built on, named rooms, the robot,
//! its sensors, its start, extra static obstacles the map does not show, and people walking.

use crate::geometry::Point2;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Why a world file was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorldError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The YAML does not describe a world.
    #[error("{}: {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong (serde names the key).
        reason: String,
    },
    /// The map it names could not be loaded.
    #[error(transparent)]
    Map(#[from] crate::map::MapError),
}

/// A named room.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    /// Its name ("conference room").
    pub name: String,
    /// Outline, metres, map frame.
    pub polygon: Vec<[f64; 2]>,
}

/// How the simulated base moves.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum BaseSpec {
    /// The three-wheel omni base (Yuan et al. §4.1).
    Omni3 {
        /// Wheel distance from the centre, metres.
        wheel_distance: f64,
        /// The paper's α, degrees (default 30).
        #[serde(default = "default_alpha")]
        alpha_deg: f64,
        /// Wheel radius, metres.
        wheel_radius: f64,
    },
    /// A differential drive.
    Diff {
        /// Wheel separation, metres.
        track: f64,
        /// Wheel radius, metres.
        wheel_radius: f64,
    },
}

fn default_alpha() -> f64 {
    30.0
}

/// The simulated robot.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Circular footprint radius, metres (or give `footprint`).
    #[serde(default)]
    pub radius: Option<f64>,
    /// Polygon footprint, metres, robot frame.
    #[serde(default)]
    pub footprint: Option<Vec<[f64; 2]>>,
    /// Kinematics.
    pub base: BaseSpec,
    /// Largest wheel rim speed, m/s.
    pub max_wheel_speed: f64,
    /// Largest wheel rim acceleration, m/s².
    pub max_wheel_accel: f64,
    /// Multiplicative wheel slip noise (standard deviation, fraction of the speed).
    #[serde(default)]
    pub slip_noise: f64,
}

/// The simulated 2D laser.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserSpec {
    /// First beam angle, radians (robot frame).
    pub angle_min: f64,
    /// Last beam angle, radians.
    pub angle_max: f64,
    /// Number of beams.
    pub beams: usize,
    /// Shortest range, metres.
    pub range_min: f64,
    /// Longest range, metres.
    pub range_max: f64,
    /// Range noise standard deviation, metres.
    #[serde(default)]
    pub noise: f64,
    /// Scans per second.
    pub rate_hz: f64,
    /// Mounting height, metres.
    #[serde(default = "default_height")]
    pub height: f64,
}

fn default_height() -> f64 {
    0.3
}

/// Odometry and localisation noise.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Odometry drift, a random walk: its standard deviation after 1 m travelled, metres (after
    /// d metres, this times √d).
    #[serde(default)]
    pub odom_translation: f64,
    /// Heading drift, a random walk: its standard deviation after 1 rad turned, radians.
    #[serde(default)]
    pub odom_rotation: f64,
    /// Localisation noise on the reported pose, metres (standard deviation).
    #[serde(default)]
    pub pose_xy: f64,
    /// Localisation noise on the reported heading, radians.
    #[serde(default)]
    pub pose_yaw: f64,
}

/// A static obstacle the map does not contain.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Outline, metres, map frame (convex or not).
    pub polygon: Vec<[f64; 2]>,
}

/// A person walking a polyline back and forth.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonSpec {
    /// Waypoints, metres.
    pub path: Vec<[f64; 2]>,
    /// Walking speed, m/s.
    pub speed: f64,
    /// Body radius, metres.
    #[serde(default = "default_person_radius")]
    pub radius: f64,
}

fn default_person_radius() -> f64 {
    0.25
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorld {
    map: String,
    #[serde(default)]
    rooms: Vec<Room>,
    robot: RobotSpec,
    laser: LaserSpec,
    #[serde(default)]
    noise: NoiseSpec,
    start: [f64; 3],
    #[serde(default)]
    obstacles: Vec<ObstacleSpec>,
    #[serde(default)]
    people: Vec<PersonSpec>,
}

/// A validated world file.
#[derive(Debug, Clone)]
pub struct World {
    /// The file it came from.
    pub path: PathBuf,
    /// The map YAML, resolved relative to the world file.
    pub map: PathBuf,
    /// Named rooms.
    pub rooms: Vec<Room>,
    /// The robot.
    pub robot: RobotSpec,
    /// The laser.
    pub laser: LaserSpec,
    /// Noise.
    pub noise: NoiseSpec,
    /// Start pose [x, y, yaw].
    pub start: [f64; 3],
    /// Extra obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// People.
    pub people: Vec<PersonSpec>,
}

impl World {
    /// Reads and checks a world file.
    pub fn load(path: &Path) -> Result<Self, WorldError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| WorldError::Io { path: path.to_path_buf(), source })?;
        let invalid = |reason: String| WorldError::Invalid { path: path.to_path_buf(), reason };
        let raw: RawWorld = serde_yaml::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        let map = path.parent().unwrap_or(Path::new("")).join(&raw.map);
        if raw.robot.radius.is_none() && raw.robot.footprint.is_none() {
            return Err(invalid("robot: give `radius` or `footprint`".into()));
        }
        let positive = [
            ("robot.max_wheel_speed", raw.robot.max_wheel_speed),
            ("robot.max_wheel_accel", raw.robot.max_wheel_accel),
            ("laser.range_max", raw.laser.range_max),
            ("laser.rate_hz", raw.laser.rate_hz),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!("{k} must be > 0, got {v}")));
            }
        }
        if raw.laser.beams < 2 || raw.laser.angle_max <= raw.laser.angle_min {
            return Err(invalid("laser: needs at least 2 beams and angle_max > angle_min".into()));
        }
        for (i, r) in raw.rooms.iter().enumerate() {
            if r.polygon.len() < 3 {
                return Err(invalid(format!("rooms[{i}] ({}): a polygon needs three points", r.name)));
            }
        }
        for (i, p) in raw.people.iter().enumerate() {
            if p.path.len() < 2 || p.speed.is_nan() || p.speed < 0.0 {
                return Err(invalid(format!("people[{i}]: needs two waypoints and a speed >= 0")));
            }
        }
        Ok(Self {
            path: path.to_path_buf(),
            map,
            rooms: raw.rooms,
            robot: raw.robot,
            laser: raw.laser,
            noise: raw.noise,
            start: raw.start,
            obstacles: raw.obstacles,
            people: raw.people,
        })
    }

    /// The room containing a point, by name.
    pub fn room_at(&self, p: Point2) -> Option<&str> {
        self.rooms.iter().find(|r| point_in_polygon(p, &r.polygon)).map(|r| r.name.as_str())
    }
}

/// Even-odd point-in-polygon test.
pub fn point_in_polygon(p: Point2, poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a[1] > p.y) != (b[1] > p.y) && p.x < (b[0] - a[0]) * (p.y - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
    }
    inside
}
