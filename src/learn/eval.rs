//! `ferrobase learn eval`: a model against the simulator's truth, on worlds it was not trained
//! in. The stack drives random goals with the camera on; every frame's cells are predicted and
//! scored at their label points (per-cell AUROC, hazard vs free floor; walls, which the laser
//! sees, left out), and the frames are fused by a learned layer whose lethal cells are compared
//! with the true hazard cells it saw (IoU).

use super::metrics::{auroc, iou};
use super::LearnError;
use crate::costmap::config::LearnedLayerConfig;
use crate::costmap::{GridGeometry, Layer, LearnedLayer};
use crate::perception::traversability::features::{CNN_DIM, GEO_NAMES};
use crate::perception::traversability::{label_point, TraversabilityModel, FEATURE_DIM};
use crate::sim::{goal_rng, HazardClass, LethalKind, NavSim, World};
use crate::vision::efficientnet::EfficientNetLite0;
use std::path::PathBuf;

/// Evaluation settings.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalConfig {
    /// The worlds.
    pub worlds: Vec<PathBuf>,
    /// Random goals per world.
    pub goals: usize,
    /// Seed.
    pub seed: u64,
    /// Camera frames per simulated second.
    pub camera_hz: f64,
    /// Give up on a goal after this many simulated seconds.
    pub timeout: f64,
    /// The layer that fuses the frames.
    pub layer: LearnedLayerConfig,
}

/// The scores of one world.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct EvalReport {
    /// The world.
    pub world: String,
    /// Frames scored.
    pub frames: usize,
    /// Cells scored: hazard, free.
    pub cells: (usize, usize),
    /// Per-cell AUROC, hazard vs free.
    pub auroc: Option<f64>,
    /// The same cells scored by a depth-only rule (the larger of the shares of depth points above
    /// and below the floor band, and of missing returns where the floor should be): the baseline.
    pub auroc_depth_rule: Option<f64>,
    /// Per-cell AUROC by hazard kind (that kind vs free): low obstacle, glass, drop.
    pub auroc_by_kind: Vec<(String, Option<f64>)>,
    /// IoU of the layer's lethal cells with the true hazard cells, over the cells it saw.
    pub iou: Option<f64>,
    /// At fused-probability thresholds 0.5 … 0.9: (threshold, IoU, share of free floor above it).
    pub by_threshold: Vec<(f64, Option<f64>, f64)>,
    /// Free floor cells the layer saw, and of those marked lethal.
    pub free_seen: usize,
    /// Of `free_seen`, the share marked lethal.
    pub free_marked_lethal: f64,
    /// Mean wall time per frame (features + head + projection), ms.
    pub ms_per_frame: f64,
}

