//! The sans-io protocol layer: datagrams in, datagrams out, no sockets, no clock.
//!
//! [`Session::handle`] takes a datagram with the socket it arrived on ([`Port`]) and
//! its source address; [`Session::advance`] runs rcssserver's timer
//! ([`crate::percept::view::Timer`]) until the next `(think)` (synch mode) or for one
//! 10 ms quantum (real time); [`Session::poll_transmit`] hands out what to send. The
//! tokio shell in [`super::server`] only moves bytes, so every rule here is testable
//! without a network.
//!
//! rcssserver facts this follows (`stadium.cpp`, `player.cpp`, `coach.cpp`,
//! `initsender*.cpp`): the well-known ports (6000 player, 6001 trainer, 6002 online
//! coach) accept only `init`/`reconnect`; each client is then served from its own
//! socket and must send there; replies and error strings are rcssserver's; a player
//! datagram without its trailing NUL gets `(warning message_not_null_terminated)`.

use std::net::SocketAddr;

use bridge::ErrorKind;
use bridge::coach::CoachSay;
use bridge::command::{EarMode, TeamSel};
use bridge::compress;
use bridge::params::ServerParams;
use bridge::see::{See, SeeGlobal};
use bridge::server_msg::{CoachMsg, Code, Heard, OkReply};
use bridge::types::{PlayMode, RefereeMsg, Side};
use bridge::{CoachCommand, PlayerCommand, SenseBody, ServerMessage, TrainerCommand};
use compact_str::CompactString;

use super::engine::{Engine, EngineEvent, Observer, PlayerView, Sender};
use crate::percept::body::sense_body;
use crate::percept::freeform::{Budget, Limits};
use crate::percept::fullstate::{FsContext, FsPlayer, write_fullstate};
use crate::percept::global::see_global;
use crate::percept::hear::{self, AudioParams, Ear, Listener, Said};
use crate::percept::observe::Model;
use crate::percept::rng::Rng;
use crate::percept::see::{ObservationLengths, SeenPlayer, Viewer, VisualWorld, build_see};
use crate::percept::view::{Timer, TimerEvent, VisualCounter, send_interval, visible_angle_of};

/// Largest datagram accepted (rcssserver reads into 8 KiB buffers).
pub const MAX_DATAGRAM: usize = 8192;
/// Datagrams handled from one client per think round (per 10 ms quantum in real
/// time it is per cycle); the rest are dropped and counted.
pub const MAX_DATAGRAMS_PER_CYCLE: u32 = 64;
/// rcssserver waits at most this long for the `(done)`s of a cycle (ms).
pub const THINK_TIMEOUT_MS: u64 = 1250;
/// The think timeout of reproducible rounds ([`SessionConfig::ordered`]): a `(done)` that
/// comes late would be applied a round late and change the game, so a loaded machine
/// gets far longer to answer. Dead clients do not cost it: they are retired at once
/// (ECONNREFUSED, or the supervisor's `PlayerDown`).
pub const ORDERED_THINK_TIMEOUT_MS: u64 = 10_000;
/// A client that missed this many `(done)`s in a row is no longer waited for.
pub const MAX_MISSED_DONES: u32 = 20;
/// The `(think)` of the timer period an idle server waits at (see [`Session::advance`]).
pub const PARK_THINK_PHASE: i64 = 2;

/// rcssserver's sleep before each `(think)` while the time is 0 (stadium.cpp,
/// `doSendThink`).
pub const THINK_DELAY_AT_TIME_0_MS: u64 = 50;

/// rcssserver's sleep every 32nd `(think)` while monitors are connected (same place).
pub const MONITOR_THINK_DELAY_MS: u64 = 20;
/// Protocol versions with their own formats here; others are mapped into this range.
pub const MIN_VERSION: u32 = 15;
pub const MAX_VERSION: u32 = 19;

/// The socket a datagram arrived on or leaves from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Port {
    /// `server::port` (6000).
    Player,
    /// `server::coach_port` (6001), the trainer.
    Trainer,
    /// `server::olcoach_port` (6002).
    Coach,
    /// The dedicated socket of client number N (see [`Session::client_count`]).
    Client(usize),
}

/// Counters of what was refused or dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub received: u64,
    pub sent: u64,
    pub dropped_oversized: u64,
    pub dropped_unknown_source: u64,
    pub dropped_wrong_port: u64,
    pub dropped_flood: u64,
    pub dropped_garbage: u64,
    pub missed_dones: u64,
    /// Datagrams the socket layer could not send (filled in by the shell).
    pub send_errors: u64,
    /// Clients retired because their socket reported them gone (a dead process), or
    /// because the same player reconnected from elsewhere.
    pub retired_clients: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Player {
        side: Side,
        unum: u8,
    },
    Trainer,
    Coach {
        side: Side,
    },
    /// A monitor (`(dispinit ...)` on the player port).
    Monitor,
}

#[derive(Debug, Clone)]
struct Client {
    kind: Kind,
    addr: SocketAddr,
    version: u32,
    compression: Option<u32>,
    alive: bool,
    awaiting_done: bool,
    missed: u32,
    eye: bool,
    ear: bool,
    synch_see: bool,
    gaussian: bool,
    visual: VisualCounter,
    audio: Ear,
    clang: (i64, i64),
    freeform: Budget,
    datagrams_this_cycle: u32,
    /// What a monitor was sent last.
    monitor: crate::log::monitor::MonitorView,
}

/// One datagram to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transmit {
    pub from: Port,
    pub to: SocketAddr,
    start: usize,
    end: usize,
}

/// Session configuration.
#[derive(Debug, Clone, Copy, Default)]
pub struct SessionConfig {
    /// Seed for the percept noise (the simulation has its own).
    pub seed: u64,
    /// Take a `(reconnect ...)` during play_on too. rcssserver 19 refuses it there
    /// (`Stadium::parsePlayerInit`: `(error cannot_reconnect_while_playon)`), and so
    /// does this server unless asked: `lockerroom match`, which supervises its own
    /// players, asks, so a crashed player is back at once instead of at the next
    /// stoppage.
    pub reconnect_in_play_on: bool,
    /// Reproducible rounds (synch mode): what players, coaches and trainers send is
    /// held until the round's `(done)`s are in and then applied in a fixed order (the
    /// players by side and uniform number, then the coaches, then the trainer), not in
    /// the order the datagrams happened to arrive. rcssserver applies each command as
    /// it reads it, and commands such as kick and tackle draw from the one seeded RNG,
    /// so arrival order would decide the noise. Only a `(done)` is taken at once (it
    /// ends the round). Nothing changes for a client: in synch mode every command of a
    /// round is applied before the round's step either way.
    pub ordered: bool,
    /// Hold the first `(think)` until this many players and coaches (online coaches
    /// and trainers) are connected, so no one turns or moves before the others have
    /// arrived (`lockerroom match` and `experiment`). [`Session::open_gate`] lets the
    /// front end give up waiting.
    pub start_gate: Option<u32>,
}

/// What [`Session::advance`] stopped at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Advance {
    /// `(think)` went out; wait for every `(done)` (or [`THINK_TIMEOUT_MS`]).
    WaitDone,
    /// Nobody to wait for: wait for a datagram before going on.
    Idle,
    /// Real time: the quantum is done.
    Quantum,
    /// The match is over (`Event::GameOver`).
    GameOver,
}

/// The whole server's protocol state over an [`Engine`].
pub struct Session<E: Engine> {
    engine: E,
    cfg: SessionConfig,
    timer: Timer,
    synch: bool,
    clients: Vec<Client>,
    rng: Rng,
    stats: Stats,
    out_buf: Vec<u8>,
    out: Vec<Transmit>,
    out_pos: usize,
    scratch: Vec<u8>,
    events: Vec<TimerEvent>,
    engine_events: Vec<EngineEvent>,
    views: Vec<PlayerView>,
    seen: Vec<SeenPlayer>,
    said: Vec<Said>,
    to_deliver: Vec<Said>,
    trainer_said: Vec<String>,
    trainer_to_deliver: Vec<String>,
    see: See,
    global: SeeGlobal,
    sb: SenseBody,
    /// The engine's state changed since `views` was filled.
    views_stale: bool,
    game_over: bool,
    thinks: u64,
    /// How long the front end holds the latest `(think)` back (rcssserver's
    /// `Stadium::doSendThink` sleeps).
    think_delay_ms: u64,
    /// When play_on last started (rcssserver `Stadium::lastPlayOnStart`).
    play_on_start: Option<u32>,
    /// The play mode as of the last [`Session::flush_engine_events`].
    last_mode: PlayMode,
    /// Thinks since the last 20 ms monitor pause.
    monitor_wait_count: u32,
    observer: Option<Box<dyn Observer<E>>>,
    finished: bool,
    /// Datagrams held for the ordered release ([`SessionConfig::ordered`]).
    held: Vec<(usize, Vec<u8>)>,
    /// The first think waits for this many clients ([`SessionConfig::start_gate`]).
    gate: Option<u32>,
}

