//! Running the navigation stack in the simulator: each tick the simulator moves the robot with the
//! last command, the laser feeds both costmaps, the costmaps update (local every tick, global at
//! 5 Hz), and the executive decides the next command. Both costmaps are in the map frame and use
//! the simulator's localisation estimate (as if from a localizer).
//!
//! The base's safety events ([`HazardEvent`]: bumps, cliff triggers, falls, slow-zone incidents)
//! go to each goal's [`GoalReport::events`] and, when recording, to each [`TickRecord`]. A fall
//! ends the goal ("fell"); the robot stays down until teleported. Camera frames: off by default;
//! [`NavSim::set_camera`] renders an RGB-D frame at a rate (from the true pose, as the robot's
//! camera sees) and hands it with both costmaps to a hook before the costmaps update.

use super::{BaseSensors, HazardEvent, SensorFrame, SimError, Simulator, World};
use crate::control::DwaConfig;
use crate::costmap::config::{
    CostmapConfig, DataType, FootprintSpec, InflationLayerConfig, ObservationSourceConfig, ObstacleLayerConfig,
    PluginConfig, StaticLayerConfig,
};
use crate::costmap::observation::{Observation, SensorPose};
use crate::costmap::{CostmapError, LayeredCostmap};
use crate::geometry::{Pose2, Twist2};
use crate::navigation::{Executive, Inputs, NavState, Outcome, Stack, StackConfig, StackDefaults, StackError};
use crate::params::ParamError;
use crate::params::Value;
use crate::perception::RgbdCapture;
use crate::planning::{CancelToken, GlobalPlanner, PlannerConfig, PotentialPlanner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Why a run could not be set up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The simulator.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A costmap.
    #[error(transparent)]
    Costmap(#[from] CostmapError),
    /// A parameter.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The parameters do not describe a stack.
    #[error(transparent)]
    Stack(#[from] StackError),
    /// The people tracker's settings.
    #[error(transparent)]
    People(#[from] crate::perception::people::PeopleError),
    /// A camera rate that is not finite and > 0.
    #[error("camera rate must be finite and > 0 Hz, got {0}")]
    CameraRate(f64),
}

/// The reason of a goal that ended because the robot fell down a drop.
pub const FELL: &str = "fell";

/// One tick of a recorded run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TickRecord {
    /// Simulated time, s.
    pub t: f64,
    /// True pose [x, y, yaw].
    pub pose: [f64; 3],
    /// The pose the stack was given.
    pub estimate: [f64; 3],
    /// Odometry pose [x, y, yaw] and measured body twist [vx, vy, w].
    pub odom: [f64; 6],
    /// The command in force after this tick [vx, vy, w].
    pub cmd: [f64; 3],
    /// Executive state.
    pub state: NavState,
    /// Status text.
    pub status: String,
    /// Laser ranges, when a scan arrived.
    pub scan: Option<Vec<f32>>,
    /// Hazard events of this tick (left out when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<HazardEvent>,
}

/// How one goal went.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GoalReport {
    /// The goal [x, y, yaw].
    pub goal: [f64; 3],
    /// Reached.
    pub success: bool,
    /// Why it ended.
    pub reason: String,
    /// Simulated seconds taken.
    pub time_s: f64,
    /// Metres driven.
    pub path_length_m: f64,
    /// Length of the plan on the static map from where the goal was given.
    pub optimal_length_m: f64,
    /// Success weighted by path length.
    pub spl: f64,
    /// Collisions during the goal.
    pub collisions: usize,
    /// Recovery behaviours run.
    pub recoveries: usize,
    /// Escapes from a believed collision begun (`Executive::escapes_run`).
    pub escapes: usize,
    /// Stretches of at least `STUCK_MIN_S` without moving (`sim::stuck_episodes`).
    pub stuck_episodes: usize,
    /// Mean executive cycle (costmap updates excluded), ms of wall time.
    pub mean_cycle_ms: f64,
    /// Hazard events during the goal (left out when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<HazardEvent>,
}

/// What the camera hook gets: the frame, when and where the stack believed it was, and both
/// costmaps (to feed a layer before they update this tick).
pub struct CameraTick<'a> {
    /// The RGB-D frame (rendered at the true pose).
    pub frame: &'a RgbdCapture,
    /// The localisation estimate the stack has this tick.
    pub estimate: Pose2,
    /// Simulated time, s.
    pub time: f64,
    /// The global costmap.
    pub global: &'a mut LayeredCostmap,
    /// The local costmap.
    pub local: &'a mut LayeredCostmap,
}

