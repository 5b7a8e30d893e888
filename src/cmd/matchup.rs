//! `lockerroom match`: a whole match on the embedded server.
//!
//! It starts the embedded rcssserver-compatible server in synch mode (in this process),
//! a zenoh router for each team's bus, and 22 player processes (the goalie first,
//! left team then right team); shows progress; prints the result line
//! `RESULT left=NAME right=NAME score=L-R cycles=N`; and writes the logs to `./logs/`.
//! `--games N` plays N games with consecutive seeds and prints a summary table.
//! Each flexible team has its coach (`lockerroom coach`, a child process like the
//! players, connected to the server's online-coach port); `--left-second-half B.toml`
//! pushes B to the left coach during the first half, so the team adopts it at the
//! second-half kick-off, and one `ADOPTED team=NAME agreement=VERSION players=K/11
//! by_cycle=N` line per team and agreement follows the result line.
//! The players and coaches are supervised (`supervise::Team`): one that dies is
//! restarted and the server told at once (`server::net::Control`). `--fault SPEC`
//! injects kills, bus cuts and UDP floods on the server's time line (`fault`), reported
//! in `FAULT` and `SUPERVISION` lines after the result.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use server::net::{Control, MatchResult, ServerConfig};

use super::fault::{self, Fault, FaultKind, Outcome, TeamSide};
use super::player::CommsMode;
use super::supervise::{self, Change, Team, TeamSpec};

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
    /// Length of a half, in cycles: a whole number of seconds (rcssserver's half_time
    /// is in seconds; 10 cycles each at the default simulator_step).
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
    #[arg(long, value_enum, default_value = "bus")]
    pub comms: CommsMode,
    /// How the bus delivers in-play messages: asap, or lockstep (deterministic, so a
    /// seeded match replays; synch mode only).
    #[arg(long, value_enum, default_value = "asap")]
    pub bus_delivery: super::player::Delivery,
    /// Faults to inject, on the server's time line: `kill:l7@1500`, `kill:coach-r@3000`,
    /// `cut-bus:l@2000-2300`, `flood@1000-1200` (comma-separated, or repeated). One
    /// `FAULT ...` line per fault follows the result line.
    #[arg(long, value_parser = fault::parse_arg)]
    pub fault: Vec<Vec<Fault>>,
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
    /// Every player writes its account of the match (formation belief, position,
    /// agreement per cycle; bus counters per kind) to `DIR/TEAM-UNUM.json`.
    #[arg(long)]
    pub match_logs: Option<PathBuf>,
    #[command(flatten)]
    pub shaping: ShapingFlags,
    /// The left team's in-play shaping, over --shaping for its players and coach:
    /// `lossy,q=0.5,rate=2/3,latency=1,jitter=0,range=30` (a profile and refinements).
    #[arg(long, value_parser = parse_side_shaping)]
    pub left_shaping: Option<SideShaping>,
    /// As --left-shaping, for the right team.
    #[arg(long, value_parser = parse_side_shaping)]
    pub right_shaping: Option<SideShaping>,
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
    /// The coaches' heterogeneous player types: `default` (none asked for: the server
    /// hands out types by uniform number, to the rigid baseline, which has no coach, as
    /// to everyone) or `by-role` (see `lockerroom coach --help`).
    #[arg(long, value_enum, default_value = "default")]
    pub player_types: super::coach::PlayerTypes,
    /// The left team's ball interception: analytic, or L1's learned h1 (the shipped model).
    #[arg(long, value_enum, default_value = "analytic")]
    pub left_interception: super::player::InterceptionArg,
    /// As --left-interception, for the right team.
    #[arg(long, value_enum, default_value = "analytic")]
    pub right_interception: super::player::InterceptionArg,
    /// One more argument for every left player (repeat for more; `learn tpot` passes
    /// its table flags this way).
    #[arg(long, allow_hyphen_values = true, hide = true)]
    pub left_player_arg: Vec<String>,
    /// One more argument for every right player.
    #[arg(long, allow_hyphen_values = true, hide = true)]
    pub right_player_arg: Vec<String>,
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

