//! MACK matching (Yuan et al. §3.3, §5.3): a region's features against a word's prototype by
//! cosine similarity (eq. 2), `S_max` over the regions (eq. 3), `S_M = [S_max ≥ δ]` (eq. 4), and
//! crop-then-match for small objects.

use super::encoder::{bhattacharyya, cosine, normalise, BoxPx, MackError, RegionEncoder};
use super::knowledge::{Entry, Knowledge};
use super::proposals::{crop_views, nms, uncrop, zoom_view, RegionProposer, Scored};
use image::RgbImage;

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

/// Scores region vectors (one per proposal, from [`RegionEncoder::embed`]) against a prototype,
/// keeps the best `max` after NMS. `key` is the (centred, normalised) prototype, `center` what is
/// subtracted from each region vector first (empty: nothing).
pub fn score_vectors(
    vectors: &[Vec<f32>],
    proposals: &[BoxPx],
    key: &[f32],
    center: &[f32],
    max: usize,
    nms_iou: f32,
) -> Result<Vec<Scored>, MackError> {
    let mut scored = Vec::with_capacity(proposals.len());
    for (v, &b) in vectors.iter().zip(proposals) {
        let score = if center.is_empty() {
            cosine(v, key)
        } else {
            let mut f: Vec<f32> = v.iter().zip(center).map(|(x, c)| x - c).collect();
            normalise(&mut f)?;
            cosine(&f, key)
        };
        scored.push(Scored { bbox: b, score });
    }
    Ok(nms(scored, max, nms_iou))
}

/// The boxes of a view: the proposer's, and in the full view (`extra_in_view`) the extra ones
/// (another proposer's, e.g. RGB-D), deduplicated.
fn view_boxes<P: RegionProposer>(proposer: &P, w: u32, h: u32, extra: &[BoxPx]) -> Vec<BoxPx> {
    let mut props = proposer.propose(w, h);
    for &b in extra {
        if !props.contains(&b) {
            props.push(b);
        }
    }
    props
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

    /// Whether a word is matched with crop-then-match under these settings: words marked small,
    /// or every word with `crop_all`; never with `no_crop`. An encoder that crops every box to its
    /// input size ([`RegionEncoder::crops_boxes`]) already looks at each proposal at the network's
    /// scale, so it crops only with `crop_all`.
    pub fn crops_for(&self, e: &Entry) -> bool {
        !self.cfg.no_crop && (self.cfg.crop_all || (e.small && !self.encoder.crops_boxes()))
    }

    /// Matches `word` against an image (eq. 2–4), with crop-then-match when configured.
    pub fn match_word(&self, word: &str, img: &RgbImage) -> Result<MatchResult, MackError> {
        self.match_word_with(word, img, &[])
    }

    /// [`Matcher::match_word`] with extra proposals (boxes of the full image, e.g. from RGB-D)
    /// scored beside the proposer's; NMS runs over all of them together.
    pub fn match_word_with(&self, word: &str, img: &RgbImage, extra: &[BoxPx]) -> Result<MatchResult, MackError> {
        let e = self.knowledge.lookup(word)?;
        let views: Vec<[u32; 4]> = if self.crops_for(e) {
            crop_views(img.width(), img.height()).to_vec()
        } else {
            vec![[0, 0, img.width(), img.height()]]
        };
        self.match_views_with(e, img, &views, extra)
    }

    /// Matches several words against one image, encoding each view once (the full image, and the
    /// six crop views if any of the words is matched with crop-then-match); each word's result is
    /// what [`Matcher::match_word`] gives for it.
    pub fn match_words(&self, words: &[&str], img: &RgbImage) -> Result<Vec<MatchResult>, MackError> {
        self.match_words_with(words, img, &[])
    }

    /// [`Matcher::match_words`] with extra proposals of the full image ([`Matcher::match_word_with`]).
    pub fn match_words_with(
        &self,
        words: &[&str],
        img: &RgbImage,
        extra: &[BoxPx],
    ) -> Result<Vec<MatchResult>, MackError> {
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
            let props = view_boxes(self.proposer, view.width(), view.height(), if v == full { extra } else { &[] });
            let vectors = self.encoder.embed(view, &props)?;
            for (j, &i) in idx.iter().enumerate() {
                if v != full && !self.crops_for(&self.knowledge.entries[i]) {
                    continue;
                }
                let scored = score_vectors(
                    &vectors,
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
        self.match_views_with(e, img, views, &[])
    }

    /// [`Matcher::match_views`] with extra proposals of the full image.
    fn match_views_with(
        &self,
        e: &Entry,
        img: &RgbImage,
        views: &[[u32; 4]],
        extra: &[BoxPx],
    ) -> Result<MatchResult, MackError> {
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
            let is_full = crop.is_none();
            let props = view_boxes(self.proposer, view.width(), view.height(), if is_full { extra } else { &[] });
            let vectors = self.encoder.embed(view, &props)?;
            let key = self.keys[self.entry_index(e)?].as_slice();
            let scored =
                score_vectors(&vectors, &props, key, &self.knowledge.center, self.cfg.max_regions, self.cfg.nms_iou)?;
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
        let (ox, oy) = (view[0] as f32, view[1] as f32);
        let local = [
            (bbox[0] - ox).max(0.0),
            (bbox[1] - oy).max(0.0),
            (bbox[2] - ox).min(crop.width() as f32),
            (bbox[3] - oy).min(crop.height() as f32),
        ];
        // The region's plain mean feature, in the knowledge's space: an encoder that crops boxes
        // embeds the box its own way; otherwise the zoomed view is encoded alone.
        let raw = if self.encoder.crops_boxes() {
            self.encoder.embed_mean(img, bbox)?
        } else {
            self.encoder.encode(&crop)?.region_mean(local)?
        };
        let mut f = raw.clone();
        normalise(&mut f)?;
        if !self.knowledge.center.is_empty() {
            f.iter_mut().zip(&self.knowledge.center).for_each(|(x, c)| *x -= c);
        }
        normalise(&mut f)?;
        let score = cosine(&f, &self.keys[ti]);
        // Look-alikes share most of the embedding; the classifier's distribution separates them
        // where the encoder has one (prototypes are unit vectors: they are scaled to the region's
        // feature norm first), the embedding's cosine otherwise.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mack::{iou, ImageFeatures, SlidingWindows};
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
