//! The external behaviour: it reads the world state and the internal state, and picks
//! the cycle's commands.
//!
//! It cannot reach the locker-room agreement: its only inputs are `&WorldState` and
//! `&InternalState`, and neither holds or points to the agreement (the internal
//! behaviours copied what it needs, the target and the set play, into the internal
//! state as plain data). This is the paper's split: internal behaviours decide *where*
//! a player belongs; external behaviours decide what it does there.
//!
//! ```compile_fail
//! // The internal state has no way to the agreement:
//! fn peek(i: &agents::team::internal::InternalState) -> &config::Agreement {
//!     &i.agreement
//! }
//! ```

use config::Point;

use crate::skills::ball::{Clear, Dribble, HoldBall, KickOff, Pass, Shoot};
use crate::skills::body::{GoTo, StaminaPolicy, TurnTo, paced_power};
use crate::skills::goalie::{Catch, GoalieKickOut, GoalieMoveWithBall, GoaliePosition, SaveShot};
use crate::skills::intercept::Intercept;
use crate::skills::kick::{KickSpeed, KickTo};
use crate::skills::neck::{NeckControl, SearchBall};
use crate::skills::tackle::{self, Block, Tackle};
use crate::skills::{Outcome, Unable, shoot};
use crate::world::{BodyCommand, Commands, Vec2, WorldState};

use super::behaviours::Line;
use super::internal::{InternalState, SetPlayAction};

/// The least success probability worth a tackle: a miss freezes the tackler for
/// `tackle_cycles` (10) with the dribbler still on the ball.
const TACKLE_PROBABILITY: f64 = 0.8;
/// In our own half (a failed tackle costs `tackle_cycles`, 10; a dribbler let through
/// costs a shot).
const TACKLE_PROBABILITY_OWN_HALF: f64 = 0.6;
/// How far beyond its kickable area a dribbler has the ball (its touches push the
/// ball about 1 m ahead; helios-base's dribble kicks it up to 2 m).
const DRIBBLE_REACH: f64 = 1.2;

/// What the external behaviour chose, for the runtime to send and to tell teammates.
#[derive(Debug, Clone, Default)]
pub struct Decision {
    pub commands: Commands,
    /// I'm going for the ball (teammates should not).
    pub chasing: bool,
    /// I passed to this teammate, aiming at that point (absolute frame).
    pub passed_to: Option<(u8, Vec2)>,
    /// The kick plan of that pass in play, for its later kicks (a plan of two or
    /// three kicks leaves the ball at my feet after the first: see `agent::Agent`).
    pub pass_kick: Option<KickTo>,
    /// A short label for logs and telemetry.
    pub label: &'static str,
}

fn dist(a: Vec2, b: Vec2) -> f64 {
    (a - b).norm()
}

fn v(p: Point) -> Vec2 {
    Vec2::new(p.x, p.y)
}

/// Our-frame agreement point to the world's absolute frame.
fn abs(w: &WorldState, p: Point) -> Vec2 {
    w.from_ours(v(p))
}

/// Decide the cycle.
pub fn decide(w: &WorldState, st: &InternalState) -> Decision {
    let mut d = Decision::default();
    let game = w.game();
    if w.me().pos_age.is_none() {
        // Never localized yet: look around.
        set(&mut d, SearchBall::new().execute(w), "search");
        finish_neck(w, &mut d);
        return d;
    }
    if game.can_move() {
        before_kick_off(w, st, &mut d);
    } else if st.goalie && w.game().is_our_set_play() && w.me().kickable && st.set_play.is_none() {
        // The goalie holds the ball after a catch: move, then kick out.
        goalie_with_ball(w, &mut d);
    } else if game.is_our_set_play() {
        our_set_play(w, st, &mut d);
    } else if game.is_their_set_play() {
        their_set_play(w, st, &mut d);
    } else if game.is_play_on() {
        play_on(w, st, &mut d);
    } else {
        // Drop ball, pauses: go to the spot, face the ball.
        go_or_face(w, abs(w, st.target.spot), 1.0, &mut d, "stoppage");
    }
    finish_neck(w, &mut d);
    d
}

fn set(d: &mut Decision, o: Outcome, label: &'static str) -> bool {
    // A skill's command with a non-finite number is refused by the effector; then the
    // cycle goes without a body command rather than sending garbage.
    match o.body() {
        Some(body) if d.commands.replace_body(body).is_ok() => {
            d.label = label;
            true
        }
        _ => false,
    }
}

