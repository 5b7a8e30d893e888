//! A small kinematic world that implements [`Engine`] while `server::sim::World` is
//! being written: players join, move, turn, turn their necks, dash and kick; the ball
//! rolls with `ball_decay`; the trainer places objects and changes play modes; goals,
//! halves, `time_over` and auto mode follow rcssserver's rules in their simplest form.
//! No noise, no stamina model beyond the counters, no collisions, no offside: the
//! real core replaces all of it behind the same trait.

use bridge::body::{Collision, Focus, Foul};
use bridge::coach::MoveObject;
use bridge::params::{PlayerParams, PlayerType, ServerParams};
use bridge::server_msg::{Code, OkReply};
use bridge::types::{PlayMode, RefereeMsg, Side, ViewQuality, ViewWidth};
use bridge::{CoachCommand, PlayerCommand, ServerMessage, TrainerCommand};
use compact_str::CompactString;

use super::engine::{Engine, EngineEvent, PlayerView};
use crate::percept::Vec2;
use crate::percept::body::{BodyState, Counts};
use crate::percept::geom::{deg2rad, normalize_angle};
use crate::percept::see::{Body, SeenPlayer};

#[derive(Debug, Clone)]
struct P {
    side: Side,
    unum: u8,
    goalie: bool,
    enabled: bool,
    pos: Vec2,
    vel: Vec2,
    accel: Vec2,
    body: f64,
    neck: f64,
    type_id: i32,
    view_width: ViewWidth,
    view_quality: ViewQuality,
    counts: Counts,
    body_done: bool,
    neck_done: bool,
    kicked: bool,
    stamina: f64,
    arm_target: Option<Vec2>,
    arm_expires: u32,
    arm_movable: u32,
    focus: Focus,
    focus_dist: f64,
    focus_dir: f64,
    moves_since_catch: i32,
}

/// The stand-in world.
#[derive(Debug, Clone)]
pub struct StandIn {
    sp: ServerParams,
    pp: PlayerParams,
    types: Vec<PlayerType>,
    teams: [Option<CompactString>; 2],
    players: Vec<P>,
    ball: Body,
    ball_accel: Vec2,
    time: u32,
    stoppage: u32,
    mode: PlayMode,
    mode_timer: u32,
    score: (u32, u32),
    half: u32,
    events: Vec<EngineEvent>,
    over: bool,
}

