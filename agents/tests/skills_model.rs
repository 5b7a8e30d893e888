//! Skills fed hand-made world states: the command each one gives, checked against
//! rcssserver's geometry and the skill's job.

use agents::skills::ball::{Clear, Dribble, HoldBall, KickOff};
use agents::skills::body::{GoTo, StaminaPolicy, TurnTo, dash_power_for_stamina, paced_power};
use agents::skills::goalie::{GoalieMoveWithBall, GoaliePosition, guard_point};
use agents::skills::kick::{KickSpeed, KickTo};
use agents::skills::neck::{NeckControl, ScanField, SearchBall};
use agents::skills::pass::{Pass, lead_point};
use agents::skills::shoot::{Shoot, best_target};
use agents::skills::tackle::{Block, Tackle, opponent_controls};
use agents::skills::{Intention, Outcome, Stepped, Unable};
use agents::world::geom::{Vec2, angle_diff, dir_deg, dist_to_segment, polar, v2};
use agents::world::motion::{ball_step, kick_accel};
use agents::world::{BallState, BodyCommand, Commands, PlayerState, Team, WorldState};
use bridge::server_msg::Heard;
use bridge::types::{PlayMode, RefereeMsg, Side, ViewWidth};

mod common;
use common::world;

// L2's learned pass evaluation, in this binary to keep CI's link count.
#[path = "skills/pass_eval.rs"]
mod pass_eval;

fn with_ball(mut w: WorldState, pos: Vec2, vel: Vec2) -> WorldState {
    w.set_ball(Some(BallState::new(pos, vel)));
    w.update_before_decision();
    w
}

/// The ball velocity a kick command gives (rcssserver's kick model, no noise).
fn kicked(w: &WorldState, cmd: BodyCommand) -> Vec2 {
    let BodyCommand::Kick { power, dir } = cmd else {
        panic!("not a kick: {cmd:?}")
    };
    let b = w.ball().expect("ball");
    let me = w.me();
    let a = kick_accel(
        &w.params().server,
        &me.ptype,
        b.pos.value - me.pos,
        me.body,
        power,
        dir,
    );
    b.vel_or_zero() + a
}

// ----------------------------------------------------------------------- goalie

#[test]
fn guard_point_is_on_the_ball_goal_segment_inside_the_area() {
    for side in [Side::Left, Side::Right] {
        let s = side.sign();
        for (bx, by) in [
            (-45.0, 3.0),
            (-40.0, -8.0),
            (-30.0, 10.0),
            (-15.0, -5.0),
            (10.0, 20.0),
        ] {
            let ball = v2(bx * s, by * s);
            let w = with_ball(
                world(side, true, v2(-50.0 * s, 0.0), 0.0),
                ball,
                Vec2::zeros(),
            );
            let goal = w.our_goal();
            assert_eq!(goal, v2(-52.5 * s, 0.0));
            let g = guard_point(&w);
            assert!(w.in_our_penalty_area(g), "{side:?} ball {ball:?}: {g:?}");
            let on_line = dist_to_segment(g, goal, ball);
            assert!(
                on_line < 1e-9,
                "{side:?} ball {ball:?}: {g:?} is {on_line} off the line"
            );
        }
        // Depth grows with the ball's distance.
        let near = guard_point(&with_ball(
            world(side, true, v2(-50.0 * s, 0.0), 0.0),
            v2(-44.0 * s, 0.0),
            Vec2::zeros(),
        ));
        let far = guard_point(&with_ball(
            world(side, true, v2(-50.0 * s, 0.0), 0.0),
            v2(0.0, 0.0),
            Vec2::zeros(),
        ));
        assert!((far - v2(-52.5 * s, 0.0)).norm() > (near - v2(-52.5 * s, 0.0)).norm() + 1.0);
    }
}

