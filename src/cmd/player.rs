//! `lockerroom player`: one player as its own process, against any rcssserver.

use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::time::Duration;

use agents::runtime::{BusSetup, Comms, ExitReason, PlayerOptions};
use anyhow::{Context, Result, anyhow, bail};
use config::Agreement;

/// How team messages travel during play.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CommsMode {
    /// The zenoh team bus (the default).
    Bus,
    /// rcssserver's say/hear, 10 characters a message (rule-compliant).
    Server,
    /// No team messages.
    None,
}

impl CommsMode {
    /// The flag's value, for a child's command line.
    pub fn as_str(self) -> &'static str {
        match self {
            CommsMode::Bus => "bus",
            CommsMode::Server => "server",
            CommsMode::None => "none",
        }
    }
}

/// How the bus delivers in-play messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Delivery {
    /// As they arrive (the default).
    Asap,
    /// Deterministic, for reproducible matches in synch mode: one batch per player per
    /// cycle, and a player thinks once it has its teammates' batches of the cycle before
    /// (or a 2 s timeout, counted; a teammate that timed out is not waited for again
    /// until it is heard). The batches are all sent before the round's (think), so the
    /// wait is only their transit, unless a teammate is gone.
    Lockstep,
}

impl Delivery {
    /// The flag's value, for a child's command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Delivery::Asap => "asap",
            Delivery::Lockstep => "lockstep",
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The team name (rcssserver's `init TEAM`).
    #[arg(long)]
    pub team: String,
    /// The uniform number this process plays: with --reconnect, the one to take back;
    /// otherwise the number the server must give (rcssserver assigns numbers in
    /// connection order, so start players in order), and a different one is an error.
    #[arg(long)]
    pub unum: Option<u8>,
    /// Connect as the goalie.
    #[arg(long)]
    pub goalie: bool,
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    #[arg(long, default_value_t = 6000)]
    pub port: u16,
    /// rcssserver protocol version.
    #[arg(long, default_value_t = 19, value_parser = clap::value_parser!(u32).range(15..=19))]
    pub version: u32,
    /// The locker-room agreement file (or a shipped name: default, attacking).
    #[arg(long)]
    pub agreement: Option<PathBuf>,
    /// The paper's rigid baseline: fixed home positions, no ball reaction within the
    /// range, no role switching, no set plays.
    #[arg(long)]
    pub rigid: bool,
    /// Stand still: line up at home before kick-off, then do nothing (a test opponent).
    #[arg(long)]
    pub idle: bool,
    /// Reconnect (rcssserver `reconnect TEAM UNUM`) instead of a fresh init.
    #[arg(long, requires = "unum")]
    pub reconnect: bool,
    /// How team messages travel during play.
    #[arg(long, value_enum, default_value = "bus")]
    pub comms: CommsMode,
    /// The match seed: this player's own draws (its shaping) are seeded from it, its side
    /// and its uniform number.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write this player's account of the match (formation belief, position and
    /// agreement per cycle, bus counters per kind) to this JSON file when it ends.
    #[arg(long)]
    pub match_log: Option<PathBuf>,
    /// How the bus delivers in-play messages (with --comms bus).
    #[arg(long, value_enum, default_value = "asap")]
    pub bus_delivery: Delivery,
    /// Record the connection's transcript (received and sent datagrams) to this file.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Leave when the server is silent this many seconds.
    #[arg(long, default_value_t = 30)]
    pub server_timeout: u64,
    #[command(flatten)]
    pub bus: bus::BusArgs,
    /// The ball interception: the analytic model, or L1's learned h1.
    #[arg(long, value_enum, default_value = "analytic")]
    pub interception: InterceptionArg,
    /// h1's model file for `--interception learned` (default: the shipped
    /// `learn/models/interception.json`, compiled in).
    #[arg(long)]
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub tpot: super::learn::tpot_player::TpotArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InterceptionArg {
    Analytic,
    Learned,
}

/// The interception a player runs, with h1 loaded and checked (a bad model file is an
/// error naming the file and the field, before the player connects).
pub fn interception(
    kind: InterceptionArg,
    model: Option<&std::path::Path>,
) -> Result<agents::agent::Interception> {
    use learn::layer::Hypothesis;
    Ok(match kind {
        InterceptionArg::Analytic => agents::agent::Interception::Analytic,
        InterceptionArg::Learned => {
            let h = match model {
                Some(p) => Hypothesis::load(p)?,
                None => {
                    Hypothesis::from_json(learn::l1::SHIPPED_MODEL, learn::l1::SHIPPED_MODEL_PATH)?
                }
            };
            agents::agent::Interception::Learned(std::sync::Arc::new(h))
        }
    })
}

pub fn load_agreement(path: Option<&PathBuf>) -> Result<Agreement> {
    match path {
        None => Ok(Agreement::default_shipped()),
        Some(p) => Agreement::load_file_or_shipped(p).map_err(|e| anyhow!("{e}")),
    }
}

/// The server's address from `--host` and `--port` (the player's and the coach's).
pub(crate) fn resolve(host: &str, port: u16) -> Result<SocketAddr> {
    (host, port)
        .to_socket_addrs()
        .with_context(|| format!("resolving {host}:{port}"))?
        .next()
        .ok_or_else(|| anyhow!("{host}:{port} resolves to no address"))
}

pub fn run(args: Args) -> Result<()> {
    let agreement = load_agreement(args.agreement.as_ref())?;
    let interception = interception(args.interception, args.model.as_deref())?;
    // L3's table, read and checked before the player connects.
    let tpot = super::learn::tpot_player::setup(&args.tpot, &agreement, args.unum, args.seed)?;
    let server = resolve(&args.host, args.port)?;
    let proto = agreement.protocol().clone();
    let comms = match args.comms {
        CommsMode::None => Comms::None,
        CommsMode::Bus if !args.bus.enabled() => Comms::None,
        CommsMode::Server => Comms::Say(args.bus.shaping_params(Some(&proto.during_play))),
        CommsMode::Bus => {
            let key = args
                .bus
                .team_key()
                .map_err(|e| anyhow!("{e} (or run with --no-bus)"))?;
            Comms::Bus(Box::new(BusSetup {
                config: args.bus.bus_config(),
                key,
                shaping: args.bus.shaping_params(Some(&proto.during_play)),
                stoppages_are_sync_points: proto.stoppages_are_sync_points,
                lockstep: args.bus_delivery == Delivery::Lockstep,
            }))
        }
    };
    let opts = PlayerOptions {
        team: args.team.clone(),
        goalie: args.goalie,
        server,
        version: args.version,
        agreement,
        rigid: args.rigid,
        idle: args.idle,
        reconnect: if args.reconnect { args.unum } else { None },
        expect_unum: if args.reconnect { None } else { args.unum },
        comms,
        server_timeout: Duration::from_secs(args.server_timeout),
        announce: true,
        record: args.record.clone(),
        interception,
        seed: args.seed,
        match_log: args.match_log.clone(),
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let exit = rt.block_on(agents::runtime::run(opts));
    // The table is written whatever ended the game: what was learned is kept.
    if let Some(t) = &tpot {
        t.save()?;
    }
    let exit = exit.map_err(|e| anyhow!("{e}"))?;
    if let Ok(path) = std::env::var("LOCKERROOM_DECISION_TIMES") {
        // For the decision-time benchmark: one line of microseconds per decision.
        let text: String = exit.decision_us.iter().map(|u| format!("{u}\n")).collect();
        std::fs::write(&path, text).with_context(|| format!("writing {path}"))?;
    }
    match exit.reason {
        ExitReason::GameOver => Ok(()),
        ExitReason::ServerGone => bail!("the server went silent at cycle {}", exit.cycles),
    }
}
