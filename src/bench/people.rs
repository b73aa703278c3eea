//! `ferrobase bench people`: navigation among people, today's stack (static + obstacle +
//! inflation) and the same stack with the people tracker and `ferrobase::PeopleLayer` in both
//! costmaps, side by side in the same run on the same seeded goals; and the tracker scored
//! against the simulator's people (CLEAR MOT), its time per scan against a brute-force baseline
//! (`people_timing.rs`).

use super::people_timing::{time_people, PeopleTimingRow};
use crate::costmap::config::PeopleLayerConfig;
use crate::geometry::{LaserScan, PersonEstimate, Pose2};
use crate::params::Value;
use crate::perception::people::MotaAccumulator;
use crate::sim::{add_people_layers, goal_rng, stack_config, visible_people, NavSim, RunError, World, WorldError};
use std::path::Path;

/// Range within which tracking is scored, metres.
pub const TRACKING_RANGE_M: f64 = 6.0;
/// A track matches a true person this close, metres.
pub const MATCH_M: f64 = 0.5;
/// Scans of each world's people run kept for the timing.
pub const TIMED_SCANS: usize = 600;

/// One stack on one world.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct PeopleNavRow {
    /// The world's name.
    pub world: String,
    /// `today` or `people`.
    pub stack: String,
    /// Goals given.
    pub goals: usize,
    /// Goals reached.
    pub reached: usize,
    /// Mean SPL over all goals (0 for a failed one).
    pub spl: f64,
    /// Metres driven.
    pub driven_m: f64,
    /// Contacts with people, of any kind.
    pub people_contacts: usize,
    /// Of those, the robot driving toward the person.
    pub robot_caused: usize,
    /// Contacts with walls and obstacles.
    pub static_contacts: usize,
    /// People contacts per 100 m driven.
    pub contacts_per_100m: f64,
    /// Smallest gap between the robot's and a person's outline, metres.
    pub min_gap_m: f64,
    /// 5th percentile of that gap over the ticks with someone within 2 m, metres.
    pub p5_gap_m: f64,
    /// Seconds stopped (below 2 cm/s) with someone within 1 m, during goals.
    pub waiting_s: f64,
    /// Recoveries run.
    pub recoveries: usize,
}

