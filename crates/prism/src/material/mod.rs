//! Surface scattering: the BxDFs (pbrt-v4 chapter 9, "Reflection Models"), their
//! microfacet and Fresnel building blocks, and the world-space `Bsdf` wrapper.

pub mod bxdf;
#[cfg(test)]
pub mod chi2;
pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod diffuse_transmission;
pub mod fresnel;
pub mod layered;
pub mod material;
pub mod microfacet;
pub mod thin_dielectric;

pub use bxdf::{Bsdf, BsdfSample, Bxdf, BxdfFlags, ReflTrans, TransportMode};
pub use conductor::ConductorBxdf;
pub use dielectric::{DielectricBxdf, DispersiveDielectricBxdf};
pub use diffuse::DiffuseBxdf;
pub use diffuse_transmission::DiffuseTransmissionBxdf;
pub use fresnel::{fr_complex, fr_dielectric, reflect, refract};
pub use layered::{CoatedConductorBxdf, CoatedDiffuseBxdf, LayeredBxdf};
pub use material::{
    CoatedConductor, CoatedDiffuse, ConductorSpectra, LayerParams, Material, MaterialEvalContext,
    MixMaterial, Perturbation, Perturbed, Roughness,
};
pub use microfacet::TrowbridgeReitz;
pub use thin_dielectric::ThinDielectricBxdf;
