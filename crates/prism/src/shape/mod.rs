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
use crate::sampling::rng::hash_float;
use crate::sampling::{spherical, warp};
use crate::texture::{FloatTexture, TextureEvalContext};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::sync::Arc;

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
    let pdf = d2 * d2.sqrt() / (n_dot * area);
    // A selection, not a branch, so lane loops over it vectorise.
    if (n_dot == 0.0) | (d2 == 0.0) | (area == 0.0) {
        0.0
    } else {
        pdf
    }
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

/// pbrt-v4's shading geometry beyond the normal: the derivatives of the point and of
/// the shading normal with respect to (u, v). Only bump mapping needs them, so they are
/// computed on demand ([`crate::scene::Scene::differentials`]), not at every hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Differentials {
    pub dpdu: Vec3,
    pub dpdv: Vec3,
    pub dndu: Vec3,
    pub dndv: Vec3,
}

impl Differentials {
    /// The differentials under `m`: the point's as vectors, the normal's as normals
    /// (pbrt-v4's `Transform` of a `SurfaceInteraction`).
    pub fn transformed(&self, m: &crate::geometry::Transform) -> Self {
        Self {
            dpdu: m.vector(self.dpdu),
            dpdv: m.vector(self.dpdv),
            dndu: m.normal(self.dndu),
            dndv: m.normal(self.dndv),
        }
    }
}