/// A consumer of camera frames during a run (see [`NavSim::set_camera`]).
pub type CameraHook = Box<dyn FnMut(CameraTick<'_>) + Send>;

/// The camera during a run: its period and next due time, the hook, the last frame.
struct CameraFeed {
    period_s: f64,
    next_s: f64,
    hook: Option<CameraHook>,
    last: Option<RgbdCapture>,
}

/// The simulator with the whole navigation stack on it.
pub struct NavSim {
    /// The simulator.
    pub sim: Simulator,
    /// The global costmap (static + obstacle + inflation).
    pub global: LayeredCostmap,
    /// The local costmap (rolling 6 × 6 m: static + obstacle + inflation).
    pub local: LayeredCostmap,
    /// The executive.
    pub exec: Executive,
    cmd: Twist2,
    frame: SensorFrame,
    ticks: u64,
    dt: f64,
    /// Every tick, when recording.
    pub record: Option<Vec<TickRecord>>,
    /// The true poses driven for the current goal.
    pub driven: Vec<Pose2>,
    /// AMCL, when the stack localises itself (it then sees only laser and odometry).
    pub amcl: Option<crate::localization::Amcl>,
    /// The map the stack was given: the world's map with its tables drawn in, as a map made with
    /// the furniture in place shows them (the extra obstacles and the people are not in it).
    pub stack_map: crate::map::OccupancyGrid,
    /// The world's map with its tables, whatever map the stack was given: random goals'
    /// reachability and the optimal path (SPL) are measured on it.
    pub truth_map: crate::map::OccupancyGrid,
    /// The people tracker, when a costmap has a people layer: each scan's tracks go to every
    /// layer that takes people.
    pub people: Option<super::PeopleTracking>,
    camera: Option<CameraFeed>,
}

/// `grid` with every cell whose centre lies inside one of the world's tables marked occupied.
pub fn furnished_map(grid: &crate::map::OccupancyGrid, world: &World) -> crate::map::OccupancyGrid {
    let mut out = grid.clone();
    let (w, h) = (grid.info.width as usize, grid.info.height as usize);
    let res = f64::from(grid.info.resolution);
    let o = grid.info.origin;
    let (c, s) = (o.yaw.cos(), o.yaw.sin());
    for t in &world.tables {
        // Cells in the table's bounding box only.
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in &t.polygon {
            let (dx, dy) = (p[0] - o.x, p[1] - o.y);
            let (mx, my) = ((c * dx + s * dy) / res, (-s * dx + c * dy) / res);
            (x0, y0, x1, y1) = (x0.min(mx), y0.min(my), x1.max(mx), y1.max(my));
        }
        let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n);
        for my in clamp(y0.floor(), h)..clamp(y1.ceil() + 1.0, h) {
            for mx in clamp(x0.floor(), w)..clamp(x1.ceil() + 1.0, w) {
                let (lx, ly) = ((mx as f64 + 0.5) * res, (my as f64 + 0.5) * res);
                let p = crate::geometry::Point2::new(o.x + c * lx - s * ly, o.y + s * lx + c * ly);
                if crate::geometry::point_in_polygon(&t.polygon, p.x, p.y) {
                    out.data[my * w + mx] = 100;
                }
            }
        }
    }
    out
}

fn laser_source() -> ObservationSourceConfig {
    ObservationSourceConfig {
        data_type: DataType::LaserScan,
        marking: true,
        clearing: true,
        inf_is_valid: true,
        expected_update_rate: 0.5,
        obstacle_range: 2.5,
        raytrace_range: 3.0,
        min_obstacle_height: 0.0,
        max_obstacle_height: 2.0,
        ..ObservationSourceConfig::new("scan")
    }
}

