//! Kicking the ball to a point at a wanted speed, with multi-kick when one kick cannot
//! give the ball the wanted velocity.
//!
//! rcssserver's kick (`Player::kick`): the ball gets the acceleration
//! `power * kick_power_rate * (1 - 0.25 * dir_diff / 180 - 0.25 * dist_diff /
//! kickable_margin)` towards `body + dir` (`dir_diff`: the ball's angle off the body,
//! `dist_diff`: the gap between the surfaces), added to its velocity and capped at
//! `ball_accel_max` (2.7); the speed is then capped at `ball_speed_max` (3). One kick
//! can therefore change the velocity by at most the radius `A` of a disc that shrinks
//! when the ball is far or behind. When the wanted velocity lies outside that disc
//! around the current velocity, the planner first kicks the ball to a better spot in
//! the kickable area (a ring of candidate positions around where I will be next cycle,
//! outside my body, away from opponents), from which the final kick can reach it
//! (CMUnited-99's and librcsc's multi-kick, with a small search instead of a table).

use crate::world::geom::ClampF;
use crate::world::geom::{Vec2, dir_deg, norm_deg, polar};
use crate::world::motion::{ball_first_speed_for, kick_rate};
use crate::world::{BodyCommand, Team, WorldState};

use super::{Outcome, Unable};

/// The speed wanted for the ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KickSpeed {
    /// The ball's speed right after the (last) kick, m/cycle.
    Initial(f64),
    /// The speed left when the ball reaches the target (rcssserver's decay series:
    /// `v0 = arrival + dist * (1 - ball_decay)`).
    Arrival(f64),
    /// As fast as the kicks can make it (up to `ball_speed_max`).
    Max,
}

/// A kick plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KickPlan {
    /// Kicks needed (1..=3).
    pub kicks: u8,
    /// This cycle's kick.
    pub first: BodyCommand,
    /// The ball velocity right after this cycle's kick (before its decay).
    pub ball_vel_after_first: Vec2,
    /// The ball velocity after the last kick (before its decay).
    pub final_vel: Vec2,
    /// The final speed the plan reaches (less than wanted only for `KickSpeed::Max`, or
    /// when nothing reaches the wanted speed: then the best reachable).
    pub reachable_speed: f64,
}

/// The state one kick acts on.
#[derive(Debug, Clone, Copy)]
struct KickState {
    /// Ball position and velocity.
    ball: Vec2,
    vel: Vec2,
    /// My position and velocity.
    me: Vec2,
    me_vel: Vec2,
    body: f64,
}

/// What the planner needs from the world.
struct Ctx<'a> {
    sp: &'a bridge::params::ServerParams,
    t: &'a bridge::params::PlayerTypeTraits,
    decay: f64,
    player_decay: f64,
    /// Opponents near the ball (positions and their kickable radius + margin).
    opponents: Vec<(Vec2, f64)>,
    target: Vec2,
    speed: KickSpeed,
}

