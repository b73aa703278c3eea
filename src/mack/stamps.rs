//! Object photographs for the fetch knowledge and the simulator's worlds (`data/fetch/`):
//! cut-out photos (Tux Paint stamps, alpha = the object) and photo boxes, each in exactly one
//! split — `knowledge` (the fetch knowledge learns from it) or `world` (the simulator shows it) —
//! so that the robot never matches against the very photo it learnt from. The fetch knowledge is
//! built from every `data/mack` photo plus the knowledge-split stamps composited on a few plain
//! and real backgrounds (the box is the stamp's alpha bounding box), with the MACK build code.

use super::build::{build, BuildConfig, BuildError, BuildStats};
use super::encoder::{MackError, RegionEncoder};
use super::eval::{EvalError, ShippedSet};
use super::knowledge::{calibrate, Knowledge, Vocabulary};
use super::matcher::{MatchConfig, Matcher};
use super::openimages::{file_records, read_boxes, read_class_descriptions, CsvError};
use super::proposals::RegionProposer;
use image::{Rgb, RgbImage, RgbaImage};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a photo or the fetch knowledge could not be had.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StampError {
    /// A CSV.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A photo is named nowhere.
    #[error("unknown photo '{0}'")]
    Unknown(String),
    /// A photo file is missing or unreadable.
    #[error("{path}: {reason} (run scripts/fetch_vision.sh)")]
    Image {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A photo has no opaque pixel or an empty box.
    #[error("photo '{0}' has no visible pixels")]
    Empty(String),
    /// Writing the build's files.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Building or calibrating.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The shipped MACK set.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// Matching.
    #[error(transparent)]
    Mack(#[from] MackError),
}

/// Which side of the split a photo is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// The fetch knowledge learns from it.
    Knowledge,
    /// The simulator shows it.
    World,
}

/// One row of `stamps.csv` (`File` may also be a MACK box, `ImageID#DisplayName`, composited like a stamp).
#[derive(Debug, Clone, PartialEq)]
pub struct StampRow {
    /// Path under the stamps directory.
    pub file: String,
    /// Open Images MID.
    pub label: String,
    /// Open Images display name.
    pub display: String,
    /// Split.
    pub split: Split,
    /// Normalised box `[x0, y0, x1, y1]` for a photo without alpha; `None`: the alpha bounding box.
    pub bbox: Option<[f32; 4]>,
}

/// The repository's `data/` (or `$FERROBASE_DATA`).
pub fn data_dir() -> PathBuf {
    std::env::var_os("FERROBASE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data"))
}

/// Where `scripts/fetch_vision.sh` puts the stamps.
pub fn stamps_dir() -> PathBuf {
    crate::vision::vision_dir().join("stamps")
}

/// Where the default fetch knowledge lives: `$FERROBASE_FETCH_KNOWLEDGE`, else
/// `fetch-knowledge.json` in the vision cache.
pub fn default_fetch_knowledge_path() -> PathBuf {
    std::env::var_os("FERROBASE_FETCH_KNOWLEDGE")
        .map(PathBuf::from)
        .unwrap_or_else(|| crate::vision::vision_dir().join("fetch-knowledge.json"))
}

fn read_text(p: &Path) -> Result<String, CsvError> {
    std::fs::read_to_string(p).map_err(|source| CsvError::Io { path: p.display().to_string(), source })
}

/// Reads `stamps.csv` (`File,LabelName,DisplayName,Split,Box,Sha256`; Box `x0;y0;x1;y1` or empty).
pub fn read_stamps(path: &Path) -> Result<Vec<StampRow>, CsvError> {
    let mut recs = file_records(path)?;
    let mut out = Vec::new();
    let mut header = true;
    while let Some(r) = recs.next() {
        let (line, f) = r?;
        if std::mem::take(&mut header) {
            continue;
        }
        let row = |what: &str| recs.error(line, what);
        if f.len() != 6 {
            return Err(recs.width_error(line, &f, "File,LabelName,DisplayName,Split,Box,Sha256 expected"));
        }
        let split = match f[3].trim() {
            "knowledge" => Split::Knowledge,
            "world" => Split::World,
            _ => return Err(row("Split must be knowledge or world")),
        };
        let bbox = if f[4].trim().is_empty() {
            None
        } else {
            let v: Vec<f32> = f[4].split(';').filter_map(|s| s.trim().parse().ok()).collect();
            match v.as_slice() {
                [a, b, c, d] if a < c && b < d && *a >= 0.0 && *b >= 0.0 && *c <= 1.0 && *d <= 1.0 => {
                    Some([*a, *b, *c, *d])
                }
                _ => return Err(row("Box must be x0;y0;x1;y1 in [0, 1] with x0 < x1, y0 < y1")),
            }
        };
        out.push(StampRow {
            file: f[0].trim().into(),
            label: f[1].trim().into(),
            display: f[2].trim().into(),
            split,
            bbox,
        });
    }
    Ok(out)
}