fn finish_neck(w: &WorldState, d: &mut Decision) {
    if let Err(e) = NeckControl::new()
        .decide(w, &d.commands)
        .apply(&mut d.commands)
    {
        tracing::debug!(error = %e, "neck/view command refused");
    }
}

/// Go to `p` unless within `tol`; then face the ball.
fn go_or_face(w: &WorldState, p: Vec2, tol: f64, d: &mut Decision, label: &'static str) {
    go_or_face_with(w, GoTo::new(p).tolerance(tol), d, label);
}

/// [`go_or_face`] with a `GoTo` set up by the caller (a power cap, say).
fn go_or_face_with(w: &WorldState, go: GoTo, d: &mut Decision, label: &'static str) {
    let o = go.execute(w);
    if !set(d, o, label)
        && let Some(b) = w.ball()
    {
        set(d, TurnTo::point(b.pos.value).execute(w), label);
    }
}

fn before_kick_off(w: &WorldState, st: &InternalState, d: &mut Decision) {
    // Before a kick-off players may `move` anywhere in their own half.
    let spot = match &st.set_play {
        Some(sp) => sp.location,
        None => st.target.home,
    };
    let spot = Point::new(spot.x.min(-0.5), spot.y);
    let target = abs(w, spot);
    if dist(w.me().pos, target) > 1.0 && w.me().counters.r#move < 50 {
        if d.commands
            .replace_body(BodyCommand::move_to(w.me().side, target))
            .is_ok()
        {
            d.label = "move";
        }
    } else if let Some(b) = w.ball() {
        set(d, TurnTo::point(b.pos.value).execute(w), "face");
    }
}

fn goalie_with_ball(w: &WorldState, d: &mut Decision) {
    let o = GoalieMoveWithBall::new(w.from_ours(Vec2::new(-40.0, 0.0))).execute(w);
    if !set(d, o, "goalie-move") {
        set(d, GoalieKickOut::new().execute(w), "goalie-kick");
    }
}

fn our_set_play(w: &WorldState, st: &InternalState, d: &mut Decision) {
    let Some(ball) = w.ball() else {
        set(d, SearchBall::new().execute(w), "search");
        return;
    };
    let ball_pos = ball.pos.value;
    // Who kicks: the set play's kicker; with no set play in force, whoever is
    // nearest to the ball.
    let (kicker, action) = match &st.set_play {
        Some(sp) => (!matches!(sp.action, SetPlayAction::Hold), Some(&sp.action)),
        None => (nearest_teammate_is_me(w, ball_pos), None),
    };
    if st.goalie && w.game().mode().kind == crate::world::ModeKind::GoalieCatch {
        goalie_with_ball(w, d);
        return;
    }
    if !kicker {
        let spot = st
            .set_play
            .as_ref()
            .map(|sp| abs(w, sp.location))
            .unwrap_or(abs(w, st.target.spot));
        go_or_face(w, spot, 1.0, d, "set-play-position");
        return;
    }
    if !w.me().kickable {
        let o = Intercept::new()
            .stamina(StaminaPolicy::urgent(w.params()))
            .execute(w);
        if !set(d, o, "set-play-approach") {
            set(
                d,
                GoTo::new(ball_pos).tolerance(0.5).execute(w),
                "set-play-approach",
            );
        }
        return;
    }
    // Give the others a moment to take their places (a few cycles after the call).
    let waited = w.tick().saturating_sub(w.game().mode_changed_tick);
    if waited < 15 && w.game().mode().kind != crate::world::ModeKind::KickOff {
        if let Some(sp) = &st.set_play
            && let SetPlayAction::PassTo { target, .. } = sp.action
        {
            set(d, TurnTo::point(abs(w, target)).execute(w), "set-play-wait");
        }
        if d.commands.body().is_some() {
            return;
        }
    }
    let o = match action {
        Some(SetPlayAction::PassTo { unum, target }) => {
            d.passed_to = Some((*unum, abs(w, *target)));
            let p = Pass::to_player(*unum).execute(w);
            if p.is_act() {
                p
            } else {
                KickTo::new(abs(w, *target), KickSpeed::Arrival(1.2)).execute(w)
            }
        }
        Some(SetPlayAction::Shoot) => Shoot::new().execute(w),
        Some(SetPlayAction::KickTo(p)) => KickTo::new(abs(w, *p), KickSpeed::Max).execute(w),
        _ => {
            if w.game().mode().kind == crate::world::ModeKind::KickOff {
                KickOff::new(w.from_ours(Vec2::new(-8.0, 0.0))).execute(w)
            } else {
                on_ball_choice(w, d)
            }
        }
    };
    set(d, o, "set-play-kick");
}

