//! Triangle meshes and the watertight ray-triangle test of Woop, Benthin and Wald 2013
//! ("Watertight Ray/Triangle Intersection"), as pbrt-v4 section 6.5.3: rays through a
//! shared edge or vertex hit exactly one of the triangles that meet there.
//!
//! The accelerator stores its triangles [`GROUP_LANES`] at a time (16 on AVX-512 builds,
//! 8 otherwise) in structure-of-arrays groups ([`TriangleGroup`]) and tests a group with
//! [`WatertightRayGroup`], the same test on as many lanes ([`F32xN`]: one AVX-512 or AVX
//! register, or SSE ones), the multi-primitive
//! leaf test of Wald et al. 2014 ("Embree: A Kernel Framework for Efficient CPU Ray
//! Tracing", section 4.3). Each lane performs exactly the scalar
//! arithmetic in the scalar order (no fused multiply-adds, the same double-precision
//! fallback for an edge function that is exactly zero, taken only for the lanes that
//! need it; the sign tests are the scalar ones or, with no zero edge function, their
//! equivalent on sign bits), and the lanes' hits are resolved in lane order as the
//! scalar loop would resolve them, so the result is bit-identical to testing the group's
//! triangles one after another with [`WatertightRay`].

use super::{Differentials, SurfaceHit};
use crate::geometry::wide::{F32xN, MaskN, LANES};
use crate::geometry::{Bounds3, Transform};
use glam::{Vec2, Vec3};

/// A triangle mesh in world space (pbrt transforms meshes to render space at load).
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    pub indices: Vec<u32>,
    pub p: Vec<Vec3>,
    pub n: Vec<Vec3>,
    pub uv: Vec<Vec2>,
    /// Geometric normals face the other way (ReverseOrientation xor a mirroring transform).
    pub flip_normals: bool,
}

