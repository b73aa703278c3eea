//! The inflation layer: costmap_2d's cost function, exactly, computed from an exact Euclidean
//! distance transform instead of costmap_2d's priority-queue wavefront.
//!
//! cost(d) = 254 at d = 0, 253 while d·resolution ≤ inscribed radius, else
//! ⌊252·exp(−cost_scaling_factor·(d·resolution − inscribed))⌋, for cells whose distance d (in
//! cells) to the nearest lethal cell is at most ⌈inflation_radius / resolution⌉.
//!
//! Distances come from two passes: a vertical sweep gives each cell its distance to the nearest
//! lethal cell of its column (capped just beyond the radius), then a horizontal pass takes the
//! exact minimum of dx² + g(x+dx)² — over a ±r window with SIMD-friendly loops for radii up to
//! [`WINDOW_PASS_MAX_CELLS`], else by Meijster's linear-time lower envelope. The only buffer
//! beyond the grid is one `u16` per cell of the update region.

use super::config::{InflationLayerConfig, PluginConfig};
use super::cost::{FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION};
use super::{Bounds, Costmap, GridGeometry, Layer, UpdateContext, Window};
use crate::geometry::Footprint;

/// Above this radius (cells) the horizontal pass switches from the ±r window to Meijster's envelope.
pub const WINDOW_PASS_MAX_CELLS: u32 = 32;

/// costmap_2d `InflationLayer::computeCost` for a distance in cells.
pub fn compute_cost(distance_cells: f64, resolution: f64, inscribed_radius: f64, cost_scaling_factor: f64) -> u8 {
    if distance_cells == 0.0 {
        LETHAL_OBSTACLE
    } else if distance_cells * resolution <= inscribed_radius {
        INSCRIBED_INFLATED_OBSTACLE
    } else {
        let d = distance_cells * resolution;
        let factor = (-cost_scaling_factor * (d - inscribed_radius)).exp();
        ((INSCRIBED_INFLATED_OBSTACLE - 1) as f64 * factor) as u8
    }
}

/// The cost rule costmap_2d applies when writing an inflated cost over an existing one.
#[inline]
pub(crate) fn combine(old: u8, cost: u8, inflate_unknown: bool) -> u8 {
    if old == NO_INFORMATION && (if inflate_unknown { cost > FREE_SPACE } else { cost >= INSCRIBED_INFLATED_OBSTACLE })
    {
        cost
    } else {
        old.max(cost)
    }
}

/// costmap_2d `InflationLayer`, with an exact distance transform.
pub struct InflationLayer {
    name: String,
    cfg: InflationLayerConfig,
    inscribed_radius: f64,
    resolution: f64,
    cell_radius: u32,
    /// Cost by squared distance in cells, 0..=cell_radius².
    cost_by_d2: Vec<u8>,
    /// `cost_by_d2` padded with zeros up to (r + 1)², the largest value the window pass yields.
    cost_by_d2_padded: Vec<u8>,
    /// One column-distance stripe per thread: together, one `u16` per cell of the update region.
    column_dist: Vec<Vec<u16>>,
    scratch: Vec<RowScratch>,
    threads: usize,
    need_reinflation: bool,
    last_bounds: Bounds,
}

impl InflationLayer {
    /// A layer; radii and resolution arrive through `match_size` and `on_footprint_changed`.
    pub fn new(name: &str, cfg: InflationLayerConfig) -> Self {
        Self {
            name: name.to_string(),
            cfg,
            inscribed_radius: 0.0,
            resolution: 0.0,
            cell_radius: 0,
            cost_by_d2: Vec::new(),
            cost_by_d2_padded: Vec::new(),
            column_dist: Vec::new(),
            scratch: Vec::new(),
            threads: std::thread::available_parallelism().map(|n| n.get().min(2)).unwrap_or(1),
            need_reinflation: true,
            last_bounds: Bounds::empty(),
        }
    }

    /// Sets how many threads large updates may use (default: up to 2, as the machine allows).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// The configuration.
    pub fn config(&self) -> &InflationLayerConfig {
        &self.cfg
    }

    /// ⌈inflation_radius / resolution⌉.
    pub fn cell_inflation_radius(&self) -> u32 {
        self.cell_radius
    }

