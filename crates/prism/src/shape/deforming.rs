//! Deformation blur: a triangle mesh whose vertices have a position per keyframe,
//! interpolated linearly in time between the bracketing keyframes (clamped outside the
//! keyframes' range), as pbrt-v3's and Mitsuba's deforming meshes and Embree's
//! multi-segment motion blur do.
//!
//! Each keyframe segment has its own 4-wide BVH over the triangles' bounds at the
//! segment's two ends: a vertex moving linearly stays on the segment between its two
//! positions, so the triangle stays inside the union of its two end boxes, and the
//! bounds are as tight as the motion in that segment allows. A ray picks the hierarchy
//! of its time's segment. Memory: one position array per keyframe and one BVH per
//! segment. The mesh lives in its own hierarchy, so static geometry pays nothing for it.
//!
//! Shading uses the geometric normals of the interpolated triangle (a deforming mesh's
//! per-vertex normals would have to deform too).

use super::{Differentials, SurfaceHit, TriangleMesh, WatertightRay};
use crate::accel::Bvh4;
use crate::geometry::{Bounds3, Ray};
use glam::Vec3;

/// A hit on a deforming mesh: the triangle, the distance and the barycentrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeformingHit {
    pub tri: u32,
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

/// A triangle mesh with world-space positions per keyframe.
#[derive(Clone, Debug)]
pub struct DeformingMesh {
    /// Indices, uvs and orientation; its positions are the first keyframe's.
    mesh: TriangleMesh,
    times: Vec<f32>,
    /// Positions per keyframe (`keys[0]` is `mesh.p`).
    keys: Vec<Vec<Vec3>>,
    /// One hierarchy per keyframe segment (one for a single keyframe).
    bvhs: Vec<Bvh4>,
    bounds: Bounds3,
}

