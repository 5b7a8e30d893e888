//! What the coach knows about the game, built from what the server sends (sans-io).
//!
//! An online coach (rcssserver `coach.cpp`, port 6002) with `(eye on)` receives
//! `see_global` every cycle and every referee message as `(hear T referee MSG)`; a
//! trainer (port 6001) hears the referee as `(hear referee T MSG)`. Either way
//! [`GameState::handle`] folds each message into play mode, cycle, score, team names and
//! positions, and reports the changes as [`GameEvent`]s.
//!
//! A coach that connects while a game is running (a restart) knows nothing of the past:
//! rcssserver tells a new online coach neither the play mode nor the score. So both are
//! `Option`s here. The cycle comes with the first `see_global` (or `(ok look)`), the play
//! mode with the next referee message, and each side's score with its next goal
//! (`goal_l_N` carries the new total). A coach that sees cycle 0 before the kick-off
//! knows the score is 0-0. [`GameState::restore`] fills in what a saved snapshot knew.

use bridge::see::GlobalObject;
use bridge::server_msg::{Heard, OkReply};
use bridge::{PlayMode, RefereeMsg, ServerMessage, Side};
use serde::{Deserialize, Serialize};

use crate::freeform::FreeformLimits;

/// The server parameters the coach needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GameParams {
    /// `half_time` in cycles (`half_time * 1000 / simulator_step`; 3000 by default).
    pub half_time_cycles: u32,
    /// `nr_normal_halfs` (2).
    pub normal_halves: u32,
    /// The freeform limits.
    pub freeform: FreeformLimits,
}

impl GameParams {
    /// From `server_param`. rcssserver's `ServerParam::halfTime()` converts the seconds of
    /// `half_time` to cycles with `simulator_step` (ms).
    pub fn from_server(p: &bridge::ServerParams) -> Self {
        GameParams {
            half_time_cycles: p.half_time_cycles(),
            normal_halves: u32::try_from(p.nr_normal_halfs.max(0)).unwrap_or(0),
            freeform: FreeformLimits::from_server(p),
        }
    }

    /// The end of regulation time, in cycles.
    pub fn normal_time_cycles(&self) -> u32 {
        self.half_time_cycles.saturating_mul(self.normal_halves)
    }
}

/// A change the coach reacts to.
#[derive(Debug, Clone, PartialEq)]
pub enum GameEvent {
    /// The play mode changed (or became known).
    PlayMode {
        /// The mode before, if known.
        from: Option<PlayMode>,
        /// The new mode.
        to: PlayMode,
        /// The cycle.
        cycle: u32,
    },
    /// A goal: `side` now has `score`.
    Goal {
        /// Who scored.
        side: Side,
        /// Their new total.
        score: u32,
        /// The cycle.
        cycle: u32,
    },
    /// The server's parameters arrived.
    Params(GameParams),
    /// Our side became known (from the online coach's init, or the team names).
    Side(Side),
}

/// The coach's view of the game.
#[derive(Debug, Clone, PartialEq)]
pub struct GameState {
    team: String,
    side: Option<Side>,
    left_name: Option<String>,
    right_name: Option<String>,
    cycle: Option<u32>,
    play_mode: Option<PlayMode>,
    score_left: Option<u32>,
    score_right: Option<u32>,
    last_play_on_start: Option<u32>,
    halves_over: u32,
    heard_referee: bool,
    params: Option<GameParams>,
    ours: [Option<(f64, f64)>; 11],
    ball: Option<(f64, f64)>,
}

/// What a snapshot restores (see [`GameState::restore`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GameSnapshot {
    /// The cycle of the snapshot.
    pub cycle: u32,
    /// Goals left and right.
    pub score: (u32, u32),
    /// Half times seen.
    pub halves_over: u32,
}

