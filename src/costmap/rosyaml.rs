//! YAML as `rosparam load` reads it (PyYAML, YAML 1.1 scalars): a repeated key in a mapping is
//! not an error, the last value wins — real parameter files (the TurtleBot ones among them)
//! repeat keys — and each repetition is reported so nothing is silently lost.

use serde_yaml::{Mapping, Number, Value};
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

#[derive(Default)]
struct Builder {
    stack: Vec<Frame>,
    anchors: std::collections::HashMap<usize, Value>,
    anchor_stack: Vec<usize>,
    root: Option<Value>,
    duplicates: Vec<String>,
}

fn key_text(k: &Value) -> String {
    match k {
        Value::String(s) => s.clone(),
        other => serde_yaml::to_string(other).unwrap_or_default().trim().to_string(),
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
    fn push_value(&mut self, v: Value, anchor: usize, mark: Marker) {
        if anchor > 0 {
            self.anchors.insert(anchor, v.clone());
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
                let v =
                    if tag.is_some() || style != TScalarStyle::Plain { Value::String(s) } else { resolve_plain(&s) };
                self.push_value(v, anchor, mark);
            }
            Event::Alias(id) => {
                let v = self.anchors.get(&id).cloned().unwrap_or(Value::Null);
                self.push_value(v, 0, mark);
            }
            Event::SequenceStart(anchor, _) => {
                self.stack.push(Frame::Seq(Vec::new()));
                self.anchor_stack.push(anchor);
            }
            Event::MappingStart(anchor, _) => {
                self.stack.push(Frame::Map(Mapping::new(), None));
                self.anchor_stack.push(anchor);
            }
            Event::SequenceEnd | Event::MappingEnd => {
                let anchor = self.anchor_stack.pop().unwrap_or(0);
                let v = match self.stack.pop() {
                    Some(Frame::Seq(items)) => Value::Sequence(items),
                    Some(Frame::Map(m, _)) => Value::Mapping(m),
                    None => Value::Null,
                };
                self.push_value(v, anchor, mark);
            }
            _ => {}
        }
    }
}

/// Parses the first document of `text`.
pub fn parse_ros_yaml(text: &str) -> Result<RosYaml, String> {
    let mut b = Builder::default();
    Parser::new_from_str(text).load(&mut b, false).map_err(|e| e.to_string())?;
    Ok(RosYaml { value: b.root.unwrap_or(Value::Null), duplicates: b.duplicates })
}

#[cfg(test)]
mod tests {
    use super::*;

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
