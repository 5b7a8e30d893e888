//! Skills: external behaviours' building blocks, one job each.
//!
//! A skill is a small plain struct: its settings are its fields, and `execute` reads a
//! `&WorldState` and returns this cycle's body command as an [`Outcome`]. Skills never
//! see the locker-room agreement or the internal state (the architecture's rule for
//! external behaviours), never mutate the world, and keep no hidden state: a plan that
//! spans cycles (a multi-kick, a run to a point) is recomputed from the world each cycle
//! and says on its last command that it is finishing (`last`). The [`Intention`] trait
//! wraps that for callers that want librcsc-style intentions. Neck and view commands are
//! separate ([`neck`]). See `API.md` next to this file.
//!
//! Module map:
//! - [`body`]: turn to a point or angle, go to a point with stamina management.
//! - [`intercept`]: the analytic ball interception.
//! - [`learned`]: the learned ball interception (L1's h1): choose a heading, run it.
//! - [`kick`]: kick to a point at a wanted speed (multi-kick), stop the ball.
//! - [`ball`]: dribble, clear, hold, kick-off (and the re-exported pass and shoot).
//! - [`pass`]: pass to a teammate (leading it) or a point.
//! - [`shoot`]: the best point of their goal, and the shot.
//! - [`tackle`]: win the ball from an opponent who can kick it.
//! - [`goalie`]: positioning, catch, moves with the ball, kick-out.
//! - [`neck`]: neck and view control, searching for the ball.

pub mod ball;
pub mod body;
pub mod goalie;
pub mod intercept;
pub mod kick;
pub mod learned;
pub mod neck;
pub mod pass;
pub mod pass_eval;
pub mod shoot;
pub mod tackle;

pub use ball::{Clear, Dribble, HoldBall, KickOff};
pub use body::{GoTo, StaminaPolicy, TurnTo, dash_power_for_stamina};
pub use goalie::{Catch, GoalieKickOut, GoalieMoveWithBall, GoaliePosition, SaveShot};
pub use intercept::{Intercept, InterceptPlan};
pub use kick::{KickPlan, KickSpeed, KickTo, StopBall};
pub use neck::{NeckControl, NeckView, ScanField, SearchBall};
pub use pass::{Pass, PassTarget};
pub use shoot::{Shoot, ShotTarget};
pub use tackle::{Block, Tackle};

use crate::world::{BodyCommand, Commands, EffectorError, WorldState};

/// Why a skill cannot act now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unable {
    /// The ball is not believed anywhere.
    BallUnknown,
    /// The skill kicks, and the ball is not within the kickable area.
    BallNotKickable,
    /// A goalie skill, and I am not the goalie.
    NotGoalie,
    /// The ball is not catchable now (or the catch is banned, or a back pass).
    NotCatchable,
    /// The target cannot be reached (within the skill's horizon).
    Unreachable,
    /// Kick-off skill outside our kick-off.
    NotOurKickOff,
    /// No target to act on (no free teammate, no receiver).
    NoTarget,
    /// The goalie has used its `goalie_max_moves`, or it does not hold the ball.
    NoMovesLeft,
    /// The ball is not on its way into our goal (a goalie's shot-stopping skill).
    NotAShot,
}

/// What a skill does this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// This cycle's body command; `last`: the job is done once it has acted.
    Act { body: BodyCommand, last: bool },
    /// Nothing to do: the job is done already.
    Done,
    /// The skill cannot do its job now.
    Unable(Unable),
}

impl Outcome {
    pub(crate) fn act(body: BodyCommand) -> Outcome {
        Outcome::Act { body, last: false }
    }
    pub(crate) fn last(body: BodyCommand) -> Outcome {
        Outcome::Act { body, last: true }
    }

    /// The body command, if the skill acts.
    pub fn body(&self) -> Option<BodyCommand> {
        match self {
            Outcome::Act { body, .. } => Some(*body),
            _ => None,
        }
    }

    pub fn is_act(&self) -> bool {
        matches!(self, Outcome::Act { .. })
    }

    /// Put the body command into `cmds` (nothing if the skill does not act).
    pub fn apply(&self, cmds: &mut Commands) -> Result<(), EffectorError> {
        match self {
            Outcome::Act { body, .. } => cmds.set_body(*body),
            _ => Ok(()),
        }
    }
}

/// A plan spanning cycles (librcsc's intention): stepped once a cycle until finished.
pub trait Intention {
    /// This cycle's step.
    fn step(&mut self, w: &WorldState) -> Outcome;
    /// The plan is over (its last command was given, or it cannot go on).
    fn finished(&self) -> bool;
}

/// Wraps a skill as an [`Intention`]: finished after an `Act { last: true }`, a
/// `Done` or an `Unable`.
#[derive(Debug, Clone, PartialEq)]
pub struct Stepped<S> {
    pub skill: S,
    finished: bool,
}

impl<S> Stepped<S> {
    pub fn new(skill: S) -> Stepped<S> {
        Stepped {
            skill,
            finished: false,
        }
    }
}

/// A skill with an `execute` (every skill of this module).
pub trait Skill {
    fn execute(&self, w: &WorldState) -> Outcome;
}

impl<S: Skill> Intention for Stepped<S> {
    fn step(&mut self, w: &WorldState) -> Outcome {
        if self.finished {
            return Outcome::Done;
        }
        let o = self.skill.execute(w);
        self.finished = !matches!(o, Outcome::Act { last: false, .. });
        o
    }
    fn finished(&self) -> bool {
        self.finished
    }
}

macro_rules! impl_skill {
    ($($t:ty),* $(,)?) => { $( impl Skill for $t { fn execute(&self, w: &WorldState) -> Outcome { <$t>::execute(self, w) } } )* };
}
impl_skill!(
    TurnTo,
    GoTo,
    Intercept,
    KickTo,
    StopBall,
    Dribble,
    Shoot,
    Pass,
    Clear,
    HoldBall,
    KickOff,
    GoaliePosition,
    Catch,
    SaveShot,
    GoalieMoveWithBall,
    GoalieKickOut,
    SearchBall,
    Tackle,
    Block,
);
