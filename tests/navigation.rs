//! The move_base executive: each transition with scripted planners and controllers (the
//! algorithms are tested elsewhere), and whole runs in the simulator.

use ferrobase::control::{ControlError, Controller, RobotState};
use ferrobase::costmap::config::{CostmapConfig, FootprintSpec};
use ferrobase::costmap::{Costmap, LayeredCostmap};
use ferrobase::geometry::{Footprint, Pose2, Twist2};
use ferrobase::map::{MapInfo, OccupancyGrid};
use ferrobase::navigation::*;
use ferrobase::planning::{CancelToken, GlobalPlanner, Plan, PlanError};
use std::sync::{Arc, Mutex};

/// A planner that fails with NoPath while `fail` is set, else returns a straight two-pose plan.
struct Scripted {
    fail: Arc<Mutex<Option<PlanError>>>,
}

impl GlobalPlanner for Scripted {
    fn plan(&mut self, _c: &Costmap, s: Pose2, g: Pose2, _t: Option<f64>, _k: &CancelToken) -> Result<Plan, PlanError> {
        if let Some(e) = self.fail.lock().unwrap().clone() {
            return Err(e);
        }
        Ok(Plan { poses: vec![s, g], goal: g, start_in_inscribed: false, expanded: 0 })
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Drive,
    Fail,
    Reach,
}

/// A controller that drives forward, fails, or reports the goal reached, as told.
struct Puppet {
    mode: Arc<Mutex<Mode>>,
    reached: bool,
    /// The inscribed radius of every footprint it was given.
    footprints: Arc<Mutex<Vec<f64>>>,
}

impl Controller for Puppet {
    fn set_plan(&mut self, _p: &[Pose2]) -> Result<(), ControlError> {
        Ok(())
    }
    fn compute(&mut self, _s: &RobotState, _c: &Costmap) -> Result<Twist2, ControlError> {
        self.reached = false;
        match *self.mode.lock().unwrap() {
            Mode::Drive => Ok(Twist2::new(0.3, 0.0, 0.0)),
            Mode::Fail => Err(ControlError::NoValidTrajectory { candidates: 10, reason: "scripted".into() }),
            Mode::Reach => {
                self.reached = true;
                Ok(Twist2::ZERO)
            }
        }
    }
    fn goal_reached(&self) -> bool {
        self.reached
    }
    fn set_tolerance(&mut self, _xy: Option<f64>, _yaw: Option<f64>) {}
    fn escape(&self) -> Option<&ferrobase::control::EscapeStep> {
        None
    }
    fn set_footprint(&mut self, f: ferrobase::geometry::Footprint) {
        self.footprints.lock().unwrap().push(f.inscribed_radius());
    }
}

struct Rig {
    exec: Executive,
    fail: Arc<Mutex<Option<PlanError>>>,
    mode: Arc<Mutex<Mode>>,
    global: LayeredCostmap,
    local: LayeredCostmap,
    now: f64,
    pose: Pose2,
    stamp_lag: f64,
}

fn free_costmap() -> LayeredCostmap {
    let map = OccupancyGrid {
        info: MapInfo { width: 100, height: 100, resolution: 0.05, origin: Pose2::default() },
        data: vec![0; 10000],
    };
    let mut lc =
        LayeredCostmap::from_config(&CostmapConfig { footprint: FootprintSpec::Radius(0.2), ..Default::default() })
            .unwrap();
    lc.set_map(&map).unwrap();
    lc.update_map(Pose2::new(2.5, 2.5, 0.0), 0.0).unwrap();
    lc
}

impl Rig {
    fn new(cfg: MoveBaseConfig) -> Self {
        let fail = Arc::new(Mutex::new(None));
        let mode = Arc::new(Mutex::new(Mode::Drive));
        let exec = Executive::new(
            cfg,
            Box::new(Scripted { fail: fail.clone() }),
            Box::new(Puppet { mode: mode.clone(), reached: false, footprints: Arc::default() }),
            Footprint::from_radius(0.2, 0.01).unwrap(),
        );
        Self {
            exec,
            fail,
            mode,
            global: free_costmap(),
            local: free_costmap(),
            now: 0.0,
            pose: Pose2::new(2.5, 2.5, 0.0),
            stamp_lag: 0.0,
        }
    }

