//! Infinite lights (pbrt-v4 `UniformInfiniteLight` and `ImageInfiniteLight`, PBR book
//! 4th ed. section 12.5): radiance arriving from every direction at infinity, found by
//! rays that leave the scene.
//!
//! The image light looks its radiance up in an environment image (nearest pixel, RGB as
//! an illuminant spectrum) through an `EnvMapping`, and samples directions from a
//! piecewise-constant distribution over the image (the pixels' channel average, times
//! sin(theta) for lat-long maps, whose pixels shrink towards the poles). For MIS,
//! pbrt-v4's compensated distribution (section 12.5.2, `allowIncompletePDF`) subtracts
//! the average so light sampling concentrates on what BSDF sampling finds poorly; a
//! uniform light is then not light-sampled at all.

use super::mapping::EnvMapping;
use super::LightLiSample;
use crate::geometry::Transform;
use crate::imageio::RgbImage;
use crate::sampling::warp::{sample_uniform_sphere, uniform_sphere_pdf};
use crate::sampling::PiecewiseConstant2D;
use crate::spectrum::color::luminance;
use crate::spectrum::rgb::RgbUnboundedSpectrum;
use crate::spectrum::{DenseSpectrum, SampledSpectrum, SampledWavelengths, Spectrum};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Radiance `scale * l` from every direction.
#[derive(Clone, Debug)]
pub struct UniformInfiniteLight {
    pub l: Spectrum,
    pub scale: f32,
    /// The scene's bounding sphere, set by `Light::preprocess`.
    pub scene_center: Vec3,
    pub scene_radius: f32,
}

impl UniformInfiniteLight {
    #[inline]
    pub fn le(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        self.l.sample(lambda) * self.scale
    }

    /// Uniform directions; none when the caller combines with BSDF sampling, which
    /// already samples a constant environment as well as it can be (pbrt-v4).
    #[inline]
    pub fn sample_li(
        &self,
        p_ref: Vec3,
        u: Vec2,
        lambda: &SampledWavelengths,
        allow_incomplete_pdf: bool,
    ) -> Option<LightLiSample> {
        if allow_incomplete_pdf {
            return None;
        }
        let wi = sample_uniform_sphere(u);
        Some(LightLiSample {
            l: self.le(lambda),
            wi,
            pdf: uniform_sphere_pdf(),
            p_light: p_ref + wi * (2.0 * self.scene_radius),
            n_light: Vec3::ZERO,
        })
    }

    #[inline]
    pub fn pdf_li(&self, allow_incomplete_pdf: bool) -> f32 {
        if allow_incomplete_pdf {
            0.0
        } else {
            uniform_sphere_pdf()
        }
    }

    /// pbrt-v4: the power through the scene's bounding disk, 4 pi * pi r^2 * L.
    pub fn phi(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        self.le(lambda) * (4.0 * PI * PI * self.scene_radius * self.scene_radius)
    }
}

/// An environment image lighting the scene from infinity.
#[derive(Clone, Debug)]
pub struct ImageInfiniteLight {
    /// The CTM at the `LightSource`, inverted: orients the map.
    pub light_from_world: Transform,
    pub mapping: EnvMapping,
    width: usize,
    height: usize,
    /// Each pixel's RGB (clamped at zero) as the unbounded part of an illuminant
    /// spectrum, fitted once at load.
    pixels: Vec<RgbUnboundedSpectrum>,
    illuminant: &'static DenseSpectrum,
    pub scale: f32,
    distribution: PiecewiseConstant2D,
    compensated: PiecewiseConstant2D,
    /// The scene's bounding sphere, set by `Light::preprocess`.
    pub scene_center: Vec3,
    pub scene_radius: f32,
}

