//! rcssserver game logs (`.rcg`), version 6 text (`ULG6`), and the monitor protocol's
//! show lines, decoded into typed records and encoded back.
//!
//! The format is what rcssserver 19 writes by default (`game_log_version 6`):
//! `Logger::openGameLog` writes the `ULG6` header and `InitSenderLogger` the
//! `(server_param ...)`, `(player_param ...)` and `(player_type ...)` lines (every
//! parameter, sorted by name, as `InitSenderCommonV8` with client version 999 writes
//! them); then `Logger::writeGameLogImpl` writes, each cycle that is neither
//! `before_kick_off` nor (after its first cycle) `time_over`, a `(playmode T mode)`
//! line when the mode changed, a `(team T L R SL SR [PL ML PR MR])` line when names,
//! score or penalties changed, and a `(show T ...)` line (`DispSenderLoggerV5` with
//! `SerializerMonitorStdv5`: positions and velocities quantized to 0.0001, angles to
//! 0.001 degree, stamina with 6 significant digits). `(msg T BOARD "text")` lines carry
//! messages (`Logger::writeMsgToGameLog`), the last one being
//! `(result YYYYmmddHHMM LEFT_N-vs-RIGHT_M)` written by `Logger::renameLogs`.
//!
//! A monitor (`(dispinit version 5)`) receives the same lines, except that its show
//! line also carries `(pm N)` and `(tm L R SL SR)` (`DispSenderMonitorV3::sendShow`);
//! [`Show`] covers both.
//!
//! Like the rest of `bridge` this is sans-io. [`decode`] never gives up: it returns every
//! record it could read plus an [`RcgError`] (line, byte offset, snippet) for each line
//! it could not, so a truncated log still replays up to where it breaks. Encoding is
//! byte-exact for rcssserver's own logs: numbers go through [`crate::num::write_g6`]
//! (`%g`, 6 digits), and [`quantize`] is rcssserver's `Quantize` (`rint(v / q) * q`).

use std::fmt;
use std::io::Read;
use std::sync::OnceLock;

use crate::error::{latin1, to_latin1};
use crate::num::{parse_f64, parse_i64, write_g6, write_int};
use crate::params::{PlayerParams, PlayerType, PlayerTypeTraits, ServerParams};
use crate::types::{PlayMode, Side};

/// `SerializerMonitorStdv3::PREC`: positions, velocities, arm and focus point.
pub const PREC: f64 = 0.0001;
/// `SerializerMonitorStdv3::DPREC`: body, neck and view angles (degrees).
pub const DPREC: f64 = 0.001;
/// The board of referee and result messages (`MSG_BOARD` in rcssserver's `types.h`).
pub const MSG_BOARD: i32 = 1;
/// The board of logged client messages (`LOG_BOARD`).
pub const LOG_BOARD: i32 = 2;

/// rcssserver's `Quantize(v, q)`: `rint(v / q) * q` (ties to even, the default rounding
/// mode of `rint`).
pub fn quantize(v: f64, q: f64) -> f64 {
    (v / q).round_ties_even() * q
}

/// The ball in a show line: `((b) X Y VX VY)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShowBall {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
}

/// `(s STAMINA EFFORT RECOVERY [CAPACITY])`; the capacity came with monitor v4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamina {
    pub stamina: f64,
    pub effort: f64,
    pub recovery: f64,
    pub capacity: Option<f64>,
}

/// One player slot of a show line:
/// `((l N) TYPE STATE X Y VX VY BODY NECK [ARM_X ARM_Y] (v h|l WIDTH) [(fp DIST DIR)]
/// (s ...) [(f SIDE UNUM)] (c COUNTS...))`. Angles are in degrees, as written.
#[derive(Debug, Clone, PartialEq)]
pub struct ShowPlayer {
    pub side: Side,
    pub unum: u8,
    pub type_id: i32,
    /// rcssserver's state bits (`Player::state()`: `STAND` 0x1, `GOALIE` 0x8, `KICK`
    /// 0x2, `DISCARD` 0x10000, ...); 0 for an empty slot.
    pub state: u32,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub body: f64,
    pub neck: f64,
    /// The pointing arm's target (global), while pointing.
    pub arm: Option<(f64, f64)>,
    /// `(v h ...)`: high view quality.
    pub high_quality: bool,
    pub view_width: f64,
    /// `(fp DIST DIR)` (monitor v5 / log v6).
    pub focus_point: Option<(f64, f64)>,
    pub stamina: Option<Stamina>,
    /// `(f SIDE UNUM)`: the attentionto target.
    pub focus: Option<(Side, u8)>,
    /// `(c ...)`: kick, dash, turn, catch, move, turn_neck, change_view, say, tackle,
    /// pointto, attentionto[, change_focus].
    pub counts: Vec<u32>,
}

