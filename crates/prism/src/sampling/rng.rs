//! Random number generators and hashing: SplitMix64 for the samplers' per-sample
//! streams, PCG32 (O'Neill 2014) as a general-purpose generator (tests, tools), and the
//! 64-bit mixers that derive per-pixel seeds.

const MULT: u64 = 0x5851_f42d_4c95_7f2d;

/// A PCG32 generator (XSH-RR output).
#[derive(Clone, Copy, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Default for Pcg32 {
    fn default() -> Self {
        Self::new(0x853c_49e6_748f_ea9b, 0xda3e_39cb_94b9_5bdb)
    }
}

impl Pcg32 {
    /// Generator on stream `seq` starting from `seed`.
    pub fn new(seq: u64, seed: u64) -> Self {
        let mut r = Self {
            state: 0,
            inc: (seq << 1) | 1,
        };
        r.next_u32();
        r.state = r.state.wrapping_add(seed);
        r.next_u32();
        r
    }
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }
    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f32 {
        // 24 random bits: every value exactly representable and strictly below 1.
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

/// SplitMix64 (Steele, Lea and Flood 2014): a Weyl sequence through a 64-bit mixer.
/// Each output yields two 24-bit uniforms, and seeding from a hash is free, which makes
/// it the cheapest good generator for per-sample streams.
#[derive(Clone, Copy, Debug, Default)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    #[inline]
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }
    /// The current state (the next output is that of `state + 0x9e37...`).
    #[inline]
    pub fn state(&self) -> u64 {
        self.state
    }
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) from the top 24 bits.
    #[inline]
    pub fn uniform(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / 16_777_216.0)
    }
    /// Two uniforms in [0, 1) from one output.
    #[inline]
    pub fn uniform2(&mut self) -> (f32, f32) {
        let v = self.next_u64();
        (
            (v >> 40) as f32 * (1.0 / 16_777_216.0),
            ((v >> 16) & 0xff_ffff) as f32 * (1.0 / 16_777_216.0),
        )
    }
}

/// 64-bit finaliser of MurmurHash3: a fast, well-mixing hash of one word.
#[inline]
pub fn mix64(mut k: u64) -> u64 {
    k ^= k >> 33;
    k = k.wrapping_mul(0xff51_afd7_ed55_8ccd);
    k ^= k >> 33;
    k = k.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    k ^ (k >> 33)
}

/// Hash of several words.
#[inline]
pub fn hash(words: &[u64]) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64;
    for &w in words {
        h = mix64(
            h ^ w
                .wrapping_add(0x9e37_79b9_7f4a_7c15)
                .wrapping_add(h << 6)
                .wrapping_add(h >> 2),
        );
    }
    h
}

/// pbrt-v4's `HashFloat`: `hash` of the words as a value in [0, 1) (24 bits), for
/// choices that must be the same whenever the same inputs come back (mix materials,
/// alpha tests).
#[inline]
pub fn hash_float(words: &[u64]) -> f32 {
    (hash(words) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_uniforms_are_uniform_and_uncorrelated() {
        let mut r = SplitMix64::new(12345);
        let n = 200_000;
        let (mut m, mut m2, mut c) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..n {
            let (a, b) = r.uniform2();
            assert!((0.0..1.0).contains(&a) && (0.0..1.0).contains(&b));
            m += (a + b) as f64;
            m2 += (a * a + b * b) as f64;
            c += ((a - 0.5) * (b - 0.5)) as f64;
        }
        let k = 2.0 * n as f64;
        // Standard errors: mean sqrt(1/12/k) = 4.6e-4; E[u^2] sqrt(4/45/k) = 4.7e-4;
        // covariance of the pair 1/12/sqrt(n) = 1.9e-4. Four of each.
        assert!((m / k - 0.5).abs() < 4.0 * 4.6e-4);
        assert!((m2 / k - 1.0 / 3.0).abs() < 4.0 * 4.7e-4);
        assert!((c / n as f64).abs() < 4.0 * 1.9e-4);
    }

    #[test]
    fn uniform_mean() {
        let mut r = Pcg32::new(1, 2);
        let n = 100_000;
        let m: f64 = (0..n).map(|_| r.uniform() as f64).sum::<f64>() / n as f64;
        // Standard error of the mean of U(0,1): sqrt(1/12/n) = 9.1e-4; allow 4 of them.
        assert!((m - 0.5).abs() < 4.0 * (1.0f64 / 12.0 / n as f64).sqrt());
    }
}
