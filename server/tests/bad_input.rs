//! Bad input never panics or stalls a cycle: each case gets rcssserver's reply or is
//! dropped and counted, and the match goes on. Sans-io (the session layer) plus one
//! run over real UDP.

use std::net::UdpSocket;
use std::time::Duration;

use bridge::params::{PlayerParams, ServerParams};
use proptest::prelude::*;
use server::net::session::{Advance, MAX_DATAGRAMS_PER_CYCLE, Port, Session, SessionConfig};
use server::net::sim_engine::SimEngine;

mod common;
use common::{addr, bind_free_ports, drain};

fn session() -> Session<SimEngine> {
    common::session_with(3, |_| {})
}

fn connect_player(s: &mut Session<SimEngine>, from: u16) -> Port {
    s.handle(Port::Player, addr(from), b"(init Alpha (version 19))\0");
    let out = drain(s);
    assert!(out[0].2.starts_with(b"(init l "));
    out[0].0
}

#[test]
fn garbage_truncated_and_oversized() {
    let mut s = session();
    let p = connect_player(&mut s, 5000);
    for bad in [
        &b"\xff\xfe\x00garbage"[..],
        b"(dash 10",
        b"(",
        b")",
        b"",
        b"(say \"unterminated",
    ] {
        s.handle(p, addr(5000), bad);
    }
    let out = drain(&mut s);
    assert!(out.iter().any(|o| o.2 == b"(error illegal_command_form)\0"));
    assert!(
        out.iter()
            .any(|o| o.2 == b"(warning message_not_null_terminated)\0")
    );
    let big = vec![b'('; 100_000];
    s.handle(p, addr(5000), &big);
    assert_eq!(s.stats().dropped_oversized, 1);
    // Garbage on the well-known ports is dropped and counted.
    s.handle(Port::Player, addr(5001), b"(dash 100)\0");
    s.handle(Port::Trainer, addr(5001), b"\x00\x01\x02");
    s.handle(Port::Coach, addr(5001), b"(look)");
    assert_eq!(s.stats().dropped_unknown_source, 3);
    assert!(drain(&mut s).is_empty());
    assert_eq!(s.advance(), Advance::WaitDone);
}

#[test]
fn strangers_and_wrong_ports_are_dropped() {
    let mut s = session();
    let p1 = connect_player(&mut s, 5000);
    let p2 = connect_player(&mut s, 5002);
    assert_ne!(p1, p2);
    // A stranger on a client's reply port.
    s.handle(p1, addr(6666), b"(turn 30)\0");
    assert_eq!(s.stats().dropped_unknown_source, 1);
    // A client on another client's reply port.
    s.handle(p2, addr(5000), b"(turn 30)\0");
    assert_eq!(s.stats().dropped_wrong_port, 1);
    // A port that does not exist.
    s.handle(Port::Client(99), addr(5000), b"(turn 30)\0");
    assert_eq!(s.stats().dropped_wrong_port, 2);
    assert!(drain(&mut s).is_empty());
}

#[test]
fn a_flood_is_bounded_per_cycle() {
    let mut s = session();
    let p = connect_player(&mut s, 5000);
    for _ in 0..1000 {
        s.handle(p, addr(5000), b"(foo)\0");
    }
    let errors = drain(&mut s).len() as u32;
    assert_eq!(errors, MAX_DATAGRAMS_PER_CYCLE);
    assert_eq!(
        s.stats().dropped_flood,
        1000 - u64::from(MAX_DATAGRAMS_PER_CYCLE)
    );
    // The next cycle accepts datagrams again.
    assert_eq!(s.advance(), Advance::WaitDone);
    drain(&mut s);
    s.handle(p, addr(5000), b"(done)\0");
    assert!(!s.waiting_for_done());
}