fn their_set_play(w: &WorldState, st: &InternalState, d: &mut Decision) {
    let spot = st
        .set_play
        .as_ref()
        .map(|sp| abs(w, sp.location))
        .unwrap_or(abs(w, st.target.spot));
    if st.goalie {
        let o = GoaliePosition::new().execute(w);
        if set(d, o, "goalie-position") {
            return;
        }
    }
    go_or_face(w, spot, 1.0, d, "their-set-play");
}

fn nearest_teammate_is_me(w: &WorldState, p: Vec2) -> bool {
    let mine = dist(w.me().pos, p);
    w.teammates()
        .filter(|t| t.confidence() > 0.2 && !t.goalie)
        .all(|t| dist(t.pos.value, p) > mine - 0.01)
}

fn play_on(w: &WorldState, st: &InternalState, d: &mut Decision) {
    if st.goalie {
        goalie_play_on(w, st, d);
        return;
    }
    let Some(ball) = w.ball() else {
        set(d, SearchBall::new().execute(w), "search");
        return;
    };
    let avoiding = st.memory.avoid_ball_until.is_some();
    if w.me().kickable && !avoiding {
        let o = on_ball_choice(w, d);
        set(d, o, d.label);
        return;
    }
    // An opponent can kick the ball and I cannot: tackle it away when the tackle
    // is likely to succeed (a failed one freezes me for `tackle_cycles` all the same).
    // A dribbler pushes the ball a metre or two ahead of itself between touches, so it
    // has the ball when it is within reach of it plus a stride.
    let dribbled = !avoiding && tackle::opponent_controls(w, DRIBBLE_REACH);
    if dribbled {
        // In our half a dribbler let go is a shot or a cross: take a riskier tackle.
        let p = if w.to_ours(ball.pos.value).x < 0.0 {
            TACKLE_PROBABILITY_OWN_HALF
        } else {
            TACKLE_PROBABILITY
        };
        let o = Tackle::to_teammate(w, w.their_goal())
            .min_probability(p)
            .execute(w);
        if set(d, o, "tackle") {
            return;
        }
    }
    // A teammate said it passed to me: the ball is mine to meet, whoever the
    // interception table says is fastest (the passer stands at the ball for a cycle or
    // two, and a receiver getting open walked away from the ball's path: in replays
    // against helios-base every pass after a kick-off was picked up that way).
    if !avoiding && receiving(w) {
        d.chasing = true;
        let o = Intercept::new().execute(w);
        if set(d, o, "receive") {
            return;
        }
    }
    if !avoiding && should_chase(w, st) {
        d.chasing = true;
        // The ball is at an opponent's feet: block its way to our goal rather than
        // run after the ball.
        if dribbled {
            let o = Block::new(w.our_goal()).execute(w);
            if set(d, o, "block") {
                return;
            }
        }
        let o = Intercept::new().execute(w);
        if set(d, o, "intercept") {
            return;
        }
        set(
            d,
            GoTo::new(ball.pos.value).tolerance(0.5).execute(w),
            "chase",
        );
        return;
    }
    // Marking: between the assigned opponent and our goal, when the ball is in our half.
    if let Some((opp, _)) = st.memory.mark
        && let Some(o) = w.opponent(opp)
        && w.to_ours(ball.pos.value).x < 10.0
    {
        let goal = w.our_goal();
        let dir = (goal - o.pos.value)
            .try_normalize(1e-9)
            .unwrap_or(Vec2::new(-1.0, 0.0));
        let spot = o.pos.value + dir * 2.0;
        go_or_face(w, spot, 1.0, d, "mark");
        return;
    }
    let mut spot = abs(w, st.target.spot);
    // The back line keeps its shape (see `apply_hold_line`).
    if Line::of(st.target.home) != Line::Back && w.interceptions().our_team_first() {
        spot = open_spot(w, st, spot, ball.pos.value);
    }
    let go = GoTo::new(spot).tolerance(1.5).max_power(paced_power(w));
    go_or_face_with(w, go, d, "position");
}

