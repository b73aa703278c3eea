//! The velocity output of a navigation node, built so that every stop reaches the base.
//!
//! [`CmdVel`] owns the `cmd_vel` publisher (and the per-wheel speeds of a known base). Besides
//! publishing what the control loop decides, it
//! - runs a **watchdog thread**: a control cycle that has not finished `periods` control periods
//!   after it began, while the robot is being driven, gets zero velocity from that thread, re-sent
//!   every period until a cycle begins again; the overrunning cycle's own command, when it comes,
//!   is replaced by zero too (it was computed on data that old);
//! - **stops the robot when it goes away**: dropping it (the loop ended, returned an error or
//!   panicked and is unwinding) publishes zero and waits up to [`FLUSH_TIMEOUT`] for that zero to
//!   be written to every subscriber before the process can exit.
//!
//! Bound: a zero leaves within `periods × period` of the start of a cycle that overran (plus
//! thread wake-up), whatever the cycle is doing.

use super::msgs::{geometry_msgs as gm, std_msgs};
use super::tcpros::Publisher;
use crate::geometry::Twist2;
use crate::kinematics::Kinematics;
use crate::sync::LockExt;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long dropping a [`CmdVel`] waits for its last zero to be written to the subscribers.
pub const FLUSH_TIMEOUT: Duration = Duration::from_secs(1);

/// The wheel-speed output of a base with known kinematics.
pub type WheelOutput = (Publisher<std_msgs::Float32MultiArray>, Arc<dyn Kinematics>);

struct State {
    /// What was published last.
    last: Twist2,
    /// A goal is being driven (set at the start of every cycle).
    engaged: bool,
    /// When the current cycle began.
    cycle_start: Instant,
    /// The watchdog stopped the robot during the current cycle.
    tripped: bool,
    /// Cycles the watchdog has stopped.
    trips: u64,
    closed: bool,
    /// The control period.
    period: Duration,
    /// The longest a cycle may run.
    timeout: Duration,
}

struct Shared {
    cmd: Publisher<gm::Twist>,
    wheels: Option<WheelOutput>,
    state: Mutex<State>,
    cv: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.locked()
    }

    /// Publishes under the state lock, so the watchdog and the loop never interleave.
    fn publish(&self, st: &mut State, c: Twist2) {
        self.cmd.publish(&gm::Twist {
            linear: gm::Vector3 { x: c.vx, y: c.vy, z: 0.0 },
            angular: gm::Vector3 { x: 0.0, y: 0.0, z: c.wz },
        });
        if let Some((p, kin)) = &self.wheels {
            p.publish(&std_msgs::Float32MultiArray {
                layout: std_msgs::MultiArrayLayout { dim: vec![], data_offset: 0 },
                data: kin.inverse(c).iter().map(|v| *v as f32).collect(),
            });
        }
        st.last = c;
    }
}

/// The `cmd_vel` output with its watchdog; zero velocity when dropped.
pub struct CmdVel {
    shared: Arc<Shared>,
    watchdog: Option<JoinHandle<()>>,
}

impl CmdVel {
    /// Takes over `cmd` (and the wheel output) for a loop running every `period`; the watchdog
    /// stops the robot when a cycle has run `periods` periods (at least 1).
    pub fn new(cmd: Publisher<gm::Twist>, wheels: Option<WheelOutput>, period: Duration, periods: f64) -> Self {
        let timeout = period.mul_f64(periods.max(1.0));
        let shared = Arc::new(Shared {
            cmd,
            wheels,
            state: Mutex::new(State {
                last: Twist2::ZERO,
                engaged: false,
                cycle_start: Instant::now(),
                tripped: false,
                trips: 0,
                closed: false,
                period,
                timeout,
            }),
            cv: Condvar::new(),
        });
        let s = shared.clone();
        let watchdog = std::thread::Builder::new().name("cmd-vel-watchdog".into()).spawn(move || watch(&s)).ok();
        if watchdog.is_none() {
            eprintln!("ferrobase: could not start the cmd_vel watchdog thread; overrunning cycles will not be stopped");
        }
        Self { shared, watchdog }
    }

    /// The start of a control cycle; `engaged` when a goal is being driven.
    pub fn begin_cycle(&self, engaged: bool) {
        let mut st = self.shared.lock();
        if st.tripped {
            eprintln!("ferrobase: the control cycle overran; resuming control");
        }
        st.cycle_start = Instant::now();
        st.engaged = engaged;
        st.tripped = false;
        drop(st);
        self.shared.cv.notify_all();
    }

    /// Publishes the cycle's command; zero instead if the watchdog stopped the robot during this
    /// cycle.
    pub fn send(&self, c: Twist2) {
        let mut st = self.shared.lock();
        let c = if st.tripped { Twist2::ZERO } else { c };
        self.shared.publish(&mut st, c);
    }

    /// The last command published.
    pub fn last(&self) -> Twist2 {
        self.shared.lock().last
    }

    /// How many cycles the watchdog has stopped.
    pub fn watchdog_trips(&self) -> u64 {
        self.shared.lock().trips
    }

    /// The watchdog's limit on a cycle.
    pub fn watchdog_timeout(&self) -> Duration {
        self.shared.lock().timeout
    }

    /// A new control period (`controller_frequency` reconfigured): the watchdog's limit becomes
    /// `periods` of it.
    pub fn set_period(&self, period: Duration, periods: f64) {
        let mut st = self.shared.lock();
        st.period = period;
        st.timeout = period.mul_f64(periods.max(1.0));
        drop(st);
        self.shared.cv.notify_all();
    }
}

impl Drop for CmdVel {
    fn drop(&mut self) {
        let mut st = self.shared.lock();
        st.closed = true;
        self.shared.publish(&mut st, Twist2::ZERO);
        drop(st);
        self.shared.cv.notify_all();
        if let Some(h) = self.watchdog.take() {
            let _ = h.join();
        }
        let mut flushed = self.shared.cmd.flush(FLUSH_TIMEOUT);
        if let Some((p, _)) = &self.shared.wheels {
            flushed &= p.flush(FLUSH_TIMEOUT);
        }
        if !flushed {
            eprintln!(
                "ferrobase: the last zero velocity on {} did not reach every subscriber within {FLUSH_TIMEOUT:?}",
                self.shared.cmd.topic()
            );
        }
    }
}

/// The watchdog: sleeps until the current cycle's limit; past it, zero every period while the
/// robot is driven or still moving.
fn watch(s: &Shared) {
    let mut st = s.lock();
    loop {
        if st.closed {
            return;
        }
        let deadline = st.cycle_start + st.timeout;
        let now = Instant::now();
        let wait = if now >= deadline {
            if st.engaged || st.last != Twist2::ZERO {
                if !st.tripped {
                    st.trips += 1;
                    eprintln!(
                        "ferrobase: control cycle running for {:.3} s (limit {:.3} s): commanding zero velocity",
                        (now - st.cycle_start).as_secs_f64(),
                        st.timeout.as_secs_f64()
                    );
                }
                st.tripped = true;
                s.publish(&mut st, Twist2::ZERO);
            }
            st.period
        } else {
            deadline - now
        };
        st = s.cv.wait_timeout(st, wait).unwrap_or_else(|e| e.into_inner()).0;
    }
}
