//! Stochastic progressive photon mapping (Hachisuka and Jensen 2009; pbrt-v4's
//! `SPPMIntegrator`, PBR book 3rd ed. section 16.2), spectral and in media.
//!
//! Each iteration traces one camera path per pixel to its gather points
//! (`visible::camera_path`), then `photons_per_iteration` photons (`tracer`), indexes
//! the photons (`tree`) and gathers:
//!
//! - at a pixel's surface point, the photons within its radius r: each adds
//!   W(lambda) f(wo, wi; lambda) Phi to the pixel's flux, at the photon's own
//!   wavelength lambda (the BSDF built there at the four wavelengths of the photons
//!   that share a path, W the camera path's throughput), converted to linear sRGB by
//!   the colour matching functions. The
//!   radius then shrinks with the photons found, pbrt-v4's update with alpha = 2/3:
//!   N' = N + alpha M, r' = r sqrt(N' / (N + M)), tau' = (tau + Phi) r'^2 / r^2; the
//!   pixel's radiance is tau / (N_p pi r^2) for N_p photons emitted in all.
//! - along a pixel's stretches of medium, the beam radiance estimate (Jarosz et al.
//!   2008): every volume photon within the radius of the ray adds
//!   W(lambda) T(t; lambda) p(wo, wi) Phi / (pi r^2), T the transmittance to the
//!   photon's projection on the ray and p the phase function there. Each iteration's
//!   estimate is averaged with a radius that shrinks for all pixels alike,
//!   r_i^2 = r_1^2 prod_{k<i} (k + alpha) / (k + 1) (Knaus and Zwicker 2011's
//!   progressive schedule for a two-dimensional kernel).
//!
//! "photonmap" is the same estimator with one photon map: a single photon pass of
//! `photons` photons, gathered at a fixed radius by every camera sample.

use super::beams::{Beam, BeamMap};
use super::tracer::{lanes, trace, MediaStore, PhotonSources, Store};
use super::tree::PhotonTree;
use super::visible::{camera_path, CameraPath, ChainWeight, VisiblePoint};
use super::Photon;
use crate::film::{Film, FilterSampler};
use crate::integrator::RayCounter;
use crate::material::{Bsdf, TransportMode};
use crate::medium::MediumModel;
use crate::render::{Progress, RenderOptions, RenderStats};
use crate::sampling::rng::{hash, SplitMix64};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::spectrum::color::wavelength_to_linear_srgb;
use crate::spectrum::SampledSpectrum;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Photons traced by one task.
const PHOTON_CHUNK: u64 = 4096;

/// Radius reduction (Hachisuka and Jensen's alpha).
const ALPHA: f64 = 2.0 / 3.0;

/// How photons are traced and gathered (pbrt-v4's SPPM parameters, and prism's
/// "photonmap").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonSettings {
    /// Photons per iteration (SPPM) or in the one map (photonmap); 0 means one per
    /// pixel (pbrt-v4's default of -1).
    pub photons: u64,
    /// Initial gather radius, world units.
    pub radius: f32,
    /// Seed of the photons' random numbers (pbrt-v4's "seed").
    pub seed: u64,
    /// Progressive (SPPM): a photon pass per iteration, radii shrinking. Otherwise
    /// one photon map at a fixed radius, gathered by every camera sample.
    pub progressive: bool,
    /// Direct light at gather points from the photons too, instead of next-event
    /// estimation (prism's "bool directphotons": the photon map seen as it is).
    pub direct_photons: bool,
    /// The photon map's gather radius from the k nearest photon paths (at most
    /// `radius`); 0 for the fixed radius.
    pub nearest: u32,
    /// How camera rays gather light in media.
    pub volume: VolumeEstimator,
    /// The photon map's final gather: rays per camera sample from its gather point to
    /// the photons at the next diffuse surface (0: the photons at the gather point
    /// itself).
    pub final_gather: u32,
    /// With beams: how many of a pass's photon paths leave beams (the first ones, their
    /// beams' power scaled by `photons` over this); 0 for all of them. A beam brings
    /// light to many more camera rays than a photon does, so far fewer are needed, and
    /// the surfaces keep every path's photons.
    pub beam_paths: u64,
}

