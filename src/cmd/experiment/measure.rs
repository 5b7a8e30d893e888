//! Per-game measures, from the game log and the players' own match logs only (never
//! from what the opponent says). Pure: the caller reads the files.
//!
//! From the `.rcg` (every show of play_on):
//! - ball in each half: the share of play_on cycles with the ball in the left half;
//! - possession: the share of play_on cycles since the last touch (kick, tackle or
//!   catch, from the players' command counters) that the last toucher's team had it;
//! - shots: kicks after which the ball heads into the other goal's mouth (1 m of slack
//!   each side of the posts) fast enough to reach the goal line (a ball rolls at most
//!   v / (1 - ball_decay), rcssserver's `ball_decay` 0.94);
//! - passes: the other kicks; tried when someone else touches the ball next (or play
//!   stops), completed when that someone is a teammate. A player's own next touch is a
//!   dribble and not counted.
//!
//! From the match logs (one per player, `agents::match_log`), over play_on cycles:
//! - formation-belief consistency: the share of cycles in which all eleven believe in the
//!   same formation;
//! - role coverage: the share of cycles in which the eleven play eleven different
//!   positions;
//! - formation switches: for each switch (a player believing in a formation the team did
//!   not), the cycles until all eleven believe in it;
//! - bus messages sent, delivered and dropped (sender and receiver side) per kind.

use agents::match_log::PlayerLog;
use bridge::rcg::Frame;
use bridge::{PlayMode, Side};

/// rcssserver's default `ball_decay`.
const BALL_DECAY: f64 = 0.94;
/// Half rcssserver's default `goal_width` (14.02 m), plus a metre of slack.
const GOAL_HALF_WIDTH: f64 = 7.01 + 1.0;
const PITCH_HALF_LENGTH: f64 = 52.5;
/// The command counters in a show's `(c ...)`: kick, dash, turn, catch, move, turn_neck,
/// change_view, say, tackle, pointto, attentionto (rcssserver's `Player::counts`).
const KICK: usize = 0;
const CATCH: usize = 3;
const TACKLE: usize = 8;

/// The in-play message kinds counted per game.
pub const BUS_KINDS: [config::comms::MessageKind; 5] = [
    config::comms::MessageKind::Ball,
    config::comms::MessageKind::Intent,
    config::comms::MessageKind::RoleSwitch,
    config::comms::MessageKind::Mark,
    config::comms::MessageKind::Pass,
];

/// One team's measures in one game.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TeamMeasures {
    pub goals: u32,
    /// % of play_on cycles with the ball in this team's own half.
    pub ball_own_half: f64,
    /// % of play_on cycles this team had the ball (last touch).
    pub possession: f64,
    pub shots: u32,
    pub passes: u32,
    pub passes_completed: u32,
    /// % of play_on cycles all eleven agreed on the formation (None without match logs).
    pub belief_consistency: Option<f64>,
    /// % of play_on cycles with every position filled.
    pub role_coverage: Option<f64>,
    /// Formation switches seen, and the cycles each took until all eleven had it
    /// (None: never all eleven).
    pub switches: Vec<Option<u32>>,
    /// Per [`BUS_KINDS`]: (sent, delivered, dropped), summed over the players.
    pub bus: [(u64, u64, u64); 5],
    /// Deterministic delivery's timed-out rounds, summed over the players.
    pub lockstep_timeouts: u64,
}

/// Both teams' measures.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GameMeasures {
    pub left: TeamMeasures,
    pub right: TeamMeasures,
    /// The play_on cycles measured.
    pub play_on_cycles: u32,
}

/// The play_on frames, one per game cycle (the last show of a cycle).
fn play_on(frames: &[Frame]) -> Vec<&Frame> {
    let mut out: Vec<&Frame> = Vec::new();
    for f in frames {
        if f.play_mode != PlayMode::PlayOn {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.show.time == f.show.time => *last = f,
            _ => out.push(f),
        }
    }
    out
}

/// Who touched the ball at a frame, from the counters' increase over the frame before:
/// side, uniform number, whether it was a kick, and where the player stood before it.
pub(crate) fn touchers(prev: &Frame, cur: &Frame) -> Vec<(Side, u8, bool, (f64, f64))> {
    let mut out = Vec::new();
    for p in &cur.show.players {
        let Some(q) = prev
            .show
            .players
            .iter()
            .find(|q| q.side == p.side && q.unum == p.unum)
        else {
            continue;
        };
        let up = |k: usize| {
            p.counts.get(k).copied().unwrap_or(0) > q.counts.get(k).copied().unwrap_or(0)
        };
        if up(KICK) || up(TACKLE) || up(CATCH) {
            out.push((p.side, p.unum, up(KICK), (q.x, q.y)));
        }
    }
    out
}

