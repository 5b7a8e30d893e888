//! The learned pass evaluation (L2's h2) fed hand-made world states: F2 comes from the
//! passer's own view in our team's frame, and the shipped tree prefers an open receiver
//! to one whose lane an opponent stands in, on either side of the field.

use agents::skills::pass_eval::{analytic_choice, candidates, learned_choice, pass_view};
use agents::world::geom::{Vec2, v2};
use agents::world::{BallState, PlayerState, Team, WorldState};
use bridge::types::Side;
use learn::l2::H2;

use crate::common::world;

/// Me with the ball at `me` (our frame), two teammates 12 m ahead, one at +y and one at
/// -y, and an opponent in the lane to the one at `blocked_y`.
fn field(side: Side, blocked_y: f64) -> WorldState {
    let s = side.sign();
    let p = |x: f64, y: f64| v2(x * s, y * s);
    let me = v2(-15.0, 0.0);
    let mut w = world(
        side,
        false,
        p(me.x, me.y),
        if s > 0.0 { 0.0 } else { 180.0 },
    );
    w.players_mut()
        .push(PlayerState::new(Some(Team::Ours), Some(9), p(-4.0, 5.0)));
    w.players_mut()
        .push(PlayerState::new(Some(Team::Ours), Some(10), p(-4.0, -5.0)));
    // In the middle of the blocked pass's lane, and one far away.
    w.players_mut().push(PlayerState::new(
        Some(Team::Theirs),
        Some(4),
        p(-9.5, blocked_y * 0.5),
    ));
    w.players_mut().push(PlayerState::new(
        Some(Team::Theirs),
        Some(5),
        p(10.0, 20.0 * blocked_y.signum()),
    ));
    w.set_ball(Some(BallState::new(p(me.x + 0.5, me.y), Vec2::zeros())));
    w.update_before_decision();
    w
}

#[test]
fn the_view_is_in_our_frame_on_both_sides() {
    for side in [Side::Left, Side::Right] {
        let w = field(side, 5.0);
        let (view, unums) = pass_view(&w);
        assert!(
            (view.passer.0 + 15.0).abs() < 1e-9,
            "{side:?}: {:?}",
            view.passer
        );
        assert!(view.body.abs() < 1e-9, "facing their goal: {}", view.body);
        assert_eq!(unums.len(), 2);
        assert_eq!(view.opponents.len(), 2);
        let nine = unums.iter().position(|u| *u == Some(9)).unwrap();
        assert!(
            (view.teammates[nine].pos.1 - 5.0).abs() < 1e-9,
            "{:?}",
            view.teammates[nine]
        );
        assert_eq!(candidates(&w, &view, &unums).len(), 2);
    }
}

#[test]
fn h2_passes_to_the_open_receiver() {
    let h2 = H2::shipped().unwrap_or_else(|e| panic!("{e}"));
    for side in [Side::Left, Side::Right] {
        for (blocked_y, open) in [(5.0, 10u8), (-5.0, 9u8)] {
            let w = field(side, blocked_y);
            let (unum, o2) = learned_choice(&w, &h2, None).expect("a choice");
            assert_eq!(unum, open, "{side:?}, blocked at y {blocked_y}: O2 {o2}");
            assert!((-1.0..=1.0).contains(&o2));
            // Restricted to the blocked one, it must still pass there.
            let blocked = if open == 9 { 10 } else { 9 };
            let (u, o2b) = learned_choice(&w, &h2, Some(&[blocked])).expect("a choice");
            assert_eq!(u, blocked);
            assert!(
                o2b <= o2,
                "the blocked pass is rated no better: {o2b} > {o2}"
            );
            assert_eq!(analytic_choice(&w, None), Some(open), "{side:?}");
        }
    }
}
