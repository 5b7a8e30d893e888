//! With the ball: dribble, shoot, pass, clear, hold, kick-off.

use crate::world::geom::{Vec2, angle_diff, dir_deg, norm_deg, polar};
use crate::world::intercept::{InterceptConfig, reach_point};
use crate::world::motion::{ball_travel, kick_rate};
use crate::world::{BodyCommand, Team, WorldState};

use super::intercept::Intercept;
use super::kick::{KickSpeed, KickTo, StopBall};
pub use super::pass::{Pass, PassTarget};
pub use super::shoot::Shoot;
use super::{Outcome, Unable};

pub(crate) fn kickable(w: &WorldState) -> Result<(), Unable> {
    let me = w.me();
    let b = w.ball().ok_or(Unable::BallUnknown)?;
    if (b.pos.value - me.pos).norm() > w.params().kickable_area(&me.ptype) {
        return Err(Unable::BallNotKickable);
    }
    Ok(())
}

/// Dribble: kick the ball a few metres ahead in a direction, then follow it
/// (intercept) until it is kickable again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dribble {
    /// Global direction, degrees.
    pub dir: f64,
    /// How far ahead each kick puts the ball (default 3 m).
    pub kick_distance: f64,
}

impl Dribble {
    pub fn new(dir: f64) -> Dribble {
        Dribble {
            dir: norm_deg(dir),
            kick_distance: 3.0,
        }
    }
    pub fn kick_distance(mut self, m: f64) -> Dribble {
        self.kick_distance = m.clamp(0.5, 15.0);
        self
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        match kickable(w) {
            Err(Unable::BallNotKickable) => return Intercept::new().execute(w),
            Err(e) => return Outcome::Unable(e),
            Ok(()) => {}
        }
        let me = w.me();
        let sp = &w.params().server;
        let (ball, bv) = w
            .ball()
            .map_or((me.pos, Vec2::zeros()), |b| (b.pos.value, b.vel_or_zero()));
        let off = angle_diff(me.body, self.dir);
        if off > 60.0 {
            // Facing away: turn first while the ball stays within reach, stop it if it
            // would not. Kicking it around my body instead costs a cycle a kick and
            // tends to leave the ball where the next kick must move it again. Within
            // reach: the ball against me next cycle (each moved by its velocity), and
            // again with both velocities decayed once.
            let next_rel = (ball + bv * sp.ball_decay) - (me.pos + me.vel * me.ptype.player_decay);
            let reach = w.params().kickable_area(&me.ptype);
            let free = w
                .nearest_opponent_to(me.pos)
                .is_none_or(|o| (o.pos.value - me.pos).norm() > 3.0);
            if free
                && (ball + bv - me.pos - me.vel).norm() < reach * 0.8
                && next_rel.norm() < reach * 0.8
            {
                let t = super::body::TurnTo::angle(self.dir).execute(w);
                if t.is_act() {
                    return t;
                }
            } else if free && bv.norm() > 0.2 {
                return StopBall::new().execute(w);
            }
        }
        // Still facing away from the dribble: a short kick, so the turn that follows
        // does not lose the ball.
        let d = if off > 60.0 {
            self.kick_distance.min(1.5)
        } else {
            self.kick_distance
        };
        let target = me.pos + polar(d, self.dir);
        // The ball should be at the target when I am: my cycles to get there.
        let mut cfg = InterceptConfig::kickable(sp, &me.ptype, 0.3);
        cfg.max_cycles = 30;
        let mut mover = w.self_mover();
        mover.body = Some(if off > 60.0 { me.body } else { self.dir });
        let n = reach_point(sp, &mover, target, &cfg)
            .map_or(4, |p| p.cycles())
            .clamp(2, 20);
        let dist = (target - ball).norm();
        // v0 covering `dist` in n cycles: dist = v0 (1 - q^n) / (1 - q).
        let unit = ball_travel(sp, 1.0, n);
        let v0 = if unit > 0.0 { dist / unit } else { 1.0 };
        // The ball already rolls ahead from my last kick: run after it. A cycle spent
        // kicking is a cycle without a dash (rcssserver takes one body command a
        // cycle), so kicking a ball that is still within reach every cycle stalls the
        // dribble while opponents close in.
        let u = polar(1.0, self.dir);
        if off <= 60.0
            && bv.dot(&u) >= 0.6 * v0.max(0.5)
            && angle_diff(dir_deg(bv), self.dir) < 25.0
        {
            let follow = super::body::GoTo::new(ball + bv * 2.0)
                .tolerance(0.3)
                .execute(w);
            if follow.is_act() {
                return follow;
            }
        }
        let kick = KickTo::new(target, KickSpeed::Initial(v0.min(sp.ball_speed_max))).max_kicks(2);
        match kick.execute(w) {
            Outcome::Act { body, .. } => Outcome::last(body),
            other => other,
        }
    }
}

/// Clear: kick hard and far up-field, towards the nearer touch line, in the direction
/// with the most room between opponents.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Clear;

impl Clear {
    pub fn new() -> Clear {
        Clear
    }

