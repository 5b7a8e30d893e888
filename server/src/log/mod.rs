//! Game logs (`.rcg`), text logs (`.rcl`) and the monitor protocol: everything a person
//! or a tool needs to watch a match, live or afterwards.
//!
//! Module map:
//! - [`game`]: the game log's lines from a [`World`] (pure): header, per-cycle
//!   `playmode`/`team`/`show`, the closing `(result ...)`.
//! - [`text`]: the text log's lines (pure): `Recv TEAM_N: ...`, `(referee ...)`.
//! - [`monitor`]: the display protocol (pure): `dispinit`, monitor commands, the lines
//!   a monitor is sent.
//! - [`files`]: the only I/O: directories, fixed/dated/`incomplete` names, gzip, the
//!   rename with the final score.
//!
//! [`Recorder`] ties them together for the server loop: `start` once, `cycle` after
//! every step, `received`/`referee` as things happen, `finish` at the end; it is the
//! front end's [`Observer`] over the simulation core, and [`bind`] starts a server
//! with it. Writing never stalls or fails a match: an I/O error is logged once and that
//! log is closed.

pub mod files;
pub mod game;
pub mod monitor;
pub mod text;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::SystemTime;

use bridge::params::ServerParams;
use bridge::rcg::{Frame, MSG_BOARD, Record};
use bridge::types::RefereeMsg;

use crate::net::engine::Observer;
use crate::net::sim_engine::SimEngine;
use crate::net::{Server, ServerConfig};
use crate::sim::World;
use files::{Kind, LogFile, Naming};
use game::GameLog;
use text::Sender;

/// Where live frames go (the web monitor's hub): called after every step, also before
/// kick-off, with the monitor show line (`(pm)`, `(tm)`) and this cycle's messages.
#[derive(Clone)]
pub struct FrameSink(Arc<dyn Fn(&Frame) + Send + Sync>);

impl FrameSink {
    pub fn new(f: impl Fn(&Frame) + Send + Sync + 'static) -> FrameSink {
        FrameSink(Arc::new(f))
    }
    /// Hand one frame over.
    pub fn send(&self, f: &Frame) {
        (self.0)(f)
    }
}

impl std::fmt::Debug for FrameSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FrameSink")
    }
}

/// The paths of the finished logs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Finished {
    pub game: Option<PathBuf>,
    pub text: Option<PathBuf>,
}

/// The logs and the frame sink of one server run.
pub struct Recorder {
    game: GameLog,
    game_file: Option<LogFile>,
    text_file: Option<LogFile>,
    sink: Option<FrameSink>,
    record_messages: bool,
    started: SystemTime,
    recs: Vec<Record>,
    buf: Vec<u8>,
    msgs: Vec<String>,
    finished: bool,
}

impl Recorder {
    /// Open the logs `game_logging` / `text_logging` ask for (rcssserver opens them at
    /// start-up). A log that cannot be opened is reported and left out.
    pub fn open(sp: &ServerParams, sink: Option<FrameSink>) -> Recorder {
        let open = |on: bool, kind: Kind| {
            if !on {
                return None;
            }
            match LogFile::open(kind, Naming::of(sp, kind)) {
                Ok(f) => {
                    tracing::info!(path = %f.path().display(), "log opened");
                    Some(f)
                }
                Err(e) => {
                    tracing::error!(?kind, "cannot open the log: {e}");
                    None
                }
            }
        };
        Recorder {
            game: GameLog::new(),
            game_file: open(sp.game_logging, Kind::Game),
            text_file: open(sp.text_logging, Kind::Text),
            sink,
            record_messages: sp.record_messages,
            started: SystemTime::now(),
            recs: Vec::new(),
            buf: Vec::with_capacity(1 << 14),
            msgs: Vec::new(),
            finished: false,
        }
    }

    /// No files, only a frame sink.
    pub fn sink_only(sink: FrameSink) -> Recorder {
        let sp = ServerParams {
            game_logging: false,
            text_logging: false,
            ..ServerParams::default()
        };
        Recorder::open(&sp, Some(sink))
    }

    /// The game log's current path, if it is open.
    pub fn game_log_path(&self) -> Option<&std::path::Path> {
        self.game_file.as_ref().map(LogFile::path)
    }

    fn write_game(&mut self) {
        if let Some(f) = &mut self.game_file
            && let Err(e) = f.write(&self.buf)
        {
            tracing::error!("game log write failed, closing it: {e}");
            self.game_file = None;
        }
        self.buf.clear();
    }

    fn write_text(&mut self, w: &World, message: &str) {
        let Some(f) = &mut self.text_file else {
            return;
        };
        let mut line = Vec::with_capacity(message.len() + 16);
        text::line(w.time(), w.stoppage_time(), message, &mut line);
        if let Err(e) = f.write(&line) {
            tracing::error!("text log write failed, closing it: {e}");
            self.text_file = None;
        }
    }