/// The simulated robot's stack where a parameter tree is silent: GlobalPlanner and DWA, a
/// static + obstacle + inflation global costmap and a rolling 6 × 6 m local one for the world's
/// footprint.
fn sim_defaults(world: &World) -> StackDefaults {
    let radius = world.robot.radius.unwrap_or(0.2);
    let footprint = match &world.robot.footprint {
        Some(p) => FootprintSpec::Polygon(p.iter().map(|q| crate::geometry::Point2::new(q[0], q[1])).collect()),
        None => FootprintSpec::Radius(radius),
    };
    let obstacle = PluginConfig::Obstacle(
        "obstacle_layer".into(),
        // Footprint clearing, as costmap_2d's default: a person who walks through the stopped
        // robot leaves marks under it, and those behind it lie in the laser's 90° blind sector,
        // where no ray clears them (issue 28: the robot believed itself in collision for good).
        ObstacleLayerConfig {
            sources: vec![laser_source()],
            track_unknown_space: false,
            footprint_clearing_enabled: true,
            ..Default::default()
        },
    );
    let inflation = PluginConfig::Inflation("inflation_layer".into(), InflationLayerConfig::default());
    // One cell of padding: costs are computed between cell centres, so without it the controller
    // may put the true footprint up to a cell diagonal closer to an obstacle than the costmap says.
    let padding = 0.05;
    let global = CostmapConfig {
        footprint_padding: padding,
        footprint: footprint.clone(),
        plugins: vec![
            PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()),
            obstacle.clone(),
            inflation.clone(),
        ],
        ..Default::default()
    };
    // The local costmap carries the static map too: the laser sees 270°, so walls behind the
    // robot would otherwise vanish from it with the next scan.
    let local = CostmapConfig {
        footprint_padding: padding,
        footprint,
        rolling_window: true,
        width: 6.0,
        height: 6.0,
        plugins: vec![PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()), obstacle, inflation],
        ..Default::default()
    };
    // The omni base strafes: give DWA a y window, and a slightly looser goal.
    fn omni_dwa(d: &mut DwaConfig) {
        d.base.max_vel_y = 0.3;
        d.base.min_vel_y = -0.3;
        d.vy_samples = 7;
        d.vx_samples = 6;
        d.base.xy_goal_tolerance = 0.15;
        d.base.yaw_goal_tolerance = 0.15;
    }
    StackDefaults {
        global_planner: "global_planner/GlobalPlanner",
        local_planner: "dwa_local_planner/DWAPlannerROS",
        global_costmap: Some(global),
        local_costmap: Some(local),
        dwa: Some(omni_dwa),
    }
}

/// What the simulator builds from a parameter tree: [`StackConfig::from_params`] with the
/// simulated robot's defaults.
pub fn stack_config(world: &World, params: &Value) -> Result<StackConfig, RunError> {
    Ok(StackConfig::from_params(params, &sim_defaults(world))?)
}

impl NavSim {
    /// Builds the simulator and the stack; `params` is a move_base parameter tree (move_base keys,
    /// `global_costmap`, `local_costmap`, `NavfnROS`/`GlobalPlanner`, `DWAPlannerROS`), possibly empty.
    pub fn new(world: World, seed: u64, params: &Value) -> Result<Self, RunError> {
        let cfg = stack_config(&world, params)?;
        Self::from_config(world, seed, &cfg)
    }

    /// [`NavSim::new`] from a stack configuration already built (e.g. by [`stack_config`], then
    /// changed); a people layer in either costmap starts the people tracker.
    pub fn from_config(world: World, seed: u64, cfg: &StackConfig) -> Result<Self, RunError> {
        Self::from_config_with_map(world, seed, cfg, None)
    }

