//! The render driver: progressive passes of samples over image tiles, in parallel with
//! rayon. Each pixel's samples are taken and summed in sample-index order by exactly one
//! task, and every sample's random numbers depend only on (pixel, index, seed), so the
//! image is bit-identical for any thread count.

use crate::camera::CameraSample;
use crate::film::{Film, FilterSampler, Pixel, SpectralBuckets};
use crate::integrator::{path, volpath, RayCounter};
use crate::sampling::Sampler;
use crate::scene::{IntegratorKind, Scene};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::Vec2;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const TILE: u32 = 16;

/// How long and how much to render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub spp: u32,
    pub seed: u64,
    /// Stop at the end of the pass during which this much time has passed.
    pub time_limit: Option<Duration>,
}

/// What a render did.
#[derive(Clone, Debug, Default)]
pub struct RenderStats {
    pub samples: u64,
    pub rays: u64,
    pub non_finite: u64,
    pub seconds: f64,
    /// Samples per pixel completed by every pixel.
    pub spp_done: u32,
    pub interrupted: bool,
}

/// Progress reports: samples done so far out of the total planned.
pub trait Progress: Sync {
    fn update(&self, done: u64, total: u64);
}

impl<F: Fn(u64, u64) + Sync> Progress for F {
    fn update(&self, done: u64, total: u64) {
        self(done, total)
    }
}

