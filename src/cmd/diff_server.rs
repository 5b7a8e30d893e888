//! `lockerroom diff-server --rcssserver PATH`: differential testing of the embedded
//! server against a real rcssserver.
//!
//! Each scenario is generated from a seed ([`Scenario::generate`]): a parameter set
//! (noise off, so both servers are deterministic), two or more players of two teams,
//! maybe heterogeneous types, a ball, and every player's commands for every cycle. The
//! same scripted clients play it on both servers in synch mode: a trainer on the
//! trainer port sets the situation up (`change_player_type`, `move`, `change_mode`)
//! and watches (`eye on`, `ear on`); the players send their commands cycle by cycle,
//! keyed by the time of their own `sense_body`, as a real client does.
//!
//! Everything each client hears from cycle 1 on is compared message by message, value
//! by value: texts must be equal, numbers within one unit of their last printed digit
//! ("print precision"). The handshake's `player_type` lines are compared too (the
//! heterogeneous types must come out of the same seed the same). Each side's
//! transcript is written in the fixture format (`<`/`>` lines, what `decode` and
//! `trace-check` read) to `--out`, and the run ends with one line:
//! `DIFF scenarios=N samples=M outside=K` (exit 1 when K > 0 or a scenario failed).
//!
//! rcssserver binds every interface on fixed ports, so, as the reference README says,
//! it runs with a private conf folder (`RCSS_CONF_DIR`) and in a private network
//! namespace: unless `--no-netns` is given, the command re-runs itself under
//! `unshare -n` (root is needed) with only the loopback link up.
//!
//! Left out on purpose, because rcssserver draws a random number for them even with
//! every noise parameter off, so no two servers can agree on them: tackles and fouls
//! (`drand(0, 1) < prob`), catches in a heterogeneous goalie's stretched catch area,
//! and several commands from two clients in one poll (rcssserver shuffles its
//! clients): so at most one player kicks in a cycle.

use std::fmt::Write as _;
use std::io::Write as _;
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The rcssserver binary to compare against.
    #[arg(long)]
    pub rcssserver: PathBuf,
    /// How many scenarios.
    #[arg(long, default_value_t = 50)]
    pub scenarios: u32,
    /// Seed of the first scenario; scenario k uses seed + k.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cycles of play per scenario.
    #[arg(long, default_value_t = 40)]
    pub cycles: u32,
    /// Folder for both servers' transcripts (default: a folder under the temp dir).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print at most this many differences per scenario.
    #[arg(long, default_value_t = 5)]
    pub show: usize,
    /// Run in the current network namespace (when the caller made a private one).
    #[arg(long)]
    pub no_netns: bool,
    /// What to compare: `physics` is what the trainer sees (`see_global`, referee
    /// calls, replies, the players' says) and every player's `sense_body`; `all`
    /// adds the players' `see` and `hear`.
    #[arg(long, value_enum, default_value_t = Scope::All)]
    pub compare: Scope,
}

/// Which messages [`compare`] looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scope {
    Physics,
    All,
}

impl Scope {
    fn keeps(self, client: usize, msg: &str) -> bool {
        match self {
            Scope::All => true,
            Scope::Physics => {
                client == 0
                    || !(msg.starts_with("(see ")
                        || (msg.starts_with("(hear ") && !msg.contains(" referee ")))
            }
        }
    }
}

/// Set in the environment of the re-run inside the private namespace.
const NETNS_ENV: &str = "LOCKERROOM_DIFF_NETNS";

