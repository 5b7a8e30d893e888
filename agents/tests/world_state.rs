//! The world state's bookkeeping: other players against the truth of a recorded run,
//! game state from the referee, teammates' messages, the effector's predicted kick, and
//! no panic on any percept.

use std::collections::HashMap;

use agents::world::geom::{Vec2, polar, v2};
use agents::world::{
    BallSource, BallState, BodyCommand, Commands, ModeKind, Team, Who, WorldConfig, WorldState,
};
use bridge::ServerMessage;
use bridge::body::SenseBody;
use bridge::field::Landmark;
use bridge::see::{ActionFlags, GlobalObject, ObjectName, See, SeenObject};
use bridge::server_msg::Heard;
use bridge::types::{PlayMode, RefereeMsg, Side};
use proptest::prelude::*;

mod common;
use common::server_messages;

/// (team, unum) -> position.
type Positions = HashMap<(String, u8), Vec2>;

/// The players' positions per time, when every see_global of that time agrees.
fn players_truth(file: &str) -> HashMap<u32, Positions> {
    let mut all: HashMap<u32, Vec<Positions>> = HashMap::new();
    for m in server_messages(file, 6001) {
        if let ServerMessage::SeeGlobal(g) = m {
            let mut h = HashMap::new();
            for o in &g.objects {
                if let GlobalObject::Player(p) = o {
                    h.insert((p.team.to_string(), p.unum), v2(p.pos.0, p.pos.1));
                }
            }
            all.entry(g.time).or_default().push(h);
        }
    }
    all.into_iter()
        .filter(|(_, v)| v.iter().all(|h| *h == v[0]))
        .map(|(k, mut v)| (k, v.swap_remove(0)))
        .collect()
}

#[test]
fn other_players_are_tracked_with_team_and_number() {
    for (file, team, other) in [
        ("teams.alpha2.txt", "Alpha", "Beta"),
        ("teams.beta2.txt", "Beta", "Alpha"),
    ] {
        let truth = players_truth("teams.trainer.txt");
        let mut w = WorldState::new(WorldConfig {
            team_name: team.into(),
            goalie: false,
        });
        let (mut checked, mut worst_rel) = (0, 0.0f64);
        let mut saw_both = false;
        for m in server_messages(file, 6000) {
            w.handle_message(&m);
            let ServerMessage::See(see) = &m else {
                continue;
            };
            let Some(t) = truth.get(&see.time) else {
                continue;
            };
            w.update_before_decision();
            // No more tracks than players on the field besides me, plus a couple of
            // unresolved far ones.
            assert!(
                w.players().count() <= 5 + 2,
                "{} tracks",
                w.players().count()
            );
            for p in w.players().filter(|p| p.pos.age == 0) {
                let (Some(tm), Some(u)) = (p.team, p.unum) else {
                    continue;
                };
                let name = if tm == Team::Ours { team } else { other };
                let truth_pos = t
                    .get(&(name.to_string(), u))
                    .copied()
                    .expect("a real player");
                let d = (truth_pos - w.me().pos).norm();
                let err = (p.pos.value - truth_pos).norm();
                worst_rel = worst_rel.max(err / d.max(1.0));
                checked += 1;
            }
            saw_both |=
                w.teammates().any(|p| p.unum.is_some()) && w.opponents().any(|p| p.unum.is_some());
        }
        println!(
            "{file}: {checked} named player observations, worst error / distance {worst_rel:.3}"
        );
        assert!(checked >= 50, "{file}: {checked}");
        assert!(saw_both);
        // Quantization of a player's distance: 0.1 in log space (+-5 %), plus direction.
        assert!(worst_rel < 0.08, "{file}: {worst_rel}");
        assert_eq!(w.game().their_team_name.as_deref(), Some(other));
    }
}

#[test]
fn game_state_follows_the_referee() {
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie: false,
    });
    let mut modes = Vec::new();
    for m in server_messages("p19_single.player.txt", 6000) {
        w.handle_message(&m);
        if let ServerMessage::Hear {
            heard: Heard::Referee(RefereeMsg::Goal { .. }),
            ..
        } = m
        {
            assert_eq!(w.game().our_score, 1);
            assert_eq!(w.game().mode().kind, ModeKind::AfterGoal);
            assert_eq!(w.game().mode().who, Some(Who::Us));
        }
        if modes.last() != Some(&w.game().play_mode) {
            modes.push(w.game().play_mode);
        }
    }
    assert_eq!(w.me().side, Some(Side::Left));
    assert_eq!(w.me().unum, Some(1));
    assert!(modes.contains(&PlayMode::KickOffL) && modes.contains(&PlayMode::PlayOn));
    assert!(modes.contains(&PlayMode::KickOffR), "{modes:?}");
    assert_eq!(w.game().our_score, 1);
    assert_eq!(w.game().their_score, 0);
    // The trainer's change_player_type reached the world.
    assert!(w.tick() > 100);
}

