//! MACK cross-modal retrieval (Yuan et al. §3.1, §3.3, §5.3): region features of a camera image,
//! matched against a word's prototype by cosine similarity (eq. 2), `S_max` over the regions
//! (eq. 3), `S_M = [S_max ≥ δ]` (eq. 4), and crop-then-match for small objects.
//!
//! Region features are bottom-up-attention style: one backbone pass per image, then average
//! pooling of the last feature map over each region box → an L2-normalised D-vector. The pooling
//! is exact area averaging of the (piecewise-constant) feature map over the box, done with a
//! summed-area table that is bilinear inside each cell, so any box costs 16·D operations.

use super::knowledge::{Entry, Knowledge};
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
    /// The backbone's class distribution (softmax of its classifier) for a region vector, if the
    /// encoder has a classifier head; [`Matcher::zoom`] uses it to tell look-alikes apart.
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

/// Region proposals for an image.
pub trait RegionProposer {
    /// Candidate boxes for a `w × h` image.
    fn propose(&self, w: u32, h: u32) -> Vec<BoxPx>;
}

/// Multi-scale sliding windows: square and 1:2 / 2:1 windows whose side is a fraction of the
/// image's shorter side, at half-window steps.
#[derive(Debug, Clone)]
pub struct SlidingWindows {
    /// Window sides as fractions of the shorter image side.
    pub scales: Vec<f32>,
    /// Aspect ratios (width / height).
    pub aspects: Vec<f32>,
    /// Step as a fraction of the window size.
    pub step: f32,
}

impl Default for SlidingWindows {
    fn default() -> Self {
        Self { scales: vec![0.2, 0.3, 0.42, 0.58, 0.78, 1.0], aspects: vec![0.5, 1.0, 2.0], step: 0.5 }
    }
}

impl RegionProposer for SlidingWindows {
    fn propose(&self, w: u32, h: u32) -> Vec<BoxPx> {
        let (wf, hf) = (w as f32, h as f32);
        let short = wf.min(hf);
        let mut out = vec![[0.0, 0.0, wf, hf]];
        for &s in &self.scales {
            for &a in &self.aspects {
                let bw = (short * s * a.sqrt()).min(wf);
                let bh = (short * s / a.sqrt()).min(hf);
                let positions = |len: f32, b: f32| -> Vec<f32> {
                    let n = ((len - b) / (b * self.step)).floor().max(0.0) as usize;
                    // spread so the last window touches the far edge
                    (0..=n).map(|i| if n == 0 { (len - b) / 2.0 } else { (len - b) * i as f32 / n as f32 }).collect()
                };
                for y in positions(hf, bh) {
                    for x in positions(wf, bw) {
                        out.push([x, y, x + bw, y + bh]);
                    }
                }
            }
        }
        out
    }
}

/// Intersection over union of two boxes.
pub fn iou(a: BoxPx, b: BoxPx) -> f32 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let area = |r: BoxPx| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    let union = area(a) + area(b) - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

/// A scored region.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Scored {
    /// Box in the original image's pixels.
    pub bbox: BoxPx,
    /// Cosine similarity to the prototype.
    pub score: f32,
}

/// The result of matching a word against an image.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MatchResult {
    /// The vocabulary word matched.
    pub word: String,
    /// Best similarity (eq. 3).
    pub s_max: f32,
    /// The word's threshold δ.
    pub delta: f32,
    /// `S_M` (eq. 4).
    pub matched: bool,
    /// The best region.
    pub best: BoxPx,
    /// Regions after non-maximum suppression, best first (at most `max_regions`).
    pub regions: Vec<Scored>,
}

/// Matching settings.
#[derive(Debug, Clone)]
pub struct MatchConfig {
    /// Regions kept per image (the paper: 100).
    pub max_regions: usize,
    /// NMS overlap.
    pub nms_iou: f32,
    /// Crop-then-match for every word (otherwise only for words marked small).
    pub crop_all: bool,
    /// Never crop.
    pub no_crop: bool,
}

impl Default for MatchConfig {
    fn default() -> Self {
        Self { max_regions: 100, nms_iou: 0.5, crop_all: false, no_crop: false }
    }
}

