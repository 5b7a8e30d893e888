//! What a player sends on port 6000, both directions (the embedded server decodes it).
//!
//! The grammar follows rcssserver's `player_command_parser.ypp` (commands may be
//! concatenated in one datagram, numbers may be ints or reals), plus the connection
//! commands `init`, `reconnect` and `gaussian_see` that rcssserver handles before that
//! parser, and v19's bipedal `(dash (l P D) (r P D))`.

use compact_str::CompactString;
use serde::{Deserialize, Serialize};

use crate::error::{DecodeError, ErrorKind, latin1, to_latin1};
use crate::lex::{Lexer, Result};
use crate::num::{write_int, write_shortest as write_g6};
use crate::server_msg::{Decoded, strip_nul};
use crate::types::{ViewQuality, ViewWidth};

/// A team as a player names it in `attentionto` and `ear`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum TeamSel {
    Our,
    Opp,
    Left,
    Right,
    /// A team named by its name (rcssserver accepts a quoted-or-bare name).
    Name(CompactString),
}

impl TeamSel {
    fn parse(a: &[u8]) -> TeamSel {
        match a {
            b"our" => TeamSel::Our,
            b"opp" => TeamSel::Opp,
            b"l" => TeamSel::Left,
            b"r" => TeamSel::Right,
            other => TeamSel::Name(crate::error::latin1_compact(other)),
        }
    }
    fn write(&self, out: &mut Vec<u8>) {
        match self {
            TeamSel::Our => out.extend_from_slice(b"our"),
            TeamSel::Opp => out.extend_from_slice(b"opp"),
            TeamSel::Left => out.push(b'l'),
            TeamSel::Right => out.push(b'r'),
            TeamSel::Name(n) => to_latin1(n, out),
        }
    }
}

/// `partial` or `complete` hearing in `ear`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EarMode {
    Partial,
    Complete,
}

/// How the say text was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SayForm {
    /// `(say "text")`
    Quoted,
    /// `(say text)` (rcssserver's "unquoted say")
    Bare,
}

/// One leg of a bipedal dash.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Leg {
    pub power: f64,
    pub dir: f64,
}

/// A player command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PlayerCommand {
    /// `(init TEAM (version V) [(goalie)])`
    Init {
        team: CompactString,
        version: Option<f64>,
        goalie: bool,
    },
    /// `(reconnect TEAM UNUM)`
    Reconnect {
        team: CompactString,
        unum: u8,
    },
    Bye,
    /// `(dash POWER [DIR])`
    Dash {
        power: f64,
        dir: Option<f64>,
    },
    /// `(dash (l POWER DIR) (r POWER DIR))`, v19's bipedal dash.
    DashLegs {
        left: Leg,
        right: Leg,
    },
    Turn {
        moment: f64,
    },
    TurnNeck {
        angle: f64,
    },
    Kick {
        power: f64,
        dir: f64,
    },
    LongKick {
        power: f64,
        dir: f64,
    },
    /// `(tackle POWER_OR_DIR [on|off|true|false])`: the flag asks for a foul.
    Tackle {
        power_or_dir: f64,
        foul: Option<bool>,
    },
    Catch {
        dir: f64,
    },
    Move {
        x: f64,
        y: f64,
    },
    Say {
        msg: String,
        form: SayForm,
    },
    ChangeView {
        width: ViewWidth,
        quality: Option<ViewQuality>,
    },
    /// `(change_focus DIST DIR)` (v19)
    ChangeFocus {
        dist: f64,
        dir: f64,
    },
    /// `(attentionto TEAM UNUM)`; `None` is `(attentionto off)`.
    AttentionTo(Option<(TeamSel, i64)>),
    /// `(pointto DIST DIR)`; `None` is `(pointto off)`.
    PointTo(Option<(f64, f64)>),
    /// `(ear (on|off [TEAM] [partial|complete]))`
    Ear {
        on: bool,
        team: Option<TeamSel>,
        mode: Option<EarMode>,
    },
    SenseBody,
    Score,
    SynchSee,
    GaussianSee,
    /// `(clang (ver MIN MAX))`
    Clang {
        min: i64,
        max: i64,
    },
    /// `(compression LEVEL)`
    Compression(i64),
    Done,
}

fn num(lx: &mut Lexer<'_>, what: &'static str) -> Result<f64> {
    lx.f64(what)
}

fn on_off(lx: &mut Lexer<'_>) -> Result<bool> {
    let s = lx.pos;
    match lx.atom()? {
        b"on" => Ok(true),
        b"off" => Ok(false),
        _ => Err(lx.err_at(s, ErrorKind::Expected("on or off"))),
    }
}

