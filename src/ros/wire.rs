//! ROS 1 serialisation primitives: little-endian scalars, `uint32`-length-prefixed strings and
//! arrays, `time`/`duration` as two 32-bit fields. The reader never trusts a length: an array or
//! string must fit in the bytes that remain before anything is allocated, so a 60-byte message
//! claiming 0xFFFFFFFF floats is an error, not an abort.

/// Why bytes could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum WireError {
    /// Fewer bytes than the field needs.
    #[error("truncated: {field} needs {needed} bytes, {left} left")]
    Truncated {
        /// What was being read.
        field: &'static str,
        /// Bytes needed.
        needed: u64,
        /// Bytes left.
        left: usize,
    },
    /// A string is not UTF-8.
    #[error("{0} is not UTF-8")]
    Utf8(&'static str),
    /// Bytes left over after the message.
    #[error("{0} bytes left over after the message")]
    Trailing(usize),
    /// A value outside its domain (a fixed array of the wrong length, a bad enum…).
    #[error("invalid {field}: {what}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What is wrong.
        what: String,
    },
}

/// A bounded reader over one message's bytes.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

macro_rules! scalar {
    ($name:ident, $t:ty, $n:expr) => {
        /// Reads one little-endian value.
        pub fn $name(&mut self, field: &'static str) -> Result<$t, WireError> {
            let b = self.take($n, field)?;
            let mut a = [0u8; $n];
            a.copy_from_slice(b);
            Ok(<$t>::from_le_bytes(a))
        }
    };
}

