//! The BxDF interface and the world-space BSDF wrapper, per pbrt-v4 sections 9.1
//! ("BSDF Representation": the local shading frame, `BxDFFlags`, `BSDFSample`,
//! `TransportMode`) and 9.1.5 (the `BSDF` class). The BxDFs are a closed set, so an
//! enum gives static dispatch without boxing.
//!
//! Conventions (pbrt-v4's): directions are unit vectors in the shading frame with
//! z = shading normal; `wo` and `wi` both point away from the surface; `f` excludes
//! the cosine factor; specular lobes report their discrete selection probability
//! as `pdf` and divide `f` by |cos theta_i| so that `f |cos| / pdf` is the weight.

use super::conductor::ConductorBxdf;
use super::dielectric::{DielectricBxdf, DispersiveDielectricBxdf};
use super::diffuse::DiffuseBxdf;
use super::diffuse_transmission::DiffuseTransmissionBxdf;
use super::layered::{CoatedConductorBxdf, CoatedDiffuseBxdf};
use super::thin_dielectric::ThinDielectricBxdf;
use crate::geometry::Frame;
use crate::spectrum::SampledSpectrum;
use glam::{Vec2, Vec3};
use std::ops::{BitAnd, BitOr, BitOrAssign};

/// cos(theta) of a shading-frame direction.
#[inline]
pub fn cos_theta(w: Vec3) -> f32 {
    w.z
}

#[inline]
pub fn abs_cos_theta(w: Vec3) -> f32 {
    w.z.abs()
}

#[inline]
pub fn cos2_theta(w: Vec3) -> f32 {
    w.z * w.z
}

#[inline]
pub fn sin2_theta(w: Vec3) -> f32 {
    (1.0 - cos2_theta(w)).max(0.0)
}

#[inline]
pub fn tan2_theta(w: Vec3) -> f32 {
    sin2_theta(w) / cos2_theta(w)
}

/// True if both directions lie on the same side of the shading surface.
#[inline]
pub fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}

/// `v` flipped, if needed, to lie in the hemisphere of `n`.
#[inline]
pub fn face_forward(v: Vec3, n: Vec3) -> Vec3 {
    if v.dot(n) < 0.0 {
        -v
    } else {
        v
    }
}

/// Which quantity a path carries. BSDFs with refraction are not symmetric, so the
/// adjoint (importance, from lights) differs from radiance by the eta^2 factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum TransportMode {
    #[default]
    Radiance,
    Importance,
}

impl TransportMode {
    /// The other quantity: a path traced from the other end carries it.
    #[inline]
    pub fn flip(self) -> Self {
        match self {
            TransportMode::Radiance => TransportMode::Importance,
            TransportMode::Importance => TransportMode::Radiance,
        }
    }
}

/// Lobe properties of a BxDF or of one sampled event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct BxdfFlags(u8);

impl BxdfFlags {
    pub const UNSET: Self = Self(0);
    pub const REFLECTION: Self = Self(1);
    pub const TRANSMISSION: Self = Self(1 << 1);
    pub const DIFFUSE: Self = Self(1 << 2);
    pub const GLOSSY: Self = Self(1 << 3);
    pub const SPECULAR: Self = Self(1 << 4);
    pub const DIFFUSE_REFLECTION: Self = Self(Self::DIFFUSE.0 | Self::REFLECTION.0);
    pub const DIFFUSE_TRANSMISSION: Self = Self(Self::DIFFUSE.0 | Self::TRANSMISSION.0);
    pub const GLOSSY_REFLECTION: Self = Self(Self::GLOSSY.0 | Self::REFLECTION.0);
    pub const GLOSSY_TRANSMISSION: Self = Self(Self::GLOSSY.0 | Self::TRANSMISSION.0);
    pub const SPECULAR_REFLECTION: Self = Self(Self::SPECULAR.0 | Self::REFLECTION.0);
    pub const SPECULAR_TRANSMISSION: Self = Self(Self::SPECULAR.0 | Self::TRANSMISSION.0);
    pub const ALL: Self = Self(0b1_1111);