/// Every photo a world may name: the stamps and the boxes of the MACK set.
#[derive(Debug, Clone)]
pub struct PhotoCatalogue {
    /// `stamps.csv`.
    pub stamps: Vec<StampRow>,
    /// MACK boxes: (ImageID, DisplayName lower case, normalised box), in file order.
    mack: Vec<(String, String, [f32; 4])>,
}

impl PhotoCatalogue {
    /// From a `data/` directory (`fetch/stamps.csv`, `mack/boxes.csv`, `mack/class-descriptions.csv`).
    pub fn load(data: &Path) -> Result<Self, CsvError> {
        let stamps = read_stamps(&data.join("fetch/stamps.csv"))?;
        let names: BTreeMap<String, String> =
            read_class_descriptions(&data.join("mack/class-descriptions.csv"))?.into_iter().collect();
        let mack = read_boxes(&data.join("mack/boxes.csv"))?
            .into_iter()
            .filter_map(|r| names.get(&r.label).map(|d| (r.image_id, d.to_lowercase(), r.bbox)))
            .collect();
        Ok(Self { stamps, mack })
    }

    /// The shipped catalogue ([`data_dir`]).
    pub fn shipped() -> Result<Self, CsvError> {
        Self::load(&data_dir())
    }

    fn mack_box(&self, photo: &str) -> Option<(&str, [f32; 4])> {
        let (id, class) = photo.split_once('#')?;
        let class = class.to_lowercase();
        self.mack.iter().find(|(i, d, _)| i == id && *d == class).map(|(i, _, b)| (i.as_str(), *b))
    }

    /// The stamp row of a photo name.
    pub fn stamp(&self, photo: &str) -> Option<&StampRow> {
        self.stamps.iter().find(|s| s.file == photo)
    }

    /// Whether a world may name this photo.
    pub fn knows(&self, photo: &str) -> bool {
        self.stamp(photo).is_some() || self.mack_box(photo).is_some()
    }

    /// The photo cut to its object: a stamp cropped to its alpha bounding box (alpha kept), or a
    /// box of a stamp / MACK photo cut as an opaque rectangle.
    pub fn cutout(&self, photo: &str) -> Result<RgbaImage, StampError> {
        let (path, bbox) = if let Some(s) = self.stamp(photo).filter(|_| !photo.contains('#')) {
            (stamps_dir().join(&s.file), s.bbox)
        } else if let Some((id, b)) = self.mack_box(photo) {
            let dir = crate::vision::photos_dir();
            let p = super::build::find_image(&dir, id).ok_or_else(|| StampError::Image {
                path: dir.join(id).display().to_string(),
                reason: "missing".into(),
            })?;
            (p, Some(b))
        } else {
            return Err(StampError::Unknown(photo.into()));
        };
        let img = image::open(&path)
            .map_err(|e| StampError::Image { path: path.display().to_string(), reason: e.to_string() })?
            .to_rgba8();
        let (w, h) = img.dimensions();
        let rect = match bbox {
            Some(b) => {
                let x0 = (b[0] * w as f32).floor() as u32;
                let y0 = (b[1] * h as f32).floor() as u32;
                let x1 = ((b[2] * w as f32).ceil() as u32).min(w);
                let y1 = ((b[3] * h as f32).ceil() as u32).min(h);
                (x1 > x0 && y1 > y0).then_some([x0, y0, x1, y1])
            }
            None => alpha_bbox(&img),
        };
        let [x0, y0, x1, y1] = rect.ok_or_else(|| StampError::Empty(photo.into()))?;
        let mut out = image::imageops::crop_imm(&img, x0, y0, x1 - x0, y1 - y0).to_image();
        if bbox.is_some() {
            out.pixels_mut().for_each(|p| p.0[3] = 255);
        }
        Ok(out)
    }
}

