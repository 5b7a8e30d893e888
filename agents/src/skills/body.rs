//! Moving the body: turn to a point or an angle, go to a point, and the dash power a
//! stamina policy allows.

use crate::world::geom::ClampF;
use crate::world::geom::{Vec2, dir_deg, norm_deg, polar};
use crate::world::motion::{self, dash_dir_rate, dash_dir_used};
use crate::world::params::Params;
use crate::world::{BodyCommand, SelfState, WorldState};

use super::Outcome;

/// How much stamina a dash may spend.
///
/// rcssserver (`Player::updateStamina`): below `recover_dec_thr * stamina_max` recovery
/// drops for good (for the half), below `effort_dec_thr * stamina_max` effort drops
/// (dashes get weaker). A dash of power `p` costs `p` stamina, and `recovery *
/// stamina_inc_max` comes back each cycle, so keeping stamina above a reserve means
/// dashing at most `stamina + recovery * stamina_inc_max - reserve`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaminaPolicy {
    /// Stamina to keep after the dash and the cycle's recovery.
    pub reserve: f64,
}

impl StaminaPolicy {
    /// Keep stamina above `recover_dec_thr * stamina_max + 300` (recovery never drops).
    pub fn normal(p: &Params) -> StaminaPolicy {
        StaminaPolicy {
            reserve: p.recover_threshold() + 300.0,
        }
    }
    /// Keep the effort threshold (for winning the ball): below it rcssserver takes
    /// `effort_dec` off the effort every cycle, and gives it back only above
    /// `effort_inc_thr * stamina_max`, which a player who keeps running never reaches
    /// again. Measured: forwards at effort 0.43 by the end of a half.
    pub fn urgent(p: &Params) -> StaminaPolicy {
        StaminaPolicy {
            reserve: p.effort_threshold() + 100.0,
        }
    }
    /// Spend everything.
    pub fn none() -> StaminaPolicy {
        StaminaPolicy { reserve: 0.0 }
    }
}

/// The dash power a move that can wait (positioning) may use. rcssserver 19 refills
/// stamina only out of the half's `stamina_capacity` (`Player::updateStamina`): over a
/// half a player can spend about `stamina_capacity + stamina_max`, some 45 a cycle on
/// average with the defaults, where a full dash costs 100. A team that runs at full
/// power to every new spot empties it two thirds through the half and then crawls
/// (measured: midfielders at capacity 0 by cycle 2950). So positioning paces itself to
/// what is left: half again the budget a cycle for the rest of the half, at least 20.
/// Without a capacity (negative) it is not limited.
pub fn paced_power(w: &WorldState) -> f64 {
    let me = w.me();
    let params = w.params();
    let sp = &params.server;
    if sp.stamina_capacity < 0.0 || !me.capacity.is_finite() || sp.half_time <= 0 {
        return sp.max_dash_power;
    }
    // rcssserver's half_time is in seconds of 10 cycles.
    let half = f64::from(sp.half_time) * 10.0;
    let into = f64::from(w.time()) % half;
    let left = (half - into).max(50.0);
    let budget = (me.capacity + me.stamina - params.recover_threshold()) / left;
    (budget * 1.5).clampf(20.0, sp.max_dash_power)
}

/// The dash power (0..=`max_dash_power`) closest to `wanted` that keeps stamina above
/// the policy's reserve after this cycle's recovery.
pub fn dash_power_for_stamina(
    me: &SelfState,
    params: &Params,
    wanted: f64,
    policy: StaminaPolicy,
) -> f64 {
    let sp = &params.server;
    let wanted = if wanted.is_finite() { wanted } else { 0.0 };
    let inc = me.recovery * me.ptype.stamina_inc_max;
    let afford = me.stamina + inc - policy.reserve;
    wanted
        .min(afford)
        .clampf(sp.min_dash_power.max(0.0), sp.max_dash_power)
}

/// Turn the body to a point or to an absolute direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnTo {
    pub target: TurnTarget,
    /// Done within this many degrees (default 1; for a point, at least the angle of
    /// 0.3 m at its distance).
    pub tolerance: f64,
}

/// What to face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TurnTarget {
    Point(Vec2),
    Angle(f64),
}

