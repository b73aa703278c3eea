//! A collected dataset: labelled cell features, written as one JSON header line (format, feature
//! count, provenance, sample count) followed by the samples as little-endian `f32` features and
//! one label byte each (bit 0 hazard known, bit 1 hazard, bit 2 slow known, bit 3 slow).

use super::LearnError;
use crate::perception::traversability::{Provenance, Sample};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

/// The dataset file's format name.
pub const DATASET_FORMAT: &str = "ferrobase-traversability-samples-1";
/// Most samples a dataset file may hold.
pub const MAX_SAMPLES: usize = 4_000_000;

#[derive(Debug, Serialize, Deserialize)]
struct Header {
    format: String,
    features: usize,
    samples: usize,
    provenance: Provenance,
}

/// Labelled samples with where they came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Dataset {
    /// Features per sample.
    pub features: usize,
    /// The samples.
    pub samples: Vec<Sample>,
    /// Where they came from.
    pub provenance: Provenance,
}

fn label_byte(s: &Sample) -> u8 {
    let mut b = 0u8;
    if let Some(h) = s.hazard {
        b |= 1 | (u8::from(h) << 1);
    }
    if let Some(l) = s.slow {
        b |= 4 | (u8::from(l) << 3);
    }
    b
}

impl Dataset {
    /// Writes the file.
    pub fn save(&self, path: &Path) -> Result<(), LearnError> {
        let io = |e: std::io::Error| LearnError::Io { path: path.into(), source: e };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        let header = Header {
            format: DATASET_FORMAT.into(),
            features: self.features,
            samples: self.samples.len(),
            provenance: self.provenance.clone(),
        };
        let line = serde_json::to_string(&header).map_err(|e| io(std::io::Error::other(e)))?;
        writeln!(w, "{line}").map_err(io)?;
        for s in &self.samples {
            for v in s.x.iter().take(self.features) {
                w.write_all(&v.to_le_bytes()).map_err(io)?;
            }
            w.write_all(&[label_byte(s)]).map_err(io)?;
        }
        w.flush().map_err(io)
    }

    /// Reads a file [`Dataset::save`] wrote.
    pub fn load(path: &Path) -> Result<Self, LearnError> {
        let io = |e: std::io::Error| LearnError::Io { path: path.into(), source: e };
        let bad = |reason: String| LearnError::Dataset { path: path.into(), reason };
        let mut r = BufReader::new(std::fs::File::open(path).map_err(io)?);
        let mut line = String::new();
        (&mut r).take(1 << 20).read_line(&mut line).map_err(io)?;
        let h: Header = serde_json::from_str(line.trim_end()).map_err(|e| bad(format!("header: {e}")))?;
        if h.format != DATASET_FORMAT {
            return Err(bad(format!("format {:?}, expected {DATASET_FORMAT:?}", h.format)));
        }
        if h.features == 0 || h.features > 4096 || h.samples > MAX_SAMPLES {
            return Err(bad(format!("{} features × {} samples is out of range", h.features, h.samples)));
        }
        let mut samples = Vec::with_capacity(h.samples);
        let mut buf = vec![0u8; h.features * 4 + 1];
        for i in 0..h.samples {
            r.read_exact(&mut buf).map_err(|e| bad(format!("sample {i} of {}: {e}", h.samples)))?;
            let x: Vec<f32> =
                buf[..h.features * 4].chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
            if x.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("sample {i} has a non-finite feature")));
            }
            let l = buf[h.features * 4];
            let hazard = (l & 1 != 0).then_some(l & 2 != 0);
            let slow = (l & 4 != 0).then_some(l & 8 != 0);
            samples.push(Sample { x, hazard, slow });
        }
        let mut rest = [0u8; 1];
        if r.read(&mut rest).map_err(io)? != 0 {
            return Err(bad(format!("data after the {} samples the header announces", h.samples)));
        }
        Ok(Self { features: h.features, samples, provenance: h.provenance })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_refuses_truncated_or_padded_files() {
        let d = Dataset {
            features: 3,
            samples: vec![
                Sample { x: vec![1.0, -2.0, 0.5], hazard: Some(true), slow: None },
                Sample { x: vec![0.0, 0.25, 9.0], hazard: Some(false), slow: Some(true) },
                Sample { x: vec![3.0, 3.0, 3.0], hazard: None, slow: Some(false) },
            ],
            provenance: Provenance { frames: 7, ..Provenance::default() },
        };
        let dir = std::env::temp_dir().join(format!("ferrobase-dataset-{}", std::process::id()));
        let path = dir.join("d.bin");
        d.save(&path).unwrap();
        assert_eq!(Dataset::load(&path).unwrap(), d);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(matches!(Dataset::load(&path), Err(LearnError::Dataset { .. })));
        let mut padded = bytes.clone();
        padded.push(0);
        std::fs::write(&path, &padded).unwrap();
        assert!(matches!(Dataset::load(&path), Err(LearnError::Dataset { .. })));
        std::fs::write(&path, b"{\"format\":\"other\",\"features\":3,\"samples\":0,\"provenance\":{\"worlds\":[],\"frames\":0,\"samples\":0,\"hazard_samples\":0,\"slow_samples\":0,\"labels\":\"\",\"train_seconds\":0.0}}\n").unwrap();
        assert!(matches!(Dataset::load(&path), Err(LearnError::Dataset { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
