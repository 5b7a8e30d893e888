//! Skills against the embedded server's simulation core (rcssserver 19's exact physics,
//! noise switched off): the world state is built from the simulator's true state each
//! cycle, the skill's command is applied, the simulator steps, and the result is checked.

use agents::skills::body::{GoTo, StaminaPolicy, TurnTo};
use agents::skills::goalie::{Catch, SaveShot, guard_point};
use agents::skills::intercept::Intercept;
use agents::skills::kick::{KickSpeed, KickTo, StopBall};
use agents::skills::{Outcome, Unable};
use agents::world::geom::{Vec2, dir_deg, norm_deg, polar, v2};
use agents::world::{BallState, BodyCommand, Params, PlayerState, Team, WorldConfig, WorldState};
use bridge::params::{PlayerParams, ServerParams};
use bridge::types::PlayMode;
use rand_chacha::rand_core::SeedableRng;
use server::sim::{Params as SimParams, PlayerId, SimRng, World};

mod common;
use common::Lcg;

fn sv(v: Vec2) -> server::sim::Vec2 {
    server::sim::Vec2::new(v.x, v.y)
}
fn av(v: server::sim::Vec2) -> Vec2 {
    v2(v.x, v.y)
}

/// A simulator without noise, in play_on, with Alpha 1 (optionally the goalie) and
/// Beta 1 parked far away.
fn new_sim(goalie: bool) -> (World, SimRng, PlayerId, PlayerId) {
    let sp = ServerParams {
        player_rand: 0.0,
        ball_rand: 0.0,
        kick_rand: 0.0,
        ..ServerParams::default()
    };
    let pp = PlayerParams {
        random_seed: 19,
        ..PlayerParams::default()
    };
    let params = SimParams::new(sp, pp).expect("params");
    let mut rng = SimRng::seed_from_u64(7);
    let mut w = World::new(params, &mut rng);
    let a = w.add_player("Alpha", 19.0, goalie).expect("alpha");
    let b = w.add_player("Beta", 19.0, false).expect("beta");
    w.kick_off();
    w.change_play_mode(PlayMode::PlayOn);
    for id in [a, b] {
        let p = w.player_mut(id).expect("player");
        p.obj.randp = 0.0;
        p.kick_rand = 0.0;
    }
    w.ball_mut().obj.randp = 0.0;
    place(&mut w, b, v2(40.0, 30.0), Vec2::zeros(), 180.0);
    (w, rng, a, b)
}

fn place(w: &mut World, id: PlayerId, pos: Vec2, vel: Vec2, body: f64) {
    let p = w.player_mut(id).expect("player");
    p.obj.pos = sv(pos);
    p.obj.vel = sv(vel);
    p.obj.accel = server::sim::Vec2::ZERO;
    p.body = body.to_radians();
    p.neck = 0.0;
}

fn place_ball(w: &mut World, pos: Vec2, vel: Vec2) {
    let b = w.ball_mut();
    b.obj.pos = sv(pos);
    b.obj.vel = sv(vel);
    b.obj.accel = server::sim::Vec2::ZERO;
}

