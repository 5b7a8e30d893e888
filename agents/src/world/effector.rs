//! The effector: the commands of one cycle, with rcssserver's one-body-command rule
//! enforced by type (librcsc's `ActionEffector`).
//!
//! rcssserver executes at most one of dash/turn/kick/tackle/catch/move per cycle and one
//! turn_neck (`Player::M_command_done`, `M_turn_neck_done`); a second one is silently
//! dropped. [`Commands`] refuses the second instead, so the agent always knows which one
//! the server will run. After sending, the world is told ([`super::WorldState::commands_sent`])
//! so it can predict the next cycle.

use bridge::PlayerCommand;
use bridge::command::{SayForm, TeamSel};
use bridge::types::ViewWidth;

use super::geom::Vec2;

/// The one body command of a cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BodyCommand {
    /// `(dash power dir)`: `dir` degrees relative to the body (rcssserver 19's
    /// omnidirectional dash).
    Dash { power: f64, dir: f64 },
    /// `(turn moment)`: degrees; the body turns `moment / (1 + inertia_moment * speed)`.
    Turn { moment: f64 },
    /// `(kick power dir)`: `dir` relative to the body.
    Kick { power: f64, dir: f64 },
    /// `(tackle power_or_dir [foul])`.
    Tackle { power_or_dir: f64, foul: bool },
    /// `(catch dir)`: goalie, `dir` relative to the body.
    Catch { dir: f64 },
    /// `(move x y)`: in the player's own ("ours") frame, as on the wire (rcssserver
    /// mirrors it for the right team).
    Move { x: f64, y: f64 },
}

impl BodyCommand {
    /// A move to the absolute point `p` for a player of `side` (converted to the ours
    /// frame of the wire: rcssserver mirrors the right team's moves).
    pub fn move_to(side: Option<bridge::types::Side>, p: Vec2) -> BodyCommand {
        let s = side.map_or(1.0, |s| s.sign());
        BodyCommand::Move {
            x: p.x * s,
            y: p.y * s,
        }
    }

    /// The wire command.
    pub fn to_player_command(&self) -> PlayerCommand {
        match *self {
            BodyCommand::Dash { power, dir } => PlayerCommand::Dash {
                power,
                dir: (dir != 0.0).then_some(dir),
            },
            BodyCommand::Turn { moment } => PlayerCommand::Turn { moment },
            BodyCommand::Kick { power, dir } => PlayerCommand::Kick { power, dir },
            BodyCommand::Tackle { power_or_dir, foul } => PlayerCommand::Tackle {
                power_or_dir,
                foul: foul.then_some(true),
            },
            BodyCommand::Catch { dir } => PlayerCommand::Catch { dir },
            BodyCommand::Move { x, y } => PlayerCommand::Move { x, y },
        }
    }

    /// All numbers finite (a command with NaN would be an `illegal_command_form`).
    pub fn is_finite(&self) -> bool {
        match *self {
            BodyCommand::Dash { power, dir } | BodyCommand::Kick { power, dir } => {
                power.is_finite() && dir.is_finite()
            }
            BodyCommand::Turn { moment } => moment.is_finite(),
            BodyCommand::Tackle { power_or_dir, .. } => power_or_dir.is_finite(),
            BodyCommand::Catch { dir } => dir.is_finite(),
            BodyCommand::Move { x, y } => x.is_finite() && y.is_finite(),
        }
    }
}

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EffectorError {
    #[error("a body command is already set for this cycle")]
    BodyAlreadySet,
    #[error("a turn_neck is already set for this cycle")]
    NeckAlreadySet,
    #[error("a say is already set for this cycle")]
    SayAlreadySet,
    #[error("a command value is not finite")]
    NotFinite,
}

/// The commands of one cycle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Commands {
    body: Option<BodyCommand>,
    turn_neck: Option<f64>,
    view: Option<ViewWidth>,
    say: Option<String>,
    point_to: Option<Option<(f64, f64)>>,
    attention_to: Option<Option<u8>>,
}

impl Commands {
    pub fn new() -> Commands {
        Commands::default()
    }

    /// Set the body command; a second one in the same cycle is refused.
    pub fn set_body(&mut self, cmd: BodyCommand) -> Result<(), EffectorError> {
        if !cmd.is_finite() {
            return Err(EffectorError::NotFinite);
        }
        if self.body.is_some() {
            return Err(EffectorError::BodyAlreadySet);
        }
        self.body = Some(cmd);
        Ok(())
    }

