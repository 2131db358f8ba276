//! Photon emission and the photon walk: four photons share each path.
//!
//! A photon path starts at a light chosen by power (`Scene::light_sampler`) with four
//! wavelengths drawn from that light's spectral power (`EmissionWavelengths`) at the
//! stratified quantiles u, u + 1/4, u + 1/2, u + 3/4 (Wilkie et al. 2014's hero
//! wavelength, with the light's spectrum as the density), and a ray from
//! `Light::sample_le` (point, spot, distant, area and infinite lights); emissive media
//! emit from a point drawn from their volume-light distribution in a uniform direction.
//! Each lane is a photon of one wavelength whose power is the light's emitted radiance
//! times the cosine, divided by every density (light choice, position, direction, its
//! wavelength) and by four. The first lane (the hero) makes every sampling decision;
//! the others follow its path weighted by the ratio of their densities to the hero's,
//! which is one where the decision does not depend on wavelength (grey media, clear
//! glass, BSDF lobes), so the four share a path at no extra cost. A dispersive specular
//! interface sends each wavelength its own way: there the other lanes end and the hero
//! goes on with four times its power (pbrt-v4's `TerminateSecondary`). In media the
//! path moves by delta tracking against the hero's majorant (`medium::sample_t_maj`):
//! absorbed, scattered or passed through with the hero's probabilities sigma_a,
//! sigma_s and sigma_n over sigma_maj (analog for the hero), the other lanes weighted by
//! their coefficients over the hero's. At surfaces it follows the BSDF (importance
//! transport), and Russian roulette on the ratio of its largest power after and before
//! each bounce keeps photons' powers even (pbrt-v4's SPPM photon pass).

use super::Photon;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::integrator::MAX_CROSSINGS;
use crate::light::{EmissionWavelengths, Light, VolumeLight};
use crate::material::{Bsdf, MaterialEvalContext, TransportMode};
use crate::medium::{sample_t_maj, MediumId, MediumModel};
use crate::sampling::rng::SplitMix64;
use crate::sampling::warp::{sample_uniform_sphere, uniform_sphere_pdf};
use crate::scene::Scene;
use crate::shape::ShapeRef;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::{Vec2, Vec3};

/// Volume-light points estimated to tabulate an emissive medium's spectral power.
const VOLUME_SPECTRUM_POINTS: usize = 4096;

/// The photon sources of a scene: each light's wavelength distribution.
#[derive(Clone, Debug)]
pub struct PhotonSources {
    wavelengths: Vec<EmissionWavelengths>,
}

/// A photon path leaving its light.
#[derive(Clone, Copy, Debug)]
pub struct Emitted {
    pub ray: Ray,
    /// The four photons' wavelengths (nm).
    pub lambda: [f32; 4],
    /// Their powers (see the module documentation).
    pub power: SampledSpectrum,
    /// The medium the ray starts in.
    pub medium: MediumId,
    /// Scattering events counted before the first: 1 for light from a medium, whose
    /// point of emission counts as a vertex (volpath counts emission at a point only on
    /// paths of fewer than maxdepth scattering events), 0 for lights.
    pub depth: u32,
}

impl PhotonSources {
    /// The sources of every light of `scene`, or the first light that cannot emit
    /// photons (moving lights), as a message.
    pub fn new(scene: &Scene) -> Result<Self, String> {
        use rayon::prelude::*;
        if let Some(l) = scene
            .lights
            .iter()
            .find(|l| !(l.can_sample_le() || matches!(l, Light::Volume(_))))
        {
            return Err(format!(
                "photons are emitted by point, spot, distant, area, infinite and volume lights (the scene has {})",
                l.kind_name()
            ));
        }
        let wavelengths = scene
            .lights
            .par_iter()
            .map(|l| match l {
                Light::Volume(vl) => volume_wavelengths(scene, vl),
                _ => EmissionWavelengths::of_light(l),
            })
            .collect();
        Ok(Self { wavelengths })
    }

    /// The wavelength distribution of light `i`.
    pub fn wavelengths(&self, i: usize) -> &EmissionWavelengths {
        &self.wavelengths[i]
    }

