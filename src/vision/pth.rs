//! A reader for PyTorch's legacy (pre-1.6, non-zip) `torch.save` files holding a state dict.
//!
//! Layout: five consecutive pickle (protocol 2) records and then the raw storages:
//! 1. the magic number `0x1950a86a20f9469cfc6c` (a pickled long),
//! 2. the format version (1001),
//! 3. system info (`little_endian`, `type_sizes`),
//! 4. the object: an `OrderedDict` of name → `torch._utils._rebuild_tensor_v2(storage, offset,
//!    size, stride, requires_grad, hooks)`, whose storages are persistent ids
//!    `('storage', torch.FloatStorage, key, location, numel, view_metadata)`,
//! 5. the list of storage keys, in the order their data follows;
//!
//! then for each key an 8-byte little-endian element count and that many little-endian elements.
//! Only the pickle opcodes and globals a state dict uses are understood; anything else is a typed
//! error naming the opcode (or global) and its byte offset. Sizes are checked against the file
//! before anything is allocated.

use std::collections::BTreeMap;
use std::path::Path;

/// Why a checkpoint could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PthError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a legacy torch.save file (zip-format files start with `PK`).
    #[error("not a legacy PyTorch checkpoint: {0}")]
    NotLegacy(String),
    /// The pickle stream is malformed or uses something this reader does not support.
    #[error("pickle at byte {offset}: {what}")]
    Pickle {
        /// Byte offset in the file.
        offset: usize,
        /// What went wrong.
        what: String,
    },
    /// A storage's data is missing, truncated or inconsistent with its declaration.
    #[error("storage {key}: {what}")]
    Storage {
        /// The storage key.
        key: String,
        /// What went wrong.
        what: String,
    },
    /// A tensor's view does not fit its storage.
    #[error("tensor {name}: {what}")]
    Tensor {
        /// The state-dict key.
        name: String,
        /// What went wrong.
        what: String,
    },
}

/// Element values of a tensor.
#[derive(Debug, Clone, PartialEq)]
pub enum TensorValues {
    /// `torch.FloatStorage`.
    F32(Vec<f32>),
    /// `torch.LongStorage`.
    I64(Vec<i64>),
}

/// One tensor of the state dict, contiguous in row-major order.
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    /// Dimensions.
    pub shape: Vec<usize>,
    /// Elements, row-major.
    pub values: TensorValues,
}

impl Tensor {
    /// Number of elements.
    pub fn numel(&self) -> usize {
        self.shape.iter().product()
    }

