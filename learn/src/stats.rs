//! Proportions with their 95% intervals, for the Table 3 rows.

/// `k` successes of `n`, with the Wilson score interval (95%, z = 1.96): unlike the
/// normal approximation it stays inside [0, 1] and is sound at 90%+ rates with a few
/// hundred shots, which is where Table 3 lives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proportion {
    pub k: u64,
    pub n: u64,
}

impl Proportion {
    pub fn new(k: u64, n: u64) -> Proportion {
        Proportion { k, n }
    }

    /// The rate in percent (0 with no trials).
    pub fn percent(&self) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        100.0 * self.k as f64 / self.n as f64
    }

    /// The 95% Wilson interval, in percent.
    pub fn wilson95(&self) -> (f64, f64) {
        if self.n == 0 {
            return (0.0, 100.0);
        }
        let z = 1.96_f64;
        let n = self.n as f64;
        let p = self.k as f64 / n;
        let denom = 1.0 + z * z / n;
        let centre = (p + z * z / (2.0 * n)) / denom;
        let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
        (
            100.0 * (centre - half).max(0.0),
            100.0 * (centre + half).min(1.0),
        )
    }
}

/// The median of a sample (the mean of the middle two for an even count); `None` when
/// empty or when a value is NaN.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_a_worked_value() {
        // 90 of 100: Wilson 95% is [82.56, 94.48] (textbook value).
        let (lo, hi) = Proportion::new(90, 100).wilson95();
        assert!((lo - 82.56).abs() < 0.02, "{lo}");
        assert!((hi - 94.48).abs() < 0.02, "{hi}");
        let (lo, hi) = Proportion::new(0, 10).wilson95();
        assert_eq!(lo, 0.0);
        assert!(hi > 20.0 && hi < 35.0);
        assert_eq!(Proportion::new(3, 4).percent(), 75.0);
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&[]), None);
    }
}
