//! `lockerroom coach`: the team's online coach, and the operator's switch and status.
//!
//! - `coach --team NAME [--agreement FILE [--watch]] [--host H --port 6002] [--comms bus|server]
//!   [--state FILE] [bus flags]`: connects to the server's online-coach port, follows the
//!   game, and at every sync point publishes the agreement and the formation (see the
//!   `coach` crate). With `--watch` every valid save of FILE is pushed; an invalid one is
//!   logged (`file:line:col: field: why`) and changes nothing. At the end it prints the
//!   `ADOPTED team=NAME agreement=VERSION players=K/11 by_cycle=N` lines of its tally.
//! - `coach switch --team NAME FORMATION [bus flags]`: asks the running coach to switch at
//!   the next sync point; prints its answer, fails if it refuses.
//! - `coach status --team NAME [bus flags]`: prints the running coach's state.

use super::player::resolve;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, anyhow, bail};
use coach::control::{self, ControlCommand, ControlOutcome, PushTiming};
use coach::{BusSetup, CoachOptions, SwitchChannel};
use config::Agreement;

/// The coach, and the operator's commands to a running one.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Operator>,
    // Boxed: the run flags (bus flags included) would make this the largest variant of
    // the binary's command enum by far.
    #[command(flatten)]
    run: Box<RunArgs>,
}

// Parsed once per run: the size difference between variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, clap::Subcommand)]
enum Operator {
    /// Ask the team's running coach to switch formation at the next sync point.
    Switch(SwitchArgs),
    /// Print the team's running coach's state.
    Status(StatusArgs),
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    /// The team to coach (rcssserver's team name).
    #[arg(long, required = true)]
    team: Option<String>,
    /// The locker-room agreement (a TOML file, or a shipped name: default, attacking).
    #[arg(long)]
    agreement: Option<PathBuf>,
    /// Watch the agreement file and push every valid change.
    #[arg(long, requires = "agreement")]
    watch: bool,
    /// When a watched change is published: next (sync point) or half-time.
    #[arg(long, default_value = "next", value_parser = PushTiming::parse)]
    push_at: PushTiming,
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// The online-coach port (rcssserver `olcoach_port`).
    #[arg(long, default_value_t = 6002)]
    port: u16,
    /// The trainer port (rcssserver `coach_port`), tried when the online-coach side is
    /// taken (a crashed coach's slot) and the server allows a trainer.
    #[arg(long)]
    trainer_port: Option<u16>,
    /// Connect as the trainer instead (experiments; needs server::coach_w_referee).
    #[arg(long, requires = "trainer_port")]
    trainer: bool,
    /// rcssserver protocol version.
    #[arg(long, default_value_t = 19, value_parser = clap::value_parser!(u32).range(15..=19))]
    version: u32,
    /// How formation switches travel: bus, or server (rcssserver freeform, rule-compliant).
    /// (`none` is refused: a coach must reach its team somehow.)
    #[arg(long, value_enum, default_value = "bus")]
    comms: super::player::CommsMode,
    /// A state file: a restarted coach resumes from it.
    #[arg(long)]
    state: Option<PathBuf>,
    /// Leave when the server is silent this many seconds.
    #[arg(long, default_value_t = 30)]
    server_timeout: u64,
    /// Give up connecting to the server after this many seconds.
    #[arg(long, default_value_t = 300)]
    connect_timeout: u64,
    /// Heterogeneous player types before the kick-off: `by-role` puts the fastest types
    /// on the back line, then the forwards, then the midfield (as base teams' coaches
    /// do); `default` asks for none (rcssserver then hands out types 0, 1, 2, ... in
    /// uniform-number order at the kick-off, unless `allow_mult_default_type`).
    #[arg(long, value_enum, default_value = "by-role")]
    player_types: PlayerTypes,
    #[command(flatten)]
    bus: bus::BusArgs,
}

/// The coach's choice of heterogeneous player types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlayerTypes {
    /// The fastest types by role (`coach::hetero`).
    ByRole,
    /// None asked for: the server's own assignment.
    Default,
}

impl PlayerTypes {
    /// The flag's value.
    pub fn as_str(self) -> &'static str {
        match self {
            PlayerTypes::ByRole => "by-role",
            PlayerTypes::Default => "default",
        }
    }
}

#[derive(Debug, clap::Args)]
struct SwitchArgs {
    /// The team whose coach to ask.
    #[arg(long)]
    team: String,
    /// The formation (one of the agreement's).
    formation: String,
    /// Seconds to wait for the coach's answer.
    #[arg(long, default_value_t = 10.0)]
    timeout: f64,
    #[command(flatten)]
    bus: bus::BusArgs,
}

#[derive(Debug, clap::Args)]
struct StatusArgs {
    /// The team whose coach to ask.
    #[arg(long)]
    team: String,
    /// Seconds to wait for the coach's answer.
    #[arg(long, default_value_t = 10.0)]
    timeout: f64,
    #[command(flatten)]
    bus: bus::BusArgs,
}

/// Runs `lockerroom coach`.
pub fn run(args: Args) -> Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    match args.command {
        Some(Operator::Switch(a)) => {
            let cmd = ControlCommand::Switch {
                formation: a.formation.clone(),
            };
            let answer = rt.block_on(send(&a.team, &a.bus, cmd, a.timeout))?;
            println!("{answer}");
            Ok(())
        }
        Some(Operator::Status(a)) => {
            let answer = rt.block_on(send(&a.team, &a.bus, ControlCommand::Status, a.timeout))?;
            print!("{answer}");
            Ok(())
        }
        None => rt.block_on(coach_main(*args.run)),
    }
}

