//! Issue 16: reproducible games and the experiment harness, with the real binary.
//! - the same seed gives the same `.rcg`, byte for byte, with `--comms none`, `server`
//!   and `bus --bus-delivery lockstep` (two runs each, into the same folder, so even the
//!   logged `game_log_dir` agrees; only the file name's date differs);
//! - a run stopped after its first game and resumed gives the same CSV as an
//!   uninterrupted one;
//! - the report draws from a small committed CSV;
//! - bad arguments name what is wrong.
//!
//! Every process is ended by the test (the harness's matches die with it).

mod coach_harness;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use coach_harness::*;

/// One match-playing test at a time: on two cores, three of them at once would load
/// the machine past what a synch-mode round can bear, and a game is only reproducible
/// when every `(done)` comes in its own round.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn only_file(dir: &Path, ext: &str) -> PathBuf {
    let files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read logs")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    assert_eq!(files.len(), 1, "one .{ext} in {}: {files:?}", dir.display());
    files[0].clone()
}

/// Plays `match ARGS --seed 11` twice into the same folder; returns both game logs.
fn twice(tag: &str, extra: &[&str]) -> (Vec<u8>, Vec<u8>) {
    let _one = serial();
    let logs = temp_dir(tag);
    let mut out = Vec::new();
    for k in 0..2 {
        let mut args = s(&[
            "match",
            "--half-time",
            "100",
            "--seed",
            "11",
            "--quiet",
            "--logs",
        ]);
        args.push(path_str(&logs));
        args.extend(s(extra));
        let (ok, lines) = run(&args, &[], Duration::from_secs(120));
        assert!(ok, "run {k} of {extra:?} failed:\n{}", lines.join("\n"));
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with("RESULT ") && l.contains("cycles=200")),
            "run {k}: no full RESULT line:\n{}",
            lines.join("\n")
        );
        let rcg = only_file(&logs, "rcg");
        out.push(without_result_stamp(std::fs::read(&rcg).expect("read rcg")));
        // Out of the way of the next run (same folder, so the same logged game_log_dir).
        std::fs::remove_file(&rcg).expect("remove rcg");
        let _ = std::fs::remove_file(only_file(&logs, "rcl"));
    }
    let _ = std::fs::remove_dir_all(&logs);
    let b = out.pop().unwrap_or_default();
    let a = out.pop().unwrap_or_default();
    (a, b)
}

/// The game log's closing `(msg T 1 "(result YYYYMMDDHHMM L-vs-R)")` carries the wall
/// clock to the minute, as rcssserver's does: two runs of one seed that straddle a minute
/// differ there and nowhere else. The stamp's digits are blanked (to `0`) before the
/// logs are compared.
fn without_result_stamp(mut rcg: Vec<u8>) -> Vec<u8> {
    let key = b"\"(result ";
    let mut i = 0;
    while let Some(p) = rcg[i..].windows(key.len()).position(|w| w == key) {
        let mut j = i + p + key.len();
        while j < rcg.len() && rcg[j].is_ascii_digit() {
            rcg[j] = b'0';
            j += 1;
        }
        i = j;
    }
    rcg
}

#[test]
fn the_result_stamp_is_blanked_and_nothing_else() {
    let a =
        without_result_stamp(b"(show 1)\n(msg 200 1 \"(result 202612171347 A-vs-B)\")\n".to_vec());
    let b =
        without_result_stamp(b"(show 1)\n(msg 200 1 \"(result 202612171348 A-vs-B)\")\n".to_vec());
    assert_eq!(a, b);
    assert_eq!(
        String::from_utf8(a).expect("utf8"),
        "(show 1)\n(msg 200 1 \"(result 000000000000 A-vs-B)\")\n"
    );
    let c =
        without_result_stamp(b"(show 2)\n(msg 200 1 \"(result 202612171347 A-vs-B)\")\n".to_vec());
    assert_ne!(c, b, "a difference elsewhere still shows");
}

