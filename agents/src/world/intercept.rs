//! The analytic ball-interception model (CMUnited-99's, in librcsc's form), shared by
//! the interception skill and the world's `fastest_to_ball` table.
//!
//! The ball is stepped with rcssserver's model (`pos += vel; vel *= ball_decay`). For
//! each future cycle `t` the player's cost to be within `reach` of the ball is counted:
//! `turns` to face the point within the angle that still reaches it (each turn at most
//! `maxmoment / (1 + inertia_moment * speed)`, the speed decaying by `player_decay`
//! while turning; the player drifts meanwhile), then `dashes` at full power along that
//! direction (rcssserver's dash: `effort * power * dash_power_rate`, capped at
//! `player_accel_max` and the type's `player_speed_max`, starting from the velocity left
//! along the direction). Optionally the player dashes backwards (`dir 180`,
//! `back_dash_rate`) instead of turning round. The first `t` with
//! `turns + dashes <= t` is the interception. rcssserver 19's sideways dashes are not
//! used by the model (they only save a turn for small angles, which the angle
//! tolerance already covers).

use bridge::params::{PlayerTypeTraits, ServerParams};

use super::geom::{Vec2, dir_deg, norm_deg, polar};
use super::motion::{dash_dir_rate, max_turn};

/// What the model needs to know of a player.
#[derive(Debug, Clone, Copy)]
pub struct Mover<'a> {
    pub pos: Vec2,
    pub vel: Vec2,
    /// Body direction (degrees); `None` if unknown (then one turn is charged whenever
    /// the point is not straight ahead... which is unknown: always one turn).
    pub body: Option<f64>,
    pub ptype: &'a PlayerTypeTraits,
    pub effort: f64,
    /// Stamina (with the type's `extra_stamina` it limits the dash power); `None`:
    /// assume full power.
    pub stamina: Option<f64>,
}

/// How the interception is counted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterceptConfig {
    /// Centre-to-centre distance at which the ball counts as reached (the kickable
    /// area minus a safety margin; the catchable length for a goalie).
    pub reach: f64,
    /// Give up after this many cycles.
    pub max_cycles: u32,
    /// Consider dashing backwards without turning.
    pub allow_back_dash: bool,
    /// Dash power used by the model (`max_dash_power` normally).
    pub dash_power: f64,
}

impl InterceptConfig {
    /// Kickable area minus `margin`, 50 cycles, back dashes allowed, full power.
    pub fn kickable(sp: &ServerParams, t: &PlayerTypeTraits, margin: f64) -> InterceptConfig {
        InterceptConfig {
            reach: (t.player_size + sp.ball_size + t.kickable_margin - margin).max(0.1),
            max_cycles: 50,
            allow_back_dash: true,
            dash_power: sp.max_dash_power,
        }
    }
}

/// How a player reaches a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachPlan {
    pub turns: u32,
    pub dashes: u32,
    /// Dash backwards (dir 180) rather than forwards.
    pub back: bool,
    /// The direction the body must face (degrees) to dash towards the point.
    pub face: f64,
}

impl ReachPlan {
    pub fn cycles(&self) -> u32 {
        self.turns + self.dashes
    }
}

/// An interception.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interception {
    /// Cycles until the ball is within reach (0: now).
    pub cycles: u32,
    /// The ball's position then.
    pub point: Vec2,
    /// The ball's velocity then.
    pub ball_vel: Vec2,
    pub plan: ReachPlan,
}

/// The fewest dashes (at most `max`) that cover `need` metres along a line, from the
/// speed `v0` along it, with the acceleration `accel` per dash (exact rcssserver steps
/// along the line: accel capped at `player_accel_max`, speed at `player_speed_max`).
fn dashes_needed(
    sp: &ServerParams,
    t: &PlayerTypeTraits,
    accel: f64,
    v0: f64,
    need: f64,
    max: u32,
) -> Option<u32> {
    if need <= 0.0 {
        return Some(0);
    }
    let a = accel.min(sp.player_accel_max);
    let mut v = v0;
    let mut d = 0.0;
    for k in 1..=max {
        v += a;
        if v.abs() > t.player_speed_max {
            v = t.player_speed_max.copysign(v);
        }
        d += v;
        v *= t.player_decay;
        if d >= need {
            return Some(k);
        }
    }
    None
}