impl TriangleMesh {
    /// Builds a world-space mesh from object-space data.
    pub fn new(
        world_from_object: &Transform,
        indices: Vec<u32>,
        p: Vec<Vec3>,
        n: Vec<Vec3>,
        uv: Vec<Vec2>,
        reverse_orientation: bool,
    ) -> Self {
        let p = p.into_iter().map(|p| world_from_object.point(p)).collect();
        let n = n
            .into_iter()
            .map(|n| {
                // Not normalised: pbrt-v4 interpolates the transformed normals as
                // they are and normalises the result.
                let m = world_from_object.normal(n);
                if reverse_orientation {
                    -m
                } else {
                    m
                }
            })
            .collect();
        let flip_normals = reverse_orientation ^ world_from_object.swaps_handedness();
        Self {
            indices,
            p,
            n,
            uv,
            flip_normals,
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    #[inline]
    pub fn vertices(&self, tri: usize) -> [Vec3; 3] {
        let i = &self.indices[3 * tri..3 * tri + 3];
        [
            self.p[i[0] as usize],
            self.p[i[1] as usize],
            self.p[i[2] as usize],
        ]
    }

    pub fn bounds(&self, tri: usize) -> Bounds3 {
        let [a, b, c] = self.vertices(tri);
        Bounds3::from_point(a).union_point(b).union_point(c)
    }

    pub fn area(&self, tri: usize) -> f32 {
        let [a, b, c] = self.vertices(tri);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Surface data at barycentrics (b1, b2) on triangle `tri` (b0 = 1 - b1 - b2).
    pub fn surface(&self, tri: usize, b1: f32, b2: f32) -> SurfaceHit {
        self.surface_with_vertices(tri, self.vertices(tri), b1, b2)
    }

    /// `surface` with the triangle's vertices already at hand; the index buffer is only
    /// read for per-vertex normals and uvs.
    #[inline(always)]
    pub fn surface_with_vertices(
        &self,
        tri: usize,
        [p0, p1, p2]: [Vec3; 3],
        b1: f32,
        b2: f32,
    ) -> SurfaceHit {
        let has_vertex_data = !self.uv.is_empty() || !self.n.is_empty();
        let (i0, i1, i2) = if has_vertex_data {
            let i = &self.indices[3 * tri..3 * tri + 3];
            (i[0] as usize, i[1] as usize, i[2] as usize)
        } else {
            (0, 0, 0)
        };
        let b0 = 1.0 - b1 - b2;
        let p = p0 * b0 + p1 * b1 + p2 * b2;
        let (uv0, uv1, uv2) = if self.uv.is_empty() {
            (
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
            )
        } else {
            (self.uv[i0], self.uv[i1], self.uv[i2])
        };
        let uv = uv0 * b0 + uv1 * b1 + uv2 * b2;
        let mut n = (p0 - p2).cross(p1 - p2).normalize_or_zero();
        if self.flip_normals {
            n = -n;
        }
        // dp/du from the uv parametrisation; pbrt's default uvs give p1 - p0.
        let mut dpdu = if self.uv.is_empty() {
            p1 - p0
        } else {
            let duv02 = uv0 - uv2;
            let duv12 = uv1 - uv2;
            let det = duv02.x * duv12.y - duv02.y * duv12.x;
            if det.abs() > 1e-9 {
                ((p0 - p2) * duv12.y - (p1 - p2) * duv02.y) / det
            } else {
                Vec3::ZERO
            }
        };
        if dpdu.length_squared() == 0.0 || !dpdu.is_finite() {
            dpdu = crate::geometry::Frame::from_z(n).x;
        }
        let ns = if self.n.is_empty() {
            n
        } else {
            let s = (self.n[i0] * b0 + self.n[i1] * b1 + self.n[i2] * b2).normalize_or_zero();
            if s == Vec3::ZERO {
                n
            } else {
                // The geometric normal follows the shading normal's side (pbrt-v4).
                if n.dot(s) < 0.0 {
                    n = -n;
                }
                s
            }
        };
        SurfaceHit { p, n, ns, uv, dpdu }
    }
}

impl TriangleMesh {
    /// pbrt-v4's shading differentials of triangle `tri` (vertices `p`) at barycentrics
    /// (b1, b2), `Triangle::InteractionFromIntersection`: dp/du and dp/dv from the uv
    /// parametrisation (a frame around the normal where it is degenerate); with vertex
    /// normals, the shading tangents made orthogonal to the interpolated normal (dp/du
    /// turned into its plane, dp/dv = n x dp/du) and dn/du, dn/dv from the normals'
    /// differences; without them the normal does not change.
    pub fn differentials(&self, tri: usize, p: [Vec3; 3], b1: f32, b2: f32) -> Differentials {
        let i = &self.indices[3 * tri..3 * tri + 3];
        let (i0, i1, i2) = (i[0] as usize, i[1] as usize, i[2] as usize);
        let uv = if self.uv.is_empty() {
            [
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
            ]
        } else {
            [self.uv[i0], self.uv[i1], self.uv[i2]]
        };
        let (duv02, duv12) = (uv[0] - uv[2], uv[1] - uv[2]);
        let (dp02, dp12) = (p[0] - p[2], p[1] - p[2]);
        let det = duv02.x * duv12.y - duv02.y * duv12.x;
        let degenerate = det.abs() < 1e-9;
        let (mut dpdu, mut dpdv) = (Vec3::ZERO, Vec3::ZERO);
        if !degenerate {
            dpdu = (dp02 * duv12.y - dp12 * duv02.y) / det;
            dpdv = (dp12 * duv02.x - dp02 * duv12.x) / det;
        }
        if degenerate || dpdu.cross(dpdv).length_squared() == 0.0 || !dpdu.is_finite() {
            let ng = (p[2] - p[0]).cross(p[1] - p[0]).normalize_or_zero();
            let f = crate::geometry::Frame::from_z(ng);
            (dpdu, dpdv) = (f.x, f.y);
        }
        if self.n.is_empty() {
            return Differentials {
                dpdu,
                dpdv,
                dndu: Vec3::ZERO,
                dndv: Vec3::ZERO,
            };
        }
        let (n0, n1, n2) = (self.n[i0], self.n[i1], self.n[i2]);
        let b0 = 1.0 - b1 - b2;
        let ns = (n0 * b0 + n1 * b1 + n2 * b2).normalize_or_zero();
        let ns = if ns == Vec3::ZERO {
            let ng = dp02.cross(dp12).normalize_or_zero();
            if self.flip_normals {
                -ng
            } else {
                ng
            }
        } else {
            ns
        };
        let mut ts = ns.cross(dpdu);
        let ss = if ts.length_squared() > 0.0 {
            ts.cross(ns)
        } else {
            let f = crate::geometry::Frame::from_z(ns);
            ts = f.y;
            f.x
        };
        let (dn1, dn2) = (n0 - n2, n1 - n2);
        let (dndu, dndv) = if degenerate {
            let dn = (n2 - n0).cross(n1 - n0);
            if dn.length_squared() == 0.0 {
                (Vec3::ZERO, Vec3::ZERO)
            } else {
                let f = crate::geometry::Frame::from_z(dn.normalize());
                (f.x, f.y)
            }
        } else {
            (
                (dn1 * duv12.y - dn2 * duv02.y) / det,
                (dn2 * duv02.x - dn1 * duv12.x) / det,
            )
        };
        Differentials {
            dpdu: ss,
            dpdv: ts,
            dndu,
            dndv,
        }
    }
}

/// Per-ray constants of the watertight test, computed once per traversal.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    o: Vec3,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
}

impl WatertightRay {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y && a.x > a.z {
            0
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let (dx, dy, dz) = rotate(kz, d.to_array());
        Self {
            o,
            kz,
            sx: -dx / dz,
            sy: -dy / dz,
            sz: 1.0 / dz,
        }
    }

    /// Hit distance and barycentrics (b1, b2) if the ray hits the triangle in (0, t_max).
    #[inline(always)]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
        let perm = |v: Vec3| rotate(self.kz, v.to_array());
        let (ax, ay, az) = perm(p0 - self.o);
        let (bx, by, bz) = perm(p1 - self.o);
        let (cx, cy, cz) = perm(p2 - self.o);
        let ax = ax + self.sx * az;
        let ay = ay + self.sy * az;
        let bx = bx + self.sx * bz;
        let by = by + self.sy * bz;
        let cx = cx + self.sx * cz;
        let cy = cy + self.sy * cz;
        let mut e0 = bx * cy - by * cx;
        let mut e1 = cx * ay - cy * ax;
        let mut e2 = ax * by - ay * bx;
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            // Exactly on an edge in single precision: decide in double, so that the two
            // triangles sharing the edge agree.
            e0 = (bx as f64 * cy as f64 - by as f64 * cx as f64) as f32;
            e1 = (cx as f64 * ay as f64 - cy as f64 * ax as f64) as f32;
            e2 = (ax as f64 * by as f64 - ay as f64 * bx as f64) as f32;
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let t_scaled = (e0 * az + e1 * bz + e2 * cz) * self.sz;
        // Compare t against (0, t_max) without dividing, for either sign of det.
        if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
            return None;
        }
        if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        Some((t, e1 * inv_det, e2 * inv_det))
    }
}

