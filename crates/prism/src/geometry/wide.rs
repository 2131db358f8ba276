//! Eight-lane `f32` vectors ([`F32x8`], masks [`M32x8`], and eight `Vec3`s in
//! structure-of-arrays form, [`V3x8`]): the accelerator's leaf test, and shading eight
//! paths at once by mirroring the scalar glam/`f32` code lane by lane.
//!
//! With AVX (any x86-64 built for a CPU that has it: this repository builds with
//! `target-cpu=native`) a value is one 256-bit register; elsewhere it is two glam `Vec4`
//! halves. Both perform the same IEEE single-precision operations lane by lane (no fused
//! multiply-adds, no approximate reciprocals or square roots), so a computation gives
//! bit-identical results on either path: only the speed differs. Each operation that
//! mirrors a scalar one (`f32::sqrt`, `Vec3::dot`, `Vec3::normalize_or`, ...) performs
//! the same operations in the same order as glam 0.30's scalar `Vec3` and `f32`, so
//! each lane's result has the scalar result's bits (NaN payloads aside; the one
//! exception is where `f32::min`/`max` itself is unspecified, see [`F32x8::min`]).
//! Comparisons are ordered (any comparison with a NaN lane is false), with the same
//! results as glam's.

use glam::Vec3;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
mod imp {
    //! SAFETY (every `unsafe` block here): this module is compiled only when the whole
    //! build targets CPUs with AVX (the `cfg` above), so the AVX intrinsics can run; the
    //! loads and stores go through references to eight `f32`, unaligned.
    use std::arch::x86_64::*;

    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct F(pub __m256);

    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct M(pub __m256);

    #[inline(always)]
    pub fn splat(x: f32) -> F {
        F(unsafe { _mm256_set1_ps(x) })
    }
    #[inline(always)]
    pub fn load(a: &[f32; 8]) -> F {
        F(unsafe { _mm256_loadu_ps(a.as_ptr()) })
    }
    #[inline(always)]
    pub fn store(v: F) -> [f32; 8] {
        let mut out = [0.0; 8];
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
    #[inline(always)]
    pub fn from_bitmask(b: u32) -> M {
        let lanes: [i32; 8] = std::array::from_fn(|i| -(((b >> i) & 1) as i32));
        M(unsafe { _mm256_castsi256_ps(_mm256_loadu_si256(lanes.as_ptr().cast())) })
    }
    #[inline(always)]
    fn sign_bit() -> __m256 {
        unsafe { _mm256_set1_ps(-0.0) }
    }
    #[inline(always)]
    pub fn sqrt(a: F) -> F {
        F(unsafe { _mm256_sqrt_ps(a.0) })
    }
    /// `f32::min`: `b < a ? b : a` (`vminps` returns its second operand unless the
    /// first is less), then `b` where `a` is NaN.
    #[inline(always)]
    pub fn min(a: F, b: F) -> F {
        F(unsafe {
            let r = _mm256_min_ps(b.0, a.0);
            _mm256_blendv_ps(r, b.0, _mm256_cmp_ps::<_CMP_UNORD_Q>(a.0, a.0))
        })
    }
    /// `f32::max`: `b > a ? b : a`, then `b` where `a` is NaN.
    #[inline(always)]
    pub fn max(a: F, b: F) -> F {
        F(unsafe {
            let r = _mm256_max_ps(b.0, a.0);
            _mm256_blendv_ps(r, b.0, _mm256_cmp_ps::<_CMP_UNORD_Q>(a.0, a.0))
        })
    }
    /// `if a < b { a } else { b }` (glam's `Vec3::min`), which is `vminps` exactly.
    #[inline(always)]
    pub fn min_lt(a: F, b: F) -> F {
        F(unsafe { _mm256_min_ps(a.0, b.0) })
    }
    /// `if a > b { a } else { b }` (glam's `Vec3::max`), which is `vmaxps` exactly.
    #[inline(always)]
    pub fn max_gt(a: F, b: F) -> F {
        F(unsafe { _mm256_max_ps(a.0, b.0) })
    }
    #[inline(always)]
    pub fn abs(a: F) -> F {
        F(unsafe { _mm256_andnot_ps(sign_bit(), a.0) })
    }
    #[inline(always)]
    pub fn neg(a: F) -> F {
        F(unsafe { _mm256_xor_ps(a.0, sign_bit()) })
    }
    #[inline(always)]
    pub fn copysign(a: F, b: F) -> F {
        let s = sign_bit();
        F(unsafe { _mm256_or_ps(_mm256_andnot_ps(s, a.0), _mm256_and_ps(s, b.0)) })
    }
    /// `blendv` reads each mask lane's sign bit: the masks here are all ones or zeros.
    #[inline(always)]
    pub fn select(m: M, t: F, f: F) -> F {
        F(unsafe { _mm256_blendv_ps(f.0, t.0, m.0) })
    }
    /// `f32::is_finite`: `|a| < inf` (false for NaN).
    #[inline(always)]
    pub fn is_finite(a: F) -> M {
        M(unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(abs(a).0, _mm256_set1_ps(f32::INFINITY)) })
    }
}

