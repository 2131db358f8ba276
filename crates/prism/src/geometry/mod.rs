//! Geometric primitives shared across the renderer: rays, bounds, frames, transforms.

pub mod animated;
pub mod bounds;
pub mod frame;
pub mod ray;
pub mod transform;
pub mod wide;

pub use animated::AnimatedTransform;
pub use bounds::Bounds3;
pub use frame::Frame;
pub use ray::Ray;
pub use transform::Transform;
