//! The map YAML as `map_server` reads it: `image`, `resolution`, `origin`, `negate`,
//! `occupied_thresh`, `free_thresh` required; `mode` optional (`trinary` by default).

use super::MapError;
use crate::params::{describe, Value};
use std::path::{Path, PathBuf};

/// How image values become occupancy values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// 100 above `occupied_thresh`, 0 below `free_thresh`, −1 between (default).
    #[default]
    Trinary,
    /// Like trinary, but values between the thresholds scale linearly to 1..99; transparent
    /// pixels (alpha 0) are unknown.
    Scale,
    /// The pixel value is copied as it is.
    Raw,
}

/// Validated map metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct MapMetadata {
    /// The image file, resolved relative to the YAML's folder when the YAML gives a relative path.
    pub image: PathBuf,
    /// Metres per pixel, > 0 (as written; the grid keeps it as float32).
    pub resolution: f64,
    /// `[x, y, yaw]` of the lower-left pixel.
    pub origin: [f64; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy probability above which a cell is occupied, in [0, 1].
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free, in [0, 1], below `occupied_thresh`.
    pub free_thresh: f64,
    /// Conversion mode (default: trinary).
    pub mode: MapMode,
}

fn number(path: &Path, doc: &Value, key: &'static str) -> Result<f64, MapError> {
    let v = doc.get(key).ok_or(MapError::MissingKey { path: path.to_path_buf(), key })?;
    let invalid = |reason: String| MapError::InvalidKey { path: path.to_path_buf(), key, reason };
    let x = v.as_f64().ok_or_else(|| invalid(format!("expected a number, found {}", describe(v))))?;
    if !x.is_finite() {
        return Err(invalid(format!("{x} is not finite")));
    }
    Ok(x)
}

impl MapMetadata {
    /// Reads and validates a map YAML file.
    pub fn from_file(path: &Path) -> Result<Self, MapError> {
        let text = crate::files::read_text_limited(path, crate::files::MAX_TEXT_FILE_BYTES)?;
        Self::from_str(path, &text)
    }

