//! Run metrics computed from the true poses of a goal: stuck episodes.

use crate::geometry::{normalize_angle, Pose2};

/// A robot that stays within this distance of where it stopped is not moving, metres.
pub const STUCK_RADIUS_M: f64 = 0.1;
/// ... and within this heading change, radians (turning in place is moving).
pub const STUCK_TURN_RAD: f64 = 0.3;
/// Standing still at least this long with a goal to reach is a stuck episode, seconds.
pub const STUCK_MIN_S: f64 = 10.0;

/// Stuck episodes in a sequence of true poses taken every `dt` seconds while a goal was active:
/// stretches of at least `STUCK_MIN_S` in which the robot stayed within `STUCK_RADIUS_M` and
/// `STUCK_TURN_RAD` of the pose where the stretch began (waiting for a person to walk past counts
/// too, when it takes that long).
pub fn stuck_episodes(poses: &[Pose2], dt: f64) -> usize {
    let Some(&first) = poses.first() else { return 0 };
    let (mut anchor, mut since, mut episodes) = (first, 0usize, 0usize);
    let long = |ticks: usize| ticks as f64 * dt >= STUCK_MIN_S;
    for (i, p) in poses.iter().enumerate() {
        let moved = (p.x - anchor.x).hypot(p.y - anchor.y) > STUCK_RADIUS_M;
        let turned = normalize_angle(p.yaw - anchor.yaw).abs() > STUCK_TURN_RAD;
        if moved || turned {
            if long(i - since) {
                episodes += 1;
            }
            (anchor, since) = (*p, i);
        }
    }
    if long(poses.len() - 1 - since) {
        episodes += 1;
    }
    episodes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_still_long_enough_is_one_episode_and_turning_is_moving() {
        let dt = 0.05;
        let still = vec![Pose2::new(1.0, 1.0, 0.0); 201];
        assert_eq!(stuck_episodes(&still, dt), 1);
        assert_eq!(stuck_episodes(&still[..150], dt), 0, "7.5 s is a pause");
        let turning: Vec<Pose2> = (0..400).map(|i| Pose2::new(1.0, 1.0, 0.05 * i as f64)).collect();
        assert_eq!(stuck_episodes(&turning, dt), 0);
        // still, a move, still again: two episodes
        let mut two = still.clone();
        two.extend(vec![Pose2::new(2.0, 1.0, 0.0); 201]);
        assert_eq!(stuck_episodes(&two, dt), 2);
        let driving: Vec<Pose2> = (0..400).map(|i| Pose2::new(0.01 * i as f64, 0.0, 0.0)).collect();
        assert_eq!(stuck_episodes(&driving, dt), 0);
        assert_eq!(stuck_episodes(&[], dt), 0);
    }
}