impl ImageInfiniteLight {
    /// From linear RGB, oriented by `world_from_light`.
    pub fn new(
        world_from_light: Transform,
        image: &RgbImage,
        mapping: EnvMapping,
        scale: f32,
    ) -> Self {
        let (w, h) = (image.width as usize, image.height as usize);
        let clamped = |p: &[f32; 3]| p.map(|c| if c.is_finite() { c.max(0.0) } else { 0.0 });
        let pixels = image
            .pixels
            .iter()
            .map(|p| RgbUnboundedSpectrum::new(clamped(p)))
            .collect();
        // pbrt-v4's `Image::GetSamplingDistribution`: the channel average at each pixel,
        // times the pixel's solid angle per unit image area for lat-long maps.
        let mut d: Vec<f32> = image
            .pixels
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let c = clamped(p);
                let avg = (c[0] + c[1] + c[2]) / 3.0;
                match mapping {
                    EnvMapping::EqualArea => avg,
                    EnvMapping::Equirect => avg * (PI * ((i / w) as f32 + 0.5) / h as f32).sin(),
                }
            })
            .collect();
        let distribution = PiecewiseConstant2D::new(&d, w, h);
        let average = (d.iter().map(|&v| v as f64).sum::<f64>() / d.len() as f64) as f32;
        for v in &mut d {
            *v = (*v - average).max((0.001 * average).min(*v));
        }
        let compensated = PiecewiseConstant2D::new(&d, w, h);
        Self {
            light_from_world: world_from_light.inverse(),
            mapping,
            width: w,
            height: h,
            pixels,
            illuminant: crate::spectrum::named::std_illuminant_d65(),
            scale,
            distribution,
            compensated,
            scene_center: Vec3::ZERO,
            scene_radius: 0.0,
        }
    }

    /// Radiance at image coordinates `uv` (nearest pixel).
    #[inline]
    fn lookup(&self, uv: Vec2, lambda: &SampledWavelengths) -> SampledSpectrum {
        let (x, y) = self.mapping.pixel(uv, self.width, self.height);
        self.pixels[y * self.width + x].eval_sampled(lambda)
            * self.illuminant.eval_sampled(lambda)
            * self.scale
    }

    /// Light-space unit direction of the world direction `w`.
    #[inline]
    fn to_light(&self, w: Vec3) -> Vec3 {
        self.light_from_world.vector(w).normalize_or_zero()
    }

    /// Radiance arriving along world direction `-w`, i.e. seen looking along `w`.
    #[inline]
    pub fn le(&self, w: Vec3, lambda: &SampledWavelengths) -> SampledSpectrum {
        let (uv, _) = self.mapping.dir_to_uv(self.to_light(w));
        self.lookup(uv, lambda)
    }

    fn distribution(&self, allow_incomplete_pdf: bool) -> &PiecewiseConstant2D {
        if allow_incomplete_pdf {
            &self.compensated
        } else {
            &self.distribution
        }
    }

    #[inline]
    pub fn sample_li(
        &self,
        p_ref: Vec3,
        u: Vec2,
        lambda: &SampledWavelengths,
        allow_incomplete_pdf: bool,
    ) -> Option<LightLiSample> {
        let (uv, map_pdf) = self.distribution(allow_incomplete_pdf).sample(u);
        if map_pdf == 0.0 {
            return None;
        }
        let (wl, dw_duv) = self.mapping.uv_to_dir(uv);
        if dw_duv == 0.0 {
            return None;
        }
        let wi = self
            .light_from_world
            .m_inv
            .transform_vector3(wl)
            .normalize_or_zero();
        let l = self.lookup(uv, lambda);
        if l.is_zero() || wi == Vec3::ZERO {
            return None;
        }
        Some(LightLiSample {
            l,
            wi,
            pdf: map_pdf / dw_duv,
            p_light: p_ref + wi * (2.0 * self.scene_radius),
            n_light: Vec3::ZERO,
        })
    }

    /// Solid-angle density of `sample_li` for the world direction `w`.
    #[inline]
    pub fn pdf_li(&self, w: Vec3, allow_incomplete_pdf: bool) -> f32 {
        let (uv, dw_duv) = self.mapping.dir_to_uv(self.to_light(w));
        if dw_duv == 0.0 {
            return 0.0;
        }
        self.distribution(allow_incomplete_pdf).pdf(uv) / dw_duv
    }

    /// pbrt-v4: pi r^2 times the radiance integrated over the sphere.
    pub fn phi(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        let mut sum = SampledSpectrum::ZERO;
        for y in 0..self.height {
            let omega = self.mapping.pixel_solid_angle(y, self.width, self.height) as f32;
            let mut row = SampledSpectrum::ZERO;
            for p in &self.pixels[y * self.width..(y + 1) * self.width] {
                row += p.eval_sampled(lambda);
            }
            sum += row * omega;
        }
        sum * self.illuminant.eval_sampled(lambda)
            * (self.scale * PI * self.scene_radius * self.scene_radius)
    }
}

/// pbrt-v4's k_e for an image infinite light's `illuminance`: the map's luminance
/// weighted by cos(theta) over the light-space upper hemisphere (+z), summed over pixel
/// centres with weight 2 pi / N for an N-pixel equal-area map. That weight is half of
/// each pixel's solid angle 4 pi / N, so k_e is half the map's illuminance and
/// `illuminance` E_v makes the map's actual upper-hemisphere illuminance 2 E_v; prism
/// keeps pbrt-v4's definition so scenes light the same, and uses half of the solid
/// angle for lat-long pixels too.
pub fn pbrt_illuminance(image: &RgbImage, mapping: EnvMapping) -> f64 {
    let (w, h) = (image.width as usize, image.height as usize);
    let mut sum = 0.0f64;
    for y in 0..h {
        let omega = mapping.pixel_solid_angle(y, w, h);
        for x in 0..w {
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let (d, _) = mapping.uv_to_dir(uv);
            if d.z <= 0.0 {
                continue;
            }
            sum += luminance(image.pixels[y * w + x]) as f64 * d.z as f64 * 0.5 * omega;
        }
    }
    sum
}

#[cfg(test)]
#[path = "infinite_tests.rs"]
mod tests;
