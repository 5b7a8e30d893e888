//! `experiment soak`: many games, one measure.
//!
//! - `experiment soak --games N [--half-time C] [--seed S] [--out FILE.csv]`: N short
//!   matches back to back, each a whole `lockerroom match` (embedded server, two routers,
//!   22 players, two coaches). While each plays, the peak resident memory (`VmHWM`) of
//!   every child process is sampled from `/proc`; after it, this process's own
//!   resident memory (the server and the routers live here) and the bytes its heap
//!   holds in use (glibc's `mallinfo2`: a leak grows this, fragmentation only the
//!   resident size). One CSV row per game as it
//!   ends; at the end a line per process kind comparing the first and the last 50 games
//!   (a quarter of fewer; flat means the last median within 5% of the first), and every crash
//!   (a restart) or stall (a cycle over 1 s) is listed.

use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};

use super::super::matchup;

#[derive(Debug, clap::Args)]
pub struct SoakArgs {
    /// How many games.
    #[arg(long, default_value_t = 200)]
    pub games: u32,
    /// Length of a half, in cycles (a whole number of seconds).
    #[arg(long, default_value_t = 200)]
    pub half_time: u32,
    /// Seed of the first game (game k uses seed + k - 1).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The CSV of per-game rows (and where the logs go: beside it).
    #[arg(long, default_value = "soak.csv")]
    pub out: PathBuf,
}

/// Peak and current resident memory of a process, kB (`/proc/PID/status`).
fn mem_kb(pid: &str) -> Option<(u64, u64)> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let field = |k: &str| {
        s.lines()
            .find(|l| l.starts_with(k))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
    };
    Some((field("VmHWM:")?, field("VmRSS:")?))
}

/// The kind of one of our children, from its command line (`lockerroom player ...`).
fn child_kind(pid: &str, me: u32) -> Option<&'static str> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The parent pid is the 4th field, after the parenthesised name.
    let after = stat.rsplit_once(')')?.1;
    let ppid: u32 = after.split_whitespace().nth(1)?.parse().ok()?;
    if ppid != me {
        return None;
    }
    let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
    let arg1 = cmd.split(|b| *b == 0).nth(1)?;
    match arg1 {
        b"player" => Some("player"),
        b"coach" => Some("coach"),
        _ => None,
    }
}

/// The largest peak RSS of each child kind seen so far.
#[derive(Debug, Default, Clone, Copy)]
struct Peaks {
    player: u64,
    coach: u64,
}

fn sample(peaks: &mut Peaks, me: u32) {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return;
    };
    for e in dir.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str() else { continue };
        if !pid.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        if let Some(kind) = child_kind(pid, me)
            && let Some((hwm, _)) = mem_kb(pid)
        {
            let slot = if kind == "player" {
                &mut peaks.player
            } else {
                &mut peaks.coach
            };
            *slot = (*slot).max(hwm);
        }
    }
}

/// The bytes the heap holds in use (allocated and not freed), kB: glibc's
/// `mallinfo2` (arenas and mmapped blocks); `None` elsewhere.
fn heap_in_use_kb() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallinfo2 only reads the allocator's statistics.
        let m = unsafe { libc::mallinfo2() };
        Some(((m.uordblks + m.hblkhd) / 1024) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        None
    }
}

fn median(mut v: Vec<u64>) -> u64 {
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or(0)
}

/// One game's row: the children's peaks, this process's RSS and its heap in use.
type Row = (Peaks, u64, u64);
/// Picks one measure out of a row.
type Measure = fn(&Row) -> u64;

/// The match command's arguments for one soak game.
#[derive(Debug, Parser)]
struct MatchLine {
    #[command(flatten)]
    m: matchup::Args,
}

