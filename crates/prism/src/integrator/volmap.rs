//! The volumetric light map (`Integrator "volmap"`, a prism extension): in-scattered
//! light precomputed on a grid over each medium, then marched along camera rays.
//!
//! **The map.** Each medium gets a grid over its box (a density grid's own box, or the
//! scene's for a homogeneous medium), `resolution` cells along the box's longest side,
//! with a vertex at each cell's centre. For each light at a point or a direction (point, spot and distant
//! lights), each vertex keeps what the light's radiance loses on its way there: whether
//! an opaque surface blocks it (1 or 0), and the optical depth of every medium the
//! shadow ray crosses, as the integral of that medium's density (homogeneous: the
//! distance; grids: the midpoint rule, four jittered steps per majorant cell,
//! `medium::density_steps`). The media admitted have extinction density times a
//! spectrum sigma_t0 (`Medium::extinction_per_density`), so the transmittance at any
//! wavelength is exp(-sum of sigma_t0 D) from these few numbers: the map is exact in
//! wavelength, with no spectral bins. The light's own radiance at a point (its intensity
//! over r^2, a spot's falloff) is evaluated exactly where it is needed; only the
//! visibility and the optical depths are interpolated (trilinearly).
//!
//! **The march.** A camera ray's stretch of medium is cut into steps of `stepsize`
//! (default half a grid cell), each evaluated at one point offset by the same jitter,
//! drawn from the sampler (so it is stratified over the pixel's samples: no banding): the
//! transmittance back to the camera T (the density integrated by the same steps), and
//! there sigma_s(x) times, for each light, its radiance times the map's transmittance
//! times the phase function towards it, plus the medium's emission sigma_a Le, each times
//! T and the step. The ray goes on through interfaces and specular bounces (up to
//! `maxdepth`); at a non-specular surface it takes the direct light by next-event
//! estimation with traced shadow rays (volpath's `sample_ld`) and ends. This is single
//! scattering: light that scattered more than once in a medium, and indirect light at
//! surfaces, are not included.

use crate::geometry::ray::offset_ray_origin;
use crate::geometry::{Bounds3, Ray};
use crate::integrator::volpath::{medium_at, sample_ld, walk_shadow_ray, Scatter};
use crate::integrator::RayCounter;
use crate::light::Light;
use crate::material::{Bsdf, MaterialEvalContext, TransportMode};
use crate::medium::{Medium, MediumId, MediumModel};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// Grid vertices along the longest side of a medium's box, by default.
pub const DEFAULT_RESOLUTION: u32 = 64;

/// Most steps a ray's stretch of medium is cut into.
const MAX_STEPS: u32 = 1 << 16;

/// The volmap integrator's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolMapSettings {
    /// Grid vertices along the longest side of each medium's box.
    pub resolution: u32,
    /// The march's step, world units; 0 for half a grid cell.
    pub step: f32,
}

impl Default for VolMapSettings {
    fn default() -> Self {
        Self {
            resolution: DEFAULT_RESOLUTION,
            step: 0.0,
        }
    }
}

/// Where a mapped light's radiance comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    Point(Vec3),
    /// Unit direction towards the light, and a distance beyond the scene.
    Direction(Vec3, f32),
}

/// The lights the map covers: at a fixed point or direction.
fn source(light: &Light) -> Option<Source> {
    match light {
        Light::Point(l) => Some(Source::Point(l.p)),
        Light::Spot(l) => Some(Source::Point(l.p)),
        Light::Distant(l) => Some(Source::Direction(l.w, 2.0 * l.scene_radius)),
        _ => None,
    }
}

/// One medium's grid.
#[derive(Clone, Debug)]
struct MediumGrid {
    /// The box's low corner; the vertices are the centres of `res` cells per axis.
    lo: Vec3,
    /// Cell size per axis.
    cell: Vec3,
    res: [usize; 3],
    /// Values per vertex: the visibility, then each of the scene's media's optical depth.
    stride: usize,
    /// Per light of the scene: the vertex values, for the lights the map covers.
    lights: Vec<Option<Vec<f32>>>,
}

