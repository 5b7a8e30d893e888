//! No input makes the core panic or poison its state: arbitrary commands (any numbers,
//! NaN and infinities included) from players, trainer and coaches, for many cycles.

use bridge::coach::{MoveObject, TrainerMove};
use bridge::command::Leg;
use bridge::types::{PlayMode, Side};
use bridge::{CoachCommand, PlayerCommand, TrainerCommand};
use proptest::prelude::*;
use rand_chacha::rand_core::SeedableRng;
use server::sim::{Params, PlayerId, SimRng, World};

fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        -200.0f64..200.0,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
        Just(-1e300),
        Just(0.0),
    ]
}

fn player_cmd() -> impl Strategy<Value = PlayerCommand> {
    prop_oneof![
        (num(), proptest::option::of(num()))
            .prop_map(|(power, dir)| PlayerCommand::Dash { power, dir }),
        (num(), num(), num(), num()).prop_map(|(a, b, c, d)| PlayerCommand::DashLegs {
            left: Leg { power: a, dir: b },
            right: Leg { power: c, dir: d },
        }),
        num().prop_map(|moment| PlayerCommand::Turn { moment }),
        num().prop_map(|angle| PlayerCommand::TurnNeck { angle }),
        (num(), num()).prop_map(|(power, dir)| PlayerCommand::Kick { power, dir }),
        (num(), proptest::option::of(any::<bool>()))
            .prop_map(|(power_or_dir, foul)| PlayerCommand::Tackle { power_or_dir, foul }),
        num().prop_map(|dir| PlayerCommand::Catch { dir }),
        (num(), num()).prop_map(|(x, y)| PlayerCommand::Move { x, y }),
        (num(), num()).prop_map(|(dist, dir)| PlayerCommand::ChangeFocus { dist, dir }),
        proptest::option::of((num(), num())).prop_map(PlayerCommand::PointTo),
        Just(PlayerCommand::SynchSee),
        Just(PlayerCommand::Bye),
    ]
}

fn trainer_cmd() -> impl Strategy<Value = TrainerCommand> {
    let modes = PlayMode::ALL.to_vec();
    prop_oneof![
        (
            num(),
            num(),
            proptest::option::of(num()),
            proptest::option::of((num(), num())),
            any::<bool>(),
            0u8..14
        )
            .prop_map(
                |(x, y, dir, vel, ball, unum)| TrainerCommand::Move(TrainerMove {
                    object: if ball {
                        MoveObject::Ball
                    } else {
                        MoveObject::Player {
                            team: "A".into(),
                            unum,
                        }
                    },
                    x,
                    y,
                    dir,
                    vel,
                })
            ),
        proptest::sample::select(modes).prop_map(TrainerCommand::ChangeMode),
        Just(TrainerCommand::Start),
        Just(TrainerCommand::Recover),
        (0u8..14, -2i32..20).prop_map(|(unum, type_id)| TrainerCommand::ChangePlayerType {
            team: "B".into(),
            unum,
            type_id,
        }),
    ]
}

#[derive(Debug, Clone)]
enum Op {
    Player(usize, PlayerCommand),
    Trainer(TrainerCommand),
    Coach(bool, u8, i32),
    Step,
    Rejoin(bool),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (0usize..6, player_cmd()).prop_map(|(i, c)| Op::Player(i, c)),
        1 => trainer_cmd().prop_map(Op::Trainer),
        1 => (any::<bool>(), 0u8..14, -2i32..20).prop_map(|(l, u, t)| Op::Coach(l, u, t)),
        4 => Just(Op::Step),
        1 => any::<bool>().prop_map(Op::Rejoin),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn any_input_keeps_the_world_sound(ops in proptest::collection::vec(op(), 1..300), seed in any::<u64>()) {
        let mut rng = SimRng::seed_from_u64(seed);
        let mut world = World::new(Params::default(), &mut rng);
        let mut ids: Vec<PlayerId> = Vec::new();
        for (team, goalie) in [("A", true), ("A", false), ("A", false), ("B", true), ("B", false), ("B", false)] {
            ids.push(world.add_player(team, 19.0, goalie).unwrap());
        }
        for op in ops {
            match op {
                Op::Player(i, c) => {
                    world.apply_player_command(ids[i], &c, &mut rng);
                }
                Op::Trainer(c) => {
                    world.apply_trainer_command(&c);
                }
                Op::Coach(left, unum, type_id) => {
                    let side = if left { Side::Left } else { Side::Right };
                    world.apply_coach_command(side, &CoachCommand::ChangePlayerType { unum, type_id });
                    world.apply_coach_command(side, &CoachCommand::ChangePlayerTypes(vec![(unum, type_id), (2, 1)]));
                }
                Op::Step => {
                    world.step(&mut rng);
                }
                Op::Rejoin(left) => {
                    let _ = world.reconnect_player(if left { "A" } else { "B" }, 2);
                }
            }
            // invalid ids are ignored, not a panic
            world.apply_player_command(PlayerId(200), &PlayerCommand::Turn { moment: 1.0 }, &mut rng);
            world.disconnect_player(PlayerId(99));
        }
        for p in world.players() {
            prop_assert!(p.stamina.is_finite() && p.effort.is_finite() && p.recovery.is_finite());
            prop_assert!(p.body.is_finite() && p.neck.is_finite());
            prop_assert!(p.pos().is_finite() && p.vel().is_finite(), "{:?}", p.pos());
        }
        prop_assert!(world.ball().pos().is_finite() && world.ball().vel().is_finite());
    }
}