/// In possession, a receiver gets open: the point near its position's spot (within 4 m
/// forward or back and 6 m across, inside the home range, onside) that is furthest from
/// opponents and best served by a pass from the ball, without crowding a teammate.
/// Against a team that holds its shape, the gaps between its players are where a pass
/// arrives (the paper's flexible positioning, in possession).
pub fn open_spot(w: &WorldState, st: &InternalState, spot: Vec2, ball: Vec2) -> Vec2 {
    let opponents: Vec<Vec2> = w
        .opponents()
        .filter(|o| o.confidence() > 0.2)
        .map(|o| o.pos.value)
        .collect();
    let mates: Vec<Vec2> = w
        .teammates()
        .filter(|t| t.confidence() > 0.2 && !t.goalie)
        .map(|t| t.pos.value)
        .collect();
    let onside = w.offside_line_ours() - 0.7;
    let me = w.me().pos;
    let score = |p: Vec2| {
        let open = opponents
            .iter()
            .map(|o| dist(*o, p))
            .fold(f64::INFINITY, f64::min)
            .min(8.0);
        // The pass lane: how far each opponent stands off the line from the ball, less
        // what it runs while the ball travels to it (about a third of the ball's way).
        let line = p - ball;
        let len = line.norm().max(1e-6);
        let lane = opponents
            .iter()
            .filter_map(|o| {
                let t = (o - ball).dot(&line) / len;
                (t > 0.0 && t < len).then(|| {
                    let off = (o - ball - line * (t / len)).norm();
                    off - 1.0 - 0.35 * t
                })
            })
            .fold(5.0, f64::min)
            .max(-5.0);
        let crowd: f64 = mates.iter().map(|m| (6.0 - dist(*m, p)).max(0.0)).sum();
        open + lane - crowd - 0.25 * dist(p, spot) - 0.1 * dist(p, me)
    };
    let base = w.to_ours(spot);
    let mut best = (score(spot), spot);
    for dx in [-4.0, -2.0, 0.0, 2.0, 4.0] {
        for dy in [-6.0, -3.0, 0.0, 3.0, 6.0] {
            let q = config::nearest_point_in(
                &st.target.home_range,
                Point::new(base.x + dx, base.y + dy),
            );
            let q = Vec2::new(q.x.min(onside.max(base.x)), q.y);
            let p = w.from_ours(q);
            let v = score(p);
            if v > best.0 {
                best = (v, p);
            }
        }
    }
    best.1
}

/// Go for the ball if I'm the team's fastest to it (a teammate who announced it goes for
/// it and is about as fast wins the tie). The rigid team also requires the ball to be in
/// the position's max range; flexible players leave their max range only for a ball they
/// are fastest to.
fn should_chase(w: &WorldState, st: &InternalState) -> bool {
    let table = w.interceptions();
    let Some(mine) = table.self_cycles else {
        return false;
    };
    let teammate = table.fastest_teammate.map(|(_, c)| c).unwrap_or(u32::MAX);
    let fastest = mine <= teammate;
    // A teammate going for it and within two cycles of me keeps it.
    let announced = w.teammates().any(|t| {
        t.unum.is_some_and(|u| {
            w.teammate_intent(u)
                .is_some_and(|i| i.age <= 3 && matches!(i.intent, bus::Intent::GoToBall))
                && table
                    .entries
                    .iter()
                    .any(|e| e.unum == Some(u) && e.cycles <= mine + 2)
        })
    });
    let in_range = table
        .self_point
        .map(|p| st.target.max_range.contains(to_point(w.to_ours(p))))
        .unwrap_or(false);
    if st.rigid {
        return fastest && in_range;
    }
    // When the other team will get there first by a margin, the second-fastest of a
    // unit also closes down (max_chasers), else only the fastest goes.
    let second = st.target.max_chasers >= 2
        && in_range
        && table
            .fastest_opponent
            .is_some_and(|(_, c)| c + 3 < mine.min(teammate))
        && mine <= teammate + 3;
    (fastest && !announced) || second
}

