//! `ferrobase learn collect`: the laser-only stack drives random goals in the training worlds (it
//! will hit what it cannot see) with the camera on. Every tick the true footprint, the speed and
//! the base's events go into a [`LabelMap`]; every frame's cell features are kept with each
//! cell's label point. When the world is done, every kept frame takes the labels the robot learned
//! later (hindsight) and its labelled cells become samples.
//!
//! The privileged teacher (the simulator's per-point truth) labels the same cells when asked
//! (`Labels::Privileged`): for evaluation and seed 000's distillation comparison, never the default.

use super::{Dataset, LabelMap, LearnError};
use crate::geometry::{Point2, Pose2};
use crate::perception::traversability::{
    frame_features, label_point, FeatureConfig, FrameFeatures, Provenance, Sample,
};
use crate::sim::{goal_rng, HazardClass, HazardEventKind, NavSim, Side, World};
use crate::vision::efficientnet::EfficientNetLite0;
use rand::Rng;
use std::path::PathBuf;

/// How far beyond a contact or cliff point never-driven cells are labelled hazard, metres.
pub const HAZARD_EXTENT: f64 = 0.15;

/// Where labels come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Labels {
    /// What the robot learned by driving (the default).
    SelfSupervised,
    /// The simulator's truth at each cell's label point.
    Privileged,
}

/// Collection settings.
#[derive(Debug, Clone, PartialEq)]
pub struct CollectConfig {
    /// The worlds to drive in.
    pub worlds: Vec<PathBuf>,
    /// Random goals per world.
    pub goals: usize,
    /// Seed of goals and noise.
    pub seed: u64,
    /// Camera frames per simulated second.
    pub camera_hz: f64,
    /// Give up on a goal after this many simulated seconds.
    pub timeout: f64,
    /// The label source.
    pub labels: Labels,
    /// At most this many traversable samples per hazard sample (the rest are dropped at random).
    pub max_free_per_hazard: usize,
    /// The features.
    pub features: FeatureConfig,
    /// Speed above which driving over a cell without incident says it is no slow zone, m/s.
    pub fast_speed: f64,
    /// Also label the same cells with the other source (for the distillation comparison).
    pub also_other_labels: bool,
}

impl Default for CollectConfig {
    fn default() -> Self {
        Self {
            worlds: Vec::new(),
            goals: 20,
            seed: 1,
            camera_hz: 1.0,
            timeout: 90.0,
            labels: Labels::SelfSupervised,
            max_free_per_hazard: 20,
            features: FeatureConfig::default(),
            fast_speed: 0.3,
            also_other_labels: false,
        }
    }
}

/// What one world's drive gave.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct WorldCollection {
    /// The world file.
    pub world: String,
    /// Goals driven.
    pub goals: usize,
    /// Frames kept.
    pub frames: usize,
    /// Simulated seconds driven.
    pub sim_seconds: f64,
    /// Bumper contacts with hazards, cliff triggers, falls, slow-zone incidents.
    pub contacts: usize,
    /// Cliff triggers.
    pub cliffs: usize,
    /// Falls (the robot is put back at the start and the world's drive goes on).
    pub falls: usize,
    /// Slow-zone incidents.
    pub slow_incidents: usize,
    /// Labelled cells of the map: hazard, traversable, slow.
    pub label_cells: (usize, usize, usize),
    /// Samples: hazard, traversable (kept), slow.
    pub samples: (usize, usize, usize),
}

/// Drives every world and returns the samples (and, with `also_other_labels`, the same cells
/// under the other label source); `progress` gets a line per goal.
pub fn collect(
    cfg: &CollectConfig,
    net: Option<&EfficientNetLite0>,
    progress: &mut dyn FnMut(&str),
) -> Result<(Dataset, Option<Dataset>, Vec<WorldCollection>), LearnError> {
    let mut samples = Vec::new();
    let mut others = Vec::new();
    let mut report = Vec::new();
    let mut frames_total = 0;
    for (wi, path) in cfg.worlds.iter().enumerate() {
        let seed = cfg.seed.wrapping_add(wi as u64 * 1000);
        let (s, o, r) = collect_world(cfg, path, seed, net, progress)?;
        frames_total += r.frames;
        samples.extend(s);
        others.extend(o.unwrap_or_default());
        report.push(r);
    }
    let provenance = |labels: Labels| Provenance {
        worlds: cfg.worlds.iter().map(|p| p.display().to_string()).collect(),
        frames: frames_total,
        labels: match labels {
            Labels::SelfSupervised => "self-supervised".into(),
            Labels::Privileged => "privileged".into(),
        },
        ..Provenance::default()
    };
    let other = match cfg.labels {
        Labels::SelfSupervised => Labels::Privileged,
        Labels::Privileged => Labels::SelfSupervised,
    };
    const D: usize = crate::perception::traversability::FEATURE_DIM;
    let main = Dataset { features: D, samples, provenance: provenance(cfg.labels) };
    let also = cfg.also_other_labels.then(|| Dataset { features: D, samples: others, provenance: provenance(other) });
    Ok((main, also, report))
}

