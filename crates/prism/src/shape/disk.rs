//! Disks (pbrt-v4 section 6.3): the annulus `inner_radius <= r <= radius`, `phi <=
//! phimax` in the plane `z = height` of object space, facing +z. Sampled uniformly by
//! area over the annular sector that exists (pbrt-v4 samples the whole disk, ignoring
//! the inner radius and phimax; prism does not put samples where there is no surface).

use super::{area_sample_to_solid_angle, azimuth, Differentials, ShapeSample, SurfaceHit};
use crate::geometry::{Bounds3, Frame, Ray, Transform};
use crate::sampling::warp;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct Disk {
    pub height: f32,
    pub radius: f32,
    pub inner_radius: f32,
    /// Azimuthal extent in radians, in (0, 2 pi].
    pub phi_max: f32,
    pub world_from_object: Transform,
    pub flip_normals: bool,
    /// Oriented world-space normal (the same everywhere).
    n: Vec3,
    /// World-space area: the plane maps affinely, so any transform keeps it exact.
    area: f32,
}

impl Disk {
    /// A disk; `phi_max_deg` is in degrees, clamped to [0, 360] as pbrt-v4 does.
    pub fn new(
        world_from_object: Transform,
        height: f32,
        radius: f32,
        inner_radius: f32,
        phi_max_deg: f32,
        reverse_orientation: bool,
    ) -> Self {
        let flip_normals = reverse_orientation ^ world_from_object.swaps_handedness();
        let phi_max = phi_max_deg.clamp(0.0, 360.0).to_radians();
        let n = world_from_object.normal(Vec3::Z).normalize();
        let stretch = world_from_object
            .vector(Vec3::X)
            .cross(world_from_object.vector(Vec3::Y))
            .length();
        Self {
            height,
            radius,
            inner_radius,
            phi_max,
            world_from_object,
            flip_normals,
            n: if flip_normals { -n } else { n },
            area: phi_max * 0.5 * (radius * radius - inner_radius * inner_radius) * stretch,
        }
    }

    pub fn bounds(&self) -> Bounds3 {
        let r = self.radius;
        self.world_from_object.bounds(&Bounds3 {
            min: Vec3::new(-r, -r, self.height),
            max: Vec3::new(r, r, self.height),
        })
    }

