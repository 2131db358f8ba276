//! Unidirectional path tracing with next-event estimation and multiple importance
//! sampling (Veach 1997; the power heuristic), Russian roulette on the path throughput,
//! as pbrt-v4's `PathIntegrator` (section 13.4): `max_depth` counts scattering events.

use super::RayCounter;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::material::{Bsdf, Bxdf, BxdfFlags, Material, MaterialEvalContext, TransportMode};
pub(super) use crate::sampling::warp::power_heuristic;
use crate::sampling::Sampler;
use crate::scene::{Scene, SurfaceInteraction};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::Vec3;

/// Where the previous scattering happened, for the MIS weight of emission found by
/// BSDF sampling.
#[derive(Clone, Copy)]
pub(super) struct PrevVertex {
    pub(super) p: Vec3,
    /// Shading normal there, which light sampling from it followed.
    pub(super) n: Vec3,
    /// BSDF-sampling density of the direction that led here.
    pub(super) pdf_bsdf: f32,
    pub(super) specular: bool,
}

/// Radiance arriving along `ray` at the camera; a dispersive specular interface may
/// terminate `lambda`'s secondary wavelengths, which the film must then see.
pub fn li(
    scene: &Scene,
    ray: Ray,
    lambda: &mut SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let mut path = PathState::new(ray);
    loop {
        rays.camera_or_bounce += 1;
        // Borrowed where the query left it: moved out of the Option, the interaction
        // would be copied with wide loads of the narrower stores that just wrote it,
        // which stall on store forwarding.
        let hit = scene.intersect(&path.ray, f32::INFINITY);
        if !path.bounce(scene, hit.as_ref(), lambda, sampler, rays) {
            break;
        }
    }
    path.l
}

/// A path in flight: what one step of the path loop reads and updates.
#[derive(Clone, Copy)]
pub struct PathState {
    /// The radiance gathered so far.
    pub l: SampledSpectrum,
    /// The throughput up to the next vertex.
    pub beta: SampledSpectrum,
    /// Product of eta^2 over the transmissions so far, which Russian roulette divides out.
    eta_scale: f32,
    /// Scattering events so far.
    depth: u32,
    /// The ray to the next vertex.
    pub ray: Ray,
    pub(super) prev: PrevVertex,
    pub(super) any_non_specular: bool,
}

impl PathState {
    /// A path that starts with camera ray `ray`.
    #[inline(always)]
    pub fn new(ray: Ray) -> Self {
        Self {
            l: SampledSpectrum::ZERO,
            beta: SampledSpectrum::ONE,
            eta_scale: 1.0,
            depth: 0,
            ray,
            prev: PrevVertex {
                p: ray.o,
                n: Vec3::ZERO,
                pdf_bsdf: 1.0,
                specular: true,
            },
            any_non_specular: false,
        }
    }

    /// One step of the path loop at `hit`, the closest hit of `self.ray`: adds the
    /// emission found there and the light sampled from it, and sets the ray to the next
    /// vertex. False when the path ends.
    #[inline(always)]
    pub fn bounce(
        &mut self,
        scene: &Scene,
        hit: Option<&SurfaceInteraction>,
        lambda: &mut SampledWavelengths,
        sampler: &mut Sampler,
        rays: &mut RayCounter,
    ) -> bool {
        let Some(si) = hit else {
            self.escape(scene, lambda);
            return false;
        };
        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let Some(material) = self.material(scene, si, &ctx, lambda) else {
            return false;
        };
        // Made where it stays and borrowed: moved, the BxDF would be copied with wide
        // loads of the narrower stores that wrote it, which stall on store forwarding.
        let mut bxdf = material.bxdf_for_path(&ctx, lambda);
        let Some(bxdf) = &mut bxdf else {
            self.cross_interface(si);
            return true;
        };
        self.count_bounce(scene, bxdf);
        self.scatter(scene, si, bxdf, lambda, sampler, rays)
    }

