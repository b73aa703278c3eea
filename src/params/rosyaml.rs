//! YAML as `rosparam load` reads it (PyYAML, YAML 1.1 scalars): a repeated key in a mapping is
//! not an error, the last value wins — real parameter files (the TurtleBot ones among them)
//! repeat keys — and each repetition is reported so nothing is silently lost.

use super::{Mapping, Number, Value};
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::{Marker, TScalarStyle};

/// A parsed document and the repeated keys found in it (`line L: key K repeated`).
#[derive(Debug, Clone, PartialEq)]
pub struct RosYaml {
    /// The document (Null when empty).
    pub value: Value,
    /// One message per repeated key.
    pub duplicates: Vec<String>,
}

enum Frame {
    Seq(Vec<Value>),
    Map(Mapping, Option<Value>),
}

/// Values a document may hold once its aliases are expanded (each alias copies its anchor's value;
/// nine nested aliases of nine would otherwise make 10⁹ of a few hundred bytes).
pub const MAX_NODES: usize = 1_000_000;

#[derive(Default)]
struct Builder {
    stack: Vec<Frame>,
    /// Anchored values and their sizes in nodes.
    anchors: std::collections::HashMap<usize, (Value, usize)>,
    /// Each open collection's anchor and the node count when it began.
    anchor_stack: Vec<(usize, usize)>,
    root: Option<Value>,
    duplicates: Vec<String>,
    /// Nodes made so far, aliases expanded.
    nodes: usize,
    /// Why the document is refused, once it is.
    refused: Option<String>,
}

fn key_text(k: &Value) -> String {
    match k {
        Value::String(s) => s.clone(),
        other => crate::params::to_string(other).unwrap_or_default().trim().to_string(),
    }
}

/// YAML 1.1 plain-scalar resolution as PyYAML does it.
fn resolve_plain(s: &str) -> Value {
    match s {
        "" | "~" | "null" | "Null" | "NULL" => return Value::Null,
        "true" | "True" | "TRUE" | "yes" | "Yes" | "YES" | "on" | "On" | "ON" => return Value::Bool(true),
        "false" | "False" | "FALSE" | "no" | "No" | "NO" | "off" | "Off" | "OFF" => return Value::Bool(false),
        ".inf" | ".Inf" | ".INF" | "+.inf" => return Value::Number(Number::from(f64::INFINITY)),
        "-.inf" | "-.Inf" | "-.INF" => return Value::Number(Number::from(f64::NEG_INFINITY)),
        ".nan" | ".NaN" | ".NAN" => return Value::Number(Number::from(f64::NAN)),
        _ => {}
    }
    let digits = s.trim_start_matches(['+', '-']);
    if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit() || b == b'_') {
        if let Ok(i) = s.replace('_', "").parse::<i64>() {
            return Value::Number(Number::from(i));
        }
    }
    let looks_float = digits.bytes().next().is_some_and(|b| b.is_ascii_digit() || b == b'.')
        && digits.bytes().all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-' | b'_'));
    if looks_float {
        if let Ok(f) = s.replace('_', "").parse::<f64>() {
            return Value::Number(Number::from(f));
        }
    }
    Value::String(s.to_string())
}

impl Builder {
    /// Counts `n` more nodes; false (and the document refused) beyond [`MAX_NODES`].
    fn count(&mut self, n: usize, mark: Marker) -> bool {
        self.nodes = self.nodes.saturating_add(n);
        if self.nodes > MAX_NODES && self.refused.is_none() {
            self.refused =
                Some(format!("line {}: more than {MAX_NODES} values once aliases are expanded", mark.line()));
        }
        self.refused.is_none()
    }

    fn push_value(&mut self, v: Value, anchor: usize, size: usize, mark: Marker) {
        if self.refused.is_some() {
            return;
        }
        if anchor > 0 {
            self.anchors.insert(anchor, (v.clone(), size));
        }
        match self.stack.last_mut() {
            None => self.root = Some(v),
            Some(Frame::Seq(items)) => items.push(v),
            Some(Frame::Map(m, key)) => match key.take() {
                None => *key = Some(v),
                Some(k) => {
                    if m.insert(k.clone(), v).is_some() {
                        self.duplicates.push(format!(
                            "line {}: key `{}` repeated, the last value is used",
                            mark.line(),
                            key_text(&k)
                        ));
                    }
                }
            },
        }
    }
}