    /// Parses and validates YAML text; `path` names the file in errors and anchors a relative image.
    pub fn from_str(path: &Path, text: &str) -> Result<Self, MapError> {
        let doc: Value = crate::params::from_str(text)
            .map_err(|e| MapError::Yaml { path: path.to_path_buf(), reason: e.to_string() })?;
        if !doc.is_mapping() {
            return Err(MapError::Yaml { path: path.to_path_buf(), reason: "the top level must be a mapping".into() });
        }
        let invalid =
            |key: &'static str, reason: String| MapError::InvalidKey { path: path.to_path_buf(), key, reason };

        let image = match doc.get("image") {
            None => return Err(MapError::MissingKey { path: path.to_path_buf(), key: "image" }),
            Some(Value::String(s)) if s.is_empty() => return Err(invalid("image", "must not be empty".into())),
            Some(Value::String(s)) => {
                let p = PathBuf::from(s);
                if p.is_absolute() {
                    p
                } else {
                    path.parent().unwrap_or(Path::new("")).join(p)
                }
            }
            Some(v) => return Err(invalid("image", format!("expected a file name, found {}", describe(v)))),
        };

        let resolution = number(path, &doc, "resolution")?;
        if resolution <= 0.0 {
            return Err(invalid("resolution", format!("must be > 0, got {resolution}")));
        }

        let origin = match doc.get("origin") {
            None => return Err(MapError::MissingKey { path: path.to_path_buf(), key: "origin" }),
            Some(Value::Sequence(s)) if s.len() == 3 => {
                let mut o = [0.0; 3];
                for (i, v) in s.iter().enumerate() {
                    o[i] = v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                        invalid("origin", format!("element {i} is {}, not a finite number", describe(v)))
                    })?;
                }
                o
            }
            Some(v) => return Err(invalid("origin", format!("expected [x, y, yaw], found {}", describe(v)))),
        };

        let negate = match doc.get("negate") {
            None => return Err(MapError::MissingKey { path: path.to_path_buf(), key: "negate" }),
            Some(Value::Bool(b)) => *b,
            Some(v) => match v.as_i64() {
                Some(0) => false,
                Some(1) => true,
                _ => return Err(invalid("negate", format!("expected 0 or 1, found {}", describe(v)))),
            },
        };

        let occupied_thresh = number(path, &doc, "occupied_thresh")?;
        let free_thresh = number(path, &doc, "free_thresh")?;
        for (key, t) in [("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)] {
            if !(0.0..=1.0).contains(&t) {
                return Err(invalid(key, format!("must be within [0, 1], got {t}")));
            }
        }
        if free_thresh >= occupied_thresh {
            return Err(invalid(
                "free_thresh",
                format!("must be below occupied_thresh ({occupied_thresh}), got {free_thresh}"),
            ));
        }

        let mode = match doc.get("mode") {
            None => MapMode::Trinary,
            Some(Value::String(s)) => match s.as_str() {
                "trinary" => MapMode::Trinary,
                "scale" => MapMode::Scale,
                "raw" => MapMode::Raw,
                other => return Err(invalid("mode", format!("expected trinary, scale or raw, found {other:?}"))),
            },
            Some(v) => return Err(invalid("mode", format!("expected trinary, scale or raw, found {}", describe(v)))),
        };

        Ok(Self { image, resolution, origin, negate, occupied_thresh, free_thresh, mode })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    fn parse(text: &str) -> Result<MapMetadata, MapError> {
        MapMetadata::from_str(Path::new("/maps/test.yaml"), text)
    }

    #[test]
    fn good_yaml_parses_and_resolves_image() {
        let m = parse(GOOD).unwrap();
        assert_eq!(m.image, PathBuf::from("/maps/m.pgm"));
        assert_eq!(m.origin, [-1.0, -2.0, 0.0]);
        assert_eq!(m.mode, MapMode::Trinary);
        assert!(!m.negate);
        let abs = parse(&GOOD.replace("m.pgm", "/abs/m.pgm")).unwrap();
        assert_eq!(abs.image, PathBuf::from("/abs/m.pgm"));
    }

    fn key_of(e: MapError) -> &'static str {
        match e {
            MapError::MissingKey { key, .. } | MapError::InvalidKey { key, .. } => key,
            other => panic!("unexpected error {other}"),
        }
    }

    #[test]
    fn every_missing_key_is_named() {
        for key in ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"] {
            let text: String = GOOD.lines().filter(|l| !l.starts_with(key)).map(|l| format!("{l}\n")).collect();
            let e = parse(&text).unwrap_err();
            assert!(matches!(e, MapError::MissingKey { .. }), "{key}: {e}");
            assert!(e.to_string().contains(key) && e.to_string().contains("/maps/test.yaml"));
            assert_eq!(key_of(e), key);
        }
    }

    #[test]
    fn bad_values_are_named() {
        let cases = [
            ("resolution: 0.05", "resolution: abc", "resolution"),
            ("resolution: 0.05", "resolution: 0", "resolution"),
            ("resolution: 0.05", "resolution: -0.1", "resolution"),
            ("occupied_thresh: 0.65", "occupied_thresh: 1.5", "occupied_thresh"),
            ("free_thresh: 0.196", "free_thresh: -0.1", "free_thresh"),
            ("free_thresh: 0.196", "free_thresh: 0.7", "free_thresh"),
            ("free_thresh: 0.196", "free_thresh: 0.65", "free_thresh"),
            ("origin: [-1.0, -2.0, 0.0]", "origin: [1.0, 2.0]", "origin"),
            ("origin: [-1.0, -2.0, 0.0]", "origin: [1.0, x, 0]", "origin"),
            ("negate: 0", "negate: 2", "negate"),
            ("image: m.pgm", "image: ''", "image"),
        ];
        for (from, to, key) in cases {
            let e = parse(&GOOD.replace(from, to)).unwrap_err();
            assert_eq!(key_of(e), key, "{to}");
        }
        let e = parse(&format!("{GOOD}mode: fancy\n")).unwrap_err();
        assert_eq!(key_of(e), "mode");
        assert!(matches!(parse("image: [unclosed"), Err(MapError::Yaml { .. })));
        assert!(matches!(parse("- 1\n- 2\n"), Err(MapError::Yaml { .. })));
    }

    #[test]
    fn modes_and_negate_forms() {
        assert_eq!(parse(&format!("{GOOD}mode: scale\n")).unwrap().mode, MapMode::Scale);
        assert_eq!(parse(&format!("{GOOD}mode: raw\n")).unwrap().mode, MapMode::Raw);
        assert!(parse(&GOOD.replace("negate: 0", "negate: 1")).unwrap().negate);
        assert!(parse(&GOOD.replace("negate: 0", "negate: true")).unwrap().negate);
    }
}