    /// The path's ray left the scene: adds the lights at infinity.
    #[inline(always)]
    pub fn escape(&mut self, scene: &Scene, lambda: &SampledWavelengths) {
        let full_weight = self.depth == 0 || self.prev.specular;
        self.l += self.beta * escaped_radiance(scene, self.ray.d, lambda, full_weight, &self.prev);
    }

    /// The first part of a step at surface `si` (whose material context is `ctx`): adds
    /// the emission found there and returns the material that scatters the path, `None`
    /// where the path ends (at the maximum depth). The caller makes the BxDF
    /// (`Material::bxdf_for_path`); `None` there is an interface ([`Self::cross_interface`]),
    /// anything else counts a bounce ([`Self::count_bounce`]).
    #[inline(always)]
    pub fn material<'s>(
        &mut self,
        scene: &'s Scene,
        si: &SurfaceInteraction,
        ctx: &MaterialEvalContext,
        lambda: &SampledWavelengths,
    ) -> Option<&'s Material> {
        let (ray, prev, depth) = (self.ray, &self.prev, self.depth);
        if let Some(li) = si.area_light {
            let light = &scene.lights[li as usize];
            let le = light.area_radiance(si.hit.n, si.wo, lambda);
            if !le.is_zero() {
                if depth == 0 || prev.specular {
                    self.l += self.beta * le;
                } else {
                    let pdf_light = scene.light_sampler.pmf(li as usize)
                        * light.pdf_li(&scene.shapes, prev.p, prev.n, si.hit.p, si.hit.n, ray.time);
                    self.l += self.beta * le * power_heuristic(1.0, prev.pdf_bsdf, 1.0, pdf_light);
                }
            }
        }
        let material = scene.materials[si.material as usize].resolve(ctx);
        if depth == scene.settings.max_depth && !matches!(material, Material::Interface) {
            return None;
        }
        Some(material)
    }

    /// An interface at `si`: the path continues straight through without counting a
    /// bounce. Light sampling cannot see through it (shadow rays stop there), so
    /// emission found beyond it takes the full weight, as after a specular bounce
    /// (pbrt-v4).
    #[inline(always)]
    pub fn cross_interface(&mut self, si: &SurfaceInteraction) {
        self.prev.specular = true;
        let ray = self.ray;
        self.ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, ray.d),
            d: ray.d,
            time: ray.time,
        };
    }

    /// Counts the bounce that `bxdf` scatters, regularizing it if the scene asks.
    #[inline(always)]
    pub fn count_bounce(&mut self, scene: &Scene, bxdf: &mut Bxdf) {
        self.depth += 1;
        if scene.settings.regularize && self.any_non_specular {
            bxdf.regularize();
        }
    }

    /// The rest of a step at `si`, scattered by `bxdf`: samples a light and the BSDF and
    /// sets the ray to the next vertex. False when the path ends.
    #[inline(always)]
    pub fn scatter(
        &mut self,
        scene: &Scene,
        si: &SurfaceInteraction,
        bxdf: &Bxdf,
        lambda: &SampledWavelengths,
        sampler: &mut Sampler,
        rays: &mut RayCounter,
    ) -> bool {
        let time = self.ray.time;
        let bsdf = Bsdf::new(si.hit.ns, si.hit.dpdu, bxdf);
        let flags = bsdf.flags();
        let wo = bsdf.render_to_local(si.wo);

        if flags.is_non_specular() {
            self.l +=
                self.beta * sample_ld(scene, si, &bsdf, wo, time, flags, lambda, sampler, rays);
        } else {
            // Keep the sample dimensions aligned whatever the material.
            sampler.get_1d();
            sampler.get_2d();
        }

        let uc = sampler.get_1d();
        let u = sampler.get_2d();
        let Some((bs, cos)) = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance)
        else {
            return false;
        };
        self.beta *= bs.f * (cos / bs.pdf);
        let pdf_bsdf = if bs.pdf_is_proportional {
            bsdf.pdf_with_local_wo(wo, bs.wi, TransportMode::Radiance)
        } else {
            bs.pdf
        };
        self.any_non_specular |= !bs.is_specular();
        if bs.is_transmission() {
            self.eta_scale *= bs.eta * bs.eta;
        }
        self.prev = PrevVertex {
            p: si.hit.p,
            n: si.hit.ns,
            pdf_bsdf,
            specular: bs.is_specular(),
        };
        self.ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
            d: bs.wi,
            time,
        };
        self.roulette(sampler.get_1d())
    }

    /// Russian roulette on the throughput after a bounce, with uniform sample `u_rr`;
    /// false when the path ends.
    #[inline(always)]
    pub(super) fn roulette(&mut self, u_rr: f32) -> bool {
        let rr_beta = (self.beta * self.eta_scale).max_component();
        if rr_beta < 1.0 && self.depth > 1 {
            let q = (1.0 - rr_beta).max(0.0);
            if u_rr < q {
                return false;
            }
            self.beta /= 1.0 - q;
        }
        !self.beta.is_zero()
    }
}

