//! The world's input side: percepts, teammates' messages and the commands sent.

use bridge::ServerMessage;
use bridge::body::SenseBody;
use bridge::params::{PlayerParams, PlayerType, ServerParams};
use bridge::see::See;
use bridge::server_msg::Heard;
use bridge::types::{PlayMode, Side, ViewWidth};

use super::geom::ClampF;
use super::geom::{Vec2, dir_deg, finite, norm_deg, polar, v2};
use super::intercept::{self, InterceptConfig};
use super::localize::{DIR_SIGMA, Prior, localize};
use super::motion;
use super::objects::{BallSource, BallState, CommandCounters, PlayerState, Seen};
use super::sensor::{BallObs, PlayerObs, Team, VisualSensor};
use super::{
    BodyCommand, Commands, Field, HeardIntent, HeardPass, InterceptEntry, InterceptTable,
    SentRecord, WorldState,
};

/// Tracks unseen for longer are dropped (named players / unnamed ones).
const MAX_AGE_NAMED: u32 = 100;
const MAX_AGE_UNNAMED: u32 = 20;
/// At most this many player tracks (22 players and a few unresolved ones).
const MAX_TRACKS: usize = 34;
/// A heard pass to me is forgotten this many ticks after it was heard.
pub const PASS_FOR_ME_TICKS: u32 = 30;

/// `(dist_chg, dir_chg)` as a velocity relative to the viewer (rcssserver `calcVel`:
/// `dist_chg = noisy * Quantize(v.e / actual, 0.02)`, `dir_chg = Quantize(deg(v x e /
/// actual), 0.1)`; `e` the unit vector to the object). Returns the velocity and the
/// 1-sigma errors along and across the line of sight.
fn rel_velocity(obs_dist: f64, est_dist: f64, gdir: f64, change: (f64, f64)) -> (Vec2, f64, f64) {
    let (dchg, dirchg) = change;
    let radial = if obs_dist > 1e-6 {
        est_dist * dchg / obs_dist
    } else {
        dchg
    };
    let tang = dirchg.to_radians() * est_dist;
    let v = polar(radial, gdir) + polar(tang, gdir + 90.0);
    // Uniform quantization: 0.02 of the ratio, 0.1 degree of the direction change.
    let sr = est_dist * 0.02 / 12f64.sqrt() + 0.01;
    let st = est_dist * (0.1f64 / 12f64.sqrt()).to_radians() + 0.01;
    (v, sr, st)
}

/// `v` scaled down to at most `max` (a belief never exceeds what rcssserver allows).
fn cap(v: Vec2, max: f64) -> Vec2 {
    let n = v.norm();
    if !n.is_finite() {
        Vec2::zeros()
    } else if n > max {
        v * (max / n)
    } else {
        v
    }
}

/// Fuse a prediction `pred` (isotropic sigma `sp`) with an observation `obs` whose
/// errors along `axis` and across it are `sr`, `st`. Returns the estimate and its
/// (isotropic) sigma.
fn fuse_aniso(pred: Vec2, sp: f64, obs: Vec2, sr: f64, st: f64, axis: f64) -> (Vec2, f64) {
    let e = polar(1.0, axis);
    let n = polar(1.0, axis + 90.0);
    let d = obs - pred;
    let (p2, r2, t2) = (sp * sp, sr * sr, st * st);
    let kr = p2 / (p2 + r2).max(1e-12);
    let kt = p2 / (p2 + t2).max(1e-12);
    let est = pred + e * (kr * d.dot(&e)) + n * (kt * d.dot(&n));
    let vr = p2 * r2 / (p2 + r2).max(1e-12);
    let vt = p2 * t2 / (p2 + t2).max(1e-12);
    (est, ((vr + vt) * 0.5).sqrt())
}

/// Whether `obs` is compatible with `pred` (3 sigma along both axes, plus `slack`).
fn gate(pred: Vec2, sp: f64, obs: Vec2, sr: f64, st: f64, axis: f64, slack: f64) -> bool {
    let d = obs - pred;
    let dr = d.dot(&polar(1.0, axis)).abs();
    let dt = d.dot(&polar(1.0, axis + 90.0)).abs();
    dr <= 3.0 * (sp * sp + sr * sr).sqrt() + slack && dt <= 3.0 * (sp * sp + st * st).sqrt() + slack
}

impl WorldState {
    /// Feed any message from the server. Messages the world has no use for are ignored.
    pub fn handle_message(&mut self, msg: &ServerMessage) {
        match msg {
            ServerMessage::InitPlayer {
                side,
                unum,
                play_mode,
            } => self.handle_init(*side, *unum, *play_mode),
            ServerMessage::Reconnect { side, play_mode } => {
                self.me.side = Some(*side);
                self.game.our_side = Some(*side);
                self.game.set_play_mode(*play_mode, self.tick);
            }
            ServerMessage::ServerParam(sp) => self.handle_server_param(sp),
            ServerMessage::PlayerParam(pp) => self.handle_player_param(pp),
            ServerMessage::PlayerType(t) => self.handle_player_type(t),
            ServerMessage::See(see) => self.handle_see(see),
            ServerMessage::SenseBody(sb) => self.handle_sense_body(sb),
            ServerMessage::Hear { time, heard } => self.handle_hear(*time, heard),
            ServerMessage::ChangePlayerType { unum, type_id } => {
                self.handle_change_player_type(*unum, *type_id)
            }
            ServerMessage::Think => self.handle_think(),
            // v18+ players get synch_see at connection; older ones after asking.
            ServerMessage::Ok(bridge::server_msg::OkReply::SynchSee) => self.set_synch_see(true),
            ServerMessage::Score { ours, theirs, .. } => {
                self.game.our_score = *ours;
                self.game.their_score = *theirs;
            }
            _ => {}
        }
    }

