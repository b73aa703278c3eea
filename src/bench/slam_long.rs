//! `ferrobase bench slam`'s long run: the SLAM alone mapping a world for a simulated hour (or as
//! long as asked), seeded random goals one after another. After each goal the process's resident
//! memory (VmRSS, /proc/self/status) and the mapper's own bytes are sampled; their growth per
//! simulated hour is the least-squares slope over the samples after the first goal. The keyframes
//! that re-optimised the graph are timed against those that did not, per band of graph size: the
//! difference is what a loop closure's optimisation costs as the graph grows.

use super::slam::{SlamBenchError, BENCH_SCAN_HZ};
use crate::mapping::{Mode, SlamConfig};
use crate::sim::{goal_rng, SlamSim, World};
use std::path::Path;

/// One sample, after a goal.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MemorySample {
    /// Simulated seconds.
    pub sim_s: f64,
    /// Keyframes.
    pub keyframes: usize,
    /// The process's resident memory, MB (0 where /proc is not there).
    pub rss_mb: f64,
    /// The mapper's keyframes and graph, MB.
    pub mapper_mb: f64,
}

/// Keyframes whose graph had `nodes_from..nodes_to` nodes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OptimisationBand {
    /// Least graph size in the band.
    pub nodes_from: usize,
    /// Beyond the largest.
    pub nodes_to: usize,
    /// Keyframes that re-optimised the graph.
    pub optimisations: usize,
    /// Their mean wall time, ms (matching, loop search and optimisation).
    pub mean_ms: f64,
    /// The slowest, ms.
    pub max_ms: f64,
    /// Mean wall time of the band's keyframes that did not optimise, ms.
    pub other_keyframe_ms: f64,
}

/// What the long run measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SlamLongReport {
    /// The world's name.
    pub world: String,
    /// Simulated seconds.
    pub sim_s: f64,
    /// Metres driven.
    pub driven_m: f64,
    /// Goals given and reached.
    pub goals: (usize, usize),
    /// Keyframes at the end.
    pub keyframes: usize,
    /// Loop closures kept, and false ones.
    pub loops: (usize, usize),
    /// ATE RMSE at the end, m.
    pub ate_rmse_m: f64,
    /// Simulated over the mapper's wall seconds.
    pub real_time_factor: f64,
    /// After each goal.
    pub samples: Vec<MemorySample>,
    /// Resident memory growth, MB per simulated hour.
    pub rss_mb_per_hour: f64,
    /// The mapper's own growth, MB per simulated hour.
    pub mapper_mb_per_hour: f64,
    /// Keyframe cost by graph size.
    pub bands: Vec<OptimisationBand>,
}

/// The process's resident memory, MB, or 0 without /proc.
fn rss_mb() -> f64 {
    let Ok(status) = std::fs::read_to_string("/proc/self/status") else { return 0.0 };
    let kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(0.0);
    kib / 1024.0
}

/// Least-squares slope of `ys` over `xs` (0 with fewer than two points).
fn slope(xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len() as f64;
    if xs.len() < 2 {
        return 0.0;
    }
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    if sxx > 0.0 {
        sxy / sxx
    } else {
        0.0
    }
}

/// Keyframe times `(nodes, ms, optimised)` in bands of `width` nodes.
pub fn optimisation_bands(keyframes: &[(usize, f64, bool)], width: usize) -> Vec<OptimisationBand> {
    let width = width.max(1);
    let top = keyframes.iter().map(|k| k.0).max().unwrap_or(0);
    (0..=top / width)
        .filter_map(|b| {
            let (from, to) = (b * width, (b + 1) * width);
            let band: Vec<_> = keyframes.iter().filter(|k| (from..to).contains(&k.0)).collect();
            let opt: Vec<f64> = band.iter().filter(|k| k.2).map(|k| k.1).collect();
            let other: Vec<f64> = band.iter().filter(|k| !k.2).map(|k| k.1).collect();
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
            (!band.is_empty()).then(|| OptimisationBand {
                nodes_from: from,
                nodes_to: to,
                optimisations: opt.len(),
                mean_ms: mean(&opt),
                max_ms: opt.iter().copied().fold(0.0, f64::max),
                other_keyframe_ms: mean(&other),
            })
        })
        .collect()
}

