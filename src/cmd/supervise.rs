//! Starting and supervising player processes (shared by `team` and `match`).
//!
//! Players start in order, the goalie first, each after the previous one reported
//! `CONNECTED` (rcssserver numbers players in connection order), as a base team's
//! `start.sh` does with sleeps. A player that dies before the match is over is
//! restarted with `--reconnect` and takes its number back. Every child is killed when
//! the supervisor stops (kill on drop), so none outlives the match.

use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};

/// How to start one team's players.
#[derive(Debug, Clone)]
pub struct TeamSpec {
    pub team: String,
    pub host: String,
    pub port: u16,
    pub agreement: Option<PathBuf>,
    pub rigid: bool,
    /// A team that stands still.
    pub idle: bool,
    /// Extra arguments for every player (bus flags, comms, seed).
    pub extra: Vec<String>,
    /// Environment for every player (the team key).
    pub env: Vec<(String, String)>,
    pub players: u8,
    /// Each player records its transcript to `DIR/TEAM-UNUM.txt`.
    pub record_dir: Option<PathBuf>,
}

/// One running player.
pub struct PlayerProc {
    pub unum: u8,
    pub child: Child,
    pub restarts: u32,
}

fn player_command(spec: &TeamSpec, unum: u8, reconnect: bool) -> Result<Command> {
    let exe = std::env::current_exe().context("finding the lockerroom executable")?;
    let mut c = Command::new(exe);
    c.arg("player")
        .args([
            "--team",
            &spec.team,
            "--host",
            &spec.host,
            "--port",
            &spec.port.to_string(),
        ])
        .args(["--unum", &unum.to_string()]);
    if unum == 1 {
        c.arg("--goalie");
    }
    if let Some(a) = &spec.agreement {
        c.arg("--agreement").arg(a);
    }
    if spec.rigid {
        c.arg("--rigid");
    }
    if spec.idle {
        c.arg("--idle");
    }
    if reconnect {
        c.arg("--reconnect");
    }
    if let Some(dir) = &spec.record_dir {
        let suffix = if reconnect { "-reconnected" } else { "" };
        c.arg("--record")
            .arg(dir.join(format!("{}-{unum}{suffix}.txt", spec.team)));
    }
    c.args(&spec.extra);
    for (k, v) in &spec.env {
        c.env(k, v);
    }
    c.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .kill_on_drop(true);
    Ok(c)
}

/// Start one player and wait until it says it connected.
pub async fn start_player(spec: &TeamSpec, unum: u8, reconnect: bool) -> Result<PlayerProc> {
    let mut child = player_command(spec, unum, reconnect)?
        .spawn()
        .with_context(|| format!("starting player {} {unum}", spec.team))?;
    let stdout = child
        .stdout
        .take()
        .ok_or_else(|| anyhow!("no stdout from player {unum}"))?;
    let mut lines = BufReader::new(stdout).lines();
    let wait = tokio::time::timeout(Duration::from_secs(20), async {
        while let Some(line) = lines.next_line().await? {
            if line.starts_with("CONNECTED ") {
                return Ok::<_, std::io::Error>(true);
            }
        }
        Ok(false)
    })
    .await;
    match wait {
        Ok(Ok(true)) => {}
        Ok(Ok(false)) => {
            return Err(anyhow!(
                "player {} {unum} exited before connecting",
                spec.team
            ));
        }
        Ok(Err(e)) => return Err(anyhow!("player {} {unum}: {e}", spec.team)),
        Err(_) => {
            return Err(anyhow!(
                "player {} {unum} did not connect within 20 s",
                spec.team
            ));
        }
    }
    // Keep draining its stdout so it never blocks on a full pipe.
    tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
    Ok(PlayerProc {
        unum,
        child,
        restarts: 0,
    })
}

/// Start a whole team in order.
pub async fn start_team(spec: &TeamSpec) -> Result<Vec<PlayerProc>> {
    let mut v = Vec::with_capacity(usize::from(spec.players));
    for unum in 1..=spec.players {
        v.push(start_player(spec, unum, false).await?);
    }
    Ok(v)
}

/// Check the children once: restart those that died (unless the match is over).
/// Returns how many are still running.
pub async fn supervise_once(spec: &TeamSpec, players: &mut [PlayerProc], over: bool) -> usize {
    let mut running = 0;
    for p in players.iter_mut() {
        match p.child.try_wait() {
            Ok(None) => running += 1,
            Ok(Some(status)) if !over && !status.success() && p.restarts < 5 => {
                tracing::warn!(team = %spec.team, unum = p.unum, %status, "player died; restarting it with reconnect");
                match start_player(spec, p.unum, true).await {
                    Ok(mut np) => {
                        np.restarts = p.restarts + 1;
                        *p = np;
                        running += 1;
                    }
                    Err(e) => {
                        tracing::error!(team = %spec.team, unum = p.unum, "restart failed: {e}")
                    }
                }
            }
            Ok(Some(_)) => {}
            Err(e) => tracing::warn!(unum = p.unum, "waiting on a player: {e}"),
        }
    }
    running
}

/// Stop every child (politely first: they leave by themselves at time_over).
pub async fn stop_all(players: &mut [PlayerProc], grace: Duration) {
    let deadline = tokio::time::Instant::now() + grace;
    for p in players.iter_mut() {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        if tokio::time::timeout(left, p.child.wait()).await.is_err() {
            let _ = p.child.kill().await;
        }
    }
}

/// A fresh random team key (hex, 32 bytes from the OS), for a match's bus.
pub fn random_key() -> Result<String> {
    let mut bytes = [0u8; 32];
    getrandom::fill(&mut bytes).map_err(|e| anyhow!("no randomness for the team key: {e}"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}
