//! Warps from the unit square to disks, hemispheres, spheres, cones and triangles,
//! with the densities they induce, following pbrt-v4 sections A.5 ("Sampling
//! Multidimensional Functions") and 2.4.3 (multiple importance sampling). The disk
//! mapping is Shirley and Chiu's concentric map (1997); the triangle mapping is the
//! low-distortion one of Heitz (2019), as used by pbrt-v4.

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, FRAC_PI_4, TAU};

const INV_2PI: f32 = 0.5 * FRAC_1_PI;
const INV_4PI: f32 = 0.25 * FRAC_1_PI;

/// `sqrt(max(x, 0))`: rounding can push `1 - z^2` slightly negative.
#[inline]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// Uniform point on the unit disk by the concentric map, which keeps strata
/// compact and so preserves the stratification of `u` better than the polar map.
///
/// Written without data-dependent branches (the choice of wedge is random and would be
/// mispredicted half the time) and with polynomial sine and cosine on the wedge's
/// [-pi/4, pi/4] angle range (errors below 4e-7).
#[inline]
pub fn sample_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    let x_major = o.x.abs() > o.y.abs();
    let (r, num, den) = if x_major {
        (o.x, o.y, o.x)
    } else {
        (o.y, o.x, o.y)
    };
    let (s, c) = sin_cos_quarter_pi(FRAC_PI_4 * (num / den));
    // The y-major wedge's angle is pi/2 - phi: sine and cosine swap.
    let d = if x_major {
        Vec2::new(r * c, r * s)
    } else {
        Vec2::new(r * s, r * c)
    };
    // The centre (a selection, not a branch, so lane loops over it vectorise).
    if den == 0.0 {
        Vec2::ZERO
    } else {
        d
    }
}

/// Sine and cosine of |x| <= pi/4 by their Taylor polynomials (truncation error below
/// (pi/4)^9 / 9! = 3e-7 and (pi/4)^10 / 10! = 2.5e-8).
#[inline]
fn sin_cos_quarter_pi(x: f32) -> (f32, f32) {
    let x2 = x * x;
    let s = x
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0)))));
    let c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0))));
    (s, c)
}

/// Uniform point on the unit disk by the polar map `r = sqrt(u0)`, `phi = 2 pi u1`;
/// visible-normal sampling relies on its `u0 -> r` monotonicity.
#[inline]
pub fn sample_uniform_disk_polar(u: Vec2) -> Vec2 {
    let r = u.x.sqrt();
    let (s, c) = (TAU * u.y).sin_cos();
    Vec2::new(r * c, r * s)
}

/// Density of the uniform disk maps with respect to area.
#[inline]
pub fn uniform_disk_pdf() -> f32 {
    FRAC_1_PI
}

/// Cosine-weighted direction on the +z hemisphere (Malley's method).
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_uniform_disk_concentric(u);
    Vec3::new(d.x, d.y, safe_sqrt(1.0 - d.x * d.x - d.y * d.y))
}

/// Solid-angle density of `sample_cosine_hemisphere`.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta * FRAC_1_PI
}

/// Uniform direction on the +z hemisphere.
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Solid-angle density of `sample_uniform_hemisphere`.
#[inline]
pub fn uniform_hemisphere_pdf() -> f32 {
    INV_2PI
}

/// Uniform direction on the unit sphere.
#[inline]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Solid-angle density of `sample_uniform_sphere`.
#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    INV_4PI
}

/// Uniform direction in the cone around +z whose half-angle has cosine `cos_max`.
#[inline]
pub fn sample_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    // Interpolating in cos(theta) is what makes the map area-preserving.
    let cos_theta = (1.0 - u.x) + u.x * cos_max;
    let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(sin_theta * c, sin_theta * s, cos_theta)
}

/// Solid-angle density of `sample_uniform_cone`.
#[inline]
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (TAU * (1.0 - cos_max))
}

/// Uniform barycentrics `[b0, b1, b2]` over a triangle by Heitz's low-distortion
/// map, which avoids the square-root warp's stretching near one vertex.
#[inline]
pub fn sample_uniform_triangle(u: Vec2) -> [f32; 3] {
    let (b0, b1) = if u.x < u.y {
        let b0 = 0.5 * u.x;
        (b0, u.y - b0)
    } else {
        let b1 = 0.5 * u.y;
        (u.x - b1, b1)
    };
    [b0, b1, 1.0 - b0 - b1]
}

