//! The correlative scan matcher: an exhaustive search over a window of poses made fast by branch
//! and bound on the pooled levels of a [`LikelihoodGrid`] (Olson's correlative matching,
//! Cartographer's fast correlative matcher), then a Gauss–Newton refinement on the bilinearly
//! interpolated grid for sub-cell accuracy (Hector's matcher), whose Hessian is the match's
//! information.

use super::grid::LikelihoodGrid;
use crate::geometry::{normalize_angle, Point2, Pose2};
use nalgebra::{Matrix3, Vector3};

/// Where the matcher looks around its prior.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchWindow {
    /// Half-width in x and y, metres.
    pub linear_m: f64,
    /// Half-width in heading, radians.
    pub angular_rad: f64,
}

/// Karto's penalty for moving away from the prior: the score is multiplied by
/// `max(1 − 0.2 d²/σ_d², min_d) · max(1 − 0.2 Δθ²/σ_θ², min_θ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penalty {
    /// σ_d², m² (Karto's `distance_variance_penalty`).
    pub distance_variance: f64,
    /// σ_θ², rad² (Karto's `angle_variance_penalty`).
    pub angle_variance: f64,
    /// Floor of the distance factor (Karto's `minimum_distance_penalty`).
    pub min_distance: f64,
    /// Floor of the heading factor (Karto's `minimum_angle_penalty`).
    pub min_angle: f64,
}

impl Penalty {
    fn factor(&self, d2: f64, dth: f64) -> f64 {
        let a = (1.0 - 0.2 * d2 / self.distance_variance).max(self.min_distance);
        let b = (1.0 - 0.2 * dth * dth / self.angle_variance).max(self.min_angle);
        a * b
    }
}

/// A match: the pose, its score (mean likelihood of the points, 0..=1) and the information
/// matrix of the pose (x, y, yaw), from the refinement's Hessian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    /// The matched pose, map frame.
    pub pose: Pose2,
    /// Mean grid value of the points at that pose.
    pub score: f64,
    /// Information of (x, y, yaw).
    pub information: Matrix3<f64>,
}

struct Candidate {
    angle: usize,
    dx: i64,
    dy: i64,
    level: usize,
    bound: f64,
}

/// Best pose of `points` (robot frame) in `window` around `prior` with a score of at least
/// `min_score`, or None. Exact over the discretised window: branch and bound never prunes a
/// block whose bound could beat the best leaf found.
pub fn match_scan(
    grid: &LikelihoodGrid,
    points: &[Point2],
    prior: Pose2,
    window: SearchWindow,
    penalty: Option<Penalty>,
    min_score: f64,
) -> Option<Match> {
    let (coarse, _) = search(grid, points, prior, window, penalty, min_score)?;
    Some(refine(grid, points, coarse, window))
}

