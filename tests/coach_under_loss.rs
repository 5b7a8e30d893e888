//! The hot swap under loss: the in-play profile drops half the messages (q = 0.5) and
//! lets one through every two cycles. Sync points are full communication and the coach
//! publishes the agreement at each of their play modes, so every player still adopts the
//! pushed agreement at the second-half kick-off.

mod coach_harness;

use std::time::{Duration, Instant};

use coach_harness::*;

#[test]
fn every_player_adopts_at_the_kick_off_under_loss() {
    let t0 = Instant::now();
    let mut g = Game::start(Options {
        trainer: true,
        server_extra: vec!["server::coach_w_referee=true".into()],
        shaping: lossy_shaping(),
        seed: 11,
        // Long halves: a push sent during play arrives well before half time.
        half_time_cycles: 1000,
        ..Options::default()
    });
    g.wait_cycle(20, Duration::from_secs(60));
    let (ok, out) = g.push("attacking", &["--at", "half-time"]);
    assert!(ok, "push failed:\n{}", out.join("\n"));
    let result = g.wait_end(Duration::from_secs(300));
    let report = check_hot_swap(&g, "attacking-v1", 5);
    eprintln!("{result}; {report}; {:?}", t0.elapsed());
}
