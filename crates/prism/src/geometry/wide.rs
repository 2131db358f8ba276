//! `f32` vectors as wide as the build's widest registers, for the accelerator's leaf
//! test ([`F32xN`] of [`LANES`] lanes, masks [`MaskN`]).
//!
//! With AVX-512 (F and DQ) a value is one 512-bit register of 16 lanes; with AVX (any
//! x86-64 of the last decade; this repository builds with `target-cpu=native`) one
//! 256-bit register of 8; elsewhere 8 lanes in two glam `Vec4`s. Every
//! representation performs the same IEEE single-precision operations lane by lane (no
//! fused multiply-adds), so a computation gives bit-identical results on any of them:
//! only the speed (and, through [`LANES`], the grouping of the work) differs.
//! Comparisons are ordered (any comparison with a NaN lane is false), with the same
//! results as glam's.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

/// Lanes of an [`F32xN`]: 16 on AVX-512 builds, 8 otherwise.
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512dq"
))]
pub const LANES: usize = 16;
/// Lanes of an [`F32xN`]: 16 on AVX-512 builds, 8 otherwise.
#[cfg(not(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512dq"
)))]
pub const LANES: usize = 8;

#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512dq"
))]
mod imp {
    //! SAFETY (every `unsafe` block here): this module is compiled only when the whole
    //! build targets CPUs with AVX-512 F and DQ (the `cfg` above), so their intrinsics
    //! can run; the loads and stores go through references to 16 `f32`, unaligned.
    use super::LANES;
    use std::arch::x86_64::*;

    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct F(pub __m512);

    /// One bit per lane, as the comparisons give it.
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct M(pub u16);