/// Scores `model` on every world.
pub fn evaluate(
    cfg: &EvalConfig,
    model: &TraversabilityModel,
    net: Option<&EfficientNetLite0>,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<EvalReport>, LearnError> {
    cfg.worlds.iter().map(|w| evaluate_world(cfg, w, model, net, progress)).collect()
}

fn evaluate_world(
    cfg: &EvalConfig,
    path: &std::path::Path,
    model: &TraversabilityModel,
    net: Option<&EfficientNetLite0>,
    progress: &mut dyn FnMut(&str),
) -> Result<EvalReport, LearnError> {
    let sim_err = |e: String| LearnError::Sim { world: path.into(), reason: e };
    let world = World::load(path).map_err(|e| sim_err(e.to_string()))?;
    let mut ns = NavSim::new(world, cfg.seed, &crate::params::Value::Null).map_err(|e| sim_err(e.to_string()))?;
    ns.set_camera(cfg.camera_hz, None).map_err(|e| sim_err(e.to_string()))?;
    let mut layer = LearnedLayer::new("learned_layer", cfg.layer.clone());
    layer.match_size(&GridGeometry { size_x: 1, size_y: 1, resolution: 0.05, origin_x: 0.0, origin_y: 0.0 });
    let (mut scores, mut truths, mut kinds) = (Vec::new(), Vec::new(), Vec::new());
    let mut rule_scores = Vec::new();
    let mut rng = goal_rng(cfg.seed);
    let (mut frames, mut seconds) = (0usize, 0f64);
    let mut failure = None;
    for g in 0..cfg.goals {
        let Some(goal) = ns.random_goal(&mut rng) else { break };
        let mut last_stamp = f64::NEG_INFINITY;
        let r = ns.run_goal_watched(goal, None, cfg.timeout, &mut |ns: &NavSim| {
            let Some(cap) = ns.last_capture() else { return };
            if cap.stamp <= last_stamp {
                return;
            }
            last_stamp = cap.stamp;
            let t0 = std::time::Instant::now();
            let (frame, preds, obs) = match model.observe(cap, net) {
                Ok(v) => v,
                Err(e) => {
                    failure = Some(e.to_string());
                    return;
                }
            };
            seconds += t0.elapsed().as_secs_f64();
            frames += 1;
            layer.add_traversability(&obs);
            for (i, (g, p)) in frame.geometry.iter().zip(&preds).enumerate() {
                let Some((x, y)) = label_point(g) else { continue };
                let class = ns.sim.truth.hazard_class_at(x, y);
                let truth = match class {
                    HazardClass::Lethal(LethalKind::Wall) => continue,
                    HazardClass::Lethal(k) => Some(k),
                    HazardClass::Free | HazardClass::Slow { .. } => None,
                };
                scores.push(p.hazard);
                rule_scores.push(depth_rule(&frame.values[i * FEATURE_DIM..(i + 1) * FEATURE_DIM]));
                truths.push(truth.is_some());
                kinds.push(truth);
            }
        });
        if let Some(e) = failure.take() {
            return Err(sim_err(format!("model: {e}")));
        }
        progress(&format!("{} goal {}/{}: {} ({} frames)", path.display(), g + 1, cfg.goals, r.reason, frames));
    }
    let by_kind = [LethalKind::LowObstacle, LethalKind::Glass, LethalKind::Drop]
        .iter()
        .map(|k| {
            let (s, t): (Vec<f32>, Vec<bool>) = scores
                .iter()
                .zip(&kinds)
                .filter(|(_, c)| c.is_none() || c.as_ref() == Some(k))
                .map(|(s, c)| (*s, c.is_some()))
                .unzip();
            (format!("{k:?}"), auroc(&s, &t))
        })
        .collect();
    // The layer's cells against the truth (walls left out).
    let (mut pred, mut truth) = (Vec::new(), Vec::new());
    let (mut free_seen, mut free_lethal) = (0usize, 0usize);
    let mut fused = Vec::new();
    for (x, y, p, cost) in layer.cells() {
        let class = ns.sim.truth.hazard_class_at(x, y);
        if class == HazardClass::Lethal(LethalKind::Wall) {
            continue;
        }
        let lethal = cost == crate::costmap::cost::LETHAL_OBSTACLE;
        pred.push(lethal);
        truth.push(class.is_lethal());
        fused.push(p);
        if !class.is_lethal() {
            free_seen += 1;
            free_lethal += usize::from(lethal);
        }
    }
    let by_threshold = [0.5, 0.6, 0.7, 0.8, 0.9]
        .iter()
        .map(|&t| {
            let above: Vec<bool> = fused.iter().map(|&p| f64::from(p) >= t).collect();
            let free_above = above.iter().zip(&truth).filter(|(a, h)| **a && !**h).count();
            (t, iou(&above, &truth), free_above as f64 / free_seen.max(1) as f64)
        })
        .collect();
    Ok(EvalReport {
        by_threshold,
        world: path.display().to_string(),
        frames,
        cells: (truths.iter().filter(|t| **t).count(), truths.iter().filter(|t| !**t).count()),
        auroc: auroc(&scores, &truths),
        auroc_depth_rule: auroc(&rule_scores, &truths),
        auroc_by_kind: by_kind,
        iou: iou(&pred, &truth),
        free_seen,
        free_marked_lethal: free_lethal as f64 / free_seen.max(1) as f64,
        ms_per_frame: seconds * 1e3 / frames.max(1) as f64,
    })
}

/// The depth-only baseline score of a cell's features.
fn depth_rule(x: &[f32]) -> f32 {
    let ch = |name: &str| GEO_NAMES.iter().position(|n| *n == name).map_or(0.0, |k| x[CNN_DIM + k]);
    ch("frac_above").max(ch("frac_below")).max(ch("no_return_floor"))
}
