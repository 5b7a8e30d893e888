//! The zenoh team bus: one session per node, authenticated and shaped.
//!
//! A [`TeamBus`] subscribes to `lockerroom/<team>/**` once, and every sample goes through
//! the same pipeline, on the caller's thread, when the caller asks for messages:
//!
//! ```text
//! zenoh callback --(bounded queue; overflow counted)--> Verifier (magic, version, HMAC,
//!   team and key, replay) --> payload decode (team messages) --> Shaper (receiver side:
//!   range, q, rate, latency) --> team inbox (Transport::receive) | control inbox
//!   (TeamBus::receive_control)
//! ```
//!
//! Publishing goes through the sender side of the same [`Shaper`] and is signed with the
//! team key on the caller's thread; the zenoh put itself happens on the session's
//! publishing thread (`crate::outbox`), in order. The coach serves the current
//! agreement from a queryable on `lockerroom/<team>/agreement`, each reply freshly signed, so a player that starts late
//! or restarts fetches it with [`TeamBus::fetch_agreement`]. The queryable is recovery
//! traffic between coach and player, as DESIGN.md prescribes, and is not shaped.
//!
//! zenoh needs a multi-thread tokio runtime: create the bus inside one.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use config::comms::MessageKind;
use serde::Serialize;
use serde::de::DeserializeOwned;
use zenoh::Wait;
use zenoh::sample::Locality;

use crate::auth::TeamKey;
use crate::counters::{Counters, DropReason};
use crate::envelope::{Envelope, decode_payload, encode_payload};
use crate::error::BusError;
use crate::keys::{Sender, TeamKeys, TeamName};
use crate::outbox::Outbox;
use crate::replay::DEFAULT_CYCLE_WINDOW;
use crate::say::{SayCodec, TeamMessage};
use crate::settings::BusConfig;
use crate::shaping::{Arriving, KindSet, Outgoing, Shaper, ShapingConfig};
use crate::transport::{Heard, Outcome, SendContext, Transport};
use crate::verify::{Rejection, Verifier, log_rejection};

/// How long [`TeamBus::fetch_agreement`] waits before asking again after a query
/// that ended without a reply.
pub const FETCH_RETRY: Duration = Duration::from_millis(50);

/// A message delivered to the agent, with the key it came on.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    /// The key expression.
    pub key: String,
    /// The authenticated envelope.
    pub envelope: Envelope,
}

impl Received {
    /// The payload as `T`.
    pub fn decode<T: DeserializeOwned>(&self) -> Result<T, BusError> {
        decode_payload(&self.envelope.payload)
    }
}

/// Options of a [`TeamBus`] beyond where and who.
#[derive(Debug, Clone)]
pub struct BusOptions {
    /// The shaping (from the agreement and the flags).
    pub shaping: ShapingConfig,
    /// The replay cycle window (see [`crate::replay`]).
    pub replay_cycle_window: u32,
    /// Samples buffered between the zenoh callback and the next poll; more are dropped
    /// and counted as overflow, so a flood can neither block zenoh nor grow memory.
    pub queue_capacity: usize,
    /// Deterministic delivery for a player in synch mode (see [`Lockstep`]): `None`
    /// delivers as messages arrive.
    pub lockstep: Option<LockstepOptions>,
}

/// Deterministic delivery: the teammates a player waits for and for how long. Every
/// batch a round waits for was sent before that round's `(think)` went out (each player
/// publishes before its `(done)`), so the wait is the batches' transit and the timeout
/// only bites when a teammate is gone or the bus is cut: it is long (2 s) so that a
/// loaded machine does not turn transit into loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LockstepOptions {
    /// The team's uniform numbers are 1..=players.
    pub players: u8,
    /// How long a round waits for the teammates' batches before it goes on without the
    /// missing ones (counted in [`LockstepStats::timeouts`]).
    pub timeout: Duration,
}

impl Default for LockstepOptions {
    fn default() -> Self {
        LockstepOptions {
            players: 11,
            timeout: Duration::from_secs(2),
        }
    }
}

