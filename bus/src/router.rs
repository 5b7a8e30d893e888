//! An embedded zenoh router, for the match command.
//!
//! With a router, each player and the coach is a client with one connection: the bus is
//! up once every client has connected, in tens of milliseconds. A peer mesh instead has
//! every node discover and connect to every other, which took 0.5 to 1 s on this machine
//! until all heard all. `zenohd` does the same job for players spread over machines.

use crate::error::BusError;
use crate::settings::{BusConfig, Mode};

/// A running router; dropping it (or [`RouterHandle::close`]) stops it.
pub struct RouterHandle {
    session: zenoh::Session,
    endpoint: String,
}

/// Starts a router listening on `listen_endpoint` (e.g. `tcp/127.0.0.1:7447`), with
/// multicast scouting off.
pub async fn start(listen_endpoint: &str) -> Result<RouterHandle, BusError> {
    start_with(&BusConfig {
        mode: Mode::Router,
        listen: vec![listen_endpoint.to_owned()],
        ..BusConfig::peer()
    })
    .await
}

/// Starts a router from a full bus configuration (its mode is forced to router).
pub async fn start_with(config: &BusConfig) -> Result<RouterHandle, BusError> {
    let config = BusConfig {
        mode: Mode::Router,
        ..config.clone()
    };
    let session = zenoh::open(config.to_zenoh()?)
        .await
        .map_err(BusError::zenoh)?;
    let endpoint = config.listen.first().cloned().unwrap_or_default();
    tracing::info!(endpoint, "bus router up");
    Ok(RouterHandle { session, endpoint })
}

impl RouterHandle {
    /// The endpoint it was asked to listen on.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// The router's own session.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// Stops the router.
    pub async fn close(self) -> Result<(), BusError> {
        self.session.close().await.map_err(BusError::zenoh)
    }
}
