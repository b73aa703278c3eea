//! One link of the tree (a child frame's edge to its parent): a static transform or time-ordered
//! samples, and the transform at a time (linear translation, shortest-path slerp).

use std::collections::VecDeque;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::error::ExtrapolationDirection;

/// One sample of a link: the child's pose in its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sample {
    pub(super) stamp: f64,
    pub(super) translation: Vector3<f64>,
    pub(super) rotation: UnitQuaternion<f64>,
}

impl Sample {
    pub(super) fn isometry(&self) -> Isometry3<f64> {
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
pub(super) enum LinkData {
    /// One transform valid at every time.
    Static(Sample),
    /// Time-ordered samples, never empty.
    Dynamic(VecDeque<Sample>),
}

/// The edge from a child frame to its parent.
#[derive(Debug, Clone)]
pub(super) struct Link {
    pub(super) parent: String,
    pub(super) data: LinkData,
}

impl Link {
    /// Newest stamp of a dynamic link; `None` for a static one.
    pub(super) fn latest(&self) -> Option<f64> {
        match &self.data {
            LinkData::Static(_) => None,
            LinkData::Dynamic(s) => s.back().map(|s| s.stamp),
        }
    }

    /// The link at `time` (`None` = its newest sample), or where the time falls outside its data.
    pub(super) fn at(&self, time: Option<f64>) -> Result<Sample, (ExtrapolationDirection, f64)> {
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
