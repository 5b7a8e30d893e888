//! The fixture transcript format: `<dir> <port> <cycle> <payload>` lines.
//!
//! `>` lines were sent by the client, `<` lines received from the server; `#` lines are
//! the recorder's comments. Payloads are latin-1 with the trailing NUL removed; a
//! newline inside a payload is written as the two characters `\n`.

/// Who sent a transcript line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// `>`: the client sent it.
    ToServer,
    /// `<`: the server sent it.
    FromServer,
}

/// Which kind of client a well-known port belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ClientKind {
    Player,
    Trainer,
    OnlineCoach,
}

impl ClientKind {
    /// rcssserver's default ports: 6000 player, 6001 trainer, 6002 online coach.
    pub fn from_port(port: u16) -> Option<ClientKind> {
        match port {
            6000 => Some(ClientKind::Player),
            6001 => Some(ClientKind::Trainer),
            6002 => Some(ClientKind::OnlineCoach),
            _ => None,
        }
    }
}

/// One datagram of a transcript.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TranscriptLine {
    /// 1-based line number in the file.
    pub line: usize,
    pub direction: Direction,
    pub port: u16,
    pub cycle: u32,
    /// The datagram's bytes, `\n` escapes undone, without the trailing NUL.
    pub payload: Vec<u8>,
}

/// A line that does not follow the format.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {why}")]
pub struct TranscriptError {
    pub line: usize,
    pub why: String,
}

/// Parse a whole transcript. Comment and blank lines are skipped.
pub fn parse(text: &[u8]) -> Result<Vec<TranscriptLine>, TranscriptError> {
    let mut out = Vec::new();
    for (i, raw) in text.split(|&b| b == b'\n').enumerate() {
        let line = i + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        if raw.is_empty() || raw[0] == b'#' {
            continue;
        }
        let direction = match raw[0] {
            b'>' => Direction::ToServer,
            b'<' => Direction::FromServer,
            _ => {
                return Err(TranscriptError {
                    line,
                    why: "expected `<`, `>` or `#`".into(),
                });
            }
        };
        let mut parts = raw[1..].splitn(4, |&b| b == b' ');
        let _ = parts.next(); // empty, after the direction
        let port = parts
            .next()
            .and_then(|p| std::str::from_utf8(p).ok()?.parse::<u16>().ok())
            .ok_or_else(|| TranscriptError {
                line,
                why: "bad port".into(),
            })?;
        let cycle = parts
            .next()
            .and_then(|p| std::str::from_utf8(p).ok()?.parse::<u32>().ok())
            .ok_or_else(|| TranscriptError {
                line,
                why: "bad cycle".into(),
            })?;
        let payload = parts.next().unwrap_or(&[]);
        out.push(TranscriptLine {
            line,
            direction,
            port,
            cycle,
            payload: unescape(payload),
        });
    }
    Ok(out)
}

fn unescape(p: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(p.len());
    let mut i = 0;
    while i < p.len() {
        if p[i] == b'\\' && p.get(i + 1) == Some(&b'n') {
            out.push(b'\n');
            i += 2;
        } else {
            out.push(p[i]);
            i += 1;
        }
    }
    out
}
