//! The coach killed with SIGKILL mid-match: the match goes on, the players keep their
//! agreement, and a restarted coach (same command line, same state file) is back in
//! charge by the next sync point: it publishes there, and an agreement pushed to it is
//! adopted by the whole team at the half-time kick-off.
//!
//! The server retires the dead coach's client as rcssserver 19 does (its connected
//! socket reports the peer gone: `Stadium::removeDisconnectedClients`), so the
//! restarted coach gets the online-coach slot back. (The trainer port, with
//! `server::coach_w_referee=true`, stays its fallback when the slot is still taken.)

mod coach_harness;

use std::time::{Duration, Instant};

use coach_harness::*;

#[test]
fn a_restarted_coach_takes_over_by_the_next_sync_point() {
    let t0 = Instant::now();
    let mut g = Game::start(Options {
        server_extra: vec!["server::coach_w_referee=true".into()],
        seed: 5,
        // Long halves: a push sent during play arrives well before half time.
        half_time_cycles: 1000,
        ..Options::default()
    });
    // The first coach published the agreement before the kick-off.
    g.wait_for(
        "the first coach's agreement",
        Duration::from_secs(30),
        |s| {
            s.iter()
                .any(|x| matches!(x, Seen::Agreement { version, .. } if version == "default-v1"))
        },
    );
    let first_epoch = g
        .seen()
        .iter()
        .find_map(|x| match x {
            Seen::Agreement { epoch, .. } => Some(*epoch),
            _ => None,
        })
        .expect("epoch");
    g.wait_cycle(40, Duration::from_secs(60));
    let coach = g.coach.as_mut().expect("coach");
    coach.kill();
    let killed_at = g.cycle();

    // The match goes on without a coach: cycles advance and the players stay on A.
    g.restart_coach();
    let restarted_at = g.cycle();
    // The dead coach's slot was freed: the new one is the online coach again.
    let connected = g
        .coach
        .as_ref()
        .expect("coach")
        .expect_line("COACH CONNECTED", Duration::from_secs(60));
    assert!(connected.contains("view=online_coach"), "{connected}");
    let (ok, out) = g.push("attacking", &["--at", "half-time"]);
    assert!(
        ok,
        "the restarted coach refused the push:\n{}",
        out.join("\n")
    );
    let (ok, status) = g.status();
    assert!(
        ok && status.iter().any(|l| l.contains("in charge")),
        "status: {status:?}"
    );

    let result = g.wait_end(Duration::from_secs(300));
    let tel = g.telemetry();
    assert!(
        tel.iter()
            .filter(|t| t.cycle > killed_at && t.cycle < g.half)
            .all(|t| t.agreement_version == "default-v1"),
        "a player changed agreement while the coach was away"
    );
    assert!(
        tel.iter().any(|t| t.cycle > killed_at + 20),
        "the match did not go on after the kill at {killed_at}"
    );
    // The restarted coach published at the next sync point after it came back.
    let seen = g.seen();
    let later: Vec<(String, u32)> = seen
        .iter()
        .filter_map(|x| match x {
            Seen::Agreement {
                version,
                cycle,
                epoch,
            } if *epoch != first_epoch => Some((version.clone(), *cycle)),
            _ => None,
        })
        .collect();
    assert!(!later.is_empty(), "the restarted coach published nothing");
    let syncs: Vec<u32> = seen
        .iter()
        .filter_map(|x| match x {
            Seen::Sync {
                begins: true,
                cycle,
                epoch,
                ..
            } if *epoch != first_epoch => Some(*cycle),
            _ => None,
        })
        .collect();
    let first_sync = *syncs
        .first()
        .expect("the restarted coach announced no sync point");
    assert!(
        later.iter().any(|(_, c)| *c == first_sync),
        "no agreement at the restarted coach's first sync point {first_sync}: {later:?}"
    );
    // And the team followed it at half time. Telemetry is best-effort (in-play traffic is
    // dropped under congestion, and a loaded machine drops some), so the first report on
    // the new agreement may come a period late: the player's own adoption cycle is what
    // is checked.
    for unum in 1..=11u8 {
        let on_b = tel
            .iter()
            .filter(|t| t.unum == unum && t.agreement_version == "attacking-v1")
            .map(|t| t.agreement_adopted_cycle)
            .min();
        assert!(
            on_b.is_some_and(|c| (g.half..=g.half + 5).contains(&c)),
            "player {unum} adopted attacking-v1 at {on_b:?}"
        );
    }
    eprintln!(
        "{result}; killed at {killed_at}, restarted at {restarted_at}, first sync {first_sync}; {:?}",
        t0.elapsed()
    );
}