/// The estimate of in-scattered light along camera rays in media.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeEstimator {
    /// The beam radiance estimate over photons stored at scattering events (Jarosz et
    /// al. 2008), a 2D kernel of the gather radius around the ray.
    Points,
    /// Photon beams (`beams.rs`): the photons' stretches of medium, a 1D kernel.
    Beams,
}

impl Default for PhotonSettings {
    fn default() -> Self {
        Self {
            photons: 0,
            radius: 1.0,
            seed: 0,
            progressive: true,
            direct_photons: false,
            nearest: 0,
            volume: VolumeEstimator::Points,
            beam_paths: 0,
            final_gather: 0,
        }
    }
}

/// A pixel's running estimate.
#[derive(Clone, Copy, Debug, Default)]
struct PixelState {
    /// Sum of the camera paths' own light (linear sRGB, filter-weighted).
    ld: [f64; 3],
    /// Filter weights summed.
    weight: f64,
    /// Progressive surface flux (pbrt-v4's tau) and photon count N, radius r.
    tau: [f64; 3],
    n: f64,
    radius: f64,
    /// Sum over iterations of the volume estimate.
    vol: [f64; 3],
    iterations: u32,
    dropped: u64,
}

/// What the photon passes did, for the summary.
#[derive(Clone, Copy, Debug, Default)]
pub struct PhotonStats {
    pub photons_emitted: u64,
    pub surface_photons: u64,
    pub volume_photons: u64,
    /// Photon beams stored (with `VolumeEstimator::Beams`, instead of volume photons).
    pub beams: u64,
    /// The largest photon maps (bytes) one iteration held.
    pub map_bytes: usize,
    /// Camera samples whose gather point a dispersive interface hid.
    pub dispersive: u64,
    pub photon_seconds: f64,
}

