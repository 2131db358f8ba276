//! Loop subdivision surfaces (Loop 1987, "Smooth Subdivision Surfaces Based on
//! Triangles"; pbrt-v3 section 3.8, pbrt-v4's `LoopSubdivide` for `Shape "loopsubdiv"`).
//!
//! A triangle control mesh is refined `levels` times, each triangle into four, and every
//! vertex of the result is then moved to its limit position on the smooth surface, with
//! the limit surface's normal. The result is an ordinary triangle mesh with per-vertex
//! normals and no uv, as pbrt-v4 makes it.
//!
//! The rules are pbrt's, with `beta(n) = 3/16` for valence 3 and `3 / (8 n)` otherwise:
//!
//! - an even (existing) vertex moves to `(1 - n beta) p + beta sum(ring)` inside the
//!   mesh, and to `3/4 p + 1/8 (a + b)` on a boundary, whose neighbours along the
//!   boundary are `a` and `b`; pbrt's shortcut for regular vertices (valence 6,
//!   `beta = 1/16`) is the same number, `beta(6)`;
//! - an odd (new) vertex on an edge `(a, b)` is `3/8 (a + b) + 1/8 (c + d)` with `c`, `d`
//!   the vertices opposite the edge, or the midpoint of a boundary edge;
//! - the limit position is the one-ring rule with `gamma(n) = 1 / (n + 3 / (8 beta(n)))`
//!   inside, and the boundary rule with 1/5 (`3/5 p + 1/5 (a + b)`) on a boundary;
//! - the limit normal is `cross(S, T)` of the two limit tangents, weighted sums of the
//!   (limit) one-ring: `cos` and `sin` of `2 pi j / n` inside, pbrt's boundary stencils
//!   (valence 2, 3, 4, and the general one) on a boundary.
//!
//! The topology is pbrt's SDVertex/SDFace structure with indices in place of pointers:
//! face `f` of one level has children `4 f .. 4 f + 3` at the next (child `j` at corner
//! `j`, child 3 in the middle, all wound like their parent), vertex `v` keeps index `v`,
//! and the new edge vertices follow in the order the faces first reach their edges. The
//! one-ring of a vertex runs from `v[j + 1]` of its start face across edge `(v, v[j + 1])`
//! to the next face, so it goes clockwise seen from the side the faces' winding makes the
//! front: the limit normal `cross(S, T)` points to the back, opposite the right-handed
//! normal of the faces' winding. prism's triangles, like pbrt-v4's, turn their geometric
//! normal to the side of the shading normal, so that side is the surface's outside.
//!
//! The walk from face to face around a vertex is sure to end (back at its start face, or
//! at a boundary) when no triangle repeats a vertex and every edge has at most two
//! triangles, which cross it in opposite directions. [`subdivide`] returns an error for a
//! control mesh that breaks that (pbrt-v4 would loop or crash on it); refinement keeps
//! it. Vertices no triangle uses are dropped (pbrt-v4 crashes on them), so the output
//! indices refer to the used vertices only.

use glam::Vec3;
use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::f32::consts::PI;

/// A missing neighbour (a boundary edge) or start face.
const NONE: u32 = u32::MAX;

/// The largest number of triangles the output may have: its indices are `u32`.
const MAX_TRIANGLES: u64 = (u32::MAX / 3) as u64;

/// Why a control mesh cannot be subdivided.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LoopError {
    #[error("{0} indices is not a multiple of 3")]
    NotTriangles(usize),
    #[error("vertex index {index} out of range (the mesh has {vertices} vertices)")]
    IndexOutOfRange { index: u32, vertices: usize },
    #[error("triangle {triangle} uses vertex {vertex} more than once")]
    DegenerateTriangle { triangle: usize, vertex: u32 },
    #[error(
        "the edge between vertices {a} and {b} is shared by more than two triangles \
         ({triangles:?} and more): Loop subdivision needs a manifold mesh"
    )]
    NonManifoldEdge {
        a: u32,
        b: u32,
        triangles: [usize; 3],
    },
    #[error(
        "triangles {triangles:?} both run from vertex {a} to vertex {b}: the mesh is not \
         consistently oriented"
    )]
    InconsistentOrientation {
        a: u32,
        b: u32,
        triangles: [usize; 2],
    },
    #[error("{levels} levels of {faces} triangles would make more than {MAX_TRIANGLES} triangles")]
    TooManyTriangles { levels: u32, faces: usize },
}