/// Renders `scene`. `cancel` (Ctrl-C) stops at the next tile; the film then holds the
/// samples taken (each pixel normalised by its own weight).
pub fn render(
    scene: &Scene,
    opts: &RenderOptions,
    progress: &dyn Progress,
    cancel: &AtomicBool,
) -> (Film, RenderStats) {
    let start = Instant::now();
    // Pixels are addressed in full-image coordinates (so a crop renders exactly the
    // pixels of the full render); the film holds the pixel bounds only.
    let [bx, by, _, _] = scene.settings.pixel_bounds;
    let (w, h) = scene.settings.image_size();
    let spectral = scene.settings.spectral;
    let mut film = Film::with_spectral(w, h, spectral);
    let nb = spectral.map_or(0, |s| s.buckets as usize);
    let filter = FilterSampler::new(scene.settings.filter);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx, ty)))
        .collect();
    let spp = opts.spp.max(1);
    let total = w as u64 * h as u64 * spp as u64;
    let done = AtomicU64::new(0);
    let rays = Mutex::new(RayCounter::default());
    let non_finite = AtomicU64::new(0);
    let mut stats = RenderStats::default();

    // Passes of growing size: early passes give a quick full image for --time and Ctrl-C,
    // later ones keep the per-pass overhead small.
    let mut first = 0u32;
    let mut pass = 1u32;
    while first < spp {
        let count = pass.min(spp - first);
        let interrupted = AtomicBool::new(false);
        let results: Vec<((u32, u32), Vec<Pixel>, Buckets)> = tiles
            .par_iter()
            .map(|&(tx, ty)| {
                let x0 = tx * TILE;
                let y0 = ty * TILE;
                let x1 = (x0 + TILE).min(w);
                let y1 = (y0 + TILE).min(h);
                let mut px = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
                let mut buckets = Buckets::default();
                for y in y0..y1 {
                    for x in x0..x1 {
                        let i = (y * w + x) as usize;
                        px.push(film.pixels[i]);
                        if let Some(sb) = &film.spectral {
                            buckets
                                .sums
                                .extend_from_slice(&sb.sums[i * nb..(i + 1) * nb]);
                            buckets
                                .weights
                                .extend_from_slice(&sb.weights[i * nb..(i + 1) * nb]);
                        }
                    }
                }
                if cancel.load(Ordering::Relaxed) {
                    interrupted.store(true, Ordering::Relaxed);
                    return ((tx, ty), px, buckets);
                }
                let mut sampler = Sampler::new(scene.settings.sampler, spp, opts.seed);
                let mut counter = RayCounter::default();
                let mut bad = 0u64;
                let mut k = 0;
                for y in y0..y1 {
                    for x in x0..x1 {
                        let pixel = &mut px[k];
                        let bk = k * nb..(k + 1) * nb;
                        k += 1;
                        for s in first..first + count {
                            let (x, y) = (x + bx, y + by);
                            sampler.start_pixel_sample((x, y), s);
                            let (offset, weight) = filter.sample(sampler.get_pixel_2d());
                            let p_film = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + offset;
                            let time = sampler.get_1d();
                            let p_lens = sampler.get_2d();
                            let u_lambda = sampler.get_1d();
                            let mut lambda = match &spectral {
                                Some(sp) => sp.sample_wavelengths(u_lambda),
                                None => SampledWavelengths::sample_visible(u_lambda),
                            };
                            let cs = CameraSample {
                                p_film,
                                p_lens,
                                time,
                            };
                            // A ray the lens blocks is a sample of zero.
                            let l = match scene.camera.sample_ray(&cs, &mut lambda) {
                                Some(c) => {
                                    // Direct calls, so path::li stays inlinable.
                                    let l = match scene.settings.integrator {
                                        IntegratorKind::Path => path::li(
                                            scene,
                                            c.ray,
                                            &mut lambda,
                                            &mut sampler,
                                            &mut counter,
                                        ),
                                        IntegratorKind::VolPath => volpath::li(
                                            scene,
                                            c.ray,
                                            &mut lambda,
                                            &mut sampler,
                                            &mut counter,
                                        ),
                                    };
                                    l * (c.weight * scene.settings.exposure)
                                }
                                None => SampledSpectrum::splat(0.0),
                            };
                            let max_c = scene.settings.max_component;
                            if l.is_finite() {
                                pixel.add(l, &lambda, weight, max_c);
                                if let Some(sp) = &spectral {
                                    SpectralBuckets::add(
                                        sp,
                                        &mut buckets.sums[bk.clone()],
                                        &mut buckets.weights[bk.clone()],
                                        l,
                                        &lambda,
                                        weight,
                                        max_c,
                                    );
                                }
                            } else {
                                bad += 1;
                                pixel.add_dropped(weight);
                                if let Some(sp) = &spectral {
                                    SpectralBuckets::add_dropped(
                                        sp,
                                        &mut buckets.weights[bk.clone()],
                                        &lambda,
                                        weight,
                                    );
                                }
                            }
                        }
                    }
                }
                non_finite.fetch_add(bad, Ordering::Relaxed);
                rays.lock().expect("ray counter").add(&counter);
                let n = done.fetch_add(px.len() as u64 * count as u64, Ordering::Relaxed)
                    + px.len() as u64 * count as u64;
                progress.update(n, total);
                ((tx, ty), px, buckets)
            })
            .collect();
        for ((tx, ty), px, buckets) in results {
            let x0 = tx * TILE;
            let y0 = ty * TILE;
            let x1 = (x0 + TILE).min(w);
            let mut k = 0;
            for y in y0..(y0 + TILE).min(h) {
                for x in x0..x1 {
                    let i = (y * w + x) as usize;
                    film.pixels[i] = px[k];
                    if let Some(sb) = &mut film.spectral {
                        sb.sums[i * nb..(i + 1) * nb]
                            .copy_from_slice(&buckets.sums[k * nb..(k + 1) * nb]);
                        sb.weights[i * nb..(i + 1) * nb]
                            .copy_from_slice(&buckets.weights[k * nb..(k + 1) * nb]);
                    }
                    k += 1;
                }
            }
        }
        if interrupted.load(Ordering::Relaxed) {
            stats.interrupted = true;
            break;
        }
        first += count;
        stats.spp_done = first;
        pass = (pass * 2).min(16);
        if let Some(limit) = opts.time_limit {
            if start.elapsed() >= limit {
                break;
            }
        }
    }
    stats.samples = film.samples_taken();
    stats.rays = rays.into_inner().expect("ray counter").total();
    stats.non_finite = non_finite.into_inner();
    stats.seconds = start.elapsed().as_secs_f64();
    (film, stats)
}

/// A tile's copy of the spectral film's bucket sums and weights (empty without one).
#[derive(Default)]
struct Buckets {
    sums: Vec<f64>,
    weights: Vec<f64>,
}
