//! `lockerroom match --left default --left-second-half attacking`: the match command
//! starts both coaches, pushes the second-half agreement to the left one during the
//! first half, and prints one `ADOPTED team=NAME agreement=VERSION players=K/11
//! by_cycle=N` line per team and agreement after the result line.
//!
//! (The match exits by itself at the end; its players and coaches are its children and
//! leave with it.)

mod coach_harness;

use std::time::{Duration, Instant};

use coach::tally::parse_adopted_line;
use coach_harness::*;

#[test]
fn the_match_prints_who_adopted_which_agreement() {
    let t0 = Instant::now();
    let logs = temp_dir("match");
    let args: Vec<String> = [
        "match",
        "--left",
        "default",
        "--left-second-half",
        "attacking",
        "--half-time",
        "600",
        "--quiet",
        "--logs",
        &path_str(&logs),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let (ok, out) = run(&args, &[], Duration::from_secs(300));
    assert!(ok, "the match failed:\n{}", out.join("\n"));
    let result = out
        .iter()
        .find(|l| l.starts_with("RESULT "))
        .unwrap_or_else(|| panic!("no RESULT line:\n{}", out.join("\n")));
    assert!(result.contains("cycles=1200"), "{result}");
    let adopted: Vec<_> = out.iter().filter_map(|l| parse_adopted_line(l)).collect();
    let find = |team: &str, v: &str| {
        adopted
            .iter()
            .find(|a| a.team == team && a.agreement == v)
            .unwrap_or_else(|| panic!("no ADOPTED line for {team} {v}: {adopted:?}"))
    };
    let a = find("Alpha", "default-v1");
    assert_eq!(a.players, 11, "{a:?}");
    assert!(a.by_cycle.is_some_and(|n| n < 600), "{a:?}");
    let b = find("Alpha", "attacking-v1");
    assert_eq!(b.players, 11, "{b:?}");
    assert!(
        b.by_cycle.is_some_and(|n| (600..=605).contains(&n)),
        "{b:?}"
    );
    let r = find("Beta", "default-v1");
    assert_eq!(r.players, 11, "{r:?}");
    assert_eq!(adopted.len(), 3, "{adopted:?}");
    let _ = std::fs::remove_dir_all(&logs);
    eprintln!("{result}\n{adopted:?}\n{:?}", t0.elapsed());
}
