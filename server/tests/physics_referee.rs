//! The referee's play-mode transitions and placements: kick-in, drop ball, goal kick,
//! corner, goal and the kick-off after it, offside, back pass, fouls and cards, half
//! time, time up, extra time.

use bridge::coach::{MoveObject, TrainerMove};
use bridge::params::PlayerParams;
use bridge::types::{PlayMode, RefereeMsg, Side};
use bridge::{PlayerCommand, ServerParams, TrainerCommand};
use rand_chacha::rand_core::SeedableRng;
use server::sim::{Event, Params, PlayerId, SimRng, Vec2, World};

fn params(f: impl FnOnce(&mut ServerParams)) -> Params {
    let mut sp = ServerParams {
        player_rand: 0.0,
        ball_rand: 0.0,
        kick_rand: 0.0,
        wind_none: true,
        ..ServerParams::default()
    };
    f(&mut sp);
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
    right: Vec<PlayerId>,
    heard: Vec<(u32, RefereeMsg)>,
}

fn game(p: Params, left: &[bool], right: &[bool]) -> Game {
    let mut rng = SimRng::seed_from_u64(3);
    let mut world = World::new(p, &mut rng);
    let left = left
        .iter()
        .map(|&g| world.add_player("Alpha", 19.0, g).unwrap())
        .collect();
    let right = right
        .iter()
        .map(|&g| world.add_player("Beta", 19.0, g).unwrap())
        .collect();
    Game {
        world,
        rng,
        left,
        right,
        heard: Vec::new(),
    }
}

impl Game {
    fn collect(&mut self, events: Vec<Event>) {
        for e in events {
            if let Event::Referee { time, msg } = e {
                self.heard.push((time, msg));
            }
        }
    }
    fn trainer(&mut self, c: TrainerCommand) {
        self.world.apply_trainer_command(&c);
        let ev = self.world.drain_events();
        self.collect(ev);
    }
    fn start(&mut self) {
        self.trainer(TrainerCommand::Start);
        self.step();
        self.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
        self.heard.clear();
    }
    fn place(&mut self, id: PlayerId, x: f64, y: f64, dir: f64) {
        let p = self.world.player(id).unwrap();
        let team = self.world.team_name(p.side).unwrap().into();
        let unum = p.unum;
        self.trainer(TrainerCommand::Move(TrainerMove {
            object: MoveObject::Player { team, unum },
            x,
            y,
            dir: Some(dir),
            vel: Some((0.0, 0.0)),
        }));
    }
    fn ball(&mut self, x: f64, y: f64, vel: (f64, f64)) {
        self.trainer(TrainerCommand::Move(TrainerMove {
            object: MoveObject::Ball,
            x,
            y,
            dir: Some(0.0),
            vel: Some(vel),
        }));
    }
    fn cmd(&mut self, id: PlayerId, c: PlayerCommand) {
        self.world.apply_player_command(id, &c, &mut self.rng);
        let ev = self.world.drain_events();
        self.collect(ev);
    }
    fn step(&mut self) {
        let ev = self.world.step(&mut self.rng);
        self.collect(ev);
    }
    fn steps_until(&mut self, max: usize, pm: PlayMode) -> bool {
        for _ in 0..max {
            self.step();
            if self.world.play_mode() == pm {
                return true;
            }
        }
        false
    }
    fn msgs(&self) -> Vec<RefereeMsg> {
        self.heard.iter().map(|(_, m)| m.clone()).collect()
    }
}

fn pm(m: PlayMode) -> RefereeMsg {
    RefereeMsg::PlayMode(m)
}

