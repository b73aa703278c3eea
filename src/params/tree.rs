//! A parameter tree searched as rosparam's `searchParam` searches it: a setting is looked up along
//! candidate paths (the first that is set wins), optionally reaching the enclosing namespace
//! ([`PARENT`]); what is read is marked, so every key nothing read becomes a warning.

use super::{Param, ParamError, Value};
use std::cell::RefCell;
use std::collections::BTreeSet;

/// A candidate path's first element naming the namespace that encloses the tree's (move_base's
/// own, around a costmap's), which `searchParam` reaches after the tree's own.
pub const PARENT: &str = "..";

/// A parameter tree under a full name, with what has been read from it.
pub struct Tree<'a> {
    root: &'a Value,
    parent: Option<&'a Value>,
    prefix: String,
    used: RefCell<BTreeSet<String>>,
    warnings: RefCell<Vec<String>>,
}

impl<'a> Tree<'a> {
    /// The tree `root` named `prefix`, inside `parent` when given.
    pub fn new(root: &'a Value, parent: Option<&'a Value>, prefix: &str) -> Self {
        Self {
            root,
            parent,
            prefix: prefix.to_string(),
            used: RefCell::new(BTreeSet::new()),
            warnings: RefCell::new(Vec::new()),
        }
    }

    /// The full name of `path`.
    pub fn full(&self, path: &[&str]) -> String {
        let (mut s, path) = match path.split_first() {
            Some((&PARENT, rest)) => (String::new(), rest),
            _ => (self.prefix.clone(), path),
        };
        for p in path {
            if !s.is_empty() {
                s.push('/');
            }
            s.push_str(p);
        }
        s
    }

    /// The value at `path`, without marking it read.
    pub fn lookup(&self, path: &[&str]) -> Option<&'a Value> {
        let (mut v, path) = match path.split_first() {
            Some((&PARENT, rest)) => (self.parent?, rest),
            _ => (self.root, path),
        };
        for p in path {
            v = v.as_mapping()?.get(*p)?;
        }
        Some(v)
    }

    /// The first candidate path that is set, marked as read.
    pub fn find(&self, candidates: &[Vec<&str>]) -> Option<Param<'a>> {
        for c in candidates {
            if let Some(value) = self.lookup(c) {
                let name = self.full(c);
                self.used.borrow_mut().insert(name.clone());
                return Some(Param { name, value });
            }
        }
        None
    }

    /// Marks a full name as read; false when it already was.
    pub fn mark_used(&self, full_name: String) -> bool {
        self.used.borrow_mut().insert(full_name)
    }

    /// Records a warning.
    pub fn warn(&self, w: String) {
        self.warnings.borrow_mut().push(w);
    }

    /// The warnings recorded so far (and forgets them).
    pub fn take_warnings(&self) -> Vec<String> {
        self.warnings.take()
    }

    /// A finite number at the first candidate that is set, else `default`.
    pub fn f64(&self, c: &[Vec<&str>], default: f64) -> Result<f64, ParamError> {
        self.find(c).map_or(Ok(default), |p| p.f64())
    }

    /// An integer, likewise.
    pub fn i64(&self, c: &[Vec<&str>], default: i64) -> Result<i64, ParamError> {
        self.find(c).map_or(Ok(default), |p| p.i64())
    }

    /// `true`/`false`, likewise.
    pub fn bool(&self, c: &[Vec<&str>], default: bool) -> Result<bool, ParamError> {
        self.find(c).map_or(Ok(default), |p| p.bool())
    }

    /// A string, likewise.
    pub fn string(&self, c: &[Vec<&str>], default: &str) -> Result<String, ParamError> {
        self.find(c).map_or(Ok(default.to_string()), |p| p.str().map(str::to_string))
    }

    /// Every leaf and namespace under the tree that nothing read.
    pub fn unused(&self) -> Vec<String> {
        let used = self.used.borrow();
        let mut out = Vec::new();
        fn key_text(k: &Value) -> String {
            match k {
                Value::String(s) => s.clone(),
                other => format!("{other:?}"),
            }
        }
        fn walk(v: &Value, path: String, used: &BTreeSet<String>, out: &mut Vec<String>) {
            if used.contains(&path) {
                return;
            }
            match v.as_mapping() {
                Some(m) => {
                    for (k, child) in m {
                        let k = key_text(k);
                        let p = if path.is_empty() { k } else { format!("{path}/{k}") };
                        walk(child, p, used, out);
                    }
                }
                None if !path.is_empty() => out.push(path),
                None => {}
            }
        }
        if let Some(m) = self.root.as_mapping() {
            for (k, child) in m {
                walk(child, self.full(&[&key_text(k)]), &used, &mut out);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_are_searched_in_order_and_what_is_left_is_unused() {
        let root: Value = super::super::from_str("{a: 1, layer: {a: 2, b: 3}, c: {d: 4}}").unwrap();
        let parent: Value = super::super::from_str("{r: 0.5}").unwrap();
        let t = Tree::new(&root, Some(&parent), "costmap");
        assert_eq!(t.f64(&[vec!["layer", "a"], vec!["a"]], 0.0), Ok(2.0));
        assert_eq!(t.f64(&[vec!["layer", "x"], vec!["a"]], 0.0), Ok(1.0));
        assert_eq!(t.f64(&[vec!["r"], vec![PARENT, "r"]], 0.0), Ok(0.5));
        assert_eq!(t.full(&[PARENT, "r"]), "r");
        let e = t.bool(&[vec!["c"]], false).unwrap_err();
        assert_eq!((e.key.as_str(), e.reason.as_str()), ("costmap/c", "expected true or false, found a mapping"));
        assert_eq!(t.unused(), ["costmap/layer/b"]);
    }
}
