//! A small deterministic pseudo-random number generator.
//!
//! [`Rng`] is xoshiro256++ (Blackman & Vigna) seeded through splitmix64, so every `u64` seed
//! (zero included) gives a well-mixed state. The same seed always gives the same stream on
//! every platform, which is what the synthetic benchmark generator relies on. It is not
//! cryptographically secure.
//!
//! ```
//! use lfd_cloud::rng::Rng;
//!
//! let mut a = Rng::seed_from_u64(7);
//! let mut b = Rng::seed_from_u64(7);
//! assert_eq!(a.next_u64(), b.next_u64());
//! let u = a.uniform();
//! assert!((0.0..1.0).contains(&u));
//! ```

/// One step of splitmix64: advances `state` and returns the next output.
///
/// ```
/// let mut state = 0;
/// assert_eq!(lfd_cloud::rng::splitmix64(&mut state), 0xe220_a839_7b1d_cdaf);
/// ```
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// xoshiro256++ generator with uniform, integer, normal and permutation helpers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
    /// The second value of the last polar-method pair, handed out by the next `normal` call.
    spare_normal: Option<u64>,
}

impl Rng {
    /// Creates a generator whose state is filled by splitmix64 from `seed`.
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Self::from_state(s)
    }

    /// Creates a generator from a raw xoshiro256++ state.
    ///
    /// An all-zero state would only ever produce zeros, so it is replaced by the state
    /// `seed_from_u64(0)` uses.
    ///
    /// ```
    /// // The reference test vector of xoshiro256++.
    /// let mut rng = lfd_cloud::rng::Rng::from_state([1, 2, 3, 4]);
    /// assert_eq!(rng.next_u64(), 41_943_041);
    /// assert_eq!(rng.next_u64(), 58_720_359);
    /// ```
    pub fn from_state(s: [u64; 4]) -> Self {
        if s == [0; 4] {
            return Self::seed_from_u64(0);
        }
        Self {
            s,
            spare_normal: None,
        }
    }

    /// Returns the next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Returns a uniform `f64` in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Returns a uniform `f64` in `[lo, hi)` (numpy's `uniform(lo, hi)`).
    ///
    /// With `lo == hi` it returns `lo`; with `lo > hi` the interval is `(hi, lo]`.
    pub fn uniform_range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Returns a uniform integer in `[0, n)`, without modulo bias (Lemire's method).
    ///
    /// # Panics
    ///
    /// Panics if `n == 0`: the range is empty.
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "Rng::below: empty range");
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            // The low 64 bits of the product decide whether this draw is biased.
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }

    /// Returns a uniform integer in `[lo, hi)` (numpy's `integers(lo, hi)`).
    ///
    /// # Panics
    ///
    /// Panics if `hi <= lo`: the range is empty.
    pub fn int_range(&mut self, lo: i64, hi: i64) -> i64 {
        assert!(hi > lo, "Rng::int_range: empty range {lo}..{hi}");
        let span = hi.wrapping_sub(lo) as u64;
        lo.wrapping_add(self.below(span) as i64)
    }

    /// Returns a uniform index in `[0, n)`.
    ///
    /// # Panics
    ///
    /// Panics if `n == 0`.
    pub fn index(&mut self, n: usize) -> usize {
        self.below(n as u64) as usize
    }

    /// Returns `-1.0` or `1.0` with equal probability (numpy's `choice([-1, 1])`).
    pub fn sign(&mut self) -> f64 {
        if self.next_u64() >> 63 == 0 {
            -1.0
        } else {
            1.0
        }
    }

    /// Returns a standard normal sample (mean 0, standard deviation 1), by Marsaglia's polar
    /// method; the second value of each pair is kept for the next call.
    pub fn normal(&mut self) -> f64 {
        if let Some(bits) = self.spare_normal.take() {
            return f64::from_bits(bits);
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let factor = (-2.0 * s.ln() / s).sqrt();
                self.spare_normal = Some((v * factor).to_bits());
                return u * factor;
            }
        }
    }

    /// Returns a normal sample with the given mean and standard deviation.
    pub fn normal_with(&mut self, mean: f64, std_dev: f64) -> f64 {
        mean + std_dev * self.normal()
    }

    /// Shuffles `items` in place (Fisher–Yates), every order equally likely.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.index(i + 1);
            items.swap(i, j);
        }
    }

    /// Returns a random permutation of `0..n` (numpy's `permutation(n)`).
    ///
    /// ```
    /// let mut rng = lfd_cloud::rng::Rng::seed_from_u64(3);
    /// let mut p = rng.permutation(5);
    /// p.sort_unstable();
    /// assert_eq!(p, vec![0, 1, 2, 3, 4]);
    /// ```
    pub fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        self.shuffle(&mut p);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        let mut state = 0;
        assert_eq!(splitmix64(&mut state), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(&mut state), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(splitmix64(&mut state), 0x06c4_5d18_8009_454f);
    }

    #[test]
    fn xoshiro256pp_reference_values() {
        let mut rng = Rng::from_state([1, 2, 3, 4]);
        let expected = [
            41_943_041,
            58_720_359,
            3_588_806_011_781_223,
            3_591_011_842_654_386,
            9_228_616_714_210_784_205,
            9_973_669_472_204_895_162,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn zero_state_is_replaced() {
        let mut rng = Rng::from_state([0; 4]);
        assert_ne!(rng.next_u64(), 0);
    }

    #[test]
    fn same_seed_same_stream_different_seed_different_stream() {
        let a: Vec<u64> = {
            let mut r = Rng::seed_from_u64(42);
            (0..8).map(|_| r.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut r = Rng::seed_from_u64(42);
            (0..8).map(|_| r.next_u64()).collect()
        };
        let c: Vec<u64> = {
            let mut r = Rng::seed_from_u64(43);
            (0..8).map(|_| r.next_u64()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn uniform_moments() {
        let mut rng = Rng::seed_from_u64(1);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.01, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.01, "var {var}");
        let r = rng.uniform_range(-2.0, -1.0);
        assert!((-2.0..-1.0).contains(&r));
    }

    #[test]
    fn normal_moments() {
        let mut rng = Rng::seed_from_u64(2);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let within_1sd = xs.iter().filter(|x| x.abs() < 1.0).count() as f64 / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
        assert!((within_1sd - 0.6827).abs() < 0.01, "P(|x|<1) {within_1sd}");
        let y = rng.normal_with(5.0, 0.0);
        assert_eq!(y, 5.0);
    }

    #[test]
    fn integers_cover_their_range_uniformly() {
        let mut rng = Rng::seed_from_u64(3);
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            let v = rng.int_range(-2, 3);
            assert!((-2..3).contains(&v));
            counts[(v + 2) as usize] += 1;
        }
        for c in counts {
            assert!((9_000..11_000).contains(&c), "counts {counts:?}");
        }
        assert_eq!(rng.below(1), 0);
        let signs: f64 = (0..10_000).map(|_| rng.sign()).sum();
        assert!(signs.abs() < 400.0, "sum of signs {signs}");
        assert_eq!(rng.int_range(i64::MIN, i64::MIN + 1), i64::MIN);
        let _ = rng.int_range(i64::MIN, i64::MAX);
    }

    #[test]
    fn permutation_is_a_permutation_and_varies() {
        let mut rng = Rng::seed_from_u64(4);
        let p = rng.permutation(100);
        let mut sorted = p.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..100).collect::<Vec<_>>());
        assert_ne!(p, (0..100).collect::<Vec<_>>());
        assert_ne!(p, rng.permutation(100));
        assert!(rng.permutation(0).is_empty());
        assert_eq!(rng.permutation(1), vec![0]);
    }
}
