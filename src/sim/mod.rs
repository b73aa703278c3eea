//! The embedded simulator: a world file's map, obstacles and people as the true world; the robot's
//! wheels driven through its kinematics with speed/acceleration limits and slip; collisions against
//! the true world with the real footprint (the robot stops and the collision is counted); a laser
//! cast against the true world; odometry that drifts; a localisation estimate with noise. The
//! navigation stack sees only the laser, odometry and that estimate. Time is the simulator's own
//! clock and all noise comes from one seeded RNG, so a run is the same for the same seed.

mod camera;
pub mod fetch;
mod metrics;
mod people;
mod picture;
mod run;
mod slam;
mod truth;
mod world;

pub use camera::{camera_geometry, object_box, SceneGrid, Texture};
pub use metrics::{stuck_episodes, STUCK_MIN_S, STUCK_RADIUS_M, STUCK_TURN_RAD};
pub use people::{add_people_layers, has_people_layer, near_occupied, visible_people, PeopleTracking};
pub use picture::{render_run, render_slam};
pub use run::{furnished_map, goal_rng, stack_config, GoalReport, NavSim, RunError, TickRecord};
pub use slam::{align, map_quality, KeyframeRecord, Listener, SlamMetrics, SlamRunError, SlamSim};
pub use truth::{person_at, Truth};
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
    /// The start pose is inside an obstacle.
    #[error("the start pose ({x:.2}, {y:.2}) collides with the world")]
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
        let n = kinematics.wheel_count();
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

    /// Moves the robot (for tests and for placing it between goals).
    pub fn teleport(&mut self, p: Pose2) {
        self.pose = p;
        self.odom = p;
        self.wheels.iter_mut().for_each(|w| *w = 0.0);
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
        Ok(camera::render(&self.world, &scene.0, &scene.1, people, self.pose, self.time, &mut self.camera_rng))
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
        if self.truth.collides(self.footprint.points(), next, &people) {
            if !self.in_contact {
                self.collisions += 1;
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
            self.wheels.iter_mut().for_each(|w| *w = 0.0);
        } else {
            self.in_contact = self.truth.collides(self.footprint.points(), self.pose, &people);
            self.travelled += (next.x - self.pose.x).hypot(next.y - self.pose.y);
            self.pose = next;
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
        SensorFrame { time: self.time, scan, odom: self.odom, twist: measured, pose }
    }

    fn scan(&mut self, people: &[(Point2, f64)]) -> LaserScan {
        let l = self.world.laser.clone();
        let inc = (l.angle_max - l.angle_min) / (l.beams - 1) as f64;
        let o = Point2::new(self.pose.x, self.pose.y);
        let ranges = (0..l.beams)
            .map(|i| {
                let a = self.pose.yaw + l.angle_min + inc * i as f64;
                let r = self.truth.cast(o, a, l.range_max, people);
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
