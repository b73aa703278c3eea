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

/// Three panels side by side over `region` ([x0, y0, x1, y1], metres) at the costmaps'
/// resolution: the true hazards over the walls (low obstacles red, glass cyan, drops purple, slow
/// zones yellow), the laser-only stack's costmap, and the learned stack's costmap (rviz colours).
pub fn render_hazard_panels(
    truth: &super::Truth,
    laser: &crate::costmap::Costmap,
    learned: &crate::costmap::Costmap,
    region: [f64; 4],
) -> image::RgbImage {
    use super::{HazardClass, LethalKind};
    let res = laser.resolution();
    let w = ((region[2] - region[0]) / res).ceil().max(1.0) as u32;
    let h = ((region[3] - region[1]) / res).ceil().max(1.0) as u32;
    let gap = 6;
    let mut img = image::RgbImage::from_pixel(3 * w + 2 * gap, h, image::Rgb([255, 255, 255]));
    let costmap_rgb = |c: &crate::costmap::Costmap, x: f64, y: f64| -> [u8; 3] {
        c.world_to_map(x, y).and_then(|(mx, my)| c.cost(mx, my)).map_or([128, 128, 128], crate::costmap::cost_rgb)
    };
    for py in 0..h {
        for px in 0..w {
            let x = region[0] + (px as f64 + 0.5) * res;
            let y = region[3] - (py as f64 + 0.5) * res;
            let t = match truth.hazard_class_at(x, y) {
                HazardClass::Free => [255, 255, 255],
                HazardClass::Lethal(LethalKind::Wall) => [40, 40, 40],
                HazardClass::Lethal(LethalKind::LowObstacle) => [220, 30, 30],
                HazardClass::Lethal(LethalKind::Glass) => [0, 200, 220],
                HazardClass::Lethal(LethalKind::Drop) => [120, 40, 160],
                HazardClass::Slow { .. } => [240, 200, 40],
            };
            img.put_pixel(px, py, image::Rgb(t));
            img.put_pixel(w + gap + px, py, image::Rgb(costmap_rgb(laser, x, y)));
            img.put_pixel(2 * (w + gap) + px, py, image::Rgb(costmap_rgb(learned, x, y)));
        }
    }
    img
}
