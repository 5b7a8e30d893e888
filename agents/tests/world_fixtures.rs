//! The world model against real rcssserver 19 transcripts: each player transcript is
//! replayed through `WorldState`, and its beliefs are compared with the true state the
//! trainer (or online coach) saw in `see_global` at the same time.

use std::collections::HashMap;

use agents::world::geom::{Vec2, norm_deg, v2};
use agents::world::localize::localize;
use agents::world::sensor::VisualSensor;
use agents::world::{WorldConfig, WorldState};
use bridge::ServerMessage;
use bridge::see::GlobalObject;

mod common;
use common::server_messages;

/// True state of one player at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Truth {
    pos: Vec2,
    vel: Vec2,
    body: f64,
    neck: f64,
}

/// time -> the player's state, only for times where every see_global of that time
/// agrees (the clock stands still before kick-off and in stoppages).
fn truth(file: &str, port: u16, team: &str, unum: u8) -> HashMap<u32, Truth> {
    let mut all: HashMap<u32, Vec<Truth>> = HashMap::new();
    for m in server_messages(file, port) {
        if let ServerMessage::SeeGlobal(g) = m {
            for o in &g.objects {
                if let GlobalObject::Player(p) = o
                    && p.team.as_str() == team
                    && p.unum == unum
                {
                    all.entry(g.time).or_default().push(Truth {
                        pos: v2(p.pos.0, p.pos.1),
                        vel: v2(p.vel.0, p.vel.1),
                        body: p.body,
                        neck: p.neck,
                    });
                }
            }
        }
    }
    all.into_iter()
        .filter(|(_, v)| v.iter().all(|t| *t == v[0]))
        .map(|(k, v)| (k, v[0]))
        .collect()
}

/// Ball truth: time -> (pos, vel), when unambiguous.
fn ball_truth(file: &str, port: u16) -> HashMap<u32, (Vec2, Vec2)> {
    let mut all: HashMap<u32, Vec<(Vec2, Vec2)>> = HashMap::new();
    for m in server_messages(file, port) {
        if let ServerMessage::SeeGlobal(g) = m {
            for o in &g.objects {
                if let GlobalObject::Ball { pos, vel } = o {
                    all.entry(g.time)
                        .or_default()
                        .push((v2(pos.0, pos.1), v2(vel.0, vel.1)));
                }
            }
        }
    }
    all.into_iter()
        .filter(|(_, v)| v.iter().all(|t| *t == v[0]))
        .map(|(k, v)| (k, v[0]))
        .collect()
}

struct Run {
    name: &'static str,
    player: &'static str,
    truth: &'static str,
    truth_port: u16,
    team: &'static str,
    unum: u8,
    goalie: bool,
}

const RUNS: &[Run] = &[
    Run {
        name: "p19_single",
        player: "p19_single.player.txt",
        truth: "p19_single.trainer.txt",
        truth_port: 6001,
        team: "Alpha",
        unum: 1,
        goalie: false,
    },
    Run {
        name: "teams.alpha2",
        player: "teams.alpha2.txt",
        truth: "teams.trainer.txt",
        truth_port: 6001,
        team: "Alpha",
        unum: 2,
        goalie: false,
    },
    Run {
        name: "teams.beta2",
        player: "teams.beta2.txt",
        truth: "teams.trainer.txt",
        truth_port: 6001,
        team: "Beta",
        unum: 2,
        goalie: false,
    },
    Run {
        name: "goalie.goalie",
        player: "goalie.goalie.txt",
        truth: "goalie.trainer.txt",
        truth_port: 6001,
        team: "Alpha",
        unum: 1,
        goalie: true,
    },
    Run {
        name: "goalie.beta_player",
        player: "goalie.beta_player.txt",
        truth: "goalie.trainer.txt",
        truth_port: 6001,
        team: "Beta",
        unum: 1,
        goalie: false,
    },
    Run {
        name: "short_game.alpha1",
        player: "short_game.alpha1.txt",
        truth: "short_game.coach_alpha.txt",
        truth_port: 6002,
        team: "Alpha",
        unum: 1,
        goalie: false,
    },
];

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// Is this see quantized (not after `gaussian_see`)? Quantized landmark distances are
/// multiples of 0.1.
fn quantized(see: &bridge::See) -> bool {
    see.objects
        .iter()
        .filter_map(|o| o.dist)
        .all(|d| ((d * 10.0).round() - d * 10.0).abs() < 1e-6)
}

