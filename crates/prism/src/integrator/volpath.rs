//! Volumetric path tracing: pbrt-v4's `VolPathIntegrator` (4th ed. section 14.3) on
//! Miller et al. 2019's null-scattering formulation. Distances are sampled by delta
//! tracking against each medium's majorant (`medium::sample_t_maj`) at the hero
//! wavelength; absorption, real and null scattering are chosen with probabilities
//! sigma_a, sigma_s, sigma_n over sigma_maj. The other wavelengths keep their own
//! contributions through the rescaled path probabilities `r_u` (unidirectional, the
//! sampling actually done) and `r_l` (as if the last vertex had been found by light
//! sampling), both divided by the hero wavelength's density: a path's estimate divides
//! by their average over the wavelengths (spectral MIS), so chromatic media do not
//! terminate the secondary wavelengths. Shadow rays estimate the transmittance by ratio
//! tracking, crossing interface surfaces and stopping at any other.

use super::RayCounter;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::light::{Light, LightLiSample, VolumeLight};
use crate::material::{Bsdf, BxdfFlags, Material, MaterialEvalContext, TransportMode};
use crate::medium::{sample_t_maj, Medium, MediumId, MediumModel, PhaseFunction};
use crate::sampling::rng::{hash, SplitMix64};
use crate::sampling::Sampler;
use crate::scene::{Scene, ShadowHit, SurfaceInteraction, NO_LIGHT};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::Vec3;

use crate::integrator::MAX_CROSSINGS;

/// Where the last real scattering happened, for the light-sampling density of emission
/// found by the next ray.
#[derive(Clone, Copy)]
struct PrevVertex {
    p: Vec3,
    /// Shading normal there (zero in a medium), which light sampling from it followed.
    n: Vec3,
}

/// How a light sample's scattering is evaluated: by a BSDF at a surface or by the
/// phase function at a point in a medium.
pub(crate) enum Scatter<'a> {
    Surface {
        si: &'a SurfaceInteraction,
        bsdf: &'a Bsdf<'a>,
        /// `si.wo` in the BSDF's local frame.
        wo: Vec3,
        flags: BxdfFlags,
    },
    Medium {
        p: Vec3,
        wo: Vec3,
        phase: PhaseFunction,
    },
}