/// One team's shaping spec (`--left-shaping`), as player and coach flags.
#[derive(Debug, Clone, PartialEq)]
pub struct SideShaping {
    pub flags: Vec<String>,
}

/// `lossy,q=0.5,rate=2/3,latency=1,jitter=0,range=30`: every part checked here, so a
/// bad value is an error naming it before anything starts.
pub fn parse_side_shaping(spec: &str) -> std::result::Result<SideShaping, String> {
    let mut flags = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (k, v) = match part.split_once('=') {
            Some((k, v)) => (k.trim(), v.trim()),
            None => {
                ["full", "rcss", "lossy", "silent"]
                    .contains(&part)
                    .then_some(())
                    .ok_or_else(|| {
                        format!("{part:?}: a shaping profile is full, rcss, lossy or silent")
                    })?;
                flags.extend(["--shaping".to_string(), part.to_string()]);
                continue;
            }
        };
        let flag = match k {
            "q" => bus::args::parse_q(v).map(|_| "--shaping-q")?,
            "rate" => bus::args::parse_rate(v).map(|_| "--shaping-rate")?,
            "range" => bus::args::parse_range(v).map(|_| "--shaping-range")?,
            "latency" | "jitter" => {
                v.parse::<u32>()
                    .map_err(|_| format!("{k}={v:?}: a whole number of cycles"))?;
                if k == "latency" {
                    "--shaping-latency"
                } else {
                    "--shaping-jitter"
                }
            }
            _ => {
                return Err(format!(
                    "{k:?}: a shaping refinement is q, rate, latency, jitter or range"
                ));
            }
        };
        flags.extend([flag.to_string(), v.to_string()]);
    }
    Ok(SideShaping { flags })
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