#[test]
fn goalie_goes_to_the_guard_point_then_faces_the_ball() {
    let w = with_ball(
        world(Side::Left, true, v2(-51.0, 5.0), 0.0),
        v2(-20.0, 0.0),
        Vec2::zeros(),
    );
    let g = guard_point(&w);
    match GoaliePosition::new().execute(&w) {
        Outcome::Act {
            body: BodyCommand::Turn { .. } | BodyCommand::Dash { .. },
            ..
        } => {}
        o => panic!("{o:?}"),
    }
    // Standing on the point, facing away from the ball: turns to it.
    let w = with_ball(
        world(Side::Left, true, g, 180.0),
        v2(-20.0, 0.0),
        Vec2::zeros(),
    );
    match GoaliePosition::new().execute(&w) {
        Outcome::Act {
            body: BodyCommand::Turn { moment },
            ..
        } => assert!(moment.abs() > 90.0),
        o => panic!("{o:?}"),
    }
    let w = with_ball(
        world(Side::Left, true, g, dir_deg(v2(-20.0, 0.0) - g)),
        v2(-20.0, 0.0),
        Vec2::zeros(),
    );
    assert_eq!(GoaliePosition::new().execute(&w), Outcome::Done);
    let w = with_ball(
        world(Side::Left, false, g, 0.0),
        v2(-20.0, 0.0),
        Vec2::zeros(),
    );
    assert_eq!(
        GoaliePosition::new().execute(&w),
        Outcome::Unable(Unable::NotGoalie)
    );
}

#[test]
fn goalie_moves_with_the_ball_only_after_a_catch_and_within_the_limit() {
    let mut w = with_ball(
        world(Side::Right, true, v2(48.0, 2.0), 180.0),
        v2(47.6, 2.0),
        Vec2::zeros(),
    );
    let target = v2(40.0, -10.0);
    assert_eq!(
        GoalieMoveWithBall::new(target).execute(&w),
        Outcome::Unable(Unable::NoMovesLeft)
    );
    w.handle_hear(
        10,
        &Heard::Referee(RefereeMsg::GoalieCatchBall(Side::Right)),
    );
    w.handle_hear(
        10,
        &Heard::Referee(RefereeMsg::PlayMode(PlayMode::FreeKickR)),
    );
    match GoalieMoveWithBall::new(target).execute(&w) {
        // The right team's moves are mirrored on the wire.
        Outcome::Act {
            body: BodyCommand::Move { x, y },
            last: true,
        } => {
            assert!(
                (x - -40.0).abs() < 1e-9 && (y - 10.0).abs() < 1e-9,
                "({x}, {y})"
            );
        }
        o => panic!("{o:?}"),
    }
    // Outside the penalty area: kept 1 m inside.
    let o = GoalieMoveWithBall::new(v2(20.0, 30.0)).execute(&w);
    let Some(BodyCommand::Move { x, y }) = o.body() else {
        panic!("{o:?}")
    };
    assert!(w.in_our_penalty_area(w.from_ours(v2(x, y))));
    w.me_mut().goalie_moves = 2;
    assert_eq!(
        GoalieMoveWithBall::new(target).execute(&w),
        Outcome::Unable(Unable::NoMovesLeft)
    );
}

// ------------------------------------------------------------------------- neck