impl<E: Engine> Session<E> {
    pub fn new(engine: E, cfg: SessionConfig) -> Session<E> {
        let sp = engine.server_params().clone();
        let synch = sp.synch_mode;
        Session {
            timer: Timer::new(&sp, synch),
            synch,
            rng: Rng::new(cfg.seed ^ 0x5EE5_EE5E),
            engine,
            clients: Vec::new(),
            stats: Stats::default(),
            out_buf: Vec::with_capacity(1 << 16),
            out: Vec::with_capacity(128),
            out_pos: 0,
            scratch: Vec::with_capacity(8192),
            events: Vec::with_capacity(8),
            engine_events: Vec::new(),
            views: Vec::with_capacity(22),
            seen: Vec::with_capacity(22),
            said: Vec::new(),
            to_deliver: Vec::new(),
            trainer_said: Vec::new(),
            trainer_to_deliver: Vec::new(),
            see: See {
                time: 0,
                objects: Vec::with_capacity(80),
            },
            global: SeeGlobal {
                time: 0,
                objects: Vec::with_capacity(26),
            },
            sb: SenseBody::default(),
            views_stale: true,
            game_over: false,
            thinks: 0,
            think_delay_ms: 0,
            play_on_start: None,
            last_mode: PlayMode::BeforeKickOff,
            monitor_wait_count: 0,
            observer: None,
            finished: false,
            held: Vec::new(),
            gate: cfg.start_gate,
            cfg,
        }
    }

    /// Attach an [`Observer`] (game and text logs, a monitor); it is started at once.
    pub fn set_observer(&mut self, mut observer: Box<dyn Observer<E>>) {
        observer.start(&self.engine);
        self.observer = Some(observer);
    }

    /// The match is over or the server stops: let the observer close its logs.
    /// Idempotent.
    pub fn finish(&mut self) {
        if !self.finished {
            self.finished = true;
            if let Some(o) = self.observer.as_mut() {
                o.finish(&self.engine);
            }
        }
    }

    pub fn engine(&self) -> &E {
        &self.engine
    }
    pub fn stats(&self) -> Stats {
        self.stats
    }
    pub fn seed(&self) -> u64 {
        self.cfg.seed
    }
    /// Number of client slots (each has its own socket, [`Port::Client`]).
    pub fn client_count(&self) -> usize {
        self.clients.len()
    }

    /// The address client `i` spoke from (its dedicated socket is connected to it, as
    /// rcssserver's `RemoteClient` is, so a dead peer shows up as an error there).
    pub fn client_addr(&self, i: usize) -> Option<SocketAddr> {
        self.clients.get(i).map(|c| c.addr)
    }

    /// Is client `i` still served?
    pub fn client_alive(&self, i: usize) -> bool {
        self.clients.get(i).is_some_and(|c| c.alive)
    }

    fn team_side(&self, team: &str) -> Option<Side> {
        [Side::Left, Side::Right]
            .into_iter()
            .find(|s| self.engine.team_name(*s) == Some(team))
    }

    /// The live client of `team`'s player `unum` (`Some(unum)`) or online coach (`None`).
    fn live_client(&self, team: &str, unum: Option<u8>) -> Option<usize> {
        let side = self.team_side(team)?;
        let kind = match unum {
            Some(unum) => Kind::Player { side, unum },
            None => Kind::Coach { side },
        };
        self.clients.iter().position(|c| c.alive && c.kind == kind)
    }

    /// Is player `unum` of `team` served by a live client?
    pub fn player_connected(&self, team: &str, unum: u8) -> bool {
        self.live_client(team, Some(unum)).is_some()
    }

    /// The supervisor of `team` saw player `unum`'s process die: retire its client now,
    /// as [`Session::client_gone`] would once the socket reported it. A process killed
    /// in the middle of a think never answers it, and nothing is sent to it before the
    /// next think, so no ICMP error can say so; without this the think would wait its
    /// full timeout. Returns whether a live client was retired.
    pub fn player_down(&mut self, team: &str, unum: u8) -> bool {
        self.retire(team, Some(unum))
    }

    /// As [`Session::player_down`], for a team's online coach.
    pub fn coach_down(&mut self, team: &str) -> bool {
        self.retire(team, None)
    }

    fn retire(&mut self, team: &str, unum: Option<u8>) -> bool {
        match self.live_client(team, unum) {
            Some(i) => {
                self.client_gone(i);
                true
            }
            None => false,
        }
    }

    /// Client `i`'s socket reported its peer gone (ECONNREFUSED after the process
    /// died, or another hard error). rcssserver closes such a socket in
    /// `RemoteClient::recv`/`send`, and `Stadium::removeDisconnectedClients` then
    /// disables the player (`Player::disable`: parked off the field) and stops
    /// serving and waiting for it; coaches and the trainer lose their slot, so a
    /// restarted one can take it. The rest of the current think goes on without it.
    pub fn client_gone(&mut self, i: usize) {
        let Some(c) = self.clients.get_mut(i) else {
            return;
        };
        if !c.alive {
            return;
        }
        c.alive = false;
        c.awaiting_done = false;
        self.stats.retired_clients += 1;
        if let Kind::Player { side, unum } = c.kind {
            tracing::info!(
                side = side.as_str(),
                unum,
                "a client's socket reports it gone; retiring it"
            );
            self.engine.disconnect_player(side, unum);
        } else {
            tracing::info!(kind = ?c.kind, "a client's socket reports it gone; retiring it");
        }
        self.flush_engine_events();
    }
    pub fn is_game_over(&self) -> bool {
        self.game_over
    }
    /// How many `(think)` rounds went out.
    pub fn thinks(&self) -> u64 {
        self.thinks
    }

    /// How long the front end should wait before it sends the `(think)` that
    /// [`Session::advance`] just queued (synch mode). rcssserver's
    /// `Stadium::doSendThink` sleeps 50 ms while the time is still 0, so clients
    /// that connect over a few seconds get in before `connect_wait` (counted in
    /// steps) runs out; with monitors connected it also sleeps 20 ms every 32nd
    /// think. The session itself never reads the clock: it only says how long.
    pub fn think_delay(&self) -> std::time::Duration {
        std::time::Duration::from_millis(self.think_delay_ms)
    }

    /// The next datagram to send, if any: (from, to, bytes).
    pub fn poll_transmit(&mut self) -> Option<(Port, SocketAddr, &[u8])> {
        if self.out_pos >= self.out.len() {
            self.out.clear();
            self.out_buf.clear();
            self.out_pos = 0;
            return None;
        }
        let t = self.out[self.out_pos];
        self.out_pos += 1;
        self.stats.sent += 1;
        Some((t.from, t.to, &self.out_buf[t.start..t.end]))
    }

    // ---- output helpers ----

    /// Queue `msg` (already in `scratch`) for client `i`.
    fn push_scratch(&mut self, i: usize) {
        let c = &self.clients[i];
        if !c.alive {
            return;
        }
        let start = self.out_buf.len();
        self.scratch.push(0);
        match c.compression {
            Some(level) => {
                let z = compress::deflate(&self.scratch, level);
                self.out_buf.extend_from_slice(&z);
            }
            None => self.out_buf.extend_from_slice(&self.scratch),
        }
        self.out.push(Transmit {
            from: Port::Client(i),
            to: c.addr,
            start,
            end: self.out_buf.len(),
        });
    }

    fn send(&mut self, i: usize, msg: &ServerMessage) {
        self.scratch.clear();
        msg.encode_for(&mut self.scratch, self.clients[i].version);
        self.push_scratch(i);
    }

