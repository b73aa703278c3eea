//! Vision: a legacy PyTorch checkpoint reader, the CNN operations, EfficientNet-Lite0 and the
//! location of the fetched vision data (weights, photos, ImageNet class names).

pub mod efficientnet;
pub mod ops;
pub mod pth;

use std::path::PathBuf;

/// The cache directory `scripts/fetch_vision.sh` fills: `$FERROBASE_CACHE`, else
/// `$XDG_CACHE_HOME/ferrobase`, else `$HOME/.cache/ferrobase`; vision data under `vision/`.
pub fn vision_dir() -> PathBuf {
    let base = if let Some(d) = std::env::var_os("FERROBASE_CACHE") {
        PathBuf::from(d)
    } else if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        PathBuf::from(d).join("ferrobase")
    } else {
        PathBuf::from(std::env::var_os("HOME").unwrap_or_else(|| ".".into())).join(".cache/ferrobase")
    };
    base.join("vision")
}

/// The EfficientNet-Lite0 checkpoint in the cache.
pub fn default_weights() -> PathBuf {
    vision_dir().join("efficientnet-lite0.pth")
}

/// The shipped evaluation photos in the cache.
pub fn photos_dir() -> PathBuf {
    vision_dir().join("photos")
}

/// ImageNet-1k class names in the model's index order (from the cache's `imagenet_classes.tsv`);
/// empty when the file is missing.
pub fn imagenet_classes() -> Vec<String> {
    std::fs::read_to_string(vision_dir().join("imagenet_classes.tsv"))
        .map(|s| s.lines().map(|l| l.split('\t').nth(1).unwrap_or(l).to_string()).collect())
        .unwrap_or_default()
}