#[test]
fn neck_follows_the_ball_and_view_narrows_when_close() {
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        polar(10.0, 60.0),
        Vec2::zeros(),
    );
    let nv = NeckControl::new().decide(&w, &Commands::new());
    let m = nv.turn_neck.expect("neck");
    assert!((m - 60.0).abs() < 2.0, "{m}");
    assert_eq!(nv.view, Some(ViewWidth::Narrow));
    // With a body turn of +40 this cycle, the neck turns 40 less.
    let mut c = Commands::new();
    c.set_body(BodyCommand::Turn { moment: 40.0 }).unwrap();
    let m2 = NeckControl::new().decide(&w, &c).turn_neck.expect("neck");
    assert!((m2 - 20.0).abs() < 2.0, "{m2}");
    // Behind: the neck stops at its limit (90).
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        polar(30.0, 150.0),
        Vec2::zeros(),
    );
    let nv = NeckControl::new().decide(&w, &Commands::new());
    assert_eq!(nv.turn_neck, Some(90.0));
    assert_eq!(nv.view, None);
    // Lost: wide, scanning.
    let mut w = world(Side::Left, false, v2(0.0, 0.0), 0.0);
    w.update_before_decision();
    let nv = NeckControl::new().decide(&w, &Commands::new());
    assert_eq!(nv.view, Some(ViewWidth::Wide));
    assert_eq!(nv, ScanField::new().decide(&w, &Commands::new()));
    let mut cmds = Commands::new();
    nv.apply(&mut cmds).unwrap();
    assert_eq!(cmds.view(), Some(ViewWidth::Wide));
}

#[test]
fn search_ball_turns_until_the_ball_is_known() {
    let mut w = world(Side::Left, false, v2(0.0, 0.0), 0.0);
    w.update_before_decision();
    match SearchBall::new().execute(&w) {
        Outcome::Act {
            body: BodyCommand::Turn { moment },
            ..
        } => assert!(moment.abs() > 60.0),
        o => panic!("{o:?}"),
    }
    let w = with_ball(w, v2(5.0, 0.0), Vec2::zeros());
    assert_eq!(SearchBall::new().execute(&w), Outcome::Done);
}

// ---------------------------------------------------------------- with the ball

#[test]
fn shoot_aims_away_from_the_goalie() {
    for side in [Side::Left, Side::Right] {
        let s = side.sign();
        let me = v2(38.0 * s, 2.0 * s);
        // Facing their goal.
        let mut w = world(side, false, me, if s > 0.0 { 0.0 } else { 180.0 });
        // Their goalie a little towards +y (ours frame) of the centre.
        w.players_mut()
            .push(PlayerState::new(Some(Team::Theirs), Some(1), v2(51.0 * s, 2.0 * s)).as_goalie());
        let w = with_ball(w, me + v2(0.5 * s, 0.0), Vec2::zeros());
        let t = best_target(&w).expect("target");
        let ours = w.to_ours(t.point);
        assert!((ours.x - 52.5).abs() < 1e-9);
        assert!(ours.y < -5.0, "{side:?}: aims at {ours:?}");
        // One touch: straight at the target.
        let o = Shoot::new().max_kicks(1).execute(&w);
        let Some(cmd) = o.body() else { panic!("{o:?}") };
        let v = kicked(&w, cmd);
        assert!(angle_diff(dir_deg(v), dir_deg(t.point - w.ball().unwrap().pos.value)) < 0.5);
        assert!(v.norm() > 2.5, "{}", v.norm());
        // With time for a positioning kick the final kick is faster still.
        let p = KickTo::new(t.point, KickSpeed::Max)
            .max_kicks(2)
            .plan(&w)
            .expect("plan");
        assert!(p.final_vel.norm() >= v.norm() - 1e-9, "{p:?}");
        assert!(matches!(Shoot::new().execute(&w), Outcome::Act { .. }));
    }
}

