//! rcssserver 19's motion, dash, turn, kick and stamina models as pure functions.
//!
//! Every formula names its source in rcssserver (`player.cpp`, `leg.cpp`,
//! `object.cpp`); the embedded server's `server/src/sim` implements the same ones. The
//! parameters are passed in: nothing here is global. Noise (`player_rand`,
//! `ball_rand`, `kick_rand`) is not modelled: these are the expected effects.
//! `slowness_on_top_for_*_team` (default 1) is not modelled either.

use bridge::params::{PlayerTypeTraits, ServerParams};

use super::geom::ClampF;
use super::geom::{Vec2, dir_deg, norm_deg, polar};

/// What one `(dash power dir)` does (rcssserver 19 `Player::dash` + `Leg::dash` +
/// `Player::applyDashEffect`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DashEffect {
    /// The acceleration added to the player (before the `player_accel_max` cap).
    pub accel: Vec2,
    /// Stamina taken (the new stamina is `max(0, stamina - used)`).
    pub stamina_used: f64,
    /// The body rotation an exhausted player's unequal legs cause (degrees; 0 normally).
    pub rotation: f64,
}

/// The direction-dependent dash rate (rcssserver 19 `leg.cpp`): 1 straight ahead,
/// `side_dash_rate` at 90 degrees, `back_dash_rate` straight back, linear in between.
pub fn dash_dir_rate(sp: &ServerParams, dir: f64) -> f64 {
    let a = dir.abs();
    let rate = if a > 90.0 {
        sp.back_dash_rate - (sp.back_dash_rate - sp.side_dash_rate) * (1.0 - (a - 90.0) / 90.0)
    } else {
        sp.side_dash_rate + (1.0 - sp.side_dash_rate) * (1.0 - a / 90.0)
    };
    rate.clamp(0.0, 1.0)
}

/// The dash direction the server uses: clamped to `[min_dash_angle, max_dash_angle]` and
/// rounded to `dash_angle_step` (ties to even, as C's `rint`).
pub fn dash_dir_used(sp: &ServerParams, dir: f64) -> f64 {
    let lo = sp.min_dash_angle.min(sp.max_dash_angle);
    let hi = sp.max_dash_angle.max(sp.min_dash_angle);
    let d = if dir.is_finite() {
        dir.clampf(lo, hi)
    } else {
        0.0
    };
    if sp.dash_angle_step >= 1e-10 {
        sp.dash_angle_step * (d / sp.dash_angle_step).round_ties_even()
    } else {
        d
    }
}

/// The effect of `(dash power dir)` for a player with `effort` and `stamina`, facing
/// `body` (degrees).
///
/// rcssserver 19: the power is clamped to `[min_dash_power, max_dash_power]`; each of the
/// two legs asks for half the stamina (`power/2`, `-power` for a back dash); when
/// `stamina + extra_stamina` cannot pay, 19.0.0 splits what is available as
/// `left = c*l/(l+r)`, `right = c*r/(left+r)`; each leg accelerates by
/// `|effort * 2*consumed * dir_rate * dash_power_rate|` towards `body + dir` (+180
/// backwards), the player gets the mean and turns by `(left_x - right_x) / (2 size)`.
pub fn dash_effect(
    sp: &ServerParams,
    t: &PlayerTypeTraits,
    effort: f64,
    stamina: f64,
    power: f64,
    dir: f64,
    body: f64,
) -> DashEffect {
    let lo = sp.min_dash_power.min(sp.max_dash_power);
    let hi = sp.max_dash_power.max(sp.min_dash_power);
    let power = if power.is_finite() {
        power.clampf(lo, hi)
    } else {
        0.0
    };
    let used_dir = dash_dir_used(sp, dir);
    let back = power < 0.0;
    let need = if back { -2.0 * power } else { power };
    let half = 0.5 * need;
    let available = (stamina + t.extra_stamina).max(0.0);
    let (lc, rc) = if need > available {
        let lc = available * half / (half + half);
        let rc = available * half / (lc + half);
        (
            if lc.is_finite() { lc } else { 0.0 },
            if rc.is_finite() { rc } else { 0.0 },
        )
    } else {
        (half, half)
    };
    let raw = if dir.is_finite() { dir } else { 0.0 };
    let rate = dash_dir_rate(sp, raw);
    let adir = if back { used_dir + 180.0 } else { used_dir };
    let leg = |c: f64| {
        let actual = if back { -c } else { c * 2.0 };
        polar(
            (effort * actual * rate * t.dash_power_rate).abs(),
            body + adir,
        )
    };
    let la = leg(lc);
    let ra = leg(rc);
    let accel = (la + ra) * 0.5;
    let rot_rad = {
        let b = body.to_radians();
        let (s, c) = b.sin_cos();
        let lbx = la.x * c + la.y * s;
        let rbx = ra.x * c + ra.y * s;
        (lbx - rbx) / (t.player_size * 2.0)
    };
    DashEffect {
        accel: if accel.x.is_finite() && accel.y.is_finite() {
            accel
        } else {
            Vec2::zeros()
        },
        stamina_used: lc + rc,
        rotation: if rot_rad.is_finite() {
            rot_rad.to_degrees()
        } else {
            0.0
        },
    }
}

