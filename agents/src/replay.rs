//! Replaying a recorded player transcript through a fresh agent, for the decision-time
//! benchmark: the same percepts in the same order, the agent's decision timed from the
//! last percept of the cycle (`(think)` in synch mode) to the commands being ready.
//!
//! Recording is the runtime's `--record FILE` (the fixture transcript format: `<` lines
//! received, `>` lines sent), so a benchmark runs over a real match without a server.

use std::time::{Duration, Instant};

use bridge::transcript::{Direction, TranscriptLine};
use bridge::{PlayerCommand, ServerMessage};
use config::Agreement;

use crate::agent::Agent;
use crate::team::behaviours::Inbox;
use crate::world::{WorldConfig, WorldState};

/// The outcome of a replay.
#[derive(Debug, Clone, Default)]
pub struct ReplayTimes {
    /// Wall time of each decision (world update before the decision + internal and
    /// external behaviours + encoding the commands).
    pub decisions: Vec<Duration>,
    /// Time spent decoding and absorbing percepts, per cycle.
    pub percepts: Vec<Duration>,
    pub undecodable: usize,
}

/// Replay one player's transcript. The team name and goalie flag come from its
/// `(init ...)` line.
pub fn replay(lines: &[TranscriptLine], agreement: &Agreement, rigid: bool) -> ReplayTimes {
    let mut team = String::from("lockerroom");
    let mut goalie = false;
    for l in lines.iter().filter(|l| l.direction == Direction::ToServer) {
        if let Ok(d) = PlayerCommand::decode_all(&l.payload)
            && let Some(PlayerCommand::Init {
                team: t, goalie: g, ..
            }) = d.message.first()
        {
            team = t.to_string();
            goalie = *g;
            break;
        }
    }
    let world = WorldState::new(WorldConfig {
        team_name: team,
        goalie,
    });
    let mut agent: Option<Agent> = None;
    let mut pending_world = Some(world);
    let mut out = ReplayTimes::default();
    let mut percept_time = Duration::ZERO;
    let mut buf = Vec::with_capacity(256);
    for l in lines
        .iter()
        .filter(|l| l.direction == Direction::FromServer)
    {
        let t0 = Instant::now();
        let msg = match ServerMessage::decode(&l.payload) {
            Ok(d) => d.message,
            Err(_) => {
                out.undecodable += 1;
                continue;
            }
        };
        if agent.is_none() {
            if let ServerMessage::InitPlayer {
                side,
                unum,
                play_mode,
            } = &msg
                && let Some(mut w) = pending_world.take()
            {
                w.handle_init(*side, *unum, *play_mode);
                agent = Some(Agent::new(w, agreement.clone(), *unum, goalie, rigid));
            }
            continue;
        }
        let Some(a) = agent.as_mut() else { continue };
        a.world.handle_message(&msg);
        percept_time += t0.elapsed();
        if matches!(msg, ServerMessage::Think) {
            let t1 = Instant::now();
            a.world.update_before_decision();
            let (decision, _out) = a.decide(Inbox::default());
            buf.clear();
            for c in decision.commands.to_player_commands() {
                c.encode(&mut buf);
            }
            a.world.commands_sent(&decision.commands);
            out.decisions.push(t1.elapsed());
            out.percepts.push(percept_time);
            percept_time = Duration::ZERO;
        }
    }
    out
}

/// The q-quantile (0..=1) of durations, in microseconds.
pub fn quantile_us(v: &[Duration], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s: Vec<f64> = v.iter().map(|d| d.as_secs_f64() * 1e6).collect();
    s.sort_by(f64::total_cmp);
    let i = ((s.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    s[i]
}