fn new_sim(path: &std::path::Path, seed: u64, cfg: &CollectConfig, start: Option<Pose2>) -> Result<NavSim, LearnError> {
    let sim_err = |e: String| LearnError::Sim { world: path.into(), reason: e };
    let mut world = World::load(path).map_err(|e| sim_err(e.to_string()))?;
    if let Some(s) = start {
        world.start = [s.x, s.y, s.yaw];
    }
    let mut ns = NavSim::new(world, seed, &crate::params::Value::Null).map_err(|e| sim_err(e.to_string()))?;
    ns.set_camera(cfg.camera_hz, None).map_err(|e| sim_err(e.to_string()))?;
    Ok(ns)
}

/// One world's samples, the same cells under the other labels when asked, and the report.
type WorldSamples = (Vec<Sample>, Option<Vec<Sample>>, WorldCollection);

/// A cell's label at a map point: (hazard, slow zone), if known.
type LabelFn<'a> = &'a dyn Fn(f64, f64) -> Option<(bool, Option<bool>)>;

fn collect_world(
    cfg: &CollectConfig,
    path: &std::path::Path,
    seed: u64,
    net: Option<&EfficientNetLite0>,
    progress: &mut dyn FnMut(&str),
) -> Result<WorldSamples, LearnError> {
    let mut ns = new_sim(path, seed, cfg, None)?;
    let mut labels = LabelMap::new(0.05, cfg.fast_speed);
    let mut frames: Vec<FrameFeatures> = Vec::new();
    let mut rep = WorldCollection { world: path.display().to_string(), ..WorldCollection::default() };
    let mut rng = goal_rng(seed);
    let mut feature_error = None;
    let t_start = ns.sim.time();
    let mut sim_before = 0.0;
    for g in 0..cfg.goals {
        let Some(goal) = ns.random_goal(&mut rng) else { break };
        let mut seen_events = ns.sim.events().len();
        let mut last_stamp = f64::NEG_INFINITY;
        let r = ns.run_goal_watched(goal, None, cfg.timeout, &mut |ns: &NavSim| {
            let pose = ns.sim.true_pose();
            let outline = ns.sim.footprint.transformed(&pose);
            let tw = ns.last_frame().twist;
            let events = &ns.sim.events()[seen_events..];
            let mut incident = false;
            for e in events {
                match e.kind {
                    HazardEventKind::Bump { point, .. } => {
                        labels.hazard_at(Point2::new(point[0], point[1]), 0.05, HAZARD_EXTENT);
                        incident = true;
                    }
                    HazardEventKind::Cliff { side } => {
                        let s = ns.sim.cliff_sensors()[usize::from(side == Side::Right)];
                        labels.hazard_at(to_map(pose, s), 0.05, HAZARD_EXTENT);
                        incident = true;
                    }
                    HazardEventKind::Fall => {
                        labels.hazard_at(Point2::new(pose.x, pose.y), 0.1, HAZARD_EXTENT);
                        incident = true;
                    }
                    HazardEventKind::Slow { .. } => {
                        labels.slow_incident(&outline);
                        incident = true;
                    }
                }
            }
            seen_events = ns.sim.events().len();
            if !incident && !ns.sim.fallen() {
                labels.drove(&outline, tw.vx.hypot(tw.vy));
            }
            if let Some(cap) = ns.last_capture() {
                if cap.stamp > last_stamp {
                    last_stamp = cap.stamp;
                    match frame_features(cap, net, &cfg.features) {
                        Ok(f) => frames.push(f),
                        Err(e) => feature_error = Some(e.to_string()),
                    }
                }
            }
        });
        if let Some(e) = feature_error.take() {
            return Err(LearnError::Sim { world: path.into(), reason: format!("features: {e}") });
        }
        rep.goals += 1;
        progress(&format!(
            "{} goal {}/{}: {} ({:.0} s, {:.1} m), {} frames",
            path.display(),
            g + 1,
            cfg.goals,
            r.reason,
            r.time_s,
            r.path_length_m,
            frames.len()
        ));
        // A fall ends the episode, and a robot pinned against what its laser cannot see stays
        // pinned: the drive goes on from a free place with a fresh stack (the labels are kept).
        let bumped =
            r.events.iter().any(|e| matches!(e.kind, HazardEventKind::Bump { .. } | HazardEventKind::Cliff { .. }));
        if ns.sim.fallen() || (!r.success && bumped) {
            rep.falls += usize::from(ns.sim.fallen());
            sim_before += ns.sim.time() - t_start;
            count_events(&mut rep, ns.sim.events());
            let start = free_start(&ns, &mut rng);
            ns = new_sim(path, seed.wrapping_add(g as u64 + 1), cfg, start)?;
        }
    }
    rep.sim_seconds = sim_before + ns.sim.time() - t_start;
    count_events(&mut rep, ns.sim.events());
    rep.frames = frames.len();
    rep.label_cells = labels.counts();

    let truth = &ns.sim.truth;
    let self_label = |x: f64, y: f64| labels.label_at(x, y).map(|l| (l.hazard, l.slow));
    let truth_label = |x: f64, y: f64| match truth.hazard_class_at(x, y) {
        HazardClass::Free => Some((false, Some(false))),
        HazardClass::Lethal(_) => Some((true, None)),
        HazardClass::Slow { .. } => Some((false, Some(true))),
    };
    let (primary, other): (LabelFn<'_>, LabelFn<'_>) = match cfg.labels {
        Labels::SelfSupervised => (&self_label, &truth_label),
        Labels::Privileged => (&truth_label, &self_label),
    };
    let out = samples_of(&frames, primary, cfg.max_free_per_hazard, seed);
    let also = cfg.also_other_labels.then(|| samples_of(&frames, other, cfg.max_free_per_hazard, seed));
    rep.samples = (
        out.iter().filter(|s| s.hazard == Some(true)).count(),
        out.iter().filter(|s| s.hazard == Some(false)).count(),
        out.iter().filter(|s| s.slow == Some(true)).count(),
    );
    Ok((out, also, rep))
}

