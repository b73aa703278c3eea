//! World files (`maps/*.world.yaml`): the map the world is built on, named rooms, the robot,
//! its sensors, its start, extra static obstacles the map does not show, people walking, tables
//! (solid boxes the laser sees; furniture the map may or may not show), objects standing on the
//! tables (photographs, see `data/fetch/stamps.csv`), the RGB-D camera, and what the laser misses:
//! `hazards:` and the floors' materials (`floor:`, `floor_areas:`; see `sim::hazards`).

use super::hazards::{FloorSpec, HazardSpec, RawFloor, RawHazard, SpecProblem};
use crate::geometry::point_in_polygon;
use crate::geometry::Point2;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Why a world file was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorldError {
    /// The file is larger than a world file may be.
    #[error("{}: the file has {size} bytes, more than the {max} bytes accepted", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size in bytes.
        size: u64,
        /// The largest size accepted.
        max: u64,
    },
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
    /// A value is out of range (non-finite, a negative size, an empty field of view, …).
    #[error("{}: {key}: {reason}", path.display())]
    BadValue {
        /// The file.
        path: PathBuf,
        /// Which value (`objects[2].height`).
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An object names a photo that is neither in `data/fetch/stamps.csv` nor a box of the MACK set.
    #[error("{}: objects[{index}] ({label}): unknown photo '{photo}' (a File of data/fetch/stamps.csv, or ImageID#DisplayName of data/mack)", path.display())]
    UnknownPhoto {
        /// The file.
        path: PathBuf,
        /// Index in `objects`.
        index: usize,
        /// The object's label.
        label: String,
        /// The photo named.
        photo: String,
    },
    /// A name (a hazard's kind, a material, a texture) that is not one of those known.
    #[error("{}: {key}: unknown '{name}' (known: {known})", path.display())]
    UnknownName {
        /// The file.
        path: PathBuf,
        /// Which value (`hazards[2].kind`).
        key: String,
        /// The name given.
        name: String,
        /// The names known.
        known: &'static str,
    },
    /// An object does not stand on (or above) a table.
    #[error("{}: objects[{index}] ({label}) at ({x:.2}, {y:.2}) is not on a table{}", path.display(), .below.map(|h| format!(" (z is below the top at {h:.2} m)")).unwrap_or_default())]
    NotOnTable {
        /// The file.
        path: PathBuf,
        /// Index in `objects`.
        index: usize,
        /// The object's label.
        label: String,
        /// Position x.
        x: f64,
        /// Position y.
        y: f64,
        /// The top of the table under it, when it stands inside one.
        below: Option<f64>,
    },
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
    /// The two front cliff sensors [left, right], metres, robot frame (default: 0.05 m ahead of
    /// the footprint's front, 0.15 m to each side or less on a narrow footprint).
    #[serde(default)]
    pub cliff_sensors: Option<[[f64; 2]; 2]>,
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

/// A person walking a polyline back and forth, blind to the robot (the worst case): where they
/// are is a function of time alone.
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
    /// Standing still at each end of the path, seconds (default: 0): a person who walks to a
    /// doorway and stops there.
    #[serde(default)]
    pub wait_s: f64,
}

fn default_person_radius() -> f64 {
    0.25
}

/// A table: a solid box (prism over its outline) from the floor to `height`. The laser sees it
/// like an obstacle; the camera renders its top and sides.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// Outline, metres, map frame.
    pub polygon: Vec<[f64; 2]>,
    /// Top height, metres (default: 0.75).
    #[serde(default = "default_table_height")]
    pub height: f64,
    /// Colour of the top, RGB 0–255 (default: [150, 110, 70], wood); the sides are darker.
    #[serde(default = "default_table_colour")]
    pub colour: [u8; 3],
}

fn default_table_height() -> f64 {
    0.75
}

fn default_table_colour() -> [u8; 3] {
    [150, 110, 70]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    label: String,
    photo: String,
    position: [f64; 2],
    height: f64,
    #[serde(default)]
    z: Option<f64>,
    #[serde(default)]
    transparent: bool,
}

/// An object standing on a table, rendered as a camera-facing photo cut-out (billboard).
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    /// What it is: the knowledge word the robot is asked for (`cup`).
    pub label: String,
    /// Its appearance: a `File` of `data/fetch/stamps.csv` (path under the stamps directory) or
    /// `ImageID#DisplayName` (the first box of that class in a `data/mack` photo, cut as a rectangle).
    pub photo: String,
    /// Centre of its base, metres, map frame (the billboard stands on this point).
    pub position: [f64; 2],
    /// Physical height, metres; the width follows from the photo's aspect.
    pub height: f64,
    /// Height of its base above the floor, metres (default: the top of the table under it).
    pub z: f64,
    /// Transparent (glass): the depth camera gets holes or what is behind it.
    pub transparent: bool,
    /// Index in `tables` of the table it stands on.
    pub table: usize,
}

