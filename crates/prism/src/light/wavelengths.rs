//! Wavelengths drawn in proportion to a light's emitted spectral power, for photons
//! that carry one wavelength each: a sodium lamp's photons sit at its lines, a
//! blackbody's follow Planck's law, an RGB emitter's follow its illuminant spectrum.
//!
//! The light's power is tabulated at every nm from 360 to 830 nm (`Light::phi`, or the
//! power function a caller gives); each 1 nm bin takes the mean of its two ends, the
//! exact integral over it of prism's tabulated spectra (linear between whole nm), so
//! the samples follow the spectrum itself and a bin is empty only where the spectrum
//! is zero on all of it. A floor of 1e-3 of the mean bin is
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
        let mut w: Vec<f32> = (0..BINS).map(|i| 0.5 * (at[i] + at[i + 1])).collect();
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
        let total: f32 = (0..BINS).map(|i| w.pdf(LAMBDA_MIN + i as f32 + 0.5)).sum();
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

    /// Wavelengths drawn for a sodium lamp, prism's red+green metamer and a 3000 K
    /// blackbody pass a chi-square test (1 nm cells, pooled below 5 expected) against
    /// each spectrum's own integral over the cells (a 16-point midpoint rule), mixed
    /// with the 1e-3 floor the sampler adds by design.
    #[test]
    fn wavelengths_follow_the_spectrum_chi_square() {
        use crate::material::chi2::{chi2_p_value, chi2_statistic, sidak_threshold};
        use crate::spectrum::named::named_spectrum;
        let spectra = [
            ("prism-lps", named_spectrum("prism-lps").unwrap()),
            (
                "prism-red-green",
                named_spectrum("prism-red-green").unwrap(),
            ),
            ("blackbody 3000 K", Spectrum::blackbody(3000.0)),
        ];
        let n = 200_000;
        for (name, s) in spectra {
            let w = EmissionWavelengths::of_light(&point(s.clone()));
            let mut cells: Vec<f64> = (0..BINS)
                .map(|i| {
                    (0..16)
                        .map(|k| s.eval(LAMBDA_MIN + i as f32 + (k as f32 + 0.5) / 16.0) as f64)
                        .sum::<f64>()
                        / 16.0
                })
                .collect();
            let mean = cells.iter().sum::<f64>() / BINS as f64;
            for c in &mut cells {
                *c += FLOOR as f64 * mean;
            }
            let total: f64 = cells.iter().sum();
            let expected: Vec<f64> = cells.iter().map(|c| c / total * n as f64).collect();
            let mut observed = vec![0.0f64; BINS];
            let mut rng = crate::sampling::rng::SplitMix64::new(17);
            for _ in 0..n {
                let (l, _) = w.sample(rng.uniform());
                observed[((l - LAMBDA_MIN) as usize).min(BINS - 1)] += 1.0;
            }
            let (chi2, dof) = chi2_statistic(&observed, &expected);
            let p = chi2_p_value(chi2, dof);
            assert!(p > sidak_threshold(), "{name}: chi2 {chi2} dof {dof} p {p}");
        }
    }
}