impl Ctx<'_> {
    /// The largest velocity change one kick can give at `s` (the disc radius).
    fn accel_max(&self, s: &KickState) -> f64 {
        (self.sp.maxpower * kick_rate(self.sp, self.t, s.ball - s.me, s.body))
            .min(self.sp.ball_accel_max)
    }

    /// The wanted speed towards the target from ball position `b`.
    fn wanted(&self, b: Vec2) -> f64 {
        let s = match self.speed {
            KickSpeed::Initial(v) => v,
            KickSpeed::Arrival(v) => ball_first_speed_for(self.sp, (self.target - b).norm(), v),
            KickSpeed::Max => self.sp.ball_speed_max,
        };
        s.clampf(0.0, self.sp.ball_speed_max)
    }

    /// The fastest speed one kick reaches towards the target from `s` (the far edge of
    /// the disc of radius `A` around the velocity, along the direction; the server caps
    /// it at `ball_speed_max` keeping the direction), and the slowest.
    fn one_kick_range(&self, s: &KickState) -> Option<(f64, f64)> {
        let a = self.accel_max(s);
        let u = polar(1.0, dir_deg(self.target - s.ball));
        let along = s.vel.dot(&u);
        let across = s.vel.x * u.y - s.vel.y * u.x;
        if across.abs() > a {
            return None;
        }
        let h = (a * a - across * across).sqrt();
        let hi = (along + h).min(self.sp.ball_speed_max);
        // Nothing reaches a positive speed that way (the ball runs the other way too
        // fast to turn round in one kick).
        (hi > 0.0).then(|| ((along - h).max(0.0).min(hi), hi))
    }

    /// The kick (power, dir) that changes the ball velocity by `accel` at `s`.
    fn kick_for(&self, s: &KickState, accel: Vec2) -> Option<BodyCommand> {
        let rate = kick_rate(self.sp, self.t, s.ball - s.me, s.body);
        if rate <= 0.0 {
            return None;
        }
        let power = accel.norm() / rate;
        if power > self.sp.maxpower + 1e-6 || accel.norm() > self.sp.ball_accel_max + 1e-9 {
            return None;
        }
        Some(BodyCommand::Kick {
            power: power.min(self.sp.maxpower),
            dir: norm_deg(dir_deg(accel) - s.body),
        })
    }

    /// The final kick from `s`, if it reaches `speed` towards the target without the
    /// ball ending the step inside my body (rcssserver would push it out and bounce
    /// both: `vel *= -0.1`).
    fn final_kick(&self, s: &KickState, speed: f64) -> Option<(BodyCommand, Vec2)> {
        let v = polar(speed, dir_deg(self.target - s.ball));
        let a = v - s.vel;
        if a.norm() > self.accel_max(s) + 1e-9 {
            return None;
        }
        let me_next = s.me + s.me_vel;
        if ((s.ball + v) - me_next).norm() < self.t.player_size + self.sp.ball_size + 0.02 {
            return None;
        }
        Some((self.kick_for(s, a)?, v))
    }

    /// The state after a positioning kick that puts the ball at `rel` from where I will
    /// be: `None` when one kick cannot do it, or the spot is unsafe.
    fn reposition(&self, s: &KickState, rel: Vec2) -> Option<(BodyCommand, KickState, Vec2)> {
        let me_next = s.me + s.me_vel;
        let p = me_next + rel;
        let v_new = p - s.ball; // the step's displacement is the new velocity
        if v_new.norm() > self.sp.ball_speed_max {
            return None;
        }
        let a = v_new - s.vel;
        let cmd = self.kick_for(s, a)?;
        for (o, r) in &self.opponents {
            if (p - o).norm() < *r {
                return None;
            }
        }
        Some((
            cmd,
            KickState {
                ball: p,
                vel: v_new * self.decay,
                me: me_next,
                me_vel: s.me_vel * self.player_decay,
                body: s.body,
            },
            v_new,
        ))
    }

    /// Candidate positions for the ball relative to me: a ring inside the kickable
    /// area, outside my body.
    fn ring(&self, coarse: bool) -> Vec<Vec2> {
        let inner = self.t.player_size + self.sp.ball_size + 0.08;
        let outer = self.t.player_size + self.sp.ball_size + self.t.kickable_margin - 0.15;
        let (nd, na) = if coarse { (2, 12) } else { (4, 24) };
        let mut v = Vec::with_capacity(nd * na);
        for i in 0..nd {
            let d = if nd == 1 {
                inner
            } else {
                inner + (outer - inner) * i as f64 / (nd - 1) as f64
            };
            for k in 0..na {
                v.push(polar(d.max(inner), k as f64 * 360.0 / na as f64));
            }
        }
        v
    }
}

/// Kick the ball to `target` at the wanted speed, in up to `max_kicks` kicks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KickTo {
    pub target: Vec2,
    pub speed: KickSpeed,
    /// 1..=3 (default 3).
    pub max_kicks: u8,
    /// Keep positioning kicks this far from opponents' kickable areas (default 0.3 m).
    pub opponent_margin: f64,
}

impl KickTo {
    pub fn new(target: Vec2, speed: KickSpeed) -> KickTo {
        KickTo {
            target,
            speed,
            max_kicks: 3,
            opponent_margin: 0.3,
        }
    }
    pub fn max_kicks(mut self, n: u8) -> KickTo {
        self.max_kicks = n.clamp(1, 3);
        self
    }

