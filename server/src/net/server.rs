//! The tokio shell around [`Session`]: it owns the sockets and the clock and moves
//! bytes, nothing else.
//!
//! The server runs on its own thread with a current-thread runtime, so its CPU time
//! is that thread's (reported in [`MatchResult::cpu`]). One reader task per socket
//! forwards datagrams into one queue; the driver feeds them to the session and sends
//! what the session queued with non-blocking `send_to`.
//!
//! Synch mode (rcssserver `SyncTimer`): run the timer to the next `(think)`, then wait
//! until every client answered `(done)`, at most `session::THINK_TIMEOUT_MS` (10 s for
//! reproducible rounds, `ORDERED_THINK_TIMEOUT_MS`). Real-time mode
//! (`StandardTimer`): one timer quantum every 10 ms of wall time.

use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket as StdSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use bridge::params::{PlayerParams, ServerParams};
use tokio::net::UdpSocket;
use tokio::sync::{mpsc, oneshot};

use super::engine::{Engine, Observer};
use super::session::{Advance, MAX_DATAGRAM, Port, Session, SessionConfig, Stats};
use super::sim_engine::SimEngine;

/// How to run the server.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    pub server: ServerParams,
    pub player: PlayerParams,
    /// Seed for everything random (percept noise; the engine's own draws).
    pub seed: u64,
    /// Address to bind (127.0.0.1 unless told otherwise).
    pub bind: IpAddr,
    /// Take reconnects during play_on ([`SessionConfig::reconnect_in_play_on`]; off,
    /// as in rcssserver, unless asked).
    pub reconnect_in_play_on: bool,
    /// Reproducible matches: the ordered release of each round's commands
    /// ([`SessionConfig::ordered`]) and, with `start_gate`, the first `(think)` held until
    /// every expected client is in ([`SessionConfig::start_gate`]).
    pub ordered: bool,
    pub start_gate: Option<StartGate>,
}

/// Hold the first `(think)` until this many players and coaches have connected, or the
/// timeout has passed (then the match starts with whoever is in, and says so).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StartGate {
    pub clients: u32,
    pub timeout: Duration,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            server: ServerParams::default(),
            player: PlayerParams::default(),
            seed: 0,
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            reconnect_in_play_on: false,
            ordered: false,
            start_gate: None,
        }
    }
}

/// How a match ended.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchResult {
    pub left: Option<String>,
    pub right: Option<String>,
    pub score: (u32, u32),
    /// The server time at the end.
    pub cycles: u32,
    /// `(think)` rounds (synch mode).
    pub thinks: u64,
    pub stats: Stats,
    /// CPU time of the server thread.
    pub cpu: Duration,
    pub wall: Duration,
    /// The longest wall time between two consecutive cycles after the kick-off.
    pub max_cycle_gap: Duration,
    /// True when the game ended by itself (auto mode), false when stopped.
    pub game_over: bool,
}

impl MatchResult {
    /// The line the `lockerroom server` command prints.
    pub fn result_line(&self) -> String {
        format!(
            "RESULT left={} right={} score={}-{} cycles={}",
            self.left.as_deref().unwrap_or("-"),
            self.right.as_deref().unwrap_or("-"),
            self.score.0,
            self.score.1,
            self.cycles
        )
    }
}

/// The server's clock as seen from outside its thread: the current time, and the
/// longest wall time between two consecutive cycles of play (a stall). A supervisor
/// reads it to place faults and restarts on the server's time line.
#[derive(Debug, Default)]
pub struct ServerClock {
    time: AtomicU32,
    max_gap_us: AtomicU64,
}

impl ServerClock {
    /// The server time (cycles).
    pub fn time(&self) -> u32 {
        self.time.load(Ordering::Relaxed)
    }
    /// The longest wall time between two consecutive cycles since the kick-off.
    pub fn max_cycle_gap(&self) -> Duration {
        Duration::from_micros(self.max_gap_us.load(Ordering::Relaxed))
    }
}

/// Follows the session's time for [`ServerClock`].
struct ClockKeeper {
    clock: Arc<ServerClock>,
    last: u32,
    at: Instant,
}