    /// [`NavSim::from_config`] with the stack (static layers, AMCL, the people tracker) given
    /// `nav_map` instead of the world's map — e.g. one a mapper made —, the world still the truth
    /// the robot drives in. The map's frame is taken as the world's (a map made from the start
    /// pose with odometry that starts there is).
    pub fn from_config_with_map(
        world: World,
        seed: u64,
        cfg: &StackConfig,
        nav_map: Option<crate::map::OccupancyGrid>,
    ) -> Result<Self, RunError> {
        let sim = Simulator::new(world, seed)?;
        let truth_map = furnished_map(&sim.map.grid, &sim.world);
        let stack_map = nav_map.unwrap_or_else(|| truth_map.clone());
        let people = if super::has_people_layer(cfg) {
            let tracker_cfg = crate::perception::people::PeopleTrackerConfig::default();
            Some(super::PeopleTracking::new(tracker_cfg, stack_map.clone())?)
        } else {
            None
        };
        let Stack { mut global, mut local, executive: exec } = cfg.build(sim.kinematics.clone(), sim.limits)?;
        global.set_map(&stack_map)?;
        if cfg.local_costmap.plugins.iter().any(|p| matches!(p, PluginConfig::Static(..))) {
            local.set_map(&stack_map)?;
        }
        let dt = 1.0 / cfg.move_base.controller_frequency;
        let start = sim.true_pose();
        let frame = SensorFrame {
            time: 0.0,
            scan: None,
            odom: start,
            twist: Twist2::ZERO,
            pose: start,
            base: BaseSensors::default(),
        };
        let mut ns = Self {
            sim,
            global,
            local,
            exec,
            cmd: Twist2::ZERO,
            frame,
            ticks: 0,
            dt,
            record: None,
            driven: vec![start],
            amcl: None,
            stack_map,
            truth_map,
            people,
            camera: None,
        };
        ns.global.update_map(start, 0.0)?;
        ns.local.update_map(start, 0.0)?;
        // A first scan so the costmaps are current before the first goal.
        ns.step_world();
        Ok(ns)
    }

    /// Localises with AMCL from here on, started at the robot's current true pose with `cfg`'s
    /// covariance: the stack then sees only the laser and odometry.
    pub fn enable_amcl(&mut self, mut cfg: crate::localization::AmclConfig, seed: u64) {
        cfg.initial_pose = self.sim.true_pose();
        self.amcl = Some(crate::localization::Amcl::new(cfg, &self.stack_map, seed));
    }

    /// The sensors' last report.
    pub fn last_frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// The command in force (what the last tick decided).
    pub fn command(&self) -> Twist2 {
        self.cmd
    }

    /// Simulated seconds per tick.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Renders a camera frame every `1/hz` simulated seconds from now on (on the first tick due)
    /// and hands it to `hook` (if any) with both costmaps, before they update that tick; the last
    /// frame stays readable ([`last_capture`](Self::last_capture)). Fails if the scene cannot be
    /// loaded or `hz` is not finite and > 0. Frames cost real time (see `ferrobase bench camera`).
    pub fn set_camera(&mut self, hz: f64, hook: Option<CameraHook>) -> Result<(), RunError> {
        if !(hz.is_finite() && hz > 0.0) {
            return Err(RunError::CameraRate(hz));
        }
        self.sim.scene()?;
        self.camera = Some(CameraFeed { period_s: 1.0 / hz, next_s: self.sim.time(), hook, last: None });
        Ok(())
    }

    /// No more camera frames (the default).
    pub fn clear_camera(&mut self) {
        self.camera = None;
    }

    /// The last camera frame rendered, when the camera is on.
    pub fn last_capture(&self) -> Option<&RgbdCapture> {
        self.camera.as_ref().and_then(|c| c.last.as_ref())
    }

    /// Renders and hands out a camera frame when one is due.
    fn camera_tick(&mut self) {
        let Some(feed) = &mut self.camera else { return };
        if self.frame.time + 1e-9 < feed.next_s {
            return;
        }
        while feed.next_s <= self.frame.time + 1e-9 {
            feed.next_s += feed.period_s;
        }
        // The scene was loaded by set_camera, so capturing cannot fail on it.
        let Ok(frame) = self.sim.capture_rgbd() else { return };
        if let Some(hook) = &mut feed.hook {
            hook(CameraTick {
                frame: &frame,
                estimate: self.frame.pose,
                time: self.frame.time,
                global: &mut self.global,
                local: &mut self.local,
            });
        }
        feed.last = Some(frame);
    }

