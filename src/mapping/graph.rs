//! The pose graph and its sparse nonlinear least-squares back end: nodes are keyframe poses,
//! edges relative-pose measurements with an information matrix (g2o's SE(2) edge: the error is
//! `t2v(Z⁻¹ · X_i⁻¹ · X_j)`). Levenberg–Marquardt on the normal equations, assembled sparse and
//! solved by nalgebra-sparse's sparse Cholesky; the first node is held fixed (it anchors the map
//! frame). Loop edges may carry a Huber kernel so one wrong edge cannot drag the whole graph.

use crate::geometry::{normalize_angle, Pose2};
use nalgebra::{DMatrix, Matrix3, Vector3};
use nalgebra_sparse::{factorization::CscCholesky, CooMatrix, CscMatrix};

/// What an edge came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum EdgeKind {
    /// Wheel odometry between consecutive keyframes.
    Odometry,
    /// A scan match between consecutive keyframes.
    Sequential,
    /// A loop closure against an older part of the map.
    Loop,
}

/// A relative-pose measurement of node `to` seen from node `from`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// The observing node.
    pub from: usize,
    /// The observed node.
    pub to: usize,
    /// `to` in `from`'s frame.
    pub measurement: Pose2,
    /// Information of (x, y, yaw).
    pub information: Matrix3<f64>,
    /// Where it came from.
    pub kind: EdgeKind,
    /// Huber threshold on the edge's Mahalanobis norm (None: plain least squares).
    pub huber: Option<f64>,
}

/// How an optimisation went.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct OptimizeReport {
    /// Iterations run.
    pub iterations: usize,
    /// Σ eᵀΩe before.
    pub initial_chi2: f64,
    /// Σ eᵀΩe after.
    pub final_chi2: f64,
}

/// Keyframe poses and the measurements between them.
#[derive(Debug, Clone, Default)]
pub struct PoseGraph {
    /// Node poses, map frame.
    pub nodes: Vec<Pose2>,
    /// Edges.
    pub edges: Vec<Edge>,
}

/// Error of `e` at `nodes`, with its Jacobians in `from` and `to`.
fn linearise(e: &Edge, xi: Pose2, xj: Pose2) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let (si, ci) = xi.yaw.sin_cos();
    let (sz, cz) = e.measurement.yaw.sin_cos();
    let (dx, dy) = (xj.x - xi.x, xj.y - xi.y);
    // R_iᵀ (t_j − t_i)
    let (lx, ly) = (ci * dx + si * dy, -si * dx + ci * dy);
    let (ex, ey) = (lx - e.measurement.x, ly - e.measurement.y);
    let err = Vector3::new(cz * ex + sz * ey, -sz * ex + cz * ey, normalize_angle(xj.yaw - xi.yaw - e.measurement.yaw));
    // d(R_iᵀ (t_j − t_i))/dθ_i
    let (dlx, dly) = (-si * dx + ci * dy, -ci * dx - si * dy);
    let rz = |a: f64, b: f64| (cz * a + sz * b, -sz * a + cz * b);
    let (c00, c10) = rz(-ci, si); // column of −R_iᵀ for x
    let (c01, c11) = rz(-si, -ci); // column for y
    let (t0, t1) = rz(dlx, dly);
    let a = Matrix3::new(c00, c01, t0, c10, c11, t1, 0.0, 0.0, -1.0);
    let b = Matrix3::new(-c00, -c01, 0.0, -c10, -c11, 0.0, 0.0, 0.0, 1.0);
    (err, a, b)
}

/// A fill-reducing elimination order of the free nodes 1..n (greedy minimum degree on the node
/// graph, eliminated nodes' neighbours joined): with loop closures across the building the
/// chronological order fills the factor between the ends of every loop. Returns, per node, its
/// position in the order (node 0, fixed, has none and gets `usize::MAX`).
fn min_degree_order(n: usize, edges: &[Edge]) -> Vec<usize> {
    use std::collections::{BTreeSet, HashSet};
    let mut adj: Vec<HashSet<usize>> = vec![HashSet::new(); n];
    for e in edges {
        if e.from != e.to && e.from != 0 && e.to != 0 {
            adj[e.from].insert(e.to);
            adj[e.to].insert(e.from);
        }
    }
    let mut queue: BTreeSet<(usize, usize)> = (1..n).map(|i| (adj[i].len(), i)).collect();
    let mut position = vec![usize::MAX; n];
    let mut next = 0;
    while let Some((_, v)) = queue.pop_first() {
        position[v] = next;
        next += 1;
        let nb: Vec<usize> = adj[v].drain().collect();
        for &a in &nb {
            queue.remove(&(adj[a].len(), a));
            adj[a].remove(&v);
        }
        for (i, &a) in nb.iter().enumerate() {
            for &b in &nb[i + 1..] {
                adj[a].insert(b);
                adj[b].insert(a);
            }
        }
        for &a in &nb {
            queue.insert((adj[a].len(), a));
        }
    }
    position
}

