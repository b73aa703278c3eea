//! The multi-person tracker: one constant-velocity Kalman filter per track (state x, y, vx, vy),
//! detections associated greedily in order of squared Mahalanobis distance inside the gate, a
//! tentative track for every detection left over (reported after `min_hits`), and death after
//! `keep_time_s` unseen while visible or `occluded_keep_time_s` while hidden. At most
//! `max_tracks` tracks: memory is bounded whatever the scans hold.

use super::{Detection, PeopleError, PeopleTrackerConfig, ScanView, Visibility};
use crate::geometry::{PersonEstimate, Point2};
use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};

#[derive(Debug, Clone)]
struct Track {
    id: u64,
    x: Vector4<f64>,
    p: Matrix4<f64>,
    hits: u32,
    last_seen: f64,
}

impl Track {
    fn position(&self) -> Point2 {
        Point2::new(self.x[0], self.x[1])
    }
}

/// Tracks people over scans.
#[derive(Debug, Clone)]
pub struct PeopleTracker {
    cfg: PeopleTrackerConfig,
    tracks: Vec<Track>,
    next_id: u64,
    last_stamp: Option<f64>,
}

impl PeopleTracker {
    /// A tracker with no tracks.
    pub fn new(cfg: PeopleTrackerConfig) -> Result<Self, PeopleError> {
        cfg.validate()?;
        Ok(Self { cfg, tracks: Vec::new(), next_id: 1, last_stamp: None })
    }

    /// The settings.
    pub fn config(&self) -> &PeopleTrackerConfig {
        &self.cfg
    }

    /// Forgets every track.
    pub fn reset(&mut self) {
        self.tracks.clear();
        self.last_stamp = None;
    }

    /// Every track held, reported or tentative.
    pub fn track_count(&self) -> usize {
        self.tracks.len()
    }

    /// One cycle at `stamp` seconds: predict, associate `detections` (laser and external alike),
    /// correct, give birth, and let lost tracks die. `view` tells hidden tracks from visible ones;
    /// without it every unseen track counts as visible.
    pub fn update(
        &mut self,
        stamp: f64,
        detections: &[Detection],
        view: Option<&ScanView<'_>>,
    ) -> Result<(), PeopleError> {
        if !stamp.is_finite() {
            return Err(PeopleError::OutOfOrder { stamp, last: self.last_stamp.unwrap_or(0.0) });
        }
        if let Some(last) = self.last_stamp {
            if stamp < last {
                return Err(PeopleError::OutOfOrder { stamp, last });
            }
            let dt = stamp - last;
            for t in &mut self.tracks {
                predict(t, dt, self.cfg.accel_sigma);
            }
        }
        self.last_stamp = Some(stamp);
        let dets: Vec<&Detection> =
            detections.iter().filter(|d| d.position.x.is_finite() && d.position.y.is_finite()).collect();
        let assigned = self.associate(&dets);
        let mut taken = vec![false; dets.len()];
        for (ti, di) in assigned {
            taken[di] = true;
            let t = &mut self.tracks[ti];
            correct(t, dets[di], self.cfg.max_speed);
            t.hits = t.hits.saturating_add(1);
            t.last_seen = stamp;
        }
        self.prune(stamp, view);
        for (d, _) in dets.iter().zip(&taken).filter(|(_, &t)| !t) {
            if self.tracks.len() >= self.cfg.max_tracks {
                break;
            }
            let born = self.birth(d, stamp);
            self.tracks.push(born);
        }
        Ok(())
    }