    #[inline]
    pub const fn bits(self) -> u8 {
        self.0
    }
    #[inline]
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// True if every flag of `other` is set.
    #[inline]
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }
    /// True if any flag of `other` is set.
    #[inline]
    pub const fn intersects(self, other: Self) -> bool {
        self.0 & other.0 != 0
    }
    #[inline]
    pub const fn is_reflective(self) -> bool {
        self.intersects(Self::REFLECTION)
    }
    #[inline]
    pub const fn is_transmissive(self) -> bool {
        self.intersects(Self::TRANSMISSION)
    }
    #[inline]
    pub const fn is_diffuse(self) -> bool {
        self.intersects(Self::DIFFUSE)
    }
    #[inline]
    pub const fn is_glossy(self) -> bool {
        self.intersects(Self::GLOSSY)
    }
    #[inline]
    pub const fn is_specular(self) -> bool {
        self.intersects(Self::SPECULAR)
    }
    /// True if some lobe can be evaluated for arbitrary direction pairs, i.e. light
    /// sampling is worthwhile.
    #[inline]
    pub const fn is_non_specular(self) -> bool {
        self.intersects(Self(Self::DIFFUSE.0 | Self::GLOSSY.0))
    }
}

impl BitOr for BxdfFlags {
    type Output = Self;
    #[inline]
    fn bitor(self, o: Self) -> Self {
        Self(self.0 | o.0)
    }
}
impl BitOrAssign for BxdfFlags {
    #[inline]
    fn bitor_assign(&mut self, o: Self) {
        self.0 |= o.0;
    }
}
impl BitAnd for BxdfFlags {
    type Output = Self;
    #[inline]
    fn bitand(self, o: Self) -> Self {
        Self(self.0 & o.0)
    }
}

/// Which hemispheres a restricted sampling call may return (pbrt-v4
/// `BxDFReflTransFlags`); the layered BxDF's random walk needs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReflTrans {
    pub reflection: bool,
    pub transmission: bool,
}

impl ReflTrans {
    pub const ALL: Self = Self {
        reflection: true,
        transmission: true,
    };
    pub const REFLECTION: Self = Self {
        reflection: true,
        transmission: false,
    };
    pub const TRANSMISSION: Self = Self {
        reflection: false,
        transmission: true,
    };
}

/// A sampled scattering event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// BSDF value (without the cosine); for specular events divided by |cos theta_i|.
    pub f: SampledSpectrum,
    /// Incident direction (local frame from a `Bxdf`, world space from a `Bsdf`).
    pub wi: Vec3,
    /// Solid-angle density, or the discrete lobe probability for specular events.
    pub pdf: f32,
    pub flags: BxdfFlags,
    /// Relative IOR crossed (eta_t / eta_i); 1 for reflection.
    pub eta: f32,
    /// True when `pdf` is only proportional to the density (stochastic BxDFs).
    pub pdf_is_proportional: bool,
}

impl BsdfSample {
    #[inline]
    pub fn new(f: SampledSpectrum, wi: Vec3, pdf: f32, flags: BxdfFlags) -> Self {
        Self {
            f,
            wi,
            pdf,
            flags,
            eta: 1.0,
            pdf_is_proportional: false,
        }
    }
    #[inline]
    pub fn with_eta(mut self, eta: f32) -> Self {
        self.eta = eta;
        self
    }
    #[inline]
    pub fn is_reflection(&self) -> bool {
        self.flags.is_reflective()
    }
    #[inline]
    pub fn is_transmission(&self) -> bool {
        self.flags.is_transmissive()
    }
    #[inline]
    pub fn is_specular(&self) -> bool {
        self.flags.is_specular()
    }
}

