//! The cost grid itself: size, resolution, origin, world↔map conversion, resets, rolling origin.

use super::{CostmapError, Window};

/// Size, resolution and origin of a grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    /// Cells along x.
    pub size_x: u32,
    /// Cells along y.
    pub size_y: u32,
    /// Metres per cell.
    pub resolution: f64,
    /// World x of cell (0, 0)'s outer corner.
    pub origin_x: f64,
    /// World y of cell (0, 0)'s outer corner.
    pub origin_y: f64,
}

/// The largest costmap accepted, in cells.
pub const MAX_COSTMAP_CELLS: u64 = 400_000_000;

impl GridGeometry {
    /// Checks the geometry describes a usable grid.
    pub fn validate(&self) -> Result<(), CostmapError> {
        let cells = self.size_x as u64 * self.size_y as u64;
        if cells == 0 || cells > MAX_COSTMAP_CELLS {
            return Err(CostmapError::BadGeometry(format!(
                "size {}x{} must be non-empty and at most {MAX_COSTMAP_CELLS} cells",
                self.size_x, self.size_y
            )));
        }
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(CostmapError::BadGeometry(format!("resolution {} must be > 0", self.resolution)));
        }
        if !(self.origin_x.is_finite() && self.origin_y.is_finite()) {
            return Err(CostmapError::BadGeometry("origin must be finite".into()));
        }
        Ok(())
    }
}

/// A costmap_2d `Costmap2D`: a flat row-major `u8` grid from cell (0, 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Costmap {
    geo: GridGeometry,
    default_value: u8,
    data: Vec<u8>,
}

impl Costmap {
    /// A grid filled with `default_value`.
    pub fn new(geo: GridGeometry, default_value: u8) -> Result<Self, CostmapError> {
        geo.validate()?;
        let n = geo.size_x as usize * geo.size_y as usize;
        Ok(Self { geo, default_value, data: vec![default_value; n] })
    }

    /// Size, resolution and origin.
    pub fn geometry(&self) -> GridGeometry {
        self.geo
    }

    /// Cells along x.
    pub fn size_x(&self) -> u32 {
        self.geo.size_x
    }

    /// Cells along y.
    pub fn size_y(&self) -> u32 {
        self.geo.size_y
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.geo.resolution
    }

    /// World (x, y) of cell (0, 0)'s outer corner.
    pub fn origin(&self) -> (f64, f64) {
        (self.geo.origin_x, self.geo.origin_y)
    }

    /// The value a reset writes.
    pub fn default_value(&self) -> u8 {
        self.default_value
    }

    /// Changes the value a reset writes.
    pub fn set_default_value(&mut self, v: u8) {
        self.default_value = v;
    }

    /// The cells, row-major from (0, 0).
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// The cells, mutable.
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Flat index of a cell (no check).
    #[inline]
    pub fn index(&self, mx: u32, my: u32) -> usize {
        my as usize * self.geo.size_x as usize + mx as usize
    }

    /// Cost of a cell, if it is on the grid.
    pub fn cost(&self, mx: u32, my: u32) -> Option<u8> {
        (mx < self.geo.size_x && my < self.geo.size_y).then(|| self.data[self.index(mx, my)])
    }

    /// Sets a cell's cost; false when the cell is off the grid.
    pub fn set_cost(&mut self, mx: u32, my: u32, cost: u8) -> bool {
        if mx < self.geo.size_x && my < self.geo.size_y {
            let i = self.index(mx, my);
            self.data[i] = cost;
            true
        } else {
            false
        }
    }

    /// The cell holding a world point, or `None` off the grid (costmap_2d `worldToMap`).
    pub fn world_to_map(&self, wx: f64, wy: f64) -> Option<(u32, u32)> {
        let g = &self.geo;
        if !(wx >= g.origin_x && wy >= g.origin_y) {
            return None;
        }
        let mx = ((wx - g.origin_x) / g.resolution) as u64;
        let my = ((wy - g.origin_y) / g.resolution) as u64;
        (mx < g.size_x as u64 && my < g.size_y as u64).then_some((mx as u32, my as u32))
    }

    /// The nearest cell to a world point, clamped onto the grid (costmap_2d `worldToMapEnforceBounds`).
    pub fn world_to_map_clamped(&self, wx: f64, wy: f64) -> (u32, u32) {
        let g = &self.geo;
        let clamp = |w: f64, o: f64, n: u32| -> u32 {
            if w < o || w.is_nan() {
                0
            } else if w >= g.resolution * n as f64 + o {
                n - 1
            } else {
                (((w - o) / g.resolution) as u32).min(n - 1)
            }
        };
        (clamp(wx, g.origin_x, g.size_x), clamp(wy, g.origin_y, g.size_y))
    }

    /// World coordinates of a cell's centre.
    pub fn map_to_world(&self, mx: u32, my: u32) -> (f64, f64) {
        let g = &self.geo;
        (g.origin_x + (mx as f64 + 0.5) * g.resolution, g.origin_y + (my as f64 + 0.5) * g.resolution)
    }

    /// A distance in metres as a whole number of cells, rounded up (costmap_2d `cellDistance`).
    pub fn cell_distance(&self, world_dist: f64) -> u32 {
        (world_dist / self.geo.resolution).ceil().max(0.0) as u32
    }

    /// Width and height in metres.
    pub fn size_in_meters(&self) -> (f64, f64) {
        (
            (self.geo.size_x as f64 - 1.0 + 0.5) * self.geo.resolution,
            (self.geo.size_y as f64 - 1.0 + 0.5) * self.geo.resolution,
        )
    }

