//! Sampling the solid angle a triangle subtends: Arvo's (1995) area-preserving map from
//! the unit square onto a spherical triangle and its inverse, as pbrt-v4 uses them
//! (section 6.5.4, "Sampling Spherical Triangles"; util/sampling.cpp). Triangle lights
//! are sampled with it from points in media (`shape::sample_triangle_from`).
//!
//! The first step of Arvo's map, finding the point c' on the arc from vertex a to c
//! that cuts off the sub-triangle (a, b, c') of a given area, is solved here in closed
//! form instead of through the angles at the vertices: with c' = cos t a + sin t c_perp
//! (c_perp the unit part of c orthogonal to a), Van Oosterom and Strackee's formula gives
//! tan(A'/2) = tau T / ((1 + a.b) + tau b.c_perp) with tau = tan(t/2) and
//! T = a.(b x c_perp), which is linear in tau. It needs one sin_cos and no inverse trig,
//! and keeps its precision for small triangles, where pbrt's angle sums cancel (they
//! lose a few per cent of u.x on a triangle of 0.02 sr in f32).

use glam::{Vec2, Vec3};

/// Solid angle of the spherical triangle with unit-vector vertices `a`, `b`, `c`
/// (Van Oosterom and Strackee 1983). Test oracle, as are `triangle_solid_angle`,
/// `SphericalTriangle::invert` and the free functions at the end: rendering needs only
/// `SphericalTriangle::new` and `sample`.
#[cfg(test)]
pub fn spherical_triangle_area(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    (2.0 * a.dot(b.cross(c)).atan2(vos_denominator(a, b, c))).abs()
}

/// 1 + a.b + a.c + b.c, written (a + b).((a + b) / 2 + c) (as 1 + a.b = |a + b|^2 / 2 for
/// unit vectors) so that it keeps its precision where a and b are nearly opposite: a
/// point close to the edge a-b, which is the edge the sampling map's sub-triangles share.
#[inline]
fn vos_denominator(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let ab = a + b;
    ab.dot(0.5 * ab + c)
}

/// Solid angle the triangle `v` subtends at `p`.
#[cfg(test)]
pub fn triangle_solid_angle(v: &[Vec3; 3], p: Vec3) -> f32 {
    spherical_triangle_area(
        (v[0] - p).normalize_or_zero(),
        (v[1] - p).normalize_or_zero(),
        (v[2] - p).normalize_or_zero(),
    )
}

/// `v` with its component along the unit vector `w` removed.
#[inline]
fn gram_schmidt(v: Vec3, w: Vec3) -> Vec3 {
    v - v.dot(w) * w
}

/// The triangle a triangle `v` subtends at a point `p`: its vertices as unit vectors
/// from `p` and its area (solid angle), for sampling it and inverting samples.
#[derive(Clone, Copy, Debug)]
pub struct SphericalTriangle {
    pub a: Vec3,
    pub b: Vec3,
    pub c: Vec3,
    /// a . (b x c): its sign is the triangle's orientation seen from the point.
    triple: f32,
    pub area: f32,
}

impl SphericalTriangle {
    /// `None` when a vertex coincides with `p`.
    #[inline]
    pub fn new(v: &[Vec3; 3], p: Vec3) -> Option<Self> {
        let a = (v[0] - p).try_normalize()?;
        let b = (v[1] - p).try_normalize()?;
        let c = (v[2] - p).try_normalize()?;
        let triple = a.dot(b.cross(c));
        Some(Self {
            a,
            b,
            c,
            triple,
            area: (2.0 * triple.atan2(vos_denominator(a, b, c))).abs(),
        })
    }