/// The closed set of BxDFs, dispatched statically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bxdf {
    Diffuse(DiffuseBxdf),
    Conductor(ConductorBxdf),
    Dielectric(DielectricBxdf),
    DispersiveDielectric(DispersiveDielectricBxdf),
    ThinDielectric(ThinDielectricBxdf),
    DiffuseTransmission(DiffuseTransmissionBxdf),
    CoatedDiffuse(CoatedDiffuseBxdf),
    CoatedConductor(CoatedConductorBxdf),
}

/// Calls the same method on whichever BxDF `self` holds.
macro_rules! dispatch {
    ($self:expr, $b:ident => $e:expr) => {
        match $self {
            Bxdf::Diffuse($b) => $e,
            Bxdf::Conductor($b) => $e,
            Bxdf::Dielectric($b) => $e,
            Bxdf::DispersiveDielectric($b) => $e,
            Bxdf::ThinDielectric($b) => $e,
            Bxdf::DiffuseTransmission($b) => $e,
            Bxdf::CoatedDiffuse($b) => $e,
            Bxdf::CoatedConductor($b) => $e,
        }
    };
}

impl Bxdf {
    /// BSDF value for the pair (`wo`, `wi`), excluding the cosine; zero for delta lobes.
    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> SampledSpectrum {
        dispatch!(self, b => b.f(wo, wi, mode))
    }

    /// Samples an incident direction: `uc` selects a lobe, `u` the direction.
    #[inline]
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        dispatch!(self, b => b.sample_f(wo, uc, u, mode))
    }

    /// Solid-angle density with which `sample_f` returns `wi`; zero for delta lobes.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        dispatch!(self, b => b.pdf(wo, wi, mode))
    }

    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        dispatch!(self, b => b.flags())
    }

    /// True if the lobe is invariant under rotation about the normal.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        match self {
            Bxdf::Diffuse(_) | Bxdf::ThinDielectric(_) | Bxdf::DiffuseTransmission(_) => true,
            Bxdf::Conductor(b) => b.distrib.alpha_x() == b.distrib.alpha_y(),
            Bxdf::Dielectric(b) => b.distrib.alpha_x() == b.distrib.alpha_y(),
            Bxdf::DispersiveDielectric(b) => b.distrib.alpha_x() == b.distrib.alpha_y(),
            Bxdf::CoatedDiffuse(b) => b.is_isotropic(),
            Bxdf::CoatedConductor(b) => b.is_isotropic(),
        }
    }

    /// Roughens near-specular lobes (pbrt-v4's path regularization).
    #[inline]
    pub fn regularize(&mut self) {
        match self {
            // pbrt-v4 does not regularize these either.
            Bxdf::Diffuse(_) | Bxdf::ThinDielectric(_) | Bxdf::DiffuseTransmission(_) => {}
            Bxdf::Conductor(b) => b.distrib.regularize(),
            Bxdf::Dielectric(b) => b.distrib.regularize(),
            Bxdf::DispersiveDielectric(b) => b.distrib.regularize(),
            Bxdf::CoatedDiffuse(b) => b.regularize(),
            Bxdf::CoatedConductor(b) => b.regularize(),
        }
    }
}

impl From<DiffuseBxdf> for Bxdf {
    #[inline]
    fn from(b: DiffuseBxdf) -> Self {
        Bxdf::Diffuse(b)
    }
}
impl From<ConductorBxdf> for Bxdf {
    #[inline]
    fn from(b: ConductorBxdf) -> Self {
        Bxdf::Conductor(b)
    }
}
impl From<DielectricBxdf> for Bxdf {
    #[inline]
    fn from(b: DielectricBxdf) -> Self {
        Bxdf::Dielectric(b)
    }
}

/// A BxDF placed in the world by its shading frame; takes and returns world-space
/// directions.
///
/// It borrows its BxDF, so a path reads the BxDF where the material wrote it: moving the
/// `Bxdf` in would copy it with wide loads of the narrower stores that have just written
/// it, which stall on store forwarding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bsdf<'a> {
    frame: Frame,
    bxdf: &'a Bxdf,
}

