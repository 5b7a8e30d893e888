//! Checking transcripts against the codec: the logic of `lockerroom decode` and of the
//! fixture tests, in one place.
//!
//! A line passes when it decodes to a typed message with no fallback (`OkReply::Other`)
//! and no forward-compatibility warning, and re-encoding it decodes to the same value.
//! A client line the codec rejects passes only if the real server rejected it too: it
//! answered with an `(error ...)` on that connection before its next `(think)` (in
//! synch mode replies can arrive after the client's `(done)`).

use crate::transcript::{ClientKind, Direction, TranscriptLine};
use crate::{AnyMessage, ServerMessage};

/// The outcome for one transcript line.
#[derive(Debug, Clone, PartialEq)]
pub enum LineOutcome {
    /// Decoded, typed, and round-tripped.
    Ok,
    /// A malformed client command that rcssserver also refused.
    RejectedAsServerDid,
    /// A failure, with the reason.
    Failed(String),
}

/// The tally over a set of lines.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Tally {
    pub decoded: usize,
    pub failed: usize,
    pub rejected_as_server_did: usize,
}

fn server_errored_later(lines: &[TranscriptLine], idx: usize) -> bool {
    let port = lines[idx].port;
    for l in &lines[idx + 1..] {
        if l.port != port || l.direction != Direction::FromServer {
            continue;
        }
        if l.payload.starts_with(b"(think)") {
            return false;
        }
        if l.payload.starts_with(b"(error ") {
            return true;
        }
    }
    false
}

/// Check one line of a transcript (given the whole transcript for context).
pub fn check_line(lines: &[TranscriptLine], idx: usize) -> LineOutcome {
    let l = &lines[idx];
    let Some(kind) = ClientKind::from_port(l.port) else {
        return LineOutcome::Failed(format!("unknown port {}", l.port));
    };
    let from_server = l.direction == Direction::FromServer;
    let decoded = match AnyMessage::decode(kind, from_server, &l.payload) {
        Ok(d) => d,
        Err(e) => {
            if !from_server && server_errored_later(lines, idx) {
                return LineOutcome::RejectedAsServerDid;
            }
            return LineOutcome::Failed(e.to_string());
        }
    };
    if let Some(w) = decoded.warnings.first() {
        return LineOutcome::Failed(format!("unknown field kept as a warning: `{}`", w.text));
    }
    if let AnyMessage::Server(ServerMessage::Ok(crate::server_msg::OkReply::Other(t))) =
        &decoded.message
    {
        return LineOutcome::Failed(format!("untyped ok reply `{t}`"));
    }
    let mut bytes = Vec::new();
    decoded.message.encode(&mut bytes);
    match AnyMessage::decode(kind, from_server, &bytes) {
        Ok(again) if again.message == decoded.message => LineOutcome::Ok,
        Ok(_) => LineOutcome::Failed(format!(
            "re-encoded as `{}`, which decodes to a different value",
            crate::error::latin1(&bytes)
        )),
        Err(e) => LineOutcome::Failed(format!(
            "re-encoded as `{}`, which fails to decode: {e}",
            crate::error::latin1(&bytes)
        )),
    }
}
