//! Hot swap at half time: the left team starts on the default agreement (4-4-2); the
//! attacking one (3-4-3 first, its own switch rule) is pushed during the first half, for
//! half time. No player may adopt it before half time; all eleven must hold it within 5
//! cycles of the second-half kick-off (players' telemetry), and stand where its formation
//! puts them (the trainer's global view).

mod coach_harness;

use std::time::{Duration, Instant};

use coach_harness::*;

#[test]
fn the_team_adopts_the_pushed_agreement_at_the_second_half_kick_off() {
    let t0 = Instant::now();
    let mut g = Game::start(Options {
        trainer: true,
        server_extra: vec!["server::coach_w_referee=true".into()],
        // Long halves: a push sent during play arrives well before half time.
        half_time_cycles: 1000,
        ..Options::default()
    });
    g.wait_cycle(20, Duration::from_secs(60));
    let (ok, out) = g.push("attacking", &["--at", "half-time"]);
    assert!(ok, "push failed:\n{}", out.join("\n"));
    assert!(
        out.iter()
            .any(|l| l.contains("attacking-v1") && l.contains("half time")),
        "the coach's answer: {out:?}"
    );
    let result = g.wait_end(Duration::from_secs(300));
    let report = check_hot_swap(&g, "attacking-v1", 5);
    eprintln!("{result}; {report}; {:?}", t0.elapsed());
}
