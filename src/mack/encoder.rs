//! MACK region features (Yuan et al. §3.1): region features are bottom-up-attention style — one
//! backbone pass per image, then average pooling of the last feature map over each region box →
//! an L2-normalised D-vector. The pooling is exact area averaging of the (piecewise-constant)
//! feature map over the box, done with a summed-area table that is bilinear inside each cell, so
//! any box costs 16·D operations.

use crate::vision::efficientnet::{preprocess, EfficientNetLite0, FEATURE_DIM, FEATURE_STRIDE};
use image::RgbImage;
use std::path::Path;

/// A box in pixels, `[x0, y0, x1, y1]`.
pub type BoxPx = [f32; 4];

/// Why matching failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MackError {
    /// The word is not in the knowledge.
    #[error("unknown word '{word}'; closest known words: {}", .close.join(", "))]
    UnknownWord {
        /// The word asked for.
        word: String,
        /// Vocabulary words nearest to it.
        close: Vec<String>,
    },
    /// The image is empty or could not be decoded.
    #[error("bad image {what}")]
    BadImage {
        /// Which image and why.
        what: String,
    },
    /// A region box has no area or lies outside the image.
    #[error("region box {0:?} is empty or outside the image")]
    BadBox(BoxPx),
    /// A feature or prototype is not finite.
    #[error("non-finite {0}")]
    NonFinite(String),
    /// The knowledge was built with another encoder.
    #[error("knowledge was built with encoder {knowledge}, this encoder is {encoder}")]
    EncoderMismatch {
        /// The knowledge file's encoder.
        knowledge: String,
        /// The running encoder.
        encoder: String,
    },
    /// A knowledge file could not be used.
    #[error("{0}")]
    Knowledge(String),
    /// The RGB-D proposer could not read a frame.
    #[error(transparent)]
    Proposals(#[from] crate::perception::ProposalError),
    /// The encoder could not be loaded.
    #[error(transparent)]
    Model(#[from] crate::vision::efficientnet::ModelError),
}

/// The identity of an encoder, stored in knowledge files: features from different encoders (or
/// weights, or input sizes) are not comparable.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct EncoderInfo {
    /// e.g. `efficientnet-lite0/roi-avg`.
    pub name: String,
    /// Version of the feature definition, with the weights' fingerprint and input size.
    pub version: String,
    /// Feature dimension D.
    pub dim: usize,
}

impl std::fmt::Display for EncoderInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} (D = {})", self.name, self.version, self.dim)
    }
}

/// The per-image features regions are pooled from.
pub struct ImageFeatures {
    /// Image size in pixels.
    pub width: u32,
    /// Image height.
    pub height: u32,
    fh: usize,
    fw: usize,
    dim: usize,
    /// Summed-area table `(fh + 1) × (fw + 1) × dim`.
    sat: Vec<f32>,
    /// Feature cells per image pixel, x and y.
    sx: f32,
    sy: f32,
}

impl ImageFeatures {
    /// Builds the table from a feature map covering the whole `width × height` image.
    pub fn new(map: &crate::vision::ops::FeatureMap, width: u32, height: u32) -> Self {
        let (fh, fw, d) = (map.h, map.w, map.c);
        let mut sat = vec![0.0f32; (fh + 1) * (fw + 1) * d];
        for y in 0..fh {
            let mut row = vec![0.0f32; d];
            for x in 0..fw {
                row.iter_mut().zip(map.at(y, x)).for_each(|(r, v)| *r += v);
                let (above, cur) = sat.split_at_mut(((y + 1) * (fw + 1) + x + 1) * d);
                let above = &above[(y * (fw + 1) + x + 1) * d..][..d];
                cur[..d].iter_mut().zip(above).zip(&row).for_each(|((c, a), r)| *c = a + r);
            }
        }
        Self { width, height, fh, fw, dim: d, sat, sx: fw as f32 / width as f32, sy: fh as f32 / height as f32 }
    }

