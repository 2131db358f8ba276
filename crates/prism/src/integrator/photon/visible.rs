//! The camera pass of photon mapping: a camera path follows specular and glossy
//! bounces (pbrt-v4's SPPM camera pass) to its first diffuse vertex, the visible point
//! where surface photons are gathered, and records every stretch of medium it crosses,
//! where volume photons are gathered. What the path meets itself is added at once
//! (`CameraPath::ld`): emission seen along the way, and direct light at each
//! non-specular vertex by next-event estimation, MIS-weighted against one BSDF sample
//! whose emission the path also counts.
//!
//! Photons carry wavelengths of their own, unrelated to the camera path's four; a
//! gather point therefore keeps what it needs at any wavelength: the material, frame and
//! context to build its BSDF at the photon's wavelength, and the camera path's
//! throughput to it as a function of wavelength (`ChainWeight`). That throughput is a
//! constant when the path's four lanes agree (a diffuse surface seen directly, clear
//! glass, grey fog); otherwise (a coloured metal, chromatic fog) its vertices are
//! evaluated again at `WEIGHT_BINS` wavelengths, with the same random numbers, and
//! interpolated linearly between them. A camera path that a dispersive interface has
//! narrowed to its hero wavelength has no throughput at other wavelengths, so no photon
//! can be gathered for it: at its diffuse vertex it goes on as the path tracer
//! (`path::li_from`, with the path tracer's own light sampling), in scenes without
//! media; with media it ends there (counted in `CameraPath::dispersive` either way).

use crate::film::FilterSampler;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::integrator::volpath::{is_interface, medium_at, sample_ld, Scatter};
use crate::integrator::{path, RayCounter};
use crate::material::{Bsdf, MaterialEvalContext, TransportMode};
use crate::medium::{Medium, MediumId, MediumModel};
use crate::render::{camera_ray, film_position};
use crate::sampling::rng::hash_float;
use crate::sampling::Sampler;
use crate::scene::{Scene, SurfaceInteraction};
use crate::spectrum::sampled::{LAMBDA_MAX, LAMBDA_MIN};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::{Vec2, Vec3};

/// Wavelengths a chromatic throughput is tabulated at (every 10 nm from 360 to 830).
pub const WEIGHT_BINS: usize = 48;

/// A camera path's throughput as a function of wavelength.
#[derive(Clone, Debug, PartialEq)]
pub enum ChainWeight {
    Flat(f32),
    Binned(Box<[f32; WEIGHT_BINS]>),
}

impl ChainWeight {
    /// The throughput at `lambda` (nm).
    #[inline]
    pub fn at(&self, lambda: f32) -> f32 {
        match self {
            ChainWeight::Flat(w) => *w,
            ChainWeight::Binned(b) => {
                let x = ((lambda - LAMBDA_MIN) / bin_width()).clamp(0.0, (WEIGHT_BINS - 1) as f32);
                let k = (x as usize).min(WEIGHT_BINS - 2);
                let f = x - k as f32;
                b[k] + (b[k + 1] - b[k]) * f
            }
        }
    }
}

#[inline]
fn bin_width() -> f32 {
    (LAMBDA_MAX - LAMBDA_MIN) / (WEIGHT_BINS - 1) as f32
}

/// A diffuse surface point where photons are gathered.
#[derive(Clone, Debug)]
pub struct VisiblePoint {
    pub p: Vec3,
    /// Towards the camera path's previous vertex.
    pub wo: Vec3,
    pub ns: Vec3,
    pub dpdu: Vec3,
    pub material: u32,
    pub ctx: MaterialEvalContext,
    pub weight: ChainWeight,
    /// Most scattering events a photon may have had before it (D - s).
    pub budget: u32,
    /// Fewest: 1 where next-event estimation takes the direct light, else 0.
    pub min_depth: u32,
    /// Only the caustic photons (`Photon::caustic`) count: a final gather brings the
    /// rest.
    pub caustic_only: bool,
}