/// A pass to me is on its way: heard from its passer, the ball moving and away from
/// the passer's feet (a multi-kick pass is still being kicked), and no other teammate
/// but the passer more than three cycles ahead of me to it.
fn receiving(w: &WorldState) -> bool {
    let Some(p) = w.pass_for_me() else {
        return false;
    };
    let Some(ball) = w.ball() else {
        return false;
    };
    let passer_has_it = w.teammate(p.from).is_some_and(|t| {
        dist(t.pos.value, ball.pos.value) < w.params().kickable_area(&w.me().ptype)
    });
    if passer_has_it {
        return false;
    }
    let table = w.interceptions();
    let mine = table.self_cycles.unwrap_or(u32::MAX);
    // Another teammate who will be there well before me takes it (a pass that ran
    // past me to a second receiver, or one that was cut short).
    table
        .fastest_teammate
        .is_none_or(|(u, c)| u == p.from || c + 3 >= mine)
}

fn to_point(p: Vec2) -> Point {
    Point::new(p.x, p.y)
}

/// With the ball at my feet: shoot, pass, dribble, clear or hold (CMUnited's order of
/// preference, by where I am and how free I am).
fn on_ball_choice(w: &WorldState, d: &mut Decision) -> Outcome {
    let me = w.me().pos;
    let ours = w.to_ours(me);
    let goal = w.their_goal();
    let to_goal = dist(me, goal);
    let pressure = w
        .opponents()
        .filter(|o| o.confidence() > 0.3)
        .map(|o| dist(o.pos.value, me))
        .fold(f64::INFINITY, f64::min);
    // Shoot when close, or from further out with a clear angle.
    // A full-power shot (3 m/cycle, decaying by 0.94) reaches the goal line from 20 m
    // in about 8 cycles, too slow for a goalie set on the near post only from close in.
    if to_goal < 12.0 {
        d.label = "shoot";
        return Shoot::new().execute(w);
    }
    if to_goal < 24.0
        && let Some(t) = shoot::best_target(w)
        && t.score_deg > 3.0
    {
        d.label = "shoot";
        return Shoot::new().at(t.point).execute(w);
    }
    // One list of the opponents a pass must get past, for both pass checks.
    let opponents = path_opponents(w);
    // A through ball into the space behind their back line, for a forward to run onto:
    // the way past a deep defence (and the only way to shoot from close range).
    if to_goal < 45.0
        && let Some((unum, target)) = best_through_pass(w, &opponents)
    {
        d.label = "through-pass";
        d.passed_to = Some((unum, target));
        let kick = KickTo::new(target, KickSpeed::Arrival(0.8));
        d.pass_kick = Some(kick);
        let o = kick.execute(w);
        if o.is_act() {
            return o;
        }
    }
    let pass = best_pass(w, &opponents);
    let pressed = pressure < 3.5;
    // Pressed within range of their goal, a shot is worth more than losing the ball.
    if pressed && to_goal < 25.0 && pass.is_none() {
        d.label = "shoot";
        return Shoot::new().execute(w);
    }
    // Under pressure: pass if anyone is free, else clear from our half or dribble away.
    // Free: pass when a teammate is much better placed, else carry the ball forward.
    // Near their goal, a pass that leaves a teammate closer to goal and free is worth
    // more than a shot from here (the paper's pass-or-shoot decision, analytic form).
    let better_placed = |aim: Vec2| dist(aim, goal) + 4.0 < to_goal;
    let pass_now = match pass {
        Some((_, _, score)) if pressed => score > 0.0,
        Some((_, aim, _)) if to_goal < 30.0 && better_placed(aim) => true,
        Some((_, _, score)) => score > 14.0,
        None => false,
    };
    if pass_now && let Some((unum, target, _)) = pass {
        d.label = "pass";
        d.passed_to = Some((unum, target));
        // `on_ball_choice` runs with the ball kickable, the check `Pass::execute`
        // adds before building this same kick.
        d.pass_kick = Pass::to_player(unum).kick(w);
        let o = d
            .pass_kick
            .map_or(Outcome::Unable(Unable::NoTarget), |k| k.execute(w));
        if o.is_act() {
            return o;
        }
    }
    if pressed && ours.x < -20.0 {
        d.label = "clear";
        return Clear::new().execute(w);
    }
    d.label = "dribble";
    // In open space push the ball further ahead (faster), close to opponents keep it near.
    let room = (pressure - 2.0).clamp(2.0, 8.0);
    let o = Dribble::new(dribble_direction(w))
        .kick_distance(room)
        .execute(w);
    if o.is_act() {
        return o;
    }
    d.label = "hold";
    let o = HoldBall::new().execute(w);
    if o.is_act() {
        o
    } else {
        Clear::new().execute(w)
    }
}

