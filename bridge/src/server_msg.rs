//! Everything the server sends: to players (6000), the trainer (6001) and online
//! coaches (6002). One enum, since the three share most messages (`hear`, `ok`,
//! `error`, `init`); each variant's doc says who receives it.

use compact_str::CompactString;
use serde::{Deserialize, Serialize};

use crate::body::SenseBody;
use crate::error::{DecodeError, ErrorKind, Warning, latin1, to_latin1};
use crate::lex::{Lexer, Result};
use crate::num::{write_g6, write_int};
use crate::params::{PlayerParams, PlayerType, PlayerTypeTraits, ServerParams};
use crate::see::{See, SeeGlobal};
use crate::types::{PlayMode, RefereeMsg, Side};

/// What an online coach says, as a player hears it (`(hear T online_coach_left MSG)`).
///
/// The standard coach language (CLang) is kept as its text: lockerroom's coach speaks
/// freeform; CLang is relayed, not interpreted.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum CoachMsg {
    /// `(freeform "text")`
    Freeform(String),
    /// `(unsupported_clang)`: the player has not declared a CLang version that covers
    /// the message.
    UnsupportedClang,
    /// `(info ...)`, `(advice ...)`, `(define ...)`, `(meta ...)`, `(rule ...)`,
    /// `(del ...)`: the whole expression, verbatim.
    Clang(String),
    /// A bare quoted string (an old-style coach message).
    Text(String),
}

impl CoachMsg {
    fn parse(lx: &mut Lexer<'_>) -> Result<CoachMsg> {
        if lx.peek() == Some(b'"') {
            return Ok(CoachMsg::Text(latin1(lx.quoted()?)));
        }
        let mut probe = lx.clone();
        probe.open()?;
        let head = probe.atom()?;
        match head {
            b"freeform" => {
                let text = latin1(probe.quoted()?);
                probe.close()?;
                *lx = probe;
                Ok(CoachMsg::Freeform(text))
            }
            b"unsupported_clang" => {
                probe.close()?;
                *lx = probe;
                Ok(CoachMsg::UnsupportedClang)
            }
            b"info" | b"advice" | b"define" | b"meta" | b"rule" | b"del" => {
                Ok(CoachMsg::Clang(latin1(lx.raw_sexp()?)))
            }
            _ => Err(lx.err(ErrorKind::BadValue("coach message"))),
        }
    }

    fn write(&self, out: &mut Vec<u8>) {
        match self {
            CoachMsg::Freeform(t) => {
                out.extend_from_slice(b"(freeform \"");
                to_latin1(t, out);
                out.extend_from_slice(b"\")");
            }
            CoachMsg::UnsupportedClang => out.extend_from_slice(b"(unsupported_clang)"),
            CoachMsg::Clang(t) => to_latin1(t, out),
            CoachMsg::Text(t) => {
                out.push(b'"');
                to_latin1(t, out);
                out.push(b'"');
            }
        }
    }
}

/// Who spoke, and what, in a `hear`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Heard {
    /// `(hear T referee MSG)`
    Referee(RefereeMsg),
    /// `(hear T self "msg")`: the player's own say.
    SelfSay(String),
    /// `(hear T DIR our UNUM "msg")`
    Teammate { dir: f64, unum: u8, msg: String },
    /// `(hear T our UNUM)`: a teammate spoke, but the message was cut (attention).
    TeammateShort { unum: u8 },
    /// `(hear T DIR opp "msg")`
    Opponent { dir: f64, msg: String },
    /// `(hear T opp)`
    OpponentShort,
    /// `(hear T coach "msg")`: the trainer (offline coach).
    Trainer(String),
    /// `(hear T online_coach_left MSG)`
    OnlineCoach { side: Side, msg: CoachMsg },
    /// `(hear T (p "Team" N) "msg")`: a player, as the coach or trainer hears it;
    /// `(hear T (p "Team" N goalie) "msg")` when the speaker is its team's goalie
    /// (rcssserver's coach audio serializer appends the marker after the number).
    Player {
        team: CompactString,
        unum: u8,
        goalie: bool,
        msg: String,
    },
}

