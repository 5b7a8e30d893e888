//! L1's scenario end to end on the embedded server, through the `lockerroom learn`
//! command line: constructed shots are labelled right, a dataset round-trips, the same
//! seed gives the same data and the same model, and a bad model file is refused with a
//! clear error. A few trials each (seconds, not a Table 3).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use learn::dataset::Dataset;
use learn::l1::{Interception, Outcome, Trial};
use learn::layer::Hypothesis;

const EXE: &str = env!("CARGO_BIN_EXE_lockerroom");

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lockerroom-learn-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs `lockerroom ARGS` to completion (the child ends before this returns).
fn lockerroom(args: &[&str]) -> Output {
    Command::new(EXE)
        .args(args)
        .env("NO_COLOR", "1")
        .env("RUST_LOG", "warn")
        .output()
        .expect("running lockerroom")
}

fn ok(args: &[&str]) -> String {
    let out = lockerroom(args);
    assert!(
        out.status.success(),
        "lockerroom {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn collect(dir: &Path, trials: usize, seed: u64, extra: &[&str]) -> Vec<Trial> {
    let t = trials.to_string();
    let s = seed.to_string();
    let d = dir.to_str().expect("utf-8 path");
    let mut args = vec![
        "learn",
        "collect",
        "interception",
        "--trials",
        &t,
        "--out",
        d,
        "--seed",
        &s,
    ];
    args.extend_from_slice(extra);
    let stdout = ok(&args);
    assert!(
        stdout.contains(&format!("COLLECTED trials={trials} ")),
        "{stdout}"
    );
    let ds = Dataset::read(dir, "interception").expect("the dataset reads back");
    assert_eq!(ds.meta.rows as usize, trials);
    assert_eq!(ds.meta.layer, "interception");
    assert!(ds.meta.server_params_hash.starts_with("sha256:"));
    ds.rows
        .iter()
        .enumerate()
        .map(|(i, r)| Trial::from_row(r, i + 2).expect("a trial row"))
        .collect()
}

#[test]
fn constructed_shots_are_labelled_save_goal_and_miss() {
    // Straight at a defender standing in line, who runs straight at the ball: a save.
    let straight = r#"{"shooter_angle":[0,0],"aim_y":[0,0],"random_turn":0,"power":[80,80]}"#;
    let dir = temp("save");
    let t = collect(&dir, 2, 1, &["--scenario", straight]);
    assert!(t.iter().all(|t| t.outcome == Outcome::Save), "{t:?}");
    assert!(t.iter().all(|t| t.reason == "kickable"));

    // Hard into the corner past a defender on the goal line, who runs at the ball
    // (it cannot get across): a goal, by the referee.
    let corner = r#"{"shooter_angle":[0,0],"aim_y":[6,6],"power":[100,100],"defender_depth":[0.8,0.8],"random_turn":0}"#;
    let dir = temp("goal");
    let t = collect(&dir, 2, 1, &["--scenario", corner]);
    assert!(t.iter().all(|t| t.outcome == Outcome::Goal), "{t:?}");

    // Wide of the post: the ball leaves the field, a miss.
    let wide = r#"{"shooter_angle":[0,0],"aim_y":[12,12],"power":[100,100],"random_turn":0}"#;
    let dir = temp("miss");
    let t = collect(&dir, 2, 1, &["--scenario", wide]);
    assert!(t.iter().all(|t| t.outcome == Outcome::Miss), "{t:?}");
    assert!(t.iter().all(|t| t.reason == "out"));
    for tag in ["save", "goal", "miss"] {
        let _ = std::fs::remove_dir_all(temp(tag));
    }
}

#[test]
fn same_seed_same_dataset_and_same_model() {
    let a = temp("seed-a");
    let b = temp("seed-b");
    let ta = collect(&a, 24, 4, &[]);
    let tb = collect(&b, 24, 4, &[]);
    assert_eq!(ta, tb, "the embedded server replays from the seed");
    let csv = |d: &Path| std::fs::read(d.join("interception.csv")).expect("csv");
    assert_eq!(csv(&a), csv(&b));
    // Every outcome is one of the three, with F1 from the defender's own percepts.
    let saves = ta.iter().filter(|t| t.outcome == Outcome::Save).count();
    assert!(saves >= 1, "no save in 24 random trials: {ta:?}");
    assert!(ta.iter().filter(|t| t.features.is_some()).count() >= 20);

    let (ma, mb) = (a.join("h1.json"), b.join("h1.json"));
    for (d, m) in [(&a, &ma), (&b, &mb)] {
        let out = ok(&[
            "learn",
            "train",
            "interception",
            d.to_str().unwrap(),
            "--out",
            m.to_str().unwrap(),
            "--seed",
            "9",
            "--epochs",
            "40",
        ]);
        assert!(out.contains(&format!("TRAINED examples={saves} ")), "{out}");
    }
    assert_eq!(std::fs::read(&ma).unwrap(), std::fs::read(&mb).unwrap());
    let h = Hypothesis::<Interception>::load(&ma).expect("the model loads");
    assert_eq!(h.model().provenance.examples as usize, saves);
    assert_eq!(h.model().provenance.seed, 9);
    let ds = Dataset::read(&a, "interception").unwrap();
    assert_eq!(h.model().provenance.dataset_hash, ds.hash());

    // The learned defender runs on the trained model, and the analytic one too.
    let c = temp("learned");
    let t = collect(
        &c,
        4,
        4,
        &["--behaviour", "learned", "--model", ma.to_str().unwrap()],
    );
    assert!(
        t.iter()
            .all(|t| t.turn_ang.is_some() || t.features.is_none())
    );
    let t = collect(&c, 4, 4, &["--behaviour", "analytic"]);
    assert!(t.iter().all(|t| t.turn_ang.is_none()));
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_bad_model_file_is_refused_with_its_name_and_field() {
    let dir = temp("bad");
    let shipped = learn::l1::SHIPPED_MODEL;
    let cases = [
        (
            "truncated.json",
            shipped[..shipped.len() / 2].to_owned(),
            "truncated.json:",
        ),
        (
            "version.json",
            shipped.replace("\"version\": 1", "\"version\": 7"),
            "version: 7",
        ),
        (
            "features.json",
            shipped.replace("\"ball_dist_prev\"", "\"ball_dist_prev\", \"extra\""),
            "features: 4 features",
        ),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        for args in [
            vec![
                "learn",
                "collect",
                "interception",
                "--trials",
                "1",
                "--out",
                "/nonexistent/never",
                "--behaviour",
                "learned",
                "--model",
                path.to_str().unwrap(),
            ],
            vec![
                "player",
                "--team",
                "X",
                "--interception",
                "learned",
                "--model",
                path.to_str().unwrap(),
            ],
        ] {
            let out = lockerroom(&args);
            assert!(!out.status.success(), "{args:?} accepted {name}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains(needle), "{args:?}: no {needle:?} in:\n{err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}