/// The tracker on one world, scored on the scans of the `people` stack's run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct PeopleTrackRow {
    /// The world's name.
    pub world: String,
    /// Scans scored.
    pub scans: usize,
    /// Visible true people over all scans.
    pub truth: usize,
    /// Misses, false positives, identity switches.
    pub misses: usize,
    /// Tracks without a person.
    pub false_positives: usize,
    /// Identity switches.
    pub id_switches: usize,
    /// CLEAR MOT accuracy.
    pub mota: f64,
    /// Position RMSE of the matched tracks, metres.
    pub rmse_m: f64,
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PeopleBenchError {
    /// A world file.
    #[error(transparent)]
    World(#[from] WorldError),
    /// Setting up a run.
    #[error(transparent)]
    Run(#[from] RunError),
    /// No reachable goal.
    #[error("no reachable goal found on {0}")]
    NoGoal(String),
}

/// `n` seeded goals, each reachable from the previous one (the first from the start).
pub fn people_goals(world: &World, n: usize, seed: u64) -> Result<Vec<Pose2>, PeopleBenchError> {
    let mut ns = NavSim::new(world.clone(), seed, &Value::Mapping(Default::default()))?;
    let mut rng = goal_rng(seed);
    let mut goals = Vec::with_capacity(n);
    for _ in 0..n {
        let g = ns.random_goal(&mut rng).ok_or_else(|| PeopleBenchError::NoGoal(world.map.display().to_string()))?;
        ns.sim.teleport(g);
        goals.push(g);
    }
    Ok(goals)
}

/// What one tick adds to the distance and waiting statistics.
#[derive(Default)]
struct Encounters {
    min_gap: f64,
    near: Vec<f64>,
    waiting_s: f64,
}

impl Encounters {
    fn tick(&mut self, ns: &NavSim, robot_radius: f64) {
        let pose = ns.sim.true_pose();
        let gap = ns
            .sim
            .people()
            .iter()
            .map(|(c, r)| (c.x - pose.x).hypot(c.y - pose.y) - r - robot_radius)
            .fold(f64::INFINITY, f64::min);
        self.min_gap = self.min_gap.min(gap);
        if gap < 2.0 {
            self.near.push(gap);
        }
        if gap < 1.0 && ns.command().speed() < 0.02 && ns.exec.state() != crate::navigation::NavState::Idle {
            self.waiting_s += ns.dt();
        }
    }
}

/// Scores the tracker's report after a scan against the true people it could see.
fn score(ns: &NavSim, mota: &mut MotaAccumulator) {
    let (Some(_), Some(tracking)) = (&ns.last_frame().scan, &ns.people) else { return };
    let l = &ns.sim.world.laser;
    let pose = ns.sim.true_pose();
    let truth = visible_people(&ns.sim.truth, &ns.sim.people(), pose, l.angle_min, l.angle_max, TRACKING_RANGE_M);
    let est = ns.last_frame().pose;
    let near: Vec<PersonEstimate> = tracking
        .people()
        .iter()
        .filter(|p| (p.position.x - est.x).hypot(p.position.y - est.y) <= TRACKING_RANGE_M)
        .copied()
        .collect();
    mota.frame(&truth, &near, MATCH_M);
}

/// Runs one stack (`people`: with the tracker and the layer) over `goals` on `world`.
pub fn run_people_stack(
    world: &World,
    name: &str,
    goals: &[Pose2],
    seed: u64,
    people: bool,
    timeout_s: f64,
    scans_out: &mut Vec<(LaserScan, Pose2, f64)>,
) -> Result<(PeopleNavRow, Option<PeopleTrackRow>), PeopleBenchError> {
    let mut cfg = stack_config(world, &Value::Mapping(Default::default()))?;
    if people {
        add_people_layers(&mut cfg, &PeopleLayerConfig::default());
    }
    let mut ns = NavSim::from_config(world.clone(), seed, &cfg)?;
    let robot_radius = ns.sim.footprint.inscribed_radius();
    let (mut enc, mut mota) = (Encounters { min_gap: f64::INFINITY, ..Default::default() }, MotaAccumulator::default());
    let (mut reached, mut spl, mut recoveries, mut scans) = (0, 0.0, 0, 0usize);
    for &g in goals {
        let r = ns.run_goal_watched(g, None, timeout_s, &mut |ns| {
            enc.tick(ns, robot_radius);
            if let (Some(scan), Some(_)) = (&ns.last_frame().scan, &ns.people) {
                scans += 1;
                score(ns, &mut mota);
                if scans_out.len() < TIMED_SCANS {
                    scans_out.push((scan.clone(), ns.last_frame().pose, ns.last_frame().time));
                }
            }
        });
        reached += usize::from(r.success);
        spl += r.spl;
        recoveries += r.recoveries;
    }
    let s = &ns.sim;
    let people_contacts = s.collisions() - s.static_collisions();
    let driven = s.travelled();
    enc.near.sort_by(f64::total_cmp);
    let p5 = enc.near.get(enc.near.len() / 20).copied().unwrap_or(f64::INFINITY);
    let row = PeopleNavRow {
        world: name.into(),
        stack: if people { "people" } else { "today" }.into(),
        goals: goals.len(),
        reached,
        spl: spl / goals.len().max(1) as f64,
        driven_m: driven,
        people_contacts,
        robot_caused: s.moving_people_collisions(),
        static_contacts: s.static_collisions(),
        contacts_per_100m: if driven > 0.0 { 100.0 * people_contacts as f64 / driven } else { 0.0 },
        min_gap_m: enc.min_gap,
        p5_gap_m: p5,
        waiting_s: enc.waiting_s,
        recoveries,
    };
    let track = people.then(|| PeopleTrackRow {
        world: name.into(),
        scans,
        truth: mota.truth,
        misses: mota.misses,
        false_positives: mota.false_positives,
        id_switches: mota.id_switches,
        mota: mota.mota(),
        rmse_m: mota.rmse(),
    });
    Ok((row, track))
}

/// Everything `ferrobase bench people` reports.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct PeopleBenchReport {
    /// Navigation, both stacks per world.
    pub nav: Vec<PeopleNavRow>,
    /// Tracking scores per world.
    pub tracking: Vec<PeopleTrackRow>,
    /// Time per scan per world, against the baseline.
    pub timing: Vec<PeopleTimingRow>,
}

/// Both stacks on every world, the same goals for both; the tracking scores of the people stack
/// and its time per scan on that run's scans against the baseline (`reps` repetitions).
pub fn bench_people(
    worlds: &[&Path],
    goals: usize,
    seed: u64,
    reps: usize,
    progress: bool,
) -> Result<PeopleBenchReport, PeopleBenchError> {
    let mut report = PeopleBenchReport::default();
    for path in worlds {
        let world = World::load(path)?;
        let name = path.file_name().map(|n| n.to_string_lossy().replace(".world.yaml", "")).unwrap_or_default();
        let list = people_goals(&world, goals, seed)?;
        let mut scans = Vec::new();
        for people in [false, true] {
            let (row, t) = run_people_stack(&world, &name, &list, seed, people, 120.0, &mut scans)?;
            if progress {
                eprintln!(
                    "{name} {}: {}/{} reached, {} people contacts ({} robot-caused) in {:.0} m",
                    row.stack, row.reached, row.goals, row.people_contacts, row.robot_caused, row.driven_m
                );
            }
            report.nav.push(row);
            report.tracking.extend(t);
        }
        let map = crate::sim::furnished_map(&crate::map::load_map(&world.map).map_err(WorldError::from)?.grid, &world);
        let mut timing = time_people(&scans, &map, reps);
        timing.world = name.clone();
        report.timing.push(timing);
    }
    Ok(report)
}

/// The report as text tables.
pub fn people_table(r: &PeopleBenchReport) -> String {
    let mut out = String::from(
        "world        stack   reached  SPL   metres  people-contacts robot-caused /100m  min-gap p5-gap waiting-s recoveries\n",
    );
    for n in &r.nav {
        out += &format!(
            "{:<12} {:<7} {:>3}/{:<4} {:.3} {:>7.0} {:>15} {:>12} {:>6.2} {:>7.2} {:>6.2} {:>9.1} {:>10}\n",
            n.world,
            n.stack,
            n.reached,
            n.goals,
            n.spl,
            n.driven_m,
            n.people_contacts,
            n.robot_caused,
            n.contacts_per_100m,
            n.min_gap_m,
            n.p5_gap_m,
            n.waiting_s,
            n.recoveries
        );
    }
    out += "\nworld        scans  truth  misses  false-pos  switches  MOTA   RMSE-m\n";
    for t in &r.tracking {
        out += &format!(
            "{:<12} {:>5} {:>6} {:>7} {:>10} {:>9}  {:.3}  {:.3}\n",
            t.world, t.scans, t.truth, t.misses, t.false_positives, t.id_switches, t.mota, t.rmse_m
        );
    }
    out += "\nworld        scans  people/scan  ms/scan  baseline-ms/scan  speedup\n";
    for t in &r.timing {
        out += &format!(
            "{:<12} {:>5} {:>12.2} {:>8.3} {:>17.3} {:>8.1}x\n",
            t.world, t.scans, t.mean_people, t.ms_per_scan, t.baseline_ms_per_scan, t.speedup
        );
    }
    out
}
