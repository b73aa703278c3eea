//! The embedded simulator: a world file's map, obstacles and people as the true world; the robot's
//! wheels driven through its kinematics with speed/acceleration limits and slip; collisions against
//! the true world with the real footprint (the robot stops and the collision is counted); a laser
//! cast against the true world; odometry that drifts; a localisation estimate with noise. The
//! navigation stack sees only the laser, odometry and that estimate. Time is the simulator's own
//! clock and all noise comes from one seeded RNG, so a run is the same for the same seed.
//!
//! What a 2D laser misses (`hazards:` in the world file, see [`HazardSpec`]): low obstacles and
//! glass are solid, drops end the episode as a fall, slow zones record incidents. The base has a
//! bumper and two front cliff sensors ([`BaseSensors`], in every [`SensorFrame`]); every bump,
//! cliff trigger, fall and slow-zone incident is a [`HazardEvent`] ([`Simulator::events`]). The
//! ground truth for labels: [`Truth::height_at`], [`Truth::material_at`],
//! [`Truth::hazard_class_at`], [`Truth::hazard_raster`], and the camera's per-pixel
//! [`LabelImage`] ([`Simulator::capture_labelled`]). A navigation run can render camera frames at
//! a rate and hand them to a hook ([`NavSim::set_camera`]).

mod base;
mod camera;
mod camera_hazards;
pub mod fetch;
mod ground;
mod hazards;
mod learned;
mod metrics;
mod people;
mod picture;
mod run;
mod slam;
mod truth;
mod world;

pub use base::{cliff_sensor_points, wheel_points, BaseSensors, HazardCounts, HazardEvent, HazardEventKind, Side};
pub use camera::{camera_geometry, object_box, SceneGrid, Texture};
pub use camera_hazards::{LabelImage, PixelClass};
pub use ground::{HazardClass, HazardRaster, LethalKind, Material};
pub use hazards::{
    FloorMaterial, FloorSpec, HazardSpec, Look, SlowMaterial, TextureName, LOW_OBSTACLE_MAX_M, LOW_OBSTACLE_MIN_M,
};
pub use learned::{add_learned_layers, learned_hook, learned_layer_config, render_hazard_panels, LearnedStats};
pub use metrics::{stuck_episodes, STUCK_MIN_S, STUCK_RADIUS_M, STUCK_TURN_RAD};
pub use people::{add_people_layers, has_people_layer, near_occupied, visible_people, PeopleTracking};
pub use picture::{render_run, render_slam};
pub use run::{
    furnished_map, goal_rng, stack_config, CameraHook, CameraTick, GoalReport, NavSim, RunError, TickRecord, FELL,
};
pub use slam::{align, map_quality, KeyframeRecord, Listener, SlamMetrics, SlamRunError, SlamSim};
pub use truth::{person_at, Contact, ContactWith, Truth};
pub use world::{
    BaseSpec, CameraSpec, LaserSpec, MountSpec, NoiseSpec, ObjectSpec, ObstacleSpec, PersonSpec, RobotSpec, Room,
    TableSpec, World, WorldError,
};

use crate::geometry::LaserScan;
use crate::geometry::{integrate_twist, normalize_angle, Footprint, Point2, Pose2, Twist2};
use crate::kinematics::{DiffDrive, Kinematics, KinematicsError, Omni, WheelLimits};
use crate::map::{load_map, LoadedMap};
use crate::sampling::gaussian;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// What the robot's sensors report after a step.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorFrame {
    /// Simulated time, seconds.
    pub time: f64,
    /// A scan, when one was due this step.
    pub scan: Option<LaserScan>,
    /// Odometry pose (odom frame; drifts).
    pub odom: Pose2,
    /// Body twist measured by the wheel encoders.
    pub twist: Twist2,
    /// The localisation estimate in the map frame (true pose plus noise).
    pub pose: Pose2,
    /// The bumper, the cliff sensors and whether the robot has fallen.
    pub base: BaseSensors,
}

