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

use std::collections::{BTreeSet, HashMap, VecDeque};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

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

/// Which end of a link's data a requested time fell beyond.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtrapolationDirection {
    /// Before the earliest sample.
    Past,
    /// After the latest sample.
    Future,
}

impl ExtrapolationDirection {
    /// Which data bounds the request: `"earliest"` for the past, `"latest"` for the future.
    pub fn edge(self) -> &'static str {
        match self {
            Self::Past => "earliest",
            Self::Future => "latest",
        }
    }
}

impl std::fmt::Display for ExtrapolationDirection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Past => "past",
            Self::Future => "future",
        })
    }
}

/// Why a transform could not be stored or looked up. Messages follow tf2's.
///
/// The frame fields are `target_frame` / `source_frame` (a field called `source` would be taken by
/// `thiserror` for the error's cause).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TfError {
    /// A frame no transform has mentioned.
    #[error("\"{0}\" passed to lookupTransform does not exist")]
    UnknownFrame(String),
    /// Both frames exist but in different trees.
    #[error(
        "Could not find a connection between '{target_frame}' and '{source_frame}' because they are not part of the \
         same tree. Tf has two or more unconnected trees."
    )]
    NotConnected {
        /// The frame the transform is to.
        target_frame: String,
        /// The frame the transform is from.
        source_frame: String,
    },
    /// The requested time is outside a link's data.
    #[error(
        "Lookup would require extrapolation into the {direction}. Requested time {requested:.9} but the {} data is at \
         time {available:.9}, when looking up transform from frame [{source_frame}] to frame [{target_frame}]",
        .direction.edge()
    )]
    Extrapolation {
        /// Before the earliest or after the latest data.
        direction: ExtrapolationDirection,
        /// The requested time, seconds.
        requested: f64,
        /// The earliest (past) or latest (future) time the failing link has data for, seconds.
        available: f64,
        /// The frame the transform is to.
        target_frame: String,
        /// The frame the transform is from.
        source_frame: String,
    },
    /// A transform or an argument that cannot be used (the message says which and why).
    #[error("{0}")]
    Invalid(String),
}

/// One sample of a link: the child's pose in its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    stamp: f64,
    translation: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
}

impl Sample {
    fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.translation), self.rotation)
    }

    /// Linear translation and shortest-path slerp from `self` (ratio 0) to `b` (ratio 1).
    fn interpolate(&self, b: &Sample, time: f64) -> Sample {
        let span = b.stamp - self.stamp;
        let ratio = if span > 0.0 { ((time - self.stamp) / span).clamp(0.0, 1.0) } else { 0.0 };
        Sample {
            stamp: time,
            translation: self.translation.lerp(&b.translation, ratio),
            rotation: slerp(&self.rotation, &b.rotation, ratio),
        }
    }
}

/// Spherical linear interpolation along the shorter arc (tf2's `slerp`); defined for every pair of
/// unit quaternions (no 180° singularity: `q` and `-q` are the same rotation).
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    let qa = a.coords;
    let mut qb = b.coords;
    let mut dot = qa.dot(&qb);
    if dot < 0.0 {
        qb = -qb;
        dot = -dot;
    }
    let coords = if dot > 0.9995 {
        qa.lerp(&qb, t)
    } else {
        let theta = dot.clamp(-1.0, 1.0).acos();
        let s = theta.sin();
        qa * (((1.0 - t) * theta).sin() / s) + qb * ((t * theta).sin() / s)
    };
    UnitQuaternion::new_normalize(Quaternion::from(coords))
}

/// A link's data.
#[derive(Debug, Clone)]
enum LinkData {
    /// One transform valid at every time.
    Static(Sample),
    /// Time-ordered samples, never empty.
    Dynamic(VecDeque<Sample>),
}

/// The edge from a child frame to its parent.
#[derive(Debug, Clone)]
struct Link {
    parent: String,
    data: LinkData,
}

impl Link {
    /// Newest stamp of a dynamic link; `None` for a static one.
    fn latest(&self) -> Option<f64> {
        match &self.data {
            LinkData::Static(_) => None,
            LinkData::Dynamic(s) => s.back().map(|s| s.stamp),
        }
    }

    /// The link at `time` (`None` = its newest sample), or where the time falls outside its data.
    fn at(&self, time: Option<f64>) -> Result<Sample, (ExtrapolationDirection, f64)> {
        let samples = match &self.data {
            LinkData::Static(s) => return Ok(*s),
            LinkData::Dynamic(s) => s,
        };
        let (Some(first), Some(last)) = (samples.front(), samples.back()) else {
            // Never stored; a dynamic link always has a sample.
            return Err((ExtrapolationDirection::Future, f64::NEG_INFINITY));
        };
        let Some(t) = time else { return Ok(*last) };
        if t.is_nan() || t < first.stamp {
            return Err((ExtrapolationDirection::Past, first.stamp));
        }
        if t > last.stamp {
            return Err((ExtrapolationDirection::Future, last.stamp));
        }
        // first.stamp <= t <= last.stamp, so 1 <= i <= len.
        let i = samples.partition_point(|s| s.stamp <= t);
        let a = &samples[i - 1];
        if a.stamp == t || i == samples.len() {
            return Ok(*a);
        }
        Ok(a.interpolate(&samples[i], t))
    }
}