fn assert_same(a: &[u8], b: &[u8], what: &str) {
    assert!(
        a.len() > 100_000,
        "{what}: a real game log ({} bytes)",
        a.len()
    );
    if a != b {
        let line = a
            .split(|c| *c == b'\n')
            .zip(b.split(|c| *c == b'\n'))
            .position(|(x, y)| x != y)
            .map_or(0, |i| i + 1);
        panic!(
            "{what}: the two game logs differ from line {line} ({} and {} bytes)",
            a.len(),
            b.len()
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_game_log_without_team_comms() {
    let (a, b) = twice("repro-none", &["--comms", "none"]);
    assert_same(&a, &b, "--comms none");
}

#[test]
fn the_same_seed_gives_the_same_game_log_with_say_and_hear() {
    let (a, b) = twice("repro-server", &["--comms", "server"]);
    assert_same(&a, &b, "--comms server");
}

#[test]
fn the_same_seed_gives_the_same_game_log_on_the_lockstep_bus() {
    // Lossy shaping, so the receivers' seeded draws are exercised too.
    let (a, b) = twice(
        "repro-bus",
        &[
            "--comms",
            "bus",
            "--bus-delivery",
            "lockstep",
            "--shaping",
            "lossy",
            "--shaping-q",
            "0.5",
        ],
    );
    assert_same(&a, &b, "--comms bus --bus-delivery lockstep");
}

#[test]
fn a_udp_flood_leaves_the_game_unchanged() {
    // Issue 17: garbage at the server's three ports is dropped and counted and changes
    // nothing: the same seed gives the same game log with and without it.
    let _one = serial();
    let logs = temp_dir("flood");
    let mut out = Vec::new();
    for fault in [None, Some("flood@20-180")] {
        let mut args = s(&[
            "match",
            "--half-time",
            "100",
            "--seed",
            "12",
            "--comms",
            "none",
            "--quiet",
            "--logs",
        ]);
        args.push(path_str(&logs));
        if let Some(f) = fault {
            args.extend(s(&["--fault", f]));
        }
        let (ok, lines) = run(&args, &[], Duration::from_secs(120));
        assert!(ok, "{fault:?} failed:\n{}", lines.join("\n"));
        if fault.is_some() {
            let line = lines
                .iter()
                .find(|l| l.starts_with("FAULT ") && l.contains("flood"))
                .unwrap_or_else(|| panic!("no FAULT line:\n{}", lines.join("\n")));
            assert!(!line.contains("sent=0"), "the flood sent something: {line}");
        }
        let rcg = only_file(&logs, "rcg");
        out.push(without_result_stamp(std::fs::read(&rcg).expect("read rcg")));
        std::fs::remove_file(&rcg).expect("remove rcg");
        let _ = std::fs::remove_file(only_file(&logs, "rcl"));
    }
    let _ = std::fs::remove_dir_all(&logs);
    assert_same(&out[0], &out[1], "with and without a flood");
}

fn experiment_args(out: &Path) -> Vec<String> {
    let mut v = s(&[
        "experiment",
        "comms-loss",
        "--q",
        "0,1",
        "--games",
        "1",
        "--half-time",
        "100",
        "--jobs",
        "1",
        "--quiet",
        "--out",
    ]);
    v.push(path_str(out));
    v
}

#[test]
fn a_resumed_run_gives_the_same_csv_as_an_uninterrupted_one() {
    let _one = serial();
    let whole = temp_dir("exp-whole");
    let (ok, lines) = run(&experiment_args(&whole), &[], Duration::from_secs(300));
    assert!(ok, "the uninterrupted run failed:\n{}", lines.join("\n"));
    let expected = std::fs::read_to_string(whole.join("games.csv")).expect("csv");
    assert_eq!(
        expected.lines().count(),
        3,
        "a header and two games:\n{expected}"
    );
    assert!(whole.join("comms-loss.png").exists(), "the plot is drawn");
    assert!(
        lines.iter().any(|l| l.starts_with("| q |")),
        "the table is printed:\n{}",
        lines.join("\n")
    );

    // Stop a second run once its first game is in, then resume it.
    let cut = temp_dir("exp-cut");
    let mut p = Proc::spawn("experiment", &experiment_args(&cut), &[]);
    let csv = cut.join("games.csv");
    let deadline = Instant::now() + Duration::from_secs(200);
    loop {
        let rows = std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count());
        if rows >= 2 {
            break;
        }
        assert!(p.running(), "the run ended before it could be stopped");
        assert!(Instant::now() < deadline, "no first row within 200 s");
        std::thread::sleep(Duration::from_millis(100));
    }
    p.kill();
    let partial = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(
        partial.lines().count(),
        2,
        "stopped after one game:\n{partial}"
    );
    let (ok, lines) = run(
        &s(&[
            "experiment",
            "comms-loss",
            "--quiet",
            "--resume",
            &path_str(&cut),
        ]),
        &[],
        Duration::from_secs(300),
    );
    assert!(ok, "the resumed run failed:\n{}", lines.join("\n"));
    let resumed = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(
        resumed, expected,
        "the resumed CSV differs from the uninterrupted one"
    );
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&cut);
}

#[test]
fn the_report_draws_from_a_committed_csv() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/experiment");
    for (kind, png, needle) in [
        ("comms-loss", "comms-loss.png", "| q | games |"),
        (
            "flexible-vs-rigid",
            "flexible-vs-rigid.png",
            "the paper (Table 5)",
        ),
        ("formations", "formations.png", "Win-draw-loss"),
    ] {
        let dir = temp_dir(&format!("report-{kind}"));
        std::fs::copy(here.join(format!("{kind}.csv")), dir.join("games.csv")).expect("copy csv");
        let (ok, lines) = run(
            &s(&["experiment", "report", &path_str(&dir)]),
            &[],
            Duration::from_secs(60),
        );
        assert!(ok, "report {kind} failed:\n{}", lines.join("\n"));
        assert!(
            lines.iter().any(|l| l.contains(needle)),
            "{kind}: no {needle:?} in:\n{}",
            lines.join("\n")
        );
        let bytes = std::fs::read(dir.join(png)).expect("png written");
        assert!(bytes.starts_with(b"\x89PNG"), "{kind}: a PNG");
        assert!(dir.join("report.md").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn bad_arguments_name_what_is_wrong() {
    for (args, needle) in [
        (
            vec!["experiment", "comms-loss", "--q", "0,1.5"],
            "q in [0, 1]",
        ),
        (
            vec!["experiment", "comms-loss", "--rate", "3/0"],
            "window Y must be at least 1",
        ),
        (
            vec!["experiment", "comms-loss", "--range=-3"],
            "range in metres",
        ),
        (
            vec![
                "experiment",
                "formations",
                "--formations",
                "4-4-2,4-4-4",
                "--out",
            ],
            "unknown formation \"4-4-4\"",
        ),
        (vec!["match", "--left-shaping", "lossy,q=2"], "q in [0, 1]"),
        (
            vec!["match", "--left-shaping", "lossy,speed=3"],
            "refinement is q, rate",
        ),
    ] {
        let mut a = s(&args);
        if a.last().is_some_and(|l| l == "--out") {
            a.push(path_str(&temp_dir("bad-args")));
        }
        let (ok, lines) = run(&a, &[], Duration::from_secs(30));
        assert!(!ok, "{args:?} should fail");
        assert!(
            lines.iter().any(|l| l.contains(needle)),
            "{args:?}: no {needle:?} in:\n{}",
            lines.join("\n")
        );
    }
}

/// The real rcssserver and helios-base in `../shared/reference`; a test that needs
/// them fails, naming what is missing.
fn reference() -> (PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference");
    let rcss = root.join("rcssserver/bin/rcssserver");
    let helios = root.join("helios-base/bin/start.sh");
    for p in [&rcss, &helios] {
        assert!(
            p.is_file(),
            "{} is missing: `experiment versus` is tested against the real rcssserver and helios-base in ../shared/reference",
            p.display()
        );
    }
    // SAFETY: geteuid(2) has no preconditions.
    assert_eq!(
        unsafe { libc::geteuid() },
        0,
        "`experiment versus` plays each game in a private network namespace (unshare), which needs root"
    );
    (rcss, helios)
}

/// Issue 18: one short game against helios-base on each server, in private network
/// namespaces: both VERSUS lines, a CSV row and a versus.csv row per game, the plots.
#[test]
fn versus_plays_helios_base_on_both_servers() {
    let _one = serial();
    let (rcss, helios) = reference();
    let out = temp_dir("versus");
    let args = s(&[
        "experiment",
        "versus",
        "--opponent",
        &path_str(&helios),
        "--server",
        &format!("rcssserver={},embedded", path_str(&rcss)),
        "--games",
        "1",
        "--half-time",
        "100",
        "--comms",
        "server",
        "--quiet",
        "--out",
        &path_str(&out),
    ]);
    let (ok, lines) = run(&args, &[], Duration::from_secs(240));
    assert!(ok, "experiment versus failed:\n{}", lines.join("\n"));
    for server in ["rcssserver", "embedded"] {
        let want = format!("VERSUS opponent=HELIOS server={server} games=1 ");
        let line = lines
            .iter()
            .find(|l| l.starts_with(&want))
            .unwrap_or_else(|| panic!("no `{want}...` line in:\n{}", lines.join("\n")));
        assert!(
            line.contains(" goals_for=") && line.contains(" goals_against="),
            "{line}"
        );
        assert!(
            out.join(format!("versus-{server}.png")).is_file(),
            "no versus-{server}.png"
        );
    }
    let csv = std::fs::read_to_string(out.join("games.csv")).expect("games.csv");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    let head: Vec<&str> = csv.lines().next().unwrap_or("").split(',').collect();
    let col = |name: &str| head.iter().position(|c| *c == name).expect(name);
    for r in &rows {
        let cells: Vec<&str> = r.split(',').collect();
        // Ours connects first in game 1: the left side.
        assert_eq!(cells[col("left")], "LOCKER", "{r}");
        assert_eq!(cells[col("right")], "HELIOS", "{r}");
        let cycles: u32 = cells[col("cycles")].parse().expect("cycles");
        assert!(cycles >= 200, "the game ended at {cycles}: {r}");
        let play_on: u32 = cells[col("play_on_cycles")].parse().expect("play_on");
        assert!(play_on > 100, "{play_on} play_on cycles: {r}");
        // Our eleven wrote their match logs: the belief measures are there.
        assert!(!cells[col("l_belief_consistency")].is_empty(), "{r}");
    }
    let why = std::fs::read_to_string(out.join("versus.csv")).expect("versus.csv");
    assert_eq!(why.lines().count(), 3, "{why}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn versus_refuses_bad_arguments() {
    let out = temp_dir("versus-bad");
    let cases: [(&[&str], &str); 4] = [
        (&["--opponent", "/no/such/start.sh"], "no such file"),
        (&["--server", "helios"], "`embedded` or `rcssserver=PATH`"),
        (&["--server", "rcssserver=/no/rcssserver"], "no such file"),
        (&["--half-time", "105"], "multiple of 10 cycles"),
    ];
    for (extra, want) in cases {
        let mut args = s(&["experiment", "versus", "--out", &path_str(&out), "--quiet"]);
        if !extra.contains(&"--opponent") {
            args.extend(s(&[
                "--opponent",
                &path_str(&Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")),
            ]));
        }
        args.extend(s(extra));
        let (ok, lines) = run(&args, &[], Duration::from_secs(30));
        assert!(!ok, "{extra:?} was accepted");
        let text = lines.join("\n");
        assert!(text.contains(want), "{extra:?}: {text}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// `bench server` runs both servers with 22 `(done)`-only clients to the end and
/// reports each one's CPU per cycle and the ratio.
#[test]
fn bench_server_measures_both_servers() {
    let _one = serial();
    let (rcss, _) = reference();
    let out = temp_dir("server-speed");
    let args = s(&[
        "bench",
        "server",
        "--rcssserver",
        &path_str(&rcss),
        "--cycles",
        "200",
        "--runs",
        "1",
        "--out",
        &path_str(&out),
    ]);
    let (ok, lines) = run(&args, &[], Duration::from_secs(120));
    assert!(ok, "bench server failed:\n{}", lines.join("\n"));
    for server in ["rcssserver", "embedded"] {
        let want = format!("run 1 server={server} cycles=");
        let line = lines
            .iter()
            .find(|l| l.starts_with(&want))
            .unwrap_or_else(|| panic!("no `{want}...` line in:\n{}", lines.join("\n")));
        let field = |k: &str| -> f64 {
            line.split_whitespace()
                .find_map(|f| f.strip_prefix(k))
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("no {k} in {line}"))
        };
        assert!(field("cycles=") >= 190.0, "{line}");
        assert!(
            field("cpu_s=") > 0.0,
            "the server's CPU was not read: {line}"
        );
    }
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("SERVER-SPEED ratio embedded/rcssserver=")),
        "{}",
        lines.join("\n")
    );
    let (ok, lines) = run(
        &s(&["bench", "server", "--cycles", "5"]),
        &[],
        Duration::from_secs(20),
    );
    assert!(
        !ok && lines.iter().any(|l| l.contains("--cycles 5")),
        "{lines:?}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// Issue 17's soak, short: two games back to back, a CSV row each (with the match
/// process's resident size and heap in use), a comparison line for every process
/// kind, no crash or stall, and the closing line.
#[test]
fn a_short_soak_reports_every_process_kind() {
    let _one = serial();
    let dir = temp_dir("soak");
    let csv = dir.join("soak.csv");
    let args = s(&[
        "experiment",
        "soak",
        "--games",
        "2",
        "--half-time",
        "50",
        "--out",
        &path_str(&csv),
    ]);
    let (ok, lines) = run(&args, &[], Duration::from_secs(120));
    assert!(ok, "soak failed:\n{}", lines.join("\n"));
    let text = std::fs::read_to_string(&csv).expect("the soak CSV");
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 3, "a header and two rows:\n{text}");
    let header: Vec<&str> = rows[0].split(',').collect();
    for row in &rows[1..] {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{row}");
        let cell = |name: &str| -> u64 {
            let i = header.iter().position(|h| *h == name).expect(name);
            cells[i]
                .parse()
                .unwrap_or_else(|_| panic!("{name} in {row}"))
        };
        for kb in [
            "player_peak_kb",
            "coach_peak_kb",
            "match_rss_kb",
            "match_heap_kb",
        ] {
            assert!(cell(kb) > 100, "{kb} measured in {row}");
        }
        assert_eq!(cell("cycles"), 100, "{row}");
        assert_eq!(cell("restarts"), 0, "{row}");
    }
    for kind in ["player", "coach", "match", "match_heap"] {
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with(&format!("SOAK kind={kind} games=2 "))),
            "no SOAK line for {kind}:\n{}",
            lines.join("\n")
        );
    }
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("SOAK games=2 crashes_or_stalls=0 ")),
        "{}",
        lines.join("\n")
    );
}
