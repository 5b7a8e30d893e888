//! The versioned envelope every bus message travels in.
//!
//! Wire format (all of it covered by the tag):
//!
//! ```text
//! magic "LKRM" (4 bytes) | schema version (u16, little endian) | body | HMAC-SHA256 (32 bytes)
//! ```
//!
//! The body is the [`Envelope`] encoded with serde and bincode 2 (standard config, with a
//! size limit so a hostile length prefix cannot make the decoder allocate). The magic and
//! version sit in a fixed header before the body so that a receiver can tell "not ours"
//! and "ours, but another schema version" apart from a forgery, and count each.

use config::comms::MessageKind;
use serde::{Deserialize, Serialize};

use crate::auth::{TAG_LEN, TeamKey};
use crate::error::EnvelopeError;
use crate::keys::{Sender, TeamName};

/// The first four bytes of every envelope.
pub const MAGIC: [u8; 4] = *b"LKRM";

/// The schema version this build writes and accepts. Bump it whenever [`Envelope`] or a
/// payload type changes its encoding.
pub const SCHEMA_VERSION: u16 = 1;

/// Magic plus version.
pub const HEADER_LEN: usize = 6;

/// The largest envelope accepted, in bytes. An agreement is a few kilobytes; 1 MiB leaves
/// room and bounds what a decoder may allocate.
pub const MAX_ENVELOPE_BYTES: usize = 1 << 20;

/// The bincode configuration of the body.
pub(crate) fn bincode_config() -> bincode::config::Configuration<
    bincode::config::LittleEndian,
    bincode::config::Varint,
    bincode::config::Limit<MAX_ENVELOPE_BYTES>,
> {
    bincode::config::standard().with_limit::<MAX_ENVELOPE_BYTES>()
}

/// Encodes a payload value the way the bus carries it.
pub fn encode_payload<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, crate::BusError> {
    bincode::serde::encode_to_vec(value, bincode_config())
        .map_err(|e| crate::BusError::Encode(e.to_string()))
}

/// Decodes a payload carried by the bus; trailing bytes are an error.
pub fn decode_payload<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, crate::BusError> {
    let (v, n) = bincode::serde::decode_from_slice(bytes, bincode_config())
        .map_err(|e| crate::BusError::Decode(e.to_string()))?;
    if n != bytes.len() {
        return Err(crate::BusError::Decode(format!(
            "{} trailing bytes",
            bytes.len() - n
        )));
    }
    Ok(v)
}

/// The play mode at the time of sending, reduced to what the shaping needs to know.
///
/// rcssserver has some thirty play-mode strings (`before_kick_off`, `play_on`,
/// `kick_in_l`, `goal_r_3`, ...); the bus only needs to tell play from the kinds of sync
/// point, so [`PlayMode::from_rcss`] folds them into these.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PlayMode {
    /// `before_kick_off`: a sync point.
    BeforeKickOff,
    /// `kick_off_l` / `kick_off_r`: the ball has not been kicked yet; a sync point.
    KickOff,
    /// `play_on`: in play, the shaping limits apply.
    PlayOn,
    /// `first_half_over` (and the break until the next kick-off): a sync point.
    HalfTime,
    /// `goal_l` / `goal_r` (`goal_l_N` in old protocols): a sync point.
    AfterGoal,
    /// Any other stoppage (kick-in, free kick, corner, goal kick, offside, foul, drop
    /// ball, penalties, pause): a sync point only if the agreement says so.
    Stoppage,
    /// `time_over`: the game has ended; a sync point.
    TimeOver,
}

impl PlayMode {
    /// Classifies an rcssserver play-mode string.
    pub fn from_rcss(mode: &str) -> PlayMode {
        match mode {
            "before_kick_off" => PlayMode::BeforeKickOff,
            "play_on" => PlayMode::PlayOn,
            "time_over" => PlayMode::TimeOver,
            "first_half_over" | "half_time" => PlayMode::HalfTime,
            m if m.starts_with("kick_off_") => PlayMode::KickOff,
            m if m == "goal_l" || m == "goal_r" => PlayMode::AfterGoal,
            m if m.starts_with("goal_l_") || m.starts_with("goal_r_") => PlayMode::AfterGoal,
            _ => PlayMode::Stoppage,
        }
    }