impl PoseGraph {
    /// Adds a node; returns its index.
    pub fn add_node(&mut self, pose: Pose2) -> usize {
        self.nodes.push(pose);
        self.nodes.len() - 1
    }

    /// Adds an edge; returns its index.
    pub fn add_edge(&mut self, e: Edge) -> usize {
        self.edges.push(e);
        self.edges.len() - 1
    }

    /// eᵀΩe of edge `k` at the current poses.
    pub fn edge_chi2(&self, k: usize) -> f64 {
        let e = &self.edges[k];
        let (err, _, _) = linearise(e, self.nodes[e.from], self.nodes[e.to]);
        (err.transpose() * e.information * err)[0]
    }

    /// Total cost at `nodes`, robust kernels applied.
    fn cost(&self, nodes: &[Pose2]) -> f64 {
        self.edges
            .iter()
            .map(|e| {
                let (err, _, _) = linearise(e, nodes[e.from], nodes[e.to]);
                let c = (err.transpose() * e.information * err)[0];
                match e.huber {
                    Some(k) if c > k * k => 2.0 * k * c.sqrt() - k * k,
                    _ => c,
                }
            })
            .sum()
    }

    /// Levenberg–Marquardt for at most `max_iterations`, node 0 fixed.
    pub fn optimize(&mut self, max_iterations: usize) -> OptimizeReport {
        let n = self.nodes.len();
        let initial = self.cost(&self.nodes);
        let mut report = OptimizeReport { iterations: 0, initial_chi2: initial, final_chi2: initial };
        if n < 2 || self.edges.is_empty() {
            return report;
        }
        let dim = 3 * (n - 1);
        let order = min_degree_order(n, &self.edges);
        let mut lambda = 1e-4;
        let mut cost = initial;
        for _ in 0..max_iterations {
            report.iterations += 1;
            let mut coo = CooMatrix::new(dim, dim);
            let mut g = DMatrix::<f64>::zeros(dim, 1);
            let mut diag = vec![0.0; dim];
            for e in &self.edges {
                let (err, a, b) = linearise(e, self.nodes[e.from], self.nodes[e.to]);
                let c = (err.transpose() * e.information * err)[0];
                let w = match e.huber {
                    Some(k) if c > k * k => k / c.sqrt(),
                    _ => 1.0,
                };
                let omega = e.information * w;
                let blocks = [(e.from, a), (e.to, b)];
                for &(i, ji) in &blocks {
                    if i == 0 {
                        continue;
                    }
                    let gi = ji.transpose() * omega * err;
                    let bi = 3 * order[i];
                    for r in 0..3 {
                        g[(bi + r, 0)] -= gi[r];
                    }
                    for &(j, jj) in &blocks {
                        if j == 0 {
                            continue;
                        }
                        let h = ji.transpose() * omega * jj;
                        coo.push_matrix(bi, 3 * order[j], &h);
                        if i == j {
                            for r in 0..3 {
                                diag[bi + r] += h[(r, r)];
                            }
                        }
                    }
                }
            }
            // A node no edge constrains would make the system singular: a tiny prior holds it.
            for (k, d) in diag.iter().enumerate() {
                coo.push(k, k, lambda * d.max(1e-6) + 1e-9);
            }
            let h = CscMatrix::from(&coo);
            let Ok(chol) = CscCholesky::factor(&h) else {
                lambda *= 10.0;
                continue;
            };
            let dx = chol.solve(&g);
            let mut trial = self.nodes.clone();
            for (i, p) in trial.iter_mut().enumerate().skip(1) {
                let k = 3 * order[i];
                *p = Pose2::new(p.x + dx[(k, 0)], p.y + dx[(k + 1, 0)], normalize_angle(p.yaw + dx[(k + 2, 0)]));
            }
            let c = self.cost(&trial);
            if c < cost {
                let gain = (cost - c) / cost.max(1e-12);
                self.nodes = trial;
                cost = c;
                lambda = (lambda * 0.2).max(1e-9);
                if gain < 1e-6 {
                    break;
                }
            } else {
                lambda *= 10.0;
                if lambda > 1e6 {
                    break;
                }
            }
        }
        report.final_chi2 = cost;
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn info(sxy: f64, sth: f64) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(1.0 / (sxy * sxy), 1.0 / (sxy * sxy), 1.0 / (sth * sth)))
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let e = Edge {
            from: 0,
            to: 1,
            measurement: Pose2::new(0.4, -0.2, 0.3),
            information: Matrix3::identity(),
            kind: EdgeKind::Odometry,
            huber: None,
        };
        let (xi, xj) = (Pose2::new(1.0, 2.0, 0.5), Pose2::new(1.3, 2.4, 1.1));
        let (e0, a, b) = linearise(&e, xi, xj);
        let h = 1e-6;
        for k in 0..3 {
            let bump = |p: Pose2| {
                let mut v = [p.x, p.y, p.yaw];
                v[k] += h;
                Pose2::new(v[0], v[1], v[2])
            };
            let (ei, _, _) = linearise(&e, bump(xi), xj);
            let (ej, _, _) = linearise(&e, xi, bump(xj));
            for r in 0..3 {
                assert!(((ei[r] - e0[r]) / h - a[(r, k)]).abs() < 1e-5, "A[{r},{k}]");
                assert!(((ej[r] - e0[r]) / h - b[(r, k)]).abs() < 1e-5, "B[{r},{k}]");
            }
        }
    }

    /// A 4 × 4 m square driven twice with drifting odometry, closed by loop edges from the true
    /// relative poses: the optimised poses lie within 5 cm and 0.02 rad of the truth, the odometry
    /// alone is much further off.
    #[test]
    fn a_square_loop_with_drift_closes() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut truth = vec![Pose2::default()];
        for lap in 0..2 {
            for side in 0..4 {
                for step in 0..8 {
                    let last = *truth.last().unwrap();
                    let turn = if step == 7 { std::f64::consts::FRAC_PI_2 } else { 0.0 };
                    truth.push(last.compose(&Pose2::new(0.5, 0.0, turn)));
                    let _ = (lap, side);
                }
            }
        }
        let mut g = PoseGraph::default();
        let mut odom = Pose2::default();
        g.add_node(odom);
        for i in 1..truth.len() {
            let rel = truth[i - 1].between(&truth[i]);
            // a steady heading bias plus noise: the drift that makes the square not close
            let noisy = Pose2::new(
                rel.x + 0.003 * crate::sampling::gaussian(&mut rng),
                rel.y + 0.003 * crate::sampling::gaussian(&mut rng),
                rel.yaw + 0.01 + 0.005 * crate::sampling::gaussian(&mut rng),
            );
            odom = odom.compose(&noisy);
            g.add_node(odom);
            g.add_edge(Edge {
                from: i - 1,
                to: i,
                measurement: noisy,
                information: info(0.02, 0.01),
                kind: EdgeKind::Odometry,
                huber: None,
            });
        }
        let before = (truth.last().unwrap().x - g.nodes.last().unwrap().x)
            .hypot(truth.last().unwrap().y - g.nodes.last().unwrap().y);
        // Loop edges: each node of the second lap to the same corner of the first.
        for i in 32..truth.len() {
            g.add_edge(Edge {
                from: i - 32,
                to: i,
                measurement: truth[i - 32].between(&truth[i]),
                information: info(0.01, 0.005),
                kind: EdgeKind::Loop,
                huber: Some(3.0),
            });
        }
        let r = g.optimize(20);
        assert!(r.final_chi2 < r.initial_chi2 / 10.0, "{r:?}");
        let worst = truth.iter().zip(&g.nodes).map(|(t, p)| (t.x - p.x).hypot(t.y - p.y)).fold(0.0, f64::max);
        let worst_yaw =
            truth.iter().zip(&g.nodes).map(|(t, p)| normalize_angle(t.yaw - p.yaw).abs()).fold(0.0, f64::max);
        assert!(before > 0.5, "the drift is visible before the loop closes: {before}");
        assert!(worst < 0.05, "worst position error after closing {worst}, {r:?}");
        assert!(worst_yaw < 0.02, "worst heading error after closing {worst_yaw}");
    }

    #[test]
    fn a_wrong_loop_edge_under_huber_moves_the_graph_less() {
        let mut g = PoseGraph::default();
        for i in 0..10 {
            g.add_node(Pose2::new(i as f64, 0.0, 0.0));
        }
        for i in 1..10 {
            g.add_edge(Edge {
                from: i - 1,
                to: i,
                measurement: Pose2::new(1.0, 0.0, 0.0),
                information: info(0.02, 0.01),
                kind: EdgeKind::Odometry,
                huber: None,
            });
        }
        let wrong = Edge {
            from: 0,
            to: 9,
            measurement: Pose2::new(9.0, 2.0, 0.0),
            information: info(0.02, 0.01),
            kind: EdgeKind::Loop,
            huber: None,
        };
        let mut plain = g.clone();
        plain.add_edge(wrong);
        plain.optimize(20);
        let mut robust = g.clone();
        robust.add_edge(Edge { huber: Some(1.0), ..wrong });
        robust.optimize(20);
        assert!(robust.nodes[9].y.abs() < plain.nodes[9].y.abs());
        assert!(plain.nodes[9].y > 0.5);
    }
}
