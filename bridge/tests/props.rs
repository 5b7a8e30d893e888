//! Property tests: random values of every message type round-trip through
//! encode/decode, and random or mutated bytes never make a decoder panic.

use bridge::body::{Arm, Card, Collision, Focus, Foul, Tackle};
use bridge::coach::{MoveObject, TrainerMove};
use bridge::command::{EarMode, Leg, SayForm, TeamSel};
use bridge::see::{ActionFlags, GlobalObject, GlobalPlayer, ObjectName, SeenObject};
use bridge::server_msg::{CoachMsg, Code, Heard, OkReply};
use bridge::types::{ViewQuality, ViewWidth};
use bridge::*;
use compact_str::CompactString;
use proptest::prelude::*;

/// Numbers with at most 6 significant digits, which `%g` prints exactly.
fn g6() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-99_999i64..=99_999).prop_map(|i| i as f64 / 10.0),
        (-999_999i64..=999_999).prop_map(|i| i as f64 / 10_000.0),
        (-9999i64..=9999, -30i32..30).prop_map(|(m, e)| format!("{m}e{e}").parse::<f64>().unwrap()),
        Just(0.0),
        Just(-0.0),
    ]
}

/// Any finite number (client commands carry full precision).
fn anyf() -> impl Strategy<Value = f64> {
    prop_oneof![
        g6(),
        (-1e6f64..1e6f64),
        any::<f64>().prop_filter("finite", |v| v.is_finite())
    ]
}

fn name() -> impl Strategy<Value = CompactString> {
    "[A-Za-z][A-Za-z0-9_-]{0,14}".prop_map(CompactString::from)
}

fn text() -> impl Strategy<Value = String> {
    "[A-Za-z0-9 .+*/?<>_-]{1,20}".prop_map(|s| s)
}

fn word() -> impl Strategy<Value = String> {
    "[A-Za-z0-9.+*/?<>_-]{1,12}".prop_map(|s| s)
}

fn side() -> impl Strategy<Value = Side> {
    prop_oneof![Just(Side::Left), Just(Side::Right)]
}

fn play_mode() -> impl Strategy<Value = PlayMode> {
    (0..PlayMode::ALL.len()).prop_map(|i| PlayMode::ALL[i])
}

fn referee() -> impl Strategy<Value = RefereeMsg> {
    prop_oneof![
        play_mode().prop_map(RefereeMsg::PlayMode),
        (side(), 0u32..100).prop_map(|(side, score)| RefereeMsg::Goal { side, score }),
        side().prop_map(RefereeMsg::GoalieCatchBall),
        side().prop_map(RefereeMsg::Foul),
        (side(), 1u32..12).prop_map(|(side, unum)| RefereeMsg::YellowCard { side, unum }),
        (side(), 1u32..12).prop_map(|(side, unum)| RefereeMsg::RedCard { side, unum }),
        Just(RefereeMsg::HalfTime),
        Just(RefereeMsg::TimeUp),
        Just(RefereeMsg::TimeUpWithoutATeam),
        Just(RefereeMsg::TimeExtended),
        side().prop_map(RefereeMsg::PenaltyOnfield),
        side().prop_map(RefereeMsg::PenaltyFoul),
        side().prop_map(RefereeMsg::PenaltyWinner),
        Just(RefereeMsg::PenaltyDraw),
        text().prop_map(RefereeMsg::Text),
    ]
}

fn flags() -> impl Strategy<Value = ActionFlags> {
    (any::<bool>(), any::<bool>(), any::<bool>()).prop_map(|(tackle, kick, foul)| ActionFlags {
        tackle,
        kick,
        foul,
    })
}

fn seen_object() -> impl Strategy<Value = SeenObject> {
    let landmark = (0..bridge::field::Landmark::ALL.len())
        .prop_map(|i| ObjectName::Landmark(bridge::field::Landmark::ALL[i]));
    let line = (0..4usize).prop_map(|i| ObjectName::Line(bridge::field::Line::ALL[i]));
    let player = (
        proptest::option::of(name()),
        proptest::option::of(1u8..=11),
        any::<bool>(),
    )
        .prop_map(|(team, unum, goalie)| {
            let unum = team.as_ref().and(unum);
            ObjectName::Player {
                team,
                goalie: goalie && unum.is_some(),
                unum,
            }
        });
    let still = prop_oneof![
        landmark,
        line,
        Just(ObjectName::Ball),
        Just(ObjectName::CloseFlag),
        Just(ObjectName::CloseGoal),
        Just(ObjectName::CloseBall),
        Just(ObjectName::ClosePlayer),
    ];
    let non_player = (still, g6(), g6(), proptest::option::of((g6(), g6()))).prop_map(
        |(name, d, dir, change)| SeenObject {
            name,
            dist: Some(d),
            dir,
            change,
            body_head: None,
            point_dir: None,
            flags: ActionFlags::default(),
        },
    );
    let seen_player = (
        player,
        g6(),
        g6(),
        proptest::option::of(((g6(), g6()), (g6(), g6()))),
        proptest::option::of(g6()),
        flags(),
    )
        .prop_map(|(name, d, dir, full, point_dir, flags)| SeenObject {
            name,
            dist: Some(d),
            dir,
            change: full.map(|f| f.0),
            body_head: full.map(|f| f.1),
            point_dir,
            flags,
        });
    prop_oneof![non_player, seen_player]
}

