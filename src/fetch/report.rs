//! What a mission tells: the [`Stage`] it is in, [`Feedback`] on the way, and the [`FetchReport`]
//! at its end.

/// Where a mission is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Understanding the command.
    Parse,
    /// Screening key-points.
    Keypoints,
    /// Driving to a key-point.
    Travel,
    /// Looking for the object.
    Match,
    /// Projecting the match into the map.
    Locate,
    /// Driving to the approach pose.
    Approach,
    /// Ended, at the object.
    Done,
    /// Ended without it.
    Failed,
}

impl Stage {
    /// Its name, as the ROS feedback carries it.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Parse => "parse",
            Stage::Keypoints => "keypoints",
            Stage::Travel => "travel",
            Stage::Match => "match",
            Stage::Locate => "locate",
            Stage::Approach => "approach",
            Stage::Done => "done",
            Stage::Failed => "failed",
        }
    }
}

/// Progress of a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Feedback {
    /// The stage.
    pub stage: Stage,
    /// The key-point being visited (index into [`FetchReport::keypoints`]).
    pub keypoint: Option<usize>,
    /// The last S_max.
    pub s_max: Option<f32>,
    /// A line for the log.
    pub text: String,
}

/// One look at a key-point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MatchRecord {
    /// Key-point index.
    pub keypoint: usize,
    /// The robot's pose at the capture [x, y, yaw].
    pub pose: [f64; 3],
    /// S_max (eq. 3).
    pub s_max: f32,
    /// δ of the word.
    pub delta: f32,
    /// S_M (eq. 4).
    pub matched: bool,
    /// Best box [x0, y0, x1, y1] in colour pixels.
    pub bbox: [f32; 4],
}

/// The result of a mission.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FetchReport {
    /// Ended at the object (for the mission: the approach pose was reached).
    pub success: bool,
    /// Why it ended.
    pub reason: String,
    /// The object asked for (vocabulary name), empty if the command was not understood.
    pub object: String,
    /// The room named, if any.
    pub room: Option<String>,
    /// Key-points after optimisation, in the order screened [[x, y, yaw], ...].
    pub keypoints: Vec<[f64; 3]>,
    /// Key-points before optimisation (the navigable random waypoints).
    pub keypoints_before: Vec<[f64; 3]>,
    /// Key-point indices in the order visited.
    pub visited: Vec<usize>,
    /// Every look.
    pub matches: Vec<MatchRecord>,
    /// The projected target, map frame.
    pub target_map_xy: Option<[f64; 2]>,
    /// The chosen approach pose [x, y, yaw].
    pub approach_pose: Option<[f64; 3]>,
    /// Every approach candidate examined [x, y, yaw, valid (1/0)].
    pub approach_candidates: Vec<[f64; 4]>,
    /// Metres driven.
    pub path_length_m: f64,
    /// Seconds from start to end.
    pub time_s: f64,
    /// The step-by-step log.
    pub log: Vec<String>,
}