#[test]
fn pass_leads_a_running_receiver() {
    let me = v2(0.0, 0.0);
    let mut w = world(Side::Left, false, me, 0.0);
    w.players_mut().push(
        PlayerState::new(Some(Team::Ours), Some(9), v2(15.0, 0.0)).moving(v2(0.0, 0.4), 90.0),
    );
    let w = with_ball(w, v2(0.5, 0.0), Vec2::zeros());
    let lp = lead_point(&w, 9, 1.2).expect("lead");
    assert!(lp.y > 3.0, "{lp:?}");
    let o = Pass::to_player(9).execute(&w);
    let Some(cmd) = o.body() else { panic!("{o:?}") };
    let v = kicked(&w, cmd);
    assert!(angle_diff(dir_deg(v), dir_deg(lp - v2(0.5, 0.0))) < 0.5);
    // Arrival speed 1.2 m/cycle: roll it and check near the point.
    let sp = &w.params().server;
    let (mut p, mut vv) = (v2(0.5, 0.0), v);
    let mut at = None;
    for _ in 0..60 {
        if (p - lp).norm() < vv.norm() {
            at = Some(vv.norm());
            break;
        }
        let n = ball_step(
            sp,
            p,
            vv * (1.0 / sp.ball_decay) * sp.ball_decay,
            Vec2::zeros(),
        );
        p = n.0;
        vv = n.1;
    }
    let at = at.expect("reaches the point");
    assert!((at - 1.2).abs() < 0.15, "arrives at {at}");
    assert_eq!(
        Pass::to_player(4).execute(&w),
        Outcome::Unable(Unable::NoTarget)
    );
}

#[test]
fn clear_goes_up_field_away_from_opponents() {
    for side in [Side::Left, Side::Right] {
        let s = side.sign();
        let me = v2(-40.0 * s, 10.0 * s);
        let mut w = world(side, false, me, 0.0);
        // An opponent straight up-field.
        w.players_mut().push(PlayerState::new(
            Some(Team::Theirs),
            Some(9),
            me + v2(8.0 * s, 0.0),
        ));
        let w = with_ball(w, me + v2(0.5 * s, 0.0), Vec2::zeros());
        let a = Clear::direction(&w).expect("dir");
        let a_ours = w.to_ours_angle(a);
        assert!(a_ours.abs() <= 60.0 + 1e-9, "{side:?}: {a_ours}");
        // Bent towards the nearer touch line (+y in the ours frame here), around the opponent.
        assert!(a_ours > 10.0, "{side:?}: {a_ours}");
        let o = Clear::new().execute(&w);
        assert!(
            matches!(
                o,
                Outcome::Act {
                    body: BodyCommand::Kick { .. },
                    last: true
                }
            ),
            "{o:?}"
        );
    }
}

#[test]
fn hold_keeps_the_ball_away_from_the_opponent() {
    let me = v2(0.0, 0.0);
    let mut w = world(Side::Left, false, me, 0.0);
    w.players_mut()
        .push(PlayerState::new(Some(Team::Theirs), Some(5), v2(2.0, 0.5)));
    let w = with_ball(w, v2(0.6, 0.0), Vec2::zeros());
    let o = HoldBall::new().execute(&w);
    let Some(cmd) = o.body() else { panic!("{o:?}") };
    let v = kicked(&w, cmd);
    let next = v2(0.6, 0.0) + v;
    let opp = v2(2.0, 0.5);
    assert!(
        (next - opp).norm() > (v2(0.6, 0.0) - opp).norm() + 0.5,
        "{next:?}"
    );
    assert!(
        next.norm() < w.params().kickable_area(&w.me().ptype),
        "still kickable: {next:?}"
    );
}

#[test]
fn dribble_kicks_ahead_or_follows() {
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        v2(0.5, 0.1),
        Vec2::zeros(),
    );
    let o = Dribble::new(10.0).execute(&w);
    let Some(cmd) = o.body() else { panic!("{o:?}") };
    let v = kicked(&w, cmd);
    assert!(angle_diff(dir_deg(v), 10.0) < 5.0, "{}", dir_deg(v));
    assert!((0.3..1.5).contains(&v.norm()), "{}", v.norm());
    // Not kickable: it goes for the ball.
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        v2(4.0, 0.0),
        v2(0.5, 0.0),
    );
    assert!(matches!(
        Dribble::new(0.0).execute(&w),
        Outcome::Act {
            body: BodyCommand::Dash { .. },
            ..
        }
    ));
}