/// Does the ball, as it is in `f`, head into the goal `side` defends, fast enough?
fn on_target(f: &Frame, defending: Side) -> bool {
    let b = &f.show.ball;
    let goal_x = match defending {
        Side::Left => -PITCH_HALF_LENGTH,
        Side::Right => PITCH_HALF_LENGTH,
    };
    let dx = goal_x - b.x;
    if b.vx == 0.0 || dx.signum() != b.vx.signum() {
        return false;
    }
    let t = dx / b.vx;
    let y = b.y + b.vy * t;
    if y.abs() > GOAL_HALF_WIDTH {
        return false;
    }
    let reach = b.vx.hypot(b.vy) / (1.0 - BALL_DECAY);
    dx.hypot(y - b.y) <= reach
}

fn other(s: Side) -> Side {
    match s {
        Side::Left => Side::Right,
        Side::Right => Side::Left,
    }
}

fn team_mut(m: &mut GameMeasures, s: Side) -> &mut TeamMeasures {
    match s {
        Side::Left => &mut m.left,
        Side::Right => &mut m.right,
    }
}

/// The measures a game log gives; `logs` are the players' match logs (any number, of
/// either team; a team with fewer than eleven gets no belief measures).
pub fn measure(frames: &[Frame], logs: &[PlayerLog]) -> GameMeasures {
    let mut m = GameMeasures::default();
    if let Some(last) = frames.last() {
        m.left.goals = last.team.score_l;
        m.right.goals = last.team.score_r;
    }
    let on = play_on(frames);
    m.play_on_cycles = on.len() as u32;
    let n = on.len().max(1) as f64;
    let in_left = on.iter().filter(|f| f.show.ball.x < 0.0).count() as f64;
    m.left.ball_own_half = 100.0 * in_left / n;
    m.right.ball_own_half = if on.is_empty() {
        0.0
    } else {
        100.0 - m.left.ball_own_half
    };

    // Touches, in order, over all frames (a touch can end play: a goal, out of bounds).
    let mut owner: Option<Side> = None;
    let mut poss = [0u32; 2];
    // The kick waiting for the next touch: (side, unum).
    let mut pending: Option<(Side, u8)> = None;
    for w in frames.windows(2) {
        let (prev, cur) = (&w[0], &w[1]);
        if prev.play_mode == PlayMode::PlayOn && cur.play_mode != PlayMode::PlayOn {
            // Play stopped with a pass in the air: tried, not completed.
            if let Some((s, _)) = pending.take() {
                team_mut(&mut m, s).passes += 1;
            }
        }
        for (s, u, kicked, _) in touchers(prev, cur) {
            if let Some((ps, pu)) = pending
                && (ps, pu) != (s, u)
            {
                let t = team_mut(&mut m, ps);
                t.passes += 1;
                if ps == s {
                    t.passes_completed += 1;
                }
                pending = None;
            }
            owner = Some(s);
            if kicked && cur.play_mode == PlayMode::PlayOn {
                if on_target(cur, other(s)) {
                    team_mut(&mut m, s).shots += 1;
                    pending = None;
                } else if pending.is_none() {
                    pending = Some((s, u));
                }
            }
        }
        if cur.play_mode == PlayMode::PlayOn
            && prev.show.time != cur.show.time
            && let Some(o) = owner
        {
            poss[usize::from(o == Side::Right)] += 1;
        }
    }
    let total = f64::from(poss[0] + poss[1]).max(1.0);
    m.left.possession = 100.0 * f64::from(poss[0]) / total;
    m.right.possession = 100.0 * f64::from(poss[1]) / total;

    for (side, t) in [(Side::Left, &mut m.left), (Side::Right, &mut m.right)] {
        let mine: Vec<&PlayerLog> = logs.iter().filter(|l| l.side == side.as_str()).collect();
        for l in &mine {
            if let Some(c) = l.bus.as_ref().or(l.say.as_ref()) {
                for (k, kind) in BUS_KINDS.iter().enumerate() {
                    let kc = c.kind(*kind);
                    t.bus[k].0 += kc.sent;
                    t.bus[k].1 += kc.delivered;
                    t.bus[k].2 += kc.send_dropped + kc.receive_dropped;
                }
            }
            if let Some(ls) = l.lockstep {
                t.lockstep_timeouts += ls.timeouts;
            }
        }
        if mine.len() < 11 {
            continue;
        }
        let times: Vec<u32> = on.iter().map(|f| f.show.time).collect();
        let mut agree = 0usize;
        let mut covered = 0usize;
        for &time in &times {
            let first = mine[0].formation_at(time);
            if first.is_some() && mine.iter().all(|l| l.formation_at(time) == first) {
                agree += 1;
            }
            let mut seen = [false; 12];
            for l in &mine {
                if let Some(p) = l.position_at(time)
                    && (1..=11).contains(&p)
                {
                    seen[usize::from(p)] = true;
                }
            }
            if seen[1..].iter().all(|s| *s) {
                covered += 1;
            }
        }
        let nt = times.len().max(1) as f64;
        t.belief_consistency = Some(100.0 * agree as f64 / nt);
        t.role_coverage = Some(100.0 * covered as f64 / nt);
        t.switches = switches(&mine);
    }
    m
}

