//! Controller settings under the names move_base users have (`DWAPlannerROS/…`, with
//! `TrajectoryPlannerROS/…` mapped onto them) and ferrobase's MPC settings (`MpcController/…`).

use crate::params::{Namespace, Param, ParamError, Value};

/// Limits and tolerances every controller shares (dwa_local_planner's names and defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// `controller_frequency`, Hz (default: 20; move_base's).
    pub controller_frequency: f64,
    /// `max_vel_x`, m/s (default: 0.55).
    pub max_vel_x: f64,
    /// `min_vel_x`, m/s (default: 0.0).
    pub min_vel_x: f64,
    /// `max_vel_y`, m/s (default: 0.1).
    pub max_vel_y: f64,
    /// `min_vel_y`, m/s (default: −0.1).
    pub min_vel_y: f64,
    /// `max_vel_trans`, m/s (default: 0.55).
    pub max_vel_trans: f64,
    /// `min_vel_trans`, m/s (default: 0.1).
    pub min_vel_trans: f64,
    /// `max_vel_theta`, rad/s (default: 1.0).
    pub max_vel_theta: f64,
    /// `min_vel_theta`, rad/s: the slowest in-place rotation (default: 0.4).
    pub min_vel_theta: f64,
    /// `acc_lim_x`, m/s² (default: 2.5).
    pub acc_lim_x: f64,
    /// `acc_lim_y`, m/s² (default: 2.5).
    pub acc_lim_y: f64,
    /// `acc_lim_theta`, rad/s² (default: 3.2).
    pub acc_lim_theta: f64,
    /// `xy_goal_tolerance`, m (default: 0.1).
    pub xy_goal_tolerance: f64,
    /// `yaw_goal_tolerance`, rad (default: 0.05).
    pub yaw_goal_tolerance: f64,
    /// `latch_xy_goal_tolerance` (default: false).
    pub latch_xy_goal_tolerance: bool,
    /// `prune_plan`: drop the plan behind the robot (default: true).
    pub prune_plan: bool,
    /// `max_off_plan_distance`: farther than this from the plan is an error, m (default: 1.0).
    pub max_off_plan_distance: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            controller_frequency: 20.0,
            max_vel_x: 0.55,
            min_vel_x: 0.0,
            max_vel_y: 0.1,
            min_vel_y: -0.1,
            max_vel_trans: 0.55,
            min_vel_trans: 0.1,
            max_vel_theta: 1.0,
            min_vel_theta: 0.4,
            acc_lim_x: 2.5,
            acc_lim_y: 2.5,
            acc_lim_theta: 3.2,
            xy_goal_tolerance: 0.1,
            yaw_goal_tolerance: 0.05,
            latch_xy_goal_tolerance: false,
            prune_plan: true,
            max_off_plan_distance: 1.0,
        }
    }
}

impl ControllerConfig {
    /// The acceleration limiter these limits ask for, one step per control cycle.
    pub fn smoother(&self) -> super::VelocitySmoother {
        super::VelocitySmoother::new(
            crate::geometry::Twist2::new(self.acc_lim_x, self.acc_lim_y, self.acc_lim_theta),
            1.0 / self.controller_frequency,
        )
    }

    /// The goal check these tolerances ask for.
    pub fn goal_checker(&self) -> super::GoalChecker {
        super::GoalChecker::new(self.xy_goal_tolerance, self.yaw_goal_tolerance, self.latch_xy_goal_tolerance)
    }
}

/// dwa_local_planner's trajectory settings.
#[derive(Debug, Clone, PartialEq)]
pub struct DwaConfig {
    /// Shared limits and tolerances.
    pub base: ControllerConfig,
    /// `sim_time`, s (default: 1.7).
    pub sim_time: f64,
    /// `sim_granularity`, m between simulated poses (default: 0.025).
    pub sim_granularity: f64,
    /// `angular_sim_granularity`, rad (default: 0.1).
    pub angular_sim_granularity: f64,
    /// `vx_samples` (default: 3).
    pub vx_samples: usize,
    /// `vy_samples` (default: 10).
    pub vy_samples: usize,
    /// `vth_samples` (default: 20).
    pub vth_samples: usize,
    /// `path_distance_bias` (default: 32).
    pub path_distance_bias: f64,
    /// `goal_distance_bias` (default: 24).
    pub goal_distance_bias: f64,
    /// `occdist_scale` (default: 0.01).
    pub occdist_scale: f64,
    /// `people_scale`: weight of coming closer than `people_clearance` to a tracked person's
    /// predicted position, per metre (ferrobase; default: 100).
    pub people_scale: f64,
    /// `people_clearance`: the gap to a person's predicted outline below which a trajectory pays,
    /// metres (ferrobase; default: 0.3).
    pub people_clearance: f64,
    /// `forward_point_distance`, m (default: 0.325).
    pub forward_point_distance: f64,
    /// `stop_time_buffer`, s: trajectories must be able to stop this long before a collision (default: 0.2).
    pub stop_time_buffer: f64,
    /// `oscillation_reset_dist`, m (default: 0.05).
    pub oscillation_reset_dist: f64,
    /// `oscillation_reset_angle`, rad (default: 0.2).
    pub oscillation_reset_angle: f64,
}

