//! Determinism: the same seed and the same commands give the same game bit for bit, and
//! a snapshot (a clone of the world and of the RNG) continues identically.

use std::hash::{DefaultHasher, Hash, Hasher};

use bridge::command::Leg;
use bridge::{PlayerCommand, TrainerCommand};
use rand_chacha::rand_core::{Rng, SeedableRng};
use server::sim::{Params, PlayerId, SimRng, World};

/// Two full teams with rcssserver's default parameters (all noise on).
fn setup(seed: u64) -> (World, SimRng, Vec<PlayerId>) {
    let mut rng = SimRng::seed_from_u64(seed);
    let mut world = World::new(Params::default(), &mut rng);
    let mut ids = Vec::new();
    for team in ["Alpha", "Beta"] {
        for i in 0..11 {
            ids.push(world.add_player(team, 19.0, i == 0).unwrap());
        }
    }
    for (k, &id) in ids.iter().enumerate() {
        let x = -3.0 - 4.5 * (k % 11) as f64;
        let y = -25.0 + 5.0 * (k % 11) as f64;
        world.apply_player_command(id, &PlayerCommand::Move { x, y }, &mut rng);
    }
    world.apply_trainer_command(&TrainerCommand::Start);
    (world, rng, ids)
}

/// Random commands for one cycle, from their own generator (so both runs get the same).
fn commands(cmd_rng: &mut SimRng, n: usize) -> Vec<(usize, PlayerCommand)> {
    let mut v = Vec::new();
    for k in 0..n {
        let r = cmd_rng.next_u64();
        let a = (r >> 8) as u32 % 360;
        let c = match r % 7 {
            0 | 1 => PlayerCommand::Dash {
                power: f64::from((r >> 20) as u32 % 101),
                dir: Some(f64::from(a) - 180.0),
            },
            2 => PlayerCommand::DashLegs {
                left: Leg {
                    power: 100.0,
                    dir: 0.0,
                },
                right: Leg {
                    power: f64::from(a % 100),
                    dir: 10.0,
                },
            },
            3 => PlayerCommand::Turn {
                moment: f64::from(a) - 180.0,
            },
            4 => PlayerCommand::Kick {
                power: 100.0,
                dir: f64::from(a) - 180.0,
            },
            5 => PlayerCommand::Tackle {
                power_or_dir: f64::from(a) - 180.0,
                foul: Some(r & 0x100 != 0),
            },
            _ => PlayerCommand::Catch {
                dir: f64::from(a % 180) - 90.0,
            },
        };
        v.push((k, c));
        if r & 0x200 != 0 {
            v.push((
                k,
                PlayerCommand::TurnNeck {
                    angle: f64::from(a % 180) - 90.0,
                },
            ));
        }
    }
    v
}

fn state_hash(w: &World) -> u64 {
    let mut h = DefaultHasher::new();
    w.time().hash(&mut h);
    w.stoppage_time().hash(&mut h);
    w.play_mode().as_str().hash(&mut h);
    for p in w.players() {
        for v in [
            p.pos().x,
            p.pos().y,
            p.vel().x,
            p.vel().y,
            p.body,
            p.neck,
            p.stamina,
            p.effort,
            p.recovery,
            p.capacity,
        ] {
            v.to_bits().hash(&mut h);
        }
        p.state.hash(&mut h);
    }
    for v in [
        w.ball().pos().x,
        w.ball().pos().y,
        w.ball().vel().x,
        w.ball().vel().y,
    ] {
        v.to_bits().hash(&mut h);
    }
    h.finish()
}

fn run(seed: u64, cycles: usize) -> (Vec<u64>, Vec<World>) {
    let (mut world, mut rng, ids) = setup(seed);
    let mut cmd_rng = SimRng::seed_from_u64(seed ^ 0xdead_beef);
    let mut hashes = Vec::new();
    let mut states = Vec::new();
    for i in 0..cycles {
        if i % 40 == 0 {
            // the trainer brings the ball to somebody now and then
            let p = world.player(ids[(i / 40) % ids.len()]).unwrap().pos();
            world.apply_trainer_command(&TrainerCommand::Move(bridge::coach::TrainerMove {
                object: bridge::coach::MoveObject::Ball,
                x: p.x + 0.5,
                y: p.y,
                dir: Some(0.0),
                vel: Some((0.3, -0.2)),
            }));
        }
        for (k, c) in commands(&mut cmd_rng, ids.len()) {
            world.apply_player_command(ids[k], &c, &mut rng);
        }
        world.step(&mut rng);
        hashes.push(state_hash(&world));
        states.push(world.clone());
    }
    (hashes, states)
}

