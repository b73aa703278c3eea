//! A tracked person as every consumer sees it: the tracker produces it, the people layer and the
//! controllers read it, the bridge publishes it. Position and velocity in one plane frame (the
//! frame of whatever produced it), with the position's covariance.

use super::Point2;

/// One person: where, how fast, how sure.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PersonEstimate {
    /// Track id, unique among the tracks of one tracker.
    pub id: u64,
    /// Centre, metres.
    pub position: Point2,
    /// Velocity, m/s (x, y in the same frame).
    pub velocity: Point2,
    /// Position covariance [xx, xy, yy], m².
    pub covariance: [f64; 3],
    /// Body radius, metres.
    pub radius: f64,
}

impl PersonEstimate {
    /// Constant-velocity prediction of the centre `dt` seconds ahead.
    pub fn predict(&self, dt: f64) -> Point2 {
        Point2::new(self.position.x + self.velocity.x * dt, self.position.y + self.velocity.y * dt)
    }

    /// Speed, m/s.
    pub fn speed(&self) -> f64 {
        self.velocity.x.hypot(self.velocity.y)
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        [self.position.x, self.position.y, self.velocity.x, self.velocity.y, self.radius]
            .iter()
            .chain(self.covariance.iter())
            .all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predicts_along_the_velocity() {
        let p =
            PersonEstimate { position: Point2::new(1.0, 2.0), velocity: Point2::new(0.5, -1.0), ..Default::default() };
        assert_eq!(p.predict(2.0), Point2::new(2.0, 0.0));
        assert!((p.speed() - 1.25f64.sqrt()).abs() < 1e-12);
        assert!(p.is_finite());
        assert!(!PersonEstimate { radius: f64::NAN, ..p }.is_finite());
    }
}
