//! Why a document could not be read, and why a call failed.

use super::*;

/// Why an XML-RPC document could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("XML-RPC parse error at byte {offset}: {what}")]
pub struct ParseError {
    /// Byte offset in the document where the problem was found.
    pub offset: usize,
    /// What is wrong.
    pub what: String,
}

pub(super) fn perr<T>(offset: usize, what: impl Into<String>) -> Result<T, ParseError> {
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