#[test]
fn ball_kicked_over_the_touch_line_gives_a_kick_in_with_placement() {
    // ball_free.txt kick-out 1
    let mut g = game(params(|_| {}), &[false], &[]);
    g.start();
    let a = g.left[0];
    g.ball(20.0, 31.6, (0.0, 0.0));
    g.place(a, 20.0, 31.0, 90.0);
    g.cmd(
        a,
        PlayerCommand::Kick {
            power: 100.0,
            dir: 0.0,
        },
    );
    assert!(g.steps_until(5, PlayMode::KickInR));
    assert_eq!(g.msgs(), vec![pm(PlayMode::KickInR)]);
    let b = g.world.ball().pos();
    assert!((b.x - 20.0).abs() < 1e-9 && b.y == 34.0, "{b:?}");
    // the kicking side is moved out of 9.15 m (+ player size + 1e-5) around the ball
    let p = g.world.player(a).unwrap().pos();
    assert!((p.y - (34.0 - 9.15 - 0.3 - 1e-5)).abs() < 1e-6, "{p:?}");
    assert_eq!(g.world.kick_off_side(), Some(Side::Right));
}

#[test]
fn an_untouched_ball_out_is_a_drop_ball_at_the_truncated_position() {
    // ball_free.txt throw 7
    let mut g = game(params(|_| {}), &[false], &[]);
    g.start();
    g.place(g.left[0], -50.0, 30.0, 0.0);
    g.ball(30.0, 25.0, (0.4, 2.0));
    for _ in 0..20 {
        g.step();
    }
    assert_eq!(g.msgs(), vec![pm(PlayMode::DropBall), pm(PlayMode::PlayOn)]);
    let b = g.world.ball().pos();
    assert!((b.x - 32.0675).abs() < 5e-5 && b.y == 34.0, "{b:?}");
    assert_eq!(g.world.ball().vel(), Vec2::ZERO);
    assert_eq!(g.world.play_mode(), PlayMode::PlayOn);
}

#[test]
fn over_the_goal_line_outside_the_goal_is_a_goal_kick_or_corner() {
    let mut g = game(params(|_| {}), &[false], &[]);
    g.start();
    let a = g.left[0];
    g.place(a, -50.0, 30.0, 0.0);
    // ball_free.txt throw 8: goal_kick_r at (47, -9.16)
    g.ball(40.0, -20.0, (2.0, -0.3));
    assert!(g.steps_until(20, PlayMode::GoalKickR));
    assert_eq!(g.world.ball().pos(), Vec2::new(47.0, -9.16));
    g.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
    // kick-out 2: Alpha 1 kicks over its own goal line: corner_kick_r at (-51.5, -33)
    g.ball(-45.6, -15.0, (0.0, 0.0));
    g.place(a, -45.0, -15.0, 180.0);
    g.cmd(
        a,
        PlayerCommand::Kick {
            power: 100.0,
            dir: 10.0,
        },
    );
    assert!(g.steps_until(20, PlayMode::CornerKickR));
    assert_eq!(g.world.ball().pos(), Vec2::new(-51.5, -33.0));
}

#[test]
fn goal_then_goal_l_1_then_kick_off_r_after_50_cycles() {
    let mut g = game(params(|_| {}), &[false], &[false]);
    g.start();
    g.place(g.left[0], -10.0, 0.0, 0.0);
    g.place(g.right[0], 10.0, 0.0, 0.0);
    g.ball(48.0, 0.0, (2.5, 0.0));
    assert!(g.steps_until(5, PlayMode::AfterGoalL));
    let goal_time = g.world.time();
    assert_eq!(g.world.score(Side::Left), 1);
    assert_eq!(
        g.heard,
        vec![(
            goal_time,
            RefereeMsg::Goal {
                side: Side::Left,
                score: 1
            }
        )]
    );
    // the clock stops during the after-goal wait
    for _ in 0..50 {
        g.step();
        assert_eq!(g.world.play_mode(), PlayMode::AfterGoalL);
        assert_eq!(g.world.time(), goal_time);
    }
    g.step();
    assert_eq!(g.world.play_mode(), PlayMode::KickOffR);
    assert_eq!(g.heard.last(), Some(&(goal_time, pm(PlayMode::KickOffR))));
    assert_eq!(g.world.time(), goal_time + 1);
    assert_eq!(g.world.ball().pos(), Vec2::ZERO);
    // the left players are kept 9.15 m from the centre
    assert!(g.world.player(g.left[0]).unwrap().pos().r() >= 9.15);
}