/// Scores every proposal of one encoded image against a prototype, keeps the best `max` after NMS.
/// `key` is the (centred, normalised) prototype, `center` what is subtracted from each region
/// vector first (empty: nothing).
pub fn score_regions(
    feats: &ImageFeatures,
    proposals: &[BoxPx],
    key: &[f32],
    center: &[f32],
    max: usize,
    nms_iou: f32,
) -> Result<Vec<Scored>, MackError> {
    let mut scored = Vec::with_capacity(proposals.len());
    for &b in proposals {
        let mut f = feats.region(b)?;
        if !center.is_empty() {
            f.iter_mut().zip(center).for_each(|(x, c)| *x -= c);
            normalise(&mut f)?;
        }
        scored.push(Scored { bbox: b, score: cosine(&f, key) });
    }
    Ok(nms(scored, max, nms_iou))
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

/// Greedy non-maximum suppression on score.
pub fn nms(mut scored: Vec<Scored>, max: usize, thr: f32) -> Vec<Scored> {
    scored.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut keep: Vec<Scored> = Vec::new();
    for s in scored {
        if keep.len() >= max {
            break;
        }
        if keep.iter().all(|k| iou(k.bbox, s.bbox) < thr) {
            keep.push(s);
        }
    }
    keep
}

/// The six crop-then-match views of a `w × h` image as pixel rectangles `[x0, y0, x1, y1]`: the
/// original, its centre crop (half width and height), then the four quadrants top-left,
/// top-right, bottom-left, bottom-right.
pub fn crop_views(w: u32, h: u32) -> [[u32; 4]; 6] {
    let (hw, hh) = (w / 2, h / 2);
    [
        [0, 0, w, h],
        [w / 4, h / 4, w / 4 + hw, h / 4 + hh],
        [0, 0, hw, hh],
        [hw, 0, w, hh],
        [0, hh, hw, h],
        [hw, hh, w, h],
    ]
}

/// Maps a box found in a crop `[cx0, cy0, cx1, cy1]` back to the original image's pixels.
pub fn uncrop(b: BoxPx, crop: [u32; 4]) -> BoxPx {
    [b[0] + crop[0] as f32, b[1] + crop[1] as f32, b[2] + crop[0] as f32, b[3] + crop[1] as f32]
}

/// Matcher: an encoder, a proposer and knowledge.
pub struct Matcher<'a, E: RegionEncoder, P: RegionProposer> {
    /// Encoder.
    pub encoder: &'a E,
    /// Proposer.
    pub proposer: &'a P,
    /// Knowledge.
    pub knowledge: &'a Knowledge,
    /// Settings.
    pub cfg: MatchConfig,
    /// Per entry: normalise(prototype − center).
    keys: Vec<Vec<f32>>,
}

impl<'a, E: RegionEncoder, P: RegionProposer> Matcher<'a, E, P> {
    /// A matcher; refuses knowledge built with another encoder.
    pub fn new(encoder: &'a E, proposer: &'a P, knowledge: &'a Knowledge, cfg: MatchConfig) -> Result<Self, MackError> {
        let info = encoder.info();
        if knowledge.encoder != info {
            return Err(MackError::EncoderMismatch {
                knowledge: knowledge.encoder.to_string(),
                encoder: info.to_string(),
            });
        }
        let mut keys = Vec::with_capacity(knowledge.entries.len());
        for e in &knowledge.entries {
            let mut k = e.prototype.clone();
            if !knowledge.center.is_empty() {
                k.iter_mut().zip(&knowledge.center).for_each(|(x, c)| *x -= c);
            }
            normalise(&mut k)?;
            keys.push(k);
        }
        Ok(Self { encoder, proposer, knowledge, cfg, keys })
    }

    /// Index of an entry (by name) in this matcher's knowledge and keys.
    fn entry_index(&self, e: &Entry) -> Result<usize, MackError> {
        self.knowledge
            .entries
            .iter()
            .position(|k| k.name == e.name)
            .ok_or_else(|| MackError::Knowledge(format!("'{}' is not in this matcher's knowledge", e.name)))
    }

    /// Whether a word is matched with crop-then-match under these settings.
    pub fn crops_for(&self, e: &Entry) -> bool {
        !self.cfg.no_crop && (self.cfg.crop_all || e.small)
    }

    /// Matches `word` against an image (eq. 2–4), with crop-then-match when configured.
    pub fn match_word(&self, word: &str, img: &RgbImage) -> Result<MatchResult, MackError> {
        let e = self.knowledge.lookup(word)?;
        let views: Vec<[u32; 4]> = if self.crops_for(e) {
            crop_views(img.width(), img.height()).to_vec()
        } else {
            vec![[0, 0, img.width(), img.height()]]
        };
        self.match_views(e, img, &views)
    }

