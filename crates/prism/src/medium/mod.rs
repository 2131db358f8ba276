//! Participating media (pbrt-v4 4th ed. chapter 11, and section 14.2 for sampling):
//! what a ray meets between surfaces. A medium answers two questions, the shape of
//! pbrt-v4's `SampleT_maj` design (after Miller et al. 2019, "A null-scattering path
//! integral formulation of light transport"):
//!
//! - along a ray segment, a sequence of **majorant segments** `(t_min, t_max,
//!   sigma_maj)`, each bounding the extinction over its stretch (a homogeneous medium
//!   has one, a grid medium one per majorant-grid cell its DDA visits);
//! - at a point, its **properties**: sigma_a, sigma_s, the emitted radiance `Le` and
//!   the phase function.
//!
//! [`sample_t_maj`] turns the segments into tentative collisions for delta and ratio
//! tracking. Grid media (module `volume`) plug in by implementing [`MediumModel`] and
//! adding a variant to [`Medium`] (and its majorant iterator to [`Majorants`]).

pub mod grid;
pub mod homogeneous;
pub mod phase;
pub mod rgbgrid;

pub use grid::{DensityMedium, GridMajorants};
pub use homogeneous::{HomogeneousMedium, SampledHomogeneous};
pub use phase::{PhaseFunction, PhaseSample};
pub use rgbgrid::RgbGridMedium;

use crate::geometry::Ray;
use crate::sampling::rng::SplitMix64;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::Vec3;

/// Index of a medium in `Scene::media` plus one; 0 is vacuum. Two bytes, so shapes can
/// carry their interface at no cost to the hot path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct MediumId(pub u16);

impl MediumId {
    pub const VACUUM: MediumId = MediumId(0);

    #[inline]
    pub fn is_vacuum(self) -> bool {
        self.0 == 0
    }

    /// The id of `Scene::media[i]`.
    #[inline]
    pub fn from_index(i: usize) -> MediumId {
        MediumId(i as u16 + 1)
    }

    /// The index into `Scene::media`, or `None` for vacuum.
    #[inline]
    pub fn index(self) -> Option<usize> {
        (self.0 as usize).checked_sub(1)
    }
}

/// The media on both sides of a surface (pbrt-v4's `MediumInterface`): `inside` is the
/// side opposite the geometric normal. A surface with the same medium on both sides is
/// no boundary and leaves a ray's medium unchanged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct MediumInterface {
    pub inside: MediumId,
    pub outside: MediumId,
}

impl MediumInterface {
    /// True if crossing the surface changes the medium.
    #[inline]
    pub fn is_transition(self) -> bool {
        self.inside != self.outside
    }

    /// The medium a ray leaving the surface in direction `w` enters, given the geometric
    /// normal `n` and the medium `current` the arriving ray was in (kept if the surface is
    /// no boundary).
    #[inline]
    pub fn medium_towards(self, n: Vec3, w: Vec3, current: MediumId) -> MediumId {
        if !self.is_transition() {
            current
        } else if w.dot(n) > 0.0 {
            self.outside
        } else {
            self.inside
        }
    }
}

/// A medium's coefficients at a point (per unit distance), for the sampled wavelengths.
#[derive(Clone, Copy, Debug)]
pub struct MediumProperties {
    pub sigma_a: SampledSpectrum,
    pub sigma_s: SampledSpectrum,
    /// Emitted radiance; the source term is sigma_a * Le.
    pub le: SampledSpectrum,
    pub phase: PhaseFunction,
}

/// A stretch `[t_min, t_max)` of a ray (distances along a unit direction) over which
/// `sigma_maj` bounds the medium's extinction at every wavelength.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MajorantSegment {
    pub t_min: f32,
    pub t_max: f32,
    pub sigma_maj: SampledSpectrum,
}

/// What a medium implementation provides (pbrt-v4's `Medium` interface).
pub trait MediumModel {
    type Majorants<'a>: Iterator<Item = MajorantSegment>
    where
        Self: 'a;

