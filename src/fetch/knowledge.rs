//! MACK knowledge: paired concepts {tᵢ, vᵢ} — a word with its synonyms (any language) and a
//! prototype vᵢ ∈ R^D, the mean of the region embeddings of that word's annotated boxes (eq. 1) —
//! with each word's calibration (A@S_max on held-out images, δ = A@S_max − margin).
//!
//! On-disk format (JSON, `format: "ferrobase-mack-knowledge/1"`):
//! ```text
//! { "format": "ferrobase-mack-knowledge/1",
//!   "encoder": { "name": "efficientnet-lite0/roi-avg", "version": "v1 weights … long-side 448", "dim": 1280 },
//!   "margin": 0.1,
//!   "entries": [ { "name": "cup", "label": "/m/02p5f1q", "synonyms": ["mug", "杯子"], "small": true,
//!                  "regions": 12, "images": 3, "a_s_max": 0.71, "delta": 0.61,
//!                  "calibration_images": 2, "prototype": [D floats, L2-normalised] }, … ] }
//! ```
//! `delta` is the matching threshold; with no calibration images it is `default_delta`. A file
//! whose encoder differs from the running one is refused.

use super::mack::{
    cosine, normalise, EncoderInfo, ImageFeatures, MackError, RegionEncoder, RegionProposer, SlidingWindows,
};
use super::openimages::{BoxReader, BoxRow, CsvError};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Format tag.
pub const FORMAT: &str = "ferrobase-mack-knowledge/1";
/// δ for a word with no calibration images.
pub const DEFAULT_DELTA: f32 = 0.5;

/// One vocabulary word.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Entry {
    /// The word (lower case).
    pub name: String,
    /// The Open Images class it came from.
    pub label: String,
    /// Other names, any language.
    pub synonyms: Vec<String>,
    /// Small object: crop-then-match by default.
    pub small: bool,
    /// Jᵢ, region vectors averaged.
    pub regions: usize,
    /// Images those regions came from.
    pub images: usize,
    /// Mean S_max on the calibration images (NaN-free; 0 when uncalibrated).
    pub a_s_max: f32,
    /// Threshold δ.
    pub delta: f32,
    /// Calibration images used.
    pub calibration_images: usize,
    /// vᵢ, L2-normalised.
    pub prototype: Vec<f32>,
}

/// The knowledge base.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Knowledge {
    /// Format tag.
    pub format: String,
    /// Encoder the prototypes come from.
    pub encoder: EncoderInfo,
    /// δ = A@S_max − margin.
    pub margin: f32,
    /// The mean region vector of the build images' proposals, subtracted from region vectors and
    /// prototypes before the cosine (removes what every region shares); empty: none.
    #[serde(default)]
    pub center: Vec<f32>,
    /// What it was built from (for the default knowledge: a fingerprint of the shipped set's
    /// annotation files, so edits to them rebuild it); free text otherwise.
    #[serde(default)]
    pub source: String,
    /// Vocabulary.
    pub entries: Vec<Entry>,
}

/// Levenshtein distance in characters (for "closest words" suggestions).
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Lower-cases and trims a word; a trailing plural `s`/`es` is kept (synonyms list plurals).
pub fn normalise_word(w: &str) -> String {
    w.trim().to_lowercase()
}