// The portable representation: the implementation without AVX, and built in tests
// everywhere so that an AVX build checks it against the AVX one.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
use portable as imp;

#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "avx"))))]
#[allow(dead_code)]
mod portable {
    use glam::{BVec4A, Vec4};

    #[derive(Clone, Copy, Debug)]
    pub struct F(pub [Vec4; 2]);

    #[derive(Clone, Copy, Debug)]
    pub struct M(pub [BVec4A; 2]);

    #[inline(always)]
    pub fn splat(x: f32) -> F {
        F([Vec4::splat(x); 2])
    }
    #[inline(always)]
    pub fn load(a: &[f32; 8]) -> F {
        F([
            Vec4::new(a[0], a[1], a[2], a[3]),
            Vec4::new(a[4], a[5], a[6], a[7]),
        ])
    }
    #[inline(always)]
    pub fn store(v: F) -> [f32; 8] {
        let (a, b) = (v.0[0].to_array(), v.0[1].to_array());
        [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
    }
    #[inline(always)]
    fn map(a: F, b: F, f: impl Fn(Vec4, Vec4) -> Vec4) -> F {
        F([f(a.0[0], b.0[0]), f(a.0[1], b.0[1])])
    }
    #[inline(always)]
    fn cmp(a: F, b: F, f: impl Fn(Vec4, Vec4) -> BVec4A) -> M {
        M([f(a.0[0], b.0[0]), f(a.0[1], b.0[1])])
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
        M([a.0[0] & b.0[0], a.0[1] & b.0[1]])
    }
    #[inline(always)]
    pub fn or(a: M, b: M) -> M {
        M([a.0[0] | b.0[0], a.0[1] | b.0[1]])
    }
    #[inline(always)]
    pub fn not(a: M) -> M {
        M([!a.0[0], !a.0[1]])
    }
    #[inline(always)]
    pub fn bitmask(a: M) -> u32 {
        a.0[0].bitmask() | a.0[1].bitmask() << 4
    }
    #[inline(always)]
    pub fn from_bitmask(b: u32) -> M {
        let h = |s: u32| {
            BVec4A::new(
                b >> s & 1 != 0,
                b >> s & 2 != 0,
                b >> s & 4 != 0,
                b >> s & 8 != 0,
            )
        };
        M([h(0), h(4)])
    }
    #[inline(always)]
    fn map1(a: F, f: impl Fn(Vec4) -> Vec4) -> F {
        F([f(a.0[0]), f(a.0[1])])
    }
    #[inline(always)]
    pub fn sqrt(a: F) -> F {
        map1(a, |v| Vec4::from_array(v.to_array().map(f32::sqrt)))
    }
    #[inline(always)]
    pub fn min(a: F, b: F) -> F {
        map(a, b, |a, b| {
            Vec4::select(a.is_nan_mask(), b, Vec4::select(b.cmplt(a), b, a))
        })
    }
    #[inline(always)]
    pub fn max(a: F, b: F) -> F {
        map(a, b, |a, b| {
            Vec4::select(a.is_nan_mask(), b, Vec4::select(b.cmpgt(a), b, a))
        })
    }
    #[inline(always)]
    pub fn min_lt(a: F, b: F) -> F {
        map(a, b, |a, b| Vec4::select(a.cmplt(b), a, b))
    }
    #[inline(always)]
    pub fn max_gt(a: F, b: F) -> F {
        map(a, b, |a, b| Vec4::select(a.cmpgt(b), a, b))
    }
    #[inline(always)]
    pub fn abs(a: F) -> F {
        map1(a, Vec4::abs)
    }
    #[inline(always)]
    pub fn neg(a: F) -> F {
        map1(a, |v| -v)
    }
    #[inline(always)]
    pub fn copysign(a: F, b: F) -> F {
        map(a, b, Vec4::copysign)
    }
    #[inline(always)]
    pub fn select(m: M, t: F, f: F) -> F {
        F([
            Vec4::select(m.0[0], t.0[0], f.0[0]),
            Vec4::select(m.0[1], t.0[1], f.0[1]),
        ])
    }
    #[inline(always)]
    pub fn is_finite(a: F) -> M {
        M([a.0[0].is_finite_mask(), a.0[1].is_finite_mask()])
    }
}

/// Eight `f32` lanes.
#[derive(Clone, Copy, Debug)]
pub struct F32x8(imp::F);

/// Eight lane masks, from comparing [`F32x8`]s.
#[derive(Clone, Copy, Debug)]
pub struct M32x8(imp::M);

impl F32x8 {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f32) -> Self {
        Self(imp::splat(x))
    }

    /// Lane i is `a[i]`.
    #[inline(always)]
    pub fn from_array(a: &[f32; 8]) -> Self {
        Self(imp::load(a))
    }

    /// The lanes, lane 0 first.
    #[inline(always)]
    pub fn to_array(self) -> [f32; 8] {
        imp::store(self.0)
    }

    /// Lane `i` (panics unless `i < 8`).
    #[inline(always)]
    pub fn lane(self, i: usize) -> f32 {
        self.to_array()[i]
    }

