//! `ferrobase bench learned`: the laser-only stack and the same stack with the learned
//! traversability layer in both costmaps, side by side in one run on the same seeded episodes:
//! - on the held-out hazard world, random goals and "hazard goals" (a start and goal whose
//!   laser-only plan passes a hazard the laser cannot see), each episode from its own start;
//! - on today's worlds without hazards (no regression): success, SPL, and the free floor the
//!   learned layer wrongly marked lethal;
//! - the layer's cost per costmap cycle without a new frame, against the same costmap without it.

use crate::costmap::config::LearnedLayerConfig;
use crate::costmap::LearnedLayer;
use crate::geometry::{Point2, Pose2};
use crate::perception::traversability::TraversabilityModel;
use crate::planning::{CancelToken, GlobalPlanner, PlannerConfig, PotentialPlanner};
use crate::sim::{
    add_learned_layers, goal_rng, learned_hook, stack_config, HazardClass, HazardCounts, LearnedStats, LethalKind,
    NavSim, RunError, World, WorldError,
};
use crate::vision::efficientnet::EfficientNetLite0;
use rand::Rng;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnedBenchError {
    /// A world file.
    #[error(transparent)]
    World(#[from] WorldError),
    /// Setting up a run.
    #[error(transparent)]
    Run(#[from] RunError),
    /// Not enough episodes of a kind.
    #[error("{0}")]
    NoEpisodes(String),
}

/// Settings.
#[derive(Debug, Clone)]
pub struct LearnedBenchConfig {
    /// The held-out hazard world.
    pub heldout: PathBuf,
    /// Worlds without hazards, for the regression rows.
    pub regression: Vec<PathBuf>,
    /// Random goals on the held-out world.
    pub goals: usize,
    /// Hazard episodes on the held-out world.
    pub hazard_goals: usize,
    /// Random goals per regression world.
    pub regression_goals: usize,
    /// Seed.
    pub seed: u64,
    /// Give up on a goal after this many simulated seconds.
    pub timeout: f64,
}

/// One stack on one set of episodes.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LearnedNavRow {
    /// The world's name.
    pub world: String,
    /// `random`, `hazard` or `regression`.
    pub set: String,
    /// `laser` or `learned`.
    pub stack: String,
    /// Episodes.
    pub goals: usize,
    /// Reached.
    pub reached: usize,
    /// Reached without a hazard contact, a cliff trigger or a fall.
    pub clean: usize,
    /// Mean SPL (0 for a failed goal).
    pub spl: f64,
    /// Metres driven.
    pub driven_m: f64,
    /// Bumper contacts with low obstacles and glass.
    pub hazard_contacts: usize,
    /// Of those, per 100 m driven.
    pub hazard_contacts_per_100m: f64,
    /// Cliff triggers.
    pub cliffs: usize,
    /// Falls.
    pub falls: usize,
    /// Slow-zone incidents.
    pub slow_incidents: usize,
    /// Free floor cells the learned layer saw (learned stack).
    pub free_seen: usize,
    /// Of those, marked lethal.
    pub free_marked_lethal: usize,
    /// Learned perception per frame (features + head + projection), ms of wall time.
    pub ms_per_frame: f64,
}

/// The layer's cost per costmap cycle.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LayerCycleRow {
    /// Remembered cells when timed.
    pub remembered: usize,
    /// Local costmap update with the learned layer, no new frame, ms (median).
    pub with_layer_ms: f64,
    /// The same costmap without it, ms (median): the baseline.
    pub without_layer_ms: f64,
    /// The layer's own share, ms.
    pub layer_ms: f64,
}

/// The whole report.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LearnedBenchReport {
    /// Navigation rows.
    pub nav: Vec<LearnedNavRow>,
    /// The layer's cost per cycle.
    pub cycle: LayerCycleRow,
}

/// An episode: start, goal.
type Episode = (Pose2, Pose2);

fn name_of(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().replace(".world.yaml", "")).unwrap_or_default()
}

/// Whether the plan passes within `margin` of a hazard the laser cannot see.
fn crosses_hazard(world_sim: &NavSim, plan: &[Pose2], margin: f64) -> bool {
    let t = &world_sim.sim.truth;
    plan.iter().any(|p| {
        (0..8).any(|k| {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let (x, y) = (p.x + margin * a.cos(), p.y + margin * a.sin());
            matches!(t.hazard_class_at(x, y), HazardClass::Lethal(k) if k != LethalKind::Wall)
        }) || matches!(t.hazard_class_at(p.x, p.y), HazardClass::Lethal(k) if k != LethalKind::Wall)
    })
}

