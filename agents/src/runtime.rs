//! The player process: the rcssserver connection, the team bus, and the agent's cycle.
//!
//! Synch mode (rcssserver `synch_mode`): the agent acts on `(think)` and ends the cycle
//! with `(done)`. Real-time mode: it acts on each `sense_body` (one per 100 ms cycle).
//! The team bus is optional: without it the player plays on its loaded agreement and
//! switches formations by the agreement's rule alone, as the paper's PTS domain allows.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use bridge::connection::{ConnectOptions, Connection, ConnectionError};
use bridge::{PlayMode, ServerMessage};
use bus::{
    BusOptions, Intent, SendContext, Sender, ShapingConfig, TeamBus, TeamKey, TeamMessage,
    TeamName, Transport,
};
use config::comms::{MessageKind, ShapingParams};
use config::{Agreement, FormationSwitch, PlayerTelemetry};

use crate::agent::Agent;
use crate::team::behaviours::{Inbox, Outgoing};
use crate::world::{Vec2, WorldConfig, WorldState};

/// How the team talks during play.
#[derive(Debug, Clone)]
pub enum Comms {
    /// No team communication at all.
    None,
    /// The zenoh team bus.
    Bus(Box<BusSetup>),
    /// rcssserver's own say/hear, 10 characters, rule-compliant.
    Say(ShapingParams),
}

/// The team bus settings for one player.
#[derive(Debug, Clone)]
pub struct BusSetup {
    pub config: bus::BusConfig,
    pub key: TeamKey,
    /// In-play shaping (the agreement's, refined by flags).
    pub shaping: ShapingParams,
    pub stoppages_are_sync_points: bool,
    /// Deterministic delivery ([`bus::session`]'s lockstep), for reproducible matches in
    /// synch mode: one batch per `(think)`, and a round waits for the teammates'.
    pub lockstep: bool,
}

/// One player's options.
#[derive(Debug, Clone)]
pub struct PlayerOptions {
    pub team: String,
    pub goalie: bool,
    pub server: SocketAddr,
    /// rcssserver protocol version to ask for (15..=19).
    pub version: u32,
    pub agreement: Agreement,
    pub rigid: bool,
    /// A team that stands still (the idle opponent): it lines up at its home
    /// positions before kick-off and then does nothing.
    pub idle: bool,
    /// Reconnect as this uniform number (after a crash) instead of a fresh init.
    pub reconnect: Option<u8>,
    /// On a fresh init, the uniform number the server must give (an error otherwise).
    pub expect_unum: Option<u8>,
    pub comms: Comms,
    /// Give up when the server is silent this long.
    pub server_timeout: Duration,
    /// Record every message received and sent to this transcript file (the fixture
    /// format), for the decision-time benchmark and for debugging a match.
    pub record: Option<std::path::PathBuf>,
    /// Print `CONNECTED team=T unum=N side=S` on stdout once connected (a supervisor
    /// starting players in order waits for it, as a base team's `start.sh` sleeps).
    pub announce: bool,
    /// The ball interception to run (analytic by default, or L1's learned one).
    pub interception: crate::agent::Interception,
    /// The match seed. The player's own randomness (its shaping draws) is seeded from
    /// it, its side and its uniform number ([`player_seed`]), so a seeded match replays
    /// and no two players draw alike.
    pub seed: u64,
    /// Write this player's account of the match ([`crate::match_log::PlayerLog`]) here
    /// when it ends.
    pub match_log: Option<std::path::PathBuf>,
}