    /// phimax (r^2 - ri^2) / 2, in world units.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Hit distance in (0, t_max), in units of the world ray's direction.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        let inv = self.world_from_object.inverse();
        let o = inv.point(ray.o);
        let d = inv.vector(ray.d);
        if d.z == 0.0 {
            return None;
        }
        let t = (self.height - o.z) / d.z;
        if t <= 0.0 || t >= t_max {
            return None;
        }
        let p = o + d * t;
        let dist2 = p.x * p.x + p.y * p.y;
        if dist2 > self.radius * self.radius || dist2 < self.inner_radius * self.inner_radius {
            return None;
        }
        if self.phi_max < 2.0 * PI && azimuth(p) > self.phi_max {
            return None;
        }
        Some(t)
    }

    /// Surface data at world point `p_world` on the disk: pbrt-v4's (u, v) =
    /// (phi / phimax, (r - r_hit) / (r - ri)) and dp/du.
    pub fn surface(&self, p_world: Vec3) -> SurfaceHit {
        let mut p_obj = self.world_from_object.inverse().point(p_world);
        p_obj.z = self.height;
        let p = self.world_from_object.point(p_obj);
        let r_hit = (p_obj.x * p_obj.x + p_obj.y * p_obj.y).sqrt();
        let uv = Vec2::new(
            azimuth(p_obj) / self.phi_max,
            (self.radius - r_hit) / (self.radius - self.inner_radius),
        );
        let dpdu_obj = Vec3::new(-self.phi_max * p_obj.y, self.phi_max * p_obj.x, 0.0);
        let mut dpdu = self.world_from_object.vector(dpdu_obj);
        if dpdu.length_squared() < 1e-12 {
            dpdu = Frame::from_z(self.n).x;
        }
        SurfaceHit {
            p,
            n: self.n,
            ns: self.n,
            uv,
            dpdu,
        }
    }

    /// pbrt-v4's dp/du and dp/dv at world point `p_world` (a flat disk's normal does not
    /// change).
    pub fn differentials(&self, p_world: Vec3) -> Differentials {
        let mut p = self.world_from_object.inverse().point(p_world);
        p.z = self.height;
        let r_hit = (p.x * p.x + p.y * p.y).sqrt();
        let dpdu = Vec3::new(-self.phi_max * p.y, self.phi_max * p.x, 0.0);
        let dpdv = if r_hit > 0.0 {
            Vec3::new(p.x, p.y, 0.0) * ((self.inner_radius - self.radius) / r_hit)
        } else {
            Vec3::ZERO
        };
        Differentials {
            dpdu,
            dpdv,
            dndu: Vec3::ZERO,
            dndv: Vec3::ZERO,
        }
        .transformed(&self.world_from_object)
    }

    /// A point uniformly distributed over the disk's area, with density 1 / area.
    pub fn sample_area(&self, u: Vec2) -> ShapeSample {
        let pd = if self.inner_radius == 0.0 && self.phi_max >= 2.0 * PI {
            // The whole disk: the concentric map keeps the stratification (pbrt-v4).
            warp::sample_uniform_disk_concentric(u) * self.radius
        } else {
            let (r2, ri2) = (
                self.radius * self.radius,
                self.inner_radius * self.inner_radius,
            );
            let r = (ri2 + (r2 - ri2) * u.x).sqrt();
            let (s, c) = (u.y * self.phi_max).sin_cos();
            Vec2::new(r * c, r * s)
        };
        ShapeSample {
            p: self
                .world_from_object
                .point(Vec3::new(pd.x, pd.y, self.height)),
            n: self.n,
            pdf: 1.0 / self.area,
        }
    }

    /// A point on the disk for illuminating `p_ref`, with its solid-angle density there.
    pub fn sample_from(&self, p_ref: Vec3, u: Vec2) -> Option<ShapeSample> {
        area_sample_to_solid_angle(p_ref, self.sample_area(u))
    }

    /// Solid-angle density of `sample_from` at `p_ref` for the point `p` (normal `n`) a
    /// ray found on the disk.
    pub fn pdf_from(&self, p_ref: Vec3, p: Vec3, n: Vec3) -> f32 {
        super::uniform_area_pdf_to_solid_angle(p_ref, p, n, self.area)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::testing::{check_area, check_sampling, check_uniform_by_area};
    use crate::shape::Analytic;

    fn down(o: Vec3) -> Ray {
        Ray::new(o, Vec3::NEG_Z)
    }

    #[test]
    fn hits_the_annular_sector_only() {
        let d = Disk::new(Transform::IDENTITY, 0.5, 1.0, 0.4, 90.0, false);
        // Inside the sector, at phi = 45 degrees and r = 0.7.
        let p = Vec3::new(0.5, 0.5, 3.0);
        assert!((d.intersect(&down(p), f32::INFINITY).unwrap() - 2.5).abs() < 1e-6);
        // Bounded rays stop short.
        assert!(d.intersect(&down(p), 2.5).is_none());
        // The hole, beyond the rim, outside phimax, behind the origin, parallel.
        assert!(d.intersect(&down(Vec3::new(0.2, 0.2, 3.0)), 1e9).is_none());
        assert!(d.intersect(&down(Vec3::new(0.8, 0.8, 3.0)), 1e9).is_none());
        assert!(d.intersect(&down(Vec3::new(-0.5, 0.5, 3.0)), 1e9).is_none());
        assert!(d.intersect(&down(Vec3::new(0.5, -0.5, 3.0)), 1e9).is_none());
        assert!(d.intersect(&down(Vec3::new(0.5, 0.5, 0.0)), 1e9).is_none());
        assert!(d
            .intersect(&Ray::new(Vec3::new(-2.0, 0.3, 0.5), Vec3::X), 1e9)
            .is_none());
        // From below it is hit too (a disk is one surface, seen from both sides).
        let up = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z);
        assert!((d.intersect(&up, 1e9).unwrap() - 1.5).abs() < 1e-6);
    }

    #[test]
    fn surface_follows_pbrt() {
        let d = Disk::new(Transform::IDENTITY, 0.5, 1.0, 0.4, 90.0, false);
        let h = d.surface(Vec3::new(0.0, 0.7, 0.5));
        assert_eq!(h.n, Vec3::Z);
        // u = phi / phimax = 1, v = (r - r_hit) / (r - ri) = 0.5.
        assert!((h.uv - Vec2::new(1.0, 0.5)).length() < 1e-5, "{:?}", h.uv);
        // dp/du = phimax (-y, x, 0).
        assert!((h.dpdu - Vec3::new(-0.7 * PI / 2.0, 0.0, 0.0)).length() < 1e-5);
        assert!((d.area() - PI / 2.0 * 0.5 * (1.0 - 0.16)).abs() < 1e-6);
    }

    #[test]
    fn orientation_follows_reverse_orientation_and_mirrors() {
        let p = Vec3::new(0.3, 0.2, 0.0);
        let flip = |t: Transform, rev: bool| Disk::new(t, 0.0, 1.0, 0.0, 360.0, rev);
        assert_eq!(flip(Transform::IDENTITY, true).surface(p).n, Vec3::NEG_Z);
        // A mirror along z flips the normal as it does a sphere's and a mesh's.
        let mirror = Transform::scale(Vec3::new(1.0, 1.0, -1.0)).unwrap();
        assert_eq!(flip(mirror, false).surface(p).n, Vec3::Z);
        assert_eq!(flip(mirror, true).surface(p).n, Vec3::NEG_Z);
        let mirror_x = Transform::scale(Vec3::new(-1.0, 1.0, 1.0)).unwrap();
        assert_eq!(flip(mirror_x, false).surface(p).n, Vec3::NEG_Z);
        // Samples carry the same normal as hits.
        let d = flip(mirror_x, false);
        assert_eq!(d.sample_area(Vec2::new(0.3, 0.6)).n, Vec3::NEG_Z);
    }

    #[test]
    fn area_matches_random_line_crossings() {
        let stretch = Transform::rotate(30.0, Vec3::new(1.0, 1.0, 0.0))
            .unwrap()
            .compose(&Transform::scale(Vec3::new(2.0, 0.5, 3.0)).unwrap());
        for (name, d) in [
            (
                "disk",
                Disk::new(Transform::IDENTITY, 0.2, 1.0, 0.0, 360.0, false),
            ),
            (
                "annulus",
                Disk::new(Transform::IDENTITY, 0.0, 1.0, 0.6, 250.0, false),
            ),
            ("stretched", Disk::new(stretch, 0.1, 1.0, 0.3, 300.0, false)),
        ] {
            check_area(name, &Analytic::Disk(d), Vec3::ZERO, 2.5);
        }
    }

    #[test]
    fn samples_are_uniform_by_area() {
        let d = Disk::new(Transform::translate(Vec3::Z), 0.5, 2.0, 0.5, 200.0, false);
        let (r2, ri2, phi_max) = (4.0, 0.25, d.phi_max);
        check_uniform_by_area("annulus", &Analytic::Disk(d), |p| {
            let q = p - Vec3::new(0.0, 0.0, 1.5);
            Vec2::new(
                (q.x * q.x + q.y * q.y - ri2) / (r2 - ri2),
                super::super::azimuth(q) / phi_max,
            )
        });
        let full = Disk::new(Transform::IDENTITY, 0.0, 1.0, 0.0, 360.0, false);
        check_uniform_by_area("concentric", &Analytic::Disk(full), |p| {
            Vec2::new(p.x * p.x + p.y * p.y, super::super::azimuth(p) / (2.0 * PI))
        });
    }

    #[test]
    fn sampling_density_matches_pdf() {
        let d = Disk::new(Transform::IDENTITY, 0.0, 1.0, 0.3, 270.0, false);
        check_sampling(
            "annulus",
            &Analytic::Disk(d),
            Vec3::new(0.2, -0.3, 0.6),
            false,
        );
        let turned = Transform::translate(Vec3::new(0.5, 0.0, 1.0))
            .compose(&Transform::rotate(70.0, Vec3::X).unwrap());
        // Reversed, and seen from points down to 0.064 from its plane (where the
        // density is far from constant across the image of the disk).
        for p in [
            Vec3::new(-0.2, -0.8, 0.5),
            Vec3::new(-0.2, -1.0, 0.3),
            Vec3::new(-0.2, -0.4, 0.3),
        ] {
            let d = Disk::new(turned, 0.2, 1.5, 0.0, 360.0, true);
            check_sampling("turned", &Analytic::Disk(d), p, false);
        }
    }

    #[test]
    fn solid_angle_on_axis() {
        // E[1 / pdf] over samples is the solid angle: 2 pi (1 - h / sqrt(h^2 + R^2)).
        let (h, r) = (0.7f32, 1.3f32);
        let d = Disk::new(Transform::IDENTITY, h, r, 0.0, 360.0, true);
        let mut rng = crate::sampling::Pcg32::new(1, 2);
        let n = 100_000;
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let x = d
                .sample_from(Vec3::ZERO, Vec2::new(rng.uniform(), rng.uniform()))
                .map_or(0.0, |x| 1.0 / x.pdf as f64);
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let se = ((s2 / n as f64 - mean * mean) / n as f64).sqrt();
        let want = 2.0 * std::f64::consts::PI * (1.0 - h as f64 / (h as f64).hypot(r as f64));
        assert!((mean - want).abs() < 4.0 * se, "{mean} +- {se} vs {want}");
    }
}
