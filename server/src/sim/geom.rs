//! Plane vectors, areas and angles with rcssserver's exact conventions
//! (rcssserver `object.h` `PVector`/`RArea`/`CArea`, `utility.h`).
//!
//! The operations are written in the same order as rcssserver's so that results agree to
//! the last bit where the C++ does plain IEEE double arithmetic (glibc's `sin`/`cos`/
//! `atan2` are what Rust's `f64` methods call on Linux as well).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// rcssserver `EPS` (`utility.h`).
pub const EPS: f64 = 1.0e-10;

/// `TWO_PI` (`utility.h`).
pub const TWO_PI: f64 = 2.0 * PI;

/// `DEG2RAD` (`utility.h`): `M_PI / 180`.
pub const DEG2RAD: f64 = PI / 180.0;

/// `RAD2DEG` (`utility.h`): `180 / M_PI`.
pub const RAD2DEG: f64 = 180.0 / PI;

/// A point, velocity or acceleration on the field (rcssserver's `PVector`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    #[inline]
    pub const fn new(x: f64, y: f64) -> Vec2 {
        Vec2 { x, y }
    }

    /// `PVector::fromPolar(r, ang)`.
    #[inline]
    pub fn polar(r: f64, ang: f64) -> Vec2 {
        Vec2::new(r * ang.cos(), r * ang.sin())
    }

    #[inline]
    pub fn r2(self) -> f64 {
        self.x * self.x + self.y * self.y
    }

    #[inline]
    pub fn r(self) -> f64 {
        (self.x * self.x + self.y * self.y).sqrt()
    }

    /// `PVector::th`: `atan2(y, x)`, 0 for the zero vector.
    #[inline]
    pub fn th(self) -> f64 {
        if self.x == 0.0 && self.y == 0.0 {
            0.0
        } else {
            self.y.atan2(self.x)
        }
    }

    /// `PVector::normalize(l)`: scale to length `l` (`*this *= l / max(r, EPS)`).
    #[inline]
    pub fn normalized(self, l: f64) -> Vec2 {
        self * (l / self.r().max(EPS))
    }

    /// `PVector::rotate(ang)` (a rotation matrix, as rcssserver 19's `object.h`).
    #[inline]
    pub fn rotated(self, ang: f64) -> Vec2 {
        let c = ang.cos();
        let s = ang.sin();
        Vec2::new(self.x * c - self.y * s, self.x * s + self.y * c)
    }

    #[inline]
    pub fn dist2(self, o: Vec2) -> f64 {
        (self - o).r2()
    }

    #[inline]
    pub fn dist(self, o: Vec2) -> f64 {
        (self - o).r()
    }

    /// `PVector::between(begin, end)` (object.cpp): inside the axis-aligned box spanned
    /// by `begin` and `end`.
    pub fn between(self, begin: Vec2, end: Vec2) -> bool {
        if begin.x > end.x {
            return self.between(end, begin);
        }
        if begin.x <= self.x && self.x <= end.x {
            if begin.y < end.y {
                begin.y <= self.y && self.y <= end.y
            } else {
                begin.y >= self.y && self.y >= end.y
            }
        } else {
            false
        }
    }

    /// Both coordinates finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl std::ops::Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl std::ops::Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl std::ops::Neg for Vec2 {
    type Output = Vec2;
    #[inline]
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

impl std::ops::Mul<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, a: f64) -> Vec2 {
        Vec2::new(self.x * a, self.y * a)
    }
}

impl std::ops::Div<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn div(self, a: f64) -> Vec2 {
        Vec2::new(self.x / a, self.y / a)
    }
}

