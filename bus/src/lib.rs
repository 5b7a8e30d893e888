//! The lockerroom team bus: zenoh sessions, authenticated envelopes, and PTS shaping.
//!
//! In a periodic team synchronization domain (Stone and Veloso) a team communicates
//! fully at sync points (before kick-off, half time, after a goal) and only through a
//! narrow, unreliable channel during play. This crate is that channel and its limits.
//!
//! Module map:
//! - [`keys`]: team names, senders, uniform numbers, and the key layout
//!   (`lockerroom/<team>/...`).
//! - [`envelope`]: the versioned, signed envelope (serde + bincode 2), play modes.
//! - [`auth`]: the team key, HMAC-SHA256 tags.
//! - [`replay`]: per-sender sequence windows and the cycle window.
//! - [`verify`]: the receiving checks in order (header, tag, body, key, replay).
//! - [`shaping`]: the pure, seeded PTS shaper (no I/O, no clock) and the named profiles.
//! - [`counters`]: sent, delivered and dropped-by-reason counters.
//! - [`freeform`]: formation switches as the coach's freeform text (rule-compliant mode).
//! - [`say`]: in-play [`say::TeamMessage`]s and the 10-character say codec.
//! - [`transport`]: the [`transport::Transport`] trait and the sans-io server-say
//!   transport.
//! - [`session`]: [`session::TeamBus`], the zenoh transport, with the agreement queryable.
//! - `outbox` (private): the session's publishing thread, so that zenoh's blocking puts
//!   and declarations never run on an agent's async loop.
//! - [`router`]: an embedded zenoh router for the match command.
//! - [`settings`]: [`settings::BusConfig`], the zenoh session configuration.
//! - [`args`]: [`args::BusArgs`], the clap flags the player, coach and match embed.
//! - [`messages`]: small payload types the bus itself defines (sync announcements).
//!
//! Invariants: the shaping core reads no clock and does no I/O; a node's publishing
//! never blocks its caller (it goes through the outbox thread, in order); nothing received is
//! acted on before its tag, its key and its freshness are checked; no input panics.
//! The bus knows nothing about soccer rules beyond play modes and positions.

pub mod args;
pub mod auth;
pub mod counters;
pub mod envelope;
pub mod error;
pub mod freeform;
pub mod keys;
pub mod messages;
mod outbox;
pub mod replay;
pub mod router;
pub mod say;
pub mod session;
pub mod settings;
pub mod shaping;
pub mod transport;
pub mod verify;

pub use args::BusArgs;
pub use auth::TeamKey;
pub use config::comms::{MessageKind, ProfileName, ShapingParams};
pub use counters::{Counters, DropCounts, DropReason};
pub use envelope::{Envelope, PlayMode};
pub use error::{BusError, EnvelopeError, SayError};
pub use keys::{Sender, TeamKeys, TeamName, Unum};
pub use say::{Intent, SayCodec, TeamMessage};
pub use session::{BusOptions, LockstepOptions, LockstepStats, Received, TeamBus};
pub use settings::{BusConfig, Mode};
pub use shaping::{Shaper, ShapingConfig};
pub use transport::{Heard, Outcome, SayTransport, SendContext, Transport};

/// zenoh itself, for callers that need more than the bus (the benchmark's bare pair).
pub use zenoh;
