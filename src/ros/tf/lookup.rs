//! Look-ups: walking up from both frames to their common ancestor and composing the links at a
//! time (the latest common time by default, or within a tolerance of it).

use nalgebra::Isometry3;

use super::buffer::{strip_slash, TfBuffer};
use super::error::{ExtrapolationDirection, TfError};
use super::link::Link;
use super::planar::yaw_of;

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