    /// A photon from the random numbers of `rng`, at a time within the shutter; None
    /// where the sampled light emits nothing (a photon path that counts as traced).
    pub fn emit(&self, scene: &Scene, rng: &mut SplitMix64) -> Option<Emitted> {
        let u_light = rng.uniform();
        let (u_lambda, u_time) = rng.uniform2();
        let u_pos = Vec2::from(rng.uniform2());
        let u_dir = Vec2::from(rng.uniform2());
        let (li, pmf) = scene.light_sampler.sample(u_light)?;
        let light = &scene.lights[li];
        let mut lambda = [0.0f32; 4];
        let mut pdf_lambda = [0.0f32; 4];
        for k in 0..4 {
            let mut u = u_lambda + k as f32 * 0.25;
            if u >= 1.0 {
                u -= 1.0;
            }
            (lambda[k], pdf_lambda[k]) = self.wavelengths[li].sample(u);
        }
        let wl = SampledWavelengths::from_parts(lambda, [1.0; 4]);
        let camera = &scene.camera;
        let time = camera.shutter_open + u_time * (camera.shutter_close - camera.shutter_open);
        let depth = u32::from(matches!(light, Light::Volume(_)));
        let (ray, power, medium) = match light {
            Light::Volume(vl) => {
                let s = vl.sample_point([u_pos.x, u_pos.y, u_dir.x])?;
                let m = scene.medium(vl.medium)?;
                let mp = m.properties(s.p, &wl);
                let d = sample_uniform_sphere(Vec2::new(u_dir.y, rng.uniform()));
                let ray = Ray { o: s.p, d, time };
                if !inside(scene, &ray, vl.medium) {
                    return None;
                }
                (
                    ray,
                    mp.sigma_a * mp.le / (s.pdf * uniform_sphere_pdf()),
                    vl.medium,
                )
            }
            _ => {
                let les = light.sample_le(&scene.shapes, u_pos, u_dir, &wl, time)?;
                let medium = match light {
                    Light::DiffuseArea(al) => {
                        let media = match al.shape {
                            ShapeRef::Triangle { mesh, .. } => scene.mesh_info[mesh as usize].media,
                            ShapeRef::Analytic(i) => scene.analytic_info[i as usize].media,
                        };
                        media.medium_towards(les.n, les.ray.d, media.outside)
                    }
                    _ => scene.light_media.get(li).copied().unwrap_or_default(),
                };
                (les.ray, les.beta(), medium)
            }
        };
        let power = power.safe_div(SampledSpectrum::new(pdf_lambda) * (4.0 * pmf));
        (power.max_component() > 0.0 && power.is_finite()).then_some(Emitted {
            ray,
            lambda,
            power,
            medium,
            depth,
        })
    }
}

/// The hero lane alone, carrying the four photons' expected power (four times its own);
/// the other lanes end, and `wl` says so.
#[inline]
fn hero_only(power: SampledSpectrum, wl: &mut SampledWavelengths) -> SampledSpectrum {
    if wl.secondary_terminated() {
        return power;
    }
    wl.terminate_secondary();
    SampledSpectrum::new([4.0 * power[0], 0.0, 0.0, 0.0])
}

/// Whether the origin of `ray` lies in `medium`: a volume light's points are drawn
/// over a box (a homogeneous medium's, around the shapes that hold it), which may reach
/// beyond the medium; the side of the first surface the ray meets that faces the
/// origin says where it is (the region beyond every surface is vacuum).
fn inside(scene: &Scene, ray: &Ray, medium: MediumId) -> bool {
    let mut ray = *ray;
    for _ in 0..MAX_CROSSINGS {
        let Some(si) = scene.intersect(&ray, f32::INFINITY) else {
            return medium.is_vacuum();
        };
        if si.media.is_transition() {
            return si.media.medium_towards(si.hit.n, -ray.d, MediumId::VACUUM) == medium;
        }
        // A surface that bounds no media says nothing: look beyond it.
        ray.o = offset_ray_origin(si.hit.p, si.hit.n, ray.d);
    }
    false
}

/// A photon path's four wavelengths as a path's lanes (density 1: photons divide by
/// their wavelength densities themselves).
#[inline]
pub fn lanes(lambda: [f32; 4]) -> SampledWavelengths {
    SampledWavelengths::from_parts(lambda, [1.0; 4])
}

/// An emissive medium's spectral power, estimated from points of its volume-light
/// distribution (any positive estimate serves: it only shapes the wavelength density).
fn volume_wavelengths(scene: &Scene, vl: &VolumeLight) -> EmissionWavelengths {
    let mut rng = SplitMix64::new(0x5eed_0f11_fe00);
    let points: Vec<(Vec3, f32)> = (0..VOLUME_SPECTRUM_POINTS)
        .filter_map(|_| {
            let (a, b) = rng.uniform2();
            let s = vl.sample_point([a, b, rng.uniform()])?;
            Some((s.p, s.pdf))
        })
        .collect();
    let Some(m) = scene.medium(vl.medium) else {
        return EmissionWavelengths::from_power(|_| SampledSpectrum::ONE);
    };
    EmissionWavelengths::from_power(|lambda| {
        let mut sum = SampledSpectrum::ZERO;
        for &(p, pdf) in &points {
            let mp = m.properties(p, lambda);
            sum += (mp.sigma_a * mp.le) / pdf;
        }
        sum
    })
}

