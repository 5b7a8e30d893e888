//! Tackle: win the ball from a dribbler who can kick it and I cannot.
//!
//! rcssserver (`Player::tackle`, protocol 12 and later) takes `(tackle dir)`, a
//! direction relative to the body. The tackle succeeds with probability
//! `1 - ((x / tackle_dist)^e + (|y| / tackle_width)^e)`, where `(x, y)` is the ball in
//! the body frame, `tackle_back_dist` replaces `tackle_dist` behind the player and
//! `e = tackle_exponent`. With the defaults (2.0, 1.25, 6) it reaches about twice as far
//! as the kickable area: a ball 1.5 m straight ahead is won 82 % of the time. On success
//! the ball is accelerated by `(max_back_tackle_power + (max_tackle_power -
//! max_back_tackle_power) (1 - |dir| / 180°)) tackle_power_rate`, scaled by `1 - 0.5
//! |ball angle| / 180°`, toward `body + dir`. Either way the player is then frozen for
//! `tackle_cycles`. This skill never asks for a foul (`foul` false): a detected foul
//! gives the other team a free kick and a card.

use crate::world::WorldState;
use crate::world::geom::{Vec2, dir_deg, norm_deg, rotate};
use crate::world::motion;
use crate::world::{BallState, BodyCommand};

use super::body::{GoTo, StaminaPolicy};
use super::{Outcome, Unable};

/// Tackle the ball toward a global direction, when it succeeds with at least
/// `min_probability`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tackle {
    /// Wanted global direction of the ball, degrees.
    pub dir: f64,
    /// Below this success probability the skill is `Unable(Unreachable)`.
    pub min_probability: f64,
}

impl Tackle {
    pub fn new(dir: f64) -> Tackle {
        Tackle {
            dir: norm_deg(dir),
            min_probability: 0.8,
        }
    }

    pub fn min_probability(mut self, p: f64) -> Tackle {
        self.min_probability = p.clamp(0.0, 1.0);
        self
    }

    /// The chance that a tackle now succeeds (rcssserver's formula above), from the
    /// believed ball and my body.
    pub fn probability(w: &WorldState) -> Option<f64> {
        let rel = ball_in_body_frame(w)?;
        let sp = &w.params().server;
        let reach = if rel.x > 0.0 {
            sp.tackle_dist
        } else {
            sp.tackle_back_dist
        };
        if reach.abs() <= 1e-5 || sp.tackle_width <= 0.0 {
            return Some(0.0);
        }
        let fail = (rel.x.abs() / reach).powf(sp.tackle_exponent)
            + (rel.y.abs() / sp.tackle_width).powf(sp.tackle_exponent);
        Some((1.0 - fail).clamp(0.0, 1.0))
    }

    /// The ball's acceleration for a tackle toward `rel_dir` (degrees from the body),
    /// protocol 12 and later.
    pub fn power(w: &WorldState, rel_dir: f64) -> f64 {
        let sp = &w.params().server;
        let Some(rel) = ball_in_body_frame(w) else {
            return 0.0;
        };
        let ball_angle = rel.y.atan2(rel.x).to_degrees().abs();
        let a = norm_deg(rel_dir).abs();
        (sp.max_back_tackle_power
            + (sp.max_tackle_power - sp.max_back_tackle_power) * (1.0 - a / 180.0))
            * sp.tackle_power_rate
            * (1.0 - 0.5 * ball_angle / 180.0)
    }

    /// Toward `goal`, but a tackle loses power with the angle from the body: among the
    /// directions within 90 degrees of the body, the one that sends the ball furthest
    /// toward `goal` (power times the cosine to the goal's direction).
    pub fn toward(w: &WorldState, goal: Vec2) -> Tackle {
        let me = w.me();
        let want = dir_deg(goal - me.pos);
        let mut best = (f64::NEG_INFINITY, want);
        for (rel, abs) in fan(me.body) {
            let gain = Tackle::power(w, rel) * (abs - want).to_radians().cos();
            if gain > best.0 {
                best = (gain, abs);
            }
        }
        // The exact goal direction, when it lies within the searched fan.
        let rel_want = norm_deg(want - me.body);
        if rel_want.abs() <= 90.0 && Tackle::power(w, rel_want) >= best.0 {
            best.1 = want;
        }
        Tackle::new(best.1)
    }

