//! Approach poses for fetching an object (Yuan et al. §3.4, Fig. 4, eq. 12–13): candidate poses
//! on a circle of the arm's reach R around the target, each facing the target; a candidate is
//! valid when the chassis disc of radius r around it is free in the costmap and the planner finds a
//! path to it from the robot. The valid candidate with the shortest path is chosen; if none is
//! valid the circle widens until `max_radius`.

use crate::costmap::cost::{INSCRIBED_INFLATED_OBSTACLE, NO_INFORMATION};
use crate::costmap::Costmap;
use crate::geometry::{normalize_angle, yaw_to_quaternion, Pose2};
use crate::planning::{CancelToken, GlobalPlanner, PlanError};

/// Settings of the approach-pose search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachConfig {
    /// R, within the arm's reach: the first circle's radius, metres (default 0.75; the paper uses
    /// its 1.0 m reach, which is also its success radius, so the goal tolerance and the target
    /// estimate's error leave the robot outside 1 m about half the time).
    pub radius: f64,
    /// r, the chassis radius: the disc that must be free around a candidate, metres (default 0.2).
    pub chassis_radius: f64,
    /// Angle between candidates on the circle, degrees (default 30).
    pub step_deg: f64,
    /// How much the circle widens when no candidate is valid, metres (default 0.1).
    pub widen_step: f64,
    /// The widest circle tried, metres (default 2.0).
    pub max_radius: f64,
}

impl Default for ApproachConfig {
    fn default() -> Self {
        Self { radius: 0.75, chassis_radius: 0.2, step_deg: 30.0, widen_step: 0.1, max_radius: 2.0 }
    }
}

/// Why a candidate is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// Part of the chassis disc lies off the costmap.
    #[error("the chassis disc leaves the costmap")]
    OffMap,
    /// A cell of the chassis disc is an obstacle or inscribed in one.
    #[error("cell ({cell_x}, {cell_y}) under the chassis has cost {cost}")]
    Blocked {
        /// Cell column.
        cell_x: u32,
        /// Cell row.
        cell_y: u32,
        /// Its cost (≥ INSCRIBED_INFLATED_OBSTACLE).
        cost: u8,
    },
    /// A cell of the chassis disc is unknown.
    #[error("cell ({cell_x}, {cell_y}) under the chassis is unknown")]
    Unknown {
        /// Cell column.
        cell_x: u32,
        /// Cell row.
        cell_y: u32,
    },
    /// The disc is free but the planner found no path from the robot.
    #[error("no path: {0}")]
    NoPath(PlanError),
}

/// One candidate pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The pose, facing the target (eq. 13).
    pub pose: Pose2,
    /// The circle's radius it lies on, metres.
    pub radius: f64,
    /// Free and reachable.
    pub valid: bool,
    /// Why not, when not valid.
    pub reason: Option<Rejection>,
    /// The planned path's length, metres, when valid.
    pub path_length: Option<f64>,
}

/// The chosen approach.
#[derive(Debug, Clone, PartialEq)]
pub struct Approach {
    /// The pose to drive to.
    pub pose: Pose2,
    /// The circle's radius it lies on, metres (R, or wider if R had no valid candidate).
    pub radius: f64,
    /// Length of the planned path from the robot, metres.
    pub path_length: f64,
    /// Every candidate examined, on every circle tried, in order.
    pub candidates: Vec<Candidate>,
}

/// Why no approach pose was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApproachError {
    /// No candidate on any circle up to `max_radius` is free and reachable.
    #[error("no free, reachable approach pose around ({:.3}, {:.3}) within {max_radius:.3} m ({} candidates rejected)", target.0, target.1, reasons.len())]
    NoneReachable {
        /// The target, metres.
        target: (f64, f64),
        /// The widest circle tried, metres.
        max_radius: f64,
        /// Every candidate's pose and why it was rejected.
        reasons: Vec<(Pose2, Rejection)>,
    },
    /// The target or the settings are unusable.
    #[error("bad approach request: {0}")]
    BadRequest(String),
}

/// The quaternion (x, y, z, w) of a heading `yaw` about z (eq. 13): (0, 0, sin(yaw/2), cos(yaw/2)).
pub fn quaternion_of_yaw(yaw: f64) -> [f64; 4] {
    yaw_to_quaternion(yaw)
}

