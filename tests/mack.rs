//! MACK retrieval with the real EfficientNet-Lite0 weights on the shipped photos: knowledge
//! building from Open Images-format CSVs, the encoder check, typed errors, and `mack eval` on the
//! shipped evaluation set. Needs the vision cache (`scripts/setup.sh` fetches it).

use ferrobase::mack::{build, open_rgb, BuildConfig, Knowledge, Vocabulary};
use ferrobase::mack::{
    normalise, CnnEncoder, CropEncoder, MackError, MatchConfig, Matcher, RegionEncoder, SlidingWindows,
};
use ferrobase::vision::{default_weights, photos_dir};
use std::process::Command;
use std::sync::OnceLock;

fn enc() -> &'static CnnEncoder {
    static E: OnceLock<CnnEncoder> = OnceLock::new();
    E.get_or_init(|| CnnEncoder::load(&default_weights(), CnnEncoder::DEFAULT_LONG_SIDE).expect("run scripts/setup.sh"))
}

const HEADER: &str =
    "ImageID,Source,LabelName,Confidence,XMin,XMax,YMin,YMax,IsOccluded,IsTruncated,IsGroupOf,IsDepiction,IsInside";

fn tiny_set(dir: &std::path::Path) -> BuildConfig {
    std::fs::write(
        dir.join("boxes.csv"),
        format!(
            "{HEADER}\ncoffee,manual,/m/02p5f1q,1,0.1,0.9,0.05,0.95,0,0,0,0,0\n\
             coffee,manual,/m/02p5f1q,1,0.3,0.7,0.2,0.6,0,0,0,0,0\n\
             orange,manual,/m/0cyhj_,1,0.05,0.95,0.05,0.95,0,0,0,0,0\n\
             orange,manual,/m/ignored,1,0.05,0.95,0.05,0.95,0,0,0,0,0\n"
        ),
    )
    .unwrap();
    std::fs::write(dir.join("classes.csv"), "LabelName,DisplayName\n/m/02p5f1q,Coffee cup\n/m/0cyhj_,Orange\n")
        .unwrap();
    std::fs::write(dir.join("syn.csv"), "DisplayName,Synonyms,Small\nCoffee cup,cup;mug;杯子,1\n").unwrap();
    BuildConfig {
        boxes: dir.join("boxes.csv"),
        classes: dir.join("classes.csv"),
        images: photos_dir(),
        categories: vec![],
        only_images: Default::default(),
        vocabulary: Vocabulary::load(&dir.join("syn.csv")).unwrap(),
        crop_views: false,
        skip_group_of: false,
        center: false,
        progress_every: 0,
    }
}

#[test]
fn built_prototype_is_the_mean_of_the_box_regions() {
    let dir = tempfile::tempdir().unwrap();
    let (k, stats) = build(enc(), &tiny_set(dir.path())).unwrap();
    assert_eq!((stats.images, stats.boxes, stats.skipped), (2, 3, 1));
    let cup = k.lookup("杯子").unwrap();
    assert_eq!((cup.name.as_str(), cup.regions, cup.images, cup.small), ("cup", 2, 1, true));
    assert_eq!(k.lookup("orange").unwrap().regions, 1);
    // eq. 1 by hand: the two boxes' region vectors, averaged and normalised.
    let img = open_rgb(&photos_dir().join("coffee.png")).unwrap();
    let f = enc().encode(&img).unwrap();
    let (w, h) = (img.width() as f32, img.height() as f32);
    let a = f.region([0.1 * w, 0.05 * h, 0.9 * w, 0.95 * h]).unwrap();
    let b = f.region([0.3 * w, 0.2 * h, 0.7 * w, 0.6 * h]).unwrap();
    let mut mean: Vec<f32> = a.iter().zip(&b).map(|(x, y)| (x + y) / 2.0).collect();
    normalise(&mut mean).unwrap();
    let diff = cup.prototype.iter().zip(&mean).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(diff < 1e-5, "prototype differs from the mean by {diff}");
}

#[test]
fn knowledge_from_another_encoder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (mut k, _) = build(enc(), &tiny_set(dir.path())).unwrap();
    let proposer = SlidingWindows::default();
    assert!(Matcher::new(enc(), &proposer, &k, MatchConfig::default()).is_ok());
    k.encoder.version = "v1 weights 0000000000000000 long-side 448".into();
    let err = Matcher::new(enc(), &proposer, &k, MatchConfig::default()).err().unwrap();
    assert!(matches!(err, MackError::EncoderMismatch { .. }), "{err}");
    // Through the command line too.
    let p = dir.path().join("other.json");
    k.save(&p).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ferrobase"))
        .args(["mack", "query", "--knowledge", p.to_str().unwrap(), "--word", "cup", "--image"])
        .arg(photos_dir().join("coffee.png"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("another encoder")
            || String::from_utf8_lossy(&out.stderr).contains("encoder")
    );
    let reloaded = Knowledge::load(&p).unwrap();
    assert_eq!(reloaded, k);
}

