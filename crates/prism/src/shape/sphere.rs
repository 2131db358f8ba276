//! Spheres (pbrt-v4 section 6.2): spheres of radius r at the object-space origin, clipped
//! to `zmin <= z <= zmax` and `phi <= phimax`, intersected in object space. Full spheres
//! are sampled by the cone of directions they subtend (pbrt-v4 6.2.4); partial spheres
//! uniformly over their area (Archimedes: uniform in z and phi). pbrt-v4 samples a
//! partial sphere as if it were whole, which puts samples where there is no surface;
//! prism samples only the surface that exists.

use super::{
    area_sample_to_solid_angle, azimuth, weingarten, Differentials, ShapeSample, SurfaceHit,
};
use crate::geometry::{Bounds3, Frame, Ray, Transform};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct Sphere {
    pub radius: f32,
    /// Clipping planes, within [-radius, radius].
    pub z_min: f32,
    pub z_max: f32,
    /// Azimuthal extent in radians, in (0, 2 pi].
    pub phi_max: f32,
    pub world_from_object: Transform,
    pub flip_normals: bool,
    /// Polar angles of the clipping planes (pbrt-v4's thetaZMin, thetaZMax).
    theta_z_min: f32,
    theta_z_max: f32,
    /// World-space centre and radius, for light sampling (rigid transforms assumed).
    center: Vec3,
    world_radius: f32,
}

impl Sphere {
    /// A full sphere.
    pub fn new(world_from_object: Transform, radius: f32, reverse_orientation: bool) -> Self {
        Self::partial(
            world_from_object,
            radius,
            -radius,
            radius,
            360.0,
            reverse_orientation,
        )
    }

    /// A sphere clipped to `z_min <= z <= z_max` (clamped to the radius, as pbrt-v4) and
    /// to azimuths up to `phi_max_deg` degrees (clamped to [0, 360]).
    pub fn partial(
        world_from_object: Transform,
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max_deg: f32,
        reverse_orientation: bool,
    ) -> Self {
        let flip_normals = reverse_orientation ^ world_from_object.swaps_handedness();
        let center = world_from_object.point(Vec3::ZERO);
        let world_radius = radius * world_from_object.vector(Vec3::X).length();
        let (lo, hi) = (z_min.min(z_max), z_min.max(z_max));
        Self {
            radius,
            z_min: lo.clamp(-radius, radius),
            z_max: hi.clamp(-radius, radius),
            phi_max: phi_max_deg.clamp(0.0, 360.0).to_radians(),
            world_from_object,
            flip_normals,
            theta_z_min: (lo / radius).clamp(-1.0, 1.0).acos(),
            theta_z_max: (hi / radius).clamp(-1.0, 1.0).acos(),
            center,
            world_radius,
        }
    }

    /// True if no clipping removes any of the sphere.
    #[inline]
    pub fn is_full(&self) -> bool {
        self.z_min <= -self.radius && self.z_max >= self.radius && self.phi_max >= 2.0 * PI
    }

    pub fn bounds(&self) -> Bounds3 {
        let r = self.radius;
        self.world_from_object.bounds(&Bounds3 {
            min: Vec3::new(-r, -r, self.z_min),
            max: Vec3::new(r, r, self.z_max),
        })
    }

    /// phimax r (zmax - zmin), in world units (exact for rigid transforms; pbrt-v4 makes
    /// the same assumption).
    pub fn area(&self) -> f32 {
        let s = self.world_radius / self.radius;
        self.phi_max * self.radius * (self.z_max - self.z_min) * s * s
    }

    /// True if the object-space point `p` on the sphere is cut away by the clipping.
    #[inline]
    fn clipped(&self, p: Vec3) -> bool {
        (self.z_min > -self.radius && p.z < self.z_min)
            || (self.z_max < self.radius && p.z > self.z_max)
            || (self.phi_max < 2.0 * PI && azimuth(p) > self.phi_max)
    }

