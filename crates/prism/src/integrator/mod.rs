//! Light transport algorithms.

pub mod lightpath;
pub mod path;
pub mod photon;
pub mod volmap;
pub mod volpath;
pub mod wavefront;

use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::medium::MediumId;
use crate::scene::SurfaceInteraction;

/// Surfaces that only bound media a ray crosses at most in a row (a guard against a ray
/// caught between coincident interfaces).
pub(crate) const MAX_CROSSINGS: u32 = 256;

/// The ray that goes on straight through a surface that only bounds media, from the
/// medium `medium` it arrived in, and the medium it enters; `crossings` counts such
/// surfaces in a row (the caller sets it to 0 at a scattering surface), and past
/// `MAX_CROSSINGS` the ray goes no further (None).
#[inline]
pub(crate) fn through_interface(
    si: &SurfaceInteraction,
    ray: &Ray,
    medium: MediumId,
    crossings: &mut u32,
) -> Option<(Ray, MediumId)> {
    *crossings += 1;
    if *crossings > MAX_CROSSINGS {
        return None;
    }
    let next = Ray {
        o: offset_ray_origin(si.hit.p, si.hit.n, ray.d),
        d: ray.d,
        time: ray.time,
    };
    Some((next, si.media.medium_towards(si.hit.n, ray.d, medium)))
}

/// Rays traced, for the end-of-render statistics.
#[derive(Clone, Copy, Debug, Default)]
pub struct RayCounter {
    pub camera_or_bounce: u64,
    pub shadow: u64,
}

impl RayCounter {
    pub fn total(&self) -> u64 {
        self.camera_or_bounce + self.shadow
    }
    pub fn add(&mut self, o: &RayCounter) {
        self.camera_or_bounce += o.camera_or_bounce;
        self.shadow += o.shadow;
    }
}
