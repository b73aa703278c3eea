//! The obstacle layer: marks lethal cells where sensors see points and clears the cells along
//! each ray (Bresenham, as costmap_2d's `raytraceLine`), into a grid of its own that is merged
//! into the master by `combination_method`.

use super::config::{ObservationSourceConfig, ObstacleLayerConfig, PluginConfig};
use super::cost::{FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION};
use super::observation::{Observation, ObservationBuffer};
use super::{Bounds, Costmap, CostmapError, GridGeometry, Layer, UpdateContext, Window};
use crate::costmap::config::CombinationMethod;
use crate::geometry::Point2;

/// costmap_2d `ObstacleLayer`.
pub struct ObstacleLayer {
    name: String,
    cfg: ObstacleLayerConfig,
    grid: Option<Costmap>,
    buffers: Vec<ObservationBuffer>,
    footprint: Vec<Point2>,
    redo_all: bool,
}

impl ObstacleLayer {
    /// A layer with one buffer per observation source.
    pub fn new(name: &str, cfg: ObstacleLayerConfig) -> Self {
        let buffers = cfg.sources.iter().cloned().map(ObservationBuffer::new).collect();
        Self { name: name.to_string(), cfg, grid: None, buffers, footprint: Vec::new(), redo_all: false }
    }

    /// The configuration.
    pub fn config(&self) -> &ObstacleLayerConfig {
        &self.cfg
    }

    /// The layer's own grid.
    pub fn grid(&self) -> Option<&Costmap> {
        self.grid.as_ref()
    }

    /// ClearCostmapRecovery's `clearArea`: every cell outside (or, with `invert`, inside) the
    /// square of side `size` metres centred at (`x`, `y`) becomes unknown in this layer, and the
    /// whole layer is redone on the next update.
    pub fn clear_area(&mut self, x: f64, y: f64, size: f64, invert: bool) {
        let Some(g) = &mut self.grid else { return };
        let (ox, oy) = g.origin();
        let res = g.resolution();
        let to_cell = |w: f64, o: f64| ((w - o) / res).floor() as i64;
        let (x0, y0) = (to_cell(x - size / 2.0, ox), to_cell(y - size / 2.0, oy));
        let (x1, y1) = (to_cell(x + size / 2.0, ox), to_cell(y + size / 2.0, oy));
        let w = g.size_x() as usize;
        for (i, c) in g.data_mut().iter_mut().enumerate() {
            let (cx, cy) = ((i % w) as i64, (i / w) as i64);
            let inside = cx > x0 && cx < x1 && cy > y0 && cy < y1;
            if inside == invert {
                *c = NO_INFORMATION;
            }
        }
        self.redo_all = true;
    }

    /// The buffer of a source, by name.
    pub fn buffer_mut(&mut self, source: &str) -> Option<&mut ObservationBuffer> {
        self.buffers.iter_mut().find(|b| b.config.name == source)
    }

    /// Adds an observation from `source`, stamped `stamp` seconds.
    pub fn add_observation(&mut self, source: &str, stamp: f64, obs: Observation) -> Result<(), CostmapError> {
        let known: Vec<String> = self.buffers.iter().map(|b| b.config.name.clone()).collect();
        let b = self.buffer_mut(source).ok_or_else(|| CostmapError::UnknownSource { name: source.into(), known })?;
        b.push(stamp, obs);
        Ok(())
    }

    fn default_value(&self) -> u8 {
        if self.cfg.track_unknown_space {
            NO_INFORMATION
        } else {
            FREE_SPACE
        }
    }

    fn raytrace(grid: &mut Costmap, obs: &Observation, bounds: &mut Bounds) {
        let (ox, oy) = (obs.origin[0], obs.origin[1]);
        let Some((x0, y0)) = grid.world_to_map(ox, oy) else {
            return;
        };
        let (origin_x, origin_y) = grid.origin();
        let res = grid.resolution();
        let map_end_x = origin_x + grid.size_x() as f64 * res;
        let map_end_y = origin_y + grid.size_y() as f64 * res;
        bounds.touch(ox, oy);
        let cell_range = grid.cell_distance(obs.raytrace_range);
        for p in &obs.points {
            let (mut wx, mut wy) = (p[0], p[1]);
            let (a, b) = (wx - ox, wy - oy);
            // Clip the ray to the grid as costmap_2d does.
            if wx < origin_x {
                let t = (origin_x - ox) / a;
                wx = origin_x;
                wy = oy + b * t;
            }
            if wy < origin_y {
                let t = (origin_y - oy) / b;
                wx = ox + a * t;
                wy = origin_y;
            }
            if wx > map_end_x {
                let t = (map_end_x - ox) / a;
                wx = map_end_x - 0.001;
                wy = oy + b * t;
            }
            if wy > map_end_y {
                let t = (map_end_y - oy) / b;
                wx = ox + a * t;
                wy = map_end_y - 0.001;
            }
            let Some((x1, y1)) = grid.world_to_map(wx, wy) else {
                continue;
            };
            raytrace_line(grid, x0, y0, x1, y1, cell_range, FREE_SPACE);
            // updateRaytraceBounds
            let (dx, dy) = (wx - ox, wy - oy);
            let full = dx.hypot(dy);
            let scale = if full > 0.0 { (obs.raytrace_range / full).min(1.0) } else { 1.0 };
            bounds.touch(ox + dx * scale, oy + dy * scale);
        }
    }

