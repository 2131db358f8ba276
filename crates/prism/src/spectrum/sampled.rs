//! Hero-wavelength spectral samples (Wilkie et al. 2014; pbrt-v4 section 4.5.4):
//! every camera path carries `N_LAMBDA` wavelengths, the hero plus evenly rotated
//! companions, importance-sampled from pbrt-v4's visible-wavelength distribution.

use crate::sampling::InverseCdfTable;
use glam::Vec4;
use std::ops::{
    Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign,
};
use std::sync::OnceLock;

/// Number of wavelengths carried by each path.
pub const N_LAMBDA: usize = 4;
/// Shortest wavelength that is sampled, in nm.
pub const LAMBDA_MIN: f32 = 360.0;
/// Longest wavelength that is sampled, in nm.
pub const LAMBDA_MAX: f32 = 830.0;

/// Values of a spectral quantity at the path's `N_LAMBDA` wavelengths, one SIMD lane each.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampledSpectrum(pub Vec4);

impl SampledSpectrum {
    pub const ZERO: Self = Self(Vec4::ZERO);
    pub const ONE: Self = Self(Vec4::ONE);

    #[inline]
    pub fn splat(v: f32) -> Self {
        Self(Vec4::splat(v))
    }
    #[inline]
    pub fn new(v: [f32; N_LAMBDA]) -> Self {
        Self(Vec4::from_array(v))
    }
    #[inline]
    pub fn to_array(self) -> [f32; N_LAMBDA] {
        self.0.to_array()
    }
    /// Applies `f` lane by lane.
    #[inline]
    pub fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let a = self.0.to_array();
        Self::new([f(a[0]), f(a[1]), f(a[2]), f(a[3])])
    }
    #[inline]
    pub fn is_zero(self) -> bool {
        self.0.cmpeq(Vec4::ZERO).all()
    }
    #[inline]
    pub fn max_component(self) -> f32 {
        self.0.max_element()
    }
    #[inline]
    pub fn min_component(self) -> f32 {
        self.0.min_element()
    }
    #[inline]
    pub fn average(self) -> f32 {
        self.0.element_sum() * (1.0 / N_LAMBDA as f32)
    }
    #[inline]
    pub fn is_finite(self) -> bool {
        self.0.is_finite()
    }
    #[inline]
    pub fn sqrt(self) -> Self {
        Self(self.0.max(Vec4::ZERO).map(f32::sqrt))
    }
    #[inline]
    pub fn exp(self) -> Self {
        Self(self.0.map(f32::exp))
    }
    #[inline]
    pub fn clamp_zero(self) -> Self {
        Self(self.0.max(Vec4::ZERO))
    }
    /// Whether the four lanes hold the same value (to within rounding, 1e-6 of the
    /// largest): a quantity that does not depend on the wavelength.
    #[inline]
    pub fn is_uniform(self) -> bool {
        let (lo, hi) = (self.min_component(), self.max_component());
        hi - lo <= 1e-6 * hi.abs()
    }

    /// Lane-wise division that yields 0 where the divisor is 0 (pbrt's `SafeDiv`).
    #[inline]
    pub fn safe_div(self, d: Self) -> Self {
        let q = self.0 / d.0;
        Self(Vec4::select(d.0.cmpeq(Vec4::ZERO), Vec4::ZERO, q))
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl $tr for SampledSpectrum {
            type Output = Self;
            #[inline]
            fn $f(self, o: Self) -> Self { Self(self.0 $op o.0) }
        }
        impl $tr<f32> for SampledSpectrum {
            type Output = Self;
            #[inline]
            fn $f(self, o: f32) -> Self { Self(self.0 $op o) }
        }
        impl $tra for SampledSpectrum {
            #[inline]
            fn $fa(&mut self, o: Self) { self.0 = self.0 $op o.0; }
        }
        impl $tra<f32> for SampledSpectrum {
            #[inline]
            fn $fa(&mut self, o: f32) { self.0 = self.0 $op o; }
        }
    };
}
binop!(Add, add, AddAssign, add_assign, +);
binop!(Sub, sub, SubAssign, sub_assign, -);
binop!(Mul, mul, MulAssign, mul_assign, *);
binop!(Div, div, DivAssign, div_assign, /);

