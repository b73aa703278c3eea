//! Trajectories against people's predicted positions: a candidate twist held for the horizon is
//! sampled in time, and at each time every person is where their constant-velocity prediction puts
//! them then (not where they are now). Touching someone rejects the candidate — standing still
//! included, so a robot in a walker's way steps aside; coming closer than the clearance costs.

use crate::geometry::{integrate_twist, PersonEstimate, Pose2, Twist2};

/// Samples per horizon.
const SAMPLES: usize = 10;

/// The penalty of holding `t` from `p` for `horizon` seconds: the largest shortfall of the gap to
/// a person (outline to outline, the robot a disc of `robot_radius`) below `clearance` over the
/// samples, metres; `None` if the robot would touch someone.
pub(crate) fn people_penalty(
    p: Pose2,
    t: Twist2,
    horizon: f64,
    people: &[PersonEstimate],
    robot_radius: f64,
    clearance: f64,
) -> Option<f64> {
    let mut worst: f64 = 0.0;
    for k in 1..=SAMPLES {
        let tau = horizon * k as f64 / SAMPLES as f64;
        let q = integrate_twist(p, t, tau);
        for person in people {
            let c = person.predict(tau);
            let gap = (q.x - c.x).hypot(q.y - c.y) - person.radius - robot_radius;
            // The first second decides collisions (later predictions are too uncertain to veto);
            // someone already touching the robot does not veto moving away from them.
            let now = (p.x - person.position.x).hypot(p.y - person.position.y) - person.radius - robot_radius;
            if gap <= 0.0 && tau <= 1.0 && gap < now {
                return None;
            }
            worst = worst.max(clearance - gap);
        }
    }
    Some(worst)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point2;

    #[test]
    fn a_walker_coming_at_a_standing_robot_rejects_standing_and_stepping_aside_is_fine() {
        let walker = PersonEstimate {
            position: Point2::new(1.0, 0.0),
            velocity: Point2::new(-1.0, 0.0),
            radius: 0.25,
            ..Default::default()
        };
        let p = Pose2::default();
        assert_eq!(people_penalty(p, Twist2::ZERO, 1.7, &[walker], 0.2, 0.3), None, "standing still is hit");
        let aside = people_penalty(p, Twist2::new(0.0, 0.6, 0.0), 1.7, &[walker], 0.2, 0.3);
        assert!(aside.is_some(), "a sidestep is not");
        // Where the walker is now, nothing is in the way of standing: only the prediction says.
        let still = PersonEstimate { velocity: Point2::new(0.0, 0.0), ..walker };
        assert!(people_penalty(p, Twist2::ZERO, 1.7, &[still], 0.2, 0.3).is_some());
        // Someone already touching: backing away is allowed, pushing on is not.
        let touching = PersonEstimate { position: Point2::new(0.4, 0.0), ..still };
        assert!(people_penalty(p, Twist2::new(-0.3, 0.0, 0.0), 1.7, &[touching], 0.2, 0.3).is_some());
        assert_eq!(people_penalty(p, Twist2::new(0.3, 0.0, 0.0), 1.7, &[touching], 0.2, 0.3), None);
    }
}