/// rcssserver's `Player::state()` bits (`types.h`).
pub mod state {
    pub const DISABLE: u32 = 0x0000_0000;
    pub const STAND: u32 = 0x0000_0001;
    pub const KICK: u32 = 0x0000_0002;
    pub const KICK_FAULT: u32 = 0x0000_0004;
    pub const GOALIE: u32 = 0x0000_0008;
    pub const CATCH: u32 = 0x0000_0010;
    pub const CATCH_FAULT: u32 = 0x0000_0020;
    pub const BALL_TO_PLAYER: u32 = 0x0000_0040;
    pub const PLAYER_TO_BALL: u32 = 0x0000_0080;
    pub const DISCARD: u32 = 0x0000_0100;
    pub const LOST: u32 = 0x0000_0200;
    pub const BALL_COLLIDE: u32 = 0x0000_0400;
    pub const PLAYER_COLLIDE: u32 = 0x0000_0800;
    pub const TACKLE: u32 = 0x0000_1000;
    pub const TACKLE_FAULT: u32 = 0x0000_2000;
    pub const BACK_PASS: u32 = 0x0000_4000;
    pub const FREE_KICK_FAULT: u32 = 0x0000_8000;
    pub const POST_COLLIDE: u32 = 0x0001_0000;
    pub const FOUL_CHARGED: u32 = 0x0002_0000;
    pub const YELLOW_CARD: u32 = 0x0004_0000;
    pub const RED_CARD: u32 = 0x0008_0000;
    pub const ILLEGAL_DEFENSE: u32 = 0x0010_0000;
}

impl ShowPlayer {
    /// The slot holds a connected player (state is not `DISABLE`).
    pub fn enabled(&self) -> bool {
        self.state != state::DISABLE
    }
    pub fn goalie(&self) -> bool {
        self.state & state::GOALIE != 0
    }
}

/// Team names, scores and penalty counts: the `(team ...)` line and the show line's
/// `(tm ...)`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TeamInfo {
    /// `None` is written `null` (no team yet).
    pub left: Option<String>,
    pub right: Option<String>,
    pub score_l: u32,
    pub score_r: u32,
    /// Penalty shoot-out: (scored, missed) of each team, written only once a penalty
    /// was taken.
    pub penalties: Option<[(u32, u32); 2]>,
}

/// A `(show T ...)` line.
#[derive(Debug, Clone, PartialEq)]
pub struct Show {
    pub time: u32,
    /// Monitor show lines only: `(pm N)`, rcssserver's play-mode number.
    pub play_mode: Option<u32>,
    /// Monitor show lines only: `(tm ...)`.
    pub team: Option<TeamInfo>,
    pub ball: ShowBall,
    /// All slots in the stadium's order (left 1..11, right 1..11); the physics
    /// fixtures keep only the enabled ones.
    pub players: Vec<ShowPlayer>,
}

/// One line of a game log.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// `ULGn` (`REC_VERSION_n`); rcssserver 19 writes `ULG6`.
    Header(u32),
    /// `(server_param ...)`.
    ServerParam(Box<Params<ServerParams>>),
    /// `(player_param ...)`.
    PlayerParam(Box<Params<PlayerParams>>),
    /// `(player_type (id N) ...)`.
    PlayerType(Box<PlayerType>),
    Show(Box<Show>),
    /// `(playmode T MODE)`.
    PlayMode {
        time: u32,
        mode: PlayMode,
    },
    /// `(team T L R SL SR [...])`.
    Team {
        time: u32,
        team: TeamInfo,
    },
    /// `(msg T BOARD "text")`.
    Msg {
        time: u32,
        board: i32,
        text: String,
    },
    /// `(draw T ...)`, the old monitor drawing commands (`circle`, `line`, `point`),
    /// kept as their text after the time.
    Draw {
        time: u32,
        body: String,
    },
}

/// A parameter line: the typed set, plus `(key value)` pairs this version does not
/// know (kept raw, so newer logs still decode).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Params<T> {
    pub params: T,
    pub unknown: Vec<(String, String)>,
}

/// What went wrong in a line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RcgErrorKind {
    #[error("not a ULG game log (no `ULG` header)")]
    NoHeader,
    #[error("unsupported game log version {0} (only 4, 5 and 6 are text logs)")]
    Version(u32),
    #[error("unknown line kind `{0}`")]
    UnknownKind(String),
    #[error("expected {0}")]
    Expected(&'static str),
    #[error("bad value for {0}")]
    BadValue(&'static str),
    #[error("line ends early (truncated?)")]
    Truncated,
    #[error("trailing bytes after the line")]
    Trailing,
    #[error("bad parameter `{0}`")]
    BadParam(String),
    #[error("bad gzip data: {0}")]
    Gzip(String),
}

/// A line that could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct RcgError {
    pub kind: RcgErrorKind,
    /// 1-based line number.
    pub line: usize,
    /// Byte offset of the problem from the start of the (decompressed) log.
    pub byte: usize,
    /// Column (byte offset inside the line).
    pub column: usize,
    /// Up to 40 bytes around the problem.
    pub snippet: String,
}

