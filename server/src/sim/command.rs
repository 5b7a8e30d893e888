//! Player commands (rcssserver player.cpp), applied when they arrive.
//!
//! As in rcssserver, `kick`, `tackle`, `catch`, `turn`, `turn_neck`, `move` and the
//! sensor commands act at once, on the state of that moment (a turn uses the speed left
//! after the previous step's decay; a kick the ball's current position and velocity),
//! while a `dash` is only stored: it is applied at the start of the next step
//! (rcssserver 19's `Leg::dash` + `Player::applyDashEffect`, see `step.rs`). Out-of-range
//! numbers are clamped as rcssserver clamps them (`NormalizeKickPower` & co.).

use bridge::PlayerCommand;
use bridge::command::{Leg, TeamSel};
use bridge::server_msg::{Code, OkReply, ServerMessage};
use bridge::types::{PlayMode, Side, ViewQuality, ViewWidth};
use rand_chacha::rand_core::Rng;

use super::geom::{RArea, Vec2, bound, deg2rad, normalize_angle};
use super::object::{DashOrder, PlayerId, state};
use super::referee::is_penalty_shoot_out;
use super::rng::{bernoulli, drand};
use super::world::{World, side_index};

/// What became of a player command.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandResult {
    /// The command took effect (rcssserver executed and, where it counts, counted it).
    pub executed: bool,
    /// What rcssserver sends back to the player, if anything
    /// (`(warning moving_to_opponent_field)`, `(error too_many_moves)`,
    /// `(ok synch_see)`).
    pub reply: Option<ServerMessage>,
}

impl CommandResult {
    fn done() -> Self {
        CommandResult {
            executed: true,
            reply: None,
        }
    }
    fn ignored() -> Self {
        CommandResult {
            executed: false,
            reply: None,
        }
    }
    fn with(executed: bool, reply: ServerMessage) -> Self {
        CommandResult {
            executed,
            reply: Some(reply),
        }
    }
}

/// The modes in which a kick is a fault (`Player::kick`).
fn kick_forbidden(pm: PlayMode) -> bool {
    use PlayMode::*;
    matches!(
        pm,
        BeforeKickOff
            | AfterGoalL
            | AfterGoalR
            | OffsideL
            | OffsideR
            | IllegalDefenseL
            | IllegalDefenseR
            | FoulChargeL
            | FoulChargeR
            | FoulPushL
            | FoulPushR
            | BackPassL
            | BackPassR
            | FreeKickFaultL
            | FreeKickFaultR
            | CatchFaultL
            | CatchFaultR
            | TimeOver
    )
}

/// The modes in which a successful tackle does not touch the ball (`Player::tackle`).
fn tackle_forbidden(pm: PlayMode) -> bool {
    use PlayMode::*;
    matches!(
        pm,
        BeforeKickOff
            | AfterGoalL
            | AfterGoalR
            | OffsideL
            | OffsideR
            | IllegalDefenseL
            | IllegalDefenseR
            | FoulChargeL
            | FoulChargeR
            | FoulPushL
            | FoulPushR
            | BackPassL
            | BackPassR
            | FreeKickFaultL
            | FreeKickFaultR
            | TimeOver
    )
}