/// `(ok ...)` replies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum OkReply {
    SynchSee,
    GaussianSee,
    /// `(ok clang (ver MIN MAX))`
    Clang {
        min: u32,
        max: u32,
    },
    /// `(ok compression N)`
    Compression(i32),
    ChangeMode,
    /// `(ok check_ball T in_field|goal_l|goal_r|out_of_field)`
    CheckBall {
        time: u32,
        state: CompactString,
    },
    /// `(ok ear on|off)`
    Ear(bool),
    /// `(ok eye on|off)`
    Eye(bool),
    /// `(ok look T ...)`
    Look(SeeGlobal),
    Move,
    /// `(ok recover)` (the server appends a newline)
    Recover,
    Say,
    Start,
    /// `(ok team_names (team l NAME) (team r NAME))` (newline-terminated)
    TeamNames {
        left: Option<CompactString>,
        right: Option<CompactString>,
    },
    /// `(ok change_player_type UNUM TYPE)` (coach) or
    /// `(ok change_player_type TEAM UNUM TYPE)` (trainer).
    ChangePlayerType {
        team: Option<CompactString>,
        unum: u8,
        type_id: i32,
    },
    /// `(ok team_graphic X Y)`
    TeamGraphic {
        x: u32,
        y: u32,
    },
    /// `(ok bye)`
    Bye,
    /// `(ok change_view WIDTH)` etc.: any other acknowledgement, kept verbatim.
    Other(String),
}

/// An error or warning code: `(error illegal_command_form)`,
/// `(warning moving_to_opponent_field)`. rcssserver has dozens; they are strings on the
/// wire, so they are kept as strings, with the common ones as constants.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Code(pub CompactString);

impl Code {
    pub const ILLEGAL_COMMAND_FORM: &'static str = "illegal_command_form";
    pub const UNKNOWN_COMMAND: &'static str = "unknown_command";
    pub const ILLEGAL_MODE: &'static str = "illegal_mode";
    pub const ILLEGAL_OBJECT_FORM: &'static str = "illegal_object_form";
    pub const TOO_MANY_MOVES: &'static str = "too_many_moves";
    pub const NO_MORE_TEAM_OR_PLAYER_OR_GOALIE: &'static str = "no_more_team_or_player_or_goalie";
    pub const NO_MORE_TEAM_OR_PLAYER: &'static str = "no_more_team_or_player";
    pub const RECONNECT: &'static str = "reconnect";
    pub const NO_SUCH_TEAM_OR_ALREADY_HAVE_COACH: &'static str =
        "no_such_team_or_already_have_coach";
    pub const CANNOT_SAY_FREEFORM_WHILE_PLAYON: &'static str = "cannot_say_freeform_while_playon";
    pub const SAID_TOO_MANY_FREEFORM_MESSAGES: &'static str = "said_too_many_freeform_messages";
    pub const COULD_NOT_PARSE_SAY: &'static str = "could_not_parse_say";
    pub const MESSAGE_NOT_NULL_TERMINATED: &'static str = "message_not_null_terminated";
    pub const MOVING_TO_OPPONENT_FIELD: &'static str = "moving_to_opponent_field";
    pub const CONNECTED_OFFLINE_COACH_WITHOUT_COACH_MODE: &'static str =
        "connected_offline_coach_without_coach_mode";

