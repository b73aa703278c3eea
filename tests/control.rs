//! Local controllers driving a simulated point robot (exact integration of the commanded twist)
//! on small costmaps: corridor, L-turn, pure strafe, pure rotation, stopping at the goal, wheel
//! limits, and a corridor blocked after planning.

use ferrobase::control::*;
use ferrobase::costmap::config::{CostmapConfig, FootprintSpec};
use ferrobase::costmap::cost::*;
use ferrobase::costmap::{Costmap, LayeredCostmap};
use ferrobase::geometry::{integrate_twist, normalize_angle, Footprint, Pose2, Twist2};
use ferrobase::kinematics::{Kinematics, Omni, WheelLimits};
use ferrobase::map::{MapInfo, OccupancyGrid};
use ferrobase::planning::{CancelToken, GlobalPlanner, PlannerConfig, PotentialPlanner};
use std::sync::Arc;

/// Rows of text (top first; `#` wall) at 0.05 m, inflated for robot_radius 0.2.
fn costmap(rows: &[String]) -> LayeredCostmap {
    let h = rows.len() as u32;
    let w = rows[0].len() as u32;
    let mut data = vec![0i8; (w * h) as usize];
    for (j, r) in rows.iter().enumerate() {
        for (i, ch) in r.bytes().enumerate() {
            data[(h as usize - 1 - j) * w as usize + i] = if ch == b'#' { 100 } else { 0 };
        }
    }
    let map = OccupancyGrid { info: MapInfo { width: w, height: h, resolution: 0.05, origin: Pose2::default() }, data };
    let cfg = CostmapConfig { footprint: FootprintSpec::Radius(0.2), ..Default::default() };
    let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
    lc.set_map(&map).unwrap();
    lc.update_map(Pose2::default(), 0.0).unwrap();
    lc
}

/// A room `w × h` cells with walls; `extra` adds wall rectangles (x0, y0, x1, y1 in cells).
fn room(w: usize, h: usize, extra: &[(usize, usize, usize, usize)]) -> Vec<String> {
    let mut g = vec![vec![b'.'; w]; h];
    for (y, row) in g.iter_mut().enumerate() {
        for (x, c) in row.iter_mut().enumerate() {
            if x == 0 || y == 0 || x == w - 1 || y == h - 1 {
                *c = b'#';
            }
        }
    }
    for &(x0, y0, x1, y1) in extra {
        for y in y0..=y1 {
            g[h - 1 - y][x0..=x1].fill(b'#');
        }
    }
    g.into_iter().map(|r| String::from_utf8(r).unwrap()).collect()
}

fn base() -> (Arc<dyn Kinematics>, WheelLimits) {
    (
        Arc::new(Omni::three_wheel(30f64.to_radians(), 0.2, 0.05).unwrap()),
        WheelLimits { max_speed: 0.8, max_accel: f64::INFINITY },
    )
}

fn dwa() -> Dwa {
    let (k, l) = base();
    let mut cfg = DwaConfig::default();
    cfg.base.max_vel_y = 0.4;
    cfg.base.min_vel_y = -0.4;
    cfg.base.xy_goal_tolerance = 0.1;
    cfg.base.yaw_goal_tolerance = 0.1;
    cfg.vx_samples = 8;
    cfg.vy_samples = 8;
    cfg.vth_samples = 12;
    Dwa::new(cfg, k, l, Footprint::from_radius(0.2, 0.01).unwrap())
}

struct Run {
    poses: Vec<Pose2>,
    commands: Vec<Twist2>,
    reached: bool,
}

