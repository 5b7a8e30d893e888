//! Trainer (offline coach) and online-coach commands that change the game
//! (rcssserver coach.cpp `Coach::parse_command`, `OnlineCoach::change_player_type(s)`).

use bridge::coach::{MoveObject, TrainerMove};
use bridge::server_msg::{Code, OkReply, ServerMessage};
use bridge::types::{PlayMode, Side};
use bridge::{CoachCommand, TrainerCommand};
use compact_str::CompactString;

use super::geom::{Vec2, bound, deg2rad};
use super::object::PlayerId;
use super::params::MAX_PLAYER;
use super::world::{World, side_index};

/// The largest coordinate or velocity component a trainer move may set (metres,
/// metres per cycle).
const TRAINER_LIMIT: f64 = 1.0e6;

fn warning(code: &str) -> ServerMessage {
    ServerMessage::Warning(Code::new(code))
}

fn error(code: &str) -> ServerMessage {
    ServerMessage::Error(Code::new(code))
}

impl World {
    /// Apply a trainer command now; returns rcssserver's reply. Commands that only the
    /// front end can answer (`look`, `team_names`, `check_ball`, `say`, `ear`, `eye`,
    /// `init`, `compression`, `done`, `bye`) return `None` and change nothing.
    pub fn apply_trainer_command(&mut self, cmd: &TrainerCommand) -> Option<ServerMessage> {
        match cmd {
            TrainerCommand::Start => {
                self.kick_off();
                Some(ServerMessage::Ok(OkReply::Start))
            }
            TrainerCommand::ChangeMode(pm) => {
                self.change_play_mode(*pm);
                Some(ServerMessage::Ok(OkReply::ChangeMode))
            }
            TrainerCommand::Move(m) => Some(self.trainer_move(m)),
            TrainerCommand::Recover => {
                self.recover_players();
                Some(ServerMessage::Ok(OkReply::Recover))
            }
            TrainerCommand::ChangePlayerType {
                team,
                unum,
                type_id,
            } => Some(self.trainer_change_player_type(team, *unum, *type_id)),
            _ => None,
        }
    }

    /// `Coach::parse_move`.
    fn trainer_move(&mut self, m: &TrainerMove) -> ServerMessage {
        let finite = m.x.is_finite()
            && m.y.is_finite()
            && m.dir.is_none_or(f64::is_finite)
            && m.vel.is_none_or(|(a, b)| a.is_finite() && b.is_finite());
        if !finite {
            return error(Code::ILLEGAL_OBJECT_FORM);
        }
        // rcssserver takes any number here; magnitudes whose squares overflow would turn
        // the whole world into infinities and NaN, so they are bounded (a deliberate
        // difference for absurd inputs only).
        let b = |v: f64| v.clamp(-TRAINER_LIMIT, TRAINER_LIMIT);
        let pos = Vec2::new(b(m.x), b(m.y));
        let m = &TrainerMove {
            object: m.object.clone(),
            x: pos.x,
            y: pos.y,
            dir: m.dir,
            vel: m.vel.map(|(x, y)| (b(x), b(y))),
        };
        match &m.object {
            MoveObject::Ball => {
                self.clear_ball_catcher();
                let vel = m.vel.map_or(Vec2::ZERO, |(x, y)| Vec2::new(x, y));
                self.move_ball(pos, vel);
            }
            MoveObject::Player { team, unum } => {
                if *unum < 1 || usize::from(*unum) > MAX_PLAYER {
                    return error(Code::ILLEGAL_OBJECT_FORM);
                }
                let side = if self.teams[0].name.as_deref() == Some(team.as_str()) {
                    Some(Side::Left)
                } else if self.teams[1].name.as_deref() == Some(team.as_str()) {
                    Some(Side::Right)
                } else {
                    None
                };
                let sp = &self.params.server;
                let dir = m.dir.map(|d| deg2rad(bound(sp.minmoment, d, sp.maxmoment)));
                let vel = m.vel.map(|(x, y)| Vec2::new(x, y));
                if let Some(id) = side.and_then(|s| self.find_player(s, *unum)) {
                    self.move_player(id, pos, dir, vel);
                }
            }
        }
        ServerMessage::Ok(OkReply::Move)
    }

    fn team_by_name(&self, name: &str) -> Option<Side> {
        // rcssserver checks the left name, then lets the right one override.
        let mut side = None;
        if self.teams[0].name.as_deref() == Some(name) {
            side = Some(Side::Left);
        }
        if self.teams[1].name.as_deref() == Some(name) {
            side = Some(Side::Right);
        }
        side
    }

    /// The member of `side` with `unum` among those that joined (`Team::player(i)` for
    /// `i < size`).
    fn team_member(&self, side: Side, unum: u8) -> Option<PlayerId> {
        let ti = side_index(side);
        let base = ti * MAX_PLAYER;
        (0..self.teams[ti].size)
            .map(|i| PlayerId((base + i) as u8))
            .find(|id| self.players[id.index()].unum == unum)
    }

