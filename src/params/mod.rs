//! Parameters, at the bottom of the crate: YAML as `rosparam load` reads it ([`parse_ros_yaml`]),
//! merged as successive loads merge it ([`merge`], [`load_files`]), and read into typed settings
//! by one reader — a [`Namespace`] walked key by key, or a [`Tree`] searched along candidate
//! paths as rosparam's `searchParam` does — whose every error is a [`ParamError`] naming the full
//! key, and whose unknown keys become warnings.
//!
//! `serde_yaml` (deprecated upstream) is named in this module only: the rest of the crate uses
//! [`Value`], [`Mapping`], [`from_str`] and [`to_string`] from here, so replacing it touches this
//! module.

mod reader;
mod rosyaml;
mod tree;

pub use reader::{Namespace, Param};
pub use rosyaml::{parse_ros_yaml, RosYaml, MAX_NODES};
pub use tree::{Tree, PARENT};

use std::path::Path;

/// A YAML value (a parameter tree, a map or world file).
pub type Value = serde_yaml::Value;
/// A YAML mapping.
pub type Mapping = serde_yaml::Mapping;
/// A YAML number.
pub type Number = serde_yaml::Number;
/// A tagged YAML value (`!binary …`).
pub type TaggedValue = serde_yaml::value::TaggedValue;
/// A YAML tag.
pub type Tag = serde_yaml::value::Tag;
/// Why YAML text could not be read into a type.
pub type YamlError = serde_yaml::Error;

/// Reads YAML text into `T` (serde).
pub fn from_str<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, YamlError> {
    serde_yaml::from_str(text)
}

/// Reads YAML bytes into `T` (serde).
pub fn from_slice<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, YamlError> {
    serde_yaml::from_slice(bytes)
}

/// Writes `value` as YAML text.
pub fn to_string<T: serde::Serialize + ?Sized>(value: &T) -> Result<String, YamlError> {
    serde_yaml::to_string(value)
}

/// Converts a serializable value into a YAML [`Value`].
pub fn to_value<T: serde::Serialize>(value: T) -> Result<Value, YamlError> {
    serde_yaml::to_value(value)
}

/// A parameter that could not be used; `key` is its full name (e.g.
/// `global_costmap/inflation_layer/inflation_radius`).
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("parameter `{key}`: {reason}")]
pub struct ParamError {
    /// Full parameter name.
    pub key: String,
    /// What is wrong.
    pub reason: String,
}

impl ParamError {
    /// An error for `key`.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { key: key.into(), reason: reason.into() }
    }
}

/// What a YAML value is, for messages ("the string \"abc\"", "a list").
pub fn describe(v: &Value) -> String {
    match v {
        Value::Null => "nothing".into(),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {s:?}"),
        Value::Sequence(_) => "a list".into(),
        Value::Mapping(_) => "a mapping".into(),
        Value::Tagged(_) => "a tagged value".into(),
    }
}

/// Merges `overlay` into `base` as successive `rosparam load`s do: mappings merge key by key,
/// anything else is replaced.
pub fn merge(base: &mut Value, overlay: Value) {
    match (base, overlay) {
        (Value::Mapping(b), Value::Mapping(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(existing) => merge(existing, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

/// Loads parameter files for the namespace `ns` (e.g. `global_costmap`): a file whose top level
/// has the key `ns` contributes that subtree (a `global_costmap_params.yaml`); any other file is
/// taken as the namespace itself (a `costmap_common_params.yaml` loaded with `ns="global_costmap"`).
/// Returns the merged tree and a warning for every repeated key.
pub fn load_files(files: &[&Path], ns: &str) -> Result<(Value, Vec<String>), ParamError> {
    let mut tree = Value::Mapping(Default::default());
    let mut warnings = Vec::new();
    for f in files {
        let name = f.display().to_string();
        let text = crate::files::read_text_limited(f, crate::files::MAX_TEXT_FILE_BYTES)
            .map_err(|e| ParamError::new(&name, format!("cannot read: {e}")))?;
        let parsed = parse_ros_yaml(&text).map_err(|e| ParamError::new(&name, format!("not valid YAML: {e}")))?;
        warnings.extend(parsed.duplicates.iter().map(|d| format!("{name}: {d}")));
        let doc = match parsed.value {
            Value::Null => continue,
            Value::Mapping(mut m) => match m.remove(ns) {
                Some(sub) => sub,
                None => Value::Mapping(m),
            },
            _ => return Err(ParamError::new(name, "the top level must be a mapping")),
        };
        merge(&mut tree, doc);
    }
    Ok((tree, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_merge_key_by_key_and_replace_the_rest() {
        let mut base: Value = from_str("{a: {x: 1, y: 2}, b: [1, 2]}").unwrap();
        merge(&mut base, from_str("{a: {y: 3, z: 4}, b: [5]}").unwrap());
        assert_eq!(base, from_str::<Value>("{a: {x: 1, y: 3, z: 4}, b: [5]}").unwrap());
    }

    #[test]
    fn values_are_described_for_messages() {
        assert_eq!(describe(&from_str("abc").unwrap()), "the string \"abc\"");
        assert_eq!(describe(&from_str("[1]").unwrap()), "a list");
        assert_eq!(describe(&Value::Null), "nothing");
    }
}