/// The limit surface as a triangle mesh, in the control mesh's space.
#[derive(Clone, Debug)]
pub struct Subdivision {
    pub p: Vec<Vec3>,
    /// Limit normals, one per vertex: the cross product of the limit tangents, not
    /// normalised (as pbrt-v4; zero where the tangents are parallel).
    pub n: Vec<Vec3>,
    /// Three per triangle, each wound like the control triangle it came from.
    pub indices: Vec<u32>,
}

/// Subdivides the triangles `indices[3 i .. 3 i + 3]` of vertices `p` `levels` times and
/// pushes the result to the limit surface.
pub fn subdivide(p: &[Vec3], indices: &[u32], levels: u32) -> Result<Subdivision, LoopError> {
    let faces = indices.len() / 3;
    let triangles = 4u64
        .checked_pow(levels)
        .and_then(|k| k.checked_mul(faces as u64))
        .filter(|&t| t <= MAX_TRIANGLES);
    if triangles.is_none() {
        return Err(LoopError::TooManyTriangles { levels, faces });
    }
    let mut mesh = Mesh::new(p, indices)?;
    for _ in 0..levels {
        mesh = mesh.refine();
    }
    Ok(mesh.limit())
}

/// pbrt's `beta`: the weight of each one-ring neighbour of an even interior vertex.
fn beta(valence: usize) -> f32 {
    if valence == 3 {
        3.0 / 16.0
    } else {
        3.0 / (8.0 * valence as f32)
    }
}

/// pbrt's `loopGamma`: the weight of each one-ring neighbour in the limit position.
fn loop_gamma(valence: usize) -> f32 {
    1.0 / (valence as f32 + 3.0 / (8.0 * beta(valence)))
}

fn next(i: usize) -> usize {
    (i + 1) % 3
}

fn prev(i: usize) -> usize {
    (i + 2) % 3
}

/// pbrt's SDVertex, without the child (a vertex's child has its index) and the regular
/// flag (which only selects `beta(6)`).
#[derive(Clone, Copy, Debug)]
struct Vertex {
    p: Vec3,
    /// A face around the vertex, where its one-ring walk starts.
    start_face: u32,
    boundary: bool,
}

/// pbrt's SDFace, without the children (face `f`'s are `4 f .. 4 f + 3`).
#[derive(Clone, Copy, Debug)]
struct Face {
    v: [u32; 3],
    /// `f[k]` is the face across the edge from `v[k]` to `v[k + 1]`, or `NONE`.
    f: [u32; 3],
}

impl Face {
    /// The corner at which the face holds vertex `v`.
    fn vnum(&self, v: u32) -> usize {
        self.v
            .iter()
            .position(|&w| w == v)
            .expect("a face around a vertex holds it")
    }
}

/// One level of the subdivision mesh.
struct Mesh {
    vertices: Vec<Vertex>,
    faces: Vec<Face>,
}

/// How an undirected edge of the control mesh is used while faces are linked.
struct EdgeUse {
    face: u32,
    edge: usize,
    /// The vertex the first face's edge starts at.
    from: u32,
    second: Option<u32>,
}

