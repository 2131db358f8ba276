//! Photon mapping, spectral: the "wavelength light map". Photons leave the lights in
//! proportion to their power, each with one wavelength drawn from its light's spectral
//! power distribution (`light::EmissionWavelengths`; four photons of stratified
//! wavelengths share a path while their wavelengths agree on it, `tracer.rs`), and are
//! traced with the BSDFs and phase functions at their wavelength, so dispersive glass
//! fans white light into a rainbow and a sodium lamp's photons carry its lines. They are stored where they
//! land on non-specular surfaces (a surface map) and where they scatter in media (a
//! volume map), and camera paths estimate radiance from the photons near them.
//!
//! - `tracer.rs`: emission from every kind of light and emissive media, and the photon
//!   walk (surfaces by BSDF sampling, media by delta tracking, Russian roulette).
//! - `tree.rs`: the photons' spatial index, a balanced bounding-volume tree over points
//!   answering ball queries (surface gathering) and capsule queries (the beam radiance
//!   estimate along camera rays in media).
//! - `sppm.rs`: stochastic progressive photon mapping (Hachisuka and Jensen 2009, as
//!   pbrt-v4's `SPPMIntegrator`), extended to media by the beam radiance estimate
//!   (Jarosz et al. 2008) with a progressive radius (Knaus and Zwicker 2011); it is
//!   also the classic two-pass photon map ("photonmap") when run with one photon pass.
//!
//! Who counts what (so nothing is counted twice), with `s` the scattering vertices of a
//! camera path up to and including the surface point it gathers at (before the stretch
//! of medium it gathers along) and `d` those of a photon path before it was stored
//! (a volume light's point of emission counting as one), and `maxdepth` D: a surface
//! photon counts where 1 <= d <= D - s (direct light, d = 0, is next-event
//! estimation's, with MIS against BSDF sampling), a volume photon where
//! 0 <= d <= D - 1 - s (single scattering included: the camera path never scatters in a
//! medium itself), and emission that the camera path meets is counted by the camera
//! path (from media, below D scattering events). Every light path of at most D scattering vertices is
//! then found exactly once, as by the path tracers.

pub mod beams;
pub mod sppm;
pub mod tracer;
pub mod tree;
pub mod visible;

use crate::medium::MediumId;
use crate::spectrum::SampledSpectrum;
use glam::Vec3;

/// Four stored photons that share a path (`tracer.rs`): where they are, where they
/// were going, their wavelengths and powers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Photon {
    pub p: Vec3,
    /// Unit direction of travel (the incident direction is `-d`).
    pub d: Vec3,
    /// The four wavelengths, nm.
    pub lambda: [f32; 4],
    /// Power at each wavelength, already divided by every sampling density (light
    /// choice, position, direction, wavelength) and by four; the estimate divides by
    /// the number of photon paths.
    pub power: SampledSpectrum,
    /// Scattering events (surface or medium) on the photon's path before this one.
    pub depth: u16,
    /// Every one of them was at a surface without a diffuse lobe (specular or glossy
    /// only), none in a medium: the light a final gather takes from the photons at the
    /// gather point itself (Jensen's caustic map; the other photons reach it through
    /// its gather rays).
    pub caustic: bool,
    /// The medium it was in (vacuum for surface photons).
    pub medium: MediumId,
    /// A volume photon's medium's extinction per unit density at each wavelength
    /// (`Medium::extinction_per_density`): the beam estimate's transmittance is
    /// exp(-sigma_t D) for the optical depth D of density along the camera ray; zero for
    /// surface photons.
    pub sigma_t: SampledSpectrum,
}
