//! `bench mack`: the EfficientNet-Lite0 backbone per image at the sizes MACK uses; region
//! pooling and matching of 100 regions × 100 words × D against a direct baseline (per-region
//! loop over the covered cells, one dot product per pair); and a full six-view crop-then-match.

use super::median_ms;
use crate::mack::{
    region_matrix, similarity_matrix, CnnEncoder, ImageFeatures, MackError, MatchConfig, Matcher, RegionEncoder,
    RegionProposer, SlidingWindows,
};
use crate::mack::{Entry, Knowledge, FORMAT};
use crate::vision::efficientnet::{preprocess, FEATURE_DIM};
use crate::vision::ops::FeatureMap;
use rand::{Rng, SeedableRng};

/// Figures of one run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MackBenchReport {
    /// Backbone input size of the full photo (w, h).
    pub input: (u32, u32),
    /// Backbone ms per image at that size.
    pub backbone_ms: f64,
    /// Backbone ms at 224×224 (classification size).
    pub backbone_224_ms: f64,
    /// Summed-area table + pooling of 100 regions + 100×100 similarities, ms.
    pub matching_ms: f64,
    /// The direct baseline for the same work, ms.
    pub matching_baseline_ms: f64,
    /// baseline / ferrobase.
    pub matching_ratio: f64,
    /// Largest |difference| between the two similarity matrices.
    pub matching_max_diff: f32,
    /// One word, six views, all proposals, NMS: ms.
    pub crop_then_match_ms: f64,
    /// crop-then-match / one full-image match (same run).
    pub crop_then_match_vs_single: f64,
    /// Proposals per view.
    pub proposals_per_view: usize,
}

/// Direct pooling: the area-weighted mean of the covered cells, looped per region.
fn direct_region(f: &FeatureMap, w: u32, h: u32, b: [f32; 4]) -> Vec<f32> {
    let (sx, sy) = (f.w as f32 / w as f32, f.h as f32 / h as f32);
    let (x0, x1, y0, y1) = (b[0] * sx, b[2] * sx, b[1] * sy, b[3] * sy);
    let mut acc = vec![0.0f32; f.c];
    for cy in 0..f.h {
        let wy = ((cy + 1) as f32).min(y1) - (cy as f32).max(y0);
        if wy <= 0.0 {
            continue;
        }
        for cx in 0..f.w {
            let wx = ((cx + 1) as f32).min(x1) - (cx as f32).max(x0);
            if wx <= 0.0 {
                continue;
            }
            acc.iter_mut().zip(f.at(cy, cx)).for_each(|(a, v)| *a += wx * wy * v);
        }
    }
    let n = acc.iter().map(|x| x * x).sum::<f32>().sqrt();
    if n > 0.0 {
        acc.iter_mut().for_each(|x| *x /= n);
    }
    acc
}