    fn send_raw(&mut self, i: usize, text: &[u8]) {
        self.scratch.clear();
        self.scratch.extend_from_slice(text);
        self.push_scratch(i);
    }

    /// Uncompressed, from a given port (handshake errors go out from the well-known
    /// port to an address that has no client yet).
    fn send_unbound(&mut self, from: Port, to: SocketAddr, msg: &ServerMessage) {
        let start = self.out_buf.len();
        msg.encode(&mut self.out_buf);
        self.out_buf.push(0);
        self.out.push(Transmit {
            from,
            to,
            start,
            end: self.out_buf.len(),
        });
    }

    fn error(&mut self, i: usize, code: &str) {
        self.send(i, &ServerMessage::Error(Code::new(code)));
    }

    fn send_params(&mut self, i: usize) {
        let sp = ServerMessage::ServerParam(Box::new(self.engine.server_params().clone()));
        self.send(i, &sp);
        let pp = ServerMessage::PlayerParam(Box::new(self.engine.player_params().clone()));
        self.send(i, &pp);
        for k in 0..self.engine.player_types().len() {
            let t = ServerMessage::PlayerType(Box::new(self.engine.player_types()[k].clone()));
            self.send(i, &t);
        }
    }

    // ---- input ----

    /// A datagram arrived on `port` from `from`.
    pub fn handle(&mut self, port: Port, from: SocketAddr, data: &[u8]) {
        self.stats.received += 1;
        self.views_stale = true;
        if data.len() > MAX_DATAGRAM {
            self.stats.dropped_oversized += 1;
            return;
        }
        match port {
            Port::Client(i) => {
                let Some(c) = self.clients.get_mut(i) else {
                    self.stats.dropped_wrong_port += 1;
                    return;
                };
                if c.addr != from || !c.alive {
                    if self.clients.iter().any(|c| c.addr == from && c.alive) {
                        self.stats.dropped_wrong_port += 1;
                    } else {
                        self.stats.dropped_unknown_source += 1;
                    }
                    return;
                }
                c.datagrams_this_cycle += 1;
                if c.datagrams_this_cycle > MAX_DATAGRAMS_PER_CYCLE {
                    self.stats.dropped_flood += 1;
                    return;
                }
                let inflated;
                let data = if c.compression.is_some() && data.first() == Some(&0x78) {
                    match compress::inflate(data) {
                        Ok(v) => {
                            inflated = v;
                            &inflated[..]
                        }
                        Err(_) => {
                            self.stats.dropped_garbage += 1;
                            return;
                        }
                    }
                } else {
                    data
                };
                let kind = c.kind;
                if self.cfg.ordered && self.synch && kind != Kind::Monitor {
                    if Self::has_done(kind, data) {
                        self.clients[i].awaiting_done = false;
                    }
                    self.held.push((i, data.to_vec()));
                    return;
                }
                self.client_datagram(i, kind, data);
            }
            well_known => self.handshake(well_known, from, data),
        }
        self.flush_engine_events();
    }

    /// Does this datagram end the client's round (`(done)`)? Only for the ordered
    /// release, which applies everything else later.
    fn has_done(kind: Kind, data: &[u8]) -> bool {
        match kind {
            Kind::Player { .. } => PlayerCommand::decode_prefix(data)
                .0
                .iter()
                .any(|c| matches!(c, PlayerCommand::Done)),
            Kind::Coach { .. } => CoachCommand::decode_all(data)
                .is_ok_and(|d| d.message.iter().any(|c| matches!(c, CoachCommand::Done))),
            Kind::Trainer => TrainerCommand::decode_all(data)
                .is_ok_and(|d| d.message.iter().any(|c| matches!(c, TrainerCommand::Done))),
            Kind::Monitor => false,
        }
    }

    /// Apply the held datagrams: the players by side and uniform number, then the
    /// coaches by side, then the trainer; each client's own in the order it sent them.
    fn release_held(&mut self) {
        if self.held.is_empty() {
            return;
        }
        let mut held = std::mem::take(&mut self.held);
        let key = |k: Kind| match k {
            Kind::Player { side, unum } => (0u8, side as u8, unum),
            Kind::Coach { side } => (1, side as u8, 0),
            Kind::Trainer => (2, 0, 0),
            Kind::Monitor => (3, 0, 0),
        };
        held.sort_by_key(|(i, _)| key(self.clients[*i].kind));
        for (i, data) in &held {
            // A client retired meanwhile (gone, or replaced by its reconnect) says
            // nothing more.
            if !self.clients[*i].alive {
                continue;
            }
            let kind = self.clients[*i].kind;
            self.client_datagram(*i, kind, data);
        }
        held.clear();
        // Keep the allocation for the next round.
        self.held = held;
        self.flush_engine_events();
    }

    /// Players and coaches (online coaches and trainers) connected now.
    fn gate_count(&self) -> u32 {
        self.clients
            .iter()
            .filter(|c| c.alive && c.kind != Kind::Monitor)
            .count() as u32
    }

    /// Is the first `(think)` still held for clients to come ([`SessionConfig::start_gate`])?
    pub fn gated(&self) -> bool {
        self.gate.is_some()
    }

    /// Stop waiting for the clients the start gate expects (the front end's timeout).
    pub fn open_gate(&mut self) {
        if let Some(n) = self.gate.take() {
            tracing::warn!(
                expected = n,
                connected = self.gate_count(),
                "starting without every expected client"
            );
        }
    }

    /// One client datagram, decompressed: logged, then decoded and applied.
    fn client_datagram(&mut self, i: usize, kind: Kind, data: &[u8]) {
        // rcssserver's text log has no monitor lines.
        if let Some(o) = self.observer.as_mut().filter(|_| kind != Kind::Monitor) {
            let team = |s| self.engine.team_name(s).unwrap_or("");
            let from = match kind {
                Kind::Player { side, unum } => Sender::Player {
                    team: team(side),
                    unum,
                },
                Kind::Trainer => Sender::Trainer,
                Kind::Coach { side } => Sender::OnlineCoach { team: team(side) },
                // Filtered out above.
                Kind::Monitor => Sender::Trainer,
            };
            o.received(&self.engine, from, data);
        }
        match kind {
            Kind::Player { side, unum } => self.player_datagram(i, side, unum, data),
            Kind::Trainer => self.trainer_datagram(i, data),
            Kind::Coach { side } => self.coach_datagram(i, side, data),
            Kind::Monitor => self.monitor_datagram(i, data),
        }
    }

    fn new_client(&mut self, kind: Kind, addr: SocketAddr, version: u32) -> usize {
        let hear_max = self.engine.server_params().hear_max;
        let c = Client {
            kind,
            addr,
            version,
            compression: None,
            alive: true,
            awaiting_done: false,
            missed: 0,
            eye: false,
            ear: false,
            synch_see: false,
            gaussian: false,
            visual: VisualCounter::default(),
            audio: Ear::new(hear_max),
            clang: (0, 0),
            freeform: Budget::default(),
            datagrams_this_cycle: 0,
            monitor: Default::default(),
        };
        self.clients.push(c);
        self.clients.len() - 1
    }

    /// The protocol version of an init (rcssserver's default is 3), if served.
    fn version_of(v: Option<f64>) -> Option<u32> {
        let v = v.unwrap_or(3.0);
        if !v.is_finite() || v < f64::from(MIN_VERSION) || v >= f64::from(MAX_VERSION + 1) {
            return None;
        }
        Some(v.floor() as u32)
    }