impl std::ops::AddAssign for Vec2 {
    #[inline]
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl std::ops::SubAssign for Vec2 {
    #[inline]
    fn sub_assign(&mut self, o: Vec2) {
        self.x -= o.x;
        self.y -= o.y;
    }
}

impl std::ops::MulAssign<f64> for Vec2 {
    #[inline]
    fn mul_assign(&mut self, a: f64) {
        self.x *= a;
        self.y *= a;
    }
}

/// `normalize_angle` (utility.h): into `[-pi, pi]`.
#[inline]
pub fn normalize_angle(mut ang: f64) -> f64 {
    if ang.abs() > TWO_PI {
        ang %= TWO_PI;
    }
    if ang < -PI {
        ang += TWO_PI;
    }
    if ang > PI {
        ang -= TWO_PI;
    }
    ang
}

/// `Deg2Rad` (utility.h).
#[inline]
pub fn deg2rad(a: f64) -> f64 {
    a * DEG2RAD
}

/// `Rad2Deg` (utility.h).
#[inline]
pub fn rad2deg(a: f64) -> f64 {
    a * RAD2DEG
}

/// C's `rint` with the default rounding mode (to nearest, ties to even).
#[inline]
pub fn rint(x: f64) -> f64 {
    x.round_ties_even()
}

/// `rcss::bound(low, value, high)` = `min(max(low, value), high)` (utility.h). A NaN
/// `value` comes out as `low` (std::max(low, NaN) is `low` in C++).
#[inline]
pub fn bound(low: f64, value: f64, high: f64) -> f64 {
    // std::max(a, b) returns a unless a < b; std::min(a, b) returns a unless b < a.
    let m = if low < value { value } else { low };
    if high < m { high } else { m }
}

/// An axis-aligned rectangle (rcssserver `RArea`); `top` is the smaller y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RArea {
    pub left: f64,
    pub right: f64,
    pub top: f64,
    pub bottom: f64,
}

impl RArea {
    /// `RArea(center, size)`.
    pub fn centered(center: Vec2, size: Vec2) -> RArea {
        RArea {
            left: center.x - size.x * 0.5,
            right: center.x + size.x * 0.5,
            top: center.y - size.y * 0.5,
            bottom: center.y + size.y * 0.5,
        }
    }

    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.left && p.x <= self.right && p.y >= self.top && p.y <= self.bottom
    }

    /// `RArea::nearestHEdge`.
    pub fn nearest_h_edge(&self, p: Vec2) -> Vec2 {
        Vec2::new(
            p.x.max(self.left).min(self.right),
            if (p.y - self.top).abs() < (p.y - self.bottom).abs() {
                self.top
            } else {
                self.bottom
            },
        )
    }

    /// `RArea::nearestVEdge`.
    pub fn nearest_v_edge(&self, p: Vec2) -> Vec2 {
        Vec2::new(
            if (p.x - self.left).abs() < (p.x - self.right).abs() {
                self.left
            } else {
                self.right
            },
            p.y.max(self.top).min(self.bottom),
        )
    }

    /// `RArea::nearestEdge`.
    pub fn nearest_edge(&self, p: Vec2) -> Vec2 {
        if (p.x - self.left).abs().min((p.x - self.right).abs())
            < (p.y - self.top).abs().min((p.y - self.bottom).abs())
        {
            self.nearest_v_edge(p)
        } else {
            self.nearest_h_edge(p)
        }
    }
}

/// A circle (rcssserver `CArea`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CArea {
    pub center: Vec2,
    pub radius: f64,
}

impl CArea {
    pub fn new(center: Vec2, radius: f64) -> CArea {
        CArea { center, radius }
    }

    pub fn contains(&self, p: Vec2) -> bool {
        self.center.dist(p) <= self.radius
    }

    /// `CArea::nearestEdge`.
    pub fn nearest_edge(&self, p: Vec2) -> Vec2 {
        let mut dif = p - self.center;
        if dif.x == 0.0 && dif.y == 0.0 {
            dif = Vec2::new(EPS, EPS);
        }
        self.center + dif.normalized(self.radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalize_angle_wraps_into_pi() {
        assert!((normalize_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((normalize_angle(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!((normalize_angle(7.0 * PI) - PI).abs() < 1e-9);
        assert_eq!(normalize_angle(0.5), 0.5);
    }

    #[test]
    fn bound_follows_std_min_max() {
        assert_eq!(bound(-100.0, 1e3, 100.0), 100.0);
        assert_eq!(bound(-100.0, -1e3, 100.0), -100.0);
        assert_eq!(bound(-100.0, f64::NAN, 100.0), -100.0);
        assert_eq!(bound(0.0, 5.0, 100.0), 5.0);
    }

    #[test]
    fn area_edges() {
        let a = RArea::centered(Vec2::ZERO, Vec2::new(10.0, 4.0));
        assert!(a.contains(Vec2::new(5.0, 2.0)));
        assert!(!a.contains(Vec2::new(5.1, 0.0)));
        assert_eq!(a.nearest_edge(Vec2::new(4.0, 0.5)), Vec2::new(5.0, 0.5));
        let c = CArea::new(Vec2::new(1.0, 1.0), 2.0);
        let e = c.nearest_edge(Vec2::new(1.5, 1.0));
        assert!((e.x - 3.0).abs() < 1e-12 && (e.y - 1.0).abs() < 1e-12);
    }
}
