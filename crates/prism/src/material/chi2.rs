//! Statistical verification of BxDF sampling (test-only): Pearson's chi-square
//! goodness-of-fit test of `sample_f` against `pdf`, in the manner of the chi-square
//! tests of Mitsuba and of pbrt-v3/v4's `bsdfs_test.cpp` (pbrt-v4 section 9.1 relies
//! on `pdf` and `sample_f` agreeing exactly, which is what this checks).
//!
//! The sphere is binned uniformly in (theta, phi) (40 x 80 bins); each bin's
//! expected count is the pdf integrated over it by adaptive Gauss-Legendre
//! cubature. Samples that the sampler fails to return form one more cell, whose
//! expected count is the pdf's missing mass. Cells expected to hold fewer than 5
//! samples are pooled, and the p-value comes from the regularized upper incomplete
//! gamma function. Each test (1,000,000 samples, fixed seed) is rejected at
//! significance 0.01, Sidak-corrected over every chi-square test in the crate
//! (`NUM_CHI2_TESTS`), so the suite as a whole has a 1% false-alarm rate.

use super::bxdf::{Bxdf, TransportMode};
use super::conductor::ConductorBxdf;
use super::dielectric::DielectricBxdf;
use super::diffuse::DiffuseBxdf;
use super::diffuse_transmission::DiffuseTransmissionBxdf;
use super::layered::{henyey_greenstein, sample_henyey_greenstein};
use super::microfacet::TrowbridgeReitz;
use crate::spectrum::SampledSpectrum;
use glam::{Vec2, Vec3};
use std::f64::consts::PI;

/// Number of chi-square tests expected to pass across the crate; the Sidak
/// correction divides the suite-wide significance among them. Update it when
/// adding chi-square tests (13 of them are the shapes' sampling tests, 4 the image
/// infinite light's, 1 the spherical-triangle map's).
pub const NUM_CHI2_TESTS: usize = 60;

/// Suite-wide significance level.
pub const SIGNIFICANCE: f64 = 0.01;

/// Per-test rejection threshold 1 - (1 - 0.01)^(1/N).
pub fn sidak_threshold() -> f64 {
    1.0 - (1.0 - SIGNIFICANCE).powf(1.0 / NUM_CHI2_TESTS as f64)
}

/// The crate's PCG32 (`sampling::rng`), with the (seed, stream) argument order and the
/// method names these tests were written with: fixed-seed statistical tests need a
/// generator that is reproducible across platforms.
#[derive(Clone, Debug)]
pub struct Pcg32(crate::sampling::Pcg32);

impl Pcg32 {
    pub fn new(seed: u64, stream: u64) -> Self {
        Self(crate::sampling::Pcg32::new(stream, seed))
    }

    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        self.0.next_u32()
    }

    /// Uniform in [0, 1): the top 24 bits, so the result is exact and never 1.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        self.0.uniform()
    }

    #[inline]
    pub fn next_vec2(&mut self) -> Vec2 {
        let x = self.next_f32();
        Vec2::new(x, self.next_f32())
    }
}

/// ln Gamma(x) for x > 0: shift up to x >= 10 by the recurrence, then Stirling's
/// series, which there is accurate to about 1e-13.
pub fn ln_gamma(x: f64) -> f64 {
    let mut x = x;
    let mut shift = 0.0;
    while x < 10.0 {
        shift -= x.ln();
        x += 1.0;
    }
    let inv = 1.0 / x;
    let inv2 = inv * inv;
    let series = inv * (1.0 / 12.0 - inv2 * (1.0 / 360.0 - inv2 * (1.0 / 1260.0 - inv2 / 1680.0)));
    shift + (x - 0.5) * x.ln() - x + 0.5 * (2.0 * PI).ln() + series
}