    fn handshake(&mut self, port: Port, from: SocketAddr, data: &[u8]) {
        match port {
            Port::Player if crate::log::monitor::parse_dispinit(data).is_some() => {
                self.monitor_init(from, data);
            }
            Port::Player => {
                let (cmds, _) = PlayerCommand::decode_prefix(data);
                match cmds.first() {
                    Some(PlayerCommand::Init {
                        team,
                        version,
                        goalie,
                    }) => {
                        if let Err(code) = check_team_name(team) {
                            self.send_unbound(port, from, &ServerMessage::Error(Code::new(code)));
                            return;
                        }
                        // rcssserver finds no sender for a version it does not know
                        // (`Player::setSenders`); here only 15..=19 have formats.
                        let Some(ver) = Self::version_of(*version) else {
                            self.send_unbound(
                                port,
                                from,
                                &ServerMessage::Error(Code::new(
                                    "no_more_player_or_goalie_or_illegal_client_version",
                                )),
                            );
                            return;
                        };
                        match self.engine.add_player(team, ver, *goalie) {
                            Ok((side, unum)) => {
                                let i = self.new_client(Kind::Player { side, unum }, from, ver);
                                let pm = self.engine.play_mode();
                                self.send(
                                    i,
                                    &ServerMessage::InitPlayer {
                                        side,
                                        unum,
                                        play_mode: pm,
                                    },
                                );
                                self.send_params(i);
                                if ver >= 18 {
                                    self.clients[i].synch_see = true;
                                    self.send(i, &ServerMessage::Ok(OkReply::SynchSee));
                                }
                            }
                            Err(code) => self.send_unbound(
                                port,
                                from,
                                &ServerMessage::Error(Code::new(&code)),
                            ),
                        }
                    }
                    Some(PlayerCommand::Reconnect { team, unum }) => {
                        if self.engine.play_mode() == PlayMode::PlayOn
                            && !self.cfg.reconnect_in_play_on
                        {
                            self.send_unbound(
                                port,
                                from,
                                &ServerMessage::Error(Code::new("cannot_reconnect_while_playon")),
                            );
                            return;
                        }
                        match self.engine.reconnect_player(team, *unum) {
                            Ok((side, unum)) => {
                                // rcssserver reuses the player's one client object: the
                                // entry of the process that died (or of the address the
                                // player had) stops being served and waited for.
                                for c in &mut self.clients {
                                    if c.alive && c.kind == (Kind::Player { side, unum }) {
                                        c.alive = false;
                                        self.stats.retired_clients += 1;
                                    }
                                }
                                let ver = self
                                    .engine
                                    .player_version(side, unum)
                                    .unwrap_or(MAX_VERSION)
                                    .clamp(MIN_VERSION, MAX_VERSION);
                                let i = self.new_client(Kind::Player { side, unum }, from, ver);
                                let pm = self.engine.play_mode();
                                self.send(
                                    i,
                                    &ServerMessage::Reconnect {
                                        side,
                                        play_mode: pm,
                                    },
                                );
                                self.send_params(i);
                                self.clients[i].synch_see = ver >= 18;
                            }
                            Err(code) => self.send_unbound(
                                port,
                                from,
                                &ServerMessage::Error(Code::new(&code)),
                            ),
                        }
                    }
                    _ => self.stats.dropped_unknown_source += 1,
                }
            }
            Port::Trainer => match TrainerCommand::decode_all(data).map(|d| d.message) {
                Ok(v) if matches!(v.first(), Some(TrainerCommand::Init { .. })) => {
                    let TrainerCommand::Init { version } = &v[0] else {
                        return;
                    };
                    let sp = self.engine.server_params();
                    if !(sp.coach || sp.coach_w_referee) {
                        self.send_unbound(
                            port,
                            from,
                            &ServerMessage::Error(Code::new(
                                Code::CONNECTED_OFFLINE_COACH_WITHOUT_COACH_MODE,
                            )),
                        );
                        return;
                    }
                    if self
                        .clients
                        .iter()
                        .any(|c| c.alive && c.kind == Kind::Trainer)
                    {
                        self.send_unbound(
                            port,
                            from,
                            &ServerMessage::Error(Code::new("no_more_offline_coach")),
                        );
                        return;
                    }
                    let ver = Self::version_of(*version).unwrap_or(MAX_VERSION);
                    let i = self.new_client(Kind::Trainer, from, ver);
                    self.send(i, &ServerMessage::InitTrainer);
                    self.send_params(i);
                }
                _ => self.stats.dropped_unknown_source += 1,
            },
            Port::Coach => match CoachCommand::decode_all(data).map(|d| d.message) {
                Ok(v) if matches!(v.first(), Some(CoachCommand::Init { .. })) => {
                    let CoachCommand::Init { team, version } = &v[0] else {
                        return;
                    };
                    let side = [Side::Left, Side::Right]
                        .into_iter()
                        .find(|&s| self.engine.team_name(s) == Some(team.as_str()));
                    let taken = |s: Side, cl: &[Client]| {
                        cl.iter()
                            .any(|c| c.alive && c.kind == Kind::Coach { side: s })
                    };
                    match side {
                        Some(s) if !taken(s, &self.clients) => {
                            let ver = Self::version_of(*version).unwrap_or(MAX_VERSION);
                            let i = self.new_client(Kind::Coach { side: s }, from, ver);
                            self.send(i, &ServerMessage::InitCoach { side: s });
                            self.send_params(i);
                        }
                        _ => self.send_unbound(
                            port,
                            from,
                            &ServerMessage::Error(Code::new(
                                Code::NO_SUCH_TEAM_OR_ALREADY_HAVE_COACH,
                            )),
                        ),
                    }
                }
                _ => self.stats.dropped_unknown_source += 1,
            },
            Port::Client(_) => {}
        }
    }

    fn player_datagram(&mut self, i: usize, side: Side, unum: u8, data: &[u8]) {
        let nul_terminated = data.last() == Some(&0);
        if !nul_terminated {
            self.send(
                i,
                &ServerMessage::Warning(Code::new(Code::MESSAGE_NOT_NULL_TERMINATED)),
            );
        }
        let (cmds, err) = PlayerCommand::decode_prefix(data);
        for cmd in &cmds {
            self.player_command(i, side, unum, cmd);
            if !self.clients[i].alive {
                return;
            }
        }
        if err.is_some() {
            self.error(i, Code::ILLEGAL_COMMAND_FORM);
        }
    }

