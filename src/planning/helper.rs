//! A second thread kept by each planner for its two-thread steps (the preparation's halves, the
//! two sides of a bidirectional search), instead of a thread spawned for each step.
//!
//! A thread spawned and joined per step costs more than waking a parked one, and a plan has two
//! such steps (docs/decisions/0001-planner-kernel-measurements.md has the figures). The kept
//! thread spins briefly after each job ([`SPIN`]) so the search's job, posted right after the
//! preparation's, finds it awake; then it parks (no CPU while the planner is idle).
//!
//! [`Helper::join`] runs one closure here and one there and returns when both have finished,
//! also when either panics (the panic is then resumed here), so the closures may borrow from the
//! caller's stack as `std::thread::scope`'s do.

use crate::sync::LockExt;
use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Acquire, Ordering::Relaxed, Ordering::Release};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long the kept thread stays awake after a job before it parks. (Wall time, read from
/// `Instant`, not an injected clock: it decides only when the thread sleeps, never what a plan
/// computes — plans do not depend on thread timing.)
const SPIN: Duration = Duration::from_micros(200);

/// A job as the kept thread sees it: a borrowed closure whose lifetime [`Helper::join`] erased
/// (it waits for the job to finish before the borrow ends).
type Job = *mut (dyn FnMut() + Send + 'static);

struct Shared {
    /// Sequence number of the last job posted.
    posted: AtomicU64,
    /// Sequence number of the last job finished.
    done: AtomicU64,
    /// The job of sequence `posted`, written only while `done == posted` (the thread is idle).
    job: UnsafeCell<Option<Job>>,
    /// The last job's panic, for the caller to resume.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
    quit: AtomicBool,
}

// SAFETY: `job` is written by the caller only while no job is outstanding (`done == posted`),
// and read by the kept thread only after it observed the new `posted` (release / acquire), so
// the two never access it at once; everything else is atomics and a mutex.
unsafe impl Sync for Shared {}
// SAFETY: the job pointer is only dereferenced by the kept thread while the caller waits in
// `join`, and the closure behind it is `Send`.
unsafe impl Send for Shared {}

/// The kept thread (started on first use; none if it could not be started).
#[derive(Default)]
pub(crate) struct Helper {
    thread: Option<(Arc<Shared>, JoinHandle<()>)>,
    /// Starting the thread failed: [`Helper::join`] spawns a scoped thread per call instead.
    failed: bool,
}

fn serve(s: &Shared) {
    let mut seen = 0;
    loop {
        let idle = Instant::now();
        loop {
            if s.quit.load(Acquire) {
                return;
            }
            if s.posted.load(Acquire) != seen {
                break;
            }
            if idle.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                // Unparked by the next post (or by quit); a spurious wake-up just loops.
                std::thread::park();
            }
        }
        seen = s.posted.load(Acquire);
        // SAFETY: the caller wrote the job before publishing `seen` and waits for `done == seen`
        // before it touches the slot again or lets the closure's borrows end.
        let job = unsafe { (*s.job.get()).take() };
        if let Some(job) = job {
            // SAFETY: as above: the closure outlives this call.
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| unsafe { (*job)() })) {
                *s.panic.locked() = Some(p);
            }
        }
        s.done.store(seen, Release);
    }
}

/// Waits for job `seq` on drop: `join` returns (or unwinds) only after the kept thread is done
/// with the borrowed closure.
struct Wait<'a>(&'a Shared, u64);

