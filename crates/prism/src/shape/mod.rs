//! Shapes: geometry that rays hit and area lights sample (pbrt-v4 chapter 6). The set is
//! closed (triangles, and the analytic sphere, disk and cylinder), so the hot path
//! dispatches on enums: triangles are their own `ShapeRef` variant, and the analytic
//! shapes share one side table ([`Analytic`]). Bilinear patches ([`bilinear`]) and Loop
//! subdivision surfaces ([`loopsubdiv`]) are turned into triangles at load.

pub mod bilinear;
pub mod cylinder;
pub mod deforming;
pub mod disk;
pub mod loopsubdiv;
pub mod obj;
pub mod ply;
pub mod sphere;
#[cfg(test)]
mod testing;
pub mod triangle;

pub use cylinder::Cylinder;
pub use deforming::{DeformingHit, DeformingMesh};
pub use disk::Disk;
pub use sphere::Sphere;
pub use triangle::{TriangleMesh, WatertightRay};

use crate::geometry::{Bounds3, Ray};
use crate::sampling::{spherical, warp};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Local geometry at a surface point, in world space.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    pub p: Vec3,
    /// Geometric normal, on the side the shape's orientation says is outside.
    pub n: Vec3,
    /// Shading normal (interpolated), on the same side as `n`.
    pub ns: Vec3,
    pub uv: Vec2,
    pub dpdu: Vec3,
}

/// A point sampled on a shape, with its density (by area, or by solid angle where the
/// sampler says so).
#[derive(Clone, Copy, Debug)]
pub struct ShapeSample {
    pub p: Vec3,
    pub n: Vec3,
    pub pdf: f32,
}

/// Converts a density with respect to area at `p` (normal `n`) to one with respect to
/// solid angle seen from `p_ref`: pdf_A d^2 / |cos theta|, as 1 / (area |cos|) d^2 for a
/// uniformly sampled shape of `area`. Zero where the conversion is degenerate.
#[inline]
pub fn uniform_area_pdf_to_solid_angle(p_ref: Vec3, p: Vec3, n: Vec3, area: f32) -> f32 {
    let wi = p - p_ref;
    let d2 = wi.length_squared();
    // |cos| = |n . wi| / d, so d^2 / |cos| = d^3 / |n . wi|.
    let n_dot = n.dot(wi).abs();
    if n_dot == 0.0 || d2 == 0.0 || area == 0.0 {
        return 0.0;
    }
    d2 * d2.sqrt() / (n_dot * area)
}

/// Solid angles (sr) between which a triangle may be sampled by the spherical triangle
/// it subtends (pbrt-v4's `Triangle::MinSphericalSampleArea`, `MaxSphericalSampleArea`):
/// below, area sampling is already near-optimal and the spherical construction loses
/// precision in f32; above, the reference point is almost in the triangle's plane.
pub const MIN_SPHERICAL_SAMPLE_AREA: f32 = 3e-4;
pub const MAX_SPHERICAL_SAMPLE_AREA: f32 = 6.22;

/// Area over squared distance (to the centroid) below which a triangle is area-sampled
/// from a medium point: roughly its solid angle, at which the 1/r^2 and cosine that area
/// sampling leaves in the estimate vary by little across it (relative variance about
/// 0.02 omega^2 head-on, omega tan^2(theta) / 12 seen at theta), while Arvo's map costs
/// about as much as a shadow ray.
pub const SPHERICAL_SAMPLING_MIN_AREA_RATIO: f32 = 0.1;