pub fn run(args: Args) -> Result<()> {
    if args.games == 0 {
        bail!("--games must be at least 1");
    }
    if args.left_name == args.right_name {
        bail!("the two teams need different names");
    }
    let left = side(&args.left_name, args.left.as_ref())?;
    let right = side(&args.right_name, args.right.as_ref())?;
    if args.bus_delivery == super::player::Delivery::Lockstep && args.realtime {
        bail!(
            "--bus-delivery lockstep waits on (think) rounds: it needs synch mode, not --realtime"
        );
    }
    for (s, second) in [
        (&left, &args.left_second_half),
        (&right, &args.right_second_half),
    ] {
        if let Some(p) = second {
            if args.comms != CommsMode::Bus {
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
    for dir in [&args.record, &args.match_logs].into_iter().flatten() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let mut results = Vec::new();
    for g in 0..args.games {
        let seed = args.seed + u64::from(g);
        let played = rt.block_on(play_one(&args, &left, &right, seed))?;
        println!("{}", played.result.result_line());
        for line in played.adopted.iter().chain(&played.report) {
            println!("{line}");
        }
        results.push((seed, played.result));
    }
    if args.games > 1 {
        print_table(&left, &right, &results);
    }
    Ok(())
}

/// How many coaches `play_one` starts: one per flexible team, with a way to talk.
fn coach_count(args: &Args, left: &Side, right: &Side) -> u32 {
    if args.no_coach || args.comms == CommsMode::None {
        return 0;
    }
    [left, right].iter().filter(|s| !s.rigid && !s.idle).count() as u32
}

/// How long the first `(think)` waits for every player and coach.
const START_GATE_TIMEOUT: Duration = Duration::from_secs(30);

fn server_config(args: &Args, seed: u64, coaches: u32) -> Result<ServerConfig> {
    let mut config = ServerConfig {
        seed,
        ..ServerConfig::default()
    };
    let sp = &mut config.server;
    sp.synch_mode = !args.realtime;
    sp.auto_mode = true;
    sp.set_half_time_cycles(args.half_time)
        .map_err(|e| anyhow!("--half-time: {e}"))?;
    sp.nr_extra_halfs = 0;
    sp.penalty_shoot_outs = false;
    sp.game_over_wait = 10;
    sp.kick_off_wait = 20;
    sp.connect_wait = 600;
    sp.port = 0;
    sp.coach_port = 0;
    sp.olcoach_port = 0;
    // A restarted coach that finds its online-coach slot still held falls back to the
    // trainer port (coach::runtime), which needs coach mode alongside the referee.
    sp.coach_w_referee = true;
    // The match supervises its players: one that crashed reconnects at once, which
    // rcssserver would refuse until the next stoppage.
    config.reconnect_in_play_on = true;
    // A seeded match replays: nobody acts before all 22 players and the coaches are in
    // (otherwise the turns taken before kick-off depend on when each process came up),
    // and each round's commands are applied in uniform-number order, not as they
    // arrived (kicks and tackles draw from the server's one RNG).
    config.ordered = true;
    config.start_gate = Some(server::net::StartGate {
        clients: 22 + coaches,
        timeout: START_GATE_TIMEOUT,
    });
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

/// What one game gave.
pub struct Played {
    pub result: MatchResult,
    /// The `ADOPTED ...` lines.
    pub adopted: Vec<String>,
    /// The `FAULT ...` and `SUPERVISION ...` lines.
    pub report: Vec<String>,
    /// Player processes restarted (crashes or kills).
    pub restarts: u32,
}

/// One game as `lockerroom match` plays it, for other commands (the soak).
/// Gives the heap's free pages back to the system once a game is over. A game frees
/// nearly all it allocated (its server thread, two routers' sessions, the supervision
/// tasks), but glibc's malloc returns memory to the kernel only from the top of an
/// arena, so across many games the resident size crept up while the bytes in use did
/// not (`experiment soak`: the match process 34 → 39 MB over 200 games). `malloc_trim`
/// (glibc's malloc(3)) releases every free page; it takes a millisecond or so, between
/// games.
pub fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free heap pages to the kernel; it is thread-safe
    // (it takes each arena's lock) and touches no memory in use.
    unsafe {
        libc::malloc_trim(0);
    }
}

pub async fn play_game(args: &Args, seed: u64) -> Result<Played> {
    let left = side(&args.left_name, args.left.as_ref())?;
    let right = side(&args.right_name, args.right.as_ref())?;
    play_one(args, &left, &right, seed).await
}

/// One team's bus router, kept so a `cut-bus` fault can take it away and bring it
/// back on the same endpoint.
struct TeamRouter {
    endpoint: String,
    router: Option<bus::router::RouterHandle>,
}

/// Fault bookkeeping for one game.
struct Faults<'a> {
    list: &'a [Fault],
    outcomes: Vec<Outcome>,
    /// Coach kills waiting for the restarted coach: (fault index, connections seen
    /// before the kill).
    coach_waits: Vec<(usize, TeamSide, u32)>,
    floods: Vec<(usize, tokio::task::JoinHandle<u64>)>,
    /// Cuts restored: who is heard again on the bus.
    rejoins: Vec<(usize, Arc<Mutex<Rejoin>>, tokio::task::JoinHandle<()>)>,
}

/// Who is heard on a team's bus again after a cut was restored.
#[derive(Debug, Default)]
struct Rejoin {
    /// Each player's latest formation belief, from its telemetry since the restore.
    beliefs: std::collections::BTreeMap<u8, String>,
    all_at: Option<u32>,
    agree_at: Option<u32>,
}

/// Listens to `team`'s telemetry on the restored router, as the coach does, and notes
/// when all eleven are heard again and when their formation beliefs agree.
async fn watch_rejoin(
    endpoint: String,
    team: String,
    key: String,
    clock: Arc<server::net::ServerClock>,
    since: u32,
    state: Arc<Mutex<Rejoin>>,
) {
    let (Ok(name), Ok(key)) = (
        bus::TeamName::new(team.as_str()),
        bus::TeamKey::from_bytes(key.as_bytes()),
    ) else {
        return;
    };
    let session = match bus::BusConfig::client(endpoint).to_zenoh() {
        Ok(c) => match bus::zenoh::open(c).await {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!("watching the restored bus: {e}");
                return;
            }
        },
        Err(e) => {
            tracing::warn!("watching the restored bus: {e}");
            return;
        }
    };
    let Ok(mut feed) = coach::telemetry::TelemetryFeed::declare(&session, name, key).await else {
        return;
    };
    while let Some(t) = feed.next().await {
        if t.cycle < since {
            continue;
        }
        let now = clock.time();
        let Ok(mut g) = state.lock() else {
            return;
        };
        g.beliefs.insert(t.unum, t.formation.clone());
        if g.beliefs.len() == 11 {
            g.all_at.get_or_insert(now);
            let first = g.beliefs.values().next().cloned();
            if g.agree_at.is_none() && g.beliefs.values().all(|f| Some(f) == first.as_ref()) {
                g.agree_at = Some(now);
                return;
            }
        }
    }
}

impl Faults<'_> {
    fn back(&mut self, side: TeamSide, unum: u8, now: u32) {
        for (f, o) in self.list.iter().zip(self.outcomes.iter_mut()) {
            if f.kind == (FaultKind::KillPlayer { side, unum })
                && o.fired_at.is_some()
                && o.back_at.is_none()
            {
                o.back_at = Some(now);
            }
        }
    }
}

