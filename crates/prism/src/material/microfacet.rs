//! The anisotropic Trowbridge-Reitz (GGX) microfacet distribution with Smith's
//! height-correlated masking-shadowing, per pbrt-v4 section 9.6 ("Roughness Using
//! Microfacet Theory"), and visible-normal sampling by Heitz's "Sampling the GGX
//! Distribution of Visible Normals" (JCGT 2018) in pbrt-v4's form (section 9.6.4).
//! All directions are in the local shading frame, z = macro-surface normal.

use super::bxdf::{abs_cos_theta, cos2_theta};
use crate::sampling::warp::sample_uniform_disk_polar;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Trowbridge-Reitz distribution of microfacet normals with roughness `alpha_x`
/// along the local x axis and `alpha_y` along y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrowbridgeReitz {
    alpha_x: f32,
    alpha_y: f32,
}

impl TrowbridgeReitz {
    /// A rough lobe keeps both alphas at least 1e-4, as pbrt-v4's constructor does: with
    /// one axis rough and the other at 0, D divides by zero (NaN for every normal).
    #[inline]
    pub fn new(alpha_x: f32, alpha_y: f32) -> Self {
        let d = Self { alpha_x, alpha_y };
        if d.effectively_smooth() {
            return d;
        }
        Self {
            alpha_x: alpha_x.max(1e-4),
            alpha_y: alpha_y.max(1e-4),
        }
    }

    #[inline]
    pub fn isotropic(alpha: f32) -> Self {
        Self::new(alpha, alpha)
    }

    #[inline]
    pub fn alpha_x(&self) -> f32 {
        self.alpha_x
    }

    #[inline]
    pub fn alpha_y(&self) -> f32 {
        self.alpha_y
    }

    /// pbrt-v4's user-facing roughness to alpha map; the square root gives a
    /// perceptually more even progression than using roughness directly.
    #[inline]
    pub fn roughness_to_alpha(roughness: f32) -> f32 {
        roughness.sqrt()
    }

    /// Below this roughness the lobe is narrower than float precision can sample
    /// usefully, so BxDFs switch to their specular (delta) form.
    #[inline]
    pub fn effectively_smooth(&self) -> bool {
        self.alpha_x.max(self.alpha_y) < 1e-3
    }

    /// Distribution of microfacet normals D(wm), normalized so that the projected
    /// area `D(wm) cos(theta_m)` integrates to 1.
    #[inline]
    pub fn d(&self, wm: Vec3) -> f32 {
        let c2 = cos2_theta(wm);
        // Matches pbrt's cutoff: at grazing normals cos^4 underflows the formula.
        if c2 * c2 < 1e-16 {
            return 0.0;
        }
        // With wm unit length, tan^2 * (cos^2 phi / ax^2 + sin^2 phi / ay^2) * cos^2
        // equals x^2/ax^2 + y^2/ay^2, which avoids the trigonometry.
        let sx = wm.x / self.alpha_x;
        let sy = wm.y / self.alpha_y;
        let t = sx * sx + sy * sy + c2;
        1.0 / (PI * self.alpha_x * self.alpha_y * t * t)
    }

    /// Smith's auxiliary function Lambda(w): the ratio of masked to visible
    /// projected microfacet area seen from `w`.
    #[inline]
    pub fn lambda(&self, w: Vec3) -> f32 {
        let c2 = cos2_theta(w);
        // alpha(phi)^2 tan^2(theta) without trigonometry.
        let a2t2 = ((w.x * self.alpha_x).powi(2) + (w.y * self.alpha_y).powi(2)) / c2;
        // pbrt's convention: infinite tangent (grazing) gives Lambda = 0.
        if !a2t2.is_finite() {
            return 0.0;
        }
        0.5 * ((1.0 + a2t2).sqrt() - 1.0)
    }

