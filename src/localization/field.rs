//! AMCL's likelihood field: for every cell the distance to the nearest occupied cell of the map,
//! capped at `laser_likelihood_max_dist`, by an exact Euclidean distance transform in two
//! linear-time passes (Felzenszwalb–Huttenlocher lower envelopes), the same kind of exact transform
//! the inflation layer uses, instead of amcl's priority-queue expansion.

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
    /// Indices of free cells (value 0), for uniform sampling.
    pub free: Vec<u32>,
}

/// 1-D squared distance transform of `f` (lower envelope of parabolas) into `d`.
fn edt_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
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
        // "No obstacle" is a large finite value, so that q² still counts next to it in f64.
        let big = 4.0 * ((w + h) as f64).powi(2);
        let mut g: Vec<f64> = map.data.iter().map(|&v| if v >= 65 { 0.0 } else { big }).collect();
        let n = w.max(h);
        let (mut f, mut d, mut v, mut z) = (vec![0f64; n], vec![0f64; n], vec![0usize; n], vec![0f64; n + 1]);
        // columns
        for x in 0..w {
            for y in 0..h {
                f[y] = g[y * w + x];
            }
            edt_1d(&f[..h], &mut d[..h], &mut v[..h], &mut z[..h + 1]);
            for y in 0..h {
                g[y * w + x] = d[y];
            }
        }
        // rows
        let cap = max_dist / res;
        let mut dist = vec![0f32; w * h];
        for y in 0..h {
            f[..w].copy_from_slice(&g[y * w..(y + 1) * w]);
            edt_1d(&f[..w], &mut d[..w], &mut v[..w], &mut z[..w + 1]);
            for (o, &dd) in dist[y * w..(y + 1) * w].iter_mut().zip(&d[..w]) {
                *o = (dd.sqrt().min(cap) * res) as f32;
            }
        }
        let free = map.data.iter().enumerate().filter(|(_, &v)| v == 0).map(|(i, _)| i as u32).collect();
        Self {
            width: w,
            height: h,
            resolution: res,
            origin_x: map.info.origin.x,
            origin_y: map.info.origin.y,
            max_dist,
            dist,
            free,
        }
    }

    /// Distance to the nearest obstacle at a world point (the cap off the map).
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let (fx, fy) = ((x - self.origin_x) / self.resolution, (y - self.origin_y) / self.resolution);
        if fx >= 0.0 && fy >= 0.0 && (fx as usize) < self.width && (fy as usize) < self.height {
            self.dist[fy as usize * self.width + fx as usize] as f64
        } else {
            self.max_dist
        }
    }
}
