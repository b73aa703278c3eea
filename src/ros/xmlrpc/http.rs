//! HTTP/1.x as XML-RPC uses it: URIs, a bounded reader with idle timeouts and deadlines, header
//! blocks and body framing.

use super::*;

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

pub(super) enum HttpErr {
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
pub(super) enum Framing {
    Length(usize),
    Chunked,
    ToEof,
}

/// A buffered reader over a socket with an idle timeout per read and an optional overall deadline.
pub(super) struct HttpReader {
    pub(super) stream: TcpStream,
    buf: Vec<u8>,
    pos: usize,
    idle: Duration,
    pub(super) deadline: Option<Instant>,
}

impl HttpReader {
    pub(super) fn new(stream: TcpStream, idle: Duration, deadline: Option<Instant>) -> Self {
        HttpReader { stream, buf: Vec::new(), pos: 0, idle, deadline }
    }

    pub(super) fn available(&self) -> &[u8] {
        &self.buf[self.pos..]
    }

    pub(super) fn fill(&mut self) -> io::Result<usize> {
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

    pub(super) fn take(&mut self, n: usize) -> Vec<u8> {
        let v = self.buf[self.pos..self.pos + n].to_vec();
        self.pos += n;
        v
    }

    /// The header block through its blank line; `None` on a clean EOF before any byte.
    /// `deadline_after_first_byte` starts the reader's deadline once the first byte is there.
    pub(super) fn read_head(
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

    pub(super) fn read_line(&mut self) -> Result<String, HttpErr> {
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

    pub(super) fn read_exact_n(&mut self, n: usize) -> Result<Vec<u8>, HttpErr> {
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

    pub(super) fn read_body(&mut self, framing: Framing, limit: usize) -> Result<Vec<u8>, HttpErr> {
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
pub(super) fn find_head_end(b: &[u8]) -> Option<usize> {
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

/// Header fields a head may carry, at most (beyond: a malformed head).
pub const MAX_HEADER_FIELDS: usize = 64;

/// A parsed header block's fields (names lower-cased).
pub(super) struct Head {
    fields: Vec<(String, String)>,
}

/// A request's start line.
pub(super) struct RequestLine {
    pub method: String,
    /// `1` for HTTP/1.1, `0` for HTTP/1.0.
    pub minor_version: u8,
}

/// A response's status line.
pub(super) struct StatusLine {
    pub status: u16,
    pub reason: String,
}

fn fields_of(headers: &[httparse::Header<'_>]) -> Vec<(String, String)> {
    headers.iter().map(|h| (h.name.to_ascii_lowercase(), String::from_utf8_lossy(h.value).trim().to_string())).collect()
}

fn head_error(e: httparse::Error) -> String {
    match e {
        httparse::Error::TooManyHeaders => format!("more than {MAX_HEADER_FIELDS} header fields"),
        other => format!("malformed header: {other}"),
    }
}

impl Head {
    /// A request head (`bytes` through its blank line). `Err((status, message))`: 505 for an
    /// HTTP version other than 1.0 and 1.1, 400 otherwise.
    pub(super) fn parse_request(bytes: &[u8]) -> Result<(RequestLine, Head), (u16, String)> {
        let mut headers = [httparse::EMPTY_HEADER; MAX_HEADER_FIELDS];
        let mut req = httparse::Request::new(&mut headers);
        match req.parse(bytes) {
            Ok(httparse::Status::Complete(_)) => {}
            Ok(httparse::Status::Partial) => return Err((400, "incomplete request head".into())),
            Err(httparse::Error::Version) => return Err((505, "unsupported HTTP version".into())),
            Err(e) => return Err((400, head_error(e))),
        }
        let line =
            RequestLine { method: req.method.unwrap_or_default().to_string(), minor_version: req.version.unwrap_or(0) };
        Ok((line, Head { fields: fields_of(req.headers) }))
    }

    /// A response head (`bytes` through its blank line).
    pub(super) fn parse_response(bytes: &[u8]) -> Result<(StatusLine, Head), String> {
        let mut headers = [httparse::EMPTY_HEADER; MAX_HEADER_FIELDS];
        let mut resp = httparse::Response::new(&mut headers);
        let snippet = || String::from_utf8_lossy(&bytes[..bytes.len().min(80)]).trim().to_string();
        match resp.parse(bytes) {
            Ok(httparse::Status::Complete(_)) => {}
            Ok(httparse::Status::Partial) => return Err("incomplete response head".into()),
            Err(httparse::Error::Status | httparse::Error::Version) => {
                return Err(format!("bad status line {:?}", snippet()))
            }
            Err(e) => return Err(head_error(e)),
        }
        let line = StatusLine { status: resp.code.unwrap_or(0), reason: resp.reason.unwrap_or("").trim().to_string() };
        Ok((line, Head { fields: fields_of(resp.headers) }))
    }

    pub(super) fn all<'s>(&'s self, name: &'s str) -> impl Iterator<Item = &'s str> + 's {
        self.fields.iter().filter(move |(n, _)| n == name).map(|(_, v)| v.as_str())
    }

    pub(super) fn has_token(&self, name: &str, token: &str) -> bool {
        self.all(name).flat_map(|v| v.split(',')).any(|t| t.trim().eq_ignore_ascii_case(token))
    }

    /// The body framing from Transfer-Encoding / Content-Length; `None` if neither is present.
    pub(super) fn framing(&self) -> Result<Option<Framing>, String> {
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

    pub(super) fn content_encoding_ok(&self) -> Result<(), String> {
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

pub(super) fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut)
}
