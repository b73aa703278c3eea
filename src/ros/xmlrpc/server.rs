//! The XML-RPC server: one accept thread, one thread per connection, the caps of [`ServerLimits`].

use super::*;

/// A method handler: `(method name, params)` → result value, or `(fault code, fault string)`.
pub type Handler = Arc<dyn Fn(&str, Vec<Value>) -> Result<Value, (i32, String)> + Send + Sync>;

pub(super) struct Shared {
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

pub(super) fn accept_loop(listener: TcpListener, shared: Arc<Shared>, handler: Handler) {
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
pub(super) fn refuse_at_once(mut stream: TcpStream, why: &str) {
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

pub(super) fn reason_phrase(status: u16) -> &'static str {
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

pub(super) fn write_plain(stream: &mut TcpStream, status: u16, reason: &str, msg: &str) -> io::Result<()> {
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
pub(super) fn lingering_close(stream: &mut TcpStream) {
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

pub(super) struct Request {
    framing: Framing,
    keep_alive: bool,
    expect_continue: bool,
}

/// Checks a request head: `Err((status, message))` for anything the server will not serve.
pub(super) fn check_request(line: &RequestLine, head: &Head, max_body: usize) -> Result<Request, (u16, String)> {
    let method = line.method.as_str();
    if method != "POST" {
        return Err((405, format!("XML-RPC needs POST, not {method}")));
    }
    let http10 = line.minor_version == 0;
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
    let (line, head) = Head::parse_request(&rest[..end])?;
    check_request(&line, &head, max_body)?;
    Ok(skip + end)
}

pub(super) fn serve_connection(stream: TcpStream, handler: &Handler, shared: &Shared) {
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
        let req = match Head::parse_request(&head).and_then(|(l, h)| check_request(&l, &h, limits.max_request_bytes)) {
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
pub(super) fn handle_body(body: &[u8], handler: &Handler) -> String {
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

pub(super) fn dispatch(handler: &Handler, method: &str, params: Vec<Value>) -> Result<Value, (i32, String)> {
    match catch_unwind(AssertUnwindSafe(|| handler(method, params))) {
        Ok(r) => r,
        Err(_) => Err((FAULT_INTERNAL_ERROR, format!("internal error: the handler of {method} panicked"))),
    }
}

/// `system.multicall([{methodName, params}, …])`: `[result]` per call, or a fault struct.
pub(super) fn multicall(params: Vec<Value>, handler: &Handler) -> Result<Value, (i32, String)> {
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