impl DeformingMesh {
    /// `keys[k]` are the world-space positions at `times[k]`, each as long as `mesh.p`;
    /// `keys[0]` replaces `mesh.p`. Times must be finite and nondecreasing.
    pub fn new(
        mut mesh: TriangleMesh,
        times: Vec<f32>,
        keys: Vec<Vec<Vec3>>,
    ) -> Result<Self, String> {
        if keys.is_empty() || keys.len() != times.len() {
            return Err(format!(
                "{} position sets for {} keyframe times",
                keys.len(),
                times.len()
            ));
        }
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] < w[0]) {
            return Err(format!(
                "keyframe times {times:?} must be finite and nondecreasing"
            ));
        }
        let nv = keys[0].len();
        if let Some((k, p)) = keys.iter().enumerate().find(|(_, p)| p.len() != nv) {
            return Err(format!(
                "keyframe {k} has {} positions, keyframe 0 has {nv}",
                p.len()
            ));
        }
        if let Some(&i) = mesh.indices.iter().find(|&&i| i as usize >= nv) {
            return Err(format!("vertex index {i} out of range ({nv} vertices)"));
        }
        if keys.iter().flatten().any(|p| !p.is_finite()) {
            return Err("a keyframe position is not finite".into());
        }
        mesh.p = keys[0].clone();
        mesh.n.clear();
        let tris = mesh.triangle_count();
        let tri_bounds = |k: usize, tri: usize| {
            let i = &mesh.indices[3 * tri..3 * tri + 3];
            Bounds3::from_point(keys[k][i[0] as usize])
                .union_point(keys[k][i[1] as usize])
                .union_point(keys[k][i[2] as usize])
        };
        let segments = (keys.len() - 1).max(1);
        let bvhs: Vec<Bvh4> = (0..segments)
            .map(|s| {
                let next = (s + 1).min(keys.len() - 1);
                let b: Vec<Bounds3> = (0..tris)
                    .map(|t| pad_rounding(tri_bounds(s, t).union(tri_bounds(next, t))))
                    .collect();
                Bvh4::build(&b)
            })
            .collect();
        let bounds = if tris == 0 {
            Bounds3::EMPTY
        } else {
            bvhs.iter().fold(Bounds3::EMPTY, |b, h| b.union(h.bounds()))
        };
        Ok(Self {
            mesh,
            times,
            keys,
            bvhs,
            bounds,
        })
    }

    /// Bounds over all times.
    pub fn bounds(&self) -> Bounds3 {
        self.bounds
    }

    pub fn triangle_count(&self) -> usize {
        self.mesh.triangle_count()
    }

    /// The keyframe segment of `time` and the fraction of it elapsed (clamped).
    #[inline]
    fn segment(&self, time: f32) -> (usize, f32) {
        let n = self.times.len();
        if n == 1 || !(time > self.times[0]) {
            return (0, 0.0);
        }
        if time >= self.times[n - 1] {
            return (n - 2, 1.0);
        }
        let s = self.times.partition_point(|&t| t <= time) - 1;
        let (t0, t1) = (self.times[s], self.times[s + 1]);
        let u = if t1 > t0 {
            (time - t0) / (t1 - t0)
        } else {
            1.0
        };
        (s, u.clamp(0.0, 1.0))
    }

    #[inline]
    fn vertices_in(&self, tri: usize, s: usize, u: f32) -> [Vec3; 3] {
        let i = &self.mesh.indices[3 * tri..3 * tri + 3];
        let a = &self.keys[s];
        let b = &self.keys[(s + 1).min(self.keys.len() - 1)];
        [0, 1, 2].map(|k| {
            let v = i[k] as usize;
            a[v].lerp(b[v], u)
        })
    }

    /// The triangle's vertices at `time`.
    pub fn vertices_at(&self, tri: usize, time: f32) -> [Vec3; 3] {
        let (s, u) = self.segment(time);
        self.vertices_in(tri, s, u)
    }

    /// The closest hit in (0, t_max) at the ray's time.
    pub fn intersect(&self, ray: &Ray, mut t_max: f32) -> Option<DeformingHit> {
        let (s, u) = self.segment(ray.time);
        let bvh = self.bvhs.get(s)?;
        let wr = WatertightRay::new(ray.o, ray.d);
        let mut best = None;
        bvh.traverse::<false>(ray.o, ray.d, &mut t_max, |payload, t_max| {
            let (first, count) = Bvh4::leaf_range(payload);
            for &tri in &bvh.order[first..first + count] {
                let [p0, p1, p2] = self.vertices_in(tri as usize, s, u);
                if let Some((t, b1, b2)) = wr.intersect(p0, p1, p2, *t_max) {
                    *t_max = t;
                    best = Some(DeformingHit { tri, t, b1, b2 });
                }
            }
            false
        });
        best
    }

    /// True if the mesh blocks the ray in (0, t_max) at the ray's time.
    pub fn occluded(&self, ray: &Ray, mut t_max: f32) -> bool {
        let (s, u) = self.segment(ray.time);
        let Some(bvh) = self.bvhs.get(s) else {
            return false;
        };
        let wr = WatertightRay::new(ray.o, ray.d);
        let mut blocked = false;
        bvh.traverse::<true>(ray.o, ray.d, &mut t_max, |payload, t_max| {
            let (first, count) = Bvh4::leaf_range(payload);
            blocked = bvh.order[first..first + count].iter().any(|&tri| {
                let [p0, p1, p2] = self.vertices_in(tri as usize, s, u);
                wr.intersect(p0, p1, p2, *t_max).is_some()
            });
            blocked
        });
        blocked
    }

    /// The surface at barycentrics (b1, b2) of triangle `tri` at `time`.
    pub fn surface(&self, tri: usize, time: f32, b1: f32, b2: f32) -> SurfaceHit {
        self.mesh
            .surface_with_vertices(tri, self.vertices_at(tri, time), b1, b2)
    }

    /// The shading differentials at barycentrics (b1, b2) of triangle `tri` at `time`.
    pub fn differentials(&self, tri: usize, time: f32, b1: f32, b2: f32) -> Differentials {
        self.mesh
            .differentials(tri, self.vertices_at(tri, time), b1, b2)
    }

    /// The triangle's area at `time`.
    pub fn area_at(&self, tri: usize, time: f32) -> f32 {
        let [p0, p1, p2] = self.vertices_at(tri, time);
        0.5 * (p1 - p0).cross(p2 - p0).length()
    }

    /// Bytes held by the positions, indices, uvs and hierarchies.
    pub fn memory_bytes(&self) -> usize {
        self.keys.iter().map(|k| k.len() * 12).sum::<usize>()
            + self.mesh.indices.len() * 4
            + self.mesh.uv.len() * 8
            + self.bvhs.iter().map(Bvh4::memory_bytes).sum::<usize>()
    }
}

