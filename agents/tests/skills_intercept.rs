//! The analytic interception against a brute-force search with rcssserver's motion
//! model (exact 2-D steps: acceleration and speed caps, decay): for every horizon `t`,
//! keeping the body or turning it (with inertia, as many turns as it takes) to face the
//! ball's position at `t` from where the player's drift leaves it, forwards or
//! backwards, then `j` full-power dashes and drifting for the rest, for every `j`: is
//! the ball within reach at cycle `t`? The first such `t` is the earliest interception
//! of these policies.

use agents::skills::intercept::Intercept;
use agents::world::geom::{Vec2, dir_deg, norm_deg, polar, v2};
use agents::world::motion::{ball_step, dash_effect, player_step, turn_angle, turn_moment_for};
use agents::world::{BallState, WorldConfig, WorldState};
use bridge::params::{PlayerTypeTraits, ServerParams};

mod common;
use common::Lcg;

#[derive(Clone, Copy)]
struct Case {
    pos: Vec2,
    vel: Vec2,
    body: f64,
    ball: Vec2,
    ball_vel: Vec2,
}

/// Is the ball within `reach` at cycle `t` with `k` turns (towards `face`, or none),
/// then `dashes` dashes (forwards or backwards), then drifting?
#[allow(clippy::too_many_arguments)]
fn reaches(
    sp: &ServerParams,
    t0: &PlayerTypeTraits,
    c: &Case,
    t: u32,
    k: u32,
    dashes: u32,
    back: bool,
    reach: f64,
) -> bool {
    let (mut bp, mut bv) = (c.ball, c.ball_vel);
    for _ in 0..t {
        (bp, bv) = ball_step(sp, bp, bv, Vec2::zeros());
    }
    // Where the drift alone leaves the player at t.
    let (mut dp, mut dv) = (c.pos, c.vel);
    for _ in 0..t {
        (dp, dv) = player_step(sp, t0, dp, dv, Vec2::zeros());
    }
    let face = norm_deg(dir_deg(bp - dp) + if back { 180.0 } else { 0.0 });
    let (mut p, mut v, mut body) = (c.pos, c.vel, c.body);
    for i in 0..t {
        if i < k {
            let m = turn_moment_for(sp, t0, norm_deg(face - body), v.norm());
            body = norm_deg(body + turn_angle(sp, t0, m, v.norm()));
            (p, v) = player_step(sp, t0, p, v, Vec2::zeros());
        } else if i < k + dashes {
            let e = dash_effect(
                sp,
                t0,
                1.0,
                8000.0,
                100.0,
                if back { 180.0 } else { 0.0 },
                body,
            );
            (p, v) = player_step(sp, t0, p, v, e.accel);
        } else {
            (p, v) = player_step(sp, t0, p, v, Vec2::zeros());
        }
    }
    (p - bp).norm() <= reach
}

fn brute_force(
    sp: &ServerParams,
    t0: &PlayerTypeTraits,
    c: &Case,
    reach: f64,
    max: u32,
) -> Option<u32> {
    if (c.ball - c.pos).norm() <= reach {
        return Some(0);
    }
    (1..=max).find(|&t| reaches_at(sp, t0, c, t, reach))
}

fn world_for(c: &Case) -> WorldState {
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie: false,
    });
    {
        let me = w.me_mut();
        me.pos = c.pos;
        me.vel = c.vel;
        me.body = c.body;
        me.pos_age = Some(0);
        me.body_age = Some(0);
    }
    w.set_ball(Some(BallState::new(c.ball, c.ball_vel)));
    w.update_before_decision();
    w
}

#[test]
fn analytic_interception_is_the_earliest_reachable() {
    let sp = ServerParams::default();
    let t0 = PlayerTypeTraits::default();
    let mut g = Lcg(2024);
    let skill = Intercept::new();
    let (mut same, mut off_by_one, mut n) = (0, 0, 0);
    let mut worst = 0i64;
    for _ in 0..400 {
        let c = Case {
            pos: v2(g.range(-30.0, 30.0), g.range(-20.0, 20.0)),
            vel: polar(g.range(0.0, 0.45), g.range(-180.0, 180.0)),
            body: g.range(-180.0, 180.0),
            ball: Vec2::zeros(),
            ball_vel: polar(g.range(0.0, 3.0), g.range(-180.0, 180.0)),
        };
        let c = Case {
            ball: c.pos + polar(g.range(0.5, 25.0), g.range(-180.0, 180.0)),
            ..c
        };
        let w = world_for(&c);
        let cfg = skill.config(&w);
        let bf = brute_force(&sp, &t0, &c, cfg.reach, 50);
        let plan = skill.plan(&w);
        match (plan, bf) {
            (Some(p), Some(b)) => {
                n += 1;
                let d = i64::from(p.cycles) - i64::from(b);
                worst = worst.max(d.abs());
                if d == 0 {
                    same += 1;
                } else if d.abs() == 1 {
                    off_by_one += 1;
                }
                // The plan never claims a cycle the brute force cannot reach.
                assert!(
                    d >= 0 || reaches_at(&sp, &t0, &c, p.cycles, cfg.reach),
                    "{d}: plan {p:?}"
                );
                // The point is the ball's position at that cycle.
                let (mut bp, mut bv) = (c.ball, c.ball_vel);
                for _ in 0..p.cycles {
                    (bp, bv) = ball_step(&sp, bp, bv, Vec2::zeros());
                }
                assert!((bp - p.point).norm() < 1e-9);
            }
            (None, None) => {}
            (Some(p), None) => panic!("plan {p:?} but brute force finds nothing in 50"),
            (None, Some(b)) => assert!(
                b >= 45,
                "brute force reaches at {b}, the plan found nothing"
            ),
        }
    }
    println!(
        "interception vs brute force: {n} cases, {same} equal, {off_by_one} off by one, worst {worst}"
    );
    assert!(n > 300);
    // Measured: 345 of 352 equal, the rest one cycle apart.
    assert!(same * 100 >= n * 95, "{same} of {n} equal");
    assert!(worst <= 1, "worst {worst}");
}

/// The brute force, at a given cycle only.
fn reaches_at(sp: &ServerParams, t0: &PlayerTypeTraits, c: &Case, t: u32, reach: f64) -> bool {
    (0..=4.min(t)).any(|k| {
        [false, true]
            .iter()
            .any(|&back| (0..=t - k).any(|d| reaches(sp, t0, c, t, k, d, back, reach)))
    })
}
