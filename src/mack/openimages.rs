//! Open Images V7 annotation files, read as Open Images publishes them: the box CSV
//! (`ImageID,Source,LabelName,Confidence,XMin,XMax,YMin,YMax,IsOccluded,IsTruncated,IsGroupOf,
//! IsDepiction,IsInside`, coordinates normalised to [0, 1]) and the class-description CSV
//! (`LabelName,DisplayName`, with or without a header). Records are split by the `csv` crate
//! (RFC 4180: quoted fields, doubled quotes, commas and line breaks inside quotes); rows stream from
//! a reader, and a bad row is an error naming its file and line. The other CSVs of the MACK data
//! (stamps, synonyms) are read through [`records`] too.

use std::io::Read;
use std::path::Path;

/// Why an annotation file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CsvError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A row is malformed.
    #[error("{path}:{line}: {what}")]
    Row {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
}

/// The records of a CSV source, each with the 1-based line it starts on. Blank lines are skipped;
/// a leading UTF-8 byte-order mark is dropped; fields are not trimmed; a field with a line break
/// is refused (no field of the MACK data spans lines, so it is an unterminated quote).
pub(crate) struct Records<R: Read> {
    path: String,
    inner: csv::StringRecordsIntoIter<R>,
    first: bool,
}

/// The records of `r`; `path` names the source in errors.
pub(crate) fn records<R: Read>(r: R, path: &str) -> Records<R> {
    let inner = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(r).into_records();
    Records { path: path.into(), inner, first: true }
}

/// The records of the file at `path`.
pub(crate) fn file_records(path: &Path) -> Result<Records<std::fs::File>, CsvError> {
    let p = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|source| CsvError::Io { path: p.clone(), source })?;
    Ok(records(f, &p))
}

impl<R: Read> Records<R> {
    /// An error at `line` of this source.
    pub(crate) fn error(&self, line: usize, what: impl Into<String>) -> CsvError {
        CsvError::Row { path: self.path.clone(), line, what: what.into() }
    }

    /// A record of the wrong width: `want` describes the expected fields.
    pub(crate) fn width_error(&self, line: usize, rec: &[String], want: &str) -> CsvError {
        self.error(line, format!("{} fields, {want}", rec.len()))
    }
}

impl<R: Read> Iterator for Records<R> {
    type Item = Result<(usize, Vec<String>), CsvError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let rec = match self.inner.next()? {
                Ok(r) => r,
                Err(e) => {
                    let line = e.position().map_or(0, |p| p.line() as usize);
                    return Some(Err(match e.into_kind() {
                        csv::ErrorKind::Io(source) => CsvError::Io { path: self.path.clone(), source },
                        csv::ErrorKind::Utf8 { .. } => self.error(line, "not UTF-8"),
                        other => self.error(line, format!("{other:?}")),
                    }));
                }
            };
            let line = rec.position().map_or(0, |p| p.line() as usize);
            let mut f: Vec<String> = rec.iter().map(str::to_string).collect();
            if std::mem::take(&mut self.first) {
                if let Some(s) = f.first_mut() {
                    *s = s.trim_start_matches('\u{feff}').to_string();
                }
            }
            if f.iter().all(|s| s.trim().is_empty()) {
                continue;
            }
            if f.iter().any(|s| s.contains(['\n', '\r'])) {
                // No field of these files spans lines: such a field is an unterminated quote that
                // the reader ran on to the end of the file (or to the next quote).
                return Some(Err(self.error(line, "unterminated quoted field (a line break inside quotes)")));
            }
            return Some(Ok((line, f)));
        }
    }
}

/// One box annotation.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxRow {
    /// Image id (the file name without extension).
    pub image_id: String,
    /// Class MID, e.g. `/m/014j1m`.
    pub label: String,
    /// Normalised box `[xmin, ymin, xmax, ymax]`.
    pub bbox: [f32; 4],
    /// IsGroupOf.
    pub group_of: bool,
    /// The 1-based line it came from.
    pub line: usize,
}

/// Streams the rows of a box CSV; the header names the columns (any order, extra columns allowed).
pub struct BoxReader<R: Read> {
    records: Records<R>,
    cols: [usize; 7],
    width: usize,
}

