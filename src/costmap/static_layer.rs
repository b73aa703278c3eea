//! The static layer: costs from a map (map_server's OccupancyGrid), with costmap_2d StaticLayer's
//! value interpretation and partial updates (`map_msgs/OccupancyGridUpdate`).

use super::config::{PluginConfig, StaticLayerConfig};
use super::cost::{FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION};
use super::{Bounds, Costmap, CostmapError, GridGeometry, Layer, UpdateContext, Window};
use crate::geometry::Pose2;
use crate::map::OccupancyGrid;

/// A rectangular patch of a map (`map_msgs/OccupancyGridUpdate`).
#[derive(Debug, Clone, PartialEq)]
pub struct MapUpdate {
    /// First column.
    pub x: u32,
    /// First row.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width * height` occupancy values, row-major.
    pub data: Vec<i8>,
}

/// What happened to a map handed to the layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapReception {
    /// The map replaced the layer's costs.
    Applied,
    /// Ignored: `first_map_only` is set and a map was already received.
    IgnoredFirstMapOnly,
}

/// costmap_2d `StaticLayer`.
pub struct StaticLayer {
    name: String,
    cfg: StaticLayerConfig,
    lut: [u8; 256],
    grid: Option<Costmap>,
    /// Pose of the map frame's origin in the costmap's global frame (identity by default).
    map_in_global: Pose2,
    dirty: Option<Window>,
}

impl StaticLayer {
    /// A layer with no map yet.
    pub fn new(name: &str, cfg: StaticLayerConfig) -> Self {
        let mut lut = [0u8; 256];
        for (v, out) in lut.iter_mut().enumerate() {
            *out = interpret(&cfg, v as u8);
        }
        Self { name: name.to_string(), cfg, lut, grid: None, map_in_global: Pose2::default(), dirty: None }
    }

    /// The configuration.
    pub fn config(&self) -> &StaticLayerConfig {
        &self.cfg
    }

    /// The interpreted map, once one was received.
    pub fn grid(&self) -> Option<&Costmap> {
        self.grid.as_ref()
    }

    /// Sets where the map frame sits in the costmap's global frame (rolling windows in `odom`).
    pub fn set_map_pose(&mut self, map_in_global: Pose2) {
        self.map_in_global = map_in_global;
    }

    /// Takes a whole new map (the `map` topic).
    pub fn set_map(&mut self, map: &OccupancyGrid) -> Result<MapReception, CostmapError> {
        if self.cfg.first_map_only && self.grid.is_some() {
            return Ok(MapReception::IgnoredFirstMapOnly);
        }
        let info = map.info;
        let geo = GridGeometry {
            size_x: info.width,
            size_y: info.height,
            resolution: info.resolution as f64,
            origin_x: info.origin.x,
            origin_y: info.origin.y,
        };
        let n = info.width as usize * info.height as usize;
        if map.data.len() != n {
            return Err(CostmapError::BadMap(format!(
                "map is {}x{} but carries {} values",
                info.width,
                info.height,
                map.data.len()
            )));
        }
        let mut grid = Costmap::new(geo, NO_INFORMATION)?;
        for (c, &v) in grid.data_mut().iter_mut().zip(&map.data) {
            *c = self.lut[v as u8 as usize];
        }
        self.dirty = Some(grid.full_window());
        self.grid = Some(grid);
        Ok(MapReception::Applied)
    }

    /// Applies a partial update (the `map_updates` topic); refuses one that does not fit the map.
    pub fn apply_update(&mut self, u: &MapUpdate) -> Result<(), CostmapError> {
        let grid = self.grid.as_mut().ok_or_else(|| CostmapError::BadMap("map update before any map".into()))?;
        let fits =
            u.x as u64 + u.width as u64 <= grid.size_x() as u64 && u.y as u64 + u.height as u64 <= grid.size_y() as u64;
        if !fits || u.data.len() != u.width as usize * u.height as usize {
            return Err(CostmapError::BadMap(format!(
                "update {}x{} at ({}, {}) with {} values does not fit the {}x{} map",
                u.width,
                u.height,
                u.x,
                u.y,
                u.data.len(),
                grid.size_x(),
                grid.size_y()
            )));
        }
        let sx = grid.size_x() as usize;
        let data = grid.data_mut();
        for (j, row) in u.data.chunks_exact(u.width.max(1) as usize).enumerate().take(u.height as usize) {
            let base = (u.y as usize + j) * sx + u.x as usize;
            for (d, &v) in data[base..base + row.len()].iter_mut().zip(row) {
                *d = self.lut[v as u8 as usize];
            }
        }
        let w = Window { x0: u.x, y0: u.y, xn: u.x + u.width, yn: u.y + u.height };
        self.dirty = Some(match self.dirty {
            None => w,
            Some(d) => Window { x0: d.x0.min(w.x0), y0: d.y0.min(w.y0), xn: d.xn.max(w.xn), yn: d.yn.max(w.yn) },
        });
        Ok(())
    }
}