    /// The cost this layer gives a cell `d` cells from a lethal one (0 beyond the radius).
    pub fn cost_at_cells(&self, d: f64) -> u8 {
        if self.resolution <= 0.0 || d > self.cell_radius as f64 {
            0
        } else {
            compute_cost(d, self.resolution, self.inscribed_radius, self.cfg.cost_scaling_factor)
        }
    }

    /// The inscribed radius in use.
    pub fn inscribed_radius(&self) -> f64 {
        self.inscribed_radius
    }

    fn compute_caches(&mut self) {
        if self.resolution <= 0.0 {
            self.cell_radius = 0;
            return;
        }
        self.cell_radius = (self.cfg.inflation_radius / self.resolution).ceil().max(0.0) as u32;
        let r2 = self.cell_radius as u64 * self.cell_radius as u64;
        self.cost_by_d2 = (0..=r2)
            .map(|d2| {
                compute_cost((d2 as f64).sqrt(), self.resolution, self.inscribed_radius, self.cfg.cost_scaling_factor)
            })
            .collect();
        let inf = (self.cell_radius as u64 + 1).pow(2) as usize;
        self.cost_by_d2_padded = self.cost_by_d2.clone();
        self.cost_by_d2_padded.resize(inf + 1, 0);
        self.need_reinflation = true;
    }

    /// Inflates `master` inside `window`, seeding from lethal cells up to the radius outside it.
    pub fn inflate(&mut self, master: &mut Costmap, window: Window) {
        let window = master.clip(window);
        let r = self.cell_radius;
        if r == 0 || window.is_empty() {
            return;
        }
        let (sx, sy) = (master.size_x() as usize, master.size_y() as usize);
        // Region whose lethal cells can reach the window.
        let rx0 = window.x0.saturating_sub(r) as usize;
        let ry0 = window.y0.saturating_sub(r) as usize;
        let rx1 = (window.xn as usize + r as usize).min(sx);
        let ry1 = (window.yn as usize + r as usize).min(sy);
        let rw = rx1 - rx0;
        let inf = (r + 1).min(u16::MAX as u32 - 1) as u16;
        let threads = if window.cells() >= PARALLEL_MIN_CELLS { self.threads.max(1) } else { 1 };

        // Vertical pass, one column stripe per thread: distance to the nearest lethal cell of the
        // same column, capped at r + 1.
        let stripes: Vec<(usize, usize)> =
            (0..threads).map(|t| (rx0 + rw * t / threads, rx0 + rw * (t + 1) / threads)).collect();
        self.column_dist.resize_with(threads, Vec::new);
        self.column_dist.truncate(threads);
        {
            let data = master.data();
            std::thread::scope(|scope| {
                for (buf, &(xa, xb)) in self.column_dist.iter_mut().zip(&stripes) {
                    let mut job = move || column_pass(data, sx, xa, xb, ry0, ry1, inf, buf);
                    if threads == 1 {
                        job();
                    } else {
                        scope.spawn(job);
                    }
                }
            });
        }

        // Horizontal pass and cost write, one band of rows per thread.
        let rows = (window.yn - window.y0) as usize;
        let cost = CostTables {
            r,
            inf,
            by_d2: &self.cost_by_d2,
            padded: &self.cost_by_d2_padded,
            inflate_unknown: self.cfg.inflate_unknown,
        };
        let columns = ColumnDistances { stripes: &stripes, bufs: &self.column_dist, rx0, ry0 };
        self.scratch.resize_with(threads, Default::default);
        let data = &mut master.data_mut()[window.y0 as usize * sx..window.yn as usize * sx];
        std::thread::scope(|scope| {
            let mut rest = data;
            let mut y = window.y0 as usize;
            for (t, scratch) in self.scratch.iter_mut().enumerate().take(threads) {
                let n = rows * (t + 1) / threads - rows * t / threads;
                let (band, tail) = rest.split_at_mut(n * sx);
                rest = tail;
                let (cost, columns) = (&cost, &columns);
                let (y0, x0, xn) = (y, window.x0 as usize, window.xn as usize);
                let mut job = move || {
                    for (k, row) in band.chunks_exact_mut(sx).enumerate() {
                        row_pass(columns, cost, y0 + k, x0, xn, row, scratch);
                    }
                };
                y += n;
                if threads == 1 {
                    job();
                } else {
                    scope.spawn(job);
                }
            }
        });
    }
}

