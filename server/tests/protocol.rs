//! Protocol rules end to end on the sans-io session over the real simulation core,
//! and the real-time loop over UDP.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use bridge::params::ServerParams;
use server::net::session::{Advance, Port, Session};
use server::net::sim_engine::SimEngine;

mod common;
use common::{addr, bind_free_ports, drain};

fn session_with(f: impl FnOnce(&mut ServerParams)) -> Session<SimEngine> {
    common::session_with(5, f)
}

fn out(s: &mut Session<SimEngine>) -> Vec<(Port, String)> {
    drain(s)
        .into_iter()
        .map(|(p, _, b)| {
            let b = b.strip_suffix(b"\0").unwrap_or(&b);
            (p, String::from_utf8_lossy(b).into_owned())
        })
        .collect()
}

fn init(s: &mut Session<SimEngine>, from: u16, msg: &str) -> Vec<(Port, String)> {
    s.handle(Port::Player, addr(from), format!("{msg}\0").as_bytes());
    out(s)
}

#[test]
fn player_handshake_versions_and_team_rules() {
    let mut s = session_with(|_| {});
    let r = init(&mut s, 5000, "(init Alpha (version 19))");
    assert_eq!(r[0].1, "(init l 1 before_kick_off)");
    assert!(r[1].1.starts_with("(server_param (audio_cut_dist 50)"));
    assert!(r[2].1.starts_with("(player_param "));
    assert_eq!(
        r.iter()
            .filter(|m| m.1.starts_with("(player_type "))
            .count(),
        18
    );
    assert_eq!(r.last().unwrap().1, "(ok synch_see)");
    // A v15 client gets the v15 key set and no automatic synch_see.
    let r = init(&mut s, 5001, "(init Alpha (version 15))");
    assert_eq!(r[0].1, "(init l 2 before_kick_off)");
    assert!(!r[1].1.contains("dist_noise_rate"));
    assert!(r.iter().all(|m| m.1 != "(ok synch_see)"));
    // Versions without a sender are refused as rcssserver does.
    for v in ["21", "7"] {
        let r = init(&mut s, 5002, &format!("(init Alpha (version {v}))"));
        assert_eq!(
            r[0].1,
            "(error no_more_player_or_goalie_or_illegal_client_version)"
        );
    }
    let r = init(&mut s, 5003, "(init Alpha (version 19.5))");
    assert_eq!(r[0].1, "(init l 3 before_kick_off)");
    // Team names: 15 characters of [A-Za-z0-9_-] at most.
    let r = init(&mut s, 5004, "(init ThisNameIsFarTooLong (version 19))");
    assert_eq!(r[0].1, "(error illegal_teamname_or_too_long_teamname)");
    let r = init(&mut s, 5004, "(init *Alpha (version 19))");
    assert_eq!(r[0].1, "(error illegal_teamname)");
    // A second goalie, and a third team.
    init(&mut s, 5005, "(init Alpha (version 19) (goalie))");
    let r = init(&mut s, 5006, "(init Alpha (version 19) (goalie))");
    assert!(r[0].1.starts_with("(error "), "{r:?}");
    init(&mut s, 5007, "(init Beta (version 19))");
    let r = init(&mut s, 5008, "(init Gamma (version 19))");
    assert!(r[0].1.starts_with("(error no_more_team"), "{r:?}");
}

#[test]
fn bye_reconnect_and_compression() {
    let mut s = session_with(|_| {});
    let r = init(&mut s, 5000, "(init Alpha (version 19))");
    let p = r[0].0;
    s.handle(p, addr(5000), b"(compression 6)\0");
    let r = out(&mut s);
    assert_eq!(r[0].1, "(ok compression 6)");
    // From now on the server's datagrams are zlib streams.
    s.handle(p, addr(5000), &bridge::compress::deflate(b"(score)\0", 6));
    let (_, _, bytes) = s.poll_transmit().unwrap();
    assert_eq!(bytes[0], 0x78);
    let plain = bridge::compress::inflate(bytes).unwrap();
    assert_eq!(plain, b"(score 0 0 0)\0");
    while s.poll_transmit().is_some() {}
    s.handle(p, addr(5000), &bridge::compress::deflate(b"(bye)\0", 6));
    out(&mut s);
    // The player's slot is free for a reconnect from another address.
    s.handle(Port::Player, addr(5100), b"(reconnect Alpha 1)\0");
    let r = out(&mut s);
    assert_eq!(r[0].1, "(reconnect l before_kick_off)");
    for bad in [&b"(reconnect Alpha 12)\0"[..], b"(reconnect Nobody 1)\0"] {
        s.handle(Port::Player, addr(5101), bad);
        let r = out(&mut s);
        assert!(r[0].1.starts_with("(error "), "{:?}", r[0]);
    }
}

