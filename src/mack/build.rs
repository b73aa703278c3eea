//! Building MACK knowledge from Open Images-format boxes: every annotated box of a category's
//! training images is encoded, a word's prototype is the mean of its boxes' region vectors (eq. 1),
//! and each word is calibrated on held-out images.

use super::encoder::{normalise, ImageFeatures, MackError, RegionEncoder};
use super::knowledge::{normalise_word, Entry, Knowledge, Vocabulary, DEFAULT_DELTA, FORMAT};
use super::openimages::{BoxReader, BoxRow, CsvError};
use super::proposals::{RegionProposer, SlidingWindows};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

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
    /// Compute the proposals' mean region vector and match centred vectors (off by default: it
    /// lowers R@1 on the shipped set, docs/decisions/0002).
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

/// Region vectors of one box: from the full-image features and, optionally, from a crop around it;
/// for an encoder that crops every box itself ([`RegionEncoder::crops_boxes`]), its one embedding.
fn box_vectors<E: RegionEncoder>(
    enc: &E,
    img: &image::RgbImage,
    full: Option<&ImageFeatures>,
    bpx: [f32; 4],
    crop_view: bool,
) -> Result<Vec<Vec<f32>>, MackError> {
    let Some(full) = full else {
        return enc.embed(img, &[bpx]);
    };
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
        let feats = if enc.crops_boxes() && !cfg.center { None } else { Some(enc.encode(&img)?) };
        images += 1;
        for b in proposer.propose(img.width(), img.height()).into_iter().filter(|_| cfg.center) {
            let v = match &feats {
                Some(f) => f.region(b)?,
                None => continue,
            };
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
            for v in box_vectors(enc, &img, feats.as_ref().filter(|_| !enc.crops_boxes()), bpx, cfg.crop_views)? {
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