fn sense_body(time: u32, kick: u32, speed: (f64, f64)) -> SenseBody {
    SenseBody {
        time,
        kick,
        speed,
        ..SenseBody::default()
    }
}

#[test]
fn the_effector_predicts_my_kick() {
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie: false,
    });
    w.handle_init(Side::Left, 5, PlayMode::PlayOn);
    w.handle_sense_body(&sense_body(1, 0, (0.0, 0.0)));
    w.handle_think();
    {
        let me = w.me_mut();
        me.pos = v2(0.0, 0.0);
        me.body = 0.0;
        me.pos_age = Some(0);
    }
    w.set_ball(Some(BallState::new(v2(0.5, 0.0), Vec2::zeros())));
    w.update_before_decision();
    let mut c = Commands::new();
    c.set_body(BodyCommand::Kick {
        power: 100.0,
        dir: 0.0,
    })
    .unwrap();
    w.commands_sent(&c);
    // Counted by the server: the ball moved by the kick's acceleration.
    w.handle_sense_body(&sense_body(2, 1, (0.0, 0.0)));
    let b = w.ball().expect("ball");
    let rate = 0.027 * (1.0 - 0.25 * (0.5 - 0.385) / 0.7);
    assert!(
        (b.pos.value - v2(0.5 + 100.0 * rate, 0.0)).norm() < 1e-9,
        "{:?}",
        b.pos.value
    );
    assert!((b.vel_or_zero() - v2(100.0 * rate * 0.94, 0.0)).norm() < 1e-9);
    assert_eq!(b.source, BallSource::Predicted);
    assert_eq!(b.last_touch, Some(Team::Ours));
    // A kick the server did not count has no effect.
    w.handle_think();
    w.update_before_decision();
    let before = w.ball().unwrap().pos.value;
    w.commands_sent(&c);
    w.handle_sense_body(&sense_body(3, 1, (0.0, 0.0)));
    let after = w.ball().unwrap();
    assert!((after.pos.value - (before + v2(100.0 * rate * 0.94, 0.0))).norm() < 1e-9);
}

#[test]
fn dead_reckoning_uses_the_turn_the_server_counted() {
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie: false,
    });
    w.handle_init(Side::Right, 2, PlayMode::PlayOn);
    let mut sb = sense_body(1, 0, (0.3, 0.0));
    w.handle_sense_body(&sb);
    w.handle_think();
    w.me_mut().body = 10.0;
    w.update_before_decision();
    let mut c = Commands::new();
    c.set_body(BodyCommand::Turn { moment: 50.0 }).unwrap();
    c.set_turn_neck(-20.0).unwrap();
    w.commands_sent(&c);
    let speed_at_command = w.me().vel.norm();
    sb.time = 2;
    sb.turn = 1;
    sb.turn_neck = 1;
    sb.head_angle = -20.0;
    sb.speed = (0.12, 0.0);
    w.handle_sense_body(&sb);
    let expect = 10.0 + 50.0 / (1.0 + 5.0 * speed_at_command);
    assert!(
        (w.me().body - expect).abs() < 1e-9,
        "{} vs {expect}",
        w.me().body
    );
    assert_eq!(w.me().neck, -20.0);
    // The velocity's direction is relative to the head.
    let head = expect - 20.0;
    assert!((w.me().vel - polar(0.12, head)).norm() < 1e-9);
    // Ours frame: the right team's x and angles are mirrored.
    assert_eq!(w.to_ours(v2(10.0, -3.0)), v2(-10.0, 3.0));
    assert_eq!(w.to_ours_angle(0.0), 180.0);
    assert_eq!(w.our_goal(), v2(52.5, 0.0));
}

#[test]
fn teammates_ball_only_when_fresher() {
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie: false,
    });
    w.handle_init(Side::Left, 5, PlayMode::PlayOn);
    w.handle_sense_body(&sense_body(100, 0, (0.0, 0.0)));
    w.set_ball(Some(BallState::new(v2(1.0, 1.0), Vec2::zeros())));
    // Ours is fresh: a heard estimate of 2 cycles ago is ignored.
    w.hear_teammate_ball(v2(10.0, 0.0), v2(1.0, 0.0), 98, 1.0);
    assert_eq!(w.ball().unwrap().pos.value, v2(1.0, 1.0));
    // Ours gets old.
    for t in 101..=110 {
        w.handle_think();
        w.handle_sense_body(&sense_body(t, 0, (0.0, 0.0)));
    }
    w.hear_teammate_ball(v2(10.0, 0.0), v2(1.0, 0.0), 108, 1.0);
    let b = w.ball().unwrap();
    assert_eq!(b.source, BallSource::Heard);
    // Predicted over the 2 cycles: 10 + 1 + 0.94.
    assert!(
        (b.pos.value - v2(11.94, 0.0)).norm() < 1e-9,
        "{:?}",
        b.pos.value
    );
    assert_eq!(b.pos.age, 2);
    w.hear_teammate_ball(v2(f64::NAN, 0.0), v2(1.0, 0.0), 110, 1.0);
    assert!(w.ball().unwrap().pos.value.x.is_finite());
}