fn global_object() -> impl Strategy<Value = GlobalObject> {
    prop_oneof![
        (side(), g6(), g6()).prop_map(|(side, x, y)| GlobalObject::Goal { side, pos: (x, y) }),
        (g6(), g6(), g6(), g6()).prop_map(|(a, b, c, d)| GlobalObject::Ball {
            pos: (a, b),
            vel: (c, d)
        }),
        (
            name(),
            1u8..=11,
            any::<bool>(),
            (g6(), g6(), g6(), g6()),
            (g6(), g6()),
            proptest::option::of(g6()),
            flags()
        )
            .prop_map(
                |(team, unum, goalie, (a, b, c, d), (body, neck), point_dir, flags)| {
                    GlobalObject::Player(GlobalPlayer {
                        team,
                        unum,
                        goalie,
                        pos: (a, b),
                        vel: (c, d),
                        body,
                        neck,
                        point_dir,
                        flags,
                    })
                }
            ),
    ]
}

fn sense_body() -> impl Strategy<Value = SenseBody> {
    (
        (
            0u32..10_000,
            any::<bool>(),
            0usize..3,
            g6(),
            g6(),
            g6(),
            (g6(), g6()),
            g6(),
        ),
        proptest::collection::vec(0u32..5000, 9),
        any::<bool>(),
        (0u32..10, 0u32..30, (g6(), g6()), 0u32..99),
        (proptest::option::of((side(), 1u8..=11)), 0u32..99),
        (0u32..20, 0u32..99),
        (any::<bool>(), any::<bool>(), any::<bool>()),
        (0u32..20, 0usize..3),
        proptest::option::of((g6(), g6())),
    )
        .prop_map(
            |(a, counts, has_cf, arm, focus, tackle, col, foul, fp)| SenseBody {
                time: a.0,
                view_quality: if a.1 {
                    ViewQuality::High
                } else {
                    ViewQuality::Low
                },
                view_width: [ViewWidth::Narrow, ViewWidth::Normal, ViewWidth::Wide][a.2],
                stamina: a.3,
                effort: a.4,
                capacity: a.5,
                speed: a.6,
                head_angle: a.7,
                kick: counts[0],
                dash: counts[1],
                turn: counts[2],
                say: counts[3],
                turn_neck: counts[4],
                catch: counts[5],
                r#move: counts[6],
                change_view: counts[7],
                change_focus: has_cf.then_some(counts[8]),
                arm: Arm {
                    movable: arm.0,
                    expires: arm.1,
                    target: arm.2,
                    count: arm.3,
                },
                focus: Focus {
                    target: focus.0,
                    count: focus.1,
                },
                tackle: Tackle {
                    expires: tackle.0,
                    count: tackle.1,
                },
                collision: Collision {
                    ball: col.0,
                    player: col.1,
                    post: col.2,
                },
                foul: Foul {
                    charged: foul.0,
                    card: [Card::None, Card::Yellow, Card::Red][foul.1],
                },
                focus_point: fp,
            },
        )
}

