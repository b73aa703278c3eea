//! What the mission needs from a robot ([`FetchEnv`]: navigation, localisation, an RGB-D capture)
//! and from MACK ([`ObjectMatcher`]), so the same mission drives the embedded simulator and a ROS
//! robot.

use crate::costmap::Costmap;
use crate::geometry::Pose2;
use crate::mack::{MackError, MatchResult, Matcher, RegionEncoder, RegionProposer, RgbdMatcher, Zoom};
use crate::perception::RgbdCapture;
use crate::planning::CancelToken;
use image::RgbImage;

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
    fn capture(&mut self) -> Result<RgbdCapture, String>;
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

    /// Matches a word on an RGB-D frame (by default on its colour image alone; a matcher with
    /// RGB-D proposals uses the depth too).
    fn match_capture(&self, word: &str, cap: &RgbdCapture) -> Result<MatchResult, MackError> {
        self.match_word(word, &cap.color)
    }

    /// Several words on an RGB-D frame (by default [`ObjectMatcher::match_words`] on its colour).
    fn match_words_capture(&self, words: &[&str], cap: &RgbdCapture) -> Result<Vec<MatchResult>, MackError> {
        self.match_words(words, &cap.color)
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

impl<E: RegionEncoder, P: RegionProposer> ObjectMatcher for RgbdMatcher<'_, E, P> {
    fn match_word(&self, word: &str, img: &RgbImage) -> Result<MatchResult, MackError> {
        self.matcher.match_word(word, img)
    }

    fn match_words(&self, words: &[&str], img: &RgbImage) -> Result<Vec<MatchResult>, MackError> {
        self.matcher.match_words(words, img)
    }

    fn zoom(&self, word: &str, img: &RgbImage, bbox: [f32; 4]) -> Result<Option<Zoom>, MackError> {
        self.matcher.zoom(word, img, bbox).map(Some)
    }

    fn match_capture(&self, word: &str, cap: &RgbdCapture) -> Result<MatchResult, MackError> {
        RgbdMatcher::match_capture(self, word, cap)
    }

    fn match_words_capture(&self, words: &[&str], cap: &RgbdCapture) -> Result<Vec<MatchResult>, MackError> {
        RgbdMatcher::match_words_capture(self, words, cap)
    }
}