    fn player_command(&mut self, i: usize, side: Side, unum: u8, cmd: &PlayerCommand) {
        match cmd {
            PlayerCommand::Init { .. } | PlayerCommand::Reconnect { .. } => {
                self.error(i, Code::ILLEGAL_COMMAND_FORM)
            }
            PlayerCommand::Done => {
                let c = &mut self.clients[i];
                c.awaiting_done = false;
                c.missed = 0;
            }
            PlayerCommand::SenseBody => self.send_sense_body(i),
            PlayerCommand::Score => {
                let (l, r) = self.engine.score();
                let (ours, theirs) = if side == Side::Left { (l, r) } else { (r, l) };
                let t = self.engine.time();
                self.send(
                    i,
                    &ServerMessage::Score {
                        time: t,
                        ours,
                        theirs,
                    },
                );
            }
            PlayerCommand::SynchSee => {
                self.clients[i].synch_see = true;
                let r = self.engine.player_command(side, unum, cmd);
                self.send(i, &r.unwrap_or(ServerMessage::Ok(OkReply::SynchSee)));
            }
            PlayerCommand::GaussianSee => {
                self.clients[i].gaussian = true;
                self.send(i, &ServerMessage::Ok(OkReply::GaussianSee));
            }
            PlayerCommand::Clang { min, max } => {
                self.clients[i].clang = (*min, *max);
                let (min32, max32) = (
                    u32::try_from(*min).unwrap_or(0),
                    u32::try_from(*max).unwrap_or(0),
                );
                self.send(
                    i,
                    &ServerMessage::Ok(OkReply::Clang {
                        min: min32,
                        max: max32,
                    }),
                );
                let team = CompactString::from(self.engine.team_name(side).unwrap_or(""));
                // rcssserver names the player by its short name, `goalie` included.
                let (_, goalie) = self.player_pos_goalie(side, unum);
                let msg = ServerMessage::ClangVersion {
                    team,
                    unum,
                    goalie,
                    min: min32,
                    max: max32,
                };
                for j in 0..self.clients.len() {
                    if self.clients[j].kind == (Kind::Coach { side }) {
                        self.send(j, &msg);
                    }
                }
            }
            PlayerCommand::Ear { on, team, mode } => {
                let a = &mut self.clients[i].audio;
                let which: &[usize] = match team {
                    None => &[0, 1],
                    Some(TeamSel::Our) => &[0],
                    Some(TeamSel::Opp) => &[1],
                    Some(TeamSel::Left) => {
                        if side == Side::Left {
                            &[0]
                        } else {
                            &[1]
                        }
                    }
                    Some(TeamSel::Right) => {
                        if side == Side::Right {
                            &[0]
                        } else {
                            &[1]
                        }
                    }
                    Some(TeamSel::Name(_)) => &[0, 1],
                };
                for &w in which {
                    match mode {
                        None => {
                            a.complete[w] = *on;
                            a.partial[w] = *on;
                        }
                        Some(EarMode::Complete) => a.complete[w] = *on,
                        Some(EarMode::Partial) => a.partial[w] = *on,
                    }
                }
            }
            PlayerCommand::Compression(level) => {
                if (1..=9).contains(level) {
                    self.send(i, &ServerMessage::Ok(OkReply::Compression(*level as i32)));
                    self.clients[i].compression = Some(*level as u32);
                } else if *level <= 0 {
                    self.send(i, &ServerMessage::Ok(OkReply::Compression(*level as i32)));
                    self.clients[i].compression = None;
                }
            }
            PlayerCommand::Bye => {
                let _ = self.engine.player_command(side, unum, cmd);
                self.engine.disconnect_player(side, unum);
                self.clients[i].alive = false;
            }
            PlayerCommand::Say { msg, .. } => {
                let max = self.engine.server_params().say_msg_size.max(0) as usize;
                if msg.len() > max {
                    return;
                }
                let reply = self.engine.player_command(side, unum, cmd);
                let (pos, goalie) = self.player_pos_goalie(side, unum);
                self.said.push(Said {
                    side,
                    unum,
                    pos,
                    msg: msg.clone(),
                });
                // rcssserver sends a player's say to the online coaches and to a
                // trainer with `(ear on)` at once, stamped with the current time
                // (players hear it with the next sense_body).
                let team = CompactString::from(self.engine.team_name(side).unwrap_or(""));
                let heard = ServerMessage::Hear {
                    time: self.engine.time(),
                    heard: Heard::Player {
                        team,
                        unum,
                        goalie,
                        msg: msg.clone(),
                    },
                };
                for j in 0..self.clients.len() {
                    let c = &self.clients[j];
                    let hears = c.alive
                        && match c.kind {
                            Kind::Trainer => c.ear,
                            Kind::Coach { .. } => true,
                            _ => false,
                        };
                    if hears {
                        self.send(j, &heard);
                    }
                }
                if let Some(r) = reply {
                    self.send(i, &r);
                }
            }
            PlayerCommand::AttentionTo(t) => {
                let target = t.as_ref().and_then(|(team, u)| {
                    let s = match team {
                        TeamSel::Our => side,
                        TeamSel::Opp => side.opposite(),
                        TeamSel::Left => Side::Left,
                        TeamSel::Right => Side::Right,
                        TeamSel::Name(n) => {
                            if self.engine.team_name(side) == Some(n.as_str()) {
                                side
                            } else {
                                side.opposite()
                            }
                        }
                    };
                    u8::try_from(*u).ok().map(|u| (s, u))
                });
                self.clients[i].audio.attention = target;
                if let Some(r) = self.engine.player_command(side, unum, cmd) {
                    self.send(i, &r);
                }
            }
            _ => {
                if let Some(r) = self.engine.player_command(side, unum, cmd) {
                    self.send(i, &r);
                }
            }
        }
    }

    /// Read the players from the engine unless nothing changed since the last read.
    fn refresh_views(&mut self) {
        if self.views_stale {
            self.engine.players(&mut self.views);
            self.seen.clear();
            self.seen.extend(self.views.iter().map(|v| v.seen.clone()));
            self.views_stale = false;
        }
    }

    /// Where a player is, and whether it is its team's goalie (the coach hears a
    /// goalie's say as `(p "Team" N goalie)`).
    fn player_pos_goalie(&mut self, side: Side, unum: u8) -> (crate::percept::Vec2, bool) {
        self.views_stale = true;
        self.refresh_views();
        self.views
            .iter()
            .find(|v| v.seen.side == side && v.seen.unum == unum)
            .map(|v| (v.seen.pos, v.seen.goalie))
            .unwrap_or_default()
    }

