//! pbrt-v4's procedural "cloud" medium density (`media.h`, `CloudMedium`), built from
//! Perlin's improved gradient noise (Perlin 2002, as pbrt-v4 `util/noise.cpp`).
//!
//! Scene parameters and pbrt-v4's defaults: `density` 1, `wispiness` 1, `frequency` 5,
//! `p0` (0,0,0) and `p1` (1,1,1) for the medium's bounds (plus the medium's own
//! `sigma_a`, `sigma_s`, `g`). The density is evaluated at medium-space points as given
//! (not relative to the bounds), thins out with height and is clamped to [0, 1], so
//! pbrt-v4 uses a single majorant of sigma_t over the whole box.

use glam::Vec3;

use super::DensityField;
use crate::geometry::Bounds3;

/// pbrt-v4's `cloud` density with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudDensity {
    /// Overall density scale (`density`).
    pub density: f32,
    /// Strength of the domain warp that makes wisps (`wispiness`).
    pub wispiness: f32,
    /// Base noise frequency (`frequency`).
    pub frequency: f32,
    /// The medium's box (`p0`, `p1`).
    pub bounds: Bounds3,
}

impl Default for CloudDensity {
    fn default() -> Self {
        Self {
            density: 1.0,
            wispiness: 1.0,
            frequency: 5.0,
            bounds: Bounds3 {
                min: Vec3::ZERO,
                max: Vec3::ONE,
            },
        }
    }
}

impl CloudDensity {
    /// The density at medium-space `p`, in [0, 1].
    pub fn eval(&self, p: Vec3) -> f32 {
        let mut pp = self.frequency * p;
        if self.wispiness > 0.0 {
            // Warp the lookup point by the noise gradient for wisps.
            let (mut omega, mut lambda) = (0.05 * self.wispiness, 10.0f32);
            for _ in 0..2 {
                pp += omega * dnoise(lambda * pp);
                omega *= 0.5;
                lambda *= 1.99;
            }
        }
        // Five octaves of noise.
        let mut d = 0.0;
        let (mut omega, mut lambda) = (0.5f32, 1.0f32);
        for _ in 0..5 {
            d += omega * noise(lambda * pp);
            omega *= 0.5;
            lambda *= 1.99;
        }
        // Thinner with altitude; solid below y = 0.5 - 0.5.
        let d = ((1.0 - p.y) * 4.5 * self.density * d).clamp(0.0, 1.0);
        let d = d + 2.0 * (0.5 - p.y).max(0.0);
        let d = d.clamp(0.0, 1.0);
        if d.is_nan() {
            0.0
        } else {
            d
        }
    }
}

impl DensityField for CloudDensity {
    fn density(&self, p: Vec3) -> f32 {
        self.eval(p)
    }
    fn max_density(&self, _b: Bounds3) -> f32 {
        // The density is clamped to [0, 1]; pbrt-v4 uses this bound everywhere.
        1.0
    }
}

/// Ken Perlin's permutation of 0..256 (the reference implementation's table).
const PERM: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69,
    142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219,
    203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60, 211, 133, 230,
    220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216, 80, 73, 209, 76,
    132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173,
    186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163,
    70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232,
    178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162,
    241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204,
    176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141,
    128, 195, 78, 66, 215, 61, 156, 180,
];

#[inline]
fn perm(i: i32) -> i32 {
    // The doubled table of the reference code, indexed with i < 512.
    PERM[(i & 255) as usize] as i32
}

#[inline]
fn grad(x: i32, y: i32, z: i32, dx: f32, dy: f32, dz: f32) -> f32 {
    let h = perm(perm(perm(x) + y) + z) & 15;
    let u = if h < 8 || h == 12 || h == 13 { dx } else { dy };
    let v = if h < 4 || h == 12 || h == 13 { dy } else { dz };
    (if h & 1 != 0 { -u } else { u }) + (if h & 2 != 0 { -v } else { v })
}

#[inline]
fn fade(t: f32) -> f32 {
    let t3 = t * t * t;
    6.0 * t3 * t * t - 15.0 * t3 * t + 10.0 * t3
}

#[inline]
fn lerp(t: f32, a: f32, b: f32) -> f32 {
    (1.0 - t) * a + t * b
}