/// Renders `scene` with its photon settings (`scene.settings.photon`); `opts.spp` is the
/// number of iterations (SPPM) or of camera samples per pixel (photonmap).
pub fn render(
    scene: &Scene,
    opts: &RenderOptions,
    progress: &dyn Progress,
    cancel: &AtomicBool,
) -> Result<(Film, RenderStats, PhotonStats), String> {
    let start = Instant::now();
    let settings = scene.settings.photon;
    let sources = PhotonSources::new(scene)?;
    let [bx, by, _, _] = scene.settings.pixel_bounds;
    let (w, h) = scene.settings.image_size();
    let n_pixels = w as usize * h as usize;
    let photons_per_pass = if settings.photons == 0 {
        n_pixels as u64
    } else {
        settings.photons
    };
    let iterations = opts.spp.max(1);
    let filter = FilterSampler::new(scene.settings.filter);
    let mut pixels = vec![
        PixelState {
            radius: settings.radius as f64,
            ..Default::default()
        };
        n_pixels
    ];
    let mut stats = RenderStats::default();
    let mut pstats = PhotonStats::default();
    let rays = std::sync::Mutex::new(RayCounter::default());
    let done = AtomicU64::new(0);
    // Work units for progress: each iteration is its pixels and its photons.
    let per_iter = n_pixels as u64
        + if settings.progressive {
            photons_per_pass
        } else {
            0
        };
    let total = iterations as u64 * per_iter
        + if settings.progressive {
            0
        } else {
            photons_per_pass
        };
    // The volume kernel's radius this iteration (SPPM's shrinks, the photon map's not).
    let mut vol_r = settings.radius as f64;
    let mut maps: Option<(PhotonTree, VolumeMap)> = None;
    let mut emitted_total = 0u64;

    for iter in 0..iterations {
        if cancel.load(Ordering::Relaxed) {
            stats.interrupted = true;
            break;
        }
        // The photon pass: every iteration for SPPM, once for the photon map.
        if settings.progressive || maps.is_none() {
            let t0 = Instant::now();
            let (surface, volume) = photon_pass(
                scene,
                &sources,
                hash(&[settings.seed, opts.seed]),
                iter,
                photons_per_pass,
                cancel,
                &|n| progress.update(done.fetch_add(n, Ordering::Relaxed) + n, total),
            );
            if cancel.load(Ordering::Relaxed) {
                stats.interrupted = true;
                break;
            }
            pstats.surface_photons += surface.len() as u64;
            let volume = match volume {
                Volume::Points(v) => {
                    pstats.volume_photons += v.len() as u64;
                    VolumeMap::Points(PhotonTree::build(v))
                }
                Volume::Beams(v) => {
                    pstats.beams += v.len() as u64;
                    let piece = (PIECE_RADII * vol_r) as f32;
                    VolumeMap::Beams(BeamMap::build(v, piece))
                }
            };
            let maps_now = (PhotonTree::build(surface), volume);
            pstats.map_bytes = pstats
                .map_bytes
                .max(maps_now.0.memory() + maps_now.1.memory());
            pstats.photon_seconds += t0.elapsed().as_secs_f64();
            emitted_total += photons_per_pass;
            maps = Some(maps_now);
        }
        let (smap, vmap) = maps.as_ref().expect("photon maps");
        let inv_photons = 1.0 / photons_per_pass as f64;
        let fixed_r = settings.radius as f64;

        // Camera paths and gathering, pixel rows in parallel; each pixel's state is
        // touched by one task only.
        let counter_sum: Vec<(RayCounter, u64)> = pixels
            .par_chunks_mut(w as usize)
            .enumerate()
            .map(|(row, states)| {
                let mut sampler = Sampler::new(scene.settings.sampler, iterations, opts.seed);
                let mut counter = RayCounter::default();
                let mut dispersive = 0u64;
                let mut near = Vec::new();
                let y = row as u32 + by;
                for (col, st) in states.iter_mut().enumerate() {
                    let x = col as u32 + bx;
                    let path =
                        camera_path(scene, &filter, (x, y), iter, &mut sampler, &mut counter);
                    dispersive += path.dispersive as u64;
                    let radius = if settings.progressive {
                        st.radius
                    } else {
                        fixed_r
                    };
                    let g = gather(
                        scene,
                        &path,
                        (smap, vmap),
                        (radius, vol_r),
                        &settings,
                        &mut near,
                    );
                    if !(path.finite && g.finite()) {
                        st.dropped += 1;
                        st.weight += path.filter_weight as f64;
                        st.iterations += 1;
                        continue;
                    }
                    for c in 0..3 {
                        st.ld[c] += path.ld[c] as f64;
                        st.vol[c] += g.vol[c] * inv_photons;
                    }
                    st.weight += path.filter_weight as f64;
                    st.iterations += 1;
                    if settings.progressive {
                        let m = g.m as f64;
                        if m > 0.0 {
                            let n_new = st.n + ALPHA * m;
                            let r_new = st.radius * (n_new / (st.n + m)).sqrt();
                            let k = (r_new / st.radius).powi(2);
                            for c in 0..3 {
                                st.tau[c] = (st.tau[c] + g.phi[c]) * k;
                            }
                            st.n = n_new;
                            st.radius = r_new;
                        }
                    } else {
                        // The photon map's density estimate, averaged over samples.
                        for c in 0..3 {
                            st.tau[c] += g.density[c] * inv_photons;
                        }
                    }
                }
                progress.update(
                    done.fetch_add(w as u64, Ordering::Relaxed) + w as u64,
                    total,
                );
                (counter, dispersive)
            })
            .collect();
        for (c, d) in &counter_sum {
            rays.lock().expect("ray counter").add(c);
            pstats.dispersive += d;
        }
        // Knaus and Zwicker's schedule, r_{i+1}^k = r_i^k (i + alpha) / (i + 1) for a
        // k-dimensional kernel.
        if settings.progressive {
            let shrink = (iter as f64 + 1.0 + ALPHA) / (iter as f64 + 2.0);
            vol_r *= match settings.volume {
                VolumeEstimator::Points => shrink.sqrt(),
                VolumeEstimator::Beams => shrink,
            };
        }
        stats.spp_done = iter + 1;
        if opts
            .time_limit
            .is_some_and(|limit| start.elapsed() >= limit)
        {
            break;
        }
    }
    pstats.photons_emitted = emitted_total;

    // The film: a camera path's throughput starts at its filter weight, so the photon
    // estimates, like the camera paths' own light, are sums over samples of weighted
    // values; the film divides them all by the summed weights.
    let mut film = Film::new(w, h);
    let exposure = scene.settings.exposure as f64;
    for (f, st) in film.pixels.iter_mut().zip(&pixels) {
        if st.iterations == 0 || st.weight <= 0.0 {
            continue;
        }
        let surface = if settings.progressive {
            // pbrt-v4's tau / (N_p pi r^2) is the average over iterations.
            let k = st.iterations as f64
                / (emitted_total as f64 * std::f64::consts::PI * st.radius * st.radius);
            st.tau.map(|t| t * k)
        } else {
            st.tau
        };
        for c in 0..3 {
            f.rgb_sum[c] = st.ld[c] + (surface[c] + st.vol[c]) * exposure;
        }
        f.weight_sum = st.weight;
        f.samples = st.iterations;
        stats.non_finite += st.dropped;
    }
    stats.samples = film.samples_taken();
    stats.rays = rays.into_inner().expect("ray counter").total();
    stats.seconds = start.elapsed().as_secs_f64();
    Ok((film, stats, pstats))
}

