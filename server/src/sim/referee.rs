//! The referees (rcssserver referee.cpp): time, stuck ball, offside, free kicks, touch
//! lines and goals, the goalie's catch, fouls, illegal defense and the penalty
//! shoot-out. Each one is a state struct here plus `World` methods for its hooks; the
//! hooks run in rcssserver's registration order (`Stadium::Stadium`): Time, BallStuck,
//! Offside, FreeKick, Touch, Catch, Foul, IllegalDefense, (Keepaway), Penalty.

use std::collections::BTreeSet;

use bridge::types::{PlayMode, RefereeMsg, Side};
use rand_chacha::rand_core::Rng;
use serde::{Deserialize, Serialize};

use super::geom::{CArea, EPS, RArea, Vec2, normalize_angle};
use super::object::{PlayerId, state};
use super::params::{
    GOAL_AREA_LENGTH, GOAL_AREA_WIDTH, GOAL_POST_RADIUS, KICK_OFF_CLEAR_DISTANCE, MAX_PLAYER,
    PENALTY_AREA_LENGTH, PENALTY_AREA_WIDTH, PITCH_LENGTH, PITCH_MARGIN, PITCH_WIDTH,
};
use super::rng::{bernoulli, drand};
use super::world::{World, side_index};

/// `CLEAR_PLAYER_TIME` (referee.cpp): the last cycles of a stoppage in which the
/// offending team is pushed away from the ball.
const CLEAR_PLAYER_TIME: i32 = 5;
/// `OffsideRef::AFTER_OFFSIDE_WAIT` and the other stoppages' waits (30 cycles).
const AFTER_FAULT_WAIT: i32 = 30;
/// `TouchRef::AFTER_GOAL_WAIT`.
const AFTER_GOAL_WAIT: i32 = 50;

/// An offside candidate (`OffsideRef::Candidate`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OffsideCandidate {
    pub player: PlayerId,
    pub pos: Vec2,
}

/// All referees' state (the members and function statics of referee.cpp's classes).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RefereeState {
    // TimeRef (its function static `s_half_time_count`)
    pub half_time_count: i32,
    // BallStuckRef
    pub stuck_last_ball_pos: Vec2,
    pub stuck_counter: i32,
    // OffsideRef
    pub offside_candidates: Vec<OffsideCandidate>,
    pub offside_pos: Vec2,
    pub after_offside_time: i32,
    pub last_kick_time: Option<(u32, u32)>,
    pub last_kick_accel_r: f64,
    pub last_kicker_side: Option<Side>,
    // FreeKickRef
    pub fk_kick_taken: bool,
    pub fk_kick_taker: Option<PlayerId>,
    pub fk_kick_taker_dashes: u32,
    pub fk_timer: i32,
    pub goal_kick_count: i32,
    pub after_free_kick_fault_time: i32,
    // TouchRef
    pub last_touched: Option<PlayerId>,
    pub last_touched_time: u32,
    pub last_touched_accel_r: f64,
    pub last_indirect_kicker: Option<PlayerId>,
    pub indirect_mode: bool,
    pub after_goal_time: i32,
    pub prev_ball_pos: Vec2,
    // CatchRef
    pub last_back_passer: Option<PlayerId>,
    pub before_last_back_passer: Option<PlayerId>,
    pub last_back_passer_time: u32,
    pub team_l_touched: bool,
    pub team_r_touched: bool,
    pub after_back_pass_time: i32,
    pub after_catch_fault_time: i32,
    // FoulRef
    pub after_foul_time: i32,
    // IllegalDefenseRef
    pub id_last_kick_time: Option<u32>,
    pub id_last_kicker_side: Option<Side>,
    pub left_illegal_counter: i32,
    pub right_illegal_counter: i32,
    pub after_illegal_defense_time: i32,
    // PenaltyRef
    pub pen_first_time_done: bool,
    pub pen_timer: i32,
    pub pen_nr_taken: i32,
    pub pen_side: Option<Side>,
    pub cur_pen_taker: Option<Side>,
    pub pen_last_taker: Option<PlayerId>,
    pub pen_prev_ball_pos: Vec2,
    pub pen_timeover: bool,
    pub left_pen_taken: BTreeSet<u8>,
    pub right_pen_taken: BTreeSet<u8>,
}

fn sgn(side: Side) -> f64 {
    side.sign()
}

fn opp(side: Option<Side>) -> Option<Side> {
    side.map(Side::opposite)
}

/// `Referee::isPenaltyShootOut(pm, side)`, with rcssserver's quirk: a right-side query
/// is true for either side's penalty modes (`bRight` starts out true).
pub fn is_penalty_shoot_out(pm: PlayMode, side: Option<Side>) -> bool {
    use PlayMode::*;
    let left = matches!(
        pm,
        PenaltySetupL | PenaltyReadyL | PenaltyTakenL | PenaltyMissL | PenaltyScoreL
    );
    let right_mode = matches!(
        pm,
        PenaltySetupR | PenaltyReadyR | PenaltyTakenR | PenaltyMissR | PenaltyScoreR
    );
    if !left && !right_mode {
        return false;
    }
    match side {
        None => true,
        Some(Side::Left) => left,
        Some(Side::Right) => true,
    }
}

/// `Referee::truncateToPitch`.
pub fn truncate_to_pitch(mut p: Vec2) -> Vec2 {
    p.x = p.x.clamp(-PITCH_LENGTH * 0.5, PITCH_LENGTH * 0.5);
    p.y = p.y.clamp(-PITCH_WIDTH * 0.5, PITCH_WIDTH * 0.5);
    p
}

/// `Referee::moveOutOfPenalty(side, pos)`: out of `side`'s penalty area (`None` = both).
pub fn move_out_of_penalty(side: Option<Side>, mut p: Vec2) -> Vec2 {
    if side != Some(Side::Right)
        && p.x <= -PITCH_LENGTH * 0.5 + PENALTY_AREA_LENGTH
        && p.y.abs() <= PENALTY_AREA_WIDTH * 0.5
    {
        p.x = -PITCH_LENGTH * 0.5 + PENALTY_AREA_LENGTH + EPS;
        p.y = if p.y > 0.0 {
            PENALTY_AREA_WIDTH * 0.5 + EPS
        } else {
            -PENALTY_AREA_WIDTH * 0.5 - EPS
        };
    }
    if side != Some(Side::Left)
        && p.x >= PITCH_LENGTH * 0.5 - PENALTY_AREA_LENGTH
        && p.y.abs() <= PENALTY_AREA_WIDTH * 0.5
    {
        p.x = PITCH_LENGTH * 0.5 - PENALTY_AREA_LENGTH - EPS;
        p.y = if p.y > 0.0 {
            PENALTY_AREA_WIDTH * 0.5 + EPS
        } else {
            -PENALTY_AREA_WIDTH * 0.5 - EPS
        };
    }
    p
}

/// `Referee::moveOutOfGoalArea(side, pos)`.
pub fn move_out_of_goal_area(side: Option<Side>, mut p: Vec2) -> Vec2 {
    if side != Some(Side::Right)
        && p.x <= -PITCH_LENGTH * 0.5 + GOAL_AREA_LENGTH
        && p.y.abs() <= GOAL_AREA_WIDTH * 0.5
    {
        p.x = -PITCH_LENGTH * 0.5 + GOAL_AREA_LENGTH + EPS;
    }
    if side != Some(Side::Left)
        && p.x >= PITCH_LENGTH * 0.5 - GOAL_AREA_LENGTH
        && p.y.abs() <= GOAL_AREA_WIDTH * 0.5
    {
        p.x = PITCH_LENGTH * 0.5 - GOAL_AREA_LENGTH - EPS;
    }
    p
}

/// `Referee::inPenaltyArea(side, pos)`: at least partly inside (the ball size added).
pub fn in_penalty_area(side: Option<Side>, p: Vec2, ball_size: f64) -> bool {
    let size = Vec2::new(
        PENALTY_AREA_LENGTH + ball_size * 2.0,
        PENALTY_AREA_WIDTH + ball_size * 2.0,
    );
    if side != Some(Side::Right) {
        let a = RArea::centered(
            Vec2::new(-PITCH_LENGTH / 2.0 + PENALTY_AREA_LENGTH / 2.0, 0.0),
            size,
        );
        if a.contains(p) {
            return true;
        }
    }
    if side != Some(Side::Left) {
        let a = RArea::centered(
            Vec2::new(PITCH_LENGTH / 2.0 - PENALTY_AREA_LENGTH / 2.0, 0.0),
            size,
        );
        if a.contains(p) {
            return true;
        }
    }
    false
}

fn is_free_kick_mode(pm: PlayMode) -> bool {
    use PlayMode::*;
    matches!(
        pm,
        KickOffR
            | KickInR
            | FreeKickR
            | CornerKickR
            | IndirectFreeKickR
            | KickOffL
            | KickInL
            | FreeKickL
            | CornerKickL
            | IndirectFreeKickL
    )
}

fn is_goal_kick_mode(pm: PlayMode) -> bool {
    matches!(pm, PlayMode::GoalKickL | PlayMode::GoalKickR)
}

/// The modes in which the clock stops and players wait (`Stadium::step`'s second
/// branch; TimeRef returns on these).
pub(crate) fn is_stoppage(pm: PlayMode) -> bool {
    use PlayMode::*;
    matches!(
        pm,
        AfterGoalR
            | AfterGoalL
            | OffsideR
            | OffsideL
            | IllegalDefenseL
            | IllegalDefenseR
            | FoulChargeR
            | FoulChargeL
            | FoulPushR
            | FoulPushL
            | BackPassR
            | BackPassL
            | FreeKickFaultR
            | FreeKickFaultL
            | CatchFaultR
            | CatchFaultL
    )
}

impl World {
    fn refs_on(&self) -> bool {
        self.params.referee_enabled()
    }

    // ------------------------------------------------------------ dispatch

