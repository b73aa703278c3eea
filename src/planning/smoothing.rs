//! Path smoothing as a convex QP (clarabel): for each coordinate, minimise
//! `w_s Σ (q_{i−1} − 2q_i + q_{i+1})² + w_l Σ (q_{i+1} − q_i)² + w_d Σ (q_i − p_i)²` with the ends
//! fixed and every point inside a box around its original position, the box as large as the
//! corridor allows while all the cells it touches stay below the cost bound. So the smoothed path
//! never enters a cell at or above the bound (points whose own cell is already there stay put).
//! If the solver does not report success, the raw path is returned.

use crate::costmap::Costmap;
use crate::geometry::Pose2;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use std::collections::BTreeMap;

/// Smoother settings (ferrobase parameters; smoothing is off by default, as in move_base).
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothingConfig {
    /// `smooth_path` (default: false).
    pub enabled: bool,
    /// `smooth_cost_bound`: smoothed poses stay in cells with a costmap cost below this (default: 128).
    pub cost_bound: u8,
    /// `smooth_corridor`: the farthest a pose may move, metres (default: 0.3).
    pub corridor: f64,
    /// `smooth_weight_smoothness` (default: 1.0).
    pub w_smooth: f64,
    /// `smooth_weight_length` (default: 0.2).
    pub w_length: f64,
    /// `smooth_weight_data` (default: 0.05).
    pub w_data: f64,
}

impl Default for SmoothingConfig {
    fn default() -> Self {
        Self { enabled: false, cost_bound: 128, corridor: 0.3, w_smooth: 1.0, w_length: 0.2, w_data: 0.05 }
    }
}

/// Half-width (metres) of the largest square around `p`, up to `corridor`, whose cells all cost
/// less than `bound`; 0 if `p`'s own cell does not.
fn free_box(c: &Costmap, p: Pose2, corridor: f64, bound: u8) -> f64 {
    let res = c.resolution();
    let ok = |x0: f64, y0: f64, x1: f64, y1: f64| -> bool {
        let (Some((a, b)), Some((e, f))) = (c.world_to_map(x0, y0), c.world_to_map(x1, y1)) else { return false };
        (b..=f).all(|y| (a..=e).all(|x| c.cost(x, y).is_some_and(|v| v < bound)))
    };
    let mut r = 0.0;
    let step = res / 2.0;
    while r + step <= corridor + 1e-12 {
        let t = r + step;
        if !ok(p.x - t, p.y - t, p.x + t, p.y + t) {
            break;
        }
        r = t;
    }
    if r == 0.0 && !ok(p.x, p.y, p.x, p.y) {
        return 0.0;
    }
    r
}

/// Solves one coordinate; `None` unless clarabel reports it solved.
fn solve_axis(p: &[f64], lo: &[f64], hi: &[f64], cfg: &SmoothingConfig) -> Option<Vec<f64>> {
    let n = p.len();
    // P = 2 (w_s D2ᵀD2 + w_l D1ᵀD1 + w_d I), upper triangle.
    let mut entries: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    let mut add = |i: usize, j: usize, v: f64| {
        let (r, c) = if i <= j { (i, j) } else { (j, i) };
        *entries.entry((c, r)).or_insert(0.0) += v;
    };
    for i in 0..n {
        add(i, i, 2.0 * cfg.w_data);
    }
    for i in 0..n.saturating_sub(1) {
        let w = 2.0 * cfg.w_length;
        add(i, i, w);
        add(i + 1, i + 1, w);
        add(i, i + 1, -w);
    }
    for i in 1..n.saturating_sub(1) {
        let idx = [i - 1, i, i + 1];
        let coef = [1.0, -2.0, 1.0];
        for a in 0..3 {
            for b in a..3 {
                let v = 2.0 * cfg.w_smooth * coef[a] * coef[b];
                add(idx[a], idx[b], v);
            }
        }
    }
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    let mut col = 0;
    for (&(c, r), &v) in &entries {
        while col < c {
            colptr.push(rowval.len());
            col += 1;
        }
        rowval.push(r);
        nzval.push(v);
    }
    while colptr.len() <= n {
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(n, n, colptr, rowval, nzval);
    let q: Vec<f64> = p.iter().map(|&v| -2.0 * cfg.w_data * v).collect();

    // Rows: x_0 = p_0, x_{n−1} = p_{n−1} (zero cone); x_i ≤ hi_i and −x_i ≤ −lo_i (non-negative).
    let (mut ai, mut aj, mut av, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (row, &i) in [0, n - 1].iter().enumerate() {
        ai.push(row);
        aj.push(i);
        av.push(1.0);
        b.push(p[i]);
    }
    for i in 0..n {
        ai.push(2 + 2 * i);
        aj.push(i);
        av.push(1.0);
        b.push(hi[i]);
        ai.push(3 + 2 * i);
        aj.push(i);
        av.push(-1.0);
        b.push(-lo[i]);
    }
    let am = CscMatrix::new_from_triplets(2 + 2 * n, n, ai, aj, av);
    let cones = [SupportedConeT::ZeroConeT(2), SupportedConeT::NonnegativeConeT(2 * n)];
    let settings = DefaultSettingsBuilder::default().verbose(false).max_iter(100).build().ok()?;
    let mut solver = DefaultSolver::new(&pm, &q, &am, &b, &cones, settings).ok()?;
    solver.solve();
    if solver.solution.status != SolverStatus::Solved {
        return None;
    }
    // Clamp the solver's tolerance back into the boxes.
    Some(solver.solution.x.iter().enumerate().map(|(i, &v)| v.clamp(lo[i], hi[i])).collect())
}

/// Smooths `poses` (headings are left to the orientation filter); returns the raw poses when the
/// path is too short or the QP fails.
pub fn smooth_path(c: &Costmap, poses: &[Pose2], cfg: &SmoothingConfig) -> Vec<Pose2> {
    let n = poses.len();
    if !(3..=20_000).contains(&n) {
        return poses.to_vec();
    }
    let r: Vec<f64> = poses
        .iter()
        .enumerate()
        .map(|(i, &p)| if i == 0 || i == n - 1 { 0.0 } else { free_box(c, p, cfg.corridor, cfg.cost_bound) })
        .collect();
    let xs: Vec<f64> = poses.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = poses.iter().map(|p| p.y).collect();
    let bounds = |v: &[f64], sign: f64| -> Vec<f64> { v.iter().zip(&r).map(|(&a, &ri)| a + sign * ri).collect() };
    let (Some(sx), Some(sy)) = (
        solve_axis(&xs, &bounds(&xs, -1.0), &bounds(&xs, 1.0), cfg),
        solve_axis(&ys, &bounds(&ys, -1.0), &bounds(&ys, 1.0), cfg),
    ) else {
        return poses.to_vec();
    };
    poses.iter().enumerate().map(|(i, p)| Pose2::new(sx[i], sy[i], p.yaw)).collect()
}