/// dn/du and dn/dv of a parametric surface by the Weingarten equations (pbrt-v4 6.2.3),
/// from the first and second derivatives of the point; zero where the first
/// fundamental form is singular.
pub fn weingarten(
    dpdu: Vec3,
    dpdv: Vec3,
    d2pduu: Vec3,
    d2pduv: Vec3,
    d2pdvv: Vec3,
) -> (Vec3, Vec3) {
    let (e1, f1, g1) = (dpdu.dot(dpdu), dpdu.dot(dpdv), dpdv.dot(dpdv));
    let n = dpdu.cross(dpdv).normalize_or_zero();
    let (e2, f2, g2) = (n.dot(d2pduu), n.dot(d2pduv), n.dot(d2pdvv));
    let egf2 = e1 * g1 - f1 * f1;
    let inv = if egf2 == 0.0 { 0.0 } else { 1.0 / egf2 };
    (
        dpdu * ((f2 * f1 - e2 * g1) * inv) + dpdv * ((e2 * f1 - f2 * e1) * inv),
        dpdu * ((g2 * f1 - f2 * g1) * inv) + dpdv * ((f2 * f1 - g2 * e1) * inv),
    )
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

    /// The shading differentials at a world point on the shape.
    pub fn differentials(&self, p_world: Vec3) -> Differentials {
        match self {
            Analytic::Sphere(s) => s.differentials(p_world),
            Analytic::Disk(s) => s.differentials(p_world),
            Analytic::Cylinder(s) => s.differentials(p_world),
        }
    }

    /// The next hit in (t_min, t_max), for a ray that passed through an alpha-masked
    /// hit at `t_min` (a disk has only one).
    pub fn intersect_after(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        match self {
            Analytic::Sphere(s) => s.intersect_after(ray, t_min, t_max),
            Analytic::Disk(_) => None,
            Analytic::Cylinder(s) => s.intersect_after(ray, t_min, t_max),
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
    /// Alpha cut-outs (pbrt-v4's shape `"alpha"`), per mesh; shorter than `meshes` when
    /// the last meshes have none.
    pub mesh_alpha: Vec<Option<Arc<FloatTexture>>>,
    /// Alpha cut-outs per analytic shape, as `mesh_alpha`.
    pub analytic_alpha: Vec<Option<Arc<FloatTexture>>>,
}

impl Shapes {
    /// The shading differentials of `s` at barycentrics (b1, b2) of a triangle, or at
    /// the world point `p` of an analytic shape.
    pub fn differentials(&self, s: ShapeRef, b1: f32, b2: f32, p: Vec3) -> Differentials {
        match s {
            ShapeRef::Triangle { mesh, tri } => {
                let m = &self.meshes[mesh as usize];
                m.differentials(tri as usize, m.vertices(tri as usize), b1, b2)
            }
            ShapeRef::Analytic(i) => self.analytic[i as usize].differentials(p),
        }
    }

    /// The (u, v) of the point `p` on `s` (a point a sampler placed there).
    pub fn uv_at(&self, s: ShapeRef, p: Vec3) -> Vec2 {
        match s {
            ShapeRef::Triangle { mesh, tri } => {
                let m = &self.meshes[mesh as usize];
                let [p0, p1, p2] = m.vertices(tri as usize);
                let n = (p1 - p0).cross(p2 - p0);
                let n2 = n.length_squared();
                if n2 == 0.0 {
                    return m.surface(tri as usize, 0.0, 0.0).uv;
                }
                // Barycentrics by the signed areas of the sub-triangles opposite each vertex.
                let b1 = (p - p0).cross(p2 - p0).dot(n) / n2;
                let b2 = (p1 - p0).cross(p - p0).dot(n) / n2;
                m.surface(tri as usize, b1, b2).uv
            }
            ShapeRef::Analytic(i) => self.analytic[i as usize].surface(p).uv,
        }
    }

    /// The alpha texture of `s`, if it has one.
    #[inline]
    pub fn alpha(&self, s: ShapeRef) -> Option<&FloatTexture> {
        let a = match s {
            ShapeRef::Triangle { mesh, .. } => self.mesh_alpha.get(mesh as usize),
            ShapeRef::Analytic(i) => self.analytic_alpha.get(i as usize),
        };
        a.and_then(|a| a.as_deref())
    }

    /// Gives shape `s` (all of a mesh's triangles) the alpha texture `alpha`.
    pub fn set_alpha(&mut self, s: ShapeRef, alpha: Arc<FloatTexture>) {
        let (v, i) = match s {
            ShapeRef::Triangle { mesh, .. } => (&mut self.mesh_alpha, mesh as usize),
            ShapeRef::Analytic(i) => (&mut self.analytic_alpha, i as usize),
        };
        if v.len() <= i {
            v.resize(i + 1, None);
        }
        v[i] = Some(alpha);
    }

    /// pbrt-v4's stochastic alpha test (`GeometricPrimitive::Intersect`) of a hit of
    /// `ray` on `s` at distance `t` (barycentrics `b1`, `b2` for a triangle): true if
    /// the hit stands. Where the alpha `a` is below 1 the hit stands with probability
    /// `a`, decided by a hash of the ray, so that the same ray always gets the same
    /// answer (and the image does not depend on the thread count).
    pub fn alpha_passes(&self, s: ShapeRef, ray: &Ray, t: f32, b1: f32, b2: f32) -> bool {
        let Some(alpha) = self.alpha(s) else {
            return true;
        };
        let hit = match s {
            ShapeRef::Triangle { mesh, tri } => {
                self.meshes[mesh as usize].surface(tri as usize, b1, b2)
            }
            ShapeRef::Analytic(i) => self.analytic[i as usize].surface(ray.o + ray.d * t),
        };
        let a = alpha.evaluate(&TextureEvalContext {
            p: hit.p,
            n: hit.n,
            uv: hit.uv,
        });
        if a >= 1.0 {
            return true;
        }
        let u = if a == 0.0 {
            1.0
        } else {
            let (o, d) = (ray.o, ray.d);
            let words = [o.x, o.y, o.z, d.x, d.y, d.z].map(|x| x.to_bits() as u64);
            hash_float(&words)
        };
        u <= a
    }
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

#[cfg(test)]
mod differential_tests {
    use super::*;
    use crate::geometry::Transform;

    /// Checks `differentials` against the shape's own surface function: a step of h
    /// along dp/du (dp/dv), put back on the surface, moves (u, v) by (h, 0) ((0, h)),
    /// and the outward normal by h dn/du (h dn/dv), to first order.
    fn check(shape: &Analytic, p: Vec3) {
        let s = shape.surface(p);
        let d = shape.differentials(s.p);
        let h = 1e-3;
        for (dp, dn, duv) in [
            (d.dpdu, d.dndu, Vec2::new(h, 0.0)),
            (d.dpdv, d.dndv, Vec2::new(0.0, h)),
        ] {
            let s2 = shape.surface(s.p + dp * h);
            let got = s2.uv - s.uv;
            assert!(
                (got - duv).abs().max_element() < 2e-5,
                "{shape:?}: uv step {got}, want {duv}"
            );
            let dn_fd = (s2.n - s.n) / h;
            assert!(
                (dn_fd - dn).abs().max_element() < 2e-2 * (1.0 + dn.length()),
                "{shape:?}: dn {dn}, finite difference {dn_fd}"
            );
        }
    }

    #[test]
    fn quadric_differentials_follow_the_parametrisation() {
        let m = Transform::translate(Vec3::new(0.3, -0.2, 1.0))
            .compose(&Transform::rotate(30.0, Vec3::new(1.0, 2.0, 0.5)).unwrap());
        let sphere = Analytic::Sphere(Sphere::partial(m, 1.5, -1.0, 1.2, 300.0, false));
        let cylinder = Analytic::Cylinder(Cylinder::new(m, 0.7, -0.5, 1.0, 270.0, false));
        let disk = Analytic::Disk(Disk::new(m, 0.25, 1.2, 0.3, 300.0, false));
        for (shape, p_obj) in [
            (&sphere, Vec3::new(0.6, 0.8, 0.5).normalize() * 1.5),
            (&sphere, Vec3::new(-0.9, 0.2, -0.4).normalize() * 1.5),
            (&cylinder, Vec3::new(0.42, 0.56, 0.3)),
            (&cylinder, Vec3::new(-0.7, 0.0, -0.2)),
            (&disk, Vec3::new(0.5, 0.4, 0.25)),
        ] {
            check(shape, m.point(p_obj));
        }
        // A sphere's outward normal is p / r, so dn/du = dp/du / r (Weingarten), and
        // reversing the orientation (which flips n) leaves them as they are (pbrt-v4).
        let p = m.point(Vec3::new(0.6, 0.8, 0.5).normalize() * 1.5);
        let d = sphere.differentials(p);
        assert!((d.dndu - d.dpdu / 1.5).abs().max_element() < 1e-5);
        assert!((d.dndv - d.dpdv / 1.5).abs().max_element() < 1e-5);
        let reversed = Analytic::Sphere(Sphere::partial(m, 1.5, -1.0, 1.2, 300.0, true));
        assert_eq!(reversed.differentials(p), d);
    }

    /// A triangle's dp/du and dp/dv reproduce its edges from its uv differences (pbrt's
    /// linear system); with vertex normals the shading tangents are orthogonal to the
    /// interpolated normal and dn/du, dn/dv reproduce the normals' differences.
    #[test]
    fn triangle_differentials_solve_the_uv_system() {
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.3, 0.1),
            Vec3::new(0.4, 1.5, -0.2),
        ];
        let uv = vec![
            Vec2::new(0.1, 0.2),
            Vec2::new(0.9, 0.3),
            Vec2::new(0.3, 0.8),
        ];
        let n = vec![
            Vec3::new(0.1, 0.0, 1.0).normalize(),
            Vec3::new(0.0, 0.2, 1.0).normalize(),
            Vec3::new(-0.2, 0.1, 1.0).normalize(),
        ];
        let flat = TriangleMesh::new(
            &crate::geometry::Transform::IDENTITY,
            vec![0, 1, 2],
            p.clone(),
            vec![],
            uv.clone(),
            false,
        );
        let d = flat.differentials(0, flat.vertices(0), 0.3, 0.3);
        for (a, b) in [(0, 2), (1, 2), (0, 1)] {
            let duv = uv[a] - uv[b];
            let want = p[a] - p[b];
            let got = d.dpdu * duv.x + d.dpdv * duv.y;
            assert!((got - want).abs().max_element() < 1e-5, "{got} {want}");
        }
        assert_eq!((d.dndu, d.dndv), (Vec3::ZERO, Vec3::ZERO));
        let smooth = TriangleMesh::new(
            &crate::geometry::Transform::IDENTITY,
            vec![0, 1, 2],
            p,
            n.clone(),
            uv.clone(),
            false,
        );
        let (b1, b2) = (0.2, 0.5);
        let d = smooth.differentials(0, smooth.vertices(0), b1, b2);
        let ns = (n[0] * (1.0 - b1 - b2) + n[1] * b1 + n[2] * b2).normalize();
        assert!(d.dpdu.dot(ns).abs() < 1e-5 && d.dpdv.dot(ns).abs() < 1e-5);
        assert!(d.dpdu.dot(d.dpdv).abs() < 1e-5);
        for (a, b) in [(0, 2), (1, 2)] {
            let duv = uv[a] - uv[b];
            let got = d.dndu * duv.x + d.dndv * duv.y;
            assert!((got - (n[a] - n[b])).abs().max_element() < 1e-5);
        }
    }
}