impl ClockKeeper {
    fn tick(&mut self, time: u32) {
        if time == self.last {
            return;
        }
        let now = Instant::now();
        // From the first cycle of play on: the time-0 phase waits for clients on
        // purpose (connect_wait, the 50 ms before each think).
        if self.last >= 1 {
            let gap = u64::try_from(now.duration_since(self.at).as_micros()).unwrap_or(u64::MAX);
            self.clock.max_gap_us.fetch_max(gap, Ordering::Relaxed);
        }
        self.last = time;
        self.at = now;
        self.clock.time.store(time, Ordering::Relaxed);
    }
}

/// What a supervisor in the same process can tell the server.
#[derive(Debug, Clone)]
pub enum Control {
    /// A player's process died ([`Session::player_down`]): retire its client now, and
    /// in synch mode hold the next cycle until it is connected again, at most `hold`
    /// (a referee's pause for an injured player; a match never stalls longer).
    PlayerDown {
        team: String,
        unum: u8,
        hold: Duration,
    },
    /// A team's online coach died ([`Session::coach_down`]): free its slot now.
    CoachDown { team: String },
}

/// A handle to send [`Control`]s to a running server.
#[derive(Debug, Clone)]
pub struct ServerControl {
    tx: mpsc::Sender<Incoming>,
}

impl ServerControl {
    /// Sends `c`; it waits for room behind datagrams already queued, and is never
    /// dropped (a flood drops datagrams, not controls). False if the server is gone.
    pub async fn send(&self, c: Control) -> bool {
        self.tx.send(Incoming::Control(c)).await.is_ok()
    }
}

/// A running server.
pub struct Server {
    ports: [u16; 3],
    clock: Arc<ServerClock>,
    control: ServerControl,
    stop: Option<oneshot::Sender<()>>,
    done: oneshot::Receiver<MatchResult>,
    thread: Option<std::thread::JoinHandle<()>>,
}

fn bind_std(ip: IpAddr, port: u16) -> io::Result<StdSocket> {
    let s = StdSocket::bind(SocketAddr::new(ip, port))?;
    s.set_nonblocking(true)?;
    Ok(s)
}

/// CPU time of the calling thread.
pub fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

impl Server {
    /// Bind the three well-known ports (`server::port`, `coach_port`, `olcoach_port`;
    /// 0 picks a free port) and start the server on the simulation core
    /// ([`SimEngine`]). Parameters the core refuses (NaN, infinities) are an
    /// `InvalidInput` error.
    pub async fn bind(config: ServerConfig) -> io::Result<Server> {
        let engine = SimEngine::new(config.server.clone(), config.player.clone(), config.seed)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e.to_string()))?;
        Self::bind_with(config, engine).await
    }

    /// As [`Server::bind`], over any [`Engine`].
    pub async fn bind_with<E: Engine + 'static>(
        config: ServerConfig,
        engine: E,
    ) -> io::Result<Server> {
        Self::bind_observed(config, engine, None).await
    }

    /// As [`Server::bind_with`], with an [`Observer`] (game/text logs, a monitor)
    /// that sees every step, datagram and referee call, and is finished at the end.
    pub async fn bind_observed<E: Engine + 'static>(
        config: ServerConfig,
        engine: E,
        observer: Option<Box<dyn Observer<E>>>,
    ) -> io::Result<Server> {
        let sp = &config.server;
        let port = |v: i32| {
            u16::try_from(v)
                .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, format!("bad port {v}")))
        };
        let socks = [
            bind_std(config.bind, port(sp.port)?)?,
            bind_std(config.bind, port(sp.coach_port)?)?,
            bind_std(config.bind, port(sp.olcoach_port)?)?,
        ];
        let ports = [
            socks[0].local_addr()?.port(),
            socks[1].local_addr()?.port(),
            socks[2].local_addr()?.port(),
        ];
        let (stop_tx, stop_rx) = oneshot::channel();
        let (done_tx, done_rx) = oneshot::channel();
        let bind = config.bind;
        let clock = Arc::new(ServerClock::default());
        let (tx, rx) = mpsc::channel::<Incoming>(4096);
        let control = ServerControl { tx: tx.clone() };
        let keeper = ClockKeeper {
            clock: clock.clone(),
            last: 0,
            at: Instant::now(),
        };
        let mut session = Session::new(
            engine,
            SessionConfig {
                seed: config.seed,
                reconnect_in_play_on: config.reconnect_in_play_on,
                ordered: config.ordered,
                start_gate: config.start_gate.map(|g| g.clients),
            },
        );
        if let Some(o) = observer {
            session.set_observer(o);
        }
        let gate_timeout = config.start_gate.map(|g| g.timeout);
        let thread = std::thread::Builder::new()
            .name("lockerroom-server".into())
            .spawn(move || {
                let rt = match tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                {
                    Ok(rt) => rt,
                    Err(e) => {
                        tracing::error!("server runtime: {e}");
                        return;
                    }
                };
                let result = rt.block_on(drive(
                    session,
                    socks,
                    bind,
                    gate_timeout,
                    stop_rx,
                    keeper,
                    (tx, rx),
                ));
                let _ = done_tx.send(result);
            })?;
        Ok(Server {
            ports,
            clock,
            control,
            stop: Some(stop_tx),
            done: done_rx,
            thread: Some(thread),
        })
    }

    /// The bound (player, trainer, online coach) ports.
    pub fn ports(&self) -> (u16, u16, u16) {
        (self.ports[0], self.ports[1], self.ports[2])
    }

    /// A handle for the supervisor's [`Control`]s.
    pub fn control(&self) -> ServerControl {
        self.control.clone()
    }

    /// The server's clock (time and stalls), readable while it runs.
    pub fn clock(&self) -> Arc<ServerClock> {
        self.clock.clone()
    }

    /// Wait for the match to end by itself (auto mode's `game_over_wait`).
    pub async fn run_until_end(mut self) -> MatchResult {
        let r = (&mut self.done).await;
        self.join();
        r.unwrap_or_else(|_| empty_result())
    }

    /// Stop now and return the state reached.
    pub async fn stop(mut self) -> MatchResult {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        let r = (&mut self.done).await;
        self.join();
        r.unwrap_or_else(|_| empty_result())
    }

    fn join(&mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        self.join();
    }
}

