//! What the match command needs from the coach: start a team's coach as its own process,
//! push the second-half agreement to it, keep it running, and read the `ADOPTED` lines.
//!
//! The coach is a child process (`lockerroom coach ...`, this same executable), like the
//! players, so that killing it leaves the match running: the players keep their
//! agreement and their switch rule, and [`MatchCoach::supervise`] starts a new coach,
//! which resumes from its state file (`<logs>/coach-<team>.json`).
//!
//! The adoption tally is kept here, in the match process, from the same verified
//! telemetry the coach reads ([`crate::telemetry`]): it spans the whole match even when
//! a coach was restarted in between, which a coach's own tally cannot.

use std::path::PathBuf;
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bus::{BusConfig, TeamKey, TeamName};
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};

use crate::control::{self, ControlCommand, ControlOutcome, PushTiming};
use crate::error::CoachError;
use crate::tally::AdoptionTally;
use crate::telemetry::TelemetryFeed;

/// How to start one team's coach in a match.
#[derive(Debug, Clone)]
pub struct MatchCoachSpec {
    /// The team name.
    pub team: String,
    /// The server's host.
    pub host: String,
    /// The embedded server's online-coach port (`server.ports().2`).
    pub olcoach_port: u16,
    /// Its trainer port (`server.ports().1`), for the fallback of a restarted coach.
    pub trainer_port: Option<u16>,
    /// The first-half agreement (a file or a shipped name); the default one if `None`.
    pub agreement: Option<PathBuf>,
    /// The agreement pushed during the first half, adopted at half time.
    pub second_half: Option<PathBuf>,
    /// The bus router's endpoint (`tcp/127.0.0.1:PORT`); `None` without a bus.
    pub bus_endpoint: Option<String>,
    /// The team key (the same as the players').
    pub team_key: String,
    /// `bus` or `server` (the match's `--comms`).
    pub comms: String,
    /// The in-play shaping flags, as for the players (`--shaping lossy ...`).
    pub shaping_args: Vec<String>,
    /// The coach's state file (a restarted coach resumes from it).
    pub state_file: Option<PathBuf>,
    /// Verbosity passed to the child (`-v` count).
    pub verbose: u8,
    /// The `lockerroom` executable; `None` means this process's own (the match command
    /// re-invokes itself, as for the players).
    pub exe: Option<PathBuf>,
    /// `--player-types` for the coach: `by-role` or `default`.
    pub player_types: String,
}

impl MatchCoachSpec {
    /// The child's command line (after the executable).
    pub fn args(&self) -> Vec<String> {
        let mut v: Vec<String> = vec!["coach".into(), "--team".into(), self.team.clone()];
        v.extend([
            "--host".into(),
            self.host.clone(),
            "--port".into(),
            self.olcoach_port.to_string(),
        ]);
        if let Some(t) = self.trainer_port {
            v.extend(["--trainer-port".into(), t.to_string()]);
        }
        if let Some(a) = &self.agreement {
            v.extend(["--agreement".into(), a.display().to_string()]);
        }
        v.extend(["--comms".into(), self.comms.clone()]);
        match &self.bus_endpoint {
            Some(ep) => v.extend([
                "--bus-mode".into(),
                "client".into(),
                "--bus-connect".into(),
                ep.clone(),
            ]),
            None => v.push("--no-bus".into()),
        }
        v.extend(self.shaping_args.iter().cloned());
        if let Some(s) = &self.state_file {
            v.extend(["--state".into(), s.display().to_string()]);
        }
        v.extend(["--player-types".into(), self.player_types.clone()]);
        for _ in 0..self.verbose {
            v.push("-v".into());
        }
        v
    }
}

/// One team's coach during a match.
pub struct MatchCoach {
    spec: MatchCoachSpec,
    /// The running coach; `None` while a restart is under way.
    child: Option<Child>,
    /// A restart under way (a task of its own: supervision never waits on it).
    restart: Option<tokio::task::JoinHandle<Result<Child, CoachError>>>,
    restarts: u32,
    /// How many times a coach of this team reported its server connection.
    connections: Arc<std::sync::atomic::AtomicU32>,
    tally: Arc<Mutex<AdoptionTally>>,
    session: Option<bus::zenoh::Session>,
    watcher: Option<tokio::task::JoinHandle<()>>,
    connected: Arc<tokio::sync::Notify>,
}