    /// Lane i is `base[idx[i]]` (panics if an index is out of bounds).
    #[inline(always)]
    pub fn gather(base: &[f32], idx: [u32; 8]) -> Self {
        Self::from_array(&idx.map(|i| base[i as usize]))
    }

    /// Lanes where `self == o`.
    #[inline(always)]
    pub fn cmpeq(self, o: Self) -> M32x8 {
        M32x8(imp::eq(self.0, o.0))
    }

    /// Lanes where `self < o`.
    #[inline(always)]
    pub fn cmplt(self, o: Self) -> M32x8 {
        M32x8(imp::lt(self.0, o.0))
    }

    /// Lanes where `self <= o`.
    #[inline(always)]
    pub fn cmple(self, o: Self) -> M32x8 {
        M32x8(imp::le(self.0, o.0))
    }

    /// Lanes where `self > o`.
    #[inline(always)]
    pub fn cmpgt(self, o: Self) -> M32x8 {
        o.cmplt(self)
    }

    /// Lanes where `self >= o`.
    #[inline(always)]
    pub fn cmpge(self, o: Self) -> M32x8 {
        o.cmple(self)
    }

    /// `f32::sqrt`: the correctly rounded square root (NaN below -0).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        Self(imp::sqrt(self.0))
    }

    /// `f32::recip`, which is `1.0 / x`: an exact division, not an approximation.
    #[inline(always)]
    pub fn recip(self) -> Self {
        Self::splat(1.0) / self
    }

    /// `f32::min`: a NaN lane gives the other operand's lane (NaN if both are). For
    /// lanes that compare equal, `self`'s is returned, so `min(-0.0, 0.0)` is -0.0 and
    /// `min(0.0, -0.0)` is 0.0; `f32::min` may return either zero there, the only case
    /// where a lane can differ from it.
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        Self(imp::min(self.0, o.0))
    }

    /// `f32::max`: a NaN lane gives the other operand's lane (NaN if both are). For
    /// lanes that compare equal, `self`'s is returned (the zeros as in [`Self::min`]).
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        Self(imp::max(self.0, o.0))
    }

    /// `f32::abs`: the sign bit cleared (NaN included).
    #[inline(always)]
    pub fn abs(self) -> Self {
        Self(imp::abs(self.0))
    }

    /// `f32::copysign`: `self`'s magnitude with `sign`'s sign bit.
    #[inline(always)]
    pub fn copysign(self, sign: Self) -> Self {
        Self(imp::copysign(self.0, sign.0))
    }

    /// Lane i is `if mask[i] { if_true[i] } else { if_false[i] }`.
    #[inline(always)]
    pub fn select(mask: M32x8, if_true: Self, if_false: Self) -> Self {
        Self(imp::select(mask.0, if_true.0, if_false.0))
    }

    /// Lanes where `f32::is_finite` (neither infinite nor NaN).
    #[inline(always)]
    pub fn is_finite(self) -> M32x8 {
        M32x8(imp::is_finite(self.0))
    }

    /// Lanes where `f32::is_nan`.
    #[inline(always)]
    pub fn is_nan(self) -> M32x8 {
        !self.cmpeq(self)
    }
}

impl M32x8 {
    /// Lane i true where bit i of `bits` is set (bits 8 and up are ignored).
    #[inline(always)]
    pub fn from_bits(bits: u32) -> Self {
        Self(imp::from_bitmask(bits))
    }

    /// Bit i set if lane i is true.
    #[inline(always)]
    pub fn bitmask(self) -> u32 {
        imp::bitmask(self.0)
    }