impl<'a> Bsdf<'a> {
    /// BSDF with shading normal `ns` and x axis along the shading tangent `dpdus`
    /// (which orients anisotropic roughness).
    #[inline(always)]
    pub fn new(ns: Vec3, dpdus: Vec3, bxdf: &'a Bxdf) -> Self {
        // Only anisotropic lobes care where the tangent points; the others take the
        // cheaper frame around the normal alone.
        let frame = if bxdf.is_isotropic() {
            Frame::from_z(ns)
        } else {
            Frame::from_xz(dpdus, ns)
        };
        Self { frame, bxdf }
    }

    #[inline]
    pub fn from_frame(frame: Frame, bxdf: &'a Bxdf) -> Self {
        Self { frame, bxdf }
    }

    /// The shading normal (the one given to `new`).
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.frame.z
    }

    #[inline]
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    #[inline]
    pub fn bxdf(&self) -> &'a Bxdf {
        self.bxdf
    }

    #[inline]
    pub fn render_to_local(&self, v: Vec3) -> Vec3 {
        self.frame.to_local(v)
    }

    #[inline]
    pub fn local_to_render(&self, v: Vec3) -> Vec3 {
        self.frame.from_local(v)
    }

    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        self.bxdf.flags()
    }

    /// World-space BSDF value; zero when `wo` lies in the shading plane, where the
    /// local-frame formulas divide by cos theta_o = 0.
    #[inline]
    pub fn f(&self, wo_render: Vec3, wi_render: Vec3, mode: TransportMode) -> SampledSpectrum {
        let wo = self.render_to_local(wo_render);
        if wo.z == 0.0 {
            return SampledSpectrum::ZERO;
        }
        let wi = self.render_to_local(wi_render);
        self.bxdf.f(wo, wi, mode)
    }

    /// World-space sampling; `None` for grazing `wo` and for degenerate samples
    /// (zero value, zero density or `wi` in the shading plane), so callers need not
    /// check them.
    #[inline]
    pub fn sample_f(
        &self,
        wo_render: Vec3,
        uc: f32,
        u: Vec2,
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        self.sample_f_with_local_wo(self.render_to_local(wo_render), uc, u, mode)
            .map(|(bs, _)| bs)
    }

    /// World-space density of `sample_f` returning `wi`.
    #[inline]
    pub fn pdf(&self, wo_render: Vec3, wi_render: Vec3, mode: TransportMode) -> f32 {
        let wo = self.render_to_local(wo_render);
        if wo.z == 0.0 {
            return 0.0;
        }
        let wi = self.render_to_local(wi_render);
        self.bxdf.pdf(wo, wi, mode)
    }

    /// Value, density and |cos theta_i| for one world-space `wi`, given `wo` already in
    /// the local frame (`render_to_local`): the light-sampling step of a path needs all
    /// three and converts each direction once.
    #[inline]
    pub fn eval_with_local_wo(
        &self,
        wo: Vec3,
        wi_render: Vec3,
        mode: TransportMode,
    ) -> (SampledSpectrum, f32, f32) {
        if wo.z == 0.0 {
            return (SampledSpectrum::ZERO, 0.0, 0.0);
        }
        let wi = self.render_to_local(wi_render);
        (
            self.bxdf.f(wo, wi, mode),
            self.bxdf.pdf(wo, wi, mode),
            wi.z.abs(),
        )
    }

    /// `sample_f` with `wo` already in the local frame; also returns |cos theta_i|.
    #[inline]
    pub fn sample_f_with_local_wo(
        &self,
        wo: Vec3,
        uc: f32,
        u: Vec2,
        mode: TransportMode,
    ) -> Option<(BsdfSample, f32)> {
        if wo.z == 0.0 || self.bxdf.flags().is_empty() {
            return None;
        }
        // Read in place and rebuilt field by field: moved out of the Option whole, the
        // sample would be copied with wide loads of the narrow stores that have just
        // written it, which stall on store forwarding.
        let sample = self.bxdf.sample_f(wo, uc, u, mode);
        let bs = sample.as_ref()?;
        if bs.f.is_zero() || bs.pdf == 0.0 || bs.wi.z == 0.0 {
            return None;
        }
        let cos = bs.wi.z.abs();
        let bs = BsdfSample {
            f: bs.f,
            wi: self.local_to_render(bs.wi),
            pdf: bs.pdf,
            flags: bs.flags,
            eta: bs.eta,
            pdf_is_proportional: bs.pdf_is_proportional,
        };
        Some((bs, cos))
    }

    /// The density a BSDF sample `bs` (from `sample_f_with_local_wo` for `wo`) counts
    /// with in MIS: its own, or, where that is only proportional to it (the stochastic
    /// layered BSDFs), `pdf_with_local_wo`'s.
    #[inline]
    pub fn mis_pdf(&self, wo: Vec3, bs: &BsdfSample, mode: TransportMode) -> f32 {
        if bs.pdf_is_proportional {
            self.pdf_with_local_wo(wo, bs.wi, mode)
        } else {
            bs.pdf
        }
    }

    /// Density of `sample_f` for a world-space `wi`, with `wo` in the local frame.
    #[inline]
    pub fn pdf_with_local_wo(&self, wo: Vec3, wi_render: Vec3, mode: TransportMode) -> f32 {
        if wo.z == 0.0 {
            return 0.0;
        }
        self.bxdf.pdf(wo, self.render_to_local(wi_render), mode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::microfacet::TrowbridgeReitz;

    #[test]
    fn flags_queries() {
        let f = BxdfFlags::GLOSSY_REFLECTION | BxdfFlags::SPECULAR_TRANSMISSION;
        assert!(f.is_reflective() && f.is_transmissive() && f.is_glossy() && f.is_specular());
        assert!(f.is_non_specular() && !f.is_diffuse());
        assert!(!BxdfFlags::SPECULAR_REFLECTION.is_non_specular());
        assert!(BxdfFlags::UNSET.is_empty());
        assert!(BxdfFlags::ALL.contains(f));
        assert_eq!(f & BxdfFlags::TRANSMISSION, BxdfFlags::TRANSMISSION);
    }

    #[test]
    fn bsdf_converts_through_the_frame() {
        let n = Vec3::new(0.3, -0.4, 0.866).normalize();
        let conductor = Bxdf::Conductor(ConductorBxdf::new(
            TrowbridgeReitz::new(0.2, 0.5),
            SampledSpectrum::splat(0.2),
            SampledSpectrum::splat(3.0),
        ));
        let bsdf = Bsdf::new(n, Vec3::X, &conductor);
        let wo = (n + Vec3::new(0.2, 0.1, 0.0)).normalize();
        let mut any = false;
        for i in 0..64 {
            let u = Vec2::new(
                (i as f32 + 0.5) / 64.0,
                ((i * 37) % 64) as f32 / 64.0 + 0.004,
            );
            if let Some(s) = bsdf.sample_f(wo, 0.5, u, TransportMode::Radiance) {
                any = true;
                assert!((s.wi.length() - 1.0).abs() < 1e-4 && s.wi.dot(n) > 0.0);
                let f = bsdf.f(wo, s.wi, TransportMode::Radiance);
                let p = bsdf.pdf(wo, s.wi, TransportMode::Radiance);
                assert!(
                    (f[0] - s.f[0]).abs() <= 1e-3 * s.f[0] && (p - s.pdf).abs() <= 1e-3 * s.pdf
                );
            }
        }
        assert!(any);
        // wo in the shading plane is degenerate.
        let bsdf = Bsdf::from_frame(Frame::from_z(Vec3::Z), bsdf.bxdf());
        let (t, n) = (Vec3::X, Vec3::Z);
        assert!(bsdf
            .sample_f(t, 0.5, Vec2::splat(0.5), TransportMode::Radiance)
            .is_none());
        assert!(bsdf.f(t, n, TransportMode::Radiance).is_zero());
        assert_eq!(bsdf.pdf(t, n, TransportMode::Radiance), 0.0);
    }
}