/// Each formation switch (the first time a player believes in a formation the team as a
/// whole did not) and the cycles until all of them believe in it.
fn switches(team: &[&PlayerLog]) -> Vec<Option<u32>> {
    // Every change, in time order.
    let mut changes: Vec<(u32, &str)> = team
        .iter()
        .flat_map(|l| l.formation.iter().map(|(t, f)| (*t, f.as_str())))
        .collect();
    changes.sort();
    let end = team.iter().map(|l| l.cycles).max().unwrap_or(0);
    let consensus_at = |t: u32| -> Option<&str> {
        let f = team[0].formation_at(t)?;
        team.iter()
            .all(|l| l.formation_at(t) == Some(f))
            .then_some(f)
    };
    let mut out = Vec::new();
    let mut current: Option<&str> = None;
    let mut k = 0;
    while k < changes.len() {
        let (t0, f) = changes[k];
        k += 1;
        if current.is_none() {
            // The starting formation: not a switch.
            if let Some(c) = consensus_at(t0) {
                current = Some(c);
            }
            continue;
        }
        if Some(f) == current {
            continue;
        }
        // A switch to f began at t0: when do all believe it?
        let done = changes[k - 1..]
            .iter()
            .map(|(t, _)| *t)
            .chain(std::iter::once(end))
            .find(|&t| t >= t0 && consensus_at(t) == Some(f));
        out.push(done.map(|t| t - t0));
        current = Some(f);
        // Skip the rest of this switch's own changes.
        if let Some(t1) = done {
            while k < changes.len() && changes[k].0 <= t1 {
                k += 1;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use bridge::rcg::{Show, ShowBall, ShowPlayer, TeamInfo};

    fn player(side: Side, unum: u8, x: f64, kicks: u32) -> ShowPlayer {
        ShowPlayer {
            side,
            unum,
            type_id: 0,
            state: 1,
            x,
            y: 0.0,
            vx: 0.0,
            vy: 0.0,
            body: 0.0,
            neck: 0.0,
            arm: None,
            high_quality: true,
            view_width: 90.0,
            focus_point: None,
            stamina: None,
            focus: None,
            counts: vec![kicks, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
        }
    }

    fn frame(time: u32, ball: (f64, f64, f64, f64), kicks: [u32; 3], score: (u32, u32)) -> Frame {
        Frame {
            show: Show {
                time,
                play_mode: None,
                team: None,
                ball: ShowBall {
                    x: ball.0,
                    y: ball.1,
                    vx: ball.2,
                    vy: ball.3,
                },
                players: vec![
                    player(Side::Left, 1, -10.0, kicks[0]),
                    player(Side::Left, 2, 0.0, kicks[1]),
                    player(Side::Right, 1, 10.0, kicks[2]),
                ],
            },
            play_mode: PlayMode::PlayOn,
            team: TeamInfo {
                score_l: score.0,
                score_r: score.1,
                ..TeamInfo::default()
            },
            msgs: Vec::new(),
        }
    }

    #[test]
    fn passes_shots_possession_and_halves() {
        let frames = vec![
            frame(1, (-10.0, 0.0, 0.0, 0.0), [0, 0, 0], (0, 0)),
            // l1 passes to l2.
            frame(2, (-9.0, 0.0, 1.0, 0.0), [1, 0, 0], (0, 0)),
            frame(3, (-1.0, 0.0, 0.5, 0.0), [1, 0, 0], (0, 0)),
            frame(4, (0.0, 0.0, 0.0, 0.0), [1, 1, 0], (0, 0)),
            // l2 shoots: 2.5 m/cycle along x from x=10 reaches 52.5 (2.5/0.06 = 41.7 m)
            frame(5, (11.0, 0.0, 2.5, 0.0), [1, 2, 0], (0, 0)),
            // r1 then kicks it away: a pass that nobody completes before play stops.
            frame(6, (12.0, 0.0, -1.0, 0.0), [1, 2, 1], (0, 0)),
            frame(7, (11.0, 0.0, -1.0, 0.0), [1, 2, 1], (0, 0)),
        ];
        let mut last = frame(8, (11.0, 0.0, 0.0, 0.0), [1, 2, 1], (1, 0));
        last.play_mode = PlayMode::KickInL;
        let mut all = frames.clone();
        all.push(last);
        let m = measure(&all, &[]);
        assert_eq!(m.left.goals, 1);
        assert_eq!(m.play_on_cycles, 7);
        assert_eq!((m.left.passes, m.left.passes_completed), (1, 1));
        assert_eq!(m.left.shots, 1);
        assert_eq!((m.right.passes, m.right.passes_completed), (1, 0));
        assert_eq!(m.right.shots, 0);
        // Ball in the left half at times 1..=3 of 7 (x < 0); x = 0 counts as right.
        assert!((m.left.ball_own_half - 300.0 / 7.0).abs() < 1e-9);
        // Possession from time 2 (l), 6 and 7 (r): l has 4 of 6 counted cycles.
        assert!(
            (m.left.possession - 400.0 / 6.0).abs() < 1e-9,
            "{}",
            m.left.possession
        );
        assert!(m.left.belief_consistency.is_none());
    }

    #[test]
    fn a_wide_or_short_kick_is_no_shot() {
        let wide = frame(5, (40.0, 0.0, 1.0, 1.0), [1, 0, 0], (0, 0));
        assert!(!on_target(&wide, Side::Right));
        let short = frame(5, (0.0, 0.0, 1.0, 0.0), [1, 0, 0], (0, 0));
        assert!(
            !on_target(&short, Side::Right),
            "1 m/cycle rolls 16.7 m, not 52.5"
        );
        let back = frame(5, (40.0, 0.0, -2.0, 0.0), [1, 0, 0], (0, 0));
        assert!(!on_target(&back, Side::Right));
        assert!(!on_target(&back, Side::Left), "92.5 m is out of reach");
    }

    fn log(side: Side, unum: u8, formation: &[(u32, &str)], cycles: u32) -> PlayerLog {
        let mut l = PlayerLog::new("T", unum, side);
        l.formation = formation.iter().map(|(t, f)| (*t, f.to_string())).collect();
        l.position = vec![(0, unum)];
        l.cycles = cycles;
        l
    }

    #[test]
    fn beliefs_coverage_and_switch_adoption() {
        let frames: Vec<Frame> = (1..=20)
            .map(|t| frame(t, (-1.0, 0.0, 0.0, 0.0), [0, 0, 0], (0, 0)))
            .collect();
        // Ten switch at 10, the eleventh at 14: a switch adopted in 4 cycles.
        let mut logs: Vec<PlayerLog> = (1..=10)
            .map(|u| log(Side::Left, u, &[(0, "442"), (10, "433")], 20))
            .collect();
        logs.push(log(Side::Left, 11, &[(0, "442"), (14, "433")], 20));
        let m = measure(&frames, &logs);
        // Disagreement at times 10..=13: 4 of 20 cycles.
        assert_eq!(m.left.belief_consistency, Some(80.0));
        assert_eq!(m.left.role_coverage, Some(100.0));
        assert_eq!(m.left.switches, vec![Some(4)]);
        assert!(
            m.right.belief_consistency.is_none(),
            "no logs for the right team"
        );
        // Two players on one position: coverage falls.
        logs[3].position = vec![(0, 4), (15, 5)];
        let m = measure(&frames, &logs);
        assert_eq!(m.left.role_coverage, Some(70.0));
    }

    #[test]
    fn a_switch_never_completed_is_none() {
        let frames: Vec<Frame> = (1..=20)
            .map(|t| frame(t, (-1.0, 0.0, 0.0, 0.0), [0, 0, 0], (0, 0)))
            .collect();
        let mut logs: Vec<PlayerLog> = (1..=10)
            .map(|u| log(Side::Left, u, &[(0, "442"), (10, "433")], 20))
            .collect();
        logs.push(log(Side::Left, 11, &[(0, "442")], 20));
        let m = measure(&frames, &logs);
        assert_eq!(m.left.switches, vec![None]);
    }
}