impl World {
    /// Apply one player command, now. Commands of disabled slots are ignored.
    pub fn apply_player_command<R: Rng + ?Sized>(
        &mut self,
        id: PlayerId,
        cmd: &PlayerCommand,
        rng: &mut R,
    ) -> CommandResult {
        if !self.player(id).is_some_and(|p| p.enabled) {
            return CommandResult::ignored();
        }
        match cmd {
            PlayerCommand::Dash { power, dir } => {
                let leg = Leg {
                    power: *power,
                    dir: dir.unwrap_or(0.0),
                };
                self.dash(id, leg, leg)
            }
            PlayerCommand::DashLegs { left, right } => self.dash(id, *left, *right),
            PlayerCommand::Turn { moment } => self.turn(id, *moment, rng),
            PlayerCommand::TurnNeck { angle } => self.turn_neck(id, *angle),
            PlayerCommand::Kick { power, dir } => self.kick(id, *power, *dir, rng),
            // rcssserver's `Player::long_kick` returns at once (a test feature).
            PlayerCommand::LongKick { .. } => CommandResult::ignored(),
            PlayerCommand::Tackle { power_or_dir, foul } => {
                self.tackle(id, *power_or_dir, foul.unwrap_or(false), rng)
            }
            PlayerCommand::Catch { dir } => self.goalie_catch(id, *dir, rng),
            PlayerCommand::Move { x, y } => self.player_move(id, *x, *y),
            PlayerCommand::Say { msg, .. } => {
                if msg.len() > usize::try_from(self.params.server.say_msg_size).unwrap_or(0) {
                    return CommandResult::ignored();
                }
                self.players[id.index()].counters.say += 1;
                CommandResult::done()
            }
            PlayerCommand::ChangeView { width, quality } => self.change_view(id, *width, *quality),
            PlayerCommand::ChangeFocus { dist, dir } => {
                let va = self.visible_angle(id);
                let p = &mut self.players[id.index()];
                p.focus_dist = bound(0.0, p.focus_dist + dist, 40.0);
                p.focus_dir = bound(
                    -va * 0.5,
                    normalize_angle(p.focus_dir + deg2rad(*dir)),
                    va * 0.5,
                );
                p.counters.change_focus += 1;
                CommandResult::done()
            }
            PlayerCommand::AttentionTo(target) => self.attention_to(id, target.as_ref()),
            PlayerCommand::PointTo(target) => {
                let p = &mut self.players[id.index()];
                let moved = match target {
                    None => {
                        if p.arm.is_movable() {
                            p.arm.dest = Vec2::ZERO;
                            p.arm.timer = p.arm.max_duration;
                            p.arm.count += 1;
                            true
                        } else {
                            false
                        }
                    }
                    Some((dist, head)) => {
                        if p.arm.is_movable() && dist.is_finite() && head.is_finite() {
                            let rel = Vec2::polar(*dist, deg2rad(*head));
                            p.arm.dest = rel.rotated(p.body + p.neck) + p.obj.pos;
                            p.arm.timer = 0;
                            p.arm.count += 1;
                            true
                        } else {
                            false
                        }
                    }
                };
                CommandResult {
                    executed: moved,
                    reply: None,
                }
            }
            PlayerCommand::SynchSee => {
                self.players[id.index()].synch_see = true;
                self.players[id.index()].view_quality = ViewQuality::High;
                CommandResult::with(true, ServerMessage::Ok(OkReply::SynchSee))
            }
            PlayerCommand::Bye => {
                self.disconnect_player(id);
                CommandResult::done()
            }
            PlayerCommand::Init { .. }
            | PlayerCommand::Reconnect { .. }
            | PlayerCommand::SenseBody
            | PlayerCommand::Score
            | PlayerCommand::GaussianSee
            | PlayerCommand::Clang { .. }
            | PlayerCommand::Compression(_)
            | PlayerCommand::Ear { .. }
            | PlayerCommand::Done => CommandResult::ignored(),
        }
    }

    /// The player's view angle in radians (`M_visible_angle`, Player::change_view and
    /// synch_see): `visible_angle` for normal, half/double for narrow/wide, and with
    /// synch_see 2/3, 4/3, 6/3 of it.
    pub fn visible_angle(&self, id: PlayerId) -> f64 {
        let d = deg2rad(self.params.server.visible_angle);
        let Some(p) = self.players.get(id.index()) else {
            return d;
        };
        match (p.synch_see, p.view_width) {
            (false, ViewWidth::Narrow) => d / 2.0,
            (false, ViewWidth::Normal) => d,
            (false, ViewWidth::Wide) => d * 2.0,
            (true, ViewWidth::Narrow) => d * (2.0 / 3.0),
            (true, ViewWidth::Normal) => d * (4.0 / 3.0),
            (true, ViewWidth::Wide) => d * (6.0 / 3.0),
        }
    }

    /// `Player::dash`: stored for the next step.
    fn dash(&mut self, id: PlayerId, left: Leg, right: Leg) -> CommandResult {
        let p = &mut self.players[id.index()];
        if p.command_done {
            return CommandResult::ignored();
        }
        p.dash_order = Some(DashOrder { left, right });
        p.dash_cycles = 1;
        p.counters.dash += 1;
        p.command_done = true;
        CommandResult::done()
    }

