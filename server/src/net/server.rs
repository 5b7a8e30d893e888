//! The tokio shell around [`Session`]: it owns the sockets and the clock and moves
//! bytes, nothing else.
//!
//! The server runs on its own thread with a current-thread runtime, so its CPU time
//! is that thread's (reported in [`MatchResult::cpu`]). One reader task per socket
//! forwards datagrams into one queue; the driver feeds them to the session and sends
//! what the session queued with non-blocking `send_to`.
//!
//! Synch mode (rcssserver `SyncTimer`): run the timer to the next `(think)`, then wait
//! until every client answered `(done)`, at most [`THINK_TIMEOUT_MS`]. Real-time mode
//! (`StandardTimer`): one timer quantum every 10 ms of wall time.

use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket as StdSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use bridge::params::{PlayerParams, ServerParams};
use tokio::net::UdpSocket;
use tokio::sync::{mpsc, oneshot};

use super::engine::{Engine, Observer};
use super::session::{
    Advance, MAX_DATAGRAM, Port, Session, SessionConfig, Stats, THINK_TIMEOUT_MS,
};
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
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            server: ServerParams::default(),
            player: PlayerParams::default(),
            seed: 0,
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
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

/// A running server.
pub struct Server {
    ports: [u16; 3],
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
        let mut session = Session::new(engine, SessionConfig { seed: config.seed });
        if let Some(o) = observer {
            session.set_observer(o);
        }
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
                let result = rt.block_on(drive(session, socks, bind, stop_rx));
                let _ = done_tx.send(result);
            })?;
        Ok(Server {
            ports,
            stop: Some(stop_tx),
            done: done_rx,
            thread: Some(thread),
        })
    }

    /// The bound (player, trainer, online coach) ports.
    pub fn ports(&self) -> (u16, u16, u16) {
        (self.ports[0], self.ports[1], self.ports[2])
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
        game_over: false,
    }
}

type Incoming = (Port, SocketAddr, Vec<u8>);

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
                    if tx.try_send((port, from, buf[..n].to_vec())).is_err() {
                        if tx.is_closed() {
                            return;
                        }
                        dropped.fetch_add(1, Ordering::Relaxed);
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => {}
                Err(e) if e.kind() == io::ErrorKind::ConnectionReset => {}
                Err(_) => return,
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

    /// Give every new client its own socket.
    fn grow<E: Engine>(&mut self, s: &Session<E>) {
        while self.sockets.len() < 3 + s.client_count() {
            let i = self.sockets.len() - 3;
            let sock = bind_std(self.bind, 0).and_then(|s| {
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
        while let Some((port, to, bytes)) = s.poll_transmit() {
            if let Some(sock) = self.socket(port)
                && sock.send_to(bytes, to).is_err()
            {
                self.send_errors += 1;
            }
        }
    }

    fn handle<E: Engine>(&mut self, s: &mut Session<E>, (port, from, data): Incoming) {
        tracing::trace!(?port, %from, len = data.len(), "datagram");
        s.handle(port, from, &data);
        self.flush(s);
    }
}

async fn drive<E: Engine>(
    mut session: Session<E>,
    socks: [StdSocket; 3],
    bind: IpAddr,
    mut stop: oneshot::Receiver<()>,
) -> MatchResult {
    let started = Instant::now();
    let cpu0 = thread_cpu_time();
    let (tx, mut rx) = mpsc::channel::<Incoming>(4096);
    let mut shell = Shell {
        sockets: Vec::new(),
        bind,
        tx: tx.clone(),
        queue_drops: Arc::new(AtomicU64::new(0)),
        send_errors: 0,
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
            match session.advance() {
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
                    let deadline =
                        tokio::time::Instant::now() + Duration::from_millis(THINK_TIMEOUT_MS);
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
                    tokio::select! {
                        m = rx.recv() => match m {
                            Some(m) => shell.handle(&mut session, m),
                            None => break 'run,
                        },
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
                    if session.advance() == Advance::GameOver {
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
        game_over,
    }
}
