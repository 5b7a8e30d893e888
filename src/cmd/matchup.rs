//! `lockerroom match`: a whole match on the embedded server.
//!
//! It starts the embedded rcssserver-compatible server in synch mode (in this process),
//! a zenoh router for the two teams' buses, and 22 player processes (the goalie first,
//! left team then right team); shows progress; prints the result line
//! `RESULT left=NAME right=NAME score=L-R cycles=N`; and writes the logs to `./logs/`.
//! `--games N` plays N games with consecutive seeds and prints a summary table.
//! Each flexible team has its coach (`lockerroom coach`, a child process like the
//! players, connected to the server's online-coach port); `--left-second-half B.toml`
//! pushes B to the left coach during the first half, so the team adopts it at the
//! second-half kick-off, and one `ADOPTED team=NAME agreement=VERSION players=K/11
//! by_cycle=N` line per team and agreement follows the result line.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use server::net::{MatchResult, ServerConfig};

use super::supervise::{self, PlayerProc, TeamSpec};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The left team: a locker-room agreement file, a shipped name, `rigid` (the paper's
    /// rigid baseline) or `idle` (a team that stands still).
    #[arg(long)]
    pub left: Option<String>,
    /// The right team: as --left.
    #[arg(long)]
    pub right: Option<String>,
    #[arg(long, default_value = "Alpha")]
    pub left_name: String,
    #[arg(long, default_value = "Beta")]
    pub right_name: String,
    /// Seed of the first game (game k uses seed + k - 1).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of a half, in cycles (rcssserver's half_time is in seconds of 10 cycles).
    #[arg(long, default_value_t = 3000)]
    pub half_time: u32,
    /// Real-time mode (100 ms cycles) instead of synch mode.
    #[arg(long)]
    pub realtime: bool,
    /// Play this many games and print a summary table.
    #[arg(long, default_value_t = 1)]
    pub games: u32,
    /// Where the logs go.
    #[arg(long, default_value = "logs")]
    pub logs: PathBuf,
    /// How team messages travel during play: bus (zenoh, shaped), server (say/hear) or none.
    #[arg(long, default_value = "bus")]
    pub comms: String,
    /// Extra rcssserver settings (`server::key=value`, `player::key=value`).
    #[arg(value_name = "server::KEY=VALUE")]
    pub settings: Vec<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Watch in the browser: serve the live web monitor on this address.
    #[arg(long, num_args = 0..=1, default_missing_value = "127.0.0.1:8080")]
    pub watch: Option<std::net::SocketAddr>,
    /// Every player records its transcript into this directory (for `bench decide`).
    #[arg(long)]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub shaping: ShapingFlags,
    /// The left team's second-half agreement (a file or a shipped name): pushed to its
    /// coach during the first half and adopted at the second-half kick-off (needs --comms bus).
    #[arg(long)]
    pub left_second_half: Option<PathBuf>,
    /// As --left-second-half, for the right team.
    #[arg(long)]
    pub right_second_half: Option<PathBuf>,
    /// Play without the two coaches.
    #[arg(long, conflicts_with_all = ["left_second_half", "right_second_half"])]
    pub no_coach: bool,
    /// The left team's ball interception: analytic, or L1's learned h1 (the shipped model).
    #[arg(long, value_enum, default_value = "analytic")]
    pub left_interception: super::player::InterceptionArg,
    /// As --left-interception, for the right team.
    #[arg(long, value_enum, default_value = "analytic")]
    pub right_interception: super::player::InterceptionArg,
}

/// The in-play shaping flags passed to every player (see `lockerroom player --help`).
#[derive(Debug, Clone, clap::Args)]
pub struct ShapingFlags {
    /// Shaping profile during play: full, rcss, lossy or silent.
    #[arg(long = "shaping")]
    pub shaping: Option<String>,
    /// Arrival probability q.
    #[arg(long = "shaping-q")]
    pub shaping_q: Option<f64>,
    /// Rate limit X/Y.
    #[arg(long = "shaping-rate")]
    pub shaping_rate: Option<String>,
    /// Latency in cycles.
    #[arg(long = "shaping-latency")]
    pub shaping_latency: Option<u32>,
}