impl BoxReader<std::fs::File> {
    /// Opens a box CSV file.
    pub fn open(path: &Path) -> Result<Self, CsvError> {
        Self::from_records(file_records(path)?)
    }
}

impl<R: Read> BoxReader<R> {
    /// Reads the header from `r`; `path` names the source in errors.
    pub fn new(r: R, path: &str) -> Result<Self, CsvError> {
        Self::from_records(records(r, path))
    }

    fn from_records(mut records: Records<R>) -> Result<Self, CsvError> {
        let names = match records.next() {
            Some(h) => h?.1,
            None => return Err(records.error(1, "empty file, no header")),
        };
        if names.iter().any(|f| f.contains('\n')) {
            return Err(records.error(1, "unterminated quote in header"));
        }
        let need = ["ImageID", "LabelName", "XMin", "XMax", "YMin", "YMax", "IsGroupOf"];
        let mut cols = [0; 7];
        for (k, n) in need.iter().enumerate() {
            cols[k] = names.iter().position(|h| h.trim() == *n).ok_or_else(|| {
                records.error(1, format!("header has no {n} column (Open Images box layout expected)"))
            })?;
        }
        Ok(Self { records, cols, width: names.len() })
    }

    fn parse(&self, line: usize, f: &[String]) -> Result<BoxRow, CsvError> {
        let err = |what: String| self.records.error(line, what);
        if f.len() != self.width {
            return Err(self.records.width_error(line, f, &format!("the header has {}", self.width)));
        }
        let num = |k: usize, name: &str| -> Result<f32, CsvError> {
            let s = f[self.cols[k]].trim();
            let v: f32 = s.parse().map_err(|_| err(format!("{name} '{s}' is not a number")))?;
            if !(0.0..=1.0).contains(&v) {
                return Err(err(format!("{name} {v} is outside [0, 1]")));
            }
            Ok(v)
        };
        let (x0, x1, y0, y1) = (num(2, "XMin")?, num(3, "XMax")?, num(4, "YMin")?, num(5, "YMax")?);
        if x1 <= x0 || y1 <= y0 {
            return Err(err(format!("empty box: x {x0}..{x1}, y {y0}..{y1}")));
        }
        let image_id = f[self.cols[0]].trim().to_string();
        let label = f[self.cols[1]].trim().to_string();
        if image_id.is_empty() || label.is_empty() {
            return Err(err("empty ImageID or LabelName".into()));
        }
        let group_of = match f[self.cols[6]].trim() {
            "1" => true,
            "0" | "-1" | "" => false,
            other => return Err(err(format!("IsGroupOf '{other}' is not 0, 1 or -1"))),
        };
        Ok(BoxRow { image_id, label, bbox: [x0, y0, x1, y1], group_of, line })
    }
}

impl<R: Read> Iterator for BoxReader<R> {
    type Item = Result<BoxRow, CsvError>;

    fn next(&mut self) -> Option<Self::Item> {
        Some(self.records.next()?.and_then(|(line, f)| self.parse(line, &f)))
    }
}

/// Reads a class-description CSV into `(LabelName, DisplayName)` pairs; a first row
/// `LabelName,DisplayName` is a header and skipped.
pub fn read_class_descriptions(path: &Path) -> Result<Vec<(String, String)>, CsvError> {
    class_descriptions(file_records(path)?)
}

fn class_descriptions<R: Read>(mut recs: Records<R>) -> Result<Vec<(String, String)>, CsvError> {
    let mut out = Vec::new();
    let mut first = true;
    while let Some(r) = recs.next() {
        let (line, f) = r?;
        if f.len() != 2 {
            return Err(recs.width_error(line, &f, "LabelName,DisplayName expected"));
        }
        if std::mem::take(&mut first) && f[0] == "LabelName" {
            continue;
        }
        if f[0].trim().is_empty() || f[1].trim().is_empty() {
            return Err(recs.error(line, "empty LabelName or DisplayName"));
        }
        out.push((f[0].trim().to_string(), f[1].trim().to_string()));
    }
    Ok(out)
}