/// Veach's power heuristic (beta = 2) weight for strategy `f` with `nf` samples of
/// density `f_pdf` against strategy `g` with `ng` samples of density `g_pdf`.
#[inline]
pub fn power_heuristic(nf: f32, f_pdf: f32, ng: f32, g_pdf: f32) -> f32 {
    let f = nf * f_pdf;
    let g = ng * g_pdf;
    let f2 = f * f;
    let denom = f2 + g * g;
    // Selections rather than branches (both sides are computed), so that lane loops
    // over it vectorise (`integrator::wavefront`).
    let w = if denom == 0.0 { 0.0 } else { f2 / denom };
    // An infinite f (delta-like density) takes all the weight; without this the
    // ratio would be inf/inf.
    if f2.is_infinite() {
        1.0
    } else {
        w
    }
}

/// Veach's balance heuristic weight, for callers that prefer it.
#[inline]
pub fn balance_heuristic(nf: f32, f_pdf: f32, ng: f32, g_pdf: f32) -> f32 {
    let f = nf * f_pdf;
    let denom = f + ng * g_pdf;
    if denom == 0.0 {
        0.0
    } else {
        f / denom
    }
}

#[cfg(test)]
mod concentric_tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn quarter_pi_trig_is_accurate() {
        for i in 0..=1000 {
            let x = -FRAC_PI_4 + FRAC_PI_2 * i as f32 / 1000.0;
            let (s, c) = sin_cos_quarter_pi(x);
            assert!(
                (s - x.sin()).abs() < 5e-7 && (c - x.cos()).abs() < 5e-7,
                "{x}"
            );
        }
    }

    #[test]
    fn concentric_map_matches_shirley_chiu() {
        for i in 0..64 {
            for j in 0..64 {
                let u = Vec2::new((i as f32 + 0.3) / 64.0, (j as f32 + 0.6) / 64.0);
                let o = 2.0 * u - Vec2::ONE;
                let (r, theta) = if o.x.abs() > o.y.abs() {
                    (o.x, FRAC_PI_4 * (o.y / o.x))
                } else {
                    (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
                };
                let want = Vec2::new(r * theta.cos(), r * theta.sin());
                assert!((sample_uniform_disk_concentric(u) - want).length() < 1e-6);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    /// Deterministic low-discrepancy points avoiding the square's border, where
    /// finite differences would step outside the domain.
    fn points() -> impl Iterator<Item = Vec2> {
        let n = 97;
        (0..n).map(move |i| {
            let x = (i as f32 + 0.5) / n as f32;
            let y = ((i as f32 * 0.618_034) + 0.25).fract();
            Vec2::new(x.clamp(0.01, 0.99), y.clamp(0.01, 0.99))
        })
    }

    /// Solid angle per unit parameter area, `|d w/du0 x d w/du1|`, by central
    /// differences; equals 1/pdf for an exact density.
    fn jacobian3(f: impl Fn(Vec2) -> Vec3, u: Vec2) -> f32 {
        let h = 1e-3;
        let du = (f(u + Vec2::new(h, 0.0)) - f(u - Vec2::new(h, 0.0))) / (2.0 * h);
        let dv = (f(u + Vec2::new(0.0, h)) - f(u - Vec2::new(0.0, h))) / (2.0 * h);
        du.cross(dv).length()
    }

    fn jacobian2(f: impl Fn(Vec2) -> Vec2, u: Vec2) -> f32 {
        let h = 1e-3;
        let du = (f(u + Vec2::new(h, 0.0)) - f(u - Vec2::new(h, 0.0))) / (2.0 * h);
        let dv = (f(u + Vec2::new(0.0, h)) - f(u - Vec2::new(0.0, h))) / (2.0 * h);
        du.perp_dot(dv).abs()
    }

    fn close(a: f32, b: f32, rel: f32) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-6)
    }

    #[test]
    fn disk_maps_are_area_preserving() {
        for u in points() {
            // Skip the concentric map's wedge seams, where it is only piecewise smooth.
            let o = 2.0 * u - Vec2::ONE;
            if (o.x.abs() - o.y.abs()).abs() > 0.01 {
                let j = jacobian2(sample_uniform_disk_concentric, u);
                assert!(close(j, PI, 1e-2), "concentric at {u}: {j}");
            }
            let j = jacobian2(sample_uniform_disk_polar, u);
            assert!(close(j, PI, 1e-2), "polar at {u}: {j}");
            assert!(sample_uniform_disk_concentric(u).length() <= 1.0 + 1e-6);
            assert!(sample_uniform_disk_polar(u).length() <= 1.0 + 1e-6);
        }
        assert_eq!(sample_uniform_disk_concentric(Vec2::splat(0.5)), Vec2::ZERO);
    }

    #[test]
    fn direction_warps_match_their_pdfs() {
        for u in points() {
            let w = sample_uniform_hemisphere(u);
            assert!(close(w.length(), 1.0, 1e-5) && w.z >= 0.0);
            assert!(close(
                1.0 / jacobian3(sample_uniform_hemisphere, u),
                uniform_hemisphere_pdf(),
                1e-2
            ));

            let w = sample_uniform_sphere(u);
            assert!(close(w.length(), 1.0, 1e-5));
            assert!(close(
                1.0 / jacobian3(sample_uniform_sphere, u),
                uniform_sphere_pdf(),
                1e-2
            ));

            for cos_max in [0.3f32, 0.9, -0.5] {
                let w = sample_uniform_cone(u, cos_max);
                assert!(close(w.length(), 1.0, 1e-5) && w.z >= cos_max - 1e-6);
                let j = jacobian3(|v| sample_uniform_cone(v, cos_max), u);
                assert!(
                    close(1.0 / j, uniform_cone_pdf(cos_max), 1e-2),
                    "cone {cos_max} {u}"
                );
            }

            let o = 2.0 * u - Vec2::ONE;
            if (o.x.abs() - o.y.abs()).abs() > 0.01 && u.length() > 0.05 {
                let w = sample_cosine_hemisphere(u);
                assert!(close(w.length(), 1.0, 1e-5) && w.z >= 0.0);
                // Near the horizon the z = sqrt(1 - r^2) derivative is too steep
                // for finite differences.
                if w.z > 0.2 {
                    let j = jacobian3(sample_cosine_hemisphere, u);
                    assert!(
                        close(1.0 / j, cosine_hemisphere_pdf(w.z), 2e-2),
                        "cosine {u}: {} vs {}",
                        1.0 / j,
                        cosine_hemisphere_pdf(w.z)
                    );
                }
            }
        }
    }

    #[test]
    fn triangle_map_is_uniform_and_valid() {
        for u in points() {
            let b = sample_uniform_triangle(u);
            assert!(b.iter().all(|&x| (-1e-6..=1.0 + 1e-6).contains(&x)));
            assert!(close(b[0] + b[1] + b[2], 1.0, 1e-6));
            // Constant Jacobian 1/2 = triangle area in (b0, b1) over the unit square;
            // skip the u0 = u1 seam where the map switches branch.
            if (u.x - u.y).abs() > 0.01 {
                let j = jacobian2(
                    |v| {
                        let b = sample_uniform_triangle(v);
                        Vec2::new(b[0], b[1])
                    },
                    u,
                );
                assert!(close(j, 0.5, 1e-2), "{u}: {j}");
            }
        }
        // The three corners of the unit square's diagonal map onto vertices.
        assert_eq!(sample_uniform_triangle(Vec2::ZERO), [0.0, 0.0, 1.0]);
        assert_eq!(
            sample_uniform_triangle(Vec2::new(1.0, 0.0)),
            [1.0, 0.0, 0.0]
        );
        assert_eq!(
            sample_uniform_triangle(Vec2::new(0.0, 1.0)),
            [0.0, 1.0, 0.0]
        );
    }

    #[test]
    fn power_heuristic_edge_cases() {
        assert!(close(power_heuristic(1.0, 1.0, 1.0, 1.0), 0.5, 1e-6));
        assert!(close(power_heuristic(1.0, 3.0, 1.0, 1.0), 0.9, 1e-6));
        assert_eq!(power_heuristic(1.0, f32::INFINITY, 1.0, 1.0), 1.0);
        assert_eq!(power_heuristic(1.0, 0.0, 1.0, 0.0), 0.0);
        let a = power_heuristic(1.0, 2.0, 1.0, 5.0);
        let b = power_heuristic(1.0, 5.0, 1.0, 2.0);
        assert!(close(a + b, 1.0, 1e-6));
        assert!(close(balance_heuristic(1.0, 1.0, 1.0, 3.0), 0.25, 1e-6));
    }
}
