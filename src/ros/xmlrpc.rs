//! XML-RPC over HTTP/1.x, as ROS 1 uses it for the master, the parameter server and every node's
//! slave API: values ([`Value`]), their XML (serialisation and a tolerant, bounded parser), a client
//! ([`call`]) and a thread-per-connection server ([`Server`]).
//!
//! Only `std::net` and threads. Nothing read from the network is trusted: header and body sizes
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

use super::gate::Gate;
use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{self, Read, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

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

/// One XML-RPC value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `<i4>` / `<int>` (and `<i8>` values that fit).
    Int(i32),
    /// `<boolean>`.
    Bool(bool),
    /// `<string>` or an untyped `<value>`.
    Str(String),
    /// `<double>`.
    Double(f64),
    /// `<array>`.
    Array(Vec<Value>),
    /// `<struct>`: members in document order (a repeated name: [`Value::get`] returns the last,
    /// as Python's dict would).
    Struct(Vec<(String, Value)>),
    /// `<base64>`, decoded.
    Base64(Vec<u8>),
    /// `<dateTime.iso8601>`, the text as sent.
    DateTime(String),
    /// `<nil/>` (an extension; Python sends it only with `allow_none`).
    Nil,
}

impl Value {
    /// The integer, if this is an `Int`.
    pub fn as_i32(&self) -> Option<i32> {
        match self {
            Value::Int(i) => Some(*i),
            _ => None,
        }
    }

    /// The boolean, if this is a `Bool`.
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Value::Bool(b) => Some(*b),
            _ => None,
        }
    }

    /// The string, if this is a `Str`.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    /// The number, if this is a `Double` or an `Int`.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Double(d) => Some(*d),
            Value::Int(i) => Some(f64::from(*i)),
            _ => None,
        }
    }

    /// The elements, if this is an `Array`.
    pub fn as_array(&self) -> Option<&[Value]> {
        match self {
            Value::Array(a) => Some(a),
            _ => None,
        }
    }

    /// The members, if this is a `Struct`.
    pub fn as_struct(&self) -> Option<&[(String, Value)]> {
        match self {
            Value::Struct(m) => Some(m),
            _ => None,
        }
    }

    /// The bytes, if this is `Base64`.
    pub fn as_bytes(&self) -> Option<&[u8]> {
        match self {
            Value::Base64(b) => Some(b),
            _ => None,
        }
    }

    /// The member `name` of a `Struct` (the last one if repeated); `None` for other kinds.
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.as_struct()?.iter().rev().find(|(k, _)| k == name).map(|(_, v)| v)
    }

    /// The kind's XML-RPC name (`int`, `boolean`, `string`, …), for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Int(_) => "int",
            Value::Bool(_) => "boolean",
            Value::Str(_) => "string",
            Value::Double(_) => "double",
            Value::Array(_) => "array",
            Value::Struct(_) => "struct",
            Value::Base64(_) => "base64",
            Value::DateTime(_) => "dateTime.iso8601",
            Value::Nil => "nil",
        }
    }

    /// Appends `<value>…</value>`.
    pub fn write_xml(&self, out: &mut String) {
        out.push_str("<value>");
        match self {
            Value::Int(i) => {
                let _ = write!(out, "<int>{i}</int>");
            }
            Value::Bool(b) => {
                out.push_str(if *b { "<boolean>1</boolean>" } else { "<boolean>0</boolean>" });
            }
            Value::Str(s) => {
                out.push_str("<string>");
                escape_into(s, out);
                out.push_str("</string>");
            }
            Value::Double(d) => {
                // Display is the shortest string that reads back to the same f64, without exponent
                // (as the XML-RPC spec asks); NaN / inf come out as `NaN` / `inf`, which Python's
                // float() and strtod read.
                let _ = write!(out, "<double>{d}</double>");
            }
            Value::Array(a) => {
                out.push_str("<array><data>");
                for v in a {
                    v.write_xml(out);
                }
                out.push_str("</data></array>");
            }
            Value::Struct(m) => {
                out.push_str("<struct>");
                for (k, v) in m {
                    out.push_str("<member><name>");
                    escape_into(k, out);
                    out.push_str("</name>");
                    v.write_xml(out);
                    out.push_str("</member>");
                }
                out.push_str("</struct>");
            }
            Value::Base64(b) => {
                out.push_str("<base64>");
                out.push_str(&base64_encode(b));
                out.push_str("</base64>");
            }
            Value::DateTime(s) => {
                out.push_str("<dateTime.iso8601>");
                escape_into(s, out);
                out.push_str("</dateTime.iso8601>");
            }
            Value::Nil => out.push_str("<nil/>"),
        }
        out.push_str("</value>");
    }

    /// `<value>…</value>` as a string.
    pub fn to_xml(&self) -> String {
        let mut s = String::new();
        self.write_xml(&mut s);
        s
    }
}

impl From<i32> for Value {
    fn from(v: i32) -> Self {
        Value::Int(v)
    }
}

impl From<bool> for Value {
    fn from(v: bool) -> Self {
        Value::Bool(v)
    }
}

impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value::Str(v.to_string())
    }
}

impl From<String> for Value {
    fn from(v: String) -> Self {
        Value::Str(v)
    }
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Double(v)
    }
}

impl From<Vec<Value>> for Value {
    fn from(v: Vec<Value>) -> Self {
        Value::Array(v)
    }
}

/// Escapes text for XML content: `&`, `<`, `>`, and `\r` (which parsers would otherwise turn into
/// `\n`). Other control characters are written as character references; strict XML 1.0 parsers
/// refuse them however they are written, ferrobase's parser accepts them.
pub fn escape_into(s: &str, out: &mut String) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '\t' | '\n' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                let _ = write!(out, "&#{};", c as u32);
            }
            c => out.push(c),
        }
    }
}

/// `s` escaped for XML content (see [`escape_into`]).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    escape_into(s, &mut out);
    out
}

/// The XML of a `methodCall`.
pub fn method_call_xml(method: &str, params: &[Value]) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?>\n<methodCall><methodName>");
    escape_into(method, &mut out);
    out.push_str("</methodName><params>");
    for p in params {
        out.push_str("<param>");
        p.write_xml(&mut out);
        out.push_str("</param>");
    }
    out.push_str("</params></methodCall>\n");
    out
}

/// The XML of a successful `methodResponse` carrying `value`.
pub fn method_response_xml(value: &Value) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?>\n<methodResponse><params><param>");
    value.write_xml(&mut out);
    out.push_str("</param></params></methodResponse>\n");
    out
}

/// The XML of a fault `methodResponse`.
pub fn fault_xml(code: i32, message: &str) -> String {
    let v = Value::Struct(vec![
        ("faultCode".to_string(), Value::Int(code)),
        ("faultString".to_string(), Value::Str(message.to_string())),
    ]);
    let mut out = String::from("<?xml version=\"1.0\"?>\n<methodResponse><fault>");
    v.write_xml(&mut out);
    out.push_str("</fault></methodResponse>\n");
    out
}

// ---------------------------------------------------------------------------------------------
// Errors

/// Why an XML-RPC document could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("XML-RPC parse error at byte {offset}: {what}")]
pub struct ParseError {
    /// Byte offset in the document where the problem was found.
    pub offset: usize,
    /// What is wrong.
    pub what: String,
}

fn perr<T>(offset: usize, what: impl Into<String>) -> Result<T, ParseError> {
    Err(ParseError { offset, what: what.into() })
}

/// Why an XML-RPC call failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum XmlRpcError {
    /// The URI is not `http://host[:port][/path]`.
    #[error("invalid XML-RPC URI {uri:?}: {reason}")]
    InvalidUri {
        /// The URI.
        uri: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No connection could be made (refused, unreachable, name not resolved…).
    #[error("cannot connect to {uri}: {source}")]
    Connect {
        /// The URI.
        uri: String,
        /// The last connection error.
        source: io::Error,
    },
    /// The peer did not complete the exchange within the timeout.
    #[error("{uri} did not answer within {timeout:?}")]
    Timeout {
        /// The URI.
        uri: String,
        /// The timeout of the call.
        timeout: Duration,
    },
    /// A socket error after connecting.
    #[error("I/O error talking to {uri}: {source}")]
    Io {
        /// The URI.
        uri: String,
        /// The error.
        source: io::Error,
    },
    /// The HTTP status was not 200.
    #[error("{uri} answered HTTP {status} {reason}")]
    HttpStatus {
        /// The URI.
        uri: String,
        /// The status code.
        status: u16,
        /// The reason phrase and the start of the body.
        reason: String,
    },
    /// The HTTP response was malformed or truncated.
    #[error("bad HTTP response from {uri}: {what}")]
    Http {
        /// The URI.
        uri: String,
        /// What is wrong.
        what: String,
    },
    /// The response exceeds [`MAX_RESPONSE_BYTES`] (or the header block [`MAX_HEADER_BYTES`]).
    #[error("response from {uri} exceeds {limit} bytes")]
    TooLarge {
        /// The URI.
        uri: String,
        /// The limit.
        limit: usize,
    },
    /// The response body is not a valid XML-RPC `methodResponse`.
    #[error("bad XML-RPC response from {uri}: {source}")]
    Response {
        /// The URI.
        uri: String,
        /// The parse error.
        source: ParseError,
    },
    /// A document given to a parse function is not valid XML-RPC.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// The server answered with an XML-RPC fault.
    #[error("XML-RPC fault {code}: {message}")]
    Fault {
        /// `faultCode`.
        code: i32,
        /// `faultString`.
        message: String,
    },
}

// ---------------------------------------------------------------------------------------------
// XML tokenizer

