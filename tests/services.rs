//! Issue 17: players as services. End to end, with the real binary:
//! - `match --fault ...`: players and a coach killed with SIGKILL come back under their
//!   own numbers, a UDP flood is counted, and the match never stalls;
//! - `team --comms bus` against our server: the players find each other on the team's
//!   own router (a tap on it hears them), and a killed player is restarted and back.
//!
//! Every process is ended by the test: the match and the teams leave by themselves at
//! the end of their short match, and the harness kills whatever is left.

mod coach_harness;

use std::collections::BTreeSet;
use std::time::Duration;

use coach_harness::*;

fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
}

fn num(line: &str, key: &str) -> Option<u64> {
    field(line, key)?.parse().ok()
}

#[test]
fn a_match_survives_killed_players_a_killed_coach_and_a_flood() {
    let logs = temp_dir("faults");
    let args: Vec<String> = [
        "match",
        "--half-time",
        "300",
        "--fault",
        "kill:l7@150,kill:r2@250,kill:coach-l@200,flood@50-250",
        "--quiet",
        "--logs",
        &path_str(&logs),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let (ok, out) = run(&args, &[], Duration::from_secs(240));
    let all = out.join("\n");
    assert!(ok, "the match failed:\n{all}");
    let line = |prefix: &str| {
        out.iter()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` line:\n{all}"))
            .clone()
    };
    assert!(line("RESULT ").contains("cycles=600"), "{all}");
    for target in ["l7", "r2"] {
        let f = line(&format!("FAULT kind=kill target={target} "));
        let (at, back) = (num(&f, "at"), num(&f, "back_at"));
        assert!(at.is_some_and(|a| a >= 150), "{f}");
        let down = num(&f, "down_cycles").unwrap_or_else(|| panic!("{target} never back: {f}"));
        assert!(down <= 10, "{target} was down {down} cycles: {f}");
        assert!(back.is_some(), "{f}");
    }
    let coach = line("FAULT kind=kill target=coach-l ");
    let down =
        num(&coach, "down_cycles").unwrap_or_else(|| panic!("the coach never came back: {coach}"));
    assert!(down <= 100, "the coach was down {down} cycles: {coach}");
    let flood = line("FAULT kind=flood ");
    let sent = num(&flood, "sent").unwrap_or(0);
    assert!(sent >= 1000, "the flood sent only {sent}: {flood}");
    let sup = line("SUPERVISION ");
    assert_eq!(num(&sup, "restarts"), Some(2), "{sup}");
    assert_eq!(
        num(&sup, "missed_dones"),
        Some(0),
        "a cycle was missed: {sup}"
    );
    let gap = num(&sup, "max_cycle_gap_ms").unwrap_or(u64::MAX);
    assert!(gap < 1000, "the match stalled {gap} ms: {sup}");
    // Every garbage datagram was counted by the server, none was taken for a client.
    assert!(
        num(&sup, "server_dropped").unwrap_or(0) >= sent,
        "{sup}\n{flood}"
    );
    let _ = std::fs::remove_dir_all(&logs);
}

#[test]
fn team_players_meet_on_their_own_router_and_a_killed_one_comes_back() {
    let key = (
        "LOCKERROOM_TEAM_KEY".to_string(),
        "services-test-team-key-0123456789".to_string(),
    );
    let args = |v: &[&str]| -> Vec<String> { v.iter().map(|s| s.to_string()).collect() };
    let dir = temp_dir("team");
    let server = Proc::spawn(
        "server",
        &args(&[
            "server",
            "--synch",
            "--seed",
            "5",
            "--reconnect-in-play-on",
            "server::port=0",
            "server::coach_port=0",
            "server::olcoach_port=0",
            "server::auto_mode=true",
            "server::half_time=40",
            "server::kick_off_wait=20",
            "server::connect_wait=1000",
            "server::nr_extra_halfs=0",
            "server::penalty_shoot_outs=false",
            "server::game_logging=false",
            "server::text_logging=false",
        ]),
        &[],
    );
    let ports = server.expect_line("SERVER player=", Duration::from_secs(20));
    let port = field(&ports, "player")
        .expect("the server's port")
        .to_string();
    let mut alpha = Proc::spawn(
        "alpha",
        &args(&["team", "--team", "Alpha", "--port", &port, "--comms", "bus"]),
        std::slice::from_ref(&key),
    );
    let router_line = alpha.expect_line("bus router on ", Duration::from_secs(20));
    let endpoint = router_line
        .split_whitespace()
        .last()
        .expect("the router's endpoint")
        .to_string();
    alpha.expect_line("TEAM Alpha players=11 connected", Duration::from_secs(60));
    let mut beta = Proc::spawn(
        "beta",
        &args(&[
            "team", "--team", "Beta", "--port", &port, "--comms", "server",
        ]),
        &[],
    );
    beta.expect_line("TEAM Beta players=11 connected", Duration::from_secs(60));

    // The players publish to one another through the router `team` started.
    let (ok, tapped) = run(
        &args(&[
            "bus",
            "tap",
            "--team",
            "Alpha",
            "--router",
            &endpoint,
            "--count",
            "300",
            "--seconds",
            "10",
        ]),
        std::slice::from_ref(&key),
        Duration::from_secs(30),
    );
    assert!(ok, "bus tap failed:\n{}", tapped.join("\n"));
    let senders: BTreeSet<&str> = tapped.iter().filter_map(|l| field(l, "sender")).collect();
    assert!(
        senders.len() >= 8,
        "only {} players heard on the bus: {senders:?}\n{}",
        senders.len(),
        tapped.join("\n")
    );

    // Kill player 5 as a crash would; the team restarts it under its own number.
    let pid_line = alpha
        .output()
        .into_iter()
        .find(|l| l.starts_with("TEAM Alpha player=5 pid="))
        .expect("player 5's pid");
    let pid = field(&pid_line, "pid").expect("pid").to_string();
    let killed = std::process::Command::new("kill")
        .args(["-9", &pid])
        .status()
        .expect("kill(1)");
    assert!(killed.success(), "kill -9 {pid} failed");
    alpha.expect_line("TEAM Alpha player=5 back", Duration::from_secs(15));

    // The match plays out; everyone leaves by themselves.
    server.expect_line("RESULT left=Alpha right=Beta", Duration::from_secs(120));
    assert!(
        alpha.wait_exit(Duration::from_secs(40)).is_some(),
        "team Alpha did not leave"
    );
    assert!(
        beta.wait_exit(Duration::from_secs(40)).is_some(),
        "team Beta did not leave"
    );
    let restarted = alpha
        .output()
        .iter()
        .filter(|l| l.starts_with("Alpha: player ") && l.contains(" died; restarting"))
        .count();
    assert_eq!(restarted, 1, "{}", alpha.output().join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}