    /// `Player::turn`: the body turns by `moment / (1 + inertia_moment * speed)` (the
    /// type's inertia; the speed left after the last step), with the `player_rand` noise
    /// factor `1 + drand(-rand, rand)`.
    fn turn<R: Rng + ?Sized>(&mut self, id: PlayerId, moment: f64, rng: &mut R) -> CommandResult {
        let sp = &self.params.server;
        let m = deg2rad(bound(sp.minmoment, moment, sp.maxmoment));
        let p = &mut self.players[id.index()];
        if p.command_done {
            return CommandResult::ignored();
        }
        let noise = 1.0 + drand(rng, -p.obj.randp, p.obj.randp);
        p.body_next =
            normalize_angle(p.body + noise * m / (1.0 + p.ptype.inertia_moment * p.obj.vel.r()));
        p.counters.turn += 1;
        p.command_done = true;
        CommandResult::done()
    }

    /// `Player::turn_neck`: the neck angle (relative to the body) changes by the moment,
    /// within `[minneckang, maxneckang]`.
    fn turn_neck(&mut self, id: PlayerId, moment: f64) -> CommandResult {
        let sp = &self.params.server;
        let m = deg2rad(bound(sp.minneckmoment, moment, sp.maxneckmoment));
        let (lo, hi) = (deg2rad(sp.minneckang), deg2rad(sp.maxneckang));
        let p = &mut self.players[id.index()];
        if p.turn_neck_done {
            return CommandResult::ignored();
        }
        p.neck_next = bound(lo, p.neck + m, hi);
        p.counters.turn_neck += 1;
        p.turn_neck_done = true;
        CommandResult::done()
    }

    /// `Player::kick`: the ball gets `power * kick_power_rate * (1 - 0.25 dir_diff/pi -
    /// 0.25 dist/kickable_margin)` towards `body + dir`, plus the kick noise, if it is
    /// kickable; a kick outside play is a fault.
    fn kick<R: Rng + ?Sized>(
        &mut self,
        id: PlayerId,
        power: f64,
        dir: f64,
        rng: &mut R,
    ) -> CommandResult {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        if self.players[id.index()].command_done {
            return CommandResult::ignored();
        }
        let power = bound(sp.minpower, power, sp.maxpower);
        let dir = deg2rad(bound(sp.minmoment, dir, sp.maxmoment));
        {
            let p = &mut self.players[id.index()];
            p.command_done = true;
            p.kick_cycles = 1;
            p.state |= state::KICK;
        }
        if kick_forbidden(self.play_mode) {
            self.players[id.index()].state |= state::KICK_FAULT;
            return CommandResult::done();
        }
        let ball = self.ball.obj.clone();
        let p = &self.players[id.index()];
        if p.obj.pos.dist2(ball.pos) > p.kickable_area(sp.ball_size).powi(2) {
            self.players[id.index()].state |= state::KICK_FAULT;
            self.failed_kick_taken(id);
            return CommandResult::done();
        }
        let dir_diff = normalize_angle((ball.pos - p.obj.pos).th() - p.body).abs();
        let rpos = ball.pos - p.obj.pos;
        let dist_ball = rpos.r() - p.ptype.player_size - sp.ball_size;
        let margin = p.ptype.kickable_margin;
        let eff_power = power
            * p.ptype.kick_power_rate
            * (1.0 - 0.25 * dir_diff / std::f64::consts::PI - 0.25 * dist_ball / margin);
        let mut accel = Vec2::polar(eff_power, dir + p.body);
        // akiyama 2008-01-30: the kick noise, [0, 2 kick_rand].
        let pos_rate = 0.5 + 0.25 * (dir_diff / std::f64::consts::PI + dist_ball / margin);
        let speed_rate = 0.5 + 0.5 * (ball.vel.r() / (sp.ball_speed_max * sp.ball_decay));
        let max_rand = p.kick_rand * (power / sp.maxpower) * (pos_rate + speed_rate);
        let r = drand(rng, 0.0, max_rand);
        let a = drand(rng, -std::f64::consts::PI, std::f64::consts::PI);
        accel += Vec2::polar(r, a);
        if !accel.is_finite() {
            // only degenerate parameters (kickable_margin 0, ...) get here
            tracing::warn!(?accel, "a kick with a non-finite acceleration is dropped");
            accel = Vec2::ZERO;
        }
        self.kick_taken(id, accel);
        self.players[id.index()].counters.kick += 1;
        CommandResult::done()
    }

