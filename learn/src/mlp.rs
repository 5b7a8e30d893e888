//! A small fully connected network over `nalgebra`: inputs, one layer of sigmoid hidden
//! units, linear outputs: the paper's L1 net (3 inputs, 4 sigmoid hidden units, one
//! linear output).
//!
//! Training is plain back-propagation of the squared error, one example at a time, in an
//! order shuffled every epoch by the seeded [`Rng`], with the paper's weight decay on the
//! input-to-hidden weights only: after each epoch they shrink by `decay`, and `decay`
//! falls linearly from `decay_start` (the paper's 0.1%) to 0 over the run. The output
//! unit has no decay (Stone and Veloso, *Layered Learning*, L1). Given the seed, the
//! data and the parameters, the trained net is the same bit for bit.
//!
//! Inputs and outputs are standardized (z-scores of the training set, kept in the net):
//! the features mix metres and degrees, and the paper's learning rate (1e-6) belongs to
//! its own unscaled units, so the default rate here is for unit-variance data.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::rng::Rng;

/// Standardization of one side of the net: `scaled = (raw - mean) / std`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaler {
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

impl Scaler {
    /// The identity on `n` values.
    pub fn identity(n: usize) -> Scaler {
        Scaler {
            mean: vec![0.0; n],
            std: vec![1.0; n],
        }
    }

    /// Mean and standard deviation of each column (a constant column gets std 1, so it
    /// scales to 0 rather than to a division by zero).
    pub fn fit(rows: &[Vec<f64>], n: usize) -> Scaler {
        let mut mean = vec![0.0; n];
        let mut std = vec![1.0; n];
        if rows.is_empty() {
            return Scaler { mean, std };
        }
        let count = rows.len() as f64;
        for j in 0..n {
            let m = rows.iter().map(|r| r[j]).sum::<f64>() / count;
            let var = rows.iter().map(|r| (r[j] - m) * (r[j] - m)).sum::<f64>() / count;
            mean[j] = m;
            std[j] = if var.sqrt() > 1e-9 { var.sqrt() } else { 1.0 };
        }
        Scaler { mean, std }
    }

    pub fn len(&self) -> usize {
        self.mean.len()
    }

    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }
}

/// The training method's parameters (the paper's L1 by [`MlpParams::paper`], with the
/// learning rate for standardized data).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MlpParams {
    /// Sigmoid hidden units (the paper: 4).
    pub hidden: usize,
    /// Step size per example, in standardized units (the paper's 1e-6 was for its own
    /// raw units; see the module doc).
    pub learning_rate: f64,
    /// Passes over the training set (the paper: 3000).
    pub epochs: u32,
    /// The input-to-hidden weight decay per epoch at the start, falling linearly to 0
    /// (the paper: 0.1%, i.e. 0.001).
    pub decay_start: f64,
    /// Initial weights are uniform in `[-init, init]`.
    pub init: f64,
}

impl MlpParams {
    /// The paper's architecture and schedule: 4 sigmoid hidden units, 3000 epochs, decay
    /// from 0.1%; learning rate 0.01 per example on standardized data.
    pub fn paper() -> MlpParams {
        MlpParams {
            hidden: 4,
            learning_rate: 0.01,
            epochs: 3000,
            decay_start: 0.001,
            init: 0.5,
        }
    }

    /// Checks the parameters before any work.
    pub fn check(&self) -> Result<(), TrainError> {
        let bad = |field: &'static str, why: String| Err(TrainError::Param { field, why });
        if self.hidden == 0 || self.hidden > 1024 {
            return bad("hidden", format!("{} (must be 1..=1024)", self.hidden));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(
                "learning_rate",
                format!("{} (must be > 0)", self.learning_rate),
            );
        }
        if self.epochs == 0 {
            return bad("epochs", "0 (must be at least 1)".into());
        }
        if !(self.decay_start.is_finite() && (0.0..1.0).contains(&self.decay_start)) {
            return bad(
                "decay_start",
                format!("{} (must be in [0, 1))", self.decay_start),
            );
        }
        if !(self.init.is_finite() && self.init > 0.0) {
            return bad("init", format!("{} (must be > 0)", self.init));
        }
        Ok(())
    }
}

/// Why a net could not be trained.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrainError {
    #[error("no training examples")]
    Empty,
    #[error("example {row}: {got} values, expected {expected}")]
    Width {
        row: usize,
        got: usize,
        expected: usize,
    },
    #[error("example {row}: value {col} is not finite")]
    NotFinite { row: usize, col: usize },
    #[error("method parameter {field}: {why}")]
    Param { field: &'static str, why: String },
    #[error("training diverged (the loss became {0}); lower the learning rate")]
    Diverged(f64),
}

