//! Decode errors: where in the datagram, what was expected, and the bytes around it.

use std::fmt;

/// What went wrong while decoding a datagram.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ErrorKind {
    #[error("unexpected end of message")]
    UnexpectedEnd,
    #[error("expected {0}")]
    Expected(&'static str),
    #[error("unknown message `{0}`")]
    UnknownMessage(String),
    #[error("unknown command `{0}`")]
    UnknownCommand(String),
    #[error("bad value for {0}")]
    BadValue(&'static str),
    #[error("number out of range for {0}")]
    OutOfRange(&'static str),
    #[error("trailing bytes after the message")]
    Trailing,
    #[error("empty message")]
    Empty,
    /// A trainer `change_mode` to a mode rcssserver doesn't know (it answers
    /// `(error illegal_mode)`).
    #[error("unknown play mode `{0}`")]
    IllegalMode(String),
    /// A trainer `move` of something that is neither `(ball)` nor `(player T N)`
    /// (`(error illegal_object_form)`).
    #[error("bad object in move")]
    IllegalObject,
    /// An online coach `say` that is neither freeform nor CLang
    /// (`(error could_not_parse_say)`).
    #[error("coach message is neither freeform nor CLang")]
    CouldNotParseSay,
    #[error("bad compressed datagram: {0}")]
    Compression(String),
}

/// A typed decode error with the byte offset and a snippet of the offending bytes.
///
/// Decoders never panic: every malformed, truncated or unknown message ends up here.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct DecodeError {
    pub kind: ErrorKind,
    /// Byte offset into the datagram where the problem was found.
    pub offset: usize,
    /// Up to 32 bytes of the datagram starting near `offset`, latin-1 decoded.
    pub snippet: String,
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at byte {}: `{}`",
            self.kind, self.offset, self.snippet
        )
    }
}

impl From<Box<DecodeError>> for DecodeError {
    fn from(b: Box<DecodeError>) -> Self {
        *b
    }
}

impl DecodeError {
    pub(crate) fn at(src: &[u8], offset: usize, kind: ErrorKind) -> Self {
        let start = offset.min(src.len()).saturating_sub(8);
        let end = (start + 32).min(src.len());
        DecodeError {
            kind,
            offset,
            snippet: latin1(&src[start..end]),
        }
    }
}

/// Latin-1 bytes to a `String` (every byte is one char), as rcssserver's text is bytes.
pub fn latin1(bytes: &[u8]) -> String {
    if bytes.is_ascii() {
        // SAFETY-free fast path: ASCII is valid UTF-8.
        String::from_utf8_lossy(bytes).into_owned()
    } else {
        bytes.iter().map(|&b| b as char).collect()
    }
}

/// Latin-1 bytes to a [`compact_str::CompactString`]: names of up to 24 bytes stay
/// inline, so decoding a see's team names allocates nothing.
pub fn latin1_compact(bytes: &[u8]) -> compact_str::CompactString {
    match std::str::from_utf8(bytes) {
        Ok(s) if bytes.is_ascii() => compact_str::CompactString::from(s),
        _ => bytes.iter().map(|&b| b as char).collect(),
    }
}

/// A `String` back to latin-1 bytes. Characters above U+00FF become `?`, since the wire
/// cannot carry them.
pub fn to_latin1(s: &str, out: &mut Vec<u8>) {
    if s.is_ascii() {
        out.extend_from_slice(s.as_bytes());
    } else {
        out.extend(
            s.chars()
                .map(|c| if (c as u32) < 256 { c as u8 } else { b'?' }),
        );
    }
}

/// A non-fatal finding: the message decoded, but something was ignored.
///
/// Forward compatibility: an unknown trailing field from a newer server is kept here,
/// with its text, instead of failing the whole message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    pub offset: usize,
    pub text: String,
}
