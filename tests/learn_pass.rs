//! L2's scenario end to end on the embedded server, through the `lockerroom learn`
//! command line: constructed passes are labelled from the server's truth, the same
//! seed gives the same dataset and the same tree, `table4` prints its lines for the
//! three choosers on the same trials, C4.5 cross-validates an ARFF file, and bad model
//! and data files are refused with file and field or line. A few trials each (seconds).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use learn::dataset::{Dataset, Value};
use learn::l2::{Outcome, PassParams, PassTrial};

const EXE: &str = env!("CARGO_BIN_EXE_lockerroom");

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lockerroom-l2-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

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

fn fails(args: &[&str]) -> String {
    let out = lockerroom(args);
    assert!(!out.status.success(), "lockerroom {args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn collect(dir: &Path, trials: usize, seed: u64, scenario: &str) -> (Dataset, Vec<PassTrial>) {
    let (t, s) = (trials.to_string(), seed.to_string());
    let d = dir.to_str().expect("utf-8 path");
    let stdout = ok(&[
        "learn",
        "collect",
        "pass",
        "--trials",
        &t,
        "--out",
        d,
        "--seed",
        &s,
        "--scenario",
        scenario,
    ]);
    assert!(
        stdout.contains(&format!("COLLECTED trials={trials} ")),
        "{stdout}"
    );
    let ds = Dataset::read(dir, "pass").expect("the dataset reads back");
    assert_eq!(ds.meta.layer, "pass");
    let p: PassParams = serde_json::from_value(ds.meta.scenario.clone()).expect("scenario");
    let rows = ds
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| PassTrial::from_row(r, &p, i + 2).expect("a trial row"))
        .collect();
    (ds, rows)
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

#[test]
fn constructed_passes_are_labelled_by_who_gets_the_ball() {
    // One receiver and one opponent, both straight ahead of the passer on the pass's
    // line, facing the ball: whoever stands nearer the passer gets it first.
    let dir = temp("line");
    let sc = r#"{"teammates":1,"opponents":1,"angle":[0,0],"dist":[5,16]}"#;
    let (_, trials) = collect(&dir, 12, 5, sc);
    let mut both = [0, 0];
    for t in &trials {
        let p = t.setup.passer;
        let mate = dist(t.setup.teammates[0], p);
        let opp = dist(t.setup.opponents[0], p);
        if (mate - opp).abs() < 2.5 {
            continue; // Too close to call: both are in reach in the same cycle or so.
        }
        let want = if mate < opp {
            Outcome::Success
        } else {
            Outcome::Failure
        };
        assert_eq!(
            t.outcome, want,
            "receiver at {mate:.1} m, opponent at {opp:.1} m: {t:?}"
        );
        both[want.index()] += 1;
        assert!(t.features.is_some(), "the passer saw its only receiver");
    }
    assert!(
        both[0] > 0 && both[1] > 0,
        "both outcomes constructed: {both:?}"
    );
}

#[test]
fn same_seed_same_dataset_and_tree_and_table4_lines() {
    let sc = r#"{"teammates":3,"opponents":4}"#;
    let (a_dir, b_dir) = (temp("a"), temp("b"));
    let (a, ta) = collect(&a_dir, 40, 3, sc);
    let (b, _) = collect(&b_dir, 40, 3, sc);
    assert_eq!(
        a.hash(),
        b.hash(),
        "a seed replays the collection bit for bit"
    );
    assert!(ta.iter().all(|t| t.chooser == learn::l2::Chooser::Random));
    // Every row's receiver is one of the three.
    assert!(ta.iter().all(|t| t.receiver < 3));
    let (ma, mb) = (a_dir.join("h2.json"), b_dir.join("h2.json"));
    for (d, m) in [(&a_dir, &ma), (&b_dir, &mb)] {
        let out = ok(&[
            "learn",
            "train",
            "pass",
            d.to_str().unwrap(),
            "--out",
            m.to_str().unwrap(),
        ]);
        assert!(out.contains("TRAINED examples="), "{out}");
    }
    assert_eq!(
        std::fs::read(&ma).unwrap(),
        std::fs::read(&mb).unwrap(),
        "the same data gives the same tree"
    );
    let shown = ok(&["learn", "show", "pass", "--model", ma.to_str().unwrap()]);
    assert!(shown.contains("C4.5 tree"), "{shown}");

    // Table 4 with the tree just trained, a few trials: one line per chooser, n each,
    // the three percentages adding up to 100.
    let out = ok(&[
        "learn",
        "table4",
        "--trials",
        "12",
        "--seed",
        "2",
        "--model",
        ma.to_str().unwrap(),
        "--scenario",
        sc,
    ]);
    for c in ["tree", "random", "analytic"] {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("TABLE4 chooser={c} ")))
            .unwrap_or_else(|| panic!("no TABLE4 line for {c}:\n{out}"));
        assert!(line.ends_with(" n=12"), "{line}");
        let sum: f64 = line
            .split_whitespace()
            .filter_map(|w| w.split_once('='))
            .filter(|(k, _)| ["success", "failure", "miss"].contains(k))
            .map(|(_, v)| v.trim_end_matches('%').parse::<f64>().unwrap())
            .sum();
        assert!((sum - 100.0).abs() < 0.2, "{line}");
    }
    assert!(out.contains("| all | 12 |"), "{out}");
}