impl PlayerCommand {
    /// Decode a datagram of one or more commands.
    pub fn decode_all(
        datagram: &[u8],
    ) -> std::result::Result<Decoded<Vec<PlayerCommand>>, DecodeError> {
        let src = strip_nul(datagram);
        let mut lx = Lexer::new(src);
        if lx.at_end() {
            return Err(*lx.err(ErrorKind::Empty));
        }
        let mut out = Vec::with_capacity(2);
        while !lx.at_end() {
            out.push(Self::parse(&mut lx)?);
        }
        Ok(Decoded {
            message: out,
            warnings: Vec::new(),
        })
    }

    /// Decode commands one by one, as rcssserver executes them: the commands before a
    /// malformed one still count. Returns the good prefix and the first error.
    pub fn decode_prefix(datagram: &[u8]) -> (Vec<PlayerCommand>, Option<DecodeError>) {
        let src = strip_nul(datagram);
        let mut lx = Lexer::new(src);
        let mut out = Vec::new();
        if lx.at_end() {
            return (out, Some(*lx.err(ErrorKind::Empty)));
        }
        while !lx.at_end() {
            match Self::parse(&mut lx) {
                Ok(c) => out.push(c),
                Err(e) => return (out, Some(*e)),
            }
        }
        (out, None)
    }

