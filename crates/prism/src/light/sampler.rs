//! Light selection with probability proportional to emitted power (pbrt-v4
//! `PowerLightSampler`).
//!
//! pbrt-v4 estimates each light's power at the four wavelengths of one sample; a line
//! spectrum (a sodium lamp's 589 nm doublet fills 4 nm of the 1 nm table) is then
//! usually missed, its power is 0 and next-event estimation never picks it. prism
//! averages the estimate over `POWER_WAVELENGTH_SETS` stratified sets (256 wavelengths,
//! 0.5-0.6 nm apart from 500 to 600 nm), which finds such lines; image lights keep pbrt-v4's
//! single set, as their power already integrates the whole map.

use super::Light;
use crate::sampling::Distribution1D;
use crate::spectrum::SampledWavelengths;

/// Sets of four wavelengths a light's power is averaged over.
const POWER_WAVELENGTH_SETS: usize = 64;

#[derive(Clone, Debug, Default)]
pub struct PowerLightSampler {
    distrib: Distribution1D,
    /// `distrib`'s pmf of each light, computed once: a division per light sample is a
    /// wait in every next-event estimate.
    pmf: Vec<f32>,
    count: usize,
}

impl PowerLightSampler {
    pub fn new(lights: &[Light]) -> Self {
        let sets: Vec<SampledWavelengths> = (0..POWER_WAVELENGTH_SETS)
            .map(|k| {
                SampledWavelengths::sample_visible(
                    (k as f32 + 0.5) / (4 * POWER_WAVELENGTH_SETS) as f32,
                )
            })
            .collect();
        let one = [SampledWavelengths::sample_visible(0.5)];
        let power: Vec<f32> = lights
            .iter()
            .map(|l| {
                let sets: &[SampledWavelengths] = match l {
                    Light::ImageInfinite(_) => &one,
                    Light::Volume(v) => return v.power.max(0.0),
                    _ => &sets,
                };
                let p = sets
                    .iter()
                    .map(|lambda| l.phi(lambda).safe_div(lambda.pdf()).average())
                    .sum::<f32>()
                    / sets.len() as f32;
                if p.is_finite() {
                    p.max(0.0)
                } else {
                    0.0
                }
            })
            .collect();
        let distrib = Distribution1D::new(&power);
        Self {
            pmf: (0..lights.len()).map(|i| distrib.pmf(i)).collect(),
            distrib,
            count: lights.len(),
        }
    }

    /// A light index and its probability.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        if self.count == 0 {
            return None;
        }
        let i = self.distrib.find(u);
        let pmf = self.pmf[i];
        if pmf == 0.0 {
            None
        } else {
            Some((i, pmf))
        }
    }

    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        if self.count == 0 {
            0.0
        } else {
            self.pmf[i]
        }
    }
}
