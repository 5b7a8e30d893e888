//! Real zenoh sessions on loopback, in two (or three) OS processes, plus one test with
//! both nodes in this process (the shaping through the zenoh transport).
//!
//! The children are this test binary itself (`std::env::current_exe()`), told their
//! role by the `BUS_TEST_ROLE` environment variable; that is why this target has its own
//! small harness (`harness = false`): `main` either plays a child role or runs the tests,
//! printing libtest's summary line. Every child is killed and reaped by the test that
//! started it ([`ChildGuard`]), endpoints are explicit tcp/127.0.0.1 ports picked free,
//! and multicast scouting is off.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use bus::{
    BusConfig, BusOptions, PlayMode, Received, SendContext, Sender, ShapingConfig, TeamBus,
    TeamKey, TeamMessage, TeamName, Transport, Unum,
};
use config::comms::{MessageKind, ProfileName};
use serde::{Deserialize, Serialize};

const ROLE: &str = "BUS_TEST_ROLE";
const ENDPOINT: &str = "BUS_TEST_ENDPOINT";
const MODE: &str = "BUS_TEST_MODE";
const KEY: &str = "BUS_TEST_KEY";
const TEAM: &str = "BUS_TEST_TEAM";

const TEAM_KEY: &str = "lockerroom-two-process-team-key";
const WRONG_KEY: &str = "an-opponent-guessing-the-key!!";

/// An agreement-like payload: what the coach publishes at sync points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct TestAgreement {
    version: u32,
    formation: String,
    homes: Vec<(f32, f32)>,
    stoppages_are_sync_points: bool,
}