/// The distance a player drifts in `n` cycles without accelerating:
/// `vel * (1 - decay^n) / (1 - decay)`.
fn drift(t: &PlayerTypeTraits, vel: Vec2, n: u32) -> Vec2 {
    let d = t.player_decay;
    if (1.0 - d).abs() < 1e-9 {
        return vel * f64::from(n);
    }
    vel * ((1.0 - d.powi(n.min(200) as i32)) / (1.0 - d))
}

/// Turns needed to bring `diff` (degrees) within `tol`, starting at `speed`.
fn turns_needed(sp: &ServerParams, t: &PlayerTypeTraits, diff: f64, tol: f64, speed: f64) -> u32 {
    let mut rest = diff.abs() - tol;
    let mut s = speed;
    let mut n = 0;
    while rest > 0.0 && n < 8 {
        rest -= max_turn(sp, t, s);
        s *= t.player_decay;
        n += 1;
    }
    n
}

/// The dash power the mover can afford (stamina + `extra_stamina` limits it).
fn power(m: &Mover<'_>, cfg: &InterceptConfig) -> f64 {
    let p = cfg.dash_power.max(0.0);
    match m.stamina {
        Some(s) => p.min((s + m.ptype.extra_stamina).max(0.0)),
        None => p,
    }
}

/// The angle within which a straight dash still passes within `reach` of a point at
/// `dist`.
fn angle_tolerance(dist: f64, reach: f64) -> f64 {
    if dist <= reach {
        return 180.0;
    }
    let r = (reach * 0.85).max(0.05);
    (r / dist).min(1.0).asin().to_degrees()
}

/// Cycles for `m` to get within `cfg.reach` of `target`, with at most `limit` cycles.
fn reach_with(
    sp: &ServerParams,
    m: &Mover<'_>,
    target: Vec2,
    cfg: &InterceptConfig,
    limit: u32,
) -> Option<ReachPlan> {
    let t = m.ptype;
    let speed = m.vel.norm();
    let pw = power(m, cfg);
    let mut best: Option<ReachPlan> = None;
    let to_target = target - (m.pos + drift(t, m.vel, limit.min(3)));
    let dist_now = (target - (m.pos + drift(t, m.vel, limit))).norm();
    if dist_now <= cfg.reach {
        return Some(ReachPlan {
            turns: 0,
            dashes: 0,
            back: false,
            face: m.body.unwrap_or_else(|| dir_deg(to_target)),
        });
    }
    let face_fwd = dir_deg(to_target);
    let options: &[bool] = if cfg.allow_back_dash { &[false, true] } else { &[false] };
    for &back in options {
        let face = if back { norm_deg(face_fwd + 180.0) } else { face_fwd };
        let dist0 = to_target.norm();
        let tol = angle_tolerance(dist0, cfg.reach);
        let turns = match m.body {
            Some(b) => turns_needed(sp, t, norm_deg(face - b), tol, speed),
            None => 1,
        };
        if turns > limit {
            continue;
        }
        let start = m.pos + drift(t, m.vel, turns);
        let rel = target - start;
        let dist = rel.norm();
        // After the turns the body is within `tol` of the point (exactly on it when a
        // turn was made; the current body otherwise).
        let body_dir = match (m.body, turns) {
            (Some(b), 0) => b,
            _ => face,
        };
        let dash_dir = if back { norm_deg(body_dir + 180.0) } else { body_dir };
        let off = norm_deg(dir_deg(rel) - dash_dir).to_radians();
        let along = dist * off.cos();
        let perp = (dist * off.sin()).abs();
        if perp > cfg.reach {
            continue;
        }
        let need = along - (cfg.reach * cfg.reach - perp * perp).max(0.0).sqrt();
        let decayed = m.vel * t.player_decay.powi(turns.min(200) as i32);
        let v0 = decayed.dot(&polar(1.0, dash_dir));
        let rate = if back { dash_dir_rate(sp, 180.0) } else { 1.0 };
        let accel = m.effort * pw * t.dash_power_rate * rate;
        let dashes = dashes_needed(sp, t, accel, v0, need, limit - turns);
        let Some(dashes) = dashes else { continue };
        if turns + dashes > limit {
            continue;
        }
        let plan = ReachPlan {
            turns,
            dashes,
            back,
            face,
        };
        if best.is_none_or(|b| plan.cycles() < b.cycles()) {
            best = Some(plan);
        }
    }
    best
}

