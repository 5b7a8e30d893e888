//! `lockerroom team`: eleven players against any server, the goalie first, as a base
//! team's `start.sh` does; it stays in the foreground supervising them (a player that
//! dies is restarted with `(reconnect ...)`) until the match ends or Ctrl-C.
//!
//! With `--comms bus` the players are clients of a zenoh router: by default one this
//! command starts on a free loopback port; with `--router tcp/H:P` an existing one
//! (`lockerroom router`, or `zenohd`), for a team spread over machines. The team key
//! comes from `LOCKERROOM_TEAM_KEY` or `--team-key-file`, never from the command line;
//! a team with its own router and no key gets a fresh one for the run.
//!
//! With the first player (`--first 1`) it also starts the team's online coach
//! (`lockerroom coach`, port `--coach-port`), which puts heterogeneous player types on
//! the field players by role before the kick-off and sends formation switches (over the
//! bus with `--comms bus`, as freeform messages with `--comms server`).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Result, anyhow, bail};

use super::player::CommsMode;
use super::supervise::{self, Change, Team, TeamSpec};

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
    /// The first uniform number to start (with --players, a part of the team: the
    /// other part runs elsewhere, started after this one).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=11))]
    pub first: u8,
    /// How many players (11 for a match).
    #[arg(long, default_value_t = 11, value_parser = clap::value_parser!(u8).range(1..=11))]
    pub players: u8,
    /// How team messages travel during play: bus, server (say/hear) or none.
    #[arg(long, value_enum, default_value = "server")]
    pub comms: CommsMode,
    /// The zenoh router to join (`tcp/HOST:PORT`), with --comms bus. Without it, a
    /// router is started here on a free loopback port.
    #[arg(long, value_name = "ENDPOINT")]
    pub router: Option<String>,
    /// A file holding the team key (else the LOCKERROOM_TEAM_KEY environment variable).
    #[arg(long, value_name = "PATH")]
    pub team_key_file: Option<PathBuf>,
    /// Each player writes its match log (formation beliefs, positions, agreements,
    /// bus counters) into DIR when the match ends (`experiment versus` reads them).
    #[arg(long, value_name = "DIR")]
    pub match_logs: Option<PathBuf>,
    /// Each player records its transcript, with every decision, into DIR (for `bench
    /// decide`, and to see what a player did and why).
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// The server's online-coach port (rcssserver `olcoach_port`; default: --port + 2,
    /// 6002 for 6000).
    #[arg(long)]
    pub coach_port: Option<u16>,
    /// Start no coach (the team then keeps its agreement's initial formation, and the
    /// server's assignment of player types by uniform number). The coach is started
    /// with the first player (`--first 1`), and not with --rigid or --comms none.
    #[arg(long)]
    pub no_coach: bool,
    /// The coach's heterogeneous player types (see `lockerroom coach --help`).
    #[arg(long, value_enum, default_value = "by-role")]
    pub player_types: super::coach::PlayerTypes,
}

