//! One simulation step (rcssserver `Stadium::step`, `MPObject::_inc`,
//! `Stadium::collisions`, `Player::updateStamina`, `Stadium::checkAutoMode`), plus
//! rcssserver 19's stored dash (`Player::applyDashEffect`).
//!
//! Order inside a step (the order the 19.0.0 game logs show; see `step`):
//! 1. player states that expired are cleared (`Player::resetState`: the `k` of a kick is
//!    visible for exactly one cycle, a tackle's `t` for `tackle_cycles`), command flags
//!    and timers counted down (`resetCommandFlags`), the arms age;
//! 2. the stored dashes are applied: stamina paid, accelerations and the bipedal
//!    rotation set;
//! 3. by play mode: before kick-off the players only turn (velocities are zeroed); in the
//!    stoppages (after a goal, offside, fouls, faults) and in play, every object moves
//!    (`vel += accel` within the speed/accel limits, noise, wind, goal posts,
//!    `pos += vel`, `vel *= decay`), overlaps are resolved, the caught ball follows the
//!    goalie; the clock runs unless in a stoppage; then the referees look; in time_over
//!    nothing moves;
//! 4. stamina, effort, recovery and capacity of every player;
//! 5. auto mode.

use bridge::types::{PlayMode, Side};
use rand_chacha::rand_core::Rng;

use super::Event;
use super::geom::{CArea, EPS, Vec2, bound, deg2rad, normalize_angle};
use super::object::{Collisions, Object, PlayerId, state};
use super::params::{GOAL_POST_RADIUS, MAX_PLAYER, PITCH_LENGTH, WIND_WEIGHT};
use super::referee::is_stoppage;
use super::rng::drand;
use super::world::World;

/// `MPObject::noise`: a random vector of length in `[0, randp * |vel|)`.
fn noise<R: Rng + ?Sized>(obj: &Object, rng: &mut R) -> Vec2 {
    let maxrnd = obj.randp * obj.vel.r();
    let r = drand(rng, 0.0, maxrnd);
    let a = drand(rng, -std::f64::consts::PI, std::f64::consts::PI);
    Vec2::polar(r, a)
}

/// `MPObject::wind`.
fn wind<R: Rng + ?Sized>(obj: &Object, wind_vector: Vec2, wind_rand: f64, rng: &mut R) -> Vec2 {
    if wind_rand < EPS {
        return Vec2::ZERO;
    }
    let speed = obj.vel.r();
    let wx = drand(rng, -wind_rand, wind_rand);
    let wy = drand(rng, -wind_rand, wind_rand);
    Vec2::new(
        speed * (wind_vector.x + wx) / (obj.weight * WIND_WEIGHT),
        speed * (wind_vector.y + wy) / (obj.weight * WIND_WEIGHT),
    )
}

/// The goal post nearest to `pos` as a circle widened by `size` (object.cpp
/// `nearestPost`).
fn nearest_post(pos: Vec2, size: f64, goal_width: f64) -> CArea {
    let x = PITCH_LENGTH * 0.5 - GOAL_POST_RADIUS;
    let y = goal_width * 0.5 + GOAL_POST_RADIUS;
    let c = Vec2::new(
        if pos.x > 0.0 { x } else { -x },
        if pos.y > 0.0 { y } else { -y },
    );
    CArea::new(c, GOAL_POST_RADIUS + size)
}

