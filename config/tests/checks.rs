//! Each content check, one at a time: a valid document with one thing broken in code is
//! rejected with that problem at that field (the bad files cover the file-level view).

use config::comms::{MessageKind, ProfileName, ShapingError};
use config::{
    Agreement, AgreementDoc, Area, Behaviour, Circle, Credentials, CyclesRemaining, GoalDifference,
    Location, Point, Problem, Rect, SetPlayKind, Side, SwitchCase, UnitKind,
};

fn doc() -> AgreementDoc {
    let text = include_str!("good/minimal.toml");
    match Agreement::from_str(text, "minimal.toml") {
        Ok(a) => a.into_doc(),
        Err(e) => panic!("{e}"),
    }
}

/// The (field, problem) pairs `edit` causes.
fn problems(edit: impl FnOnce(&mut AgreementDoc)) -> Vec<(String, Problem)> {
    let mut d = doc();
    edit(&mut d);
    match Agreement::from_doc(d, "edited") {
        Ok(_) => Vec::new(),
        Err(e) => e
            .into_iter()
            .map(|d| (d.field.to_string(), d.problem))
            .collect(),
    }
}

/// Asserts `edit` causes exactly one problem, at `field`, matching `pred`.
fn expect_one(edit: impl FnOnce(&mut AgreementDoc), field: &str, pred: impl Fn(&Problem) -> bool) {
    let p = problems(edit);
    assert_eq!(p.len(), 1, "{p:#?}");
    assert_eq!(p[0].0, field, "{p:#?}");
    assert!(pred(&p[0].1), "{p:#?}");
}

fn play(d: &mut AgreementDoc, kind: SetPlayKind, side: Side) -> &mut config::SetPlay {
    let pair = match kind {
        SetPlayKind::KickOff => &mut d.set_plays.kick_off,
        SetPlayKind::GoalKick => &mut d.set_plays.goal_kick,
        SetPlayKind::CornerKick => &mut d.set_plays.corner_kick,
        SetPlayKind::KickIn => &mut d.set_plays.kick_in,
        SetPlayKind::FreeKick => &mut d.set_plays.free_kick,
    };
    match side {
        Side::Ours => &mut pair.ours,
        Side::Theirs => &mut pair.theirs,
    }
}

#[test]
fn the_fixture_is_valid() {
    assert!(problems(|_| {}).is_empty());
}

#[test]
fn identity_and_names() {
    expect_one(
        |d| d.version = "has space".into(),
        "version",
        |p| matches!(p, Problem::BadVersion(_)),
    );
    expect_one(
        |d| d.version = "v".repeat(65),
        "version",
        |p| matches!(p, Problem::BadVersion(_)),
    );
    expect_one(
        |d| d.formations[1].positions[5].role = "Left Wing".into(),
        "formations[1].positions[5].role",
        |p| matches!(p, Problem::BadName { what: "role", .. }),
    );
    // A name in line notation that does not add up to ten outfield players.
    let p = problems(|d| {
        d.formations[1].name = "2-4-5".into();
        d.switch_rule.cases[0].formation = "2-4-5".into();
    });
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(matches!(&p[0], (f, Problem::BadFormationName(_)) if f == "formations[1].name"));
    // Four-line names are fine; only three-line names are checked against the units.
    let p = problems(|d| {
        d.formations[1].name = "2-3-1-4".into();
        d.switch_rule.cases[0].formation = "2-3-1-4".into();
    });
    assert!(p.is_empty(), "{p:?}");
}

#[test]
fn formations_as_a_whole() {
    let p = problems(|d| d.formations.clear());
    assert!(
        p.iter()
            .any(|(f, p)| f == "formations" && *p == Problem::NoFormations),
        "{p:?}"
    );
    expect_one(
        |d| d.initial_formation = "4-3-3".into(),
        "initial_formation",
        |p| matches!(p, Problem::UnknownFormation { name, known } if name == "4-3-3" && known == "4-4-2, 2-4-4"),
    );
}

#[test]
fn the_goalie_is_position_one() {
    let p = problems(|d| d.formations[0].positions.swap(0, 1));
    let fields: Vec<&str> = p.iter().map(|(f, _)| f.as_str()).collect();
    assert!(fields.contains(&"formations[0].positions[0].role"), "{p:?}");
    assert!(fields.contains(&"formations[0].positions[1].role"), "{p:?}");
    assert!(
        p.iter()
            .any(|(_, p)| matches!(p, Problem::GoalieMisplaced { unum: 1, .. }))
    );
    assert!(
        p.iter()
            .any(|(_, p)| matches!(p, Problem::GoalieMisplaced { unum: 2, .. }))
    );
}

