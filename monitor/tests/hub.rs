//! The hub's decimation and late-viewer frame, the JSON the page reads, and the page's
//! assets (served from the binary, nothing from a CDN).

use std::io::{Read, Write};

use bridge::rcg;
use bridge::types::PlayMode;
use monitor::MonitorHub;

fn frames() -> Vec<rcg::Frame> {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/fixtures/rcssserver/short_game.rcg.gz");
    let parsed = rcg::decode_file_bytes(&std::fs::read(p).expect("fixture"));
    rcg::frames(&parsed.records)
}

#[test]
fn every_nth_frame_plus_every_change() {
    let fs = frames();
    let hub = MonitorHub::new(10);
    let mut rx = hub.subscribe();
    for f in &fs {
        hub.publish(f);
    }
    let (seen, published) = hub.counts();
    assert_eq!(seen, fs.len() as u64);
    assert!(published >= fs.len() as u64 / 10, "{published}");
    assert!(
        published < fs.len() as u64 / 3,
        "decimated: {published} of {seen}"
    );
    let mut modes = Vec::new();
    while let Ok(j) = rx.try_recv() {
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        modes.push(v["pm"].as_str().unwrap().to_string());
    }
    // Every play-mode change made it through, in order.
    let want: Vec<&str> = fs
        .windows(2)
        .filter(|w| w[0].play_mode != w[1].play_mode)
        .map(|w| w[1].play_mode.as_str())
        .collect();
    let mut it = modes.iter();
    for m in &want {
        assert!(it.any(|x| x == m), "{m} missing from {modes:?}");
    }
    let last: serde_json::Value = serde_json::from_str(&hub.latest().unwrap()).unwrap();
    assert_eq!(last["pm"], PlayMode::TimeOver.as_str());
    assert_eq!(
        (last["sl"].as_u64(), last["sr"].as_u64()),
        (Some(1), Some(0))
    );
    assert_eq!(last["tl"], "Alpha");
    assert_eq!(
        last["p"].as_array().unwrap().len(),
        2,
        "enabled players only"
    );
}

#[tokio::test]
async fn assets_come_from_the_binary() {
    let fs = frames();
    let served = monitor::serve_replay("127.0.0.1:0".parse().unwrap(), &fs, "t", &[])
        .await
        .unwrap();
    let addr = served.addr();
    let get = move |path: &'static str| {
        std::thread::spawn(move || {
            let mut s = std::net::TcpStream::connect(addr).unwrap();
            write!(
                s,
                "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
            )
            .unwrap();
            let mut out = String::new();
            s.read_to_string(&mut out).unwrap();
            out
        })
        .join()
        .unwrap()
    };
    let index = tokio::task::spawn_blocking(move || get("/")).await.unwrap();
    assert!(index.starts_with("HTTP/1.1 200"), "{index}");
    assert!(index.contains("<canvas id=\"field\""));
    for asset in [
        index.as_str(),
        include_str!("../assets/app.js"),
        include_str!("../assets/style.css"),
    ] {
        assert!(
            !asset.contains("http://") && !asset.contains("https://"),
            "no outside URLs"
        );
    }
    let replay = tokio::task::spawn_blocking(move || get("/replay.json"))
        .await
        .unwrap();
    let body = replay.split("\r\n\r\n").nth(1).unwrap();
    let v: serde_json::Value = serde_json::from_str(body).unwrap();
    assert_eq!(v.as_array().unwrap().len(), fs.len());
    let info = tokio::task::spawn_blocking(move || get("/info.json"))
        .await
        .unwrap();
    assert!(
        info.contains("\"mode\":\"replay\"") && info.contains("\"goals\":["),
        "{info}"
    );
    let ws = tokio::task::spawn_blocking(move || get("/ws"))
        .await
        .unwrap();
    assert!(
        !ws.starts_with("HTTP/1.1 101"),
        "no live stream in a replay"
    );
    served.stop().await;
}