    /// `(init SIDE UNUM PLAYMODE)`.
    pub fn handle_init(&mut self, side: Side, unum: u8, play_mode: PlayMode) {
        self.me.side = Some(side);
        self.me.unum = Some(unum);
        self.game.our_side = Some(side);
        self.game.set_play_mode(play_mode, self.tick);
    }

    /// `(server_param ...)`.
    pub fn handle_server_param(&mut self, sp: &ServerParams) {
        self.params.set_server(sp.clone());
        self.field = Field::new(&self.params.server);
        self.me.ptype = self.params.player_type(self.me.type_id).clone();
        self.refresh_view();
    }

    /// `(player_param ...)`.
    pub fn handle_player_param(&mut self, pp: &PlayerParams) {
        self.params.set_player(pp.clone());
    }

    /// `(player_type (id N) ...)`.
    pub fn handle_player_type(&mut self, t: &PlayerType) {
        self.params.set_type(t);
        if t.id == self.me.type_id {
            self.me.ptype = self.params.player_type(t.id).clone();
        }
    }

    /// `(change_player_type UNUM TYPE)` (a teammate, or me) or `(change_player_type UNUM)`
    /// (an opponent: its new type is not told).
    pub fn handle_change_player_type(&mut self, unum: u8, type_id: Option<i32>) {
        let i = usize::from(unum);
        if i == 0 || i >= 12 {
            return;
        }
        match type_id {
            Some(t) => {
                self.teammate_types[i] = Some(t);
                if self.me.unum == Some(unum) {
                    self.me.type_id = t;
                    self.me.ptype = self.params.player_type(t).clone();
                }
                for p in self.players.iter_mut() {
                    if p.team == Some(Team::Ours) && p.unum == Some(unum) {
                        p.type_id = Some(t);
                    }
                }
            }
            None => {
                self.opponent_types[i] = None;
                for p in self.players.iter_mut() {
                    if p.team == Some(Team::Theirs) && p.unum == Some(unum) {
                        p.type_id = None;
                    }
                }
            }
        }
    }

    /// `(think)`: the end of the cycle's percepts (synch mode).
    pub fn handle_think(&mut self) {
        self.think_seen = true;
        self.think_since_body = true;
    }

    /// `(hear TIME ...)`: referee messages change the game state; teammates' and
    /// opponents' says are kept for this tick ([`WorldState::heard_says`]).
    pub fn handle_hear(&mut self, time: u32, heard: &Heard) {
        match heard {
            Heard::Referee(msg) => {
                self.game.time = self.game.time.max(time);
                if self.game.on_referee(msg, self.tick) {
                    self.on_play_mode_change();
                }
            }
            Heard::Teammate { .. }
            | Heard::TeammateShort { .. }
            | Heard::Opponent { .. }
            | Heard::OpponentShort
                if self.heard.len() < 16 =>
            {
                self.heard.push(heard.clone());
            }
            _ => {}
        }
    }

    /// What the rules say about the ball when the mode changes: before a kick-off it is
    /// on the centre spot.
    fn on_play_mode_change(&mut self) {
        use PlayMode::*;
        if matches!(self.game.play_mode, BeforeKickOff | KickOffL | KickOffR)
            && self.ball.as_ref().is_none_or(|b| b.pos.age > 0)
        {
            self.ball = Some(BallState {
                pos: Seen::now(Vec2::zeros()),
                vel: Some(Seen::now(Vec2::zeros())),
                rel: None,
                source: BallSource::Predicted,
                dist: self.me.pos.norm(),
                pos_error: 0.1,
                vel_error: 0.01,
                last_touch: None,
                last_touch_me: false,
            });
        }
    }

    /// The view cone and see interval of the current view width (rcssserver
    /// `Player::change_view`, with synch_see 60/120/180 degrees and a see every
    /// 1/2/3 cycles).
    pub(super) fn refresh_view(&mut self) {
        let va = self.params.server.visible_angle;
        let (factor, interval) = match (self.me.view_width, self.synch_see) {
            (ViewWidth::Narrow, true) => (2.0 / 3.0, 1),
            (ViewWidth::Normal, true) => (4.0 / 3.0, 2),
            (ViewWidth::Wide, true) => (2.0, 3),
            (ViewWidth::Narrow, false) => (0.5, 1),
            (ViewWidth::Normal, false) => (1.0, 2),
            (ViewWidth::Wide, false) => (2.0, 4),
        };
        self.me.view_half_angle = va * factor * 0.5;
        self.me.see_interval = interval;
    }

    // ---------------------------------------------------------------- sense_body

