//! A laser scan checked and reduced to what mapping uses: per beam its angle, its range and
//! whether it hit something (a beam without a return still clears free space up to the usable range,
//! as gmapping's `maxUrange`).

use super::MappingError;
use crate::geometry::{LaserScan, Point2};

/// One beam: angle in the robot frame, range (metres, at most the usable range) and whether the
/// range ends on an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    /// Angle in the robot frame, radians.
    pub angle_rad: f32,
    /// Range, metres.
    pub range_m: f32,
    /// Whether the beam ended on an obstacle (false: free space only).
    pub hit: bool,
}

/// A checked scan: its beams, and the hits as points in the robot frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanBeams {
    /// Every beam with a usable reading.
    pub beams: Vec<Beam>,
    /// The hits, robot frame, metres.
    pub points: Vec<Point2>,
    /// NaN readings skipped.
    pub nan: usize,
}

/// Fewest hits a scan must have to be matched.
pub const MIN_RETURNS: usize = 10;

/// Checks `scan` and splits it into beams. Readings that are NaN or below `range_min` are dropped;
/// readings at or beyond `range_max` (or infinite) are no return and clear up to `usable_m`;
/// returns beyond `usable_m` are clipped there and clear only (gmapping's `maxUrange`).
pub fn scan_beams(scan: &LaserScan, usable_m: f64) -> Result<ScanBeams, MappingError> {
    let bad = |why: String| Err(MappingError::BadScanGeometry(why));
    if !scan.angle_min.is_finite() || !scan.angle_increment.is_finite() || scan.angle_increment == 0.0 {
        return bad(format!("angle_min {} angle_increment {}", scan.angle_min, scan.angle_increment));
    }
    if !(scan.range_max.is_finite() && scan.range_max > 0.0 && scan.range_min.is_finite())
        || scan.range_min >= scan.range_max
    {
        return bad(format!("range_min {} range_max {}", scan.range_min, scan.range_max));
    }
    let usable = (usable_m as f32).min(scan.range_max);
    let mut out = ScanBeams { beams: Vec::with_capacity(scan.ranges.len()), points: Vec::new(), nan: 0 };
    for (i, &r) in scan.ranges.iter().enumerate() {
        let angle = scan.angle_min + scan.angle_increment * i as f32;
        if r.is_nan() {
            out.nan += 1;
            continue;
        }
        if r < scan.range_min {
            continue;
        }
        let (range, hit) = if r >= scan.range_max || r > usable { (usable, false) } else { (r, true) };
        out.beams.push(Beam { angle_rad: angle, range_m: range, hit });
        if hit {
            let (s, c) = f64::from(angle).sin_cos();
            out.points.push(Point2::new(c * f64::from(r), s * f64::from(r)));
        }
    }
    if out.points.len() < MIN_RETURNS {
        return Err(MappingError::TooFewReturns {
            valid: out.points.len(),
            beams: scan.ranges.len(),
            needed: MIN_RETURNS,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: Vec<f32>) -> LaserScan {
        LaserScan { angle_min: -1.0, angle_increment: 0.01, range_min: 0.1, range_max: 8.0, ranges }
    }

    #[test]
    fn nan_and_short_readings_are_dropped_far_ones_clear_only() {
        let mut r = vec![2.0f32; 50];
        r[0] = f32::NAN;
        r[1] = 0.01;
        r[2] = f32::INFINITY;
        r[3] = 7.0;
        let b = scan_beams(&scan(r), 5.0).unwrap();
        assert_eq!(b.nan, 1);
        assert_eq!(b.beams.len(), 48);
        assert_eq!(b.points.len(), 46);
        assert!(!b.beams[0].hit && b.beams[0].range_m == 5.0);
        assert!(!b.beams[1].hit && b.beams[1].range_m == 5.0);
    }

    #[test]
    fn all_nan_is_a_typed_error() {
        let e = scan_beams(&scan(vec![f32::NAN; 100]), 8.0).unwrap_err();
        assert_eq!(e, MappingError::TooFewReturns { valid: 0, beams: 100, needed: MIN_RETURNS });
    }

    #[test]
    fn broken_geometry_is_a_typed_error() {
        let mut s = scan(vec![1.0; 100]);
        s.angle_increment = f32::NAN;
        assert!(matches!(scan_beams(&s, 8.0), Err(MappingError::BadScanGeometry(_))));
        let mut s = scan(vec![1.0; 100]);
        s.range_max = 0.05;
        assert!(matches!(scan_beams(&s, 8.0), Err(MappingError::BadScanGeometry(_))));
    }
}