/// The forward acceleration of a full `(dash power 0)` with enough stamina:
/// `effort * power * dash_power_rate` (the common case of [`dash_effect`]).
#[inline]
pub fn dash_accel_forward(t: &PlayerTypeTraits, effort: f64, power: f64) -> f64 {
    effort * power * t.dash_power_rate
}

/// One player step (rcssserver `MPObject::_inc` without noise): the acceleration is
/// capped at `player_accel_max`, the speed at the type's `player_speed_max`, then
/// `pos += vel; vel *= player_decay`. Returns the new `(pos, vel)`.
pub fn player_step(
    sp: &ServerParams,
    t: &PlayerTypeTraits,
    pos: Vec2,
    vel: Vec2,
    accel: Vec2,
) -> (Vec2, Vec2) {
    let mut v = vel;
    if accel.x != 0.0 || accel.y != 0.0 {
        let mut a = accel;
        let n = a.norm();
        if n > sp.player_accel_max {
            a *= sp.player_accel_max / n;
        }
        v += a;
        let s = v.norm();
        if s > t.player_speed_max {
            v *= t.player_speed_max / s;
        }
    }
    (pos + v, v * t.player_decay)
}

/// One ball step (`MPObject::_inc`): the acceleration (a kick) is capped at
/// `ball_accel_max` and the speed at `ball_speed_max` only when there is one, then
/// `pos += vel; vel *= ball_decay`.
pub fn ball_step(sp: &ServerParams, pos: Vec2, vel: Vec2, accel: Vec2) -> (Vec2, Vec2) {
    let mut v = vel;
    if accel.x != 0.0 || accel.y != 0.0 {
        let mut a = accel;
        let n = a.norm();
        if n > sp.ball_accel_max {
            a *= sp.ball_accel_max / n;
        }
        v += a;
        let s = v.norm();
        if s > sp.ball_speed_max {
            v *= sp.ball_speed_max / s;
        }
    }
    (pos + v, v * sp.ball_decay)
}

/// The distance a ball starting at speed `v0` covers in `n` cycles:
/// `v0 * (1 - decay^n) / (1 - decay)`.
pub fn ball_travel(sp: &ServerParams, v0: f64, n: u32) -> f64 {
    let q = sp.ball_decay;
    if (1.0 - q).abs() < 1e-12 {
        return v0 * f64::from(n);
    }
    v0 * (1.0 - q.powi(n.min(10_000) as i32)) / (1.0 - q)
}

/// How close opponents come to stopping a ball sent from `from` along the unit vector
/// `dir` at speed `v0`: the ball is stepped by rcssserver's model (`pos += vel;
/// vel *= ball_decay`) until it has gone `len` metres or `max_cycles` cycles, and an
/// opponent `(position, reach)` covers `reach + speed * (n - 1)` metres by cycle `n` (one
/// cycle to react). Returns the smallest distance-minus-cover over the path (positive:
/// nobody gets there in time; infinite without opponents) and the distance the ball
/// went. Stepping stops early once the margin is at or below `stop_at`, for callers
/// that only need to know whether the path is safe.
#[allow(clippy::too_many_arguments)]
pub fn ball_path_margin(
    sp: &ServerParams,
    from: Vec2,
    dir: Vec2,
    v0: f64,
    len: f64,
    max_cycles: u32,
    speed: f64,
    opponents: &[(Vec2, f64)],
    stop_at: f64,
) -> (f64, f64) {
    let (mut pos, mut v, mut travelled, mut n) = (from, v0, 0.0, 0u32);
    let mut margin = f64::INFINITY;
    while travelled < len && n < max_cycles && margin > stop_at {
        n += 1;
        pos += dir * v;
        travelled += v;
        v *= sp.ball_decay;
        let run = speed * f64::from(n.saturating_sub(1));
        for (o, reach) in opponents {
            margin = margin.min((*o - pos).norm() - (reach + run));
        }
    }
    (margin, travelled)
}