    /// `sense_body`: starts a tick (unless it is an extra one requested within the same
    /// synch cycle), then dead-reckons self, ball and players one step.
    pub fn handle_sense_body(&mut self, sb: &SenseBody) {
        let new_tick = !self.think_seen || self.think_since_body || self.last_counters.is_none();
        self.think_since_body = false;
        self.game.time = sb.time;
        let fin = |v: f64, d: f64| if v.is_finite() { v } else { d };
        self.me.stamina = fin(sb.stamina, self.me.stamina).max(0.0);
        self.me.effort = fin(sb.effort, self.me.effort);
        self.me.capacity = fin(sb.capacity, self.me.capacity);
        self.me.view_width = sb.view_width;
        self.me.tackle_expires = sb.tackle.expires;
        self.me.arm_movable = sb.arm.movable;
        self.me.collision = sb.collision;
        self.focus_rel = sb
            .focus_point
            .filter(|(d, a)| d.is_finite() && a.is_finite() && *d > 0.0)
            .map(|(d, a)| polar(d, a));
        let counters = CommandCounters {
            kick: sb.kick,
            dash: sb.dash,
            turn: sb.turn,
            say: sb.say,
            turn_neck: sb.turn_neck,
            catch: sb.catch,
            r#move: sb.r#move,
            change_view: sb.change_view,
            tackle: sb.tackle.count,
        };
        self.refresh_view();
        if !new_tick {
            self.me.counters = counters;
            return;
        }
        self.tick += 1;
        self.heard.clear();
        self.age_all();

        let prev = self.last_counters.unwrap_or(counters);
        let turned = counters.turn > prev.turn;
        let dashed = counters.dash > prev.dash;
        let kicked = counters.kick > prev.kick;
        let moved = counters.r#move > prev.r#move;
        let necked = counters.turn_neck > prev.turn_neck;
        let sent = std::mem::take(&mut self.sent);
        // Catch ban and goalie moves (rcssserver `Player::goalieCatch`, `Player::move`).
        self.me.catch_ban = self.me.catch_ban.saturating_sub(1);
        if counters.catch > prev.catch {
            // Set to catch_ban_cycle by the catch, counted down by this step already.
            self.me.catch_ban =
                u32::try_from(self.params.server.catch_ban_cycle.saturating_sub(1)).unwrap_or(0);
            self.me.goalie_moves = 0;
        }
        if moved && self.game.mode().kind == super::ModeKind::GoalieCatch {
            self.me.goalie_moves += 1;
        }
        let sp = self.params.server.clone();
        let t = self.me.ptype.clone();

        // Body: the turn the server counted, with the inertia of the speed it had.
        let mut accel = Vec2::zeros();
        match sent.body {
            Some(BodyCommand::Turn { moment }) if turned => {
                let a = motion::turn_angle(&sp, &t, moment, sent.speed);
                self.me.body = norm_deg(self.me.body + a);
                self.me.body_error += a.abs() * sp.player_rand + 0.1;
            }
            Some(BodyCommand::Dash { .. }) if dashed => {
                if let Some((a, rot)) = sent.dash_accel {
                    accel = a;
                    self.me.body = norm_deg(self.me.body + rot);
                }
            }
            _ => {}
        }
        self.me.body_error = (self.me.body_error + 0.05).min(180.0);

        // Neck: turn_neck is exact (no noise); sense_body rounds it to a degree.
        let commanded = match sent.turn_neck {
            Some(m) if necked => (self.me.neck + m.clampf(sp.minneckmoment, sp.maxneckmoment))
                .clampf(sp.minneckang, sp.maxneckang),
            _ => self.me.neck,
        };
        let reported = if sb.head_angle.abs() <= 180.0 {
            sb.head_angle
        } else {
            commanded
        };
        self.me.neck = if (commanded - reported).abs() <= 0.5 + 1e-6 {
            commanded
        } else {
            reported
        };

        // Velocity: the speed and its direction relative to the head.
        // rcssserver's speeds are below player_speed_max; anything else is noise.
        let speed = (
            if (0.0..=10.0).contains(&sb.speed.0) {
                sb.speed.0
            } else {
                0.0
            },
            if sb.speed.1.abs() <= 360.0 {
                sb.speed.1
            } else {
                0.0
            },
        );
        self.sensed_speed = speed;
        let prev_vel = self.me.vel;
        self.me.vel = polar(speed.0, self.me.head() + speed.1);

        // Position: pos_t = pos_{t-1} + vel_t / decay (rcssserver moves by the velocity
        // before its decay), or the move target.
        match sent.body {
            Some(BodyCommand::Move { x, y }) if moved => {
                self.me.pos = self.from_ours(v2(x, y));
                self.me.pos_error = self.me.pos_error.min(0.1);
                self.me.vel = Vec2::zeros();
            }
            _ => {
                let decay = t.player_decay;
                let collided = sb.collision.ball || sb.collision.player || sb.collision.post;
                let step = if collided || decay < 0.05 {
                    prev_vel + accel
                } else {
                    self.me.vel / decay
                };
                if finite(step) {
                    self.me.pos += step;
                }
                self.me.pos_error = (self.me.pos_error
                    + 0.02
                    + 0.07 * step.norm()
                    + if collided { 0.3 } else { 0.0 })
                .min(100.0);
            }
        }

        // Recovery (not reported): rcssserver lowers it while stamina is below
        // recover_dec_thr * stamina_max.
        if self.me.stamina <= sp.recover_dec_thr * sp.stamina_max {
            self.me.recovery = (self.me.recovery - sp.recover_dec).max(sp.recover_min);
        }

        // Ball: one step of its model, with my kick's acceleration if it was counted.
        if let Some(b) = self.ball.as_mut() {
            let kick = if kicked { sent.kick_accel } else { None };
            let (p, mut v) = motion::ball_step(
                &sp,
                b.pos.value,
                b.vel_or_zero(),
                kick.unwrap_or_else(Vec2::zeros),
            );
            if sb.collision.ball {
                v *= -0.1;
            }
            let vel_known = b.vel.is_some() || kick.is_some();
            b.pos.value = p;
            if let Some(vv) = b.vel.as_mut() {
                vv.value = v;
            } else if kick.is_some() {
                b.vel = Some(Seen { value: v, age: 0 });
            }
            b.pos_error = (b.pos_error
                + if vel_known {
                    0.02 + sp.ball_rand * v.norm()
                } else {
                    0.6
                })
            .min(100.0);
            b.vel_error = (b.vel_error + 0.01).min(3.0);
            b.rel = None;
            b.source = BallSource::Predicted;
            if kick.is_some() {
                b.last_touch = Some(Team::Ours);
                b.last_touch_me = true;
                b.vel_error = b.vel_error.max(t.kick_rand * 0.5 + 0.02);
            }
        }

        // Players: they keep drifting with their decayed velocity.
        for p in self.players.iter_mut() {
            let decay = self.params.player_type(p.type_id.unwrap_or(0)).player_decay;
            if let Some(v) = p.vel.as_mut() {
                p.pos.value += v.value;
                v.value *= decay;
                p.pos_error = (p.pos_error + 0.4).min(30.0);
            } else {
                p.pos_error = (p.pos_error + 0.8).min(30.0);
            }
            p.kicking = false;
            p.seen_in_last = false;
        }

        self.last_counters = Some(counters);
        self.me.counters = counters;
    }

