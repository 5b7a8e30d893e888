//! A cursor over one datagram's S-expression bytes.
//!
//! rcssserver's messages are S-expressions of atoms, numbers and double-quoted strings,
//! without escapes. This cursor reads them in place, with no allocation, so typed
//! decoders stay fast (a full-field `see` in well under 2 µs). Every method returns a
//! [`DecodeError`] with the byte offset instead of panicking.

use crate::error::{DecodeError, ErrorKind};
use crate::num;

pub(crate) type Result<T> = std::result::Result<T, DecodeError>;

#[derive(Clone)]
pub(crate) struct Lexer<'a> {
    pub(crate) src: &'a [u8],
    pub(crate) pos: usize,
}

#[inline]
fn is_ws(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r')
}

#[inline]
fn is_delim(b: u8) -> bool {
    is_ws(b) || b == b'(' || b == b')' || b == b'"' || b == 0
}

impl<'a> Lexer<'a> {
    pub(crate) fn new(src: &'a [u8]) -> Self {
        Lexer { src, pos: 0 }
    }

    pub(crate) fn err(&self, kind: ErrorKind) -> DecodeError {
        DecodeError::at(self.src, self.pos, kind)
    }

    pub(crate) fn err_at(&self, pos: usize, kind: ErrorKind) -> DecodeError {
        DecodeError::at(self.src, pos, kind)
    }

    #[inline]
    pub(crate) fn skip_ws(&mut self) {
        while let Some(&b) = self.src.get(self.pos) {
            if is_ws(b) {
                self.pos += 1;
            } else {
                break;
            }
        }
    }