    /// The direction (global degrees) of the clearance.
    pub fn direction(w: &WorldState) -> Option<f64> {
        let b = w.ball()?.pos.value;
        let ob = w.to_ours(b);
        // Up-field, bent towards the nearer touch line.
        let side = if ob.y.abs() < 1.0 {
            // The side with fewer opponents.
            let (l, r) = w.opponents().fold((0, 0), |(l, r), o| {
                if w.to_ours(o.pos.value).y < 0.0 {
                    (l + 1, r)
                } else {
                    (l, r + 1)
                }
            });
            if l <= r { -1.0 } else { 1.0 }
        } else {
            ob.y.signum()
        };
        let mut best: Option<(f64, f64)> = None;
        for k in 0..=8 {
            // 0 (straight up-field) to 60 degrees towards the line.
            let a_ours = side * f64::from(k) * 7.5;
            let a = w.from_ours_angle(a_ours);
            let mut room = 60.0f64;
            for o in w.opponents() {
                let rel = o.pos.value - b;
                if rel.norm() > 25.0 {
                    continue;
                }
                room = room.min(angle_diff(dir_deg(rel), a));
            }
            // Aiming out of the pitch is no clearance: keep the landing point inside.
            let land = b + polar(30.0, a);
            let inside = w.to_ours(land).y.abs() < w.field().half_width + 2.0;
            let score = room + if inside { 0.0 } else { -30.0 } - f64::from(k) * 0.5;
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, a));
            }
        }
        best.map(|(_, a)| a)
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if let Err(e) = kickable(w) {
            return Outcome::Unable(e);
        }
        let Some(a) = Clear::direction(w) else {
            return Outcome::Unable(Unable::BallUnknown);
        };
        let b = w.ball().map_or(w.me().pos, |b| b.pos.value);
        KickTo::new(b + polar(40.0, a), KickSpeed::Max)
            .max_kicks(1)
            .execute(w)
    }
}

/// Hold the ball: keep it in my kickable area on the far side from the nearest
/// opponent (in front of me when no opponent is near).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HoldBall;

impl HoldBall {
    pub fn new() -> HoldBall {
        HoldBall
    }

    /// Where the ball should be relative to me.
    fn spot(w: &WorldState) -> Vec2 {
        let me = w.me();
        let p = w.params();
        let d =
            p.kickable_area(&me.ptype) * 0.6 + (me.ptype.player_size + p.server.ball_size) * 0.4;
        let away = w
            .nearest_opponent_to(me.pos)
            .filter(|o| (o.pos.value - me.pos).norm() < 6.0)
            .map(|o| dir_deg(me.pos - o.pos.value));
        polar(d, away.unwrap_or(me.body))
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if let Err(e) = kickable(w) {
            return Outcome::Unable(e);
        }
        let me = w.me();
        let sp = &w.params().server;
        let Some(ball) = w.ball() else {
            return Outcome::Unable(Unable::BallUnknown);
        };
        let rel = Self::spot(w);
        let me_next = me.pos + me.vel;
        let want = me_next + rel;
        let (b, v) = (ball.pos.value, ball.vel_or_zero());
        if (b + v - want).norm() < 0.15 && v.norm() < 0.1 {
            return Outcome::Done;
        }
        // Kick so the ball is at the spot next cycle: its new velocity is the step.
        let a = want - b - v;
        let rate = kick_rate(sp, &me.ptype, b - me.pos, me.body);
        if rate > 0.0 && a.norm() <= (sp.maxpower * rate).min(sp.ball_accel_max) {
            return Outcome::act(BodyCommand::Kick {
                power: (a.norm() / rate).min(sp.maxpower),
                dir: norm_deg(dir_deg(a) - me.body),
            });
        }
        StopBall::new().execute(w)
    }
}

/// Our kick-off: the first touch, a kick to `target` (a teammate's position, usually
/// just behind the centre line) arriving at 1 m/cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KickOff {
    pub target: Vec2,
}

impl KickOff {
    pub fn new(target: Vec2) -> KickOff {
        KickOff { target }
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if !w.game().is_our_kick_off() {
            return Outcome::Unable(Unable::NotOurKickOff);
        }
        match kickable(w) {
            Err(Unable::BallNotKickable) => {
                // Walk up to the ball (it is still on the centre spot).
                let b = w.ball().map_or(Vec2::zeros(), |b| b.pos.value);
                super::body::GoTo::new(b).tolerance(0.6).execute(w)
            }
            Err(e) => Outcome::Unable(e),
            Ok(()) => KickTo::new(self.target, KickSpeed::Arrival(1.0))
                .max_kicks(2)
                .execute(w),
        }
    }
}

/// No opponent is believed within `width` of the segment `from`-`to` (a pass lane).
pub fn lane_is_free(w: &WorldState, from: Vec2, to: Vec2, width: f64) -> bool {
    !w.players().any(|p| {
        p.team == Some(Team::Theirs)
            && crate::world::geom::dist_to_segment(p.pos.value, from, to) < width
    })
}
