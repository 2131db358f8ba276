//! Per-pixel sample generators (pbrt-v4 chapter 8): independent, stratified (jittered,
//! with hashed permutations of the strata per dimension) and Owen-scrambled Sobol
//! (Burley 2020, "Practical Hash-based Owen Scrambling", via `sobol_burley`), one
//! differently scrambled sequence per pixel. Every value depends only on (pixel, sample index, dimension, seed), so an
//! image is the same whatever the number of threads.

use super::rng::{hash, mix64, SplitMix64};
use glam::Vec2;

/// Which sample generator to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    Independent,
    /// Jittered strata `x * y` per pixel; `jitter` false puts samples at stratum centres.
    Stratified {
        x: u32,
        y: u32,
        jitter: bool,
    },
    /// Owen-scrambled Sobol with a per-pixel scramble seed.
    Sobol,
}

/// Sample generator state for one pixel sample.
#[derive(Clone, Debug)]
pub struct Sampler {
    kind: SamplerKind,
    spp: u32,
    seed: u64,
    pixel: (u32, u32),
    pixel_hash: u64,
    index: u32,
    dim: u32,
    rng: SplitMix64,
}

impl Sampler {
    pub fn new(kind: SamplerKind, spp: u32, seed: u64) -> Self {
        let spp = match kind {
            SamplerKind::Stratified { x, y, .. } => x * y,
            _ => spp.max(1),
        };
        Self {
            kind,
            spp,
            seed,
            pixel: (0, 0),
            pixel_hash: 0,
            index: 0,
            dim: 0,
            rng: SplitMix64::default(),
        }
    }

    /// The independent sampler's stream state, from which the wavefront integrator
    /// draws the sample's remaining dimensions in step with [`Sampler::get_1d`] and
    /// [`Sampler::get_2d`].
    #[inline]
    pub fn rng_state(&self) -> u64 {
        self.rng.state()
    }

    /// Positions the generator at sample `index` of pixel `p`.
    #[inline]
    pub fn start_pixel_sample(&mut self, p: (u32, u32), index: u32) {
        if p != self.pixel || self.pixel_hash == 0 {
            self.pixel = p;
            self.pixel_hash = hash(&[p.0 as u64, p.1 as u64, self.seed]) | 1;
        }
        self.index = index;
        self.dim = 0;
        if !matches!(self.kind, SamplerKind::Sobol) {
            // A fresh stream per pixel sample, started at a hash of (pixel, index, seed):
            // O(1), where skipping a shared stream ahead costs ~20 multiplies.
            self.rng = SplitMix64::new(mix64(
                self.pixel_hash ^ mix64(((index as u64) << 32) ^ self.seed),
            ));
        }
    }

    /// The next dimension. The independent sampler's case is inlined into the
    /// integrators (it is a handful of instructions, called several times a bounce);
    /// the others stay out of line.
    #[inline(always)]
    pub fn get_1d(&mut self) -> f32 {
        if self.kind == SamplerKind::Independent {
            self.dim += 1;
            return self.rng.uniform();
        }
        self.get_1d_structured()
    }

