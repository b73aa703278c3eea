//! MPC tracking on clarabel: a QP over `horizon` body twists with the kinematics linearised about
//! the previous cycle's predicted headings (the warm start), tracking the plan at the reference
//! speed, with wheel-speed and wheel-acceleration limits, body limits and the translational speed
//! (a second-order cone) as hard constraints, a smoothness cost, and a costmap obstacle penalty
//! (a linear push down the cost gradient at each predicted position). If the solver fails, runs
//! out of its time budget, or the predicted motion would collide, the command is a safe stop:
//! the fastest deceleration the wheel limits allow.

use super::dwa::footprint_cost;
use super::escape::{escape_command, trapped, EscapeStep};
use super::plan::LocalPlan;
use super::{ControlError, Controller, GoalChecker, GoalStatus, MpcConfig, RobotState, VelocitySmoother};
use crate::costmap::Costmap;
use crate::geometry::{integrate_twist, normalize_angle, Footprint, Pose2, Twist2};
use crate::kinematics::{Kinematics, WheelLimits};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use std::sync::Arc;

/// The constrained MPC controller.
pub struct Mpc {
    cfg: MpcConfig,
    kin: Arc<dyn Kinematics>,
    limits: WheelLimits,
    footprint: Footprint,
    plan: LocalPlan,
    checker: GoalChecker,
    /// Last solution (twists), shifted one step each cycle to linearise the next.
    warm: Vec<Twist2>,
    reached: bool,
    cells: Vec<(u32, u32)>,
    smoother: VelocitySmoother,
    /// Solver time budget per cycle, seconds (default: 0.02).
    pub time_budget: f64,
    /// Why the last cycle fell back to a safe stop, if it did.
    pub last_fallback: Option<String>,
    escape: Option<EscapeStep>,
}

/// Reference poses along the plan from the pose nearest the robot, `step` metres apart (the
/// plan's end repeats once it is reached).
fn references(plan: &[Pose2], robot: Pose2, step: f64, n: usize) -> Vec<Pose2> {
    let start = plan
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1.x - robot.x).hypot(a.1.y - robot.y).total_cmp(&(b.1.x - robot.x).hypot(b.1.y - robot.y)))
        .map(|(i, _)| i)
        .unwrap_or(0);
    let rest = &plan[start..];
    let mut out = Vec::with_capacity(n);
    let (mut i, mut along) = (0usize, 0.0f64);
    for k in 1..=n {
        let target = step * k as f64;
        while i + 1 < rest.len() {
            let seg = (rest[i + 1].x - rest[i].x).hypot(rest[i + 1].y - rest[i].y);
            if along + seg >= target {
                break;
            }
            along += seg;
            i += 1;
        }
        if i + 1 >= rest.len() {
            out.push(rest[rest.len() - 1]);
            continue;
        }
        let (a, b) = (rest[i], rest[i + 1]);
        let seg = (b.x - a.x).hypot(b.y - a.y).max(1e-12);
        let t = ((target - along) / seg).clamp(0.0, 1.0);
        out.push(Pose2::new(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, if t > 0.5 { b.yaw } else { a.yaw }));
    }
    out
}

/// Constraint rows `A z + s = b` as triplets.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn push(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let row = self.b.len();
        for &(j, v) in entries {
            self.i.push(row);
            self.j.push(j);
            self.v.push(v);
        }
        self.b.push(rhs);
    }
}

impl Mpc {
    /// A controller for a base with these kinematics, wheel limits and footprint.
    pub fn new(cfg: MpcConfig, kin: Arc<dyn Kinematics>, limits: WheelLimits, footprint: Footprint) -> Self {
        let (smoother, checker) = (cfg.base.smoother(), cfg.base.goal_checker());
        Self {
            cfg,
            kin,
            limits,
            footprint,
            plan: LocalPlan::default(),
            checker,
            warm: Vec::new(),
            reached: false,
            cells: Vec::new(),
            smoother,
            time_budget: 0.02,
            last_fallback: None,
            escape: None,
        }
    }

    /// The settings.
    pub fn config(&self) -> &MpcConfig {
        &self.cfg
    }

    /// The shared last stage: the velocity smoother at the controller rate, then the wheel limits.
    fn smooth(&mut self, state: &RobotState, t: Twist2) -> Twist2 {
        let dt = 1.0 / self.cfg.base.controller_frequency;
        self.smoother.set_current(state.twist);
        let smooth = self.smoother.smooth(t);
        self.limits.apply(&*self.kin, smooth, state.twist, dt).twist
    }

    fn safe_stop(&mut self, current: Twist2, why: String) -> Twist2 {
        self.last_fallback = Some(why);
        self.warm.clear();
        let dt = 1.0 / self.cfg.base.controller_frequency;
        self.limits.apply(&*self.kin, Twist2::ZERO, current, dt).twist
    }