/// Bounding box `[x0, y0, x1, y1)` of the pixels with alpha ≥ 128.
pub fn alpha_bbox(img: &RgbaImage) -> Option<[u32; 4]> {
    let mut b = [u32::MAX, u32::MAX, 0, 0];
    for (x, y, p) in img.enumerate_pixels() {
        if p.0[3] >= 128 {
            b = [b[0].min(x), b[1].min(y), b[2].max(x + 1), b[3].max(y + 1)];
        }
    }
    (b[2] > b[0]).then_some(b)
}

/// A composite's background: a flat colour (`plain:grey|wood|white`) or a photo under the stamps dir.
fn background(name: &str, w: u32, h: u32) -> Result<RgbImage, StampError> {
    let flat = |c: [u8; 3]| Ok(RgbImage::from_pixel(w, h, Rgb(c)));
    match name {
        "plain:grey" => flat([170, 170, 170]),
        "plain:wood" => flat([160, 120, 80]),
        "plain:white" => flat([235, 233, 228]),
        _ => {
            let p = stamps_dir().join(name);
            let img = image::open(&p)
                .map_err(|e| StampError::Image { path: p.display().to_string(), reason: e.to_string() })?
                .to_rgb8();
            Ok(image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle))
        }
    }
}

/// Pastes a cut-out (alpha-blended) with its height `frac_h` of the image at centre `(cx, cy)`
/// (fractions); returns the normalised box of its alpha bounding box.
pub fn composite(bg: &mut RgbImage, stamp: &RgbaImage, frac_h: f32, cx: f32, cy: f32) -> [f32; 4] {
    let (w, h) = bg.dimensions();
    let mut sh = (frac_h * h as f32).max(8.0);
    let mut sw = sh * stamp.width() as f32 / stamp.height() as f32;
    if sw > 0.6 * w as f32 {
        sh *= 0.6 * w as f32 / sw;
        sw = 0.6 * w as f32;
    }
    let (sw, sh) = (sw.round().max(1.0) as u32, sh.round().max(1.0) as u32);
    let s = image::imageops::resize(stamp, sw, sh, image::imageops::FilterType::Triangle);
    let x0 = ((cx * w as f32) - sw as f32 / 2.0).clamp(0.0, (w - sw.min(w)) as f32) as u32;
    let y0 = ((cy * h as f32) - sh as f32 / 2.0).clamp(0.0, (h - sh.min(h)) as f32) as u32;
    for (x, y, p) in s.enumerate_pixels() {
        let (px, py) = (x0 + x, y0 + y);
        if px >= w || py >= h {
            continue;
        }
        let a = p.0[3] as f32 / 255.0;
        let d = bg.get_pixel_mut(px, py);
        for c in 0..3 {
            d.0[c] = (a * p.0[c] as f32 + (1.0 - a) * d.0[c] as f32).round() as u8;
        }
    }
    let b = alpha_bbox(&s).unwrap_or([0, 0, sw, sh]);
    [
        (x0 + b[0]) as f32 / w as f32,
        (y0 + b[1]) as f32 / h as f32,
        ((x0 + b[2]).min(w)) as f32 / w as f32,
        ((y0 + b[3]).min(h)) as f32 / h as f32,
    ]
}

/// Placements of a stamp on each background: (height fraction, centre x, centre y). The small
/// ones are the scales a robot sees a tabletop object at from a metre or two.
const PLACEMENTS: [(f32, f32, f32); 5] =
    [(0.45, 0.5, 0.5), (0.3, 0.3, 0.6), (0.6, 0.65, 0.45), (0.15, 0.7, 0.6), (0.2, 0.35, 0.4)];

fn io(p: &Path) -> impl Fn(std::io::Error) -> StampError + '_ {
    move |source| StampError::Io { path: p.display().to_string(), source }
}

fn box_row(id: &str, label: &str, b: [f32; 4]) -> String {
    format!("{id},composite,{label},1,{:.6},{:.6},{:.6},{:.6},0,0,0,0,0\n", b[0], b[2], b[1], b[3])
}