    fn age_all(&mut self) {
        let inc = |a: &mut u32| *a = a.saturating_add(1);
        if let Some(a) = self.me.pos_age.as_mut() {
            inc(a);
        }
        if let Some(a) = self.me.body_age.as_mut() {
            inc(a);
        }
        if let Some(b) = self.ball.as_mut() {
            inc(&mut b.pos.age);
            if let Some(v) = b.vel.as_mut() {
                inc(&mut v.age);
            }
        }
        for p in self.players.iter_mut() {
            inc(&mut p.pos.age);
            if let Some(v) = p.vel.as_mut() {
                inc(&mut v.age);
            }
            if let Some(v) = p.body.as_mut() {
                inc(&mut v.age);
            }
            if let Some(v) = p.neck.as_mut() {
                inc(&mut v.age);
            }
        }
        for i in self.intents.iter_mut().flatten() {
            inc(&mut i.age);
        }
        if let Some(p) = self.pass_for_me.as_mut() {
            inc(&mut p.age);
            // A pass is on its way for at most ~3 s (a 40 m pass arriving at 1.2 m/s
            // takes ~25 cycles); after that it was taken by someone or it stopped.
            if p.age > PASS_FOR_ME_TICKS {
                self.pass_for_me = None;
            }
        }
        self.players.retain(|p| {
            p.pos.age
                <= if p.unum.is_some() {
                    MAX_AGE_NAMED
                } else {
                    MAX_AGE_UNNAMED
                }
        });
    }

    // ---------------------------------------------------------------------- see

    /// `see`: localize, then observe the ball and the players.
    pub fn handle_see(&mut self, see: &See) {
        let mut sensor = std::mem::take(&mut self.sensor);
        sensor.fill(see, &self.game.our_team_name);
        sensor.focus_rel = self.focus_rel;
        if self.game.their_team_name.is_none()
            && let Some(n) = &sensor.their_team_name
        {
            self.game.their_team_name = Some(n.clone());
        }
        self.localize_from(&sensor);
        self.observe_ball(&sensor);
        self.observe_players(&sensor);
        self.sensor = sensor;
        self.see_ticks = [Some(self.tick), self.see_ticks[0]];
        self.last_see_tick = Some(self.tick);
    }

    fn localize_from(&mut self, sensor: &VisualSensor) {
        let prior = self.me.pos_age.map(|_| Prior {
            pos: self.me.pos,
            pos_sigma: self.me.pos_error,
            head: self.me.head(),
            head_sigma: self.me.body_error,
        });
        let Some(e) = localize(sensor, self.params.server.quantize_step_l, prior.as_ref()) else {
            tracing::trace!(flags = sensor.flags.len(), "see without a pose");
            return;
        };
        let (pos, err, head, herr) = match prior {
            Some(p)
                if p.pos_sigma < 5.0
                    && (e.pos - p.pos).norm() <= 3.0 * (e.pos_sigma + p.pos_sigma) + 0.5
                    && norm_deg(e.head - p.head).abs()
                        <= 3.0 * (e.head_sigma + p.head_sigma) + 1.0 =>
            {
                let (a, b) = (p.pos_sigma.powi(2), e.pos_sigma.powi(2));
                let k = a / (a + b).max(1e-12);
                let pos = p.pos + (e.pos - p.pos) * k;
                let err = (a * b / (a + b).max(1e-12)).sqrt();
                let (ha, hb) = (p.head_sigma.powi(2), e.head_sigma.powi(2));
                let kh = ha / (ha + hb).max(1e-12);
                let head = norm_deg(p.head + norm_deg(e.head - p.head) * kh);
                let herr = (ha * hb / (ha + hb).max(1e-12)).sqrt();
                (pos, err, head, herr)
            }
            _ => {
                if let Some(p) = prior
                    && p.pos_sigma < 5.0
                {
                    // Moved by the referee or the trainer, or a collision.
                    tracing::debug!(
                        jump = (e.pos - p.pos).norm(),
                        turn = norm_deg(e.head - p.head),
                        "the see contradicts dead reckoning: taken alone"
                    );
                }
                (e.pos, e.pos_sigma, e.head, e.head_sigma)
            }
        };
        self.me.pos = pos;
        self.me.pos_error = err.max(0.01);
        self.me.pos_age = Some(0);
        self.me.body = norm_deg(head - self.me.neck);
        self.me.body_error = herr.max(0.05);
        self.me.body_age = Some(0);
        self.me.vel = polar(self.sensed_speed.0, head + self.sensed_speed.1);
    }

