//! `ferrobase learn`: collect self-supervised traversability samples in the simulator, train the
//! model the learned costmap layer runs, and score it against the simulator's truth.

use anyhow::{Context, Result};
use clap::Subcommand;
use ferrobase::costmap::config::LearnedLayerConfig;
use ferrobase::learn::{collect, evaluate, train, CollectConfig, Dataset, EvalConfig, Labels};
use ferrobase::perception::traversability::{encoder_id, FeatureConfig, TrainConfig, TraversabilityModel};
use ferrobase::vision::efficientnet::EfficientNetLite0;
use std::path::{Path, PathBuf};

/// The model the learned layer loads by default.
pub(crate) const DEFAULT_MODEL: &str = "data/learned/traversability.json";

#[derive(Subcommand)]
pub(crate) enum LearnCommand {
    /// Drive random goals with the laser-only stack and the camera on; label the floor from what
    /// happened (hindsight) and write the samples.
    Collect {
        /// Training worlds (repeatable).
        #[arg(long, required = true)]
        world: Vec<PathBuf>,
        /// Random goals per world.
        #[arg(long, default_value_t = 20)]
        goals: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Camera frames per simulated second.
        #[arg(long, default_value_t = 1.0)]
        camera_hz: f64,
        /// Give up on a goal after this many simulated seconds.
        #[arg(long, default_value_t = 90.0)]
        timeout: f64,
        /// Label with the simulator's truth instead of what the robot learned (evaluation and
        /// distillation experiments only).
        #[arg(long)]
        privileged: bool,
        /// Geometric and colour channels only (no CNN).
        #[arg(long)]
        no_cnn: bool,
        /// The sample file.
        #[arg(long, default_value = "target/learned/samples.bin")]
        out: PathBuf,
        /// Also write the same cells labelled by the other source (privileged when the default
        /// is self-supervised) to this file.
        #[arg(long)]
        other_labels: Option<PathBuf>,
    },
    /// Train the head on collected samples and write the model.
    Train {
        /// Sample files (repeatable).
        #[arg(long, required = true)]
        data: Vec<PathBuf>,
        /// The model file.
        #[arg(long, default_value = DEFAULT_MODEL)]
        out: PathBuf,
        /// Ensemble members.
        #[arg(long, default_value_t = 3)]
        members: usize,
        /// Hidden units.
        #[arg(long, default_value_t = 32)]
        hidden: usize,
        /// Passes over the data.
        #[arg(long, default_value_t = 12)]
        epochs: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The samples have no CNN channels (collected with --no-cnn).
        #[arg(long)]
        no_cnn: bool,
        /// Weight hazard and slow labels up by the square root of the class ratio.
        #[arg(long)]
        balance: bool,
    },
    /// Score a model against the simulator's truth on worlds it was not trained in.
    Eval {
        /// Worlds (repeatable).
        #[arg(long, required = true)]
        world: Vec<PathBuf>,
        /// The model file.
        #[arg(long, default_value = DEFAULT_MODEL)]
        model: PathBuf,
        /// Random goals per world.
        #[arg(long, default_value_t = 10)]
        goals: usize,
        /// Seed.
        #[arg(long, default_value_t = 101)]
        seed: u64,
        /// Camera frames per simulated second.
        #[arg(long, default_value_t = 1.0)]
        camera_hz: f64,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// The encoder, unless the features need none.
pub(crate) fn load_encoder(needed: bool) -> Result<Option<EfficientNetLite0>> {
    if !needed {
        return Ok(None);
    }
    let path = ferrobase::vision::default_weights();
    let net = EfficientNetLite0::load(&path)
        .with_context(|| format!("loading {} (run scripts/setup.sh to fetch it)", path.display()))?;
    Ok(Some(net))
}

/// Loads a traversability model and the encoder it needs.
pub(crate) fn load_model(path: &Path) -> Result<(TraversabilityModel, Option<EfficientNetLite0>)> {
    let net = load_encoder(TraversabilityModel::needs_encoder(path)?)?;
    let model = TraversabilityModel::load(path, net.as_ref())?;
    Ok((model, net))
}

pub(crate) fn run(cmd: LearnCommand) -> Result<()> {
    match cmd {
        LearnCommand::Collect { world, goals, seed, camera_hz, timeout, privileged, no_cnn, out, other_labels } => {
            let net = load_encoder(!no_cnn)?;
            let cfg = CollectConfig {
                worlds: world,
                goals,
                seed,
                camera_hz,
                timeout,
                labels: if privileged { Labels::Privileged } else { Labels::SelfSupervised },
                features: FeatureConfig { cnn: !no_cnn, ..FeatureConfig::default() },
                also_other_labels: other_labels.is_some(),
                ..CollectConfig::default()
            };
            let t0 = std::time::Instant::now();
            let (data, other, report) = collect(&cfg, net.as_ref(), &mut |line| eprintln!("{line}"))?;
            data.save(&out)?;
            if let (Some(o), Some(path)) = (other, &other_labels) {
                o.save(path)?;
                eprintln!("{} samples under the other labels → {}", o.samples.len(), path.display());
            }
            for r in &report {
                println!("{}", serde_json::to_string(r)?);
            }
            eprintln!(
                "{} samples from {} frames in {:.0} s → {}",
                data.samples.len(),
                data.provenance.frames,
                t0.elapsed().as_secs_f64(),
                out.display()
            );
            Ok(())
        }
        LearnCommand::Train { data, out, members, hidden, epochs, seed, no_cnn, balance } => {
            let mut all = Dataset::default();
            for d in &data {
                let part = Dataset::load(d)?;
                if all.features == 0 {
                    all.features = part.features;
                    all.provenance = part.provenance.clone();
                } else {
                    all.provenance.worlds.extend(part.provenance.worlds.clone());
                    all.provenance.frames += part.provenance.frames;
                }
                all.samples.extend(part.samples);
            }
            let net = load_encoder(!no_cnn)?;
            let features = FeatureConfig { cnn: !no_cnn, ..FeatureConfig::default() };
            let cfg = TrainConfig { members, hidden, epochs, seed, balance, ..TrainConfig::default() };
            let model = train(&all, &encoder_id(net.as_ref()), &features, &cfg)?;
            model.save(&out).with_context(|| format!("writing {}", out.display()))?;
            let p = &model.provenance;
            println!(
                "trained on {} samples ({} hazard, {} slow) in {:.1} s → {}",
                p.samples,
                p.hazard_samples,
                p.slow_samples,
                p.train_seconds,
                out.display()
            );
            Ok(())
        }
        LearnCommand::Eval { world, model, goals, seed, camera_hz, json } => {
            let (m, net) = load_model(&model)?;
            let cfg = EvalConfig {
                worlds: world,
                goals,
                seed,
                camera_hz,
                timeout: 90.0,
                layer: LearnedLayerConfig::default(),
            };
            let reports = evaluate(&cfg, &m, net.as_ref(), &mut |line| eprintln!("{line}"))?;
            let human = reports
                .iter()
                .map(|r| {
                    format!(
                        "{}: {} frames, AUROC {} (depth-only rule {}), IoU {}, free floor marked lethal {:.2} % of {}, {:.0} ms/frame",
                        r.world,
                        r.frames,
                        r.auroc.map_or("-".into(), |a| format!("{a:.3}")),
                        r.auroc_depth_rule.map_or("-".into(), |a| format!("{a:.3}")),
                        r.iou.map_or("-".into(), |a| format!("{a:.3}")),
                        100.0 * r.free_marked_lethal,
                        r.free_seen,
                        r.ms_per_frame
                    )
                })
                .collect::<Vec<_>>()
                .join("\n");
            super::emit(json, serde_json::to_value(&reports)?, human);
            Ok(())
        }
    }
}