/// The first speed that brings the ball over `dist` with `arrival` speed left: from
/// `dist = (v0 - v_n) / (1 - decay)`, `v0 = arrival + dist * (1 - decay)`.
pub fn ball_first_speed_for(sp: &ServerParams, dist: f64, arrival: f64) -> f64 {
    arrival.max(0.0) + dist.max(0.0) * (1.0 - sp.ball_decay)
}

/// Cycles for a ball at speed `v0` to cover `dist`, if it ever does.
pub fn ball_cycles_to_travel(sp: &ServerParams, v0: f64, dist: f64) -> Option<u32> {
    if dist <= 0.0 {
        return Some(0);
    }
    let q = sp.ball_decay;
    if v0 <= 0.0 || !(0.0..1.0).contains(&q) {
        return None;
    }
    let r = 1.0 - dist * (1.0 - q) / v0;
    if r <= 0.0 {
        return None;
    }
    let n = (r.ln() / q.ln()).ceil();
    (n.is_finite() && n < 10_000.0).then_some(n.max(0.0) as u32)
}

/// The body turn a `(turn moment)` gives at `speed` (rcssserver `Player::turn`):
/// `moment / (1 + inertia_moment * speed)`, the moment clamped to
/// `[minmoment, maxmoment]`.
pub fn turn_angle(sp: &ServerParams, t: &PlayerTypeTraits, moment: f64, speed: f64) -> f64 {
    let m = if moment.is_finite() {
        moment.clampf(sp.minmoment, sp.maxmoment)
    } else {
        sp.minmoment
    };
    m / (1.0 + t.inertia_moment * speed.max(0.0))
}

/// The largest turn in one cycle at `speed`.
pub fn max_turn(sp: &ServerParams, t: &PlayerTypeTraits, speed: f64) -> f64 {
    sp.maxmoment / (1.0 + t.inertia_moment * speed.max(0.0))
}

/// The moment that turns by `angle` at `speed`, clamped to the legal range.
pub fn turn_moment_for(sp: &ServerParams, t: &PlayerTypeTraits, angle: f64, speed: f64) -> f64 {
    (norm_deg(angle) * (1.0 + t.inertia_moment * speed.max(0.0))).clampf(sp.minmoment, sp.maxmoment)
}

/// The effective kick power rate for the ball at `ball_rel` (ball minus player) and a
/// body facing `body` (rcssserver `Player::kick`):
/// `kick_power_rate * (1 - 0.25 * dir_diff / 180 - 0.25 * dist_diff / kickable_margin)`,
/// `dir_diff` the ball's angle off the body, `dist_diff` the gap between the surfaces.
/// Multiplied by the power it is the acceleration the ball gets. 0 when out of reach.
pub fn kick_rate(sp: &ServerParams, t: &PlayerTypeTraits, ball_rel: Vec2, body: f64) -> f64 {
    let d = ball_rel.norm();
    if d > t.player_size + sp.ball_size + t.kickable_margin {
        return 0.0;
    }
    let dir_diff = norm_deg(dir_deg(ball_rel) - body).abs();
    let dist_diff = (d - t.player_size - sp.ball_size).max(0.0);
    let r =
        t.kick_power_rate * (1.0 - 0.25 * dir_diff / 180.0 - 0.25 * dist_diff / t.kickable_margin);
    r.max(0.0)
}

