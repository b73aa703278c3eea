//! `ferrobase bench control`: one control cycle of each controller on a fixed scenario (a 6 × 6 m
//! local costmap at 0.05 m, a curved plan past obstacles, the paper's 3-wheel omni base) against a
//! baseline DWA with move_base's default sample counts (3 / 10 / 20) that reuses nothing between
//! samples (distance maps rebuilt and the whole footprint outline checked for every sample).

use super::median_ms;
use crate::control::{ControlError, Controller, Dwa, DwaConfig, LocalPlan, Mpc, MpcConfig, RobotState};
use crate::costmap::config::{CostmapConfig, FootprintSpec};
use crate::costmap::cost::{LETHAL_OBSTACLE, NO_INFORMATION};
use crate::costmap::{line_cells, Costmap, CostmapError, LayeredCostmap};
use crate::geometry::{integrate_twist, Footprint, Pose2, Twist2};
use crate::kinematics::{Kinematics, Omni, WheelLimits};
use crate::map::{MapInfo, OccupancyGrid};
use std::sync::Arc;

/// One measurement.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ControlBenchRow {
    /// dwa or mpc.
    pub controller: String,
    /// Velocity samples (DWA) scored per cycle.
    pub samples: Option<usize>,
    /// Steps (MPC).
    pub horizon: Option<usize>,
    /// Median cycle time, ms.
    pub median_ms: f64,
    /// Median cycle of the baseline DWA, ms.
    pub baseline_ms: f64,
    /// baseline_ms / median_ms.
    pub ratio: f64,
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlBenchError {
    /// The scenario's costmap.
    #[error(transparent)]
    Costmap(#[from] CostmapError),
    /// A controller failed on the scenario.
    #[error(transparent)]
    Control(#[from] ControlError),
}

/// The scenario: costmap, plan (a quarter circle of radius 2 m past two boxes), robot state.
pub fn control_scenario() -> Result<(LayeredCostmap, Vec<Pose2>, RobotState), CostmapError> {
    let n = 120u32;
    let mut data = vec![0i8; (n * n) as usize];
    for &(x0, y0, x1, y1) in &[(70u32, 20u32, 80u32, 30u32), (20, 75, 32, 85), (0, 0, 119, 0), (0, 119, 119, 119)] {
        for y in y0..=y1 {
            for x in x0..=x1 {
                data[(y * n + x) as usize] = 100;
            }
        }
    }
    let map = OccupancyGrid { info: MapInfo { width: n, height: n, resolution: 0.05, origin: Pose2::default() }, data };
    let cfg = CostmapConfig { footprint: FootprintSpec::Radius(0.2), ..Default::default() };
    let mut lc = LayeredCostmap::from_config(&cfg)?;
    lc.set_map(&map)?;
    lc.update_map(Pose2::default(), 0.0)?;
    // Quarter circle centred at (1, 5) from (1, 1) to (5, 5)... kept inside the 6 m square.
    let plan: Vec<Pose2> = (0..=100)
        .map(|i| {
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::FRAC_PI_2 * i as f64 / 100.0;
            Pose2::new(1.0 + 4.0 * a.cos(), 5.0 + 4.0 * a.sin(), a + std::f64::consts::FRAC_PI_2)
        })
        .collect();
    let state = RobotState { pose: Pose2::new(1.0, 1.0, 0.0), twist: Twist2::new(0.3, 0.0, 0.0) };
    Ok((lc, plan, state))
}

fn base() -> (Arc<dyn Kinematics>, WheelLimits, Footprint) {
    let k: Arc<dyn Kinematics> = match Omni::three_wheel(30f64.to_radians(), 0.2, 0.05) {
        Ok(o) => Arc::new(o),
        Err(_) => unreachable!("the paper's base is valid"),
    };
    let fp = Footprint::from_radius(0.2, 0.01).unwrap_or_else(|_| unreachable!("a valid radius"));
    (k, WheelLimits { max_speed: 0.8, max_accel: 2.0 }, fp)
}

/// The baseline cycle: DWA scoring with nothing reused between samples.
fn baseline_cycle(
    cfg: &DwaConfig,
    k: &dyn Kinematics,
    limits: &WheelLimits,
    fp: &Footprint,
    c: &Costmap,
    plan: &[Pose2],
    s: &RobotState,
) -> Option<Twist2> {
    let b = &cfg.base;
    let dt = 1.0 / b.controller_frequency;
    let win = |v: f64, a: f64, lo: f64, hi: f64, n: usize| -> Vec<f64> {
        let (l, h) = ((v - a * dt).max(lo), (v + a * dt).min(hi));
        if n <= 1 {
            return vec![(l + h) / 2.0];
        }
        (0..n).map(|i| l + (h - l) * i as f64 / (n - 1) as f64).collect()
    };
    let mut best: Option<(f64, Twist2)> = None;
    let mut cells = Vec::new();
    for vx in win(s.twist.vx, b.acc_lim_x, b.min_vel_x, b.max_vel_x, 3) {
        for vy in win(s.twist.vy, b.acc_lim_y, b.min_vel_y, b.max_vel_y, 10) {
            for vt in win(s.twist.wz, b.acc_lim_theta, -b.max_vel_theta, b.max_vel_theta, 20) {
                let t = Twist2::new(vx, vy, vt);
                if !limits.admits(k, t) {
                    continue;
                }
                let mut lp = LocalPlan::default();
                if lp.set(plan).is_err() || lp.update_maps(c, s.pose).is_err() {
                    return None;
                }
                let steps = ((cfg.sim_time * t.speed() / cfg.sim_granularity)
                    .max(cfg.sim_time * vt.abs() / cfg.angular_sim_granularity))
                .ceil()
                .max(1.0) as usize;
                let mut pose = s.pose;
                let mut worst = 0u8;
                let mut ok = true;
                'sim: for _ in 0..steps {
                    pose = integrate_twist(pose, t, cfg.sim_time / steps as f64);
                    let pts = fp.transformed(&pose);
                    cells.clear();
                    for i in 0..pts.len() {
                        let (a, bb) = (pts[i], pts[(i + 1) % pts.len()]);
                        let (Some(a), Some(bb)) = (c.world_to_map(a.x, a.y), c.world_to_map(bb.x, bb.y)) else {
                            ok = false;
                            break 'sim;
                        };
                        line_cells(a.0, a.1, bb.0, bb.1, u32::MAX, &mut cells);
                    }
                    for &(x, y) in &cells {
                        let v = c.cost(x, y).unwrap_or(LETHAL_OBSTACLE);
                        if v == LETHAL_OBSTACLE || v == NO_INFORMATION {
                            ok = false;
                            break 'sim;
                        }
                        worst = worst.max(v);
                    }
                }
                if !ok {
                    continue;
                }
                let pd = LocalPlan::at(&lp.path_dist, c, pose.x, pose.y) as f64;
                let gd = LocalPlan::at(&lp.goal_dist, c, pose.x, pose.y) as f64;
                let score = c.resolution() * (cfg.path_distance_bias * pd + cfg.goal_distance_bias * gd)
                    + cfg.occdist_scale * worst as f64;
                if score.is_finite() && best.map_or(true, |(s0, _)| score < s0) {
                    best = Some((score, t));
                }
            }
        }
    }
    best.map(|(_, t)| t)
}

/// Runs the benchmark; `reps` cycles per controller, median reported.
pub fn bench_control(reps: usize) -> Result<Vec<ControlBenchRow>, ControlBenchError> {
    let (lc, plan, state) = control_scenario()?;
    let c = lc.master();
    let (k, limits, fp) = base();
    let mut dcfg = DwaConfig::default();
    dcfg.base.max_vel_y = 0.4;
    dcfg.base.min_vel_y = -0.4;
    let baseline_cfg = dcfg.clone();
    let mut found = None;
    let baseline_ms = median_ms(reps, || found = baseline_cycle(&baseline_cfg, &*k, &limits, &fp, c, &plan, &state));
    if found.is_none() {
        return Err(
            ControlError::NoValidTrajectory { candidates: 600, reason: "baseline found no trajectory".into() }.into()
        );
    }
    let mut rows = Vec::new();
    dcfg.vx_samples = 20;
    dcfg.vy_samples = 20;
    dcfg.vth_samples = 20;
    let mut dwa = Dwa::new(dcfg, k.clone(), limits, fp.clone());
    dwa.set_plan(&plan)?;
    let mut result = Ok(Twist2::ZERO);
    let dwa_ms = median_ms(reps, || result = dwa.compute(&state, c));
    result.clone()?;
    rows.push(ControlBenchRow {
        controller: "dwa".into(),
        samples: Some(dwa.last_samples),
        horizon: None,
        median_ms: dwa_ms,
        baseline_ms,
        ratio: baseline_ms / dwa_ms,
    });
    let mut mcfg = MpcConfig::default();
    mcfg.base.max_vel_y = 0.4;
    mcfg.base.min_vel_y = -0.4;
    let horizon = mcfg.horizon;
    let mut mpc = Mpc::new(mcfg, k, limits, fp);
    mpc.set_plan(&plan)?;
    mpc.compute(&state, c)?; // the warm start a running controller has
    let mpc_ms = median_ms(reps, || result = mpc.compute(&state, c));
    result?;
    rows.push(ControlBenchRow {
        controller: "mpc".into(),
        samples: None,
        horizon: Some(horizon),
        median_ms: mpc_ms,
        baseline_ms,
        ratio: baseline_ms / mpc_ms,
    });
    Ok(rows)
}

/// The human-readable table of `bench control`'s rows.
pub fn control_table(rows: &[ControlBenchRow]) -> String {
    let mut human = String::from("controller  samples/horizon  median_ms  baseline_ms  ratio");
    for r in rows {
        human.push_str(&format!(
            "\n{:<10} {:>16} {:>10.3} {:>12.3} {:>6.1}x",
            r.controller,
            r.samples.or(r.horizon).unwrap_or(0),
            r.median_ms,
            r.baseline_ms,
            r.ratio
        ));
    }
    human
}