/// `v`'s entries along (kx, ky, kz), the cyclic rotation of the axes that ends in `kz`
/// (of the axes themselves, `rotate(kz, [0, 1, 2])` is (kx, ky, kz)). A match rather
/// than an index: indexing a vector by a run-time axis goes through
/// memory, and reading back a vector just stored in parts stalls store forwarding (in the
/// per-ray set-up it held a sixth of the traversal's `perf` samples). In a traversal's
/// triangle tests `kz` is fixed, so the branch is always predicted there.
#[inline(always)]
fn rotate<T: Copy>(kz: usize, [x, y, z]: [T; 3]) -> (T, T, T) {
    match kz {
        0 => (y, z, x),
        1 => (z, x, y),
        _ => (x, y, z),
    }
}

/// Triangles per [`TriangleGroup`]: one vector register's lanes (see `geometry::wide`).
pub const GROUP_LANES: usize = LANES;

/// [`GROUP_LANES`] triangles in structure-of-arrays form, `v[vertex][axis][lane]` (288
/// bytes for 8 lanes, 576 for 16).
/// Unused lanes hold NaN vertices, which no ray hits: every edge function is NaN, so
/// the zero-edge fallback is never taken for them and every comparison fails.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct TriangleGroup {
    pub v: [[[f32; GROUP_LANES]; 3]; 3],
}

