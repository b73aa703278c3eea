//! The likelihood grid scans are matched against: every cell holds exp(−d²/2σ²) for the distance d
//! from its centre to the nearest map point (Karto's smeared grid, Cartographer's probability grid),
//! and a stack of max-pooled copies — level k holds the maximum over the 2^k × 2^k cells from a
//! cell up and to the right — which bound the score of a whole block of offsets at once for
//! branch and bound (Cartographer's precomputation grids).

use crate::geometry::{Point2, Pose2};

/// A smeared grid of map points with its max-pooled levels.
#[derive(Debug, Clone)]
pub struct LikelihoodGrid {
    res: f64,
    ox: f64,
    oy: f64,
    w: usize,
    h: usize,
    levels: Vec<Vec<f32>>,
}

/// `points` (one scan's hits in beam order) with points added along each gap between neighbours
/// shorter than `max_gap`, at most `step` apart: a wall seen at a grazing angle or far away is
/// then a line in the grid, not a row of dots a few smear widths apart.
pub fn densify(points: &[Point2], max_gap: f64, step: f64) -> Vec<Point2> {
    let mut out = Vec::with_capacity(points.len() * 2);
    for (i, &p) in points.iter().enumerate() {
        out.push(p);
        if let Some(&q) = points.get(i + 1) {
            let d = (q.x - p.x).hypot(q.y - p.y);
            if d > step && d <= max_gap {
                let n = (d / step).ceil() as usize;
                for k in 1..n {
                    let t = k as f64 / n as f64;
                    out.push(Point2::new(p.x + (q.x - p.x) * t, p.y + (q.y - p.y) * t));
                }
            }
        }
    }
    out
}

