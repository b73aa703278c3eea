//! The transform tree over time: the links by child frame, every frame named, and insertion with
//! tf2's checks (valid values, no loop, bounded depth, frames and samples, no old data).

use std::collections::{BTreeSet, HashMap, VecDeque};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::error::TfError;
use super::link::{Link, LinkData, Sample};
use super::{
    StampedTransform, DEFAULT_CACHE_TIME, MAX_FRAMES, MAX_FUTURE_STAMP, MAX_GRAPH_DEPTH, MAX_SAMPLES_PER_LINK,
};

/// tf2's buffer: the transform tree over time.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    cache_time: f64,
    /// child frame → link to its parent.
    pub(super) links: HashMap<String, Link>,
    /// Every frame ever named, as parent or child (tf2 never forgets a frame id).
    pub(super) frames: BTreeSet<String>,
    /// The receiver's clock at the last [`TfBuffer::insert_received`].
    last_received: f64,
}

impl Default for TfBuffer {
    fn default() -> Self {
        Self::new(DEFAULT_CACHE_TIME)
    }
}

/// tf2's `stripSlash`: one leading `/` removed.
pub(super) fn strip_slash(frame: &str) -> &str {
    frame.strip_prefix('/').unwrap_or(frame)
}

impl TfBuffer {
    /// An empty buffer keeping `cache_time` seconds of each link's history (tf2's default is
    /// [`DEFAULT_CACHE_TIME`]; `f64::INFINITY` keeps everything). A value that is not positive
    /// (or NaN) gives the default.
    pub fn new(cache_time: f64) -> Self {
        let cache_time = if cache_time > 0.0 { cache_time } else { DEFAULT_CACHE_TIME };
        Self { cache_time, links: HashMap::new(), frames: BTreeSet::new(), last_received: f64::NEG_INFINITY }
    }

    /// The history kept per link, seconds.
    pub fn cache_time(&self) -> f64 {
        self.cache_time
    }

    /// Stores a transform (`is_static` for `/tf_static`). Refused, with a message in tf2's words:
    /// empty frame ids, a frame that would be its own parent, a parent below the child (a loop),
    /// non-finite or negative stamps, non-finite translations or rotations, a zero quaternion
    /// (others are normalised), data older than `cache_time` before the link's newest sample, and
    /// a transform naming a different parent that is older than the link's newest sample.
    pub fn insert(&mut self, t: StampedTransform, is_static: bool) -> Result<(), TfError> {
        let parent = strip_slash(&t.parent);
        let child = strip_slash(&t.child);
        let what = || format!("transform from [{}] to [{}] at time {:.9}", parent, child, t.stamp);
        let sample = checked_sample(&t, parent, child, &what)?;
        self.check_tree(parent, child, &what)?;
        self.store(parent, child, sample, is_static, &what)?;
        for f in [parent, child] {
            if !self.frames.contains(f) {
                self.frames.insert(f.to_owned());
            }
        }
        Ok(())
    }

    /// Room for the frames, and no loop or over-deep chain: walking up from the parent must not
    /// reach the child.
    fn check_tree(&self, parent: &str, child: &str, what: &dyn Fn() -> String) -> Result<(), TfError> {
        let new_frames = [parent, child].iter().filter(|f| !self.frames.contains(**f)).count();
        if self.frames.len() + new_frames > MAX_FRAMES {
            return Err(TfError::Invalid(format!("ignoring {}: the buffer already has {MAX_FRAMES} frames", what())));
        }
        // Parent below child: walking up from the parent reaches the child.
        let mut cur = parent;
        for depth in 0..=self.links.len() {
            if depth >= MAX_GRAPH_DEPTH {
                return Err(TfError::Invalid(format!(
                    "ignoring {}: [{}] is {MAX_GRAPH_DEPTH} links from its root already",
                    what(),
                    parent
                )));
            }
            if cur == child {
                return Err(TfError::Invalid(format!(
                    "TF_LOOP: ignoring {}: [{}] is already a descendant of [{}]",
                    what(),
                    parent,
                    child
                )));
            }
            match self.links.get(cur) {
                Some(l) => cur = &l.parent,
                None => break,
            }
        }
        Ok(())
    }

