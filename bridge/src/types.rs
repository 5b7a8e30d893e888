//! Small shared vocabulary: sides, play modes, referee messages, view modes.

use serde::{Deserialize, Serialize};

/// The side a team plays on. rcssserver writes `l` and `r`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Left => "l",
            Side::Right => "r",
        }
    }
    pub fn parse(s: &[u8]) -> Option<Side> {
        match s {
            b"l" => Some(Side::Left),
            b"r" => Some(Side::Right),
            _ => None,
        }
    }
    pub fn opposite(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
    /// +1 for the left team, -1 for the right: rcssserver mirrors the right team's
    /// coordinates (and body angles) with this sign.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

macro_rules! play_modes {
    ($( $var:ident => $s:literal ),* $(,)?) => {
        /// rcssserver 19's play modes, by their wire names (`PLAYMODE_STRINGS` in
        /// rcssserver's `types.h`, in the same order, without the empty `PM_Null`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum PlayMode { $( $var ),* }

        impl PlayMode {
            /// Every play mode, in rcssserver's enum order.
            pub const ALL: &'static [PlayMode] = &[ $( PlayMode::$var ),* ];

            pub fn as_str(self) -> &'static str {
                match self { $( PlayMode::$var => $s ),* }
            }

            pub fn parse(s: &[u8]) -> Option<PlayMode> {
                match s {
                    $( x if x == $s.as_bytes() => Some(PlayMode::$var), )*
                    _ => None,
                }
            }
        }
    };
}

play_modes! {
    BeforeKickOff => "before_kick_off",
    TimeOver => "time_over",
    PlayOn => "play_on",
    KickOffL => "kick_off_l",
    KickOffR => "kick_off_r",
    KickInL => "kick_in_l",
    KickInR => "kick_in_r",
    FreeKickL => "free_kick_l",
    FreeKickR => "free_kick_r",
    CornerKickL => "corner_kick_l",
    CornerKickR => "corner_kick_r",
    GoalKickL => "goal_kick_l",
    GoalKickR => "goal_kick_r",
    AfterGoalL => "goal_l",
    AfterGoalR => "goal_r",
    DropBall => "drop_ball",
    OffsideL => "offside_l",
    OffsideR => "offside_r",
    PenaltyKickL => "penalty_kick_l",
    PenaltyKickR => "penalty_kick_r",
    FirstHalfOver => "first_half_over",
    Pause => "pause",
    HumanJudge => "human_judge",
    FoulChargeL => "foul_charge_l",
    FoulChargeR => "foul_charge_r",
    FoulPushL => "foul_push_l",
    FoulPushR => "foul_push_r",
    FoulMultipleAttackerL => "foul_multiple_attack_l",
    FoulMultipleAttackerR => "foul_multiple_attack_r",
    FoulBallOutL => "foul_ballout_l",
    FoulBallOutR => "foul_ballout_r",
    BackPassL => "back_pass_l",
    BackPassR => "back_pass_r",
    FreeKickFaultL => "free_kick_fault_l",
    FreeKickFaultR => "free_kick_fault_r",
    CatchFaultL => "catch_fault_l",
    CatchFaultR => "catch_fault_r",
    IndirectFreeKickL => "indirect_free_kick_l",
    IndirectFreeKickR => "indirect_free_kick_r",
    PenaltySetupL => "penalty_setup_l",
    PenaltySetupR => "penalty_setup_r",
    PenaltyReadyL => "penalty_ready_l",
    PenaltyReadyR => "penalty_ready_r",
    PenaltyTakenL => "penalty_taken_l",
    PenaltyTakenR => "penalty_taken_r",
    PenaltyMissL => "penalty_miss_l",
    PenaltyMissR => "penalty_miss_r",
    PenaltyScoreL => "penalty_score_l",
    PenaltyScoreR => "penalty_score_r",
    IllegalDefenseL => "illegal_defense_l",
    IllegalDefenseR => "illegal_defense_r",
}

impl PlayMode {
    /// The side a set-piece mode favours, if any (`kick_in_l` -> left).
    pub fn side(self) -> Option<Side> {
        let s = self.as_str();
        if s.ends_with("_l") {
            Some(Side::Left)
        } else if s.ends_with("_r") {
            Some(Side::Right)
        } else {
            None
        }
    }
}

/// What the referee says in `(hear T referee MSG)`: a play mode, or one of the
/// referee's other announcements (rcssserver `referee.cpp`/`stadium.cpp`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum RefereeMsg {
    PlayMode(PlayMode),
    /// `goal_l_N`: the side that scored and its new score.
    Goal {
        side: Side,
        score: u32,
    },
    /// `goalie_catch_ball_l`
    GoalieCatchBall(Side),
    /// `foul_l`: a foul by that side (the free kick follows as a play mode).
    Foul(Side),
    /// `yellow_card_l_N` / `red_card_l_N`
    YellowCard {
        side: Side,
        unum: u32,
    },
    RedCard {
        side: Side,
        unum: u32,
    },
    HalfTime,
    TimeUp,
    TimeUpWithoutATeam,
    TimeExtended,
    /// Penalty shoot-out announcements: `penalty_onfield_l`, `penalty_foul_l`,
    /// `penalty_winner_l`.
    PenaltyOnfield(Side),
    PenaltyFoul(Side),
    PenaltyWinner(Side),
    PenaltyDraw,
    /// A quoted trainer message relayed by the referee to the trainer,
    /// `(hear T referee "msg")`.
    Text(String),
}

