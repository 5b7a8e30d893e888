//! The monitor (display) protocol, sans-io: what a monitor such as rcssmonitor or
//! soccerwindow2 sends and what it is sent.
//!
//! rcssserver facts (`stadium.cpp` `parseMonitorInit`, `monitor.cpp`,
//! `initsendermonitor.cpp`, `dispsender.cpp`):
//! - a monitor connects with `(dispinit)` (version 1) or `(dispinit version N)` on the
//!   player port; with `max_monitors` > 0 and that many connected it gets
//!   `(error no_more_monitor)`. It is then served from its own port, and first sent
//!   `server_param`, `player_param` and the `player_type`s (every parameter, as in the
//!   log).
//! - every cycle it gets `(playmode T MODE)` when the mode changed, `(team T ...)` when
//!   names or scores changed, and `(show T (pm N) (tm ...) ((b) ...) ...)`; messages
//!   come as `(msg T BOARD "text")`.
//! - `Monitor::parseCommand` always accepts `(dispbye)`, `(dispstart)` (kick-off),
//!   `(dispplayer SIDE UNUM X Y ANGLE)`, `(dispdiscard SIDE UNUM)`,
//!   `(dispfoul X Y SIDE)` (side 0: drop ball), `(dispcard SIDE UNUM yellow|red)` and
//!   `(compression N)`; positions in 1/16 m (`SHOWINFO_SCALE`), sides 1 left, -1
//!   right. Trainer commands (`start`, `change_mode`, `move`, `recover`,
//!   `check_ball`, `change_player_type`) only with `server::coach` or
//!   `server::coach_w_referee`; anything else is `(error illegal_command_form)`.
//!   Only protocol versions 3 and up (text) are served here.

use bridge::TrainerCommand;
use bridge::coach::{MoveObject, TrainerMove};
use bridge::rcg::{MSG_BOARD, Record, TeamInfo};
use bridge::types::{PlayMode, Side};
use compact_str::CompactString;

use super::game;
use crate::sim::World;

/// `SHOWINFO_SCALE`: display units per metre in `dispfoul` / `dispplayer`.
pub const SHOWINFO_SCALE: f64 = 16.0;

/// rcssserver's reply to an unknown or malformed monitor command.
pub const ILLEGAL_COMMAND_FORM: &str = "(error illegal_command_form)";

/// A `(dispinit ...)`: its protocol version, or `None` if the datagram is not one.
pub fn parse_dispinit(data: &[u8]) -> Option<f64> {
    let text = trim(data);
    if text == b"(dispinit)" {
        return Some(1.0);
    }
    let inner = text.strip_prefix(b"(")?.strip_suffix(b")")?;
    let mut it = inner
        .split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty());
    if it.next()? != b"dispinit" || it.next()? != b"version" {
        return None;
    }
    let v = bridge::num::parse_f64(it.next()?)?;
    it.next().is_none().then_some(v)
}

fn trim(data: &[u8]) -> &[u8] {
    let end = data.iter().position(|&b| b == 0).unwrap_or(data.len());
    data[..end].trim_ascii()
}

/// What a monitor asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum MonitorCommand {
    /// `(dispbye)`: disconnect.
    Bye,
    /// `(dispstart)`: `Stadium::kickOff`.
    Start,
    /// `(dispdiscard SIDE UNUM)`.
    Discard { side: Side, unum: u8 },
    /// `(dispfoul X Y SIDE)`: a drop ball at (x, y) for side 0, else a foul by
    /// `side` there (a free kick for the other side).
    Foul { x: f64, y: f64, side: Option<Side> },
    /// `(dispplayer SIDE UNUM X Y ANGLE)`: place a player (angle in degrees).
    Place {
        side: Side,
        unum: u8,
        x: f64,
        y: f64,
        angle: f64,
    },
    /// `(dispcard SIDE UNUM yellow|red)`.
    Card { side: Side, unum: u8, red: bool },
    /// `(compression N)`, 0..=9.
    Compression(u32),
    /// A trainer command (coach modes only).
    Trainer(TrainerCommand),
}

fn side_of(n: i64) -> Option<Option<Side>> {
    match n {
        1 => Some(Some(Side::Left)),
        -1 => Some(Some(Side::Right)),
        0 => Some(None),
        _ => None,
    }
}