/// Radiance arriving along `ray` at the camera, which sits in `scene.camera_medium`.
/// Never inlined, so the render loop keeps the code layout it has for `path::li`.
#[inline(never)]
pub fn li(
    scene: &Scene,
    ray: Ray,
    lambda: &mut SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let max_depth = scene.settings.max_depth;
    let mut l = SampledSpectrum::ZERO;
    let mut beta = SampledSpectrum::ONE;
    let mut r_u = SampledSpectrum::ONE;
    let mut r_l = SampledSpectrum::ONE;
    let mut specular_bounce = false;
    let mut any_non_specular = false;
    let mut eta_scale = 1.0f32;
    let mut depth = 0u32;
    let mut ray = ray;
    let mut medium = scene.camera_medium;
    let mut prev = PrevVertex {
        p: ray.o,
        n: Vec3::ZERO,
    };
    // Where the ray's stretch of medium really starts: the surface point it leaves, not
    // its origin offset from it (which would leave 1e-4 of the scene's scale out of
    // every medium the path enters), or the scattering point or camera.
    let mut seg_start = ray.o;
    // The current medium's coefficients at the path's wavelengths, kept while the path
    // stays in it (the wavelengths' values never change along a path).
    let mut slot = None;

    loop {
        rays.camera_or_bounce += 1;
        // In a medium the walk's random numbers come first: a homogeneous medium then
        // tells where the walk ends at the latest, and surfaces beyond do not matter.
        let current = medium_at(scene, medium, lambda, &mut slot);
        let walk = current.map(|m| {
            let h0 = sampler.get_1d().to_bits() as u64;
            let h1 = sampler.get_1d().to_bits() as u64;
            let u = sampler.get_1d();
            let bound = m.first_collision(u, lambda);
            (m, SplitMix64::new(hash(&[h0, h1])), u, bound)
        });
        // The walk runs from the true start, `back` behind the ray's origin.
        let back = (ray.o - seg_start).dot(ray.d).max(0.0);
        let bound = walk.as_ref().map_or(f32::INFINITY, |w| w.3);
        let hit = scene.intersect_deferred(&ray, (bound - back).max(0.0));

        if let Some((m, mut rng, u, bound)) = walk {
            let analytic = matches!(m, Medium::Sampled(_));
            let mut scattered = false;
            let mut terminated = false;
            // A null collision past the bound (round-off in a homogeneous medium) restarts
            // the search for surfaces from there.
            let mut restart_at = None;
            let t_max = hit.as_ref().map_or(f32::INFINITY, |h| h.hit.t) + back;
            let o_walk = ray.o - ray.d * back;
            let t_maj = sample_t_maj(m, o_walk, ray.d, t_max, u, &mut rng, lambda, |c, rng| {
                let mp = &c.props;
                // Emission along the path (sigma_a Le), weighted as found by delta tracking,
                // and against sampling the medium's volume light from the last vertex.
                if depth < max_depth && !mp.le.is_zero() {
                    let pdf = c.sigma_maj[0] * c.t_maj[0];
                    let betap = beta * c.t_maj / pdf;
                    let r_e = r_u * c.sigma_maj * c.t_maj / pdf;
                    if !r_e.is_zero() {
                        let r_le = if depth == 0 || specular_bounce {
                            SampledSpectrum::ZERO
                        } else {
                            volume_light_pdf(scene, medium, prev.p, c.p).map_or(
                                SampledSpectrum::ZERO,
                                |pdf_light| {
                                    // Light sampling reaches c through ratio tracking (the
                                    // majorant transmittance) or, in a homogeneous medium,
                                    // with the transmittance in closed form (no factor).
                                    let seg = if analytic {
                                        SampledSpectrum::ONE
                                    } else {
                                        c.t_maj
                                    };
                                    r_l * seg * (pdf_light / pdf)
                                },
                            )
                        };
                        l += betap * mp.sigma_a * mp.le / (r_e + r_le).average();
                    }
                }
                // Absorption, real or null scattering, by their hero-wavelength shares.
                let p_absorb = mp.sigma_a[0] / c.sigma_maj[0];
                let p_scatter = mp.sigma_s[0] / c.sigma_maj[0];
                let p_null = (1.0 - p_absorb - p_scatter).max(0.0);
                let um = rng.uniform() * (p_absorb + p_scatter + p_null);
                if um < p_absorb {
                    terminated = true;
                    false
                } else if um < p_absorb + p_scatter {
                    if depth >= max_depth {
                        terminated = true;
                        return false;
                    }
                    depth += 1;
                    let pdf = c.t_maj[0] * mp.sigma_s[0];
                    beta *= c.t_maj * mp.sigma_s / pdf;
                    r_u *= c.t_maj * mp.sigma_s / pdf;
                    if !beta.is_zero() && !r_u.is_zero() {
                        let wo = -ray.d;
                        let scatter = Scatter::Medium {
                            p: c.p,
                            wo,
                            phase: mp.phase,
                        };
                        l += sample_ld(
                            scene,
                            &scatter,
                            (medium, Some(m)),
                            ray.time,
                            beta,
                            r_u,
                            depth < max_depth,
                            (true, true),
                            lambda,
                            sampler,
                            rays,
                        );
                        let ps = mp.phase.sample_p(wo, sampler.get_2d());
                        if ps.pdf <= 0.0 {
                            terminated = true;
                            return false;
                        }
                        beta *= ps.p / ps.pdf;
                        r_l = r_u / ps.pdf;
                        prev = PrevVertex {
                            p: c.p,
                            n: Vec3::ZERO,
                        };
                        scattered = true;
                        ray = Ray {
                            o: c.p,
                            d: ps.wi,
                            time: ray.time,
                        };
                        seg_start = c.p;
                        specular_bounce = false;
                        any_non_specular = true;
                    }
                    false
                } else {
                    let sigma_n = (c.sigma_maj - mp.sigma_a - mp.sigma_s).clamp_zero();
                    let pdf = c.t_maj[0] * sigma_n[0];
                    if pdf == 0.0 {
                        beta = SampledSpectrum::ZERO;
                        return false;
                    }
                    beta *= c.t_maj * sigma_n / pdf;
                    r_u *= c.t_maj * sigma_n / pdf;
                    r_l *= c.t_maj * c.sigma_maj / pdf;
                    if c.t >= bound {
                        restart_at = Some(c.p);
                        return false;
                    }
                    !beta.is_zero() && !r_u.is_zero()
                }
            });
            if terminated || beta.is_zero() || r_u.is_zero() {
                return l;
            }
            if scattered {
                continue;
            }
            if let Some(p) = restart_at {
                ray.o = p;
                seg_start = p;
                continue;
            }
            // Reached the surface (or infinity): the majorant transmittance over the rest.
            // Light sampling crosses a homogeneous medium with its transmittance in closed
            // form, with no probability of its own (see `sample_ld`).
            let w = t_maj / t_maj[0];
            beta *= w;
            r_u *= w;
            if analytic {
                r_l /= t_maj[0];
            } else {
                r_l *= w;
            }
            if !beta.is_finite() {
                return l;
            }
        }

        let Some(h) = hit else {
            for &i in &scene.infinite_lights {
                let light = &scene.lights[i as usize];
                let le = light.le(ray.d, lambda);
                if le.is_zero() {
                    continue;
                }
                if depth == 0 || specular_bounce {
                    l += beta * le / r_u.average();
                } else {
                    let pdf_light =
                        scene.light_sampler.pmf(i as usize) * light.pdf_li_infinite(ray.d, true);
                    let r_l = r_l * pdf_light;
                    l += beta * le / (r_u + r_l).average();
                }
            }
            break;
        };
        // Built where it stays: wrapped in an Option and moved, the interaction would be
        // copied with wide loads of the narrow stores that have just written it, which
        // stall on store forwarding.
        let si = &scene.interaction_at(&ray, &h);

        // Emission found by the path.
        if let Some(li) = si.area_light {
            let light = &scene.lights[li as usize];
            let le = light.area_radiance(si.hit.p, || si.hit.uv, si.hit.n, si.wo, lambda);
            if !le.is_zero() {
                if depth == 0 || specular_bounce {
                    l += beta * le / r_u.average();
                } else {
                    let pdf_light = scene.light_sampler.pmf(li as usize)
                        * light.pdf_li(&scene.shapes, prev.p, prev.n, si.hit.p, si.hit.n, ray.time);
                    let r_l = r_l * pdf_light;
                    l += beta * le / (r_u + r_l).average();
                }
            }
        }

        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let material = scene.materials[si.material as usize].resolve(&ctx);
        let mut bxdf = if matches!(material, Material::Interface) {
            None
        } else {
            material.bxdf_for_path(&ctx, lambda)
        };
        let Some(bxdf) = &mut bxdf else {
            // The surface only bounds media: cross it without counting a bounce. Shadow
            // rays cross it too, so emission beyond keeps its MIS weight (pbrt-v4).
            medium = si.media.medium_towards(si.hit.n, ray.d, medium);
            ray = Ray {
                o: offset_ray_origin(si.hit.p, si.hit.n, ray.d),
                d: ray.d,
                time: ray.time,
            };
            seg_start = si.hit.p;
            continue;
        };
        if depth >= max_depth {
            break;
        }
        depth += 1;
        if scene.settings.regularize && any_non_specular {
            bxdf.regularize();
        }
        let (ns, dpdu) = material.shading_frame(&si.hit, || scene.differentials(si, ray.time));
        let bsdf = Bsdf::new(ns, dpdu, bxdf);
        let flags = bsdf.flags();
        let wo = bsdf.render_to_local(si.wo);

        if flags.is_non_specular() {
            let scatter = Scatter::Surface {
                si,
                bsdf: &bsdf,
                wo,
                flags,
            };
            l += sample_ld(
                scene,
                &scatter,
                (medium, current),
                ray.time,
                beta,
                r_u,
                depth < max_depth,
                (true, true),
                lambda,
                sampler,
                rays,
            );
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
        r_l = r_u / pdf_bsdf;
        specular_bounce = bs.is_specular();
        any_non_specular |= !specular_bounce;
        if bs.is_transmission() {
            eta_scale *= bs.eta * bs.eta;
        }
        // Light sampling saw the BSDF's (possibly perturbed) shading normal.
        prev = PrevVertex {
            p: si.hit.p,
            n: bsdf.normal(),
        };
        medium = si.media.medium_towards(si.hit.n, bs.wi, medium);
        ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
            d: bs.wi,
            time: ray.time,
        };
        seg_start = si.hit.p;

        let rr_beta = (beta * eta_scale / r_u.average()).max_component();
        let u_rr = sampler.get_1d();
        if rr_beta < 1.0 && depth > 1 {
            let q = (1.0 - rr_beta).max(0.0);
            if u_rr < q {
                break;
            }
            beta /= 1.0 - q;
        }
        if beta.is_zero() || !beta.is_finite() {
            break;
        }
    }
    l
}

