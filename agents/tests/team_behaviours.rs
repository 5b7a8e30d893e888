//! The internal behaviours, fed hand-made situations.

use agents::team::behaviours::{self, Inbox, Outgoing};
use agents::team::internal::{
    FormationSource, InternalState, LockerRoom, PositionMap, SetPlayAction,
};
use agents::team::situation::{Phase, SeenPlayer, Situation};
use config::{Agreement, Point, SetPlayKind};
use proptest::prelude::*;

mod common;

fn situation(cycle: u32, phase: Phase, ball: Point) -> Situation {
    Situation {
        cycle,
        cycles_remaining: 6000u32.saturating_sub(cycle),
        goal_difference: 0,
        phase,
        ball: Some(ball),
        my_unum: 7,
        me: Point::new(-10.0, 0.0),
        teammates: Vec::new(),
        opponents: Vec::new(),
        fastest_teammate: None,
        my_ball_cycles: None,
        goalie: false,
        offside_line: None,
        my_kicks: 0,
        our_ball: false,
    }
}

fn locker() -> LockerRoom {
    LockerRoom::new(Agreement::default_shipped())
}

#[test]
fn flexible_spot_stays_in_the_home_range_and_moves_toward_the_ball() {
    let mut l = locker();
    let mut st = InternalState::new(7, false, &l, false);
    let home = st.target.home;
    let ball = Point::new(30.0, 25.0);
    behaviours::run(
        &situation(10, Phase::PlayOn, ball),
        &mut st,
        &mut l,
        Inbox::default(),
    );
    assert!(
        st.target.home_range.contains(st.target.spot),
        "{:?}",
        st.target
    );
    assert!(
        st.target.spot.distance(ball) < home.distance(ball),
        "moved toward the ball"
    );

    let mut rigid = InternalState::new(7, false, &l, true);
    behaviours::run(
        &situation(10, Phase::PlayOn, ball),
        &mut rigid,
        &mut l,
        Inbox::default(),
    );
    assert_eq!(
        rigid.target.spot, rigid.target.home,
        "the rigid team stays home"
    );
}

#[test]
fn the_switch_rule_applies_at_a_stoppage_not_during_play() {
    let mut l = locker();
    let mut st = InternalState::new(7, false, &l, false);
    assert_eq!(st.formation.name, "4-4-2");
    let mut sit = situation(5200, Phase::PlayOn, Point::new(0.0, 0.0));
    sit.goal_difference = -1;
    sit.cycles_remaining = 800;
    behaviours::run(&sit, &mut st, &mut l, Inbox::default());
    assert_eq!(st.formation.name, "4-4-2", "no switch during play_on");
    sit.cycle += 1;
    sit.phase = Phase::TheirSetPiece(SetPlayKind::KickIn);
    behaviours::run(&sit, &mut st, &mut l, Inbox::default());
    assert_eq!(st.formation.name, "2-4-4", "losing by 1 with < 1000 left");
    assert_eq!(st.formation.source, FormationSource::Rule);
    assert_eq!(st.formation.adopted_cycle, 5201);
}

#[test]
fn a_coach_switch_applies_from_its_cycle() {
    let mut l = locker();
    let mut st = InternalState::new(7, false, &l, false);
    let inbox = Inbox {
        formation_switch: Some(("4-3-3".into(), 120)),
        ..Default::default()
    };
    behaviours::run(
        &situation(100, Phase::PlayOn, Point::new(0.0, 0.0)),
        &mut st,
        &mut l,
        inbox,
    );
    assert_eq!(st.formation.name, "4-4-2");
    behaviours::run(
        &situation(119, Phase::PlayOn, Point::new(0.0, 0.0)),
        &mut st,
        &mut l,
        Inbox::default(),
    );
    assert_eq!(st.formation.name, "4-4-2");
    behaviours::run(
        &situation(120, Phase::PlayOn, Point::new(0.0, 0.0)),
        &mut st,
        &mut l,
        Inbox::default(),
    );
    assert_eq!(st.formation.name, "4-3-3");
    assert_eq!(st.formation.source, FormationSource::Coach);
    // An unknown formation is ignored.
    let inbox = Inbox {
        formation_switch: Some(("1-1-8".into(), 130)),
        ..Default::default()
    };
    behaviours::run(
        &situation(130, Phase::PlayOn, Point::new(0.0, 0.0)),
        &mut st,
        &mut l,
        inbox,
    );
    assert_eq!(st.formation.name, "4-3-3");
}