    /// Matches several words against one image, encoding each view once (the full image, and the
    /// six crop views if any of the words is matched with crop-then-match); each word's result is
    /// what [`Matcher::match_word`] gives for it.
    pub fn match_words(&self, words: &[&str], img: &RgbImage) -> Result<Vec<MatchResult>, MackError> {
        if img.width() == 0 || img.height() == 0 {
            return Err(MackError::BadImage { what: "with no pixels".into() });
        }
        let mut idx = Vec::with_capacity(words.len());
        for w in words {
            idx.push(self.entry_index(self.knowledge.lookup(w)?)?);
        }
        let full = [0, 0, img.width(), img.height()];
        let any_crop = idx.iter().any(|&i| self.crops_for(&self.knowledge.entries[i]));
        let views: Vec<[u32; 4]> = if any_crop { crop_views(img.width(), img.height()).to_vec() } else { vec![full] };
        let mut all: Vec<Vec<Scored>> = vec![Vec::new(); idx.len()];
        for &v in &views {
            let crop =
                (v != full).then(|| image::imageops::crop_imm(img, v[0], v[1], v[2] - v[0], v[3] - v[1]).to_image());
            let view = crop.as_ref().unwrap_or(img);
            let feats = self.encoder.encode(view)?;
            let props = self.proposer.propose(view.width(), view.height());
            for (j, &i) in idx.iter().enumerate() {
                if v != full && !self.crops_for(&self.knowledge.entries[i]) {
                    continue;
                }
                let scored = score_regions(
                    &feats,
                    &props,
                    &self.keys[i],
                    &self.knowledge.center,
                    self.cfg.max_regions,
                    self.cfg.nms_iou,
                )?;
                all[j].extend(scored.into_iter().map(|s| Scored { bbox: uncrop(s.bbox, v), score: s.score }));
            }
        }
        let mut out = Vec::with_capacity(idx.len());
        for (scored, &i) in all.into_iter().zip(&idx) {
            let e = &self.knowledge.entries[i];
            let regions = nms(scored, self.cfg.max_regions, self.cfg.nms_iou);
            let best =
                regions.first().copied().ok_or_else(|| MackError::BadImage { what: "gave no regions".into() })?;
            out.push(MatchResult {
                word: e.name.clone(),
                s_max: best.score,
                delta: e.delta,
                matched: best.score >= e.delta,
                best: best.bbox,
                regions,
            });
        }
        Ok(out)
    }

    /// Matches an entry over the given views, keeping the best regions of all.
    pub fn match_views(&self, e: &Entry, img: &RgbImage, views: &[[u32; 4]]) -> Result<MatchResult, MackError> {
        if img.width() == 0 || img.height() == 0 {
            return Err(MackError::BadImage { what: "with no pixels".into() });
        }
        let mut all = Vec::new();
        for &v in views {
            let crop = if v == [0, 0, img.width(), img.height()] {
                None
            } else {
                Some(image::imageops::crop_imm(img, v[0], v[1], v[2] - v[0], v[3] - v[1]).to_image())
            };
            let view = crop.as_ref().unwrap_or(img);
            let feats = self.encoder.encode(view)?;
            let props = self.proposer.propose(view.width(), view.height());
            let key = self.keys[self.entry_index(e)?].as_slice();
            let scored =
                score_regions(&feats, &props, key, &self.knowledge.center, self.cfg.max_regions, self.cfg.nms_iou)?;
            all.extend(scored.into_iter().map(|s| Scored { bbox: uncrop(s.bbox, v), score: s.score }));
        }
        let regions = nms(all, self.cfg.max_regions, self.cfg.nms_iou);
        let best = regions.first().copied().ok_or_else(|| MackError::BadImage { what: "gave no regions".into() })?;
        Ok(MatchResult {
            word: e.name.clone(),
            s_max: best.score,
            delta: e.delta,
            matched: best.score >= e.delta,
            best: best.bbox,
            regions,
        })
    }

