//! Self-localization from one `see`: the head direction and the position, jointly.
//!
//! The measurements, as rcssserver makes them (`visualsenderplayer.cpp`):
//! - a flag's distance, log-quantized with `quantize_step_l` and rounded to 0.1 (see
//!   [`super::quantize`]: each reported value is an interval of true distances), and its
//!   direction relative to the head, rounded to a whole degree;
//! - a line's direction: with `sight = normalize(normal - head)` (the angle between the
//!   head and the line's normal, pointing from the player to the line), rcssserver
//!   reports `sight - 90` if `sight > 0`, else `sight + 90`, rounded; so
//!   `head = normal - sight`, to +-0.5 degree. The normal depends on the side of the line
//!   the player is on: off the pitch both hypotheses are tried.
//!
//! The estimate is a weighted least-squares fit of `(x, y, head)` to every flag's
//! distance and direction and the line's head (Gauss-Newton, started from the line's head
//! or, without a line, from a closed-form rigid fit of the seen flags), weighted by the
//! standard deviation of each quantization interval. An optional prior (the dead-reckoned
//! pose) enters as two more residuals, which is a Kalman-style fusion of the two. With
//! only one flag and a line the three unknowns are still determined.

use bridge::field::{Line, PITCH_HALF_LENGTH, PITCH_HALF_WIDTH};
use nalgebra::{Matrix3, Vector3};

use super::geom::{Vec2, dir_deg, norm_deg, polar, v2};
use super::quantize::uniform_sigma;
use super::sensor::{LineObs, VisualSensor};

/// The standard deviation of a direction rounded to a whole degree.
pub const DIR_SIGMA: f64 = 0.2887; // 1 / sqrt(12)

/// A pose the fit may lean on (the dead-reckoned belief).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    pub pos: Vec2,
    /// 1-sigma radius of the position, metres.
    pub pos_sigma: f64,
    /// Head direction (body + neck), degrees.
    pub head: f64,
    pub head_sigma: f64,
}

/// The result of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    pub pos: Vec2,
    /// Global head direction (body + neck), degrees.
    pub head: f64,
    /// 1-sigma radius of the position error (from the fit's covariance), metres.
    pub pos_sigma: f64,
    /// 1-sigma head error, degrees.
    pub head_sigma: f64,
    /// Flags used.
    pub flags: usize,
    /// Sum of squared normalized residuals.
    pub cost: f64,
}

/// One flag, prepared.
#[derive(Debug, Clone, Copy)]
struct Meas {
    f: Vec2,
    d: f64,
    sd: f64,
    dir: f64,
}

const MAX_FLAGS: usize = 64;

/// The outward normal of a line as seen from the pitch side (`inside`) or from beyond it.
fn line_normal(line: Line, inside: bool) -> f64 {
    let n: f64 = match line {
        Line::Left => 180.0,
        Line::Right => 0.0,
        Line::Top => -90.0,
        Line::Bottom => 90.0,
    };
    if inside { n } else { norm_deg(n + 180.0) }
}

/// The head direction a line shows, for one side hypothesis; `None` for a direction
/// that cannot be inverted (0: looking along the line, either sign possible).
pub fn head_from_line(l: &LineObs, inside: bool) -> Option<f64> {
    if l.dir == 0.0 || !l.dir.is_finite() || l.dir.abs() > 90.0 {
        return None;
    }
    let sight = if l.dir < 0.0 {
        l.dir + 90.0
    } else {
        l.dir - 90.0
    };
    Some(norm_deg(line_normal(l.line, inside) - sight))
}

/// Whether `pos` is on the hypothesised side of `line` (with a margin for the error).
fn side_consistent(line: Line, inside: bool, pos: Vec2, margin: f64) -> bool {
    let beyond = match line {
        Line::Left => -PITCH_HALF_LENGTH - pos.x,
        Line::Right => pos.x - PITCH_HALF_LENGTH,
        Line::Top => -PITCH_HALF_WIDTH - pos.y,
        Line::Bottom => pos.y - PITCH_HALF_WIDTH,
    };
    if inside {
        beyond <= margin
    } else {
        beyond >= -margin
    }
}

/// The rigid fit of the flags' relative positions to their known positions: the head
/// that best rotates the seen vectors onto the true ones (2-D Procrustes), weighted by
/// `1/d^2`.
fn procrustes_head(ms: &[Meas]) -> Option<f64> {
    if ms.len() < 2 {
        return None;
    }
    let (mut wsum, mut cf, mut cr) = (0.0, Vec2::zeros(), Vec2::zeros());
    for m in ms {
        let w = 1.0 / (m.d * m.d).max(1.0);
        wsum += w;
        cf += m.f * w;
        cr += polar(m.d, m.dir) * w;
    }
    cf /= wsum;
    cr /= wsum;
    let (mut sc, mut ss) = (0.0, 0.0);
    for m in ms {
        let w = 1.0 / (m.d * m.d).max(1.0);
        let a = polar(m.d, m.dir) - cr;
        let b = m.f - cf;
        sc += w * a.dot(&b);
        ss += w * (a.x * b.y - a.y * b.x);
    }
    (sc != 0.0 || ss != 0.0).then(|| ss.atan2(sc).to_degrees())
}

