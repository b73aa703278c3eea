//! A tf2 buffer (`tf2::BufferCore` / `tf2_ros::Buffer` as `move_base` and `costmap_2d` use it),
//! transport-free: the bridge feeds it `/tf` and `/tf_static` messages converted to
//! [`StampedTransform`] and asks it for transforms between frames.
//!
//! What it reproduces from tf2:
//! - frame ids lose one leading `/` (tf2's `stripSlash`), on insertion and on look-up;
//! - every frame has at most one parent; the samples of a link are kept in time order, out-of-order
//!   arrivals are inserted where they belong, samples older than `cache_time` before the link's
//!   newest are pruned, and data older than that is refused (`TF_OLD_DATA`);
//! - a link is static or dynamic from its first transform on (tf2 allocates a static or a time
//!   cache for the frame once): a static link holds one transform, valid at every time, and any
//!   later transform for that child replaces it;
//! - a look-up walks up from both frames to their common ancestor; at a time, each dynamic link is
//!   interpolated between its two bracketing samples (linear translation, shortest-path slerp);
//!   before the first or after the last sample it is an extrapolation error naming both times;
//! - time `None` (or `Some(0.0)`, `ros::Time(0)`) means the latest time every dynamic link of the
//!   chain has data for.
//!
//! Where it differs, deliberately: a quaternion that is not unit length is normalised (tf2 refuses
//! anything more than 1 % off; the zero quaternion is refused here too); a second sample with the
//! same stamp replaces the first (tf2 drops it with `TF_REPEATED_DATA`); a dynamic child
//! re-parented by a newer transform forgets its older samples, and older transforms naming the
//! previous parent are refused (tf2 keeps a parent per sample, so the tree would depend on the
//! time of the look-up); a loop is refused on insertion rather than found during look-ups.
//!
//! Files: `error.rs`, [`TfError`]; `link.rs`, one link's samples and their interpolation;
//! `buffer.rs`, the tree and insertion; `lookup.rs`, walking the tree and composing a transform;
//! `planar.rs`, transforms reduced to the plane.

mod buffer;
mod error;
mod link;
mod lookup;
mod planar;

pub use self::buffer::TfBuffer;
pub use self::error::{ExtrapolationDirection, TfError};
pub use self::planar::planar;

/// tf2's default cache length, seconds.
pub const DEFAULT_CACHE_TIME: f64 = 10.0;
/// The longest chain from a frame to its root (tf2's `MAX_GRAPH_DEPTH`); a transform making a
/// longer one is refused.
pub const MAX_GRAPH_DEPTH: usize = 1000;
/// Frames a buffer knows, at most (a flood of new frame ids is refused beyond).
pub const MAX_FRAMES: usize = 10_000;
/// Samples one dynamic link keeps, at most (1 kHz over the default cache time); the oldest go.
pub const MAX_SAMPLES_PER_LINK: usize = 10_000;
/// How far ahead of the receiver's clock a dynamic transform may be stamped, seconds, in
/// [`TfBuffer::insert_received`]: one stamped in 2100 would become its link's newest sample and
/// make every real one after it "old data", freezing the pose.
pub const MAX_FUTURE_STAMP: f64 = 10.0;

/// One transform: the pose of frame `child` in frame `parent` at `stamp` (a
/// `geometry_msgs/TransformStamped` with `header.frame_id` = parent, `child_frame_id` = child).
#[derive(Debug, Clone, PartialEq)]
pub struct StampedTransform {
    /// The parent frame (`header.frame_id`).
    pub parent: String,
    /// The child frame (`child_frame_id`).
    pub child: String,
    /// Time of the transform, seconds.
    pub stamp: f64,
    /// The child's origin in the parent frame, metres.
    pub translation: [f64; 3],
    /// The child's orientation in the parent frame, as `x, y, z, w`.
    pub rotation: [f64; 4],
}

#[cfg(test)]
mod tests;
