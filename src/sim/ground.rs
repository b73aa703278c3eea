//! Ground truth of the hazards for labels and evaluation: point queries of height, material and
//! hazard class (`Truth::height_at`, `material_at`, `hazard_class_at`), and the class rasterised
//! on a grid (`Truth::hazard_raster`) for per-cell IoU/AUROC. The navigation stack never sees it.

use super::hazards::{FloorMaterial, HazardSpec, SlowMaterial};
use super::truth::Truth;
use crate::geometry::point_in_polygon;
use serde::Serialize;

/// What the floor (or the thing standing on it) is made of at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Material {
    /// Free floor of this material.
    Floor(FloorMaterial),
    /// A rug (slow zone).
    Rug,
    /// A cable on the floor (slow zone).
    Cable,
    /// A wet floor (slow zone).
    Wet,
    /// A glass pane.
    Glass,
    /// An obstacle below the laser plane.
    LowObstacle,
    /// Where the floor falls away.
    Drop,
    /// What the laser sees: the map's walls, the world's obstacles and tables.
    Wall,
}

/// Why a cell must not be driven on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LethalKind {
    /// A wall, an obstacle or a table (the laser sees these).
    Wall,
    /// A box below the laser plane.
    LowObstacle,
    /// A glass pane.
    Glass,
    /// A drop.
    Drop,
}

/// The hazard truth of a point, for labels and evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HazardClass {
    /// Drive as you like.
    Free,
    /// Do not drive here.
    Lethal(LethalKind),
    /// Traversable at up to `safe_speed` m/s.
    Slow {
        /// What it is.
        material: SlowMaterial,
        /// Fastest safe speed, m/s.
        safe_speed: f64,
    },
}

impl HazardClass {
    /// Lethal of any kind.
    pub fn is_lethal(&self) -> bool {
        matches!(self, HazardClass::Lethal(_))
    }
}

/// [`HazardClass`] per cell of a grid (row-major, row 0 at `origin`'s y).
#[derive(Debug, Clone, PartialEq)]
pub struct HazardRaster {
    /// World position of cell (0, 0)'s corner, metres.
    pub origin: [f64; 2],
    /// Cell side, metres.
    pub resolution: f64,
    /// Cells in x.
    pub width: usize,
    /// Cells in y.
    pub height: usize,
    /// The class at each cell's centre; a glass pane marks every cell it passes through.
    pub cells: Vec<HazardClass>,
}

impl HazardRaster {
    /// The class of cell (i, j), if inside.
    pub fn at(&self, i: usize, j: usize) -> Option<HazardClass> {
        (i < self.width && j < self.height).then(|| self.cells[j * self.width + i])
    }
}