/// The spherical triangle `v` (of `area`) subtends at the medium point `p_ref` if it is
/// to be sampled by solid angle from there: close enough for it to matter
/// (`SPHERICAL_SAMPLING_MIN_AREA_RATIO`), within pbrt-v4's stable range of solid
/// angles. Otherwise a triangle is sampled by area.
///
/// pbrt-v4 samples by solid angle from surfaces too, with a bilinear approximation of
/// the receiver's cosine in front, and from any point where it is numerically stable.
/// Measured (docs/design.md, "Light sampling of triangles"): from surfaces on the
/// Cornell box that gains 3% in relMSE at equal samples and costs 40% in render time, as
/// the receiver's cosine tempers the 1/r^2 that area sampling leaves and the light's
/// cosine cancels against it. A point in a medium has no such factor, so one near a
/// light sees the full 1/r^2: there solid-angle sampling lowers cornell-fog's relMSE by
/// a fifth, and restricted to close triangles keeps that gain at a third of the cost.
#[inline]
fn spherical_from(v: &[Vec3; 3], area: f32, p_ref: Vec3) -> Option<spherical::SphericalTriangle> {
    let centroid = (v[0] + v[1] + v[2]) * (1.0 / 3.0);
    if area < SPHERICAL_SAMPLING_MIN_AREA_RATIO * (centroid - p_ref).length_squared() {
        return None;
    }
    spherical::SphericalTriangle::new(v, p_ref)
        .filter(|t| (MIN_SPHERICAL_SAMPLE_AREA..=MAX_SPHERICAL_SAMPLE_AREA).contains(&t.area))
}

/// A point on the triangle `v` (of `area`) for lighting `p_ref` (shading normal `n_ref`
/// on a surface, zero in a medium): see `spherical_from` for the choice of solid-angle
/// or area sampling. Returns the barycentrics and, when sampled by solid angle, that
/// density (`None`: convert 1 / area).
#[inline]
pub fn sample_triangle_from(
    v: &[Vec3; 3],
    area: f32,
    p_ref: Vec3,
    n_ref: Vec3,
    u: Vec2,
) -> Option<([f32; 3], Option<f32>)> {
    // From a surface, the area sample inline (this is every light sample of the path
    // integrator); from a medium point, the test and Arvo's map out of line.
    if n_ref != Vec3::ZERO {
        return Some((warp::sample_uniform_triangle(u), None));
    }
    sample_triangle_from_medium(v, area, p_ref, u)
}

#[inline(never)]
fn sample_triangle_from_medium(
    v: &[Vec3; 3],
    area: f32,
    p_ref: Vec3,
    u: Vec2,
) -> Option<([f32; 3], Option<f32>)> {
    let Some(t) = spherical_from(v, area, p_ref) else {
        return Some((warp::sample_uniform_triangle(u), None));
    };
    let w = t.sample(u)?;
    Some((
        spherical::barycentrics_along(v, p_ref, w),
        Some(1.0 / t.area),
    ))
}

/// Solid-angle density of `sample_triangle_from` at `p_ref` for a point of the
/// triangle, or `None` where it samples by area (the caller converts 1 / area).
#[inline]
pub fn triangle_pdf_from(v: &[Vec3; 3], area: f32, p_ref: Vec3, n_ref: Vec3) -> Option<f32> {
    if n_ref != Vec3::ZERO {
        return None;
    }
    spherical_from(v, area, p_ref).map(|t| 1.0 / t.area)
}

/// Azimuth in [0, 2 pi) of an object-space point about the z axis.
#[inline]
fn azimuth(p: Vec3) -> f32 {
    let phi = p.y.atan2(p.x);
    if phi < 0.0 {
        phi + 2.0 * PI
    } else {
        phi
    }
}

/// Turns a sample with a density by area into one by solid angle at `p_ref` (pbrt-v4's
/// area-to-solid-angle conversion in `Shape::Sample(ctx, u)`); `None` where the
/// conversion is degenerate (a grazing or coincident point).
#[inline]
fn area_sample_to_solid_angle(p_ref: Vec3, s: ShapeSample) -> Option<ShapeSample> {
    let wi = s.p - p_ref;
    let d2 = wi.length_squared();
    if d2 == 0.0 {
        return None;
    }
    let cos = s.n.dot(wi).abs() / d2.sqrt();
    let pdf = s.pdf * d2 / cos;
    (pdf.is_finite() && pdf > 0.0).then_some(ShapeSample { pdf, ..s })
}

/// An analytic (quadric) shape.
#[derive(Clone, Debug)]
pub enum Analytic {
    Sphere(Sphere),
    Disk(Disk),
    Cylinder(Cylinder),
}

impl Analytic {
    pub fn bounds(&self) -> Bounds3 {
        match self {
            Analytic::Sphere(s) => s.bounds(),
            Analytic::Disk(s) => s.bounds(),
            Analytic::Cylinder(s) => s.bounds(),
        }
    }

