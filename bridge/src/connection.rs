//! The async UDP connection to an rcssserver: a thin tokio shell around the codec.
//!
//! rcssserver's handshake: the client sends `(init ...)` to the well-known port (6000
//! player, 6001 trainer, 6002 online coach); the server answers from a fresh per-client
//! port, and every later datagram goes there. Every datagram is NUL-terminated. With
//! `(compression N)` accepted, datagrams in both directions are zlib streams; replies are
//! recognised by their zlib header (no plain message starts with `x`).
//!
//! This is the only module of `bridge` that knows about tokio or sockets.

use std::net::SocketAddr;
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::time::timeout;

use crate::coach::{CoachCommand, TrainerCommand};
use crate::command::PlayerCommand;
use crate::compress;
use crate::error::DecodeError;
use crate::server_msg::{Code, OkReply, ServerMessage};
use crate::types::{PlayMode, Side};

/// What can go wrong on a connection.
#[derive(Debug, thiserror::Error)]
pub enum ConnectionError {
    #[error("socket: {0}")]
    Io(#[from] std::io::Error),
    #[error("no answer from {addr} within {waited:?}")]
    Timeout { addr: SocketAddr, waited: Duration },
    #[error("undecodable datagram from the server: {0}")]
    Decode(#[from] DecodeError),
    #[error("the server refused: (error {0})")]
    Refused(String),
    #[error("unexpected reply to {what}: {reply:?}")]
    Unexpected {
        what: &'static str,
        reply: Box<ServerMessage>,
    },
}

/// Options for a connection.
#[derive(Debug, Clone)]
pub struct ConnectOptions {
    /// How long to wait for the init reply before re-sending init.
    pub init_retry: Duration,
    /// How many init attempts before giving up (a server may still be starting).
    pub init_attempts: u32,
    /// Receive timeout once connected.
    pub recv_timeout: Duration,
}

impl Default for ConnectOptions {
    fn default() -> Self {
        ConnectOptions {
            init_retry: Duration::from_millis(500),
            init_attempts: 20,
            recv_timeout: Duration::from_secs(5),
        }
    }
}

/// The result of a player's init or reconnect.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerInit {
    pub side: Side,
    /// `None` after a reconnect (the server does not repeat it; it is the one asked for).
    pub unum: Option<u8>,
    pub play_mode: PlayMode,
}

/// An established connection (player, trainer or online coach).
pub struct Connection {
    socket: UdpSocket,
    /// The server's per-client reply address once the handshake is done.
    peer: SocketAddr,
    /// The well-known address first contacted (for reconnect).
    well_known: SocketAddr,
    compression: Option<u32>,
    buf: Vec<u8>,
    out: Vec<u8>,
    opts: ConnectOptions,
    /// Messages that arrived during the handshake, after the init reply.
    pending: std::collections::VecDeque<ServerMessage>,
}

impl Connection {
    async fn open(server: SocketAddr, opts: ConnectOptions) -> Result<Connection, ConnectionError> {
        let bind: SocketAddr = if server.is_ipv4() {
            "0.0.0.0:0".parse()
        } else {
            "[::]:0".parse()
        }
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
        let socket = UdpSocket::bind(bind).await?;
        Ok(Connection {
            socket,
            peer: server,
            well_known: server,
            compression: None,
            buf: vec![0u8; 65536],
            out: Vec::with_capacity(8192),
            opts,
            pending: Default::default(),
        })
    }

    /// Send `init_bytes` to the well-known port until a reply arrives; the reply's source
    /// becomes the peer. Returns the first reply.
    async fn handshake(&mut self, init_bytes: &[u8]) -> Result<ServerMessage, ConnectionError> {
        let mut datagram = init_bytes.to_vec();
        datagram.push(0);
        for attempt in 0..self.opts.init_attempts.max(1) {
            self.socket.send_to(&datagram, self.well_known).await?;
            match timeout(self.opts.init_retry, self.socket.recv_from(&mut self.buf)).await {
                Ok(Ok((n, from))) => {
                    tracing::debug!(%from, attempt, "init answered");
                    self.peer = from;
                    return self.decode_datagram(n);
                }
                Ok(Err(e)) => {
                    // ICMP port unreachable shows up as ConnectionRefused on Linux: the
                    // server is not up yet; retry after the retry interval.
                    tracing::debug!(error = %e, attempt, "init send failed, retrying");
                    tokio::time::sleep(self.opts.init_retry).await;
                }
                Err(_) => tracing::debug!(attempt, "no init reply yet"),
            }
        }
        Err(ConnectionError::Timeout {
            addr: self.well_known,
            waited: self.opts.init_retry * self.opts.init_attempts,
        })
    }

