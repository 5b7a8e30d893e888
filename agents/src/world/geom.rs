//! Vectors, angles and the field, in rcssserver's conventions.
//!
//! Positions are `nalgebra::Vector2<f64>` in rcssserver's absolute frame; angles are
//! degrees in (-180, 180] (rcssserver's command and percept unit), converted to radians
//! only for trigonometry.

use bridge::field::{
    PENALTY_AREA_HALF_WIDTH, PENALTY_AREA_LENGTH, PITCH_HALF_LENGTH, PITCH_HALF_WIDTH,
};
use bridge::params::ServerParams;

/// A point or velocity on the field (metres, metres per cycle).
pub type Vec2 = nalgebra::Vector2<f64>;

/// `Vec2::new` as a free function (shorter in formulas).
#[inline]
pub fn v2(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// `clamp` that never panics: with `lo > hi` (bad parameters from a server) it gives
/// `hi`; NaN gives `lo`.
pub trait ClampF {
    fn clampf(self, lo: f64, hi: f64) -> f64;
}

impl ClampF for f64 {
    #[inline]
    fn clampf(self, lo: f64, hi: f64) -> f64 {
        self.max(lo).min(hi)
    }
}

/// Normalize degrees into (-180, 180]. Non-finite input gives 0 (never panics, never
/// loops).
#[inline]
pub fn norm_deg(a: f64) -> f64 {
    if !a.is_finite() {
        return 0.0;
    }
    let mut r = a % 360.0;
    if r > 180.0 {
        r -= 360.0;
    } else if r <= -180.0 {
        r += 360.0;
    }
    r
}

/// The direction of `v` in degrees (`atan2`), 0 for the zero vector (rcssserver's
/// `PVector::th`).
#[inline]
pub fn dir_deg(v: Vec2) -> f64 {
    if v.x == 0.0 && v.y == 0.0 {
        0.0
    } else {
        v.y.atan2(v.x).to_degrees()
    }
}

/// A vector of length `r` towards `deg`.
#[inline]
pub fn polar(r: f64, deg: f64) -> Vec2 {
    let (s, c) = deg.to_radians().sin_cos();
    Vec2::new(r * c, r * s)
}

/// `v` rotated by `deg`.
#[inline]
pub fn rotate(v: Vec2, deg: f64) -> Vec2 {
    let (s, c) = deg.to_radians().sin_cos();
    Vec2::new(v.x * c - v.y * s, v.x * s + v.y * c)
}

/// The absolute difference of two directions, in [0, 180].
#[inline]
pub fn angle_diff(a: f64, b: f64) -> f64 {
    norm_deg(a - b).abs()
}

/// All components finite.
#[inline]
pub fn finite(v: Vec2) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

/// Distance from `p` to the segment `a`-`b`.
pub fn dist_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    if l2 <= 0.0 {
        return (p - a).norm();
    }
    let t = ((p - a).dot(&ab) / l2).clamp(0.0, 1.0);
    (a + ab * t - p).norm()
}

/// The pitch geometry (rcssserver `field.cpp`, `ServerParam` constants), absolute frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// `PITCH_LENGTH / 2` = 52.5 m.
    pub half_length: f64,
    /// `PITCH_WIDTH / 2` = 34 m.
    pub half_width: f64,
    /// `goal_width / 2` (default 7.01 m).
    pub goal_half_width: f64,
    /// `PENALTY_AREA_LENGTH` = 16.5 m.
    pub penalty_length: f64,
    /// `PENALTY_AREA_WIDTH / 2` = 20.16 m.
    pub penalty_half_width: f64,
    /// `GOAL_AREA_LENGTH` = 5.5 m.
    pub goal_area_length: f64,
    /// `GOAL_AREA_WIDTH / 2` = 9.16 m.
    pub goal_area_half_width: f64,
}

impl Field {
    pub fn new(sp: &ServerParams) -> Field {
        let gw = if sp.goal_width.is_finite() && sp.goal_width > 0.0 {
            sp.goal_width
        } else {
            14.02
        };
        Field {
            half_length: PITCH_HALF_LENGTH,
            half_width: PITCH_HALF_WIDTH,
            goal_half_width: gw / 2.0,
            penalty_length: PENALTY_AREA_LENGTH,
            penalty_half_width: PENALTY_AREA_HALF_WIDTH,
            goal_area_length: 5.5,
            goal_area_half_width: 9.16,
        }
    }

    /// Inside the touch and goal lines.
    pub fn in_pitch(&self, p: Vec2) -> bool {
        p.x.abs() <= self.half_length && p.y.abs() <= self.half_width
    }

    /// `p` moved inside the pitch, `margin` metres from the lines.
    pub fn clamp_to_pitch(&self, p: Vec2, margin: f64) -> Vec2 {
        let hx = (self.half_length - margin).max(0.0);
        let hy = (self.half_width - margin).max(0.0);
        v2(p.x.clamp(-hx, hx), p.y.clamp(-hy, hy))
    }

    /// The left (`sign` = -1) or right (`sign` = +1) goal centre.
    pub fn goal(&self, sign: f64) -> Vec2 {
        v2(sign * self.half_length, 0.0)
    }

    /// Inside the penalty area in front of the goal at `x = sign * half_length`.
    pub fn in_penalty_area(&self, sign: f64, p: Vec2) -> bool {
        let gx = sign * self.half_length;
        let depth = (gx - p.x) * sign;
        (0.0..=self.penalty_length).contains(&depth) && p.y.abs() <= self.penalty_half_width
    }
}

impl Default for Field {
    fn default() -> Self {
        Field::new(&ServerParams::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_normalize_and_rotate() {
        assert_eq!(norm_deg(190.0), -170.0);
        assert_eq!(norm_deg(-180.0), 180.0);
        assert_eq!(norm_deg(540.0), 180.0);
        assert_eq!(norm_deg(f64::NAN), 0.0);
        assert!((dir_deg(v2(0.0, 1.0)) - 90.0).abs() < 1e-12);
        let r = rotate(v2(1.0, 0.0), 90.0);
        assert!((r - v2(0.0, 1.0)).norm() < 1e-12);
        assert!((angle_diff(170.0, -170.0) - 20.0).abs() < 1e-12);
    }

    #[test]
    fn penalty_areas() {
        let f = Field::default();
        assert!(f.in_penalty_area(-1.0, v2(-50.0, 10.0)));
        assert!(!f.in_penalty_area(-1.0, v2(-30.0, 0.0)));
        assert!(f.in_penalty_area(1.0, v2(40.0, -20.0)));
        assert!(!f.in_penalty_area(1.0, v2(40.0, -21.0)));
        assert!((dist_to_segment(v2(0.0, 1.0), v2(-1.0, 0.0), v2(1.0, 0.0)) - 1.0).abs() < 1e-12);
    }
}