impl TurnTo {
    pub fn point(p: Vec2) -> TurnTo {
        TurnTo {
            target: TurnTarget::Point(p),
            tolerance: 1.0,
        }
    }
    pub fn angle(deg: f64) -> TurnTo {
        TurnTo {
            target: TurnTarget::Angle(deg),
            tolerance: 1.0,
        }
    }
    pub fn tolerance(mut self, deg: f64) -> TurnTo {
        self.tolerance = deg.max(0.0);
        self
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        let me = w.me();
        let sp = &w.params().server;
        // The body turns now; the player drifts by its velocity meanwhile.
        let next = me.pos + me.vel;
        let (want, tol) = match self.target {
            TurnTarget::Angle(a) => (a, self.tolerance),
            TurnTarget::Point(p) => {
                let d = (p - next).norm();
                let t = if d > 1e-6 {
                    self.tolerance.max((0.3 / d).min(1.0).asin().to_degrees())
                } else {
                    180.0
                };
                (dir_deg(p - next), t)
            }
        };
        let diff = norm_deg(want - me.body);
        if diff.abs() <= tol {
            return Outcome::Done;
        }
        let speed = me.vel.norm();
        let moment = motion::turn_moment_for(sp, &me.ptype, diff, speed);
        let turned = motion::turn_angle(sp, &me.ptype, moment, speed);
        let body = BodyCommand::Turn { moment };
        if (diff - turned).abs() <= tol {
            Outcome::last(body)
        } else {
            Outcome::act(body)
        }
    }
}

/// Go to a point: turn when the direction is off by more than the angle tolerance,
/// else dash (with rcssserver 19's dash direction for the small remaining angle), with
/// the power that lands on the point rather than past it, within the stamina policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoTo {
    pub target: Vec2,
    /// Arrived within this distance (default 0.5 m).
    pub tolerance: f64,
    /// Dash power cap (default `max_dash_power`).
    pub max_power: Option<f64>,
    /// Stamina policy (default [`StaminaPolicy::normal`]).
    pub stamina: Option<StaminaPolicy>,
    /// Turn when the target is off by more (default: `asin(tolerance / dist)`, at least
    /// 10 degrees; within it the dash direction absorbs the angle).
    pub angle_tolerance: Option<f64>,
    /// Dash backwards (dir 180, `back_dash_rate`) to a point close behind.
    pub allow_back: bool,
}

impl GoTo {
    pub fn new(target: Vec2) -> GoTo {
        GoTo {
            target,
            tolerance: 0.5,
            max_power: None,
            stamina: None,
            angle_tolerance: None,
            allow_back: false,
        }
    }
    pub fn tolerance(mut self, m: f64) -> GoTo {
        self.tolerance = m.max(0.01);
        self
    }
    pub fn max_power(mut self, p: f64) -> GoTo {
        self.max_power = Some(p);
        self
    }
    pub fn stamina(mut self, s: StaminaPolicy) -> GoTo {
        self.stamina = Some(s);
        self
    }
    pub fn angle_tolerance(mut self, deg: f64) -> GoTo {
        self.angle_tolerance = Some(deg);
        self
    }
    pub fn allow_back(mut self, yes: bool) -> GoTo {
        self.allow_back = yes;
        self
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        let me = w.me();
        let params = w.params();
        let sp = &params.server;
        if !(self.target.x.is_finite() && self.target.y.is_finite()) {
            return Outcome::Unable(super::Unable::Unreachable);
        }
        let dist_now = (self.target - me.pos).norm();
        if dist_now <= self.tolerance {
            return Outcome::Done;
        }
        // Where the player would be next cycle without dashing.
        let next = me.pos + me.vel;
        let rel = self.target - next;
        let dist = rel.norm();
        if dist <= self.tolerance {
            // Drifting there anyway: no dash needed (a dash of 0 keeps the cycle's
            // body command explicit).
            return Outcome::last(BodyCommand::Dash {
                power: 0.0,
                dir: 0.0,
            });
        }
        let ang_tol = self.angle_tolerance.unwrap_or_else(|| {
            (self.tolerance / dist)
                .min(1.0)
                .asin()
                .to_degrees()
                .max(10.0)
        });
        let diff = norm_deg(dir_deg(rel) - me.body);
        let back = self.allow_back && diff.abs() > 180.0 - ang_tol && dist < 5.0;
        if diff.abs() > ang_tol && !back {
            let moment = motion::turn_moment_for(sp, &me.ptype, diff, me.vel.norm());
            return Outcome::act(BodyCommand::Turn { moment });
        }
        let dir = dash_dir_used(sp, diff);
        let rate = dash_dir_rate(sp, dir);
        let u = polar(1.0, me.body + dir);
        // Land on the point: the step is vel + accel along u.
        let need = (rel.dot(&u)).max(0.0);
        let per_power = me.effort * me.ptype.dash_power_rate * rate;
        let land = if per_power > 0.0 {
            need / per_power
        } else {
            sp.max_dash_power
        };
        let cap = self.max_power.unwrap_or(sp.max_dash_power);
        let policy = self
            .stamina
            .unwrap_or_else(|| StaminaPolicy::normal(params));
        let power = dash_power_for_stamina(me, params, land.min(cap), policy);
        let body = BodyCommand::Dash { power, dir };
        let after = w.predict_self_after(&body);
        if (self.target - after.pos).norm() <= self.tolerance {
            Outcome::last(body)
        } else {
            Outcome::act(body)
        }
    }
}
