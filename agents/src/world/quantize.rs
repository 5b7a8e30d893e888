//! Inverting rcssserver's distance quantization.
//!
//! rcssserver (`visualsenderplayer.cpp`, `QuantizeObservation`; the classic
//! `calcQuantDist`) reports a distance `d` as
//! `Quantize(exp(Quantize(log(d + EPS), qstep)), 0.1)` with `qstep` = `quantize_step`
//! (0.1) for the ball and players and `quantize_step_l` (0.01) for flags and goals;
//! `Quantize(v, q) = rint(v / q) * q`. So a reported value stands for an interval of true
//! distances: the union of the log-cells `[exp((k-1/2) q), exp((k+1/2) q)]` whose centre
//! rounds to the reported value. Directions are rounded to whole degrees
//! (`Rad2IDegRound`), so a direction stands for +-0.5 degree.
//!
//! (v19's focus point blends in the quantization error of the distance from the focus
//! point, `actual - ((f - q(f)) + (actual - q(actual)))/2`; with the focus on the viewer
//! (no `change_focus`, lockerroom's players never send one) it is the classic formula.
//! With a focus elsewhere the error stays within the same bound, so the interval is
//! still a fair description.)

/// rcssserver's `EPS` (utility.h), added before the log.
pub const EPS: f64 = 1.0e-10;

/// The standard deviation of a quantity uniform over an interval of `width`.
#[inline]
pub fn uniform_sigma(width: f64) -> f64 {
    width / 12f64.sqrt()
}

/// The interval of true distances that rcssserver reports as `observed` with the log
/// step `qstep`. For any finite input it returns `lo <= hi`, both >= 0.
pub fn dist_interval(observed: f64, qstep: f64) -> (f64, f64) {
    if !observed.is_finite() || observed < 0.0 {
        return (0.0, 0.0);
    }
    if !(qstep.is_finite() && qstep > 0.0) {
        // No log quantization: only the 0.1 rounding.
        return ((observed - 0.05).max(0.0), observed + 0.05);
    }
    let tol = 1e-9;
    let upper = observed + 0.05;
    let lower = observed - 0.05;
    let k_hi = ((upper + tol).ln() / qstep).floor();
    let k_lo = if lower - tol <= 0.0 {
        f64::NEG_INFINITY
    } else {
        ((lower - tol).ln() / qstep).ceil()
    };
    let k_hi = k_hi.min(2e4);
    let (lo, hi) = if k_lo > k_hi {
        // No log-cell centre rounds to the value (not a quantized see, e.g. after
        // `gaussian_see`): take the cell around the value itself.
        let k = ((observed + EPS).ln() / qstep).round();
        (((k - 0.5) * qstep).exp(), ((k + 0.5) * qstep).exp())
    } else {
        let lo = if k_lo.is_finite() {
            ((k_lo - 0.5) * qstep).exp()
        } else {
            0.0
        };
        (lo, ((k_hi + 0.5) * qstep).exp())
    };
    let lo = (lo - EPS).max(0.0);
    let hi = (hi - EPS).max(lo);
    (lo, hi)
}

/// The distance estimate (interval midpoint) and its standard deviation.
pub fn dist_estimate(observed: f64, qstep: f64) -> (f64, f64) {
    let (lo, hi) = dist_interval(observed, qstep);
    ((lo + hi) * 0.5, uniform_sigma(hi - lo).max(1e-3))
}

/// The distance estimate with v19's focus blending: rcssserver 19 reports
/// `actual - ((f - q(f)) + (actual - q(actual))) / 2`, rounded to 0.1, with `f` the
/// object's distance from the focus point (`change_focus`; the viewer itself by
/// default, which gives the classic formula). Both errors are zero-mean and bounded by
/// half a log step, so the estimate is the value itself, with their combined spread.
/// `focus_dist` is `f`; `None` (or a focus on the viewer) is the classic case.
pub fn dist_estimate_focus(observed: f64, qstep: f64, focus_dist: Option<f64>) -> (f64, f64) {
    match focus_dist {
        None => dist_estimate(observed, qstep),
        Some(f) => {
            let o = observed.max(0.0);
            let f = f.max(0.0);
            let sa = o * qstep / 12f64.sqrt();
            let sf = f * qstep / 12f64.sqrt();
            let s = ((sa * sa + sf * sf) / 4.0 + uniform_sigma(0.1).powi(2)).sqrt();
            (o, s.max(1e-3))
        }
    }
}

/// rcssserver's quantization itself (for tests and simulations).
pub fn quantize_dist(d: f64, qstep: f64) -> f64 {
    let q = (((d + EPS).ln() / qstep).round_ties_even() * qstep).exp();
    (q / 0.1).round_ties_even() * 0.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_contains_every_distance_that_maps_to_it() {
        for qstep in [0.1, 0.01] {
            let mut d = 0.01;
            while d < 130.0 {
                let o = quantize_dist(d, qstep);
                let (lo, hi) = dist_interval(o, qstep);
                assert!(
                    lo <= d + 1e-9 && d <= hi + 1e-9,
                    "d {d} o {o} q {qstep}: [{lo}, {hi}]"
                );
                // Not absurdly wide: within 0.1 + 2 log steps.
                assert!(
                    hi - lo <= 0.1 + 2.0 * qstep * hi + 1e-9,
                    "d {d} [{lo},{hi}]"
                );
                d *= 1.0037;
            }
        }
    }

    #[test]
    fn focus_blending_widens_the_spread() {
        let (d, s) = dist_estimate_focus(4.0, 0.1, Some(40.0));
        assert_eq!(d, 4.0);
        assert!(s > 0.5, "{s}");
        assert_eq!(dist_estimate_focus(4.0, 0.1, None), dist_estimate(4.0, 0.1));
    }

    #[test]
    fn weird_values_do_not_panic() {
        assert_eq!(dist_interval(f64::NAN, 0.1), (0.0, 0.0));
        assert_eq!(dist_interval(-3.0, 0.1), (0.0, 0.0));
        let (lo, hi) = dist_interval(1e300, 0.01);
        assert!(lo <= hi);
        let (lo, hi) = dist_interval(43.7412, 0.01);
        assert!(lo < 43.7412 && hi > 43.7412);
        let (m, s) = dist_estimate(0.0, 0.1);
        assert!(m >= 0.0 && s > 0.0);
    }
}