/// What a photon path leaves in media.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MediaStore {
    /// Photons where it scatters (`Store::Volume`).
    Points,
    /// Beams over the stretches it crosses (`Store::Beam`).
    Beams,
    Nothing,
}

/// Where a photon was stored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Store {
    Surface,
    /// At a scattering event in a medium.
    Volume,
    /// A photon beam (`beams.rs`): the photon is the beam's start (its power and
    /// direction over the stretch of medium it crossed), `len` the stretch's length, and
    /// `sigma_s` the medium's scattering coefficient per unit density at its wavelengths.
    Beam {
        len: f32,
        sigma_s: SampledSpectrum,
    },
}

/// Traces photon `e` through `scene` for at most `max_depth` scattering events, passing
/// every photon worth storing to `sink`: at non-specular surfaces (where `surface_direct`
/// or the photon has scattered before), and in media as `media` asks: at scattering
/// events, or as a beam over every stretch of scattering medium it crosses. Photons that
/// have scattered `max_depth` - 1 times are stored but not scattered again (no gather
/// point could use them after that).
pub fn trace(
    scene: &Scene,
    e: &Emitted,
    rng: &mut SplitMix64,
    max_depth: u32,
    surface_direct: bool,
    media: MediaStore,
    mut sink: impl FnMut(Store, Photon),
) {
    let max_depth = max_depth.min(u16::MAX as u32);
    let mut wl = lanes(e.lambda);
    let mut ray = e.ray;
    let mut power = e.power;
    let mut medium = e.medium;
    let mut depth = e.depth;
    // A volume light's photons start at a point in its medium.
    let mut caustic = e.depth == 0;
    let mut crossings = 0u32;
    let mut slot = None;
    while depth < max_depth {
        let current = crate::integrator::volpath::medium_at(scene, medium, &wl, &mut slot);
        let walk = current.map(|m| {
            let u = rng.uniform();
            (m, u, m.first_collision(u, &wl))
        });
        let bound = walk.as_ref().map_or(f32::INFINITY, |w| w.2);
        let hit = scene.intersect_deferred(&ray, bound);
        if let Some((m, u, _)) = walk {
            let t_max = hit.as_ref().map_or(f32::INFINITY, |h| h.hit.t);
            let sigma_t0 = m
                .extinction_per_density(&wl)
                .unwrap_or(SampledSpectrum::ZERO);
            // In a chromatic medium the other lanes' weights (their coefficients over the
            // hero's, compounded over every collision) are heavy-tailed: the hero goes on
            // alone, with four times its power (unbiased, as at dispersive glass).
            if !sigma_t0.is_uniform() {
                power = hero_only(power, &mut wl);
            }
            // The photons as they enter this stretch: the beam over it, and (but for
            // where and their power) the volume photon where it ends.
            let beam = Photon {
                p: ray.o,
                d: ray.d,
                lambda: wl.lambda(),
                power,
                depth: depth as u16,
                caustic,
                medium,
                sigma_t: sigma_t0,
            };
            let mut end = t_max;
            let mut event = None;
            let mut narrowed = wl.secondary_terminated();
            let mut walk_rng = SplitMix64::new(rng.next_u64());
            let t_maj = sample_t_maj(m, ray.o, ray.d, t_max, u, &mut walk_rng, &wl, |c, r| {
                end = c.t;
                let mp = &c.props;
                let sigma_maj = c.sigma_maj[0];
                let p_absorb = mp.sigma_a[0] / sigma_maj;
                let p_scatter = mp.sigma_s[0] / sigma_maj;
                let um = r.uniform();
                if um < p_absorb {
                    event = Some(None);
                    false
                } else if um < p_absorb + p_scatter {
                    if !mp.sigma_s.is_uniform() && !narrowed {
                        power = SampledSpectrum::new([4.0 * power[0], 0.0, 0.0, 0.0]);
                        narrowed = true;
                    }
                    power *= c.t_maj * mp.sigma_s / (c.t_maj[0] * mp.sigma_s[0]);
                    event = Some(Some((c.p, mp.phase)));
                    false
                } else {
                    let sigma_n = (c.sigma_maj - mp.sigma_a - mp.sigma_s).clamp_zero();
                    let pdf = c.t_maj[0] * sigma_n[0];
                    if pdf <= 0.0 {
                        event = Some(None);
                        return false;
                    }
                    power *= c.t_maj * sigma_n / pdf;
                    power.max_component() > 0.0
                }
            });
            if event.is_none() && power.max_component() > 0.0 {
                // It went through: the beam ends where the walk did.
                end = if hit.is_none() && bound.is_finite() {
                    bound
                } else {
                    t_max
                };
            }
            if media == MediaStore::Beams {
                if !end.is_finite() {
                    end = exit_distance(scene, &ray);
                }
                let sigma_s = m
                    .scattering_per_density(&wl)
                    .unwrap_or(SampledSpectrum::ZERO);
                if end > 0.0 && end.is_finite() && sigma_s.max_component() > 0.0 {
                    sink(Store::Beam { len: end, sigma_s }, beam);
                }
            }
            if narrowed {
                wl.terminate_secondary();
            }
            if !(power.max_component() > 0.0 && power.is_finite()) {
                return;
            }
            match event {
                Some(None) => return,
                Some(Some((p, phase))) => {
                    if media == MediaStore::Points {
                        sink(Store::Volume, Photon { p, power, ..beam });
                    }
                    depth += 1;
                    caustic = false;
                    if depth + 1 > max_depth {
                        return;
                    }
                    let ps = phase.sample_p(-ray.d, Vec2::from(rng.uniform2()));
                    if ps.pdf <= 0.0 {
                        return;
                    }
                    power *= ps.p / ps.pdf;
                    ray = Ray {
                        o: p,
                        d: ps.wi,
                        time: ray.time,
                    };
                    crossings = 0;
                    continue;
                }
                None => {
                    power *= t_maj / t_maj[0];
                    // A homogeneous medium's walk ends at its bound; a surface may lie
                    // beyond it after a (round-off) null collision.
                    if hit.is_none() && bound.is_finite() {
                        ray.o += ray.d * bound;
                        continue;
                    }
                }
            }
        }
        let Some(h) = hit else {
            return;
        };
        let si = &scene.interaction_at(&ray, &h);
        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let material = scene.materials[si.material as usize].resolve(&ctx);
        let alive = !wl.secondary_terminated();
        let bxdf = material.bxdf_for_path(&ctx, &mut wl);
        if alive && wl.secondary_terminated() {
            // A dispersive interface: the hero alone goes on, for all four.
            power = SampledSpectrum::new([4.0 * power[0], 0.0, 0.0, 0.0]);
        }
        let Some(bxdf) = &bxdf else {
            // A surface that only bounds media.
            let Some(next) = crate::integrator::through_interface(si, &ray, medium, &mut crossings)
            else {
                return;
            };
            (ray, medium) = next;
            continue;
        };
        crossings = 0;
        let (ns, dpdu) = material.shading_frame(&si.hit, || scene.differentials(si, ray.time));
        let bsdf = Bsdf::new(ns, dpdu, bxdf);
        if bsdf.flags().is_non_specular() && (depth > 0 || surface_direct) {
            sink(
                Store::Surface,
                Photon {
                    p: si.hit.p,
                    d: ray.d,
                    lambda: wl.lambda(),
                    power,
                    depth: depth as u16,
                    caustic,
                    medium: MediumId::VACUUM,
                    sigma_t: SampledSpectrum::ZERO,
                },
            );
        }
        depth += 1;
        caustic &= !bsdf.flags().is_diffuse();
        if depth + 1 > max_depth {
            return;
        }
        let wo = bsdf.render_to_local(si.wo);
        let uc = rng.uniform();
        let u = Vec2::from(rng.uniform2());
        let Some((bs, cos)) = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Importance)
        else {
            return;
        };
        let next = power * bs.f * (cos / bs.pdf);
        // Roulette on how much the bounce kept, so surviving photons keep their power.
        let q = (1.0 - next.max_component() / power.max_component()).max(0.0);
        if rng.uniform() < q {
            return;
        }
        power = next / (1.0 - q);
        if !(power.max_component() > 0.0 && power.is_finite()) {
            return;
        }
        medium = si.media.medium_towards(si.hit.n, bs.wi, medium);
        ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
            d: bs.wi,
            time: ray.time,
        };
    }
}

/// How far `ray` goes before it leaves a sphere around everything in the scene (where an
/// unbounded medium's beam is cut); 0 if it starts outside.
fn exit_distance(scene: &Scene, ray: &Ray) -> f32 {
    let (c, r) = crate::scene::info::world_bounds(scene).bounding_sphere();
    let oc = ray.o - c;
    let b = oc.dot(ray.d);
    let disc = b * b - (oc.length_squared() - r * r);
    if !(disc >= 0.0 && r.is_finite()) {
        return 0.0;
    }
    (-b + disc.sqrt()).max(0.0)
}