impl Knowledge {
    /// Reads and validates a knowledge file.
    pub fn load(path: &Path) -> Result<Self, MackError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| MackError::Knowledge(format!("{}: {e}", path.display())))?;
        let k: Knowledge = serde_json::from_str(&text)
            .map_err(|e| MackError::Knowledge(format!("{}: not a knowledge file: {e}", path.display())))?;
        k.validate().map_err(|e| MackError::Knowledge(format!("{}: {e}", path.display())))?;
        Ok(k)
    }

    /// Checks format, dimensions and values.
    pub fn validate(&self) -> Result<(), String> {
        if self.format != FORMAT {
            return Err(format!("format '{}', expected '{FORMAT}'", self.format));
        }
        if !self.center.is_empty() && self.center.len() != self.encoder.dim {
            return Err(format!("center has {} values, the encoder's D is {}", self.center.len(), self.encoder.dim));
        }
        if self.center.iter().any(|v| !v.is_finite()) {
            return Err("center has non-finite values".into());
        }
        for e in &self.entries {
            if e.prototype.len() != self.encoder.dim {
                return Err(format!(
                    "'{}' has a {}-d prototype, the encoder's D is {}",
                    e.name,
                    e.prototype.len(),
                    self.encoder.dim
                ));
            }
            if e.prototype.iter().any(|v| !v.is_finite()) || !e.delta.is_finite() || !e.a_s_max.is_finite() {
                return Err(format!("'{}' has non-finite values", e.name));
            }
        }
        Ok(())
    }

    /// Writes the file (atomically: a temporary file renamed over it).
    pub fn save(&self, path: &Path) -> Result<(), MackError> {
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        let io = |e: std::io::Error| MackError::Knowledge(format!("{}: {e}", path.display()));
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(serde_json::to_string(self).map_err(|e| MackError::Knowledge(e.to_string()))?.as_bytes())
            .map_err(io)?;
        f.sync_all().map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// The entry for a word or one of its synonyms (case-insensitive); unknown → the closest words.
    pub fn lookup(&self, word: &str) -> Result<&Entry, MackError> {
        let w = normalise_word(word);
        if let Some(e) = self.entries.iter().find(|e| e.name == w || e.synonyms.iter().any(|s| normalise_word(s) == w))
        {
            return Ok(e);
        }
        let mut all: Vec<(usize, &str)> = self
            .entries
            .iter()
            .flat_map(|e| std::iter::once(e.name.as_str()).chain(e.synonyms.iter().map(|s| s.as_str())))
            .map(|n| (edit_distance(&w, &normalise_word(n)), n))
            .collect();
        all.sort();
        all.dedup_by(|a, b| a.1 == b.1);
        Err(MackError::UnknownWord {
            word: word.into(),
            close: all.iter().take(5).map(|(_, n)| n.to_string()).collect(),
        })
    }
}

/// Names, synonyms and size class of a category, from a synonyms CSV
/// (`DisplayName,Synonyms,Small`: synonyms separated by `;`, Small 0/1).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Vocabulary {
    /// DisplayName (lower case) → (word, synonyms, small).
    pub words: BTreeMap<String, (String, Vec<String>, bool)>,
}

impl Vocabulary {
    /// Reads a synonyms CSV.
    pub fn load(path: &Path) -> Result<Self, CsvError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io { path: p.clone(), source })?;
        let mut words = BTreeMap::new();
        for (i, l) in text.lines().enumerate().skip(1) {
            if l.trim().is_empty() {
                continue;
            }
            let f = super::openimages::split_record(l.trim_end_matches('\r')).filter(|f| f.len() == 3).ok_or_else(
                || CsvError::Row { path: p.clone(), line: i + 1, what: "expected DisplayName,Synonyms,Small".into() },
            )?;
            let small = match f[2].trim() {
                "1" => true,
                "0" | "" => false,
                other => {
                    return Err(CsvError::Row {
                        path: p.clone(),
                        line: i + 1,
                        what: format!("Small '{other}' is not 0 or 1"),
                    })
                }
            };
            let syn: Vec<String> = f[1].split(';').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
            let display = normalise_word(&f[0]);
            let word = syn.first().cloned().map(|w| normalise_word(&w)).unwrap_or_else(|| display.clone());
            words.insert(display, (word, syn, small));
        }
        Ok(Self { words })
    }
}