    /// World-space surface area.
    pub fn area(&self) -> f32 {
        match self {
            Analytic::Sphere(s) => s.area(),
            Analytic::Disk(s) => s.area(),
            Analytic::Cylinder(s) => s.area(),
        }
    }

    /// Nearest hit distance in (0, t_max).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<f32> {
        match self {
            Analytic::Sphere(s) => s.intersect(ray, t_max),
            Analytic::Disk(s) => s.intersect(ray, t_max),
            Analytic::Cylinder(s) => s.intersect(ray, t_max),
        }
    }

    /// Surface data at a world point found by `intersect`.
    pub fn surface(&self, p_world: Vec3) -> SurfaceHit {
        match self {
            Analytic::Sphere(s) => s.surface(p_world),
            Analytic::Disk(s) => s.surface(p_world),
            Analytic::Cylinder(s) => s.surface(p_world),
        }
    }

    /// A point for illuminating `p_ref`, with its solid-angle density at `p_ref`.
    #[inline]
    pub fn sample_from(&self, p_ref: Vec3, u: Vec2) -> Option<ShapeSample> {
        match self {
            Analytic::Sphere(s) => s.sample_from(p_ref, u),
            Analytic::Disk(s) => s.sample_from(p_ref, u),
            Analytic::Cylinder(s) => s.sample_from(p_ref, u),
        }
    }

    /// A point uniformly distributed over the surface, with density 1 / area.
    #[inline]
    pub fn sample_area(&self, u: Vec2) -> ShapeSample {
        match self {
            Analytic::Sphere(s) => s.sample_area(u),
            Analytic::Disk(s) => s.sample_area(u),
            Analytic::Cylinder(s) => s.sample_area(u),
        }
    }

    /// Solid-angle density of `sample_from` at `p_ref` for the point `p` (normal `n`).
    #[inline]
    pub fn pdf_from(&self, p_ref: Vec3, p: Vec3, n: Vec3) -> f32 {
        match self {
            Analytic::Sphere(s) => s.pdf_from(p_ref, p, n),
            Analytic::Disk(s) => s.pdf_from(p_ref, p, n),
            Analytic::Cylinder(s) => s.pdf_from(p_ref, p, n),
        }
    }

    /// The sphere, if this is one.
    pub fn as_sphere(&self) -> Option<&Sphere> {
        match self {
            Analytic::Sphere(s) => Some(s),
            _ => None,
        }
    }

    /// The disk, if this is one.
    pub fn as_disk(&self) -> Option<&Disk> {
        match self {
            Analytic::Disk(s) => Some(s),
            _ => None,
        }
    }

    /// The cylinder, if this is one.
    pub fn as_cylinder(&self) -> Option<&Cylinder> {
        match self {
            Analytic::Cylinder(s) => Some(s),
            _ => None,
        }
    }
}

/// One shape of the scene, as seen by lights and interactions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeRef {
    Triangle {
        mesh: u32,
        tri: u32,
    },
    /// Index into `Shapes::analytic`.
    Analytic(u32),
}

/// The scene's shapes.
#[derive(Clone, Debug, Default)]
pub struct Shapes {
    pub meshes: Vec<TriangleMesh>,
    pub analytic: Vec<Analytic>,
}

impl Shapes {
    pub fn bounds(&self, s: ShapeRef) -> Bounds3 {
        match s {
            ShapeRef::Triangle { mesh, tri } => self.meshes[mesh as usize].bounds(tri as usize),
            ShapeRef::Analytic(i) => self.analytic[i as usize].bounds(),
        }
    }

    pub fn area(&self, s: ShapeRef) -> f32 {
        match s {
            ShapeRef::Triangle { mesh, tri } => self.meshes[mesh as usize].area(tri as usize),
            ShapeRef::Analytic(i) => self.analytic[i as usize].area(),
        }
    }

