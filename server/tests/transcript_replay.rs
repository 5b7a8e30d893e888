//! Replays the clients' side of the rcssserver fixtures against the embedded server
//! over real loopback UDP (free ports everywhere), cycle by cycle in synch mode, all
//! connections of a run together, and compares what comes back with what rcssserver
//! sent:
//! - the handshake: init reply, the `server_param` / `player_param` / `player_type`
//!   keys, 18 `player_type`s, `(ok synch_see)` for v18+;
//! - every `ok` / `error` / `warning` string, in order;
//! - one `sense_body` per cycle (plus one per `(sense_body)` request);
//! - which cycles carry a `see` (the visual timing) while nothing moves.
//!
//! Driving: each client's lines are cut into segments ending with its `(done)`. In a
//! round every client that receives `(think)` waits for it, sends its segment's
//! commands, then `(done)`; a client without thinks yet (a trainer or coach before
//! `(eye on)`) sends its commands at once and its `(done)` after its first `(think)`.

use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use bridge::params::ServerParams;
use bridge::transcript::{Direction, parse};
use server::net::{Server, ServerConfig};

const DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/fixtures/rcssserver"
);

fn start(extra: &[&str]) -> (tokio::runtime::Runtime, Server) {
    let mut sp = ServerParams::default();
    let mut pp = bridge::PlayerParams::default();
    for a in [
        "server::synch_mode=true",
        "server::auto_mode=false",
        "server::port=0",
        "server::coach_port=0",
        "server::olcoach_port=0",
    ]
    .iter()
    .chain(extra)
    {
        sp.apply_assignment(&mut pp, a).unwrap();
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let server = rt
        .block_on(Server::bind(ServerConfig {
            server: sp,
            player: pp,
            seed: 1,
            ..ServerConfig::default()
        }))
        .unwrap();
    (rt, server)
}

fn is_reply(p: &[u8]) -> bool {
    p.starts_with(b"(ok ") || p.starts_with(b"(error ") || p.starts_with(b"(warning ")
}

fn param_keys(p: &[u8]) -> Vec<String> {
    let s = String::from_utf8_lossy(p);
    s.split('(')
        .skip(2)
        .filter_map(|t| t.split(' ').next().map(str::to_string))
        .collect()
}

/// `(ok look T ...)` carries noisy positions: keep its time and object names.
fn normalize_reply(r: &str) -> String {
    if !r.starts_with("(ok look ") {
        return r.to_string();
    }
    let time = r.split(' ').nth(2).unwrap_or("");
    let names: Vec<&str> = r
        .match_indices("((")
        .map(|(i, _)| {
            let end = r[i..].find(')').map(|e| i + e + 1).unwrap_or(r.len());
            &r[i + 1..end]
        })
        .collect();
    format!("(ok look {time} {})", names.join(" "))
}

/// What a client got: the handshake, then the messages between consecutive thinks.
#[derive(Debug, Default, Clone)]
struct Received {
    handshake: Vec<Vec<u8>>,
    windows: Vec<Vec<Vec<u8>>>,
}

impl Received {
    fn push(&mut self, m: Vec<u8>) {
        if m == b"(think)" {
            self.windows.push(Vec::new());
        } else if let Some(w) = self.windows.last_mut() {
            w.push(m);
        } else {
            self.handshake.push(m);
        }
    }
    fn replies(&self) -> Vec<String> {
        self.handshake
            .iter()
            .chain(self.windows.iter().flatten())
            .filter(|m| is_reply(m))
            .map(|m| normalize_reply(&String::from_utf8_lossy(m)))
            .collect()
    }
    fn kinds(&self, n: usize) -> Vec<Vec<String>> {
        self.windows
            .iter()
            .take(n)
            .map(|w| {
                w.iter()
                    .map(|m| {
                        let s = String::from_utf8_lossy(m);
                        let end = s.find([' ', ')']).unwrap_or(s.len());
                        s[1.min(s.len())..end].to_string()
                    })
                    .collect()
            })
            .collect()
    }
    /// Every `hear`, without its time.
    fn hears(&self) -> Vec<String> {
        self.windows
            .iter()
            .flatten()
            .filter(|m| m.starts_with(b"(hear "))
            .map(|m| {
                let s = String::from_utf8_lossy(m);
                s.splitn(3, ' ').nth(2).unwrap_or("").to_string()
            })
            .collect()
    }
    fn count_in(&self, n: usize, prefix: &[u8]) -> Vec<usize> {
        self.windows
            .iter()
            .take(n)
            .map(|w| w.iter().filter(|m| m.starts_with(prefix)).count())
            .collect()
    }
}

struct Segment {
    cmds: Vec<(Vec<u8>, bool)>,
    done: bool,
}

struct Client {
    name: String,
    port: u16,
    sock: UdpSocket,
    segments: std::vec::IntoIter<Segment>,
    expected: Received,
    got: Received,
    think_mode: bool,
    pending_done: bool,
    compressed: bool,
    finished: bool,
}

fn load(file: &str) -> (Vec<u8>, u16, Vec<Segment>, Received) {
    let path = format!("{DIR}/{file}");
    let raw = std::fs::read(&path).expect("fixture");
    let lines = parse(&raw).unwrap();
    let text = String::from_utf8_lossy(&raw);
    let mut no_nul = Vec::new();
    let mut next = false;
    for l in text.lines() {
        if l.starts_with("# next datagram sent WITHOUT trailing NUL") {
            next = true;
        } else if l.starts_with("> ") {
            no_nul.push(std::mem::take(&mut next));
        }
    }
    let mut expected = Received::default();
    let mut sent = Vec::new();
    for l in &lines {
        match l.direction {
            Direction::FromServer => expected.push(l.payload.clone()),
            Direction::ToServer => sent.push(l.payload.clone()),
        }
    }
    let port = lines[0].port;
    let init = sent[0].clone();
    let mut segments = Vec::new();
    let mut cur = Vec::new();
    for (k, p) in sent.into_iter().enumerate().skip(1) {
        if p == b"(done)" {
            segments.push(Segment {
                cmds: std::mem::take(&mut cur),
                done: true,
            });
        } else {
            cur.push((p, no_nul[k]));
        }
    }
    if !cur.is_empty() {
        segments.push(Segment {
            cmds: cur,
            done: false,
        });
    }
    (init, port, segments, expected)
}

impl Client {
    fn recv(&mut self) -> Option<Vec<u8>> {
        let mut buf = vec![0u8; 65536];
        let n = self.sock.recv(&mut buf).ok()?;
        let mut d = buf[..n].to_vec();
        if self.compressed && d.first() == Some(&0x78) {
            d = bridge::compress::inflate(&d).ok()?;
        }
        while d.last() == Some(&0) {
            d.pop();
        }
        Some(d)
    }

    fn send(&mut self, payload: &[u8], no_nul: bool) {
        let mut d = payload.to_vec();
        if !no_nul {
            d.push(0);
        }
        if self.compressed {
            d = bridge::compress::deflate(&d, 6);
        }
        self.sock.send(&d).unwrap();
        let s = String::from_utf8_lossy(payload).into_owned();
        if s == "(eye on)" {
            self.think_mode = true;
        } else if s == "(eye off)" {
            self.think_mode = self.port == 6000;
        }
        if let Some(level) = s
            .strip_prefix("(compression ")
            .and_then(|s| s.trim_end_matches(')').parse::<i32>().ok())
        {
            // The reply to (compression N) is plain, to (compression -1) compressed.
            if (1..=9).contains(&level) {
                if let Some(m) = self.recv() {
                    self.got.push(m);
                }
                self.compressed = true;
            } else if level <= 0 {
                if let Some(m) = self.recv() {
                    self.got.push(m);
                }
                self.compressed = false;
            }
        }
    }

    /// Read until the next (think).
    fn wait_think(&mut self) -> bool {
        while let Some(m) = self.recv() {
            let think = m == b"(think)";
            self.got.push(m);
            if think {
                return true;
            }
        }
        false
    }

    /// Read what is there without waiting for a think.
    fn drain(&mut self) {
        self.sock
            .set_read_timeout(Some(Duration::from_millis(30)))
            .unwrap();
        while let Some(m) = self.recv() {
            self.got.push(m);
        }
        self.sock
            .set_read_timeout(Some(Duration::from_secs(3)))
            .unwrap();
    }
}

/// Replay `files` (in connection order; `None` is a silent player that only answers
/// `(done)`, given by its init line) and return (name, got, expected) per file.
fn replay(files: &[Result<&str, &str>], extra: &[&str]) -> Vec<(String, Received, Received)> {
    replay_to_end(files, extra, false).0
}

/// As [`replay`]; with `to_end`, wait for the match to end by itself and return how.
fn replay_to_end(
    files: &[Result<&str, &str>],
    extra: &[&str],
    to_end: bool,
) -> (Vec<(String, Received, Received)>, server::net::MatchResult) {
    let (rt, server) = start(extra);
    let (pp, tp, cp) = server.ports();
    let mut clients = Vec::new();
    for f in files {
        let (name, init, port, segments, expected) = match f {
            Ok(file) => {
                let (init, port, segments, expected) = load(file);
                (file.to_string(), init, port, segments, expected)
            }
            Err(init) => {
                // A silent player; the non-goalies kick whenever they can (the
                // unrecorded Alpha 3 took the kick-off in the teams run).
                let kick = !init.contains("goalie");
                let segs = (0..2000)
                    .map(|_| Segment {
                        cmds: if kick {
                            vec![(b"(kick 20 0)".to_vec(), false)]
                        } else {
                            Vec::new()
                        },
                        done: true,
                    })
                    .collect();
                (
                    init.to_string(),
                    init.as_bytes().to_vec(),
                    6000,
                    segs,
                    Received::default(),
                )
            }
        };
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
        let to = match port {
            6000 => pp,
            6001 => tp,
            _ => cp,
        };
        let mut d = init.clone();
        d.push(0);
        sock.send_to(&d, SocketAddr::from(([127, 0, 0, 1], to)))
            .unwrap();
        let mut buf = vec![0u8; 65536];
        let (n, from) = sock.recv_from(&mut buf).expect("init reply");
        sock.connect(from).unwrap();
        let mut c = Client {
            name,
            port,
            sock,
            segments: segments.into_iter(),
            expected,
            got: Received::default(),
            think_mode: port == 6000,
            pending_done: false,
            compressed: false,
            finished: false,
        };
        let mut first = buf[..n].to_vec();
        while first.last() == Some(&0) {
            first.pop();
        }
        c.got.push(first);
        if !c.think_mode {
            c.drain();
        }
        clients.push(c);
    }
    for _round in 0..3000 {
        if clients
            .iter()
            .filter(|c| c.name.ends_with(".txt"))
            .all(|c| c.finished)
        {
            break;
        }
        round(&mut clients);
    }
    let result = if to_end {
        // Keep answering until the server ends the match by itself.
        let handle = std::thread::spawn(move || rt.block_on(server.run_until_end()));
        while !handle.is_finished() {
            for c in clients.iter_mut().filter(|c| c.think_mode) {
                c.sock
                    .set_read_timeout(Some(Duration::from_millis(20)))
                    .unwrap();
                while let Some(m) = c.recv() {
                    let think = m == b"(think)";
                    c.got.push(m);
                    if think {
                        c.send(b"(done)", false);
                    }
                }
            }
        }
        handle.join().unwrap()
    } else {
        for c in clients.iter_mut() {
            c.drain();
        }
        rt.block_on(server.stop())
    };
    let runs = clients
        .into_iter()
        .filter(|c| c.name.ends_with(".txt"))
        .map(|c| (c.name, c.got, c.expected))
        .collect();
    (runs, result)
}

/// A round: every client that gets (think) waits for it; then every client sends its
/// segment's commands; then the (done)s (the recorder's own order).
fn round(clients: &mut [Client]) {
    let mut acting = vec![false; clients.len()];
    let mut skip = vec![false; clients.len()];
    for (k, c) in clients.iter_mut().enumerate() {
        if c.finished {
            continue;
        }
        acting[k] = c.think_mode;
        if c.think_mode {
            // A player that connected after this cycle's (think) went out joins in
            // the next round.
            let fresh = c.got.windows.is_empty();
            if fresh {
                c.sock
                    .set_read_timeout(Some(Duration::from_millis(200)))
                    .unwrap();
            }
            let ok = c.wait_think();
            c.sock
                .set_read_timeout(Some(Duration::from_secs(3)))
                .unwrap();
            if !ok && fresh {
                skip[k] = true;
            } else if !ok {
                c.finished = true;
            }
        }
    }
    let mut dones = Vec::new();
    for (k, c) in clients.iter_mut().enumerate() {
        if c.finished || skip[k] {
            continue;
        }
        if c.pending_done {
            c.pending_done = false;
            dones.push(k);
            continue;
        }
        let Some(seg) = c.segments.next() else {
            c.finished = true;
            continue;
        };
        for (p, no_nul) in &seg.cmds {
            c.send(p, *no_nul);
        }
        if seg.done {
            if acting[k] || !c.think_mode {
                dones.push(k);
            } else {
                c.pending_done = true;
            }
        }
        if seg.cmds.iter().any(|(p, _)| p == b"(bye)") {
            c.finished = true;
        }
    }
    for k in dones {
        clients[k].send(b"(done)", false);
    }
    for c in clients.iter_mut().filter(|c| !c.think_mode && !c.finished) {
        c.drain();
    }
}

fn check_handshake(name: &str, got: &Received, expected: &Received) {
    assert_eq!(
        got.handshake[0], expected.handshake[0],
        "{name}: init reply"
    );
    for k in 1..3 {
        assert_eq!(
            param_keys(&got.handshake[k]),
            param_keys(&expected.handshake[k]),
            "{name}: param keys of message {k}"
        );
    }
    let types = |r: &Received| {
        r.handshake
            .iter()
            .filter(|m| m.starts_with(b"(player_type "))
            .map(|m| param_keys(m))
            .collect::<Vec<_>>()
    };
    assert_eq!(types(got), types(expected), "{name}: player_type keys");
}

/// The same kinds of message in the same order in every window between two thinks
/// (the last window, cut by the end of the recording, excepted).
fn same_kinds(name: &str, got: &Received, exp: &Received) {
    same_kinds_but(name, got, exp, &[]);
}

/// [`same_kinds`] with some kinds left out (`hear`, where its cycle depends on a
/// client that was not recorded, or on noisy physics).
fn same_kinds_but(name: &str, got: &Received, exp: &Received, but: &[&str]) {
    let n = got.windows.len().min(exp.windows.len()).saturating_sub(1);
    let keep = |v: Vec<Vec<String>>| {
        v.into_iter()
            .map(|w| {
                w.into_iter()
                    .filter(|k| !but.contains(&k.as_str()))
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    let (gk, ek) = (keep(got.kinds(n)), keep(exp.kinds(n)));
    let bad: Vec<_> = gk
        .iter()
        .zip(&ek)
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .map(|(k, (a, b))| format!("window {k}: ours {a:?} theirs {b:?}"))
        .collect();
    assert!(
        bad.is_empty(),
        "{name}: {} windows differ:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

/// Until the first noisy command (`turn`, `dash`, `kick`), a player's percepts are
/// deterministic: `sense_body` must be byte-identical, and every `see` must list the
/// same objects at the same distances and directions (change values are compared where
/// both have them; between 20 and 40 m their presence is random).
fn same_bytes_until_noise(
    name: &str,
    got: &Received,
    exp: &Received,
    windows: std::ops::Range<usize>,
) {
    let see = |m: &[u8]| match bridge::ServerMessage::decode(m).map(|d| d.message) {
        Ok(bridge::ServerMessage::See(s)) => Some(s),
        _ => None,
    };
    let g6 = |v: f64| {
        let mut o = Vec::new();
        bridge::num::write_g6(&mut o, v);
        String::from_utf8(o).unwrap()
    };
    let mut sees = 0;
    for k in windows {
        let (a, b) = (&got.windows[k], &exp.windows[k]);
        let sb = |w: &Vec<Vec<u8>>| {
            w.iter()
                .filter(|m| m.starts_with(b"(sense_body "))
                .map(|m| String::from_utf8_lossy(m).into_owned())
                .collect::<Vec<_>>()
        };
        assert_eq!(sb(a), sb(b), "{name}: sense_body in window {k}");
        let sa: Vec<_> = a.iter().filter_map(|m| see(m)).collect();
        let sb: Vec<_> = b.iter().filter_map(|m| see(m)).collect();
        assert_eq!(sa.len(), sb.len(), "{name}: sees in window {k}");
        for (x, y) in sa.iter().zip(&sb) {
            sees += 1;
            assert_eq!(x.time, y.time);
            let names =
                |s: &bridge::See| s.objects.iter().map(|o| o.name.clone()).collect::<Vec<_>>();
            assert_eq!(
                names(x),
                names(y),
                "{name}: objects of the see in window {k}"
            );
            for (o, p) in x.objects.iter().zip(&y.objects) {
                assert_eq!(
                    (o.dist.map(g6), g6(o.dir)),
                    (p.dist.map(g6), g6(p.dir)),
                    "{name}: {:?} in window {k}",
                    o.name
                );
                if let (Some(c), Some(d)) = (o.change, p.change) {
                    assert_eq!(
                        (g6(c.0), g6(c.1)),
                        (g6(d.0), g6(d.1)),
                        "{name}: {:?}",
                        o.name
                    );
                }
            }
        }
    }
    assert!(sees > 0, "{name}: no see compared");
}

fn report(runs: &[(String, Received, Received)]) {
    for (name, got, exp) in runs {
        eprintln!(
            "{name}: windows ours {} theirs {}; replies ours {} theirs {}",
            got.windows.len(),
            exp.windows.len(),
            got.replies().len(),
            exp.replies().len()
        );
    }
}

#[test]
fn p19_player_and_trainer() {
    let runs = replay(
        &[Ok("p19_single.player.txt"), Ok("p19_single.trainer.txt")],
        &["server::coach_w_referee=true"],
    );
    report(&runs);
    for (name, got, exp) in &runs {
        check_handshake(name, got, exp);
        assert_eq!(got.replies(), exp.replies(), "{name}");
    }
    let (_, got, exp) = &runs[0];
    assert_eq!(got.count_in(40, b"(see "), exp.count_in(40, b"(see "));
    assert_eq!(
        got.count_in(190, b"(sense_body "),
        exp.count_in(190, b"(sense_body ")
    );
    assert_eq!(got.count_in(190, b"(hear "), exp.count_in(190, b"(hear "));
    for (name, got, exp) in &runs {
        same_kinds(name, got, exp);
    }
    // (done), (move -10 0), (done): the first (turn 30) comes in the fourth window.
    same_bytes_until_noise("p19_single.player.txt", got, exp, 0..3);
}

#[test]
fn p15_player_and_trainer() {
    // The p15 run used the same trainer script as p19 (its trainer was not recorded):
    // replay p19's trainer next to the v15 player.
    let runs = replay(
        &[Ok("p15_single.player.txt"), Ok("p19_single.trainer.txt")],
        &["server::coach_w_referee=true"],
    );
    report(&runs);
    let (name, got, exp) = &runs[0];
    check_handshake(name, got, exp);
    assert_eq!(got.replies(), exp.replies(), "{name}");
    let (_, got, exp) = &runs[0];
    // rcssserver's quarter-step visual timing for a v15 player without synch_see,
    // through wide/narrow/normal changes and the switch to synch_see.
    assert_eq!(got.count_in(40, b"(see "), exp.count_in(40, b"(see "));
    assert_eq!(
        got.count_in(190, b"(sense_body "),
        exp.count_in(190, b"(sense_body ")
    );
    same_bytes_until_noise(name, got, exp, 0..3);
    // Hear and change_player_type come from the trainer, replayed from p19's run.
    same_kinds_but(name, got, exp, &["hear", "change_player_type"]);
    assert_eq!(got.hears(), exp.hears(), "{name}: hear messages");
}

#[test]
fn compression_player() {
    let runs = replay(&[Ok("compression.player.txt")], &[]);
    report(&runs);
    let (name, got, exp) = &runs[0];
    check_handshake(name, got, exp);
    assert_eq!(got.replies(), exp.replies());
    assert_eq!(
        got.count_in(200, b"(sense_body "),
        exp.count_in(200, b"(sense_body ")
    );
    same_kinds(name, got, exp);
    same_bytes_until_noise(name, got, exp, 0..1);
}

#[test]
fn goalie_run() {
    let runs = replay(
        &[
            Ok("goalie.goalie.txt"),
            Ok("goalie.beta_player.txt"),
            Ok("goalie.trainer.txt"),
        ],
        &["server::coach_w_referee=true"],
    );
    report(&runs);
    for (name, got, exp) in &runs {
        check_handshake(name, got, exp);
        assert_eq!(got.replies(), exp.replies(), "{name}");
        same_kinds_but(name, got, exp, &["hear"]);
        // The second catch (of a rolling ball) depends on the ball noise of that run:
        // our referee messages are rcssserver's, in order, possibly without it.
        let theirs = exp.hears();
        let mut it = theirs.iter();
        for h in got.hears() {
            assert!(
                it.any(|t| *t == h),
                "{name}: unexpected {h}; ours {:?} theirs {theirs:?}",
                got.hears()
            );
        }
        assert!(
            got.hears().len() + 3 >= theirs.len(),
            "{name}: {:?}",
            got.hears()
        );
    }
}

#[test]
fn teams_run() {
    // Alpha 1, Alpha 3, Beta 1 and Beta 3 were not recorded: they answer (done), and
    // the field players kick when the ball is in reach.
    let runs = replay(
        &[
            Err("(init Alpha (version 19) (goalie))"),
            Ok("teams.alpha2.txt"),
            Err("(init Alpha (version 19))"),
            Err("(init Beta (version 19) (goalie))"),
            Ok("teams.beta2.txt"),
            Err("(init Beta (version 19))"),
            Ok("teams.trainer.txt"),
            Ok("teams.coach_alpha.txt"),
            Ok("teams.coach_beta.txt"),
        ],
        &["server::coach_w_referee=true"],
    );
    report(&runs);
    // Once all six are on the field and before anybody moves, the players' sees
    // (teammates, opponents, the close (P) behind) are deterministic.
    for (name, got, exp) in runs.iter().take(2) {
        same_bytes_until_noise(name, got, exp, 1..3);
    }
    for (name, got, exp) in &runs {
        check_handshake(name, got, exp);
        assert_eq!(got.replies(), exp.replies(), "{name}");
    }
}

#[test]
fn short_game_in_auto_mode_ends_by_itself() {
    let (runs, result) = replay_to_end(
        &[
            Ok("short_game.alpha1.txt"),
            Err("(init Beta (version 19))"),
            Ok("short_game.coach_alpha.txt"),
        ],
        &[
            "server::auto_mode=true",
            "server::connect_wait=20",
            "server::kick_off_wait=10",
            "server::half_time=10",
            "server::nr_extra_halfs=0",
            "server::penalty_shoot_outs=false",
            "server::game_over_wait=5",
        ],
        true,
    );
    report(&runs);
    assert!(result.game_over, "{result:?}");
    assert_eq!(result.cycles, 200);
    assert!(
        result
            .result_line()
            .starts_with("RESULT left=Alpha right=Beta score=")
    );
    for (name, got, exp) in &runs {
        check_handshake(name, got, exp);
        assert_eq!(got.replies(), exp.replies(), "{name}");
        // The referee's announcements of the match's frame, in order (goals depend on
        // the noisy chase of that run).
        let frame = |hears: Vec<String>| {
            let names = [
                "kick_off_l",
                "half_time",
                "before_kick_off",
                "kick_off_r",
                "time_up",
                "time_over",
            ];
            let mut out = Vec::new();
            let mut after_goal = false;
            for h in hears {
                let is_goal = h.starts_with("referee goal_");
                if !after_goal && names.iter().any(|f| h == format!("referee {f})")) {
                    out.push(h);
                }
                after_goal = is_goal;
            }
            out
        };
        assert_eq!(frame(got.hears()), frame(exp.hears()), "{name}");
    }
}