/// Cycles for `m` to get within `cfg.reach` of the static point `target`.
pub fn reach_point(
    sp: &ServerParams,
    m: &Mover<'_>,
    target: Vec2,
    cfg: &InterceptConfig,
) -> Option<ReachPlan> {
    reach_with(sp, m, target, cfg, cfg.max_cycles)
}

/// The earliest interception of the ball at `ball_pos` moving with `ball_vel`.
pub fn intercept(
    sp: &ServerParams,
    m: &Mover<'_>,
    ball_pos: Vec2,
    ball_vel: Vec2,
    cfg: &InterceptConfig,
) -> Option<Interception> {
    if !(ball_pos.x.is_finite() && ball_pos.y.is_finite() && ball_vel.x.is_finite() && ball_vel.y.is_finite()) {
        return None;
    }
    if (ball_pos - m.pos).norm() <= cfg.reach {
        return Some(Interception {
            cycles: 0,
            point: ball_pos,
            ball_vel,
            plan: ReachPlan {
                turns: 0,
                dashes: 0,
                back: false,
                face: m.body.unwrap_or(0.0),
            },
        });
    }
    let mut bp = ball_pos;
    let mut bv = ball_vel;
    for t in 1..=cfg.max_cycles {
        bp += bv;
        bv *= sp.ball_decay;
        if let Some(plan) = reach_with(sp, m, bp, cfg, t)
            && plan.cycles() <= t
        {
            return Some(Interception {
                cycles: t,
                point: bp,
                ball_vel: bv,
                plan,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geom::v2;

    #[test]
    fn static_ball_ahead() {
        let sp = ServerParams::default();
        let t = PlayerTypeTraits::default();
        let m = Mover {
            pos: Vec2::zeros(),
            vel: Vec2::zeros(),
            body: Some(0.0),
            ptype: &t,
            effort: 1.0,
            stamina: None,
        };
        let cfg = InterceptConfig::kickable(&sp, &t, 0.1);
        let i = intercept(&sp, &m, v2(10.0, 0.0), Vec2::zeros(), &cfg).unwrap();
        assert_eq!(i.plan.turns, 0);
        // ~1 m per cycle after the first few: 9 m in about 11 cycles.
        assert!((9..=12).contains(&i.cycles), "{}", i.cycles);
        // Behind: a turn (or a back dash) first.
        let j = intercept(&sp, &m, v2(-10.0, 0.0), Vec2::zeros(), &cfg).unwrap();
        assert!(j.cycles > i.cycles);
        let near = intercept(&sp, &m, v2(0.5, 0.0), Vec2::zeros(), &cfg).unwrap();
        assert_eq!(near.cycles, 0);
    }

    #[test]
    fn unreachable_fast_ball() {
        let sp = ServerParams::default();
        let t = PlayerTypeTraits::default();
        let m = Mover {
            pos: Vec2::zeros(),
            vel: Vec2::zeros(),
            body: Some(0.0),
            ptype: &t,
            effort: 1.0,
            stamina: None,
        };
        let cfg = InterceptConfig {
            max_cycles: 10,
            ..InterceptConfig::kickable(&sp, &t, 0.1)
        };
        assert!(intercept(&sp, &m, v2(5.0, 0.0), v2(3.0, 0.0), &cfg).is_none());
        assert!(intercept(&sp, &m, v2(f64::NAN, 0.0), v2(3.0, 0.0), &cfg).is_none());
    }
}
