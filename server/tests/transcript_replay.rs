//! Replays the clients' side of the rcssserver fixtures against the embedded server
//! over real loopback UDP (free ports everywhere), cycle by cycle in synch mode, and
//! compares what comes back with what rcssserver sent:
//! - the handshake: init reply, the `server_param` / `player_param` keys, 18
//!   `player_type`s, `(ok synch_see)` for v18+;
//! - every `ok` / `error` / `warning` string, in order;
//! - one `sense_body` and one `(think)` per cycle, plus one per `(sense_body)` request;
//! - which cycles carry a `see` (the visual timing) while the player stands still.

use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use bridge::params::ServerParams;
use bridge::transcript::{Direction, TranscriptLine, parse};
use server::net::{Server, ServerConfig};

fn fixture(name: &str) -> Vec<TranscriptLine> {
    let path = format!("{}/../../shared/fixtures/rcssserver/{name}", env!("CARGO_MANIFEST_DIR"));
    parse(&std::fs::read(path).expect("fixture")).expect("transcript")
}

fn start(extra: &[&str]) -> (tokio::runtime::Runtime, Server) {
    let mut sp = ServerParams::default();
    let mut pp = bridge::PlayerParams::default();
    for a in ["server::synch_mode=true", "server::auto_mode=false", "server::port=0", "server::coach_port=0", "server::olcoach_port=0"]
        .iter()
        .chain(extra)
    {
        sp.apply_assignment(&mut pp, a).unwrap();
    }
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    let server = rt
        .block_on(Server::bind(ServerConfig { server: sp, player: pp, seed: 1, ..ServerConfig::default() }))
        .unwrap();
    (rt, server)
}

fn kind(payload: &[u8]) -> String {
    let end = payload
        .iter()
        .position(|&b| b == b' ' || b == b')')
        .unwrap_or(payload.len());
    String::from_utf8_lossy(&payload[1.min(payload.len())..end]).into_owned()
}

fn is_reply(p: &[u8]) -> bool {
    p.starts_with(b"(ok ") || p.starts_with(b"(error ") || p.starts_with(b"(warning ")
}

fn param_keys(p: &[u8]) -> Vec<String> {
    let s = String::from_utf8_lossy(p);
    s.split('(').skip(2).filter_map(|t| t.split(' ').next().map(str::to_string)).collect()
}

/// What one client got, split at each `(think)`.
#[derive(Debug, Default)]
struct Received {
    handshake: Vec<Vec<u8>>,
    windows: Vec<Vec<Vec<u8>>>,
}

fn recv_one(sock: &UdpSocket, compressed: bool) -> Option<Vec<u8>> {
    let mut buf = vec![0u8; 65536];
    let n = sock.recv(&mut buf).ok()?;
    let mut d = buf[..n].to_vec();
    if compressed && d.first() == Some(&0x78) {
        d = bridge::compress::inflate(&d).ok()?;
    }
    while d.last() == Some(&0) {
        d.pop();
    }
    Some(d)
}

