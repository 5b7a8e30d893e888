//! Rule-compliant mode (`lockerroom coach --comms server`): the coach says formation
//! switches as rcssserver freeform messages through the server, outside play_on, and a
//! player decodes them with `coach::freeform::decode_switch`. Here number 11 is the
//! test's listener; the opponents score (a trainer moves the ball into the left goal),
//! and the switch the default agreement's rule names (2-4-4) arrives by `hear` at the
//! after-goal sync point.

mod coach_harness;

use std::time::{Duration, Instant};

use bridge::PlayMode;
use coach::freeform::decode_switch;
use coach_harness::*;

#[test]
fn switches_travel_as_freeform_messages_outside_play_on() {
    let t0 = Instant::now();
    let mut g = Game::start(Options {
        trainer: true,
        listener: true,
        server_extra: vec!["server::coach_w_referee=true".into()],
        coach_extra: vec!["--comms".into(), "server".into()],
        seed: 13,
        ..Options::default()
    });
    g.wait_cycle(30, Duration::from_secs(60));
    let (goal, _) = g.score_into_left_goal(Duration::from_secs(60));
    let result = g.wait_end(Duration::from_secs(300));
    let heard = g.heard.lock().expect("heard").clone();
    let switches: Vec<_> = heard
        .iter()
        .map(|(c, text)| {
            (
                *c,
                decode_switch(text).unwrap_or_else(|e| panic!("{text:?}: {e}")),
            )
        })
        .collect();
    // After the goal (0-1, under 1000 cycles left): 2-4-4, effective at the goal's
    // cycle. (The first switch, said at cycle 0 when only the goalie was on the field,
    // reached no listener yet: players evaluate the rule themselves anyway.)
    assert!(
        switches.iter().any(|(c, s)| *c == goal
            && s.formation == "2-4-4"
            && s.effective_cycle == goal
            && s.agreement_version == "default-v1"),
        "no 2-4-4 at the goal ({goal}): {heard:?}"
    );
    // Only outside play_on: every message came at a cycle where the mode was not play_on
    // (no game here is long enough for a 600-cycle window).
    let log = g.trainer_log.lock().expect("log");
    for (c, _) in &heard {
        let mode = log.modes.iter().rev().find(|(t, _)| t <= c).map(|m| m.1);
        assert_ne!(
            mode,
            Some(PlayMode::PlayOn),
            "a freeform message during play_on at {c}"
        );
    }
    assert!(heard.len() <= 3, "more messages than switches: {heard:?}");
    // No switch went over the bus.
    assert!(
        !g.seen().iter().any(|s| matches!(s, Seen::Switch { .. })),
        "a switch on the bus in server mode"
    );
    eprintln!("{result}; heard {heard:?}; {:?}", t0.elapsed());
}
