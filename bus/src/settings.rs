//! How to reach the bus: the zenoh session configuration.
//!
//! The defaults suit a match on one machine or a LAN: peer mode, explicit `listen` and
//! `connect` endpoints, multicast scouting off (it floods a shared network and finds
//! strangers' sessions), and a short connect retry (50 ms) so that a node
//! started before the one it connects to catches up quickly instead of after zenoh's
//! default 1 s first retry, and at most 100 ms between tries. For players on several machines use client mode with a
//! router (`zenohd`, or [`crate::router::start`] in the match command): clients talk only
//! to the router, so the network comes up in one round trip per client instead of a full
//! peer mesh discovering itself.
//!
//! Users with a zenoh deployment keep it: a zenoh JSON5 config file is the starting point
//! when given (and then none of the defaults above are applied), the explicit settings
//! override it, and `key=value` overrides (zenoh config paths, JSON5 values, inserted with
//! `Config::insert_json5`) come last.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::BusError;

/// The zenoh session mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Talks directly to other peers (and routers).
    Peer,
    /// Talks only to one router (`zenohd`, or the match command's embedded one).
    Client,
    /// Routes for clients and peers.
    Router,
}

impl Mode {
    fn as_json(self) -> &'static str {
        match self {
            Mode::Peer => "\"peer\"",
            Mode::Client => "\"client\"",
            Mode::Router => "\"router\"",
        }
    }
}