/// Episodes on `world`: `random` chained random goals (each starting where the last ended in the
/// laser-only drive is not reproducible for both stacks, so each has its own start too), and
/// `hazard` start/goal pairs whose laser-only plan passes a hazard.
fn episodes(
    world: &World,
    random: usize,
    hazard: usize,
    seed: u64,
) -> Result<(Vec<Episode>, Vec<Episode>), LearnedBenchError> {
    let probe = NavSim::new(world.clone(), seed, &crate::params::Value::Null)?;
    let c = probe.global.master();
    let mut rng = goal_rng(seed);
    let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
    let margin = probe.sim.footprint.points().iter().map(|q| q.x.hypot(q.y)).fold(0.0, f64::max);
    let (mut rand_eps, mut hazard_eps) = (Vec::new(), Vec::new());
    let free_pose = |rng: &mut rand_chacha::ChaCha8Rng| -> Option<Pose2> {
        for _ in 0..500 {
            let (x, y) = (rng.gen_range(0..c.size_x()), rng.gen_range(0..c.size_y()));
            if c.cost(x, y) != Some(0) {
                continue;
            }
            let (wx, wy) = c.map_to_world(x, y);
            let clear = !crosses_hazard(&probe, &[Pose2::new(wx, wy, 0.0)], margin + 0.1);
            if clear {
                return Some(Pose2::new(wx, wy, rng.gen_range(-3.1..3.1)));
            }
        }
        None
    };
    for _ in 0..(random + hazard) * 40 {
        if rand_eps.len() >= random && hazard_eps.len() >= hazard {
            break;
        }
        let (Some(s), Some(g)) = (free_pose(&mut rng), free_pose(&mut rng)) else { continue };
        if (s.x - g.x).hypot(s.y - g.y) < 3.0 {
            continue;
        }
        let Ok(plan) = planner.plan(c, s, g, None, &CancelToken::new()) else { continue };
        let crosses = crosses_hazard(&probe, &plan.poses, margin);
        if crosses && hazard_eps.len() < hazard {
            hazard_eps.push((s, g));
        } else if !crosses && rand_eps.len() < random {
            rand_eps.push((s, g));
        } else if crosses && rand_eps.len() < random {
            // Random goals are random: some of them cross hazards too.
            rand_eps.push((s, g));
        }
    }
    if hazard > 0 && hazard_eps.is_empty() {
        return Err(LearnedBenchError::NoEpisodes(format!(
            "no laser-only plan crosses a hazard on {}",
            world.map.display()
        )));
    }
    Ok((rand_eps, hazard_eps))
}

/// What the learned stack needs: the model and its encoder.
#[derive(Clone)]
pub struct LearnedPerception {
    /// The model.
    pub model: Arc<TraversabilityModel>,
    /// The encoder, when the model has CNN channels.
    pub net: Option<Arc<EfficientNetLite0>>,
    /// The layer's settings.
    pub layer: LearnedLayerConfig,
}

fn run_episodes(
    world: &World,
    name: &str,
    set: &str,
    eps: &[Episode],
    cfg: &LearnedBenchConfig,
    learned: Option<&LearnedPerception>,
    progress: bool,
) -> Result<LearnedNavRow, LearnedBenchError> {
    let (seed, timeout) = (cfg.seed, cfg.timeout);
    let mut row = LearnedNavRow {
        world: name.into(),
        set: set.into(),
        stack: if learned.is_some() { "learned" } else { "laser" }.into(),
        ..LearnedNavRow::default()
    };
    let stats = Arc::new(Mutex::new(LearnedStats::default()));
    let mut spl = 0.0;
    for (k, &(start, goal)) in eps.iter().enumerate() {
        let mut w = world.clone();
        w.start = [start.x, start.y, start.yaw];
        let mut stack = stack_config(&w, &crate::params::Value::Null)?;
        if let Some(l) = learned {
            add_learned_layers(&mut stack, &l.layer);
        }
        let mut ns = NavSim::from_config(w, seed.wrapping_add(k as u64), &stack)?;
        if let Some(l) = learned {
            ns.set_camera(l.layer.camera_rate, Some(learned_hook(l.model.clone(), l.net.clone(), stats.clone())))?;
        }
        let r = ns.run_goal(goal, None, timeout);
        let c = HazardCounts::of(&r.events);
        row.goals += 1;
        row.reached += usize::from(r.success);
        row.clean += usize::from(r.success && c.hazard_contacts == 0 && c.cliffs == 0 && c.falls == 0);
        spl += r.spl;
        row.driven_m += r.path_length_m;
        row.hazard_contacts += c.hazard_contacts;
        row.cliffs += c.cliffs;
        row.falls += c.falls;
        row.slow_incidents += c.slow_incidents;
        if learned.is_some() {
            let truth = &ns.sim.truth;
            if let Some(layer) = ns.global.layer_mut::<LearnedLayer>("learned_layer") {
                for (x, y, _, cost) in layer.cells() {
                    if truth.hazard_class_at(x, y) == HazardClass::Free {
                        row.free_seen += 1;
                        row.free_marked_lethal += usize::from(cost == crate::costmap::cost::LETHAL_OBSTACLE);
                    }
                }
            }
        }
        if progress {
            eprintln!(
                "{name} {set} {} {}/{}: {} ({:.0} m, {} hazard contacts, {} cliffs, {} falls)",
                row.stack,
                k + 1,
                eps.len(),
                r.reason,
                r.path_length_m,
                c.hazard_contacts,
                c.cliffs,
                c.falls
            );
        }
    }
    row.spl = spl / row.goals.max(1) as f64;
    row.hazard_contacts_per_100m = row.hazard_contacts as f64 * 100.0 / row.driven_m.max(1e-9);
    let s = crate::sync::LockExt::locked(&*stats).clone();
    row.ms_per_frame = s.seconds * 1e3 / s.frames.max(1) as f64;
    Ok(row)
}

