//! Open Images V7 annotation files, read as Open Images publishes them: the box CSV
//! (`ImageID,Source,LabelName,Confidence,XMin,XMax,YMin,YMax,IsOccluded,IsTruncated,IsGroupOf,
//! IsDepiction,IsInside`, coordinates normalised to [0, 1]) and the class-description CSV
//! (`LabelName,DisplayName`, with or without a header). RFC 4180 quoting (quoted fields, doubled
//! quotes, commas inside quotes). Rows stream from a reader; bad rows are errors with line numbers.

use std::io::BufRead;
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

/// Splits one CSV record (RFC 4180). Returns `None` when a quoted field is left open.
pub fn split_record(line: &str) -> Option<Vec<String>> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(ch) = chars.next() {
        if quoted {
            if ch == '"' {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    quoted = false;
                }
            } else {
                cur.push(ch);
            }
        } else if ch == '"' && at_start {
            quoted = true;
            at_start = false;
        } else if ch == ',' {
            out.push(std::mem::take(&mut cur));
            at_start = true;
        } else {
            cur.push(ch);
            at_start = false;
        }
    }
    if quoted {
        return None;
    }
    out.push(cur);
    Some(out)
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
pub struct BoxReader<R: BufRead> {
    path: String,
    lines: std::io::Lines<R>,
    line: usize,
    cols: [usize; 7],
    width: usize,
}

impl BoxReader<std::io::BufReader<std::fs::File>> {
    /// Opens a box CSV file.
    pub fn open(path: &Path) -> Result<Self, CsvError> {
        let f =
            std::fs::File::open(path).map_err(|source| CsvError::Io { path: path.display().to_string(), source })?;
        Self::new(std::io::BufReader::new(f), &path.display().to_string())
    }
}

impl<R: BufRead> BoxReader<R> {
    /// Reads the header from `r`; `path` names the source in errors.
    pub fn new(r: R, path: &str) -> Result<Self, CsvError> {
        let mut lines = r.lines();
        let header = match lines.next() {
            Some(Ok(h)) => h,
            Some(Err(source)) => return Err(CsvError::Io { path: path.into(), source }),
            None => return Err(CsvError::Row { path: path.into(), line: 1, what: "empty file, no header".into() }),
        };
        let names = split_record(header.trim_start_matches('\u{feff}').trim_end_matches('\r'))
            .ok_or_else(|| CsvError::Row { path: path.into(), line: 1, what: "unterminated quote in header".into() })?;
        let need = ["ImageID", "LabelName", "XMin", "XMax", "YMin", "YMax", "IsGroupOf"];
        let mut cols = [0; 7];
        for (k, n) in need.iter().enumerate() {
            cols[k] = names.iter().position(|h| h.trim() == *n).ok_or_else(|| CsvError::Row {
                path: path.into(),
                line: 1,
                what: format!("header has no {n} column (Open Images box layout expected)"),
            })?;
        }
        Ok(Self { path: path.into(), lines, line: 1, cols, width: names.len() })
    }

    fn row_err(&self, what: String) -> CsvError {
        CsvError::Row { path: self.path.clone(), line: self.line, what }
    }

    fn parse(&self, text: &str) -> Result<BoxRow, CsvError> {
        let f = split_record(text).ok_or_else(|| self.row_err("unterminated quoted field".into()))?;
        if f.len() != self.width {
            return Err(self.row_err(format!("{} fields, the header has {}", f.len(), self.width)));
        }
        let num = |k: usize, name: &str| -> Result<f32, CsvError> {
            let s = f[self.cols[k]].trim();
            let v: f32 = s.parse().map_err(|_| self.row_err(format!("{name} '{s}' is not a number")))?;
            if !(0.0..=1.0).contains(&v) {
                return Err(self.row_err(format!("{name} {v} is outside [0, 1]")));
            }
            Ok(v)
        };
        let (x0, x1, y0, y1) = (num(2, "XMin")?, num(3, "XMax")?, num(4, "YMin")?, num(5, "YMax")?);
        if x1 <= x0 || y1 <= y0 {
            return Err(self.row_err(format!("empty box: x {x0}..{x1}, y {y0}..{y1}")));
        }
        let image_id = f[self.cols[0]].trim().to_string();
        let label = f[self.cols[1]].trim().to_string();
        if image_id.is_empty() || label.is_empty() {
            return Err(self.row_err("empty ImageID or LabelName".into()));
        }
        let group = f[self.cols[6]].trim();
        let group_of = match group {
            "1" => true,
            "0" | "-1" | "" => false,
            other => return Err(self.row_err(format!("IsGroupOf '{other}' is not 0, 1 or -1"))),
        };
        Ok(BoxRow { image_id, label, bbox: [x0, y0, x1, y1], group_of, line: self.line })
    }
}

impl<R: BufRead> Iterator for BoxReader<R> {
    type Item = Result<BoxRow, CsvError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let l = match self.lines.next()? {
                Ok(l) => l,
                Err(source) => return Some(Err(CsvError::Io { path: self.path.clone(), source })),
            };
            self.line += 1;
            let t = l.trim_end_matches('\r');
            if t.trim().is_empty() {
                continue;
            }
            return Some(self.parse(t));
        }
    }
}

/// Reads a class-description CSV into `(LabelName, DisplayName)` pairs.
pub fn read_class_descriptions(path: &Path) -> Result<Vec<(String, String)>, CsvError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io { path: p.clone(), source })?;
    parse_class_descriptions(&text, &p)
}

/// Parses class descriptions; a first row `LabelName,DisplayName` is a header and skipped.
pub fn parse_class_descriptions(text: &str, path: &str) -> Result<Vec<(String, String)>, CsvError> {
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate() {
        let l = l.trim_start_matches('\u{feff}').trim_end_matches('\r');
        if l.trim().is_empty() {
            continue;
        }
        let f = split_record(l).ok_or_else(|| CsvError::Row {
            path: path.into(),
            line: i + 1,
            what: "unterminated quoted field".into(),
        })?;
        if f.len() != 2 {
            return Err(CsvError::Row {
                path: path.into(),
                line: i + 1,
                what: format!("{} fields, LabelName,DisplayName expected", f.len()),
            });
        }
        if i == 0 && f[0] == "LabelName" {
            continue;
        }
        if f[0].trim().is_empty() || f[1].trim().is_empty() {
            return Err(CsvError::Row {
                path: path.into(),
                line: i + 1,
                what: "empty LabelName or DisplayName".into(),
            });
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
        assert_eq!(split_record("a,\"b \"\"q\"\"\",c").unwrap(), vec!["a", "b \"q\"", "c"]);
    }
}