impl fmt::Display for RcgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {}, byte {} (column {}): {}: `{}`",
            self.line, self.byte, self.column, self.kind, self.snippet
        )
    }
}

/// What [`decode`] read: every good record, and an error for each bad line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Parsed {
    pub records: Vec<Record>,
    pub errors: Vec<RcgError>,
    /// The header's version, if there was one.
    pub version: Option<u32>,
}

// ---------------------------------------------------------------- decoding ----

type LineResult<T> = Result<T, (usize, RcgErrorKind)>;

struct Cur<'a> {
    s: &'a [u8],
    pos: usize,
}

impl<'a> Cur<'a> {
    fn ws(&mut self) {
        while self.pos < self.s.len() && matches!(self.s[self.pos], b' ' | b'\t' | b'\r') {
            self.pos += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.pos).copied()
    }
    fn err<T>(&self, k: RcgErrorKind) -> LineResult<T> {
        Err((self.pos, k))
    }
    fn expect(&mut self, what: &'static str, lit: &[u8]) -> LineResult<()> {
        self.ws();
        if self.s[self.pos..].starts_with(lit) {
            self.pos += lit.len();
            Ok(())
        } else if self.pos >= self.s.len() || lit.starts_with(&self.s[self.pos..]) {
            self.err(RcgErrorKind::Truncated)
        } else {
            self.err(RcgErrorKind::Expected(what))
        }
    }
    fn token(&mut self) -> &'a [u8] {
        self.ws();
        let start = self.pos;
        while self.pos < self.s.len() && !matches!(self.s[self.pos], b' ' | b'\t' | b'(' | b')') {
            self.pos += 1;
        }
        &self.s[start..self.pos]
    }
    fn need(&mut self, what: &'static str) -> LineResult<&'a [u8]> {
        let at = self.pos;
        let t = self.token();
        if t.is_empty() {
            self.pos = at;
            self.ws();
            return if self.pos >= self.s.len() {
                self.err(RcgErrorKind::Truncated)
            } else {
                self.err(RcgErrorKind::Expected(what))
            };
        }
        Ok(t)
    }
    fn f64(&mut self, what: &'static str) -> LineResult<f64> {
        let at = self.pos;
        let t = self.need(what)?;
        parse_f64(t).ok_or((at, RcgErrorKind::BadValue(what)))
    }
    fn int(&mut self, what: &'static str) -> LineResult<i64> {
        let at = self.pos;
        let t = self.need(what)?;
        parse_i64(t).ok_or((at, RcgErrorKind::BadValue(what)))
    }
    fn u32(&mut self, what: &'static str) -> LineResult<u32> {
        let at = self.pos;
        let v = self.int(what)?;
        u32::try_from(v).map_err(|_| (at, RcgErrorKind::BadValue(what)))
    }
    fn i32(&mut self, what: &'static str) -> LineResult<i32> {
        let at = self.pos;
        let v = self.int(what)?;
        i32::try_from(v).map_err(|_| (at, RcgErrorKind::BadValue(what)))
    }
    fn side(&mut self) -> LineResult<Side> {
        let at = self.pos;
        let t = self.need("a side")?;
        Side::parse(t).ok_or((at, RcgErrorKind::BadValue("side")))
    }
    fn end(&mut self) -> LineResult<()> {
        self.ws();
        if self.pos == self.s.len() {
            Ok(())
        } else {
            self.err(RcgErrorKind::Trailing)
        }
    }
    /// Is the next non-blank byte a number start (not `(` or `)`)?
    fn at_number(&mut self) -> bool {
        matches!(self.peek(), Some(c) if c != b'(' && c != b')')
    }
}

fn team_name(t: &[u8]) -> Option<String> {
    if t == b"null" { None } else { Some(latin1(t)) }
}

/// `L R SL SR [PL ML PR MR]` (after the time, or after `tm`).
fn team_info(c: &mut Cur) -> LineResult<TeamInfo> {
    let left = team_name(c.need("the left team name")?);
    let right = team_name(c.need("the right team name")?);
    let score_l = c.u32("the left score")?;
    let score_r = c.u32("the right score")?;
    let penalties = if c.at_number() {
        let pl = c.u32("left penalties scored")?;
        let ml = c.u32("left penalties missed")?;
        let pr = c.u32("right penalties scored")?;
        let mr = c.u32("right penalties missed")?;
        Some([(pl, ml), (pr, mr)])
    } else {
        None
    };
    Ok(TeamInfo {
        left,
        right,
        score_l,
        score_r,
        penalties,
    })
}