/// A stretch of medium along a camera path, where volume photons are gathered.
#[derive(Clone, Debug)]
pub struct CameraSegment {
    pub o: Vec3,
    pub d: Vec3,
    pub len: f32,
    pub medium: MediumId,
    /// The camera path's throughput to `o`.
    pub weight: ChainWeight,
    /// Most scattering events a photon may have had before it (D - 1 - s).
    pub budget: u32,
    /// The density integrated along the stretch.
    pub depth: OpticalDepth,
}

/// The density integrated along a camera ray's stretch of medium, D(t): the
/// transmittance to distance t at a wavelength is exp(-sigma_t0 D(t)), sigma_t0 the
/// medium's extinction per unit density there. A homogeneous medium's is t itself; a
/// density grid's is integrated numerically, by the midpoint rule with a jittered offset
/// at four steps per cell of its majorant grid (the cells pbrt-v4's DDA walks, 16^3 or
/// 64^3 over the grid): the only approximation the camera side makes in media.
#[derive(Clone, Debug, PartialEq)]
pub enum OpticalDepth {
    Linear(f32),
    /// (t, D(t)) at the ends of the steps, t increasing; linear in between.
    Table(Vec<(f32, f32)>),
}

impl OpticalDepth {
    /// The optical depth of `m` along `ray` up to `len`, and the emitted radiance that
    /// reaches the ray's origin from the stretch (the integral of T sigma_a Le) at the
    /// path's wavelengths.
    fn march(
        m: &Medium,
        ray: &Ray,
        len: f32,
        jitter: f32,
        lambda: &SampledWavelengths,
        sigma_t0: SampledSpectrum,
    ) -> (OpticalDepth, SampledSpectrum) {
        let emissive = m.is_emissive();
        if m.uniform_extinction(lambda).is_some() {
            let mut emitted = SampledSpectrum::ZERO;
            if emissive {
                // The integral of T sigma_a Le over the stretch, in closed form.
                let mp = m.properties(ray.o, lambda);
                let tr = crate::medium::transmittance(sigma_t0, len);
                let k = (SampledSpectrum::ONE - tr).safe_div(sigma_t0);
                let k = SampledSpectrum(glam::Vec4::select(
                    sigma_t0.0.cmpeq(glam::Vec4::ZERO),
                    glam::Vec4::splat(len),
                    k.0,
                ));
                // Nothing emitted is nothing, even over an infinite stretch.
                let src = mp.sigma_a * mp.le;
                emitted = SampledSpectrum(glam::Vec4::select(
                    src.0.cmpeq(glam::Vec4::ZERO),
                    glam::Vec4::ZERO,
                    (src * k).0,
                ));
            }
            return (OpticalDepth::Linear(len), emitted);
        }
        let mut table = vec![(0.0f32, 0.0f32)];
        let mut acc = 0.0f32;
        let mut emitted = SampledSpectrum::ZERO;
        crate::medium::density_steps(m, ray, len, jitter, lambda, |t0, t1, p, density| {
            if table.last().is_some_and(|l| l.0 < t0) {
                table.push((t0, acc));
            }
            let d = density * (t1 - t0);
            if emissive && density > 0.0 {
                let mp = m.properties(p, lambda);
                let tr = crate::medium::transmittance(sigma_t0, acc + 0.5 * d);
                emitted += tr * mp.sigma_a * mp.le * (t1 - t0);
            }
            acc += d;
            table.push((t1, acc));
        });
        (OpticalDepth::Table(table), emitted)
    }

    /// D(t).
    #[inline]
    pub fn at(&self, t: f32) -> f32 {
        match self {
            OpticalDepth::Linear(len) => t.clamp(0.0, *len),
            OpticalDepth::Table(v) => {
                let i = v.partition_point(|p| p.0 < t);
                if i == 0 {
                    return 0.0;
                }
                if i == v.len() {
                    return v[v.len() - 1].1;
                }
                let ((t0, d0), (t1, d1)) = (v[i - 1], v[i]);
                if t1 > t0 {
                    d0 + (d1 - d0) * (t - t0) / (t1 - t0)
                } else {
                    d1
                }
            }
        }
    }

    /// D over the whole stretch.
    #[inline]
    pub fn total(&self) -> f32 {
        match self {
            OpticalDepth::Linear(len) => *len,
            OpticalDepth::Table(v) => v.last().map_or(0.0, |p| p.1),
        }
    }
}