/// One pixel's gathered photons (linear sRGB, not yet divided by photon counts).
struct Gathered {
    /// SPPM: the camera point's surface flux and photons found (not divided by the
    /// kernel's area).
    phi: [f64; 3],
    m: u64,
    /// The volume estimate.
    vol: [f64; 3],
    /// The photon map: the surface estimate of the camera point and the final gather's
    /// points (divided by the kernels' areas).
    density: [f64; 3],
}

/// The photons a pass leaves in media, as the volume estimator wants them.
enum Volume {
    Points(Vec<Photon>),
    Beams(Vec<Beam>),
}

/// Their index.
enum VolumeMap {
    Points(PhotonTree),
    Beams(BeamMap),
}

impl VolumeMap {
    fn memory(&self) -> usize {
        match self {
            VolumeMap::Points(t) => t.memory(),
            VolumeMap::Beams(b) => b.memory(),
        }
    }
}

/// Beams are indexed in pieces of this many gather radii (`beams.rs`; of 1, 2, 4, 8 and
/// 16, 4 took least time on the volumetric caustic: shorter pieces deepen the tree,
/// longer ones let more of them pass the box test without crossing).
const PIECE_RADII: f64 = 4.0;

impl Gathered {
    fn finite(&self) -> bool {
        self.phi
            .iter()
            .chain(&self.vol)
            .chain(&self.density)
            .all(|v| v.is_finite())
    }
}

