//! The library's scene-level tests, built as one test binary (one link instead of one
//! per file, which dominated the build): each file below is a module, run as
//! `cargo test --release --test integration <module>::`.

mod common;

mod builder;
mod compat;
mod determinism;
mod dispersion;
mod dof;
mod emission;
mod format;
mod furnace;
mod grid_media;
mod lens;
mod lightpath;
mod lights;
mod materials;
mod media;
mod meshes;
mod metamer;
mod motion;
mod photon;
mod shapes;
mod spectra;
mod spectral_film;
mod splat;
mod textures;
mod volmap;
mod volume;
mod volume_lights;
mod wavefront;