/// What one camera path found.
#[derive(Clone, Debug, Default)]
pub struct CameraPath {
    /// Light the path counts itself, linear sRGB times the filter weight.
    pub ld: [f32; 3],
    /// Whether `ld` is finite (a sample that is not is dropped whole).
    pub finite: bool,
    pub vp: Option<VisiblePoint>,
    /// The final gather's points (photonmap's "finalgather"), their weights divided by
    /// the number of gather rays.
    pub gathered: Vec<VisiblePoint>,
    pub segments: Vec<CameraSegment>,
    /// The film filter's weight of the sample.
    pub filter_weight: f32,
    /// It could not gather photons at its diffuse vertex: a dispersive interface had
    /// narrowed it to one wavelength (it was path-traced from there, or, in a scene with
    /// media, ended), or a sampling decision on the way depended on the wavelength (it
    /// ended there).
    pub dispersive: bool,
}

/// One step of the camera path, kept to evaluate its throughput at other wavelengths.
#[derive(Clone, Copy, Debug)]
enum Step {
    Surface {
        si: SurfaceInteraction,
        ns: Vec3,
        dpdu: Vec3,
        uc: f32,
        u: Vec2,
        wi: Vec3,
        pdf: f32,
    },
    Medium {
        medium: MediumId,
        /// Optical depth in units of density (`OpticalDepth::total`).
        depth: f32,
    },
}

