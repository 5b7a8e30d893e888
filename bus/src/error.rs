//! The crate's error type.
//!
//! One enum for the whole crate (STYLE: `thiserror` per crate). Decode-side failures of a
//! received message have their own [`EnvelopeError`] and [`SayError`], because a receiver
//! counts them by reason and carries on instead of failing.

use std::path::PathBuf;

/// Why a received envelope was not accepted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EnvelopeError {
    /// Fewer bytes than a header plus a tag.
    #[error("envelope too short: {0} bytes")]
    TooShort(usize),
    /// The first four bytes are not [`crate::envelope::MAGIC`]: not a lockerroom message.
    #[error("bad magic: not a lockerroom envelope")]
    BadMagic,
    /// A lockerroom envelope of another schema version (an older or newer build).
    #[error("schema version {found}, this build speaks {expected}")]
    WrongVersion {
        /// The version in the header.
        found: u16,
        /// [`crate::envelope::SCHEMA_VERSION`].
        expected: u16,
    },
    /// The HMAC does not verify: the sender does not hold the team key, or the bytes were
    /// altered.
    #[error("authentication failed (HMAC-SHA256 does not verify)")]
    BadMac,
    /// The body does not decode.
    #[error("malformed body: {0}")]
    Malformed(String),
    /// The envelope names another team, or a key expression that does not belong to its
    /// sender and kind (a valid message moved to another key).
    #[error("envelope does not match its key: {0}")]
    Mismatch(String),
}

/// Why a say text could not be encoded or decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SayError {
    /// The text is empty or longer than `say_msg_size` (10).
    #[error("say text has {0} characters; 1..=10 are allowed (say_msg_size)")]
    Length(usize),
    /// A character outside the say alphabet.
    #[error("character {0:?} is not in the say alphabet")]
    Char(char),
    /// The first character names no message kind.
    #[error("unknown message tag {0:?}")]
    Tag(char),
    /// The digits are out of range for the tagged message (or not in canonical form).
    #[error("digits out of range for this message kind")]
    Range,
    /// A field cannot be encoded (not finite, or outside its domain).
    #[error("field {0} cannot be encoded")]
    Field(&'static str),
}

/// Every error the bus reports.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// A team name that cannot be used in a key expression.
    #[error("invalid team name {name:?}: {reason}")]
    InvalidTeam {
        /// The rejected name.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A uniform number outside 1..=11.
    #[error("invalid uniform number {0}: must be 1..=11")]
    InvalidUnum(u8),
    /// A telemetry topic that cannot be used in a key expression.
    #[error("invalid telemetry topic {0:?}: use non-empty segments without * $ ? #")]
    InvalidTopic(String),
    /// The team key could not be loaded.
    #[error("team key: {0}")]
    Key(String),
    /// The team key file could not be read.
    #[error("team key file {path}: {source}")]
    KeyFile {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Shaping parameters out of range.
    #[error("shaping: {0}")]
    Shaping(String),
    /// The zenoh configuration could not be built.
    #[error("bus config: {0}")]
    Config(String),
    /// zenoh reported an error.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A payload could not be serialized.
    #[error("encode: {0}")]
    Encode(String),
    /// A received payload does not decode as the requested type.
    #[error("decode: {0}")]
    Decode(String),
    /// An envelope error surfaced to the caller.
    #[error(transparent)]
    Envelope(#[from] EnvelopeError),
    /// A say codec error surfaced to the caller.
    #[error(transparent)]
    Say(#[from] SayError),
}

impl BusError {
    pub(crate) fn zenoh(e: impl std::fmt::Display) -> Self {
        BusError::Zenoh(e.to_string())
    }
}
