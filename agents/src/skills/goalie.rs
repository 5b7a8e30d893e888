//! The goalie: positioning on the ball-goal line, catching, moving with the ball after a
//! catch, and kicking it out.

use crate::world::geom::{Vec2, angle_diff, dir_deg, norm_deg, v2};
use crate::world::motion;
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

/// Stop a shot: the ball's own course (no one touching it) crosses our goal line
/// between the posts, or within [`SaveShot::post_margin`] of them, and I move to be
/// within catching reach of it at one of the cycles before it does.
///
/// Why not [`super::intercept::Intercept`]: it turns first and then dashes forwards (or
/// backwards), and a shot from 12 m at 2.7 m/s is in the net in four or five cycles, two
/// of which a turn would waste. rcssserver 19's dash takes a direction (`(dash power
/// dir)`, at `dash_dir_rate` of the power: `side_dash_rate` at 90 degrees), so a goalie
/// facing the ball can step sideways at once. For every cycle `j` the ball is still in
/// the field this plans three ways to meet it (stand; `j` dashes straight at where the
/// ball will be; one turn towards it and `j - 1` dashes forwards), stepped with the
/// server's own dash and motion model ([`motion::dash_effect`],
/// [`motion::player_step`]), and takes the earliest that ends within reach. The catch
/// is checked against the ball's position before it moves (rcssserver's
/// `Player::catchBall` at the start of the step), so the plan compares the goalie after
/// `j` commands with the ball after `j` steps, at points inside our penalty area only
/// (a catch outside is a `catch_fault`). With no plan in reach it makes the attempt
/// that ends nearest: a shot is never watched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaveShot {
    /// Metres kept inside the catchable length (noise on the ball and on my dashes).
    pub margin: f64,
    /// A ball crossing the goal line this far outside a post still counts (the post
    /// can deflect it in; the ball's believed velocity has an error).
    pub post_margin: f64,
}

/// How [`SaveShot`] means to meet the ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SavePlan {
    /// Commands before the ball is within reach (the catch comes after them).
    pub cycles: u32,
    /// Where the ball is then.
    pub point: Vec2,
    /// The distance left between me and the ball then (at or under the reach: saved).
    pub miss: f64,
    /// Whether the plan ends within reach.
    pub reaches: bool,
    /// This cycle's command (`None`: stand, the ball comes to me).
    pub first: Option<BodyCommand>,
}

impl Default for SaveShot {
    fn default() -> Self {
        SaveShot::new()
    }
}

impl SaveShot {
    pub fn new() -> SaveShot {
        SaveShot {
            margin: 0.1,
            post_margin: 1.0,
        }
    }

    /// The ball's course (after 0, 1, 2... steps) up to the last point before our goal
    /// line, if it crosses the line in the goal mouth within 15 cycles (slower balls,
    /// a dribble's touches among them, are the interception's: an attacker will touch
    /// them again before they arrive).
    fn shot_course(&self, w: &WorldState) -> Option<Vec<Vec2>> {
        let sp = &w.params().server;
        let f = w.field();
        let b = w.ball().filter(|b| b.pos.age <= 1)?;
        let vel = b.vel.filter(|v| v.age <= 2)?.value;
        if vel.norm() < 0.5 {
            return None;
        }
        let (mut p, mut v) = (b.pos.value, vel);
        let mut course = vec![p];
        for _ in 0..15 {
            let (np, nv) = motion::ball_step(sp, p, v, Vec2::zeros());
            let o = w.to_ours(np);
            if o.x < -f.half_length {
                // Where the course meets the line (linear between the two samples).
                let po = w.to_ours(p);
                let t = (po.x + f.half_length) / (po.x - o.x).max(1e-9);
                let y = po.y + (o.y - po.y) * t;
                return (y.abs() <= f.goal_half_width + self.post_margin).then_some(course);
            }
            if nv.norm() < 0.1 {
                return None;
            }
            (p, v) = (np, nv);
            course.push(p);
        }
        None
    }

