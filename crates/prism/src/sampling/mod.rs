//! Sample generation, warps from the unit square to the domains we integrate over, and
//! tabulated distributions.

pub mod distrib;
pub mod piecewise2d;
pub mod rng;
pub mod sampler;
pub mod spherical;
pub mod warp;

pub use distrib::{Distribution1D, InverseCdfTable};
pub use piecewise2d::PiecewiseConstant2D;
pub use rng::Pcg32;
pub use sampler::{Sampler, SamplerKind};
