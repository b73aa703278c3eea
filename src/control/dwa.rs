//! Holonomic DWA, parameter-compatible with dwa_local_planner: velocity samples in the dynamic
//! window (vx × vy × vθ), filtered through the wheel limits, simulated at constant velocity for
//! `sim_time`, scored by plan distance, goal distance, alignment of the point
//! `forward_point_distance` ahead, and obstacle cost under the footprint; pure rotations and
//! strafes are scored like any other sample (the forward point makes turning toward the path pay).
//! Inside the xy tolerance it stops and rotates to the goal heading (as DWA's latched
//! stop-rotate controller); a simulated trajectory that arrives at the goal ends there, so the
//! final approach is not penalised for the overshoot of a constant-velocity simulation. Sign flips of any axis are locked out until the robot has moved
//! `oscillation_reset_dist` or turned `oscillation_reset_angle`.

use super::escape::{escape_command, trapped, turn_allowed, EscapeStep};
use super::plan::{LocalPlan, UNREACHABLE};
use super::{ControlError, Controller, DwaConfig, GoalChecker, GoalStatus, RobotState, VelocitySmoother};
use crate::costmap::cost::{FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION};
use crate::costmap::{line_cells, Costmap};
use crate::geometry::{integrate_twist, normalize_angle, Footprint, Pose2, Twist2};
use crate::kinematics::{Kinematics, WheelLimits};
use std::sync::Arc;

/// Footprint cost at a pose: `None` on collision (or off the map), else the highest cost under
/// the footprint. A centre cost below `skip_below` (the costmap's
/// `footprint_check_threshold`: nothing lethal within the circumscribed radius) needs no outline
/// check; with `skip_below` 1 only a free centre does, which holds when the inflation radius covers
/// the circumscribed radius, as move_base setups require.
pub(crate) fn footprint_cost(
    c: &Costmap,
    fp: &Footprint,
    pose: Pose2,
    cells: &mut Vec<(u32, u32)>,
    skip_below: u8,
) -> Option<u8> {
    let (mx, my) = c.world_to_map(pose.x, pose.y)?;
    let center = c.cost(mx, my)?;
    if center == FREE_SPACE || center < skip_below {
        return Some(center);
    }
    if center >= INSCRIBED_INFLATED_OBSTACLE {
        return None;
    }
    let pts = fp.transformed(&pose);
    let mut vs = Vec::with_capacity(pts.len());
    for p in &pts {
        vs.push(c.world_to_map(p.x, p.y)?);
    }
    cells.clear();
    for i in 0..vs.len() {
        let (a, b) = (vs[i], vs[(i + 1) % vs.len()]);
        line_cells(a.0, a.1, b.0, b.1, u32::MAX, cells);
        cells.push(b);
    }
    let mut worst = center;
    for &(x, y) in cells.iter() {
        let v = c.cost(x, y)?;
        if v == LETHAL_OBSTACLE || v == NO_INFORMATION {
            return None;
        }
        worst = worst.max(v);
    }
    Some(worst)
}

/// The body-frame displacement of one step of a constant twist, with the sine and cosine of its
/// rotation (one `sin_cos` for both).
fn step_motion(t: Twist2, dt: f64) -> (Pose2, f64, f64) {
    let dth = t.wz * dt;
    let (s, c) = dth.sin_cos();
    let (dx, dy) = if dth.abs() < 1e-9 {
        (t.vx * dt - 0.5 * t.vy * dt * dth, t.vy * dt + 0.5 * t.vx * dt * dth)
    } else {
        let (a, b) = (s / t.wz, (1.0 - c) / t.wz);
        (t.vx * a - t.vy * b, t.vx * b + t.vy * a)
    };
    (Pose2::new(dx, dy, dth), s, c)
}

#[derive(Debug, Clone, Copy, Default)]
struct SignLock {
    /// +1 / −1: only this sign allowed; 0: free.
    sign: i8,
    at: Pose2,
}