#[test]
fn fullstate_follows_sense_body_for_its_side() {
    let mut s = session_with(|sp| sp.fullstate_l = true);
    let p = init(&mut s, 5000, "(init Alpha (version 19))")[0].0;
    let q = init(&mut s, 5001, "(init Beta (version 19))")[0].0;
    s.advance();
    s.handle(p, addr(5000), b"(done)\0");
    s.handle(q, addr(5001), b"(done)\0");
    out(&mut s);
    assert_eq!(s.advance(), Advance::WaitDone);
    let r = out(&mut s);
    let left: Vec<&str> = r
        .iter()
        .filter(|m| m.0 == p)
        .map(|m| m.1.as_str())
        .collect();
    let right: Vec<&str> = r
        .iter()
        .filter(|m| m.0 == q)
        .map(|m| m.1.as_str())
        .collect();
    let sb = left
        .iter()
        .position(|m| m.starts_with("(sense_body "))
        .unwrap();
    assert!(
        left[sb + 1]
            .starts_with("(fullstate 0 (pmode before_kick_off) (vmode high normal) (count ")
    );
    assert!(left[sb + 1].contains("((p l 1 0) -3 -37 0 0 0 0 0 0 (stamina 8000 1 1 130600))"));
    assert!(right.iter().all(|m| !m.starts_with("(fullstate")));
}

#[test]
fn coach_and_trainer_handshakes() {
    let mut s = session_with(|_| {});
    init(&mut s, 5000, "(init Alpha (version 19))");
    s.handle(Port::Coach, addr(5200), b"(init Alpha (version 19))\0");
    let r = out(&mut s);
    assert_eq!(r[0].1, "(init l ok)");
    assert_eq!(
        r.iter()
            .filter(|m| m.1.starts_with("(player_type "))
            .count(),
        18
    );
    s.handle(Port::Trainer, addr(5100), b"(init (version 19))\0");
    let r = out(&mut s);
    assert_eq!(r[0].1, "(init ok)");
    s.handle(Port::Trainer, addr(5101), b"(init (version 19))\0");
    let r = out(&mut s);
    assert!(r[0].1.starts_with("(error "), "a second trainer: {r:?}");
}

#[test]
fn real_time_mode_sends_sense_body_every_100_ms() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let server = bind_free_ports(&rt, false);
    let (port, _, _) = server.ports();
    let me = UdpSocket::bind("127.0.0.1:0").unwrap();
    me.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    me.send_to(b"(init Alpha (version 15))\0", addr(port))
        .unwrap();
    let mut buf = vec![0u8; 65536];
    let t0 = Instant::now();
    let (mut sbs, mut sees, mut thinks) = (0, 0, 0);
    while t0.elapsed() < Duration::from_millis(1000) {
        let Ok((n, _)) = me.recv_from(&mut buf) else {
            break;
        };
        let m = &buf[..n];
        sbs += usize::from(m.starts_with(b"(sense_body "));
        sees += usize::from(m.starts_with(b"(see "));
        thinks += usize::from(m.starts_with(b"(think)"));
    }
    let _ = rt.block_on(server.stop());
    assert_eq!(thinks, 0, "no think in real-time mode");
    assert!(
        (8..=11).contains(&sbs),
        "sense_body every 100 ms: {sbs} in 1 s"
    );
    // Normal view without synch_see: a see every 150 ms.
    assert!((5..=8).contains(&sees), "sees in 1 s: {sees}");
}

