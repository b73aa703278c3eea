//! XML-RPC over HTTP/1.x, as ROS 1 uses it for the master, the parameter server and every node's
//! slave API: values ([`Value`]), their XML (serialisation and a tolerant, bounded parser), a client
//! ([`call`]) and a thread-per-connection server ([`Server`]).
//!
//! The documents are read with `quick-xml` (its tokens; the XML-RPC grammar is ours), HTTP heads
//! with `httparse`, base64 with `base64`. What stays ferrobase's is the policy, because it is what
//! keeps a node alive on a network where any host is a peer: nothing read from the network is
//! trusted: header and body sizes
//! are capped ([`MAX_RESPONSE_BYTES`], [`MAX_REQUEST_BYTES`], [`MAX_HEADER_BYTES`]), value nesting
//! is capped at [`MAX_DEPTH`], every socket operation has a timeout, and malformed input is a typed
//! error (or, on the server, an XML-RPC fault / HTTP 4xx), never a panic.
//!
//! Parsing rules (what Python's `xmlrpc.client`, rosmaster and roscpp's xmlrpcpp send, and a
//! little more):
//! - `<value>text</value>` without a type element is a string (whitespace kept).
//! - `<i4>`, `<int>` and `<i8>` (also namespaced, e.g. `<ex:i8>`) are integers. A value that fits
//!   in `i32` is [`Value::Int`]; one that fits in `i64` but not `i32` becomes [`Value::Double`]
//!   (exact up to 2⁵³; ROS 1 peers cannot send such integers anyway, since Python's marshaller
//!   refuses them); anything beyond `i64` or not a number is an error.
//! - `<boolean>` accepts `0`/`1` and `true`/`false`; `<double>` accepts anything Rust's `f64`
//!   parser does (exponents, `inf`, `nan`).
//! - Entities `&lt; &gt; &amp; &quot; &apos; &#NN; &#xNN;`, CDATA sections, comments, processing
//!   instructions and the XML declaration are understood; `<!DOCTYPE>` is refused (no entity
//!   expansion). Raw `\r\n` / `\r` in text become `\n`, as XML requires.
//!
//! Rooms: `value` (values and their XML), `error`, `xml` (tokens on quick-xml), `codec` (the
//! grammar), `http` (URIs, bounded reading, heads on httparse, framing), `client`, `server`.

mod client;
mod codec;
mod error;
mod http;
mod server;
#[cfg(test)]
mod tests;
mod value;
mod xml;

pub use client::{call, call_limited};
pub use codec::{parse_method_call, parse_method_response, parse_value};
pub use error::{ParseError, XmlRpcError};
pub use http::{HttpUri, MAX_HEADER_FIELDS};
pub use server::{check_request_head, Handler, Server, ServerLimits};
pub use value::{escape, escape_into, fault_xml, method_call_xml, method_response_xml, Value};

use super::gate::Gate;
use base64::Engine as _;
use error::*;
use http::*;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{self, Read, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use xml::{Lexer, Tok};

/// Deepest nesting of arrays/structs the parser accepts (a top-level value is depth 1).
pub const MAX_DEPTH: usize = 64;
/// Largest response body [`call`] reads.
pub const MAX_RESPONSE_BYTES: usize = 256 << 20;
/// Largest request body a [`Server`] reads (slave API requests are small: a `publisherUpdate`
/// naming 256 publishers is ~20 KB); with [`MAX_CONNECTIONS`], what a server can be made to
/// buffer in all is bounded by their product.
pub const MAX_REQUEST_BYTES: usize = 1 << 20;
/// Largest HTTP header block (request or response) read.
pub const MAX_HEADER_BYTES: usize = 64 << 10;
/// A server connection's read and write timeout (an idle keep-alive connection is closed after it).
pub const SERVER_IO_TIMEOUT: Duration = Duration::from_secs(10);
/// Once a request's first byte has arrived, the whole request must arrive within this.
pub const SERVER_REQUEST_DEADLINE: Duration = Duration::from_secs(30);
/// Connections a [`Server`] serves at once; more are answered `503` and closed.
pub const MAX_CONNECTIONS: usize = 256;
/// Connections from one address a [`Server`] serves at once (so one host cannot take them all).
pub const MAX_CONNECTIONS_PER_HOST: usize = 128;

/// Fault code for an unparsable request (the xmlrpc-epi "specification for fault code
/// interoperability", which Python's `xmlrpc.server` also uses).
pub const FAULT_PARSE_ERROR: i32 = -32700;
/// Fault code for an unknown method.
pub const FAULT_METHOD_NOT_FOUND: i32 = -32601;
/// Fault code for wrong parameters.
pub const FAULT_INVALID_PARAMS: i32 = -32602;
/// Fault code for an internal error (a handler that panicked).
pub const FAULT_INTERNAL_ERROR: i32 = -32603;

/// Standard base64 (RFC 4648) with padding on encode; on decode padding may be omitted (as
/// Python's `xmlrpc.client` accepts it).
const BASE64: base64::engine::GeneralPurpose = base64::engine::GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    base64::engine::GeneralPurposeConfig::new()
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
);

/// Standard base64 with padding.
pub(crate) fn base64_encode(data: &[u8]) -> String {
    BASE64.encode(data)
}

/// Decodes standard base64, ignoring whitespace; padding is optional but must be at the end.
pub(crate) fn base64_decode(text: &str) -> Result<Vec<u8>, String> {
    let compact: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    BASE64.decode(&compact).map_err(|e| e.to_string())
}
