//! Unidirectional path tracing with next-event estimation and multiple importance
//! sampling (Veach 1997; the power heuristic), Russian roulette on the path throughput,
//! as pbrt-v4's `PathIntegrator` (section 13.4): `max_depth` counts scattering events.

use super::RayCounter;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::material::{Bsdf, BxdfFlags, Material, MaterialEvalContext, TransportMode};
use crate::sampling::warp::power_heuristic;
use crate::sampling::Sampler;
use crate::scene::{Scene, SurfaceInteraction};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::Vec3;

/// Where the previous scattering happened, for the MIS weight of emission found by
/// BSDF sampling.
#[derive(Clone, Copy)]
pub(crate) struct PrevVertex {
    pub(crate) p: Vec3,
    /// Shading normal there, which light sampling from it followed.
    pub(crate) n: Vec3,
    /// BSDF-sampling density of the direction that led here.
    pub(crate) pdf_bsdf: f32,
    pub(crate) specular: bool,
}

/// Radiance arriving along `ray` at the camera; a dispersive specular interface may
/// terminate `lambda`'s secondary wavelengths, which the film must then see.
#[inline]
pub fn li(
    scene: &Scene,
    ray: Ray,
    lambda: &mut SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let prev = PrevVertex {
        p: ray.o,
        n: Vec3::ZERO,
        pdf_bsdf: 1.0,
        specular: true,
    };
    li_from(
        scene,
        ray,
        SampledSpectrum::ONE,
        prev,
        0,
        lambda,
        sampler,
        rays,
    )
}

/// `li` for a path that already has `depth` scattering vertices, the last `prev`, and
/// throughput `beta` (photon mapping's camera paths continue this way where they
/// cannot gather): the radiance it brings, times `beta`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn li_from(
    scene: &Scene,
    ray: Ray,
    beta: SampledSpectrum,
    prev: PrevVertex,
    depth: u32,
    lambda: &mut SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let max_depth = scene.settings.max_depth;
    let mut l = SampledSpectrum::ZERO;
    let mut beta = beta;
    let mut eta_scale = 1.0f32;
    let mut depth = depth;
    let mut ray = ray;
    let mut prev = prev;
    let mut any_non_specular = !prev.specular;

    loop {
        rays.camera_or_bounce += 1;
        // Borrowed where the query left it: moved out of the Option, the interaction
        // would be copied with wide loads of the narrower stores that just wrote it,
        // which stall on store forwarding.
        let hit = scene.intersect(&ray, f32::INFINITY);
        let Some(si) = &hit else {
            l += beta * escaped_radiance(scene, ray.d, lambda, depth == 0 || prev.specular, &prev);
            break;
        };

        // Emission found by the path.
        if let Some(li) = si.area_light {
            let light = &scene.lights[li as usize];
            let le = light.area_radiance(si.hit.p, || si.hit.uv, si.hit.n, si.wo, lambda);
            if !le.is_zero() {
                if depth == 0 || prev.specular {
                    l += beta * le;
                } else {
                    let pdf_light = scene.light_sampler.pmf(li as usize)
                        * light.pdf_li(&scene.shapes, prev.p, prev.n, si.hit.p, si.hit.n, ray.time);
                    l += beta * le * power_heuristic(1.0, prev.pdf_bsdf, 1.0, pdf_light);
                }
            }
        }

        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let material = scene.materials[si.material as usize].resolve(&ctx);
        if depth == max_depth && !matches!(material, Material::Interface) {
            break;
        }
        let mut bxdf = material.bxdf_for_path(&ctx, lambda);
        let Some(bxdf) = &mut bxdf else {
            // An interface: continue straight through without counting a bounce. Light
            // sampling cannot see through it (shadow rays stop there), so emission found
            // beyond it takes the full weight, as after a specular bounce (pbrt-v4).
            prev.specular = true;
            ray = Ray {
                o: offset_ray_origin(si.hit.p, si.hit.n, ray.d),
                d: ray.d,
                time: ray.time,
            };
            continue;
        };
        depth += 1;
        if scene.settings.regularize && any_non_specular {
            bxdf.regularize();
        }
        let (ns, dpdu) = material.shading_frame(&si.hit, || scene.differentials(si, ray.time));
        let bsdf = Bsdf::new(ns, dpdu, bxdf);
        let flags = bsdf.flags();
        let wo = bsdf.render_to_local(si.wo);

        if flags.is_non_specular() {
            l += beta * sample_ld(scene, si, &bsdf, wo, ray.time, flags, lambda, sampler, rays);
        } else {
            // Keep the sample dimensions aligned whatever the material.
            sampler.get_1d();
            sampler.get_2d();
        }

        let uc = sampler.get_1d();
        let u = sampler.get_2d();
        let Some((bs, cos)) = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance)
        else {
            break;
        };
        beta *= bs.f * (cos / bs.pdf);
        let pdf_bsdf = bsdf.mis_pdf(wo, &bs, TransportMode::Radiance);
        any_non_specular |= !bs.is_specular();
        if bs.is_transmission() {
            eta_scale *= bs.eta * bs.eta;
        }
        // Light sampling saw the BSDF's (possibly perturbed) shading normal (pbrt-v4's
        // LightSampleContext after GetBSDF).
        prev = PrevVertex {
            p: si.hit.p,
            n: bsdf.normal(),
            pdf_bsdf,
            specular: bs.is_specular(),
        };
        ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
            d: bs.wi,
            time: ray.time,
        };

        let rr_beta = (beta * eta_scale).max_component();
        let u_rr = sampler.get_1d();
        if rr_beta < 1.0 && depth > 1 {
            let q = (1.0 - rr_beta).max(0.0);
            if u_rr < q {
                break;
            }
            beta /= 1.0 - q;
        }
        if beta.is_zero() {
            break;
        }
    }
    l
}

/// Radiance of the lights at infinity along an escaped ray, MIS-weighted against light
/// sampling at the previous vertex as for area lights (full weight when light sampling
/// could not have found it).
#[inline]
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
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_ld(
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
    let Some(ls) = light.sample_li(&scene.shapes, p_ref, bsdf.normal(), u, lambda, true, time)
    else {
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