/// Why the simulator could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The world file.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The robot's kinematics.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The robot's footprint.
    #[error(transparent)]
    Footprint(#[from] crate::geometry::FootprintError),
    /// An object's photo could not be loaded (run scripts/fetch_vision.sh).
    #[error(transparent)]
    Photo(#[from] crate::mack::StampError),
    /// The start pose is inside an obstacle or over a drop.
    #[error("the start pose ({x:.2}, {y:.2}) collides with the world or stands over a drop")]
    StartInCollision {
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
}

/// The simulator.
pub struct Simulator {
    /// The world file.
    pub world: World,
    /// The map as map_server would serve it.
    pub map: LoadedMap,
    /// The true world.
    pub truth: Truth,
    /// The robot's kinematics.
    pub kinematics: Arc<dyn Kinematics>,
    /// Its wheel limits.
    pub limits: WheelLimits,
    /// Its footprint (unpadded).
    pub footprint: Footprint,
    rng: ChaCha8Rng,
    time: f64,
    pose: Pose2,
    odom: Pose2,
    wheels: Vec<f64>,
    next_scan: f64,
    collisions: usize,
    static_collisions: usize,
    moving_people_collisions: usize,
    in_contact: bool,
    travelled: f64,
    camera_rng: ChaCha8Rng,
    scene: Option<Arc<(SceneGrid, Vec<Texture>)>>,
    /// A fixed error [x, y] of the localisation estimate, metres in the map frame, added to its
    /// noise (default: none): a believed pose off the truth, for what localisation error does.
    pub estimate_offset: [f64; 2],
    hazard_rng: ChaCha8Rng,
    cliff_points: [[f64; 2]; 2],
    wheel_points: Vec<[f64; 2]>,
    has_drops: bool,
    has_slow_zones: bool,
    base: BaseSensors,
    events: Vec<HazardEvent>,
    /// Per hazard index: `None` outside it, `Some(incident recorded)` inside a slow zone.
    slow_visits: Vec<Option<bool>>,
}

impl Simulator {
    /// Loads a world file and places the robot at its start.
    pub fn new(world: World, seed: u64) -> Result<Self, SimError> {
        let map = load_map(&world.map).map_err(WorldError::from)?;
        let truth = Truth::new(&world, &map.grid);
        let kinematics: Arc<dyn Kinematics> = match &world.robot.base {
            BaseSpec::Omni3 { wheel_distance, alpha_deg, wheel_radius } => {
                Arc::new(Omni::three_wheel(alpha_deg.to_radians(), *wheel_distance, *wheel_radius)?)
            }
            BaseSpec::Diff { track, wheel_radius } => Arc::new(DiffDrive::new(*track, *wheel_radius)?),
        };
        let footprint = match (&world.robot.footprint, world.robot.radius) {
            (Some(poly), _) => {
                let pts: Vec<Point2> = poly.iter().map(|p| Point2::new(p[0], p[1])).collect();
                Footprint::from_polygon(&pts, 0.0)?
            }
            (None, Some(r)) => Footprint::from_radius(r, 0.0)?,
            (None, None) => Footprint::from_radius(0.2, 0.0)?,
        };
        let limits = WheelLimits { max_speed: world.robot.max_wheel_speed, max_accel: world.robot.max_wheel_accel };
        let start = Pose2::new(world.start[0], world.start[1], world.start[2]);
        if truth.collides(footprint.points(), start, &truth.people_at(0.0)) {
            return Err(SimError::StartInCollision { x: start.x, y: start.y });
        }
        let over_drop = std::iter::once([start.x, start.y])
            .chain(base::wheel_points(&world.robot.base).iter().map(|w| {
                let p = start.transform_point(Point2::new(w[0], w[1]));
                [p.x, p.y]
            }))
            .any(|p| truth.drop_at(p[0], p[1]).is_some());
        if over_drop {
            return Err(SimError::StartInCollision { x: start.x, y: start.y });
        }
        let n = kinematics.wheel_count();
        let cliff_points = base::cliff_sensor_points(world.robot.cliff_sensors, &footprint);
        let wheel_points = base::wheel_points(&world.robot.base);
        let has_drops = world.hazards.iter().any(|h| matches!(h, HazardSpec::Drop { .. }));
        let has_slow_zones = world.hazards.iter().any(|h| matches!(h, HazardSpec::SlowZone { .. }));
        let slow_visits = vec![None; world.hazards.len()];
        Ok(Self {
            world,
            map,
            truth,
            kinematics,
            limits,
            footprint,
            rng: ChaCha8Rng::seed_from_u64(seed),
            time: 0.0,
            pose: start,
            odom: start,
            wheels: vec![0.0; n],
            next_scan: 0.0,
            collisions: 0,
            static_collisions: 0,
            moving_people_collisions: 0,
            in_contact: false,
            travelled: 0.0,
            camera_rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6361_6d65_7261),
            scene: None,
            estimate_offset: [0.0; 2],
            hazard_rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6861_7a61_7264),
            cliff_points,
            wheel_points,
            has_drops,
            has_slow_zones,
            base: BaseSensors::default(),
            events: Vec::new(),
            slow_visits,
        })
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The true pose (for metrics and pictures; not for the navigation stack).
    pub fn true_pose(&self) -> Pose2 {
        self.pose
    }

    /// Moves the robot (for tests and for placing it between goals); a fallen robot stands again.
    pub fn teleport(&mut self, p: Pose2) {
        self.pose = p;
        self.odom = p;
        self.wheels.iter_mut().for_each(|w| *w = 0.0);
        self.base.fallen = false;
    }

    /// Every hazard event so far, in order.
    pub fn events(&self) -> &[HazardEvent] {
        &self.events
    }

    /// The bumper and cliff sensors after the last step.
    pub fn base_sensors(&self) -> BaseSensors {
        self.base
    }

    /// Whether the robot has fallen down a drop (it no longer moves until teleported).
    pub fn fallen(&self) -> bool {
        self.base.fallen
    }

    /// The cliff sensors [left, right], robot frame, metres.
    pub fn cliff_sensors(&self) -> [[f64; 2]; 2] {
        self.cliff_points
    }

    /// Where the wheels touch the floor, robot frame, metres.
    pub fn wheel_points(&self) -> &[[f64; 2]] {
        &self.wheel_points
    }

    /// Sets the odometry pose (e.g. to carry the robot away without the odometry noticing).
    pub fn set_odometry(&mut self, odom: Pose2) {
        self.odom = odom;
    }

    /// Collisions so far (each contact counted once).
    pub fn collisions(&self) -> usize {
        self.collisions
    }

    /// Collisions with walls and obstacles (not people).
    pub fn static_collisions(&self) -> usize {
        self.static_collisions
    }

    /// Collisions with people where the robot was driving toward the person (faster than 2 cm/s);
    /// a person walking into a stopped, turning or retreating robot is not counted here.
    pub fn moving_people_collisions(&self) -> usize {
        self.moving_people_collisions
    }

    /// The people (centre, radius) where they are now.
    pub fn people(&self) -> Vec<(Point2, f64)> {
        self.truth.people_at(self.time)
    }

    /// Metres driven so far (true).
    pub fn travelled(&self) -> f64 {
        self.travelled
    }

    /// Whether the robot currently touches something.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// The wall grid and the objects' photos the camera renders (loaded on first use).
    pub fn scene(&mut self) -> Result<Arc<(SceneGrid, Vec<Texture>)>, SimError> {
        if let Some(s) = &self.scene {
            return Ok(s.clone());
        }
        let grid = SceneGrid::new(&self.world, &self.map.grid);
        let catalogue = crate::mack::PhotoCatalogue::shipped().map_err(crate::mack::StampError::from)?;
        let textures = self
            .world
            .objects
            .iter()
            .map(|o| catalogue.cutout(&o.photo).map(|image| Texture { image }))
            .collect::<Result<Vec<_>, _>>()?;
        let s = Arc::new((grid, textures));
        self.scene = Some(s.clone());
        Ok(s)
    }

    /// An RGB-D frame from the camera at the current true pose, people included. Noise comes from
    /// the camera's own seeded RNG, so capturing does not change the other sensors' noise.
    pub fn capture_rgbd(&mut self) -> Result<crate::perception::RgbdCapture, SimError> {
        let scene = self.scene()?;
        let people = self.truth.people_at(self.time);
        Ok(camera::render(&self.world, &scene.0, &scene.1, people, self.pose, self.time, &mut self.camera_rng, false).0)
    }

    /// [`capture_rgbd`](Self::capture_rgbd) with the privileged per-pixel truth of the colour
    /// image (for teachers and evaluation, never for the stack).
    pub fn capture_labelled(&mut self) -> Result<(crate::perception::RgbdCapture, LabelImage), SimError> {
        let scene = self.scene()?;
        let people = self.truth.people_at(self.time);
        let (f, labels) =
            camera::render(&self.world, &scene.0, &scene.1, people, self.pose, self.time, &mut self.camera_rng, true);
        let (w, h) = (f.color_intrinsics.width, f.color_intrinsics.height);
        Ok((f, labels.unwrap_or_else(|| LabelImage::empty(w, h))))
    }

    /// Advances `dt` seconds with the commanded body twist; returns what the sensors report.
    pub fn step(&mut self, cmd: Twist2, dt: f64) -> SensorFrame {
        let k = self.kinematics.clone();
        let current = k.forward(&self.wheels).unwrap_or(Twist2::ZERO);
        let limited = self.limits.apply(&*k, cmd, current, dt).twist;
        let target = k.inverse(limited);
        // Encoders measure the wheels; slip makes the ground speed differ from them.
        let slip = self.world.robot.slip_noise;
        let ground: Vec<f64> = target.iter().map(|&w| w * (1.0 + slip * gaussian(&mut self.rng))).collect();
        self.wheels = target;
        let true_twist = k.forward(&ground).unwrap_or(Twist2::ZERO);
        let people = self.truth.people_at(self.time + dt);
        let next = integrate_twist(self.pose, true_twist, dt);
        let t_after = self.time + dt;
        let here = [self.pose.x, self.pose.y, self.pose.yaw];
        let heading = (next.x - self.pose.x, next.y - self.pose.y);
        let was_cliff = self.base.cliff;
        self.base = BaseSensors { fallen: self.base.fallen, ..BaseSensors::default() };
        let cliff = if self.has_drops { self.cliff_over(next) } else { [false; 2] };
        if self.base.fallen {
            self.wheels.iter_mut().for_each(|w| *w = 0.0);
        } else if let Some(contact) = self.truth.contact(self.footprint.points(), next, &people, heading) {
            if !self.in_contact {
                self.collisions += 1;
                let kind = HazardEventKind::Bump { point: contact.point, what: contact.what };
                self.events.push(HazardEvent { t: t_after, pose: here, kind });
                if self.truth.collides(self.footprint.points(), next, &[]) {
                    self.static_collisions += 1;
                } else {
                    // A person: was the robot driving toward them, or did they walk into it?
                    let (s, c) = self.pose.yaw.sin_cos();
                    let v = (c * true_twist.vx - s * true_twist.vy, s * true_twist.vx + c * true_twist.vy);
                    let nearest = people.iter().min_by(|a, b| {
                        let da = (a.0.x - self.pose.x).hypot(a.0.y - self.pose.y);
                        let db = (b.0.x - self.pose.x).hypot(b.0.y - self.pose.y);
                        da.total_cmp(&db)
                    });
                    if let Some((p, _)) = nearest {
                        let (dx, dy) = (p.x - self.pose.x, p.y - self.pose.y);
                        let d = dx.hypot(dy).max(1e-9);
                        if (v.0 * dx + v.1 * dy) / d > 0.02 {
                            self.moving_people_collisions += 1;
                        }
                    }
                }
            }
            self.in_contact = true;
            self.base.bumper = Some(contact);
            self.wheels.iter_mut().for_each(|w| *w = 0.0);
        } else if cliff.iter().any(|&c| c) {
            // The firmware refuses a step that puts a cliff sensor over a drop.
            for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
                if cliff[i] && !was_cliff[i] {
                    self.events.push(HazardEvent { t: t_after, pose: here, kind: HazardEventKind::Cliff { side } });
                }
            }
            self.base.cliff = cliff;
            self.in_contact = self.truth.collides(self.footprint.points(), self.pose, &people);
            self.wheels.iter_mut().for_each(|w| *w = 0.0);
        } else {
            self.in_contact = self.truth.collides(self.footprint.points(), self.pose, &people);
            self.travelled += (next.x - self.pose.x).hypot(next.y - self.pose.y);
            self.pose = next;
            let now = [next.x, next.y, next.yaw];
            if self.has_drops && self.floor_points(next).iter().any(|p| self.truth.drop_at(p[0], p[1]).is_some()) {
                self.base.fallen = true;
                self.events.push(HazardEvent { t: t_after, pose: now, kind: HazardEventKind::Fall });
                self.wheels.iter_mut().for_each(|w| *w = 0.0);
            }
            if self.has_slow_zones {
                self.slow_zones(next, true_twist.vx.hypot(true_twist.vy), t_after);
            }
        }
        let measured = k.forward(&self.wheels).unwrap_or(Twist2::ZERO);
        // Odometry drift is a random walk: its standard deviation grows with the square root of
        // the distance (rotation) — σ·√ds per step of ds, so σ after 1 m (1 rad) whatever the
        // step. (The drift used to be σ·ds^1.5 per step: at 20 Hz, about 1/50 of the noise the
        // world file declares.)
        let n = self.world.noise.clone();
        let ds = measured.speed() * dt;
        let dth = measured.wz.abs() * dt;
        let walk = |sigma: f64, d: f64| if d > 1e-12 { sigma / d.sqrt() } else { 0.0 };
        let (kt, kr) = (walk(n.odom_translation, ds), walk(n.odom_rotation, dth));
        let drift = Twist2::new(
            measured.vx * (1.0 + kt * gaussian(&mut self.rng)),
            measured.vy * (1.0 + kt * gaussian(&mut self.rng)),
            measured.wz * (1.0 + kr * gaussian(&mut self.rng)),
        );
        self.odom = integrate_twist(self.odom, drift, dt);
        self.time += dt;
        let scan = if self.time + 1e-9 >= self.next_scan {
            self.next_scan = self.time + 1.0 / self.world.laser.rate_hz;
            Some(self.scan(&people))
        } else {
            None
        };
        let pose = Pose2::new(
            self.pose.x + self.estimate_offset[0] + n.pose_xy * gaussian(&mut self.rng),
            self.pose.y + self.estimate_offset[1] + n.pose_xy * gaussian(&mut self.rng),
            normalize_angle(self.pose.yaw + n.pose_yaw * gaussian(&mut self.rng)),
        );
        SensorFrame { time: self.time, scan, odom: self.odom, twist: measured, pose, base: self.base }
    }

    /// [left, right]: whether each cliff sensor is over a drop with the robot at `pose`.
    fn cliff_over(&self, pose: Pose2) -> [bool; 2] {
        self.cliff_points.map(|c| {
            let p = pose.transform_point(Point2::new(c[0], c[1]));
            self.truth.drop_at(p.x, p.y).is_some()
        })
    }

    /// The footprint's centre and the wheels' contact points at `pose`, map frame.
    fn floor_points(&self, pose: Pose2) -> Vec<[f64; 2]> {
        std::iter::once([pose.x, pose.y])
            .chain(self.wheel_points.iter().map(|w| {
                let p = pose.transform_point(Point2::new(w[0], w[1]));
                [p.x, p.y]
            }))
            .collect()
    }

    /// Records a slow-zone incident on the first step of a visit driven faster than the zone's
    /// safe speed with a wheel or the centre on it; a visit lasts while the zone is within the
    /// footprint's circumscribed radius of its centre (so a thin cable crossed by several wheels
    /// is one incident).
    fn slow_zones(&mut self, pose: Pose2, speed: f64, t: f64) {
        let on: Vec<usize> =
            self.floor_points(pose).iter().filter_map(|p| self.truth.slow_zone_at(p[0], p[1]).map(|z| z.0)).collect();
        let reach = self.footprint.circumscribed_radius();
        for (i, h) in self.truth.hazards().iter().enumerate() {
            let HazardSpec::SlowZone { polygon, material, safe_speed, .. } = h else { continue };
            let near = crate::geometry::point_in_polygon(polygon, pose.x, pose.y)
                || (0..polygon.len()).any(|k| {
                    let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
                    ground::segment_distance(a, b, pose.x, pose.y) <= reach
                });
            if !near {
                self.slow_visits[i] = None;
                continue;
            }
            let flagged = self.slow_visits[i].unwrap_or(false);
            let fast = on.contains(&i) && speed > *safe_speed;
            if fast && !flagged {
                let kind = HazardEventKind::Slow { material: *material, speed, safe_speed: *safe_speed };
                self.events.push(HazardEvent { t, pose: [pose.x, pose.y, pose.yaw], kind });
            }
            self.slow_visits[i] = Some(flagged || fast);
        }
    }

    fn scan(&mut self, people: &[(Point2, f64)]) -> LaserScan {
        let l = self.world.laser.clone();
        let inc = (l.angle_max - l.angle_min) / (l.beams - 1) as f64;
        let o = Point2::new(self.pose.x, self.pose.y);
        let ranges = (0..l.beams)
            .map(|i| {
                let a = self.pose.yaw + l.angle_min + inc * i as f64;
                let r = self.truth.cast_laser(o, a, l.range_max, people, &mut self.hazard_rng);
                if r >= l.range_max {
                    f32::INFINITY
                } else {
                    (r + l.noise * gaussian(&mut self.rng)).max(0.0) as f32
                }
            })
            .collect();
        LaserScan {
            angle_min: l.angle_min as f32,
            angle_increment: inc as f32,
            range_min: l.range_min as f32,
            range_max: l.range_max as f32,
            ranges,
        }
    }
}