    fn ctx<'a>(&self, w: &'a WorldState) -> Ctx<'a> {
        let params = w.params();
        let sp = &params.server;
        let me = w.me();
        let ball = w.ball().map_or(me.pos, |b| b.pos.value);
        let opponents = w
            .players()
            .filter(|p| p.team == Some(Team::Theirs) && (p.pos.value - ball).norm() < 5.0)
            .map(|p| {
                let t = params.player_type(p.type_id.unwrap_or(0));
                (p.pos.value, params.kickable_area(t) + self.opponent_margin)
            })
            .collect();
        Ctx {
            sp,
            t: &me.ptype,
            decay: sp.ball_decay,
            player_decay: me.ptype.player_decay,
            opponents,
            target: self.target,
            speed: self.speed,
        }
    }

    /// The plan, or `None` when the ball is not kickable.
    pub fn plan(&self, w: &WorldState) -> Option<KickPlan> {
        let me = w.me();
        let ball = w.ball()?;
        if !(self.target.x.is_finite() && self.target.y.is_finite()) {
            return None;
        }
        let ka = w.params().kickable_area(&me.ptype);
        if (ball.pos.value - me.pos).norm() > ka {
            return None;
        }
        let ctx = self.ctx(w);
        let s0 = KickState {
            ball: ball.pos.value,
            vel: ball.vel_or_zero(),
            me: me.pos,
            me_vel: me.vel,
            body: me.body,
        };
        plan_from(&ctx, &s0, self.max_kicks)
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if w.ball().is_none() {
            return Outcome::Unable(Unable::BallUnknown);
        }
        match self.plan(w) {
            None => Outcome::Unable(Unable::BallNotKickable),
            Some(p) if p.kicks == 1 => Outcome::last(p.first),
            Some(p) => Outcome::act(p.first),
        }
    }
}

/// The best plan from `s0`.
fn plan_from(ctx: &Ctx<'_>, s0: &KickState, max_kicks: u8) -> Option<KickPlan> {
    let wanted = ctx.wanted(s0.ball);
    // One kick.
    let mut best_one: Option<KickPlan> = None;
    if let Some((lo, hi)) = ctx.one_kick_range(s0) {
        let speed = wanted.clampf(lo, hi);
        if let Some((cmd, v)) = ctx.final_kick(s0, speed) {
            let plan = KickPlan {
                kicks: 1,
                first: cmd,
                ball_vel_after_first: v,
                final_vel: v,
                reachable_speed: speed,
            };
            if (speed - wanted).abs() < 1e-6
                || matches!(ctx.speed, KickSpeed::Max) && speed >= wanted - 0.05
            {
                return Some(plan);
            }
            best_one = Some(plan);
        }
    }
    if max_kicks < 2 {
        return best_one;
    }
    // Two kicks: position, then the final kick.
    let mut best: Option<(f64, KickPlan)> = None;
    let ring = ctx.ring(false);
    for rel in &ring {
        let Some((cmd, s1, v1)) = ctx.reposition(s0, *rel) else {
            continue;
        };
        let w1 = ctx.wanted(s1.ball);
        let Some((lo, hi)) = ctx.one_kick_range(&s1) else {
            continue;
        };
        let speed = w1.clampf(lo, hi);
        let Some((_, vf)) = ctx.final_kick(&s1, speed) else {
            continue;
        };
        // Prefer reaching the wanted speed, then the most comfortable final kick.
        let a = ctx.accel_max(&s1);
        let comfort = (vf - s1.vel).norm() / a.max(1e-9);
        let score = (w1 - speed).abs() * 10.0 + comfort;
        if best.as_ref().is_none_or(|(b, _)| score < *b) {
            best = Some((
                score,
                KickPlan {
                    kicks: 2,
                    first: cmd,
                    ball_vel_after_first: v1,
                    final_vel: vf,
                    reachable_speed: speed,
                },
            ));
        }
    }
    let reached = |p: &KickPlan, from: Vec2| (p.reachable_speed - ctx.wanted(from)).abs() < 0.05;
    if let Some((_, p)) = best
        && (reached(&p, s0.ball) || max_kicks < 3)
    {
        return Some(better(best_one, p));
    }
    // Three kicks: a coarse search of the first two positions.
    let mut best3: Option<(f64, KickPlan)> = None;
    let coarse = ctx.ring(true);
    for rel in &coarse {
        let Some((cmd, s1, v1)) = ctx.reposition(s0, *rel) else {
            continue;
        };
        for rel2 in &coarse {
            let Some((_, s2, _)) = ctx.reposition(&s1, *rel2) else {
                continue;
            };
            let w2 = ctx.wanted(s2.ball);
            let Some((lo, hi)) = ctx.one_kick_range(&s2) else {
                continue;
            };
            let speed = w2.clampf(lo, hi);
            let Some((_, vf)) = ctx.final_kick(&s2, speed) else {
                continue;
            };
            let comfort = (vf - s2.vel).norm() / ctx.accel_max(&s2).max(1e-9);
            let score = (w2 - speed).abs() * 10.0 + comfort;
            if best3.as_ref().is_none_or(|(b, _)| score < *b) {
                best3 = Some((
                    score,
                    KickPlan {
                        kicks: 3,
                        first: cmd,
                        ball_vel_after_first: v1,
                        final_vel: vf,
                        reachable_speed: speed,
                    },
                ));
            }
        }
    }
    let two = best.map(|(_, p)| p);
    let three = best3.map(|(_, p)| p);
    let mut out = best_one;
    for p in [two, three].into_iter().flatten() {
        out = Some(better(out, p));
    }
    out
}