impl ShapingFlags {
    fn args(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(s) = &self.shaping {
            v.extend(["--shaping".to_string(), s.clone()]);
        }
        if let Some(q) = self.shaping_q {
            v.extend(["--shaping-q".to_string(), q.to_string()]);
        }
        if let Some(r) = &self.shaping_rate {
            v.extend(["--shaping-rate".to_string(), r.clone()]);
        }
        if let Some(l) = self.shaping_latency {
            v.extend(["--shaping-latency".to_string(), l.to_string()]);
        }
        v
    }
}

/// One side's set-up.
#[derive(Debug, Clone)]
struct Side {
    name: String,
    agreement: Option<PathBuf>,
    rigid: bool,
    idle: bool,
}

fn side(name: &str, spec: Option<&String>) -> Result<Side> {
    let plain = |rigid, idle| Side {
        name: name.into(),
        agreement: None,
        rigid,
        idle,
    };
    match spec.map(String::as_str) {
        None => Ok(plain(false, false)),
        Some("rigid") => Ok(plain(true, false)),
        Some("idle") => Ok(plain(false, true)),
        Some(file) => {
            // Validate now, so a bad file fails before anything starts.
            let p = PathBuf::from(file);
            super::player::load_agreement(Some(&p))
                .with_context(|| format!("agreement for {name}"))?;
            Ok(Side {
                agreement: Some(p),
                ..plain(false, false)
            })
        }
    }
}

fn free_tcp_port() -> Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("finding a free port")?;
    Ok(l.local_addr()?.port())
}

