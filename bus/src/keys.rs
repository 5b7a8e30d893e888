//! Names on the bus: teams, senders and the key layout.
//!
//! Key layout (everything of one team lives under `lockerroom/<team>/`, so a single
//! `lockerroom/<team>/**` subscription sees the whole team and nothing else):
//!
//! | key | what | who publishes |
//! |---|---|---|
//! | `lockerroom/<team>/agreement` | the locker-room agreement; also a queryable | coach |
//! | `lockerroom/<team>/formation` | a formation switch | coach (or a captain) |
//! | `lockerroom/<team>/sync` | sync-point announcements | coach |
//! | `lockerroom/<team>/player/<unum>/<kind>` | in-play team messages | player `unum` |
//! | `lockerroom/<team>/coach/<kind>` | in-play messages from the coach | coach |
//! | `lockerroom/<team>/telemetry/<sender>/<topic>` | telemetry, never shaped | anyone |

use std::fmt;
use std::str::FromStr;

use config::comms::MessageKind;
use serde::{Deserialize, Serialize};

use crate::error::BusError;

/// The first segment of every key.
pub const ROOT: &str = "lockerroom";

/// The longest team name accepted (rcssserver itself truncates team names at 15
/// characters; the bus is more lenient but bounded).
pub const MAX_TEAM_NAME: usize = 64;

/// Characters zenoh reserves in key expressions: `/` separates chunks, `*` and `$` are
/// wildcards, `?` starts selector parameters and `#` is reserved.
const RESERVED: [char; 5] = ['/', '*', '$', '?', '#'];

/// A validated team name, safe to use as one key-expression chunk.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct TeamName(String);

impl TeamName {
    /// Checks `name`: non-empty, at most [`MAX_TEAM_NAME`] bytes, none of `/ * $ ? #`,
    /// no whitespace or control characters.
    pub fn new(name: impl Into<String>) -> Result<Self, BusError> {
        let name = name.into();
        let reason = if name.is_empty() {
            Some("it is empty")
        } else if name.len() > MAX_TEAM_NAME {
            Some("it is longer than 64 bytes")
        } else if name.contains(RESERVED) {
            Some("it contains one of / * $ ? # (reserved in zenoh key expressions)")
        } else if name.chars().any(|c| c.is_whitespace() || c.is_control()) {
            Some("it contains whitespace or a control character")
        } else {
            None
        };
        match reason {
            Some(reason) => Err(BusError::InvalidTeam { name, reason }),
            None => Ok(TeamName(name)),
        }
    }

    /// The name as given.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for TeamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl FromStr for TeamName {
    type Err = BusError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TeamName::new(s)
    }
}

impl TryFrom<String> for TeamName {
    type Error = BusError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        TeamName::new(s)
    }
}

impl From<TeamName> for String {
    fn from(t: TeamName) -> String {
        t.0
    }
}

/// A uniform number, 1..=11 (rcssserver's `MAX_PLAYER`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct Unum(u8);

impl Unum {
    /// The highest uniform number (rcssserver `MAX_PLAYER`).
    pub const MAX: u8 = 11;

    /// Checks `n` is in 1..=11.
    pub fn new(n: u8) -> Result<Self, BusError> {
        if (1..=Self::MAX).contains(&n) {
            Ok(Unum(n))
        } else {
            Err(BusError::InvalidUnum(n))
        }
    }

    /// The number.
    pub fn get(self) -> u8 {
        self.0
    }
}

impl TryFrom<u8> for Unum {
    type Error = BusError;
    fn try_from(n: u8) -> Result<Self, Self::Error> {
        Unum::new(n)
    }
}

impl From<Unum> for u8 {
    fn from(u: Unum) -> u8 {
        u.0
    }
}

impl fmt::Display for Unum {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Who sent a message: the team's coach or one of its players.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Sender {
    /// The (online) coach.
    Coach,
    /// A player, by uniform number.
    Player(Unum),
}

impl Sender {
    /// The key segment: `coach` or the uniform number.
    pub fn segment(self) -> String {
        match self {
            Sender::Coach => "coach".to_owned(),
            Sender::Player(u) => u.to_string(),
        }
    }

    /// A small stable number for seeding: 0 for the coach, the unum for players.
    pub fn id(self) -> u64 {
        match self {
            Sender::Coach => 0,
            Sender::Player(u) => u64::from(u.get()),
        }
    }

    /// Whether this is the coach.
    pub fn is_coach(self) -> bool {
        matches!(self, Sender::Coach)
    }
}

impl fmt::Display for Sender {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Sender::Coach => f.write_str("coach"),
            Sender::Player(u) => write!(f, "player {u}"),
        }
    }
}

/// The key expressions of one team.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TeamKeys {
    team: TeamName,
    prefix: String,
}

impl TeamKeys {
    /// The keys of `team`.
    pub fn new(team: TeamName) -> Self {
        let prefix = format!("{ROOT}/{team}");
        TeamKeys { team, prefix }
    }

    /// The team.
    pub fn team(&self) -> &TeamName {
        &self.team
    }

    /// `lockerroom/<team>/**`: everything of the team.
    pub fn all(&self) -> String {
        format!("{}/**", self.prefix)
    }

    /// `lockerroom/<team>/agreement`.
    pub fn agreement(&self) -> String {
        format!("{}/agreement", self.prefix)
    }