/// The gradient of the squared error with respect to every weight.
#[derive(Debug, Clone, PartialEq)]
pub struct Gradients {
    pub w1: DMatrix<f64>,
    pub b1: DVector<f64>,
    pub w2: DMatrix<f64>,
    pub b2: DVector<f64>,
}

/// The net: `out = W2 * sigmoid(W1 * x + b1) + b2` on standardized values.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    /// hidden × inputs.
    pub w1: DMatrix<f64>,
    pub b1: DVector<f64>,
    /// outputs × hidden.
    pub w2: DMatrix<f64>,
    pub b2: DVector<f64>,
    pub input: Scaler,
    pub output: Scaler,
}

fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

impl Mlp {
    /// Random initial weights in `[-init, init]`, biases 0, identity scaling.
    pub fn random(inputs: usize, hidden: usize, outputs: usize, init: f64, rng: &mut Rng) -> Mlp {
        let w1 = DMatrix::from_fn(hidden, inputs, |_, _| rng.uniform(-init, init));
        let w2 = DMatrix::from_fn(outputs, hidden, |_, _| rng.uniform(-init, init));
        Mlp {
            w1,
            b1: DVector::zeros(hidden),
            w2,
            b2: DVector::zeros(outputs),
            input: Scaler::identity(inputs),
            output: Scaler::identity(outputs),
        }
    }

    pub fn inputs(&self) -> usize {
        self.w1.ncols()
    }
    pub fn hidden(&self) -> usize {
        self.w1.nrows()
    }
    pub fn outputs(&self) -> usize {
        self.w2.nrows()
    }

    /// Every weight, bias and scale is finite, and the shapes agree.
    pub fn is_consistent(&self) -> bool {
        let shapes = self.b1.len() == self.hidden()
            && self.w2.ncols() == self.hidden()
            && self.b2.len() == self.outputs()
            && self.input.mean.len() == self.inputs()
            && self.input.std.len() == self.inputs()
            && self.output.mean.len() == self.outputs()
            && self.output.std.len() == self.outputs();
        let finite = self
            .w1
            .iter()
            .chain(self.b1.iter())
            .chain(self.w2.iter())
            .chain(self.b2.iter())
            .chain(self.input.mean.iter())
            .chain(self.output.mean.iter())
            .all(|v| v.is_finite());
        let scales = self
            .input
            .std
            .iter()
            .chain(self.output.std.iter())
            .all(|s| s.is_finite() && *s > 0.0);
        shapes && finite && scales
    }

    /// Forward pass on standardized inputs: (hidden activations, standardized outputs).
    pub fn forward_scaled(&self, x: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let a = (&self.w1 * x + &self.b1).map(sigmoid);
        let o = &self.w2 * &a + &self.b2;
        (a, o)
    }

    /// The outputs for raw inputs (`x.len()` must be [`Mlp::inputs`]).
    pub fn predict(&self, x: &[f64]) -> Vec<f64> {
        let xs = DVector::from_iterator(
            self.inputs(),
            x.iter()
                .zip(self.input.mean.iter().zip(&self.input.std))
                .map(|(v, (m, s))| (v - m) / s),
        );
        let (_, o) = self.forward_scaled(&xs);
        o.iter()
            .zip(self.output.mean.iter().zip(&self.output.std))
            .map(|(v, (m, s))| v * s + m)
            .collect()
    }

    /// The first output for raw inputs, with no allocation: the player's hot path
    /// (h1 every cycle it intercepts). Inputs beyond [`Mlp::inputs`] are ignored and
    /// missing ones count as their mean.
    pub fn predict1(&self, x: &[f64]) -> f64 {
        let n = self.inputs();
        let mut out = self.b2[0];
        for j in 0..self.hidden() {
            let mut z = self.b1[j];
            for i in 0..n {
                let v = x.get(i).copied().unwrap_or(self.input.mean[i]);
                z += self.w1[(j, i)] * (v - self.input.mean[i]) / self.input.std[i];
            }
            out += self.w2[(0, j)] * sigmoid(z);
        }
        out * self.output.std[0] + self.output.mean[0]
    }

    /// Half the squared error of one standardized example, and its gradient.
    pub fn loss_and_grad(&self, x: &DVector<f64>, t: &DVector<f64>) -> (f64, Gradients) {
        let (a, o) = self.forward_scaled(x);
        let d_o = &o - t;
        let loss = 0.5 * d_o.norm_squared();
        let w2 = &d_o * a.transpose();
        let d_a = self.w2.transpose() * &d_o;
        let d_z = d_a.zip_map(&a, |g, s| g * s * (1.0 - s));
        let w1 = &d_z * x.transpose();
        (
            loss,
            Gradients {
                w1,
                b1: d_z,
                w2,
                b2: d_o,
            },
        )
    }