    pub fn new(s: &str) -> Self {
        Code(CompactString::from(s))
    }
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// A message from the server.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ServerMessage {
    /// Player: `(init l 1 before_kick_off)`
    InitPlayer {
        side: Side,
        unum: u8,
        play_mode: PlayMode,
    },
    /// Player, after a `reconnect`: `(reconnect l before_kick_off)`
    Reconnect {
        side: Side,
        play_mode: PlayMode,
    },
    /// Online coach: `(init l ok)`
    InitCoach {
        side: Side,
    },
    /// Trainer: `(init ok)`
    InitTrainer,
    ServerParam(Box<ServerParams>),
    PlayerParam(Box<PlayerParams>),
    PlayerType(Box<PlayerType>),
    See(See),
    SenseBody(Box<SenseBody>),
    /// `(hear T ...)`
    Hear {
        time: u32,
        heard: Heard,
    },
    /// Trainer: `(hear referee T MSG)`, the swapped form.
    HearRefereeTrainer {
        time: u32,
        msg: RefereeMsg,
    },
    /// Coach/trainer: `(see_global T ...)`
    SeeGlobal(SeeGlobal),
    /// `(change_player_type UNUM TYPE)` (own team) or `(change_player_type UNUM)`
    /// (an opponent changed).
    ChangePlayerType {
        unum: u8,
        type_id: Option<i32>,
    },
    /// Synch mode: `(think)`
    Think,
    Ok(OkReply),
    Error(Code),
    Warning(Code),
    /// `(score T OURS THEIRS)`
    Score {
        time: u32,
        ours: u32,
        theirs: u32,
    },
    /// Coach: `(clang (ver (p "Team" N) MIN MAX))`, with `goalie` after the number when
    /// the player is its team's goalie (rcssserver's player short name, as in `hear`).
    ClangVersion {
        team: CompactString,
        unum: u8,
        goalie: bool,
        min: u32,
        max: u32,
    },
    /// `(fullstate T ...)` with `fullstate_l/r`.
    Fullstate(Box<crate::fullstate::Fullstate>),
}

/// A decoded message and any non-fatal findings.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded<T> {
    pub message: T,
    pub warnings: Vec<Warning>,
}

/// Strip the trailing NUL (and what follows it) of a datagram.
pub(crate) fn strip_nul(src: &[u8]) -> &[u8] {
    match memchr::memchr(0, src) {
        Some(i) => &src[..i],
        None => src,
    }
}

fn side_atom(lx: &mut Lexer<'_>) -> Result<Side> {
    let s = lx.pos;
    let a = lx.atom()?;
    Side::parse(a).ok_or_else(|| lx.err_at(s, ErrorKind::BadValue("side")))
}

fn play_mode_atom(lx: &mut Lexer<'_>) -> Result<PlayMode> {
    lx.skip_ws();
    let s = lx.pos;
    let a = lx.atom()?;
    PlayMode::parse(a).ok_or_else(|| lx.err_at(s, ErrorKind::BadValue("play mode")))
}

fn referee_msg(lx: &mut Lexer<'_>) -> Result<RefereeMsg> {
    if lx.peek() == Some(b'"') {
        return Ok(RefereeMsg::Text(latin1(lx.quoted()?)));
    }
    lx.skip_ws();
    let s = lx.pos;
    let a = lx.atom()?;
    RefereeMsg::parse(a).ok_or_else(|| lx.err_at(s, ErrorKind::BadValue("referee message")))
}

/// A say text: quoted, or (old clients) a bare word.
/// rcssserver's player short name after its `(`: `p "TEAM" UNUM [goalie])`, as in an
/// online coach's `hear` and `clang (ver ...)`.
fn player_short_name(lx: &mut Lexer<'_>) -> Result<(CompactString, u8, bool)> {
    lx.keyword("p")?;
    let team = crate::error::latin1_compact(lx.quoted()?);
    let unum = lx.int_as::<u8>("unum")?;
    lx.skip_ws();
    let goalie = if lx.peek() == Some(b')') {
        false
    } else {
        let at = lx.pos;
        match lx.atom()? {
            b"goalie" => true,
            _ => return Err(lx.err_at(at, ErrorKind::BadValue("goalie marker"))),
        }
    };
    lx.close()?;
    Ok((team, unum, goalie))
}

fn say_text(lx: &mut Lexer<'_>) -> Result<String> {
    if lx.peek() == Some(b'"') {
        Ok(latin1(lx.quoted()?))
    } else {
        Ok(latin1(lx.atom()?))
    }
}