/// A fingerprint of everything the fetch knowledge is built from (the CSVs of `data/fetch` and
/// `data/mack`, and this builder's version).
pub fn fetch_fingerprint(data: &Path) -> Result<String, StampError> {
    let mut h: u64 = 0xcbf29ce484222325;
    for f in [
        "fetch/stamps.csv",
        "fetch/backgrounds.csv",
        "fetch/synonyms.csv",
        "fetch/class-descriptions.csv",
        "mack/boxes.csv",
        "mack/class-descriptions.csv",
        "mack/synonyms.csv",
    ] {
        let p = data.join(f);
        let bytes = std::fs::read(&p).map_err(io(&p))?;
        for b in bytes.iter().chain(f.as_bytes()) {
            h = (h ^ *b as u64).wrapping_mul(0x100000001b3);
        }
    }
    Ok(format!("fetch set v2 {h:016x}"))
}

/// Builds the fetch knowledge into `out`: every MACK photo's boxes plus the knowledge-split
/// stamps composited on the `build` backgrounds (five placements each). δ = A@S_max − `margin`
/// with A@S_max measured across photos (leave one photo out, see `cross_photo_samples`); a word
/// seen in one photo only gets the mean δ of the others, each match over `proposer`'s boxes.
/// Working files go to `work` (composites, merged CSVs).
pub fn build_fetch_knowledge<E: RegionEncoder, P: RegionProposer>(
    enc: &E,
    proposer: &P,
    work: &Path,
    out: &Path,
    margin: f32,
) -> Result<(Knowledge, BuildStats), StampError> {
    let data = data_dir();
    let set = ShippedSet::locate()?;
    let catalogue = PhotoCatalogue::load(&data)?;
    let images = work.join("images");
    std::fs::create_dir_all(&images).map_err(io(&images))?;
    // The MACK photos (all splits) next to the composites.
    let mut boxes = read_text(&set.data.join("boxes.csv"))?;
    if !boxes.ends_with('\n') {
        boxes.push('\n');
    }
    for e in std::fs::read_dir(&set.photos).map_err(io(&set.photos))? {
        let e = e.map_err(io(&set.photos))?;
        let dst = images.join(e.file_name());
        if !dst.is_file() {
            std::fs::copy(e.path(), &dst).map_err(io(&dst))?;
        }
    }
    let mut calib = String::from(
        "ImageID,Source,LabelName,Confidence,XMin,XMax,YMin,YMax,IsOccluded,IsTruncated,IsGroupOf,IsDepiction,IsInside\n",
    );
    let mut bg_recs = file_records(&data.join("fetch/backgrounds.csv"))?;
    let mut bgs: Vec<(String, String)> = Vec::new();
    let mut header = true;
    while let Some(r) = bg_recs.next() {
        let (line, f) = r?;
        if std::mem::take(&mut header) {
            continue;
        }
        if f.len() != 3 {
            return Err(bg_recs.width_error(line, &f, "File,Use,Sha256 expected").into());
        }
        bgs.push((f[0].trim().to_string(), f[1].trim().to_string()));
    }
    for (si, s) in catalogue.stamps.iter().enumerate().filter(|(_, s)| s.split == Split::Knowledge) {
        let cut = catalogue.cutout(&s.file)?;
        for (bi, (bg, usage)) in bgs.iter().enumerate() {
            for (pi, &(fh, cx, cy)) in PLACEMENTS.iter().enumerate() {
                if usage == "calibrate" && pi > 0 {
                    continue;
                }
                let mut img = background(bg, 320, 240)?;
                let b = composite(&mut img, &cut, fh, cx, cy);
                let id = format!("stamp{si:02}_bg{bi}_p{pi}");
                let p = images.join(format!("{id}.png"));
                img.save(&p).map_err(|e| StampError::Image { path: p.display().to_string(), reason: e.to_string() })?;
                let row = box_row(&id, &s.label, b);
                if usage == "calibrate" {
                    calib.push_str(&row);
                } else {
                    boxes.push_str(&row);
                }
            }
        }
    }
    let boxes_path = work.join("boxes.csv");
    std::fs::write(&boxes_path, boxes).map_err(io(&boxes_path))?;
    let calib_path = work.join("calibration-boxes.csv");
    std::fs::write(&calib_path, calib).map_err(io(&calib_path))?;
    let classes_path = work.join("class-descriptions.csv");
    let mut classes = read_text(&set.data.join("class-descriptions.csv"))?;
    if !classes.ends_with('\n') {
        classes.push('\n');
    }
    classes.extend(read_text(&data.join("fetch/class-descriptions.csv"))?.lines().skip(1).map(|l| format!("{l}\n")));
    std::fs::write(&classes_path, classes).map_err(io(&classes_path))?;
    let mut vocabulary = Vocabulary::load(&set.data.join("synonyms.csv"))?;
    vocabulary.words.extend(Vocabulary::load(&data.join("fetch/synonyms.csv"))?.words);
    let cfg = BuildConfig {
        boxes: boxes_path,
        classes: classes_path,
        images: images.clone(),
        categories: Vec::new(),
        only_images: Default::default(),
        vocabulary,
        crop_views: true,
        skip_group_of: false,
        center: false,
        progress_every: 0,
    };
    let (mut k, stats) = build(enc, &cfg)?;
    let calib_ids: Vec<String> = read_boxes(&calib_path)?.into_iter().map(|r| r.image_id).collect();
    let samples = cross_photo_samples(enc, proposer, &k, &stats, &images, &catalogue, &calib_ids)?;
    calibrate(&mut k, margin, &samples);
    // Words seen in one photo only cannot be calibrated across photos: they get the mean δ of
    // those that can.
    let cal: Vec<f32> = k.entries.iter().filter(|e| e.calibration_images > 0).map(|e| e.delta).collect();
    if !cal.is_empty() {
        let pooled = cal.iter().sum::<f32>() / cal.len() as f32;
        for e in k.entries.iter_mut().filter(|e| e.calibration_images == 0) {
            e.delta = pooled;
        }
    }
    k.source = fetch_fingerprint(&data)?;
    k.save(out)?;
    Ok((k, stats))
}