/// Direct lighting at a scattering vertex by light sampling, with the transmittance of
/// the media on the way (ratio tracking), MIS-weighted against BSDF or phase sampling
/// through the rescaled probabilities: `r_p` is the path's `r_u` at the vertex.
///
/// With `volume_mis` false a volume light's sample takes the full weight: for callers
/// whose paths never count a medium's emission themselves (photon mapping's camera
/// paths); with `surface_mis` false every light sample does (callers that do not count
/// emission found by BSDF sampling).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_ld(
    scene: &Scene,
    scatter: &Scatter,
    (medium, current): (MediumId, Option<&Medium>),
    time: f32,
    beta: SampledSpectrum,
    r_p: SampledSpectrum,
    volume_ok: bool,
    (surface_mis, volume_mis): (bool, bool),
    lambda: &SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let ul = sampler.get_1d();
    let u = sampler.get_2d();
    let (p_ref, n_ref) = match *scatter {
        Scatter::Surface {
            si, bsdf, flags, ..
        } => {
            // The reference point sits on the side the light may arrive from.
            let p = if flags.is_reflective() && !flags.is_transmissive() {
                offset_ray_origin(si.hit.p, si.hit.n, si.wo)
            } else if flags.is_transmissive() && !flags.is_reflective() {
                offset_ray_origin(si.hit.p, si.hit.n, -si.wo)
            } else {
                si.hit.p
            };
            (p, bsdf.normal())
        }
        Scatter::Medium { p, .. } => (p, Vec3::ZERO),
    };
    let Some((li, pmf)) = scene.light_sampler.sample(ul) else {
        return SampledSpectrum::ZERO;
    };
    let light = &scene.lights[li];
    let volume = match light {
        Light::Volume(vl) => Some(vl.as_ref()),
        _ => None,
    };
    let ls = match volume {
        // Emission beyond the last bounce is not counted by paths either.
        Some(_) if !volume_ok => return SampledSpectrum::ZERO,
        Some(vl) => sample_volume_light(scene, vl, p_ref, [u.x, u.y, sampler.get_1d()], lambda),
        // Without BSDF sampling beside it, light sampling must cover every direction.
        None => light.sample_li(&scene.shapes, p_ref, n_ref, u, lambda, surface_mis, time),
    };
    let Some(ls) = ls else {
        return SampledSpectrum::ZERO;
    };
    if ls.l.is_zero() || ls.pdf <= 0.0 {
        return SampledSpectrum::ZERO;
    }
    let p_l = pmf * ls.pdf;
    let (f_hat, scatter_pdf, o, ray_medium) = match *scatter {
        Scatter::Surface { si, bsdf, wo, .. } => {
            let (f, pdf, cos) = bsdf.eval_with_local_wo(wo, ls.wi, TransportMode::Radiance);
            (
                f * cos,
                pdf,
                offset_ray_origin(si.hit.p, si.hit.n, ls.wi),
                si.media.medium_towards(si.hit.n, ls.wi, medium),
            )
        }
        Scatter::Medium { p, wo, phase } => {
            let v = phase.p(wo, ls.wi);
            (SampledSpectrum::splat(v), phase.pdf(wo, ls.wi), p, medium)
        }
    };
    if f_hat.is_zero() {
        return SampledSpectrum::ZERO;
    }
    let target = if light.is_delta() || volume.is_some() {
        ls.p_light
    } else {
        offset_ray_origin(ls.p_light, ls.n_light, -ls.wi)
    };

    // Transmittance along the shadow ray: ratio tracking in each medium it crosses.
    let mut t_ray = SampledSpectrum::ONE;
    let mut r_l = SampledSpectrum::ONE;
    let mut r_u = SampledSpectrum::ONE;
    // The stretch of medium really starts at the surface point, not the ray origin
    // offset from it (1e-4 of the scene's scale, which would otherwise be left out of
    // every medium the shadow ray enters).
    let start = match *scatter {
        Scatter::Surface { si, .. } => si.hit.p,
        Scatter::Medium { p, .. } => p,
    };
    let walked = walk_shadow_ray(
        scene,
        (start, o),
        (target, ls.p_light),
        ray_medium,
        time,
        rays,
        |stretch| {
            let mut slot = None;
            let m = if stretch.medium == medium && current.is_some() {
                current
            } else {
                medium_at(scene, stretch.medium, lambda, &mut slot)
            };
            let Some(m) = m else {
                return true;
            };
            let (ray, t_max) = (&stretch.ray, stretch.t_max);
            if let Some(sigma_t) = m.uniform_extinction(lambda) {
                // Closed form: the estimate is exact, and the path found by
                // unidirectional sampling had the probability of crossing it.
                let tr = crate::medium::transmittance(sigma_t, t_max);
                t_ray *= tr;
                r_u *= tr;
            } else {
                let mut rng = SplitMix64::new(hash(&[
                    ray.o.x.to_bits() as u64 | (ray.o.y.to_bits() as u64) << 32,
                    ray.o.z.to_bits() as u64 | (ray.d.x.to_bits() as u64) << 32,
                    ray.d.y.to_bits() as u64 | (ray.d.z.to_bits() as u64) << 32,
                ]));
                let u = rng.uniform();
                let t_maj = sample_t_maj(m, ray.o, ray.d, t_max, u, &mut rng, lambda, |c, rng| {
                    let sigma_n = (c.sigma_maj - c.props.sigma_a - c.props.sigma_s).clamp_zero();
                    let pdf = c.t_maj[0] * c.sigma_maj[0];
                    t_ray *= c.t_maj * sigma_n / pdf;
                    r_l *= c.t_maj * c.sigma_maj / pdf;
                    r_u *= c.t_maj * sigma_n / pdf;
                    // Russian roulette on low transmittance (pbrt-v4's 0.05 / 0.75).
                    let tr = t_ray / (r_l + r_u).average();
                    if tr.max_component() < 0.05 {
                        if rng.uniform() < 0.75 {
                            t_ray = SampledSpectrum::ZERO;
                        } else {
                            t_ray /= 0.25;
                        }
                    }
                    !t_ray.is_zero()
                });
                let w = t_maj / t_maj[0];
                t_ray *= w;
                r_l *= w;
                r_u *= w;
            }
            !t_ray.is_zero() && t_ray.is_finite()
        },
    );
    let Some((ray_medium, last_d)) = walked else {
        return SampledSpectrum::ZERO;
    };

    let mut r_u = if surface_mis {
        r_u * r_p * scatter_pdf
    } else {
        SampledSpectrum::ZERO
    };
    if let Some(vl) = volume {
        // The point emits only if the shadow ray arrives in the light's medium; paths
        // would find it there at a tentative collision, of density sigma_maj.
        if ray_medium != vl.medium {
            return SampledSpectrum::ZERO;
        }
        let Some(m) = scene.medium(ray_medium) else {
            return SampledSpectrum::ZERO;
        };
        r_u *= majorant_at(m, ls.p_light, last_d, lambda);
        if !volume_mis {
            r_u = SampledSpectrum::ZERO;
        }
    }
    let r_l = r_l * r_p * p_l;
    if light.is_delta() {
        beta * f_hat * t_ray * ls.l / r_l.average()
    } else {
        beta * f_hat * t_ray * ls.l / (r_l + r_u).average()
    }
}