#[test]
fn localization_matches_see_global() {
    let mut all_see = Vec::new();
    let mut all_world = Vec::new();
    let mut all_body = Vec::new();
    let mut worst_body = 0.0f64;
    for run in RUNS {
        let truth = truth(run.truth, run.truth_port, run.team, run.unum);
        let mut w = WorldState::new(WorldConfig {
            team_name: run.team.into(),
            goalie: run.goalie,
        });
        let (mut see_err, mut world_err, mut body_err) = (Vec::new(), Vec::new(), Vec::new());
        for m in server_messages(run.player, 6000) {
            w.handle_message(&m);
            let ServerMessage::See(see) = &m else {
                continue;
            };
            let Some(t) = truth.get(&see.time) else {
                continue;
            };
            if !quantized(see) {
                continue;
            }
            // The raw fit of this one see.
            let s = VisualSensor::parse(see, run.team);
            if let Some(e) = localize(&s, 0.01, None) {
                see_err.push((e.pos - t.pos).norm());
            }
            if w.me().pos_age == Some(0) {
                world_err.push((w.me().pos - t.pos).norm());
                let b = norm_deg(w.me().body - t.body).abs();
                body_err.push(b);
                worst_body = worst_body.max(b);
            }
        }
        assert!(
            see_err.len() >= 10,
            "{}: only {} sees with truth",
            run.name,
            see_err.len()
        );
        println!(
            "{:20} sees {:4}  see-only error median {:.3} p90 {:.3} max {:.3}  world median {:.3} p90 {:.3} max {:.3}  body median {:.2} max {:.2}",
            run.name,
            see_err.len(),
            pct(&mut see_err, 0.5),
            pct(&mut see_err, 0.9),
            pct(&mut see_err, 1.0),
            pct(&mut world_err, 0.5),
            pct(&mut world_err, 0.9),
            pct(&mut world_err, 1.0),
            pct(&mut body_err, 0.5),
            pct(&mut body_err, 1.0),
        );
        all_see.extend(see_err);
        all_world.extend(world_err);
        all_body.extend(body_err);
    }
    let (m, p90, mx) = (
        pct(&mut all_see, 0.5),
        pct(&mut all_see, 0.9),
        pct(&mut all_see, 1.0),
    );
    let (wm, wp90, wmx) = (
        pct(&mut all_world, 0.5),
        pct(&mut all_world, 0.9),
        pct(&mut all_world, 1.0),
    );
    let (bm, bmx) = (pct(&mut all_body, 0.5), pct(&mut all_body, 1.0));
    println!(
        "all: {} sees; see-only median {m:.3} p90 {p90:.3} max {mx:.3}; world median {wm:.3} p90 {wp90:.3} max {wmx:.3}; body median {bm:.2} max {bmx:.2}",
        all_see.len()
    );
    // Measured: see-only median 0.035 m, p90 0.067, max 0.134; body median 0.12, max
    // 0.54 degree (the truth's body is itself rounded to a degree).
    assert!(m < 0.1 && p90 < 0.2 && mx < 0.3, "see-only {m} {p90} {mx}");
    assert!(
        wm < 0.1 && wp90 < 0.2 && wmx < 0.3,
        "world {wm} {wp90} {wmx}"
    );
    assert!(bm < 0.5 && worst_body < 1.0, "body {bm} {worst_body}");
}