impl MediumGrid {
    /// The eight vertices around `p` (clamped to the grid) and their trilinear weights,
    /// as offsets into a light's values.
    fn corners(&self, p: Vec3) -> [(usize, f32); 8] {
        let g = ((p - self.lo) / self.cell - 0.5).max(Vec3::ZERO);
        let mut i = [0usize; 3];
        let mut f = [0.0f32; 3];
        for a in 0..3 {
            // res >= 2 on every axis.
            let x = g[a].min((self.res[a] - 1) as f32);
            i[a] = (x as usize).min(self.res[a] - 2);
            f[a] = x - i[a] as f32;
        }
        std::array::from_fn(|corner| {
            let d = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
            let w = (0..3).fold(1.0, |w, a| w * if d[a] == 1 { f[a] } else { 1.0 - f[a] });
            let (x, y, z) = (i[0] + d[0], i[1] + d[1], i[2] + d[2]);
            (((z * self.res[1] + y) * self.res[0] + x) * self.stride, w)
        })
    }

    /// A light's values interpolated at `corners` into `out`.
    fn interpolate(&self, light: &[f32], corners: &[(usize, f32); 8], out: &mut [f32]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for &(v, w) in corners {
            for (o, val) in out.iter_mut().zip(&light[v..v + self.stride]) {
                *o += w * val;
            }
        }
    }
}

/// The maps of a scene: one grid per medium.
#[derive(Clone, Debug)]
pub struct VolMaps {
    grids: Vec<Option<MediumGrid>>,
    settings: VolMapSettings,
    pub build_seconds: f64,
    pub bytes: usize,
}

/// The box a medium's grid covers.
fn region(scene: &Scene, m: &Medium) -> Bounds3 {
    let world = crate::scene::info::world_bounds(scene);
    match m {
        Medium::Density(d) => d.world_bounds(),
        _ => world,
    }
}

impl VolMaps {
    /// Builds the maps of every medium for every light they cover, in parallel.
    pub fn build(scene: &Scene, settings: VolMapSettings) -> Self {
        let start = std::time::Instant::now();
        let n_media = scene.media.len();
        let stride = 1 + n_media;
        let mut bytes = 0;
        let grids = (0..n_media)
            .map(|mi| {
                let b = region(scene, &scene.media[mi]);
                if b.is_empty() || !b.diagonal().is_finite() {
                    return None;
                }
                let d = b.diagonal().max(Vec3::splat(1e-6));
                let cell_len = d.max_element() / settings.resolution.max(2) as f32;
                let res = [0, 1, 2].map(|a| ((d[a] / cell_len).ceil() as usize).max(2));
                let cell = Vec3::new(
                    d.x / res[0] as f32,
                    d.y / res[1] as f32,
                    d.z / res[2] as f32,
                );
                let medium = MediumId::from_index(mi);
                let vertices = res[0] * res[1] * res[2];
                let lights = scene
                    .lights
                    .iter()
                    .map(|light| {
                        let src = source(light)?;
                        let mut values = vec![0.0f32; vertices * stride];
                        values
                            .par_chunks_mut(stride)
                            .enumerate()
                            .for_each(|(v, out)| {
                                let (x, y, z) =
                                    (v % res[0], (v / res[0]) % res[1], v / (res[0] * res[1]));
                                let p =
                                    b.min + cell * (Vec3::new(x as f32, y as f32, z as f32) + 0.5);
                                shadow_depths(scene, p, src, medium, out);
                            });
                        Some(values)
                    })
                    .collect::<Vec<_>>();
                bytes += lights.iter().flatten().map(|v| v.len() * 4).sum::<usize>();
                Some(MediumGrid {
                    lo: b.min,
                    cell,
                    res,
                    stride,
                    lights,
                })
            })
            .collect();
        Self {
            grids,
            settings,
            build_seconds: start.elapsed().as_secs_f64(),
            bytes,
        }
    }
}

/// The visibility and each medium's optical depth along the shadow ray from `p` (in
/// medium `medium`) to `src`, into `out` (visibility first).
fn shadow_depths(scene: &Scene, p: Vec3, src: Source, medium: MediumId, out: &mut [f32]) {
    out.iter_mut().for_each(|v| *v = 0.0);
    let lambda = SampledWavelengths::from_parts([550.0; 4], [1.0; 4]);
    let target = match src {
        Source::Point(q) => q,
        Source::Direction(w, far) => p + w * far,
    };
    let mut rays = RayCounter::default();
    let visible = walk_shadow_ray(
        scene,
        (p, p),
        (target, target),
        medium,
        0.0,
        &mut rays,
        |s| {
            // The medium of a stretch is the one on the side of the surface it ends at (a
            // vertex's own medium is only assumed until the first surface that bounds media
            // says otherwise: vertices of a box around a medium may lie outside it).
            if let Some(i) = s.arriving.unwrap_or(s.medium).index() {
                out[1 + i] += density_integral(&scene.media[i], &s.ray, s.t_max, &lambda);
            }
            true
        },
    );
    out[0] = if visible.is_some() { 1.0 } else { 0.0 };
}

