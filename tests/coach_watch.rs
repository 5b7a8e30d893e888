//! Hot swap by file (`lockerroom coach --agreement FILE --watch --push-at half-time`): a
//! valid save of the watched file is validated, published at half time and adopted by
//! the whole team at the second-half kick-off, like a push.

mod coach_harness;

use std::time::{Duration, Instant};

use coach_harness::*;

#[test]
fn a_saved_agreement_is_adopted_at_the_second_half_kick_off() {
    let t0 = Instant::now();
    let dir = temp_dir("watch");
    let file = dir.join("team.toml");
    std::fs::write(
        &file,
        config::shipped::shipped_text("default").expect("shipped"),
    )
    .expect("write");
    let mut g = Game::start(Options {
        agreement: path_str(&file),
        coach_extra: vec!["--watch".into(), "--push-at".into(), "half-time".into()],
        trainer: true,
        server_extra: vec!["server::coach_w_referee=true".into()],
        half_time_cycles: 1000,
        seed: 21,
        ..Options::default()
    });
    g.wait_cycle(20, Duration::from_secs(60));
    // An editor's save: a temporary file renamed over the watched one.
    let tmp = dir.join("team.toml.swp");
    std::fs::write(
        &tmp,
        config::shipped::shipped_text("attacking").expect("shipped"),
    )
    .expect("write");
    std::fs::rename(&tmp, &file).expect("rename");
    let coach = g.coach.as_ref().expect("coach");
    let line = coach.expect_line("watched file changed", Duration::from_secs(10));
    assert!(
        line.contains("attacking-v1") && line.contains("half time"),
        "{line}"
    );
    let result = g.wait_end(Duration::from_secs(300));
    let report = check_hot_swap(&g, "attacking-v1", 5);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{result}; {report}; {:?}", t0.elapsed());
}