/// The exact beliefs of player `id`.
fn belief(sim: &World, id: PlayerId) -> WorldState {
    let p = sim.player(id).expect("player").clone();
    let team = sim.team_name(p.side).unwrap_or("Alpha").to_string();
    let mut w = WorldState::new(WorldConfig {
        team_name: team,
        goalie: p.goalie,
    });
    let mut params = Params::new(sim.params().server.clone(), sim.params().player.clone());
    for t in sim.player_types() {
        params.set_type(t);
    }
    w.set_params(params);
    w.set_identity(p.side, p.unum);
    {
        let me = w.me_mut();
        me.pos = av(p.pos());
        me.vel = av(p.vel());
        me.body = p.body.to_degrees();
        me.neck = p.neck.to_degrees();
        me.stamina = p.stamina;
        me.effort = p.effort;
        me.recovery = p.recovery;
        me.capacity = p.capacity;
        me.type_id = p.type_id;
        me.ptype = p.ptype.clone();
        me.pos_age = Some(0);
        me.body_age = Some(0);
        me.pos_error = 0.01;
        me.body_error = 0.01;
    }
    w.set_ball(Some(BallState::new(
        av(sim.ball().pos()),
        av(sim.ball().vel()),
    )));
    for (i, o) in sim.players().iter().enumerate() {
        if !o.enabled || i == id.index() {
            continue;
        }
        let t = if o.side == p.side {
            Team::Ours
        } else {
            Team::Theirs
        };
        let mut s = PlayerState::new(Some(t), Some(o.unum), av(o.pos()))
            .moving(av(o.vel()), o.body.to_degrees());
        s.goalie = o.goalie;
        w.players_mut().push(s);
    }
    w.game_mut().our_side = Some(p.side);
    w.game_mut().set_play_mode(sim.play_mode(), 0);
    w.update_before_decision();
    w
}

fn run(sim: &mut World, rng: &mut SimRng, id: PlayerId, cmd: &BodyCommand) {
    sim.apply_player_command(id, &cmd.to_player_command(), rng);
    sim.step(rng);
}

fn kickable_area(w: &WorldState) -> f64 {
    w.params().kickable_area(&w.me().ptype)
}

// ------------------------------------------------------------------------ kicking

/// Runs a kick skill to its last kick; returns the ball's velocity right after the
/// last kick (the step's displacement: rcssserver decays it after moving).
fn kick_through(sim: &mut World, rng: &mut SimRng, id: PlayerId, skill: &KickTo) -> (Vec2, usize) {
    for n in 1..=4 {
        let w = belief(sim, id);
        let before = av(sim.ball().pos());
        let o = skill.execute(&w);
        let Outcome::Act { body, last } = o else {
            panic!("kick {n}: {o:?}");
        };
        assert!(matches!(body, BodyCommand::Kick { .. }), "{body:?}");
        run(sim, rng, id, &body);
        if last {
            return (av(sim.ball().pos()) - before, n);
        }
    }
    panic!("no last kick in 4 cycles");
}

#[test]
fn kick_to_point_gives_the_wanted_velocity() {
    let (mut sim, mut rng, a, _) = new_sim(false);
    place(&mut sim, a, v2(0.0, 0.0), Vec2::zeros(), 0.0);
    place_ball(&mut sim, v2(0.6, 0.1), Vec2::zeros());
    let target = v2(20.0, 8.0);
    let (v, kicks) = kick_through(
        &mut sim,
        &mut rng,
        a,
        &KickTo::new(target, KickSpeed::Initial(2.0)),
    );
    assert_eq!(kicks, 1);
    assert!((v.norm() - 2.0).abs() < 0.01, "speed {}", v.norm());
    let want = dir_deg(target - v2(0.6, 0.1));
    assert!(
        norm_deg(dir_deg(v) - want).abs() < 0.2,
        "dir {} want {want}",
        dir_deg(v)
    );
}

#[test]
fn multi_kick_when_the_ball_is_behind() {
    let (mut sim, mut rng, a, _) = new_sim(false);
    place(&mut sim, a, v2(-10.0, 0.0), Vec2::zeros(), 0.0);
    // Behind and to the side, far in the kickable area: one kick gives at most
    // 100 * 0.027 * (1 - 0.25*150/180 - 0.25*0.6/0.7) = 1.56.
    place_ball(&mut sim, v2(-10.0, 0.0) + polar(0.95, 150.0), Vec2::zeros());
    let target = v2(15.0, 0.0);
    let skill = KickTo::new(target, KickSpeed::Initial(2.6));
    let plan = skill.plan(&belief(&sim, a)).expect("plan");
    assert!(plan.kicks >= 2, "{plan:?}");
    let (v, kicks) = kick_through(&mut sim, &mut rng, a, &skill);
    assert_eq!(kicks, usize::from(plan.kicks));
    assert!((v.norm() - 2.6).abs() < 0.03, "speed {}", v.norm());
    let from = av(sim.ball().pos()) - v;
    let want = dir_deg(target - from);
    assert!(
        norm_deg(dir_deg(v) - want).abs() < 0.5,
        "dir {} want {want}",
        dir_deg(v)
    );
}

