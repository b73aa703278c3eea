//! Learned traversability from RGB-D (seed 000's image-space student, with a self-supervised
//! signal): per-cell features of a frame (`features`: the frozen CNN's stride-8/16 channels plus
//! geometric channels from depth), a small trained ensemble head (`head`) predicting hazard and
//! slow-zone probabilities, and their projection to the map (`bev`) for the costmap's
//! `ferrobase::LearnedLayer`.
//!
//! The model file (JSON) carries the encoder's fingerprint: a model trained on other CNN weights
//! is refused, as MACK knowledge is.

pub mod bev;
pub mod features;
pub mod head;

pub use bev::{label_point, project};
pub use features::{frame_features, CellGeometry, FeatureConfig, FrameFeatures, FEATURE_DIM};
pub use head::{CellPrediction, Ensemble, Sample, TrainConfig};

use crate::files::FileError;
use crate::geometry::TraversabilityObservation;
use crate::perception::RgbdCapture;
use crate::vision::efficientnet::EfficientNetLite0;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The model file's format name.
pub const MODEL_FORMAT: &str = "ferrobase-traversability-1";
/// Largest model file read, bytes.
pub const MAX_MODEL_BYTES: u64 = 16 << 20;

/// Why traversability could not be computed or a model not loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TraversabilityError {
    /// Settings that cannot work.
    #[error("traversability settings: {0}")]
    Config(String),
    /// A capture that cannot be read.
    #[error("RGB-D capture unusable for traversability: {0}")]
    Capture(String),
    /// The model file could not be read.
    #[error("traversability model {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: FileError,
    },
    /// The model file is malformed.
    #[error("traversability model {path}: {reason}")]
    Model {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The model was trained on other encoder weights.
    #[error("traversability model {path} was trained on encoder {model}, but the loaded encoder is {encoder}; retrain it (`ferrobase learn train`)")]
    EncoderMismatch {
        /// The file.
        path: PathBuf,
        /// The model's fingerprint.
        model: String,
        /// The encoder's.
        encoder: String,
    },
}

/// Where the model came from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Worlds the frames were collected in.
    pub worlds: Vec<String>,
    /// Frames collected.
    pub frames: usize,
    /// Labelled samples trained on.
    pub samples: usize,
    /// Of those, labelled hazard.
    pub hazard_samples: usize,
    /// Of those, labelled slow zone.
    pub slow_samples: usize,
    /// The label source ("self-supervised" or "privileged").
    pub labels: String,
    /// Training wall time, seconds.
    pub train_seconds: f64,
}

/// A trained traversability model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraversabilityModel {
    /// [`MODEL_FORMAT`].
    pub format: String,
    /// The encoder's fingerprint (hex), or "none" for a model without CNN channels.
    pub encoder: String,
    /// Cell side, colour pixels.
    pub cell_px: usize,
    /// Depth range the features assume, metres.
    pub max_depth: f64,
    /// Depth subsampling.
    pub depth_step: usize,
    /// Feature channels (must be [`FEATURE_DIM`]).
    pub features: usize,
    /// Where it came from.
    pub provenance: Provenance,
    /// The head.
    pub head: Ensemble,
}

/// The encoder fingerprint as the model file records it.
pub fn encoder_id(net: Option<&EfficientNetLite0>) -> String {
    net.map_or_else(|| "none".to_string(), |n| format!("{:016x}", n.fingerprint()))
}

impl TraversabilityModel {
    /// The feature settings the model was trained with.
    pub fn feature_config(&self) -> FeatureConfig {
        FeatureConfig {
            cell_px: self.cell_px,
            max_depth: self.max_depth,
            depth_step: self.depth_step,
            cnn: self.encoder != "none",
        }
    }

    /// Whether the model file at `path` has CNN channels (and so needs the encoder to load).
    pub fn needs_encoder(path: &Path) -> Result<bool, TraversabilityError> {
        #[derive(Deserialize)]
        struct Head {
            encoder: String,
        }
        let text = crate::files::read_text_limited(path, MAX_MODEL_BYTES)
            .map_err(|source| TraversabilityError::Read { path: path.into(), source })?;
        let h: Head = serde_json::from_str(&text)
            .map_err(|e| TraversabilityError::Model { path: path.into(), reason: e.to_string() })?;
        Ok(h.encoder != "none")
    }

    /// Reads a model file and checks it against the encoder that will feed it.
    pub fn load(path: &Path, net: Option<&EfficientNetLite0>) -> Result<Self, TraversabilityError> {
        let text = crate::files::read_text_limited(path, MAX_MODEL_BYTES)
            .map_err(|source| TraversabilityError::Read { path: path.into(), source })?;
        let bad = |reason: String| TraversabilityError::Model { path: path.into(), reason };
        let m: Self = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if m.format != MODEL_FORMAT {
            return Err(bad(format!("format {:?}, expected {MODEL_FORMAT:?}", m.format)));
        }
        if m.features != FEATURE_DIM || !m.head.is_valid(FEATURE_DIM) {
            return Err(bad(format!("head does not take {FEATURE_DIM} finite features")));
        }
        let sizes_ok = (4..=64).contains(&m.cell_px) && m.max_depth > 0.0 && m.max_depth <= 20.0;
        if !sizes_ok || m.depth_step == 0 {
            return Err(bad("cell_px, max_depth or depth_step out of range".into()));
        }
        let encoder = encoder_id(net);
        if m.encoder != "none" && m.encoder != encoder {
            return Err(TraversabilityError::EncoderMismatch { path: path.into(), model: m.encoder, encoder });
        }
        Ok(m)
    }

    /// Writes the model file.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let text = serde_json::to_string(self).map_err(std::io::Error::other)?;
        std::fs::write(path, text)
    }

    /// Predictions for every cell of a frame's features.
    pub fn predict(&self, frame: &FrameFeatures) -> Vec<CellPrediction> {
        let (mut z, mut h) = (Vec::new(), Vec::new());
        frame.values.chunks_exact(FEATURE_DIM).map(|x| self.head.predict_with(x, &mut z, &mut h)).collect()
    }

    /// One frame end to end: features, predictions, and the bird's-eye observation.
    pub fn observe(
        &self,
        capture: &RgbdCapture,
        net: Option<&EfficientNetLite0>,
    ) -> Result<(FrameFeatures, Vec<CellPrediction>, TraversabilityObservation), TraversabilityError> {
        let frame = frame_features(capture, net, &self.feature_config())?;
        let preds = self.predict(&frame);
        let obs = project(&frame, &preds);
        Ok((frame, preds, obs))
    }
}

#[cfg(test)]
#[path = "tests.rs"]
mod tests;