/// object.cpp `intersect`: where the segment `begin -> end` first enters `circle`.
fn intersect(begin: Vec2, end: Vec2, circle: CArea) -> Option<Vec2> {
    if begin == end {
        return None;
    }
    if (begin - end).r() < (begin - circle.center).r() - circle.radius {
        return None;
    }
    if circle.center != Vec2::ZERO {
        return intersect(
            begin - circle.center,
            end - circle.center,
            CArea::new(Vec2::ZERO, circle.radius),
        )
        .map(|p| p + circle.center);
    }
    let dx = end.x - begin.x;
    let dy = end.y - begin.y;
    let dr = (dx * dx + dy * dy).sqrt();
    let d = begin.x * end.y - end.x * begin.y;
    let mut descrim = circle.radius * circle.radius * dr * dr - d * d;
    if descrim <= 0.0 {
        return None;
    }
    descrim = descrim.sqrt();
    let x1 = (d * dy + dx * descrim) / (dr * dr);
    let x2 = (d * dy - dx * descrim) / (dr * dr);
    let y1 = (-d * dx + dy.abs() * descrim) / (dr * dr);
    let y2 = (-d * dx - dy.abs() * descrim) / (dr * dr);
    let (first, second) = if dy < 0.0 {
        (Vec2::new(x2, y1), Vec2::new(x1, y2))
    } else {
        (Vec2::new(x1, y1), Vec2::new(x2, y2))
    };
    let fb = first.between(begin, end);
    let sb = second.between(begin, end);
    if !fb && !sb {
        return None;
    }
    // the intersection between the end points; of two, the nearer to `begin`
    let first_wins = fb && (!sb || (begin - first).r() < (begin - second).r());
    let (inter, other) = if first_wins {
        (first, second)
    } else {
        (second, first)
    };
    if inter == begin && !other.between(begin, end) {
        // tangent and moving away
        return None;
    }
    Some(inter)
}

/// Inputs of `MPObject::_inc` that are not in the object itself.
struct IncEnv {
    max_accel: f64,
    max_speed: f64,
    wind_vector: Vec2,
    wind_rand: f64,
    goal_width: f64,
}

/// `MPObject::_inc` on the plain data; returns whether a goal post was hit.
fn inc_object<R: Rng + ?Sized>(obj: &mut Object, env: &IncEnv, rng: &mut R) -> bool {
    if obj.accel.x != 0.0 || obj.accel.y != 0.0 {
        let tmp = obj.accel.r();
        if tmp > env.max_accel {
            obj.accel *= env.max_accel / tmp;
        }
        obj.vel += obj.accel;
        let tmp = obj.vel.r();
        if tmp > env.max_speed {
            obj.vel *= env.max_speed / tmp;
        }
    }
    let n = noise(obj, rng);
    obj.vel += n;
    let w = wind(obj, env.wind_vector, env.wind_rand, rng);
    obj.vel += w;

    let mut hit_post = false;
    let mut post = nearest_post(obj.pos, obj.size, env.goal_width);
    while (obj.pos - post.center).r() < post.radius {
        // Overlapping a post (moved there or pushed): move out of it.
        let mut diff = obj.pos - post.center;
        if diff == Vec2::ZERO {
            diff = Vec2::polar(
                post.radius,
                drand(rng, -std::f64::consts::PI, std::f64::consts::PI),
            );
        } else {
            diff = diff.normalized(post.radius);
        }
        obj.pos = post.center + diff;
        let mut guard = 0;
        while (obj.pos - post.center).r() < post.radius && guard < 1000 {
            diff = diff.normalized(diff.r() * 1.01);
            obj.pos = post.center + diff;
            guard += 1;
        }
        if obj.vel.x != 0.0 || obj.vel.y != 0.0 {
            let th = (post.center - obj.pos).th();
            let mut v = obj.vel.rotated(-th);
            v.x = -v.x;
            obj.vel = v.rotated(th);
        }
        post = nearest_post(obj.pos, obj.size, env.goal_width);
        hit_post = true;
    }

    let mut new_pos = obj.pos + obj.vel;
    let mut second_post = nearest_post(new_pos, obj.size, env.goal_width);
    let mut guard = 0;
    while obj.pos != new_pos && guard < 100 {
        guard += 1;
        let (inter, second) = if let Some(i) = intersect(obj.pos, new_pos, post) {
            (i, false)
        } else if post != second_post {
            match intersect(obj.pos, new_pos, second_post) {
                Some(i) => (i, true),
                None => break,
            }
        } else {
            break;
        };
        obj.pos = inter;
        let mut rem = new_pos - obj.pos;
        let coll_2_circle = if second {
            second_post.center - obj.pos
        } else {
            post.center - obj.pos
        };
        // rcssserver adds a tiny step away from the post (with its `th() + 180.0`, a
        // radian angle plus 180 radians) so that the next intersection test moves on.
        obj.pos += Vec2::polar(EPS, coll_2_circle.th() + 180.0);
        let th = coll_2_circle.th();
        rem = rem.rotated(-th);
        rem.x = -rem.x;
        rem = rem.rotated(th);
        new_pos = obj.pos + rem;
        post = nearest_post(obj.pos, obj.size, env.goal_width);
        second_post = nearest_post(new_pos, obj.size, env.goal_width);
        obj.vel = Vec2::polar(obj.vel.r(), rem.th());
        hit_post = true;
    }
    obj.pos = new_pos;
    obj.vel *= obj.decay;
    obj.accel = Vec2::ZERO;
    hit_post
}