#[test]
fn arrival_speed_at_the_target() {
    let (mut sim, mut rng, a, _) = new_sim(false);
    place(&mut sim, a, v2(-20.0, -5.0), Vec2::zeros(), 30.0);
    place_ball(&mut sim, v2(-20.0, -5.0) + polar(0.5, 30.0), Vec2::zeros());
    let target = v2(-5.0, 2.0);
    let (_, _) = kick_through(
        &mut sim,
        &mut rng,
        a,
        &KickTo::new(target, KickSpeed::Arrival(1.0)),
    );
    // Roll on until the ball passes the target.
    let mut best = f64::INFINITY;
    let mut speed_there = 0.0;
    for _ in 0..60 {
        let d = (av(sim.ball().pos()) - target).norm();
        if d < best {
            best = d;
            speed_there = av(sim.ball().vel()).norm() / 0.94;
        }
        sim.step(&mut rng);
    }
    assert!(best < 1.2, "passes {best} m from the target");
    assert!((speed_there - 1.0).abs() < 0.12, "arrives at {speed_there}");
}

#[test]
fn randomized_kicks_deliver_what_the_plan_claims() {
    let mut g = Lcg(42);
    let (mut ok, mut claimed, mut total) = (0, 0, 0);
    for _ in 0..150 {
        let (mut sim, mut rng, a, _) = new_sim(false);
        let body = g.range(-180.0, 180.0);
        let me = v2(g.range(-30.0, 30.0), g.range(-20.0, 20.0));
        place(
            &mut sim,
            a,
            me,
            polar(g.range(0.0, 0.3), g.range(-180.0, 180.0)),
            body,
        );
        let rel = polar(g.range(0.45, 1.0), g.range(-180.0, 180.0));
        place_ball(
            &mut sim,
            me + rel,
            polar(g.range(0.0, 1.2), g.range(-180.0, 180.0)),
        );
        let target = me + polar(g.range(5.0, 30.0), g.range(-180.0, 180.0));
        let speed = g.range(0.5, 2.6);
        let skill = KickTo::new(target, KickSpeed::Initial(speed));
        let w = belief(&sim, a);
        if (av(sim.ball().pos()) - me).norm() > kickable_area(&w) {
            continue;
        }
        total += 1;
        let Some(plan) = skill.plan(&w) else { continue };
        if (plan.reachable_speed - speed).abs() > 1e-3 {
            continue;
        }
        claimed += 1;
        let (v, _) = kick_through(&mut sim, &mut rng, a, &skill);
        let from = av(sim.ball().pos()) - v;
        let dir_err = norm_deg(dir_deg(v) - dir_deg(target - from)).abs();
        if (v.norm() - speed).abs() < 0.05 && dir_err < 1.0 {
            ok += 1;
        } else {
            println!(
                "off: wanted {speed:.2} got {:.3}, dir err {dir_err:.2}, plan {plan:?}",
                v.norm()
            );
        }
    }
    println!("kicks: {total} set-ups, {claimed} plans reaching the speed, {ok} delivered");
    assert!(total > 100);
    assert!(claimed * 10 >= total * 8, "{claimed} of {total}");
    assert!(ok * 100 >= claimed * 97, "{ok} of {claimed}");
}