/// Sends one control command over a short-lived bus session and returns the coach's
/// acceptance message; a refusal is an error carrying the coach's reason.
pub async fn send(
    team: &str,
    bus: &bus::BusArgs,
    cmd: ControlCommand,
    timeout: f64,
) -> Result<String> {
    let team = bus::TeamName::new(team)?;
    let key = bus.team_key()?;
    let session = bus::zenoh::open(bus.bus_config().to_zenoh()?)
        .await
        .map_err(|e| anyhow!("zenoh: {e}"))?;
    let timeout = Duration::from_secs_f64(timeout.max(0.1));
    let outcome = control::request(&session, &team, &key, cmd, timeout).await;
    let _ = session.close().await;
    match outcome? {
        ControlOutcome::Accepted(m) => Ok(m),
        ControlOutcome::Refused(why) => bail!("refused by the coach of {team}:\n{why}"),
    }
}

/// Loads `path`, or the shipped agreement of that name when no such file exists:
/// (agreement, origin).
pub fn load_agreement(path: Option<&Path>) -> Result<(Agreement, String)> {
    let Some(p) = path else {
        return Ok((
            Agreement::default_shipped(),
            "default (built in)".to_owned(),
        ));
    };
    let (origin, text) = Agreement::read_source(p).map_err(|e| anyhow!("{e}"))?;
    let a = Agreement::from_str(&text, &origin).map_err(|e| anyhow!("{e}"))?;
    Ok((a, origin))
}

async fn coach_main(a: RunArgs) -> Result<()> {
    let team = a
        .team
        .clone()
        .ok_or_else(|| anyhow!("--team is required"))?;
    let (agreement, origin) = load_agreement(a.agreement.as_deref())?;
    let switches = match a.comms {
        super::player::CommsMode::Bus => SwitchChannel::Bus,
        super::player::CommsMode::Server => SwitchChannel::Server,
        super::player::CommsMode::None => {
            bail!("--comms none leaves the coach no way to reach its team: use bus or server")
        }
    };
    let bus = if a.bus.enabled() {
        let key = a
            .bus
            .team_key()
            .map_err(|e| anyhow!("{e} (or run with --no-bus)"))?;
        Some(BusSetup {
            config: a.bus.bus_config(),
            key,
            shaping: a
                .bus
                .shaping_params(Some(&agreement.protocol().during_play)),
        })
    } else {
        None
    };
    if bus.is_none() && switches == SwitchChannel::Bus {
        tracing::warn!("no bus and --comms bus: this coach can only watch");
    }
    let watch = if a.watch {
        let p = a
            .agreement
            .clone()
            .ok_or_else(|| anyhow!("--watch needs --agreement FILE"))?;
        if !p.exists() {
            bail!("--watch needs a file; {} is not one", p.display());
        }
        Some(p)
    } else {
        None
    };
    let opts = CoachOptions {
        team,
        olcoach: resolve(&a.host, a.port)?,
        trainer: a.trainer_port.map(|p| resolve(&a.host, p)).transpose()?,
        trainer_first: a.trainer,
        version: a.version,
        agreement,
        origin,
        watch,
        watch_timing: a.push_at,
        switches,
        bus,
        state_file: a.state.clone(),
        server_timeout: Duration::from_secs(a.server_timeout),
        connect_timeout: Duration::from_secs(a.connect_timeout),
        announce: true,
        player_types: a.player_types == PlayerTypes::ByRole,
    };
    let exit = coach::run(opts).await.map_err(|e| anyhow!("{e}"))?;
    for line in &exit.adopted {
        println!("{line}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    #[test]
    fn run_and_operator_forms_parse() {
        let c = Cli::try_parse_from([
            "x",
            "--team",
            "Alpha",
            "--agreement",
            "default",
            "--watch",
            "--push-at",
            "half-time",
            "--port",
            "7002",
            "--comms",
            "server",
        ])
        .unwrap();
        assert!(c.args.command.is_none());
        assert_eq!(c.args.run.push_at, PushTiming::HalfTime);
        assert_eq!(c.args.run.port, 7002);
        let s = Cli::try_parse_from([
            "x",
            "switch",
            "--team",
            "Alpha",
            "2-4-4",
            "--bus-connect",
            "tcp/127.0.0.1:1",
        ])
        .unwrap();
        assert!(matches!(s.args.command, Some(Operator::Switch(ref a)) if a.formation == "2-4-4"));
        assert!(
            Cli::try_parse_from(["x"]).is_err(),
            "--team is required to run"
        );
        assert!(
            Cli::try_parse_from(["x", "--team", "A", "--watch"]).is_err(),
            "--watch needs --agreement"
        );
    }

    #[test]
    fn agreements_load_from_files_or_names() {
        let (a, origin) = load_agreement(Some(Path::new("attacking"))).unwrap();
        assert_eq!(a.version(), "attacking-v1");
        assert_eq!(origin, "config/agreements/attacking.toml");
        let err = load_agreement(Some(Path::new("/no/such.toml")))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("/no/such.toml") && err.contains("no shipped agreement"),
            "{err}"
        );
    }
}