impl GameState {
    /// The state of a coach of `team` that has heard nothing yet.
    pub fn new(team: &str) -> Self {
        GameState {
            team: team.to_owned(),
            side: None,
            left_name: None,
            right_name: None,
            cycle: None,
            play_mode: None,
            score_left: None,
            score_right: None,
            last_play_on_start: None,
            halves_over: 0,
            heard_referee: false,
            params: None,
            ours: [None; 11],
            ball: None,
        }
    }

    /// Our team's name.
    pub fn team(&self) -> &str {
        &self.team
    }

    /// Our side, once known.
    pub fn side(&self) -> Option<Side> {
        self.side
    }

    /// Sets our side (the online coach's `(init l ok)` tells it).
    pub fn set_side(&mut self, side: Side) -> Option<GameEvent> {
        if self.side == Some(side) {
            return None;
        }
        self.side = Some(side);
        Some(GameEvent::Side(side))
    }

    /// The last cycle seen, if any.
    pub fn cycle(&self) -> Option<u32> {
        self.cycle
    }

    /// The play mode, once known.
    pub fn play_mode(&self) -> Option<PlayMode> {
        self.play_mode
    }

    /// The cycle play last went on (rcssserver's `lastPlayOnStart`), if seen.
    pub fn last_play_on_start(&self) -> Option<u32> {
        self.last_play_on_start
    }

    /// How many half times have passed.
    pub fn halves_over(&self) -> u32 {
        self.halves_over
    }

    /// The server parameters, once received.
    pub fn params(&self) -> Option<&GameParams> {
        self.params.as_ref()
    }

    /// The team names, left and right, as far as known.
    pub fn team_names(&self) -> (Option<&str>, Option<&str>) {
        (self.left_name.as_deref(), self.right_name.as_deref())
    }

    /// Goals (ours, theirs), when both are known.
    pub fn score(&self) -> Option<(u32, u32)> {
        let (l, r) = (self.score_left?, self.score_right?);
        match self.side? {
            Side::Left => Some((l, r)),
            Side::Right => Some((r, l)),
        }
    }

    /// Goals left and right as far as known.
    pub fn score_by_side(&self) -> (Option<u32>, Option<u32>) {
        (self.score_left, self.score_right)
    }

    /// Our goals minus theirs, when both are known.
    pub fn goal_difference(&self) -> Option<i32> {
        self.score().map(|(o, t)| {
            i32::try_from(o).unwrap_or(i32::MAX) - i32::try_from(t).unwrap_or(i32::MAX)
        })
    }

    /// Cycles left in regulation time, when the cycle and the parameters are known.
    pub fn cycles_remaining(&self) -> Option<u32> {
        Some(
            self.params?
                .normal_time_cycles()
                .saturating_sub(self.cycle?),
        )
    }

    /// Our player `unum`'s position in the last global view.
    pub fn our_player(&self, unum: u8) -> Option<(f64, f64)> {
        self.ours
            .get(usize::from(unum).checked_sub(1)?)
            .copied()
            .flatten()
    }

    /// The ball's position in the last global view.
    pub fn ball(&self) -> Option<(f64, f64)> {
        self.ball
    }

    /// Fills in what a snapshot of this game knew (a restarted coach). Ignored when the
    /// snapshot is from later than the server's clock, which means another game.
    pub fn restore(&mut self, s: &GameSnapshot) -> bool {
        if self.cycle.is_some_and(|c| c < s.cycle) {
            return false;
        }
        self.score_left = Some(s.score.0);
        self.score_right = Some(s.score.1);
        self.halves_over = s.halves_over;
        true
    }

    /// What a snapshot needs, when the score is known.
    pub fn snapshot(&self) -> Option<GameSnapshot> {
        Some(GameSnapshot {
            cycle: self.cycle?,
            score: (self.score_left?, self.score_right?),
            halves_over: self.halves_over,
        })
    }

    fn see_time(&mut self, time: u32) {
        if self.cycle.is_none()
            && time == 0
            && self.score_left.is_none()
            && self.score_right.is_none()
        {
            // Cycle 0: before the first kick-off nobody can have scored.
            self.score_left = Some(0);
            self.score_right = Some(0);
        }
        self.cycle = Some(self.cycle.map_or(time, |c| c.max(time)));
    }