    fn decode_datagram(&mut self, n: usize) -> Result<ServerMessage, ConnectionError> {
        let raw = &self.buf[..n];
        let msg = if raw.first() == Some(&0x78) {
            let plain = compress::inflate(raw)?;
            ServerMessage::decode(&plain)?.message
        } else {
            ServerMessage::decode(raw)?.message
        };
        // Track compression switches: `(ok compression N)` turns it on for later sends.
        if let ServerMessage::Ok(OkReply::Compression(level)) = &msg {
            self.compression = u32::try_from(*level).ok().filter(|l| (1..=9).contains(l));
        }
        Ok(msg)
    }

    /// Connect as a player: `(init TEAM (version V) [(goalie)])`.
    pub async fn player(
        server: SocketAddr,
        team: &str,
        version: u32,
        goalie: bool,
        opts: ConnectOptions,
    ) -> Result<(Connection, PlayerInit), ConnectionError> {
        let mut c = Connection::open(server, opts).await?;
        let init = PlayerCommand::Init {
            team: team.into(),
            version: Some(f64::from(version)),
            goalie,
        };
        match c.handshake(&init.to_bytes()).await? {
            ServerMessage::InitPlayer {
                side,
                unum,
                play_mode,
            } => Ok((
                c,
                PlayerInit {
                    side,
                    unum: Some(unum),
                    play_mode,
                },
            )),
            ServerMessage::Error(code) => Err(ConnectionError::Refused(code.0.to_string())),
            other => Err(ConnectionError::Unexpected {
                what: "init",
                reply: Box::new(other),
            }),
        }
    }

    /// Reconnect a player after a restart: `(reconnect TEAM UNUM)` to the well-known port.
    pub async fn reconnect_player(
        server: SocketAddr,
        team: &str,
        unum: u8,
        opts: ConnectOptions,
    ) -> Result<(Connection, PlayerInit), ConnectionError> {
        let mut c = Connection::open(server, opts).await?;
        let cmd = PlayerCommand::Reconnect {
            team: team.into(),
            unum,
        };
        match c.handshake(&cmd.to_bytes()).await? {
            ServerMessage::Reconnect { side, play_mode } => Ok((
                c,
                PlayerInit {
                    side,
                    unum: Some(unum),
                    play_mode,
                },
            )),
            ServerMessage::Error(code) => Err(ConnectionError::Refused(code.0.to_string())),
            other => Err(ConnectionError::Unexpected {
                what: "reconnect",
                reply: Box::new(other),
            }),
        }
    }

    /// Connect as the trainer (offline coach, port 6001): `(init (version V))`.
    pub async fn trainer(
        server: SocketAddr,
        version: u32,
        opts: ConnectOptions,
    ) -> Result<Connection, ConnectionError> {
        let mut c = Connection::open(server, opts).await?;
        let init = TrainerCommand::Init {
            version: Some(f64::from(version)),
        };
        match c.handshake(&init.to_bytes()).await? {
            ServerMessage::InitTrainer => Ok(c),
            ServerMessage::Error(code) => Err(ConnectionError::Refused(code.0.to_string())),
            other => Err(ConnectionError::Unexpected {
                what: "trainer init",
                reply: Box::new(other),
            }),
        }
    }

