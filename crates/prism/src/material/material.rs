//! Materials: scene-level descriptions (textures, roughness) that produce a BxDF at the
//! wavelengths and shading point a path carries (pbrt-v4 section 10.5, `materials.h`).
//! A mix material picks one of its two materials per intersection, from a hash of the
//! point and direction, before any BxDF is made (pbrt-v4 `MixMaterial::ChooseMaterial`).
//! A dispersive specular dielectric terminates the path's secondary wavelengths
//! (pbrt-v4 `DielectricMaterial::GetBxDF`), which is why a path asks for its BxDF
//! through `bxdf_for_path` with its wavelengths mutable.

use super::{
    Bxdf, CoatedConductorBxdf, CoatedDiffuseBxdf, ConductorBxdf, DielectricBxdf, DiffuseBxdf,
    DiffuseTransmissionBxdf, DispersiveDielectricBxdf, ThinDielectricBxdf, TrowbridgeReitz,
};
use crate::geometry::Frame;
use crate::sampling::rng::hash_float;
use crate::shape::{Differentials, SurfaceHit};
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use crate::texture::{FloatTexture, ImageLookup, SpectrumTexture, TextureEvalContext};
use glam::{Vec2, Vec3};

/// What a material sees of the shading point (pbrt-v4 `MaterialEvalContext`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialEvalContext {
    pub tex: TextureEvalContext,
    /// Direction towards the previous path vertex.
    pub wo: Vec3,
}

impl MaterialEvalContext {
    #[inline]
    pub fn new(p: Vec3, n: Vec3, uv: Vec2, wo: Vec3) -> Self {
        Self {
            tex: TextureEvalContext { p, n, uv },
            wo,
        }
    }
}

/// How a conductor's optical constants are given.
#[derive(Clone, Debug, PartialEq)]
pub enum ConductorSpectra {
    /// Complex index of refraction eta + i k.
    EtaK {
        eta: SpectrumTexture,
        k: SpectrumTexture,
    },
    /// Normal-incidence reflectance, converted to an equivalent k with eta = 1.
    Reflectance(SpectrumTexture),
}

impl ConductorSpectra {
    /// (eta, k) at these wavelengths.
    #[inline]
    fn eval(
        &self,
        ctx: &TextureEvalContext,
        lambda: &SampledWavelengths,
    ) -> (SampledSpectrum, SampledSpectrum) {
        match self {
            ConductorSpectra::EtaK { eta, k } => {
                (eta.evaluate(ctx, lambda), k.evaluate(ctx, lambda))
            }
            ConductorSpectra::Reflectance(r) => {
                let r = r.evaluate(ctx, lambda).map(|v| v.clamp(0.0, 0.9999));
                (
                    SampledSpectrum::ONE,
                    (r.sqrt() * 2.0).safe_div((SampledSpectrum::ONE - r).sqrt()),
                )
            }
        }
    }
}

/// Microfacet roughness as given in the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Roughness {
    pub u: FloatTexture,
    pub v: FloatTexture,
    /// Map perceptual roughness to alpha (pbrt's `remaproughness`, default true).
    pub remap: bool,
}

impl Roughness {
    /// The same roughness everywhere.
    pub fn constant(u: f32, v: f32, remap: bool) -> Self {
        Self {
            u: FloatTexture::Constant(u),
            v: FloatTexture::Constant(v),
            remap,
        }
    }

    #[inline]
    pub fn distribution(&self, ctx: &TextureEvalContext) -> TrowbridgeReitz {
        let (u, v) = (self.u.evaluate(ctx), self.v.evaluate(ctx));
        if self.remap {
            TrowbridgeReitz::new(
                TrowbridgeReitz::roughness_to_alpha(u),
                TrowbridgeReitz::roughness_to_alpha(v),
            )
        } else {
            TrowbridgeReitz::new(u, v)
        }
    }
}