    #[inline(always)]
    pub fn splat(x: f32) -> F {
        F(unsafe { _mm512_set1_ps(x) })
    }
    #[inline(always)]
    pub fn load(a: &[f32; LANES]) -> F {
        F(unsafe { _mm512_loadu_ps(a.as_ptr()) })
    }
    #[inline(always)]
    pub fn store(v: F) -> [f32; LANES] {
        let mut out = [0.0; LANES];
        unsafe { _mm512_storeu_ps(out.as_mut_ptr(), v.0) };
        out
    }
    #[inline(always)]
    pub fn add(a: F, b: F) -> F {
        F(unsafe { _mm512_add_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn sub(a: F, b: F) -> F {
        F(unsafe { _mm512_sub_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn mul(a: F, b: F) -> F {
        F(unsafe { _mm512_mul_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn div(a: F, b: F) -> F {
        F(unsafe { _mm512_div_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn eq(a: F, b: F) -> M {
        M(unsafe { _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(a.0, b.0) })
    }
    #[inline(always)]
    pub fn lt(a: F, b: F) -> M {
        M(unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a.0, b.0) })
    }
    #[inline(always)]
    pub fn le(a: F, b: F) -> M {
        M(unsafe { _mm512_cmp_ps_mask::<_CMP_LE_OQ>(a.0, b.0) })
    }
    #[inline(always)]
    pub fn and(a: M, b: M) -> M {
        M(a.0 & b.0)
    }
    #[inline(always)]
    pub fn or(a: M, b: M) -> M {
        M(a.0 | b.0)
    }
    #[inline(always)]
    pub fn not(a: M) -> M {
        M(!a.0)
    }
    #[inline(always)]
    pub fn bitmask(a: M) -> u32 {
        a.0 as u32
    }
    /// The lanes whose sign bits differ.
    #[inline(always)]
    pub fn sign_xor(a: F, b: F) -> M {
        M(unsafe { _mm512_movepi32_mask(_mm512_castps_si512(_mm512_xor_ps(a.0, b.0))) })
    }
}

#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx",
    not(all(target_feature = "avx512f", target_feature = "avx512dq"))
))]
mod imp {
    //! SAFETY (every `unsafe` block here): this module is compiled only when the whole
    //! build targets CPUs with AVX (the `cfg` above), so the AVX intrinsics can run; the
    //! loads and stores go through references to eight `f32`, unaligned.
    use super::LANES;
    use std::arch::x86_64::*;

    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct F(pub __m256);

    /// A lane is true when its sign bit is set (see [`super::MaskN`]).
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct M(pub __m256);

    #[inline(always)]
    pub fn splat(x: f32) -> F {
        F(unsafe { _mm256_set1_ps(x) })
    }
    #[inline(always)]
    pub fn load(a: &[f32; LANES]) -> F {
        F(unsafe { _mm256_loadu_ps(a.as_ptr()) })
    }
    #[inline(always)]
    pub fn store(v: F) -> [f32; LANES] {
        let mut out = [0.0; LANES];
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), v.0) };
        out
    }
    #[inline(always)]
    pub fn add(a: F, b: F) -> F {
        F(unsafe { _mm256_add_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn sub(a: F, b: F) -> F {
        F(unsafe { _mm256_sub_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn mul(a: F, b: F) -> F {
        F(unsafe { _mm256_mul_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn div(a: F, b: F) -> F {
        F(unsafe { _mm256_div_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn eq(a: F, b: F) -> M {
        M(unsafe { _mm256_cmp_ps::<_CMP_EQ_OQ>(a.0, b.0) })
    }
    #[inline(always)]
    pub fn lt(a: F, b: F) -> M {
        M(unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(a.0, b.0) })
    }
    #[inline(always)]
    pub fn le(a: F, b: F) -> M {
        M(unsafe { _mm256_cmp_ps::<_CMP_LE_OQ>(a.0, b.0) })
    }
    #[inline(always)]
    pub fn and(a: M, b: M) -> M {
        M(unsafe { _mm256_and_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn or(a: M, b: M) -> M {
        M(unsafe { _mm256_or_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn not(a: M) -> M {
        M(unsafe { _mm256_xor_ps(a.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) })
    }
    #[inline(always)]
    pub fn bitmask(a: M) -> u32 {
        unsafe { _mm256_movemask_ps(a.0) as u32 }
    }
    /// The sign bits' exclusive or; a mask is read by its sign bits alone (`and`, `or`,
    /// `not` are bitwise and `bitmask` takes the sign bits).
    #[inline(always)]
    pub fn sign_xor(a: F, b: F) -> M {
        M(unsafe { _mm256_xor_ps(a.0, b.0) })
    }
}

// The portable representation: the implementation without AVX, and built in tests
// everywhere so that a SIMD build checks it against its own.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
use portable as imp;

#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "avx"))))]
#[allow(dead_code)]
mod portable {
    use super::LANES;
    use glam::{BVec4A, Vec4};

    const Q: usize = LANES / 4;

    #[derive(Clone, Copy, Debug)]
    pub struct F(pub [Vec4; Q]);

    #[derive(Clone, Copy, Debug)]
    pub struct M(pub [BVec4A; Q]);

    #[inline(always)]
    pub fn splat(x: f32) -> F {
        F([Vec4::splat(x); Q])
    }
    #[inline(always)]
    pub fn load(a: &[f32; LANES]) -> F {
        F(std::array::from_fn(|q| {
            Vec4::from_slice(&a[4 * q..4 * q + 4])
        }))
    }
    #[inline(always)]
    pub fn store(v: F) -> [f32; LANES] {
        std::array::from_fn(|i| v.0[i / 4][i % 4])
    }
    #[inline(always)]
    fn map(a: F, b: F, f: impl Fn(Vec4, Vec4) -> Vec4) -> F {
        F(std::array::from_fn(|q| f(a.0[q], b.0[q])))
    }
    #[inline(always)]
    fn cmp(a: F, b: F, f: impl Fn(Vec4, Vec4) -> BVec4A) -> M {
        M(std::array::from_fn(|q| f(a.0[q], b.0[q])))
    }
    #[inline(always)]
    pub fn add(a: F, b: F) -> F {
        map(a, b, |a, b| a + b)
    }
    #[inline(always)]
    pub fn sub(a: F, b: F) -> F {
        map(a, b, |a, b| a - b)
    }
    #[inline(always)]
    pub fn mul(a: F, b: F) -> F {
        map(a, b, |a, b| a * b)
    }
    #[inline(always)]
    pub fn div(a: F, b: F) -> F {
        map(a, b, |a, b| a / b)
    }
    #[inline(always)]
    pub fn eq(a: F, b: F) -> M {
        cmp(a, b, Vec4::cmpeq)
    }
    #[inline(always)]
    pub fn lt(a: F, b: F) -> M {
        cmp(a, b, Vec4::cmplt)
    }
    #[inline(always)]
    pub fn le(a: F, b: F) -> M {
        cmp(a, b, Vec4::cmple)
    }
    #[inline(always)]
    pub fn and(a: M, b: M) -> M {
        M(std::array::from_fn(|q| a.0[q] & b.0[q]))
    }
    #[inline(always)]
    pub fn or(a: M, b: M) -> M {
        M(std::array::from_fn(|q| a.0[q] | b.0[q]))
    }
    #[inline(always)]
    pub fn not(a: M) -> M {
        M(std::array::from_fn(|q| !a.0[q]))
    }
    #[inline(always)]
    pub fn bitmask(a: M) -> u32 {
        (0..Q).fold(0, |m, q| m | a.0[q].bitmask() << (4 * q))
    }
    #[inline(always)]
    pub fn sign_xor(a: F, b: F) -> M {
        let neg = |v: Vec4| v.cmplt(Vec4::ZERO);
        M(std::array::from_fn(|q| neg(a.0[q]) ^ neg(b.0[q])))
    }
}

/// [`LANES`] `f32` lanes.
#[derive(Clone, Copy, Debug)]
pub struct F32xN(imp::F);

/// [`LANES`] lane masks, from comparing [`F32xN`]s. On AVX builds a lane is true when its
/// sign bit is set: a comparison sets all of its bits, [`F32xN::signs_differ`] only the
/// sign bit, so masks are combined bitwise and read through their sign bits alone
/// (`bitmask`); AVX-512 keeps one bit per lane.
#[derive(Clone, Copy, Debug)]
pub struct MaskN(imp::M);

impl F32xN {
    #[inline(always)]
    pub fn splat(x: f32) -> Self {
        Self(imp::splat(x))
    }

    #[inline(always)]
    pub fn from_array(a: &[f32; LANES]) -> Self {
        Self(imp::load(a))
    }

    #[inline(always)]
    pub fn to_array(self) -> [f32; LANES] {
        imp::store(self.0)
    }

    #[inline(always)]
    pub fn cmpeq(self, o: Self) -> MaskN {
        MaskN(imp::eq(self.0, o.0))
    }

    #[inline(always)]
    pub fn cmplt(self, o: Self) -> MaskN {
        MaskN(imp::lt(self.0, o.0))
    }

    #[inline(always)]
    pub fn cmple(self, o: Self) -> MaskN {
        MaskN(imp::le(self.0, o.0))
    }

    #[inline(always)]
    pub fn cmpgt(self, o: Self) -> MaskN {
        o.cmplt(self)
    }

    #[inline(always)]
    pub fn cmpge(self, o: Self) -> MaskN {
        o.cmple(self)
    }

    /// The lanes where `self` and `o` have opposite signs, for lanes where neither is
    /// zero or NaN (elsewhere the lane is unspecified, and may differ between the
    /// representations).
    #[inline(always)]
    pub fn signs_differ(self, o: Self) -> MaskN {
        MaskN(imp::sign_xor(self.0, o.0))
    }
}

impl MaskN {
    /// Bit i set if lane i is true.
    #[inline(always)]
    pub fn bitmask(self) -> u32 {
        imp::bitmask(self.0)
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $t:ty, $imp:path) => {
        impl $tr for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                Self($imp(self.0, o.0))
            }
        }
    };
}

binop!(Add, add, F32xN, imp::add);
binop!(Sub, sub, F32xN, imp::sub);
binop!(Mul, mul, F32xN, imp::mul);
binop!(Div, div, F32xN, imp::div);
binop!(BitAnd, bitand, MaskN, imp::and);
binop!(BitOr, bitor, MaskN, imp::or);

impl Not for MaskN {
    type Output = MaskN;
    #[inline(always)]
    fn not(self) -> MaskN {
        MaskN(imp::not(self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: u32 = (1 << LANES) - 1;

    /// Every operation agrees bit for bit with the scalar one, NaN and infinities
    /// included, on whichever representation this build uses.
    #[test]
    fn lanes_match_scalar_arithmetic() {
        let vals = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            3.0e-39,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            0.1,
            7.0,
            -1e20,
        ];
        for s in 0..vals.len() {
            let a: [f32; LANES] = std::array::from_fn(|i| vals[(s + i) % vals.len()]);
            let b: [f32; LANES] = std::array::from_fn(|i| vals[(3 * s + 5 * i + 1) % vals.len()]);
            let (x, y) = (F32xN::from_array(&a), F32xN::from_array(&b));
            assert_eq!(x.to_array().map(f32::to_bits), a.map(f32::to_bits));
            let ops: [(F32xN, fn(f32, f32) -> f32); 4] = [
                (x + y, |a, b| a + b),
                (x - y, |a, b| a - b),
                (x * y, |a, b| a * b),
                (x / y, |a, b| a / b),
            ];
            for (v, f) in ops {
                let got = v.to_array();
                for i in 0..LANES {
                    let want = f(a[i], b[i]);
                    assert!(
                        got[i].to_bits() == want.to_bits() || got[i].is_nan() && want.is_nan(),
                        "lane {i}: {} vs {want}",
                        got[i]
                    );
                }
            }
            let mask = |f: fn(&f32, &f32) -> bool| {
                (0..LANES).fold(0, |m, i| m | (f(&a[i], &b[i]) as u32) << i)
            };
            assert_eq!(x.cmpeq(y).bitmask(), mask(|a, b| a == b));
            assert_eq!(x.cmplt(y).bitmask(), mask(|a, b| a < b));
            assert_eq!(x.cmple(y).bitmask(), mask(|a, b| a <= b));
            assert_eq!(x.cmpgt(y).bitmask(), mask(|a, b| a > b));
            assert_eq!(x.cmpge(y).bitmask(), mask(|a, b| a >= b));
            let (p, q) = (x.cmplt(y), x.cmpeq(y));
            let (mp, mq) = (p.bitmask(), q.bitmask());
            assert_eq!((p | q).bitmask(), mp | mq);
            assert_eq!((p & q).bitmask(), mp & mq);
            assert_eq!((!p).bitmask(), !mp & ALL);
        }
        assert_eq!(F32xN::splat(2.0).to_array(), [2.0; LANES]);
    }

    /// `signs_differ` on lanes that are neither zero nor NaN, in the representation in
    /// use and in the portable one.
    #[test]
    fn signs_differ_where_specified() {
        use super::portable as p;
        let mut rng = crate::sampling::Pcg32::new(7, 1);
        for _ in 0..2000 {
            let mut v = || {
                let x = (rng.uniform() - 0.5) * 1e3;
                if x == 0.0 {
                    1.0
                } else {
                    x
                }
            };
            let a: [f32; LANES] = std::array::from_fn(|_| v());
            let b: [f32; LANES] = std::array::from_fn(|_| v());
            let want = (0..LANES).fold(0, |m, i| m | (((a[i] < 0.0) != (b[i] < 0.0)) as u32) << i);
            let (x, y) = (F32xN::from_array(&a), F32xN::from_array(&b));
            assert_eq!(x.signs_differ(y).bitmask(), want);
            assert_eq!((!x.signs_differ(y)).bitmask(), !want & ALL);
            assert_eq!(p::bitmask(p::sign_xor(p::load(&a), p::load(&b))), want);
        }
    }

    /// The portable lanes give the same bits as the representation in use (the AVX or
    /// AVX-512 one on such a build, where the portable code is otherwise never run).
    #[test]
    fn portable_lanes_match_the_representation_in_use() {
        use super::portable as p;
        let mut rng = crate::sampling::Pcg32::new(4, 2);
        let mut v = || {
            let x = rng.uniform();
            match (x * 16.0) as u32 {
                0 => f32::NAN,
                1 => 0.0,
                2 => -0.0,
                3 => f32::INFINITY,
                _ => (x - 0.5) * 1e3,
            }
        };
        for _ in 0..2000 {
            let a: [f32; LANES] = std::array::from_fn(|_| v());
            let b: [f32; LANES] = std::array::from_fn(|_| v());
            let (x, y) = (F32xN::from_array(&a), F32xN::from_array(&b));
            let (px, py) = (p::load(&a), p::load(&b));
            let bits = |v: [f32; LANES]| v.map(|f| if f.is_nan() { u32::MAX } else { f.to_bits() });
            assert_eq!(bits((x + y).to_array()), bits(p::store(p::add(px, py))));
            assert_eq!(bits((x - y).to_array()), bits(p::store(p::sub(px, py))));
            assert_eq!(bits((x * y).to_array()), bits(p::store(p::mul(px, py))));
            assert_eq!(bits((x / y).to_array()), bits(p::store(p::div(px, py))));
            let (lt, le, eq) = (p::lt(px, py), p::le(px, py), p::eq(px, py));
            assert_eq!(x.cmplt(y).bitmask(), p::bitmask(lt));
            assert_eq!(x.cmple(y).bitmask(), p::bitmask(le));
            assert_eq!(x.cmpeq(y).bitmask(), p::bitmask(eq));
            assert_eq!(
                (!(x.cmplt(y) | x.cmpeq(y)) & x.cmple(y)).bitmask(),
                p::bitmask(p::and(p::not(p::or(lt, eq)), le))
            );
        }
    }
}