    fn set_mode(&mut self, to: PlayMode, cycle: u32, out: &mut Vec<GameEvent>) {
        let from = self.play_mode;
        if from == Some(to) {
            return;
        }
        if to == PlayMode::PlayOn {
            self.last_play_on_start = Some(cycle);
        }
        self.play_mode = Some(to);
        out.push(GameEvent::PlayMode { from, to, cycle });
    }

    fn referee(&mut self, time: u32, msg: &RefereeMsg, out: &mut Vec<GameEvent>) {
        self.see_time(time);
        self.heard_referee = true;
        match msg {
            RefereeMsg::PlayMode(m) => self.set_mode(*m, time, out),
            RefereeMsg::Goal { side, score } => {
                match side {
                    Side::Left => self.score_left = Some(*score),
                    Side::Right => self.score_right = Some(*score),
                }
                out.push(GameEvent::Goal {
                    side: *side,
                    score: *score,
                    cycle: time,
                });
                // rcssserver sends `goal_l_N` instead of the `goal_l` play mode.
                let mode = match side {
                    Side::Left => PlayMode::AfterGoalL,
                    Side::Right => PlayMode::AfterGoalR,
                };
                self.set_mode(mode, time, out);
            }
            RefereeMsg::HalfTime => {
                // rcssserver says `half_time` and then `before_kick_off`; the break is a
                // mode of its own here so that it is one sync point, as DESIGN.md counts.
                self.halves_over += 1;
                self.set_mode(PlayMode::FirstHalfOver, time, out);
            }
            RefereeMsg::TimeUp | RefereeMsg::TimeUpWithoutATeam => {
                self.set_mode(PlayMode::TimeOver, time, out)
            }
            _ => {}
        }
    }

    fn global(&mut self, time: u32, objects: &[GlobalObject], out: &mut Vec<GameEvent>) {
        self.see_time(time);
        if self.play_mode.is_none() && time == 0 && !self.heard_referee {
            // Cycle 0 and no referee message yet: the game has not started, and the
            // initial play mode is before_kick_off (rcssserver sends no message for it).
            self.set_mode(PlayMode::BeforeKickOff, 0, out);
        }
        let ours = self.team.as_str();
        for o in objects {
            match o {
                GlobalObject::Ball { pos, .. } => self.ball = Some(*pos),
                GlobalObject::Player(p) if p.team.as_str() == ours => {
                    if let Some(slot) = usize::from(p.unum)
                        .checked_sub(1)
                        .and_then(|i| self.ours.get_mut(i))
                    {
                        *slot = Some(p.pos);
                    }
                }
                _ => {}
            }
        }
    }

