//! Update bounds (world frame, can only grow) and update windows (cells, half-open).

/// The world-frame area layers have touched in this update cycle. It starts empty and can only
/// grow: there is no method that shrinks it, so costmap_2d's run-time "Illegal bounds change"
/// warning cannot happen here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    min_x: f64,
    min_y: f64,
    max_x: f64,
    max_y: f64,
}

impl Bounds {
    /// Touches nothing.
    pub fn empty() -> Self {
        Self { min_x: 1e30, min_y: 1e30, max_x: -1e30, max_y: -1e30 }
    }

    /// Touches everything (costmap_2d uses ±float max for this).
    pub fn everything() -> Self {
        Self { min_x: -(f32::MAX as f64), min_y: -(f32::MAX as f64), max_x: f32::MAX as f64, max_y: f32::MAX as f64 }
    }

    /// Grows to include a point.
    pub fn touch(&mut self, x: f64, y: f64) {
        self.min_x = self.min_x.min(x);
        self.min_y = self.min_y.min(y);
        self.max_x = self.max_x.max(x);
        self.max_y = self.max_y.max(y);
    }

    /// Grows to include another bounds.
    pub fn include(&mut self, other: &Bounds) {
        if !other.is_empty() {
            self.touch(other.min_x, other.min_y);
            self.touch(other.max_x, other.max_y);
        }
    }

    /// Grows by `margin` metres on every side (no effect when empty or for negative margins).
    pub fn grow(&mut self, margin: f64) {
        if !self.is_empty() && margin > 0.0 {
            self.min_x -= margin;
            self.min_y -= margin;
            self.max_x += margin;
            self.max_y += margin;
        }
    }

    /// Whether nothing has been touched.
    pub fn is_empty(&self) -> bool {
        self.min_x > self.max_x || self.min_y > self.max_y
    }

    /// (min_x, min_y, max_x, max_y), metres.
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        (self.min_x, self.min_y, self.max_x, self.max_y)
    }
}

/// A half-open rectangle of cells `[x0, xn) × [y0, yn)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub xn: u32,
    /// One past the last row.
    pub yn: u32,
}

impl Window {
    /// Whether the window holds no cell.
    pub fn is_empty(&self) -> bool {
        self.xn <= self.x0 || self.yn <= self.y0
    }

    /// Number of cells in the window.
    pub fn cells(&self) -> usize {
        if self.is_empty() {
            0
        } else {
            (self.xn - self.x0) as usize * (self.yn - self.y0) as usize
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_only_grow() {
        let mut b = Bounds::empty();
        assert!(b.is_empty());
        b.grow(1.0);
        assert!(b.is_empty());
        b.touch(1.0, 2.0);
        b.touch(-1.0, 0.5);
        assert_eq!(b.extent(), (-1.0, 0.5, 1.0, 2.0));
        b.include(&Bounds::empty());
        assert_eq!(b.extent(), (-1.0, 0.5, 1.0, 2.0));
        b.grow(0.5);
        assert_eq!(b.extent(), (-1.5, 0.0, 1.5, 2.5));
    }
}