    /// A point on `s` for illuminating `p_ref` (shading normal `n_ref` at a surface,
    /// zero in a medium), with its solid-angle density at `p_ref`.
    #[inline]
    pub fn sample_from(
        &self,
        s: ShapeRef,
        p_ref: Vec3,
        n_ref: Vec3,
        u: Vec2,
    ) -> Option<ShapeSample> {
        match s {
            ShapeRef::Triangle { mesh, tri } => {
                let m = &self.meshes[mesh as usize];
                let v = m.vertices(tri as usize);
                let (b, pdf) = sample_triangle_from(&v, m.area(tri as usize), p_ref, n_ref, u)?;
                let ss = self.triangle_point(mesh, tri, b)?;
                let pdf = pdf.unwrap_or_else(|| {
                    uniform_area_pdf_to_solid_angle(p_ref, ss.p, ss.n, 1.0 / ss.pdf)
                });
                (pdf > 0.0).then_some(ShapeSample { pdf, ..ss })
            }
            ShapeRef::Analytic(i) => self.analytic[i as usize].sample_from(p_ref, u),
        }
    }

    /// A point uniformly distributed over `s` by area, with its oriented normal and
    /// density 1 / area (`None` for a degenerate triangle).
    #[inline]
    pub fn sample_area(&self, s: ShapeRef, u: Vec2) -> Option<ShapeSample> {
        match s {
            ShapeRef::Triangle { mesh, tri } => {
                self.triangle_point(mesh, tri, warp::sample_uniform_triangle(u))
            }
            ShapeRef::Analytic(i) => Some(self.analytic[i as usize].sample_area(u)),
        }
    }

    /// Solid-angle density of `sample_from` at `p_ref` (shading normal `n_ref`) for the
    /// point `p` with normal `n` found by a ray.
    #[inline]
    pub fn pdf_from(&self, s: ShapeRef, p_ref: Vec3, n_ref: Vec3, p: Vec3, n: Vec3) -> f32 {
        match s {
            ShapeRef::Triangle { mesh, tri } => {
                let m = &self.meshes[mesh as usize];
                let v = m.vertices(tri as usize);
                let area = m.area(tri as usize);
                triangle_pdf_from(&v, area, p_ref, n_ref)
                    .unwrap_or_else(|| uniform_area_pdf_to_solid_angle(p_ref, p, n, area))
            }
            ShapeRef::Analytic(i) => self.analytic[i as usize].pdf_from(p_ref, p, n),
        }
    }

    /// The point of triangle `tri` of `mesh` at barycentrics `b`, with its oriented
    /// normal (towards the interpolated shading normal where the mesh has normals) and
    /// density 1 / area; `None` for a degenerate triangle.
    #[inline]
    fn triangle_point(&self, mesh: u32, tri: u32, b: [f32; 3]) -> Option<ShapeSample> {
        let m = &self.meshes[mesh as usize];
        let [p0, p1, p2] = m.vertices(tri as usize);
        let mut n = (p0 - p2).cross(p1 - p2);
        let area2 = n.length();
        if area2 == 0.0 {
            return None;
        }
        n /= area2;
        if m.flip_normals {
            n = -n;
        }
        if !m.n.is_empty() {
            let i = &m.indices[3 * tri as usize..3 * tri as usize + 3];
            let ns =
                m.n[i[0] as usize] * b[0] + m.n[i[1] as usize] * b[1] + m.n[i[2] as usize] * b[2];
            if n.dot(ns) < 0.0 {
                n = -n;
            }
        }
        Some(ShapeSample {
            p: p0 * b[0] + p1 * b[1] + p2 * b[2],
            n,
            pdf: 2.0 / area2,
        })
    }
}

impl Shapes {
    /// Bytes held by the shapes' arrays (an estimate from their lengths).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of_val;
        let meshes: usize = self
            .meshes
            .iter()
            .map(|m| {
                size_of_val(&m.indices[..])
                    + size_of_val(&m.p[..])
                    + size_of_val(&m.n[..])
                    + size_of_val(&m.uv[..])
            })
            .sum();
        meshes + size_of_val(&self.meshes[..]) + size_of_val(&self.analytic[..])
    }
}

#[cfg(test)]
mod triangle_sampling_tests {
    use super::*;
    use crate::sampling::Pcg32;