impl World {
    /// rcssserver's `Player::resetState`, which `Stadium::step` runs for every player
    /// *after* `sendDisp` wrote the step's show: keep STAND, GOALIE, DISCARD and the
    /// cards, KICK while `kick_cycles > 0`, TACKLE while `tackle_cycles > 0`,
    /// FOUL_CHARGED while `foul_cycles > 0` (the counters as this step left them).
    /// So the show of t+1 carries every bit the command phase of t set (CATCH,
    /// CATCH_FAULT, BACK_PASS, the ball-collision bits of a catch), as rcssserver's
    /// does. The front end calls it once the step's show and monitor frames are out;
    /// [`World::step`] runs it first when nobody did.
    pub fn reset_state(&mut self) {
        self.state_reset_pending = false;
        for p in self.players.iter_mut() {
            let mut keep = state::STAND
                | state::GOALIE
                | state::DISCARD
                | state::YELLOW_CARD
                | state::RED_CARD;
            if p.kick_cycles > 0 {
                keep |= state::KICK | state::KICK_FAULT;
            }
            if p.tackle_cycles > 0 {
                keep |= state::TACKLE | state::TACKLE_FAULT;
            }
            if p.foul_cycles > 0 {
                keep |= state::FOUL_CHARGED;
            }
            p.state &= keep;
        }
    }

    /// One simulation cycle. Returns every queued event (those of commands not yet
    /// drained first, then the step's own).
    pub fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Vec<Event> {
        // A caller that shows nothing between steps never called `reset_state`.
        if self.state_reset_pending {
            self.reset_state();
        }
        // 1. resetCommandFlags, incArmAge
        for p in self.players.iter_mut() {
            if p.kick_cycles >= 0 {
                p.kick_cycles -= 1;
            }
            if p.dash_cycles >= 0 {
                p.dash_cycles -= 1;
            }
            if p.tackle_cycles > 0 {
                p.tackle_cycles -= 1;
            }
            if p.foul_cycles > 0 {
                p.foul_cycles -= 1;
            }
            if p.kick_cycles <= 0 && p.tackle_cycles == 0 && p.foul_cycles == 0 {
                p.command_done = false;
            }
            p.turn_neck_done = false;
            p.arm.inc_age();
        }

        // 2. stored dashes
        for i in 0..self.players.len() {
            if self.players[i].dash_order.is_some() {
                self.apply_dash_effect(PlayerId(i as u8), rng);
            }
        }

        // 3. movement, clock, referees
        let pm = self.play_mode;
        if pm == PlayMode::BeforeKickOff {
            for &id in &self.movable {
                let p = &mut self.players[id.index()];
                p.body = p.body_next;
                p.neck = p.neck_next;
                p.obj.vel = Vec2::ZERO;
                p.obj.accel = Vec2::ZERO;
            }
            self.stoppage_time = self.stoppage_time.saturating_add(1);
            self.referees_analyse(rng);
        } else if is_stoppage(pm) {
            self.ball_catcher = None;
            self.inc_movable_objects(rng);
            self.stoppage_time = self.stoppage_time.saturating_add(1);
            self.referees_analyse(rng);
            if pm != self.play_mode {
                self.time = self.time.saturating_add(1);
                self.stoppage_time = 0;
            }
        } else if pm != PlayMode::TimeOver {
            self.inc_movable_objects(rng);
            self.time = self.time.saturating_add(1);
            self.stoppage_time = 0;
            self.referees_analyse(rng);
        } else {
            self.stoppage_time = self.stoppage_time.saturating_add(1);
        }

        // 4. stamina and the other per-cycle capacities
        for i in 0..self.players.len() {
            if self.players[i].enabled {
                self.update_stamina(PlayerId(i as u8));
                let p = &mut self.players[i];
                if p.goalie_catch_ban > 0 {
                    p.goalie_catch_ban -= 1;
                }
            }
        }

        // What the sense_body after this step reports.
        for p in self.players.iter_mut() {
            p.sensed_collision = p.collision_acc;
            p.collision_acc = Collisions::default();
        }

        // 5. auto mode
        self.check_auto_mode();

        self.state_reset_pending = true;
        std::mem::take(&mut self.events)
    }