/// A point of a volume light seen from `p_ref`: `l` is the source sigma_a Le there and
/// `pdf` the density per unit solid angle and length (the volume density times r^2).
#[inline]
fn sample_volume_light(
    scene: &Scene,
    vl: &VolumeLight,
    p_ref: Vec3,
    u: [f32; 3],
    lambda: &SampledWavelengths,
) -> Option<LightLiSample> {
    let s = vl.sample_point(u)?;
    let m = scene.medium(vl.medium)?;
    let mp = m.properties(s.p, lambda);
    let l = mp.sigma_a * mp.le;
    if l.is_zero() {
        return None;
    }
    let to = s.p - p_ref;
    let r2 = to.length_squared();
    if !(r2 > 0.0) {
        return None;
    }
    Some(LightLiSample {
        l,
        wi: to / r2.sqrt(),
        pdf: s.pdf * r2,
        p_light: s.p,
        n_light: Vec3::ZERO,
    })
}

/// The probability density (per unit solid angle and length, times the light's
/// selection probability) with which `sample_ld` from `p_ref` picks the point `p` of
/// `medium`'s volume light; None if the medium has none.
#[inline]
fn volume_light_pdf(scene: &Scene, medium: MediumId, p_ref: Vec3, p: Vec3) -> Option<f32> {
    let li = *scene.volume_light_of.get(medium.index()?)?;
    if li == NO_LIGHT {
        return None;
    }
    let Light::Volume(vl) = &scene.lights[li as usize] else {
        return None;
    };
    Some(scene.light_sampler.pmf(li as usize) * vl.pdf_point(p) * (p - p_ref).length_squared())
}

