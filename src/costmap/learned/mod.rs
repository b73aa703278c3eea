//! `ferrobase::LearnedLayer`: the hazards a learned traversability model sees in the camera and
//! the laser does not — low obstacles, glass, drops, slow floors — as costs.
//!
//! The layer takes bird's-eye observations ([`TraversabilityObservation`]: per map point, the
//! probability that it is a hazard and that it is a slow zone), whatever model made them, and
//! keeps a belief per cell of the world:
//! - beliefs are log-odds, moved by `observation_weight` of each frame's log-odds and clamped, so
//!   a cell seen as free many times is not made lethal by one bad frame, and the reverse;
//! - cells it no longer sees keep their belief (the camera's blind zone in front of the base), up
//!   to `max_cells` (the longest unseen go first) or `forget_time`;
//! - the cells under the robot's footprint are traversable (the robot stands there);
//! - it only raises costs: the master keeps the larger of its cost and the layer's, and the layer
//!   never writes unknown; over an unknown cell it writes only lethal.
//!
//! Order it before the inflation layer, so the hazards it marks lethal are inflated.

use super::config::{LearnedLayerConfig, PluginConfig};
use super::cost::{LETHAL_OBSTACLE, NO_INFORMATION};
use super::{Bounds, Costmap, GridGeometry, Layer, UpdateContext, Window};
use crate::geometry::{point_in_polygon, Point2, TraversabilityObservation};
use std::collections::HashMap;

/// Belief clamp, log-odds (probability 0.98).
const MAX_LOG_ODDS: f32 = 3.9;

#[derive(Debug, Clone, Copy)]
struct Belief {
    hazard: f32,
    slow: f32,
    seen: f64,
}

fn logit(p: f32) -> f32 {
    let p = p.clamp(0.001, 0.999);
    (p / (1.0 - p)).ln()
}

fn sigmoid(l: f32) -> f32 {
    1.0 / (1.0 + (-l).exp())
}

/// The learned layer.
pub struct LearnedLayer {
    name: String,
    cfg: LearnedLayerConfig,
    resolution: f64,
    beliefs: HashMap<(i64, i64), Belief>,
    /// The cells whose cost is above free, with that cost.
    costly: HashMap<(i64, i64), u8>,
    /// Area whose costs changed since the last cycle.
    dirty: Bounds,
    last_forget: f64,
}

impl LearnedLayer {
    /// A layer that has seen nothing yet.
    pub fn new(name: &str, cfg: LearnedLayerConfig) -> Self {
        Self {
            name: name.into(),
            cfg,
            resolution: 0.05,
            beliefs: HashMap::new(),
            costly: HashMap::new(),
            dirty: Bounds::empty(),
            last_forget: f64::NEG_INFINITY,
        }
    }

    /// The settings.
    pub fn config(&self) -> &LearnedLayerConfig {
        &self.cfg
    }

    /// How many cells the layer remembers.
    pub fn remembered(&self) -> usize {
        self.beliefs.len()
    }

    /// The fused hazard and slow-zone probabilities of the cell holding (`x`, `y`), if seen.
    pub fn belief_at(&self, x: f64, y: f64) -> Option<(f32, f32)> {
        self.beliefs.get(&self.key(x, y)).map(|b| (sigmoid(b.hazard), sigmoid(b.slow)))
    }

    /// The cost the layer gives the cell holding (`x`, `y`) (0 when unseen or free).
    pub fn cost_at(&self, x: f64, y: f64) -> u8 {
        self.costly.get(&self.key(x, y)).copied().unwrap_or(0)
    }