    /// Connect as a team's online coach (port 6002): `(init TEAM (version V))`.
    pub async fn coach(
        server: SocketAddr,
        team: &str,
        version: u32,
        opts: ConnectOptions,
    ) -> Result<(Connection, Side), ConnectionError> {
        let mut c = Connection::open(server, opts).await?;
        let init = CoachCommand::Init {
            team: team.into(),
            version: Some(f64::from(version)),
        };
        match c.handshake(&init.to_bytes()).await? {
            ServerMessage::InitCoach { side } => Ok((c, side)),
            ServerMessage::Error(code) => Err(ConnectionError::Refused(code.0.to_string())),
            other => Err(ConnectionError::Unexpected {
                what: "coach init",
                reply: Box::new(other),
            }),
        }
    }

    /// The server's per-client address (after the handshake).
    pub fn peer(&self) -> SocketAddr {
        self.peer
    }

    /// The local address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Send raw message text (NUL added; compressed if compression is on).
    pub async fn send_raw(&mut self, text: &[u8]) -> Result<(), ConnectionError> {
        self.out.clear();
        self.out.extend_from_slice(text);
        self.out.push(0);
        if let Some(level) = self.compression {
            let z = compress::deflate(&self.out, level);
            self.socket.send_to(&z, self.peer).await?;
        } else {
            self.socket.send_to(&self.out, self.peer).await?;
        }
        Ok(())
    }

    /// Send player commands in one datagram (rcssserver accepts concatenated commands).
    pub async fn send_player(&mut self, cmds: &[PlayerCommand]) -> Result<(), ConnectionError> {
        if cmds.is_empty() {
            return Ok(());
        }
        let mut text = Vec::with_capacity(64);
        for c in cmds {
            c.encode(&mut text);
        }
        self.send_raw(&text).await
    }

    pub async fn send_trainer(&mut self, cmd: &TrainerCommand) -> Result<(), ConnectionError> {
        self.send_raw(&cmd.to_bytes()).await
    }

    pub async fn send_coach(&mut self, cmd: &CoachCommand) -> Result<(), ConnectionError> {
        self.send_raw(&cmd.to_bytes()).await
    }

    /// Synch mode: end this cycle's commands with `(done)`.
    pub async fn done(&mut self) -> Result<(), ConnectionError> {
        self.send_raw(b"(done)").await
    }

    /// Receive the next message, waiting at most the receive timeout. Datagrams from
    /// anyone but the server's reply port are ignored.
    pub async fn recv(&mut self) -> Result<ServerMessage, ConnectionError> {
        let wait = self.opts.recv_timeout;
        self.recv_within(wait).await
    }

    /// Receive the next message within `wait`.
    pub async fn recv_within(&mut self, wait: Duration) -> Result<ServerMessage, ConnectionError> {
        if let Some(m) = self.pending.pop_front() {
            return Ok(m);
        }
        let deadline = tokio::time::Instant::now() + wait;
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            let (n, from) = match timeout(left, self.socket.recv_from(&mut self.buf)).await {
                Ok(r) => r?,
                Err(_) => {
                    return Err(ConnectionError::Timeout {
                        addr: self.peer,
                        waited: wait,
                    });
                }
            };
            if from.ip() != self.peer.ip() || from.port() != self.peer.port() {
                tracing::debug!(%from, "datagram from a stranger ignored");
                continue;
            }
            return self.decode_datagram(n);
        }
    }

    /// Receive until a message matches `pred` (messages before it are returned too, in
    /// order), e.g. the cycle's `(think)` in synch mode.
    pub async fn recv_until(
        &mut self,
        mut pred: impl FnMut(&ServerMessage) -> bool,
    ) -> Result<Vec<ServerMessage>, ConnectionError> {
        let mut got = Vec::new();
        loop {
            let m = self.recv().await?;
            let stop = pred(&m);
            got.push(m);
            if stop {
                return Ok(got);
            }
        }
    }

    /// Say goodbye: `(bye)`. rcssserver removes the player (it stays on the field as
    /// a disabled object).
    pub async fn bye(mut self) -> Result<(), ConnectionError> {
        self.send_raw(b"(bye)").await
    }

    /// Was the last error code this one? Small helper for callers matching replies.
    pub fn is_error(msg: &ServerMessage, code: &str) -> bool {
        matches!(msg, ServerMessage::Error(Code(c)) if c == code)
    }
}
