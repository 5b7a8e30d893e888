//! Shared by the server's integration tests: a sans-io session over the real
//! simulation, its output, and a server bound to free loopback ports. Each test crate
//! uses part of it.
#![allow(dead_code)]

use std::net::SocketAddr;

use bridge::params::{PlayerParams, ServerParams};
use server::net::session::{Port, Session, SessionConfig};
use server::net::sim_engine::SimEngine;
use server::net::{Server, ServerConfig};

/// A synch-mode session with `coach_w_referee` on, seeded with `seed`, after `f` has
/// adjusted the parameters.
pub fn session_with(seed: u64, f: impl FnOnce(&mut ServerParams)) -> Session<SimEngine> {
    let mut sp = ServerParams {
        synch_mode: true,
        coach_w_referee: true,
        ..ServerParams::default()
    };
    f(&mut sp);
    let engine = SimEngine::new(sp, PlayerParams::default(), seed).unwrap();
    Session::new(
        engine,
        SessionConfig {
            seed,
            ..Default::default()
        },
    )
}

/// A loopback address.
pub fn addr(p: u16) -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], p))
}

/// Every datagram the session wants to send, in order.
pub fn drain(s: &mut Session<SimEngine>) -> Vec<(Port, SocketAddr, Vec<u8>)> {
    let mut v = Vec::new();
    while let Some((p, a, b)) = s.poll_transmit() {
        v.push((p, a, b.to_vec()));
    }
    v
}

/// A real server on free loopback ports (all three ports 0), in synch or real-time
/// mode, on a current-thread runtime.
pub fn bind_free_ports(rt: &tokio::runtime::Runtime, synch_mode: bool) -> Server {
    let sp = ServerParams {
        synch_mode,
        port: 0,
        coach_port: 0,
        olcoach_port: 0,
        ..ServerParams::default()
    };
    rt.block_on(Server::bind(ServerConfig {
        server: sp,
        ..ServerConfig::default()
    }))
    .unwrap()
}
