//! Learning the traversability model in the simulator, without a human: drive random goals with
//! the laser-only stack, label the floor from what happened (`labels`: swept cells traversable,
//! bumper contacts and cliff triggers hazards, slow-zone incidents slow), give frames taken
//! earlier the labels learned later (hindsight), and train the head on those samples (`dataset`,
//! `train`). `metrics` scores a model (per-cell AUROC, IoU of hazard cells).

pub mod collect;
pub mod dataset;
pub mod eval;
pub mod labels;
pub mod metrics;

pub use collect::{collect, CollectConfig, Labels, WorldCollection};
pub use dataset::Dataset;
pub use eval::{evaluate, EvalConfig, EvalReport};
pub use labels::{Label, LabelMap};

use crate::perception::traversability::{Ensemble, Provenance, TrainConfig, TraversabilityModel, MODEL_FORMAT};
use std::path::PathBuf;

/// Why collecting, training or evaluating failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A dataset file is malformed.
    #[error("dataset {path}: {reason}")]
    Dataset {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The simulation could not run.
    #[error("{world}: {reason}")]
    Sim {
        /// The world file.
        world: PathBuf,
        /// Why.
        reason: String,
    },
    /// Nothing to learn from.
    #[error("cannot train: {0}")]
    NoData(String),
}

/// Trains a model on `data` (features as `frame_features` computes them with `features`).
pub fn train(
    data: &Dataset,
    encoder: &str,
    features: &crate::perception::traversability::FeatureConfig,
    cfg: &TrainConfig,
) -> Result<TraversabilityModel, LearnError> {
    if data.features != crate::perception::traversability::FEATURE_DIM {
        return Err(LearnError::NoData(format!(
            "the dataset has {} features per sample, the model takes {}",
            data.features,
            crate::perception::traversability::FEATURE_DIM
        )));
    }
    let hazards = data.samples.iter().filter(|s| s.hazard == Some(true)).count();
    let free = data.samples.iter().filter(|s| s.hazard == Some(false)).count();
    if hazards == 0 || free == 0 {
        return Err(LearnError::NoData(format!("{hazards} hazard and {free} traversable samples; both are needed")));
    }
    let t0 = std::time::Instant::now();
    let head = Ensemble::train(&data.samples, data.features, cfg);
    let provenance = Provenance {
        samples: data.samples.len(),
        hazard_samples: hazards,
        slow_samples: data.samples.iter().filter(|s| s.slow == Some(true)).count(),
        train_seconds: t0.elapsed().as_secs_f64(),
        ..data.provenance.clone()
    };
    Ok(TraversabilityModel {
        format: MODEL_FORMAT.into(),
        encoder: encoder.into(),
        cell_px: features.cell_px,
        max_depth: features.max_depth,
        depth_step: features.depth_step,
        features: data.features,
        provenance,
        head,
    })
}
