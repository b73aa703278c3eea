//! Labels without a human: what the robot learned about the floor by driving on it. Cells swept
//! by the true footprint without incident are traversable (with the fastest speed driven over
//! them); a bumper contact or a cliff trigger makes the cells around its point a hazard; a slow-zone
//! incident (slip, bump) marks the cells under the robot as a slow zone. Hazard evidence wins over
//! traversable evidence in the same cell (a contact point lies on the obstacle's edge, swept cells
//! beside it stay traversable).

use crate::geometry::{point_in_polygon, Point2};
use std::collections::HashMap;

/// A cell's label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Label {
    /// Hazard (bumped, cliff) or traversable (driven over).
    pub hazard: bool,
    /// Slow zone (an incident here), not one (driven over at `fast_speed` or more without one),
    /// or unknown.
    pub slow: Option<bool>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Cell {
    driven: bool,
    max_speed: f64,
    hazard: bool,
    hazard_near: bool,
    slow_incident: bool,
}

/// The labels of one collection run, on a world-anchored grid.
#[derive(Debug, Clone)]
pub struct LabelMap {
    resolution: f64,
    /// Speed at and above which driving over a cell without incident says it is no slow zone.
    fast_speed: f64,
    cells: HashMap<(i64, i64), Cell>,
}

impl LabelMap {
    /// An empty map of `resolution` metres per cell.
    pub fn new(resolution: f64, fast_speed: f64) -> Self {
        Self { resolution: resolution.max(0.01), fast_speed, cells: HashMap::new() }
    }

    fn key(&self, x: f64, y: f64) -> (i64, i64) {
        ((x / self.resolution).floor() as i64, (y / self.resolution).floor() as i64)
    }