    /// The majorant segments along the ray `o + t d` (unit `d`) for t in [0, t_max),
    /// in order; stretches without medium are left out.
    fn majorants<'a>(
        &'a self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        lambda: &SampledWavelengths,
    ) -> Self::Majorants<'a>;

    /// Coefficients, emission and phase function at `p`.
    fn properties(&self, p: Vec3, lambda: &SampledWavelengths) -> MediumProperties;

    /// True if the medium emits anywhere (the integrator skips `Le` otherwise).
    fn is_emissive(&self) -> bool;

    /// The distance of the first tentative collision `sample_t_maj` draws from `u`, if
    /// the medium can tell it in advance and every collision there is real (a
    /// homogeneous medium, whose majorant is its extinction): surfaces beyond it cannot
    /// matter unless a (rare, round-off) null collision lets the walk go on. Infinity
    /// if unknown.
    #[inline]
    fn first_collision(&self, _u: f32, _lambda: &SampledWavelengths) -> f32 {
        f32::INFINITY
    }

    /// The extinction, if it is the same everywhere the medium is (a homogeneous
    /// medium): shadow rays then take the transmittance exp(-sigma_t d) in closed form
    /// instead of ratio tracking, whose estimate with the majorant equal to sigma_t is
    /// 0 or 1. A medium that returns it must fill every ray's whole extent with it:
    /// `sample_t_maj` then takes the single majorant segment [0, t_max) at this
    /// extinction without asking `majorants`.
    #[inline]
    fn uniform_extinction(&self, _lambda: &SampledWavelengths) -> Option<SampledSpectrum> {
        None
    }
}

/// The media prism renders: a closed set dispatched statically.
#[derive(Clone, Debug)]
pub enum Medium {
    Homogeneous(HomogeneousMedium),
    /// `uniformgrid`, `nanovdb` and `cloud`.
    Density(Box<DensityMedium>),
    Rgb(Box<RgbGridMedium>),
    /// A homogeneous medium evaluated at a path's wavelengths (`Medium::at_wavelengths`;
    /// never in a scene).
    Sampled(SampledHomogeneous),
}

impl Medium {
    /// Where the medium may emit, as the image of the unit cube, and the resolution of
    /// its emission data; None if it emits nothing or has no bounds of its own (a
    /// homogeneous medium fills whatever its interfaces enclose).
    pub fn emission_region(&self) -> Option<(crate::geometry::Transform, glam::IVec3)> {
        match self {
            Medium::Homogeneous(_) | Medium::Sampled(_) => None,
            Medium::Density(m) => m.emission_region(),
            Medium::Rgb(m) => m.emission_region(),
        }
    }
}

impl Medium {
    /// The medium with its spectra evaluated at `lambda`, if that saves work (a
    /// homogeneous medium, looked up several times a bounce); valid for `lambda` only.
    #[inline]
    pub fn at_wavelengths(&self, lambda: &SampledWavelengths) -> Option<Medium> {
        match self {
            Medium::Homogeneous(m) => Some(Medium::Sampled(m.at_wavelengths(lambda))),
            _ => None,
        }
    }
}

impl Medium {
    /// The extinction per unit density at `lambda`, for the media whose extinction is a
    /// density times a spectrum, sigma_t(p, lambda) = `density_at(p)` times this: the
    /// homogeneous media (density 1) and the density grids; None for RGB grids, whose
    /// spectrum varies from voxel to voxel.
    #[inline]
    pub fn extinction_per_density(&self, lambda: &SampledWavelengths) -> Option<SampledSpectrum> {
        match self {
            Medium::Homogeneous(_) | Medium::Sampled(_) => self.uniform_extinction(lambda),
            Medium::Density(m) => Some(m.extinction_per_density(lambda)),
            Medium::Rgb(_) => None,
        }
    }

    /// The scattering coefficient per unit density, for the media
    /// `extinction_per_density` admits.
    #[inline]
    pub fn scattering_per_density(&self, lambda: &SampledWavelengths) -> Option<SampledSpectrum> {
        match self {
            Medium::Homogeneous(_) | Medium::Sampled(_) => {
                Some(self.properties(Vec3::ZERO, lambda).sigma_s)
            }
            Medium::Density(m) => Some(m.scattering_per_density(lambda)),
            Medium::Rgb(_) => None,
        }
    }