#[test]
fn a_new_agreement_is_adopted_only_at_a_kick_off() {
    let mut l = locker();
    let mut st = InternalState::new(7, false, &l, false);
    let b = Agreement::shipped("attacking").unwrap().unwrap();
    let bv = b.version().to_string();
    let inbox = Inbox {
        agreement: Some(b),
        ..Default::default()
    };
    behaviours::run(
        &situation(1500, Phase::PlayOn, Point::new(0.0, 0.0)),
        &mut st,
        &mut l,
        inbox,
    );
    assert_ne!(st.agreement_version, bv, "not during play");
    behaviours::run(
        &situation(3000, Phase::HalfTime, Point::new(0.0, 0.0)),
        &mut st,
        &mut l,
        Inbox::default(),
    );
    assert_ne!(st.agreement_version, bv, "not at half time itself");
    behaviours::run(
        &situation(
            3000,
            Phase::TheirSetPiece(SetPlayKind::KickOff),
            Point::new(0.0, 0.0),
        ),
        &mut st,
        &mut l,
        Inbox::default(),
    );
    assert_eq!(st.agreement_version, bv, "at the second-half kick-off");
    assert_eq!(st.formation.name, l.current().initial_formation().name);
}

#[test]
fn our_corner_gives_every_position_a_spot_and_the_kicker_an_action() {
    let mut l = locker();
    let corner = Phase::OurSetPiece(SetPlayKind::CornerKick);
    let ball = Point::new(51.5, -33.0);
    let mut kickers = 0;
    for unum in 2..=11u8 {
        let mut st = InternalState::new(unum, false, &l, false);
        let mut sit = situation(400, corner, ball);
        sit.my_unum = unum;
        behaviours::run(&sit, &mut st, &mut l, Inbox::default());
        let sp = st.set_play.expect("a set play during our corner");
        assert!(sp.ours);
        if sp.role.as_deref() == Some("kicker") {
            kickers += 1;
            assert!(
                sp.location.distance(ball) < 2.0,
                "the kicker stands at the ball: {:?}",
                sp.location
            );
            assert!(!matches!(sp.action, SetPlayAction::Hold));
        }
    }
    assert_eq!(kickers, 1);
}

#[test]
fn their_free_kick_keeps_us_out_of_the_circle() {
    let mut l = locker();
    let ball = Point::new(-20.0, 5.0);
    for unum in 2..=11u8 {
        let mut st = InternalState::new(unum, false, &l, false);
        let mut sit = situation(400, Phase::TheirSetPiece(SetPlayKind::FreeKick), ball);
        sit.my_unum = unum;
        behaviours::run(&sit, &mut st, &mut l, Inbox::default());
        let sp = st.set_play.expect("their set play");
        assert!(
            sp.location.distance(ball) >= 9.15 - 1e-9,
            "unum {unum} at {:?}",
            sp.location
        );
    }
}

#[test]
fn role_switch_when_far_from_home_near_another_position() {
    let mut l = locker();
    // Find a unit that allows switching in the default 4-4-2.
    let a = l.current().clone();
    let f = a.initial_formation();
    let unit = f
        .units
        .iter()
        .find(|u| u.position_switching)
        .expect("a unit with position switching");
    let roles: Vec<u8> = unit
        .members
        .iter()
        .filter_map(|r| f.unum_of(r))
        .filter(|&p| p != 1)
        .collect();
    // The two members whose homes are furthest apart.
    let mut pairs = Vec::new();
    for &x in &roles {
        for &y in &roles {
            if x != y {
                pairs.push((
                    f.position(x)
                        .unwrap()
                        .home
                        .distance(f.position(y).unwrap().home),
                    x,
                    y,
                ));
            }
        }
    }
    pairs.sort_by(|p, q| q.0.total_cmp(&p.0));
    let (_, a_pos, b_pos) = pairs[0];
    let mut st = InternalState::new(a_pos, false, &l, false);
    let b_home = f.position(b_pos).unwrap().home;
    let a_home = f.position(a_pos).unwrap().home;
    let mut sit = situation(1000, Phase::PlayOn, b_home);
    sit.my_unum = a_pos;
    sit.me = b_home;
    // The holder of b's position is far away, near my home.
    sit.teammates.push(SeenPlayer {
        unum: Some(b_pos),
        pos: a_home,
        confidence: 1.0,
    });
    // The rule only switches players who left their position by 15 m or more.
    assert!(
        a_home.distance(b_home) >= 20.0,
        "the shipped unit's homes are far enough apart"
    );
    let out = behaviours::run(&sit, &mut st, &mut l, Inbox::default());
    assert!(
        out.contains(&Outgoing::RoleSwitch {
            position: b_pos,
            swap_with: Some(b_pos)
        }),
        "{out:?}"
    );
    assert_eq!(st.position_map.position_of(a_pos), b_pos);
    assert_eq!(st.position_map.position_of(b_pos), a_pos);
    assert!(st.position_map.is_bijection());
}