    fn observe_ball(&mut self, sensor: &VisualSensor) {
        let head = self.me.head();
        let Some(obs) = sensor.ball else {
            self.ball_ghost_check(head);
            return;
        };
        let obs: BallObs = obs;
        let sp = &self.params.server;
        let (d, sd) = sensor.dist_estimate(obs.dist, obs.dir, sp.quantize_step);
        let gdir = head + obs.dir;
        let obs_pos = self.me.pos + polar(d, gdir);
        if !finite(obs_pos) {
            return;
        }
        let s_self = self.me.pos_error;
        let hrad = (DIR_SIGMA.powi(2) + self.me.body_error.powi(2))
            .sqrt()
            .to_radians();
        let sr = (sd * sd + s_self * s_self).sqrt();
        let st = ((d * hrad).powi(2) + s_self * s_self).sqrt();
        let vmax = sp.ball_speed_max * 1.5;
        let vel_obs = obs.change.map(|c| {
            let (rv, svr, svt) = rel_velocity(obs.dist, d, gdir, c);
            (cap(self.me.vel + rv, vmax), svr + 0.01, svt + 0.01)
        });
        let decay = sp.ball_decay;
        let prev = self.ball.take();
        let mut nb = BallState {
            pos: Seen::now(obs_pos),
            vel: None,
            rel: Some((obs.dist, obs.dir)),
            source: BallSource::Seen,
            dist: d,
            pos_error: ((sr * sr + st * st) * 0.5).sqrt(),
            vel_error: 1.0,
            last_touch: prev.as_ref().and_then(|b| b.last_touch),
            last_touch_me: prev.as_ref().is_some_and(|b| b.last_touch_me),
        };
        let consistent = prev
            .as_ref()
            .is_some_and(|b| gate(b.pos.value, b.pos_error, obs_pos, sr, st, gdir, 0.3));
        if let Some(b) = prev.as_ref().filter(|_| consistent) {
            let (p, e) = fuse_aniso(b.pos.value, b.pos_error, obs_pos, sr, st, gdir);
            nb.pos.value = p;
            nb.pos_error = e;
        }
        // The ball left its predicted course (position or velocity) since the last look.
        let mut course_changed = prev.as_ref().is_some_and(|b| !consistent && b.pos.age <= 3);
        match (vel_obs, prev.as_ref()) {
            (Some((v, svr, svt)), Some(b)) if consistent && b.vel.is_some() => {
                let pv = b.vel_or_zero();
                if gate(pv, b.vel_error, v, svr, svt, gdir, 0.1) {
                    let (fv, fe) = fuse_aniso(pv, b.vel_error, v, svr, svt, gdir);
                    nb.vel = Some(Seen::now(fv));
                    nb.vel_error = fe;
                } else {
                    // Not the predicted velocity: someone touched it.
                    course_changed = true;
                    nb.vel = Some(Seen::now(v));
                    nb.vel_error = ((svr * svr + svt * svt) * 0.5).sqrt();
                }
            }
            (Some((v, svr, svt)), _) => {
                nb.vel = Some(Seen::now(v));
                nb.vel_error = ((svr * svr + svt * svt) * 0.5).sqrt();
            }
            (None, Some(b)) if consistent && b.vel.is_some() => {
                nb.vel = b.vel;
                nb.vel_error = b.vel_error;
            }
            (None, Some(b)) => {
                // From the last seen position, if recent: p_t - p_{t-k} = v_{t-k} (1 + q
                // + ... + q^(k-1)) and v_t = v_{t-k} q^k.
                if let Some((tick, last)) = self.last_ball_obs
                    && let k = self.tick.saturating_sub(tick)
                    && (1..=3).contains(&k)
                    && b.source != BallSource::Heard
                {
                    let k = k as i32;
                    let sum: f64 = (0..k).map(|j| decay.powi(j)).sum();
                    let v0 = (obs_pos - last) / sum;
                    let v = v0 * decay.powi(k);
                    if finite(v) && v.norm() <= sp.ball_speed_max * 1.1 {
                        nb.vel = Some(Seen::now(v));
                        nb.vel_error = (2.0 * nb.pos_error / sum).min(1.5);
                    }
                }
            }
            (None, None) => {}
        }
        // A player kicking next to the ball touched it.
        let mut kicker_seen = false;
        for o in &sensor.players {
            if o.flags.kick || o.flags.tackle {
                let (pd, _) = sensor.dist_estimate(o.dist, o.dir, sp.quantize_step);
                let pp = self.me.pos + polar(pd, head + o.dir);
                if (pp - nb.pos.value).norm() < 2.0
                    && let Some(team) = o.team
                {
                    nb.last_touch = Some(team);
                    nb.last_touch_me = false;
                    kicker_seen = true;
                }
            }
        }
        // The kick flag shows only in the cycle of the kick, which a wide view or a
        // look away misses; a ball off its course was touched by whoever was within
        // reach of it (a tackle reaches 2 m: rcssserver's `tackle_dist`). The goalie
        // needs this most: a teammate's tackle that it catches is a back pass, an
        // indirect free kick in our goal area (seen against helios-base).
        if course_changed
            && !kicker_seen
            && let Some(b) = prev.as_ref()
        {
            let at = b.pos.value;
            let nearest = self
                .players
                .iter()
                .filter(|p| p.pos.age <= 3)
                .filter_map(|p| p.team.map(|t| ((p.pos.value - at).norm(), t)))
                .filter(|(d, _)| *d < 2.2)
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((_, team)) = nearest {
                nb.last_touch = Some(team);
                nb.last_touch_me = false;
            }
        }
        self.last_ball_obs = Some((self.tick, obs_pos));
        self.ball = Some(nb);
        self.ball_lost_at = None;
    }