    /// rcssserver 19's `Player::applyDashEffect`: each leg asks for half its dash's
    /// stamina (`power/2`, `-power` for a back dash); when stamina + `extra_stamina`
    /// cannot pay both, 19.0.0 splits the available stamina `c` as
    /// `left = c*l/(l+r)` and then `right = c*r/(left+r)` with the already reduced left
    /// share (so an exhausted player's right leg is stronger and it turns). Each leg's
    /// acceleration is `|effort * 2*consumed * dir_rate * dash_power_rate|` (divided by
    /// `slowness_on_top_for_*` on the top half) towards `body + dir` (+180 backwards);
    /// the player gets their mean, and the body turns by
    /// `(left.bx - right.bx) / (2 * player_size)` (bx: along the body) times the turn
    /// noise factor.
    fn apply_dash_effect<R: Rng + ?Sized>(&mut self, id: PlayerId, rng: &mut R) {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        let pm = self.play_mode;
        let p = &mut self.players[id.index()];
        let Some(order) = p.dash_order.take() else {
            return;
        };
        if !p.enabled {
            return;
        }
        struct LegPlan {
            power: f64,
            dir: f64,
            back: bool,
            request: f64,
        }
        let plan = |leg: bridge::command::Leg| {
            let power = bound(sp.min_dash_power, leg.power, sp.max_dash_power);
            let mut dir = bound(sp.min_dash_angle, leg.dir, sp.max_dash_angle);
            if sp.dash_angle_step >= EPS {
                dir = sp.dash_angle_step * (dir / sp.dash_angle_step).round_ties_even();
            }
            let back = power < 0.0;
            let need = if back { power * -2.0 } else { power };
            LegPlan {
                power,
                dir,
                back,
                request: 0.5 * need,
            }
        };
        let l = plan(order.left);
        let r = plan(order.right);
        let available = p.stamina + p.ptype.extra_stamina;
        // rcssserver 19 (`Player::applyDashEffect`): nothing at all below 1e-5, and
        // the split is always applied, with its `left' + r` denominator (not only
        // when stamina runs short), so the legs' shares round as rcssserver's do.
        if l.request + r.request < 1.0e-5 {
            return;
        }
        let c = (l.request + r.request).min(available);
        let lc = c * l.request / (l.request + r.request);
        let rc = c * r.request / (lc + r.request);
        let (lc, rc) = (
            if lc.is_finite() { lc } else { 0.0 },
            if rc.is_finite() { rc } else { 0.0 },
        );
        let consumed = lc + rc;
        p.stamina = (p.stamina - consumed).max(0.0);
        if pm != PlayMode::BeforeKickOff && pm != PlayMode::TimeOver {
            p.consumed_stamina += consumed;
        }
        let slowness = if p.obj.pos.y < 0.0 {
            match p.side {
                Side::Left => sp.slowness_on_top_for_left_team,
                Side::Right => sp.slowness_on_top_for_right_team,
            }
        } else {
            1.0
        };
        let leg_accel = |leg: &LegPlan, consumed: f64, effort: f64, body: f64, dpr: f64| {
            let actual = if leg.back {
                consumed / -2.0 * 2.0
            } else {
                consumed * 2.0
            };
            let _ = leg.power;
            // rcssserver 19's leg.cpp (`Leg::calcDashAccel`) computes the rate from the
            // stored direction, clamped and rounded to `dash_angle_step` (issue 12: the
            // direction as sent drifted 6 cm in 30 cycles of `(dash 100 37.4)`).
            let rate = if leg.dir.abs() > 90.0 {
                sp.back_dash_rate
                    - ((sp.back_dash_rate - sp.side_dash_rate)
                        * (1.0 - (leg.dir.abs() - 90.0) / 90.0))
            } else {
                sp.side_dash_rate + ((1.0 - sp.side_dash_rate) * (1.0 - leg.dir.abs() / 90.0))
            };
            let rate = bound(0.0, rate, 1.0);
            let mag = (effort * actual * rate * dpr).abs() / slowness;
            let adir = if leg.back { leg.dir + 180.0 } else { leg.dir };
            Vec2::polar(mag, normalize_angle(body + deg2rad(adir)))
        };
        let la = leg_accel(&l, lc, p.effort, p.body, p.ptype.dash_power_rate);
        let ra = leg_accel(&r, rc, p.effort, p.body, p.ptype.dash_power_rate);
        let accel = (la + ra) * 0.5;
        if accel.is_finite() {
            p.obj.accel += accel;
        }
        let lbx = la.rotated(-p.body).x;
        let rbx = ra.rotated(-p.body).x;
        let rotation = (lbx - rbx) / (p.ptype.player_size * 2.0);
        if rotation != 0.0 && rotation.is_finite() {
            let noise = 1.0 + drand(rng, -p.obj.randp, p.obj.randp);
            p.body_next = normalize_angle(p.body + rotation * noise);
        }
    }