    fn step_world(&mut self) {
        self.frame = self.sim.step(self.cmd, self.dt);
        if let Some(amcl) = &mut self.amcl {
            if let Some(scan) = &self.frame.scan {
                amcl.on_scan(scan, Pose2::default(), self.frame.odom);
            }
            if let Some(e) = amcl.pose(self.frame.odom) {
                self.frame.pose = e.pose;
            }
        }
        if let Some(scan) = &self.frame.scan {
            let p = self.frame.pose;
            let sensor = SensorPose { x: p.x, y: p.y, z: self.sim.world.laser.height, yaw: p.yaw };
            let obs = Observation::from_scan(scan, sensor, &laser_source());
            let t = self.frame.time;
            // Both costmaps have a "scan" source in the default setup; others are ignored here.
            let _ = self.global.add_observation("scan", t, obs.clone());
            let _ = self.local.add_observation("scan", t, obs);
            if let Some(tracking) = &mut self.people {
                let people = tracking.observe(scan, p, t);
                self.global.set_people(people, t);
                self.local.set_people(people, t);
                self.exec.set_people(people, t);
            }
        }
        self.camera_tick();
        let (p, t) = (self.frame.pose, self.frame.time);
        let _ = self.local.update_map(p, t);
        if self.ticks % 4 == 0 {
            let _ = self.global.update_map(p, t);
        }
        self.ticks += 1;
    }

    /// One tick: the world moves, the executive decides.
    pub fn tick(&mut self) -> crate::navigation::Output {
        let events_before = self.sim.events().len();
        self.step_world();
        let mut inputs = Inputs {
            now: self.frame.time,
            pose: self.frame.pose,
            pose_stamp: self.frame.time,
            twist: self.frame.twist,
            global: &mut self.global,
            local: &mut self.local,
        };
        let out = self.exec.tick(&mut inputs);
        if let Some(c) = out.cmd {
            self.cmd = c;
        }
        self.driven.push(self.sim.true_pose());
        if let Some(rec) = &mut self.record {
            let (p, e) = (self.sim.true_pose(), self.frame.pose);
            rec.push(TickRecord {
                t: self.frame.time,
                pose: [p.x, p.y, p.yaw],
                estimate: [e.x, e.y, e.yaw],
                odom: [
                    self.frame.odom.x,
                    self.frame.odom.y,
                    self.frame.odom.yaw,
                    self.frame.twist.vx,
                    self.frame.twist.vy,
                    self.frame.twist.wz,
                ],
                cmd: [self.cmd.vx, self.cmd.vy, self.cmd.wz],
                state: out.state,
                status: out.status.clone(),
                scan: self.frame.scan.as_ref().map(|s| s.ranges.clone()),
                events: self.sim.events()[events_before..].to_vec(),
            });
        }
        out
    }

    /// Zero velocity now: the current goal (if any) is cancelled and the command zeroed.
    pub fn stop(&mut self) {
        let _ = self.exec.cancel();
        self.cmd = Twist2::ZERO;
    }

    /// The world's map with inflation only, for the robot's inscribed radius: what "reachable"
    /// and "optimal" are measured on (what the sensors add is the stack's business).
    fn static_costmap(&self) -> Option<LayeredCostmap> {
        let mut statics = LayeredCostmap::from_config(&CostmapConfig {
            footprint: FootprintSpec::Radius(self.global.footprint().inscribed_radius()),
            footprint_padding: 0.0,
            ..Default::default()
        })
        .ok()?;
        statics.set_map(&self.truth_map).ok()?;
        statics.update_map(self.sim.true_pose(), 0.0).ok()?;
        Some(statics)
    }