/// Gathers the surface photons within `radius` of the path's visible point (or within
/// the distance of the `settings.nearest`-th nearest, if smaller) and the volume photons
/// within `vol_radius` of its stretches of medium; `near` is scratch space.
fn gather(
    scene: &Scene,
    path: &CameraPath,
    (smap, vmap): (&PhotonTree, &VolumeMap),
    (radius, vol_radius): (f64, f64),
    settings: &PhotonSettings,
    near: &mut Vec<f32>,
) -> Gathered {
    let mut g = Gathered {
        phi: [0.0; 3],
        m: 0,
        vol: [0.0; 3],
        density: [0.0; 3],
    };
    let r = radius as f32;
    // SPPM keeps the camera point's flux for its radius update; the photon map takes
    // every point's density estimate at once.
    let (camera, density) = match &path.vp {
        Some(vp) if settings.progressive => (Some(vp), None),
        vp => (None, vp.as_ref()),
    };
    if let Some(vp) = camera {
        (g.phi, g.m, _) = surface_estimate(scene, vp, smap, r, settings.nearest, near);
    }
    for vp in density.into_iter().chain(&path.gathered) {
        let (phi, _, r2) = surface_estimate(scene, vp, smap, r, settings.nearest, near);
        for c in 0..3 {
            g.density[c] += phi[c] / (std::f64::consts::PI * r2);
        }
    }
    for seg in &path.segments {
        let Some(m) = scene.medium(seg.medium) else {
            continue;
        };
        // The media photons are gathered in have one phase function everywhere and at
        // every wavelength; their extinction per unit density at each photon's
        // wavelength came with the photon.
        let phase = m.properties(seg.o, &lanes([550.0; 4])).phase;
        let wo = -seg.d;
        let r = vol_radius as f32;
        let mut sum = [0.0f64; 3];
        let kernel = match vmap {
            VolumeMap::Points(tree) => {
                tree.for_each_near_segment(seg.o, seg.d, seg.len, r, |ph, t| {
                    if ph.depth as u32 > seg.budget || ph.medium != seg.medium {
                        return;
                    }
                    let tr = crate::medium::transmittance(ph.sigma_t, seg.depth.at(t));
                    let v = tr * ph.power * phase.p(wo, -ph.d);
                    add_photons(&mut sum, &seg.weight, ph, v);
                });
                std::f64::consts::PI * vol_radius * vol_radius
            }
            VolumeMap::Beams(map) => {
                map.for_each_crossing(seg.o, seg.d, seg.len, r, |beam, x| {
                    let ph = &beam.photon;
                    if ph.depth as u32 > seg.budget || ph.medium != seg.medium {
                        return;
                    }
                    let tr = crate::medium::transmittance(ph.sigma_t, seg.depth.at(x.t));
                    let sigma_s = beam.sigma_s * m.density_at(seg.o + seg.d * x.t);
                    let v = tr * sigma_s * ph.power * (phase.p(wo, -ph.d) * x.inv_sin);
                    add_photons(&mut sum, &seg.weight, ph, v);
                });
                2.0 * vol_radius
            }
        };
        for c in 0..3 {
            g.vol[c] += sum[c] / kernel;
        }
    }
    g
}

/// The photons at visible point `vp` within `radius` (or within the distance of the
/// `nearest`-th nearest, if smaller and `nearest` > 0): their flux (linear sRGB, not
/// divided by the kernel's area), how many, and the squared radius they were gathered
/// in. `near` is scratch space.
fn surface_estimate(
    scene: &Scene,
    vp: &VisiblePoint,
    smap: &PhotonTree,
    mut radius: f32,
    nearest: u32,
    near: &mut Vec<f32>,
) -> ([f64; 3], u64, f64) {
    let material = &scene.materials[vp.material as usize];
    let resolved = material.resolve(&vp.ctx);
    let eligible = |ph: &Photon| {
        (vp.min_depth..=vp.budget).contains(&(ph.depth as u32)) && (ph.caustic || !vp.caustic_only)
    };
    let mut phi = [0.0f64; 3];
    let mut m = 0u64;
    let mut r2 = (radius as f64).powi(2);
    let mut inside = f32::INFINITY;
    let k = nearest as usize;
    if k > 0 {
        near.clear();
        smap.for_each_in_ball(vp.p, radius, |ph| {
            if eligible(ph) {
                near.push((ph.p - vp.p).length_squared());
            }
        });
        if near.len() > k {
            let (_, kth, _) = near.select_nth_unstable_by(k - 1, f32::total_cmp);
            radius = kth.sqrt();
            r2 = (*kth as f64).max(1e-30);
            // The k - 1 photons strictly inside: E[(k - 1) / (pi r_k^2)] is the
            // density itself, where k / (pi r_k^2) overestimates it by k / (k - 1).
            inside = *kth;
        }
    }
    smap.for_each_in_ball(vp.p, radius, |ph: &Photon| {
        if (ph.p - vp.p).length_squared() >= inside || !eligible(ph) {
            return;
        }
        // The BSDF at the photons' own wavelengths, one evaluation for all four.
        let Some(bxdf) = resolved.bxdf(&vp.ctx, &lanes(ph.lambda)) else {
            return;
        };
        let bsdf = Bsdf::new(vp.ns, vp.dpdu, &bxdf);
        let f = bsdf.f(vp.wo, -ph.d, TransportMode::Radiance);
        m += 1;
        add_photons(&mut phi, &vp.weight, ph, f * ph.power);
    });
    (phi, m, r2)
}

