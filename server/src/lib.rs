//! `server`: the embedded, rcssserver-compatible soccer server.
//!
//! Module map:
//! - [`sim`]: the sans-io simulation core: world state, physics, referee, play modes.
//!   A pure step of (state, commands, seeded rng); no I/O, no clock.
//! - [`percept`]: percept generation (see, sense_body, hear, see_global, fullstate) as
//!   pure functions.
//! - [`log`]: game logs (`.rcg` v6), text logs (`.rcl`) and the monitor protocol: pure
//!   line writers over the sim state, plus the file I/O (names, gzip, final rename).
//! - [`net`]: the UDP front end (ports 6000/6001/6002, per-client reply ports): the
//!   sans-io [`net::Session`] and the tokio shell [`net::Server`] (synch and real-time
//!   loops).

pub mod log;
pub mod net;
pub mod percept;
pub mod sim;
