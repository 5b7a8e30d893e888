//! `lockerroom bench server`: the server's CPU per cycle, ours and the real rcssserver's
//! side by side in one run.
//!
//! Each run starts one server in synch mode with logging off in a private network
//! namespace of its own (so both can use port 6000 and nothing else is reachable),
//! connects 22 clients that do nothing but answer every `(think)` with `(done)`, and
//! lets the match run to its end (`half_time` of `cycles / 20` seconds: two halves). The
//! server's CPU is `utime + stime` of `/proc/PID/stat` (all its threads), read until the
//! process exits; per cycle it is that over the last cycle the clients heard. The clients
//! are threads of this process, outside the server's CPU figure.

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use super::experiment::versus::{self, Procs, ServerKind};

/// One run's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub server: String,
    /// The last cycle a client heard of (`(sense_body T ...)`).
    pub cycles: u32,
    /// The server process's CPU (user + system, all threads), seconds.
    pub cpu_s: f64,
    /// From the server's start to its exit, seconds.
    pub wall_s: f64,
}

impl Run {
    pub fn cpu_us_per_cycle(&self) -> f64 {
        if self.cycles == 0 {
            return f64::NAN;
        }
        self.cpu_s * 1e6 / f64::from(self.cycles)
    }
}

/// The CPU seconds of process `pid` (fields 14 and 15 of `/proc/PID/stat`, in clock
/// ticks; proc(5)). The command name (field 2) is in parentheses and may hold spaces,
/// so the fields are counted after its closing parenthesis.
pub fn proc_cpu_seconds(stat: &str, ticks_per_s: f64) -> Option<f64> {
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // After the name: state is field 3, so utime (14) and stime (15) are at 11 and 12.
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / ticks_per_s)
}

fn clock_ticks() -> f64 {
    // SAFETY: sysconf has no preconditions.
    let t = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if t > 0 { t as f64 } else { 100.0 }
}

/// A client that only answers `(think)` with `(done)`; records the latest cycle.
fn client(
    team: &str,
    stop: Arc<AtomicBool>,
    last_cycle: Arc<AtomicU32>,
) -> Result<std::thread::JoinHandle<()>> {
    let sock = UdpSocket::bind("127.0.0.1:0").context("a client socket")?;
    sock.set_read_timeout(Some(Duration::from_millis(200)))?;
    let server: SocketAddr = "127.0.0.1:6000".parse().expect("literal address");
    sock.send_to(format!("(init {team} (version 19))\0").as_bytes(), server)
        .context("sending (init)")?;
    let mut buf = vec![0u8; 8192];
    // The reply comes from the player's own port on the server.
    let deadline = Instant::now() + Duration::from_secs(10);
    let peer = loop {
        match sock.recv_from(&mut buf) {
            Ok((n, from)) if buf[..n].starts_with(b"(init ") => break from,
            Ok((n, _)) if buf[..n].starts_with(b"(error") => {
                bail!(
                    "the server refused a client: {}",
                    String::from_utf8_lossy(&buf[..n])
                )
            }
            _ if Instant::now() > deadline => bail!("no (init) reply within 10 s"),
            _ => {}
        }
    };
    Ok(std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            let Ok(n) = sock.recv(&mut buf) else { continue };
            let msg = &buf[..n];
            if msg.starts_with(b"(think)") {
                let _ = sock.send_to(b"(done)\0", peer);
            } else if let Some(rest) = msg.strip_prefix(b"(sense_body ") {
                let t: u32 = rest
                    .iter()
                    .take_while(|c| c.is_ascii_digit())
                    .fold(0u32, |a, &c| {
                        a.saturating_mul(10).saturating_add(u32::from(c - b'0'))
                    });
                last_cycle.fetch_max(t, Ordering::Relaxed);
            }
        }
    }))
}