    /// `Stadium::incMovableObjects`: every connected object moves, then overlaps are
    /// resolved and a caught ball is put in front of its goalie. (rcssserver shuffles
    /// the order; the objects do not interact within `_inc`, so a fixed order only
    /// changes which random numbers each object's noise uses.)
    fn inc_movable_objects<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let sp = &self.params.server;
        let gw = sp.goal_width;
        let (wv, wr) = (self.weather.wind_vector, self.weather.wind_rand);
        let env = IncEnv {
            max_accel: self.ball.obj.max_accel,
            max_speed: self.ball.obj.max_speed,
            wind_vector: wv,
            wind_rand: wr,
            goal_width: gw,
        };
        inc_object(&mut self.ball.obj, &env, rng);
        for k in 0..self.movable.len() {
            let id = self.movable[k];
            let sp = &self.params.server;
            let p = &mut self.players[id.index()];
            if !p.enabled {
                continue;
            }
            // Player::maxAccel / maxSpeed: slower on the top half (y < 0).
            let slowness = if p.obj.pos.y < 0.0 {
                match p.side {
                    Side::Left => sp.slowness_on_top_for_left_team,
                    Side::Right => sp.slowness_on_top_for_right_team,
                }
            } else {
                1.0
            };
            let env = IncEnv {
                max_accel: p.obj.max_accel * slowness,
                max_speed: p.obj.max_speed * slowness,
                wind_vector: wv,
                wind_rand: wr,
                goal_width: gw,
            };
            // updateAngle happens inside _inc, after the acceleration.
            let hit = {
                let o = &mut p.obj;
                if o.accel.x != 0.0 || o.accel.y != 0.0 {
                    let tmp = o.accel.r();
                    if tmp > env.max_accel {
                        o.accel *= env.max_accel / tmp;
                    }
                    o.vel += o.accel;
                    let tmp = o.vel.r();
                    if tmp > env.max_speed {
                        o.vel *= env.max_speed / tmp;
                    }
                    o.accel = Vec2::ZERO;
                }
                p.body = p.body_next;
                p.neck = p.neck_next;
                inc_object(o, &env, rng)
            };
            if hit {
                p.state |= state::POST_COLLIDE;
                p.collision_acc.post = true;
            }
        }
        self.collisions();
        if let Some(c) = self.ball_catcher {
            let p = &self.players[c.index()];
            let rpos = Vec2::polar(p.obj.size + self.params.server.ball_size, p.body);
            self.ball.obj.pos = p.obj.pos + rpos;
        }
    }

    /// `Stadium::collisions`: up to 10 rounds of separating overlapping pairs (ball and
    /// player, player and player; in play both move apart, otherwise only the player is
    /// pushed off the ball), each object moving to the mean of its proposed positions;
    /// then every object that collided has its velocity multiplied by -0.1. Overlaps
    /// that a fast ball jumped over within the step are not seen.
    pub(crate) fn collisions(&mut self) {
        let n = self.players.len();
        let mut max_loop = 10;
        loop {
            let mut col = false;
            self.ball.obj.clear_collision();
            for p in self.players.iter_mut() {
                p.obj.clear_collision();
            }
            for i in 0..n {
                let p = &self.players[i];
                if !p.enabled || self.ball_catcher == Some(PlayerId(i as u8)) {
                    continue;
                }
                let r = self.ball.obj.size + p.obj.size;
                if self.ball.obj.pos.dist2(p.obj.pos) < r * r {
                    col = true;
                    let p = &mut self.players[i];
                    p.state |= state::BALL_COLLIDE | state::BALL_TO_PLAYER;
                    p.collision_acc.ball = true;
                    self.ball_touched(PlayerId(i as u8));
                    self.calc_ball_collision_pos(i);
                }
            }
            for i in 0..n.saturating_sub(1) {
                for j in i + 1..n {
                    let (a, b) = (&self.players[i], &self.players[j]);
                    if !a.enabled || !b.enabled {
                        continue;
                    }
                    let r = a.obj.size + b.obj.size;
                    if a.obj.pos.dist2(b.obj.pos) < r * r {
                        col = true;
                        for k in [i, j] {
                            let p = &mut self.players[k];
                            p.state |= state::PLAYER_COLLIDE;
                            p.collision_acc.player = true;
                        }
                        let (lo, hi) = self.players.split_at_mut(j);
                        calc_collision_pos(&mut lo[i].obj, &mut hi[0].obj, None);
                    }
                }
            }
            self.ball.obj.move_to_collision_pos();
            for p in self.players.iter_mut() {
                p.obj.move_to_collision_pos();
            }
            max_loop -= 1;
            if !(col && max_loop > 0) {
                break;
            }
        }
        self.ball.obj.update_collision_vel();
        for p in self.players.iter_mut() {
            p.obj.update_collision_vel();
        }
    }

    /// `Stadium::calcBallCollisionPos`.
    fn calc_ball_collision_pos(&mut self, i: usize) {
        if self.play_mode == PlayMode::PlayOn {
            calc_collision_pos(&mut self.ball.obj, &mut self.players[i].obj, None);
            return;
        }
        let ball = self.ball.obj.pos;
        let p = &self.players[i];
        let d = self.ball.obj.size + p.obj.size + EPS;
        let b2p = if ball == p.obj.pos {
            // rcssserver draws a random direction here; the core has no RNG in the
            // collision check, so it uses the body direction's opposite instead.
            Vec2::polar(d, p.body + std::f64::consts::PI)
        } else {
            (p.obj.pos - ball).normalized(d)
        };
        self.ball.obj.collide(ball);
        self.players[i].obj.collide(ball + b2p);
    }

    /// `Player::updateStamina`: recovery falls below `recover_dec_thr * stamina_max`,
    /// effort falls below `effort_dec_thr` and rises above `effort_inc_thr`, then stamina
    /// grows by `recovery * stamina_inc_max`, paid from the capacity.
    fn update_stamina(&mut self, id: PlayerId) {
        let sp = &self.params.server;
        let p = &mut self.players[id.index()];
        if p.stamina <= sp.recover_dec_thr * sp.stamina_max {
            if p.recovery > sp.recover_min {
                p.recovery -= sp.recover_dec;
            }
            if p.recovery < sp.recover_min {
                p.recovery = sp.recover_min;
            }
        }
        if p.stamina <= sp.effort_dec_thr * sp.stamina_max {
            if p.effort > p.ptype.effort_min {
                p.effort -= sp.effort_dec;
            }
            if p.effort < p.ptype.effort_min {
                p.effort = p.ptype.effort_min;
            }
        }
        if p.stamina >= sp.effort_inc_thr * sp.stamina_max && p.effort < p.ptype.effort_max {
            p.effort += sp.effort_inc;
            if p.effort > p.ptype.effort_max {
                p.effort = p.ptype.effort_max;
            }
        }
        let mut inc = (p.recovery * p.ptype.stamina_inc_max).min(sp.stamina_max - p.stamina);
        if sp.stamina_capacity >= 0.0 && inc > p.capacity {
            inc = p.capacity;
        }
        p.stamina += inc;
        if p.stamina > sp.stamina_max {
            p.stamina = sp.stamina_max;
        }
        if sp.stamina_capacity >= 0.0 {
            p.capacity -= inc;
            if p.capacity < 0.0 {
                p.capacity = 0.0;
            }
        }
    }

    /// `Stadium::checkAutoMode` (after the step, as rcssserver).
    fn check_auto_mode(&mut self) {
        if !self.params.server.auto_mode {
            return;
        }
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        let limit = self.params.maximum_time_cycles();
        if self.play_mode == PlayMode::BeforeKickOff && i64::from(self.time) < limit {
            if self.connected_players() == MAX_PLAYER * 2 || self.time > 0 {
                if self.auto.kick_off_wait > 0 {
                    self.auto.kick_off_wait -= 1;
                }
            } else if self.auto.connect_wait > 0 {
                self.auto.connect_wait -= 1;
            }
            if self.auto.kick_off_wait <= 0 || self.auto.connect_wait <= 0 {
                self.kick_off();
            }
        } else {
            self.auto.kick_off_wait = sp.kick_off_wait.max(0);
            self.auto.connect_wait = sp.connect_wait.max(0);
        }
        if self.play_mode == PlayMode::TimeOver {
            if self.auto.game_over_wait > 0 {
                self.auto.game_over_wait -= 1;
            }
            if self.auto.game_over_wait <= 0 && !self.auto.game_over {
                self.auto.game_over = true;
                self.events.push(Event::GameOver);
            }
        } else {
            self.auto.game_over_wait = sp.game_over_wait;
        }
    }
}