pub fn run(args: Args) -> Result<()> {
    if !args.rcssserver.is_file() {
        bail!(
            "--rcssserver {}: no such file (the reference rcssserver is in ../shared/reference/rcssserver/bin/rcssserver)",
            args.rcssserver.display()
        );
    }
    if !args.no_netns && std::env::var_os(NETNS_ENV).is_none() {
        return rerun_in_netns();
    }
    let out = args.out.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("lockerroom-diff-{}", std::process::id()))
    });
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let conf = out.join("rcss-conf");
    let rcss = std::fs::canonicalize(&args.rcssserver)?;

    let bar = indicatif::ProgressBar::new(u64::from(args.scenarios));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} scenarios, {eta} left {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let (mut samples, mut outside, mut failed) = (0u64, 0u64, 0u32);
    for k in 0..args.scenarios {
        let seed = args.seed + u64::from(k);
        let sc = Scenario::generate(seed, args.cycles);
        let result = (|| -> Result<(Run, Run)> {
            let ours = run_ours(&sc).context("on the embedded server")?;
            let theirs = run_rcssserver(&rcss, &conf, &sc).context("on rcssserver")?;
            Ok((ours, theirs))
        })();
        match result {
            Ok((ours, theirs)) => {
                write_transcripts(&out, &format!("s{seed}.ours"), &sc, &ours)?;
                write_transcripts(&out, &format!("s{seed}.rcssserver"), &sc, &theirs)?;
                let d = compare(&theirs, &ours, args.compare);
                samples += d.samples;
                outside += d.outside.len() as u64;
                if !d.outside.is_empty() {
                    let mut text = format!(
                        "scenario seed={seed} kind={} params=[{}]: {} of {} values outside\n",
                        sc.kind.name(),
                        sc.settings.join(" "),
                        d.outside.len(),
                        d.samples
                    );
                    for o in d.outside.iter().take(args.show) {
                        let _ = writeln!(text, "  {o}");
                    }
                    bar.suspend(|| print!("{text}"));
                }
            }
            Err(e) => {
                failed += 1;
                bar.suspend(|| println!("scenario seed={seed}: could not run: {e:#}"));
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "DIFF scenarios={} samples={samples} outside={outside}{}",
        args.scenarios,
        if failed > 0 {
            format!(" failed={failed}")
        } else {
            String::new()
        }
    );
    eprintln!("transcripts in {}", out.display());
    if outside > 0 || failed > 0 {
        std::process::exit(1);
    }
    Ok(())
}

/// Run this same command again under `unshare -n`, with the loopback link up.
fn rerun_in_netns() -> Result<()> {
    let exe = std::env::current_exe()?;
    for tool in ["unshare", "ip"] {
        if !Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .stdout(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
        {
            bail!(
                "`{tool}` is missing: diff-server runs rcssserver in a private network namespace (util-linux and iproute2), or pass --no-netns inside one you made"
            );
        }
    }
    let status = Command::new("unshare")
        .arg("-n")
        .arg("--")
        .arg("sh")
        .arg("-c")
        .arg("ip link set lo up && exec \"$0\" \"$@\"")
        .arg(&exe)
        .args(std::env::args_os().skip(1))
        .env(NETNS_ENV, "1")
        .status()
        .context("running unshare -n (a private network namespace needs root)")?;
    std::process::exit(status.code().unwrap_or(1));
}

// ------------------------------------------------------------------- scenarios ----

/// What a scenario is mostly about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A rolling ball among players who do anything.
    Free,
    /// A ball that passes a goal post closely.
    Post,
    /// A ball that leaves the field (kick-in, goal kick, corner, goal).
    Out,
    /// Players close together and to the ball, dashing into each other.
    Collide,
    /// A player beside the ball who kicks it.
    Kick,
    /// The left goalie (default type) and a ball rolling at it; it catches.
    Catch,
}

impl Kind {
    const ALL: [Kind; 6] = [
        Kind::Free,
        Kind::Post,
        Kind::Out,
        Kind::Collide,
        Kind::Kick,
        Kind::Catch,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Kind::Free => "free",
            Kind::Post => "post",
            Kind::Out => "out",
            Kind::Collide => "collide",
            Kind::Kick => "kick",
            Kind::Catch => "catch",
        }
    }
}

/// One player of a scenario.
#[derive(Debug, Clone)]
pub struct Placed {
    pub left: bool,
    pub unum: u8,
    pub goalie: bool,
    /// A heterogeneous type set by the trainer before kick-off.
    pub ptype: Option<u8>,
    pub x: f64,
    pub y: f64,
    pub body: f64,
}

/// A seeded scenario: everything both servers are given.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub seed: u64,
    pub kind: Kind,
    /// `server::k=v` / `player::k=v` for both servers.
    pub settings: Vec<String>,
    pub players: Vec<Placed>,
    /// Ball x, y, vx, vy.
    pub ball: [f64; 4],
    /// `commands[t - 1][i]`: what player i sends after its `sense_body` of time t.
    pub commands: Vec<Vec<Vec<String>>>,
    pub cycles: u32,
}

struct Draw(ChaCha8Rng);