/// Traces the camera path of sample `index` of pixel `(x, y)` (full-image
/// coordinates).
pub fn camera_path(
    scene: &Scene,
    filter: &FilterSampler,
    (x, y): (u32, u32),
    index: u32,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> CameraPath {
    let mut out = CameraPath {
        finite: true,
        ..Default::default()
    };
    let (p_film, filter_weight) = film_position(filter, (x, y), index, sampler);
    out.filter_weight = filter_weight;
    let (cray, mut lambda) = camera_ray(scene, p_film, sampler);
    let Some(c) = cray else {
        return out;
    };
    let max_depth = scene.settings.max_depth;
    let start_weight = c.weight * filter_weight;
    let mut chain = Chain {
        scene,
        start: start_weight,
        beta: SampledSpectrum::splat(start_weight),
        steps: Vec::new(),
    };
    let mut ld = SampledSpectrum::ZERO;
    let mut ray = c.ray;
    let mut medium = scene.camera_medium;
    let mut s = 0u32;
    let mut prev_specular = true;
    let mut prev_pdf = 1.0f32;
    let mut prev = (ray.o, Vec3::ZERO);
    let mut crossings = 0u32;
    let mut slot = None;
    // Transmittance since the last scattering vertex, for the MIS weight of emission
    // the path finds (its light-sampling partner took it along the shadow ray).
    let mut tr_since = SampledSpectrum::ONE;
    // With grid media the light samples' MIS weights involve ratio tracking's
    // probabilities, which BSDF-found emission cannot reproduce: light sampling then
    // takes the direct light alone.
    let closed_form = scene
        .media
        .iter()
        .all(|m| matches!(m, Medium::Homogeneous(_)));
    let final_gather = scene.settings.photon.final_gather;

    loop {
        rays.camera_or_bounce += 1;
        let hit = scene.intersect(&ray, f32::INFINITY);
        let t_hit = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
        if let Some(m) = medium_at(scene, medium, &lambda, &mut slot) {
            let Some((emitted, tr)) =
                chain.stretch(m, medium, &ray, t_hit, s, &lambda, &mut out.segments)
            else {
                break;
            };
            // Emission from a medium counts on paths of fewer than maxdepth scattering
            // events, as in volpath.
            if s < max_depth {
                ld += emitted;
            }
            tr_since *= tr;
            if chain.beta.is_zero() || !chain.beta.is_finite() {
                break;
            }
        }
        let Some(si) = &hit else {
            if prev_specular || closed_form {
                ld +=
                    chain.beta * escaped(scene, ray.d, &lambda, prev_specular, prev_pdf, tr_since);
            }
            break;
        };
        if let Some(li) = si.area_light {
            let light = &scene.lights[li as usize];
            let le = light.area_radiance(si.hit.p, || si.hit.uv, si.hit.n, si.wo, &lambda);
            if !le.is_zero() {
                let w = if prev_specular {
                    1.0
                } else if !closed_form {
                    0.0
                } else {
                    let p_l = scene.light_sampler.pmf(li as usize)
                        * light.pdf_li(&scene.shapes, prev.0, prev.1, si.hit.p, si.hit.n, ray.time);
                    bsdf_weight(prev_pdf, p_l, tr_since)
                };
                ld += chain.beta * le * w;
            }
        }
        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let material = scene.materials[si.material as usize].resolve(&ctx);
        let Some(bxdf) = &material.bxdf_for_path(&ctx, &mut lambda) else {
            // A surface that only bounds media.
            let Some(next) = crate::integrator::through_interface(si, &ray, medium, &mut crossings)
            else {
                break;
            };
            (ray, medium) = next;
            continue;
        };
        crossings = 0;
        if s >= max_depth {
            break;
        }
        s += 1;
        let (ns, dpdu) = material.shading_frame(&si.hit, || scene.differentials(si, ray.time));
        let bsdf = Bsdf::new(ns, dpdu, bxdf);
        let flags = bsdf.flags();
        let wo = bsdf.render_to_local(si.wo);
        if flags.is_diffuse() && lambda.secondary_terminated() && scene.media.is_empty() {
            // Narrowed to one wavelength by a dispersive interface: no photon has it,
            // so the path goes on as the path tracer would from here.
            out.dispersive = true;
            ld += chain.beta
                * path::sample_ld(
                    scene, si, &bsdf, wo, ray.time, flags, &lambda, sampler, rays,
                );
            let uc = sampler.get_1d();
            let u = sampler.get_2d();
            if let Some((bs, cos)) = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance)
            {
                let pdf_bsdf = bsdf.mis_pdf(wo, &bs, TransportMode::Radiance);
                let prev = path::PrevVertex {
                    p: si.hit.p,
                    n: bsdf.normal(),
                    pdf_bsdf,
                    specular: bs.is_specular(),
                };
                let next = Ray {
                    o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
                    d: bs.wi,
                    time: ray.time,
                };
                let beta_b = chain.beta * bs.f * (cos / bs.pdf);
                ld += path::li_from(scene, next, beta_b, prev, s, &mut lambda, sampler, rays);
            }
            break;
        }
        let current = medium_at(scene, medium, &lambda, &mut slot).cloned();
        let direct_photons = scene.settings.photon.direct_photons && flags.is_diffuse();
        if flags.is_non_specular() && !direct_photons {
            let scatter = Scatter::Surface {
                si,
                bsdf: &bsdf,
                wo,
                flags,
            };
            ld += sample_ld(
                scene,
                &scatter,
                (medium, current.as_ref()),
                ray.time,
                chain.beta,
                SampledSpectrum::ONE,
                // A volume light takes the full weight (the camera path's own media
                // emission has no MIS weight), so only where the path ends: past a
                // glossy vertex the path counts the emission it crosses itself. Its
                // emission counts below maxdepth, as in volpath.
                flags.is_diffuse() && s < max_depth,
                (closed_form, false),
                &lambda,
                sampler,
                rays,
            );
        }
        let uc = sampler.get_1d();
        let u = sampler.get_2d();
        let bs = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance);
        if flags.is_diffuse() {
            // The gather point; the BSDF sample only finds emission for the MIS pair
            // of the light sample above.
            if let Some((bs, cos)) = bs.as_ref().filter(|_| !direct_photons && closed_form) {
                let beta_b = chain.beta * bs.f * (*cos / bs.pdf);
                let pdf_b = bsdf.mis_pdf(wo, bs, TransportMode::Radiance);
                let next = si.media.medium_towards(si.hit.n, bs.wi, medium);
                let from = (si, bsdf.normal(), ray.time);
                // A specular lobe (a smooth coating over a diffuse base) is no light
                // sampling's partner: what it finds takes the full weight.
                let pdf_b = if bs.is_specular() {
                    f32::INFINITY
                } else {
                    pdf_b
                };
                ld += beta_b * emission_along(scene, from, bs.wi, next, pdf_b, &lambda, rays);
            }
            // Photons that scattered up to D - s times count here (from one, or from
            // zero when they bring the direct light too).
            let useful = s < max_depth || scene.settings.photon.direct_photons;
            if lambda.secondary_terminated() {
                out.dispersive = true;
            } else if useful {
                if let Some(weight) = chain.weight(&lambda) {
                    let gathers = if direct_photons { 0 } else { final_gather };
                    out.vp = Some(VisiblePoint {
                        p: si.hit.p,
                        wo: si.wo,
                        ns,
                        dpdu,
                        material: si.material,
                        ctx,
                        weight,
                        budget: max_depth - s,
                        min_depth: u32::from(!scene.settings.photon.direct_photons),
                        caustic_only: gathers > 0,
                    });
                    // The final gather: rays by BSDF sampling to the photons at the
                    // next diffuse surface, and along their stretches of medium.
                    for _ in 0..gathers {
                        let uc = sampler.get_1d();
                        let u = sampler.get_2d();
                        let Some((bs, cos)) =
                            bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance)
                        else {
                            continue;
                        };
                        let mut g = chain.clone();
                        g.start /= gathers as f32;
                        g.beta /= gathers as f32;
                        let (ray, medium) =
                            g.bounce(si, (ns, dpdu), (uc, u), &bs, cos, medium, ray.time);
                        if !g.beta.is_zero() && g.beta.is_finite() {
                            gather_walk(g, ray, medium, s, &lambda, sampler, rays, &mut out);
                        }
                    }
                } else {
                    // A sampling decision on the way depended on the wavelength: the
                    // throughput is unknown at others, so no photon can be gathered.
                    out.dispersive = true;
                }
            }
            break;
        }
        let Some((bs, cos)) = bs else {
            break;
        };
        let pdf_b = bsdf.mis_pdf(wo, &bs, TransportMode::Radiance);
        prev_specular = bs.is_specular();
        prev_pdf = pdf_b;
        tr_since = SampledSpectrum::ONE;
        prev = (si.hit.p, bsdf.normal());
        (ray, medium) = chain.bounce(si, (ns, dpdu), (uc, u), &bs, cos, medium, ray.time);
        if chain.beta.is_zero() || !chain.beta.is_finite() {
            break;
        }
    }
    out.finite = ld.is_finite();
    let ld = if out.finite {
        ld
    } else {
        SampledSpectrum::ZERO
    };
    out.ld = crate::film::clamped_rgb(
        ld * scene.settings.exposure,
        &lambda,
        scene.settings.max_component,
    );
    out
}