/// The parameters of the random walk between a coating and its base.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerParams {
    pub thickness: FloatTexture,
    /// Scattering albedo of the medium between the interfaces (zero: no medium).
    pub albedo: SpectrumTexture,
    /// Henyey-Greenstein asymmetry of the medium.
    pub g: FloatTexture,
    pub max_depth: u32,
    pub n_samples: u32,
}

/// `coateddiffuse`: a dielectric coating over a diffuse base.
#[derive(Clone, Debug, PartialEq)]
pub struct CoatedDiffuse {
    pub reflectance: SpectrumTexture,
    pub roughness: Roughness,
    pub eta: f32,
    pub layer: LayerParams,
}

/// `coatedconductor`: a dielectric coating over a conductor base.
#[derive(Clone, Debug, PartialEq)]
pub struct CoatedConductor {
    pub interface_roughness: Roughness,
    pub interface_eta: f32,
    pub conductor: ConductorSpectra,
    pub conductor_roughness: Roughness,
    pub layer: LayerParams,
}

/// `mix`: one of two materials per intersection, the second with probability `amount`.
#[derive(Clone, Debug, PartialEq)]
pub struct MixMaterial {
    pub materials: [Material; 2],
    pub amount: FloatTexture,
    /// Decorrelates the choices of nested mixes at the same point.
    pub salt: u64,
}

