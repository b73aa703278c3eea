//! ROS time the way roscpp keeps it: the wall clock, or, when `/use_sim_time` is true at start, the
//! time published on `/clock` (a simulator, `rosbag play --clock`).
//!
//! With simulated time:
//! - time is **zero until the first `/clock` message**, then the last one received; it stands
//!   still while `/clock` does;
//! - timers and rates run on it ([`RosClock::wait_until`]): a loop waiting for the next cycle waits
//!   for `/clock` to get there, and says so ([`Wait::Stalled`]) when it does not within a wall-time
//!   limit, so the caller can stop the robot and report why;
//! - a clock **going backwards** (a bag played again) is counted ([`RosClock::jumps`]); nodes clear
//!   what is stamped on the old timeline (tf buffers, particle filter timing) when the count moves,
//!   as tf2 and amcl do.
//!
//! [`RosClock::steady`] is the time intervals are measured on: the monotonic wall clock (since the
//! node started) with wall time, the simulated time with simulated time. It never goes backwards
//! except by a counted jump.

use super::msgs::Time;
use crate::sync::LockExt;
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// The longest a wait sleeps between checks of its stop condition.
const WAIT_SLICE: Duration = Duration::from_millis(50);

#[derive(Debug, Default)]
struct SimState {
    now: Time,
    /// A `/clock` message has come.
    seen: bool,
    /// Times the clock went backwards.
    jumps: u64,
    /// When (wall) the simulated time last moved.
    moved_at: Option<Instant>,
}

/// How a [`RosClock::wait_until`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wait {
    /// The time was reached.
    Reached,
    /// Simulated time did not get there within the wall-time limit (`/clock` stopped or is slow).
    Stalled,
    /// The clock jumped backwards during the wait.
    JumpedBack,
    /// The stop condition became true.
    Stopped,
}

/// A node's clock: wall time or simulated time.
#[derive(Debug)]
pub struct RosClock {
    sim: bool,
    start: Instant,
    state: Mutex<SimState>,
    cv: Condvar,
}

impl RosClock {
    /// Wall time (`/use_sim_time` false or unset).
    pub fn wall() -> Self {
        Self { sim: false, start: Instant::now(), state: Mutex::new(SimState::default()), cv: Condvar::new() }
    }

    /// Simulated time, zero until [`RosClock::set`] is first called.
    pub fn simulated() -> Self {
        Self { sim: true, ..Self::wall() }
    }

    fn lock(&self) -> MutexGuard<'_, SimState> {
        self.state.locked()
    }

    /// Whether this is simulated time.
    pub fn is_simulated(&self) -> bool {
        self.sim
    }

    /// ROS time now (`ros::Time::now()`).
    pub fn now(&self) -> Time {
        if self.sim {
            self.lock().now
        } else {
            Time::wall_now()
        }
    }

    /// ROS time now, in seconds.
    pub fn now_secs(&self) -> f64 {
        self.now().to_secs_f64()
    }

    /// Seconds on the clock intervals are measured on: since the node started (monotonic) with
    /// wall time, the simulated time with simulated time.
    pub fn steady(&self) -> f64 {
        if self.sim {
            self.lock().now.to_secs_f64()
        } else {
            self.start.elapsed().as_secs_f64()
        }
    }

    /// Whether there is a time yet: always with wall time; after the first `/clock` message with
    /// simulated time.
    pub fn has_time(&self) -> bool {
        !self.sim || self.lock().seen
    }

    /// A `/clock` message. A time earlier than the current one is a jump back (counted); a
    /// zero time before any other is taken as it is. Ignored with wall time.
    pub fn set(&self, t: Time) {
        if !self.sim {
            return;
        }
        let mut st = self.lock();
        if st.seen && t < st.now {
            st.jumps += 1;
        }
        if !st.seen || t != st.now {
            st.moved_at = Some(Instant::now());
        }
        st.now = t;
        st.seen = true;
        drop(st);
        self.cv.notify_all();
    }

    /// How many times the clock has gone backwards.
    pub fn jumps(&self) -> u64 {
        self.lock().jumps
    }

    /// Wall time since simulated time last moved (since the node started if it never has);
    /// `None` with wall time.
    pub fn stalled_for(&self) -> Option<Duration> {
        if !self.sim {
            return None;
        }
        Some(self.lock().moved_at.unwrap_or(self.start).elapsed())
    }

    /// Waits until [`RosClock::steady`] reaches `t` (a rate's next cycle, a timer). With simulated
    /// time, gives up after `stall` of wall time without getting there ([`Wait::Stalled`]) and
    /// when the clock jumps back. `stop` is checked at least every 50 ms.
    pub fn wait_until(&self, t: f64, stall: Duration, stop: &dyn Fn() -> bool) -> Wait {
        if !self.sim {
            loop {
                if stop() {
                    return Wait::Stopped;
                }
                let left = t - self.steady();
                if left <= 0.0 || !left.is_finite() {
                    return Wait::Reached;
                }
                std::thread::sleep(Duration::from_secs_f64(left).min(WAIT_SLICE));
            }
        }
        let give_up = Instant::now() + stall;
        let mut st = self.lock();
        let jumps = st.jumps;
        loop {
            if st.jumps != jumps {
                return Wait::JumpedBack;
            }
            if st.seen && st.now.to_secs_f64() >= t {
                return Wait::Reached;
            }
            if stop() {
                return Wait::Stopped;
            }
            let now = Instant::now();
            if now >= give_up {
                return Wait::Stalled;
            }
            st = self.cv.wait_timeout(st, (give_up - now).min(WAIT_SLICE)).unwrap_or_else(|e| e.into_inner()).0;
        }
    }
}