/// A camera path's throughput so far, and what it takes to evaluate it at other
/// wavelengths.
#[derive(Clone)]
struct Chain<'a> {
    scene: &'a Scene,
    /// The throughput it started with (the camera's weight times the filter's, over the
    /// number of gather rays for a final gather's).
    start: f32,
    beta: SampledSpectrum,
    steps: Vec<Step>,
}

impl Chain<'_> {
    /// The throughput as a function of wavelength (None if it cannot be had).
    fn weight(&self, lambda: &SampledWavelengths) -> Option<ChainWeight> {
        if lambda.secondary_terminated() {
            return None;
        }
        chain_weight(self.scene, self.start, self.beta, &self.steps, lambda)
    }

    /// Crosses `ray`'s stretch of medium `m` (id `medium`) up to `t_hit`, after `s`
    /// scattering vertices: it is recorded in `segments` for the volume photons if a
    /// photon may still count there (s < D), and the throughput attenuated. Returns the
    /// stretch's emission reaching its start times the throughput there, and the
    /// transmittance; None if the medium is not one photons are gathered in (the
    /// builder admits the media whose extinction is a density times a spectrum).
    #[allow(clippy::too_many_arguments)]
    fn stretch(
        &mut self,
        m: &Medium,
        medium: MediumId,
        ray: &Ray,
        t_hit: f32,
        s: u32,
        lambda: &SampledWavelengths,
        segments: &mut Vec<CameraSegment>,
    ) -> Option<(SampledSpectrum, SampledSpectrum)> {
        // Camera paths do not scatter in media: the volume photons bring all the
        // in-scattered light.
        let sigma_t0 = m.extinction_per_density(lambda)?;
        let max_depth = self.scene.settings.max_depth;
        let jitter = hash_float(&[
            ray.o.x.to_bits() as u64,
            ray.o.y.to_bits() as u64,
            ray.d.z.to_bits() as u64,
        ]);
        let (depth, emitted) = OpticalDepth::march(m, ray, t_hit, jitter, lambda, sigma_t0);
        let total = depth.total();
        if s < max_depth {
            if let Some(weight) = self.weight(lambda) {
                segments.push(CameraSegment {
                    o: ray.o,
                    d: ray.d,
                    len: t_hit,
                    medium,
                    weight,
                    budget: max_depth - 1 - s,
                    depth,
                });
            }
        }
        let emitted = self.beta * emitted;
        let tr = crate::medium::transmittance(sigma_t0, total);
        self.beta *= tr;
        self.steps.push(Step::Medium {
            medium,
            depth: total,
        });
        Some((emitted, tr))
    }

    /// Scatters at `si` by the BSDF sample `bs` (drawn from `uc`, `u`; `cos` its
    /// cosine) in the frame `(ns, dpdu)`: the throughput takes f cos / pdf, and the
    /// next ray and the medium it starts in are returned.
    #[allow(clippy::too_many_arguments)]
    fn bounce(
        &mut self,
        si: &SurfaceInteraction,
        (ns, dpdu): (Vec3, Vec3),
        (uc, u): (f32, Vec2),
        bs: &crate::material::BsdfSample,
        cos: f32,
        medium: MediumId,
        time: f32,
    ) -> (Ray, MediumId) {
        self.beta *= bs.f * (cos / bs.pdf);
        self.steps.push(Step::Surface {
            si: *si,
            ns,
            dpdu,
            uc,
            u,
            wi: bs.wi,
            pdf: bs.pdf,
        });
        let ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
            d: bs.wi,
            time,
        };
        (ray, si.media.medium_towards(si.hit.n, bs.wi, medium))
    }
}

