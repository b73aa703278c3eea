//! Robot footprints exactly as costmap_2d builds them: a polygon, or `robot_radius` turned into a
//! 16-sided polygon; `footprint_padding` added per axis; points stored as float32
//! (geometry_msgs/Point32), and inscribed/circumscribed radii from those points.

use super::{Point2, Pose2};
use parry2d::math::Point as PPoint;
use parry2d::shape::ConvexPolygon;

/// Why a footprint specification was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum FootprintError {
    /// The footprint string is not `[[x, y], [x, y], ...]`.
    #[error("footprint string {text:?} is malformed: {reason}")]
    Malformed {
        /// The text as given.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A polygon footprint needs at least three points.
    #[error("a footprint needs at least three points, got {0}")]
    TooFewPoints(usize),
    /// A coordinate or radius is NaN or infinite.
    #[error("footprint value {0} is not finite")]
    NotFinite(f64),
    /// A negative robot radius.
    #[error("robot_radius must be >= 0, got {0}")]
    NegativeRadius(f64),
}

/// A padded robot footprint in the robot frame, with its derived radii.
#[derive(Debug, Clone, PartialEq)]
pub struct Footprint {
    points: Vec<Point2>,
    inscribed_radius: f64,
    circumscribed_radius: f64,
}

fn sign0(x: f64) -> f64 {
    if x < 0.0 {
        -1.0
    } else if x > 0.0 {
        1.0
    } else {
        0.0
    }
}

impl Footprint {
    /// A footprint from an unpadded polygon and the padding, as costmap_2d's `padFootprint` does:
    /// each coordinate moves away from zero by `padding` (a coordinate of exactly 0 stays).
    pub fn from_polygon(points: &[Point2], padding: f64) -> Result<Self, FootprintError> {
        if points.len() < 3 {
            return Err(FootprintError::TooFewPoints(points.len()));
        }
        for v in points.iter().flat_map(|p| [p.x, p.y]).chain([padding]) {
            if !v.is_finite() {
                return Err(FootprintError::NotFinite(v));
            }
        }
        let padded: Vec<Point2> = points
            .iter()
            .map(|p| {
                // costmap_2d keeps the footprint as geometry_msgs/Point32 (float32).
                let x = (p.x + sign0(p.x) * padding) as f32 as f64;
                let y = (p.y + sign0(p.y) * padding) as f32 as f64;
                Point2::new(x, y)
            })
            .collect();
        let (inscribed_radius, circumscribed_radius) = min_max_distances(&padded);
        Ok(Self { points: padded, inscribed_radius, circumscribed_radius })
    }

    /// The 16-gon costmap_2d's `makeFootprintFromRadius` makes, padded.
    pub fn from_radius(radius: f64, padding: f64) -> Result<Self, FootprintError> {
        if !radius.is_finite() {
            return Err(FootprintError::NotFinite(radius));
        }
        if radius < 0.0 {
            return Err(FootprintError::NegativeRadius(radius));
        }
        let n = 16;
        let pts: Vec<Point2> = (0..n)
            .map(|i| {
                let a = i as f64 * 2.0 * std::f64::consts::PI / n as f64;
                Point2::new(a.cos() * radius, a.sin() * radius)
            })
            .collect();
        Self::from_polygon(&pts, padding)
    }

    /// Parses costmap_2d's string form `"[[x, y], [x, y], ...]"`.
    pub fn parse_points(text: &str) -> Result<Vec<Point2>, FootprintError> {
        let bad = |reason: &str| FootprintError::Malformed { text: text.to_string(), reason: reason.to_string() };
        let value: crate::params::Value = crate::params::from_str(text).map_err(|e| bad(&e.to_string()))?;
        let seq = value.as_sequence().ok_or_else(|| bad("expected a list of [x, y] points"))?;
        seq.iter()
            .map(|p| {
                let xy = p.as_sequence().ok_or_else(|| bad("each point must be a list [x, y]"))?;
                if xy.len() != 2 {
                    return Err(bad("each point must have exactly two coordinates"));
                }
                let num = |v: &crate::params::Value| v.as_f64().ok_or_else(|| bad("coordinates must be numbers"));
                Ok(Point2::new(num(&xy[0])?, num(&xy[1])?))
            })
            .collect()
    }