/// costmap_2d `StaticLayer::interpretValue`, on the map value read as an unsigned byte.
fn interpret(cfg: &StaticLayerConfig, value: u8) -> u8 {
    let unknown = cfg.unknown_cost_value as u8;
    let lethal = cfg.lethal_cost_threshold.clamp(0, 100) as u8;
    if value == unknown {
        if cfg.track_unknown_space {
            NO_INFORMATION
        } else {
            FREE_SPACE
        }
    } else if value >= lethal {
        LETHAL_OBSTACLE
    } else if cfg.trinary_costmap {
        FREE_SPACE
    } else {
        let scale = value as f64 / lethal as f64;
        (scale * LETHAL_OBSTACLE as f64) as u8
    }
}

impl Layer for StaticLayer {
    /// StaticLayer::reconfigureCB: only `enabled`; a change writes the whole map again.
    fn reconfigure(&mut self, cfg: &PluginConfig) -> bool {
        let PluginConfig::Static(_, c) = cfg else { return false };
        if c.enabled != self.cfg.enabled {
            self.cfg.enabled = c.enabled;
            if let Some(g) = &self.grid {
                self.dirty = Some(Window { x0: 0, y0: 0, xn: g.size_x(), yn: g.size_y() });
            }
        }
        true
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn update_bounds(&mut self, ctx: &UpdateContext<'_>, bounds: &mut Bounds) {
        let Some(grid) = &self.grid else { return };
        if ctx.rolling_window {
            // The master moves with the robot: all of it is rewritten from the map every cycle.
            bounds.include(&Bounds::everything());
            return;
        }
        if let Some(w) = self.dirty.take() {
            let (x0, y0) = grid.map_to_world(w.x0, w.y0);
            let (x1, y1) = grid.map_to_world(w.xn, w.yn);
            bounds.touch(x0, y0);
            bounds.touch(x1, y1);
        }
    }

    fn update_costs(&mut self, ctx: &UpdateContext<'_>, master: &mut Costmap, window: Window) {
        if !self.cfg.enabled {
            return;
        }
        let Some(grid) = &self.grid else { return };
        let same_grid =
            !ctx.rolling_window && grid.geometry() == master.geometry() && self.map_in_global == Pose2::default();
        if same_grid {
            let sx = master.size_x() as usize;
            let (src, dst) = (grid.data(), master.data_mut());
            for y in window.y0..window.yn {
                let r = y as usize * sx;
                let (s, d) = (
                    &src[r + window.x0 as usize..r + window.xn as usize],
                    &mut dst[r + window.x0 as usize..r + window.xn as usize],
                );
                if self.cfg.use_maximum {
                    for (d, &s) in d.iter_mut().zip(s) {
                        if s != NO_INFORMATION && (*d == NO_INFORMATION || *d < s) {
                            *d = s;
                        }
                    }
                } else {
                    d.copy_from_slice(s);
                }
            }
            return;
        }
        // A rolling window on the map's own grid (same resolution, origins whole cells apart, no
        // rotation): copy row slices at the cell offset.
        let res = master.resolution();
        let (mo, go) = (master.origin(), grid.origin());
        let (fx, fy) = ((mo.0 - go.0 - self.map_in_global.x) / res, (mo.1 - go.1 - self.map_in_global.y) / res);
        let aligned = self.map_in_global.yaw == 0.0
            && (grid.resolution() - res).abs() <= 1e-6 * res
            && (fx - fx.round()).abs() < 1e-6
            && (fy - fy.round()).abs() < 1e-6;
        if aligned {
            let (dx, dy) = (fx.round() as i64, fy.round() as i64);
            let (gw, gh) = (grid.size_x() as i64, grid.size_y() as i64);
            let msx = master.size_x() as usize;
            let x_lo = (window.x0 as i64).max(-dx);
            let x_hi = (window.xn as i64).min(gw - dx);
            if x_lo < x_hi {
                for y in window.y0..window.yn {
                    let gy = y as i64 + dy;
                    if gy < 0 || gy >= gh {
                        continue;
                    }
                    let src = &grid.data()[(gy * gw + x_lo + dx) as usize..(gy * gw + x_hi + dx) as usize];
                    let row = y as usize * msx;
                    let dst = &mut master.data_mut()[row + x_lo as usize..row + x_hi as usize];
                    if self.cfg.use_maximum {
                        for (d, &s) in dst.iter_mut().zip(src) {
                            if s != NO_INFORMATION && (*d == NO_INFORMATION || *d < s) {
                                *d = s;
                            }
                        }
                    } else {
                        dst.copy_from_slice(src);
                    }
                }
            }
            return;
        }
        // Different grids (a rotated or off-grid map): look each master cell up in the map through
        // the map pose.
        let (s, c) = (-self.map_in_global.yaw).sin_cos();
        for y in window.y0..window.yn {
            for x in window.x0..window.xn {
                let (wx, wy) = master.map_to_world(x, y);
                let (dx, dy) = (wx - self.map_in_global.x, wy - self.map_in_global.y);
                let (px, py) = (c * dx - s * dy, s * dx + c * dy);
                if let Some((mx, my)) = grid.world_to_map(px, py) {
                    let v = grid.data()[grid.index(mx, my)];
                    let i = master.index(x, y);
                    let d = &mut master.data_mut()[i];
                    let take = !self.cfg.use_maximum || (v != NO_INFORMATION && (*d == NO_INFORMATION || *d < v));
                    if take {
                        *d = v;
                    }
                }
            }
        }
    }

    fn overwrites_window(&self, ctx: &UpdateContext<'_>, master: &GridGeometry) -> bool {
        self.cfg.enabled
            && !self.cfg.use_maximum
            && !ctx.rolling_window
            && self.map_in_global == Pose2::default()
            && self.grid.as_ref().is_some_and(|g| g.geometry() == *master)
    }

    fn reset(&mut self) {
        // The static map is not sensed data: a reset re-applies it whole.
        if let Some(g) = &self.grid {
            self.dirty = Some(g.full_window());
        }
    }

    fn enabled(&self) -> bool {
        self.cfg.enabled
    }

    fn map_input(&self) -> Option<&StaticLayerConfig> {
        Some(self.config())
    }

    fn map_grid(&self) -> Option<&Costmap> {
        self.grid()
    }

    fn set_map(&mut self, map: &OccupancyGrid) -> Result<MapReception, CostmapError> {
        StaticLayer::set_map(self, map)
    }

    fn apply_map_update(&mut self, update: &MapUpdate) -> Result<(), CostmapError> {
        self.apply_update(update)
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> StaticLayerConfig {
        StaticLayerConfig::default()
    }

    #[test]
    fn interpretation_matches_costmap_2d() {
        let c = cfg();
        assert_eq!(interpret(&c, 0), FREE_SPACE);
        assert_eq!(interpret(&c, 100), LETHAL_OBSTACLE);
        assert_eq!(interpret(&c, 50), FREE_SPACE);
        assert_eq!(interpret(&c, 255), NO_INFORMATION);
        let untracked = StaticLayerConfig { track_unknown_space: false, ..cfg() };
        assert_eq!(interpret(&untracked, 255), FREE_SPACE);
        let scaled = StaticLayerConfig { trinary_costmap: false, lethal_cost_threshold: 80, ..cfg() };
        assert_eq!(interpret(&scaled, 40), 127);
        assert_eq!(interpret(&scaled, 80), LETHAL_OBSTACLE);
        // raw values above 100 read as unsigned bytes are lethal
        assert_eq!(interpret(&cfg(), 200), LETHAL_OBSTACLE);
    }
}