    /// `Player::tackle`: success with probability `1 - ((x/tackle_dist)^e +
    /// (|y|/tackle_width)^e)` for the ball at `(x, y)` in the body frame
    /// (`tackle_back_dist` behind), e = `tackle_exponent` (`foul_exponent` for a foul
    /// on an opponent who can kick). The player is then busy for `tackle_cycles`.
    fn tackle<R: Rng + ?Sized>(
        &mut self,
        id: PlayerId,
        power_or_angle: f64,
        foul: bool,
        rng: &mut R,
    ) -> CommandResult {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        if self.players[id.index()].command_done {
            return CommandResult::ignored();
        }
        let ball = self.ball.obj.clone();
        let (p_pos, p_body, p_side, version, kick_rand) = {
            let p = &mut self.players[id.index()];
            p.command_done = true;
            p.tackle_cycles = sp.tackle_cycles;
            p.counters.tackle += 1;
            (p.obj.pos, p.body, p.side, p.version, p.kick_rand)
        };
        let player_2_ball = (ball.pos - p_pos).rotated(-p_body);
        let tackle_dist = if player_2_ball.x > 0.0 {
            sp.tackle_dist
        } else {
            sp.tackle_back_dist
        };
        if tackle_dist.abs() <= 1.0e-5 {
            self.players[id.index()].state |= state::TACKLE_FAULT;
            return CommandResult::done();
        }
        let mut exponent = sp.tackle_exponent;
        let mut foul = foul;
        if foul {
            foul = false;
            for p in self.players.iter() {
                if p.enabled
                    && p.side != p_side
                    && p.obj.pos.dist2(ball.pos) <= p.kickable_area(sp.ball_size).powi(2)
                {
                    foul = true;
                    exponent = sp.foul_exponent;
                    break;
                }
            }
        }
        let prob = (player_2_ball.x.abs() / tackle_dist).powf(exponent)
            + (player_2_ball.y.abs() / sp.tackle_width).powf(exponent);
        if prob < 1.0 {
            if bernoulli(rng, 1.0 - prob) {
                self.players[id.index()].state |= state::TACKLE;
                if tackle_forbidden(self.play_mode) {
                    return CommandResult::done();
                }
                if foul {
                    self.players[id.index()].tackle_cycles = 0;
                }
                let pi = std::f64::consts::PI;
                let mut power_rate = 1.0;
                let mut accel;
                if version >= 12.0 {
                    let angle = deg2rad(bound(sp.minmoment, power_or_angle, sp.maxmoment));
                    let mut eff_power = (sp.max_back_tackle_power
                        + ((sp.max_tackle_power - sp.max_back_tackle_power)
                            * (1.0 - (angle.abs() / pi))))
                        * sp.tackle_power_rate;
                    eff_power *= 1.0 - 0.5 * (player_2_ball.th().abs() / pi);
                    accel = Vec2::polar(eff_power, angle + p_body);
                } else {
                    let power = bound(
                        -sp.max_back_tackle_power,
                        power_or_angle,
                        sp.max_tackle_power,
                    );
                    let mut eff_power = power * sp.tackle_power_rate;
                    if power >= 0.0 {
                        power_rate = power / sp.max_tackle_power;
                    } else if power.abs() < 1.0e-10 {
                        power_rate = 0.0;
                    } else if sp.max_back_tackle_power.abs() > 1.0e-10 {
                        power_rate = -power / sp.max_back_tackle_power;
                    }
                    eff_power *= 1.0 - 0.5 * (player_2_ball.th().abs() / pi);
                    accel = Vec2::polar(eff_power, p_body);
                }
                let pos_rate = 0.5 + 0.5 * (1.0 - prob);
                let speed_rate = 0.5 + 0.5 * (ball.vel.r() / (sp.ball_speed_max * sp.ball_decay));
                let max_rand =
                    kick_rand * sp.tackle_rand_factor * power_rate * (pos_rate + speed_rate);
                let r = drand(rng, 0.0, max_rand);
                let a = drand(rng, -pi, pi);
                accel += Vec2::polar(r, a);
                self.tackle_taken(id, accel, foul, rng);
            } else {
                self.failed_tackle_taken(id);
                self.players[id.index()].state |= state::TACKLE | state::TACKLE_FAULT;
            }
        } else {
            self.failed_tackle_taken(id);
            self.players[id.index()].state |= state::TACKLE_FAULT;
        }
        CommandResult::done()
    }