    /// Lane `i` (false unless `i < 8`).
    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        i < 8 && self.bitmask() >> i & 1 != 0
    }

    /// Whether any lane is true.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.bitmask() != 0
    }

    /// Whether every lane is true.
    #[inline(always)]
    pub fn all(self) -> bool {
        self.bitmask() == 0xff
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

binop!(Add, add, F32x8, imp::add);
binop!(Sub, sub, F32x8, imp::sub);
binop!(Mul, mul, F32x8, imp::mul);
binop!(Div, div, F32x8, imp::div);
binop!(BitAnd, bitand, M32x8, imp::and);
binop!(BitOr, bitor, M32x8, imp::or);

impl Not for M32x8 {
    type Output = M32x8;
    #[inline(always)]
    fn not(self) -> M32x8 {
        M32x8(imp::not(self.0))
    }
}

/// `-x` flips the sign bit, as `f32`'s `-` does (so `-(0.0)` is -0.0, unlike `0.0 - x`).
impl Neg for F32x8 {
    type Output = F32x8;
    #[inline(always)]
    fn neg(self) -> F32x8 {
        F32x8(imp::neg(self.0))
    }
}

/// Eight glam `Vec3`s, one per lane, in structure-of-arrays form. The operations mirror
/// glam's scalar `Vec3` ones operation for operation, so lane i of a result has the bits
/// of the scalar result on lane i's vectors.
#[derive(Clone, Copy, Debug)]
pub struct V3x8 {
    /// The `x` components, lane i of vector i.
    pub x: F32x8,
    /// The `y` components.
    pub y: F32x8,
    /// The `z` components.
    pub z: F32x8,
}

impl V3x8 {
    /// From the component lanes.
    #[inline(always)]
    pub fn new(x: F32x8, y: F32x8, z: F32x8) -> Self {
        Self { x, y, z }
    }

    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: Vec3) -> Self {
        Self::new(F32x8::splat(v.x), F32x8::splat(v.y), F32x8::splat(v.z))
    }

    /// Lane i is `v[i]`.
    #[inline(always)]
    pub fn from_lanes(v: &[Vec3; 8]) -> Self {
        Self::new(
            F32x8::from_array(&v.map(|v| v.x)),
            F32x8::from_array(&v.map(|v| v.y)),
            F32x8::from_array(&v.map(|v| v.z)),
        )
    }

    /// The lanes, lane 0 first.
    #[inline(always)]
    pub fn to_lanes(self) -> [Vec3; 8] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|i| Vec3::new(x[i], y[i], z[i]))
    }

    /// Lane `i` (panics unless `i < 8`).
    #[inline(always)]
    pub fn lane(self, i: usize) -> Vec3 {
        Vec3::new(self.x.lane(i), self.y.lane(i), self.z.lane(i))
    }

    /// `Vec3::dot`: `(x * o.x + y * o.y) + z * o.z`, in that order.
    #[inline(always)]
    pub fn dot(self, o: Self) -> F32x8 {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }

    /// `Vec3::cross`: `(y * o.z - o.y * z, z * o.x - o.z * x, x * o.y - o.x * y)`.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.y * o.z - o.y * self.z,
            self.z * o.x - o.z * self.x,
            self.x * o.y - o.x * self.y,
        )
    }

    /// `Vec3::length_squared`: `self.dot(self)`.
    #[inline(always)]
    pub fn length_squared(self) -> F32x8 {
        self.dot(self)
    }

    /// `Vec3::length`: `self.dot(self).sqrt()`.
    #[inline(always)]
    pub fn length(self) -> F32x8 {
        self.dot(self).sqrt()
    }

    /// `Vec3::length_recip`: `1.0 / self.length()` (infinite for a zero-length lane).
    #[inline(always)]
    pub fn length_recip(self) -> F32x8 {
        self.length().recip()
    }

    /// `Vec3::normalize`: `self * self.length_recip()`, unchecked (a zero, infinite or
    /// NaN lane gives non-finite components, as glam's does without `glam-assert`).
    #[inline(always)]
    pub fn normalize(self) -> Self {
        self * self.length_recip()
    }

    /// `Vec3::normalize_or`: `self * rcp` where `rcp = self.length_recip()` is finite and
    /// positive, else `fallback`: lanes whose squared length underflows to zero or
    /// overflows to infinity, or has a NaN, take the fallback.
    #[inline(always)]
    pub fn normalize_or(self, fallback: Self) -> Self {
        let rcp = self.length_recip();
        let ok = rcp.is_finite() & rcp.cmpgt(F32x8::splat(0.0));
        Self::select(ok, self * rcp, fallback)
    }

    /// `Vec3::normalize_or_zero`: [`Self::normalize_or`] with fallback `Vec3::ZERO`.
    #[inline(always)]
    pub fn normalize_or_zero(self) -> Self {
        self.normalize_or(Self::splat(Vec3::ZERO))
    }

    /// `Vec3::abs`: each component's `f32::abs`.
    #[inline(always)]
    pub fn abs(self) -> Self {
        Self::new(self.x.abs(), self.y.abs(), self.z.abs())
    }

    /// `Vec3::min`: each component `if a < b { a } else { b }`, so a NaN in either gives
    /// `o`'s component and equal zeros give `o`'s (unlike [`F32x8::min`], which mirrors
    /// `f32::min`).
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        let m = |a: F32x8, b: F32x8| F32x8(imp::min_lt(a.0, b.0));
        Self::new(m(self.x, o.x), m(self.y, o.y), m(self.z, o.z))
    }

    /// `Vec3::max`: each component `if a > b { a } else { b }` (NaN and zeros as in
    /// [`Self::min`]).
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        let m = |a: F32x8, b: F32x8| F32x8(imp::max_gt(a.0, b.0));
        Self::new(m(self.x, o.x), m(self.y, o.y), m(self.z, o.z))
    }

    /// `Vec3::min_element`: `min(x, min(y, z))` with glam's `if a < b { a } else { b }`
    /// (NaN as in [`Self::max_element`]).
    #[inline(always)]
    pub fn min_element(self) -> F32x8 {
        let m = |a: F32x8, b: F32x8| F32x8(imp::min_lt(a.0, b.0));
        m(self.x, m(self.y, self.z))
    }

    /// `Vec3::max_element`: `max(x, max(y, z))` with glam's `if a > b { a } else { b }`,
    /// not `f32::max`: a NaN `x` or `y` is passed over, a NaN `z` is the result.
    #[inline(always)]
    pub fn max_element(self) -> F32x8 {
        let m = |a: F32x8, b: F32x8| F32x8(imp::max_gt(a.0, b.0));
        m(self.x, m(self.y, self.z))
    }

    /// Lane i is `if mask[i] { a[i] } else { b[i] }` (the whole vector, unlike
    /// `Vec3::select`'s per-component mask).
    #[inline(always)]
    pub fn select(mask: M32x8, a: Self, b: Self) -> Self {
        Self::new(
            F32x8::select(mask, a.x, b.x),
            F32x8::select(mask, a.y, b.y),
            F32x8::select(mask, a.z, b.z),
        )
    }

    /// Lanes where `v == o` as glam's `Vec3` `==` computes it: every component `==`, so
    /// -0.0 equals 0.0 and a NaN component is unequal.
    #[inline(always)]
    pub fn eq_mask(self, o: Self) -> M32x8 {
        self.x.cmpeq(o.x) & self.y.cmpeq(o.y) & self.z.cmpeq(o.z)
    }

    /// Lanes where `v == Vec3::ZERO` (signed zeros included, see [`Self::eq_mask`]).
    #[inline(always)]
    pub fn cmpeq_zero(self) -> M32x8 {
        self.eq_mask(Self::splat(Vec3::ZERO))
    }
}