/// A dribble never spends cycles kicking a ball it need not kick: one already rolling
/// its way is run after, and facing away from the lane with a still ball it turns
/// first (rcssserver takes one body command a cycle).
#[test]
fn dribble_runs_after_a_rolling_ball_and_turns_before_kicking() {
    // Kicked last cycle: 0.9 m/cycle along the lane, still within reach.
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        v2(0.6, 0.0),
        v2(0.9, 0.0),
    );
    let o = Dribble::new(0.0).kick_distance(4.0).execute(&w);
    assert!(
        matches!(o.body(), Some(BodyCommand::Dash { .. })),
        "a rolling ball is followed, not kicked: {o:?}"
    );
    // Facing backwards, the ball still at my feet, nobody near: turn to the lane.
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 170.0),
        v2(0.5, 0.2),
        Vec2::zeros(),
    );
    let o = Dribble::new(0.0).execute(&w);
    assert!(
        matches!(o.body(), Some(BodyCommand::Turn { .. })),
        "facing away, a still ball: turn first: {o:?}"
    );
}

#[test]
fn kick_off_only_on_our_kick_off() {
    let mut w = with_ball(
        world(Side::Right, false, v2(0.3, 0.0), 180.0),
        v2(0.0, 0.0),
        Vec2::zeros(),
    );
    assert_eq!(
        KickOff::new(v2(8.0, 0.0)).execute(&w),
        Outcome::Unable(Unable::NotOurKickOff)
    );
    w.game_mut().set_play_mode(PlayMode::KickOffR, 1);
    let o = KickOff::new(v2(8.0, 0.0)).execute(&w);
    assert!(matches!(o.body(), Some(BodyCommand::Kick { .. })), "{o:?}");
}

// ---------------------------------------------------------------- moving, intention

#[test]
fn go_to_turns_first_when_far_off_then_dashes_without_overshooting() {
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 90.0),
        v2(30.0, 30.0),
        Vec2::zeros(),
    );
    assert!(matches!(
        GoTo::new(v2(10.0, 0.0)).execute(&w).body(),
        Some(BodyCommand::Turn { .. })
    ));
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        v2(30.0, 30.0),
        Vec2::zeros(),
    );
    match GoTo::new(v2(0.8, 0.0)).tolerance(0.1).execute(&w) {
        // 0.8 m needs 0.8 / 0.006 = 133 power: capped at 100; 0.4 m needs 66.7.
        Outcome::Act {
            body: BodyCommand::Dash { power, dir },
            last: false,
        } => {
            assert_eq!(power, 100.0);
            assert!(dir.abs() < 1e-9);
        }
        o => panic!("{o:?}"),
    }
    match GoTo::new(v2(0.4, 0.0)).tolerance(0.1).execute(&w) {
        Outcome::Act {
            body: BodyCommand::Dash { power, .. },
            last: true,
        } => {
            assert!((power - 0.4 / 0.006).abs() < 1e-6, "{power}");
        }
        o => panic!("{o:?}"),
    }
    assert_eq!(GoTo::new(v2(0.2, 0.0)).execute(&w), Outcome::Done);
    assert_eq!(TurnTo::angle(0.5).execute(&w), Outcome::Done);
}

#[test]
fn intentions_finish_on_their_last_step() {
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        v2(0.5, 0.0),
        Vec2::zeros(),
    );
    let mut k = Stepped::new(KickTo::new(v2(20.0, 0.0), KickSpeed::Initial(1.5)));
    assert!(!k.finished());
    assert!(matches!(k.step(&w), Outcome::Act { last: true, .. }));
    assert!(k.finished());
    assert_eq!(k.step(&w), Outcome::Done);
    let mut t = Stepped::new(TurnTo::angle(170.0));
    let _ = t.step(&w);
    assert!(t.finished(), "one turn covers 170 degrees at rest");
}

// ----------------------------------------------------------------------- tackle