/// The ball acceleration of `(kick power dir)`: `power * kick_rate` towards
/// `body + dir` (power clamped to `[minpower, maxpower]`, dir to the moment range).
pub fn kick_accel(
    sp: &ServerParams,
    t: &PlayerTypeTraits,
    ball_rel: Vec2,
    body: f64,
    power: f64,
    dir: f64,
) -> Vec2 {
    let p = if power.is_finite() {
        power.clampf(sp.minpower, sp.maxpower)
    } else {
        sp.minpower
    };
    let d = if dir.is_finite() {
        dir.clampf(sp.minmoment, sp.maxmoment)
    } else {
        sp.minmoment
    };
    polar(p * kick_rate(sp, t, ball_rel, body), body + d)
}

/// A player's stamina state (what `Player::updateStamina` changes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaminaModel {
    pub stamina: f64,
    pub effort: f64,
    pub recovery: f64,
    pub capacity: f64,
}

/// One cycle of `Player::updateStamina`: recovery falls below
/// `recover_dec_thr * stamina_max`, effort falls below `effort_dec_thr * stamina_max`
/// and rises above `effort_inc_thr * stamina_max`; stamina grows by
/// `recovery * stamina_inc_max`, paid from the capacity.
pub fn stamina_step(sp: &ServerParams, t: &PlayerTypeTraits, m: &mut StaminaModel) {
    if m.stamina <= sp.recover_dec_thr * sp.stamina_max {
        if m.recovery > sp.recover_min {
            m.recovery -= sp.recover_dec;
        }
        if m.recovery < sp.recover_min {
            m.recovery = sp.recover_min;
        }
    }
    if m.stamina <= sp.effort_dec_thr * sp.stamina_max {
        if m.effort > t.effort_min {
            m.effort -= sp.effort_dec;
        }
        if m.effort < t.effort_min {
            m.effort = t.effort_min;
        }
    }
    if m.stamina >= sp.effort_inc_thr * sp.stamina_max && m.effort < t.effort_max {
        m.effort = (m.effort + sp.effort_inc).min(t.effort_max);
    }
    let mut inc = (m.recovery * t.stamina_inc_max).min(sp.stamina_max - m.stamina);
    if sp.stamina_capacity >= 0.0 && inc > m.capacity {
        inc = m.capacity;
    }
    m.stamina = (m.stamina + inc).min(sp.stamina_max);
    if sp.stamina_capacity >= 0.0 {
        m.capacity = (m.capacity - inc).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geom::v2;

    fn sp() -> ServerParams {
        ServerParams::default()
    }
    fn t0() -> PlayerTypeTraits {
        PlayerTypeTraits::default()
    }

    #[test]
    fn dash_forward_and_sideways() {
        let e = dash_effect(&sp(), &t0(), 1.0, 8000.0, 100.0, 0.0, 0.0);
        assert!((e.accel - v2(0.6, 0.0)).norm() < 1e-12);
        assert_eq!(e.stamina_used, 100.0);
        assert_eq!(e.rotation, 0.0);
        let s = dash_effect(&sp(), &t0(), 1.0, 8000.0, 100.0, 90.0, 0.0);
        assert!((s.accel - v2(0.0, 0.6 * 0.4)).norm() < 1e-12);
        let b = dash_effect(&sp(), &t0(), 1.0, 8000.0, 100.0, 180.0, 0.0);
        assert!((b.accel - v2(-0.6 * 0.7, 0.0)).norm() < 1e-9);
        // min_dash_power is 0 in rcssserver 19: a negative power does nothing.
        let n = dash_effect(&sp(), &t0(), 1.0, 8000.0, -100.0, 0.0, 0.0);
        assert_eq!(n.accel, Vec2::zeros());
        assert_eq!(n.stamina_used, 0.0);
    }

    #[test]
    fn exhausted_dash_turns() {
        // 30 stamina + 50 extra cannot pay 100: the legs get 40 and 80*50/90.
        let e = dash_effect(&sp(), &t0(), 1.0, 30.0, 100.0, 0.0, 0.0);
        let expect = 40.0 + 80.0 * 50.0 / 90.0;
        assert!((e.stamina_used - expect).abs() < 1e-9);
        assert!(e.rotation < 0.0);
    }

    #[test]
    fn player_reaches_terminal_speed() {
        let (mut p, mut v) = (Vec2::zeros(), Vec2::zeros());
        for _ in 0..20 {
            (p, v) = player_step(&sp(), &t0(), p, v, v2(0.6, 0.0));
        }
        // vel before decay converges to 1.0 (0.6/(1-0.4)), after decay 0.4.
        assert!((v.x - 0.4).abs() < 1e-6);
        assert!(p.x > 18.0);
    }

    #[test]
    fn ball_path_margin_against_reach_and_run() {
        let s = sp();
        let (from, dir) = (v2(0.0, 0.0), v2(1.0, 0.0));
        // Nobody: an infinite margin, and the ball covers the whole length.
        let (m, went) = ball_path_margin(&s, from, dir, 2.0, 10.0, 60, 1.0, &[], 0.0);
        assert!(m.is_infinite() && went >= 10.0, "{m} {went}");
        // Someone 3 m beside the 5 m point: after 3 cycles the ball is at 5.64 m
        // (2 + 1.88 + 1.7672) and that opponent covers 1 + 2 = 3 m, so it gets there.
        let opp = [(v2(5.64, 3.0), 1.0)];
        let (m, _) = ball_path_margin(&s, from, dir, 2.0, 10.0, 60, 1.0, &opp, f64::NEG_INFINITY);
        assert!(m < 0.0, "{m}");
        // Far from the path: positive.
        let far = [(v2(5.0, 30.0), 1.0)];
        assert!(ball_path_margin(&s, from, dir, 2.0, 10.0, 60, 1.0, &far, 0.0).0 > 0.0);
        // Stopping at the first cut (cycle 1: 0.5 m from the ball, reach 1 m): the ball
        // went less far than without stopping.
        let near = [(v2(2.0, 0.5), 1.0)];
        let (_, stopped) = ball_path_margin(&s, from, dir, 2.0, 10.0, 60, 1.0, &near, 0.0);
        let (_, full) =
            ball_path_margin(&s, from, dir, 2.0, 10.0, 60, 1.0, &near, f64::NEG_INFINITY);
        assert!(stopped < full, "{stopped} {full}");
    }

    #[test]
    fn kick_rate_by_position() {
        let s = sp();
        let t = t0();
        // Touching, straight ahead: the full rate.
        let r = kick_rate(&s, &t, v2(0.385, 0.0), 0.0);
        assert!((r - 0.027).abs() < 1e-12);
        // At the edge, behind: 1 - 0.25 - 0.25.
        let r = kick_rate(&s, &t, v2(-1.085, 0.0), 0.0);
        assert!((r - 0.027 * 0.5).abs() < 1e-9);
        assert_eq!(kick_rate(&s, &t, v2(1.2, 0.0), 0.0), 0.0);
    }

    #[test]
    fn ball_series() {
        let s = sp();
        let v0 = ball_first_speed_for(&s, 20.0, 1.0);
        assert!((v0 - (1.0 + 20.0 * 0.06)).abs() < 1e-12);
        let n = ball_cycles_to_travel(&s, v0, 20.0).unwrap();
        let d = ball_travel(&s, v0, n);
        assert!(d >= 20.0 - 1e-9 && ball_travel(&s, v0, n - 1) < 20.0);
        assert_eq!(ball_cycles_to_travel(&s, 0.5, 20.0), None);
        let (p, v) = ball_step(&s, Vec2::zeros(), v2(1.0, 0.0), v2(5.0, 0.0));
        assert!((p.x - 3.0).abs() < 1e-12 && (v.x - 3.0 * 0.94).abs() < 1e-12);
    }

    #[test]
    fn turn_inertia() {
        let s = sp();
        let t = t0();
        assert!((turn_angle(&s, &t, 180.0, 0.2) - 90.0).abs() < 1e-12);
        assert!((turn_moment_for(&s, &t, 45.0, 0.2) - 90.0).abs() < 1e-12);
        assert_eq!(turn_moment_for(&s, &t, 170.0, 1.0), 180.0);
    }

    #[test]
    fn stamina_recovers() {
        let s = sp();
        let t = t0();
        let mut m = StaminaModel {
            stamina: 7000.0,
            effort: 1.0,
            recovery: 1.0,
            capacity: 130600.0,
        };
        stamina_step(&s, &t, &mut m);
        assert_eq!(m.stamina, 7045.0);
        m.stamina = 2000.0;
        stamina_step(&s, &t, &mut m);
        assert!((m.recovery - 0.998).abs() < 1e-12);
        assert!((m.effort - 0.995).abs() < 1e-12);
    }
}