#[test]
fn c45_cross_validates_an_arff_file_and_writes_the_folds() {
    let iris = concat!(env!("CARGO_MANIFEST_DIR"), "/learn/tests/data/iris.arff");
    let dir = temp("cv");
    let out = ok(&[
        "learn",
        "c45",
        iris,
        "--cv",
        "10",
        "--folds-out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.contains("C45_TREE file=") && out.contains(" leaves=5 size=9 "),
        "{out}"
    );
    let acc: f64 = out
        .split_whitespace()
        .find_map(|w| w.strip_prefix("accuracy="))
        .and_then(|v| v.trim_end_matches('%').parse().ok())
        .expect("an accuracy");
    // J48 cross-validates iris at 96%; any fold split lands within a few points.
    assert!((90.0..=100.0).contains(&acc), "{out}");
    let t0 = learn::arff::read(&dir.join("fold0-test.arff")).unwrap();
    let r0 = learn::arff::read(&dir.join("fold0-train.arff")).unwrap();
    assert_eq!(t0.cases.len() + r0.cases.len(), 150);
    assert_eq!(t0.cases.len(), 15);
}

#[test]
fn bad_files_are_refused_naming_the_file_and_the_place() {
    let dir = temp("bad");
    let arff = dir.join("bad.arff");
    std::fs::write(
        &arff,
        "@relation r\n@attribute a numeric\n@attribute c {p,q}\n@data\n1,p\nzz,q\n",
    )
    .unwrap();
    let err = fails(&["learn", "c45", arff.to_str().unwrap()]);
    assert!(err.contains("bad.arff:6: a:"), "{err}");

    let model = dir.join("bad.json");
    let shipped =
        learn::l2::SHIPPED_MODEL.replacen("\"layer\": \"pass\"", "\"layer\": \"shot\"", 1);
    assert_ne!(shipped, learn::l2::SHIPPED_MODEL);
    std::fs::write(&model, shipped).unwrap();
    let err = fails(&["learn", "show", "pass", "--model", model.to_str().unwrap()]);
    assert!(err.contains("bad.json: layer:"), "{err}");
    let err = fails(&[
        "learn",
        "table4",
        "--trials",
        "2",
        "--model",
        model.to_str().unwrap(),
    ]);
    assert!(err.contains("bad.json: layer:"), "{err}");

    // A dataset cell edited: the sidecar's hash refuses it.
    let (ds, _) = collect(&dir, 3, 1, r#"{"opponents":2}"#);
    assert_eq!(ds.rows[0][1], Value::Text("random".into()));
    let csv = dir.join("pass.csv");
    let text = std::fs::read_to_string(&csv)
        .unwrap()
        .replacen(",random,", ",tree,", 1);
    std::fs::write(&csv, text).unwrap();
    let err = fails(&[
        "learn",
        "train",
        "pass",
        dir.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(err.contains("pass.csv"), "{err}");

    let err = fails(&[
        "learn",
        "collect",
        "pass",
        "--trials",
        "1",
        "--out",
        dir.to_str().unwrap(),
        "--scenario",
        r#"{"angle":[10,-10]}"#,
    ]);
    assert!(err.contains("--scenario: angle:"), "{err}");
}
