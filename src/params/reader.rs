//! The one way a setting is read from a parameter tree: a [`Param`] (a full name and its value)
//! converts itself into a typed value or a [`ParamError`] that names the key and says what it
//! found; a [`Namespace`] is a mapping of them, walked key by key or looked up with defaults.

use super::{describe, Mapping, ParamError, Value};

/// One parameter: its full name and its value.
#[derive(Debug, Clone)]
pub struct Param<'a> {
    /// The full name (`namespace/key`).
    pub name: String,
    /// The value as written.
    pub value: &'a Value,
}

impl<'a> Param<'a> {
    /// An error naming this parameter.
    pub fn error(&self, reason: impl Into<String>) -> ParamError {
        ParamError::new(&self.name, reason)
    }

    /// "expected `what`, found …".
    pub fn expected(&self, what: &str) -> ParamError {
        self.error(format!("expected {what}, found {}", describe(self.value)))
    }

    /// A finite number (an integer is a number).
    pub fn f64(&self) -> Result<f64, ParamError> {
        self.value.as_f64().filter(|x| x.is_finite()).ok_or_else(|| self.expected("a finite number"))
    }

    /// An integer.
    pub fn i64(&self) -> Result<i64, ParamError> {
        self.value.as_i64().ok_or_else(|| self.expected("an integer"))
    }

    /// A positive integer (a count of things, ≥ 1).
    pub fn count(&self) -> Result<usize, ParamError> {
        match self.value.as_i64() {
            Some(n) if n >= 1 => usize::try_from(n).map_err(|_| self.expected("a positive integer")),
            _ => Err(self.expected("a positive integer")),
        }
    }

    /// `true` or `false`.
    pub fn bool(&self) -> Result<bool, ParamError> {
        self.value.as_bool().ok_or_else(|| self.expected("true or false"))
    }

    /// A string.
    pub fn str(&self) -> Result<&'a str, ParamError> {
        self.value.as_str().ok_or_else(|| self.expected("a string"))
    }

    /// A list of finite numbers.
    pub fn f64_list(&self) -> Result<Vec<f64>, ParamError> {
        let list = self.value.as_sequence().ok_or_else(|| self.expected("a list of numbers"))?;
        list.iter().enumerate().map(|(i, v)| Param { name: format!("{}[{i}]", self.name), value: v }.f64()).collect()
    }

    /// A list of strings, or one string of whitespace-separated words (as rosparam users write
    /// `observation_sources`).
    pub fn words(&self) -> Result<Vec<String>, ParamError> {
        match self.value {
            Value::String(s) => Ok(s.split_whitespace().map(str::to_string).collect()),
            Value::Sequence(list) => list
                .iter()
                .map(|v| v.as_str().map(str::to_string).ok_or_else(|| self.expected("a list of strings")))
                .collect(),
            _ => Err(self.expected("a list of strings")),
        }
    }
}

/// A namespace of parameters: a mapping under a full name (an absent or null one is empty).
#[derive(Debug, Clone)]
pub struct Namespace<'a> {
    name: String,
    map: Option<&'a Mapping>,
}

impl<'a> Namespace<'a> {
    /// The namespace `name` holding `v`; an error when `v` is neither a mapping nor null.
    pub fn new(name: &str, v: &'a Value) -> Result<Self, ParamError> {
        match v {
            Value::Mapping(m) => Ok(Self { name: name.to_string(), map: Some(m) }),
            Value::Null => Ok(Self { name: name.to_string(), map: None }),
            other => Err(ParamError::new(name, format!("expected a mapping, found {}", describe(other)))),
        }
    }

    /// The namespace's full name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The full name of `key` in this namespace.
    pub fn full(&self, key: &str) -> String {
        if self.name.is_empty() {
            key.to_string()
        } else {
            format!("{}/{key}", self.name)
        }
    }

