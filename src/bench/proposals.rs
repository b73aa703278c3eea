//! `bench mack`, the RGB-D part: frames the simulator renders of every object of a world from
//! 1.0–3.5 m (each object centred or off-centre), and per proposer the proposals per frame, the
//! recall of the true object box (IoU ≥ 0.5 with some proposal) and the time per frame — proposing,
//! and embedding every proposal (each box cropped at the network's input size for the crop
//! encoder; one backbone pass per frame and RoI pooling for the sliding windows baseline).

use crate::geometry::{normalize_angle, Pose2};
use crate::mack::{iou, CnnEncoder, CropEncoder, MackError, RegionEncoder, RegionProposer, SlidingWindows};
use crate::perception::{propose_objects, ProposalConfig, RgbdCapture};
use crate::sim::{object_box, SimError, Simulator, World};
use std::time::Instant;

/// One proposer's figures.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ProposerRow {
    /// Proposer.
    pub proposer: String,
    /// Mean proposals per frame.
    pub per_frame: f64,
    /// Objects in view whose true box some proposal covers at IoU ≥ 0.5, over objects in view.
    pub recall: f64,
    /// Median time to propose, ms per frame.
    pub propose_ms: f64,
    /// Median time to propose and embed every proposal, ms per frame (`None`: not embedded).
    pub embed_ms: Option<f64>,
}

/// The RGB-D part of `bench mack`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RgbdBenchReport {
    /// Frames rendered.
    pub frames: usize,
    /// Objects in view over all frames (with a true box inside the image).
    pub objects_in_view: usize,
    /// Per proposer.
    pub rows: Vec<ProposerRow>,
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RgbdBenchError {
    /// The simulator.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Proposals or embeddings.
    #[error(transparent)]
    Mack(#[from] MackError),
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Frames of every object of `world`: distances 1.0, 2.0 and 3.5 m from the side facing its
/// nearest free space (`-y`), the object centred or 15° off; frames whose pose is not free are
/// skipped by the simulator's collision check.
fn frames(world: World) -> Result<(Simulator, Vec<RgbdCapture>), RgbdBenchError> {
    let mut sim = Simulator::new(world, 3)?;
    let mut out = Vec::new();
    let objects = sim.world.objects.clone();
    for o in &objects {
        for (i, d) in [1.0, 2.0, 3.5].into_iter().enumerate() {
            for side in [-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2] {
                let (x, y) = (o.position[0] + d * side.cos(), o.position[1] + d * side.sin());
                let face = (o.position[1] - y).atan2(o.position[0] - x);
                let turn = [0.0f64, 15.0, -15.0][i].to_radians();
                let pose = Pose2::new(x, y, normalize_angle(face + turn));
                if sim.truth.solid_at(x, y) {
                    continue;
                }
                sim.teleport(pose);
                out.push(sim.capture_rgbd()?);
            }
        }
    }
    Ok((sim, out))
}

/// Runs the benchmark on `world`.
pub fn bench_rgbd_proposals(
    world: World,
    roi: &CnnEncoder,
    crop: &CropEncoder,
    cfg: &ProposalConfig,
) -> Result<RgbdBenchReport, RgbdBenchError> {
    let (mut sim, caps) = frames(world)?;
    let scene = sim.scene()?;
    let truths: Vec<Vec<[f32; 4]>> = caps
        .iter()
        .map(|f| {
            let (w, h) = (f.color.width() as f64, f.color.height() as f64);
            (0..sim.world.objects.len())
                .filter_map(|i| object_box(&sim.world, i, &scene.1[i], f))
                .filter(|b| b[0] >= 0.0 && b[1] >= 0.0 && b[2] <= w && b[3] <= h && b[2] > b[0] && b[3] > b[1])
                .map(|b| b.map(|v| v as f32))
                .collect()
        })
        .collect();
    let in_view: usize = truths.iter().map(Vec::len).sum();
    let windows = SlidingWindows::default();
    let coarse = SlidingWindows::coarse();
    let mut rows = Vec::new();
    // (name, proposals of a frame, embedded by the crop encoder?)
    type Propose<'a> = Box<dyn Fn(&RgbdCapture) -> Result<Vec<[f32; 4]>, MackError> + 'a>;
    let rgbd = |f: &RgbdCapture| -> Result<Vec<[f32; 4]>, MackError> {
        Ok(propose_objects(f, cfg)?.objects.iter().map(|o| o.bbox).collect())
    };
    let proposers: Vec<(&str, Propose<'_>, Option<bool>)> = vec![
        ("sliding windows (RoI)", Box::new(|f| Ok(windows.propose(f.color.width(), f.color.height()))), Some(false)),
        ("coarse windows", Box::new(|f| Ok(coarse.propose(f.color.width(), f.color.height()))), None),
        ("rgb-d", Box::new(rgbd), None),
        (
            "rgb-d + coarse (crop)",
            Box::new(|f| {
                let mut b = rgbd(f)?;
                b.extend(coarse.propose(f.color.width(), f.color.height()));
                Ok(b)
            }),
            Some(true),
        ),
    ];
    for (name, propose, embed) in proposers {
        let (mut n, mut hit, mut t_prop, mut t_embed) = (0usize, 0usize, Vec::new(), Vec::new());
        for (f, truth) in caps.iter().zip(&truths) {
            let t = Instant::now();
            let boxes = propose(f)?;
            t_prop.push(t.elapsed().as_secs_f64() * 1e3);
            n += boxes.len();
            hit += truth.iter().filter(|tb| boxes.iter().any(|b| iou(*b, **tb) >= 0.5)).count();
            if let Some(cropped) = embed {
                let t = Instant::now();
                let boxes = propose(f)?;
                if cropped {
                    crop.embed(&f.color, &boxes)?;
                } else {
                    roi.embed(&f.color, &boxes)?;
                }
                t_embed.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        rows.push(ProposerRow {
            proposer: name.into(),
            per_frame: n as f64 / caps.len().max(1) as f64,
            recall: hit as f64 / in_view.max(1) as f64,
            propose_ms: median(t_prop),
            embed_ms: embed.map(|_| median(t_embed)),
        });
    }
    Ok(RgbdBenchReport { frames: caps.len(), objects_in_view: in_view, rows })
}

impl RgbdBenchReport {
    /// The human-readable report.
    pub fn table(&self) -> String {
        let mut s = format!(
            "RGB-D frames: {} ({} objects in view)\nproposer                proposals/frame  recall@IoU0.5  propose ms  propose+embed ms\n",
            self.frames, self.objects_in_view
        );
        for r in &self.rows {
            s.push_str(&format!(
                "{:<23} {:>15.1}  {:>12.1}%  {:>10.1}  {:>16}\n",
                r.proposer,
                r.per_frame,
                100.0 * r.recall,
                r.propose_ms,
                r.embed_ms.map(|m| format!("{m:.0}")).unwrap_or_else(|| "-".into())
            ));
        }
        s
    }
}
