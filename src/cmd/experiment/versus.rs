//! `experiment versus`: lockerroom's team against any base team (a `start.sh` with
//! helios-base's conventions: `-h HOST -p PORT -t TEAM`), on the real rcssserver or on
//! ours, `--jobs` games at a time.
//!
//! Each game gets a private network namespace of its own: the worker thread that plays
//! it calls `unshare(CLONE_NEWNET)` and brings up its loopback, and every process it
//! starts from then on (the server, our `lockerroom team`, the opponent's `start.sh`
//! and all its players) lives there. So two games can both use rcssserver's fixed ports
//! 6000-6002, nothing outside loopback is reachable, and nothing on the machine is
//! touched (root is needed, as for `.ci/helios.sh`). The network namespace is a
//! per-thread attribute in Linux (`unshare(2)`), so the rest of the harness stays where
//! it was.
//!
//! Our team takes the left side in odd games (it connects first) and the right side in
//! even ones. The measures are the harness's own (from the server's `.rcg` and our
//! players' match logs, never from the opponent), plus what `versus.csv` adds to find
//! out why a game was lost: where the goals against came from, and who was nearer the
//! ball and could kick it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use bridge::rcg::Frame;
use bridge::{PlayMode, Side};

/// The server a versus game is played on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ServerKind {
    /// `lockerroom server`, this executable.
    Embedded,
    /// An rcssserver binary.
    Rcssserver(PathBuf),
}

impl ServerKind {
    /// The point name in the CSV and the report.
    pub fn name(&self) -> &'static str {
        match self {
            ServerKind::Embedded => "embedded",
            ServerKind::Rcssserver(_) => "rcssserver",
        }
    }

    /// The `--server` form, for the replay command.
    /// The command that starts this server in synch mode on 127.0.0.1 with
    /// `settings` (`server::NAME=VALUE`); rcssserver reads and writes its conf files in
    /// `conf` (a private folder), never in the home directory.
    pub(crate) fn command(&self, exe: &Path, conf: &Path, settings: &[String]) -> Command {
        match self {
            ServerKind::Embedded => {
                let mut c = Command::new(exe);
                c.args(["server", "--synch", "--bind", "127.0.0.1"])
                    .args(settings);
                c
            }
            ServerKind::Rcssserver(path) => {
                let mut c = Command::new(path);
                c.env("RCSS_CONF_DIR", conf).args(settings);
                c
            }
        }
    }

    pub fn spec(&self) -> String {
        match self {
            ServerKind::Embedded => "embedded".into(),
            ServerKind::Rcssserver(p) => format!("rcssserver={}", p.display()),
        }
    }
}

/// `embedded` or `rcssserver=PATH`.
pub fn parse_server(s: &str) -> std::result::Result<ServerKind, String> {
    match s.split_once('=') {
        None if s == "embedded" => Ok(ServerKind::Embedded),
        Some(("rcssserver", p)) if !p.is_empty() => {
            let path = PathBuf::from(p);
            if !path.is_file() {
                return Err(format!("rcssserver={p}: no such file"));
            }
            Ok(ServerKind::Rcssserver(path))
        }
        _ => Err(format!(
            "{s:?}: a server is `embedded` or `rcssserver=PATH` (the real server's binary)"
        )),
    }
}

/// The opponent's team name: `--opponent-name`, else from its folder
/// (`.../helios-base/bin/start.sh` gives `HELIOS`).
pub fn opponent_name(start: &Path) -> String {
    let dir = start.parent().map(Path::to_path_buf).unwrap_or_default();
    let dir = if dir.file_name().is_some_and(|n| n == "bin") {
        dir.parent().map(Path::to_path_buf).unwrap_or(dir)
    } else {
        dir
    };
    let raw = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let word: String = raw
        .split(['-', '_', '.'])
        .next()
        .unwrap_or("")
        .chars()
        .filter(char::is_ascii_alphanumeric)
        .take(15)
        .collect::<String>()
        .to_uppercase();
    if word.is_empty() {
        "OPPONENT".into()
    } else {
        word
    }
}