fn idx(s: Side) -> usize {
    match s {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl StandIn {
    pub fn new(sp: ServerParams, pp: PlayerParams) -> StandIn {
        let n = pp.player_types.clamp(1, 64);
        let types = (0..n)
            .map(|id| PlayerType {
                id,
                traits: Default::default(),
            })
            .collect();
        StandIn {
            sp,
            pp,
            types,
            teams: [None, None],
            players: Vec::new(),
            ball: Body::default(),
            ball_accel: Vec2::ZERO,
            time: 0,
            stoppage: 0,
            mode: PlayMode::BeforeKickOff,
            mode_timer: 0,
            score: (0, 0),
            half: 1,
            events: Vec::new(),
            over: false,
        }
    }

    fn half_cycles(&self) -> u32 {
        let cyc = i64::from(self.sp.half_time) * 1000 / i64::from(self.sp.simulator_step.max(1));
        cyc.max(1) as u32
    }

    fn find(&mut self, side: Side, unum: u8) -> Option<&mut P> {
        self.players
            .iter_mut()
            .find(|p| p.side == side && p.unum == unum)
    }

    fn change_mode(&mut self, pm: PlayMode) {
        self.mode = pm;
        self.mode_timer = 0;
        self.events.push(EngineEvent::Referee {
            time: self.time,
            msg: RefereeMsg::PlayMode(pm),
        });
    }

    fn say(&mut self, msg: RefereeMsg) {
        self.events.push(EngineEvent::Referee {
            time: self.time,
            msg,
        });
    }

    fn kick_off(&mut self, side: Side) {
        self.ball = Body::default();
        self.change_mode(match side {
            Side::Left => PlayMode::KickOffL,
            Side::Right => PlayMode::KickOffR,
        });
    }

    fn connected(&self, side: Side) -> usize {
        self.players
            .iter()
            .filter(|p| p.enabled && p.side == side)
            .count()
    }

    fn referee(&mut self) {
        let b = self.ball.pos;
        if matches!(self.mode, PlayMode::PlayOn) && b.x.abs() > 52.5 + 0.085 {
            if b.y.abs() < self.sp.goal_width * 0.5 {
                let side = if b.x > 0.0 { Side::Left } else { Side::Right };
                let score = match side {
                    Side::Left => {
                        self.score.0 += 1;
                        self.score.0
                    }
                    Side::Right => {
                        self.score.1 += 1;
                        self.score.1
                    }
                };
                self.say(RefereeMsg::Goal { side, score });
                self.mode = match side {
                    Side::Left => PlayMode::AfterGoalL,
                    Side::Right => PlayMode::AfterGoalR,
                };
                self.mode_timer = 0;
            } else {
                self.ball.pos = Vec2::new(b.x.clamp(-52.5, 52.5), b.y.clamp(-34.0, 34.0));
                self.ball.vel = Vec2::ZERO;
                self.change_mode(PlayMode::DropBall);
                self.change_mode(PlayMode::PlayOn);
            }
        } else if matches!(self.mode, PlayMode::PlayOn) && b.y.abs() > 34.0 + 0.085 {
            self.ball.pos = Vec2::new(b.x.clamp(-52.5, 52.5), b.y.clamp(-34.0, 34.0));
            self.ball.vel = Vec2::ZERO;
            self.change_mode(PlayMode::DropBall);
            self.change_mode(PlayMode::PlayOn);
        }
        match self.mode {
            PlayMode::AfterGoalL | PlayMode::AfterGoalR if self.mode_timer >= 50 => {
                let other = if self.mode == PlayMode::AfterGoalL {
                    Side::Right
                } else {
                    Side::Left
                };
                self.kick_off(other);
            }
            _ => {}
        }
    }

    fn auto_mode(&mut self) {
        if !self.sp.auto_mode {
            return;
        }
        let l = self.connected(Side::Left);
        let r = self.connected(Side::Right);
        if self.mode == PlayMode::BeforeKickOff && self.time == 0 {
            let wait_cycles = (i64::from(self.sp.connect_wait)).max(0) as u32;
            if (l == 11 && r == 11) || (l > 0 && r > 0 && self.stoppage >= wait_cycles) {
                self.kick_off(Side::Left);
            }
        } else if self.mode == PlayMode::BeforeKickOff
            && self.mode_timer >= self.sp.kick_off_wait.max(0) as u32
            && self.half > 1
        {
            let side = if self.half.is_multiple_of(2) {
                Side::Right
            } else {
                Side::Left
            };
            self.kick_off(side);
        }
    }
}

impl Engine for StandIn {
    fn server_params(&self) -> &ServerParams {
        &self.sp
    }
    fn player_params(&self) -> &PlayerParams {
        &self.pp
    }
    fn player_types(&self) -> &[PlayerType] {
        &self.types
    }
    fn time(&self) -> u32 {
        self.time
    }
    fn play_mode(&self) -> PlayMode {
        self.mode
    }
    fn score(&self) -> (u32, u32) {
        self.score
    }
    fn team_name(&self, side: Side) -> Option<&str> {
        self.teams[idx(side)].as_deref()
    }

    fn add_player(
        &mut self,
        team: &str,
        _version: u32,
        goalie: bool,
    ) -> Result<(Side, u8), String> {
        let side = if self.teams[0].as_deref() == Some(team) {
            Side::Left
        } else if self.teams[1].as_deref() == Some(team) {
            Side::Right
        } else if self.teams[0].is_none() {
            self.teams[0] = Some(team.into());
            Side::Left
        } else if self.teams[1].is_none() {
            self.teams[1] = Some(team.into());
            Side::Right
        } else {
            return Err(Code::NO_MORE_TEAM_OR_PLAYER_OR_GOALIE.into());
        };
        let taken: Vec<u8> = self
            .players
            .iter()
            .filter(|p| p.side == side)
            .map(|p| p.unum)
            .collect();
        if goalie
            && self
                .players
                .iter()
                .any(|p| p.side == side && p.goalie && p.enabled)
        {
            return Err(Code::NO_MORE_TEAM_OR_PLAYER_OR_GOALIE.into());
        }
        let Some(unum) = (1..=11u8).find(|u| !taken.contains(u)) else {
            return Err(Code::NO_MORE_TEAM_OR_PLAYER_OR_GOALIE.into());
        };
        let sign = side.sign();
        self.players.push(P {
            side,
            unum,
            goalie,
            enabled: true,
            pos: Vec2::new(-(f64::from(unum) * 3.0 * sign), -37.0),
            vel: Vec2::ZERO,
            accel: Vec2::ZERO,
            body: 0.0,
            neck: 0.0,
            type_id: 0,
            view_width: ViewWidth::Normal,
            view_quality: ViewQuality::High,
            counts: Counts::default(),
            body_done: false,
            neck_done: false,
            kicked: false,
            stamina: self.sp.stamina_max,
            arm_target: None,
            arm_expires: 0,
            arm_movable: 0,
            focus: Focus::default(),
            focus_dist: 0.0,
            focus_dir: 0.0,
            moves_since_catch: 0,
        });
        Ok((side, unum))
    }

    fn reconnect_player(&mut self, team: &str, unum: u8) -> Result<(Side, u8), String> {
        let side = match (self.teams[0].as_deref(), self.teams[1].as_deref()) {
            (Some(t), _) if t == team => Side::Left,
            (_, Some(t)) if t == team => Side::Right,
            _ => return Err(Code::NO_SUCH_TEAM_OR_ALREADY_HAVE_COACH.replace("coach", "player")),
        };
        match self.find(side, unum) {
            Some(p) if !p.enabled => {
                p.enabled = true;
                Ok((side, unum))
            }
            _ => Err("no_such_team_or_player".into()),
        }
    }

    fn disconnect_player(&mut self, side: Side, unum: u8) {
        if let Some(p) = self.find(side, unum) {
            p.enabled = false;
        }
    }

    fn player_command(
        &mut self,
        side: Side,
        unum: u8,
        cmd: &PlayerCommand,
    ) -> Option<ServerMessage> {
        let mode = self.mode;
        let ball = self.ball;
        let sp = self.sp.clone();
        let mut kick_accel = None;
        let mut kicked_off = false;
        let p = self.find(side, unum)?;
        let body_cmd = cmd.is_body_command();
        if body_cmd && p.body_done {
            return None;
        }
        let reply = match cmd {
            PlayerCommand::Turn { moment } => {
                let m = moment.clamp(sp.minmoment, sp.maxmoment);
                p.body =
                    normalize_angle(p.body + deg2rad(m) / (1.0 + sp.inertia_moment * p.vel.r()));
                p.counts.turn += 1;
                None
            }
            PlayerCommand::TurnNeck { angle } => {
                if p.neck_done {
                    return None;
                }
                p.neck_done = true;
                let a = angle.clamp(sp.minneckmoment, sp.maxneckmoment);
                p.neck =
                    (p.neck + deg2rad(a)).clamp(deg2rad(sp.minneckang), deg2rad(sp.maxneckang));
                p.counts.turn_neck += 1;
                None
            }
            PlayerCommand::Dash { power, dir } => {
                let pw = power.clamp(sp.min_dash_power, sp.max_dash_power);
                let d = deg2rad(
                    dir.unwrap_or(0.0)
                        .clamp(sp.min_dash_angle, sp.max_dash_angle),
                );
                p.accel = Vec2::polar(pw * sp.dash_power_rate, p.body + d);
                p.counts.dash += 1;
                None
            }
            PlayerCommand::DashLegs { left, right } => {
                let pw = (left.power + right.power) * 0.5;
                p.accel = Vec2::polar(pw.clamp(0.0, 100.0) * sp.dash_power_rate, p.body);
                p.counts.dash += 1;
                None
            }
            PlayerCommand::Kick { power, dir } | PlayerCommand::LongKick { power, dir } => {
                p.kicked = true;
                let d = ball.pos.dist(p.pos);
                let margin = sp.player_size + sp.ball_size + sp.kickable_margin;
                if d <= margin {
                    p.counts.kick += 1;
                    let pw = power.clamp(sp.minpower, sp.maxpower);
                    let dir_rad = p.body + deg2rad(dir.clamp(sp.minmoment, sp.maxmoment));
                    let rate = sp.kick_power_rate
                        * (1.0
                            - 0.25 * (d - sp.player_size - sp.ball_size).max(0.0)
                                / sp.kickable_margin);
                    kick_accel = Some(Vec2::polar(pw * rate, dir_rad));
                    kicked_off = matches!(mode, PlayMode::KickOffL | PlayMode::KickOffR);
                }
                None
            }
            PlayerCommand::Move { x, y } => {
                let allowed =
                    matches!(
                        mode,
                        PlayMode::BeforeKickOff | PlayMode::AfterGoalL | PlayMode::AfterGoalR
                    ) || (p.goalie && p.moves_since_catch >= 0 && mode != PlayMode::PlayOn);
                if !allowed {
                    return None;
                }
                if p.goalie
                    && !matches!(
                        mode,
                        PlayMode::BeforeKickOff | PlayMode::AfterGoalL | PlayMode::AfterGoalR
                    )
                {
                    if p.moves_since_catch >= sp.goalie_max_moves {
                        return Some(ServerMessage::Error(Code::new(Code::TOO_MANY_MOVES)));
                    }
                    p.moves_since_catch += 1;
                }
                let s = p.side.sign();
                let mut warn = None;
                let (mut mx, my) = (x.clamp(-57.5, 57.5), y.clamp(-39.0, 39.0));
                if mx > 0.0 {
                    mx = -mx;
                    warn = Some(ServerMessage::Warning(Code::new(
                        Code::MOVING_TO_OPPONENT_FIELD,
                    )));
                }
                p.pos = Vec2::new(mx * s, my * s);
                p.vel = Vec2::ZERO;
                p.counts.r#move += 1;
                warn
            }
            PlayerCommand::Tackle { .. } => {
                p.counts.tackle += 1;
                None
            }
            PlayerCommand::Catch { .. } => {
                if p.goalie {
                    p.counts.catch += 1;
                }
                None
            }
            PlayerCommand::ChangeView { width, quality } => {
                p.view_width = *width;
                p.view_quality = quality.unwrap_or(ViewQuality::High);
                p.counts.change_view += 1;
                None
            }
            PlayerCommand::Say { .. } => {
                p.counts.say += 1;
                None
            }
            PlayerCommand::PointTo(t) => {
                match t {
                    Some((dist, dir)) => {
                        if p.arm_movable == 0 {
                            p.arm_target = Some(
                                p.pos
                                    .plus(Vec2::polar(*dist, p.body + p.neck + deg2rad(*dir))),
                            );
                            p.arm_expires = sp.point_to_duration.max(0) as u32;
                            p.arm_movable = sp.point_to_ban.max(0) as u32;
                            p.counts.pointto += 1;
                        }
                    }
                    None => p.arm_expires = 0,
                }
                None
            }
            PlayerCommand::AttentionTo(t) => {
                p.focus.count += 1;
                p.focus.target = t.as_ref().and_then(|(team, u)| {
                    let s = match team {
                        bridge::command::TeamSel::Our => p.side,
                        bridge::command::TeamSel::Opp => p.side.opposite(),
                        bridge::command::TeamSel::Left => Side::Left,
                        bridge::command::TeamSel::Right => Side::Right,
                        bridge::command::TeamSel::Name(_) => p.side,
                    };
                    u8::try_from(*u).ok().map(|u| (s, u))
                });
                None
            }
            PlayerCommand::ChangeFocus { dist, dir } => {
                p.focus_dist = (p.focus_dist + dist).clamp(0.0, 40.0);
                p.focus_dir = normalize_angle(p.focus_dir + deg2rad(*dir));
                p.counts.change_focus += 1;
                None
            }
            _ => None,
        };
        if body_cmd {
            p.body_done = true;
        }
        if let Some(a) = kick_accel {
            self.ball_accel = a;
        }
        if kicked_off {
            self.change_mode(PlayMode::PlayOn);
        }
        reply
    }

    fn trainer_command(&mut self, cmd: &TrainerCommand) -> Option<ServerMessage> {
        let ok = |r| Some(ServerMessage::Ok(r));
        match cmd {
            TrainerCommand::Move(m) => {
                let pos = Vec2::new(m.x, m.y);
                match &m.object {
                    MoveObject::Ball => {
                        self.ball.pos = pos;
                        self.ball.vel = m.vel.map(|(x, y)| Vec2::new(x, y)).unwrap_or(Vec2::ZERO);
                        self.ball_accel = Vec2::ZERO;
                    }
                    MoveObject::Player { team, unum } => {
                        let side = if self.teams[0].as_deref() == Some(team.as_str()) {
                            Some(Side::Left)
                        } else if self.teams[1].as_deref() == Some(team.as_str()) {
                            Some(Side::Right)
                        } else {
                            None
                        };
                        if let Some(p) = side.and_then(|s| self.find(s, *unum)) {
                            p.pos = pos;
                            if let Some(d) = m.dir {
                                p.body = normalize_angle(deg2rad(d));
                            }
                            if let Some((vx, vy)) = m.vel {
                                p.vel = Vec2::new(vx, vy);
                            }
                        }
                    }
                }
                ok(OkReply::Move)
            }
            TrainerCommand::ChangeMode(pm) => {
                self.change_mode(*pm);
                ok(OkReply::ChangeMode)
            }
            TrainerCommand::Start => {
                if self.mode == PlayMode::BeforeKickOff {
                    self.kick_off(Side::Left);
                }
                ok(OkReply::Start)
            }
            TrainerCommand::Recover => {
                for p in &mut self.players {
                    p.stamina = self.sp.stamina_max;
                }
                ok(OkReply::Recover)
            }
            TrainerCommand::ChangePlayerType {
                team,
                unum,
                type_id,
            } => {
                let n = self.types.len() as i32;
                let side = (0..2).find(|&i| self.teams[i].as_deref() == Some(team.as_str()));
                let Some(si) = side else {
                    return Some(ServerMessage::Warning(Code::new("no_team_found")));
                };
                let side = if si == 0 { Side::Left } else { Side::Right };
                if !(0..n).contains(type_id) {
                    return Some(ServerMessage::Error(Code::new("out_of_range_player_type")));
                }
                let Some(p) = self.find(side, *unum) else {
                    return Some(ServerMessage::Warning(Code::new("no_such_player")));
                };
                p.type_id = *type_id;
                self.events.push(EngineEvent::PlayerTypeChanged {
                    side,
                    unum: *unum,
                    type_id: *type_id,
                });
                ok(OkReply::ChangePlayerType {
                    team: Some(team.clone()),
                    unum: *unum,
                    type_id: *type_id,
                })
            }
            _ => None,
        }
    }

    fn coach_command(&mut self, side: Side, cmd: &CoachCommand) -> Vec<ServerMessage> {
        let pairs: Vec<(u8, i32)> = match cmd {
            CoachCommand::ChangePlayerType { unum, type_id } => vec![(*unum, *type_id)],
            CoachCommand::ChangePlayerTypes(v) => v.clone(),
            _ => return Vec::new(),
        };
        let mut replies = Vec::new();
        for (unum, type_id) in pairs {
            if self.mode == PlayMode::PlayOn {
                replies.push(ServerMessage::Warning(Code::new("cannot_sub_while_playon")));
                continue;
            }
            if !(0..self.types.len() as i32).contains(&type_id) {
                replies.push(ServerMessage::Error(Code::new("out_of_range_player_type")));
                continue;
            }
            let Some(p) = self.find(side, unum) else {
                replies.push(ServerMessage::Warning(Code::new("no_such_player")));
                continue;
            };
            p.type_id = type_id;
            self.events.push(EngineEvent::PlayerTypeChanged { side, unum, type_id });
            replies.push(ServerMessage::Ok(OkReply::ChangePlayerType {
                team: None,
                unum,
                type_id,
            }));
        }
        replies
    }

    fn step(&mut self) {
        let sp = self.sp.clone();
        for p in &mut self.players {
            p.vel = p.vel.plus(p.accel);
            let s = p.vel.r();
            if s > sp.player_speed_max {
                p.vel = Vec2::new(
                    p.vel.x * sp.player_speed_max / s,
                    p.vel.y * sp.player_speed_max / s,
                );
            }
            p.pos = p.pos.plus(p.vel);
            p.vel = Vec2::new(p.vel.x * sp.player_decay, p.vel.y * sp.player_decay);
            p.accel = Vec2::ZERO;
            p.body_done = false;
            p.neck_done = false;
            p.kicked = false;
            p.arm_expires = p.arm_expires.saturating_sub(1);
            p.arm_movable = p.arm_movable.saturating_sub(1);
        }
        self.ball.vel = self.ball.vel.plus(self.ball_accel);
        let s = self.ball.vel.r();
        if s > sp.ball_speed_max && self.ball_accel != Vec2::ZERO {
            self.ball.vel = Vec2::new(
                self.ball.vel.x * sp.ball_speed_max / s,
                self.ball.vel.y * sp.ball_speed_max / s,
            );
        }
        self.ball_accel = Vec2::ZERO;
        self.ball.pos = self.ball.pos.plus(self.ball.vel);
        self.ball.vel = Vec2::new(
            self.ball.vel.x * sp.ball_decay,
            self.ball.vel.y * sp.ball_decay,
        );

        let stopped = matches!(
            self.mode,
            PlayMode::BeforeKickOff
                | PlayMode::AfterGoalL
                | PlayMode::AfterGoalR
                | PlayMode::TimeOver
        );
        if stopped {
            self.stoppage += 1;
        } else {
            self.time += 1;
        }
        self.mode_timer += 1;
        self.referee();
        self.auto_mode();
        let half = self.half_cycles();
        let normal = sp.nr_normal_halfs.max(1) as u32;
        if self.mode != PlayMode::TimeOver && self.time >= half * self.half && !stopped {
            if self.half >= normal {
                self.say(RefereeMsg::TimeUp);
                self.change_mode(PlayMode::TimeOver);
            } else {
                self.half += 1;
                self.say(RefereeMsg::HalfTime);
                self.change_mode(PlayMode::BeforeKickOff);
                self.ball = Body::default();
            }
        }
        if self.mode == PlayMode::TimeOver
            && !self.over
            && self.sp.auto_mode
            && self.mode_timer >= sp.game_over_wait.max(0) as u32
        {
            self.over = true;
            self.events.push(EngineEvent::GameOver);
        }
    }

    fn drain_events(&mut self, out: &mut Vec<EngineEvent>) {
        out.append(&mut self.events);
    }

    fn ball(&self) -> Body {
        self.ball
    }

    fn players(&self, out: &mut Vec<PlayerView>) {
        out.clear();
        for p in self.players.iter().filter(|p| p.enabled) {
            let target = (p.arm_expires > 0).then_some(p.arm_target).flatten();
            out.push(PlayerView {
                seen: SeenPlayer {
                    side: p.side,
                    unum: p.unum,
                    goalie: p.goalie,
                    pos: p.pos,
                    vel: p.vel,
                    body: p.body,
                    neck: p.neck,
                    point_target: target,
                    kicking: p.kicked,
                    tackling: false,
                    foul_charged: false,
                },
                body: BodyState {
                    view_quality: p.view_quality,
                    view_width: p.view_width,
                    stamina: p.stamina,
                    effort: 1.0,
                    capacity: self.sp.stamina_capacity,
                    pos: p.pos,
                    vel: p.vel,
                    body: p.body,
                    neck: p.neck,
                    counts: p.counts,
                    arm_movable: p.arm_movable,
                    arm_expires: p.arm_expires,
                    arm_target: p.arm_target,
                    focus: p.focus,
                    tackle_expires: 0,
                    collision: Collision::default(),
                    foul: Foul::default(),
                    focus_point: (p.focus_dist, p.focus_dir),
                },
                type_id: p.type_id,
                view_width: p.view_width,
                view_quality: p.view_quality,
                focus_point: p
                    .pos
                    .plus(Vec2::polar(p.focus_dist, p.body + p.neck + p.focus_dir)),
            });
        }
    }

    fn ball_position_info(&self) -> &'static str {
        let b = self.ball.pos;
        if b.x.abs() <= 52.5 && b.y.abs() <= 34.0 {
            "in_field"
        } else if b.x < -52.5 && b.y.abs() < self.sp.goal_width / 2.0 {
            "goal_l"
        } else if b.x > 52.5 && b.y.abs() < self.sp.goal_width / 2.0 {
            "goal_r"
        } else {
            "out_of_field"
        }
    }
}