/// The branch-and-bound search alone: the best pose on the window's lattice and its
/// (penalised) score.
fn search(
    grid: &LikelihoodGrid,
    points: &[Point2],
    prior: Pose2,
    window: SearchWindow,
    penalty: Option<Penalty>,
    min_score: f64,
) -> Option<(Pose2, f64)> {
    if points.is_empty() {
        return None;
    }
    let res = grid.resolution();
    let reach = points.iter().map(|p| p.x.hypot(p.y)).fold(0.0, f64::max).max(res);
    let dth = (1.0 - res * res / (2.0 * reach * reach)).clamp(-1.0, 1.0).acos().clamp(0.002, 0.05);
    let n_ang = (window.angular_rad / dth).ceil() as i64;
    let n_lin = (window.linear_m / res).ceil() as i64;
    let angles: Vec<f64> = (-n_ang..=n_ang).map(|k| prior.yaw + k as f64 * dth).collect();
    // Every point's cell at each angle with the prior's position.
    let cells: Vec<Vec<(i64, i64)>> = angles
        .iter()
        .map(|&a| {
            let p = Pose2::new(prior.x, prior.y, a);
            points
                .iter()
                .map(|&q| {
                    let w = p.transform_point(q);
                    grid.cell(w.x, w.y)
                })
                .collect()
        })
        .collect();
    let n = points.len() as f64;
    let bound = |angle: usize, dx: i64, dy: i64, level: usize| -> f64 {
        let s: f64 = cells[angle].iter().map(|&(x, y)| f64::from(grid.at(level, x + dx, y + dy))).sum();
        s / n
    };
    let span = (2 * n_lin + 1) as u64;
    let top = (64 - span.leading_zeros() as usize).min(grid.depth());
    let block = 1i64 << top;
    let mut roots = Vec::new();
    for a in 0..angles.len() {
        let mut dx = -n_lin;
        while dx <= n_lin {
            let mut dy = -n_lin;
            while dy <= n_lin {
                roots.push(Candidate { angle: a, dx, dy, level: top, bound: bound(a, dx, dy, top) });
                dy += block;
            }
            dx += block;
        }
    }
    let leaf_score = |c: &Candidate| -> f64 {
        let raw = c.bound;
        match penalty {
            Some(p) => {
                let (x, y) = (c.dx as f64 * res, c.dy as f64 * res);
                raw * p.factor(x * x + y * y, angles[c.angle] - prior.yaw)
            }
            None => raw,
        }
    };
    let mut best: Option<(f64, usize, i64, i64)> = None;
    let mut best_score = min_score;
    let mut stack: Vec<Vec<Candidate>> = Vec::new();
    // Each level ascending, so the best candidate is popped from the end.
    roots.sort_by(|a, b| a.bound.total_cmp(&b.bound));
    stack.push(roots);
    // Depth first, each level's children best first.
    while let Some(level) = stack.last_mut() {
        let Some(c) = level.pop() else {
            stack.pop();
            continue;
        };
        if c.bound <= best_score {
            stack.pop();
            continue;
        }
        if c.level == 0 {
            let s = leaf_score(&c);
            if s > best_score && c.dx.abs() <= n_lin && c.dy.abs() <= n_lin {
                best_score = s;
                best = Some((s, c.angle, c.dx, c.dy));
            }
            continue;
        }
        let half = 1i64 << (c.level - 1);
        let mut children = Vec::with_capacity(4);
        for (ox, oy) in [(0, 0), (half, 0), (0, half), (half, half)] {
            let (dx, dy) = (c.dx + ox, c.dy + oy);
            if dx > n_lin || dy > n_lin {
                continue;
            }
            children.push(Candidate {
                angle: c.angle,
                dx,
                dy,
                level: c.level - 1,
                bound: bound(c.angle, dx, dy, c.level - 1),
            });
        }
        children.sort_by(|a, b| a.bound.total_cmp(&b.bound));
        stack.push(children);
    }
    let (s, a, dx, dy) = best?;
    Some((Pose2::new(prior.x + dx as f64 * res, prior.y + dy as f64 * res, normalize_angle(angles[a])), s))
}