    fn decode_error_code(kind: &ErrorKind) -> &'static str {
        match kind {
            ErrorKind::UnknownCommand(_) => Code::UNKNOWN_COMMAND,
            ErrorKind::IllegalMode(_) => Code::ILLEGAL_MODE,
            ErrorKind::IllegalObject => Code::ILLEGAL_OBJECT_FORM,
            ErrorKind::CouldNotParseSay => Code::COULD_NOT_PARSE_SAY,
            _ => Code::ILLEGAL_COMMAND_FORM,
        }
    }

    fn trainer_datagram(&mut self, i: usize, data: &[u8]) {
        let cmds = match TrainerCommand::decode_all(data) {
            Ok(d) => d.message,
            Err(e) => {
                let code = Self::decode_error_code(&e.kind);
                self.error(i, code);
                return;
            }
        };
        for cmd in &cmds {
            match cmd {
                TrainerCommand::Init { .. } => self.error(i, Code::ILLEGAL_COMMAND_FORM),
                TrainerCommand::Done => self.clients[i].awaiting_done = false,
                TrainerCommand::Bye => self.clients[i].alive = false,
                TrainerCommand::Eye(on) => {
                    self.clients[i].eye = *on;
                    self.send(i, &ServerMessage::Ok(OkReply::Eye(*on)));
                }
                TrainerCommand::Ear(on) => {
                    self.clients[i].ear = *on;
                    self.send(i, &ServerMessage::Ok(OkReply::Ear(*on)));
                }
                TrainerCommand::Look => {
                    self.fill_global();
                    let g = std::mem::replace(
                        &mut self.global,
                        SeeGlobal {
                            time: 0,
                            objects: Vec::new(),
                        },
                    );
                    let m = ServerMessage::Ok(OkReply::Look(g));
                    self.send(i, &m);
                    if let ServerMessage::Ok(OkReply::Look(g)) = m {
                        self.global = g;
                    }
                }
                TrainerCommand::TeamNames => self.team_names(i),
                TrainerCommand::CheckBall => {
                    let state = CompactString::from(self.engine.ball_position_info());
                    let time = self.engine.time();
                    self.send(i, &ServerMessage::Ok(OkReply::CheckBall { time, state }));
                }
                TrainerCommand::Say(msg) => {
                    // The trainer hears itself at once as the referee; the players hear
                    // `(hear T coach "msg")` with the audio of the next cycle.
                    let time = self.engine.time();
                    let echo = ServerMessage::Hear {
                        time,
                        heard: Heard::Referee(RefereeMsg::Text(msg.clone())),
                    };
                    if self.clients[i].ear {
                        self.send(i, &echo);
                    }
                    self.send(i, &ServerMessage::Ok(OkReply::Say));
                    self.trainer_said.push(msg.clone());
                }
                TrainerCommand::Compression(level) => {
                    if (1..=9).contains(level) {
                        self.send(i, &ServerMessage::Ok(OkReply::Compression(*level as i32)));
                        self.clients[i].compression = Some(*level as u32);
                    } else if *level <= 0 {
                        self.send(i, &ServerMessage::Ok(OkReply::Compression(*level as i32)));
                        self.clients[i].compression = None;
                    } else {
                        self.error(i, Code::ILLEGAL_COMMAND_FORM);
                    }
                }
                other => {
                    // rcssserver announces a play-mode change before it acknowledges.
                    let r = self.engine.trainer_command(other);
                    self.flush_engine_events();
                    if let Some(r) = r {
                        self.send(i, &r);
                    }
                }
            }
        }
    }

    fn team_names(&mut self, i: usize) {
        let left = self.engine.team_name(Side::Left).map(CompactString::from);
        let right = self.engine.team_name(Side::Right).map(CompactString::from);
        self.send(i, &ServerMessage::Ok(OkReply::TeamNames { left, right }));
    }

    fn coach_datagram(&mut self, i: usize, side: Side, data: &[u8]) {
        let cmds = match CoachCommand::decode_all(data) {
            Ok(d) => d.message,
            Err(e) => {
                let code = Self::decode_error_code(&e.kind);
                self.error(i, code);
                return;
            }
        };
        for cmd in &cmds {
            match cmd {
                CoachCommand::Init { .. } => self.error(i, Code::ILLEGAL_COMMAND_FORM),
                CoachCommand::Done => self.clients[i].awaiting_done = false,
                CoachCommand::Bye => self.clients[i].alive = false,
                CoachCommand::Eye(on) => {
                    self.clients[i].eye = *on;
                    self.send(i, &ServerMessage::Ok(OkReply::Eye(*on)));
                }
                CoachCommand::Look => {
                    self.fill_global();
                    let g = std::mem::replace(
                        &mut self.global,
                        SeeGlobal {
                            time: 0,
                            objects: Vec::new(),
                        },
                    );
                    let m = ServerMessage::Ok(OkReply::Look(g));
                    self.send(i, &m);
                    if let ServerMessage::Ok(OkReply::Look(g)) = m {
                        self.global = g;
                    }
                }
                CoachCommand::TeamNames => self.team_names(i),
                CoachCommand::Say(say) => self.coach_say(i, side, say),
                CoachCommand::TeamGraphic { x, y, xpm } => {
                    if valid_xpm_tile(xpm) {
                        self.send(i, &ServerMessage::Ok(OkReply::TeamGraphic { x: *x, y: *y }));
                    } else {
                        self.error(i, "invalid_xpm_data");
                    }
                }
                CoachCommand::Compression(level) => {
                    if (1..=9).contains(level) {
                        self.send(i, &ServerMessage::Ok(OkReply::Compression(*level as i32)));
                        self.clients[i].compression = Some(*level as u32);
                    } else if *level <= 0 {
                        self.send(i, &ServerMessage::Ok(OkReply::Compression(*level as i32)));
                        self.clients[i].compression = None;
                    }
                }
                other => {
                    for r in self.engine.coach_command(side, other) {
                        self.send(i, &r);
                    }
                }
            }
        }
    }

    /// `(dispinit [version N])` (rcssserver `Stadium::parseMonitorInit`): a monitor,
    /// served from its own port, first sent the parameters (`Monitor::sendInit`).
    fn monitor_init(&mut self, from: SocketAddr, data: &[u8]) {
        let Some(version) = crate::log::monitor::parse_dispinit(data) else {
            return;
        };
        if self.engine.sim_world().is_none() {
            self.stats.dropped_unknown_source += 1;
            return;
        }
        let max = self.engine.server_params().max_monitors;
        let monitors = self
            .clients
            .iter()
            .filter(|c| c.alive && c.kind == Kind::Monitor)
            .count();
        if max > 0 && monitors >= max as usize {
            self.send_unbound(
                Port::Player,
                from,
                &ServerMessage::Error(Code::new("no_more_monitor")),
            );
            return;
        }
        if version < 3.0 {
            // Only the text protocols (3 and up) are served.
            self.send_unbound(
                Port::Player,
                from,
                &ServerMessage::Error(Code::new(Code::ILLEGAL_COMMAND_FORM)),
            );
            return;
        }
        let i = self.new_client(Kind::Monitor, from, version.floor() as u32);
        let lines = match self.engine.sim_world() {
            Some(w) => crate::log::monitor::MonitorView::init_lines(w),
            None => Vec::new(),
        };
        for l in &lines {
            self.send_raw(i, l);
        }
    }

    fn monitor_datagram(&mut self, i: usize, data: &[u8]) {
        use crate::log::monitor::{MonitorCommand, as_trainer_commands, parse_command};
        let coach_mode = {
            let sp = self.engine.server_params();
            sp.coach || sp.coach_w_referee
        };
        match parse_command(data, coach_mode) {
            Err(reply) => self.send_raw(i, reply.as_bytes()),
            Ok(MonitorCommand::Bye) => self.clients[i].alive = false,
            Ok(MonitorCommand::Compression(level)) => {
                self.clients[i].compression = (level > 0).then_some(level);
            }
            Ok(cmd) => {
                let names = [
                    self.engine.team_name(Side::Left).map(CompactString::from),
                    self.engine.team_name(Side::Right).map(CompactString::from),
                ];
                let names = [names[0].as_deref(), names[1].as_deref()];
                for t in as_trainer_commands(&cmd, names) {
                    let _ = self.engine.trainer_command(&t);
                }
                self.flush_engine_events();
            }
        }
    }

    /// `Stadium::sendDisp` after a step: play mode and team lines when they changed
    /// for that monitor, and the show line.
    fn monitor_frames(&mut self) {
        if !self
            .clients
            .iter()
            .any(|c| c.alive && c.kind == Kind::Monitor)
        {
            return;
        }
        let mut lines = Vec::new();
        for i in 0..self.clients.len() {
            if !(self.clients[i].alive && self.clients[i].kind == Kind::Monitor) {
                continue;
            }
            lines.clear();
            if let Some(w) = self.engine.sim_world() {
                self.clients[i].monitor.cycle_lines(w, &mut lines);
            }
            for l in &lines {
                self.send_raw(i, l);
            }
        }
    }

    fn coach_say(&mut self, i: usize, side: Side, say: &CoachSay) {
        let sp = self.engine.server_params();
        let (text, kind) = match say {
            CoachSay::Freeform(t) => {
                let limits = Limits {
                    send_period: sp.freeform_send_period,
                    wait_period: sp.freeform_wait_period,
                    max_count: sp.say_coach_cnt_max,
                };
                // rcssserver's clang parser reads the text first (`OnlineCoach::say`).
                if !bridge::rules::freeform_text_parses(t) {
                    self.error(i, Code::COULD_NOT_PARSE_SAY);
                    return;
                }
                if t.len() > sp.say_coach_msg_size.max(0) as usize {
                    self.error(i, "said_too_long_message");
                    return;
                }
                let since_play_on = (self.engine.play_mode() == PlayMode::PlayOn).then(|| {
                    self.engine
                        .time()
                        .saturating_sub(self.play_on_start.unwrap_or(0))
                });
                if let Err(r) = self.clients[i].freeform.try_say(&limits, since_play_on) {
                    self.error(i, r.code());
                    return;
                }
                (CoachMsg::Freeform(t.clone()), "freeform")
            }
            CoachSay::Clang(t) => {
                let kind = t
                    .trim_start_matches('(')
                    .split([' ', ')'])
                    .next()
                    .unwrap_or("");
                let kind = match kind {
                    "define" => "define",
                    "meta" => "meta",
                    "rule" => "rule",
                    "del" => "del",
                    "advice" => "advice",
                    _ => "info",
                };
                (CoachMsg::Clang(t.clone()), kind)
            }
        };
        self.send(i, &ServerMessage::Ok(OkReply::Say));
        let ver = i64::from(hear::clang_version(kind));
        let time = self.engine.time();
        for j in 0..self.clients.len() {
            let c = &self.clients[j];
            if let Kind::Player { side: ps, .. } = c.kind {
                if ps != side {
                    continue;
                }
                let msg = if c.clang.0 <= ver && ver <= c.clang.1 {
                    text.clone()
                } else {
                    CoachMsg::UnsupportedClang
                };
                self.send(
                    j,
                    &ServerMessage::Hear {
                        time,
                        heard: Heard::OnlineCoach { side, msg },
                    },
                );
            }
        }
    }

    // ---- engine events ----

    fn flush_engine_events(&mut self) {
        // rcssserver's `Stadium::change_play_mode` notes the time play_on starts
        // (`M_last_playon_start`), which the coach's freeform window counts from.
        let mode = self.engine.play_mode();
        if mode == PlayMode::PlayOn && self.last_mode != PlayMode::PlayOn {
            self.play_on_start = Some(self.engine.time());
        }
        self.last_mode = mode;
        self.engine.drain_events(&mut self.engine_events);
        if self.engine_events.is_empty() {
            return;
        }
        let events = std::mem::take(&mut self.engine_events);
        for e in &events {
            match e {
                EngineEvent::Referee { time, msg } => {
                    if let Some(o) = self.observer.as_mut() {
                        o.referee(&self.engine, msg);
                    }
                    let to_players = ServerMessage::Hear {
                        time: *time,
                        heard: Heard::Referee(msg.clone()),
                    };
                    let to_trainer = ServerMessage::HearRefereeTrainer {
                        time: *time,
                        msg: msg.clone(),
                    };
                    for j in 0..self.clients.len() {
                        match self.clients[j].kind {
                            // The trainer hears the referee only with `(ear on)`.
                            Kind::Trainer if self.clients[j].ear => self.send(j, &to_trainer),
                            Kind::Trainer | Kind::Monitor => {}
                            _ => self.send(j, &to_players),
                        }
                    }
                }
                EngineEvent::PlayerTypeChanged {
                    side,
                    unum,
                    type_id,
                } => {
                    for j in 0..self.clients.len() {
                        let own = match self.clients[j].kind {
                            Kind::Player { side: s, .. } | Kind::Coach { side: s } => s == *side,
                            Kind::Trainer | Kind::Monitor => continue,
                        };
                        let m = ServerMessage::ChangePlayerType {
                            unum: *unum,
                            type_id: own.then_some(*type_id),
                        };
                        self.send(j, &m);
                    }
                }
                EngineEvent::PlayerDiscarded { side, unum } => {
                    for c in &mut self.clients {
                        if c.kind
                            == (Kind::Player {
                                side: *side,
                                unum: *unum,
                            })
                        {
                            c.alive = false;
                        }
                    }
                }
                EngineEvent::GameOver => self.game_over = true,
            }
        }
        self.engine_events = events;
        self.engine_events.clear();
    }

    // ---- the timer ----

    /// How long a think waits for its `(done)`s.
    pub fn think_timeout_ms(&self) -> u64 {
        if self.cfg.ordered {
            ORDERED_THINK_TIMEOUT_MS
        } else {
            THINK_TIMEOUT_MS
        }
    }

    /// Does anyone still owe a `(done)` for the current think?
    pub fn waiting_for_done(&self) -> bool {
        self.clients
            .iter()
            .any(|c| c.alive && c.awaiting_done && c.missed < MAX_MISSED_DONES)
    }

    /// The think timed out: count the missing `(done)`s and go on.
    pub fn think_timeout(&mut self) {
        for c in &mut self.clients {
            if c.alive && c.awaiting_done {
                c.awaiting_done = false;
                c.missed += 1;
                self.stats.missed_dones += 1;
            }
        }
    }

    /// Run the timer: in synch mode up to and including the next `(think)`; in real
    /// time for one quantum.
    pub fn advance(&mut self) -> Advance {
        if self.game_over {
            return Advance::GameOver;
        }
        if let Some(n) = self.gate {
            // Whatever the early ones send waits too, so it is applied (and logged) in
            // the same order however the arrivals interleaved.
            if self.gate_count() < n {
                return Advance::Idle;
            }
            self.gate = None;
        }
        self.release_held();
        loop {
            self.events.clear();
            self.timer.quantum(&mut self.events);
            let mut thought = None;
            for k in 0..self.events.len() {
                let e = self.events[k];
                match e {
                    TimerEvent::Step => self.step(),
                    TimerEvent::SenseBody => self.sense_bodies(),
                    TimerEvent::Visuals => self.visuals(false),
                    TimerEvent::SynchVisuals => self.visuals(true),
                    TimerEvent::CoachVisuals => self.coach_visuals(),
                    TimerEvent::Think => thought = Some(self.think()),
                }
                if self.game_over {
                    return Advance::GameOver;
                }
            }
            if !self.synch {
                return Advance::Quantum;
            }
            match thought {
                Some(true) => return Advance::WaitDone,
                // With nobody to wait for, rcssserver's loop spins; we park at the
                // period's second think, the phase at which the p15 fixture's player
                // connected (its quarter-step visual ticks then line up).
                Some(false)
                    if self.engine.time() == 0 && self.timer.think_phase() == PARK_THINK_PHASE =>
                {
                    return Advance::Idle;
                }
                // Once the match has begun, rcssserver keeps stepping with nobody
                // to wait for (every client left after time_over, say), so auto
                // mode's game_over_wait ends it. The front end only polls its
                // sockets between such thinks.
                Some(false) if self.engine.time() > 0 => return Advance::Quantum,
                _ => {}
            }
        }
    }

    fn step(&mut self) {
        self.engine.step();
        self.views_stale = true;
        self.monitor_frames();
        if let Some(o) = self.observer.as_mut() {
            o.step(&self.engine);
        }
        // The show of this step is written; now the command-phase bits go.
        self.engine.end_step();
        let sp = self.engine.server_params();
        let (inc, max) = (sp.hear_inc, sp.hear_max);
        for c in &mut self.clients {
            c.audio.regenerate(inc, max);
            if !self.synch {
                // Real time has no think rounds: the budget is per cycle.
                c.datagrams_this_cycle = 0;
            }
        }
        std::mem::swap(&mut self.to_deliver, &mut self.said);
        self.said.clear();
        std::mem::swap(&mut self.trainer_to_deliver, &mut self.trainer_said);
        self.trainer_said.clear();
        self.flush_engine_events();
    }

    fn send_sense_body(&mut self, i: usize) {
        let Kind::Player { side, unum } = self.clients[i].kind else {
            return;
        };
        let time = self.engine.time();
        let ver = self.clients[i].version;
        if let Some(v) = self
            .views
            .iter()
            .find(|v| v.seen.side == side && v.seen.unum == unum)
        {
            sense_body(&v.body, time, ver, &mut self.sb);
        } else {
            return;
        }
        self.scratch.clear();
        self.sb.write(&mut self.scratch);
        self.push_scratch(i);
    }

    fn sense_bodies(&mut self) {
        self.refresh_views();
        let (fs_l, fs_r) = {
            let sp = self.engine.server_params();
            (sp.fullstate_l, sp.fullstate_r)
        };
        for i in 0..self.clients.len() {
            if !self.clients[i].alive {
                continue;
            }
            if let Kind::Player { side, .. } = self.clients[i].kind {
                self.send_sense_body(i);
                if (side == Side::Left && fs_l) || (side == Side::Right && fs_r) {
                    self.send_fullstate(i);
                }
            }
        }
        self.deliver_audio();
    }

    /// `(fullstate ...)` right after the player's `sense_body`.
    fn send_fullstate(&mut self, i: usize) {
        let Kind::Player { side, unum } = self.clients[i].kind else {
            return;
        };
        let Some(me) = self
            .views
            .iter()
            .find(|v| v.seen.side == side && v.seen.unum == unum)
        else {
            return;
        };
        let players: Vec<FsPlayer<'_>> = self
            .views
            .iter()
            .map(|v| FsPlayer {
                seen: &v.seen,
                body: &v.body,
                type_id: v.type_id,
            })
            .collect();
        let ctx = FsContext {
            time: self.engine.time(),
            play_mode: self.engine.play_mode(),
            ball_caught: self.engine.ball_caught(),
            score: self.engine.score(),
            ball: self.engine.ball(),
            players: &players,
        };
        let me = FsPlayer {
            seen: &me.seen,
            body: &me.body,
            type_id: me.type_id,
        };
        self.scratch.clear();
        write_fullstate(&ctx, &me, side, self.clients[i].version, &mut self.scratch);
        self.push_scratch(i);
    }

    fn deliver_audio(&mut self) {
        if !self.trainer_to_deliver.is_empty() {
            let time = self.engine.time();
            let msgs = std::mem::take(&mut self.trainer_to_deliver);
            for m in &msgs {
                let hear = ServerMessage::Hear {
                    time,
                    heard: Heard::Trainer(m.clone()),
                };
                for j in 0..self.clients.len() {
                    if self.clients[j].alive && matches!(self.clients[j].kind, Kind::Player { .. })
                    {
                        self.send(j, &hear);
                    }
                }
            }
            self.trainer_to_deliver = msgs;
            self.trainer_to_deliver.clear();
        }
        if self.to_deliver.is_empty() {
            return;
        }
        let sp = self.engine.server_params();
        let params = AudioParams {
            audio_cut_dist: sp.audio_cut_dist,
            hear_decay: sp.hear_decay,
        };
        let time = self.engine.time();
        let said = std::mem::take(&mut self.to_deliver);
        let mut heard = Vec::new();
        for i in 0..self.clients.len() {
            if !self.clients[i].alive {
                continue;
            }
            match self.clients[i].kind {
                Kind::Player { side, unum } => {
                    let Some(v) = self
                        .views
                        .iter()
                        .find(|v| v.seen.side == side && v.seen.unum == unum)
                    else {
                        continue;
                    };
                    let l = Listener {
                        side,
                        unum,
                        pos: v.seen.pos,
                        head: v.seen.body + v.seen.neck,
                    };
                    heard.clear();
                    hear::deliver(&l, &mut self.clients[i].audio, &said, &params, |h| {
                        heard.push(h)
                    });
                    for h in heard.drain(..) {
                        self.send(i, &ServerMessage::Hear { time, heard: h });
                    }
                }
                // Coaches and the trainer heard it when it was said (`say_to_coaches`).
                Kind::Monitor | Kind::Trainer | Kind::Coach { .. } => {}
            }
        }
        self.to_deliver = said;
        self.to_deliver.clear();
    }

    fn visuals(&mut self, synch: bool) {
        let wants =
            |c: &Client| c.alive && matches!(c.kind, Kind::Player { .. }) && c.synch_see == synch;
        if !self.clients.iter().any(wants) {
            return;
        }
        self.refresh_views();
        let sp = self.engine.server_params();
        let (qstep, qstep_l, vis_deg, vis_dist) = (
            sp.quantize_step,
            sp.quantize_step_l,
            sp.visible_angle,
            sp.visible_distance,
        );
        let fixed = [
            CompactString::from(sp.fixed_teamname_l.as_str()),
            CompactString::from(sp.fixed_teamname_r.as_str()),
        ];
        let names = [
            CompactString::from(self.engine.team_name(Side::Left).unwrap_or("")),
            CompactString::from(self.engine.team_name(Side::Right).unwrap_or("")),
        ];
        let ball = self.engine.ball();
        let time = self.engine.time();
        for i in 0..self.clients.len() {
            if !wants(&self.clients[i]) {
                continue;
            }
            let Kind::Player { side, unum } = self.clients[i].kind else {
                continue;
            };
            let Some(v) = self
                .views
                .iter()
                .find(|v| v.seen.side == side && v.seen.unum == unum)
            else {
                continue;
            };
            let interval = send_interval(v.view_width, v.view_quality, synch);
            if !self.clients[i].visual.tick(interval) {
                continue;
            }
            let c = &self.clients[i];
            let traits = self
                .engine
                .player_types()
                .get(v.type_id.max(0) as usize)
                .map(|t| ObservationLengths::of(&t.traits))
                .unwrap_or_else(|| ObservationLengths::of(&Default::default()));
            let noise = self
                .engine
                .player_types()
                .get(v.type_id.max(0) as usize)
                .map(|t| {
                    let t = &t.traits;
                    (
                        t.dist_noise_rate,
                        t.focus_dist_noise_rate,
                        t.land_dist_noise_rate,
                        t.land_focus_dist_noise_rate,
                    )
                })
                .unwrap_or((0.0125, 0.0125, 0.00125, 0.00125));
            let model = if c.gaussian {
                Model::Gaussian {
                    dist_rate: noise.0,
                    focus_rate: noise.1,
                    land_dist_rate: noise.2,
                    land_focus_rate: noise.3,
                }
            } else {
                Model::Quantize {
                    dist_qstep: qstep,
                    land_qstep: qstep_l,
                }
            };
            let viewer = Viewer {
                side,
                unum,
                pos: v.seen.pos,
                vel: v.seen.vel,
                body: v.seen.body,
                neck: v.seen.neck,
                visible_angle: visible_angle_of(vis_deg, v.view_width, c.synch_see),
                model,
                focus_point: if c.version >= 18 {
                    v.focus_point
                } else {
                    v.seen.pos
                },
                lengths: traits,
                line_qstep: qstep_l,
            };
            let world = VisualWorld {
                time,
                ball,
                players: &self.seen,
                team_names: [names[0].as_str(), names[1].as_str()],
                fixed_names: [fixed[0].as_str(), fixed[1].as_str()],
                visible_distance: vis_dist,
            };
            build_see(&viewer, &world, &mut self.rng, &mut self.see);
            self.scratch.clear();
            self.see.write(&mut self.scratch);
            self.push_scratch(i);
        }
    }

    fn fill_global(&mut self) {
        self.refresh_views();
        let names = [
            self.engine.team_name(Side::Left).unwrap_or(""),
            self.engine.team_name(Side::Right).unwrap_or(""),
        ];
        see_global(
            self.engine.time(),
            &self.engine.ball(),
            &self.seen,
            names,
            &mut self.global,
        );
    }

    fn coach_visuals(&mut self) {
        let wants = |c: &Client| c.alive && c.eye && !matches!(c.kind, Kind::Player { .. });
        if !self.clients.iter().any(wants) {
            return;
        }
        self.fill_global();
        for i in 0..self.clients.len() {
            if wants(&self.clients[i]) {
                self.scratch.clear();
                self.scratch.extend_from_slice(b"(see_global ");
                self.global.write_body(&mut self.scratch);
                self.scratch.push(b')');
                self.push_scratch(i);
            }
        }
    }

    /// Send `(think)`; true when someone must answer.
    fn think(&mut self) -> bool {
        self.thinks += 1;
        // rcssserver 19 stadium.cpp, doSendThink: `time() <= 0` sleeps 50 ms;
        // otherwise, with monitors, every 32nd call sleeps 20 ms.
        self.think_delay_ms = if self.engine.time() == 0 {
            THINK_DELAY_AT_TIME_0_MS
        } else if self
            .clients
            .iter()
            .any(|c| c.alive && c.kind == Kind::Monitor)
        {
            self.monitor_wait_count += 1;
            if self.monitor_wait_count >= 32 {
                self.monitor_wait_count = 0;
                MONITOR_THINK_DELAY_MS
            } else {
                0
            }
        } else {
            0
        };
        for c in &mut self.clients {
            c.datagrams_this_cycle = 0;
        }
        let mut any = false;
        for i in 0..self.clients.len() {
            let c = &self.clients[i];
            let wants = c.alive && (matches!(c.kind, Kind::Player { .. }) || c.eye);
            if wants {
                self.send_raw(i, b"(think)");
                let c = &mut self.clients[i];
                if c.missed < MAX_MISSED_DONES {
                    c.awaiting_done = true;
                    any = true;
                }
            }
        }
        any
    }

    /// Final score and team names.
    pub fn result(&self) -> (Option<String>, Option<String>, u32, u32, u32) {
        let (l, r) = self.engine.score();
        (
            self.engine.team_name(Side::Left).map(str::to_string),
            self.engine.team_name(Side::Right).map(str::to_string),
            l,
            r,
            self.engine.time(),
        )
    }

    /// Announce something as the referee (used when the front end ends a match).
    pub fn referee(&mut self, msg: RefereeMsg) {
        let time = self.engine.time();
        self.engine_events.push(EngineEvent::Referee { time, msg });
        let ev = std::mem::take(&mut self.engine_events);
        self.engine_events = ev;
        self.flush_engine_events();
    }

    /// Server parameters in force.
    pub fn params(&self) -> &ServerParams {
        self.engine.server_params()
    }
}