impl TriangleGroup {
    /// A group of empty lanes.
    pub const EMPTY: Self = Self {
        v: [[[f32::NAN; GROUP_LANES]; 3]; 3],
    };

    #[inline]
    pub fn set(&mut self, lane: usize, tri: [Vec3; 3]) {
        for (k, p) in tri.iter().enumerate() {
            for a in 0..3 {
                self.v[k][a][lane] = p[a];
            }
        }
    }

    #[inline]
    pub fn get(&self, lane: usize) -> [Vec3; 3] {
        let v = &self.v;
        [0, 1, 2].map(|k| Vec3::new(v[k][0][lane], v[k][1][lane], v[k][2][lane]))
    }

    /// Whether a lane holds a triangle (not the NaN padding).
    #[inline]
    pub fn is_used(&self, lane: usize) -> bool {
        !self.v[0][0][lane].is_nan()
    }
}

/// [`WatertightRay`]'s constants splatted to [`GROUP_LANES`] lanes, for testing a
/// [`TriangleGroup`].
#[derive(Clone, Copy, Debug)]
pub struct WatertightRayGroup {
    /// The origin's coordinates along (kx, ky, kz).
    o: [F32xN; 3],
    /// (kx, ky, kz).
    k: [usize; 3],
    sx: F32xN,
    sy: F32xN,
    sz: F32xN,
}

impl WatertightRayGroup {
    #[inline]
    pub fn new(ray: &WatertightRay) -> Self {
        let (kx, ky, kz) = rotate(ray.kz, [0, 1, 2]);
        let (ox, oy, oz) = rotate(ray.kz, ray.o.to_array());
        Self {
            o: [F32xN::splat(ox), F32xN::splat(oy), F32xN::splat(oz)],
            k: [kx, ky, kz],
            sx: F32xN::splat(ray.sx),
            sy: F32xN::splat(ray.sy),
            sz: F32xN::splat(ray.sz),
        }
    }