/// Replay one player transcript alone. Returns what we got and the fixture's view.
fn replay_player(file: &str, extra: &[&str]) -> (Received, Received) {
    let lines = fixture(file);
    let (_rt, server) = start(extra);
    let (port, _, _) = server.ports();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
    let sent: Vec<&TranscriptLine> = lines.iter().filter(|l| l.direction == Direction::ToServer).collect();
    // Expected, split the same way.
    let mut expected = Received::default();
    let mut in_hs = true;
    for l in &lines {
        if l.direction != Direction::FromServer {
            continue;
        }
        if l.payload == b"(think)" {
            in_hs = false;
            expected.windows.push(Vec::new());
            continue;
        }
        if in_hs {
            expected.handshake.push(l.payload.clone());
        } else if let Some(w) = expected.windows.last_mut() {
            w.push(l.payload.clone());
        }
    }
    // The handshake.
    let init = &sent[0].payload;
    let mut dg = init.clone();
    dg.push(0);
    sock.send_to(&dg, SocketAddr::from(([127, 0, 0, 1], port))).unwrap();
    let mut got = Received::default();
    let mut compressed = false;
    let mut peer = None;
    let mut buf = vec![0u8; 65536];
    loop {
        let (n, from) = sock.recv_from(&mut buf).expect("handshake reply");
        peer = peer.or(Some(from));
        let mut d = buf[..n].to_vec();
        while d.last() == Some(&0) {
            d.pop();
        }
        if d == b"(think)" {
            break;
        }
        got.handshake.push(d);
    }
    sock.connect(peer.unwrap()).unwrap();
    // Segments: commands up to each (done).
    let mut segment: Vec<Vec<u8>> = Vec::new();
    let mut window: Vec<Vec<u8>> = Vec::new();
    let mut idx = 1;
    let mut no_nul_next = false;
    let raw = std::fs::read_to_string(format!("{}/../../shared/fixtures/rcssserver/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let unterminated: Vec<bool> = {
        let mut v = Vec::new();
        for line in raw.lines() {
            if line.starts_with("# next datagram sent WITHOUT trailing NUL") {
                no_nul_next = true;
            } else if line.starts_with("> ") {
                v.push(std::mem::take(&mut no_nul_next));
            }
        }
        v
    };
    while idx < sent.len() {
        segment.clear();
        while idx < sent.len() {
            let p = sent[idx].payload.clone();
            let no_nul = unterminated[idx];
            idx += 1;
            let done = p == b"(done)";
            segment.push(p.clone());
            let mut d = p;
            if !no_nul {
                d.push(0);
            }
            if compressed {
                d = bridge::compress::deflate(&d, 6);
            }
            sock.send(&d).unwrap();
            if let Some(level) = std::str::from_utf8(&segment[segment.len() - 1]).ok().and_then(|s| s.strip_prefix("(compression ")).and_then(|s| s.trim_end_matches(')').parse::<i32>().ok()) {
                if (1..=9).contains(&level) {
                    // The reply comes uncompressed; everything after it is compressed.
                    window.push(recv_one(&sock, false).unwrap());
                    compressed = true;
                } else if level <= 0 {
                    window.push(recv_one(&sock, true).unwrap());
                    compressed = false;
                }
            }
            if done {
                break;
            }
        }
        // Everything up to the next (think).
        loop {
            let Some(d) = recv_one(&sock, compressed) else { break };
            if d == b"(think)" {
                got.windows.push(std::mem::take(&mut window));
                break;
            }
            window.push(d);
        }
        if segment.iter().any(|s| s == b"(bye)") {
            break;
        }
    }
    let _ = _rt.block_on(server.stop());
    (got, expected)
}

fn check_handshake(got: &Received, expected: &Received) {
    assert_eq!(kind(&got.handshake[0]), "init");
    assert_eq!(got.handshake[0], expected.handshake[0], "init reply");
    assert_eq!(param_keys(&got.handshake[1]), param_keys(&expected.handshake[1]), "server_param keys");
    assert_eq!(param_keys(&got.handshake[2]), param_keys(&expected.handshake[2]), "player_param keys");
    let types = |r: &Received| r.handshake.iter().filter(|m| m.starts_with(b"(player_type ")).count();
    assert_eq!(types(got), types(expected));
    let firsts = |r: &Received| r.handshake.iter().filter(|m| m.starts_with(b"(player_type ")).map(|m| param_keys(m)).next();
    assert_eq!(firsts(got), firsts(expected), "player_type keys");
    let tail = |r: &Received| r.handshake.iter().filter(|m| is_reply(m)).cloned().collect::<Vec<_>>();
    assert_eq!(tail(got), tail(expected), "replies in the handshake");
}

/// The replies the player's own commands cause (trainer-caused play-mode effects are
/// absent when the player is replayed alone, so only replies are compared).
fn replies(r: &Received) -> Vec<String> {
    r.windows
        .iter()
        .flatten()
        .filter(|m| is_reply(m))
        .map(|m| String::from_utf8_lossy(m).into_owned())
        .collect()
}

fn sees_per_window(r: &Received, n: usize) -> Vec<usize> {
    r.windows.iter().take(n).map(|w| w.iter().filter(|m| m.starts_with(b"(see ")).count()).collect()
}

#[test]
fn p19_player_replay() {
    let (got, expected) = replay_player("p19_single.player.txt", &["server::coach_w_referee=true"]);
    check_handshake(&got, &expected);
    let (g, e) = (replies(&got), replies(&expected));
    // rcssserver's replies that depend on the trainer (kick-off etc.) are absent here;
    // every reply of ours is one of rcssserver's, in the same order.
    let mut it = e.iter();
    for r in &g {
        assert!(it.any(|x| x == r), "unexpected or out-of-order reply {r}; ours {g:?}");
    }
    assert!(g.len() + 2 >= e.len(), "ours {g:?}\ntheirs {e:?}");
    // Before kick-off the player only turns and changes view: see timing must match.
    assert_eq!(sees_per_window(&got, 30), sees_per_window(&expected, 30));
    for (w, ew) in got.windows.iter().zip(&expected.windows).take(60) {
        let sb = |w: &Vec<Vec<u8>>| w.iter().filter(|m| m.starts_with(b"(sense_body ")).count();
        assert_eq!(sb(w), sb(ew));
    }
}

#[test]
fn p15_player_replay() {
    let (got, expected) = replay_player("p15_single.player.txt", &["server::coach_w_referee=true"]);
    check_handshake(&got, &expected);
    // The rcssserver quarter-step visual timing of a v15 player without synch_see,
    // through wide/narrow/normal view changes and the switch to synch_see.
    assert_eq!(sees_per_window(&got, 40), sees_per_window(&expected, 40));
    let (g, e) = (replies(&got), replies(&expected));
    let mut it = e.iter();
    for r in &g {
        assert!(it.any(|x| x == r), "unexpected or out-of-order reply {r}; ours {g:?}");
    }
}

#[test]
fn compression_player_replay() {
    let (got, expected) = replay_player("compression.player.txt", &[]);
    check_handshake(&got, &expected);
    assert_eq!(replies(&got), replies(&expected));
}
