//! Issue 12, item 1: in synch mode rcssserver sleeps 50 ms before each `(think)` while
//! the time is still 0 (stadium.cpp, `doSendThink`), so `connect_wait` (counted in
//! steps) lasts `connect_wait * 50 ms` of wall time and clients that join over a few
//! seconds still get in. Ours ran through it in milliseconds, kicked off, and played
//! the match out before helios-base's later players had started.

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use bridge::params::ServerParams;
use server::net::{Server, ServerConfig};

/// A player that answers every `(think)` with `(done)` at once, until told to stop.
fn eager_player(port: u16, team: &str, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<String> {
    let team = team.to_string();
    std::thread::spawn(move || {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        s.set_read_timeout(Some(Duration::from_millis(500)))
            .unwrap();
        s.send_to(
            format!("(init {team} (version 19))\0").as_bytes(),
            ("127.0.0.1", port),
        )
        .unwrap();
        let mut buf = [0u8; 8192];
        let Ok((n, from)) = s.recv_from(&mut buf) else {
            return "no reply: the server had stopped".to_string();
        };
        s.set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let init = String::from_utf8_lossy(&buf[..n])
            .trim_end_matches('\0')
            .to_string();
        while !stop.load(Ordering::Relaxed) {
            if let Ok((n, _)) = s.recv_from(&mut buf)
                && buf[..n].starts_with(b"(think)")
            {
                let _ = s.send_to(b"(done)\0", from);
            }
        }
        init
    })
}

#[test]
fn a_player_joining_two_seconds_late_still_gets_in_before_kick_off() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let sp = ServerParams {
        synch_mode: true,
        auto_mode: true,
        connect_wait: 200,
        kick_off_wait: 20,
        port: 0,
        coach_port: 0,
        olcoach_port: 0,
        ..ServerParams::default()
    };
    let server = rt
        .block_on(Server::bind(ServerConfig {
            server: sp,
            ..ServerConfig::default()
        }))
        .unwrap();
    let port = server.ports().0;
    let stop = Arc::new(AtomicBool::new(false));
    let first = eager_player(port, "Alpha", stop.clone());
    let t0 = Instant::now();
    std::thread::sleep(Duration::from_secs(2));
    let late = eager_player(port, "Beta", stop.clone());
    std::thread::sleep(Duration::from_millis(300));
    stop.store(true, Ordering::Relaxed);
    let first = first.join().unwrap();
    let late = late.join().unwrap();
    let r = rt.block_on(server.stop());
    assert_eq!(first, "(init l 1 before_kick_off)");
    assert_eq!(
        late,
        "(init r 1 before_kick_off)",
        "a client joining {:?} after the first found the match under way",
        t0.elapsed()
    );
    assert_eq!(r.cycles, 0, "the clock ran during connect_wait: {r:?}");
    // 2.3 s at 50 ms a think is at most 46 rounds; with no pause it is thousands.
    assert!(r.thinks <= 60, "{} thinks in 2.3 s", r.thinks);
}