/// Regularized upper incomplete gamma Q(a, x) = Gamma(a, x) / Gamma(a): the power
/// series for P below x = a + 1, where it converges fast, and a Lentz-evaluated
/// continued fraction above.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefactor = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        (1.0 - sum * log_prefactor.exp()).max(0.0)
    } else {
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (log_prefactor.exp() * h).clamp(0.0, 1.0)
    }
}

/// Pearson's statistic over cells, pooling cells expected below 5 (where the
/// chi-square approximation breaks down), and its degrees of freedom.
pub fn chi2_statistic(observed: &[f64], expected: &[f64]) -> (f64, usize) {
    let mut cells: Vec<(f64, f64)> = expected
        .iter()
        .copied()
        .zip(observed.iter().copied())
        .collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut chi2, mut n_cells) = (0.0, 0usize);
    let (mut pool_e, mut pool_o) = (0.0, 0.0);
    let mut last: Option<(f64, f64)> = None;
    for (e, o) in cells {
        pool_e += e;
        pool_o += o;
        if pool_e >= 5.0 {
            chi2 += (pool_o - pool_e).powi(2) / pool_e;
            n_cells += 1;
            last = Some((pool_e, pool_o));
            pool_e = 0.0;
            pool_o = 0.0;
        }
    }
    if pool_e > 0.0 || pool_o > 0.0 {
        // Ascending order means leftovers only occur at the very end if everything
        // was tiny; fold them into the last emitted cell.
        match last {
            Some((le, lo)) => {
                chi2 -= (lo - le).powi(2) / le;
                let (e, o) = (le + pool_e, lo + pool_o);
                chi2 += (o - e).powi(2) / e;
            }
            None if pool_e > 0.0 => {
                chi2 += (pool_o - pool_e).powi(2) / pool_e;
                n_cells += 1;
            }
            None => return (f64::INFINITY, 1),
        }
    }
    (chi2, n_cells.saturating_sub(1).max(1))
}

/// Upper-tail probability of the chi-square distribution.
pub fn chi2_p_value(chi2: f64, dof: usize) -> f64 {
    if !chi2.is_finite() {
        return 0.0;
    }
    gamma_q(0.5 * dof as f64, 0.5 * chi2)
}

/// Gauss-Legendre nodes and weights on [-1, 1], by Newton iteration on P_n from
/// the usual asymptotic initial guesses. Open rules never evaluate bin edges,
/// where pdfs are often discontinuous (the horizon) or cut off.
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                // Three-term recurrence for P_n(x) and its derivative.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                let pn = if n == 0 { 1.0 } else { p1 };
                let pn1 = if n == 1 { 1.0 } else { p0 };
                dp = n as f64 * (x * pn - pn1) / (x * x - 1.0);
                let dx = pn / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// A (theta, phi) grid over the sphere whose per-bin integrals use adaptive
/// Gauss-Legendre cubature. Adaptivity matters: microfacet pdfs jump along curves
/// inside bins (e.g. where a refraction half vector crosses the horizon and stops
/// being a valid microfacet normal), and fixed rules converge slowly there.
#[derive(Clone, Copy, Debug)]
pub struct SphereGrid {
    pub n_theta: usize,
    pub n_phi: usize,
    /// Quadrature nodes per axis in each (sub)cell.
    pub quad: usize,
    /// Absolute error tolerance per bin, as a fraction of the sphere's total mass.
    pub tol: f64,
    /// Maximum number of quadtree subdivisions of a bin.
    pub max_depth: u32,
}

impl SphereGrid {
    pub fn new(n_theta: usize, n_phi: usize, quad: usize) -> Self {
        Self {
            n_theta,
            n_phi,
            quad,
            tol: 2e-8,
            max_depth: 7,
        }
    }

    pub fn n_bins(&self) -> usize {
        self.n_theta * self.n_phi
    }

