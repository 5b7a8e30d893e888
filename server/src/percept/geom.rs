//! Vectors and angles with rcssserver's conventions (`utility.h`, `vector.h`).
//!
//! Angles are radians inside, as in rcssserver; directions sent to clients are whole
//! degrees rounded with `rint` (`Rad2IDegRound`).

use std::f64::consts::PI;

/// A point or velocity on the field (rcssserver's `PVector`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    pub const fn new(x: f64, y: f64) -> Vec2 {
        Vec2 { x, y }
    }
    /// `PVector::fromPolar`
    pub fn polar(r: f64, th: f64) -> Vec2 {
        Vec2::new(r * th.cos(), r * th.sin())
    }
    pub fn minus(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
    pub fn plus(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
    pub fn r(self) -> f64 {
        (self.x * self.x + self.y * self.y).sqrt()
    }
    pub fn r2(self) -> f64 {
        self.x * self.x + self.y * self.y
    }
    /// `PVector::th`: `atan2(y, x)`, 0 for the zero vector.
    pub fn th(self) -> f64 {
        if self.x == 0.0 && self.y == 0.0 {
            0.0
        } else {
            self.y.atan2(self.x)
        }
    }
    pub fn dist(self, o: Vec2) -> f64 {
        self.minus(o).r()
    }
    pub fn dist2(self, o: Vec2) -> f64 {
        self.minus(o).r2()
    }
}

/// `rint` with the default rounding mode: to nearest, ties to even.
#[inline]
pub fn rint(x: f64) -> f64 {
    x.round_ties_even()
}

/// rcssserver `Quantize(v, q)` = `rint(v / q) * q` (`utility.h`).
#[inline]
pub fn quantize(v: f64, q: f64) -> f64 {
    rint(v / q) * q
}

/// rcssserver `normalize_angle`: into [-pi, pi].
#[inline]
pub fn normalize_angle(mut a: f64) -> f64 {
    if !a.is_finite() {
        return 0.0;
    }
    if a.abs() > 4.0 * PI {
        a %= 2.0 * PI;
    }
    while a > PI {
        a -= 2.0 * PI;
    }
    while a < -PI {
        a += 2.0 * PI;
    }
    a
}

/// rcssserver `Rad2IDeg`: degrees cut toward zero to an int (sense_body's head
/// angle and speed direction, bodysender.cpp; `(turn_neck -15.6)` reads back -15).
#[inline]
pub fn rad2ideg(rad: f64) -> i32 {
    (rad * 180.0 / PI) as i32
}

/// rcssserver `Rad2IDegRound`: `rint(rad * 180 / M_PI)` as an int.
#[inline]
pub fn rad2ideg_round(rad: f64) -> i32 {
    rint(rad * 180.0 / PI) as i32
}

/// `Deg2Rad`
#[inline]
pub fn deg2rad(d: f64) -> f64 {
    d * PI / 180.0
}

/// `Rad2Deg`
#[inline]
pub fn rad2deg(r: f64) -> f64 {
    r * 180.0 / PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rint_rounds_half_to_even_like_c() {
        assert_eq!(rint(0.5), 0.0);
        assert_eq!(rint(1.5), 2.0);
        assert_eq!(rint(-2.5), -2.0);
        assert!(rint(-0.3).is_sign_negative());
        assert_eq!(quantize(10.04, 0.1), 10.0);
        assert_eq!(rad2ideg_round(deg2rad(44.5)), 44);
        assert_eq!(rad2ideg_round(deg2rad(45.5000001)), 46);
    }

    #[test]
    fn normalize_keeps_the_closed_range() {
        assert_eq!(normalize_angle(3.0 * PI), PI);
        assert!((normalize_angle(-3.5 * PI) - 0.5 * PI).abs() < 1e-12);
        assert_eq!(normalize_angle(f64::NAN), 0.0);
        assert!(normalize_angle(1e300).abs() <= PI);
    }
}