    /// A closer look at one box: a square view about three times the box's size centred on it is
    /// encoded on its own (a small object then spans several feature cells, where in the whole
    /// frame it may cover less than one) and the box is scored there against the word and every
    /// other vocabulary word. An extension of crop-then-match (§3.3) to one candidate, for telling
    /// look-alikes apart (`rival`: the word that fits the box best after the target).
    pub fn zoom(&self, word: &str, img: &RgbImage, bbox: BoxPx) -> Result<Zoom, MackError> {
        let e = self.knowledge.lookup(word)?;
        let ti = self.entry_index(e)?;
        let view = zoom_view(img.width(), img.height(), bbox)
            .ok_or_else(|| MackError::BadImage { what: format!("has no view around the box {bbox:?}") })?;
        let crop = image::imageops::crop_imm(img, view[0], view[1], view[2] - view[0], view[3] - view[1]).to_image();
        let feats = self.encoder.encode(&crop)?;
        let (ox, oy) = (view[0] as f32, view[1] as f32);
        let local = [
            (bbox[0] - ox).max(0.0),
            (bbox[1] - oy).max(0.0),
            (bbox[2] - ox).min(crop.width() as f32),
            (bbox[3] - oy).min(crop.height() as f32),
        ];
        let best = Scored { bbox: local, score: 0.0 };
        let mut f = feats.region(best.bbox)?;
        if !self.knowledge.center.is_empty() {
            f.iter_mut().zip(&self.knowledge.center).for_each(|(x, c)| *x -= c);
        }
        normalise(&mut f)?;
        let score = cosine(&f, &self.keys[ti]);
        // Look-alikes share most of the embedding; the classifier's distribution separates them
        // where the encoder has one (prototypes are unit vectors: they are scaled to the region's
        // feature norm first), the embedding's cosine otherwise.
        let raw = feats.region_mean(best.bbox)?;
        let norm = raw.iter().map(|x| x * x).sum::<f32>().sqrt();
        let classes: Option<(Vec<f32>, Vec<Vec<f32>>)> = self.encoder.class_distribution(&raw).and_then(|p| {
            let qs: Option<Vec<Vec<f32>>> = self
                .knowledge
                .entries
                .iter()
                .map(|e| {
                    let pn = e.prototype.iter().map(|x| x * x).sum::<f32>().sqrt().max(f32::MIN_POSITIVE);
                    self.encoder.class_distribution(&e.prototype.iter().map(|v| v * norm / pn).collect::<Vec<f32>>())
                })
                .collect();
            qs.map(|qs| (p, qs))
        });
        let fit = |i: usize| -> f32 {
            match &classes {
                Some((p, qs)) => bhattacharyya(p, &qs[i]),
                None => cosine(&f, &self.keys[i]),
            }
        };
        let own = fit(ti);
        let rank = 1 + (0..self.knowledge.entries.len()).filter(|&i| i != ti && fit(i) > own).count();
        let mut rival: Option<(String, f32)> = None;
        for (i, entry) in self.knowledge.entries.iter().enumerate() {
            if i == ti {
                continue;
            }
            let s = fit(i);
            if rival.as_ref().map_or(true, |r| s > r.1) {
                rival = Some((entry.name.clone(), s));
            }
        }
        Ok(Zoom { word: e.name.clone(), bbox, score, delta: e.delta, fit: own, rank, rival })
    }
}

/// What a closer look at one box ([`Matcher::zoom`]) found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Zoom {
    /// The word looked for.
    pub word: String,
    /// The box looked at, original image pixels.
    pub bbox: BoxPx,
    /// The word's similarity on it, in the closer view.
    pub score: f32,
    /// The word's threshold δ.
    pub delta: f32,
    /// How well the refined region fits the word: the Bhattacharyya coefficient of the encoder's
    /// class distributions of region and prototype, or (no classifier) the cosine.
    pub fit: f32,
    /// The word's place among all vocabulary words by fit (1: it fits best).
    pub rank: usize,
    /// The best other vocabulary word on the same region, and its fit.
    pub rival: Option<(String, f32)>,
}

impl Zoom {
    /// The region may be the word's: no other word fits it more than `1/ratio` times better
    /// (`ratio` 1: the word must fit best; smaller values only reject clear look-alikes).
    pub fn confirmed(&self, ratio: f32) -> bool {
        self.rival.as_ref().map_or(true, |r| self.fit >= ratio * r.1)
    }
}

