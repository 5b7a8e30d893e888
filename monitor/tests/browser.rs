//! The web monitor in a real browser: Debian's headless Chromium driven over WebDriver
//! (chromedriver + fantoccini) against the live page of a running server and the
//! replay page of a fixture log.
//!
//! Live: 22 players connect and the trainer kicks off; the page must draw 22 players and
//! the ball; the trainer moves the ball into the right goal and the score on the page
//! must change; garbage sent over the page's WebSocket must not stop the match. Replay:
//! seek by cycle and "next goal" must land on the requested cycles. A screenshot of the
//! live page is saved as `target/monitor-screenshot.png`.
//!
//! Chromium is required: without it this test fails and says how to install it
//! (`.ci/run` installs `chromium` and `chromium-driver`).

use std::net::{SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use bridge::connection::{ConnectOptions, Connection};
use bridge::params::ServerParams;
use bridge::rcg;
use bridge::types::PlayMode;
use bridge::{ServerMessage, TrainerCommand};
use fantoccini::{Client, ClientBuilder, Locator};
use monitor::MonitorHub;
use serde_json::{Value, json};
use server::log::FrameSink;
use server::net::ServerConfig;

/// Kick-off positions (4-4-2), in a team's own coordinates.
const LINEUP: [(f64, f64); 11] = [
    (-50.0, 0.0),
    (-35.0, -20.0),
    (-37.0, -7.0),
    (-37.0, 7.0),
    (-35.0, 20.0),
    (-20.0, -22.0),
    (-22.0, -7.0),
    (-22.0, 7.0),
    (-20.0, 22.0),
    (-5.0, -8.0),
    (-8.0, 8.0),
];

const CHROMIUM: &[&str] = &["/usr/bin/chromium", "/usr/bin/chromium-browser"];
const DRIVER: &[&str] = &["/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver"];

fn find(candidates: &[&str], what: &str) -> PathBuf {
    candidates
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
        .unwrap_or_else(|| {
            panic!(
                "{what} is not installed (looked for {candidates:?}): the browser test needs \
                 Debian's Chromium; install it with `apt-get install -y chromium chromium-driver` \
                 (.ci/run does)"
            )
        })
}

/// A child process that is killed when the test ends, however it ends.
struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

struct TempDir(PathBuf);
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

async fn start_driver(tmp: &Path) -> (Killed, Client) {
    let chromium = find(CHROMIUM, "chromium");
    let driver = find(DRIVER, "chromedriver");
    let port = free_port();
    let child = Command::new(driver)
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromedriver starts");
    let guard = Killed(child);
    let deadline = Instant::now() + Duration::from_secs(15);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            Instant::now() < deadline,
            "chromedriver did not listen on {port}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let profile = tmp.join("profile");
    let caps = json!({
        "browserName": "chrome",
        "goog:chromeOptions": {
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync",
                format!("--user-data-dir={}", profile.display()),
                "--window-size=1280,900",
            ],
        },
    });
    let Value::Object(caps) = caps else {
        unreachable!()
    };
    let client = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{port}"))
        .await
        .expect("a WebDriver session with headless Chromium");
    (guard, client)
}

async fn js(c: &Client, script: &str) -> Value {
    c.execute(script, vec![]).await.expect("script runs")
}

