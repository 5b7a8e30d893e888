//! Unit tests of the physics skills against rcssserver's numbers: dash (plain, with
//! direction, backwards, bipedal, exhausted), kick power by distance and angle, turn
//! inertia, tackle probability and power, the goalie's catch, collisions, posts.

use bridge::coach::{MoveObject, TrainerMove};
use bridge::command::Leg;
use bridge::params::PlayerParams;
use bridge::server_msg::ServerMessage;
use bridge::types::{PlayMode, RefereeMsg, Side};
use bridge::{PlayerCommand, ServerParams, TrainerCommand};
use rand_chacha::rand_core::SeedableRng;
use server::sim::object::state;
use server::sim::{Event, Params, PlayerId, SimRng, Vec2, World};

/// rcssserver's defaults with every noise off (as in the physics traces).
fn quiet() -> Params {
    let sp = ServerParams {
        player_rand: 0.0,
        ball_rand: 0.0,
        kick_rand: 0.0,
        wind_none: true,
        ..ServerParams::default()
    };
    let pp = PlayerParams {
        random_seed: 19,
        allow_mult_default_type: true,
        ..PlayerParams::default()
    };
    Params::new(sp, pp).unwrap()
}

struct Game {
    world: World,
    rng: SimRng,
    left: Vec<PlayerId>,
}

/// `n_left` players of "Alpha" (the first a goalie if `goalie`), `n_right` of "Beta",
/// kicked off and in play_on.
fn game(params: Params, n_left: usize, n_right: usize, goalie: bool) -> Game {
    let mut rng = SimRng::seed_from_u64(1);
    let mut world = World::new(params, &mut rng);
    let left = (0..n_left)
        .map(|i| world.add_player("Alpha", 19.0, goalie && i == 0).unwrap())
        .collect();
    for i in 0..n_right {
        world.add_player("Beta", 19.0, goalie && i == 0).unwrap();
    }
    world.apply_trainer_command(&TrainerCommand::Start);
    world.step(&mut rng);
    world.apply_trainer_command(&TrainerCommand::ChangeMode(PlayMode::PlayOn));
    world.drain_events();
    Game { world, rng, left }
}

