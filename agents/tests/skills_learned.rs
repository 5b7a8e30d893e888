//! The learned interception's run (L1's action once h1 chose TurnAng): turn to the
//! heading, dash along it, end with the dash that meets the ball, stop when kickable.

mod common;

use agents::skills::learned::{RunHeading, f1, heading_for};
use agents::skills::{Outcome, Skill};
use agents::world::geom::Vec2;
use agents::world::{BallState, BodyCommand, WorldState, motion};
use bridge::types::Side;

fn with_ball(me: Vec2, body: f64, ball: Vec2, vel: Vec2) -> WorldState {
    let mut w = common::world(Side::Left, false, me, body);
    w.set_ball(Some(BallState::new(ball, vel)));
    w.update_before_decision();
    w
}

#[test]
fn turns_to_the_heading_then_runs_at_full_power() {
    let w = with_ball(
        Vec2::new(-45.0, 0.0),
        0.0,
        Vec2::new(-30.0, 0.0),
        Vec2::new(-2.0, 0.0),
    );
    match RunHeading::new(40.0).execute(&w) {
        Outcome::Act {
            body: BodyCommand::Turn { moment },
            ..
        } => assert!((moment - 40.0).abs() < 1e-6, "{moment}"),
        o => panic!("expected a turn, got {o:?}"),
    }
    let w = with_ball(
        Vec2::new(-45.0, 0.0),
        38.0,
        Vec2::new(-30.0, 0.0),
        Vec2::new(-2.0, 0.0),
    );
    match RunHeading::new(40.0).execute(&w) {
        Outcome::Act {
            body: BodyCommand::Dash { power, dir },
            ..
        } => assert_eq!((power, dir), (100.0, 0.0)),
        o => panic!("expected a dash, got {o:?}"),
    }
}

#[test]
fn the_final_dash_meets_a_ball_passing_wide_and_a_kickable_ball_ends_the_run() {
    // The ball will pass 1.6 m to my left (y - 1.6), next cycle 1.8 m ahead of me.
    let me = Vec2::new(-45.0, 0.0);
    let w = with_ball(me, 0.0, Vec2::new(-42.2, -1.6), Vec2::new(-1.0, 0.0));
    let (ball_next, _) = w.ball_future(1).unwrap();
    let Outcome::Act {
        body: BodyCommand::Dash { power, dir },
        ..
    } = RunHeading::new(0.0).execute(&w)
    else {
        panic!("expected a dash");
    };
    assert!(dir < 0.0, "towards the ball's side: dir {dir}");
    let sp = &w.params().server;
    let e = motion::dash_effect(
        sp,
        &w.me().ptype,
        w.me().effort,
        w.me().stamina,
        power,
        dir,
        0.0,
    );
    let straight = motion::dash_effect(
        sp,
        &w.me().ptype,
        w.me().effort,
        w.me().stamina,
        100.0,
        0.0,
        0.0,
    );
    let d = (ball_next - (me + e.accel)).norm();
    let d_straight = (ball_next - (me + straight.accel)).norm();
    assert!(d < d_straight, "{d} vs straight {d_straight}");

    let w = with_ball(me, 0.0, Vec2::new(-44.4, 0.3), Vec2::new(-1.0, 0.0));
    assert!(w.me().kickable);
    assert_eq!(RunHeading::new(0.0).execute(&w), Outcome::Done);
}

#[test]
fn the_heading_is_turn_ang_from_the_ball_direction_and_f1_needs_history() {
    // The ball straight up-field (direction 0) of me: TurnAng 30 is heading 30,
    // whatever my body.
    let w = with_ball(
        Vec2::new(-45.0, 0.0),
        -70.0,
        Vec2::new(-30.0, 0.0),
        Vec2::new(-2.0, 0.0),
    );
    assert!((heading_for(&w, 30.0) - 30.0).abs() < 1e-9);
    assert!((heading_for(&w, -170.0) + 170.0).abs() < 1e-9);
    // One decision only: the distance 250 ms back is not known yet.
    assert_eq!(f1(&w), None);
}

/// Where a dash leaves me and my velocity after it (rcssserver's player step).
fn step_after(w: &WorldState, pos: Vec2, vel: Vec2, power: f64, dir: f64) -> (Vec2, Vec2) {
    let me = w.me();
    let sp = &w.params().server;
    let e = motion::dash_effect(sp, &me.ptype, me.effort, me.stamina, power, dir, me.body);
    motion::player_step(sp, &me.ptype, pos, vel, e.accel)
}

/// The nearest some dash (every 15 degrees, four powers, or none) brings me to `ball`
/// a cycle after the state `(pos, vel)`.
fn nearest_next(w: &WorldState, pos: Vec2, vel: Vec2, ball: Vec2) -> f64 {
    let mut best = (ball - step_after(w, pos, vel, 0.0, 0.0).0).norm();
    for k in 0..24 {
        for share in [0.25, 0.5, 0.75, 1.0] {
            let p = step_after(w, pos, vel, 100.0 * share, -180.0 + 15.0 * f64::from(k)).0;
            best = best.min((ball - p).norm());
        }
    }
    best
}

#[test]
fn the_final_dash_does_not_let_a_fast_ball_jump_over_me() {
    // The ball comes straight at me at 2.8 m a cycle and will be 1.9 m ahead next
    // cycle: no dash makes it kickable then, and the dash that brings me nearest to it
    // (forward) would leave me where it jumps over me the cycle after.
    let me = Vec2::new(-45.0, 0.0);
    let w = with_ball(me, 0.0, Vec2::new(-40.3, 0.0), Vec2::new(-2.8, 0.0));
    let reach =
        w.me().ptype.player_size + w.params().server.ball_size + w.me().ptype.kickable_margin;
    let (ball_next, _) = w.ball_future(1).unwrap();
    let (ball_after, _) = w.ball_future(2).unwrap();
    assert!(
        (ball_next - me).norm() > reach + 0.6,
        "not kickable next cycle"
    );
    let (greedy, greedy_vel) = step_after(&w, me, Vec2::zeros(), 100.0, 0.0);
    assert!(
        nearest_next(&w, greedy, greedy_vel, ball_after) > reach,
        "the setting must be one where the greedy dash fails"
    );
    let Outcome::Act {
        body: BodyCommand::Dash { power, dir },
        ..
    } = RunHeading::new(0.0).execute(&w)
    else {
        panic!("expected a dash");
    };
    let (p1, v1) = step_after(&w, me, Vec2::zeros(), power, dir);
    let d2 = nearest_next(&w, p1, v1, ball_after);
    assert!(
        d2 <= reach,
        "after dash {power} at {dir} the ball is {d2} m off the cycle after (reach {reach})"
    );
}
