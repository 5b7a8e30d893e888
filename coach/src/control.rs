//! The control channel: how a person (or the match command) reaches a running coach.
//!
//! `lockerroom agreement push` and `lockerroom coach switch` are short-lived bus clients.
//! Each sends one [`ControlRequest`] as a zenoh query to `lockerroom/<team>/control/coach`
//! (the coach's queryable, [`control_key`]) and waits for the coach's [`ControlReply`]:
//! accepted, with what will happen, or refused, with the reason (an invalid agreement's
//! `file:line:col: field: why` lines).
//!
//! Both directions travel in the bus's signed envelope ([`bus::Envelope`], HMAC-SHA256
//! with the team key), so only holders of the key can steer the coach. Three choices keep
//! a control envelope from ever being mistaken for team traffic:
//! - requests and replies are queries and query replies, which subscribers (the players)
//!   never receive;
//! - the envelope's kind is [`MessageKind::Telemetry`] and its sender the coach, the one
//!   combination that a player's verifier accepts only on `telemetry/coach/...` keys,
//!   which a [`bus::TeamBus`] never delivers;
//! - the payload starts with its own tag ([`REQUEST_TAG`], [`REPLY_TAG`]).
//!
//! Replays: a client has no game cycle and lives for one request, so the bus's per-sender
//! sequence windows do not fit. The coach instead refuses requests older than
//! [`MAX_REQUEST_AGE_MS`] by their send time and remembers the nonces of those it took
//! within that window (a replay cache, as Kerberos keeps for authenticators, RFC 4120
//! §3.2.3). A reply echoes the request's random nonce, so it cannot answer another one.

use std::collections::VecDeque;
use std::time::Duration;

use bus::{Envelope, MessageKind, PlayMode, Sender, TeamKey, TeamName};
use serde::{Deserialize, Serialize};

use crate::error::CoachError;

/// The first bytes of every request payload.
pub const REQUEST_TAG: [u8; 4] = *b"LRCQ";
/// The first bytes of every reply payload.
pub const REPLY_TAG: [u8; 4] = *b"LRCA";
/// Requests sent longer ago than this are refused (clock skew between the client and
/// the coach included).
pub const MAX_REQUEST_AGE_MS: u64 = 60_000;

/// The coach's control key: `lockerroom/<team>/control/coach`.
pub fn control_key(team: &TeamName) -> String {
    format!("{}/{team}/control/coach", bus::keys::ROOT)
}

/// When a pushed agreement is published.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PushTiming {
    /// At the next sync point (a goal, a stoppage if the agreement says so, half time).
    NextSyncPoint,
    /// At half time (or the next sync point when half time has passed).
    HalfTime,
}

impl PushTiming {
    /// Parses `next` or `half-time`.
    pub fn parse(s: &str) -> Result<PushTiming, String> {
        match s {
            "next" | "next-sync-point" => Ok(PushTiming::NextSyncPoint),
            "half-time" | "halftime" | "half_time" => Ok(PushTiming::HalfTime),
            _ => Err(format!("{s:?}: use next or half-time")),
        }
    }
}

/// What a client asks the coach.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControlCommand {
    /// A new agreement: its TOML text and the file it came from (diagnostics name it).
    Push {
        /// The file name, as the client gave it.
        origin: String,
        /// The TOML text.
        text: String,
        /// When to publish it.
        timing: PushTiming,
    },
    /// A formation switch, applied at the next sync point.
    Switch {
        /// The formation's name.
        formation: String,
    },
    /// The coach's state, as text.
    Status,
}

/// One request.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ControlRequest {
    /// [`REQUEST_TAG`].
    pub tag: [u8; 4],
    /// A random number the reply echoes.
    pub nonce: u64,
    /// When the client sent it, in milliseconds since the Unix epoch.
    pub sent_unix_ms: u64,
    /// The command.
    pub command: ControlCommand,
}

/// The coach's answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControlOutcome {
    /// Done, or will be: what happens next.
    Accepted(String),
    /// Not done: why.
    Refused(String),
}

/// One reply.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ControlReply {
    /// [`REPLY_TAG`].
    pub tag: [u8; 4],
    /// The request's nonce.
    pub nonce: u64,
    /// The outcome.
    pub outcome: ControlOutcome,
}