    #[inline(never)]
    fn get_1d_structured(&mut self) -> f32 {
        let d = self.dim;
        self.dim += 1;
        match self.kind {
            SamplerKind::Independent => unreachable!("get_1d draws it"),
            SamplerKind::Stratified { jitter, .. } => {
                let h = mix64(self.pixel_hash ^ (d as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
                let stratum = permutation_element(self.index, self.spp, h as u32);
                let delta = if jitter { self.rng.uniform() } else { 0.5 };
                ((stratum as f32 + delta) / self.spp as f32).min(ONE_MINUS_EPSILON)
            }
            SamplerKind::Sobol => self.sobol(d),
        }
    }

    /// The next two dimensions (see `get_1d`).
    #[inline(always)]
    pub fn get_2d(&mut self) -> Vec2 {
        if self.kind == SamplerKind::Independent {
            self.dim += 2;
            let (a, b) = self.rng.uniform2();
            return Vec2::new(a, b);
        }
        self.get_2d_structured()
    }

    #[inline(never)]
    fn get_2d_structured(&mut self) -> Vec2 {
        match self.kind {
            SamplerKind::Stratified { x, y, jitter } => {
                let d = self.dim;
                self.dim += 2;
                let h = mix64(self.pixel_hash ^ (d as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
                let stratum = permutation_element(self.index, self.spp, h as u32);
                let (sx, sy) = (stratum % x, stratum / x);
                let (dx, dy) = if jitter {
                    (self.rng.uniform(), self.rng.uniform())
                } else {
                    (0.5, 0.5)
                };
                Vec2::new(
                    ((sx as f32 + dx) / x as f32).min(ONE_MINUS_EPSILON),
                    ((sy as f32 + dy) / y as f32).min(ONE_MINUS_EPSILON),
                )
            }
            SamplerKind::Independent => unreachable!("get_2d draws it"),
            SamplerKind::Sobol => {
                let a = self.get_1d();
                let b = self.get_1d();
                Vec2::new(a, b)
            }
        }
    }

    /// The 2D sample that places the camera sample in the pixel.
    #[inline]
    pub fn get_pixel_2d(&mut self) -> Vec2 {
        self.get_2d()
    }

    #[inline]
    fn sobol(&self, d: u32) -> f32 {
        // sobol_burley has 256 dimensions; higher ones reuse them with a fresh scramble.
        let set = d / sobol_burley::NUM_DIMENSIONS;
        let dim = d % sobol_burley::NUM_DIMENSIONS;
        let seed = mix64(self.pixel_hash ^ (set as u64) << 32) as u32;
        sobol_burley::sample(self.index, dim, seed).min(ONE_MINUS_EPSILON)
    }
}

/// The largest f32 below 1.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// Element `i` of a pseudo-random permutation of 0..n chosen by `seed` (Kensler 2013,
/// "Correlated Multi-Jittered Sampling"), without storing the permutation.
pub fn permutation_element(mut i: u32, n: u32, seed: u32) -> u32 {
    if n <= 1 {
        return 0;
    }
    let mut w = n - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= seed;
        i = i.wrapping_mul(0xe170_893d);
        i ^= seed >> 16;
        i ^= (i & w) >> 4;
        i ^= seed >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= seed >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | seed >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < n {
            break;
        }
    }
    (i.wrapping_add(seed)) % n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutation_is_a_permutation() {
        for n in [1u32, 2, 7, 16, 100] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let e = permutation_element(i, n, 0xdead_beef);
                assert!(!seen[e as usize]);
                seen[e as usize] = true;
            }
        }
    }

    #[test]
    fn stratified_covers_each_stratum_once() {
        let mut s = Sampler::new(
            SamplerKind::Stratified {
                x: 4,
                y: 4,
                jitter: true,
            },
            16,
            3,
        );
        let mut hit = [0; 16];
        for i in 0..16 {
            s.start_pixel_sample((5, 9), i);
            let u = s.get_2d();
            hit[(u.x * 4.0) as usize + 4 * (u.y * 4.0) as usize] += 1;
        }
        assert!(hit.iter().all(|&h| h == 1), "{hit:?}");
    }

    #[test]
    fn samplers_are_deterministic_and_in_range() {
        for kind in [
            SamplerKind::Independent,
            SamplerKind::Sobol,
            SamplerKind::Stratified {
                x: 2,
                y: 2,
                jitter: true,
            },
        ] {
            let mut a = Sampler::new(kind, 4, 11);
            let mut b = Sampler::new(kind, 4, 11);
            for i in 0..4 {
                a.start_pixel_sample((3, 4), i);
                b.start_pixel_sample((3, 4), i);
                for _ in 0..300 {
                    let (x, y) = (a.get_1d(), b.get_1d());
                    assert_eq!(x, y);
                    assert!((0.0..1.0).contains(&x));
                }
            }
        }
    }

    #[test]
    fn sobol_mean_converges_fast() {
        // Owen-scrambled Sobol integrates a smooth 1D function with error far below
        // Monte Carlo's 1/sqrt(n).
        let mut s = Sampler::new(SamplerKind::Sobol, 1024, 0);
        let mut sum = 0.0f64;
        for i in 0..1024 {
            s.start_pixel_sample((1, 1), i);
            let _ = s.get_1d();
            let u = s.get_1d() as f64;
            sum += u * u;
        }
        assert!((sum / 1024.0 - 1.0 / 3.0).abs() < 1e-3);
    }
}
