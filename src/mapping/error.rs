//! What can go wrong when a scan or a parameter reaches the mapper.

/// Why the mapper refused a scan, an odometry pose or a parameter. The mapper keeps its state: the
/// next good scan is processed as if the refused one had never arrived.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MappingError {
    /// The scan has a different number of beams than the first one (a different laser, or a driver
    /// that changed its settings).
    #[error("scan has {got} beams, the first scan had {expected}")]
    BeamCountChanged {
        /// Beams of the first scan.
        expected: usize,
        /// Beams of this one.
        got: usize,
    },
    /// The scan's angles or range limits cannot describe a scan.
    #[error("scan geometry is unusable: {0}")]
    BadScanGeometry(String),
    /// Too few beams returned a usable range (NaN, below `range_min`, or no return).
    #[error("scan has {valid} usable returns of {beams} beams (at least {needed} needed)")]
    TooFewReturns {
        /// Returns kept.
        valid: usize,
        /// Beams in the scan.
        beams: usize,
        /// The minimum.
        needed: usize,
    },
    /// The odometry pose has a NaN or infinite component.
    #[error("odometry pose ({x}, {y}, {yaw}) is not finite")]
    NonFiniteOdometry {
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// yaw.
        yaw: f64,
    },
    /// A parameter is out of its range.
    #[error("parameter {key}: {why}")]
    Config {
        /// The parameter's name.
        key: &'static str,
        /// What is wrong with it.
        why: String,
    },
}
