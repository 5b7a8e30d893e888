//! `lockerroom router`: a zenoh router for the team bus, as zenoh users run `zenohd`.
//!
//! `lockerroom router [--listen tcp/IP:PORT]... [--connect tcp/IP:PORT]... [--config
//! FILE]` starts a router with multicast scouting off (unless the file turns it on),
//! prints `ROUTER listening=ENDPOINTS` once it is up and routes until Ctrl-C or
//! SIGTERM. `--connect` peers it with other routers (one per host, for a team spread
//! over machines). A standard zenoh JSON5 config file is the starting point when
//! given; the flags override it. `zenohd` does the same job:
//! `zenohd --listen tcp/IP:PORT --no-multicast-scouting`.

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};
use bus::{BusConfig, Mode};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Endpoint to listen on (repeatable). Default: tcp/127.0.0.1:7447, unless the
    /// config file names its own.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Another router to peer with (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A zenoh JSON5 configuration file to start from.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// zenoh's own default router port, on loopback (servers bind 127.0.0.1 by default).
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

pub fn config(args: &Args) -> BusConfig {
    let listen = if args.listen.is_empty() && args.config.is_none() {
        vec![DEFAULT_LISTEN.to_string()]
    } else {
        args.listen.clone()
    };
    BusConfig {
        mode: Mode::Router,
        listen,
        connect: args.connect.clone(),
        multicast_scouting: false,
        zenoh_config_file: args.config.clone(),
        overrides: Vec::new(),
    }
}

pub fn run(args: Args) -> Result<()> {
    let cfg = config(&args);
    // Checked before the runtime starts: a bad file or endpoint is named at once.
    cfg.to_zenoh().map_err(|e| anyhow!("{e}"))?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    rt.block_on(async move {
        let router = bus::router::start_with(&cfg)
            .await
            .map_err(|e| anyhow!("starting the router: {e}"))?;
        let listening = if cfg.listen.is_empty() {
            "(the config file's)".to_string()
        } else {
            cfg.listen.join(",")
        };
        println!("ROUTER listening={listening}");
        {
            use std::io::Write;
            let _ = std::io::stdout().flush();
        }
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
        router
            .close()
            .await
            .map_err(|e| anyhow!("closing the router: {e}"))
    })
}
