//! Lights (pbrt-v4 chapter 12): point, spot and distant lights, diffuse area lights,
//! and uniform and image infinite lights, with pbrt-v4's photometric normalisation (an
//! emitter's spectrum is scaled to unit luminance before its `scale`), and
//! power-proportional light selection.

pub mod distant;
pub mod emission;
pub mod infinite;
pub mod mapping;
pub mod moving;
pub mod sampler;
pub mod spot;
pub mod volume;
pub mod wavelengths;

pub use distant::DistantLight;
pub use emission::LightLeSample;
pub use infinite::{ImageInfiniteLight, UniformInfiniteLight};
pub use mapping::EnvMapping;
pub use moving::{MovingAreaLight, MovingLight};
pub use sampler::PowerLightSampler;
pub use spot::SpotLight;
pub use volume::VolumeLight;
pub use wavelengths::EmissionWavelengths;

use crate::geometry::Bounds3;
use crate::sampling::rng::hash_float;
use crate::shape::{uniform_area_pdf_to_solid_angle, ShapeRef, Shapes};
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use crate::texture::{FloatTexture, TextureEvalContext};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::sync::Arc;

/// Incident radiance sampled from a light at a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightLiSample {
    pub l: SampledSpectrum,
    pub wi: Vec3,
    /// Solid-angle density (the discrete probability 1 for delta lights).
    pub pdf: f32,
    pub p_light: Vec3,
    pub n_light: Vec3,
}

/// An isotropic point light of intensity `scale * i` (W/sr per unit luminance).
#[derive(Clone, Debug)]
pub struct PointLight {
    pub p: Vec3,
    pub i: Spectrum,
    pub scale: f32,
}

/// A diffuse emitter on one shape: radiance `scale * l` from the side its normal faces,
/// or from both with `two_sided`.
#[derive(Clone, Debug)]
pub struct DiffuseAreaLight {
    pub shape: ShapeRef,
    pub l: Spectrum,
    pub scale: f32,
    pub two_sided: bool,
    pub area: f32,
    /// A flat triangle's vertices and oriented unit normal, copied here so sampling it
    /// touches one cache line instead of the mesh's index and vertex arrays.
    pub flat_triangle: Option<([Vec3; 3], Vec3)>,
    /// The shape's alpha cut-out, which also masks the emission (pbrt-v4's
    /// `DiffuseAreaLight::AlphaMasked`).
    pub alpha: Option<Arc<FloatTexture>>,
}

impl DiffuseAreaLight {
    pub fn new(shapes: &Shapes, shape: ShapeRef, l: Spectrum, scale: f32, two_sided: bool) -> Self {
        let area = shapes.area(shape);
        let flat_triangle = match shape {
            ShapeRef::Triangle { mesh, tri } if shapes.meshes[mesh as usize].n.is_empty() => {
                let m = &shapes.meshes[mesh as usize];
                let v = m.vertices(tri as usize);
                let n = (v[0] - v[2]).cross(v[1] - v[2]).normalize_or_zero();
                Some((v, if m.flip_normals { -n } else { n }))
            }
            _ => None,
        };
        Self {
            shape,
            l,
            scale,
            two_sided,
            area,
            flat_triangle,
            alpha: None,
        }
    }

    /// True where the alpha cut-out hides the emission at point `p` (with surface
    /// coordinates `uv`, computed only if the light has a cut-out): pbrt-v4 masks a
    /// point of alpha a < 1 by a hash of its position, so with probability 1 - a,
    /// whatever looks at it.
    #[inline]
    pub fn alpha_masked(&self, p: Vec3, uv: impl FnOnce() -> Vec2) -> bool {
        let Some(alpha) = &self.alpha else {
            return false;
        };
        let a = alpha.evaluate(&TextureEvalContext {
            p,
            n: Vec3::ZERO,
            uv: uv(),
        });
        if a >= 1.0 {
            return false;
        }
        if a <= 0.0 {
            return true;
        }
        let words = p.to_array().map(|x| x.to_bits() as u64);
        hash_float(&words) > a
    }
}

impl DiffuseAreaLight {
    /// Emitted radiance leaving a point with geometric normal `n` in direction `w`.
    #[inline]
    pub fn radiance(&self, n: Vec3, w: Vec3, lambda: &SampledWavelengths) -> SampledSpectrum {
        if !self.two_sided && n.dot(w) < 0.0 {
            return SampledSpectrum::ZERO;
        }
        self.l.sample(lambda) * self.scale
    }
}