/// Windows smaller than this (cells) are inflated on one thread.
const PARALLEL_MIN_CELLS: usize = 250_000;

struct CostTables<'a> {
    r: u32,
    inf: u16,
    by_d2: &'a [u8],
    padded: &'a [u8],
    inflate_unknown: bool,
}

struct ColumnDistances<'a> {
    stripes: &'a [(usize, usize)],
    bufs: &'a [Vec<u16>],
    rx0: usize,
    ry0: usize,
}

#[derive(Default)]
struct RowScratch {
    g: Vec<u16>,
    buf: Vec<i16>,
    out: Vec<i16>,
}

/// Column distances for columns `xa..xb` of rows `ry0..ry1`, stripe-major (`(xb - xa)` per row).
/// The column pass, compiled for AVX2 where the CPU has it (u16 minimum needs SSE4.1 at least).
#[allow(clippy::too_many_arguments)]
fn column_pass(data: &[u8], sx: usize, xa: usize, xb: usize, ry0: usize, ry1: usize, inf: u16, g: &mut Vec<u16>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above); the body is plain safe Rust.
            unsafe { column_pass_avx2(data, sx, xa, xb, ry0, ry1, inf, g) };
            return;
        }
    }
    column_pass_portable(data, sx, xa, xb, ry0, ry1, inf, g);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn column_pass_avx2(
    data: &[u8],
    sx: usize,
    xa: usize,
    xb: usize,
    ry0: usize,
    ry1: usize,
    inf: u16,
    g: &mut Vec<u16>,
) {
    column_pass_portable(data, sx, xa, xb, ry0, ry1, inf, g);
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn column_pass_portable(
    data: &[u8],
    sx: usize,
    xa: usize,
    xb: usize,
    ry0: usize,
    ry1: usize,
    inf: u16,
    g: &mut Vec<u16>,
) {
    let w = xb - xa;
    g.clear();
    g.resize(w * (ry1 - ry0), inf);
    if w == 0 {
        return;
    }
    // Row 0 starts at "none" (inf); each later row is the previous one plus 1, or 0 on a lethal
    // cell. Branch-free so the loop vectorises.
    for j in 0..ry1 - ry0 {
        let src = &data[(ry0 + j) * sx + xa..][..w];
        let (prev, cur) = g.split_at_mut(j * w);
        let cur = &mut cur[..w];
        if j == 0 {
            for (c, &s) in cur.iter_mut().zip(src) {
                *c = inf & ((s != LETHAL_OBSTACLE) as u16).wrapping_neg();
            }
            continue;
        }
        for ((c, &s), &p) in cur.iter_mut().zip(src).zip(&prev[(j - 1) * w..]) {
            let not_lethal = ((s != LETHAL_OBSTACLE) as u16).wrapping_neg();
            *c = p.saturating_add(1).min(inf) & not_lethal;
        }
    }
    for j in (0..(ry1 - ry0).saturating_sub(1)).rev() {
        let (cur, next) = g.split_at_mut((j + 1) * w);
        for (c, &n) in cur[j * w..].iter_mut().zip(&next[..w]) {
            *c = (*c).min(n.saturating_add(1));
        }
    }
}

/// Exact squared distances for one master row and the cost write over `x0..xn` (AVX2 where the
/// CPU has it).
fn row_pass(
    cols: &ColumnDistances<'_>,
    cost: &CostTables<'_>,
    y: usize,
    x0: usize,
    xn: usize,
    row: &mut [u8],
    s: &mut RowScratch,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above); the body is plain safe Rust.
            unsafe { row_pass_avx2(cols, cost, y, x0, xn, row, s) };
            return;
        }
    }
    row_pass_portable(cols, cost, y, x0, xn, row, s);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_pass_avx2(
    cols: &ColumnDistances<'_>,
    cost: &CostTables<'_>,
    y: usize,
    x0: usize,
    xn: usize,
    row: &mut [u8],
    s: &mut RowScratch,
) {
    row_pass_portable(cols, cost, y, x0, xn, row, s);
}