    /// Set the body command, replacing one already set (an explicit override).
    pub fn replace_body(&mut self, cmd: BodyCommand) -> Result<(), EffectorError> {
        if !cmd.is_finite() {
            return Err(EffectorError::NotFinite);
        }
        self.body = Some(cmd);
        Ok(())
    }

    /// `(turn_neck angle)`: the moment (degrees, relative to the current neck).
    pub fn set_turn_neck(&mut self, moment: f64) -> Result<(), EffectorError> {
        if !moment.is_finite() {
            return Err(EffectorError::NotFinite);
        }
        if self.turn_neck.is_some() {
            return Err(EffectorError::NeckAlreadySet);
        }
        self.turn_neck = Some(moment);
        Ok(())
    }

    /// `(change_view width)` (the last one set wins).
    pub fn set_view(&mut self, width: ViewWidth) {
        self.view = Some(width);
    }

    /// `(say "msg")`. The length limit (`say_msg_size`) and the alphabet are the team
    /// layer's (its say codec).
    pub fn set_say(&mut self, msg: impl Into<String>) -> Result<(), EffectorError> {
        if self.say.is_some() {
            return Err(EffectorError::SayAlreadySet);
        }
        self.say = Some(msg.into());
        Ok(())
    }

    /// `(pointto dist dir)` or `(pointto off)` with `None`.
    pub fn set_point_to(&mut self, target: Option<(f64, f64)>) {
        self.point_to = Some(target);
    }

    /// `(attentionto our unum)` or `(attentionto off)` with `None`.
    pub fn set_attention_to(&mut self, unum: Option<u8>) {
        self.attention_to = Some(unum);
    }

    pub fn body(&self) -> Option<&BodyCommand> {
        self.body.as_ref()
    }
    pub fn turn_neck(&self) -> Option<f64> {
        self.turn_neck
    }
    pub fn view(&self) -> Option<ViewWidth> {
        self.view
    }
    pub fn say(&self) -> Option<&str> {
        self.say.as_deref()
    }

    /// Nothing set.
    pub fn is_empty(&self) -> bool {
        *self == Commands::default()
    }

    /// The wire commands, body first (rcssserver handles them in datagram order).
    pub fn to_player_commands(&self) -> Vec<PlayerCommand> {
        let mut out = Vec::with_capacity(4);
        if let Some(b) = &self.body {
            out.push(b.to_player_command());
        }
        if let Some(a) = self.turn_neck {
            out.push(PlayerCommand::TurnNeck { angle: a });
        }
        if let Some(w) = self.view {
            out.push(PlayerCommand::ChangeView {
                width: w,
                quality: None,
            });
        }
        if let Some(s) = &self.say {
            out.push(PlayerCommand::Say {
                msg: s.clone(),
                form: SayForm::Quoted,
            });
        }
        if let Some(p) = self.point_to {
            out.push(PlayerCommand::PointTo(p));
        }
        if let Some(a) = self.attention_to {
            out.push(PlayerCommand::AttentionTo(
                a.map(|u| (TeamSel::Our, i64::from(u))),
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_body_command_per_cycle() {
        let mut c = Commands::new();
        assert!(c.is_empty());
        c.set_body(BodyCommand::Turn { moment: 30.0 }).unwrap();
        assert_eq!(
            c.set_body(BodyCommand::Dash {
                power: 100.0,
                dir: 0.0
            }),
            Err(EffectorError::BodyAlreadySet)
        );
        assert_eq!(c.body(), Some(&BodyCommand::Turn { moment: 30.0 }));
        c.replace_body(BodyCommand::Kick {
            power: 50.0,
            dir: 0.0,
        })
        .unwrap();
        c.set_turn_neck(20.0).unwrap();
        assert_eq!(c.set_turn_neck(10.0), Err(EffectorError::NeckAlreadySet));
        assert_eq!(
            c.set_body(BodyCommand::Turn { moment: f64::NAN }),
            Err(EffectorError::NotFinite)
        );
        c.set_view(ViewWidth::Narrow);
        let cmds = c.to_player_commands();
        assert_eq!(cmds.len(), 3);
        assert_eq!(
            cmds[0],
            PlayerCommand::Kick {
                power: 50.0,
                dir: 0.0
            }
        );
        let mut out = Vec::new();
        for x in &cmds {
            x.encode(&mut out);
        }
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("(kick 50 0)(turn_neck 20)"), "{text}");
    }
}