    /// Whether this mode is a synchronization point, where full communication is allowed.
    /// `stoppages_are_sync_points` is the agreement's flag for the other stoppages.
    pub fn is_sync_point(self, stoppages_are_sync_points: bool) -> bool {
        match self {
            PlayMode::PlayOn => false,
            PlayMode::Stoppage => stoppages_are_sync_points,
            _ => true,
        }
    }
}

/// One message on the bus, as authenticated and decoded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The sender's team (checked against the key expression and the receiver's team).
    pub team: TeamName,
    /// Who sent it.
    pub sender: Sender,
    /// The sender's session epoch: milliseconds since the Unix epoch when its bus opened.
    /// A restarted sender gets a higher epoch, so its sequence numbers may start over.
    pub epoch: u64,
    /// The sender's sequence number within its epoch, one per envelope.
    pub seq: u64,
    /// The game cycle when it was sent.
    pub cycle: u32,
    /// The play mode when it was sent.
    pub play_mode: PlayMode,
    /// What the payload is.
    pub kind: MessageKind,
    /// The sender's position on the field, in metres, where range limits apply
    /// (rcssserver `audio_cut_dist`); `None` for the coach or when unknown.
    pub position: Option<(f32, f32)>,
    /// The payload, itself bincode-encoded by the caller's type.
    pub payload: Vec<u8>,
}

impl Envelope {
    /// Encodes and signs the envelope.
    pub fn seal(&self, key: &TeamKey) -> Result<Vec<u8>, crate::BusError> {
        let mut out = Vec::with_capacity(HEADER_LEN + 48 + self.payload.len() + TAG_LEN);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&SCHEMA_VERSION.to_le_bytes());
        bincode::serde::encode_into_std_write(self, &mut out, bincode_config())
            .map_err(|e| crate::BusError::Encode(e.to_string()))?;
        if out.len() + TAG_LEN > MAX_ENVELOPE_BYTES {
            return Err(crate::BusError::Encode(format!(
                "envelope of {} bytes exceeds the bus maximum of {MAX_ENVELOPE_BYTES}",
                out.len() + TAG_LEN
            )));
        }
        let tag = key.tag(&out);
        out.extend_from_slice(&tag);
        Ok(out)
    }

    /// Checks the header and the tag, then decodes. Nothing of the body is parsed before
    /// the tag verifies.
    pub fn open(bytes: &[u8], key: &TeamKey) -> Result<Envelope, EnvelopeError> {
        let signed = check_header(bytes)?;
        let (data, tag) = bytes.split_at(signed);
        if !key.verify(data, tag) {
            return Err(EnvelopeError::BadMac);
        }
        decode_body(&data[HEADER_LEN..])
    }

    /// Decodes without checking the tag, for inspection tools that hold no key. Never
    /// act on the result.
    pub fn decode_unverified(bytes: &[u8]) -> Result<Envelope, EnvelopeError> {
        let signed = check_header(bytes)?;
        decode_body(&bytes[HEADER_LEN..signed])
    }
}

/// Checks length, magic and version; returns the length of the signed part.
fn check_header(bytes: &[u8]) -> Result<usize, EnvelopeError> {
    if bytes.len() < HEADER_LEN + TAG_LEN {
        return Err(EnvelopeError::TooShort(bytes.len()));
    }
    if bytes.len() > MAX_ENVELOPE_BYTES {
        return Err(EnvelopeError::Malformed(format!(
            "{} bytes exceed the maximum of {MAX_ENVELOPE_BYTES}",
            bytes.len()
        )));
    }
    if bytes[..4] != MAGIC {
        return Err(EnvelopeError::BadMagic);
    }
    let found = u16::from_le_bytes([bytes[4], bytes[5]]);
    if found != SCHEMA_VERSION {
        return Err(EnvelopeError::WrongVersion {
            found,
            expected: SCHEMA_VERSION,
        });
    }
    Ok(bytes.len() - TAG_LEN)
}