fn empty_result() -> MatchResult {
    MatchResult {
        left: None,
        right: None,
        score: (0, 0),
        cycles: 0,
        thinks: 0,
        stats: Stats::default(),
        cpu: Duration::ZERO,
        wall: Duration::ZERO,
        max_cycle_gap: Duration::ZERO,
        game_over: false,
    }
}

/// What the socket readers pass to the driver.
enum Incoming {
    Datagram(Port, SocketAddr, Vec<u8>),
    /// A client's dedicated (connected) socket reported its peer gone.
    Gone(usize),
    /// From the supervisor.
    Control(Control),
    /// A well-known port's reader failed: the server stops.
    Deaf(Port, String),
}

/// Is this socket error the sign of a dead peer on a connected UDP socket? Linux
/// reports the ICMP port-unreachable that follows a datagram to a closed port as
/// ECONNREFUSED on the next call (rcssserver's `RemoteClient::recv` closes the client
/// on any error but EWOULDBLOCK; these are the ones a dead peer causes).
fn peer_gone(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionRefused | io::ErrorKind::ConnectionReset
    )
}

/// Sends `datagrams` in order on the connected socket `sock` with as few sendmmsg(2)
/// calls as it takes; returns the errors of those that were not sent (a datagram that
/// fails is skipped, as a failed `send` would be, and the rest still go).
fn send_batch(sock: &StdSocket, datagrams: &[Vec<u8>]) -> Vec<io::Error> {
    use std::os::fd::AsRawFd;
    let mut errors = Vec::new();
    let mut iov: Vec<libc::iovec> = datagrams
        .iter()
        .map(|d| libc::iovec {
            iov_base: d.as_ptr() as *mut libc::c_void,
            iov_len: d.len(),
        })
        .collect();
    // SAFETY: an all-zero mmsghdr is valid (no name, no control data).
    let mut msgs: Vec<libc::mmsghdr> = (0..iov.len())
        .map(|_| unsafe { std::mem::zeroed::<libc::mmsghdr>() })
        .collect();
    for (m, v) in msgs.iter_mut().zip(iov.iter_mut()) {
        m.msg_hdr.msg_iov = v;
        m.msg_hdr.msg_iovlen = 1;
    }
    let mut next = 0;
    while next < msgs.len() {
        let left = &mut msgs[next..];
        // SAFETY: `left` points at initialised mmsghdrs whose iovecs point into
        // `datagrams`, all alive for the call; the socket is connected, so no name.
        let n = unsafe {
            libc::sendmmsg(
                sock.as_raw_fd(),
                left.as_mut_ptr(),
                left.len().min(1024) as libc::c_uint,
                libc::MSG_DONTWAIT,
            )
        };
        if n < 0 {
            let e = io::Error::last_os_error();
            if e.kind() == io::ErrorKind::Interrupted {
                continue;
            }
            // The first one failed: count it and go on with the rest.
            errors.push(e);
            next += 1;
        } else {
            next += (n as usize).max(1);
        }
    }
    errors
}

