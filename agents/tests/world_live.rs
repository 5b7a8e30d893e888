//! The world model and the skills in a live game on the embedded server's sans-io
//! session (rcssserver 19's protocol, physics and noise: player_rand, ball_rand,
//! kick_rand all on): 3 players a side see, hear and act through the wire messages only;
//! the trainer's see_global gives the truth each cycle.

use std::collections::HashMap;
use std::net::SocketAddr;

use agents::skills::body::GoTo;
use agents::skills::kick::{KickSpeed, KickTo};
use agents::skills::{Intercept, NeckControl, SearchBall};
use agents::world::geom::{Vec2, norm_deg, v2};
use agents::world::{BodyCommand, Commands, Team, WorldConfig, WorldState};
use bridge::ServerMessage;
use bridge::params::{PlayerParams, ServerParams};
use bridge::see::GlobalObject;
use bridge::types::PlayMode;
use server::net::sim_engine::SimEngine;
use server::net::{Port, Session, SessionConfig};

struct Client {
    addr: SocketAddr,
    port: Option<Port>,
    world: Option<WorldState>,
    /// Home position, ours frame.
    home: Vec2,
    team: &'static str,
}

#[derive(Default)]
struct Truth {
    players: HashMap<(String, u8), (Vec2, f64)>,
    ball: Option<(Vec2, Vec2)>,
}

fn decide(w: &WorldState, home: Vec2) -> Commands {
    let mut c = Commands::new();
    let g = w.game();
    let body = if g.play_mode == PlayMode::BeforeKickOff {
        ((w.me().pos - w.from_ours(home)).norm() > 1.0 || w.me().pos_age.is_none()).then(|| {
            BodyCommand::Move {
                x: home.x,
                y: home.y,
            }
        })
    } else if g.can_move() {
        None
    } else if w.ball().is_none() {
        SearchBall::new().execute(w).body()
    } else if w.me().kickable {
        KickTo::new(w.their_goal(), KickSpeed::Max)
            .max_kicks(2)
            .execute(w)
            .body()
    } else if w.interceptions().we_are_fastest()
        || w.me().goalie && w.interceptions().self_cycles.is_some_and(|n| n < 5)
    {
        Intercept::new().execute(w).body()
    } else {
        GoTo::new(w.from_ours(home))
            .tolerance(2.0)
            .execute(w)
            .body()
    };
    if let Some(b) = body {
        c.set_body(b).expect("one body command");
    }
    NeckControl::new()
        .decide(w, &c)
        .apply(&mut c)
        .expect("neck");
    c
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * p).round() as usize]
}