macro_rules! v3op {
    ($tr:ident, $f:ident) => {
        /// Componentwise, as glam's `Vec3` operator.
        impl $tr for V3x8 {
            type Output = V3x8;
            #[inline(always)]
            fn $f(self, o: V3x8) -> V3x8 {
                V3x8::new(self.x.$f(o.x), self.y.$f(o.y), self.z.$f(o.z))
            }
        }
    };
}

v3op!(Add, add);
v3op!(Sub, sub);
v3op!(Mul, mul);

/// Each component times the lane's scalar, as glam's `Vec3 * f32`.
impl Mul<F32x8> for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn mul(self, s: F32x8) -> V3x8 {
        V3x8::new(self.x * s, self.y * s, self.z * s)
    }
}

/// The lane's scalar times each component, as glam's `f32 * Vec3`.
impl Mul<V3x8> for F32x8 {
    type Output = V3x8;
    #[inline(always)]
    fn mul(self, v: V3x8) -> V3x8 {
        V3x8::new(self * v.x, self * v.y, self * v.z)
    }
}

/// Each component divided by the lane's scalar, as glam's `Vec3 / f32` (a division per
/// component, not a multiplication by the reciprocal).
impl Div<F32x8> for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn div(self, s: F32x8) -> V3x8 {
        V3x8::new(self.x / s, self.y / s, self.z / s)
    }
}

/// Each component negated (sign bit flipped), as glam's `-Vec3`.
impl Neg for V3x8 {
    type Output = V3x8;
    #[inline(always)]
    fn neg(self) -> V3x8 {
        V3x8::new(-self.x, -self.y, -self.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            let a: [f32; 8] = std::array::from_fn(|i| vals[(s + i) % vals.len()]);
            let b: [f32; 8] = std::array::from_fn(|i| vals[(3 * s + 5 * i + 1) % vals.len()]);
            let (x, y) = (F32x8::from_array(&a), F32x8::from_array(&b));
            assert_eq!(x.to_array().map(f32::to_bits), a.map(f32::to_bits));
            let ops: [(F32x8, fn(f32, f32) -> f32); 4] = [
                (x + y, |a, b| a + b),
                (x - y, |a, b| a - b),
                (x * y, |a, b| a * b),
                (x / y, |a, b| a / b),
            ];
            for (v, f) in ops {
                let got = v.to_array();
                for i in 0..8 {
                    let want = f(a[i], b[i]);
                    assert!(
                        got[i].to_bits() == want.to_bits() || got[i].is_nan() && want.is_nan(),
                        "lane {i}: {} vs {want}",
                        got[i]
                    );
                }
            }
            let mask = |f: fn(&f32, &f32) -> bool| {
                (0..8).fold(0, |m, i| m | (f(&a[i], &b[i]) as u32) << i)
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
            assert_eq!((!p).bitmask(), !mp & 0xff);
        }
        assert_eq!(F32x8::splat(2.0).to_array(), [2.0; 8]);
    }

    /// The portable halves give the same bits as the representation in use (the AVX
    /// one on an AVX build, where the portable code is otherwise never run).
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
            let a: [f32; 8] = std::array::from_fn(|_| v());
            let b: [f32; 8] = std::array::from_fn(|_| v());
            let (x, y) = (F32x8::from_array(&a), F32x8::from_array(&b));
            let (px, py) = (p::load(&a), p::load(&b));
            let bits = |v: [f32; 8]| v.map(|f| if f.is_nan() { u32::MAX } else { f.to_bits() });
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

    use crate::sampling::Pcg32;

    /// The same bits, any NaN matching any NaN.
    fn same(a: f32, b: f32) -> bool {
        a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan()
    }

    fn same3(a: Vec3, b: Vec3) -> bool {
        same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z)
    }

