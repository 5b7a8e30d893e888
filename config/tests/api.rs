//! The API the player, coach and bus use: lookups, set-play resolution, the content hash,
//! serde round trips, and the slot that never adopts an invalid agreement.

use config::formation::Unum;
use config::{
    Agreement, AgreementSlot, Area, Behaviour, Location, Offered, Point, Problem,
    ResolvedBehaviour, SetPlayKind, Side, UnitKind, nearest_point_in,
};

fn default() -> Agreement {
    Agreement::default_shipped()
}

fn attacking() -> Agreement {
    match Agreement::shipped("attacking") {
        Some(Ok(a)) => a,
        other => panic!("{other:?}"),
    }
}

fn minimal_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/good/minimal.toml"
    ))
    .unwrap_or_default()
}

fn minimal() -> Agreement {
    match Agreement::from_str(&minimal_text(), "minimal.toml") {
        Ok(a) => a,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn formation_and_position_lookup() {
    let a = default();
    let f = a.formation("4-4-2").expect("4-4-2");
    assert!(a.formation("4-4-3").is_none());
    assert_eq!(f.position(1).map(|p| p.role.as_str()), Some("goalie"));
    assert_eq!(
        f.position(11).map(|p| p.role.as_str()),
        Some("right_forward")
    );
    assert!(f.position(0).is_none() && f.position(12).is_none());
    assert_eq!(f.unum_of("left_back"), Some(2));
    assert_eq!(f.numbered().count(), 11);
    let back = f.position(3).expect("position 3");
    assert_eq!(back.home, Point::new(-37.0, -7.0));
}

#[test]
fn units_and_captains() {
    let a = default();
    let f = a.formation("4-4-2").expect("4-4-2");
    let mut kinds: Vec<UnitKind> = f.units_containing(2).map(|u| u.kind).collect();
    kinds.sort();
    assert_eq!(
        kinds,
        vec![UnitKind::Defenders, UnitKind::Left],
        "a left back is in two units"
    );
    assert_eq!(f.captain_of(UnitKind::Defenders), Some(3));
    assert_eq!(f.members_of(UnitKind::Forwards), vec![10, 11]);
    assert!(f.unit(UnitKind::Defenders).is_some_and(|u| u.hold_line));
    assert_eq!(f.units_containing(12).count(), 0);
    let ultra = a.formation("8-2-0").expect("8-2-0");
    assert!(
        ultra.unit(UnitKind::Forwards).is_none() && ultra.captain_of(UnitKind::Forwards).is_none()
    );
}

#[test]
fn home_range_containment_and_the_point_nearest_the_ball() {
    let a = default();
    let lb = a
        .formation("4-4-2")
        .and_then(|f| f.position(2))
        .expect("left back");
    assert!(lb.home_range.contains(lb.home) && lb.max_range.contains(lb.home));
    assert!(lb.max_range.contains_area(&lb.home_range));
    // Ball far up the right wing: the left back shifts to its home range's nearest corner.
    let ball = Point::new(30.0, 30.0);
    let p = nearest_point_in(&lb.home_range, ball);
    let b = lb.home_range.bounding_box();
    assert_eq!(p, Point::new(b.x[1], b.y[1]));
    assert!(!lb.max_range.contains(ball));
    // A disc home range (the 4-3-3 holding midfielder's).
    let hm = a
        .formation("4-3-3")
        .and_then(|f| f.position(11))
        .expect("holding mid");
    assert!(matches!(hm.home_range, Area::Circle(_)));
    let q = hm.home_range.nearest_point(Point::new(0.0, 0.0));
    assert!(hm.home_range.contains(q) && (q.y).abs() < 1e-9 && q.x > hm.home.x);
}

#[test]
fn corner_kick_resolves_against_the_ball_and_mirrors() {
    let a = default();
    let left = a.set_play(SetPlayKind::CornerKick, Side::Ours, Point::new(52.5, -34.0));
    assert!(!left.mirrored);
    let kicker = left
        .roles
        .iter()
        .find(|r| r.name == "kicker")
        .expect("kicker");
    assert_eq!((kicker.unum, kicker.location), (6, Point::new(51.9, -34.0)));
    assert_eq!(
        kicker.behaviour,
        ResolvedBehaviour::PassTo {
            role: "near_post",
            unum: 10,
            target: Point::new(46.0, -5.0)
        }
    );
    let right = a.set_play(SetPlayKind::CornerKick, Side::Ours, Point::new(52.5, 34.0));
    assert!(right.mirrored);
    let kicker = right
        .role_of(9)
        .expect("the right midfielder takes a right corner");
    assert_eq!(
        (kicker.name, kicker.location),
        ("kicker", Point::new(51.9, 34.0))
    );
    let near = right
        .roles
        .iter()
        .find(|r| r.name == "near_post")
        .expect("near post");
    assert_eq!((near.unum, near.location), (11, Point::new(46.0, 5.0)));
    assert!(
        right.role_of(6).is_none(),
        "the left midfielder has no corner role on the right"
    );
}

#[test]
fn ball_relative_locations_are_kept_on_the_pitch() {
    let a = default();
    let play = a.set_play(SetPlayKind::KickIn, Side::Ours, Point::new(-50.0, -34.0));
    let short = play
        .roles
        .iter()
        .find(|r| r.name == "short")
        .expect("short");
    assert_eq!(short.location, Point::new(-52.5, -25.0));
    assert!(play.roles.iter().all(|r| r.location.on_pitch()));
}

#[test]
fn positions_outside_the_set_play_keep_clear_and_keep_to_our_half() {
    let a = default();
    let f = a.formation("4-4-2").expect("4-4-2");
    let ko = a.set_play(SetPlayKind::KickOff, Side::Theirs, Point::CENTRE);
    assert_eq!(
        ko.location_for(10, f),
        Some(Point::new(-10.0, -5.0)),
        "fills a role"
    );
    assert_eq!(
        ko.location_for(9, f),
        Some(Point::new(-16.0, 22.0)),
        "stays home"
    );
    for n in 1..=11 {
        let p = ko.location_for(n, f).expect("every position has a place");
        assert!(
            p.x <= 0.0 && p.distance(Point::CENTRE) >= config::pitch::CLEAR_DISTANCE,
            "{n} at {p}"
        );
    }
    assert_eq!(ko.location_for(12, f), None);
    // Their free kick next to our left forward's home: it steps back out of the circle.
    let ball = Point::new(-2.0, -4.0);
    let fk = a.set_play(SetPlayKind::FreeKick, Side::Theirs, ball);
    let p = fk.location_for(10, f).expect("left forward");
    assert!(p.distance(ball) >= config::pitch::CLEAR_DISTANCE, "{p}");
    // Our kick-off with a home in their half: kept in ours.
    let mut doc = a.clone().into_doc();
    // Position 8 (right centre midfielder) has no role in our kick-off.
    let rcm = &mut doc.formations[2].positions[7];
    rcm.home = Point::new(3.0, 7.0);
    rcm.home_range = Area::Rect(config::Rect {
        x: [-5.0, 10.0],
        y: [-2.0, 16.0],
    });
    rcm.max_range = Area::Rect(config::Rect {
        x: [-20.0, 30.0],
        y: [-9.0, 23.0],
    });
    let b = Agreement::from_doc(doc, "edited").expect("still valid");
    let f = b.formation("4-4-2").expect("4-4-2");
    let ours = b.set_play(SetPlayKind::KickOff, Side::Ours, Point::CENTRE);
    assert!(ours.role_of(8).is_none());
    assert_eq!(
        ours.location_for(8, f),
        Some(Point::new(-config::set_play::KICK_OFF_MARGIN, 7.0))
    );
}

#[test]
fn set_play_lookup_covers_every_restart() {
    let a = minimal();
    let mut count = 0;
    for (kind, side, play) in a.set_plays().iter() {
        count += 1;
        assert!(!play.roles.is_empty(), "{kind} {side}");
        let kicks = play.roles.iter().any(|r| r.behaviour.kicks());
        assert_eq!(kicks, side == Side::Ours, "{kind} {side}");
    }
    assert_eq!(count, 10);
    let gk = a.set_play(SetPlayKind::GoalKick, Side::Ours, Point::new(-47.0, 9.16));
    assert_eq!(
        gk.roles[0].behaviour,
        ResolvedBehaviour::KickTo(Point::new(-18.0, 26.0)),
        "mirrored target"
    );
    let fk = a.set_play(SetPlayKind::FreeKick, Side::Ours, Point::new(30.0, -5.0));
    assert_eq!(fk.roles[0].behaviour, ResolvedBehaviour::Shoot);
    assert!(matches!(
        a.set_plays().get(SetPlayKind::KickOff, Side::Ours).roles[1].location,
        Location::Absolute(_)
    ));
    assert_eq!(
        a.set_plays().get(SetPlayKind::KickOff, Side::Ours).roles[1].behaviour,
        Behaviour::Hold
    );
}

#[test]
fn switch_rule_is_a_pure_function_with_the_initial_formation_as_fallback() {
    let a = minimal();
    assert_eq!(a.evaluate_switch_rule(999, -1), "2-4-4");
    assert_eq!(a.evaluate_switch_rule(999, 0), "4-4-2");
    assert_eq!(a.evaluate_switch_rule(1000, -1), "4-4-2");
    assert_eq!(a.switch_rule().evaluate(999, 0), None);
    // Identical in every agent: same inputs, same answer, across copies.
    let b = a.clone();
    for c in (0..6000).step_by(97) {
        for g in -5..=5 {
            assert_eq!(a.evaluate_switch_rule(c, g), b.evaluate_switch_rule(c, g));
        }
    }
}

#[test]
fn protocol_section() {
    let a = default();
    let p = a.protocol();
    assert_eq!(p.bus_key, "lockerroom");
    assert_eq!(
        p.credentials,
        config::Credentials::Env("LOCKERROOM_TEAM_KEY".into())
    );
    assert!(p.may_send_during_play(config::comms::MessageKind::Ball));
    assert!(!p.may_send_during_play(config::comms::MessageKind::Agreement));
    assert_eq!(p.during_play.profile, config::comms::ProfileName::Rcss);
    assert!(attacking().protocol().stoppages_are_sync_points);
}

#[test]
fn hash_ignores_comments_whitespace_key_order_and_number_spelling() {
    let text = minimal_text();
    let a = minimal();
    let reformatted = text
        .replace(
            "version = \"minimal-v1\"",
            "# a comment\n\n   version   =   \"minimal-v1\"   # trailing",
        )
        .replace("home = [-50.0, 0.0]", "home = [ -50, 0 ]")
        .replace(
            "max_messages = 1\nper_cycles = 1",
            "per_cycles = 1\nmax_messages = 1",
        );
    assert_ne!(reformatted, text);
    let b = Agreement::from_str(&reformatted, "reformatted").expect("valid");
    assert_eq!(a.hash(), b.hash());
    // The canonical form is a different text again, with the same hash.
    let canonical = a.canonical_toml();
    assert_ne!(canonical, text);
    let c = Agreement::from_str(&canonical, "canonical").expect("canonical form loads");
    assert_eq!(c, a);
    // Any change of content changes it, the version id included.
    let changed = Agreement::from_str(
        &text.replace("arrival_probability = 0.8", "arrival_probability = 0.81"),
        "x",
    );
    assert_ne!(changed.map(|c| c.hash()), Ok(a.hash()));
    let relabelled = Agreement::from_str(&text.replace("minimal-v1", "minimal-v2"), "x");
    assert_ne!(relabelled.map(|c| c.hash()), Ok(a.hash()));
    assert_eq!(a.hash().to_string().len(), 64);
}

#[test]
fn bincode_round_trip_revalidates() {
    let cfg = bincode::config::standard();
    for a in [default(), attacking(), minimal()] {
        let bytes = bincode::serde::encode_to_vec(&a, cfg).expect("encodes");
        // Far inside the bus's 1 MiB envelope, so an agreement is one message.
        assert!(bytes.len() < 64 * 1024, "{} bytes", bytes.len());
        let (back, used): (Agreement, usize) =
            bincode::serde::decode_from_slice(&bytes, cfg).expect("decodes");
        assert_eq!(used, bytes.len());
        assert_eq!(back, a);
        assert_eq!(back.hash(), a.hash());
        // Every truncation fails cleanly.
        for cut in (0..bytes.len()).step_by(bytes.len() / 50 + 1) {
            assert!(bincode::serde::decode_from_slice::<Agreement, _>(&bytes[..cut], cfg).is_err());
        }
    }
    // An invalid document on the wire does not decode into an Agreement.
    let mut doc = minimal().into_doc();
    doc.formations[0].units[0].captain = "goalie".into();
    let bytes = bincode::serde::encode_to_vec(&doc, cfg).expect("encodes");
    let err = bincode::serde::decode_from_slice::<Agreement, _>(&bytes, cfg).expect_err("rejected");
    // bincode's Display of a custom error drops the text; its Debug keeps it.
    assert!(
        format!("{err:?}").contains("captain \\\"goalie\\\" is not a member"),
        "{err:?}"
    );
}

#[test]
fn documents_without_text_get_paths_but_no_lines() {
    let mut doc = minimal().into_doc();
    doc.formations[1].positions.pop();
    doc.protocol.during_play.arrival_probability = Some(-0.1);
    let errors = Agreement::from_doc(doc, "built").expect_err("invalid");
    let fields: Vec<String> = errors.iter().map(|d| d.field.to_string()).collect();
    // Without lines, diagnostics keep the order of the checks (the document's order).
    assert_eq!(
        fields,
        [
            "formations[1].positions",
            "protocol.during_play.arrival_probability"
        ]
    );
    assert!(errors.iter().all(|d| d.at.is_none()));
    assert!(
        errors
            .to_string()
            .starts_with("built: formations[1].positions: "),
        "{errors}"
    );
}

#[test]
fn slot_keeps_the_old_agreement_when_offered_an_invalid_one() {
    let a = default();
    let b = attacking();
    let mut slot = AgreementSlot::new(a.clone());
    let bad = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/bad/captain_not_in_unit.toml"
    );
    let errors = slot
        .offer(Agreement::load(bad))
        .expect_err("invalid is refused");
    assert!(
        errors
            .iter()
            .any(|d| matches!(d.problem, Problem::CaptainNotInUnit { .. }))
    );
    assert_eq!(slot.current().hash(), a.hash(), "the old agreement stays");
    let garbage = slot.offer(Agreement::from_str("not = [toml", "garbage"));
    assert!(garbage.is_err());
    assert_eq!(slot.current().hash(), a.hash());

    // Hot swap A -> B -> A.
    assert_eq!(
        slot.offer(Ok(b.clone())),
        Ok(Offered::Adopted { replaced: a.hash() })
    );
    assert_eq!(slot.current().initial_formation().name, "3-4-3");
    assert_eq!(slot.offer(Ok(b.clone())), Ok(Offered::Unchanged));
    let held = slot.shared();
    assert_eq!(
        slot.offer(Ok(a.clone())),
        Ok(Offered::Adopted { replaced: b.hash() })
    );
    assert_eq!(held.hash(), b.hash(), "a shared handle keeps what it had");
    assert_eq!(slot.current().version(), "default-v1");
}

#[test]
fn every_position_number_names_a_real_position_in_every_formation() {
    // Set plays name positions by number; check every filler exists in every formation.
    for a in [default(), attacking(), minimal()] {
        for (_, _, play) in a.set_plays().iter() {
            for r in &play.roles {
                for n in [r.filled_by, r.filled_by_mirrored.unwrap_or(r.filled_by)] {
                    let n: Unum = n;
                    assert!(a.formations().iter().all(|f| f.position(n).is_some()));
                }
            }
        }
    }
}