    fn mark(max_obstacle_height: f64, grid: &mut Costmap, obs: &Observation, bounds: &mut Bounds) {
        let sq_range = obs.obstacle_range * obs.obstacle_range;
        for p in &obs.points {
            if p[2] > max_obstacle_height {
                continue;
            }
            let d2 = (p[0] - obs.origin[0]).powi(2) + (p[1] - obs.origin[1]).powi(2) + (p[2] - obs.origin[2]).powi(2);
            if d2 >= sq_range {
                continue;
            }
            if let Some((mx, my)) = grid.world_to_map(p[0], p[1]) {
                grid.set_cost(mx, my, LETHAL_OBSTACLE);
                bounds.touch(p[0], p[1]);
            }
        }
    }
}

/// Bresenham from (x0, y0) towards (x1, y1), at most `max_length` cells, not including the end cell
/// (costmap_2d `raytraceLine` with `MarkCell`).
pub fn raytrace_line(grid: &mut Costmap, x0: u32, y0: u32, x1: u32, y1: u32, max_length: u32, value: u8) {
    let mut cells = Vec::new();
    line_cells(x0, y0, x1, y1, max_length, &mut cells);
    for (x, y) in cells {
        grid.set_cost(x, y, value);
    }
}

/// The cells `raytraceLine` visits.
pub fn line_cells(x0: u32, y0: u32, x1: u32, y1: u32, max_length: u32, out: &mut Vec<(u32, u32)>) {
    let dx = x1 as i64 - x0 as i64;
    let dy = y1 as i64 - y0 as i64;
    let (adx, ady) = (dx.unsigned_abs(), dy.unsigned_abs());
    let (sx, sy) = (dx.signum(), dy.signum());
    let dist = ((dx * dx + dy * dy) as f64).sqrt();
    let scale = if dist == 0.0 { 1.0 } else { (max_length as f64 / dist).min(1.0) };
    let (mut x, mut y) = (x0 as i64, y0 as i64);
    if adx >= ady {
        let end = ((scale * adx as f64) as u64).min(adx);
        let mut err = (adx / 2) as i64;
        for _ in 0..end {
            out.push((x as u32, y as u32));
            x += sx;
            err += ady as i64;
            if err as u64 >= adx {
                y += sy;
                err -= adx as i64;
            }
        }
    } else {
        let end = ((scale * ady as f64) as u64).min(ady);
        let mut err = (ady / 2) as i64;
        for _ in 0..end {
            out.push((x as u32, y as u32));
            y += sy;
            err += adx as i64;
            if err as u64 >= ady {
                x += sx;
                err -= ady as i64;
            }
        }
    }
}

/// Sets every cell of a convex polygon (outline by Bresenham, then filled column by column, as
/// costmap_2d's `convexFillCells`). Returns false, changing nothing, if a vertex is off the grid.
pub fn fill_convex_polygon(grid: &mut Costmap, polygon: &[Point2], value: u8) -> bool {
    let mut cells = Vec::new();
    if !convex_polygon_cells(grid, polygon, &mut cells) {
        return false;
    }
    for (x, y) in cells {
        grid.set_cost(x, y, value);
    }
    true
}

/// The cells of a convex polygon, as costmap_2d's `convexFillCells` finds them (outline by
/// Bresenham, then filled column by column), into `out` (cleared first). Returns false, with `out`
/// empty, if a vertex is off the grid or the polygon has fewer than three vertices.
fn convex_polygon_cells(grid: &Costmap, polygon: &[Point2], out: &mut Vec<(u32, u32)>) -> bool {
    out.clear();
    let mut verts = Vec::with_capacity(polygon.len());
    for p in polygon {
        match grid.world_to_map(p.x, p.y) {
            Some(c) => verts.push(c),
            None => return false,
        }
    }
    if verts.len() < 3 {
        return false;
    }
    let mut outline = Vec::new();
    for i in 0..verts.len() {
        let (a, b) = (verts[i], verts[(i + 1) % verts.len()]);
        line_cells(a.0, a.1, b.0, b.1, u32::MAX, &mut outline);
    }
    outline.extend(verts.iter().copied());
    let min_x = outline.iter().map(|c| c.0).min().unwrap_or(0);
    let max_x = outline.iter().map(|c| c.0).max().unwrap_or(0);
    let mut lo = vec![u32::MAX; (max_x - min_x + 1) as usize];
    let mut hi = vec![0u32; lo.len()];
    for &(x, y) in &outline {
        let i = (x - min_x) as usize;
        lo[i] = lo[i].min(y);
        hi[i] = hi[i].max(y);
    }
    for (i, (&l, &h)) in lo.iter().zip(&hi).enumerate() {
        out.extend((l..=h).map(|y| (min_x + i as u32, y)));
    }
    true
}