#[inline(always)]
fn row_pass_portable(
    cols: &ColumnDistances<'_>,
    cost: &CostTables<'_>,
    y: usize,
    x0: usize,
    xn: usize,
    row: &mut [u8],
    s: &mut RowScratch,
) {
    let j = y - cols.ry0;
    s.g.clear();
    for (&(xa, xb), buf) in cols.stripes.iter().zip(cols.bufs) {
        let w = xb - xa;
        s.g.extend_from_slice(&buf[j * w..(j + 1) * w]);
    }
    let (inf, r) = (cost.inf, cost.r);
    let (Some(first), Some(last)) = (s.g.iter().position(|&v| v < inf), s.g.iter().rposition(|&v| v < inf)) else {
        return;
    };
    if r > WINDOW_PASS_MAX_CELLS {
        let lo = (cols.rx0 + first).saturating_sub(r as usize).max(x0);
        let hi = (cols.rx0 + last + r as usize + 1).min(xn);
        if lo >= hi {
            return;
        }
        let dst = &mut row[lo..hi];
        let r2 = r as u64 * r as u64;
        envelope_pass(&s.g, inf, lo - cols.rx0, hi - lo, |x, d2| {
            if d2 <= r2 {
                dst[x] = combine(dst[x], cost.by_d2[d2 as usize], cost.inflate_unknown);
            }
        });
        return;
    }
    // g² with r cells of padding each side; only columns within r of a finite column distance
    // can be inflated.
    let ru = r as usize;
    let lo = (cols.rx0 + first).saturating_sub(ru).max(x0);
    let hi = (cols.rx0 + last + ru + 1).min(xn);
    if lo >= hi {
        return;
    }
    let inf_sq = (inf as i32 * inf as i32) as i16;
    s.buf.clear();
    s.buf.resize(s.g.len() + 2 * ru, inf_sq);
    for (b, &v) in s.buf[ru..ru + s.g.len()].iter_mut().zip(&s.g) {
        *b = (v as i32 * v as i32) as i16;
    }
    window_eval(&s.buf, ru, lo - cols.rx0, hi - lo, &mut s.out);
    write_costs(&mut row[lo..hi], &s.out, cost);
}

/// Writes the costs of a run of cells from their squared distances. Beyond the radius the padded
/// table gives 0, which `combine` never lets change a cell.
/// Runs of 16 cells that are all beyond the radius are skipped whole.
fn write_costs(dst: &mut [u8], d2: &[i16], cost: &CostTables<'_>) {
    let lut = cost.padded;
    let r2 = (cost.r * cost.r) as i16;
    let write = |dst: &mut [u8], d2: &[i16]| {
        if cost.inflate_unknown {
            for (d, &k) in dst.iter_mut().zip(d2) {
                *d = combine(*d, lut[k as usize], true);
            }
        } else {
            for (d, &k) in dst.iter_mut().zip(d2) {
                *d = combine(*d, lut[k as usize], false);
            }
        }
    };
    let mut dchunks = dst.chunks_exact_mut(16);
    let mut kchunks = d2.chunks_exact(16);
    for (d, k) in (&mut dchunks).zip(&mut kchunks) {
        if k.iter().fold(i16::MAX, |m, &v| m.min(v)) > r2 {
            continue;
        }
        write(d, k);
    }
    write(dchunks.into_remainder(), kchunks.remainder());
}