#[test]
fn roles_are_unique() {
    let p = problems(|d| d.formations[1].positions[6].role = "left_mid".into());
    assert!(p.contains(&(
        "formations[1].positions[6].role".into(),
        Problem::DuplicateRole {
            role: "left_mid".into(),
            first: 2
        }
    )));
}

#[test]
fn positions_and_ranges() {
    expect_one(
        |d| d.formations[0].positions[3].home.x = f64::NAN,
        "formations[0].positions[3].home",
        |p| *p == Problem::NotFinite,
    );
    let p = problems(|d| {
        let pos = &mut d.formations[0].positions[5];
        pos.home = Point::new(-16.0, -40.0);
    });
    assert!(p.iter().any(|(f, p)| f == "formations[0].positions[5].home"
        && matches!(p, Problem::HomeOffPitch { .. })));
    expect_one(
        |d| {
            d.formations[0].positions[4].home_range = Area::Rect(Rect {
                x: [-43.0, -27.0],
                y: [11.0, 11.0],
            })
        },
        "formations[0].positions[4].home_range",
        |p| matches!(p, Problem::DegenerateArea(_)),
    );
    expect_one(
        |d| {
            d.formations[0].positions[0].max_range = Area::Rect(Rect {
                x: [-53.0, -36.0],
                y: [-20.0, 20.0],
            })
        },
        "formations[0].positions[0].max_range",
        |p| matches!(p, Problem::AreaOffPitch { .. }),
    );
    expect_one(
        |d| {
            d.formations[0].positions[6].home_range = Area::Circle(Circle {
                centre: Point::new(-18.0, -7.0),
                radius: -1.0,
            })
        },
        "formations[0].positions[6].home_range",
        |p| matches!(p, Problem::DegenerateArea(_)),
    );
    expect_one(
        |d| {
            d.formations[0].positions[6].home_range = Area::Circle(Circle {
                centre: Point::new(-18.0, -7.0),
                radius: f64::INFINITY,
            })
        },
        "formations[0].positions[6].home_range",
        |p| *p == Problem::NotFinite,
    );
    // A home point outside its home range (but inside its max range).
    expect_one(
        |d| d.formations[0].positions[1].home = Point::new(-45.0, -20.0),
        "formations[0].positions[1].home",
        |p| matches!(p, Problem::HomeOutsideHomeRange { unum: 2, .. }),
    );
}

#[test]
fn units_and_captains() {
    let p = problems(|d| {
        let u = d.formations[0].units[3].clone();
        d.formations[0].units.push(u);
    });
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(
        p[0],
        (
            "formations[0].units[4].kind".into(),
            Problem::DuplicateUnit(UnitKind::Left)
        )
    );
    let p = problems(|d| d.formations[0].units[3].members.clear());
    assert!(
        p.contains(&("formations[0].units[3].members".into(), Problem::EmptyUnit)),
        "{p:?}"
    );
    expect_one(
        |d| d.formations[0].units[3].members.push("left_back".into()),
        "formations[0].units[3].members[2]",
        |p| *p == Problem::DuplicateMember("left_back".into()),
    );
    expect_one(
        |d| d.formations[0].units[0].max_chasers = 5,
        "formations[0].units[0].max_chasers",
        |p| {
            *p == Problem::MaxChasers {
                value: 5,
                members: 4,
            }
        },
    );
    expect_one(
        |d| d.formations[0].units[0].max_chasers = 0,
        "formations[0].units[0].max_chasers",
        |p| matches!(p, Problem::MaxChasers { value: 0, .. }),
    );
    expect_one(
        |d| d.formations[0].units[1].min_spacing_m = -1.0,
        "formations[0].units[1].min_spacing_m",
        |p| *p == Problem::Spacing(-1.0),
    );
    // The name says four defenders; the unit has three.
    expect_one(
        |d| {
            let u = &mut d.formations[0].units[0];
            u.members.retain(|m| m != "right_back");
        },
        "formations[0].units[0].members",
        |p| {
            matches!(
                p,
                Problem::UnitSizeMismatch {
                    expected: 4,
                    found: 3,
                    ..
                }
            )
        },
    );
    // The goalie does not count towards the defenders.
    let p = problems(|d| d.formations[0].units[0].members.push("goalie".into()));
    assert!(p.is_empty(), "{p:?}");
}