#[test]
fn a_silent_client_stalls_no_cycle_forever() {
    let mut s = session();
    connect_player(&mut s, 5000);
    for _ in 0..25 {
        if s.advance() == Advance::WaitDone {
            s.think_timeout();
        }
    }
    // After 20 missed dones the client is no longer waited for.
    assert_eq!(s.advance(), Advance::Idle);
    assert_eq!(s.stats().missed_dones, 20);
}

#[test]
fn trainer_and_coach_errors_are_rcssservers() {
    let mut s = session();
    connect_player(&mut s, 5000);
    s.handle(Port::Trainer, addr(5100), b"(init (version 19))\0");
    let t = drain(&mut s)[0].0;
    s.handle(Port::Coach, addr(5200), b"(init Alpha (version 19))\0");
    let c = drain(&mut s)[0].0;
    let reply = |s: &mut Session<SimEngine>, p: Port, a: u16, m: &[u8]| {
        s.handle(p, addr(a), m);
        drain(s)
            .into_iter()
            .map(|o| String::from_utf8_lossy(&o.2).into_owned())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        reply(&mut s, t, 5100, b"(bogus)"),
        ["(error unknown_command)\0"]
    );
    assert_eq!(
        reply(&mut s, t, 5100, b"(change_mode foo_bar)"),
        ["(error illegal_mode)\0"]
    );
    assert_eq!(
        reply(&mut s, t, 5100, b"(move ball 0 0)"),
        ["(error illegal_object_form)\0"]
    );
    assert_eq!(
        reply(&mut s, c, 5200, b"(say (bogus clang))"),
        ["(error could_not_parse_say)\0"]
    );
    assert_eq!(
        reply(&mut s, c, 5200, b"(ear on)"),
        ["(error unknown_command)\0"]
    );
    // A second coach for the same team, and a coach for a team that does not exist.
    let e = reply(&mut s, Port::Coach, 5201, b"(init Alpha (version 19))");
    assert_eq!(e, ["(error no_such_team_or_already_have_coach)\0"]);
    let e = reply(&mut s, Port::Coach, 5202, b"(init Nobody (version 19))");
    assert_eq!(e, ["(error no_such_team_or_already_have_coach)\0"]);
}

#[test]
fn trainer_needs_coach_mode() {
    let mut s = common::session_with(1, |sp| sp.coach_w_referee = false);
    s.handle(Port::Trainer, addr(5100), b"(init (version 19))\0");
    let out = drain(&mut s);
    assert_eq!(
        out[0].2,
        b"(error connected_offline_coach_without_coach_mode)\0"
    );
}

#[test]
fn over_real_udp_a_stranger_gets_nothing_and_the_match_goes_on() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let server = bind_free_ports(&rt, true);
    let (port, _, _) = server.ports();
    let me = UdpSocket::bind("127.0.0.1:0").unwrap();
    me.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    me.send_to(b"(init Alpha (version 19))\0", addr(port))
        .unwrap();
    let mut buf = vec![0u8; 65536];
    let (_, reply_port) = me.recv_from(&mut buf).unwrap();
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    stranger
        .set_read_timeout(Some(Duration::from_millis(300)))
        .unwrap();
    for _ in 0..50 {
        stranger.send_to(b"(dash 100)\0", reply_port).unwrap();
        stranger.send_to(&[0xff; 9000], reply_port).unwrap();
    }
    assert!(
        stranger.recv_from(&mut buf).is_err(),
        "strangers get no answer"
    );
    // The player's own oversized datagram is refused too.
    me.send_to(&[b'('; 9000], reply_port).unwrap();
    // The player still plays: think -> done -> sense_body.
    let mut thinks = 0;
    let mut from_player = 2; // the init and the oversized datagram
    while thinks < 5 {
        let (n, _) = me.recv_from(&mut buf).unwrap();
        if &buf[..n] == b"(think)\0" {
            thinks += 1;
            me.send_to(b"(done)\0", reply_port).unwrap();
            from_player += 1;
        }
    }
    let r = rt.block_on(server.stop());
    // The reply port is connected to the player, as rcssserver's `RemoteClient` is:
    // the kernel hands the server nothing from anyone else, so none of the stranger's
    // 100 datagrams was even read.
    // (The last `(done)` may still be on its way when the server stops.)
    assert!(
        r.stats.received <= from_player && r.stats.received + 1 >= from_player,
        "{} datagrams from the player, {:?}",
        from_player,
        r.stats
    );
    assert_eq!(r.stats.dropped_unknown_source, 0, "{:?}", r.stats);
    assert_eq!(r.stats.dropped_oversized, 1, "{:?}", r.stats);
    assert!(r.thinks >= 5);
}