#[test]
fn offside_is_called_on_the_candidate_s_touch() {
    let mut g = game(params(|_| {}), &[false, false], &[true, false]);
    g.start();
    let (a1, a2) = (g.left[0], g.left[1]);
    let (b1, b2) = (g.right[0], g.right[1]);
    // (the ball out of the way first: a touch and a kick in the same cycle cancel
    // the offside marks)
    g.ball(0.7, 0.0, (0.0, 0.0));
    g.place(b1, 50.0, 0.0, 180.0);
    g.place(b2, 20.0, 0.0, 180.0);
    g.place(a1, 0.0, 0.0, 0.0);
    g.place(a2, 30.0, 5.0, 0.0);
    g.step();
    // Alpha 1 passes: Alpha 2 (x 30) is beyond the second-last defender (x 20)
    g.cmd(
        a1,
        PlayerCommand::Kick {
            power: 30.0,
            dir: 0.0,
        },
    );
    g.step();
    g.step();
    // Alpha 2 plays the ball
    g.ball(30.7, 5.0, (0.0, 0.0));
    g.cmd(
        a2,
        PlayerCommand::Kick {
            power: 30.0,
            dir: 0.0,
        },
    );
    assert_eq!(g.world.play_mode(), PlayMode::OffsideL);
    assert_eq!(g.msgs(), vec![pm(PlayMode::OffsideL)]);
    // the free kick is at the offside line where the attacker stood
    assert_eq!(g.world.ball().pos(), Vec2::new(20.0, 5.0));
    assert!(g.steps_until(40, PlayMode::FreeKickR));
}

#[test]
fn no_offside_behind_the_ball_or_in_own_half() {
    let mut g = game(params(|_| {}), &[false, false], &[true, false]);
    g.start();
    let (a1, a2) = (g.left[0], g.left[1]);
    g.ball(0.7, 0.0, (0.0, 0.0));
    g.place(g.right[0], 50.0, 0.0, 180.0);
    g.place(g.right[1], 20.0, 0.0, 180.0);
    g.place(a1, 0.0, 0.0, 0.0);
    g.place(a2, 15.0, 5.0, 0.0); // not beyond the second-last defender
    g.step();
    g.cmd(
        a1,
        PlayerCommand::Kick {
            power: 30.0,
            dir: 0.0,
        },
    );
    g.step();
    g.step();
    g.ball(15.7, 5.0, (0.0, 0.0));
    g.cmd(
        a2,
        PlayerCommand::Kick {
            power: 30.0,
            dir: 0.0,
        },
    );
    assert_eq!(g.world.play_mode(), PlayMode::PlayOn);
}

#[test]
fn back_pass_to_the_goalie() {
    let mut g = game(params(|_| {}), &[true, false], &[]);
    g.start();
    let (k, a) = (g.left[0], g.left[1]);
    g.place(k, -45.0, 0.0, 0.0);
    g.place(a, -35.0, 0.0, 180.0);
    g.ball(-35.6, 0.0, (0.0, 0.0));
    g.cmd(
        a,
        PlayerCommand::Kick {
            power: 20.0,
            dir: 0.0,
        },
    );
    g.step();
    g.step();
    // the ball reaches the goalie, who catches it
    g.ball(-44.0, 0.0, (0.0, 0.0));
    g.cmd(k, PlayerCommand::Catch { dir: 0.0 });
    assert_eq!(
        g.msgs(),
        vec![
            RefereeMsg::GoalieCatchBall(Side::Left),
            pm(PlayMode::BackPassL)
        ]
    );
    assert!(g.world.ball_catcher().is_none());
    assert!(g.steps_until(40, PlayMode::IndirectFreeKickR));
}

