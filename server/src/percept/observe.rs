//! rcssserver 19's observation models (`visualsenderplayer.cpp`: `QuantizeObservation`
//! and `GaussianObservation`), used for every distance and change value of a `see`.

use super::geom::{Vec2, quantize};
use super::rng::Rng;

/// rcssserver's `EPS` (`utility.h`), added before taking a log.
pub const EPS: f64 = 1.0e-10;

/// rcssserver's direction quantization step for `dir_chg` (0.1 degree).
pub const DIR_QSTEP: f64 = 0.1;

/// Which model a player's sees use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Model {
    /// The default: log-quantized distances, blended with the focus distance.
    Quantize {
        /// `quantize_step` (movable objects), 0.1 by default.
        dist_qstep: f64,
        /// `quantize_step_l` (landmarks), 0.01 by default.
        land_qstep: f64,
    },
    /// After `(gaussian_see)`: unquantized distances with normal noise whose standard
    /// deviation is `dist * rate + focus_dist * focus_rate` (the player type's
    /// `dist_noise_rate`, `focus_dist_noise_rate`, `land_dist_noise_rate`,
    /// `land_focus_dist_noise_rate`).
    Gaussian {
        dist_rate: f64,
        focus_rate: f64,
        land_dist_rate: f64,
        land_focus_rate: f64,
    },
}

/// `log`-quantize with step `qstep`: `exp(Quantize(log(d + EPS), qstep))`.
#[inline]
fn log_quant(d: f64, qstep: f64) -> f64 {
    quantize((d + EPS).ln(), qstep).exp()
}

/// `QuantizeObservation::calcDistImpl`: the observed distance blends the quantization
/// error of the actual distance and of the distance from the focus point, then rounds
/// to 0.1. With the focus point on the viewer this is rcssserver's classic
/// `calcQuantDist` (`Quantize(exp(Quantize(log(d + EPS), q)), 0.1)`).
pub fn quant_dist(actual: f64, focus: f64, qstep: f64) -> f64 {
    let q = log_quant(actual, qstep);
    let qf = log_quant(focus, qstep);
    let observed = (actual - ((focus - qf) + (actual - q)) / 2.0).max(0.0);
    quantize(observed, 0.1)
}

/// `calcLineDist`: `Quantize(exp(Quantize(log(|p2l / cos(a)| + EPS), q)), 0.1)`.
pub fn line_dist(sight_2_line_ang: f64, player_2_line: f64, qstep: f64) -> f64 {
    quantize(
        log_quant((player_2_line / sight_2_line_ang.cos()).abs(), qstep),
        0.1,
    )
}

impl Model {
    /// The distance of a movable object (ball, player).
    pub fn dist(&self, actual: f64, focus: f64, rng: &mut Rng) -> f64 {
        match *self {
            Model::Quantize { dist_qstep, .. } => quant_dist(actual, focus, dist_qstep),
            Model::Gaussian {
                dist_rate,
                focus_rate,
                ..
            } => rng
                .normal(actual, actual * dist_rate + focus * focus_rate)
                .max(0.0),
        }
    }

    /// The distance of a landmark (flag, goal).
    pub fn dist_landmark(&self, actual: f64, focus: f64, rng: &mut Rng) -> f64 {
        match *self {
            Model::Quantize { land_qstep, .. } => quant_dist(actual, focus, land_qstep),
            Model::Gaussian {
                land_dist_rate,
                land_focus_rate,
                ..
            } => rng
                .normal(actual, actual * land_dist_rate + focus * land_focus_rate)
                .max(0.0),
        }
    }

    /// `calcVel`: (dist_chg, dir_chg) of an object with velocity `obj_vel` at
    /// `obj_pos`, seen from `self_pos` moving with `self_vel`.
    pub fn vel(
        &self,
        obj_vel: Vec2,
        obj_pos: Vec2,
        self_pos: Vec2,
        self_vel: Vec2,
        actual: f64,
        noisy: f64,
    ) -> (f64, f64) {
        if actual == 0.0 {
            return (0.0, 0.0);
        }
        let v = obj_vel.minus(self_vel);
        let d = obj_pos.minus(self_pos);
        let e = Vec2::new(d.x / actual, d.y / actual);
        let dist_chg = v.x * e.x + v.y * e.y;
        let mut dir_chg = v.y * e.x - v.x * e.y;
        dir_chg /= actual;
        dir_chg *= 180.0 / std::f64::consts::PI;
        let dir_chg = if dir_chg == 0.0 {
            0.0
        } else {
            quantize(dir_chg, DIR_QSTEP)
        };
        let dist_chg = match self {
            Model::Quantize { .. } => noisy * quantize(dist_chg / actual, 0.02),
            Model::Gaussian { .. } => quantize(dist_chg * (noisy / actual), 0.01),
        };
        (dist_chg, dir_chg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn focus_on_self_is_the_classic_quantization() {
        // `(f c) 10 0` from (-10, 0) in p19_single.player.txt.
        assert_eq!(quant_dist(10.0, 10.0, 0.01), 10.0);
        // `(f r t) 70.8` from (-10, 0): sqrt(62.5^2 + 34^2) = 71.149...
        let d = (62.5f64 * 62.5 + 34.0 * 34.0).sqrt();
        assert_eq!(quant_dist(d, d, 0.01), 70.8);
        let m = Model::Quantize {
            dist_qstep: 0.1,
            land_qstep: 0.01,
        };
        assert_eq!(
            m.vel(Vec2::ZERO, Vec2::ZERO, Vec2::ZERO, Vec2::ZERO, 0.0, 0.0),
            (0.0, 0.0)
        );
    }

    #[test]
    fn gaussian_is_unquantized_and_non_negative() {
        let m = Model::Gaussian {
            dist_rate: 0.0125,
            focus_rate: 0.0125,
            land_dist_rate: 0.00125,
            land_focus_rate: 0.00125,
        };
        let mut rng = Rng::new(1);
        let d = m.dist_landmark(30.0, 30.0, &mut rng);
        assert!(d > 0.0 && (d - 30.0).abs() < 1.0);
        assert_ne!(d, quantize(d, 0.1));
    }
}