fn decode_body(body: &[u8]) -> Result<Envelope, EnvelopeError> {
    let (env, n): (Envelope, usize) = bincode::serde::decode_from_slice(body, bincode_config())
        .map_err(|e| EnvelopeError::Malformed(e.to_string()))?;
    if n != body.len() {
        return Err(EnvelopeError::Malformed(format!(
            "{} trailing bytes",
            body.len() - n
        )));
    }
    Ok(env)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::keys::Unum;

    pub(crate) fn sample() -> Envelope {
        Envelope {
            team: TeamName::new("cmu").unwrap(),
            sender: Sender::Player(Unum::new(9).unwrap()),
            epoch: 1_700_000_000_000,
            seq: 42,
            cycle: 1234,
            play_mode: PlayMode::PlayOn,
            kind: MessageKind::Ball,
            position: Some((-10.5, 3.25)),
            payload: vec![7; 100],
        }
    }

    fn key() -> TeamKey {
        TeamKey::from_bytes(b"0123456789abcdef-team").unwrap()
    }

    #[test]
    fn seal_then_open_round_trips() {
        let e = sample();
        let bytes = e.seal(&key()).unwrap();
        assert_eq!(&bytes[..4], b"LKRM");
        assert_eq!(Envelope::open(&bytes, &key()).unwrap(), e);
        assert_eq!(Envelope::decode_unverified(&bytes).unwrap(), e);
    }

    #[test]
    fn wrong_key_and_tampering_fail_authentication() {
        let bytes = sample().seal(&key()).unwrap();
        let other = TeamKey::from_bytes(b"another-key-entirely").unwrap();
        assert_eq!(Envelope::open(&bytes, &other), Err(EnvelopeError::BadMac));
        let mut t = bytes.clone();
        t[10] ^= 1;
        assert_eq!(Envelope::open(&t, &key()), Err(EnvelopeError::BadMac));
    }

    #[test]
    fn header_errors_are_told_apart() {
        let bytes = sample().seal(&key()).unwrap();
        assert_eq!(
            Envelope::open(&bytes[..20], &key()),
            Err(EnvelopeError::TooShort(20))
        );
        let mut m = bytes.clone();
        m[0] = b'X';
        assert_eq!(Envelope::open(&m, &key()), Err(EnvelopeError::BadMagic));
        let mut v = bytes.clone();
        v[4] = 99;
        assert_eq!(
            Envelope::open(&v, &key()),
            Err(EnvelopeError::WrongVersion {
                found: 99,
                expected: SCHEMA_VERSION
            })
        );
    }

    #[test]
    fn rcss_play_modes_are_classified() {
        assert_eq!(PlayMode::from_rcss("play_on"), PlayMode::PlayOn);
        assert_eq!(PlayMode::from_rcss("goal_l_2"), PlayMode::AfterGoal);
        assert_eq!(PlayMode::from_rcss("goal_r"), PlayMode::AfterGoal);
        assert_eq!(PlayMode::from_rcss("goal_kick_l"), PlayMode::Stoppage);
        assert_eq!(PlayMode::from_rcss("kick_off_r"), PlayMode::KickOff);
        assert_eq!(PlayMode::from_rcss("first_half_over"), PlayMode::HalfTime);
        assert!(!PlayMode::PlayOn.is_sync_point(true));
        assert!(PlayMode::Stoppage.is_sync_point(true));
        assert!(!PlayMode::Stoppage.is_sync_point(false));
        assert!(PlayMode::BeforeKickOff.is_sync_point(false));
    }

    #[test]
    fn payload_helpers_reject_trailing_bytes() {
        let mut b = encode_payload(&(1u32, "x")).unwrap();
        let v: (u32, String) = decode_payload(&b).unwrap();
        assert_eq!(v, (1, "x".to_owned()));
        b.push(0);
        assert!(decode_payload::<(u32, String)>(&b).is_err());
    }
}