impl MarkedEventReceiver for Builder {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        match ev {
            Event::Scalar(s, style, anchor, tag) => {
                if !self.count(1, mark) {
                    return;
                }
                let v =
                    if tag.is_some() || style != TScalarStyle::Plain { Value::String(s) } else { resolve_plain(&s) };
                self.push_value(v, anchor, 1, mark);
            }
            Event::Alias(id) => {
                let size = self.anchors.get(&id).map_or(1, |a| a.1);
                // Counted before it is copied: a bomb is refused without being built.
                if !self.count(size, mark) {
                    return;
                }
                let v = self.anchors.get(&id).map_or(Value::Null, |a| a.0.clone());
                self.push_value(v, 0, size, mark);
            }
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) => {
                let frame = match ev {
                    Event::SequenceStart(..) => Frame::Seq(Vec::new()),
                    _ => Frame::Map(Mapping::new(), None),
                };
                self.stack.push(frame);
                self.anchor_stack.push((anchor, self.nodes));
            }
            Event::SequenceEnd | Event::MappingEnd => {
                let (anchor, began) = self.anchor_stack.pop().unwrap_or((0, self.nodes));
                let v = match self.stack.pop() {
                    Some(Frame::Seq(items)) => Value::Sequence(items),
                    Some(Frame::Map(m, _)) => Value::Mapping(m),
                    None => Value::Null,
                };
                if !self.count(1, mark) {
                    return;
                }
                let size = self.nodes - began;
                self.push_value(v, anchor, size, mark);
            }
            _ => {}
        }
    }
}

/// Parses the first document of `text`.
pub fn parse_ros_yaml(text: &str) -> Result<RosYaml, String> {
    let mut b = Builder::default();
    Parser::new_from_str(text).load(&mut b, false).map_err(|e| e.to_string())?;
    if let Some(why) = b.refused {
        return Err(why);
    }
    Ok(RosYaml { value: b.root.unwrap_or(Value::Null), duplicates: b.duplicates })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (issue 27): aliases were expanded without limit (a few hundred bytes made 10⁹
    /// values). Nesting is bounded by yaml-rust2's parser (its recursion limit).
    #[test]
    fn alias_bombs_and_deep_nesting_are_refused() {
        let mut bomb = String::from("a: &a [x, x, x, x, x, x, x, x, x]\n");
        for (k, prev) in ["b", "c", "d", "e", "f", "g", "h", "i"].iter().zip(["a", "b", "c", "d", "e", "f", "g", "h"]) {
            bomb += &format!(
                "{k}: &{k} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n"
            );
        }
        let e = parse_ros_yaml(&bomb).unwrap_err();
        assert!(e.contains("once aliases are expanded"), "{e}");
        // A few aliases are fine and copy their anchor.
        let y = parse_ros_yaml("base: &b {r: 0.3}\nlocal: *b\nglobal: *b\n").unwrap();
        assert_eq!(y.value["global"]["r"].as_f64(), Some(0.3));
        let deep = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
        assert!(parse_ros_yaml(&deep).is_err());
        let ok = format!("{}{}", "[".repeat(100), "]".repeat(100));
        assert!(parse_ros_yaml(&ok).is_ok());
    }

    #[test]
    fn repeated_keys_last_wins_and_are_reported() {
        let y = parse_ros_yaml("a:\n  z: 1\n  b: x\n  z: 2\n").unwrap();
        assert_eq!(y.value["a"]["z"].as_i64(), Some(2));
        assert_eq!(y.duplicates.len(), 1);
        assert!(y.duplicates[0].contains("`z`"), "{:?}", y.duplicates);
    }

    #[test]
    fn yaml_1_1_scalars() {
        let y = parse_ros_yaml("a: yes\nb: 0.5\nc: '0.5'\nd: -3\ne: [1, 2.0, foo]\nf: {x: on}\ng: ~\n").unwrap().value;
        assert_eq!(y["a"], Value::Bool(true));
        assert_eq!(y["b"].as_f64(), Some(0.5));
        assert_eq!(y["c"].as_str(), Some("0.5"));
        assert_eq!(y["d"].as_i64(), Some(-3));
        assert_eq!(y["e"][2].as_str(), Some("foo"));
        assert_eq!(y["f"]["x"], Value::Bool(true));
        assert!(y["g"].is_null());
    }

    #[test]
    fn syntax_errors_are_reported() {
        assert!(parse_ros_yaml("a: [1, 2\nb: 3").is_err());
    }
}
