//! The Rust EfficientNet-Lite0 against PyTorch's outputs for the same checkpoint
//! (tests/data/effnet_lite0_reference.json, written by running the `efficientnet-lite-pytorch`
//! model on the same weights), the legacy checkpoint reader, and ImageNet top-1 on real photos.
//! Needs the vision cache (`scripts/setup.sh` fetches it).

use ferrobase::vision::efficientnet::{preprocess, top_k, EfficientNetLite0, ModelError};
use ferrobase::vision::ops::FeatureMap;
use ferrobase::vision::pth::{load_legacy_pth, parse_legacy_pth, PthError};
use ferrobase::vision::{default_weights, imagenet_classes, photos_dir};
use std::sync::OnceLock;

fn model() -> &'static EfficientNetLite0 {
    static M: OnceLock<EfficientNetLite0> = OnceLock::new();
    M.get_or_init(|| {
        EfficientNetLite0::load(&default_weights())
            .unwrap_or_else(|e| panic!("{e} (run scripts/setup.sh to fetch the weights)"))
    })
}

fn reference() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string("tests/data/effnet_lite0_reference.json").unwrap()).unwrap()
}

/// The reference input: x[c, h, w] = (((c·7 + h·13 + w·29) mod 255) − 127) / 128, stored HWC.
fn pattern(h: usize, w: usize) -> FeatureMap {
    let mut data = vec![0.0; h * w * 3];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                data[(y * w + x) * 3 + c] = (((c * 7 + y * 13 + x * 29) % 255) as f32 - 127.0) / 128.0;
            }
        }
    }
    FeatureMap { h, w, c: 3, data }
}

#[test]
fn legacy_checkpoint_reads_every_tensor() {
    let t = load_legacy_pth(&default_weights()).unwrap();
    assert_eq!(t.len(), 296);
    assert_eq!(t["_conv_stem.weight"].shape, vec![32, 3, 3, 3]);
    assert_eq!(t["_conv_head.weight"].shape, vec![1280, 320, 1, 1]);
    assert_eq!(t["_fc.weight"].shape, vec![1000, 1280]);
    // 4,694,073 elements in all: weights, batch-norm statistics and the 49 step counters.
    let elements: usize = t.values().map(|v| v.numel()).sum();
    assert_eq!(elements, 4_694_073);
    assert_eq!(t.keys().filter(|k| k.ends_with("num_batches_tracked")).count(), 49);
    assert!(t["_bn0.num_batches_tracked"].f32s().is_none(), "a LongStorage tensor");
}

#[test]
fn truncated_or_foreign_checkpoints_are_typed_errors() {
    let buf = std::fs::read(default_weights()).unwrap();
    for cut in [0, 10, 20, 5_000, 47_000, 60_000, buf.len() - 1] {
        let err = parse_legacy_pth(&buf[..cut]).unwrap_err();
        assert!(
            matches!(err, PthError::NotLegacy(_) | PthError::Pickle { .. } | PthError::Storage { .. }),
            "cut at {cut}: {err}"
        );
    }
    assert!(matches!(parse_legacy_pth(b"PK\x03\x04rest"), Err(PthError::NotLegacy(_))));
    // A storage claiming more elements than the file holds is refused before allocating.
    let mut bad = buf.clone();
    // The pickles end at byte 47176 of this (checksummed) file; the first storage's count follows.
    assert_eq!(u64::from_le_bytes(bad[47176..47184].try_into().unwrap()), 1152);
    bad[47176..47184].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(parse_legacy_pth(&bad), Err(PthError::Storage { .. })));
    // A state dict with a parameter missing is refused by the model builder.
    let mut t = load_legacy_pth(&default_weights()).unwrap();
    t.remove("_blocks.7._depthwise_conv.weight");
    assert!(matches!(EfficientNetLite0::from_state_dict(t), Err(ModelError::Missing(n)) if n.contains("_blocks.7")));
}