fn heard() -> impl Strategy<Value = Heard> {
    prop_oneof![
        referee().prop_map(Heard::Referee),
        text().prop_map(Heard::SelfSay),
        (g6(), 1u8..=11, text()).prop_map(|(dir, unum, msg)| Heard::Teammate { dir, unum, msg }),
        (1u8..=11).prop_map(|unum| Heard::TeammateShort { unum }),
        (g6(), text()).prop_map(|(dir, msg)| Heard::Opponent { dir, msg }),
        Just(Heard::OpponentShort),
        text().prop_map(Heard::Trainer),
        (
            side(),
            prop_oneof![
                text().prop_map(CoachMsg::Freeform),
                Just(CoachMsg::UnsupportedClang),
                (1u32..9000).prop_map(|t| CoachMsg::Clang(format!(
                    "(info ({t} (true) (do our {{2}} (pos (pt 0 0)))))"
                ))),
                text().prop_map(CoachMsg::Text),
            ]
        )
            .prop_map(|(side, msg)| Heard::OnlineCoach { side, msg }),
        (name(), 1u8..=11, any::<bool>(), text()).prop_map(|(team, unum, goalie, msg)| {
            Heard::Player {
                team,
                unum,
                goalie,
                msg,
            }
        }),
    ]
}

fn ok_reply() -> impl Strategy<Value = OkReply> {
    prop_oneof![
        Just(OkReply::SynchSee),
        Just(OkReply::GaussianSee),
        (0u32..20, 0u32..20).prop_map(|(min, max)| OkReply::Clang { min, max }),
        (-1i32..10).prop_map(OkReply::Compression),
        Just(OkReply::ChangeMode),
        (
            0u32..6000,
            prop_oneof![
                Just("in_field"),
                Just("goal_l"),
                Just("goal_r"),
                Just("out_of_field")
            ]
        )
            .prop_map(|(time, s)| OkReply::CheckBall {
                time,
                state: s.into()
            }),
        any::<bool>().prop_map(OkReply::Ear),
        any::<bool>().prop_map(OkReply::Eye),
        (0u32..6000, proptest::collection::vec(global_object(), 0..6))
            .prop_map(|(time, objects)| OkReply::Look(SeeGlobal { time, objects })),
        Just(OkReply::Move),
        Just(OkReply::Recover),
        Just(OkReply::Say),
        Just(OkReply::Start),
        Just(OkReply::Bye),
        (proptest::option::of(name()), proptest::option::of(name()))
            .prop_map(|(left, right)| OkReply::TeamNames { left, right }),
        (proptest::option::of(name()), 1u8..=11, 0i32..18).prop_map(|(team, unum, type_id)| {
            OkReply::ChangePlayerType {
                team,
                unum,
                type_id,
            }
        }),
        (0u32..32, 0u32..8).prop_map(|(x, y)| OkReply::TeamGraphic { x, y }),
    ]
}

fn server_message() -> impl Strategy<Value = ServerMessage> {
    prop_oneof![
        (side(), 1u8..=11, play_mode()).prop_map(|(side, unum, play_mode)| {
            ServerMessage::InitPlayer {
                side,
                unum,
                play_mode,
            }
        }),
        (side(), play_mode())
            .prop_map(|(side, play_mode)| ServerMessage::Reconnect { side, play_mode }),
        side().prop_map(|side| ServerMessage::InitCoach { side }),
        Just(ServerMessage::InitTrainer),
        (g6(), 0i32..100, any::<bool>(), name()).prop_map(|(d, h, b, s)| {
            let p = ServerParams {
                ball_decay: d,
                half_time: h,
                synch_mode: b,
                game_log_fixed_name: s.to_string(),
                ..ServerParams::default()
            };
            ServerMessage::ServerParam(Box::new(p))
        }),
        (g6(), 0i32..30).prop_map(|(d, n)| {
            let p = PlayerParams {
                player_decay_delta_max: d,
                player_types: n,
                ..PlayerParams::default()
            };
            ServerMessage::PlayerParam(Box::new(p))
        }),
        (0i32..18, g6(), g6()).prop_map(|(id, a, b)| {
            let mut t = PlayerType {
                id,
                ..Default::default()
            };
            t.traits.player_speed_max = a;
            t.traits.kickable_margin = b;
            ServerMessage::PlayerType(Box::new(t))
        }),
        (
            0u32..10_000,
            proptest::collection::vec(seen_object(), 0..60)
        )
            .prop_map(|(time, objects)| ServerMessage::See(See { time, objects })),
        sense_body().prop_map(|b| ServerMessage::SenseBody(Box::new(b))),
        (0u32..10_000, heard()).prop_map(|(time, heard)| ServerMessage::Hear { time, heard }),
        (0u32..10_000, referee())
            .prop_map(|(time, msg)| ServerMessage::HearRefereeTrainer { time, msg }),
        (
            0u32..10_000,
            proptest::collection::vec(global_object(), 0..25)
        )
            .prop_map(|(time, objects)| ServerMessage::SeeGlobal(SeeGlobal { time, objects })),
        (1u8..=11, proptest::option::of(0i32..18))
            .prop_map(|(unum, type_id)| ServerMessage::ChangePlayerType { unum, type_id }),
        Just(ServerMessage::Think),
        ok_reply().prop_map(ServerMessage::Ok),
        word().prop_map(|w| ServerMessage::Error(Code::new(&w))),
        word().prop_map(|w| ServerMessage::Warning(Code::new(&w))),
        (0u32..6000, 0u32..50, 0u32..50).prop_map(|(time, ours, theirs)| ServerMessage::Score {
            time,
            ours,
            theirs
        }),
        (name(), 1u8..=11, any::<bool>(), 0u32..20, 0u32..20).prop_map(
            |(team, unum, goalie, min, max)| ServerMessage::ClangVersion {
                team,
                unum,
                goalie,
                min,
                max,
            }
        ),
    ]
}