    /// A triangle seen from a point in a medium: overhead, close and large, tilted.
    fn cases() -> Vec<([Vec3; 3], Vec3)> {
        vec![
            (
                [
                    Vec3::new(-0.3, -0.2, 1.0),
                    Vec3::new(0.4, -0.25, 1.0),
                    Vec3::new(0.1, 0.35, 1.0),
                ],
                Vec3::ZERO,
            ),
            (
                [
                    Vec3::new(0.2, -0.5, 0.1),
                    Vec3::new(1.5, -0.4, 0.6),
                    Vec3::new(0.3, 0.8, 0.3),
                ],
                Vec3::ZERO,
            ),
            (
                [
                    Vec3::new(-1.0, 0.0, 0.2),
                    Vec3::new(1.0, 0.1, 0.25),
                    Vec3::new(0.0, 0.2, 1.5),
                ],
                Vec3::new(0.1, -0.7, 0.0),
            ),
        ]
    }

    /// From a medium point a close triangle is sampled by solid angle with the density
    /// `triangle_pdf_from` reports; from a surface by area; and the irradiance-like
    /// estimate E[|n . w| / pdf] equals Lambert's projected solid angle (sum over the
    /// edges of theta_i n . unit(r_i x r_i+1) / 2, Arvo 1994) in both cases, within 4
    /// standard errors, with lower variance by solid angle.
    #[test]
    fn solid_angle_and_area_sampling_estimate_the_projected_solid_angle() {
        for (k, (v, p)) in cases().into_iter().enumerate() {
            let r: Vec<glam::DVec3> = v.iter().map(|q| (*q - p).as_dvec3().normalize()).collect();
            let exact = 0.5
                * (0..3)
                    .map(|i| {
                        let (a, b) = (r[i], r[(i + 1) % 3]);
                        a.dot(b).acos() * glam::DVec3::Z.dot(a.cross(b).normalize())
                    })
                    .sum::<f64>()
                    .abs();
            let omega = spherical::triangle_solid_angle(&v, p);
            let nl = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
            let area = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length();
            let mut rng = Pcg32::new(21, k as u64);
            let n = 200_000;
            let mut var = [0.0f64; 2];
            for (j, n_ref) in [Vec3::ZERO, Vec3::Z].into_iter().enumerate() {
                let (mut s1, mut s2) = (0.0f64, 0.0f64);
                for _ in 0..n {
                    let u = Vec2::new(rng.uniform(), rng.uniform());
                    let (b, pdf) = sample_triangle_from(&v, area, p, n_ref, u).unwrap();
                    let q = v[0] * b[0] + v[1] * b[1] + v[2] * b[2];
                    let pdf = match pdf {
                        Some(pdf) => {
                            assert_eq!(j, 0);
                            assert!((pdf * omega - 1.0).abs() < 1e-4);
                            assert_eq!(triangle_pdf_from(&v, area, p, n_ref), Some(pdf));
                            pdf
                        }
                        None => {
                            assert_eq!(j, 1);
                            assert_eq!(triangle_pdf_from(&v, area, p, n_ref), None);
                            uniform_area_pdf_to_solid_angle(p, q, nl, area)
                        }
                    };
                    let w = (q - p).normalize();
                    let x = (w.z.abs() / pdf) as f64;
                    s1 += x;
                    s2 += x * x;
                }
                let mean = s1 / n as f64;
                var[j] = s2 / n as f64 - mean * mean;
                let se = (var[j] / n as f64).sqrt();
                assert!(
                    (mean - exact).abs() < 4.0 * se + 1e-5 * exact,
                    "case {k} {j}: {mean} +- {se} vs {exact}"
                );
            }
            assert!(var[0] < var[1], "case {k}: {var:?}");
        }
        // A distant triangle is area-sampled from a medium point too.
        let v = cases()[0].0.map(|q| q * 0.1 + Vec3::new(0.0, 0.0, 2.0));
        let area = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length();
        let u = Vec2::new(0.3, 0.6);
        let (_, pdf) = sample_triangle_from(&v, area, Vec3::ZERO, Vec3::ZERO, u).unwrap();
        assert_eq!(pdf, None);
        assert_eq!(triangle_pdf_from(&v, area, Vec3::ZERO, Vec3::ZERO), None);
    }
}