    #[inline]
    pub fn bin(&self, w: Vec3) -> usize {
        let theta = (w.z as f64).clamp(-1.0, 1.0).acos();
        let mut phi = (w.y as f64).atan2(w.x as f64);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let it = ((theta / PI * self.n_theta as f64) as usize).min(self.n_theta - 1);
        let ip = ((phi / (2.0 * PI) * self.n_phi as f64) as usize).min(self.n_phi - 1);
        it * self.n_phi + ip
    }

    /// Integral of `f` over each bin, with respect to solid angle.
    pub fn bin_integrals(&self, f: impl Fn(Vec3) -> f32) -> Vec<f64> {
        let (dt, dp) = (PI / self.n_theta as f64, 2.0 * PI / self.n_phi as f64);
        let rule = gauss_legendre(self.quad);
        let cell = |t0: f64, t1: f64, p0: f64, p1: f64| -> f64 {
            let (ht, hp) = (0.5 * (t1 - t0), 0.5 * (p1 - p0));
            let mut s = 0.0;
            for &(xa, wa) in &rule {
                let (st, ct) = (t0 + ht * (xa + 1.0)).sin_cos();
                for &(xb, wb) in &rule {
                    let (sp, cp) = (p0 + hp * (xb + 1.0)).sin_cos();
                    let w = Vec3::new((st * cp) as f32, (st * sp) as f32, ct as f32);
                    s += wa * wb * st * f(w) as f64;
                }
            }
            s * ht * hp
        };
        let mut out = vec![0.0; self.n_bins()];
        for it in 0..self.n_theta {
            for ip in 0..self.n_phi {
                let (t0, p0) = (it as f64 * dt, ip as f64 * dp);
                let whole = cell(t0, t0 + dt, p0, p0 + dp);
                out[it * self.n_phi + ip] = refine(
                    &cell,
                    t0,
                    t0 + dt,
                    p0,
                    p0 + dp,
                    whole,
                    self.tol,
                    self.max_depth,
                );
            }
        }
        out
    }

    pub fn integrate(&self, f: impl Fn(Vec3) -> f32) -> f64 {
        self.bin_integrals(f).iter().sum()
    }
}

/// Quadtree refinement: accept the four children's sum when it agrees with the
/// parent's estimate, else recurse with the tolerance shared among the children.
#[allow(clippy::too_many_arguments)]
fn refine(
    cell: &impl Fn(f64, f64, f64, f64) -> f64,
    t0: f64,
    t1: f64,
    p0: f64,
    p1: f64,
    whole: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let (tm, pm) = (0.5 * (t0 + t1), 0.5 * (p0 + p1));
    let quads = [
        (t0, tm, p0, pm),
        (t0, tm, pm, p1),
        (tm, t1, p0, pm),
        (tm, t1, pm, p1),
    ];
    let parts = quads.map(|(a, b, c, d)| cell(a, b, c, d));
    let sum: f64 = parts.iter().sum();
    if depth == 0 || (sum - whole).abs() <= tol {
        return sum;
    }
    quads
        .iter()
        .zip(parts)
        .map(|(&(a, b, c, d), part)| refine(cell, a, b, c, d, part, 0.5 * tol, depth - 1))
        .sum()
}

#[derive(Clone, Copy, Debug)]
pub struct Chi2Config {
    pub samples: usize,
    pub grid: SphereGrid,
    pub seed: u64,
}