/// How to build knowledge.
#[derive(Debug, Clone)]
pub struct BuildConfig {
    /// Open Images box CSV.
    pub boxes: PathBuf,
    /// Class-description CSV.
    pub classes: PathBuf,
    /// Image directory (`ImageID.jpg`, or `.png` / `.jpeg`).
    pub images: PathBuf,
    /// Categories to keep (DisplayNames, case-insensitive); empty = every class with boxes.
    pub categories: Vec<String>,
    /// Only these image ids (empty = all).
    pub only_images: BTreeSet<String>,
    /// Names, synonyms, small flags.
    pub vocabulary: Vocabulary,
    /// Also encode each box from a crop around it (context ×1.5), as crop-then-match sees it.
    pub crop_views: bool,
    /// Skip group-of boxes.
    pub skip_group_of: bool,
    /// Compute the proposals' mean region vector and match centred vectors (measured on the
    /// shipped set: R@1 23 % → 8 %, so off by default).
    pub center: bool,
    /// Progress on stderr every this many images (0: silent).
    pub progress_every: usize,
}

/// Per-category statistics of a build (the paper's Table 2).
#[derive(Debug, Clone, serde::Serialize)]
pub struct BuildStats {
    /// Images read.
    pub images: usize,
    /// Boxes encoded.
    pub boxes: usize,
    /// Boxes skipped (category not selected, group-of, too small).
    pub skipped: usize,
    /// Per word: (word, regions, images).
    pub per_word: Vec<(String, usize, usize)>,
    /// Mean / max / min regions per word.
    pub mean_regions: f64,
    /// Max regions per word.
    pub max_regions: usize,
    /// Min regions per word.
    pub min_regions: usize,
    /// Per (word, image): the sum of that image's region vectors and how many (for
    /// leave-one-out prototypes: `normalise(Σ_all − Σ_image)`).
    #[serde(skip)]
    pub sums: BTreeMap<(String, String), (Vec<f64>, usize)>,
}

/// Finds `ImageID` with a known extension in a directory.
pub fn find_image(dir: &Path, id: &str) -> Option<PathBuf> {
    ["jpg", "png", "jpeg", "JPG", "PNG"].iter().map(|e| dir.join(format!("{id}.{e}"))).find(|p| p.is_file())
}

/// Opens an image file as RGB, with a typed error.
pub fn open_rgb(path: &Path) -> Result<image::RgbImage, MackError> {
    let img = image::open(path).map_err(|e| MackError::BadImage { what: format!("{}: {e}", path.display()) })?;
    if img.width() == 0 || img.height() == 0 {
        return Err(MackError::BadImage { what: format!("{}: no pixels", path.display()) });
    }
    Ok(img.to_rgb8())
}

/// Pixel box of a normalised Open Images box.
pub fn to_pixels(b: [f32; 4], w: u32, h: u32) -> [f32; 4] {
    [b[0] * w as f32, b[1] * h as f32, b[2] * w as f32, b[3] * h as f32]
}

/// Error from a build.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// An annotation file.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// Encoding.
    #[error(transparent)]
    Mack(#[from] MackError),
    /// An image the annotations name is not in the directory.
    #[error("image {0} named by the boxes is not in {1}")]
    MissingImage(String, String),
    /// Nothing to build from.
    #[error("no boxes of the selected categories")]
    Empty,
}

struct Acc {
    sum: Vec<f64>,
    regions: usize,
    images: BTreeSet<String>,
    label: String,
}