/// rcssserver's tackle probability (`Player::tackle`): `1 - ((x/2)^6 + (|y|/1.25)^6)`
/// for the ball at (x, y) in the body frame; nothing behind (`tackle_back_dist` 0).
#[test]
fn tackle_probability_follows_rcssserver_and_needs_an_opponent_on_the_ball() {
    let at = |ball: Vec2, body: f64| {
        with_ball(
            world(Side::Left, false, v2(0.0, 0.0), body),
            ball,
            Vec2::zeros(),
        )
    };
    let p = |w: &WorldState| Tackle::probability(w).expect("ball known");
    assert!((p(&at(v2(1.5, 0.0), 0.0)) - (1.0 - 0.75f64.powi(6))).abs() < 1e-9);
    let q = p(&at(v2(1.0, 0.8), 0.0));
    assert!(
        (q - (1.0 - 0.5f64.powi(6) - 0.64f64.powi(6))).abs() < 1e-9,
        "{q}"
    );
    // The same ball, the body turned away: behind me, no chance.
    assert_eq!(p(&at(v2(1.0, 0.0), 180.0)), 0.0);
    assert_eq!(p(&at(v2(2.1, 0.0), 0.0)), 0.0);
    // A likely tackle is a tackle command, with the direction relative to the body.
    let w = at(v2(1.3, 0.0), 90.0);
    assert_eq!(p(&w), 0.0, "the ball is beside me, outside the width");
    let w = at(v2(0.0, 1.2), 90.0);
    let o = Tackle::new(0.0).execute(&w);
    let Some(BodyCommand::Tackle { power_or_dir, foul }) = o.body() else {
        panic!("{o:?}")
    };
    assert!(
        (power_or_dir + 90.0).abs() < 1e-9 && !foul,
        "{power_or_dir}"
    );
    // Unlikely: not tried.
    let w = at(v2(1.9, 0.0), 0.0);
    assert_eq!(
        Tackle::new(0.0).min_probability(0.8).execute(&w),
        Outcome::Unable(Unable::Unreachable)
    );
    // Whether an opponent is on the ball.
    let mut w = world(Side::Left, false, v2(0.0, 0.0), 0.0);
    w.players_mut()
        .push(PlayerState::new(Some(Team::Theirs), Some(9), v2(2.0, 0.0)));
    let w = with_ball(w, v2(1.3, 0.0), Vec2::zeros());
    assert!(opponent_controls(&w, 0.2));
    let mut far = world(Side::Left, false, v2(0.0, 0.0), 0.0);
    far.players_mut()
        .push(PlayerState::new(Some(Team::Theirs), Some(9), v2(5.0, 0.0)));
    assert!(!opponent_controls(
        &with_ball(far, v2(1.3, 0.0), Vec2::zeros()),
        0.2
    ));
}

/// A tackle loses power away from the body's direction, so toward their goal behind
/// my back it picks a direction within 90 degrees that still gains ground.
#[test]
fn tackle_toward_goal_keeps_the_power() {
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 0.0),
        v2(1.0, 0.0),
        Vec2::zeros(),
    );
    let t = Tackle::toward(&w, v2(52.5, 0.0));
    assert!(t.dir.abs() < 1e-9, "straight ahead: {}", t.dir);
    let w = with_ball(
        world(Side::Left, false, v2(0.0, 0.0), 120.0),
        v2(-0.5, 0.87),
        Vec2::zeros(),
    );
    let t = Tackle::toward(&w, v2(52.5, 0.0));
    let rel = agents::world::geom::norm_deg(t.dir - 120.0).abs();
    assert!(rel <= 90.0 + 1e-9, "within reach of the power: {}", t.dir);
    assert!(t.dir.to_radians().cos() > 0.0, "still forward: {}", t.dir);
}