/// `Stadium::calcCollisionPos`: both objects move apart along the line through their
/// centres, symmetrically about the midpoint, to `(size_a + size_b)/2 + EPS` each.
fn calc_collision_pos(a: &mut Object, b: &mut Object, _random_dir: Option<f64>) {
    let mid = (a.pos + b.pos) / 2.0;
    let mut mid2a = a.pos - mid;
    let mut mid2b = b.pos - mid;
    let half = (a.size + b.size) / 2.0 + EPS;
    if a.pos == b.pos || ((a.pos - mid).r() < EPS && (b.pos - mid).r() < EPS) {
        // rcssserver separates objects exactly on top of each other at a random
        // angle; the core uses the x axis (no RNG inside the collision check).
        mid2a = Vec2::polar(half, 0.0);
        mid2b = Vec2::polar(half, std::f64::consts::PI);
    } else {
        mid2a = mid2a.normalized(half);
        mid2b = mid2b.normalized(half);
    }
    let mut apos = mid + mid2a;
    let mut bpos = mid + mid2b;
    let dist2 = (a.size + b.size).powi(2);
    let mut count = 0;
    while apos.dist2(bpos) < dist2 && count < 10 {
        mid2a = mid2a.normalized(mid2a.r() * 1.0001);
        mid2b = mid2b.normalized(mid2b.r() * 1.0001);
        apos = mid + mid2a;
        bpos = mid + mid2b;
        count += 1;
    }
    a.collide(apos);
    b.collide(bpos);
}