    /// Every remembered cell: its centre, fused hazard probability and cost.
    pub fn cells(&self) -> impl Iterator<Item = (f64, f64, f32, u8)> + '_ {
        self.beliefs.iter().map(|(&k, b)| {
            let (x, y) = self.centre(k);
            (x, y, sigmoid(b.hazard), self.costly.get(&k).copied().unwrap_or(0))
        })
    }

    fn key(&self, x: f64, y: f64) -> (i64, i64) {
        ((x / self.resolution).floor() as i64, (y / self.resolution).floor() as i64)
    }

    fn centre(&self, k: (i64, i64)) -> (f64, f64) {
        ((k.0 as f64 + 0.5) * self.resolution, (k.1 as f64 + 0.5) * self.resolution)
    }

    fn cost_of(&self, b: &Belief) -> u8 {
        let c = &self.cfg;
        let p = f64::from(sigmoid(b.hazard));
        let mut cost = if p >= c.lethal_probability {
            LETHAL_OBSTACLE
        } else if p >= c.cost_probability && c.lethal_probability > c.cost_probability {
            let f = (p - c.cost_probability) / (c.lethal_probability - c.cost_probability);
            (1.0 + f * f64::from(c.max_cost - 1)).round() as u8
        } else {
            0
        };
        if cost < LETHAL_OBSTACLE && f64::from(sigmoid(b.slow)) >= c.slow_probability {
            cost = cost.max(c.slow_cost);
        }
        cost
    }

    /// Re-derives the cost of cell `k` after its belief changed.
    fn refresh(&mut self, k: (i64, i64)) {
        let new = self.beliefs.get(&k).map_or(0, |b| self.cost_of(b));
        let old = if new > 0 { self.costly.insert(k, new) } else { self.costly.remove(&k) };
        if old.unwrap_or(0) != new {
            let (x, y) = self.centre(k);
            self.dirty.touch(x, y);
        }
    }

    /// Takes one frame's observation.
    pub fn add_traversability(&mut self, obs: &TraversabilityObservation) {
        if !obs.stamp.is_finite() {
            return;
        }
        // One frame moves each cell once: average the frame's points per cell first.
        let mut frame: HashMap<(i64, i64), (f32, f32, u32)> = HashMap::new();
        let range2 = self.cfg.max_range * self.cfg.max_range;
        for c in &obs.cells {
            let ok = c.x.is_finite() && c.y.is_finite() && c.hazard.is_finite() && c.slow.is_finite();
            if !ok || (c.x - obs.origin.x).powi(2) + (c.y - obs.origin.y).powi(2) > range2 {
                continue;
            }
            let e = frame.entry(self.key(c.x, c.y)).or_insert((0.0, 0.0, 0));
            e.0 += logit(c.hazard.clamp(0.0, 1.0));
            e.1 += logit(c.slow.clamp(0.0, 1.0));
            e.2 += 1;
        }
        let w = self.cfg.observation_weight as f32;
        for (k, (h, s, n)) in frame {
            let b = self.beliefs.entry(k).or_insert(Belief { hazard: 0.0, slow: 0.0, seen: obs.stamp });
            b.hazard = (b.hazard + w * h / n as f32).clamp(-MAX_LOG_ODDS, MAX_LOG_ODDS);
            b.slow = (b.slow + w * s / n as f32).clamp(-MAX_LOG_ODDS, MAX_LOG_ODDS);
            b.seen = obs.stamp;
            self.refresh(k);
        }
        if self.beliefs.len() > self.cfg.max_cells {
            self.evict_oldest(self.cfg.max_cells - self.cfg.max_cells / 10);
        }
    }

    /// Keeps the `keep` most recently seen cells.
    fn evict_oldest(&mut self, keep: usize) {
        let mut seen: Vec<f64> = self.beliefs.values().map(|b| b.seen).collect();
        let cut = seen.len().saturating_sub(keep);
        if cut == 0 {
            return;
        }
        let (_, &mut limit, _) = seen.select_nth_unstable_by(cut - 1, f64::total_cmp);
        let old: Vec<(i64, i64)> = self.beliefs.iter().filter(|(_, b)| b.seen <= limit).map(|(k, _)| *k).collect();
        for k in old {
            self.beliefs.remove(&k);
            self.refresh(k);
        }
    }

    /// The robot stands on the cells under its footprint: they are no hazard.
    fn clear_footprint(&mut self, footprint: &[Point2]) {
        if footprint.len() < 3 {
            return;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for q in footprint {
            x0 = x0.min(q.x);
            y0 = y0.min(q.y);
            x1 = x1.max(q.x);
            y1 = y1.max(q.y);
        }
        let poly: Vec<[f64; 2]> = footprint.iter().map(|q| [q.x, q.y]).collect();
        let (k0, k1) = (self.key(x0, y0), self.key(x1, y1));
        for ky in k0.1..=k1.1 {
            for kx in k0.0..=k1.0 {
                let k = (kx, ky);
                let (cx, cy) = self.centre(k);
                if !point_in_polygon(&poly, cx, cy) {
                    continue;
                }
                if let Some(b) = self.beliefs.get_mut(&k) {
                    if b.hazard > -MAX_LOG_ODDS {
                        b.hazard = -MAX_LOG_ODDS;
                        self.refresh(k);
                    }
                }
            }
        }
    }

    fn forget(&mut self, now: f64) {
        if self.cfg.forget_time <= 0.0 || now - self.last_forget < 1.0 {
            return;
        }
        self.last_forget = now;
        let limit = now - self.cfg.forget_time;
        let old: Vec<(i64, i64)> = self.beliefs.iter().filter(|(_, b)| b.seen < limit).map(|(k, _)| *k).collect();
        for k in old {
            self.beliefs.remove(&k);
            self.refresh(k);
        }
    }
}