impl Default for DwaConfig {
    fn default() -> Self {
        Self {
            base: ControllerConfig::default(),
            sim_time: 1.7,
            sim_granularity: 0.025,
            angular_sim_granularity: 0.1,
            vx_samples: 3,
            vy_samples: 10,
            vth_samples: 20,
            path_distance_bias: 32.0,
            goal_distance_bias: 24.0,
            occdist_scale: 0.01,
            people_scale: 100.0,
            people_clearance: 0.3,
            forward_point_distance: 0.325,
            stop_time_buffer: 0.2,
            oscillation_reset_dist: 0.05,
            oscillation_reset_angle: 0.2,
        }
    }
}

/// The MPC tracker's settings (ferrobase's; limits come from [`ControllerConfig`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MpcConfig {
    /// Shared limits and tolerances.
    pub base: ControllerConfig,
    /// `horizon`: steps (default: 20).
    pub horizon: usize,
    /// `dt`: seconds per step (default: 0.1).
    pub dt: f64,
    /// `weight_position` (default: 10).
    pub weight_position: f64,
    /// `weight_heading` (default: 2).
    pub weight_heading: f64,
    /// `weight_velocity` (default: 0.1).
    pub weight_velocity: f64,
    /// `weight_smoothness` (default: 1).
    pub weight_smoothness: f64,
    /// `weight_obstacle`: push along the costmap's gradient (default: 2).
    pub weight_obstacle: f64,
    /// `reference_speed`, m/s along the plan (default: max_vel_trans · 0.8).
    pub reference_speed: Option<f64>,
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self {
            base: ControllerConfig::default(),
            horizon: 20,
            dt: 0.1,
            weight_position: 10.0,
            weight_heading: 2.0,
            weight_velocity: 0.1,
            weight_smoothness: 1.0,
            weight_obstacle: 2.0,
            reference_speed: None,
        }
    }
}

fn base_key(b: &mut ControllerConfig, key: &str, p: &Param<'_>) -> Result<bool, ParamError> {
    let f = match key {
        "max_vel_x" => &mut b.max_vel_x,
        "min_vel_x" => &mut b.min_vel_x,
        "max_vel_y" => &mut b.max_vel_y,
        "min_vel_y" => &mut b.min_vel_y,
        "max_vel_trans" | "max_trans_vel" => &mut b.max_vel_trans,
        "min_vel_trans" | "min_trans_vel" => &mut b.min_vel_trans,
        "max_vel_theta" | "max_rot_vel" | "max_rotational_vel" => &mut b.max_vel_theta,
        "min_vel_theta" | "min_rot_vel" | "min_in_place_vel_theta" | "min_in_place_rotational_vel" => {
            &mut b.min_vel_theta
        }
        "acc_lim_x" => &mut b.acc_lim_x,
        "acc_lim_y" => &mut b.acc_lim_y,
        "acc_lim_theta" | "acc_lim_th" => &mut b.acc_lim_theta,
        "xy_goal_tolerance" => &mut b.xy_goal_tolerance,
        "yaw_goal_tolerance" => &mut b.yaw_goal_tolerance,
        "controller_frequency" => &mut b.controller_frequency,
        "max_off_plan_distance" => &mut b.max_off_plan_distance,
        "latch_xy_goal_tolerance" => {
            b.latch_xy_goal_tolerance = p.bool()?;
            return Ok(true);
        }
        "prune_plan" => {
            b.prune_plan = p.bool()?;
            return Ok(true);
        }
        _ => return Ok(false),
    };
    *f = p.f64()?;
    Ok(true)
}

fn validate(ns: &str, b: &ControllerConfig) -> Result<(), ParamError> {
    let bad = |key: &str, reason: String| Err(ParamError { key: format!("{ns}/{key}"), reason });
    if b.max_vel_x < b.min_vel_x {
        return bad("max_vel_x", format!("{} is below min_vel_x {}", b.max_vel_x, b.min_vel_x));
    }
    if b.max_vel_y < b.min_vel_y {
        return bad("max_vel_y", format!("{} is below min_vel_y {}", b.max_vel_y, b.min_vel_y));
    }
    for (k, v) in [
        ("max_vel_theta", b.max_vel_theta),
        ("acc_lim_x", b.acc_lim_x),
        ("acc_lim_y", b.acc_lim_y),
        ("acc_lim_theta", b.acc_lim_theta),
        ("controller_frequency", b.controller_frequency),
        ("max_vel_trans", b.max_vel_trans),
    ] {
        if v <= 0.0 {
            return bad(k, format!("must be > 0, got {v}"));
        }
    }
    Ok(())
}