/// Perlin gradient noise, in about [-1, 1] and zero at integer lattice points.
pub fn noise(p: Vec3) -> f32 {
    // Keep the lattice coordinates within i32 range.
    let m = (1u32 << 30) as f32;
    let (x, y, z) = (p.x % m, p.y % m, p.z % m);
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return 0.0;
    }
    let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
    let (dx, dy, dz) = (x - fx, y - fy, z - fz);
    let (ix, iy, iz) = (fx as i32 & 255, fy as i32 & 255, fz as i32 & 255);
    let w000 = grad(ix, iy, iz, dx, dy, dz);
    let w100 = grad(ix + 1, iy, iz, dx - 1.0, dy, dz);
    let w010 = grad(ix, iy + 1, iz, dx, dy - 1.0, dz);
    let w110 = grad(ix + 1, iy + 1, iz, dx - 1.0, dy - 1.0, dz);
    let w001 = grad(ix, iy, iz + 1, dx, dy, dz - 1.0);
    let w101 = grad(ix + 1, iy, iz + 1, dx - 1.0, dy, dz - 1.0);
    let w011 = grad(ix, iy + 1, iz + 1, dx, dy - 1.0, dz - 1.0);
    let w111 = grad(ix + 1, iy + 1, iz + 1, dx - 1.0, dy - 1.0, dz - 1.0);
    let (wx, wy, wz) = (fade(dx), fade(dy), fade(dz));
    let y0 = lerp(wy, lerp(wx, w000, w100), lerp(wx, w010, w110));
    let y1 = lerp(wy, lerp(wx, w001, w101), lerp(wx, w011, w111));
    lerp(wz, y0, y1)
}

/// A forward-difference gradient of [`noise`] (pbrt-v4's `DNoise`, step 0.01).
pub fn dnoise(p: Vec3) -> Vec3 {
    const DELTA: f32 = 0.01;
    let n = noise(p);
    Vec3::new(
        noise(p + Vec3::new(DELTA, 0.0, 0.0)) - n,
        noise(p + Vec3::new(0.0, DELTA, 0.0)) - n,
        noise(p + Vec3::new(0.0, 0.0, DELTA)) - n,
    ) / DELTA
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize) -> impl Iterator<Item = Vec3> {
        let mut s = 12345u64;
        (0..n).map(move |_| {
            let mut u = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 40) as f32 / (1u64 << 24) as f32
            };
            Vec3::new(u() * 1.4 - 0.2, u() * 1.4 - 0.2, u() * 1.4 - 0.2)
        })
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut seen = [false; 256];
        for &p in PERM.iter() {
            assert!(!seen[p as usize]);
            seen[p as usize] = true;
        }
    }

    #[test]
    fn noise_vanishes_on_the_lattice_and_stays_bounded() {
        for (i, j, k) in [(0, 0, 0), (1, 2, 3), (-4, 7, 250), (300, -1, 9)] {
            assert_eq!(noise(Vec3::new(i as f32, j as f32, k as f32)), 0.0);
        }
        let mut nonzero = 0;
        for p in points(2000) {
            let n = noise(p * 7.3);
            assert!(n.abs() <= 1.5, "{n}");
            nonzero += (n.abs() > 1e-3) as usize;
        }
        assert!(nonzero > 1500);
        // Continuity across a lattice plane.
        let a = noise(Vec3::new(0.999_99, 0.3, 0.6));
        let b = noise(Vec3::new(1.000_01, 0.3, 0.6));
        assert!((a - b).abs() < 1e-3);
        assert_eq!(noise(Vec3::splat(f32::NAN)), 0.0);
    }

    #[test]
    fn noise_by_hand_near_the_origin() {
        // Near the origin only the w000 corner matters: noise ~ grad(0,0,0) . d.
        // perm(perm(perm(0) + 0) + 0) = perm(perm(151)) = perm(17) = 36, & 15 = 4:
        // u = dx, v = dz, neither negated.
        let e = 1e-3;
        let n = noise(Vec3::new(e, 2.0 * e, 3.0 * e));
        assert!((n - 4.0 * e).abs() < 1e-6, "{n}");
    }

    #[test]
    fn cloud_density_in_range_and_deterministic() {
        let c = CloudDensity::default();
        let mut sum = 0.0;
        let mut n = 0;
        for p in points(3000) {
            let d = c.density(p);
            assert!((0.0..=1.0).contains(&d));
            assert_eq!(d, c.density(p));
            assert!(d <= c.max_density(c.bounds));
            sum += d;
            n += 1;
        }
        let mean = sum / n as f32;
        assert!(mean > 0.05 && mean < 0.95, "{mean}");
        // Solid at and below y = 0, whatever the noise.
        for p in points(200) {
            assert_eq!(c.density(Vec3::new(p.x, -p.y.abs() - 1e-3, p.z)), 1.0);
        }
        // Zero density scale leaves only the ground layer.
        let thin = CloudDensity { density: 0.0, ..c };
        assert_eq!(thin.density(Vec3::new(0.3, 0.7, 0.2)), 0.0);
        assert!((thin.density(Vec3::new(0.3, 0.25, 0.2)) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn wispiness_changes_the_field() {
        let a = CloudDensity::default();
        let b = CloudDensity {
            wispiness: 0.0,
            ..a
        };
        let differ = points(500)
            .filter(|&p| p.y > 0.5 && (a.density(p) - b.density(p)).abs() > 1e-4)
            .count();
        assert!(differ > 20, "{differ}");
    }
}