pub fn run(args: Args) -> Result<()> {
    if u16::from(args.first) + u16::from(args.players) > 12 {
        bail!(
            "--first {} --players {} goes past uniform number 11",
            args.first,
            args.players
        );
    }
    if args.router.is_some() && args.comms != CommsMode::Bus {
        bail!("--router is for --comms bus");
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(run_team(args))
}

async fn run_team(args: Args) -> Result<()> {
    let mut env = Vec::new();
    let mut extra = vec!["--comms".to_string(), args.comms.as_str().to_string()];
    let mut router = None;
    if args.comms == CommsMode::Bus {
        let endpoint = match &args.router {
            Some(ep) => ep.clone(),
            None => {
                let ep = super::bus::free_endpoint()?;
                let r = bus::router::start(&ep)
                    .await
                    .map_err(|e| anyhow!("starting the team's bus router on {ep}: {e}"))?;
                eprintln!("{}: bus router on {ep}", args.team);
                router = Some(r);
                ep
            }
        };
        match &args.team_key_file {
            Some(path) => {
                // Checked here, so a bad file fails once, before any player starts.
                bus::TeamKey::from_file(path).map_err(|e| anyhow!("{e}"))?;
                extra.extend(["--team-key-file".into(), path.display().to_string()]);
            }
            None => match std::env::var(bus::auth::DEFAULT_KEY_ENV) {
                Ok(k) if !k.is_empty() => {
                    env.push((bus::auth::DEFAULT_KEY_ENV.to_string(), k));
                }
                _ if args.router.is_none() => {
                    // The whole team is here, on a router of its own: a key for this run.
                    env.push((
                        bus::auth::DEFAULT_KEY_ENV.to_string(),
                        supervise::random_key()?,
                    ));
                }
                _ => bail!(
                    "a team on a shared router needs its key: set {} or give --team-key-file",
                    bus::auth::DEFAULT_KEY_ENV
                ),
            },
        }
        extra.extend([
            "--bus-mode".into(),
            "client".into(),
            "--bus-connect".into(),
            endpoint,
        ]);
    }
    // What the coach needs of the players' set-up: the team key and the router.
    let key = env
        .iter()
        .find(|(k, _)| k == bus::auth::DEFAULT_KEY_ENV)
        .map(|(_, v)| v.clone());
    let coach_endpoint = extra
        .iter()
        .skip_while(|a| *a != "--bus-connect")
        .nth(1)
        .cloned();
    let spec = TeamSpec {
        team: args.team.clone(),
        host: args.host.clone(),
        port: args.port,
        agreement: args.agreement.clone(),
        rigid: args.rigid,
        idle: false,
        extra,
        env,
        first: args.first,
        players: args.players,
        record_dir: args.record.clone(),
        match_log_dir: args.match_logs.clone(),
    };
    for dir in [&args.record, &args.match_logs].into_iter().flatten() {
        std::fs::create_dir_all(dir).map_err(|e| anyhow!("creating {}: {e}", dir.display()))?;
    }
    let mut team = Team::start(spec).await?;
    // The coach: after the players, since a server takes an online coach only for a team
    // with players on the field.
    let mut coach = None;
    if !args.no_coach && !args.rigid && args.first == 1 && args.comms != CommsMode::None {
        let spec = coach::match_support::MatchCoachSpec {
            team: args.team.clone(),
            host: args.host.clone(),
            olcoach_port: args
                .coach_port
                .unwrap_or_else(|| args.port.saturating_add(2)),
            trainer_port: None,
            agreement: args.agreement.clone(),
            second_half: None,
            // The players' router (the one started here, or --router).
            bus_endpoint: coach_endpoint,
            team_key: match key {
                Some(k) => k,
                None => match &args.team_key_file {
                    Some(p) => std::fs::read_to_string(p)
                        .map_err(|e| anyhow!("reading {}: {e}", p.display()))?
                        .trim_end()
                        .to_string(),
                    None => supervise::random_key()?,
                },
            },
            comms: args.comms.as_str().to_string(),
            shaping_args: Vec::new(),
            state_file: None,
            verbose: 0,
            exe: None,
            player_types: args.player_types.as_str().into(),
        };
        match coach::match_support::MatchCoach::start(spec).await {
            Ok(c) => {
                println!("TEAM {} coach pid={}", args.team, c.pid().unwrap_or(0));
                coach = Some(c);
            }
            Err(e) => eprintln!("{}: no coach: {e}", args.team),
        }
    }
    for (unum, pid) in team.pids() {
        println!(
            "TEAM {} player={unum} pid={}",
            team.spec.team,
            pid.unwrap_or(0)
        );
    }
    println!(
        "TEAM {} players={} connected",
        team.spec.team,
        team.running()
    );
    {
        use std::io::Write;
        let _ = std::io::stdout().flush();
    }
    let result = loop {
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {
                eprintln!("interrupted; stopping the players");
                team.stop(Duration::from_millis(200)).await;
                break Ok(());
            }
            ev = team.next_event() => {
                match team.handle(ev) {
                    Change::Died { unum } => eprintln!("{}: player {unum} died; restarting it", team.spec.team),
                    Change::Back { unum } => {
                        use std::io::Write;
                        println!("TEAM {} player={unum} back", team.spec.team);
                        let _ = std::io::stdout().flush();
                    }
                    Change::Gone { .. } | Change::Nothing => {}
                }
                if team.running() == 0 {
                    eprintln!("{}: all players left (match over)", team.spec.team);
                    break Ok(());
                }
            }
        }
    };
    if let Some(c) = coach {
        for line in c.finish(Duration::from_millis(500)).await {
            println!("{line}");
        }
    }
    if let Some(r) = router {
        let _ = r.close().await;
    }
    result
}