    /// Toward whoever of us the tackled ball reaches first: over the fan of
    /// directions [`Tackle::toward`] searches, the ball leaves with its own velocity
    /// plus the tackle's push ([`Tackle::power`]; rcssserver adds the accelerations of
    /// a cycle, capped at `ball_speed_max`) and is stepped along its decaying course;
    /// the first player within reach of it (a kickable area plus a metre a cycle,
    /// from where each is believed, a cycle's reaction for both sides, a tie going to
    /// them) takes it. A direction that gives it to a teammate scores by how far
    /// upfield the teammate takes it; one that gives it to them scores least, less
    /// the nearer to our goal; one that rolls out of the pitch lies between. With no
    /// teammate to find, this is [`Tackle::toward`] `goal`.
    ///
    /// Why: toward their goal, the tackled ball rolled 20–40 m into helios-base's
    /// midfield, which collected it 8 cycles later; 59 of 67 tackles of one game gave
    /// the ball straight back (`.rcg` of a versus game).
    pub fn to_teammate(w: &WorldState, goal: Vec2) -> Tackle {
        let me = w.me();
        let Some(ball) = w.ball() else {
            return Tackle::toward(w, goal);
        };
        let players: Vec<(Vec2, bool)> = w
            .teammates()
            .filter(|t| t.confidence() > 0.3)
            .map(|t| (t.pos.value, true))
            .chain(
                w.opponents()
                    .filter(|o| o.confidence() > 0.3)
                    .map(|o| (o.pos.value, false)),
            )
            .collect();
        if !players.iter().any(|(_, ours)| *ours) {
            return Tackle::toward(w, goal);
        }
        let reach = w.params().kickable_area(&me.ptype);
        let mut best: Option<(f64, f64)> = None;
        for (rel, abs) in fan(me.body) {
            let push = crate::world::geom::polar(Tackle::power(w, rel), abs);
            let score = tackled_ball_score(w, ball, push, &players, reach);
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, abs));
            }
        }
        best.map_or_else(|| Tackle::toward(w, goal), |(_, dir)| Tackle::new(dir))
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if w.me().tackle_expires > 0 {
            return Outcome::Unable(Unable::Unreachable);
        }
        match Tackle::probability(w) {
            None => Outcome::Unable(Unable::BallUnknown),
            Some(p) if p < self.min_probability => Outcome::Unable(Unable::Unreachable),
            Some(_) => Outcome::last(BodyCommand::Tackle {
                power_or_dir: norm_deg(self.dir - w.me().body),
                foul: false,
            }),
        }
    }
}

/// The tackle's fan: (direction from the body, global direction) every 15 degrees
/// within 90 of the body.
fn fan(body: f64) -> impl Iterator<Item = (f64, f64)> {
    (-6..=6).map(move |k| {
        let rel = f64::from(k) * 15.0;
        (rel, norm_deg(body + rel))
    })
}

/// How good it is for us that a tackle pushes `ball` by `push`: see
/// [`Tackle::to_teammate`]. The ball is stepped by rcssserver's model
/// ([`motion::ball_step`]: the push added to its velocity in the first step).
fn tackled_ball_score(
    w: &WorldState,
    ball: &BallState,
    push: Vec2,
    players: &[(Vec2, bool)],
    reach: f64,
) -> f64 {
    let sp = &w.params().server;
    let field = w.field();
    let (mut pos, mut vel) = (ball.pos.value, ball.vel_or_zero());
    let mut accel = push;
    for n in 1..=40u32 {
        (pos, vel) = motion::ball_step(sp, pos, vel, accel);
        accel = Vec2::zeros();
        if !field.in_pitch(pos) {
            // Out: their throw-in or goal kick, or our corner; better than losing it
            // at once, worse than keeping it.
            return -20.0 + 0.2 * w.to_ours(pos).x;
        }
        let run = f64::from(n.saturating_sub(1));
        let first = players
            .iter()
            .filter(|(p, _)| (*p - pos).norm() <= reach + run)
            .min_by_key(|(_, ours)| *ours);
        if let Some((_, ours)) = first {
            let x = w.to_ours(pos).x;
            return if *ours {
                100.0 + x
            } else {
                -100.0 + 0.5 * (pos - w.our_goal()).norm()
            };
        }
        if vel.norm() < 0.05 {
            break;
        }
    }
    // Nobody near where it stops: a loose ball, scored by where it lies.
    0.5 * w.to_ours(pos).x
}