    /// A direction in the triangle, uniformly by solid angle (density 1 / area), from
    /// `u` in the unit square: `u.x` picks the sub-triangle (a, b, c') of area fraction
    /// `u.x`, with c' on the arc from a to c, and `u.y` the point along the arc from b to
    /// c'. `None` for a degenerate triangle (zero area, or parallel vertex directions).
    #[inline]
    pub fn sample(&self, u: Vec2) -> Option<Vec3> {
        let (a, b, c) = (self.a, self.b, self.c);
        if self.area <= 0.0 {
            return None;
        }
        let ab = a.dot(b);
        let ac = a.dot(c);
        let c_perp = c - ac * a;
        let len = c_perp.length();
        if len == 0.0 {
            return None;
        }
        let c_perp = c_perp / len;
        // T = a . (b x c_perp) and b . c_perp, from c_perp = (c - (a.c) a) / len.
        let t_coef = self.triple / len;
        let b_cp = (b.dot(c) - ab * ac) / len;
        // The signed half sub-area, and tau = tan(t/2) = num / den.
        let half = 0.5 * u.x * self.area.copysign(self.triple);
        let (sin_h, cos_h) = half.sin_cos();
        // 1 + a.b as |a + b|^2 / 2, which keeps its precision where a and b are nearly
        // opposite (a point close to the edge a-b).
        let num = sin_h * (0.5 * (a + b).length_squared());
        let den = cos_h * t_coef - sin_h * b_cp;
        let r2 = num * num + den * den;
        if r2 == 0.0 || !r2.is_finite() {
            return None;
        }
        let cp = ((den * den - num * num) * a + (2.0 * num * den) * c_perp) / r2;
        // Then the direction on the arc from b to c', uniform in area (Arvo).
        // 1 - cos as |x - y|^2 / 2 for unit vectors, without cancellation near 1.
        let one_minus_cos = u.y * 0.5 * (cp - b).length_squared();
        let cos_theta = 1.0 - one_minus_cos;
        let sin_theta = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
        Some(cos_theta * b + sin_theta * gram_schmidt(cp, b).normalize_or_zero())
    }

    /// The sample `u` that `sample` maps to the direction `w` (Arvo's inverse), which
    /// the density of a warp applied before the map (pbrt-v4's cosine warp) would need;
    /// here it checks the map.
    #[cfg(test)]
    pub fn invert(&self, w: Vec3) -> Vec2 {
        let (a, b, c) = (self.a, self.b, self.c);
        let w = w.normalize_or_zero();
        // c' is where the great circle through b and w meets the arc from a to c.
        let mut cp = b.cross(w).cross(c.cross(a)).normalize_or_zero();
        if cp.dot(a + c) < 0.0 {
            cp = -cp;
        }
        // The sub-triangle (a, b, c')'s share of the area. pbrt-v4 takes it from angle
        // sums and sets it to zero within 0.1 degree of a, which for a triangle of 0.02
        // sr is already a few per cent of it.
        let u0 = if self.area > 0.0 {
            spherical_triangle_area(a, b, cp) / self.area
        } else {
            0.5
        };
        let arc = (cp - b).length_squared();
        let u1 = if arc > 0.0 {
            (w - b).length_squared() / arc
        } else {
            0.0
        };
        Vec2::new(u0.clamp(0.0, 1.0), u1.clamp(0.0, 1.0))
    }
}

/// Barycentrics of the point of triangle `v` a ray from `p` along `w` meets (Moller-
/// Trumbore, clamped into the triangle).
#[inline]
pub fn barycentrics_along(v: &[Vec3; 3], p: Vec3, w: Vec3) -> [f32; 3] {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let s1 = w.cross(e2);
    let divisor = s1.dot(e1);
    if divisor == 0.0 {
        return [1.0 / 3.0; 3];
    }
    let s = p - v[0];
    let mut b1 = (s.dot(s1) / divisor).clamp(0.0, 1.0);
    let mut b2 = (w.dot(s.cross(e1)) / divisor).clamp(0.0, 1.0);
    let sum = b1 + b2;
    if sum > 1.0 {
        b1 /= sum;
        b2 /= sum;
    }
    [1.0 - b1 - b2, b1, b2]
}

/// A point of triangle `v` uniformly by the solid angle it subtends at `p`: its
/// barycentrics and the density 1 / solid angle.
#[cfg(test)]
pub fn sample_spherical_triangle(v: &[Vec3; 3], p: Vec3, u: Vec2) -> Option<([f32; 3], f32)> {
    let t = SphericalTriangle::new(v, p)?;
    let w = t.sample(u)?;
    Some((barycentrics_along(v, p, w), 1.0 / t.area))
}

