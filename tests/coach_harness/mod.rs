//! A match for the coach's end-to-end tests, out of real processes: the embedded server
//! (`lockerroom server --synch`), eleven `lockerroom player`s, the `lockerroom coach`,
//! and the short-lived clients (`lockerroom agreement push`, `lockerroom coach switch`).
//!
//! Only the bus router and the observers live in the test process: a zenoh client that
//! verifies the team's telemetry and bus traffic (as `lockerroom bus tap` does), and, when
//! asked, a trainer on the server's trainer port that records play modes and the global
//! view every cycle and can move the ball (to script goals).
//!
//! Everything is on loopback with ports the OS picked, zenoh has explicit endpoints and
//! no scouting, and every process is killed and reaped when its [`Proc`] is dropped.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bridge::connection::{ConnectOptions, Connection};
use bridge::see::GlobalObject;
use bridge::{PlayMode, ServerMessage, TrainerCommand};
use bus::verify::Verifier;
use bus::{Envelope, MessageKind, TeamKey, TeamName};
use config::{Agreement, FormationSwitch, PlayerTelemetry};

pub const EXE: &str = env!("CARGO_BIN_EXE_lockerroom");
pub const TEAM: &str = "Alpha";

/// Removes ANSI colour codes (tracing's output when it decides to colour).
pub fn strip_ansi(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            for d in chars.by_ref() {
                if d.is_ascii_alphabetic() {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// A child process, killed and reaped on drop, with its output lines kept.
pub struct Proc {
    pub name: String,
    child: Child,
    lines: Arc<Mutex<Vec<String>>>,
    rx: mpsc::Receiver<String>,
}

impl Proc {
    pub fn spawn(name: &str, args: &[String], env: &[(String, String)]) -> Proc {
        let mut c = Command::new(EXE);
        c.args(args)
            .env("NO_COLOR", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        // The tests read the children's info lines (the server's ports, the coach's
        // refusals), so the level is the harness's, whatever RUST_LOG the run has.
        c.env(
            "RUST_LOG",
            "warn,coach=info,lockerroom=info,agents::team=info",
        );
        for (k, v) in env {
            c.env(k, v);
        }
        let mut child = c.spawn().unwrap_or_else(|e| panic!("starting {name}: {e}"));
        let lines = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::channel();
        for stream in [
            child
                .stdout
                .take()
                .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
            child
                .stderr
                .take()
                .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
        ]
        .into_iter()
        .flatten()
        {
            let lines = lines.clone();
            let tx = tx.clone();
            let echo = std::env::var_os("COACH_TEST_ECHO").is_some();
            let tag = name.to_owned();
            std::thread::spawn(move || {
                for line in BufReader::new(stream).lines().map_while(Result::ok) {
                    let line = strip_ansi(&line);
                    if echo {
                        eprintln!("[{tag}] {line}");
                    }
                    if let Ok(mut l) = lines.lock() {
                        l.push(line.clone());
                    }
                    let _ = tx.send(line);
                }
            });
        }
        Proc {
            name: name.to_owned(),
            child,
            lines,
            rx,
        }
    }

    /// Waits for a line containing `needle`; panics with the output on timeout.
    pub fn expect_line(&self, needle: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(l) if l.contains(needle) => return l,
                Ok(_) => {}
                Err(_) => panic!(
                    "{}: no line with {needle:?} within {timeout:?}; output:\n{}",
                    self.name,
                    self.output().join("\n")
                ),
            }
        }
    }

    pub fn output(&self) -> Vec<String> {
        self.lines.lock().map(|l| l.clone()).unwrap_or_default()
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL and reap.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Waits for the process to exit by itself.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Ok(Some(s)) = self.child.try_wait() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }

    pub fn running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Runs a short-lived command to completion: (success, output lines).
pub fn run(args: &[String], env: &[(String, String)], timeout: Duration) -> (bool, Vec<String>) {
    let mut p = Proc::spawn("client", args, env);
    let status = p.wait_exit(timeout);
    // Let the reader threads drain.
    std::thread::sleep(Duration::from_millis(50));
    let out = p.output();
    match status {
        Some(s) => (s.success(), out),
        None => panic!(
            "{args:?} did not finish within {timeout:?}; output:\n{}",
            out.join("\n")
        ),
    }
}

pub fn free_tcp_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("addr")
        .port()
}

pub fn temp_dir(tag: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("lockerroom-coach-{tag}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// One record of what the observer saw on the team's bus.
#[derive(Debug, Clone)]
pub enum Seen {
    Telemetry(PlayerTelemetry),
    Agreement {
        version: String,
        cycle: u32,
        epoch: u64,
    },
    Switch {
        switch: FormationSwitch,
        cycle: u32,
    },
    Sync {
        begins: bool,
        cycle: u32,
        mode: bus::PlayMode,
        epoch: u64,
    },
}

/// One global view: cycle, play mode, our players by unum, the ball.
pub type View = (
    u32,
    Option<PlayMode>,
    BTreeMap<u8, (f64, f64)>,
    Option<(f64, f64)>,
);

/// The trainer's record of the game.
#[derive(Debug, Default)]
pub struct TrainerLog {
    /// (cycle, play mode) changes in order.
    pub modes: Vec<(u32, PlayMode)>,
    /// Referee goal messages: (cycle, side, score).
    pub goals: Vec<(u32, bridge::Side, u32)>,
    /// The last global view at each (cycle, mode): our players' positions by unum, the ball.
    pub views: Vec<View>,
}

impl TrainerLog {
    /// The cycle of the (first) half time.
    pub fn half_time(&self) -> Option<u32> {
        self.modes
            .iter()
            .find(|(_, m)| *m == PlayMode::FirstHalfOver)
            .map(|(c, _)| *c)
    }

    /// The first kick-off at or after cycle `c`, after a half time or a goal.
    pub fn kick_off_at_or_after(&self, c: u32) -> Option<u32> {
        self.modes
            .iter()
            .find(|(t, m)| *t >= c && matches!(m, PlayMode::KickOffL | PlayMode::KickOffR))
            .map(|(t, _)| *t)
    }

    /// Goals (left, right) scored before cycle `c`.
    pub fn goals_before(&self, c: u32) -> (u32, u32) {
        let mut s = (0, 0);
        for (t, side, score) in &self.goals {
            if *t < c {
                match side {
                    bridge::Side::Left => s.0 = *score,
                    bridge::Side::Right => s.1 = *score,
                }
            }
        }
        s
    }

    /// Our players' positions in the last view at cycle `c` before the kick-off.
    pub fn last_view_before_kick_off(&self, c: u32) -> Option<&BTreeMap<u8, (f64, f64)>> {
        self.views
            .iter()
            .rev()
            .find(|(t, m, _, _)| *t == c && matches!(m, Some(PlayMode::BeforeKickOff)))
            .map(|(_, _, ours, _)| ours)
    }
}

pub struct Options {
    pub half_time_cycles: u32,
    pub seed: u64,
    pub agreement: String,
    pub coach_agreement: Option<String>,
    pub coach_extra: Vec<String>,
    pub shaping: Vec<String>,
    pub server_extra: Vec<String>,
    /// Start a trainer observer (needs `server::coach_w_referee=true`).
    pub trainer: bool,
    /// Players for the other side (0: Alpha alone).
    pub opponents: u8,
    pub start_coach: bool,
    /// Start the coach through `coach::match_support` instead (as the match command
    /// does), with this second-half agreement.
    pub match_coach: Option<Option<String>>,
    /// Alpha's number 11 is the test's own listener instead of a lockerroom player: it
    /// declares CLang support, answers every think, and records what it hears from the
    /// online coach.
    pub listener: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            half_time_cycles: 200,
            seed: 7,
            agreement: "default".into(),
            coach_agreement: None,
            coach_extra: Vec::new(),
            shaping: Vec::new(),
            server_extra: Vec::new(),
            trainer: false,
            opponents: 11,
            start_coach: true,
            match_coach: None,
            listener: false,
        }
    }
}

/// The trainer's commands from the test.
pub enum TrainerOrder {
    /// `(move (ball) X Y 0 VX VY)`.
    MoveBall { x: f64, y: f64, vx: f64, vy: f64 },
}

pub struct Game {
    pub dir: PathBuf,
    pub endpoint: String,
    pub key: String,
    pub ports: (u16, u16, u16),
    pub server: Proc,
    pub players: Vec<Proc>,
    pub opponents: Vec<Proc>,
    pub coach: Option<Proc>,
    pub match_coach: Option<coach::match_support::MatchCoach>,
    pub seen: Arc<Mutex<Vec<Seen>>>,
    /// What the listener heard from the online coach: (cycle, freeform text).
    pub heard: Arc<Mutex<Vec<(u32, String)>>>,
    pub trainer_log: Arc<Mutex<TrainerLog>>,
    pub trainer_tx: Option<tokio::sync::mpsc::UnboundedSender<TrainerOrder>>,
    pub rt: tokio::runtime::Runtime,
    router: Option<bus::router::RouterHandle>,
    pub started: Instant,
    /// The length of a half, in cycles.
    pub half: u32,
    opts_coach_args: Vec<String>,
}

fn parse_ports(line: &str) -> Option<(u16, u16, u16)> {
    let get = |k: &str| -> Option<u16> {
        let i = line.find(&format!("{k}="))? + k.len() + 1;
        line[i..]
            .split(|c: char| !c.is_ascii_digit())
            .next()?
            .parse()
            .ok()
    };
    Some((get("player")?, get("trainer")?, get("coach")?))
}

impl Game {
    pub fn start(o: Options) -> Game {
        let started = Instant::now();
        let dir = temp_dir("game");
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .expect("runtime");
        let endpoint = format!("tcp/127.0.0.1:{}", free_tcp_port());
        let router = rt.block_on(bus::router::start(&endpoint)).expect("router");
        let key = format!("coach-e2e-team-key-{}-{}", o.seed, std::process::id());

        // The server: synch mode, short halves, logs in the temp dir.
        let half_s = o.half_time_cycles / 10;
        let mut sargs: Vec<String> = vec![
            "-v".into(),
            "server".into(),
            "--synch".into(),
            "--seed".into(),
            o.seed.to_string(),
        ];
        for s in [
            "server::port=0".to_owned(),
            "server::coach_port=0".to_owned(),
            "server::olcoach_port=0".to_owned(),
            format!("server::half_time={half_s}"),
            "server::auto_mode=true".to_owned(),
            "server::kick_off_wait=20".to_owned(),
            // Kick off only once all 22 are on (then after kick_off_wait).
            "server::connect_wait=1000000".to_owned(),
            "server::game_over_wait=20".to_owned(),
            "server::nr_extra_halfs=0".to_owned(),
            "server::penalty_shoot_outs=false".to_owned(),
            format!("server::game_log_dir={}/", dir.display()),
            format!("server::text_log_dir={}/", dir.display()),
        ] {
            sargs.push(s);
        }
        sargs.extend(o.server_extra.iter().cloned());
        let server = Proc::spawn("server", &sargs, &[]);
        let line = server.expect_line("server listening", Duration::from_secs(20));
        let ports = parse_ports(&line).unwrap_or_else(|| panic!("no ports in {line:?}"));

        let env = vec![("LOCKERROOM_TEAM_KEY".to_owned(), key.clone())];
        let bus_flags = [
            "--bus-mode".to_owned(),
            "client".to_owned(),
            "--bus-connect".to_owned(),
            endpoint.clone(),
        ];

        // The observers, before anyone speaks.
        let seen = Arc::new(Mutex::new(Vec::new()));
        rt.block_on(observe(&endpoint, &key, seen.clone()));
        let trainer_log = Arc::new(Mutex::new(TrainerLog::default()));

        // The coach first: it waits for its team to be on the field.
        let coach_args = {
            let mut v: Vec<String> = vec![
                "coach".into(),
                "--team".into(),
                TEAM.into(),
                "--port".into(),
                ports.2.to_string(),
                "--trainer-port".into(),
                ports.1.to_string(),
                "--agreement".into(),
                o.coach_agreement
                    .clone()
                    .unwrap_or_else(|| o.agreement.clone()),
                "--state".into(),
                dir.join("coach-state.json").display().to_string(),
            ];
            v.extend(bus_flags.iter().cloned());
            v.extend(o.shaping.iter().cloned());
            v.extend(o.coach_extra.iter().cloned());
            v
        };
        let coach = o.start_coach.then(|| {
            let c = Proc::spawn("coach", &coach_args, &env);
            c.expect_line("COACH READY", Duration::from_secs(20));
            c
        });

        let match_coach = o.match_coach.as_ref().map(|second| {
            let spec = coach::match_support::MatchCoachSpec {
                team: TEAM.into(),
                host: "127.0.0.1".into(),
                olcoach_port: ports.2,
                trainer_port: None,
                agreement: Some(o.agreement.clone().into()),
                second_half: second.clone().map(Into::into),
                bus_endpoint: Some(endpoint.clone()),
                team_key: key.clone(),
                comms: "bus".into(),
                shaping_args: o.shaping.clone(),
                state_file: Some(dir.join("match-coach.json")),
                verbose: 0,
                exe: Some(EXE.into()),
                player_types: "default".into(),
            };
            rt.block_on(coach::match_support::MatchCoach::start(spec))
                .unwrap_or_else(|e| panic!("match coach: {e}"))
        });

        let mut players = Vec::new();
        let ours = if o.listener { 10 } else { 11 };
        for unum in 1..=ours {
            let mut a: Vec<String> = vec![
                "player".into(),
                "--team".into(),
                TEAM.into(),
                "--port".into(),
                ports.0.to_string(),
                "--unum".into(),
                unum.to_string(),
                "--agreement".into(),
                o.agreement.clone(),
                "--comms".into(),
                "bus".into(),
                "--seed".into(),
                o.seed.to_string(),
            ];
            if unum == 1 {
                a.push("--goalie".into());
            }
            a.extend(bus_flags.iter().cloned());
            a.extend(o.shaping.iter().cloned());
            let p = Proc::spawn(&format!("player{unum}"), &a, &env);
            p.expect_line("CONNECTED ", Duration::from_secs(20));
            players.push(p);
            // The server takes a team's coach once the team has a player: the coach is
            // connected before anyone else joins, so it sees the whole game.
            if unum == 1
                && let Some(c) = &coach
            {
                c.expect_line("COACH CONNECTED", Duration::from_secs(20));
            }
            if unum == 1
                && let Some(mc) = &match_coach
            {
                assert!(
                    rt.block_on(mc.wait_connected(Duration::from_secs(20))),
                    "the match coach did not connect"
                );
            }
        }
        let heard = Arc::new(Mutex::new(Vec::new()));
        if o.listener {
            let addr = std::net::SocketAddr::from(([127, 0, 0, 1], ports.0));
            let (ready_tx, ready_rx) = mpsc::channel();
            rt.spawn(listener(addr, heard.clone(), ready_tx));
            ready_rx
                .recv_timeout(Duration::from_secs(10))
                .expect("the listener connected");
        }
        let mut opponents = Vec::new();
        for unum in 1..=o.opponents {
            let mut a: Vec<String> = vec![
                "player".into(),
                "--team".into(),
                "Beta".into(),
                "--port".into(),
                ports.0.to_string(),
                "--unum".into(),
                unum.to_string(),
                "--comms".into(),
                "none".into(),
                "--no-bus".into(),
            ];
            if unum == 1 {
                a.push("--goalie".into());
            }
            let p = Proc::spawn(&format!("beta{unum}"), &a, &[]);
            p.expect_line("CONNECTED ", Duration::from_secs(20));
            opponents.push(p);
        }
        let mut trainer_tx = None;
        if o.trainer {
            let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
            let addr = std::net::SocketAddr::from(([127, 0, 0, 1], ports.1));
            let log = trainer_log.clone();
            let (ready_tx, ready_rx) = mpsc::channel();
            rt.spawn(trainer(addr, log, rx, ready_tx));
            ready_rx
                .recv_timeout(Duration::from_secs(10))
                .expect("the trainer connected");
            trainer_tx = Some(tx);
        }
        Game {
            dir,
            endpoint,
            key,
            ports,
            server,
            players,
            opponents,
            coach,
            match_coach,
            seen,
            heard,
            trainer_log,
            trainer_tx,
            rt,
            router: Some(router),
            started,
            half: o.half_time_cycles,
            opts_coach_args: coach_args,
        }
    }

    pub fn env(&self) -> Vec<(String, String)> {
        vec![("LOCKERROOM_TEAM_KEY".to_owned(), self.key.clone())]
    }

    pub fn bus_flags(&self) -> Vec<String> {
        vec![
            "--bus-mode".into(),
            "client".into(),
            "--bus-connect".into(),
            self.endpoint.clone(),
        ]
    }

    /// Starts the coach again with the same arguments.
    pub fn restart_coach(&mut self) {
        let c = Proc::spawn("coach2", &self.opts_coach_args, &self.env());
        c.expect_line("COACH READY", Duration::from_secs(20));
        self.coach = Some(c);
    }

    /// `lockerroom agreement push --team Alpha FILE [extra]`.
    pub fn push(&self, file: &str, extra: &[&str]) -> (bool, Vec<String>) {
        let mut a: Vec<String> = vec![
            "agreement".into(),
            "push".into(),
            "--team".into(),
            TEAM.into(),
            file.into(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a.extend(self.bus_flags());
        run(&a, &self.env(), Duration::from_secs(30))
    }

    /// `lockerroom coach switch --team Alpha FORMATION`.
    pub fn switch(&self, formation: &str) -> (bool, Vec<String>) {
        let mut a: Vec<String> = vec![
            "coach".into(),
            "switch".into(),
            "--team".into(),
            TEAM.into(),
            formation.into(),
        ];
        a.extend(self.bus_flags());
        run(&a, &self.env(), Duration::from_secs(30))
    }

    /// `lockerroom coach status --team Alpha`.
    pub fn status(&self) -> (bool, Vec<String>) {
        let mut a: Vec<String> = vec![
            "coach".into(),
            "status".into(),
            "--team".into(),
            TEAM.into(),
        ];
        a.extend(self.bus_flags());
        run(&a, &self.env(), Duration::from_secs(30))
    }

    pub fn seen(&self) -> Vec<Seen> {
        self.seen.lock().map(|s| s.clone()).unwrap_or_default()
    }

    pub fn telemetry(&self) -> Vec<PlayerTelemetry> {
        self.seen()
            .into_iter()
            .filter_map(|s| match s {
                Seen::Telemetry(t) => Some(t),
                _ => None,
            })
            .collect()
    }

    /// The latest cycle any player reported.
    pub fn cycle(&self) -> u32 {
        self.telemetry().iter().map(|t| t.cycle).max().unwrap_or(0)
    }

    /// Waits until a player reports a cycle of at least `c`.
    pub fn wait_cycle(&self, c: u32, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        while self.cycle() < c {
            assert!(
                Instant::now() < deadline,
                "cycle {c} not reached within {timeout:?} (at {})",
                self.cycle()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits until `pred` holds on what was seen.
    pub fn wait_for(&self, what: &str, timeout: Duration, pred: impl Fn(&[Seen]) -> bool) {
        let deadline = Instant::now() + timeout;
        loop {
            if pred(&self.seen()) {
                return;
            }
            assert!(
                Instant::now() < deadline,
                "{what}: not within {timeout:?} (cycle {})",
                self.cycle()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits for the server to end the game and exit; returns its RESULT line.
    pub fn wait_end(&mut self, timeout: Duration) -> String {
        let status = self.server.wait_exit(timeout);
        assert!(
            status.is_some(),
            "the server did not finish within {timeout:?} (cycle {})",
            self.cycle()
        );
        std::thread::sleep(Duration::from_millis(300));
        self.server
            .output()
            .into_iter()
            .find(|l| l.starts_with("RESULT "))
            .unwrap_or_default()
    }

    pub fn trainer(&self, order: TrainerOrder) {
        if let Some(tx) = &self.trainer_tx {
            let _ = tx.send(order);
        }
    }

    /// The trainer scores for the opponents: during play, it moves the ball into the
    /// left goal (Alpha's) from just in front of it, with some speed, until the goal is
    /// logged. Returns the goal's cycle and the side it counted for. Panics after
    /// `timeout` without a goal.
    pub fn score_into_left_goal(&self, timeout: Duration) -> (u32, bridge::Side) {
        let deadline = Instant::now() + timeout;
        loop {
            assert!(Instant::now() < deadline, "no goal scored");
            let in_play = self
                .trainer_log
                .lock()
                .expect("log")
                .modes
                .last()
                .map(|m| m.1)
                == Some(PlayMode::PlayOn);
            if in_play {
                self.trainer(TrainerOrder::MoveBall {
                    x: -50.0,
                    y: 0.0,
                    vx: -2.5,
                    vy: 0.0,
                });
            }
            std::thread::sleep(Duration::from_millis(100));
            if let Some((c, side, _)) = self.trainer_log.lock().expect("log").goals.first() {
                return (*c, *side);
            }
        }
    }
}

/// The lossy in-play shaping the loss tests use: half the messages arrive (q = 0.5), one
/// every two cycles.
pub fn lossy_shaping() -> Vec<String> {
    [
        "--shaping",
        "lossy",
        "--shaping-q",
        "0.5",
        "--shaping-rate",
        "1/2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

impl Drop for Game {
    fn drop(&mut self) {
        self.coach.take();
        if let Some(mc) = self.match_coach.take() {
            let _ = self.rt.block_on(mc.finish(Duration::ZERO));
        }
        self.players.clear();
        self.opponents.clear();
        if let Some(r) = self.router.take() {
            let _ = self.rt.block_on(r.close());
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The bus observer: verifies everything of the team and records what matters.
async fn observe(endpoint: &str, key: &str, seen: Arc<Mutex<Vec<Seen>>>) {
    let team = TeamName::new(TEAM).expect("team");
    let key = TeamKey::from_bytes(key.as_bytes()).expect("key");
    let cfg = bus::BusConfig::client(endpoint).to_zenoh().expect("config");
    let session = bus::zenoh::open(cfg).await.expect("zenoh session");
    let mut verifier = Verifier::new(team.clone(), key, u32::MAX);
    let sub = session
        .declare_subscriber(bus::TeamKeys::new(team).all())
        .await
        .expect("subscriber");
    tokio::spawn(async move {
        let _keep = session;
        while let Ok(s) = sub.recv_async().await {
            let k = s.key_expr().as_str().to_owned();
            let b = s.payload().to_bytes();
            let Ok(env) = verifier.verify(&k, &b, None) else {
                continue;
            };
            if let Some(rec) = record(&env)
                && let Ok(mut v) = seen.lock()
            {
                v.push(rec);
            }
        }
    });
}

fn record(env: &Envelope) -> Option<Seen> {
    let p = &env.payload;
    match env.kind {
        MessageKind::Telemetry => bus::envelope::decode_payload::<PlayerTelemetry>(p)
            .ok()
            .map(Seen::Telemetry),
        MessageKind::Agreement => {
            bus::envelope::decode_payload::<Agreement>(p)
                .ok()
                .map(|a| Seen::Agreement {
                    version: a.version().to_owned(),
                    cycle: env.cycle,
                    epoch: env.epoch,
                })
        }
        MessageKind::Formation => bus::envelope::decode_payload::<FormationSwitch>(p)
            .ok()
            .map(|switch| Seen::Switch {
                switch,
                cycle: env.cycle,
            }),
        MessageKind::SyncPoint => {
            bus::envelope::decode_payload::<bus::messages::SyncAnnouncement>(p)
                .ok()
                .map(|a| Seen::Sync {
                    begins: a.begins,
                    cycle: a.cycle,
                    mode: a.play_mode,
                    epoch: env.epoch,
                })
        }
        _ => None,
    }
}

/// The trainer observer: eye on, answers every think, records modes and views, and
/// carries out the test's orders.
async fn trainer(
    addr: std::net::SocketAddr,
    log: Arc<Mutex<TrainerLog>>,
    mut orders: tokio::sync::mpsc::UnboundedReceiver<TrainerOrder>,
    ready: mpsc::Sender<()>,
) {
    let mut conn = match Connection::trainer(addr, 19, ConnectOptions::default()).await {
        Ok(c) => c,
        Err(e) => panic!("trainer: {e}"),
    };
    let _ = conn.send_trainer(&TrainerCommand::Eye(true)).await;
    // The trainer hears the referee only with its ear on.
    let _ = conn.send_trainer(&TrainerCommand::Ear(true)).await;
    let _ = ready.send(());
    let mut mode: Option<PlayMode> = None;
    loop {
        let msg = tokio::select! {
            m = conn.recv_within(Duration::from_secs(30)) => match m { Ok(m) => m, Err(_) => return },
            Some(o) = orders.recv() => {
                match o {
                    TrainerOrder::MoveBall { x, y, vx, vy } => {
                        let cmd = TrainerCommand::Move(bridge::coach::TrainerMove {
                            object: bridge::coach::MoveObject::Ball,
                            x,
                            y,
                            dir: Some(0.0),
                            vel: Some((vx, vy)),
                        });
                        let _ = conn.send_trainer(&cmd).await;
                    }
                }
                continue;
            }
        };
        let referee = match &msg {
            ServerMessage::HearRefereeTrainer { time, msg } => Some((*time, msg.clone())),
            ServerMessage::Hear {
                time,
                heard: bridge::server_msg::Heard::Referee(r),
            } => Some((*time, r.clone())),
            _ => None,
        };
        if let Some((time, msg)) = referee {
            let (time, msg) = (&time, &msg);
            {
                let mut l = log.lock().expect("log");
                match msg {
                    bridge::RefereeMsg::PlayMode(m) => {
                        mode = Some(*m);
                        l.modes.push((*time, *m));
                    }
                    bridge::RefereeMsg::Goal { side, score } => {
                        l.goals.push((*time, *side, *score));
                        let m = match side {
                            bridge::Side::Left => PlayMode::AfterGoalL,
                            bridge::Side::Right => PlayMode::AfterGoalR,
                        };
                        mode = Some(m);
                        l.modes.push((*time, m));
                    }
                    bridge::RefereeMsg::HalfTime => {
                        mode = Some(PlayMode::FirstHalfOver);
                        l.modes.push((*time, PlayMode::FirstHalfOver));
                    }
                    _ => {}
                }
            }
        }
        match &msg {
            ServerMessage::SeeGlobal(g) => {
                let mut ours = BTreeMap::new();
                let mut ball = None;
                for o in &g.objects {
                    match o {
                        GlobalObject::Player(p) if p.team.as_str() == TEAM => {
                            ours.insert(p.unum, p.pos);
                        }
                        GlobalObject::Ball { pos, .. } => ball = Some(*pos),
                        _ => {}
                    }
                }
                let mut l = log.lock().expect("log");
                l.views.push((g.time, mode, ours, ball));
            }
            ServerMessage::Think => {
                let _ = conn.send_trainer(&TrainerCommand::Done).await;
            }
            _ => {}
        }
    }
}

/// A bare player that listens to the online coach.
async fn listener(
    addr: std::net::SocketAddr,
    heard: Arc<Mutex<Vec<(u32, String)>>>,
    ready: mpsc::Sender<()>,
) {
    let (mut conn, _) =
        match Connection::player(addr, TEAM, 19, false, ConnectOptions::default()).await {
            Ok(c) => c,
            Err(e) => panic!("listener: {e}"),
        };
    // rcssserver passes a coach's freeform to players that declared CLang 7 or later.
    let _ = conn
        .send_player(&[bridge::PlayerCommand::Clang { min: 7, max: 16 }])
        .await;
    let _ = ready.send(());
    loop {
        let msg = match conn.recv_within(Duration::from_secs(30)).await {
            Ok(m) => m,
            Err(bridge::connection::ConnectionError::Decode(_)) => continue,
            Err(_) => return,
        };
        match msg {
            ServerMessage::Hear {
                time,
                heard:
                    bridge::server_msg::Heard::OnlineCoach {
                        msg: bridge::server_msg::CoachMsg::Freeform(text),
                        ..
                    },
            } => {
                if let Ok(mut h) = heard.lock() {
                    h.push((time, text));
                }
            }
            ServerMessage::Think => {
                let _ = conn.send_player(&[bridge::PlayerCommand::Done]).await;
            }
            _ => {}
        }
    }
}

/// Where position `p` of `formation` stands before a kick-off, as the player moves there
/// (`agents::team::external::before_kick_off`: its home point, at most -0.5 in x), in
/// the left team's frame.
pub fn kick_off_spot(a: &Agreement, formation: &str, position: u8) -> Option<(f64, f64)> {
    let f = a.formation(formation)?;
    let home = f.position(position)?.home;
    Some((home.x.min(-0.5), home.y))
}

pub fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

pub fn shipped(name: &str) -> Agreement {
    Agreement::shipped(name).expect("shipped").expect("valid")
}

pub fn path_str(p: &Path) -> String {
    p.display().to_string()
}

/// The checks shared with the lossy variant (`coach_under_loss.rs`): returns a summary.
pub fn check_hot_swap(g: &Game, b_version: &str, within: u32) -> String {
    let b = shipped("attacking");
    assert_eq!(b.version(), b_version);
    let a = shipped("default");
    let log = g.trainer_log.lock().expect("trainer log");
    let ht = log
        .half_time()
        .unwrap_or_else(|| panic!("no half time seen; modes {:?}", log.modes));
    assert_eq!(ht, g.half, "half time at the end of the first half");
    let ko = log
        .kick_off_at_or_after(ht)
        .unwrap_or_else(|| panic!("no second-half kick-off; modes {:?}", log.modes));

    // Telemetry: everyone on A in the first half, nobody on B before half time, everyone
    // on B within `within` cycles of the kick-off.
    let tel = g.telemetry();
    let first_on = |version: &str, unum: u8| {
        tel.iter()
            .filter(|t| t.unum == unum && t.agreement_version == version)
            .map(|t| t.cycle)
            .min()
    };
    for unum in 1..=11 {
        let on_a = first_on(a.version(), unum);
        assert!(
            on_a.is_some_and(|c| c < ht),
            "player {unum} was never on {} before half time",
            a.version()
        );
        let first_b = tel
            .iter()
            .filter(|t| t.unum == unum && t.agreement_version == b_version)
            .min_by_key(|t| t.cycle)
            .unwrap_or_else(|| panic!("player {unum} never reported {b_version}"));
        assert!(
            first_b.cycle >= ht,
            "player {unum} reported {b_version} at {}, before half time ({ht})",
            first_b.cycle
        );
        // Telemetry may lose a report at the sync point's burst (it is sent with "drop"
        // congestion control); every report carries the cycle its agreement was adopted.
        let adopted = first_b.agreement_adopted_cycle;
        // The report itself: within three telemetry periods (10 cycles each) of the
        // adoption; losing three in a row under the test's loss would be a broken path.
        let report_by = ko + within + 30;
        if adopted > ko + within || first_b.cycle > report_by {
            let reports: Vec<_> = tel
                .iter()
                .filter(|t| t.unum == unum && t.cycle + 15 >= ht && t.cycle <= first_b.cycle)
                .collect();
            eprintln!("player {unum} reports: {reports:?}");
        }
        assert!(
            adopted >= ht,
            "player {unum} adopted {b_version} at {adopted}, before half time ({ht})"
        );
        assert!(
            adopted <= ko + within && first_b.cycle <= report_by,
            "player {unum} adopted {b_version} at {adopted} (first report {}), more than {within} cycles after the kick-off at {ko}",
            first_b.cycle
        );
    }

    // The coach's own summary, printed when it leaves after the game.
    if let Some(c) = g.coach.as_ref() {
        let deadline = Instant::now() + Duration::from_secs(20);
        let line = loop {
            let found = c
                .output()
                .into_iter()
                .filter_map(|l| coach::tally::parse_adopted_line(&l))
                .find(|l| l.agreement == b_version);
            if let Some(l) = found {
                break l;
            }
            assert!(
                Instant::now() < deadline,
                "the coach printed no ADOPTED line for {b_version}"
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        assert_eq!(line.team, TEAM);
        assert_eq!(line.players, 11, "{line:?}");
        assert!(
            line.by_cycle.is_some_and(|n| n >= ht && n <= ko + within),
            "{line:?}"
        );
    }

    // Positions: before the second-half kick-off every player stands on its kick-off
    // spot of the formation B's rule names for the score at half time.
    let (l, r) = log.goals_before(ht);
    let gd = i32::try_from(l).unwrap_or(0) - i32::try_from(r).unwrap_or(0);
    let f_b = b.evaluate_switch_rule(2 * g.half - ht, gd).to_owned();
    let f_a = a.evaluate_switch_rule(2 * g.half - ht, gd).to_owned();
    let held: Vec<(u8, String)> = (1..=11u8)
        .filter_map(|u| {
            tel.iter()
                .filter(|t| t.unum == u && t.agreement_version == b_version)
                .min_by_key(|t| t.cycle)
                .map(|t| (u, t.formation.clone()))
        })
        .collect();
    assert!(
        held.len() == 11 && held.iter().all(|(_, f)| *f == f_b),
        "formations held on {b_version}: {held:?}; B's rule says {f_b}"
    );
    let view = log
        .last_view_before_kick_off(ht)
        .unwrap_or_else(|| panic!("no global view at cycle {ht} before the kick-off"));
    let mut on_spot = 0;
    let mut off_a = 0;
    let mut detail = Vec::new();
    for unum in 1..=11u8 {
        let pos = *view
            .get(&unum)
            .unwrap_or_else(|| panic!("player {unum} not in the view"));
        let spot_b = kick_off_spot(&b, &f_b, unum).expect("spot");
        let spot_a = kick_off_spot(&a, &f_a, unum).expect("spot");
        let d = dist(pos, spot_b);
        if d <= 1.5 {
            on_spot += 1;
        }
        if dist(spot_a, spot_b) > 3.0 && dist(pos, spot_a) > 3.0 {
            off_a += 1;
        }
        detail.push(format!(
            "{unum}: at ({:.1},{:.1}) B spot ({:.1},{:.1}) d={d:.1}",
            pos.0, pos.1, spot_b.0, spot_b.1
        ));
    }
    // The kick-off taker may stand at the ball instead of its spot.
    assert!(
        on_spot >= 10,
        "only {on_spot}/11 players on {f_b}'s spots:\n{}",
        detail.join("\n")
    );
    if f_a != f_b {
        assert!(
            off_a >= 2,
            "the players are not visibly off {f_a}'s spots:\n{}",
            detail.join("\n")
        );
    }
    format!(
        "half time {ht}, kick-off {ko}, {f_b} held by 11, {on_spot}/11 on its spots (A would be {f_a})"
    )
}