    /// Pairs (track, detection) inside the gate, the closest first, each used once.
    fn associate(&self, dets: &[&Detection]) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for (ti, t) in self.tracks.iter().enumerate() {
            let s = t.p.fixed_view::<2, 2>(0, 0).into_owned();
            for (di, d) in dets.iter().enumerate() {
                let r = d.sigma_m * d.sigma_m;
                let Some(inv) = (s + Matrix2::identity() * r).try_inverse() else { continue };
                let y = Vector2::new(d.position.x - t.x[0], d.position.y - t.x[1]);
                let m = (y.transpose() * inv * y)[0];
                // Reported tracks first: a tentative one must not steal a person's detection.
                let rank = if t.hits >= self.cfg.min_hits { 0 } else { 1 };
                if m <= self.cfg.gate {
                    pairs.push((rank, m, ti, di));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let (mut t_used, mut d_used) = (vec![false; self.tracks.len()], vec![false; dets.len()]);
        let mut out = Vec::new();
        for (_, _, ti, di) in pairs {
            if !t_used[ti] && !d_used[di] {
                t_used[ti] = true;
                d_used[di] = true;
                out.push((ti, di));
            }
        }
        out
    }

    fn prune(&mut self, stamp: f64, view: Option<&ScanView<'_>>) {
        let cfg = &self.cfg;
        self.tracks.retain(|t| {
            let unseen = stamp - t.last_seen;
            if t.hits < cfg.min_hits {
                // A tentative track must be confirmed by consecutive scans.
                return unseen <= cfg.keep_time_s / 2.0;
            }
            let hidden = view.is_some_and(|v| v.visibility(t.position(), cfg.person_radius_m) != Visibility::Visible);
            let keep = if hidden { cfg.occluded_keep_time_s } else { cfg.keep_time_s };
            unseen <= keep
        });
    }

    fn birth(&mut self, d: &Detection, stamp: f64) -> Track {
        let id = self.next_id;
        self.next_id += 1;
        let r = d.sigma_m * d.sigma_m;
        let v = (self.cfg.max_speed / 2.0).powi(2);
        let p = Matrix4::from_diagonal(&Vector4::new(r, r, v, v));
        Track { id, x: Vector4::new(d.position.x, d.position.y, 0.0, 0.0), p, hits: 1, last_seen: stamp }
    }

    /// The reported tracks, as of the last update: at least `min_hits` hits and seen within
    /// `keep_time_s`. A hidden track coasting longer is kept for re-association (the same id when
    /// the person reappears where predicted) but not reported.
    pub fn people(&self) -> Vec<PersonEstimate> {
        let now = self.last_stamp.unwrap_or(0.0);
        self.tracks
            .iter()
            .filter(|t| t.hits >= self.cfg.min_hits && now - t.last_seen <= self.cfg.keep_time_s)
            .map(|t| PersonEstimate {
                id: t.id,
                position: t.position(),
                velocity: Point2::new(t.x[2], t.x[3]),
                covariance: [t.p[(0, 0)], t.p[(0, 1)], t.p[(1, 1)]],
                radius: self.cfg.person_radius_m,
            })
            .collect()
    }
}

/// Constant-velocity prediction with white-acceleration process noise.
fn predict(t: &mut Track, dt: f64, accel_sigma: f64) {
    let mut f = Matrix4::identity();
    f[(0, 2)] = dt;
    f[(1, 3)] = dt;
    let q = accel_sigma * accel_sigma;
    let (dt2, dt3, dt4) = (dt * dt, dt * dt * dt / 2.0, dt * dt * dt * dt / 4.0);
    let mut qm = Matrix4::zeros();
    for a in 0..2 {
        qm[(a, a)] = dt4 * q;
        qm[(a, a + 2)] = dt3 * q;
        qm[(a + 2, a)] = dt3 * q;
        qm[(a + 2, a + 2)] = dt2 * q;
    }
    t.x = f * t.x;
    t.p = f * t.p * f.transpose() + qm;
}

/// Kalman correction by a position measurement; the speed is clamped to `max_speed`.
fn correct(t: &mut Track, d: &Detection, max_speed: f64) {
    let r = Matrix2::identity() * (d.sigma_m * d.sigma_m);
    let s = t.p.fixed_view::<2, 2>(0, 0).into_owned() + r;
    let Some(si) = s.try_inverse() else { return };
    let k = t.p.fixed_view::<4, 2>(0, 0).into_owned() * si;
    let y = Vector2::new(d.position.x - t.x[0], d.position.y - t.x[1]);
    t.x += k * y;
    let mut h = nalgebra::Matrix2x4::zeros();
    h[(0, 0)] = 1.0;
    h[(1, 1)] = 1.0;
    t.p = (Matrix4::identity() - k * h) * t.p;
    t.p = (t.p + t.p.transpose()) * 0.5;
    let speed = t.x[2].hypot(t.x[3]);
    if speed > max_speed {
        t.x[2] *= max_speed / speed;
        t.x[3] *= max_speed / speed;
    }
}

#[cfg(test)]
#[path = "tracker_tests.rs"]
mod tests;