impl Draw {
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A value printed with one decimal, as a client would type it.
    fn tenth(&mut self, lo: f64, hi: f64) -> f64 {
        (self.range(lo, hi) * 10.0).round() / 10.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.0.next_u64() % n
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// Noise off on both servers (and no logs), so the step is deterministic.
const BASE_SETTINGS: &[&str] = &[
    "server::player_rand=0",
    "server::ball_rand=0",
    "server::kick_rand=0",
    "server::wind_none=true",
    "server::wind_rand=0",
    "player::kick_rand_delta_factor=0",
    "player::random_seed=19",
];

/// Non-default parameter sets a scenario may add.
const PARAM_SETS: &[&[&str]] = &[
    &[],
    &[
        "server::ball_decay=0.9",
        "server::ball_speed_max=2.5",
        "server::kick_power_rate=0.03",
    ],
    &[
        "server::dash_angle_step=15",
        "server::side_dash_rate=0.5",
        "server::back_dash_rate=0.7",
        "server::player_accel_max=0.8",
    ],
    &[
        "server::inertia_moment=3",
        "server::stamina_max=4000",
        "server::extra_stamina=100",
        "server::effort_dec_thr=0.5",
    ],
    &["server::goal_width=16", "server::ball_size=0.1"],
    &["server::catchable_area_l=1.5", "server::catch_ban_cycle=3"],
];

impl Scenario {
    pub fn generate(seed: u64, cycles: u32) -> Scenario {
        let mut d = Draw(ChaCha8Rng::seed_from_u64(seed ^ 0xD1FF_5E4F));
        let kind = Kind::ALL[d.below(Kind::ALL.len() as u64) as usize];
        let mut settings: Vec<String> = BASE_SETTINGS.iter().map(|s| s.to_string()).collect();
        let set = PARAM_SETS[d.below(PARAM_SETS.len() as u64) as usize];
        settings.extend(set.iter().map(|s| s.to_string()));
        let hetero = d.chance(0.5);

        let n_left = 1 + d.below(3) as u8;
        let n_right = 1 + d.below(3) as u8;
        let left_goalie = kind == Kind::Catch || d.chance(0.3);
        let mut players = Vec::new();
        let (bx, by, bvx, bvy);
        match kind {
            Kind::Post => {
                let side = if d.chance(0.5) { 1.0 } else { -1.0 };
                let post_y = side * 7.07;
                bx = d.range(40.0, 50.0);
                by = post_y + d.range(-0.3, 0.3);
                bvx = d.range(1.0, 2.7);
                bvy = d.range(-0.05, 0.05) * if d.chance(0.3) { 0.0 } else { 1.0 };
            }
            Kind::Out => {
                bx = d.range(-45.0, 45.0);
                by = if d.chance(0.5) { 30.0 } else { -30.0 } + d.range(-2.0, 2.0);
                let a = d.range(-3.1, 3.1);
                let v = d.range(1.0, 2.8);
                bvx = v * a.cos();
                bvy = v * a.sin();
            }
            Kind::Catch => {
                bx = d.range(-44.0, -36.0);
                by = d.range(-8.0, 8.0);
                let aim = (-51.0 - bx, d.range(-3.0, 3.0) - by);
                let r = (aim.0 * aim.0 + aim.1 * aim.1).sqrt();
                let v = d.range(0.8, 2.0);
                bvx = v * aim.0 / r;
                bvy = v * aim.1 / r;
            }
            _ => {
                bx = d.range(-40.0, 40.0);
                by = d.range(-25.0, 25.0);
                let v = if kind == Kind::Kick {
                    0.0
                } else {
                    d.range(0.0, 2.5)
                };
                let a = d.range(-3.1, 3.1);
                bvx = v * a.cos();
                bvy = v * a.sin();
            }
        }
        for (left, n) in [(true, n_left), (false, n_right)] {
            for unum in 1..=n {
                let goalie = left && unum == 1 && left_goalie;
                let (x, y) = if goalie && kind == Kind::Catch {
                    (d.range(-50.0, -47.0), d.range(-4.0, 4.0))
                } else if matches!(kind, Kind::Collide | Kind::Kick) {
                    (bx + d.range(-2.0, 2.0), by + d.range(-2.0, 2.0))
                } else {
                    (bx + d.range(-12.0, 12.0), by + d.range(-10.0, 10.0))
                };
                players.push(Placed {
                    left,
                    unum,
                    goalie,
                    // A goalie keeps the default type: a stretched catch area makes
                    // rcssserver draw a random number.
                    ptype: (hetero && !goalie && d.chance(0.7)).then(|| d.below(18) as u8),
                    x: x.clamp(-52.0, 52.0),
                    y: y.clamp(-33.0, 33.0),
                    body: d.tenth(-180.0, 180.0),
                });
            }
        }
        let mut commands = Vec::new();
        for _t in 1..=cycles {
            let mut per = Vec::new();
            let mut kicked = false;
            for p in &players {
                let mut c = commands_for(&mut d, kind, p);
                // One kick a cycle at most: rcssserver carries a kick out when it
                // reads the command, and it reads its clients in a shuffled order, so
                // of two kickers in one cycle which kicked first (the ball's last
                // toucher, an offside mark set by the one and broken by the other) is
                // its draw, not the scenario's. The draws stay as they were.
                let kick = c.iter().any(|x| x.starts_with("(kick "));
                if kick && kicked {
                    c.retain(|x| !x.starts_with("(kick "));
                }
                kicked |= kick;
                per.push(c);
            }
            commands.push(per);
        }
        Scenario {
            seed,
            kind,
            settings,
            players,
            ball: [bx, by, bvx, bvy],
            commands,
            cycles,
        }
    }

    fn team(left: bool) -> &'static str {
        if left { "Alpha" } else { "Beta" }
    }
}

/// One cycle's commands for a player: at most one body command, plus maybe neck,
/// view, say, point and attention.
fn commands_for(d: &mut Draw, kind: Kind, p: &Placed) -> Vec<String> {
    let mut v = Vec::new();
    let body = d.below(100);
    let kick_weight = match kind {
        Kind::Kick | Kind::Collide => 35,
        _ => 10,
    };
    if p.goalie && kind == Kind::Catch && body < 25 {
        v.push(format!("(catch {})", d.tenth(-90.0, 90.0)));
    } else if body < kick_weight {
        v.push(format!(
            "(kick {} {})",
            d.tenth(0.0, 100.0),
            d.tenth(-180.0, 180.0)
        ));
    } else if body < kick_weight + 35 {
        if d.chance(0.5) {
            v.push(format!("(dash {})", d.tenth(-100.0, 100.0)));
        } else {
            v.push(format!(
                "(dash {} {})",
                d.tenth(-100.0, 100.0),
                d.tenth(-180.0, 180.0)
            ));
        }
    } else if body < kick_weight + 40 {
        v.push(format!(
            "(dash (l {} {}) (r {} {}))",
            d.tenth(0.0, 100.0),
            d.tenth(-90.0, 90.0),
            d.tenth(0.0, 100.0),
            d.tenth(-90.0, 90.0)
        ));
    } else if body < kick_weight + 55 {
        v.push(format!("(turn {})", d.tenth(-180.0, 180.0)));
    }
    if d.chance(0.3) {
        v.push(format!("(turn_neck {})", d.tenth(-90.0, 90.0)));
    }
    if d.chance(0.05) {
        let w = ["narrow", "normal", "wide"][d.below(3) as usize];
        v.push(format!("(change_view {w})"));
    }
    if d.chance(0.1) {
        v.push(format!("(say \"m{}\")", d.below(1000)));
    }
    if d.chance(0.05) {
        v.push(format!(
            "(pointto {} {})",
            d.tenth(1.0, 30.0),
            d.tenth(-90.0, 90.0)
        ));
    }
    if d.chance(0.05) {
        v.push(format!("(attentionto our {})", 1 + d.below(3)));
    }
    v
}

// --------------------------------------------------------------------- running ----

/// What every client heard: `(client, time, message)`, plus the handshake's
/// `player_type` lines, and every line both ways for the transcript.
#[derive(Debug, Default)]
pub struct Run {
    pub heard: Vec<(usize, u32, String)>,
    pub types: Vec<String>,
    /// `(client, line)`: every datagram both ways, in order.
    pub transcript: Vec<(usize, String)>,
}

struct Client {
    /// 0 is the trainer, then the players in the scenario's order.
    id: usize,
    sock: UdpSocket,
    server: SocketAddr,
    /// The well-known port it talks to (the transcript's port column).
    port: u16,
    time: u32,
    thinking: bool,
}

impl Client {
    fn new(id: usize, server: SocketAddr) -> Result<Client> {
        let sock = UdpSocket::bind("127.0.0.1:0")?;
        sock.set_read_timeout(Some(Duration::from_secs(3)))?;
        Ok(Client {
            id,
            sock,
            server,
            port: server.port(),
            time: 0,
            thinking: false,
        })
    }