    /// The hit `(lane, t, b1, b2)` that testing the group's lanes 0, 1, ... in turn
    /// with [`WatertightRay::intersect`], lowering `t_max` at each hit, would keep last
    /// (the closest, the lowest lane among exact ties). With `ANY` it returns the first
    /// hitting lane instead, which is all an occlusion query needs.
    #[inline(always)]
    pub fn intersect<const ANY: bool>(
        &self,
        tri: &TriangleGroup,
        t_max: f32,
    ) -> Option<(usize, f32, f32, f32)> {
        // One copy of the code for every axis rotation (the rows are picked by index,
        // which SoA makes a plain offset): the traversal loop stays small enough for the
        // instruction cache next to the integrator.
        let [kx, ky, kz] = self.k;
        if kx >= 3 || ky >= 3 || kz >= 3 {
            // Never (`new` makes a rotation of 0, 1, 2); lets the compiler drop the
            // bounds checks below.
            return None;
        }
        let v = &tri.v;
        let ld = |k: usize, a: usize, o: F32xN| F32xN::from_array(&v[k][a]) - o;
        let (az, bz, cz) = (
            ld(0, kz, self.o[2]),
            ld(1, kz, self.o[2]),
            ld(2, kz, self.o[2]),
        );
        // The scalar test's operations, lane-wise and in the same order.
        let ax = ld(0, kx, self.o[0]) + self.sx * az;
        let ay = ld(0, ky, self.o[1]) + self.sy * az;
        let bx = ld(1, kx, self.o[0]) + self.sx * bz;
        let by = ld(1, ky, self.o[1]) + self.sy * bz;
        let cx = ld(2, kx, self.o[0]) + self.sx * cz;
        let cy = ld(2, ky, self.o[1]) + self.sy * cz;
        let mut e0 = bx * cy - by * cx;
        let mut e1 = cx * ay - cy * ax;
        let mut e2 = ax * by - ay * bx;
        let zero = F32xN::splat(0.0);
        let on_edge = (e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero)).bitmask();
        // The edge functions have mixed signs: the ray passes outside the triangle.
        let mixed = if on_edge != 0 {
            (e0, e1, e2) = edges_in_double(on_edge, [ax, ay, bx, by, cx, cy], [e0, e1, e2]);
            (e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero))
                & (e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero))
        } else {
            // No edge function is zero, so each is positive or negative (or NaN, in a
            // lane that `ahead` below rejects): mixed is a sign that differs from e0's.
            e0.signs_differ(e1) | e0.signs_differ(e2)
        };
        let det = e0 + e1 + e2;
        let t_scaled = (e0 * az + e1 * bz + e2 * cz) * self.sz;
        let tmax = F32xN::splat(t_max);
        let tmax_det = tmax * det;
        // The scalar test's rejections (det = 0, or t_scaled on the wrong side of 0 or
        // beyond t_max * det for det's sign), as the lanes that pass them. A NaN lane
        // (an empty one) passes none, so most groups are done here, before the division.
        let ahead = (det.cmplt(zero) & t_scaled.cmplt(zero) & t_scaled.cmpge(tmax_det))
            | (det.cmpgt(zero) & t_scaled.cmpgt(zero) & t_scaled.cmple(tmax_det));
        let candidate: MaskN = !mixed & ahead;
        if candidate.bitmask() == 0 {
            return None;
        }
        let inv_det = F32xN::splat(1.0) / det;
        let t = t_scaled * inv_det;
        let in_range = t.cmpgt(zero) & t.cmplt(tmax);
        let mask = (candidate & in_range).bitmask();
        if mask == 0 {
            return None;
        }
        let (t, det, t_scaled) = (t.to_array(), det.to_array(), t_scaled.to_array());
        let first = mask.trailing_zeros() as usize;
        let mut best = first;
        if !ANY && mask & (mask - 1) != 0 {
            // Several lanes hit: replay the scalar loop's t_max tests (the only ones that
            // depend on t_max, and they only get stricter as it drops) in lane order.
            let mut t_cur = t[first];
            let mut rest = mask & (mask - 1);
            while rest != 0 {
                let i = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                let scaled_max = t_cur * det[i];
                let beyond = if det[i] < 0.0 {
                    t_scaled[i] < scaled_max
                } else {
                    t_scaled[i] > scaled_max
                };
                if !beyond && t[i] < t_cur {
                    t_cur = t[i];
                    best = i;
                }
            }
        }
        let inv_det = inv_det.to_array();
        Some((
            best,
            t[best],
            e1.to_array()[best] * inv_det[best],
            e2.to_array()[best] * inv_det[best],
        ))
    }
}