fn show_player(c: &mut Cur) -> LineResult<ShowPlayer> {
    c.expect("`((l N)` or `((r N)`", b"(")?;
    c.expect("`(l N)`", b"(")?;
    let side = c.side()?;
    let at = c.pos;
    let unum = c.u32("the uniform number")?;
    let unum = u8::try_from(unum).map_err(|_| (at, RcgErrorKind::BadValue("uniform number")))?;
    c.expect("`)`", b")")?;
    let type_id = c.i32("the player type")?;
    let at = c.pos;
    let st = c.need("the player state")?;
    let state = match st.strip_prefix(b"0x") {
        Some(hex) => std::str::from_utf8(hex)
            .ok()
            .and_then(|h| u32::from_str_radix(h, 16).ok()),
        None => parse_i64(st).and_then(|v| u32::try_from(v).ok()),
    }
    .ok_or((at, RcgErrorKind::BadValue("player state")))?;
    let x = c.f64("x")?;
    let y = c.f64("y")?;
    let vx = c.f64("vx")?;
    let vy = c.f64("vy")?;
    let body = c.f64("the body angle")?;
    let neck = c.f64("the neck angle")?;
    let arm = if c.at_number() {
        Some((c.f64("the arm's x")?, c.f64("the arm's y")?))
    } else {
        None
    };
    let mut p = ShowPlayer {
        side,
        unum,
        type_id,
        state,
        x,
        y,
        vx,
        vy,
        body,
        neck,
        arm,
        high_quality: true,
        view_width: 0.0,
        focus_point: None,
        stamina: None,
        focus: None,
        counts: Vec::new(),
    };
    loop {
        match c.peek() {
            Some(b')') => {
                c.pos += 1;
                return Ok(p);
            }
            Some(b'(') => {
                c.pos += 1;
                let at = c.pos;
                match c.need("a player field")? {
                    b"v" => {
                        let at = c.pos;
                        p.high_quality = match c.need("the view quality")? {
                            b"h" => true,
                            b"l" => false,
                            _ => return Err((at, RcgErrorKind::BadValue("view quality"))),
                        };
                        p.view_width = c.f64("the view width")?;
                    }
                    b"fp" => p.focus_point = Some((c.f64("focus dist")?, c.f64("focus dir")?)),
                    b"s" => {
                        let stamina = c.f64("stamina")?;
                        let effort = c.f64("effort")?;
                        let recovery = c.f64("recovery")?;
                        let capacity = if c.at_number() {
                            Some(c.f64("capacity")?)
                        } else {
                            None
                        };
                        p.stamina = Some(Stamina {
                            stamina,
                            effort,
                            recovery,
                            capacity,
                        });
                    }
                    b"f" => {
                        let s = c.side()?;
                        let at = c.pos;
                        let u = c.u32("the focus unum")?;
                        let u = u8::try_from(u)
                            .map_err(|_| (at, RcgErrorKind::BadValue("focus unum")))?;
                        p.focus = Some((s, u));
                    }
                    b"c" => {
                        p.counts.clear();
                        while c.at_number() {
                            p.counts.push(c.u32("a command count")?);
                        }
                    }
                    _ => return Err((at, RcgErrorKind::Expected("v, fp, s, f or c"))),
                }
                c.expect("`)`", b")")?;
            }
            None => return c.err(RcgErrorKind::Truncated),
            Some(_) => return c.err(RcgErrorKind::Expected("`(` or `)`")),
        }
    }
}

fn show(c: &mut Cur) -> LineResult<Show> {
    let time = c.u32("the time")?;
    let mut s = Show {
        time,
        play_mode: None,
        team: None,
        ball: ShowBall::default(),
        players: Vec::with_capacity(22),
    };
    let mut ball = false;
    loop {
        match c.peek() {
            Some(b')') => {
                c.pos += 1;
                break;
            }
            Some(b'(') => {
                let save = c.pos;
                c.pos += 1;
                match c.peek() {
                    Some(b'(') => {
                        // ((b) ...) or ((l N) ...)
                        let inner = c.pos + 1;
                        if c.s.get(inner) == Some(&b'b') && c.s.get(inner + 1) == Some(&b')') {
                            c.pos = inner + 2;
                            s.ball = ShowBall {
                                x: c.f64("the ball's x")?,
                                y: c.f64("the ball's y")?,
                                vx: c.f64("the ball's vx")?,
                                vy: c.f64("the ball's vy")?,
                            };
                            ball = true;
                            c.expect("`)`", b")")?;
                        } else {
                            c.pos = save;
                            s.players.push(show_player(c)?);
                        }
                    }
                    _ => {
                        let at = c.pos;
                        match c.need("`pm`, `tm` or an object")? {
                            b"pm" => s.play_mode = Some(c.u32("the play mode number")?),
                            b"tm" => s.team = Some(team_info(c)?),
                            _ => {
                                return Err((
                                    at,
                                    RcgErrorKind::Expected("`pm`, `tm` or an object"),
                                ));
                            }
                        }
                        c.expect("`)`", b")")?;
                    }
                }
            }
            None => return c.err(RcgErrorKind::Truncated),
            Some(_) => return c.err(RcgErrorKind::Expected("`(` or `)`")),
        }
    }
    if !ball {
        return c.err(RcgErrorKind::Expected("the ball `((b) ...)`"));
    }
    c.end()?;
    Ok(s)
}

