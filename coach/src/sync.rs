//! Sync-point detection (sans-io): which play-mode changes open, change or close a
//! synchronization point.
//!
//! DESIGN.md: a sync point is any phase where full communication is allowed: before
//! kick-off, half time, after a goal, and, if the agreement says so
//! (`protocol.stoppages_are_sync_points`), any other non-`play_on` stoppage. The
//! classification of rcssserver's play modes is the bus's ([`bus::PlayMode::from_rcss`]),
//! so the coach, the shaper and the players agree on what a sync point is.
//!
//! One sync point can span several play modes (`half_time`, `before_kick_off`,
//! `kick_off_r`): the first opens it ([`Transition::Begins`]), the others change its kind
//! ([`Transition::Changes`]), and the next non-sync mode closes it ([`Transition::Ends`]).

use bridge::PlayMode;
use bus::PlayMode as SyncMode;

/// A sync point as the coach announces it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyncPoint {
    /// The kind, as the bus classifies play modes.
    pub kind: SyncMode,
    /// The rcssserver play mode.
    pub mode: PlayMode,
    /// The cycle.
    pub cycle: u32,
}

/// What a play-mode change does to the sync point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// A sync point opens.
    Begins(SyncPoint),
    /// The sync point goes on in another mode (half time, then before kick-off).
    Changes(SyncPoint),
    /// Play resumes (or a stoppage that is not a sync point starts).
    Ends {
        /// The new mode.
        mode: PlayMode,
        /// The cycle.
        cycle: u32,
    },
}

/// Tracks whether the game is at a sync point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SyncTracker {
    stoppages_are_sync_points: bool,
    open: Option<SyncPoint>,
    known: bool,
}

impl SyncTracker {
    /// A tracker that has seen no play mode yet; `stoppages_are_sync_points` is the
    /// agreement's flag.
    pub fn new(stoppages_are_sync_points: bool) -> Self {
        SyncTracker {
            stoppages_are_sync_points,
            open: None,
            known: false,
        }
    }

    /// Changes the stoppage flag (a new agreement in force).
    pub fn set_stoppages_are_sync_points(&mut self, yes: bool) {
        self.stoppages_are_sync_points = yes;
    }

    /// The open sync point, if any.
    pub fn current(&self) -> Option<SyncPoint> {
        self.open
    }

    /// Whether a play mode is a sync point under the current flag.
    pub fn is_sync(&self, mode: PlayMode) -> bool {
        SyncMode::from_rcss(mode.as_str()).is_sync_point(self.stoppages_are_sync_points)
    }

    /// Feeds a play-mode change at `cycle`.
    pub fn handle_play_mode(&mut self, mode: PlayMode, cycle: u32) -> Option<Transition> {
        let kind = SyncMode::from_rcss(mode.as_str());
        let first = !self.known;
        self.known = true;
        if kind.is_sync_point(self.stoppages_are_sync_points) {
            let p = SyncPoint { kind, mode, cycle };
            let was = self.open.replace(p);
            Some(match was {
                None => Transition::Begins(p),
                Some(_) => Transition::Changes(p),
            })
        } else if self.open.take().is_some() || first {
            Some(Transition::Ends { mode, cycle })
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{GameEvent, GameState};
    use bridge::transcript::{self, Direction};

    /// Runs a recorded online-coach transcript through the game state and the tracker.
    fn transitions(file: &str, stoppages: bool) -> Vec<Transition> {
        let path = format!(
            "{}/../../shared/fixtures/rcssserver/{file}",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let lines = transcript::parse(&text).unwrap();
        let mut game = GameState::new("Alpha");
        let mut sync = SyncTracker::new(stoppages);
        let mut out = Vec::new();
        for l in lines
            .iter()
            .filter(|l| l.direction == Direction::FromServer)
        {
            let Ok(d) = bridge::ServerMessage::decode(&l.payload) else {
                continue;
            };
            for ev in game.handle(&d.message) {
                if let GameEvent::PlayMode { to, cycle, .. } = ev {
                    out.extend(sync.handle_play_mode(to, cycle));
                }
            }
        }
        out
    }

    fn begins(kind: SyncMode, mode: PlayMode, cycle: u32) -> Transition {
        Transition::Begins(SyncPoint { kind, mode, cycle })
    }

    fn changes(kind: SyncMode, mode: PlayMode, cycle: u32) -> Transition {
        Transition::Changes(SyncPoint { kind, mode, cycle })
    }

    #[test]
    fn the_short_game_has_kick_off_goal_half_time_and_end() {
        // rcssserver 19, 100-cycle halves: before_kick_off (the first see_global, at
        // cycle 0), kick_off_l, play_on at 3, goal_l_1 at 63 and kick_off_r, which nobody
        // took, so the sync point lasts into half time at 100; before_kick_off,
        // kick_off_r, play_on at 139; time_up and time_over at 200.
        let t = transitions("short_game.coach_alpha.txt", false);
        assert_eq!(
            t,
            vec![
                begins(SyncMode::BeforeKickOff, PlayMode::BeforeKickOff, 0),
                changes(SyncMode::KickOff, PlayMode::KickOffL, 0),
                Transition::Ends {
                    mode: PlayMode::PlayOn,
                    cycle: 3
                },
                begins(SyncMode::AfterGoal, PlayMode::AfterGoalL, 63),
                changes(SyncMode::KickOff, PlayMode::KickOffR, 63),
                changes(SyncMode::HalfTime, PlayMode::FirstHalfOver, 100),
                changes(SyncMode::BeforeKickOff, PlayMode::BeforeKickOff, 100),
                changes(SyncMode::KickOff, PlayMode::KickOffR, 100),
                Transition::Ends {
                    mode: PlayMode::PlayOn,
                    cycle: 139
                },
                begins(SyncMode::TimeOver, PlayMode::TimeOver, 200),
            ]
        );
    }

    #[test]
    fn stoppages_count_only_when_the_agreement_says_so() {
        let without = transitions("teams.coach_alpha.txt", false);
        let with = transitions("teams.coach_alpha.txt", true);
        let opened = |t: &[Transition]| {
            t.iter()
                .filter_map(|x| match x {
                    Transition::Begins(p) => Some((p.mode, p.cycle)),
                    _ => None,
                })
                .collect::<Vec<_>>()
        };
        // kick_in_l at 43, goal_kick_r at 51, goal_kick_l at 58 are sync points only
        // with the flag.
        assert!(!opened(&without).contains(&(PlayMode::KickInL, 43)));
        assert!(opened(&with).contains(&(PlayMode::KickInL, 43)));
        assert!(opened(&with).contains(&(PlayMode::GoalKickR, 51)));
        assert!(opened(&with).contains(&(PlayMode::GoalKickL, 58)));
        assert!(opened(&without).contains(&(PlayMode::AfterGoalL, 31)));
        assert!(opened(&without).contains(&(PlayMode::BeforeKickOff, 0)));
    }

    #[test]
    fn a_coach_that_joins_during_play_learns_it_is_not_at_a_sync_point() {
        let mut s = SyncTracker::new(false);
        assert_eq!(
            s.handle_play_mode(PlayMode::KickInL, 500),
            Some(Transition::Ends {
                mode: PlayMode::KickInL,
                cycle: 500
            })
        );
        assert_eq!(s.handle_play_mode(PlayMode::PlayOn, 505), None);
        assert!(s.current().is_none());
        assert!(matches!(
            s.handle_play_mode(PlayMode::BeforeKickOff, 3000),
            Some(Transition::Begins(_))
        ));
        assert!(s.current().is_some());
    }
}
