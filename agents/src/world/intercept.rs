//! The analytic ball-interception model (CMUnited-99's, in librcsc's form), shared by
//! the interception skill and the world's `fastest_to_ball` table.
//!
//! The ball is stepped with rcssserver's model (`pos += vel; vel *= ball_decay`). For
//! each future cycle `t` the player's cost to be within `reach` of the ball is counted:
//! `turns` to face the point within the angle that still reaches it (each turn at most
//! `maxmoment / (1 + inertia_moment * speed)`, the speed decaying by `player_decay`
//! while turning; the player drifts meanwhile), then `dashes` at full power along that
//! direction (rcssserver's dash: `effort * power * dash_power_rate`, capped at
//! `player_accel_max` and the type's `player_speed_max`). The motion is linear in the
//! start velocity, so the player's position at `t` is exactly its drift
//! (`vel * (1 - decay^t) / (1 - decay)`) plus what the dashes add along the body; the
//! model checks, for the body as it is and for the body turned to face the point, the
//! fewest dashes that leave the player within reach at `t` (dashes first, then
//! drifting). Optionally the player dashes backwards (`dir 180`, `back_dash_rate`)
//! instead of turning round. The first such `t` is the interception. rcssserver 19's
//! sideways dashes are not used by the model.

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

/// The along-direction displacement that `j` full dashes from rest add (`x[j]`) and
/// the velocity they leave (`u[j]`, after the decay): the motion is linear in the
/// start velocity (until the speed cap), so a player's path is its drift plus these.
struct DashTable {
    x: [f64; 65],
    u: [f64; 65],
    len: usize,
}

impl DashTable {
    fn new(sp: &ServerParams, t: &PlayerTypeTraits, accel: f64, n: u32) -> DashTable {
        let len = (n as usize).min(64) + 1;
        let mut x = [0.0; 65];
        let mut u = [0.0; 65];
        let a = accel.min(sp.player_accel_max);
        let (mut v, mut d) = (0.0f64, 0.0);
        for j in 1..len {
            v = (v + a).min(t.player_speed_max);
            d += v;
            v *= t.player_decay;
            x[j] = d;
            u[j] = v;
        }
        DashTable { x, u, len }
    }

    /// The displacement at `w` cycles after `j` dashes.
    #[inline]
    fn at(&self, j: usize, w: u32, decay_sum: &[f64; 66]) -> f64 {
        self.x[j] + self.u[j] * decay_sum[(w as usize).min(65)]
    }