/// Runs the benchmark on a photo.
pub fn bench_mack(enc: &CnnEncoder, img: &image::RgbImage, reps: usize) -> Result<MackBenchReport, MackError> {
    let (iw, ih) = enc.input_size(img.width(), img.height());
    let x = preprocess(img, iw, ih);
    let mut fmap = None;
    let backbone_ms = median_ms(reps, || fmap = Some(enc.net().features_of_input(&x)));
    let fmap = fmap.expect("ran at least once");
    let x224 = preprocess(img, 224, 224);
    let backbone_224_ms = median_ms(reps, || {
        std::hint::black_box(enc.net().features_of_input(&x224));
    });

    // 100 regions, 100 words.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let (w, h) = (img.width() as f32, img.height() as f32);
    let boxes: Vec<[f32; 4]> = (0..100)
        .map(|_| {
            let (bw, bh) = (rng.gen_range(0.1..0.6) * w, rng.gen_range(0.1..0.6) * h);
            let (x0, y0) = (rng.gen_range(0.0..w - bw), rng.gen_range(0.0..h - bh));
            [x0, y0, x0 + bw, y0 + bh]
        })
        .collect();
    let protos: Vec<f32> = (0..100)
        .flat_map(|_| {
            let mut v: Vec<f32> = (0..FEATURE_DIM).map(|_| rng.gen_range(0.0f32..1.0).powi(4)).collect();
            let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
            v.iter_mut().for_each(|x| *x /= n);
            v
        })
        .collect();
    let mut sims = Vec::new();
    let mut err = None;
    let matching_ms = median_ms(reps * 4, || {
        let feats = ImageFeatures::new(&fmap, img.width(), img.height());
        match region_matrix(&feats, &boxes) {
            Ok(r) => sims = similarity_matrix(&r, &protos, FEATURE_DIM),
            Err(e) => err = Some(e),
        }
    });
    if let Some(e) = err {
        return Err(e);
    }
    let mut base = vec![0.0f32; 100 * 100];
    let matching_baseline_ms = median_ms(reps * 4, || {
        for (i, &b) in boxes.iter().enumerate() {
            let r = direct_region(&fmap, img.width(), img.height(), b);
            for k in 0..100 {
                base[i * 100 + k] =
                    r.iter().zip(&protos[k * FEATURE_DIM..(k + 1) * FEATURE_DIM]).map(|(a, b)| a * b).sum();
            }
        }
    });
    let matching_max_diff = sims.iter().zip(&base).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);

    // Crop-then-match of one word with a real prototype (the mean of a few regions).
    let feats = enc.encode(img)?;
    let three = region_matrix(&feats, &boxes[..3])?;
    let mut p: Vec<f32> =
        (0..FEATURE_DIM).map(|d| (three[d] + three[FEATURE_DIM + d] + three[2 * FEATURE_DIM + d]) / 3.0).collect();
    crate::mack::normalise(&mut p)?;
    let k = Knowledge {
        format: FORMAT.into(),
        encoder: enc.info(),
        margin: 0.1,
        center: vec![],
        source: "bench".into(),
        entries: vec![Entry {
            name: "target".into(),
            label: "/m/bench".into(),
            synonyms: vec![],
            small: true,
            regions: 3,
            images: 1,
            a_s_max: 0.0,
            delta: 0.5,
            calibration_images: 0,
            prototype: p,
        }],
    };
    let proposer = SlidingWindows::default();
    let m = Matcher::new(enc, &proposer, &k, MatchConfig::default())?;
    let mut res = Ok(());
    let crop_then_match_ms = median_ms(reps.clamp(1, 5), || {
        if let Err(e) = m.match_word("target", img) {
            res = Err(e);
        }
    });
    res?;
    let single = median_ms(reps.clamp(1, 5), || {
        let _ = m.match_views(&k.entries[0], img, &[[0, 0, img.width(), img.height()]]);
    });
    Ok(MackBenchReport {
        input: (iw, ih),
        backbone_ms,
        backbone_224_ms,
        matching_ms,
        matching_baseline_ms,
        matching_ratio: matching_baseline_ms / matching_ms,
        matching_max_diff,
        crop_then_match_ms,
        crop_then_match_vs_single: crop_then_match_ms / single,
        proposals_per_view: proposer.propose(img.width(), img.height()).len(),
    })
}

impl MackBenchReport {
    /// The human-readable report.
    pub fn table(&self) -> String {
        let r = self;
        format!(
            "backbone (EfficientNet-Lite0, {}x{} input): {:.1} ms/image; at 224x224: {:.1} ms\n\
             pooling + matching, 100 regions x 100 words x 1280: {:.3} ms vs direct baseline {:.3} ms ({:.1}x; max |diff| {:.1e})\n\
             crop-then-match (6 views, {} proposals each, NMS): {:.0} ms = {:.2}x one full-image match",
            r.input.0,
            r.input.1,
            r.backbone_ms,
            r.backbone_224_ms,
            r.matching_ms,
            r.matching_baseline_ms,
            r.matching_ratio,
            r.matching_max_diff,
            r.proposals_per_view,
            r.crop_then_match_ms,
            r.crop_then_match_vs_single
        )
    }
}
