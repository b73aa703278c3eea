//! Whether the data a control cycle drives on is fresh, judged by **arrival time** on this
//! node's clock ([`crate::ros::time::RosClock::steady`]: monotonic wall time, or simulated time
//! with `/use_sim_time`, so data does not age while simulated time stands still), never by the
//! senders' header stamps (a publisher whose clock is off,
//! or a sample stamped in the future, cannot keep stale data looking new).
//!
//! Three kinds of input are tracked:
//! - every observation source of the costmaps: the arrival of its last message that was *used*
//!   (transformed and added to a costmap); stale after the source's `expected_update_rate` when
//!   that is set, else after `sensor_timeout`;
//! - odometry (the twist the controller starts from): stale after `sensor_timeout`;
//! - the robot's transform (global frame → base frame): stale when the chain's latest common
//!   stamp has not moved for `sensor_timeout` (no new transform arrived; a static-only chain is
//!   always fresh).
//!
//! Nothing that has never arrived counts as fresh. A `sensor_timeout` of 0 turns the odometry and
//! tf checks and the default source limit off (a source's own `expected_update_rate` still
//! applies).

struct Source {
    name: String,
    limit: Option<f64>,
    last: Option<f64>,
}

/// Arrival times of what the control loop uses, and the limits on their age.
pub struct Freshness {
    sensor_timeout: Option<f64>,
    sources: Vec<Source>,
    odom: Option<f64>,
    tf: Option<(Option<f64>, f64)>,
}

fn limit(secs: f64) -> Option<f64> {
    (secs.is_finite() && secs > 0.0).then_some(secs)
}

impl Freshness {
    /// Tracking for these observation sources (`(name, expected_update_rate)`), with the default
    /// limit `sensor_timeout` (seconds; 0 = off).
    pub fn new(sensor_timeout: f64, sources: &[(String, f64)]) -> Self {
        let default = limit(sensor_timeout);
        let sources =
            sources.iter().map(|(n, r)| Source { name: n.clone(), limit: limit(*r).or(default), last: None }).collect();
        Self { sensor_timeout: default, sources, odom: None, tf: None }
    }

    /// A message of `source` that arrived at `at` was used.
    pub fn source_used(&mut self, source: &str, at: f64) {
        for s in self.sources.iter_mut().filter(|s| s.name == source) {
            s.last = Some(s.last.map_or(at, |l: f64| l.max(at)));
        }
    }

    /// Odometry arrived at `at`.
    pub fn odom_arrived(&mut self, at: f64) {
        self.odom = Some(self.odom.map_or(at, |l: f64| l.max(at)));
    }

    /// The robot's transform as looked up at `now`: `latest` is the chain's latest common stamp
    /// (`None` for a static-only chain).
    pub fn pose_seen(&mut self, latest: Option<f64>, now: f64) {
        match self.tf {
            Some((stamp, _)) if stamp == latest => {}
            _ => self.tf = Some((latest, now)),
        }
    }

    /// Why the data is stale at `now`, if it is: the first input found too old (or never
    /// received), in words.
    pub fn stale(&self, now: f64) -> Option<String> {
        let age = |t: f64| (now - t).max(0.0);
        for s in &self.sources {
            let Some(l) = s.limit else { continue };
            match s.last {
                None => return Some(format!("no usable data from sensor source '{}' yet", s.name)),
                Some(t) if age(t) > l => {
                    return Some(format!(
                        "no usable data from sensor source '{}' for {:.2} s (limit {:.2} s)",
                        s.name,
                        age(t),
                        l
                    ))
                }
                Some(_) => {}
            }
        }
        let l = self.sensor_timeout?;
        match self.odom {
            None => return Some("no odometry yet".to_string()),
            Some(t) if age(t) > l => {
                return Some(format!("no odometry for {:.2} s (sensor_timeout {:.2} s)", age(t), l))
            }
            Some(_) => {}
        }
        match self.tf {
            None => Some("no transform of the robot yet".to_string()),
            Some((None, _)) => None,
            Some((Some(_), seen)) if age(seen) <= l => None,
            Some((Some(_), seen)) => {
                Some(format!("no new transform of the robot for {:.2} s (sensor_timeout {:.2} s)", age(seen), l))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_goes_stale_by_arrival_time_and_comes_back() {
        let s = |x: f64| 1000.0 + x;
        let mut f = Freshness::new(1.0, &[("laser".into(), 0.0), ("sonar".into(), 3.0)]);
        assert!(f.stale(s(0.1)).unwrap().contains("'laser' yet"));
        f.source_used("laser", s(0.1));
        f.source_used("sonar", s(0.1));
        assert_eq!(f.stale(s(0.2)).as_deref(), Some("no odometry yet"));
        f.odom_arrived(s(0.2));
        assert_eq!(f.stale(s(0.2)).as_deref(), Some("no transform of the robot yet"));
        f.pose_seen(Some(100.0), s(0.2));
        assert_eq!(f.stale(s(0.2)), None);
        // The laser stops: stale after 1 s (sensor_timeout); the sonar's own rate is 3 s.
        f.odom_arrived(s(1.0));
        f.pose_seen(Some(100.9), s(1.0));
        assert!(f.stale(s(1.2)).unwrap().contains("'laser' for 1.10 s"), "{:?}", f.stale(s(1.2)));
        f.source_used("laser", s(1.2));
        assert_eq!(f.stale(s(1.2)), None);
        // A transform whose stamp does not move (e.g. one stamped far in the future) goes stale.
        f.pose_seen(Some(4e9), s(1.5));
        f.pose_seen(Some(4e9), s(2.4));
        f.odom_arrived(s(2.6));
        f.source_used("laser", s(2.6));
        f.source_used("sonar", s(2.6));
        assert!(f.stale(s(2.6)).unwrap().contains("transform"), "{:?}", f.stale(s(2.6)));
        // Odometry stops.
        f.pose_seen(Some(4e9 + 1.0), s(3.0));
        f.source_used("laser", s(3.7));
        assert!(f.stale(s(3.7)).unwrap().contains("odometry"));
        // A static chain is always fresh; sensor_timeout 0 leaves only the sources' own rates.
        let mut g = Freshness::new(0.0, &[("laser".into(), 0.0), ("sonar".into(), 3.0)]);
        assert!(g.stale(s(0.0)).unwrap().contains("'sonar' yet"));
        g.source_used("sonar", s(0.0));
        assert_eq!(g.stale(s(2.0)), None);
        assert!(g.stale(s(3.5)).unwrap().contains("sonar"));
    }
}