    /// The fewest dashes `j <= n` that leave the player within `slack` of `along` at the
    /// end of `n` cycles (dashes first, then drifting), if any. The displacement grows
    /// with `j` (every dash adds a forward step that the drift keeps), so a binary
    /// search finds the first `j` that gets far enough.
    fn dashes_for(&self, along: f64, slack: f64, n: u32, decay_sum: &[f64; 66]) -> Option<u32> {
        let n = (n as usize).min(self.len - 1);
        let far_enough = |j: usize| self.at(j, (n - j) as u32, decay_sum) >= along - slack;
        if !far_enough(n) {
            return None;
        }
        let (mut lo, mut hi) = (0usize, n);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if far_enough(mid) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        (self.at(lo, (n - lo) as u32, decay_sum) <= along + slack).then_some(lo as u32)
    }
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

/// Turns needed to turn by `diff` (degrees) starting at `speed` (each at most
/// `maxmoment / (1 + inertia_moment * speed)`, the speed decaying meanwhile).
fn turns_needed(sp: &ServerParams, t: &PlayerTypeTraits, diff: f64, speed: f64) -> u32 {
    let mut rest = diff.abs() - 1e-6;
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

/// Precomputed per mover: the dash tables forwards and backwards, the decay sums.
struct Model<'a> {
    sp: &'a ServerParams,
    m: &'a Mover<'a>,
    fwd: DashTable,
    back: Option<DashTable>,
    /// `decay_sum[w] = (1 - d^w) / (1 - d)`.
    decay_sum: [f64; 66],
    reach: f64,
}

impl<'a> Model<'a> {
    fn new(sp: &'a ServerParams, m: &'a Mover<'a>, cfg: &InterceptConfig) -> Model<'a> {
        let t = m.ptype;
        let pw = power(m, cfg);
        let a = m.effort * pw * t.dash_power_rate;
        let n = cfg.max_cycles.min(64);
        let mut decay_sum = [0.0; 66];
        for w in 1..66 {
            decay_sum[w] = decay_sum[w - 1] * t.player_decay + 1.0;
        }
        Model {
            sp,
            m,
            fwd: DashTable::new(sp, t, a, n),
            back: cfg
                .allow_back_dash
                .then(|| DashTable::new(sp, t, a * dash_dir_rate(sp, 180.0), n)),
            decay_sum,
            reach: cfg.reach,
        }
    }

    /// How the mover can be within reach of `target` exactly at cycle `t`, if it can:
    /// no turn (dashing along the body, forwards or backwards), or turning to face the
    /// point (from where its drift leaves it at `t`) and dashing straight at it.
    fn reach_at(&self, target: Vec2, t: u32) -> Option<ReachPlan> {
        let m = self.m;
        let start = m.pos + drift(m.ptype, m.vel, t);
        let rel = target - start;
        let dist = rel.norm();
        if dist <= self.reach {
            return Some(ReachPlan {
                turns: 0,
                dashes: 0,
                back: false,
                face: m.body.unwrap_or_else(|| dir_deg(rel)),
            });
        }
        // Out of reach even dashing straight at it all the way: no need to look closer.
        let most = self.fwd.x[(t as usize).min(self.fwd.len - 1)];
        if dist > most + self.reach {
            return None;
        }
        let tables = [(false, Some(&self.fwd)), (true, self.back.as_ref())];
        // Without turning.
        if let Some(b) = m.body {
            for (back, table) in tables {
                let Some(table) = table else { continue };
                let dir = if back { norm_deg(b + 180.0) } else { b };
                let u = polar(1.0, dir);
                let along = rel.dot(&u);
                let perp = (rel.x * u.y - rel.y * u.x).abs();
                if perp > self.reach || along < 0.0 {
                    continue;
                }
                let slack = (self.reach * self.reach - perp * perp).sqrt();
                if let Some(j) = table.dashes_for(along, slack, t, &self.decay_sum) {
                    return Some(ReachPlan {
                        turns: 0,
                        dashes: j,
                        back,
                        face: b,
                    });
                }
            }
        }
        // Turning to face it first.
        let speed = m.vel.norm();
        let mut best: Option<ReachPlan> = None;
        for (back, table) in tables {
            let Some(table) = table else { continue };
            let face = norm_deg(dir_deg(rel) + if back { 180.0 } else { 0.0 });
            let turns = match m.body {
                Some(b) => turns_needed(self.sp, m.ptype, norm_deg(face - b), speed),
                None => 1,
            };
            if turns > t {
                continue;
            }
            let Some(j) = table.dashes_for(dist, self.reach, t - turns, &self.decay_sum) else {
                continue;
            };
            let plan = ReachPlan {
                turns,
                dashes: j,
                back,
                face,
            };
            if best.is_none_or(|b| plan.cycles() < b.cycles()) {
                best = Some(plan);
            }
        }
        best
    }
}

/// Cycles for `m` to get within `cfg.reach` of the static point `target`.
pub fn reach_point(
    sp: &ServerParams,
    m: &Mover<'_>,
    target: Vec2,
    cfg: &InterceptConfig,
) -> Option<ReachPlan> {
    if !(target.x.is_finite() && target.y.is_finite()) {
        return None;
    }
    let model = Model::new(sp, m, cfg);
    (0..=cfg.max_cycles.min(64)).find_map(|t| model.reach_at(target, t))
}

/// The earliest interception of the ball at `ball_pos` moving with `ball_vel`.
pub fn intercept(
    sp: &ServerParams,
    m: &Mover<'_>,
    ball_pos: Vec2,
    ball_vel: Vec2,
    cfg: &InterceptConfig,
) -> Option<Interception> {
    if !(ball_pos.x.is_finite()
        && ball_pos.y.is_finite()
        && ball_vel.x.is_finite()
        && ball_vel.y.is_finite())
    {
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
    let model = Model::new(sp, m, cfg);
    let mut bp = ball_pos;
    let mut bv = ball_vel;
    for t in 1..=cfg.max_cycles.min(64) {
        bp += bv;
        bv *= sp.ball_decay;
        if let Some(plan) = model.reach_at(bp, t) {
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