#[test]
fn a_catch_outside_the_penalty_area_is_a_catch_fault() {
    let mut g = game(params(|_| {}), &[true], &[]);
    g.start();
    let k = g.left[0];
    g.place(k, -20.0, 0.0, 0.0);
    g.ball(-19.0, 0.0, (0.0, 0.0));
    g.cmd(k, PlayerCommand::Catch { dir: 0.0 });
    assert_eq!(
        g.msgs(),
        vec![
            RefereeMsg::GoalieCatchBall(Side::Left),
            pm(PlayMode::CatchFaultL)
        ]
    );
    assert!(g.steps_until(40, PlayMode::FreeKickR));
}

#[test]
fn an_intentional_foul_on_a_dashing_opponent_is_a_yellow_card() {
    let p = params(|sp| sp.foul_detect_probability = 1.0);
    let mut g = game(p, &[false], &[false]);
    g.start();
    let (a, b) = (g.left[0], g.right[0]);
    g.place(a, 0.0, 0.0, 0.0);
    g.place(b, 0.65, 0.0, 0.0);
    g.ball(1.1, 0.0, (0.0, 0.0));
    g.step();
    g.cmd(
        b,
        PlayerCommand::Dash {
            power: 50.0,
            dir: None,
        },
    );
    g.cmd(
        a,
        PlayerCommand::Tackle {
            power_or_dir: 0.0,
            foul: Some(true),
        },
    );
    assert_eq!(
        g.msgs(),
        vec![
            pm(PlayMode::FoulChargeL),
            RefereeMsg::YellowCard {
                side: Side::Left,
                unum: 1
            }
        ]
    );
    assert!(g.world.player(a).unwrap().has_yellow_card());
    assert_eq!(g.world.player(a).unwrap().counters.foul, 1);
    // the victim is foul-charged (busy for foul_cycles, the `f` flag)
    assert!(g.world.player(b).unwrap().flags().foul);
    assert!(g.steps_until(40, PlayMode::FreeKickR));
}

#[test]
fn half_time_then_the_other_team_kicks_off_then_time_up() {
    // short_game: half_time=10 s = 100 cycles, no extra halves
    let p = params(|sp| {
        sp.half_time = 10;
        sp.nr_extra_halfs = 0;
        sp.penalty_shoot_outs = false;
    });
    let mut g = game(p, &[false], &[false]);
    g.start();
    assert!(g.steps_until(200, PlayMode::BeforeKickOff));
    assert_eq!(g.world.time(), 100);
    assert_eq!(
        g.msgs(),
        vec![RefereeMsg::HalfTime, pm(PlayMode::BeforeKickOff)]
    );
    // rcssserver swaps nothing: the right team kicks off the second half
    g.trainer(TrainerCommand::Start);
    assert_eq!(g.world.play_mode(), PlayMode::KickOffR);
    g.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
    g.heard.clear();
    assert!(g.steps_until(200, PlayMode::TimeOver));
    assert_eq!(g.world.time(), 200);
    assert_eq!(g.msgs(), vec![RefereeMsg::TimeUp, pm(PlayMode::TimeOver)]);
    // nothing moves in time_over
    g.ball(0.0, 0.0, (1.0, 0.0));
    g.step();
    assert_eq!(g.world.ball().pos(), Vec2::ZERO);
    assert_eq!(g.world.time(), 200);
}

#[test]
fn a_draw_goes_into_extra_time() {
    let p = params(|sp| sp.half_time = 10);
    let mut g = game(p, &[false], &[false]);
    g.start();
    assert!(g.steps_until(200, PlayMode::BeforeKickOff));
    g.trainer(TrainerCommand::Start);
    g.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
    g.heard.clear();
    assert!(g.steps_until(200, PlayMode::BeforeKickOff));
    assert_eq!(g.world.time(), 200);
    assert_eq!(
        g.msgs(),
        vec![RefereeMsg::TimeExtended, pm(PlayMode::BeforeKickOff)]
    );
    // the first extra half is kicked off by the left team again
    g.trainer(TrainerCommand::Start);
    assert_eq!(g.world.play_mode(), PlayMode::KickOffL);
}