/// Radiance of the lights at infinity along an escaped ray, MIS-weighted against light
/// sampling at the previous vertex as for area lights (full weight when light sampling
/// could not have found it).
#[inline(always)]
fn escaped_radiance(
    scene: &Scene,
    d: Vec3,
    lambda: &SampledWavelengths,
    full_weight: bool,
    prev: &PrevVertex,
) -> SampledSpectrum {
    let mut l = SampledSpectrum::ZERO;
    for &i in &scene.infinite_lights {
        let light = &scene.lights[i as usize];
        let le = light.le(d, lambda);
        if le.is_zero() {
            continue;
        }
        if full_weight {
            l += le;
        } else {
            let pdf_light = scene.light_sampler.pmf(i as usize) * light.pdf_li_infinite(d, true);
            l += le * power_heuristic(1.0, prev.pdf_bsdf, 1.0, pdf_light);
        }
    }
    l
}

/// Direct lighting at a surface vertex by light sampling, MIS-weighted against BSDF
/// sampling.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sample_ld(
    scene: &Scene,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    wo: Vec3,
    time: f32,
    flags: BxdfFlags,
    lambda: &SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let ul = sampler.get_1d();
    let u = sampler.get_2d();
    // The reference point sits on the side the light may arrive from.
    let p_ref = if flags.is_reflective() && !flags.is_transmissive() {
        offset_ray_origin(si.hit.p, si.hit.n, si.wo)
    } else if flags.is_transmissive() && !flags.is_reflective() {
        offset_ray_origin(si.hit.p, si.hit.n, -si.wo)
    } else {
        si.hit.p
    };
    let Some((li, pmf)) = scene.light_sampler.sample(ul) else {
        return SampledSpectrum::ZERO;
    };
    let light = &scene.lights[li];
    let Some(ls) = light.sample_li(&scene.shapes, p_ref, si.hit.ns, u, lambda, true, time) else {
        return SampledSpectrum::ZERO;
    };
    let (f, p_b, cos) = bsdf.eval_with_local_wo(wo, ls.wi, TransportMode::Radiance);
    let f = f * cos;
    if f.is_zero() {
        return SampledSpectrum::ZERO;
    }
    // Shadow ray between the two offset end points.
    let o = offset_ray_origin(si.hit.p, si.hit.n, ls.wi);
    let target = if light.is_delta() {
        ls.p_light
    } else {
        offset_ray_origin(ls.p_light, ls.n_light, -ls.wi)
    };
    rays.shadow += 1;
    if scene.occluded(
        &Ray {
            o,
            d: target - o,
            time,
        },
        1.0 - 1e-4,
    ) {
        return SampledSpectrum::ZERO;
    }
    let p_l = pmf * ls.pdf;
    if light.is_delta() {
        return ls.l * f / p_l;
    }
    ls.l * f * (power_heuristic(1.0, p_l, 1.0, p_b) / p_l)
}