pub fn soak(a: SoakArgs) -> Result<()> {
    if a.games == 0 {
        bail!("--games must be at least 1");
    }
    let logs = a
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(|p| p.join("soak-logs"))
        .unwrap_or_else(|| PathBuf::from("soak-logs"));
    let line = MatchLine::try_parse_from([
        "match".to_string(),
        "--half-time".into(),
        a.half_time.to_string(),
        "--quiet".into(),
        "--logs".into(),
        logs.display().to_string(),
        // Logs are written and thrown away: the soak measures the processes, and
        // 200 games of logs would fill a disk for nothing.
        "server::game_logging=false".into(),
        "server::text_logging=false".into(),
    ])
    .map_err(|e| anyhow!("soak's match arguments: {e}"))?;
    let margs = line.m;
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    let mut csv =
        std::fs::File::create(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    writeln!(
        csv,
        "game,seed,score,cycles,wall_s,player_peak_kb,coach_peak_kb,match_rss_kb,match_heap_kb,restarts,max_cycle_gap_ms,missed_dones"
    )?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let me = std::process::id();
    let bar = ProgressBar::new(u64::from(a.games));
    bar.set_style(
        ProgressStyle::with_template(
            "[{elapsed_precise}] {bar:30} {pos}/{len} games, ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut rows: Vec<Row> = Vec::new();
    let mut problems = Vec::new();
    for g in 0..a.games {
        let seed = a.seed + u64::from(g);
        let started = Instant::now();
        let (r, restarts, peaks) = rt.block_on(async {
            let (stop_tx, mut stop_rx) = tokio::sync::oneshot::channel::<()>();
            let sampler = tokio::spawn(async move {
                let mut peaks = Peaks::default();
                loop {
                    sample(&mut peaks, me);
                    tokio::select! {
                        _ = tokio::time::sleep(Duration::from_millis(250)) => {}
                        _ = &mut stop_rx => return peaks,
                    }
                }
            });
            let played = matchup::play_game(&margs, seed).await;
            let _ = stop_tx.send(());
            let peaks = sampler.await.unwrap_or_default();
            played.map(|p| (p.result, p.restarts, peaks))
        })?;
        let own = mem_kb("self").map(|m| m.1).unwrap_or(0);
        let heap = heap_in_use_kb().unwrap_or(0);
        let gap = r.max_cycle_gap.as_millis();
        writeln!(
            csv,
            "{},{seed},{}-{},{},{:.2},{},{},{own},{heap},{restarts},{gap},{}",
            g + 1,
            r.score.0,
            r.score.1,
            r.cycles,
            started.elapsed().as_secs_f64(),
            peaks.player,
            peaks.coach,
            r.stats.missed_dones
        )?;
        csv.flush()?;
        if restarts > 0 {
            problems.push(format!(
                "game {} (seed {seed}): {restarts} process restarts (a crash)",
                g + 1
            ));
        }
        if gap > 1000 || r.stats.missed_dones > 0 {
            problems.push(format!(
                "game {} (seed {seed}): a stall, longest cycle {gap} ms, {} missed dones",
                g + 1,
                r.stats.missed_dones
            ));
        }
        if r.cycles < 2 * a.half_time {
            problems.push(format!(
                "game {} (seed {seed}): ended at cycle {}",
                g + 1,
                r.cycles
            ));
        }
        rows.push((peaks, own, heap));
        bar.inc(1);
        bar.set_message(format!("player peak {} kB, match {own} kB", peaks.player));
    }
    bar.finish_and_clear();
    // The measure: the first and the last 50 games (a quarter of fewer games).
    let window = (rows.len() / 4).clamp(1, 50);
    // The target is the resident size; the heap in use is printed beside it to tell a
    // leak (it grows) from fragmentation (only the resident size grows): (kind, measure,
    // judged).
    let kinds: [(&str, Measure, bool); 4] = [
        ("player", |r| r.0.player, true),
        ("coach", |r| r.0.coach, true),
        ("match", |r| r.1, true),
        ("match_heap", |r| r.2, false),
    ];
    let mut flat = true;
    for (kind, f, judged) in kinds {
        let first = median(rows.iter().take(window).map(f).collect());
        let last = median(rows.iter().rev().take(window).map(f).collect());
        let ratio = if first == 0 {
            0.0
        } else {
            last as f64 / first as f64
        };
        if judged {
            flat &= (0.95..=1.05).contains(&ratio);
        }
        println!(
            "SOAK kind={kind} games={} window={window} first_median_kb={first} last_median_kb={last} ratio={ratio:.3}",
            rows.len()
        );
    }
    for p in &problems {
        println!("SOAK problem: {p}");
    }
    println!(
        "SOAK games={} crashes_or_stalls={} rss_flat={flat} csv={}",
        rows.len(),
        problems.len(),
        a.out.display()
    );
    Ok(())
}