fn team_sel() -> impl Strategy<Value = TeamSel> {
    prop_oneof![
        Just(TeamSel::Our),
        Just(TeamSel::Opp),
        Just(TeamSel::Left),
        Just(TeamSel::Right),
        "[A-Z][A-Za-z0-9]{1,10}".prop_map(|n| TeamSel::Name(n.into())),
    ]
}

fn player_command() -> impl Strategy<Value = PlayerCommand> {
    prop_oneof![
        (
            name(),
            proptest::option::of((7u32..=19).prop_map(f64::from)),
            any::<bool>()
        )
            .prop_map(|(team, version, goalie)| PlayerCommand::Init {
                team,
                version,
                goalie
            }),
        (name(), 1u8..=11).prop_map(|(team, unum)| PlayerCommand::Reconnect { team, unum }),
        Just(PlayerCommand::Bye),
        (anyf(), proptest::option::of(anyf()))
            .prop_map(|(power, dir)| PlayerCommand::Dash { power, dir }),
        (anyf(), anyf(), anyf(), anyf()).prop_map(|(a, b, c, d)| PlayerCommand::DashLegs {
            left: Leg { power: a, dir: b },
            right: Leg { power: c, dir: d }
        }),
        anyf().prop_map(|moment| PlayerCommand::Turn { moment }),
        anyf().prop_map(|angle| PlayerCommand::TurnNeck { angle }),
        (anyf(), anyf()).prop_map(|(power, dir)| PlayerCommand::Kick { power, dir }),
        (anyf(), anyf()).prop_map(|(power, dir)| PlayerCommand::LongKick { power, dir }),
        (anyf(), proptest::option::of(any::<bool>()))
            .prop_map(|(power_or_dir, foul)| PlayerCommand::Tackle { power_or_dir, foul }),
        anyf().prop_map(|dir| PlayerCommand::Catch { dir }),
        (anyf(), anyf()).prop_map(|(x, y)| PlayerCommand::Move { x, y }),
        text().prop_map(|msg| PlayerCommand::Say {
            msg,
            form: SayForm::Quoted
        }),
        word().prop_map(|msg| PlayerCommand::Say {
            msg,
            form: SayForm::Bare
        }),
        (0usize..3, proptest::option::of(any::<bool>())).prop_map(|(w, q)| {
            PlayerCommand::ChangeView {
                width: [ViewWidth::Narrow, ViewWidth::Normal, ViewWidth::Wide][w],
                quality: q.map(|h| {
                    if h {
                        ViewQuality::High
                    } else {
                        ViewQuality::Low
                    }
                }),
            }
        }),
        (anyf(), anyf()).prop_map(|(dist, dir)| PlayerCommand::ChangeFocus { dist, dir }),
        proptest::option::of((team_sel(), -5i64..20)).prop_map(PlayerCommand::AttentionTo),
        proptest::option::of((anyf(), anyf())).prop_map(PlayerCommand::PointTo),
        (
            any::<bool>(),
            proptest::option::of(team_sel()),
            proptest::option::of(any::<bool>())
        )
            .prop_map(|(on, team, m)| {
                PlayerCommand::Ear {
                    on,
                    team,
                    mode: m.map(|p| {
                        if p {
                            EarMode::Partial
                        } else {
                            EarMode::Complete
                        }
                    }),
                }
            }),
        Just(PlayerCommand::SenseBody),
        Just(PlayerCommand::Score),
        Just(PlayerCommand::SynchSee),
        Just(PlayerCommand::GaussianSee),
        (0i64..20, 0i64..20).prop_map(|(min, max)| PlayerCommand::Clang { min, max }),
        (-1i64..10).prop_map(PlayerCommand::Compression),
        Just(PlayerCommand::Done),
    ]
}