/// A final gather ray from a gather point after `s` scattering vertices: it follows
/// specular and glossy bounces, as the camera path does, to the next diffuse surface,
/// where every photon counts (direct ones too: from the gather point this is indirect
/// light), recording its stretches of medium for the volume photons on the way. It
/// counts no light itself: emission it meets is direct or caustic light at the gather
/// point, which next-event estimation and the caustic photons there bring.
#[allow(clippy::too_many_arguments)]
fn gather_walk(
    mut chain: Chain,
    mut ray: Ray,
    mut medium: MediumId,
    mut s: u32,
    lambda: &SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
    out: &mut CameraPath,
) {
    let scene = chain.scene;
    let max_depth = scene.settings.max_depth;
    let mut slot = None;
    let mut crossings = 0u32;
    loop {
        rays.camera_or_bounce += 1;
        let hit = scene.intersect(&ray, f32::INFINITY);
        let t_hit = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
        if let Some(m) = medium_at(scene, medium, lambda, &mut slot) {
            if chain
                .stretch(m, medium, &ray, t_hit, s, lambda, &mut out.segments)
                .is_none()
                || chain.beta.is_zero()
                || !chain.beta.is_finite()
            {
                return;
            }
        }
        let Some(si) = &hit else {
            return;
        };
        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let material = scene.materials[si.material as usize].resolve(&ctx);
        // The gather point's wavelengths stay the camera path's: a dispersive interface
        // here would narrow them (and leave no photon to gather).
        let mut wl = *lambda;
        let Some(bxdf) = &material.bxdf_for_path(&ctx, &mut wl) else {
            let Some(next) = crate::integrator::through_interface(si, &ray, medium, &mut crossings)
            else {
                return;
            };
            (ray, medium) = next;
            continue;
        };
        crossings = 0;
        if s >= max_depth || wl.secondary_terminated() {
            return;
        }
        s += 1;
        let (ns, dpdu) = material.shading_frame(&si.hit, || scene.differentials(si, ray.time));
        let bsdf = Bsdf::new(ns, dpdu, bxdf);
        let flags = bsdf.flags();
        if flags.is_diffuse() {
            if let Some(weight) = chain.weight(lambda) {
                out.gathered.push(VisiblePoint {
                    p: si.hit.p,
                    wo: si.wo,
                    ns,
                    dpdu,
                    material: si.material,
                    ctx,
                    weight,
                    budget: max_depth - s,
                    min_depth: 0,
                    caustic_only: false,
                });
            }
            return;
        }
        let wo = bsdf.render_to_local(si.wo);
        let uc = sampler.get_1d();
        let u = sampler.get_2d();
        let Some((bs, cos)) = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance)
        else {
            return;
        };
        (ray, medium) = chain.bounce(si, (ns, dpdu), (uc, u), &bs, cos, medium, ray.time);
        if chain.beta.is_zero() || !chain.beta.is_finite() {
            return;
        }
    }
}

