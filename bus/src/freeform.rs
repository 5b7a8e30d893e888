//! Formation switches as rcssserver freeform text: the rule-compliant way for the coach
//! to tell its team (`(say (freeform "TEXT"))`, heard by players as
//! `(hear T online_coach_left (freeform "TEXT"))`).
//!
//! `lr/f/<formation>/<effective cycle>/<agreement version>`, e.g.
//! `lr/f/2-4-4/3001/default-v1`. The formation and the version are escaped: every byte
//! outside `[A-Za-z0-9._+-]` is written `*XX` (two upper-case hex digits), so the text
//! holds only characters rcssserver 19's clang parser takes in a freeform string
//! ([`bridge::rules::freeform_text_parses`]: it refuses `% : @ =` and others, which the
//! first format, `lr:f=...@...:v=...` with `%XX`, used, so rcssserver answered every
//! switch with `could_not_parse_say`). It must fit in rcssserver's `say_coach_msg_size`
//! (128). Decoding is total: anything that is not a switch (another team's coach, a
//! human's message) is an error, never a panic.

use config::FormationSwitch;

/// The prefix of every lockerroom freeform message.
pub const PREFIX: &str = "lr/";

/// rcssserver's `say_coach_msg_size` default: the longest freeform text accepted.
pub const SAY_COACH_MSG_SIZE: usize = 128;

/// Why a freeform text could not be encoded or decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FreeformError {
    /// The text does not start with [`PREFIX`].
    #[error("not a lockerroom message (no `lr/` prefix)")]
    NotOurs,
    /// The text is not `lr/f/FORMATION/CYCLE/VERSION`.
    #[error("malformed switch {0:?}: expected lr/f/FORMATION/CYCLE/VERSION")]
    Malformed(String),
    /// A `*XX` escape that is not two hex digits, or decodes to invalid UTF-8.
    #[error("bad escape in {0:?}")]
    Escape(String),
    /// An empty formation or version.
    #[error("empty {0}")]
    Empty(&'static str),
    /// The encoded text is longer than the server accepts.
    #[error("encoded switch has {len} characters, more than say_coach_msg_size ({max})")]
    TooLong {
        /// The encoded length.
        len: usize,
        /// The limit.
        max: usize,
    },
}

/// The escape character: one rcssserver takes, and not in a plain name.
const ESCAPE: char = '*';

fn plain(b: u8) -> bool {
    b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'+' | b'-')
}

fn escape(s: &str, out: &mut String) {
    const HEX: &[u8; 16] = b"0123456789ABCDEF";
    for &b in s.as_bytes() {
        if plain(b) {
            out.push(char::from(b));
        } else {
            out.push(ESCAPE);
            out.push(char::from(HEX[usize::from(b >> 4)]));
            out.push(char::from(HEX[usize::from(b & 15)]));
        }
    }
}

fn unescape(s: &str) -> Result<String, FreeformError> {
    let bad = || FreeformError::Escape(s.to_owned());
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'*' => {
                let hex = bytes.get(i + 1..i + 3).ok_or_else(bad)?;
                let text = std::str::from_utf8(hex).map_err(|_| bad())?;
                if !text.bytes().all(|b| b.is_ascii_hexdigit()) {
                    return Err(bad());
                }
                out.push(u8::from_str_radix(text, 16).map_err(|_| bad())?);
                i += 3;
            }
            b if plain(b) => {
                out.push(b);
                i += 1;
            }
            _ => return Err(bad()),
        }
    }
    String::from_utf8(out).map_err(|_| bad())
}

/// Encodes a switch as freeform text; fails if it would exceed `max_len` characters
/// (`say_coach_msg_size`, [`SAY_COACH_MSG_SIZE`] by default) or a field is empty.
pub fn encode_switch_within(sw: &FormationSwitch, max_len: usize) -> Result<String, FreeformError> {
    if sw.formation.is_empty() {
        return Err(FreeformError::Empty("formation"));
    }
    if sw.agreement_version.is_empty() {
        return Err(FreeformError::Empty("agreement version"));
    }
    let mut s = String::with_capacity(32);
    s.push_str(PREFIX);
    s.push_str("f/");
    escape(&sw.formation, &mut s);
    s.push('/');
    s.push_str(&sw.effective_cycle.to_string());
    s.push('/');
    escape(&sw.agreement_version, &mut s);
    if s.len() > max_len {
        return Err(FreeformError::TooLong {
            len: s.len(),
            max: max_len,
        });
    }
    Ok(s)
}

/// Encodes a switch within rcssserver's default `say_coach_msg_size` (128).
pub fn encode_switch(sw: &FormationSwitch) -> Result<String, FreeformError> {
    encode_switch_within(sw, SAY_COACH_MSG_SIZE)
}

/// Decodes a freeform text written by [`encode_switch`]. Total: any input gives a value
/// or an error.
pub fn decode_switch(text: &str) -> Result<FormationSwitch, FreeformError> {
    let rest = text.strip_prefix(PREFIX).ok_or(FreeformError::NotOurs)?;
    let malformed = || FreeformError::Malformed(text.to_owned());
    let rest = rest.strip_prefix("f/").ok_or_else(malformed)?;
    let (formation, rest) = rest.split_once('/').ok_or_else(malformed)?;
    let (cycle, version) = rest.split_once('/').ok_or_else(malformed)?;
    // Canonical decimal only: no sign, no leading zeros, so one switch has one text.
    if cycle.is_empty()
        || !cycle.bytes().all(|b| b.is_ascii_digit())
        || (cycle.len() > 1 && cycle.starts_with('0'))
    {
        return Err(malformed());
    }
    let effective_cycle: u32 = cycle.parse().map_err(|_| malformed())?;
    let formation = unescape(formation)?;
    let agreement_version = unescape(version)?;
    if formation.is_empty() {
        return Err(FreeformError::Empty("formation"));
    }
    if agreement_version.is_empty() {
        return Err(FreeformError::Empty("agreement version"));
    }
    Ok(FormationSwitch {
        formation,
        effective_cycle,
        agreement_version,
    })
}