    fn send(&self, run: &mut Run, msg: &str) -> Result<()> {
        run.transcript
            .push((self.id, format!("> {} {} {msg}", self.port, self.time)));
        let mut b = msg.as_bytes().to_vec();
        b.push(0);
        self.sock.send_to(&b, self.server)?;
        Ok(())
    }

    /// A datagram that is already here, if any.
    fn try_recv(&mut self, run: &mut Run) -> Result<Option<String>> {
        self.sock.set_nonblocking(true)?;
        let mut buf = [0u8; 1];
        let here = self.sock.peek_from(&mut buf).is_ok();
        self.sock.set_nonblocking(false)?;
        if here {
            self.recv(run).map(Some)
        } else {
            Ok(None)
        }
    }

    fn recv(&mut self, run: &mut Run) -> Result<String> {
        let mut buf = [0u8; 8192];
        let (n, from) = self
            .sock
            .recv_from(&mut buf)
            .map_err(|e| anyhow!("no answer from the server in 3 s: {e}"))?;
        // Every client gets a dedicated reply port; later messages go there.
        self.server = from;
        let b = &buf[..n];
        let b = b.split(|&c| c == 0).next().unwrap_or(b);
        let s = String::from_utf8_lossy(b).into_owned();
        if let Some(t) = message_time(&s) {
            self.time = t;
        }
        run.transcript
            .push((self.id, format!("< {} {} {s}", self.port, self.time)));
        Ok(s)
    }
}

/// The time a server message carries, if it carries one.
fn message_time(s: &str) -> Option<u32> {
    for head in [
        "(sense_body ",
        "(see_global ",
        "(see ",
        "(hear ",
        "(fullstate ",
    ] {
        if let Some(rest) = s.strip_prefix(head) {
            let end = rest
                .find(|c: char| !c.is_ascii_digit())
                .unwrap_or(rest.len());
            return rest[..end].parse().ok();
        }
    }
    None
}

/// Play the scenario against a server whose player and trainer ports are given.
fn drive(sc: &Scenario, player_port: u16, trainer_port: u16) -> Result<Run> {
    let mut run = Run::default();
    let host = |p: u16| SocketAddr::from(([127, 0, 0, 1], p));
    let mut trainer = Client::new(0, host(trainer_port))?;
    trainer.send(&mut run, "(init (version 19))")?;
    loop {
        let m = trainer.recv(&mut run)?;
        if m.starts_with("(error") {
            bail!("the trainer was refused: {m}");
        }
        if m.starts_with("(player_type ") {
            run.types.push(m.clone());
            if run.types.len() == 18 {
                break;
            }
        }
    }
    let mut players = Vec::new();
    for (k, p) in sc.players.iter().enumerate() {
        let mut c = Client::new(k + 1, host(player_port))?;
        let init = format!(
            "(init {} (version 19){})",
            Scenario::team(p.left),
            if p.goalie { " (goalie)" } else { "" }
        );
        c.send(&mut run, &init)?;
        let m = c.recv(&mut run)?;
        let want = format!("(init {} {} ", if p.left { "l" } else { "r" }, p.unum);
        if !m.starts_with(&want) {
            bail!("{init} was answered {m}");
        }
        c.thinking = true;
        players.push(c);
    }
    trainer.send(&mut run, "(eye on)")?;
    trainer.send(&mut run, "(ear on)")?;
    trainer.thinking = true;

    let deadline = Instant::now() + Duration::from_secs(60);
    let mut set_up = false;
    let mut done = vec![false; players.len() + 1];
    // Each client, in turn, reads up to its next `(think)` and answers at once, so no
    // client ever has two thinks waiting.
    while done.iter().any(|d| !d) {
        if Instant::now() > deadline {
            bail!("the scenario did not finish in 60 s");
        }
        for (i, d) in done.iter_mut().enumerate() {
            if *d {
                continue;
            }
            let c = if i == 0 {
                &mut trainer
            } else {
                &mut players[i - 1]
            };
            let played = 1..=sc.cycles;
            loop {
                let m = c.recv(&mut run)?;
                if m == "(think)" {
                    break;
                }
                if played.contains(&c.time) {
                    run.heard.push((i, c.time, m));
                }
            }
            // A think the server sent while this client was still connecting others
            // may be waiting behind this one: answer the newest, or the client would
            // stay a round behind the server from now on.
            while let Some(m) = c.try_recv(&mut run)? {
                if m != "(think)" && played.contains(&c.time) {
                    run.heard.push((i, c.time, m));
                }
            }
            if i == 0 {
                if !set_up {
                    set_up = true;
                    for p in &sc.players {
                        let team = Scenario::team(p.left);
                        if let Some(t) = p.ptype {
                            c.send(
                                &mut run,
                                &format!("(change_player_type {team} {} {t})", p.unum),
                            )?;
                        }
                        c.send(
                            &mut run,
                            &format!(
                                "(move (player {team} {}) {} {} {} 0 0)",
                                p.unum,
                                num(p.x),
                                num(p.y),
                                num(p.body)
                            ),
                        )?;
                    }
                    let [x, y, vx, vy] = sc.ball;
                    c.send(
                        &mut run,
                        &format!(
                            "(move (ball) {} {} 0 {} {})",
                            num(x),
                            num(y),
                            num(vx),
                            num(vy)
                        ),
                    )?;
                    c.send(&mut run, "(change_mode play_on)")?;
                }
            } else if played.contains(&c.time) {
                for cmd in &sc.commands[(c.time - 1) as usize][i - 1] {
                    c.send(&mut run, cmd)?;
                }
            }
            c.send(&mut run, "(done)")?;
            if c.time > sc.cycles {
                *d = true;
            }
        }
    }
    for c in players.iter().chain(std::iter::once(&trainer)) {
        let _ = c.send(&mut run, "(bye)");
    }
    Ok(run)
}

/// Numbers as a client writes them: short, exact enough.
fn num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// The embedded server, in this process, on free loopback ports.
fn run_ours(sc: &Scenario) -> Result<Run> {
    let mut config = server::net::ServerConfig::default();
    for s in common_settings().iter().chain(&sc.settings) {
        config
            .server
            .apply_assignment(&mut config.player, s)
            .map_err(|e| anyhow!("setting `{s}`: {e}"))?;
    }
    config.server.port = 0;
    config.server.coach_port = 0;
    config.server.olcoach_port = 0;
    config.seed = sc.seed;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let srv = rt.block_on(server::net::Server::bind(config))?;
    let (p, t, _) = srv.ports();
    let run = drive(sc, p, t);
    let _ = rt.block_on(srv.stop());
    run
}

/// Settings both servers get beyond the scenario's own.
fn common_settings() -> Vec<String> {
    [
        "server::synch_mode=true",
        "server::auto_mode=false",
        "server::coach_w_referee=true",
        "server::game_logging=false",
        "server::text_logging=false",
        "server::penalty_shoot_outs=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// The real server, on its fixed ports (in the private namespace), in a conf folder
/// of its own that it creates afresh.
///
/// Fresh, because rcssserver 19 plays differently when it reads a `server.conf`
/// than when it writes one: reading `server::player_size` (likewise `ball_size`,
/// `kickable_margin`, `control_radius`) goes through a setter that subtracts the
/// old value from the derived `kickable_area` and `control_radius_width` and adds
/// the new one (serverparam.cpp, `setPlayerSize`), which leaves them an ulp or so off
/// the defaults' sum. With the conf folder of the scenario before, seed 32 differed
/// at a kick-off clearing on a player at the circle's edge (velocity kept or zeroed);
/// bisecting the file's lines found `player_size` alone does it. Writing a fresh
/// folder, rcssserver parses only the command line, as the embedded server models.
fn run_rcssserver(bin: &Path, conf_root: &Path, sc: &Scenario) -> Result<Run> {
    let conf = conf_root.join(format!("s{}", sc.seed));
    if conf.exists() {
        std::fs::remove_dir_all(&conf).with_context(|| format!("clearing {}", conf.display()))?;
    }
    std::fs::create_dir_all(&conf).with_context(|| format!("creating {}", conf.display()))?;
    let log = conf.join("rcssserver.log");
    let log_file = std::fs::File::create(&log)?;
    let mut child = Command::new(bin)
        .args(common_settings())
        .args(&sc.settings)
        .env("RCSS_CONF_DIR", &conf)
        .current_dir(&conf)
        .stdin(Stdio::null())
        .stdout(log_file.try_clone()?)
        .stderr(log_file)
        .spawn()
        .with_context(|| format!("starting {}", bin.display()))?;
    struct Kill<'a>(&'a mut Child);
    impl Drop for Kill<'_> {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let guard = Kill(&mut child);
    wait_for_port(6001, guard.0)?;
    drive(sc, 6000, 6001).with_context(|| format!("rcssserver's output is in {}", log.display()))
}

/// Wait until something answers UDP on the trainer port (rcssserver takes a moment
/// to write its conf files and bind).
fn wait_for_port(port: u16, child: &mut Child) -> Result<()> {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) {
        if let Some(st) = child.try_wait()? {
            bail!("rcssserver exited at start-up ({st})");
        }
        // Binding the port ourselves fails once the server holds it.
        if UdpSocket::bind(("0.0.0.0", port)).is_err() {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    bail!("rcssserver did not bind port {port} in 10 s")
}

/// One transcript per client, in the fixture format (`STEM.trainer.txt`,
/// `STEM.alpha1.txt`, ...), as the recorded rcssserver transcripts are.
fn write_transcripts(dir: &Path, stem: &str, sc: &Scenario, run: &Run) -> Result<()> {
    for id in 0..=sc.players.len() {
        let name = if id == 0 {
            "trainer".to_string()
        } else {
            let p = &sc.players[id - 1];
            format!("{}{}", Scenario::team(p.left).to_lowercase(), p.unum)
        };
        let path = dir.join(format!("{stem}.{name}.txt"));
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
        writeln!(
            f,
            "# diff-server scenario seed={} kind={} settings={}",
            sc.seed,
            sc.kind.name(),
            sc.settings.join(" ")
        )?;
        for (_, l) in run.transcript.iter().filter(|(c, _)| *c == id) {
            writeln!(f, "{l}")?;
        }
    }
    Ok(())
}

// ------------------------------------------------------------------ comparison ----

/// How two runs compare.
#[derive(Debug, Default)]
pub struct Diff {
    pub samples: u64,
    pub outside: Vec<String>,
}

/// Compare what every client heard, cycle by cycle, message by message.
pub fn compare(reference: &Run, ours: &Run, scope: Scope) -> Diff {
    let mut d = Diff::default();
    for (k, (a, b)) in reference.types.iter().zip(&ours.types).enumerate() {
        compare_message(&format!("player_type {k}"), a, b, &mut d);
    }
    if reference.types.len() != ours.types.len() {
        d.outside.push(format!(
            "{} player types against {}",
            reference.types.len(),
            ours.types.len()
        ));
    }
    let (ga, gb) = (by_cycle(reference, scope), by_cycle(ours, scope));
    let keys: std::collections::BTreeSet<_> = ga.keys().chain(gb.keys()).copied().collect();
    for key in keys {
        let empty = Vec::new();
        let a = ga.get(&key).unwrap_or(&empty);
        let b = gb.get(&key).unwrap_or(&empty);
        let who = if key.0 == 0 {
            "trainer".to_string()
        } else {
            format!("player {}", key.0)
        };
        let ctx = format!("{who} t={}", key.1);
        for (x, y) in a.iter().zip(b.iter()) {
            compare_message(&ctx, x, y, &mut d);
        }
        for x in a.iter().skip(b.len()) {
            d.outside.push(format!("{ctx}: only rcssserver sent {x}"));
        }
        for y in b.iter().skip(a.len()) {
            d.outside.push(format!("{ctx}: only ours sent {y}"));
        }
    }
    d
}

/// Every client's messages in scope, by (client, time). What the trainer hears in a
/// cycle is put in one order: in the slots its hears took, the referee's calls first
/// (in the order they came) and then the players' says, sorted. rcssserver reads its
/// clients in a shuffled order each poll and carries a say, and a kick with the call
/// it may bring (an offside), out as it reads them, so of one cycle's says and such
/// calls which reach the trainer first is its draw (seed 87: an offside and a say).
fn by_cycle(r: &Run, scope: Scope) -> std::collections::BTreeMap<(usize, u32), Vec<&str>> {
    let mut m: std::collections::BTreeMap<(usize, u32), Vec<&str>> = Default::default();
    for (c, t, s) in &r.heard {
        if scope.keeps(*c, s) {
            m.entry((*c, *t)).or_default().push(s.as_str());
        }
    }
    for ((c, _), v) in m.iter_mut() {
        if *c == 0 {
            canonical_hears(v);
        }
    }
    m
}

/// The trainer's hears of one cycle in their canonical order (see [`by_cycle`]).
fn canonical_hears(v: &mut [&str]) {
    let is_say = |s: &str| s.starts_with("(hear ") && s.contains(" (p \"");
    let is_call = |s: &str| s.starts_with("(hear referee ");
    let slots: Vec<usize> = (0..v.len())
        .filter(|&k| is_say(v[k]) || is_call(v[k]))
        .collect();
    let calls: Vec<&str> = slots.iter().map(|&k| v[k]).filter(|s| is_call(s)).collect();
    let mut says: Vec<&str> = slots.iter().map(|&k| v[k]).filter(|s| is_say(s)).collect();
    says.sort_unstable();
    for (k, s) in slots.into_iter().zip(calls.into_iter().chain(says)) {
        v[k] = s;
    }
}

fn tokens(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b' ' | b'\t' => i += 1,
            b'(' | b')' => {
                out.push(&s[i..i + 1]);
                i += 1;
            }
            b'"' => {
                let end = s[i + 1..].find('"').map(|e| i + 2 + e).unwrap_or(b.len());
                out.push(&s[i..end]);
                i = end;
            }
            _ => {
                let end = s[i..]
                    .find([' ', '(', ')'])
                    .map(|e| i + e)
                    .unwrap_or(b.len());
                out.push(&s[i..end]);
                i = end;
            }
        }
    }
    out
}

/// The place value of a printed number's last digit (`12.35` → 0.01, `1e-05` → 1e-5).
fn last_digit(tok: &str) -> f64 {
    let (mant, exp) = match tok.find(['e', 'E']) {
        Some(k) => (&tok[..k], tok[k + 1..].parse::<i32>().unwrap_or(0)),
        None => (tok, 0),
    };
    let decimals = mant.find('.').map(|k| mant.len() - k - 1).unwrap_or(0) as i32;
    10f64.powi(exp - decimals)
}

fn compare_message(ctx: &str, a: &str, b: &str, d: &mut Diff) {
    let (ta, tb) = (tokens(a), tokens(b));
    if ta.len() != tb.len() {
        d.samples += 1;
        d.outside.push(format!(
            "{ctx}: shapes differ\n    rcssserver: {a}\n    ours:       {b}"
        ));
        return;
    }
    for (x, y) in ta.iter().zip(&tb) {
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(u), Ok(v)) => {
                d.samples += 1;
                let tol = last_digit(x).max(last_digit(y)) * (1.0 + 1e-9);
                if (u - v).abs() > tol {
                    d.outside.push(format!(
                        "{ctx}: {x} against {y}\n    rcssserver: {a}\n    ours:       {b}"
                    ));
                    return;
                }
            }
            _ if x != y => {
                d.samples += 1;
                d.outside.push(format!(
                    "{ctx}: `{x}` against `{y}`\n    rcssserver: {a}\n    ours:       {b}"
                ));
                return;
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenarios_replay_from_their_seed_and_cover_every_kind() {
        let a = Scenario::generate(7, 20);
        let b = Scenario::generate(7, 20);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        let kinds: std::collections::BTreeSet<_> = (0..60)
            .map(|s| Scenario::generate(s, 5).kind.name())
            .collect();
        assert_eq!(kinds.len(), Kind::ALL.len(), "{kinds:?}");
        for s in 0..60 {
            let sc = Scenario::generate(s, 5);
            assert_eq!(sc.commands.len(), 5);
            // a goalie is always of the default type
            assert!(sc.players.iter().all(|p| !p.goalie || p.ptype.is_none()));
        }
    }

    #[test]
    fn values_compare_to_print_precision() {
        let mut d = Diff::default();
        compare_message("x", "(b 1.23 4)", "(b 1.24 4)", &mut d);
        assert!(d.outside.is_empty(), "{:?}", d.outside);
        compare_message("x", "(b 1.23 4)", "(b 1.25 4)", &mut d);
        assert_eq!(d.outside.len(), 1);
        compare_message("x", "(b 1e-05 \"a b\")", "(b 1.1e-05 \"a b\")", &mut d);
        assert_eq!(d.outside.len(), 1, "{:?}", d.outside);
        compare_message("x", "(b 1 \"a b\")", "(b 1 \"a c\")", &mut d);
        assert_eq!(d.outside.len(), 2);
        compare_message("x", "(b 1)", "(b 1 2)", &mut d);
        assert_eq!(d.outside.len(), 3);
        // Numbers count as samples, and so do unequal texts and shapes; a message's
        // values after its first difference are not counted.
        assert_eq!(d.samples, 7);
    }

    #[test]
    fn a_cycles_calls_and_says_reach_the_trainer_in_one_order() {
        // Seed 87: rcssserver sent the offside call before the say, ours after.
        let see = "(see_global 4 ((b) 0 0 0 0))";
        let say = "(hear 4 (p \"Alpha\" 1) \"m333\")";
        let say2 = "(hear 4 (p \"Beta\" 2) \"m1\")";
        let call = "(hear referee 4 offside_l)";
        let call2 = "(hear referee 4 free_kick_r)";
        let mut a = vec![see, call, say2, say, call2];
        let mut b = vec![see, say, call, say2, call2];
        canonical_hears(&mut a);
        canonical_hears(&mut b);
        assert_eq!(a, b);
        // The calls keep their own order, ahead of the says; other messages stay put.
        assert_eq!(a, vec![see, call, call2, say, say2]);
        let mut c = vec![see, call2, say, call];
        canonical_hears(&mut c);
        assert_eq!(
            c,
            vec![see, call2, call, say],
            "two calls in the other order stay so"
        );
    }

    #[test]
    fn message_times_are_read() {
        assert_eq!(
            message_time("(sense_body 12 (view_mode high normal))"),
            Some(12)
        );
        assert_eq!(message_time("(see_global 3 ((b) 0 0 0 0))"), Some(3));
        assert_eq!(message_time("(hear 40 referee play_on)"), Some(40));
        assert_eq!(message_time("(think)"), None);
    }
}
