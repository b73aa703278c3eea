//! People from the 2D laser: the scan cut into clusters at range jumps, clusters classified as
//! legs (paired when close) or a torso-sized arc (`detect`), and a constant-velocity Kalman
//! tracker with Mahalanobis gating, greedy nearest-neighbour association, track birth after a few
//! hits, death after a keep time that is longer while the person is hidden (`tracker`). People
//! from another source (a camera, an external tracker) enter the same association as detections
//! with their own covariance. `mota` scores tracks against ground truth (CLEAR MOT).
//!
//! Everything takes its time from the caller (scan stamps); nothing here reads a clock.

mod config;
mod detect;
mod mota;
mod tracker;
mod view;

pub use config::{PeopleError, PeopleTrackerConfig};
pub use detect::{detect_people, segment_scan, Cluster, Detection, DetectionKind};
pub use mota::MotaAccumulator;
pub use tracker::PeopleTracker;
pub use view::{ScanView, Visibility};
