//! Retrieval evaluation in the layout of the paper's Tables 3 and 4: per category R@1, R@3, R@5
//! (the target's true box among the top-k scored regions at IoU ≥ 0.5) and A@S_max (mean best
//! similarity), with the category's δ; and the shipped evaluation set with its default knowledge.

use super::build::{build, find_image, open_rgb, to_pixels, BuildConfig, BuildError, BuildStats};
use super::encoder::{MackError, RegionEncoder};
use super::knowledge::{calibrate, Knowledge, Vocabulary};
use super::matcher::{MatchConfig, Matcher};
use super::openimages::{file_records, read_boxes, BoxRow, CsvError};
use super::proposals::{iou, RegionProposer};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One row of the table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EvalRow {
    /// Category word.
    pub word: String,
    /// Evaluation images containing it.
    pub n: usize,
    /// Mean S_max.
    pub a_s_max: f32,
    /// Recall at 1, 3, 5.
    pub r1: f32,
    /// R@3.
    pub r3: f32,
    /// R@5.
    pub r5: f32,
    /// The knowledge's δ.
    pub delta: f32,
    /// Fraction of its images with S_M = 1.
    pub matched: f32,
    /// Recall over all kept regions (R@100): the ceiling the proposals set for R@k.
    pub r_all: f32,
}

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// Labels.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// Matching.
    #[error(transparent)]
    Mack(#[from] MackError),
    /// Building the default knowledge.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// An image named by the labels is missing.
    #[error("image {0} named by the labels is not in {1}")]
    MissingImage(String, String),
    /// The shipped set is not fetched.
    #[error("{0} is missing: run scripts/setup.sh (it fetches the photos and weights)")]
    NotFetched(String),
}

/// Per-word S_max samples and top-k hits over annotated images: for each image and each
/// knowledge entry whose class is labelled in it.
pub struct Samples {
    /// word → S_max per image.
    pub s_max: BTreeMap<String, Vec<f32>>,
    /// word → (hits@1, hits@3, hits@5, matched, n, hits@all).
    pub hits: BTreeMap<String, [usize; 6]>,
}

/// Groups label rows by image, keeping first-seen order.
pub fn group_by_image(rows: &[BoxRow]) -> Vec<(String, Vec<&BoxRow>)> {
    let mut order: Vec<String> = Vec::new();
    let mut by: BTreeMap<String, Vec<&BoxRow>> = BTreeMap::new();
    for r in rows {
        if !by.contains_key(&r.image_id) {
            order.push(r.image_id.clone());
        }
        by.entry(r.image_id.clone()).or_default().push(r);
    }
    order
        .into_iter()
        .map(|id| {
            let v = by.remove(&id).unwrap_or_default();
            (id, v)
        })
        .collect()
}

/// Matches every labelled category of every image.
pub fn sample<E: RegionEncoder, P: RegionProposer>(
    m: &Matcher<'_, E, P>,
    images: &Path,
    labels: &[BoxRow],
) -> Result<Samples, EvalError> {
    let mut s = Samples { s_max: BTreeMap::new(), hits: BTreeMap::new() };
    for (id, rows) in group_by_image(labels) {
        let path =
            find_image(images, &id).ok_or_else(|| EvalError::MissingImage(id.clone(), images.display().to_string()))?;
        let img = open_rgb(&path)?;
        for e in &m.knowledge.entries {
            let truth: Vec<[f32; 4]> = rows
                .iter()
                .filter(|r| r.label == e.label)
                .map(|r| to_pixels(r.bbox, img.width(), img.height()))
                .collect();
            if truth.is_empty() {
                continue;
            }
            let res = m.match_word(&e.name, &img)?;
            let rank = res.regions.iter().position(|r| truth.iter().any(|t| iou(*t, r.bbox) >= 0.5));
            let h = s.hits.entry(e.name.clone()).or_insert([0; 6]);
            h[5] += usize::from(rank.is_some());
            for (slot, k) in [(0, 1), (1, 3), (2, 5)] {
                if rank.is_some_and(|r| r < k) {
                    h[slot] += 1;
                }
            }
            h[3] += usize::from(res.matched);
            h[4] += 1;
            s.s_max.entry(e.name.clone()).or_default().push(res.s_max);
        }
    }
    Ok(s)
}

