//! The UDP front end: ports 6000/6001/6002, per-client reply ports, synch and
//! real-time loops.
//!
//! Module map:
//! - [`bench`]: the 22-player + 2-coach loopback benchmark.
//! - [`engine`]: the [`engine::Engine`] trait, the calls made on the simulation core.
//! - [`sim_engine`]: the trait over the simulation core, `server::sim::World`.
//! - [`session`]: the sans-io protocol layer (handshakes, replies, timer, percepts out).
//! - [`server`]: the tokio shell: sockets, the synch/real-time driver, the public
//!   [`Server`] API.

pub mod bench;
pub mod engine;
pub mod server;
pub mod session;
pub mod sim_engine;

pub use engine::{Engine, Observer};
pub use server::{MatchResult, Server, ServerConfig};
pub use session::{Port, Session, SessionConfig, Stats};