#[derive(Debug, Clone, PartialEq)]
enum Tok<'a> {
    /// Start tag: local name (namespace prefix removed), self-closing.
    Start(&'a str, bool),
    /// End tag: local name.
    End(&'a str),
    /// Character data (entities decoded).
    Text(Cow<'a, str>),
}

fn local_name(name: &str) -> &str {
    match name.rfind(':') {
        Some(i) => &name[i + 1..],
        None => name,
    }
}

struct Lexer<'a> {
    s: &'a str,
    pos: usize,
    peeked: Option<(usize, Option<Tok<'a>>)>,
}

impl<'a> Lexer<'a> {
    fn new(s: &'a str) -> Self {
        let pos = if s.starts_with('\u{feff}') { '\u{feff}'.len_utf8() } else { 0 };
        Lexer { s, pos, peeked: None }
    }

    /// Offset of the next token.
    fn offset(&self) -> usize {
        match &self.peeked {
            Some((o, _)) => *o,
            None => self.pos,
        }
    }

    fn peek(&mut self) -> Result<Option<&Tok<'a>>, ParseError> {
        if self.peeked.is_none() {
            let start = self.pos;
            let t = self.lex()?;
            self.peeked = Some((start, t));
        }
        Ok(self.peeked.as_ref().and_then(|(_, t)| t.as_ref()))
    }

    fn next(&mut self) -> Result<Option<Tok<'a>>, ParseError> {
        if let Some((_, t)) = self.peeked.take() {
            return Ok(t);
        }
        self.lex()
    }

    fn find_from(&self, pat: &str, from: usize) -> Option<usize> {
        self.s.get(from..)?.find(pat).map(|i| i + from)
    }

    fn lex(&mut self) -> Result<Option<Tok<'a>>, ParseError> {
        loop {
            let rest = match self.s.get(self.pos..) {
                Some(r) if !r.is_empty() => r,
                _ => return Ok(None),
            };
            let start = self.pos;
            if !rest.starts_with('<') {
                let end = rest.find('<').map_or(self.s.len(), |i| start + i);
                self.pos = end;
                let text = decode_text(&self.s[start..end], start)?;
                return Ok(Some(Tok::Text(text)));
            }
            if rest.starts_with("<?") {
                let Some(e) = self.find_from("?>", start + 2) else {
                    return perr(start, "unterminated processing instruction");
                };
                self.pos = e + 2;
                continue;
            }
            if rest.starts_with("<!--") {
                let Some(e) = self.find_from("-->", start + 4) else {
                    return perr(start, "unterminated comment");
                };
                self.pos = e + 3;
                continue;
            }
            if rest.starts_with("<![CDATA[") {
                let Some(e) = self.find_from("]]>", start + 9) else {
                    return perr(start, "unterminated CDATA section");
                };
                self.pos = e + 3;
                return Ok(Some(Tok::Text(Cow::Borrowed(&self.s[start + 9..e]))));
            }
            if rest.starts_with("<!") {
                return perr(start, "DOCTYPE and other declarations are not allowed in XML-RPC");
            }
            if let Some(after) = rest.strip_prefix("</") {
                let Some(gt) = after.find('>') else {
                    return perr(start, "unterminated end tag");
                };
                let name = after[..gt].trim();
                if !is_name(name) {
                    return perr(start, format!("bad end tag name {name:?}"));
                }
                self.pos = start + 2 + gt + 1;
                return Ok(Some(Tok::End(local_name(name))));
            }
            // A start tag: the name, then attributes (skipped, quotes respected), then `>` or `/>`.
            let body = &rest[1..];
            let name_len = body.find(|c: char| c.is_whitespace() || c == '/' || c == '>').unwrap_or(body.len());
            let name = &body[..name_len];
            if !is_name(name) {
                return perr(start, format!("bad tag name {name:?}"));
            }
            let mut quote: Option<char> = None;
            let mut prev_non_ws = ' ';
            for (i, c) in body[name_len..].char_indices() {
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == '"' || c == '\'' => quote = Some(c),
                    None if c == '>' => {
                        self.pos = start + 1 + name_len + i + 1;
                        return Ok(Some(Tok::Start(local_name(name), prev_non_ws == '/')));
                    }
                    None => {}
                }
                if !c.is_whitespace() {
                    prev_non_ws = c;
                }
            }
            return perr(start, format!("unterminated start tag <{name}"));
        }
    }
}

fn is_name(name: &str) -> bool {
    let mut chars = name.chars();
    match chars.next() {
        Some(c) if c.is_alphabetic() || c == '_' || c == ':' => {}
        _ => return false,
    }
    chars.all(|c| c.is_alphanumeric() || matches!(c, '_' | ':' | '-' | '.'))
}

/// Decodes entities and normalises line ends in raw character data starting at `offset`.
fn decode_text(raw: &str, offset: usize) -> Result<Cow<'_, str>, ParseError> {
    if !raw.contains(['&', '\r']) {
        return Ok(Cow::Borrowed(raw));
    }
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    let mut pos = offset;
    while let Some(i) = rest.find(['&', '\r']) {
        out.push_str(&rest[..i]);
        pos += i;
        rest = &rest[i..];
        if rest.starts_with('\r') {
            out.push('\n');
            let skip = if rest.starts_with("\r\n") { 2 } else { 1 };
            rest = &rest[skip..];
            pos += skip;
            continue;
        }
        let Some(semi) = rest.bytes().take(16).position(|b| b == b';') else {
            return perr(pos, "'&' not followed by an entity (write &amp;)");
        };
        let ent = &rest[1..semi];
        let c = match ent {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = if let Some(hex) = ent.strip_prefix("#x").or_else(|| ent.strip_prefix("#X")) {
                    u32::from_str_radix(hex, 16).ok()
                } else if let Some(dec) = ent.strip_prefix('#') {
                    dec.parse::<u32>().ok()
                } else {
                    return perr(pos, format!("unknown entity &{ent};"));
                };
                match code.and_then(char::from_u32) {
                    Some(c) => c,
                    None => return perr(pos, format!("bad character reference &{ent};")),
                }
            }
        };
        out.push(c);
        rest = &rest[semi + 1..];
        pos += semi + 1;
    }
    out.push_str(rest);
    Ok(Cow::Owned(out))
}

// ---------------------------------------------------------------------------------------------
// XML-RPC grammar

struct Parser<'a> {
    lex: Lexer<'a>,
}

impl<'a> Parser<'a> {
    fn new(doc: &'a [u8]) -> Result<Self, ParseError> {
        let s = match std::str::from_utf8(doc) {
            Ok(s) => s,
            Err(e) => return perr(e.valid_up_to(), "the document is not UTF-8"),
        };
        Ok(Parser { lex: Lexer::new(s) })
    }

    /// Skips whitespace-only text; non-whitespace text where markup is expected is an error.
    fn skip_ws(&mut self) -> Result<(), ParseError> {
        loop {
            let off = self.lex.offset();
            match self.lex.peek()? {
                Some(Tok::Text(t)) => {
                    if !t.trim().is_empty() {
                        let snippet: String = t.trim().chars().take(40).collect();
                        return perr(off, format!("unexpected text {snippet:?}"));
                    }
                    self.lex.next()?;
                }
                _ => return Ok(()),
            }
        }
    }

    /// Expects `<name>` (after optional whitespace); returns whether it was self-closing.
    fn expect_start(&mut self, name: &str) -> Result<bool, ParseError> {
        self.skip_ws()?;
        let off = self.lex.offset();
        match self.lex.next()? {
            Some(Tok::Start(n, sc)) if n == name => Ok(sc),
            Some(t) => perr(off, format!("expected <{name}>, found {}", describe(&t))),
            None => perr(off, format!("expected <{name}>, found the end of the document")),
        }
    }

    fn expect_end(&mut self, name: &str) -> Result<(), ParseError> {
        self.skip_ws()?;
        let off = self.lex.offset();
        match self.lex.next()? {
            Some(Tok::End(n)) if n == name => Ok(()),
            Some(t) => perr(off, format!("expected </{name}>, found {}", describe(&t))),
            None => perr(off, format!("expected </{name}>, found the end of the document")),
        }
    }

    /// Peeks the next markup after whitespace: `Some((name, is_start))`.
    fn peek_tag(&mut self) -> Result<Option<(&'a str, bool)>, ParseError> {
        self.skip_ws()?;
        Ok(match self.lex.peek()? {
            Some(Tok::Start(n, _)) => Some((*n, true)),
            Some(Tok::End(n)) => Some((*n, false)),
            _ => None,
        })
    }

    /// The text content of an element whose start tag was just read, through its end tag.
    fn text_content(&mut self, name: &str, self_closing: bool) -> Result<String, ParseError> {
        let mut s = String::new();
        if self_closing {
            return Ok(s);
        }
        loop {
            let off = self.lex.offset();
            match self.lex.next()? {
                Some(Tok::Text(t)) => s.push_str(&t),
                Some(Tok::End(n)) if n == name => return Ok(s),
                Some(t) => return perr(off, format!("expected text or </{name}>, found {}", describe(&t))),
                None => return perr(off, format!("unterminated <{name}>")),
            }
        }
    }

    /// A value whose `<value>` start tag was just read (at nesting `depth`), through `</value>`.
    fn value_body(&mut self, self_closing: bool, depth: usize) -> Result<Value, ParseError> {
        if depth > MAX_DEPTH {
            return perr(self.lex.offset(), format!("values nested deeper than {MAX_DEPTH}"));
        }
        if self_closing {
            return Ok(Value::Str(String::new()));
        }
        let mut text = String::new();
        loop {
            let off = self.lex.offset();
            match self.lex.next()? {
                Some(Tok::Text(t)) => text.push_str(&t),
                Some(Tok::End("value")) => return Ok(Value::Str(text)),
                Some(Tok::Start(tag, sc)) => {
                    if !text.trim().is_empty() {
                        return perr(off, format!("text and <{tag}> mixed in one <value>"));
                    }
                    let v = self.typed(tag, sc, off, depth)?;
                    self.expect_end("value")?;
                    return Ok(v);
                }
                Some(t) => return perr(off, format!("expected a value, found {}", describe(&t))),
                None => return perr(off, "unterminated <value>"),
            }
        }
    }

    fn typed(&mut self, tag: &str, sc: bool, off: usize, depth: usize) -> Result<Value, ParseError> {
        Ok(match tag {
            "i4" | "int" | "i8" => {
                let t = self.text_content(tag, sc)?;
                let t = t.trim();
                match t.parse::<i64>() {
                    Ok(i) => match i32::try_from(i) {
                        Ok(i) => Value::Int(i),
                        Err(_) => Value::Double(i as f64),
                    },
                    Err(_) => return perr(off, format!("<{tag}> holds {t:?}, not a 64-bit integer")),
                }
            }
            "boolean" => {
                let t = self.text_content(tag, sc)?;
                match t.trim() {
                    "1" | "true" => Value::Bool(true),
                    "0" | "false" => Value::Bool(false),
                    other => return perr(off, format!("<boolean> holds {other:?}, not 0 or 1")),
                }
            }
            "double" => {
                let t = self.text_content(tag, sc)?;
                match t.trim().parse::<f64>() {
                    Ok(d) => Value::Double(d),
                    Err(_) => return perr(off, format!("<double> holds {:?}, not a number", t.trim())),
                }
            }
            "string" => Value::Str(self.text_content(tag, sc)?),
            "base64" => {
                let t = self.text_content(tag, sc)?;
                match base64_decode(&t) {
                    Ok(b) => Value::Base64(b),
                    Err(e) => return perr(off, format!("<base64>: {e}")),
                }
            }
            "dateTime.iso8601" => Value::DateTime(self.text_content(tag, sc)?.trim().to_string()),
            "nil" => {
                if !sc {
                    self.expect_end("nil")?;
                }
                Value::Nil
            }
            "array" => {
                if depth + 1 > MAX_DEPTH {
                    return perr(off, format!("values nested deeper than {MAX_DEPTH}"));
                }
                let mut items = Vec::new();
                if sc {
                    return Ok(Value::Array(items));
                }
                // `<array><data>…</data></array>`; tolerated: values directly in `<array>`.
                let mut in_data = false;
                if let Some(("data", true)) = self.peek_tag()? {
                    in_data = !self.expect_start("data")?;
                }
                loop {
                    let off = self.lex.offset();
                    match self.peek_tag()? {
                        Some(("value", true)) => {
                            let sc = self.expect_start("value")?;
                            items.push(self.value_body(sc, depth + 1)?);
                        }
                        Some(("data", false)) if in_data => {
                            self.expect_end("data")?;
                            in_data = false;
                        }
                        Some(("array", false)) if !in_data => {
                            self.expect_end("array")?;
                            return Ok(Value::Array(items));
                        }
                        _ => {
                            let found = self.found(off)?;
                            return perr(off, format!("expected <value> or the end of the array, found {found}"));
                        }
                    }
                }
            }
            "struct" => {
                if depth + 1 > MAX_DEPTH {
                    return perr(off, format!("values nested deeper than {MAX_DEPTH}"));
                }
                let mut members = Vec::new();
                if sc {
                    return Ok(Value::Struct(members));
                }
                loop {
                    let off = self.lex.offset();
                    match self.peek_tag()? {
                        Some(("member", true)) => {
                            if self.expect_start("member")? {
                                return perr(off, "empty <member/>");
                            }
                            let sc = self.expect_start("name")?;
                            let name = self.text_content("name", sc)?;
                            let sc = self.expect_start("value")?;
                            let v = self.value_body(sc, depth + 1)?;
                            self.expect_end("member")?;
                            members.push((name, v));
                        }
                        Some(("struct", false)) => {
                            self.expect_end("struct")?;
                            return Ok(Value::Struct(members));
                        }
                        _ => {
                            let found = self.found(off)?;
                            return perr(off, format!("expected <member> or </struct>, found {found}"));
                        }
                    }
                }
            }
            other => return perr(off, format!("unknown value type <{other}>")),
        })
    }