impl crate::clock::Clock for RosClock {
    /// [`RosClock::steady`]: deadlines (a planner's time limit) run on simulated time when the
    /// node does.
    fn now(&self) -> f64 {
        self.steady()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn simulated_time_is_zero_until_the_first_clock_then_follows_it() {
        let c = RosClock::simulated();
        assert!(c.is_simulated() && !c.has_time());
        assert_eq!(c.now(), Time::default());
        c.set(Time::new(100, 5));
        assert!(c.has_time());
        assert_eq!(c.now(), Time::new(100, 5));
        assert_eq!(c.steady(), Time::new(100, 5).to_secs_f64());
        // It stands still while /clock does.
        std::thread::sleep(Duration::from_millis(20));
        assert_eq!(c.now(), Time::new(100, 5));
        assert!(c.stalled_for().unwrap() >= Duration::from_millis(20));
        c.set(Time::new(101, 0));
        assert_eq!(c.jumps(), 0);
        // Backwards: a jump, counted; the new timeline is taken.
        c.set(Time::new(3, 0));
        assert_eq!((c.jumps(), c.now()), (1, Time::new(3, 0)));
    }

    #[test]
    fn wall_time_ignores_clock_messages() {
        let c = RosClock::wall();
        assert!(c.has_time() && !c.is_simulated());
        c.set(Time::new(5, 0));
        assert!(c.now().sec > 1_600_000_000);
        assert!(c.stalled_for().is_none());
        let t0 = c.steady();
        assert_eq!(c.wait_until(t0 + 0.01, Duration::ZERO, &|| false), Wait::Reached);
        assert!(c.steady() >= t0 + 0.01);
        assert_eq!(c.wait_until(t0 + 100.0, Duration::ZERO, &|| true), Wait::Stopped);
    }

    #[test]
    fn a_wait_on_simulated_time_ends_when_the_clock_gets_there_stalls_or_jumps() {
        let c = Arc::new(RosClock::simulated());
        // No clock at all: stalls.
        assert_eq!(c.wait_until(1.0, Duration::from_millis(30), &|| false), Wait::Stalled);
        c.set(Time::new(10, 0));
        assert_eq!(c.wait_until(10.0, Duration::from_millis(30), &|| false), Wait::Reached);
        // A publisher moves the clock past the deadline.
        let c2 = c.clone();
        let h = std::thread::spawn(move || {
            for k in 1..=20 {
                std::thread::sleep(Duration::from_millis(2));
                c2.set(Time::from_secs_f64(10.0 + 0.1 * k as f64));
            }
        });
        assert_eq!(c.wait_until(11.0, Duration::from_secs(30), &|| false), Wait::Reached);
        assert!(c.now_secs() >= 11.0 - 1e-9);
        h.join().unwrap();
        // The clock stands still: stalls after the limit, not before the time.
        assert_eq!(c.wait_until(50.0, Duration::from_millis(30), &|| false), Wait::Stalled);
        assert!(c.now_secs() < 50.0);
        // A jump back during a wait ends it.
        let c3 = c.clone();
        let h = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            c3.set(Time::new(1, 0));
        });
        assert_eq!(c.wait_until(50.0, Duration::from_secs(30), &|| false), Wait::JumpedBack);
        h.join().unwrap();
    }
}