/// Milliseconds since the Unix epoch.
pub fn unix_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// A random nonce from the OS.
pub fn nonce() -> Result<u64, CoachError> {
    let mut b = [0u8; 8];
    getrandom::fill(&mut b).map_err(|e| CoachError::Control(format!("no randomness: {e}")))?;
    Ok(u64::from_le_bytes(b))
}

/// Signs control payloads for one node (a client, or the coach's replies).
#[derive(Clone)]
pub struct ControlSigner {
    team: TeamName,
    key: TeamKey,
    epoch: u64,
    seq: u64,
}

impl ControlSigner {
    /// A signer for `team` with `key`; its epoch is now.
    pub fn new(team: TeamName, key: TeamKey) -> Self {
        ControlSigner {
            team,
            key,
            epoch: unix_ms(),
            seq: 0,
        }
    }

    fn seal<T: Serialize>(&mut self, payload: &T) -> Result<Vec<u8>, CoachError> {
        let env = Envelope {
            team: self.team.clone(),
            sender: Sender::Coach,
            epoch: self.epoch,
            seq: self.seq,
            cycle: 0,
            play_mode: PlayMode::BeforeKickOff,
            kind: MessageKind::Telemetry,
            position: None,
            payload: bus::envelope::encode_payload(payload)?,
        };
        self.seq += 1;
        Ok(env.seal(&self.key)?)
    }

    /// Seals a request.
    pub fn seal_request(&mut self, r: &ControlRequest) -> Result<Vec<u8>, CoachError> {
        self.seal(r)
    }

    /// Seals a reply.
    pub fn seal_reply(&mut self, r: &ControlReply) -> Result<Vec<u8>, CoachError> {
        self.seal(r)
    }
}

fn open<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    key: &TeamKey,
    team: &TeamName,
) -> Result<T, String> {
    let env = Envelope::open(bytes, key).map_err(|e| e.to_string())?;
    if env.team != *team {
        return Err(format!(
            "an envelope of team {} on team {team}'s control key",
            env.team
        ));
    }
    if env.kind != MessageKind::Telemetry || env.sender != Sender::Coach {
        return Err(format!(
            "a {} envelope from {} is not a control message",
            env.kind.as_str(),
            env.sender
        ));
    }
    bus::envelope::decode_payload(&env.payload).map_err(|e| e.to_string())
}

/// The coach's side: authenticates requests and refuses replays.
pub struct RequestGuard {
    team: TeamName,
    key: TeamKey,
    seen: VecDeque<(u64, u64)>,
}

impl RequestGuard {
    /// A guard for `team`'s requests.
    pub fn new(team: TeamName, key: TeamKey) -> Self {
        RequestGuard {
            team,
            key,
            seen: VecDeque::new(),
        }
    }

    /// Checks a request that arrived at `now_ms`: authentic, fresh, not seen before.
    pub fn open(&mut self, bytes: &[u8], now_ms: u64) -> Result<ControlRequest, String> {
        let r: ControlRequest = open(bytes, &self.key, &self.team)?;
        if r.tag != REQUEST_TAG {
            return Err("not a control request".to_owned());
        }
        let age = now_ms.abs_diff(r.sent_unix_ms);
        if age > MAX_REQUEST_AGE_MS {
            return Err(format!(
                "sent {age} ms away from the coach's clock (at most {MAX_REQUEST_AGE_MS} ms)"
            ));
        }
        while self
            .seen
            .front()
            .is_some_and(|(_, at)| now_ms.saturating_sub(*at) > 2 * MAX_REQUEST_AGE_MS)
        {
            self.seen.pop_front();
        }
        if self.seen.iter().any(|(n, _)| *n == r.nonce) {
            return Err("a replayed request".to_owned());
        }
        self.seen.push_back((r.nonce, now_ms));
        Ok(r)
    }
}

/// Checks a reply to the request with `nonce`.
pub fn open_reply(
    bytes: &[u8],
    key: &TeamKey,
    team: &TeamName,
    nonce: u64,
) -> Result<ControlReply, String> {
    let r: ControlReply = open(bytes, key, team)?;
    if r.tag != REPLY_TAG {
        return Err("not a control reply".to_owned());
    }
    if r.nonce != nonce {
        return Err("a reply to another request".to_owned());
    }
    Ok(r)
}