#[test]
fn same_seed_same_game_bit_for_bit() {
    let (h1, s1) = run(42, 600);
    let (h2, s2) = run(42, 600);
    for (i, (a, b)) in s1.iter().zip(&s2).enumerate() {
        assert!(a == b, "the runs differ at cycle {i}");
    }
    assert_eq!(h1, h2);
    // the game did happen: the ball moved and play modes changed
    assert!(s1.iter().any(|w| w.ball().vel().r() > 0.5));
    assert!(s1.iter().any(|w| w.play_mode() != s1[0].play_mode()));
    // and another seed gives another game
    let (h3, _) = run(43, 600);
    assert_ne!(h1.last(), h3.last());
}

#[test]
fn a_snapshot_continues_identically() {
    let (mut world, mut rng, ids) = setup(7);
    let mut cmd_rng = SimRng::seed_from_u64(99);
    for _ in 0..300 {
        for (k, c) in commands(&mut cmd_rng, ids.len()) {
            world.apply_player_command(ids[k], &c, &mut rng);
        }
        world.step(&mut rng);
    }
    let (mut w2, mut r2, mut c2) = (world.clone(), rng.clone(), cmd_rng.clone());
    for i in 0..300 {
        let cmds = commands(&mut cmd_rng, ids.len());
        let cmds2 = commands(&mut c2, ids.len());
        for (k, c) in cmds {
            world.apply_player_command(ids[k], &c, &mut rng);
        }
        for (k, c) in cmds2 {
            w2.apply_player_command(ids[k], &c, &mut r2);
        }
        let e1 = world.step(&mut rng);
        let e2 = w2.step(&mut r2);
        assert_eq!(e1, e2, "events differ at cycle {i}");
        assert!(world == w2, "the snapshot diverged at cycle {i}");
    }
    assert_eq!(state_hash(&world), state_hash(&w2));
}

#[test]
fn nonsense_numbers_are_clamped_not_fatal() {
    let (mut world, mut rng, ids) = setup(5);
    for c in [
        PlayerCommand::Dash {
            power: 1e300,
            dir: Some(-1e300),
        },
        PlayerCommand::Turn {
            moment: f64::INFINITY,
        },
        PlayerCommand::Kick {
            power: f64::NAN,
            dir: f64::NAN,
        },
        PlayerCommand::Tackle {
            power_or_dir: f64::NEG_INFINITY,
            foul: None,
        },
        PlayerCommand::TurnNeck { angle: f64::NAN },
        PlayerCommand::Move {
            x: f64::NAN,
            y: 1e308,
        },
        PlayerCommand::ChangeFocus {
            dist: f64::NAN,
            dir: 1e300,
        },
        PlayerCommand::PointTo(Some((f64::INFINITY, 3.0))),
        PlayerCommand::DashLegs {
            left: Leg {
                power: f64::NAN,
                dir: f64::NAN,
            },
            right: Leg {
                power: 1e300,
                dir: 1e300,
            },
        },
    ] {
        for &id in &ids {
            world.apply_player_command(id, &c, &mut rng);
        }
        world.step(&mut rng);
        for p in world.players() {
            assert!(
                p.pos().is_finite() && p.vel().is_finite(),
                "{c:?}: {:?}",
                p.pos()
            );
            assert!(p.body.is_finite() && p.neck.is_finite() && p.stamina.is_finite());
        }
        assert!(world.ball().pos().is_finite() && world.ball().vel().is_finite());
    }
}

#[test]
fn a_whole_auto_mode_match_runs_to_the_end() {
    // two halves, extra time and penalties if drawn: it must end (or keep shooting
    // penalties) without the core stalling in a stoppage
    let mut params = Params::default();
    params.server.auto_mode = true;
    params.server.half_time = 30; // 300 cycles
    params.server.extra_half_time = 10; // 100 cycles
    let mut rng = SimRng::seed_from_u64(11);
    let mut world = World::new(params, &mut rng);
    let mut ids = Vec::new();
    for team in ["Alpha", "Beta"] {
        for i in 0..11 {
            ids.push(world.add_player(team, 19.0, i == 0).unwrap());
        }
    }
    let mut cmd_rng = SimRng::seed_from_u64(12);
    let mut modes = std::collections::BTreeSet::new();
    let mut game_over = false;
    for _ in 0..4000 {
        for (k, c) in commands(&mut cmd_rng, ids.len()) {
            world.apply_player_command(ids[k], &c, &mut rng);
        }
        let events = world.step(&mut rng);
        game_over |= events
            .iter()
            .any(|e| matches!(e, server::sim::Event::GameOver));
        modes.insert(world.play_mode().as_str());
    }
    assert!(
        modes.contains("play_on") && modes.contains("kick_off_l") && modes.contains("kick_off_r"),
        "{modes:?}"
    );
    assert!(world.time() >= 600, "{}", world.time());
    assert!(
        game_over || modes.iter().any(|m| m.starts_with("penalty_")),
        "{modes:?} at {}",
        world.time()
    );
}