/// Adds the four photons' values `v` (at their wavelengths, before the camera path's
/// throughput) to `sum` as linear sRGB.
#[inline]
fn add_photons(sum: &mut [f64; 3], weight: &ChainWeight, ph: &Photon, v: SampledSpectrum) {
    for k in 0..4 {
        let x = v[k] * weight.at(ph.lambda[k]);
        if x != 0.0 {
            let rgb = wavelength_to_linear_srgb(ph.lambda[k]);
            for c in 0..3 {
                sum[c] += (x * rgb[c]) as f64;
            }
        }
    }
}

/// Traces `count` photons of iteration `iter` in parallel chunks, each photon's
/// random numbers from (seed, iteration, index) alone: the surface and volume photons,
/// in photon order whatever the thread count.
fn photon_pass(
    scene: &Scene,
    sources: &PhotonSources,
    seed: u64,
    iter: u32,
    count: u64,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<Photon>, Volume) {
    let max_depth = scene.settings.max_depth;
    // Direct photons count at gather points where they bring the direct light, and at
    // the final gather's points.
    let direct = scene.settings.photon.direct_photons || scene.settings.photon.final_gather > 0;
    let want_beams = scene.settings.photon.volume == VolumeEstimator::Beams;
    let beam_paths = match scene.settings.photon.beam_paths {
        0 => count,
        n => n.min(count),
    };
    let beam_scale = (count as f64 / beam_paths as f64) as f32;
    let chunks: Vec<(Vec<Photon>, Vec<Photon>, Vec<Beam>)> = (0..count.div_ceil(PHOTON_CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut surface = Vec::new();
            let mut volume = Vec::new();
            let mut beams = Vec::new();
            if cancel.load(Ordering::Relaxed) {
                return (surface, volume, beams);
            }
            let (lo, hi) = (c * PHOTON_CHUNK, ((c + 1) * PHOTON_CHUNK).min(count));
            for i in lo..hi {
                let mut rng = SplitMix64::new(hash(&[seed, iter as u64, i]));
                let Some(e) = sources.emit(scene, &mut rng) else {
                    continue;
                };
                let media = if !want_beams {
                    MediaStore::Points
                } else if i < beam_paths {
                    MediaStore::Beams
                } else {
                    MediaStore::Nothing
                };
                trace(
                    scene,
                    &e,
                    &mut rng,
                    max_depth,
                    direct,
                    media,
                    |store, ph| match store {
                        Store::Surface => surface.push(ph),
                        Store::Volume => volume.push(ph),
                        Store::Beam { len, sigma_s } => beams.push(Beam {
                            photon: Photon {
                                power: ph.power * beam_scale,
                                ..ph
                            },
                            sigma_s,
                            len,
                        }),
                    },
                );
            }
            progress(hi - lo);
            (surface, volume, beams)
        })
        .collect();
    let (ns, nv, nb) = chunks.iter().fold((0, 0, 0), |(a, b, c), (s, v, bm)| {
        (a + s.len(), b + v.len(), c + bm.len())
    });
    let mut surface = Vec::with_capacity(ns);
    let mut volume = Vec::with_capacity(nv);
    let mut beams = Vec::with_capacity(nb);
    for (s, v, b) in chunks {
        surface.extend(s);
        volume.extend(v);
        beams.extend(b);
    }
    let volume = if want_beams {
        Volume::Beams(beams)
    } else {
        Volume::Points(volume)
    };
    (surface, volume)
}