/// The integral of `m`'s density along `ray` up to `t` (midpoint rule for grids).
fn density_integral(m: &Medium, ray: &Ray, t: f32, lambda: &SampledWavelengths) -> f32 {
    if m.uniform_extinction(lambda).is_some() {
        return t;
    }
    let mut d = 0.0;
    crate::medium::density_steps(m, ray, t, 0.5, lambda, |t0, t1, _, density| {
        d += density * (t1 - t0);
    });
    d
}

/// The radiance a camera ray brings by the map (see the module documentation), at the
/// sample's wavelengths.
pub fn li(
    scene: &Scene,
    maps: &VolMaps,
    mut ray: Ray,
    lambda: &mut SampledWavelengths,
    sampler: &mut Sampler,
    rays: &mut RayCounter,
) -> SampledSpectrum {
    let max_depth = scene.settings.max_depth;
    let mut l = SampledSpectrum::ZERO;
    let mut beta = SampledSpectrum::ONE;
    let mut medium = scene.camera_medium;
    let mut depth = 0u32;
    let mut crossings = 0u32;
    let mut slot = None;
    // The scene's media's extinction per unit density at the sample's wavelengths.
    let sigma_t0: Vec<SampledSpectrum> = scene
        .media
        .iter()
        .map(|m| {
            m.extinction_per_density(lambda)
                .unwrap_or(SampledSpectrum::ZERO)
        })
        .collect();
    let mut values = vec![0.0f32; 1 + scene.media.len()];
    loop {
        rays.camera_or_bounce += 1;
        let hit = scene.intersect(&ray, f32::INFINITY);
        let t_hit = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
        if let (Some(m), Some(mi)) = (medium_at(scene, medium, lambda, &mut slot), medium.index()) {
            let before = beta;
            l += before
                * march(
                    scene,
                    maps,
                    m,
                    mi,
                    &ray,
                    t_hit,
                    &sigma_t0,
                    lambda,
                    sampler,
                    &mut values,
                    &mut beta,
                );
            if beta.is_zero() || !beta.is_finite() {
                break;
            }
        }
        let Some(si) = &hit else {
            for &i in &scene.infinite_lights {
                l += beta * scene.lights[i as usize].le(ray.d, lambda);
            }
            break;
        };
        if let Some(li) = si.area_light {
            let light = &scene.lights[li as usize];
            l += beta * light.area_radiance(si.hit.p, || si.hit.uv, si.hit.n, si.wo, lambda);
        }
        let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
        let material = scene.materials[si.material as usize].resolve(&ctx);
        let Some(bxdf) = &material.bxdf_for_path(&ctx, lambda) else {
            // A surface that only bounds media.
            let Some(next) = crate::integrator::through_interface(si, &ray, medium, &mut crossings)
            else {
                break;
            };
            (ray, medium) = next;
            continue;
        };
        crossings = 0;
        if depth >= max_depth {
            break;
        }
        depth += 1;
        let (ns, dpdu) = material.shading_frame(&si.hit, || scene.differentials(si, ray.time));
        let bsdf = Bsdf::new(ns, dpdu, bxdf);
        let flags = bsdf.flags();
        let wo = bsdf.render_to_local(si.wo);
        if flags.is_non_specular() {
            // Direct light with traced shadow rays, and the path ends.
            let current = medium_at(scene, medium, lambda, &mut slot).cloned();
            let scatter = Scatter::Surface {
                si,
                bsdf: &bsdf,
                wo,
                flags,
            };
            l += sample_ld(
                scene,
                &scatter,
                (medium, current.as_ref()),
                ray.time,
                beta,
                SampledSpectrum::ONE,
                true,
                (false, false),
                lambda,
                sampler,
                rays,
            );
            break;
        }
        let uc = sampler.get_1d();
        let u = sampler.get_2d();
        let Some((bs, cos)) = bsdf.sample_f_with_local_wo(wo, uc, u, TransportMode::Radiance)
        else {
            break;
        };
        beta *= bs.f * (cos / bs.pdf);
        medium = si.media.medium_towards(si.hit.n, bs.wi, medium);
        ray = Ray {
            o: offset_ray_origin(si.hit.p, si.hit.n, bs.wi),
            d: bs.wi,
            time: ray.time,
        };
        if beta.is_zero() || !beta.is_finite() {
            break;
        }
    }
    l
}