#[test]
fn live_game_beliefs_match_the_truth() {
    let sp = ServerParams {
        synch_mode: true,
        coach_w_referee: true,
        ..ServerParams::default()
    };
    let engine = SimEngine::new(sp, PlayerParams::default(), 11).expect("engine");
    let mut s = Session::new(
        engine,
        SessionConfig {
            seed: 5,
            ..Default::default()
        },
    );
    let homes = [v2(-50.0, 0.0), v2(-12.0, -8.0), v2(-2.0, 6.0)];
    let mut clients: Vec<Client> = Vec::new();
    for (t, team) in ["Alpha", "Beta"].into_iter().enumerate() {
        for (i, home) in homes.iter().enumerate() {
            let addr: SocketAddr = format!("127.0.0.1:{}", 20000 + t * 10 + i)
                .parse()
                .expect("addr");
            let goalie = if i == 0 { " (goalie)" } else { "" };
            s.handle(
                Port::Player,
                addr,
                format!("(init {team} (version 19){goalie})").as_bytes(),
            );
            clients.push(Client {
                addr,
                port: None,
                world: Some(WorldState::new(WorldConfig {
                    team_name: team.into(),
                    goalie: i == 0,
                })),
                home: *home,
                team,
            });
        }
    }
    let trainer: SocketAddr = "127.0.0.1:21000".parse().expect("addr");
    s.handle(Port::Trainer, trainer, b"(init (version 19))");
    let mut trainer_port = None;
    let mut truth: HashMap<u32, Truth> = HashMap::new();
    let (mut pos_seen, mut pos_dr, mut body_err) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ball_rel, mut ball_vel, mut ball_pred) = (Vec::new(), Vec::new(), Vec::new());
    let mut mates = Vec::new();
    let mut started = false;
    let mut kicks = 0;
    let (mut max_tracks, mut thinks, mut ball_known) = (0, 0, 0);
    let mut buf = Vec::new();
    for cycle in 0..600 {
        let adv = s.advance();
        // Deliver everything the server sent.
        let mut outgoing: Vec<(Port, SocketAddr, Vec<u8>)> = Vec::new();
        while let Some((from, to, data)) = s.poll_transmit() {
            outgoing.push((from, to, data.to_vec()));
        }
        let mut replies: Vec<(Port, SocketAddr, Vec<u8>)> = Vec::new();
        for (from, to, data) in outgoing {
            let Ok(d) = ServerMessage::decode(&data) else {
                continue;
            };
            let msg = d.message;
            if to == trainer {
                trainer_port = Some(from);
                match &msg {
                    ServerMessage::SeeGlobal(g) => {
                        let t = truth.entry(g.time).or_default();
                        for o in &g.objects {
                            match o {
                                GlobalObject::Player(p) => {
                                    t.players.insert(
                                        (p.team.to_string(), p.unum),
                                        (v2(p.pos.0, p.pos.1), p.body),
                                    );
                                }
                                GlobalObject::Ball { pos, vel } => {
                                    t.ball = Some((v2(pos.0, pos.1), v2(vel.0, vel.1)))
                                }
                                GlobalObject::Goal { .. } => {}
                            }
                        }
                    }
                    ServerMessage::Think => replies.push((from, trainer, b"(done)".to_vec())),
                    _ => {}
                }
                continue;
            }
            let Some(c) = clients.iter_mut().find(|c| c.addr == to) else {
                continue;
            };
            c.port = Some(from);
            let w = c.world.as_mut().expect("world");
            w.handle_message(&msg);
            if msg != ServerMessage::Think {
                continue;
            }
            w.update_before_decision();
            max_tracks = max_tracks.max(w.players().count());
            thinks += 1;
            if w.ball().is_some() {
                ball_known += 1;
            }
            // Compare with the truth of this time (the state the percepts were made of).
            if let (Some(t), Some(unum)) = (truth.get(&w.time()), w.me().unum)
                && let Some((tp, tb)) = t.players.get(&(c.team.to_string(), unum))
                && w.game().play_mode == PlayMode::PlayOn
            {
                let e = (w.me().pos - tp).norm();
                if w.me().pos_age == Some(0) {
                    pos_seen.push(e);
                    body_err.push(norm_deg(w.me().body - tb).abs());
                } else {
                    pos_dr.push(e);
                }
                if let (Some(b), Some((bp, bv))) = (w.ball(), t.ball) {
                    let d = (bp - tp).norm().max(1.0);
                    if b.pos.age == 0 {
                        ball_rel.push((b.pos.value - bp).norm() / d);
                        if let Some(v) = b.vel.filter(|v| v.age == 0) {
                            ball_vel.push((v.value - bv).norm());
                        }
                    } else if b.pos.age <= 3 {
                        ball_pred.push((b.pos.value - bp).norm() / d);
                    }
                }
                for p in w.players().filter(|p| p.pos.age == 0) {
                    if let (Some(team), Some(u)) = (p.team, p.unum) {
                        let name = match (team, c.team) {
                            (Team::Ours, n) => n,
                            (Team::Theirs, "Alpha") => "Beta",
                            (Team::Theirs, _) => "Alpha",
                        };
                        let (pp, _) = t.players[&(name.to_string(), u)];
                        mates.push((p.pos.value - pp).norm() / (pp - tp).norm().max(1.0));
                    }
                }
            }
            let cmds = decide(w, c.home);
            if matches!(cmds.body(), Some(BodyCommand::Kick { .. })) {
                kicks += 1;
            }
            w.commands_sent(&cmds);
            buf.clear();
            for pc in cmds.to_player_commands() {
                pc.encode(&mut buf);
            }
            if !buf.is_empty() {
                replies.push((from, to, buf.clone()));
            }
            replies.push((from, to, b"(done)".to_vec()));
        }
        if !started
            && cycle == 30
            && let Some(tp) = trainer_port
        {
            replies.push((tp, trainer, b"(eye on)".to_vec()));
            replies.push((tp, trainer, b"(start)".to_vec()));
            started = true;
        }
        for (port, addr, data) in replies {
            s.handle(port, addr, &data);
        }
        if matches!(adv, server::net::session::Advance::GameOver) {
            break;
        }
    }
    println!(
        "live: self (see) median {:.3} p90 {:.3} max {:.3} over {}; dead reckoning median {:.3} p90 {:.3} over {}; body median {:.2} p90 {:.2}",
        pct(&mut pos_seen, 0.5),
        pct(&mut pos_seen, 0.9),
        pct(&mut pos_seen, 1.0),
        pos_seen.len(),
        pct(&mut pos_dr, 0.5),
        pct(&mut pos_dr, 0.9),
        pos_dr.len(),
        pct(&mut body_err, 0.5),
        pct(&mut body_err, 0.9)
    );
    println!(
        "live: ball seen error/dist median {:.3} p90 {:.3}; velocity median {:.3} p90 {:.3} over {}; predicted (1-3 ticks) error/dist median {:.3} p90 {:.3}; players error/dist median {:.3} p90 {:.3} over {}; {kicks} kicks",
        pct(&mut ball_rel, 0.5),
        pct(&mut ball_rel, 0.9),
        pct(&mut ball_vel, 0.5),
        pct(&mut ball_vel, 0.9),
        ball_vel.len(),
        pct(&mut ball_pred, 0.5),
        pct(&mut ball_pred, 0.9),
        pct(&mut mates, 0.5),
        pct(&mut mates, 0.9),
        mates.len()
    );
    println!(
        "live: {thinks} decisions, ball known in {ball_known}, at most {max_tracks} player tracks"
    );
    // Measured: self 0.042 / 0.095 m (median / p90) after a see, 0.032 / 0.065 between
    // sees; body 0.21 / 0.45 degree; ball 1.8 % of its distance, velocity 0.04 m/cycle;
    // players 2.8 % of their distance.
    assert!(
        pos_seen.len() > 500 && pos_dr.len() > 200,
        "{} {}",
        pos_seen.len(),
        pos_dr.len()
    );
    assert!(pct(&mut pos_seen, 0.5) < 0.1 && pct(&mut pos_seen, 0.9) < 0.2);
    assert!(pct(&mut pos_dr, 0.5) < 0.1 && pct(&mut pos_dr, 0.9) < 0.2);
    assert!(pct(&mut body_err, 0.5) < 0.5 && pct(&mut body_err, 0.9) < 1.0);
    assert!(pct(&mut ball_rel, 0.5) < 0.03);
    assert!(pct(&mut ball_vel, 0.5) < 0.06);
    assert!(pct(&mut mates, 0.5) < 0.04);
    assert!(
        ball_known * 10 >= thinks * 9,
        "ball known in {ball_known} of {thinks}"
    );
    assert!(
        max_tracks <= 5 + 2,
        "{max_tracks} tracks for 5 other players"
    );
    assert!(kicks > 5, "{kicks} kicks: the skills play");
}
