//! `ferrobase bench slam`: each shipped world driven to the same seeded goals with the shipped
//! odometry noise and with twice that, the SLAM and the two in-repo baselines (odometry-only
//! mapping, scan-to-scan matching without a graph) listening to the same scans in the same run;
//! map quality, trajectory error, loop closures, speed and memory per row.

use crate::mapping::{Mode, SlamConfig};
use crate::sim::{goal_rng, SlamMetrics, SlamRunError, SlamSim, World, WorldError};
use std::path::Path;

/// One world at one noise level, every mapper.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SlamBenchRow {
    /// The world's name.
    pub world: String,
    /// Odometry noise as a multiple of the world's.
    pub noise_scale: f64,
    /// Goals reached of those given.
    pub goals_reached: usize,
    /// Goals given.
    pub goals: usize,
    /// Metres driven.
    pub driven_m: f64,
    /// Simulated seconds.
    pub sim_s: f64,
    /// One per mapper: SLAM, scan-to-scan, odometry.
    pub mappers: Vec<SlamMetrics>,
    /// The world file.
    #[serde(skip)]
    pub world_path: std::path::PathBuf,
    /// The SLAM's map at the end of the run (its frame the world's: the odometry starts at the
    /// start pose).
    #[serde(skip)]
    pub slam_map: crate::map::OccupancyGrid,
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SlamBenchError {
    /// A world file.
    #[error(transparent)]
    World(#[from] WorldError),
    /// Setting up the run.
    #[error(transparent)]
    Run(#[from] SlamRunError),
}

/// The scan rate the simulated laser runs at in the benchmark, Hz (one scan per control tick).
pub const BENCH_SCAN_HZ: f64 = 20.0;
/// The scan rate the equivalent real-time factor is stated for, Hz.
pub const EQUIVALENT_SCAN_HZ: f64 = 40.0;

/// Runs `goals` seeded goals on each world at each noise scale, the mappers on `cfg`.
pub fn bench_slam(
    worlds: &[&Path],
    noise_scales: &[f64],
    goals: usize,
    seed: u64,
    cfg: &SlamConfig,
    progress: bool,
) -> Result<Vec<SlamBenchRow>, SlamBenchError> {
    let modes = [Mode::Graph, Mode::ScanToScan, Mode::Odometry];
    let mut rows = Vec::new();
    for path in worlds {
        for &scale in noise_scales {
            let world = World::load(path)?;
            let name = path.file_name().map(|n| n.to_string_lossy().replace(".world.yaml", "")).unwrap_or_default();
            let mut s = SlamSim::new(world, seed, scale, Some(BENCH_SCAN_HZ), &modes, cfg)?;
            let mut rng = goal_rng(seed);
            let mut reached = 0;
            for _ in 0..goals {
                let Some(g) = s.ns.random_goal(&mut rng) else { break };
                reached += usize::from(s.run_goal(g, 120.0).success);
            }
            let mappers: Vec<SlamMetrics> = (0..modes.len()).map(|k| s.metrics(k, EQUIVALENT_SCAN_HZ)).collect();
            let row = SlamBenchRow {
                world: name,
                noise_scale: scale,
                goals_reached: reached,
                goals,
                driven_m: s.ns.sim.travelled(),
                sim_s: s.ns.sim.time(),
                mappers,
                world_path: path.to_path_buf(),
                slam_map: s.listeners[0].slam.map(crate::mapping::LogOddsModel::default()),
            };
            if progress {
                eprintln!("{}", slam_table(std::slice::from_ref(&row)));
            }
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The rows as a table, one line per mapper.
pub fn slam_table(rows: &[SlamBenchRow]) -> String {
    let mut out = String::from(
        "world   noise mapper        kf   ATE cm  max cm  known %  walls %  loops false refused  RTF@20Hz RTF@40Hz  MB/h  last opt (nodes, ms)",
    );
    for r in rows {
        for m in &r.mappers {
            let name = match m.mode {
                Mode::Graph => "slam",
                Mode::ScanToScan => "scan-to-scan",
                Mode::Odometry => "odometry",
            };
            let opt = m.last_optimization.map_or("-".to_string(), |(n, ms)| format!("{n}, {ms:.0}"));
            out.push_str(&format!(
                "\n{:<7} {:>4.0}x {:<12} {:>4} {:>7.1} {:>7.1} {:>8.1} {:>8.1} {:>6} {:>5} {:>7} {:>9.0} {:>8.0} {:>5.1}  {}",
                r.world,
                r.noise_scale,
                name,
                m.keyframes,
                m.ate_rmse_m * 100.0,
                m.ate_max_m * 100.0,
                m.known_agreement * 100.0,
                m.walls_near_truth * 100.0,
                m.loops,
                m.false_loops,
                m.loops_rejected,
                m.real_time_factor,
                m.real_time_factor_equivalent,
                m.memory_mb_per_hour,
                opt
            ));
        }
        out.push_str(&format!(
            "\n{:<7} {:>4.0}x   {} of {} goals reached, {:.0} m driven in {:.0} simulated s",
            r.world, r.noise_scale, r.goals_reached, r.goals, r.driven_m, r.sim_s
        ));
    }
    out
}