/// Distance from (x, y) to the segment a–b.
pub(crate) fn segment_distance(a: [f64; 2], b: [f64; 2], x: f64, y: f64) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let f = if l2 > 0.0 { (((x - a[0]) * dx + (y - a[1]) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (x - a[0] - f * dx).hypot(y - a[1] - f * dy)
}

impl Truth {
    /// The hazard at a point (first in the world file's order), glass panes widened by `margin`
    /// metres on each side; walls come before hazards.
    fn hazard_at(&self, x: f64, y: f64, margin: f64) -> Option<&HazardSpec> {
        let inside = |i: usize| {
            let b = self.hazard_bounds[i];
            x >= b[0] - margin && x <= b[2] + margin && y >= b[1] - margin && y <= b[3] + margin
        };
        let pick = |want: fn(&HazardSpec) -> bool| {
            self.hazards.iter().enumerate().filter(|(i, h)| want(h) && inside(*i)).map(|(_, h)| h).find(|h| match h {
                HazardSpec::Glass { from, to, thickness, .. } => {
                    segment_distance(*from, *to, x, y) <= thickness / 2.0 + margin
                }
                HazardSpec::LowObstacle { polygon, .. }
                | HazardSpec::Drop { polygon, .. }
                | HazardSpec::SlowZone { polygon, .. } => point_in_polygon(polygon, x, y),
            })
        };
        // Solid things before the floor's: glass, low obstacles, drops, then slow zones.
        pick(|h| matches!(h, HazardSpec::Glass { .. }))
            .or_else(|| pick(|h| matches!(h, HazardSpec::LowObstacle { .. })))
            .or_else(|| pick(|h| matches!(h, HazardSpec::Drop { .. })))
            .or_else(|| pick(|h| matches!(h, HazardSpec::SlowZone { .. })))
    }

    /// Height of what stands at a point, metres: > 0 the top of an obstacle (a table's height, 1 m
    /// for the world's obstacles, the camera's `wall_height` for the map's walls), < 0 the depth
    /// of a drop, 0 the floor.
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        if self.solid_at(x, y) {
            if let Some(t) =
                self.tables.iter().filter(|t| point_in_polygon(&t.polygon, x, y)).map(|t| t.height).reduce(f64::max)
            {
                return t;
            }
            if self.obstacles.iter().any(|o| point_in_polygon(o, x, y)) {
                return 1.0;
            }
            return self.wall_height;
        }
        match self.hazard_at(x, y, 0.0) {
            Some(HazardSpec::Glass { height, .. }) | Some(HazardSpec::LowObstacle { height, .. }) => *height,
            Some(HazardSpec::Drop { depth, .. }) => -depth,
            _ => 0.0,
        }
    }

    /// What is at a point (off the map counts as wall).
    pub fn material_at(&self, x: f64, y: f64) -> Material {
        if self.solid_at(x, y) {
            return Material::Wall;
        }
        match self.hazard_at(x, y, 0.0) {
            Some(HazardSpec::Glass { .. }) => Material::Glass,
            Some(HazardSpec::LowObstacle { .. }) => Material::LowObstacle,
            Some(HazardSpec::Drop { .. }) => Material::Drop,
            Some(HazardSpec::SlowZone { material: SlowMaterial::Rug, .. }) => Material::Rug,
            Some(HazardSpec::SlowZone { material: SlowMaterial::Cable, .. }) => Material::Cable,
            Some(HazardSpec::SlowZone { material: SlowMaterial::Wet, .. }) => Material::Wet,
            None => Material::Floor(self.floor_material_at(x, y)),
        }
    }

    /// The floor's own material at a point (the last floor area containing it, else the world's).
    pub fn floor_material_at(&self, x: f64, y: f64) -> FloorMaterial {
        (self.floor_areas.iter().rev())
            .find(|f| f.polygon.as_ref().is_some_and(|p| point_in_polygon(p, x, y)))
            .map_or(self.floor, |f| f.material)
    }

    /// The hazard class at a point.
    pub fn hazard_class_at(&self, x: f64, y: f64) -> HazardClass {
        self.class_with_margin(x, y, 0.0)
    }

    fn class_with_margin(&self, x: f64, y: f64, margin: f64) -> HazardClass {
        if self.solid_at(x, y) {
            return HazardClass::Lethal(LethalKind::Wall);
        }
        match self.hazard_at(x, y, margin) {
            Some(HazardSpec::Glass { .. }) => HazardClass::Lethal(LethalKind::Glass),
            Some(HazardSpec::LowObstacle { .. }) => HazardClass::Lethal(LethalKind::LowObstacle),
            Some(HazardSpec::Drop { .. }) => HazardClass::Lethal(LethalKind::Drop),
            Some(HazardSpec::SlowZone { material, safe_speed, .. }) => {
                HazardClass::Slow { material: *material, safe_speed: *safe_speed }
            }
            None => HazardClass::Free,
        }
    }

    /// The hazard class of every cell of a `width` × `height` grid of `resolution` m cells whose
    /// corner is at `origin` (cell centres; a glass pane marks each cell it crosses).
    pub fn hazard_raster(&self, origin: [f64; 2], resolution: f64, width: usize, height: usize) -> HazardRaster {
        let mut cells = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                let (x, y) = (origin[0] + (i as f64 + 0.5) * resolution, origin[1] + (j as f64 + 0.5) * resolution);
                cells.push(self.class_with_margin(x, y, resolution / 2.0));
            }
        }
        HazardRaster { origin, resolution, width, height, cells }
    }
}
