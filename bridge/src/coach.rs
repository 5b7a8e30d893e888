//! What the trainer (offline coach, port 6001) and the online coaches (port 6002) send.
//!
//! rcssserver parses these in `coach.cpp`; its replies to bad forms are
//! `illegal_command_form`, `illegal_mode` (unknown play mode), `illegal_object_form`
//! (a bad `move` target), `could_not_parse_say` (an online coach's say that is neither
//! freeform nor CLang) and `unknown_command`, which the error kinds mirror.

use compact_str::CompactString;
use serde::{Deserialize, Serialize};

use crate::error::{DecodeError, ErrorKind, latin1, to_latin1};
use crate::lex::{Lexer, Result};
use crate::num::{write_int, write_shortest as write_g6};
use crate::server_msg::{Decoded, strip_nul};
use crate::types::PlayMode;

/// What a trainer `move` moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum MoveObject {
    Ball,
    Player { team: CompactString, unum: u8 },
}

/// `(move OBJECT X Y [DIR [VX VY]])`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerMove {
    pub object: MoveObject,
    pub x: f64,
    pub y: f64,
    /// Body direction (players); ignored for the ball.
    pub dir: Option<f64>,
    pub vel: Option<(f64, f64)>,
}

/// A trainer command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TrainerCommand {
    /// `(init (version V))`
    Init {
        version: Option<f64>,
    },
    Move(TrainerMove),
    ChangeMode(PlayMode),
    Start,
    Recover,
    Look,
    TeamNames,
    CheckBall,
    Ear(bool),
    Eye(bool),
    /// `(say MSG)`: bare words only; a quoted say is `illegal_command_form`.
    Say(String),
    /// `(change_player_type TEAM UNUM TYPE)`
    ChangePlayerType {
        team: CompactString,
        unum: u8,
        type_id: i32,
    },
    Compression(i64),
    Done,
    Bye,
}

/// An online coach's message (`(say ...)`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum CoachSay {
    /// `(say (freeform "text"))`
    Freeform(String),
    /// `(say (info|advice|define|meta|rule|del ...))`, kept verbatim.
    Clang(String),
}

/// An online coach command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum CoachCommand {
    /// `(init TEAM (version V))`
    Init {
        team: CompactString,
        version: Option<f64>,
    },
    Look,
    TeamNames,
    Eye(bool),
    Say(CoachSay),
    /// `(change_player_type UNUM TYPE)`
    ChangePlayerType {
        unum: u8,
        type_id: i32,
    },
    /// `(change_player_types (UNUM TYPE) ...)`
    ChangePlayerTypes(Vec<(u8, i32)>),
    /// `(team_graphic (X Y "xpm line" ...))`
    TeamGraphic {
        x: u32,
        y: u32,
        xpm: Vec<String>,
    },
    Compression(i64),
    Done,
    Bye,
}

fn on_off(lx: &mut Lexer<'_>) -> Result<bool> {
    let s = lx.pos;
    match lx.atom()? {
        b"on" => Ok(true),
        b"off" => Ok(false),
        _ => Err(lx.err_at(s, ErrorKind::Expected("on or off"))),
    }
}

fn init_version(lx: &mut Lexer<'_>) -> Result<Option<f64>> {
    let mut version = None;
    while lx.try_open() {
        lx.keyword("version")?;
        version = Some(lx.f64("version")?);
        lx.close()?;
    }
    Ok(version)
}