/// Gauss-Newton on `(x, y, head)`. Returns the estimate, or `None` if it diverges.
fn fit(
    ms: &[Meas],
    head0: f64,
    line_head: Option<f64>,
    prior: Option<&Prior>,
) -> Option<PoseEstimate> {
    // Start: every flag's position estimate with the start head, weighted by 1/d^2.
    let mut p = {
        let (mut s, mut w) = (Vec2::zeros(), 0.0);
        for m in ms {
            let wi = 1.0 / (m.d * m.d).max(0.25);
            s += (m.f - polar(m.d, head0 + m.dir)) * wi;
            w += wi;
        }
        if w > 0.0 {
            s / w
        } else {
            prior.map(|p| p.pos)?
        }
    };
    let mut h = head0;
    let r2d = 180.0 / std::f64::consts::PI;
    let line_sigma = DIR_SIGMA * 1.2;
    let mut a = Matrix3::<f64>::zeros();
    let mut cost = 0.0;
    for iter in 0..8 {
        a = Matrix3::zeros();
        let mut b = Vector3::<f64>::zeros();
        cost = 0.0;
        let mut add = |j: Vector3<f64>, r: f64| {
            a += j * j.transpose();
            b += j * r;
            cost += r * r;
        };
        for m in ms {
            let dv = m.f - p;
            let r = dv.norm().max(1e-6);
            let rd = (r - m.d) / m.sd;
            add(Vector3::new(-dv.x / r, -dv.y / r, 0.0) / m.sd, rd);
            let phi = dir_deg(dv);
            let rt = norm_deg(phi - h - m.dir) / DIR_SIGMA;
            let r2 = r * r;
            add(
                Vector3::new(dv.y / r2 * r2d, -dv.x / r2 * r2d, -1.0) / DIR_SIGMA,
                rt,
            );
        }
        if let Some(lh) = line_head {
            add(
                Vector3::new(0.0, 0.0, 1.0 / line_sigma),
                norm_deg(h - lh) / line_sigma,
            );
        }
        if let Some(pr) = prior {
            let s = pr.pos_sigma.max(0.05);
            add(Vector3::new(1.0 / s, 0.0, 0.0), (p.x - pr.pos.x) / s);
            add(Vector3::new(0.0, 1.0 / s, 0.0), (p.y - pr.pos.y) / s);
            let hs = pr.head_sigma.max(0.1);
            add(Vector3::new(0.0, 0.0, 1.0 / hs), norm_deg(h - pr.head) / hs);
        }
        // Levenberg damping keeps a poorly conditioned start (one flag) stable.
        let damped = a + Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-6, 1e-6));
        let delta = damped.try_inverse()? * b;
        if !delta.iter().all(|v| v.is_finite()) {
            return None;
        }
        p -= v2(delta.x, delta.y);
        h = norm_deg(h - delta.z);
        if iter > 0 && delta.x.abs() + delta.y.abs() < 1e-5 && delta.z.abs() < 1e-4 {
            break;
        }
    }
    let cov = (a + Matrix3::from_diagonal(&Vector3::new(1e-9, 1e-9, 1e-9))).try_inverse()?;
    let pos_sigma = (cov[(0, 0)] + cov[(1, 1)]).max(0.0).sqrt();
    let head_sigma = cov[(2, 2)].max(0.0).sqrt();
    if !(p.x.is_finite() && p.y.is_finite() && h.is_finite() && pos_sigma.is_finite()) {
        return None;
    }
    Some(PoseEstimate {
        pos: p,
        head: h,
        pos_sigma,
        head_sigma,
        flags: ms.len(),
        cost,
    })
}

