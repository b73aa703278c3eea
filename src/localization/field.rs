//! AMCL's likelihood field: for every cell the distance to the nearest occupied cell of the map,
//! capped at `laser_likelihood_max_dist`, by an exact Euclidean distance transform — a capped
//! vertical sweep done row by row, then a Felzenszwalb–Huttenlocher lower envelope along each row
//! (both linear time, as in the inflation layer) — instead of amcl's priority-queue expansion.

use crate::map::OccupancyGrid;

/// Distances to obstacles over a map.
#[derive(Debug, Clone)]
pub struct LikelihoodField {
    /// Width, cells.
    pub width: usize,
    /// Height, cells.
    pub height: usize,
    /// Metres per cell.
    pub resolution: f64,
    /// Map origin x.
    pub origin_x: f64,
    /// Map origin y.
    pub origin_y: f64,
    /// The cap, metres.
    pub max_dist: f64,
    /// Distance per cell, metres (capped).
    pub dist: Vec<f32>,
    /// Whether each cell is free (value 0), for uniform sampling.
    pub free: Vec<bool>,
    /// How many cells are free.
    pub free_count: usize,
}

/// 1-D squared distance transform of `f` (lower envelope of parabolas) into `d`; `v` holds
/// `f.len()` and `z` `f.len() + 1` scratch values.
pub(crate) fn edt_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let inter =
        |q: usize, p: usize| ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let mut s = inter(q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = inter(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, out) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let dq = q as f64 - v[k] as f64;
        *out = dq * dq + f[v[k]];
    }
}

impl LikelihoodField {
    /// Builds the field of a map: cells with value ≥ 65 (map_server's occupied) are obstacles.
    pub fn new(map: &OccupancyGrid, max_dist: f64) -> Self {
        let (w, h) = (map.info.width as usize, map.info.height as usize);
        let res = map.info.resolution as f64;
        // Vertical pass, row-major (cache-friendly and vectorisable): distance in cells to the
        // nearest obstacle of the same column, capped just beyond the field's cap — capping is
        // exact, since any distance built on a capped value is beyond the cap too.
        let cap_cells = (max_dist / res).ceil() as usize + 1;
        let cap = cap_cells.min(u16::MAX as usize - 1) as u16;
        let mut g = vec![cap; w * h];
        for y in 0..h {
            let (prev, cur) = g.split_at_mut(y * w);
            let src = &map.data[y * w..(y + 1) * w];
            let cur = &mut cur[..w];
            if y == 0 {
                for (c, &v) in cur.iter_mut().zip(src) {
                    *c = if v >= 65 { 0 } else { cap };
                }
            } else {
                for ((c, &v), &p) in cur.iter_mut().zip(src).zip(&prev[(y - 1) * w..]) {
                    *c = if v >= 65 { 0 } else { (p + 1).min(cap) };
                }
            }
        }
        for y in (0..h.saturating_sub(1)).rev() {
            let (cur, next) = g.split_at_mut((y + 1) * w);
            for (c, &n) in cur[y * w..].iter_mut().zip(&next[..w]) {
                *c = (*c).min(n + 1);
            }
        }
        // Horizontal pass: the exact lower envelope along each row, rows split over two threads.
        let capf = max_dist / res;
        let mut dist = vec![max_dist as f32; w * h];
        let threads = if w * h >= 1_000_000 {
            std::thread::available_parallelism().map(|n| n.get().min(2)).unwrap_or(1)
        } else {
            1
        };
        let rows_per = h.div_ceil(threads).max(1);
        std::thread::scope(|scope| {
            for (t, band) in dist.chunks_mut(rows_per * w).enumerate() {
                let g = &g;
                let mut job = move || {
                    let (mut f, mut d, mut v, mut z) =
                        (vec![0f64; w], vec![0f64; w], vec![0usize; w], vec![0f64; w + 1]);
                    for (k, out) in band.chunks_mut(w).enumerate() {
                        let y = t * rows_per + k;
                        let row = &g[y * w..(y + 1) * w];
                        if row.iter().all(|&c| c >= cap) {
                            continue; // nothing within the cap on this row
                        }
                        for (o, &c) in f.iter_mut().zip(row) {
                            *o = (c as f64) * (c as f64);
                        }
                        edt_1d(&f, &mut d, &mut v, &mut z);
                        for (o, &dd) in out.iter_mut().zip(&d) {
                            *o = (dd.sqrt().min(capf) * res) as f32;
                        }
                    }
                };
                if threads == 1 {
                    job();
                } else {
                    scope.spawn(job);
                }
            }
        });
        let free: Vec<bool> = map.data.iter().map(|&v| v == 0).collect();
        let free_count = free.iter().filter(|&&f| f).count();
        Self {
            width: w,
            height: h,
            resolution: res,
            origin_x: map.info.origin.x,
            origin_y: map.info.origin.y,
            max_dist,
            dist,
            free,
            free_count,
        }
    }

    /// Distance to the nearest obstacle at a world point (the cap off the map).
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> f64 {
        self.get(x, y).unwrap_or(self.max_dist)
    }

    /// Distance to the nearest obstacle at a world point; `None` off the map.
    #[inline]
    pub fn get(&self, x: f64, y: f64) -> Option<f64> {
        let (fx, fy) = ((x - self.origin_x) / self.resolution, (y - self.origin_y) / self.resolution);
        if fx >= 0.0 && fy >= 0.0 && (fx as usize) < self.width && (fy as usize) < self.height {
            Some(self.dist[fy as usize * self.width + fx as usize] as f64)
        } else {
            None
        }
    }
}