fn parse_params<F>(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>, mut set: F) -> Result<()>
where
    F: FnMut(&str, &[u8]) -> std::result::Result<(), crate::params::ParamError>,
{
    while lx.try_open() {
        let start = lx.pos;
        let key = lx.atom()?;
        lx.skip_ws();
        let vstart = lx.pos;
        let value = if lx.peek() == Some(b'"') {
            lx.quoted()?;
            &lx.src[vstart..lx.pos]
        } else {
            lx.atom()?
        };
        let key_s = std::str::from_utf8(key)
            .map_err(|_| lx.err_at(start, ErrorKind::BadValue("parameter name")))?;
        match set(key_s, value) {
            Ok(()) => {}
            Err(crate::params::ParamError::Unknown(_)) => warnings.push(Warning {
                offset: start,
                text: format!("unknown parameter ({} {})", key_s, latin1(value)),
            }),
            Err(crate::params::ParamError::BadValue { .. }) => {
                return Err(lx.err_at(vstart, ErrorKind::BadValue("parameter value")));
            }
        }
        lx.close()?;
    }
    Ok(())
}

impl ServerMessage {
    /// Decode one datagram (a trailing NUL is allowed and ignored).
    pub fn decode(datagram: &[u8]) -> std::result::Result<Decoded<ServerMessage>, DecodeError> {
        let src = strip_nul(datagram);
        let mut lx = Lexer::new(src);
        let mut warnings = Vec::new();
        if lx.at_end() {
            return Err(*lx.err(ErrorKind::Empty));
        }
        let message = Self::parse(&mut lx, &mut warnings)?;
        if !lx.at_end() {
            return Err(*lx.err(ErrorKind::Trailing));
        }
        Ok(Decoded { message, warnings })
    }

