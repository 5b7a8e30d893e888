//! Randomness: every random draw of the simulation goes through these helpers, from the
//! one RNG the caller owns.
//!
//! rcssserver draws from a global `std::mt19937` (`random.h` `DefaultRNG`) seeded with the
//! start time, so its sequence cannot be reproduced anyway; the core uses the caller's
//! seeded generator instead ([`SimRng`]), with the same *distributions* as rcssserver:
//! `drand(low, high)` uniform in `[low, high)` (and the midpoint, without a draw, when the
//! range is narrower than 1e-10), `irand(n)` uniform in `0..n`, and Bernoulli trials.
//!
//! The heterogeneous player types are the exception: rcssserver draws them from their own
//! `std::mt19937` seeded with `player::random_seed` (heteroplayer.cpp
//! `HeteroPlayer::delta`), so [`Mt19937`] and [`Mt19937::uniform_real`] reproduce that
//! generator and libstdc++'s `uniform_real_distribution<double>` bit for bit.

use rand_chacha::rand_core::Rng;

/// The generator the front end should own and pass to the core.
pub type SimRng = rand_chacha::ChaCha8Rng;

/// A uniform double in `[0, 1)` with 53 random bits.
#[inline]
pub fn unit<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

/// rcssserver `drand(low, high)` (random.h): uniform in `[low, high)`; the arguments are
/// swapped when reversed, and a range narrower than 1e-10 gives its midpoint without a
/// draw.
#[inline]
pub fn drand<R: Rng + ?Sized>(rng: &mut R, low: f64, high: f64) -> f64 {
    let (low, high) = if low > high { (high, low) } else { (low, high) };
    // A NaN range (from a NaN parameter) also ends here, without a draw.
    let width = high - low;
    if width.is_nan() || width < 1.0e-10 {
        return (low + high) * 0.5;
    }
    low + unit(rng) * (high - low)
}

/// rcssserver `irand(x)` (random.h): uniform in `0..x`, 0 for `x <= 1`.
#[inline]
pub fn irand<R: Rng + ?Sized>(rng: &mut R, x: usize) -> usize {
    if x <= 1 {
        return 0;
    }
    ((u128::from(rng.next_u64()) * x as u128) >> 64) as usize
}

/// `std::bernoulli_distribution(p)(rng)`: true with probability `p` (always one draw).
#[inline]
pub fn bernoulli<R: Rng + ?Sized>(rng: &mut R, p: f64) -> bool {
    unit(rng) < p
}

/// The 32-bit Mersenne Twister (`std::mt19937`), for the heterogeneous player types.
#[derive(Clone)]
pub struct Mt19937 {
    state: [u32; 624],
    index: usize,
}

impl std::fmt::Debug for Mt19937 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mt19937")
            .field("index", &self.index)
            .finish()
    }
}

impl Mt19937 {
    /// `std::mt19937::seed(value)`.
    pub fn new(seed: u32) -> Mt19937 {
        let mut state = [0u32; 624];
        state[0] = seed;
        for i in 1..624 {
            let prev = state[i - 1];
            state[i] = 1_812_433_253u32
                .wrapping_mul(prev ^ (prev >> 30))
                .wrapping_add(i as u32);
        }
        Mt19937 { state, index: 624 }
    }

    fn twist(&mut self) {
        for i in 0..624 {
            let y = (self.state[i] & 0x8000_0000) | (self.state[(i + 1) % 624] & 0x7fff_ffff);
            let mut v = self.state[(i + 397) % 624] ^ (y >> 1);
            if y & 1 != 0 {
                v ^= 0x9908_b0df;
            }
            self.state[i] = v;
        }
        self.index = 0;
    }

    /// The next 32-bit output.
    pub fn next_u32(&mut self) -> u32 {
        if self.index >= 624 {
            self.twist();
        }
        let mut y = self.state[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^= y >> 18;
        y
    }

    /// libstdc++ `std::generate_canonical<double, 53>`: two 32-bit draws,
    /// `(g1 + g2 * 2^32) / 2^64`, clamped below 1.
    pub fn canonical(&mut self) -> f64 {
        let r = 4_294_967_296.0f64;
        let mut sum = 0.0f64;
        let mut tmp = 1.0f64;
        for _ in 0..2 {
            sum += f64::from(self.next_u32()) * tmp;
            tmp *= r;
        }
        let ret = sum / tmp;
        if ret >= 1.0 {
            // nextafter(1.0, 0.0)
            1.0 - f64::EPSILON / 2.0
        } else {
            ret
        }
    }

    /// `std::uniform_real_distribution<double>(a, b)(engine)` of libstdc++:
    /// `canonical() * (b - a) + a`.
    pub fn uniform_real(&mut self, a: f64, b: f64) -> f64 {
        self.canonical() * (b - a) + a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;

    #[test]
    fn mt19937_matches_the_standard() {
        // The C++ standard requires the 10000th output of a default-seeded
        // (5489) mt19937 to be 4123659995.
        let mut mt = Mt19937::new(5489);
        let mut v = 0;
        for _ in 0..10000 {
            v = mt.next_u32();
        }
        assert_eq!(v, 4_123_659_995);
    }

    #[test]
    fn drand_range_and_midpoint() {
        let mut rng = SimRng::seed_from_u64(1);
        for _ in 0..1000 {
            let v = drand(&mut rng, -1.0, 2.0);
            assert!((-1.0..2.0).contains(&v));
        }
        assert_eq!(drand(&mut rng, 0.0, 0.0), 0.0);
        let a = drand(&mut SimRng::seed_from_u64(9), 3.0, 1.0);
        let b = drand(&mut SimRng::seed_from_u64(9), 1.0, 3.0);
        assert_eq!(a, b);
    }

    #[test]
    fn irand_and_bernoulli() {
        let mut rng = SimRng::seed_from_u64(2);
        let mut seen = [false; 5];
        for _ in 0..200 {
            seen[irand(&mut rng, 5)] = true;
        }
        assert!(seen.iter().all(|&s| s));
        assert_eq!(irand(&mut rng, 1), 0);
        assert!(bernoulli(&mut rng, 1.0));
        assert!(!bernoulli(&mut rng, 0.0));
    }
}