/// The labelled cells of `frames` as samples, at most `max_free` traversable ones per hazard one
/// (the rest dropped at random; slow-zone samples are all kept).
fn samples_of(frames: &[FrameFeatures], label: LabelFn<'_>, max_free: usize, seed: u64) -> Vec<Sample> {
    const D: usize = crate::perception::traversability::FEATURE_DIM;
    let mut out = Vec::new();
    for f in frames {
        for (i, p) in f.geometry_cells() {
            if let Some((hazard, slow)) = label(p.0, p.1) {
                out.push(Sample { x: f.values[i * D..(i + 1) * D].to_vec(), hazard: Some(hazard), slow });
            }
        }
    }
    let hazards = out.iter().filter(|s| s.hazard == Some(true)).count();
    let free = out.len() - hazards;
    let keep_free = (hazards.max(50) * max_free).min(free);
    let p = keep_free as f64 / free.max(1) as f64;
    let mut drop_rng = goal_rng(seed ^ 0x5eed);
    out.retain(|s| s.hazard == Some(true) || s.slow == Some(true) || drop_rng.gen_bool(p.clamp(0.0, 1.0)));
    out
}

/// A free pose away from every hazard (the stack's global costmap free there), if one is found.
fn free_start(ns: &NavSim, rng: &mut rand_chacha::ChaCha8Rng) -> Option<Pose2> {
    let c = ns.global.master();
    for _ in 0..1000 {
        let (x, y) = (rng.gen_range(0..c.size_x()), rng.gen_range(0..c.size_y()));
        if c.cost(x, y) != Some(0) {
            continue;
        }
        let (wx, wy) = c.map_to_world(x, y);
        let clear = (0..16).all(|k| {
            let a = k as f64 * std::f64::consts::PI / 8.0;
            (1..=3).all(|r| {
                let d = 0.25 * r as f64;
                ns.sim.truth.hazard_class_at(wx + d * a.cos(), wy + d * a.sin()) == HazardClass::Free
            })
        });
        if clear {
            return Some(Pose2::new(wx, wy, rng.gen_range(-3.1..3.1)));
        }
    }
    None
}

fn count_events(rep: &mut WorldCollection, events: &[crate::sim::HazardEvent]) {
    for e in events {
        match e.kind {
            HazardEventKind::Bump { what, .. } => {
                if matches!(what, crate::sim::ContactWith::LowObstacle | crate::sim::ContactWith::Glass) {
                    rep.contacts += 1;
                }
            }
            HazardEventKind::Cliff { .. } => rep.cliffs += 1,
            HazardEventKind::Fall => {}
            HazardEventKind::Slow { .. } => rep.slow_incidents += 1,
        }
    }
}

fn to_map(pose: Pose2, p: [f64; 2]) -> Point2 {
    let (s, c) = pose.yaw.sin_cos();
    Point2::new(pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1])
}

/// The cells of a frame that have a label point: (cell index, point).
trait GeometryCells {
    fn geometry_cells(&self) -> Vec<(usize, (f64, f64))>;
}

impl GeometryCells for FrameFeatures {
    fn geometry_cells(&self) -> Vec<(usize, (f64, f64))> {
        self.geometry.iter().enumerate().filter_map(|(i, g)| label_point(g).map(|p| (i, p))).collect()
    }
}
