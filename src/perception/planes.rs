//! Support surfaces from a depth cloud: the floor, table and counter tops as planes fitted by
//! RANSAC (MSAC scoring) with a normal prior (the plane's normal within `max_tilt_rad` of the map's `+z`), one
//! after another on the points the earlier planes did not take, each refined by least squares
//! (`z = a·x + b·y + c`) on its inliers. Seeded: the same cloud and seed give the same planes.

use nalgebra::{Matrix3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Settings of the plane search.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneConfig {
    /// Largest angle between a support's normal and the map's `+z`, radians (default: 0.06).
    pub max_tilt_rad: f64,
    /// Inlier distance to the plane, metres (default: 0.02).
    pub inlier_m: f64,
    /// RANSAC hypotheses per plane (default: 160).
    pub iterations: usize,
    /// Planes sought at most (default: 4).
    pub max_planes: usize,
    /// Fewest inliers a support needs (default: 150).
    pub min_inliers: usize,
    /// Seed of the sampling (default: 7).
    pub seed: u64,
}

impl Default for PlaneConfig {
    fn default() -> Self {
        Self { max_tilt_rad: 0.06, inlier_m: 0.02, iterations: 160, max_planes: 4, min_inliers: 150, seed: 7 }
    }
}

/// A support plane `n · p = d` (`n` unit, `n.z > 0`), map frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    /// Unit normal, pointing up.
    pub normal: Vector3<f64>,
    /// Offset: `n · p = d` on the plane.
    pub d: f64,
    /// Indices (into the cloud given) of its inliers.
    pub inliers: Vec<usize>,
}

impl Plane {
    /// Signed height of `p` above the plane, metres.
    pub fn height(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) - self.d
    }

    /// The plane's height at `(x, y)` (where its vertical through `(x, y)` meets it).
    pub fn z_at(&self, x: f64, y: f64) -> f64 {
        (self.d - self.normal.x * x - self.normal.y * y) / self.normal.z
    }
}