    fn found(&mut self, _off: usize) -> Result<String, ParseError> {
        Ok(match self.lex.peek()? {
            Some(t) => describe(t),
            None => "the end of the document".to_string(),
        })
    }

    /// `<params>` with its `<param><value>` children (or `<params/>`).
    fn params(&mut self) -> Result<Vec<Value>, ParseError> {
        let mut out = Vec::new();
        if self.expect_start("params")? {
            return Ok(out);
        }
        loop {
            let off = self.lex.offset();
            match self.peek_tag()? {
                Some(("param", true)) => {
                    if self.expect_start("param")? {
                        return perr(off, "empty <param/>");
                    }
                    let sc = self.expect_start("value")?;
                    out.push(self.value_body(sc, 1)?);
                    self.expect_end("param")?;
                }
                Some(("params", false)) => {
                    self.expect_end("params")?;
                    return Ok(out);
                }
                _ => {
                    let found = self.found(off)?;
                    return perr(off, format!("expected <param> or </params>, found {found}"));
                }
            }
        }
    }

    /// Only whitespace, comments and processing instructions may follow the root element.
    fn finish(&mut self) -> Result<(), ParseError> {
        self.skip_ws()?;
        let off = self.lex.offset();
        match self.lex.next()? {
            None => Ok(()),
            Some(t) => perr(off, format!("{} after the root element", describe(&t))),
        }
    }
}

fn describe(t: &Tok<'_>) -> String {
    match t {
        Tok::Start(n, _) => format!("<{n}>"),
        Tok::End(n) => format!("</{n}>"),
        Tok::Text(s) => {
            let snippet: String = s.trim().chars().take(40).collect();
            format!("text {snippet:?}")
        }
    }
}

/// Parses one `<value>…</value>` document.
pub fn parse_value(doc: &[u8]) -> Result<Value, ParseError> {
    let mut p = Parser::new(doc)?;
    let sc = p.expect_start("value")?;
    let v = p.value_body(sc, 1)?;
    p.finish()?;
    Ok(v)
}

/// Parses a `methodCall`: the method name and the parameters.
pub fn parse_method_call(doc: &[u8]) -> Result<(String, Vec<Value>), ParseError> {
    let mut p = Parser::new(doc)?;
    if p.expect_start("methodCall")? {
        return perr(0, "empty <methodCall/>");
    }
    let sc = p.expect_start("methodName")?;
    let off = p.lex.offset();
    let name = p.text_content("methodName", sc)?.trim().to_string();
    if name.is_empty() {
        return perr(off, "empty <methodName>");
    }
    let params = match p.peek_tag()? {
        Some(("params", true)) => p.params()?,
        _ => Vec::new(),
    };
    p.expect_end("methodCall")?;
    p.finish()?;
    Ok((name, params))
}