    /// The sample stored as the link `child` → `parent`: a new link, a static one replaced, or a
    /// dynamic one's samples (re-parented, or the sample put in time order and old ones pruned).
    fn store(
        &mut self,
        parent: &str,
        child: &str,
        sample: Sample,
        is_static: bool,
        what: &dyn Fn() -> String,
    ) -> Result<(), TfError> {
        let cache_time = self.cache_time;
        match self.links.get_mut(child) {
            None => {
                let data =
                    if is_static { LinkData::Static(sample) } else { LinkData::Dynamic(VecDeque::from([sample])) };
                self.links.insert(child.to_owned(), Link { parent: parent.to_owned(), data });
            }
            Some(link) => match &mut link.data {
                LinkData::Static(s) => {
                    *s = sample;
                    if link.parent != parent {
                        parent.clone_into(&mut link.parent);
                    }
                }
                LinkData::Dynamic(samples) => {
                    let newest = samples.back().map_or(f64::NEG_INFINITY, |s| s.stamp);
                    if link.parent != parent {
                        if sample.stamp < newest {
                            return Err(TfError::Invalid(format!(
                                "TF_REPARENT_OLD_DATA: ignoring {}: [{}] has newer data (time {:.9}) with parent [{}]",
                                what(),
                                child,
                                newest,
                                link.parent
                            )));
                        }
                        parent.clone_into(&mut link.parent);
                        samples.clear();
                        samples.push_back(sample);
                    } else {
                        if sample.stamp + cache_time < newest {
                            return Err(TfError::Invalid(format!(
                                "TF_OLD_DATA: ignoring {}: more than the cache time ({} s) before the latest data \
                             for [{}] at time {:.9}",
                                what(),
                                cache_time,
                                child,
                                newest
                            )));
                        }
                        let i = samples.partition_point(|s| s.stamp < sample.stamp);
                        match samples.get_mut(i) {
                            Some(s) if s.stamp == sample.stamp => *s = sample,
                            _ => samples.insert(i, sample),
                        }
                        let newest = samples.back().map_or(sample.stamp, |s| s.stamp);
                        while samples.front().is_some_and(|s| s.stamp + cache_time < newest)
                            || samples.len() > MAX_SAMPLES_PER_LINK
                        {
                            samples.pop_front();
                        }
                    }
                }
            },
        }
        Ok(())
    }

    /// [`TfBuffer::insert`] of a transform received at `now` (the receiver's clock, seconds), as
    /// `tf2_ros::TransformListener` does it: a clock earlier than at the last call clears the
    /// buffer first (time jumped back); a dynamic transform stamped more than
    /// [`MAX_FUTURE_STAMP`] after `now` is refused.
    pub fn insert_received(&mut self, t: StampedTransform, is_static: bool, now: f64) -> Result<(), TfError> {
        if now < self.last_received {
            self.clear();
        }
        self.last_received = now;
        if !is_static && t.stamp > now + MAX_FUTURE_STAMP {
            return Err(TfError::Invalid(format!(
                "ignoring the transform from [{}] to [{}] at time {:.9}: {:.3} s ahead of this clock ({:.9})",
                strip_slash(&t.parent),
                strip_slash(&t.child),
                t.stamp,
                t.stamp - now,
                now
            )));
        }
        self.insert(t, is_static)
    }

    /// Drops every dynamic link's data (what `tf2_ros` does when time jumps back); static links and
    /// the known frame ids stay.
    pub fn clear(&mut self) {
        self.links.retain(|_, l| matches!(l.data, LinkData::Static(_)));
    }

    /// Every frame named so far, sorted.
    pub fn frames(&self) -> Vec<String> {
        self.frames.iter().cloned().collect()
    }

    /// The current parent of `frame` (`None` for a root or an unknown frame).
    pub fn parent(&self, frame: &str) -> Option<&str> {
        self.links.get(strip_slash(frame)).map(|l| l.parent.as_str())
    }
}

/// The transform's values checked (stamp, finite values, a rotation with a direction) and turned
/// into a sample with a unit quaternion; frame ids empty or equal are refused.
fn checked_sample(
    t: &StampedTransform,
    parent: &str,
    child: &str,
    what: &dyn Fn() -> String,
) -> Result<Sample, TfError> {
    if child.is_empty() {
        return Err(TfError::Invalid(format!("TF_NO_CHILD_FRAME_ID: ignoring {}: child frame id is empty", what())));
    }
    if parent.is_empty() {
        return Err(TfError::Invalid(format!("TF_NO_FRAME_ID: ignoring {}: frame id is empty", what())));
    }
    if parent == child {
        return Err(TfError::Invalid(format!(
            "TF_SELF_TRANSFORM: ignoring {}: frame_id and child_frame_id \"{}\" are the same",
            what(),
            child
        )));
    }
    if !t.stamp.is_finite() || t.stamp < 0.0 {
        return Err(TfError::Invalid(format!("TF_NAN_INPUT: ignoring {}: stamp is not a valid time", what())));
    }
    if t.translation.iter().chain(t.rotation.iter()).any(|v| !v.is_finite()) {
        return Err(TfError::Invalid(format!(
            "TF_NAN_INPUT: ignoring {}: translation {:?} rotation {:?} has a non-finite value",
            what(),
            t.translation,
            t.rotation
        )));
    }
    let [qx, qy, qz, qw] = t.rotation;
    let q = Quaternion::new(qw, qx, qy, qz);
    let norm = q.norm();
    if !(norm.is_finite() && norm > 1e-6) {
        return Err(TfError::Invalid(format!(
            "TF_DENORMALIZED_QUATERNION: ignoring {}: rotation {:?} has no direction (norm {:e})",
            what(),
            t.rotation,
            norm
        )));
    }
    let sample = Sample {
        stamp: t.stamp,
        translation: Vector3::from(t.translation),
        rotation: UnitQuaternion::new_unchecked(q / norm),
    };
    Ok(sample)
}
