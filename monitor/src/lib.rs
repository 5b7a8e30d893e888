//! `monitor`: the web monitor. A match drawn in the browser, live over a WebSocket or
//! replayed from a game log, with nothing installed but the browser: the page's HTML,
//! JS and CSS are compiled into the binary (no CDN).
//!
//! Module map:
//! - [`frame`]: the JSON the page draws ([`frame::to_json`]), from a
//!   [`bridge::rcg::Frame`] (the same show line a log or an rcssserver monitor gets).
//! - [`hub`]: [`MonitorHub`], the tokio broadcast the server loop publishes each
//!   cycle's frame to (every Nth in synch mode), with the latest frame for late viewers.
//! - [`web`]: the axum server: [`serve`] (live) and [`serve_replay`] (a decoded log,
//!   with play/pause, seek, speed and next-goal in the page), both returning a
//!   [`Served`] handle that stops the server.
//!
//! Invariants: the monitor only reads frames; it never talks to the simulation. Servers
//! bind where they are told (the command line defaults to 127.0.0.1). A viewer that
//! falls behind skips frames instead of slowing the match (broadcast lag).

pub mod frame;
pub mod hub;
pub mod web;

pub use hub::MonitorHub;
pub use web::{Served, serve, serve_replay};

/// What can go wrong starting a monitor.
#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    #[error("cannot bind {addr}: {source}")]
    Bind {
        addr: std::net::SocketAddr,
        source: std::io::Error,
    },
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path} has no show lines to replay ({errors} bad lines)")]
    EmptyLog { path: String, errors: usize },
}