/// Length of a path through `poses`, metres.
pub fn path_length(poses: &[Pose2]) -> f64 {
    poses.windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y)).sum()
}

/// Checks that every cell whose centre lies within `r` of (x, y) — and the cell holding (x, y) —
/// is on the map, known and below INSCRIBED_INFLATED_OBSTACLE.
pub fn disc_free(costmap: &Costmap, x: f64, y: f64, r: f64) -> Result<(), Rejection> {
    let res = costmap.resolution();
    let (ox, oy) = costmap.origin();
    let cell = |v: f64, o: f64| ((v - o) / res).floor() as i64;
    let (cx, cy) = (cell(x, ox), cell(y, oy));
    let (sx, sy) = (costmap.size_x() as i64, costmap.size_y() as i64);
    for my in cell(y - r, oy)..=cell(y + r, oy) {
        for mx in cell(x - r, ox)..=cell(x + r, ox) {
            let wx = ox + (mx as f64 + 0.5) * res;
            let wy = oy + (my as f64 + 0.5) * res;
            if (wx - x).hypot(wy - y) > r && (mx, my) != (cx, cy) {
                continue;
            }
            if mx < 0 || my < 0 || mx >= sx || my >= sy {
                return Err(Rejection::OffMap);
            }
            let (cell_x, cell_y) = (mx as u32, my as u32);
            let cost = costmap.cost(cell_x, cell_y).unwrap_or(NO_INFORMATION);
            if cost == NO_INFORMATION {
                return Err(Rejection::Unknown { cell_x, cell_y });
            }
            if cost >= INSCRIBED_INFLATED_OBSTACLE {
                return Err(Rejection::Blocked { cell_x, cell_y, cost });
            }
        }
    }
    Ok(())
}

/// The candidates on the circle of `radius` around `target`, every `step_deg` from +x, each facing
/// the target (eq. 12–13).
pub fn circle_poses(target: (f64, f64), radius: f64, step_deg: f64) -> Vec<Pose2> {
    let n = (360.0 / step_deg).round().max(1.0) as usize;
    (0..n)
        .map(|k| {
            let a = (k as f64 * step_deg).to_radians();
            let (x, y) = (target.0 + radius * a.cos(), target.1 + radius * a.sin());
            Pose2::new(x, y, normalize_angle((target.1 - y).atan2(target.0 - x)))
        })
        .collect()
}