fn crop() -> &'static CropEncoder {
    static E: OnceLock<CropEncoder> = OnceLock::new();
    E.get_or_init(|| {
        CropEncoder::load(&default_weights(), CropEncoder::DEFAULT_INPUT, CropEncoder::DEFAULT_CONTEXT)
            .expect("run scripts/setup.sh")
    })
}

#[test]
fn crop_knowledge_is_built_as_queries_are_embedded_and_refused_by_the_other_encoder() {
    let dir = tempfile::tempdir().unwrap();
    let (kc, _) = build(crop(), &tiny_set(dir.path())).unwrap();
    let (kr, _) = build(enc(), &tiny_set(dir.path())).unwrap();
    // The prototype is the mean of the boxes embedded as a query's proposals are (eq. 1).
    let img = open_rgb(&photos_dir().join("coffee.png")).unwrap();
    let (w, h) = (img.width() as f32, img.height() as f32);
    let boxes = [[0.1 * w, 0.05 * h, 0.9 * w, 0.95 * h], [0.3 * w, 0.2 * h, 0.7 * w, 0.6 * h]];
    let v = crop().embed(&img, &boxes).unwrap();
    let mut mean: Vec<f32> = v[0].iter().zip(&v[1]).map(|(x, y)| (x + y) / 2.0).collect();
    normalise(&mut mean).unwrap();
    let cup = kc.lookup("cup").unwrap();
    let diff = cup.prototype.iter().zip(&mean).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(diff < 1e-5, "crop prototype differs from the mean of the crop embeddings by {diff}");
    assert_ne!(kc.encoder, kr.encoder);
    // Knowledge and encoder must agree, both ways.
    let windows = SlidingWindows::coarse();
    assert!(matches!(
        Matcher::new(enc(), &windows, &kc, MatchConfig::default()),
        Err(MackError::EncoderMismatch { .. })
    ));
    assert!(matches!(
        Matcher::new(crop(), &windows, &kr, MatchConfig::default()),
        Err(MackError::EncoderMismatch { .. })
    ));
    // Matching in the crop space: an extra proposal (the annotated box) is scored beside the
    // windows, and the best region is at least as good as that box's own score.
    let m = Matcher::new(crop(), &windows, &kc, MatchConfig::default()).unwrap();
    let r = m.match_word_with("mug", &img, &boxes[..1]).unwrap();
    let own = cup.prototype.iter().zip(&v[0]).map(|(a, b)| a * b).sum::<f32>();
    assert!(r.s_max >= own - 1e-5, "S_max {} below the annotated box's {own}", r.s_max);
    assert!(matches!(m.match_word_with("mug", &img, &[[f32::NAN, 0.0, 9.0, 9.0]]), Err(MackError::BadBox(_))));
}

#[test]
fn bad_input_is_a_typed_error() {
    let dir = tempfile::tempdir().unwrap();
    let (k, _) = build(enc(), &tiny_set(dir.path())).unwrap();
    let proposer = SlidingWindows::default();
    let m = Matcher::new(enc(), &proposer, &k, MatchConfig::default()).unwrap();
    let img = open_rgb(&photos_dir().join("coffee.png")).unwrap();
    match m.match_word("cupp", &img) {
        Err(MackError::UnknownWord { close, .. }) => assert_eq!(close[0], "cup"),
        other => panic!("{other:?}"),
    }
    let junk = dir.path().join("junk.jpg");
    std::fs::write(&junk, b"\xff\xd8\xff\xe0 not really a jpeg").unwrap();
    assert!(matches!(open_rgb(&junk), Err(MackError::BadImage { .. })));
    let empty = dir.path().join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    assert!(matches!(open_rgb(&empty), Err(MackError::BadImage { .. })));
    let tiny = image::RgbImage::new(4, 4);
    assert!(matches!(m.match_word("cup", &tiny), Err(MackError::BadImage { .. })));
    let f = enc().encode(&img).unwrap();
    assert!(matches!(f.region([100.0, 100.0, 100.0, 200.0]), Err(MackError::BadBox(_))));
    // Bad CSV rows name their line.
    let mut cfg = tiny_set(dir.path());
    std::fs::write(&cfg.boxes, format!("{HEADER}\ncoffee,manual,/m/02p5f1q,1,0.9,0.1,0.05,0.95,0,0,0,0,0\n")).unwrap();
    let e = build(enc(), &cfg).unwrap_err().to_string();
    assert!(e.contains("boxes.csv:2") && e.contains("empty box"), "{e}");
    std::fs::write(&cfg.boxes, format!("{HEADER}\nnosuchphoto,manual,/m/02p5f1q,1,0.1,0.9,0.05,0.95,0,0,0,0,0\n"))
        .unwrap();
    assert!(build(enc(), &cfg).unwrap_err().to_string().contains("nosuchphoto"));
    cfg.categories = vec!["Giraffe".into()];
    assert!(build(enc(), &cfg).is_err());
}

