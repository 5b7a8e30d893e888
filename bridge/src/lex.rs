//! A cursor over one datagram's S-expression bytes.
//!
//! rcssserver's messages are S-expressions of atoms, numbers and double-quoted strings,
//! without escapes. This cursor reads them in place, with no allocation, so typed
//! decoders stay fast (a full-field `see` in well under 2 µs). Every method returns a
//! [`DecodeError`] with the byte offset instead of panicking.

use crate::error::{DecodeError, ErrorKind};
use crate::num;

/// Errors are boxed inside the decoders so that every `Result` of the small hot
/// functions fits in registers; the public API unboxes them.
pub(crate) type Result<T> = std::result::Result<T, Box<DecodeError>>;

#[derive(Clone)]
pub(crate) struct Lexer<'a> {
    pub(crate) src: &'a [u8],
    pub(crate) pos: usize,
}

const WS: u8 = 1;
const DELIM: u8 = 2;

/// Byte classes, so that scanning costs one table load per byte.
static CLASS: [u8; 256] = {
    let mut t = [0u8; 256];
    t[b' ' as usize] = WS | DELIM;
    t[b'\t' as usize] = WS | DELIM;
    t[b'\n' as usize] = WS | DELIM;
    t[b'\r' as usize] = WS | DELIM;
    t[b'(' as usize] = DELIM;
    t[b')' as usize] = DELIM;
    t[b'"' as usize] = DELIM;
    t[0] = DELIM;
    t
};

#[inline(always)]
fn is_ws(b: u8) -> bool {
    CLASS[b as usize] & WS != 0
}

#[inline(always)]
fn is_delim(b: u8) -> bool {
    CLASS[b as usize] & DELIM != 0
}

impl<'a> Lexer<'a> {
    pub(crate) fn new(src: &'a [u8]) -> Self {
        Lexer { src, pos: 0 }
    }

    #[cold]
    pub(crate) fn err(&self, kind: ErrorKind) -> Box<DecodeError> {
        Box::new(DecodeError::at(self.src, self.pos, kind))
    }

    #[cold]
    pub(crate) fn err_at(&self, pos: usize, kind: ErrorKind) -> Box<DecodeError> {
        Box::new(DecodeError::at(self.src, pos, kind))
    }

    #[inline(always)]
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
    #[inline(always)]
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

    #[inline(always)]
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

    #[inline(always)]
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

    #[inline(always)]
    pub(crate) fn try_open(&mut self) -> bool {
        if self.peek() == Some(b'(') {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    #[inline(always)]
    pub(crate) fn try_close(&mut self) -> bool {
        if self.peek() == Some(b')') {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    /// An atom: a run of bytes up to a blank, a parenthesis or a quote.
    #[inline(always)]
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
    #[inline(always)]
    pub(crate) fn try_atom(&mut self) -> Option<&'a [u8]> {
        match self.peek() {
            Some(b) if !is_delim(b) => self.atom().ok(),
            _ => None,
        }
    }

    /// Consume `lit` if the bytes after the blanks start with it (a literal the
    /// server always writes the same way, like `(stamina `). Cheaper than tokenizing.
    #[inline(always)]
    pub(crate) fn eat(&mut self, lit: &[u8]) -> bool {
        self.skip_ws();
        let Some(rest) = self.src.get(self.pos..self.pos + lit.len()) else {
            return false;
        };
        // A byte loop: the literals are short, so this beats a call to memcmp.
        let mut i = 0;
        while i < lit.len() {
            if rest[i] != lit[i] {
                return false;
            }
            i += 1;
        }
        self.pos += lit.len();
        true
    }

    /// An atom that must equal `word`.
    pub(crate) fn keyword(&mut self, word: &'static str) -> Result<()> {
        self.skip_ws();
        let w = word.as_bytes();
        if self.src.len() >= self.pos + w.len()
            && &self.src[self.pos..self.pos + w.len()] == w
            && self
                .src
                .get(self.pos + w.len())
                .is_none_or(|&b| is_delim(b))
        {
            self.pos += w.len();
            return Ok(());
        }
        let start = self.pos;
        let a = self.atom()?;
        if a == word.as_bytes() {
            Ok(())
        } else {
            Err(self.err_at(start, ErrorKind::Expected(word)))
        }
    }

    /// A number. The common short decimals (`-12.3`) are read in one pass straight
    /// off the bytes; anything else (exponents, long mantissas) goes through
    /// [`num::parse_f64`].
    #[inline(always)]
    pub(crate) fn f64(&mut self, what: &'static str) -> Result<f64> {
        self.skip_ws();
        let start = self.pos;
        let src = self.src;
        let mut i = start;
        let neg = src.get(i) == Some(&b'-');
        if neg {
            i += 1;
        }
        let mut m: u64 = 0;
        let mut digits = 0usize;
        let mut frac = 0usize;
        let mut seen_point = false;
        while let Some(&b) = src.get(i) {
            match b {
                b'0'..=b'9' => {
                    m = m.wrapping_mul(10).wrapping_add(u64::from(b - b'0'));
                    digits += 1;
                    frac += usize::from(seen_point);
                }
                b'.' if !seen_point => seen_point = true,
                _ => break,
            }
            i += 1;
        }
        let ends_cleanly = src.get(i).is_none_or(|&b| is_delim(b));
        if ends_cleanly && digits > 0 && digits <= 15 {
            self.pos = i;
            let v = m as f64 / num::POW10[frac];
            return Ok(if neg { -v } else { v });
        }
        let a = self.atom()?;
        num::parse_f64(a).ok_or_else(|| self.err_at(start, ErrorKind::BadValue(what)))
    }

    #[inline(always)]
    pub(crate) fn int(&mut self, what: &'static str) -> Result<i64> {
        self.skip_ws();
        let start = self.pos;
        // Fast path: plain digits followed by a delimiter.
        let mut i = start;
        let mut v: i64 = 0;
        while let Some(&b) = self.src.get(i) {
            if !b.is_ascii_digit() || i - start >= 18 {
                break;
            }
            v = v * 10 + i64::from(b - b'0');
            i += 1;
        }
        if i > start && self.src.get(i).is_none_or(|&b| is_delim(b)) {
            self.pos = i;
            return Ok(v);
        }
        let a = self.atom()?;
        num::parse_i64(a).ok_or_else(|| self.err_at(start, ErrorKind::BadValue(what)))
    }

    /// An integer that must fit the target type.
    #[inline(always)]
    pub(crate) fn int_as<T: TryFrom<i64>>(&mut self, what: &'static str) -> Result<T> {
        // Fast path: a short run of plain digits right after one blank.
        let src = self.src;
        let mut i = self.pos;
        if src.get(i) == Some(&b' ') {
            i += 1;
        }
        let start_digits = i;
        let mut v: i64 = 0;
        while i < src.len() && src[i].is_ascii_digit() && i - start_digits < 9 {
            v = v * 10 + i64::from(src[i] - b'0');
            i += 1;
        }
        if i > start_digits
            && src.get(i).is_none_or(|&b| is_delim(b))
            && let Ok(t) = T::try_from(v)
        {
            self.pos = i;
            return Ok(t);
        }
        self.int_as_slow(what)
    }

    #[inline(never)]
    fn int_as_slow<T: TryFrom<i64>>(&mut self, what: &'static str) -> Result<T> {
        let start = self.pos;
        let v = self.int(what)?;
        T::try_from(v).map_err(|_| self.err_at(start, ErrorKind::OutOfRange(what)))
    }

    /// Is the next token a number? (Without consuming.)
    #[inline(always)]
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