/// The plane through three points, normal up; `None` when they are (nearly) collinear.
fn plane_through(a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> Option<(Vector3<f64>, f64)> {
    let n = (b - a).cross(&(c - a));
    let len = n.norm();
    if len.is_nan() || len <= 1e-9 {
        return None;
    }
    let n = if n.z < 0.0 { -n / len } else { n / len };
    Some((n, n.dot(&a.coords)))
}

/// Least squares `z = a·x + b·y + c` on the given points; `None` when degenerate.
fn refine(points: &[Point3<f64>], idx: &[usize]) -> Option<(Vector3<f64>, f64)> {
    let mut m = Matrix3::zeros();
    let mut r = Vector3::zeros();
    for &i in idx {
        let p = points[i];
        let v = Vector3::new(p.x, p.y, 1.0);
        m += v * v.transpose();
        r += v * p.z;
    }
    let s = m.lu().solve(&r)?;
    let n = Vector3::new(-s.x, -s.y, 1.0);
    let len = n.norm();
    (len.is_finite() && s.z.is_finite()).then(|| (n / len, s.z / len))
}

/// Support planes of a map-frame cloud, most inliers first. Non-finite points are never inliers.
pub fn fit_supports(points: &[Point3<f64>], cfg: &PlaneConfig) -> Vec<Plane> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut free: Vec<usize> = (0..points.len()).filter(|&i| points[i].coords.iter().all(|v| v.is_finite())).collect();
    let cos_tilt = cfg.max_tilt_rad.cos();
    let mut out = Vec::new();
    let mut misses = 0;
    while out.len() < cfg.max_planes && free.len() >= cfg.min_inliers.max(3) && misses < 3 {
        // Hypotheses are scored on a subsample, the winner on every free point.
        let step = (free.len() / 4000).max(1);
        let mut best: Option<((Vector3<f64>, f64), f64)> = None;
        for _ in 0..cfg.iterations {
            // Local sampling: the cloud comes in raster order, so points close in the list are
            // close in the image and likely on one surface (three points drawn from the whole
            // cloud rarely are when the surface is a small part of it).
            let ia = rng.gen_range(0..free.len());
            let near = |rng: &mut ChaCha8Rng, lo: usize, hi: usize| free[(ia + rng.gen_range(lo..hi)) % free.len()];
            let (a, b, c) = (points[free[ia]], points[near(&mut rng, 3, 40)], points[near(&mut rng, 150, 600)]);
            let Some((n, d)) = plane_through(&a, &b, &c) else { continue };
            if n.z < cos_tilt {
                continue; // the normal prior: only near-horizontal planes support objects
            }
            // MSAC: inliers weighted by how well they fit, so a plane tilted to take in a row of
            // wall points beside a table loses to the table's own flat one.
            let t2 = cfg.inlier_m * cfg.inlier_m;
            let score: f64 = free
                .iter()
                .step_by(step)
                .map(|&i| {
                    let r = n.dot(&points[i].coords) - d;
                    (1.0 - r * r / t2).max(0.0)
                })
                .sum();
            if best.as_ref().map_or(true, |b| score > b.1) {
                best = Some(((n, d), score));
            }
        }
        let Some(((n, d), _)) = best else {
            misses += 1;
            continue;
        };
        let inliers = |n: &Vector3<f64>, d: f64| -> Vec<usize> {
            free.iter().copied().filter(|&i| (n.dot(&points[i].coords) - d).abs() < cfg.inlier_m).collect()
        };
        let mut idx = inliers(&n, d);
        let (mut n, mut d) = (n, d);
        if let Some((rn, rd)) = refine(points, &idx) {
            if rn.z >= cos_tilt {
                (n, d) = (rn, rd);
                idx = inliers(&n, d);
            }
        }
        if idx.len() < cfg.min_inliers {
            misses += 1;
            continue;
        }
        let taken: std::collections::HashSet<usize> = idx.iter().copied().collect();
        free.retain(|i| !taken.contains(i));
        out.push(Plane { normal: n, d, inliers: idx });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(z: f64, x0: f64, x1: f64, y0: f64, y1: f64, step: f64) -> Vec<Point3<f64>> {
        let mut v = Vec::new();
        let mut x = x0;
        while x < x1 {
            let mut y = y0;
            while y < y1 {
                v.push(Point3::new(x, y, z));
                y += step;
            }
            x += step;
        }
        v
    }

    #[test]
    fn finds_floor_and_table_and_ignores_a_wall() {
        let mut pts = grid(0.0, 0.0, 3.0, 0.0, 3.0, 0.05); // floor, 3600 points
        pts.extend(grid(0.75, 1.0, 2.0, 1.0, 1.6, 0.03)); // table top
        for i in 0..60 {
            for k in 0..40 {
                pts.push(Point3::new(3.0, i as f64 * 0.05, 0.025 + k as f64 * 0.05));
                // a wall, rows between the planes
            }
        }
        pts.push(Point3::new(f64::NAN, 0.0, 0.0));
        let planes = fit_supports(&pts, &PlaneConfig::default());
        assert!(planes.len() >= 2, "{} planes", planes.len());
        assert!(planes[0].z_at(1.0, 1.0).abs() < 0.01, "floor at {}", planes[0].z_at(1.0, 1.0));
        assert!((planes[1].z_at(1.5, 1.3) - 0.75).abs() < 0.01, "table at {}", planes[1].z_at(1.5, 1.3));
        for p in &planes {
            assert!(p.normal.z > 0.98, "tilted support {:?}", p.normal);
            let wall = p.inliers.iter().filter(|&&i| pts[i].x >= 3.0).count();
            assert!(wall == 0, "{wall} wall points taken by {:?} {} ({} inliers)", p.normal, p.d, p.inliers.len());
        }
    }

    #[test]
    fn a_cloud_without_horizontal_surfaces_gives_no_support() {
        let mut pts = Vec::new();
        for i in 0..80 {
            for k in 0..40 {
                pts.push(Point3::new(2.0, i as f64 * 0.03, k as f64 * 0.03));
            }
        }
        assert!(fit_supports(&pts, &PlaneConfig::default()).is_empty());
        assert!(fit_supports(&[], &PlaneConfig::default()).is_empty());
    }
}
