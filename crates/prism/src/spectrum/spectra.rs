//! Spectral distributions (pbrt-v4 section 4.5): the closed set a scene can name, each
//! evaluated at a path's sampled wavelengths.

use super::data::cie::{CIE_LAMBDA_MAX, CIE_LAMBDA_MIN, CIE_SAMPLES};
use super::rgb::{RgbAlbedoSpectrum, RgbIlluminantSpectrum, RgbUnboundedSpectrum};
use super::{SampledSpectrum, SampledWavelengths};
use std::sync::Arc;

/// A spectrum tabulated at 1 nm over 360-830 nm, interpolated linearly: the form every
/// measured or analytic spectrum is resampled to, so evaluation is an index, not a search.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseSpectrum {
    values: Box<[f32; CIE_SAMPLES]>,
}

impl DenseSpectrum {
    pub fn from_fn(f: impl Fn(f32) -> f32) -> Self {
        let mut values = Box::new([0.0; CIE_SAMPLES]);
        for (i, v) in values.iter_mut().enumerate() {
            *v = f(CIE_LAMBDA_MIN + i as f32);
        }
        Self { values }
    }
    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        let x = lambda - CIE_LAMBDA_MIN;
        if !(0.0..=(CIE_LAMBDA_MAX - CIE_LAMBDA_MIN)).contains(&x) {
            return 0.0;
        }
        let i = (x as usize).min(CIE_SAMPLES - 2);
        let t = x - i as f32;
        // The same arithmetic as `eval_sampled`, so that both give the same bits.
        let (a, b) = (self.values[i], self.values[i + 1]);
        a + (b - a) * t
    }
    /// All four wavelengths at once: the index and weight arithmetic runs in SIMD lanes
    /// and only the table reads are scalar.
    #[inline]
    pub fn eval_sampled(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        let l = glam::Vec4::from_array(lambda.lambda()) - glam::Vec4::splat(CIE_LAMBDA_MIN);
        let last = (CIE_SAMPLES - 1) as f32;
        let inside = l.cmpge(glam::Vec4::ZERO) & l.cmple(glam::Vec4::splat(last));
        // The last segment takes x = last itself (t = 1), as in `eval`.
        let x = l.clamp(glam::Vec4::ZERO, glam::Vec4::splat(last));
        let i = x.floor().min(glam::Vec4::splat(last - 1.0));
        let t = x - i;
        // Through i32 (f32 to usize is a dozen instructions a lane) and capped, so the
        // reads need no bounds checks.
        let i = i
            .to_array()
            .map(|v| (v as i32 as usize).min(CIE_SAMPLES - 2));
        let v0 = glam::Vec4::new(
            self.values[i[0]],
            self.values[i[1]],
            self.values[i[2]],
            self.values[i[3]],
        );
        let v1 = glam::Vec4::new(
            self.values[i[0] + 1],
            self.values[i[1] + 1],
            self.values[i[2] + 1],
            self.values[i[3] + 1],
        );
        SampledSpectrum(glam::Vec4::select(
            inside,
            v0 + (v1 - v0) * t,
            glam::Vec4::ZERO,
        ))
    }
    pub fn scaled(mut self, s: f32) -> Self {
        self.values.iter_mut().for_each(|v| *v *= s);
        self
    }
    pub fn max_value(&self) -> f32 {
        self.values.iter().copied().fold(0.0, f32::max)
    }
}

/// Linear interpolation of (wavelength nm, value) pairs, zero outside their range
/// (pbrt-v4 `PiecewiseLinearSpectrum`).
pub fn piecewise_linear(pairs: &[(f32, f32)], lambda: f32) -> f32 {
    if pairs.is_empty() || lambda < pairs[0].0 || lambda > pairs[pairs.len() - 1].0 {
        return 0.0;
    }
    if pairs.len() == 1 {
        return pairs[0].1;
    }
    let i = pairs
        .partition_point(|p| p.0 <= lambda)
        .clamp(1, pairs.len() - 1);
    let (l0, v0) = pairs[i - 1];
    let (l1, v1) = pairs[i];
    if l1 == l0 {
        return v0;
    }
    let t = (lambda - l0) / (l1 - l0);
    v0 * (1.0 - t) + v1 * t
}

/// Planck's law: emitted radiance of a blackbody at `lambda_nm` and temperature `t_kelvin`,
/// in W / (m^2 sr m).
pub fn planck(lambda_nm: f32, t_kelvin: f32) -> f32 {
    if t_kelvin <= 0.0 {
        return 0.0;
    }
    const C: f64 = 299_792_458.0;
    const H: f64 = 6.626_069_57e-34;
    const KB: f64 = 1.380_648_8e-23;
    let l = lambda_nm as f64 * 1e-9;
    let t = t_kelvin as f64;
    ((2.0 * H * C * C) / (l.powi(5) * (((H * C) / (l * KB * t)).exp() - 1.0))) as f32
}

/// Any spectrum a scene can give. Evaluation dispatches statically.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    Constant(f32),
    /// Tabulated (measured, named, from a file, or a normalised blackbody), times a scale.
    Dense(Arc<DenseSpectrum>, f32),
    RgbAlbedo(RgbAlbedoSpectrum),
    RgbUnbounded(RgbUnboundedSpectrum),
    RgbIlluminant(RgbIlluminantSpectrum),
}