#[test]
fn stop_ball_cancels_a_slow_ball() {
    let (mut sim, mut rng, a, _) = new_sim(false);
    place(&mut sim, a, v2(5.0, 5.0), Vec2::zeros(), 90.0);
    place_ball(&mut sim, v2(5.0, 5.6), v2(0.4, -0.2));
    let w = belief(&sim, a);
    let o = StopBall::new().execute(&w);
    let Outcome::Act { body, last: true } = o else {
        panic!("{o:?}")
    };
    run(&mut sim, &mut rng, a, &body);
    assert!(av(sim.ball().vel()).norm() < 0.01, "{:?}", sim.ball().vel());
}

#[test]
fn kicks_refuse_a_ball_out_of_reach() {
    let (sim, _, a, _) = new_sim(false);
    let mut w = belief(&sim, a);
    w.set_ball(Some(BallState::new(
        w.me().pos + v2(3.0, 0.0),
        Vec2::zeros(),
    )));
    assert_eq!(
        KickTo::new(v2(0.0, 0.0), KickSpeed::Max).execute(&w),
        Outcome::Unable(Unable::BallNotKickable)
    );
    w.set_ball(None);
    assert_eq!(
        StopBall::new().execute(&w),
        Outcome::Unable(Unable::BallUnknown)
    );
}

// --------------------------------------------------------------------- interception

#[test]
fn intercept_closed_loop_reaches_the_ball_when_planned() {
    let mut g = Lcg(7);
    let mut diffs = Vec::new();
    for _ in 0..60 {
        let (mut sim, mut rng, a, _) = new_sim(false);
        let me = v2(g.range(-20.0, 20.0), g.range(-15.0, 15.0));
        place(
            &mut sim,
            a,
            me,
            polar(g.range(0.0, 0.4), g.range(-180.0, 180.0)),
            g.range(-180.0, 180.0),
        );
        let ball = me + polar(g.range(3.0, 20.0), g.range(-180.0, 180.0));
        place_ball(
            &mut sim,
            ball,
            polar(g.range(0.0, 2.5), g.range(-180.0, 180.0)),
        );
        let w = belief(&sim, a);
        let Some(plan) = Intercept::new().plan(&w) else {
            continue;
        };
        // The referee would restart a ball that leaves the pitch.
        if plan.point.x.abs() > 51.0 || plan.point.y.abs() > 33.0 {
            continue;
        }
        let mut reached = None;
        for c in 0..=plan.cycles + 5 {
            let w = belief(&sim, a);
            if (w.ball().expect("ball").pos.value - w.me().pos).norm() <= kickable_area(&w) {
                reached = Some(c);
                break;
            }
            let Some(body) = Intercept::new().execute(&w).body() else {
                break;
            };
            run(&mut sim, &mut rng, a, &body);
        }
        let r = reached
            .unwrap_or_else(|| panic!("not reached within plan {} + 5: {plan:?}", plan.cycles));
        diffs.push(r as i64 - plan.cycles as i64);
    }
    println!(
        "closed loop: {} interceptions, (actual - planned) {:?}",
        diffs.len(),
        diffs
    );
    assert!(diffs.len() >= 40);
    // The plan is kept: never later than planned by more than a cycle, and rarely
    // earlier (the model is the conservative one of the two).
    assert!(diffs.iter().all(|d| *d <= 1), "late: {diffs:?}");
    let early = diffs.iter().filter(|d| **d < -1).count();
    assert!(
        early * 10 <= diffs.len(),
        "{early} earlier by more than a cycle"
    );
}

// -------------------------------------------------------------------------- moving

#[test]
fn go_to_arrives() {
    let (mut sim, mut rng, a, _) = new_sim(false);
    place(&mut sim, a, v2(0.0, 0.0), Vec2::zeros(), 90.0);
    let target = v2(12.0, -5.0);
    let mut done = false;
    for _ in 0..30 {
        let w = belief(&sim, a);
        match GoTo::new(target).execute(&w) {
            Outcome::Done => {
                done = true;
                break;
            }
            Outcome::Act { body, .. } => run(&mut sim, &mut rng, a, &body),
            o => panic!("{o:?}"),
        }
    }
    assert!(done);
    assert!((av(sim.player(a).expect("a").pos()) - target).norm() <= 0.5);
}

