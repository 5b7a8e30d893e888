//! Game state: play mode, score, time, halves, and the play modes' meaning from our
//! side.

use bridge::types::{PlayMode, RefereeMsg, Side};

/// Whose set play a mode is, from our side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Who {
    Us,
    Them,
}

/// What a play mode is, regardless of side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModeKind {
    BeforeKickOff,
    PlayOn,
    KickOff,
    KickIn,
    FreeKick,
    IndirectFreeKick,
    CornerKick,
    GoalKick,
    /// `goal_l`/`goal_r`: after a goal, before the kick-off (`who` scored).
    AfterGoal,
    /// `offside_l`: the left team was offside; `who` is the side the restart (the
    /// free kick that follows) belongs to, i.e. the other one.
    Offside,
    /// A foul or fault (charge, push, multiple attack, ball out, back pass, free-kick
    /// fault, catch fault, illegal defense) by the side the mode names; `who` is the
    /// side the restart belongs to, i.e. the other one.
    Foul,
    /// The goalie of `who` caught the ball and holds it (rcssserver's `free_kick` of
    /// its side after `goalie_catch_ball_l`/`_r`, until the kick).
    GoalieCatch,
    /// A penalty shoot-out phase (setup, ready, taken, miss, score).
    Penalty,
    DropBall,
    HalfOver,
    TimeOver,
    Pause,
    Other,
}

/// A play mode seen from our side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GameMode {
    pub kind: ModeKind,
    /// Whose the mode is, as us/them (`None` for side-less modes): the side that
    /// plays the set piece (kick-off, kick-in, free kick, corner, goal kick, and the
    /// restart after an offside or a foul), the side that scored (`AfterGoal`), the
    /// goalie's side (`GoalieCatch`), the kicker's side (penalties).
    pub who: Option<Who>,
}

/// The classification of each rcssserver play mode.
pub fn mode_kind(pm: PlayMode) -> ModeKind {
    use PlayMode::*;
    match pm {
        BeforeKickOff => ModeKind::BeforeKickOff,
        TimeOver => ModeKind::TimeOver,
        PlayOn => ModeKind::PlayOn,
        KickOffL | KickOffR => ModeKind::KickOff,
        KickInL | KickInR => ModeKind::KickIn,
        FreeKickL | FreeKickR => ModeKind::FreeKick,
        IndirectFreeKickL | IndirectFreeKickR => ModeKind::IndirectFreeKick,
        CornerKickL | CornerKickR => ModeKind::CornerKick,
        GoalKickL | GoalKickR => ModeKind::GoalKick,
        AfterGoalL | AfterGoalR => ModeKind::AfterGoal,
        DropBall => ModeKind::DropBall,
        OffsideL | OffsideR => ModeKind::Offside,
        FoulChargeL
        | FoulChargeR
        | FoulPushL
        | FoulPushR
        | FoulMultipleAttackerL
        | FoulMultipleAttackerR
        | FoulBallOutL
        | FoulBallOutR
        | BackPassL
        | BackPassR
        | FreeKickFaultL
        | FreeKickFaultR
        | CatchFaultL
        | CatchFaultR
        | IllegalDefenseL
        | IllegalDefenseR => ModeKind::Foul,
        PenaltyKickL | PenaltyKickR | PenaltySetupL | PenaltySetupR | PenaltyReadyL
        | PenaltyReadyR | PenaltyTakenL | PenaltyTakenR | PenaltyMissL | PenaltyMissR
        | PenaltyScoreL | PenaltyScoreR => ModeKind::Penalty,
        FirstHalfOver => ModeKind::HalfOver,
        Pause => ModeKind::Pause,
        HumanJudge => ModeKind::Other,
    }
}

/// What the player knows about the game.
#[derive(Debug, Clone, PartialEq)]
pub struct GameState {
    pub play_mode: PlayMode,
    pub our_side: Option<Side>,
    pub our_score: u32,
    pub their_score: u32,
    /// The server's clock (stands still before kick-off and in stoppages).
    pub time: u32,
    /// 1, 2, then the extra halves.
    pub half: u32,
    pub our_team_name: String,
    pub their_team_name: Option<String>,
    /// The tick the play mode last changed.
    pub mode_changed_tick: u64,
    /// Who holds the ball after a goalie catch (until the next play mode change).
    pub goalie_caught: Option<Who>,
}

impl GameState {
    pub fn new(our_team_name: String) -> GameState {
        GameState {
            play_mode: PlayMode::BeforeKickOff,
            our_side: None,
            our_score: 0,
            their_score: 0,
            time: 0,
            half: 1,
            our_team_name,
            their_team_name: None,
            mode_changed_tick: 0,
            goalie_caught: None,
        }
    }

    fn who(&self, side: Side) -> Option<Who> {
        let ours = self.our_side?;
        Some(if side == ours { Who::Us } else { Who::Them })
    }

