//! The learned ball interception: L1's h1 (Stone and Veloso, *Layered Learning*,
//! section on L1) as a skill beside the analytic [`super::intercept`].
//!
//! h1 maps F1 = {BallDist_t, BallAng_t, BallDist_t-1} to TurnAng, the angle relative to
//! the ball's direction to turn to before running at full speed. F1 is read from my own
//! world state ([`f1`]): the believed ball distance now and at the decisions 2 and 3
//! cycles ago (250 ms back, [`learn::l1::dist_250ms_ago`]), and the ball's direction
//! relative to my body.
//!
//! As in the paper's training and test, the heading is chosen once, when the
//! interception starts ([`LearnedIntercept::heading`]), and then run
//! ([`RunHeading`]): one turn, then dashes. h1 was trained on a defender standing
//! and facing the shot, so asking it again while running would feed it features it
//! never saw; the caller keeps the heading (the player's [`crate::agent::Agent`] does,
//! and the training scenario's defender).

use std::sync::Arc;

use learn::l1::{Features, Interception, dist_250ms_ago};
use learn::layer::{FeatureExtractor, Hypothesis};

use crate::world::geom::{dir_deg, norm_deg};
use crate::world::{BodyCommand, WorldState, motion};

use super::body::{StaminaPolicy, dash_power_for_stamina};
use super::{Outcome, Skill};

/// F1 from my world state; `None` until the ball has been known at this decision and
/// the ones 2 and 3 cycles ago.
pub fn f1(w: &WorldState) -> Option<Features> {
    let b = w.ball()?;
    let two = w.ball_dist_ago(2)?;
    let three = w.ball_dist_ago(3)?;
    let me = w.me();
    Some(Features {
        ball_dist: b.dist,
        ball_ang: norm_deg(dir_deg(b.pos.value - me.pos) - me.body),
        ball_dist_prev: dist_250ms_ago(two, three),
    })
}

/// F1 as the layer's feature extractor over the world state.
#[derive(Debug, Clone, Copy, Default)]
pub struct F1;

impl FeatureExtractor<WorldState> for F1 {
    fn features(&self, w: &WorldState) -> Option<Vec<f64>> {
        f1(w).map(|f| f.to_array().to_vec())
    }
}

/// h1, shared by the skill's users.
pub type H1 = Arc<Hypothesis<Interception>>;

/// The learned interception's choice of heading.
#[derive(Debug, Clone)]
pub struct LearnedIntercept {
    pub h1: H1,
}

impl LearnedIntercept {
    pub fn new(h1: H1) -> LearnedIntercept {
        LearnedIntercept { h1 }
    }

    /// h1's TurnAng for these features.
    pub fn turn_ang(&self, f: &Features) -> f64 {
        self.h1.output(&f.to_array())
    }

    /// The global heading to run on: the ball's direction plus h1's TurnAng; `None`
    /// without F1.
    pub fn heading(&self, w: &WorldState) -> Option<f64> {
        let f = f1(w)?;
        Some(heading_for(w, self.turn_ang(&f)))
    }
}

/// The global heading at `turn_ang` from the ball's direction.
pub fn heading_for(w: &WorldState, turn_ang: f64) -> f64 {
    let me = w.me();
    let ball_dir = w
        .ball()
        .map(|b| dir_deg(b.pos.value - me.pos))
        .unwrap_or(me.body);
    norm_deg(ball_dir + turn_ang)
}

/// Run on a fixed heading: turn to it (with inertia: rcssserver's
/// `moment / (1 + inertia_moment * speed)`), then dash along it; `Done` once the ball
/// is kickable. The paper's L1 action after TurnAng is chosen.
///
/// The dash is at full power while the ball is far; near it, the power is the one that
/// puts me closest, along the heading, to where the ball will be next cycle. The ball
/// and I close at 3 m a cycle, more than the kickable area's width (2.17 m), so a
/// full-power run through its path would let it pass between two cycles (rcssserver
/// only sees the ball at cycle ends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunHeading {
    /// Global degrees.
    pub heading: f64,
    /// Turn only when the body is further off than this (default 5 degrees: what one
    /// dash loses to it is under 0.4%).
    pub tolerance: f64,
}

impl RunHeading {
    pub fn new(heading: f64) -> RunHeading {
        RunHeading {
            heading,
            tolerance: 5.0,
        }
    }
}