/// Parses a `methodResponse`: its single value, or [`XmlRpcError::Fault`]; anything malformed
/// (including zero or several params) is [`XmlRpcError::Parse`].
pub fn parse_method_response(doc: &[u8]) -> Result<Value, XmlRpcError> {
    let mut p = Parser::new(doc)?;
    if p.expect_start("methodResponse")? {
        return Err(ParseError { offset: 0, what: "empty <methodResponse/>".into() }.into());
    }
    let off = p.lex.offset();
    match p.peek_tag()? {
        Some(("fault", true)) => {
            p.expect_start("fault")?;
            let sc = p.expect_start("value")?;
            let v = p.value_body(sc, 1)?;
            p.expect_end("fault")?;
            p.expect_end("methodResponse")?;
            p.finish()?;
            // Tolerant: a fault code sent as a double or a string still counts.
            let code = match v.get("faultCode") {
                Some(Value::Int(i)) => *i,
                // Only a whole number in range: `as` would saturate 1e10 to i32::MAX silently.
                Some(Value::Double(d))
                    if d.fract() == 0.0 && (f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(d) =>
                {
                    *d as i32
                }
                Some(Value::Double(_)) => 0,
                Some(Value::Str(s)) => s.trim().parse().unwrap_or(0),
                _ => 0,
            };
            let message = match v.get("faultString") {
                Some(Value::Str(s)) => s.clone(),
                Some(other) => other.to_xml(),
                None => String::new(),
            };
            Err(XmlRpcError::Fault { code, message })
        }
        Some(("params", true)) => {
            let mut params = p.params()?;
            p.expect_end("methodResponse")?;
            p.finish()?;
            match params.len() {
                1 => Ok(params.remove(0)),
                n => Err(ParseError { offset: off, what: format!("methodResponse has {n} params, not 1") }.into()),
            }
        }
        _ => {
            let found = p.found(off)?;
            Err(ParseError { offset: off, what: format!("expected <params> or <fault>, found {found}") }.into())
        }
    }
}

// ---------------------------------------------------------------------------------------------
// base64

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with padding.
pub(crate) fn base64_encode(data: &[u8]) -> String {
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [chunk[0], chunk.get(1).copied().unwrap_or(0), chunk.get(2).copied().unwrap_or(0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(B64[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Decodes standard base64, ignoring whitespace; padding is optional but must be at the end.
pub(crate) fn base64_decode(text: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let mut acc: u32 = 0;
    let mut bits = 0u32;
    let mut padding = 0usize;
    for (i, c) in text.bytes().enumerate() {
        if c.is_ascii_whitespace() {
            continue;
        }
        if c == b'=' {
            padding += 1;
            continue;
        }
        if padding > 0 {
            return Err(format!("data after '=' padding at character {i}"));
        }
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return Err(format!("invalid character {:?} at {i}", c as char)),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("truncated: a lone final character".to_string());
    }
    if padding > 2 {
        return Err(format!("{padding} padding characters"));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// HTTP

/// The parts of an `http://host[:port][/path]` URI.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HttpUri {
    /// Host name or address (IPv6 without brackets).
    pub host: String,
    /// Port (80 when absent).
    pub port: u16,
    /// Path (`/` when absent).
    pub path: String,
}

impl HttpUri {
    /// Parses `http://host[:port][/path]` (IPv6 hosts in brackets).
    pub fn parse(uri: &str) -> Result<HttpUri, XmlRpcError> {
        let bad = |reason: &str| XmlRpcError::InvalidUri { uri: uri.to_string(), reason: reason.to_string() };
        let trimmed = uri.trim();
        let Some(scheme_end) = trimmed.find("://") else {
            return Err(bad("no scheme (expected http://host:port/)"));
        };
        if !trimmed[..scheme_end].eq_ignore_ascii_case("http") {
            return Err(bad("only http:// is supported"));
        }
        let rest = &trimmed[scheme_end + 3..];
        let auth_end = rest.find(['/', '?', '#']).unwrap_or(rest.len());
        let (authority, path) = (&rest[..auth_end], &rest[auth_end..]);
        if authority.contains('@') {
            return Err(bad("user information is not supported"));
        }
        let (host, port) = if let Some(v6) = authority.strip_prefix('[') {
            let Some(close) = v6.find(']') else {
                return Err(bad("unterminated [IPv6] host"));
            };
            let after = &v6[close + 1..];
            let port = match after.strip_prefix(':') {
                Some(p) => Some(p),
                None if after.is_empty() => None,
                None => return Err(bad("junk after the [IPv6] host")),
            };
            (&v6[..close], port)
        } else {
            match authority.rsplit_once(':') {
                Some((h, p)) => (h, Some(p)),
                None => (authority, None),
            }
        };
        if host.is_empty() {
            return Err(bad("no host"));
        }
        let port = match port {
            None | Some("") => 80,
            Some(p) => p.parse::<u16>().map_err(|_| bad("the port is not a number from 0 to 65535"))?,
        };
        let path = if path.is_empty() || !path.starts_with('/') { format!("/{path}") } else { path.to_string() };
        Ok(HttpUri { host: host.to_string(), port, path })
    }

    /// `host:port` for the Host header (IPv6 in brackets).
    pub fn authority(&self) -> String {
        if self.host.contains(':') {
            format!("[{}]:{}", self.host, self.port)
        } else {
            format!("{}:{}", self.host, self.port)
        }
    }
}

enum HttpErr {
    Io(io::Error),
    /// The peer closed the connection early.
    Eof(String),
    TooLarge(usize),
    Bad(String),
}

impl From<io::Error> for HttpErr {
    fn from(e: io::Error) -> Self {
        HttpErr::Io(e)
    }
}

/// How a message body is delimited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Framing {
    Length(usize),
    Chunked,
    ToEof,
}

/// A buffered reader over a socket with an idle timeout per read and an optional overall deadline.
struct HttpReader {
    stream: TcpStream,
    buf: Vec<u8>,
    pos: usize,
    idle: Duration,
    deadline: Option<Instant>,
}

impl HttpReader {
    fn new(stream: TcpStream, idle: Duration, deadline: Option<Instant>) -> Self {
        HttpReader { stream, buf: Vec::new(), pos: 0, idle, deadline }
    }

    fn available(&self) -> &[u8] {
        &self.buf[self.pos..]
    }

    fn fill(&mut self) -> io::Result<usize> {
        if self.pos == self.buf.len() {
            self.buf.clear();
            self.pos = 0;
        } else if self.pos > (1 << 16) {
            self.buf.drain(..self.pos);
            self.pos = 0;
        }
        let mut t = self.idle;
        if let Some(d) = self.deadline {
            let rem = d.saturating_duration_since(Instant::now());
            if rem.is_zero() {
                return Err(io::ErrorKind::TimedOut.into());
            }
            t = t.min(rem);
        }
        self.stream.set_read_timeout(Some(t.max(Duration::from_millis(1))))?;
        let old = self.buf.len();
        self.buf.resize(old + 16 * 1024, 0);
        let r = loop {
            match self.stream.read(&mut self.buf[old..]) {
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                r => break r,
            }
        };
        let n = *r.as_ref().unwrap_or(&0);
        self.buf.truncate(old + n);
        r
    }

    fn take(&mut self, n: usize) -> Vec<u8> {
        let v = self.buf[self.pos..self.pos + n].to_vec();
        self.pos += n;
        v
    }

    /// The header block through its blank line; `None` on a clean EOF before any byte.
    /// `deadline_after_first_byte` starts the reader's deadline once the first byte is there.
    fn read_head(
        &mut self,
        limit: usize,
        deadline_after_first_byte: Option<Duration>,
    ) -> Result<Option<Vec<u8>>, HttpErr> {
        loop {
            // The deadline runs from the first byte, blank lines included: CR/LF trickled
            // before a request do not keep the connection open past it.
            if !self.available().is_empty() {
                if let (Some(d), None) = (deadline_after_first_byte, self.deadline) {
                    self.deadline = Some(Instant::now() + d);
                }
            }
            // Empty lines before a message are ignored (RFC 9112 §2.2).
            while let Some(&c) = self.available().first() {
                if c == b'\r' || c == b'\n' {
                    self.pos += 1;
                } else {
                    break;
                }
            }
            let n = self.available().len();
            if let Some(end) = find_head_end(self.available()) {
                return Ok(Some(self.take(end)));
            }
            if n > limit {
                return Err(HttpErr::TooLarge(limit));
            }
            let had = n > 0;
            if self.fill()? == 0 {
                return if had { Err(HttpErr::Eof("connection closed inside the header".into())) } else { Ok(None) };
            }
        }
    }

    fn read_line(&mut self) -> Result<String, HttpErr> {
        loop {
            if let Some(i) = self.available().iter().position(|&c| c == b'\n') {
                let line = self.take(i + 1);
                return Ok(String::from_utf8_lossy(&line).trim_end().to_string());
            }
            if self.available().len() > 4096 {
                return Err(HttpErr::Bad("chunk-size line longer than 4096 bytes".into()));
            }
            if self.fill()? == 0 {
                return Err(HttpErr::Eof("connection closed inside a chunked body".into()));
            }
        }
    }

    fn read_exact_n(&mut self, n: usize) -> Result<Vec<u8>, HttpErr> {
        while self.available().len() < n {
            if self.fill()? == 0 {
                return Err(HttpErr::Eof(format!(
                    "body truncated: {} of {n} bytes before the connection closed",
                    self.available().len()
                )));
            }
        }
        Ok(self.take(n))
    }

    fn read_body(&mut self, framing: Framing, limit: usize) -> Result<Vec<u8>, HttpErr> {
        match framing {
            Framing::Length(n) => {
                if n > limit {
                    return Err(HttpErr::TooLarge(limit));
                }
                self.read_exact_n(n)
            }
            Framing::ToEof => {
                while self.fill()? > 0 {
                    if self.available().len() > limit {
                        return Err(HttpErr::TooLarge(limit));
                    }
                }
                let n = self.available().len();
                Ok(self.take(n))
            }
            Framing::Chunked => {
                let mut body = Vec::new();
                loop {
                    let line = self.read_line()?;
                    let size_text = line.split(';').next().unwrap_or("").trim();
                    let size = usize::from_str_radix(size_text, 16)
                        .map_err(|_| HttpErr::Bad(format!("bad chunk size {size_text:?}")))?;
                    if size == 0 {
                        // Trailer fields, up to the blank line.
                        while !self.read_line()?.is_empty() {}
                        return Ok(body);
                    }
                    if body.len().saturating_add(size) > limit {
                        return Err(HttpErr::TooLarge(limit));
                    }
                    body.extend_from_slice(&self.read_exact_n(size)?);
                    if !self.read_line()?.is_empty() {
                        return Err(HttpErr::Bad("chunk not followed by CRLF".into()));
                    }
                }
            }
        }
    }
}

/// Length of the header block including its terminating blank line.
fn find_head_end(b: &[u8]) -> Option<usize> {
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'\n' {
            match b.get(i + 1) {
                Some(b'\n') => return Some(i + 2),
                Some(b'\r') if b.get(i + 2) == Some(&b'\n') => return Some(i + 3),
                _ => {}
            }
        }
        i += 1;
    }
    None
}

/// A parsed header block: the start line and the fields (names lower-cased).
struct Head {
    start: String,
    fields: Vec<(String, String)>,
}

impl Head {
    fn parse(bytes: &[u8]) -> Result<Head, String> {
        let text = String::from_utf8_lossy(bytes);
        let mut lines = text.split('\n').map(|l| l.strip_suffix('\r').unwrap_or(l));
        let start = lines.next().unwrap_or("").trim().to_string();
        let mut fields: Vec<(String, String)> = Vec::new();
        for line in lines {
            if line.is_empty() {
                continue;
            }
            if line.starts_with([' ', '\t']) {
                // Obsolete line folding: a continuation of the previous field.
                match fields.last_mut() {
                    Some((_, v)) => {
                        v.push(' ');
                        v.push_str(line.trim());
                    }
                    None => return Err("header starts with a continuation line".into()),
                }
                continue;
            }
            let Some((name, value)) = line.split_once(':') else {
                return Err(format!("header line without ':': {:?}", line.chars().take(60).collect::<String>()));
            };
            if name.is_empty() || name.contains(char::is_whitespace) {
                return Err(format!("bad header name {name:?}"));
            }
            fields.push((name.to_ascii_lowercase(), value.trim().to_string()));
        }
        Ok(Head { start, fields })
    }

    fn all<'s>(&'s self, name: &'s str) -> impl Iterator<Item = &'s str> + 's {
        self.fields.iter().filter(move |(n, _)| n == name).map(|(_, v)| v.as_str())
    }

    fn has_token(&self, name: &str, token: &str) -> bool {
        self.all(name).flat_map(|v| v.split(',')).any(|t| t.trim().eq_ignore_ascii_case(token))
    }

    /// The body framing from Transfer-Encoding / Content-Length; `None` if neither is present.
    fn framing(&self) -> Result<Option<Framing>, String> {
        let te: Vec<&str> = self.all("transfer-encoding").flat_map(|v| v.split(',')).map(str::trim).collect();
        if !te.is_empty() {
            return match te.last() {
                Some(t) if t.eq_ignore_ascii_case("chunked") && te.len() == 1 => Ok(Some(Framing::Chunked)),
                _ => Err(format!("unsupported Transfer-Encoding {}", te.join(", "))),
            };
        }
        let mut len: Option<usize> = None;
        for v in self.all("content-length") {
            let n = v.trim().parse::<usize>().map_err(|_| format!("bad Content-Length {v:?}"))?;
            if len.is_some_and(|l| l != n) {
                return Err("conflicting Content-Length fields".into());
            }
            len = Some(n);
        }
        Ok(len.map(Framing::Length))
    }

    fn content_encoding_ok(&self) -> Result<(), String> {
        for v in self.all("content-encoding") {
            for t in v.split(',').map(str::trim) {
                if !t.is_empty() && !t.eq_ignore_ascii_case("identity") {
                    return Err(format!("unsupported Content-Encoding {t}"));
                }
            }
        }
        Ok(())
    }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut)
}

/// Calls `method(params)` at `uri` (`http://host:port[/path]`) and returns the single result
/// value, or [`XmlRpcError::Fault`]. `timeout` bounds the whole exchange: connecting (each
/// resolved address in turn), sending and reading the response. Name resolution itself uses the
/// system resolver and is not bounded by it.
pub fn call(uri: &str, method: &str, params: &[Value], timeout: Duration) -> Result<Value, XmlRpcError> {
    call_limited(uri, method, params, timeout, MAX_RESPONSE_BYTES)
}

/// [`call`] with a response body of at most `max_response` bytes (a peer's answer that should
/// be small, such as `requestTopic`'s, cannot make the caller buffer [`MAX_RESPONSE_BYTES`]).
pub fn call_limited(
    uri: &str,
    method: &str,
    params: &[Value],
    timeout: Duration,
    max_response: usize,
) -> Result<Value, XmlRpcError> {
    let target = HttpUri::parse(uri)?;
    // Clamped so that the deadline arithmetic cannot overflow (a year is "no timeout").
    let timeout = timeout.clamp(Duration::from_millis(1), Duration::from_secs(365 * 86_400));
    let deadline = Instant::now() + timeout;
    let timed_out = || XmlRpcError::Timeout { uri: uri.to_string(), timeout };

    let addrs: Vec<SocketAddr> = (target.host.as_str(), target.port)
        .to_socket_addrs()
        .map_err(|e| XmlRpcError::Connect { uri: uri.to_string(), source: e })?
        .collect();
    let mut last_err = io::Error::new(io::ErrorKind::NotFound, format!("{} resolves to no address", target.host));
    let mut stream = None;
    for addr in addrs {
        let rem = deadline.saturating_duration_since(Instant::now());
        if rem.is_zero() {
            return Err(timed_out());
        }
        match TcpStream::connect_timeout(&addr, rem) {
            Ok(s) => {
                stream = Some(s);
                break;
            }
            Err(e) if is_timeout(&e) => return Err(timed_out()),
            Err(e) => last_err = e,
        }
    }
    let Some(mut stream) = stream else {
        return Err(XmlRpcError::Connect { uri: uri.to_string(), source: last_err });
    };
    let io_err =
        |e: io::Error| if is_timeout(&e) { timed_out() } else { XmlRpcError::Io { uri: uri.to_string(), source: e } };
    let _ = stream.set_nodelay(true);

    let body = method_call_xml(method, params);
    let mut req = format!(
        "POST {} HTTP/1.1\r\nHost: {}\r\nUser-Agent: ferrobase\r\nContent-Type: text/xml\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        target.path,
        target.authority(),
        body.len()
    )
    .into_bytes();
    req.extend_from_slice(body.as_bytes());
    let rem = deadline.saturating_duration_since(Instant::now());
    if rem.is_zero() {
        return Err(timed_out());
    }
    stream.set_write_timeout(Some(rem)).map_err(io_err)?;
    stream.write_all(&req).map_err(io_err)?;
    stream.flush().map_err(io_err)?;

    let mut reader = HttpReader::new(stream, timeout, Some(deadline));
    let map_http = |e: HttpErr| match e {
        HttpErr::Io(e) => io_err(e),
        HttpErr::Eof(what) | HttpErr::Bad(what) => XmlRpcError::Http { uri: uri.to_string(), what },
        HttpErr::TooLarge(limit) => XmlRpcError::TooLarge { uri: uri.to_string(), limit },
    };
    let bad = |what: String| XmlRpcError::Http { uri: uri.to_string(), what };
    loop {
        let head = match reader.read_head(MAX_HEADER_BYTES, None).map_err(map_http)? {
            Some(h) => h,
            None => return Err(bad("the connection closed without a response".into())),
        };
        let head = Head::parse(&head).map_err(bad)?;
        let mut parts = head.start.splitn(3, ' ');
        let version = parts.next().unwrap_or("");
        if !version.starts_with("HTTP/1.") {
            return Err(bad(format!("bad status line {:?}", head.start.chars().take(80).collect::<String>())));
        }
        let status: u16 = parts
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad(format!("bad status line {:?}", head.start.chars().take(80).collect::<String>())))?;
        let reason = parts.next().unwrap_or("").trim().to_string();
        if (100..200).contains(&status) {
            continue; // 100 Continue and other interim responses
        }
        let framing = head.framing().map_err(bad)?.unwrap_or(Framing::ToEof);
        head.content_encoding_ok().map_err(bad)?;
        let body = reader.read_body(framing, max_response.min(MAX_RESPONSE_BYTES)).map_err(map_http)?;
        if status != 200 {
            let excerpt: String = String::from_utf8_lossy(&body).trim().chars().take(200).collect();
            let reason = if excerpt.is_empty() { reason } else { format!("{reason}: {excerpt}") };
            return Err(XmlRpcError::HttpStatus { uri: uri.to_string(), status, reason });
        }
        return parse_method_response(&body).map_err(|e| match e {
            XmlRpcError::Parse(source) => XmlRpcError::Response { uri: uri.to_string(), source },
            other => other,
        });
    }
}

// ---------------------------------------------------------------------------------------------
// Server

/// A method handler: `(method name, params)` → result value, or `(fault code, fault string)`.
pub type Handler = Arc<dyn Fn(&str, Vec<Value>) -> Result<Value, (i32, String)> + Send + Sync>;

struct Shared {
    stop: AtomicBool,
    /// Clones of the open connections' sockets, to wake them at shutdown.
    conns: Mutex<HashMap<u64, TcpStream>>,
    next_id: AtomicU64,
    gate: Arc<Gate>,
    limits: ServerLimits,
}

/// What a [`Server`] gives its peers, at most.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServerLimits {
    /// Read and write timeout of a connection; an idle keep-alive connection is closed after it
    /// (default: [`SERVER_IO_TIMEOUT`]).
    pub io_timeout: Duration,
    /// A request, from its first byte, must be complete within this (default:
    /// [`SERVER_REQUEST_DEADLINE`]).
    pub request_deadline: Duration,
    /// Largest request body (default: [`MAX_REQUEST_BYTES`]).
    pub max_request_bytes: usize,
    /// Connections served at once (default: [`MAX_CONNECTIONS`]).
    pub max_connections: usize,
    /// Connections from one address served at once (default: [`MAX_CONNECTIONS_PER_HOST`]).
    pub max_connections_per_host: usize,
}

impl Default for ServerLimits {
    fn default() -> Self {
        Self {
            io_timeout: SERVER_IO_TIMEOUT,
            request_deadline: SERVER_REQUEST_DEADLINE,
            max_request_bytes: MAX_REQUEST_BYTES,
            max_connections: MAX_CONNECTIONS,
            max_connections_per_host: MAX_CONNECTIONS_PER_HOST,
        }
    }
}

/// An XML-RPC server: one accept thread, one thread per connection (read/write timeouts of
/// [`SERVER_IO_TIMEOUT`], so an idle or slow client only holds its own thread; a request complete
/// within [`SERVER_REQUEST_DEADLINE`] of its first byte), at most [`MAX_CONNECTIONS`] at once and
/// [`MAX_CONNECTIONS_PER_HOST`] from one address (more are answered `503` without the accept
/// thread waiting), HTTP/1.0 and 1.1 with keep-alive, `system.multicall`. Stopped by
/// [`Server::shutdown`] or on drop.
pub struct Server {
    local: SocketAddr,
    shared: Arc<Shared>,
    accept: Mutex<Option<JoinHandle<()>>>,
}

impl std::fmt::Debug for Server {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Server").field("local", &self.local).finish_non_exhaustive()
    }
}