    fn cells_in(&self, outline: &[Point2]) -> Vec<(i64, i64)> {
        if outline.len() < 3 || outline.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
            return Vec::new();
        }
        let poly: Vec<[f64; 2]> = outline.iter().map(|p| [p.x, p.y]).collect();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in outline {
            (x0, y0, x1, y1) = (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y));
        }
        let (k0, k1) = (self.key(x0, y0), self.key(x1, y1));
        let r = self.resolution;
        let mut out = Vec::new();
        for ky in k0.1..=k1.1 {
            for kx in k0.0..=k1.0 {
                if point_in_polygon(&poly, (kx as f64 + 0.5) * r, (ky as f64 + 0.5) * r) {
                    out.push((kx, ky));
                }
            }
        }
        out
    }

    /// The robot's true footprint `outline` (map frame) was here at `speed` m/s, no incident.
    pub fn drove(&mut self, outline: &[Point2], speed: f64) {
        for k in self.cells_in(outline) {
            let c = self.cells.entry(k).or_default();
            c.driven = true;
            c.max_speed = c.max_speed.max(speed.abs());
        }
    }

    /// A bumper contact or a cliff trigger at `p`: the cells within `radius` are a hazard, and
    /// those within `extent` that were never driven over (the thing touched goes on beyond the
    /// contact; the floor the robot stood on does not).
    pub fn hazard_at(&mut self, p: Point2, radius: f64, extent: f64) {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return;
        }
        let k = self.key(p.x, p.y);
        self.cells.entry(k).or_default().hazard = true;
        let far = radius.max(extent).max(0.0);
        let n = (far / self.resolution).ceil() as i64;
        for dy in -n..=n {
            for dx in -n..=n {
                let (cx, cy) = ((k.0 + dx) as f64 + 0.5, (k.1 + dy) as f64 + 0.5);
                let d = (cx * self.resolution - p.x).hypot(cy * self.resolution - p.y) - 0.5 * self.resolution;
                if d <= radius {
                    self.cells.entry((k.0 + dx, k.1 + dy)).or_default().hazard = true;
                } else if d <= extent {
                    self.cells.entry((k.0 + dx, k.1 + dy)).or_default().hazard_near = true;
                }
            }
        }
    }

    /// A slow-zone incident with the robot's footprint at `outline`.
    pub fn slow_incident(&mut self, outline: &[Point2]) {
        for k in self.cells_in(outline) {
            self.cells.entry(k).or_default().slow_incident = true;
        }
    }

    /// The label of the cell holding (`x`, `y`), if the run learned one.
    pub fn label_at(&self, x: f64, y: f64) -> Option<Label> {
        let c = self.cells.get(&self.key(x, y))?;
        if c.hazard {
            return Some(Label { hazard: true, slow: None });
        }
        if !c.driven && !c.slow_incident {
            return c.hazard_near.then_some(Label { hazard: true, slow: None });
        }
        let slow = if c.slow_incident {
            Some(true)
        } else if c.max_speed >= self.fast_speed {
            Some(false)
        } else {
            None
        };
        Some(Label { hazard: false, slow })
    }

    /// Labelled cells: (hazard, traversable, slow).
    pub fn counts(&self) -> (usize, usize, usize) {
        let h = self.cells.values().filter(|c| c.hazard || (c.hazard_near && !c.driven && !c.slow_incident)).count();
        let t = self.cells.values().filter(|c| !c.hazard && c.driven).count();
        let s = self.cells.values().filter(|c| !c.hazard && c.slow_incident).count();
        (h, t, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(cx: f64, cy: f64, r: f64) -> Vec<Point2> {
        vec![
            Point2::new(cx - r, cy - r),
            Point2::new(cx + r, cy - r),
            Point2::new(cx + r, cy + r),
            Point2::new(cx - r, cy + r),
        ]
    }

    #[test]
    fn a_known_drive_over_a_known_hazard_gives_the_known_labels() {
        // Drive along y = 0 from x = 0 to 2 at 0.5 m/s, bump at (2.3, 0), slip on a wet patch
        // around x = 1.
        let mut m = LabelMap::new(0.05, 0.3);
        let mut x = 0.0;
        while x <= 2.0 {
            if (0.9..1.1).contains(&x) {
                m.slow_incident(&square(x, 0.0, 0.2));
            } else {
                m.drove(&square(x, 0.0, 0.2), 0.5);
            }
            x += 0.05;
        }
        m.hazard_at(Point2::new(2.3, 0.0), 0.05, 0.15);
        assert_eq!(m.label_at(0.5, 0.1), Some(Label { hazard: false, slow: Some(false) }));
        assert_eq!(m.label_at(1.0, 0.0), Some(Label { hazard: false, slow: Some(true) }));
        assert_eq!(m.label_at(2.3, 0.0), Some(Label { hazard: true, slow: None }));
        assert_eq!(m.label_at(2.33, 0.03), Some(Label { hazard: true, slow: None }));
        // Never driven, never bumped: no label.
        assert_eq!(m.label_at(0.5, 1.0), None);
        assert_eq!(m.label_at(2.6, 0.0), None);
        // Beyond the contact, never driven: the thing goes on; driven cells stay traversable.
        assert_eq!(m.label_at(2.42, 0.0), Some(Label { hazard: true, slow: None }));
        assert_eq!(m.label_at(2.12, 0.0), Some(Label { hazard: false, slow: Some(false) }));
        let (h, t, s) = m.counts();
        assert!(h >= 3 && t > 100 && s > 20, "{h} {t} {s}");
    }

    #[test]
    fn hazard_evidence_wins_and_a_slow_drive_says_nothing_of_slow_zones() {
        let mut m = LabelMap::new(0.05, 0.3);
        m.drove(&square(0.0, 0.0, 0.2), 0.1);
        m.hazard_at(Point2::new(0.0, 0.0), 0.0, 0.0);
        assert_eq!(m.label_at(0.0, 0.0), Some(Label { hazard: true, slow: None }));
        assert_eq!(m.label_at(0.1, 0.1), Some(Label { hazard: false, slow: None }));
        // Bad input is ignored.
        m.hazard_at(Point2::new(f64::NAN, 0.0), 0.1, 0.1);
        m.drove(&[Point2::new(0.0, 0.0)], 1.0);
        m.drove(&square(f64::INFINITY, 0.0, 0.2), 1.0);
        assert_eq!(m.counts().0, 1);
    }
}