    /// The next non-blank byte, without consuming it.
    #[inline]
    pub(crate) fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.src.get(self.pos).copied()
    }

    /// True when only blanks (and NULs) are left.
    pub(crate) fn at_end(&mut self) -> bool {
        self.skip_ws();
        self.src[self.pos.min(self.src.len())..]
            .iter()
            .all(|&b| b == 0 || is_ws(b))
    }

    #[inline]
    pub(crate) fn open(&mut self) -> Result<()> {
        match self.peek() {
            Some(b'(') => {
                self.pos += 1;
                Ok(())
            }
            None => Err(self.err(ErrorKind::UnexpectedEnd)),
            _ => Err(self.err(ErrorKind::Expected("`(`"))),
        }
    }

    #[inline]
    pub(crate) fn close(&mut self) -> Result<()> {
        match self.peek() {
            Some(b')') => {
                self.pos += 1;
                Ok(())
            }
            None => Err(self.err(ErrorKind::UnexpectedEnd)),
            _ => Err(self.err(ErrorKind::Expected("`)`"))),
        }
    }

    #[inline]
    pub(crate) fn try_open(&mut self) -> bool {
        if self.peek() == Some(b'(') {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    #[inline]
    pub(crate) fn try_close(&mut self) -> bool {
        if self.peek() == Some(b')') {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    /// An atom: a run of bytes up to a blank, a parenthesis or a quote.
    #[inline]
    pub(crate) fn atom(&mut self) -> Result<&'a [u8]> {
        self.skip_ws();
        let start = self.pos;
        while let Some(&b) = self.src.get(self.pos) {
            if is_delim(b) {
                break;
            }
            self.pos += 1;
        }
        if self.pos == start {
            return Err(if start >= self.src.len() {
                self.err(ErrorKind::UnexpectedEnd)
            } else {
                self.err(ErrorKind::Expected("a word or number"))
            });
        }
        Ok(&self.src[start..self.pos])
    }

    /// An atom, or `None` if the next byte can't start one (without consuming).
    #[inline]
    pub(crate) fn try_atom(&mut self) -> Option<&'a [u8]> {
        match self.peek() {
            Some(b) if !is_delim(b) => self.atom().ok(),
            _ => None,
        }
    }

    /// An atom that must equal `word`.
    pub(crate) fn keyword(&mut self, word: &'static str) -> Result<()> {
        let start = self.pos;
        let a = self.atom()?;
        if a == word.as_bytes() {
            Ok(())
        } else {
            Err(self.err_at(start, ErrorKind::Expected(word)))
        }
    }

    #[inline]
    pub(crate) fn f64(&mut self, what: &'static str) -> Result<f64> {
        self.skip_ws();
        let start = self.pos;
        let a = self.atom()?;
        num::parse_f64(a).ok_or_else(|| self.err_at(start, ErrorKind::BadValue(what)))
    }

    #[inline]
    pub(crate) fn int(&mut self, what: &'static str) -> Result<i64> {
        self.skip_ws();
        let start = self.pos;
        let a = self.atom()?;
        num::parse_i64(a).ok_or_else(|| self.err_at(start, ErrorKind::BadValue(what)))
    }

    /// An integer that must fit the target type.
    pub(crate) fn int_as<T: TryFrom<i64>>(&mut self, what: &'static str) -> Result<T> {
        let start = self.pos;
        let v = self.int(what)?;
        T::try_from(v).map_err(|_| self.err_at(start, ErrorKind::OutOfRange(what)))
    }

    /// Is the next token a number? (Without consuming.)
    #[inline]
    pub(crate) fn peek_number(&mut self) -> bool {
        matches!(self.peek(), Some(b'0'..=b'9' | b'-' | b'+' | b'.'))
    }

    /// A double-quoted string's contents (rcssserver has no escapes).
    pub(crate) fn quoted(&mut self) -> Result<&'a [u8]> {
        match self.peek() {
            Some(b'"') => {}
            None => return Err(self.err(ErrorKind::UnexpectedEnd)),
            _ => return Err(self.err(ErrorKind::Expected("a quoted string"))),
        }
        let start = self.pos + 1;
        match self.src[start..].iter().position(|&b| b == b'"') {
            Some(len) => {
                self.pos = start + len + 1;
                Ok(&self.src[start..start + len])
            }
            None => Err(self.err(ErrorKind::UnexpectedEnd)),
        }
    }

    /// Skip one balanced expression (atom, string or parenthesised list) and return its
    /// raw bytes. Used for content we keep verbatim, like CLang messages.
    pub(crate) fn raw_sexp(&mut self) -> Result<&'a [u8]> {
        self.skip_ws();
        let start = self.pos;
        match self.src.get(self.pos) {
            None => return Err(self.err(ErrorKind::UnexpectedEnd)),
            Some(b'"') => {
                self.quoted()?;
            }
            Some(b'(') => {
                let mut depth = 0usize;
                let mut in_str = false;
                while let Some(&b) = self.src.get(self.pos) {
                    self.pos += 1;
                    if in_str {
                        if b == b'"' {
                            in_str = false;
                        }
                        continue;
                    }
                    match b {
                        b'"' => in_str = true,
                        b'(' => depth += 1,
                        b')' => {
                            depth -= 1;
                            if depth == 0 {
                                return Ok(&self.src[start..self.pos]);
                            }
                        }
                        _ => {}
                    }
                }
                return Err(self.err(ErrorKind::UnexpectedEnd));
            }
            Some(b')') => return Err(self.err(ErrorKind::Expected("an expression"))),
            Some(_) => {
                self.atom()?;
            }
        }
        Ok(&self.src[start..self.pos])
    }

    /// The bytes from the cursor up to (not including) the `)` that closes the list the
    /// cursor is in, respecting nesting and strings. The cursor is left on that `)`.
    pub(crate) fn rest_of_list(&mut self) -> Result<&'a [u8]> {
        self.skip_ws();
        let start = self.pos;
        let mut depth = 0usize;
        let mut in_str = false;
        while let Some(&b) = self.src.get(self.pos) {
            if in_str {
                if b == b'"' {
                    in_str = false;
                }
                self.pos += 1;
                continue;
            }
            match b {
                b'"' => in_str = true,
                b'(' => depth += 1,
                b')' => {
                    if depth == 0 {
                        let mut end = self.pos;
                        while end > start && is_ws(self.src[end - 1]) {
                            end -= 1;
                        }
                        return Ok(&self.src[start..end]);
                    }
                    depth -= 1;
                }
                _ => {}
            }
            self.pos += 1;
        }
        Err(self.err(ErrorKind::UnexpectedEnd))
    }

    /// Skip unknown trailing items up to the closing `)` of the current list and report
    /// them (forward compatibility).
    pub(crate) fn skip_unknown_tail(
        &mut self,
        warnings: &mut Vec<crate::error::Warning>,
    ) -> Result<()> {
        let start = self.pos;
        let rest = self.rest_of_list()?;
        if !rest.is_empty() {
            warnings.push(crate::error::Warning {
                offset: start,
                text: crate::error::latin1(rest),
            });
        }
        Ok(())
    }
}