/// Maps `world` with the shipped odometry noise for `sim_s` simulated seconds; bands of
/// `band_width` keyframes.
pub fn bench_slam_long(
    world: &Path,
    seed: u64,
    sim_s: f64,
    cfg: &SlamConfig,
    band_width: usize,
) -> Result<SlamLongReport, SlamBenchError> {
    let name = world.file_name().map(|n| n.to_string_lossy().replace(".world.yaml", "")).unwrap_or_default();
    let mut s = SlamSim::new(World::load(world)?, seed, 1.0, Some(BENCH_SCAN_HZ), &[Mode::Graph], cfg)?;
    let mut rng = goal_rng(seed);
    let (mut given, mut reached, mut samples) = (0, 0, Vec::new());
    while s.ns.sim.time() < sim_s {
        let Some(g) = s.ns.random_goal(&mut rng) else { break };
        given += 1;
        reached += usize::from(s.run_goal(g, 120.0).success);
        let slam = &s.listeners[0].slam;
        samples.push(MemorySample {
            sim_s: s.ns.sim.time(),
            keyframes: slam.keyframes().len(),
            rss_mb: rss_mb(),
            mapper_mb: slam.memory_bytes() as f64 / 1e6,
        });
    }
    let after = samples.get(1..).unwrap_or(&[]);
    let xs: Vec<f64> = after.iter().map(|m| m.sim_s / 3600.0).collect();
    let per_hour = |f: fn(&MemorySample) -> f64| slope(&xs, &after.iter().map(f).collect::<Vec<_>>());
    let m = s.metrics(0, 0.0);
    Ok(SlamLongReport {
        world: name,
        sim_s: s.ns.sim.time(),
        driven_m: s.ns.sim.travelled(),
        goals: (given, reached),
        keyframes: m.keyframes,
        loops: (m.loops, m.false_loops),
        ate_rmse_m: m.ate_rmse_m,
        real_time_factor: m.real_time_factor,
        rss_mb_per_hour: per_hour(|m| m.rss_mb),
        mapper_mb_per_hour: per_hour(|m| m.mapper_mb),
        samples,
        bands: optimisation_bands(&s.listeners[0].keyframe_ms, band_width),
    })
}

impl SlamLongReport {
    /// The report as lines: the run, memory, and the keyframe cost by graph size.
    pub fn table(&self) -> String {
        let (first, last) = (self.samples.first(), self.samples.last());
        let mut out = format!(
            "long run, {}: {:.0} simulated s, {:.0} m, {} of {} goals, {} keyframes, {} loops ({} false), ATE {:.1} cm, {:.0}x real time\n\
             memory: RSS {:.0} → {:.0} MB, {:+.1} MB per simulated hour; mapper {:.1} → {:.1} MB, {:+.1} MB per simulated hour\n\
             graph nodes      optimisations  mean ms  max ms  other keyframes ms",
            self.world,
            self.sim_s,
            self.driven_m,
            self.goals.1,
            self.goals.0,
            self.keyframes,
            self.loops.0,
            self.loops.1,
            self.ate_rmse_m * 100.0,
            self.real_time_factor,
            first.map_or(0.0, |m| m.rss_mb),
            last.map_or(0.0, |m| m.rss_mb),
            self.rss_mb_per_hour,
            first.map_or(0.0, |m| m.mapper_mb),
            last.map_or(0.0, |m| m.mapper_mb),
            self.mapper_mb_per_hour,
        );
        for b in &self.bands {
            out.push_str(&format!(
                "\n{:>6}–{:<6}  {:>14} {:>8.1} {:>7.1} {:>19.2}",
                b.nodes_from, b.nodes_to, b.optimisations, b.mean_ms, b.max_ms, b.other_keyframe_ms
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keyframes_fall_into_bands_by_graph_size() {
        let k = [(1, 1.0, false), (50, 9.0, true), (99, 3.0, false), (100, 20.0, true), (150, 30.0, true)];
        let b = optimisation_bands(&k, 100);
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].optimisations, b[0].mean_ms, b[0].other_keyframe_ms), (1, 9.0, 2.0));
        assert_eq!((b[1].optimisations, b[1].mean_ms, b[1].max_ms), (2, 25.0, 30.0));
        assert_eq!(slope(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]), 2.0);
    }
}
