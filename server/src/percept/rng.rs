//! A small deterministic generator for the percept noise (rcssserver draws from its
//! `DefaultRNG`; the numbers differ, the distributions are the same).
//!
//! xoshiro256** seeded through SplitMix64: fast, no allocation, no dependency, and a
//! match is reproducible from its seed.

/// The percept generator.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut st = seed;
        let s = [
            splitmix(&mut st),
            splitmix(&mut st),
            splitmix(&mut st),
            splitmix(&mut st),
        ];
        Rng { s }
    }

    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// rcssserver `decide(prob)` (`visualsenderplayer.h`): true for `prob >= 1`, false
    /// for `prob <= 0` (without drawing), else a Bernoulli draw.
    pub fn decide(&mut self, prob: f64) -> bool {
        if prob >= 1.0 {
            return true;
        }
        if prob.is_nan() || prob <= 0.0 {
            return false;
        }
        self.uniform() < prob
    }

    /// A normal draw (Box-Muller), rcssserver's `ndrand(mean, sd)`.
    pub fn normal(&mut self, mean: f64, sd: f64) -> f64 {
        if sd.is_nan() || sd <= 0.0 {
            return mean;
        }
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        mean + sd * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Uniform integer in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_in_range() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        for _ in 0..1000 {
            let x = a.uniform();
            assert_eq!(x, b.uniform());
            assert!((0.0..1.0).contains(&x));
        }
        assert!(a.decide(1.0));
        assert!(!a.decide(0.0));
        assert!(!a.decide(f64::NAN));
        let n = 20000;
        let hits = (0..n).filter(|_| a.decide(0.25)).count();
        assert!((hits as f64 / n as f64 - 0.25).abs() < 0.02);
        let mean: f64 = (0..n).map(|_| a.normal(3.0, 2.0)).sum::<f64>() / n as f64;
        assert!((mean - 3.0).abs() < 0.1);
    }
}