/// The holonomic DWA controller.
pub struct Dwa {
    cfg: DwaConfig,
    kin: Arc<dyn Kinematics>,
    limits: WheelLimits,
    footprint: Footprint,
    plan: LocalPlan,
    checker: GoalChecker,
    locks: [SignLock; 3],
    last: Twist2,
    reached: bool,
    cells: Vec<(u32, u32)>,
    /// Chebyshev distance (cells) from each cell to the nearest non-free cell, capped.
    clearance: Vec<u16>,
    smoother: VelocitySmoother,
    skip_below: u8,
    escape: Option<EscapeStep>,
    /// Samples scored in the last cycle.
    pub last_samples: usize,
    /// Tracked people, checked at their predicted positions (`people.rs`).
    people: Vec<crate::geometry::PersonEstimate>,
}

fn samples(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n <= 1 || hi - lo < 1e-12 {
        return vec![if lo <= 0.0 && hi >= 0.0 { 0.0 } else { (lo + hi) / 2.0 }];
    }
    let mut v: Vec<f64> = (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect();
    // Always offer zero on an axis whose window contains it (stopping, pure rotation, pure strafe).
    if lo < 0.0 && hi > 0.0 && !v.iter().any(|x| x.abs() < 1e-9) {
        v.push(0.0);
    }
    v
}

impl Dwa {
    /// A controller for a base with these kinematics, wheel limits and footprint.
    pub fn new(cfg: DwaConfig, kin: Arc<dyn Kinematics>, limits: WheelLimits, footprint: Footprint) -> Self {
        let (smoother, checker) = (cfg.base.smoother(), cfg.base.goal_checker());
        Self {
            cfg,
            kin,
            limits,
            footprint,
            plan: LocalPlan::default(),
            checker,
            locks: [SignLock::default(); 3],
            last: Twist2::ZERO,
            reached: false,
            cells: Vec::new(),
            clearance: Vec::new(),
            smoother,
            skip_below: 1,
            escape: None,
            last_samples: 0,
            people: Vec::new(),
        }
    }

    /// Centre costs below this need no footprint outline check (give it the local costmap's
    /// `footprint_check_threshold`; default 1: only free centres).
    pub fn set_footprint_check_threshold(&mut self, t: u8) {
        self.skip_below = t.max(1);
    }

    /// The settings.
    pub fn config(&self) -> &DwaConfig {
        &self.cfg
    }

    /// The shared last stage: the velocity smoother at the controller rate, then the wheel limits.
    fn finish(&mut self, state: &RobotState, t: Twist2) -> Twist2 {
        let dt = self.period();
        self.smoother.set_current(state.twist);
        let smooth = self.smoother.smooth(t);
        self.limits.apply(&*self.kin, smooth, state.twist, dt).twist
    }

    fn period(&self) -> f64 {
        1.0 / self.cfg.base.controller_frequency
    }

    /// DWA's rotate-to-goal: decelerate translation, then turn toward the goal heading within the
    /// acceleration limit and slowly enough to stop on it.
    fn rotate_to_goal(&mut self, state: &RobotState, costmap: &Costmap, goal_yaw: f64) -> Result<Twist2, ControlError> {
        let b = &self.cfg.base;
        let dt = self.period();
        if state.twist.speed() > 0.05 {
            let slow = |v: f64, a: f64| v.signum() * (v.abs() - a * dt).max(0.0);
            return Ok(Twist2::new(slow(state.twist.vx, b.acc_lim_x), slow(state.twist.vy, b.acc_lim_y), 0.0));
        }
        let diff = normalize_angle(goal_yaw - state.pose.yaw);
        let mut w = if diff > 0.0 {
            b.max_vel_theta.min(b.min_vel_theta.max(diff))
        } else {
            (-b.max_vel_theta).max((-b.min_vel_theta).min(diff))
        };
        let (lo, hi) =
            ((state.twist.wz.abs() - b.acc_lim_theta * dt).max(0.0), state.twist.wz.abs() + b.acc_lim_theta * dt);
        w = w.signum() * w.abs().clamp(lo, hi);
        w = w.signum() * w.abs().min((2.0 * b.acc_lim_theta * diff.abs()).sqrt());
        let t = Twist2::new(0.0, 0.0, w);
        let next = integrate_twist(state.pose, t, dt);
        if !turn_allowed(costmap, &self.footprint, state.pose, next, &mut self.cells) {
            return Err(ControlError::NoValidTrajectory {
                candidates: 1,
                reason: "rotating to the goal heading would collide".into(),
            });
        }
        Ok(self.limits.apply(&*self.kin, t, state.twist, dt).twist)
    }

    /// Recomputes the clearance map: the exact Chebyshev distance to the nearest non-free cell
    /// (two raster passes of a 3 × 3 chamfer with unit weights); the map's edge counts as non-free.
    fn update_clearance(&mut self, c: &Costmap) {
        let (w, h) = (c.size_x() as usize, c.size_y() as usize);
        let d = &mut self.clearance;
        d.clear();
        d.extend(c.data().iter().map(|&v| if v == FREE_SPACE { u16::MAX - 1 } else { 0 }));
        // Outside the map is non-free: the border cells are at most 1 from it.
        for x in 0..w {
            d[x] = d[x].min(1);
            d[(h - 1) * w + x] = d[(h - 1) * w + x].min(1);
        }
        for y in 0..h {
            d[y * w] = d[y * w].min(1);
            d[y * w + w - 1] = d[y * w + w - 1].min(1);
        }
        if w < 3 || h < 3 {
            return;
        }
        for y in 1..h {
            let (prev, cur) = d.split_at_mut(y * w);
            let (prev, cur) = (&prev[(y - 1) * w..], &mut cur[..w]);
            for x in 1..w - 1 {
                let v = cur[x].min(cur[x - 1] + 1).min(prev[x - 1] + 1).min(prev[x] + 1).min(prev[x + 1] + 1);
                cur[x] = v;
            }
        }
        for y in (0..h - 1).rev() {
            let (cur, next) = d.split_at_mut((y + 1) * w);
            let (cur, next) = (&mut cur[y * w..], &next[..w]);
            for x in (1..w - 1).rev() {
                let v = cur[x].min(cur[x + 1] + 1).min(next[x - 1] + 1).min(next[x] + 1).min(next[x + 1] + 1);
                cur[x] = v;
            }
        }
    }

    fn locked_out(&self, t: Twist2) -> bool {
        [t.vx, t.vy, t.wz]
            .iter()
            .zip(&self.locks)
            .any(|(&v, l)| l.sign != 0 && v.abs() > 1e-6 && (v.signum() as i8) != l.sign)
    }

    fn update_locks(&mut self, chosen: Twist2, pose: Pose2) {
        let (dist, ang) = (self.cfg.oscillation_reset_dist, self.cfg.oscillation_reset_angle);
        for (k, (&new, &old)) in
            [chosen.vx, chosen.vy, chosen.wz].iter().zip(&[self.last.vx, self.last.vy, self.last.wz]).enumerate()
        {
            let l = &mut self.locks[k];
            if l.sign != 0
                && ((pose.x - l.at.x).hypot(pose.y - l.at.y) >= dist
                    || normalize_angle(pose.yaw - l.at.yaw).abs() >= ang)
            {
                l.sign = 0;
            }
            if new.abs() > 1e-6 && old.abs() > 1e-6 && new.signum() != old.signum() {
                *l = SignLock { sign: new.signum() as i8, at: pose };
            }
        }
    }
}

impl Controller for Dwa {
    fn set_footprint(&mut self, footprint: Footprint) {
        self.footprint = footprint;
    }

    fn set_people(&mut self, people: &[crate::geometry::PersonEstimate]) {
        self.people = people.iter().filter(|p| p.is_finite()).take(64).copied().collect();
    }

    fn set_plan(&mut self, plan: &[Pose2]) -> Result<(), ControlError> {
        self.plan.set(plan)?;
        self.checker.reset();
        self.reached = false;
        self.locks = [SignLock::default(); 3];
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
        self.escape = None;
        match self.checker.check(p, goal) {
            GoalStatus::Reached => {
                self.reached = true;
                self.last = Twist2::ZERO;
                return Ok(Twist2::ZERO);
            }
            GoalStatus::Rotating => {
                let t = self.rotate_to_goal(state, costmap, goal.yaw)?;
                let t = self.finish(state, t);
                self.last = t;
                return Ok(t);
            }
            GoalStatus::Approaching => {}
        }
        self.plan.prune(p, self.cfg.base.prune_plan, self.cfg.base.max_off_plan_distance)?;
        if trapped(costmap, &self.footprint, p, &mut self.cells) {
            // Every sample would start in collision: escape slowly instead (escape.rs).
            let (t, step) = escape_command(costmap, &self.footprint, p, &*self.kin, &self.limits, self.plan.poses())?;
            self.escape = Some(step);
            let t = self.finish(state, t);
            self.last = t;
            return Ok(t);
        }
        self.plan.update_maps(costmap, p)?;
        self.update_clearance(costmap);

        let b = self.cfg.base.clone();
        let dt = self.period();
        let v0 = state.twist;
        let window = |v: f64, a: f64, lo: f64, hi: f64| ((v - a * dt).max(lo), (v + a * dt).min(hi));
        let (xl, xh) = window(v0.vx, b.acc_lim_x, b.min_vel_x, b.max_vel_x);
        let (yl, yh) =
            if self.kin.holonomic() { window(v0.vy, b.acc_lim_y, b.min_vel_y, b.max_vel_y) } else { (0.0, 0.0) };
        let (tl, th) = window(v0.wz, b.acc_lim_theta, -b.max_vel_theta, b.max_vel_theta);
        let (vxs, vys, vts) = (
            samples(xl, xh, self.cfg.vx_samples),
            samples(yl, yh, self.cfg.vy_samples),
            samples(tl, th, self.cfg.vth_samples),
        );

        let res = costmap.resolution();
        let (s0, c0) = p.yaw.sin_cos();
        let inv_res = 1.0 / res;
        let (ox, oy) = costmap.origin();
        let (sx, sy, data) = (costmap.size_x(), costmap.size_y(), costmap.data());
        let (pdist, gdist) = (res * self.cfg.path_distance_bias, res * self.cfg.goal_distance_bias);
        let near_goal = (p.x - goal.x).hypot(p.y - goal.y) < self.cfg.forward_point_distance * 2.0;
        let mut best: Option<(f64, Twist2)> = None;
        let (mut n, mut collide, mut slow, mut unreach) = (0usize, 0usize, 0usize, 0usize);
        for &vx in &vxs {
            for &vy in &vys {
                for &vt in &vts {
                    let t = Twist2::new(vx, vy, vt);
                    let trans = (vx * vx + vy * vy).sqrt();
                    let rotating_in_place = trans < 1e-6 && vt.abs() >= b.min_vel_theta;
                    if (trans > b.max_vel_trans + 1e-9) || (trans < b.min_vel_trans && !rotating_in_place) {
                        slow += 1;
                        continue;
                    }
                    if !self.limits.admits(&*self.kin, t) || self.locked_out(t) {
                        slow += 1;
                        continue;
                    }
                    n += 1;
                    let steps = ((self.cfg.sim_time * trans / self.cfg.sim_granularity)
                        .max(self.cfg.sim_time * vt.abs() / self.cfg.angular_sim_granularity))
                    .ceil()
                    .max(1.0) as usize;
                    let step = self.cfg.sim_time / steps as f64;
                    // Constant twist: each step moves by the same body-frame displacement, so the
                    // heading's sine and cosine advance by one fixed rotation (no trig per step).
                    // Sphere tracing skips the map look-ups: from a pose whose nearest non-free
                    // cell is k cells away (Chebyshev), every pose within (k − 2) cells of travel
                    // has a free centre cell. Near the goal every step is looked at, so that a
                    // trajectory arriving there ends there.
                    let (delta, ds, dc) = step_motion(t, step);
                    let (mut s, mut c) = (s0, c0);
                    let step_len = trans * step;
                    let arrive = 0.5 * b.xy_goal_tolerance;
                    let (mut pose, mut worst, mut ok, mut skip) = (p, 0u8, true, 0usize);
                    for _ in 0..steps {
                        pose.x += c * delta.x - s * delta.y;
                        pose.y += s * delta.x + c * delta.y;
                        pose.yaw += delta.yaw;
                        (s, c) = (s * dc + c * ds, c * dc - s * ds);
                        if skip > 0 {
                            skip -= 1;
                            continue;
                        }
                        let (gx, gy) = ((pose.x - ox) * inv_res, (pose.y - oy) * inv_res);
                        if !(gx >= 0.0 && gy >= 0.0 && (gx as u32) < sx && (gy as u32) < sy) {
                            ok = false;
                            break;
                        }
                        let cell = gy as usize * sx as usize + gx as usize;
                        let centre = data[cell];
                        if centre >= INSCRIBED_INFLATED_OBSTACLE {
                            ok = false;
                            break;
                        }
                        if centre < self.skip_below {
                            worst = worst.max(centre);
                        } else {
                            match footprint_cost(costmap, &self.footprint, pose, &mut self.cells, self.skip_below) {
                                Some(v) => worst = worst.max(v),
                                None => {
                                    ok = false;
                                    break;
                                }
                            }
                        }
                        let (ex, ey) = (pose.x - goal.x, pose.y - goal.y);
                        let to_goal = (ex * ex + ey * ey).sqrt();
                        // A trajectory that arrives at the goal ends there (DWA would score its
                        // overshoot, so slow final approaches never look best).
                        if to_goal <= arrive {
                            break;
                        }
                        let here = self.clearance[cell];
                        if here >= 3 && step_len > 0.0 {
                            let free_steps = ((here - 2) as f64 * res / step_len) as usize;
                            let goal_steps = ((to_goal - arrive) / step_len) as usize;
                            skip = free_steps.min(goal_steps);
                        } else if here >= 3 {
                            skip = steps;
                        }
                    }
                    pose.yaw = normalize_angle(pose.yaw);
                    // It must also be able to stop: check the braking distance beyond the end.
                    if ok && trans > 0.0 && self.cfg.stop_time_buffer > 0.0 {
                        let stop = integrate_twist(pose, t, self.cfg.stop_time_buffer);
                        ok = footprint_cost(costmap, &self.footprint, stop, &mut self.cells, self.skip_below).is_some();
                    }
                    if !ok {
                        collide += 1;
                        continue;
                    }
                    // People where they will be, at the same times as the trajectory.
                    let r = self.footprint.circumscribed_radius();
                    let (h, clear) = (self.cfg.sim_time, self.cfg.people_clearance);
                    let near_people = match super::people::people_penalty(p, t, h, &self.people, r, clear) {
                        Some(v) => v,
                        None => {
                            collide += 1;
                            continue;
                        }
                    };
                    let (fx, fy) =
                        (pose.x + c * self.cfg.forward_point_distance, pose.y + s * self.cfg.forward_point_distance);
                    let path_end = LocalPlan::at(&self.plan.path_dist, costmap, pose.x, pose.y);
                    let goal_end = LocalPlan::at(&self.plan.goal_dist, costmap, pose.x, pose.y);
                    let goal_front = LocalPlan::at(&self.plan.goal_dist, costmap, fx, fy);
                    let path_front = LocalPlan::at(&self.plan.path_dist, costmap, fx, fy);
                    if path_end == UNREACHABLE || goal_end == UNREACHABLE {
                        unreach += 1;
                        continue;
                    }
                    // The forward point may stick out over an obstacle; then it only counts via the end.
                    let (gf, pf) = (
                        if goal_front == UNREACHABLE { goal_end } else { goal_front },
                        if path_front == UNREACHABLE { path_end } else { path_front },
                    );
                    let align = if near_goal { 0.0 } else { pdist * pf as f64 + gdist * gf as f64 };
                    let score = pdist * path_end as f64
                        + gdist * goal_end as f64
                        + align
                        + self.cfg.occdist_scale * worst as f64
                        + self.cfg.people_scale * near_people;
                    if best.map_or(true, |(s, _)| score < s) {
                        best = Some((score, t));
                    }
                }
            }
        }
        self.last_samples = n;
        let Some((_, t)) = best else {
            let reason = format!(
                "{collide} collide, {unreach} leave the reachable area, {slow} outside the speed or wheel limits"
            );
            return Err(ControlError::NoValidTrajectory { candidates: n + slow, reason });
        };
        self.update_locks(t, p);
        let t = self.finish(state, t);
        self.last = t;
        Ok(t)
    }
}