fn decode_many<T>(
    datagram: &[u8],
    mut parse: impl FnMut(&mut Lexer<'_>) -> Result<T>,
) -> std::result::Result<Decoded<Vec<T>>, DecodeError> {
    let src = strip_nul(datagram);
    let mut lx = Lexer::new(src);
    if lx.at_end() {
        return Err(*lx.err(ErrorKind::Empty));
    }
    let mut out = Vec::with_capacity(1);
    while !lx.at_end() {
        out.push(parse(&mut lx)?);
    }
    Ok(Decoded {
        message: out,
        warnings: Vec::new(),
    })
}

impl TrainerCommand {
    pub fn decode_all(
        datagram: &[u8],
    ) -> std::result::Result<Decoded<Vec<TrainerCommand>>, DecodeError> {
        decode_many(datagram, Self::parse)
    }

    fn parse(lx: &mut Lexer<'_>) -> Result<TrainerCommand> {
        lx.open()?;
        let hstart = lx.pos;
        let head = lx.atom()?;
        let cmd = match head {
            b"init" => TrainerCommand::Init {
                version: init_version(lx)?,
            },
            b"move" => {
                if !lx.try_open() {
                    return Err(lx.err(ErrorKind::IllegalObject));
                }
                let s = lx.pos;
                let object = match lx.atom()? {
                    b"ball" => MoveObject::Ball,
                    b"player" => {
                        let team = crate::error::latin1_compact(lx.atom()?);
                        let unum = lx
                            .int_as::<u8>("unum")
                            .map_err(|_| lx.err_at(s, ErrorKind::IllegalObject))?;
                        MoveObject::Player { team, unum }
                    }
                    _ => return Err(lx.err_at(s, ErrorKind::IllegalObject)),
                };
                if !lx.try_close() {
                    return Err(lx.err(ErrorKind::IllegalObject));
                }
                if !lx.peek_number() {
                    return Err(lx.err(ErrorKind::IllegalObject));
                }
                let x = lx.f64("x")?;
                let y = lx.f64("y")?;
                let dir = if lx.peek_number() {
                    Some(lx.f64("direction")?)
                } else {
                    None
                };
                let vel = if lx.peek_number() {
                    Some((lx.f64("vx")?, lx.f64("vy")?))
                } else {
                    None
                };
                TrainerCommand::Move(TrainerMove {
                    object,
                    x,
                    y,
                    dir,
                    vel,
                })
            }
            b"change_mode" => {
                lx.skip_ws();
                let s = lx.pos;
                let a = lx.atom()?;
                let pm = PlayMode::parse(a)
                    .ok_or_else(|| lx.err_at(s, ErrorKind::IllegalMode(latin1(a))))?;
                TrainerCommand::ChangeMode(pm)
            }
            b"start" => TrainerCommand::Start,
            b"recover" => TrainerCommand::Recover,
            b"look" => TrainerCommand::Look,
            b"team_names" => TrainerCommand::TeamNames,
            b"check_ball" => TrainerCommand::CheckBall,
            b"ear" => TrainerCommand::Ear(on_off(lx)?),
            b"eye" => TrainerCommand::Eye(on_off(lx)?),
            b"say" => {
                if lx.peek() == Some(b'"') {
                    return Err(lx.err(ErrorKind::Expected("an unquoted message")));
                }
                let text = lx.rest_of_list()?;
                if text.is_empty() {
                    return Err(lx.err(ErrorKind::Expected("a message")));
                }
                TrainerCommand::Say(latin1(text))
            }
            b"change_player_type" => {
                let team = crate::error::latin1_compact(lx.atom()?);
                let unum = lx.int_as::<u8>("unum")?;
                let type_id = lx.int_as::<i32>("player type")?;
                TrainerCommand::ChangePlayerType {
                    team,
                    unum,
                    type_id,
                }
            }
            b"compression" => TrainerCommand::Compression(lx.int("compression level")?),
            b"done" => TrainerCommand::Done,
            b"bye" => TrainerCommand::Bye,
            other => return Err(lx.err_at(hstart, ErrorKind::UnknownCommand(latin1(other)))),
        };
        lx.close()?;
        Ok(cmd)
    }

    pub fn encode(&self, out: &mut Vec<u8>) {
        out.push(b'(');
        match self {
            TrainerCommand::Init { version } => {
                out.extend_from_slice(b"init");
                if let Some(v) = version {
                    out.extend_from_slice(b" (version ");
                    write_g6(out, *v);
                    out.push(b')');
                }
            }
            TrainerCommand::Move(m) => {
                out.extend_from_slice(b"move ");
                match &m.object {
                    MoveObject::Ball => out.extend_from_slice(b"(ball)"),
                    MoveObject::Player { team, unum } => {
                        out.extend_from_slice(b"(player ");
                        to_latin1(team, out);
                        out.push(b' ');
                        write_int(out, i64::from(*unum));
                        out.push(b')');
                    }
                }
                for v in [Some(m.x), Some(m.y), m.dir.or(m.vel.map(|_| 0.0))]
                    .into_iter()
                    .flatten()
                {
                    out.push(b' ');
                    write_g6(out, v);
                }
                if let Some((vx, vy)) = m.vel {
                    out.push(b' ');
                    write_g6(out, vx);
                    out.push(b' ');
                    write_g6(out, vy);
                }
            }
            TrainerCommand::ChangeMode(pm) => {
                out.extend_from_slice(b"change_mode ");
                out.extend_from_slice(pm.as_str().as_bytes());
            }
            TrainerCommand::Start => out.extend_from_slice(b"start"),
            TrainerCommand::Recover => out.extend_from_slice(b"recover"),
            TrainerCommand::Look => out.extend_from_slice(b"look"),
            TrainerCommand::TeamNames => out.extend_from_slice(b"team_names"),
            TrainerCommand::CheckBall => out.extend_from_slice(b"check_ball"),
            TrainerCommand::Ear(on) => {
                out.extend_from_slice(if *on { b"ear on" } else { b"ear off" })
            }
            TrainerCommand::Eye(on) => {
                out.extend_from_slice(if *on { b"eye on" } else { b"eye off" })
            }
            TrainerCommand::Say(m) => {
                out.extend_from_slice(b"say ");
                to_latin1(m, out);
            }
            TrainerCommand::ChangePlayerType {
                team,
                unum,
                type_id,
            } => {
                out.extend_from_slice(b"change_player_type ");
                to_latin1(team, out);
                out.push(b' ');
                write_int(out, i64::from(*unum));
                out.push(b' ');
                write_int(out, i64::from(*type_id));
            }
            TrainerCommand::Compression(n) => {
                out.extend_from_slice(b"compression ");
                write_int(out, *n);
            }
            TrainerCommand::Done => out.extend_from_slice(b"done"),
            TrainerCommand::Bye => out.extend_from_slice(b"bye"),
        }
        out.push(b')');
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = Vec::with_capacity(48);
        self.encode(&mut v);
        v
    }
}

impl CoachCommand {
    pub fn decode_all(
        datagram: &[u8],
    ) -> std::result::Result<Decoded<Vec<CoachCommand>>, DecodeError> {
        decode_many(datagram, Self::parse)
    }

    fn parse(lx: &mut Lexer<'_>) -> Result<CoachCommand> {
        lx.open()?;
        let hstart = lx.pos;
        let head = lx.atom()?;
        let cmd = match head {
            b"init" => {
                let team = crate::error::latin1_compact(lx.atom()?);
                CoachCommand::Init {
                    team,
                    version: init_version(lx)?,
                }
            }
            b"look" => CoachCommand::Look,
            b"team_names" => CoachCommand::TeamNames,
            b"eye" => CoachCommand::Eye(on_off(lx)?),
            b"say" => {
                let s = lx.pos;
                let mut probe = lx.clone();
                if !probe.try_open() {
                    return Err(lx.err_at(s, ErrorKind::CouldNotParseSay));
                }
                let kind = probe
                    .atom()
                    .map_err(|_| lx.err_at(s, ErrorKind::CouldNotParseSay))?;
                match kind {
                    b"freeform" => {
                        let text = probe
                            .quoted()
                            .map_err(|_| lx.err_at(s, ErrorKind::CouldNotParseSay))?;
                        probe.close()?;
                        *lx = probe;
                        CoachCommand::Say(CoachSay::Freeform(latin1(text)))
                    }
                    b"info" | b"advice" | b"define" | b"meta" | b"rule" | b"del" => {
                        CoachCommand::Say(CoachSay::Clang(latin1(lx.raw_sexp()?)))
                    }
                    _ => return Err(lx.err_at(s, ErrorKind::CouldNotParseSay)),
                }
            }
            b"change_player_type" => {
                let unum = lx.int_as::<u8>("unum")?;
                let type_id = lx.int_as::<i32>("player type")?;
                CoachCommand::ChangePlayerType { unum, type_id }
            }
            b"change_player_types" => {
                let mut v = Vec::new();
                while lx.try_open() {
                    let unum = lx.int_as::<u8>("unum")?;
                    let type_id = lx.int_as::<i32>("player type")?;
                    lx.close()?;
                    v.push((unum, type_id));
                }
                CoachCommand::ChangePlayerTypes(v)
            }
            b"team_graphic" => {
                lx.open()?;
                let x = lx.int_as::<u32>("tile x")?;
                let y = lx.int_as::<u32>("tile y")?;
                let mut xpm = Vec::new();
                while lx.peek() == Some(b'"') {
                    xpm.push(latin1(lx.quoted()?));
                }
                lx.close()?;
                CoachCommand::TeamGraphic { x, y, xpm }
            }
            b"compression" => CoachCommand::Compression(lx.int("compression level")?),
            b"done" => CoachCommand::Done,
            b"bye" => CoachCommand::Bye,
            other => return Err(lx.err_at(hstart, ErrorKind::UnknownCommand(latin1(other)))),
        };
        lx.close()?;
        Ok(cmd)
    }

    pub fn encode(&self, out: &mut Vec<u8>) {
        out.push(b'(');
        match self {
            CoachCommand::Init { team, version } => {
                out.extend_from_slice(b"init ");
                to_latin1(team, out);
                if let Some(v) = version {
                    out.extend_from_slice(b" (version ");
                    write_g6(out, *v);
                    out.push(b')');
                }
            }
            CoachCommand::Look => out.extend_from_slice(b"look"),
            CoachCommand::TeamNames => out.extend_from_slice(b"team_names"),
            CoachCommand::Eye(on) => {
                out.extend_from_slice(if *on { b"eye on" } else { b"eye off" })
            }
            CoachCommand::Say(CoachSay::Freeform(t)) => {
                out.extend_from_slice(b"say (freeform \"");
                to_latin1(t, out);
                out.extend_from_slice(b"\")");
            }
            CoachCommand::Say(CoachSay::Clang(t)) => {
                out.extend_from_slice(b"say ");
                to_latin1(t, out);
            }
            CoachCommand::ChangePlayerType { unum, type_id } => {
                out.extend_from_slice(b"change_player_type ");
                write_int(out, i64::from(*unum));
                out.push(b' ');
                write_int(out, i64::from(*type_id));
            }
            CoachCommand::ChangePlayerTypes(v) => {
                out.extend_from_slice(b"change_player_types");
                for (u, t) in v {
                    out.extend_from_slice(b" (");
                    write_int(out, i64::from(*u));
                    out.push(b' ');
                    write_int(out, i64::from(*t));
                    out.push(b')');
                }
            }
            CoachCommand::TeamGraphic { x, y, xpm } => {
                out.extend_from_slice(b"team_graphic (");
                write_int(out, i64::from(*x));
                out.push(b' ');
                write_int(out, i64::from(*y));
                for line in xpm {
                    out.extend_from_slice(b" \"");
                    to_latin1(line, out);
                    out.push(b'"');
                }
                out.push(b')');
            }
            CoachCommand::Compression(n) => {
                out.extend_from_slice(b"compression ");
                write_int(out, *n);
            }
            CoachCommand::Done => out.extend_from_slice(b"done"),
            CoachCommand::Bye => out.extend_from_slice(b"bye"),
        }
        out.push(b')');
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = Vec::with_capacity(48);
        self.encode(&mut v);
        v
    }
}