/// Plans with the global planner, then drives at 20 Hz for at most `seconds`.
fn drive(ctrl: &mut dyn Controller, c: &Costmap, start: Pose2, goal: Pose2, seconds: f64) -> Run {
    let plan =
        PotentialPlanner::new(PlannerConfig::global_planner()).plan(c, start, goal, None, &CancelToken::new()).unwrap();
    ctrl.set_plan(&plan.poses).unwrap();
    let (k, limits) = base();
    let mut state = RobotState { pose: start, twist: Twist2::ZERO };
    let mut run = Run { poses: vec![start], commands: Vec::new(), reached: false };
    for _ in 0..(seconds * 20.0) as usize {
        let cmd = ctrl.compute(&state, c).unwrap_or_else(|e| panic!("at {:?}: {e}", state.pose));
        assert!(limits.admits(&*k, cmd), "command {cmd:?} exceeds a wheel limit");
        if ctrl.goal_reached() {
            assert_eq!(cmd, Twist2::ZERO);
            run.reached = true;
            break;
        }
        state.pose = integrate_twist(state.pose, cmd, 0.05);
        state.twist = cmd;
        let (x, y) = c.world_to_map(state.pose.x, state.pose.y).expect("left the costmap");
        assert!(c.cost(x, y).unwrap() < INSCRIBED_INFLATED_OBSTACLE, "footprint collision at {:?}", state.pose);
        run.poses.push(state.pose);
        run.commands.push(cmd);
    }
    run
}

fn assert_at_goal(run: &Run, goal: Pose2, xy: f64, yaw: f64) {
    assert!(run.reached, "goal not reached; last pose {:?}", run.poses.last());
    let p = run.poses.last().unwrap();
    assert!((p.x - goal.x).hypot(p.y - goal.y) <= xy, "stopped at {p:?}");
    assert!(normalize_angle(p.yaw - goal.yaw).abs() <= yaw, "heading {}", p.yaw);
    // no oscillation at the goal: over the last two seconds each axis reverses at most once
    let tail = &run.commands[run.commands.len().saturating_sub(40)..];
    for (axis, get) in [("vx", (|t: &Twist2| t.vx) as fn(&Twist2) -> f64), ("vy", |t| t.vy), ("wz", |t| t.wz)] {
        let signs: Vec<f64> = tail.iter().map(get).filter(|v| v.abs() > 0.02).collect();
        let flips = signs.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
        assert!(flips <= 1, "{axis} reversed {flips} times while arriving");
    }
}

#[test]
fn dwa_straight_corridor() {
    let lc = costmap(&room(140, 40, &[]));
    let (s, g) = (Pose2::new(0.6, 1.0, 0.0), Pose2::new(6.2, 1.0, 0.0));
    let run = drive(&mut dwa(), lc.master(), s, g, 40.0);
    assert_at_goal(&run, g, 0.1, 0.1);
    assert!(run.poses.iter().all(|p| (p.y - 1.0).abs() < 0.25), "wandered off the corridor line");
}

#[test]
fn dwa_l_turn() {
    // A wall from the bottom forces: east along y = 1, then north past the wall's end.
    let lc = costmap(&room(120, 120, &[(40, 0, 119, 70)]));
    let (s, g) = (Pose2::new(0.7, 0.7, 0.0), Pose2::new(4.5, 4.5, std::f64::consts::FRAC_PI_2));
    let run = drive(&mut dwa(), lc.master(), s, g, 60.0);
    assert_at_goal(&run, g, 0.1, 0.1);
}

#[test]
fn dwa_pure_strafe_and_pure_rotation() {
    let lc = costmap(&room(100, 100, &[]));
    // 1 m to the left, same heading: an omni base gets there sideways
    let (s, g) = (Pose2::new(2.5, 1.5, 0.0), Pose2::new(2.5, 2.5, 0.0));
    let run = drive(&mut dwa(), lc.master(), s, g, 40.0);
    assert_at_goal(&run, g, 0.1, 0.1);
    assert!(run.commands.iter().any(|c| c.vy > 0.1), "never strafed");
    // rotation in place: position stays, heading turns, no oscillation
    let (s, g) = (Pose2::new(2.5, 2.5, 0.0), Pose2::new(2.5, 2.5, 2.0));
    let run = drive(&mut dwa(), lc.master(), s, g, 20.0);
    assert_at_goal(&run, g, 0.05, 0.1);
    let flips = run.commands.windows(2).filter(|w| w[0].wz * w[1].wz < 0.0).count();
    assert_eq!(flips, 0, "rotation oscillated");
}

