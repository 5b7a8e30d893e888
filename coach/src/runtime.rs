//! The coach process: the server connection, the team bus, the control channel, the file
//! watch, and the loop that feeds them to [`CoachCore`].
//!
//! # The view of the game
//! The coach connects to the server's online-coach port as its team's coach
//! (`(init TEAM (version 19))`, answered `(init l ok)`), turns `(eye on)` for a
//! `see_global` every cycle, asks `(team_names)` and `(look)` for the cycle, and then
//! follows every referee message. In synch mode a coach with its eye on is sent
//! `(think)` every cycle and must answer `(done)`, as the recorded transcripts show.
//!
//! rcssserver accepts an online coach only for a team that has players on the field, and
//! only one per side; a coach that crashed still holds its side's slot (rcssserver never
//! frees it). So the coach retries its init, and when it is refused for longer than
//! [`TRAINER_FALLBACK_AFTER`] and a trainer port is given, it tries the trainer port
//! (6001), which works when the server runs with `server::coach` or
//! `server::coach_w_referee`: the trainer sees the same global view and referee. With
//! `--trainer` it connects as a trainer at once (for experiments).
//!
//! # What it does
//! See [`crate::core`]: at each sync point it announces it on `lockerroom/<team>/sync`,
//! publishes the current agreement (and serves it from the queryable), and publishes a
//! formation switch when one is due; pushes and switches come in on the control channel
//! ([`crate::control`]) or from the watched file ([`crate::watch`]); the players'
//! telemetry ([`crate::telemetry`]) feeds the adoption tally. With `--comms server`
//! switches go out as freeform messages instead ([`crate::freeform`]).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use bridge::connection::{ConnectOptions, Connection, ConnectionError};
use bridge::server_msg::Code;
use bridge::{CoachCommand, CoachSay, PlayMode, ServerMessage, Side, TrainerCommand};
use bus::{
    BusConfig, BusOptions, MessageKind, SendContext, Sender, ShapingConfig, ShapingParams, TeamBus,
    TeamKey, TeamName, Transport,
};
use config::Agreement;

use crate::control::{ControlCommand, ControlOutcome, ControlServer, PushTiming};
use crate::core::{Action, CoachCore, CoachSnapshot};
use crate::error::CoachError;
use crate::freeform::{FreeformOutbox, SayReply, encode_switch};
use crate::game::{GameEvent, GameState};
use crate::hetero::HeteroAssigner;
use crate::telemetry::TelemetryFeed;
use crate::watch::{AgreementWatch, DEBOUNCE};

/// After this long refused as online coach, a coach with a trainer port tries it.
pub const TRAINER_FALLBACK_AFTER: Duration = Duration::from_secs(3);

/// How the coach delivers formation switches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwitchChannel {
    /// On the team bus (`lockerroom/<team>/formation`).
    Bus,
    /// As rcssserver freeform messages through the server (rule-compliant).
    Server,
}

/// The bus settings.
#[derive(Debug, Clone)]
pub struct BusSetup {
    /// The zenoh session.
    pub config: BusConfig,
    /// The team key.
    pub key: TeamKey,
    /// The in-play shaping of the coach's sends (the agreement's, refined by flags).
    pub shaping: ShapingParams,
}