/// The single-scattered light and emission along `ray`'s stretch of medium `m` (index
/// `mi`) up to `t_hit`, towards the ray's origin; `beta` takes the stretch's
/// transmittance.
#[allow(clippy::too_many_arguments)]
fn march(
    scene: &Scene,
    maps: &VolMaps,
    m: &Medium,
    mi: usize,
    ray: &Ray,
    t_hit: f32,
    sigma_t0: &[SampledSpectrum],
    lambda: &SampledWavelengths,
    sampler: &mut Sampler,
    values: &mut [f32],
    beta: &mut SampledSpectrum,
) -> SampledSpectrum {
    let Some(grid) = &maps.grids[mi] else {
        return SampledSpectrum::ZERO;
    };
    let Some(sigma_s0) = m.scattering_per_density(lambda) else {
        return SampledSpectrum::ZERO;
    };
    let st = sigma_t0[mi];
    // An unbounded stretch ends where the grid does.
    let len = if t_hit.is_finite() {
        t_hit
    } else {
        exit_distance(grid, ray)
    };
    let jitter = sampler.get_1d();
    if !(len > 0.0) {
        return SampledSpectrum::ZERO;
    }
    let step = if maps.settings.step > 0.0 {
        maps.settings.step
    } else {
        0.5 * grid.cell.min_element()
    };
    let n = ((len / step).ceil() as u32).clamp(1, MAX_STEPS);
    let h = len / n as f32;
    let homogeneous = m.uniform_extinction(lambda).is_some();
    let emissive = m.is_emissive();
    // The media admitted have one phase function throughout, and sigma_s is the density
    // times `sigma_s0`: only emission needs the medium's properties at each step.
    let phase = m.properties(ray.o, lambda).phase;
    let wo = -ray.d;
    let mut acc = 0.0f32;
    let mut l = SampledSpectrum::ZERO;
    for k in 0..n {
        let t = (k as f32 + jitter) * h;
        let x = ray.o + ray.d * t;
        let density = if homogeneous { 1.0 } else { m.density_at(x) };
        if density > 0.0 {
            let tr = crate::medium::transmittance(st, acc + density * jitter * h);
            let mut inscatter = SampledSpectrum::ZERO;
            let mut corners = None;
            for (i, light) in scene.lights.iter().enumerate() {
                let Some(map) = &grid.lights[i] else {
                    continue;
                };
                let Some(ls) = light.sample_li(
                    &scene.shapes,
                    x,
                    Vec3::ZERO,
                    Vec2::splat(0.5),
                    lambda,
                    true,
                    ray.time,
                ) else {
                    continue;
                };
                if ls.l.is_zero() {
                    continue;
                }
                // One set of trilinear weights for all the lights at this point.
                let corners = corners.get_or_insert_with(|| grid.corners(x));
                grid.interpolate(map, corners, values);
                let mut depth = SampledSpectrum::ZERO;
                for (j, d) in values[1..].iter().enumerate() {
                    depth += sigma_t0[j] * *d;
                }
                let t_light = crate::medium::transmittance(depth, 1.0) * values[0];
                inscatter += ls.l * t_light * phase.p(wo, ls.wi);
            }
            let mut src = sigma_s0 * density * inscatter;
            if emissive {
                let mp = m.properties(x, lambda);
                src += mp.sigma_a * mp.le;
            }
            l += tr * src * h;
        }
        acc += density * h;
    }
    *beta *= crate::medium::transmittance(st, acc);
    l
}

/// Where `ray` leaves the grid's box (0 if it misses it).
fn exit_distance(grid: &MediumGrid, ray: &Ray) -> f32 {
    let hi =
        grid.lo + grid.cell * Vec3::new(grid.res[0] as f32, grid.res[1] as f32, grid.res[2] as f32);
    let inv = ray.d.recip();
    let t0 = (grid.lo - ray.o) * inv;
    let t1 = (hi - ray.o) * inv;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element();
    if far > near {
        far
    } else {
        0.0
    }
}