async fn spawn(
    spec: &MatchCoachSpec,
    connected: Arc<tokio::sync::Notify>,
    connections: Arc<std::sync::atomic::AtomicU32>,
) -> Result<Child, CoachError> {
    let exe = match &spec.exe {
        Some(e) => e.clone(),
        None => std::env::current_exe()
            .map_err(|e| CoachError::Process(format!("finding the executable: {e}")))?,
    };
    let mut cmd = Command::new(exe);
    cmd.args(spec.args())
        .env(bus::auth::DEFAULT_KEY_ENV, &spec.team_key)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .kill_on_drop(true);
    // Kill on drop covers a match that ends; a match that is itself killed (SIGKILL, a
    // stopped experiment) takes its coach with it, as it takes its players.
    // SAFETY: prctl(2) only, async-signal-safe, in the child between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            Ok(())
        });
    }
    let mut child = cmd
        .spawn()
        .map_err(|e| CoachError::Process(format!("starting the coach of {}: {e}", spec.team)))?;
    let stdout = child
        .stdout
        .take()
        .ok_or_else(|| CoachError::Process("no stdout from the coach".into()))?;
    let mut lines = BufReader::new(stdout).lines();
    let ready = tokio::time::timeout(Duration::from_secs(20), async {
        while let Ok(Some(line)) = lines.next_line().await {
            if line.starts_with("COACH READY ") {
                return true;
            }
        }
        false
    })
    .await;
    if ready != Ok(true) {
        let _ = child.kill().await;
        return Err(CoachError::Process(format!(
            "the coach of {} did not get ready",
            spec.team
        )));
    }
    // Keep reading its stdout: note the connection, never block the child on a full pipe.
    tokio::spawn(async move {
        while let Ok(Some(line)) = lines.next_line().await {
            if line.starts_with("COACH TYPES ") {
                // What the coach put on the field, for the team's log.
                eprintln!("{line}");
            }
            if line.starts_with("COACH CONNECTED ") {
                connections.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                connected.notify_waiters();
                connected.notify_one();
            }
        }
    });
    Ok(child)
}

impl MatchCoach {
    /// Starts the coach and waits until it is on the bus; then starts the adoption tally
    /// and, if there is a second-half agreement, pushes it (to be published at half time).
    /// A second-half agreement needs the bus.
    pub async fn start(spec: MatchCoachSpec) -> Result<MatchCoach, CoachError> {
        if spec.second_half.is_some() && spec.bus_endpoint.is_none() {
            return Err(CoachError::Process(format!(
                "a second-half agreement for {} needs the bus (--comms bus)",
                spec.team
            )));
        }
        let team = TeamName::new(spec.team.as_str())?;
        let key = TeamKey::from_bytes(spec.team_key.as_bytes())?;
        let connected = Arc::new(tokio::sync::Notify::new());
        let connections = Arc::new(std::sync::atomic::AtomicU32::new(0));
        let child = spawn(&spec, connected.clone(), connections.clone()).await?;
        let tally = Arc::new(Mutex::new(AdoptionTally::new(&spec.team)));
        let mut mc = MatchCoach {
            spec: spec.clone(),
            child: Some(child),
            restart: None,
            restarts: 0,
            connections,
            tally: tally.clone(),
            session: None,
            watcher: None,
            connected,
        };
        if let Some(ep) = &spec.bus_endpoint {
            let session = bus::zenoh::open(BusConfig::client(ep).to_zenoh()?)
                .await
                .map_err(|e| CoachError::Control(e.to_string()))?;
            let mut feed = TelemetryFeed::declare(&session, team.clone(), key.clone()).await?;
            let t = tally.clone();
            mc.watcher = Some(tokio::spawn(async move {
                while let Some(r) = feed.next().await {
                    match t.lock() {
                        Ok(mut g) => g.handle(&r),
                        Err(p) => p.into_inner().handle(&r),
                    }
                }
            }));
            let first = match &spec.agreement {
                Some(p) => {
                    let (origin, text) = read_agreement(p)?;
                    config::Agreement::from_str(&text, &origin)?
                }
                None => config::Agreement::default_shipped(),
            };
            expect(&tally, first.version());
            if let Some(path) = &spec.second_half {
                // Validated here first, so a broken file fails with file:line before the
                // match; the coach validates it again.
                let (origin, text) = read_agreement(path)?;
                let second = config::Agreement::from_str(&text, &origin)?;
                expect(&tally, second.version());
                let cmd = ControlCommand::Push {
                    origin,
                    text,
                    timing: PushTiming::HalfTime,
                };
                match control::request(&session, &team, &key, cmd, Duration::from_secs(10)).await? {
                    ControlOutcome::Accepted(m) => {
                        tracing::info!(team = spec.team, "second-half agreement pushed: {m}")
                    }
                    ControlOutcome::Refused(m) => return Err(CoachError::Refused(m)),
                }
            }
            mc.session = Some(session);
        }
        Ok(mc)
    }

    /// Waits until the coach reports its server connection (`COACH CONNECTED`), at most
    /// `timeout`; `false` on timeout. Call it once the team's players are on the field
    /// (the server accepts a team's coach only then).
    pub async fn wait_connected(&self, timeout: Duration) -> bool {
        tokio::time::timeout(timeout, self.connected.notified())
            .await
            .is_ok()
    }

