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
    /// `distrib.pmf(i)` for each light, precomputed so that neither light sampling nor
    /// the MIS weight at an emitter hit divides.
    pmf: Vec<f32>,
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
        }
    }

    /// A light index and its probability.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        if self.pmf.is_empty() {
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
        if self.pmf.is_empty() {
            0.0
        } else {
            self.pmf[i]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::PointLight;
    use crate::spectrum::Spectrum;
    use glam::Vec3;

    /// The sampler picks lights as its power distribution's `sample_discrete` does, with
    /// the same probabilities bit for bit (it keeps them precomputed), zero power included.
    #[test]
    fn samples_as_the_power_distribution() {
        for scales in [&[1.0, 0.0, 3.0][..], &[0.0, 0.0], &[5.0], &[2.0, 1.0, 0.0]] {
            let lights: Vec<Light> = scales
                .iter()
                .map(|&scale| {
                    Light::Point(PointLight {
                        p: Vec3::ZERO,
                        i: Spectrum::Constant(1.0),
                        scale,
                    })
                })
                .collect();
            let s = PowerLightSampler::new(&lights);
            for u in [0.0, 0.2, 0.5, 0.9, 1.0 - f32::EPSILON, 1.0] {
                let (i, pmf, _) = s.distrib.sample_discrete(u);
                let want = (pmf != 0.0).then_some((i, pmf.to_bits()));
                assert_eq!(
                    s.sample(u).map(|(i, p)| (i, p.to_bits())),
                    want,
                    "{scales:?} {u}"
                );
            }
            for i in 0..lights.len() {
                assert_eq!(s.pmf(i).to_bits(), s.distrib.pmf(i).to_bits());
            }
        }
        assert_eq!(PowerLightSampler::new(&[]).sample(0.5), None);
    }
}