/// `(key value)(key value)...)` into a typed set via `set`.
fn params(
    c: &mut Cur,
    known: impl Fn(&str) -> bool,
    mut set: impl FnMut(&str, &[u8]) -> bool,
) -> LineResult<Vec<(String, String)>> {
    let mut unknown = Vec::new();
    loop {
        match c.peek() {
            Some(b')') => {
                c.pos += 1;
                c.end()?;
                return Ok(unknown);
            }
            Some(b'(') => {
                c.pos += 1;
                let key = latin1(c.need("a parameter name")?);
                c.ws();
                let at = c.pos;
                let value: &[u8] = if c.s.get(c.pos) == Some(&b'"') {
                    match memchr::memchr(b'"', &c.s[c.pos + 1..]) {
                        Some(n) => {
                            let v = &c.s[c.pos..c.pos + n + 2];
                            c.pos += n + 2;
                            v
                        }
                        None => return c.err(RcgErrorKind::Truncated),
                    }
                } else {
                    let v = c.need("a parameter value")?;
                    // A stray quote inside a bare value: rcssserver never writes one, and
                    // no encoding of it (strings are quoted, unescaped) reads back.
                    if v.contains(&b'"') {
                        return Err((at, RcgErrorKind::BadParam(key)));
                    }
                    v
                };
                if known(&key) {
                    if !set(&key, value) {
                        return Err((at, RcgErrorKind::BadParam(key)));
                    }
                } else {
                    unknown.push((key, latin1(value)));
                }
                c.expect("`)`", b")")?;
            }
            None => return c.err(RcgErrorKind::Truncated),
            Some(_) => return c.err(RcgErrorKind::Expected("`(`")),
        }
    }
}

fn has_key(keys: &[(&str, u32)], k: &str) -> bool {
    keys.iter().any(|(n, _)| *n == k)
}

/// Decode one line (without its newline). `Ok(None)` for a blank line.
pub fn decode_line(line: &[u8]) -> Result<Option<Record>, (usize, RcgErrorKind)> {
    let mut c = Cur { s: line, pos: 0 };
    match c.peek() {
        None => return Ok(None),
        Some(b'U') => {
            let t = c.token();
            let v = t
                .strip_prefix(b"ULG")
                .and_then(parse_i64)
                .and_then(|v| u32::try_from(v).ok())
                .ok_or((0, RcgErrorKind::NoHeader))?;
            c.end()?;
            return Ok(Some(Record::Header(v)));
        }
        Some(b'(') => c.pos += 1,
        Some(_) => return c.err(RcgErrorKind::Expected("`(`")),
    }
    let at = c.pos;
    let kind = c.token();
    let rec = match kind {
        b"show" => Record::Show(Box::new(show(&mut c)?)),
        b"playmode" => {
            let time = c.u32("the time")?;
            let at = c.pos;
            let m = c.need("a play mode")?;
            let mode = PlayMode::parse(m).ok_or((at, RcgErrorKind::BadValue("play mode")))?;
            c.expect("`)`", b")")?;
            c.end()?;
            Record::PlayMode { time, mode }
        }
        b"team" => {
            let time = c.u32("the time")?;
            let team = team_info(&mut c)?;
            c.expect("`)`", b")")?;
            c.end()?;
            Record::Team { time, team }
        }
        b"msg" => {
            let time = c.u32("the time")?;
            let board = c.i32("the board")?;
            c.expect("`\"`", b"\"")?;
            let rest = &c.s[c.pos..];
            let trimmed = rest.trim_ascii_end();
            let Some(body) = trimmed.strip_suffix(b"\")") else {
                c.pos = c.s.len();
                return c.err(RcgErrorKind::Truncated);
            };
            Record::Msg {
                time,
                board,
                text: latin1(body),
            }
        }
        b"draw" => {
            let time = c.u32("the time")?;
            c.ws();
            let rest = c.s[c.pos..].trim_ascii_end();
            let Some(body) = rest.strip_suffix(b")") else {
                c.pos = c.s.len();
                return c.err(RcgErrorKind::Truncated);
            };
            Record::Draw {
                time,
                body: latin1(body),
            }
        }
        b"server_param" => {
            let mut p = ServerParams::default();
            let unknown = params(
                &mut c,
                |k| has_key(ServerParams::KEYS, k),
                |k, v| p.set_text(k, v).is_ok(),
            )?;
            Record::ServerParam(Box::new(Params { params: p, unknown }))
        }
        b"player_param" => {
            let mut p = PlayerParams::default();
            let unknown = params(
                &mut c,
                |k| has_key(PlayerParams::KEYS, k),
                |k, v| p.set_text(k, v).is_ok(),
            )?;
            Record::PlayerParam(Box::new(Params { params: p, unknown }))
        }
        b"player_type" => {
            c.expect("`(id N)`", b"(")?;
            c.expect("`id`", b"id")?;
            let id = c.i32("the type id")?;
            c.expect("`)`", b")")?;
            let mut t = PlayerTypeTraits::default();
            let unknown = params(
                &mut c,
                |k| has_key(PlayerTypeTraits::KEYS, k),
                |k, v| t.set_text(k, v).is_ok(),
            )?;
            if let Some((k, _)) = unknown.first() {
                return Err((at, RcgErrorKind::BadParam(k.clone())));
            }
            Record::PlayerType(Box::new(PlayerType { id, traits: t }))
        }
        b"" => return c.err(RcgErrorKind::Expected("a line kind")),
        other => return Err((at, RcgErrorKind::UnknownKind(latin1(other)))),
    };
    Ok(Some(rec))
}

