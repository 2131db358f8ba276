//! Perlin noise and its sums (pbrt-v4 `util/noise.cpp`): `Noise`, `DNoise`, `FBm` and
//! `Turbulence`, used by the procedural textures and the `cloud` medium.
//!
//! The lattice noise is pbrt's: Ken Perlin's permutation of 0..256 (read as pbrt's
//! doubled table), pbrt's `Grad` (the low four bits of the hash pick one of twelve edge
//! gradients, four of them twice) and the quintic fade 6t^5 - 15t^4 + 10t^3. It is zero
//! on the integer lattice and repeats every 256 units.
//!
//! `fbm` and `turbulence` pick their octave count from the texture-space differentials
//! as pbrt does. prism has no ray differentials and passes zero ones, which gives pbrt's
//! full `max_octaves` (log2 of 0 is -inf, so the count is clamped from +inf to the
//! maximum); both functions also take non-zero differentials, so that the fading
//! partial octave can be tested.

use glam::Vec3;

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

/// pbrt's doubled table at `i` (every index the lattice forms is below 512).
#[inline]
fn perm(i: i32) -> i32 {
    PERM[(i & 255) as usize] as i32
}

/// The dot product of the corner's gradient with the offset from that corner (pbrt's
/// `Grad`).
#[inline]
fn grad(x: i32, y: i32, z: i32, dx: f32, dy: f32, dz: f32) -> f32 {
    let h = perm(perm(perm(x) + y) + z) & 15;
    let u = if h < 8 || h == 12 || h == 13 { dx } else { dy };
    let v = if h < 4 || h == 12 || h == 13 { dy } else { dz };
    (if h & 1 != 0 { -u } else { u }) + (if h & 2 != 0 { -v } else { v })
}

/// pbrt's `NoiseWeight`, 6t^5 - 15t^4 + 10t^3, with its powers formed as pbrt's
/// `Pow<n>` forms them.
#[inline]
fn noise_weight(t: f32) -> f32 {
    let t2 = t * t;
    let t4 = t2 * t2;
    6.0 * (t4 * t) - 15.0 * t4 + 10.0 * (t2 * t)
}

/// pbrt's `Lerp`: (1 - t) a + t b.
#[inline]
fn lerp(t: f32, a: f32, b: f32) -> f32 {
    (1.0 - t) * a + t * b
}