    /// The window of the whole grid.
    pub fn full_window(&self) -> Window {
        Window { x0: 0, y0: 0, xn: self.geo.size_x, yn: self.geo.size_y }
    }

    /// Fills a window with the default value.
    pub fn reset_window(&mut self, w: Window) {
        let w = self.clip(w);
        let sx = self.geo.size_x as usize;
        for y in w.y0..w.yn {
            let row = y as usize * sx;
            self.data[row + w.x0 as usize..row + w.xn as usize].fill(self.default_value);
        }
    }

    /// Fills the whole grid with the default value.
    pub fn reset(&mut self) {
        self.data.fill(self.default_value);
    }

    /// Clips a window to the grid.
    pub fn clip(&self, w: Window) -> Window {
        Window {
            x0: w.x0.min(self.geo.size_x),
            y0: w.y0.min(self.geo.size_y),
            xn: w.xn.min(self.geo.size_x),
            yn: w.yn.min(self.geo.size_y),
        }
    }

    /// Changes size, resolution and origin; every cell becomes the default value.
    pub fn resize(&mut self, geo: GridGeometry) -> Result<(), CostmapError> {
        geo.validate()?;
        self.geo = geo;
        self.data.clear();
        self.data.resize(geo.size_x as usize * geo.size_y as usize, self.default_value);
        Ok(())
    }

    /// Moves the origin by whole cells, keeping the overlapping cells and resetting the rest
    /// (costmap_2d `updateOrigin`, used by rolling windows).
    pub fn update_origin(&mut self, new_origin_x: f64, new_origin_y: f64) {
        let g = self.geo;
        let cell_ox = ((new_origin_x - g.origin_x) / g.resolution) as i64;
        let cell_oy = ((new_origin_y - g.origin_y) / g.resolution) as i64;
        self.shift(cell_ox, cell_oy);
    }

    /// Moves the origin onto another grid-aligned origin (a layer following its master): the
    /// shift is rounded to whole cells, and the origin then equals `(x, y)` exactly.
    pub fn align_origin(&mut self, x: f64, y: f64) {
        let g = self.geo;
        let cell_ox = ((x - g.origin_x) / g.resolution).round() as i64;
        let cell_oy = ((y - g.origin_y) / g.resolution).round() as i64;
        self.shift(cell_ox, cell_oy);
        self.geo.origin_x = x;
        self.geo.origin_y = y;
    }

    fn shift(&mut self, cell_ox: i64, cell_oy: i64) {
        let g = self.geo;
        if cell_ox == 0 && cell_oy == 0 {
            return;
        }
        let (sx, sy) = (g.size_x as i64, g.size_y as i64);
        let llx = cell_ox.clamp(0, sx);
        let lly = cell_oy.clamp(0, sy);
        let urx = (cell_ox + sx).clamp(0, sx);
        let ury = (cell_oy + sy).clamp(0, sy);
        let (w, h) = ((urx - llx) as usize, (ury - lly) as usize);
        let mut keep = Vec::with_capacity(w * h);
        for y in lly..ury {
            let row = y as usize * sx as usize;
            keep.extend_from_slice(&self.data[row + llx as usize..row + urx as usize]);
        }
        self.reset();
        self.geo.origin_x = g.origin_x + cell_ox as f64 * g.resolution;
        self.geo.origin_y = g.origin_y + cell_oy as f64 * g.resolution;
        let (start_x, start_y) = ((llx - cell_ox) as usize, (lly - cell_oy) as usize);
        for (j, src) in keep.chunks_exact(w.max(1)).enumerate().take(h) {
            let row = (start_y + j) * sx as usize + start_x;
            self.data[row..row + w].copy_from_slice(&src[..w]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Costmap {
        Costmap::new(GridGeometry { size_x: 10, size_y: 5, resolution: 0.5, origin_x: -1.0, origin_y: 2.0 }, 0).unwrap()
    }

    #[test]
    fn world_map_conversion() {
        let c = grid();
        assert_eq!(c.world_to_map(-1.0, 2.0), Some((0, 0)));
        assert_eq!(c.world_to_map(3.99, 4.49), Some((9, 4)));
        assert_eq!(c.world_to_map(4.0, 3.0), None);
        assert_eq!(c.world_to_map(-1.01, 3.0), None);
        assert_eq!(c.world_to_map(f64::NAN, 3.0), None);
        assert_eq!(c.map_to_world(1, 1), (-0.25, 2.75));
        assert_eq!(c.world_to_map_clamped(-100.0, 100.0), (0, 4));
        assert_eq!(c.cell_distance(0.55), 2);
    }

    #[test]
    fn rolling_origin_keeps_overlap() {
        let mut c = grid();
        c.set_cost(5, 2, 254);
        c.set_cost(0, 0, 254);
        c.update_origin(0.0, 2.5); // two cells right, one up
        assert_eq!(c.origin(), (0.0, 2.5));
        assert_eq!(c.cost(3, 1), Some(254));
        assert_eq!(c.data().iter().filter(|&&v| v == 254).count(), 1);
    }

    #[test]
    fn bad_geometry_is_refused() {
        let g = GridGeometry { size_x: 0, size_y: 5, resolution: 0.5, origin_x: 0.0, origin_y: 0.0 };
        assert!(Costmap::new(g, 0).is_err());
        let g = GridGeometry { size_x: 5, size_y: 5, resolution: -0.5, origin_x: 0.0, origin_y: 0.0 };
        assert!(Costmap::new(g, 0).is_err());
    }
}