impl Default for Chi2Config {
    fn default() -> Self {
        Self {
            samples: 1_000_000,
            grid: SphereGrid::new(40, 80, 6),
            seed: 0x5eed,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Chi2Result {
    pub chi2: f64,
    pub dof: usize,
    pub p_value: f64,
    /// Numerical integral of the pdf over the sphere.
    pub pdf_integral: f64,
    /// Fraction of sampling attempts that returned a direction.
    pub valid_fraction: f64,
}

/// Chi-square test of `sample(uc, u)` against the solid-angle density `pdf`.
pub fn chi2_test(
    cfg: &Chi2Config,
    mut sample: impl FnMut(f32, Vec2) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f32,
) -> Chi2Result {
    let grid = cfg.grid;
    let mut rng = Pcg32::new(cfg.seed, 0xda3e_39cb);
    let mut observed = vec![0.0f64; grid.n_bins() + 1];
    let mut valid = 0usize;
    for _ in 0..cfg.samples {
        let uc = rng.next_f32();
        let u = rng.next_vec2();
        if let Some(w) = sample(uc, u) {
            observed[grid.bin(w)] += 1.0;
            valid += 1;
        }
    }
    let n = cfg.samples as f64;
    observed[grid.n_bins()] = n - valid as f64;

    let mut expected = grid.bin_integrals(pdf);
    let pdf_integral: f64 = expected.iter().sum();
    expected.iter_mut().for_each(|e| *e *= n);
    expected.push((n * (1.0 - pdf_integral)).max(0.0));

    let (chi2, dof) = chi2_statistic(&observed, &expected);
    Chi2Result {
        chi2,
        dof,
        p_value: chi2_p_value(chi2, dof),
        pdf_integral,
        valid_fraction: valid as f64 / n,
    }
}

/// Result of `check_bxdf`: the chi-square outcome plus the consistency of each
/// sample's returned f and pdf with `Bxdf::f` and `Bxdf::pdf`.
#[derive(Clone, Copy, Debug)]
pub struct BxdfCheck {
    pub chi2: Chi2Result,
    /// Samples whose f or pdf disagreed with the evaluation methods.
    pub mismatches: usize,
    pub worst_rel_error: f32,
    /// Monte Carlo estimate of the directional albedo, mean of f |cos| / pdf.
    pub albedo: f64,
}

/// Chi-square test of a non-specular BxDF at `wo`, also checking that every
/// returned sample's f and pdf (and hence its weight f |cos| / pdf) match what
/// `f` and `pdf` evaluate for the same direction pair.
pub fn check_bxdf(bxdf: &Bxdf, wo: Vec3, mode: TransportMode, cfg: &Chi2Config) -> BxdfCheck {
    let mut mismatches = 0usize;
    let mut worst = 0.0f32;
    let mut weight_sum = 0.0f64;
    let rel = |a: f32, b: f32| (a - b).abs() / a.abs().max(b.abs()).max(1e-12);
    let chi2 = chi2_test(
        cfg,
        |uc, u| {
            let s = bxdf.sample_f(wo, uc, u, mode)?;
            assert!(
                !s.flags.is_specular(),
                "check_bxdf is for non-specular lobes"
            );
            let f = bxdf.f(wo, s.wi, mode);
            let p = bxdf.pdf(wo, s.wi, mode);
            let e = rel(f.max_component(), s.f.max_component()).max(rel(p, s.pdf));
            worst = worst.max(e);
            // Float round-off differs between the sampled and reconstructed half
            // vectors; real disagreements are orders of magnitude larger.
            if e > 1e-2 || s.pdf <= 0.0 || s.pdf.is_nan() || !s.f.is_finite() {
                mismatches += 1;
            }
            if s.pdf > 0.0 {
                weight_sum += (s.f.average() * s.wi.z.abs() / s.pdf) as f64;
            }
            Some(s.wi)
        },
        |wi| bxdf.pdf(wo, wi, mode),
    );
    BxdfCheck {
        chi2,
        mismatches,
        worst_rel_error: worst,
        albedo: weight_sum / cfg.samples as f64,
    }
}

/// A direction at polar angle `theta` and azimuth `phi` in the shading frame.
pub fn spherical(theta: f32, phi: f32) -> Vec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * cp, st * sp, ct)
}

fn assert_passes(name: &str, c: &BxdfCheck) {
    assert!(
        c.chi2.p_value > sidak_threshold(),
        "{name}: chi-square rejected: {c:?}"
    );
    assert_eq!(c.mismatches, 0, "{name}: sample/eval mismatch: {c:?}");
    assert!(
        c.chi2.pdf_integral <= 1.0 + 2e-3,
        "{name}: pdf integrates above 1: {c:?}"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn conductor(ax: f32, ay: f32) -> Bxdf {
        Bxdf::Conductor(ConductorBxdf::new(
            TrowbridgeReitz::new(ax, ay),
            SampledSpectrum::new([0.2, 0.4, 1.1, 1.5]),
            SampledSpectrum::new([3.6, 2.9, 2.2, 1.7]),
        ))
    }

    #[test]
    fn incomplete_gamma_known_values() {
        assert!((ln_gamma(5.0) - 24.0f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-12);
        for x in [0.1, 1.0, 3.0, 20.0] {
            // Q(1, x) = e^-x, and for 2 degrees of freedom p = e^(-chi2/2).
            assert!((gamma_q(1.0, x) - (-x).exp()).abs() < 1e-12);
            assert!((chi2_p_value(2.0 * x, 2) - (-x).exp()).abs() < 1e-12);
        }
        // Tabulated chi-square critical values at p = 0.01.
        assert!((chi2_p_value(23.209, 10) - 0.01).abs() < 1e-4);
        assert!((chi2_p_value(135.807, 100) - 0.01).abs() < 1e-4);
        assert!((chi2_p_value(6.635, 1) - 0.01).abs() < 1e-4);
    }

    #[test]
    fn gauss_legendre_is_exact_for_polynomials() {
        for n in [1usize, 3, 5, 8] {
            let rule = gauss_legendre(n);
            assert!((rule.iter().map(|r| r.1).sum::<f64>() - 2.0).abs() < 1e-12);
            // Exact up to degree 2n - 1: the integral of x^(2n-2) is 2 / (2n - 1).
            let d = 2 * n as i32 - 2;
            let s: f64 = rule.iter().map(|&(x, w)| w * x.powi(d)).sum();
            assert!((s - 2.0 / (d as f64 + 1.0)).abs() < 1e-12, "n {n}: {s}");
        }
    }

    #[test]
    fn pooling_merges_sparse_cells() {
        let (chi2, dof) =
            chi2_statistic(&[1.0, 2.0, 0.0, 10.0, 12.0], &[1.0, 1.0, 3.0, 10.0, 10.0]);
        // Cells 1+1+3 pool into one with E = 5, O = 3.
        assert_eq!(dof, 2);
        assert!((chi2 - (4.0 / 5.0 + 0.0 + 4.0 / 10.0)).abs() < 1e-12);
    }

    /// Significance 0.01 (Sidak-corrected): diffuse from both sides.
    #[test]
    fn chi2_diffuse() {
        let b = Bxdf::Diffuse(DiffuseBxdf::new(SampledSpectrum::splat(0.7)));
        for wo in [spherical(0.5, 0.3), spherical(2.6, 4.0)] {
            let c = check_bxdf(&b, wo, TransportMode::Radiance, &Chi2Config::default());
            assert_passes("diffuse", &c);
            assert!((c.chi2.pdf_integral - 1.0).abs() < 1e-3, "{c:?}");
            assert!((c.albedo - 0.7).abs() < 1e-4, "{c:?}");
        }
    }

    /// Diffuse transmission with unequal lobes, from both sides: the lobe choice by
    /// max component must match the pdf's lobe weights.
    #[test]
    fn chi2_diffuse_transmission() {
        let b = Bxdf::DiffuseTransmission(DiffuseTransmissionBxdf::new(
            SampledSpectrum::new([0.7, 0.5, 0.3, 0.6]),
            SampledSpectrum::new([0.2, 0.35, 0.1, 0.25]),
        ));
        for wo in [spherical(0.5, 0.3), spherical(2.6, 4.0)] {
            let c = check_bxdf(&b, wo, TransportMode::Radiance, &Chi2Config::default());
            assert_passes("diffuse transmission", &c);
            assert!((c.chi2.pdf_integral - 1.0).abs() < 1e-3, "{c:?}");
            // Directional albedo: the average over wavelengths of R + T. Each weight
            // is 0.7875 (reflection, p = 2/3) or 0.675, so one sample's standard
            // deviation is 0.053 and the mean's 5.3e-5 over 10^6; 4 of them allowed.
            let want = (2.1f64 + 0.9) / 4.0;
            assert!((c.albedo - want).abs() < 2.2e-4, "{c:?}");
        }
    }

    /// Henyey-Greenstein sampling against its density, forward, backward and
    /// isotropic (pbrt-v4's phase function, used inside the layered BxDFs).
    #[test]
    fn chi2_henyey_greenstein() {
        let wo = spherical(0.9, 1.3);
        for g in [0.6f32, -0.4, 0.0] {
            let r = chi2_test(
                &Chi2Config::default(),
                |_, u| Some(sample_henyey_greenstein(wo, g, u).0),
                |wi| henyey_greenstein(wo.dot(wi), g),
            );
            assert!(r.p_value > sidak_threshold(), "g {g}: {r:?}");
            assert!((r.pdf_integral - 1.0).abs() < 1e-3, "g {g}: {r:?}");
            assert_eq!(r.valid_fraction, 1.0);
            // The sampler's returned density is the phase function's value.
            let (wi, pdf) = sample_henyey_greenstein(wo, g, Vec2::new(0.3, 0.8));
            assert!((pdf - henyey_greenstein(wo.dot(wi), g)).abs() <= 1e-4 * pdf);
        }
    }

    fn chi2_conductor_case(ax: f32, ay: f32) {
        let wos = [
            spherical(0.1, 0.7),
            spherical(0.8, 2.0),
            spherical(1.45, 5.0),
            spherical(2.4, 1.0),
        ];
        let b = conductor(ax, ay);
        for wo in wos {
            let c = check_bxdf(&b, wo, TransportMode::Radiance, &Chi2Config::default());
            assert_passes(&format!("conductor {ax},{ay} wo {wo}"), &c);
            // Only reflections below the horizon go missing.
            assert!(
                (c.chi2.pdf_integral - c.chi2.valid_fraction).abs() < 2e-3,
                "{c:?}"
            );
        }
    }

    /// Significance 0.01 (Sidak-corrected), here and in the other chi2_ tests:
    /// rough conductors from near-normal to grazing, and from below.
    #[test]
    fn chi2_rough_conductor_alpha_0_2() {
        chi2_conductor_case(0.2, 0.2);
    }

    #[test]
    fn chi2_rough_conductor_alpha_0_5() {
        chi2_conductor_case(0.5, 0.5);
    }

    #[test]
    fn chi2_rough_conductor_anisotropic() {
        chi2_conductor_case(0.1, 0.4);
    }

    /// Rough dielectrics entering and leaving the denser medium, from both sides,
    /// including grazing, in both transport modes (the pdf must not depend on it).
    fn chi2_dielectric_case(eta: f32, alpha: f32) {
        let pi = std::f32::consts::PI;
        let wos = [
            spherical(0.5, 0.3),
            spherical(1.4, 2.5),
            spherical(pi - 0.6, 4.0),
            spherical(pi - 1.35, 1.2),
        ];
        let b = Bxdf::Dielectric(DielectricBxdf::new(eta, TrowbridgeReitz::isotropic(alpha)));
        for (i, wo) in wos.into_iter().enumerate() {
            let mode = if i % 2 == 0 {
                TransportMode::Radiance
            } else {
                TransportMode::Importance
            };
            let c = check_bxdf(&b, wo, mode, &Chi2Config::default());
            assert_passes(&format!("dielectric eta {eta} alpha {alpha} wo {wo}"), &c);
        }
    }

    #[test]
    fn chi2_rough_dielectric_eta_1_5_alpha_0_3() {
        chi2_dielectric_case(1.5, 0.3);
    }

    #[test]
    fn chi2_rough_dielectric_eta_1_5_alpha_0_6() {
        chi2_dielectric_case(1.5, 0.6);
    }

    #[test]
    fn chi2_rough_dielectric_inverse_eta_alpha_0_3() {
        chi2_dielectric_case(1.0 / 1.5, 0.3);
    }

    #[test]
    fn chi2_rough_dielectric_inverse_eta_alpha_0_6() {
        chi2_dielectric_case(1.0 / 1.5, 0.6);
    }

    /// Directional albedo two ways: Monte Carlo over `sample_f` weights, and
    /// cubature of f |cos| (which shares no code path with the sampler).
    fn albedo_two_ways(
        b: &Bxdf,
        wo: Vec3,
        mode: TransportMode,
        n: usize,
        seed: u64,
    ) -> (f64, f64, f64) {
        let mut rng = Pcg32::new(seed, 11);
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let (uc, u) = (rng.next_f32(), rng.next_vec2());
            if let Some(s) = b.sample_f(wo, uc, u, mode) {
                let w = (s.f.average() * s.wi.z.abs() / s.pdf) as f64;
                sum += w;
                sum2 += w * w;
            }
        }
        let mc = sum / n as f64;
        let sigma = ((sum2 / n as f64 - mc * mc).max(0.0) / n as f64).sqrt();
        let quad =
            SphereGrid::new(40, 80, 6).integrate(|wi| b.f(wo, wi, mode).average() * wi.z.abs());
        (mc, sigma, quad)
    }

    /// White furnace: with Fresnel ~ 1 a rough conductor may only lose energy (to
    /// masking, as it models no multiple scattering), never gain it.
    #[test]
    fn rough_conductor_white_furnace() {
        let eta = SampledSpectrum::splat(1e-4);
        let k = SampledSpectrum::splat(1e4);
        for c in [0.0f32, 0.3, 1.0] {
            assert!(super::super::fresnel::fr_complex(c, eta, k).min_component() > 0.9999);
        }
        for (ax, ay) in [(0.05, 0.05), (0.3, 0.3), (0.1, 0.6), (1.0, 1.0)] {
            let b = Bxdf::Conductor(ConductorBxdf::new(TrowbridgeReitz::new(ax, ay), eta, k));
            for theta in [0.0f32, 0.7, 1.3, 1.55] {
                let (mc, sigma, quad) = albedo_two_ways(
                    &b,
                    spherical(theta, 0.4),
                    TransportMode::Radiance,
                    200_000,
                    7,
                );
                let tag =
                    format!("alpha {ax},{ay} theta {theta}: mc {mc} +- {sigma}, quadrature {quad}");
                assert!(
                    mc <= 1.0 + 4.0 * sigma + 1e-4 && quad <= 1.0 + 1e-3,
                    "{tag}"
                );
                assert!((mc - quad).abs() <= 5.0 * sigma + 2e-3, "{tag}");
                // Nearly smooth at moderate angles: almost nothing is lost.
                if ax == 0.05 && theta <= 0.7 {
                    assert!(mc > 0.995, "{tag}");
                }
            }
        }
    }

    /// Rough dielectric energy: reflection + transmission in importance mode (where
    /// no 1/eta^2 is applied) is at most 1 and agrees with cubature of f |cos|, and
    /// the radiance-mode transmission weight is the importance one over eta^2.
    #[test]
    fn rough_dielectric_energy() {
        let mut rng = Pcg32::new(3, 5);
        for eta in [1.5f32, 1.0 / 1.5] {
            let b = Bxdf::Dielectric(DielectricBxdf::new(eta, TrowbridgeReitz::isotropic(0.3)));
            for theta in [0.2f32, 1.0, 2.0, 2.9] {
                let wo = spherical(theta, 0.0);
                let (mc, sigma, quad) =
                    albedo_two_ways(&b, wo, TransportMode::Importance, 200_000, 9);
                let tag = format!("eta {eta} theta {theta}: mc {mc} +- {sigma}, quadrature {quad}");
                assert!(
                    mc <= 1.0 + 4.0 * sigma + 1e-4 && quad <= 1.0 + 1e-3,
                    "{tag}"
                );
                assert!((mc - quad).abs() <= 5.0 * sigma + 2e-3, "{tag}");
                assert!(mc > 0.6, "{tag}");
                for _ in 0..10_000 {
                    let (uc, u) = (rng.next_f32(), rng.next_vec2());
                    let si = b.sample_f(wo, uc, u, TransportMode::Importance);
                    let sr = b.sample_f(wo, uc, u, TransportMode::Radiance);
                    if let (Some(si), Some(sr)) = (si, sr) {
                        let scale = if sr.is_transmission() {
                            sr.eta * sr.eta
                        } else {
                            1.0
                        };
                        assert!((sr.f[0] * scale - si.f[0]).abs() <= 1e-5 * si.f[0]);
                        assert_eq!(si.pdf, sr.pdf);
                    }
                }
            }
        }
    }

    /// The test must have power: each of these is wrong and must be rejected at
    /// the same per-test significance the passing tests use.
    #[test]
    fn chi2_rejects_wrong_pdfs() {
        let cfg = Chi2Config::default();
        let thr = sidak_threshold();

        // Cosine sampling against a uniform-hemisphere density.
        let d = Bxdf::Diffuse(DiffuseBxdf::new(SampledSpectrum::ONE));
        let wo = spherical(0.4, 0.0);
        let r = chi2_test(
            &cfg,
            |uc, u| d.sample_f(wo, uc, u, TransportMode::Radiance).map(|s| s.wi),
            |wi| {
                if wi.z > 0.0 {
                    0.5 / std::f32::consts::PI
                } else {
                    0.0
                }
            },
        );
        assert!(r.p_value < thr, "{r:?}");

        // Conductor sampled at alpha 0.2 but tested against alpha 0.22.
        let (s, p) = (conductor(0.2, 0.2), conductor(0.22, 0.22));
        let wo = spherical(0.7, 1.0);
        let r = chi2_test(
            &cfg,
            |uc, u| s.sample_f(wo, uc, u, TransportMode::Radiance).map(|s| s.wi),
            |wi| p.pdf(wo, wi, TransportMode::Radiance),
        );
        assert!(r.p_value < thr, "{r:?}");

        // Anisotropic conductor with its axes swapped in the pdf.
        let (s, p) = (conductor(0.1, 0.4), conductor(0.4, 0.1));
        let r = chi2_test(
            &cfg,
            |uc, u| s.sample_f(wo, uc, u, TransportMode::Radiance).map(|s| s.wi),
            |wi| p.pdf(wo, wi, TransportMode::Radiance),
        );
        assert!(r.p_value < thr, "{r:?}");

        // Rough dielectric whose transmission Jacobian carries a stray etap^2
        // (a historical pbrt bug): same shape per lobe, wrong lobe balance.
        let eta = 1.5f32;
        let b = DielectricBxdf::new(eta, TrowbridgeReitz::isotropic(0.3));
        let bb = Bxdf::Dielectric(b);
        let wo = spherical(0.5, 0.3);
        let r = chi2_test(
            &cfg,
            |uc, u| {
                bb.sample_f(wo, uc, u, TransportMode::Radiance)
                    .map(|s| s.wi)
            },
            |wi| {
                let p = b.pdf(wo, wi, TransportMode::Radiance);
                if wi.z * wo.z < 0.0 {
                    p * eta * eta
                } else {
                    p
                }
            },
        );
        assert!(r.p_value < thr, "{r:?}");
    }
}
