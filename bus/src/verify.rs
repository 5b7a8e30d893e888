//! Receiving side checks, in order: header (magic, version), tag, body, team and key,
//! replay. Shared by [`crate::session::TeamBus`] and inspection tools such as
//! `lockerroom bus tap`.

use crate::auth::TeamKey;
use crate::counters::DropReason;
use crate::envelope::Envelope;
use crate::error::EnvelopeError;
use crate::keys::{TeamKeys, TeamName};
use crate::replay::{ReplayGuard, ReplayReason};

/// Why a received message was refused, and in words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rejection {
    /// The counter it goes to.
    pub reason: DropReason,
    /// What was wrong, for logs.
    pub detail: String,
}

/// Authenticates and de-duplicates what arrives for one team.
#[derive(Debug, Clone)]
pub struct Verifier {
    keys: TeamKeys,
    key: TeamKey,
    replay: ReplayGuard,
}

impl Verifier {
    /// A verifier for `team`'s messages, signed with `key`, with a replay cycle window of
    /// `cycle_window` cycles (see [`crate::replay`]).
    pub fn new(team: TeamName, key: TeamKey, cycle_window: u32) -> Self {
        Verifier {
            keys: TeamKeys::new(team),
            key,
            replay: ReplayGuard::new(cycle_window),
        }
    }

    /// The team's keys.
    pub fn keys(&self) -> &TeamKeys {
        &self.keys
    }

    /// Checks one message that arrived on `key_expr` at the receiver's cycle `now`. On
    /// success the envelope is fresh, authentic, and belongs on that key; its sequence
    /// number is recorded so a copy will be refused.
    pub fn verify(
        &mut self,
        key_expr: &str,
        bytes: &[u8],
        now: Option<u32>,
    ) -> Result<Envelope, Rejection> {
        let env = Envelope::open(bytes, &self.key).map_err(|e| Rejection {
            reason: match e {
                EnvelopeError::BadMac | EnvelopeError::Mismatch(_) => DropReason::AuthFailure,
                EnvelopeError::WrongVersion { .. } => DropReason::WrongVersion,
                _ => DropReason::DecodeError,
            },
            detail: e.to_string(),
        })?;
        if env.team != *self.keys.team() {
            return Err(Rejection {
                reason: DropReason::AuthFailure,
                detail: format!(
                    "envelope of team {} on team {}'s bus",
                    env.team,
                    self.keys.team()
                ),
            });
        }
        if !self.keys.matches(key_expr, env.sender, env.kind) {
            return Err(Rejection {
                reason: DropReason::AuthFailure,
                detail: format!(
                    "a {} message from {} does not belong on {key_expr}",
                    env.kind.as_str(),
                    env.sender
                ),
            });
        }
        self.replay
            .check(env.sender, env.epoch, env.seq, env.cycle, now)
            .map_err(|r| Rejection {
                reason: DropReason::Replay,
                detail: match r {
                    ReplayReason::StaleEpoch => "an epoch older than one already seen",
                    ReplayReason::Duplicate => "a sequence number already accepted",
                    ReplayReason::TooOld => "a sequence number behind the window",
                    ReplayReason::StaleCycle => "a game cycle outside the window",
                }
                .to_owned(),
            })?;
        Ok(env)
    }
}

/// Logs a rejection: the first, second, fourth, eighth... of each reason at `warn`, the
/// others at `debug`, so a flood cannot flood the log.
pub(crate) fn log_rejection(key: &str, r: &Rejection, count: u64) {
    if count.is_power_of_two() {
        tracing::warn!(key, reason = ?r.reason, count, "refused bus message: {}", r.detail);
    } else {
        tracing::debug!(key, reason = ?r.reason, count, "refused bus message: {}", r.detail);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::tests::sample;

    fn key() -> TeamKey {
        TeamKey::from_bytes(b"0123456789abcdef-team").unwrap()
    }

    #[test]
    fn checks_in_order() {
        let team = TeamName::new("cmu").unwrap();
        let mut v = Verifier::new(team, key(), 100);
        let env = sample();
        let bytes = env.seal(&key()).unwrap();
        let k = "lockerroom/cmu/player/9/ball";
        assert_eq!(v.verify(k, &bytes, Some(1234)).unwrap(), env);
        assert_eq!(
            v.verify(k, &bytes, Some(1234)).unwrap_err().reason,
            DropReason::Replay
        );
        // Moved to another key: refused even though the tag verifies.
        let mut e2 = env.clone();
        e2.seq += 1;
        let b2 = e2.seal(&key()).unwrap();
        let moved = v.verify("lockerroom/cmu/agreement", &b2, None).unwrap_err();
        assert_eq!(moved.reason, DropReason::AuthFailure);
        // Another team's envelope with our key (a misconfigured team sharing keys).
        let mut e3 = env.clone();
        e3.team = TeamName::new("opp").unwrap();
        let b3 = e3.seal(&key()).unwrap();
        assert_eq!(
            v.verify(k, &b3, None).unwrap_err().reason,
            DropReason::AuthFailure
        );
        let forged = env
            .seal(&TeamKey::from_bytes(b"not-the-team-key!!").unwrap())
            .unwrap();
        assert_eq!(
            v.verify(k, &forged, None).unwrap_err().reason,
            DropReason::AuthFailure
        );
        assert_eq!(
            v.verify(k, b"junk", None).unwrap_err().reason,
            DropReason::DecodeError
        );
        let mut old = bytes.clone();
        old[4] = 0;
        assert_eq!(
            v.verify(k, &old, None).unwrap_err().reason,
            DropReason::WrongVersion
        );
    }
}