    /// All referees' `analyse`, in order.
    pub(crate) fn referees_analyse<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        if !self.refs_on() {
            return;
        }
        self.time_ref_analyse(rng);
        self.ball_stuck_analyse();
        self.offside_analyse(rng);
        self.free_kick_analyse(rng);
        self.touch_analyse(rng);
        self.catch_analyse(rng);
        self.foul_analyse(rng);
        self.illegal_defense_analyse(rng);
        self.penalty_analyse(rng);
    }

    pub(crate) fn referees_play_mode_change(&mut self, pm: PlayMode) {
        if !self.refs_on() {
            return;
        }
        // OffsideRef
        if pm != PlayMode::PlayOn {
            self.referee.offside_candidates.clear();
        }
        self.free_kick_play_mode_change(pm);
        self.touch_play_mode_change(pm);
        self.catch_play_mode_change(pm);
        // FoulRef
        if matches!(
            pm,
            PlayMode::FoulChargeL
                | PlayMode::FoulChargeR
                | PlayMode::FoulPushL
                | PlayMode::FoulPushR
        ) {
            self.referee.after_foul_time = 0;
        }
        // IllegalDefenseRef
        if matches!(pm, PlayMode::IllegalDefenseL | PlayMode::IllegalDefenseR) {
            self.referee.after_illegal_defense_time = 0;
        }
        self.penalty_play_mode_change(pm);
    }

    /// `Stadium::kickTaken`: the ball is pushed and the referees hear of it.
    pub(crate) fn kick_taken(&mut self, kicker: PlayerId, accel: Vec2) {
        self.ball_catcher = None;
        self.ball.obj.accel += accel;
        if !self.refs_on() {
            return;
        }
        let r = accel.r();
        self.offside_set_mark(kicker, r);
        self.free_kick_kick_taken(kicker);
        self.touch_kick_taken(kicker, r);
        self.catch_kick_taken(kicker);
        self.illegal_defense_kick_taken(kicker);
        self.penalty_kick_taken(kicker);
    }

    /// `Stadium::failedKickTaken`.
    pub(crate) fn failed_kick_taken(&mut self, kicker: PlayerId) {
        if self.refs_on() {
            self.offside_check_intentional_action(kicker);
        }
    }

    /// `Stadium::tackleTaken`.
    pub(crate) fn tackle_taken<R: Rng + ?Sized>(
        &mut self,
        tackler: PlayerId,
        accel: Vec2,
        foul: bool,
        rng: &mut R,
    ) {
        self.ball_catcher = None;
        self.ball.obj.accel += accel;
        if !self.refs_on() {
            return;
        }
        let r = accel.r();
        self.offside_set_mark(tackler, r);
        self.free_kick_kick_taken(tackler);
        self.touch_kick_taken(tackler, r);
        self.catch_kick_taken(tackler);
        self.foul_tackle_taken(tackler, foul, rng);
        self.illegal_defense_kick_taken(tackler);
        self.penalty_tackle_taken(tackler, foul, rng);
    }

    /// `Stadium::failedTackleTaken`.
    pub(crate) fn failed_tackle_taken(&mut self, tackler: PlayerId) {
        if self.refs_on() {
            self.offside_check_intentional_action(tackler);
        }
    }

    /// `Referee::ballTouched` for all (from the collision check and catches).
    pub(crate) fn ball_touched(&mut self, player: PlayerId) {
        if !self.refs_on() {
            return;
        }
        self.offside_set_mark(player, 0.0);
        self.free_kick_ball_touched(player);
        self.touch_ball_touched(player);
        self.catch_ball_touched(player);
    }

    /// `Stadium::ballCaught`.
    pub(crate) fn ball_caught(&mut self, catcher: PlayerId) {
        if !is_penalty_shoot_out(self.play_mode, None) {
            let side = self.players[catcher.index()].side;
            self.say(RefereeMsg::GoalieCatchBall(side));
        }
        self.collisions();
        self.ball_touched(catcher);
        if self.refs_on() {
            self.catch_ball_caught(catcher);
            self.penalty_ball_caught(catcher);
        }
        if matches!(self.play_mode, PlayMode::FreeKickL | PlayMode::FreeKickR) {
            self.ball_catcher = Some(catcher);
        }
    }

    /// `Stadium::ballPunched`: a failed catch deflects the ball.
    pub(crate) fn ball_punched(&mut self, catcher: PlayerId, accel: Vec2) {
        self.ball.obj.accel += accel;
        self.ball_touched(catcher);
        if self.refs_on() {
            self.catch_ball_punched(catcher);
            self.penalty_ball_caught(catcher);
        }
    }

    // ------------------------------------------------------------ Referee helpers

    fn award_free_kick(&mut self, side: Side, pos: Vec2) {
        let pos = move_out_of_penalty(Some(side.opposite()), truncate_to_pitch(pos));
        let pm = match side {
            Side::Left => PlayMode::FreeKickL,
            Side::Right => PlayMode::FreeKickR,
        };
        self.place_ball(pm, Some(side), pos);
    }

    fn award_goal_kick(&mut self, side: Side, mut pos: Vec2) {
        pos.y = if pos.y > 0.0 {
            GOAL_AREA_WIDTH * 0.5
        } else {
            -GOAL_AREA_WIDTH * 0.5
        };
        self.clear_ball_catcher();
        match side {
            Side::Left => {
                pos.x = -PITCH_LENGTH * 0.5 + GOAL_AREA_LENGTH;
                self.place_ball(PlayMode::GoalKickL, Some(Side::Left), pos);
            }
            Side::Right => {
                pos.x = PITCH_LENGTH * 0.5 - GOAL_AREA_LENGTH;
                self.place_ball(PlayMode::GoalKickR, Some(Side::Right), pos);
            }
        }
    }

    fn award_drop_ball(&mut self, pos: Vec2) {
        self.clear_ball_catcher();
        let pos = move_out_of_penalty(None, truncate_to_pitch(pos));
        self.place_ball(PlayMode::DropBall, None, pos);
        self.place_players_in_field();
        if !is_penalty_shoot_out(self.play_mode, None) {
            self.change_play_mode(PlayMode::PlayOn);
        }
    }

    fn award_kick_in(&mut self, side: Side, pos: Vec2) {
        self.clear_ball_catcher();
        let pos = truncate_to_pitch(pos);
        let pm = match side {
            Side::Left => PlayMode::KickInL,
            Side::Right => PlayMode::KickInR,
        };
        self.place_ball(pm, Some(side), pos);
    }

    fn award_corner_kick(&mut self, side: Side, mut pos: Vec2) {
        self.clear_ball_catcher();
        let m = self.params.server.ckick_margin;
        pos.y = if pos.y > 0.0 {
            PITCH_WIDTH * 0.5 - m
        } else {
            -PITCH_WIDTH * 0.5 + m
        };
        match side {
            Side::Left => {
                pos.x = PITCH_LENGTH * 0.5 - m;
                self.place_ball(PlayMode::CornerKickL, Some(Side::Left), pos);
            }
            Side::Right => {
                pos.x = -PITCH_LENGTH * 0.5 + m;
                self.place_ball(PlayMode::CornerKickR, Some(Side::Right), pos);
            }
        }
    }

    /// `Referee::crossGoalLine(side, prev_ball_pos)`: did the ball pass between
    /// `side`'s posts during the last step?
    fn cross_goal_line(&self, side: Side, prev: Vec2) -> bool {
        let ball = self.ball.obj.pos;
        let bs = self.params.server.ball_size;
        let gw = self.params.server.goal_width;
        if prev.x == ball.x {
            return false;
        }
        if ball.x.abs() <= PITCH_LENGTH * 0.5 + bs {
            return false;
        }
        if prev.x.abs() > PITCH_LENGTH * 0.5 + bs {
            return false;
        }
        if sgn(side) * ball.x >= 0.0 {
            return false;
        }
        if prev.y.abs() > gw * 0.5 + GOAL_POST_RADIUS && prev.x.abs() > PITCH_LENGTH * 0.5 {
            return false;
        }
        let delta_x = ball.x - prev.x;
        let delta_y = ball.y - prev.y;
        let gradient = delta_y / delta_x;
        let offset = prev.y - gradient * prev.x;
        let x = (PITCH_LENGTH * 0.5 + bs) * -sgn(side);
        let y_intercept = gradient * x + offset;
        y_intercept.abs() <= gw * 0.5 + GOAL_POST_RADIUS
    }

    /// `Referee::placePlayersInTheirField` (after goals and at half time).
    fn place_players_in_their_field<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let fld_l = RArea::centered(
            Vec2::new(-PITCH_LENGTH / 4.0, 0.0),
            Vec2::new(PITCH_LENGTH / 2.0, PITCH_WIDTH),
        );
        let fld_r = RArea::centered(
            Vec2::new(PITCH_LENGTH / 4.0, 0.0),
            Vec2::new(PITCH_LENGTH / 2.0, PITCH_WIDTH),
        );
        let kick_off_offside = self.params.kick_off_offside()
            && matches!(self.play_mode, PlayMode::KickOffL | PlayMode::KickOffR);
        let kick_off_side = self.kick_off_side;
        for &id in &self.movable.clone() {
            let p = &self.players[id.index()];
            if !p.enabled {
                continue;
            }
            let size = p.obj.size;
            let mut pos = p.obj.pos;
            match p.side {
                Side::Left if pos.x > 0.0 => {
                    pos = if kick_off_offside {
                        Vec2::new(-size, pos.y)
                    } else {
                        Vec2::new(
                            drand(rng, fld_l.left, fld_l.right),
                            drand(rng, fld_l.bottom, fld_l.top),
                        )
                    };
                }
                Side::Right if pos.x < 0.0 => {
                    pos = if kick_off_offside {
                        Vec2::new(size, pos.y)
                    } else {
                        Vec2::new(
                            drand(rng, fld_r.left, fld_r.right),
                            drand(rng, fld_r.bottom, fld_r.top),
                        )
                    };
                }
                _ => {}
            }
            if Some(p.side) != kick_off_side {
                let c = CArea::new(Vec2::ZERO, KICK_OFF_CLEAR_DISTANCE + size);
                if c.contains(pos) {
                    pos = c.nearest_edge(pos);
                }
            }
            self.players[id.index()].obj.pos = pos;
        }
    }

    /// `Referee::clearPlayersFromBall(side)`: `side`'s players (`None`: everybody) are
    /// moved out of the circle of `KICK_OFF_CLEAR_DISTANCE` (9.15 m; the goal area
    /// length in some indirect cases) around the ball, then overlaps are resolved.
    fn clear_players_from_ball(&mut self, side: Option<Side>) {
        use PlayMode::*;
        let pm = self.play_mode;
        let bs = self.params.server.ball_size;
        let ball = self.ball.obj.pos;
        let clear_dist = if matches!(
            pm,
            IllegalDefenseL | IllegalDefenseR | BackPassL | BackPassR
        ) || (matches!(pm, FoulChargeL | FoulPushL)
            && in_penalty_area(Some(Side::Left), ball, bs))
            || (matches!(pm, FoulChargeR | FoulPushR)
                && in_penalty_area(Some(Side::Right), ball, bs))
        {
            GOAL_AREA_LENGTH
        } else {
            KICK_OFF_CLEAR_DISTANCE
        };
        let indirect = matches!(
            pm,
            BackPassL
                | BackPassR
                | FoulChargeL
                | FoulChargeR
                | FoulPushL
                | FoulPushR
                | IndirectFreeKickL
                | IndirectFreeKickR
        );
        let max_x = PITCH_LENGTH * 0.5 + PITCH_MARGIN;
        let max_y = PITCH_WIDTH * 0.5 + PITCH_MARGIN;
        let ball_at_corner = ball.x.abs() > max_x - clear_dist && ball.y.abs() > max_y - clear_dist;
        for _ in 0..10 {
            let mut exist = false;
            for i in 0..self.players.len() {
                let ball = self.ball.obj.pos;
                let p = &self.players[i];
                if !p.enabled {
                    continue;
                }
                if side.is_some() && Some(p.side) != side {
                    continue;
                }
                if indirect && p.obj.pos.x.abs() >= PITCH_LENGTH * 0.5 {
                    continue;
                }
                let size = p.obj.size;
                let clear = CArea::new(ball, clear_dist + size);
                if !clear.contains(p.obj.pos) {
                    continue;
                }
                let expand = CArea::new(ball, clear_dist + size + 1.0e-5);
                let mut new_pos = expand.nearest_edge(p.obj.pos);
                if ball_at_corner
                    && new_pos.x.abs() > PITCH_LENGTH * 0.5
                    && new_pos.y.abs() > PITCH_WIDTH * 0.5
                {
                    new_pos = (new_pos - ball).rotated(std::f64::consts::PI) + ball;
                }
                if indirect && new_pos.x.abs() > PITCH_LENGTH * 0.5 {
                    let tangent = (new_pos.y - ball.y) / (new_pos.x - ball.x);
                    new_pos.x = PITCH_LENGTH * 0.5 * if new_pos.x > 0.0 { 1.0 } else { -1.0 };
                    new_pos.y = ball.y + tangent * (new_pos.x - ball.x);
                }
                if new_pos.x.abs() > max_x {
                    let r = clear_dist + size;
                    let theta = ((max_x - ball.x.abs()) / r).acos();
                    let tmp_y = (r * theta.sin()).abs();
                    new_pos.x = if new_pos.x < 0.0 { -max_x } else { max_x };
                    new_pos.y = ball.y
                        + if new_pos.y < ball.y {
                            -tmp_y - 1.0e-5
                        } else {
                            tmp_y + 1.0e-5
                        };
                }
                if new_pos.y.abs() > max_y {
                    let r = clear_dist + size;
                    let theta = ((max_y - ball.y.abs()) / r).acos();
                    let tmp_x = (r * theta.sin()).abs();
                    new_pos.x = ball.x
                        + if new_pos.x < ball.x {
                            -tmp_x - 1.0e-5
                        } else {
                            tmp_x + 1.0e-5
                        };
                    new_pos.y = if new_pos.y < 0.0 { -max_y } else { max_y };
                }
                if new_pos.x.abs() > max_x || new_pos.y.abs() > max_y {
                    new_pos = (new_pos - ball).rotated(std::f64::consts::PI) + ball;
                }
                // Player::place: position, velocity and acceleration reset.
                let p = &mut self.players[i];
                p.obj.pos = new_pos;
                p.obj.vel = Vec2::ZERO;
                p.obj.accel = Vec2::ZERO;
                exist = true;
            }
            if exist {
                self.collisions();
            } else {
                break;
            }
        }
    }

    /// `Referee::checkFoul`: (charge, yellow, red).
    fn check_foul<R: Rng + ?Sized>(
        &mut self,
        tackler: PlayerId,
        foul: bool,
        rng: &mut R,
    ) -> (bool, bool, bool) {
        let mut foul_charge = false;
        let mut yellow = false;
        let mut red = false;
        let t = &self.players[tackler.index()];
        let detect_p = t.ptype.foul_detect_probability;
        let red_p = self.params.server.red_card_probability;
        let tpos = t.obj.pos;
        let tside = t.side;
        let tsize = t.obj.size;
        let ball = self.ball.obj.pos;
        let bs = self.params.server.ball_size;
        let ball_dist2 = tpos.dist2(ball);
        let ball_angle = (ball - tpos).th();
        let foul_cycles = self.params.server.foul_cycles;
        for i in 0..self.players.len() {
            let p = &self.players[i];
            if !p.enabled || p.side == tside {
                continue;
            }
            if p.obj.pos.dist2(ball) > p.kickable_area(bs).powi(2) {
                continue;
            }
            let mut pre_check = false;
            if foul {
                // Player::setFoulCharged
                let p = &mut self.players[i];
                p.foul_cycles = foul_cycles;
                p.command_done = true;
                p.state |= state::FOUL_CHARGED;
                if bernoulli(rng, detect_p) {
                    pre_check = true;
                    foul_charge = true;
                }
            }
            let p = &self.players[i];
            // rcssserver's `Player::dashed()` is `dash_cycles >= 0`: a dash in this
            // cycle (1) or the cycle before (0, after the step's decrement) counts.
            // Ours took only this cycle's, and gave 1 yellow card in 68 fouls in
            // helios-base games where rcssserver gave 7 in 57.
            if p.dash_cycles < 0 {
                continue;
            }
            let mut rel = p.obj.pos - tpos;
            if rel.r2() > ball_dist2 {
                continue;
            }
            rel = rel.rotated(-ball_angle);
            if rel.x < 0.0 || rel.y.abs() > p.obj.size + tsize {
                continue;
            }
            let body_diff = normalize_angle(p.body - ball_angle).abs();
            if body_diff > std::f64::consts::PI * 0.5 {
                continue;
            }
            if foul {
                if pre_check {
                    yellow = true;
                    if bernoulli(rng, red_p) {
                        yellow = false;
                        red = true;
                    }
                }
            } else if bernoulli(rng, detect_p) {
                foul_charge = true;
                if bernoulli(rng, red_p) {
                    yellow = true;
                }
            }
        }
        (foul_charge, yellow, red)
    }

    // ------------------------------------------------------------ TimeRef

    fn time_ref_analyse<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let pm = self.play_mode;
        if pm == PlayMode::BeforeKickOff || pm == PlayMode::TimeOver || is_stoppage(pm) {
            return;
        }
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        let half = i64::from(self.params.half_time_cycles());
        if half <= 0 {
            return;
        }
        let normal_time = self.params.normal_time_cycles();
        let maximum_time = self.params.maximum_time_cycles();
        let extra = i64::from(self.params.extra_half_time_cycles());
        let time = i64::from(self.time);
        let (l, r) = (self.teams[0].point, self.teams[1].point);
        if time >= maximum_time {
            if sp.penalty_shoot_outs && l == r {
                return; // handled by the penalty referee
            }
            self.say(RefereeMsg::TimeUp);
            self.change_play_mode(PlayMode::TimeOver);
        } else if time >= normal_time {
            let extra_count =
                i64::from(self.referee.half_time_count + 1) - i64::from(sp.nr_normal_halfs);
            if !self.teams[0].enabled() || !self.teams[1].enabled() {
                self.say(RefereeMsg::TimeUpWithoutATeam);
                self.change_play_mode(PlayMode::TimeOver);
            } else if sp.golden_goal && l != r {
                self.say(RefereeMsg::TimeUp);
                self.change_play_mode(PlayMode::TimeOver);
            } else if time >= normal_time + extra * extra_count {
                if extra_count == 0 && l != r {
                    self.say(RefereeMsg::TimeUp);
                    self.change_play_mode(PlayMode::TimeOver);
                } else {
                    self.referee.half_time_count += 1;
                    self.say(RefereeMsg::TimeExtended);
                    let side = if self.referee.half_time_count % 2 == 0 {
                        Side::Left
                    } else {
                        Side::Right
                    };
                    let count = self.referee.half_time_count;
                    self.call_half_time(side, count);
                    self.place_players_in_their_field(rng);
                }
            }
        } else if time >= half * i64::from(self.referee.half_time_count + 1) {
            self.referee.half_time_count += 1;
            let side = if self.referee.half_time_count % 2 == 0 {
                Side::Left
            } else {
                Side::Right
            };
            self.say(RefereeMsg::HalfTime);
            let count = self.referee.half_time_count;
            self.call_half_time(side, count);
            self.place_players_in_their_field(rng);
        }
    }

    // ------------------------------------------------------------ BallStuckRef

    fn ball_stuck_analyse(&mut self) {
        let area = self.params.server.ball_stuck_area;
        let drop_time = self.params.server.drop_ball_time;
        if area <= 0.0 || drop_time <= 0 {
            return;
        }
        let ball = self.ball.obj.pos;
        if self.play_mode != PlayMode::PlayOn {
            self.referee.stuck_last_ball_pos = ball;
            self.referee.stuck_counter = 0;
            return;
        }
        if ball.dist2(self.referee.stuck_last_ball_pos) <= area.powi(2) {
            self.referee.stuck_counter += 1;
            if self.referee.stuck_counter >= drop_time {
                self.referee.stuck_last_ball_pos = ball;
                self.referee.stuck_counter = 0;
                self.award_drop_ball(ball);
            }
        } else {
            self.referee.stuck_last_ball_pos = ball;
            self.referee.stuck_counter = 0;
        }
    }

    // ------------------------------------------------------------ OffsideRef

    fn offside_check_intentional_action(&mut self, kicker: PlayerId) {
        if !self.params.server.use_offside {
            return;
        }
        let area2 = self.params.server.offside_active_area_size.powi(2);
        let ball = self.ball.obj.pos;
        let hit = self
            .referee
            .offside_candidates
            .iter()
            .find(|c| {
                c.player == kicker && self.players[c.player.index()].obj.pos.dist2(ball) < area2
            })
            .copied();
        if let Some(c) = hit {
            self.referee.offside_pos = c.pos;
            self.call_offside();
        }
    }

    fn offside_analyse<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        if !self.params.server.use_offside {
            return;
        }
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        if matches!(
            pm,
            PlayMode::BeforeKickOff | PlayMode::KickOffL | PlayMode::KickOffR
        ) {
            if self.params.kick_off_offside() {
                // In the kick-off modes players on the wrong half go to its edge;
                // before kick-off, to a random spot of their own half.
                self.place_players_in_their_field(rng);
            }
            return;
        }
        for (mode, side, next) in [
            (PlayMode::OffsideL, Side::Left, PlayMode::FreeKickR),
            (PlayMode::OffsideR, Side::Right, PlayMode::FreeKickL),
        ] {
            if pm == mode {
                self.referee.after_offside_time += 1;
                if self.referee.after_offside_time > AFTER_FAULT_WAIT - CLEAR_PLAYER_TIME {
                    self.clear_players_from_ball(Some(side));
                }
                self.check_player_after_offside();
                if self.referee.after_offside_time > AFTER_FAULT_WAIT {
                    self.change_play_mode(next);
                }
                return;
            }
        }
        if pm != PlayMode::PlayOn {
            self.referee.offside_candidates.clear();
        }
    }

    /// `OffsideRef::setOffsideMark`: a kick (or touch) by an offside candidate is an
    /// offside; otherwise the kicker's team's players beyond the offside line become the
    /// candidates.
    fn offside_set_mark(&mut self, kicker: PlayerId, accel_r: f64) {
        if !self.params.server.use_offside {
            return;
        }
        let now = (self.time, self.stoppage_time);
        if self.referee.last_kick_time == Some(now) {
            self.referee.last_kicker_side = None;
            self.referee.offside_candidates.clear();
            return;
        }
        if self.referee.last_kick_time.map(|t| t.0) != Some(self.time) {
            self.referee.last_kick_accel_r = 0.0;
        }
        self.referee.last_kick_time = Some(now);
        let kside = self.players[kicker.index()].side;
        let kunum = self.players[kicker.index()].unum;
        if self.referee.last_kick_accel_r < accel_r {
            self.referee.last_kicker_side = Some(kside);
            self.referee.last_kick_accel_r = accel_r;
        }
        if let Some(c) = self
            .referee
            .offside_candidates
            .iter()
            .find(|c| c.player == kicker)
            .copied()
        {
            self.referee.offside_pos = c.pos;
            self.call_offside();
            return;
        }
        self.referee.offside_candidates.clear();
        use PlayMode::*;
        if matches!(
            self.play_mode,
            GoalKickL | GoalKickR | KickInL | KickInR | CornerKickL | CornerKickR
        ) {
            return;
        }
        let ball_x = self.ball.obj.pos.x;
        let s = sgn(kside);
        // the second-last opponent (mirrored for the right team)
        let mut first = 0.0f64;
        let mut second = 0.0f64;
        for p in self.players.iter().filter(|p| p.enabled && p.side != kside) {
            let x = p.obj.pos.x * s;
            if x > second {
                second = x;
                if second > first {
                    std::mem::swap(&mut first, &mut second);
                }
            }
        }
        let line = if second > ball_x * s {
            second
        } else {
            ball_x * s
        };
        let mut cands = Vec::new();
        for (i, p) in self.players.iter().enumerate() {
            if p.enabled && p.side == kside && p.obj.pos.x * s > line && p.unum != kunum {
                cands.push(OffsideCandidate {
                    player: PlayerId(i as u8),
                    pos: Vec2::new(line * s, p.obj.pos.y),
                });
            }
        }
        self.referee.offside_candidates = cands;
    }

    fn call_offside(&mut self) {
        if is_penalty_shoot_out(self.play_mode, None) {
            return;
        }
        let Some(kicker_side) = self.referee.last_kicker_side else {
            return;
        };
        let m = self.params.server.ckick_margin;
        let pt = RArea::centered(
            Vec2::ZERO,
            Vec2::new(PITCH_LENGTH - 2.0 * m, PITCH_WIDTH - 2.0 * m),
        );
        let g_l = RArea::centered(
            Vec2::new(-PITCH_LENGTH / 2.0 + GOAL_AREA_LENGTH / 2.0, 0.0),
            Vec2::new(GOAL_AREA_LENGTH, GOAL_AREA_WIDTH),
        );
        let g_r = RArea::centered(
            Vec2::new(PITCH_LENGTH / 2.0 - GOAL_AREA_LENGTH / 2.0, 0.0),
            Vec2::new(GOAL_AREA_LENGTH, GOAL_AREA_WIDTH),
        );
        let op = self.referee.offside_pos;
        let pos = if op.x > PITCH_LENGTH / 2.0 || g_r.contains(op) {
            Vec2::new(
                PITCH_LENGTH / 2.0 - GOAL_AREA_LENGTH,
                if op.y > 0.0 { 1.0 } else { -1.0 } * GOAL_AREA_WIDTH / 2.0,
            )
        } else if op.x < -PITCH_LENGTH / 2.0 || g_l.contains(op) {
            Vec2::new(
                -PITCH_LENGTH / 2.0 + GOAL_AREA_LENGTH,
                if op.y > 0.0 { 1.0 } else { -1.0 } * GOAL_AREA_WIDTH / 2.0,
            )
        } else if !pt.contains(op) {
            pt.nearest_edge(op)
        } else {
            op
        };
        match kicker_side {
            Side::Left => self.place_ball(PlayMode::OffsideL, Some(Side::Right), pos),
            Side::Right => self.place_ball(PlayMode::OffsideR, Some(Side::Left), pos),
        }
        self.clear_ball_catcher();
        self.referee.offside_candidates.clear();
        self.place_players_in_field();
        self.referee.after_offside_time = 0;
    }

    fn check_player_after_offside(&mut self) {
        let op = self.referee.offside_pos;
        let (center, size, offside_side) = match self.play_mode {
            PlayMode::OffsideR => (
                Vec2::new(PITCH_LENGTH / 4.0 + op.x / 2.0, 0.0),
                Vec2::new(PITCH_LENGTH / 2.0 - op.x, PITCH_WIDTH),
                Side::Right,
            ),
            PlayMode::OffsideL => (
                Vec2::new(-PITCH_LENGTH / 4.0 + op.x / 2.0, 0.0),
                Vec2::new(PITCH_LENGTH / 2.0 + op.x, PITCH_WIDTH),
                Side::Left,
            ),
            _ => return,
        };
        // rcssserver uses a fixed 2.5 m here (its `offsideActiveArea()` is commented
        // out), not `offside_active_area_size`.
        let c = CArea::new(op, 2.5);
        let fld = RArea::centered(center, size);
        let margin = self.params.server.offside_kick_margin;
        let right = self.play_mode == PlayMode::OffsideR;
        for p in self.players.iter_mut() {
            if !p.enabled || p.side != offside_side {
                continue;
            }
            if c.contains(p.obj.pos) {
                p.obj.pos = c.nearest_edge(p.obj.pos);
            }
            if !fld.contains(p.obj.pos) {
                let e = fld.nearest_v_edge(p.obj.pos);
                p.obj.pos = if right {
                    e + Vec2::new(margin, 0.0)
                } else {
                    e - Vec2::new(margin, 0.0)
                };
            }
        }
    }

    // ------------------------------------------------------------ FreeKickRef

    fn free_kick_kick_taken(&mut self, kicker: PlayerId) {
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        let kside = self.players[kicker.index()].side;
        let free_kick_faults = self.params.server.free_kick_faults;
        let proper = self.params.server.proper_goal_kicks;
        if is_goal_kick_mode(pm) {
            if (pm == PlayMode::GoalKickL && kside != Side::Left)
                || (pm == PlayMode::GoalKickR && kside != Side::Right)
            {
                let ball = self.ball.obj.pos;
                self.award_goal_kick(kside.opposite(), ball);
                self.referee.goal_kick_count = -1;
                self.referee.fk_kick_taken = false;
                return;
            }
            if self.referee.fk_kick_taken
                && let Some(taker) = self.referee.fk_kick_taker
            {
                let ball = self.ball.obj.pos;
                let tside = self.players[taker.index()].side;
                if kicker != taker {
                    if proper {
                        self.award_goal_kick(tside, ball);
                    }
                } else if self.referee.fk_kick_taker_dashes
                    != self.players[taker.index()].counters.dash
                {
                    if free_kick_faults {
                        self.add_player_state(taker, state::FREE_KICK_FAULT);
                        self.call_free_kick_fault(kside, ball);
                    } else if proper {
                        self.award_goal_kick(tside, ball);
                    }
                }
            }
            self.referee.fk_kick_taken = true;
            self.referee.fk_kick_taker = Some(kicker);
            self.referee.fk_kick_taker_dashes = self.players[kicker.index()].counters.dash;
        } else if matches!(pm, PlayMode::OffsideL | PlayMode::OffsideR) {
            // nothing
        } else if pm != PlayMode::PlayOn {
            self.referee.fk_kick_taken = true;
            self.referee.fk_kick_taker = Some(kicker);
            self.referee.fk_kick_taker_dashes = self.players[kicker.index()].counters.dash;
            self.change_play_mode(PlayMode::PlayOn);
        } else if self.referee.fk_kick_taken {
            if self.referee.fk_kick_taker == Some(kicker) && free_kick_faults {
                if self.players[kicker.index()].counters.dash > self.referee.fk_kick_taker_dashes {
                    self.add_player_state(kicker, state::FREE_KICK_FAULT);
                    let ball = self.ball.obj.pos;
                    self.call_free_kick_fault(kside, ball);
                }
            } else {
                self.referee.fk_kick_taken = false;
            }
        }
    }

    fn free_kick_ball_touched(&mut self, player: PlayerId) {
        let pside = self.players[player.index()].side;
        let pm = self.play_mode;
        if (pm == PlayMode::GoalKickL && pside != Side::Left)
            || (pm == PlayMode::GoalKickR && pside != Side::Right)
        {
            let ball = self.ball.obj.pos;
            self.award_goal_kick(pside.opposite(), ball);
            self.referee.goal_kick_count = -1;
            self.referee.fk_kick_taken = false;
            return;
        }
        if self.referee.fk_kick_taken {
            if self.referee.fk_kick_taker == Some(player) && self.params.server.free_kick_faults {
                if self.players[player.index()].counters.dash > self.referee.fk_kick_taker_dashes {
                    self.add_player_state(player, state::FREE_KICK_FAULT);
                    let ball = self.ball.obj.pos;
                    self.call_free_kick_fault(pside, ball);
                }
            } else {
                self.referee.fk_kick_taken = false;
            }
        }
    }

    fn free_kick_analyse<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        use PlayMode::*;
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        for (mode, side, next) in [
            (FreeKickFaultL, Side::Left, FreeKickR),
            (FreeKickFaultR, Side::Right, FreeKickL),
        ] {
            if pm == mode {
                self.referee.after_free_kick_fault_time += 1;
                if self.referee.after_free_kick_fault_time > AFTER_FAULT_WAIT - CLEAR_PLAYER_TIME {
                    self.clear_players_from_ball(Some(side));
                }
                if self.referee.after_free_kick_fault_time > AFTER_FAULT_WAIT {
                    self.change_play_mode(next);
                }
                return;
            }
        }
        if matches!(pm, BackPassL | BackPassR | CatchFaultL | CatchFaultR) {
            return;
        }
        let bs = self.params.server.ball_size;
        if is_goal_kick_mode(pm) {
            self.place_players_for_goal_kick();
            self.place_players_in_field();
            let ball = self.ball.obj.pos;
            if !in_penalty_area(None, ball, bs) {
                self.change_play_mode(PlayOn);
            } else if self.referee.fk_kick_taken && self.params.server.proper_goal_kicks {
                if self.ball.obj.vel.r() < self.params.server.stopped_ball_vel {
                    let taker = self.referee.fk_kick_taker;
                    if let Some(taker) = taker {
                        let tside = self.players[taker.index()].side;
                        if self.referee.goal_kick_count >= self.params.server.max_goal_kicks {
                            self.award_free_kick(tside.opposite(), ball);
                        } else {
                            self.award_goal_kick(tside, ball);
                        }
                    }
                }
            } else {
                if self.referee.fk_timer > -1 {
                    self.referee.fk_timer -= 1;
                }
                if self.referee.fk_timer == 0 {
                    self.award_drop_ball(ball);
                }
            }
            return;
        }
        if pm != PlayOn && pm != BeforeKickOff && pm != TimeOver && !is_stoppage(pm) {
            let v = self.ball.obj.vel;
            if v.x != 0.0 || v.y != 0.0 {
                self.change_play_mode(PlayOn);
            }
        }
        self.place_players_in_field();
        if pm != PlayOn
            && pm != TimeOver
            && !is_goal_kick_mode(pm)
            && (!is_stoppage(pm) || matches!(pm, AfterGoalL | AfterGoalR))
        {
            let s = opp(self.kick_off_side);
            self.clear_players_from_ball(s);
        }
        if is_free_kick_mode(pm) {
            if self.referee.fk_timer > -1 {
                self.referee.fk_timer -= 1;
            }
            if self.referee.fk_timer == 0 {
                let ball = self.ball.obj.pos;
                self.award_drop_ball(ball);
            }
        }
    }

    fn free_kick_play_mode_change(&mut self, pm: PlayMode) {
        use PlayMode::*;
        if pm != PlayOn {
            self.referee.fk_kick_taken = false;
        }
        match pm {
            KickOffL | KickInL | FreeKickL | IndirectFreeKickL | CornerKickL | GoalKickL => {
                self.clear_players_from_ball(Some(Side::Right))
            }
            KickOffR | KickInR | FreeKickR | IndirectFreeKickR | CornerKickR | GoalKickR => {
                self.clear_players_from_ball(Some(Side::Left))
            }
            DropBall => self.clear_players_from_ball(None),
            _ => {}
        }
        let drop_time = self.params.server.drop_ball_time;
        if is_goal_kick_mode(pm) {
            self.referee.fk_timer = drop_time;
            if !is_goal_kick_mode(self.play_mode) {
                self.referee.goal_kick_count = 0;
            } else {
                self.referee.goal_kick_count += 1;
            }
        } else {
            self.referee.goal_kick_count = 0;
        }
        if is_free_kick_mode(pm) {
            self.referee.fk_timer = drop_time;
        }
        if !is_free_kick_mode(pm) && !is_goal_kick_mode(pm) {
            self.referee.fk_timer = -1;
        }
        if matches!(pm, FreeKickFaultL | FreeKickFaultR) {
            self.clear_ball_catcher();
            self.referee.after_free_kick_fault_time = 0;
        }
    }

    fn call_free_kick_fault(&mut self, side: Side, pos: Vec2) {
        let pos = move_out_of_penalty(Some(side), truncate_to_pitch(pos));
        self.clear_ball_catcher();
        match side {
            Side::Left => self.place_ball(PlayMode::FreeKickFaultL, Some(Side::Right), pos),
            Side::Right => self.place_ball(PlayMode::FreeKickFaultR, Some(Side::Left), pos),
        }
        self.referee.after_free_kick_fault_time = 0;
    }

    fn place_players_for_goal_kick(&mut self) {
        let (oppside, center) = if self.play_mode == PlayMode::GoalKickL {
            (
                Side::Right,
                Vec2::new(-PITCH_LENGTH / 2.0 + PENALTY_AREA_LENGTH / 2.0, 0.0),
            )
        } else {
            (
                Side::Left,
                Vec2::new(PITCH_LENGTH / 2.0 - PENALTY_AREA_LENGTH / 2.0, 0.0),
            )
        };
        let area = RArea::centered(center, Vec2::new(PENALTY_AREA_LENGTH, PENALTY_AREA_WIDTH));
        for p in self.players.iter_mut() {
            if !p.enabled || p.side != oppside {
                continue;
            }
            let size = p.obj.size;
            let expand = RArea {
                left: area.left - size,
                right: area.right + size,
                top: area.top - size,
                bottom: area.bottom + size,
            };
            if expand.contains(p.obj.pos) {
                let mut new_pos = expand.nearest_edge(p.obj.pos);
                if new_pos.x * sgn(oppside) >= PITCH_LENGTH / 2.0 {
                    new_pos.x = (PITCH_LENGTH / 2.0 - PENALTY_AREA_LENGTH - size) * sgn(oppside);
                }
                p.obj.pos = new_pos;
            }
        }
    }

    // ------------------------------------------------------------ TouchRef

    fn touch_analyse<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.touch_analyse_impl(rng);
        self.referee.prev_ball_pos = self.ball.obj.pos;
    }

    fn touch_analyse_impl<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        if pm == PlayMode::AfterGoalL || pm == PlayMode::AfterGoalR {
            self.referee.after_goal_time += 1;
            if self.referee.after_goal_time > AFTER_GOAL_WAIT {
                let (mode, side) = if pm == PlayMode::AfterGoalL {
                    (PlayMode::KickOffR, Side::Right)
                } else {
                    (PlayMode::KickOffL, Side::Left)
                };
                self.place_ball(mode, Some(side), Vec2::ZERO);
                self.place_players_in_their_field(rng);
            }
            return;
        }
        if self.check_goal() {
            return;
        }
        if pm == PlayMode::TimeOver {
            return;
        }
        let ball = self.ball.obj.pos;
        let bs = self.params.server.ball_size;
        if ball.x.abs() > PITCH_LENGTH * 0.5 + bs {
            let side = self
                .referee
                .last_touched
                .map(|p| self.players[p.index()].side);
            if ball.x > PITCH_LENGTH * 0.5 + bs {
                if side == Some(Side::Right) {
                    self.award_corner_kick(Side::Left, ball);
                } else if self.ball_catcher.is_none() {
                    self.award_goal_kick(Side::Right, ball);
                }
            } else if ball.x < PITCH_LENGTH * 0.5 - bs {
                if side == Some(Side::Left) {
                    self.award_corner_kick(Side::Right, ball);
                } else if self.ball_catcher.is_none() {
                    self.award_goal_kick(Side::Left, ball);
                }
            }
        } else if ball.y.abs() > PITCH_WIDTH * 0.5 + bs {
            match self
                .referee
                .last_touched
                .map(|p| self.players[p.index()].side)
            {
                None => self.award_drop_ball(ball),
                Some(side) => self.award_kick_in(side.opposite(), ball),
            }
        }
    }

    fn touch_kick_taken(&mut self, kicker: PlayerId, accel_r: f64) {
        let bs = self.params.server.ball_size;
        if self.ball.obj.pos.x.abs() > PITCH_LENGTH * 0.5 + bs {
            return;
        }
        if self.play_mode == PlayMode::PlayOn
            && self.referee.last_indirect_kicker.is_some()
            && self.referee.last_indirect_kicker != Some(kicker)
        {
            self.referee.last_indirect_kicker = None;
            self.referee.indirect_mode = false;
        }
        if self.referee.indirect_mode {
            self.referee.last_indirect_kicker = Some(kicker);
        }
        if self.referee.last_touched_time == self.time
            && self.referee.last_touched_accel_r <= accel_r
        {
            self.referee.last_touched = Some(kicker);
            self.referee.last_touched_accel_r = accel_r;
        } else if self.referee.last_touched_time < self.time {
            self.referee.last_touched = Some(kicker);
            self.referee.last_touched_time = self.time;
            self.referee.last_touched_accel_r = accel_r;
        }
    }

    fn touch_ball_touched(&mut self, player: PlayerId) {
        self.touch_kick_taken(player, 0.0);
    }

    fn touch_play_mode_change(&mut self, pm: PlayMode) {
        if pm != PlayMode::PlayOn {
            self.referee.last_touched = None;
        }
        if matches!(
            pm,
            PlayMode::IndirectFreeKickL | PlayMode::IndirectFreeKickR
        ) {
            self.referee.last_indirect_kicker = None;
            self.referee.indirect_mode = true;
        } else if pm != PlayMode::PlayOn && pm != PlayMode::DropBall {
            self.referee.last_indirect_kicker = None;
            self.referee.indirect_mode = false;
        }
    }

    /// `TouchRef::checkGoal`.
    fn check_goal(&mut self) -> bool {
        let pm = self.play_mode;
        if matches!(
            pm,
            PlayMode::AfterGoalL | PlayMode::AfterGoalR | PlayMode::TimeOver
        ) {
            return false;
        }
        if self.referee.indirect_mode {
            return false;
        }
        let bs = self.params.server.ball_size;
        if self.ball.obj.pos.x.abs() <= PITCH_LENGTH * 0.5 + bs {
            return false;
        }
        let prev = self.referee.prev_ball_pos;
        let catcher_side = self.ball_catcher.map(|c| self.players[c.index()].side);
        let golden = self.params.server.half_time >= 0
            && self.params.server.golden_goal
            && i64::from(self.time) >= self.params.normal_time_cycles();
        for (goal_side, scorer, mode) in [
            (Side::Left, Side::Right, PlayMode::AfterGoalR),
            (Side::Right, Side::Left, PlayMode::AfterGoalL),
        ] {
            if (catcher_side.is_none() || catcher_side == Some(goal_side))
                && self.cross_goal_line(goal_side, prev)
                && !is_penalty_shoot_out(pm, None)
            {
                self.add_goal(scorer);
                let score = self.teams[side_index(scorer)].point;
                self.say(RefereeMsg::Goal {
                    side: scorer,
                    score,
                });
                self.referee.after_goal_time = 0;
                let ball = self.ball.obj.pos;
                self.place_ball_side(Some(goal_side), ball);
                if golden {
                    self.change_play_mode(PlayMode::TimeOver);
                } else {
                    self.change_play_mode(mode);
                }
                return true;
            }
        }
        false
    }

    // ------------------------------------------------------------ CatchRef

    fn catch_kick_taken(&mut self, kicker: PlayerId) {
        match self.players[kicker.index()].side {
            Side::Left => self.referee.team_l_touched = true,
            Side::Right => self.referee.team_r_touched = true,
        }
        if self.referee.team_l_touched && self.referee.team_r_touched {
            self.referee.last_back_passer = None;
            self.referee.before_last_back_passer = None;
            return;
        }
        if self.referee.last_back_passer != Some(kicker) {
            self.referee.before_last_back_passer = self.referee.last_back_passer;
            self.referee.last_back_passer = Some(kicker);
        }
        self.referee.last_back_passer_time = self.time;
    }

    fn catch_ball_touched(&mut self, player: PlayerId) {
        match self.players[player.index()].side {
            Side::Left => self.referee.team_l_touched = true,
            Side::Right => self.referee.team_r_touched = true,
        }
        if self.referee.team_l_touched && self.referee.team_r_touched {
            self.referee.before_last_back_passer = None;
            self.referee.last_back_passer = None;
        }
    }

    fn team_of(&self, id: Option<PlayerId>) -> Option<Side> {
        id.map(|p| self.players[p.index()].side)
    }

    fn catch_ball_caught(&mut self, catcher: PlayerId) {
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        let cside = self.players[catcher.index()].side;
        let ball = self.ball.obj.pos;
        let bs = self.params.server.ball_size;
        let counting = !matches!(
            pm,
            PlayMode::AfterGoalL | PlayMode::AfterGoalR | PlayMode::TimeOver
        );
        if counting && !in_penalty_area(Some(cside), ball, bs) {
            self.call_catch_fault(cside, ball);
            return;
        }
        if self.params.server.back_passes
            && counting
            && self.team_of(self.referee.last_back_passer) == Some(cside)
        {
            let last = self.referee.last_back_passer;
            let before_side = self.team_of(self.referee.before_last_back_passer);
            if last == Some(catcher) && before_side.is_some() && before_side != Some(cside) {
                // the goalie itself kicked last, after an opponent: no back pass
            } else if self.time == self.referee.last_back_passer_time
                && (before_side.is_none() || before_side != Some(cside))
            {
                // kick and catch in the same cycle: no back pass
            } else if let Some(passer) = last {
                self.add_player_state(passer, state::BACK_PASS);
                self.call_back_pass(cside);
                return;
            }
        }
        self.referee.last_back_passer = None;
        self.referee.before_last_back_passer = None;
        self.award_free_kick(cside, ball);
    }

    fn catch_ball_punched(&mut self, catcher: PlayerId) {
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        let cside = self.players[catcher.index()].side;
        let ball = self.ball.obj.pos;
        let bs = self.params.server.ball_size;
        let counting = !matches!(
            pm,
            PlayMode::AfterGoalL | PlayMode::AfterGoalR | PlayMode::TimeOver
        );
        if counting && !in_penalty_area(Some(cside), ball, bs) {
            self.call_catch_fault(cside, ball);
            return;
        }
        if counting
            && self.time != self.referee.last_back_passer_time
            && self.team_of(self.referee.last_back_passer) == Some(cside)
            && self.params.server.back_passes
        {
            let before_side = self.team_of(self.referee.before_last_back_passer);
            if self.referee.last_back_passer == Some(catcher)
                && before_side.is_some()
                && before_side != Some(cside)
            {
                // no back pass
            } else if let Some(passer) = self.referee.last_back_passer {
                self.add_player_state(passer, state::BACK_PASS);
                self.call_back_pass(cside);
            }
            return;
        }
        self.referee.last_back_passer = None;
        self.referee.before_last_back_passer = None;
    }

    fn catch_analyse<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        use PlayMode::*;
        let pm = self.play_mode;
        self.referee.team_l_touched = false;
        self.referee.team_r_touched = false;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        // back pass -> indirect free kick; catch fault -> free kick
        for (mode, side, next, back) in [
            (BackPassL, Side::Left, IndirectFreeKickR, true),
            (BackPassR, Side::Right, IndirectFreeKickL, true),
            (CatchFaultL, Side::Left, FreeKickR, false),
            (CatchFaultR, Side::Right, FreeKickL, false),
        ] {
            if pm == mode {
                let t = if back {
                    &mut self.referee.after_back_pass_time
                } else {
                    &mut self.referee.after_catch_fault_time
                };
                *t += 1;
                let t = *t;
                if t > AFTER_FAULT_WAIT - CLEAR_PLAYER_TIME {
                    self.clear_players_from_ball(Some(side));
                }
                if t > AFTER_FAULT_WAIT {
                    self.change_play_mode(next);
                }
                return;
            }
        }
        if let Some(c) = self.ball_catcher {
            let cside = self.players[c.index()].side;
            let ball = self.ball.obj.pos;
            if pm != AfterGoalL
                && pm != AfterGoalR
                && pm != TimeOver
                && !in_penalty_area(Some(cside), ball, self.params.server.ball_size)
            {
                self.call_catch_fault(cside, ball);
            }
        }
    }

    fn catch_play_mode_change(&mut self, pm: PlayMode) {
        if pm != PlayMode::PlayOn {
            self.referee.before_last_back_passer = None;
            self.referee.last_back_passer = None;
        }
        // rcssserver tests `PM_Back_Pass_Left || PM_Back_Pass_Left` (and the same for
        // the catch fault): only the left modes reset here; the right ones are reset by
        // callBackPass / callCatchFault.
        if pm == PlayMode::BackPassL {
            self.clear_ball_catcher();
            self.referee.after_back_pass_time = 0;
        } else if pm == PlayMode::CatchFaultL {
            self.clear_ball_catcher();
            self.referee.after_catch_fault_time = 0;
        }
    }

    fn call_back_pass(&mut self, side: Side) {
        let pos = move_out_of_goal_area(Some(side), truncate_to_pitch(self.ball.obj.pos));
        self.clear_ball_catcher();
        match side {
            Side::Left => self.place_ball(PlayMode::BackPassL, Some(Side::Right), pos),
            Side::Right => self.place_ball(PlayMode::BackPassR, Some(Side::Left), pos),
        }
        self.referee.last_back_passer = None;
        self.referee.after_back_pass_time = 0;
    }

    fn call_catch_fault(&mut self, side: Side, pos: Vec2) {
        let pos = move_out_of_penalty(Some(side), truncate_to_pitch(pos));
        self.clear_ball_catcher();
        match side {
            Side::Left => self.place_ball(PlayMode::CatchFaultL, Some(Side::Right), pos),
            Side::Right => self.place_ball(PlayMode::CatchFaultR, Some(Side::Left), pos),
        }
        self.referee.after_catch_fault_time = 0;
    }

    // ------------------------------------------------------------ FoulRef

    fn foul_tackle_taken<R: Rng + ?Sized>(&mut self, tackler: PlayerId, foul: bool, rng: &mut R) {
        if is_penalty_shoot_out(self.play_mode, None) || self.params.server.keepaway {
            return;
        }
        let (charge, yellow, red) = self.check_foul(tackler, foul, rng);
        if red {
            self.call_foul(tackler);
            self.red_card(tackler);
        } else if yellow {
            self.call_foul(tackler);
            self.yellow_card(tackler);
        } else if charge {
            self.call_foul(tackler);
        }
    }

    fn foul_analyse<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        use PlayMode::*;
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        let bs = self.params.server.ball_size;
        for (modes, side, ind, direct) in [
            (
                [FoulChargeL, FoulPushL],
                Side::Left,
                IndirectFreeKickR,
                FreeKickR,
            ),
            (
                [FoulChargeR, FoulPushR],
                Side::Right,
                IndirectFreeKickL,
                FreeKickL,
            ),
        ] {
            if modes.contains(&pm) {
                self.referee.after_foul_time += 1;
                if self.referee.after_foul_time > AFTER_FAULT_WAIT - CLEAR_PLAYER_TIME {
                    self.clear_players_from_ball(Some(side));
                }
                if self.referee.after_foul_time > AFTER_FAULT_WAIT {
                    if in_penalty_area(Some(side), self.ball.obj.pos, bs) {
                        self.change_play_mode(ind);
                    } else {
                        self.change_play_mode(direct);
                    }
                }
                return;
            }
        }
    }

    fn call_foul(&mut self, tackler: PlayerId) {
        let t = &self.players[tackler.index()];
        let tside = t.side;
        let pos = move_out_of_goal_area(None, truncate_to_pitch(t.obj.pos));
        self.clear_ball_catcher();
        match tside {
            Side::Left => {
                let pos = move_out_of_penalty(Some(Side::Right), pos);
                self.place_ball(PlayMode::FoulChargeL, Some(Side::Right), pos);
            }
            Side::Right => {
                let pos = move_out_of_penalty(Some(Side::Left), pos);
                self.place_ball(PlayMode::FoulChargeR, Some(Side::Left), pos);
            }
        }
        self.punish_foul_play(tackler);
        self.referee.after_foul_time = 0;
    }

    // ------------------------------------------------------------ IllegalDefenseRef

    fn illegal_defense_kick_taken(&mut self, kicker: PlayerId) {
        if !self.params.use_illegal_defense() {
            return;
        }
        let kside = self.players[kicker.index()].side;
        if self.referee.id_last_kick_time == Some(self.time)
            && (Some(kside) != self.referee.id_last_kicker_side
                || self.referee.id_last_kicker_side.is_none())
        {
            self.referee.id_last_kicker_side = None;
            return;
        }
        self.referee.id_last_kick_time = Some(self.time);
        self.referee.id_last_kicker_side = Some(kside);
    }

    fn illegal_defense_analyse<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        use PlayMode::*;
        if !self.params.use_illegal_defense() {
            return;
        }
        let pm = self.play_mode;
        if is_penalty_shoot_out(pm, None) {
            return;
        }
        if pm != PlayOn && pm != IllegalDefenseL && pm != IllegalDefenseR {
            return;
        }
        for (mode, side, next) in [
            (IllegalDefenseL, Side::Left, FreeKickR),
            (IllegalDefenseR, Side::Right, FreeKickL),
        ] {
            if pm == mode {
                self.referee.after_illegal_defense_time += 1;
                if self.referee.after_illegal_defense_time > AFTER_FAULT_WAIT - CLEAR_PLAYER_TIME {
                    self.clear_players_from_ball(Some(side));
                }
                if self.referee.after_illegal_defense_time > AFTER_FAULT_WAIT {
                    self.change_play_mode(next);
                }
                return;
            }
        }
        let sp = &self.params.server;
        let ball_x = self.ball.obj.pos.x;
        let mut left = 0;
        let mut right = 0;
        for p in self.players.iter().filter(|p| p.enabled) {
            if ball_x < 0.0 && self.referee.id_last_kicker_side == Some(Side::Right) {
                if p.side == Side::Left
                    && p.obj.pos.x < -PITCH_LENGTH / 2.0 + sp.illegal_defense_dist_x
                {
                    left += 1;
                }
            } else if ball_x > 0.0
                && self.referee.id_last_kicker_side == Some(Side::Left)
                && p.side == Side::Right
                && p.obj.pos.x > PITCH_LENGTH / 2.0 - sp.illegal_defense_dist_x
            {
                right += 1;
            }
        }
        let number = sp.illegal_defense_number;
        let duration = sp.illegal_defense_duration;
        if left >= number {
            self.referee.left_illegal_counter += 1;
        } else {
            self.referee.left_illegal_counter = 0;
        }
        if right >= number {
            self.referee.right_illegal_counter += 1;
        } else {
            self.referee.right_illegal_counter = 0;
        }
        if self.referee.left_illegal_counter > duration {
            self.clear_ball_catcher();
            // IllegalDefenseRef::calculateFreeKickPositon: a fixed (-41.5, 0)
            self.place_ball(IllegalDefenseL, Some(Side::Right), Vec2::new(-41.5, 0.0));
            self.referee.left_illegal_counter = 0;
            self.referee.after_illegal_defense_time = 0;
        }
        if self.referee.right_illegal_counter > duration {
            self.clear_ball_catcher();
            self.place_ball(IllegalDefenseR, Some(Side::Left), Vec2::new(41.5, 0.0));
            self.referee.right_illegal_counter = 0;
            self.referee.after_illegal_defense_time = 0;
        }
    }

    // ------------------------------------------------------------ PenaltyRef

    fn pen_side_sign(&self) -> f64 {
        self.referee.pen_side.map_or(0.0, sgn)
    }

    fn penalty_analyse<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.start_penalty_shootout(rng);
        self.penalty_analyse_impl(rng);
        self.referee.pen_prev_ball_pos = self.ball.obj.pos;
    }

    fn start_penalty_shootout<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let sp = &self.params.server;
        let time = i64::from(self.time);
        if !self.referee.pen_first_time_done
            && sp.penalty_shoot_outs
            && self.play_mode != PlayMode::BeforeKickOff
            && self.teams[0].point == self.teams[1].point
            && ((sp.half_time < 0 && sp.nr_normal_halfs + sp.nr_extra_halfs == 0)
                || (sp.half_time >= 0 && time >= self.params.maximum_time_cycles()))
        {
            let pen_side = if drand(rng, 0.0, 1.0) < 0.5 {
                Side::Left
            } else {
                Side::Right
            };
            self.referee.pen_side = Some(pen_side);
            self.clear_ball_catcher();
            self.say(RefereeMsg::PenaltyOnfield(pen_side));
            self.referee.cur_pen_taker = Some(if drand(rng, 0.0, 1.0) < 0.5 {
                Side::Left
            } else {
                Side::Right
            });
            let keeper_side = pen_side.opposite();
            for p in self.players.iter_mut() {
                if p.enabled && p.side == keeper_side && p.goalie {
                    p.obj.pos = Vec2::new(-sgn(pen_side) * (PITCH_LENGTH / 2.0 - 10.0), 10.0);
                }
            }
            self.penalty_init();
            self.referee.pen_first_time_done = true;
        }
    }

    fn penalty_analyse_impl<R: Rng + ?Sized>(&mut self, _rng: &mut R) {
        use PlayMode::*;
        let pm = self.play_mode;
        if !is_penalty_shoot_out(pm, None) {
            return;
        }
        if self.referee.pen_timeover {
            self.change_play_mode(TimeOver);
            return;
        }
        let mut check_l = self.penalty_check_players(Side::Left);
        let mut check_r = self.penalty_check_players(Side::Right);
        if self.params.server.pen_coach_moves_players
            && matches!(
                pm,
                PenaltyReadyL | PenaltyReadyR | PenaltyTakenL | PenaltyTakenR
            )
        {
            if !check_l {
                self.penalty_place_all_players(Side::Left);
            }
            if !check_r {
                self.penalty_place_all_players(Side::Right);
            }
            check_l = true;
            check_r = true;
        }
        if self.referee.pen_timer < 0 {
            tracing::warn!("penalty referee: negative timer");
        } else if self.referee.pen_timer == 0 {
            self.penalty_handle_timeout(check_l, check_r);
        } else {
            self.penalty_handle_timer(check_l, check_r);
        }
    }

    fn penalty_handle_timeout(&mut self, mut check_l: bool, mut check_r: bool) {
        use PlayMode::*;
        let pm = self.play_mode;
        if self.params.server.pen_coach_moves_players && matches!(pm, PenaltySetupL | PenaltySetupR)
        {
            if !check_l {
                self.penalty_place_all_players(Side::Left);
            }
            if !check_r {
                self.penalty_place_all_players(Side::Right);
            }
            check_l = true;
            check_r = true;
        }
        let taker = self.referee.cur_pen_taker;
        if matches!(
            pm,
            PenaltyMissL | PenaltyScoreL | PenaltyMissR | PenaltyScoreR
        ) {
            self.penalty_init();
        } else if check_l && check_r {
            match pm {
                PenaltySetupL => self.change_play_mode(PenaltyReadyL),
                PenaltySetupR => self.change_play_mode(PenaltyReadyR),
                PenaltyTakenL | PenaltyReadyL => self.penalty_miss(Side::Left),
                PenaltyTakenR | PenaltyReadyR => self.penalty_miss(Side::Right),
                _ => {}
            }
        } else if taker == Some(Side::Left) {
            self.penalty_foul(if !check_l { Side::Left } else { Side::Right });
        } else if taker == Some(Side::Right) {
            self.penalty_foul(if !check_r { Side::Right } else { Side::Left });
        }
    }

    fn penalty_handle_timer(&mut self, check_l: bool, check_r: bool) {
        use PlayMode::*;
        let pm = self.play_mode;
        self.referee.pen_timer -= 1;
        if matches!(
            pm,
            PenaltyScoreL | PenaltyScoreR | PenaltyMissL | PenaltyMissR
        ) {
            let ball = self.ball.obj.pos;
            let taker = self.referee.cur_pen_taker;
            self.place_ball_side(taker, ball);
            return;
        }
        let pen_side = self.referee.pen_side.unwrap_or(Side::Left);
        if check_l && check_r {
            let prev = self.referee.pen_prev_ball_pos;
            if self.cross_goal_line(pen_side, prev) {
                if pm == PenaltyTakenL {
                    self.penalty_score(Side::Left);
                } else if pm == PenaltyTakenR {
                    self.penalty_score(Side::Right);
                }
                let ball = self.ball.obj.pos;
                self.place_ball_side(Some(pen_side), ball);
            } else {
                let ball = self.ball.obj.pos;
                let bs = self.params.server.ball_size;
                if ball.x.abs() > PITCH_LENGTH * 0.5 + bs || ball.y.abs() > PITCH_WIDTH * 0.5 + bs {
                    self.place_ball_side(Some(pen_side), ball);
                    if pm == PenaltyTakenL {
                        self.penalty_miss(Side::Left);
                    } else if pm == PenaltyTakenR {
                        self.penalty_miss(Side::Right);
                    }
                }
            }
        } else if matches!(
            pm,
            PenaltyReadyL | PenaltyReadyR | PenaltyTakenL | PenaltyTakenR
        ) {
            if self.params.server.pen_coach_moves_players {
                if !check_l {
                    self.penalty_place_all_players(Side::Left);
                }
                if !check_r {
                    self.penalty_place_all_players(Side::Right);
                }
            } else if self.referee.cur_pen_taker == Some(Side::Left) {
                self.penalty_foul(if !check_l { Side::Left } else { Side::Right });
            } else if self.referee.cur_pen_taker == Some(Side::Right) {
                self.penalty_foul(if !check_r { Side::Right } else { Side::Left });
            }
        }
    }

    fn penalty_ball_caught(&mut self, catcher: PlayerId) {
        use PlayMode::*;
        let pm = self.play_mode;
        if !is_penalty_shoot_out(pm, None) {
            return;
        }
        let taker = self.referee.cur_pen_taker.unwrap_or(Side::Left);
        let cside = self.players[catcher.index()].side;
        let bs = self.params.server.ball_size;
        if matches!(pm, PenaltyTakenL | PenaltyTakenR) {
            // by the taker's own goalie, or outside the penalty area: a foul
            if cside == taker || !in_penalty_area(self.referee.pen_side, self.ball.obj.pos, bs) {
                self.penalty_foul(taker.opposite());
            } else {
                self.penalty_miss(taker);
            }
        } else if matches!(pm, PenaltyReadyL | PenaltyReadyR) {
            self.penalty_foul(cside);
        }
        let ball = self.ball.obj.pos;
        self.place_ball_side(None, ball);
    }

    fn penalty_kick_taken(&mut self, kicker: PlayerId) {
        use PlayMode::*;
        let pm = self.play_mode;
        if !is_penalty_shoot_out(pm, None) {
            return;
        }
        let taker = self.referee.cur_pen_taker.unwrap_or(Side::Left);
        let k = &self.players[kicker.index()];
        let (kside, kunum, kgoalie) = (k.side, k.unum, k.goalie);
        if self.ball_catcher.is_some() {
            tracing::debug!("player kicked and goalie caught at the same time");
        } else if matches!(pm, PenaltySetupL | PenaltySetupR) {
            self.penalty_foul(kside);
        } else if !self.params.server.pen_allow_mult_kicks
            && matches!(pm, PenaltyTakenL | PenaltyTakenR)
            && kside == taker
        {
            self.penalty_foul(taker);
        } else if matches!(
            pm,
            PenaltyReadyL | PenaltyTakenL | PenaltyReadyR | PenaltyTakenR
        ) {
            let taken = match taker {
                Side::Left => &self.referee.left_pen_taken,
                Side::Right => &self.referee.right_pen_taken,
            };
            let last_side = self.team_of(self.referee.pen_last_taker);
            // a taker who already took a kick, or another kicker of the taking team
            if (matches!(pm, PenaltyReadyL | PenaltyReadyR)
                && kside == taker
                && taken.contains(&kunum))
                || (last_side == Some(taker) && self.referee.pen_last_taker != Some(kicker))
            {
                self.penalty_foul(taker);
            } else if kside != taker && !kgoalie {
                self.penalty_foul(taker.opposite());
            } else {
                self.referee.pen_last_taker = Some(kicker);
            }
        }
        let pm = self.play_mode;
        if pm == PenaltyReadyL {
            self.referee.left_pen_taken.insert(kunum);
            if self.referee.left_pen_taken.len() == MAX_PLAYER {
                self.referee.left_pen_taken.clear();
            }
            self.change_play_mode(PenaltyTakenL);
        } else if pm == PenaltyReadyR {
            self.referee.right_pen_taken.insert(kunum);
            if self.referee.right_pen_taken.len() == MAX_PLAYER {
                self.referee.right_pen_taken.clear();
            }
            self.change_play_mode(PenaltyTakenR);
        } else if pm != PenaltyTakenL && pm != PenaltyTakenR {
            let ball = self.ball.obj.pos;
            let ps = self.referee.pen_side;
            self.place_ball_side(ps, ball);
        }
    }

    fn penalty_tackle_taken<R: Rng + ?Sized>(
        &mut self,
        tackler: PlayerId,
        foul: bool,
        rng: &mut R,
    ) {
        if !is_penalty_shoot_out(self.play_mode, None) {
            return;
        }
        let (c, y, r) = self.check_foul(tackler, foul, rng);
        let taker = self.referee.cur_pen_taker.unwrap_or(Side::Left);
        if c || y || r {
            if self.players[tackler.index()].side == taker {
                self.penalty_foul(taker);
            } else {
                self.penalty_foul(taker.opposite());
            }
        } else {
            self.penalty_kick_taken(tackler);
        }
    }

    fn penalty_play_mode_change(&mut self, pm: PlayMode) {
        use PlayMode::*;
        if !is_penalty_shoot_out(self.play_mode, None) {
            return;
        }
        let sp = &self.params.server;
        match pm {
            PenaltySetupL | PenaltySetupR => {
                self.referee.pen_last_taker = None;
                self.referee.pen_timer = sp.pen_setup_wait;
            }
            PenaltyReadyL | PenaltyReadyR => {
                self.referee.pen_last_taker = None;
                self.referee.pen_timer = sp.pen_ready_wait;
            }
            PenaltyTakenL | PenaltyTakenR => self.referee.pen_timer = sp.pen_taken_wait,
            PenaltyMissL | PenaltyMissR | PenaltyScoreL | PenaltyScoreR => {
                self.referee.pen_last_taker = None;
                self.referee.pen_timer = sp.pen_before_setup_wait;
            }
            _ => self.referee.pen_last_taker = None,
        }
    }

    fn penalty_init(&mut self) {
        let taker = match self.referee.cur_pen_taker {
            Some(Side::Left) => Side::Right,
            _ => Side::Left,
        };
        self.referee.cur_pen_taker = Some(taker);
        let pm = match taker {
            Side::Left => PlayMode::PenaltySetupL,
            Side::Right => PlayMode::PenaltySetupR,
        };
        let x = -self.pen_side_sign() * (PITCH_LENGTH / 2.0 - self.params.server.pen_dist_x);
        self.place_ball(pm, None, Vec2::new(x, 0.0));
    }

    fn penalty_score(&mut self, side: Side) {
        self.change_play_mode(match side {
            Side::Right => PlayMode::PenaltyScoreR,
            Side::Left => PlayMode::PenaltyScoreL,
        });
        let t = &mut self.teams[side_index(side)];
        if t.enabled() {
            t.pen_point += 1;
            t.pen_taken += 1;
        }
        self.referee.pen_nr_taken += 1;
        self.penalty_check_score();
    }

    fn penalty_miss(&mut self, side: Side) {
        self.change_play_mode(match side {
            Side::Left => PlayMode::PenaltyMissL,
            Side::Right => PlayMode::PenaltyMissR,
        });
        self.referee.pen_nr_taken += 1;
        let t = &mut self.teams[side_index(side)];
        if t.enabled() {
            t.pen_taken += 1;
        }
        self.penalty_check_score();
    }

    fn penalty_foul(&mut self, side: Side) {
        self.say(RefereeMsg::PenaltyFoul(side));
        let taker = self.referee.cur_pen_taker;
        if Some(side) == taker {
            self.penalty_miss(side);
        } else {
            self.penalty_score(side.opposite());
        }
    }

    fn penalty_check_score(&mut self) {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        let taken = self.referee.pen_nr_taken;
        let (lp, rp) = (
            self.teams[0].pen_point as i32,
            self.teams[1].pen_point as i32,
        );
        if taken > 2 * sp.pen_nr_kicks {
            if taken % 2 == 0 && lp != rp {
                self.say(RefereeMsg::PenaltyWinner(if lp > rp {
                    Side::Left
                } else {
                    Side::Right
                }));
                self.referee.pen_timeover = true;
            }
        } else if taken > 2 * (sp.pen_max_extra_kicks + sp.pen_nr_kicks) {
            // (unreachable in rcssserver as well: the first branch catches it)
            self.say(RefereeMsg::PenaltyDraw);
            self.referee.pen_timeover = true;
        } else {
            let left_kicks = sp.pen_nr_kicks - taken / 2;
            let mut max_l = lp + left_kicks;
            let mut max_r = rp + left_kicks;
            if taken % 2 == 1 {
                match self.referee.cur_pen_taker {
                    Some(Side::Left) => max_l -= 1,
                    Some(Side::Right) => max_r -= 1,
                    None => {}
                }
            }
            if max_l < rp {
                self.say(RefereeMsg::PenaltyWinner(Side::Right));
                self.change_play_mode(PlayMode::TimeOver);
            } else if max_r < lp {
                self.say(RefereeMsg::PenaltyWinner(Side::Left));
                self.referee.pen_timeover = true;
            }
        }
    }

    fn penalty_check_players(&self, side: Side) -> bool {
        use PlayMode::*;
        let pm = self.play_mode;
        if matches!(
            pm,
            PenaltyMissL | PenaltyMissR | PenaltyScoreL | PenaltyScoreR
        ) {
            return true;
        }
        let mut outside = 0;
        let mut outside_player = None;
        let mut goalie = None;
        for (i, p) in self.players.iter().enumerate() {
            if !p.enabled || p.side != side {
                continue;
            }
            if p.goalie {
                goalie = Some(i);
                continue;
            }
            let c = CArea::new(Vec2::ZERO, KICK_OFF_CLEAR_DISTANCE - p.obj.size);
            if !c.contains(p.obj.pos) {
                outside += 1;
                outside_player = Some(i);
            }
        }
        let Some(g) = goalie else {
            return false;
        };
        let gpos = self.players[g].obj.pos;
        let ball = self.ball.obj.pos;
        let mut check = true;
        if Some(side) == self.referee.cur_pen_taker {
            if outside == 0 {
                if matches!(pm, PenaltySetupL | PenaltySetupR) && gpos.dist(ball) <= 2.0 {
                    outside_player = Some(g);
                }
            } else if gpos.x.abs() < PITCH_LENGTH / 2.0 - 1.5
                || gpos.y.abs() < PENALTY_AREA_WIDTH / 2.0 - 1.5
                || outside > 1
            {
                // the goalie not outside the field, or more than the taker outside the
                // circle
                check = false;
            } else if matches!(pm, PenaltySetupL | PenaltySetupR)
                && outside == 1
                && let Some(o) = outside_player
                && self.players[o].obj.pos.dist(ball) > 2.0
            {
                check = false;
            }
        } else {
            if !matches!(pm, PenaltyTakenL | PenaltyTakenR)
                && (gpos.x.abs() < PITCH_LENGTH / 2.0 - self.params.server.pen_max_goalie_dist_x
                    || gpos.y.abs() > self.params.server.goal_width * 0.5)
            {
                check = false;
            }
            if outside != 0 {
                check = false;
            }
        }
        if check && let Some(o) = outside_player {
            // in the setup, a player who already took a kick
            let unum = self.players[o].unum;
            if (side == Side::Left
                && pm == PenaltySetupL
                && self.referee.left_pen_taken.contains(&unum))
                || (side == Side::Right
                    && pm == PenaltySetupR
                    && self.referee.right_pen_taken.contains(&unum))
            {
                check = false;
            }
        }
        check
    }

    fn penalty_place_all_players(&mut self, side: Side) {
        if Some(side) == self.referee.cur_pen_taker {
            self.place_taker_team_players();
        } else {
            self.place_other_team_players();
        }
    }

    fn candidate_taker(&self) -> Option<PlayerId> {
        let taker = self.referee.cur_pen_taker?;
        let taken = match taker {
            Side::Left => &self.referee.left_pen_taken,
            Side::Right => &self.referee.right_pen_taken,
        };
        let ball = self.ball.obj.pos;
        let mut candidate = None;
        let mut goalie = None;
        let mut min_d2 = f64::MAX;
        for (i, p) in self.players.iter().enumerate() {
            if !p.enabled || p.side != taker || taken.contains(&p.unum) {
                continue;
            }
            if p.goalie {
                goalie = Some(PlayerId(i as u8));
                continue;
            }
            let d2 = p.obj.pos.dist2(ball);
            if d2 < min_d2 {
                min_d2 = d2;
                candidate = Some(PlayerId(i as u8));
            }
        }
        candidate.or(goalie)
    }

    fn place_taker_team_players(&mut self) {
        let taken = matches!(
            self.play_mode,
            PlayMode::PenaltyTakenL | PlayMode::PenaltyTakenR
        );
        let taker = self
            .referee
            .pen_last_taker
            .or_else(|| self.candidate_taker());
        let ps = self.pen_side_sign();
        let wait_b = Vec2::new(-ps * (PITCH_LENGTH / 2.0 + 2.0), 25.0);
        let wait_t = Vec2::new(-ps * (PITCH_LENGTH / 2.0 + 2.0), -25.0);
        let ball = self.ball.obj.pos;
        let cur = self.referee.cur_pen_taker;
        for i in 0..self.players.len() {
            let p = &mut self.players[i];
            if !p.enabled || Some(p.side) != cur {
                continue;
            }
            if Some(PlayerId(i as u8)) == taker {
                if !taken && p.obj.pos.dist(ball) > 2.0 {
                    p.obj.pos = CArea::new(ball, 2.0).nearest_edge(p.obj.pos);
                }
            } else if p.goalie {
                let c = CArea::new(if p.obj.pos.y > 0.0 { wait_b } else { wait_t }, 2.0);
                if !c.contains(p.obj.pos) {
                    p.obj.pos = c.nearest_edge(p.obj.pos);
                }
            } else {
                let c = CArea::new(Vec2::ZERO, KICK_OFF_CLEAR_DISTANCE - p.obj.size);
                if !c.contains(p.obj.pos) {
                    p.obj.pos = c.nearest_edge(p.obj.pos);
                }
            }
        }
    }

    fn place_other_team_players(&mut self) {
        let taken = matches!(
            self.play_mode,
            PlayMode::PenaltyTakenL | PlayMode::PenaltyTakenR
        );
        let dist = self.params.server.pen_max_goalie_dist_x;
        let pen_side = self.referee.pen_side;
        let goalie_line = if pen_side == Some(Side::Left) {
            -PITCH_LENGTH / 2.0 + dist
        } else {
            PITCH_LENGTH / 2.0 - dist
        };
        let cur = self.referee.cur_pen_taker;
        for p in self.players.iter_mut() {
            if !p.enabled || Some(p.side) == cur {
                continue;
            }
            if p.goalie {
                if !taken {
                    if pen_side == Some(Side::Left) {
                        if p.obj.pos.x - goalie_line > 0.0 {
                            p.obj.pos = Vec2::new(goalie_line - 1.5, 0.0);
                        }
                    } else if p.obj.pos.x - goalie_line < 0.0 {
                        p.obj.pos = Vec2::new(goalie_line + 1.5, 0.0);
                    }
                }
            } else {
                let c = CArea::new(Vec2::ZERO, KICK_OFF_CLEAR_DISTANCE - p.obj.size);
                if !c.contains(p.obj.pos) {
                    p.obj.pos = c.nearest_edge(p.obj.pos);
                }
            }
        }
    }
}