/// Everything a coach needs to run.
#[derive(Debug, Clone)]
pub struct CoachOptions {
    /// The team (rcssserver's name; also the bus's team chunk).
    pub team: String,
    /// The online-coach port (rcssserver `olcoach_port`, 6002).
    pub olcoach: SocketAddr,
    /// The trainer port (`coach_port`, 6001), for the fallback or `trainer_first`.
    pub trainer: Option<SocketAddr>,
    /// Connect as the trainer at once (experiments; needs coach mode on the server).
    pub trainer_first: bool,
    /// rcssserver protocol version.
    pub version: u32,
    /// The agreement to start with, and where it came from.
    pub agreement: Agreement,
    /// Its origin (file name) for logs and diagnostics.
    pub origin: String,
    /// Watch this file and push every valid change.
    pub watch: Option<PathBuf>,
    /// When watched changes are published.
    pub watch_timing: PushTiming,
    /// How switches travel.
    pub switches: SwitchChannel,
    /// The bus, unless disabled.
    pub bus: Option<BusSetup>,
    /// Where to keep the snapshot a restarted coach resumes from.
    pub state_file: Option<PathBuf>,
    /// Leave when the server is silent this long.
    pub server_timeout: Duration,
    /// Give up connecting to the server after this long.
    pub connect_timeout: Duration,
    /// Print `COACH READY ...` and `COACH CONNECTED ...` on stdout (the match command and
    /// tests wait for them).
    pub announce: bool,
    /// Put heterogeneous player types on the field players by role before the kick-off
    /// ([`crate::hetero`]; as online coach only).
    pub player_types: bool,
}

/// How the coach ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CoachExit {
    /// The `ADOPTED ...` lines of its tally.
    pub adopted: Vec<String>,
    /// Whether the game ended (time_over) while it watched.
    pub game_over: bool,
}

/// Which port the view came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum View {
    OnlineCoach,
    Trainer,
}

impl View {
    fn as_str(self) -> &'static str {
        match self {
            View::OnlineCoach => "online_coach",
            View::Trainer => "trainer",
        }
    }
}

type Connected = Result<(Connection, View, Option<Side>), CoachError>;