/// Where a camera sits on the base (radians; see `perception::projection::CameraMount`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountSpec {
    /// Forward, metres.
    #[serde(default)]
    pub x: f64,
    /// Left, metres.
    #[serde(default)]
    pub y: f64,
    /// Height of the optical centre above the floor, metres.
    pub z: f64,
    /// Pan, radians, positive = left.
    #[serde(default)]
    pub yaw: f64,
    /// Tilt, radians, positive = looking down.
    #[serde(default)]
    pub pitch: f64,
    /// Roll, radians.
    #[serde(default)]
    pub roll: f64,
}

/// The RGB-D camera (defaults: a Kinect v2 on a 1.1 m mast tilted 15° down).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Colour image width, pixels (default: 640).
    pub colour_width: usize,
    /// Colour image height, pixels (default: 480).
    pub colour_height: usize,
    /// Colour horizontal field of view, degrees (default: 70).
    pub hfov_deg: f64,
    /// Colour vertical field of view, degrees (default: 60).
    pub vfov_deg: f64,
    /// Depth image width (default: 512).
    pub depth_width: usize,
    /// Depth image height (default: 424).
    pub depth_height: usize,
    /// Depth horizontal field of view, degrees (default: 70.6).
    pub depth_hfov_deg: f64,
    /// Depth vertical field of view, degrees (default: 60).
    pub depth_vfov_deg: f64,
    /// Nearest depth reading, metres (default: 0.5).
    pub min_depth: f64,
    /// Farthest depth reading, metres (default: 4.5).
    pub max_depth: f64,
    /// The colour camera on the base (default: x 0.1, z 1.1, pitch 15°).
    pub mount: MountSpec,
    /// The depth camera's optical centre relative to the colour camera's, metres, in the colour
    /// camera's body axes (x forward, y left, z up; same orientation) (default: [0, -0.052, 0],
    /// Kinect v2's IR camera 5.2 cm to the right of the colour camera).
    pub depth_offset: [f64; 3],
    /// Height the map's occupied cells are extruded to, metres (default: 2.5).
    pub wall_height: f64,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            colour_width: 640,
            colour_height: 480,
            hfov_deg: 70.0,
            vfov_deg: 60.0,
            depth_width: 512,
            depth_height: 424,
            depth_hfov_deg: 70.6,
            depth_vfov_deg: 60.0,
            min_depth: 0.5,
            max_depth: 4.5,
            mount: MountSpec { x: 0.1, y: 0.0, z: 1.1, yaw: 0.0, pitch: 15f64.to_radians(), roll: 0.0 },
            depth_offset: [0.0, -0.052, 0.0],
            wall_height: 2.5,
        }
    }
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
    #[serde(default)]
    tables: Vec<TableSpec>,
    #[serde(default)]
    objects: Vec<RawObject>,
    #[serde(default)]
    camera: CameraSpec,
    #[serde(default)]
    floor: Option<RawFloor>,
    #[serde(default)]
    floor_areas: Vec<RawFloor>,
    #[serde(default)]
    hazards: Vec<RawHazard>,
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
    /// Tables.
    pub tables: Vec<TableSpec>,
    /// Objects on the tables.
    pub objects: Vec<ObjectSpec>,
    /// The RGB-D camera.
    pub camera: CameraSpec,
    /// The floor where no area says otherwise (default: tiles).
    pub floor: FloorSpec,
    /// Floor areas with their own material (later ones win where they overlap).
    pub floor_areas: Vec<FloorSpec>,
    /// What the laser misses.
    pub hazards: Vec<HazardSpec>,
}

