//! An invalid agreement changes nothing: `agreement push` refuses it locally with
//! `file:line:col: field: why`; sent anyway (as a client that skips the check would),
//! the coach refuses it, names file, line and field in its log and its answer, and keeps
//! the current agreement; a broken save of the watched file is refused the same way. No
//! player ever sees it.

mod coach_harness;

use std::time::{Duration, Instant};

use coach::control::{ControlCommand, ControlOutcome, PushTiming};
use coach_harness::*;

#[test]
fn a_broken_agreement_is_refused_everywhere_and_changes_nothing() {
    let t0 = Instant::now();
    let dir = temp_dir("invalid");
    let watched = dir.join("team.toml");
    std::fs::write(
        &watched,
        config::shipped::shipped_text("default").expect("shipped"),
    )
    .expect("write");
    let broken = dir.join("broken.toml");
    let text = config::shipped::shipped_text("attacking")
        .expect("shipped")
        .replacen(
            "initial_formation = \"3-4-3\"",
            "initial_formation = \"9-9-9\"",
            1,
        );
    std::fs::write(&broken, &text).expect("write");

    let mut g = Game::start(Options {
        agreement: path_str(&watched),
        coach_extra: vec!["--watch".into()],
        // Long halves: a push sent during play arrives well before half time.
        half_time_cycles: 1000,
        ..Options::default()
    });
    g.wait_cycle(20, Duration::from_secs(60));

    // An operator's switch: a formation the agreement lacks is refused with the list;
    // a real one is published at the next sync point and the team takes it.
    let (ok, out) = g.switch("1-1-8");
    assert!(!ok, "an unknown formation was accepted: {out:?}");
    assert!(out.iter().any(|l| l.contains("4-3-3")), "{out:?}");
    let ordered_at = g.cycle();
    let (ok, out) = g.switch("4-3-3");
    assert!(ok, "the switch was refused: {out:?}");

    // 1. The client's own check: nothing is sent.
    let (ok, out) = g.push(&path_str(&broken), &[]);
    assert!(!ok, "a broken push succeeded: {out:?}");
    let needle = format!("{}:14:", broken.display());
    assert!(
        out.iter()
            .any(|l| l.contains(&needle) && l.contains("initial_formation")),
        "no file:line and field in {out:?}"
    );

    // 2. Sent anyway: the coach validates again and refuses, with the reason.
    let team = bus::TeamName::new(TEAM).expect("team");
    let key = bus::TeamKey::from_bytes(g.key.as_bytes()).expect("key");
    let endpoint = g.endpoint.clone();
    let origin = path_str(&broken);
    let outcome = g.rt.block_on(async {
        let s = bus::zenoh::open(bus::BusConfig::client(&endpoint).to_zenoh().expect("cfg"))
            .await
            .expect("session");
        let cmd = ControlCommand::Push {
            origin: origin.clone(),
            text: text.clone(),
            timing: PushTiming::NextSyncPoint,
        };
        let r = coach::control::request(&s, &team, &key, cmd, Duration::from_secs(10)).await;
        let _ = s.close().await;
        r
    });
    match outcome {
        Ok(ControlOutcome::Refused(why)) => {
            assert!(
                why.contains(&needle) && why.contains("initial_formation"),
                "{why}"
            )
        }
        other => panic!("the coach did not refuse: {other:?}"),
    }
    let coach = g.coach.as_ref().expect("coach");
    let logged = coach.expect_line("refused an invalid agreement push", Duration::from_secs(5));
    assert!(
        logged.contains("line=14") && logged.contains("field=initial_formation"),
        "{logged}"
    );
    assert!(logged.contains(&origin), "{logged}");

    // 3. A broken save of the watched file.
    let watched_broken = std::fs::read_to_string(&watched).expect("read").replacen(
        "version = \"default-v1\"",
        "version = \"\"",
        1,
    );
    std::fs::write(&watched, watched_broken).expect("write");
    let logged = coach.expect_line("refused an invalid agreement push", Duration::from_secs(10));
    assert!(
        logged.contains(&path_str(&watched)) && logged.contains("field=version"),
        "{logged}"
    );

    // The game ends with everyone on the agreement they started with, and nothing else
    // was ever published.
    let result = g.wait_end(Duration::from_secs(300));
    let tel = g.telemetry();
    assert!(tel.len() > 100, "too little telemetry: {}", tel.len());
    assert!(
        tel.iter().all(|t| t.agreement_version == "default-v1"),
        "a player left default-v1: {:?}",
        tel.iter().find(|t| t.agreement_version != "default-v1")
    );
    let published: Vec<String> = g
        .seen()
        .into_iter()
        .filter_map(|s| match s {
            Seen::Agreement { version, .. } => Some(version),
            _ => None,
        })
        .collect();
    assert!(!published.is_empty(), "the coach published nothing");
    assert!(
        published.iter().all(|v| v == "default-v1"),
        "published {published:?}"
    );
    // The operator's 4-3-3 went out once, at a sync point after it was ordered (where
    // the rule's result did not change at the same time), and every player took it there.
    let seen = g.seen();
    let switched: Vec<u32> = seen
        .iter()
        .filter_map(|s| match s {
            Seen::Switch { switch, .. } if switch.formation == "4-3-3" => {
                Some(switch.effective_cycle)
            }
            _ => None,
        })
        .collect();
    assert_eq!(
        switched.len(),
        1,
        "the operator's switch went out {switched:?}"
    );
    let at = switched[0];
    assert!(
        at >= ordered_at,
        "published at {at}, before it was ordered at {ordered_at}"
    );
    assert!(
        seen.iter()
            .any(|s| matches!(s, Seen::Sync { begins: true, cycle, .. } if *cycle == at)),
        "published at {at}, which is no sync point"
    );
    for unum in 1..=11u8 {
        let from = tel
            .iter()
            .filter(|t| t.unum == unum && t.formation == "4-3-3")
            .map(|t| t.formation_adopted_cycle)
            .min();
        assert!(
            from.is_some_and(|c| (at..=at + 5).contains(&c)),
            "player {unum} took 4-3-3 at {from:?}, the coach switched at {at}"
        );
    }
    let coach = g.coach.as_mut().expect("coach");
    assert!(
        coach.wait_exit(Duration::from_secs(20)).is_some(),
        "the coach did not leave at the end"
    );
    std::thread::sleep(Duration::from_millis(100));
    let adopted: Vec<_> = coach
        .output()
        .into_iter()
        .filter_map(|l| coach::tally::parse_adopted_line(&l))
        .collect();
    assert_eq!(adopted.len(), 1, "{adopted:?}");
    assert_eq!(adopted[0].agreement, "default-v1");
    assert_eq!(adopted[0].players, 11);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{result}; {:?}", t0.elapsed());
}