/// Between sees (a see every second cycle in normal view) the position is
/// dead-reckoned from sense_body's velocity.
#[test]
fn dead_reckoning_between_sees() {
    let mut errs = Vec::new();
    for run in RUNS {
        let truth = truth(run.truth, run.truth_port, run.team, run.unum);
        let mut w = WorldState::new(WorldConfig {
            team_name: run.team.into(),
            goalie: run.goalie,
        });
        for m in server_messages(run.player, 6000) {
            w.handle_message(&m);
            if m != ServerMessage::Think {
                continue;
            }
            w.update_before_decision();
            let Some(t) = truth.get(&w.time()) else {
                continue;
            };
            if w.me().pos_age.is_some_and(|a| a > 0) && w.me().pos_age < Some(4) {
                errs.push((w.me().pos - t.pos).norm());
            }
        }
    }
    let (m, p90, mx) = (
        pct(&mut errs, 0.5),
        pct(&mut errs, 0.9),
        pct(&mut errs, 1.0),
    );
    println!(
        "dead reckoning: {} cycles, median {m:.3} p90 {p90:.3} max {mx:.3}",
        errs.len()
    );
    assert!(errs.len() > 100);
    assert!(m < 0.15 && p90 < 0.4, "{m} {p90} {mx}");
}

/// The ball's position and velocity from the see (change values: rcssserver's
/// `calcVel`) against the trainer's true ball. Sees taken while the player had moved its
/// v19 focus point away (`change_focus`: distances then blend in the quantization error
/// of the distance from the focus point, up to +-5 % of it) are reported apart.
#[test]
fn ball_position_and_velocity_from_change_values() {
    let mut pos_err = Vec::new();
    let mut vel_err = Vec::new();
    let mut focus_pos_err = Vec::new();
    let mut focus_vel_err = Vec::new();
    let mut moving = 0;
    for run in RUNS {
        let bt = ball_truth(run.truth, run.truth_port);
        let mut w = WorldState::new(WorldConfig {
            team_name: run.team.into(),
            goalie: run.goalie,
        });
        let mut focused = false;
        for m in server_messages(run.player, 6000) {
            w.handle_message(&m);
            if let ServerMessage::SenseBody(sb) = &m {
                focused = sb.focus_point.is_some_and(|(d, _)| d > 0.0);
            }
            let ServerMessage::See(see) = &m else {
                continue;
            };
            if !quantized(see) {
                continue;
            }
            let Some((tp, tv)) = bt.get(&see.time) else {
                continue;
            };
            let Some(b) = w.ball() else { continue };
            let Some((dist, _)) = b.rel else { continue };
            let has_change = see
                .objects
                .iter()
                .any(|o| matches!(o.name, bridge::see::ObjectName::Ball) && o.change.is_some());
            if !has_change {
                continue;
            }
            let (pe, ve) = if focused {
                (&mut focus_pos_err, &mut focus_vel_err)
            } else {
                (&mut pos_err, &mut vel_err)
            };
            pe.push((b.pos.value - tp).norm() / dist.max(1.0));
            if let Some(v) = b.vel {
                ve.push((v.value - tv).norm());
                if tv.norm() > 0.5 && !focused {
                    moving += 1;
                }
            }
        }
    }
    let (pm, pmx) = (pct(&mut pos_err, 0.5), pct(&mut pos_err, 1.0));
    let (vm, v90, vmx) = (
        pct(&mut vel_err, 0.5),
        pct(&mut vel_err, 0.9),
        pct(&mut vel_err, 1.0),
    );
    println!(
        "ball: {} sees ({moving} of a ball faster than 0.5 m/cycle); position error / distance median {pm:.4} max {pmx:.4}; velocity error median {vm:.3} p90 {v90:.3} max {vmx:.3}",
        pos_err.len()
    );
    println!(
        "ball with a moved focus point: {} sees; position error / distance median {:.4} max {:.4}; velocity error median {:.3} max {:.3}",
        focus_pos_err.len(),
        pct(&mut focus_pos_err, 0.5),
        pct(&mut focus_pos_err, 1.0),
        pct(&mut focus_vel_err, 0.5),
        pct(&mut focus_vel_err, 1.0),
    );
    assert!(pos_err.len() >= 50 && moving >= 5);
    // Distance quantization is 0.1 in log space for the ball (about +-5 %).
    assert!(pm < 0.03 && pmx < 0.1, "{pm} {pmx}");
    assert!(vm < 0.05 && v90 < 0.15, "{vm} {v90} {vmx}");
}