/// A fetch-knowledge build's region-vector sums per word and per photo they came from, for
/// prototypes that leave some photos out (the thresholds of instances the knowledge never saw).
#[derive(Debug, Clone, Default)]
pub struct HeldOut {
    sums: BTreeMap<String, BTreeMap<String, Vec<f64>>>,
}

impl HeldOut {
    /// From a build's statistics ([`build_fetch_knowledge`]) and the shipped photo catalogue.
    pub fn new(stats: &BuildStats) -> Result<Self, StampError> {
        let catalogue = PhotoCatalogue::shipped()?;
        let mut sums: BTreeMap<String, BTreeMap<String, Vec<f64>>> = BTreeMap::new();
        for ((w, id), (sum, _)) in &stats.sums {
            let src = sums
                .entry(w.clone())
                .or_default()
                .entry(source_of(id, &catalogue))
                .or_insert_with(|| vec![0.0; sum.len()]);
            src.iter_mut().zip(sum).for_each(|(a, b)| *a += b);
        }
        Ok(Self { sums })
    }

    /// The word's prototype (eq. 1) without the regions of `photos` (photo names as worlds give
    /// them: a stamp file, or `photo#Class` for a box of a MACK photo); `None` when the word is
    /// unknown or nothing is left.
    pub fn prototype(&self, word: &str, photos: &[String]) -> Option<Vec<f32>> {
        let by = self.sums.get(word)?;
        let left_out = |src: &str| {
            photos.iter().any(|p| match p.split_once('#') {
                Some((photo, _)) => src == photo,
                None => src.strip_prefix("stamp:") == Some(p.as_str()),
            })
        };
        let mut acc: Option<Vec<f64>> = None;
        for (_, sum) in by.iter().filter(|(src, _)| !left_out(src)) {
            let a = acc.get_or_insert_with(|| vec![0.0; sum.len()]);
            a.iter_mut().zip(sum).for_each(|(x, y)| *x += y);
        }
        let mut v: Vec<f32> = acc?.into_iter().map(|x| x as f32).collect();
        super::encoder::normalise(&mut v).ok()?;
        v.iter().any(|x| *x != 0.0).then_some(v)
    }
}

/// The photo an image of the build comes from: a composite's stamp (a MACK box composited counts
/// as its MACK photo), else the image itself.
fn source_of(id: &str, catalogue: &PhotoCatalogue) -> String {
    let stamp = id.strip_prefix("stamp").and_then(|r| r.get(..2)).and_then(|n| n.parse::<usize>().ok());
    match stamp.and_then(|i| catalogue.stamps.get(i)) {
        Some(s) => match s.file.split_once('#') {
            Some((photo, _)) => photo.to_string(),
            None => format!("stamp:{}", s.file),
        },
        None => id.to_string(),
    }
}