impl Mul<SampledSpectrum> for f32 {
    type Output = SampledSpectrum;
    #[inline]
    fn mul(self, s: SampledSpectrum) -> SampledSpectrum {
        SampledSpectrum(s.0 * self)
    }
}
impl Neg for SampledSpectrum {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self(-self.0)
    }
}
impl Index<usize> for SampledSpectrum {
    type Output = f32;
    #[inline]
    fn index(&self, i: usize) -> &f32 {
        &self.0.as_ref()[i]
    }
}
impl IndexMut<usize> for SampledSpectrum {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f32 {
        &mut self.0.as_mut()[i]
    }
}

/// Segments of the wavelength-sampling table. Every camera sample reads it at four
/// stratified places, so it must stay in the L1 cache: with 4096 segments (32 KiB) these
/// reads were half of a cornell render's L1 misses (cachegrind); 1024 take 8 KiB. The
/// density is exact for the map whatever the count; the count only sets how closely the
/// map follows pbrt-v4's density.
const VISIBLE_TABLE_SEGMENTS: usize = 1024;

/// The wavelengths (nm) a path carries and their sampling densities (1/nm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledWavelengths {
    lambda: [f32; N_LAMBDA],
    pdf: SampledSpectrum,
}

impl SampledWavelengths {
    /// Hero wavelength from `u` by importance sampling `visible_pdf`, the others at
    /// offsets of 1/N in primary sample space, so the set is stratified.
    ///
    /// The inverse CDF is tabulated at `VISIBLE_TABLE_SEGMENTS` exact quantiles (see
    /// `InverseCdfTable`): the density returned is exactly that of the sampling map,
    /// which follows `visible_wavelength_pdf` to within the slope of its logarithm times a
    /// segment's width (under 6 % at 830 nm, where the segments are widest), at a fraction
    /// of the cost of atanh and cosh.
    #[inline]
    pub fn sample_visible(u: f32) -> Self {
        static TABLE: OnceLock<InverseCdfTable> = OnceLock::new();
        let table = TABLE.get_or_init(|| {
            InverseCdfTable::from_quantile(
                |u| sample_visible_wavelength_f64(u).clamp(LAMBDA_MIN as f64, LAMBDA_MAX as f64),
                VISIBLE_TABLE_SEGMENTS,
            )
        });
        let mut lambda = [0.0; N_LAMBDA];
        let mut pdf = [0.0; N_LAMBDA];
        for i in 0..N_LAMBDA {
            let mut up = u + i as f32 / N_LAMBDA as f32;
            if up >= 1.0 {
                up -= 1.0;
            }
            (lambda[i], pdf[i]) = table.sample(up);
        }
        Self {
            lambda,
            pdf: SampledSpectrum::new(pdf),
        }
    }

    /// Explicit wavelengths and densities (for tests and spectral films).
    pub fn from_parts(lambda: [f32; N_LAMBDA], pdf: [f32; N_LAMBDA]) -> Self {
        Self {
            lambda,
            pdf: SampledSpectrum::new(pdf),
        }
    }

    #[inline]
    pub fn lambda(&self) -> [f32; N_LAMBDA] {
        self.lambda
    }
    #[inline]
    pub fn pdf(&self) -> SampledSpectrum {
        self.pdf
    }

    /// Keeps only the hero wavelength, as a wavelength-dependent specular event must.
    pub fn terminate_secondary(&mut self) {
        if self.secondary_terminated() {
            return;
        }
        let hero = self.pdf[0] / N_LAMBDA as f32;
        self.pdf = SampledSpectrum::new([hero, 0.0, 0.0, 0.0]);
    }