#[test]
fn dash_power_keeps_the_stamina_reserve() {
    let (mut sim, mut rng, a, _) = new_sim(false);
    place(&mut sim, a, v2(0.0, 0.0), Vec2::zeros(), 0.0);
    let policy = StaminaPolicy::normal(&belief(&sim, a).params().clone());
    for _ in 0..80 {
        let w = belief(&sim, a);
        let Some(body) = GoTo::new(v2(45.0, 0.0)).stamina(policy).execute(&w).body() else {
            break;
        };
        run(&mut sim, &mut rng, a, &body);
        let s = sim.player(a).expect("a").stamina;
        assert!(
            s >= policy.reserve - 1e-6,
            "stamina {s} below the reserve {}",
            policy.reserve
        );
    }
    // Started at 8000 and ran 80 cycles at full power where it could.
    let s = sim.player(a).expect("a").stamina;
    assert!(s < 6500.0, "never used stamina: {s}");
    // Urgent lets it go lower.
    let (mut sim2, mut rng2, a2, _) = new_sim(false);
    place(&mut sim2, a2, v2(0.0, 0.0), Vec2::zeros(), 0.0);
    sim2.player_mut(a2).expect("a").stamina = policy.reserve + 10.0;
    let w = belief(&sim2, a2);
    let urgent = StaminaPolicy::urgent(w.params());
    let b = GoTo::new(v2(45.0, 0.0))
        .stamina(urgent)
        .execute(&w)
        .body()
        .expect("dash");
    let BodyCommand::Dash { power, .. } = b else {
        panic!("{b:?}")
    };
    assert_eq!(power, 100.0);
    run(&mut sim2, &mut rng2, a2, &b);
    let n = GoTo::new(v2(45.0, 0.0))
        .stamina(policy)
        .execute(&belief(&sim2, a2))
        .body()
        .expect("dash");
    let BodyCommand::Dash { power, .. } = n else {
        panic!("{n:?}")
    };
    assert!(
        power < 100.0,
        "normal policy below the reserve dashes {power}"
    );
}

#[test]
fn turn_to_accounts_for_inertia() {
    let (mut sim, mut rng, a, _) = new_sim(false);
    place(&mut sim, a, v2(0.0, 0.0), polar(0.3, 0.0), 0.0);
    let w = belief(&sim, a);
    let o = TurnTo::angle(40.0).execute(&w);
    let Outcome::Act { body, last: true } = o else {
        panic!("{o:?}")
    };
    let BodyCommand::Turn { moment } = body else {
        panic!()
    };
    // 40 * (1 + 5 * 0.3) = 100.
    assert!((moment - 100.0).abs() < 1e-6, "{moment}");
    run(&mut sim, &mut rng, a, &body);
    let b = sim.player(a).expect("a").body.to_degrees();
    assert!((b - 40.0).abs() < 0.01, "{b}");
}

// -------------------------------------------------------------------------- goalie