/// out[i] = min over |dx| ≤ r of dx² + buf[r + wx0 + i + dx] for `ww` columns, where `buf` holds
/// the row's g² padded by r on each side (exact for every result ≤ r²). i16 lanes keep the loops
/// vectorisable on baseline x86-64; where the CPU has AVX2 the same code runs twice as wide.
fn window_eval(buf: &[i16], r: usize, wx0: usize, ww: usize, out: &mut Vec<i16>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above); the function is plain safe Rust
            // compiled for that target feature.
            unsafe { window_eval_avx2(buf, r, wx0, ww, out) };
            return;
        }
    }
    window_eval_portable(buf, r, wx0, ww, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn window_eval_avx2(buf: &[i16], r: usize, wx0: usize, ww: usize, out: &mut Vec<i16>) {
    window_eval_portable(buf, r, wx0, ww, out);
}

#[inline(always)]
fn window_eval_portable(buf: &[i16], r: usize, wx0: usize, ww: usize, out: &mut Vec<i16>) {
    out.clear();
    out.extend_from_slice(&buf[r + wx0..r + wx0 + ww]);
    for dx in 1..=r {
        let dx2 = (dx * dx) as i16;
        let left = &buf[r + wx0 - dx..][..ww];
        let right = &buf[r + wx0 + dx..][..ww];
        for ((o, &a), &b) in out.iter_mut().zip(left).zip(right) {
            *o = (*o).min(dx2 + a.min(b));
        }
    }
}

/// Meijster's second phase restricted to the finite column distances: calls `emit(x, d²)` for
/// each window column (x relative to the window start).
fn envelope_pass(g: &[u16], inf: u16, wx0: usize, ww: usize, mut emit: impl FnMut(usize, u64)) {
    let f = |x: i64, i: i64| -> i64 { (x - i) * (x - i) + g[i as usize] as i64 * g[i as usize] as i64 };
    let (lo, hi) = (wx0 as i64, (wx0 + ww) as i64 - 1);
    let mut s: Vec<i64> = Vec::new();
    let mut t: Vec<i64> = Vec::new();
    for (u, &gu) in g.iter().enumerate() {
        if gu >= inf {
            continue;
        }
        let u = u as i64;
        while let (Some(&sq), Some(&tq)) = (s.last(), t.last()) {
            if f(tq, sq) > f(tq, u) {
                s.pop();
                t.pop();
            } else {
                break;
            }
        }
        match (s.last(), t.last()) {
            (None, _) | (_, None) => {
                s.push(u);
                t.push(lo);
            }
            (Some(&sq), Some(_)) => {
                let num = u * u - sq * sq + g[u as usize] as i64 * g[u as usize] as i64
                    - g[sq as usize] as i64 * g[sq as usize] as i64;
                let w = 1 + num.div_euclid(2 * (u - sq));
                if w <= hi {
                    s.push(u);
                    t.push(w.max(lo));
                }
            }
        }
    }
    let mut q = s.len();
    if q == 0 {
        return;
    }
    for x in (lo..=hi).rev() {
        while q > 1 && t[q - 1] > x {
            q -= 1;
        }
        emit((x - lo) as usize, f(x, s[q - 1]) as u64);
    }
}

impl Layer for InflationLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn update_bounds(&mut self, _ctx: &UpdateContext<'_>, bounds: &mut Bounds) {
        if self.need_reinflation {
            self.last_bounds = *bounds;
            bounds.include(&Bounds::everything());
            self.need_reinflation = false;
        } else {
            let previous = self.last_bounds;
            self.last_bounds = *bounds;
            bounds.include(&previous);
            bounds.grow(self.cfg.inflation_radius);
        }
    }

    fn update_costs(&mut self, _ctx: &UpdateContext<'_>, master: &mut Costmap, window: Window) {
        if self.cfg.enabled {
            self.inflate(master, window);
        }
    }

    fn match_size(&mut self, master: &GridGeometry) {
        self.resolution = master.resolution;
        self.compute_caches();
    }

    fn on_footprint_changed(&mut self, footprint: &Footprint) {
        self.inscribed_radius = footprint.inscribed_radius();
        self.compute_caches();
        // As costmap_2d's InflationLayer: the whole map is inflated again with the new radii.
        self.need_reinflation = true;
    }

    fn reset(&mut self) {
        self.need_reinflation = true;
    }

    fn enabled(&self) -> bool {
        self.cfg.enabled
    }

    /// InflationLayer::reconfigureCB: new radius or scaling → new caches; any change → the whole
    /// map is inflated again.
    fn reconfigure(&mut self, cfg: &PluginConfig) -> bool {
        let PluginConfig::Inflation(_, c) = cfg else { return false };
        if c != &self.cfg {
            let radii = c.inflation_radius != self.cfg.inflation_radius
                || c.cost_scaling_factor != self.cfg.cost_scaling_factor;
            self.cfg = c.clone();
            if radii {
                self.compute_caches();
            }
            self.need_reinflation = true;
        }
        true
    }

    fn inflation_cost_at(&self, d_cells: f64) -> Option<u8> {
        self.cfg.enabled.then(|| self.cost_at_cells(d_cells))
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}
