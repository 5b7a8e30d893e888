//! The formation rule: a trainer scores for the opponents (the ball moved into the left
//! goal with some speed), the score makes the default agreement's rule name 2-4-4 (losing
//! by one with under 1000 cycles left), the coach publishes the switch at the after-goal
//! sync point, and all eleven players hold 2-4-4 within 2 cycles of the kick-off after
//! it; with and without loss on the in-play channel.

mod coach_harness;

use std::time::{Duration, Instant};

use coach_harness::*;

fn scripted_goal(shaping: Vec<String>, seed: u64) -> String {
    let mut g = Game::start(Options {
        trainer: true,
        server_extra: vec!["server::coach_w_referee=true".into()],
        shaping,
        seed,
        ..Options::default()
    });
    g.wait_cycle(30, Duration::from_secs(60));
    let (goal_cycle, side) = g.score_into_left_goal(Duration::from_secs(60));
    assert_eq!(
        side,
        bridge::Side::Right,
        "the goal counted for the wrong side"
    );
    let result = g.wait_end(Duration::from_secs(300));
    let log = g.trainer_log.lock().expect("log");
    let ko = log
        .kick_off_at_or_after(goal_cycle)
        .expect("a kick-off after the goal");
    drop(log);
    let switches: Vec<_> = g
        .seen()
        .into_iter()
        .filter_map(|s| match s {
            Seen::Switch { switch, .. } => Some(switch),
            _ => None,
        })
        .collect();
    assert!(
        switches
            .iter()
            .any(|s| s.formation == "2-4-4" && s.effective_cycle == goal_cycle),
        "the coach published no 2-4-4 switch at the goal ({goal_cycle}): {switches:?}"
    );
    let tel = g.telemetry();
    for unum in 1..=11u8 {
        let first = tel
            .iter()
            .filter(|t| t.unum == unum && t.formation == "2-4-4" && t.cycle >= goal_cycle)
            .map(|t| t.formation_adopted_cycle)
            .min();
        assert!(
            first.is_some_and(|c| c >= goal_cycle && c <= ko + 2),
            "player {unum} held 2-4-4 from {first:?} (goal {goal_cycle}, kick-off {ko})"
        );
    }
    format!("{result}: goal at {goal_cycle}, kick-off {ko}, 11 on 2-4-4")
}

#[test]
fn the_score_switches_the_whole_team_with_and_without_loss() {
    let t0 = Instant::now();
    let clean = scripted_goal(Vec::new(), 3);
    let lossy = scripted_goal(lossy_shaping(), 4);
    eprintln!("{clean}; lossy: {lossy}; {:?}", t0.elapsed());
}