    /// `Player::goalieCatch`: in play_on (or a shoot-out) the goalie catches a ball
    /// inside the `catchable_area_l` x `catchable_area_w` rectangle towards
    /// `body + dir` (its length stretched by the type's `catchable_area_l_stretch`, with
    /// a probability falling to 0 over the stretched part, times `catch_probability`);
    /// a miss deflects the ball. Then `catch_ban_cycle` cycles without catching.
    fn goalie_catch<R: Rng + ?Sized>(
        &mut self,
        id: PlayerId,
        dir: f64,
        rng: &mut R,
    ) -> CommandResult {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        if self.players[id.index()].command_done {
            return CommandResult::ignored();
        }
        let dir = bound(sp.min_catch_angle, dir, sp.max_catch_angle);
        {
            let p = &mut self.players[id.index()];
            p.command_done = true;
            p.state |= state::CATCH;
        }
        let pm = self.play_mode;
        let p = &self.players[id.index()];
        if !p.goalie
            || p.goalie_catch_ban > 0
            || (pm != PlayMode::PlayOn && !is_penalty_shoot_out(pm, None))
        {
            self.players[id.index()].state |= state::CATCH_FAULT;
            return CommandResult::done();
        }
        let stretch = p.ptype.catchable_area_l_stretch;
        let delta = sp.catchable_area_l * (stretch - 1.0);
        let l_max = sp.catchable_area_l + delta;
        let l_min = sp.catchable_area_l - delta;
        let max_area = RArea::centered(
            Vec2::new(l_max * 0.5, 0.0),
            Vec2::new(l_max, sp.catchable_area_w),
        );
        let min_area = RArea::centered(
            Vec2::new(l_min * 0.5, 0.0),
            Vec2::new(l_min, sp.catchable_area_w),
        );
        let catch_angle = p.body + deg2rad(bound(sp.minmoment, dir, sp.maxmoment));
        let ball = self.ball.obj.clone();
        let rotated = (ball.pos - p.obj.pos).rotated(-catch_angle);
        let p_pos = p.obj.pos;
        let p_size = p.ptype.player_size;
        self.players[id.index()].goalie_catch_ban = sp.catch_ban_cycle;
        if !max_area.contains(rotated) {
            self.players[id.index()].state |= state::CATCH_FAULT;
            return CommandResult::done();
        }
        let success = if min_area.contains(rotated) {
            bernoulli(rng, sp.catch_probability)
        } else {
            let prob = sp.catch_probability
                - sp.catch_probability * ((rotated.x - l_min) / (l_max - l_min));
            bernoulli(rng, prob.clamp(0.0, 1.0))
        };
        if success {
            let rel = ball.pos - p_pos;
            let mag = rel.r() - (sp.ball_size + p_size);
            let rel = rel.normalized(mag);
            let p = &mut self.players[id.index()];
            p.obj.pos += rel;
            p.body_next = rel.th();
            p.obj.vel = Vec2::ZERO;
            self.ball_caught(id);
        } else {
            self.players[id.index()].state |= state::CATCH_FAULT;
            let mut vel = ball.vel.rotated(-catch_angle);
            vel.x = -vel.x;
            let vel = vel.rotated(catch_angle);
            self.ball_punched(id, vel - ball.vel);
        }
        let p = &mut self.players[id.index()];
        p.counters.catch += 1;
        p.goalie_moves_since_catch = 0;
        CommandResult::done()
    }