    /// The ball should be visible where we believe it is and was not seen: it is not
    /// there.
    fn ball_ghost_check(&mut self, head: f64) {
        let Some(b) = self.ball.as_ref() else { return };
        let rel = b.pos.value - self.me.pos;
        let dist = rel.norm();
        let unc = b.pos_error + self.me.pos_error + 0.5;
        let margin = unc.atan2(dist.max(0.1)).to_degrees() + 1.0;
        let off = norm_deg(dir_deg(rel) - head).abs();
        let max_dist = self.me.ptype.ball_max_observation_length;
        let in_cone = off + margin < self.me.view_half_angle && dist + unc < max_dist;
        let close = dist + unc < self.params.server.visible_distance;
        if in_cone || close {
            tracing::debug!(dist, off, "ball not where it should be seen: lost");
            self.ball_lost_at = Some(b.pos.value);
            self.ball = None;
        }
    }

    fn observe_players(&mut self, sensor: &VisualSensor) {
        let head = self.me.head();
        let qstep = self.params.server.quantize_step;
        for p in self.players.iter_mut() {
            p.seen_in_last = false;
        }
        // Named first, then team only, then anonymous (librcsc's order).
        for pass in 0..3 {
            for o in &sensor.players {
                let kind = match (o.team, o.unum) {
                    (Some(_), Some(_)) => 0,
                    (Some(_), None) => 1,
                    _ => 2,
                };
                if kind != pass {
                    continue;
                }
                self.observe_player(sensor, o, head, qstep);
            }
        }
        // Unnamed duplicates of a named player seen now.
        let named: Vec<(Option<Team>, Vec2)> = self
            .players
            .iter()
            .filter(|p| p.seen_in_last && p.unum.is_some())
            .map(|p| (p.team, p.pos.value))
            .collect();
        self.players.retain(|p| {
            p.seen_in_last
                || p.unum.is_some()
                || !named.iter().any(|(t, q)| {
                    (p.team.is_none() || p.team == *t)
                        && (p.pos.value - q).norm() < 1.5 + p.pos_error
                })
        });
        // Ghosts: should be in view, and were not seen.
        let me = self.me.pos;
        let half = self.me.view_half_angle;
        let vd = self.params.server.visible_distance;
        let max_dist = self.me.ptype.player_max_observation_length;
        self.players.retain(|p| {
            if p.seen_in_last {
                return true;
            }
            let rel = p.pos.value - me;
            let dist = rel.norm();
            let unc = p.pos_error + self.me.pos_error + 0.5;
            let margin = unc.atan2(dist.max(0.1)).to_degrees() + 1.0;
            let off = norm_deg(dir_deg(rel) - head).abs();
            let in_cone = off + margin < half && dist + unc < max_dist;
            let close = dist + unc < vd;
            !(in_cone || close)
        });
        if self.players.len() > MAX_TRACKS {
            self.players.sort_by_key(|p| (p.unum.is_none(), p.pos.age));
            self.players.truncate(MAX_TRACKS);
        }
    }

    fn observe_player(&mut self, sensor: &VisualSensor, o: &PlayerObs, head: f64, qstep: f64) {
        let (d, sd) = sensor.dist_estimate(o.dist, o.dir, qstep);
        let gdir = head + o.dir;
        let pos = self.me.pos + polar(d, gdir);
        if !finite(pos) {
            return;
        }
        let err =
            (sd * sd + (d * DIR_SIGMA.to_radians()).powi(2) + self.me.pos_error.powi(2)).sqrt();
        let gate_of = |p: &PlayerState| {
            2.0 + 1.2 * f64::from(p.pos.age.min(12)) + p.pos_error.min(10.0) + err * 2.0
        };
        let mut idx = None;
        if let (Some(team), Some(unum)) = (o.team, o.unum) {
            idx = self
                .players
                .iter()
                .position(|p| p.team == Some(team) && p.unum == Some(unum));
        }
        if idx.is_none() {
            // The nearest compatible track not yet seen in this see.
            let mut best: Option<(usize, f64)> = None;
            for (i, p) in self.players.iter().enumerate() {
                if p.seen_in_last {
                    continue;
                }
                let team_ok = match (o.team, p.team) {
                    (Some(a), Some(b)) => a == b,
                    _ => true,
                };
                let unum_ok = match (o.unum, p.unum) {
                    (Some(a), Some(b)) => a == b,
                    _ => true,
                };
                if !team_ok || !unum_ok {
                    continue;
                }
                let dd = (p.pos.value - pos).norm();
                if dd <= gate_of(p) && best.is_none_or(|(_, bd)| dd < bd) {
                    best = Some((i, dd));
                }
            }
            idx = best.map(|(i, _)| i);
        }
        let type_id = match (o.team, o.unum) {
            (Some(Team::Ours), Some(u)) => self.teammate_type(u),
            (Some(Team::Theirs), Some(u)) => self.opponent_type(u),
            _ => None,
        };
        let i = match idx {
            Some(i) => i,
            None => {
                self.players.push(PlayerState {
                    team: o.team,
                    unum: o.unum,
                    goalie: o.goalie,
                    pos: Seen::now(pos),
                    vel: None,
                    body: None,
                    neck: None,
                    type_id,
                    kicking: false,
                    tackling: false,
                    pointing: None,
                    pos_error: err,
                    seen_in_last: true,
                });
                self.players.len() - 1
            }
        };
        let me_vel = self.me.vel;
        let p = &mut self.players[i];
        p.pos = Seen::now(pos);
        p.pos_error = err;
        p.seen_in_last = true;
        if p.team.is_none() {
            p.team = o.team;
        }
        if o.unum.is_some() {
            p.unum = o.unum;
            p.goalie = o.goalie;
            p.type_id = type_id;
        }
        if let Some(c) = o.change {
            let (rv, _, _) = rel_velocity(o.dist, d, gdir, c);
            p.vel = Some(Seen::now(cap(me_vel + rv, 3.0)));
        } else if p.vel.is_some_and(|v| v.age > 2) {
            p.vel = None;
        }
        if let Some((b, h)) = o.body_head {
            p.body = Some(Seen::now(norm_deg(head + b)));
            p.neck = Some(Seen::now(norm_deg(h - b)));
        }
        if !o.close {
            p.kicking = o.flags.kick;
            p.tackling = o.flags.tackle;
            p.pointing = o.point_dir.map(|pd| norm_deg(head + pd));
        }
    }

