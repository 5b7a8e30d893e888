//! The sans-io simulation core: a faithful rcssserver 19.0.0 (see `API.md` next to this
//! file for how the front end drives it).
//!
//! A pure state machine: [`World`] holds everything rcssserver's `Stadium` holds;
//! commands are applied in arrival order with [`World::apply_player_command`] (and the
//! trainer/coach variants), [`World::step`] advances one cycle. Randomness comes only
//! from the RNG passed in; nothing reads a clock or does I/O. Same parameters, seed and
//! calls give the same game bit for bit, and a clone of the world (with a clone of the
//! RNG) continues identically.
//!
//! Module map:
//! - [`geom`]: `PVector`/`RArea`/`CArea` and angle helpers with rcssserver's arithmetic.
//! - [`rng`]: the random distributions (`drand`, `irand`, Bernoulli) and the
//!   `std::mt19937` the heterogeneous types are drawn from.
//! - [`params`]: [`Params`] (bridge's parameter sets plus derived values) and the field
//!   constants.
//! - [`hetero`]: heterogeneous player types (heteroplayer.cpp).
//! - [`object`]: ball and player state.
//! - [`world`]: the world, joining, ball placement, play modes, kick-off, half time,
//!   substitutions, cards.
//! - [`command`]: player commands (player.cpp).
//! - [`coach`]: trainer and online-coach commands (coach.cpp).
//! - [`step`]: the simulation step: stored dashes, movement, collisions, stamina, auto
//!   mode.
//! - [`referee`]: the referees (referee.cpp).
//! - [`trace`]: replaying recorded rcssserver traces against the core (`lockerroom
//!   trace-check` and the physics replay test).

pub mod coach;
pub mod command;
pub mod geom;
pub mod hetero;
pub mod object;
pub mod params;
pub mod referee;
pub mod rng;
pub mod step;
pub mod trace;
pub mod world;

pub use command::CommandResult;
pub use geom::Vec2;
pub use object::{Ball, Card, Collisions, Counters, Player, PlayerId};
pub use params::{Params, ParamsError};
pub use rng::SimRng;
pub use world::{AutoMode, BallPosInfo, JoinError, Team, Weather, World};

use bridge::types::{RefereeMsg, Side};

/// Something the clients must be told (besides the direct reply to a command).
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The referee speaks: `(hear TIME referee MSG)` to players and online coaches,
    /// `(hear referee TIME MSG)` to the trainer. `time` is the server time when it was
    /// said.
    Referee { time: u32, msg: RefereeMsg },
    /// A player's type changed: `(change_player_type UNUM TYPE)` to its team's players
    /// and coach, `(change_player_type UNUM)` to the others.
    PlayerTypeChanged { side: Side, unum: u8, type_id: i32 },
    /// A player was sent off (red card); rcssserver closes its connection.
    PlayerDiscarded { id: PlayerId, side: Side, unum: u8 },
    /// Auto mode: `game_over_wait` has passed after `time_over`; rcssserver exits.
    GameOver,
}
