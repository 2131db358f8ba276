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

/// The ray that goes on straight through a surface that only bounds media, from the
/// medium `medium` it arrived in, and the medium it enters.
#[inline]
pub(crate) fn through_interface(
    si: &SurfaceInteraction,
    ray: &Ray,
    medium: MediumId,
) -> (Ray, MediumId) {
    let next = Ray {
        o: offset_ray_origin(si.hit.p, si.hit.n, ray.d),
        d: ray.d,
        time: ray.time,
    };
    (next, si.media.medium_towards(si.hit.n, ray.d, medium))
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
