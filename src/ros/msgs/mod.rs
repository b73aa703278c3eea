//! The ROS 1 message and service types the bridge speaks, one module per ROS package.
//!
//! Every type implements [`RosMessage`](super::message::RosMessage) (services:
//! [`RosService`](super::message::RosService)); its md5sum and `message_definition` are computed
//! at run time, once, from the verbatim ROS definitions vendored under `msg/` ([`genmsg`]), so
//! they cannot drift from the texts. (De)serialisation goes through the bounded
//! [`Reader`] / [`Writer`]: no length read off the wire is trusted before allocating, fixed arrays
//! are read exactly, and decoding never panics.
//!
//! Fields map to Rust as: `uint8`…`float64` → the same-width Rust scalar, `string` → `String`,
//! `time` / `duration` → [`Time`] / [`Duration`], `T[]` → `Vec<T>` (`uint8[]` → `Vec<u8>`,
//! `int8[]` → `Vec<i8>`, both copied in bulk), `T[N]` → `[T; N]`, a nested message → its struct.
//! Field names are the ROS names, lower-cased where ROS capitalises them (`CameraInfo::k` is `K`).

use super::wire::{Reader, WireError, Writer};

pub mod genmsg;

pub use genmsg::{definition, md5sum};

/// A value that can be a field of a message: its wire encoding, its exact encoded length and its
/// bounded decoding. Implemented for the ROS builtin types, arrays of fields and every message.
pub trait Field: Sized {
    /// The fewest bytes an encoded value takes (what an array length is checked against before
    /// allocating: a `float32[]` of `n` elements needs `4 n` bytes left).
    const MIN_LEN: usize;

    /// The encoded length in bytes.
    fn encoded_len(&self) -> usize;

    /// Appends the encoded value.
    fn put(&self, w: &mut Writer);

    /// Reads one value; `field` names it in errors.
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError>;

    /// The encoded length of the elements of an array (no length prefix); scalars override it.
    fn slice_len(v: &[Self]) -> usize {
        v.iter().map(Field::encoded_len).sum()
    }

    /// Appends a variable-length array: `uint32` length, then the elements (scalars copy in bulk).
    fn put_slice(v: &[Self], w: &mut Writer) {
        w.len(v.len());
        for x in v {
            x.put(w);
        }
    }

    /// Reads a variable-length array, its length checked against the bytes left first.
    fn get_vec(r: &mut Reader<'_>, field: &'static str) -> Result<Vec<Self>, WireError> {
        let n = r.len(field, Self::MIN_LEN)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(Self::get(r, field)?);
        }
        Ok(v)
    }
}

macro_rules! scalar_field {
    ($($t:ty),*) => {$(
        impl Field for $t {
            const MIN_LEN: usize = std::mem::size_of::<$t>();
            fn encoded_len(&self) -> usize {
                Self::MIN_LEN
            }
            fn put(&self, w: &mut Writer) {
                w.put(&self.to_le_bytes());
            }
            fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
                const N: usize = std::mem::size_of::<$t>();
                let mut a = [0u8; N];
                a.copy_from_slice(r.take(N, field)?);
                Ok(<$t>::from_le_bytes(a))
            }
            fn slice_len(v: &[Self]) -> usize {
                v.len() * Self::MIN_LEN
            }
            fn put_slice(v: &[Self], w: &mut Writer) {
                w.len(v.len());
                w.buf.reserve(v.len() * Self::MIN_LEN);
                for x in v {
                    w.buf.extend_from_slice(&x.to_le_bytes());
                }
            }
            fn get_vec(r: &mut Reader<'_>, field: &'static str) -> Result<Vec<Self>, WireError> {
                const N: usize = std::mem::size_of::<$t>();
                let n = r.len(field, N)?;
                let b = r.take(n * N, field)?;
                Ok(b.chunks_exact(N)
                    .map(|c| {
                        let mut a = [0u8; N];
                        a.copy_from_slice(c);
                        <$t>::from_le_bytes(a)
                    })
                    .collect())
            }
        }
    )*};
}

scalar_field!(u16, i16, u32, i32, u64, i64, f32, f64);

impl Field for u8 {
    const MIN_LEN: usize = 1;
    fn encoded_len(&self) -> usize {
        1
    }
    fn put(&self, w: &mut Writer) {
        w.u8(*self);
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        r.u8(field)
    }
    fn slice_len(v: &[Self]) -> usize {
        v.len()
    }
    fn put_slice(v: &[Self], w: &mut Writer) {
        w.bytes(v);
    }
    fn get_vec(r: &mut Reader<'_>, field: &'static str) -> Result<Vec<Self>, WireError> {
        r.bytes(field)
    }
}