/// A switch heard late must not be undone by the swapped-out player's heartbeat sent
/// before it heard the switch; a later heartbeat repairs a map that missed the switch.
#[test]
fn position_claims_repair_lost_switches_but_never_undo_newer_ones() {
    // Player 7 missed 6's switch into position 7 at cycle 100: its map is the identity.
    let mut missed = PositionMap::default();
    // 6's heartbeat at cycle 120 says it holds 7: 7 moves to 6's old position.
    assert!(missed.claim(6, 7, 120));
    assert_eq!(missed.position_of(6), 7);
    assert_eq!(missed.position_of(7), 6);
    // A third player heard the switch at cycle 100 ...
    let mut heard = PositionMap::default();
    assert!(heard.swap_into_at(6, 7, 100));
    // ... then 7's heartbeat from cycle 101, sent before 7 heard the switch: stale.
    assert!(!heard.claim(7, 7, 101));
    assert_eq!(heard.position_of(6), 7);
    // Much later, a claim moves positions again.
    assert!(heard.claim(7, 7, 200));
    assert_eq!(heard.position_of(7), 7);
    assert!(heard.is_bijection() && missed.is_bijection());
}

proptest! {
    #[test]
    fn the_position_map_is_always_a_bijection(swaps in proptest::collection::vec((0u8..14, 0u8..14, 0u32..500, any::<bool>()), 0..40)) {
        let mut m = PositionMap::default();
        for (u, p, cycle, claim) in swaps {
            if claim {
                m.claim(u, p, cycle);
            } else {
                m.swap_into_at(u, p, cycle);
            }
            prop_assert!(m.is_bijection());
            prop_assert_eq!(m.position_of(1), 1, "the goalie keeps position 1");
        }
    }
}

/// A forward with a contested ball in their penalty area stays level with it (within
/// 2 m), not the 15 m short that the pull alone would leave it; with the ball in our
/// half the pull alone decides.
#[test]
fn forwards_stay_level_with_a_contested_ball_in_their_half() {
    let mut l = locker();
    let mut st = InternalState::new(10, false, &l, false);
    let ball = Point::new(40.0, 0.0);
    behaviours::run(
        &situation(10, Phase::PlayOn, ball),
        &mut st,
        &mut l,
        Inbox::default(),
    );
    assert!(st.target.spot.x >= 38.0 - 1e-9, "{:?}", st.target.spot);
    assert!(st.target.home_range.contains(st.target.spot));
    let mut back = InternalState::new(10, false, &l, false);
    let ball = Point::new(-20.0, 0.0);
    behaviours::run(
        &situation(10, Phase::PlayOn, ball),
        &mut back,
        &mut l,
        Inbox::default(),
    );
    assert!(back.target.spot.x < -5.0, "{:?}", back.target.spot);
}