fn spawn_reader(
    sock: Arc<UdpSocket>,
    port: Port,
    tx: mpsc::Sender<Incoming>,
    dropped: Arc<AtomicU64>,
) {
    tokio::spawn(async move {
        let mut buf = vec![0u8; MAX_DATAGRAM + 1];
        loop {
            match sock.recv_from(&mut buf).await {
                Ok((n, from)) => {
                    // A full queue means a flood: drop (the session counts its own
                    // per-client budget; this bound keeps memory flat).
                    if tx
                        .try_send(Incoming::Datagram(port, from, buf[..n].to_vec()))
                        .is_err()
                    {
                        if tx.is_closed() {
                            return;
                        }
                        dropped.fetch_add(1, Ordering::Relaxed);
                    }
                }
                Err(e) if peer_gone(&e) => {
                    if let Port::Client(i) = port {
                        // The one message that must not be lost to a flood.
                        let _ = tx.send(Incoming::Gone(i)).await;
                        return;
                    }
                    // The well-known ports are not connected: an ICMP error there
                    // belongs to some datagram sent to an unbound address; ignore it.
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    // Anything else leaves this port deaf: say so loudly. A client's
                    // socket retires its client rather than serve it blind; a deaf
                    // well-known port stops the server, which cannot go on unheard.
                    tracing::error!(?port, "socket reader stops: {e}");
                    let m = match port {
                        Port::Client(i) => Incoming::Gone(i),
                        _ => Incoming::Deaf(port, e.to_string()),
                    };
                    let _ = tx.send(m).await;
                    return;
                }
            }
        }
    });
}

struct Shell {
    /// Plain non-blocking std sockets for sending: tokio's `try_send_to` reports
    /// `WouldBlock` until the reactor has seen the socket writable, which drops the
    /// first datagrams of a fresh socket.
    sockets: Vec<StdSocket>,
    bind: IpAddr,
    tx: mpsc::Sender<Incoming>,
    /// Datagrams the readers dropped because the queue was full (a flood).
    queue_drops: Arc<AtomicU64>,
    send_errors: u64,
    /// Players being restarted: (team, unum, hold the cycle until).
    holds: Vec<(String, u8, Instant)>,
    /// A well-known port went deaf: stop.
    deaf: bool,
}

impl Shell {
    fn socket(&self, p: Port) -> Option<&StdSocket> {
        match p {
            Port::Player => self.sockets.first(),
            Port::Trainer => self.sockets.get(1),
            Port::Coach => self.sockets.get(2),
            Port::Client(i) => self.sockets.get(3 + i),
        }
    }

    /// Give every new client its own socket, connected to the client's address as
    /// rcssserver's `RemoteClient::connect` does: it then hears only that client, and
    /// a dead client shows up as an error on it ([`Incoming::Gone`]).
    fn grow<E: Engine>(&mut self, s: &Session<E>) {
        while self.sockets.len() < 3 + s.client_count() {
            let i = self.sockets.len() - 3;
            let peer = s.client_addr(i);
            let sock = bind_std(self.bind, 0).and_then(|s| {
                if let Some(peer) = peer {
                    s.connect(peer)?;
                }
                let send = s.try_clone()?;
                Ok((UdpSocket::from_std(s)?, send))
            });
            match sock {
                Ok((recv, send)) => {
                    spawn_reader(
                        Arc::new(recv),
                        Port::Client(i),
                        self.tx.clone(),
                        self.queue_drops.clone(),
                    );
                    self.sockets.push(send);
                }
                Err(e) => {
                    tracing::error!("cannot bind a client socket: {e}");
                    // Keep the indices aligned: answer from the player port.
                    match self.sockets[0].try_clone() {
                        Ok(s0) => self.sockets.push(s0),
                        Err(_) => return,
                    }
                }
            }
        }
    }