/// Region vectors of one box: from the full-image features and, optionally, from a crop around it.
fn box_vectors<E: RegionEncoder>(
    enc: &E,
    img: &image::RgbImage,
    full: &ImageFeatures,
    bpx: [f32; 4],
    crop_view: bool,
) -> Result<Vec<Vec<f32>>, MackError> {
    let mut out = vec![full.region(bpx)?];
    if crop_view {
        let (w, h) = (img.width() as f32, img.height() as f32);
        let (cx, cy) = ((bpx[0] + bpx[2]) / 2.0, (bpx[1] + bpx[3]) / 2.0);
        let side = ((bpx[2] - bpx[0]).max(bpx[3] - bpx[1]) * 1.5).max(32.0);
        let x0 = (cx - side / 2.0).clamp(0.0, (w - side).max(0.0)).floor();
        let y0 = (cy - side / 2.0).clamp(0.0, (h - side).max(0.0)).floor();
        let (cw, ch) = (side.min(w - x0) as u32, side.min(h - y0) as u32);
        // Only when the crop zooms in noticeably (otherwise it repeats the full view).
        if cw >= 16 && ch >= 16 && ((cw as f32) < 0.8 * w || (ch as f32) < 0.8 * h) {
            let crop = image::imageops::crop_imm(img, x0 as u32, y0 as u32, cw, ch).to_image();
            let f = enc.encode(&crop)?;
            out.push(f.region([bpx[0] - x0, bpx[1] - y0, bpx[2] - x0, bpx[3] - y0])?);
        }
    }
    Ok(out)
}

/// Builds knowledge from Open Images-format annotations: every selected box is encoded, region
/// vectors are averaged per word (eq. 1). Streams the box CSV image by image (rows of one image
/// are consecutive in Open Images files; an image seen again later is simply read again), so
/// memory is bounded by one image and one D-vector per word.
pub fn build<E: RegionEncoder>(enc: &E, cfg: &BuildConfig) -> Result<(Knowledge, BuildStats), BuildError> {
    let classes = super::openimages::read_class_descriptions(&cfg.classes)?;
    let wanted: BTreeSet<String> = cfg.categories.iter().map(|c| normalise_word(c)).collect();
    let display: BTreeMap<String, String> =
        classes.into_iter().filter(|(_, d)| wanted.is_empty() || wanted.contains(&normalise_word(d))).collect();
    let dim = enc.info().dim;
    let mut acc: BTreeMap<String, Acc> = BTreeMap::new();
    let (mut images, mut boxes, mut skipped) = (0usize, 0usize, 0usize);
    let mut batch: Vec<BoxRow> = Vec::new();
    let proposer = SlidingWindows::default();
    let mut center = vec![0.0f64; dim];
    let mut center_n = 0usize;
    let mut sums: BTreeMap<(String, String), (Vec<f64>, usize)> = BTreeMap::new();
    let mut flush = |batch: &mut Vec<BoxRow>, acc: &mut BTreeMap<String, Acc>| -> Result<(), BuildError> {
        let Some(first) = batch.first() else { return Ok(()) };
        let id = first.image_id.clone();
        let path = find_image(&cfg.images, &id)
            .ok_or_else(|| BuildError::MissingImage(id.clone(), cfg.images.display().to_string()))?;
        let img = open_rgb(&path)?;
        let feats = enc.encode(&img)?;
        images += 1;
        for b in proposer.propose(img.width(), img.height()).into_iter().filter(|_| cfg.center) {
            let v = feats.region(b)?;
            center.iter_mut().zip(&v).for_each(|(c, x)| *c += *x as f64);
            center_n += 1;
        }
        for r in batch.drain(..) {
            let Some(d) = display.get(&r.label) else {
                skipped += 1;
                continue;
            };
            if cfg.skip_group_of && r.group_of {
                skipped += 1;
                continue;
            }
            let bpx = to_pixels(r.bbox, img.width(), img.height());
            if bpx[2] - bpx[0] < 4.0 || bpx[3] - bpx[1] < 4.0 {
                skipped += 1;
                continue;
            }
            let key = normalise_word(d);
            let a = acc.entry(key.clone()).or_insert_with(|| Acc {
                sum: vec![0.0; dim],
                regions: 0,
                images: BTreeSet::new(),
                label: r.label.clone(),
            });
            let per = sums.entry((key.clone(), id.clone())).or_insert_with(|| (vec![0.0; dim], 0));
            for v in box_vectors(enc, &img, &feats, bpx, cfg.crop_views)? {
                a.sum.iter_mut().zip(&v).for_each(|(s, x)| *s += *x as f64);
                a.regions += 1;
                per.0.iter_mut().zip(&v).for_each(|(s, x)| *s += *x as f64);
                per.1 += 1;
            }
            a.images.insert(id.clone());
            boxes += 1;
        }
        if cfg.progress_every > 0 && images % cfg.progress_every == 0 {
            eprintln!("mack build: {images} images, {boxes} boxes, {} words", acc.len());
        }
        Ok(())
    };
    for row in BoxReader::open(&cfg.boxes)? {
        let row = row?;
        if !cfg.only_images.is_empty() && !cfg.only_images.contains(&row.image_id) {
            continue;
        }
        if batch.first().is_some_and(|b| b.image_id != row.image_id) {
            flush(&mut batch, &mut acc)?;
        }
        batch.push(row);
    }
    flush(&mut batch, &mut acc)?;
    if acc.is_empty() {
        return Err(BuildError::Empty);
    }
    let mut entries = Vec::new();
    let mut per_word = Vec::new();
    for (display_name, a) in acc {
        let mut proto: Vec<f32> = a.sum.iter().map(|s| (*s / a.regions as f64) as f32).collect();
        normalise(&mut proto)?;
        let (name, synonyms, small) = match cfg.vocabulary.words.get(&display_name) {
            Some((w, syn, small)) => {
                (w.clone(), syn.iter().filter(|s| normalise_word(s) != *w).cloned().collect(), *small)
            }
            None => (display_name.clone(), Vec::new(), false),
        };
        per_word.push((name.clone(), a.regions, a.images.len()));
        entries.push(Entry {
            name,
            label: a.label,
            synonyms,
            small,
            regions: a.regions,
            images: a.images.len(),
            a_s_max: 0.0,
            delta: DEFAULT_DELTA,
            calibration_images: 0,
            prototype: proto,
        });
    }
    let counts: Vec<usize> = per_word.iter().map(|p| p.1).collect();
    let stats = BuildStats {
        images,
        boxes,
        skipped,
        mean_regions: counts.iter().sum::<usize>() as f64 / counts.len() as f64,
        max_regions: counts.iter().copied().max().unwrap_or(0),
        min_regions: counts.iter().copied().min().unwrap_or(0),
        per_word,
        sums: Default::default(),
    };
    let center = if center_n > 0 { center.iter().map(|c| (*c / center_n as f64) as f32).collect() } else { Vec::new() };
    let source = format!("boxes {}", cfg.boxes.display());
    // Keys by the vocabulary word (as the entries are named), not the display name.
    let mut stats = stats;
    stats.sums = sums
        .into_iter()
        .map(|((display_name, id), v)| {
            let word = cfg.vocabulary.words.get(&display_name).map(|w| w.0.clone()).unwrap_or(display_name);
            ((word, id), v)
        })
        .collect();
    Ok((Knowledge { format: FORMAT.into(), encoder: enc.info(), margin: 0.1, center, source, entries }, stats))
}

