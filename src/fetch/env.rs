//! What the mission needs from a robot ([`FetchEnv`]: navigation, localisation, an RGB-D capture)
//! and from MACK ([`ObjectMatcher`]), so the same mission drives the embedded simulator and a ROS
//! robot.

use super::projection::{
    project_target, CameraIntrinsics, CameraMount, DepthImage, ProjectionConfig, ProjectionError, TargetEstimate,
};
use super::segment::{segment_object, ObjectSegment, SegmentConfig, SegmentError};
use crate::costmap::Costmap;
use crate::geometry::Pose2;
use crate::mack::{MackError, MatchResult, Matcher, RegionEncoder, RegionProposer, Zoom};
use crate::planning::CancelToken;
use image::RgbImage;
use nalgebra::Isometry3;

/// One RGB-D capture with everything [`project_target`] needs.
#[derive(Debug, Clone)]
pub struct Capture {
    /// The colour image.
    pub color: RgbImage,
    /// Its intrinsics.
    pub color_intrinsics: CameraIntrinsics,
    /// The depth image (metres).
    pub depth: DepthImage,
    /// Its intrinsics.
    pub depth_intrinsics: CameraIntrinsics,
    /// Depth optical frame → colour optical frame.
    pub depth_to_color: Isometry3<f64>,
    /// The depth camera on the base.
    pub depth_mount: CameraMount,
    /// The robot's (estimated) pose in the map when the images were taken.
    pub robot_pose: Pose2,
}

impl Capture {
    /// Projects a colour-image box of this capture to the map (§3.4, [`project_target`]).
    pub fn locate(&self, bbox: [f32; 4], cfg: &ProjectionConfig) -> Result<TargetEstimate, ProjectionError> {
        let p = self.robot_pose;
        project_target(
            bbox.map(f64::from),
            &self.depth,
            &self.depth_intrinsics,
            &self.color_intrinsics,
            &self.depth_to_color,
            &self.depth_mount,
            (p.x, p.y, p.yaw),
            cfg,
        )
    }

    /// Cuts out the object a colour-image box points at ([`segment_object`]).
    pub fn segment(
        &self,
        bbox: [f32; 4],
        proj: &ProjectionConfig,
        cfg: &SegmentConfig,
    ) -> Result<ObjectSegment, SegmentError> {
        let p = self.robot_pose;
        segment_object(
            bbox.map(f64::from),
            &self.depth,
            &self.depth_intrinsics,
            &self.color_intrinsics,
            &self.depth_to_color,
            &self.depth_mount,
            (p.x, p.y, p.yaw),
            proj,
            cfg,
        )
    }
}

/// How a drive ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrival {
    /// The navigation stack reports the goal reached.
    pub reached: bool,
    /// Its words.
    pub reason: String,
    /// Metres driven on the way.
    pub driven_m: f64,
}

/// What the mission needs from a robot.
pub trait FetchEnv {
    /// The global costmap, map frame.
    fn costmap(&self) -> &Costmap;
    /// The robot's localised pose in the map.
    fn pose(&self) -> Pose2;
    /// Seconds (simulated or wall), for the mission's time bound.
    fn time(&self) -> f64;
    /// Drives to `goal` (blocking) for at most `timeout_s`; `tolerance` is the planner's goal
    /// tolerance (move_base's `make_plan` tolerance; `None`: the configured default). `Err` when the
    /// drive could not even start.
    fn navigate(
        &mut self,
        goal: Pose2,
        tolerance: Option<f64>,
        timeout_s: f64,
        cancel: &CancelToken,
    ) -> Result<Arrival, String>;
    /// An RGB-D capture from where the robot stands.
    fn capture(&mut self) -> Result<Capture, String>;
    /// Zero velocity, now.
    fn stop(&mut self);
}

/// Matches a vocabulary word against an image (MACK, §3.3).
pub trait ObjectMatcher {
    /// The match (S_max, δ, S_M, best box).
    fn match_word(&self, word: &str, img: &RgbImage) -> Result<MatchResult, MackError>;

    /// Several words against one image (by default one [`ObjectMatcher::match_word`] each).
    fn match_words(&self, words: &[&str], img: &RgbImage) -> Result<Vec<MatchResult>, MackError> {
        words.iter().map(|w| self.match_word(w, img)).collect()
    }

    /// A closer look at one box against the whole vocabulary ([`Matcher::zoom`]); `None` when
    /// the matcher has no such check (the box is then taken as the word's).
    fn zoom(&self, _word: &str, _img: &RgbImage, _bbox: [f32; 4]) -> Result<Option<Zoom>, MackError> {
        Ok(None)
    }
}

impl<E: RegionEncoder, P: RegionProposer> ObjectMatcher for Matcher<'_, E, P> {
    fn match_word(&self, word: &str, img: &RgbImage) -> Result<MatchResult, MackError> {
        Matcher::match_word(self, word, img)
    }

    fn match_words(&self, words: &[&str], img: &RgbImage) -> Result<Vec<MatchResult>, MackError> {
        Matcher::match_words(self, words, img)
    }

    fn zoom(&self, word: &str, img: &RgbImage, bbox: [f32; 4]) -> Result<Option<Zoom>, MackError> {
        Matcher::zoom(self, word, img, bbox).map(Some)
    }
}