    /// The header (once the world exists).
    pub fn start(&mut self, w: &World) {
        if self.game_file.is_some() {
            for r in self.game.header(w) {
                r.encode_line(&mut self.buf);
            }
            self.write_game();
            if let Some(f) = &mut self.game_file {
                let _ = f.flush();
            }
        }
    }

    /// After a step: the game log's lines and the live frame.
    pub fn cycle(&mut self, w: &World) {
        if self.game_file.is_some() {
            self.recs.clear();
            self.game.cycle(w, &mut self.recs);
            for r in &self.recs {
                r.encode_line(&mut self.buf);
            }
            self.write_game();
        }
        if let Some(sink) = &self.sink {
            let frame = Frame {
                show: game::monitor_show(w),
                play_mode: w.play_mode(),
                team: game::team_info(w),
                msgs: std::mem::take(&mut self.msgs),
            };
            sink.send(&frame);
        } else {
            self.msgs.clear();
        }
    }

    /// A datagram from a client (the text log's `Recv` line).
    pub fn received(&mut self, w: &World, sender: Sender, data: &[u8]) {
        if self.text_file.is_none() && !self.record_messages {
            return;
        }
        let line = text::recv(sender, &text::datagram_text(data));
        self.write_text(w, &line);
        if self.record_messages && w.play_mode() != bridge::PlayMode::TimeOver {
            self.msg(w, bridge::rcg::LOG_BOARD, &line);
        }
    }

    fn msg(&mut self, w: &World, board: i32, text: &str) {
        if self.game_file.is_some() {
            Record::Msg {
                time: w.time(),
                board,
                text: text.to_string(),
            }
            .encode_line(&mut self.buf);
            self.write_game();
        }
    }

    /// A referee announcement (text log always; game log with `record_messages`, not
    /// before kick-off or after time over: `Logger::writeRefereeAudio`).
    pub fn referee(&mut self, w: &World, msg: &RefereeMsg) {
        let line = text::referee(msg);
        self.write_text(w, &line);
        let pm = w.play_mode();
        if self.record_messages
            && pm != bridge::PlayMode::BeforeKickOff
            && pm != bridge::PlayMode::TimeOver
        {
            self.msg(w, MSG_BOARD, &line);
        }
        self.msgs.push(line);
    }

    /// The closing lines, then close and rename (`Logger::close` / `renameLogs`).
    pub fn finish(&mut self, w: &World) -> Finished {
        if self.finished {
            return Finished::default();
        }
        self.finished = true;
        let stamp = files::strftime("%Y%m%d%H%M", self.started);
        let date = files::strftime(&w.params().server.log_date_format, self.started);
        let names = game::team_name_score(w);
        let mut out = Finished::default();
        if let Some(result) = self
            .game_file
            .is_some()
            .then(|| self.game.result(w, &stamp))
        {
            for r in &result {
                r.encode_line(&mut self.buf);
            }
            self.write_game();
        }
        if let Some(f) = self.text_file.take() {
            match f.close(&date, &names) {
                Ok(p) => out.text = Some(p),
                Err(e) => tracing::error!("closing the text log: {e}"),
            }
        }
        if let Some(f) = self.game_file.take() {
            match f.close(&date, &names) {
                Ok(p) => {
                    tracing::info!(path = %p.display(), "game log written");
                    out.game = Some(p)
                }
                Err(e) => tracing::error!("closing the game log: {e}"),
            }
        }
        out
    }
}

/// The recorder as the front end's observer: rcssserver's `Logger` call points.
impl Observer<SimEngine> for Recorder {
    fn start(&mut self, e: &SimEngine) {
        Recorder::start(self, e.world());
    }
    fn step(&mut self, e: &SimEngine) {
        self.cycle(e.world());
    }
    fn received(&mut self, e: &SimEngine, from: Sender<'_>, data: &[u8]) {
        Recorder::received(self, e.world(), from, data);
    }
    fn referee(&mut self, e: &SimEngine, msg: &RefereeMsg) {
        Recorder::referee(self, e.world(), msg);
    }
    fn finish(&mut self, e: &SimEngine) {
        Recorder::finish(self, e.world());
    }
}

/// Start the server on the simulation core with its logs (as `game_logging` /
/// `text_logging` and the `*_log_*` parameters say) and, if given, a live frame sink
/// (the web monitor). What `lockerroom server` and `lockerroom match` run.
pub async fn bind(config: ServerConfig, frames: Option<FrameSink>) -> std::io::Result<Server> {
    let engine = SimEngine::new(config.server.clone(), config.player.clone(), config.seed)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
    let recorder = Recorder::open(&config.server, frames);
    Server::bind_observed(config, engine, Some(Box::new(recorder))).await
}