impl World {
    /// Reads and checks a world file.
    pub fn load(path: &Path) -> Result<Self, WorldError> {
        let text = crate::files::read_text_limited(path, crate::files::MAX_TEXT_FILE_BYTES).map_err(|e| match e {
            crate::files::FileError::Io { path, source } => WorldError::Io { path, source },
            crate::files::FileError::TooLarge { path, size, max } => WorldError::TooLarge { path, size, max },
        })?;
        let invalid = |reason: String| WorldError::Invalid { path: path.to_path_buf(), reason };
        let raw: RawWorld = crate::params::from_str(&text).map_err(|e| invalid(e.to_string()))?;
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
            if p.path.len() < 2 || p.speed.is_nan() || p.speed < 0.0 || !(p.wait_s >= 0.0 && p.wait_s.is_finite()) {
                return Err(invalid(format!("people[{i}]: needs two waypoints, a speed >= 0 and wait_s >= 0")));
            }
        }
        let bad =
            |key: String, reason: &str| WorldError::BadValue { path: path.to_path_buf(), key, reason: reason.into() };
        for (i, t) in raw.tables.iter().enumerate() {
            if t.polygon.len() < 3 {
                return Err(bad(format!("tables[{i}].polygon"), "needs three points"));
            }
            if t.polygon.iter().flatten().any(|v| !v.is_finite()) {
                return Err(bad(format!("tables[{i}].polygon"), "must be finite"));
            }
            if !(t.height.is_finite() && t.height > 0.0) {
                return Err(bad(format!("tables[{i}].height"), "must be finite and > 0"));
            }
        }
        check_camera(&raw.camera).map_err(|(k, r)| bad(format!("camera.{k}"), r))?;
        let spec_error = |prefix: String, p: SpecProblem| match p {
            SpecProblem::Bad(k, reason) => {
                WorldError::BadValue { path: path.to_path_buf(), key: format!("{prefix}.{k}"), reason }
            }
            SpecProblem::Unknown(k, name, known) => {
                WorldError::UnknownName { path: path.to_path_buf(), key: format!("{prefix}.{k}"), name, known }
            }
        };
        let floor = raw.floor.unwrap_or_default().check(false).map_err(|p| spec_error("floor".into(), p))?;
        let floor_areas = (raw.floor_areas.iter().enumerate())
            .map(|(i, f)| f.check(true).map_err(|p| spec_error(format!("floor_areas[{i}]"), p)))
            .collect::<Result<Vec<_>, _>>()?;
        let hazards = (raw.hazards.iter().enumerate())
            .map(|(i, h)| h.check(raw.laser.height).map_err(|p| spec_error(format!("hazards[{i}]"), p)))
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(c) = raw.robot.cliff_sensors {
            if c.iter().flatten().any(|v| !v.is_finite()) {
                return Err(bad("robot.cliff_sensors".into(), "must be finite"));
            }
        }
        let photos =
            if raw.objects.is_empty() { Err(None) } else { crate::mack::PhotoCatalogue::shipped().map_err(Some) };
        let mut objects = Vec::with_capacity(raw.objects.len());
        for (i, o) in raw.objects.into_iter().enumerate() {
            let finite = o.position.iter().chain([&o.height]).chain(o.z.iter()).all(|v| v.is_finite());
            if !finite {
                return Err(bad(format!("objects[{i}]"), "position, height and z must be finite"));
            }
            if o.height <= 0.0 || o.height > 2.0 {
                return Err(bad(format!("objects[{i}].height"), "must be in (0, 2] m"));
            }
            if !photos.as_ref().is_ok_and(|c| c.knows(&o.photo)) {
                return Err(WorldError::UnknownPhoto {
                    path: path.to_path_buf(),
                    index: i,
                    label: o.label,
                    photo: o.photo,
                });
            }
            let p = Point2::new(o.position[0], o.position[1]);
            // The highest table whose outline contains the position.
            let under = raw
                .tables
                .iter()
                .enumerate()
                .filter(|(_, t)| point_in_polygon(&t.polygon, p.x, p.y))
                .max_by(|a, b| a.1.height.total_cmp(&b.1.height));
            let not_on = |below| WorldError::NotOnTable {
                path: path.to_path_buf(),
                index: i,
                label: o.label.clone(),
                x: p.x,
                y: p.y,
                below,
            };
            let Some((table, t)) = under else { return Err(not_on(None)) };
            let z = o.z.unwrap_or(t.height);
            if z < t.height - 0.01 {
                return Err(not_on(Some(t.height)));
            }
            objects.push(ObjectSpec {
                label: o.label,
                photo: o.photo,
                position: o.position,
                height: o.height,
                z,
                transparent: o.transparent,
                table,
            });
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
            tables: raw.tables,
            objects,
            camera: raw.camera,
            floor,
            floor_areas,
            hazards,
        })
    }

    /// The objects with their true positions (for `true_target_xy`).
    pub fn objects(&self) -> &[ObjectSpec] {
        &self.objects
    }

    /// The room containing a point, by name.
    pub fn room_at(&self, p: Point2) -> Option<&str> {
        self.rooms.iter().find(|r| point_in_polygon(&r.polygon, p.x, p.y)).map(|r| r.name.as_str())
    }
}

fn check_camera(c: &CameraSpec) -> Result<(), (&'static str, &'static str)> {
    for (k, v) in [
        ("colour_width", c.colour_width),
        ("colour_height", c.colour_height),
        ("depth_width", c.depth_width),
        ("depth_height", c.depth_height),
    ] {
        if v == 0 || v > 8192 {
            return Err((k, "must be in 1..=8192 pixels"));
        }
    }
    for (k, v) in [
        ("hfov_deg", c.hfov_deg),
        ("vfov_deg", c.vfov_deg),
        ("depth_hfov_deg", c.depth_hfov_deg),
        ("depth_vfov_deg", c.depth_vfov_deg),
    ] {
        if !(v.is_finite() && v > 0.0 && v < 170.0) {
            return Err((k, "must be a field of view in (0, 170) degrees"));
        }
    }
    if !(c.min_depth.is_finite() && c.max_depth.is_finite() && c.min_depth >= 0.0 && c.min_depth < c.max_depth) {
        return Err(("min_depth", "needs 0 <= min_depth < max_depth, both finite"));
    }
    if !(c.wall_height.is_finite() && c.wall_height > 0.0) {
        return Err(("wall_height", "must be finite and > 0"));
    }
    let m = c.mount;
    if ![m.x, m.y, m.z, m.yaw, m.pitch, m.roll].iter().all(|v| v.is_finite()) {
        return Err(("mount", "must be finite"));
    }
    if !(m.z > 0.0 && m.z < c.wall_height) {
        return Err(("mount.z", "must be above the floor and below the ceiling"));
    }
    if !c.depth_offset.iter().all(|v| v.is_finite()) {
        return Err(("depth_offset", "must be finite"));
    }
    Ok(())
}
