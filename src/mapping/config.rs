//! The mapper's parameters, named after gmapping's where one means the same, and Karto's
//! (slam_toolbox's) for the matcher and the loop closure, which gmapping does not have.

use super::dynamic::DynamicFilter;
use super::MappingError;

/// How poses are estimated: the SLAM itself, or one of the two baselines it is measured against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Mode {
    /// Keyframes at the odometry's poses: the map a robot gets without SLAM.
    Odometry,
    /// Each keyframe matched against the previous one only, no graph, no loop closure.
    ScanToScan,
    /// Matching against the local map, a pose graph with verified loop closures.
    Graph,
}

/// Parameters of the mapper, validated by [`SlamConfig::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct SlamConfig {
    /// SLAM or a baseline (default: Graph).
    pub mode: Mode,
    /// Map resolution, metres per cell (gmapping `delta`) (default: 0.05).
    pub delta: f64,
    /// Beams are used for the map up to this range, beyond it they only clear (gmapping
    /// `maxUrange`) (default: 8.0).
    pub max_urange: f64,
    /// A keyframe after driving this far, metres (gmapping `linearUpdate`) (default: 0.2).
    pub linear_update: f64,
    /// A keyframe after turning this far, radians (gmapping `angularUpdate`) (default: 0.2).
    pub angular_update: f64,
    /// A keyframe after this many seconds even when still; ≤ 0 never (gmapping `temporalUpdate`)
    /// (default: −1).
    pub temporal_update: f64,
    /// Resolution of the matcher's likelihood grid, metres (Karto
    /// `correlation_search_space_resolution`) (default: 0.02).
    pub match_resolution: f64,
    /// Smear of the likelihood grid, metres (Karto `correlation_search_space_smear_deviation`)
    /// (default: 0.03).
    pub smear_deviation: f64,
    /// Half-width of the sequential search window, metres (half Karto's
    /// `correlation_search_space_dimension`) (default: 0.2).
    pub search_linear: f64,
    /// Half-width of the sequential search window in heading, radians (default: 0.2).
    pub search_angular: f64,
    /// Recent keyframes the local map is made of (Karto `scan_buffer_size`) (default: 15).
    pub scan_buffer_size: usize,
    /// Keyframes farther than this from the new one stay out of the local map, metres (Karto
    /// `scan_buffer_maximum_scan_distance`) (default: 8.0).
    pub scan_buffer_distance: f64,
    /// Least score of a sequential match; below it the keyframe rests on odometry (Karto
    /// `link_match_minimum_response_fine`) (default: 0.3).
    pub min_match_score: f64,
    /// Whether to look for loop closures (Karto `do_loop_closing`) (default: true).
    pub do_loop_closing: bool,
    /// Older keyframes nearer than this are loop candidates, metres (Karto
    /// `loop_search_maximum_distance`) (default: 3.0).
    pub loop_search_distance: f64,
    /// Half-width of the loop search window, metres (half Karto's `loop_search_space_dimension`)
    /// (default: 2.0).
    pub loop_search_linear: f64,
    /// Half-width of the loop search window in heading, radians (default: 0.3).
    pub loop_search_angular: f64,
    /// Least score of a loop match (Karto `loop_match_minimum_response_fine`) (default: 0.55).
    pub loop_min_score: f64,
    /// A candidate must be at least this many keyframes older (Karto
    /// `loop_match_minimum_chain_size`) (default: 10).
    pub loop_min_chain: usize,
    /// …and at least this far away along the trajectory, metres (default: 4.0).
    pub loop_min_travel: f64,
    /// A loop match must constrain every direction: the weakest eigenvalue of its position
    /// information over the strongest must reach this (rejects matches that can slide along a
    /// corridor) (default: 0.05).
    pub loop_min_isotropy: f64,
    /// Largest variance of a loop match's response along its weakest direction, m² (Karto
    /// `loop_match_maximum_variance_coarse`, there over the coarse search) (default: 0.0016, a
    /// 4 cm standard deviation).
    pub loop_max_variance: f64,
    /// Look for a loop every this many keyframes (default: 2).
    pub loop_every: usize,
    /// Odometry noise, metres per √metre driven, for the odometry edges (default: 0.02).
    pub odom_sigma_translation: f64,
    /// Odometry noise, radians per √radian turned (default: 0.02).
    pub odom_sigma_rotation: f64,
    /// Drop returns of moving things (seen-free cells of the local map, nothing occupied near)
    /// before matching and mapping; SLAM mode only; None: keep every return (default: the
    /// filter's defaults).
    pub dynamic_filter: Option<DynamicFilter>,
    /// Bounds of the map (gmapping `xmin`, `ymin`, `xmax`, `ymax`); None: the keyframes' reach
    /// (default: None; the map then grows, as gmapping's does).
    pub bounds: Option<[f64; 4]>,
}

