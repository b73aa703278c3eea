//! The XML-RPC grammar over the XML tokens (see the module doc for its rules).

use super::*;

pub(super) struct Parser<'a> {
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
            Some(t) => perr(off, format!("expected <{name}>, found {}", t.describe())),
            None => perr(off, format!("expected <{name}>, found the end of the document")),
        }
    }

    fn expect_end(&mut self, name: &str) -> Result<(), ParseError> {
        self.skip_ws()?;
        let off = self.lex.offset();
        match self.lex.next()? {
            Some(Tok::End(n)) if n == name => Ok(()),
            Some(t) => perr(off, format!("expected </{name}>, found {}", t.describe())),
            None => perr(off, format!("expected </{name}>, found the end of the document")),
        }
    }

    /// Peeks the next markup after whitespace: `Some((name, is_start))`.
    fn peek_tag(&mut self) -> Result<Option<(String, bool)>, ParseError> {
        self.skip_ws()?;
        Ok(match self.lex.peek()? {
            Some(Tok::Start(n, _)) => Some((n.to_string(), true)),
            Some(Tok::End(n)) => Some((n.to_string(), false)),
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
                Some(t) => return perr(off, format!("expected text or </{name}>, found {}", t.describe())),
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
                Some(Tok::End(n)) if n == "value" => return Ok(Value::Str(text)),
                Some(Tok::Start(tag, sc)) => {
                    if !text.trim().is_empty() {
                        return perr(off, format!("text and <{tag}> mixed in one <value>"));
                    }
                    let v = self.typed(&tag, sc, off, depth)?;
                    self.expect_end("value")?;
                    return Ok(v);
                }
                Some(t) => return perr(off, format!("expected a value, found {}", t.describe())),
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
                if let Some(("data", true)) = self.peek_tag()?.as_ref().map(|(n, s)| (n.as_str(), *s)) {
                    in_data = !self.expect_start("data")?;
                }
                loop {
                    let off = self.lex.offset();
                    match self.peek_tag()?.as_ref().map(|(n, s)| (n.as_str(), *s)) {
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
                    match self.peek_tag()?.as_ref().map(|(n, s)| (n.as_str(), *s)) {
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
            Some(t) => t.describe(),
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
            match self.peek_tag()?.as_ref().map(|(n, s)| (n.as_str(), *s)) {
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
            Some(t) => perr(off, format!("{} after the root element", t.describe())),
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
    let params = match p.peek_tag()?.as_ref().map(|(n, s)| (n.as_str(), *s)) {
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
    match p.peek_tag()?.as_ref().map(|(n, s)| (n.as_str(), *s)) {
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