    /// The density factor of `extinction_per_density` at `p` (1 in a homogeneous medium).
    #[inline]
    pub fn density_at(&self, p: Vec3) -> f32 {
        match self {
            Medium::Density(m) => m.density_at(p),
            _ => 1.0,
        }
    }
}

/// Quadrature steps per majorant segment in `density_steps`.
pub const DENSITY_STEPS_PER_CELL: usize = 4;

/// The density of `m` along `ray` up to `len`, for a numerical integral by the midpoint
/// rule: `f(t0, t1, p, density)` for consecutive steps [t0, t1], `DENSITY_STEPS_PER_CELL`
/// per cell of the majorant grid (the cells pbrt-v4's DDA walks) at the offset `jitter`
/// in [0, 1) within each step, and once with density 0 over each stretch whose majorant
/// is zero. The caller integrates a homogeneous medium (density 1) in closed form.
pub fn density_steps(
    m: &Medium,
    ray: &Ray,
    len: f32,
    jitter: f32,
    lambda: &SampledWavelengths,
    mut f: impl FnMut(f32, f32, Vec3, f32),
) {
    for seg in m.majorants(ray.o, ray.d, len, lambda) {
        let (a, b) = (seg.t_min.max(0.0), seg.t_max.min(len));
        if !(b > a) {
            continue;
        }
        if seg.sigma_maj.max_component() <= 0.0 {
            f(a, b, ray.o + ray.d * a, 0.0);
            continue;
        }
        let h = (b - a) / DENSITY_STEPS_PER_CELL as f32;
        for k in 0..DENSITY_STEPS_PER_CELL {
            let t = a + (k as f32 + jitter) * h;
            let p = ray.o + ray.d * t;
            f(a + k as f32 * h, a + (k + 1) as f32 * h, p, m.density_at(p));
        }
    }
}

/// The majorant iterator of any [`Medium`].
pub enum Majorants<'a> {
    Homogeneous(<HomogeneousMedium as MediumModel>::Majorants<'a>),
    Grid(GridMajorants<'a>),
}

impl Iterator for Majorants<'_> {
    type Item = MajorantSegment;
    #[inline]
    fn next(&mut self) -> Option<MajorantSegment> {
        match self {
            Majorants::Homogeneous(it) => it.next(),
            Majorants::Grid(it) => it.next(),
        }
    }
}

impl MediumModel for Medium {
    type Majorants<'a> = Majorants<'a>;

    #[inline]
    fn majorants<'a>(
        &'a self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        lambda: &SampledWavelengths,
    ) -> Majorants<'a> {
        match self {
            Medium::Homogeneous(m) => Majorants::Homogeneous(m.majorants(o, d, t_max, lambda)),
            Medium::Sampled(m) => Majorants::Homogeneous(m.majorants(o, d, t_max, lambda)),
            Medium::Density(m) => Majorants::Grid(m.majorants(o, d, t_max, lambda)),
            Medium::Rgb(m) => Majorants::Grid(m.majorants(o, d, t_max, lambda)),
        }
    }

    #[inline]
    fn properties(&self, p: Vec3, lambda: &SampledWavelengths) -> MediumProperties {
        match self {
            Medium::Homogeneous(m) => m.properties(p, lambda),
            Medium::Sampled(m) => m.properties(p, lambda),
            Medium::Density(m) => m.properties(p, lambda),
            Medium::Rgb(m) => m.properties(p, lambda),
        }
    }

    fn is_emissive(&self) -> bool {
        match self {
            Medium::Homogeneous(m) => m.is_emissive(),
            Medium::Sampled(m) => m.is_emissive(),
            Medium::Density(m) => m.is_emissive(),
            Medium::Rgb(m) => m.is_emissive(),
        }
    }

    #[inline]
    fn uniform_extinction(&self, lambda: &SampledWavelengths) -> Option<SampledSpectrum> {
        match self {
            Medium::Homogeneous(m) => m.uniform_extinction(lambda),
            Medium::Sampled(m) => m.uniform_extinction(lambda),
            Medium::Density(_) | Medium::Rgb(_) => None,
        }
    }

    #[inline]
    fn first_collision(&self, u: f32, lambda: &SampledWavelengths) -> f32 {
        match self {
            Medium::Homogeneous(m) => m.first_collision(u, lambda),
            Medium::Sampled(m) => m.first_collision(u, lambda),
            Medium::Density(_) | Medium::Rgb(_) => f32::INFINITY,
        }
    }
}

