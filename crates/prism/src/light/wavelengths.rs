//! Wavelengths drawn in proportion to a light's emitted spectral power, for photons
//! that carry one wavelength each: a sodium lamp's photons sit at its lines, a
//! blackbody's follow Planck's law, an RGB emitter's follow its illuminant spectrum.
//!
//! The light's power is tabulated at every nm from 360 to 830 nm (`Light::phi`, or the
//! power function a caller gives); each 1 nm bin takes the larger of its two ends,
//! since prism's tabulated spectra are linear between whole nm and a bin is then empty
//! only where the spectrum is zero on all of it. A floor of 1e-3 of the mean bin is
//! added everywhere (a defensive mixture, Hesterberg 1995): no wavelength a light
//! emits is left out, whatever the shape of its spectrum, and the photons' weights
//! (power divided by this density) stay unbiased.

use super::Light;
use crate::sampling::Distribution1D;
use crate::spectrum::sampled::{LAMBDA_MAX, LAMBDA_MIN};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

/// Bins of the table: one per nm.
const BINS: usize = (LAMBDA_MAX - LAMBDA_MIN) as usize;

/// Share of the mean bin added to every bin.
const FLOOR: f32 = 1e-3;

/// A light's spectral power as a sampling distribution over wavelength.
#[derive(Clone, Debug)]
pub struct EmissionWavelengths {
    distrib: Distribution1D,
}

impl EmissionWavelengths {
    /// The distribution of `light`'s power.
    pub fn of_light(light: &Light) -> Self {
        Self::from_power(|lambda| light.phi(lambda))
    }

    /// The distribution of a power spectrum given four wavelengths at a time.
    pub fn from_power(power: impl Fn(&SampledWavelengths) -> SampledSpectrum) -> Self {
        let mut at = vec![0.0f32; BINS + 1];
        for (k, chunk) in at.chunks_mut(4).enumerate() {
            let l = |i: usize| LAMBDA_MIN + (4 * k + i).min(BINS) as f32;
            let lambda = SampledWavelengths::from_parts([l(0), l(1), l(2), l(3)], [1.0; 4]);
            let p = power(&lambda);
            for (i, v) in chunk.iter_mut().enumerate() {
                *v = if p[i].is_finite() { p[i].max(0.0) } else { 0.0 };
            }
        }
        let mut w: Vec<f32> = (0..BINS).map(|i| at[i].max(at[i + 1])).collect();
        let mean = w.iter().map(|&v| v as f64).sum::<f64>() / BINS as f64;
        let floor = if mean > 0.0 { FLOOR * mean as f32 } else { 1.0 };
        for v in &mut w {
            *v += floor;
        }
        Self {
            distrib: Distribution1D::new(&w),
        }
    }

    /// A wavelength (nm) from `u` and its density (per nm).
    #[inline]
    pub fn sample(&self, u: f32) -> (f32, f32) {
        let (x, pdf, _) = self.distrib.sample_continuous(u);
        let span = LAMBDA_MAX - LAMBDA_MIN;
        (LAMBDA_MIN + x * span, pdf / span)
    }

    /// The density (per nm) with which `sample` gives `lambda`.
    #[inline]
    pub fn pdf(&self, lambda: f32) -> f32 {
        if !(LAMBDA_MIN..LAMBDA_MAX).contains(&lambda) {
            return 0.0;
        }
        let i = ((lambda - LAMBDA_MIN) as usize).min(BINS - 1);
        self.distrib.density(i) / (LAMBDA_MAX - LAMBDA_MIN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::PointLight;
    use crate::spectrum::Spectrum;
    use glam::Vec3;

    fn point(s: Spectrum) -> Light {
        Light::Point(PointLight {
            p: Vec3::ZERO,
            i: s,
            scale: 1.0,
        })
    }

    /// The density integrates to one and is what `sample` reports; a line spectrum's
    /// samples fall on its line (but for the floor's share).
    #[test]
    fn density_integrates_to_one_and_lines_are_hit() {
        let line = Spectrum::from_pairs(&[(588.0, 0.0), (589.0, 1.0), (590.0, 0.0)]);
        let w = EmissionWavelengths::of_light(&point(line));
        let total: f32 = (0..BINS)
            .map(|i| w.pdf(LAMBDA_MIN + i as f32 + 0.5))
            .sum();
        assert!((total - 1.0).abs() < 1e-4, "{total}");
        let n = 10_000;
        let mut on_line = 0;
        for k in 0..n {
            let (l, pdf) = w.sample((k as f32 + 0.5) / n as f32);
            assert_eq!(pdf, w.pdf(l), "{l}");
            on_line += (588.0..590.0).contains(&l) as usize;
        }
        // Two bins of the line against 470 bins of floor at 1e-3 of the mean: all but
        // about 0.1 % of the samples.
        assert!(on_line as f32 >= 0.995 * n as f32, "{on_line}");
    }
}