/// Toward their goal, bent away from the nearest opponent in front.
fn dribble_direction(w: &WorldState) -> f64 {
    let me = w.me().pos;
    let goal = w.their_goal();
    let base = (goal - me).y.atan2((goal - me).x).to_degrees();
    let threat = w
        .opponents()
        .filter(|o| o.confidence() > 0.3)
        .map(|o| (o.pos.value - me, o))
        .filter(|(r, _)| r.norm() < 8.0)
        .min_by(|a, b| a.0.norm().total_cmp(&b.0.norm()));
    match threat {
        Some((r, _)) => {
            let a = r.y.atan2(r.x).to_degrees();
            let diff = normalize(a - base);
            if diff.abs() < 45.0 {
                normalize(base - diff.signum() * 45.0)
            } else {
                base
            }
        }
        None => base,
    }
}

fn normalize(a: f64) -> f64 {
    let mut a = a % 360.0;
    if a > 180.0 {
        a -= 360.0;
    } else if a <= -180.0 {
        a += 360.0;
    }
    a
}

/// The opponents a pass must get past, as [`path_margin`] takes them: each reaches one
/// metre (its kickable area, about) and runs one metre a cycle.
pub fn path_opponents(w: &WorldState) -> Vec<(Vec2, f64)> {
    w.opponents()
        .filter(|o| o.confidence() > 0.2)
        .map(|o| (o.pos.value, 1.0))
        .collect()
}

/// A pass's path against [`path_opponents`]: the margin (positive: nobody cuts it) and
/// the distance the ball goes, up to 60 cycles, stopping at the first cut.
fn path_margin(
    sp: &bridge::params::ServerParams,
    from: Vec2,
    dir: Vec2,
    v0: f64,
    len: f64,
    opponents: &[(Vec2, f64)],
) -> (f64, f64) {
    crate::world::motion::ball_path_margin(sp, from, dir, v0, len, 60, 1.0, opponents, 0.0)
}

/// The pass evaluation (the analytic baseline the learned layers will replace): for
/// each teammate, the ball is sent to its lead point at a speed that arrives at about
/// 1.2 m/s; the pass is safe when no opponent can reach any point of the ball's path
/// before the ball gets there (opponent speed one metre a cycle, plus its kickable
/// reach, a cycle's reaction). The score prefers passes that gain ground toward their
/// goal and reach a free receiver.
pub fn best_pass(w: &WorldState, opponents: &[(Vec2, f64)]) -> Option<(u8, Vec2, f64)> {
    let me = w.me().pos;
    let my_x = w.to_ours(me).x;
    let offside_x = w.offside_line_ours();
    let sp = &w.params().server;
    let mut best: Option<(f64, u8, Vec2)> = None;
    for t in w.teammates().filter(|t| t.confidence() > 0.4 && !t.goalie) {
        let Some(unum) = t.unum else { continue };
        let aim = crate::skills::pass::lead_point(w, unum, 1.2).unwrap_or(t.pos.value);
        let line = aim - me;
        let len = line.norm();
        if !(4.0..40.0).contains(&len) {
            continue;
        }
        let tx = w.to_ours(aim).x;
        if tx > offside_x + 0.5 || tx < my_x - 15.0 {
            continue;
        }
        // Step the ball along the pass and check every opponent against every point.
        let v0 = crate::world::motion::ball_first_speed_for(sp, len, 1.2).min(sp.ball_speed_max);
        let (margin, travelled) = path_margin(sp, me, line / len, v0, len, opponents);
        if margin <= 0.0 || travelled < len * 0.9 {
            continue;
        }
        let free = opponents
            .iter()
            .map(|(o, _)| dist(*o, aim))
            .fold(f64::INFINITY, f64::min)
            .min(12.0);
        let to_goal = dist(aim, w.their_goal());
        let gain = tx - my_x;
        let score = gain + free - 0.3 * to_goal + 12.0;
        if best.as_ref().is_none_or(|b| score > b.0) {
            best = Some((score, unum, aim));
        }
    }
    best.map(|(score, u, p)| (u, p, score))
}