    pub(crate) fn parse(lx: &mut Lexer<'_>) -> Result<PlayerCommand> {
        lx.open()?;
        let hstart = lx.pos;
        let head = lx.atom()?;
        let cmd = match head {
            b"init" => {
                let team = crate::error::latin1_compact(lx.atom()?);
                let mut version = None;
                let mut goalie = false;
                while lx.try_open() {
                    let s = lx.pos;
                    match lx.atom()? {
                        b"version" => version = Some(num(lx, "version")?),
                        b"goalie" => goalie = true,
                        _ => {
                            return Err(
                                lx.err_at(s, ErrorKind::Expected("(version V) or (goalie)"))
                            );
                        }
                    }
                    lx.close()?;
                }
                PlayerCommand::Init {
                    team,
                    version,
                    goalie,
                }
            }
            b"reconnect" => {
                let team = crate::error::latin1_compact(lx.atom()?);
                let unum = lx.int_as::<u8>("unum")?;
                PlayerCommand::Reconnect { team, unum }
            }
            b"bye" => PlayerCommand::Bye,
            b"dash" => {
                if lx.peek() == Some(b'(') {
                    let mut legs = [Leg {
                        power: 0.0,
                        dir: 0.0,
                    }; 2];
                    for (i, name) in [b"l", b"r"].iter().enumerate() {
                        lx.open()?;
                        let s = lx.pos;
                        if lx.atom()? != *name {
                            return Err(lx.err_at(s, ErrorKind::Expected("leg l or r")));
                        }
                        legs[i] = Leg {
                            power: num(lx, "leg power")?,
                            dir: num(lx, "leg direction")?,
                        };
                        lx.close()?;
                    }
                    PlayerCommand::DashLegs {
                        left: legs[0],
                        right: legs[1],
                    }
                } else {
                    let power = num(lx, "dash power")?;
                    let dir = if lx.peek_number() {
                        Some(num(lx, "dash direction")?)
                    } else {
                        None
                    };
                    PlayerCommand::Dash { power, dir }
                }
            }
            b"turn" => PlayerCommand::Turn {
                moment: num(lx, "turn moment")?,
            },
            b"turn_neck" => PlayerCommand::TurnNeck {
                angle: num(lx, "neck angle")?,
            },
            b"kick" => PlayerCommand::Kick {
                power: num(lx, "kick power")?,
                dir: num(lx, "kick direction")?,
            },
            b"long_kick" => PlayerCommand::LongKick {
                power: num(lx, "kick power")?,
                dir: num(lx, "kick direction")?,
            },
            b"tackle" => {
                let power_or_dir = num(lx, "tackle power")?;
                let foul = match lx.try_atom() {
                    None => None,
                    Some(b"on" | b"true") => Some(true),
                    Some(b"off" | b"false") => Some(false),
                    Some(_) => return Err(lx.err(ErrorKind::Expected("on/off/true/false"))),
                };
                PlayerCommand::Tackle { power_or_dir, foul }
            }
            b"catch" => PlayerCommand::Catch {
                dir: num(lx, "catch direction")?,
            },
            b"move" => PlayerCommand::Move {
                x: num(lx, "x")?,
                y: num(lx, "y")?,
            },
            b"say" => {
                if lx.peek() == Some(b'"') {
                    PlayerCommand::Say {
                        msg: latin1(lx.quoted()?),
                        form: SayForm::Quoted,
                    }
                } else {
                    let text = lx.rest_of_list()?;
                    if text.is_empty() {
                        return Err(lx.err(ErrorKind::Expected("a message")));
                    }
                    PlayerCommand::Say {
                        msg: latin1(text),
                        form: SayForm::Bare,
                    }
                }
            }
            b"change_view" => {
                let s = lx.pos;
                let width = ViewWidth::parse(lx.atom()?)
                    .ok_or_else(|| lx.err_at(s, ErrorKind::BadValue("view width")))?;
                let quality = match lx.try_atom() {
                    None => None,
                    Some(q) => Some(
                        ViewQuality::parse(q)
                            .ok_or_else(|| lx.err(ErrorKind::BadValue("view quality")))?,
                    ),
                };
                PlayerCommand::ChangeView { width, quality }
            }
            b"change_focus" => PlayerCommand::ChangeFocus {
                dist: num(lx, "focus distance")?,
                dir: num(lx, "focus direction")?,
            },
            b"attentionto" => {
                if lx.peek() == Some(b'"') {
                    let name = crate::error::latin1_compact(lx.quoted()?);
                    PlayerCommand::AttentionTo(Some((TeamSel::Name(name), lx.int("unum")?)))
                } else {
                    let a = lx.atom()?;
                    if a == b"off" {
                        PlayerCommand::AttentionTo(None)
                    } else {
                        PlayerCommand::AttentionTo(Some((TeamSel::parse(a), lx.int("unum")?)))
                    }
                }
            }
            b"pointto" => {
                if lx.peek_number() {
                    PlayerCommand::PointTo(Some((
                        num(lx, "point distance")?,
                        num(lx, "point direction")?,
                    )))
                } else {
                    lx.keyword("off")?;
                    PlayerCommand::PointTo(None)
                }
            }
            b"ear" => {
                lx.open()?;
                let on = on_off(lx)?;
                let mut team = None;
                let mut mode = None;
                while let Some(a) = lx.try_atom() {
                    match a {
                        b"partial" => mode = Some(EarMode::Partial),
                        b"complete" => mode = Some(EarMode::Complete),
                        other if team.is_none() && mode.is_none() => {
                            team = Some(TeamSel::parse(other))
                        }
                        _ => return Err(lx.err(ErrorKind::BadValue("ear argument"))),
                    }
                }
                lx.close()?;
                PlayerCommand::Ear { on, team, mode }
            }
            b"sense_body" => PlayerCommand::SenseBody,
            b"score" => PlayerCommand::Score,
            b"synch_see" => PlayerCommand::SynchSee,
            b"gaussian_see" => PlayerCommand::GaussianSee,
            b"clang" => {
                lx.open()?;
                lx.keyword("ver")?;
                let min = lx.int("clang min version")?;
                let max = lx.int("clang max version")?;
                lx.close()?;
                PlayerCommand::Clang { min, max }
            }
            b"compression" => PlayerCommand::Compression(lx.int("compression level")?),
            b"done" => PlayerCommand::Done,
            other => return Err(lx.err_at(hstart, ErrorKind::UnknownCommand(latin1(other)))),
        };
        lx.close()?;
        Ok(cmd)
    }