/// The MIS weight of emission found by a BSDF sample of density `pdf_b`, across
/// transmittance `tr`, against light sampling of density `p_l`: the complement of
/// `volpath::sample_ld`'s light-sample weight p_l / avg(p_l + p_b T), so
/// p_b avg(T) / avg(p_l + p_b T) (the balance heuristic in vacuum).
#[inline]
fn bsdf_weight(pdf_b: f32, p_l: f32, tr: SampledSpectrum) -> f32 {
    if pdf_b == f32::INFINITY {
        return 1.0;
    }
    let den = (SampledSpectrum::splat(p_l) + tr * pdf_b).average();
    if den > 0.0 {
        pdf_b * tr.average() / den
    } else {
        0.0
    }
}

/// Radiance of the lights at infinity seen along an escaped ray, weighted against
/// light sampling from the previous vertex unless that was specular.
fn escaped(
    scene: &Scene,
    d: Vec3,
    lambda: &SampledWavelengths,
    specular: bool,
    pdf_b: f32,
    tr: SampledSpectrum,
) -> SampledSpectrum {
    let mut l = SampledSpectrum::ZERO;
    for &i in &scene.infinite_lights {
        let light = &scene.lights[i as usize];
        let le = light.le(d, lambda);
        if le.is_zero() {
            continue;
        }
        let w = if specular {
            1.0
        } else {
            let p_l = scene.light_sampler.pmf(i as usize) * light.pdf_li_infinite(d, true);
            bsdf_weight(pdf_b, p_l, tr)
        };
        l += le * w;
    }
    l
}

/// Emission the BSDF sample `wi` from a gather point finds (through interfaces and
/// homogeneous media, whose transmittance it takes), weighted as the complement of
/// `volpath::sample_ld`'s light-sample weight: that one is p_l / avg(p_l + p_b T) per
/// lane, so this is p_b avg(T) / avg(p_l + p_b T), and the two sum to one.
fn emission_along(
    scene: &Scene,
    (from, n_ref, time): (&SurfaceInteraction, Vec3, f32),
    wi: Vec3,
    mut medium: MediumId,
    pdf_b: f32,
    lambda: &SampledWavelengths,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let mut ray = Ray {
        o: offset_ray_origin(from.hit.p, from.hit.n, wi),
        d: wi,
        time,
    };
    let mut tr = SampledSpectrum::ONE;
    let mut slot = None;
    let mut crossings = 0u32;
    loop {
        rays.camera_or_bounce += 1;
        let hit = scene.intersect(&ray, f32::INFINITY);
        let t = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
        if let Some(m) = medium_at(scene, medium, lambda, &mut slot) {
            let Some(sigma_t) = m.uniform_extinction(lambda) else {
                return SampledSpectrum::ZERO;
            };
            tr *= crate::medium::transmittance(sigma_t, t);
        }
        let weight = |p_l: f32| bsdf_weight(pdf_b, p_l, tr);
        let Some(si) = &hit else {
            let mut l = SampledSpectrum::ZERO;
            for &i in &scene.infinite_lights {
                let light = &scene.lights[i as usize];
                let le = light.le(wi, lambda);
                if !le.is_zero() {
                    let p_l = scene.light_sampler.pmf(i as usize) * light.pdf_li_infinite(wi, true);
                    l += le * weight(p_l);
                }
            }
            return l * tr;
        };
        if is_interface(scene, si) {
            let Some(next) = crate::integrator::through_interface(si, &ray, medium, &mut crossings)
            else {
                break;
            };
            (ray, medium) = next;
            continue;
        }
        let Some(li) = si.area_light else {
            return SampledSpectrum::ZERO;
        };
        let light = &scene.lights[li as usize];
        let le = light.area_radiance(si.hit.p, || si.hit.uv, si.hit.n, si.wo, lambda);
        if le.is_zero() {
            return SampledSpectrum::ZERO;
        }
        let p_l = scene.light_sampler.pmf(li as usize)
            * light.pdf_li(&scene.shapes, from.hit.p, n_ref, si.hit.p, si.hit.n, time);
        return le * tr * weight(p_l);
    }
    SampledSpectrum::ZERO
}

