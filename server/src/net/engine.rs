//! The front end's view of the simulation core.
//!
//! [`Engine`] is the set of calls the sessions make, mirroring `server/src/sim/API.md`
//! (`add_player`, `apply_player_command`, `apply_trainer_command`,
//! `apply_coach_command`, `step`, `drain_events`, and the state read for percepts).
//! The front end is written against this trait only; [`super::sim_engine::SimEngine`]
//! implements it over `server::sim::World`, and a test can drive the protocol layer
//! over any other world.

use bridge::params::{PlayerParams, PlayerType, ServerParams};
use bridge::types::{PlayMode, RefereeMsg, Side, ViewQuality, ViewWidth};
use bridge::{CoachCommand, PlayerCommand, ServerMessage, TrainerCommand};

use crate::percept::body::BodyState;
use crate::percept::see::{Body, SeenPlayer};

/// What happened inside the core that clients must be told.
#[derive(Debug, Clone, PartialEq)]
pub enum EngineEvent {
    /// `(hear T referee MSG)` / the trainer's `(hear referee T MSG)`.
    Referee { time: u32, msg: RefereeMsg },
    /// `(change_player_type UNUM TYPE)` to the team, `(change_player_type UNUM)` to
    /// the opponents.
    PlayerTypeChanged { side: Side, unum: u8, type_id: i32 },
    /// A red card: the player's connection is closed.
    PlayerDiscarded { side: Side, unum: u8 },
    /// Auto mode: `game_over_wait` has passed after `time_over`.
    GameOver,
}

/// A player's state as percepts need it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerView {
    pub seen: SeenPlayer,
    pub body: BodyState,
    pub type_id: i32,
    pub view_width: ViewWidth,
    pub view_quality: ViewQuality,
    /// The focus point (global), v18+.
    pub focus_point: crate::percept::Vec2,
}

/// The calls the front end makes on the simulation core.
pub trait Engine: Send {
    fn server_params(&self) -> &ServerParams;
    fn player_params(&self) -> &PlayerParams;
    fn player_types(&self) -> &[PlayerType];
    fn time(&self) -> u32;
    fn play_mode(&self) -> PlayMode;
    /// Goals of the left and right team.
    fn score(&self) -> (u32, u32);
    fn team_name(&self, side: Side) -> Option<&str>;
    /// `Stadium::initPlayer`: the new player's side and unum, or rcssserver's error
    /// string (`no_more_team_or_player_or_goalie`, ...).
    fn add_player(&mut self, team: &str, version: u32, goalie: bool) -> Result<(Side, u8), String>;
    fn reconnect_player(&mut self, team: &str, unum: u8) -> Result<(Side, u8), String>;
    fn disconnect_player(&mut self, side: Side, unum: u8);
    /// The protocol version a player joined with (for a reconnect).
    fn player_version(&self, side: Side, unum: u8) -> Option<u32>;
    /// A player command; the reply rcssserver sends, if any.
    fn player_command(
        &mut self,
        side: Side,
        unum: u8,
        cmd: &PlayerCommand,
    ) -> Option<ServerMessage>;
    fn trainer_command(&mut self, cmd: &TrainerCommand) -> Option<ServerMessage>;
    /// An online coach command; the replies rcssserver sends (one per substitution
    /// of a `change_player_types`).
    fn coach_command(&mut self, side: Side, cmd: &CoachCommand) -> Vec<ServerMessage>;
    /// One simulation cycle.
    fn step(&mut self);
    /// The step's show and monitor frames are out: clear what only that show
    /// carries (rcssserver's `resetState` after `sendDisp`).
    fn end_step(&mut self) {}
    fn drain_events(&mut self, out: &mut Vec<EngineEvent>);
    fn ball(&self) -> Body;
    /// Every enabled player, in the stadium's order.
    fn players(&self, out: &mut Vec<PlayerView>);
    /// `(check_ball)`: `in_field`, `goal_l`, `goal_r` or `out_of_field`.
    fn ball_position_info(&self) -> &'static str;
    /// A goalie holds the ball (`Stadium::ballCatcher`).
    fn ball_caught(&self) -> bool;
    /// The simulation core's world, when the engine is one: monitors
    /// (`server::log::monitor`) are served from it.
    fn sim_world(&self) -> Option<&crate::sim::World> {
        None
    }
}

/// Who sent a datagram, for an [`Observer`] (rcssserver's text log names the sender).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sender<'a> {
    Player { team: &'a str, unum: u8 },
    Trainer,
    OnlineCoach { team: &'a str },
}

/// Hooks for whatever records or shows a match (game log, text log, a live monitor):
/// the session calls them at rcssserver's `Logger` points. Every method has an empty
/// default.
pub trait Observer<E>: Send {
    /// Once, before the first datagram.
    fn start(&mut self, _engine: &E) {}
    /// After every simulation step (also in stoppages).
    fn step(&mut self, _engine: &E) {}
    /// A well-formed client datagram (after decompression), before it is applied.
    fn received(&mut self, _engine: &E, _from: Sender<'_>, _data: &[u8]) {}
    /// A referee announcement.
    fn referee(&mut self, _engine: &E, _msg: &RefereeMsg) {}
    /// Once, when the match ends or the server stops.
    fn finish(&mut self, _engine: &E) {}
}