#[test]
fn set_play_roles() {
    let p = problems(|d| play(d, SetPlayKind::KickIn, Side::Theirs).roles.clear());
    assert_eq!(
        p,
        vec![(
            "set_plays.kick_in.theirs.roles".into(),
            Problem::NoSetPlayRoles
        )]
    );
    expect_one(
        |d| play(d, SetPlayKind::CornerKick, Side::Ours).roles[2].name = "near_post".into(),
        "set_plays.corner_kick.ours.roles[2].name",
        |p| *p == Problem::DuplicateSetPlayRole("near_post".into()),
    );
    expect_one(
        |d| {
            play(d, SetPlayKind::KickOff, Side::Ours).roles[0].behaviour =
                Behaviour::PassTo("kicker".into())
        },
        "set_plays.kick_off.ours.roles[0].behaviour.pass_to",
        |p| *p == Problem::PassToSelf("kicker".into()),
    );
    expect_one(
        |d| play(d, SetPlayKind::KickOff, Side::Ours).roles[0].filled_by = 12,
        "set_plays.kick_off.ours.roles[0].filled_by",
        |p| *p == Problem::BadUnum(12),
    );
    expect_one(
        |d| play(d, SetPlayKind::KickOff, Side::Ours).roles[1].filled_by = 10,
        "set_plays.kick_off.ours.roles[1].filled_by",
        |p| {
            matches!(
                p,
                Problem::FilledTwice {
                    unum: 10,
                    mirrored: "",
                    ..
                }
            )
        },
    );
    // When mirrored, the near post (11 then) may not also be the far post (10 unmirrored,
    // 10 mirrored as well here).
    expect_one(
        |d| play(d, SetPlayKind::CornerKick, Side::Ours).roles[2].filled_by_mirrored = Some(11),
        "set_plays.corner_kick.ours.roles[2].filled_by_mirrored",
        |p| matches!(p, Problem::FilledTwice { unum: 11, .. }),
    );
    // A role without its own mirrored filler keeps filled_by, which may clash.
    expect_one(
        |d| {
            let r = &mut play(d, SetPlayKind::CornerKick, Side::Ours).roles[2];
            r.filled_by = 9;
            r.filled_by_mirrored = None;
        },
        "set_plays.corner_kick.ours.roles[2].filled_by",
        |p| {
            matches!(
                p,
                Problem::FilledTwice {
                    unum: 9,
                    mirrored: " when the set play is mirrored",
                    ..
                }
            )
        },
    );
    expect_one(
        |d| play(d, SetPlayKind::KickOff, Side::Ours).roles[0].filled_by_mirrored = Some(9),
        "set_plays.kick_off.ours.roles[0].filled_by_mirrored",
        |p| *p == Problem::MirroredFillWithoutMirror,
    );
}

#[test]
fn set_play_laws_of_the_game() {
    expect_one(
        |d| {
            for r in &mut play(d, SetPlayKind::FreeKick, Side::Ours).roles {
                r.behaviour = Behaviour::Hold;
            }
        },
        "set_plays.free_kick.ours.roles",
        |p| *p == Problem::NobodyKicks,
    );
    expect_one(
        |d| {
            play(d, SetPlayKind::KickOff, Side::Ours).roles[1].location =
                Location::Absolute(Point::new(5.0, 0.0))
        },
        "set_plays.kick_off.ours.roles[1].location.absolute",
        |p| matches!(p, Problem::KickOffOutsideOwnHalf(_)),
    );
    expect_one(
        |d| {
            play(d, SetPlayKind::CornerKick, Side::Theirs).roles[1].location =
                Location::FromBall(Point::new(5.0, 5.0))
        },
        "set_plays.corner_kick.theirs.roles[1].location.from_ball",
        |p| matches!(p, Problem::TooCloseToBall { .. }),
    );
    expect_one(
        |d| {
            play(d, SetPlayKind::CornerKick, Side::Ours).roles[1].location =
                Location::Absolute(Point::new(55.0, 0.0))
        },
        "set_plays.corner_kick.ours.roles[1].location.absolute",
        |p| matches!(p, Problem::LocationOffPitch(_)),
    );
    expect_one(
        |d| {
            play(d, SetPlayKind::KickIn, Side::Ours).roles[1].location =
                Location::FromBall(Point::new(0.0, 80.0))
        },
        "set_plays.kick_in.ours.roles[1].location.from_ball",
        |p| matches!(p, Problem::OffsetTooLarge(_)),
    );
    expect_one(
        |d| {
            play(d, SetPlayKind::GoalKick, Side::Ours).roles[0].behaviour =
                Behaviour::KickTo(Location::Absolute(Point::new(f64::NAN, 0.0)))
        },
        "set_plays.goal_kick.ours.roles[0].behaviour.kick_to.absolute",
        |p| *p == Problem::NotFinite,
    );
}