    /// Length of a plan on the static map from the robot to `goal` (the "optimal" path), 0 if none.
    pub fn optimal_length(&self, goal: Pose2) -> f64 {
        let Some(statics) = self.static_costmap() else { return 0.0 };
        let mut p = PotentialPlanner::new(PlannerConfig::global_planner());
        match p.plan(statics.master(), self.sim.true_pose(), goal, None, &CancelToken::new()) {
            Ok(plan) => plan.poses.windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y)).sum(),
            Err(_) => 0.0,
        }
    }

    /// Drives to `goal` until it ends or `timeout` simulated seconds pass.
    pub fn run_goal(&mut self, goal: Pose2, tolerance: Option<f64>, timeout: f64) -> GoalReport {
        self.run_goal_observed(goal, tolerance, timeout, &mut |_, _| {})
    }

    /// [`run_goal`](Self::run_goal), handing each tick's sensor frame and the true pose to
    /// `observe` (a mapper listening to the laser and the odometry).
    pub fn run_goal_observed(
        &mut self,
        goal: Pose2,
        tolerance: Option<f64>,
        timeout: f64,
        observe: &mut dyn FnMut(&SensorFrame, Pose2),
    ) -> GoalReport {
        self.run_goal_watched(goal, tolerance, timeout, &mut |ns| observe(&ns.frame, ns.sim.true_pose()))
    }

    /// [`run_goal`](Self::run_goal), handing the whole simulation to `watch` after each tick
    /// (benchmarks reading the true people, the tracker and the command).
    pub fn run_goal_watched(
        &mut self,
        goal: Pose2,
        tolerance: Option<f64>,
        timeout: f64,
        watch: &mut dyn FnMut(&NavSim),
    ) -> GoalReport {
        let optimal = self.optimal_length(goal);
        let (t0, c0, d0) = (self.sim.time(), self.sim.collisions(), self.sim.travelled());
        let e0 = self.sim.events().len();
        self.driven = vec![self.sim.true_pose()];
        let mut wall = 0.0;
        let mut cycles = 0usize;
        if let Some(out) = self.exec.set_goal(goal, tolerance, self.sim.time()) {
            if let Some(c) = out.cmd {
                self.cmd = c;
            }
        }
        let mut outcome = None;
        while self.sim.time() - t0 < timeout {
            if self.sim.fallen() {
                // The episode is over: the robot lies at the bottom of a drop.
                let _ = self.exec.cancel();
                self.cmd = Twist2::ZERO;
                outcome = Some(Outcome::Aborted(crate::navigation::AbortReason::Fell));
                break;
            }
            let start = std::time::Instant::now();
            let out = self.tick();
            wall += start.elapsed().as_secs_f64();
            cycles += 1;
            watch(self);
            if let Some(o) = out.outcome {
                outcome = Some(o);
                break;
            }
        }
        let outcome = match outcome {
            Some(o) => o,
            None => {
                let cancelled = self.exec.cancel();
                if let Some(c) = cancelled.and_then(|o| o.cmd) {
                    self.cmd = c;
                }
                Outcome::Aborted(crate::navigation::AbortReason::TimedOut { after_s: timeout })
            }
        };
        let success = outcome == Outcome::Succeeded;
        let driven = self.sim.travelled() - d0;
        let reason = match &outcome {
            Outcome::Succeeded => "goal reached".to_string(),
            Outcome::Aborted(r) => r.to_string(),
            Outcome::Preempted => "preempted".to_string(),
        };
        let spl = if success && optimal > 0.0 { optimal / driven.max(optimal) } else { 0.0 };
        GoalReport {
            goal: [goal.x, goal.y, goal.yaw],
            success,
            reason,
            time_s: self.sim.time() - t0,
            path_length_m: driven,
            optimal_length_m: optimal,
            spl,
            collisions: self.sim.collisions() - c0,
            recoveries: self.exec.recoveries_run,
            escapes: self.exec.escapes_run,
            stuck_episodes: super::stuck_episodes(&self.driven, self.dt),
            mean_cycle_ms: if cycles > 0 { wall * 1e3 / cycles as f64 } else { 0.0 },
            events: self.sim.events()[e0..].to_vec(),
        }
    }

    /// A random goal, free in the global costmap and reachable on the static map from the true
    /// pose (deterministic for the RNG; what the sensors left around the robot does not matter).
    pub fn random_goal(&self, rng: &mut ChaCha8Rng) -> Option<Pose2> {
        let c = self.global.master();
        let statics = self.static_costmap()?;
        let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
        for _ in 0..500 {
            let (x, y) = (rng.gen_range(0..c.size_x()), rng.gen_range(0..c.size_y()));
            if c.cost(x, y) != Some(0) {
                continue;
            }
            let (wx, wy) = c.map_to_world(x, y);
            let yaw = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let goal = Pose2::new(wx, wy, yaw);
            let far = (wx - self.sim.true_pose().x).hypot(wy - self.sim.true_pose().y) > 2.0;
            if far && planner.plan(statics.master(), self.sim.true_pose(), goal, None, &CancelToken::new()).is_ok() {
                return Some(goal);
            }
        }
        None
    }
}

/// A seeded RNG for goal picking.
pub fn goal_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15)
}
