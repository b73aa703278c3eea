//! Benchmarks behind `ferrobase bench …`: each times ferrobase and an in-repo baseline in the
//! same run on the same inputs, and reports medians and their ratio (absolute times on shared
//! machines are noisy; ratios measured side by side are not).

mod amcl;
mod control;
mod costmap;
mod cpu;
mod learned;
mod mack;
mod mapgen;
mod people;
mod people_timing;
mod plan;
mod proposals;
#[cfg(feature = "ros1")]
mod ros;
mod slam;
mod slam_long;
#[cfg(feature = "ros1")]
mod soak;

pub use amcl::{bench_amcl, odom_alphas, AmclBenchError, AmclBenchReport};
pub use control::{bench_control, control_scenario, control_table, ControlBenchError, ControlBenchRow};
pub use costmap::{bench_costmap, map_server_style_convert, BenchError, CostmapBenchReport};
pub use cpu::{median_wall_mean_cpu_ms, process_cpu_ms};
pub use learned::{
    bench_learned, learned_table, LayerCycleRow, LearnedBenchConfig, LearnedBenchError, LearnedBenchReport,
    LearnedNavRow, LearnedPerception,
};
pub use mack::{bench_mack, MackBenchReport};
pub use mapgen::random_rectangles_map;
pub use people::{
    bench_people, people_goals, people_table, run_people_stack, PeopleBenchError, PeopleBenchReport, PeopleNavRow,
    PeopleTrackRow,
};
pub use people_timing::{time_people, PeopleTimingRow};
pub use plan::{
    bench_costmap_for_planning, bench_plan, expansion_bound, plan_bench_planners, plan_table, ExpansionBound,
    PlanBenchError, PlanBenchRow,
};
pub use proposals::{bench_rgbd_proposals, ProposerRow, RgbdBenchError, RgbdBenchReport};
#[cfg(feature = "ros1")]
pub use ros::{
    bench_grid, bench_ros, bench_scan, JitterRow, JitterStats, LatencyRow, LatencyStats, RosBenchConfig, RosBenchError,
    RosBenchReport, RosBenchRow, RosMaster, SerializeRow, ThroughputRow, ThroughputStats, ROS_BENCH_ROWS,
};
pub use slam::{bench_slam, slam_table, SlamBenchError, SlamBenchRow, BENCH_SCAN_HZ, EQUIVALENT_SCAN_HZ};
pub use slam_long::{bench_slam_long, optimisation_bands, MemorySample, OptimisationBand, SlamLongReport};
#[cfg(feature = "ros1")]
pub use soak::{bench_soak, SoakConfig, SoakReport, NOMINAL_CMD_PERIOD_S};

use std::time::Instant;

/// Median wall time of `reps` runs of `f`, milliseconds.
pub fn median_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    median_ms_with_setup(reps, &mut (), |_| {}, |_| f())
}

/// Median wall time of `reps` runs of `f` on `state`, each after an untimed `setup`, milliseconds.
pub fn median_ms_with_setup<T>(
    reps: usize,
    state: &mut T,
    mut setup: impl FnMut(&mut T),
    mut f: impl FnMut(&mut T),
) -> f64 {
    let mut t: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            setup(state);
            let s = Instant::now();
            f(state);
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}