fn agreement() -> TestAgreement {
    TestAgreement {
        version: 7,
        formation: "4-3-3".to_owned(),
        homes: (1..=11)
            .map(|i| (-50.0 + 4.5 * i as f32, (i as f32 * 7.0) % 30.0 - 15.0))
            .collect(),
        stoppages_are_sync_points: true,
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct TestFormation {
    name: String,
    effective_cycle: u32,
}

fn formation() -> TestFormation {
    TestFormation {
        name: "3-4-3".to_owned(),
        effective_cycle: 3000,
    }
}

fn unum(n: u8) -> Unum {
    Unum::new(n).expect("unum")
}

fn key(text: &str) -> TeamKey {
    TeamKey::from_bytes(text.as_bytes()).expect("key")
}

async fn open(cfg: &BusConfig, team: &str, me: Sender, k: &str) -> TeamBus {
    TeamBus::open(
        cfg,
        TeamName::new(team).expect("team"),
        me,
        key(k),
        BusOptions::new(ShapingConfig::profile(ProfileName::Full)),
    )
    .await
    .expect("open bus")
}

/// A child process that is killed and reaped when the guard goes, whatever happened.
struct ChildGuard {
    child: Child,
    lines: mpsc::Receiver<String>,
}

impl ChildGuard {
    fn spawn(role: &str, endpoint: &str, mode: &str, team: &str, key: &str) -> ChildGuard {
        let exe = std::env::current_exe().expect("current exe");
        let mut child = Command::new(exe)
            .env(ROLE, role)
            .env(ENDPOINT, endpoint)
            .env(MODE, mode)
            .env(TEAM, team)
            .env(KEY, key)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("spawn child");
        let stdout = child.stdout.take().expect("child stdout");
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        ChildGuard { child, lines }
    }

    /// The next line starting with `prefix`, within `timeout`.
    fn expect_line(&self, prefix: &str, timeout: Duration) -> Result<String, String> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(l) if l.starts_with(prefix) => return Ok(l),
                Ok(_) => continue,
                Err(_) => return Err(format!("no {prefix:?} line from the child in {timeout:?}")),
            }
        }
    }

    fn wait_exit(&mut self, timeout: Duration) -> Result<ExitStatus, String> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(s) = self.child.try_wait().map_err(|e| e.to_string())? {
                return Ok(s);
            }
            if Instant::now() > deadline {
                return Err(format!("child did not exit in {timeout:?}"));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn ensure(cond: bool, what: impl Into<String>) -> Result<(), String> {
    if cond { Ok(()) } else { Err(what.into()) }
}

// ---------------------------------------------------------------------------------------
// The tests (parent side).

/// The coach publishes an agreement; a player in another process receives and validates
/// it. The coach waits on zenoh's matching status before its first publication.
fn agreement_crosses_processes() -> Result<(), String> {
    let rt = common::runtime();
    rt.block_on(async {
        let team = "alpha";
        let ep = common::free_endpoint();
        let mut coach = open(
            &BusConfig::peer_listening(&ep),
            team,
            Sender::Coach,
            TEAM_KEY,
        )
        .await;
        let mut child = ChildGuard::spawn("player", &ep, "peer", team, TEAM_KEY);
        ensure(
            coach
                .wait_for_subscribers(Duration::from_secs(10))
                .await
                .map_err(|e| e.to_string())?,
            "no subscriber matched within 10 s",
        )?;
        coach.set_context(SendContext {
            cycle: 0,
            play_mode: PlayMode::BeforeKickOff,
            position: None,
        });
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut published = 0;
        while Instant::now() < deadline {
            coach
                .publish(MessageKind::Agreement, &agreement())
                .map_err(|e| e.to_string())?;
            published += 1;
            if child.child.try_wait().map_err(|e| e.to_string())?.is_some() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let line = child.expect_line("GOT", Duration::from_secs(1))?;
        let status = child.wait_exit(Duration::from_secs(5))?;
        ensure(status.success(), format!("player child failed: {status}"))?;
        ensure(published >= 1, "nothing published")?;
        ensure(
            line == "GOT version=7 homes=11",
            format!("child said {line:?}"),
        )?;
        coach.close().await.map_err(|e| e.to_string())
    })
}

/// The coach serves the agreement before the player exists; the late player fetches it
/// from the queryable.
fn late_joiner_fetches_the_agreement() -> Result<(), String> {
    let rt = common::runtime();
    rt.block_on(async {
        let team = "beta";
        let ep = common::free_endpoint();
        let mut coach = open(
            &BusConfig::peer_listening(&ep),
            team,
            Sender::Coach,
            TEAM_KEY,
        )
        .await;
        coach.set_context(SendContext {
            cycle: 1200,
            play_mode: PlayMode::PlayOn,
            position: None,
        });
        coach
            .serve_agreement(&agreement())
            .map_err(|e| e.to_string())?;
        let mut child = ChildGuard::spawn("late", &ep, "peer", team, TEAM_KEY);
        let line = child.expect_line("FETCHED", Duration::from_secs(15))?;
        let status = child.wait_exit(Duration::from_secs(5))?;
        ensure(status.success(), format!("late child failed: {status}"))?;
        ensure(
            line == "FETCHED version=7 cycle=1200 from=coach pushed=0",
            format!("child said {line:?}"),
        )?;
        coach.close().await.map_err(|e| e.to_string())
    })
}

/// Through an embedded router: an intruder without the key forges 20 messages (as the
/// coach: agreements, formations, ball messages) and then replays a genuine formation it
/// overheard 5 times. The player acts only on the genuine one and counts the rest.
fn forgeries_and_replays_are_counted_and_ignored() -> Result<(), String> {
    let rt = common::runtime();
    rt.block_on(async {
        let team = "gamma";
        let ep = common::free_endpoint();
        let t0 = Instant::now();
        let router = bus::router::start(&ep).await.map_err(|e| e.to_string())?;
        // zenoh's router would sleep its 500 ms scouting delay; with scouting off we skip it.
        let up = t0.elapsed();
        ensure(
            up < Duration::from_millis(400),
            format!("router took {up:?} to start"),
        )?;
        let mut player = open(
            &BusConfig::client(&ep),
            team,
            Sender::Player(unum(2)),
            TEAM_KEY,
        )
        .await;

        let mut control: Vec<Received> = Vec::new();
        let mut heard = 0usize;
        let pump = |player: &mut TeamBus, control: &mut Vec<Received>, heard: &mut usize| {
            control.extend(player.receive_control(0));
            *heard += Transport::receive(player, 0).len();
        };
        async fn until(
            what: &str,
            player: &mut TeamBus,
            mut pump: impl FnMut(&mut TeamBus),
            cond: impl Fn(&TeamBus) -> bool,
        ) -> Result<(), String> {
            let deadline = Instant::now() + Duration::from_secs(10);
            while Instant::now() < deadline {
                pump(player);
                if cond(player) {
                    return Ok(());
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            Err(format!(
                "timed out waiting for {what}: {:?}",
                player.counters()
            ))
        }

        let mut intruder = ChildGuard::spawn("intruder", &ep, "client", team, WRONG_KEY);
        intruder.expect_line("FORGED 20", Duration::from_secs(15))?;
        until(
            "20 authentication failures",
            &mut player,
            |p| pump(p, &mut control, &mut heard),
            |p| p.counters().receive_dropped.auth_failure >= 20,
        )
        .await?;

        let mut honest = ChildGuard::spawn("honest", &ep, "client", team, TEAM_KEY);
        let st = honest.wait_exit(Duration::from_secs(15))?;
        ensure(st.success(), format!("honest child failed: {st}"))?;
        intruder.expect_line("REPLAYED 5", Duration::from_secs(10))?;
        let st = intruder.wait_exit(Duration::from_secs(10))?;
        ensure(st.success(), format!("intruder child failed: {st}"))?;
        until(
            "5 replays and the genuine formation",
            &mut player,
            |p| pump(p, &mut control, &mut heard),
            |p| p.counters().receive_dropped.replay >= 5 && p.counters().delivered >= 1,
        )
        .await?;
        // Let anything late arrive, then check nothing forged got through.
        tokio::time::sleep(Duration::from_millis(200)).await;
        pump(&mut player, &mut control, &mut heard);

        let c = player.counters();
        ensure(
            c.receive_dropped.auth_failure == 20,
            format!("auth failures: {c:?}"),
        )?;
        ensure(c.receive_dropped.replay == 5, format!("replays: {c:?}"))?;
        ensure(c.delivered == 1, format!("delivered: {c:?}"))?;
        ensure(
            heard == 0,
            format!("{heard} forged team messages delivered"),
        )?;
        ensure(
            control.len() == 1,
            format!("{} control messages delivered", control.len()),
        )?;
        let m = &control[0];
        ensure(m.envelope.kind == MessageKind::Formation, "not a formation")?;
        ensure(m.envelope.sender == Sender::Coach, "not from the coach")?;
        let f: TestFormation = m.decode().map_err(|e| e.to_string())?;
        ensure(f == formation(), format!("formation {f:?}"))?;
        player.close().await.map_err(|e| e.to_string())?;
        router.close().await.map_err(|e| e.to_string())
    })
}

/// Both nodes in this process, over loopback zenoh, with the `rcss` profile: team messages
/// are heard one cycle after they were said, only within 50 m (positions from the
/// envelope and the receiver's context), and only the say codec's kinds during play.
fn rcss_shaping_over_zenoh() -> Result<(), String> {
    let rt = common::runtime();
    rt.block_on(async {
        let team = "delta";
        let ep = common::free_endpoint();
        let rcss = || BusOptions::new(ShapingConfig::profile(ProfileName::Rcss).with_seed(3));
        let t = || TeamName::new(team).expect("team");
        let mut a = TeamBus::open(
            &BusConfig::peer_listening(&ep),
            t(),
            Sender::Player(unum(9)),
            key(TEAM_KEY),
            rcss(),
        )
        .await
        .map_err(|e| e.to_string())?;
        let mut b = TeamBus::open(
            &BusConfig::peer_connecting(&ep),
            t(),
            Sender::Player(unum(10)),
            key(TEAM_KEY),
            rcss(),
        )
        .await
        .map_err(|e| e.to_string())?;
        ensure(
            a.wait_for_subscribers(Duration::from_secs(10))
                .await
                .map_err(|e| e.to_string())?,
            "b's subscriber never matched",
        )?;
        let ctx = |cycle, x| SendContext {
            cycle,
            play_mode: PlayMode::PlayOn,
            position: Some((x, 0.0)),
        };
        let ball = |cycle| TeamMessage::Ball {
            pos: (1.0, 2.0),
            vel: (0.5, 0.0),
            cycle,
        };
        b.set_context(ctx(100, 30.0));
        // Said at cycle 100 from 20 m away: heard at 101, not at 100.
        Transport::publish(&mut a, &ball(100), &ctx(100, 10.0)).map_err(|e| e.to_string())?;
        // Said at cycle 101 from 60 m away: out of range.
        Transport::publish(&mut a, &ball(101), &ctx(101, -30.0)).map_err(|e| e.to_string())?;
        // An agreement during play_on is held back by the sender.
        let held = a
            .publish(MessageKind::Agreement, &agreement())
            .map_err(|e| e.to_string())?;
        ensure(
            held == bus::Outcome::Dropped(bus::DropReason::KindNotAllowed),
            format!("agreement in play: {held:?}"),
        )?;
        let deadline = Instant::now() + Duration::from_secs(5);
        while b.counters().received < 2 && Instant::now() < deadline {
            b.wait_incoming(Duration::from_millis(50)).await;
        }
        let early = Transport::receive(&mut b, 100);
        let heard = Transport::receive(&mut b, 101);
        ensure(early.is_empty(), format!("heard early: {early:?}"))?;
        ensure(heard.len() == 1, format!("heard {heard:?}"))?;
        ensure(
            heard[0].message == ball(100),
            format!("heard {:?}", heard[0]),
        )?;
        ensure(heard[0].from == Sender::Player(unum(9)), "wrong sender")?;
        let c = b.counters();
        ensure(
            c.receive_dropped.range == 1 && c.delivered == 1,
            format!("{c:?}"),
        )?;
        ensure(
            a.counters().send_dropped.kind_not_allowed == 1,
            "sender count",
        )?;
        a.close().await.map_err(|e| e.to_string())?;
        b.close().await.map_err(|e| e.to_string())
    })
}

// ---------------------------------------------------------------------------------------
// Child roles. Each prints result lines on stdout and exits 0 on success.

fn child_config() -> BusConfig {
    let ep = std::env::var(ENDPOINT).expect("endpoint");
    match std::env::var(MODE).as_deref() {
        Ok("client") => BusConfig::client(ep),
        _ => BusConfig::peer_connecting(ep),
    }
}

fn child(role: &str) -> i32 {
    let team = std::env::var(TEAM).expect("team");
    let k = std::env::var(KEY).expect("key");
    let cfg = child_config();
    let rt = common::runtime();
    let r: Result<(), String> = rt.block_on(async {
        match role {
            "player" => {
                let mut bus = open(&cfg, &team, Sender::Player(unum(7)), &k).await;
                let deadline = Instant::now() + Duration::from_secs(10);
                while Instant::now() < deadline {
                    for m in bus.receive_control(0) {
                        if m.envelope.kind == MessageKind::Agreement {
                            let a: TestAgreement = m.decode().map_err(|e| e.to_string())?;
                            ensure(a == agreement(), "agreement differs")?;
                            println!("GOT version={} homes={}", a.version, a.homes.len());
                            return Ok(());
                        }
                    }
                    bus.wait_incoming(Duration::from_millis(50)).await;
                }
                Err("no agreement".to_owned())
            }
            "late" => {
                let mut bus = open(&cfg, &team, Sender::Player(unum(8)), &k).await;
                let deadline = Instant::now() + Duration::from_secs(10);
                while Instant::now() < deadline {
                    let got = bus
                        .fetch_agreement(Duration::from_millis(500))
                        .await
                        .map_err(|e| e.to_string())?;
                    if let Some(m) = got {
                        let a: TestAgreement = m.decode().map_err(|e| e.to_string())?;
                        ensure(a == agreement(), "agreement differs")?;
                        let pushed = bus.receive_control(0).len();
                        println!(
                            "FETCHED version={} cycle={} from={} pushed={pushed}",
                            a.version,
                            m.envelope.cycle,
                            m.envelope.sender.segment()
                        );
                        return Ok(());
                    }
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
                Err("no agreement from the queryable".to_owned())
            }
            "intruder" => {
                let mut bus = open(&cfg, &team, Sender::Coach, &k).await;
                // Record what goes by, as an eavesdropper would.
                let (tx, rx) = std::sync::mpsc::channel();
                let prefix = format!("lockerroom/{team}/formation");
                let _tap = bus
                    .session()
                    .declare_subscriber(prefix.as_str())
                    .callback(move |s| {
                        let _ = tx.send(s.payload().to_bytes().into_owned());
                    })
                    .await
                    .map_err(|e| e.to_string())?;
                ensure(
                    bus.wait_for_subscribers(Duration::from_secs(10))
                        .await
                        .map_err(|e| e.to_string())?,
                    "no subscriber to attack",
                )?;
                bus.set_context(SendContext {
                    cycle: 0,
                    play_mode: PlayMode::BeforeKickOff,
                    position: Some((0.0, 0.0)),
                });
                for i in 0..10u32 {
                    let mut a = agreement();
                    a.version = 666 + i;
                    bus.publish(MessageKind::Agreement, &a)
                        .map_err(|e| e.to_string())?;
                }
                for _ in 0..5 {
                    bus.publish(
                        MessageKind::Formation,
                        &TestFormation {
                            name: "0-0-10".to_owned(),
                            effective_cycle: 1,
                        },
                    )
                    .map_err(|e| e.to_string())?;
                }
                for c in 0..5u32 {
                    let ball = TeamMessage::Ball {
                        pos: (52.0, 0.0),
                        vel: (0.0, 0.0),
                        cycle: c,
                    };
                    let ctx = SendContext {
                        cycle: c,
                        play_mode: PlayMode::PlayOn,
                        position: Some((0.0, 0.0)),
                    };
                    Transport::publish(&mut bus, &ball, &ctx).map_err(|e| e.to_string())?;
                }
                println!("FORGED 20");
                let genuine = rx
                    .recv_timeout(Duration::from_secs(15))
                    .map_err(|_| "overheard nothing".to_owned())?;
                for _ in 0..5 {
                    bus.session()
                        .put(prefix.as_str(), genuine.clone())
                        .await
                        .map_err(|e| e.to_string())?;
                }
                tokio::time::sleep(Duration::from_millis(300)).await;
                println!("REPLAYED 5");
                bus.close().await.map_err(|e| e.to_string())
            }
            "honest" => {
                let mut bus = open(&cfg, &team, Sender::Coach, &k).await;
                ensure(
                    bus.wait_for_subscribers(Duration::from_secs(10))
                        .await
                        .map_err(|e| e.to_string())?,
                    "no subscriber",
                )?;
                bus.set_context(SendContext {
                    cycle: 0,
                    play_mode: PlayMode::BeforeKickOff,
                    position: None,
                });
                bus.publish(MessageKind::Formation, &formation())
                    .map_err(|e| e.to_string())?;
                tokio::time::sleep(Duration::from_millis(300)).await;
                bus.close().await.map_err(|e| e.to_string())
            }
            other => Err(format!("unknown role {other}")),
        }
    });
    match r {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("child {role}: {e}");
            1
        }
    }
}

// ---------------------------------------------------------------------------------------
// The harness.

/// One test: `Err` carries the failure.
type TestFn = fn() -> Result<(), String>;

fn main() {
    if let Ok(role) = std::env::var(ROLE) {
        std::process::exit(child(&role));
    }
    let tests: [(&str, TestFn); 4] = [
        ("rcss_shaping_over_zenoh", rcss_shaping_over_zenoh),
        ("agreement_crosses_processes", agreement_crosses_processes),
        (
            "late_joiner_fetches_the_agreement",
            late_joiner_fetches_the_agreement,
        ),
        (
            "forgeries_and_replays_are_counted_and_ignored",
            forgeries_and_replays_are_counted_and_ignored,
        ),
    ];
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--list") {
        for (name, _) in &tests {
            println!("{name}: test");
        }
        return;
    }
    let filters: Vec<&String> = args.iter().filter(|a| !a.starts_with('-')).collect();
    let selected: Vec<_> = tests
        .iter()
        .filter(|(n, _)| filters.is_empty() || filters.iter().any(|f| n.contains(f.as_str())))
        .collect();
    let start = Instant::now();
    println!("\nrunning {} tests", selected.len());
    let mut failed = Vec::new();
    for (name, f) in &selected {
        let r = std::panic::catch_unwind(*f).unwrap_or_else(|_| Err("panicked".to_owned()));
        match r {
            Ok(()) => println!("test {name} ... ok"),
            Err(e) => {
                println!("test {name} ... FAILED");
                failed.push((name, e));
            }
        }
    }
    if !failed.is_empty() {
        println!("\nfailures:");
        for (n, e) in &failed {
            println!("    {n}: {e}");
        }
    }
    println!(
        "\ntest result: {}. {} passed; {} failed; 0 ignored; 0 measured; {} filtered out; finished in {:.2}s\n",
        if failed.is_empty() { "ok" } else { "FAILED" },
        selected.len() - failed.len(),
        failed.len(),
        tests.len() - selected.len(),
        start.elapsed().as_secs_f64()
    );
    if !failed.is_empty() {
        std::process::exit(101);
    }
}