/// The scalar test's double-precision edge functions for the lanes in `lanes`.
#[cold]
#[inline(never)]
fn edges_in_double(lanes: u32, p: [F32xN; 6], e: [F32xN; 3]) -> (F32xN, F32xN, F32xN) {
    let [ax, ay, bx, by, cx, cy] = p.map(|v| v.to_array().map(|x| x as f64));
    let mut e = e.map(|v| v.to_array());
    for i in 0..GROUP_LANES {
        if lanes & (1 << i) != 0 {
            e[0][i] = (bx[i] * cy[i] - by[i] * cx[i]) as f32;
            e[1][i] = (cx[i] * ay[i] - cy[i] * ax[i]) as f32;
            e[2][i] = (ax[i] * by[i] - ay[i] * bx[i]) as f32;
        }
    }
    let [e0, e1, e2] = e.map(|e| F32xN::from_array(&e));
    (e0, e1, e2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;

    /// pbrt-v4 interpolates vertex normals as given (a longer one weighs more) and
    /// normalises the result, also under a transform that changes their lengths.
    #[test]
    fn vertex_normals_interpolate_with_their_lengths() {
        let n = vec![Vec3::Z, Vec3::Z, Vec3::new(10.0, 0.0, 10.0)];
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let m = TriangleMesh::new(
            &Transform::IDENTITY,
            vec![0, 1, 2],
            p.clone(),
            n.clone(),
            vec![],
            false,
        );
        let s = m.surface(0, 1.0 / 3.0, 1.0 / 3.0);
        let want = (n[0] + n[1] + n[2]).normalize();
        assert!(s.ns.abs_diff_eq(want, 1e-6), "{} vs {want}", s.ns);
        let scale = Transform::scale(Vec3::new(1.0, 1.0, 4.0)).unwrap();
        let m = TriangleMesh::new(
            &scale,
            vec![0, 1, 2],
            p,
            vec![Vec3::Z, Vec3::Z, Vec3::X],
            vec![],
            false,
        );
        let s = m.surface(0, 1.0 / 3.0, 1.0 / 3.0);
        let want = (scale.normal(Vec3::Z) * 2.0 + scale.normal(Vec3::X)).normalize();
        assert!(s.ns.abs_diff_eq(want, 1e-6), "{} vs {want}", s.ns);
    }

    #[test]
    fn hits_inside_and_misses_outside() {
        let (p0, p1, p2) = (
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        );
        let r = WatertightRay::new(Vec3::new(0.2, 0.2, 0.0), Vec3::Z);
        let (t, b1, b2) = r.intersect(p0, p1, p2, f32::INFINITY).unwrap();
        assert!((t - 1.0).abs() < 1e-6 && (b1 - 0.2).abs() < 1e-6 && (b2 - 0.2).abs() < 1e-6);
        let r = WatertightRay::new(Vec3::new(0.8, 0.8, 0.0), Vec3::Z);
        assert!(r.intersect(p0, p1, p2, f32::INFINITY).is_none());
        // Behind the origin, and beyond t_max.
        let r = WatertightRay::new(Vec3::new(0.2, 0.2, 2.0), Vec3::Z);
        assert!(r.intersect(p0, p1, p2, f32::INFINITY).is_none());
        let r = WatertightRay::new(Vec3::new(0.2, 0.2, 0.0), Vec3::Z);
        assert!(r.intersect(p0, p1, p2, 0.5).is_none());
    }

    /// Rays aimed exactly at the shared edge (and vertex) of a quad split into two
    /// triangles must hit one of them: no ray may fall through the crack.
    #[test]
    fn watertight_on_shared_edges() {
        let q = [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        let tris = [[0usize, 1, 2], [0, 2, 3]];
        let mut rng = Pcg32::new(3, 5);
        let mut misses = 0;
        for i in 0..20_000 {
            // Points on the diagonal from q0 to q2, incl. the end vertices' neighbourhood.
            let s = if i < 2 { i as f32 } else { rng.uniform() };
            let target = q[0] + (q[2] - q[0]) * s;
            let o = Vec3::new(
                rng.uniform() * 4.0 - 2.0,
                rng.uniform() * 4.0 - 2.0,
                3.0 + rng.uniform(),
            );
            let r = WatertightRay::new(o, target - o);
            let hits = tris
                .iter()
                .filter(|t| {
                    r.intersect(q[t[0]], q[t[1]], q[t[2]], f32::INFINITY)
                        .is_some()
                })
                .count();
            if hits == 0 {
                misses += 1;
            }
        }
        assert_eq!(misses, 0);
    }

    /// The scalar loop `WatertightRayGroup::intersect` must reproduce: lanes in order,
    /// `t_max` lowered at each hit; with `any`, the first hit.
    fn scalar_group(
        r: &WatertightRay,
        tris: &[Option<[Vec3; 3]>; GROUP_LANES],
        mut t_max: f32,
        any: bool,
    ) -> Option<(usize, f32, f32, f32)> {
        let mut best = None;
        for (lane, tri) in tris.iter().enumerate() {
            let Some([a, b, c]) = *tri else { continue };
            if let Some((t, b1, b2)) = r.intersect(a, b, c, t_max) {
                t_max = t;
                best = Some((lane, t, b1, b2));
                if any {
                    break;
                }
            }
        }
        best
    }

    fn group_of(tris: &[Option<[Vec3; 3]>; GROUP_LANES]) -> TriangleGroup {
        let mut g = TriangleGroup::EMPTY;
        for (lane, t) in tris.iter().enumerate() {
            if let Some(t) = t {
                g.set(lane, *t);
                assert_eq!(g.get(lane), *t);
            }
            assert_eq!(g.is_used(lane), t.is_some());
        }
        g
    }

    /// Bit-identical results (lane, t, b1, b2) to the scalar loop, for closest and any hit.
    fn check_group(o: Vec3, d: Vec3, tris: &[Option<[Vec3; 3]>; GROUP_LANES], t_max: f32) -> bool {
        let r = WatertightRay::new(o, d);
        let r4 = WatertightRayGroup::new(&r);
        let g = group_of(tris);
        let bits = |h: Option<(usize, f32, f32, f32)>| {
            h.map(|(l, t, b1, b2)| (l, t.to_bits(), b1.to_bits(), b2.to_bits()))
        };
        let want = scalar_group(&r, tris, t_max, false);
        assert_eq!(
            bits(r4.intersect::<false>(&g, t_max)),
            bits(want),
            "o {o} d {d} {tris:?} t_max {t_max}"
        );
        let want_any = scalar_group(&r, tris, t_max, true);
        assert_eq!(
            bits(r4.intersect::<true>(&g, t_max)),
            bits(want_any),
            "any: o {o} d {d} {tris:?}"
        );
        want.is_some()
    }

    #[test]
    fn group_test_matches_scalar_on_random_rays() {
        let mut rng = Pcg32::new(17, 3);
        let mut v = || Vec3::new(rng.uniform(), rng.uniform(), rng.uniform());
        let mut hits = 0;
        for i in 0..40_000 {
            let c = v() * 2.0 - 1.0;
            let mut tris = [None; GROUP_LANES];
            for (lane, t) in tris.iter_mut().enumerate() {
                // Some lanes empty; nearby triangles so that several lanes hit.
                if (i + lane) % 7 != 3 {
                    *t = Some([c + v() - 0.5, c + v() - 0.5, c + v() - 0.5]);
                }
            }
            let o = v() * 6.0 - 3.0;
            let d = c + (v() - 0.5) * 0.5 - o;
            let t_max = if i % 3 == 0 {
                f32::INFINITY
            } else {
                4.0 * v().x
            };
            hits += check_group(o, d, &tris, t_max) as usize;
        }
        assert!(hits > 5_000, "{hits}");
    }

    /// Edges and vertices hit exactly (edge functions exactly zero, so the double
    /// precision fallback runs on some lanes only), axis-aligned rays, duplicate
    /// triangles (exact ties) and rotated vertex orders (near ties).
    #[test]
    fn group_test_matches_scalar_on_edges_and_ties() {
        let q = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(2.0, 0.0, 1.0),
            Vec3::new(2.0, 2.0, 1.0),
            Vec3::new(0.0, 2.0, 1.0),
        ];
        let (t0, t1) = ([q[0], q[1], q[2]], [q[0], q[2], q[3]]);
        let rot = |[a, b, c]: [Vec3; 3]| [b, c, a];
        let far = |t: [Vec3; 3]| t.map(|p| p + Vec3::new(0.0, 0.0, 1.5));
        let quads: [[Option<[Vec3; 3]>; 4]; 6] = [
            [Some(t0), Some(t1), None, None],
            [Some(t1), None, Some(t0), Some(far(t0))],
            [Some(t0), Some(t0), Some(t1), Some(t1)],
            [Some(t0), Some(rot(t0)), Some(rot(rot(t0))), Some(t1)],
            [Some(far(t1)), Some(rot(t1)), Some(t0), Some(rot(t0))],
            [None, None, None, Some(rot(t1))],
        ];
        // Groups of four-lane quads: each quad beside the next ones, and after empty lanes.
        let sets: Vec<[Option<[Vec3; 3]>; GROUP_LANES]> = (0..quads.len())
            .flat_map(|i| {
                let next = |j: usize| quads[(i + j) % quads.len()];
                [
                    std::array::from_fn(|l| next(l / 4)[l % 4]),
                    std::array::from_fn(|l| if l < 4 { None } else { next(l / 4 - 1)[l % 4] }),
                ]
            })
            .collect();
        let mut rng = Pcg32::new(5, 8);
        let mut hits = 0;
        for i in 0..20_000 {
            // Targets on the grid lines, the diagonal and the corners.
            let s = (rng.uniform() * 4.0).floor() * 0.5;
            let target = match i % 4 {
                0 => Vec3::new(s, rng.uniform() * 2.0, 1.0),
                1 => Vec3::new(rng.uniform() * 2.0, s, 1.0),
                2 => Vec3::new(s, s, 1.0),
                _ => q[i / 4 % 4],
            };
            let o = if i % 8 < 4 {
                // Axis-aligned through the target: exact edge functions.
                target - Vec3::new(0.0, 0.0, 2.0)
            } else {
                Vec3::new(
                    rng.uniform() * 4.0 - 1.0,
                    rng.uniform() * 4.0 - 1.0,
                    -1.0 - rng.uniform(),
                )
            };
            let t_max = if i % 5 == 0 { 1.7 } else { f32::INFINITY };
            for set in &sets {
                hits += check_group(o, target - o, set, t_max) as usize;
                hits += check_group(o + (target - o) * 4.0, o - target, set, t_max) as usize;
            }
        }
        assert!(hits > 50_000, "{hits}");
    }

    #[test]
    fn empty_group_is_never_hit() {
        for d in [Vec3::X, -Vec3::Y, Vec3::Z, Vec3::new(0.3, -0.2, 0.9)] {
            let r4 = WatertightRayGroup::new(&WatertightRay::new(Vec3::new(0.1, 0.2, 0.3), d));
            assert!(r4
                .intersect::<false>(&TriangleGroup::EMPTY, f32::INFINITY)
                .is_none());
            assert!(r4
                .intersect::<true>(&TriangleGroup::EMPTY, f32::INFINITY)
                .is_none());
        }
    }

    #[test]
    fn geometric_normal_follows_pbrt_winding() {
        // The cornell light: pbrt's normal cross(p0 - p2, p1 - p2) points down (-y).
        let m = TriangleMesh::new(
            &Transform::IDENTITY,
            vec![0, 1, 2, 0, 2, 3],
            vec![
                Vec3::new(-0.23, 0.99, -0.18),
                Vec3::new(0.23, 0.99, -0.18),
                Vec3::new(0.23, 0.99, 0.2),
                Vec3::new(-0.23, 0.99, 0.2),
            ],
            vec![],
            vec![],
            false,
        );
        let s = m.surface(0, 0.3, 0.3);
        assert!((s.n - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-5, "{}", s.n);
    }
}