#[test]
fn logits_and_features_match_pytorch() {
    let r = reference();
    for case in r["cases"].as_array().unwrap() {
        let (h, w) = (case["h"].as_u64().unwrap() as usize, case["w"].as_u64().unwrap() as usize);
        let x = pattern(h, w);
        let f = model().features_of_input(&x);
        let shape: Vec<usize> =
            case["features_shape"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
        assert_eq!((f.c, f.h, f.w), (shape[1], shape[2], shape[3]));
        let mean = f.data.iter().map(|&v| v as f64).sum::<f64>() / f.data.len() as f64;
        assert!((mean - case["features_mean"].as_f64().unwrap()).abs() < 1e-4, "{h}x{w} mean {mean}");
        for pair in case["extra_features_first8_nonzero_at_00"].as_array().unwrap() {
            let (c, v) = (pair[0].as_u64().unwrap() as usize, pair[1].as_f64().unwrap() as f32);
            assert!((f.at(0, 0)[c] - v).abs() < 2e-3, "{h}x{w} feature ({c}) {} vs {v}", f.at(0, 0)[c]);
        }
        let logits = model().logits_of_input(&x);
        for pair in case["top10"].as_array().unwrap() {
            let (i, v) = (pair[0].as_u64().unwrap() as usize, pair[1].as_f64().unwrap() as f32);
            assert!((logits[i] - v).abs() < 2e-3, "{h}x{w} logit {i}: {} vs {v}", logits[i]);
        }
        for (k, v) in case["logits_at"].as_object().unwrap() {
            let i: usize = k.parse().unwrap();
            assert!((logits[i] - v.as_f64().unwrap() as f32).abs() < 2e-3, "{h}x{w} logit {i}");
        }
        assert_eq!(top_k(&logits, 1)[0], case["top10"][0][0].as_u64().unwrap() as usize);
    }
}

#[test]
fn imagenet_top1_is_right_on_real_photos() {
    let classes = imagenet_classes();
    assert_eq!(classes.len(), 1000, "imagenet_classes.tsv missing: run scripts/setup.sh");
    // Photo → the ImageNet classes that are a right answer for it.
    let cases: [(&str, &[usize]); 6] = [
        ("coffee.png", &[504, 967, 968]),                        // coffee mug, espresso, cup
        ("chelsea.png", &[281, 282, 283, 284, 285]),             // the domestic cat classes
        ("orange.jpg", &[950]),                                  // orange
        ("apple.jpg", &[948]),                                   // Granny Smith
        ("squirrel_cls.jpg", &[335]),                            // fox squirrel
        ("butterfly.jpg", &[320, 321, 322, 323, 324, 325, 326]), // the butterfly classes
    ];
    for (photo, right) in cases {
        let img = image::open(photos_dir().join(photo)).unwrap().to_rgb8();
        let top = top_k(&model().classify(&img), 1)[0];
        assert!(right.contains(&top), "{photo}: top-1 {top} ({})", classes[top]);
    }
}

#[test]
fn preprocess_normalises_like_the_training_pipeline() {
    let img = image::RgbImage::from_fn(4, 2, |x, _| image::Rgb([x as u8 * 85, 127, 255]));
    let f = preprocess(&img, 4, 2);
    assert_eq!(f.at(0, 0), &[-127.0 / 128.0, 0.0, 1.0]);
    assert_eq!(f.at(1, 3)[0], (255.0 - 127.0) / 128.0);
}

#[test]
fn top1_agrees_with_pytorch_on_the_shipped_photos() {
    // PyTorch's inputs were resized by PIL, ours by the image crate (both bilinear, different
    // antialiasing), so a near-tie may flip; the agreement is counted and reported.
    let r = reference();
    let photos = r["photos_top3"].as_object().unwrap();
    let mut agree = Vec::new();
    let mut differ = Vec::new();
    for (name, top3) in photos {
        let path =
            ["jpg", "png"].iter().map(|e| photos_dir().join(format!("{name}.{e}"))).find(|p| p.is_file()).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        let ours = top_k(&model().classify(&img), 1)[0];
        let theirs = top3[0][0].as_u64().unwrap() as usize;
        if ours == theirs {
            agree.push(name.clone());
        } else {
            differ.push(format!("{name}: {ours} vs {theirs}"));
        }
    }
    eprintln!("top-1 agrees on {}/{}; differs: {differ:?}", agree.len(), photos.len());
    assert!(agree.len() * 10 >= photos.len() * 9, "top-1 agrees on only {}/{}: {differ:?}", agree.len(), photos.len());
}
