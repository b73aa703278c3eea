//! Whole-file reads with a size limit: a file larger than its reader's limit is refused before it
//! is read into memory, with a typed error naming the file, its size and the limit. The limit is
//! also enforced while reading, so a file that grows after its size was checked cannot get past it.

use std::io::Read;
use std::path::{Path, PathBuf};

/// The limit for YAML and other text files a person writes (map YAML, costmap parameters,
/// world files): 16 MiB.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;

/// Why a file could not be read whole.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file could not be opened or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is larger than its reader accepts.
    #[error("{}: the file has {size} bytes, more than the {max} bytes accepted", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size in bytes (at least; a file still growing may be larger).
        size: u64,
        /// The largest size accepted.
        max: u64,
    },
}

/// The bytes of `path`, if it has at most `max` bytes.
pub fn read_limited(path: &Path, max: u64) -> Result<Vec<u8>, FileError> {
    let io = |source| FileError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::open(path).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    if size > max {
        return Err(FileError::TooLarge { path: path.to_path_buf(), size, max });
    }
    let mut buf = Vec::with_capacity(size as usize);
    file.take(max.saturating_add(1)).read_to_end(&mut buf).map_err(io)?;
    if buf.len() as u64 > max {
        return Err(FileError::TooLarge { path: path.to_path_buf(), size: buf.len() as u64, max });
    }
    Ok(buf)
}

/// The text of `path` (UTF-8), if it has at most `max` bytes.
pub fn read_text_limited(path: &Path, max: u64) -> Result<String, FileError> {
    let bytes = read_limited(path, max)?;
    String::from_utf8(bytes).map_err(|e| FileError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, e.utf8_error()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_over_the_limit_is_refused_naming_it_and_both_sizes() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.yaml");
        std::fs::write(&p, vec![b'#'; 101]).unwrap();
        match read_text_limited(&p, 100) {
            Err(e @ FileError::TooLarge { size: 101, max: 100, .. }) => {
                let text = e.to_string();
                assert!(text.contains("big.yaml") && text.contains("101") && text.contains("100"), "{text}");
            }
            other => panic!("expected TooLarge, got {other:?}"),
        }
        assert_eq!(read_limited(&p, 101).unwrap().len(), 101);
        assert!(matches!(read_limited(&dir.path().join("absent"), 100), Err(FileError::Io { .. })));
    }
}