fn fixture_payloads() -> Vec<Vec<u8>> {
    let mut v = Vec::new();
    for f in [
        "p19_single.player.txt",
        "p19_single.trainer.txt",
        "teams.coach_alpha.txt",
    ] {
        let path = format!(
            "{}/../../shared/fixtures/rcssserver/{f}",
            env!("CARGO_MANIFEST_DIR")
        );
        let lines = bridge::transcript::parse(&std::fs::read(path).unwrap()).unwrap();
        v.extend(
            lines
                .into_iter()
                .filter(|l| l.direction == bridge::transcript::Direction::ToServer)
                .map(|l| l.payload),
        );
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..600), which in 0usize..6) {
        let mut s = session();
        connect_player(&mut s, 5000);
        s.handle(Port::Trainer, addr(5100), b"(init (version 19))\0");
        s.handle(Port::Coach, addr(5200), b"(init Alpha (version 19))\0");
        drain(&mut s);
        let (port, from) = match which {
            0 => (Port::Client(0), 5000),
            1 => (Port::Client(1), 5100),
            2 => (Port::Client(2), 5200),
            3 => (Port::Player, 5300),
            4 => (Port::Trainer, 5301),
            _ => (Port::Coach, 5302),
        };
        s.handle(port, addr(from), &data);
        drain(&mut s);
        s.advance();
        drain(&mut s);
    }

    #[test]
    fn mutated_fixture_commands_never_panic(pick in any::<prop::sample::Index>(), pos in any::<prop::sample::Index>(), byte in any::<u8>(), cut in any::<bool>()) {
        let payloads = fixture_payloads();
        let mut d = payloads[pick.index(payloads.len())].clone();
        if !d.is_empty() {
            let i = pos.index(d.len());
            if cut { d.truncate(i) } else { d[i] = byte }
        }
        let mut s = session();
        connect_player(&mut s, 5000);
        s.handle(Port::Trainer, addr(5100), b"(init (version 19))\0");
        s.handle(Port::Coach, addr(5200), b"(init Alpha (version 19))\0");
        for (p, a) in [(Port::Client(0), 5000), (Port::Client(1), 5100), (Port::Client(2), 5200), (Port::Player, 5400)] {
            s.handle(p, addr(a), &d);
        }
        drain(&mut s);
        prop_assert!(s.advance() != Advance::GameOver);
    }
}

#[test]
fn the_flood_budget_renews_every_cycle_in_real_time_mode() {
    let sp = ServerParams {
        synch_mode: false,
        ..ServerParams::default()
    };
    let mut s = Session::new(
        SimEngine::new(sp, PlayerParams::default(), 2).unwrap(),
        SessionConfig {
            seed: 2,
            ..Default::default()
        },
    );
    let p = connect_player(&mut s, 5000);
    for _ in 0..200 {
        s.handle(p, addr(5000), b"(foo)\0");
    }
    assert_eq!(drain(&mut s).len() as u32, MAX_DATAGRAMS_PER_CYCLE);
    for _ in 0..10 {
        assert_eq!(s.advance(), Advance::Quantum);
    }
    drain(&mut s);
    s.handle(p, addr(5000), b"(foo)\0");
    assert_eq!(drain(&mut s).len(), 1, "accepted again in the next cycle");
}
