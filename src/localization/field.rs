//! AMCL's likelihood field: for every cell the distance to the nearest occupied cell of the map,
//! capped at `laser_likelihood_max_dist`, by an exact Euclidean distance transform — a capped
//! vertical sweep done row by row, then a lower envelope of parabolas along each row (both linear
//! time, as in the inflation layer; the rows on integers, Meijster's form of the
//! Felzenszwalb–Huttenlocher envelope) — instead of amcl's priority-queue expansion.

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

/// One row of the exact squared distance transform on integers (Meijster, Roerdink and Hesselink
/// 2000, second phase): `out[u] = min_i (u − i)² + g[i]²`. `s` and `t` hold `g.len()` scratch
/// values each.
fn edt_row(g: &[u16], out: &mut [u32], s: &mut [usize], t: &mut [usize]) {
    let m = g.len();
    if m == 0 {
        return;
    }
    let gg = |i: usize| (g[i] as i64) * (g[i] as i64);
    let f = |x: usize, i: usize| (x as i64 - i as i64).pow(2) + gg(i);
    // the first x from which u's parabola lies below i's (i < u), floor division
    let sep =
        |i: usize, u: usize| ((u * u) as i64 - (i * i) as i64 + gg(u) - gg(i)).div_euclid(2 * (u as i64 - i as i64));
    let mut q: isize = 0;
    s[0] = 0;
    t[0] = 0;
    for u in 1..m {
        while q >= 0 && f(t[q as usize], s[q as usize]) > f(t[q as usize], u) {
            q -= 1;
        }
        if q < 0 {
            q = 0;
            s[0] = u;
        } else {
            let w = 1 + sep(s[q as usize], u);
            if w < m as i64 {
                q += 1;
                s[q as usize] = u;
                t[q as usize] = w as usize;
            }
        }
    }
    for u in (0..m).rev() {
        let d = f(u, s[q as usize]);
        out[u] = d.min(u32::MAX as i64) as u32;
        if u == t[q as usize] {
            q -= 1;
        }
    }
}

/// The vertical pass over the columns `rows[*]` hold (each a piece of one map row, top to
/// bottom): distance in cells to the nearest obstacle of the same column, capped at `cap`.
/// `src[y]` is the matching piece of map row `y`.
fn vertical(rows: &mut [&mut [u16]], src: &[&[i8]], cap: u16) {
    for (y, &src) in src.iter().enumerate().take(rows.len()) {
        let (prev, cur) = rows.split_at_mut(y);
        let cur = &mut cur[0];
        match prev.last() {
            None => {
                for (c, &v) in cur.iter_mut().zip(src) {
                    *c = if v >= 65 { 0 } else { cap };
                }
            }
            Some(p) => {
                for ((c, &v), &p) in cur.iter_mut().zip(src).zip(p.iter()) {
                    *c = if v >= 65 { 0 } else { (p + 1).min(cap) };
                }
            }
        }
    }
    for y in (0..rows.len().saturating_sub(1)).rev() {
        let (cur, next) = rows.split_at_mut(y + 1);
        for (c, &n) in cur[y].iter_mut().zip(next[0].iter()) {
            *c = (*c).min(n + 1);
        }
    }
}

impl LikelihoodField {
    /// Builds the field of a map: cells with value ≥ 65 (map_server's occupied) are obstacles.
    ///
    /// Every buffer is allocated zeroed (fresh pages from the system, nothing written) and each
    /// cell written once: the vertical pass (columns in two halves on two threads), then the
    /// horizontal pass (rows in two bands), whose integer squared distances become metres through
    /// a table — the distances are exact, as `sqrt` of the exact integer squared distance.
    pub fn new(map: &OccupancyGrid, max_dist: f64) -> Self {
        let (w, h) = (map.info.width as usize, map.info.height as usize);
        let res = map.info.resolution as f64;
        let threads = if w * h >= 1_000_000 {
            std::thread::available_parallelism().map(|n| n.get().min(2)).unwrap_or(1)
        } else {
            1
        };
        // Vertical distances capped just beyond the field's cap — capping is exact, since any
        // distance built on a capped value is beyond the cap too.
        let cap_cells = (max_dist / res).ceil().max(0.0) as usize + 1;
        let cap = cap_cells.min(u16::MAX as usize - 1) as u16;
        let mut g = vec![0u16; w * h];
        let mut free = vec![false; w * h];
        {
            let split = if threads > 1 { w / 2 } else { w };
            let (mut left, mut right): (Vec<&mut [u16]>, Vec<&mut [u16]>) =
                g.chunks_mut(w.max(1)).map(|r| r.split_at_mut(split)).unzip();
            let (sl, sr): (Vec<&[i8]>, Vec<&[i8]>) =
                map.data.chunks(w.max(1)).take(h).map(|r| r.split_at(split)).unzip();
            let rows_per = h.div_ceil(threads).max(1);
            let mut free_bands = free.chunks_mut((rows_per * w).max(1));
            let data = &map.data;
            let mark = |band: &mut [bool], from: usize| {
                for (f, &v) in band.iter_mut().zip(&data[from..]) {
                    *f = v == 0;
                }
            };
            std::thread::scope(|scope| {
                if threads > 1 {
                    let band = free_bands.next();
                    scope.spawn(move || {
                        vertical(&mut right, &sr, cap);
                        if let Some(b) = band {
                            mark(b, 0);
                        }
                    });
                }
                vertical(&mut left, &sl, cap);
                for (k, b) in free_bands.enumerate() {
                    let from = if threads > 1 { (k + 1) * rows_per * w } else { 0 };
                    mark(b, from);
                }
            });
        }
        let free_count = free.iter().filter(|&&f| f).count();
        // Metres per integer squared distance, up to the cap.
        let capf = max_dist / res;
        let table_len = (capf * capf).ceil().max(0.0) as usize + 1;
        let table: Vec<f32> = (0..table_len)
            .map(|k| if k as f64 >= capf * capf { max_dist as f32 } else { ((k as f64).sqrt() * res) as f32 })
            .collect();
        let last = table_len - 1;
        let mut dist = vec![0f32; w * h];
        let rows_per = h.div_ceil(threads).max(1);
        std::thread::scope(|scope| {
            for (t, band) in dist.chunks_mut((rows_per * w).max(1)).enumerate() {
                let (g, table) = (&g, &table);
                let mut job = move || {
                    let (mut d, mut s, mut z) = (vec![0u32; w], vec![0usize; w], vec![0usize; w]);
                    for (k, out) in band.chunks_mut(w).enumerate() {
                        let y = t * rows_per + k;
                        let row = &g[y * w..(y + 1) * w];
                        if row.iter().all(|&c| c >= cap) {
                            out.fill(max_dist as f32); // nothing within the cap on this row
                            continue;
                        }
                        edt_row(row, &mut d, &mut s, &mut z);
                        for (o, &dd) in out.iter_mut().zip(&d) {
                            *o = table[(dd as usize).min(last)];
                        }
                    }
                };
                if threads == 1 || t + 1 == threads {
                    job();
                } else {
                    scope.spawn(job);
                }
            }
        });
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