    /// Smith masking G1(w).
    #[inline]
    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Height-correlated masking-shadowing G(wo, wi).
    #[inline]
    pub fn g(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// Distribution of normals visible from `w`, D_w(wm) = G1(w) D(wm) |w.wm| / |cos w|
    /// (pbrt-v4's two-argument `D`), normalized over the sphere of `wm`. The absolute
    /// dot product lets callers pass `w` from below the surface with `wm` above it.
    #[inline]
    pub fn d_visible(&self, w: Vec3, wm: Vec3) -> f32 {
        self.g1(w) / abs_cos_theta(w) * self.d(wm) * w.dot(wm).abs()
    }

    /// Density (solid angle, over `wm`) of `sample_wm(w, _)`.
    #[inline]
    pub fn pdf(&self, w: Vec3, wm: Vec3) -> f32 {
        self.d_visible(w, wm)
    }

    /// Samples a microfacet normal visible from `w` (Heitz 2018): stretch `w` to the
    /// hemisphere configuration, sample its projected disk with the visible portion
    /// warped, and unstretch. The result always has z > 0; for `w` below the surface
    /// the normals visible from `-w` are returned.
    #[inline]
    pub fn sample_wm(&self, w: Vec3, u: Vec2) -> Vec3 {
        let mut wh = Vec3::new(self.alpha_x * w.x, self.alpha_y * w.y, w.z).normalize();
        if wh.z < 0.0 {
            wh = -wh;
        }
        let t1 = if wh.z < 0.99999 {
            Vec3::Z.cross(wh).normalize()
        } else {
            Vec3::X
        };
        let t2 = wh.cross(t1);
        // The polar map (not the concentric one) keeps the half-disk split below a
        // simple linear warp of p.y.
        let mut p = sample_uniform_disk_polar(u);
        let h = (1.0 - p.x * p.x).sqrt();
        let s = 0.5 * (1.0 + wh.z);
        p.y = (1.0 - s) * h + s * p.y;
        let pz = (1.0 - p.length_squared()).max(0.0).sqrt();
        let nh = p.x * t1 + p.y * t2 + pz * wh;
        Vec3::new(self.alpha_x * nh.x, self.alpha_y * nh.y, nh.z.max(1e-6)).normalize()
    }

    /// Widens near-specular lobes (pbrt-v4's path regularization) to trade bias for
    /// less variance on caustic paths.
    #[inline]
    pub fn regularize(&mut self) {
        if self.alpha_x < 0.3 {
            self.alpha_x = (2.0 * self.alpha_x).clamp(0.1, 0.3);
        }
        if self.alpha_y < 0.3 {
            self.alpha_y = (2.0 * self.alpha_y).clamp(0.1, 0.3);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::chi2::{chi2_test, sidak_threshold, Chi2Config, SphereGrid};

    fn spherical(theta: f32, phi: f32) -> Vec3 {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        Vec3::new(st * cp, st * sp, ct)
    }

    #[test]
    fn projected_area_is_normalized() {
        let grid = SphereGrid::new(90, 90, 4);
        for d in [
            TrowbridgeReitz::isotropic(0.3),
            TrowbridgeReitz::isotropic(0.8),
            TrowbridgeReitz::new(0.1, 0.4),
        ] {
            let s = grid.integrate(|w| if w.z > 0.0 { d.d(w) * w.z } else { 0.0 });
            assert!((s - 1.0).abs() < 2e-3, "{d:?}: {s}");
        }
    }

    #[test]
    fn visible_normals_are_normalized() {
        let grid = SphereGrid::new(90, 90, 4);
        for d in [
            TrowbridgeReitz::isotropic(0.3),
            TrowbridgeReitz::new(0.1, 0.4),
            TrowbridgeReitz::new(0.7, 0.2),
        ] {
            for (theta, phi) in [
                (0.0f32, 0.0f32),
                (0.7, 0.3),
                (1.3, 2.0),
                (1.5, 4.0),
                (2.4, 1.0),
            ] {
                let w = spherical(theta, phi);
                // Only normals facing w are visible; from below, those facing -w.
                let s = grid.integrate(|wm| {
                    if wm.z > 0.0 && wm.dot(w) * w.z.signum() > 0.0 {
                        d.d_visible(w, wm)
                    } else {
                        0.0
                    }
                });
                assert!((s - 1.0).abs() < 3e-3, "{d:?} theta {theta}: {s}");
            }
        }
    }

    #[test]
    fn smith_g1_matches_closed_form_for_isotropic() {
        // Isotropic GGX: G1 = 2 / (1 + sqrt(1 + alpha^2 tan^2 theta)).
        let d = TrowbridgeReitz::isotropic(0.5);
        for theta in [0.1f32, 0.8, 1.4] {
            let w = spherical(theta, 1.0);
            let g = 2.0 / (1.0 + (1.0 + 0.25 * theta.tan().powi(2)).sqrt());
            assert!((d.g1(w) - g).abs() < 1e-5);
        }
        assert_eq!(d.lambda(Vec3::X), 0.0);
        assert_eq!(d.g1(Vec3::Z), 1.0);
    }

    /// One axis rough and the other 0 (brushed metal, or a roughness texture at 0 on one
    /// axis): the alphas are floored at 1e-4, as pbrt-v4's, so D, the visible-normal
    /// sampler and its density stay finite; a lobe smooth on both axes stays specular.
    #[test]
    fn one_axis_zero_roughness_stays_finite() {
        let d = TrowbridgeReitz::new(0.3, 0.0);
        assert_eq!((d.alpha_x(), d.alpha_y()), (0.3, 1e-4));
        let wo = spherical(0.7, 0.4);
        for wm in [
            Vec3::new(0.1, 0.0, 1.0).normalize(),
            spherical(0.3, 0.2),
            Vec3::Z,
        ] {
            assert!(
                d.d(wm).is_finite() && d.d_visible(wo, wm).is_finite(),
                "{wm}"
            );
        }
        for u in [
            Vec2::new(0.2, 0.7),
            Vec2::new(0.9, 0.1),
            Vec2::new(0.5, 0.5),
        ] {
            let wm = d.sample_wm(wo, u);
            assert!(
                wm.is_finite() && d.d_visible(wo, wm).is_finite(),
                "{u}: {wm}"
            );
        }
        assert_eq!(TrowbridgeReitz::new(5e-4, 0.0).alpha_y(), 0.0);
        assert!(TrowbridgeReitz::new(5e-4, 0.0).effectively_smooth());
    }

    #[test]
    fn alpha_helpers() {
        assert_eq!(TrowbridgeReitz::roughness_to_alpha(0.25), 0.5);
        assert!(TrowbridgeReitz::isotropic(5e-4).effectively_smooth());
        assert!(!TrowbridgeReitz::new(5e-4, 0.2).effectively_smooth());
        let mut d = TrowbridgeReitz::new(0.01, 0.5);
        d.regularize();
        assert_eq!((d.alpha_x(), d.alpha_y()), (0.1, 0.5));
    }

    /// Chi-square of the visible-normal sampler against D_w, significance
    /// 0.01 Sidak-corrected over all chi-square tests of the crate.
    #[test]
    fn chi2_visible_normal_sampling() {
        for (d, w) in [
            (TrowbridgeReitz::isotropic(0.5), spherical(0.6, 0.4)),
            (TrowbridgeReitz::new(0.1, 0.4), spherical(1.2, 0.9)),
            (TrowbridgeReitz::isotropic(0.3), spherical(2.2, -1.0)),
        ] {
            let r = chi2_test(
                &Chi2Config::default(),
                |_, u| Some(d.sample_wm(w, u)),
                |wm| {
                    if wm.z > 0.0 && wm.dot(w) * w.z.signum() > 0.0 {
                        d.pdf(w, wm)
                    } else {
                        0.0
                    }
                },
            );
            assert!(r.p_value > sidak_threshold(), "{d:?} {w}: {r:?}");
            // Every visible normal is a valid sample: nothing may go missing.
            assert!(
                (r.pdf_integral - 1.0).abs() < 1e-3 && r.valid_fraction == 1.0,
                "{r:?}"
            );
        }
    }
}