/// What deterministic delivery has waited for so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LockstepStats {
    /// Rounds this node has published.
    pub rounds: u64,
    /// Rounds that went on without some teammate's batch.
    pub timeouts: u64,
    /// Teammate batches that came after their round had gone on (delivered then).
    pub late: u64,
}

/// One round's batch: the sealed envelopes of a player's in-play messages, with the keys
/// they would have gone on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Batch {
    round: u64,
    items: Vec<Sample>,
}

/// Deterministic delivery (issue: reproducible games). In synch mode every player
/// publishes exactly one batch per round (the `(think)` it answers), possibly empty,
/// before its `(done)`. A player thinks in round r only once it has every teammate's
/// batch of round r - 1, or after [`LockstepOptions::timeout`]; then it feeds them to its
/// receiver-side shaping in uniform-number order, so the shaping's seeded draws, and
/// what the agent hears, do not depend on which datagram came first. Rounds count
/// `(think)`s, not game cycles: the clock stands still before the kick-off while the
/// rounds go on. A teammate that timed out is not waited for again until it is heard
/// (a dead or restarted player costs one timeout, not one per round).
struct Lockstep {
    options: LockstepOptions,
    me: u8,
    round: u64,
    outbox: Vec<Sample>,
    /// Batches waiting for their round: round, then sender.
    inbox: BTreeMap<u64, BTreeMap<u8, Vec<Sample>>>,
    absent: BTreeSet<u8>,
    /// The last round handed to the shaping.
    released: Option<u64>,
    stats: LockstepStats,
}

impl BusOptions {
    /// Defaults around `shaping`: a 100-cycle replay window and 4096 queued samples.
    pub fn new(shaping: ShapingConfig) -> Self {
        BusOptions {
            shaping,
            replay_cycle_window: DEFAULT_CYCLE_WINDOW,
            queue_capacity: 4096,
            lockstep: None,
        }
    }
}

/// What a node stamps and signs its envelopes with; shared with the queryable callback.
struct Signer {
    key: TeamKey,
    team: TeamName,
    me: Sender,
    epoch: u64,
    seq: AtomicU64,
    ctx: Mutex<SendContext>,
}

impl Signer {
    fn context(&self) -> SendContext {
        match self.ctx.lock() {
            Ok(c) => *c,
            Err(p) => *p.into_inner(),
        }
    }

    fn seal(&self, kind: MessageKind, payload: Vec<u8>) -> Result<Vec<u8>, BusError> {
        let ctx = self.context();
        Envelope {
            team: self.team.clone(),
            sender: self.me,
            epoch: self.epoch,
            seq: self.seq.fetch_add(1, Ordering::Relaxed),
            cycle: ctx.cycle,
            play_mode: ctx.play_mode,
            kind,
            position: ctx.position,
            payload,
        }
        .seal(&self.key)
    }
}

enum Item {
    Team(Heard),
    Control(Received),
}

type Sample = (String, Vec<u8>);

/// One node's connection to its team's bus.
pub struct TeamBus {
    session: zenoh::Session,
    keys: TeamKeys,
    signer: Arc<Signer>,
    verifier: Verifier,
    shaper: Shaper<Item>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    rx: tokio::sync::mpsc::Receiver<Sample>,
    overflow: Arc<AtomicU64>,
    outbox: Outbox,
    team_inbox: VecDeque<Heard>,
    control_inbox: VecDeque<Received>,
    served: Arc<Mutex<Option<Vec<u8>>>>,
    serving: bool,
    lockstep: Option<Lockstep>,
}

impl TeamBus {
    /// Opens a zenoh session from `config` and joins `team`'s bus as `me`.
    pub async fn open(
        config: &BusConfig,
        team: TeamName,
        me: Sender,
        key: TeamKey,
        options: BusOptions,
    ) -> Result<TeamBus, BusError> {
        let session = zenoh::open(config.to_zenoh()?)
            .await
            .map_err(BusError::zenoh)?;
        Self::with_session(session, team, me, key, options).await
    }