/// A tackle goes to whoever of us the ball reaches first: with their player straight
/// ahead on the way to their goal and a teammate off to the left, the ball goes left;
/// with no teammate known it goes toward their goal as before.
#[test]
fn tackle_to_teammate_avoids_giving_it_back() {
    let setup = |mates: &[(f64, f64)]| {
        let mut w = world(Side::Left, false, v2(-10.0, 0.0), 0.0);
        w.players_mut()
            .push(PlayerState::new(Some(Team::Theirs), Some(9), v2(5.0, 0.0)));
        w.players_mut().push(PlayerState::new(
            Some(Team::Theirs),
            Some(8),
            v2(-8.0, -1.5),
        ));
        for (k, &(x, y)) in mates.iter().enumerate() {
            w.players_mut().push(PlayerState::new(
                Some(Team::Ours),
                Some(u8::try_from(k + 2).unwrap()),
                v2(x, y),
            ));
        }
        with_ball(w, v2(-9.0, 0.0), Vec2::zeros())
    };
    let goal = v2(52.5, 0.0);
    let w = setup(&[(-2.0, 12.0)]);
    let t = Tackle::to_teammate(&w, goal);
    assert!(
        t.dir > 20.0 && t.dir <= 90.0,
        "toward the teammate on the left: {}",
        t.dir
    );
    let straight = Tackle::toward(&w, goal);
    assert!(straight.dir.abs() < 1e-9, "{}", straight.dir);
    let alone = setup(&[]);
    assert!(Tackle::to_teammate(&alone, goal).dir.abs() < 1e-9);
}

/// Blocking a dribbler: from beside the ball I run to a point on its way to our goal;
/// already in its way, I come straight at the ball.
#[test]
fn block_gets_goal_side_of_the_ball() {
    let goal = v2(-52.5, 0.0);
    let w = with_ball(
        world(Side::Left, false, v2(-10.0, 6.0), 180.0),
        v2(-10.0, 0.0),
        v2(-0.6, 0.0),
    );
    let b = Block::new(goal);
    let p = b.point(&w).expect("reachable");
    assert!(
        p.x < -10.0 && p.y.abs() < 1e-6,
        "on the ball's way to goal: {p:?}"
    );
    let w = with_ball(
        world(Side::Left, false, v2(-13.0, 0.0), 0.0),
        v2(-10.0, 0.0),
        v2(-0.6, 0.0),
    );
    let o = Block::new(goal).execute(&w);
    assert!(
        matches!(o.body(), Some(BodyCommand::Dash { power, .. }) if power > 0.0),
        "facing the ball in its way: dash at it: {o:?}"
    );
}

// ---------------------------------------------------------------------- stamina

/// Positioning paces itself to the half's stamina capacity: about 45 a cycle can be
/// refilled over a half with rcssserver 19's defaults, so a fresh player jogs at half
/// again that, and one whose capacity is gone late in the half barely moves; the urgent
/// policy keeps stamina above the effort threshold.
#[test]
fn positioning_paces_to_the_stamina_capacity_left() {
    let mut w = world(Side::Left, false, v2(0.0, 0.0), 0.0);
    let fresh = paced_power(&w);
    let expected = (130600.0 + 8000.0 - 0.3 * 8000.0) / 3000.0 * 1.5;
    assert!((fresh - expected).abs() < 1e-6, "{fresh} vs {expected}");
    w.game_mut().time = 2900;
    w.me_mut().capacity = 0.0;
    w.me_mut().stamina = 3000.0;
    assert_eq!(paced_power(&w), 20.0, "spent: the floor");
    // Early in the second half the capacity is back (the server refills it).
    w.game_mut().time = 3000;
    w.me_mut().capacity = 130600.0;
    w.me_mut().stamina = 8000.0;
    assert!((paced_power(&w) - expected).abs() < 1e-6);
    // Urgent dashes stop short of the effort threshold.
    w.me_mut().stamina = 2600.0;
    let p = dash_power_for_stamina(w.me(), w.params(), 100.0, StaminaPolicy::urgent(w.params()));
    assert!(2600.0 + 45.0 - p >= 0.3 * 8000.0, "{p}");
}
