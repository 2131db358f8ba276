//! Light tracing, as pbrt-v4's `LightPathIntegrator` (PBR book 4th ed. section 16.3.3):
//! each sample starts a path at a light chosen by power ([`Light::sample_le`]), and the
//! light's own point and every path vertex whose BSDF is not purely specular are
//! connected to a point of the camera's lens ([`Camera::sample_wi`]); an unoccluded
//! connection is splatted at the raster position it images to, with importance
//! `We / pdf`. BSDFs are evaluated and sampled for importance transport.
//!
//! It is the estimator for caustics seen on diffuse surfaces (light -> glass -> wall ->
//! camera), which a path tracer finds only when a BSDF sample happens to hit the light,
//! never for a point or spot light; and it cannot render what the camera sees through or
//! in a specular surface (such a camera connection has zero BSDF), so it complements
//! `path`. `max_depth` counts scattering vertices between the light and the camera, as
//! in `path`: both integrate the same paths. A dispersive specular interface keeps the
//! hero wavelength only, from then on (splats already made keep all four).
//!
//! [`Light::sample_le`]: crate::light::Light::sample_le
//! [`Camera::sample_wi`]: crate::camera::Camera::sample_wi

use super::RayCounter;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::light::Light;
use crate::material::{Bsdf, MaterialEvalContext, TransportMode};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::{Vec2, Vec3};

/// Traces one light path from the sampler's current sample at wavelengths `lambda`,
/// passing each camera connection to `splat(raster, contribution, lambda)` (the
/// contribution already divided by every sampling density; the film adds it with the
/// filter's weight and divides by the samples per pixel).
pub fn trace(
    scene: &Scene,
    lambda: &mut SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
    mut splat: impl FnMut(Vec2, SampledSpectrum, &SampledWavelengths),
) {
    let camera = &scene.camera;
    let u_light = sampler.get_1d();
    let u_time = sampler.get_1d();
    let (u_pos, u_dir, u_cam) = (sampler.get_2d(), sampler.get_2d(), sampler.get_2d());
    let Some((li, pmf)) = scene.light_sampler.sample(u_light) else {
        return;
    };
    let light = &scene.lights[li];
    let time = camera.shutter_open + u_time * (camera.shutter_close - camera.shutter_open);
    let Some(les) = light.sample_le(&scene.shapes, u_pos, u_dir, lambda, time) else {
        return;
    };
    let mut beta = les.beta() / pmf;

    // The light's own point seen by the camera (area lights; a point light is seen by
    // no pinhole).
    if les.n != Vec3::ZERO {
        // From the surface point itself (the ray's origin is offset to the emitting side,
        // which need not face the lens).
        let p = les.p;
        if let Some(cs) = camera.sample_wi(p, u_cam, time) {
            let uv = || match light {
                Light::DiffuseArea(al) => scene.shapes.uv_at(al.shape, p),
                _ => Vec2::ZERO,
            };
            let le = light.area_radiance(p, uv, les.n, cs.wi, lambda);
            if !le.is_zero() {
                let l = le * (les.n.dot(cs.wi).abs() * cs.we / (pmf * les.pdf_pos * cs.pdf));
                if unoccluded(scene, p, les.n, cs.p_lens, cs.wi, time, rays) {
                    splat(cs.p_raster, l, lambda);
                }
            }
        }
    }

    let mut ray = les.ray;
    let mut depth = 0;
    while depth < scene.settings.max_depth && !beta.is_zero() {
        rays.camera_or_bounce += 1;
        // Borrowed, not moved out of the Option (see path::li).
        let hit = scene.intersect(&ray, f32::INFINITY);
        let Some(si) = &hit else {
            break;
        };
        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let material = scene.materials[si.material as usize].resolve(&ctx);
        let bxdf = material.bxdf_for_path(&ctx, lambda);
        let Some(bxdf) = &bxdf else {
            // An interface: straight on, no scattering.
            ray = Ray {
                o: offset_ray_origin(si.hit.p, si.hit.n, ray.d),
                d: ray.d,
                time,
            };
            continue;
        };
        depth += 1;
        let (ns, dpdu) = material.shading_frame(&si.hit, || scene.differentials(si, ray.time));
        let bsdf = Bsdf::new(ns, dpdu, bxdf);
        let wo = bsdf.render_to_local(si.wo);
        let u_cam = sampler.get_2d();
        if bsdf.flags().is_non_specular() {
            if let Some(cs) = camera.sample_wi(si.hit.p, u_cam, time) {
                let (f, _, cos) = bsdf.eval_with_local_wo(wo, cs.wi, TransportMode::Importance);
                let l = beta * f * (cos * cs.we / cs.pdf);
                if !l.is_zero()
                    && unoccluded(scene, si.hit.p, si.hit.n, cs.p_lens, cs.wi, time, rays)
                {
                    splat(cs.p_raster, l, lambda);
                }
            }
        }
        let uc = sampler.get_1d();
        let u = sampler.get_2d();
        let Some((bs, cos)) = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Importance)
        else {
            break;
        };
        beta *= bs.f * (cos / bs.pdf);
        ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
            d: bs.wi,
            time,
        };
    }
}

/// Whether the segment from the surface point `p` (geometric normal `n`) to the lens
/// point `p_lens`, direction `wi`, is free.
fn unoccluded(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    p_lens: Vec3,
    wi: Vec3,
    time: f32,
    rays: &mut RayCounter,
) -> bool {
    let o = offset_ray_origin(p, n, wi);
    rays.shadow += 1;
    !scene.occluded(
        &Ray {
            o,
            d: p_lens - o,
            time,
        },
        1.0 - 1e-4,
    )
}