    fn flush<E: Engine>(&mut self, s: &mut Session<E>) {
        self.grow(s);
        let mut gone = Vec::new();
        // A client's datagrams of this flush (sense_body, see, think...) go out in one
        // sendmmsg(2) on its connected socket, in order: a third of the syscalls in
        // synch mode, where they are most of the server's CPU. The well-known ports'
        // replies go out one by one.
        let mut batches: Vec<(usize, Vec<Vec<u8>>)> = Vec::new();
        while let Some((port, to, bytes)) = s.poll_transmit() {
            if let Port::Client(i) = port {
                match batches.iter_mut().find(|(c, _)| *c == i) {
                    Some((_, b)) => b.push(bytes.to_vec()),
                    None => batches.push((i, vec![bytes.to_vec()])),
                }
                continue;
            }
            let Some(sock) = self.socket(port) else {
                continue;
            };
            if sock.send_to(bytes, to).is_err() {
                self.send_errors += 1;
            }
        }
        for (i, datagrams) in batches {
            let Some(sock) = self.socket(Port::Client(i)) else {
                continue;
            };
            let failed = send_batch(sock, &datagrams);
            for e in failed {
                self.send_errors += 1;
                if peer_gone(&e) && !gone.contains(&i) {
                    gone.push(i);
                }
            }
        }
        for i in gone {
            s.client_gone(i);
        }
    }

    fn handle<E: Engine>(&mut self, s: &mut Session<E>, m: Incoming) {
        match m {
            Incoming::Datagram(port, from, data) => {
                tracing::trace!(?port, %from, len = data.len(), "datagram");
                s.handle(port, from, &data);
            }
            Incoming::Gone(i) => s.client_gone(i),
            Incoming::Control(Control::PlayerDown { team, unum, hold }) => {
                s.player_down(&team, unum);
                if !hold.is_zero() {
                    self.holds.push((team, unum, Instant::now() + hold));
                }
            }
            Incoming::Control(Control::CoachDown { team }) => {
                s.coach_down(&team);
            }
            Incoming::Deaf(port, e) => {
                tracing::error!(?port, "the server stops: its port cannot receive ({e})");
                self.deaf = true;
            }
        }
        self.flush(s);
    }

    /// Drop the holds whose player is back or whose time is up; the earliest deadline
    /// of the rest.
    fn hold_until<E: Engine>(&mut self, s: &Session<E>) -> Option<Instant> {
        let now = Instant::now();
        self.holds
            .retain(|(team, unum, until)| *until > now && !s.player_connected(team, *unum));
        self.holds.iter().map(|h| h.2).min()
    }
}