    /// `Coach::change_player_type` (trainer): no limits on types or substitutions.
    fn trainer_change_player_type(
        &mut self,
        team: &CompactString,
        unum: u8,
        type_id: i32,
    ) -> ServerMessage {
        let Some(side) = self.team_by_name(team) else {
            return warning("no_team_found");
        };
        if type_id < 0 || type_id >= self.player_types.len() as i32 {
            return error("out_of_range_player_type");
        }
        let Some(id) = self.team_member(side, unum) else {
            return warning("no_such_player");
        };
        self.substitute(id, type_id);
        ServerMessage::Ok(OkReply::ChangePlayerType {
            team: Some(team.clone()),
            unum,
            type_id,
        })
    }

    /// Apply an online coach's command; returns the replies (one per substitution for
    /// `change_player_types`). Commands that are the front end's (`look`, `say`, `eye`,
    /// ...) give none.
    pub fn apply_coach_command(&mut self, side: Side, cmd: &CoachCommand) -> Vec<ServerMessage> {
        match cmd {
            CoachCommand::ChangePlayerType { unum, type_id } => {
                vec![self.coach_change_player_type(side, *unum, *type_id)]
            }
            CoachCommand::ChangePlayerTypes(list) => self.coach_change_player_types(side, list),
            _ => Vec::new(),
        }
    }

    /// `OnlineCoach::change_player_type`.
    fn coach_change_player_type(&mut self, side: Side, unum: u8, type_id: i32) -> ServerMessage {
        let pp = &self.params.player;
        if self.play_mode == PlayMode::PlayOn {
            return warning("cannot_sub_while_playon");
        }
        if self.params.server.half_time >= 0
            && i64::from(self.time) >= self.params.maximum_time_cycles()
        {
            return warning("cannot_sub_while_penalty_shootouts");
        }
        let team = &self.teams[side_index(side)];
        if team.subs_count >= pp.subs_max {
            return warning("no_subs_left");
        }
        if type_id < 0 || type_id >= self.player_types.len() as i32 {
            return error("out_of_range_player_type");
        }
        let used = team.ptype_used_count(type_id);
        let mult_default = type_id == 0 && pp.allow_mult_default_type;
        if used > 0 && !mult_default && used >= pp.pt_max {
            return warning("no_left_of_that_type");
        }
        let Some(id) = self.team_member(side, unum) else {
            return warning("no_such_player");
        };
        if !mult_default && team.ptype_count(type_id) >= pp.pt_max {
            let p = &self.players[id.index()];
            if !(p.substituted && p.type_id == type_id) {
                return warning("max_of_that_type_on_field");
            }
        }
        self.substitute(id, type_id);
        ServerMessage::Ok(OkReply::ChangePlayerType {
            team: None,
            unum,
            type_id,
        })
    }

    /// `OnlineCoach::change_player_types` (before the first kick-off only).
    fn coach_change_player_types(&mut self, side: Side, list: &[(u8, i32)]) -> Vec<ServerMessage> {
        let params = std::sync::Arc::clone(&self.params);
        let pp = &params.player;
        if self.time > 0 {
            return vec![warning("only_before_kick_off")];
        }
        if self.params.server.half_time >= 0
            && i64::from(self.time) >= self.params.maximum_time_cycles()
        {
            return vec![warning("no_subs_left")];
        }
        let ti = side_index(side);
        if self.teams[ti].subs_count >= pp.subs_max {
            return vec![warning("no_subs_left")];
        }
        if list.is_empty() {
            return vec![error(Code::ILLEGAL_COMMAND_FORM)];
        }
        let n_types = self.player_types.len() as i32;
        // the command's assignment, by player (std::map keeps the first of duplicates)
        let mut command: Vec<(PlayerId, i32)> = Vec::new();
        for &(unum, type_id) in list {
            if type_id < 0 || type_id >= n_types {
                return vec![error("out_of_range_player_type")];
            }
            let Some(id) = self
                .team_member(side, unum)
                .filter(|id| self.players[id.index()].enabled)
            else {
                return vec![error("no_such_player")];
            };
            if self.players[id.index()].goalie && type_id != 0 {
                return vec![warning("cannot_change_goalie")];
            }
            if !command.iter().any(|(p, _)| *p == id) {
                command.push((id, type_id));
            }
        }
        command.sort_by_key(|(id, _)| *id);
        // the resulting assignment of the whole team
        let mut count = vec![0i32; n_types as usize];
        let base = ti * MAX_PLAYER;
        for i in 0..self.teams[ti].size {
            let id = PlayerId((base + i) as u8);
            let t = command
                .iter()
                .find(|(p, _)| *p == id)
                .map_or(self.players[id.index()].type_id, |(_, t)| *t);
            if let Some(c) = usize::try_from(t).ok().and_then(|t| count.get_mut(t)) {
                *c += 1;
            }
        }
        for (t, &c) in count.iter().enumerate() {
            if t == 0 && pp.allow_mult_default_type {
                continue;
            }
            if c > pp.pt_max {
                return vec![warning(&format!("max_of_type_{t}_on_field"))];
            }
        }
        let mut replies = Vec::new();
        for (id, type_id) in command {
            if self.teams[ti].subs_count >= pp.subs_max {
                replies.push(warning("no_subs_left"));
                return replies;
            }
            self.substitute(id, type_id);
            replies.push(ServerMessage::Ok(OkReply::ChangePlayerType {
                team: None,
                unum: self.players[id.index()].unum,
                type_id,
            }));
        }
        replies
    }
}