/// The layer's cost per local-costmap cycle without a new frame: the same rolling costmap with
/// and without the layer, after the layer took `frames` observations around the robot.
fn time_layer_cycle(world: &World, reps: usize) -> Result<LayerCycleRow, LearnedBenchError> {
    let base = stack_config(world, &crate::params::Value::Null)?;
    let mut with = base.clone();
    add_learned_layers(&mut with, &LearnedLayerConfig::default());
    let mut a = crate::costmap::LayeredCostmap::from_config(&base.local_costmap).map_err(RunError::from)?;
    let mut b = crate::costmap::LayeredCostmap::from_config(&with.local_costmap).map_err(RunError::from)?;
    let p = Pose2::new(world.start[0], world.start[1], world.start[2]);
    // A camera's worth of cells in front of the robot, a tenth of them hazards.
    let mut rng = goal_rng(5);
    let cells = (0..4000)
        .map(|_| crate::geometry::TraversabilityCell {
            x: p.x + rng.gen_range(0.5..3.5),
            y: p.y + rng.gen_range(-2.0..2.0),
            hazard: if rng.gen_bool(0.1) { 0.95 } else { 0.05 },
            slow: 0.0,
        })
        .collect();
    b.add_traversability(&crate::geometry::TraversabilityObservation {
        stamp: 0.0,
        origin: Point2::new(p.x, p.y),
        cells,
    });
    let time = |lc: &mut crate::costmap::LayeredCostmap| -> Result<f64, LearnedBenchError> {
        let mut v = Vec::new();
        for k in 0..reps.max(1) {
            let t0 = std::time::Instant::now();
            lc.update_map(Pose2::new(p.x + 0.01 * k as f64, p.y, p.yaw), 0.1 * k as f64).map_err(RunError::from)?;
            v.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        v.sort_by(f64::total_cmp);
        Ok(v[v.len() / 2])
    };
    let without = time(&mut a)?;
    let with_ms = time(&mut b)?;
    let remembered = b.layer_mut::<LearnedLayer>("learned_layer").map_or(0, |l| l.remembered());
    Ok(LayerCycleRow {
        remembered,
        with_layer_ms: with_ms,
        without_layer_ms: without,
        layer_ms: (with_ms - without).max(0.0),
    })
}

/// Runs the benchmark.
pub fn bench_learned(
    cfg: &LearnedBenchConfig,
    learned: &LearnedPerception,
    progress: bool,
) -> Result<LearnedBenchReport, LearnedBenchError> {
    let mut report = LearnedBenchReport::default();
    let world = World::load(&cfg.heldout)?;
    let name = name_of(&cfg.heldout);
    let (rand_eps, hazard_eps) = episodes(&world, cfg.goals, cfg.hazard_goals, cfg.seed)?;
    for (set, eps) in [("hazard", &hazard_eps), ("random", &rand_eps)] {
        for l in [None, Some(learned)] {
            report.nav.push(run_episodes(&world, &name, set, eps, cfg, l, progress)?);
        }
    }
    for path in &cfg.regression {
        let w = World::load(path)?;
        let (eps, _) = episodes(&w, cfg.regression_goals, 0, cfg.seed)?;
        for l in [None, Some(learned)] {
            report.nav.push(run_episodes(&w, &name_of(path), "regression", &eps, cfg, l, progress)?);
        }
    }
    report.cycle = time_layer_cycle(&world, 51)?;
    Ok(report)
}

/// The report as a text table.
pub fn learned_table(r: &LearnedBenchReport) -> String {
    let mut out = String::from(
        "world                  set        stack    reached clean  SPL    metres hazard-contacts /100m cliffs falls slow  free-lethal  ms/frame\n",
    );
    for n in &r.nav {
        out += &format!(
            "{:<22} {:<10} {:<8} {:>3}/{:<3} {:>5} {:.3} {:>7.0} {:>15} {:>5.2} {:>6} {:>5} {:>4}  {:>6}/{:<7} {:>6.0}\n",
            n.world,
            n.set,
            n.stack,
            n.reached,
            n.goals,
            n.clean,
            n.spl,
            n.driven_m,
            n.hazard_contacts,
            n.hazard_contacts_per_100m,
            n.cliffs,
            n.falls,
            n.slow_incidents,
            n.free_marked_lethal,
            n.free_seen,
            n.ms_per_frame
        );
    }
    let c = &r.cycle;
    out += &format!(
        "\nlocal costmap cycle without a new frame ({} cells remembered): {:.3} ms with the layer, {:.3} ms without (layer {:.3} ms)\n",
        c.remembered, c.with_layer_ms, c.without_layer_ms, c.layer_ms
    );
    out
}