fn snippet(line: &[u8], col: usize) -> String {
    let start = col.min(line.len()).saturating_sub(10);
    let end = (start + 40).min(line.len());
    latin1(&line[start..end])
}

/// Decode a whole text log. Bad lines are reported and skipped; everything else is
/// returned, so a truncated log yields all the records before the break.
pub fn decode(text: &[u8]) -> Parsed {
    let mut out = Parsed::default();
    let mut offset = 0usize;
    for (i, raw) in text.split(|&b| b == b'\n').enumerate() {
        let line_start = offset;
        offset += raw.len() + 1;
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let err = |col: usize, kind: RcgErrorKind| RcgError {
            kind,
            line: i + 1,
            byte: line_start + col,
            column: col,
            snippet: snippet(line, col),
        };
        if i == 0 {
            match decode_line(line) {
                Ok(Some(Record::Header(v))) => {
                    if !(4..=6).contains(&v) {
                        out.errors.push(err(0, RcgErrorKind::Version(v)));
                        return out;
                    }
                    out.version = Some(v);
                    out.records.push(Record::Header(v));
                    continue;
                }
                _ => out.errors.push(err(0, RcgErrorKind::NoHeader)),
            }
        }
        match decode_line(line) {
            Ok(Some(r)) => out.records.push(r),
            Ok(None) => {}
            Err((col, kind)) => out.errors.push(err(col, kind)),
        }
    }
    out
}

/// Decode a log as stored on disk: gzip (`.rcg.gz`, as with `game_log_compression`) or
/// plain text. A damaged gzip stream is decoded as far as it inflates, and reported.
pub fn decode_file_bytes(bytes: &[u8]) -> Parsed {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut text = Vec::with_capacity(bytes.len() * 8);
        let mut dec = flate2::read::MultiGzDecoder::new(bytes);
        let res = dec.read_to_end(&mut text);
        let mut parsed = decode(&text);
        if let Err(e) = res {
            let line = text.iter().filter(|&&b| b == b'\n').count() + 1;
            parsed.errors.push(RcgError {
                kind: RcgErrorKind::Gzip(e.to_string()),
                line,
                byte: text.len(),
                column: 0,
                snippet: String::new(),
            });
        }
        parsed
    } else {
        decode(bytes)
    }
}

// ---------------------------------------------------------------- encoding ----

fn sorted_keys(keys: &'static [(&'static str, u32)]) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = keys.iter().map(|(k, _)| *k).collect();
    v.sort_unstable();
    v
}

fn server_keys() -> &'static [&'static str] {
    static K: OnceLock<Vec<&'static str>> = OnceLock::new();
    K.get_or_init(|| sorted_keys(ServerParams::KEYS))
}

fn player_keys() -> &'static [&'static str] {
    static K: OnceLock<Vec<&'static str>> = OnceLock::new();
    K.get_or_init(|| sorted_keys(PlayerParams::KEYS))
}

/// `(key value)...` for every known key and the unknown ones, sorted by name (rcssserver
/// keeps its parameters in a `std::map`).
fn write_params(
    out: &mut Vec<u8>,
    keys: &[&str],
    get: impl Fn(&str) -> Option<String>,
    unknown: &[(String, String)],
) {
    let mut extra: Vec<&(String, String)> = unknown.iter().collect();
    extra.sort_by(|a, b| a.0.cmp(&b.0));
    let mut e = extra.into_iter().peekable();
    for k in keys {
        while let Some(x) = e.next_if(|x| x.0.as_str() < *k) {
            write_pair(out, &x.0, &x.1);
        }
        if let Some(v) = get(k) {
            write_pair(out, k, &v);
        }
    }
    for x in e {
        write_pair(out, &x.0, &x.1);
    }
}