/// Sends `command` to `team`'s coach over `session` and waits up to `timeout` for its
/// answer (first for the coach's queryable to be reachable, then for the reply).
pub async fn request(
    session: &bus::zenoh::Session,
    team: &TeamName,
    key: &TeamKey,
    command: ControlCommand,
    timeout: Duration,
) -> Result<ControlOutcome, CoachError> {
    let zerr = |e: bus::zenoh::Error| CoachError::Control(e.to_string());
    let deadline = tokio::time::Instant::now() + timeout;
    let topic = control_key(team);
    let querier = session
        .declare_querier(topic.clone())
        .timeout(timeout)
        .await
        .map_err(zerr)?;
    // The coach's queryable may not be known to this new session yet.
    loop {
        if querier.matching_status().await.map_err(zerr)?.matching() {
            break;
        }
        if tokio::time::Instant::now() >= deadline {
            return Err(CoachError::Control(format!(
                "no coach of team {team} is listening on {topic}"
            )));
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let mut signer = ControlSigner::new(team.clone(), key.clone());
    let req = ControlRequest {
        tag: REQUEST_TAG,
        nonce: nonce()?,
        sent_unix_ms: unix_ms(),
        command,
    };
    let bytes = signer.seal_request(&req)?;
    let replies = querier.get().payload(bytes).await.map_err(zerr)?;
    let mut last_problem = None;
    loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        let reply = match tokio::time::timeout(left, replies.recv_async()).await {
            Ok(Ok(r)) => r,
            Ok(Err(_)) | Err(_) => break,
        };
        match reply.result() {
            Ok(sample) => {
                let b = sample.payload().to_bytes();
                match open_reply(&b, key, team, req.nonce) {
                    Ok(r) => return Ok(r.outcome),
                    Err(e) => last_problem = Some(e),
                }
            }
            Err(e) => last_problem = Some(format!("error reply: {e:?}")),
        }
    }
    Err(CoachError::Control(match last_problem {
        Some(p) => format!("no valid answer from the coach of team {team}: {p}"),
        None => format!("the coach of team {team} did not answer within {timeout:?}"),
    }))
}

/// The coach's control endpoint: a queryable on [`control_key`].
pub struct ControlServer {
    queryable: bus::zenoh::query::Queryable<
        bus::zenoh::handlers::FifoChannelHandler<bus::zenoh::query::Query>,
    >,
    guard: RequestGuard,
    signer: ControlSigner,
}

/// A request waiting for its answer.
pub struct PendingRequest {
    query: bus::zenoh::query::Query,
    /// The authenticated request.
    pub request: ControlRequest,
}

impl ControlServer {
    /// Declares the queryable on `session`.
    pub async fn declare(
        session: &bus::zenoh::Session,
        team: TeamName,
        key: TeamKey,
    ) -> Result<Self, CoachError> {
        let queryable = session
            .declare_queryable(control_key(&team))
            .await
            .map_err(|e| CoachError::Control(e.to_string()))?;
        Ok(ControlServer {
            queryable,
            guard: RequestGuard::new(team.clone(), key.clone()),
            signer: ControlSigner::new(team, key),
        })
    }

    /// Waits for the next authentic request. Refused ones (forged, stale, replayed,
    /// undecodable) are logged and get no answer, so a forger learns nothing.
    pub async fn next(&mut self) -> Option<PendingRequest> {
        loop {
            let query = self.queryable.recv_async().await.ok()?;
            let Some(bytes) = query.payload().map(|p| p.to_bytes().into_owned()) else {
                tracing::warn!("a control query without a payload, ignored");
                continue;
            };
            match self.guard.open(&bytes, unix_ms()) {
                Ok(request) => return Some(PendingRequest { query, request }),
                Err(why) => tracing::warn!("refused a control request: {why}"),
            }
        }
    }

    /// Answers a request.
    pub async fn answer(
        &mut self,
        pending: PendingRequest,
        outcome: ControlOutcome,
    ) -> Result<(), CoachError> {
        let reply = ControlReply {
            tag: REPLY_TAG,
            nonce: pending.request.nonce,
            outcome,
        };
        let bytes = self.signer.seal_reply(&reply)?;
        pending
            .query
            .reply(pending.query.key_expr().clone(), bytes)
            .await
            .map_err(|e| CoachError::Control(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn team() -> TeamName {
        TeamName::new("Alpha").unwrap()
    }

    fn key(s: &str) -> TeamKey {
        TeamKey::from_bytes(s.as_bytes()).unwrap()
    }

    fn req(nonce: u64, at: u64) -> ControlRequest {
        ControlRequest {
            tag: REQUEST_TAG,
            nonce,
            sent_unix_ms: at,
            command: ControlCommand::Switch {
                formation: "2-4-4".into(),
            },
        }
    }

    #[test]
    fn requests_are_authenticated_fresh_and_single_use() {
        let k = key("0123456789abcdef-control");
        let mut client = ControlSigner::new(team(), k.clone());
        let mut guard = RequestGuard::new(team(), k.clone());
        let now = 1_000_000_000;
        let b = client.seal_request(&req(7, now)).unwrap();
        assert_eq!(guard.open(&b, now + 5).unwrap().nonce, 7);
        // The same bytes again: a replay.
        assert!(guard.open(&b, now + 6).unwrap_err().contains("replayed"));
        // A stale one.
        let old = client
            .seal_request(&req(8, now - 2 * MAX_REQUEST_AGE_MS))
            .unwrap();
        assert!(guard.open(&old, now).unwrap_err().contains("ms away"));
        // Another key.
        let mut forger = ControlSigner::new(team(), key("not-the-team-key-at-all"));
        let f = forger.seal_request(&req(9, now)).unwrap();
        assert!(guard.open(&f, now).unwrap_err().contains("authentication"));
        // Another team's key expression.
        let mut other = ControlSigner::new(TeamName::new("Beta").unwrap(), k.clone());
        let o = other.seal_request(&req(10, now)).unwrap();
        assert!(guard.open(&o, now).unwrap_err().contains("team Beta"));
        // A reply is not a request.
        let r = client
            .seal_reply(&ControlReply {
                tag: REPLY_TAG,
                nonce: 11,
                outcome: ControlOutcome::Accepted(String::new()),
            })
            .unwrap();
        assert!(guard.open(&r, now).is_err());
        assert!(guard.open(b"junk", now).is_err());
    }

    #[test]
    fn a_reply_answers_only_its_request() {
        let k = key("0123456789abcdef-control");
        let mut coach = ControlSigner::new(team(), k.clone());
        let r = ControlReply {
            tag: REPLY_TAG,
            nonce: 42,
            outcome: ControlOutcome::Refused("bad.toml:3:1: version: why".into()),
        };
        let b = coach.seal_reply(&r).unwrap();
        assert_eq!(open_reply(&b, &k, &team(), 42), Ok(r));
        assert!(
            open_reply(&b, &k, &team(), 43)
                .unwrap_err()
                .contains("another request")
        );
        assert!(open_reply(&b, &key("some-other-team-key!"), &team(), 42).is_err());
    }

    #[test]
    fn a_control_envelope_is_not_team_traffic() {
        // A player's verifier refuses it on every key a TeamBus delivers.
        let k = key("0123456789abcdef-control");
        let mut client = ControlSigner::new(team(), k.clone());
        let b = client.seal_request(&req(1, unix_ms())).unwrap();
        let mut v = bus::verify::Verifier::new(team(), k, 100);
        for key in [
            "lockerroom/Alpha/agreement",
            "lockerroom/Alpha/formation",
            "lockerroom/Alpha/sync",
            "lockerroom/Alpha/coach/ball",
            "lockerroom/Alpha/player/7/ball",
        ] {
            assert!(v.verify(key, &b, None).is_err(), "accepted on {key}");
        }
    }

    #[test]
    fn timings_parse() {
        assert_eq!(PushTiming::parse("next"), Ok(PushTiming::NextSyncPoint));
        assert_eq!(PushTiming::parse("half-time"), Ok(PushTiming::HalfTime));
        assert!(PushTiming::parse("later").is_err());
    }
}