    fn parse(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<ServerMessage> {
        lx.open()?;
        let hstart = lx.pos;
        let head = lx.atom()?;
        let msg = match head {
            b"see" => ServerMessage::See(See::parse_body(lx, warnings)?),
            b"sense_body" => {
                ServerMessage::SenseBody(Box::new(SenseBody::parse_body(lx, warnings)?))
            }
            b"see_global" => ServerMessage::SeeGlobal(SeeGlobal::parse_body(lx, warnings)?),
            b"think" => ServerMessage::Think,
            b"hear" => Self::parse_hear(lx)?,
            b"init" => {
                let a = lx.atom()?;
                if a == b"ok" {
                    ServerMessage::InitTrainer
                } else {
                    let side = Side::parse(a)
                        .ok_or_else(|| lx.err_at(hstart, ErrorKind::BadValue("side")))?;
                    if lx.peek_number() {
                        let unum = lx.int_as::<u8>("unum")?;
                        let play_mode = play_mode_atom(lx)?;
                        ServerMessage::InitPlayer {
                            side,
                            unum,
                            play_mode,
                        }
                    } else {
                        lx.keyword("ok")?;
                        ServerMessage::InitCoach { side }
                    }
                }
            }
            b"reconnect" => {
                let side = side_atom(lx)?;
                let play_mode = play_mode_atom(lx)?;
                ServerMessage::Reconnect { side, play_mode }
            }
            b"server_param" => {
                let mut p = ServerParams::default();
                parse_params(lx, warnings, |k, v| p.set_text(k, v))?;
                ServerMessage::ServerParam(Box::new(p))
            }
            b"player_param" => {
                let mut p = PlayerParams::default();
                parse_params(lx, warnings, |k, v| p.set_text(k, v))?;
                ServerMessage::PlayerParam(Box::new(p))
            }
            b"player_type" => {
                let mut t = PlayerType {
                    id: 0,
                    traits: PlayerTypeTraits::default(),
                };
                let mut id = None;
                parse_params(lx, warnings, |k, v| {
                    if k == "id" {
                        let parsed = crate::num::parse_i64(v)
                            .and_then(|x| i32::try_from(x).ok())
                            .ok_or_else(|| crate::params::ParamError::BadValue {
                                key: k.into(),
                                value: latin1(v),
                            })?;
                        id = Some(parsed);
                        Ok(())
                    } else {
                        t.traits.set_text(k, v)
                    }
                })?;
                t.id = id.ok_or_else(|| lx.err_at(hstart, ErrorKind::Expected("(id N)")))?;
                ServerMessage::PlayerType(Box::new(t))
            }
            b"change_player_type" => {
                let unum = lx.int_as::<u8>("unum")?;
                let type_id = if lx.peek_number() {
                    Some(lx.int_as::<i32>("player type")?)
                } else {
                    None
                };
                ServerMessage::ChangePlayerType { unum, type_id }
            }
            b"ok" => ServerMessage::Ok(Self::parse_ok(lx, warnings)?),
            b"error" => ServerMessage::Error(Code(crate::error::latin1_compact(lx.atom()?))),
            b"warning" => ServerMessage::Warning(Code(crate::error::latin1_compact(lx.atom()?))),
            b"score" => {
                let time = lx.int_as::<u32>("time")?;
                let ours = lx.int_as::<u32>("our score")?;
                let theirs = lx.int_as::<u32>("their score")?;
                ServerMessage::Score { time, ours, theirs }
            }
            b"clang" => {
                lx.open()?;
                lx.keyword("ver")?;
                lx.open()?;
                let (team, unum, goalie) = player_short_name(lx)?;
                let min = lx.int_as::<u32>("clang min version")?;
                let max = lx.int_as::<u32>("clang max version")?;
                lx.close()?;
                ServerMessage::ClangVersion {
                    team,
                    unum,
                    goalie,
                    min,
                    max,
                }
            }
            b"fullstate" => ServerMessage::Fullstate(Box::new(
                crate::fullstate::Fullstate::parse_body(lx, warnings)?,
            )),
            other => return Err(lx.err_at(hstart, ErrorKind::UnknownMessage(latin1(other)))),
        };
        lx.close()?;
        Ok(msg)
    }

    fn parse_hear(lx: &mut Lexer<'_>) -> Result<ServerMessage> {
        lx.skip_ws();
        let s = lx.pos;
        if lx.peek_number() {
            let time = lx.int_as::<u32>("time")?;
            let heard = if lx.peek_number() {
                let dir = lx.f64("direction")?;
                let who = lx.pos;
                match lx.atom()? {
                    b"our" => {
                        let unum = lx.int_as::<u8>("unum")?;
                        Heard::Teammate {
                            dir,
                            unum,
                            msg: say_text(lx)?,
                        }
                    }
                    b"opp" => Heard::Opponent {
                        dir,
                        msg: say_text(lx)?,
                    },
                    _ => return Err(lx.err_at(who, ErrorKind::BadValue("speaker"))),
                }
            } else if lx.peek() == Some(b'(') {
                lx.open()?;
                let (team, unum, goalie) = player_short_name(lx)?;
                Heard::Player {
                    team,
                    unum,
                    goalie,
                    msg: say_text(lx)?,
                }
            } else {
                let who = lx.pos;
                match lx.atom()? {
                    b"referee" => Heard::Referee(referee_msg(lx)?),
                    b"self" => Heard::SelfSay(say_text(lx)?),
                    b"coach" => Heard::Trainer(say_text(lx)?),
                    b"online_coach_left" => Heard::OnlineCoach {
                        side: Side::Left,
                        msg: CoachMsg::parse(lx)?,
                    },
                    b"online_coach_right" => Heard::OnlineCoach {
                        side: Side::Right,
                        msg: CoachMsg::parse(lx)?,
                    },
                    b"our" => Heard::TeammateShort {
                        unum: lx.int_as::<u8>("unum")?,
                    },
                    b"opp" => Heard::OpponentShort,
                    _ => return Err(lx.err_at(who, ErrorKind::BadValue("speaker"))),
                }
            };
            Ok(ServerMessage::Hear { time, heard })
        } else {
            let a = lx.atom()?;
            if a != b"referee" {
                return Err(lx.err_at(s, ErrorKind::Expected("time or `referee`")));
            }
            let time = lx.int_as::<u32>("time")?;
            Ok(ServerMessage::HearRefereeTrainer {
                time,
                msg: referee_msg(lx)?,
            })
        }
    }

    fn parse_ok(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<OkReply> {
        lx.skip_ws();
        let s = lx.pos;
        let what = lx.atom()?;
        Ok(match what {
            b"synch_see" => OkReply::SynchSee,
            b"gaussian_see" => OkReply::GaussianSee,
            b"clang" => {
                lx.open()?;
                lx.keyword("ver")?;
                let min = lx.int_as::<u32>("clang min version")?;
                let max = lx.int_as::<u32>("clang max version")?;
                lx.close()?;
                OkReply::Clang { min, max }
            }
            b"compression" => OkReply::Compression(lx.int_as::<i32>("compression level")?),
            b"change_mode" => OkReply::ChangeMode,
            b"check_ball" => {
                let time = lx.int_as::<u32>("time")?;
                OkReply::CheckBall {
                    time,
                    state: crate::error::latin1_compact(lx.atom()?),
                }
            }
            b"ear" | b"eye" => {
                let on = match lx.atom()? {
                    b"on" => true,
                    b"off" => false,
                    _ => return Err(lx.err_at(s, ErrorKind::BadValue("on/off"))),
                };
                if what == b"ear" {
                    OkReply::Ear(on)
                } else {
                    OkReply::Eye(on)
                }
            }
            b"look" => OkReply::Look(SeeGlobal::parse_body(lx, warnings)?),
            b"move" => OkReply::Move,
            b"recover" => OkReply::Recover,
            b"say" => OkReply::Say,
            b"start" => OkReply::Start,
            b"bye" => OkReply::Bye,
            b"team_names" => {
                let (mut left, mut right) = (None, None);
                while lx.try_open() {
                    lx.keyword("team")?;
                    let side = side_atom(lx)?;
                    let name = crate::error::latin1_compact(lx.atom()?);
                    match side {
                        Side::Left => left = Some(name),
                        Side::Right => right = Some(name),
                    }
                    lx.close()?;
                }
                OkReply::TeamNames { left, right }
            }
            b"change_player_type" => {
                let team = if lx.peek_number() {
                    None
                } else {
                    Some(crate::error::latin1_compact(lx.atom()?))
                };
                let unum = lx.int_as::<u8>("unum")?;
                let type_id = lx.int_as::<i32>("player type")?;
                OkReply::ChangePlayerType {
                    team,
                    unum,
                    type_id,
                }
            }
            b"team_graphic" => {
                let x = lx.int_as::<u32>("tile x")?;
                let y = lx.int_as::<u32>("tile y")?;
                OkReply::TeamGraphic { x, y }
            }
            _ => {
                lx.pos = s;
                OkReply::Other(latin1(lx.rest_of_list()?))
            }
        })
    }

    /// Encode as rcssserver writes it, without the trailing NUL.
    pub fn encode(&self, out: &mut Vec<u8>) {
        self.encode_for(out, 19)
    }

    /// Encode for a client of protocol `version` (it only changes which parameter keys
    /// the `server_param`/`player_type` messages carry).
    pub fn encode_for(&self, out: &mut Vec<u8>, version: u32) {
        match self {
            ServerMessage::InitPlayer {
                side,
                unum,
                play_mode,
            } => {
                out.extend_from_slice(b"(init ");
                out.extend_from_slice(side.as_str().as_bytes());
                out.push(b' ');
                write_int(out, i64::from(*unum));
                out.push(b' ');
                out.extend_from_slice(play_mode.as_str().as_bytes());
                out.push(b')');
            }
            ServerMessage::Reconnect { side, play_mode } => {
                out.extend_from_slice(b"(reconnect ");
                out.extend_from_slice(side.as_str().as_bytes());
                out.push(b' ');
                out.extend_from_slice(play_mode.as_str().as_bytes());
                out.push(b')');
            }
            ServerMessage::InitCoach { side } => {
                out.extend_from_slice(b"(init ");
                out.extend_from_slice(side.as_str().as_bytes());
                out.extend_from_slice(b" ok)");
            }
            ServerMessage::InitTrainer => out.extend_from_slice(b"(init ok)"),
            ServerMessage::ServerParam(p) => {
                out.extend_from_slice(b"(server_param ");
                p.write_fields(out, version);
                out.push(b')');
            }
            ServerMessage::PlayerParam(p) => {
                out.extend_from_slice(b"(player_param ");
                p.write_fields(out, version);
                out.push(b')');
            }
            ServerMessage::PlayerType(t) => {
                out.extend_from_slice(b"(player_type (id ");
                write_int(out, i64::from(t.id));
                out.push(b')');
                t.traits.write_fields(out, version);
                out.push(b')');
            }
            ServerMessage::See(s) => s.write(out),
            ServerMessage::SenseBody(b) => b.write(out),
            ServerMessage::Hear { time, heard } => {
                out.extend_from_slice(b"(hear ");
                write_int(out, i64::from(*time));
                out.push(b' ');
                write_heard(out, heard);
                out.push(b')');
            }
            ServerMessage::HearRefereeTrainer { time, msg } => {
                out.extend_from_slice(b"(hear referee ");
                write_int(out, i64::from(*time));
                out.push(b' ');
                msg.write(out);
                out.push(b')');
            }
            ServerMessage::SeeGlobal(g) => {
                out.extend_from_slice(b"(see_global ");
                g.write_body(out);
                out.push(b')');
            }
            ServerMessage::ChangePlayerType { unum, type_id } => {
                out.extend_from_slice(b"(change_player_type ");
                write_int(out, i64::from(*unum));
                if let Some(t) = type_id {
                    out.push(b' ');
                    write_int(out, i64::from(*t));
                }
                out.push(b')');
            }
            ServerMessage::Think => out.extend_from_slice(b"(think)"),
            ServerMessage::Ok(r) => write_ok(out, r),
            ServerMessage::Error(c) => {
                out.extend_from_slice(b"(error ");
                out.extend_from_slice(c.0.as_bytes());
                out.push(b')');
            }
            ServerMessage::Warning(c) => {
                out.extend_from_slice(b"(warning ");
                out.extend_from_slice(c.0.as_bytes());
                out.push(b')');
            }
            ServerMessage::Score { time, ours, theirs } => {
                out.extend_from_slice(b"(score ");
                write_int(out, i64::from(*time));
                out.push(b' ');
                write_int(out, i64::from(*ours));
                out.push(b' ');
                write_int(out, i64::from(*theirs));
                out.push(b')');
            }
            ServerMessage::ClangVersion {
                team,
                unum,
                goalie,
                min,
                max,
            } => {
                out.extend_from_slice(b"(clang (ver (p \"");
                to_latin1(team, out);
                out.extend_from_slice(b"\" ");
                write_int(out, i64::from(*unum));
                if *goalie {
                    out.extend_from_slice(b" goalie");
                }
                out.extend_from_slice(b") ");
                write_int(out, i64::from(*min));
                out.push(b' ');
                write_int(out, i64::from(*max));
                out.extend_from_slice(b"))");
            }
            ServerMessage::Fullstate(f) => f.write(out),
        }
    }

    /// Encode into a fresh buffer.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = Vec::with_capacity(256);
        self.encode(&mut v);
        v
    }
}

fn quoted(out: &mut Vec<u8>, s: &str) {
    out.push(b'"');
    to_latin1(s, out);
    out.push(b'"');
}

fn write_heard(out: &mut Vec<u8>, heard: &Heard) {
    match heard {
        Heard::Referee(m) => {
            out.extend_from_slice(b"referee ");
            m.write(out);
        }
        Heard::SelfSay(m) => {
            out.extend_from_slice(b"self ");
            quoted(out, m);
        }
        Heard::Teammate { dir, unum, msg } => {
            write_g6(out, *dir);
            out.extend_from_slice(b" our ");
            write_int(out, i64::from(*unum));
            out.push(b' ');
            quoted(out, msg);
        }
        Heard::TeammateShort { unum } => {
            out.extend_from_slice(b"our ");
            write_int(out, i64::from(*unum));
        }
        Heard::Opponent { dir, msg } => {
            write_g6(out, *dir);
            out.extend_from_slice(b" opp ");
            quoted(out, msg);
        }
        Heard::OpponentShort => out.extend_from_slice(b"opp"),
        Heard::Trainer(m) => {
            out.extend_from_slice(b"coach ");
            quoted(out, m);
        }
        Heard::OnlineCoach { side, msg } => {
            out.extend_from_slice(match side {
                Side::Left => b"online_coach_left ",
                Side::Right => b"online_coach_right ",
            });
            msg.write(out);
        }
        Heard::Player {
            team,
            unum,
            goalie,
            msg,
        } => {
            out.extend_from_slice(b"(p \"");
            to_latin1(team, out);
            out.extend_from_slice(b"\" ");
            write_int(out, i64::from(*unum));
            if *goalie {
                out.extend_from_slice(b" goalie");
            }
            out.extend_from_slice(b") ");
            quoted(out, msg);
        }
    }
}

fn write_ok(out: &mut Vec<u8>, r: &OkReply) {
    out.extend_from_slice(b"(ok ");
    match r {
        OkReply::SynchSee => out.extend_from_slice(b"synch_see)"),
        OkReply::GaussianSee => out.extend_from_slice(b"gaussian_see)"),
        OkReply::Clang { min, max } => {
            out.extend_from_slice(b"clang (ver ");
            write_int(out, i64::from(*min));
            out.push(b' ');
            write_int(out, i64::from(*max));
            out.extend_from_slice(b"))");
        }
        OkReply::Compression(n) => {
            out.extend_from_slice(b"compression ");
            write_int(out, i64::from(*n));
            out.push(b')');
        }
        OkReply::ChangeMode => out.extend_from_slice(b"change_mode)"),
        OkReply::CheckBall { time, state } => {
            out.extend_from_slice(b"check_ball ");
            write_int(out, i64::from(*time));
            out.push(b' ');
            out.extend_from_slice(state.as_bytes());
            out.push(b')');
        }
        OkReply::Ear(on) => out.extend_from_slice(if *on { b"ear on)" } else { b"ear off)" }),
        OkReply::Eye(on) => out.extend_from_slice(if *on { b"eye on)" } else { b"eye off)" }),
        OkReply::Look(g) => {
            out.extend_from_slice(b"look ");
            g.write_body(out);
            out.push(b')');
        }
        OkReply::Move => out.extend_from_slice(b"move)"),
        // rcssserver ends these two replies with a newline before the NUL.
        OkReply::Recover => out.extend_from_slice(b"recover)\n"),
        OkReply::Say => out.extend_from_slice(b"say)"),
        OkReply::Start => out.extend_from_slice(b"start)"),
        OkReply::Bye => out.extend_from_slice(b"bye)"),
        OkReply::TeamNames { left, right } => {
            out.extend_from_slice(b"team_names");
            if let Some(l) = left {
                out.extend_from_slice(b" (team l ");
                to_latin1(l, out);
                out.push(b')');
            }
            if let Some(r) = right {
                out.extend_from_slice(b" (team r ");
                to_latin1(r, out);
                out.push(b')');
            }
            out.extend_from_slice(b")\n");
        }
        OkReply::ChangePlayerType {
            team,
            unum,
            type_id,
        } => {
            out.extend_from_slice(b"change_player_type ");
            if let Some(t) = team {
                to_latin1(t, out);
                out.push(b' ');
            }
            write_int(out, i64::from(*unum));
            out.push(b' ');
            write_int(out, i64::from(*type_id));
            out.push(b')');
        }
        OkReply::TeamGraphic { x, y } => {
            out.extend_from_slice(b"team_graphic ");
            write_int(out, i64::from(*x));
            out.push(b' ');
            write_int(out, i64::from(*y));
            out.push(b')');
        }
        OkReply::Other(t) => {
            to_latin1(t, out);
            out.push(b')');
        }
    }
}