impl Layer for ObstacleLayer {
    /// ObstacleLayer::reconfigureCB: `enabled`, `footprint_clearing_enabled`,
    /// `max_obstacle_height` and `combination_method`, from the next update.
    fn reconfigure(&mut self, cfg: &PluginConfig) -> bool {
        let PluginConfig::Obstacle(_, c) = cfg else { return false };
        if (self.cfg.enabled, self.cfg.combination_method) != (c.enabled, c.combination_method) {
            self.redo_all = true;
        }
        self.cfg.enabled = c.enabled;
        self.cfg.footprint_clearing_enabled = c.footprint_clearing_enabled;
        self.cfg.max_obstacle_height = c.max_obstacle_height;
        self.cfg.combination_method = c.combination_method;
        true
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn update_bounds(&mut self, ctx: &UpdateContext<'_>, bounds: &mut Bounds) {
        let default = self.default_value();
        if self.grid.is_none() {
            self.grid = Costmap::new(ctx.master, default).ok();
        }
        let Some(grid) = &mut self.grid else { return };
        if ctx.rolling_window {
            // Follow the master exactly (truncating the float shift could land a cell short).
            grid.align_origin(ctx.master.origin_x, ctx.master.origin_y);
        }
        if std::mem::take(&mut self.redo_all) {
            let (ox, oy) = grid.origin();
            let (w, h) = (grid.size_x() as f64 * grid.resolution(), grid.size_y() as f64 * grid.resolution());
            bounds.touch(ox, oy);
            bounds.touch(ox + w, oy + h);
        }
        for b in &mut self.buffers {
            b.purge(ctx.now);
        }
        for b in self.buffers.iter().filter(|b| b.config.clearing) {
            for obs in b.observations() {
                Self::raytrace(grid, obs, bounds);
            }
        }
        for b in self.buffers.iter().filter(|b| b.config.marking) {
            for obs in b.observations() {
                Self::mark(self.cfg.max_obstacle_height, grid, obs, bounds);
            }
        }
        self.footprint = ctx.footprint.to_vec();
        if self.cfg.footprint_clearing_enabled {
            for p in ctx.footprint {
                bounds.touch(p.x, p.y);
            }
        }
    }

    fn update_costs(&mut self, _ctx: &UpdateContext<'_>, master: &mut Costmap, window: Window) {
        if !self.cfg.enabled {
            return;
        }
        let Some(grid) = &mut self.grid else { return };
        if self.cfg.footprint_clearing_enabled {
            fill_convex_polygon(grid, &self.footprint, FREE_SPACE);
        }
        if grid.geometry() != master.geometry() {
            return;
        }
        let sx = master.size_x() as usize;
        let (src, dst) = (grid.data(), master.data_mut());
        for y in window.y0..window.yn {
            let r = y as usize * sx;
            let range = r + window.x0 as usize..r + window.xn as usize;
            for (d, &s) in dst[range.clone()].iter_mut().zip(&src[range]) {
                if s == NO_INFORMATION {
                    continue;
                }
                match self.cfg.combination_method {
                    CombinationMethod::Overwrite => *d = s,
                    CombinationMethod::Maximum => {
                        if *d == NO_INFORMATION || *d < s {
                            *d = s
                        }
                    }
                    CombinationMethod::Nothing => {}
                }
            }
        }
    }

    fn match_size(&mut self, master: &GridGeometry) {
        self.grid = Costmap::new(*master, self.default_value()).ok();
    }

    fn reset(&mut self) {
        if let Some(g) = &mut self.grid {
            g.reset();
        }
        for b in &mut self.buffers {
            b.clear();
        }
    }

    fn is_current(&self, now: f64) -> bool {
        self.buffers.iter().all(|b| b.is_current(now))
    }

    fn enabled(&self) -> bool {
        self.cfg.enabled
    }

    fn observation_sources(&self) -> &[ObservationSourceConfig] {
        &self.cfg.sources
    }

    fn add_observation(&mut self, source: &str, stamp: f64, obs: Observation) -> Result<(), CostmapError> {
        ObstacleLayer::add_observation(self, source, stamp, obs)
    }

    fn is_clearable(&self) -> bool {
        true
    }

    fn clear_area(&mut self, x: f64, y: f64, size: f64, invert: bool) {
        ObstacleLayer::clear_area(self, x, y, size, invert)
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}
