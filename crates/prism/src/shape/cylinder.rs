//! Cylinders (pbrt-v4 section 6.4): the open tube `x^2 + y^2 = r^2`, `zmin <= z <=
//! zmax`, `phi <= phimax` about the object-space z axis, normals facing away from the
//! axis. Sampled uniformly by area (uniform in z and phi), as pbrt-v4.

use super::{
    area_sample_to_solid_angle, azimuth, weingarten, Differentials, ShapeSample, SurfaceHit,
};
use crate::geometry::{Bounds3, Ray, Transform};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct Cylinder {
    pub radius: f32,
    pub z_min: f32,
    pub z_max: f32,
    /// Azimuthal extent in radians, in (0, 2 pi].
    pub phi_max: f32,
    pub world_from_object: Transform,
    pub flip_normals: bool,
    /// World-space area; exact for transforms that scale x and y alike.
    area: f32,
}

impl Cylinder {
    /// A cylinder; `phi_max_deg` is in degrees, clamped to [0, 360] as pbrt-v4 does.
    pub fn new(
        world_from_object: Transform,
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max_deg: f32,
        reverse_orientation: bool,
    ) -> Self {
        let flip_normals = reverse_orientation ^ world_from_object.swaps_handedness();
        let (z_min, z_max) = (z_min.min(z_max), z_min.max(z_max));
        let phi_max = phi_max_deg.clamp(0.0, 360.0).to_radians();
        let stretch =
            world_from_object.vector(Vec3::X).length() * world_from_object.vector(Vec3::Z).length();
        Self {
            radius,
            z_min,
            z_max,
            phi_max,
            world_from_object,
            flip_normals,
            area: phi_max * radius * (z_max - z_min) * stretch,
        }
    }

    pub fn bounds(&self) -> Bounds3 {
        let r = self.radius;
        self.world_from_object.bounds(&Bounds3 {
            min: Vec3::new(-r, -r, self.z_min),
            max: Vec3::new(r, r, self.z_max),
        })
    }