impl Light {
    /// Radiance an area light (static or moving) emits from a point `p` (surface
    /// coordinates `uv`, asked for only under an alpha cut-out) with geometric normal
    /// `n` in direction `w`; zero for other lights.
    #[inline]
    pub fn area_radiance(
        &self,
        p: Vec3,
        uv: impl FnOnce() -> Vec2,
        n: Vec3,
        w: Vec3,
        lambda: &SampledWavelengths,
    ) -> SampledSpectrum {
        match self {
            Light::DiffuseArea(al) => {
                if al.alpha_masked(p, uv) {
                    return SampledSpectrum::ZERO;
                }
                al.radiance(n, w, lambda)
            }
            Light::MovingArea(al) => al.radiance(n, w, lambda),
            _ => SampledSpectrum::ZERO,
        }
    }
}

#[derive(Clone, Debug)]
pub enum Light {
    Point(PointLight),
    DiffuseArea(DiffuseAreaLight),
    Spot(SpotLight),
    Distant(DistantLight),
    UniformInfinite(UniformInfiniteLight),
    ImageInfinite(Arc<ImageInfiniteLight>),
    /// A point, spot or distant light that moves over the shutter interval.
    Moving(Arc<MovingLight>),
    /// A diffuse emitter on a shape that moves over the shutter interval.
    MovingArea(Arc<MovingAreaLight>),
    /// An emissive medium, sampled by the volumetric path tracer (`integrator::volpath`)
    /// with the medium's properties; `sample_li` knows nothing of media and returns None.
    Volume(Arc<VolumeLight>),
}

impl Light {
    /// True if the light is a delta distribution (cannot be hit by rays).
    #[inline]
    pub fn is_delta(&self) -> bool {
        matches!(
            self,
            Light::Point(_) | Light::Spot(_) | Light::Distant(_) | Light::Moving(_)
        )
    }