#[test]
fn blocked_corridor_is_a_typed_error() {
    let rows = room(140, 40, &[]);
    let lc = costmap(&rows);
    let (s, g) = (Pose2::new(0.6, 1.0, 0.0), Pose2::new(6.2, 1.0, 0.0));
    let plan = PotentialPlanner::new(PlannerConfig::global_planner())
        .plan(lc.master(), s, g, None, &CancelToken::new())
        .unwrap();
    let mut d = dwa();
    d.set_plan(&plan.poses).unwrap();
    // the corridor closes after planning
    let blocked = costmap(&room(140, 40, &[(60, 0, 62, 39)]));
    let state = RobotState { pose: s, twist: Twist2::ZERO };
    match d.compute(&state, blocked.master()) {
        Err(ControlError::PlanBlocked { cost, .. }) => assert!(cost >= INSCRIBED_INFLATED_OBSTACLE),
        other => panic!("{other:?}"),
    }
    let mut m = mpc();
    m.set_plan(&plan.poses).unwrap();
    assert!(matches!(m.compute(&state, blocked.master()), Err(ControlError::PlanBlocked { .. })));
    // bad input: NaN state, no plan, off the costmap
    let nan = RobotState { pose: Pose2::new(f64::NAN, 0.0, 0.0), twist: Twist2::ZERO };
    assert!(matches!(d.compute(&nan, lc.master()), Err(ControlError::NotFinite(_))));
    assert!(matches!(dwa().compute(&state, lc.master()), Err(ControlError::NoPlan)));
    let far = RobotState { pose: Pose2::new(50.0, 0.0, 0.0), twist: Twist2::ZERO };
    assert!(matches!(d.compute(&far, lc.master()), Err(ControlError::OffCostmap { .. })));
}

fn mpc() -> Mpc {
    let (k, _) = base();
    let limits = WheelLimits { max_speed: 0.8, max_accel: 2.0 };
    let mut cfg = MpcConfig::default();
    cfg.base.max_vel_y = 0.4;
    cfg.base.min_vel_y = -0.4;
    cfg.base.xy_goal_tolerance = 0.1;
    cfg.base.yaw_goal_tolerance = 0.1;
    let mut m = Mpc::new(cfg, k, limits, Footprint::from_radius(0.2, 0.01).unwrap());
    // A generous solver budget keeps the tests independent of how busy the machine is (the
    // budget's fallback is tested on its own below).
    m.time_budget = 1.0;
    m
}

#[test]
fn mpc_falls_back_to_a_safe_stop_when_the_solver_cannot_finish() {
    let lc = costmap(&room(140, 40, &[]));
    let (s, g) = (Pose2::new(0.6, 1.0, 0.0), Pose2::new(6.2, 1.0, 0.0));
    let plan = PotentialPlanner::new(PlannerConfig::global_planner())
        .plan(lc.master(), s, g, None, &CancelToken::new())
        .unwrap();
    let mut m = mpc();
    m.time_budget = 0.0; // no time at all: the solver cannot report a solution
    m.set_plan(&plan.poses).unwrap();
    let moving = RobotState { pose: s, twist: Twist2::new(0.4, 0.0, 0.0) };
    let cmd = m.compute(&moving, lc.master()).unwrap();
    assert!(m.last_fallback.is_some());
    assert!(cmd.vx < 0.4 && cmd.vx >= 0.0, "decelerates: {cmd:?}");
    let (k, _) = base();
    let (w0, w1) = (k.inverse(moving.twist), k.inverse(cmd));
    assert!(w0.iter().zip(&w1).all(|(a, b)| (a - b).abs() <= 2.0 * 0.05 + 1e-9), "within the wheel deceleration");
}