    /// Adds `w ·` (the bilinear SAT value at feature coordinates `(x, y)`) to `acc`.
    fn add_corner(&self, acc: &mut [f32], x: f32, y: f32, w: f32) {
        let x = x.clamp(0.0, self.fw as f32);
        let y = y.clamp(0.0, self.fh as f32);
        let (x0, y0) =
            ((x.floor() as usize).min(self.fw.saturating_sub(1)), (y.floor() as usize).min(self.fh.saturating_sub(1)));
        let (ax, ay) = (x - x0 as f32, y - y0 as f32);
        let d = self.dim;
        let stride = self.fw + 1;
        for (dy, wy) in [(0, 1.0 - ay), (1, ay)] {
            for (dx, wx) in [(0, 1.0 - ax), (1, ax)] {
                let k = w * wy * wx;
                if k == 0.0 {
                    continue;
                }
                let s = &self.sat[((y0 + dy) * stride + x0 + dx) * d..][..d];
                acc.iter_mut().zip(s).for_each(|(a, v)| *a += k * v);
            }
        }
    }

    /// The feature summed over a pixel box (bilinear at its edges) and the box's area in feature
    /// cells; an error for a box that is not finite, empty or off the image.
    fn region_sum(&self, b: BoxPx) -> Result<(Vec<f32>, f32), MackError> {
        let [x0, y0, x1, y1] = b;
        if !b.iter().all(|v| v.is_finite())
            || x1 <= x0
            || y1 <= y0
            || x1 <= 0.0
            || y1 <= 0.0
            || x0 >= self.width as f32
            || y0 >= self.height as f32
        {
            return Err(MackError::BadBox(b));
        }
        let (fx0, fx1) = (x0.max(0.0) * self.sx, x1.min(self.width as f32) * self.sx);
        let (fy0, fy1) = (y0.max(0.0) * self.sy, y1.min(self.height as f32) * self.sy);
        let mut acc = vec![0.0f32; self.dim];
        self.add_corner(&mut acc, fx1, fy1, 1.0);
        self.add_corner(&mut acc, fx0, fy1, -1.0);
        self.add_corner(&mut acc, fx1, fy0, -1.0);
        self.add_corner(&mut acc, fx0, fy0, 1.0);
        Ok((acc, (fx1 - fx0) * (fy1 - fy0)))
    }

    /// The L2-normalised average feature over a pixel box.
    pub fn region(&self, b: BoxPx) -> Result<Vec<f32>, MackError> {
        let (mut acc, _) = self.region_sum(b)?;
        normalise(&mut acc)?;
        Ok(acc)
    }

    /// The plain (not normalised) average feature over a pixel box.
    pub fn region_mean(&self, b: BoxPx) -> Result<Vec<f32>, MackError> {
        let (mut acc, area) = self.region_sum(b)?;
        let area = area.max(f32::MIN_POSITIVE);
        acc.iter_mut().for_each(|v| *v /= area);
        Ok(acc)
    }
}

/// L2-normalises in place; an all-zero vector stays zero (it matches nothing).
pub fn normalise(v: &mut [f32]) -> Result<(), MackError> {
    let n: f32 = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if !n.is_finite() {
        return Err(MackError::NonFinite("region feature".into()));
    }
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
    Ok(())
}

/// Cosine similarity of two L2-normalised vectors (eq. 2).
#[inline]
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// An image → region features encoder.
pub trait RegionEncoder {
    /// Identity stored in knowledge files.
    fn info(&self) -> EncoderInfo;
    /// One backbone pass over the image.
    fn encode(&self, img: &RgbImage) -> Result<ImageFeatures, MackError>;
    /// Unit-norm embeddings of boxes of one image, in order. By default one [`RegionEncoder::encode`]
    /// pass and RoI average pooling of each box.
    fn embed(&self, img: &RgbImage, boxes: &[BoxPx]) -> Result<Vec<Vec<f32>>, MackError> {
        let f = self.encode(img)?;
        boxes.iter().map(|&b| f.region(b)).collect()
    }
    /// The plain (not normalised) mean feature of one box, as [`RegionEncoder::embed`] pools it
    /// (the classifier head reads it). By default from one [`RegionEncoder::encode`] pass.
    fn embed_mean(&self, img: &RgbImage, b: BoxPx) -> Result<Vec<f32>, MackError> {
        self.encode(img)?.region_mean(b)
    }
    /// Whether [`RegionEncoder::embed`] cuts each box out at the network's input size (then every
    /// box costs a backbone pass, and crop-then-match's views repeat what each box's crop does).
    fn crops_boxes(&self) -> bool {
        false
    }
    /// The backbone's class distribution (softmax of its classifier) for a region vector, if the
    /// encoder has a classifier head; [`super::Matcher::zoom`] uses it to tell look-alikes apart.
    fn class_distribution(&self, _region: &[f32]) -> Option<Vec<f32>> {
        None
    }
}

