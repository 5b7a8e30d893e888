//! The communication protocol part of the locker-room agreement.
//!
//! It says which shaping profile is in force during play and which at sync points, which
//! message kinds may be sent during play, whether every non-`play_on` stoppage is a sync
//! point, and the team's name on the bus with a reference to its credentials. The secret
//! itself never appears in an agreement: agreements are sent over the bus and printed by
//! `lockerroom agreement check`.

use serde::{Deserialize, Serialize};

use crate::comms::{MessageKind, ProfileName, ShapingParams};
use crate::error::{FieldPath, Findings, Problem};

/// Where the team's bus secret is found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Credentials {
    /// In this environment variable: `{ env = "LOCKERROOM_TEAM_KEY" }`.
    Env(String),
    /// In this file: `{ file = "/etc/lockerroom/team.key" }`.
    File(String),
}

impl std::fmt::Display for Credentials {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Credentials::Env(v) => write!(f, "environment variable {v}"),
            Credentials::File(p) => write!(f, "file {p}"),
        }
    }
}

/// The protocol section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Protocol {
    /// The team's chunk of every bus key (`lockerroom/<bus_key>/...`), so that two teams on
    /// one zenoh network keep apart.
    pub bus_key: String,
    /// Where the bus secret is.
    pub credentials: Credentials,
    /// Whether every non-`play_on` stoppage (free kicks, kick-ins, ...) is a sync point,
    /// besides before kick-off, half time and after a goal.
    pub stoppages_are_sync_points: bool,
    /// The shaping during `play_on`. Its `in_play_kinds` is required: the message kinds
    /// players may send during play.
    pub during_play: ShapingParams,
    /// The shaping at sync points (`in_play_kinds` must be absent).
    pub at_sync_points: ShapingParams,
}

impl Protocol {
    /// The kinds that may be sent during `play_on`.
    pub fn in_play_kinds(&self) -> &[MessageKind] {
        if self.during_play.profile == ProfileName::Silent {
            return &[];
        }
        self.during_play
            .in_play_kinds
            .as_deref()
            .unwrap_or(&MessageKind::ALL)
    }

    /// Whether a message of `kind` may be sent during `play_on`.
    pub fn may_send_during_play(&self, kind: MessageKind) -> bool {
        self.in_play_kinds().contains(&kind)
    }

    pub(crate) fn check(&self, path: &FieldPath, out: &mut Findings) {
        let key_ok = (1..=32).contains(&self.bus_key.len())
            && self
                .bus_key
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if looks_like_secret(&self.bus_key) {
            out.push(path.key("bus_key"), Problem::InlineSecret);
        } else if !key_ok {
            out.push(
                path.key("bus_key"),
                Problem::BadBusKey(self.bus_key.clone()),
            );
        }

        let cred_path = path.key("credentials");
        match &self.credentials {
            Credentials::Env(name) => {
                let p = cred_path.key("env");
                if looks_like_secret(name) {
                    out.push(p, Problem::InlineSecret);
                } else if !is_env_name(name) {
                    out.push(
                        p,
                        Problem::BadCredentials(format!(
                            "{name:?} is not an environment variable name (letters, digits and '_', not starting with a digit)"
                        )),
                    );
                }
            }
            Credentials::File(file) => {
                let p = cred_path.key("file");
                if looks_like_secret(file) {
                    out.push(p, Problem::InlineSecret);
                } else if file.trim().is_empty() || file.contains(['\n', '\r', '\0']) {
                    out.push(
                        p,
                        Problem::BadCredentials(format!("{file:?} is not a file path")),
                    );
                }
            }
        }

        let play = path.key("during_play");
        check_shaping(&self.during_play, &play, out);
        match &self.during_play.in_play_kinds {
            None => out.push(play.key("in_play_kinds"), Problem::InPlayKindsMissing),
            Some(kinds) if self.during_play.profile == ProfileName::Silent && !kinds.is_empty() => {
                out.push(play.key("in_play_kinds"), Problem::SilentWithKinds);
            }
            Some(_) => {}
        }
        let sync = path.key("at_sync_points");
        check_shaping(&self.at_sync_points, &sync, out);
        if self.at_sync_points.in_play_kinds.is_some() {
            out.push(sync.key("in_play_kinds"), Problem::InPlayKindsAtSync);
        }
    }
}

fn check_shaping(p: &ShapingParams, path: &FieldPath, out: &mut Findings) {
    for e in p.problems() {
        out.push(path.key(e.field()), Problem::Shaping(e));
    }
}

/// A POSIX-style environment variable name.
fn is_env_name(s: &str) -> bool {
    let mut bytes = s.bytes();
    matches!(bytes.next(), Some(b) if b.is_ascii_alphabetic() || b == b'_')
        && bytes.all(|b| b.is_ascii_alphanumeric() || b == b'_')
        && s.len() <= 128
}

/// Whether `s` looks like a secret rather than the name of one: a well-known token prefix
/// or PEM armour, or a long run (16 or more characters between separators) of mixed letters
/// and digits with the character spread of random data (Shannon entropy of at least 3.5
/// bits a character; English-like names such as `LOCKERROOM_TEAM_KEY` stay well below in
/// each of their words). It errs on the side of refusing: a false alarm costs a rename, a
/// leaked key costs a new key.
pub fn looks_like_secret(s: &str) -> bool {
    const PREFIXES: [&str; 10] = [
        "-----BEGIN",
        "sk-",
        "sk_live_",
        "ghp_",
        "gho_",
        "github_pat_",
        "xoxb-",
        "xoxp-",
        "AKIA",
        "eyJ",
    ];
    if PREFIXES.iter().any(|p| s.starts_with(p)) {
        return true;
    }
    s.split(['/', '\\', '.', '_', '-', ' ', ':']).any(|run| {
        run.len() >= 16
            && run.bytes().any(|b| b.is_ascii_digit())
            && run.bytes().any(|b| b.is_ascii_alphabetic())
            && entropy_bits_per_char(run) >= 3.5
    })
}

fn entropy_bits_per_char(s: &str) -> f64 {
    let mut counts = [0u32; 256];
    for b in s.bytes() {
        counts[usize::from(b)] += 1;
    }
    let n = s.len() as f64;
    counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = f64::from(c) / n;
            -p * p.log2()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secrets_are_told_from_names() {
        for secret in [
            "AKIAIOSFODNN7EXAMPLE",
            "ghp_16C7e42F292c6912E7710c838347Ae178B4a",
            "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08",
            "dGhpcyBpcyBhIHNlY3JldCBrZXkgMTIzNDU2",
            "-----BEGIN OPENSSH PRIVATE KEY-----",
        ] {
            assert!(looks_like_secret(secret), "{secret}");
        }
        for name in [
            "LOCKERROOM_TEAM_KEY",
            "LOCKERROOM_BUS_SECRET_2",
            "/etc/lockerroom/team1.key",
            "~/.config/lockerroom/credentials.toml",
            "cmunited",
        ] {
            assert!(!looks_like_secret(name), "{name}");
        }
    }

    #[test]
    fn env_names() {
        assert!(is_env_name("LOCKERROOM_TEAM_KEY"));
        assert!(is_env_name("_X1"));
        assert!(!is_env_name("1X"));
        assert!(!is_env_name("KEY=value"));
        assert!(!is_env_name(""));
    }
}
