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

use super::encoder::{cosine, normalise, EncoderInfo, MackError};
use super::openimages::CsvError;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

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

/// The largest knowledge file read: 256 MiB.
pub const MAX_KNOWLEDGE_FILE_BYTES: u64 = 256 << 20;

/// Lower-cases and trims a word; a trailing plural `s`/`es` is kept (synonyms list plurals).
pub fn normalise_word(w: &str) -> String {
    w.trim().to_lowercase()
}

impl Knowledge {
    /// Reads and validates a knowledge file.
    pub fn load(path: &Path) -> Result<Self, MackError> {
        let text = crate::files::read_text_limited(path, MAX_KNOWLEDGE_FILE_BYTES)
            .map_err(|e| MackError::Knowledge(e.to_string()))?;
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
        let mut recs = super::openimages::file_records(path)?;
        let mut words = BTreeMap::new();
        let mut header = true;
        while let Some(r) = recs.next() {
            let (line, f) = r?;
            if std::mem::take(&mut header) {
                continue;
            }
            if f.len() != 3 {
                return Err(recs.width_error(line, &f, "DisplayName,Synonyms,Small expected"));
            }
            let small = match f[2].trim() {
                "1" => true,
                "0" | "" => false,
                other => return Err(recs.error(line, format!("Small '{other}' is not 0 or 1"))),
            };
            let syn: Vec<String> = f[1].split(';').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
            let display = normalise_word(&f[0]);
            let word = syn.first().cloned().map(|w| normalise_word(&w)).unwrap_or_else(|| display.clone());
            words.insert(display, (word, syn, small));
        }
        Ok(Self { words })
    }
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