/// A pass into space: for each teammate ahead of me and onside, points 5 to 13 m
/// further toward their goal. The pass is on when the teammate gets there no later than
/// two cycles after the ball (arriving at 0.8 m/s) and every opponent needs at least two
/// cycles more than both; nothing may cut the ball's path. The point nearest their goal
/// wins.
fn best_through_pass(w: &WorldState, opponents: &[(Vec2, f64)]) -> Option<(u8, Vec2)> {
    let me = w.me().pos;
    let my_x = w.to_ours(me).x;
    let offside_x = w.offside_line_ours();
    let sp = &w.params().server;
    let goal = w.their_goal();
    let mut best: Option<(f64, u8, Vec2)> = None;
    for t in w.teammates().filter(|t| t.confidence() > 0.5 && !t.goalie) {
        let Some(unum) = t.unum else { continue };
        let tp = t.pos.value;
        let tx = w.to_ours(tp).x;
        if tx < my_x || tx > offside_x {
            continue;
        }
        for ahead in [5.0, 9.0, 13.0] {
            let ours_target = w.to_ours(tp) + Vec2::new(ahead, 0.0);
            if ours_target.x > 49.0 || ours_target.y.abs() > 30.0 {
                continue;
            }
            let target = w.from_ours(ours_target);
            let len = dist(target, me);
            if !(6.0..40.0).contains(&len) {
                continue;
            }
            let v0 = crate::world::motion::ball_first_speed_for(sp, len, 0.8);
            if v0 > sp.ball_speed_max {
                continue;
            }
            let Some(ball_cycles) = crate::world::motion::ball_cycles_to_travel(sp, v0, len) else {
                continue;
            };
            let receiver_cycles = (dist(tp, target) / 1.0).ceil() as u32 + 1;
            if receiver_cycles > ball_cycles + 2 {
                continue;
            }
            let arrive = ball_cycles.max(receiver_cycles);
            let contested = opponents.iter().any(|(o, _)| {
                ((dist(*o, target) - 1.0).max(0.0) / 1.0).ceil() as u32 <= arrive + 2
            });
            if contested {
                continue;
            }
            // Nothing cuts the path on the way.
            if path_margin(sp, me, (target - me) / len, v0, len, opponents).0 <= 0.0 {
                continue;
            }
            let score = -dist(target, goal);
            if best.as_ref().is_none_or(|b| score > b.0) {
                best = Some((score, unum, target));
            }
        }
    }
    best.map(|(_, u, p)| (u, p))
}

fn goalie_play_on(w: &WorldState, st: &InternalState, d: &mut Decision) {
    let Some(ball) = w.ball() else {
        set(d, GoaliePosition::new().execute(w), "goalie-position");
        return;
    };
    if w.me().catchable && w.in_our_penalty_area(ball.pos.value) {
        let o = Catch::new().execute(w);
        if set(d, o, "catch") {
            return;
        }
    }
    if w.me().kickable {
        let o = Clear::new().execute(w);
        set(d, o, "goalie-clear");
        return;
    }
    // A shot on its way in: meet it (sideways dashes, no turn first), before the
    // interception, which would turn to chase a point behind the goal line.
    let o = SaveShot::new().execute(w);
    if o.is_act() || o == Outcome::Done {
        d.chasing = true;
        if o == Outcome::Done {
            d.label = "goalie-save";
            return;
        }
        if set(d, o, "goalie-save") {
            return;
        }
    }
    let table = w.interceptions();
    let danger = w.in_our_penalty_area(ball.pos.value)
        && table
            .self_cycles
            .is_some_and(|c| c <= table.fastest_opponent.map(|x| x.1).unwrap_or(u32::MAX) + 1);
    if danger
        || (should_chase(w, st)
            && w.in_our_penalty_area(table.self_point.unwrap_or(ball.pos.value)))
    {
        d.chasing = true;
        let o = Intercept::new().catchable().execute(w);
        if set(d, o, "goalie-intercept") {
            return;
        }
    }
    set(d, GoaliePosition::new().execute(w), "goalie-position");
}
