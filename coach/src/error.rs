//! The crate's error type (STYLE: `thiserror` per crate, `anyhow` only in `src/cmd`).

use std::path::PathBuf;

/// Every error the coach reports.
#[derive(Debug, thiserror::Error)]
pub enum CoachError {
    /// The rcssserver connection failed.
    #[error("server connection: {0}")]
    Connection(#[from] bridge::connection::ConnectionError),
    /// The team bus failed.
    #[error("team bus: {0}")]
    Bus(#[from] bus::BusError),
    /// An agreement did not validate (each diagnostic is `file:line:col: field: why`).
    #[error("{0}")]
    Agreement(#[from] config::AgreementErrors),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The file watcher could not be set up.
    #[error("watching {path}: {why}")]
    Watch {
        /// The watched file.
        path: PathBuf,
        /// The watcher's error.
        why: String,
    },
    /// A control request could not be sent or was not answered.
    #[error("control channel: {0}")]
    Control(String),
    /// The coach refused a control request, with its reason.
    #[error("refused by the coach: {0}")]
    Refused(String),
    /// Starting or supervising a coach process failed.
    #[error("coach process: {0}")]
    Process(String),
    /// A freeform message could not be encoded.
    #[error("freeform: {0}")]
    Freeform(#[from] crate::freeform::FreeformError),
}