/// pbrt's `SmoothStep` of `x` over [a, b].
#[inline]
fn smooth_step(x: f32, a: f32, b: f32) -> f32 {
    if a == b {
        return if x < a { 0.0 } else { 1.0 };
    }
    let t = pbrt_clamp((x - a) / (b - a), 0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// pbrt's `Clamp`, which (unlike `f32::clamp`) takes any bounds and maps +inf to `hi`.
#[inline]
fn pbrt_clamp(v: f32, lo: f32, hi: f32) -> f32 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// Perlin gradient noise at `p` (pbrt-v4 `Noise`), in about [-1, 1] and zero at integer
/// lattice points. A non-finite coordinate gives 0 (pbrt's result would be undefined).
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
    let (wx, wy, wz) = (noise_weight(dx), noise_weight(dy), noise_weight(dz));
    let x00 = lerp(wx, w000, w100);
    let x10 = lerp(wx, w010, w110);
    let x01 = lerp(wx, w001, w101);
    let x11 = lerp(wx, w011, w111);
    let y0 = lerp(wy, x00, x10);
    let y1 = lerp(wy, x01, x11);
    lerp(wz, y0, y1)
}

/// pbrt's two-argument `Noise(x, y)`, whose `z` defaults to 0.5.
#[inline]
pub fn noise2(x: f32, y: f32) -> f32 {
    noise(Vec3::new(x, y, 0.5))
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

/// The (fractional) number of octaves pbrt sums for a footprint of `dpdx`, `dpdy`:
/// `clamp(-1 - log2(len^2) / 2, 0, max_octaves)`. Zero differentials make the argument
/// +inf, so the count is `max_octaves` (0 for a negative maximum, as pbrt's clamp of
/// +inf to [0, max] returns max and the loops below then do nothing).
#[inline]
fn octave_count(dpdx: Vec3, dpdy: Vec3, max_octaves: i32) -> (f32, i32) {
    let len2 = dpdx.length_squared().max(dpdy.length_squared());
    let n = pbrt_clamp(-1.0 - len2.log2() / 2.0, 0.0, max_octaves as f32);
    (n, n.floor() as i32)
}

/// Fractional Brownian motion (pbrt-v4 `FBm`): `sum_i omega^i noise(1.99^i p)` over the
/// octaves the footprint allows, the last one faded in by a smooth step of the
/// fractional octave count.
pub fn fbm(p: Vec3, dpdx: Vec3, dpdy: Vec3, omega: f32, max_octaves: i32) -> f32 {
    let (n, n_int) = octave_count(dpdx, dpdy, max_octaves);
    let (mut sum, mut lambda, mut o) = (0.0f32, 1.0f32, 1.0f32);
    for _ in 0..n_int {
        sum += o * noise(lambda * p);
        lambda *= 1.99;
        o *= omega;
    }
    // The partial octave. Its weight is 0 at a whole octave count (always, without
    // differentials), and adding o * 0 * noise changes nothing, so the lookup is skipped.
    let w = smooth_step(n - n_int as f32, 0.3, 0.7);
    if w != 0.0 {
        sum += o * w * noise(lambda * p);
    }
    sum
}

/// Turbulence (pbrt-v4 `Turbulence`): as [`fbm`] of |noise|, with the octaves the
/// footprint leaves out counted at their average 0.2 each. As in pbrt the partial
/// octave's term is `o lerp(w, 0.2, |noise|)`, so at a whole octave count (w = 0) it adds
/// `0.2 omega^n` even when all `max_octaves` were summed: one octave gives
/// `|noise(p)| + 0.2 omega`.
pub fn turbulence(p: Vec3, dpdx: Vec3, dpdy: Vec3, omega: f32, max_octaves: i32) -> f32 {
    let (n, n_int) = octave_count(dpdx, dpdy, max_octaves);
    let (mut sum, mut lambda, mut o) = (0.0f32, 1.0f32, 1.0f32);
    for _ in 0..n_int {
        sum += o * noise(lambda * p).abs();
        lambda *= 1.99;
        o *= omega;
    }
    let w = smooth_step(n - n_int as f32, 0.3, 0.7);
    // lerp(0, 0.2, x) = 0.2 exactly for the finite |noise|, so it need not be looked up.
    let partial = if w != 0.0 {
        lerp(w, 0.2, noise(lambda * p).abs())
    } else {
        0.2
    };
    sum += o * partial;
    for _ in n_int..max_octaves {
        sum += o * 0.2;
        o *= omega;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pseudo-random points in [-0.2, 1.2)^3.
    fn points(n: usize) -> impl Iterator<Item = Vec3> {
        let mut r = crate::sampling::Pcg32::new(12345, 1);
        (0..n).map(move |_| Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 1.4 - 0.2)
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut seen = [false; 256];
        for &p in PERM.iter() {
            assert!(!seen[p as usize]);
            seen[p as usize] = true;
        }
        // The first and last entries of Perlin's table.
        assert_eq!((PERM[0], PERM[1], PERM[255]), (151, 160, 180));
    }

    /// An independent evaluation of pbrt's noise in f64: the doubled table built
    /// explicitly, the sixteen gradients pbrt's `Grad` selects written out as vectors,
    /// and the trilinear blend as a sum of eight weighted corner terms.
    fn reference_noise(p: [f64; 3]) -> f64 {
        let mut table = [0usize; 512];
        for (i, t) in table.iter_mut().enumerate() {
            *t = PERM[i % 256] as usize;
        }
        // h -> gradient: h < 8 uses (x, y) or (x, z); 8..12 and 14, 15 use (y, z);
        // 12 and 13 repeat (x, y); bit 0 negates the first component, bit 1 the second.
        const G: [[f64; 3]; 16] = [
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
            [-1.0, -1.0, 0.0],
            [1.0, 0.0, 1.0],
            [-1.0, 0.0, 1.0],
            [1.0, 0.0, -1.0],
            [-1.0, 0.0, -1.0],
            [0.0, 1.0, 1.0],
            [0.0, -1.0, 1.0],
            [0.0, 1.0, -1.0],
            [0.0, -1.0, -1.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
            [0.0, 1.0, -1.0],
            [0.0, -1.0, -1.0],
        ];
        let fade = |t: f64| 6.0 * t.powi(5) - 15.0 * t.powi(4) + 10.0 * t.powi(3);
        let cell = p.map(|c| c.floor());
        let d = [p[0] - cell[0], p[1] - cell[1], p[2] - cell[2]];
        let i = cell.map(|c| (c as i64).rem_euclid(256) as usize);
        let mut sum = 0.0;
        for corner in 0..8 {
            let o = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
            let h = table[table[table[i[0] + o[0]] + i[1] + o[1]] + i[2] + o[2]] & 15;
            let mut dot = 0.0;
            let mut weight = 1.0;
            for a in 0..3 {
                dot += G[h][a] * (d[a] - o[a] as f64);
                let w = fade(d[a]);
                weight *= if o[a] == 1 { w } else { 1.0 - w };
            }
            sum += weight * dot;
        }
        sum
    }

    #[test]
    fn noise_matches_pbrts_formulas_by_hand() {
        // At a cell centre every corner weighs 1/8. For the cell at the origin the hashes
        // are 4, 6, 12, 0, 7, 4, 14, 3 for corners (0,0,0), (1,0,0), (0,1,0), (1,1,0),
        // (0,0,1), (1,0,1), (0,1,1), (1,1,1) (e.g. perm[perm[perm[0]]] = perm[perm[151]]
        // = perm[17] = 36, and 36 & 15 = 4: gradient (1, 0, 1)), whose dot products with
        // the offsets (+-0.5 each) are 1, -1, 0, -1, 0, -1, 0, 1: a sum of -1, so -1/8.
        assert_eq!(noise(Vec3::splat(0.5)), -0.125);
        assert_eq!(reference_noise([0.5; 3]), -0.125);
        // Off-centre points in other cells, one with negative coordinates, and pbrt's
        // two-argument form (z = 0.5).
        for p in [[1.25, 2.75, 0.6], [-0.3, 4.1, 7.7], [300.6, -17.2, 0.05]] {
            let want = reference_noise(p);
            let got = noise(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
            assert!((got as f64 - want).abs() < 1e-5, "{p:?}: {got} vs {want}");
        }
        // The same value worked through by hand from the corner terms.
        assert!((noise(Vec3::new(1.25, 2.75, 0.6)) - 0.663_203_56).abs() < 1e-5);
        let want = reference_noise([3.5, 7.5, 0.5]);
        assert!((noise2(3.5, 7.5) as f64 - want).abs() < 1e-6);
        // Every point of a sample agrees with the reference.
        for p in points(500) {
            let q = p * 9.7 - Vec3::splat(3.0);
            let want = reference_noise([q.x as f64, q.y as f64, q.z as f64]);
            assert!((noise(q) as f64 - want).abs() < 1e-5, "{q}");
        }
    }

    #[test]
    fn noise_vanishes_on_the_lattice_is_continuous_and_bounded() {
        for (i, j, k) in [(0, 0, 0), (1, 2, 3), (-4, 7, 250), (300, -1, 9)] {
            assert_eq!(noise(Vec3::new(i as f32, j as f32, k as f32)), 0.0);
        }
        let mut nonzero = 0;
        for p in points(2000) {
            let n = noise(p * 7.3);
            // The fade-weighted sum of dot products with these gradients stays within
            // [-1, 1] in practice; 1.5 is a loose bound.
            assert!(n.abs() <= 1.5, "{n}");
            nonzero += (n.abs() > 1e-3) as usize;
        }
        assert!(nonzero > 1500);
        // Continuity across lattice planes in each axis, and within a cell.
        for (a, b) in [
            (Vec3::new(0.999_99, 0.3, 0.6), Vec3::new(1.000_01, 0.3, 0.6)),
            (Vec3::new(0.4, 2.999_99, 0.6), Vec3::new(0.4, 3.000_01, 0.6)),
            (
                Vec3::new(0.4, 0.3, -0.000_01),
                Vec3::new(0.4, 0.3, 0.000_01),
            ),
        ] {
            assert!((noise(a) - noise(b)).abs() < 1e-3, "{a} {b}");
        }
        for p in points(200) {
            let q = p * 5.0;
            let e = Vec3::new(1e-4, -1e-4, 1e-4);
            // The gradient is at most a few units, so a 1e-4 step moves it little.
            assert!((noise(q) - noise(q + e)).abs() < 2e-3, "{q}");
        }
        assert_eq!(noise(Vec3::splat(f32::NAN)), 0.0);
        assert_eq!(noise(Vec3::new(f32::INFINITY, 0.3, 0.2)), 0.0);
        // The lattice repeats every 256 units.
        let p = Vec3::new(0.3, 0.7, 0.1);
        assert!((noise(p) - noise(p + Vec3::new(256.0, 0.0, -512.0))).abs() < 1e-4);
    }

    #[test]
    fn one_octave_is_the_noise_itself() {
        let z = Vec3::ZERO;
        for p in points(100) {
            let q = p * 3.1;
            let n = noise(q);
            // Without differentials FBm sums exactly max_octaves octaves.
            assert_eq!(fbm(q, z, z, 0.5, 1), n);
            assert_eq!(fbm(q, z, z, 0.7, 0), 0.0);
            // Turbulence adds pbrt's 0.2 omega^n for the (empty) partial octave.
            assert_eq!(turbulence(q, z, z, 0.5, 1), n.abs() + 0.5 * 0.2);
            assert_eq!(turbulence(q, z, z, 0.5, 0), 0.2);
            // Two octaves: the second at 1.99 p, weighted omega.
            let two = n + 0.25 * noise(1.99 * q);
            assert!((fbm(q, z, z, 0.25, 2) - two).abs() < 1e-6);
            let two = n.abs() + 0.25 * noise(1.99 * q).abs() + 0.0625 * 0.2;
            assert!((turbulence(q, z, z, 0.25, 2) - two).abs() < 1e-6);
            // A negative maximum sums nothing (pbrt's clamp gives n = max < 0).
            assert_eq!(fbm(q, z, z, 0.5, -3), 0.0);
            assert_eq!(turbulence(q, z, z, 0.5, -3), 0.2);
        }
    }

    #[test]
    fn the_footprint_fades_octaves_as_pbrt() {
        let p = Vec3::new(0.37, 1.61, 2.23);
        // |dp|^2 = 1/32: n = -1 + 5/2 = 1.5, one whole octave and a partial one whose
        // smooth-step weight at 0.5 over [0.3, 0.7] is 0.5.
        let d = Vec3::new((1.0f32 / 32.0).sqrt(), 0.0, 0.0);
        let (n0, n1) = (noise(p), noise(1.99 * p));
        let want = n0 + 0.5 * 0.5 * n1;
        assert!((fbm(p, d, Vec3::ZERO, 0.5, 8) - want).abs() < 1e-5);
        // Turbulence: |n0| + o lerp(0.5, 0.2, |n1|), then 0.2 omega^i for i = 1..7 (pbrt's
        // loop over the missing octaves starts at the partial one).
        let missing: f32 = (1..8).map(|i| 0.5f32.powi(i) * 0.2).sum();
        let want = n0.abs() + 0.5 * (0.5 * 0.2 + 0.5 * n1.abs()) + missing;
        assert!((turbulence(p, d, Vec3::ZERO, 0.5, 8) - want).abs() < 1e-5);
        // A footprint of a unit or more leaves no octaves (n clamped to 0).
        assert_eq!(fbm(p, Vec3::X, Vec3::Y, 0.5, 8), 0.0);
        // Zero differentials: all octaves, finite.
        let full = fbm(p, Vec3::ZERO, Vec3::ZERO, 0.5, 8);
        let sum: f32 = (0..8)
            .map(|i| 0.5f32.powi(i) * noise(1.99f32.powi(i) * p))
            .sum();
        assert!(
            full.is_finite() && (full - sum).abs() < 1e-4,
            "{full} {sum}"
        );
    }

    #[test]
    fn dnoise_is_the_forward_difference() {
        let p = Vec3::new(0.3, 0.2, 0.9);
        let g = dnoise(p);
        let n = noise(p);
        assert!((g.x - (noise(p + Vec3::new(0.01, 0.0, 0.0)) - n) / 0.01).abs() < 1e-4);
        assert!(g.is_finite());
    }
}
