//! Volume data for heterogeneous media: dense grids, majorant grids and their DDA,
//! pbrt-v4's procedural cloud, and NanoVDB and OpenVDB files.
//!
//! This module holds data, not media: the media in `crate::medium` own the scattering
//! coefficients, phase functions and transforms, and ask this layer for densities and
//! density bounds. The API for a medium:
//!
//! - [`DensityField`]: `density(p)` and a conservative `max_density(box)` in the
//!   medium's own space. Implemented by [`GridDensity`] (a [`SampledGrid`] stretched
//!   over a box, pbrt-v4's `uniformgrid` with `p0`/`p1`), [`CloudDensity`] (pbrt-v4's
//!   `cloud`) and [`NanoVdbGrid`] (pbrt-v4's `nanovdb`, in the grid's world space).
//! - [`SampledGrid<T>`]: pbrt-v4's dense grid over `[0,1]^3` (`lookup`, `max_value`),
//!   for `f32` densities and `Vec3` RGB triples (`rgbgrid`'s `sigma_a`/`sigma_s`/`Le`).
//! - [`MajorantGrid`]: built once per medium with [`MajorantGrid::from_field`] (or
//!   [`MajorantGrid::build`] with any bound function) at [`DEFAULT_MAJORANT_RES`]^3;
//!   [`MajorantGrid::ray_segments`] then yields [`MajorantSegment`]s `(t_min, t_max,
//!   max_density)` for a medium-space ray, in order and without gaps; multiply
//!   `max_density` by sigma_t to get the segment's majorant (pbrt-v4's
//!   `DDAMajorantIterator`).
//! - [`nanovdb::NanoVdbFile`]: `open(path)`, `grids()` (metadata), and
//!   `float_grid("density")` for a [`NanoVdbGrid`] (world bounds, index/world maps,
//!   `value(ijk)`, `sample_index`, `sample_world`).
//! - [`vdb::VdbFile`]: the same for OpenVDB `.vdb` float grids, decoded into a
//!   [`NanoVdbGrid`] so media handle both formats with one type.
//!
//! A typical grid medium:
//! ```ignore
//! let file = NanoVdbFile::open("smoke.nvdb")?;
//! let density = file.float_grid("density")?;
//! let bounds = density.world_bounds();
//! let majorant = MajorantGrid::from_field(&density, bounds, IVec3::splat(DEFAULT_MAJORANT_RES));
//! for seg in majorant.ray_segments(ray_medium.o, ray_medium.d, t_max) {
//!     let sigma_maj = sigma_t * seg.max_density; // sample [seg.t_min, seg.t_max)
//! }
//! ```

pub mod cloud;
pub mod grid;
pub mod majorant;
pub mod nanovdb;
pub mod vdb;

use glam::Vec3;

use crate::geometry::Bounds3;

pub use cloud::CloudDensity;
pub use grid::{GridError, GridValue, SampledGrid};
pub use majorant::{
    intersect_bounds, DdaMajorantIterator, MajorantGrid, MajorantSegment, DEFAULT_MAJORANT_RES,
};
pub use nanovdb::{NanoVdbError, NanoVdbFile, NanoVdbGrid};
pub use vdb::{VdbError, VdbFile};

/// A scalar density over a medium's space that can bound itself over boxes.
pub trait DensityField: Send + Sync {
    /// The density at `p` (medium space).
    fn density(&self, p: Vec3) -> f32;
    /// An upper bound of `density` over the box `b` (medium space).
    fn max_density(&self, b: Bounds3) -> f32;
}

/// A [`SampledGrid`] stretched over `bounds`: pbrt-v4's `uniformgrid` medium density,
/// whose grid spans `p0..p1`.
#[derive(Clone, Debug)]
pub struct GridDensity {
    pub grid: SampledGrid<f32>,
    pub bounds: Bounds3,
}

impl DensityField for GridDensity {
    #[inline]
    fn density(&self, p: Vec3) -> f32 {
        self.grid.lookup(to_unit(&self.bounds, p))
    }
    fn max_density(&self, b: Bounds3) -> f32 {
        self.grid.max_value(Bounds3 {
            min: to_unit(&self.bounds, b.min),
            max: to_unit(&self.bounds, b.max),
        })
    }
}

/// `p` relative to `b`, 0 at `b.min` and 1 at `b.max` (unbounded outside the box).
#[inline]
fn to_unit(b: &Bounds3, p: Vec3) -> Vec3 {
    let d = b.max - b.min;
    let safe = |x: f32| if x > 0.0 { x } else { 1.0 };
    (p - b.min) / Vec3::new(safe(d.x), safe(d.y), safe(d.z))
}