/// tf2's buffer: the transform tree over time.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    cache_time: f64,
    /// child frame → link to its parent.
    links: HashMap<String, Link>,
    /// Every frame ever named, as parent or child (tf2 never forgets a frame id).
    frames: BTreeSet<String>,
    /// The receiver's clock at the last [`TfBuffer::insert_received`].
    last_received: f64,
}

impl Default for TfBuffer {
    fn default() -> Self {
        Self::new(DEFAULT_CACHE_TIME)
    }
}

/// tf2's `stripSlash`: one leading `/` removed.
fn strip_slash(frame: &str) -> &str {
    frame.strip_prefix('/').unwrap_or(frame)
}

/// A looked-up transform reduced to the plane: its x, y and the yaw of its rotation's Euler
/// angles (what the nodes drive and localise on).
pub fn planar(iso: &Isometry3<f64>) -> crate::geometry::Pose2 {
    let t = iso.translation.vector;
    crate::geometry::Pose2::new(t.x, t.y, iso.rotation.euler_angles().2)
}

/// tf2's `getYaw`: the yaw of a quaternion, with its handling of the pitch = ±90° singularity.
fn yaw_of(q: &UnitQuaternion<f64>) -> f64 {
    let (x, y, z, w) = (q.i, q.j, q.k, q.w);
    let (sqx, sqy, sqz, sqw) = (x * x, y * y, z * z, w * w);
    let sarg = -2.0 * (x * z - w * y) / (sqx + sqy + sqz + sqw);
    if sarg <= -0.99999 {
        -2.0 * y.atan2(x)
    } else if sarg >= 0.99999 {
        2.0 * y.atan2(x)
    } else {
        (2.0 * (x * y + w * z)).atan2(sqw + sqx - sqy - sqz)
    }
}

/// The links of a look-up, resolved: from the source up to the common ancestor and from the target
/// up to it.
struct Chains<'a> {
    source_up: Vec<&'a Link>,
    target_up: Vec<&'a Link>,
}

impl<'a> Chains<'a> {
    fn links(&self) -> impl Iterator<Item = &'a Link> + '_ {
        self.source_up.iter().chain(self.target_up.iter()).copied()
    }

    /// Latest time every dynamic link has data for; `None` when all links are static.
    fn latest_common_time(&self) -> Option<f64> {
        self.links().filter_map(Link::latest).reduce(f64::min)
    }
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
        if child.is_empty() {
            return Err(TfError::Invalid(format!(
                "TF_NO_CHILD_FRAME_ID: ignoring {}: child frame id is empty",
                what()
            )));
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
        for f in [parent, child] {
            if !self.frames.contains(f) {
                self.frames.insert(f.to_owned());
            }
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

    /// The frame id as stored (leading `/` stripped), checked to exist.
    fn known<'s>(&self, frame: &'s str) -> Result<&'s str, TfError> {
        let f = strip_slash(frame);
        if f.is_empty() {
            return Err(TfError::Invalid(format!("invalid frame id \"{frame}\": frame ids cannot be empty")));
        }
        if !self.frames.contains(f) {
            return Err(TfError::UnknownFrame(f.to_owned()));
        }
        Ok(f)
    }