impl MixMaterial {
    #[inline]
    fn choose(&self, ctx: &MaterialEvalContext) -> &Material {
        let amt = self.amount.evaluate(&ctx.tex);
        if amt <= 0.0 {
            return &self.materials[0];
        }
        if amt >= 1.0 {
            return &self.materials[1];
        }
        let w = |v: Vec3| v.x.to_bits() as u64 | (v.y.to_bits() as u64) << 32;
        let u = hash_float(&[
            w(ctx.tex.p),
            ctx.tex.p.z.to_bits() as u64,
            w(ctx.wo),
            ctx.wo.z.to_bits() as u64,
            self.salt,
        ]);
        // 24 bits, so u is exact and below 1.
        if amt < u {
            &self.materials[0]
        } else {
            &self.materials[1]
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    Diffuse {
        reflectance: SpectrumTexture,
    },
    Conductor {
        spectra: ConductorSpectra,
        roughness: Roughness,
    },
    Dielectric {
        eta: f32,
        roughness: Roughness,
    },
    ThinDielectric {
        eta: f32,
    },
    /// A dielectric whose index of refraction `eta` varies with wavelength.
    DispersiveDielectric {
        eta: Spectrum,
        roughness: Roughness,
    },
    /// A thin dielectric whose `eta` varies with wavelength (always specular).
    DispersiveThinDielectric {
        eta: Spectrum,
    },
    DiffuseTransmission {
        reflectance: SpectrumTexture,
        transmittance: SpectrumTexture,
        scale: f32,
    },
    CoatedDiffuse(Box<CoatedDiffuse>),
    CoatedConductor(Box<CoatedConductor>),
    Mix(Box<MixMaterial>),
    /// A material whose shading normal comes from a normal map or a bump map.
    Perturbed(Box<Perturbed>),
    /// A boundary that does not scatter light (media boundaries).
    Interface,
}

/// A material whose shading normal is perturbed; the BxDF is `base`'s.
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbed {
    /// Neither a mix nor an interface (the builder wraps only scattering materials).
    pub base: Material,
    pub by: Perturbation,
}

/// What perturbs the shading normal (pbrt-v4 takes the normal map where a material has
/// both).
#[derive(Clone, Debug, PartialEq)]
pub enum Perturbation {
    /// pbrt-v4's `"string normalmap"`: an RGB image (read as linear values) of shading
    /// normals in the tangent frame of (dp/du, n), each channel mapped from [0, 1] to
    /// [-1, 1]; looked up at (u, 1 - v), bilinear, repeating, as pbrt-v4's `NormalMap`.
    NormalMap(ImageLookup),
    /// pbrt-v4's `"float displacement"` / `"texture displacement"`: the surface moved
    /// along its shading normal by the texture's value (`BumpMap`).
    Bump(FloatTexture),
}

impl Perturbation {
    /// A normal map of `image`, looked up as pbrt-v4's `NormalMap` does.
    pub fn normal_map(image: std::sync::Arc<crate::texture::TexImage>) -> Self {
        use crate::texture::{ImageFilter, TextureMapping2D, WrapMode};
        Perturbation::NormalMap(ImageLookup {
            image,
            mapping: TextureMapping2D::Uv {
                scale: Vec2::ONE,
                delta: Vec2::ZERO,
            },
            filter: ImageFilter::Bilinear,
            wrap: WrapMode::Repeat,
            scale: 1.0,
            invert: false,
        })
    }
}

/// pbrt-v4's shift for the bump map's finite differences where the ray has no
/// differentials (prism's never do).
const BUMP_DELTA: f32 = 0.0005;

impl Perturbed {
    /// The shading normal and tangent at `hit` (pbrt-v4 `NormalMap` or `BumpMap`
    /// followed by `SetShadingGeometry`); `differentials` gives the surface's
    /// derivatives, which only a bump map needs.
    #[inline]
    pub fn shading_frame(
        &self,
        hit: &SurfaceHit,
        differentials: impl FnOnce() -> Differentials,
    ) -> (Vec3, Vec3) {
        match &self.by {
            Perturbation::NormalMap(map) => normal_map_frame(map, hit),
            Perturbation::Bump(displacement) => bump_frame(displacement, hit, &differentials()),
        }
    }
}

/// pbrt-v4's `BumpMap`: the displaced surface p + d(u, v) n_s has the tangents
/// dp/du + (dd/du) n_s + d dn/du (and so for v), dd/du by a forward difference of
/// `BUMP_DELTA`; its normal is their cross product, turned to the geometric normal's
/// side. A degenerate result keeps the surface's frame.
fn bump_frame(displacement: &FloatTexture, hit: &SurfaceHit, d: &Differentials) -> (Vec3, Vec3) {
    let at = |p: Vec3, uv: Vec2| displacement.evaluate(&TextureEvalContext { p, n: hit.n, uv });
    let h = BUMP_DELTA;
    let u_displace = at(hit.p + d.dpdu * h, hit.uv + Vec2::new(h, 0.0));
    let v_displace = at(hit.p + d.dpdv * h, hit.uv + Vec2::new(0.0, h));
    let displace = at(hit.p, hit.uv);
    let dpdu = d.dpdu + hit.ns * ((u_displace - displace) / h) + d.dndu * displace;
    let dpdv = d.dpdv + hit.ns * ((v_displace - displace) / h) + d.dndv * displace;
    let ns = dpdu.cross(dpdv).normalize_or_zero();
    if ns == Vec3::ZERO || !ns.is_finite() {
        return (hit.ns, hit.dpdu);
    }
    let ns = if ns.dot(hit.n) < 0.0 { -ns } else { ns };
    (ns, dpdu)
}

/// pbrt-v4's `NormalMap`: the mapped normal in the frame whose x axis is dp/du made
/// orthogonal to the shading normal, the tangent (that x axis) made orthogonal to the
/// mapped normal, and the normal turned to the geometric normal's side. A map texel of no direction
/// (all channels 0.5) keeps the surface's own frame.
#[inline]
fn normal_map_frame(map: &ImageLookup, hit: &SurfaceHit) -> (Vec3, Vec3) {
    let ctx = TextureEvalContext {
        p: hit.p,
        n: hit.n,
        uv: hit.uv,
    };
    let c = map.rgb(&ctx);
    let local = (Vec3::from_array(c) * 2.0 - Vec3::ONE).normalize_or_zero();
    let frame = Frame::from_xz(hit.dpdu, hit.ns);
    let ns = frame.from_local(local).normalize_or_zero();
    if ns == Vec3::ZERO {
        return (hit.ns, hit.dpdu);
    }
    // pbrt-v4 makes the shading dp/du orthogonal to the shading normal first
    // (`ss = cross(ts, ns)` for a triangle with normals): the frame's x.
    let t = frame.x;
    let dpdu = (t - ns * t.dot(ns)).normalize_or_zero();
    let ns = if ns.dot(hit.n) < 0.0 { -ns } else { ns };
    if dpdu == Vec3::ZERO {
        return (ns, Frame::from_z(ns).x);
    }
    (ns, dpdu)
}

/// pbrt's convention: an index of refraction of 0 means none (vacuum).
#[inline]
fn eta_or_one(eta: f32) -> f32 {
    if eta == 0.0 {
        1.0
    } else {
        eta
    }
}

/// True if a dispersive interface scatters specularly, for some lane at least: smooth,
/// or index-matched (eta 1) at one of the wavelengths. Its lanes' delta lobes point in
/// different directions, so only the hero wavelength can follow one.
#[inline]
fn dispersive_is_specular(distrib: &TrowbridgeReitz, eta: SampledSpectrum) -> bool {
    distrib.effectively_smooth() || eta.map(eta_or_one).0.cmpeq(glam::Vec4::ONE).any()
}

impl Material {
    /// The BxDF a path scatters by at this point (`bxdf` after resolving mixes), first
    /// terminating the path's secondary wavelengths if the interface is dispersive and
    /// specular: the hero wavelength goes on alone (pbrt-v4 `TerminateSecondary`; the
    /// film then weighs it N times, so the estimate stays unbiased).
    #[inline]
    pub fn bxdf_for_path(
        &self,
        ctx: &MaterialEvalContext,
        lambda: &mut SampledWavelengths,
    ) -> Option<Bxdf> {
        let mut m = self.resolve(ctx);
        if let Material::Perturbed(n) = m {
            m = &n.base;
        }
        match m {
            Material::DispersiveDielectric { eta, roughness } if !lambda.secondary_terminated() => {
                if dispersive_is_specular(&roughness.distribution(&ctx.tex), eta.sample(lambda)) {
                    lambda.terminate_secondary();
                }
            }
            Material::DispersiveThinDielectric { .. } => lambda.terminate_secondary(),
            _ => {}
        }
        m.bxdf(ctx, lambda)
    }

    /// The material that shades this point: mixes resolved, anything else as it is.
    #[inline]
    pub fn resolve(&self, ctx: &MaterialEvalContext) -> &Material {
        let mut m = self;
        while let Material::Mix(mix) = m {
            m = mix.choose(ctx);
        }
        m
    }

    /// The shading normal and tangent a resolved material's BSDF is placed by: the
    /// surface's own, or a normal or bump map's (which asks for the surface's
    /// `differentials`).
    #[inline(always)]
    pub fn shading_frame(
        &self,
        hit: &SurfaceHit,
        differentials: impl FnOnce() -> Differentials,
    ) -> (Vec3, Vec3) {
        match self {
            Material::Perturbed(m) => m.shading_frame(hit, differentials),
            _ => (hit.ns, hit.dpdu),
        }
    }

    /// The BxDF at this point and these wavelengths, or `None` for an interface. A
    /// specular dispersive interface refracts by the hero wavelength's eta: a path must
    /// have terminated the others (`bxdf_for_path` does).
    #[inline]
    pub fn bxdf(&self, ctx: &MaterialEvalContext, lambda: &SampledWavelengths) -> Option<Bxdf> {
        let tc = &ctx.tex;
        Some(match self {
            Material::Diffuse { reflectance } => Bxdf::Diffuse(DiffuseBxdf::new(
                reflectance
                    .evaluate(tc, lambda)
                    .clamp_zero()
                    .map(|v| v.min(1.0)),
            )),
            Material::Conductor { spectra, roughness } => {
                let (eta, k) = spectra.eval(tc, lambda);
                Bxdf::Conductor(ConductorBxdf::new(roughness.distribution(tc), eta, k))
            }
            Material::Dielectric { eta, roughness } => Bxdf::Dielectric(DielectricBxdf::new(
                eta_or_one(*eta),
                roughness.distribution(tc),
            )),
            Material::ThinDielectric { eta } => {
                Bxdf::ThinDielectric(ThinDielectricBxdf::new(eta_or_one(*eta)))
            }
            Material::DispersiveDielectric { eta, roughness } => {
                let distrib = roughness.distribution(tc);
                let etas = eta.sample(lambda);
                if lambda.secondary_terminated() || dispersive_is_specular(&distrib, etas) {
                    Bxdf::Dielectric(DielectricBxdf::new(eta_or_one(etas[0]), distrib))
                } else {
                    Bxdf::DispersiveDielectric(DispersiveDielectricBxdf::new(etas, distrib))
                }
            }
            Material::DispersiveThinDielectric { eta } => Bxdf::ThinDielectric(
                ThinDielectricBxdf::new(eta_or_one(eta.eval(lambda.lambda()[0]))),
            ),
            Material::DiffuseTransmission {
                reflectance,
                transmittance,
                scale,
            } => {
                let clamp = |s: SampledSpectrum| (s * *scale).map(|v| v.clamp(0.0, 1.0));
                Bxdf::DiffuseTransmission(DiffuseTransmissionBxdf::new(
                    clamp(reflectance.evaluate(tc, lambda)),
                    clamp(transmittance.evaluate(tc, lambda)),
                ))
            }
            Material::CoatedDiffuse(c) => {
                let r = c
                    .reflectance
                    .evaluate(tc, lambda)
                    .map(|v| v.clamp(0.0, 1.0));
                let top = DielectricBxdf::new(eta_or_one(c.eta), c.roughness.distribution(tc));
                let l = &c.layer;
                Bxdf::CoatedDiffuse(CoatedDiffuseBxdf::new(
                    top,
                    DiffuseBxdf::new(r),
                    l.thickness.evaluate(tc),
                    l.albedo.evaluate(tc, lambda).map(|v| v.clamp(0.0, 1.0)),
                    l.g.evaluate(tc).clamp(-1.0, 1.0),
                    l.max_depth,
                    l.n_samples,
                ))
            }
            Material::CoatedConductor(c) => {
                let ieta = eta_or_one(c.interface_eta);
                let top = DielectricBxdf::new(ieta, c.interface_roughness.distribution(tc));
                // The conductor sits under the coating: its IOR is relative to it.
                let (ce, ck) = c.conductor.eval(tc, lambda);
                let base = ConductorBxdf::new(
                    c.conductor_roughness.distribution(tc),
                    ce / ieta,
                    ck / ieta,
                );
                let l = &c.layer;
                Bxdf::CoatedConductor(CoatedConductorBxdf::new(
                    top,
                    base,
                    l.thickness.evaluate(tc),
                    l.albedo.evaluate(tc, lambda).map(|v| v.clamp(0.0, 1.0)),
                    l.g.evaluate(tc).clamp(-1.0, 1.0),
                    l.max_depth,
                    l.n_samples,
                ))
            }
            Material::Mix(m) => return m.choose(ctx).bxdf(ctx, lambda),
            Material::Perturbed(m) => return m.base.bxdf(ctx, lambda),
            Material::Interface => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::Spectrum;

    fn ctx(p: Vec3, wo: Vec3) -> MaterialEvalContext {
        MaterialEvalContext::new(p, Vec3::Z, Vec2::ZERO, wo)
    }

    fn diffuse(r: f32) -> Material {
        Material::Diffuse {
            reflectance: Spectrum::Constant(r).into(),
        }
    }

    /// The mix picks the second material with probability `amount`, deterministically
    /// per (point, direction). Over n = 20000 points the fraction has standard error
    /// sqrt(a (1 - a) / n) = 0.0032 at a = 0.3; 4 of them are allowed.
    #[test]
    fn mix_chooses_by_amount_and_is_deterministic() {
        let mix = Material::Mix(Box::new(MixMaterial {
            materials: [diffuse(0.1), diffuse(0.9)],
            amount: FloatTexture::Constant(0.3),
            salt: 7,
        }));
        let lambda = SampledWavelengths::sample_visible(0.5);
        let n = 20_000;
        let mut second = 0;
        for i in 0..n {
            let p = Vec3::new(i as f32 * 0.013, (i % 97) as f32 * 0.71, 1.0);
            let c = ctx(p, Vec3::new(0.0, 0.6, 0.8));
            let m = mix.resolve(&c);
            assert_eq!(m, mix.resolve(&c));
            let Some(Bxdf::Diffuse(d)) = mix.bxdf(&c, &lambda) else {
                panic!("a mix of diffuse materials is diffuse");
            };
            if *m == diffuse(0.9) {
                second += 1;
                assert!((d.r[0] - 0.9).abs() < 1e-6);
            }
        }
        let frac = second as f64 / n as f64;
        assert!((frac - 0.3).abs() < 4.0 * 0.0032, "{frac}");
        // amount outside (0, 1) picks one side outright.
        for (a, want) in [(0.0f32, 0.1f32), (1.0, 0.9), (-2.0, 0.1), (5.0, 0.9)] {
            let m = Material::Mix(Box::new(MixMaterial {
                materials: [diffuse(0.1), diffuse(0.9)],
                amount: FloatTexture::Constant(a),
                salt: 0,
            }));
            assert_eq!(*m.resolve(&ctx(Vec3::ONE, Vec3::Z)), diffuse(want));
        }
    }

    #[test]
    fn coated_conductor_divides_by_the_coating_ior() {
        let m = Material::CoatedConductor(Box::new(CoatedConductor {
            interface_roughness: Roughness::constant(0.0, 0.0, true),
            interface_eta: 1.5,
            conductor: ConductorSpectra::EtaK {
                eta: Spectrum::Constant(0.3).into(),
                k: Spectrum::Constant(3.0).into(),
            },
            conductor_roughness: Roughness::constant(0.2, 0.2, true),
            layer: LayerParams {
                thickness: FloatTexture::Constant(0.01),
                albedo: Spectrum::Constant(0.0).into(),
                g: FloatTexture::Constant(0.0),
                max_depth: 10,
                n_samples: 1,
            },
        }));
        let lambda = SampledWavelengths::sample_visible(0.5);
        let Some(Bxdf::CoatedConductor(b)) = m.bxdf(&ctx(Vec3::ZERO, Vec3::Z), &lambda) else {
            panic!("coated conductor");
        };
        assert!((b.bottom.eta[0] - 0.2).abs() < 1e-6 && (b.bottom.k[0] - 2.0).abs() < 1e-6);
        assert_eq!(b.top.eta, 1.5);
    }

    /// A smooth dispersive dielectric and a dispersive thin one terminate the secondary
    /// wavelengths and refract by the hero's eta; a rough one keeps all four lanes, each
    /// with its own eta; a constant eta leaves the wavelengths alone.
    #[test]
    fn dispersive_dielectrics_terminate_only_when_specular() {
        let eta = crate::spectrum::dispersion::named_glass("glass-BK7").unwrap();
        let c = ctx(Vec3::ZERO, Vec3::Z);
        let fresh = SampledWavelengths::sample_visible(0.37);
        let hero_eta = eta.eval(fresh.lambda()[0]);

        let smooth = Material::DispersiveDielectric {
            eta: eta.clone(),
            roughness: Roughness::constant(0.0, 0.0, true),
        };
        let mut l = fresh;
        let Some(Bxdf::Dielectric(b)) = smooth.bxdf_for_path(&c, &mut l) else {
            panic!("a smooth dispersive dielectric is a plain one at the hero's eta");
        };
        assert!(l.secondary_terminated() && l.pdf()[0] == fresh.pdf()[0] / 4.0);
        assert_eq!(b.eta, hero_eta);

        let mut l = fresh;
        let thin = Material::DispersiveThinDielectric { eta: eta.clone() };
        let Some(Bxdf::ThinDielectric(b)) = thin.bxdf_for_path(&c, &mut l) else {
            panic!("thin dielectric");
        };
        assert!(l.secondary_terminated());
        assert_eq!(b.eta, hero_eta);

        let rough = Material::DispersiveDielectric {
            eta: eta.clone(),
            roughness: Roughness::constant(0.3, 0.3, true),
        };
        let mut l = fresh;
        let Some(Bxdf::DispersiveDielectric(b)) = rough.bxdf_for_path(&c, &mut l) else {
            panic!("a rough dispersive dielectric keeps every lane");
        };
        assert_eq!(l, fresh);
        for k in 0..4 {
            assert_eq!(b.eta[k], eta.eval(fresh.lambda()[k]));
        }
        // After an earlier termination it is a plain rough dielectric for the hero.
        let mut l = fresh;
        l.terminate_secondary();
        assert!(matches!(
            rough.bxdf_for_path(&c, &mut l),
            Some(Bxdf::Dielectric(_))
        ));

        let plain = Material::Dielectric {
            eta: 1.5,
            roughness: Roughness::constant(0.0, 0.0, true),
        };
        let mut l = fresh;
        assert!(matches!(
            plain.bxdf_for_path(&c, &mut l),
            Some(Bxdf::Dielectric(_))
        ));
        assert_eq!(l, fresh);
    }

    fn normal_mapped(texel: [f32; 3]) -> Perturbed {
        Perturbed {
            base: diffuse(0.5),
            by: Perturbation::normal_map(std::sync::Arc::new(crate::texture::TexImage {
                width: 1,
                height: 1,
                rgb: vec![texel],
                alpha: None,
            })),
        }
    }

    fn no_differentials() -> Differentials {
        unreachable!("a normal map needs no differentials")
    }

    /// A tilted surface whose dp/du is not orthogonal to its shading normal.
    fn hit() -> SurfaceHit {
        let n = Vec3::new(0.0, 0.6, 0.8);
        SurfaceHit {
            p: Vec3::ZERO,
            n,
            ns: n,
            uv: Vec2::new(0.3, 0.7),
            dpdu: Vec3::new(2.0, 0.5, 0.0),
        }
    }

    /// The map's texel is the normal in the frame (dp/du made orthogonal to n, n x that,
    /// n): the straight-up texel keeps n, a texel along +x gives the tangent's direction,
    /// and the returned tangent is orthogonal to the new normal. A texel pointing into
    /// the surface is turned to the geometric normal's side, and a texel of no direction
    /// keeps the surface's frame.
    #[test]
    fn normal_map_frame() {
        let h = hit();
        let t = (h.dpdu - h.n * h.n.dot(h.dpdu)).normalize();
        let (ns, dpdu) = normal_mapped([0.5, 0.5, 1.0]).shading_frame(&h, no_differentials);
        assert!(ns.abs_diff_eq(h.n, 1e-6), "{ns}");
        assert!(dpdu.abs_diff_eq(t, 1e-6), "{dpdu}");
        let (ns, dpdu) = normal_mapped([1.0, 0.5, 1.0]).shading_frame(&h, no_differentials);
        assert!(ns.abs_diff_eq((t + h.n).normalize(), 1e-6), "{ns}");
        // The tangent is the frame's x (not the raw dp/du) made orthogonal to the new
        // normal.
        assert!(dpdu.abs_diff_eq((t - h.n).normalize(), 1e-6), "{dpdu}");
        let (ns, dpdu) = normal_mapped([0.5, 1.0, 1.0]).shading_frame(&h, no_differentials);
        assert!(dpdu.abs_diff_eq(t, 1e-6), "{dpdu}");
        assert!(
            ns.abs_diff_eq((h.n.cross(t) + h.n).normalize(), 1e-6),
            "{ns}"
        );
        let (ns, _) = normal_mapped([0.5, 0.5, 0.0]).shading_frame(&h, no_differentials);
        assert!(ns.abs_diff_eq(h.n, 1e-6), "{ns}");
        let (ns, dpdu) = normal_mapped([0.5, 0.5, 0.5]).shading_frame(&h, no_differentials);
        assert_eq!((ns, dpdu), (h.ns, h.dpdu));
    }
}