/// In possession a receiver moves off its formula spot into the gap when an opponent
/// stands on it, stays within its home range and onside; with nobody about it keeps
/// the spot.
#[test]
fn open_spot_leaves_a_marked_spot_for_the_gap() {
    use agents::team::external::open_spot;
    use agents::world::geom::v2;
    use agents::world::{PlayerState, Team};
    use bridge::types::Side;
    let world = |opponents: &[(f64, f64)]| {
        let mut w = common::world(Side::Left, false, v2(10.0, -5.0), 0.0);
        for (k, &(x, y)) in opponents.iter().enumerate() {
            w.players_mut().push(PlayerState::new(
                Some(Team::Theirs),
                Some(u8::try_from(k + 2).unwrap()),
                v2(x, y),
            ));
        }
        w.update_before_decision();
        w
    };
    let l = locker();
    let st = InternalState::new(7, false, &l, false);
    let spot = v2(12.0, -6.0);
    let ball = v2(0.0, 0.0);
    let free = open_spot(&world(&[]), &st, spot, ball);
    assert!((free - spot).norm() < 1e-9, "nobody about: {free:?}");
    let marked = open_spot(&world(&[(12.0, -6.0), (40.0, 0.0)]), &st, spot, ball);
    assert!((marked - v2(12.0, -6.0)).norm() >= 3.0, "{marked:?}");
    assert!(
        st.target
            .home_range
            .contains(Point::new(marked.x, marked.y))
    );
}

/// A receiver who heard the passer's say goes to meet the pass, though getting open
/// (and the passer standing next to the ball in the interception table) would take
/// it elsewhere; without the say it does not; a pass still at the passer's feet (a
/// kick of a multi-kick pass to come) is not chased.
#[test]
fn a_receiver_who_heard_the_pass_meets_it() {
    use agents::team::external::decide;
    use agents::world::geom::v2;
    use agents::world::objects::BallState;
    use agents::world::{PlayerState, Team};
    use bridge::types::Side;
    let l = locker();
    let st = InternalState::new(7, false, &l, false);
    let world = |heard: bool, ball: (f64, f64), vel: (f64, f64)| {
        let mut w = common::world(Side::Left, false, v2(10.0, -5.0), 90.0);
        w.players_mut()
            .push(PlayerState::new(Some(Team::Ours), Some(10), v2(-5.0, -3.0)));
        w.players_mut().push(PlayerState::new(
            Some(Team::Theirs),
            Some(4),
            v2(25.0, 10.0),
        ));
        w.set_ball(Some(BallState::new(v2(ball.0, ball.1), v2(vel.0, vel.1))));
        if heard {
            w.hear_teammate_pass(10, 7, v2(10.0, -4.0), 0);
        }
        w.update_before_decision();
        w
    };
    let rolling = ((-3.5, -3.2), (2.0, -0.1));
    let d = decide(&world(true, rolling.0, rolling.1), &st);
    assert_eq!(d.label, "receive");
    assert!(d.chasing);
    let d = decide(&world(false, rolling.0, rolling.1), &st);
    assert_ne!(d.label, "receive");
    // The ball still at the passer's feet.
    let d = decide(&world(true, (-4.6, -3.0), (0.3, 0.0)), &st);
    assert_ne!(d.label, "receive");
}

/// A heard pass is mine only when it names me, and is forgotten once the ball is
/// kickable to me.
#[test]
fn a_heard_pass_names_its_receiver_and_ends_at_my_feet() {
    use agents::world::geom::v2;
    use agents::world::objects::BallState;
    use bridge::types::Side;
    let mut w = common::world(Side::Left, false, v2(0.0, 0.0), 0.0);
    w.hear_teammate_pass(10, 8, v2(1.0, 1.0), 0);
    assert!(w.pass_for_me().is_none(), "a pass to number 8");
    w.hear_teammate_pass(7, 7, v2(1.0, 1.0), 0);
    assert!(w.pass_for_me().is_none(), "my own say");
    w.hear_teammate_pass(10, 7, v2(f64::NAN, 1.0), 0);
    assert!(w.pass_for_me().is_none(), "a target that is not a number");
    w.hear_teammate_pass(10, 7, v2(3.0, 1.0), 0);
    assert_eq!(w.pass_for_me().map(|p| p.from), Some(10));
    w.set_ball(Some(BallState::new(v2(5.0, 0.0), v2(-1.0, 0.0))));
    w.update_before_decision();
    assert!(w.pass_for_me().is_some(), "on its way");
    w.set_ball(Some(BallState::new(v2(0.3, 0.0), v2(-0.5, 0.0))));
    w.update_before_decision();
    assert!(w.pass_for_me().is_none(), "at my feet");
}