/// Medium `id` at the path's wavelengths: a homogeneous medium evaluated into `slot`
/// (`Medium::at_wavelengths`) unless it already holds it, any other as the scene holds
/// it; None for vacuum.
#[inline]
pub(crate) fn medium_at<'a>(
    scene: &'a Scene,
    id: MediumId,
    lambda: &SampledWavelengths,
    slot: &'a mut Option<(MediumId, Medium)>,
) -> Option<&'a Medium> {
    let m = scene.medium(id)?;
    if slot.as_ref().is_none_or(|(held, _)| *held != id) {
        *slot = m.at_wavelengths(lambda).map(|s| (id, s));
    }
    match slot {
        Some((held, s)) if *held == id => Some(s),
        _ => Some(m),
    }
}

/// The majorant at `p` of a medium, for a ray through it along `d`.
#[inline]
fn majorant_at(m: &Medium, p: Vec3, d: Vec3, lambda: &SampledWavelengths) -> SampledSpectrum {
    let eps = 1e-4 * p.abs().max_element().max(1e-2);
    m.majorants(p - d * eps, d, 2.0 * eps, lambda)
        .find(|s| s.t_max > eps)
        .map_or(SampledSpectrum::ZERO, |s| s.sigma_maj)
}

/// A stretch of a shadow ray between surfaces that only bound media.
pub(crate) struct ShadowStretch {
    /// From the stretch's true start (a surface point, not the origin offset from it),
    /// unit direction.
    pub ray: Ray,
    pub t_max: f32,
    /// The medium the ray is in, tracked from its start.
    pub medium: MediumId,
    /// The medium on the side of the surface the stretch ends at that the ray arrives
    /// from (None where it ends at the light).
    pub arriving: Option<MediumId>,
}