/// How long the next cycle waits for a player that is being restarted.
const RESTART_HOLD: Duration = Duration::from_millis(600);

/// A player died or is back: tell the server (it retires the dead client at once and
/// holds the next cycle for the restart, bounded), and note a killed player's return.
async fn on_change(
    control: &server::net::ServerControl,
    team: &str,
    side: TeamSide,
    change: Change,
    faults: &mut Faults<'_>,
    clock: &server::net::ServerClock,
) {
    match change {
        Change::Died { unum } => {
            control
                .send(Control::PlayerDown {
                    team: team.to_string(),
                    unum,
                    hold: RESTART_HOLD,
                })
                .await;
        }
        Change::Back { unum } => faults.back(side, unum, clock.time()),
        Change::Gone { .. } | Change::Nothing => {}
    }
}

fn side_index(side: TeamSide) -> usize {
    match side {
        TeamSide::Left => 0,
        TeamSide::Right => 1,
    }
}

/// UDP garbage at the server's three well-known ports, `per_second` datagrams a
/// second, from cycle `at` until `until` (the server's clock); returns how many went
/// out. The bytes are seeded, so a flood is the same every run.
fn flood(
    ports: [u16; 3],
    clock: std::sync::Arc<server::net::ServerClock>,
    per_second: u32,
    until: u32,
    seed: u64,
) -> tokio::task::JoinHandle<u64> {
    tokio::spawn(async move {
        let Ok(sock) = tokio::net::UdpSocket::bind("127.0.0.1:0").await else {
            tracing::error!("flood: cannot bind a socket");
            return 0;
        };
        let mut x = seed | 1;
        let mut next = move || {
            // xorshift64: cheap, seeded garbage.
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut sent = 0u64;
        let start = tokio::time::Instant::now();
        let mut tick = tokio::time::interval(Duration::from_millis(1));
        let mut buf = [0u8; 256];
        while clock.time() < until {
            tick.tick().await;
            // Keep to the rate over the whole flood, not per tick (ticks slip).
            let due = start.elapsed().as_micros() as u64 * u64::from(per_second) / 1_000_000;
            while sent < due {
                let len = 1 + (next() % 200) as usize;
                for b in buf[..len].iter_mut() {
                    *b = next() as u8;
                }
                let port = ports[(sent % 3) as usize];
                let _ = sock.try_send_to(&buf[..len], (std::net::Ipv4Addr::LOCALHOST, port).into());
                sent += 1;
            }
        }
        sent
    })
}

async fn play_one(args: &Args, left: &Side, right: &Side, seed: u64) -> Result<Played> {
    let config = server_config(args, seed, coach_count(args, left, right))?;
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
    let (port, trainer_port, olcoach_port) = server.ports();
    let clock = server.clock();
    let control = server.control();

    // The bus: one embedded router per team, its players and coach its clients (each
    // comes up in ~20 ms). A team's bus is its own, as it would be on its own hosts.
    let mut routers: Vec<TeamRouter> = Vec::new();
    if args.comms == CommsMode::Bus {
        for _ in 0..2 {
            let ep = super::bus::free_endpoint()?;
            let r = bus::router::start(&ep)
                .await
                .map_err(|e| anyhow!("bus router: {e}"))?;
            routers.push(TeamRouter {
                endpoint: ep,
                router: Some(r),
            });
        }
    }
    let endpoint = |i: usize| routers.get(i).map(|r| r.endpoint.clone());
    // A team's own --left/right-shaping replaces the shared --shaping flags.
    let shaping_of = |i: usize| -> Vec<String> {
        let own = if i == 0 {
            &args.left_shaping
        } else {
            &args.right_shaping
        };
        match own {
            Some(s) => s.flags.clone(),
            None => args.shaping.args(),
        }
    };
    let bus_args = |i: usize| -> Vec<String> {
        let mut v: Vec<String> = vec![
            "--comms".into(),
            args.comms.as_str().into(),
            "--seed".into(),
            seed.to_string(),
        ];
        if let Some(ep) = endpoint(i) {
            v.extend([
                "--bus-mode".into(),
                "client".into(),
                "--bus-connect".into(),
                ep,
                "--bus-delivery".into(),
                args.bus_delivery.as_str().into(),
            ]);
        }
        v.extend(shaping_of(i));
        v
    };

    // One key per team, shared by its players and its coach.
    let (lkey, rkey) = (supervise::random_key()?, supervise::random_key()?);
    let spec = |s: &Side, i: usize, key: &str, interception| -> Result<TeamSpec> {
        let mut extra = bus_args(i);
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
            first: 1,
            players: 11,
            record_dir: args.record.clone(),
            match_log_dir: args.match_logs.clone(),
        })
    };
    let (mut lspec, mut rspec) = (
        spec(left, 0, &lkey, args.left_interception)?,
        spec(right, 1, &rkey, args.right_interception)?,
    );
    lspec.extra.extend(args.left_player_arg.iter().cloned());
    rspec.extra.extend(args.right_player_arg.iter().cloned());
    // The coaches: before the players, so each is on the bus (with the second-half
    // agreement pushed) when its team arrives; the server takes a coach once its team
    // has a player.
    let coach_spec = |s: &Side, i: usize, key: &str, second: &Option<PathBuf>| {
        coach::match_support::MatchCoachSpec {
            team: s.name.clone(),
            host: "127.0.0.1".into(),
            olcoach_port,
            trainer_port: Some(trainer_port),
            agreement: s.agreement.clone(),
            second_half: second.clone(),
            bus_endpoint: endpoint(i),
            team_key: key.to_owned(),
            comms: if args.comms == CommsMode::Bus {
                "bus".into()
            } else {
                "server".into()
            },
            shaping_args: shaping_of(i),
            state_file: Some(args.logs.join(format!("coach-{}-{seed}.json", s.name))),
            verbose: 0,
            exe: None,
            player_types: args.player_types.as_str().into(),
        }
    };
    let mut coaches: Vec<(TeamSide, coach::match_support::MatchCoach)> = Vec::new();
    if !args.no_coach && args.comms != CommsMode::None {
        for (side, i, s, key, second) in [
            (TeamSide::Left, 0, left, &lkey, &args.left_second_half),
            (TeamSide::Right, 1, right, &rkey, &args.right_second_half),
        ] {
            if s.rigid || s.idle {
                continue;
            }
            let cs = coach_spec(s, i, key, second);
            if let Some(f) = &cs.state_file {
                let _ = std::fs::remove_file(f);
            }
            let c = coach::match_support::MatchCoach::start(cs)
                .await
                .map_err(|e| anyhow!("the coach of {}: {e}", s.name))?;
            coaches.push((side, c));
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
    let mut lteam = Team::start(lspec).await?;
    let mut rteam = Team::start(rspec).await?;
    for (_, c) in &coaches {
        if !c.wait_connected(Duration::from_secs(5)).await {
            tracing::warn!("a coach is not connected to the server yet");
        }
    }
    let names = [lteam.spec.team.clone(), rteam.spec.team.clone()];
    bar.set_message(format!("seed {seed}: {} vs {} playing", names[0], names[1]));

    let list: Vec<Fault> = args.fault.iter().flatten().cloned().collect();
    let mut faults = Faults {
        list: &list,
        outcomes: vec![Outcome::default(); list.len()],
        coach_waits: Vec::new(),
        floods: Vec::new(),
        rejoins: Vec::new(),
    };
    let mut game = tokio::spawn(server.run_until_end());
    // With faults to place, look at the clock about every cycle (a synch-mode cycle
    // takes a few ms); otherwise twice a second is enough for the coaches and the bar.
    let period = if list.is_empty() {
        Duration::from_millis(500)
    } else {
        Duration::from_millis(2)
    };
    let mut tick = tokio::time::interval(period);
    let mut last_status = Instant::now();
    let result = loop {
        tokio::select! {
            r = &mut game => break r.map_err(|e| anyhow!("server task: {e}"))?,
            _ = tokio::signal::ctrl_c() => {
                bar.finish_and_clear();
                lteam.stop(Duration::ZERO).await;
                rteam.stop(Duration::ZERO).await;
                game.abort();
                bail!("interrupted");
            }
            ev = lteam.next_event() => {
                let change = lteam.handle(ev);
                on_change(&control, &names[0], TeamSide::Left, change, &mut faults, &clock).await;
            }
            ev = rteam.next_event() => {
                let change = rteam.handle(ev);
                on_change(&control, &names[1], TeamSide::Right, change, &mut faults, &clock).await;
            }
            _ = tick.tick() => {
                let now = clock.time();
                for (k, f) in list.iter().enumerate() {
                    let o = &mut faults.outcomes[k];
                    if o.fired_at.is_none() && now >= f.at {
                        o.fired_at = Some(now);
                        match &f.kind {
                            FaultKind::KillPlayer { side, unum } => {
                                let team = match side {
                                    TeamSide::Left => &mut lteam,
                                    TeamSide::Right => &mut rteam,
                                };
                                if !team.kill(*unum) {
                                    tracing::warn!(fault = %fault::Line(f, o), "the player to kill is not running");
                                }
                            }
                            FaultKind::KillCoach { side } => {
                                match coaches.iter().find(|(s, _)| s == side) {
                                    Some((_, c)) => match c.pid() {
                                        Some(pid) => {
                                            faults.coach_waits.push((k, *side, c.connections()));
                                            // Our own child, still waited on by its MatchCoach.
                                            supervise::sigkill(pid);
                                            // Its slot is freed now, not after a think
                                            // that waits for it in vain.
                                            control.send(Control::CoachDown { team: names[side_index(*side)].clone() }).await;
                                        }
                                        None => tracing::warn!("the coach to kill is not running"),
                                    },
                                    None => tracing::warn!("--fault kill:coach-{}: that team has no coach", side.letter()),
                                }
                            }
                            FaultKind::CutBus { side, .. } => {
                                match routers.get_mut(side_index(*side)).and_then(|r| r.router.take()) {
                                    Some(r) => {
                                        let _ = r.close().await;
                                    }
                                    None => tracing::warn!("--fault cut-bus: no bus to cut (--comms bus)"),
                                }
                            }
                            FaultKind::Flood { per_second, until } => {
                                let ports = [port, trainer_port, olcoach_port];
                                faults.floods.push((k, flood(ports, clock.clone(), *per_second, *until, seed)));
                            }
                        }
                    }
                    if let FaultKind::CutBus { side, until } = &f.kind
                        && o.fired_at.is_some()
                        && o.restored_at.is_none()
                        && now >= *until
                        && let Some(r) = routers.get_mut(side_index(*side))
                    {
                        match bus::router::start(&r.endpoint).await {
                            Ok(h) => {
                                r.router = Some(h);
                                let at = clock.time();
                                o.restored_at = Some(at);
                                let st = Arc::new(Mutex::new(Rejoin::default()));
                                let i = side_index(*side);
                                let key = if i == 0 { lkey.clone() } else { rkey.clone() };
                                let task = tokio::spawn(watch_rejoin(r.endpoint.clone(), names[i].clone(), key, clock.clone(), at, st.clone()));
                                faults.rejoins.push((k, st, task));
                            }
                            Err(e) => tracing::warn!("bringing the bus back: {e}"),
                        }
                    }
                }
                let time = clock.time();
                let (outcomes, waits) = (&mut faults.outcomes, &mut faults.coach_waits);
                waits.retain(|(k, side, before)| {
                    let back = coaches
                        .iter()
                        .find(|(s, _)| s == side)
                        .is_some_and(|(_, c)| c.connections() > *before);
                    if back {
                        outcomes[*k].back_at = Some(time);
                    }
                    !back
                });
                if last_status.elapsed() >= Duration::from_millis(500) || list.is_empty() {
                    last_status = Instant::now();
                    for (_, c) in coaches.iter_mut() {
                        c.supervise(false).await;
                    }
                    bar.set_message(format!(
                        "seed {seed}: {} vs {} at {time}, {}+{} players running",
                        names[0],
                        names[1],
                        lteam.running(),
                        rteam.running()
                    ));
                } else if !faults.coach_waits.is_empty() {
                    // A coach is being restarted: look after it every tick.
                    for (_, c) in coaches.iter_mut() {
                        c.supervise(false).await;
                    }
                }
            }
        }
    };
    bar.finish_and_clear();
    lteam.set_over();
    rteam.set_over();
    lteam.stop(Duration::from_secs(2)).await;
    rteam.stop(Duration::from_secs(2)).await;
    let mut adopted = Vec::new();
    for (_, c) in coaches {
        adopted.extend(c.finish(Duration::from_secs(3)).await);
    }
    for (k, h) in faults.floods.drain(..) {
        faults.outcomes[k].sent = h.await.unwrap_or(0);
    }
    for (k, st, task) in faults.rejoins.drain(..) {
        task.abort();
        if let Ok(g) = st.lock() {
            let o = &mut faults.outcomes[k];
            o.rejoined = u8::try_from(g.beliefs.len()).unwrap_or(u8::MAX);
            o.rejoined_at = g.all_at;
            o.beliefs_agree_at = g.agree_at;
        }
    }
    for r in routers {
        if let Some(h) = r.router {
            let _ = h.close().await;
        }
    }
    tracing::info!(wall = ?start.elapsed(), cycles = result.cycles, "match over");
    release_freed_memory();
    let mut report: Vec<String> = list
        .iter()
        .zip(&faults.outcomes)
        .map(|(f, o)| fault::Line(f, o).to_string())
        .collect();
    let restarts = lteam.restarts() + rteam.restarts();
    if !list.is_empty() || restarts > 0 {
        let st = &result.stats;
        report.push(format!(
            "SUPERVISION restarts={restarts} max_cycle_gap_ms={} missed_dones={} retired_clients={} server_dropped={}",
            result.max_cycle_gap.as_millis(),
            st.missed_dones,
            st.retired_clients,
            st.dropped_garbage + st.dropped_unknown_source + st.dropped_flood + st.dropped_wrong_port + st.dropped_oversized
        ));
    }
    Ok(Played {
        result,
        adopted,
        report,
        restarts,
    })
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