/// Poll `script` until `ok` holds, at most `secs`; the last value either way.
async fn wait_for(c: &Client, script: &str, secs: u64, ok: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + Duration::from_secs(secs);
    loop {
        let v = js(c, script).await;
        if ok(&v) || Instant::now() > deadline {
            return v;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// Clicks the page's element with this id.
async fn click(c: &Client, id: &str) {
    c.find(Locator::Id(id))
        .await
        .unwrap_or_else(|e| panic!("#{id}: {e}"))
        .click()
        .await
        .unwrap_or_else(|e| panic!("clicking #{id}: {e}"));
}

async fn trainer_cmd(t: &mut Connection, cmd: TrainerCommand) {
    t.send_trainer(&cmd).await.expect("trainer command sent");
    // Wait for its reply so commands apply in order.
    let deadline = Instant::now() + Duration::from_secs(3);
    while Instant::now() < deadline {
        match t.recv_within(Duration::from_millis(500)).await {
            Ok(ServerMessage::Ok(_)) => return,
            Ok(_) => {}
            Err(_) => return,
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn live_and_replay_pages_in_headless_chromium() {
    let started = Instant::now();
    let tmp =
        TempDir(std::env::temp_dir().join(format!("lockerroom-browser-{}", std::process::id())));
    std::fs::create_dir_all(&tmp.0).unwrap();
    let (_driver, c) = start_driver(&tmp.0).await;

    // ---- a live server in real time, with the trainer allowed ----
    let logs = format!("{}/logs/", tmp.0.display());
    let sp = ServerParams {
        port: 0,
        coach_port: 0,
        olcoach_port: 0,
        coach_w_referee: true,
        synch_mode: false,
        game_log_dir: logs.clone(),
        text_log_dir: logs,
        ..ServerParams::default()
    };
    let hub = MonitorHub::new(1);
    let cfg = ServerConfig {
        server: sp,
        seed: 5,
        ..ServerConfig::default()
    };
    let server = server::log::bind(cfg, Some(FrameSink::new(hub.publisher())))
        .await
        .expect("server binds");
    let (pp, tp, _) = server.ports();
    let web = monitor::serve("127.0.0.1:0".parse().unwrap(), Arc::clone(&hub))
        .await
        .expect("web monitor binds");
    let at = |p: u16| SocketAddr::from(([127, 0, 0, 1], p));
    let mut players = Vec::new();
    for team in ["Alpha", "Beta"] {
        for (k, &(x, y)) in LINEUP.iter().enumerate() {
            let (mut conn, _) =
                Connection::player(at(pp), team, 19, k == 0, ConnectOptions::default())
                    .await
                    .expect("player connects");
            // A line-up in the own half (each side's own coordinates).
            conn.send_player(&[bridge::PlayerCommand::Move { x, y }])
                .await
                .expect("move sent");
            players.push(conn);
        }
    }
    let mut trainer = Connection::trainer(at(tp), 19, ConnectOptions::default())
        .await
        .expect("trainer connects");

    c.goto(&web.url()).await.expect("live page loads");
    trainer_cmd(&mut trainer, TrainerCommand::Start).await;
    let v = wait_for(
        &c,
        "const s = window.lockerroom; const f = document.getElementById('field');
         return [s.players, s.ball !== null, s.playMode, Number(f.dataset.players), s.cycle];",
        15,
        |v| v[0] == 22 && v[1] == true && v[2] != "before_kick_off",
    )
    .await;
    assert_eq!(v[0], 22, "22 players drawn after kick-off: {v}");
    assert_eq!(v[1], true, "the ball is drawn: {v}");
    assert_eq!(v[3], 22, "canvas data-players: {v}");
    assert_ne!(v[2], "before_kick_off", "{v}");

    // Smooth at 10 cycles/s: frames arrive about every 100 ms and the canvas is
    // redrawn between them (interpolation).
    let a = js(
        &c,
        "return [lockerroom.frames, lockerroom.drawn, lockerroom.cycle];",
    )
    .await;
    tokio::time::sleep(Duration::from_secs(2)).await;
    let b = js(
        &c,
        "return [lockerroom.frames, lockerroom.drawn, lockerroom.cycle];",
    )
    .await;
    let d = |i: usize| b[i].as_f64().unwrap() - a[i].as_f64().unwrap();
    assert!(
        (12.0..=30.0).contains(&d(0)),
        "frames in 2 s at 10 cycles/s: {a} -> {b}"
    );
    assert!(
        d(1) > d(0),
        "more redraws than frames (interpolated): {a} -> {b}"
    );

    // A viewer sending garbage over the WebSocket is ignored; the match goes on.
    js(
        &c,
        "const w = new WebSocket(`ws://${location.host}/ws`);
         w.onopen = () => { w.send('garbage \\u0000 (dispstart)'); w.send(new Uint8Array([255, 0, 1])); w.close(); };
         return 1;",
    )
    .await;
    let before = js(&c, "return lockerroom.cycle;").await.as_u64().unwrap();

    // A goal by the trainer: play on, ball into the right goal -> 1 - 0.
    let score_before = js(&c, "return document.getElementById('score').textContent;").await;
    assert_eq!(score_before, "0 - 0");
    trainer_cmd(&mut trainer, TrainerCommand::ChangeMode(PlayMode::PlayOn)).await;
    trainer_cmd(
        &mut trainer,
        TrainerCommand::Move(bridge::coach::TrainerMove {
            object: bridge::coach::MoveObject::Ball,
            x: 53.0,
            y: 0.0,
            dir: None,
            vel: None,
        }),
    )
    .await;
    let score = wait_for(
        &c,
        "return [document.getElementById('score').textContent, lockerroom.playMode, lockerroom.cycle];",
        10,
        |v| v[0] == "1 - 0",
    )
    .await;
    assert_eq!(
        score[0], "1 - 0",
        "the score on the page after the goal: {score}"
    );
    assert!(
        score[2].as_u64().unwrap() > before,
        "the match went on: {score}"
    );
    let left = js(&c, "return document.getElementById('left').textContent;").await;
    assert_eq!(left, "Alpha");

    // The screenshot artifact.
    js(
        &c,
        "document.getElementById('show-view').checked = true; return 1;",
    )
    .await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let png = c.screenshot().await.expect("screenshot");
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/monitor-screenshot.png");
    std::fs::write(&out, &png).expect("screenshot written");
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 10_000,
        "{} bytes",
        png.len()
    );

    drop(players);
    drop(trainer);
    let result = server.stop().await;
    assert_eq!(result.score, (1, 0));
    web.stop().await;

    // ---- replay of rcssserver's short game ----
    let gz = std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/fixtures/rcssserver/short_game.rcg.gz"),
    )
    .expect("fixture");
    let parsed = rcg::decode_file_bytes(&gz);
    assert!(parsed.errors.is_empty());
    let frames = rcg::frames(&parsed.records);
    let replay = monitor::serve_replay("127.0.0.1:0".parse().unwrap(), &frames, "short_game", &[])
        .await
        .expect("replay binds");
    c.goto(&replay.url()).await.expect("replay page loads");
    let n = wait_for(&c, "return lockerroom.frames;", 10, |v| v == frames.len()).await;
    assert_eq!(n, frames.len());
    // Pause, then seek to cycle 150 through the page's own controls.
    click(&c, "play").await;
    let input = c.find(Locator::Id("cycle-input")).await.unwrap();
    input.clear().await.unwrap();
    input.send_keys("150").await.unwrap();
    click(&c, "go").await;
    let v = wait_for(
        &c,
        "return [lockerroom.cycle, Number(document.getElementById('field').dataset.cycle), lockerroom.playing];",
        5,
        |v| v[0] == 150,
    )
    .await;
    assert_eq!(v[0], 150, "seek by cycle: {v}");
    assert_eq!(v[1], 150, "{v}");
    assert_eq!(v[2], false, "paused: {v}");
    // Back to cycle 10, then "next goal": the goal of the fixture is at 63.
    js(&c, "lockerroom.seekCycle(10); return 1;").await;
    click(&c, "next-goal").await;
    let v = wait_for(&c, "return [lockerroom.cycle, lockerroom.playMode, document.getElementById('score').textContent];", 5, |v| v[0] == 63).await;
    assert_eq!(v[0], 63, "next goal: {v}");
    assert_eq!(v[1], "goal_l", "{v}");
    assert_eq!(v[2], "1 - 0", "{v}");
    // Speed x16 plays on from there.
    let speed = c.find(Locator::Id("speed")).await.unwrap();
    speed.select_by_value("16").await.unwrap();
    click(&c, "play").await;
    tokio::time::sleep(Duration::from_millis(700)).await;
    let later = js(&c, "return [lockerroom.speed, lockerroom.index];").await;
    assert_eq!(later[0], 16);
    assert!(
        later[1].as_u64().unwrap() > 70,
        "x16 moves on quickly: {later}"
    );

    c.close().await.expect("browser closes");
    replay.stop().await;
    eprintln!("browser test took {:.1} s", started.elapsed().as_secs_f64());
}
