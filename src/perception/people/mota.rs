//! CLEAR MOT scores of tracks against ground truth (Bernardin and Stiefelhagen 2008): per frame,
//! the previous frame's pairs are kept while still within the match distance, the rest are paired
//! closest first; MOTA = 1 − (misses + false positives + identity switches) / ground-truth
//! objects, and the position RMSE over the matched pairs.

use crate::geometry::{PersonEstimate, Point2};
use std::collections::BTreeMap;

/// Running CLEAR MOT counts.
#[derive(Debug, Clone, Default)]
pub struct MotaAccumulator {
    /// Ground-truth objects over all frames.
    pub truth: usize,
    /// Ground-truth objects without a track.
    pub misses: usize,
    /// Tracks without a ground-truth object.
    pub false_positives: usize,
    /// Ground-truth objects whose track changed.
    pub id_switches: usize,
    /// Matched pairs.
    pub matches: usize,
    squared_error: f64,
    last: BTreeMap<u64, u64>,
}

impl MotaAccumulator {
    /// Scores one frame: `truth` as (person id, centre), `tracks` the tracker's report, pairs
    /// farther apart than `match_m` never match.
    pub fn frame(&mut self, truth: &[(u64, Point2)], tracks: &[PersonEstimate], match_m: f64) {
        let dist = |a: Point2, b: Point2| (a.x - b.x).hypot(a.y - b.y);
        let mut t_used = vec![false; truth.len()];
        let mut k_used = vec![false; tracks.len()];
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        // Keep last frame's pairs that still hold.
        for (ti, (gid, gp)) in truth.iter().enumerate() {
            if let Some(&tid) = self.last.get(gid) {
                if let Some(ki) = tracks.iter().position(|k| k.id == tid) {
                    if !k_used[ki] && dist(*gp, tracks[ki].position) <= match_m {
                        (t_used[ti], k_used[ki]) = (true, true);
                        pairs.push((ti, ki));
                    }
                }
            }
        }
        let mut cand: Vec<(f64, usize, usize)> = Vec::new();
        for (ti, (_, gp)) in truth.iter().enumerate().filter(|(i, _)| !t_used[*i]) {
            for (ki, k) in tracks.iter().enumerate().filter(|(i, _)| !k_used[*i]) {
                let d = dist(*gp, k.position);
                if d <= match_m {
                    cand.push((d, ti, ki));
                }
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, ti, ki) in cand {
            if !t_used[ti] && !k_used[ki] {
                (t_used[ti], k_used[ki]) = (true, true);
                pairs.push((ti, ki));
            }
        }
        for &(ti, ki) in &pairs {
            let (gid, gp) = truth[ti];
            if self.last.insert(gid, tracks[ki].id).is_some_and(|old| old != tracks[ki].id) {
                self.id_switches += 1;
            }
            self.squared_error += dist(gp, tracks[ki].position).powi(2);
        }
        self.truth += truth.len();
        self.matches += pairs.len();
        self.misses += truth.len() - pairs.len();
        self.false_positives += tracks.len() - pairs.len();
    }

    /// 1 − (misses + false positives + switches) / truth; 1 when there was no truth and no track.
    pub fn mota(&self) -> f64 {
        let errors = (self.misses + self.false_positives + self.id_switches) as f64;
        if self.truth == 0 {
            return if errors == 0.0 { 1.0 } else { f64::NEG_INFINITY };
        }
        1.0 - errors / self.truth as f64
    }

    /// Root mean square position error of the matched pairs, metres (0 without matches).
    pub fn rmse(&self) -> f64 {
        if self.matches == 0 {
            0.0
        } else {
            (self.squared_error / self.matches as f64).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(id: u64, x: f64) -> PersonEstimate {
        PersonEstimate { id, position: Point2::new(x, 0.0), ..Default::default() }
    }

    #[test]
    fn counts_misses_false_positives_and_switches() {
        let mut m = MotaAccumulator::default();
        let truth = [(1, Point2::new(0.0, 0.0)), (2, Point2::new(5.0, 0.0))];
        m.frame(&truth, &[track(10, 0.1), track(20, 5.0)], 0.5);
        assert_eq!((m.matches, m.misses, m.false_positives, m.id_switches), (2, 0, 0, 0));
        // Person 2's track replaced by another id; a stray track far away.
        m.frame(&truth, &[track(10, 0.0), track(21, 5.0), track(30, 9.0)], 0.5);
        assert_eq!((m.matches, m.misses, m.false_positives, m.id_switches), (4, 0, 1, 1));
        m.frame(&truth, &[track(10, 0.0)], 0.5);
        assert_eq!(m.misses, 1);
        assert!((m.mota() - (1.0 - 3.0 / 6.0)).abs() < 1e-12);
        assert!((m.rmse() - (0.01f64 / 5.0).sqrt()).abs() < 1e-12);
    }
}