impl Server {
    /// Binds `addr` (e.g. `0.0.0.0:0` for any free port) and starts serving with `handler`.
    pub fn bind(addr: &str, handler: Handler) -> io::Result<Server> {
        Self::bind_with(addr, handler, ServerLimits::default())
    }

    /// [`Server::bind`] with other limits.
    pub fn bind_with(addr: &str, handler: Handler, limits: ServerLimits) -> io::Result<Server> {
        let listener = TcpListener::bind(addr)?;
        let local = listener.local_addr()?;
        let shared = Arc::new(Shared {
            stop: AtomicBool::new(false),
            conns: Mutex::new(HashMap::new()),
            next_id: AtomicU64::new(0),
            gate: Gate::new(limits.max_connections, limits.max_connections_per_host),
            limits,
        });
        let sh = Arc::clone(&shared);
        let accept = std::thread::Builder::new()
            .name(format!("xmlrpc-accept-{}", local.port()))
            .spawn(move || accept_loop(listener, sh, handler))?;
        Ok(Server { local, shared, accept: Mutex::new(Some(accept)) })
    }

    /// The bound port.
    pub fn port(&self) -> u16 {
        self.local.port()
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// Stops accepting, closes idle connections and lets busy ones finish their current response.
    /// Idempotent; safe to call from inside a handler (it does not wait for connection threads).
    pub fn shutdown(&self) {
        if self.shared.stop.swap(true, Ordering::SeqCst) {
            return;
        }
        // Wake the accept thread with a connection of our own.
        let wake_ip = match self.local.ip() {
            IpAddr::V4(ip) if ip.is_unspecified() => IpAddr::V4(Ipv4Addr::LOCALHOST),
            IpAddr::V6(ip) if ip.is_unspecified() => IpAddr::V6(Ipv6Addr::LOCALHOST),
            ip => ip,
        };
        let woke =
            TcpStream::connect_timeout(&SocketAddr::new(wake_ip, self.local.port()), Duration::from_secs(1)).is_ok();
        // Half-close the read side of every open connection: a thread waiting for a request sees
        // EOF and exits, one in a handler can still write its response.
        if let Ok(conns) = self.shared.conns.lock() {
            for s in conns.values() {
                let _ = s.shutdown(Shutdown::Read);
            }
        }
        let handle = self.accept.lock().ok().and_then(|mut h| h.take());
        if let (true, Some(h)) = (woke, handle) {
            let _ = h.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>, handler: Handler) {
    for incoming in listener.incoming() {
        if shared.stop.load(Ordering::SeqCst) {
            break;
        }
        let stream = match incoming {
            Ok(s) => s,
            Err(_) => {
                // E.g. out of file descriptors: back off instead of spinning.
                std::thread::sleep(Duration::from_millis(50));
                continue;
            }
        };
        let Ok(peer) = stream.peer_addr() else { continue };
        let pass = match shared.gate.enter(peer.ip()) {
            Ok(p) => p,
            Err(full) => {
                refuse_at_once(stream, &full.to_string());
                continue;
            }
        };
        let id = shared.next_id.fetch_add(1, Ordering::SeqCst);
        if let (Ok(clone), Ok(mut conns)) = (stream.try_clone(), shared.conns.lock()) {
            conns.insert(id, clone);
        }
        let sh = Arc::clone(&shared);
        let h = Arc::clone(&handler);
        let spawned = std::thread::Builder::new().name("xmlrpc-conn".into()).spawn(move || {
            serve_connection(stream, &h, &sh);
            if let Ok(mut conns) = sh.conns.lock() {
                conns.remove(&id);
            }
            drop(pass);
        });
        if spawned.is_err() {
            if let Ok(mut conns) = shared.conns.lock() {
                conns.remove(&id);
            }
        }
    }
}

/// Answers `503` without waiting (a non-blocking write of what the socket takes) and closes:
/// the accept thread never blocks on a peer over a cap.
fn refuse_at_once(mut stream: TcpStream, why: &str) {
    let body = format!("too many connections: {why}\n");
    let resp = format!(
        "HTTP/1.1 503 Service Unavailable\r\nServer: ferrobase\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    if stream.set_nonblocking(true).is_ok() {
        let _ = stream.write(resp.as_bytes());
    }
    let _ = stream.shutdown(Shutdown::Both);
}

fn reason_phrase(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        405 => "Method Not Allowed",
        411 => "Length Required",
        413 => "Content Too Large",
        415 => "Unsupported Media Type",
        431 => "Request Header Fields Too Large",
        501 => "Not Implemented",
        503 => "Service Unavailable",
        505 => "HTTP Version Not Supported",
        _ => "Error",
    }
}

fn write_plain(stream: &mut TcpStream, status: u16, reason: &str, msg: &str) -> io::Result<()> {
    let body = format!("{msg}\n");
    let extra = if status == 405 { "Allow: POST\r\n" } else { "" };
    let resp = format!(
        "HTTP/1.1 {status} {reason}\r\nServer: ferrobase\r\nContent-Type: text/plain; charset=utf-8\r\n{extra}Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(resp.as_bytes())?;
    stream.flush()?;
    lingering_close(stream);
    Ok(())
}

/// Half-closes the write side and discards what the client still sends (briefly), so that the
/// kernel does not answer unread data with a reset that would destroy the error response.
fn lingering_close(stream: &mut TcpStream) {
    let _ = stream.shutdown(Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(500)));
    let deadline = Instant::now() + Duration::from_secs(1);
    let mut buf = [0u8; 8192];
    let mut total = 0usize;
    while Instant::now() < deadline && total < (1 << 20) {
        match stream.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => total += n,
        }
    }
}

struct Request {
    framing: Framing,
    keep_alive: bool,
    expect_continue: bool,
}

/// Checks a request head: `Err((status, message))` for anything the server will not serve.
fn check_request(head: &Head, max_body: usize) -> Result<Request, (u16, String)> {
    let parts: Vec<&str> = head.start.split_whitespace().collect();
    let [method, _target, version] = parts[..] else {
        return Err((400, format!("bad request line {:?}", head.start.chars().take(80).collect::<String>())));
    };
    if !version.starts_with("HTTP/1.") {
        return Err((505, format!("unsupported version {version}")));
    }
    if method != "POST" {
        return Err((405, format!("XML-RPC needs POST, not {method}")));
    }
    let http10 = version == "HTTP/1.0";
    let keep_alive =
        if http10 { head.has_token("connection", "keep-alive") } else { !head.has_token("connection", "close") };
    head.content_encoding_ok().map_err(|m| (415, m))?;
    let framing = match head.framing() {
        Ok(Some(f)) => f,
        Ok(None) => return Err((411, "a Content-Length is required".into())),
        Err(m) if m.starts_with("unsupported Transfer-Encoding") => return Err((501, m)),
        Err(m) => return Err((400, m)),
    };
    if let Framing::Length(n) = framing {
        if n > max_body {
            return Err((413, format!("request body of {n} bytes exceeds {max_body}")));
        }
    }
    let expect_continue = !http10 && head.has_token("expect", "100-continue");
    Ok(Request { framing, keep_alive, expect_continue })
}

/// What the server makes of the start of a request stream: `Ok` with the header block's length
/// if the head through its blank line is there and acceptable (the request line, version,
/// method, framing and encodings as [`Server`] checks them, with bodies of at most `max_body`
/// bytes), else the HTTP status and message the server would refuse it with. The same code as
/// the server's, without a socket: the fuzz targets drive it.
pub fn check_request_head(stream_start: &[u8], max_body: usize) -> Result<usize, (u16, String)> {
    let skip = stream_start.iter().take_while(|&&c| c == b'\r' || c == b'\n').count();
    let rest = &stream_start[skip..];
    let Some(end) = find_head_end(rest) else {
        return Err(if rest.len() > MAX_HEADER_BYTES {
            (431, "request header too large".into())
        } else {
            (400, "the header block has no blank line".into())
        });
    };
    let head = Head::parse(&rest[..end]).map_err(|m| (400, m))?;
    check_request(&head, max_body)?;
    Ok(skip + end)
}

fn serve_connection(stream: TcpStream, handler: &Handler, shared: &Shared) {
    let _ = stream.set_nodelay(true);
    let limits = shared.limits;
    let _ = stream.set_write_timeout(Some(limits.io_timeout));
    let mut reader = HttpReader::new(stream, limits.io_timeout, None);
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            return;
        }
        reader.deadline = None;
        let head = match reader.read_head(MAX_HEADER_BYTES, Some(limits.request_deadline)) {
            Ok(Some(h)) => h,
            Ok(None) | Err(HttpErr::Io(_)) | Err(HttpErr::Eof(_)) => return,
            Err(HttpErr::TooLarge(_)) => {
                let _ = write_plain(&mut reader.stream, 431, reason_phrase(431), "request header too large");
                return;
            }
            Err(HttpErr::Bad(m)) => {
                let _ = write_plain(&mut reader.stream, 400, reason_phrase(400), &m);
                return;
            }
        };
        let req =
            match Head::parse(&head).map_err(|m| (400, m)).and_then(|h| check_request(&h, limits.max_request_bytes)) {
                Ok(r) => r,
                Err((status, msg)) => {
                    let _ = write_plain(&mut reader.stream, status, reason_phrase(status), &msg);
                    return;
                }
            };
        if req.expect_continue && reader.stream.write_all(b"HTTP/1.1 100 Continue\r\n\r\n").is_err() {
            return;
        }
        let body = match reader.read_body(req.framing, limits.max_request_bytes) {
            Ok(b) => b,
            Err(HttpErr::TooLarge(limit)) => {
                let _ =
                    write_plain(&mut reader.stream, 413, reason_phrase(413), &format!("request body exceeds {limit}"));
                return;
            }
            Err(HttpErr::Bad(m)) => {
                let _ = write_plain(&mut reader.stream, 400, reason_phrase(400), &m);
                return;
            }
            Err(_) => return,
        };
        let xml = handle_body(&body, handler);
        let keep = req.keep_alive && !shared.stop.load(Ordering::SeqCst);
        let resp = format!(
            "HTTP/1.1 200 OK\r\nServer: ferrobase\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n{}\r\n",
            xml.len(),
            if keep { "Connection: keep-alive\r\n" } else { "Connection: close\r\n" }
        );
        let mut out = resp.into_bytes();
        out.extend_from_slice(xml.as_bytes());
        if reader.stream.write_all(&out).and_then(|_| reader.stream.flush()).is_err() || !keep {
            return;
        }
    }
}