/// Everything one versus game needs.
#[derive(Debug, Clone, PartialEq)]
pub struct VersusGame {
    pub server: ServerKind,
    pub opponent: PathBuf,
    pub opponent_name: String,
    pub team_name: String,
    /// Our team takes the left side (it connects first).
    pub ours_left: bool,
    /// A half, in cycles (a whole number of seconds for rcssserver's `half_time`).
    pub half_time: u32,
    /// Our team's `lockerroom team` flags (comms, agreement); `{game}` stands for the
    /// game's folder.
    pub team_flags: Vec<String>,
    /// Seconds the game may take, from the server's start.
    pub timeout: Duration,
}

/// The processes of one game; dropping it ends them all (each leads its own process
/// group, which the children it starts join: helios-base's players, our players).
pub(crate) struct Procs {
    pub(crate) groups: Vec<(String, Child)>,
}

impl Procs {
    pub(crate) fn add(&mut self, what: &str, c: Child) {
        self.groups.push((what.to_string(), c));
    }

    fn end_all(&mut self) {
        for sig in [libc::SIGTERM, libc::SIGKILL] {
            for (_, c) in &mut self.groups {
                if let Ok(pid) = i32::try_from(c.id()) {
                    // SAFETY: kill(2) on a process group this game started.
                    unsafe {
                        libc::kill(-pid, sig);
                    }
                }
            }
            let deadline = Instant::now() + Duration::from_secs(2);
            while Instant::now() < deadline
                && self
                    .groups
                    .iter_mut()
                    .any(|(_, c)| matches!(c.try_wait(), Ok(None)))
            {
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        for (_, c) in &mut self.groups {
            let _ = c.wait();
        }
        self.groups.clear();
    }
}

impl Drop for Procs {
    fn drop(&mut self) {
        self.end_all();
    }
}

/// Moves the calling thread into a new network namespace with its loopback up.
pub(crate) fn private_network() -> Result<()> {
    // SAFETY: unshare(2) on the calling thread only.
    if unsafe { libc::unshare(libc::CLONE_NEWNET) } != 0 {
        let e = std::io::Error::last_os_error();
        bail!(
            "unshare(CLONE_NEWNET) failed ({e}): a versus game runs in a private network namespace, which needs root (or CAP_SYS_ADMIN)"
        );
    }
    // SAFETY: a datagram socket and two interface-flag ioctls on "lo", in this thread's
    // new namespace (SIOCGIFFLAGS / SIOCSIFFLAGS, netdevice(7)).
    unsafe {
        let fd = libc::socket(libc::AF_INET, libc::SOCK_DGRAM, 0);
        if fd < 0 {
            bail!(
                "a socket to bring up loopback: {}",
                std::io::Error::last_os_error()
            );
        }
        let mut ifr: libc::ifreq = std::mem::zeroed();
        for (d, s) in ifr.ifr_name.iter_mut().zip(b"lo\0") {
            *d = *s as libc::c_char;
        }
        let ok = libc::ioctl(fd, libc::SIOCGIFFLAGS, &raw mut ifr) == 0 && {
            ifr.ifr_ifru.ifru_flags |= libc::IFF_UP as libc::c_short;
            libc::ioctl(fd, libc::SIOCSIFFLAGS, &raw const ifr) == 0
        };
        let err = std::io::Error::last_os_error();
        libc::close(fd);
        if !ok {
            bail!("bringing up loopback in the game's namespace: {err}");
        }
    }
    Ok(())
}

/// Is a UDP port bound in this thread's network namespace?
pub(crate) fn udp_bound(port: u16) -> bool {
    // /proc/net is the process's (its first thread's) namespace; the thread's own is
    // under thread-self.
    let needle = format!(":{port:04X} ");
    std::fs::read_to_string("/proc/thread-self/net/udp").is_ok_and(|t| {
        t.lines().skip(1).any(|l| {
            l.split_whitespace()
                .nth(1)
                .is_some_and(|a| a.ends_with(needle.trim()))
        })
    })
}

fn log_file(dir: &Path, name: &str) -> Result<std::fs::File> {
    let p = dir.join(name);
    std::fs::File::create(&p).with_context(|| format!("creating {}", p.display()))
}

pub(crate) fn spawn(mut cmd: Command, dir: &Path, log: &str, what: &str) -> Result<Child> {
    use std::os::unix::process::CommandExt;
    cmd.stdin(Stdio::null())
        .stdout(log_file(dir, &format!("{log}.out"))?)
        .stderr(log_file(dir, &format!("{log}.err"))?)
        .process_group(0);
    super::super::supervise::die_with_parent(&mut cmd);
    cmd.spawn().with_context(|| format!("starting {what}"))
}

pub(crate) fn wait_until(
    what: &str,
    timeout: Duration,
    mut ok: impl FnMut() -> Result<bool>,
) -> Result<()> {
    let deadline = Instant::now() + timeout;
    while !ok()? {
        if Instant::now() > deadline {
            bail!("{what} within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

/// Plays one game in `gdir` (the game log is `gdir/match.rcg`, our players' match logs
/// are in `gdir/players`); returns when the server has ended by itself.
pub fn play(exe: &Path, gdir: &Path, g: &VersusGame) -> Result<()> {
    private_network()?;
    let players = gdir.join("players");
    std::fs::create_dir_all(&players).with_context(|| format!("creating {}", players.display()))?;
    let conf = gdir.join("conf");
    std::fs::create_dir_all(&conf).with_context(|| format!("creating {}", conf.display()))?;
    // helios.sh's settings: synch mode, the automatic referee, no extra halves.
    let half_s = g.half_time.div_ceil(10);
    let settings: Vec<String> = [
        "server::synch_mode=true".to_string(),
        "server::auto_mode=true".into(),
        "server::connect_wait=200".into(),
        "server::kick_off_wait=20".into(),
        "server::game_over_wait=10".into(),
        format!("server::half_time={half_s}"),
        "server::nr_extra_halfs=0".into(),
        "server::penalty_shoot_outs=false".into(),
        format!("server::game_log_dir={}", gdir.display()),
        format!("server::text_log_dir={}", gdir.display()),
        "server::game_log_fixed=true".into(),
        "server::game_log_fixed_name=match".into(),
        "server::text_log_fixed=true".into(),
        "server::text_log_fixed_name=match".into(),
    ]
    .into();
    let mut procs = Procs { groups: Vec::new() };
    let server = g.server.command(exe, &conf, &settings);
    let started = Instant::now();
    procs.add("server", spawn(server, gdir, "server", "the server")?);
    wait_until(
        "the server's player port 6000 was not bound",
        Duration::from_secs(20),
        || Ok(udp_bound(6000)),
    )?;

    let ours = |procs: &mut Procs| -> Result<()> {
        let mut c = Command::new(exe);
        c.args([
            "team",
            "--team",
            &g.team_name,
            "--host",
            "127.0.0.1",
            "--port",
            "6000",
        ])
        .args(
            g.team_flags
                .iter()
                .map(|f| f.replace("{game}", &gdir.display().to_string())),
        )
        .arg("--match-logs")
        .arg(&players);
        procs.add(
            "lockerroom team",
            spawn(c, gdir, "ours", "lockerroom team")?,
        );
        let out = gdir.join("ours.out");
        wait_until(
            "our eleven players did not connect",
            Duration::from_secs(60),
            || {
                let text = std::fs::read_to_string(&out).unwrap_or_default();
                Ok(text.lines().any(|l| l.contains("players=11 connected")))
            },
        )
    };
    let theirs = |procs: &mut Procs| -> Result<()> {
        let dir = g.opponent.parent().unwrap_or(Path::new("."));
        let mut c = Command::new(&g.opponent);
        c.current_dir(dir)
            .args(["-h", "127.0.0.1", "-p", "6000", "-t", &g.opponent_name]);
        let child = spawn(c, gdir, "opponent", &g.opponent.display().to_string())?;
        procs.add(&g.opponent_name, child);
        // start.sh starts its players in the background (the goalie first, a second
        // before the others) and returns; its process group keeps them.
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let Some((_, child)) = procs.groups.last_mut() else {
                bail!("no opponent process");
            };
            match child.try_wait() {
                Ok(Some(s)) if s.success() => return Ok(()),
                Ok(Some(s)) => bail!(
                    "{} exited with {s}; see {}",
                    g.opponent.display(),
                    gdir.join("opponent.err").display()
                ),
                Ok(None) if Instant::now() > deadline => {
                    bail!("{} did not return within 60 s", g.opponent.display())
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(50)),
                Err(e) => bail!("waiting for {}: {e}", g.opponent.display()),
            }
        }
    };
    if g.ours_left {
        ours(&mut procs)?;
        theirs(&mut procs)?;
    } else {
        theirs(&mut procs)?;
        ours(&mut procs)?;
    }
    // The server ends by itself (auto_mode: game_over_wait after time_over).
    loop {
        let (_, server) = &mut procs.groups[0];
        match server.try_wait() {
            Ok(Some(s)) if s.success() => break,
            Ok(Some(s)) => bail!(
                "the server exited with {s}; see {}",
                gdir.join("server.err").display()
            ),
            Ok(None) if started.elapsed() > g.timeout => bail!(
                "the game did not end within {:?} (the server was still running); its logs are in {}",
                g.timeout,
                gdir.display()
            ),
            Ok(None) => std::thread::sleep(Duration::from_millis(200)),
            Err(e) => bail!("waiting for the server: {e}"),
        }
    }
    // Our players write their match logs as they leave (they see the server gone);
    // `lockerroom team` returns once all eleven have.
    let deadline = Instant::now() + Duration::from_secs(20);
    while let Some((_, team)) = procs
        .groups
        .iter_mut()
        .find(|(w, _)| w == "lockerroom team")
        && matches!(team.try_wait(), Ok(None))
        && Instant::now() < deadline
    {
        std::thread::sleep(Duration::from_millis(100));
    }
    procs.end_all();
    Ok(())
}

/// What `versus.csv` adds, for our team against the opponent in one game.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WhyMeasures {
    /// Goals against, by where the scorer's last kick was taken: inside our penalty
    /// area, or outside it.
    pub conceded_box: u32,
    pub conceded_outside: u32,
    /// play_on cycles with one of ours (theirs) within kicking distance of the ball.
    pub kickable_ours: u32,
    pub kickable_theirs: u32,
    /// % of play_on cycles in which our nearest player is nearer the ball than theirs.
    pub nearer_ours: f64,
    /// Mean speed of our (their) outfield players over play_on, in m/cycle.
    pub speed_ours: f64,
    pub speed_theirs: f64,
}

/// rcssserver's default kickable distance: `kickable_margin` 0.7 + `player_size` 0.3 +
/// `ball_size` 0.085 (heterogeneous types differ a little; the default type's is used).
const KICKABLE: f64 = 1.085;
/// The penalty area: 16.5 m deep, 40.32 m wide (rcssserver's `PENALTY_AREA_LENGTH`,
/// `PENALTY_AREA_WIDTH`).
const PENALTY_DEPTH: f64 = 16.5;
const PENALTY_HALF_WIDTH: f64 = 20.16;

pub fn why(frames: &[Frame], ours: Side) -> WhyMeasures {
    let mut m = WhyMeasures::default();
    let mut near = 0u32;
    let mut on = 0u32;
    let mut speeds = [(0.0f64, 0u32); 2];
    // The last kick of their team: where it was taken.
    let mut last_kick_theirs: Option<(f64, f64)> = None;
    let sign = if ours == Side::Left { 1.0 } else { -1.0 };
    for w in frames.windows(2) {
        let (prev, cur) = (&w[0], &w[1]);
        for (side, _, kicked, at) in super::measure::touchers(prev, cur) {
            if side != ours && kicked {
                last_kick_theirs = Some(at);
            }
        }
        let scored_against = |f: &Frame| {
            if ours == Side::Left {
                f.team.score_r
            } else {
                f.team.score_l
            }
        };
        if scored_against(cur) > scored_against(prev) {
            // Our goal line is at x = -52.5 · sign (our own half is x·sign < 0).
            match last_kick_theirs {
                Some((x, y))
                    if x * sign < -52.5 + PENALTY_DEPTH && y.abs() < PENALTY_HALF_WIDTH =>
                {
                    m.conceded_box += 1
                }
                _ => m.conceded_outside += 1,
            }
        }
        if cur.play_mode != PlayMode::PlayOn || prev.show.time == cur.show.time {
            continue;
        }
        on += 1;
        let b = &cur.show.ball;
        let mut best = [f64::INFINITY; 2];
        for p in cur.show.players.iter().filter(|p| p.state != 0) {
            let k = usize::from(p.side != ours);
            let d = ((p.x - b.x).powi(2) + (p.y - b.y).powi(2)).sqrt();
            best[k] = best[k].min(d);
            // Outfield players only: a goalie stands still by design.
            if p.state & 0x8 == 0 {
                speeds[k].0 += (p.vx * p.vx + p.vy * p.vy).sqrt();
                speeds[k].1 += 1;
            }
        }
        if best[0] <= KICKABLE {
            m.kickable_ours += 1;
        }
        if best[1] <= KICKABLE {
            m.kickable_theirs += 1;
        }
        if best[0] < best[1] {
            near += 1;
        }
    }
    m.nearer_ours = 100.0 * f64::from(near) / f64::from(on.max(1));
    m.speed_ours = speeds[0].0 / f64::from(speeds[0].1.max(1));
    m.speed_theirs = speeds[1].0 / f64::from(speeds[1].1.max(1));
    m
}

pub const WHY_HEADER: &str = "id,server,ours_side,conceded_box,conceded_outside,kickable_ours,kickable_theirs,nearer_ours,speed_ours,speed_theirs";

/// Appends one game's row to `dir/versus.csv` (the header first, for a new file).
pub fn append_why(dir: &Path, id: usize, server: &str, ours: Side, m: &WhyMeasures) -> Result<()> {
    let p = dir.join("versus.csv");
    let new = !p.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&p)
        .with_context(|| format!("opening {}", p.display()))?;
    let mut text = String::new();
    if new {
        text.push_str(WHY_HEADER);
        text.push('\n');
    }
    text.push_str(&format!(
        "{id},{server},{},{},{},{},{},{:.2},{:.4},{:.4}\n",
        ours.as_str(),
        m.conceded_box,
        m.conceded_outside,
        m.kickable_ours,
        m.kickable_theirs,
        m.nearer_ours,
        m.speed_ours,
        m.speed_theirs
    ));
    f.write_all(text.as_bytes())
        .with_context(|| format!("writing {}", p.display()))
}

/// `versus.csv`'s rows by game id (the last row of an id wins: a game played again).
pub fn read_why(dir: &Path) -> Result<std::collections::BTreeMap<usize, Vec<String>>> {
    let p = dir.join("versus.csv");
    let mut out = std::collections::BTreeMap::new();
    let Ok(text) = std::fs::read_to_string(&p) else {
        return Ok(out);
    };
    let mut lines = text.lines();
    if lines.next() != Some(WHY_HEADER) {
        bail!("{}: line 1: not this version's header", p.display());
    }
    let n = WHY_HEADER.split(',').count();
    for (k, l) in lines.enumerate() {
        let cells: Vec<String> = l.split(',').map(str::to_owned).collect();
        if cells.len() != n {
            tracing::warn!(line = k + 2, "{}: an incomplete row, skipped", p.display());
            continue;
        }
        let id = cells[0].parse::<usize>().map_err(|_| {
            anyhow!(
                "{}:{}: id {:?} is not a number",
                p.display(),
                k + 2,
                cells[0]
            )
        })?;
        out.insert(id, cells);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn server_kinds_parse_and_name_what_is_wrong() {
        assert_eq!(parse_server("embedded"), Ok(ServerKind::Embedded));
        let exe = std::env::current_exe().unwrap();
        assert_eq!(
            parse_server(&format!("rcssserver={}", exe.display())),
            Ok(ServerKind::Rcssserver(exe.clone()))
        );
        let e = parse_server("rcssserver=/no/such/rcssserver").unwrap_err();
        assert!(e.contains("no such file"), "{e}");
        let e = parse_server("helios").unwrap_err();
        assert!(
            e.contains("embedded") && e.contains("rcssserver=PATH"),
            "{e}"
        );
        assert!(parse_server("rcssserver=").is_err());
    }

    #[test]
    fn the_opponent_is_named_after_its_folder() {
        assert_eq!(
            opponent_name(Path::new("../shared/reference/helios-base/bin/start.sh")),
            "HELIOS"
        );
        assert_eq!(
            opponent_name(Path::new("/teams/cyrus2d/start.sh")),
            "CYRUS2D"
        );
        assert_eq!(opponent_name(Path::new("start.sh")), "OPPONENT");
    }
}