    /// Encode as rcssserver accepts it (no trailing NUL; the connection adds it).
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.push(b'(');
        let sp = |out: &mut Vec<u8>, v: f64| {
            out.push(b' ');
            write_g6(out, v);
        };
        match self {
            PlayerCommand::Init {
                team,
                version,
                goalie,
            } => {
                out.extend_from_slice(b"init ");
                to_latin1(team, out);
                if let Some(v) = version {
                    out.extend_from_slice(b" (version ");
                    write_g6(out, *v);
                    out.push(b')');
                }
                if *goalie {
                    out.extend_from_slice(b" (goalie)");
                }
            }
            PlayerCommand::Reconnect { team, unum } => {
                out.extend_from_slice(b"reconnect ");
                to_latin1(team, out);
                out.push(b' ');
                write_int(out, i64::from(*unum));
            }
            PlayerCommand::Bye => out.extend_from_slice(b"bye"),
            PlayerCommand::Dash { power, dir } => {
                out.extend_from_slice(b"dash");
                sp(out, *power);
                if let Some(d) = dir {
                    sp(out, *d);
                }
            }
            PlayerCommand::DashLegs { left, right } => {
                out.extend_from_slice(b"dash (l");
                sp(out, left.power);
                sp(out, left.dir);
                out.extend_from_slice(b") (r");
                sp(out, right.power);
                sp(out, right.dir);
                out.push(b')');
            }
            PlayerCommand::Turn { moment } => {
                out.extend_from_slice(b"turn");
                sp(out, *moment);
            }
            PlayerCommand::TurnNeck { angle } => {
                out.extend_from_slice(b"turn_neck");
                sp(out, *angle);
            }
            PlayerCommand::Kick { power, dir } => {
                out.extend_from_slice(b"kick");
                sp(out, *power);
                sp(out, *dir);
            }
            PlayerCommand::LongKick { power, dir } => {
                out.extend_from_slice(b"long_kick");
                sp(out, *power);
                sp(out, *dir);
            }
            PlayerCommand::Tackle { power_or_dir, foul } => {
                out.extend_from_slice(b"tackle");
                sp(out, *power_or_dir);
                if let Some(f) = foul {
                    out.extend_from_slice(if *f { b" on" } else { b" off" });
                }
            }
            PlayerCommand::Catch { dir } => {
                out.extend_from_slice(b"catch");
                sp(out, *dir);
            }
            PlayerCommand::Move { x, y } => {
                out.extend_from_slice(b"move");
                sp(out, *x);
                sp(out, *y);
            }
            PlayerCommand::Say { msg, form } => {
                out.extend_from_slice(b"say ");
                match form {
                    SayForm::Quoted => {
                        out.push(b'"');
                        to_latin1(msg, out);
                        out.push(b'"');
                    }
                    SayForm::Bare => to_latin1(msg, out),
                }
            }
            PlayerCommand::ChangeView { width, quality } => {
                out.extend_from_slice(b"change_view ");
                out.extend_from_slice(width.as_str().as_bytes());
                if let Some(q) = quality {
                    out.push(b' ');
                    out.extend_from_slice(q.as_str().as_bytes());
                }
            }
            PlayerCommand::ChangeFocus { dist, dir } => {
                out.extend_from_slice(b"change_focus");
                sp(out, *dist);
                sp(out, *dir);
            }
            PlayerCommand::AttentionTo(t) => {
                out.extend_from_slice(b"attentionto ");
                match t {
                    None => out.extend_from_slice(b"off"),
                    Some((team, unum)) => {
                        team.write(out);
                        out.push(b' ');
                        write_int(out, *unum);
                    }
                }
            }
            PlayerCommand::PointTo(p) => {
                out.extend_from_slice(b"pointto");
                match p {
                    None => out.extend_from_slice(b" off"),
                    Some((d, a)) => {
                        sp(out, *d);
                        sp(out, *a);
                    }
                }
            }
            PlayerCommand::Ear { on, team, mode } => {
                out.extend_from_slice(if *on { b"ear (on" } else { b"ear (off" });
                if let Some(t) = team {
                    out.push(b' ');
                    t.write(out);
                }
                match mode {
                    Some(EarMode::Partial) => out.extend_from_slice(b" partial"),
                    Some(EarMode::Complete) => out.extend_from_slice(b" complete"),
                    None => {}
                }
                out.push(b')');
            }
            PlayerCommand::SenseBody => out.extend_from_slice(b"sense_body"),
            PlayerCommand::Score => out.extend_from_slice(b"score"),
            PlayerCommand::SynchSee => out.extend_from_slice(b"synch_see"),
            PlayerCommand::GaussianSee => out.extend_from_slice(b"gaussian_see"),
            PlayerCommand::Clang { min, max } => {
                out.extend_from_slice(b"clang (ver ");
                write_int(out, *min);
                out.push(b' ');
                write_int(out, *max);
                out.push(b')');
            }
            PlayerCommand::Compression(n) => {
                out.extend_from_slice(b"compression ");
                write_int(out, *n);
            }
            PlayerCommand::Done => out.extend_from_slice(b"done"),
        }
        out.push(b')');
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = Vec::with_capacity(32);
        self.encode(&mut v);
        v
    }

    /// Is this one of the body commands of which rcssserver executes one per cycle
    /// (dash, turn, kick, tackle, catch, move)?
    pub fn is_body_command(&self) -> bool {
        matches!(
            self,
            PlayerCommand::Dash { .. }
                | PlayerCommand::DashLegs { .. }
                | PlayerCommand::Turn { .. }
                | PlayerCommand::Kick { .. }
                | PlayerCommand::LongKick { .. }
                | PlayerCommand::Tackle { .. }
                | PlayerCommand::Catch { .. }
                | PlayerCommand::Move { .. }
        )
    }
}
