//! The render driver: progressive passes of samples over image tiles, in parallel with
//! rayon. Each pixel's samples are taken and summed in sample-index order by exactly one
//! task, and every sample's random numbers depend only on (pixel, index, seed), so the
//! image is bit-identical for any thread count.

use crate::camera::{CameraRay, CameraSample};
use crate::film::{clamped_rgb, Film, Filter, FilterSampler, Pixel, SpectralBuckets};
use crate::integrator::{lightpath, path, photon, volpath, wavefront, RayCounter};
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
    /// What the photon passes did (the photon integrators only).
    pub photons: Option<crate::integrator::photon::sppm::PhotonStats>,
    /// The volumetric light maps' build seconds and bytes ("volmap" only).
    pub light_map: Option<(f64, usize)>,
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
    // volmap's seconds include building its maps.
    let start = Instant::now();
    match scene.settings.integrator {
        IntegratorKind::LightPath => return render_light_paths(scene, opts, progress, cancel),
        IntegratorKind::Sppm | IntegratorKind::PhotonMap => {
            // The builder admits only scenes whose lights emit photons.
            let (w, h) = scene.settings.image_size();
            return match photon::sppm::render(scene, opts, progress, cancel) {
                Ok((film, mut stats, photons)) => {
                    stats.photons = Some(photons);
                    (film, stats)
                }
                Err(_) => (Film::new(w, h), RenderStats::default()),
            };
        }
        IntegratorKind::VolMap => {
            scene.volmap.get_or_init(|| {
                crate::integrator::volmap::VolMaps::build(scene, scene.settings.volmap)
            });
        }
        _ => {}
    }
    let wf = scene
        .settings
        .wavefront
        .then(|| wavefront::Wavefront::new(scene))
        .flatten();
    // Pixels are addressed in full-image coordinates (so a crop renders exactly the
    // pixels of the full render); the film holds the pixel bounds only.
    let [bx, by, _, _] = scene.settings.pixel_bounds;
    let (w, h) = scene.settings.image_size();
    let spectral = scene.settings.spectral;
    let mut film = Film::with_spectral(w, h, spectral);
    let nb = spectral.map_or(0, |s| s.buckets as usize);
    let filter = FilterSampler::new(scene.settings.filter);
    // Mitsuba-style reconstruction (prism's Film "bool splat"): each sample lands
    // uniformly in its pixel and adds to every pixel its filter reaches.
    let splat = (scene.settings.splat && spectral.is_none()).then(|| Splat {
        filter: scene.settings.filter,
        margin: (scene.settings.filter.radius().max_element() - 0.5)
            .ceil()
            .max(0.0) as i64,
        origin: (bx, by),
    });
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx, ty)))
        .collect();
    let spp = opts.spp.max(1);
    let total = w as u64 * h as u64 * spp as u64;
    let done = AtomicU64::new(0);
    let rays = Mutex::new(RayCounter::default());
    let non_finite = AtomicU64::new(0);
    let mut stats = RenderStats::default();

    for (first, count) in Passes::new(spp) {
        let interrupted = AtomicBool::new(false);
        if let Some(sp) = &splat {
            let results: Vec<SplatTile> = tiles
                .par_iter()
                .map(|&(tx, ty)| {
                    if cancel.load(Ordering::Relaxed) {
                        interrupted.store(true, Ordering::Relaxed);
                        return SplatTile::default();
                    }
                    let (t, bad, counter) =
                        splat_tile(scene, sp, (tx, ty), (w, h), first, count, opts);
                    non_finite.fetch_add(bad, Ordering::Relaxed);
                    rays.lock().expect("ray counter").add(&counter);
                    let n = t.samples * count as u64;
                    let n = done.fetch_add(n, Ordering::Relaxed) + n;
                    progress.update(n, total);
                    t
                })
                .collect();
            // Tiles overlap by the filter's margin: added in tile order, so the sums do not
            // depend on the thread count.
            for t in &results {
                for (k, p) in t.pixels.iter().enumerate() {
                    let x = t.x0 + (k as i64 % t.width);
                    let y = t.y0 + (k as i64 / t.width);
                    if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                        continue;
                    }
                    let f = &mut film.pixels[(y as u32 * w + x as u32) as usize];
                    for c in 0..3 {
                        f.rgb_sum[c] += p.rgb_sum[c];
                    }
                    f.weight_sum += p.weight_sum;
                    f.samples += p.samples;
                }
            }
        } else {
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
                    if let Some(wf) = &wf {
                        // Every pixel's samples from `first`, in row order; the scene
                        // has no spectral film (the wavefront does not cover it).
                        bad = wavefront::render_tile(
                            scene,
                            wf,
                            &filter,
                            &mut sampler,
                            &mut px,
                            (x0, y0, x1),
                            (bx, by),
                            (first, count),
                            &mut counter,
                        );
                    } else {
                        let mut k = 0;
                        for y in y0..y1 {
                            for x in x0..x1 {
                                let pixel = &mut px[k];
                                let bk = k * nb..(k + 1) * nb;
                                k += 1;
                                for s in first..first + count {
                                    let (x, y) = (x + bx, y + by);
                                    let (l, lambda, weight) = camera_sample(
                                        scene,
                                        &filter,
                                        (x, y),
                                        s,
                                        &mut sampler,
                                        &mut counter,
                                    );
                                    let max_c = scene.settings.max_component;
                                    if l.is_finite() {
                                        // The exposure (shutter length times ISO / 100) is
                                        // the sensor's: pbrt-v4 applies it to the RGB
                                        // and not to the spectral buckets.
                                        let exposed = l * scene.settings.exposure;
                                        pixel.add(exposed, &lambda, weight, max_c);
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
        }
        if interrupted.load(Ordering::Relaxed) {
            stats.interrupted = true;
            break;
        }
        stats.spp_done = first + count;
        if opts
            .time_limit
            .is_some_and(|limit| start.elapsed() >= limit)
        {
            break;
        }
    }
    stats.samples = film.samples_taken();
    stats.light_map = scene.volmap.get().map(|m| (m.build_seconds, m.bytes));
    stats.rays = rays.into_inner().expect("ray counter").total();
    stats.non_finite = non_finite.into_inner();
    stats.seconds = start.elapsed().as_secs_f64();
    (film, stats)
}

/// Passes of growing size over the sample indices 0..spp (1, 2, 4, 8, 16, then 16 at a
/// time): early passes give a quick full image for --time and Ctrl-C, later ones keep the
/// per-pass overhead small.
struct Passes {
    first: u32,
    size: u32,
    spp: u32,
}

impl Passes {
    fn new(spp: u32) -> Self {
        Self {
            first: 0,
            size: 1,
            spp,
        }
    }
}

impl Iterator for Passes {
    /// A pass's first sample index and sample count.
    type Item = (u32, u32);

    fn next(&mut self) -> Option<(u32, u32)> {
        if self.first >= self.spp {
            return None;
        }
        let pass = (self.first, self.size.min(self.spp - self.first));
        self.first += pass.1;
        self.size = (self.size * 2).min(16);
        Some(pass)
    }
}

/// One camera sample of pixel `(x, y)` (full-image coordinates), its film position
/// chosen by pbrt-v4's filter importance sampling: radiance, wavelengths, filter weight.
#[inline(always)]
fn camera_sample(
    scene: &Scene,
    filter: &FilterSampler,
    (x, y): (u32, u32),
    s: u32,
    sampler: &mut Sampler,
    counter: &mut RayCounter,
) -> (SampledSpectrum, SampledWavelengths, f32) {
    let (p_film, weight) = film_position(filter, (x, y), s, sampler);
    let (l, lambda) = trace(scene, p_film, sampler, counter);
    (l, lambda, weight)
}

/// Starts the sampler on sample `s` of pixel `(x, y)` and places the sample on the film
/// by the filter's importance sampling: the film position and the filter weight.
#[inline(always)]
pub(crate) fn film_position(
    filter: &FilterSampler,
    (x, y): (u32, u32),
    s: u32,
    sampler: &mut Sampler,
) -> (Vec2, f32) {
    sampler.start_pixel_sample((x, y), s);
    let (offset, weight) = filter.sample(sampler.get_pixel_2d());
    (Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + offset, weight)
}

/// The camera ray through film position `p_film` (`None` where the lens blocks it) and
/// the sample's wavelengths, from the sampler's next dimensions (time, lens, wavelength).
#[inline(always)]
pub(crate) fn camera_ray(
    scene: &Scene,
    p_film: Vec2,
    sampler: &mut Sampler,
) -> (Option<CameraRay>, SampledWavelengths) {
    let time = sampler.get_1d();
    let p_lens = sampler.get_2d();
    let u_lambda = sampler.get_1d();
    let mut lambda = match &scene.settings.spectral {
        Some(sp) => sp.sample_wavelengths(u_lambda),
        None => SampledWavelengths::sample_visible(u_lambda),
    };
    let cs = CameraSample {
        p_film,
        p_lens,
        time,
    };
    let ray = scene.camera.sample_ray(&cs, &mut lambda);
    (ray, lambda)
}

/// The radiance a camera ray through film position `p_film` brings, times the camera's
/// ray weight and before the exposure, at the sample's wavelengths (the sampler is at
/// the sample's first dimension after the film position).
#[inline(always)]
fn trace(
    scene: &Scene,
    p_film: Vec2,
    sampler: &mut Sampler,
    counter: &mut RayCounter,
) -> (SampledSpectrum, SampledWavelengths) {
    let (ray, mut lambda) = camera_ray(scene, p_film, sampler);
    // A ray the lens blocks is a sample of zero.
    let l = match ray {
        Some(c) => {
            // Direct calls, so path::li stays inlinable.
            let l = match scene.settings.integrator {
                IntegratorKind::Path => path::li(scene, c.ray, &mut lambda, sampler, counter),
                IntegratorKind::VolPath => volpath::li(scene, c.ray, &mut lambda, sampler, counter),
                IntegratorKind::VolMap => {
                    let maps = scene
                        .volmap
                        .get()
                        .expect("the light maps are built before rendering");
                    crate::integrator::volmap::li(scene, maps, c.ray, &mut lambda, sampler, counter)
                }
                IntegratorKind::LightPath | IntegratorKind::Sppm | IntegratorKind::PhotonMap => {
                    unreachable!("rendered by their own drivers")
                }
            };
            l * c.weight
        }
        None => SampledSpectrum::splat(0.0),
    };
    (l, lambda)
}

/// Light tracing splats anywhere on the film, so the pixel samples (each starts one
/// light path) are split into this many bands of rows, each splatting into its own
/// image; the images are added in band order, so the result does not depend on the
/// thread count. (It bounds the parallelism of light tracing and costs this many extra
/// images of memory.)
const LIGHT_PATH_BANDS: u32 = 8;

/// `render` for the light tracer (`integrator::lightpath`): the film's pixels hold the
/// filter-weighted sums of the splats, and a weight of spp times the filter's integral,
/// pbrt-v4's splat normalisation.
fn render_light_paths(
    scene: &Scene,
    opts: &RenderOptions,
    progress: &dyn Progress,
    cancel: &AtomicBool,
) -> (Film, RenderStats) {
    let start = Instant::now();
    let [bx, by, _, _] = scene.settings.pixel_bounds;
    let (w, h) = scene.settings.image_size();
    let mut film = Film::new(w, h);
    let filter = scene.settings.filter;
    let radius = filter.radius();
    let integral = filter.integral() as f64;
    let spp = opts.spp.max(1);
    let total = w as u64 * h as u64 * spp as u64;
    let bands = LIGHT_PATH_BANDS.min(h.max(1));
    let done = AtomicU64::new(0);
    let mut stats = RenderStats::default();
    let mut rays = RayCounter::default();
    for (first, count) in Passes::new(spp) {
        let interrupted = AtomicBool::new(false);
        let results: Vec<(Vec<[f32; 3]>, u64, RayCounter)> = (0..bands)
            .into_par_iter()
            .map(|band| {
                let mut image = vec![[0.0f32; 3]; (w * h) as usize];
                let (mut bad, mut counter) = (0u64, RayCounter::default());
                let mut sampler = Sampler::new(scene.settings.sampler, spp, opts.seed);
                let (y0, y1) = (band * h / bands, (band + 1) * h / bands);
                let mut splat = |p: Vec2, l: SampledSpectrum, lambda: &SampledWavelengths| {
                    if !l.is_finite() {
                        bad += 1;
                        return;
                    }
                    let rgb = clamped_rgb(
                        l * scene.settings.exposure,
                        lambda,
                        scene.settings.max_component,
                    );
                    // The pixels whose centres lie within the filter's radius of p.
                    let p = p - Vec2::new(bx as f32, by as f32);
                    let lo = (p - radius - 0.5).ceil().max(Vec2::ZERO);
                    let hi = (p + radius - 0.5)
                        .floor()
                        .min(Vec2::new(w as f32 - 1.0, h as f32 - 1.0));
                    let mut y = lo.y;
                    while y <= hi.y {
                        let mut x = lo.x;
                        while x <= hi.x {
                            let wt = filter.eval(p - Vec2::new(x + 0.5, y + 0.5));
                            let px = &mut image[(y as u32 * w + x as u32) as usize];
                            for c in 0..3 {
                                px[c] += wt * rgb[c];
                            }
                            x += 1.0;
                        }
                        y += 1.0;
                    }
                };
                for y in y0..y1 {
                    if cancel.load(Ordering::Relaxed) {
                        interrupted.store(true, Ordering::Relaxed);
                        break;
                    }
                    for x in 0..w {
                        for s in first..first + count {
                            sampler.start_pixel_sample((x + bx, y + by), s);
                            let mut lambda = SampledWavelengths::sample_visible(sampler.get_1d());
                            lightpath::trace(
                                scene,
                                &mut lambda,
                                &mut sampler,
                                &mut counter,
                                &mut splat,
                            );
                        }
                    }
                    let n = w as u64 * count as u64;
                    progress.update(done.fetch_add(n, Ordering::Relaxed) + n, total);
                }
                (image, bad, counter)
            })
            .collect();
        if interrupted.load(Ordering::Relaxed) {
            // The pass is incomplete: the film keeps the passes before it.
            stats.interrupted = true;
            break;
        }
        for (image, bad, counter) in &results {
            for (f, v) in film.pixels.iter_mut().zip(image) {
                for c in 0..3 {
                    f.rgb_sum[c] += v[c] as f64;
                }
            }
            stats.non_finite += bad;
            rays.add(counter);
        }
        for f in &mut film.pixels {
            f.weight_sum += count as f64 * integral;
            f.samples += count;
        }
        stats.spp_done = first + count;
        if opts
            .time_limit
            .is_some_and(|limit| start.elapsed() >= limit)
        {
            break;
        }
    }
    stats.samples = film.samples_taken();
    stats.rays = rays.total();
    stats.seconds = start.elapsed().as_secs_f64();
    (film, stats)
}

/// The most pixels along an axis one sample splats to.
pub const MAX_SPLAT: usize = 32;

/// Splatting: the filter and how far (in pixels) a sample's contributions reach beyond
/// its own pixel.
struct Splat {
    filter: Filter,
    margin: i64,
    /// The pixel bounds' origin in the full image.
    origin: (u32, u32),
}

/// One tile's splatted sums over the tile and its margin.
#[derive(Default)]
struct SplatTile {
    /// Film coordinates of the buffer's first pixel (may be negative).
    x0: i64,
    y0: i64,
    width: i64,
    pixels: Vec<Pixel>,
    /// Pixels of the tile itself (for progress).
    samples: u64,
}

/// Samples `first..first + count` of every pixel of tile `(tx, ty)`, splatted.
fn splat_tile(
    scene: &Scene,
    sp: &Splat,
    (tx, ty): (u32, u32),
    (w, h): (u32, u32),
    first: u32,
    count: u32,
    opts: &RenderOptions,
) -> (SplatTile, u64, RayCounter) {
    let (x0, y0) = (tx * TILE, ty * TILE);
    let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
    let m = sp.margin;
    let (bx0, by0) = (x0 as i64 - m, y0 as i64 - m);
    let bw = (x1 - x0) as i64 + 2 * m;
    let bh = (y1 - y0) as i64 + 2 * m;
    let mut pixels = vec![Pixel::default(); (bw * bh) as usize];
    let mut sampler = Sampler::new(scene.settings.sampler, opts.spp.max(1), opts.seed);
    let mut counter = RayCounter::default();
    let mut bad = 0u64;
    let max_c = scene.settings.max_component;
    let r = sp.filter.radius();
    for y in y0..y1 {
        for x in x0..x1 {
            let (fx, fy) = (x + sp.origin.0, y + sp.origin.1);
            for s in first..first + count {
                sampler.start_pixel_sample((fx, fy), s);
                let u = sampler.get_pixel_2d();
                // Film coordinates of the sample within the pixel bounds' image.
                let p = Vec2::new(x as f32 + u.x, y as f32 + u.y);
                let (l, lambda) = trace(
                    scene,
                    p + Vec2::new(sp.origin.0 as f32, sp.origin.1 as f32),
                    &mut sampler,
                    &mut counter,
                );
                let rgb = if l.is_finite() {
                    Some(crate::film::clamped_rgb(
                        l * scene.settings.exposure,
                        &lambda,
                        max_c,
                    ))
                } else {
                    bad += 1;
                    None
                };
                let own = ((y as i64 - by0) * bw + (x as i64 - bx0)) as usize;
                pixels[own].samples += 1;
                let ix0 = ((p.x - r.x - 0.5).ceil() as i64).max(bx0);
                let ix1 = ((p.x + r.x - 0.5).floor() as i64).min(bx0 + bw - 1);
                let iy0 = ((p.y - r.y - 0.5).ceil() as i64).max(by0);
                let iy1 = ((p.y + r.y - 0.5).floor() as i64).min(by0 + bh - 1);
                // Every filter here is separable: its weights per column and per row (the
                // builder keeps splatting filters within MAX_SPLAT pixels).
                let mut wx = [0.0f32; MAX_SPLAT];
                let mut wy = [0.0f32; MAX_SPLAT];
                let nx = ((ix1 - ix0 + 1).max(0) as usize).min(MAX_SPLAT);
                let ny = ((iy1 - iy0 + 1).max(0) as usize).min(MAX_SPLAT);
                for (k, w) in wx.iter_mut().enumerate().take(nx) {
                    *w = sp.filter.eval_axis(0, (ix0 + k as i64) as f32 + 0.5 - p.x);
                }
                for (k, w) in wy.iter_mut().enumerate().take(ny) {
                    *w = sp.filter.eval_axis(1, (iy0 + k as i64) as f32 + 0.5 - p.y);
                }
                for (ky, &wyk) in wy.iter().enumerate().take(ny) {
                    let iy = iy0 + ky as i64;
                    for (kx, &wxk) in wx.iter().enumerate().take(nx) {
                        let ix = ix0 + kx as i64;
                        let wgt = wxk * wyk;
                        if wgt == 0.0 {
                            continue;
                        }
                        let px = &mut pixels[((iy - by0) * bw + (ix - bx0)) as usize];
                        if let Some(c) = rgb {
                            for k in 0..3 {
                                px.rgb_sum[k] += (c[k] * wgt) as f64;
                            }
                        }
                        px.weight_sum += wgt as f64;
                    }
                }
            }
        }
    }
    let t = SplatTile {
        x0: bx0,
        y0: by0,
        width: bw,
        pixels,
        samples: ((x1 - x0) * (y1 - y0)) as u64,
    };
    (t, bad, counter)
}

/// A tile's copy of the spectral film's bucket sums and weights (empty without one).
#[derive(Default)]
struct Buckets {
    sums: Vec<f64>,
    weights: Vec<f64>,
}