#[test]
fn an_observer_sees_steps_datagrams_referee_and_the_end() {
    use std::sync::{Arc, Mutex};
    #[derive(Default)]
    struct Seen {
        started: bool,
        steps: u32,
        received: Vec<String>,
        referee: Vec<String>,
        finished: u32,
    }
    struct Obs(Arc<Mutex<Seen>>);
    impl server::net::Observer<SimEngine> for Obs {
        fn start(&mut self, _: &SimEngine) {
            self.0.lock().unwrap().started = true;
        }
        fn step(&mut self, _: &SimEngine) {
            self.0.lock().unwrap().steps += 1;
        }
        fn received(&mut self, _: &SimEngine, from: server::net::engine::Sender<'_>, data: &[u8]) {
            let who = match from {
                server::net::engine::Sender::Player { team, unum } => format!("{team}_{unum}"),
                server::net::engine::Sender::Trainer => "trainer".into(),
                server::net::engine::Sender::OnlineCoach { team } => format!("coach_{team}"),
            };
            let text = String::from_utf8_lossy(data)
                .trim_end_matches('\0')
                .to_string();
            self.0
                .lock()
                .unwrap()
                .received
                .push(format!("{who}: {text}"));
        }
        fn referee(&mut self, _: &SimEngine, msg: &bridge::RefereeMsg) {
            let mut o = Vec::new();
            msg.write(&mut o);
            self.0
                .lock()
                .unwrap()
                .referee
                .push(String::from_utf8(o).unwrap());
        }
        fn finish(&mut self, _: &SimEngine) {
            self.0.lock().unwrap().finished += 1;
        }
    }
    let seen = Arc::new(Mutex::new(Seen::default()));
    let mut s = session_with(|_| {});
    s.set_observer(Box::new(Obs(seen.clone())));
    let p = init(&mut s, 5000, "(init Alpha (version 19))")[0].0;
    s.handle(Port::Trainer, addr(5100), b"(init (version 19))\0");
    let t = out(&mut s)[0].0;
    s.advance();
    s.handle(p, addr(5000), b"(turn 10)\0");
    s.handle(t, addr(5100), b"(start)\0");
    s.handle(p, addr(5000), b"(done)\0");
    s.advance();
    s.finish();
    s.finish();
    let seen = seen.lock().unwrap();
    assert!(seen.started);
    assert!(seen.steps >= 1);
    assert_eq!(
        seen.received,
        ["Alpha_1: (turn 10)", "trainer: (start)", "Alpha_1: (done)"]
    );
    assert_eq!(seen.referee, ["kick_off_l"]);
    assert_eq!(seen.finished, 1);
}

#[test]
fn a_monitor_gets_parameters_then_a_show_per_cycle_and_can_kick_off() {
    let mut s = session_with(|_| {});
    let p = init(&mut s, 5000, "(init Alpha (version 19))")[0].0;
    s.handle(Port::Player, addr(5900), b"(dispinit version 5)\0");
    let r = out(&mut s);
    let m = r[0].0;
    assert_ne!(m, p);
    assert!(
        r.iter().any(|x| x.1.starts_with("(server_param ")),
        "{:?}",
        &r[..1]
    );
    assert_eq!(
        r.iter()
            .filter(|x| x.1.starts_with("(player_type "))
            .count(),
        18
    );
    s.advance();
    s.handle(p, addr(5000), b"(done)\0");
    out(&mut s);
    s.advance();
    let r = out(&mut s);
    let to_monitor: Vec<&str> = r
        .iter()
        .filter(|x| x.0 == m)
        .map(|x| x.1.as_str())
        .collect();
    assert!(
        to_monitor.iter().any(|l| l.starts_with("(show 0 ")),
        "{to_monitor:?}"
    );
    assert!(
        r.iter().all(|x| x.0 != m || x.1 != "(think)"),
        "monitors get no think"
    );
    // (dispstart) kicks off; the players hear it.
    s.handle(m, addr(5900), b"(dispstart)\0");
    let r = out(&mut s);
    assert!(
        r.iter()
            .any(|x| x.0 == p && x.1 == "(hear 0 referee kick_off_l)"),
        "{r:?}"
    );
    s.handle(m, addr(5900), b"(nonsense)\0");
    let r = out(&mut s);
    assert_eq!(r, [(m, "(error illegal_command_form)".to_string())]);
    s.handle(m, addr(5900), b"(dispbye)\0");
    s.handle(p, addr(5000), b"(done)\0");
    out(&mut s);
    s.advance();
    assert!(out(&mut s).iter().all(|x| x.0 != m));
}