    /// Joins `team`'s bus as `me` over an existing session.
    pub async fn with_session(
        session: zenoh::Session,
        team: TeamName,
        me: Sender,
        key: TeamKey,
        options: BusOptions,
    ) -> Result<TeamBus, BusError> {
        let keys = TeamKeys::new(team.clone());
        let (tx, rx) = tokio::sync::mpsc::channel::<Sample>(options.queue_capacity.max(1));
        let overflow = Arc::new(AtomicU64::new(0));
        let ov = overflow.clone();
        let subscriber = session
            .declare_subscriber(keys.all())
            .allowed_origin(Locality::Remote)
            .callback(move |sample| {
                let key = sample.key_expr().as_str().to_owned();
                let bytes = sample.payload().to_bytes().into_owned();
                if tx.try_send((key, bytes)).is_err() {
                    ov.fetch_add(1, Ordering::Relaxed);
                }
            })
            .await
            .map_err(BusError::zenoh)?;
        let epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis() as u64);
        let signer = Arc::new(Signer {
            key: key.clone(),
            team: team.clone(),
            me,
            epoch,
            seq: AtomicU64::new(0),
            ctx: Mutex::new(SendContext::default()),
        });
        tracing::info!(team = %team, sender = %me, epoch, "joined the team bus");
        let outbox = Outbox::start(session.clone())
            .map_err(|e| BusError::Zenoh(format!("cannot start the publishing thread: {e}")))?;
        // A player's in-play publishers are declared now, on the publishing thread,
        // not at the first message of each kind in the middle of play.
        if let Sender::Player(_) = me {
            for kind in MessageKind::ALL {
                let lockstep_batch = kind == MessageKind::Batch && options.lockstep.is_some();
                if KindSet::SAY.contains(kind) || lockstep_batch {
                    outbox.declare(keys.for_message(me, kind), kind);
                }
            }
        }
        Ok(TeamBus {
            verifier: Verifier::new(team, key, options.replay_cycle_window),
            shaper: Shaper::new(options.shaping, me),
            session,
            keys,
            signer,
            _subscriber: subscriber,
            rx,
            overflow,
            outbox,
            team_inbox: VecDeque::new(),
            control_inbox: VecDeque::new(),
            served: Arc::new(Mutex::new(None)),
            serving: false,
            lockstep: match (options.lockstep, me) {
                (Some(options), Sender::Player(u)) => Some(Lockstep {
                    options,
                    me: u.get(),
                    round: 0,
                    outbox: Vec::new(),
                    inbox: BTreeMap::new(),
                    absent: BTreeSet::new(),
                    released: None,
                    stats: LockstepStats::default(),
                }),
                _ => None,
            },
        })
    }

    /// The zenoh session (to declare more, or to share it).
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// The team's keys.
    pub fn keys(&self) -> &TeamKeys {
        &self.keys
    }

    /// Who this node is.
    pub fn me(&self) -> Sender {
        self.signer.me
    }

    /// Sets the cycle, play mode and position stamped on what this node sends, and used
    /// for the range limit on what it receives. Call it every cycle.
    pub fn set_context(&mut self, ctx: SendContext) {
        self.shaper.handle_tick(ctx.cycle, ctx.play_mode);
        self.shaper.set_position(ctx.position);
        match self.signer.ctx.lock() {
            Ok(mut c) => *c = ctx,
            Err(p) => *p.into_inner() = ctx,
        }
    }

    /// Follows the `stoppages_are_sync_points` flag of the agreement now in force (the
    /// coach when it publishes a new one, a player when it adopts one at a kick-off).
    pub fn set_stoppages_are_sync_points(&mut self, yes: bool) {
        self.shaper.set_stoppages_are_sync_points(yes);
    }

    /// The context last set.
    pub fn context(&self) -> SendContext {
        self.signer.context()
    }

    /// This node's counters; overflow of the receive queue is counted as received and
    /// dropped.
    pub fn counters(&self) -> Counters {
        let mut c = *self.shaper.counters();
        let ov = self.overflow.load(Ordering::Relaxed);
        c.received += ov;
        c.receive_dropped.overflow += ov;
        c
    }

    /// Publishes `payload` as a message of `kind`, through the sender-side shaping (its
    /// size is its encoded length in bytes). Team messages go through
    /// [`Transport::publish`] instead, which sizes them in say characters.
    pub fn publish<T: Serialize + ?Sized>(
        &mut self,
        kind: MessageKind,
        payload: &T,
    ) -> Result<Outcome, BusError> {
        let bytes = encode_payload(payload)?;
        let size = bytes.len();
        self.publish_encoded(kind, bytes, size)
    }

    fn publish_encoded(
        &mut self,
        kind: MessageKind,
        payload: Vec<u8>,
        size: usize,
    ) -> Result<Outcome, BusError> {
        let ctx = self.context();
        let out = Outgoing {
            kind,
            cycle: ctx.cycle,
            play_mode: ctx.play_mode,
            size,
        };
        if let Err(r) = self.shaper.handle_send(&out) {
            return Ok(Outcome::Dropped(r));
        }
        let key = self.keys.for_message(self.signer.me, kind);
        let bytes = self.signer.seal(kind, payload)?;
        match self.lockstep.as_mut() {
            Some(l) if KindSet::SAY.contains(kind) => l.outbox.push((key, bytes)),
            _ => self.put(key, bytes, kind),
        }
        Ok(Outcome::Sent)
    }

    /// Deterministic delivery: ends this node's round by publishing its batch (what it
    /// sent since the last one, possibly nothing). Call it once per `(think)`, before
    /// the `(done)`. Without lockstep it does nothing.
    pub fn end_round(&mut self) -> Result<(), BusError> {
        let Some(l) = self.lockstep.as_mut() else {
            return Ok(());
        };
        let batch = Batch {
            round: l.round,
            items: std::mem::take(&mut l.outbox),
        };
        l.round += 1;
        l.stats.rounds = l.round;
        let key = self.keys.for_message(self.signer.me, MessageKind::Batch);
        let bytes = self
            .signer
            .seal(MessageKind::Batch, encode_payload(&batch)?)?;
        self.put(key, bytes, MessageKind::Batch);
        Ok(())
    }

    /// Deterministic delivery: waits until every teammate's batch of the previous round
    /// is in (or the timeout), then hands them to the receiver-side shaping in
    /// uniform-number order, as arrived at cycle `now`. Call it at the start of each
    /// round, before [`Transport::receive`]. Without lockstep it returns at once.
    pub async fn begin_round(&mut self, now: u32) {
        let Some(round) = self.lockstep.as_ref().and_then(|l| l.round.checked_sub(1)) else {
            // Round 0 has nothing before it (or no lockstep).
            return;
        };
        let timeout = self
            .lockstep
            .as_ref()
            .map_or(Duration::ZERO, |l| l.options.timeout);
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            self.pump_lockstep(now);
            if self.round_complete(round) {
                break;
            }
            match tokio::time::timeout_at(deadline, self.rx.recv()).await {
                Ok(Some((key, bytes))) => self.take_in(key, bytes, now),
                Ok(None) => break,
                Err(_) => {
                    if let Some(l) = self.lockstep.as_mut() {
                        l.stats.timeouts += 1;
                        let heard: BTreeSet<u8> = l
                            .inbox
                            .get(&round)
                            .map(|m| m.keys().copied().collect())
                            .unwrap_or_default();
                        for u in 1..=l.options.players {
                            if u != l.me && !heard.contains(&u) {
                                l.absent.insert(u);
                            }
                        }
                        tracing::debug!(round, absent = ?l.absent, "lockstep round timed out");
                    }
                    break;
                }
            }
        }
        // Every batch up to this round, in round and uniform-number order.
        let Some(l) = self.lockstep.as_mut() else {
            return;
        };
        l.released = Some(round);
        let later = l.inbox.split_off(&(round + 1));
        let ready = std::mem::replace(&mut l.inbox, later);
        for (_, by_sender) in ready {
            for (_, items) in by_sender {
                for (key, bytes) in items {
                    self.ingest(key, bytes, now);
                }
            }
        }
    }

    /// Deterministic delivery's counts so far (`None` without lockstep).
    pub fn lockstep_stats(&self) -> Option<LockstepStats> {
        self.lockstep.as_ref().map(|l| l.stats)
    }

    fn round_complete(&self, round: u64) -> bool {
        let Some(l) = self.lockstep.as_ref() else {
            return true;
        };
        let heard = l.inbox.get(&round);
        (1..=l.options.players).all(|u| {
            u == l.me || l.absent.contains(&u) || heard.is_some_and(|m| m.contains_key(&u))
        })
    }

    fn pump_lockstep(&mut self, now: u32) {
        while let Ok((key, bytes)) = self.rx.try_recv() {
            self.take_in(key, bytes, now);
        }
    }

    /// A sample under lockstep: a teammate's batch is kept for its round; anything else
    /// takes the usual way in.
    fn take_in(&mut self, key: String, bytes: Vec<u8>, now: u32) {
        if self.lockstep.is_none() || !key.ends_with("/batch") {
            self.ingest(key, bytes, now);
            return;
        }
        // The batch itself is signed and replay-checked like any envelope; its items
        // are checked again, one by one, when they are delivered.
        let env = match self.verifier.verify(&key, &bytes, None) {
            Ok(env) => env,
            Err(r) => {
                self.shaper.counters_mut().received += 1;
                self.refuse(&key, r);
                return;
            }
        };
        let (Sender::Player(from), MessageKind::Batch) = (env.sender, env.kind) else {
            return;
        };
        if env.sender == self.signer.me {
            return;
        }
        let batch = match decode_payload::<Batch>(&env.payload) {
            Ok(b) => b,
            Err(e) => {
                self.shaper.counters_mut().received += 1;
                let detail = e.to_string();
                self.refuse(
                    &key,
                    Rejection {
                        reason: DropReason::DecodeError,
                        detail,
                    },
                );
                return;
            }
        };
        let Some(l) = self.lockstep.as_mut() else {
            return;
        };
        let from = from.get();
        // Heard again: waited for from the next round on.
        l.absent.remove(&from);
        if l.released.is_some_and(|r| batch.round <= r) {
            // Its round has gone on without it: deliver it now.
            l.stats.late += 1;
            for (key, bytes) in batch.items {
                self.ingest(key, bytes, now);
            }
            return;
        }
        l.inbox
            .entry(batch.round)
            .or_default()
            .insert(from, batch.items);
    }

    /// Publishes telemetry on `lockerroom/<team>/telemetry/<me>/<topic>`. Telemetry is
    /// for tools and experiments, not for teammates: it is not shaped and a [`TeamBus`]
    /// never delivers it.
    pub fn publish_telemetry<T: Serialize + ?Sized>(
        &mut self,
        topic: &str,
        payload: &T,
    ) -> Result<(), BusError> {
        let key = self.keys.telemetry(self.signer.me, topic)?;
        let bytes = self
            .signer
            .seal(MessageKind::Telemetry, encode_payload(payload)?)?;
        self.put(key, bytes, MessageKind::Telemetry);
        Ok(())
    }

    /// Hands a sealed envelope to the publishing thread (see [`crate::outbox`]): the
    /// caller never waits for zenoh.
    fn put(&mut self, key: String, bytes: Vec<u8>, kind: MessageKind) {
        self.outbox.put(key, bytes, kind);
    }

    /// Waits, without blocking the caller's thread, until everything published so far
    /// is in zenoh's hands. Deterministic delivery calls it between
    /// [`TeamBus::end_round`] and the `(done)`.
    pub async fn flush(&self) {
        self.outbox.flush().await;
    }

    /// Puts and declarations that failed on the publishing thread so far (each logged).
    pub fn publish_failures(&self) -> u64 {
        self.outbox.failed()
    }

    /// Publishes `agreement` and serves it from the queryable from now on (the coach).
    pub fn serve_agreement<T: Serialize + ?Sized>(
        &mut self,
        agreement: &T,
    ) -> Result<Outcome, BusError> {
        let payload = encode_payload(agreement)?;
        match self.served.lock() {
            Ok(mut s) => *s = Some(payload.clone()),
            Err(p) => *p.into_inner() = Some(payload.clone()),
        }
        if !self.serving {
            let signer = self.signer.clone();
            let served = self.served.clone();
            let key = self.keys.agreement();
            let reply_key = key.clone();
            let answer: crate::outbox::Answer = Arc::new(move |query: &zenoh::query::Query| {
                let payload = match served.lock() {
                    Ok(s) => s.clone(),
                    Err(p) => p.into_inner().clone(),
                };
                let Some(payload) = payload else { return };
                let sent = signer.seal(MessageKind::Agreement, payload).and_then(|b| {
                    query
                        .reply(reply_key.clone(), b)
                        .wait()
                        .map_err(BusError::zenoh)
                });
                if let Err(e) = sent {
                    tracing::warn!(error = %e, "could not answer an agreement query");
                }
            });
            // Declared on the publishing thread, before the agreement's put below.
            self.outbox.queryable(key, answer);
            self.serving = true;
        }
        let size = payload.len();
        self.publish_encoded(MessageKind::Agreement, payload, size)
    }

    /// Asks the coach's queryable for the current agreement, waiting up to `timeout`.
    /// The reply is authenticated like any message; `None` if no valid reply came.
    ///
    /// A query that the router cannot route yet (the coach's queryable declared but its
    /// declaration not yet at the router) ends at once with no reply; it is asked again
    /// every [`FETCH_RETRY`] until `timeout` has passed. Without this a player joining
    /// a moment after the coach went without the agreement (`bus/tests/outbox.rs`
    /// failed so once in a full test run; 100 runs pass since).
    pub async fn fetch_agreement(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<Received>, BusError> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            if let Some(r) = self.fetch_agreement_once(left).await? {
                return Ok(Some(r));
            }
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            if left.is_zero() {
                return Ok(None);
            }
            tokio::time::sleep(left.min(FETCH_RETRY)).await;
        }
    }

    /// One query for the agreement, its valid reply if one came within `timeout`.
    async fn fetch_agreement_once(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<Received>, BusError> {
        let key = self.keys.agreement();
        let replies = self
            .session
            .get(key.as_str())
            .timeout(timeout.max(Duration::from_millis(1)))
            .await
            .map_err(BusError::zenoh)?;
        let now = self.context().cycle;
        while let Ok(reply) = replies.recv_async().await {
            let sample = match reply.result() {
                Ok(s) => s,
                Err(e) => {
                    tracing::debug!(error = ?e, "agreement query error reply");
                    continue;
                }
            };
            let k = sample.key_expr().as_str().to_owned();
            let bytes = sample.payload().to_bytes();
            self.shaper.counters_mut().received += 1;
            match self.verifier.verify(&k, &bytes, Some(now)) {
                Ok(env) if env.kind == MessageKind::Agreement => {
                    self.shaper.counters_mut().delivered += 1;
                    return Ok(Some(Received {
                        key: k,
                        envelope: env,
                    }));
                }
                Ok(env) => self.refuse(
                    &k,
                    Rejection {
                        reason: DropReason::AuthFailure,
                        detail: format!("a {} reply to an agreement query", env.kind.as_str()),
                    },
                ),
                Err(r) => self.refuse(&k, r),
            }
        }
        Ok(None)
    }

    fn refuse(&mut self, key: &str, r: Rejection) {
        let c = self.shaper.counters_mut();
        let n = c.receive_dropped.add(r.reason);
        log_rejection(key, &r, n);
    }

    /// Waits until a subscriber of another node matches this team's keys, so that what
    /// is published next is not lost to a connection still being set up. `false` on
    /// timeout.
    pub async fn wait_for_subscribers(&self, timeout: Duration) -> Result<bool, BusError> {
        let probe = self
            .session
            .declare_publisher(self.keys.sync())
            .allowed_destination(Locality::Remote)
            .await
            .map_err(BusError::zenoh)?;
        let listener = probe.matching_listener().await.map_err(BusError::zenoh)?;
        if probe
            .matching_status()
            .await
            .map_err(BusError::zenoh)?
            .matching()
        {
            return Ok(true);
        }
        let wait = async {
            while let Ok(s) = listener.recv_async().await {
                if s.matching() {
                    return true;
                }
            }
            false
        };
        Ok(tokio::time::timeout(timeout, wait).await.unwrap_or(false))
    }

    /// Waits up to `timeout` for at least one sample from the network and takes in all
    /// that are queued. `false` on timeout. For loops that block on the bus (benchmarks,
    /// tools); an agent polls once per cycle instead.
    pub async fn wait_incoming(&mut self, timeout: Duration) -> bool {
        match tokio::time::timeout(timeout, self.rx.recv()).await {
            Ok(Some((key, bytes))) => {
                let now = self.context().cycle;
                self.ingest(key, bytes, now);
                self.pump(now);
                true
            }
            _ => false,
        }
    }

    /// The sync-point and coach messages (agreement, formation, sync) deliverable at
    /// `cycle`.
    pub fn receive_control(&mut self, cycle: u32) -> Vec<Received> {
        self.pump_until(cycle);
        self.control_inbox.drain(..).collect()
    }

    fn pump_until(&mut self, cycle: u32) {
        self.pump(cycle);
        while let Some(a) = self.shaper.poll_deliver(cycle) {
            match a.message {
                Item::Team(h) => self.team_inbox.push_back(h),
                Item::Control(r) => self.control_inbox.push_back(r),
            }
        }
    }

    /// Takes in everything queued, as arrived at cycle `now`.
    fn pump(&mut self, now: u32) {
        while let Ok((key, bytes)) = self.rx.try_recv() {
            self.take_in(key, bytes, now);
        }
    }

    fn ingest(&mut self, key: String, bytes: Vec<u8>, now: u32) {
        if self.keys.is_telemetry(&key) {
            return;
        }
        let env = match self.verifier.verify(&key, &bytes, Some(now)) {
            Ok(env) => env,
            Err(r) => {
                self.shaper.counters_mut().received += 1;
                self.refuse(&key, r);
                return;
            }
        };
        if env.sender == self.signer.me && env.epoch == self.signer.epoch {
            return; // our own message, looped back
        }
        let item = if KindSet::SAY.contains(env.kind) {
            match decode_payload::<TeamMessage>(&env.payload) {
                Ok(m) if m.kind() == env.kind => Item::Team(Heard {
                    from: env.sender,
                    sent_cycle: env.cycle,
                    position: env.position,
                    message: m,
                }),
                other => {
                    self.shaper.counters_mut().received += 1;
                    let detail = match other {
                        Ok(m) => format!(
                            "a {} message on a {} key",
                            m.kind().as_str(),
                            env.kind.as_str()
                        ),
                        Err(e) => e.to_string(),
                    };
                    let r = Rejection {
                        reason: DropReason::DecodeError,
                        detail,
                    };
                    self.refuse(&key, r);
                    return;
                }
            }
        } else {
            Item::Control(Received {
                key: key.clone(),
                envelope: env.clone(),
            })
        };
        let arriving = Arriving {
            from: env.sender,
            kind: env.kind,
            cycle: env.cycle,
            play_mode: env.play_mode,
            position: env.position,
            message: item,
        };
        if let Err(r) = self.shaper.handle_receive(now, arriving) {
            tracing::trace!(key, reason = ?r, "shaped out");
        }
    }

    /// Closes the session, once everything published has been handed to zenoh.
    pub async fn close(mut self) -> Result<(), BusError> {
        self.outbox.close().await;
        self.session.close().await.map_err(BusError::zenoh)
    }
}

impl Transport for TeamBus {
    fn publish(&mut self, msg: &TeamMessage, ctx: &SendContext) -> Result<Outcome, BusError> {
        self.set_context(*ctx);
        let payload = encode_payload(msg)?;
        // Sized in say characters, so the rcss profile's `say_msg_size` means the same
        // over zenoh as over rcssserver.
        let size = SayCodec::encoded_len(msg).unwrap_or(payload.len());
        self.publish_encoded(msg.kind(), payload, size)
    }

    fn receive(&mut self, cycle: u32) -> Vec<Heard> {
        self.pump_until(cycle);
        self.team_inbox.drain(..).collect()
    }

    fn counters(&self) -> Counters {
        TeamBus::counters(self)
    }
}
