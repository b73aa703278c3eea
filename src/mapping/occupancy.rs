//! The occupancy grid rebuilt from keyframes at their optimised poses: log-odds per cell, every
//! beam traced with Bresenham's line from the sensor to its end (cells passed: free; the end cell
//! of a hit: occupied), as gmapping's map update does with its counts.

use super::beams::Beam;
use crate::geometry::Pose2;
use crate::map::{MapInfo, OccupancyGrid};

/// Log-odds increments and the thresholds that turn them into map values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOddsModel {
    /// Added to a hit cell (default: 0.85, p = 0.7).
    pub hit: f32,
    /// Added to a cell a beam passed (default: −0.4, p = 0.4).
    pub miss: f32,
    /// Log-odds are kept within ±this (default: 5).
    pub clamp: f32,
    /// Probability at or above which a cell is occupied (100) (default: 0.65, map_server's).
    pub occupied: f32,
    /// Probability at or below which a cell is free (0) (default: 0.35); between: unknown (−1).
    pub free: f32,
}

impl Default for LogOddsModel {
    fn default() -> Self {
        Self { hit: 0.85, miss: -0.4, clamp: 5.0, occupied: 0.65, free: 0.35 }
    }
}

/// A log-odds grid over fixed bounds.
#[derive(Debug, Clone)]
pub struct LogOddsGrid {
    info: MapInfo,
    logodds: Vec<f32>,
    seen: Vec<bool>,
    model: LogOddsModel,
}