impl Field for i8 {
    const MIN_LEN: usize = 1;
    fn encoded_len(&self) -> usize {
        1
    }
    fn put(&self, w: &mut Writer) {
        w.i8(*self);
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        r.i8(field)
    }
    fn slice_len(v: &[Self]) -> usize {
        v.len()
    }
    fn put_slice(v: &[Self], w: &mut Writer) {
        w.len(v.len());
        w.buf.extend(v.iter().map(|&x| x as u8));
    }
    fn get_vec(r: &mut Reader<'_>, field: &'static str) -> Result<Vec<Self>, WireError> {
        let n = r.len(field, 1)?;
        Ok(r.take(n, field)?.iter().map(|&x| x as i8).collect())
    }
}

impl Field for bool {
    const MIN_LEN: usize = 1;
    fn encoded_len(&self) -> usize {
        1
    }
    fn put(&self, w: &mut Writer) {
        w.bool(*self);
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        r.bool(field)
    }
}

impl Field for String {
    const MIN_LEN: usize = 4;
    fn encoded_len(&self) -> usize {
        4 + self.len()
    }
    fn put(&self, w: &mut Writer) {
        w.string(self);
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        r.string(field)
    }
}

impl<T: Field> Field for Vec<T> {
    const MIN_LEN: usize = 4;
    fn encoded_len(&self) -> usize {
        4 + T::slice_len(self)
    }
    fn put(&self, w: &mut Writer) {
        T::put_slice(self, w);
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        T::get_vec(r, field)
    }
}

/// A fixed-size array `T[N]`: exactly `N` elements, no length prefix.
impl<T: Field + Copy + Default, const N: usize> Field for [T; N] {
    const MIN_LEN: usize = N * T::MIN_LEN;
    fn encoded_len(&self) -> usize {
        T::slice_len(self)
    }
    fn put(&self, w: &mut Writer) {
        for x in self {
            x.put(w);
        }
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        if r.remaining() < Self::MIN_LEN {
            return Err(WireError::Truncated { field, needed: Self::MIN_LEN as u64, left: r.remaining() });
        }
        let mut out = [T::default(); N];
        for x in &mut out {
            *x = T::get(r, field)?;
        }
        Ok(out)
    }
}

/// ROS `time`: seconds and nanoseconds since the epoch (unsigned).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Time {
    /// Seconds.
    pub sec: u32,
    /// Nanoseconds, normally below 10⁹.
    pub nsec: u32,
}

impl Time {
    /// A time from its two fields.
    pub const fn new(sec: u32, nsec: u32) -> Self {
        Self { sec, nsec }
    }

    /// The wall-clock time now (`ros::WallTime::now()`). A node's ROS time, which follows
    /// `/clock` with `/use_sim_time`, is [`crate::ros::node::Node::now`].
    pub fn wall_now() -> Self {
        let d = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
        Self { sec: d.as_secs() as u32, nsec: d.subsec_nanos() }
    }

    /// Seconds to `time`, nanoseconds rounded as roscpp's `Time::fromSec` does; negative or NaN
    /// is 0 and beyond the `u32` range saturates.
    pub fn from_secs_f64(t: f64) -> Self {
        if t.is_nan() || t <= 0.0 {
            return Self::default();
        }
        let max = Self { sec: u32::MAX, nsec: 999_999_999 };
        let sec = t.floor();
        if sec > u32::MAX as f64 {
            return max;
        }
        let nsec = ((t - sec) * 1e9).round();
        if nsec >= 1e9 {
            return if sec >= u32::MAX as f64 { max } else { Self { sec: sec as u32 + 1, nsec: 0 } };
        }
        Self { sec: sec as u32, nsec: nsec as u32 }
    }

    /// The time in seconds.
    pub fn to_secs_f64(self) -> f64 {
        self.sec as f64 + self.nsec as f64 * 1e-9
    }
}

/// ROS `duration`: signed seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds (in `[0, 10⁹)` when built by [`Duration::from_secs_f64`]).
    pub nsec: i32,
}

impl Duration {
    /// A duration from its two fields.
    pub const fn new(sec: i32, nsec: i32) -> Self {
        Self { sec, nsec }
    }