/// The response XML for one request body.
fn handle_body(body: &[u8], handler: &Handler) -> String {
    let (method, params) = match parse_method_call(body) {
        Ok(c) => c,
        Err(e) => return fault_xml(FAULT_PARSE_ERROR, &format!("cannot parse the request: {e}")),
    };
    if method == "system.multicall" {
        return match multicall(params, handler) {
            Ok(v) => method_response_xml(&v),
            Err((code, msg)) => fault_xml(code, &msg),
        };
    }
    match dispatch(handler, &method, params) {
        Ok(v) => method_response_xml(&v),
        Err((code, msg)) => fault_xml(code, &msg),
    }
}

fn dispatch(handler: &Handler, method: &str, params: Vec<Value>) -> Result<Value, (i32, String)> {
    match catch_unwind(AssertUnwindSafe(|| handler(method, params))) {
        Ok(r) => r,
        Err(_) => Err((FAULT_INTERNAL_ERROR, format!("internal error: the handler of {method} panicked"))),
    }
}

/// `system.multicall([{methodName, params}, …])`: `[result]` per call, or a fault struct.
fn multicall(params: Vec<Value>, handler: &Handler) -> Result<Value, (i32, String)> {
    let Some(Value::Array(calls)) = params.into_iter().next() else {
        return Err((FAULT_INVALID_PARAMS, "system.multicall takes one array of {methodName, params} structs".into()));
    };
    let fault = |code: i32, msg: String| {
        Value::Struct(vec![("faultCode".into(), Value::Int(code)), ("faultString".into(), Value::Str(msg))])
    };
    let mut out = Vec::with_capacity(calls.len());
    for c in calls {
        let name = c.get("methodName").and_then(Value::as_str).map(str::to_string);
        let args = c.get("params").and_then(Value::as_array).map(<[Value]>::to_vec);
        out.push(match (name, args) {
            (Some(n), _) if n == "system.multicall" => {
                fault(FAULT_INVALID_PARAMS, "recursive system.multicall is not allowed".into())
            }
            (Some(n), Some(a)) => match dispatch(handler, &n, a) {
                Ok(v) => Value::Array(vec![v]),
                Err((code, msg)) => fault(code, msg),
            },
            _ => fault(FAULT_INVALID_PARAMS, "each call needs a string methodName and an array params".into()),
        });
    }
    Ok(Value::Array(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROSMASTER_GET_PARAM: &str = "<?xml version='1.0'?>
<methodResponse>
<params>
<param>
<value><array><data>
<value><int>1</int></value>
<value><string>Parameter [/ns]</string></value>
<value><struct>
<member>
<name>p</name>
<value><struct>
<member>
<name>a</name>
<value><int>1</int></value>
</member>
<member>
<name>b</name>
<value><array><data>
<value><double>1.5</double></value>
<value><boolean>1</boolean></value>
<value><string>x &amp; &lt;y&gt;</string></value>
</data></array></value>
</member>
</struct></value>
</member>
</struct></value>
</data></array></value>
</param>
</params>
</methodResponse>
";

    const ROSMASTER_SYSTEM_STATE: &str = "<?xml version='1.0'?>
<methodResponse>
<params>
<param>
<value><array><data>
<value><int>1</int></value>
<value><string>current system state</string></value>
<value><array><data>
<value><array><data>
</data></array></value>
<value><array><data>
</data></array></value>
<value><array><data>
</data></array></value>
</data></array></value>
</data></array></value>
</param>
</params>
</methodResponse>
";

    const ROSMASTER_FAULT: &str = "<?xml version='1.0'?>
<methodResponse>
<fault>
<value><struct>
<member>
<name>faultCode</name>
<value><int>1</int></value>
</member>
<member>
<name>faultString</name>
<value><string>&lt;class 'Exception'&gt;:method \"noSuch\" is not supported</string></value>
</member>
</struct></value>
</fault>
</methodResponse>
";

    fn s(v: &str) -> Value {
        Value::Str(v.to_string())
    }

    fn every_kind() -> Value {
        Value::Struct(vec![
            ("int".into(), Value::Int(-7)),
            ("max".into(), Value::Int(i32::MAX)),
            ("min".into(), Value::Int(i32::MIN)),
            ("t".into(), Value::Bool(true)),
            ("f".into(), Value::Bool(false)),
            ("str".into(), s("a <b> & \"c\" 'd' \r\n\t é ✓ \u{1}")),
            ("empty".into(), s("")),
            ("pi".into(), Value::Double(std::f64::consts::PI)),
            ("tiny".into(), Value::Double(1e-300)),
            ("huge".into(), Value::Double(-1.7976931348623157e308)),
            ("inf".into(), Value::Double(f64::INFINITY)),
            ("arr".into(), Value::Array(vec![Value::Int(1), s("two"), Value::Array(vec![])])),
            ("st".into(), Value::Struct(vec![])),
            ("b64".into(), Value::Base64((0u8..=255).collect())),
            ("b64e".into(), Value::Base64(vec![])),
            ("dt".into(), Value::DateTime("20260101T12:00:00".into())),
            ("nil".into(), Value::Nil),
            ("name & <esc>".into(), Value::Int(0)),
        ])
    }

    #[test]
    fn every_value_kind_round_trips() {
        let v = every_kind();
        assert_eq!(parse_value(v.to_xml().as_bytes()).unwrap(), v);
        let call = method_call_xml("some.method", &[v.clone(), Value::Int(3)]);
        let (m, p) = parse_method_call(call.as_bytes()).unwrap();
        assert_eq!(m, "some.method");
        assert_eq!(p, vec![v.clone(), Value::Int(3)]);
        assert_eq!(parse_method_response(method_response_xml(&v).as_bytes()).unwrap(), v);
        let nan = parse_value(Value::Double(f64::NAN).to_xml().as_bytes()).unwrap();
        assert!(nan.as_f64().unwrap().is_nan());
        for b in 0..7usize {
            let data: Vec<u8> = (0..b as u8).map(|i| i.wrapping_mul(77)).collect();
            assert_eq!(base64_decode(&base64_encode(&data)).unwrap(), data);
        }
    }

    #[test]
    fn accessors_and_from() {
        let v = every_kind();
        assert_eq!(v.get("int").and_then(Value::as_i32), Some(-7));
        assert_eq!(v.get("int").and_then(Value::as_f64), Some(-7.0));
        assert_eq!(v.get("t").and_then(Value::as_bool), Some(true));
        assert_eq!(v.get("empty").and_then(Value::as_str), Some(""));
        assert_eq!(v.get("arr").and_then(Value::as_array).map(<[Value]>::len), Some(3));
        assert_eq!(v.get("missing"), None);
        assert_eq!(Value::Int(1).get("x"), None);
        assert_eq!(Value::from(3), Value::Int(3));
        assert_eq!(Value::from(true), Value::Bool(true));
        assert_eq!(Value::from("x"), s("x"));
        assert_eq!(Value::from(String::from("y")), s("y"));
        assert_eq!(Value::from(0.5), Value::Double(0.5));
        assert_eq!(Value::from(vec![Value::Nil]), Value::Array(vec![Value::Nil]));
        let dup = Value::Struct(vec![("k".into(), Value::Int(1)), ("k".into(), Value::Int(2))]);
        assert_eq!(dup.get("k"), Some(&Value::Int(2)));
    }

    #[test]
    fn escaping() {
        assert_eq!(escape("a<b>&c\r"), "a&lt;b&gt;&amp;c&#13;");
        let x = method_call_xml("m<&>", &[s("</string><int>1</int>")]);
        assert!(!x.contains("</string><int>"));
        let (m, p) = parse_method_call(x.as_bytes()).unwrap();
        assert_eq!(m, "m<&>");
        assert_eq!(p, vec![s("</string><int>1</int>")]);
    }

    #[test]
    fn parses_real_rosmaster_responses() {
        let v = parse_method_response(ROSMASTER_GET_PARAM.as_bytes()).unwrap();
        let a = v.as_array().unwrap();
        assert_eq!(a[0], Value::Int(1));
        assert_eq!(a[1], s("Parameter [/ns]"));
        let p = a[2].get("p").unwrap();
        assert_eq!(p.get("a"), Some(&Value::Int(1)));
        assert_eq!(p.get("b"), Some(&Value::Array(vec![Value::Double(1.5), Value::Bool(true), s("x & <y>")])));
        let v = parse_method_response(ROSMASTER_SYSTEM_STATE.as_bytes()).unwrap();
        assert_eq!(v.as_array().unwrap()[2], Value::Array(vec![Value::Array(vec![]); 3]));
        match parse_method_response(ROSMASTER_FAULT.as_bytes()) {
            Err(XmlRpcError::Fault { code, message }) => {
                assert_eq!(code, 1);
                assert_eq!(message, "<class 'Exception'>:method \"noSuch\" is not supported");
            }
            other => panic!("expected a fault, got {other:?}"),
        }
        // A fault code sent as a double counts only as a whole number in range (`as` would
        // saturate 1e10 to i32::MAX).
        for (double, code) in [("3.0", 3), ("1e10", 0), ("2.5", 0), ("nan", 0)] {
            let doc = ROSMASTER_FAULT.replace("<int>1</int>", &format!("<double>{double}</double>"));
            match parse_method_response(doc.as_bytes()) {
                Err(XmlRpcError::Fault { code: c, .. }) => assert_eq!(c, code, "{double}"),
                other => panic!("{double}: expected a fault, got {other:?}"),
            }
        }
    }

    #[test]
    fn tolerant_forms() {
        let doc = "\u{feff}<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- hi -->\n<methodCall>\n  <methodName> getPid </methodName>\n  <params>\n    <param><value>untyped &#x41;&#66;&quot;&apos;</value></param>\n    <param><value>  </value></param>\n    <param><value/></param>\n    <param><value><i4> 42 </i4></value></param>\n    <param><value><i8>-5</i8></value></param>\n    <param><value><ex:i8 xmlns:ex=\"x\">4294967296</ex:i8></value></param>\n    <param><value><boolean>true</boolean></value></param>\n    <param><value><double>1e3</double></value></param>\n    <param><value><string/></value></param>\n    <param><value><string><![CDATA[<raw & stuff>]]> tail</string></value></param>\n    <param><value><base64>\n AAEC\n /w==\n</base64></value></param>\n    <param><value><array><data/></array></value></param>\n    <param><value><array><value><int>1</int></value></array></value></param>\n    <param><value><struct/></value></param>\n    <param><value><ex:nil/></value></param>\n    <param><value><nil></nil></value></param>\n    <param><value><string>a\r\nb\rc</string></value></param>\n  </params>\n</methodCall>\n<!-- trailing comment -->\n";
        let (m, p) = parse_method_call(doc.as_bytes()).unwrap();
        assert_eq!(m, "getPid");
        assert_eq!(
            p,
            vec![
                s("untyped AB\"'"),
                s("  "),
                s(""),
                Value::Int(42),
                Value::Int(-5),
                Value::Double(4294967296.0),
                Value::Bool(true),
                Value::Double(1000.0),
                s(""),
                s("<raw & stuff> tail"),
                Value::Base64(vec![0, 1, 2, 255]),
                Value::Array(vec![]),
                Value::Array(vec![Value::Int(1)]),
                Value::Struct(vec![]),
                Value::Nil,
                Value::Nil,
                s("a\nb\nc"),
            ]
        );
        let (_, p) = parse_method_call(b"<methodCall><methodName>x</methodName></methodCall>").unwrap();
        assert!(p.is_empty());
        let (_, p) = parse_method_call(b"<methodCall><methodName>x</methodName><params/></methodCall>").unwrap();
        assert!(p.is_empty());
    }

    fn parse_err(doc: &str) -> ParseError {
        match parse_method_call(doc.as_bytes()) {
            Err(e) => e,
            Ok(v) => panic!("{doc:?} parsed as {v:?}"),
        }
    }

    #[test]
    fn malformed_documents_are_errors() {
        let wrap =
            |v: &str| format!("<methodCall><methodName>m</methodName><params><param>{v}</param></params></methodCall>");
        let cases = [
            String::new(),
            "   ".into(),
            "not xml".into(),
            "<methodCall>".into(),
            "<methodCall><methodName>m</methodName><params><param><value><int>1".into(),
            "<methodCall><methodName>m</methodName><params><param><value><int>1</int></value></param></params>".into(),
            "<methodCall><methodName></methodName></methodCall>".into(),
            "<methodCall><methodName>m</methodName></methodCall><extra/>".into(),
            "<methodCall><methodName>m</methodName></methodCall>junk".into(),
            "<!DOCTYPE x [<!ENTITY a 'b'>]><methodCall/>".into(),
            "<methodCall><methodName>m</methodName></methodCall".into(),
            "<methodCall><methodName>m</methodName><!-- unterminated".into(),
            wrap("<value><int>x</int></value>"),
            wrap("<value><int>99999999999999999999</int></value>"),
            wrap("<value><boolean>2</boolean></value>"),
            wrap("<value><double>abc</double></value>"),
            wrap("<value><double></double></value>"),
            wrap("<value><base64>@@@@</base64></value>"),
            wrap("<value><base64>QQ==QQ</base64></value>"),
            wrap("<value><blob>1</blob></value>"),
            wrap("<value>text<int>1</int></value>"),
            wrap("<value><int>1</int>junk</value>"),
            wrap("<value><string>&bogus;</string></value>"),
            wrap("<value><string>a & b</string></value>"),
            wrap("<value><string>&#xD800;</string></value>"),
            wrap("<value><string>&#99999999;</string></value>"),
            wrap("<value><struct><member><value><int>1</int></value></member></struct></value>"),
            wrap("<value><struct><member><name>a</name></member></struct></value>"),
            wrap("<value><array><data><int>1</int></data></array></value>"),
            wrap("<value><array><data><value>1</value></array></value>"),
            wrap("<value><string>a</int></value>"),
            wrap(""),
            wrap("<value><nil>x</nil></value>"),
            wrap("<value><i4><i4>1</i4></i4></value>"),
        ];
        for c in &cases {
            let e = parse_err(c);
            assert!(!e.what.is_empty());
            assert!(e.offset <= c.len(), "{c:?}: offset {} beyond the document", e.offset);
        }
        // Every truncation of a valid document is an error, never a panic.
        let full = method_call_xml("m", &[every_kind()]);
        for cut in 0..full.trim_end().len() {
            if full.is_char_boundary(cut) {
                assert!(parse_method_call(&full.as_bytes()[..cut]).is_err(), "truncated at {cut} parsed");
            }
        }
        // Arbitrary bytes: no panic (invalid UTF-8 included).
        assert!(parse_method_call(&[0xff, 0xfe, b'<']).is_err());
        let mut x: u32 = 12345;
        for _ in 0..3000 {
            let mut doc = full.clone().into_bytes();
            for _ in 0..3 {
                x = x.wrapping_mul(1103515245).wrapping_add(12345);
                let i = (x as usize >> 8) % doc.len();
                doc[i] = if x & 1 == 0 { b"<>/&;x \"=!?[]-#"[(x as usize >> 4) % 15] } else { (x >> 16) as u8 };
            }
            let _ = parse_method_call(&doc);
        }
    }

    #[test]
    fn responses_need_exactly_one_param() {
        for doc in [
            "<methodResponse><params></params></methodResponse>",
            "<methodResponse><params><param><value>a</value></param><param><value>b</value></param></params></methodResponse>",
            "<methodResponse></methodResponse>",
            "<methodResponse><fault></fault></methodResponse>",
        ] {
            assert!(matches!(parse_method_response(doc.as_bytes()), Err(XmlRpcError::Parse(_))), "{doc}");
        }
    }

    #[test]
    fn nesting_is_bounded() {
        let nest = |n: usize| {
            let mut x = String::new();
            for _ in 0..n - 1 {
                x.push_str("<value><array><data>");
            }
            x.push_str("<value>leaf</value>");
            for _ in 0..n - 1 {
                x.push_str("</data></array></value>");
            }
            x
        };
        assert!(parse_value(nest(MAX_DEPTH).as_bytes()).is_ok());
        let e = parse_value(nest(MAX_DEPTH + 1).as_bytes()).unwrap_err();
        assert!(e.what.contains("nested deeper"), "{e}");
        // Far deeper (would overflow a naive recursive parser): still just an error.
        let e = parse_value(nest(100_000).as_bytes()).unwrap_err();
        assert!(e.what.contains("nested deeper"), "{e}");
        let mut st = String::new();
        for _ in 0..200 {
            st.push_str("<value><struct><member><name>a</name>");
        }
        assert!(parse_value(st.as_bytes()).unwrap_err().what.contains("nested deeper"));
    }

    #[test]
    fn uris() {
        let u = HttpUri::parse("http://localhost:11311/").unwrap();
        assert_eq!((u.host.as_str(), u.port, u.path.as_str()), ("localhost", 11311, "/"));
        let u = HttpUri::parse("http://[::1]:8080/RPC2").unwrap();
        assert_eq!(
            (u.host.as_str(), u.port, u.path.as_str(), u.authority()),
            ("::1", 8080, "/RPC2", "[::1]:8080".into())
        );
        let u = HttpUri::parse("HTTP://host").unwrap();
        assert_eq!((u.port, u.path.as_str()), (80, "/"));
        for bad in [
            "",
            "localhost:11311",
            "https://x:1/",
            "http://:1/",
            "http://x:99999/",
            "http://x:ab/",
            "http://[::1/",
            "rosrpc://x:1",
        ] {
            assert!(matches!(HttpUri::parse(bad), Err(XmlRpcError::InvalidUri { .. })), "{bad}");
        }
    }

    fn echo_server() -> Server {
        let handler: Handler = Arc::new(|method: &str, params: Vec<Value>| match method {
            "echo" => Ok(Value::Array(params)),
            "fail" => Err((42, "asked to fail".to_string())),
            "sleep" => {
                std::thread::sleep(Duration::from_millis(400));
                Ok(Value::Int(1))
            }
            "panic" => panic!("handler panic (expected in this test)"),
            _ => Err((FAULT_METHOD_NOT_FOUND, format!("no method {method}"))),
        });
        Server::bind("127.0.0.1:0", handler).unwrap()
    }

    fn raw_exchange(port: u16, request: &[u8]) -> String {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.write_all(request).unwrap();
        // Done sending: a server waiting for more sees EOF.
        let _ = s.shutdown(Shutdown::Write);
        let mut out = Vec::new();
        let _ = s.read_to_end(&mut out);
        String::from_utf8_lossy(&out).into_owned()
    }

    #[test]
    fn client_and_server() {
        let srv = echo_server();
        let uri = format!("http://127.0.0.1:{}/", srv.port());
        let t = Duration::from_secs(5);
        let v = every_kind();
        assert_eq!(call(&uri, "echo", std::slice::from_ref(&v), t).unwrap(), Value::Array(vec![v]));
        match call(&uri, "fail", &[], t) {
            Err(XmlRpcError::Fault { code: 42, message }) => assert_eq!(message, "asked to fail"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(call(&uri, "nope", &[], t), Err(XmlRpcError::Fault { code: FAULT_METHOD_NOT_FOUND, .. })));
        assert!(matches!(call(&uri, "panic", &[], t), Err(XmlRpcError::Fault { code: FAULT_INTERNAL_ERROR, .. })));
        // The server survives the panic.
        assert_eq!(call(&uri, "echo", &[], t).unwrap(), Value::Array(vec![]));
        // A timeout shorter than the handler.
        assert!(matches!(call(&uri, "sleep", &[], Duration::from_millis(50)), Err(XmlRpcError::Timeout { .. })));
        // Large bodies.
        let big = s(&"x".repeat(MAX_REQUEST_BYTES - 1024));
        assert_eq!(call(&uri, "echo", std::slice::from_ref(&big), t).unwrap(), Value::Array(vec![big]));
        // multicall
        let mc = Value::Array(vec![
            Value::Struct(vec![("methodName".into(), s("echo")), ("params".into(), Value::Array(vec![Value::Int(1)]))]),
            Value::Struct(vec![("methodName".into(), s("fail")), ("params".into(), Value::Array(vec![]))]),
            Value::Struct(vec![("methodName".into(), s("system.multicall")), ("params".into(), Value::Array(vec![]))]),
        ]);
        let r = call(&uri, "system.multicall", &[mc], t).unwrap();
        let r = r.as_array().unwrap();
        assert_eq!(r[0], Value::Array(vec![Value::Array(vec![Value::Int(1)])]));
        assert_eq!(r[1].get("faultCode"), Some(&Value::Int(42)));
        assert_eq!(r[2].get("faultCode"), Some(&Value::Int(FAULT_INVALID_PARAMS)));
    }

    #[test]
    fn connection_errors_are_typed() {
        let port = {
            let l = TcpListener::bind("127.0.0.1:0").unwrap();
            l.local_addr().unwrap().port()
        };
        let uri = format!("http://127.0.0.1:{port}/");
        assert!(matches!(call(&uri, "x", &[], Duration::from_secs(1)), Err(XmlRpcError::Connect { .. })));
        assert!(matches!(call("bogus", "x", &[], Duration::from_secs(1)), Err(XmlRpcError::InvalidUri { .. })));
        // A server that accepts but never answers: a timeout, not a hang.
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let uri = format!("http://127.0.0.1:{}/", l.local_addr().unwrap().port());
        let t0 = Instant::now();
        assert!(matches!(call(&uri, "x", &[], Duration::from_millis(300)), Err(XmlRpcError::Timeout { .. })));
        assert!(t0.elapsed() < Duration::from_secs(3));
    }

    /// A one-shot HTTP server answering `response` to whatever comes.
    fn canned(response: Vec<u8>) -> String {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = l.local_addr().unwrap().port();
        std::thread::spawn(move || {
            if let Ok((mut s, _)) = l.accept() {
                let _ = s.set_read_timeout(Some(Duration::from_millis(200)));
                let mut b = [0u8; 65536];
                let _ = s.read(&mut b);
                let _ = s.write_all(&response);
            }
        });
        format!("http://127.0.0.1:{port}/")
    }

    #[test]
    fn client_reads_every_framing() {
        let t = Duration::from_secs(5);
        let body = method_response_xml(&s("ok"));
        let len = format!("HTTP/1.1 200 OK\r\nContent-length: {}\r\n\r\n{body}", body.len());
        assert_eq!(call(&canned(len.into_bytes()), "m", &[], t).unwrap(), s("ok"));
        let eof = format!("HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\n\r\n{body}");
        assert_eq!(call(&canned(eof.into_bytes()), "m", &[], t).unwrap(), s("ok"));
        let (a, b) = body.split_at(10);
        let chunked = format!(
            "HTTP/1.1 100 Continue\r\n\r\nHTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n{:x};ext=1\r\n{a}\r\n{:x}\r\n{b}\r\n0\r\nX-Trailer: 1\r\n\r\n",
            a.len(),
            b.len()
        );
        assert_eq!(call(&canned(chunked.into_bytes()), "m", &[], t).unwrap(), s("ok"));
        // Truncated body, bad status, garbage, a non-200.
        let trunc = format!("HTTP/1.1 200 OK\r\nContent-Length: {}\r\n\r\n{}", body.len() + 10, body);
        assert!(matches!(call(&canned(trunc.into_bytes()), "m", &[], t), Err(XmlRpcError::Http { .. })));
        assert!(matches!(call(&canned(b"garbage\r\n\r\n".to_vec()), "m", &[], t), Err(XmlRpcError::Http { .. })));
        assert!(matches!(call(&canned(Vec::new()), "m", &[], t), Err(XmlRpcError::Http { .. })));
        let e404 = b"HTTP/1.1 404 Not Found\r\nContent-Length: 4\r\n\r\nnope".to_vec();
        match call(&canned(e404), "m", &[], t) {
            Err(XmlRpcError::HttpStatus { status: 404, reason, .. }) => assert_eq!(reason, "Not Found: nope"),
            other => panic!("{other:?}"),
        }
        let huge = format!("HTTP/1.1 200 OK\r\nContent-Length: {}\r\n\r\n", MAX_RESPONSE_BYTES + 1);
        assert!(matches!(call(&canned(huge.into_bytes()), "m", &[], t), Err(XmlRpcError::TooLarge { .. })));
        let notxml = b"HTTP/1.1 200 OK\r\nContent-Length: 5\r\n\r\nhello".to_vec();
        assert!(matches!(call(&canned(notxml), "m", &[], t), Err(XmlRpcError::Response { .. })));
    }

    #[test]
    fn server_rejects_malformed_requests() {
        let srv = echo_server();
        let p = srv.port();
        let r = raw_exchange(p, b"GET / HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(r.starts_with("HTTP/1.1 405"), "{r}");
        let r = raw_exchange(p, b"POST / HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(r.starts_with("HTTP/1.1 411"), "{r}");
        let r = raw_exchange(p, b"POST / HTTP/1.1\r\nContent-Length: abc\r\n\r\n");
        assert!(r.starts_with("HTTP/1.1 400"), "{r}");
        let r =
            raw_exchange(p, format!("POST / HTTP/1.1\r\nContent-Length: {}\r\n\r\n", MAX_REQUEST_BYTES + 1).as_bytes());
        assert!(r.starts_with("HTTP/1.1 413"), "{r}");
        let r = raw_exchange(p, b"nonsense\r\n\r\n");
        assert!(r.starts_with("HTTP/1.1 400"), "{r}");
        let r = raw_exchange(p, b"POST / HTTP/1.1\r\nContent-Length: 9\r\nConnection: close\r\n\r\n<bad xml>");
        assert!(r.starts_with("HTTP/1.1 200") && r.contains("<name>faultCode</name><value><int>-32700</int>"), "{r}");
        let mut huge_head = b"POST / HTTP/1.1\r\n".to_vec();
        huge_head.extend(vec![b'a'; MAX_HEADER_BYTES + 10]);
        let r = raw_exchange(p, &huge_head);
        assert!(r.starts_with("HTTP/1.1 431"), "{r}");
        // Truncated body then close: the server just drops the connection, and keeps serving.
        let _ = raw_exchange(p, b"POST / HTTP/1.1\r\nContent-Length: 100\r\n\r\n<methodCall>");
        let uri = format!("http://127.0.0.1:{p}/");
        assert_eq!(call(&uri, "echo", &[], Duration::from_secs(5)).unwrap(), Value::Array(vec![]));
    }

    #[test]
    fn keep_alive_pipelining_and_continue() {
        let srv = echo_server();
        let body = method_call_xml("echo", &[Value::Int(7)]);
        let one = format!("POST /RPC2 HTTP/1.1\r\nHost: x\r\nContent-Length: {}\r\n\r\n{body}", body.len());
        let last = format!(
            "POST / HTTP/1.1\r\nContent-Length: {}\r\nExpect: 100-continue\r\nConnection: close\r\n\r\n{body}",
            body.len()
        );
        let r = raw_exchange(srv.port(), format!("{one}{one}{last}").as_bytes());
        assert_eq!(r.matches("HTTP/1.1 200 OK").count(), 3, "{r}");
        assert_eq!(r.matches("HTTP/1.1 100 Continue").count(), 1, "{r}");
        assert_eq!(r.matches("<int>7</int>").count(), 3, "{r}");
        // HTTP/1.0 without keep-alive closes after one response.
        let r = raw_exchange(
            srv.port(),
            format!("POST / HTTP/1.0\r\nContent-Length: {}\r\n\r\n{body}", body.len()).as_bytes(),
        );
        assert!(r.contains("Connection: close"), "{r}");
        // Chunked requests.
        let (a, b) = body.split_at(5);
        let ch = format!(
            "POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n{:x}\r\n{a}\r\n{:x}\r\n{b}\r\n0\r\n\r\n",
            a.len(),
            b.len()
        );
        let r = raw_exchange(srv.port(), ch.as_bytes());
        assert!(r.contains("<int>7</int>"), "{r}");
    }

    #[test]
    fn idle_connection_does_not_block_others() {
        let srv = echo_server();
        let uri = format!("http://127.0.0.1:{}/", srv.port());
        // One client connects and sends nothing, another sends half a request and stalls.
        let _idle = TcpStream::connect(("127.0.0.1", srv.port())).unwrap();
        let mut half = TcpStream::connect(("127.0.0.1", srv.port())).unwrap();
        half.write_all(b"POST / HTTP/1.1\r\nContent-Length: 500\r\n\r\n<methodCall>").unwrap();
        let t0 = Instant::now();
        for _ in 0..5 {
            assert_eq!(
                call(&uri, "echo", &[Value::Int(1)], Duration::from_secs(2)).unwrap(),
                Value::Array(vec![Value::Int(1)])
            );
        }
        assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
        // Two slow handlers run concurrently.
        let t0 = Instant::now();
        let u2 = uri.clone();
        let th = std::thread::spawn(move || call(&u2, "sleep", &[], Duration::from_secs(5)).is_ok());
        assert!(call(&uri, "sleep", &[], Duration::from_secs(5)).is_ok());
        assert!(th.join().unwrap());
        assert!(t0.elapsed() < Duration::from_millis(750), "{:?}", t0.elapsed());
    }

    fn short_limits_server() -> Server {
        let handler: Handler = Arc::new(|_: &str, _: Vec<Value>| Ok(Value::Int(1)));
        let limits = ServerLimits {
            io_timeout: Duration::from_millis(800),
            request_deadline: Duration::from_secs(2),
            max_connections: 8,
            max_connections_per_host: 2,
            ..ServerLimits::default()
        };
        Server::bind_with("127.0.0.1:0", handler, limits).unwrap()
    }

    /// Regression (issue 27): blank lines before a request restarted the idle timeout and never
    /// started the request deadline, so CR/LF every few hundred ms held a connection for ever.
    #[test]
    fn trickled_blank_lines_do_not_outlive_the_request_deadline() {
        let srv = short_limits_server();
        let mut c = TcpStream::connect(("127.0.0.1", srv.port())).unwrap();
        c.set_read_timeout(Some(Duration::from_millis(300))).unwrap();
        let t0 = Instant::now();
        let mut closed = false;
        while !closed && t0.elapsed() < Duration::from_secs(20) {
            if c.write_all(b"\r\n").is_err() {
                closed = true;
                break;
            }
            let mut b = [0u8; 64];
            closed = match c.read(&mut b) {
                Ok(0) => true,
                Ok(_) => false,
                Err(e) => !matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut),
            };
        }
        assert!(closed, "a connection sending only CR/LF was still open after {:?}", t0.elapsed());
    }

    /// One address gets its share of the connections; the one over it is answered 503 at once
    /// (the accept thread does not wait for it), and the slot is free again once one closes.
    #[test]
    fn connections_per_host_are_capped() {
        let srv = short_limits_server();
        let uri = format!("http://127.0.0.1:{}/", srv.port());
        let held: Vec<TcpStream> = (0..2).map(|_| TcpStream::connect(("127.0.0.1", srv.port())).unwrap()).collect();
        // The held ones are registered before the next connection is looked at (one accept thread).
        let mut over = TcpStream::connect(("127.0.0.1", srv.port())).unwrap();
        over.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut text = String::new();
        let _ = over.read_to_string(&mut text);
        assert!(text.starts_with("HTTP/1.1 503"), "{text:?}");
        assert!(text.contains("connections from 127.0.0.1"), "{text:?}");
        match call(&uri, "x", &[], Duration::from_secs(5)) {
            Err(XmlRpcError::HttpStatus { status: 503, .. }) => {}
            other => panic!("a call over the cap: {other:?}"),
        }
        drop(held);
        // The server sees the EOFs and gives the slots back.
        let t0 = Instant::now();
        while call(&uri, "x", &[], Duration::from_secs(5)).is_err() {
            assert!(t0.elapsed() < Duration::from_secs(10), "the slots were not given back");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    #[test]
    fn shutdown_closes_idle_keep_alive_connections() {
        let handler: Handler = Arc::new(|_: &str, _: Vec<Value>| Ok(Value::Int(1)));
        let srv = Server::bind("127.0.0.1:0", Arc::clone(&handler)).unwrap();
        let mut c = TcpStream::connect(("127.0.0.1", srv.port())).unwrap();
        c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let body = method_call_xml("x", &[]);
        c.write_all(format!("POST / HTTP/1.1\r\nContent-Length: {}\r\n\r\n{body}", body.len()).as_bytes()).unwrap();
        let mut buf = [0u8; 4096];
        assert!(c.read(&mut buf).unwrap() > 0);
        // The connection is now idle in keep-alive; the handler is held by it and the accept loop.
        assert!(Arc::strong_count(&handler) >= 3);
        let t0 = Instant::now();
        srv.shutdown();
        srv.shutdown();
        while Arc::strong_count(&handler) > 1 {
            assert!(t0.elapsed() < Duration::from_secs(2), "connection threads still alive after shutdown");
            std::thread::sleep(Duration::from_millis(10));
        }
        let uri = format!("http://127.0.0.1:{}/", srv.port());
        assert!(call(&uri, "x", &[], Duration::from_millis(500)).is_err());
    }
}
