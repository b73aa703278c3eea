//! Headings for the poses of a plan, as GlobalPlanner's `OrientationFilter` sets them
//! (`orientation_mode` 0–6, `orientation_window_size`). The last pose keeps the goal's heading.
//! GlobalPlanner's interpolation adds `increment · i` from the path's first index rather than from
//! the interpolated stretch's start; ferrobase interpolates over the stretch itself.

use super::OrientationMode;
use crate::geometry::{normalize_angle, Pose2};

fn along(poses: &[Pose2], i: usize, window: usize) -> f64 {
    let a = i.saturating_sub(window);
    let b = (i + window).min(poses.len() - 1);
    (poses[b].y - poses[a].y).atan2(poses[b].x - poses[a].x)
}

fn interpolate(poses: &mut [Pose2], from: usize, to: usize) {
    if to <= from {
        return;
    }
    let (a, b) = (poses[from].yaw, poses[to].yaw);
    let diff = normalize_angle(b - a);
    let step = diff / (to - from) as f64;
    for (k, p) in poses[from..=to].iter_mut().enumerate() {
        p.yaw = normalize_angle(a + step * k as f64);
    }
}

/// Sets the headings of all poses but the last (the goal) by `mode`; `start` gives the start
/// heading for the interpolating modes.
pub fn apply_orientation(poses: &mut [Pose2], start: Pose2, mode: OrientationMode, window: usize) {
    let n = poses.len();
    if n < 2 {
        return;
    }
    let window = window.max(1);
    // The heading along the path at each pose but the last (an atan2 each: only the modes that
    // use it compute it).
    let forward = |poses: &[Pose2]| -> Vec<f64> { (0..n - 1).map(|i| along(poses, i, window)).collect() };
    match mode {
        OrientationMode::None => {
            for p in &mut poses[..n - 1] {
                p.yaw = 0.0;
            }
        }
        OrientationMode::Forward
        | OrientationMode::Backward
        | OrientationMode::Leftward
        | OrientationMode::Rightward => {
            let turn = match mode {
                OrientationMode::Backward => std::f64::consts::PI,
                OrientationMode::Leftward => -std::f64::consts::FRAC_PI_2,
                OrientationMode::Rightward => std::f64::consts::FRAC_PI_2,
                _ => 0.0,
            };
            let forward = forward(poses);
            for (p, &a) in poses[..n - 1].iter_mut().zip(&forward) {
                p.yaw = normalize_angle(a + turn);
            }
        }
        OrientationMode::Interpolate => {
            poses[0].yaw = start.yaw;
            interpolate(poses, 0, n - 1);
        }
        OrientationMode::ForwardThenInterpolate => {
            let forward = forward(poses);
            for (p, &a) in poses[..n - 1].iter_mut().zip(&forward) {
                p.yaw = a;
            }
            // Walk back from the end while the heading stays within 0.35 rad of the last straight one.
            let mut i = n.saturating_sub(3);
            let last = poses[i].yaw;
            while i > 0 && normalize_angle(poses[i - 1].yaw - last).abs() <= 0.35 {
                i -= 1;
            }
            poses[0].yaw = start.yaw;
            interpolate(poses, i, n - 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// An L: east along y = 0 to x = 2, then north to y = 2; goal heading north.
    fn l_path() -> Vec<Pose2> {
        let mut v: Vec<Pose2> = (0..=4).map(|i| Pose2::new(i as f64 * 0.5, 0.0, 0.0)).collect();
        v.extend((1..=4).map(|i| Pose2::new(2.0, i as f64 * 0.5, 0.0)));
        v.last_mut().unwrap().yaw = FRAC_PI_2;
        v
    }

    fn yaws(mode: OrientationMode) -> Vec<f64> {
        let mut p = l_path();
        apply_orientation(&mut p, Pose2::new(0.0, 0.0, PI), mode, 1);
        p.iter().map(|q| q.yaw).collect()
    }

    #[test]
    fn every_mode_on_an_l() {
        let close = |a: f64, b: f64| normalize_angle(a - b).abs() < 1e-9;
        let none = yaws(OrientationMode::None);
        assert!(none[..8].iter().all(|&y| y == 0.0) && close(none[8], FRAC_PI_2));
        let fwd = yaws(OrientationMode::Forward);
        assert!(close(fwd[1], 0.0) && close(fwd[6], FRAC_PI_2) && close(fwd[8], FRAC_PI_2));
        assert!(close(fwd[4], FRAC_PI_2 / 2.0), "the corner looks one pose each way");
        let back = yaws(OrientationMode::Backward);
        assert!(close(back[1], PI) && close(back[6], -FRAC_PI_2));
        let left = yaws(OrientationMode::Leftward);
        assert!(close(left[1], -FRAC_PI_2) && close(left[6], 0.0));
        let right = yaws(OrientationMode::Rightward);
        assert!(close(right[1], FRAC_PI_2) && close(right[6], PI));
        let interp = yaws(OrientationMode::Interpolate);
        assert!(close(interp[0], PI) && close(interp[8], FRAC_PI_2));
        // PI -> PI/2 the short way: -PI/2 over 8 steps
        assert!(close(interp[4], PI - FRAC_PI_2 / 2.0));
        let fti = yaws(OrientationMode::ForwardThenInterpolate);
        assert!(close(fti[0], PI) && close(fti[1], 0.0), "start heading, then forward");
        assert!(close(fti[8], FRAC_PI_2) && close(fti[6], FRAC_PI_2));
    }
}
