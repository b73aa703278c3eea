//! The layering rule of ARCHITECTURE.md, checked on the source: a module of `src/` may name
//! (`crate::<module>`) only modules of a lower layer. A new top-level module must be given its
//! layer here, so the rule is decided for it, not inherited by accident.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Layer of each top-level module of the library, bottom = 0. Within a layer no module names
/// another; `bench` and the command line (`main.rs`, `cli/`, the binary) sit on top.
const LAYERS: &[(&str, u8)] = &[
    ("files", 0),
    ("sync", 0),
    ("params", 1),
    ("geometry", 2),
    ("clock", 2),
    ("total_order", 2),
    ("sampling", 2),
    ("map", 3),
    ("kinematics", 3),
    ("vision", 3),
    ("costmap", 4),
    ("perception", 4),
    ("planning", 5),
    ("control", 5),
    ("localization", 5),
    ("mapping", 5),
    ("mack", 5),
    ("navigation", 6),
    ("fetch", 6),
    ("sim", 7),
    ("learn", 8),
    ("ros", 8),
    ("bench", 9),
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source without comments, string and char literals and the `#[cfg(test)]` module at the end
/// of a file (tests may reach anywhere). Only ASCII matters here: other bytes pass as they are.
fn code(text: &str) -> String {
    let cut = text.find("#[cfg(test)]\nmod tests").unwrap_or(text.len());
    let mut out = String::with_capacity(cut);
    let b = &text.as_bytes()[..cut];
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'\'' && b.get(i + 1) == Some(&b'\\') {
            // an escaped char literal ('\'', '\"', '\u{..}')
            i += 2;
            while i < b.len() && b[i] != b'\'' {
                i += 1;
            }
            i += 1;
        } else if b[i] == b'\'' && b.get(i + 2) == Some(&b'\'') {
            i += 3; // a char literal such as '"'
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// `crate::<name>` references in `code`.
fn crate_refs(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(k) = rest.find("crate::") {
        let before = rest[..k].chars().last();
        rest = &rest[k + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
            continue; // `ferrobase_crate::…`, `$crate::…`
        }
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a::X, b}`: the first name of each item at the group's top level.
            let mut depth = 0;
            let mut item_start = true;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && (c.is_alphanumeric() || c == '_') => {
                        item_start = false;
                        let name: String =
                            group[i..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                        out.push(name);
                    }
                    _ => {}
                }
            }
            continue;
        }
        let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        if !name.is_empty() {
            out.push(name);
        }
    }
    out
}

#[test]
fn every_module_names_only_modules_below_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let layer: BTreeMap<&str, u8> = LAYERS.iter().copied().collect();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut unranked = Vec::new();
    let mut violations = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "main" || module == "cli" {
            continue;
        }
        let Some(&mine) = layer.get(module.as_str()) else {
            unranked.push(module);
            continue;
        };
        let text = std::fs::read_to_string(f).unwrap();
        for r in crate_refs(&code(&text)) {
            if r == module {
                continue;
            }
            match layer.get(r.as_str()) {
                Some(&theirs) if theirs < mine => {}
                Some(&theirs) => violations
                    .push(format!("{}: {module} (layer {mine}) names crate::{r} (layer {theirs})", rel.display())),
                None => violations.push(format!("{}: crate::{r} is no module of the library", rel.display())),
            }
        }
    }
    unranked.sort();
    unranked.dedup();
    assert!(unranked.is_empty(), "top-level modules without a layer in tests/layering.rs: {unranked:?}");
    assert!(violations.is_empty(), "imports against the layering rule:\n{}", violations.join("\n"));
}

#[test]
fn the_checker_sees_an_upward_import() {
    let text = "use crate::geometry::Pose2; // crate::sim in a comment\nuse crate::sim::World;\n\
                use crate::{map::{A, B}, kinematics};\n\
                const S: &str = \"crate::ros\"; const Q: char = '\"'; let _ = crate::control;\n#[cfg(test)]\nmod tests {\n    use crate::bench;\n}\n";
    assert_eq!(crate_refs(&code(text)), vec!["geometry", "sim", "map", "kinematics", "control"]);
}