impl Game {
    fn place(&mut self, id: PlayerId, x: f64, y: f64, dir: f64, vel: (f64, f64)) {
        let p = self.world.player(id).unwrap();
        let team = self.world.team_name(p.side).unwrap().into();
        let unum = p.unum;
        self.world
            .apply_trainer_command(&TrainerCommand::Move(TrainerMove {
                object: MoveObject::Player { team, unum },
                x,
                y,
                dir: Some(dir),
                vel: Some(vel),
            }));
    }
    fn ball(&mut self, x: f64, y: f64, vel: (f64, f64)) {
        self.world
            .apply_trainer_command(&TrainerCommand::Move(TrainerMove {
                object: MoveObject::Ball,
                x,
                y,
                dir: Some(0.0),
                vel: Some(vel),
            }));
    }
    fn cmd(&mut self, id: PlayerId, c: PlayerCommand) -> server::sim::CommandResult {
        self.world.apply_player_command(id, &c, &mut self.rng)
    }
    fn step(&mut self) -> Vec<Event> {
        self.world.step(&mut self.rng)
    }
    fn p(&self, id: PlayerId) -> &server::sim::Player {
        self.world.player(id).unwrap()
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn dash_on_a_fresh_player_gives_rcssserver_numbers() {
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    g.place(a, -45.0, -20.0, 0.0, (0.0, 0.0));
    // dash.txt: -45 -> -44.4 (vel 0.24), -43.56 (0.336), -42.624 (0.3744)
    for (x, vx) in [(-44.4, 0.24), (-43.56, 0.336), (-42.624, 0.3744)] {
        assert!(
            g.cmd(
                a,
                PlayerCommand::Dash {
                    power: 100.0,
                    dir: None
                }
            )
            .executed
        );
        g.step();
        assert!(close(g.p(a).pos().x, x, 1e-9), "{:?}", g.p(a).pos());
        assert!(close(g.p(a).vel().x, vx, 1e-9));
        assert_eq!(g.p(a).pos().y, -20.0);
    }
    // 8000 - 100 + 45 each cycle, effort stays 1
    assert!(close(g.p(a).stamina, 8000.0 - 3.0 * 55.0, 1e-9));
    assert_eq!(g.p(a).effort, 1.0);
    assert_eq!(g.p(a).counters.dash, 3);
    // one body command per cycle: the second dash is ignored
    assert!(
        g.cmd(
            a,
            PlayerCommand::Dash {
                power: 100.0,
                dir: None
            }
        )
        .executed
    );
    assert!(
        !g.cmd(
            a,
            PlayerCommand::Dash {
                power: 100.0,
                dir: None
            }
        )
        .executed
    );
}

#[test]
fn dash_direction_back_and_negative_power() {
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    // side dash: side_dash_rate 0.4 -> accel 0.24 to the left of the body (y+)
    g.place(a, -40.0, -30.0, 0.0, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Dash {
            power: 100.0,
            dir: Some(90.0),
        },
    );
    g.step();
    assert!(
        close(g.p(a).pos().y, -30.0 + 0.24, 1e-9),
        "{:?}",
        g.p(a).pos()
    );
    assert!(close(g.p(a).vel().y, 0.096, 1e-12));
    // backwards (dir 180): back_dash_rate 0.7
    g.place(a, 45.0, 20.0, 0.0, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Dash {
            power: 100.0,
            dir: Some(180.0),
        },
    );
    g.step();
    assert!(
        close(g.p(a).pos().x, 45.0 - 0.42, 1e-9),
        "{:?}",
        g.p(a).pos()
    );
    // (dash -100): min_dash_power is 0 in 19.0.0, so no effect, no stamina, but counted
    g.world.apply_trainer_command(&TrainerCommand::Recover);
    g.place(a, 45.0, 10.0, 0.0, (0.0, 0.0));
    let before = g.p(a).counters.dash;
    g.cmd(
        a,
        PlayerCommand::Dash {
            power: -100.0,
            dir: None,
        },
    );
    g.step();
    assert_eq!(g.p(a).pos(), Vec2::new(45.0, 10.0));
    assert_eq!(g.p(a).stamina, 8000.0);
    assert_eq!(g.p(a).counters.dash, before + 1);
    // dash 100 at -45: rate 0.4 + 0.6 * 0.5 = 0.7
    g.place(a, -40.0, 30.0, 0.0, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Dash {
            power: 100.0,
            dir: Some(-45.0),
        },
    );
    g.step();
    let v = g.p(a).vel() / 0.4;
    assert!(close(v.r(), 0.42, 1e-12) && close(v.th(), -std::f64::consts::FRAC_PI_4, 1e-12));
}

#[test]
fn bipedal_dash_turns_by_the_leg_difference() {
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    g.ball(50.0, 30.0, (0.0, 0.0));
    g.place(a, 0.0, 0.0, 0.0, (0.0, 0.0));
    let legs = PlayerCommand::DashLegs {
        left: Leg {
            power: 100.0,
            dir: 0.0,
        },
        right: Leg {
            power: 50.0,
            dir: 0.0,
        },
    };
    g.cmd(a, legs.clone());
    g.step();
    // mean of the legs (0.6 + 0.3) / 2 along the old body; the body turns by
    // (0.6 - 0.3) / (2 * 0.3) = 0.5 rad = 28.648 deg; stamina 8000 - 75 + 45.
    assert!(close(g.p(a).pos().x, 0.45, 1e-12));
    assert!(close(g.p(a).vel().x, 0.18, 1e-12));
    assert!(close(g.p(a).body, 0.5, 1e-12));
    assert!(close(g.p(a).stamina, 7970.0, 1e-9));
    // dash.txt cycle 390: (1.02491, 0.215741), body 57.296
    g.cmd(a, legs);
    g.step();
    assert!(close(g.p(a).pos().x, 1.02491, 5e-6) && close(g.p(a).pos().y, 0.215741, 5e-7));
    assert!(close(g.p(a).body.to_degrees(), 57.296, 5e-4));
}

#[test]
fn an_exhausted_plain_dash_turns_the_player() {
    // dash.txt cycle 600: stamina 49.86, effort 0.785, recovery 0.914; rcssserver
    // 19.0.0 gives the right leg more of the last stamina and the body turns -0.031 deg.
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    g.place(a, -7.3772, -25.0, 0.0, (0.3173, 0.0));
    {
        let p = g.world.player_mut(a).unwrap();
        p.stamina = 49.86;
        p.effort = 0.785;
        p.recovery = 0.914;
    }
    g.cmd(
        a,
        PlayerCommand::Dash {
            power: 100.0,
            dir: None,
        },
    );
    g.step();
    let p = g.p(a);
    assert!(
        close(p.body.to_degrees(), -0.031, 5e-4),
        "{}",
        p.body.to_degrees()
    );
    assert!(close(p.recovery, 0.912, 1e-12));
    assert!(close(p.stamina, 0.912 * 45.0, 1e-9), "{}", p.stamina);
    assert!(close(p.effort, 0.78, 1e-12));
}

#[test]
fn kick_power_falls_with_distance_and_angle() {
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    // edge gap 0.2 straight ahead: 100 * 0.027 * (1 - 0.25 * 0.2 / 0.7)
    g.place(a, -20.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(-20.0 + 0.585, 0.0, (0.0, 0.0));
    assert!(
        g.cmd(
            a,
            PlayerCommand::Kick {
                power: 100.0,
                dir: 0.0
            }
        )
        .executed
    );
    assert!(g.p(a).flags().kick);
    g.step();
    let eff = 2.7 * (1.0 - 0.25 * 0.2 / 0.7);
    assert!(close(g.world.ball().pos().x, -20.0 + 0.585 + eff, 1e-9));
    assert!(close(g.world.ball().vel().x, eff * 0.94, 1e-9));
    assert_eq!(g.p(a).counters.kick, 1);
    // the k flag lasts one cycle
    assert!(g.p(a).flags().kick);
    g.step();
    assert!(!g.p(a).flags().kick);

    // the same gap at 90 degrees: another 0.25 * (pi/2) / pi off
    g.place(a, -20.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(-20.0, 0.585, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Kick {
            power: 100.0,
            dir: 90.0,
        },
    );
    g.step();
    let eff90 = 2.7 * (1.0 - 0.125 - 0.25 * 0.2 / 0.7);
    assert!(
        close(g.world.ball().vel().y, eff90 * 0.94, 1e-9),
        "{:?}",
        g.world.ball().vel()
    );

    // out of reach (centre distance 1.2 > 1.085): nothing moves, not counted
    g.place(a, -20.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(-18.8, 0.0, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Kick {
            power: 100.0,
            dir: 0.0,
        },
    );
    g.step();
    assert_eq!(g.world.ball().pos(), Vec2::new(-18.8, 0.0));
    assert_eq!(g.p(a).counters.kick, 2);

    // a kick onto a moving ball is clamped to ball_speed_max (3), then decays: 2.82
    g.place(a, -20.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(-19.4, 0.0, (0.8, 0.0));
    g.cmd(
        a,
        PlayerCommand::Kick {
            power: 100.0,
            dir: 0.0,
        },
    );
    g.step();
    assert!(
        close(g.world.ball().vel().x, 2.82, 1e-9),
        "{:?}",
        g.world.ball().vel()
    );
}

#[test]
fn turn_moment_falls_with_speed() {
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    g.place(a, -20.0, 0.0, 0.0, (0.0, 0.0));
    g.cmd(a, PlayerCommand::Turn { moment: 90.0 });
    g.step();
    assert!(close(g.p(a).body.to_degrees(), 90.0, 1e-9));
    // moment / (1 + inertia_moment * speed): 180 / (1 + 5 * 1) = 30
    g.place(a, -20.0, 0.0, 0.0, (1.0, 0.0));
    g.cmd(a, PlayerCommand::Turn { moment: 180.0 });
    g.step();
    assert!(close(g.p(a).body.to_degrees(), 30.0, 1e-9));
    // 90 / (1 + 5 * 0.6) = 22.5
    g.place(a, -20.0, 0.0, 0.0, (0.6, 0.0));
    g.cmd(a, PlayerCommand::Turn { moment: 90.0 });
    g.step();
    assert!(close(g.p(a).body.to_degrees(), 22.5, 1e-9));
    // clamped to maxmoment
    g.place(a, -20.0, 0.0, 0.0, (0.0, 0.0));
    g.cmd(a, PlayerCommand::Turn { moment: 1e3 });
    g.step();
    assert!(close(g.p(a).body.abs(), std::f64::consts::PI, 1e-9));
    // turn_neck within [-90, 90], relative to the body
    g.cmd(a, PlayerCommand::TurnNeck { angle: 120.0 });
    g.step();
    assert!(close(g.p(a).neck.to_degrees(), 90.0, 1e-9));
}

#[test]
fn tackle_probability_and_power() {
    // ball at (1, 0.5) in the body frame: failure (1/2)^6 + (0.5/1.25)^6
    let p_success = 1.0 - (0.5f64.powi(6) + 0.4f64.powi(6));
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    let mut hits = 0;
    let n = 2000;
    for _ in 0..n {
        // a fresh player each time (a tackle freezes it for tackle_cycles)
        g.world.player_mut(a).unwrap().tackle_cycles = 0;
        g.step();
        g.place(a, 0.0, 0.0, 0.0, (0.0, 0.0));
        g.ball(1.0, 0.5, (0.0, 0.0));
        g.cmd(
            a,
            PlayerCommand::Tackle {
                power_or_dir: 0.0,
                foul: None,
            },
        );
        if g.p(a).state & state::TACKLE_FAULT == 0 {
            hits += 1;
        }
    }
    let freq = f64::from(hits) / f64::from(n);
    assert!((freq - p_success).abs() < 0.012, "{freq} vs {p_success}");

    // power: (back + (max - back) * (1 - |angle|/pi)) * tackle_power_rate, times
    // 1 - 0.5 |ball direction| / pi
    g.world.player_mut(a).unwrap().tackle_cycles = 0;
    g.step();
    g.place(a, 0.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(1.0, 0.0, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Tackle {
            power_or_dir: 0.0,
            foul: None,
        },
    );
    assert!(g.p(a).flags().tackle);
    g.step();
    // (the ball moved by the full 2.7; the stuck-ball referee may have stopped it
    // afterwards: it lay within ball_stuck_area for drop_ball_time cycles)
    assert!(close(g.world.ball().pos().x, 1.0 + 100.0 * 0.027, 1e-9));
    // frozen for tackle_cycles: commands are ignored
    assert!(
        !g.cmd(
            a,
            PlayerCommand::Dash {
                power: 100.0,
                dir: None
            }
        )
        .executed
    );
    for _ in 0..9 {
        g.step();
    }
    assert!(
        g.cmd(
            a,
            PlayerCommand::Dash {
                power: 100.0,
                dir: None
            }
        )
        .executed
    );

    // behind the player with tackle_back_dist 0: always a fault, still counted
    g.step();
    g.place(a, 0.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(-0.5, 0.0, (0.0, 0.0));
    let count = g.p(a).counters.tackle;
    g.world.player_mut(a).unwrap().tackle_cycles = 0;
    g.step();
    g.cmd(
        a,
        PlayerCommand::Tackle {
            power_or_dir: 0.0,
            foul: None,
        },
    );
    assert!(g.p(a).state & state::TACKLE_FAULT != 0);
    assert_eq!(g.p(a).counters.tackle, count + 1);
}

fn referee(events: &[Event]) -> Vec<RefereeMsg> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Referee { msg, .. } => Some(msg.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn goalie_catch_moves_and_kick_out() {
    let mut g = game(quiet(), 1, 0, true);
    let k = g.left[0];
    assert!(g.p(k).goalie);
    g.place(k, -45.0, 0.0, 0.0, (0.0, 0.0));
    // out of reach: a fault that still bans catching for catch_ban_cycle
    g.ball(-42.0, 0.0, (0.0, 0.0));
    g.cmd(k, PlayerCommand::Catch { dir: 0.0 });
    assert!(g.p(k).state & state::CATCH_FAULT != 0);
    assert_eq!(g.p(k).goalie_catch_ban, 5);
    g.step();
    g.ball(-44.0, 0.0, (0.0, 0.0));
    g.cmd(k, PlayerCommand::Catch { dir: 0.0 });
    assert!(g.world.ball_catcher().is_none(), "banned");
    for _ in 0..5 {
        g.step();
    }
    // 1 m ahead: caught; the goalie steps to the ball
    g.ball(-44.0, 0.0, (0.0, 0.0));
    g.cmd(k, PlayerCommand::Catch { dir: 0.0 });
    assert_eq!(g.world.ball_catcher(), Some(k));
    assert_eq!(
        referee(&g.world.drain_events()),
        vec![
            RefereeMsg::GoalieCatchBall(Side::Left),
            RefereeMsg::PlayMode(PlayMode::FreeKickL)
        ]
    );
    assert!(close(g.p(k).pos().x, -44.0 - 0.385, 1e-9));
    g.step();
    // the ball stays in front of the goalie
    let b = g.world.ball().pos();
    assert!(close(b.dist(g.p(k).pos()), 0.385, 1e-9));
    // goalie_max_moves = 2
    assert!(
        g.cmd(k, PlayerCommand::Move { x: -48.0, y: 5.0 })
            .reply
            .is_none()
    );
    g.step();
    assert!(
        g.cmd(k, PlayerCommand::Move { x: -47.0, y: -5.0 })
            .reply
            .is_none()
    );
    g.step();
    let r = g.cmd(k, PlayerCommand::Move { x: -46.0, y: 0.0 });
    assert!(matches!(&r.reply, Some(ServerMessage::Error(c)) if c.as_str() == "too_many_moves"));
    g.step();
    assert_eq!(g.p(k).pos(), Vec2::new(-47.0, -5.0));
    // kick out of the hand: play on
    g.cmd(
        k,
        PlayerCommand::Kick {
            power: 80.0,
            dir: 0.0,
        },
    );
    assert_eq!(g.world.play_mode(), PlayMode::PlayOn);
    assert!(g.world.ball_catcher().is_none());
}

#[test]
fn a_field_player_cannot_catch() {
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    g.place(a, -45.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(-44.0, 0.0, (0.0, 0.0));
    g.cmd(a, PlayerCommand::Catch { dir: 0.0 });
    assert!(g.world.ball_catcher().is_none());
    assert!(g.p(a).state & state::CATCH_FAULT != 0);
    assert_eq!(g.p(a).counters.catch, 0);
}

#[test]
fn collisions_separate_and_bounce() {
    let mut g = game(quiet(), 2, 0, false);
    let (a, b) = (g.left[0], g.left[1]);
    g.place(b, -50.0, 30.0, 0.0, (0.0, 0.0));
    // a runs into the ball at rest: both moved apart about the midpoint, velocities
    // times -0.1
    g.place(a, -30.0, 0.0, 0.0, (0.0, 0.0));
    g.ball(-29.35, 0.0, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Dash {
            power: 100.0,
            dir: None,
        },
    );
    g.step();
    let pa = g.p(a).pos();
    let pb = g.world.ball().pos();
    let mid = (-29.4 + -29.35) / 2.0;
    assert!(
        close(pa.x, mid - 0.1925, 1e-9) && close(pb.x, mid + 0.1925, 1e-9),
        "{pa:?} {pb:?}"
    );
    assert!(close(g.p(a).vel().x, -0.024, 1e-12));
    assert!(g.p(a).sensed_collision.ball);
    assert!(g.p(a).state & state::BALL_COLLIDE != 0);
    g.step();
    assert!(!g.p(a).sensed_collision.ball);

    // two players overlapping after the step
    g.place(a, 0.0, -20.0, 0.0, (1.0, 0.0));
    g.place(b, 1.2, -19.75, 180.0, (0.0, 0.0));
    g.ball(20.0, 20.0, (0.0, 0.0));
    g.step();
    assert!(g.p(a).sensed_collision.player && g.p(b).sensed_collision.player);
    assert!(g.p(a).pos().dist(g.p(b).pos()) >= 0.6);

    // a fast ball jumps over a player: no end-of-step overlap, no collision
    g.place(b, -50.0, 30.0, 0.0, (0.0, 0.0));
    g.place(a, -10.0, 10.0, 0.0, (0.0, 0.0));
    g.ball(-9.0, 10.0, (-1.5, 0.0));
    g.step();
    assert!(!g.p(a).sensed_collision.ball);
    assert!(close(g.world.ball().pos().x, -10.5, 1e-12));
}

#[test]
fn posts_stop_players_and_balls() {
    let mut g = game(quiet(), 1, 0, false);
    let a = g.left[0];
    // the post at (52.44, 7.07) (goal_width/2 + 0.06), radius 0.06
    g.place(a, 51.5, 7.07, 0.0, (1.0, 0.0));
    g.ball(0.0, -20.0, (0.0, 0.0));
    g.step();
    assert!(g.p(a).sensed_collision.post);
    let post = Vec2::new(52.44, 7.07);
    assert!(g.p(a).pos().dist(post) >= 0.36 - 1e-9, "{:?}", g.p(a).pos());
    // a ball shot at the post bounces back
    g.place(a, -50.0, 30.0, 0.0, (0.0, 0.0));
    g.ball(51.0, 7.07, (2.0, 0.0));
    g.step();
    assert!(g.world.ball().vel().x < 0.0, "{:?}", g.world.ball().vel());
}

#[test]
fn heterogeneous_types_are_rcssserver_s_for_the_seed() {
    // the player_type messages of the physics traces (player::random_seed=19)
    let mut rng = SimRng::seed_from_u64(0);
    let w = World::new(quiet(), &mut rng);
    let t = &w.player_types()[1].traits;
    assert!(close(t.player_decay, 0.386094, 5e-7));
    assert!(close(t.inertia_moment, 4.65234, 5e-6));
    assert!(close(t.dash_power_rate, 0.00562549, 5e-9));
    assert!(close(t.kickable_margin, 0.743062, 5e-7));
    assert!(close(t.extra_stamina, 62.8939, 5e-5));
    let t = &w.player_types()[17].traits;
    assert!(close(t.stamina_inc_max, 49.0871, 5e-5));
    assert!(close(t.effort_min, 0.560158, 5e-7));
    assert_eq!(w.player_types()[0].traits.player_decay, 0.4);
}

/// Every protocol fixture run drew its types from its own seed (player_param's
/// random_seed): the core draws the same 17 types for each.
#[test]
fn heterogeneous_types_match_every_fixture_run() {
    use bridge::ServerMessage;
    use bridge::transcript::{self, Direction};
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/fixtures/rcssserver");
    let mut runs = 0;
    for name in [
        "p19_single.player.txt",
        "teams.alpha2.txt",
        "goalie.goalie.txt",
        "short_game.alpha1.txt",
    ] {
        let text = std::fs::read(dir.join(name)).unwrap();
        let lines = transcript::parse(&text).unwrap();
        let mut sp = None;
        let mut pp = None;
        let mut types = Vec::new();
        for l in lines
            .iter()
            .filter(|l| l.direction == Direction::FromServer)
            .take(40)
        {
            match ServerMessage::decode(&l.payload).map(|d| d.message) {
                Ok(ServerMessage::ServerParam(p)) => sp = Some(*p),
                Ok(ServerMessage::PlayerParam(p)) => pp = Some(*p),
                Ok(ServerMessage::PlayerType(t)) => types.push(*t),
                _ => {}
            }
        }
        let (sp, pp) = (sp.unwrap(), pp.unwrap());
        assert!(pp.random_seed >= 0, "{name}");
        let ours = server::sim::hetero::generate(&sp, &pp, pp.random_seed);
        assert_eq!(types.len(), ours.len(), "{name}");
        for (t, o) in types.iter().zip(&ours) {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            t.traits.write_fields(&mut a, 19);
            o.traits.write_fields(&mut b, 19);
            assert_eq!(
                String::from_utf8_lossy(&a),
                String::from_utf8_lossy(&b),
                "{name} type {}",
                t.id
            );
        }
        runs += 1;
    }
    assert_eq!(runs, 4);
}