/// Connects as online coach, retrying while refused; falls back to the trainer port.
async fn connect(opts: CoachOptions) -> Connected {
    let copts = ConnectOptions {
        init_retry: Duration::from_millis(300),
        init_attempts: 3,
        ..ConnectOptions::default()
    };
    let started = Instant::now();
    let mut refused_since: Option<Instant> = None;
    let mut trainer_tried = false;
    loop {
        if opts.trainer_first
            || (refused_since.is_some_and(|t| t.elapsed() >= TRAINER_FALLBACK_AFTER)
                && !trainer_tried)
        {
            trainer_tried = true;
            if let Some(addr) = opts.trainer {
                match Connection::trainer(addr, opts.version, copts.clone()).await {
                    Ok(c) => return Ok((c, View::Trainer, None)),
                    Err(e) => tracing::warn!(error = %e, %addr, "the trainer port refused too"),
                }
                if opts.trainer_first {
                    return Err(CoachError::Process(format!(
                        "cannot connect as trainer to {addr}"
                    )));
                }
            }
        }
        match Connection::coach(opts.olcoach, &opts.team, opts.version, copts.clone()).await {
            Ok((c, side)) => return Ok((c, View::OnlineCoach, Some(side))),
            Err(ConnectionError::Refused(code)) => {
                if refused_since.is_none() {
                    tracing::info!(
                        code,
                        "the server refused the online coach (no such team yet, or the side has a coach); retrying"
                    );
                }
                refused_since.get_or_insert_with(Instant::now);
            }
            Err(e) => tracing::debug!(error = %e, "no answer from the online-coach port yet"),
        }
        if started.elapsed() > opts.connect_timeout {
            return Err(CoachError::Process(format!(
                "could not connect to {} as the coach of {} within {:?}",
                opts.olcoach, opts.team, opts.connect_timeout
            )));
        }
        // Retry the trainer every so often too: the slot may be taken by a dead coach.
        if trainer_tried && refused_since.is_some_and(|t| t.elapsed() >= TRAINER_FALLBACK_AFTER * 4)
        {
            trainer_tried = false;
            refused_since = Some(Instant::now());
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn recv_or_pend(conn: &mut Option<Connection>) -> Result<ServerMessage, ConnectionError> {
    match conn.as_mut() {
        Some(c) => c.recv_within(Duration::from_millis(500)).await,
        None => std::future::pending().await,
    }
}

async fn control_or_pend(c: &mut Option<ControlServer>) -> Option<crate::control::PendingRequest> {
    match c.as_mut() {
        Some(c) => c.next().await,
        None => std::future::pending().await,
    }
}

async fn telemetry_or_pend(f: &mut Option<TelemetryFeed>) -> Option<config::PlayerTelemetry> {
    match f.as_mut() {
        Some(f) => f.next().await,
        None => std::future::pending().await,
    }
}

async fn watch_or_pend(w: &mut Option<AgreementWatch>) -> Option<String> {
    match w.as_mut() {
        Some(w) => w.next_change().await,
        None => std::future::pending().await,
    }
}

fn load_snapshot(path: &PathBuf, team: &str) -> Option<CoachSnapshot> {
    let text = std::fs::read_to_string(path).ok()?;
    match serde_json::from_str::<CoachSnapshot>(&text) {
        Ok(s) if s.team == team => Some(s),
        Ok(s) => {
            tracing::warn!(file = %path.display(), team = s.team, "the state file is another team's; ignored");
            None
        }
        Err(e) => {
            tracing::warn!(file = %path.display(), error = %e, "the state file does not parse; ignored");
            None
        }
    }
}

fn save_snapshot(path: &PathBuf, s: &CoachSnapshot) {
    let tmp = path.with_extension("tmp");
    let text = match serde_json::to_string(s) {
        Ok(t) => t,
        Err(e) => {
            tracing::warn!(error = %e, "cannot encode the state");
            return;
        }
    };
    let r = std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = r {
        tracing::warn!(file = %path.display(), error = %e, "cannot write the state file");
    }
}

fn announce(line: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

/// The running coach.
struct Coach {
    opts: CoachOptions,
    game: GameState,
    core: CoachCore,
    bus: Option<TeamBus>,
    outbox: FreeformOutbox,
    restored: Option<CoachSnapshot>,
    first_cycle_seen: bool,
    dirty: bool,
    view: Option<View>,
    /// The player-type assignment, when asked for.
    hetero: Option<HeteroAssigner>,
    /// The field players in the order they get the best types.
    hetero_order: Vec<u8>,
}

impl Coach {
    fn context(&self, play_mode: bus::PlayMode) -> SendContext {
        SendContext {
            cycle: self.game.cycle().unwrap_or(0),
            play_mode,
            position: None,
        }
    }

    fn on_first_cycle(&mut self, cycle: u32) {
        self.first_cycle_seen = true;
        match self.restored.take() {
            Some(s) => {
                let fits = s.game.as_ref().is_none_or(|g| self.game.restore(g));
                if fits {
                    tracing::info!(cycle, "resumed from the state file");
                } else {
                    tracing::warn!(
                        cycle,
                        "the state file is from a later cycle (another game); starting afresh"
                    );
                    self.core = CoachCore::new(
                        &self.opts.team,
                        self.opts.agreement.clone(),
                        &self.opts.origin,
                        cycle > 0,
                    );
                }
            }
            None if cycle > 0 => {
                tracing::info!(
                    cycle,
                    "joined a game in progress: waiting for the players' telemetry before acting"
                );
                self.core = CoachCore::new(
                    &self.opts.team,
                    self.opts.agreement.clone(),
                    &self.opts.origin,
                    true,
                );
            }
            None => {}
        }
        self.dirty = true;
    }

    fn execute(&mut self, actions: Vec<Action>) {
        let sync_mode = self
            .core
            .last_sync()
            .map_or(bus::PlayMode::BeforeKickOff, |p| p.kind);
        for a in actions {
            match a {
                Action::Announce(ann) => {
                    // The end of a sync point is its last message: stamped with its mode.
                    let mode = if ann.begins { ann.play_mode } else { sync_mode };
                    let ctx = self.context(mode);
                    if let Some(b) = self.bus.as_mut() {
                        b.set_context(ctx);
                        if let Err(e) = b.publish(MessageKind::SyncPoint, &ann) {
                            tracing::warn!(error = %e, "cannot announce the sync point");
                        }
                    }
                    tracing::info!(begins = ann.begins, mode = ?ann.play_mode, cycle = ann.cycle, "sync point");
                }
                Action::ServeAgreement(agreement) => {
                    let ctx = self.context(sync_mode);
                    if let Some(b) = self.bus.as_mut() {
                        b.set_context(ctx);
                        b.set_stoppages_are_sync_points(
                            agreement.protocol().stoppages_are_sync_points,
                        );
                        match b.serve_agreement(agreement.as_ref()) {
                            Ok(o) => tracing::info!(
                                version = agreement.version(),
                                hash = %agreement.hash().short(),
                                outcome = ?o,
                                cycle = ctx.cycle,
                                "published the agreement"
                            ),
                            Err(e) => tracing::warn!(error = %e, "cannot publish the agreement"),
                        }
                    }
                    self.dirty = true;
                }
                Action::Switch(sw) => {
                    match self.opts.switches {
                        SwitchChannel::Bus => {
                            let ctx = self.context(sync_mode);
                            if let Some(b) = self.bus.as_mut() {
                                b.set_context(ctx);
                                match b.publish(MessageKind::Formation, &sw) {
                                    Ok(o) => {
                                        tracing::info!(formation = sw.formation, effective = sw.effective_cycle, outcome = ?o, "published a formation switch")
                                    }
                                    Err(e) => {
                                        tracing::warn!(error = %e, "cannot publish the switch")
                                    }
                                }
                            }
                        }
                        SwitchChannel::Server => match encode_switch(&sw) {
                            Ok(text) => {
                                tracing::info!(text, "queued a freeform formation switch");
                                self.outbox.push(text);
                            }
                            Err(e) => {
                                tracing::warn!(error = %e, "cannot encode the switch as freeform")
                            }
                        },
                    }
                    self.dirty = true;
                }
            }
        }
    }

    fn handle_events(&mut self, events: Vec<GameEvent>) {
        for ev in events {
            if let GameEvent::Params(p) = &ev {
                self.outbox.set_limits(p.freeform);
            }
            let actions = self.core.handle_game(&self.game, &ev);
            self.execute(actions);
        }
    }

    /// Asks for the player types once, when [`HeteroAssigner::poll`] says it is time.
    async fn assign_player_types(&mut self, conn: &mut Connection) -> Result<(), CoachError> {
        if self.view != Some(View::OnlineCoach) {
            return Ok(());
        }
        let Some(h) = self.hetero.as_mut() else {
            return Ok(());
        };
        let game = &self.game;
        let changes = match h.poll(game.cycle(), game.play_mode(), &self.hetero_order, |u| {
            game.our_player(u).is_some()
        }) {
            crate::hetero::Poll::Ask(c) => c,
            crate::hetero::Poll::Missed => {
                // (Also a coach restarted during the game.)
                tracing::info!(
                    cycle = game.cycle(),
                    "the kick-off came before the player types were known: all stay type 0"
                );
                return Ok(());
            }
            crate::hetero::Poll::Wait | crate::hetero::Poll::Done => return Ok(()),
        };
        let ranking: Vec<String> = h
            .ranking()
            .iter()
            .map(|m| format!("{}:{:.2}m/{:.0}", m.id, m.sprint, m.net_drain))
            .collect();
        tracing::info!(
            ?changes,
            ranking = ranking.join(" "),
            "assigning player types by role"
        );
        if self.opts.announce {
            let list: Vec<String> = changes.iter().map(|(u, t)| format!("{u}:{t}")).collect();
            announce(&format!(
                "COACH TYPES team={} changes={}",
                self.opts.team,
                if list.is_empty() {
                    "none".to_string()
                } else {
                    list.join(",")
                }
            ));
        }
        for (unum, type_id) in changes {
            conn.send_coach(&CoachCommand::ChangePlayerType { unum, type_id })
                .await?;
        }
        Ok(())
    }

    /// Says what the freeform outbox holds, when the server allows it.
    async fn flush_freeform(&mut self, conn: &mut Connection) -> Result<(), CoachError> {
        if self.view != Some(View::OnlineCoach) {
            return Ok(());
        }
        let play_on =
            self.game.play_mode() == Some(PlayMode::PlayOn) || self.game.play_mode().is_none();
        let cycle = self.game.cycle().unwrap_or(0);
        if let Some(text) = self
            .outbox
            .poll(play_on, cycle, self.game.last_play_on_start())
        {
            tracing::info!(text, cycle, "saying a freeform formation switch");
            conn.send_coach(&CoachCommand::Say(CoachSay::Freeform(text)))
                .await?;
        }
        Ok(())
    }

    fn handle_control(&mut self, cmd: &ControlCommand) -> ControlOutcome {
        let out = match cmd {
            ControlCommand::Push {
                origin,
                text,
                timing,
            } => {
                if self.bus.is_none() {
                    ControlOutcome::Refused(
                        "this coach has no bus to publish an agreement on".into(),
                    )
                } else {
                    self.core.handle_push(&self.game, text, origin, *timing)
                }
            }
            ControlCommand::Switch { formation } => self.core.handle_switch(formation),
            ControlCommand::Status => ControlOutcome::Accepted(self.core.status(&self.game)),
        };
        self.dirty = true;
        out
    }
}

/// Runs the coach until the game ends, the server goes away, or Ctrl-C.
pub async fn run(opts: CoachOptions) -> Result<CoachExit, CoachError> {
    let team = TeamName::new(opts.team.as_str())?;
    let restored = opts
        .state_file
        .as_ref()
        .and_then(|p| load_snapshot(p, &opts.team));
    let core = match &restored {
        Some(s) => match CoachCore::from_snapshot(s) {
            Ok(c) => c,
            Err(e) => {
                tracing::warn!("the state file's agreement is invalid, starting afresh:\n{e}");
                CoachCore::new(&opts.team, opts.agreement.clone(), &opts.origin, false)
            }
        },
        None => CoachCore::new(&opts.team, opts.agreement.clone(), &opts.origin, false),
    };

    // The bus: the coach's node, its control queryable and the telemetry feed.
    let mut bus = None;
    let mut control = None;
    let mut feed = None;
    if let Some(setup) = &opts.bus {
        let proto = opts.agreement.protocol();
        let cfg = ShapingConfig::from_params(&setup.shaping)?
            .with_stoppages_as_sync_points(proto.stoppages_are_sync_points);
        let b = TeamBus::open(
            &setup.config,
            team.clone(),
            Sender::Coach,
            setup.key.clone(),
            BusOptions::new(cfg),
        )
        .await?;
        control = Some(ControlServer::declare(b.session(), team.clone(), setup.key.clone()).await?);
        feed = Some(TelemetryFeed::declare(b.session(), team.clone(), setup.key.clone()).await?);
        bus = Some(b);
    }
    let mut watch = match &opts.watch {
        Some(p) => Some(AgreementWatch::start(p, DEBOUNCE)?),
        None => None,
    };
    if opts.announce {
        announce(&format!(
            "COACH READY team={} agreement={} bus={}",
            opts.team,
            core.current().version(),
            if bus.is_some() { "on" } else { "off" }
        ));
    }

    let mut coach = Coach {
        game: GameState::new(&opts.team),
        core,
        bus,
        outbox: FreeformOutbox::default(),
        restored,
        first_cycle_seen: false,
        dirty: false,
        view: None,
        hetero: opts.player_types.then(HeteroAssigner::new),
        hetero_order: crate::hetero::role_order(opts.agreement.initial_formation()),
        opts: opts.clone(),
    };

    let (conn_tx, mut conn_rx) = tokio::sync::mpsc::channel::<Connected>(1);
    let connector = tokio::spawn({
        let o = opts.clone();
        let tx = conn_tx.clone();
        async move {
            let _ = tx.send(connect(o).await).await;
        }
    });
    let mut conn: Option<Connection> = None;
    let mut last_heard = Instant::now();
    let mut game_over_at: Option<Instant> = None;
    let mut tick = tokio::time::interval(Duration::from_millis(200));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);

    // State-file writes run on the blocking pool (see the tick below).
    let written = std::sync::Arc::new(std::sync::Mutex::new(0u64));
    let mut saves = 0u64;
    let result = loop {
        if game_over_at.is_some_and(|t| t.elapsed() > Duration::from_millis(1500)) {
            break Ok(true);
        }
        tokio::select! {
            c = conn_rx.recv() => match c {
                Some(Ok((mut c, view, side))) => {
                    if let Some(s) = side {
                        let ev: Vec<GameEvent> = coach.game.set_side(s).into_iter().collect();
                        coach.handle_events(ev);
                    }
                    let setup = match view {
                        View::OnlineCoach => {
                            let mut r = c.send_coach(&CoachCommand::Eye(true)).await;
                            if r.is_ok() { r = c.send_coach(&CoachCommand::TeamNames).await; }
                            if r.is_ok() { r = c.send_coach(&CoachCommand::Look).await; }
                            r
                        }
                        View::Trainer => {
                            let mut r = c.send_trainer(&TrainerCommand::Eye(true)).await;
                            // A trainer hears the referee only with its ear on.
                            if r.is_ok() { r = c.send_trainer(&TrainerCommand::Ear(true)).await; }
                            if r.is_ok() { r = c.send_trainer(&TrainerCommand::TeamNames).await; }
                            if r.is_ok() { r = c.send_trainer(&TrainerCommand::Look).await; }
                            r
                        }
                    };
                    if let Err(e) = setup {
                        break Err(e.into());
                    }
                    tracing::info!(team = opts.team, view = view.as_str(), ?side, "connected to the server");
                    if opts.announce {
                        announce(&format!("COACH CONNECTED team={} view={}", opts.team, view.as_str()));
                    }
                    coach.view = Some(view);
                    last_heard = Instant::now();
                    conn = Some(c);
                }
                Some(Err(e)) => break Err(e),
                None => {}
            },
            m = recv_or_pend(&mut conn) => match m {
                Ok(msg) => {
                    last_heard = Instant::now();
                    let before = coach.game.cycle();
                    let events = coach.game.handle(&msg);
                    if let Some(h) = coach.hetero.as_mut() {
                        h.handle(&msg);
                    }
                    if let ServerMessage::Ok(bridge::server_msg::OkReply::ChangePlayerType { unum, type_id, .. }) = &msg {
                        tracing::info!(unum, type_id, "player type changed");
                    }
                    if before.is_none() && let Some(c) = coach.game.cycle() {
                        coach.on_first_cycle(c);
                    }
                    coach.handle_events(events);
                    if let Some(r) = SayReply::of(&msg) {
                        coach.outbox.handle_reply(r);
                    }
                    if let ServerMessage::Error(code) = &msg
                        && SayReply::of(&msg).is_none()
                        && code.as_str() != Code::UNKNOWN_COMMAND
                    {
                        tracing::debug!(code = code.as_str(), "server error reply");
                    }
                    if coach.game.play_mode() == Some(PlayMode::TimeOver) && game_over_at.is_none() {
                        game_over_at = Some(Instant::now());
                    }
                    let Some(c) = conn.as_mut() else { continue };
                    let is_tick = matches!(msg, ServerMessage::Think | ServerMessage::SeeGlobal(_));
                    if is_tick && let Err(e) = coach.flush_freeform(c).await {
                        tracing::warn!(error = %e, "cannot say a freeform message");
                    }
                    if is_tick && let Err(e) = coach.assign_player_types(c).await {
                        tracing::warn!(error = %e, "cannot ask for the player types");
                    }
                    if matches!(msg, ServerMessage::Think) {
                        let r = match coach.view {
                            Some(View::Trainer) => c.send_trainer(&TrainerCommand::Done).await,
                            _ => c.done().await,
                        };
                        if let Err(e) = r {
                            tracing::warn!(error = %e, "cannot send (done)");
                        }
                    }
                }
                Err(ConnectionError::Timeout { .. }) => {
                    if last_heard.elapsed() > opts.server_timeout {
                        tracing::warn!("the server is silent; leaving");
                        break Ok(false);
                    }
                }
                Err(ConnectionError::Decode(e)) => tracing::warn!(error = %e, "undecodable datagram from the server, skipped"),
                Err(e) => break Err(e.into()),
            },
            r = control_or_pend(&mut control) => {
                if let Some(pending) = r {
                    let outcome = coach.handle_control(&pending.request.command);
                    match &outcome {
                        ControlOutcome::Accepted(m) => tracing::info!(command = ?kind(&pending.request.command), "control request accepted: {}", m.lines().next().unwrap_or("")),
                        ControlOutcome::Refused(m) => tracing::warn!(command = ?kind(&pending.request.command), "control request refused: {m}"),
                    }
                    if let Some(c) = control.as_mut()
                        && let Err(e) = c.answer(pending, outcome).await
                    {
                        tracing::warn!(error = %e, "cannot answer a control request");
                    }
                }
            },
            t = telemetry_or_pend(&mut feed) => {
                if let Some(t) = t {
                    coach.core.handle_telemetry(&t);
                }
            },
            text = watch_or_pend(&mut watch) => {
                if let Some(text) = text {
                    let origin = opts.watch.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
                    match coach.core.handle_push(&coach.game, &text, &origin, opts.watch_timing) {
                        ControlOutcome::Accepted(m) => tracing::info!("watched file changed: {m}"),
                        ControlOutcome::Refused(_) => {} // logged with file:line and field by the core
                    }
                    coach.dirty = true;
                }
            },
            _ = tick.tick() => {
                // Keep the bus's inboxes from filling: the coach acts on none of them.
                let cycle = coach.game.cycle().unwrap_or(0);
                if let Some(b) = coach.bus.as_mut() {
                    let _ = Transport::receive(b, cycle);
                    let _ = b.receive_control(cycle);
                }
                if coach.dirty && let Some(p) = &opts.state_file {
                    // The file is written off the loop, in order: a write never holds
                    // up the coach's cycle.
                    let (p, snap) = (p.clone(), coach.core.snapshot(&coach.game));
                    saves += 1;
                    let (seq, written) = (saves, written.clone());
                    tokio::task::spawn_blocking(move || {
                        // One writer at a time, and never an older snapshot over a
                        // newer one.
                        let mut last = written.lock().unwrap_or_else(|e| e.into_inner());
                        if *last < seq {
                            save_snapshot(&p, &snap);
                            *last = seq;
                        }
                    });
                    coach.dirty = false;
                }
            },
            _ = tokio::signal::ctrl_c() => {
                tracing::info!("interrupted");
                break Ok(false);
            },
        }
    };
    connector.abort();
    if let Some(p) = &opts.state_file
        && coach.first_cycle_seen
    {
        // The last word, after any write still under way.
        let mut last = written.lock().unwrap_or_else(|e| e.into_inner());
        save_snapshot(p, &coach.core.snapshot(&coach.game));
        *last = u64::MAX;
    }
    if let Some(f) = feed.as_mut() {
        for t in f.drain() {
            coach.core.handle_telemetry(&t);
        }
    }
    if let Some(c) = conn.take() {
        let _ = c.bye().await;
    }
    if let Some(b) = coach.bus.take() {
        let _ = b.close().await;
    }
    let game_over = result?;
    Ok(CoachExit {
        adopted: coach.core.tally().lines(),
        game_over,
    })
}

fn kind(c: &ControlCommand) -> &'static str {
    match c {
        ControlCommand::Push { .. } => "push",
        ControlCommand::Switch { .. } => "switch",
        ControlCommand::Status => "status",
    }
}