/// The sample `u` that `sample_spherical_triangle(v, p, u)` maps to the direction `w`.
#[cfg(test)]
pub fn invert_spherical_triangle_sample(v: &[Vec3; 3], p: Vec3, w: Vec3) -> Vec2 {
    match SphericalTriangle::new(v, p) {
        Some(t) => t.invert(w),
        None => Vec2::splat(0.5),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::chi2::{chi2_p_value, chi2_statistic, sidak_threshold};
    use crate::sampling::Pcg32;
    use std::f32::consts::PI;

    fn random_case(rng: &mut Pcg32) -> ([Vec3; 3], Vec3) {
        let mut r = || 2.0 * rng.uniform() - 1.0;
        let v = [
            Vec3::new(r(), r(), r()),
            Vec3::new(r(), r(), r()),
            Vec3::new(r(), r(), r()),
        ];
        let p = Vec3::new(r(), r(), r()) * 1.5;
        (v, p)
    }

    /// Solid angle by brute force: uniform directions on the sphere that hit the triangle.
    #[test]
    fn solid_angle_matches_the_fraction_of_directions_hitting_the_triangle() {
        let v = [
            Vec3::new(-0.5, -0.3, 1.0),
            Vec3::new(0.6, -0.2, 1.2),
            Vec3::new(0.1, 0.7, 0.9),
        ];
        let omega = triangle_solid_angle(&v, Vec3::ZERO);
        let mut rng = Pcg32::new(3, 0);
        let n = 400_000;
        let mut hits = 0;
        for _ in 0..n {
            let w = crate::sampling::warp::sample_uniform_sphere(Vec2::new(
                rng.uniform(),
                rng.uniform(),
            ));
            let tri = crate::shape::triangle::WatertightRay::new(Vec3::ZERO, w);
            if tri.intersect(v[0], v[1], v[2], f32::INFINITY).is_some() {
                hits += 1;
            }
        }
        // Binomial standard error of the fraction, times 4 pi; 5 standard errors.
        let f = hits as f32 / n as f32;
        let se = 4.0 * PI * (f * (1.0 - f) / n as f32).sqrt();
        assert!(
            (4.0 * PI * f - omega).abs() < 5.0 * se,
            "{} vs {omega}",
            4.0 * PI * f
        );
        // And Girard's angle sum less pi agrees with the closed form.
        let (a, b, c) = (v[0].normalize(), v[1].normalize(), v[2].normalize());
        let angle =
            |x: Vec3, y: Vec3, z: Vec3| x.cross(y).normalize().dot(x.cross(z).normalize()).acos();
        let girard = angle(a, b, c) + angle(b, c, a) + angle(c, a, b) - PI;
        assert!(
            (girard - omega).abs() < 1e-4 * omega.max(1.0),
            "{girard} vs {omega}"
        );
    }

    /// Samples land on the triangle, in the direction they were drawn, with density
    /// 1 / solid angle, and the inverse recovers the sample.
    #[test]
    fn samples_lie_on_the_triangle_and_invert_to_their_u() {
        let mut rng = Pcg32::new(11, 0);
        let mut checked = 0;
        let mut worst = 0.0f32;
        for _ in 0..20000 {
            let (v, p) = random_case(&mut rng);
            let omega = triangle_solid_angle(&v, p);
            // pbrt's range of stable cases.
            if !(3e-4..6.22).contains(&omega) {
                continue;
            }
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let Some((b, pdf)) = sample_spherical_triangle(&v, p, u) else {
                continue;
            };
            assert!((pdf * omega - 1.0).abs() < 1e-5, "pdf {pdf} omega {omega}");
            assert!(b.iter().all(|&x| (0.0..=1.0).contains(&x)));
            let q = v[0] * b[0] + v[1] * b[1] + v[2] * b[2];
            let w = (q - p).normalize();
            let back = invert_spherical_triangle_sample(&v, p, w);
            // Away from the corners, where a direction barely moves with u, and from
            // triangles below 0.01 sr, where the round trip through an f32 point on the
            // triangle loses up to 2% of u (which a cosine warp's density, nearly
            // constant over so small a triangle, does not notice).
            if omega > 0.01 && u.min_element() > 0.01 && u.max_element() < 0.99 {
                worst = worst.max((back - u).abs().max_element());
                checked += 1;
            }
        }
        eprintln!("largest |u - invert(sample(u))| over {checked} cases: {worst}");
        assert!(worst < 1e-3, "{worst}");
        assert!(checked > 3000, "{checked}");
    }

    /// Close to the edge between vertices 0 and 1 their directions are nearly opposite,
    /// where 1 + a.b in plain f32 would lose the sub-triangle's area: the map still
    /// inverts to its sample there, to a few per cent of u.x.
    #[test]
    fn samples_near_an_edge_invert_to_their_u() {
        let v = [
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.2, 1.7, 0.0),
        ];
        let mut rng = Pcg32::new(3, 9);
        for h in [1e-2f32, 1e-3, 1e-4] {
            // Above the edge's midpoint, slightly inside the triangle's side of it.
            let p = Vec3::new(0.1, 0.5 * h, h);
            let omega = triangle_solid_angle(&v, p);
            assert!((3e-4..6.22).contains(&omega), "{omega}");
            let t = SphericalTriangle::new(&v, p).unwrap();
            let mut worst = 0.0f32;
            for _ in 0..2000 {
                let u = Vec2::new(0.02 + 0.96 * rng.uniform(), 0.02 + 0.96 * rng.uniform());
                // The direction itself: a point on the triangle this close to p would
                // carry f32 position error of its own.
                let back = t.invert(t.sample(u).unwrap());
                worst = worst.max((back.x - u.x).abs());
            }
            // 1.2% at h = 1e-3 and 2% at 1e-4 (the f32 inverse's share included); with a
            // plain 1 + a.b the samples collapse at 1e-4 (|du.x| up to 0.98).
            assert!(worst < 0.05, "h {h}: largest |du.x| {worst}");
        }
    }

    /// The map is uniform: sampled points fall in sub-regions of the triangle in
    /// proportion to the solid angle those subtend (chi-square over a 4 x 4 grid of the
    /// barycentric square, each bin's solid angle from fine quadrature; the suite's
    /// Sidak-corrected level).
    #[test]
    fn samples_are_uniform_in_solid_angle() {
        let v = [
            Vec3::new(-1.0, 0.2, -0.3),
            Vec3::new(0.9, -0.1, -0.4),
            Vec3::new(0.2, 0.4, 0.8),
        ];
        let p = Vec3::new(0.0, -0.6, 0.1);
        let omega = triangle_solid_angle(&v, p);
        // Bins: (b1, b2) of the sampled point over [0,1]^2 clipped to the triangle.
        const K: usize = 4;
        let bin = |b1: f32, b2: f32| {
            let i = ((b1 * K as f32) as usize).min(K - 1);
            let j = ((b2 * K as f32) as usize).min(K - 1);
            i * K + j
        };
        // Expected: solid angle per bin by a midpoint rule over barycentric cells.
        let m = 800;
        let mut expected = [0.0f64; K * K];
        let e1 = v[1] - v[0];
        let e2 = v[2] - v[0];
        let area2 = e1.cross(e2).length() as f64;
        let n = e1.cross(e2).normalize();
        for i in 0..m {
            for j in 0..m - i {
                // Two sub-triangles per cell; use the cell's lower-left half centre.
                for (b1, b2, wgt) in [
                    (
                        (i as f32 + 1.0 / 3.0) / m as f32,
                        (j as f32 + 1.0 / 3.0) / m as f32,
                        1.0,
                    ),
                    (
                        (i as f32 + 2.0 / 3.0) / m as f32,
                        (j as f32 + 2.0 / 3.0) / m as f32,
                        1.0,
                    ),
                ] {
                    if b1 + b2 > 1.0 {
                        continue;
                    }
                    let q = v[0] + e1 * b1 + e2 * b2;
                    let d = q - p;
                    let r2 = d.length_squared() as f64;
                    let cos = (n.dot(d).abs() / d.length()) as f64;
                    let da = area2 / (2.0 * (m * m) as f64) * wgt;
                    expected[bin(b1, b2)] += da * cos / r2;
                }
            }
        }
        let total: f64 = expected.iter().sum();
        assert!(
            (total / omega as f64 - 1.0).abs() < 2e-3,
            "{total} vs {omega}"
        );
        let samples = 200_000;
        let mut counts = [0u32; K * K];
        let mut rng = Pcg32::new(5, 0);
        for _ in 0..samples {
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let (b, _) = sample_spherical_triangle(&v, p, u).unwrap();
            counts[bin(b[1], b[2])] += 1;
        }
        let expected: Vec<f64> = expected
            .iter()
            .map(|e| e / total * samples as f64)
            .collect();
        let observed: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
        let (chi2, dof) = chi2_statistic(&observed, &expected);
        let pv = chi2_p_value(chi2, dof);
        assert!(dof >= 8, "{dof}");
        assert!(pv > sidak_threshold(), "chi2 {chi2} dof {dof} p {pv}");
    }
}
