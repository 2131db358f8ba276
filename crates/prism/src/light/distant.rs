//! Distant (directional) lights (pbrt-v4 `DistantLight`, PBR book 4th ed. section
//! 12.4): radiance `scale * l` arriving from one direction, so a surface facing it
//! receives irradiance `scale * l`. Its power needs the scene's bounding sphere
//! (`preprocess`).

use super::LightLiSample;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use glam::Vec3;
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct DistantLight {
    /// Unit direction towards the light.
    pub w: Vec3,
    pub l: Spectrum,
    pub scale: f32,
    /// The scene's bounding sphere (centre and radius), set by `Light::preprocess`.
    pub scene_center: Vec3,
    pub scene_radius: f32,
}

impl DistantLight {
    #[inline]
    pub fn sample_li(&self, p_ref: Vec3, lambda: &SampledWavelengths) -> LightLiSample {
        LightLiSample {
            l: self.l.sample(lambda) * self.scale,
            wi: self.w,
            pdf: 1.0,
            // Outside the scene: the shadow ray crosses all of it.
            p_light: p_ref + self.w * (2.0 * self.scene_radius),
            n_light: Vec3::ZERO,
        }
    }

    /// The power through the scene's bounding disk, pi r^2 E.
    pub fn phi(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        self.l.sample(lambda) * (self.scale * PI * self.scene_radius * self.scene_radius)
    }
}