impl DwaConfig {
    /// Reads `DWAPlannerROS` or, if absent, `TrajectoryPlannerROS` (its `holonomic_robot`,
    /// `y_vels`, `vtheta_samples`, `acc_lim_th`, `min_in_place_vel_theta` mapped onto DWA's names);
    /// a tree with neither is taken as the namespace itself. Returns the settings and warnings.
    pub fn from_params(tree: &Value) -> Result<(Self, Vec<String>), ParamError> {
        let (ns, node) = match (tree.get("DWAPlannerROS"), tree.get("TrajectoryPlannerROS")) {
            (Some(v), _) => ("DWAPlannerROS", v),
            (None, Some(v)) => ("TrajectoryPlannerROS", v),
            _ => ("DWAPlannerROS", tree),
        };
        let n = Namespace::new(ns, node)?;
        let mut warnings = Vec::new();
        let mut c = DwaConfig::default();
        let mut holonomic = None;
        for p in n.params() {
            let key = n.key_of(&p);
            if base_key(&mut c.base, key, &p)? {
                continue;
            }
            match key {
                "sim_time" => c.sim_time = p.f64()?,
                "sim_granularity" => c.sim_granularity = p.f64()?,
                "angular_sim_granularity" => c.angular_sim_granularity = p.f64()?,
                "vx_samples" => c.vx_samples = p.count()?,
                "vy_samples" => c.vy_samples = p.count()?,
                "vth_samples" | "vtheta_samples" => c.vth_samples = p.count()?,
                "path_distance_bias" => c.path_distance_bias = p.f64()?,
                "goal_distance_bias" => c.goal_distance_bias = p.f64()?,
                "occdist_scale" => c.occdist_scale = p.f64()?,
                "people_scale" => c.people_scale = p.f64()?,
                "people_clearance" => c.people_clearance = p.f64()?,
                "forward_point_distance" => c.forward_point_distance = p.f64()?,
                "stop_time_buffer" => c.stop_time_buffer = p.f64()?,
                "oscillation_reset_dist" => c.oscillation_reset_dist = p.f64()?,
                "oscillation_reset_angle" => c.oscillation_reset_angle = p.f64()?,
                "holonomic_robot" => holonomic = Some(p.bool()?),
                "y_vels" => {
                    let ys = p.f64_list()?;
                    if let Some(m) = ys.iter().map(|y| y.abs()).reduce(f64::max) {
                        c.base.max_vel_y = m;
                        c.base.min_vel_y = -m;
                        c.vy_samples = ys.len() + 1;
                    }
                }
                "pdist_scale" | "gdist_scale" => {
                    // TrajectoryPlanner scores in metres, DWA in cells times resolution: same ratio.
                    let s = p.f64()?;
                    if key == "pdist_scale" {
                        c.path_distance_bias = s * 40.0;
                    } else {
                        c.goal_distance_bias = s * 30.0;
                    }
                }
                "meter_scoring"
                | "dwa"
                | "heading_lookahead"
                | "heading_scoring"
                | "heading_scoring_timestep"
                | "escape_vel"
                | "simple_attractor"
                | "publish_cost_grid_pc"
                | "publish_traj_pc"
                | "global_frame_id"
                | "use_dwa"
                | "restore_defaults"
                | "trans_stopped_vel"
                | "theta_stopped_vel"
                | "twirling_scale"
                | "scaling_speed"
                | "max_scaling_factor"
                | "escape_reset_dist"
                | "escape_reset_theta" => {}
                _ => warnings.push(Namespace::unknown(&p, "a controller")),
            }
        }
        if holonomic == Some(false) {
            c.base.max_vel_y = 0.0;
            c.base.min_vel_y = 0.0;
            c.vy_samples = 1;
        }
        validate(ns, &c.base)?;
        if c.sim_time <= 0.0 || c.sim_granularity <= 0.0 || c.angular_sim_granularity <= 0.0 {
            return Err(ParamError {
                key: format!("{ns}/sim_time"),
                reason: "sim_time and granularities must be > 0".into(),
            });
        }
        Ok((c, warnings))
    }
}

impl MpcConfig {
    /// Reads `MpcController` (limits under the same names as DWA's); a tree without it is taken
    /// as the namespace itself.
    pub fn from_params(tree: &Value) -> Result<(Self, Vec<String>), ParamError> {
        let ns = "MpcController";
        let node = tree.get(ns).unwrap_or(tree);
        let n = Namespace::new(ns, node)?;
        let mut warnings = Vec::new();
        let mut c = MpcConfig::default();
        for p in n.params() {
            let key = n.key_of(&p);
            if base_key(&mut c.base, key, &p)? {
                continue;
            }
            match key {
                "horizon" => c.horizon = p.count()?,
                "dt" => c.dt = p.f64()?,
                "weight_position" => c.weight_position = p.f64()?,
                "weight_heading" => c.weight_heading = p.f64()?,
                "weight_velocity" => c.weight_velocity = p.f64()?,
                "weight_smoothness" => c.weight_smoothness = p.f64()?,
                "weight_obstacle" => c.weight_obstacle = p.f64()?,
                "reference_speed" => c.reference_speed = Some(p.f64()?),
                _ => warnings.push(Namespace::unknown(&p, "an MPC")),
            }
        }
        validate(ns, &c.base)?;
        if c.dt <= 0.0 {
            return Err(ParamError { key: format!("{ns}/dt"), reason: "must be > 0".into() });
        }
        Ok((c, warnings))
    }
}
