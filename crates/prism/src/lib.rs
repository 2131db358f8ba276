//! prism: a physically based spectral renderer.
//!
//! The module tree follows the renderer's architecture: spectra and colour
//! (`spectrum`), sampling (`sampling`), geometry and shapes (`geometry`, `shape`), the
//! acceleration structure (`accel`), cameras, materials, participating media
//! (`medium`), lights, integrators and the
//! film, the pbrt-v4 scene reader and builder (`scene`), image output (`imageio`), and
//! the parallel render driver (`render`).

pub mod accel;
pub mod camera;
pub mod film;
pub mod geometry;
pub mod imageio;
pub mod integrator;
pub mod light;
pub mod material;
pub mod medium;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shape;
pub mod spectrum;
pub mod texture;
pub mod volume;
