//! Shooting: the best point of their goal, at full speed.

use crate::world::geom::{Vec2, angle_diff, dir_deg, v2};
use crate::world::{WorldState, motion};

use super::ball::kickable;
use super::kick::{KickSpeed, KickTo};
use super::{Outcome, Unable};

/// A shot target and its score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShotTarget {
    pub point: Vec2,
    /// The smallest angle (degrees, from the ball) between the shot line and an
    /// opponent in front of the goal (the goalie counts double): larger is safer.
    pub score_deg: f64,
    /// How many metres the fastest opponent is short of the shot's path when the ball
    /// passes (the goalie's catch reach counted): positive, nobody gets there in time.
    /// From [`crate::world::motion::ball_path_margin`], stepped until the ball crosses
    /// the goal line.
    pub margin: f64,
}

/// The speed a shot leaves with, m/cycle: at most `ball_speed_max`, and what one full
/// kick gives a well-placed ball (`maxpower * kick_power_rate`, 100 * 0.027 = 2.7 with
/// rcssserver's defaults).
fn shot_speed(w: &WorldState) -> f64 {
    let sp = &w.params().server;
    sp.ball_speed_max
        .min(sp.maxpower * w.me().ptype.kick_power_rate)
}

/// The opponents who could stop a shot, each with its reach: the goalie's catch reach
/// (`catchable_area_l` along, half of `catchable_area_w` across), the others' kickable
/// area. They run at `player_speed_max` (see [`crate::world::motion::ball_path_margin`]).
fn shot_opponents(w: &WorldState) -> Vec<(Vec2, f64)> {
    let sp = &w.params().server;
    let catch_reach = sp.catchable_area_l.hypot(sp.catchable_area_w * 0.5);
    let kick_reach = sp.kickable_margin + sp.player_size + sp.ball_size;
    w.opponents()
        .filter(|o| o.confidence() > 0.1)
        .map(|o| (o.pos.value, if o.goalie { catch_reach } else { kick_reach }))
        .collect()
}

/// The best point of their goal to shoot at: along the goal mouth (0.7 m inside the
/// posts), the one with the widest angle to the goalie and the other opponents between
/// the ball and the goal line (CMUnited's shoot to the best corner).
pub fn best_target(w: &WorldState) -> Option<ShotTarget> {
    let b = w.ball()?.pos.value;
    let goal = w.their_goal();
    let half = w.field().goal_half_width - 0.7;
    let s = w.our_sign();
    let v0 = shot_speed(w);
    let opponents = shot_opponents(w);
    let sp = &w.params().server;
    let mut best: Option<ShotTarget> = None;
    let steps = 16;
    for i in 0..=steps {
        let y = -half + 2.0 * half * f64::from(i) / f64::from(steps);
        let t = v2(goal.x, y);
        let shot_dir = dir_deg(t - b);
        let shot_len = (t - b).norm();
        let mut score = 90.0f64;
        for o in w.opponents() {
            let rel = o.pos.value - b;
            // Only those between the ball and the goal line.
            if rel.x * s <= 0.0 || rel.norm() > shot_len + 3.0 {
                continue;
            }
            let a = angle_diff(dir_deg(rel), shot_dir);
            let a = if o.goalie { a * 0.5 } else { a };
            score = score.min(a);
        }
        // Ties: the corner (far from the centre) is harder for a goalie to reach.
        let score = score + 0.01 * y.abs();
        // The point the goalie and the others are furthest from reaching in time wins;
        // the angle breaks ties.
        let margin = if shot_len < 1e-6 {
            0.0
        } else {
            let dir = (t - b) / shot_len;
            let run = sp.player_speed_max;
            motion::ball_path_margin(
                sp,
                b,
                dir,
                v0,
                shot_len,
                50,
                run,
                &opponents,
                f64::NEG_INFINITY,
            )
            .0
        };
        let better = |bt: &ShotTarget| {
            margin > bt.margin + 1e-9
                || ((margin - bt.margin).abs() <= 1e-9 && score > bt.score_deg)
        };
        if best.as_ref().is_none_or(better) {
            best = Some(ShotTarget {
                point: t,
                score_deg: score,
                margin,
            });
        }
    }
    best
}

/// Shoot at the best point of their goal at full speed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Shoot {
    /// At most this many kicks (default 2: a positioning kick when the ball is badly
    /// placed; 1 for a one-touch shot).
    pub max_kicks: Option<u8>,
    /// The point to shoot at, when the caller has chosen it with [`best_target`]
    /// already this cycle (default: chosen here).
    pub target: Option<Vec2>,
}

impl Shoot {
    pub fn new() -> Shoot {
        Shoot {
            max_kicks: None,
            target: None,
        }
    }
    /// Shoot at a target chosen this cycle (saves choosing it twice).
    pub fn at(mut self, target: Vec2) -> Shoot {
        self.target = Some(target);
        self
    }
    pub fn max_kicks(mut self, n: u8) -> Shoot {
        self.max_kicks = Some(n.clamp(1, 3));
        self
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if let Err(e) = kickable(w) {
            return Outcome::Unable(e);
        }
        let Some(point) = self.target.or_else(|| best_target(w).map(|t| t.point)) else {
            return Outcome::Unable(Unable::NoTarget);
        };
        // An opponent within reach of the ball: no time for a positioning kick.
        let b = w.ball().map_or(w.me().pos, |b| b.pos.value);
        let pressed = w
            .nearest_opponent_to(b)
            .is_some_and(|o| (o.pos.value - b).norm() < 2.5);
        let kicks = self.max_kicks.unwrap_or(if pressed { 1 } else { 2 });
        KickTo::new(point, KickSpeed::Max)
            .max_kicks(kicks)
            .execute(w)
    }
}
