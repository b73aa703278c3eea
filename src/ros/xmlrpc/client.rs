//! The XML-RPC client: one call per connection, the whole exchange bounded by a timeout.

use super::*;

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
        let (StatusLine { status, reason }, head) = Head::parse_response(&head).map_err(bad)?;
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