impl Default for SlamConfig {
    fn default() -> Self {
        Self {
            mode: Mode::Graph,
            delta: 0.05,
            max_urange: 8.0,
            linear_update: 0.2,
            angular_update: 0.2,
            temporal_update: -1.0,
            match_resolution: 0.02,
            smear_deviation: 0.03,
            search_linear: 0.2,
            search_angular: 0.2,
            scan_buffer_size: 15,
            scan_buffer_distance: 8.0,
            min_match_score: 0.3,
            do_loop_closing: true,
            loop_search_distance: 3.0,
            loop_search_linear: 2.0,
            loop_search_angular: 0.3,
            loop_min_score: 0.55,
            loop_min_chain: 10,
            loop_min_travel: 4.0,
            loop_min_isotropy: 0.05,
            loop_max_variance: 0.01,
            loop_every: 2,
            odom_sigma_translation: 0.02,
            odom_sigma_rotation: 0.02,
            dynamic_filter: Some(DynamicFilter::default()),
            bounds: None,
        }
    }
}

impl SlamConfig {
    /// Checks every range; the error names the parameter.
    pub fn validate(&self) -> Result<(), MappingError> {
        let positive = [
            ("delta", self.delta),
            ("maxUrange", self.max_urange),
            ("match_resolution", self.match_resolution),
            ("smear_deviation", self.smear_deviation),
            ("search_linear", self.search_linear),
            ("search_angular", self.search_angular),
            ("scan_buffer_distance", self.scan_buffer_distance),
            ("loop_search_distance", self.loop_search_distance),
            ("loop_search_linear", self.loop_search_linear),
            ("loop_search_angular", self.loop_search_angular),
            ("odom_sigma_translation", self.odom_sigma_translation),
            ("odom_sigma_rotation", self.odom_sigma_rotation),
            ("loop_max_variance", self.loop_max_variance),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(MappingError::Config { key, why: format!("{v} must be a positive number") });
            }
        }
        for (key, v) in [("linearUpdate", self.linear_update), ("angularUpdate", self.angular_update)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(MappingError::Config { key, why: format!("{v} must be ≥ 0") });
            }
        }
        for (key, v) in [
            ("min_match_score", self.min_match_score),
            ("loop_min_score", self.loop_min_score),
            ("loop_min_isotropy", self.loop_min_isotropy),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(MappingError::Config { key, why: format!("{v} must be within 0..=1") });
            }
        }
        if self.delta > 1.0 || self.match_resolution > 0.5 {
            return Err(MappingError::Config { key: "delta", why: "cells larger than 1 m (0.5 m to match)".into() });
        }
        if self.scan_buffer_size == 0 || self.loop_every == 0 {
            return Err(MappingError::Config { key: "scan_buffer_size", why: "must be at least 1".into() });
        }
        if let Some([x0, y0, x1, y1]) = self.bounds {
            if !(x0 < x1 && y0 < y1 && [x0, y0, x1, y1].iter().all(|v| v.is_finite())) {
                return Err(MappingError::Config { key: "xmin", why: format!("[{x0}, {y0}, {x1}, {y1}] is empty") });
            }
        }
        Ok(())
    }
}