/// Walks a shadow ray from `start` (its origin offset from it `o`) to `target` (the
/// light point `end`, or a point offset from it), through surfaces that only bound
/// media, starting in `medium`: `f` is called with each stretch and returns whether the
/// ray goes on. Returns the medium the ray arrives in and its last direction, or None
/// if an opaque surface blocks it or `f` stopped it.
#[inline]
pub(crate) fn walk_shadow_ray(
    scene: &Scene,
    (start, mut o): (Vec3, Vec3),
    (target, end): (Vec3, Vec3),
    mut medium: MediumId,
    time: f32,
    rays: &mut RayCounter,
    mut f: impl FnMut(&ShadowStretch) -> bool,
) -> Option<(MediumId, Vec3)> {
    let mut seg_start = start;
    let mut last_d = (target - o).normalize_or_zero();
    for _ in 0..MAX_CROSSINGS {
        let to = target - o;
        let dist = to.length();
        if !(dist > 0.0) {
            break;
        }
        let ray = Ray {
            o,
            d: to / dist,
            time,
        };
        last_d = ray.d;
        let t_end = dist * (1.0 - 1e-4);
        rays.shadow += 1;
        let si = match scene.intersect_shadow(&ray, t_end) {
            ShadowHit::None => None,
            ShadowHit::Blocked => return None,
            ShadowHit::Surface(s) if is_interface(scene, &s) => Some(s),
            ShadowHit::Surface(_) => return None,
        };
        // The medium's stretch: from the true start to the next surface, or to the
        // light point itself (not the offset target).
        let back = (ray.o - seg_start).dot(ray.d).max(0.0);
        let t_stop = si
            .as_ref()
            .map_or((end - ray.o).dot(ray.d).max(t_end), |s| s.t);
        let stretch = ShadowStretch {
            ray: Ray {
                o: ray.o - ray.d * back,
                d: ray.d,
                time,
            },
            t_max: t_stop + back,
            medium,
            arriving: si
                .as_ref()
                .map(|s| s.media.medium_towards(s.hit.n, -ray.d, medium)),
        };
        if !f(&stretch) {
            return None;
        }
        let Some(s) = si else {
            break;
        };
        medium = s.media.medium_towards(s.hit.n, ray.d, medium);
        o = offset_ray_origin(s.hit.p, s.hit.n, ray.d);
        seg_start = s.hit.p;
    }
    Some((medium, last_d))
}

/// True if the surface only bounds media (shadow rays pass through it).
#[inline]
pub(crate) fn is_interface(scene: &Scene, si: &SurfaceInteraction) -> bool {
    let m = &scene.materials[si.material as usize];
    match m {
        Material::Interface => true,
        Material::Mix(_) => {
            let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
            matches!(m.resolve(&ctx), Material::Interface)
        }
        _ => false,
    }
}