impl Mesh {
    /// The control mesh, with each face linked to its neighbours and each vertex's
    /// boundary flag set; unused vertices are dropped and the rest renumbered in order.
    fn new(p: &[Vec3], indices: &[u32]) -> Result<Mesh, LoopError> {
        if !indices.len().is_multiple_of(3) {
            return Err(LoopError::NotTriangles(indices.len()));
        }
        if let Some(&index) = indices.iter().find(|&&i| i as usize >= p.len()) {
            return Err(LoopError::IndexOutOfRange {
                index,
                vertices: p.len(),
            });
        }
        let mut used = vec![false; p.len()];
        for &i in indices {
            used[i as usize] = true;
        }
        let mut renumber = vec![NONE; p.len()];
        let mut vertices = Vec::new();
        for (i, &q) in p.iter().enumerate() {
            if used[i] {
                renumber[i] = vertices.len() as u32;
                vertices.push(Vertex {
                    p: q,
                    start_face: NONE,
                    boundary: false,
                });
            }
        }

        let mut faces = Vec::with_capacity(indices.len() / 3);
        for (t, tri) in indices.chunks_exact(3).enumerate() {
            if let Some(k) = (0..3).find(|&k| tri[k] == tri[next(k)]) {
                return Err(LoopError::DegenerateTriangle {
                    triangle: t,
                    vertex: tri[k],
                });
            }
            let v = [0, 1, 2].map(|k| renumber[tri[k] as usize]);
            for &w in &v {
                // As pbrt: the last face to name a vertex is its start face.
                vertices[w as usize].start_face = t as u32;
            }
            faces.push(Face { v, f: [NONE; 3] });
        }

        let mut edges: HashMap<(u32, u32), EdgeUse> = HashMap::new();
        for t in 0..faces.len() {
            for k in 0..3 {
                let (a, b) = (faces[t].v[k], faces[t].v[next(k)]);
                match edges.entry((a.min(b), a.max(b))) {
                    Entry::Vacant(e) => {
                        e.insert(EdgeUse {
                            face: t as u32,
                            edge: k,
                            from: a,
                            second: None,
                        });
                    }
                    Entry::Occupied(mut e) => {
                        let seen = e.get_mut();
                        let (oa, ob) = (indices[3 * t + k], indices[3 * t + next(k)]);
                        if let Some(second) = seen.second {
                            return Err(LoopError::NonManifoldEdge {
                                a: oa,
                                b: ob,
                                triangles: [seen.face as usize, second as usize, t],
                            });
                        }
                        if seen.from == a {
                            return Err(LoopError::InconsistentOrientation {
                                a: oa,
                                b: ob,
                                triangles: [seen.face as usize, t],
                            });
                        }
                        faces[seen.face as usize].f[seen.edge] = t as u32;
                        faces[t].f[k] = seen.face;
                        seen.second = Some(t as u32);
                    }
                }
            }
        }

        let mut mesh = Mesh { vertices, faces };
        for v in 0..mesh.vertices.len() as u32 {
            let start = mesh.vertices[v as usize].start_face;
            let mut f = start;
            loop {
                f = mesh.next_face(f, v);
                if f == NONE || f == start {
                    break;
                }
            }
            mesh.vertices[v as usize].boundary = f == NONE;
        }
        Ok(mesh)
    }

    /// The face after `f` going round vertex `v`: across the edge from `v` to its next
    /// vertex in `f`.
    fn next_face(&self, f: u32, v: u32) -> u32 {
        let face = &self.faces[f as usize];
        face.f[face.vnum(v)]
    }

    /// The face before `f` going round `v`: across the edge into `v`.
    fn prev_face(&self, f: u32, v: u32) -> u32 {
        let face = &self.faces[f as usize];
        face.f[prev(face.vnum(v))]
    }

    fn next_vert(&self, f: u32, v: u32) -> u32 {
        let face = &self.faces[f as usize];
        face.v[next(face.vnum(v))]
    }

    fn prev_vert(&self, f: u32, v: u32) -> u32 {
        let face = &self.faces[f as usize];
        face.v[prev(face.vnum(v))]
    }

    /// The neighbours of vertex `v` into `ring`, in pbrt's order: from the start face on
    /// inside; from one end of the boundary to the other on a boundary. The valence is
    /// `ring.len()` either way.
    fn one_ring(&self, v: u32, ring: &mut Vec<u32>) {
        ring.clear();
        let vertex = &self.vertices[v as usize];
        let mut face = vertex.start_face;
        if !vertex.boundary {
            loop {
                ring.push(self.next_vert(face, v));
                face = self.next_face(face, v);
                if face == vertex.start_face {
                    break;
                }
            }
        } else {
            loop {
                let f2 = self.next_face(face, v);
                if f2 == NONE {
                    break;
                }
                face = f2;
            }
            ring.push(self.next_vert(face, v));
            while face != NONE {
                ring.push(self.prev_vert(face, v));
                face = self.prev_face(face, v);
            }
        }
    }