/// Cross-photo S_max samples (leave one photo out): for each word seen in two or more photos,
/// each photo's calibration images (its composites on the `calibrate` backgrounds; a MACK photo
/// itself) are matched against the prototype built without that photo, `normalise(Σ − Σ_photo)`.
/// This is what a robot meets: a photo of the category the knowledge never saw.
fn cross_photo_samples<E: RegionEncoder, P: RegionProposer>(
    enc: &E,
    proposer: &P,
    k: &Knowledge,
    stats: &BuildStats,
    images: &Path,
    catalogue: &PhotoCatalogue,
    calib_ids: &[String],
) -> Result<BTreeMap<String, Vec<f32>>, StampError> {
    let mut out: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    for (ei, e) in k.entries.iter().enumerate() {
        let mut by_source: BTreeMap<String, (Vec<f64>, Vec<String>)> = BTreeMap::new();
        for ((w, id), (sum, _)) in stats.sums.range((e.name.clone(), String::new())..) {
            if *w != e.name {
                break;
            }
            let src = by_source.entry(source_of(id, catalogue)).or_insert_with(|| (vec![0.0; sum.len()], Vec::new()));
            src.0.iter_mut().zip(sum).for_each(|(a, b)| *a += b);
            src.1.push(id.clone());
        }
        if by_source.len() < 2 {
            continue;
        }
        let total: Vec<f64> = by_source.values().fold(vec![0.0; k.encoder.dim], |mut acc, (s, _)| {
            acc.iter_mut().zip(s).for_each(|(a, b)| *a += b);
            acc
        });
        for (src, (sum, ids)) in &by_source {
            let mut proto: Vec<f32> = total.iter().zip(sum).map(|(t, s)| (t - s) as f32).collect();
            super::encoder::normalise(&mut proto)?;
            let mut held = k.clone();
            held.entries[ei].prototype = proto;
            let m = Matcher::new(enc, proposer, &held, MatchConfig::default())?;
            // Its calibration composites, or the MACK photo itself.
            let mut cal: Vec<String> =
                calib_ids.iter().filter(|id| source_of(id, catalogue) == *src).cloned().collect();
            cal.sort();
            cal.dedup();
            if cal.is_empty() {
                cal = ids.iter().filter(|id| !id.starts_with("stamp")).cloned().collect();
            }
            for id in cal {
                let Some(p) = super::build::find_image(images, &id) else { continue };
                let img = super::build::open_rgb(&p)?;
                out.entry(e.name.clone()).or_default().push(m.match_word(&e.name, &img)?.s_max);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn the_shipped_catalogue_splits_each_photo_once_and_knows_mack_boxes() {
        let c = PhotoCatalogue::shipped().unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for s in &c.stamps {
            assert!(seen.insert(s.file.clone()), "{} listed twice", s.file);
            assert!(s.label.starts_with("/m/"), "{}", s.label);
        }
        for want in ["Coffee cup", "Apple", "Bottle"] {
            assert!(c.stamps.iter().any(|s| s.display == want && s.split == Split::World), "{want}");
        }
        assert!(c.knows("household/dishes/mug.png"));
        assert!(c.knows("motorcycle_left#Bottle") && c.knows("coffee#coffee cup"));
        assert!(!c.knows("nothere.png") && !c.knows("coffee#giraffe"));
    }

    #[test]
    fn composite_box_is_the_alpha_bbox() {
        let mut st = RgbaImage::from_pixel(20, 40, Rgba([0, 0, 0, 0]));
        for y in 10..30 {
            for x in 5..15 {
                st.put_pixel(x, y, Rgba([255, 0, 0, 255]));
            }
        }
        let cut = image::imageops::crop_imm(&st, 5, 10, 10, 20).to_image();
        assert_eq!(alpha_bbox(&st), Some([5, 10, 15, 30]));
        let mut bg = RgbImage::from_pixel(100, 100, Rgb([0, 0, 255]));
        let b = composite(&mut bg, &cut, 0.4, 0.5, 0.5);
        assert!((b[3] - b[1] - 0.4).abs() < 0.02 && (b[2] - b[0] - 0.2).abs() < 0.02, "{b:?}");
        assert_eq!(bg.get_pixel(50, 50).0, [255, 0, 0]);
        assert_eq!(bg.get_pixel(5, 5).0, [0, 0, 255]);
    }
}
