//! Process CPU time, for benchmarks on shared machines: wall time there measures the load as much
//! as the code, CPU time (summed over threads) much less so.

/// CPU time the process (all its threads) has used, milliseconds; NaN where not available.
pub fn process_cpu_ms() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: clock_gettime writes one timespec to a valid pointer and reads nothing else.
        if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } == 0 {
            return ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6;
        }
    }
    f64::NAN
}

/// The median wall time of `reps` runs of `f` and their mean process CPU time, milliseconds.
/// The CPU time is the process's total over all runs, read after a pause of a few ms: a thread
/// that keeps running between calls (a planner's kept second thread) has its CPU time accounted
/// only when it stops or at a scheduler tick, so a reading right after one run misses most of it.
pub fn median_wall_mean_cpu_ms(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let reps = reps.max(1);
    let c0 = process_cpu_ms();
    let mut wall: Vec<f64> = (0..reps)
        .map(|_| {
            let s = std::time::Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    // Long enough for the planner's kept thread to park (it spins 200 µs after a job).
    std::thread::sleep(std::time::Duration::from_millis(5));
    let cpu = (process_cpu_ms() - c0) / reps as f64;
    wall.sort_by(f64::total_cmp);
    (wall[wall.len() / 2], cpu)
}

#[cfg(test)]
mod tests {
    #[test]
    fn cpu_time_advances_with_work() {
        let (_, cpu) = super::median_wall_mean_cpu_ms(1, || {
            let mut x = 0u64;
            for i in 0..20_000_000u64 {
                x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(i));
            }
        });
        assert!(cpu.is_nan() || cpu > 0.0, "{cpu}");
    }
}