async fn drive<E: Engine>(
    mut session: Session<E>,
    socks: [StdSocket; 3],
    bind: IpAddr,
    gate_timeout: Option<Duration>,
    mut stop: oneshot::Receiver<()>,
    mut clock: ClockKeeper,
    (tx, mut rx): (mpsc::Sender<Incoming>, mpsc::Receiver<Incoming>),
) -> MatchResult {
    let started = Instant::now();
    let gate_deadline = gate_timeout.map(|t| tokio::time::Instant::now() + t);
    let cpu0 = thread_cpu_time();
    let mut shell = Shell {
        sockets: Vec::new(),
        bind,
        tx: tx.clone(),
        queue_drops: Arc::new(AtomicU64::new(0)),
        send_errors: 0,
        holds: Vec::new(),
        deaf: false,
    };
    for (k, s) in socks.into_iter().enumerate() {
        let pair = s
            .try_clone()
            .and_then(|send| Ok((UdpSocket::from_std(s)?, send)));
        match pair {
            Ok((recv, send)) => {
                let port = [Port::Player, Port::Trainer, Port::Coach][k];
                spawn_reader(Arc::new(recv), port, tx.clone(), shell.queue_drops.clone());
                shell.sockets.push(send);
            }
            Err(e) => tracing::error!("socket: {e}"),
        }
    }
    let synch = session.params().synch_mode;
    let mut game_over = false;
    if synch {
        'run: loop {
            // A player is being restarted: the next cycle waits for it (bounded).
            while let Some(until) = shell.hold_until(&session) {
                tokio::select! {
                    m = rx.recv() => match m {
                        Some(m) => shell.handle(&mut session, m),
                        None => break 'run,
                    },
                    _ = tokio::time::sleep_until(until.into()) => {}
                    _ = &mut stop => break 'run,
                }
            }
            if shell.deaf {
                break 'run;
            }
            let adv = session.advance();
            clock.tick(session.engine().time());
            match adv {
                Advance::WaitDone => {
                    // rcssserver sleeps before it sends `(think)` (see
                    // `Session::think_delay`); what arrives meanwhile waits in the
                    // queue, as it waits in rcssserver's sockets.
                    let delay = session.think_delay();
                    if !delay.is_zero() {
                        tokio::select! {
                            _ = tokio::time::sleep(delay) => {}
                            _ = &mut stop => break 'run,
                        }
                    }
                    shell.flush(&mut session);
                    let deadline = tokio::time::Instant::now()
                        + Duration::from_millis(session.think_timeout_ms());
                    while session.waiting_for_done() {
                        tokio::select! {
                            m = rx.recv() => match m {
                                Some(m) => shell.handle(&mut session, m),
                                None => break 'run,
                            },
                            _ = tokio::time::sleep_until(deadline) => {
                                session.think_timeout();
                                break;
                            }
                            _ = &mut stop => break 'run,
                        }
                    }
                    // rcssserver reads every client's socket dry before it checks
                    // the dones (`doRecvFromClients`), so what came in with the last
                    // `(done)` (a catch, a trainer command) still counts this cycle.
                    while let Ok(m) = rx.try_recv() {
                        shell.handle(&mut session, m);
                    }
                }
                Advance::Idle => {
                    shell.flush(&mut session);
                    // While the start gate holds, wait for the clients up to its
                    // timeout; then start with whoever is in.
                    let gate = gate_deadline.filter(|_| session.gated());
                    tokio::select! {
                        m = rx.recv() => match m {
                            Some(m) => shell.handle(&mut session, m),
                            None => break 'run,
                        },
                        _ = async { match gate {
                            Some(d) => tokio::time::sleep_until(d).await,
                            None => std::future::pending().await,
                        } } => session.open_gate(),
                        _ = &mut stop => break 'run,
                    }
                }
                Advance::GameOver => {
                    shell.flush(&mut session);
                    game_over = true;
                    break 'run;
                }
                // A think with nobody to wait for after the match began: take what
                // has arrived, and step on.
                Advance::Quantum => {
                    shell.flush(&mut session);
                    while let Ok(m) = rx.try_recv() {
                        shell.handle(&mut session, m);
                    }
                    if !matches!(stop.try_recv(), Err(oneshot::error::TryRecvError::Empty)) {
                        break 'run;
                    }
                    tokio::task::yield_now().await;
                }
            }
        }
    } else {
        let step = Duration::from_millis(super::super::percept::view::TIMEDELTA_MS as u64);
        let mut tick = tokio::time::interval(step);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
        'rt: loop {
            tokio::select! {
                _ = tick.tick() => {
                    if shell.deaf {
                        break 'rt;
                    }
                    let adv = session.advance();
                    clock.tick(session.engine().time());
                    if adv == Advance::GameOver {
                        shell.flush(&mut session);
                        game_over = true;
                        break 'rt;
                    }
                    shell.flush(&mut session);
                }
                m = rx.recv() => match m {
                    Some(m) => shell.handle(&mut session, m),
                    None => break 'rt,
                },
                _ = &mut stop => break 'rt,
            }
        }
    }
    session.finish();
    let (left, right, l, r, cycles) = session.result();
    let mut stats = session.stats();
    stats.dropped_flood += shell.queue_drops.load(Ordering::Relaxed);
    stats.send_errors = shell.send_errors;
    MatchResult {
        left,
        right,
        score: (l, r),
        cycles,
        thinks: session.thinks(),
        stats,
        cpu: thread_cpu_time().saturating_sub(cpu0),
        wall: started.elapsed(),
        max_cycle_gap: clock.clock.max_cycle_gap(),
        game_over,
    }
}