    /// The next level: each face split into four, even vertices moved and odd ones added
    /// by Loop's rules.
    fn refine(&self) -> Mesh {
        let mut ring = Vec::new();
        let mut vertices = Vec::with_capacity(self.vertices.len() + 3 * self.faces.len() / 2);
        for (v, vertex) in self.vertices.iter().enumerate() {
            self.one_ring(v as u32, &mut ring);
            let p = if vertex.boundary {
                weight_boundary(&self.vertices, vertex.p, &ring, 1.0 / 8.0)
            } else {
                weight_one_ring(&self.vertices, vertex.p, &ring, beta(ring.len()))
            };
            let sf = vertex.start_face;
            let corner = self.faces[sf as usize].vnum(v as u32) as u32;
            vertices.push(Vertex {
                p,
                start_face: 4 * sf + corner,
                boundary: vertex.boundary,
            });
        }

        // The odd vertex of each face's edge k (from v[k] to v[k + 1]).
        let mut edge_vertex: HashMap<(u32, u32), u32> = HashMap::new();
        let mut odd = Vec::with_capacity(self.faces.len());
        for (fi, face) in self.faces.iter().enumerate() {
            odd.push([0, 1, 2].map(|k| {
                let (a, b) = (face.v[k], face.v[next(k)]);
                let (a, b) = (a.min(b), a.max(b));
                *edge_vertex.entry((a, b)).or_insert_with(|| {
                    let (pa, pb) = (self.vertices[a as usize].p, self.vertices[b as usize].p);
                    let across = face.f[k];
                    let p = if across == NONE {
                        0.5 * pa + 0.5 * pb
                    } else {
                        let c = self.other_vert(fi as u32, a, b);
                        let d = self.other_vert(across, a, b);
                        3.0 / 8.0 * pa + 3.0 / 8.0 * pb + 1.0 / 8.0 * c + 1.0 / 8.0 * d
                    };
                    vertices.push(Vertex {
                        p,
                        start_face: 4 * fi as u32 + 3,
                        boundary: across == NONE,
                    });
                    vertices.len() as u32 - 1
                })
            }));
        }

        let mut faces = vec![
            Face {
                v: [NONE; 3],
                f: [NONE; 3],
            };
            4 * self.faces.len()
        ];
        // The child of neighbour `nb` at the corner of vertex `v` (or none).
        let child_at = |nb: u32, v: u32| {
            if nb == NONE {
                NONE
            } else {
                4 * nb + self.faces[nb as usize].vnum(v) as u32
            }
        };
        for (fi, face) in self.faces.iter().enumerate() {
            let c = |j: usize| 4 * fi + j;
            for j in 0..3 {
                faces[c(3)].f[j] = c(next(j)) as u32;
                faces[c(j)].f[next(j)] = c(3) as u32;
                faces[c(j)].f[j] = child_at(face.f[j], face.v[j]);
                faces[c(j)].f[prev(j)] = child_at(face.f[prev(j)], face.v[j]);

                faces[c(j)].v[j] = face.v[j];
                faces[c(j)].v[next(j)] = odd[fi][j];
                faces[c(next(j))].v[j] = odd[fi][j];
                faces[c(3)].v[j] = odd[fi][j];
            }
        }
        Mesh { vertices, faces }
    }

    /// The vertex of face `f` that is neither `a` nor `b`.
    fn other_vert(&self, f: u32, a: u32, b: u32) -> Vec3 {
        let face = &self.faces[f as usize];
        let v = face
            .v
            .into_iter()
            .find(|&v| v != a && v != b)
            .expect("a triangle has a third vertex");
        self.vertices[v as usize].p
    }

    /// Every vertex at its limit position, with the limit normal.
    fn limit(self) -> Subdivision {
        let mut ring = Vec::new();
        let p: Vec<Vec3> = (0..self.vertices.len())
            .map(|v| {
                let vertex = &self.vertices[v];
                self.one_ring(v as u32, &mut ring);
                if vertex.boundary {
                    weight_boundary(&self.vertices, vertex.p, &ring, 1.0 / 5.0)
                } else {
                    weight_one_ring(&self.vertices, vertex.p, &ring, loop_gamma(ring.len()))
                }
            })
            .collect();
        // As pbrt, the tangents are taken over the limit positions.
        let n = (0..self.vertices.len())
            .map(|v| {
                self.one_ring(v as u32, &mut ring);
                let r = |j: usize| p[ring[j] as usize];
                let valence = ring.len();
                let (s, t) = if !self.vertices[v].boundary {
                    let mut s = Vec3::ZERO;
                    let mut t = Vec3::ZERO;
                    for j in 0..valence {
                        let angle = 2.0 * PI * j as f32 / valence as f32;
                        s += angle.cos() * r(j);
                        t += angle.sin() * r(j);
                    }
                    (s, t)
                } else {
                    boundary_tangents(p[v], valence, r)
                };
                // Not normalised: pbrt-v4 keeps the cross product, whose length weights
                // the normals' interpolation across a triangle.
                s.cross(t)
            })
            .collect();
        let indices = self.faces.iter().flat_map(|f| f.v).collect();
        Subdivision { p, n, indices }
    }
}