/// The table rows from samples.
pub fn rows(k: &Knowledge, s: &Samples) -> Vec<EvalRow> {
    let mut out = Vec::new();
    for e in &k.entries {
        let (Some(h), Some(sm)) = (s.hits.get(&e.name), s.s_max.get(&e.name)) else { continue };
        let n = h[4] as f32;
        out.push(EvalRow {
            word: e.name.clone(),
            n: h[4],
            a_s_max: sm.iter().sum::<f32>() / n,
            r1: h[0] as f32 / n,
            r3: h[1] as f32 / n,
            r5: h[2] as f32 / n,
            delta: e.delta,
            matched: h[3] as f32 / n,
            r_all: h[5] as f32 / n,
        });
    }
    out
}

/// The shipped evaluation set: photos fetched into the cache, boxes annotated by hand in
/// `data/mack/`, a train/eval split by photo.
#[derive(Debug, Clone)]
pub struct ShippedSet {
    /// `data/mack` in the repository.
    pub data: PathBuf,
    /// The photo directory.
    pub photos: PathBuf,
}

impl ShippedSet {
    /// The set in this checkout (`data/mack` next to the binary's sources, or `$FERROBASE_DATA`).
    pub fn locate() -> Result<Self, EvalError> {
        let data = std::env::var_os("FERROBASE_DATA")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data"))
            .join("mack");
        let photos = crate::vision::photos_dir();
        if !photos.is_dir() {
            return Err(EvalError::NotFetched(photos.display().to_string()));
        }
        if !data.join("boxes.csv").is_file() {
            return Err(EvalError::NotFetched(data.join("boxes.csv").display().to_string()));
        }
        Ok(Self { data, photos })
    }

    /// Image ids of a split (`train` or `eval`).
    pub fn split(&self, which: &str) -> Result<BTreeSet<String>, EvalError> {
        let mut recs = file_records(&self.data.join("split.csv"))?;
        let mut out = BTreeSet::new();
        let mut header = true;
        while let Some(r) = recs.next() {
            let (line, f) = r?;
            if std::mem::take(&mut header) {
                continue;
            }
            match f.iter().map(|s| s.trim()).collect::<Vec<_>>().as_slice() {
                [id, s] if *s == "train" || *s == "eval" => {
                    if *s == which {
                        out.insert(id.to_string());
                    }
                }
                _ => return Err(recs.error(line, "expected ImageID,train|eval").into()),
            }
        }
        Ok(out)
    }

    /// A fingerprint of the annotation files (boxes, classes, split, synonyms).
    pub fn fingerprint(&self) -> Result<String, EvalError> {
        let mut h: u64 = 0xcbf29ce484222325;
        for f in ["boxes.csv", "class-descriptions.csv", "split.csv", "synonyms.csv"] {
            let p = self.data.join(f);
            let bytes = std::fs::read(&p).map_err(|source| CsvError::Io { path: p.display().to_string(), source })?;
            for b in bytes.iter().chain(f.as_bytes()) {
                h = (h ^ *b as u64).wrapping_mul(0x100000001b3);
            }
        }
        Ok(format!("shipped set {h:016x}"))
    }

    /// Label rows of the eval split.
    pub fn eval_labels(&self) -> Result<Vec<BoxRow>, EvalError> {
        let eval = self.split("eval")?;
        Ok(read_boxes(&self.data.join("boxes.csv"))?.into_iter().filter(|r| eval.contains(&r.image_id)).collect())
    }

    /// Build settings for the default knowledge (train split only).
    pub fn build_config(&self) -> Result<BuildConfig, EvalError> {
        Ok(BuildConfig {
            boxes: self.data.join("boxes.csv"),
            classes: self.data.join("class-descriptions.csv"),
            images: self.photos.clone(),
            categories: Vec::new(),
            only_images: self.split("train")?,
            vocabulary: Vocabulary::load(&self.data.join("synonyms.csv"))?,
            crop_views: true,
            skip_group_of: false,
            center: false,
            progress_every: 0,
        })
    }
}

/// Where the default knowledge lives.
pub fn default_knowledge_path() -> PathBuf {
    crate::vision::vision_dir().join("mack-default.json")
}

/// Builds the default knowledge from the shipped set's train split, calibrated (δ) on its eval
/// split, and saves it; returns it with the build's statistics.
pub fn build_default<E: RegionEncoder, P: RegionProposer>(
    enc: &E,
    proposer: &P,
    out: &Path,
) -> Result<(Knowledge, BuildStats), EvalError> {
    let set = ShippedSet::locate()?;
    let (mut k, stats) = build(enc, &set.build_config()?)?;
    let labels = set.eval_labels()?;
    let s = {
        let m = Matcher::new(enc, proposer, &k, MatchConfig::default())?;
        sample(&m, &set.photos, &labels)?
    };
    calibrate(&mut k, 0.1, &s.s_max);
    k.source = set.fingerprint()?;
    k.save(out)?;
    Ok((k, stats))
}