/// rcssserver's team-name rule (`Stadium::initPlayer`, `sscanf(" ( init %15[-_a-zA-Z0-9]
/// %n ")`): a name that does not start with one of those characters is
/// `illegal_teamname`; one longer than 15 or with another character after a valid
/// start is `illegal_teamname_or_too_long_teamname`.
pub fn check_team_name(name: &str) -> Result<(), &'static str> {
    let ok = |b: u8| b.is_ascii_alphanumeric() || b == b'_' || b == b'-';
    match name.bytes().next() {
        Some(b) if ok(b) => {}
        _ => return Err("illegal_teamname"),
    }
    if name.len() > 15 || !name.bytes().all(ok) {
        return Err("illegal_teamname_or_too_long_teamname");
    }
    Ok(())
}

/// A team graphic tile: an 8x8 XPM (`"8 8 NCOLORS 1"`, the colours, 8 rows of 8).
fn valid_xpm_tile(xpm: &[String]) -> bool {
    let Some(header) = xpm.first() else {
        return false;
    };
    let nums: Vec<i64> = header
        .split_whitespace()
        .filter_map(|t| t.parse().ok())
        .collect();
    let [w, h, colors, cpp] = nums[..] else {
        return false;
    };
    if w != 8 || h != 8 || cpp != 1 || colors < 1 {
        return false;
    }
    let rows = &xpm[1 + colors as usize..];
    xpm.len() == 1 + colors as usize + 8 && rows.iter().all(|r| r.len() == 8)
}
