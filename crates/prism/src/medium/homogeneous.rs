//! A homogeneous medium (pbrt-v4's `HomogeneousMedium`, 4th ed. section 11.4.1):
//! constant absorption, scattering and emission everywhere, so its majorant is its own
//! extinction and a ray crosses it in one majorant segment.

use super::{MajorantSegment, MediumModel, MediumProperties, PhaseFunction};
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use glam::Vec3;

/// Constant coefficients (per unit distance), emission and phase function.
#[derive(Clone, Debug)]
pub struct HomogeneousMedium {
    sigma_a: Spectrum,
    sigma_s: Spectrum,
    /// pbrt-v4's "scale" of both coefficients.
    sigma_scale: f32,
    le: Spectrum,
    /// pbrt-v4's "Lescale" times the photometric normalisation of `le`.
    le_scale: f32,
    phase: PhaseFunction,
}

impl HomogeneousMedium {
    /// `le_scale` multiplies `le` as given (the builder folds in the normalisation).
    pub fn new(
        sigma_a: Spectrum,
        sigma_s: Spectrum,
        sigma_scale: f32,
        le: Spectrum,
        le_scale: f32,
        phase: PhaseFunction,
    ) -> Self {
        Self {
            sigma_a,
            sigma_s,
            sigma_scale,
            le,
            le_scale,
            phase,
        }
    }

    /// Extinction sigma_a + sigma_s at `lambda`.
    #[inline]
    pub fn sigma_t(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        (self.sigma_a.sample(lambda) + self.sigma_s.sample(lambda)) * self.sigma_scale
    }

    /// The medium at a path's wavelengths: its spectra evaluated once, for the many
    /// lookups of a bounce (first collision, majorant, properties, shadow rays).
    #[inline]
    pub fn at_wavelengths(&self, lambda: &SampledWavelengths) -> SampledHomogeneous {
        let props = self.properties(Vec3::ZERO, lambda);
        SampledHomogeneous {
            sigma_t: props.sigma_a + props.sigma_s,
            props,
        }
    }
}

/// A [`HomogeneousMedium`] evaluated at one set of wavelengths (valid only for those).
#[derive(Clone, Copy, Debug)]
pub struct SampledHomogeneous {
    props: MediumProperties,
    sigma_t: SampledSpectrum,
}

impl MediumModel for SampledHomogeneous {
    type Majorants<'a> = std::option::IntoIter<MajorantSegment>;

    #[inline]
    fn majorants<'a>(
        &'a self,
        _o: Vec3,
        _d: Vec3,
        t_max: f32,
        _lambda: &SampledWavelengths,
    ) -> Self::Majorants<'a> {
        Some(MajorantSegment {
            t_min: 0.0,
            t_max,
            sigma_maj: self.sigma_t,
        })
        .into_iter()
    }

    #[inline]
    fn properties(&self, _p: Vec3, _lambda: &SampledWavelengths) -> MediumProperties {
        self.props
    }

    fn is_emissive(&self) -> bool {
        !self.props.le.is_zero()
    }

    #[inline]
    fn uniform_extinction(&self, _lambda: &SampledWavelengths) -> Option<SampledSpectrum> {
        Some(self.sigma_t)
    }

    #[inline]
    fn first_collision(&self, u: f32, _lambda: &SampledWavelengths) -> f32 {
        let sigma0 = self.sigma_t[0];
        if sigma0 > 0.0 {
            0.0 + super::free_flight(u, sigma0)
        } else {
            f32::INFINITY
        }
    }
}

impl MediumModel for HomogeneousMedium {
    type Majorants<'a> = std::option::IntoIter<MajorantSegment>;

    fn majorants<'a>(
        &'a self,
        _o: Vec3,
        _d: Vec3,
        t_max: f32,
        lambda: &SampledWavelengths,
    ) -> Self::Majorants<'a> {
        Some(MajorantSegment {
            t_min: 0.0,
            t_max,
            sigma_maj: self.sigma_t(lambda),
        })
        .into_iter()
    }

    #[inline]
    fn properties(&self, _p: Vec3, lambda: &SampledWavelengths) -> MediumProperties {
        MediumProperties {
            sigma_a: self.sigma_a.sample(lambda) * self.sigma_scale,
            sigma_s: self.sigma_s.sample(lambda) * self.sigma_scale,
            le: if self.le_scale > 0.0 {
                self.le.sample(lambda) * self.le_scale
            } else {
                SampledSpectrum::ZERO
            },
            phase: self.phase,
        }
    }

    fn is_emissive(&self) -> bool {
        self.le_scale > 0.0 && self.le.max_value() > 0.0
    }

    #[inline]
    fn uniform_extinction(&self, lambda: &SampledWavelengths) -> Option<SampledSpectrum> {
        Some(self.sigma_t(lambda))
    }

    #[inline]
    fn first_collision(&self, u: f32, lambda: &SampledWavelengths) -> f32 {
        // The same arithmetic as sample_t_maj's first step over the one segment.
        let sigma0 = self.sigma_t(lambda)[0];
        if sigma0 > 0.0 {
            0.0 + super::free_flight(u, sigma0)
        } else {
            f32::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_segment_with_the_extinction() {
        let m = HomogeneousMedium::new(
            Spectrum::Constant(0.25),
            Spectrum::Constant(0.5),
            2.0,
            Spectrum::Constant(0.0),
            0.0,
            PhaseFunction::Isotropic,
        );
        let lambda = SampledWavelengths::sample_visible(0.3);
        let segs: Vec<_> = m.majorants(Vec3::ZERO, Vec3::X, 3.0, &lambda).collect();
        assert_eq!(segs.len(), 1);
        assert_eq!((segs[0].t_min, segs[0].t_max), (0.0, 3.0));
        assert_eq!(segs[0].sigma_maj, SampledSpectrum::splat(1.5));
        let p = m.properties(Vec3::ONE, &lambda);
        assert_eq!(p.sigma_a, SampledSpectrum::splat(0.5));
        assert_eq!(p.sigma_s, SampledSpectrum::splat(1.0));
        assert!(p.le.is_zero() && !m.is_emissive());
    }
}
