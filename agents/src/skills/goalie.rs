//! The goalie: positioning on the ball-goal line, catching, moving with the ball after a
//! catch, and kicking it out.

use crate::world::geom::{Vec2, angle_diff, v2};
use crate::world::{BodyCommand, ModeKind, Who, WorldState};

use super::ball::{Clear, Pass, lane_is_free};
use super::body::{GoTo, StaminaPolicy, TurnTo};
use super::kick::{KickSpeed, KickTo};
use super::{Outcome, Unable};

/// The guard point (absolute): on the segment from our goal's centre to the ball, at a
/// depth that grows with the ball's distance (`1 + 0.12 * dist`, 1..6 m: close to the
/// line for a near ball to narrow the angle late, further out for a far one), inside
/// our penalty area. With the ball unknown: 2 m in front of the goal.
pub fn guard_point(w: &WorldState) -> Vec2 {
    let f = w.field();
    let g = w.our_goal();
    let Some(b) = w.ball().map(|b| b.pos.value) else {
        return w.from_ours(v2(-f.half_length + 2.0, 0.0));
    };
    let rel = b - g;
    let dist = rel.norm();
    if dist < 1e-6 {
        return w.from_ours(v2(-f.half_length + 1.0, 0.0));
    }
    let depth = (1.0 + 0.12 * dist).clamp(1.0, 6.0).min(dist);
    let p = w.to_ours(g + rel * (depth / dist));
    // Inside the penalty area, in front of the goal line, not wider than the posts + 1.
    let x = p.x.clamp(
        -f.half_length + 0.5,
        -f.half_length + f.penalty_length - 1.0,
    );
    let y =
        p.y.clamp(-(f.goal_half_width + 1.0), f.goal_half_width + 1.0);
    w.from_ours(v2(x, y))
}

/// Go to the guard point, then face the ball.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GoaliePosition;

impl GoaliePosition {
    pub fn new() -> GoaliePosition {
        GoaliePosition
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if !w.me().goalie {
            return Outcome::Unable(Unable::NotGoalie);
        }
        let p = guard_point(w);
        // A far ball leaves time: a looser tolerance saves stamina.
        let ball_dist = w
            .ball()
            .map_or(30.0, |b| (b.pos.value - w.our_goal()).norm());
        let tol = (0.3 + ball_dist * 0.02).min(1.2);
        let go = GoTo::new(p)
            .tolerance(tol)
            .allow_back(true)
            .stamina(StaminaPolicy::normal(w.params()))
            .execute(w);
        if !matches!(go, Outcome::Done) {
            return go;
        }
        match w.ball() {
            Some(b) => TurnTo::point(b.pos.value).tolerance(10.0).execute(w),
            None => Outcome::Done,
        }
    }
}

/// The catch direction (relative to the body) if the ball is catchable now: I am the
/// goalie, in play, not banned (`catch_ban_cycle`), the ball in our penalty area and
/// in the catch rectangle (`catchable_area_l` x `catchable_area_w` towards
/// `body + dir`, `dir` in `[min_catch_angle, max_catch_angle]`), and it was not a
/// teammate's back pass.
pub fn catch_dir(w: &WorldState) -> Option<f64> {
    if w.back_pass_suspected() {
        return None;
    }
    w.catch_direction()
}

/// Catch the ball when it is catchable.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Catch;

impl Catch {
    pub fn new() -> Catch {
        Catch
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if !w.me().goalie {
            return Outcome::Unable(Unable::NotGoalie);
        }
        if w.ball().is_none() {
            return Outcome::Unable(Unable::BallUnknown);
        }
        match catch_dir(w) {
            Some(dir) => Outcome::last(BodyCommand::Catch { dir }),
            None => Outcome::Unable(Unable::NotCatchable),
        }
    }
}

/// Whether I hold the ball after a catch (our free kick after `goalie_catch_ball`).
fn holding(w: &WorldState) -> bool {
    let m = w.game().mode();
    w.me().goalie && m.kind == ModeKind::GoalieCatch && m.who == Some(Who::Us)
}

/// After a catch: `(move)` with the ball to a point inside our penalty area (at most
/// `goalie_max_moves` times; rcssserver answers `too_many_moves` beyond).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalieMoveWithBall {
    /// Absolute target; kept 1 m inside our penalty area.
    pub target: Vec2,
}

impl GoalieMoveWithBall {
    pub fn new(target: Vec2) -> GoalieMoveWithBall {
        GoalieMoveWithBall { target }
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if !w.me().goalie {
            return Outcome::Unable(Unable::NotGoalie);
        }
        let max = w.params().server.goalie_max_moves;
        if !holding(w) || (max >= 0 && w.me().goalie_moves >= max as u32) {
            return Outcome::Unable(Unable::NoMovesLeft);
        }
        let f = w.field();
        let o = w.to_ours(self.target);
        let x = o.x.clamp(
            -f.half_length + 1.0,
            -f.half_length + f.penalty_length - 1.0,
        );
        let y =
            o.y.clamp(-f.penalty_half_width + 1.0, f.penalty_half_width - 1.0);
        let p = w.from_ours(v2(x, y));
        if (p - w.me().pos).norm() < 0.3 {
            return Outcome::Done;
        }
        Outcome::last(BodyCommand::move_to(w.me().side, p))
    }
}

/// After a catch (or with the ball at the goalie's feet): pass to a free teammate up
/// the field, or clear to the wing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GoalieKickOut;

impl GoalieKickOut {
    pub fn new() -> GoalieKickOut {
        GoalieKickOut
    }

    /// The free teammate to pass to: recently seen, 10..40 m away, no opponent within
    /// 5 m of it or near the lane; the one furthest up the field.
    pub fn receiver(w: &WorldState) -> Option<u8> {
        let me = w.me().pos;
        let mut best: Option<(f64, u8)> = None;
        for t in w.teammates() {
            let Some(u) = t.unum else { continue };
            if t.pos.age > 5 {
                continue;
            }
            let p = t.pos.value;
            let d = (p - me).norm();
            if !(10.0..=40.0).contains(&d) {
                continue;
            }
            let marked = w.opponents().any(|o| (o.pos.value - p).norm() < 5.0);
            if marked || !lane_is_free(w, me, p, 2.5) {
                continue;
            }
            let up = w.to_ours(p).x;
            if best.is_none_or(|(b, _)| up > b) {
                best = Some((up, u));
            }
        }
        best.map(|(_, u)| u)
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if !w.me().goalie {
            return Outcome::Unable(Unable::NotGoalie);
        }
        if let Some(u) = Self::receiver(w) {
            let o = Pass::to_player(u).arrival_speed(1.5).execute(w);
            if o.is_act() {
                return o;
            }
        }
        // The wing with more room.
        let c = Clear::direction(w);
        match c {
            Some(a) => {
                // +y in the ours frame is 90 degrees there.
                let side = if angle_diff(a, w.from_ours_angle(90.0)) < 90.0 {
                    1.0
                } else {
                    -1.0
                };
                let t = w.from_ours(v2(-15.0, 28.0 * side));
                KickTo::new(t, KickSpeed::Max).max_kicks(2).execute(w)
            }
            None => Outcome::Unable(Unable::BallUnknown),
        }
    }
}