    /// The frames from `frame` up to its root, and the links between them (`links[i]` joins
    /// `frames[i]` to `frames[i + 1]`).
    fn up<'a>(&'a self, frame: &'a str) -> (Vec<&'a str>, Vec<&'a Link>) {
        let mut frames = vec![frame];
        let mut links = Vec::new();
        let mut cur = frame;
        // The tree has no loop (refused on insertion); the bound is belt and braces.
        while links.len() < self.links.len() {
            match self.links.get(cur) {
                Some(l) => {
                    links.push(l);
                    cur = &l.parent;
                    frames.push(cur);
                }
                None => break,
            }
        }
        (frames, links)
    }

    /// Resolves a look-up's chains (frame ids already stripped and known).
    fn chains<'a>(&'a self, target: &'a str, source: &'a str) -> Result<Chains<'a>, TfError> {
        let (src_frames, mut src_links) = self.up(source);
        let (tgt_frames, mut tgt_links) = self.up(target);
        // The common ancestor: the first of the target's ancestors that is also the source's.
        for (ti, tf) in tgt_frames.iter().enumerate() {
            if let Some(si) = src_frames.iter().position(|sf| sf == tf) {
                src_links.truncate(si);
                tgt_links.truncate(ti);
                return Ok(Chains { source_up: src_links, target_up: tgt_links });
            }
        }
        Err(TfError::NotConnected { target_frame: target.to_owned(), source_frame: source.to_owned() })
    }

    /// `time` as the look-up uses it: `None` and `Some(0.0)` mean latest.
    fn requested(time: Option<f64>) -> Result<Option<f64>, TfError> {
        match time {
            None => Ok(None),
            Some(t) if t.is_finite() => Ok((t != 0.0).then_some(t)),
            Some(t) => Err(TfError::Invalid(format!("invalid lookup time {t}"))),
        }
    }

    /// Evaluates resolved chains at `time` (`None`: the latest common time). Returns `target ← source`
    /// and the time used (`None` when every link is static).
    fn evaluate(
        &self,
        chains: &Chains<'_>,
        target: &str,
        source: &str,
        time: Option<f64>,
    ) -> Result<(Isometry3<f64>, Option<f64>), TfError> {
        let time = time.or_else(|| chains.latest_common_time());
        let compose = |links: &[&Link]| -> Result<Isometry3<f64>, TfError> {
            let mut acc = Isometry3::identity();
            for link in links {
                let s = link.at(time).map_err(|(direction, available)| TfError::Extrapolation {
                    direction,
                    requested: time.unwrap_or(available),
                    available,
                    target_frame: target.to_owned(),
                    source_frame: source.to_owned(),
                })?;
                acc = s.isometry() * acc;
            }
            Ok(acc)
        };
        let ancestor_from_source = compose(&chains.source_up)?;
        let ancestor_from_target = compose(&chains.target_up)?;
        Ok((ancestor_from_target.inverse() * ancestor_from_source, time))
    }

    /// The transform taking points in `source` to `target` (tf2's `lookupTransform(target, source,
    /// time)`: the pose of `source` in `target`), at `time` seconds or, for `None` / `Some(0.0)`,
    /// at the latest time the whole chain has data for.
    pub fn lookup(&self, target: &str, source: &str, time: Option<f64>) -> Result<Isometry3<f64>, TfError> {
        self.lookup_stamped(target, source, time).map(|(t, _)| t)
    }

    /// [`lookup`](Self::lookup), also returning the time the transform is for: the requested time,
    /// or the latest common time for a latest look-up; `None` when the chain is static only (valid
    /// at every time).
    pub fn lookup_stamped(
        &self,
        target: &str,
        source: &str,
        time: Option<f64>,
    ) -> Result<(Isometry3<f64>, Option<f64>), TfError> {
        let target = self.known(target)?;
        let source = self.known(source)?;
        let time = Self::requested(time)?;
        let chains = self.chains(target, source)?;
        self.evaluate(&chains, target, source, time)
    }

    /// [`lookup`](Self::lookup) reduced to the plane: `(x, y, yaw)` of `source` in `target` (yaw as
    /// tf2's `getYaw`).
    pub fn lookup_2d(&self, target: &str, source: &str, time: Option<f64>) -> Result<(f64, f64, f64), TfError> {
        let t = self.lookup(target, source, time)?;
        Ok((t.translation.x, t.translation.y, yaw_of(&t.rotation)))
    }

    /// Whether [`lookup`](Self::lookup) would succeed.
    pub fn can_transform(&self, target: &str, source: &str, time: Option<f64>) -> bool {
        self.lookup(target, source, time).is_ok()
    }

    /// The latest time at which every dynamic link between `a` and `b` has data (tf2's
    /// `getLatestCommonTime`); `Ok(None)` when the chain between them is static only (or empty:
    /// `a == b`), i.e. valid at every time.
    pub fn latest_common_time(&self, a: &str, b: &str) -> Result<Option<f64>, TfError> {
        let a = self.known(a)?;
        let b = self.known(b)?;
        Ok(self.chains(a, b)?.latest_common_time())
    }

    /// A look-up at `time` that accepts a time up to `tolerance` seconds newer than the chain's
    /// latest common data and then uses that latest data (move_base's `transform_tolerance`).
    /// Newer than that is an extrapolation-into-the-future error naming `time` and the latest data;
    /// older times are looked up as [`lookup`](Self::lookup) does. `None` (or 0) means latest, as in
    /// `lookup`.
    pub fn lookup_with_tolerance(
        &self,
        target: &str,
        source: &str,
        time: Option<f64>,
        tolerance: f64,
    ) -> Result<Isometry3<f64>, TfError> {
        if tolerance.is_nan() || tolerance < 0.0 {
            return Err(TfError::Invalid(format!("invalid transform tolerance {tolerance}: must be ≥ 0")));
        }
        let target = self.known(target)?;
        let source = self.known(source)?;
        let time = Self::requested(time)?;
        let chains = self.chains(target, source)?;
        let used = match (time, chains.latest_common_time()) {
            (Some(t), Some(latest)) if t > latest => {
                if t - latest <= tolerance {
                    Some(latest)
                } else {
                    return Err(TfError::Extrapolation {
                        direction: ExtrapolationDirection::Future,
                        requested: t,
                        available: latest,
                        target_frame: target.to_owned(),
                        source_frame: source.to_owned(),
                    });
                }
            }
            (t, _) => t,
        };
        self.evaluate(&chains, target, source, used).map(|(t, _)| t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    const EPS: f64 = 1e-9;

    fn yaw_q(yaw: f64) -> [f64; 4] {
        [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()]
    }

    fn tf(parent: &str, child: &str, stamp: f64, xyz: [f64; 3], yaw: f64) -> StampedTransform {
        StampedTransform { parent: parent.into(), child: child.into(), stamp, translation: xyz, rotation: yaw_q(yaw) }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    fn assert_pose(t: &Isometry3<f64>, xyz: [f64; 3], yaw: f64) {
        let v = t.translation.vector;
        assert!(
            close(v.x, xyz[0]) && close(v.y, xyz[1]) && close(v.z, xyz[2]),
            "translation {:?} != {:?}",
            v.as_slice(),
            xyz
        );
        let want = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        assert!(t.rotation.angle_to(&want) < 1e-9, "rotation {:?} != yaw {}", t.rotation.euler_angles(), yaw);
    }

    /// map→odom (dynamic, 1 Hz), odom→base_link (dynamic, 10 Hz), base_link→laser (static).
    fn robot() -> TfBuffer {
        let mut b = TfBuffer::new(10.0);
        b.insert(tf("map", "odom", 10.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
        b.insert(tf("map", "odom", 11.0, [2.0, 0.0, 0.0], 0.0), false).unwrap();
        for i in 0..=15 {
            let t = 10.0 + 0.1 * i as f64;
            b.insert(tf("odom", "base_link", t, [0.0, t - 10.0, 0.0], 0.0), false).unwrap();
        }
        b.insert(tf("base_link", "laser", 0.0, [0.2, 0.0, 0.3], PI), true).unwrap();
        b
    }

    #[test]
    fn chain_with_static_and_dynamic_links() {
        let b = robot();
        let t = b.lookup("map", "laser", Some(10.5)).unwrap();
        // map→odom at 10.5: x = 1.5; odom→base at 10.5: y = 0.5; laser 0.2 ahead, 0.3 up, turned π.
        assert_pose(&t, [1.7, 0.5, 0.3], PI);
        // A point 1 m in front of the laser is 1 m behind the base.
        let p = t * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!(close(p.x, 0.7) && close(p.y, 0.5) && close(p.z, 0.3));
        assert_eq!(b.frames(), vec!["base_link", "laser", "map", "odom"]);
        assert_eq!(b.parent("laser"), Some("base_link"));
        assert_eq!(b.parent("map"), None);
    }

    #[test]
    fn interpolates_translation_and_rotation_midway() {
        let mut b = TfBuffer::default();
        b.insert(tf("odom", "base_link", 1.0, [0.0, 0.0, 0.0], 0.0), false).unwrap();
        b.insert(tf("odom", "base_link", 3.0, [2.0, 4.0, -2.0], FRAC_PI_2), false).unwrap();
        assert_pose(&b.lookup("odom", "base_link", Some(2.0)).unwrap(), [1.0, 2.0, -1.0], FRAC_PI_4);
        assert_pose(&b.lookup("odom", "base_link", Some(1.5)).unwrap(), [0.5, 1.0, -0.5], FRAC_PI_4 / 2.0);
        // Exactly on the samples.
        assert_pose(&b.lookup("odom", "base_link", Some(1.0)).unwrap(), [0.0; 3], 0.0);
        assert_pose(&b.lookup("odom", "base_link", Some(3.0)).unwrap(), [2.0, 4.0, -2.0], FRAC_PI_2);
    }

    #[test]
    fn slerp_takes_the_short_way_and_has_no_singularity() {
        let mut b = TfBuffer::default();
        // 170° and −170° (stored with opposite quaternion signs): the short way passes through 180°.
        b.insert(tf("a", "b", 0.0, [0.0; 3], 170f64.to_radians()), false).unwrap();
        let mut far = tf("a", "b", 1.0, [0.0; 3], -170f64.to_radians());
        far.rotation = far.rotation.map(|c| -c);
        b.insert(far, false).unwrap();
        assert_pose(&b.lookup("a", "b", Some(0.5)).unwrap(), [0.0; 3], PI);
        // Exactly 180° apart: well defined, no panic.
        let mut c = TfBuffer::default();
        c.insert(tf("a", "b", 0.0, [0.0; 3], 0.0), false).unwrap();
        c.insert(tf("a", "b", 1.0, [0.0; 3], PI), false).unwrap();
        let t = c.lookup("a", "b", Some(0.5)).unwrap();
        assert!((t.rotation.angle() - FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn latest_lookup_uses_latest_common_time() {
        let b = robot();
        // map→odom ends at 11.0, odom→base_link at 11.5: the latest common time is 11.0.
        assert_eq!(b.latest_common_time("map", "laser").unwrap(), Some(11.0));
        assert_eq!(b.latest_common_time("odom", "laser").unwrap(), Some(11.5));
        assert_eq!(b.latest_common_time("base_link", "laser").unwrap(), None);
        assert_eq!(b.latest_common_time("laser", "laser").unwrap(), None);
        let (t, stamp) = b.lookup_stamped("map", "base_link", None).unwrap();
        assert_eq!(stamp, Some(11.0));
        assert_pose(&t, [2.0, 1.0, 0.0], 0.0);
        // Time 0 is ros::Time(0): latest.
        assert_eq!(b.lookup("map", "base_link", Some(0.0)).unwrap(), t);
        let (_, stamp) = b.lookup_stamped("odom", "base_link", None).unwrap();
        assert_eq!(stamp, Some(11.5));
        let (_, stamp) = b.lookup_stamped("map", "base_link", Some(10.25)).unwrap();
        assert_eq!(stamp, Some(10.25));
    }

    #[test]
    fn extrapolation_errors_name_times_and_frames() {
        let b = robot();
        let future = b.lookup("map", "laser", Some(12.0)).unwrap_err();
        assert_eq!(
            future,
            TfError::Extrapolation {
                direction: ExtrapolationDirection::Future,
                requested: 12.0,
                available: 11.5,
                target_frame: "map".into(),
                source_frame: "laser".into(),
            },
            "the first failing link walking up from the source (odom→base_link) is reported"
        );
        assert_eq!(
            future.to_string(),
            "Lookup would require extrapolation into the future. Requested time 12.000000000 but the latest data is at \
             time 11.500000000, when looking up transform from frame [laser] to frame [map]"
        );
        let Err(TfError::Extrapolation { direction, available, .. }) = b.lookup("map", "laser", Some(11.2)) else {
            panic!("expected an extrapolation error");
        };
        assert_eq!((direction, available), (ExtrapolationDirection::Future, 11.0));
        let past = b.lookup("laser", "map", Some(9.5)).unwrap_err();
        assert_eq!(
            past.to_string(),
            "Lookup would require extrapolation into the past. Requested time 9.500000000 but the earliest data is at \
             time 10.000000000, when looking up transform from frame [map] to frame [laser]"
        );
        assert!(!b.can_transform("map", "laser", Some(9.5)));
        assert!(b.can_transform("map", "laser", Some(10.0)));
    }

    #[test]
    fn single_sample_link_only_at_its_time() {
        let mut b = TfBuffer::default();
        b.insert(tf("map", "odom", 5.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
        assert!(b.can_transform("map", "odom", Some(5.0)));
        assert!(b.can_transform("map", "odom", None));
        assert!(matches!(
            b.lookup("map", "odom", Some(5.5)),
            Err(TfError::Extrapolation { direction: ExtrapolationDirection::Future, available, .. }) if available == 5.0
        ));
        assert!(matches!(
            b.lookup("map", "odom", Some(4.5)),
            Err(TfError::Extrapolation { direction: ExtrapolationDirection::Past, available, .. }) if available == 5.0
        ));
    }

    #[test]
    fn tolerance_accepts_slightly_newer_times_only() {
        let b = robot();
        // Latest common map→base_link data is at 11.0.
        let latest = b.lookup("map", "base_link", None).unwrap();
        assert_eq!(b.lookup_with_tolerance("map", "base_link", Some(11.2), 0.3).unwrap(), latest);
        assert_eq!(b.lookup_with_tolerance("map", "base_link", Some(11.25), 0.25).unwrap(), latest);
        assert!(b.lookup_with_tolerance("map", "base_link", Some(11.25), 0.2).is_err());
        let err = b.lookup_with_tolerance("map", "base_link", Some(11.4), 0.3).unwrap_err();
        assert!(matches!(
            err,
            TfError::Extrapolation { direction: ExtrapolationDirection::Future, requested, available, .. }
                if requested == 11.4 && available == 11.0
        ));
        assert!(err.to_string().contains("from frame [base_link] to frame [map]"));
        // Times inside the data are interpolated as usual; older than the data still fails.
        assert_eq!(
            b.lookup_with_tolerance("map", "base_link", Some(10.5), 0.3).unwrap(),
            b.lookup("map", "base_link", Some(10.5)).unwrap()
        );
        assert!(matches!(
            b.lookup_with_tolerance("map", "base_link", Some(9.9), 0.3),
            Err(TfError::Extrapolation { direction: ExtrapolationDirection::Past, .. })
        ));
        // Static-only chains are valid at every time.
        assert!(b.lookup_with_tolerance("base_link", "laser", Some(1e6), 0.0).is_ok());
        assert!(matches!(b.lookup_with_tolerance("map", "base_link", Some(11.0), -1.0), Err(TfError::Invalid(_))));
        assert!(matches!(b.lookup_with_tolerance("map", "base_link", Some(11.0), f64::NAN), Err(TfError::Invalid(_))));
        assert_eq!(b.lookup_with_tolerance("map", "base_link", None, 0.0).unwrap(), latest);
    }

    #[test]
    fn loops_and_self_transforms_refused() {
        let mut b = robot();
        let err = b.insert(tf("laser", "map", 11.0, [0.0; 3], 0.0), false).unwrap_err();
        assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_LOOP")), "{err}");
        let err = b.insert(tf("base_link", "odom", 11.0, [0.0; 3], 0.0), true).unwrap_err();
        assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_LOOP")), "{err}");
        let err = b.insert(tf("/odom", "odom", 11.0, [0.0; 3], 0.0), false).unwrap_err();
        assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_SELF_TRANSFORM")), "{err}");
        // Nothing changed.
        assert_eq!(b.parent("map"), None);
        assert_eq!(b.parent("odom"), Some("map"));
        assert!(b.can_transform("map", "laser", None));
    }

    #[test]
    fn invalid_values_refused() {
        let mut b = TfBuffer::default();
        let ok = tf("a", "b", 1.0, [0.0; 3], 0.0);
        for bad in [
            StampedTransform { translation: [f64::NAN, 0.0, 0.0], ..ok.clone() },
            StampedTransform { translation: [0.0, f64::INFINITY, 0.0], ..ok.clone() },
            StampedTransform { rotation: [0.0, 0.0, f64::NAN, 1.0], ..ok.clone() },
            StampedTransform { rotation: [0.0; 4], ..ok.clone() },
            StampedTransform { rotation: [1e-300, 0.0, 0.0, 0.0], ..ok.clone() },
            StampedTransform { rotation: [1e200, 1e200, 0.0, 0.0], ..ok.clone() },
            StampedTransform { stamp: f64::NAN, ..ok.clone() },
            StampedTransform { stamp: -1.0, ..ok.clone() },
            StampedTransform { parent: "".into(), ..ok.clone() },
            StampedTransform { parent: "/".into(), ..ok.clone() },
            StampedTransform { child: "".into(), ..ok.clone() },
        ] {
            assert!(matches!(b.insert(bad.clone(), false), Err(TfError::Invalid(_))), "{bad:?}");
        }
        assert!(b.frames().is_empty());
        // A non-unit quaternion is normalised.
        b.insert(StampedTransform { rotation: [0.0, 0.0, 2.0, 2.0], ..ok }, false).unwrap();
        assert_pose(&b.lookup("a", "b", None).unwrap(), [0.0; 3], FRAC_PI_2);
        // Bad look-up arguments.
        assert!(matches!(b.lookup("a", "b", Some(f64::NAN)), Err(TfError::Invalid(_))));
        assert!(matches!(b.lookup("", "b", None), Err(TfError::Invalid(_))));
        assert_eq!(b.lookup("a", "c", None), Err(TfError::UnknownFrame("c".into())));
        assert_eq!(b.lookup("c", "c", None), Err(TfError::UnknownFrame("c".into())));
        assert_eq!(TfError::UnknownFrame("c".into()).to_string(), "\"c\" passed to lookupTransform does not exist");
    }

    #[test]
    fn leading_slash_stripped() {
        let mut b = TfBuffer::default();
        b.insert(tf("/map", "/odom", 1.0, [1.0, 2.0, 0.0], 0.0), false).unwrap();
        b.insert(tf("odom", "/base_link", 1.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
        assert_eq!(b.frames(), vec!["base_link", "map", "odom"]);
        let a = b.lookup("map", "base_link", None).unwrap();
        assert_eq!(b.lookup("/map", "/base_link", None).unwrap(), a);
        assert_pose(&a, [2.0, 2.0, 0.0], 0.0);
        // The same link whichever spelling is used.
        b.insert(tf("map", "odom", 2.0, [3.0, 2.0, 0.0], 0.0), false).unwrap();
        assert_eq!(b.latest_common_time("/map", "odom").unwrap(), Some(2.0));
    }

    #[test]
    fn old_samples_pruned_beyond_cache_time() {
        let mut b = TfBuffer::new(10.0);
        for i in 0..=20 {
            b.insert(tf("odom", "base_link", i as f64, [i as f64, 0.0, 0.0], 0.0), false).unwrap();
        }
        // Newest 20: 10..=20 kept.
        assert!(b.can_transform("odom", "base_link", Some(10.0)));
        assert!(matches!(
            b.lookup("odom", "base_link", Some(9.5)),
            Err(TfError::Extrapolation { direction: ExtrapolationDirection::Past, available, .. }) if available == 10.0
        ));
        // Data older than the cache is refused, within it is inserted in order.
        let err = b.insert(tf("odom", "base_link", 9.0, [0.0; 3], 0.0), false).unwrap_err();
        assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_OLD_DATA")), "{err}");
        b.insert(tf("odom", "base_link", 10.5, [100.0, 0.0, 0.0], 0.0), false).unwrap();
        assert_pose(&b.lookup("odom", "base_link", Some(10.5)).unwrap(), [100.0, 0.0, 0.0], 0.0);
        // A jump forward prunes everything more than 10 s old.
        b.insert(tf("odom", "base_link", 100.0, [0.0; 3], 0.0), false).unwrap();
        assert!(!b.can_transform("odom", "base_link", Some(20.0)));
        assert!(b.can_transform("odom", "base_link", Some(100.0)));
    }

    #[test]
    fn out_of_order_inserts_and_repeated_stamps() {
        let mut b = TfBuffer::default();
        b.insert(tf("odom", "base_link", 3.0, [3.0, 0.0, 0.0], 0.0), false).unwrap();
        b.insert(tf("odom", "base_link", 1.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
        b.insert(tf("odom", "base_link", 2.0, [20.0, 0.0, 0.0], 0.0), false).unwrap();
        assert_pose(&b.lookup("odom", "base_link", Some(1.5)).unwrap(), [10.5, 0.0, 0.0], 0.0);
        assert_pose(&b.lookup("odom", "base_link", Some(2.5)).unwrap(), [11.5, 0.0, 0.0], 0.0);
        // Same stamp again: the newer message wins.
        b.insert(tf("odom", "base_link", 2.0, [2.0, 0.0, 0.0], 0.0), false).unwrap();
        assert_pose(&b.lookup("odom", "base_link", Some(1.5)).unwrap(), [1.5, 0.0, 0.0], 0.0);
        assert_eq!(b.latest_common_time("odom", "base_link").unwrap(), Some(3.0));
    }

    #[test]
    fn not_connected_frames() {
        let mut b = robot();
        b.insert(tf("world", "other_robot", 10.0, [0.0; 3], 0.0), false).unwrap();
        let err = b.lookup("map", "other_robot", None).unwrap_err();
        assert_eq!(err, TfError::NotConnected { target_frame: "map".into(), source_frame: "other_robot".into() });
        assert!(err.to_string().contains("'map' and 'other_robot' because they are not part of the same tree"));
        assert!(!b.can_transform("laser", "world", None));
        assert!(matches!(b.latest_common_time("laser", "world"), Err(TfError::NotConnected { .. })));
    }

    #[test]
    fn inverse_and_sibling_lookups() {
        let mut b = robot();
        b.insert(tf("base_link", "camera", 0.0, [0.0, 0.1, 0.5], FRAC_PI_2), true).unwrap();
        let down = b.lookup("map", "laser", Some(10.3)).unwrap();
        let up = b.lookup("laser", "map", Some(10.3)).unwrap();
        let id = down * up;
        assert!(id.translation.vector.norm() < EPS && id.rotation.angle() < EPS);
        // Source above target: odom in base_link's frame at 10.3 (base at y = 0.3 in odom).
        assert_pose(&b.lookup("base_link", "odom", Some(10.3)).unwrap(), [0.0, -0.3, 0.0], 0.0);
        // Siblings meet at base_link, not the root: laser ← camera.
        let t = b.lookup("laser", "camera", None).unwrap();
        // Camera origin (0, 0.1, 0.5) in base → in laser (turned π at (0.2, 0, 0.3)): (0.2, -0.1, 0.2).
        assert_pose(&t, [0.2, -0.1, 0.2], FRAC_PI_2 - PI);
        assert_eq!(b.lookup_stamped("laser", "camera", None).unwrap().1, None);
        assert_pose(&b.lookup("map", "map", Some(1e9)).unwrap(), [0.0; 3], 0.0);
    }

    #[test]
    fn static_links_valid_at_all_times() {
        let mut b = TfBuffer::default();
        b.insert(tf("base_link", "laser", 5.0, [0.2, 0.0, 0.0], 0.0), true).unwrap();
        for t in [None, Some(1.0), Some(5.0), Some(1e9)] {
            assert_pose(&b.lookup("base_link", "laser", t).unwrap(), [0.2, 0.0, 0.0], 0.0);
        }
        // Any later transform for a static child replaces it, whatever its stamp or topic.
        b.insert(tf("base_link", "laser", 1.0, [0.3, 0.0, 0.0], 0.0), false).unwrap();
        assert_pose(&b.lookup("base_link", "laser", Some(100.0)).unwrap(), [0.3, 0.0, 0.0], 0.0);
        // clear() keeps static links, drops dynamic ones.
        b.insert(tf("odom", "base_link", 1.0, [0.0; 3], 0.0), false).unwrap();
        b.clear();
        assert!(b.can_transform("base_link", "laser", None));
        assert!(matches!(b.lookup("odom", "laser", None), Err(TfError::NotConnected { .. })));
        assert_eq!(b.frames(), vec!["base_link", "laser", "odom"]);
    }

    #[test]
    fn reparented_child_keeps_newest_parent() {
        let mut b = TfBuffer::default();
        b.insert(tf("odom", "base_link", 1.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
        b.insert(tf("odom", "base_link", 2.0, [2.0, 0.0, 0.0], 0.0), false).unwrap();
        b.insert(tf("map", "base_link", 3.0, [5.0, 0.0, 0.0], 0.0), false).unwrap();
        assert_eq!(b.parent("base_link"), Some("map"));
        assert_pose(&b.lookup("map", "base_link", None).unwrap(), [5.0, 0.0, 0.0], 0.0);
        assert!(matches!(b.lookup("odom", "base_link", None), Err(TfError::NotConnected { .. })));
        // An older transform naming the previous parent is refused.
        let err = b.insert(tf("odom", "base_link", 2.5, [0.0; 3], 0.0), false).unwrap_err();
        assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_REPARENT_OLD_DATA")), "{err}");
        assert_eq!(b.parent("base_link"), Some("map"));
        // A static child can be moved too, but not into a loop.
        b.insert(tf("base_link", "laser", 0.0, [0.0; 3], 0.0), true).unwrap();
        b.insert(tf("odom", "laser", 0.0, [0.0; 3], 0.0), true).unwrap();
        assert_eq!(b.parent("laser"), Some("odom"));
        assert!(b.insert(tf("laser", "odom", 0.0, [0.0; 3], 0.0), true).is_err());
    }

    /// Regression (issue 27): an odometry transform stamped in 2100 made every later real one
    /// "old data", and the pose froze.
    #[test]
    fn future_stamps_are_refused_and_a_clock_jump_back_clears() {
        let mut b = TfBuffer::default();
        b.insert_received(tf("odom", "base_link", 100.0, [1.0, 0.0, 0.0], 0.0), false, 100.0).unwrap();
        let y2100 = 4.1e9;
        assert!(b.insert_received(tf("odom", "base_link", y2100, [9.0, 0.0, 0.0], 0.0), false, 100.5).is_err());
        b.insert_received(tf("odom", "base_link", 101.0, [2.0, 0.0, 0.0], 0.0), false, 101.0).unwrap();
        assert_pose(&b.lookup("odom", "base_link", None).unwrap(), [2.0, 0.0, 0.0], 0.0);
        // A little ahead (clocks of two machines) is kept; static transforms have no time.
        b.insert_received(tf("odom", "base_link", 105.0, [3.0, 0.0, 0.0], 0.0), false, 101.0).unwrap();
        b.insert_received(tf("base_link", "laser", y2100, [0.1, 0.0, 0.0], 0.0), true, 101.0).unwrap();
        // The clock jumps back: the dynamic data goes, so the older stamps are taken again.
        b.insert_received(tf("odom", "base_link", 50.0, [4.0, 0.0, 0.0], 0.0), false, 50.0).unwrap();
        assert_pose(&b.lookup("odom", "laser", None).unwrap(), [4.1, 0.0, 0.0], 0.0);
    }

    #[test]
    fn depth_frames_and_samples_are_bounded() {
        let mut b = TfBuffer::new(1e9);
        // A chain of MAX_GRAPH_DEPTH links; one more below its end is refused.
        for i in 0..MAX_GRAPH_DEPTH {
            b.insert(tf(&format!("f{i}"), &format!("f{}", i + 1), 0.0, [0.0; 3], 0.0), true).unwrap();
        }
        let deep = b.insert(tf(&format!("f{MAX_GRAPH_DEPTH}"), "deeper", 0.0, [0.0; 3], 0.0), true);
        assert!(matches!(&deep, Err(TfError::Invalid(m)) if m.contains("links from its root")), "{deep:?}");
        // New frame ids stop at MAX_FRAMES; known ones still update.
        let mut i = 0;
        while b.frames().len() < MAX_FRAMES {
            b.insert(tf("map", &format!("g{i}"), 0.0, [0.0; 3], 0.0), true).unwrap();
            i += 1;
        }
        assert!(b.insert(tf("map", "one_too_many", 0.0, [0.0; 3], 0.0), true).is_err());
        b.insert(tf("map", "g0", 1.0, [1.0, 0.0, 0.0], 0.0), true).unwrap();
        // A link keeps at most MAX_SAMPLES_PER_LINK samples, the newest.
        let mut b = TfBuffer::new(1e9);
        for k in 0..MAX_SAMPLES_PER_LINK + 10 {
            b.insert(tf("odom", "base_link", k as f64, [k as f64, 0.0, 0.0], 0.0), false).unwrap();
        }
        assert!(b.lookup("odom", "base_link", Some(5.0)).is_err(), "the oldest samples were dropped");
        let last = (MAX_SAMPLES_PER_LINK + 9) as f64;
        assert_pose(&b.lookup("odom", "base_link", Some(last)).unwrap(), [last, 0.0, 0.0], 0.0);
    }

    #[test]
    fn lookup_2d_of_a_yawed_robot() {
        let mut b = TfBuffer::default();
        let yaw = 30f64.to_radians();
        b.insert(tf("map", "odom", 1.0, [0.0; 3], 0.0), false).unwrap();
        b.insert(tf("odom", "base_link", 1.0, [1.0, 2.0, 0.0], yaw), false).unwrap();
        b.insert(tf("base_link", "laser", 0.0, [0.2, 0.0, 0.1], 0.0), true).unwrap();
        let (x, y, th) = b.lookup_2d("map", "laser", None).unwrap();
        assert!(close(x, 1.0 + 0.2 * yaw.cos()) && close(y, 2.0 + 0.2 * yaw.sin()) && close(th, yaw));
        // The inverse: map's origin in the robot's frame.
        let (x, y, th) = b.lookup_2d("base_link", "map", Some(1.0)).unwrap();
        let (c, s) = (yaw.cos(), yaw.sin());
        assert!(close(x, -(c * 1.0 + s * 2.0)) && close(y, s * 1.0 - c * 2.0) && close(th, -yaw));
        // Yaw near ±π stays in (−π, π].
        b.insert(tf("odom", "base_link", 2.0, [0.0; 3], PI - 1e-3), false).unwrap();
        let (_, _, th) = b.lookup_2d("odom", "base_link", None).unwrap();
        assert!(close(th, PI - 1e-3));
    }
}
