//! `ferrobase mack …`: build knowledge, query an image, evaluate retrieval.

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use ferrobase::mack::read_boxes;
use ferrobase::mack::{build, calibrate, open_rgb, BuildConfig, BuildStats, Knowledge, Vocabulary};
use ferrobase::mack::{build_default, default_knowledge_path, rows, sample, EvalRow, ShippedSet};
use ferrobase::mack::{
    build_fetch_knowledge, default_fetch_knowledge_path, fetch_fingerprint, HeldOut, RegionProposer,
};
use ferrobase::mack::{CnnEncoder, CropEncoder, MatchConfig, Matcher, RegionEncoder, SlidingWindows};
use ferrobase::perception::ProposalConfig;
use ferrobase::vision::default_weights;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Subcommand)]
pub enum MackCommand {
    /// Build knowledge from Open Images-format boxes (no paths: the shipped set's train split;
    /// `--set fetch`: the fetch knowledge from every MACK photo plus the knowledge-split stamps).
    Build {
        /// Which default knowledge to build when no --boxes are given: `mack` or `fetch`.
        #[arg(long, default_value = "mack", value_parser = ["mack", "fetch"], conflicts_with = "boxes")]
        set: String,
        /// Box annotation CSV (Open Images V7 layout).
        #[arg(long, requires_all = ["classes", "images", "out"])]
        boxes: Option<PathBuf>,
        /// Class-description CSV (LabelName,DisplayName).
        #[arg(long)]
        classes: Option<PathBuf>,
        /// Image directory (ImageID.jpg / .png).
        #[arg(long)]
        images: Option<PathBuf>,
        /// Output knowledge file (default: the cache's default knowledge).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Categories to keep (DisplayNames, comma-separated; default all).
        #[arg(long, value_delimiter = ',')]
        categories: Vec<String>,
        /// Names, synonyms and small flags (DisplayName,Synonyms,Small).
        #[arg(long)]
        synonyms: Option<PathBuf>,
        /// Held-out boxes for calibration (A@S_max, δ).
        #[arg(long, requires = "calib_images")]
        calib_boxes: Option<PathBuf>,
        /// Images of the held-out boxes.
        #[arg(long)]
        calib_images: Option<PathBuf>,
        /// δ = A@S_max − margin.
        #[arg(long, default_value_t = 0.1)]
        margin: f32,
        /// Encode boxes only from the full image (no zoomed view per box).
        #[arg(long)]
        no_crop_views: bool,
        /// Region encoder: `roi` (one pass per image, RoI pooling) or `crop` (each box cut out at
        /// the network's input size; `--set fetch` only).
        #[arg(long, default_value = "roi", value_parser = ["roi", "crop"])]
        encoder: String,
        /// Rebuild the default knowledge even if it exists.
        #[arg(long)]
        force: bool,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Match a word against a photo: S_max, δ, S_M and the best box.
    Query {
        /// Knowledge file (default: the shipped set's).
        #[arg(long)]
        knowledge: Option<PathBuf>,
        /// The photo (default: the first evaluation photo labelled with the word).
        #[arg(long)]
        image: Option<PathBuf>,
        /// The target word (any synonym).
        #[arg(long)]
        word: String,
        /// Crop-then-match (six views) even if the word is not marked small.
        #[arg(long)]
        crop: bool,
        /// Never crop.
        #[arg(long, conflicts_with = "crop")]
        no_crop: bool,
        /// Draw the best box (and the next four) on the photo.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Then take a closer look at the best box (a view around it encoded alone): the refined
        /// box, the word's score on it and the best other word's.
        #[arg(long)]
        zoom: bool,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Per-category R@1/3/5 and A@S_max (the paper's Table 3; Table 4 with --crop).
    Eval {
        /// Knowledge file (default: the shipped set's).
        #[arg(long)]
        knowledge: Option<PathBuf>,
        /// Image directory (default: the shipped photos).
        #[arg(long, requires = "labels")]
        images: Option<PathBuf>,
        /// Box labels of those images (default: the shipped eval split).
        #[arg(long)]
        labels: Option<PathBuf>,
        /// Crop-then-match for every category.
        #[arg(long)]
        crop: bool,
        /// Region encoder: `roi` (one pass per photo, RoI pooling of every sliding window) or
        /// `crop` (each window cut out at the network's input size; windows one window apart).
        #[arg(long, default_value = "roi", value_parser = ["roi", "crop"])]
        encoder: String,
        /// JSON rows on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// The sliding windows the crop encoder is evaluated on: the default scales and aspects, one
/// window apart instead of half (each box costs a backbone pass).
fn crop_eval_windows() -> SlidingWindows {
    SlidingWindows { step: 1.0, ..Default::default() }
}

/// The shipped set's knowledge for the crop encoder (`mack-default-crop.json`), built when absent
/// or stale.
fn default_crop_knowledge(enc: &CropEncoder) -> Result<Knowledge> {
    let p = default_knowledge_path().with_file_name("mack-default-crop.json");
    if let Ok(k) = Knowledge::load(&p) {
        if k.encoder == enc.info() && k.source == ShippedSet::locate()?.fingerprint()? {
            return Ok(k);
        }
    }
    eprintln!("mack: building the crop encoder's default knowledge into {}", p.display());
    Ok(build_default(enc, &crop_eval_windows(), &p)?.0)
}

fn encoder() -> Result<CnnEncoder> {
    CnnEncoder::load(&default_weights(), CnnEncoder::DEFAULT_LONG_SIDE)
        .with_context(|| format!("loading {} (run scripts/setup.sh to fetch it)", default_weights().display()))
}

/// The default knowledge, built (and saved) when absent.
fn default_knowledge(enc: &CnnEncoder) -> Result<Knowledge> {
    let p = default_knowledge_path();
    if p.is_file() {
        if let Ok(k) = Knowledge::load(&p) {
            if is_current(&k, enc)? {
                return Ok(k);
            }
        }
        eprintln!("mack: {} is stale (other encoder or edited annotations); rebuilding", p.display());
    } else {
        eprintln!("mack: building the default knowledge into {}", p.display());
    }
    Ok(build_default(enc, &SlidingWindows::default(), &p)?.0)
}

/// Whether a default knowledge file matches this encoder and the shipped annotations.
fn is_current(k: &Knowledge, enc: &CnnEncoder) -> Result<bool> {
    Ok(k.encoder == ferrobase::mack::RegionEncoder::info(enc) && k.source == ShippedSet::locate()?.fingerprint()?)
}

/// Whether a fetch knowledge file matches this encoder and the shipped CSVs.
pub fn is_current_fetch<E: RegionEncoder>(k: &Knowledge, enc: &E) -> Result<bool> {
    Ok(k.encoder == enc.info() && k.source == fetch_source()?)
}

/// The crop encoder (each box embedded at the network's input size) from the vision cache.
pub fn crop_encoder() -> Result<CropEncoder> {
    CropEncoder::load(&default_weights(), CropEncoder::DEFAULT_INPUT, CropEncoder::DEFAULT_CONTEXT)
        .with_context(|| format!("loading {} (run scripts/setup.sh to fetch it)", default_weights().display()))
}

/// Where the fetch knowledge of an encoder lives: the RoI encoder's at the default path, the crop
/// encoder's beside it (`fetch-knowledge-crop.json`).
pub fn fetch_knowledge_path<E: RegionEncoder>(enc: &E) -> PathBuf {
    if enc.crops_boxes() {
        default_fetch_knowledge_path().with_file_name("fetch-knowledge-crop.json")
    } else {
        default_fetch_knowledge_path()
    }
}

/// The image-only proposer that goes with an encoder: every sliding window for RoI pooling, the
/// coarse ones for an encoder that runs the backbone per box.
pub fn image_proposer<E: RegionEncoder>(enc: &E) -> SlidingWindows {
    if enc.crops_boxes() {
        SlidingWindows::coarse()
    } else {
        SlidingWindows::default()
    }
}

fn load_knowledge(enc: &CnnEncoder, path: &Option<PathBuf>) -> Result<Knowledge> {
    match path {
        Some(p) => Ok(Knowledge::load(p)?),
        None => default_knowledge(enc),
    }
}

/// The calibration scene of the fetch knowledge's thresholds.
pub fn calibration_world() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps/calibration.world.yaml")
}

/// The fetch knowledge's source tag: the fetch set's fingerprint plus the calibration scene's.
fn fetch_source() -> Result<String> {
    let world =
        std::fs::read(calibration_world()).with_context(|| format!("reading {}", calibration_world().display()))?;
    let h = world.iter().fold(0xcbf29ce484222325u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x100000001b3));
    Ok(format!("{} + sim calibration {h:016x}", fetch_fingerprint(&ferrobase::mack::data_dir())?))
}

/// Builds the fetch knowledge into `out` and calibrates its thresholds in the simulator (with
/// RGB-D proposals for an encoder that crops boxes, as its fetches match).
fn build_and_calibrate_fetch<E: RegionEncoder>(enc: &E, out: &Path, margin: f32) -> Result<(Knowledge, BuildStats)> {
    let work = ferrobase::vision::vision_dir().join(if enc.crops_boxes() { "fetch-build-crop" } else { "fetch-build" });
    let proposer = image_proposer(enc);
    let (mut k, stats) = build_fetch_knowledge(enc, &proposer, &work, out, margin)?;
    let world = ferrobase::sim::World::load(&calibration_world())?;
    let cal = if enc.crops_boxes() {
        // Held-out views: each frame's S_max of a word against its prototype without the photos
        // of the instances the frame shows, over the RGB-D and coarse proposals a fetch scores.
        let held = HeldOut::new(&stats)?;
        let cfg = ProposalConfig::default();
        let k0 = k.clone();
        let mut scorer = |f: &ferrobase::perception::RgbdCapture,
                          words: &[String],
                          photos: &[Vec<String>]|
         -> Result<Vec<f32>, ferrobase::mack::MackError> {
            let mut boxes: Vec<[f32; 4]> =
                ferrobase::perception::propose_objects(f, &cfg)?.objects.iter().map(|o| o.bbox).collect();
            boxes.extend(proposer.propose(f.color.width(), f.color.height()));
            let vectors = enc.embed(&f.color, &boxes)?;
            let mut out = Vec::with_capacity(words.len());
            for (w, ph) in words.iter().zip(photos) {
                let proto = match held.prototype(w, ph).filter(|_| !ph.is_empty()) {
                    Some(p) => p,
                    None => k0.lookup(w)?.prototype.clone(),
                };
                let s = vectors
                    .iter()
                    .map(|v| v.iter().zip(&proto).map(|(a, b)| a * b).sum::<f32>())
                    .fold(f32::MIN, f32::max);
                out.push(s);
            }
            Ok(out)
        };
        ferrobase::sim::fetch::calibrate_in_sim_with(world, &mut k.clone(), margin, &mut scorer)?
    } else {
        let m = Matcher::new(enc, &proposer, &k, MatchConfig::default())?;
        ferrobase::sim::fetch::calibrate_in_sim(world, &mut k.clone(), &m, margin)?
    };
    for c in &cal {
        if let Some(e) = k.entries.iter_mut().find(|e| e.name == c.word) {
            e.a_s_max = c.a_s_max;
            e.delta = c.delta;
            e.calibration_images = c.frames;
        }
        eprintln!(
            "fetch knowledge: '{}' calibrated in the simulator on {} frames: A@S_max {:.3}, δ {:.3} (max S_max where absent {:.3})",
            c.word, c.frames, c.a_s_max, c.delta, c.max_absent
        );
    }
    k.source = fetch_source()?;
    k.save(out)?;
    Ok((k, stats))
}

/// The default fetch knowledge of an encoder, built (and saved) when absent or stale.
pub fn fetch_knowledge<E: RegionEncoder>(enc: &E) -> Result<Knowledge> {
    let out = fetch_knowledge_path(enc);
    if out.is_file() {
        if let Ok(k) = Knowledge::load(&out) {
            if is_current_fetch(&k, enc)? {
                return Ok(k);
            }
        }
        eprintln!("fetch: {} is stale (other encoder or edited data); rebuilding", out.display());
    } else {
        eprintln!("fetch: building the fetch knowledge into {}", out.display());
    }
    Ok(build_and_calibrate_fetch(enc, &out, 0.1)?.0)
}

pub fn run(cmd: MackCommand) -> Result<()> {
    match cmd {
        MackCommand::Build {
            set,
            boxes,
            classes,
            images,
            out,
            categories,
            synonyms,
            calib_boxes,
            calib_images,
            margin,
            no_crop_views,
            encoder: which,
            force,
            json,
        } => {
            let t = Instant::now();
            if which == "crop" && !(boxes.is_none() && set == "fetch") {
                bail!("--encoder crop builds the fetch knowledge only (--set fetch)");
            }
            let enc = encoder()?;
            let (k, stats, out) = match boxes {
                None if set == "fetch" => {
                    let crop = if which == "crop" { Some(crop_encoder()?) } else { None };
                    let out = out.unwrap_or_else(|| match &crop {
                        Some(c) => fetch_knowledge_path(c),
                        None => fetch_knowledge_path(&enc),
                    });
                    if out.is_file() && !force {
                        if let Ok(k) = Knowledge::load(&out) {
                            let current = match &crop {
                                Some(c) => is_current_fetch(&k, c)?,
                                None => is_current_fetch(&k, &enc)?,
                            };
                            if current {
                                eprintln!("mack build: {} is up to date (--force rebuilds)", out.display());
                                return Ok(());
                            }
                        }
                    }
                    eprintln!("mack build: building the fetch knowledge into {}", out.display());
                    let (k, stats) = match &crop {
                        Some(c) => build_and_calibrate_fetch(c, &out, margin)?,
                        None => build_and_calibrate_fetch(&enc, &out, margin)?,
                    };
                    (k, stats, out)
                }
                None => {
                    let out = out.unwrap_or_else(default_knowledge_path);
                    if out.is_file() && !force {
                        if let Ok(k) = Knowledge::load(&out) {
                            if is_current(&k, &enc)? {
                                eprintln!("mack build: {} is up to date (--force rebuilds)", out.display());
                                return Ok(());
                            }
                        }
                    }
                    let (k, stats) = build_default(&enc, &SlidingWindows::default(), &out)?;
                    (k, stats, out)
                }
                Some(boxes) => {
                    let (Some(classes), Some(images), Some(out)) = (classes, images, out) else {
                        bail!("--boxes needs --classes, --images and --out");
                    };
                    let vocabulary = match synonyms {
                        Some(s) => Vocabulary::load(&s)?,
                        None => Vocabulary::default(),
                    };
                    let cfg = BuildConfig {
                        boxes,
                        classes,
                        images,
                        categories,
                        only_images: Default::default(),
                        vocabulary,
                        crop_views: !no_crop_views,
                        skip_group_of: false,
                        center: false,
                        progress_every: 50,
                    };
                    let (mut k, stats) = build(&enc, &cfg)?;
                    if let (Some(cb), Some(ci)) = (calib_boxes, calib_images) {
                        let labels = read_boxes(&cb)?;
                        let proposer = SlidingWindows::default();
                        let s = {
                            let m = Matcher::new(&enc, &proposer, &k, MatchConfig::default())?;
                            sample(&m, &ci, &labels)?
                        };
                        calibrate(&mut k, margin, &s.s_max);
                    }
                    k.save(&out)?;
                    (k, stats, out)
                }
            };
            let secs = t.elapsed().as_secs_f64();
            if json {
                println!(
                    "{}",
                    json!({"out": out, "images": stats.images, "boxes": stats.boxes, "skipped": stats.skipped,
                        "words": stats.per_word.iter().map(|(w, r, i)| json!({"word": w, "regions": r, "images": i})).collect::<Vec<_>>(),
                        "mean_regions": stats.mean_regions, "max_regions": stats.max_regions, "min_regions": stats.min_regions,
                        "seconds": secs})
                );
            } else {
                println!("{:<14} {:>8} {:>7} {:>8} {:>7}", "word", "regions", "images", "a_s_max", "delta");
                for e in &k.entries {
                    println!("{:<14} {:>8} {:>7} {:>8.3} {:>7.3}", e.name, e.regions, e.images, e.a_s_max, e.delta);
                }
                println!(
                    "{} words from {} boxes in {} images ({} skipped); regions per word mean {:.1}, max {}, min {}; {:.1} s → {}",
                    k.entries.len(),
                    stats.boxes,
                    stats.images,
                    stats.skipped,
                    stats.mean_regions,
                    stats.max_regions,
                    stats.min_regions,
                    secs,
                    out.display()
                );
            }
            Ok(())
        }
        MackCommand::Query { knowledge, image, word, crop, no_crop, png, zoom, json } => {
            let enc = encoder()?;
            let k = load_knowledge(&enc, &knowledge)?;
            let proposer = SlidingWindows::default();
            let cfg = MatchConfig { crop_all: crop, no_crop, ..Default::default() };
            let m = Matcher::new(&enc, &proposer, &k, cfg)?;
            let entry = k.lookup(&word)?;
            let image = match image {
                Some(p) => p,
                None => default_photo(&entry.label)?,
            };
            let img = open_rgb(&image)?;
            let t = Instant::now();
            let r = m.match_word(&word, &img)?;
            let millis = t.elapsed().as_secs_f64() * 1e3;
            if let Some(p) = &png {
                draw_overlay(&img, &r, p)?;
            }
            let z = if zoom { Some(m.zoom(&word, &img, r.best)?) } else { None };
            if json {
                println!(
                    "{}",
                    json!({"word": r.word, "image": image, "s_max": r.s_max, "delta": r.delta, "matched": r.matched,
                        "box": r.best, "cropped": m.crops_for(entry), "millis": millis, "zoom": z})
                );
            } else {
                println!(
                    "{} in {}: S_max {:.3}, δ {:.3} → {}; box [{:.0}, {:.0}, {:.0}, {:.0}]{} in {:.0} ms",
                    r.word,
                    image.display(),
                    r.s_max,
                    r.delta,
                    if r.matched { "matched" } else { "not matched" },
                    r.best[0],
                    r.best[1],
                    r.best[2],
                    r.best[3],
                    if m.crops_for(entry) { " (crop-then-match)" } else { "" },
                    millis
                );
                if let Some(z) = &z {
                    let rival = z.rival.as_ref().map_or("none".to_string(), |(w, s)| format!("'{w}' {s:.3}"));
                    println!(
                        "closer look: box [{:.0}, {:.0}, {:.0}, {:.0}], {} {:.3} (fit {:.3}), best other word {rival} → {}",
                        z.bbox[0],
                        z.bbox[1],
                        z.bbox[2],
                        z.bbox[3],
                        z.word,
                        z.score,
                        z.fit,
                        if z.confirmed(ferrobase::fetch::FetchConfig::default().lookalike_ratio) { "confirmed" } else { "rejected" }
                    );
                }
            }
            Ok(())
        }
        MackCommand::Eval { knowledge, images, labels, crop, encoder: which, json } => {
            let (images, labels) = match (images, labels) {
                (Some(i), Some(l)) => (i, read_boxes(&l)?),
                (None, None) => {
                    let set = ShippedSet::locate()?;
                    (set.photos.clone(), set.eval_labels()?)
                }
                _ => bail!("give both --images and --labels, or neither for the shipped set"),
            };
            let cfg = MatchConfig { crop_all: crop, no_crop: !crop, ..Default::default() };
            let t = Instant::now();
            let (k, s) = if which == "crop" {
                let enc = crop_encoder()?;
                let k = match &knowledge {
                    Some(p) => Knowledge::load(p)?,
                    None => default_crop_knowledge(&enc)?,
                };
                let proposer = crop_eval_windows();
                let s = sample(&Matcher::new(&enc, &proposer, &k, cfg)?, &images, &labels)?;
                (k, s)
            } else {
                let enc = encoder()?;
                let k = load_knowledge(&enc, &knowledge)?;
                let proposer = SlidingWindows::default();
                let s = sample(&Matcher::new(&enc, &proposer, &k, cfg)?, &images, &labels)?;
                (k, s)
            };
            let table = rows(&k, &s);
            print_table(&table, crop, json, t.elapsed().as_secs_f64());
            Ok(())
        }
    }
}

fn default_photo(label: &str) -> Result<PathBuf> {
    let set = ShippedSet::locate()?;
    let labels = set.eval_labels()?;
    let Some(r) = labels.iter().find(|r| r.label == label) else {
        bail!("no evaluation photo is labelled with {label}; give --image");
    };
    ferrobase::mack::find_image(&set.photos, &r.image_id)
        .with_context(|| format!("photo {} missing from {}", r.image_id, set.photos.display()))
}

fn print_table(rows: &[EvalRow], crop: bool, json: bool, secs: f64) {
    if json {
        println!("{}", serde_json::to_string(&rows).unwrap_or_default());
        return;
    }
    println!(
        "Test category    n  A@S_max    R@1    R@3    R@5  delta  S_M=1  R@100{}",
        if crop { "  (crop-then-match)" } else { "" }
    );
    for r in rows {
        println!(
            "{:<14} {:>3}  {:>7.3}  {:>5.1}%  {:>5.1}%  {:>5.1}%  {:>5.3}  {:>4.0}%  {:>4.0}%",
            r.word,
            r.n,
            r.a_s_max,
            100.0 * r.r1,
            100.0 * r.r3,
            100.0 * r.r5,
            r.delta,
            100.0 * r.matched,
            100.0 * r.r_all
        );
    }
    let n: usize = rows.iter().map(|r| r.n).sum();
    let w = |f: fn(&EvalRow) -> f32| rows.iter().map(|r| f(r) * r.n as f32).sum::<f32>() / n.max(1) as f32;
    println!(
        "{:<14} {:>3}  {:>7.3}  {:>5.1}%  {:>5.1}%  {:>5.1}%                {:>5.0}%  ({:.1} s)",
        "all",
        n,
        w(|r| r.a_s_max),
        100.0 * w(|r| r.r1),
        100.0 * w(|r| r.r3),
        100.0 * w(|r| r.r5),
        100.0 * w(|r| r.r_all),
        secs
    );
}

fn draw_overlay(img: &image::RgbImage, r: &ferrobase::mack::MatchResult, path: &Path) -> Result<()> {
    let mut out = img.clone();
    for (i, s) in r.regions.iter().take(5).enumerate().rev() {
        let color = if i == 0 { [255, 40, 40] } else { [255, 210, 0] };
        let t = if i == 0 { 3 } else { 1 };
        let [x0, y0, x1, y1] = s.bbox.map(|v| v.max(0.0) as u32);
        let (x1, y1) = (x1.min(out.width() - 1), y1.min(out.height() - 1));
        for d in 0..t {
            for x in x0..=x1 {
                for y in [y0 + d, y1.saturating_sub(d)] {
                    if y < out.height() {
                        out.put_pixel(x, y, image::Rgb(color));
                    }
                }
            }
            for y in y0..=y1 {
                for x in [x0 + d, x1.saturating_sub(d)] {
                    if x < out.width() {
                        out.put_pixel(x, y, image::Rgb(color));
                    }
                }
            }
        }
    }
    out.save(path).with_context(|| format!("writing {}", path.display()))
}