    /// Nearest hit distance in (0, t_max), in units of the world ray's direction: the
    /// nearer root unless it is clipped away, then the farther (pbrt-v4's test).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        self.intersect_after(ray, 0.0, t_max)
    }

    /// Nearest hit distance in (t_min, t_max): the farther root where the nearer is
    /// not past `t_min` (the next hit after an alpha-masked one).
    #[inline]
    pub fn intersect_after(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let inv = self.world_from_object.inverse();
        let o = inv.point(ray.o);
        let d = inv.vector(ray.d);
        // Quadratic with the discriminant in the stable form of pbrt-v4 (6.2.2): the
        // difference of squares is computed from the perpendicular distance.
        let a = d.length_squared();
        let b = 2.0 * d.dot(o);
        let r = self.radius;
        let v = o - d * (b / (2.0 * a));
        let len = v.length();
        let disc = 4.0 * a * (r + len) * (r - len);
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let q = if b < 0.0 {
            -0.5 * (b - root)
        } else {
            -0.5 * (b + root)
        };
        let (mut t0, mut t1) = (
            q / a,
            if q != 0.0 {
                (o.length_squared() - r * r) / q
            } else {
                q / a
            },
        );
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        for t in [t0, t1] {
            if t <= t_min {
                continue;
            }
            if t >= t_max {
                return None;
            }
            if self.is_full() {
                return Some(t);
            }
            let mut p = o + d * t;
            p *= r / p.length();
            if p.x == 0.0 && p.y == 0.0 {
                p.x = 1e-5 * r;
            }
            if !self.clipped(p) {
                return Some(t);
            }
        }
        None
    }

    /// Surface data at world point `p_world` on the sphere: pbrt-v4's (u, v) =
    /// (phi / phimax, (theta - theta_zmin) / (theta_zmax - theta_zmin)) and dp/du.
    pub fn surface(&self, p_world: Vec3) -> SurfaceHit {
        let inv = self.world_from_object.inverse();
        let mut p_obj = inv.point(p_world);
        // Reproject onto the surface to remove the hit point's round-off.
        p_obj *= self.radius / p_obj.length();
        if p_obj.x == 0.0 && p_obj.y == 0.0 {
            p_obj.x = 1e-5 * self.radius;
        }
        let p = self.world_from_object.point(p_obj);
        let phi = azimuth(p_obj);
        let theta = (p_obj.z / self.radius).clamp(-1.0, 1.0).acos();
        let uv = Vec2::new(
            phi / self.phi_max,
            (theta - self.theta_z_min) / (self.theta_z_max - self.theta_z_min),
        );
        let dpdu_obj = Vec3::new(-self.phi_max * p_obj.y, self.phi_max * p_obj.x, 0.0);
        let mut dpdu = self.world_from_object.vector(dpdu_obj);
        let n = self.normal_at(p_obj);
        if dpdu.length_squared() < 1e-12 {
            dpdu = Frame::from_z(n).x;
        }
        SurfaceHit {
            p,
            n,
            ns: n,
            uv,
            dpdu,
        }
    }

    /// pbrt-v4's dp/du, dp/dv and (by the Weingarten equations, of the outward normal
    /// whatever the orientation) dn/du, dn/dv at world point `p_world`.
    pub fn differentials(&self, p_world: Vec3) -> Differentials {
        let mut p = self.world_from_object.inverse().point(p_world);
        p *= self.radius / p.length();
        if p.x == 0.0 && p.y == 0.0 {
            p.x = 1e-5 * self.radius;
        }
        let r = self.radius;
        let z_radius = (p.x * p.x + p.y * p.y).sqrt();
        let (cos_phi, sin_phi) = (p.x / z_radius, p.y / z_radius);
        let cos_theta = (p.z / r).clamp(-1.0, 1.0);
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let dtheta = self.theta_z_max - self.theta_z_min;
        let phi_max = self.phi_max;
        let dpdu = Vec3::new(-phi_max * p.y, phi_max * p.x, 0.0);
        let dpdv = dtheta * Vec3::new(p.z * cos_phi, p.z * sin_phi, -r * sin_theta);
        let d2pduu = -phi_max * phi_max * Vec3::new(p.x, p.y, 0.0);
        let d2pduv = dtheta * p.z * phi_max * Vec3::new(-sin_phi, cos_phi, 0.0);
        let d2pdvv = -dtheta * dtheta * p;
        let (dndu, dndv) = weingarten(dpdu, dpdv, d2pduu, d2pduv, d2pdvv);
        Differentials {
            dpdu,
            dpdv,
            dndu,
            dndv,
        }
        .transformed(&self.world_from_object)
    }

    /// The oriented world-space normal at object-space point `p_obj`.
    #[inline]
    fn normal_at(&self, p_obj: Vec3) -> Vec3 {
        let n = self.world_from_object.normal(p_obj).normalize();
        if self.flip_normals {
            -n
        } else {
            n
        }
    }

    /// A point on the sphere seen from `p_ref`, with its solid-angle density at `p_ref`.
    /// A full sphere is sampled uniformly over the cone of directions it subtends, or
    /// uniformly by area from inside it; a partial sphere uniformly by area.
    pub fn sample_from(&self, p_ref: Vec3, u: Vec2) -> Option<ShapeSample> {
        let (c, r) = (self.center, self.world_radius);
        let dc2 = (p_ref - c).length_squared();
        if !self.is_full() || dc2 <= r * r * 1.0001 {
            return area_sample_to_solid_angle(p_ref, self.sample_area(u));
        }
        let sin2_max = r * r / dc2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let one_minus_cos_max = if sin2_max < 0.00068523 {
            sin2_max / 2.0
        } else {
            1.0 - cos_max
        };
        let mut cos_theta = (cos_max - 1.0) * u.x + 1.0;
        let mut sin2 = 1.0 - cos_theta * cos_theta;
        if sin2_max < 0.00068523 {
            // Small cones: the Taylor form keeps precision (pbrt-v4).
            sin2 = sin2_max * u.x;
            cos_theta = (1.0 - sin2).sqrt();
        }
        let dc = dc2.sqrt();
        let cos_alpha = sin2 / (r / dc) + cos_theta * (1.0 - sin2 / (r * r / dc2)).max(0.0).sqrt();
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let phi = u.y * 2.0 * PI;
        let frame = Frame::from_z((c - p_ref) / dc);
        let w = Vec3::new(sin_alpha * phi.cos(), sin_alpha * phi.sin(), cos_alpha);
        let n_outward = frame.from_local(-w);
        let p = c + n_outward * r;
        let mut n = n_outward;
        if self.flip_normals {
            n = -n;
        }
        Some(ShapeSample {
            p,
            n,
            pdf: 1.0 / (2.0 * PI * one_minus_cos_max),
        })
    }

    /// Solid-angle density of `sample_from` at `p_ref` for the point `p_hit` (normal
    /// `n_hit`) that a ray from `p_ref` found on the sphere.
    pub fn pdf_from(&self, p_ref: Vec3, p_hit: Vec3, n_hit: Vec3) -> f32 {
        let (c, r) = (self.center, self.world_radius);
        let dc2 = (p_ref - c).length_squared();
        if !self.is_full() || dc2 <= r * r * 1.0001 {
            return super::uniform_area_pdf_to_solid_angle(p_ref, p_hit, n_hit, self.area());
        }
        let sin2_max = r * r / dc2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let one_minus_cos_max = if sin2_max < 0.00068523 {
            sin2_max / 2.0
        } else {
            1.0 - cos_max
        };
        1.0 / (2.0 * PI * one_minus_cos_max)
    }

    /// A point uniformly distributed over the (clipped) surface, with density 1 / area.
    pub fn sample_area(&self, u: Vec2) -> ShapeSample {
        let z = self.z_min + (self.z_max - self.z_min) * u.x;
        let phi = u.y * self.phi_max;
        let rho = (self.radius * self.radius - z * z).max(0.0).sqrt();
        let p_obj = Vec3::new(rho * phi.cos(), rho * phi.sin(), z);
        ShapeSample {
            p: self.world_from_object.point(p_obj),
            n: self.normal_at(p_obj),
            pdf: 1.0 / self.area(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::testing::{
        check_area, check_sampling, check_solid_angle, check_uniform_by_area,
    };
    use crate::shape::Analytic;

    #[test]
    fn clipping_tests_both_roots() {
        // A cap cut at z = 0.5: from above, the near root (z = 1) is cut away and the
        // ray goes on to the inside of the far side (z = -1).
        let s = Sphere::partial(Transform::IDENTITY, 1.0, -1.0, 0.5, 360.0, false);
        let r = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z);
        assert!((s.intersect(&r, 1e9).unwrap() - 6.0).abs() < 1e-5);
        assert!(s.intersect(&r, 5.5).is_none());
        // (pbrt-v4 nudges a pole hit 1e-5 r off the axis.)
        assert!((s.surface(r.at(6.0)).n - Vec3::NEG_Z).length() < 2e-5);
        // From below the near root is kept.
        let r = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        assert!((s.intersect(&r, 1e9).unwrap() - 4.0).abs() < 1e-5);
        // A band: both roots cut along the axis, a side hit through the band.
        let band = Sphere::partial(Transform::IDENTITY, 1.0, -0.5, 0.5, 360.0, false);
        assert!(band.intersect(&r, 1e9).is_none());
        let side = Ray::new(Vec3::new(-5.0, 0.0, 0.2), Vec3::X);
        assert!(band.intersect(&side, 1e9).is_some());
        // phimax: half a sphere (y >= 0), entered from -y through the cut.
        let half = Sphere::partial(Transform::IDENTITY, 1.0, -1.0, 1.0, 180.0, false);
        let r = Ray::new(Vec3::new(0.0, -5.0, 0.0), Vec3::Y);
        assert!((half.intersect(&r, 1e9).unwrap() - 6.0).abs() < 1e-5);
        let r = Ray::new(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y);
        assert!((half.intersect(&r, 1e9).unwrap() - 4.0).abs() < 1e-5);
        // zmin/zmax beyond the radius clamp to it: a full sphere.
        let s = Sphere::partial(Transform::IDENTITY, 1.0, -3.0, 3.0, 360.0, false);
        assert!(s.is_full());
        assert_eq!((s.z_min, s.z_max), (-1.0, 1.0));
    }

    #[test]
    fn surface_and_area_follow_pbrt() {
        let s = Sphere::partial(Transform::IDENTITY, 2.0, -1.0, 2.0, 90.0, false);
        assert!((s.area() - PI / 2.0 * 2.0 * 3.0).abs() < 1e-5);
        // At phi = 45 degrees on the equator: u = 1/2, v = (theta - theta_zmin) /
        // (theta_zmax - theta_zmin) with theta_zmin = acos(-1/2), theta_zmax = 0.
        let p = Vec3::new(2.0f32.sqrt(), 2.0f32.sqrt(), 0.0);
        let h = s.surface(p);
        let want_v = (PI / 2.0 - 2.0 * PI / 3.0) / (0.0 - 2.0 * PI / 3.0);
        assert!(
            (h.uv - Vec2::new(0.5, want_v)).length() < 1e-5,
            "{:?}",
            h.uv
        );
        assert!((h.n - p / 2.0).length() < 1e-5);
        assert!((h.dpdu - Vec3::new(-p.y, p.x, 0.0) * (PI / 2.0)).length() < 1e-4);
        // The full sphere's parametrisation is unchanged: v = (pi - theta) / pi.
        let full = Sphere::new(Transform::IDENTITY, 1.0, false);
        assert!((full.surface(Vec3::Z).uv.y - 1.0).abs() < 1e-5);
        assert!((full.area() - 4.0 * PI).abs() < 1e-5);
    }

    #[test]
    fn orientation_follows_reverse_orientation_and_mirrors() {
        let p = Vec3::new(0.0, 0.6, 0.8);
        let cap = |t: Transform, rev: bool| Sphere::partial(t, 1.0, 0.0, 1.0, 360.0, rev);
        assert!((cap(Transform::IDENTITY, true).surface(p).n + p).length() < 1e-5);
        let mirror = Transform::scale(Vec3::new(1.0, -1.0, 1.0)).unwrap();
        let m = cap(mirror, false);
        assert!(
            (m.surface(Vec3::new(0.0, -0.6, 0.8)).n - Vec3::new(0.0, 0.6, -0.8)).length() < 1e-5
        );
        // Samples carry the same orientation as hits.
        let s = m.sample_area(Vec2::new(0.4, 0.7));
        assert!(s.n.dot(s.p) < 0.0);
    }

    #[test]
    fn area_matches_random_line_crossings() {
        let moved = Transform::translate(Vec3::new(0.3, -0.2, 0.1))
            .compose(&Transform::rotate(65.0, Vec3::new(1.0, 0.5, 0.0)).unwrap());
        for (name, s) in [
            ("full", Sphere::new(Transform::IDENTITY, 1.0, false)),
            (
                "cap",
                Sphere::partial(Transform::IDENTITY, 1.0, 0.3, 1.0, 360.0, false),
            ),
            ("band", Sphere::partial(moved, 1.2, -0.7, 0.4, 230.0, false)),
        ] {
            check_area(name, &Analytic::Sphere(s), Vec3::ZERO, 2.0);
        }
    }

    #[test]
    fn partial_samples_are_uniform_by_area() {
        let s = Sphere::partial(Transform::IDENTITY, 1.5, -0.9, 1.2, 300.0, false);
        let phi_max = s.phi_max;
        check_uniform_by_area("band", &Analytic::Sphere(s), |p| {
            Vec2::new((p.z + 0.9) / 2.1, super::super::azimuth(p) / phi_max)
        });
    }

    #[test]
    fn sampling_density_matches_pdf() {
        // Full spheres: cone sampling from outside (only the near side), area sampling
        // from inside.
        let full = Sphere::new(Transform::translate(Vec3::new(0.0, 0.0, 1.0)), 1.0, false);
        check_sampling(
            "full outside",
            &Analytic::Sphere(full.clone()),
            Vec3::new(0.5, 0.4, -0.6),
            true,
        );
        check_sampling(
            "full inside",
            &Analytic::Sphere(full),
            Vec3::new(0.3, 0.0, 1.4),
            false,
        );
        // Partial spheres, by area, from outside (rays can meet two points) and inside.
        let band = Sphere::partial(Transform::IDENTITY, 1.0, -0.3, 0.8, 270.0, true);
        check_solid_angle(
            "band outside",
            &Analytic::Sphere(band.clone()),
            Vec3::new(1.2, -0.8, 0.5),
        );
        check_sampling(
            "band inside",
            &Analytic::Sphere(band),
            Vec3::new(0.1, 0.2, -0.1),
            false,
        );
    }
}