#[test]
fn crop_then_match_boxes_lie_in_the_original_image() {
    let dir = tempfile::tempdir().unwrap();
    let (k, _) = build(enc(), &tiny_set(dir.path())).unwrap();
    let proposer = SlidingWindows::default();
    let m = Matcher::new(enc(), &proposer, &k, MatchConfig { crop_all: true, ..Default::default() }).unwrap();
    let img = open_rgb(&photos_dir().join("fruits.jpg")).unwrap();
    let r = m.match_word("orange", &img).unwrap();
    assert!(r.regions.len() <= 100 && !r.regions.is_empty());
    assert!(r.regions.windows(2).all(|w| w[0].score >= w[1].score));
    for s in &r.regions {
        assert!(
            s.bbox[0] >= 0.0
                && s.bbox[1] >= 0.0
                && s.bbox[2] <= img.width() as f32 + 0.01
                && s.bbox[3] <= img.height() as f32 + 0.01
        );
    }
    // Cropping can only add candidate regions: S_max with crops ≥ S_max of the full view alone.
    let single = m.match_views(k.lookup("orange").unwrap(), &img, &[[0, 0, img.width(), img.height()]]).unwrap();
    assert!(r.s_max >= single.s_max - 1e-6);
    assert_eq!(r.matched, r.s_max >= r.delta);
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ferrobase")).args(args).output().unwrap()
}

#[test]
fn mack_eval_runs_on_the_shipped_set() {
    let out = cli(&["mack", "eval", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    // Categories with photos in both splits: at least ball, box, chair, dog, horse, orange, person.
    assert!(rows.len() >= 7, "{rows:?}");
    let (mut n, mut r5) = (0.0, 0.0);
    for r in rows {
        let f = |k: &str| r[k].as_f64().unwrap();
        assert!(r["n"].as_u64().unwrap() >= 1 && r["word"].is_string());
        assert!(f("r1") <= f("r3") && f("r3") <= f("r5") && f("r5") <= f("r_all") && f("r_all") <= 1.0, "{r}");
        assert!(f("a_s_max") > 0.0 && f("a_s_max") <= 1.0);
        // δ was calibrated on this split as A@S_max − 0.1 with crop-then-match for small words, which
        // can only raise S_max over this run's full-view matching.
        assert!(f("delta") >= f("a_s_max") - 0.1 - 1e-4, "δ below A@S_max − 0.1: {r}");
        n += f("n");
        r5 += f("r5") * f("n");
    }
    // A regression floor well under the measured 31 % (chance for one of ~100 regions is ~5 %).
    assert!(r5 / n >= 0.15, "R@5 over all categories {:.3}", r5 / n);
}

#[test]
fn mack_query_finds_a_horse() {
    let out = cli(&["mack", "query", "--word", "horses", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["word"], "horse");
    for k in ["s_max", "delta", "millis"] {
        assert!(v[k].as_f64().unwrap().is_finite(), "{k}");
    }
    assert_eq!(v["matched"].as_bool().unwrap(), v["s_max"].as_f64().unwrap() >= v["delta"].as_f64().unwrap());
    let b: Vec<f32> = v["box"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect();
    // The best box overlaps one of the hand-labelled horses in horses.jpg.
    let labels = ferrobase::mack::read_boxes(std::path::Path::new("data/mack/boxes.csv")).unwrap();
    let img = open_rgb(&photos_dir().join("horses.jpg")).unwrap();
    let best = labels
        .iter()
        .filter(|r| r.image_id == "horses" && r.label == "/m/03k3r")
        .map(|r| {
            ferrobase::mack::iou(
                ferrobase::mack::to_pixels(r.bbox, img.width(), img.height()),
                [b[0], b[1], b[2], b[3]],
            )
        })
        .fold(0.0f32, f32::max);
    assert!(best >= 0.5, "best IoU with a labelled horse {best}");
    let out = cli(&["mack", "query", "--word", "hors", "--json"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("horse"), "{}", String::from_utf8_lossy(&out.stderr));
}