pub fn run(args: Args) -> Result<()> {
    if !["bus", "server", "none"].contains(&args.comms.as_str()) {
        bail!("--comms must be bus, server or none, not `{}`", args.comms);
    }
    if args.games == 0 {
        bail!("--games must be at least 1");
    }
    if args.left_name == args.right_name {
        bail!("the two teams need different names");
    }
    let left = side(&args.left_name, args.left.as_ref())?;
    let right = side(&args.right_name, args.right.as_ref())?;
    for (s, second) in [
        (&left, &args.left_second_half),
        (&right, &args.right_second_half),
    ] {
        if let Some(p) = second {
            if args.comms != "bus" {
                bail!("a second-half agreement travels on the bus: use --comms bus");
            }
            if s.rigid || s.idle {
                bail!(
                    "{} has no coach (rigid or idle) to push a second-half agreement to",
                    s.name
                );
            }
            // Validate now, with file:line errors, before anything starts.
            super::player::load_agreement(Some(p))
                .with_context(|| format!("second-half agreement for {}", s.name))?;
        }
    }
    std::fs::create_dir_all(&args.logs)
        .with_context(|| format!("creating {}", args.logs.display()))?;
    if let Some(dir) = &args.record {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let mut results = Vec::new();
    for g in 0..args.games {
        let seed = args.seed + u64::from(g);
        let (r, adopted) = rt.block_on(play_one(&args, &left, &right, seed))?;
        println!("{}", r.result_line());
        for line in adopted {
            println!("{line}");
        }
        results.push((seed, r));
    }
    if args.games > 1 {
        print_table(&left, &right, &results);
    }
    Ok(())
}

fn server_config(args: &Args, seed: u64) -> Result<ServerConfig> {
    let mut config = ServerConfig {
        seed,
        ..ServerConfig::default()
    };
    let sp = &mut config.server;
    sp.synch_mode = !args.realtime;
    sp.auto_mode = true;
    // rcssserver's half_time is in seconds: cycles * simulator_step / 1000.
    sp.half_time = i32::try_from(
        u64::from(args.half_time) * u64::try_from(sp.simulator_step.max(1)).unwrap_or(100) / 1000,
    )
    .map_err(|_| anyhow!("--half-time {} is too long", args.half_time))?;
    sp.nr_extra_halfs = 0;
    sp.penalty_shoot_outs = false;
    sp.game_over_wait = 10;
    sp.kick_off_wait = 20;
    sp.connect_wait = 600;
    sp.port = 0;
    sp.coach_port = 0;
    sp.olcoach_port = 0;
    let logs = format!("{}/", args.logs.display());
    sp.game_log_dir = logs.clone();
    sp.text_log_dir = logs;
    for s in &args.settings {
        config
            .server
            .apply_assignment(&mut config.player, s)
            .map_err(|e| anyhow!("setting `{s}`: {e}"))?;
    }
    Ok(config)
}

async fn play_one(
    args: &Args,
    left: &Side,
    right: &Side,
    seed: u64,
) -> Result<(MatchResult, Vec<String>)> {
    let config = server_config(args, seed)?;
    // The server writes the game and text logs (rcssserver's .rcg/.rcl) and, with
    // --watch, feeds the web monitor.
    let (frames, _web) = match args.watch {
        Some(addr) => {
            let hub = monitor::MonitorHub::new(if args.realtime { 1 } else { 5 });
            let web = monitor::serve(addr, hub.clone())
                .await
                .context("starting the web monitor")?;
            eprintln!("watch the match at {}", web.url());
            (
                Some(server::log::FrameSink::new(hub.publisher())),
                Some(web),
            )
        }
        None => (None, None),
    };
    let server = server::log::bind(config, frames)
        .await
        .context("starting the embedded server")?;
    let (port, _, olcoach_port) = server.ports();

    // The bus: an embedded router, the players as its clients (comes up in ~20 ms).
    let mut router = None;
    let mut endpoint = None;
    let mut bus_args: Vec<String> = vec![
        "--comms".into(),
        args.comms.clone(),
        "--seed".into(),
        seed.to_string(),
    ];
    if args.comms == "bus" {
        let ep = format!("tcp/127.0.0.1:{}", free_tcp_port()?);
        router = Some(
            bus::router::start(&ep)
                .await
                .map_err(|e| anyhow!("bus router: {e}"))?,
        );
        bus_args.extend([
            "--bus-mode".into(),
            "client".into(),
            "--bus-connect".into(),
            ep.clone(),
        ]);
        endpoint = Some(ep);
    }
    bus_args.extend(args.shaping.args());

    // One key per team, shared by its players and its coach.
    let (lkey, rkey) = (supervise::random_key()?, supervise::random_key()?);
    let spec = |s: &Side, key: &str, interception| -> Result<TeamSpec> {
        let mut extra = bus_args.clone();
        if interception == super::player::InterceptionArg::Learned {
            extra.extend(["--interception".into(), "learned".into()]);
        }
        Ok(TeamSpec {
            team: s.name.clone(),
            host: "127.0.0.1".into(),
            port,
            agreement: s.agreement.clone(),
            rigid: s.rigid,
            idle: s.idle,
            extra,
            env: vec![("LOCKERROOM_TEAM_KEY".into(), key.to_owned())],
            players: 11,
            record_dir: args.record.clone(),
        })
    };
    let (lspec, rspec) = (
        spec(left, &lkey, args.left_interception)?,
        spec(right, &rkey, args.right_interception)?,
    );
    // The coaches: before the players, so each is on the bus (with the second-half
    // agreement pushed) when its team arrives; the server takes a coach once its team
    // has a player.
    let coach_spec =
        |s: &Side, key: &str, second: &Option<PathBuf>| coach::match_support::MatchCoachSpec {
            team: s.name.clone(),
            host: "127.0.0.1".into(),
            olcoach_port,
            trainer_port: None,
            agreement: s.agreement.clone(),
            second_half: second.clone(),
            bus_endpoint: endpoint.clone(),
            team_key: key.to_owned(),
            comms: if args.comms == "bus" {
                "bus".into()
            } else {
                "server".into()
            },
            shaping_args: args.shaping.args(),
            state_file: Some(args.logs.join(format!("coach-{}-{seed}.json", s.name))),
            verbose: 0,
            exe: None,
        };
    let mut coaches = Vec::new();
    if !args.no_coach && args.comms != "none" {
        for (s, key, second) in [
            (left, &lkey, &args.left_second_half),
            (right, &rkey, &args.right_second_half),
        ] {
            if s.rigid || s.idle {
                continue;
            }
            let cs = coach_spec(s, key, second);
            if let Some(f) = &cs.state_file {
                let _ = std::fs::remove_file(f);
            }
            let c = coach::match_support::MatchCoach::start(cs)
                .await
                .map_err(|e| anyhow!("the coach of {}: {e}", s.name))?;
            coaches.push(c);
        }
    }
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new_spinner();
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        b.enable_steady_tick(Duration::from_millis(200));
        b
    };
    bar.set_message(format!(
        "seed {seed}: starting {} and {}",
        lspec.team, rspec.team
    ));
    let start = Instant::now();
    let mut lp: Vec<PlayerProc> = supervise::start_team(&lspec).await?;
    let mut rp: Vec<PlayerProc> = supervise::start_team(&rspec).await?;
    for c in &coaches {
        if !c.wait_connected(Duration::from_secs(5)).await {
            tracing::warn!("a coach is not connected to the server yet");
        }
    }
    bar.set_message(format!(
        "seed {seed}: {} vs {} playing",
        lspec.team, rspec.team
    ));

    let mut game = tokio::spawn(server.run_until_end());
    let result = loop {
        tokio::select! {
            r = &mut game => break r.map_err(|e| anyhow!("server task: {e}"))?,
            _ = tokio::signal::ctrl_c() => {
                bar.finish_and_clear();
                supervise::stop_all(&mut lp, Duration::ZERO).await;
                supervise::stop_all(&mut rp, Duration::ZERO).await;
                game.abort();
                bail!("interrupted");
            }
            _ = tokio::time::sleep(Duration::from_millis(500)) => {
                let a = supervise::supervise_once(&lspec, &mut lp, false).await;
                let b = supervise::supervise_once(&rspec, &mut rp, false).await;
                for c in coaches.iter_mut() {
                    c.supervise(false).await;
                }
                bar.set_message(format!("seed {seed}: {} vs {}, {a}+{b} players running", lspec.team, rspec.team));
            }
        }
    };
    bar.finish_and_clear();
    supervise::stop_all(&mut lp, Duration::from_secs(2)).await;
    supervise::stop_all(&mut rp, Duration::from_secs(2)).await;
    let mut adopted = Vec::new();
    for c in coaches {
        adopted.extend(c.finish(Duration::from_secs(3)).await);
    }
    if let Some(r) = router {
        let _ = r.close().await;
    }
    tracing::info!(wall = ?start.elapsed(), cycles = result.cycles, "match over");
    Ok((result, adopted))
}