#[test]
fn a_kick_off_kick_starts_play() {
    let mut g = game(params(|_| {}), &[false], &[false]);
    g.trainer(TrainerCommand::Start);
    assert_eq!(g.world.play_mode(), PlayMode::KickOffL);
    let a = g.left[0];
    g.place(a, -0.5, 0.0, 0.0);
    g.cmd(
        a,
        PlayerCommand::Kick {
            power: 50.0,
            dir: 0.0,
        },
    );
    assert_eq!(g.world.play_mode(), PlayMode::PlayOn);
}

#[test]
fn moving_to_the_opponent_half_before_kick_off_warns() {
    let mut g = game(params(|_| {}), &[false], &[false]);
    let a = g.left[0];
    let r = g
        .world
        .apply_player_command(a, &PlayerCommand::Move { x: 10.0, y: 10.0 }, &mut g.rng);
    assert!(r.executed);
    assert!(
        matches!(&r.reply, Some(bridge::ServerMessage::Warning(c)) if c.as_str() == "moving_to_opponent_field")
    );
    // the step puts it back on its own half
    g.step();
    assert!(g.world.player(a).unwrap().pos().x < 0.0);
    // the right team's move is mirrored
    let b = g.right[0];
    g.world
        .apply_player_command(b, &PlayerCommand::Move { x: -10.0, y: 5.0 }, &mut g.rng);
    assert_eq!(g.world.player(b).unwrap().pos(), Vec2::new(10.0, -5.0));
    // in play_on a move does nothing
    g.start();
    let r = g
        .world
        .apply_player_command(a, &PlayerCommand::Move { x: -5.0, y: 0.0 }, &mut g.rng);
    assert!(!r.executed);
}

#[test]
fn the_first_kick_off_assigns_types_unless_mult_default_is_allowed() {
    // teams fixture: goalie 1 keeps type 0, the first unsubstituted field player gets 1
    let mut sp = params(|_| {});
    sp.player.allow_mult_default_type = false;
    let mut g = game(sp, &[true, false, false], &[true, false, false]);
    g.world.apply_coach_command(
        Side::Left,
        &bridge::CoachCommand::ChangePlayerType {
            unum: 2,
            type_id: 5,
        },
    );
    g.world.drain_events();
    g.world.apply_trainer_command(&TrainerCommand::Start);
    let changed: Vec<_> = g
        .world
        .drain_events()
        .into_iter()
        .filter(|e| matches!(e, Event::PlayerTypeChanged { .. }))
        .collect();
    assert_eq!(
        changed,
        vec![
            Event::PlayerTypeChanged {
                side: Side::Left,
                unum: 3,
                type_id: 1
            },
            Event::PlayerTypeChanged {
                side: Side::Right,
                unum: 2,
                type_id: 1
            },
            Event::PlayerTypeChanged {
                side: Side::Right,
                unum: 3,
                type_id: 2
            },
        ]
    );
    assert_eq!(g.world.player(g.left[1]).unwrap().type_id, 5);
    assert_eq!(g.world.player(g.left[0]).unwrap().type_id, 0);
}

