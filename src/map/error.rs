//! The typed errors of map loading and saving; each names the file and, where it applies, the key.

use std::path::PathBuf;

/// Why a map could not be loaded or saved.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The YAML could not be parsed at all.
    #[error("{}: not valid YAML: {reason}", path.display())]
    Yaml {
        /// The YAML file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// A required key is absent.
    #[error("{}: the map does not contain the required key `{key}`", path.display())]
    MissingKey {
        /// The YAML file.
        path: PathBuf,
        /// The key.
        key: &'static str,
    },
    /// A key is present but its value is wrong.
    #[error("{}: key `{key}` is invalid: {reason}", path.display())]
    InvalidKey {
        /// The YAML file.
        path: PathBuf,
        /// The key.
        key: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The image file is not a readable 8-bit PGM or PNG.
    #[error("{}: bad image: {reason}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The image is 16 bits per channel; map_server reads 8-bit images only.
    #[error("{}: 16-bit images are not supported (map_server reads 8-bit gray, gray+alpha, RGB or RGBA)", path.display())]
    SixteenBit {
        /// The image file.
        path: PathBuf,
    },
    /// The image ends before all its pixels.
    #[error("{}: image is truncated: expected {expected} bytes of pixel data, found {found}", path.display())]
    Truncated {
        /// The image file.
        path: PathBuf,
        /// Bytes the header promises.
        expected: usize,
        /// Bytes present.
        found: usize,
    },
    /// The image's size is zero or absurd; refused before anything is allocated.
    #[error("{}: image size {width}x{height} is refused (must be non-empty and at most {max} cells)", path.display())]
    BadSize {
        /// The image file.
        path: PathBuf,
        /// Width in pixels.
        width: u64,
        /// Height in pixels.
        height: u64,
        /// The largest accepted number of cells.
        max: u64,
    },
    /// The file is larger than map loading accepts.
    #[error("{}: the file has {size} bytes, more than the {max} bytes accepted", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size in bytes.
        size: u64,
        /// The largest size accepted.
        max: u64,
    },
}

impl From<crate::files::FileError> for MapError {
    fn from(e: crate::files::FileError) -> Self {
        use crate::files::FileError;
        match e {
            FileError::Io { path, source } => MapError::Io { path, source },
            FileError::TooLarge { path, size, max } => MapError::TooLarge { path, size, max },
        }
    }
}