    fn tick(&mut self) -> Output {
        self.now += 0.05;
        let mut inp = Inputs {
            now: self.now,
            pose: self.pose,
            pose_stamp: self.now - self.stamp_lag,
            twist: Twist2::ZERO,
            global: &mut self.global,
            local: &mut self.local,
        };
        let out = self.exec.tick(&mut inp);
        // the robot turns when told to (for the rotate recovery)
        if let Some(c) = out.cmd {
            self.pose.yaw += c.wz * 0.05;
        }
        out
    }

    /// Ticks until an outcome or `secs`; returns every output.
    fn run(&mut self, secs: f64) -> Vec<Output> {
        let mut v = Vec::new();
        let end = self.now + secs;
        while self.now < end {
            let o = self.tick();
            let done = o.outcome.is_some();
            v.push(o);
            if done {
                break;
            }
        }
        v
    }
}

fn no_path() -> PlanError {
    PlanError::NoPath { sx: 0.0, sy: 0.0, scx: 0, scy: 0, gx: 1.0, gy: 1.0, gcx: 1, gcy: 1 }
}

#[test]
fn planner_failure_patience_recoveries_then_abort() {
    let mut r = Rig::new(MoveBaseConfig::default());
    let names: Vec<String> = r.exec.recoveries().iter().map(|x| x.name().to_string()).collect();
    assert_eq!(names, ["conservative_reset", "rotate_recovery", "aggressive_reset", "rotate_recovery"]);
    *r.fail.lock().unwrap() = Some(no_path());
    assert!(r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now).is_none());
    let outs = r.run(4.9);
    assert!(
        outs.iter().all(|o| o.state == NavState::Planning && o.cmd.is_none()),
        "planning within patience, no zero flood"
    );
    let outs = r.run(60.0);
    let states: Vec<NavState> = outs.iter().map(|o| o.state).collect();
    assert!(states.contains(&NavState::Clearing));
    // the rotate recoveries turned the robot twice, about a full turn each
    assert!(r.pose.yaw > 2.0 * std::f64::consts::TAU - 0.5, "turned {}", r.pose.yaw);
    let last = outs.last().unwrap();
    match &last.outcome {
        Some(Outcome::Aborted(r @ AbortReason::PlanFailed { .. })) => {
            let t = r.to_string();
            assert!(t.starts_with("Failed to find a valid plan. Even after executing recovery behaviors."), "{t}")
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(last.cmd, Some(Twist2::ZERO));
    assert_eq!(r.exec.recoveries_run, 4);
}

#[test]
fn controller_failure_replans_then_clears_then_aborts() {
    let mut r = Rig::new(MoveBaseConfig { recovery_behavior_enabled: false, ..Default::default() });
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    let o = r.tick();
    assert_eq!(o.cmd, Some(Twist2::new(0.3, 0.0, 0.0)));
    *r.mode.lock().unwrap() = Mode::Fail;
    let o = r.tick();
    assert_eq!(o.cmd, Some(Twist2::ZERO), "stops at once");
    assert_eq!(o.state, NavState::Planning, "replans within patience");
    let outs = r.run(30.0);
    assert_eq!(
        outs.iter().filter(|o| o.cmd == Some(Twist2::ZERO)).count(),
        1,
        "one zero at the end only: {}",
        outs.len()
    );
    match &outs.last().unwrap().outcome {
        Some(Outcome::Aborted(r @ AbortReason::ControlFailed { .. })) => {
            let t = r.to_string();
            assert!(t.contains("Failed to find a valid control"), "{t}");
            assert!(t.contains("scripted"), "the typed reason is kept: {t}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn oscillation_and_in_place_rotation() {
    let cfg = MoveBaseConfig { oscillation_timeout: 2.0, recovery_behavior_enabled: false, ..Default::default() };
    let mut r = Rig::new(cfg.clone());
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    // the robot is told to drive but never moves: oscillation after 2 s
    let outs = r.run(5.0);
    match &outs.last().unwrap().outcome {
        Some(Outcome::Aborted(r @ AbortReason::Oscillating { .. })) => {
            assert!(r.to_string().starts_with("Robot is oscillating"), "{r}")
        }
        other => panic!("{other:?}"),
    }
    // turning in place is progress: no oscillation while the heading keeps changing
    let mut r = Rig::new(cfg);
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    for _ in 0..200 {
        r.pose.yaw += 0.05;
        let o = r.tick();
        assert!(o.outcome.is_none(), "{:?}", o.outcome);
    }
}

#[test]
fn preempt_during_recovery_and_cancel_send_zero() {
    let mut r = Rig::new(MoveBaseConfig { planner_patience: 0.5, ..Default::default() });
    *r.fail.lock().unwrap() = Some(no_path());
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    // run until the rotate recovery is turning
    let mut turning = false;
    for _ in 0..200 {
        let o = r.tick();
        if o.state == NavState::Clearing && o.cmd.is_some_and(|c| c.wz > 0.0) {
            turning = true;
            break;
        }
    }
    assert!(turning);
    *r.fail.lock().unwrap() = None;
    let pre = r.exec.set_goal(Pose2::new(1.0, 1.0, 0.0), Some(0.3), r.now).expect("the running goal is preempted");
    assert_eq!(pre.outcome, Some(Outcome::Preempted));
    assert_eq!(pre.cmd, Some(Twist2::ZERO));
    assert_eq!(r.exec.state(), NavState::Planning);
    let o = r.tick();
    assert_eq!(o.state, NavState::Controlling);
    let c = r.exec.cancel().unwrap();
    assert_eq!((c.outcome, c.cmd), (Some(Outcome::Preempted), Some(Twist2::ZERO)));
    assert!(r.exec.cancel().is_none());
    assert_eq!(r.tick().cmd, None, "idle: nothing sent");
}

#[test]
fn goal_reached_stale_pose_and_bad_goals() {
    let mut r = Rig::new(MoveBaseConfig::default());
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    assert!(r.tick().cmd.is_some_and(|c| c.vx > 0.0));
    // the pose goes stale: stop, say why, and keep sending zero (as move_base does)
    r.stamp_lag = 1.0;
    let o = r.tick();
    assert_eq!(o.cmd, Some(Twist2::ZERO));
    assert!(o.status.contains("pose"), "{}", o.status);
    assert_eq!(r.tick().cmd, Some(Twist2::ZERO), "the zero is sent again every cycle");
    r.stamp_lag = 0.0;
    assert!(r.tick().cmd.is_some_and(|c| c.vx > 0.0), "resumes on fresh data");
    *r.mode.lock().unwrap() = Mode::Reach;
    let o = r.tick();
    assert_eq!((o.outcome, o.cmd), (Some(Outcome::Succeeded), Some(Twist2::ZERO)));
    // a goal in a wall of the map aborts at once, robot still
    let mut data = vec![0i8; 10000];
    for y in 75..85 {
        for x in 75..85 {
            data[y * 100 + x] = 100;
        }
    }
    let walled =
        OccupancyGrid { info: MapInfo { width: 100, height: 100, resolution: 0.05, origin: Pose2::default() }, data };
    r.global.set_map(&walled).unwrap();
    r.global.update_map(Pose2::new(2.5, 2.5, 0.0), r.now).unwrap();
    *r.fail.lock().unwrap() =
        Some(PlanError::GoalInLethal { x: 4.0, y: 4.0, cell_x: 80, cell_y: 80, cost: 254, tolerance: 0.0 });
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    let o = r.tick();
    match &o.outcome {
        Some(Outcome::Aborted(r @ AbortReason::GoalRejected(PlanError::GoalInLethal { .. }))) => {
            let t = r.to_string();
            assert!(t.starts_with("Aborting on goal: global planner: ") && t.contains("lethal"), "{t}")
        }
        other => panic!("{other:?}"),
    }
    // blocked only by what the sensors see (the map is free there): the usual patience instead
    r.global.set_map(&OccupancyGrid { info: walled.info, data: vec![0; 10000] }).unwrap();
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    assert!(r.tick().outcome.is_none());
    r.exec.cancel();
    // non-finite goals are refused
    let o = r.exec.set_goal(Pose2::new(f64::NAN, 0.0, 0.0), None, r.now).unwrap();
    assert!(matches!(o.outcome, Some(Outcome::Aborted(AbortReason::InvalidGoal { .. }))));
    // stale for longer than controller_patience aborts
    *r.fail.lock().unwrap() = None;
    *r.mode.lock().unwrap() = Mode::Drive;
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), None, r.now);
    r.stamp_lag = 5.0;
    let outs = r.run(20.0);
    let stale = |o: &Option<Outcome>| match o {
        Some(Outcome::Aborted(r @ AbortReason::StaleInputs { .. })) => r.to_string().contains("old"),
        _ => false,
    };
    assert!(stale(&outs.last().unwrap().outcome), "{:?}", outs.last().unwrap().outcome);
}

#[test]
fn recovery_and_move_base_parameters() {
    let yaml = ferrobase::params::parse_ros_yaml(
        "controller_frequency: 10\nplanner_patience: 3\nrecovery_behaviors:\n  - {name: reset, type: clear_costmap_recovery/ClearCostmapRecovery}\n  - {name: slow, type: move_slow_and_clear/MoveSlowAndClear}\nreset: {reset_distance: 1.5, layer_names: [obstacle_layer], affected_maps: local, invert_area_to_clear: true}\nslow: {limited_trans_speed: 0.1}\nbogus: 1\n",
    )
    .unwrap()
    .value;
    let (c, w) = MoveBaseConfig::from_params(&yaml).unwrap();
    assert_eq!((c.controller_frequency, c.planner_patience), (10.0, 3.0));
    assert_eq!(w.len(), 1);
    match &c.recovery_behaviors[..] {
        [Recovery::ClearCostmap { reset_distance, affected, invert, .. }, Recovery::MoveSlowAndClear { limited_trans_speed, .. }] =>
        {
            assert_eq!(
                (*reset_distance, *affected, *invert, *limited_trans_speed),
                (1.5, AffectedMaps::Local, true, 0.1)
            );
        }
        other => panic!("{other:?}"),
    }
    // ferrobase's escape: the recovery with its own namespace, the controller's bounds at the top
    let yaml = ferrobase::params::parse_ros_yaml(
        "escape_max_distance: 0.3\nescape_max_time: 6\nrecovery_behaviors:\n  - {name: out, type: ferrobase/EscapeRecovery}\n  - {name: spin, type: rotate_recovery/RotateRecovery}\nout: {max_distance: 0.4, speed: 0.03}\n",
    )
    .unwrap()
    .value;
    let (c, w) = MoveBaseConfig::from_params(&yaml).unwrap();
    assert!(w.is_empty(), "{w:?}");
    assert_eq!((c.escape_max_distance, c.escape_max_time), (0.3, 6.0));
    match &c.recovery_behaviors[..] {
        [Recovery::Escape { name, max_distance, max_time, speed }, Recovery::Rotate { .. }] => {
            assert_eq!((name.as_str(), *max_distance, *max_time, *speed), ("out", 0.4, 10.0, 0.03));
        }
        other => panic!("{other:?}"),
    }
    let bad =
        ferrobase::params::parse_ros_yaml("recovery_behaviors:\n  - {name: x, type: 'nope/Nope'}\n").unwrap().value;
    assert_eq!(MoveBaseConfig::from_params(&bad).unwrap_err().key, "recovery_behaviors[0].type");
}

#[test]
fn stale_sensor_data_stops_the_robot_and_says_why() {
    use ferrobase::costmap::config::{
        DataType, ObservationSourceConfig, ObstacleLayerConfig, PluginConfig, StaticLayerConfig,
    };
    use ferrobase::costmap::observation::Observation;
    let src = ObservationSourceConfig {
        data_type: DataType::LaserScan,
        expected_update_rate: 0.5,
        ..ObservationSourceConfig::new("scan")
    };
    let cfg = CostmapConfig {
        footprint: FootprintSpec::Radius(0.2),
        plugins: vec![
            PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()),
            PluginConfig::Obstacle(
                "obstacle_layer".into(),
                ObstacleLayerConfig { sources: vec![src.clone()], ..Default::default() },
            ),
        ],
        ..Default::default()
    };
    let mut r = Rig::new(MoveBaseConfig::default());
    let map = OccupancyGrid {
        info: MapInfo { width: 100, height: 100, resolution: 0.05, origin: Pose2::default() },
        data: vec![0; 10000],
    };
    r.local = LayeredCostmap::from_config(&cfg).unwrap();
    r.local.set_map(&map).unwrap();
    r.local.add_observation("scan", 0.0, Observation::from_cloud([2.5, 2.5, 0.3], &[[3.5, 2.5, 0.3]], &src)).unwrap();
    r.exec.set_goal(Pose2::new(4.0, 4.0, 0.0), Some(0.2), r.now);
    assert!(r.tick().cmd.is_some_and(|c| c.vx > 0.0));
    // no scan for 0.6 s: stop, say why, every cycle from the first stale one on
    let outs = r.run(0.6);
    let first = outs.iter().position(|o| o.cmd == Some(Twist2::ZERO)).expect("a zero");
    assert!(outs[first..].iter().all(|o| o.cmd == Some(Twist2::ZERO) && o.status.contains("sensor data")), "{outs:?}");
    assert!(outs.len() - first > 1, "{outs:?}");
    r.local.add_observation("scan", r.now, Observation::from_cloud([2.5, 2.5, 0.3], &[[3.5, 2.5, 0.3]], &src)).unwrap();
    assert!(r.tick().cmd.is_some_and(|c| c.vx > 0.0), "moves again with fresh data");
}

/// A new footprint (costmap_2d's footprint topic, dynamic_reconfigure) reaches the controller's
/// collision checks, and a controller that replaces the running one (new settings or a new
/// `base_local_planner`) gets the executive's footprint and drives the goal on.
#[test]
fn a_new_footprint_and_a_new_controller_reach_the_running_goal() {
    let mut r = Rig::new(MoveBaseConfig::default());
    r.exec.set_goal(Pose2::new(4.0, 2.5, 0.0), None, r.now);
    r.run(0.5);
    let first = Arc::new(Mutex::new(Vec::new()));
    r.exec.replace_controller(Box::new(Puppet { mode: r.mode.clone(), reached: false, footprints: first.clone() }));
    r.exec.set_footprint(Footprint::from_radius(0.5, 0.0).unwrap());
    let radii = first.lock().unwrap().clone();
    assert_eq!(radii.len(), 2, "{radii:?}");
    assert!((radii[0] - 0.2).abs() < 0.02 && (radii[1] - 0.5).abs() < 0.02, "{radii:?}");
    assert!((r.exec.footprint().inscribed_radius() - 0.5).abs() < 0.02);
    let second = Arc::new(Mutex::new(Vec::new()));
    r.exec.replace_controller(Box::new(Puppet { mode: r.mode.clone(), reached: false, footprints: second.clone() }));
    assert!((second.lock().unwrap()[0] - 0.5).abs() < 0.02);
    let out = r.tick();
    assert!(out.outcome.is_none() && out.cmd.is_some_and(|c| c.vx > 0.0), "{}", out.status);
}
