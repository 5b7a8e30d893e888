//! Replays every rcssserver 19.0.0 physics trace of the shared fixtures against the
//! simulation core (`server::sim::trace`) and holds it to the traces' printed precision:
//! at least 99% of the samples within it, and never more than 0.01 m or 0.01 m/s off.

use std::path::PathBuf;

use server::sim::trace::{self, Report};

fn fixture_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures/rcssserver-physics")
}

fn traces() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(fixture_dir())
        .expect("the physics fixtures")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .filter(|p| p.file_name().is_some_and(|n| n != "README.txt"))
        .collect();
    v.sort();
    v
}

fn replay_all() -> (Vec<Report>, Report) {
    let reports = trace::check_files(&traces()).expect("the traces replay");
    let mut total = Report::default();
    for r in &reports {
        let mut s = String::new();
        r.describe(&mut s);
        r.describe_worst(&mut s);
        eprint!("{s}");
        total.merge(r);
    }
    eprintln!("{}", total.summary_line());
    (reports, total)
}

#[test]
fn every_trace_matches_rcssserver() {
    let (reports, total) = replay_all();
    // ball_free, collision, dash, kick, turn (the companions are replayed with their
    // main trace)
    assert_eq!(
        reports.len(),
        5,
        "{:?}",
        reports.iter().map(|r| &r.name).collect::<Vec<_>>()
    );
    assert!(total.samples > 3000, "{}", total.summary_line());
    assert!(
        total.outside_fraction() <= 0.01,
        "more than 1% outside tolerance: {}",
        total.summary_line()
    );
    assert!(total.max_pos_err < 0.01, "{}", total.summary_line());
    assert!(total.max_vel_err < 0.01, "{}", total.summary_line());
    for r in &reports {
        assert!(
            r.outside_fraction() <= 0.01,
            "{}: {}",
            r.name,
            r.summary_line()
        );
        assert!(
            r.max_pos_err < 0.01 && r.max_vel_err < 0.01,
            "{}: {}",
            r.name,
            r.summary_line()
        );
    }
}

#[test]
fn every_kind_of_observation_is_compared() {
    let (_, total) = replay_all();
    for kind in [
        "ball",
        "player",
        "sense_body",
        "show",
        "referee",
        "player_type",
    ] {
        let (n, _) = total.kinds.get(kind).copied().unwrap_or_default();
        assert!(n > 0, "no {kind} samples");
    }
    // the 18 player types of the five runs: drawn from player::random_seed=19
    let (n, bad) = total.kinds["player_type"];
    assert_eq!((n, bad), (5 * 18, 0));
}