/// Cells of Bresenham's line from (x0, y0) to (x1, y1), both ends included.
pub fn bresenham(x0: i64, y0: i64, x1: i64, y1: i64, mut visit: impl FnMut(i64, i64)) {
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let (mut x, mut y, mut err) = (x0, y0, dx + dy);
    loop {
        visit(x, y);
        if x == x1 && y == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

impl LogOddsGrid {
    /// An unknown grid of `width` × `height` cells of `resolution` metres from `origin`.
    pub fn new(width: u32, height: u32, resolution: f32, origin: (f64, f64), model: LogOddsModel) -> Self {
        let n = width as usize * height as usize;
        let info = MapInfo { width, height, resolution, origin: Pose2::new(origin.0, origin.1, 0.0) };
        Self { info, logodds: vec![0.0; n], seen: vec![false; n], model }
    }

    /// Size, resolution and origin.
    pub fn info(&self) -> MapInfo {
        self.info
    }

    fn cell(&self, x: f64, y: f64) -> (i64, i64) {
        let r = f64::from(self.info.resolution);
        (((x - self.info.origin.x) / r).floor() as i64, ((y - self.info.origin.y) / r).floor() as i64)
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        let (w, h) = (self.info.width as i64, self.info.height as i64);
        (x >= 0 && y >= 0 && x < w && y < h).then(|| (y * w + x) as usize)
    }

    fn add(&mut self, x: i64, y: i64, delta: f32) {
        if let Some(i) = self.index(x, y) {
            let c = self.model.clamp;
            self.logodds[i] = (self.logodds[i] + delta).clamp(-c, c);
            self.seen[i] = true;
        }
    }

    /// Traces every beam of a scan taken at `pose` (the sensor at the robot's origin).
    pub fn integrate(&mut self, pose: Pose2, beams: &[Beam]) {
        let (x0, y0) = self.cell(pose.x, pose.y);
        let (hit, miss) = (self.model.hit, self.model.miss);
        for b in beams {
            let a = pose.yaw + f64::from(b.angle_rad);
            let r = f64::from(b.range_m);
            let (x1, y1) = self.cell(pose.x + r * a.cos(), pose.y + r * a.sin());
            let mut cells = Vec::new();
            bresenham(x0, y0, x1, y1, |x, y| cells.push((x, y)));
            let last = cells.len() - 1;
            for (k, &(x, y)) in cells.iter().enumerate() {
                if k == last && b.hit {
                    self.add(x, y, hit);
                } else if k < last || !b.hit {
                    self.add(x, y, miss);
                }
            }
        }
    }

    /// Log-odds of cell (x, y), None off the grid or never seen.
    pub fn logodds(&self, x: u32, y: u32) -> Option<f32> {
        let i = self.index(i64::from(x), i64::from(y))?;
        self.seen[i].then_some(self.logodds[i])
    }

    /// The map: 100 occupied, 0 free, −1 unknown, by the model's thresholds.
    pub fn to_grid(&self) -> OccupancyGrid {
        let lo = |p: f32| (p / (1.0 - p)).ln();
        let (occ, free) = (lo(self.model.occupied), lo(self.model.free));
        let data = self
            .logodds
            .iter()
            .zip(&self.seen)
            .map(|(&l, &s)| match () {
                _ if !s => -1,
                _ if l >= occ => 100,
                _ if l <= free => 0,
                _ => -1,
            })
            .collect();
        OccupancyGrid { info: self.info, data }
    }

    /// Shannon entropy of the map, nats summed over the cells seen (gmapping's `~entropy` is that
    /// of its particle weights; this is the map's own uncertainty).
    pub fn entropy(&self) -> f64 {
        self.logodds
            .iter()
            .zip(&self.seen)
            .filter(|(_, &s)| s)
            .map(|(&l, _)| {
                let p = 1.0 / (1.0 + (-f64::from(l)).exp());
                let q = 1.0 - p;
                -(if p > 0.0 { p * p.ln() } else { 0.0 }) - (if q > 0.0 { q * q.ln() } else { 0.0 })
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bresenham_visits_both_ends_without_gaps() {
        let mut cells = Vec::new();
        bresenham(0, 0, 5, -3, |x, y| cells.push((x, y)));
        assert_eq!(cells.first(), Some(&(0, 0)));
        assert_eq!(cells.last(), Some(&(5, -3)));
        for w in cells.windows(2) {
            assert!((w[1].0 - w[0].0).abs() <= 1 && (w[1].1 - w[0].1).abs() <= 1);
        }
        assert_eq!(cells.len(), 6);
    }

    #[test]
    fn hits_raise_and_passes_lower_the_log_odds() {
        let m = LogOddsModel::default();
        let mut g = LogOddsGrid::new(40, 40, 0.1, (0.0, 0.0), m);
        let beam = [Beam { angle_rad: 0.0, range_m: 1.0, hit: true }];
        let pose = Pose2::new(0.55, 0.55, 0.0);
        g.integrate(pose, &beam);
        // after one beam: the end cell (x = 1.55 m, column 15) holds one hit, the cells before it one pass each
        assert_eq!(g.logodds(15, 5), Some(m.hit));
        assert_eq!(g.logodds(10, 5), Some(m.miss));
        assert_eq!(g.logodds(16, 5), None);
        for _ in 0..20 {
            g.integrate(pose, &beam);
        }
        assert_eq!(g.logodds(15, 5), Some(m.clamp));
        assert_eq!(g.logodds(10, 5), Some(-m.clamp));
        let grid = g.to_grid();
        assert_eq!(grid.get(15, 5), Some(100));
        assert_eq!(grid.get(10, 5), Some(0));
        assert_eq!(grid.get(20, 20), Some(-1));
        // a hit then a pass: 0.85 − 0.4 = 0.45, p = 0.61, neither occupied nor free
        let mut g = LogOddsGrid::new(40, 40, 0.1, (0.0, 0.0), m);
        g.integrate(pose, &beam);
        g.integrate(pose, &[Beam { angle_rad: 0.0, range_m: 2.0, hit: false }]);
        assert_eq!(g.logodds(15, 5), Some(m.hit + m.miss));
        assert_eq!(g.to_grid().get(15, 5), Some(-1));
    }

    #[test]
    fn a_beam_without_return_only_clears() {
        let mut g = LogOddsGrid::new(40, 40, 0.1, (0.0, 0.0), LogOddsModel::default());
        g.integrate(Pose2::new(0.55, 0.55, 0.0), &[Beam { angle_rad: 0.0, range_m: 1.0, hit: false }]);
        assert_eq!(g.logodds(15, 5), Some(-0.4));
        assert!(g.entropy() > 0.0);
    }
}