    /// `key`, when set.
    pub fn get(&self, key: &str) -> Option<Param<'a>> {
        let value = self.map?.get(key)?;
        Some(Param { name: self.full(key), value })
    }

    /// The child namespace `key` (empty when absent).
    pub fn child(&self, key: &str) -> Result<Namespace<'a>, ParamError> {
        match self.map.and_then(|m| m.get(key)) {
            Some(v) => Namespace::new(&self.full(key), v),
            None => Ok(Namespace { name: self.full(key), map: None }),
        }
    }

    /// Every parameter with a string key, in file order.
    pub fn params(&self) -> impl Iterator<Item = Param<'a>> + '_ {
        self.map.into_iter().flatten().filter_map(|(k, value)| k.as_str().map(|k| Param { name: self.full(k), value }))
    }

    /// The key of a parameter of this namespace (its name without the namespace).
    pub fn key_of<'p>(&self, p: &'p Param<'_>) -> &'p str {
        let prefix = if self.name.is_empty() { 0 } else { self.name.len() + 1 };
        p.name.get(prefix..).unwrap_or(&p.name)
    }

    /// The warning for a key nothing reads (`what`: whose parameters these are).
    pub fn unknown(p: &Param<'_>, what: &str) -> String {
        format!("{}: not {what} parameter, ignored", p.name)
    }

    /// `key` as a finite number, or `default` when absent.
    pub fn f64_or(&self, key: &str, default: f64) -> Result<f64, ParamError> {
        self.get(key).map_or(Ok(default), |p| p.f64())
    }

    /// `key` as `true`/`false`, or `default` when absent.
    pub fn bool_or(&self, key: &str, default: bool) -> Result<bool, ParamError> {
        self.get(key).map_or(Ok(default), |p| p.bool())
    }

    /// `key` as a string, or `default` when absent.
    pub fn str_or(&self, key: &str, default: &'a str) -> Result<&'a str, ParamError> {
        self.get(key).map_or(Ok(default), |p| p.str())
    }

    /// `key` as a positive integer, or `default` when absent.
    pub fn count_or(&self, key: &str, default: usize) -> Result<usize, ParamError> {
        self.get(key).map_or(Ok(default), |p| p.count())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaml(s: &str) -> Value {
        super::super::from_str(s).unwrap()
    }

    #[test]
    fn typed_reads_name_the_full_key_and_what_was_found() {
        let v = yaml("{a: 1.5, n: 3, neg: -2, b: true, s: text, l: [1, 2.5], w: 'x y', bad: .nan}");
        let ns = Namespace::new("move_base/ns", &v).unwrap();
        assert_eq!(ns.f64_or("a", 0.0), Ok(1.5));
        assert_eq!(ns.f64_or("missing", 7.0), Ok(7.0));
        assert_eq!(ns.count_or("n", 1), Ok(3));
        let e = ns.count_or("neg", 1).unwrap_err();
        assert_eq!(e.key, "move_base/ns/neg");
        assert_eq!(e.reason, "expected a positive integer, found the number -2");
        assert_eq!(ns.bool_or("b", false), Ok(true));
        assert_eq!(ns.str_or("s", ""), Ok("text"));
        assert!(ns.bool_or("s", false).unwrap_err().reason.contains("the string \"text\""));
        assert_eq!(ns.get("l").unwrap().f64_list(), Ok(vec![1.0, 2.5]));
        assert_eq!(ns.get("w").unwrap().words(), Ok(vec!["x".to_string(), "y".to_string()]));
        assert_eq!(ns.f64_or("bad", 0.0).unwrap_err().key, "move_base/ns/bad");
        let keys: Vec<String> = ns.params().map(|p| ns.key_of(&p).to_string()).collect();
        assert_eq!(keys, ["a", "n", "neg", "b", "s", "l", "w", "bad"]);
    }

    #[test]
    fn a_namespace_must_be_a_mapping() {
        assert!(Namespace::new("x", &Value::Null).unwrap().params().next().is_none());
        let e = Namespace::new("x", &yaml("[1]")).unwrap_err();
        assert_eq!((e.key.as_str(), e.reason.as_str()), ("x", "expected a mapping, found a list"));
        let v = yaml("{c: {k: 1}}");
        let root = Namespace::new("", &v).unwrap();
        assert_eq!(root.child("c").unwrap().get("k").unwrap().name, "c/k");
        assert!(root.child("absent").unwrap().get("k").is_none());
    }
}