/// Mean of S_max per word over annotated held-out images → `a_s_max`, `delta = a_s_max − margin`.
/// `s_max(entry, image)` is the matcher's best similarity; words with no calibration image keep
/// their δ.
pub fn calibrate(k: &mut Knowledge, margin: f32, samples: &BTreeMap<String, Vec<f32>>) {
    k.margin = margin;
    for e in &mut k.entries {
        if let Some(s) = samples.get(&e.name).filter(|s| !s.is_empty()) {
            e.a_s_max = s.iter().sum::<f32>() / s.len() as f32;
            e.delta = e.a_s_max - margin;
            e.calibration_images = s.len();
        }
    }
}

/// Prototype of a set of region vectors (eq. 1): their mean, L2-normalised.
pub fn prototype(vectors: &[Vec<f32>]) -> Result<Vec<f32>, MackError> {
    let Some(d) = vectors.first().map(|v| v.len()) else {
        return Err(MackError::Knowledge("no region vectors".into()));
    };
    let mut p = vec![0.0f32; d];
    for v in vectors {
        if v.len() != d {
            return Err(MackError::Knowledge("region vectors of different dimensions".into()));
        }
        p.iter_mut().zip(v).for_each(|(a, b)| *a += b / vectors.len() as f32);
    }
    normalise(&mut p)?;
    Ok(p)
}