impl LikelihoodGrid {
    /// The grid of `points` (map frame): cells of `res` metres, smear `sigma` metres, `margin`
    /// metres of room around the points for scans to be moved into, and `depth` pooled levels.
    pub fn new(points: &[Point2], res: f64, sigma: f64, margin: f64, depth: usize) -> Self {
        let kernel = (3.0 * sigma / res).ceil() as i64;
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in points {
            (x0, y0, x1, y1) = (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y));
        }
        if points.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        // Zeros on the low side for at least a level's block, so a pooled look-up left of or
        // below the grid (returned as 0) is a true bound.
        let pad = (1usize << depth) as f64 * res + margin + (kernel + 1) as f64 * res;
        let (ox, oy) = (x0 - pad, y0 - pad);
        let w = ((x1 + pad - ox) / res).ceil() as usize + 1;
        let h = ((y1 + pad - oy) / res).ceil() as usize + 1;
        let mut fine = vec![0f32; w * h];
        let two_s2 = 2.0 * sigma * sigma;
        // The kernel is separable: exp(−(dx² + dy²)/2σ²) = exp(−dx²/2σ²)·exp(−dy²/2σ²).
        let side = (2 * kernel + 1) as usize;
        let (mut kx, mut ky) = (vec![0f32; side], vec![0f32; side]);
        for p in points {
            let (cx, cy) = (((p.x - ox) / res).floor() as i64, ((p.y - oy) / res).floor() as i64);
            for k in 0..side {
                let d = k as i64 - kernel;
                let dx = ox + ((cx + d) as f64 + 0.5) * res - p.x;
                let dy = oy + ((cy + d) as f64 + 0.5) * res - p.y;
                kx[k] = (-(dx * dx) / two_s2).exp() as f32;
                ky[k] = (-(dy * dy) / two_s2).exp() as f32;
            }
            for iy in (cy - kernel).max(0)..=(cy + kernel).min(h as i64 - 1) {
                let vy = ky[(iy - cy + kernel) as usize];
                let row = iy as usize * w;
                for ix in (cx - kernel).max(0)..=(cx + kernel).min(w as i64 - 1) {
                    let v = vy * kx[(ix - cx + kernel) as usize];
                    let c = &mut fine[row + ix as usize];
                    if v > *c {
                        *c = v;
                    }
                }
            }
        }
        let mut levels = vec![fine];
        for k in 1..=depth {
            let prev = &levels[k - 1];
            let step = 1usize << (k - 1);
            let mut tmp = vec![0f32; w * h];
            for y in 0..h {
                for x in 0..w {
                    let a = prev[y * w + x];
                    let b = if x + step < w { prev[y * w + x + step] } else { 0.0 };
                    tmp[y * w + x] = a.max(b);
                }
            }
            let mut next = vec![0f32; w * h];
            for y in 0..h {
                for x in 0..w {
                    let a = tmp[y * w + x];
                    let b = if y + step < h { tmp[(y + step) * w + x] } else { 0.0 };
                    next[y * w + x] = a.max(b);
                }
            }
            levels.push(next);
        }
        Self { res, ox, oy, w, h, levels }
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.res
    }

    /// Pooled levels above the fine one.
    pub fn depth(&self) -> usize {
        self.levels.len() - 1
    }

    /// The cell holding map point (x, y) (may lie off the grid).
    pub fn cell(&self, x: f64, y: f64) -> (i64, i64) {
        (((x - self.ox) / self.res).floor() as i64, ((y - self.oy) / self.res).floor() as i64)
    }

    /// Level `level`'s value of cell (ix, iy), 0 off the grid.
    #[inline]
    pub fn at(&self, level: usize, ix: i64, iy: i64) -> f32 {
        if ix < 0 || iy < 0 || ix >= self.w as i64 || iy >= self.h as i64 {
            return 0.0;
        }
        self.levels[level][iy as usize * self.w + ix as usize]
    }

    /// The fine grid bilinearly interpolated between cell centres at (x, y), with its gradient.
    pub fn interpolate(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        let gx = (x - self.ox) / self.res - 0.5;
        let gy = (y - self.oy) / self.res - 0.5;
        let (ix, iy) = (gx.floor(), gy.floor());
        let (fx, fy) = (gx - ix, gy - iy);
        let (ix, iy) = (ix as i64, iy as i64);
        let v00 = f64::from(self.at(0, ix, iy));
        let v10 = f64::from(self.at(0, ix + 1, iy));
        let v01 = f64::from(self.at(0, ix, iy + 1));
        let v11 = f64::from(self.at(0, ix + 1, iy + 1));
        let v = v00 * (1.0 - fx) * (1.0 - fy) + v10 * fx * (1.0 - fy) + v01 * (1.0 - fx) * fy + v11 * fx * fy;
        let dx = ((v10 - v00) * (1.0 - fy) + (v11 - v01) * fy) / self.res;
        let dy = ((v01 - v00) * (1.0 - fx) + (v11 - v10) * fx) / self.res;
        (v, [dx, dy])
    }

    /// Mean fine-grid value of `points` (robot frame) placed at `pose`, in 0..=1.
    pub fn score(&self, points: &[Point2], pose: Pose2) -> f64 {
        if points.is_empty() {
            return 0.0;
        }
        let sum: f64 = points
            .iter()
            .map(|&p| {
                let q = pose.transform_point(p);
                let (ix, iy) = self.cell(q.x, q.y);
                f64::from(self.at(0, ix, iy))
            })
            .sum();
        sum / points.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_peaks_at_its_cell_and_levels_bound_the_fine_grid() {
        let g = LikelihoodGrid::new(&[Point2::new(1.0, 1.0), Point2::new(1.5, 1.2)], 0.05, 0.05, 0.5, 3);
        let (ix, iy) = g.cell(1.0, 1.0);
        assert!(g.at(0, ix, iy) > 0.75);
        for level in 1..=3 {
            let block = 1i64 << level;
            for y in iy - 10..iy + 10 {
                for x in ix - 10..ix + 20 {
                    let mut m = 0f32;
                    for dy in 0..block {
                        for dx in 0..block {
                            m = m.max(g.at(0, x + dx, y + dy));
                        }
                    }
                    assert_eq!(g.at(level, x, y), m, "level {level} at ({x}, {y})");
                }
            }
        }
    }
}