#[test]
fn goalie_catches_only_when_catchable() {
    let (mut sim, mut rng, a, _) = new_sim(true);
    place(&mut sim, a, v2(-48.0, 2.0), Vec2::zeros(), 0.0);
    // 1.0 m ahead and a little to the left: inside the 1.2 x 1.0 rectangle.
    place_ball(&mut sim, v2(-47.0, 1.6), Vec2::zeros());
    let w = belief(&sim, a);
    assert!(w.me().catchable);
    let o = Catch::new().execute(&w);
    let Outcome::Act {
        body: body @ BodyCommand::Catch { dir },
        last: true,
    } = o
    else {
        panic!("{o:?}")
    };
    assert!((dir - dir_deg(v2(1.0, -0.4))).abs() < 1e-6);
    run(&mut sim, &mut rng, a, &body);
    let caught = sim.drain_events();
    assert_eq!(sim.play_mode(), PlayMode::FreeKickL, "{caught:?}");

    // Too far, behind, outside the penalty area, not the goalie, not play_on.
    let (sim, _, a, _) = new_sim(true);
    let mut w = belief(&sim, a);
    let me = v2(-48.0, 2.0);
    w.me_mut().pos = me;
    w.me_mut().body = 0.0;
    for (ball, why) in [
        (me + v2(1.5, 0.0), "too far"),
        (me + v2(-1.0, 0.0), "behind"),
    ] {
        w.set_ball(Some(BallState::new(ball, Vec2::zeros())));
        w.update_before_decision();
        assert_eq!(
            Catch::new().execute(&w),
            Outcome::Unable(Unable::NotCatchable),
            "{why}"
        );
    }
    w.me_mut().pos = v2(-30.0, 0.0);
    w.set_ball(Some(BallState::new(v2(-29.0, 0.0), Vec2::zeros())));
    w.update_before_decision();
    assert_eq!(
        Catch::new().execute(&w),
        Outcome::Unable(Unable::NotCatchable),
        "outside the area"
    );
    w.me_mut().pos = me;
    w.set_ball(Some(BallState::new(me + v2(0.8, 0.0), Vec2::zeros())));
    w.game_mut().set_play_mode(PlayMode::KickInL, 1);
    w.update_before_decision();
    assert_eq!(
        Catch::new().execute(&w),
        Outcome::Unable(Unable::NotCatchable),
        "not play_on"
    );
    w.game_mut().set_play_mode(PlayMode::PlayOn, 2);
    let mut b = BallState::new(me + v2(0.8, 0.0), Vec2::zeros());
    b.last_touch = Some(Team::Ours);
    w.set_ball(Some(b));
    w.update_before_decision();
    assert_eq!(
        Catch::new().execute(&w),
        Outcome::Unable(Unable::NotCatchable),
        "back pass"
    );
    w.me_mut().goalie = false;
    assert_eq!(Catch::new().execute(&w), Outcome::Unable(Unable::NotGoalie));
}

/// One shot at the goalie: the goalie catches when it can, else runs `policy`, until
/// the ball is caught, crosses the goal line, or 20 cycles pass. True when caught.
fn shot_is_caught(
    goalie: Vec2,
    body: f64,
    ball: Vec2,
    ball_vel: Vec2,
    policy: &dyn Fn(&WorldState) -> Outcome,
) -> bool {
    let (mut sim, mut rng, a, _) = new_sim(true);
    place(&mut sim, a, goalie, Vec2::zeros(), body);
    place_ball(&mut sim, ball, ball_vel);
    for _ in 0..20 {
        let w = belief(&sim, a);
        let o = match Catch::new().execute(&w) {
            o @ Outcome::Act { .. } => o,
            _ => policy(&w),
        };
        if let Some(cmd) = o.body() {
            sim.apply_player_command(a, &cmd.to_player_command(), &mut rng);
        }
        sim.step(&mut rng);
        if sim.play_mode() == PlayMode::FreeKickL {
            return true;
        }
        if sim.play_mode() != PlayMode::PlayOn || sim.ball().pos().x < -52.5 {
            return false;
        }
    }
    false
}