impl Drop for Wait<'_> {
    fn drop(&mut self) {
        let mut spins = 0u32;
        while self.0.done.load(Acquire) < self.1 {
            spins += 1;
            if spins < 2000 {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }
}

impl Helper {
    fn shared(&mut self) -> Option<&Arc<Shared>> {
        if self.thread.is_none() && !self.failed {
            let s = Arc::new(Shared {
                posted: AtomicU64::new(0),
                done: AtomicU64::new(0),
                job: UnsafeCell::new(None),
                panic: Mutex::new(None),
                quit: AtomicBool::new(false),
            });
            let t = s.clone();
            match std::thread::Builder::new().name("ferrobase-plan".into()).spawn(move || serve(&t)) {
                Ok(h) => self.thread = Some((s, h)),
                Err(_) => self.failed = true,
            }
        }
        self.thread.as_ref().map(|(s, _)| s)
    }

    /// Runs `a` on this thread and `b` on the kept one, at the same time, and returns both
    /// results once both have finished. A panic in either is resumed here after both finished.
    pub(crate) fn join<RA, RB: Send>(&mut self, a: impl FnOnce() -> RA, b: impl FnOnce() -> RB + Send) -> (RA, RB) {
        let Some(s) = self.shared().cloned() else {
            return std::thread::scope(|sc| {
                let h = sc.spawn(b);
                let ra = a();
                (ra, h.join().unwrap_or_else(|e| resume_unwind(e)))
            });
        };
        let handle = self.thread.as_ref().map(|(_, h)| h.thread().clone());
        let mut b = Some(b);
        let mut rb = None;
        let mut job = || {
            if let Some(b) = b.take() {
                rb = Some(b());
            }
        };
        let job: &mut (dyn FnMut() + Send + '_) = &mut job;
        // SAFETY: only the lifetime is erased; `wait` below blocks (also while unwinding from
        // `a`) until the kept thread has finished the job, before `job`'s borrows end.
        let job: Job = unsafe { std::mem::transmute::<&mut (dyn FnMut() + Send + '_), Job>(job) };
        let seq = s.posted.load(Relaxed) + 1;
        // A panic left by a job whose caller unwound first is not this call's.
        s.panic.locked().take();
        // SAFETY: no job is outstanding (every `join` waits for its own), so the kept thread
        // does not touch the slot until it observes `seq`.
        unsafe { *s.job.get() = Some(job) };
        s.posted.store(seq, Release);
        if let Some(t) = handle {
            t.unpark();
        }
        let wait = Wait(&s, seq);
        let ra = a();
        drop(wait);
        if let Some(p) = s.panic.locked().take() {
            resume_unwind(p);
        }
        // The job ran to its end without panicking, so it set `rb`.
        (ra, rb.expect("the kept thread finished the job"))
    }
}

impl Drop for Helper {
    fn drop(&mut self) {
        if let Some((s, h)) = self.thread.take() {
            s.quit.store(true, Release);
            h.thread().unpark();
            // A panic inside a job was caught and handed to its caller: the thread itself exits
            // cleanly.
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn both_closures_run_on_two_threads_and_may_borrow() {
        let mut h = Helper::default();
        let mut data = vec![1u64; 1000];
        let (left, right) = data.split_at_mut(500);
        for round in 0..50u64 {
            let (a, b) = h.join(
                || {
                    left.iter_mut().for_each(|x| *x += round);
                    (left.iter().sum::<u64>(), std::thread::current().id())
                },
                || {
                    right.iter_mut().for_each(|x| *x += 2 * round);
                    (right.iter().sum::<u64>(), std::thread::current().id())
                },
            );
            let tri = round * (round + 1) / 2;
            assert_eq!(a.0, 500 * (1 + tri));
            assert_eq!(b.0, 500 * (1 + 2 * tri));
            assert_ne!(a.1, b.1, "the second closure ran on the calling thread");
        }
    }

    /// The two closures run at the same time: each waits for the other (a lock step, as the
    /// bidirectional search's sides do), which would hang if one ran after the other.
    #[test]
    fn the_closures_run_concurrently() {
        let mut h = Helper::default();
        for _ in 0..20 {
            let step = AtomicUsize::new(0);
            let side = |me: usize| {
                for k in 0..100 {
                    while step.load(Acquire) != 2 * k + me {
                        std::hint::spin_loop();
                    }
                    step.store(2 * k + me + 1, Release);
                }
            };
            h.join(|| side(0), || side(1));
            assert_eq!(step.load(Acquire), 200);
        }
    }

    #[test]
    fn a_panic_on_the_kept_thread_reaches_the_caller_and_the_thread_keeps_serving() {
        let mut h = Helper::default();
        let r = catch_unwind(AssertUnwindSafe(|| h.join(|| 1, || -> u32 { panic!("job failed") })));
        let p = r.expect_err("the panic was resumed");
        assert_eq!(p.downcast_ref::<&str>(), Some(&"job failed"));
        assert_eq!(h.join(|| 2, || 3), (2, 3));
    }

    #[test]
    fn a_panic_on_the_caller_waits_for_the_kept_thread() {
        let mut h = Helper::default();
        let finished = AtomicBool::new(false);
        let r = catch_unwind(AssertUnwindSafe(|| {
            h.join(
                || -> u32 { panic!("caller failed") },
                || {
                    std::thread::sleep(Duration::from_millis(20));
                    finished.store(true, Release);
                },
            )
        }));
        assert!(r.is_err());
        assert!(finished.load(Acquire), "join unwound before the kept thread's job ended");
        assert_eq!(h.join(|| 4, || 5), (4, 5));
    }
}