impl<'a> Reader<'a> {
    /// A reader over `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], WireError> {
        if self.remaining() < n {
            return Err(WireError::Truncated { field, needed: n as u64, left: self.remaining() });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    scalar!(u16, u16, 2);
    scalar!(i16, i16, 2);
    scalar!(u32, u32, 4);
    scalar!(i32, i32, 4);
    scalar!(u64, u64, 8);
    scalar!(i64, i64, 8);
    scalar!(f32, f32, 4);
    scalar!(f64, f64, 8);

    /// `uint8` / `byte` / `char`.
    pub fn u8(&mut self, field: &'static str) -> Result<u8, WireError> {
        Ok(self.take(1, field)?[0])
    }

    /// `int8`.
    pub fn i8(&mut self, field: &'static str) -> Result<i8, WireError> {
        Ok(self.take(1, field)?[0] as i8)
    }

    /// `bool` (any non-zero byte is true, as roscpp reads it).
    pub fn bool(&mut self, field: &'static str) -> Result<bool, WireError> {
        Ok(self.take(1, field)?[0] != 0)
    }

    /// An array length whose elements take at least `elem_size` bytes each: checked against the
    /// bytes left before the caller allocates.
    pub fn len(&mut self, field: &'static str, elem_size: usize) -> Result<usize, WireError> {
        let n = self.u32(field)? as u64;
        let needed = n * elem_size.max(1) as u64;
        if needed > self.remaining() as u64 {
            return Err(WireError::Truncated { field, needed, left: self.remaining() });
        }
        Ok(n as usize)
    }

    /// `string`.
    pub fn string(&mut self, field: &'static str) -> Result<String, WireError> {
        let n = self.len(field, 1)?;
        let b = self.take(n, field)?;
        std::str::from_utf8(b).map(str::to_string).map_err(|_| WireError::Utf8(field))
    }

    /// `uint8[]` / `int8[]` as raw bytes.
    pub fn bytes(&mut self, field: &'static str) -> Result<Vec<u8>, WireError> {
        let n = self.len(field, 1)?;
        Ok(self.take(n, field)?.to_vec())
    }

    /// `float32[]`.
    pub fn f32s(&mut self, field: &'static str) -> Result<Vec<f32>, WireError> {
        let n = self.len(field, 4)?;
        let b = self.take(n * 4, field)?;
        Ok(b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
    }

    /// `float64[N]` of a fixed size (no length prefix).
    pub fn f64_fixed<const N: usize>(&mut self, field: &'static str) -> Result<[f64; N], WireError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(field)?;
        }
        Ok(out)
    }

    /// `time` / `duration`: (secs, nsecs).
    pub fn time(&mut self, field: &'static str) -> Result<(u32, u32), WireError> {
        Ok((self.u32(field)?, self.u32(field)?))
    }

    /// Errors unless every byte was consumed.
    pub fn finish(&self) -> Result<(), WireError> {
        match self.remaining() {
            0 => Ok(()),
            n => Err(WireError::Trailing(n)),
        }
    }
}

/// A writer appending to a byte vector.
#[derive(Debug, Default, Clone)]
pub struct Writer {
    /// The bytes written.
    pub buf: Vec<u8>,
}

impl Writer {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Raw bytes.
    pub fn put(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }
    /// `uint8`.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// `int8`.
    pub fn i8(&mut self, v: i8) {
        self.buf.push(v as u8);
    }
    /// `bool`.
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }
    /// `uint16`.
    pub fn u16(&mut self, v: u16) {
        self.put(&v.to_le_bytes());
    }
    /// `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.put(&v.to_le_bytes());
    }
    /// `int32`.
    pub fn i32(&mut self, v: i32) {
        self.put(&v.to_le_bytes());
    }
    /// `uint64`.
    pub fn u64(&mut self, v: u64) {
        self.put(&v.to_le_bytes());
    }
    /// `int64`.
    pub fn i64(&mut self, v: i64) {
        self.put(&v.to_le_bytes());
    }
    /// `float32`.
    pub fn f32(&mut self, v: f32) {
        self.put(&v.to_le_bytes());
    }
    /// `float64`.
    pub fn f64(&mut self, v: f64) {
        self.put(&v.to_le_bytes());
    }
    /// An array length.
    pub fn len(&mut self, n: usize) {
        self.u32(n as u32);
    }
    /// `string`.
    pub fn string(&mut self, s: &str) {
        self.len(s.len());
        self.put(s.as_bytes());
    }
    /// `uint8[]`.
    pub fn bytes(&mut self, b: &[u8]) {
        self.len(b.len());
        self.put(b);
    }
    /// `float32[]`.
    pub fn f32s(&mut self, v: &[f32]) {
        self.len(v.len());
        for x in v {
            self.f32(*x);
        }
    }
    /// `time` / `duration`.
    pub fn time(&mut self, t: (u32, u32)) {
        self.u32(t.0);
        self.u32(t.1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oversized_lengths_are_refused_before_allocating() {
        // 60 bytes claiming 0xFFFFFFFF floats.
        let mut b = vec![0xff, 0xff, 0xff, 0xff];
        b.extend([0u8; 56]);
        let mut r = Reader::new(&b);
        assert!(matches!(r.f32s("ranges"), Err(WireError::Truncated { field: "ranges", .. })));
        let mut r = Reader::new(&[3, 0, 0, 0, b'a', b'b']);
        assert!(r.string("frame_id").is_err());
    }

    #[test]
    fn round_trip_of_every_primitive() {
        let mut w = Writer::new();
        w.u8(7);
        w.i8(-3);
        w.bool(true);
        w.u32(0xdeadbeef);
        w.i32(-5);
        w.f64(1.5);
        w.string("map");
        w.f32s(&[1.0, f32::INFINITY]);
        w.time((12, 34));
        let mut r = Reader::new(&w.buf);
        assert_eq!(r.u8("a").unwrap(), 7);
        assert_eq!(r.i8("b").unwrap(), -3);
        assert!(r.bool("c").unwrap());
        assert_eq!(r.u32("d").unwrap(), 0xdeadbeef);
        assert_eq!(r.i32("e").unwrap(), -5);
        assert_eq!(r.f64("f").unwrap(), 1.5);
        assert_eq!(r.string("g").unwrap(), "map");
        assert_eq!(r.f32s("h").unwrap(), vec![1.0, f32::INFINITY]);
        assert_eq!(r.time("i").unwrap(), (12, 34));
        r.finish().unwrap();
        let mut r = Reader::new(&[1, 2]);
        r.u8("x").unwrap();
        assert_eq!(r.finish(), Err(WireError::Trailing(1)));
    }
}
