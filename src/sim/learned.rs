//! The learned traversability layer in the simulated stack: a `ferrobase::LearnedLayer` in both
//! costmaps, and a camera hook that runs the model on each frame (placed at the stack's pose
//! estimate, as a robot would) and hands the bird's-eye observation to every layer that takes it.

use super::run::CameraHook;
use crate::costmap::config::{LearnedLayerConfig, PluginConfig};
use crate::navigation::StackConfig;
use crate::perception::traversability::TraversabilityModel;
use crate::sync::LockExt;
use crate::vision::efficientnet::EfficientNetLite0;
use std::sync::{Arc, Mutex};

/// Inserts a learned layer (named "learned_layer") in both costmaps of `cfg`, before their
/// inflation layer (so its lethal cells are inflated), else last.
pub fn add_learned_layers(cfg: &mut StackConfig, layer: &LearnedLayerConfig) {
    for c in [&mut cfg.global_costmap, &mut cfg.local_costmap] {
        let at = c.plugins.iter().position(|p| matches!(p, PluginConfig::Inflation(..))).unwrap_or(c.plugins.len());
        c.plugins.insert(at, PluginConfig::Learned("learned_layer".into(), layer.clone()));
    }
}

/// The settings of the first learned layer in either costmap of `cfg`.
pub fn learned_layer_config(cfg: &StackConfig) -> Option<LearnedLayerConfig> {
    [&cfg.global_costmap, &cfg.local_costmap].iter().find_map(|c| {
        c.plugins.iter().find_map(|p| match p {
            PluginConfig::Learned(_, l) => Some(l.clone()),
            _ => None,
        })
    })
}

/// What the learned perception did during a run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LearnedStats {
    /// Frames the model ran on.
    pub frames: usize,
    /// Frames refused (with the last reason).
    pub errors: usize,
    /// The last refusal.
    pub last_error: Option<String>,
    /// Wall time of features + head + projection, summed, seconds.
    pub seconds: f64,
    /// Bird's-eye cells handed to the layers, summed.
    pub cells: usize,
}

/// A camera hook running `model` on every frame (CNN channels from `net` when the model has them)
/// and feeding both costmaps; what it did is added to `stats`.
pub fn learned_hook(
    model: Arc<TraversabilityModel>,
    net: Option<Arc<EfficientNetLite0>>,
    stats: Arc<Mutex<LearnedStats>>,
) -> CameraHook {
    Box::new(move |tick| {
        let t0 = std::time::Instant::now();
        let mut capture = tick.frame.clone();
        capture.robot_pose = tick.estimate;
        let result = model.observe(&capture, net.as_deref());
        let mut s = stats.locked();
        s.seconds += t0.elapsed().as_secs_f64();
        match result {
            Ok((_, _, obs)) => {
                s.frames += 1;
                s.cells += obs.cells.len();
                tick.global.add_traversability(&obs);
                tick.local.add_traversability(&obs);
            }
            Err(e) => {
                s.errors += 1;
                s.last_error = Some(e.to_string());
            }
        }
    })
}