fn write_pair(out: &mut Vec<u8>, k: &str, v: &str) {
    out.push(b'(');
    to_latin1(k, out);
    out.push(b' ');
    to_latin1(v, out);
    out.push(b')');
}

fn write_team_info(out: &mut Vec<u8>, t: &TeamInfo) {
    let name = |out: &mut Vec<u8>, n: &Option<String>| match n {
        Some(n) if !n.is_empty() => to_latin1(n, out),
        _ => out.extend_from_slice(b"null"),
    };
    name(out, &t.left);
    out.push(b' ');
    name(out, &t.right);
    out.push(b' ');
    write_int(out, i64::from(t.score_l));
    out.push(b' ');
    write_int(out, i64::from(t.score_r));
    if let Some([(pl, ml), (pr, mr)]) = t.penalties {
        for v in [pl, ml, pr, mr] {
            out.push(b' ');
            write_int(out, i64::from(v));
        }
    }
}

fn sp_num(out: &mut Vec<u8>, v: f64) {
    out.push(b' ');
    write_g6(out, v);
}

impl ShowPlayer {
    /// ` ((l 1) 0 0x9 ...)`, with the leading space.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(b" ((");
        out.extend_from_slice(self.side.as_str().as_bytes());
        out.push(b' ');
        write_int(out, i64::from(self.unum));
        out.extend_from_slice(b") ");
        write_int(out, i64::from(self.type_id));
        out.push(b' ');
        if self.state == 0 {
            out.push(b'0');
        } else {
            out.extend_from_slice(format!("{:#x}", self.state).as_bytes());
        }
        for v in [self.x, self.y, self.vx, self.vy, self.body, self.neck] {
            sp_num(out, v);
        }
        if let Some((ax, ay)) = self.arm {
            sp_num(out, ax);
            sp_num(out, ay);
        }
        out.extend_from_slice(if self.high_quality {
            b" (v h"
        } else {
            b" (v l"
        });
        sp_num(out, self.view_width);
        out.push(b')');
        if let Some((d, dir)) = self.focus_point {
            out.extend_from_slice(b" (fp");
            sp_num(out, d);
            sp_num(out, dir);
            out.push(b')');
        }
        if let Some(s) = &self.stamina {
            out.extend_from_slice(b" (s");
            sp_num(out, s.stamina);
            sp_num(out, s.effort);
            sp_num(out, s.recovery);
            if let Some(c) = s.capacity {
                sp_num(out, c);
            }
            out.push(b')');
        }
        if let Some((side, unum)) = self.focus {
            out.extend_from_slice(b" (f ");
            out.extend_from_slice(side.as_str().as_bytes());
            out.push(b' ');
            write_int(out, i64::from(unum));
            out.push(b')');
        }
        out.extend_from_slice(b" (c");
        for c in &self.counts {
            out.push(b' ');
            write_int(out, i64::from(*c));
        }
        out.extend_from_slice(b"))");
    }
}

impl Show {
    /// `(show T ...)`, without a newline.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(b"(show ");
        write_int(out, i64::from(self.time));
        if let Some(pm) = self.play_mode {
            out.extend_from_slice(b" (pm ");
            write_int(out, i64::from(pm));
            out.push(b')');
        }
        if let Some(t) = &self.team {
            out.extend_from_slice(b" (tm ");
            write_team_info(out, t);
            out.push(b')');
        }
        out.extend_from_slice(b" ((b)");
        for v in [self.ball.x, self.ball.y, self.ball.vx, self.ball.vy] {
            sp_num(out, v);
        }
        out.push(b')');
        for p in &self.players {
            p.encode(out);
        }
        out.push(b')');
    }
}

/// rcssserver's play-mode number (`PM_BeforeKickOff` = 1 ...; `PM_Null` = 0), as in
/// the monitor show line's `(pm N)`.
pub fn play_mode_number(m: PlayMode) -> u32 {
    PlayMode::ALL
        .iter()
        .position(|&x| x == m)
        .map_or(0, |i| i as u32 + 1)
}

/// The play mode of an rcssserver play-mode number.
pub fn play_mode_of_number(n: u32) -> Option<PlayMode> {
    PlayMode::ALL.get((n as usize).checked_sub(1)?).copied()
}