fn print_table(left: &Side, right: &Side, results: &[(u64, MatchResult)]) {
    let label = |s: &Side| {
        if s.idle {
            format!("{} (idle)", s.name)
        } else if s.rigid {
            format!("{} (rigid)", s.name)
        } else {
            format!("{} (flexible)", s.name)
        }
    };
    println!();
    println!("| game | seed | {} | {} |", label(left), label(right));
    println!("|---|---|---|---|");
    let (mut lw, mut rw, mut d, mut lg, mut rg) = (0, 0, 0, 0, 0);
    for (i, (seed, r)) in results.iter().enumerate() {
        println!("| {} | {seed} | {} | {} |", i + 1, r.score.0, r.score.1);
        lg += r.score.0;
        rg += r.score.1;
        match r.score.0.cmp(&r.score.1) {
            std::cmp::Ordering::Greater => lw += 1,
            std::cmp::Ordering::Less => rw += 1,
            std::cmp::Ordering::Equal => d += 1,
        }
    }
    let n = results.len().max(1) as f64;
    println!(
        "SUMMARY games={} left_wins={lw} right_wins={rw} draws={d} left_goals={lg} right_goals={rg} left_per_game={:.2} right_per_game={:.2}",
        results.len(),
        f64::from(lg) / n,
        f64::from(rg) / n
    );
}