    // --------------------------------------------------------- heard from teammates

    /// A teammate's ball estimate (`cycle`: the server time it is for;
    /// `sender_confidence` in [0, 1]). It replaces ours when fresher.
    pub fn hear_teammate_ball(&mut self, pos: Vec2, vel: Vec2, cycle: u32, sender_confidence: f64) {
        if !finite(pos) || !finite(vel) || !sender_confidence.is_finite() {
            return;
        }
        let sp = &self.params.server;
        let age = self.game.time.saturating_sub(cycle).min(100);
        let eff = age + ((1.0 - sender_confidence.clamp(0.0, 1.0)) * 5.0).round() as u32;
        if self.ball.as_ref().is_some_and(|b| b.pos.age <= eff) {
            return;
        }
        let mut v = vel;
        if v.norm() > sp.ball_speed_max {
            v *= sp.ball_speed_max / v.norm();
        }
        let mut p = pos;
        for _ in 0..age {
            (p, v) = motion::ball_step(sp, p, v, Vec2::zeros());
        }
        let last_touch = self.ball.as_ref().and_then(|b| b.last_touch);
        self.ball = Some(BallState {
            pos: Seen { value: p, age: eff },
            vel: Some(Seen { value: v, age: eff }),
            rel: None,
            source: BallSource::Heard,
            dist: (p - self.me.pos).norm(),
            pos_error: 0.5 + 0.2 * f64::from(eff),
            vel_error: 0.1 + 0.02 * f64::from(eff),
            last_touch,
            last_touch_me: false,
        });
        self.ball_lost_at = None;
        // Heard after the decision tables were made: keep them consistent.
        self.refresh_derived();
    }

    /// A teammate's intention (`cycle`: the server time it was decided).
    pub fn hear_teammate_intent(
        &mut self,
        unum: u8,
        intent: bus::say::Intent,
        target: Vec2,
        cycle: u32,
    ) {
        if let Some(slot) = self.intents.get_mut(usize::from(unum))
            && (1..=11).contains(&unum)
            && finite(target)
        {
            *slot = Some(HeardIntent {
                intent,
                target,
                cycle,
                age: 0,
            });
        }
    }

    /// A teammate's say that it passed to `receiver`: kept when the receiver is me,
    /// and forgotten when the ball is kickable to me, when play stops, or
    /// [`PASS_FOR_ME_TICKS`] after it was heard.
    pub fn hear_teammate_pass(&mut self, from: u8, receiver: u8, target: Vec2, cycle: u32) {
        if self.me.unum == Some(receiver)
            && from != receiver
            && (1..=11).contains(&from)
            && finite(target)
        {
            self.pass_for_me = Some(HeardPass {
                from,
                target,
                cycle,
                age: 0,
            });
        }
    }

    /// A player's position told by a teammate; fills in players unseen for longer.
    pub fn hear_player_position(&mut self, ours: bool, unum: u8, pos: Vec2, cycle: u32) {
        if !(1..=11).contains(&unum) || !finite(pos) {
            return;
        }
        if ours && self.me.unum == Some(unum) {
            return;
        }
        let team = if ours { Team::Ours } else { Team::Theirs };
        let age = self.game.time.saturating_sub(cycle).min(100) + 1;
        let type_id = if ours {
            self.teammate_type(unum)
        } else {
            self.opponent_type(unum)
        };
        match self
            .players
            .iter_mut()
            .find(|p| p.team == Some(team) && p.unum == Some(unum))
        {
            Some(p) if p.pos.age > age => {
                p.pos = Seen { value: pos, age };
                p.pos_error = 1.0 + 0.5 * f64::from(age);
                p.vel = None;
            }
            Some(_) => {}
            None => self.players.push(PlayerState {
                team: Some(team),
                unum: Some(unum),
                goalie: false,
                pos: Seen { value: pos, age },
                vel: None,
                body: None,
                neck: None,
                type_id,
                kicking: false,
                tackling: false,
                pointing: None,
                pos_error: 1.0 + 0.5 * f64::from(age),
                seen_in_last: false,
            }),
        }
    }

    // ------------------------------------------------------------ the decision

    /// Just before deciding: kickable/catchable flags, the interception table, the
    /// offside line.
    pub fn update_before_decision(&mut self) {
        self.think_since_body = true;
        self.refresh_derived();
        self.log_ball_dist();
    }

    /// Kickable/catchable flags, interceptions and the offside line from the beliefs.
    fn refresh_derived(&mut self) {
        let ka = self.params.kickable_area(&self.me.ptype);
        let me_pos = self.me.pos;
        if let Some(b) = self.ball.as_mut() {
            b.dist = (b.pos.value - me_pos).norm();
        }
        self.me.kickable = self
            .ball
            .as_ref()
            .is_some_and(|b| b.pos.age <= 3 && b.dist <= ka);
        self.me.catchable = self.catch_direction().is_some() && !self.back_pass_suspected();
        // The pass reached me, or play stopped: it is no longer on its way.
        if self.me.kickable || !self.game.is_play_on() {
            self.pass_for_me = None;
        }
        self.compute_intercepts();
        self.compute_offside_line();
    }