#[test]
fn goalie_saves_a_shot_the_interception_misses() {
    // A shot from 11 m across the goalie, on its guard point facing the ball (one of
    // the seeded shots below). The interception runs for a point it can reach with
    // the kickable model's timing and is a cycle late; SaveShot plans against the
    // catch's timing (goalie after j commands, ball after j steps) and meets the ball
    // 3 m in front of the line.
    let goalie = v2(-50.13, 0.28);
    let body = 6.6;
    let ball = v2(-41.03, 1.33);
    let vel = v2(-2.31, -1.22);
    let save = |w: &WorldState| SaveShot::new().execute(w);
    assert!(shot_is_caught(goalie, body, ball, vel, &save));
    let plan = SaveShot::new()
        .plan(&{
            let (mut sim, _, a, _) = new_sim(true);
            place(&mut sim, a, goalie, Vec2::zeros(), body);
            place_ball(&mut sim, ball, vel);
            belief(&sim, a)
        })
        .expect("a shot");
    assert!(plan.reaches, "{plan:?}");
    assert!(plan.point.x > -52.5 && plan.cycles <= 5, "{plan:?}");
    let chase = |w: &WorldState| Intercept::new().catchable().execute(w);
    assert!(
        !shot_is_caught(goalie, body, ball, vel, &chase),
        "the interception saves it too: the scenario no longer shows the difference"
    );
}

#[test]
fn goalie_saves_more_shots_than_the_interception() {
    // 120 seeded shots from 9-17 m at 2.4-2.9 m/s at points inside the posts, the
    // goalie on its guard point facing the ball.
    let mut rng = Lcg(2026);
    let (mut saved, mut chased, mut total) = (0, 0, 0);
    for _ in 0..120 {
        let from = v2(-52.5 + 9.0 + rng.next() * 8.0, -12.0 + rng.next() * 24.0);
        let aim = v2(-52.5, -6.4 + rng.next() * 12.8);
        let speed = 2.4 + rng.next() * 0.5;
        let vel = (aim - from).normalize() * speed;
        let (mut sim, _, a, _) = new_sim(true);
        place_ball(&mut sim, from, Vec2::zeros());
        let guard = guard_point(&belief(&sim, a));
        let body = dir_deg(from - guard);
        let save = |w: &WorldState| SaveShot::new().execute(w);
        let chase = |w: &WorldState| Intercept::new().catchable().execute(w);
        total += 1;
        let (s, c) = (
            shot_is_caught(guard, body, from, vel, &save),
            shot_is_caught(guard, body, from, vel, &chase),
        );
        assert!(
            s || !c,
            "the interception caught a shot from {from:?} at {vel:?}, SaveShot did not"
        );
        saved += usize::from(s);
        chased += usize::from(c);
    }
    eprintln!("saved {saved}/{total} stepping at the ball, {chased}/{total} by the interception");
    assert!(
        saved > chased,
        "saved {saved}, interception {chased} of {total}"
    );
    assert!(saved * 2 > total, "saved {saved} of {total}");
}

#[test]
fn save_shot_ignores_balls_that_miss_and_slow_ones() {
    let (mut sim, _, a, _) = new_sim(true);
    place(&mut sim, a, v2(-50.0, 0.0), Vec2::zeros(), 0.0);
    // Wide of the post by 3 m (it crosses the line at y = 10).
    place_ball(&mut sim, v2(-40.0, 0.0), v2(-2.5, 2.0));
    assert_eq!(
        SaveShot::new().execute(&belief(&sim, a)),
        Outcome::Unable(Unable::NotAShot)
    );
    // Rolling too slowly to arrive within 15 cycles (a dribble's touch).
    place_ball(&mut sim, v2(-30.0, 0.0), v2(-1.0, 0.0));
    assert_eq!(
        SaveShot::new().execute(&belief(&sim, a)),
        Outcome::Unable(Unable::NotAShot)
    );
    // A long ball from 27 m: met inside the penalty area, not out where it is now.
    place_ball(&mut sim, v2(-25.0, 0.0), v2(-3.0, 0.0));
    let plan = SaveShot::new().plan(&belief(&sim, a)).expect("a shot");
    assert!(plan.point.x <= -52.5 + 16.5, "{plan:?}");
    // Going away.
    place_ball(&mut sim, v2(-45.0, 0.0), v2(2.5, 0.0));
    assert_eq!(
        SaveShot::new().execute(&belief(&sim, a)),
        Outcome::Unable(Unable::NotAShot)
    );
}