#[test]
fn switch_rule_cases() {
    expect_one(
        |d| {
            d.switch_rule.cases.push(SwitchCase {
                formation: "2-4-4".into(),
                goal_difference: None,
                cycles_remaining: None,
            })
        },
        "switch_rule.cases[2]",
        |p| *p == Problem::UnconditionalCase,
    );
    expect_one(
        |d| {
            d.switch_rule.cases[0].cycles_remaining = Some(CyclesRemaining {
                at_least: Some(500),
                below: Some(500),
            })
        },
        "switch_rule.cases[0].cycles_remaining",
        |p| matches!(p, Problem::EmptyCondition(_)),
    );
    expect_one(
        |d| {
            d.switch_rule.cases[0].goal_difference = Some(GoalDifference {
                at_least: Some(1),
                at_most: Some(-1),
            })
        },
        "switch_rule.cases[0].goal_difference",
        |p| matches!(p, Problem::EmptyCondition(_)),
    );
    // Overlap found however the cases are ordered, and reported once per pair.
    let p = problems(|d| {
        d.switch_rule.cases[1].goal_difference = None;
        d.switch_rule.cases.push(SwitchCase {
            formation: "2-4-4".into(),
            goal_difference: Some(GoalDifference {
                at_least: Some(-3),
                at_most: Some(3),
            }),
            cycles_remaining: Some(CyclesRemaining {
                at_least: Some(5000),
                below: None,
            }),
        });
    });
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].0, "switch_rule.cases[1]");
}

#[test]
fn protocol() {
    expect_one(
        |d| d.protocol.bus_key = "team/*".into(),
        "protocol.bus_key",
        |p| matches!(p, Problem::BadBusKey(_)),
    );
    expect_one(
        |d| d.protocol.bus_key = "AKIAIOSFODNN7EXAMPLE".into(),
        "protocol.bus_key",
        |p| *p == Problem::InlineSecret,
    );
    expect_one(
        |d| d.protocol.credentials = Credentials::Env("TEAM KEY".into()),
        "protocol.credentials.env",
        |p| matches!(p, Problem::BadCredentials(_)),
    );
    expect_one(
        |d| d.protocol.credentials = Credentials::File("-----BEGIN PRIVATE KEY-----".into()),
        "protocol.credentials.file",
        |p| *p == Problem::InlineSecret,
    );
    expect_one(
        |d| d.protocol.credentials = Credentials::File(" ".into()),
        "protocol.credentials.file",
        |p| matches!(p, Problem::BadCredentials(_)),
    );
    assert!(
        problems(|d| d.protocol.credentials = Credentials::File("/etc/lockerroom/team.key".into()))
            .is_empty()
    );
    expect_one(
        |d| d.protocol.during_play.in_play_kinds = None,
        "protocol.during_play.in_play_kinds",
        |p| *p == Problem::InPlayKindsMissing,
    );
    expect_one(
        |d| d.protocol.at_sync_points.in_play_kinds = Some(vec![MessageKind::Agreement]),
        "protocol.at_sync_points.in_play_kinds",
        |p| *p == Problem::InPlayKindsAtSync,
    );
    expect_one(
        |d| d.protocol.during_play.profile = ProfileName::Silent,
        "protocol.during_play.in_play_kinds",
        |p| *p == Problem::SilentWithKinds,
    );
    assert!(
        problems(|d| {
            d.protocol.during_play = config::comms::ShapingParams::named(ProfileName::Silent);
            d.protocol.during_play.in_play_kinds = Some(Vec::new());
        })
        .is_empty()
    );
    expect_one(
        |d| d.protocol.during_play.in_play_kinds = Some(vec![MessageKind::Ball, MessageKind::Ball]),
        "protocol.during_play.in_play_kinds",
        |p| *p == Problem::Shaping(ShapingError::DuplicateKind(MessageKind::Ball)),
    );
    expect_one(
        |d| d.protocol.at_sync_points.range_m = Some(f64::NAN),
        "protocol.at_sync_points.range_m",
        |p| matches!(p, Problem::Shaping(ShapingError::Range(_))),
    );
}

#[test]
fn problems_are_all_reported_together() {
    let p = problems(|d| {
        d.version = String::new();
        d.formations[0].units[0].captain = "goalie".into();
        d.protocol.during_play.arrival_probability = Some(2.0);
        play(d, SetPlayKind::FreeKick, Side::Theirs).roles[0].behaviour = Behaviour::Shoot;
    });
    assert_eq!(p.len(), 4, "{p:#?}");
}