/// The square view of [`Matcher::zoom`]: three times the box's longer side (at least 96 pixels,
/// at most the image's shorter side), centred on the box and shifted inside the image. `None`
/// for a box that is not finite or has no area.
pub fn zoom_view(w: u32, h: u32, b: BoxPx) -> Option<[u32; 4]> {
    if !b.iter().all(|v| v.is_finite()) || b[2] <= b[0] || b[3] <= b[1] || w == 0 || h == 0 {
        return None;
    }
    let short = w.min(h) as f32;
    let side = (3.0 * (b[2] - b[0]).max(b[3] - b[1])).clamp(96.0f32.min(short), short);
    let (cx, cy) = (0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
    let x0 = (cx - 0.5 * side).clamp(0.0, w as f32 - side).round() as u32;
    let y0 = (cy - 0.5 * side).clamp(0.0, h as f32 - side).round() as u32;
    let s = side.round() as u32;
    Some([x0, y0, (x0 + s).min(w), (y0 + s).min(h)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::ops::FeatureMap;

    #[test]
    fn region_pooling_is_the_exact_area_average() {
        // 2×3 map, 2 channels; image 300×200 px, so a cell is 100 px.
        let map = FeatureMap { h: 2, w: 3, c: 2, data: vec![1., 0., 2., 0., 3., 0., 0., 4., 0., 5., 0., 6.] };
        let f = ImageFeatures::new(&map, 300, 200);
        // Whole image: mean (2, 5) → normalised.
        let r = f.region([0.0, 0.0, 300.0, 200.0]).unwrap();
        let n = (4.0f32 + 25.0).sqrt();
        assert!((r[0] - 2.0 / n).abs() < 1e-5 && (r[1] - 5.0 / n).abs() < 1e-5);
        // Half of cell (0,0) and half of (0,1), top row only: mean (1.5, 0).
        let r = f.region([50.0, 0.0, 150.0, 100.0]).unwrap();
        assert!((r[0] - 1.0).abs() < 1e-5 && r[1].abs() < 1e-5);
        // A box straddling both rows in column 2: (3·0.5, 6·0.5) over the unit area.
        let r = f.region([200.0, 50.0, 300.0, 150.0]).unwrap();
        let n = (9.0f32 + 36.0).sqrt();
        assert!((r[0] - 3.0 / n).abs() < 1e-5 && (r[1] - 6.0 / n).abs() < 1e-5);
        assert!(matches!(f.region([10.0, 10.0, 10.0, 50.0]), Err(MackError::BadBox(_))));
        assert!(matches!(f.region([f32::NAN, 0.0, 10.0, 10.0]), Err(MackError::BadBox(_))));
        assert!(matches!(f.region([400.0, 0.0, 500.0, 10.0]), Err(MackError::BadBox(_))));
    }

    #[test]
    fn crops_map_back_to_the_original_image() {
        let (w, h) = (640, 480);
        let v = crop_views(w, h);
        assert_eq!(v[0], [0, 0, 640, 480]);
        assert_eq!(v[1], [160, 120, 480, 360]);
        assert_eq!(v[2], [0, 0, 320, 240]);
        assert_eq!(v[3], [320, 0, 640, 240]);
        assert_eq!(v[4], [0, 240, 320, 480]);
        assert_eq!(v[5], [320, 240, 640, 480]);
        // A box at the crop's own origin lands at the crop's corner in the original.
        for c in v {
            let b = uncrop([0.0, 0.0, 10.0, 20.0], c);
            assert_eq!(b, [c[0] as f32, c[1] as f32, c[0] as f32 + 10.0, c[1] as f32 + 20.0]);
            // the crop's full extent maps to the crop rectangle
            let full = uncrop([0.0, 0.0, (c[2] - c[0]) as f32, (c[3] - c[1]) as f32], c);
            assert_eq!(full, [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32]);
        }
    }

    #[test]
    fn nms_keeps_the_best_of_overlapping_boxes() {
        let s = |b: BoxPx, score| Scored { bbox: b, score };
        let kept =
            nms(vec![s([0., 0., 10., 10.], 0.5), s([1., 1., 11., 11.], 0.9), s([50., 50., 60., 60.], 0.7)], 10, 0.5);
        assert_eq!(kept.len(), 2);
        assert_eq!(kept[0].score, 0.9);
        assert_eq!(kept[1].score, 0.7);
        assert!((iou([0., 0., 10., 10.], [5., 0., 15., 10.]) - 1.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn sliding_windows_cover_the_image() {
        let p = SlidingWindows::default().propose(640, 480);
        assert!(p.len() > 100);
        assert!(p.iter().all(|b| b[0] >= 0.0 && b[1] >= 0.0 && b[2] <= 640.0 + 1e-3 && b[3] <= 480.0 + 1e-3));
        assert!(p.iter().any(|b| (b[2] - 640.0).abs() < 1e-3 && (b[3] - 480.0).abs() < 1e-3 && b[0] > 0.0));
    }
}