/// One run on `server`, in the calling thread's own network namespace.
fn run_one(exe: &Path, server: &ServerKind, cycles: u32, dir: &Path) -> Result<Run> {
    versus::private_network()?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let conf = dir.join("conf");
    std::fs::create_dir_all(&conf).with_context(|| format!("creating {}", conf.display()))?;
    let half_s = cycles.div_ceil(20).max(1);
    let settings: Vec<String> = vec![
        "server::synch_mode=true".into(),
        "server::auto_mode=true".into(),
        "server::connect_wait=300".into(),
        "server::kick_off_wait=20".into(),
        "server::game_over_wait=1".into(),
        format!("server::half_time={half_s}"),
        "server::nr_extra_halfs=0".into(),
        "server::penalty_shoot_outs=false".into(),
        "server::game_logging=false".into(),
        "server::text_logging=false".into(),
        "server::keepaway_logging=false".into(),
        "server::profile=false".into(),
    ];
    let cmd = server.command(exe, &conf, &settings);
    let mut procs = Procs { groups: Vec::new() };
    let started = Instant::now();
    procs.add("server", versus::spawn(cmd, dir, "server", "the server")?);
    let pid = procs.groups[0].1.id();
    versus::wait_until(
        "the server's player port 6000 was not bound",
        Duration::from_secs(20),
        || Ok(versus::udp_bound(6000)),
    )?;
    let stop = Arc::new(AtomicBool::new(false));
    let last = Arc::new(AtomicU32::new(0));
    let mut clients = Vec::new();
    for i in 0..22 {
        let team = if i < 11 { "BenchA" } else { "BenchB" };
        clients.push(client(team, stop.clone(), last.clone())?);
    }
    let ticks = clock_ticks();
    let stat = format!("/proc/{pid}/stat");
    let mut cpu = 0.0;
    let limit = Duration::from_secs(60 + u64::from(cycles) / 20);
    loop {
        if let Some(c) = std::fs::read_to_string(&stat)
            .ok()
            .and_then(|s| proc_cpu_seconds(&s, ticks))
        {
            cpu = c;
        }
        if let Ok(Some(_)) = procs.groups[0].1.try_wait() {
            break;
        }
        // Reading /proc while it is a zombie still works; once reaped it is gone.
        if started.elapsed() > limit {
            stop.store(true, Ordering::Relaxed);
            bail!(
                "{} did not end within {limit:?} (last cycle {})",
                server.name(),
                last.load(Ordering::Relaxed)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let wall_s = started.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    for c in clients {
        let _ = c.join();
    }
    Ok(Run {
        server: server.name().to_string(),
        cycles: last.load(Ordering::Relaxed),
        cpu_s: cpu,
        wall_s,
    })
}

/// Runs every server `runs` times, alternating, each run in a thread of its own (the
/// namespace is per thread). Prints one line a run and one a server with the medians.
pub fn server_speed(
    exe: &Path,
    servers: &[ServerKind],
    cycles: u32,
    runs: u32,
    out: &Path,
) -> Result<Vec<Run>> {
    let mut all = Vec::new();
    for r in 0..runs.max(1) {
        for s in servers {
            let dir = out.join(format!("{}-{}", s.name(), r + 1));
            let (exe, s2, d) = (exe.to_path_buf(), s.clone(), dir.clone());
            let run = std::thread::spawn(move || run_one(&exe, &s2, cycles, &d))
                .join()
                .map_err(|_| anyhow::anyhow!("the run's thread panicked"))?
                .with_context(|| {
                    format!("{} run {} (logs in {})", s.name(), r + 1, dir.display())
                })?;
            if run.cycles + 10 < cycles {
                bail!(
                    "{} run {}: the clients heard only to cycle {} of {cycles} (logs in {})",
                    s.name(),
                    r + 1,
                    run.cycles,
                    dir.display()
                );
            }
            println!(
                "run {} server={} cycles={} cpu_s={:.3} cpu_us_per_cycle={:.1} wall_s={:.2}",
                r + 1,
                run.server,
                run.cycles,
                run.cpu_s,
                run.cpu_us_per_cycle(),
                run.wall_s
            );
            all.push(run);
        }
    }
    let mut medians = Vec::new();
    for s in servers {
        let mut v: Vec<f64> = all
            .iter()
            .filter(|r| r.server == s.name())
            .map(Run::cpu_us_per_cycle)
            .collect();
        v.sort_by(f64::total_cmp);
        let m = v[v.len() / 2];
        medians.push((s.name(), m));
        println!(
            "SERVER-SPEED server={} runs={} cycles={cycles} cpu_us_per_cycle_median={m:.1}",
            s.name(),
            v.len()
        );
    }
    if let (Some((_, ours)), Some((_, real))) = (
        medians.iter().find(|(n, _)| *n == "embedded"),
        medians.iter().find(|(n, _)| *n == "rcssserver"),
    ) {
        println!("SERVER-SPEED ratio embedded/rcssserver={:.2}", ours / real);
    }
    Ok(all)
}

/// The `bench server` arguments turned into a run.
pub fn run(
    rcssserver: Option<PathBuf>,
    cycles: u32,
    runs: u32,
    out: Option<PathBuf>,
) -> Result<()> {
    let exe = std::env::current_exe().context("finding the lockerroom binary")?;
    let mut servers = Vec::new();
    if let Some(p) = rcssserver {
        if !p.is_file() {
            bail!("--rcssserver {}: no such file", p.display());
        }
        servers.push(ServerKind::Rcssserver(p));
    }
    servers.push(ServerKind::Embedded);
    if !(100..=60_000).contains(&cycles) {
        bail!("--cycles {cycles}: between 100 and 60000");
    }
    let out = match out {
        Some(o) => o,
        None => {
            std::env::temp_dir().join(format!("lockerroom-server-speed-{}", std::process::id()))
        }
    };
    server_speed(&exe, &servers, cycles, runs, &out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proc_stat_cpu_fields() {
        // A command name with spaces and parentheses, as proc(5) allows.
        let stat = "4242 (rcss (server) x) S 1 4242 4242 0 -1 4194560 1000 0 0 0 250 50 0 0 20 0 3";
        assert_eq!(proc_cpu_seconds(stat, 100.0), Some(3.0));
        assert_eq!(proc_cpu_seconds("4242 (x) S 1", 100.0), None);
        assert_eq!(proc_cpu_seconds("garbage", 100.0), None);
    }
}
