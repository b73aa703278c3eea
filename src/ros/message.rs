//! The traits every ROS 1 message and service type implements (types live in [`super::msgs`]).

use super::wire::{Reader, WireError, Writer};

/// A ROS 1 message type.
pub trait RosMessage: Sized + Clone + Send + Sync + 'static {
    /// `pkg/Type`, e.g. `geometry_msgs/Twist`.
    const TYPE: &'static str;
    /// The md5sum ROS computes for the type (from the vendored `msg/` definitions).
    fn md5() -> &'static str;
    /// The full `message_definition` of the connection header (the type's text followed by
    /// every nested type's, genmsg's layout).
    fn definition() -> &'static str;
    /// Appends the serialised message.
    fn encode(&self, w: &mut Writer);
    /// Reads one message (bounded: lengths are checked against the bytes left).
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError>;

    /// The serialised message.
    fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::new();
        self.encode(&mut w);
        w.buf
    }

    /// Decodes a whole buffer; trailing bytes are an error.
    fn from_bytes(b: &[u8]) -> Result<Self, WireError> {
        let mut r = Reader::new(b);
        let m = Self::decode(&mut r)?;
        r.finish()?;
        Ok(m)
    }
}

/// A ROS 1 service type.
pub trait RosService: Send + Sync + 'static {
    /// `pkg/Type`, e.g. `nav_msgs/GetPlan`.
    const TYPE: &'static str;
    /// Request.
    type Request: RosMessage;
    /// Response.
    type Response: RosMessage;
    /// The service md5sum (of the request and response texts together, as genmsg computes it).
    fn md5() -> &'static str;
}