/// Parse a monitor datagram. `coach_mode` is `server::coach || server::coach_w_referee`.
/// `Err` is the message to send back (rcssserver's error).
pub fn parse_command(data: &[u8], coach_mode: bool) -> Result<MonitorCommand, &'static str> {
    let text = trim(data);
    let inner = text
        .strip_prefix(b"(")
        .and_then(|t| t.strip_suffix(b")"))
        .ok_or(ILLEGAL_COMMAND_FORM)?;
    let toks: Vec<&[u8]> = inner
        .split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
        .collect();
    let int = |i: usize| -> Result<i64, &'static str> {
        toks.get(i)
            .and_then(|t| bridge::num::parse_i64(t))
            .ok_or(ILLEGAL_COMMAND_FORM)
    };
    let unum = |i: usize| -> Result<u8, &'static str> {
        u8::try_from(int(i)?).map_err(|_| ILLEGAL_COMMAND_FORM)
    };
    let side = |i: usize| -> Result<Side, &'static str> {
        side_of(int(i)?).flatten().ok_or(ILLEGAL_COMMAND_FORM)
    };
    let arity = |n: usize| {
        if toks.len() == n {
            Ok(())
        } else {
            Err(ILLEGAL_COMMAND_FORM)
        }
    };
    match toks.first().copied() {
        Some(b"dispbye") => Ok(MonitorCommand::Bye),
        Some(b"dispstart") => Ok(MonitorCommand::Start),
        Some(b"dispdiscard") => {
            arity(3)?;
            Ok(MonitorCommand::Discard {
                side: side(1)?,
                unum: unum(2)?,
            })
        }
        Some(b"dispfoul") => {
            arity(4)?;
            Ok(MonitorCommand::Foul {
                x: int(1)? as f64 / SHOWINFO_SCALE,
                y: int(2)? as f64 / SHOWINFO_SCALE,
                side: side_of(int(3)?).ok_or(ILLEGAL_COMMAND_FORM)?,
            })
        }
        Some(b"dispplayer") => {
            arity(6)?;
            Ok(MonitorCommand::Place {
                side: side(1)?,
                unum: unum(2)?,
                x: int(3)? as f64 / SHOWINFO_SCALE,
                y: int(4)? as f64 / SHOWINFO_SCALE,
                angle: int(5)? as f64,
            })
        }
        Some(b"dispcard") => {
            arity(4)?;
            let red = match toks[3] {
                b"yellow" => false,
                b"red" => true,
                _ => return Err(ILLEGAL_COMMAND_FORM),
            };
            Ok(MonitorCommand::Card {
                side: side(1)?,
                unum: unum(2)?,
                red,
            })
        }
        Some(b"compression") => {
            arity(2)?;
            let n = int(1)?;
            if !(0..=9).contains(&n) {
                return Err(ILLEGAL_COMMAND_FORM);
            }
            Ok(MonitorCommand::Compression(n as u32))
        }
        Some(_) if coach_mode => match TrainerCommand::decode_all(text) {
            Ok(d) => match d.message.into_iter().next() {
                Some(
                    c @ (TrainerCommand::Start
                    | TrainerCommand::ChangeMode(_)
                    | TrainerCommand::Move(_)
                    | TrainerCommand::Recover
                    | TrainerCommand::CheckBall
                    | TrainerCommand::ChangePlayerType { .. }),
                ) => Ok(MonitorCommand::Trainer(c)),
                _ => Err(ILLEGAL_COMMAND_FORM),
            },
            Err(e) => Err(match e.kind {
                bridge::ErrorKind::IllegalMode(_) => "(error illegal_mode)",
                bridge::ErrorKind::IllegalObject => "(error illegal_object_form)",
                _ => ILLEGAL_COMMAND_FORM,
            }),
        },
        _ => Err(ILLEGAL_COMMAND_FORM),
    }
}

/// The trainer commands that carry out a monitor command on the core, given the team
/// names (`dispplayer` moves a player by team name). `Start`, `Place` and `Foul` map to
/// `start`, `move` and `move` + `change_mode`; the others have no trainer form.
pub fn as_trainer_commands(cmd: &MonitorCommand, names: [Option<&str>; 2]) -> Vec<TrainerCommand> {
    match cmd {
        MonitorCommand::Start => vec![TrainerCommand::Start],
        MonitorCommand::Place {
            side,
            unum,
            x,
            y,
            angle,
        } => {
            let name = match side {
                Side::Left => names[0],
                Side::Right => names[1],
            };
            match name {
                Some(team) => vec![TrainerCommand::Move(TrainerMove {
                    object: MoveObject::Player {
                        team: CompactString::from(team),
                        unum: *unum,
                    },
                    x: *x,
                    y: *y,
                    dir: Some(*angle),
                    vel: Some((0.0, 0.0)),
                })],
                None => Vec::new(),
            }
        }
        MonitorCommand::Foul { x, y, side } => {
            let mode = match side {
                None => PlayMode::DropBall,
                Some(Side::Left) => PlayMode::FreeKickR,
                Some(Side::Right) => PlayMode::FreeKickL,
            };
            vec![
                TrainerCommand::Move(TrainerMove {
                    object: MoveObject::Ball,
                    x: *x,
                    y: *y,
                    dir: None,
                    vel: None,
                }),
                TrainerCommand::ChangeMode(mode),
            ]
        }
        MonitorCommand::Trainer(c) => vec![c.clone()],
        _ => Vec::new(),
    }
}

/// `(msg T BOARD "text")`.
pub fn msg_line(time: u32, text: &str) -> Vec<u8> {
    let mut out = Vec::new();
    Record::Msg {
        time,
        board: MSG_BOARD,
        text: text.to_string(),
    }
    .encode(&mut out);
    out
}

/// What one monitor was sent last (each monitor gets play mode and team lines when
/// they change for it).
#[derive(Debug, Clone, Default)]
pub struct MonitorView {
    last_mode: Option<PlayMode>,
    last_team: Option<TeamInfo>,
}

impl MonitorView {
    /// The parameter lines a new monitor is sent (`Monitor::sendInit`).
    pub fn init_lines(w: &World) -> Vec<Vec<u8>> {
        game::header(w)
            .into_iter()
            .skip(1)
            .map(|r| {
                let mut v = Vec::new();
                r.encode(&mut v);
                v
            })
            .collect()
    }

    /// This cycle's lines (`Stadium::sendDisp`: play mode, score, show).
    pub fn cycle_lines(&mut self, w: &World, out: &mut Vec<Vec<u8>>) {
        let time = w.time();
        if self.last_mode != Some(w.play_mode()) {
            self.last_mode = Some(w.play_mode());
            let mut v = Vec::new();
            Record::PlayMode {
                time,
                mode: w.play_mode(),
            }
            .encode(&mut v);
            out.push(v);
        }
        let team = game::team_info(w);
        if self.last_team.as_ref() != Some(&team) {
            let mut v = Vec::new();
            Record::Team {
                time,
                team: team.clone(),
            }
            .encode(&mut v);
            out.push(v);
            self.last_team = Some(team);
        }
        let mut v = Vec::new();
        game::monitor_show(w).encode(&mut v);
        out.push(v);
    }
}