    /// True for lights at infinity, found by rays that leave the scene.
    #[inline]
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::UniformInfinite(_) | Light::ImageInfinite(_))
    }

    /// pbrt-v4's `Preprocess`: lights at infinity need the scene's bounding sphere.
    pub fn preprocess(&mut self, scene_bounds: &Bounds3) {
        let (c, r) = scene_bounds.bounding_sphere();
        match self {
            Light::Distant(l) => (l.scene_center, l.scene_radius) = (c, r),
            Light::UniformInfinite(l) => (l.scene_center, l.scene_radius) = (c, r),
            Light::ImageInfinite(l) => {
                let l = Arc::make_mut(l);
                (l.scene_center, l.scene_radius) = (c, r);
            }
            Light::Moving(l) => {
                if let Light::Distant(d) = &mut Arc::make_mut(l).light {
                    (d.scene_center, d.scene_radius) = (c, r);
                }
            }
            _ => {}
        }
    }

    /// Samples incident radiance at `p_ref`, a point with shading normal `n_ref` on a
    /// surface or in a medium (`n_ref` zero), which a triangle's sampling follows. With
    /// `allow_incomplete_pdf` (pbrt-v4's flag for sampling combined with BSDF sampling by
    /// MIS) infinite lights may leave out directions BSDF sampling finds well. Moving lights are where they are at
    /// `time`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn sample_li(
        &self,
        shapes: &Shapes,
        p_ref: Vec3,
        n_ref: Vec3,
        u: Vec2,
        lambda: &SampledWavelengths,
        allow_incomplete_pdf: bool,
        time: f32,
    ) -> Option<LightLiSample> {
        match self {
            Light::Moving(ml) => ml.sample_li(p_ref, lambda, time),
            Light::MovingArea(al) => al.sample_li(p_ref, u, lambda, time),
            Light::Spot(sl) => sl.sample_li(p_ref, lambda),
            Light::Distant(dl) => Some(dl.sample_li(p_ref, lambda)),
            Light::UniformInfinite(il) => il.sample_li(p_ref, u, lambda, allow_incomplete_pdf),
            Light::ImageInfinite(il) => il.sample_li(p_ref, u, lambda, allow_incomplete_pdf),
            Light::Point(pl) => moving::point_li(pl.p, &pl.i, pl.scale, p_ref, lambda),
            Light::Volume(_) => None,
            Light::DiffuseArea(al) => {
                let ss = match al.flat_triangle {
                    Some((v, n)) => {
                        let (b, pdf) =
                            crate::shape::sample_triangle_from(&v, al.area, p_ref, n_ref, u)?;
                        let p = v[0] * b[0] + v[1] * b[1] + v[2] * b[2];
                        let pdf = pdf.unwrap_or_else(|| {
                            uniform_area_pdf_to_solid_angle(p_ref, p, n, al.area)
                        });
                        crate::shape::ShapeSample { p, n, pdf }
                    }
                    None => shapes.sample_from(al.shape, p_ref, n_ref, u)?,
                };
                if ss.pdf == 0.0 || !ss.pdf.is_finite() {
                    return None;
                }
                let wi = (ss.p - p_ref).normalize_or_zero();
                if wi == Vec3::ZERO {
                    return None;
                }
                let l = al.radiance(ss.n, -wi, lambda);
                if l.is_zero() || al.alpha_masked(ss.p, || shapes.uv_at(al.shape, ss.p)) {
                    return None;
                }
                Some(LightLiSample {
                    l,
                    wi,
                    pdf: ss.pdf,
                    p_light: ss.p,
                    n_light: ss.n,
                })
            }
        }
    }

    /// Solid-angle density of `sample_li` at `p_ref` (shading normal `n_ref`) for the
    /// light point `p_light`, found by a ray at `time`.
    #[inline]
    pub fn pdf_li(
        &self,
        shapes: &Shapes,
        p_ref: Vec3,
        n_ref: Vec3,
        p_light: Vec3,
        n_light: Vec3,
        time: f32,
    ) -> f32 {
        match self {
            Light::MovingArea(al) => al.pdf_li(p_ref, p_light, n_light, time),
            Light::Point(_)
            | Light::Moving(_)
            | Light::Spot(_)
            | Light::Distant(_)
            | Light::UniformInfinite(_)
            | Light::ImageInfinite(_)
            | Light::Volume(_) => 0.0,
            Light::DiffuseArea(al) => match al.flat_triangle {
                Some((v, _)) => crate::shape::triangle_pdf_from(&v, al.area, p_ref, n_ref)
                    .unwrap_or_else(|| {
                        uniform_area_pdf_to_solid_angle(p_ref, p_light, n_light, al.area)
                    }),
                None => shapes.pdf_from(al.shape, p_ref, n_ref, p_light, n_light),
            },
        }
    }

    /// Radiance of a light at infinity seen looking along the world direction `w`
    /// (zero for other lights).
    #[inline]
    pub fn le(&self, w: Vec3, lambda: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Light::UniformInfinite(il) => il.le(lambda),
            Light::ImageInfinite(il) => il.le(w, lambda),
            _ => SampledSpectrum::ZERO,
        }
    }

    /// Solid-angle density with which `sample_li` of a light at infinity returns the
    /// world direction `w` (zero for other lights).
    #[inline]
    pub fn pdf_li_infinite(&self, w: Vec3, allow_incomplete_pdf: bool) -> f32 {
        match self {
            Light::UniformInfinite(il) => il.pdf_li(allow_incomplete_pdf),
            Light::ImageInfinite(il) => il.pdf_li(w, allow_incomplete_pdf),
            _ => 0.0,
        }
    }

    /// Emitted power, for light selection.
    pub fn phi(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Light::Spot(sl) => sl.phi(lambda),
            Light::Distant(dl) => dl.phi(lambda),
            Light::UniformInfinite(il) => il.phi(lambda),
            Light::ImageInfinite(il) => il.phi(lambda),
            Light::Point(pl) => pl.i.sample(lambda) * (4.0 * PI * pl.scale),
            // Rigid motion keeps a light's power.
            Light::Moving(ml) => ml.light.phi(lambda),
            Light::MovingArea(al) => al.phi(lambda),
            // Its power is estimated once, over many wavelengths (`VolumeLight::power`,
            // which `PowerLightSampler` uses): here spread so that phi / pdf averages to it.
            Light::Volume(vl) => lambda.pdf() * vl.power,
            Light::DiffuseArea(al) => {
                let sides = if al.two_sided { 2.0 } else { 1.0 };
                al.l.sample(lambda) * (PI * sides * al.area * al.scale)
            }
        }
    }
}

/// pbrt-v4's `SpectrumToPhotometric`: the luminance integral of an emission spectrum,
/// where an RGB illuminant counts only its illuminant (its RGB scales the light).
pub fn spectrum_to_photometric(s: &Spectrum) -> f32 {
    use crate::spectrum::color::inner_product_y;
    match s {
        Spectrum::RgbIlluminant(i) => inner_product_y(|l| i.illuminant.eval(l)),
        other => inner_product_y(|l| other.eval(l)),
    }
}