    /// phimax r (zmax - zmin), in world units.
    pub fn area(&self) -> f32 {
        self.area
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
        let a = d.x * d.x + d.y * d.y;
        if a == 0.0 {
            return None;
        }
        let b = 2.0 * (d.x * o.x + d.y * o.y);
        let r = self.radius;
        // The discriminant from the perpendicular distance to the axis (pbrt-v4 6.4.2).
        let f = b / (2.0 * a);
        let (fx, fy) = (o.x - f * d.x, o.y - f * d.y);
        let len = (fx * fx + fy * fy).sqrt();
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
        let c = o.x * o.x + o.y * o.y - r * r;
        let (mut t0, mut t1) = (q / a, if q != 0.0 { c / q } else { q / a });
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
            let p = o + d * t;
            if p.z >= self.z_min
                && p.z <= self.z_max
                && (self.phi_max >= 2.0 * PI || azimuth(p) <= self.phi_max)
            {
                return Some(t);
            }
        }
        None
    }

    /// Surface data at world point `p_world` on the cylinder: pbrt-v4's (u, v) =
    /// (phi / phimax, (z - zmin) / (zmax - zmin)) and dp/du.
    pub fn surface(&self, p_world: Vec3) -> SurfaceHit {
        let mut p_obj = self.world_from_object.inverse().point(p_world);
        // Reproject onto the surface to remove the hit point's round-off.
        let rho = (p_obj.x * p_obj.x + p_obj.y * p_obj.y).sqrt();
        if rho > 0.0 {
            p_obj.x *= self.radius / rho;
            p_obj.y *= self.radius / rho;
        }
        let p = self.world_from_object.point(p_obj);
        let uv = Vec2::new(
            azimuth(p_obj) / self.phi_max,
            (p_obj.z - self.z_min) / (self.z_max - self.z_min),
        );
        let dpdu_obj = Vec3::new(-self.phi_max * p_obj.y, self.phi_max * p_obj.x, 0.0);
        let n = self.normal_at(p_obj);
        SurfaceHit {
            p,
            n,
            ns: n,
            uv,
            dpdu: self.world_from_object.vector(dpdu_obj),
        }
    }

    /// pbrt-v4's dp/du, dp/dv and (by the Weingarten equations, of the outward normal
    /// whatever the orientation) dn/du, dn/dv at world point `p_world`.
    pub fn differentials(&self, p_world: Vec3) -> Differentials {
        let mut p = self.world_from_object.inverse().point(p_world);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        if rho > 0.0 {
            p.x *= self.radius / rho;
            p.y *= self.radius / rho;
        }
        let phi_max = self.phi_max;
        let dpdu = Vec3::new(-phi_max * p.y, phi_max * p.x, 0.0);
        let dpdv = Vec3::new(0.0, 0.0, self.z_max - self.z_min);
        let d2pduu = -phi_max * phi_max * Vec3::new(p.x, p.y, 0.0);
        let (dndu, dndv) = weingarten(dpdu, dpdv, d2pduu, Vec3::ZERO, Vec3::ZERO);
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
        let n = self
            .world_from_object
            .normal(Vec3::new(p_obj.x, p_obj.y, 0.0))
            .normalize();
        if self.flip_normals {
            -n
        } else {
            n
        }
    }

    /// A point uniformly distributed over the cylinder's area, with density 1 / area.
    pub fn sample_area(&self, u: Vec2) -> ShapeSample {
        let z = self.z_min + (self.z_max - self.z_min) * u.x;
        let (s, c) = (u.y * self.phi_max).sin_cos();
        let p_obj = Vec3::new(self.radius * c, self.radius * s, z);
        ShapeSample {
            p: self.world_from_object.point(p_obj),
            n: self.normal_at(p_obj),
            pdf: 1.0 / self.area,
        }
    }

    /// A point on the cylinder for illuminating `p_ref`, with its solid-angle density.
    pub fn sample_from(&self, p_ref: Vec3, u: Vec2) -> Option<ShapeSample> {
        area_sample_to_solid_angle(p_ref, self.sample_area(u))
    }

    /// Solid-angle density of `sample_from` at `p_ref` for the point `p` (normal `n`) a
    /// ray found on the cylinder.
    pub fn pdf_from(&self, p_ref: Vec3, p: Vec3, n: Vec3) -> f32 {
        super::uniform_area_pdf_to_solid_angle(p_ref, p, n, self.area)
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
    fn hits_use_the_far_root_when_the_near_one_is_clipped() {
        let c = Cylinder::new(Transform::IDENTITY, 1.0, 0.0, 1.0, 180.0, false);
        // Across the axis at z = 0.5 from -y: the near wall (phi = 270) is cut away, the
        // far one (phi = 90) is hit from inside.
        let r = Ray::new(Vec3::new(0.0, -5.0, 0.5), Vec3::Y);
        assert!((c.intersect(&r, 1e9).unwrap() - 6.0).abs() < 1e-5);
        assert!(c.intersect(&r, 5.9).is_none());
        let h = c.surface(r.at(6.0));
        assert!((h.n - Vec3::Y).length() < 1e-6, "outward normal {:?}", h.n);
        // From +y the near wall is hit.
        let r = Ray::new(Vec3::new(0.0, 5.0, 0.5), Vec3::NEG_Y);
        assert!((c.intersect(&r, 1e9).unwrap() - 4.0).abs() < 1e-5);
        // A slanted ray below zmin at the near wall and inside at the far one.
        let d = Vec3::new(2.0, 0.0, 0.8).normalize();
        let r = Ray::new(Vec3::new(-3.0, 0.0, -1.0), d);
        let t = c.intersect(&r, 1e9).unwrap();
        assert!((r.at(t) - Vec3::new(1.0, 0.0, 0.6)).length() < 1e-5);
        // Both walls clipped: above zmax at both.
        let r = Ray::new(Vec3::new(-3.0, 0.1, 2.0), Vec3::X);
        assert!(c.intersect(&r, 1e9).is_none());
        // Along the axis: never.
        assert!(c.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), 1e9).is_none());
    }

    #[test]
    fn surface_follows_pbrt() {
        let c = Cylinder::new(Transform::IDENTITY, 2.0, -1.0, 3.0, 360.0, false);
        let h = c.surface(Vec3::new(0.0, -2.0, 2.0));
        // u = phi / phimax = 3/4, v = (z - zmin) / (zmax - zmin) = 3/4.
        assert!((h.uv - Vec2::new(0.75, 0.75)).length() < 1e-6);
        assert!((h.n - Vec3::NEG_Y).length() < 1e-6);
        assert!((h.dpdu - Vec3::new(4.0 * PI, 0.0, 0.0)).length() < 1e-4);
        assert!((c.area() - 2.0 * PI * 2.0 * 4.0).abs() < 1e-4);
        let rev = Cylinder::new(Transform::IDENTITY, 2.0, -1.0, 3.0, 360.0, true);
        assert!((rev.surface(Vec3::new(0.0, -2.0, 2.0)).n - Vec3::Y).length() < 1e-6);
        let mirror = Transform::scale(Vec3::new(-1.0, 1.0, 1.0)).unwrap();
        let m = Cylinder::new(mirror, 2.0, -1.0, 3.0, 360.0, false);
        assert!((m.surface(Vec3::new(0.0, -2.0, 2.0)).n - Vec3::Y).length() < 1e-6);
        assert!(
            m.sample_area(Vec2::new(0.5, 0.3))
                .n
                .dot(Vec3::new(0.0, 0.0, 1.0))
                .abs()
                < 1e-6
        );
    }

    #[test]
    fn area_matches_random_line_crossings() {
        let tall = Transform::rotate(40.0, Vec3::new(0.0, 1.0, 1.0))
            .unwrap()
            .compose(&Transform::scale(Vec3::new(0.5, 0.5, 2.0)).unwrap());
        for (name, c) in [
            (
                "cylinder",
                Cylinder::new(Transform::IDENTITY, 1.0, -1.0, 1.0, 360.0, false),
            ),
            (
                "cut",
                Cylinder::new(Transform::IDENTITY, 0.8, -0.3, 1.2, 120.0, false),
            ),
            ("scaled", Cylinder::new(tall, 1.0, -0.5, 0.5, 300.0, false)),
        ] {
            check_area(name, &Analytic::Cylinder(c), Vec3::ZERO, 2.5);
        }
    }

    #[test]
    fn samples_are_uniform_by_area() {
        let c = Cylinder::new(Transform::IDENTITY, 0.7, -0.2, 0.9, 250.0, false);
        let phi_max = c.phi_max;
        check_uniform_by_area("cylinder", &Analytic::Cylinder(c), |p| {
            Vec2::new((p.z + 0.2) / 1.1, super::super::azimuth(p) / phi_max)
        });
    }

    #[test]
    fn sampling_density_matches_pdf() {
        // Outside (a ray can meet two points), inside on the axis, and turned (a mirrored
        // orientation), from outside and inside.
        let c = Cylinder::new(Transform::IDENTITY, 1.0, -0.5, 1.0, 270.0, false);
        check_solid_angle(
            "outside",
            &Analytic::Cylinder(c.clone()),
            Vec3::new(1.3, 0.6, 0.2),
        );
        check_sampling(
            "axis",
            &Analytic::Cylinder(c),
            Vec3::new(0.0, 0.0, 0.1),
            false,
        );
        let turned = Transform::translate(Vec3::new(0.2, 0.1, 0.0))
            .compose(&Transform::rotate(50.0, Vec3::Y).unwrap());
        let c = Cylinder::new(turned, 0.8, -1.0, 1.0, 360.0, true);
        check_solid_angle(
            "turned outside",
            &Analytic::Cylinder(c.clone()),
            Vec3::new(0.9, 0.3, -1.5),
        );
        check_sampling(
            "turned inside",
            &Analytic::Cylinder(c),
            Vec3::new(0.3, 0.2, 0.1),
            false,
        );
    }
}
