//! The path tracer ([`path`](super::path)) advanced several paths at a time, a step
//! (one vertex) each per round: the layout that lets a step be computed for all of them
//! at once (SIMD across paths, as Mitsuba 3's wavefronts and Laine et al. 2013,
//! "Megakernels Considered Harmful", do). Each path keeps its own sampler, whose numbers
//! depend only on (pixel, sample index, seed), and a lane that finishes takes the next
//! camera sample (path regeneration), so every sample computes exactly what
//! [`path::li`](super::path::li) computes; the results are returned in sample order for
//! the film to add as the one-path-at-a-time driver does, which makes the image
//! bit-identical to it.

use super::path::PathState;
use super::wide_diffuse::{scatter_diffuse, DiffuseLane, LANES};
use super::RayCounter;
use crate::film::FilterSampler;
use crate::material::{Bxdf, MaterialEvalContext};
use crate::render::{camera_ray, film_sample};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

/// One camera sample's result: radiance, wavelengths and filter weight.
pub type SampleResult = (SampledSpectrum, SampledWavelengths, f32);

/// A path in flight and the camera sample it belongs to.
struct Lane {
    /// Index into the job list (and the results).
    job: usize,
    path: PathState,
    lambda: SampledWavelengths,
    /// The camera ray's weight times the exposure.
    scale: f32,
    weight: f32,
    sampler: Sampler,
}

#[inline(never)]
/// Takes camera samples `jobs` (pixel in full-image coordinates, sample index), each
/// with a copy of `sampler`; result `i` is job `i`'s.
pub fn render_samples(
    scene: &Scene,
    filter: &FilterSampler,
    sampler: &Sampler,
    jobs: &[((u32, u32), u32)],
    counter: &mut RayCounter,
) -> Vec<SampleResult> {
    let mut out: Vec<SampleResult> = vec![
        (
            SampledSpectrum::ZERO,
            SampledWavelengths::sample_visible(0.5),
            0.0
        );
        jobs.len()
    ];
    let mut lanes: [Option<Lane>; LANES] = std::array::from_fn(|_| None);
    let mut next = 0;
    loop {
        // Fill the free lanes with the next camera samples.
        for slot in lanes.iter_mut().filter(|l| l.is_none()) {
            while next < jobs.len() {
                let (pixel, index) = jobs[next];
                let mut s = sampler.clone();
                let (p_film, weight) = film_sample(filter, pixel, index, &mut s);
                let (c, lambda) = camera_ray(scene, p_film, &mut s);
                next += 1;
                match c {
                    Some(c) => {
                        *slot = Some(Lane {
                            job: next - 1,
                            path: PathState::new(c.ray),
                            lambda,
                            scale: c.weight * scene.settings.exposure,
                            weight,
                            sampler: s,
                        });
                        break;
                    }
                    // A ray the lens blocks is a sample of zero.
                    None => out[next - 1] = (SampledSpectrum::splat(0.0), lambda, weight),
                }
            }
        }
        if lanes.iter().all(Option::is_none) {
            break;
        }
        // Each path's closest hit and the first part of its step; the lanes at diffuse
        // vertices finish the step together, the others each on their own. The
        // interaction is borrowed where the query left it (a copy would stall on store
        // forwarding, see path::li).
        let mut vertex = [[glam::Vec3::ZERO; 4]; LANES];
        let mut albedo: [Option<SampledSpectrum>; LANES] = [None; LANES];
        let mut done = 0u32;
        for (i, slot) in lanes.iter_mut().enumerate() {
            let Some(lane) = slot else { continue };
            counter.camera_or_bounce += 1;
            let hit = scene.intersect(&lane.path.ray, f32::INFINITY);
            let Some(si) = &hit else {
                lane.path.escape(scene, &lane.lambda);
                done |= 1 << i;
                continue;
            };
            let ctx = MaterialEvalContext::new(si.hit.p, si.hit.n, si.hit.uv, si.wo);
            let Some(material) = lane.path.material(scene, si, &ctx, &lane.lambda) else {
                done |= 1 << i;
                continue;
            };
            let mut bxdf = material.bxdf_for_path(&ctx, &mut lane.lambda);
            let Some(b) = &mut bxdf else {
                lane.path.cross_interface(si);
                continue;
            };
            lane.path.count_bounce(scene, b);
            match &bxdf {
                Some(Bxdf::Diffuse(d)) if !d.r.is_zero() => {
                    albedo[i] = Some(d.r);
                    vertex[i] = DiffuseLane::vertex_of(si);
                }
                Some(bxdf) => {
                    let (path, sampler) = (&mut lane.path, &mut lane.sampler);
                    if !path.scatter(scene, si, bxdf, &lane.lambda, sampler, counter) {
                        done |= 1 << i;
                    }
                }
                None => done |= 1 << i,
            }
        }
        let mut diffuse: [Option<DiffuseLane>; LANES] = Default::default();
        for (i, (d, slot)) in diffuse.iter_mut().zip(lanes.iter_mut()).enumerate() {
            if let (Some(lane), Some(r)) = (slot, albedo[i]) {
                *d = Some(DiffuseLane {
                    path: &mut lane.path,
                    vertex: vertex[i],
                    r,
                    lambda: &lane.lambda,
                    sampler: &mut lane.sampler,
                });
            }
        }
        let go_on = scatter_diffuse(scene, &mut diffuse, counter);
        let used = albedo
            .iter()
            .enumerate()
            .fold(0u32, |m, (i, a)| m | (a.is_some() as u32) << i);
        done |= used & !go_on;
        for (i, slot) in lanes.iter_mut().enumerate() {
            if done & (1 << i) != 0 {
                let lane = slot.take().expect("a finished lane was in flight");
                out[lane.job] = (lane.path.l * lane.scale, lane.lambda, lane.weight);
            }
        }
    }
    out
}