/// Similarity of every entry to one region vector, best first: `(word, cosine)`.
pub fn rank_words<'a>(k: &'a Knowledge, region: &[f32]) -> Vec<(&'a str, f32)> {
    let mut v: Vec<(&str, f32)> = k.entries.iter().map(|e| (e.name.as_str(), cosine(&e.prototype, region))).collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kn() -> Knowledge {
        let e = |n: &str, syn: &[&str]| Entry {
            name: n.into(),
            label: "/m/x".into(),
            synonyms: syn.iter().map(|s| s.to_string()).collect(),
            small: false,
            regions: 1,
            images: 1,
            a_s_max: 0.0,
            delta: 0.5,
            calibration_images: 0,
            prototype: vec![1.0, 0.0],
        };
        Knowledge {
            format: FORMAT.into(),
            encoder: EncoderInfo { name: "t".into(), version: "1".into(), dim: 2 },
            margin: 0.1,
            center: vec![],
            source: String::new(),
            entries: vec![e("cup", &["mug", "杯子"]), e("apple", &["apples", "苹果"]), e("orange", &[])],
        }
    }

    #[test]
    fn prototype_is_the_mean_of_region_vectors() {
        let p = prototype(&[vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0], vec![1.0, 1.0, 0.0]]).unwrap();
        // mean (2/3, 2/3, 0) → normalised (1/√2, 1/√2, 0)
        assert!((p[0] - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6);
        assert!((p[1] - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6 && p[2] == 0.0);
        assert!(prototype(&[]).is_err());
        assert!(prototype(&[vec![1.0], vec![1.0, 2.0]]).is_err());
    }

    #[test]
    fn lookup_by_synonym_any_language_and_unknown_lists_close_words() {
        let k = kn();
        assert_eq!(k.lookup("Mug").unwrap().name, "cup");
        assert_eq!(k.lookup("杯子").unwrap().name, "cup");
        assert_eq!(k.lookup(" apples ").unwrap().name, "apple");
        match k.lookup("aple") {
            Err(MackError::UnknownWord { close, .. }) => assert!(close[0] == "apple", "{close:?}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn calibration_sets_delta_from_mean_s_max() {
        let mut k = kn();
        let mut s = BTreeMap::new();
        s.insert("cup".to_string(), vec![0.8, 0.6]);
        calibrate(&mut k, 0.1, &s);
        let cup = k.lookup("cup").unwrap();
        assert!((cup.a_s_max - 0.7).abs() < 1e-6 && (cup.delta - 0.6).abs() < 1e-6);
        assert_eq!(cup.calibration_images, 2);
        assert_eq!(k.lookup("orange").unwrap().delta, 0.5);
    }

    #[test]
    fn knowledge_round_trips_and_bad_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("k.json");
        let k = kn();
        k.save(&p).unwrap();
        assert_eq!(Knowledge::load(&p).unwrap(), k);
        let mut bad = k.clone();
        bad.entries[0].prototype.push(0.0);
        bad.save(&p).unwrap();
        assert!(Knowledge::load(&p).unwrap_err().to_string().contains("3-d prototype"));
        std::fs::write(&p, "{").unwrap();
        assert!(Knowledge::load(&p).is_err());
    }

    #[test]
    fn similarity_and_thresholding() {
        let k = kn();
        let r = rank_words(&k, &[1.0, 0.0]);
        assert_eq!(r[0].1, 1.0);
        // S_M = 1 iff S_max ≥ δ
        let e = k.lookup("cup").unwrap();
        assert!(cosine(&e.prototype, &[0.6, 0.8]) >= e.delta);
        assert!(cosine(&e.prototype, &[0.4, (1.0f32 - 0.16).sqrt()]) < e.delta);
    }
}