#[test]
fn mpc_corridor_l_turn_strafe_rotation() {
    let lc = costmap(&room(140, 40, &[]));
    let (s, g) = (Pose2::new(0.6, 1.0, 0.0), Pose2::new(6.2, 1.0, 0.0));
    let run = drive(&mut mpc(), lc.master(), s, g, 40.0);
    assert_at_goal(&run, g, 0.1, 0.1);

    let lc = costmap(&room(120, 120, &[(40, 0, 119, 70)]));
    let (s, g) = (Pose2::new(0.7, 0.7, 0.0), Pose2::new(4.5, 4.5, std::f64::consts::FRAC_PI_2));
    let run = drive(&mut mpc(), lc.master(), s, g, 60.0);
    assert_at_goal(&run, g, 0.1, 0.1);

    let lc = costmap(&room(100, 100, &[]));
    let (s, g) = (Pose2::new(2.5, 1.5, 0.0), Pose2::new(2.5, 2.5, 0.0));
    let run = drive(&mut mpc(), lc.master(), s, g, 40.0);
    assert_at_goal(&run, g, 0.1, 0.1);
    assert!(run.commands.iter().any(|c| c.vy > 0.1), "never strafed");

    let (s, g) = (Pose2::new(2.5, 2.5, 0.0), Pose2::new(2.5, 2.5, 2.0));
    let run = drive(&mut mpc(), lc.master(), s, g, 20.0);
    assert_at_goal(&run, g, 0.05, 0.1);
}

#[test]
fn mpc_commands_respect_wheel_speed_and_acceleration() {
    let lc = costmap(&room(120, 120, &[(40, 0, 119, 70)]));
    let (k, _) = base();
    let mut m = mpc();
    let plan = PotentialPlanner::new(PlannerConfig::global_planner())
        .plan(lc.master(), Pose2::new(0.7, 0.7, 0.0), Pose2::new(4.5, 4.5, 1.0), None, &CancelToken::new())
        .unwrap();
    m.set_plan(&plan.poses).unwrap();
    let mut state = RobotState { pose: Pose2::new(0.7, 0.7, 0.0), twist: Twist2::ZERO };
    for _ in 0..200 {
        let cmd = m.compute(&state, lc.master()).unwrap();
        let (w0, w1) = (k.inverse(state.twist), k.inverse(cmd));
        for (a, b) in w0.iter().zip(&w1) {
            assert!(b.abs() <= 0.8 + 1e-9, "wheel speed {b}");
            assert!((b - a).abs() <= 2.0 * 0.05 + 1e-9, "wheel acceleration {} m/s²", (b - a) / 0.05);
        }
        state.pose = integrate_twist(state.pose, cmd, 0.05);
        state.twist = cmd;
    }
}

#[test]
fn controller_parameters_from_move_base_yaml() {
    let yaml = |t: &str| ferrobase::params::parse_ros_yaml(t).unwrap().value;
    let (c, w) = DwaConfig::from_params(&yaml(
        "DWAPlannerROS:\n  max_vel_x: 0.4\n  max_vel_y: 0.3\n  min_vel_y: -0.3\n  vy_samples: 6\n  sim_time: 2.0\n  acc_lim_theta: 2.0\n  latch_xy_goal_tolerance: true\n  bogus: 3\n",
    ))
    .unwrap();
    assert_eq!((c.base.max_vel_x, c.base.max_vel_y, c.vy_samples, c.sim_time), (0.4, 0.3, 6, 2.0));
    assert!(c.base.latch_xy_goal_tolerance);
    assert_eq!(w.len(), 1, "{w:?}");
    // TrajectoryPlannerROS: holonomic_robot with y_vels, its own names
    let (t, w) = DwaConfig::from_params(&yaml(
        "TrajectoryPlannerROS:\n  holonomic_robot: true\n  y_vels: [-0.3, -0.1, 0.1, 0.3]\n  acc_lim_th: 3.0\n  min_in_place_vel_theta: 0.5\n  vtheta_samples: 15\n  meter_scoring: true\n",
    ))
    .unwrap();
    assert_eq!((t.base.max_vel_y, t.base.min_vel_y, t.vy_samples), (0.3, -0.3, 5));
    assert_eq!((t.base.acc_lim_theta, t.base.min_vel_theta, t.vth_samples), (3.0, 0.5, 15));
    assert!(w.is_empty(), "{w:?}");
    let (nh, _) = DwaConfig::from_params(&yaml("TrajectoryPlannerROS:\n  holonomic_robot: false\n")).unwrap();
    assert_eq!((nh.base.max_vel_y, nh.vy_samples), (0.0, 1));
    // wrong types and impossible limits name the key
    assert_eq!(
        DwaConfig::from_params(&yaml("DWAPlannerROS:\n  max_vel_x: fast\n")).unwrap_err().key,
        "DWAPlannerROS/max_vel_x"
    );
    assert_eq!(
        DwaConfig::from_params(&yaml("DWAPlannerROS:\n  vx_samples: 0\n")).unwrap_err().key,
        "DWAPlannerROS/vx_samples"
    );
    assert_eq!(
        DwaConfig::from_params(&yaml("DWAPlannerROS:\n  max_vel_x: 0.1\n  min_vel_x: 0.3\n")).unwrap_err().key,
        "DWAPlannerROS/max_vel_x"
    );
    let (m, _) =
        MpcConfig::from_params(&yaml("MpcController:\n  horizon: 12\n  dt: 0.05\n  max_vel_theta: 1.5\n")).unwrap();
    assert_eq!((m.horizon, m.dt, m.base.max_vel_theta), (12, 0.05, 1.5));
    assert_eq!(MpcConfig::from_params(&yaml("MpcController:\n  dt: 0\n")).unwrap_err().key, "MpcController/dt");
}