    /// Folds one server message in and returns what changed.
    pub fn handle(&mut self, msg: &ServerMessage) -> Vec<GameEvent> {
        let mut out = Vec::new();
        match msg {
            ServerMessage::InitCoach { side } => out.extend(self.set_side(*side)),
            ServerMessage::ServerParam(p) => {
                let gp = GameParams::from_server(p);
                self.params = Some(gp);
                out.push(GameEvent::Params(gp));
            }
            ServerMessage::SeeGlobal(g) => self.global(g.time, &g.objects, &mut out),
            ServerMessage::Ok(OkReply::Look(g)) => self.global(g.time, &g.objects, &mut out),
            ServerMessage::Hear {
                time,
                heard: Heard::Referee(r),
            } => self.referee(*time, r, &mut out),
            ServerMessage::HearRefereeTrainer { time, msg } => self.referee(*time, msg, &mut out),
            ServerMessage::Ok(OkReply::TeamNames { left, right }) => {
                self.left_name = left.as_ref().map(|s| s.to_string());
                self.right_name = right.as_ref().map(|s| s.to_string());
                let side = if self.left_name.as_deref() == Some(self.team.as_str()) {
                    Some(Side::Left)
                } else if self.right_name.as_deref() == Some(self.team.as_str()) {
                    Some(Side::Right)
                } else {
                    None
                };
                if let Some(s) = side {
                    out.extend(self.set_side(s));
                }
            }
            _ => {}
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(line: &str) -> ServerMessage {
        ServerMessage::decode(line.as_bytes()).unwrap().message
    }

    #[test]
    fn referee_messages_drive_mode_score_and_halves() {
        let mut g = GameState::new("Alpha");
        g.handle(&decode("(init l ok)"));
        assert_eq!(g.side(), Some(Side::Left));
        assert!(g.score().is_none());
        g.handle(&decode("(hear 0 referee kick_off_l)"));
        assert_eq!(g.score(), Some((0, 0)));
        g.handle(&decode("(hear 3 referee play_on)"));
        assert_eq!(g.last_play_on_start(), Some(3));
        let ev = g.handle(&decode("(hear 63 referee goal_r_1)"));
        assert_eq!(g.score(), Some((0, 1)));
        assert_eq!(g.goal_difference(), Some(-1));
        assert_eq!(g.play_mode(), Some(PlayMode::AfterGoalR));
        assert!(matches!(
            ev[0],
            GameEvent::Goal {
                side: Side::Right,
                score: 1,
                cycle: 63
            }
        ));
        g.handle(&decode("(hear 100 referee half_time)"));
        assert_eq!(g.play_mode(), Some(PlayMode::FirstHalfOver));
        assert_eq!(g.halves_over(), 1);
        g.handle(&decode("(hear 200 referee time_up)"));
        assert_eq!(g.play_mode(), Some(PlayMode::TimeOver));
    }

    #[test]
    fn a_late_coach_knows_neither_mode_nor_score() {
        let mut g = GameState::new("Alpha");
        g.handle(&decode("(init r ok)"));
        g.handle(&decode(
            "(see_global 1234 ((g r) 52.5 0) ((b) 1 2 0 0) ((p \"Alpha\" 7) -10 5 0 0 0 0))",
        ));
        assert_eq!(g.cycle(), Some(1234));
        assert_eq!(g.play_mode(), None);
        assert_eq!(g.score(), None);
        assert_eq!(g.our_player(7), Some((-10.0, 5.0)));
        assert_eq!(g.ball(), Some((1.0, 2.0)));
        // A goal tells one side's total; the other stays unknown.
        g.handle(&decode("(hear 1300 referee goal_r_2)"));
        assert_eq!(g.score_by_side(), (None, Some(2)));
        assert_eq!(g.goal_difference(), None);
        // A snapshot from this game fills in the rest; one from the future is refused.
        assert!(!g.restore(&GameSnapshot {
            cycle: 5000,
            score: (1, 2),
            halves_over: 1
        }));
        assert!(g.restore(&GameSnapshot {
            cycle: 1200,
            score: (1, 2),
            halves_over: 0
        }));
        assert_eq!(g.goal_difference(), Some(1));
    }

    #[test]
    fn team_names_give_a_trainer_its_side() {
        let mut g = GameState::new("Beta");
        let ev = g.handle(&decode("(ok team_names (team l Alpha) (team r Beta))"));
        assert_eq!(ev, vec![GameEvent::Side(Side::Right)]);
        assert_eq!(g.team_names(), (Some("Alpha"), Some("Beta")));
        g.handle(&decode("(hear referee 10 goal_l_1)"));
        assert_eq!(g.score_by_side(), (Some(1), None));
    }

    #[test]
    fn cycles_remaining_uses_server_params() {
        let mut g = GameState::new("Alpha");
        let sp = bridge::ServerParams {
            half_time: 10,
            ..Default::default()
        };
        g.handle(&ServerMessage::ServerParam(Box::new(sp)));
        assert_eq!(g.params().map(|p| p.normal_time_cycles()), Some(200));
        g.handle(&decode("(see_global 150 ((b) 0 0 0 0))"));
        assert_eq!(g.cycles_remaining(), Some(50));
    }
}
