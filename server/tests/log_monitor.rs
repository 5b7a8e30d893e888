//! A monitor over UDP, as rcssmonitor connects: `(dispinit version 5)` on the player
//! port, the parameters first, then play mode, team and show lines each cycle that our
//! `.rcg` decoder reads; garbage gets rcssserver's error and the match goes on;
//! `(dispstart)` kicks off; with logs on, the game log is written alongside.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use bridge::params::ServerParams;
use bridge::rcg::{self, Record};
use bridge::types::PlayMode;
use server::net::ServerConfig;
use tokio::net::UdpSocket;

async fn recv_text(s: &UdpSocket, buf: &mut [u8]) -> Option<(String, SocketAddr)> {
    match tokio::time::timeout(Duration::from_millis(1500), s.recv_from(buf)).await {
        Ok(Ok((n, from))) => {
            let end = buf[..n].iter().position(|&b| b == 0).unwrap_or(n);
            Some((String::from_utf8_lossy(&buf[..end]).into_owned(), from))
        }
        _ => None,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn udp_monitor_gets_the_stream_and_survives_garbage() {
    let dir = std::env::temp_dir().join(format!("lockerroom-logmon-{}", std::process::id()));
    let logs = format!("{}/", dir.display());
    let sp = ServerParams {
        port: 0,
        coach_port: 0,
        olcoach_port: 0,
        synch_mode: false,
        game_log_dir: logs.clone(),
        text_log_dir: logs,
        game_log_fixed: true,
        game_log_fixed_name: "watched".into(),
        ..ServerParams::default()
    };
    let cfg = ServerConfig {
        server: sp,
        seed: 2,
        ..ServerConfig::default()
    };
    let server = server::log::bind(cfg, None).await.expect("server binds");
    let (pp, _, _) = server.ports();
    let mon = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    mon.send_to(b"(dispinit version 5)\0", ("127.0.0.1", pp))
        .await
        .unwrap();
    let mut buf = vec![0u8; 65536];
    let (first, reply_from) = recv_text(&mon, &mut buf)
        .await
        .expect("an answer to dispinit");
    assert!(
        first.starts_with("(server_param (audio_cut_dist 50)"),
        "{first}"
    );
    assert_ne!(reply_from.port(), pp, "served from its own port");

    // Parameters, then the per-cycle lines; every one decodes as a log line.
    let mut kinds = std::collections::BTreeSet::new();
    let mut times = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline && times.len() < 5 {
        let Some((line, _)) = recv_text(&mon, &mut buf).await else {
            break;
        };
        let rec = rcg::decode_line(line.as_bytes())
            .unwrap_or_else(|e| panic!("{line}: {e:?}"))
            .unwrap();
        kinds.insert(rec.kind());
        if let Record::Show(s) = rec {
            assert_eq!(s.players.len(), 22);
            assert_eq!(
                s.play_mode,
                Some(rcg::play_mode_number(PlayMode::BeforeKickOff))
            );
            assert!(s.team.is_some());
            times.push(s.time);
        }
    }
    for k in ["player_param", "player_type", "playmode", "team", "show"] {
        assert!(kinds.contains(k), "{k} missing from {kinds:?}");
    }

    // Garbage: rcssserver's error, and the stream goes on.
    mon.send_to(b"(this is not a monitor command", reply_from)
        .await
        .unwrap();
    mon.send_to(&[0xff, 0x00, 0x13, 0x37], reply_from)
        .await
        .unwrap();
    let mut error = false;
    let mut shows_after = 0;
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline && !(error && shows_after >= 3) {
        let Some((line, _)) = recv_text(&mon, &mut buf).await else {
            break;
        };
        if line.contains("illegal_command_form") {
            error = true;
        } else if line.starts_with("(show ") && error {
            shows_after += 1;
        }
    }
    assert!(error, "garbage is answered with rcssserver's error");
    assert!(shows_after >= 3, "the show stream goes on after garbage");

    // (dispstart) kicks off: the play mode leaves before_kick_off and time runs.
    mon.send_to(b"(dispstart)\0", reply_from).await.unwrap();
    let mut kicked = None;
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline && kicked.is_none() {
        let Some((line, _)) = recv_text(&mon, &mut buf).await else {
            break;
        };
        if let Ok(Some(Record::PlayMode { mode, .. })) = rcg::decode_line(line.as_bytes())
            && mode != PlayMode::BeforeKickOff
        {
            kicked = Some(mode);
        }
    }
    assert_eq!(kicked, Some(PlayMode::KickOffL));
    mon.send_to(b"(dispbye)\0", reply_from).await.unwrap();

    let result = server.stop().await;
    assert!(result.cycles >= 1);
    // The game log beside it, under its fixed name, with the kick-off in it.
    let log = std::fs::read(dir.join("watched.rcg")).expect("the fixed-name game log");
    let parsed = rcg::decode(&log);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(parsed.errors.is_empty(), "{:?}", parsed.errors.first());
    assert!(parsed.records.contains(&Record::PlayMode {
        time: 1,
        mode: PlayMode::KickOffL
    }));
}