impl Layer for LearnedLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn match_size(&mut self, master: &GridGeometry) {
        if (master.resolution - self.resolution).abs() > 1e-9 {
            self.resolution = master.resolution;
            self.beliefs.clear();
            self.costly.clear();
        }
        self.dirty = Bounds::everything();
    }

    fn update_bounds(&mut self, ctx: &UpdateContext<'_>, bounds: &mut Bounds) {
        self.forget(ctx.now);
        self.clear_footprint(ctx.footprint);
        if ctx.rolling_window {
            // The window moved: remembered cells that came into it must be written.
            let m = ctx.master;
            let (x0, y0) = (m.origin_x, m.origin_y);
            let (x1, y1) = (x0 + m.size_x as f64 * m.resolution, y0 + m.size_y as f64 * m.resolution);
            for &k in self.costly.keys() {
                let (x, y) = self.centre(k);
                if x >= x0 && x < x1 && y >= y0 && y < y1 {
                    self.dirty.touch(x, y);
                }
            }
        }
        if !self.dirty.is_empty() {
            let mut b = self.dirty;
            b.grow(self.resolution);
            bounds.include(&b);
        }
        self.dirty = Bounds::empty();
    }

    fn update_costs(&mut self, _ctx: &UpdateContext<'_>, master: &mut Costmap, window: Window) {
        if !self.cfg.enabled {
            return;
        }
        for (&k, &cost) in &self.costly {
            let (x, y) = self.centre(k);
            let Some((mx, my)) = master.world_to_map(x, y) else { continue };
            if mx < window.x0 || mx >= window.xn || my < window.y0 || my >= window.yn {
                continue;
            }
            let old = master.cost(mx, my).unwrap_or(NO_INFORMATION);
            let raise = if old == NO_INFORMATION { cost == LETHAL_OBSTACLE } else { cost > old };
            if raise {
                master.set_cost(mx, my, cost);
            }
        }
    }

    fn enabled(&self) -> bool {
        self.cfg.enabled
    }

    fn reset(&mut self) {
        for &k in self.costly.keys() {
            let (x, y) = self.centre(k);
            self.dirty.touch(x, y);
        }
        self.beliefs.clear();
        self.costly.clear();
    }

    fn takes_traversability(&self) -> bool {
        true
    }

    fn add_traversability(&mut self, obs: &TraversabilityObservation) {
        LearnedLayer::add_traversability(self, obs);
    }

    fn reconfigure(&mut self, cfg: &PluginConfig) -> bool {
        match cfg {
            PluginConfig::Learned(_, c) => {
                self.cfg = c.clone();
                let keys: Vec<(i64, i64)> = self.beliefs.keys().copied().collect();
                for k in keys {
                    self.refresh(k);
                }
                true
            }
            _ => false,
        }
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests;