/// Everything needed to open a zenoh session for the bus.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BusConfig {
    /// The session mode.
    pub mode: Mode,
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447`. Empty: zenoh's default for the
    /// mode (or the file's).
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// Multicast scouting. Off unless asked for (or enabled by the file).
    pub multicast_scouting: bool,
    /// A zenoh JSON5 configuration file to start from.
    pub zenoh_config_file: Option<PathBuf>,
    /// `key=value` overrides, applied last: zenoh config paths and JSON5 values, e.g.
    /// `("transport/unicast/lowlatency", "true")`.
    pub overrides: Vec<(String, String)>,
}

impl Default for BusConfig {
    fn default() -> Self {
        BusConfig::peer()
    }
}

impl BusConfig {
    /// Peer mode, no endpoints, scouting off.
    pub fn peer() -> Self {
        BusConfig {
            mode: Mode::Peer,
            listen: Vec::new(),
            connect: Vec::new(),
            multicast_scouting: false,
            zenoh_config_file: None,
            overrides: Vec::new(),
        }
    }

    /// A peer listening on `endpoint`.
    pub fn peer_listening(endpoint: impl Into<String>) -> Self {
        BusConfig {
            listen: vec![endpoint.into()],
            ..BusConfig::peer()
        }
    }

    /// A peer connecting to `endpoint` (and listening on nothing).
    pub fn peer_connecting(endpoint: impl Into<String>) -> Self {
        BusConfig {
            connect: vec![endpoint.into()],
            ..BusConfig::peer()
        }
    }

    /// A client of the router at `endpoint`.
    pub fn client(endpoint: impl Into<String>) -> Self {
        BusConfig {
            mode: Mode::Client,
            connect: vec![endpoint.into()],
            ..BusConfig::peer()
        }
    }

    /// The zenoh configuration.
    pub fn to_zenoh(&self) -> Result<zenoh::Config, BusError> {
        let mut c = match &self.zenoh_config_file {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| {
                BusError::Config(format!("zenoh config file {}: {e}", path.display()))
            })?,
            None => {
                let mut c = zenoh::Config::default();
                set(&mut c, "scouting/multicast/enabled", "false")?;
                // The retry also brings a session back after its router went away and
                // returned (a cut link, a restarted router): at most 100 ms between
                // tries. Measured with `match --fault cut-bus:l@150-400`: all eleven
                // are heard again 22 cycles after the restore with 100 ms, 55 to 96
                // with 250 ms or 1 s.
                set(
                    &mut c,
                    "connect/retry",
                    "{ period_init_ms: 50, period_max_ms: 100, period_increase_factor: 2 }",
                )?;
                // A client retries for up to 10 s when its router is not up yet, instead
                // of failing at once (zenoh's default for clients).
                if self.mode == Mode::Client {
                    set(&mut c, "connect/timeout_ms", "10000")?;
                }
                // A router sleeps `scouting/delay` (500 ms by default) at start-up to let
                // multicast scouting find peers; with scouting off there is nothing to
                // wait for.
                if self.mode == Mode::Router && !self.multicast_scouting {
                    set(&mut c, "scouting/delay", "0")?;
                }
                if self.mode != Mode::Peer || !self.listen.is_empty() {
                    // Nothing to add: the mode's listen default, or the endpoints below.
                } else if !self.connect.is_empty() {
                    // A peer that only connects need not open a listening port.
                    set(&mut c, "listen/endpoints", "[]")?;
                }
                c
            }
        };
        set(&mut c, "mode", self.mode.as_json())?;
        if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", &json_list(&self.listen))?;
        }
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", &json_list(&self.connect))?;
        }
        if self.multicast_scouting {
            set(&mut c, "scouting/multicast/enabled", "true")?;
        }
        for (k, v) in &self.overrides {
            set(&mut c, k, v)?;
        }
        Ok(c)
    }
}

fn set(c: &mut zenoh::Config, key: &str, value: &str) -> Result<(), BusError> {
    c.insert_json5(key, value)
        .map_err(|e| BusError::Config(format!("cannot set {key} = {value}: {e}")))
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".to_owned())
}

/// Parses `KEY=JSON5` (for `--bus-set`).
pub fn parse_override(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() && !v.trim().is_empty() => {
            Ok((k.trim().to_owned(), v.trim().to_owned()))
        }
        _ => Err(format!(
            "{s:?} is not KEY=JSON5 (e.g. transport/unicast/lowlatency=true)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_overrides_reach_the_zenoh_config() {
        let cfg = BusConfig {
            overrides: vec![("queries_default_timeout".into(), "1234".into())],
            ..BusConfig::client("tcp/127.0.0.1:7447")
        };
        let z = cfg.to_zenoh().unwrap();
        assert_eq!(z.get_json("mode").unwrap(), "\"client\"");
        assert_eq!(
            z.get_json("connect/endpoints").unwrap(),
            "[\"tcp/127.0.0.1:7447\"]"
        );
        assert_eq!(z.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert_eq!(z.get_json("queries_default_timeout").unwrap(), "1234");
        assert!(z.get_json("connect/retry").unwrap().contains("50"));
        let scouting = BusConfig {
            multicast_scouting: true,
            ..BusConfig::peer()
        };
        assert_eq!(
            scouting
                .to_zenoh()
                .unwrap()
                .get_json("scouting/multicast/enabled")
                .unwrap(),
            "true"
        );
    }

    #[test]
    fn bad_overrides_and_files_are_clear_errors() {
        let cfg = BusConfig {
            overrides: vec![("mode".into(), "\"sideways\"".into())],
            ..BusConfig::peer()
        };
        let e = cfg.to_zenoh().unwrap_err().to_string();
        assert!(e.contains("cannot set mode"), "{e}");
        let cfg = BusConfig {
            zenoh_config_file: Some("/nonexistent/zenoh.json5".into()),
            ..BusConfig::peer()
        };
        assert!(
            cfg.to_zenoh()
                .unwrap_err()
                .to_string()
                .contains("/nonexistent")
        );
        assert!(parse_override("a=1").is_ok());
        assert!(parse_override("a").is_err());
        assert!(parse_override("=1").is_err());
    }

    #[test]
    fn a_config_file_is_the_starting_point() {
        let dir = std::env::temp_dir().join(format!("bus-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("z.json5");
        std::fs::write(
            &p,
            "{ queries_default_timeout: 777, scouting: { multicast: { enabled: true } } }",
        )
        .unwrap();
        let cfg = BusConfig {
            zenoh_config_file: Some(p),
            ..BusConfig::peer()
        };
        let z = cfg.to_zenoh().unwrap();
        assert_eq!(z.get_json("queries_default_timeout").unwrap(), "777");
        assert_eq!(z.get_json("scouting/multicast/enabled").unwrap(), "true");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
