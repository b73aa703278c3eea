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

/// The largest checkpoint file read: 1 GiB.
pub const MAX_CHECKPOINT_BYTES: u64 = 1 << 30;
/// How deep pickled values may nest. A state dict nests four levels (dict, tensor call, its
/// argument tuple, the size tuple); values far deeper would make dropping or copying them
/// recurse deep enough to overflow the stack.
pub const MAX_NESTING: usize = 100;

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
    /// The file is larger than [`MAX_CHECKPOINT_BYTES`].
    #[error("{path}: the file has {size} bytes, more than the {max} bytes accepted")]
    TooLarge {
        /// The file.
        path: String,
        /// Its size in bytes.
        size: u64,
        /// The largest size accepted.
        max: u64,
    },
    /// Values nest deeper than [`MAX_NESTING`] (a state dict nests a few levels).
    #[error("pickle at byte {offset}: values nest deeper than {max} levels")]
    TooDeep {
        /// Byte offset in the file.
        offset: usize,
        /// The deepest nesting accepted.
        max: usize,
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
    /// Values with their nesting depth (0 for a scalar, 1 + the deepest item for a container),
    /// kept at most [`MAX_NESTING`].
    stack: Vec<(Val, usize)>,
    memo: BTreeMap<u32, (Val, usize)>,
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

    fn pop(&mut self, at: usize) -> Result<(Val, usize), PthError> {
        match self.stack.pop() {
            Some((Val::Mark, _)) | None => self.err(at, "stack underflow"),
            Some(v) => Ok(v),
        }
    }

    /// The items above the topmost MARK, and their deepest nesting.
    fn pop_mark(&mut self, at: usize) -> Result<(Vec<Val>, usize), PthError> {
        let Some(m) = self.stack.iter().rposition(|(v, _)| *v == Val::Mark) else {
            return self.err(at, "no MARK on the stack");
        };
        let items = self.stack.split_off(m + 1);
        self.stack.pop();
        let depth = items.iter().map(|&(_, d)| d).max().unwrap_or(0);
        Ok((items.into_iter().map(|(v, _)| v).collect(), depth))
    }

    /// Pushes a scalar.
    fn push(&mut self, v: Val) {
        self.stack.push((v, 0));
    }

    /// The depth of a container holding items of at most `items_depth`, if within [`MAX_NESTING`].
    fn nest(&self, items_depth: usize, at: usize) -> Result<usize, PthError> {
        let d = items_depth + 1;
        if d > MAX_NESTING {
            return Err(PthError::TooDeep { offset: at, max: MAX_NESTING });
        }
        Ok(d)
    }

    /// Charges copying `values` values against [`Unpickler::copy_budget`].
    fn charge_copy(&mut self, values: usize, at: usize) -> Result<(), PthError> {
        let budget = self.copy_budget();
        self.copied = self.copied.saturating_add(values);
        if self.copied > budget {
            return self.err(at, format!("memo copies (PUT and GET) come to more than {budget} values"));
        }
        Ok(())
    }

    fn put(&mut self, idx: u32, at: usize) -> Result<(), PthError> {
        let Some((top, _)) = self.stack.last() else {
            return self.err(at, "PUT on an empty stack");
        };
        // Each PUT stores a copy: under many indices, copies of one large value would otherwise
        // grow with the square of the file's size.
        let n = count_values(top, self.copy_budget());
        self.charge_copy(n, at)?;
        if let Some(top) = self.stack.last() {
            self.memo.insert(idx, top.clone());
        }
        Ok(())
    }

    /// How many values memo stores and look-ups may copy in all: a few per byte of the file.
    /// Each `PUT` and `GET` copies its value, so nested look-ups could otherwise expand a few
    /// hundred bytes exponentially, and stores under many indices quadratically.
    fn copy_budget(&self) -> usize {
        4 * self.buf.len() + 4096
    }

    fn get(&mut self, idx: u32, at: usize) -> Result<(), PthError> {
        let Some((v, _)) = self.memo.get(&idx) else {
            return self.err(at, format!("memo {idx} is not set"));
        };
        let n = count_values(v, self.copy_budget());
        self.charge_copy(n, at)?;
        if let Some(v) = self.memo.get(&idx) {
            self.stack.push(v.clone());
        }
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
                b'.' => return self.pop(at).map(|(v, _)| v),
                b'(' => self.push(Val::Mark),
                b'N' => self.push(Val::None),
                0x88 => self.push(Val::Bool(true)),
                0x89 => self.push(Val::Bool(false)),
                b'K' => {
                    let v = self.u8()?;
                    self.push(Val::Int(v as i64))
                }
                b'M' => {
                    let b = self.take(2)?;
                    self.push(Val::Int(u16::from_le_bytes([b[0], b[1]]) as i64))
                }
                b'J' => {
                    let v = self.u32()? as i32;
                    self.push(Val::Int(v as i64))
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
                        self.push(Val::Int(v))
                    } else {
                        self.push(Val::BigInt(b.to_vec()))
                    }
                }
                b'G' => {
                    let b = self.take(8)?;
                    let mut a = [0u8; 8];
                    a.copy_from_slice(b);
                    self.push(Val::Float(f64::from_be_bytes(a)))
                }
                b'X' => {
                    let n = self.u32()? as usize;
                    let b = self.take(n)?;
                    let s = std::str::from_utf8(b)
                        .map_err(|_| PthError::Pickle { offset: at, what: "string is not UTF-8".into() })?;
                    self.push(Val::Str(s.to_string()))
                }
                b'U' => {
                    let n = self.u8()? as usize;
                    let b = self.take(n)?;
                    self.push(Val::Str(String::from_utf8_lossy(b).into_owned()))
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
                b'}' => self.push(Val::Dict(Vec::new())),
                b']' => self.push(Val::List(Vec::new())),
                b')' => self.push(Val::Tuple(Vec::new())),
                b't' => {
                    let (items, depth) = self.pop_mark(at)?;
                    let depth = self.nest(depth, at)?;
                    self.stack.push((Val::Tuple(items), depth))
                }
                0x85..=0x87 => {
                    let n = (op - 0x84) as usize;
                    if self.stack.len() < n || self.stack[self.stack.len() - n..].iter().any(|(v, _)| *v == Val::Mark) {
                        return self.err(at, "stack underflow in TUPLEn");
                    }
                    let items = self.stack.split_off(self.stack.len() - n);
                    let depth = self.nest(items.iter().map(|&(_, d)| d).max().unwrap_or(0), at)?;
                    self.stack.push((Val::Tuple(items.into_iter().map(|(v, _)| v).collect()), depth))
                }
                b'a' => {
                    let (v, depth) = self.pop(at)?;
                    let depth = self.nest(depth, at)?;
                    match self.stack.last_mut() {
                        Some((Val::List(l), d)) => {
                            l.push(v);
                            *d = (*d).max(depth);
                        }
                        _ => return self.err(at, "APPEND to a non-list"),
                    }
                }
                b'e' => {
                    let (items, depth) = self.pop_mark(at)?;
                    let depth = self.nest(depth, at)?;
                    match self.stack.last_mut() {
                        Some((Val::List(l), d)) => {
                            l.extend(items);
                            *d = (*d).max(depth);
                        }
                        _ => return self.err(at, "APPENDS to a non-list"),
                    }
                }
                b's' => {
                    let (v, vd) = self.pop(at)?;
                    let (k, kd) = self.pop(at)?;
                    let depth = self.nest(vd.max(kd), at)?;
                    match self.stack.last_mut() {
                        Some((Val::Dict(d), dd)) => {
                            d.push((k, v));
                            *dd = (*dd).max(depth);
                        }
                        _ => return self.err(at, "SETITEM on a non-dict"),
                    }
                }
                b'u' => {
                    let (items, depth) = self.pop_mark(at)?;
                    if items.len() % 2 != 0 {
                        return self.err(at, "SETITEMS with an odd number of items");
                    }
                    let depth = self.nest(depth, at)?;
                    let Some((Val::Dict(d), dd)) = self.stack.last_mut() else {
                        return self.err(at, "SETITEMS on a non-dict");
                    };
                    *dd = (*dd).max(depth);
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
                    self.push(Val::Global(module, name))
                }
                b'Q' => {
                    let (pid, _) = self.pop(at)?;
                    let v = self.persistent(pid, at)?;
                    self.push(v)
                }
                b'R' => {
                    let (args, _) = self.pop(at)?;
                    let (f, _) = self.pop(at)?;
                    let v = self.reduce(f, args, at)?;
                    // A storage, a tensor (flat) or an empty OrderedDict.
                    self.push(v)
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
    let buf = crate::files::read_limited(path, MAX_CHECKPOINT_BYTES).map_err(|e| match e {
        crate::files::FileError::Io { path, source } => PthError::Io { path: path.display().to_string(), source },
        crate::files::FileError::TooLarge { path, size, max } => {
            PthError::TooLarge { path: path.display().to_string(), size, max }
        }
    })?;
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
            Err(PthError::Pickle { what, .. }) => assert!(what.contains("memo copies"), "{what}"),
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

    fn unpickle(p: &[u8]) -> Result<Val, PthError> {
        let mut u = Unpickler { buf: p, pos: 0, stack: Vec::new(), memo: BTreeMap::new(), copied: 0 };
        u.load()
    }

    /// Regression (issue 27): 200 000 nested lists (400 kB) unpickled, and dropping them recursed
    /// 200 000 frames deep: a stack overflow aborts the process.
    #[test]
    fn deeply_nested_lists_are_refused_before_they_can_overflow_the_stack() {
        let n = 200_000;
        let mut p = vec![0x80, 2];
        p.extend(std::iter::repeat_n(b']', n));
        p.extend(std::iter::repeat_n(b'a', n - 1));
        p.push(b'.');
        match unpickle(&p) {
            Err(PthError::TooDeep { max, .. }) => assert_eq!(max, MAX_NESTING),
            other => panic!("expected TooDeep, got {other:?}"),
        }
        // Tuples nested by MARKs, and dicts by SETITEM, are bounded the same way.
        let mut p = vec![0x80, 2];
        p.extend(std::iter::repeat_n(b'(', n));
        p.extend(std::iter::repeat_n(b't', n));
        p.push(b'.');
        assert!(matches!(unpickle(&p), Err(PthError::TooDeep { .. })));
        let mut p = vec![0x80, 2];
        p.push(b'}');
        for _ in 1..n {
            p.extend_from_slice(b"K\x01}");
        }
        p.extend(std::iter::repeat_n(b's', n - 1));
        p.push(b'.');
        assert!(matches!(unpickle(&p), Err(PthError::TooDeep { .. })));
        // MAX_NESTING levels are read.
        let mut p = vec![0x80, 2];
        p.extend(std::iter::repeat_n(b']', MAX_NESTING));
        p.extend(std::iter::repeat_n(b'a', MAX_NESTING - 1));
        p.push(b'.');
        assert!(unpickle(&p).is_ok());
    }

    /// Regression (issue 27): each memo `PUT` stores a copy, uncounted, so one list of 100 000
    /// items stored under 100 000 indices (about 700 kB) made 10¹⁰ values.
    #[test]
    fn memo_stores_under_many_indices_are_bounded() {
        let n: u32 = 100_000;
        let mut p = vec![0x80, 2, b']', b'('];
        p.extend((0..n).flat_map(|_| [b'K', 1]));
        p.push(b'e');
        for i in 0..n {
            p.push(b'r');
            p.extend_from_slice(&i.to_le_bytes());
        }
        p.push(b'.');
        match unpickle(&p) {
            Err(PthError::Pickle { what, .. }) => assert!(what.contains("memo copies"), "{what}"),
            other => panic!("expected the copy budget to refuse it, got {:?}", other.map(|v| count_values(&v, 10))),
        }
    }
}