/// Localize from one see. `land_qstep` is `quantize_step_l`. Returns `None` when the see
/// does not determine the pose (no flag, or a single flag without a line or prior).
pub fn localize(
    sensor: &VisualSensor,
    land_qstep: f64,
    prior: Option<&Prior>,
) -> Option<PoseEstimate> {
    let mut buf = [Meas {
        f: Vec2::zeros(),
        d: 0.0,
        sd: 1.0,
        dir: 0.0,
    }; MAX_FLAGS];
    let mut n = 0;
    for f in &sensor.flags {
        if n == MAX_FLAGS {
            break;
        }
        let (d, sd) = sensor.dist_estimate(f.dist, f.dir, land_qstep);
        buf[n] = Meas {
            f: f.pos,
            d,
            sd: sd.max(uniform_sigma(0.1) * 0.5),
            dir: f.dir,
        };
        n += 1;
    }
    let ms = &buf[..n];
    if ms.is_empty() {
        return None;
    }
    // The prior only decides between the line hypotheses, and completes a single
    // flag; the fit itself is the see's alone (the caller fuses, after a consistency
    // check: a prior that is wrong, e.g. after the referee moved the player, must not
    // drag the fit).
    let fit_prior = if ms.len() < 2 { prior } else { None };
    let line = sensor
        .lines
        .iter()
        .find(|l| head_from_line(l, true).is_some());
    let mut best: Option<PoseEstimate> = None;
    let mut consider = |e: Option<PoseEstimate>| {
        if let Some(e) = e
            && best.is_none_or(|b| e.cost < b.cost)
        {
            best = Some(e);
        }
    };
    match line {
        Some(l) => {
            // Skip the "beyond the line" hypothesis when the prior is well inside.
            let beyond_possible = match prior {
                Some(pr) => side_consistent(l.line, false, pr.pos, 3.0 + 3.0 * pr.pos_sigma),
                None => true,
            };
            for inside in [true, false] {
                if !inside && !beyond_possible {
                    continue;
                }
                let Some(h0) = head_from_line(l, inside) else {
                    continue;
                };
                if ms.len() < 2 && prior.is_none() && !inside {
                    continue;
                }
                let e = fit(ms, h0, Some(h0), fit_prior)
                    .filter(|e| side_consistent(l.line, inside, e.pos, 2.0));
                consider(e);
            }
        }
        None => {
            let h0 = procrustes_head(ms).or(prior.map(|p| p.head))?;
            if ms.len() < 2 && prior.is_none() {
                return None;
            }
            consider(fit(ms, h0, None, fit_prior));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::quantize::quantize_dist;
    use crate::world::sensor::FlagObs;
    use bridge::field::Landmark;

    /// A see as rcssserver would make it, for a player at `pos` with head `head`.
    fn synth(pos: Vec2, head: f64, half_angle: f64) -> VisualSensor {
        let mut s = VisualSensor::default();
        for &lm in Landmark::ALL {
            let (x, y) = lm.position();
            let f = v2(x, y);
            let rel = norm_deg(dir_deg(f - pos) - head);
            if rel.abs() < half_angle {
                s.flags.push(FlagObs {
                    landmark: lm,
                    pos: f,
                    dist: quantize_dist((f - pos).norm(), 0.01),
                    dir: rel.round_ties_even(),
                });
            }
        }
        // The line the sight crosses: here the right line if looking that way.
        let sight = norm_deg(0.0 - head);
        if sight.abs() < 90.0 {
            let dir = if sight > 0.0 {
                sight - 90.0
            } else {
                sight + 90.0
            };
            s.lines.push(LineObs {
                line: Line::Right,
                dist: 10.0,
                dir: dir.round_ties_even(),
            });
        }
        s
    }

    #[test]
    fn synthetic_sees_localize_within_decimetres() {
        let mut worst = 0.0f64;
        let mut worst_h = 0.0f64;
        for (x, y, h) in [
            (-10.0, 0.0, 0.0),
            (20.0, -15.3, 33.0),
            (-40.2, 25.7, -61.0),
            (0.3, 30.1, 12.5),
            (45.0, 5.0, 80.0),
        ] {
            let s = synth(v2(x, y), h, 60.0);
            let e = localize(&s, 0.01, None).expect("pose");
            worst = worst.max((e.pos - v2(x, y)).norm());
            worst_h = worst_h.max(norm_deg(e.head - h).abs());
        }
        assert!(worst < 0.5, "position error {worst}");
        assert!(worst_h < 1.0, "head error {worst_h}");
    }

    #[test]
    fn without_a_line_the_rigid_fit_finds_the_head() {
        let mut s = synth(v2(-20.0, 10.0), 150.0, 60.0);
        s.lines.clear();
        let e = localize(&s, 0.01, None).expect("pose");
        assert!((e.pos - v2(-20.0, 10.0)).norm() < 0.6, "{:?}", e.pos);
        assert!(norm_deg(e.head - 150.0).abs() < 1.5);
    }

    #[test]
    fn line_directions_invert() {
        // Head 30 looking at the right line from inside: sight = 0 - 30 = -30 -> dir 60.
        let l = LineObs {
            line: Line::Right,
            dist: 20.0,
            dir: 60.0,
        };
        assert_eq!(head_from_line(&l, true), Some(30.0));
        let l0 = LineObs { dir: 0.0, ..l };
        assert_eq!(head_from_line(&l0, true), None);
    }

    #[test]
    fn nothing_seen_is_none() {
        assert_eq!(localize(&VisualSensor::default(), 0.01, None), None);
    }
}