    /// The padded polygon, robot frame.
    pub fn points(&self) -> &[Point2] {
        &self.points
    }

    /// Smallest distance from the robot centre to the footprint's edges or vertices (metres).
    pub fn inscribed_radius(&self) -> f64 {
        self.inscribed_radius
    }

    /// Largest distance from the robot centre to the footprint's vertices (metres).
    pub fn circumscribed_radius(&self) -> f64 {
        self.circumscribed_radius
    }

    /// The polygon placed at `pose`, in the parent frame.
    pub fn transformed(&self, pose: &Pose2) -> Vec<Point2> {
        self.points.iter().map(|p| pose.transform_point(*p)).collect()
    }

    /// Whether a point of the robot frame lies inside the footprint's convex hull (parry2d).
    pub fn contains(&self, p: Point2) -> bool {
        let pts: Vec<PPoint<f32>> = self.points.iter().map(|q| PPoint::new(q.x as f32, q.y as f32)).collect();
        match ConvexPolygon::from_convex_hull(&pts) {
            Some(poly) => {
                use parry2d::query::PointQuery;
                poly.contains_local_point(&PPoint::new(p.x as f32, p.y as f32))
            }
            None => false,
        }
    }
}

fn distance_to_segment(p: Point2, a: Point2, b: Point2) -> f64 {
    let (c, d) = (b.x - a.x, b.y - a.y);
    let dot = (p.x - a.x) * c + (p.y - a.y) * d;
    let len_sq = c * c + d * d;
    let t = dot / len_sq;
    let (xx, yy) = if t < 0.0 {
        (a.x, a.y)
    } else if t > 1.0 {
        (b.x, b.y)
    } else {
        (a.x + t * c, a.y + t * d)
    };
    (p.x - xx).hypot(p.y - yy)
}

/// costmap_2d's `calculateMinAndMaxDistances`: over every vertex and edge.
fn min_max_distances(points: &[Point2]) -> (f64, f64) {
    let o = Point2::new(0.0, 0.0);
    let mut min_d = f64::MAX;
    let mut max_d = 0.0f64;
    for i in 0..points.len() {
        let a = points[i];
        let b = points[(i + 1) % points.len()];
        let vertex = a.x.hypot(a.y);
        let edge = distance_to_segment(o, a, b);
        min_d = min_d.min(vertex.min(edge));
        max_d = max_d.max(vertex.max(edge));
    }
    (min_d, max_d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_with_padding_matches_costmap_2d() {
        // Measured on costmap_2d (noetic): robot_radius 0.2 + padding 0.01.
        let f = Footprint::from_radius(0.2, 0.01).unwrap();
        assert_eq!(f.points().len(), 16);
        assert!((f.inscribed_radius() - 0.205879).abs() < 1e-6, "{}", f.inscribed_radius());
        assert!((f.circumscribed_radius() - 0.214142).abs() < 1e-6, "{}", f.circumscribed_radius());
    }

    #[test]
    fn rectangle_radii() {
        let pts = Footprint::parse_points("[[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]]").unwrap();
        let f = Footprint::from_polygon(&pts, 0.0).unwrap();
        assert!((f.inscribed_radius() - 0.2).abs() < 1e-6);
        assert!((f.circumscribed_radius() - 0.13f64.sqrt()).abs() < 1e-6);
        assert!(f.contains(Point2::new(0.29, 0.19)));
        assert!(!f.contains(Point2::new(0.31, 0.0)));
    }

    #[test]
    fn bad_specs_are_refused() {
        assert_eq!(Footprint::from_polygon(&[Point2::new(0.0, 1.0)], 0.0), Err(FootprintError::TooFewPoints(1)));
        assert!(matches!(Footprint::parse_points("[[0.1, 0.2], [0.3]]"), Err(FootprintError::Malformed { .. })));
        assert!(matches!(Footprint::parse_points("[[a, 0.2]]"), Err(FootprintError::Malformed { .. })));
        assert_eq!(Footprint::from_radius(-1.0, 0.0), Err(FootprintError::NegativeRadius(-1.0)));
        assert!(matches!(Footprint::from_radius(f64::NAN, 0.0), Err(FootprintError::NotFinite(_))));
    }
}