    /// Builds and solves the QP; the predicted twists on success.
    fn solve(&self, state: &RobotState, refs: &[Pose2], costmap: &Costmap) -> Result<Vec<Twist2>, String> {
        let n = refs.len();
        let nv = 3 * n;
        let dt = self.cfg.dt;
        let b = &self.cfg.base;
        let p0 = state.pose;
        // Nominal headings and positions from the warm start.
        let mut th = Vec::with_capacity(n);
        let mut nominal = Vec::with_capacity(n);
        let mut q = p0;
        for (k, r) in refs.iter().enumerate() {
            th.push(q.yaw);
            let u = self.warm.get(k).copied().unwrap_or(Twist2::ZERO);
            q = integrate_twist(q, u, dt);
            nominal.push(if self.warm.is_empty() { *r } else { q });
        }
        let mut h = vec![0.0f64; nv * nv];
        let mut f = vec![0.0f64; nv];
        let (wp, wh, wv, ws, wo) = (
            self.cfg.weight_position,
            self.cfg.weight_heading,
            self.cfg.weight_velocity,
            self.cfg.weight_smoothness,
            self.cfg.weight_obstacle,
        );
        // Row vectors of p_k (x and y) and θ_k in terms of z.
        let mut ax = vec![0.0; nv];
        let mut ay = vec![0.0; nv];
        let mut at = vec![0.0; nv];
        let res = costmap.resolution();
        let cost_at = |x: f64, y: f64| -> f64 {
            costmap.world_to_map(x, y).and_then(|(a, b)| costmap.cost(a, b)).map_or(252.0, |c| (c.min(252)) as f64)
        };
        for k in 0..n {
            let (s, c) = th[k].sin_cos();
            ax[3 * k] = dt * c;
            ax[3 * k + 1] = -dt * s;
            ay[3 * k] = dt * s;
            ay[3 * k + 1] = dt * c;
            at[3 * k + 2] = dt;
            let r = refs[k];
            let rth = p0.yaw + normalize_angle(r.yaw - p0.yaw);
            // Obstacle gradient at the nominal position (cost units per metre, scaled to 0..1).
            let np = nominal[k];
            let gx = (cost_at(np.x + res, np.y) - cost_at(np.x - res, np.y)) / (2.0 * res * 252.0);
            let gy = (cost_at(np.x, np.y + res) - cost_at(np.x, np.y - res)) / (2.0 * res * 252.0);
            for i in 0..=(3 * k + 2) {
                if ax[i] == 0.0 && ay[i] == 0.0 && at[i] == 0.0 {
                    continue;
                }
                for j in 0..=(3 * k + 2) {
                    h[i * nv + j] += 2.0 * (wp * (ax[i] * ax[j] + ay[i] * ay[j]) + wh * at[i] * at[j]);
                }
                f[i] += 2.0 * (wp * (ax[i] * (p0.x - r.x) + ay[i] * (p0.y - r.y)) + wh * at[i] * (p0.yaw - rth));
                f[i] += wo * (gx * ax[i] + gy * ay[i]);
            }
        }
        for k in 0..n {
            for c in 0..3 {
                let i = 3 * k + c;
                h[i * nv + i] += 2.0 * wv + 2.0 * ws;
                if k > 0 {
                    h[(i - 3) * nv + (i - 3)] += 2.0 * ws;
                    h[i * nv + (i - 3)] -= 2.0 * ws;
                    h[(i - 3) * nv + i] -= 2.0 * ws;
                }
            }
        }
        let prev = [state.twist.vx, state.twist.vy, state.twist.wz];
        for c in 0..3 {
            f[c] -= 2.0 * ws * prev[c];
        }
        // P: upper triangle, column by column.
        let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
        for j in 0..nv {
            for i in 0..=j {
                let v = 0.5 * (h[i * nv + j] + h[j * nv + i]);
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        let pm = CscMatrix::new(nv, nv, colptr, rowval, nzval);

        // Constraints: body box, wheel speeds, wheel accelerations (non-negative cone), then the
        // translational speed per step (second-order cones).
        let m = self.kin.matrix();
        let mut rows = Rows::default();
        let holo = self.kin.holonomic();
        let (vy_hi, vy_lo) = if holo { (b.max_vel_y, b.min_vel_y) } else { (0.0, 0.0) };
        let amax = self.limits.max_accel * (1.0 / b.controller_frequency).max(dt);
        for k in 0..n {
            let (x, y, w) = (3 * k, 3 * k + 1, 3 * k + 2);
            rows.push(&[(x, 1.0)], b.max_vel_x);
            rows.push(&[(x, -1.0)], -b.min_vel_x);
            rows.push(&[(y, 1.0)], vy_hi);
            rows.push(&[(y, -1.0)], -vy_lo);
            rows.push(&[(w, 1.0)], b.max_vel_theta);
            rows.push(&[(w, -1.0)], b.max_vel_theta);
            for r in m {
                let e = [(x, r[0]), (y, r[1]), (w, r[2])];
                let neg = e.map(|(j, v)| (j, -v));
                rows.push(&e, self.limits.max_speed);
                rows.push(&neg, self.limits.max_speed);
                if amax.is_finite() {
                    if k == 0 {
                        let base = r[0] * prev[0] + r[1] * prev[1] + r[2] * prev[2];
                        rows.push(&e, amax + base);
                        rows.push(&neg, amax - base);
                    } else {
                        let d = [(x, r[0]), (y, r[1]), (w, r[2]), (x - 3, -r[0]), (y - 3, -r[1]), (w - 3, -r[2])];
                        let dn = d.map(|(j, v)| (j, -v));
                        rows.push(&d, amax);
                        rows.push(&dn, amax);
                    }
                }
            }
        }
        let nonneg = rows.b.len();
        for k in 0..n {
            // s = (max_trans, vx, vy) in the second-order cone.
            rows.push(&[], b.max_vel_trans);
            rows.push(&[(3 * k, -1.0)], 0.0);
            rows.push(&[(3 * k + 1, -1.0)], 0.0);
        }
        let nrows = rows.b.len();
        let am = CscMatrix::new_from_triplets(nrows, nv, rows.i, rows.j, rows.v);
        let mut cones = vec![SupportedConeT::NonnegativeConeT(nonneg)];
        cones.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(3)));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(60)
            .time_limit(self.time_budget)
            .build()
            .map_err(|e| format!("solver settings: {e:?}"))?;
        let mut solver =
            DefaultSolver::new(&pm, &f, &am, &rows.b, &cones, settings).map_err(|e| format!("solver setup: {e}"))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            other => return Err(format!("solver status {other:?}")),
        }
        let x = &solver.solution.x;
        Ok((0..n).map(|k| Twist2::new(x[3 * k], x[3 * k + 1], x[3 * k + 2])).collect())
    }
}