/// exp(-sigma dt) per wavelength: the transmittance of a stretch `dt` (which may be
/// infinite) of constant extinction `sigma`, with a zero coefficient transmitting fully.
/// Evaluated in SIMD lanes: 2^n times a degree-6 Taylor polynomial of e^g on
/// |g| <= ln(2) / 2 (relative error below 2e-7), since the scalar `expf` of each lane
/// showed up in profiles of foggy scenes.
#[inline]
pub fn transmittance(sigma: SampledSpectrum, dt: f32) -> SampledSpectrum {
    use glam::Vec4;
    let x = sigma.0 * -dt;
    // 0 * inf (no extinction over an infinite stretch) transmits everything.
    let x = Vec4::select(x.is_nan_mask(), Vec4::ZERO, x);
    let underflow = x.cmplt(Vec4::splat(-87.0));
    let x = x.max(Vec4::splat(-87.0)).min(Vec4::splat(88.0));
    let n = (x * std::f32::consts::LOG2_E).round();
    // Cody-Waite: ln 2 in two parts, so n ln 2 is exact for |n| <= 128.
    let g = (x - n * 0.693_145_75) - n * 1.428_606_8e-6;
    let p = Vec4::ONE
        + g * (Vec4::ONE
            + g * (Vec4::splat(1.0 / 2.0)
                + g * (Vec4::splat(1.0 / 6.0)
                    + g * (Vec4::splat(1.0 / 24.0)
                        + g * (Vec4::splat(1.0 / 120.0) + g * Vec4::splat(1.0 / 720.0))))));
    let bits: glam::IVec4 = (n.as_ivec4() + glam::IVec4::splat(127)) << 23i32;
    let scale = Vec4::from_array(bits.to_array().map(|b| f32::from_bits(b as u32)));
    SampledSpectrum(Vec4::select(underflow, Vec4::ZERO, p * scale))
}

/// An exponential free-flight distance of density sigma exp(-sigma t) from `u`
/// (1 - u keeps the log finite for u in [0, 1)).
#[inline]
pub fn free_flight(u: f32, sigma: f32) -> f32 {
    -(1.0 - u).ln() / sigma
}

/// A tentative collision found by [`sample_t_maj`].
#[derive(Clone, Copy, Debug)]
pub struct MajorantCollision {
    pub p: Vec3,
    /// Distance along the (normalised) ray.
    pub t: f32,
    pub props: MediumProperties,
    pub sigma_maj: SampledSpectrum,
    /// Majorant transmittance from the previous collision (or the ray's start) to here.
    pub t_maj: SampledSpectrum,
}