#[test]
fn offside_line_is_the_second_last_opponent() {
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie: false,
    });
    w.handle_init(Side::Right, 9, PlayMode::PlayOn);
    for (u, x) in [(1, -50.0), (2, -30.0), (3, -35.0), (4, -10.0)] {
        w.players_mut().push(agents::world::PlayerState::new(
            Some(Team::Theirs),
            Some(u),
            v2(x, 0.0),
        ));
    }
    w.set_ball(Some(BallState::new(v2(0.0, 0.0), Vec2::zeros())));
    w.update_before_decision();
    // We are the right team: we attack -x; the second-last opponent is at -35.
    assert_eq!(w.offside_line_x(), -35.0);
    w.set_ball(Some(BallState::new(v2(-40.0, 0.0), Vec2::zeros())));
    w.update_before_decision();
    assert_eq!(w.offside_line_x(), -40.0);
}

// ------------------------------------------------------------------ no panic

fn name_strategy() -> impl Strategy<Value = ObjectName> {
    prop_oneof![
        (0usize..55).prop_map(|i| ObjectName::Landmark(Landmark::ALL[i])),
        (0usize..4).prop_map(|i| ObjectName::Line(bridge::field::Line::ALL[i])),
        Just(ObjectName::Ball),
        Just(ObjectName::CloseBall),
        Just(ObjectName::ClosePlayer),
        (any::<bool>(), proptest::option::of(0u8..14), any::<bool>()).prop_map(
            |(ours, unum, goalie)| ObjectName::Player {
                team: Some(if ours { "Alpha".into() } else { "Beta".into() }),
                unum,
                goalie,
            }
        ),
    ]
}

fn weird() -> impl Strategy<Value = f64> {
    prop_oneof![
        -200.0..200.0f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-0.0),
        Just(1e300),
        Just(0.0),
    ]
}

fn object() -> impl Strategy<Value = SeenObject> {
    (
        name_strategy(),
        proptest::option::of(weird()),
        weird(),
        proptest::option::of((weird(), weird())),
        proptest::option::of((weird(), weird())),
    )
        .prop_map(|(name, dist, dir, change, body_head)| SeenObject {
            name,
            dist,
            dir,
            change,
            body_head,
            point_dir: None,
            flags: ActionFlags::default(),
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn no_panic_on_any_percept(objs in proptest::collection::vec(object(), 0..40),
                               speed in (weird(), weird()), head in weird(), stamina in weird(),
                               kick in 0u32..3, turn in 0u32..3) {
        let mut w = WorldState::new(WorldConfig { team_name: "Alpha".into(), goalie: true });
        w.handle_init(Side::Right, 1, PlayMode::PlayOn);
        let sb = SenseBody { time: 5, speed, head_angle: head, stamina, kick, turn, ..SenseBody::default() };
        w.handle_sense_body(&sb);
        w.handle_see(&See { time: 5, objects: objs.clone() });
        w.handle_think();
        w.update_before_decision();
        let mut c = Commands::new();
        let _ = c.set_body(BodyCommand::Kick { power: 100.0, dir: 30.0 });
        w.commands_sent(&c);
        w.handle_sense_body(&SenseBody { time: 6, kick: kick + 1, turn: turn + 1, ..sb.clone() });
        w.handle_see(&See { time: 6, objects: objs });
        w.update_before_decision();
        prop_assert!(w.me().pos.x.is_finite() && w.me().pos.y.is_finite());
        prop_assert!(w.me().body.is_finite());
        if let Some(b) = w.ball() {
            prop_assert!(b.pos.value.x.is_finite());
        }
        for p in w.players() {
            prop_assert!(p.pos.value.x.is_finite() && p.pos.value.y.is_finite());
        }
        let _ = agents::skills::NeckControl::new().decide(&w, &c);
        let _ = agents::skills::Intercept::new().execute(&w);
        let _ = agents::skills::GoaliePosition::new().execute(&w);
        let _ = agents::skills::Catch::new().execute(&w);
        let _ = agents::skills::Shoot::new().execute(&w);
        let _ = agents::skills::Clear::new().execute(&w);
    }
}
