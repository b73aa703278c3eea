//! A faithful re-implementation of costmap_2d's (noetic) inflation: the priority wavefront over
//! distance bins (`std::map<double, std::vector<CellData>>`), each cell taking the cost of the
//! source that reached it first. It is the baseline `ferrobase bench costmap` measures against
//! and the reference the tests compare [`super::InflationLayer`] with; it is not used for
//! navigation (it is slower and, being a wavefront, not an exact distance transform).

use super::cost::LETHAL_OBSTACLE;
use super::inflation::{combine, compute_cost};
use super::{Costmap, Window};
use crate::total_order::TotalF64 as Key;
use std::collections::BTreeMap;

#[derive(Clone, Copy)]
struct CellData {
    index: u32,
    x: u32,
    y: u32,
    src_x: u32,
    src_y: u32,
}

/// costmap_2d's inflation, step for step.
pub struct WavefrontInflation {
    cell_radius: u32,
    inflate_unknown: bool,
    cached_distances: Vec<f64>,
    cached_costs: Vec<u8>,
    seen: Vec<bool>,
}

impl WavefrontInflation {
    /// Caches distances and costs for `(r + 2)²` offsets, as `computeCaches` does.
    pub fn new(
        resolution: f64,
        inflation_radius: f64,
        inscribed_radius: f64,
        cost_scaling_factor: f64,
        inflate_unknown: bool,
    ) -> Self {
        let cell_radius = (inflation_radius / resolution).ceil().max(0.0) as u32;
        let n = cell_radius as usize + 2;
        let mut cached_distances = vec![0.0; n * n];
        let mut cached_costs = vec![0u8; n * n];
        for i in 0..n {
            for j in 0..n {
                let d = (i as f64).hypot(j as f64);
                cached_distances[i * n + j] = d;
                cached_costs[i * n + j] = compute_cost(d, resolution, inscribed_radius, cost_scaling_factor);
            }
        }
        Self { cell_radius, inflate_unknown, cached_distances, cached_costs, seen: Vec::new() }
    }

    fn lookup(&self, x: u32, y: u32, sx: u32, sy: u32) -> usize {
        let n = self.cell_radius as usize + 2;
        (x.abs_diff(sx) as usize) * n + y.abs_diff(sy) as usize
    }

    /// `InflationLayer::updateCosts` over a window.
    pub fn inflate(&mut self, master: &mut Costmap, window: Window) {
        if self.cell_radius == 0 {
            return;
        }
        let (size_x, size_y) = (master.size_x(), master.size_y());
        self.seen.clear();
        self.seen.resize(size_x as usize * size_y as usize, false);
        let r = self.cell_radius as i64;
        let min_i = (window.x0 as i64 - r).max(0) as u32;
        let min_j = (window.y0 as i64 - r).max(0) as u32;
        let max_i = (window.xn as i64 + r).min(size_x as i64) as u32;
        let max_j = (window.yn as i64 + r).min(size_y as i64) as u32;

        let mut bins: BTreeMap<Key, Vec<CellData>> = BTreeMap::new();
        let obs_bin = bins.entry(Key(0.0)).or_default();
        let data = master.data_mut();
        for j in min_j..max_j {
            for i in min_i..max_i {
                let index = j * size_x + i;
                if data[index as usize] == LETHAL_OBSTACLE {
                    obs_bin.push(CellData { index, x: i, y: j, src_x: i, src_y: j });
                }
            }
        }

        while let Some((key, mut cells)) = bins.pop_first() {
            let mut k = 0;
            while k < cells.len() {
                let cell = cells[k];
                k += 1;
                let index = cell.index as usize;
                if self.seen[index] {
                    continue;
                }
                self.seen[index] = true;
                let cost = self.cached_costs[self.lookup(cell.x, cell.y, cell.src_x, cell.src_y)];
                data[index] = combine(data[index], cost, self.inflate_unknown);

                let (mx, my) = (cell.x, cell.y);
                let mut neighbours = [None; 4];
                if mx > 0 {
                    neighbours[0] = Some((cell.index - 1, mx - 1, my));
                }
                if my > 0 {
                    neighbours[1] = Some((cell.index - size_x, mx, my - 1));
                }
                if mx < size_x - 1 {
                    neighbours[2] = Some((cell.index + 1, mx + 1, my));
                }
                if my < size_y - 1 {
                    neighbours[3] = Some((cell.index + size_x, mx, my + 1));
                }
                for (ni, nx, ny) in neighbours.into_iter().flatten() {
                    if self.seen[ni as usize] {
                        continue;
                    }
                    let distance = self.cached_distances[self.lookup(nx, ny, cell.src_x, cell.src_y)];
                    if distance > self.cell_radius as f64 {
                        continue;
                    }
                    let c = CellData { index: ni, x: nx, y: ny, src_x: cell.src_x, src_y: cell.src_y };
                    match Key(distance).cmp(&key) {
                        std::cmp::Ordering::Equal => cells.push(c),
                        std::cmp::Ordering::Greater => bins.entry(Key(distance)).or_default().push(c),
                        // std::map::operator[] inserts behind the running iterator: never visited.
                        std::cmp::Ordering::Less => {}
                    }
                }
            }
        }
    }
}