impl RefereeMsg {
    pub fn parse(s: &[u8]) -> Option<RefereeMsg> {
        if let Some(pm) = PlayMode::parse(s) {
            return Some(RefereeMsg::PlayMode(pm));
        }
        let simple = match s {
            b"half_time" => Some(RefereeMsg::HalfTime),
            b"time_up" => Some(RefereeMsg::TimeUp),
            b"time_up_without_a_team" => Some(RefereeMsg::TimeUpWithoutATeam),
            b"time_extended" => Some(RefereeMsg::TimeExtended),
            b"penalty_draw" => Some(RefereeMsg::PenaltyDraw),
            _ => None,
        };
        if simple.is_some() {
            return simple;
        }
        let sided =
            |prefix: &[u8]| -> Option<Side> { s.strip_prefix(prefix).and_then(Side::parse) };
        if let Some(side) = sided(b"goalie_catch_ball_") {
            return Some(RefereeMsg::GoalieCatchBall(side));
        }
        if let Some(side) = sided(b"foul_") {
            return Some(RefereeMsg::Foul(side));
        }
        if let Some(side) = sided(b"penalty_onfield_") {
            return Some(RefereeMsg::PenaltyOnfield(side));
        }
        if let Some(side) = sided(b"penalty_foul_") {
            return Some(RefereeMsg::PenaltyFoul(side));
        }
        if let Some(side) = sided(b"penalty_winner_") {
            return Some(RefereeMsg::PenaltyWinner(side));
        }
        let side_num = |prefix: &[u8]| -> Option<(Side, u32)> {
            let rest = s.strip_prefix(prefix)?;
            if rest.len() < 3 || rest[1] != b'_' {
                return None;
            }
            let side = Side::parse(&rest[..1])?;
            let n = crate::num::parse_i64(&rest[2..])?;
            Some((side, u32::try_from(n).ok()?))
        };
        if let Some((side, score)) = side_num(b"goal_") {
            return Some(RefereeMsg::Goal { side, score });
        }
        if let Some((side, unum)) = side_num(b"yellow_card_") {
            return Some(RefereeMsg::YellowCard { side, unum });
        }
        if let Some((side, unum)) = side_num(b"red_card_") {
            return Some(RefereeMsg::RedCard { side, unum });
        }
        None
    }

    pub fn write(&self, out: &mut Vec<u8>) {
        use crate::num::write_int;
        match self {
            RefereeMsg::PlayMode(pm) => out.extend_from_slice(pm.as_str().as_bytes()),
            RefereeMsg::Goal { side, score } => {
                out.extend_from_slice(b"goal_");
                out.extend_from_slice(side.as_str().as_bytes());
                out.push(b'_');
                write_int(out, i64::from(*score));
            }
            RefereeMsg::GoalieCatchBall(s) => {
                out.extend_from_slice(b"goalie_catch_ball_");
                out.extend_from_slice(s.as_str().as_bytes());
            }
            RefereeMsg::Foul(s) => {
                out.extend_from_slice(b"foul_");
                out.extend_from_slice(s.as_str().as_bytes());
            }
            RefereeMsg::YellowCard { side, unum } | RefereeMsg::RedCard { side, unum } => {
                out.extend_from_slice(if matches!(self, RefereeMsg::YellowCard { .. }) {
                    b"yellow_card_"
                } else {
                    b"red_card_"
                });
                out.extend_from_slice(side.as_str().as_bytes());
                out.push(b'_');
                write_int(out, i64::from(*unum));
            }
            RefereeMsg::HalfTime => out.extend_from_slice(b"half_time"),
            RefereeMsg::TimeUp => out.extend_from_slice(b"time_up"),
            RefereeMsg::TimeUpWithoutATeam => out.extend_from_slice(b"time_up_without_a_team"),
            RefereeMsg::TimeExtended => out.extend_from_slice(b"time_extended"),
            RefereeMsg::PenaltyOnfield(s) => {
                out.extend_from_slice(b"penalty_onfield_");
                out.extend_from_slice(s.as_str().as_bytes());
            }
            RefereeMsg::PenaltyFoul(s) => {
                out.extend_from_slice(b"penalty_foul_");
                out.extend_from_slice(s.as_str().as_bytes());
            }
            RefereeMsg::PenaltyWinner(s) => {
                out.extend_from_slice(b"penalty_winner_");
                out.extend_from_slice(s.as_str().as_bytes());
            }
            RefereeMsg::PenaltyDraw => out.extend_from_slice(b"penalty_draw"),
            RefereeMsg::Text(t) => {
                out.push(b'"');
                crate::error::to_latin1(t, out);
                out.push(b'"');
            }
        }
    }
}

/// `change_view` width.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ViewWidth {
    Narrow,
    Normal,
    Wide,
}

impl ViewWidth {
    pub fn as_str(self) -> &'static str {
        match self {
            ViewWidth::Narrow => "narrow",
            ViewWidth::Normal => "normal",
            ViewWidth::Wide => "wide",
        }
    }
    pub fn parse(s: &[u8]) -> Option<Self> {
        match s {
            b"narrow" => Some(ViewWidth::Narrow),
            b"normal" => Some(ViewWidth::Normal),
            b"wide" => Some(ViewWidth::Wide),
            _ => None,
        }
    }
}

/// View quality. Since protocol 9 clients may only choose `high`, but the server still
/// reports it in `sense_body`, and old commands may name `low`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ViewQuality {
    High,
    Low,
}

impl ViewQuality {
    pub fn as_str(self) -> &'static str {
        match self {
            ViewQuality::High => "high",
            ViewQuality::Low => "low",
        }
    }
    pub fn parse(s: &[u8]) -> Option<Self> {
        match s {
            b"high" => Some(ViewQuality::High),
            b"low" => Some(ViewQuality::Low),
            _ => None,
        }
    }
}
