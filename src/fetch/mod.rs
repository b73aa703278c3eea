//! Object fetch after Yuan et al., "Multimodal Pretrained Knowledge for Real-world Object
//! Navigation", on the robot's side: command parsing, key-point screening, locating a match
//! (with [`crate::perception`]'s depth-to-map projection and segmentation), ring-sampled approach poses, and the mission that
//! runs them ([`run_fetch`]). MACK retrieval itself lives in [`crate::mack`].

pub mod approach;
pub mod command;
mod config;
mod env;
pub mod keypoints;
pub mod locate;
mod mission;
mod report;

pub use config::{default_room_synonyms, FetchConfig, FetchConfigError, RoomSpec, VisitOrder};
pub use env::{Arrival, FetchEnv, ObjectMatcher};
pub use mission::{run_fetch, FetchError};
pub use report::{Feedback, FetchReport, MatchRecord, Stage};