/// pbrt's limit tangents of a boundary vertex at `p` with one-ring `r(0 .. valence)`:
/// `S` along the boundary, `T` across it.
fn boundary_tangents(p: Vec3, valence: usize, r: impl Fn(usize) -> Vec3) -> (Vec3, Vec3) {
    let s = r(valence - 1) - r(0);
    let t = match valence {
        2 => r(0) + r(1) - 2.0 * p,
        3 => r(1) - p,
        4 => -r(0) + 2.0 * r(1) + 2.0 * r(2) + -r(3) + -2.0 * p,
        _ => {
            let theta = PI / (valence - 1) as f32;
            let mut t = theta.sin() * (r(0) + r(valence - 1));
            for k in 1..valence - 1 {
                let wt = (2.0 * theta.cos() - 2.0) * (k as f32 * theta).sin();
                t += wt * r(k);
            }
            -t
        }
    };
    (s, t)
}

/// pbrt's `weightOneRing`: `(1 - n beta) p + beta sum(ring)`, summed in pbrt's order.
fn weight_one_ring(vertices: &[Vertex], p: Vec3, ring: &[u32], beta: f32) -> Vec3 {
    let mut q = (1.0 - ring.len() as f32 * beta) * p;
    for &v in ring {
        q += beta * vertices[v as usize].p;
    }
    q
}