/// Issue 28: a robot that starts with its centre in the inscribed zone beside a wall (every
/// ordinary trajectory "collides") escapes slowly, each cycle lowering the escape cost and saying
/// so through `Controller::escape`, then drives to the goal as usual. Both controllers.
#[test]
fn dwa_and_mpc_escape_from_the_inscribed_zone_then_reach_the_goal() {
    let lc = costmap(&room(140, 40, &[]));
    let c = lc.master();
    let fp = lc.footprint().clone();
    let (start, goal) = (Pose2::new(1.0, 0.22, 0.0), Pose2::new(6.2, 1.0, 0.0));
    let (x, y) = c.world_to_map(start.x, start.y).unwrap();
    assert!(c.cost(x, y).unwrap() >= INSCRIBED_INFLATED_OBSTACLE);
    let controllers: [(&str, Box<dyn Controller>); 2] = [("dwa", Box::new(dwa())), ("mpc", Box::new(mpc()))];
    for (name, mut ctrl) in controllers {
        let plan = PotentialPlanner::new(PlannerConfig::global_planner())
            .plan(c, start, goal, None, &CancelToken::new())
            .unwrap();
        ctrl.set_plan(&plan.poses).unwrap();
        let mut state = RobotState { pose: start, twist: Twist2::ZERO };
        let mut last = f64::INFINITY;
        let mut cycles = 0;
        while trapped(c, &fp, state.pose, &mut Vec::new()) {
            let cmd = ctrl.compute(&state, c).unwrap_or_else(|e| panic!("{name} at {:?}: {e}", state.pose));
            let step = ctrl.escape().unwrap_or_else(|| panic!("{name}: trapped but not escaping")).clone();
            assert!(step.cost_before <= last + 1e-9, "{name}: escape cost rose to {}", step.cost_before);
            assert!(step.cost_after < step.cost_before, "{name}: {step:?}");
            assert!(cmd.speed() <= ESCAPE_SPEED + 1e-9, "{name}: {cmd:?} is not slow");
            last = step.cost_before;
            state.pose = integrate_twist(state.pose, cmd, 0.05);
            state.twist = cmd;
            cycles += 1;
            assert!(cycles < 100, "{name}: still trapped at {:?} after 5 s", state.pose);
        }
        assert!(cycles > 0 && state.pose.y > start.y, "{name}: moved away from the wall");
        let run = drive(&mut *ctrl, c, state.pose, goal, 40.0);
        assert!(ctrl.escape().is_none(), "{name}");
        assert_at_goal(&run, goal, 0.15, 0.15);
    }
}