#[test]
fn a_draw_after_all_halves_goes_to_penalties() {
    let p = params(|sp| {
        sp.half_time = 10;
        sp.nr_extra_halfs = 0;
    });
    let mut g = game(p, &[true, false], &[true, false]);
    g.start();
    assert!(g.steps_until(200, PlayMode::BeforeKickOff));
    g.trainer(TrainerCommand::Start);
    g.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
    g.heard.clear();
    // at the end of normal time the penalty referee takes over: the side of the
    // field is announced and the first taker's setup begins, the ball on the spot
    let mut started = false;
    for _ in 0..200 {
        g.step();
        if bridge::types::PlayMode::ALL
            .iter()
            .any(|m| *m == g.world.play_mode() && m.as_str().starts_with("penalty_setup"))
        {
            started = true;
            break;
        }
    }
    assert!(started, "{:?}", g.msgs());
    assert_eq!(g.world.time(), 200);
    let msgs = g.msgs();
    let n = msgs.len();
    assert!(
        matches!(msgs[n - 2], RefereeMsg::PenaltyOnfield(_)),
        "{msgs:?}"
    );
    assert!(g.world.ball().pos().y == 0.0 && g.world.ball().pos().x.abs() == 10.0);
    // the coach-less shoot-out goes on by itself: players are placed, the setup turns
    // into ready, unkicked penalties are missed
    g.heard.clear();
    for _ in 0..400 {
        g.step();
    }
    let msgs = g.msgs();
    assert!(
        msgs.iter().any(
            |m| m.clone().eq(&RefereeMsg::PlayMode(PlayMode::PenaltyReadyL))
                || m.clone().eq(&RefereeMsg::PlayMode(PlayMode::PenaltyReadyR))
        ),
        "{msgs:?}"
    );
    assert!(
        msgs.iter().any(|m| matches!(
            m,
            RefereeMsg::PlayMode(PlayMode::PenaltyMissL | PlayMode::PenaltyMissR)
        )),
        "{msgs:?}"
    );
}

#[test]
fn auto_mode_kicks_off_and_ends_the_game() {
    // short_game: auto_mode, connect_wait 20, kick_off_wait 10, 100-cycle halves,
    // no extra halves, no penalties, game_over_wait 5
    let p = params(|sp| {
        sp.auto_mode = true;
        sp.connect_wait = 20;
        sp.kick_off_wait = 10;
        sp.half_time = 10;
        sp.nr_extra_halfs = 0;
        sp.penalty_shoot_outs = false;
        sp.game_over_wait = 5;
    });
    let mut g = game(p, &[false], &[false]);
    // fewer than 22 players: connect_wait cycles, then the kick-off
    for i in 0..20 {
        assert_eq!(g.world.play_mode(), PlayMode::BeforeKickOff, "cycle {i}");
        g.step();
    }
    assert_eq!(g.world.play_mode(), PlayMode::KickOffL);
    g.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
    assert!(g.steps_until(200, PlayMode::BeforeKickOff));
    assert_eq!(g.world.time(), 100);
    // the half-time step is the first of kick_off_wait (10)
    for _ in 0..8 {
        g.step();
        assert_eq!(g.world.play_mode(), PlayMode::BeforeKickOff);
    }
    g.step();
    assert_eq!(g.world.play_mode(), PlayMode::KickOffR);
    g.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
    assert!(g.steps_until(200, PlayMode::TimeOver));
    let mut over = 0;
    for _ in 0..10 {
        let ev = g.world.step(&mut g.rng);
        over += ev.iter().filter(|e| matches!(e, Event::GameOver)).count();
    }
    assert_eq!(over, 1);
}

/// Issue 12, item 6: rcssserver clears a player's state bits after the step's show is
/// written (`resetState` after `sendDisp`), so the show after a catch carries CATCH
/// (and CATCH_FAULT for a miss). Ours cleared them before the step, and wrote 9
/// (STAND | GOALIE) where rcssserver wrote 0x39 or 0x459 (`goalie.rcg`).
#[test]
fn the_show_after_a_catch_carries_the_catch_bits_until_reset_state() {
    use server::sim::object::state;
    let mut g = game(params(|sp| sp.catch_probability = 1.0), &[true], &[]);
    g.start();
    let k = g.left[0];
    // Out of reach: a catch fault bit, as in goalie.rcg's show 5.
    g.place(k, -45.0, 0.0, 0.0);
    g.ball(-40.0, 0.0, (0.0, 0.0));
    g.step();
    g.world.reset_state();
    g.cmd(k, PlayerCommand::Catch { dir: 0.0 });
    g.step();
    let st = g.world.player(k).unwrap().state;
    assert_eq!(
        st,
        state::STAND | state::GOALIE | state::CATCH | state::CATCH_FAULT,
        "{st:#x}"
    );
    g.world.reset_state();
    assert_eq!(
        g.world.player(k).unwrap().state,
        state::STAND | state::GOALIE
    );
    // A kick keeps its bit for exactly one show.
    g.ball(-44.5, 0.0, (0.0, 0.0));
    g.cmd(
        k,
        PlayerCommand::Kick {
            power: 10.0,
            dir: 0.0,
        },
    );
    g.step();
    assert_ne!(g.world.player(k).unwrap().state & state::KICK, 0);
    g.world.reset_state();
    assert_eq!(g.world.player(k).unwrap().state & state::KICK, 0);
}