    /// Values mixed into every random input: zeros, denormals, the extremes, infinities,
    /// NaN, and magnitudes whose squares underflow or overflow.
    const SPECIAL: [f32; 22] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        -3.0,
        1.0e-45,
        -1.0e-45,
        1.0e-40,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        1.0e-20,
        -1.0e-23,
        1.0e-19,
        1.0e19,
        -1.0e20,
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        -f32::NAN,
    ];

    /// A special value, random bits (any exponent, NaN payloads included) or a moderate
    /// value of random scale.
    fn value(rng: &mut Pcg32) -> f32 {
        match rng.next_u32() % 4 {
            0 => SPECIAL[rng.next_u32() as usize % SPECIAL.len()],
            1 => f32::from_bits(rng.next_u32()),
            _ => (rng.uniform() - 0.5) * 2f32.powi((rng.next_u32() % 48) as i32 - 24),
        }
    }

    /// A vector of random components, a random direction of special length, or one with
    /// special components (zeros of either sign included).
    fn vector(rng: &mut Pcg32) -> Vec3 {
        let mut u = || rng.uniform() - 0.5;
        let dir = Vec3::new(u(), u(), u());
        match rng.next_u32() % 4 {
            0 => Vec3::new(value(rng), value(rng), value(rng)),
            1 => dir * SPECIAL[rng.next_u32() as usize % SPECIAL.len()],
            2 => {
                let mut s = || SPECIAL[rng.next_u32() as usize % 6];
                Vec3::new(s(), s(), s())
            }
            _ => dir * 2f32.powi((rng.next_u32() % 64) as i32 - 32),
        }
    }

    #[track_caller]
    fn check(got: F32x8, want: impl Fn(usize) -> f32, what: &str) {
        for i in 0..8 {
            let (g, w) = (got.lane(i), want(i));
            assert!(
                same(g, w),
                "{what}, lane {i}: {g:e} ({:#x}) vs {w:e} ({:#x})",
                g.to_bits(),
                w.to_bits()
            );
        }
    }

    #[track_caller]
    fn check3(got: V3x8, want: impl Fn(usize) -> Vec3, what: &str) {
        for i in 0..8 {
            let (g, w) = (got.lane(i), want(i));
            assert!(same3(g, w), "{what}, lane {i}: {g:?} vs {w:?}");
        }
    }

    #[track_caller]
    fn check_mask(got: M32x8, want: impl Fn(usize) -> bool, what: &str) {
        let want = (0..8).fold(0, |m, i| m | (want(i) as u32) << i);
        assert_eq!(got.bitmask(), want, "{what}");
    }

    /// `sqrt`, `recip`, `abs`, `-`, `copysign`, `is_finite`, `is_nan` and `lane` give
    /// `f32`'s bits.
    #[test]
    fn unary_lanes_match_f32() {
        let mut rng = Pcg32::new(7, 1);
        for _ in 0..4000 {
            let a: [f32; 8] = std::array::from_fn(|_| value(&mut rng));
            let b: [f32; 8] = std::array::from_fn(|_| value(&mut rng));
            let (x, y) = (F32x8::from_array(&a), F32x8::from_array(&b));
            check(x, |i| a[i], "lane");
            check(x.sqrt(), |i| a[i].sqrt(), "sqrt");
            check(x.recip(), |i| a[i].recip(), "recip");
            check(x.abs(), |i| a[i].abs(), "abs");
            check(-x, |i| -a[i], "neg");
            check(x.copysign(y), |i| a[i].copysign(b[i]), "copysign");
            // The sign bits too, NaN's included: abs, neg and copysign only move bits.
            for i in 0..8 {
                assert_eq!((-x).lane(i).to_bits(), (-a[i]).to_bits());
                assert_eq!(x.abs().lane(i).to_bits(), a[i].abs().to_bits());
                assert_eq!(
                    x.copysign(y).lane(i).to_bits(),
                    a[i].copysign(b[i]).to_bits()
                );
            }
            check_mask(x.is_finite(), |i| a[i].is_finite(), "is_finite");
            check_mask(x.is_nan(), |i| a[i].is_nan(), "is_nan");
        }
    }

    /// `min` and `max` give `f32::min`'s and `f32::max`'s bits (NaN lanes included) but
    /// for zeros of opposite signs, where `f32`'s may be either and ours is `self`'s.
    #[test]
    fn min_max_lanes_match_f32() {
        let mut rng = Pcg32::new(7, 2);
        for _ in 0..4000 {
            let a: [f32; 8] = std::array::from_fn(|_| value(&mut rng));
            let b: [f32; 8] = std::array::from_fn(|_| match rng.next_u32() % 4 {
                0 => -0.0,
                _ => value(&mut rng),
            });
            let (x, y) = (F32x8::from_array(&a), F32x8::from_array(&b));
            let min = f32::min as fn(f32, f32) -> f32;
            for (got, f, what) in [(x.min(y), min, "min"), (x.max(y), f32::max, "max")] {
                let zeros = |i: usize| a[i] == 0.0 && b[i] == 0.0;
                check(got, |i| if zeros(i) { a[i] } else { f(a[i], b[i]) }, what);
                for i in (0..8).filter(|&i| zeros(i)) {
                    assert_eq!(f(a[i], b[i]), 0.0);
                }
            }
        }
    }

    /// `select`, `from_bits`, `any`, `all`, `M32x8::lane` and `gather`.
    #[test]
    fn select_masks_and_gather() {
        let mut rng = Pcg32::new(7, 3);
        let base: Vec<f32> = (0..100).map(|_| value(&mut rng)).collect();
        for _ in 0..2000 {
            let a: [f32; 8] = std::array::from_fn(|_| value(&mut rng));
            let b: [f32; 8] = std::array::from_fn(|_| value(&mut rng));
            let (x, y) = (F32x8::from_array(&a), F32x8::from_array(&b));
            let bits = rng.next_u32();
            let m = M32x8::from_bits(bits);
            assert_eq!(m.bitmask(), bits & 0xff);
            assert_eq!(m.any(), bits & 0xff != 0);
            assert_eq!(m.all(), bits & 0xff == 0xff);
            assert!((0..9).all(|i| m.lane(i) == (i < 8 && bits >> i & 1 != 0)));
            check(
                F32x8::select(m, x, y),
                |i| if m.lane(i) { a[i] } else { b[i] },
                "select",
            );
            let c = x.cmplt(y);
            check(
                F32x8::select(c, x, y),
                |i| if a[i] < b[i] { a[i] } else { b[i] },
                "select <",
            );
            let idx: [u32; 8] = std::array::from_fn(|_| rng.next_u32() % base.len() as u32);
            check(
                F32x8::gather(&base, idx),
                |i| base[idx[i] as usize],
                "gather",
            );
        }
        for (bits, any, all) in [
            (0, false, false),
            (0xff, true, true),
            (0x1ff, true, true),
            (0x80, true, false),
        ] {
            let m = M32x8::from_bits(bits);
            assert_eq!((m.any(), m.all()), (any, all), "{bits:#x}");
        }
        assert!(F32x8::splat(1.0).cmpeq(F32x8::splat(1.0)).all());
        assert!(!F32x8::splat(f32::NAN).cmpeq(F32x8::splat(f32::NAN)).any());
    }

    #[test]
    #[should_panic]
    fn gather_checks_bounds() {
        let _ = F32x8::gather(&[1.0; 8], [0, 1, 2, 3, 4, 5, 6, 8]);
    }

    /// Every `V3x8` operation gives glam's scalar `Vec3` bits on each lane.
    #[test]
    fn v3_lanes_match_glam() {
        let mut rng = Pcg32::new(7, 4);
        for _ in 0..4000 {
            let a: [Vec3; 8] = std::array::from_fn(|_| vector(&mut rng));
            let b: [Vec3; 8] = std::array::from_fn(|_| vector(&mut rng));
            let f: [Vec3; 8] = std::array::from_fn(|_| vector(&mut rng));
            let s: [f32; 8] = std::array::from_fn(|_| value(&mut rng));
            let (u, v, fb) = (
                V3x8::from_lanes(&a),
                V3x8::from_lanes(&b),
                V3x8::from_lanes(&f),
            );
            let t = F32x8::from_array(&s);
            assert!(u.to_lanes().iter().zip(&a).all(|(&g, &w)| same3(g, w)));
            check3(u, |i| a[i], "from_lanes");
            check3(V3x8::splat(a[3]), |_| a[3], "splat");
            check3(
                V3x8::new(u.x, v.y, u.z),
                |i| Vec3::new(a[i].x, b[i].y, a[i].z),
                "new",
            );
            check3(u + v, |i| a[i] + b[i], "add");
            check3(u - v, |i| a[i] - b[i], "sub");
            check3(u * v, |i| a[i] * b[i], "mul");
            check3(-u, |i| -a[i], "neg");
            check3(u * t, |i| a[i] * s[i], "mul scalar");
            check3(t * u, |i| s[i] * a[i], "scalar mul");
            check3(u / t, |i| a[i] / s[i], "div scalar");
            check(u.dot(v), |i| a[i].dot(b[i]), "dot");
            check3(u.cross(v), |i| a[i].cross(b[i]), "cross");
            check(
                u.length_squared(),
                |i| a[i].length_squared(),
                "length_squared",
            );
            check(u.length(), |i| a[i].length(), "length");
            check(u.length_recip(), |i| a[i].length_recip(), "length_recip");
            check3(u.normalize(), |i| a[i].normalize(), "normalize");
            check3(
                u.normalize_or_zero(),
                |i| a[i].normalize_or_zero(),
                "normalize_or_zero",
            );
            check3(
                u.normalize_or(fb),
                |i| a[i].normalize_or(f[i]),
                "normalize_or",
            );
            check3(u.abs(), |i| a[i].abs(), "abs");
            check3(u.min(v), |i| a[i].min(b[i]), "min");
            check3(u.max(v), |i| a[i].max(b[i]), "max");
            check(u.min_element(), |i| a[i].min_element(), "min_element");
            check(u.max_element(), |i| a[i].max_element(), "max_element");
            let m = u.cmpeq_zero();
            check_mask(m, |i| a[i] == Vec3::ZERO, "cmpeq_zero");
            check_mask(u.eq_mask(v), |i| a[i] == b[i], "eq_mask");
            check_mask(u.eq_mask(u), |i| a[i] == a[i], "eq_mask self");
            check3(
                V3x8::select(m, u, v),
                |i| if a[i] == Vec3::ZERO { a[i] } else { b[i] },
                "select",
            );
        }
    }

    /// Normalizing at the edges: zero vectors of either sign, denormal components,
    /// squared lengths that underflow (to zero or a denormal) or overflow, infinities and
    /// NaN, each against glam's `normalize_or`, `normalize_or_zero` and `== Vec3::ZERO`.
    #[test]
    fn v3_normalize_edges_match_glam() {
        let d = f32::from_bits(1);
        let edge = [
            Vec3::ZERO,
            Vec3::new(-0.0, 0.0, -0.0),
            Vec3::splat(-0.0),
            Vec3::new(d, 0.0, 0.0),
            Vec3::new(-d, d, d),
            Vec3::splat(1.0e-40),
            Vec3::new(1.0e-19, 0.0, 0.0),
            Vec3::new(1.0e-20, -1.0e-20, 1.0e-20),
            Vec3::new(3.0e-23, 4.0e-23, 0.0),
            Vec3::splat(f32::MIN_POSITIVE),
            Vec3::new(0.0, 1.0e19, 0.0),
            Vec3::new(1.0e19, 1.0e19, 1.0e19),
            Vec3::new(-1.0e20, 0.0, 0.0),
            Vec3::splat(f32::MAX),
            Vec3::new(f32::INFINITY, 0.0, 0.0),
            Vec3::new(1.0, f32::NEG_INFINITY, 1.0),
            Vec3::new(f32::NAN, 1.0, 0.0),
            Vec3::new(3.0, 4.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.1, 0.2, 0.3),
        ];
        let fb = Vec3::new(7.0, -0.0, f32::NAN);
        for s in 0..edge.len() {
            let a: [Vec3; 8] = std::array::from_fn(|i| edge[(s + 3 * i) % edge.len()]);
            let u = V3x8::from_lanes(&a);
            check3(
                u.normalize_or(V3x8::splat(fb)),
                |i| a[i].normalize_or(fb),
                "normalize_or",
            );
            check3(
                u.normalize_or_zero(),
                |i| a[i].normalize_or_zero(),
                "normalize_or_zero",
            );
            check3(u.normalize(), |i| a[i].normalize(), "normalize");
            check(u.length_recip(), |i| a[i].length_recip(), "length_recip");
            check(u.max_element(), |i| a[i].max_element(), "max_element");
            check_mask(u.cmpeq_zero(), |i| a[i] == Vec3::ZERO, "cmpeq_zero");
        }
        // Zero-length lanes (signed zeros too) take the fallback; -0.0 == 0.0 for `==`.
        let z = V3x8::from_lanes(&[Vec3::new(-0.0, 0.0, -0.0); 8]);
        assert!(z.cmpeq_zero().all());
        check3(z.normalize_or(V3x8::splat(fb)), |_| fb, "zero fallback");
    }

    /// The portable halves give the same bits as the representation in use for each
    /// operation added for mirroring scalar code.
    #[test]
    fn portable_mirroring_ops_match_the_representation_in_use() {
        use super::portable as p;
        let mut rng = Pcg32::new(7, 5);
        let bits = |v: [f32; 8]| v.map(|f| if f.is_nan() { u32::MAX } else { f.to_bits() });
        for _ in 0..4000 {
            let a: [f32; 8] = std::array::from_fn(|_| value(&mut rng));
            let b: [f32; 8] = std::array::from_fn(|_| match rng.next_u32() % 4 {
                0 => -0.0,
                _ => value(&mut rng),
            });
            let mbits = rng.next_u32();
            let (x, y) = (F32x8::from_array(&a), F32x8::from_array(&b));
            let (px, py) = (p::load(&a), p::load(&b));
            let pairs: [(F32x8, p::F, &str); 10] = [
                (x.sqrt(), p::sqrt(px), "sqrt"),
                (x.min(y), p::min(px, py), "min"),
                (x.max(y), p::max(px, py), "max"),
                (F32x8(imp::min_lt(x.0, y.0)), p::min_lt(px, py), "min_lt"),
                (F32x8(imp::max_gt(x.0, y.0)), p::max_gt(px, py), "max_gt"),
                (x.abs(), p::abs(px), "abs"),
                (-x, p::neg(px), "neg"),
                (x.copysign(y), p::copysign(px, py), "copysign"),
                (
                    F32x8::select(M32x8::from_bits(mbits), x, y),
                    p::select(p::from_bitmask(mbits), px, py),
                    "select",
                ),
                (
                    F32x8::select(x.cmplt(y), x, y),
                    p::select(p::lt(px, py), px, py),
                    "select <",
                ),
            ];
            for (got, want, what) in pairs {
                assert_eq!(bits(got.to_array()), bits(p::store(want)), "{what}");
            }
            // Signs of the moved bits, NaN's included.
            assert_eq!(
                (-x).to_array().map(f32::to_bits),
                p::store(p::neg(px)).map(f32::to_bits)
            );
            assert_eq!(
                x.abs().to_array().map(f32::to_bits),
                p::store(p::abs(px)).map(f32::to_bits)
            );
            assert_eq!(x.is_finite().bitmask(), p::bitmask(p::is_finite(px)));
            assert_eq!(
                M32x8::from_bits(mbits).bitmask(),
                p::bitmask(p::from_bitmask(mbits))
            );
        }
    }
}