/// Within this distance of the ball's next position the run ends with
/// [`final_dash`] (metres: about what one cycle of closing speed covers).
const FINAL_APPROACH: f64 = 3.0;

/// The dashes [`final_dash`] chooses from: every direction rcssserver 19 allows
/// (`dash_angle_step`, 15 degrees here) at four powers.
fn final_dash_choices(max_power: f64) -> impl Iterator<Item = (f64, f64)> {
    (0..24).flat_map(move |k| {
        let dir = -180.0 + 15.0 * f64::from(k);
        [0.25, 0.5, 0.75, 1.0].map(|share| (share * max_power, dir))
    })
}

/// The last cycles of the run: the dash (any direction rcssserver 19 allows, every 15
/// degrees, and power) that makes the ball kickable at the end of this cycle, or, when
/// none does, the one after which some dash makes it kickable the cycle after (the
/// nearest approach over the two cycles when neither can). The body stays on h1's
/// heading. A straight run only reaches balls that pass within the kickable area of
/// its line; and the ball, coming at 2 to 3 m a cycle, can cross the kickable area
/// (2.17 m wide) between two cycle ends: rcssserver only looks at cycle ends, so the
/// nearest position this cycle can leave me where the ball jumps over me the next.
fn final_dash(w: &WorldState, ball_next: crate::world::Vec2) -> BodyCommand {
    let me = w.me();
    let sp = &w.params().server;
    let reach = me.kickable_area(w.params());
    let ball_after = w.ball_future(2).map(|(p, _)| p);
    // Where a dash leaves me and my velocity after it (rcssserver's player step).
    let step = |pos: crate::world::Vec2, vel: crate::world::Vec2, power: f64, dir: f64| {
        let e = motion::dash_effect(sp, &me.ptype, me.effort, me.stamina, power, dir, me.body);
        motion::player_step(sp, &me.ptype, pos, vel, e.accel)
    };
    let mut best: Option<(BodyCommand, (u8, f64))> = None;
    for (power, dir) in final_dash_choices(sp.max_dash_power) {
        let (p1, v1) = step(me.pos, me.vel, power, dir);
        let d1 = (ball_next - p1).norm();
        // Lexicographic: kickable now, then kickable the cycle after, then nearest.
        let score = if d1 <= reach {
            (0, d1)
        } else if let Some(b2) = ball_after {
            let d2 = final_dash_choices(sp.max_dash_power)
                .chain(std::iter::once((0.0, 0.0)))
                .map(|(p2, dir2)| (b2 - step(p1, v1, p2, dir2).0).norm())
                .fold(f64::INFINITY, f64::min);
            if d2 <= reach {
                (1, d1)
            } else {
                (2, d1.min(d2))
            }
        } else {
            (2, d1)
        };
        if best.as_ref().is_none_or(|(_, s)| score < *s) {
            best = Some((BodyCommand::Dash { power, dir }, score));
        }
    }
    best.map_or(
        BodyCommand::Dash {
            power: 0.0,
            dir: 0.0,
        },
        |(c, _)| c,
    )
}

impl Skill for RunHeading {
    fn execute(&self, w: &WorldState) -> Outcome {
        let me = w.me();
        if me.kickable {
            return Outcome::Done;
        }
        let params = w.params();
        let sp = &params.server;
        let off = norm_deg(self.heading - me.body);
        if off.abs() > self.tolerance {
            let moment = motion::turn_moment_for(sp, &me.ptype, off, me.vel.norm());
            return Outcome::act(BodyCommand::Turn { moment });
        }
        let Some((ball_next, _)) = w.ball_future(1) else {
            let power = dash_power_for_stamina(
                me,
                params,
                sp.max_dash_power,
                StaminaPolicy::urgent(params),
            );
            return Outcome::act(BodyCommand::Dash { power, dir: 0.0 });
        };
        let drift = me.pos + me.vel;
        if (ball_next - drift).norm() <= FINAL_APPROACH {
            return Outcome::act(final_dash(w, ball_next));
        }
        let u = crate::world::geom::polar(1.0, me.body);
        let along = (ball_next - drift).dot(&u);
        let per_power = me.effort * me.ptype.dash_power_rate;
        let wanted = if per_power > 0.0 {
            (along / per_power).clamp(0.0, sp.max_dash_power)
        } else {
            sp.max_dash_power
        };
        let power = dash_power_for_stamina(me, params, wanted, StaminaPolicy::urgent(params));
        Outcome::act(BodyCommand::Dash { power, dir: 0.0 })
    }
}
