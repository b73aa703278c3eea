//! AMCL's likelihood field: for every cell the distance to the nearest occupied cell of the map,
//! capped at `laser_likelihood_max_dist`, by an exact Euclidean distance transform — a capped
//! vertical sweep done row by row, then a Felzenszwalb–Huttenlocher lower envelope along each row
//! (both linear time, as in the inflation layer) — instead of amcl's priority-queue expansion.

use crate::geometry::edt_1d;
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
    /// horizontal pass (rows in two bands, a lower envelope per row) — exact within the cap,
    /// `sqrt` of the exact integer squared distance.
    pub fn new(map: &OccupancyGrid, max_dist: f64) -> Self {
        let cells = map.info.width as usize * map.info.height as usize;
        let threads = if cells >= 1_000_000 {
            std::thread::available_parallelism().map(|n| n.get().min(2)).unwrap_or(1)
        } else {
            1
        };
        Self::build(map, max_dist, threads)
    }

    /// [`new`](Self::new) on one or two threads.
    fn build(map: &OccupancyGrid, max_dist: f64, threads: usize) -> Self {
        let (w, h) = (map.info.width as usize, map.info.height as usize);
        let res = map.info.resolution as f64;
        let threads = threads.clamp(1, 2);
        // Vertical distances capped just beyond the field's cap — capping is exact, since any
        // distance built on a capped value is beyond the cap too.
        let cap_cells = (max_dist / res).ceil().max(0.0) as usize + 1;
        let cap = cap_cells.min(u16::MAX as usize - 1) as u16;
        let mut g = vec![0u16; w * h];
        let mut free = vec![false; w * h];
        let free_count;
        {
            let split = if threads > 1 { w / 2 } else { w };
            let (mut left, mut right): (Vec<&mut [u16]>, Vec<&mut [u16]>) =
                g.chunks_mut(w.max(1)).map(|r| r.split_at_mut(split)).unzip();
            let (sl, sr): (Vec<&[i8]>, Vec<&[i8]>) =
                map.data.chunks(w.max(1)).take(h).map(|r| r.split_at(split)).unzip();
            let rows_per = h.div_ceil(threads).max(1);
            let mut free_bands = free.chunks_mut((rows_per * w).max(1));
            let data = &map.data;
            // marks a band of `free` from map cell `from` on; how many are free
            let mark = |band: &mut [bool], from: usize| {
                let mut count = 0;
                for (f, &v) in band.iter_mut().zip(&data[from..]) {
                    *f = v == 0;
                    count += *f as usize;
                }
                count
            };
            free_count = std::thread::scope(|scope| {
                let other = (threads > 1).then(|| {
                    let band = free_bands.next();
                    scope.spawn(move || {
                        vertical(&mut right, &sr, cap);
                        band.map_or(0, |b| mark(b, 0))
                    })
                });
                vertical(&mut left, &sl, cap);
                let mut count = 0;
                for (k, b) in free_bands.enumerate() {
                    let from = if threads > 1 { (k + 1) * rows_per * w } else { 0 };
                    count += mark(b, from);
                }
                count + other.map_or(0, |t| t.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            });
        }
        let mut dist = vec![0f32; w * h];
        let rows_per = h.div_ceil(threads).max(1);
        std::thread::scope(|scope| {
            for (t, band) in dist.chunks_mut((rows_per * w).max(1)).enumerate() {
                let g = &g;
                let mut job = move || {
                    let (mut f, mut d, mut v, mut z) =
                        (vec![0f64; w], vec![0f64; w], vec![0usize; w], vec![0f64; w + 1]);
                    for (k, out) in band.chunks_mut(w).enumerate() {
                        let y = t * rows_per + k;
                        let row = &g[y * w..(y + 1) * w];
                        if row.iter().all(|&c| c >= cap) {
                            out.fill(max_dist as f32); // nothing within the cap on this row
                            continue;
                        }
                        for (o, &c) in f.iter_mut().zip(row) {
                            *o = (c as f64) * (c as f64);
                        }
                        edt_1d(&f, &mut d, &mut v, &mut z);
                        // (a square root per cell vectorises; a table lookup per cell does not)
                        for (o, &dd) in out.iter_mut().zip(&d) {
                            *o = (dd.sqrt() * res).min(max_dist) as f32;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::map::MapInfo;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_field_is_the_brute_force_distance_within_the_cap() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for (w, h, fill, max_dist) in
            [(61, 43, 0.02, 0.8), (40, 70, 0.1, 2.0), (33, 29, 0.002, 0.35), (17, 5, 0.0, 1.0)]
        {
            let data: Vec<i8> = (0..w * h).map(|_| if rng.gen::<f64>() < fill { 100 } else { 0 }).collect();
            let info = MapInfo { width: w as u32, height: h as u32, resolution: 0.05, origin: Pose2::default() };
            let map = OccupancyGrid { info, data };
            let f = LikelihoodField::new(&map, max_dist);
            let res = 0.05f32 as f64;
            for y in 0..h {
                for x in 0..w {
                    let mut best = f64::INFINITY;
                    for (i, &v) in map.data.iter().enumerate() {
                        if v >= 65 {
                            let (dx, dy) = ((i % w) as f64 - x as f64, (i / w) as f64 - y as f64);
                            best = best.min((dx * dx + dy * dy).sqrt() * res);
                        }
                    }
                    let want = best.min(max_dist) as f32;
                    assert_eq!(f.dist[y * w + x], want, "{w}x{h} cell ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn two_threads_build_the_same_field_as_one() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        for (w, h) in [(301, 199), (2, 3), (1, 1), (64, 1)] {
            let data: Vec<i8> =
                (0..w * h).map(|_| if rng.gen::<f64>() < 0.01 { 100 } else { rng.gen_range(-1..1) }).collect();
            let info = MapInfo { width: w as u32, height: h as u32, resolution: 0.05, origin: Pose2::default() };
            let map = OccupancyGrid { info, data };
            let (one, two) = (LikelihoodField::build(&map, 1.0, 1), LikelihoodField::build(&map, 1.0, 2));
            assert_eq!(one.dist, two.dist, "{w}x{h}");
            assert_eq!((one.free, one.free_count), (two.free, two.free_count), "{w}x{h}");
        }
    }
}