/// pbrt-v4's `SampleT_maj` (4th ed. section 14.2.1): samples tentative collisions along
/// `o + t d` for t in [0, t_max) (`d` need not be unit; t_max is in units of `d`) with
/// density sigma_maj[0] exp(-sigma_maj[0] t) per majorant segment, the first from `u`
/// and the next from `rng`. At each, `callback` gets the collision and the generator and
/// returns whether to go on. Returns the majorant transmittance from the last collision
/// to the end (ONE if the callback stopped the walk).
#[inline]
pub fn sample_t_maj<M: MediumModel>(
    medium: &M,
    o: Vec3,
    d: Vec3,
    t_max: f32,
    mut u: f32,
    rng: &mut SplitMix64,
    lambda: &SampledWavelengths,
    mut callback: impl FnMut(&MajorantCollision, &mut SplitMix64) -> bool,
) -> SampledSpectrum {
    let len = d.length();
    let t_max = t_max * len;
    let d = d / len;
    let mut t_maj = SampledSpectrum::ONE;
    // A medium of uniform extinction has one majorant segment, [0, t_max) at that
    // extinction: it is made here, so that the majorant iterator (an enum as large as
    // the grid's DDA state) is only built for other media; moving it through the stack
    // stalled the homogeneous case on store forwarding (perf annotate of cornell-fog).
    let mut single = medium
        .uniform_extinction(lambda)
        .map(|sigma_maj| MajorantSegment {
            t_min: 0.0,
            t_max,
            sigma_maj,
        });
    debug_assert!(single.is_none_or(|s| {
        let mut it = medium.majorants(o, d, t_max, lambda);
        it.next()
            .is_some_and(|m| (m.t_min, m.t_max, m.sigma_maj) == (s.t_min, s.t_max, s.sigma_maj))
            && it.next().is_none()
    }));
    let mut segments = match single {
        Some(_) => None,
        None => Some(medium.majorants(o, d, t_max, lambda)),
    };
    loop {
        let seg = match (single.take(), segments.as_mut()) {
            (Some(seg), _) => seg,
            (None, Some(it)) => match it.next() {
                Some(seg) => seg,
                None => break,
            },
            (None, None) => break,
        };
        let sigma0 = seg.sigma_maj[0];
        if sigma0 <= 0.0 {
            // No collisions here (pbrt-v4: the hero wavelength sees none); the other
            // wavelengths' majorant transmittance still accrues.
            t_maj *= transmittance(seg.sigma_maj, seg.t_max.min(t_max) - seg.t_min);
            continue;
        }
        let mut t_min = seg.t_min;
        loop {
            let t = t_min + free_flight(u, sigma0);
            u = rng.uniform();
            let seg_end = seg.t_max.min(t_max);
            if t >= seg_end {
                t_maj *= transmittance(seg.sigma_maj, seg_end - t_min);
                break;
            }
            t_maj *= transmittance(seg.sigma_maj, t - t_min);
            let p = o + d * t;
            let c = MajorantCollision {
                p,
                t,
                props: medium.properties(p, lambda),
                sigma_maj: seg.sigma_maj,
                t_maj,
            };
            if !callback(&c, rng) {
                return SampledSpectrum::ONE;
            }
            t_maj = SampledSpectrum::ONE;
            t_min = t;
        }
    }
    t_maj
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::Spectrum;

    fn medium(sigma_t: f32) -> Medium {
        Medium::Homogeneous(HomogeneousMedium::new(
            Spectrum::Constant(sigma_t * 0.5),
            Spectrum::Constant(sigma_t * 0.5),
            1.0,
            Spectrum::Constant(0.0),
            0.0,
            PhaseFunction::Isotropic,
        ))
    }

    /// `sample_t_maj` makes the single segment of a medium of uniform extinction itself
    /// instead of asking its iterator: the two must agree.
    #[test]
    fn uniform_extinction_is_the_single_majorant_segment() {
        let lambda = SampledWavelengths::sample_visible(0.3);
        let m = medium(0.7);
        let sampled = m.at_wavelengths(&lambda).unwrap();
        for m in [&m, &sampled] {
            let sigma = m.uniform_extinction(&lambda).unwrap();
            let segs: Vec<_> = m
                .majorants(Vec3::ZERO, Vec3::X, 2.5, &lambda)
                .map(|s| (s.t_min, s.t_max, s.sigma_maj))
                .collect();
            assert_eq!(segs, vec![(0.0, 2.5, sigma)]);
        }
    }

    #[test]
    fn transmittance_matches_exp_and_handles_the_extremes() {
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            let x = -100.0 * i as f32 / 20_000.0;
            let t = transmittance(SampledSpectrum::new([1.0, 0.5, 0.25, 2.0]), -x);
            for (k, s) in [1.0f64, 0.5, 0.25, 2.0].iter().enumerate() {
                // Against the exact exponential of the f32 product the lanes see.
                let e = ((x * *s as f32) as f64).exp();
                if e > 1e-37 {
                    worst = worst.max((t[k] as f64 - e).abs() / e);
                } else {
                    assert!(t[k] as f64 <= 1e-37);
                }
            }
        }
        assert!(worst < 5e-7, "relative error {worst}");
        let t = transmittance(SampledSpectrum::new([0.0, 1.0, 0.0, 3.0]), f32::INFINITY);
        assert_eq!(t.to_array(), [1.0, 0.0, 1.0, 0.0]);
        assert_eq!(
            transmittance(SampledSpectrum::splat(2.0), 0.0),
            SampledSpectrum::ONE
        );
    }

    #[test]
    fn interface_picks_the_side_and_keeps_the_medium_of_non_boundaries() {
        let (a, b, c) = (MediumId(1), MediumId(2), MediumId(3));
        let mi = MediumInterface {
            inside: a,
            outside: b,
        };
        assert_eq!(mi.medium_towards(Vec3::Z, Vec3::Z, c), b);
        assert_eq!(mi.medium_towards(Vec3::Z, -Vec3::Z, c), a);
        let same = MediumInterface {
            inside: a,
            outside: a,
        };
        assert_eq!(same.medium_towards(Vec3::Z, Vec3::Z, c), c);
        assert_eq!(MediumId::VACUUM.index(), None);
        assert_eq!(MediumId(1).index(), Some(0));
    }

    #[test]
    fn free_flight_probability_is_the_transmittance() {
        // The walk passes t_max without a collision with probability exp(-sigma t_max).
        // Over n = 200000 walks the fraction's standard error is
        // sqrt(T (1 - T) / n) < 1.2e-3; allow 4 of them.
        let m = medium(0.7);
        let lambda = SampledWavelengths::sample_visible(0.5);
        let mut rng = SplitMix64::new(42);
        let n = 200_000;
        let t_max = 2.0f32;
        let mut escaped = 0;
        for _ in 0..n {
            let u = rng.uniform();
            let mut hit = false;
            // A ray direction of length 2 halves the parameter range in distance terms.
            let tm = sample_t_maj(
                &m,
                Vec3::ZERO,
                Vec3::X * 2.0,
                t_max / 2.0,
                u,
                &mut rng,
                &lambda,
                |_, _| {
                    hit = true;
                    false
                },
            );
            if !hit {
                escaped += 1;
                assert!((tm[0] - (-0.7f32 * t_max).exp()).abs() < 1e-5);
            }
        }
        let f = escaped as f64 / n as f64;
        let expect = (-0.7f64 * t_max as f64).exp();
        assert!((f - expect).abs() < 4.0 * 1.2e-3, "{f} vs {expect}");
    }

    #[test]
    fn ratio_tracking_estimates_the_transmittance() {
        // Ratio tracking with a majorant twice the extinction (half of the collisions are
        // null): mean of the product of (1 - sigma_t / sigma_maj) factors.
        // Standard error measured from the samples; allow 4.
        struct Doubled(Medium);
        impl MediumModel for Doubled {
            type Majorants<'a> = Majorants<'a>;
            fn majorants<'a>(
                &'a self,
                o: Vec3,
                d: Vec3,
                t: f32,
                l: &SampledWavelengths,
            ) -> Majorants<'a> {
                let mut it = self.0.majorants(o, d, t, l);
                let s = it.next().unwrap();
                Majorants::Homogeneous(
                    Some(MajorantSegment {
                        sigma_maj: s.sigma_maj * 2.0,
                        ..s
                    })
                    .into_iter(),
                )
            }
            fn properties(&self, p: Vec3, l: &SampledWavelengths) -> MediumProperties {
                self.0.properties(p, l)
            }
            fn is_emissive(&self) -> bool {
                false
            }
        }
        let m = Doubled(medium(0.9));
        let lambda = SampledWavelengths::sample_visible(0.5);
        let mut rng = SplitMix64::new(7);
        let n = 100_000;
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let u = rng.uniform();
            let mut tr = 1.0f32;
            sample_t_maj(
                &m,
                Vec3::ZERO,
                Vec3::Y,
                1.5,
                u,
                &mut rng,
                &lambda,
                |c, _| {
                    let st = c.props.sigma_a[0] + c.props.sigma_s[0];
                    tr *= 1.0 - st / c.sigma_maj[0];
                    true
                },
            );
            s += tr as f64;
            s2 += (tr * tr) as f64;
        }
        let mean = s / n as f64;
        let se = ((s2 / n as f64 - mean * mean) / n as f64).sqrt();
        let expect = (-0.9f64 * 1.5).exp();
        assert!(
            (mean - expect).abs() < 4.0 * se,
            "{mean} vs {expect} (se {se})"
        );
    }
}