/// The plan that reaches the higher speed (fewer kicks on a tie).
fn better(a: Option<KickPlan>, b: KickPlan) -> KickPlan {
    match a {
        Some(a) if a.reachable_speed + 0.05 >= b.reachable_speed => a,
        _ => b,
    }
}

/// Stop the ball: the kick that cancels its velocity, or as much of it as one kick can.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StopBall;

impl StopBall {
    pub fn new() -> StopBall {
        StopBall
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        let me = w.me();
        let Some(ball) = w.ball() else {
            return Outcome::Unable(Unable::BallUnknown);
        };
        let params = w.params();
        let sp = &params.server;
        let rel = ball.pos.value - me.pos;
        if rel.norm() > params.kickable_area(&me.ptype) {
            return Outcome::Unable(Unable::BallNotKickable);
        }
        let rate = kick_rate(sp, &me.ptype, rel, me.body);
        if rate <= 0.0 {
            return Outcome::Unable(Unable::BallNotKickable);
        }
        let v = ball.vel_or_zero();
        let a = (sp.maxpower * rate).min(sp.ball_accel_max);
        let need = v.norm();
        let power = (need.min(a) / rate).min(sp.maxpower);
        let body = BodyCommand::Kick {
            power,
            dir: norm_deg(dir_deg(-v) - me.body),
        };
        if need <= a {
            Outcome::last(body)
        } else {
            Outcome::act(body)
        }
    }
}

/// The fastest speed one kick can give the ball towards `dir` (degrees) now.
pub fn max_ball_speed(w: &WorldState, dir: f64) -> f64 {
    let me = w.me();
    let Some(ball) = w.ball() else { return 0.0 };
    let sp = &w.params().server;
    let a = (sp.maxpower * kick_rate(sp, &me.ptype, ball.pos.value - me.pos, me.body))
        .min(sp.ball_accel_max);
    let v = ball.vel_or_zero();
    let u = polar(1.0, dir);
    let along = v.dot(&u);
    let across = v.x * u.y - v.y * u.x;
    if across.abs() > a {
        return 0.0;
    }
    (along + (a * a - across * across).sqrt()).clampf(0.0, sp.ball_speed_max)
}

/// The first speed that brings the ball over `dist` with `arrival` speed left.
pub fn first_speed_for(w: &WorldState, dist: f64, arrival: f64) -> f64 {
    ball_first_speed_for(&w.params().server, dist, arrival)
}