    /// Seconds to `duration` as roscpp's `Duration::fromSec` does: `sec` the floor, `nsec` the
    /// rounded rest in `[0, 10⁹)` (−1.5 s is −2 s + 0.5·10⁹ ns); saturates at the `i32` range,
    /// NaN is 0.
    pub fn from_secs_f64(t: f64) -> Self {
        if t.is_nan() {
            return Self::default();
        }
        let mut sec = t.floor();
        let mut nsec = ((t - sec) * 1e9).round();
        if nsec >= 1e9 {
            sec += 1.0;
            nsec = 0.0;
        }
        if sec < i32::MIN as f64 {
            return Self { sec: i32::MIN, nsec: 0 };
        }
        if sec > i32::MAX as f64 {
            return Self { sec: i32::MAX, nsec: 999_999_999 };
        }
        Self { sec: sec as i32, nsec: nsec as i32 }
    }

    /// The duration in seconds.
    pub fn to_secs_f64(self) -> f64 {
        self.sec as f64 + self.nsec as f64 * 1e-9
    }
}

impl Field for Time {
    const MIN_LEN: usize = 8;
    fn encoded_len(&self) -> usize {
        8
    }
    fn put(&self, w: &mut Writer) {
        w.u32(self.sec);
        w.u32(self.nsec);
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        let (sec, nsec) = r.time(field)?;
        Ok(Self { sec, nsec })
    }
}

impl Field for Duration {
    const MIN_LEN: usize = 8;
    fn encoded_len(&self) -> usize {
        8
    }
    fn put(&self, w: &mut Writer) {
        w.i32(self.sec);
        w.i32(self.nsec);
    }
    fn get(r: &mut Reader<'_>, field: &'static str) -> Result<Self, WireError> {
        Ok(Self { sec: r.i32(field)?, nsec: r.i32(field)? })
    }
}

/// Declares a message struct and implements [`Field`] and
/// [`RosMessage`](super::message::RosMessage) for it, field by field in declaration order (which
/// must be the `.msg` order).
macro_rules! message {
    (
        $(#[$meta:meta])*
        pub struct $name:ident = $ty:literal {
            $($(#[$fmeta:meta])* pub $field:ident: $fty:ty),* $(,)?
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $($(#[$fmeta])* pub $field: $fty,)*
        }

        impl $crate::ros::msgs::Field for $name {
            const MIN_LEN: usize = 0 $(+ <$fty as $crate::ros::msgs::Field>::MIN_LEN)*;

            fn encoded_len(&self) -> usize {
                0 $(+ $crate::ros::msgs::Field::encoded_len(&self.$field))*
            }

            #[allow(unused_variables)]
            fn put(&self, w: &mut $crate::ros::wire::Writer) {
                $($crate::ros::msgs::Field::put(&self.$field, w);)*
            }

            #[allow(unused_variables)]
            fn get(
                r: &mut $crate::ros::wire::Reader<'_>,
                field: &'static str,
            ) -> Result<Self, $crate::ros::wire::WireError> {
                Ok(Self {
                    $($field: $crate::ros::msgs::Field::get(r, concat!($ty, ".", stringify!($field)))?,)*
                })
            }
        }

        impl $crate::ros::message::RosMessage for $name {
            const TYPE: &'static str = $ty;

            fn md5() -> &'static str {
                $crate::ros::msgs::genmsg::expect_md5($ty)
            }

            fn definition() -> &'static str {
                $crate::ros::msgs::genmsg::expect_definition($ty)
            }

            fn encode(&self, w: &mut $crate::ros::wire::Writer) {
                w.buf.reserve($crate::ros::msgs::Field::encoded_len(self));
                $crate::ros::msgs::Field::put(self, w);
            }

            fn decode(r: &mut $crate::ros::wire::Reader<'_>) -> Result<Self, $crate::ros::wire::WireError> {
                $crate::ros::msgs::Field::get(r, $ty)
            }

            fn to_bytes(&self) -> Vec<u8> {
                let mut w = $crate::ros::wire::Writer {
                    buf: Vec::with_capacity($crate::ros::msgs::Field::encoded_len(self)),
                };
                $crate::ros::msgs::Field::put(self, &mut w);
                w.buf
            }
        }
    };
}

/// Declares a service marker type and implements [`RosService`](super::message::RosService).
macro_rules! service {
    ($(#[$meta:meta])* pub struct $name:ident = $ty:literal ($req:ty, $resp:ty);) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub struct $name;

        impl $crate::ros::message::RosService for $name {
            const TYPE: &'static str = $ty;
            type Request = $req;
            type Response = $resp;

            fn md5() -> &'static str {
                $crate::ros::msgs::genmsg::expect_md5($ty)
            }
        }
    };
}

pub mod actionlib_msgs;
pub mod dynamic_reconfigure;
pub mod ferrobase_msgs;
pub mod geometry_msgs;
pub mod map_msgs;
pub mod move_base_msgs;
pub mod nav_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod std_srvs;
pub mod tf2_msgs;
pub mod visualization_msgs;

#[cfg(test)]
mod tests;
