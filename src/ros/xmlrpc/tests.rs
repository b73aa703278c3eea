//! The XML-RPC module's tests: values, parsing, HTTP framing, the client and the server.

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
    assert_eq!((u.host.as_str(), u.port, u.path.as_str(), u.authority()), ("::1", 8080, "/RPC2", "[::1]:8080".into()));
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
    let r = raw_exchange(p, format!("POST / HTTP/1.1\r\nContent-Length: {}\r\n\r\n", MAX_REQUEST_BYTES + 1).as_bytes());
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
    let r =
        raw_exchange(srv.port(), format!("POST / HTTP/1.0\r\nContent-Length: {}\r\n\r\n{body}", body.len()).as_bytes());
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