impl Spectrum {
    /// pbrt-v4's `BlackbodySpectrum`: Planck's law normalised to 1 at its peak (Wien's law).
    pub fn blackbody(t_kelvin: f32) -> Self {
        let lambda_max = 2.897_772_1e-3 / t_kelvin * 1e9;
        let norm = 1.0 / planck(lambda_max, t_kelvin);
        Spectrum::Dense(
            Arc::new(DenseSpectrum::from_fn(|l| planck(l, t_kelvin) * norm)),
            1.0,
        )
    }
    /// From (wavelength nm, value) pairs.
    pub fn from_pairs(pairs: &[(f32, f32)]) -> Self {
        Spectrum::Dense(
            Arc::new(DenseSpectrum::from_fn(|l| piecewise_linear(pairs, l))),
            1.0,
        )
    }

    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        match self {
            Spectrum::Constant(c) => *c,
            Spectrum::Dense(d, s) => d.eval(lambda) * s,
            Spectrum::RgbAlbedo(a) => a.rsp.eval(lambda),
            Spectrum::RgbUnbounded(u) => u.rsp.eval(lambda) * u.scale,
            Spectrum::RgbIlluminant(i) => {
                i.base.rsp.eval(lambda) * i.base.scale * i.illuminant.eval(lambda)
            }
        }
    }

    #[inline]
    pub fn sample(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Spectrum::Constant(c) => SampledSpectrum::splat(*c),
            Spectrum::Dense(d, s) => d.eval_sampled(lambda) * *s,
            Spectrum::RgbAlbedo(a) => a.rsp.eval_sampled(lambda),
            Spectrum::RgbUnbounded(u) => u.eval_sampled(lambda),
            Spectrum::RgbIlluminant(i) => i.eval_sampled(lambda),
        }
    }

    /// An upper bound of the spectrum's value over the visible range.
    pub fn max_value(&self) -> f32 {
        match self {
            Spectrum::Constant(c) => *c,
            Spectrum::Dense(d, s) => d.max_value() * s,
            Spectrum::RgbAlbedo(a) => a.rsp.max_value(),
            Spectrum::RgbUnbounded(u) => u.rsp.max_value() * u.scale,
            Spectrum::RgbIlluminant(i) => {
                i.base.rsp.max_value() * i.base.scale * i.illuminant.max_value()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dense spectrum's scalar and four-lane lookups give the same bits, so a value
    /// does not depend on which of them a caller used.
    #[test]
    fn dense_lookups_agree_bit_for_bit() {
        let d = DenseSpectrum::from_fn(|l| 1.0 + 0.5 * (l * 0.037).sin());
        let mut rng = crate::sampling::rng::SplitMix64::new(3);
        for _ in 0..10_000 {
            let (a, b) = rng.uniform2();
            let w = SampledWavelengths::sample_visible(a);
            let s = d.eval_sampled(&w);
            for (k, &l) in w.lambda().iter().enumerate() {
                assert_eq!(s[k].to_bits(), d.eval(l).to_bits(), "{l} nm");
            }
            let l = 360.0 + 469.99 * b;
            let w = SampledWavelengths::from_parts([l; 4], [1.0; 4]);
            assert_eq!(
                d.eval_sampled(&w)[0].to_bits(),
                d.eval(l).to_bits(),
                "{l} nm"
            );
        }
        // The ends, and just inside them.
        for l in [360.0, 360.0005, 829.9995, 830.0] {
            let w = SampledWavelengths::from_parts([l; 4], [1.0; 4]);
            assert_eq!(
                d.eval_sampled(&w)[0].to_bits(),
                d.eval(l).to_bits(),
                "{l} nm"
            );
        }
    }

    #[test]
    fn planck_reference_values() {
        // Values from pbrt-v4's spectrum tests / Planck's law, W/(m^2 sr m).
        let a = planck(483.0, 6000.0);
        assert!((a / 3.1849e13 - 1.0).abs() < 1e-3, "{a}");
        let b = planck(600.0, 4500.0);
        assert!((b / 7.46497e12 - 1.0).abs() < 1e-3, "{b}");
    }

    #[test]
    fn blackbody_is_one_at_its_peak() {
        let s = Spectrum::blackbody(5000.0);
        let peak = 2.897_772_1e-3 / 5000.0 * 1e9;
        assert!((s.eval(peak) - 1.0).abs() < 1e-3);
        assert!(s.eval(400.0) < 1.0 && s.eval(800.0) < 1.0);
    }

    #[test]
    fn sampled_evaluation_matches_scalar() {
        let d = DenseSpectrum::from_fn(|l| (l / 50.0).sin() + 2.0);
        for u in [0.0f32, 0.13, 0.5, 0.77, 0.999] {
            let w = SampledWavelengths::sample_visible(u);
            let s = d.eval_sampled(&w);
            for (k, l) in w.lambda().iter().enumerate() {
                assert!((s[k] - d.eval(*l)).abs() < 1e-5, "{l}");
            }
        }
        let w = SampledWavelengths::from_parts([300.0, 360.0, 830.0, 900.0], [1.0; 4]);
        let s = d.eval_sampled(&w);
        assert_eq!(s[0], 0.0);
        assert_eq!(s[3], 0.0);
        assert!((s[1] - d.eval(360.0)).abs() < 1e-5 && (s[2] - d.eval(830.0)).abs() < 1e-4);
    }

    #[test]
    fn piecewise_linear_interpolates() {
        let p = [(400.0, 1.0), (500.0, 3.0), (600.0, 2.0)];
        assert_eq!(piecewise_linear(&p, 450.0), 2.0);
        assert_eq!(piecewise_linear(&p, 600.0), 2.0);
        assert_eq!(piecewise_linear(&p, 399.0), 0.0);
        assert_eq!(piecewise_linear(&p, 400.0), 1.0);
    }
}