/// The believed ball in my body frame (x ahead, y to the left), as rcssserver's
/// tackle sees it.
fn ball_in_body_frame(w: &WorldState) -> Option<Vec2> {
    let me = w.me();
    Some(rotate(w.ball()?.pos.value - me.pos, -me.body))
}

/// An opponent who can kick the ball now (within its kickable area, a margin added for
/// the error of where I believe it is).
pub fn opponent_controls(w: &WorldState, margin: f64) -> bool {
    let Some(b) = w.ball() else { return false };
    let reach = w.params().kickable_area(&w.me().ptype) + margin;
    w.opponents()
        .filter(|p| p.confidence() > 0.5)
        .any(|p| (p.pos.value - b.pos.value).norm() <= reach)
}

/// Block a dribbler: get in front of the ball on its way to `goal` and come at it
/// face on, so that the ball runs into my tackle (or kick) reach. Intercepting the
/// ball's free path instead is always a step late: the dribbler kicks it again before
/// it stops where the interception expected it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// What the dribbler heads for (our goal).
    pub goal: Vec2,
    /// How fast a dribbler moves with the ball, metres a cycle.
    pub dribble_speed: f64,
}

impl Block {
    pub fn new(goal: Vec2) -> Block {
        Block {
            goal,
            dribble_speed: 0.6,
        }
    }

    /// The way the dribbler goes: where the ball is moving, when it moves at a
    /// dribble's pace, bent a quarter towards `goal`; else straight at `goal`. A winger
    /// runs down the touch line, not at the goal (helios-base's wingers take the ball
    /// to the corner and cross it), and a block on the goal line is passed by.
    pub fn heading(&self, w: &WorldState) -> Option<Vec2> {
        let b = w.ball()?;
        let to_goal = (self.goal - b.pos.value).try_normalize(1e-9)?;
        let v = b.vel_or_zero();
        match v.try_normalize(1e-9) {
            Some(u) if v.norm() > 0.25 => (u * 0.75 + to_goal * 0.25).try_normalize(1e-9),
            _ => Some(to_goal),
        }
    }

    /// The first point of the dribbler's way (`heading`) that I reach (within a
    /// tackle's reach, plus a cycle to turn) no later than the dribbler, up to 30
    /// cycles ahead.
    pub fn point(&self, w: &WorldState) -> Option<Vec2> {
        let b = w.ball()?.pos.value;
        let me = w.me();
        let u = self.heading(w)?;
        let speed = me.ptype.player_speed_max.min(1.0);
        let reach = w.params().server.tackle_dist * 0.75;
        (0..30).map(f64::from).find_map(|k| {
            let p = b + u * (self.dribble_speed * k);
            ((p - me.pos).norm() - reach <= speed * (k - 1.0).max(0.0)).then_some(p)
        })
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        let Some(b) = w.ball().map(|b| b.pos.value) else {
            return Outcome::Unable(Unable::BallUnknown);
        };
        let me = w.me().pos;
        let Some(p) = self.point(w) else {
            return Outcome::Unable(Unable::Unreachable);
        };
        let ahead = self.heading(w).is_some_and(|u| (me - b).dot(&u) > 0.0);
        // In its way: go straight at the ball, which faces me to it.
        let (target, tolerance) = if ahead && (me - b).norm() < 4.0 {
            (b, 0.3)
        } else {
            (p, 0.5)
        };
        GoTo::new(target)
            .tolerance(tolerance)
            .stamina(StaminaPolicy::urgent(w.params()))
            .execute(w)
    }
}