    /// `Player::move`: before kick-off and after goals anywhere (mirrored for the right
    /// team; a warning for the other half with `forbid_kick_off_offside`), and for the
    /// goalie holding the ball in a free kick up to `goalie_max_moves` times.
    fn player_move(&mut self, id: PlayerId, x: f64, y: f64) -> CommandResult {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        let pm = self.play_mode;
        let p = &self.players[id.index()];
        if p.command_done {
            return CommandResult::ignored();
        }
        let s = p.side.sign();
        // Non-finite targets would poison the state; rcssserver's parser cannot produce
        // them either.
        if !x.is_finite() || !y.is_finite() {
            return CommandResult::ignored();
        }
        let mut reply = None;
        if matches!(
            pm,
            PlayMode::BeforeKickOff | PlayMode::AfterGoalL | PlayMode::AfterGoalR
        ) {
            if pm == PlayMode::BeforeKickOff && sp.forbid_kick_off_offside && x >= -p.obj.size {
                reply = Some(ServerMessage::Warning(Code::new(
                    Code::MOVING_TO_OPPONENT_FIELD,
                )));
            }
            self.players[id.index()].obj.pos = Vec2::new(x * s, y * s);
            self.collisions();
        } else if matches!(pm, PlayMode::FreeKickL | PlayMode::FreeKickR)
            && self.ball_catcher == Some(id)
        {
            if sp.goalie_max_moves < 0 || p.goalie_moves_since_catch < sp.goalie_max_moves {
                let p = &mut self.players[id.index()];
                p.obj.pos = Vec2::new(x * s, y * s);
                p.goalie_moves_since_catch += 1;
            } else {
                reply = Some(ServerMessage::Error(Code::new(Code::TOO_MANY_MOVES)));
            }
        } else {
            return CommandResult::ignored();
        }
        let p = &mut self.players[id.index()];
        p.command_done = true;
        p.counters.r#move += 1;
        CommandResult {
            executed: true,
            reply,
        }
    }

    /// `Player::change_view`.
    fn change_view(
        &mut self,
        id: PlayerId,
        width: ViewWidth,
        quality: Option<ViewQuality>,
    ) -> CommandResult {
        let p = &mut self.players[id.index()];
        match quality {
            None => {
                p.view_width = width;
                p.view_quality = ViewQuality::High;
            }
            Some(q) => {
                if p.synch_see && q != ViewQuality::High {
                    return CommandResult::ignored();
                }
                p.view_width = width;
                match q {
                    ViewQuality::High => p.view_quality = ViewQuality::High,
                    ViewQuality::Low => {
                        if p.synch_see {
                            return CommandResult::ignored();
                        }
                        p.view_quality = ViewQuality::Low;
                    }
                }
            }
        }
        p.counters.change_view += 1;
        CommandResult::done()
    }

    /// `Player::attentionto`.
    fn attention_to(&mut self, id: PlayerId, target: Option<&(TeamSel, i64)>) -> CommandResult {
        let me = &self.players[id.index()];
        let Some((team, unum)) = target else {
            let p = &mut self.players[id.index()];
            p.focus = None;
            p.counters.attentionto += 1;
            return CommandResult::done();
        };
        let side = match team {
            TeamSel::Our => Some(me.side),
            TeamSel::Opp => Some(me.side.opposite()),
            TeamSel::Left => Some(Side::Left),
            TeamSel::Right => Some(Side::Right),
            TeamSel::Name(n) => {
                if self.teams[0].name.as_deref() == Some(n.as_str()) {
                    Some(Side::Left)
                } else if self.teams[1].name.as_deref() == Some(n.as_str()) {
                    Some(Side::Right)
                } else {
                    None
                }
            }
        };
        let Some(side) = side else {
            return CommandResult::ignored();
        };
        let team = &self.teams[side_index(side)];
        if !team.enabled() || *unum < 1 || *unum > team.size as i64 {
            return CommandResult::ignored();
        }
        let unum = *unum as u8;
        if side == me.side && unum == me.unum {
            return CommandResult::ignored();
        }
        let p = &mut self.players[id.index()];
        p.focus = Some((side, unum));
        p.counters.attentionto += 1;
        CommandResult::done()
    }
}
