//! The simulation core's step with 22 players and the ball (`cargo bench -p
//! lockerroom-server --bench step`). rcssserver's noise is on (the default
//! `player_rand`/`ball_rand`/`kick_rand`), the game in play_on.

use bridge::command::Leg;
use bridge::types::PlayMode;
use bridge::{PlayerCommand, TrainerCommand};
use rand_chacha::rand_core::{Rng, SeedableRng};
use server::sim::{Params, PlayerId, SimRng, World};

fn main() {
    divan::main();
}

/// A world with two full teams, kicked off and in play.
fn full_world(rng: &mut SimRng) -> (World, Vec<PlayerId>) {
    let mut world = World::new(Params::default(), rng);
    let mut ids = Vec::new();
    for team in ["Alpha", "Beta"] {
        for i in 0..11 {
            ids.push(world.add_player(team, 19.0, i == 0).expect("joins"));
        }
    }
    for (k, &id) in ids.iter().enumerate() {
        let x = -5.0 - 4.0 * (k % 11) as f64;
        let y = -20.0 + 4.0 * (k % 11) as f64;
        world.apply_player_command(id, &PlayerCommand::Move { x, y }, rng);
    }
    world.apply_trainer_command(&TrainerCommand::Start);
    world.apply_trainer_command(&TrainerCommand::ChangeMode(PlayMode::PlayOn));
    world.drain_events();
    (world, ids)
}

/// One cycle without commands: movement, collisions, referees, stamina.
#[divan::bench]
fn step_idle(bencher: divan::Bencher) {
    let mut rng = SimRng::seed_from_u64(7);
    let (mut world, _) = full_world(&mut rng);
    bencher.bench_local(|| {
        divan::black_box(world.step(&mut rng));
    });
}

/// One cycle in which all 22 players dash (a third of them bipedally) or turn, then
/// the step.
#[divan::bench]
fn step_22_players_dashing(bencher: divan::Bencher) {
    let mut rng = SimRng::seed_from_u64(8);
    let (mut world, ids) = full_world(&mut rng);
    let mut cmd_rng = SimRng::seed_from_u64(9);
    bencher.bench_local(|| {
        for (k, &id) in ids.iter().enumerate() {
            let r = cmd_rng.next_u32();
            let cmd = match (k + r as usize) % 3 {
                0 => PlayerCommand::Dash {
                    power: f64::from(r % 100),
                    dir: Some(f64::from(r % 360) - 180.0),
                },
                1 => PlayerCommand::DashLegs {
                    left: Leg {
                        power: 100.0,
                        dir: 0.0,
                    },
                    right: Leg {
                        power: f64::from(r % 100),
                        dir: 0.0,
                    },
                },
                _ => PlayerCommand::Turn {
                    moment: f64::from(r % 360) - 180.0,
                },
            };
            world.apply_player_command(id, &cmd, &mut rng);
        }
        divan::black_box(world.step(&mut rng));
    });
}