    /// The catch direction (relative to the body) that puts the ball in rcssserver's
    /// catch rectangle (`catchable_area_l` x `catchable_area_w` towards `body + dir`,
    /// `dir` within `[min_catch_angle, max_catch_angle]`), if I am a goalie in play,
    /// the ball is recent and inside our penalty area (a catch outside is a
    /// `catch_fault`).
    pub fn catch_direction(&self) -> Option<f64> {
        let sp = &self.params.server;
        if !self.me.goalie
            || self.me.catch_ban > 0
            || !(self.game.is_play_on() || self.game.is_penalty())
        {
            return None;
        }
        let b = self.ball.as_ref().filter(|b| b.pos.age <= 2)?;
        if !self.in_our_penalty_area(b.pos.value) && !self.game.is_penalty() {
            return None;
        }
        let rel = b.pos.value - self.me.pos;
        let dist = rel.norm();
        let alpha = norm_deg(dir_deg(rel) - self.me.body);
        let dir = alpha.clampf(sp.min_catch_angle, sp.max_catch_angle);
        let off = norm_deg(alpha - dir).to_radians();
        let (x, y) = (dist * off.cos(), dist * off.sin());
        (x >= 0.0 && x <= sp.catchable_area_l && y.abs() <= sp.catchable_area_w * 0.5)
            .then_some(dir)
    }

    /// A teammate (not me) seems to have kicked the ball last: catching it would be a
    /// back pass (`back_passes`).
    pub fn back_pass_suspected(&self) -> bool {
        self.params.server.back_passes
            && self
                .ball
                .as_ref()
                .is_some_and(|b| b.last_touch == Some(Team::Ours) && !b.last_touch_me)
    }

    fn compute_intercepts(&mut self) {
        let mut table = InterceptTable::default();
        let Some(ball) = self.ball.as_ref() else {
            self.intercepts = table;
            return;
        };
        let sp = &self.params.server;
        let (bp, bv) = (ball.pos.value, ball.vel_or_zero());
        let cfg = self.self_intercept_config(0.1);
        if let Some(i) = intercept::intercept(sp, &self.self_mover(), bp, bv, &cfg) {
            table.self_cycles = Some(i.cycles);
            table.self_point = Some(i.point);
        }
        for p in self.players.iter() {
            if p.pos.age > 30 {
                continue;
            }
            let m = self.player_mover(p);
            // Opponents get a reach bonus for the error of where I believe them (a
            // cautious guess of how soon they can be on the ball). Teammates get none:
            // with it, each player believes an uncertain teammate faster than itself
            // and nobody goes for a ball an opponent is dribbling.
            let bonus = if p.team == Some(Team::Ours) {
                0.0
            } else {
                (f64::from(p.pos.age) * 0.3 + p.pos_error * 0.3).min(4.0)
            };
            let pcfg = InterceptConfig {
                reach: self.params.kickable_area(m.ptype) + bonus,
                ..InterceptConfig::kickable(sp, m.ptype, 0.0)
            };
            let Some(i) = intercept::intercept(sp, &m, bp, bv, &pcfg) else {
                continue;
            };
            table.entries.push(InterceptEntry {
                team: p.team,
                unum: p.unum,
                cycles: i.cycles,
                point: i.point,
            });
            match p.team {
                Some(Team::Ours) => {
                    if let Some(u) = p.unum
                        && table.fastest_teammate.is_none_or(|(_, c)| i.cycles < c)
                    {
                        table.fastest_teammate = Some((u, i.cycles));
                    }
                }
                Some(Team::Theirs) if table.fastest_opponent.is_none_or(|(_, c)| i.cycles < c) => {
                    table.fastest_opponent = Some((p.unum, i.cycles));
                }
                _ => {}
            }
        }
        self.intercepts = table;
    }

    fn compute_offside_line(&mut self) {
        let s = self.our_sign();
        let mut first = f64::NEG_INFINITY;
        let mut second = f64::NEG_INFINITY;
        for p in self.players.iter().filter(|p| p.team == Some(Team::Theirs)) {
            let x = p.pos.value.x * s;
            if x > first {
                second = first;
                first = x;
            } else if x > second {
                second = x;
            }
        }
        let mut line = if second.is_finite() { second } else { 0.0 };
        if let Some(b) = self.ball.as_ref() {
            line = line.max(b.pos.value.x * s);
        }
        self.offside_x = line.max(0.0).min(self.field.half_length) * s;
    }

    /// The commands sent this cycle: their expected effect is applied at the next
    /// `sense_body` (if the server counted them).
    pub fn commands_sent(&mut self, cmds: &Commands) {
        let sp = &self.params.server;
        let t = &self.me.ptype;
        let mut rec = SentRecord {
            body: cmds.body().copied(),
            turn_neck: cmds.turn_neck(),
            view: cmds.view(),
            speed: self.me.vel.norm(),
            kick_accel: None,
            dash_accel: None,
        };
        match rec.body {
            Some(BodyCommand::Kick { power, dir }) => {
                if let Some(b) = self.ball.as_ref() {
                    rec.kick_accel = Some(motion::kick_accel(
                        sp,
                        t,
                        b.pos.value - self.me.pos,
                        self.me.body,
                        power,
                        dir,
                    ));
                }
            }
            Some(BodyCommand::Dash { power, dir }) => {
                let e = motion::dash_effect(
                    sp,
                    t,
                    self.me.effort,
                    self.me.stamina,
                    power,
                    dir,
                    self.me.body,
                );
                rec.dash_accel = Some((e.accel, e.rotation));
            }
            _ => {}
        }
        self.sent = rec;
    }
}