/// Gauss–Newton on Σ(1 − M(T·p))² from `start`, damped, kept within a cell of `start`; the score
/// is the mean interpolated grid value at the refined pose.
pub fn refine(grid: &LikelihoodGrid, points: &[Point2], start: Pose2, window: SearchWindow) -> Match {
    let cost_and_normal = |pose: Pose2| -> (f64, Matrix3<f64>, Vector3<f64>) {
        let (s, c) = pose.yaw.sin_cos();
        let mut h = Matrix3::zeros();
        let mut g = Vector3::zeros();
        let mut cost = 0.0;
        for &p in points {
            let q = pose.transform_point(p);
            let (v, [gx, gy]) = grid.interpolate(q.x, q.y);
            let r = 1.0 - v;
            let dq_dth = (-s * p.x - c * p.y, c * p.x - s * p.y);
            let j = Vector3::new(-gx, -gy, -(gx * dq_dth.0 + gy * dq_dth.1));
            h += j * j.transpose();
            g += j * r;
            cost += r * r;
        }
        (cost, h, g)
    };
    let mut pose = start;
    let (mut cost, mut h, mut g) = cost_and_normal(pose);
    let mut lambda = 1e-3;
    let limit = grid.resolution();
    for _ in 0..20 {
        let damped = h + Matrix3::from_diagonal(&(h.diagonal() * lambda + Vector3::repeat(1e-9)));
        let Some(step) = damped.lu().solve(&(-g)) else { break };
        let next = Pose2::new(pose.x + step[0], pose.y + step[1], normalize_angle(pose.yaw + step[2]));
        let moved = (next.x - start.x).abs().max((next.y - start.y).abs());
        if moved > limit || normalize_angle(next.yaw - start.yaw).abs() > window.angular_rad.max(0.05) {
            lambda *= 10.0;
            continue;
        }
        let (c2, h2, g2) = cost_and_normal(next);
        if c2 < cost {
            let small = step.norm() < 1e-6;
            (pose, cost, h, g) = (next, c2, h2, g2);
            lambda = (lambda * 0.3).max(1e-6);
            if small {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e4 {
                break;
            }
        }
    }
    let sum: f64 = points
        .iter()
        .map(|&p| {
            let q = pose.transform_point(p);
            grid.interpolate(q.x, q.y).0
        })
        .sum();
    Match { pose, score: sum / points.len() as f64, information: h }
}

/// Karto's response covariance around a match: the score at offsets within `radius_m` (steps of
/// `step_m`) and headings within `radius_rad`, weighted by how near each comes to the best —
/// wide where the map cannot tell positions apart (along a featureless corridor), tight at a
/// corner. Variances are floored at (1 cm)² and (0.003 rad)².
pub fn response_covariance(
    grid: &LikelihoodGrid,
    points: &[Point2],
    pose: Pose2,
    radius_m: f64,
    step_m: f64,
    radius_rad: f64,
) -> Matrix3<f64> {
    let score = |p: Pose2| -> f64 {
        let sum: f64 = points
            .iter()
            .map(|&q| {
                let w = p.transform_point(q);
                grid.interpolate(w.x, w.y).0
            })
            .sum();
        sum / points.len().max(1) as f64
    };
    let best = score(pose).max(1e-9);
    let weight = |s: f64| ((s - 0.9 * best) / (0.1 * best)).max(0.0).powi(2);
    let n = (radius_m / step_m).round() as i64;
    let (mut sw, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0);
    for iy in -n..=n {
        for ix in -n..=n {
            let (dx, dy) = (ix as f64 * step_m, iy as f64 * step_m);
            let w = weight(score(Pose2::new(pose.x + dx, pose.y + dy, pose.yaw)));
            (sw, sxx, sxy, syy) = (sw + w, sxx + w * dx * dx, sxy + w * dx * dy, syy + w * dy * dy);
        }
    }
    let (mut tw, mut tt) = (0.0, 0.0);
    let m = 10;
    for k in -m..=m {
        let d = k as f64 * radius_rad / m as f64;
        let w = weight(score(Pose2::new(pose.x, pose.y, pose.yaw + d)));
        (tw, tt) = (tw + w, tt + w * d * d);
    }
    let sw = sw.max(1e-12);
    let tw = tw.max(1e-12);
    Matrix3::new(sxx / sw + 1e-4, sxy / sw, 0.0, sxy / sw, syy / sw + 1e-4, 0.0, 0.0, 0.0, tt / tw + 9e-6)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapping::testing::room_scan;

    #[test]
    fn a_known_offset_is_recovered() {
        let truth = Pose2::new(0.0, 0.0, 0.0);
        let map: Vec<Point2> = room_scan(truth).iter().map(|&p| truth.transform_point(p)).collect();
        let grid = LikelihoodGrid::new(&super::super::grid::densify(&map, 0.3, 0.02), 0.02, 0.03, 0.6, 5);
        let moved = Pose2::new(0.23, -0.17, 0.12);
        let scan = room_scan(moved);
        // The prior is the origin: the matcher must find the offset on its own.
        let w = SearchWindow { linear_m: 0.4, angular_rad: 0.2 };
        let m = match_scan(&grid, &scan, Pose2::default(), w, None, 0.3).expect("a match");
        assert!((m.pose.x - moved.x).abs() < 0.01, "{m:?}");
        assert!((m.pose.y - moved.y).abs() < 0.01, "{m:?}");
        assert!((m.pose.yaw - moved.yaw).abs() < 0.005, "{m:?}");
        assert!(m.score > 0.8);
        // Information is positive definite: a room constrains every direction.
        assert!(m.information.symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn branch_and_bound_equals_brute_force() {
        let map: Vec<Point2> = room_scan(Pose2::default());
        let grid = LikelihoodGrid::new(&map, 0.05, 0.05, 0.5, 4);
        let scan = room_scan(Pose2::new(-0.12, 0.08, -0.05));
        let w = SearchWindow { linear_m: 0.3, angular_rad: 0.1 };
        let (_, bb) = search(&grid, &scan, Pose2::default(), w, None, 0.0).unwrap();
        // brute force over the same discretisation, before refinement
        let reach = scan.iter().map(|p| p.x.hypot(p.y)).fold(0.0, f64::max);
        let dth = (1.0 - 0.0025 / (2.0 * reach * reach)).acos().clamp(0.002, 0.05);
        let (n_ang, n_lin) = ((0.1 / dth).ceil() as i64, 6);
        let mut best = (0.0, Pose2::default());
        for k in -n_ang..=n_ang {
            for dx in -n_lin..=n_lin {
                for dy in -n_lin..=n_lin {
                    let p = Pose2::new(dx as f64 * 0.05, dy as f64 * 0.05, k as f64 * dth);
                    let s = grid.score(&scan, p);
                    if s > best.0 {
                        best = (s, p);
                    }
                }
            }
        }
        assert!((bb - best.0).abs() < 1e-9, "b&b {bb} != brute force {}", best.0);
    }

    #[test]
    fn a_corridor_is_uncertain_along_its_length_only() {
        // two long parallel walls along x
        let walls: Vec<Point2> = (0..400)
            .flat_map(|i| [Point2::new(-10.0 + i as f64 * 0.05, -1.0), Point2::new(-10.0 + i as f64 * 0.05, 1.0)])
            .collect();
        let grid = LikelihoodGrid::new(&walls, 0.02, 0.03, 0.5, 0);
        let scan: Vec<Point2> = (0..80)
            .flat_map(|i| [Point2::new(-2.0 + i as f64 * 0.05, -1.0), Point2::new(-2.0 + i as f64 * 0.05, 1.0)])
            .collect();
        let c = response_covariance(&grid, &scan, Pose2::default(), 0.3, 0.03, 0.05);
        assert!(c[(0, 0)].sqrt() > 0.1, "along: {c}");
        assert!(c[(1, 1)].sqrt() < 0.03, "across: {c}");
        let room = LikelihoodGrid::new(
            &super::super::grid::densify(&room_scan(Pose2::default()), 0.3, 0.02),
            0.02,
            0.03,
            0.5,
            0,
        );
        let c = response_covariance(&room, &room_scan(Pose2::default()), Pose2::default(), 0.3, 0.03, 0.05);
        assert!(c[(0, 0)].sqrt() < 0.03 && c[(1, 1)].sqrt() < 0.03, "room: {c}");
    }

    #[test]
    fn nothing_is_found_below_the_minimum_score() {
        let grid = LikelihoodGrid::new(&room_scan(Pose2::default()), 0.05, 0.05, 0.5, 4);
        let far: Vec<Point2> = (0..50).map(|i| Point2::new(20.0 + i as f64 * 0.1, 20.0)).collect();
        let w = SearchWindow { linear_m: 0.3, angular_rad: 0.1 };
        assert!(match_scan(&grid, &far, Pose2::default(), w, None, 0.1).is_none());
    }
}
