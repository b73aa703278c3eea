//! Object fetch after Yuan et al., "Multimodal Pretrained Knowledge for Real-world Object
//! Navigation": MACK cross-modal retrieval (knowledge of word prototypes, region matching,
//! crop-then-match) and its evaluation on Open Images-format annotations.

pub mod approach;
pub mod command;
pub mod keypoints;
pub mod locate;
pub mod mission;
pub mod projection;
pub mod segment;