/// Reads every row of a box CSV (small files: labels of an evaluation set).
pub fn read_boxes(path: &Path) -> Result<Vec<BoxRow>, CsvError> {
    BoxReader::open(path)?.collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_class_descriptions(text: &str, path: &str) -> Result<Vec<(String, String)>, CsvError> {
        class_descriptions(records(text.as_bytes(), path))
    }

    const HEADER: &str =
        "ImageID,Source,LabelName,Confidence,XMin,XMax,YMin,YMax,IsOccluded,IsTruncated,IsGroupOf,IsDepiction,IsInside";

    #[test]
    fn real_format_rows_with_quotes() {
        let text = format!(
            "{HEADER}\n000002b66c9c498e,xclick,/m/01g317,1,0.012500,0.195312,0.148438,0.587500,0,1,0,0,0\n\
             \"0000b9fcba019d36\",\"activemil\",\"/m/0cmf2\",1,0.1,0.9,0.2,0.8,0,0,1,0,0\n\n"
        );
        let rows: Vec<BoxRow> = BoxReader::new(text.as_bytes(), "t.csv").unwrap().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].image_id, "000002b66c9c498e");
        assert_eq!(rows[0].label, "/m/01g317");
        assert_eq!(rows[0].bbox, [0.0125, 0.148438, 0.195312, 0.5875]);
        assert!(!rows[0].group_of && rows[1].group_of);
        assert_eq!(rows[1].label, "/m/0cmf2");
        assert_eq!(rows[1].line, 3);
    }

    #[test]
    fn bad_rows_name_their_line() {
        let cases = [
            ("a,s,/m/x,1,0.5,0.2,0.1,0.3,0,0,0,0,0", "empty box"),
            ("a,s,/m/x,1,zero,0.2,0.1,0.3,0,0,0,0,0", "XMin 'zero'"),
            ("a,s,/m/x,1,0.1,1.2,0.1,0.3,0,0,0,0,0", "outside"),
            ("a,s,/m/x,1,0.1,0.2,0.1", "fields"),
            ("a,\"s,/m/x,1,0.1,0.2,0.1,0.3,0,0,0,0,0", "unterminated"),
            ("a,s,/m/x,1,0.1,0.2,0.1,0.3,0,0,2,0,0", "IsGroupOf"),
        ];
        for (row, what) in cases {
            let text = format!("{HEADER}\na,s,/m/x,1,0.1,0.2,0.1,0.3,0,0,0,0,0\n{row}\n");
            let mut r = BoxReader::new(text.as_bytes(), "b.csv").unwrap();
            assert!(r.next().unwrap().is_ok());
            let e = r.next().unwrap().unwrap_err().to_string();
            assert!(e.starts_with("b.csv:3:") && e.contains(what), "{e}");
        }
        assert!(BoxReader::new("ImageID,XMin\n".as_bytes(), "h.csv").is_err());
    }

    #[test]
    fn class_descriptions_with_and_without_header() {
        let with = "LabelName,DisplayName\n/m/011k07,Tortoise\n/m/0cmf2,\"Airplane, jet\"\n";
        let v = parse_class_descriptions(with, "c").unwrap();
        assert_eq!(v, vec![("/m/011k07".into(), "Tortoise".into()), ("/m/0cmf2".into(), "Airplane, jet".into())]);
        assert_eq!(parse_class_descriptions("/m/01,Cup\n", "c").unwrap().len(), 1);
        assert!(parse_class_descriptions("/m/01,Cup,extra\n", "c").unwrap_err().to_string().contains("c:1"));
        let quoted = parse_class_descriptions("/m/02,\"a \"\"b\"\", c\"\n", "c").unwrap();
        assert_eq!(quoted, vec![("/m/02".into(), "a \"b\", c".into())]);
        let bom = parse_class_descriptions("\u{feff}LabelName,DisplayName\n\n/m/04,Cup\n", "c").unwrap();
        assert_eq!(bom, vec![("/m/04".into(), "Cup".into())]);
        let e = parse_class_descriptions("/m/01,Cup\n/m/02,\"open\n/m/03,Mug\n", "c").unwrap_err().to_string();
        assert!(e.starts_with("c:2:") && e.contains("unterminated"), "{e}");
    }
}