/// `b` grown by a few ulps of its magnitude: a vertex interpolated in floating point
/// (a + (b - a) u) may land an ulp outside the box of its two keyframe positions.
fn pad_rounding(b: Bounds3) -> Bounds3 {
    let pad = b.min.abs().max(b.max.abs()) * (4.0 * f32::EPSILON);
    Bounds3 {
        min: b.min - pad,
        max: b.max + pad,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Transform;
    use crate::sampling::Pcg32;

    /// A strip of `n` quads in the z = 0 plane, moved by `f(k)` at keyframe k.
    fn strip(n: usize, times: &[f32], f: impl Fn(usize, Vec3) -> Vec3) -> DeformingMesh {
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for i in 0..=n {
            p.push(Vec3::new(i as f32, 0.0, 0.0));
            p.push(Vec3::new(i as f32, 1.0, 0.0));
        }
        for i in 0..n as u32 {
            let a = 2 * i;
            idx.extend_from_slice(&[a, a + 2, a + 3, a, a + 3, a + 1]);
        }
        let keys = (0..times.len())
            .map(|k| p.iter().map(|&q| f(k, q)).collect())
            .collect();
        let mesh = TriangleMesh::new(&Transform::IDENTITY, idx, p, vec![], vec![], false);
        DeformingMesh::new(mesh, times.to_vec(), keys).unwrap()
    }

    fn wave(k: usize, q: Vec3) -> Vec3 {
        q + Vec3::new(0.0, 0.0, 0.5 * (k as f32) * (q.x * 1.3 + k as f32).sin())
    }

    #[test]
    fn hits_match_the_mesh_frozen_at_the_ray_time() {
        let times = [0.0, 0.4, 1.0];
        let d = strip(6, &times, wave);
        for time in [0.0, 0.2, 0.4, 0.7, 1.0, 1.5, -1.0] {
            // The same mesh built static at the interpolated positions.
            let frozen: Vec<Vec3> = (0..d.keys[0].len())
                .map(|v| {
                    let (s, u) = d.segment(time);
                    d.keys[s][v].lerp(d.keys[(s + 1).min(2)][v], u)
                })
                .collect();
            let m = TriangleMesh::new(
                &Transform::IDENTITY,
                d.mesh.indices.clone(),
                frozen,
                vec![],
                vec![],
                false,
            );
            for x in [0.3f32, 1.7, 2.5, 4.1, 5.9] {
                let ray = Ray {
                    o: Vec3::new(x, 0.37, -5.0),
                    d: Vec3::Z,
                    time,
                };
                let h = d.intersect(&ray, f32::INFINITY).expect("the strip is hit");
                let wr = WatertightRay::new(ray.o, ray.d);
                let [p0, p1, p2] = m.vertices(h.tri as usize);
                let (t, b1, b2) = wr.intersect(p0, p1, p2, f32::INFINITY).unwrap();
                assert_eq!((h.t, h.b1, h.b2), (t, b1, b2), "time {time}, x {x}");
                assert!(d.occluded(&ray, f32::INFINITY));
                assert!(!d.occluded(&ray, 0.5 * h.t));
            }
        }
    }

    #[test]
    fn hierarchy_finds_the_brute_force_closest_hit() {
        // A crumpled strip moving a lot between keys: random rays at random times.
        let times = [0.0, 0.5, 1.0];
        let d = strip(20, &times, |k, q| {
            q + Vec3::new(
                0.3 * k as f32,
                0.4 * (q.x + k as f32).cos(),
                (q.x * 0.9 + 2.0 * k as f32).sin(),
            )
        });
        let mut rng = Pcg32::new(7, 3);
        let mut hits = 0;
        for _ in 0..4000 {
            let o = Vec3::new(rng.uniform() * 24.0 - 2.0, rng.uniform() * 4.0 - 2.0, -4.0);
            let target = Vec3::new(rng.uniform() * 24.0 - 2.0, rng.uniform() * 4.0 - 2.0, 4.0);
            let ray = Ray {
                o,
                d: target - o,
                time: rng.uniform() * 1.2 - 0.1,
            };
            let wr = WatertightRay::new(ray.o, ray.d);
            let mut brute: Option<(f32, u32)> = None;
            for tri in 0..d.triangle_count() {
                let [p0, p1, p2] = d.vertices_at(tri, ray.time);
                if let Some((t, ..)) =
                    wr.intersect(p0, p1, p2, brute.map_or(f32::INFINITY, |b| b.0))
                {
                    brute = Some((t, tri as u32));
                }
            }
            let h = d.intersect(&ray, f32::INFINITY);
            assert_eq!(h.map(|h| h.t), brute.map(|b| b.0), "ray {ray:?}");
            assert_eq!(d.occluded(&ray, f32::INFINITY), brute.is_some());
            hits += brute.is_some() as u32;
        }
        assert!(hits > 500, "only {hits} rays hit");
    }

    #[test]
    fn bounds_hold_the_mesh_at_all_times() {
        let d = strip(5, &[0.0, 1.0], wave);
        let b = d.bounds();
        for k in 0..=20 {
            let time = k as f32 / 20.0;
            for tri in 0..d.triangle_count() {
                for p in d.vertices_at(tri, time) {
                    assert!(p.cmpge(b.min - 1e-6).all() && p.cmple(b.max + 1e-6).all());
                }
            }
        }
        assert!((d.area_at(0, 0.0) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mesh = || {
            TriangleMesh::new(
                &Transform::IDENTITY,
                vec![0, 1, 2],
                vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                vec![],
                vec![],
                false,
            )
        };
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(DeformingMesh::new(mesh(), vec![0.0, 1.0], vec![p.clone()]).is_err());
        assert!(DeformingMesh::new(mesh(), vec![1.0, 0.0], vec![p.clone(), p.clone()]).is_err());
        assert!(
            DeformingMesh::new(mesh(), vec![0.0, 1.0], vec![p.clone(), p[..2].to_vec()]).is_err()
        );
        let mut bad = p.clone();
        bad[0].x = f32::NAN;
        assert!(DeformingMesh::new(mesh(), vec![0.0, 1.0], vec![p.clone(), bad]).is_err());
        assert!(DeformingMesh::new(mesh(), vec![0.0, 1.0], vec![p.clone(), p]).is_ok());
    }
}
