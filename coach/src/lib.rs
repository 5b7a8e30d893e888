//! The lockerroom coach: the team's voice at synchronization points.
//!
//! In a periodic team synchronization (PTS) domain (Stone and Veloso, "Task
//! Decomposition, Dynamic Role Assignment, and Low-Bandwidth Communication for Real-Time
//! Strategic Teamwork", AIJ 1999) a team may communicate fully only at sync points
//! (before kick-off, half time, after a goal) and through a narrow, lossy channel during
//! play. The coach watches the game from the server's online-coach port, and at each
//! sync point publishes the locker-room agreement and the formation for the next
//! kick-off. Players adopt a new agreement only at a kick-off and evaluate the
//! agreement's switch rule themselves, so a lost message or a dead coach changes nothing.
//!
//! Module map:
//! - [`game`]: the game as the coach sees it (play mode, cycle, score, names, positions),
//!   folded from server messages (sans-io).
//! - [`hetero`]: heterogeneous player types by role, asked for once before the kick-off
//!   (sans-io).
//! - [`sync`]: sync-point detection from play-mode changes (sans-io).
//! - [`core`]: the decisions: publish at sync points, hot swap, the switch rule,
//!   operator switches, a restarted coach's authority (sans-io).
//! - [`tally`]: who adopted which agreement when, and the `ADOPTED ...` summary lines.
//! - [`freeform`]: the freeform text format of a switch ([`freeform::encode_switch`],
//!   [`freeform::decode_switch`]) and rcssserver's freeform windows and count.
//! - [`control`]: the signed control channel (push, switch, status) and its client.
//! - [`telemetry`]: the verified stream of the players' telemetry.
//! - [`watch`]: the debounced watch of the agreement file.
//! - [`runtime`]: the coach process (server connection, bus, loop).
//! - [`match_support`]: starting coaches from the match command, the second-half push,
//!   the adoption lines.
//! - [`error`]: the crate's error type, [`CoachError`].
//!
//! Invariants: the sans-io modules read no clock and do no I/O; an agreement is published
//! only validated (pushes are validated by the client and again by the coach; an invalid
//! one is logged with `file:line:col: field: why` and never reaches a player); the coach
//! publishes during `play_on` only what the shaping allows; a coach that is not sure the
//! team holds its agreement publishes none (see [`core`]). The coach knows nothing of the
//! players' internals: it reads only their telemetry.

pub mod control;
pub mod core;
pub mod error;
pub mod freeform;
pub mod game;
pub mod hetero;
pub mod match_support;
pub mod runtime;
pub mod sync;
pub mod tally;
pub mod telemetry;
pub mod watch;

pub use error::CoachError;
pub use runtime::{BusSetup, CoachExit, CoachOptions, SwitchChannel, run};