/// The camera path's throughput `beta` (at its wavelengths `lambda`) as a function of
/// wavelength: flat when its lanes agree, else its `steps` evaluated again at
/// `WEIGHT_BINS` wavelengths; None when a step does not repeat at some wavelength (a
/// sampling decision that depended on the wavelength).
fn chain_weight(
    scene: &Scene,
    start: f32,
    beta: SampledSpectrum,
    steps: &[Step],
    lambda: &SampledWavelengths,
) -> Option<ChainWeight> {
    if beta.is_uniform() {
        return Some(ChainWeight::Flat(beta[0]));
    }
    let hero = lambda.lambda()[0];
    let mut bins = Box::new([0.0f32; WEIGHT_BINS]);
    for g in 0..WEIGHT_BINS.div_ceil(3) {
        let l = |i: usize| LAMBDA_MIN + (3 * g + i).min(WEIGHT_BINS - 1) as f32 * bin_width();
        // Lane 0 keeps the path's own wavelength, so every choice the BSDFs make by
        // the first lane repeats.
        let wl = SampledWavelengths::from_parts([hero, l(0), l(1), l(2)], [1.0; 4]);
        let mut w = SampledSpectrum::splat(start);
        let mut slot = None;
        for step in steps {
            match *step {
                Step::Surface {
                    si,
                    ns,
                    dpdu,
                    uc,
                    u,
                    wi,
                    pdf,
                } => {
                    let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
                    let material = scene.materials[si.material as usize].resolve(&ctx);
                    let bxdf = material.bxdf(&ctx, &wl)?;
                    let bsdf = Bsdf::new(ns, dpdu, &bxdf);
                    let wo = bsdf.render_to_local(si.wo);
                    let (bs, cos) =
                        bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance)?;
                    if bs.wi.dot(wi) < 1.0 - 1e-5 || (bs.pdf - pdf).abs() > 1e-4 * pdf {
                        return None;
                    }
                    w *= bs.f * (cos / bs.pdf);
                }
                Step::Medium { medium, depth } => {
                    let m = medium_at(scene, medium, &wl, &mut slot)?;
                    w *= crate::medium::transmittance(m.extinction_per_density(&wl)?, depth);
                }
            }
        }
        for i in 0..3 {
            let k = 3 * g + i;
            if k < WEIGHT_BINS {
                bins[k] = w[i + 1];
            }
        }
    }
    Some(ChainWeight::Binned(bins))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binned_weight_interpolates_linearly() {
        let mut b = Box::new([0.0f32; WEIGHT_BINS]);
        for (k, v) in b.iter_mut().enumerate() {
            *v = k as f32;
        }
        let w = ChainWeight::Binned(b);
        assert_eq!(w.at(LAMBDA_MIN), 0.0);
        assert_eq!(w.at(LAMBDA_MAX), (WEIGHT_BINS - 1) as f32);
        let x = LAMBDA_MIN + 2.5 * bin_width();
        assert!((w.at(x) - 2.5).abs() < 1e-4);
        assert_eq!(ChainWeight::Flat(0.3).at(500.0), 0.3);
    }
}
