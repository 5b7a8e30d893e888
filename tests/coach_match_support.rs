//! The match command's side of the coach (`coach::match_support`), as `lockerroom match
//! --left A --left-second-half B` uses it: the coach runs as a child process, B is pushed
//! to it before the first half is over, the coach is supervised, and at the end the
//! `ADOPTED` lines say who took which agreement by when.

mod coach_harness;

use std::time::{Duration, Instant};

use coach::tally::parse_adopted_line;
use coach_harness::*;

#[test]
fn the_match_coach_pushes_the_second_half_and_reports_adoption() {
    let t0 = Instant::now();
    let mut g = Game::start(Options {
        start_coach: false,
        match_coach: Some(Some("attacking".into())),
        seed: 9,
        ..Options::default()
    });
    while g.server.running() {
        let mc = g.match_coach.as_mut().expect("match coach");
        assert!(g.rt.block_on(mc.supervise(false)), "the coach died");
        std::thread::sleep(Duration::from_millis(200));
    }
    let result = g.wait_end(Duration::from_secs(10));
    let mc = g.match_coach.take().expect("match coach");
    assert_eq!(mc.restarts(), 0);
    let lines = g.rt.block_on(mc.finish(Duration::from_secs(5)));
    let parsed: Vec<_> = lines
        .iter()
        .map(|l| parse_adopted_line(l).unwrap_or_else(|| panic!("bad line {l:?}")))
        .collect();
    assert_eq!(parsed.len(), 2, "{lines:?}");
    assert_eq!(parsed[0].agreement, "default-v1");
    assert_eq!(
        (parsed[0].players, parsed[0].by_cycle),
        (11, Some(0)),
        "{lines:?}"
    );
    assert_eq!(parsed[1].agreement, "attacking-v1");
    assert_eq!(parsed[1].players, 11, "{lines:?}");
    assert!(
        parsed[1].by_cycle.is_some_and(|n| (200..=205).contains(&n)),
        "{lines:?}"
    );
    assert!(
        lines
            .iter()
            .all(|l| l.starts_with("ADOPTED team=Alpha agreement="))
    );
    eprintln!("{result}\n{}\n{:?}", lines.join("\n"), t0.elapsed());
}