    /// `lockerroom/<team>/formation`.
    pub fn formation(&self) -> String {
        format!("{}/formation", self.prefix)
    }

    /// `lockerroom/<team>/sync`.
    pub fn sync(&self) -> String {
        format!("{}/sync", self.prefix)
    }

    /// `lockerroom/<team>/player/<unum>/<kind>`.
    pub fn player(&self, unum: Unum, kind: MessageKind) -> String {
        format!("{}/player/{unum}/{}", self.prefix, kind.as_str())
    }

    /// `lockerroom/<team>/telemetry/<sender>` (the prefix of a sender's telemetry).
    pub fn telemetry_prefix(&self, sender: Sender) -> String {
        format!("{}/telemetry/{}", self.prefix, sender.segment())
    }

    /// `lockerroom/<team>/telemetry/<sender>/<topic>`; `topic` may have several
    /// `/`-separated chunks but no wildcards.
    pub fn telemetry(&self, sender: Sender, topic: &str) -> Result<String, BusError> {
        let ok = !topic.is_empty()
            && topic
                .split('/')
                .all(|c| !c.is_empty() && !c.contains(['*', '$', '?', '#']));
        if !ok {
            return Err(BusError::InvalidTopic(topic.to_owned()));
        }
        Ok(format!("{}/{topic}", self.telemetry_prefix(sender)))
    }

    /// Whether `key` is a telemetry key of this team.
    pub fn is_telemetry(&self, key: &str) -> bool {
        key.strip_prefix(self.prefix.as_str())
            .is_some_and(|rest| rest.starts_with("/telemetry/"))
    }

    /// The key a message of `kind` from `sender` is published on. Telemetry has a topic
    /// of its own (see [`TeamKeys::telemetry`]); here it maps to the sender's prefix.
    pub fn for_message(&self, sender: Sender, kind: MessageKind) -> String {
        match kind {
            MessageKind::Agreement => self.agreement(),
            MessageKind::Formation => self.formation(),
            MessageKind::SyncPoint => self.sync(),
            MessageKind::Telemetry => self.telemetry_prefix(sender),
            _ => match sender {
                Sender::Coach => format!("{}/coach/{}", self.prefix, kind.as_str()),
                Sender::Player(u) => self.player(u, kind),
            },
        }
    }

    /// Whether a message of `kind` from `sender` belongs on `key`. A receiver checks this
    /// so that a valid message cannot be re-published on another key.
    pub fn matches(&self, key: &str, sender: Sender, kind: MessageKind) -> bool {
        let expected = self.for_message(sender, kind);
        if kind == MessageKind::Telemetry {
            key.strip_prefix(expected.as_str())
                .is_some_and(|rest| rest.starts_with('/'))
        } else {
            key == expected
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn team_names_are_validated_with_a_reason() {
        assert!(TeamName::new("CMUnited99").is_ok());
        for bad in ["", "a/b", "a*", "x$y", "why?", "sp ace", "tab\t", "#1"] {
            let err = TeamName::new(bad).unwrap_err();
            assert!(
                matches!(err, BusError::InvalidTeam { .. }),
                "{bad:?} gave {err}"
            );
            assert!(err.to_string().contains("invalid team name"));
        }
        assert!(TeamName::new("x".repeat(65)).is_err());
    }

    #[test]
    fn team_names_are_validated_when_deserialized() {
        let cfg = bincode::config::standard();
        let bytes = bincode::serde::encode_to_vec("a/b", cfg).unwrap();
        let r: Result<(TeamName, usize), _> = bincode::serde::decode_from_slice(&bytes, cfg);
        assert!(r.is_err());
    }

    #[test]
    fn unums_are_one_to_eleven() {
        assert!(Unum::new(0).is_err());
        assert!(Unum::new(12).is_err());
        assert_eq!(Unum::new(11).unwrap().get(), 11);
    }

    #[test]
    fn key_layout() {
        let k = TeamKeys::new(TeamName::new("cmu").unwrap());
        let seven = Sender::Player(Unum::new(7).unwrap());
        assert_eq!(k.all(), "lockerroom/cmu/**");
        assert_eq!(k.agreement(), "lockerroom/cmu/agreement");
        assert_eq!(
            k.for_message(seven, MessageKind::Ball),
            "lockerroom/cmu/player/7/ball"
        );
        assert_eq!(
            k.for_message(Sender::Coach, MessageKind::Formation),
            "lockerroom/cmu/formation"
        );
        assert_eq!(
            k.for_message(seven, MessageKind::SyncPoint),
            "lockerroom/cmu/sync"
        );
        let t = k.telemetry(seven, "counters").unwrap();
        assert_eq!(t, "lockerroom/cmu/telemetry/7/counters");
        assert!(k.is_telemetry(&t));
        assert!(k.matches(&t, seven, MessageKind::Telemetry));
        assert!(!k.matches(&t, Sender::Coach, MessageKind::Telemetry));
        assert!(k.matches("lockerroom/cmu/player/7/ball", seven, MessageKind::Ball));
        assert!(!k.matches("lockerroom/cmu/player/8/ball", seven, MessageKind::Ball));
        assert!(k.telemetry(seven, "a/*").is_err());
        assert!(k.telemetry(seven, "").is_err());
    }
}