/// pbrt's `weightBoundary`: `(1 - 2 beta) p + beta (a + b)` with `a`, `b` the ends of the
/// one-ring, the neighbours along the boundary.
fn weight_boundary(vertices: &[Vertex], p: Vec3, ring: &[u32], beta: f32) -> Vec3 {
    let mut q = (1.0 - 2.0 * beta) * p;
    q += beta * vertices[ring[0] as usize].p;
    q += beta * vertices[ring[ring.len() - 1] as usize].p;
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `s` with unit normals (the tests check directions; `subdivide` leaves lengths as
    /// pbrt-v4 does).
    fn unit(mut s: Subdivision) -> Subdivision {
        for n in &mut s.n {
            *n = n.normalize_or_zero();
        }
        s
    }
    use std::collections::HashMap;

    /// The right-handed normal of each triangle's winding (not normalised).
    fn winding_normal(s: &Subdivision, t: usize) -> Vec3 {
        let [a, b, c] = [0, 1, 2].map(|k| s.p[s.indices[3 * t + k] as usize]);
        (b - a).cross(c - a)
    }

    /// `tris` rewound so that each triangle's right-handed normal points away from
    /// `centre` (`outward`) or towards it.
    fn wound(p: &[Vec3], tris: &[[u32; 3]], centre: Vec3, outward: bool) -> Vec<u32> {
        tris.iter()
            .flat_map(|&[a, b, c]| {
                let [pa, pb, pc] = [a, b, c].map(|i| p[i as usize]);
                let n = (pb - pa).cross(pc - pa);
                let away = n.dot((pa + pb + pc) / 3.0 - centre) > 0.0;
                if away == outward {
                    [a, b, c]
                } else {
                    [a, c, b]
                }
            })
            .collect()
    }

    fn tetrahedron() -> Vec<Vec3> {
        vec![
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
        ]
    }

    /// The icosahedron with vertices (0, +-1, +-phi) and their cyclic permutations, edge
    /// length 2; its triangles are the triples of vertices 2 apart.
    fn icosahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let phi = (1.0 + 5.0f32.sqrt()) / 2.0;
        let mut p = Vec::new();
        for (a, b) in [(1.0, phi), (1.0, -phi), (-1.0, phi), (-1.0, -phi)] {
            p.push(Vec3::new(0.0, a, b));
            p.push(Vec3::new(a, b, 0.0));
            p.push(Vec3::new(b, 0.0, a));
        }
        let edge = |i: u32, j: u32| ((p[i as usize] - p[j as usize]).length() - 2.0).abs() < 1e-4;
        let mut tris = Vec::new();
        for a in 0..12 {
            for b in a + 1..12 {
                for c in b + 1..12 {
                    if edge(a, b) && edge(b, c) && edge(a, c) {
                        tris.push([a, b, c]);
                    }
                }
            }
        }
        assert_eq!(tris.len(), 20);
        (p, tris)
    }

    /// Asserts that every edge of the output has exactly two triangles, crossing it in
    /// opposite directions.
    fn assert_closed(s: &Subdivision) {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for t in s.indices.chunks_exact(3) {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &directed {
            assert_eq!(count, 1, "edge {a} -> {b} used {count} times");
            assert_eq!(
                directed.get(&(b, a)),
                Some(&1),
                "edge {a} -> {b} has no twin"
            );
        }
    }

    #[test]
    fn gamma_and_beta_are_pbrts() {
        assert_eq!(beta(3), 3.0 / 16.0);
        assert_eq!(beta(6), 1.0 / 16.0);
        assert_eq!(beta(5), 3.0 / 40.0);
        // gamma(n) = 1 / (n + 3 / (8 beta)): 1/12 for the regular valence 6.
        assert!((loop_gamma(6) - 1.0 / 12.0).abs() < 1e-7);
        assert!((loop_gamma(3) - 1.0 / 5.0).abs() < 1e-7);
        assert!((loop_gamma(5) - 1.0 / 10.0).abs() < 1e-7);
    }

    #[test]
    fn tetrahedron_is_closed_with_outward_unit_normals() {
        let p = tetrahedron();
        let tris = [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]];
        // Wound clockwise seen from outside, so that pbrt's limit normals face out.
        let idx = wound(&p, &tris, Vec3::ZERO, false);
        for levels in 0..=4 {
            let s = unit(subdivide(&p, &idx, levels).unwrap());
            assert_eq!(
                s.indices.len() / 3,
                4 * 4usize.pow(levels),
                "levels {levels}"
            );
            assert_eq!(s.p.len(), s.n.len());
            // A closed mesh: V - E + F = 2 with E = 3 F / 2.
            assert_eq!(s.p.len(), 2 + s.indices.len() / 6, "levels {levels}");
            assert_closed(&s);
            let centroid = s.p.iter().sum::<Vec3>() / s.p.len() as f32;
            for (i, (&q, &n)) in s.p.iter().zip(&s.n).enumerate() {
                assert!((n.length() - 1.0).abs() < 1e-5, "|n| = {}", n.length());
                assert!(
                    n.dot(q - centroid) > 0.0,
                    "levels {levels} vertex {i}: {n:?} at {q:?}"
                );
            }
            // Each output triangle keeps its control triangle's winding, so the faces'
            // right-handed normals point inwards, opposite N.
            for t in 0..s.indices.len() / 3 {
                let i = s.indices[3 * t] as usize;
                assert!(winding_normal(&s, t).dot(s.n[i]) < 0.0, "triangle {t}");
            }
        }
    }

    #[test]
    fn tetrahedron_limit_positions_by_hand() {
        let p = tetrahedron();
        let [a, b, c, d] = [p[0], p[1], p[2], p[3]];
        let idx = wound(
            &p,
            &[[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
            Vec3::ZERO,
            false,
        );
        assert_eq!(idx[..3], [0, 2, 1]);
        // Level 0, valence 3: beta = 3/16, gamma = 1 / (3 + 2) = 1/5.
        let s = unit(subdivide(&p, &idx, 0).unwrap());
        let want = (1.0 - 3.0 / 5.0) * a + (b + c + d) / 5.0;
        assert!((s.p[0] - want).length() < 1e-6, "{:?} vs {want:?}", s.p[0]);
        // By symmetry the normal is radial.
        assert!((s.n[0] - a.normalize()).length() < 1e-5, "{:?}", s.n[0]);

        // Level 1: the new vertex on edge (a, b) is 3/8 (a + b) + 1/8 (c + d); it is the
        // third edge of the first triangle (0, 2, 1), so vertex 4 + 2. Its ring (valence
        // 6, gamma 1/12) is a and b moved by the even rule (1 - 3 beta = 7/16 and 3/16
        // of each neighbour) and the new vertices of the four edges from a and b to c, d.
        let even = |v: Vec3, others: Vec3| 7.0 / 16.0 * v + 3.0 / 16.0 * others;
        let odd = |v0: Vec3, v1: Vec3, o0: Vec3, o1: Vec3| 3.0 / 8.0 * (v0 + v1) + (o0 + o1) / 8.0;
        let m_ab = odd(a, b, c, d);
        let ring = even(a, b + c + d)
            + even(b, a + c + d)
            + odd(a, c, b, d)
            + odd(b, c, a, d)
            + odd(a, d, b, c)
            + odd(b, d, a, c);
        let want = 0.5 * m_ab + ring / 12.0;
        let s = unit(subdivide(&p, &idx, 1).unwrap());
        assert!((s.p[6] - want).length() < 1e-6, "{:?} vs {want:?}", s.p[6]);
        // The edge's midpoint direction is a 2-fold symmetry axis: the normal is along it.
        assert!(
            (s.n[6] - (a + b).normalize()).length() < 1e-5,
            "{:?}",
            s.n[6]
        );
    }

    #[test]
    fn icosahedron_limit_points_are_fixed_and_symmetric() {
        let (p, tris) = icosahedron();
        let idx = wound(&p, &tris, Vec3::ZERO, false);
        // Independently of the code: valence 5 gives beta = 3/40 and gamma =
        // 1 / (5 + 3 / (8 beta)) = 1/10, so the limit of vertex 0 is 1/2 of it plus 1/10 of
        // each of its five neighbours (the vertices at distance 2).
        let ring: Vec3 = p
            .iter()
            .filter(|q| ((**q - p[0]).length() - 2.0).abs() < 1e-4)
            .sum();
        let limit0 = 0.5 * p[0] + 0.1 * ring;
        let radius = limit0.length();
        for levels in 0..=4 {
            let s = unit(subdivide(&p, &idx, levels).unwrap());
            assert_eq!(s.indices.len() / 3, 20 * 4usize.pow(levels));
            assert_closed(&s);
            // A vertex's limit point does not move with further subdivision (the limit
            // mask is the even rule's left eigenvector), so vertex 0 (which keeps its
            // index) lands at the same point at every level.
            assert!(
                (s.p[0] - limit0).length() < 2e-5 * radius,
                "levels {levels}: {:?} vs {limit0:?}",
                s.p[0]
            );
            // The twelve control vertices are alike, so they land at one radius, with a
            // radial normal (their rings are symmetric).
            for v in 0..12 {
                let r = s.p[v].length();
                assert!(
                    (r - radius).abs() < 2e-5 * radius,
                    "vertex {v}: {r} vs {radius}"
                );
                assert!(
                    (s.n[v] - s.p[v] / r).length() < 1e-5,
                    "vertex {v}: {:?}",
                    s.n[v]
                );
            }
            // The limit surface is nearly a sphere: every point within 10% of that
            // radius, with a normal within about 8 degrees of radial.
            for (q, n) in s.p.iter().zip(&s.n) {
                assert!((q.length() / radius - 1.0).abs() < 0.1, "{q:?}");
                assert!(n.dot(q.normalize()) > 0.99, "{n:?} at {q:?}");
            }
        }
    }

    /// A flat fan of four triangles around boundary vertex 0 (valence 5, so pbrt's general
    /// boundary tangent) in a tilted plane, wound counter-clockwise about `normal`.
    fn flat_fan() -> (Vec<Vec3>, Vec<u32>, Vec3) {
        let normal = Vec3::new(1.0, 2.0, 3.0).normalize();
        let u = normal.any_orthonormal_vector();
        let v = normal.cross(u);
        let origin = Vec3::new(0.5, -1.0, 2.0);
        let mut p = vec![origin];
        for k in 0..5 {
            let a = PI * k as f32 / 4.0;
            p.push(origin + 2.0 * (a.cos() * u + a.sin() * v));
        }
        let idx = vec![0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5];
        (p, idx, normal)
    }

    #[test]
    fn flat_fan_stays_in_its_plane_with_the_plane_normal() {
        let (p, idx, normal) = flat_fan();
        let d = normal.dot(p[0]);
        for levels in 0..=3 {
            let s = unit(subdivide(&p, &idx, levels).unwrap());
            assert_eq!(s.indices.len() / 3, 4 * 4usize.pow(levels));
            for (i, (q, n)) in s.p.iter().zip(&s.n).enumerate() {
                assert!((normal.dot(*q) - d).abs() < 1e-5, "levels {levels}: {q:?}");
                // The normal is the plane's, on the side opposite the winding.
                assert!(
                    (*n + normal).length() < 1e-4,
                    "levels {levels} vertex {i}: {n:?}"
                );
            }
            for t in 0..s.indices.len() / 3 {
                assert!(winding_normal(&s, t).dot(normal) > 0.0, "triangle {t}");
            }
        }
    }

    #[test]
    fn boundary_limit_is_three_fifths_and_one_fifth() {
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        let idx = [0, 1, 2];
        let s = unit(subdivide(&p, &idx, 0).unwrap());
        assert!((s.p[0] - (0.6 * p[0] + 0.2 * (p[1] + p[2]))).length() < 1e-6);
        // Valence 2: T = r0 + r1 - 2 p and S = r1 - r0, all in the plane z = 0.
        assert!((s.n[0] - Vec3::NEG_Z).length() < 1e-6, "{:?}", s.n[0]);
        // One level: the corner moves by the boundary even rule 3/4, 1/8, 1/8, its
        // boundary neighbours are the edges' midpoints, and then the limit rule applies.
        let s = unit(subdivide(&p, &idx, 1).unwrap());
        assert_eq!(s.indices.len(), 12);
        let corner = 0.75 * p[0] + 0.125 * (p[1] + p[2]);
        let mid = |a: Vec3, b: Vec3| 0.5 * (a + b);
        let want = 0.6 * corner + 0.2 * (mid(p[0], p[1]) + mid(p[0], p[2]));
        assert!((s.p[0] - want).length() < 1e-6, "{:?} vs {want:?}", s.p[0]);
        assert!(s.n.iter().all(|n| (*n - Vec3::NEG_Z).length() < 1e-6));
    }

    #[test]
    fn unused_vertices_are_dropped() {
        let p = vec![Vec3::X, Vec3::splat(9.0), Vec3::Y, Vec3::Z];
        let s = unit(subdivide(&p, &[0, 2, 3], 0).unwrap());
        assert_eq!(s.p.len(), 3);
        assert_eq!(s.indices, [0, 1, 2]);
        assert!((s.p[1] - (0.6 * p[2] + 0.2 * (p[0] + p[3]))).length() < 1e-6);
    }

    #[test]
    fn bad_meshes_are_errors() {
        let p = tetrahedron();
        // Edge 0-1 in three triangles.
        assert_eq!(
            subdivide(&p, &[0, 1, 2, 1, 0, 3, 0, 1, 3], 1).unwrap_err(),
            LoopError::NonManifoldEdge {
                a: 0,
                b: 1,
                triangles: [0, 1, 2]
            }
        );
        assert_eq!(
            subdivide(&p, &[0, 1, 2, 0, 1, 3], 1).unwrap_err(),
            LoopError::InconsistentOrientation {
                a: 0,
                b: 1,
                triangles: [0, 1]
            }
        );
        assert_eq!(
            subdivide(&p, &[0, 1, 2, 3, 3, 1], 1).unwrap_err(),
            LoopError::DegenerateTriangle {
                triangle: 1,
                vertex: 3
            }
        );
        assert_eq!(
            subdivide(&p, &[0, 1, 4], 1).unwrap_err(),
            LoopError::IndexOutOfRange {
                index: 4,
                vertices: 4
            }
        );
        assert_eq!(
            subdivide(&p, &[0, 1, 2, 3], 1).unwrap_err(),
            LoopError::NotTriangles(4)
        );
        assert_eq!(
            subdivide(&p, &[0, 1, 2], 40).unwrap_err(),
            LoopError::TooManyTriangles {
                levels: 40,
                faces: 1
            }
        );
        assert!(subdivide(&p, &[0, 1, 2], 16).is_err());
        let e = LoopError::NonManifoldEdge {
            a: 0,
            b: 1,
            triangles: [0, 1, 2],
        };
        assert!(e.to_string().contains("more than two triangles"), "{e}");
    }

    #[test]
    fn pillow_subdivides_without_tripping_the_walks() {
        // Two triangles on the same three vertices, wound oppositely, pass the checks:
        // each edge has two faces, crossing it in opposite directions. Their children
        // have two edges between the same two vertices, which pbrt's edge map (and so
        // prism's) takes for one edge; the result is no sensible surface, but the walks
        // around the vertices still end.
        let p = tetrahedron();
        let s = unit(subdivide(&p, &[0, 1, 2, 2, 1, 0], 2).unwrap());
        assert_eq!(s.indices.len() / 3, 32);
        assert!(s.p.iter().chain(&s.n).all(|q| q.is_finite()));
    }
}
