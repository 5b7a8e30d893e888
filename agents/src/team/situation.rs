//! The part of the world state the internal behaviours read, distilled and in our frame.
//!
//! Internal behaviours decide positions and roles; they need the ball, the players, the
//! phase of play and the clock, not the percept details. Building this [`Situation`]
//! from the world state in one place keeps the internal behaviours pure functions that
//! tests can feed directly. "Our frame" is the agreement's: we attack toward +x, our goal
//! is at x = -52.5, whichever side the server put us on.

use config::{Point, SetPlayKind};

/// The phase of play, from our point of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    BeforeKickOff,
    PlayOn,
    /// One of our restarts.
    OurSetPiece(SetPlayKind),
    /// One of theirs.
    TheirSetPiece(SetPlayKind),
    /// Our goalie holds the ball (goalie_catch_ball of our side).
    OurGoalieHasBall,
    TheirGoalieHasBall,
    /// After a goal (goal_l/r), before the kick-off.
    AfterGoal {
        we_scored: bool,
    },
    HalfTime,
    TimeOver,
    /// Other stoppages (drop ball, pauses).
    Other,
}

impl Phase {
    /// Is play stopped (any mode but play_on)?
    pub fn is_stoppage(self) -> bool {
        !matches!(self, Phase::PlayOn)
    }

    /// The set-play kind and whether it is ours, if this is a set piece.
    pub fn set_piece(self) -> Option<(SetPlayKind, config::Side)> {
        match self {
            Phase::OurSetPiece(k) => Some((k, config::Side::Ours)),
            Phase::TheirSetPiece(k) => Some((k, config::Side::Theirs)),
            _ => None,
        }
    }
}

/// Another player as the internal behaviours see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenPlayer {
    pub unum: Option<u8>,
    pub pos: Point,
    /// 1.0 when seen this cycle, decaying toward 0 as it goes unseen.
    pub confidence: f64,
}

/// What the internal behaviours read.
#[derive(Debug, Clone, PartialEq)]
pub struct Situation {
    /// The server's game time.
    pub cycle: u32,
    /// Cycles left in regulation time (for the formation-switch rule).
    pub cycles_remaining: u32,
    /// Our goals minus theirs.
    pub goal_difference: i32,
    pub phase: Phase,
    /// The ball, if known well enough.
    pub ball: Option<Point>,
    pub my_unum: u8,
    pub me: Point,
    pub teammates: Vec<SeenPlayer>,
    pub opponents: Vec<SeenPlayer>,
    /// The teammate (possibly me) estimated to reach the ball first, with its cycles.
    pub fastest_teammate: Option<(u8, u32)>,
    /// My own cycles to reach the ball.
    pub my_ball_cycles: Option<u32>,
    /// Whether I'm the goalie.
    pub goalie: bool,
    /// The x of the second-last opponent (their offside line), if known.
    pub offside_line: Option<f64>,
    /// My kick counter (sense_body), to notice my own set-piece kick.
    pub my_kicks: u32,
    /// Our team reaches the ball first (we are, or are about to be, in possession).
    pub our_ball: bool,
}

impl Situation {
    /// A teammate's position by uniform number (me included).
    pub fn teammate(&self, unum: u8) -> Option<Point> {
        if unum == self.my_unum {
            return Some(self.me);
        }
        self.teammates
            .iter()
            .find(|t| t.unum == Some(unum))
            .map(|t| t.pos)
    }
}