impl Record {
    /// The line as rcssserver writes it, without the newline.
    pub fn encode(&self, out: &mut Vec<u8>) {
        match self {
            Record::Header(v) => {
                out.extend_from_slice(b"ULG");
                write_int(out, i64::from(*v));
            }
            Record::ServerParam(p) => {
                out.extend_from_slice(b"(server_param ");
                write_params(out, server_keys(), |k| p.params.get_text(k), &p.unknown);
                out.push(b')');
            }
            Record::PlayerParam(p) => {
                out.extend_from_slice(b"(player_param ");
                write_params(out, player_keys(), |k| p.params.get_text(k), &p.unknown);
                out.push(b')');
            }
            Record::PlayerType(t) => {
                out.extend_from_slice(b"(player_type (id ");
                write_int(out, i64::from(t.id));
                out.push(b')');
                t.traits.write_fields(out, u32::MAX);
                out.push(b')');
            }
            Record::Show(s) => s.encode(out),
            Record::PlayMode { time, mode } => {
                out.extend_from_slice(b"(playmode ");
                write_int(out, i64::from(*time));
                out.push(b' ');
                out.extend_from_slice(mode.as_str().as_bytes());
                out.push(b')');
            }
            Record::Team { time, team } => {
                out.extend_from_slice(b"(team ");
                write_int(out, i64::from(*time));
                out.push(b' ');
                write_team_info(out, team);
                out.push(b')');
            }
            Record::Msg { time, board, text } => {
                out.extend_from_slice(b"(msg ");
                write_int(out, i64::from(*time));
                out.push(b' ');
                write_int(out, i64::from(*board));
                out.extend_from_slice(b" \"");
                to_latin1(text, out);
                out.extend_from_slice(b"\")");
            }
            Record::Draw { time, body } => {
                out.extend_from_slice(b"(draw ");
                write_int(out, i64::from(*time));
                out.push(b' ');
                to_latin1(body, out);
                out.push(b')');
            }
        }
    }

    /// The line plus its newline.
    pub fn encode_line(&self, out: &mut Vec<u8>) {
        self.encode(out);
        out.push(b'\n');
    }

    /// The kind as it starts the line (`show`, `playmode`, ..., `ULG` for the header).
    pub fn kind(&self) -> &'static str {
        match self {
            Record::Header(_) => "ULG",
            Record::ServerParam(_) => "server_param",
            Record::PlayerParam(_) => "player_param",
            Record::PlayerType(_) => "player_type",
            Record::Show(_) => "show",
            Record::PlayMode { .. } => "playmode",
            Record::Team { .. } => "team",
            Record::Msg { .. } => "msg",
            Record::Draw { .. } => "draw",
        }
    }
}

/// Encode records as a log file's text, one per line.
pub fn encode(records: &[Record]) -> Vec<u8> {
    let mut out = Vec::with_capacity(records.len() * 2600);
    for r in records {
        r.encode_line(&mut out);
    }
    out
}

// ----------------------------------------------------------------- frames ----

/// One displayable moment: a show with the play mode, teams and the messages in force
/// at its time. What a monitor draws; built from log records by [`FrameBuilder`].
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub show: Show,
    pub play_mode: PlayMode,
    pub team: TeamInfo,
    /// `(msg ...)` texts since the previous frame.
    pub msgs: Vec<String>,
}

/// Folds `playmode`, `team` and `msg` records into the next show's [`Frame`].
#[derive(Debug, Clone)]
pub struct FrameBuilder {
    play_mode: PlayMode,
    team: TeamInfo,
    msgs: Vec<String>,
}

impl Default for FrameBuilder {
    fn default() -> Self {
        FrameBuilder {
            play_mode: PlayMode::BeforeKickOff,
            team: TeamInfo::default(),
            msgs: Vec::new(),
        }
    }
}

impl FrameBuilder {
    /// Feed one record; a show gives its frame.
    pub fn push(&mut self, r: &Record) -> Option<Frame> {
        match r {
            Record::PlayMode { mode, .. } => self.play_mode = *mode,
            Record::Team { team, .. } => self.team = team.clone(),
            Record::Msg { text, .. } => self.msgs.push(text.clone()),
            Record::Show(s) => {
                if let Some(m) = s.play_mode.and_then(play_mode_of_number) {
                    self.play_mode = m;
                }
                if let Some(t) = &s.team {
                    self.team = t.clone();
                }
                return Some(Frame {
                    show: (**s).clone(),
                    play_mode: self.play_mode,
                    team: self.team.clone(),
                    msgs: std::mem::take(&mut self.msgs),
                });
            }
            _ => {}
        }
        None
    }

    /// Messages after the last show (the `(result ...)` line).
    pub fn pending_msgs(&self) -> &[String] {
        &self.msgs
    }
}

/// Every frame of a decoded log; messages after the last show are added to it.
pub fn frames(records: &[Record]) -> Vec<Frame> {
    let mut b = FrameBuilder::default();
    let mut out: Vec<Frame> = records.iter().filter_map(|r| b.push(r)).collect();
    if let Some(last) = out.last_mut() {
        last.msgs.extend(b.pending_msgs().iter().cloned());
        last.team = b.team.clone();
    }
    out
}