/// Finds the approach pose to `target` for a robot at `robot` (see the module docs). Plans with
/// zero goal tolerance so the pose reached is the candidate itself.
pub fn approach_poses(
    costmap: &Costmap,
    planner: &mut dyn GlobalPlanner,
    robot: Pose2,
    target: (f64, f64),
    cfg: &ApproachConfig,
) -> Result<Approach, ApproachError> {
    let finite_pos = |v: f64| v.is_finite() && v > 0.0;
    if !(target.0.is_finite() && target.1.is_finite()) {
        return Err(ApproachError::BadRequest(format!("target ({}, {}) is not finite", target.0, target.1)));
    }
    let usable = finite_pos(cfg.radius)
        && finite_pos(cfg.step_deg)
        && cfg.step_deg <= 360.0
        && cfg.chassis_radius.is_finite()
        && cfg.chassis_radius >= 0.0
        && cfg.widen_step.is_finite()
        && cfg.widen_step >= 0.0
        && cfg.max_radius.is_finite();
    if !usable {
        return Err(ApproachError::BadRequest(format!("{cfg:?}")));
    }
    let cancel = CancelToken::new();
    let mut candidates = Vec::new();
    let mut radius = cfg.radius;
    loop {
        let mut best: Option<(f64, Pose2)> = None;
        for pose in circle_poses(target, radius, cfg.step_deg) {
            let checked = disc_free(costmap, pose.x, pose.y, cfg.chassis_radius).and_then(|()| {
                planner
                    .plan(costmap, robot, pose, Some(0.0), &cancel)
                    .map(|plan| path_length(&plan.poses))
                    .map_err(Rejection::NoPath)
            });
            match checked {
                Ok(len) => {
                    if best.map_or(true, |(b, _)| len < b) {
                        best = Some((len, pose));
                    }
                    candidates.push(Candidate { pose, radius, valid: true, reason: None, path_length: Some(len) });
                }
                Err(why) => {
                    candidates.push(Candidate { pose, radius, valid: false, reason: Some(why), path_length: None })
                }
            }
        }
        if let Some((path_length, pose)) = best {
            return Ok(Approach { pose, radius, path_length, candidates });
        }
        let next = radius + cfg.widen_step;
        if cfg.widen_step <= 0.0 || next > cfg.max_radius + 1e-9 {
            break;
        }
        radius = next;
    }
    Err(ApproachError::NoneReachable {
        target,
        max_radius: cfg.max_radius.max(cfg.radius),
        reasons: candidates.into_iter().filter_map(|c| c.reason.map(|r| (c.pose, r))).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's ring (R = 1.0 m), widened in 0.25 m steps.
    fn paper() -> ApproachConfig {
        ApproachConfig { radius: 1.0, widen_step: 0.25, ..ApproachConfig::default() }
    }
    use crate::costmap::cost::LETHAL_OBSTACLE;
    use crate::costmap::GridGeometry;
    use crate::planning::{PlannerConfig, PotentialPlanner};

    const RES: f64 = 0.05;

    /// A 6 m × 6 m free costmap at 5 cm.
    fn room() -> Costmap {
        let geo = GridGeometry { size_x: 120, size_y: 120, resolution: RES, origin_x: 0.0, origin_y: 0.0 };
        Costmap::new(geo, 0).unwrap()
    }

    /// Sets every cell whose centre satisfies `f` to `cost`.
    fn paint(c: &mut Costmap, cost: u8, f: impl Fn(f64, f64) -> bool) {
        for my in 0..c.size_y() {
            for mx in 0..c.size_x() {
                let (x, y) = c.map_to_world(mx, my);
                if f(x, y) {
                    c.set_cost(mx, my, cost);
                }
            }
        }
    }

    /// The object itself: a 20 cm table under the target.
    fn table(c: &mut Costmap, t: (f64, f64)) {
        paint(c, LETHAL_OBSTACLE, |x, y| (x - t.0).abs() < 0.1 && (y - t.1).abs() < 0.1);
    }

    fn planner() -> PotentialPlanner {
        PotentialPlanner::new(PlannerConfig::navfn())
    }

    fn faces(p: &Pose2, t: (f64, f64)) {
        let want = (t.1 - p.y).atan2(t.0 - p.x);
        assert!(normalize_angle(p.yaw - want).abs() < 1e-9, "{p:?} does not face {t:?}");
    }

    #[test]
    fn quaternion_matches_eq13() {
        let q = quaternion_of_yaw(std::f64::consts::FRAC_PI_2);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q[0]).abs() < 1e-12 && q[1].abs() < 1e-12);
        assert!((q[2] - h).abs() < 1e-12 && (q[3] - h).abs() < 1e-12);
        assert_eq!(quaternion_of_yaw(0.0), [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn open_room_chooses_the_nearest_pose_at_reach_facing_the_target() {
        let t = (3.0, 3.0);
        let mut c = room();
        table(&mut c, t);
        let robot = Pose2::new(0.5, 3.0, 0.0);
        let a = approach_poses(&c, &mut planner(), robot, t, &paper()).unwrap();
        assert_eq!(a.candidates.len(), 12);
        assert!(a.candidates.iter().all(|k| k.valid && k.reason.is_none()), "{:?}", a.candidates);
        assert_eq!(a.radius, 1.0);
        assert!(((a.pose.x - t.0).hypot(a.pose.y - t.1) - 1.0).abs() < 1e-9);
        faces(&a.pose, t);
        // The candidate on the robot's side: (2, 3), facing +x.
        assert!((a.pose.x - 2.0).abs() < 1e-9 && (a.pose.y - 3.0).abs() < 1e-9, "{:?}", a.pose);
        assert!(a.pose.yaw.abs() < 1e-9);
        assert!(a.path_length > 1.4 && a.path_length < 1.7, "{}", a.path_length);
        for k in &a.candidates {
            faces(&k.pose, t);
            assert!(k.path_length.unwrap() >= a.path_length);
        }
    }

    #[test]
    fn a_wall_on_one_side_leaves_the_free_side() {
        let t = (3.0, 3.0);
        let mut c = room();
        table(&mut c, t);
        // Everything right of x = 3.5 is wall.
        paint(&mut c, LETHAL_OBSTACLE, |x, _| x > 3.5);
        let robot = Pose2::new(3.2, 0.5, 0.0);
        let a = approach_poses(&c, &mut planner(), robot, t, &paper()).unwrap();
        assert_eq!(a.radius, 1.0);
        assert!(a.pose.x < 3.3, "{:?}", a.pose);
        faces(&a.pose, t);
        // Nearest free candidate to a robot below the target: straight below it.
        assert!((a.pose.x - 3.0).abs() < 1e-9 && (a.pose.y - 2.0).abs() < 1e-9, "{:?}", a.pose);
        let blocked: Vec<&Candidate> = a.candidates.iter().filter(|k| !k.valid).collect();
        assert_eq!(blocked.len(), 5, "{:?}", a.candidates);
        for k in &blocked {
            assert!(k.pose.x > 3.3, "{:?}", k.pose);
            assert!(matches!(k.reason, Some(Rejection::Blocked { cost: LETHAL_OBSTACLE, .. })), "{:?}", k.reason);
            assert!(k.path_length.is_none());
        }
        assert!(a.candidates.iter().filter(|k| k.valid).all(|k| k.pose.x < 3.3));
    }

    #[test]
    fn a_ring_around_the_target_makes_the_circle_widen() {
        let t = (3.0, 3.0);
        let mut c = room();
        table(&mut c, t);
        // An obstacle ring 0.8–1.25 m from the target: R = 1.0 and 1.25 are blocked, 1.5 is free.
        paint(&mut c, LETHAL_OBSTACLE, |x, y| (0.8..=1.25).contains(&(x - t.0).hypot(y - t.1)));
        let robot = Pose2::new(0.5, 0.5, 0.0);
        let a = approach_poses(&c, &mut planner(), robot, t, &paper()).unwrap();
        assert_eq!(a.radius, 1.5);
        assert!(((a.pose.x - t.0).hypot(a.pose.y - t.1) - 1.5).abs() < 1e-9);
        faces(&a.pose, t);
        assert_eq!(a.candidates.len(), 36);
        for k in &a.candidates {
            if k.radius < 1.5 {
                assert!(!k.valid && matches!(k.reason, Some(Rejection::Blocked { .. })), "{k:?}");
            } else {
                assert!(k.valid, "{k:?}");
            }
        }
        // The robot is at the lower left: the chosen pose is the 225° candidate.
        let want = (t.0 - 1.5 * std::f64::consts::FRAC_1_SQRT_2, t.1 - 1.5 * std::f64::consts::FRAC_1_SQRT_2);
        assert!((a.pose.x - want.0).hypot(a.pose.y - want.1) < 0.8, "{:?}", a.pose);
    }

    #[test]
    fn a_fully_enclosed_target_is_none_reachable() {
        let t = (3.0, 3.0);
        let mut c = room();
        table(&mut c, t);
        // A closed square wall 2.3–2.5 m (Chebyshev) from the target; the robot is outside it.
        paint(&mut c, LETHAL_OBSTACLE, |x, y| (2.3..=2.5).contains(&(x - t.0).abs().max((y - t.1).abs())));
        let robot = Pose2::new(0.2, 0.2, 0.0);
        let err = approach_poses(&c, &mut planner(), robot, t, &paper()).unwrap_err();
        match &err {
            ApproachError::NoneReachable { target, max_radius, reasons } => {
                assert_eq!(*target, t);
                assert_eq!(*max_radius, 2.0);
                // Radii 1.0, 1.25, 1.5, 1.75, 2.0 × 12 directions, all free but cut off.
                assert_eq!(reasons.len(), 60);
                assert!(reasons.iter().all(|(_, r)| matches!(r, Rejection::NoPath(PlanError::NoPath { .. }))));
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().contains("60 candidates"), "{err}");
    }

    #[test]
    fn unknown_and_off_map_cells_reject_a_candidate() {
        let mut c = room();
        paint(&mut c, NO_INFORMATION, |x, _| x < 1.0);
        assert!(matches!(disc_free(&c, 1.1, 3.0, 0.2), Err(Rejection::Unknown { .. })));
        assert!(disc_free(&c, 1.3, 3.0, 0.2).is_ok());
        assert_eq!(disc_free(&c, 5.9, 3.0, 0.2), Err(Rejection::OffMap));
        assert!(matches!(
            approach_poses(&c, &mut planner(), Pose2::default(), (f64::NAN, 0.0), &paper()),
            Err(ApproachError::BadRequest(_))
        ));
    }
}
