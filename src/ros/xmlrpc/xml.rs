//! XML tokens for the XML-RPC grammar, read with `quick-xml`: start tags (local name, whether
//! self-closing), end tags and character data (entities decoded, line ends normalised, CDATA
//! kept raw). Comments, processing instructions and the XML declaration are skipped; a
//! `<!DOCTYPE>` is refused (no entity expansion, no external references).

use super::{perr, ParseError};
use quick_xml::events::Event;
use quick_xml::Reader;
use std::borrow::Cow;

/// One token, with the byte offset it starts at in the document.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Tok<'a> {
    /// Start tag: local name (namespace prefix removed), self-closing.
    Start(Cow<'a, str>, bool),
    /// End tag: local name.
    End(Cow<'a, str>),
    /// Character data.
    Text(Cow<'a, str>),
}

impl Tok<'_> {
    /// How the token reads in a message.
    pub(super) fn describe(&self) -> String {
        match self {
            Tok::Start(n, _) => format!("<{n}>"),
            Tok::End(n) => format!("</{n}>"),
            Tok::Text(s) => {
                let snippet: String = s.trim().chars().take(40).collect();
                format!("text {snippet:?}")
            }
        }
    }
}

fn local_name(name: &str) -> &str {
    match name.rfind(':') {
        Some(i) => &name[i + 1..],
        None => name,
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

/// The tokens of a document, one at a time, with one token of look-ahead.
pub(super) struct Lexer<'a> {
    reader: Reader<&'a [u8]>,
    /// Bytes before the reader's input (a byte-order mark).
    base: usize,
    peeked: Option<(usize, Option<Tok<'a>>)>,
}

impl<'a> Lexer<'a> {
    pub(super) fn new(s: &'a str) -> Self {
        let base = if s.starts_with('\u{feff}') { '\u{feff}'.len_utf8() } else { 0 };
        let mut reader = Reader::from_str(&s[base..]);
        let c = reader.config_mut();
        (c.trim_text_start, c.trim_text_end) = (false, false);
        // The grammar checks the structure itself, with messages in its own terms.
        (c.check_end_names, c.allow_unmatched_ends, c.expand_empty_elements) = (false, true, false);
        Lexer { reader, base, peeked: None }
    }

    fn position(&self) -> usize {
        self.base + usize::try_from(self.reader.buffer_position()).unwrap_or(usize::MAX)
    }

    /// Offset of the next token.
    pub(super) fn offset(&self) -> usize {
        match &self.peeked {
            Some((o, _)) => *o,
            None => self.position(),
        }
    }

    pub(super) fn peek(&mut self) -> Result<Option<&Tok<'a>>, ParseError> {
        if self.peeked.is_none() {
            let start = self.position();
            let t = self.lex()?;
            self.peeked = Some((start, t));
        }
        Ok(self.peeked.as_ref().and_then(|(_, t)| t.as_ref()))
    }

    pub(super) fn next(&mut self) -> Result<Option<Tok<'a>>, ParseError> {
        if let Some((_, t)) = self.peeked.take() {
            return Ok(t);
        }
        self.lex()
    }

    fn name(raw: &[u8], start: usize) -> Result<Cow<'a, str>, ParseError> {
        let name = std::str::from_utf8(raw).or_else(|_| perr(start, "a tag name that is not UTF-8"))?;
        if !is_name(name) {
            return perr(start, format!("bad tag name {name:?}"));
        }
        Ok(Cow::Owned(local_name(name).to_string()))
    }

    fn lex(&mut self) -> Result<Option<Tok<'a>>, ParseError> {
        loop {
            let start = self.position();
            let event = match self.reader.read_event() {
                Ok(e) => e,
                Err(e) => {
                    let at = self.base + usize::try_from(self.reader.error_position()).unwrap_or(usize::MAX);
                    return perr(at, e.to_string());
                }
            };
            let text_err = |e: quick_xml::encoding::EncodingError| ParseError { offset: start, what: e.to_string() };
            return Ok(Some(match event {
                Event::Eof => return Ok(None),
                Event::Comment(_) | Event::PI(_) | Event::Decl(_) => continue,
                Event::DocType(_) => return perr(start, "DOCTYPE and other declarations are not allowed in XML-RPC"),
                Event::Start(e) => Tok::Start(Self::name(e.name().into_inner(), start)?, false),
                Event::Empty(e) => Tok::Start(Self::name(e.name().into_inner(), start)?, true),
                Event::End(e) => Tok::End(Self::name(e.name().into_inner(), start)?),
                Event::Text(t) => Tok::Text(Cow::Owned(t.xml10_content().map_err(text_err)?.into_owned())),
                Event::CData(t) => Tok::Text(Cow::Owned(t.decode().map_err(text_err)?.into_owned())),
                Event::GeneralRef(r) => {
                    let c = match r.resolve_char_ref() {
                        Ok(Some(c)) => c,
                        Ok(None) => match &*r.decode().map_err(text_err)? {
                            "lt" => '<',
                            "gt" => '>',
                            "amp" => '&',
                            "quot" => '"',
                            "apos" => '\'',
                            other => return perr(start, format!("unknown entity &{other};")),
                        },
                        Err(e) => return perr(start, format!("bad character reference: {e}")),
                    };
                    Tok::Text(Cow::Owned(c.to_string()))
                }
            }));
        }
    }
}