fn trainer_command() -> impl Strategy<Value = TrainerCommand> {
    let object = prop_oneof![
        Just(MoveObject::Ball),
        (name(), 1u8..=11).prop_map(|(team, unum)| MoveObject::Player { team, unum })
    ];
    prop_oneof![
        proptest::option::of((7u32..=19).prop_map(f64::from))
            .prop_map(|version| TrainerCommand::Init { version }),
        (
            object,
            anyf(),
            anyf(),
            proptest::option::of((anyf(), proptest::option::of((anyf(), anyf()))))
        )
            .prop_map(|(object, x, y, rest)| TrainerCommand::Move(TrainerMove {
                object,
                x,
                y,
                dir: rest.map(|r| r.0),
                vel: rest.and_then(|r| r.1),
            })),
        play_mode().prop_map(TrainerCommand::ChangeMode),
        Just(TrainerCommand::Start),
        Just(TrainerCommand::Recover),
        Just(TrainerCommand::Look),
        Just(TrainerCommand::TeamNames),
        Just(TrainerCommand::CheckBall),
        any::<bool>().prop_map(TrainerCommand::Ear),
        any::<bool>().prop_map(TrainerCommand::Eye),
        word().prop_map(TrainerCommand::Say),
        (name(), 1u8..=11, 0i32..18).prop_map(|(team, unum, type_id)| {
            TrainerCommand::ChangePlayerType {
                team,
                unum,
                type_id,
            }
        }),
        (-1i64..10).prop_map(TrainerCommand::Compression),
        Just(TrainerCommand::Done),
        Just(TrainerCommand::Bye),
    ]
}

fn coach_command() -> impl Strategy<Value = CoachCommand> {
    prop_oneof![
        (
            name(),
            proptest::option::of((7u32..=19).prop_map(f64::from))
        )
            .prop_map(|(team, version)| CoachCommand::Init { team, version }),
        Just(CoachCommand::Look),
        Just(CoachCommand::TeamNames),
        any::<bool>().prop_map(CoachCommand::Eye),
        text().prop_map(|t| CoachCommand::Say(CoachSay::Freeform(t))),
        (1u32..9000, 1u8..=11).prop_map(|(t, u)| CoachCommand::Say(CoachSay::Clang(format!(
            "(advice ({t} (true) (do our {{{u}}} (mark {{1}}))))"
        )))),
        (1u8..=11, 0i32..18)
            .prop_map(|(unum, type_id)| CoachCommand::ChangePlayerType { unum, type_id }),
        proptest::collection::vec((1u8..=11, 0i32..18), 0..5)
            .prop_map(CoachCommand::ChangePlayerTypes),
        (0u32..32, 0u32..8, proptest::collection::vec(text(), 0..4))
            .prop_map(|(x, y, xpm)| CoachCommand::TeamGraphic { x, y, xpm }),
        (-1i64..10).prop_map(CoachCommand::Compression),
        Just(CoachCommand::Done),
        Just(CoachCommand::Bye),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn server_messages_round_trip(m in server_message()) {
        let bytes = m.to_bytes();
        let back = ServerMessage::decode(&bytes).map_err(|e| TestCaseError::fail(format!("{e} in {}", String::from_utf8_lossy(&bytes))))?;
        prop_assert!(back.warnings.is_empty());
        prop_assert_eq!(back.message, m);
    }

    #[test]
    fn player_commands_round_trip(cmds in proptest::collection::vec(player_command(), 1..4)) {
        let mut bytes = Vec::new();
        for c in &cmds { c.encode(&mut bytes); }
        let back = PlayerCommand::decode_all(&bytes).map_err(|e| TestCaseError::fail(format!("{e} in {}", String::from_utf8_lossy(&bytes))))?;
        prop_assert_eq!(back.message, cmds);
    }

    #[test]
    fn trainer_commands_round_trip(c in trainer_command()) {
        let bytes = c.to_bytes();
        let back = TrainerCommand::decode_all(&bytes).map_err(|e| TestCaseError::fail(format!("{e} in {}", String::from_utf8_lossy(&bytes))))?;
        prop_assert_eq!(back.message, vec![c]);
    }

    #[test]
    fn coach_commands_round_trip(c in coach_command()) {
        let bytes = c.to_bytes();
        let back = CoachCommand::decode_all(&bytes).map_err(|e| TestCaseError::fail(format!("{e} in {}", String::from_utf8_lossy(&bytes))))?;
        prop_assert_eq!(back.message, vec![c]);
    }
}
