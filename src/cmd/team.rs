//! `lockerroom team`: eleven players against any server, the goalie first, as a base
//! team's `start.sh` does; it stays in the foreground supervising them until the match
//! ends or Ctrl-C.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Result, bail};

use super::supervise::{self, TeamSpec};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long)]
    pub team: String,
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    #[arg(long, default_value_t = 6000)]
    pub port: u16,
    /// The locker-room agreement file (or a shipped name).
    #[arg(long)]
    pub agreement: Option<PathBuf>,
    /// The paper's rigid baseline team.
    #[arg(long)]
    pub rigid: bool,
    /// How many players (11 for a match).
    #[arg(long, default_value_t = 11, value_parser = clap::value_parser!(u8).range(1..=11))]
    pub players: u8,
    /// How team messages travel during play: bus, server (say/hear) or none.
    #[arg(long, default_value = "server")]
    pub comms: String,
}

pub fn run(args: Args) -> Result<()> {
    if !["bus", "server", "none"].contains(&args.comms.as_str()) {
        bail!("--comms must be bus, server or none, not `{}`", args.comms);
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let mut env = Vec::new();
        let mut extra = vec!["--comms".to_string(), args.comms.clone()];
        if args.comms == "bus" {
            // Against an outside server the bus is the team's own: a key for this run.
            env.push(("LOCKERROOM_TEAM_KEY".to_string(), supervise::random_key()?));
            extra.push("--bus-mode".into());
            extra.push("peer".into());
        }
        let spec = TeamSpec {
            team: args.team.clone(),
            host: args.host.clone(),
            port: args.port,
            agreement: args.agreement.clone(),
            rigid: args.rigid,
            idle: false,
            extra,
            env,
            players: args.players,
            record_dir: None,
        };
        let mut players = supervise::start_team(&spec).await?;
        eprintln!("{}: {} players connected", spec.team, players.len());
        loop {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {
                    eprintln!("interrupted; stopping the players");
                    supervise::stop_all(&mut players, Duration::from_millis(200)).await;
                    return Ok(());
                }
                _ = tokio::time::sleep(Duration::from_millis(500)) => {
                    if supervise::supervise_once(&spec, &mut players, false).await == 0 {
                        eprintln!("{}: all players left (match over)", spec.team);
                        return Ok(());
                    }
                }
            }
        }
    })
}