    fn step(&mut self, g: &Gradients, lr: f64) {
        self.w1 -= &g.w1 * lr;
        self.b1 -= &g.b1 * lr;
        self.w2 -= &g.w2 * lr;
        self.b2 -= &g.b2 * lr;
    }
}

/// What a training run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    pub examples: usize,
    pub epochs: u32,
    /// Root-mean-square error on the training set at the end, in the first output's
    /// raw units.
    pub rmse: f64,
}

/// Trains a net on `xs -> ys` (raw values; the scaling is fitted here and kept in the
/// net). Deterministic given `seed`.
pub fn train(
    xs: &[Vec<f64>],
    ys: &[Vec<f64>],
    params: &MlpParams,
    seed: u64,
) -> Result<(Mlp, TrainReport), TrainError> {
    params.check()?;
    let Some(first) = xs.first() else {
        return Err(TrainError::Empty);
    };
    let n = first.len();
    let m = ys.first().map(Vec::len).unwrap_or(0);
    if ys.len() != xs.len() {
        return Err(TrainError::Width {
            row: ys.len().min(xs.len()),
            got: ys.len(),
            expected: xs.len(),
        });
    }
    for (row, (x, y)) in xs.iter().zip(ys).enumerate() {
        if x.len() != n {
            return Err(TrainError::Width {
                row,
                got: x.len(),
                expected: n,
            });
        }
        if y.len() != m || m == 0 {
            return Err(TrainError::Width {
                row,
                got: y.len(),
                expected: m.max(1),
            });
        }
        if let Some(col) = x.iter().chain(y).position(|v| !v.is_finite()) {
            return Err(TrainError::NotFinite { row, col });
        }
    }
    let mut rng = Rng::new(seed);
    let mut net = Mlp::random(n, params.hidden, m, params.init, &mut rng);
    net.input = Scaler::fit(xs, n);
    net.output = Scaler::fit(ys, m);
    let scale = |v: &[f64], s: &Scaler| {
        DVector::from_iterator(
            v.len(),
            v.iter()
                .zip(s.mean.iter().zip(&s.std))
                .map(|(v, (mu, sd))| (v - mu) / sd),
        )
    };
    let data: Vec<(DVector<f64>, DVector<f64>)> = xs
        .iter()
        .zip(ys)
        .map(|(x, y)| (scale(x, &net.input), scale(y, &net.output)))
        .collect();
    let mut order: Vec<usize> = (0..data.len()).collect();
    for epoch in 0..params.epochs {
        rng.shuffle(&mut order);
        let mut total = 0.0;
        for &k in &order {
            let (x, t) = &data[k];
            let (loss, g) = net.loss_and_grad(x, t);
            total += loss;
            net.step(&g, params.learning_rate);
        }
        if !total.is_finite() {
            return Err(TrainError::Diverged(total));
        }
        // The paper's linearly decreasing weight decay, input-to-hidden weights only.
        let decay = params.decay_start * (1.0 - f64::from(epoch) / f64::from(params.epochs));
        net.w1 *= 1.0 - decay;
    }
    let mut sq = 0.0;
    for (x, y) in xs.iter().zip(ys) {
        let p = net.predict(x);
        sq += (p[0] - y[0]) * (p[0] - y[0]);
    }
    let rmse = (sq / xs.len() as f64).sqrt();
    if !net.is_consistent() {
        return Err(TrainError::Diverged(rmse));
    }
    Ok((
        net,
        TrainReport {
            examples: xs.len(),
            epochs: params.epochs,
            rmse,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(g: &Gradients) -> Vec<f64> {
        g.w1.iter()
            .chain(g.b1.iter())
            .chain(g.w2.iter())
            .chain(g.b2.iter())
            .copied()
            .collect()
    }

    /// Every weight of the net, in the order of [`flat`], as mutable references.
    fn weights_mut(net: &mut Mlp) -> Vec<&mut f64> {
        net.w1
            .iter_mut()
            .chain(net.b1.iter_mut())
            .chain(net.w2.iter_mut())
            .chain(net.b2.iter_mut())
            .collect()
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let mut rng = Rng::new(11);
        for case in 0..20 {
            let mut net = Mlp::random(3, 4, 2, 1.5, &mut rng);
            let x = DVector::from_fn(3, |_, _| rng.uniform(-2.0, 2.0));
            let t = DVector::from_fn(2, |_, _| rng.uniform(-2.0, 2.0));
            let (_, g) = net.loss_and_grad(&x, &t);
            let analytic = flat(&g);
            let h = 1e-6;
            for (k, &a) in analytic.iter().enumerate() {
                let orig = *weights_mut(&mut net)[k];
                *weights_mut(&mut net)[k] = orig + h;
                let (lp, _) = net.loss_and_grad(&x, &t);
                *weights_mut(&mut net)[k] = orig - h;
                let (lm, _) = net.loss_and_grad(&x, &t);
                *weights_mut(&mut net)[k] = orig;
                let numeric = (lp - lm) / (2.0 * h);
                let err = (numeric - a).abs() / (1e-6 + numeric.abs() + a.abs());
                assert!(
                    err < 1e-5,
                    "case {case} weight {k}: numeric {numeric} analytic {a}"
                );
            }
        }
    }

    #[test]
    fn learns_a_known_function() {
        // y = 30 * sin(x0 / 10) - 0.5 * x1 + x2, on the scale of L1's features.
        let mut rng = Rng::new(5);
        let f = |x: &[f64]| 30.0 * (x[0] / 10.0).sin() - 0.5 * x[1] + x[2];
        let xs: Vec<Vec<f64>> = (0..400)
            .map(|_| {
                vec![
                    rng.uniform(0.0, 25.0),
                    rng.uniform(-40.0, 40.0),
                    rng.uniform(-5.0, 5.0),
                ]
            })
            .collect();
        let ys: Vec<Vec<f64>> = xs.iter().map(|x| vec![f(x)]).collect();
        let spread = {
            let m = ys.iter().map(|y| y[0]).sum::<f64>() / ys.len() as f64;
            (ys.iter().map(|y| (y[0] - m).powi(2)).sum::<f64>() / ys.len() as f64).sqrt()
        };
        let params = MlpParams {
            epochs: 400,
            ..MlpParams::paper()
        };
        let (net, report) = train(&xs, &ys, &params, 1).unwrap();
        assert!(
            report.rmse < 0.1 * spread,
            "rmse {} against a spread of {spread}",
            report.rmse
        );
        // Fresh points, inside the training range.
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let x = [
                rng.uniform(1.0, 24.0),
                rng.uniform(-38.0, 38.0),
                rng.uniform(-4.0, 4.0),
            ];
            worst = worst.max((net.predict1(&x) - f(&x)).abs());
            assert!((net.predict1(&x) - net.predict(&x)[0]).abs() < 1e-9);
        }
        assert!(worst < 0.4 * spread, "worst error {worst}, spread {spread}");
    }

    #[test]
    fn same_seed_same_net_other_seed_other_net() {
        let xs: Vec<Vec<f64>> = (0..50)
            .map(|i| vec![f64::from(i), f64::from(i % 7)])
            .collect();
        let ys: Vec<Vec<f64>> = xs.iter().map(|x| vec![x[0] * 0.3 - x[1]]).collect();
        let p = MlpParams {
            epochs: 50,
            ..MlpParams::paper()
        };
        let (a, _) = train(&xs, &ys, &p, 42).unwrap();
        let (b, _) = train(&xs, &ys, &p, 42).unwrap();
        let (c, _) = train(&xs, &ys, &p, 43).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn weight_decay_shrinks_only_the_input_weights() {
        // With a zero learning-rate effect (targets equal to the initial outputs cannot
        // be arranged, so compare a decayed run with an undecayed one instead).
        let xs: Vec<Vec<f64>> = (0..30).map(|i| vec![f64::from(i) / 3.0]).collect();
        let ys: Vec<Vec<f64>> = xs.iter().map(|x| vec![x[0].sin()]).collect();
        let base = MlpParams {
            epochs: 200,
            decay_start: 0.0,
            ..MlpParams::paper()
        };
        let decayed = MlpParams {
            decay_start: 0.05,
            ..base.clone()
        };
        let (a, _) = train(&xs, &ys, &base, 3).unwrap();
        let (b, _) = train(&xs, &ys, &decayed, 3).unwrap();
        assert!(
            b.w1.norm() < a.w1.norm(),
            "{} vs {}",
            b.w1.norm(),
            a.w1.norm()
        );
    }

    #[test]
    fn bad_training_input_is_an_error() {
        let p = MlpParams::paper();
        assert_eq!(train(&[], &[], &p, 1), Err(TrainError::Empty));
        let e = train(&[vec![1.0], vec![1.0, 2.0]], &[vec![0.0], vec![0.0]], &p, 1);
        assert!(matches!(e, Err(TrainError::Width { row: 1, .. })), "{e:?}");
        let e = train(&[vec![f64::NAN]], &[vec![0.0]], &p, 1);
        assert!(matches!(e, Err(TrainError::NotFinite { row: 0, col: 0 })));
        let bad = MlpParams {
            hidden: 0,
            ..MlpParams::paper()
        };
        let e = train(&[vec![1.0]], &[vec![0.0]], &bad, 1);
        assert!(matches!(
            e,
            Err(TrainError::Param {
                field: "hidden",
                ..
            })
        ));
    }
}