/// Issue 12, item 4: rcssserver 19 (leg.cpp, `Leg::calcDashAccel`) takes the side-dash
/// rate from the direction rounded to `dash_angle_step`: `(dash 100 37.4)` with the
/// default step 1 dashes at 37 degrees with the rate of 37 degrees. Ours used the rate
/// of 37.4 and fell 0.355 % short every cycle.
#[test]
fn a_directional_dash_takes_its_rate_from_the_rounded_direction() {
    let mut g = game(params(|_| {}), &[false], &[]);
    g.start();
    let a = g.left[0];
    g.place(a, 0.0, 10.0, 0.0);
    g.cmd(
        a,
        PlayerCommand::Dash {
            power: 100.0,
            dir: Some(37.4),
        },
    );
    let (effort, dpr, decay) = {
        let p = g.world.player(a).unwrap();
        (p.effort, p.ptype.dash_power_rate, p.ptype.player_decay)
    };
    g.step();
    let sp = ServerParams::default();
    let rate = sp.side_dash_rate + (1.0 - sp.side_dash_rate) * (1.0 - 37.0 / 90.0);
    let accel = effort * 100.0 * rate * dpr;
    let v = g.world.player(a).unwrap().vel();
    let want = Vec2::polar(accel * decay, 37f64.to_radians());
    assert!(
        (v.x - want.x).abs() < 1e-12 && (v.y - want.y).abs() < 1e-12,
        "vel {v:?}, rcssserver's {want:?}"
    );
}

/// Issue 12, item 3: a free ball rolling along x at y = 7.1 past the right post
/// (post circle at (52.44, 7.07), radius 0.06 + ball 0.085), default geometry, noise
/// off. rcssserver's `intersect` needs the hit point inside the segment's bounding
/// box, which with vy exactly 0 is a line, so whether the ball bounces is a rounding
/// matter: recorded on rcssserver 19 (trainer `move`, see_global), from x = 51.5 it
/// rolls past, from 50 and 48.3 it bounces. Ours must make the same calls.
#[test]
fn a_ball_rolling_along_x_at_y_7_1_meets_the_post_as_on_rcssserver() {
    let mut g = game(params(|_| {}), &[false], &[]);
    g.start();
    let a = g.left[0];
    g.place(a, 0.0, -20.0, 0.0);
    // (start x, cycle, rcssserver's ball x, y, vx, vy at that cycle's see_global)
    let recorded = [
        (51.5, 1, [53.06, 7.1, 0.0, 0.0]),
        (50.0, 2, [51.6322, 7.39483, -1.26041, 0.558038]),
        (50.0, 3, [50.3718, 7.95287, -1.18478, 0.524555]),
        (48.3, 3, [51.9263, 7.26464, -1.18478, 0.524555]),
    ];
    for x0 in [51.5, 50.0, 48.3] {
        g.trainer(TrainerCommand::ChangeMode(PlayMode::PlayOn));
        g.ball(x0, 7.1, (1.56, 0.0));
        for cycle in 1..=3 {
            g.step();
            let b = &g.world.ball().obj;
            let got = [b.pos.x, b.pos.y, b.vel.x, b.vel.y];
            for (_, _, want) in recorded.iter().filter(|r| r.0 == x0 && r.1 == cycle) {
                for k in 0..4 {
                    assert!(
                        (got[k] - want[k]).abs() < 1e-4,
                        "from x = {x0}, cycle {cycle}: ours {got:?}, rcssserver {want:?}"
                    );
                }
            }
        }
    }
}
