//! Passing: to a teammate, leading it by its velocity, or to a point, with the arrival
//! speed chosen from rcssserver's decay series.

use crate::world::geom::Vec2;
use crate::world::motion::{ball_cycles_to_travel, ball_first_speed_for};
use crate::world::{PlayerState, WorldState};

use super::ball::kickable;
use super::kick::{KickSpeed, KickTo};
use super::{Outcome, Unable};

/// The lead point for teammate `unum` from the ball's position, for the ball to
/// arrive with `arrival` speed: `None` if the teammate or the ball is unknown.
pub fn lead_point(w: &WorldState, unum: u8, arrival: f64) -> Option<Vec2> {
    let from = w.ball()?.pos.value;
    let r = w.teammate(unum)?;
    Some(lead_point_of(
        w,
        from,
        r.pos.value,
        r.vel_or_zero(),
        arrival,
    ))
}

/// Where to pass to a receiver at `pos` moving with the (post-decay) velocity `vel`,
/// so that the ball arrives with `arrival` speed: the point it will have run to when
/// the ball gets there (a running player covers `vel / player_decay` per cycle), by
/// fixed-point iteration on the ball's travel time.
pub fn lead_point_of(w: &WorldState, from: Vec2, pos: Vec2, vel: Vec2, arrival: f64) -> Vec2 {
    let sp = &w.params().server;
    let decay = w.params().player_type(0).player_decay.max(0.05);
    let run = vel / decay;
    let run = if run.norm() > 1.05 {
        run * (1.05 / run.norm())
    } else {
        run
    };
    let mut t = pos;
    for _ in 0..4 {
        let dist = (t - from).norm();
        let v0 = ball_first_speed_for(sp, dist, arrival).min(sp.ball_speed_max);
        let n = ball_cycles_to_travel(sp, v0, dist).unwrap_or(20).min(30);
        t = pos + run * f64::from(n);
    }
    w.field().clamp_to_pitch(t, 1.0)
}

/// Pass to a teammate (leading it by its velocity) or to a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pass {
    pub to: PassTarget,
    /// The ball's speed at the receiver (default 1.2 m/cycle).
    pub arrival_speed: f64,
    pub max_kicks: u8,
}

/// Whom or where to pass to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PassTarget {
    Player(u8),
    Point(Vec2),
}

impl Pass {
    pub fn to_player(unum: u8) -> Pass {
        Pass {
            to: PassTarget::Player(unum),
            arrival_speed: 1.2,
            max_kicks: 2,
        }
    }
    pub fn to_point(p: Vec2) -> Pass {
        Pass {
            to: PassTarget::Point(p),
            arrival_speed: 1.2,
            max_kicks: 2,
        }
    }
    pub fn arrival_speed(mut self, v: f64) -> Pass {
        self.arrival_speed = v.clamp(0.0, 3.0);
        self
    }
    pub fn max_kicks(mut self, n: u8) -> Pass {
        self.max_kicks = n.clamp(1, 3);
        self
    }

    /// The point the ball is kicked to.
    pub fn target(&self, w: &WorldState) -> Option<Vec2> {
        let from = w.ball()?.pos.value;
        match self.to {
            PassTarget::Point(p) => Some(p),
            PassTarget::Player(u) => {
                let r: &PlayerState = w.teammate(u)?;
                Some(lead_point_of(
                    w,
                    from,
                    r.pos.value,
                    r.vel_or_zero(),
                    self.arrival_speed,
                ))
            }
        }
    }

    /// The kick that makes this pass now (`None` without a target).
    pub fn kick(&self, w: &WorldState) -> Option<KickTo> {
        let t = self.target(w)?;
        Some(KickTo::new(t, KickSpeed::Arrival(self.arrival_speed)).max_kicks(self.max_kicks))
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if let Err(e) = kickable(w) {
            return Outcome::Unable(e);
        }
        let Some(kick) = self.kick(w) else {
            return Outcome::Unable(Unable::NoTarget);
        };
        kick.execute(w)
    }
}
