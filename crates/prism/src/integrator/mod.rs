//! Light transport algorithms.

pub mod lightpath;
pub mod path;
pub mod photon;
pub mod volpath;
pub mod wavefront;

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