    /// The float elements, if this is a float tensor.
    pub fn f32s(&self) -> Option<&[f32]> {
        match &self.values {
            TensorValues::F32(v) => Some(v),
            TensorValues::I64(_) => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Val {
    None,
    Bool(bool),
    Int(i64),
    BigInt(Vec<u8>),
    Float(f64),
    Str(String),
    Tuple(Vec<Val>),
    List(Vec<Val>),
    Dict(Vec<(Val, Val)>),
    Global(String, String),
    Storage { key: String, kind: StorageKind, numel: usize },
    Tensor { key: String, kind: StorageKind, numel: usize, offset: usize, shape: Vec<usize>, stride: Vec<usize> },
    Mark,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StorageKind {
    Float,
    Long,
}

impl StorageKind {
    fn elem_size(self) -> usize {
        match self {
            StorageKind::Float => 4,
            StorageKind::Long => 8,
        }
    }
}

struct Unpickler<'a> {
    buf: &'a [u8],
    pos: usize,
    stack: Vec<Val>,
    memo: BTreeMap<u32, Val>,
    /// Values copied out of the memo so far (see [`Unpickler::copy_budget`]).
    copied: usize,
}

/// Values in `v`, itself included, counted without recursion; stops once past `cap`.
fn count_values(v: &Val, cap: usize) -> usize {
    let mut n = 0;
    let mut work = vec![v];
    while let Some(v) = work.pop() {
        n += 1;
        if n > cap {
            break;
        }
        match v {
            Val::Tuple(items) | Val::List(items) => work.extend(items.iter()),
            Val::Dict(pairs) => work.extend(pairs.iter().flat_map(|(k, x)| [k, x])),
            _ => {}
        }
    }
    n
}

impl<'a> Unpickler<'a> {
    fn err<T>(&self, at: usize, what: impl Into<String>) -> Result<T, PthError> {
        Err(PthError::Pickle { offset: at, what: what.into() })
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], PthError> {
        if self.buf.len() - self.pos < n {
            return self.err(self.pos, format!("truncated: {n} more bytes needed"));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn u8(&mut self) -> Result<u8, PthError> {
        Ok(self.take(1)?[0])
    }

    fn u32(&mut self) -> Result<u32, PthError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn line(&mut self) -> Result<String, PthError> {
        let start = self.pos;
        let Some(len) = self.buf[self.pos..].iter().position(|&b| b == b'\n') else {
            return self.err(start, "unterminated GLOBAL name");
        };
        let s = std::str::from_utf8(&self.buf[start..start + len])
            .map_err(|_| PthError::Pickle { offset: start, what: "GLOBAL name is not UTF-8".into() })?
            .to_string();
        self.pos += len + 1;
        Ok(s)
    }

    fn pop(&mut self, at: usize) -> Result<Val, PthError> {
        match self.stack.pop() {
            Some(Val::Mark) | None => self.err(at, "stack underflow"),
            Some(v) => Ok(v),
        }
    }

    fn pop_mark(&mut self, at: usize) -> Result<Vec<Val>, PthError> {
        let Some(m) = self.stack.iter().rposition(|v| *v == Val::Mark) else {
            return self.err(at, "no MARK on the stack");
        };
        let items = self.stack.split_off(m + 1);
        self.stack.pop();
        Ok(items)
    }

    fn put(&mut self, idx: u32, at: usize) -> Result<(), PthError> {
        let Some(top) = self.stack.last() else {
            return self.err(at, "PUT on an empty stack");
        };
        self.memo.insert(idx, top.clone());
        Ok(())
    }

    /// How many values memo look-ups may copy in all: a few per byte of the file. Each `GET`
    /// copies its value, so nested look-ups could otherwise expand a few hundred bytes
    /// exponentially.
    fn copy_budget(&self) -> usize {
        4 * self.buf.len() + (1 << 16)
    }

    fn get(&mut self, idx: u32, at: usize) -> Result<(), PthError> {
        let Some(v) = self.memo.get(&idx) else {
            return self.err(at, format!("memo {idx} is not set"));
        };
        let budget = self.copy_budget();
        self.copied = self.copied.saturating_add(count_values(v, budget));
        if self.copied > budget {
            return self.err(at, format!("memo look-ups copy more than {budget} values"));
        }
        let v = v.clone();
        self.stack.push(v);
        Ok(())
    }

    /// Runs one pickle record to its STOP and returns the value.
    fn load(&mut self) -> Result<Val, PthError> {
        self.stack.clear();
        self.memo.clear();
        loop {
            let at = self.pos;
            let op = self.u8()?;
            match op {
                0x80 => {
                    let p = self.u8()?;
                    if p > 2 {
                        return self.err(at, format!("pickle protocol {p} (legacy checkpoints use 2)"));
                    }
                }
                b'.' => return self.pop(at),
                b'(' => self.stack.push(Val::Mark),
                b'N' => self.stack.push(Val::None),
                0x88 => self.stack.push(Val::Bool(true)),
                0x89 => self.stack.push(Val::Bool(false)),
                b'K' => {
                    let v = self.u8()?;
                    self.stack.push(Val::Int(v as i64))
                }
                b'M' => {
                    let b = self.take(2)?;
                    self.stack.push(Val::Int(u16::from_le_bytes([b[0], b[1]]) as i64))
                }
                b'J' => {
                    let v = self.u32()? as i32;
                    self.stack.push(Val::Int(v as i64))
                }
                0x8a => {
                    let n = self.u8()? as usize;
                    let b = self.take(n)?;
                    if n <= 8 {
                        let mut v: i64 = 0;
                        for (i, &x) in b.iter().enumerate() {
                            v |= (x as i64) << (8 * i);
                        }
                        if n > 0 && n < 8 && b[n - 1] & 0x80 != 0 {
                            v -= 1i64 << (8 * n);
                        }
                        self.stack.push(Val::Int(v))
                    } else {
                        self.stack.push(Val::BigInt(b.to_vec()))
                    }
                }
                b'G' => {
                    let b = self.take(8)?;
                    let mut a = [0u8; 8];
                    a.copy_from_slice(b);
                    self.stack.push(Val::Float(f64::from_be_bytes(a)))
                }
                b'X' => {
                    let n = self.u32()? as usize;
                    let b = self.take(n)?;
                    let s = std::str::from_utf8(b)
                        .map_err(|_| PthError::Pickle { offset: at, what: "string is not UTF-8".into() })?;
                    self.stack.push(Val::Str(s.to_string()))
                }
                b'U' => {
                    let n = self.u8()? as usize;
                    let b = self.take(n)?;
                    self.stack.push(Val::Str(String::from_utf8_lossy(b).into_owned()))
                }
                b'q' => {
                    let i = self.u8()? as u32;
                    self.put(i, at)?
                }
                b'r' => {
                    let i = self.u32()?;
                    self.put(i, at)?
                }
                b'h' => {
                    let i = self.u8()? as u32;
                    self.get(i, at)?
                }
                b'j' => {
                    let i = self.u32()?;
                    self.get(i, at)?
                }
                b'}' => self.stack.push(Val::Dict(Vec::new())),
                b']' => self.stack.push(Val::List(Vec::new())),
                b')' => self.stack.push(Val::Tuple(Vec::new())),
                b't' => {
                    let items = self.pop_mark(at)?;
                    self.stack.push(Val::Tuple(items))
                }
                0x85..=0x87 => {
                    let n = (op - 0x84) as usize;
                    if self.stack.len() < n || self.stack[self.stack.len() - n..].contains(&Val::Mark) {
                        return self.err(at, "stack underflow in TUPLEn");
                    }
                    let items = self.stack.split_off(self.stack.len() - n);
                    self.stack.push(Val::Tuple(items))
                }
                b'a' => {
                    let v = self.pop(at)?;
                    match self.stack.last_mut() {
                        Some(Val::List(l)) => l.push(v),
                        _ => return self.err(at, "APPEND to a non-list"),
                    }
                }
                b'e' => {
                    let items = self.pop_mark(at)?;
                    match self.stack.last_mut() {
                        Some(Val::List(l)) => l.extend(items),
                        _ => return self.err(at, "APPENDS to a non-list"),
                    }
                }
                b's' => {
                    let v = self.pop(at)?;
                    let k = self.pop(at)?;
                    match self.stack.last_mut() {
                        Some(Val::Dict(d)) => d.push((k, v)),
                        _ => return self.err(at, "SETITEM on a non-dict"),
                    }
                }
                b'u' => {
                    let items = self.pop_mark(at)?;
                    if items.len() % 2 != 0 {
                        return self.err(at, "SETITEMS with an odd number of items");
                    }
                    let Some(Val::Dict(d)) = self.stack.last_mut() else {
                        return self.err(at, "SETITEMS on a non-dict");
                    };
                    let mut it = items.into_iter();
                    while let (Some(k), Some(v)) = (it.next(), it.next()) {
                        d.push((k, v));
                    }
                }
                b'c' => {
                    let module = self.line()?;
                    let name = self.line()?;
                    let known = matches!(
                        (module.as_str(), name.as_str()),
                        ("collections", "OrderedDict")
                            | ("torch._utils", "_rebuild_tensor_v2")
                            | ("torch", "FloatStorage")
                            | ("torch", "LongStorage")
                    );
                    if !known {
                        return self.err(at, format!("unsupported global {module}.{name}"));
                    }
                    self.stack.push(Val::Global(module, name))
                }
                b'Q' => {
                    let pid = self.pop(at)?;
                    let v = self.persistent(pid, at)?;
                    self.stack.push(v)
                }
                b'R' => {
                    let args = self.pop(at)?;
                    let f = self.pop(at)?;
                    let v = self.reduce(f, args, at)?;
                    self.stack.push(v)
                }
                b'b' => {
                    // BUILD: an OrderedDict's `_metadata` attribute; the state is not needed.
                    let _state = self.pop(at)?;
                    if self.stack.is_empty() {
                        return self.err(at, "BUILD on an empty stack");
                    }
                }
                _ => return self.err(at, format!("unsupported opcode 0x{op:02x}")),
            }
        }
    }

    fn persistent(&self, pid: Val, at: usize) -> Result<Val, PthError> {
        let Val::Tuple(t) = pid else {
            return self.err(at, "persistent id is not a tuple");
        };
        match t.as_slice() {
            [Val::Str(tag), Val::Global(_, ty), Val::Str(key), Val::Str(_location), Val::Int(n), _view]
                if tag == "storage" && *n >= 0 =>
            {
                let kind = match ty.as_str() {
                    "FloatStorage" => StorageKind::Float,
                    "LongStorage" => StorageKind::Long,
                    other => return self.err(at, format!("unsupported storage type {other}")),
                };
                Ok(Val::Storage { key: key.clone(), kind, numel: *n as usize })
            }
            _ => self.err(at, "persistent id is not ('storage', type, key, location, numel, view)"),
        }
    }

    fn reduce(&self, f: Val, args: Val, at: usize) -> Result<Val, PthError> {
        let Val::Global(module, name) = f else {
            return self.err(at, "REDUCE of a non-callable");
        };
        let Val::Tuple(args) = args else {
            return self.err(at, "REDUCE arguments are not a tuple");
        };
        let ints = |v: &Val| -> Option<Vec<usize>> {
            match v {
                Val::Tuple(t) => t
                    .iter()
                    .map(|x| match x {
                        Val::Int(i) if *i >= 0 => Some(*i as usize),
                        _ => None,
                    })
                    .collect(),
                _ => None,
            }
        };
        match (module.as_str(), name.as_str()) {
            ("collections", "OrderedDict") if args.is_empty() => Ok(Val::Dict(Vec::new())),
            ("torch._utils", "_rebuild_tensor_v2") => {
                let (Some(Val::Storage { key, kind, numel }), Some(Val::Int(offset)), Some(size), Some(stride)) =
                    (args.first(), args.get(1), args.get(2).and_then(ints), args.get(3).and_then(ints))
                else {
                    return self.err(at, "_rebuild_tensor_v2 arguments are not (storage, offset, size, stride, ...)");
                };
                if *offset < 0 || size.len() != stride.len() {
                    return self.err(at, "_rebuild_tensor_v2 with a negative offset or mismatched stride");
                }
                Ok(Val::Tensor {
                    key: key.clone(),
                    kind: *kind,
                    numel: *numel,
                    offset: *offset as usize,
                    shape: size,
                    stride,
                })
            }
            _ => self.err(at, format!("unsupported call {module}.{name}")),
        }
    }
}

/// The pickled magic number of legacy checkpoints, `0x1950a86a20f9469cfc6c`, little-endian.
const MAGIC: [u8; 10] = [0x6c, 0xfc, 0x9c, 0x46, 0xf9, 0x20, 0x6a, 0xa8, 0x50, 0x19];

/// Reads a legacy checkpoint file into `name → tensor`.
pub fn load_legacy_pth(path: &Path) -> Result<BTreeMap<String, Tensor>, PthError> {
    let buf = std::fs::read(path).map_err(|source| PthError::Io { path: path.display().to_string(), source })?;
    parse_legacy_pth(&buf).map_err(|e| match e {
        PthError::NotLegacy(what) => PthError::NotLegacy(format!("{}: {what}", path.display())),
        other => other,
    })
}

/// Parses a legacy checkpoint held in memory.
pub fn parse_legacy_pth(buf: &[u8]) -> Result<BTreeMap<String, Tensor>, PthError> {
    if buf.starts_with(b"PK") {
        return Err(PthError::NotLegacy("a zip-format checkpoint (PyTorch ≥ 1.6)".into()));
    }
    let mut u = Unpickler { buf, pos: 0, stack: Vec::new(), memo: BTreeMap::new(), copied: 0 };
    match u.load() {
        Ok(Val::BigInt(b)) if b == MAGIC => {}
        Ok(_) => return Err(PthError::NotLegacy("wrong magic number".into())),
        Err(_) => return Err(PthError::NotLegacy("no pickled magic number at the start".into())),
    }
    match u.load()? {
        Val::Int(1001) => {}
        other => return Err(PthError::NotLegacy(format!("format version {other:?}, expected 1001"))),
    }
    let info_at = u.pos;
    let Val::Dict(info) = u.load()? else {
        return Err(PthError::Pickle { offset: info_at, what: "system info is not a dict".into() });
    };
    let little = info.iter().any(|(k, v)| *k == Val::Str("little_endian".into()) && *v == Val::Bool(true));
    if !little {
        return Err(PthError::NotLegacy("written on a big-endian machine".into()));
    }
    let obj_at = u.pos;
    let Val::Dict(entries) = u.load()? else {
        return Err(PthError::Pickle { offset: obj_at, what: "the saved object is not a state dict".into() });
    };
    let keys_at = u.pos;
    let Val::List(keys) = u.load()? else {
        return Err(PthError::Pickle { offset: keys_at, what: "storage key list missing".into() });
    };
    // Declared storages, from the tensors' persistent ids (first declaration wins).
    let mut declared: BTreeMap<String, (StorageKind, usize)> = BTreeMap::new();
    for (_, v) in &entries {
        if let Val::Tensor { key, kind, numel, .. } = v {
            declared.entry(key.clone()).or_insert((*kind, *numel));
        }
    }
    let mut pos = u.pos;
    let mut data: BTreeMap<String, TensorValues> = BTreeMap::new();
    for k in keys {
        let Val::Str(key) = k else {
            return Err(PthError::Pickle { offset: keys_at, what: "storage key is not a string".into() });
        };
        let Some(&(kind, numel)) = declared.get(&key) else {
            return Err(PthError::Storage { key, what: "listed but used by no tensor".into() });
        };
        if buf.len() - pos < 8 {
            return Err(PthError::Storage { key, what: "element count truncated".into() });
        }
        let mut n8 = [0u8; 8];
        n8.copy_from_slice(&buf[pos..pos + 8]);
        let n = u64::from_le_bytes(n8);
        pos += 8;
        if n != numel as u64 {
            return Err(PthError::Storage { key, what: format!("{n} elements stored, {numel} declared") });
        }
        let bytes = numel * kind.elem_size();
        if buf.len() - pos < bytes {
            return Err(PthError::Storage {
                key,
                what: format!("data truncated: {} of {bytes} bytes present", buf.len() - pos),
            });
        }
        let raw = &buf[pos..pos + bytes];
        pos += bytes;
        let vals = match kind {
            StorageKind::Float => {
                TensorValues::F32(raw.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
            }
            StorageKind::Long => TensorValues::I64(
                raw.chunks_exact(8)
                    .map(|c| i64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
                    .collect(),
            ),
        };
        data.insert(key, vals);
    }
    let mut out = BTreeMap::new();
    for (k, v) in entries {
        let Val::Str(name) = k else {
            return Err(PthError::Pickle { offset: obj_at, what: "state dict key is not a string".into() });
        };
        let Val::Tensor { key, offset, shape, stride, .. } = v else {
            return Err(PthError::Tensor { name, what: "value is not a tensor".into() });
        };
        let Some(storage) = data.get(&key) else {
            return Err(PthError::Tensor { name, what: format!("storage {key} has no data") });
        };
        let values = gather(storage, offset, &shape, &stride).ok_or_else(|| PthError::Tensor {
            name: name.clone(),
            what: format!("view {shape:?} / {stride:?} at {offset} exceeds its storage"),
        })?;
        out.insert(name, Tensor { shape, values });
    }
    Ok(out)
}

fn gather(storage: &TensorValues, offset: usize, shape: &[usize], stride: &[usize]) -> Option<TensorValues> {
    let len = match storage {
        TensorValues::F32(v) => v.len(),
        TensorValues::I64(v) => v.len(),
    };
    let numel: usize = shape.iter().product();
    if numel == 0 {
        return Some(match storage {
            TensorValues::F32(_) => TensorValues::F32(Vec::new()),
            TensorValues::I64(_) => TensorValues::I64(Vec::new()),
        });
    }
    let last = shape.iter().zip(stride).try_fold(offset, |acc, (&d, &s)| acc.checked_add((d - 1).checked_mul(s)?))?;
    if last >= len {
        return None;
    }
    let mut idx = Vec::with_capacity(numel);
    let mut counter = vec![0usize; shape.len()];
    for _ in 0..numel {
        idx.push(offset + counter.iter().zip(stride).map(|(c, s)| c * s).sum::<usize>());
        for d in (0..shape.len()).rev() {
            counter[d] += 1;
            if counter[d] < shape[d] {
                break;
            }
            counter[d] = 0;
        }
    }
    Some(match storage {
        TensorValues::F32(v) => TensorValues::F32(idx.iter().map(|&i| v[i]).collect()),
        TensorValues::I64(v) => TensorValues::I64(idx.iter().map(|&i| v[i]).collect()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (issue 27): each memo `GET` deep-copied its value, so 40 levels of "a tuple of
    /// two copies of the previous level" (~250 bytes) made 2⁴⁰ values.
    #[test]
    fn memo_copies_are_bounded() {
        let mut p = vec![0x80, 2, b')', b'q', 0];
        for k in 1..=40u8 {
            p.extend_from_slice(&[b'h', k - 1, b'h', k - 1, 0x86, b'q', k]);
        }
        p.push(b'.');
        let mut u = Unpickler { buf: &p, pos: 0, stack: Vec::new(), memo: BTreeMap::new(), copied: 0 };
        match u.load() {
            Err(PthError::Pickle { what, .. }) => assert!(what.contains("memo look-ups copy"), "{what}"),
            other => panic!("{other:?}"),
        }
        // A few levels are fine.
        let mut p = vec![0x80, 2, b')', b'q', 0];
        for k in 1..=4u8 {
            p.extend_from_slice(&[b'h', k - 1, b'h', k - 1, 0x86, b'q', k]);
        }
        p.push(b'.');
        let mut u = Unpickler { buf: &p, pos: 0, stack: Vec::new(), memo: BTreeMap::new(), copied: 0 };
        assert_eq!(count_values(&u.load().unwrap(), usize::MAX), 31);
    }
}