/// One player's own seed: the match seed mixed with its side and uniform number
/// (SplitMix64's finalizer, Steele, Lea and Flood 2014, so nearby inputs give
/// unrelated seeds).
pub fn player_seed(seed: u64, side: bridge::Side, unum: u8) -> u64 {
    let side = match side {
        bridge::Side::Left => 0u64,
        bridge::Side::Right => 1,
    };
    let mut z = seed ^ (side << 8 | u64::from(unum)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Why the player stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerExit {
    pub unum: Option<u8>,
    pub cycles: u32,
    pub reason: ExitReason,
    /// Per-decision CPU-ish time (wall time from the percept that triggered the decision
    /// to the commands sent), microseconds, for the decision-time benchmark.
    pub decision_us: Vec<u32>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ExitReason {
    /// The match ended (time_over).
    GameOver,
    /// The server went silent.
    ServerGone,
}

#[derive(Debug, thiserror::Error)]
pub enum PlayerError {
    #[error("connection: {0}")]
    Connection(#[from] ConnectionError),
    #[error("team bus: {0}")]
    Bus(#[from] bus::BusError),
    #[error("bad team name for the bus: {0}")]
    TeamName(String),
    #[error(
        "asked for uniform number {want}, the server gave {got} (start the players in order, the goalie first)"
    )]
    WrongUnum { want: u8, got: u8 },
    #[error("recording to {0}: {1}")]
    Record(std::path::PathBuf, std::io::Error),
}

/// Team messages to send at most this often (cycles), besides the ones the internal
/// behaviours ask for.
const BALL_REPORT_PERIOD: u32 = 6;
const TELEMETRY_PERIOD: u32 = 10;

struct Comm {
    bus: Option<TeamBus>,
    say: Option<bus::SayTransport>,
    last_intent: Option<(bool, u32)>,
    last_ball_report: u32,
    last_telemetry: Option<(u32, String, String)>,
    /// A formation switch heard from our online coach as freeform text (rule-compliant
    /// mode), for the next cycle's inbox.
    heard_switch: Option<config::FormationSwitch>,
    /// The agreement version whose shaping the bus was last set up for.
    shaped_for: String,
}

/// How often a restarted player asks again while rcssserver refuses a reconnect in
/// play_on (`(error cannot_reconnect_while_playon)`): about once a cycle.
const RECONNECT_RETRY: Duration = Duration::from_millis(20);

/// `(reconnect TEAM UNUM)`, asked again while the server refuses it during play_on, up
/// to the server timeout: on rcssserver a restarted player comes back at the next
/// stoppage (a kick-in, a goal kick, a free kick).
async fn reconnect(
    opts: &PlayerOptions,
    unum: u8,
    copts: ConnectOptions,
) -> Result<(Connection, bridge::connection::PlayerInit), PlayerError> {
    let deadline = tokio::time::Instant::now() + opts.server_timeout;
    let mut refused = 0u32;
    loop {
        match Connection::reconnect_player(opts.server, &opts.team, unum, copts.clone()).await {
            Err(ConnectionError::Refused(code))
                if code == "cannot_reconnect_while_playon"
                    && tokio::time::Instant::now() < deadline =>
            {
                refused += 1;
                if refused == 1 {
                    tracing::info!(
                        unum,
                        "the server takes no reconnect during play_on; asking again until it stops"
                    );
                }
                tokio::time::sleep(RECONNECT_RETRY).await;
            }
            other => return Ok(other?),
        }
    }
}

/// Run one player until the match ends or the server goes away.
pub async fn run(opts: PlayerOptions) -> Result<PlayerExit, PlayerError> {
    let copts = ConnectOptions::default();
    let (mut conn, init) = match opts.reconnect {
        Some(unum) => reconnect(&opts, unum, copts).await?,
        None => {
            Connection::player(opts.server, &opts.team, opts.version, opts.goalie, copts).await?
        }
    };
    let unum = init.unum.unwrap_or(1);
    if let Some(want) = opts.expect_unum
        && want != unum
    {
        // rcssserver numbers players in connection order; a supervisor that starts
        // them in order relies on it, so a surprise is an error, not a silent swap.
        let _ = conn.send_player(&[bridge::PlayerCommand::Bye]).await;
        return Err(PlayerError::WrongUnum { want, got: unum });
    }
    tracing::info!(team = %opts.team, unum, side = ?init.side, "connected");
    if opts.announce {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        let _ = writeln!(
            out,
            "CONNECTED team={} unum={unum} side={}",
            opts.team,
            init.side.as_str()
        );
        let _ = out.flush();
    }
    // Declare the coach language versions we understand, so rcssserver delivers our
    // online coach's messages instead of `(unsupported_clang)`.
    conn.send_player(&[bridge::PlayerCommand::Clang { min: 7, max: 16 }])
        .await?;
    let mut world = WorldState::new(WorldConfig {
        team_name: opts.team.clone(),
        goalie: opts.goalie,
    });
    world.handle_init(init.side, unum, init.play_mode);
    let mut agent = Agent::new(world, opts.agreement.clone(), unum, opts.goalie, opts.rigid);
    agent.set_interception(opts.interception.clone());

    let mut comm = Comm {
        bus: None,
        say: None,
        last_intent: None,
        last_ball_report: 0,
        last_telemetry: None,
        heard_switch: None,
        shaped_for: String::new(),
    };
    let my_seed = player_seed(opts.seed, init.side, unum);
    match &opts.comms {
        Comms::None => {}
        Comms::Say(shaping) => {
            let cfg = ShapingConfig::from_params(shaping)?.with_seed(my_seed);
            let me = bus::Unum::new(unum)?;
            comm.say = Some(bus::SayTransport::new(me, cfg));
        }
        Comms::Bus(setup) => {
            let team =
                TeamName::new(&opts.team).map_err(|e| PlayerError::TeamName(e.to_string()))?;
            let cfg = ShapingConfig::from_params(&setup.shaping)?
                .with_seed(my_seed)
                .with_stoppages_as_sync_points(setup.stoppages_are_sync_points);
            let me = Sender::Player(bus::Unum::new(unum)?);
            let mut options = BusOptions::new(cfg);
            if setup.lockstep {
                options.lockstep = Some(bus::LockstepOptions::default());
            }
            let mut bus =
                TeamBus::open(&setup.config, team, me, setup.key.clone(), options).await?;
            // A late or restarted player asks the coach for the team's agreement at once.
            if let Ok(Some(r)) = bus.fetch_agreement(Duration::from_millis(300)).await {
                match r.decode::<Agreement>() {
                    Ok(a) => {
                        let v = a.version().to_string();
                        if agent.locker_mut().replace_now(a) {
                            tracing::info!(version = %v, "took the team's agreement from the coach");
                            agent.internal = crate::team::internal::InternalState::new(
                                unum,
                                opts.goalie,
                                agent.locker(),
                                opts.rigid,
                            );
                        }
                    }
                    Err(e) => tracing::warn!(error = %e, "the coach's agreement did not decode"),
                }
            }
            comm.bus = Some(bus);
        }
    }

    let mut recorder = match &opts.record {
        Some(path) => Some(Recorder::create(path, &opts, unum, init.side)?),
        None => None,
    };
    let mut match_log = opts
        .match_log
        .as_ref()
        .map(|_| crate::match_log::PlayerLog::new(&opts.team, unum, init.side));
    let mut synch = false;
    let mut game_over = false;
    let mut decision_us = Vec::with_capacity(8000);
    let mut last_heard = Instant::now();
    loop {
        let msg = match conn.recv_within(Duration::from_millis(500)).await {
            Ok(m) => m,
            Err(ConnectionError::Timeout { .. }) => {
                if game_over && last_heard.elapsed() > Duration::from_secs(1) {
                    let _ = conn.bye().await;
                    write_log(&opts, &match_log);
                    return Ok(finish(&agent, ExitReason::GameOver, decision_us));
                }
                if last_heard.elapsed() > opts.server_timeout {
                    tracing::warn!("the server is silent; leaving");
                    if let Some(log) = match_log.as_mut() {
                        close_log(log, &comm, agent.world.time());
                    }
                    write_log(&opts, &match_log);
                    return Ok(finish(&agent, ExitReason::ServerGone, decision_us));
                }
                continue;
            }
            Err(ConnectionError::Decode(e)) => {
                tracing::warn!(error = %e, "undecodable datagram from the server, skipped");
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        let received = Instant::now();
        last_heard = received;
        if let Some(r) = recorder.as_mut() {
            r.received(&msg, agent.world.time());
        }
        if let ServerMessage::ServerParam(p) = &msg {
            synch = p.synch_mode;
        }
        if let ServerMessage::Hear {
            time,
            heard:
                bridge::server_msg::Heard::Teammate {
                    unum: from,
                    msg: text,
                    ..
                },
        } = &msg
            && let Some(say) = comm.say.as_mut()
            && let Ok(from) = bus::Unum::new(*from)
        {
            say.handle_hear(*time, from, text, None);
        }
        // Rule-compliant mode: our online coach's formation switches come as freeform text.
        if let ServerMessage::Hear {
            heard:
                bridge::server_msg::Heard::OnlineCoach {
                    side,
                    msg: bridge::server_msg::CoachMsg::Freeform(text),
                },
            ..
        } = &msg
            && Some(*side) == agent.world.me().side
        {
            match bus::freeform::decode_switch(text) {
                Ok(sw) => comm.heard_switch = Some(sw),
                Err(e) => tracing::debug!(error = %e, "coach freeform that is not a switch"),
            }
        }
        agent.world.handle_message(&msg);
        let act = match &msg {
            ServerMessage::Think => true,
            ServerMessage::SenseBody(_) => !synch,
            _ => false,
        };
        if agent.world.game().play_mode == PlayMode::TimeOver {
            // The match is over. Keep answering (think) with (done) while the server
            // counts its game_over_wait (in synch mode it waits for everyone), then leave
            // when it falls silent.
            if !game_over {
                game_over = true;
                tracing::info!(cycle = agent.world.time(), "time over");
                if let Some(log) = match_log.as_mut() {
                    close_log(log, &comm, agent.world.time());
                }
                if let Some(b) = comm.bus.take() {
                    let _ = b.close().await;
                }
            }
            if synch && matches!(msg, ServerMessage::Think) {
                let _ = conn.done().await;
            }
            continue;
        }
        if !act {
            continue;
        }
        let (sent, label) = if opts.idle {
            idle_cycle(&mut agent, &mut conn).await?
        } else {
            cycle(&mut agent, &mut comm, &mut conn).await?
        };
        if let Some(log) = match_log.as_mut() {
            let t = &agent.internal;
            log.note(
                agent.world.time(),
                &t.formation.name,
                t.position_map.position_of(t.unum),
                &t.agreement_version,
            );
        }
        if let Some(r) = recorder.as_mut() {
            let me = agent.world.me().pos;
            let ball = agent.world.ball().map(|b| b.pos.value);
            r.decision(label, agent.world.time(), me, ball);
            r.sent(&sent, agent.world.time());
        }
        decision_us.push(received.elapsed().as_micros().min(u128::from(u32::MAX)) as u32);
        if synch {
            conn.done().await?;
        }
    }
}

/// The counters at the end of the match, into the player's log.
fn close_log(log: &mut crate::match_log::PlayerLog, comm: &Comm, time: u32) {
    log.cycles = log.cycles.max(time);
    if let Some(b) = comm.bus.as_ref() {
        log.bus = Some(b.counters());
        log.lockstep = b.lockstep_stats();
    }
    if let Some(s) = comm.say.as_ref() {
        log.say = Some(Transport::counters(s));
    }
}

fn write_log(opts: &PlayerOptions, log: &Option<crate::match_log::PlayerLog>) {
    if let (Some(path), Some(log)) = (&opts.match_log, log)
        && let Err(e) = log.write(path)
    {
        tracing::warn!(path = %path.display(), error = %e, "cannot write the match log");
    }
}

fn finish(agent: &Agent, reason: ExitReason, decision_us: Vec<u32>) -> PlayerExit {
    PlayerExit {
        unum: agent.world.me().unum,
        cycles: agent.world.time(),
        reason,
        decision_us,
    }
}

fn to_f32(v: Vec2) -> (f32, f32) {
    (v.x as f32, v.y as f32)
}

fn from_f32(p: (f32, f32)) -> Vec2 {
    Vec2::new(f64::from(p.0), f64::from(p.1))
}

async fn cycle(
    agent: &mut Agent,
    comm: &mut Comm,
    conn: &mut Connection,
) -> Result<(Vec<bridge::PlayerCommand>, &'static str), PlayerError> {
    agent.world.update_before_decision();
    let cycle = agent.world.time();
    let me_pos = agent.world.me().pos;
    let ctx = SendContext {
        cycle,
        play_mode: bus::PlayMode::from_rcss(agent.world.game().play_mode.as_str()),
        position: Some(to_f32(me_pos)),
    };

    // Teammates' messages.
    let mut inbox = Inbox::default();
    let mut heard: Vec<bus::Heard> = Vec::new();
    if let Some(b) = comm.bus.as_mut() {
        b.set_context(ctx);
        // Deterministic delivery: the teammates' batches of the last round first.
        b.begin_round(cycle).await;
        heard.extend(Transport::receive(b, cycle));
        for r in b.receive_control(cycle) {
            match r.envelope.kind {
                MessageKind::Agreement => match r.decode::<Agreement>() {
                    Ok(a) => inbox.agreement = Some(a),
                    Err(e) => {
                        tracing::warn!(error = %e, "an agreement from the coach did not decode")
                    }
                },
                MessageKind::Formation => match r.decode::<FormationSwitch>() {
                    Ok(sw)
                        if sw.agreement_version == agent.internal.agreement_version
                            || agent.locker().pending_version()
                                == Some(sw.agreement_version.as_str()) =>
                    {
                        inbox.formation_switch = Some((sw.formation, sw.effective_cycle));
                    }
                    Ok(sw) => {
                        tracing::debug!(for_version = %sw.agreement_version, "formation switch for another agreement ignored")
                    }
                    Err(e) => tracing::warn!(error = %e, "a formation switch did not decode"),
                },
                _ => {}
            }
        }
    }
    if let Some(sw) = comm.heard_switch.take()
        && (sw.agreement_version == agent.internal.agreement_version
            || agent.locker().pending_version() == Some(sw.agreement_version.as_str()))
    {
        inbox.formation_switch = Some((sw.formation, sw.effective_cycle));
    }
    if let Some(s) = comm.say.as_mut() {
        s.set_position(Some(to_f32(me_pos)));
        heard.extend(Transport::receive(s, cycle));
    }
    for h in heard {
        let bus::Sender::Player(from) = h.from else {
            continue;
        };
        let from = from.get();
        match h.message {
            TeamMessage::Ball { pos, vel, cycle: c } => {
                agent
                    .world
                    .hear_teammate_ball(from_f32(pos), from_f32(vel), c, 0.8)
            }
            TeamMessage::Intent {
                intent,
                target,
                cycle: c,
            } => agent
                .world
                .hear_teammate_intent(from, intent, from_f32(target), c),
            TeamMessage::RoleSwitch {
                position,
                swap_with,
                cycle: c,
            } => inbox
                .role_switches
                .push((from, position, swap_with.map(|u| u.get()), c)),
            TeamMessage::Mark {
                marker,
                opponent,
                cycle: c,
            } => inbox.marks.push((from, marker.get(), opponent.get(), c)),
            TeamMessage::Pass {
                receiver,
                target,
                cycle: c,
            } => agent
                .world
                .hear_teammate_pass(from, receiver.get(), from_f32(target), c),
        }
    }

    let (decision, outgoing) = agent.decide(inbox);
    // A newly adopted agreement may change which stoppages count as sync points.
    if comm.shaped_for != agent.internal.agreement_version {
        comm.shaped_for = agent.internal.agreement_version.clone();
        let flag = agent
            .locker()
            .current()
            .protocol()
            .stoppages_are_sync_points;
        if let Some(b) = comm.bus.as_mut() {
            b.set_stoppages_are_sync_points(flag);
        }
    }
    let mut cmds = decision.commands.clone();

    // Tell teammates.
    let mut say_msgs: Vec<TeamMessage> = Vec::new();
    for o in outgoing {
        match o {
            Outgoing::RoleSwitch {
                position,
                swap_with,
            } => say_msgs.push(TeamMessage::RoleSwitch {
                position,
                swap_with: swap_with.and_then(|u| bus::Unum::new(u).ok()),
                cycle,
            }),
            Outgoing::Mark { marker, opponent } => {
                if let (Ok(m), Ok(o)) = (bus::Unum::new(marker), bus::Unum::new(opponent)) {
                    say_msgs.push(TeamMessage::Mark {
                        marker: m,
                        opponent: o,
                        cycle,
                    });
                }
            }
        }
    }
    if let Some((to, target)) = decision.passed_to
        && let Ok(r) = bus::Unum::new(to)
    {
        say_msgs.push(TeamMessage::Pass {
            receiver: r,
            target: to_f32(target),
            cycle,
        });
    }
    let intent_changed = comm
        .last_intent
        .is_none_or(|(c, at)| c != decision.chasing || cycle.saturating_sub(at) >= 10);
    if decision.chasing && intent_changed {
        let target = agent.world.interceptions().self_point.unwrap_or(me_pos);
        say_msgs.push(TeamMessage::Intent {
            intent: Intent::GoToBall,
            target: to_f32(target),
            cycle,
        });
    }
    if intent_changed {
        comm.last_intent = Some((decision.chasing, cycle));
    }
    if let Some(b) = agent.world.ball()
        && b.pos.age == 0
        && cycle.saturating_sub(comm.last_ball_report) >= BALL_REPORT_PERIOD
    {
        let vel = b.vel.map(|v| v.value).unwrap_or(Vec2::zeros());
        say_msgs.push(TeamMessage::Ball {
            pos: to_f32(b.pos.value),
            vel: to_f32(vel),
            cycle,
        });
        comm.last_ball_report = cycle;
    }
    if let Some(b) = comm.bus.as_mut() {
        for m in &say_msgs {
            if let Err(e) = Transport::publish(b, m, &ctx) {
                tracing::debug!(error = %e, "publish failed");
            }
        }
        let t = &agent.internal;
        let due = comm.last_telemetry.as_ref().is_none_or(|(c, v, f)| {
            cycle.saturating_sub(*c) >= TELEMETRY_PERIOD
                || *v != t.agreement_version
                || *f != t.formation.name
        });
        if due {
            let report = PlayerTelemetry {
                unum: t.unum,
                cycle,
                agreement_version: t.agreement_version.clone(),
                agreement_hash: t.agreement_hash.clone(),
                agreement_adopted_cycle: t.agreement_adopted_cycle,
                formation: t.formation.name.clone(),
                formation_adopted_cycle: t.formation.adopted_cycle,
                position: t.position_map.position_of(t.unum),
            };
            if let Err(e) = b.publish_telemetry(&format!("player/{}", t.unum), &report) {
                tracing::debug!(error = %e, "telemetry publish failed");
            }
            comm.last_telemetry =
                Some((cycle, t.agreement_version.clone(), t.formation.name.clone()));
        }
        // This round's batch goes out before the `(done)` (deterministic delivery):
        // the puts run on the bus's own thread, and this waits for them without
        // blocking the loop. Without lockstep nothing waits on the network.
        if let Err(e) = b.end_round() {
            tracing::debug!(error = %e, "batch publish failed");
        }
        if b.lockstep_stats().is_some() {
            b.flush().await;
        }
    }
    if let Some(s) = comm.say.as_mut() {
        for m in &say_msgs {
            let _ = Transport::publish(s, m, &ctx);
        }
        if let Some(text) = s.poll_say() {
            let _ = cmds.set_say(text);
        }
    }

    let list = cmds.to_player_commands();
    conn.send_player(&list).await?;
    agent.world.commands_sent(&cmds);
    Ok((list, decision.label))
}

/// The idle team's cycle: line up before kick-off, then stand.
async fn idle_cycle(
    agent: &mut Agent,
    conn: &mut Connection,
) -> Result<(Vec<bridge::PlayerCommand>, &'static str), PlayerError> {
    agent.world.update_before_decision();
    let mut cmds = crate::world::Commands::new();
    if agent.world.game().can_move() && agent.world.me().counters.r#move == 0 {
        let home = agent.internal.target.home;
        let p = agent.world.from_ours(Vec2::new(home.x.min(-1.0), home.y));
        let _ = cmds.set_body(crate::world::BodyCommand::move_to(agent.world.me().side, p));
    }
    let list = cmds.to_player_commands();
    conn.send_player(&list).await?;
    agent.world.commands_sent(&cmds);
    Ok((list, "idle"))
}

/// Writes the transcript of a player's connection (`<`/`>` lines, like the fixtures).
/// The file is written by a thread of its own, so a slow disk never holds up a cycle;
/// dropping the recorder flushes and closes it.
struct Recorder {
    tx: Option<std::sync::mpsc::Sender<String>>,
    writer: Option<std::thread::JoinHandle<()>>,
    buf: Vec<u8>,
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

impl Recorder {
    fn create(
        path: &std::path::Path,
        opts: &PlayerOptions,
        unum: u8,
        side: bridge::Side,
    ) -> Result<Self, PlayerError> {
        use std::io::Write;
        let f = std::fs::File::create(path).map_err(|e| PlayerError::Record(path.to_owned(), e))?;
        let mut out = std::io::BufWriter::new(f);
        let init = bridge::PlayerCommand::Init {
            team: opts.team.as_str().into(),
            version: Some(f64::from(opts.version)),
            goalie: opts.goalie,
        };
        let reply = ServerMessage::InitPlayer {
            side,
            unum,
            play_mode: PlayMode::BeforeKickOff,
        };
        let _ = writeln!(out, "# recorded by lockerroom player");
        let _ = writeln!(
            out,
            "> 6000 0 {}",
            String::from_utf8_lossy(&init.to_bytes())
        );
        let _ = writeln!(
            out,
            "< 6000 0 {}",
            String::from_utf8_lossy(&reply.to_bytes())
        );
        let (tx, rx) = std::sync::mpsc::channel::<String>();
        let writer = std::thread::Builder::new()
            .name("transcript".into())
            .spawn(move || {
                for line in rx {
                    if writeln!(out, "{line}").is_err() {
                        return;
                    }
                }
                let _ = out.flush();
            })
            .map_err(|e| PlayerError::Record(path.to_owned(), e))?;
        Ok(Recorder {
            tx: Some(tx),
            writer: Some(writer),
            buf: Vec::with_capacity(4096),
        })
    }

    fn write(&mut self, line: String) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(line);
        }
    }

    fn line(&mut self, dir: char, time: u32) {
        let text = String::from_utf8_lossy(&self.buf).replace('\n', "\\n");
        self.write(format!("{dir} 6000 {time} {text}"));
    }

    fn received(&mut self, msg: &ServerMessage, time: u32) {
        self.buf.clear();
        msg.encode(&mut self.buf);
        self.line('<', time);
    }

    fn decision(&mut self, label: &str, time: u32, me: Vec2, ball: Option<Vec2>) {
        let label = if label.is_empty() { "-" } else { label };
        let ball = ball
            .map(|b| format!("{:.1} {:.1}", b.x, b.y))
            .unwrap_or_else(|| "? ?".into());
        self.write(format!(
            "# decision {time} {label} me {:.1} {:.1} ball {ball}",
            me.x, me.y
        ));
    }

    fn sent(&mut self, cmds: &[bridge::PlayerCommand], time: u32) {
        if cmds.is_empty() {
            return;
        }
        self.buf.clear();
        for c in cmds {
            c.encode(&mut self.buf);
        }
        self.line('>', time);
    }
}