/// Softmax of logits.
pub fn softmax(logits: &[f32]) -> Vec<f32> {
    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut p: Vec<f32> = logits.iter().map(|l| (l - m).exp()).collect();
    let s: f32 = p.iter().sum();
    p.iter_mut().for_each(|x| *x /= s);
    p
}

/// Bhattacharyya coefficient of two distributions (1: identical, 0: disjoint).
pub fn bhattacharyya(p: &[f32], q: &[f32]) -> f32 {
    p.iter().zip(q).map(|(a, b)| (a * b).sqrt()).sum()
}

/// The default encoder: EfficientNet-Lite0's last feature map (1280 channels, stride 32) on the
/// image resized so its longer side is `long_side` (both sides multiples of 32).
pub struct CnnEncoder {
    net: EfficientNetLite0,
    long_side: u32,
}

impl CnnEncoder {
    /// Default input long side.
    pub const DEFAULT_LONG_SIDE: u32 = 448;

    /// Loads the weights.
    pub fn load(weights: &Path, long_side: u32) -> Result<Self, MackError> {
        Ok(Self { net: EfficientNetLite0::load(weights)?, long_side: long_side.max(64) })
    }

    /// The network.
    pub fn net(&self) -> &EfficientNetLite0 {
        &self.net
    }

    /// Input size for an image.
    pub fn input_size(&self, w: u32, h: u32) -> (u32, u32) {
        let s = self.long_side as f32 / w.max(h) as f32;
        let r = |v: u32| (((v as f32 * s) / FEATURE_STRIDE as f32).round().max(1.0) as u32) * FEATURE_STRIDE as u32;
        (r(w), r(h))
    }
}

impl RegionEncoder for CnnEncoder {
    fn info(&self) -> EncoderInfo {
        EncoderInfo {
            name: "efficientnet-lite0/roi-avg".into(),
            version: format!("v1 weights {:016x} long-side {}", self.net.fingerprint(), self.long_side),
            dim: FEATURE_DIM,
        }
    }

    fn encode(&self, img: &RgbImage) -> Result<ImageFeatures, MackError> {
        if img.width() < 8 || img.height() < 8 {
            return Err(MackError::BadImage {
                what: format!("of {}×{} pixels (too small)", img.width(), img.height()),
            });
        }
        let (iw, ih) = self.input_size(img.width(), img.height());
        let f = self.net.features_of_input(&preprocess(img, iw, ih));
        if f.data.iter().any(|v| !v.is_finite()) {
            return Err(MackError::NonFinite("backbone output".into()));
        }
        Ok(ImageFeatures::new(&f, img.width(), img.height()))
    }

    fn class_distribution(&self, region: &[f32]) -> Option<Vec<f32>> {
        (region.len() == FEATURE_DIM).then(|| softmax(&self.net.logits_of_pooled(region)))
    }
}

/// Region vectors of many boxes, row-major `boxes.len() × D`.
pub fn region_matrix(feats: &ImageFeatures, boxes: &[BoxPx]) -> Result<Vec<f32>, MackError> {
    let mut out = Vec::with_capacity(boxes.len() * feats.dim);
    for &b in boxes {
        out.extend(feats.region(b)?);
    }
    Ok(out)
}

/// Cosine similarities of every region (rows of `regions`, `n × D`) to every prototype
/// (`protos`, `K × D`): `n × K`, one GEMM.
pub fn similarity_matrix(regions: &[f32], protos: &[f32], dim: usize) -> Vec<f32> {
    let (n, k) = (regions.len() / dim, protos.len() / dim);
    let mut out = vec![0.0; n * k];
    crate::vision::ops::gemm_abt(n, dim, k, regions, protos, &mut out);
    out
}