    /// The child's process id (for tests and faults that kill it); `None` while a
    /// restart is under way.
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().and_then(Child::id)
    }

    /// How many times the coach was restarted.
    pub fn restarts(&self) -> u32 {
        self.restarts
    }

    /// How many times a coach of this team reported `COACH CONNECTED` (the first one,
    /// then each restarted one once it has its online-coach slot back).
    pub fn connections(&self) -> u32 {
        self.connections.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Checks the coach once, without waiting on it: a coach that died before the
    /// match is over is started again in a task of its own (it resumes from its state
    /// file), and taken on once that task is done. Returns whether a coach is running
    /// or on its way.
    pub async fn supervise(&mut self, over: bool) -> bool {
        if let Some(task) = &self.restart {
            if !task.is_finished() {
                return true;
            }
            let Some(task) = self.restart.take() else {
                return false;
            };
            match task.await {
                Ok(Ok(c)) => {
                    self.child = Some(c);
                    return true;
                }
                Ok(Err(e)) => {
                    tracing::error!(team = self.spec.team, "cannot restart the coach: {e}")
                }
                Err(e) => tracing::error!(team = self.spec.team, "the coach's restart: {e}"),
            }
            return self.start_restart(over);
        }
        let Some(child) = self.child.as_mut() else {
            return self.start_restart(over);
        };
        match child.try_wait() {
            Ok(None) => true,
            Ok(Some(status)) if !over && !status.success() => {
                tracing::warn!(team = self.spec.team, %status, "the coach died; starting a new one");
                self.child = None;
                self.start_restart(over)
            }
            Ok(Some(_)) => false,
            Err(e) => {
                tracing::warn!(error = %e, "waiting on the coach");
                false
            }
        }
    }

    fn start_restart(&mut self, over: bool) -> bool {
        if over || self.restarts >= 5 {
            return false;
        }
        self.restarts += 1;
        // The restarted coach must not push the second half again: the first coach's
        // state file holds it (or it was already published).
        let spec = self.spec.clone();
        let (connected, connections) = (self.connected.clone(), self.connections.clone());
        self.restart = Some(tokio::spawn(async move {
            spawn(&spec, connected, connections).await
        }));
        true
    }

    /// The `ADOPTED` lines so far.
    pub fn adopted_lines(&self) -> Vec<String> {
        match self.tally.lock() {
            Ok(g) => g.lines(),
            Err(p) => p.into_inner().lines(),
        }
    }

    /// Ends the coach (it leaves by itself at time_over; killed after `grace`) and returns
    /// the `ADOPTED` lines.
    pub async fn finish(mut self, grace: Duration) -> Vec<String> {
        if let Some(task) = self.restart.take() {
            // A coach still starting: it has nothing left to do.
            task.abort();
        }
        if let Some(child) = self.child.as_mut()
            && tokio::time::timeout(grace, child.wait()).await.is_err()
        {
            let _ = child.kill().await;
        }
        // The last reports of the game (sent at time_over) may still be on their way.
        tokio::time::sleep(Duration::from_millis(100)).await;
        if let Some(w) = self.watcher.take() {
            w.abort();
        }
        if let Some(s) = self.session.take() {
            let _ = s.close().await;
        }
        self.adopted_lines()
    }
}

fn expect(tally: &Mutex<AdoptionTally>, version: &str) {
    match tally.lock() {
        Ok(mut g) => g.expect(version),
        Err(p) => p.into_inner().expect(version),
    }
}

/// Reads an agreement file, or a shipped agreement by name: (origin, text).
pub fn read_agreement(path: &std::path::Path) -> Result<(String, String), CoachError> {
    Ok(config::Agreement::read_source(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_child_command_line_carries_everything() {
        let spec = MatchCoachSpec {
            team: "Alpha".into(),
            host: "127.0.0.1".into(),
            olcoach_port: 40002,
            trainer_port: Some(40001),
            agreement: Some("default".into()),
            second_half: Some("attacking".into()),
            bus_endpoint: Some("tcp/127.0.0.1:7447".into()),
            team_key: "k".repeat(32),
            comms: "bus".into(),
            shaping_args: vec!["--shaping".into(), "lossy".into()],
            state_file: Some("logs/coach-Alpha.json".into()),
            verbose: 1,
            exe: None,
            player_types: "by-role".into(),
        };
        let a = spec.args().join(" ");
        assert_eq!(
            a,
            "coach --team Alpha --host 127.0.0.1 --port 40002 --trainer-port 40001 --agreement default --comms bus \
             --bus-mode client --bus-connect tcp/127.0.0.1:7447 --shaping lossy --state logs/coach-Alpha.json --player-types by-role -v"
        );
        let no_bus = MatchCoachSpec {
            bus_endpoint: None,
            ..spec
        };
        assert!(no_bus.args().contains(&"--no-bus".to_owned()));
    }

    #[test]
    fn shipped_names_read_as_agreements() {
        let (origin, text) = read_agreement(std::path::Path::new("attacking")).unwrap();
        assert!(origin.contains("attacking"));
        assert!(config::Agreement::from_str(&text, &origin).is_ok());
        assert!(read_agreement(std::path::Path::new("/no/such/file.toml")).is_err());
    }
}