/// Issue 12, item 2: rcssserver tells an online coach that the speaker is a goalie,
/// `(hear T (p "Team" N goalie) "msg")`; a field player's say has no marker.
#[test]
fn the_online_coach_hears_a_goalie_say_with_the_goalie_marker() {
    let mut s = session_with(|_| {});
    let g = init(&mut s, 5000, "(init Alpha (version 19) (goalie))")[0].0;
    let f = init(&mut s, 5001, "(init Alpha (version 19))")[0].0;
    s.handle(Port::Coach, addr(5200), b"(init Alpha (version 19))\0");
    let coach = out(&mut s)[0].0;
    s.handle(g, addr(5000), b"(say \"RkfZO L0(o\")\0");
    s.handle(f, addr(5001), b"(say \"abc\")\0");
    let mut heard = Vec::new();
    for _ in 0..3 {
        s.advance();
        s.handle(g, addr(5000), b"(done)\0");
        s.handle(f, addr(5001), b"(done)\0");
        heard.extend(
            out(&mut s)
                .into_iter()
                .filter(|m| m.0 == coach && m.1.starts_with("(hear "))
                .map(|m| m.1),
        );
    }
    assert!(
        heard
            .iter()
            .any(|m| m.ends_with("(p \"Alpha\" 1 goalie) \"RkfZO L0(o\")")),
        "{heard:?}"
    );
    assert!(
        heard
            .iter()
            .any(|m| m.ends_with("(p \"Alpha\" 2) \"abc\")")),
        "{heard:?}"
    );
    // And the coach's own decoder reads both forms.
    for m in &heard {
        bridge::AnyMessage::decode(bridge::ClientKind::OnlineCoach, true, m.as_bytes())
            .unwrap_or_else(|e| panic!("{m}: {e}"));
    }
}

/// As rcssserver 19 (measured): the clang parser takes a freeform string of letters,
/// digits, space and `( ) * + - . / < > ? _` only, so a say with `:` `@` `=` or `%` is
/// `(error could_not_parse_say)` (lockerroom's first switch format drew it on
/// rcssserver every time, and our server took it); and a goalie's clang versions reach
/// its coach with the goalie marker, `(clang (ver (p "Alpha" 1 goalie) 7 16))`.
#[test]
fn the_online_coach_s_freeform_is_parsed_as_rcssserver_parses_it() {
    let mut s = session_with(|_| {});
    let g = init(&mut s, 5000, "(init Alpha (version 19) (goalie))")[0].0;
    s.handle(Port::Coach, addr(5200), b"(init Alpha (version 19))\0");
    let coach = out(&mut s)[0].0;
    s.handle(g, addr(5000), b"(clang (ver 7 16))\0");
    let to_coach: Vec<String> = out(&mut s)
        .into_iter()
        .filter(|m| m.0 == coach)
        .map(|m| m.1)
        .collect();
    assert!(
        to_coach
            .iter()
            .any(|m| m.starts_with("(clang (ver (p \"Alpha\" 1 goalie) 7 16))")),
        "{to_coach:?}"
    );
    let mut reply = |text: &str| -> String {
        let cmd = format!("(say (freeform \"{text}\"))\0");
        s.handle(coach, addr(5200), cmd.as_bytes());
        out(&mut s)
            .into_iter()
            .filter(|m| m.0 == coach)
            .map(|m| m.1)
            .find(|m| m.contains("say"))
            .unwrap_or_default()
    };
    assert!(reply("lr/f/2-4-4/3001/default-v1").starts_with("(ok say)"));
    for bad in ["lr:f=4-4-2@0:v=default-v1", "a%b", "a,b", "a=b", ""] {
        assert!(
            reply(bad).starts_with("(error could_not_parse_say)"),
            "{bad:?}"
        );
    }
}

/// Found by `diff-server` against rcssserver 19: sense_body cuts the head angle and
/// the speed direction toward zero (`Rad2IDeg`), so `(turn_neck -15.6)` reads -15;
/// and a trainer with `(ear on)` hears a player's say at once, stamped with the
/// current time, before the next step.
#[test]
fn head_angles_are_cut_toward_zero_and_the_trainer_hears_says_at_once() {
    let mut s = session_with(|_| {});
    let p = init(&mut s, 5000, "(init Alpha (version 19))")[0].0;
    s.handle(Port::Trainer, addr(5100), b"(init (version 19))\0");
    let t = out(&mut s)[0].0;
    s.handle(t, addr(5100), b"(ear on)\0");
    out(&mut s);
    s.advance();
    s.handle(p, addr(5000), b"(turn_neck -15.6)\0");
    s.handle(p, addr(5000), b"(say \"hi\")\0");
    let now = out(&mut s);
    assert!(
        now.iter().any(|m| m.1 == "(hear 0 (p \"Alpha\" 1) \"hi\")"),
        "{now:?}"
    );
    s.handle(p, addr(5000), b"(done)\0");
    s.advance();
    let r = out(&mut s);
    let sb = r
        .iter()
        .find(|m| m.0 == p && m.1.starts_with("(sense_body "))
        .expect("a sense_body");
    assert!(sb.1.contains("(head_angle -15)"), "{}", sb.1);
}