    #[inline]
    pub fn secondary_terminated(&self) -> bool {
        self.pdf[1] == 0.0 && self.pdf[2] == 0.0 && self.pdf[3] == 0.0
    }
}

/// pbrt-v4's visible-wavelength density, proportional to 1/cosh^2(0.0072 (lambda - 538)).
#[inline]
pub fn visible_wavelength_pdf(lambda: f32) -> f32 {
    if !(LAMBDA_MIN..=LAMBDA_MAX).contains(&lambda) {
        return 0.0;
    }
    let c = (0.0072 * (lambda - 538.0)).cosh();
    0.003_939_804_2 / (c * c)
}

/// `sample_visible_wavelength` in double precision, for tabulation.
fn sample_visible_wavelength_f64(u: f64) -> f64 {
    538.0 - 138.888_889 * (0.856_910_62 - 1.827_501_97 * u).atanh()
}

/// Inverts the CDF of `visible_wavelength_pdf` over [360, 830] nm.
#[inline]
pub fn sample_visible_wavelength(u: f32) -> f32 {
    538.0 - 138.888_89 * (0.856_910_6 - 1.827_501_9 * u).atanh()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visible_pdf_integrates_to_one() {
        let n = 47_000;
        let h = (LAMBDA_MAX - LAMBDA_MIN) as f64 / n as f64;
        let s: f64 = (0..n)
            .map(|i| visible_wavelength_pdf(LAMBDA_MIN + (i as f32 + 0.5) * h as f32) as f64 * h)
            .sum();
        assert!((s - 1.0).abs() < 1e-3, "{s}");
    }

    #[test]
    fn sampling_inverts_the_cdf() {
        assert!((sample_visible_wavelength(0.0) - LAMBDA_MIN).abs() < 0.1);
        assert!((sample_visible_wavelength(1.0) - LAMBDA_MAX).abs() < 0.1);
        // CDF at the sampled point equals u.
        for &u in &[0.1f32, 0.37, 0.5, 0.9] {
            let l = sample_visible_wavelength(u);
            let n = 20_000;
            let h = (l - LAMBDA_MIN) / n as f32;
            let cdf: f32 = (0..n)
                .map(|i| visible_wavelength_pdf(LAMBDA_MIN + (i as f32 + 0.5) * h) * h)
                .sum();
            assert!((cdf - u).abs() < 1e-3, "u {u} cdf {cdf}");
        }
    }

    #[test]
    fn tabulated_sampling_matches_the_analytic_density() {
        for k in 0..200 {
            let u = (k as f32 + 0.5) / 200.0;
            let w = SampledWavelengths::sample_visible(u);
            let (l, p) = (w.lambda()[0], w.pdf()[0]);
            assert!((l - sample_visible_wavelength(u)).abs() < 0.05, "{u}: {l}");
            // Piecewise-constant over segments of width w = 1 / (n p): off by at most
            // |d ln pdf / d lambda| * w = 0.0144 w (0.4% at the peak, 6% at 830 nm).
            let tol = 0.0144 / (VISIBLE_TABLE_SEGMENTS as f32 * p) + 1e-4;
            assert!(
                (p / visible_wavelength_pdf(l) - 1.0).abs() < tol,
                "{l}: {p}"
            );
        }
    }

    #[test]
    fn terminate_secondary_keeps_the_hero() {
        let mut w = SampledWavelengths::sample_visible(0.3);
        let p = w.pdf()[0];
        w.terminate_secondary();
        assert!(w.secondary_terminated());
        assert_eq!(w.pdf()[0], p / 4.0);
    }

    #[test]
    fn safe_div_zero() {
        let a = SampledSpectrum::new([1.0, 2.0, 3.0, 4.0]);
        let b = SampledSpectrum::new([1.0, 0.0, 3.0, 0.0]);
        assert_eq!(a.safe_div(b).to_array(), [1.0, 0.0, 1.0, 0.0]);
    }
}
