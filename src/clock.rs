//! Time, injected: algorithms take a [`Clock`] instead of reading the system time, so simulated
//! runs and tests are deterministic.

use std::sync::atomic::{AtomicU64, Ordering};

/// A source of time in seconds.
pub trait Clock: Send + Sync {
    /// Seconds since an arbitrary fixed epoch.
    fn now(&self) -> f64;
}

/// Wall-clock time (monotonic), for real robots and benchmarks.
#[derive(Debug)]
pub struct SystemClock {
    start: std::time::Instant,
}

impl Default for SystemClock {
    fn default() -> Self {
        Self { start: std::time::Instant::now() }
    }
}

impl Clock for SystemClock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// A clock that moves only when told to (tests, simulation).
#[derive(Debug, Default)]
pub struct ManualClock {
    bits: AtomicU64,
}

impl ManualClock {
    /// A clock at `t` seconds.
    pub fn new(t: f64) -> Self {
        Self { bits: AtomicU64::new(t.to_bits()) }
    }

    /// Sets the time.
    pub fn set(&self, t: f64) {
        self.bits.store(t.to_bits(), Ordering::SeqCst);
    }

    /// Moves the time forward by `dt` seconds.
    pub fn advance(&self, dt: f64) {
        self.set(self.now() + dt);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> f64 {
        f64::from_bits(self.bits.load(Ordering::SeqCst))
    }
}