    /// The current play mode from our side.
    pub fn mode(&self) -> GameMode {
        let kind = mode_kind(self.play_mode);
        let named = self.play_mode.side().and_then(|s| self.who(s));
        let other = |w: Who| match w {
            Who::Us => Who::Them,
            Who::Them => Who::Us,
        };
        match kind {
            ModeKind::Offside | ModeKind::Foul => GameMode {
                kind,
                who: named.map(other),
            },
            ModeKind::FreeKick if self.goalie_caught.is_some() && self.goalie_caught == named => {
                GameMode {
                    kind: ModeKind::GoalieCatch,
                    who: named,
                }
            }
            _ => GameMode { kind, who: named },
        }
    }

    pub fn is_play_on(&self) -> bool {
        self.play_mode == PlayMode::PlayOn
    }

    /// Our kick-off, kick-in, free kick, corner, goal kick, or the free kick that
    /// follows their foul or offside.
    pub fn is_our_set_play(&self) -> bool {
        self.set_play_of(Who::Us)
    }

    pub fn is_their_set_play(&self) -> bool {
        self.set_play_of(Who::Them)
    }

    fn set_play_of(&self, who: Who) -> bool {
        let m = self.mode();
        match m.kind {
            ModeKind::KickOff
            | ModeKind::KickIn
            | ModeKind::FreeKick
            | ModeKind::IndirectFreeKick
            | ModeKind::CornerKick
            | ModeKind::GoalKick
            | ModeKind::GoalieCatch
            | ModeKind::Offside
            | ModeKind::Foul => m.who == Some(who),
            _ => false,
        }
    }

    pub fn is_our_kick_off(&self) -> bool {
        let m = self.mode();
        m.kind == ModeKind::KickOff && m.who == Some(Who::Us)
    }

    pub fn is_their_kick_off(&self) -> bool {
        let m = self.mode();
        m.kind == ModeKind::KickOff && m.who == Some(Who::Them)
    }

    /// `(move)` is allowed for everyone: before kick-off and after a goal.
    pub fn can_move(&self) -> bool {
        matches!(
            self.play_mode,
            PlayMode::BeforeKickOff | PlayMode::AfterGoalL | PlayMode::AfterGoalR
        )
    }

    pub fn is_penalty(&self) -> bool {
        self.mode().kind == ModeKind::Penalty
    }

    /// Apply a referee message; returns whether the play mode changed.
    pub fn on_referee(&mut self, msg: &RefereeMsg, tick: u64) -> bool {
        match msg {
            RefereeMsg::PlayMode(pm) => return self.set_play_mode(*pm, tick),
            RefereeMsg::Goal { side, score } => {
                match self.who(*side) {
                    Some(Who::Us) => self.our_score = *score,
                    Some(Who::Them) => self.their_score = *score,
                    None => {}
                }
                let pm = match side {
                    Side::Left => PlayMode::AfterGoalL,
                    Side::Right => PlayMode::AfterGoalR,
                };
                return self.set_play_mode(pm, tick);
            }
            RefereeMsg::GoalieCatchBall(side) => self.goalie_caught = self.who(*side),
            RefereeMsg::HalfTime => self.half = self.half.max(1) + 1,
            RefereeMsg::TimeExtended => self.half += 1,
            _ => {}
        }
        false
    }

    /// Set the play mode; returns whether it changed.
    pub fn set_play_mode(&mut self, pm: PlayMode, tick: u64) -> bool {
        if pm == self.play_mode {
            return false;
        }
        if !matches!(pm, PlayMode::FreeKickL | PlayMode::FreeKickR) {
            self.goalie_caught = None;
        }
        self.play_mode = pm;
        self.mode_changed_tick = tick;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_from_our_side() {
        let mut g = GameState::new("Alpha".into());
        g.our_side = Some(Side::Right);
        g.set_play_mode(PlayMode::KickOffR, 1);
        assert!(g.is_our_kick_off() && g.is_our_set_play() && !g.is_their_set_play());
        g.set_play_mode(PlayMode::OffsideR, 2);
        assert!(g.is_their_set_play());
        assert_eq!(g.mode().who, Some(Who::Them));
        g.set_play_mode(PlayMode::FoulChargeL, 3);
        assert!(g.is_our_set_play());
        g.on_referee(
            &RefereeMsg::Goal {
                side: Side::Left,
                score: 2,
            },
            4,
        );
        assert_eq!((g.our_score, g.their_score), (0, 2));
        assert_eq!(g.play_mode, PlayMode::AfterGoalL);
        assert!(g.can_move());
        assert_eq!(g.mode().who, Some(Who::Them));
        g.on_referee(&RefereeMsg::HalfTime, 5);
        assert_eq!(g.half, 2);
        // Our goalie (right side) catches: free_kick_r, as GoalieCatch of ours.
        g.on_referee(&RefereeMsg::GoalieCatchBall(Side::Right), 6);
        g.on_referee(&RefereeMsg::PlayMode(PlayMode::FreeKickR), 6);
        assert_eq!(
            g.mode(),
            GameMode {
                kind: ModeKind::GoalieCatch,
                who: Some(Who::Us)
            }
        );
        assert!(g.is_our_set_play());
        g.on_referee(&RefereeMsg::PlayMode(PlayMode::PlayOn), 7);
        assert_eq!(g.goalie_caught, None);
        assert_eq!(g.mode_changed_tick, 7);
    }
}