impl Controller for Mpc {
    fn set_footprint(&mut self, footprint: Footprint) {
        self.footprint = footprint;
    }

    fn set_plan(&mut self, plan: &[Pose2]) -> Result<(), ControlError> {
        self.plan.set(plan)?;
        self.checker.reset();
        self.reached = false;
        self.warm.clear();
        Ok(())
    }

    fn goal_reached(&self) -> bool {
        self.reached
    }

    fn set_tolerance(&mut self, xy: Option<f64>, yaw: Option<f64>) {
        self.checker.set_tolerances(xy, yaw, &self.cfg.base);
    }

    fn escape(&self) -> Option<&EscapeStep> {
        self.escape.as_ref()
    }

    fn compute(&mut self, state: &RobotState, costmap: &Costmap) -> Result<Twist2, ControlError> {
        let p = state.pose;
        let goal = self.plan.check_inputs(state, costmap)?;
        self.last_fallback = None;
        self.escape = None;
        let status = self.checker.check(p, goal);
        if status == GoalStatus::Reached {
            self.reached = true;
            self.warm.clear();
            return Ok(Twist2::ZERO);
        }
        self.plan.prune(p, self.cfg.base.prune_plan, self.cfg.base.max_off_plan_distance)?;
        if trapped(costmap, &self.footprint, p, &mut self.cells) {
            // Every prediction would start in collision: escape slowly instead (escape.rs).
            let (t, step) = escape_command(costmap, &self.footprint, p, &*self.kin, &self.limits, self.plan.poses())?;
            self.escape = Some(step);
            self.warm.clear();
            return Ok(self.smooth(state, t));
        }
        self.plan.update_maps(costmap, p)?;
        let n = self.cfg.horizon;
        let speed = self.cfg.reference_speed.unwrap_or(0.8 * self.cfg.base.max_vel_trans);
        let refs = if status == GoalStatus::Rotating {
            vec![goal; n]
        } else {
            // Slow down toward the goal: the reference advances no farther than the goal.
            references(self.plan.poses(), p, speed * self.cfg.dt, n)
        };
        let twists = match self.solve(state, &refs, costmap) {
            Ok(t) => t,
            Err(why) => return Ok(self.safe_stop(state.twist, why)),
        };
        // The first second of the prediction must be collision-free.
        let mut q = p;
        let check = ((1.0 / self.cfg.dt).ceil() as usize).min(twists.len());
        for (k, u) in twists.iter().take(check).enumerate() {
            q = integrate_twist(q, *u, self.cfg.dt);
            if footprint_cost(costmap, &self.footprint, q, &mut self.cells, 1).is_none() {
                return Ok(self.safe_stop(state.twist, format!("predicted collision at step {k}")));
            }
        }
        let cmd = self.smooth(state, twists[0]);
        self.warm = twists[1..].to_vec();
        self.warm.push(*twists.last().unwrap_or(&Twist2::ZERO));
        Ok(cmd)
    }
}