    /// The plan, or `None` when I am not the goalie or the ball is not a shot on our
    /// goal.
    pub fn plan(&self, w: &WorldState) -> Option<SavePlan> {
        let me = w.me();
        if !me.goalie {
            return None;
        }
        // An opponent with the ball at its feet has not shot yet.
        if let Some(b) = w.ball() {
            let reach = w.params().kickable_area(w.params().player_type(0)) + 0.1;
            if w.opponents()
                .any(|o| o.pos.age <= 1 && (o.pos.value - b.pos.value).norm() <= reach)
            {
                return None;
            }
        }
        let course = self.shot_course(w)?;
        let sp = &w.params().server;
        let t = &me.ptype;
        let reach = if w.back_pass_suspected() {
            // A teammate's ball: not to be caught; reach it to kick it away.
            w.params().kickable_area(t) - self.margin
        } else {
            sp.catchable_area_l - self.margin
        }
        .max(0.1);
        let speed = me.vel.norm();
        let max_turn = motion::max_turn(sp, t, speed);
        // Stepped with the server's model: `dashes` full-power dashes towards `dir`
        // (relative to `body`) after `turned` cycles of drifting with a turn.
        let simulate = |body: f64, dir: f64, turned: u32, cycles: u32| -> Vec2 {
            let (mut pos, mut vel, mut stamina) = (me.pos, me.vel, me.stamina);
            for k in 0..cycles {
                let accel = if k < turned {
                    Vec2::zeros()
                } else {
                    let e = motion::dash_effect(
                        sp,
                        t,
                        me.effort,
                        stamina,
                        sp.max_dash_power,
                        dir,
                        body,
                    );
                    stamina = (stamina - e.stamina_used).max(0.0);
                    e.accel
                };
                (pos, vel) = motion::player_step(sp, t, pos, vel, accel);
            }
            pos
        };
        let mut best: Option<SavePlan> = None;
        let catching = !w.back_pass_suspected();
        for (j, &ball) in course.iter().enumerate().skip(1) {
            let j = j as u32;
            // A catch outside our penalty area is a catch_fault: meet the ball inside.
            if catching && !w.in_our_penalty_area(ball) {
                continue;
            }
            let mut options: Vec<(f64, Option<BodyCommand>)> = Vec::with_capacity(3);
            // Stand: the ball comes to me.
            options.push(((simulate(me.body, 0.0, j, j) - ball).norm(), None));
            // Dash straight at the point, whatever my body's direction.
            let dir = motion::dash_dir_used(sp, norm_deg(dir_deg(ball - me.pos) - me.body));
            options.push((
                (simulate(me.body, dir, 0, j) - ball).norm(),
                Some(BodyCommand::Dash {
                    power: sp.max_dash_power,
                    dir,
                }),
            ));
            // Turn to face it (one turn), then dash forwards.
            let diff = norm_deg(dir_deg(ball - me.pos) - me.body);
            if j >= 2 && diff.abs() > 1.0 && diff.abs() <= max_turn {
                let body = me.body + diff;
                options.push((
                    (simulate(body, 0.0, 1, j) - ball).norm(),
                    Some(BodyCommand::Turn {
                        moment: motion::turn_moment_for(sp, t, diff, speed),
                    }),
                ));
            }
            let (miss, first) = options
                .into_iter()
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .expect("three options");
            let plan = SavePlan {
                cycles: j,
                point: ball,
                miss,
                reaches: miss <= reach,
                first,
            };
            if plan.reaches {
                return Some(plan);
            }
            if best.is_none_or(|b| plan.miss < b.miss) {
                best = Some(plan);
            }
        }
        best
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if !w.me().goalie {
            return Outcome::Unable(Unable::NotGoalie);
        }
        match self.plan(w) {
            None => Outcome::Unable(Unable::NotAShot),
            Some(SavePlan {
                first: Some(cmd), ..
            }) => Outcome::act(cmd),
            // Standing is the plan: face the ball, or keep still when already facing.
            Some(p) => {
                let diff = norm_deg(dir_deg(p.point - w.me().pos) - w.me().body);
                if diff.abs() > 30.0 && p.cycles >= 2 {
                    let sp = &w.params().server;
                    Outcome::act(BodyCommand::Turn {
                        moment: motion::turn_moment_for(sp, &w.me().ptype, diff, w.me().vel.norm()),
                    })
                } else {
                    Outcome::Done
                }
            }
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
