//! Ray queries against the whole scene: a BVH over every primitive, with triangle
//! vertices stored inline in leaf order.
//!
//! The binary SAH BVH of [`bvh`] is the construction step; by default it is collapsed
//! into the 4-wide BVH of [`bvh4`], which traverses faster (bench/BVH.md has the
//! numbers). The binary traversal stays available through [`AccelKind::Bvh2`] for
//! comparison, with one scalar-tested primitive after another in its leaves.
//!
//! The BVH4's leaves hold groups of [`GROUP_LANES`] triangles (16 on AVX-512 builds, 8
//! otherwise) in structure-of-arrays form ([`TriangleGroup`]), tested a group at a time
//! by the watertight test of Woop et al. 2013 on as many lanes ([`WatertightRayGroup`],
//! one AVX-512 or AVX register; bit-identical to the
//! scalar test), after Embree's multi-triangle leaves (Wald et al. 2014, "Embree: A
//! Kernel Framework for Efficient CPU Ray Tracing"). The SAH is told so: it counts a
//! leaf's triangles in blocks of a group ([`BVH4_PARAMS`]), up to two blocks per leaf. A
//! leaf that holds primitives tested one at a time (analytic shapes: spheres, disks,
//! cylinders; and the triangles of alpha-masked meshes, whose hits must each pass the
//! alpha test; both rare) is described by a side table instead, so the triangle-only
//! path never checks for them.

pub mod bvh;
pub mod bvh4;

pub use bvh::Bvh;
pub use bvh4::Bvh4;

use crate::geometry::{Bounds3, Ray};
use crate::shape::triangle::{TriangleGroup, WatertightRayGroup, GROUP_LANES};
use crate::shape::{ShapeRef, Shapes, WatertightRay};
use bvh::{BuildParams, RayBoxTest};
use glam::Vec3;

/// A primitive as the binary traversal loop sees it.
#[derive(Clone, Copy, Debug)]
enum Prim {
    Tri([Vec3; 3]),
    /// Index into `Shapes::analytic`.
    Analytic(u32),
}

/// The closest hit of a ray: enough to build the surface interaction afterwards.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub shape: ShapeRef,
    pub b1: f32,
    pub b2: f32,
    /// Index of the primitive in the accelerator (for `triangle_vertices`).
    pub prim: u32,
}

/// Which hierarchy an [`Accel`] traverses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AccelKind {
    /// The binary SAH BVH, traversed near child first by the split axis.
    Bvh2,
    /// The binary BVH collapsed to 4-wide nodes, traversed nearest box first, with
    /// leaves of up to two groups of [`GROUP_LANES`] triangles tested a group at a time.
    #[default]
    Bvh4,
}

/// The BVH4's cost model: a leaf's triangles are tested a group at a time, so the SAH
/// counts groups of [`GROUP_LANES`]; leaves of at most two groups; a node step costs a quarter of
/// a group test (bench/BVH.md has the tuning: groups of four, leaves of up to 12, were
/// 8-40 % slower per ray; a step cost of 0.25 instead of 0.5 saves 5.5 % of cornell-fog's
/// instructions, where rays start inside the medium's enclosing box, and is neutral on
/// seven other scenes).
pub const BVH4_PARAMS: BuildParams = BuildParams {
    max_leaf: 2 * GROUP_LANES,
    block: GROUP_LANES,
    traversal_cost: 0.25,
};

/// BVH4 leaf payloads: `first_group << GROUP_BITS | (groups - 1)` for a leaf of
/// triangles only, or `MIXED | i` for a leaf with single primitives, described by
/// `mixed[i]`.
const MIXED: u32 = 1 << 30;
const GROUP_BITS: u32 = 2;
const MAX_GROUPS: usize = 1 << GROUP_BITS;

/// A leaf that holds single primitives: its triangle groups and its singles (indices
/// into `Tree::Bvh4::singles`).
#[derive(Clone, Copy, Debug)]
struct MixedLeaf {
    first_group: u32,
    groups: u32,
    first_single: u32,
    singles: u32,
}

#[derive(Clone, Debug)]
enum Tree {
    Bvh2 {
        bvh: Bvh,
        /// In leaf order; primitive `i` is `refs[i]`.
        prims: Vec<Prim>,
    },
    Bvh4 {
        bvh: Bvh4,
        /// Triangle slot `GROUP_LANES g + lane` is `tris[g]`'s lane, also
        /// `refs[GROUP_LANES g + lane]`.
        tris: Vec<TriangleGroup>,
        /// Primitives tested one at a time: slot `GROUP_LANES tris.len() + j` is
        /// `singles[j]`, also `refs[GROUP_LANES tris.len() + j]`.
        singles: Vec<ShapeRef>,
        mixed: Vec<MixedLeaf>,
    },
}

impl Default for Tree {
    fn default() -> Self {
        Tree::Bvh4 {
            bvh: Bvh4::default(),
            tris: vec![],
            singles: vec![],
            mixed: vec![],
        }
    }
}

/// The scene's acceleration structure.
#[derive(Clone, Debug, Default)]
pub struct Accel {
    tree: Tree,
    /// The shape of each primitive slot (padding slots hold an arbitrary one).
    refs: Vec<ShapeRef>,
    count: usize,
}

impl Accel {
    pub fn build(shapes: &Shapes) -> Self {
        Self::build_with(shapes, AccelKind::default())
    }

    /// Builds a given kind of hierarchy (for benchmarks and tests; `build` picks the
    /// faster).
    ///
    /// The build keeps few copies per primitive: the binary build's records are made
    /// straight from the shapes, a primitive's shape is computed from its index
    /// ([`PrimMap`]), and each transient array goes as soon as the next step is done
    /// with it (bench/README.md, "PLY load", has the measurements).
    pub fn build_with(shapes: &Shapes, kind: AccelKind) -> Self {
        let map = PrimMap::new(shapes);
        let count = map.count;
        let params = match kind {
            AccelKind::Bvh2 => &BuildParams::SCALAR,
            AccelKind::Bvh4 => &BVH4_PARAMS,
        };
        let bin = Bvh::build_from(count, |p| shapes.bounds(map.shape(p as u32)), params);
        match kind {
            AccelKind::Bvh2 => {
                let Bvh { nodes, order } = bin;
                let refs: Vec<ShapeRef> = order.iter().map(|&p| map.shape(p)).collect();
                drop(order);
                let prims = refs
                    .iter()
                    .map(|&r| match r {
                        ShapeRef::Triangle { mesh, tri } => {
                            Prim::Tri(shapes.meshes[mesh as usize].vertices(tri as usize))
                        }
                        ShapeRef::Analytic(i) => Prim::Analytic(i),
                    })
                    .collect();
                // The order is not needed after the layout: the primitives are in leaf order.
                let bvh = Bvh {
                    nodes,
                    order: vec![],
                };
                Self {
                    tree: Tree::Bvh2 { bvh, prims },
                    refs,
                    count,
                }
            }
            AccelKind::Bvh4 => Self::build_bvh4(shapes, &map, bin),
        }
    }

    /// Collapses the binary BVH, then lays out each leaf's triangles in groups of [`GROUP_LANES`]
    /// (in the order the collapse reaches the leaves) and its single primitives apart.
    fn build_bvh4(shapes: &Shapes, map: &PrimMap, bin: Bvh) -> Self {
        let Bvh { nodes: bin, order } = bin;
        let grouped = |p: u32| map.is_triangle(p) && shapes.alpha(map.shape(p)).is_none();
        // First pass, with the collapse: each leaf's place, from its counts alone, so
        // that the binary nodes are gone before the groups are filled.
        let mut leaves: Vec<(u32, u32)> = Vec::new();
        let (mut n_groups, mut n_singles) = (0usize, 0usize);
        let mut mixed = Vec::new();
        let bvh = Bvh4::collapse_with(&bin, |first, n| {
            let range = &order[first as usize..(first + n) as usize];
            let tris = range.iter().filter(|&&p| grouped(p)).count();
            let (first_group, first_single) = (n_groups, n_singles);
            let (groups, singles) = (tris.div_ceil(GROUP_LANES), n as usize - tris);
            n_groups += groups;
            n_singles += singles;
            leaves.push((first, n));
            if singles == 0
                && (1..=MAX_GROUPS).contains(&groups)
                && first_group < (MIXED >> GROUP_BITS) as usize
            {
                ((first_group as u32) << GROUP_BITS) | (groups as u32 - 1)
            } else {
                mixed.push(MixedLeaf {
                    first_group: first_group as u32,
                    groups: groups as u32,
                    first_single: first_single as u32,
                    singles: singles as u32,
                });
                assert!(
                    mixed.len() <= MIXED as usize,
                    "too many leaves with single primitives"
                );
                MIXED | (mixed.len() as u32 - 1)
            }
        });
        drop(bin);
        assert!(
            GROUP_LANES * n_groups + n_singles <= u32::MAX as usize,
            "too many primitives"
        );
        // Second pass: the groups, in the same leaf order.
        let mut tris: Vec<TriangleGroup> = Vec::with_capacity(n_groups);
        let mut refs: Vec<ShapeRef> = Vec::with_capacity(GROUP_LANES * n_groups + n_singles);
        let mut singles = Vec::with_capacity(n_singles);
        for (first, n) in leaves {
            for &p in &order[first as usize..(first + n) as usize] {
                let r = map.shape(p);
                match r {
                    ShapeRef::Triangle { mesh, tri } if grouped(p) => {
                        let lane = refs.len() % GROUP_LANES;
                        if lane == 0 {
                            tris.push(TriangleGroup::EMPTY);
                        }
                        tris.last_mut()
                            .unwrap()
                            .set(lane, shapes.meshes[mesh as usize].vertices(tri as usize));
                        refs.push(r);
                    }
                    _ => singles.push(r),
                }
            }
            // Pad the last group with an arbitrary shape (a padding slot is never hit).
            while !refs.len().is_multiple_of(GROUP_LANES) {
                refs.push(map.shape(0));
            }
        }
        debug_assert_eq!((tris.len(), singles.len()), (n_groups, n_singles));
        refs.extend_from_slice(&singles);
        Self {
            tree: Tree::Bvh4 {
                bvh,
                tris,
                singles,
                mixed,
            },
            refs,
            count: map.count,
        }
    }

    pub fn kind(&self) -> AccelKind {
        match self.tree {
            Tree::Bvh2 { .. } => AccelKind::Bvh2,
            Tree::Bvh4 { .. } => AccelKind::Bvh4,
        }
    }

    pub fn bounds(&self) -> Bounds3 {
        if self.count == 0 {
            return Bounds3::EMPTY;
        }
        match &self.tree {
            Tree::Bvh2 { bvh, .. } => bvh.bounds(),
            Tree::Bvh4 { bvh, .. } => bvh.bounds(),
        }
    }

    /// The vertices of a triangle primitive as stored for traversal (equal to the mesh's),
    /// which a hit has just loaded into cache.
    #[inline]
    pub fn triangle_vertices(&self, prim: u32) -> Option<[Vec3; 3]> {
        let i = prim as usize;
        match &self.tree {
            Tree::Bvh2 { prims, .. } => match prims[i] {
                Prim::Tri(v) => Some(v),
                Prim::Analytic(_) => None,
            },
            Tree::Bvh4 { tris, .. } => tris
                .get(i / GROUP_LANES)
                .filter(|g| g.is_used(i % GROUP_LANES))
                .map(|g| g.get(i % GROUP_LANES)),
        }
    }

    /// The number of primitives (triangles and analytic shapes).
    pub fn primitive_count(&self) -> usize {
        self.count
    }

    /// Bytes held by the hierarchy and its primitive copies.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(&self.refs[..])
            + match &self.tree {
                Tree::Bvh2 { bvh, prims } => {
                    size_of_val(&bvh.nodes[..])
                        + size_of_val(&bvh.order[..])
                        + size_of_val(&prims[..])
                }
                Tree::Bvh4 {
                    bvh,
                    tris,
                    singles,
                    mixed,
                } => {
                    bvh.memory_bytes()
                        + size_of_val(&tris[..])
                        + size_of_val(&singles[..])
                        + size_of_val(&mixed[..])
                }
            }
    }

    /// The closest hit in (0, t_max).
    #[inline]
    pub fn intersect(&self, shapes: &Shapes, ray: &Ray, t_max: f32) -> Option<Hit> {
        self.traverse::<false>(shapes, ray, t_max)
    }

    /// True if anything blocks the ray in (0, t_max).
    #[inline]
    pub fn occluded(&self, shapes: &Shapes, ray: &Ray, t_max: f32) -> bool {
        self.traverse::<true>(shapes, ray, t_max).is_some()
    }

    #[inline]
    fn traverse<const ANY: bool>(&self, shapes: &Shapes, ray: &Ray, t_max: f32) -> Option<Hit> {
        if self.count == 0 {
            return None;
        }
        match &self.tree {
            Tree::Bvh2 { bvh, prims } => self.traverse_bvh2::<ANY>(bvh, prims, shapes, ray, t_max),
            Tree::Bvh4 {
                bvh,
                tris,
                singles,
                mixed,
            } => self.traverse_bvh4::<ANY>(bvh, tris, singles, mixed, shapes, ray, t_max),
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn traverse_bvh4<const ANY: bool>(
        &self,
        bvh: &Bvh4,
        tris: &[TriangleGroup],
        singles: &[ShapeRef],
        mixed: &[MixedLeaf],
        shapes: &Shapes,
        ray: &Ray,
        mut t_max: f32,
    ) -> Option<Hit> {
        let leaves = Leaves {
            tris,
            singles,
            mixed,
            shapes,
        };
        let tri_ray = WatertightRayGroup::new(&WatertightRay::new(ray.o, ray.d));
        let mut best = None;
        bvh.traverse::<ANY>(
            ray.o,
            ray.d,
            &mut t_max,
            leaves.tester::<ANY>(&tri_ray, ray, &mut best),
        );
        self.hit(best, t_max)
    }

    /// The [`Hit`] of a traversal's best `(slot, b1, b2)` at distance `t`.
    #[inline(always)]
    fn hit(&self, best: Option<(usize, f32, f32)>, t: f32) -> Option<Hit> {
        best.map(|(i, b1, b2)| Hit {
            t,
            shape: self.refs[i],
            b1,
            b2,
            prim: i as u32,
        })
    }

    #[inline(never)]
    fn traverse_bvh2<const ANY: bool>(
        &self,
        bvh: &Bvh,
        prims: &[Prim],
        shapes: &Shapes,
        ray: &Ray,
        mut t_max: f32,
    ) -> Option<Hit> {
        let boxes = RayBoxTest::new(ray.o, ray.d);
        let tri_ray = WatertightRay::new(ray.o, ray.d);
        let mut best: Option<(usize, f32, f32)> = None;
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        let mut node = 0usize;
        let nodes = &bvh.nodes;
        loop {
            let n = &nodes[node];
            if boxes.hits(n, t_max) {
                if n.count > 0 {
                    let start = n.offset as usize;
                    for i in start..start + n.count as usize {
                        let hit = match prims[i] {
                            Prim::Tri([p0, p1, p2]) => {
                                tri_ray.intersect(p0, p1, p2, t_max).filter(|&(t, b1, b2)| {
                                    shapes.alpha_passes(self.refs[i], ray, t, b1, b2)
                                })
                            }
                            Prim::Analytic(s) => {
                                analytic_hit(shapes, s, ray, t_max).map(|t| (t, 0.0, 0.0))
                            }
                        };
                        if let Some((t, b1, b2)) = hit {
                            if ANY {
                                return Some(Hit {
                                    t,
                                    shape: self.refs[i],
                                    b1,
                                    b2,
                                    prim: i as u32,
                                });
                            }
                            t_max = t;
                            best = Some((i, b1, b2));
                        }
                    }
                } else {
                    // Visit the near child first.
                    if boxes.neg[n.axis as usize] {
                        stack[sp] = node as u32 + 1;
                        node = n.offset as usize;
                    } else {
                        stack[sp] = n.offset;
                        node += 1;
                    }
                    sp += 1;
                    continue;
                }
            }
            if sp == 0 {
                break;
            }
            sp -= 1;
            node = stack[sp] as usize;
        }
        self.hit(best, t_max)
    }
}

/// What the BVH4's leaf payloads point at.
struct Leaves<'a> {
    tris: &'a [TriangleGroup],
    singles: &'a [ShapeRef],
    mixed: &'a [MixedLeaf],
    shapes: &'a Shapes,
}

impl Leaves<'_> {
    /// The leaf test of one ray's traversal: tests a payload's primitives, lowering
    /// `t_max` to each hit and recording it in `best` as (slot, b1, b2); true ends an
    /// any-hit query.
    #[inline(always)]
    fn tester<'s, const ANY: bool>(
        &'s self,
        tri_ray: &'s WatertightRayGroup,
        ray: &'s Ray,
        best: &'s mut Option<(usize, f32, f32)>,
    ) -> impl FnMut(u32, &mut f32) -> bool + 's {
        #[inline(always)]
        move |payload, t_max| {
            if payload & MIXED == 0 {
                let first = (payload >> GROUP_BITS) as usize;
                let n = (payload & (MAX_GROUPS as u32 - 1)) as usize + 1;
                return test_groups::<ANY>(tri_ray, self.tris, first, n, t_max, best);
            }
            // Single primitives are rare: their leaves take this slower, out-of-line path.
            mixed_leaf::<ANY>(
                tri_ray,
                self.tris,
                self.singles,
                &self.mixed[(payload & !MIXED) as usize],
                self.shapes,
                ray,
                t_max,
                best,
            )
        }
    }
}

/// Tests groups `first .. first + n`, lowering `t_max` to each hit and recording it in
/// `best` as (slot, b1, b2); true ends an any-hit query.
#[inline(always)]
fn test_groups<const ANY: bool>(
    tri_ray: &WatertightRayGroup,
    tris: &[TriangleGroup],
    first: usize,
    n: usize,
    t_max: &mut f32,
    best: &mut Option<(usize, f32, f32)>,
) -> bool {
    for (g, group) in tris[first..first + n].iter().enumerate() {
        if let Some((lane, t, b1, b2)) = tri_ray.intersect::<ANY>(group, *t_max) {
            *t_max = t;
            *best = Some((GROUP_LANES * (first + g) + lane, b1, b2));
            if ANY {
                return true;
            }
        }
    }
    false
}

/// Tests a leaf that holds single primitives (see `test_groups`).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn mixed_leaf<const ANY: bool>(
    tri_ray: &WatertightRayGroup,
    tris: &[TriangleGroup],
    singles: &[ShapeRef],
    m: &MixedLeaf,
    shapes: &Shapes,
    ray: &Ray,
    t_max: &mut f32,
    best: &mut Option<(usize, f32, f32)>,
) -> bool {
    if test_groups::<ANY>(
        tri_ray,
        tris,
        m.first_group as usize,
        m.groups as usize,
        t_max,
        best,
    ) {
        return true;
    }
    let first = m.first_single as usize;
    let mut scalar_ray = None;
    for (j, &r) in singles[first..first + m.singles as usize]
        .iter()
        .enumerate()
    {
        let hit = match r {
            ShapeRef::Analytic(s) => analytic_hit(shapes, s, ray, *t_max).map(|t| (t, 0.0, 0.0)),
            ShapeRef::Triangle { mesh, tri } => {
                let [p0, p1, p2] = shapes.meshes[mesh as usize].vertices(tri as usize);
                scalar_ray
                    .get_or_insert_with(|| WatertightRay::new(ray.o, ray.d))
                    .intersect(p0, p1, p2, *t_max)
                    .filter(|&(t, b1, b2)| shapes.alpha_passes(r, ray, t, b1, b2))
            }
        };
        if let Some((t, b1, b2)) = hit {
            *t_max = t;
            *best = Some((GROUP_LANES * tris.len() + first + j, b1, b2));
            if ANY {
                return true;
            }
        }
    }
    false
}

/// The first hit on analytic shape `s` in (0, t_max) that passes its alpha test. A
/// masked hit lets the ray go on to the shape's farther hit, tested by a hash of the
/// ray from the masked point (pbrt-v4 traces a new ray from there).
#[inline]
fn analytic_hit(shapes: &Shapes, s: u32, ray: &Ray, t_max: f32) -> Option<f32> {
    let shape = &shapes.analytic[s as usize];
    let t = shape.intersect(ray, t_max)?;
    let r = ShapeRef::Analytic(s);
    if shapes.alpha(r).is_none() || shapes.alpha_passes(r, ray, t, 0.0, 0.0) {
        return Some(t);
    }
    let t2 = shape.intersect_after(ray, t, t_max)?;
    let from = Ray {
        o: ray.at(t),
        ..*ray
    };
    shapes
        .alpha_passes(r, &from, t2 - t, 0.0, 0.0)
        .then_some(t2)
}

/// The accelerator's primitive indices: the triangles of each mesh in turn, then the
/// analytic shapes.
struct PrimMap {
    /// The first primitive of each mesh.
    starts: Vec<u32>,
    /// The number of triangles (the first analytic shape's primitive index).
    triangles: u32,
    count: usize,
}

impl PrimMap {
    fn new(shapes: &Shapes) -> Self {
        let mut starts = Vec::with_capacity(shapes.meshes.len());
        let mut triangles = 0usize;
        for mesh in &shapes.meshes {
            starts.push(triangles as u32);
            triangles += mesh.triangle_count();
        }
        let count = triangles + shapes.analytic.len();
        assert!(count <= u32::MAX as usize, "too many primitives");
        Self {
            starts,
            triangles: triangles as u32,
            count,
        }
    }

    #[inline]
    fn is_triangle(&self, p: u32) -> bool {
        p < self.triangles
    }

    /// The shape of primitive `p`.
    #[inline]
    fn shape(&self, p: u32) -> ShapeRef {
        if !self.is_triangle(p) {
            return ShapeRef::Analytic(p - self.triangles);
        }
        // The last mesh that starts at or before `p` (meshes without triangles share
        // their start with the next one).
        let mesh = self.starts.partition_point(|&s| s <= p) - 1;
        ShapeRef::Triangle {
            mesh: mesh as u32,
            tri: p - self.starts[mesh],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Transform;
    use crate::sampling::Pcg32;
    use crate::shape::{Analytic, Cylinder, Disk, Sphere, TriangleMesh};
    use crate::texture::FloatTexture;
    use std::sync::Arc;

    /// The BVH must return the same closest hit as testing every primitive.
    #[test]
    fn matches_brute_force() {
        let mut r = Pcg32::new(9, 9);
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for t in 0..500u32 {
            let c = Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 4.0 - 2.0;
            for _ in 0..3 {
                p.push(c + Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 0.4 - 0.2);
            }
            idx.extend([3 * t, 3 * t + 1, 3 * t + 2]);
        }
        let mut shapes = Shapes::default();
        shapes.meshes.push(TriangleMesh::new(
            &Transform::IDENTITY,
            idx,
            p,
            vec![],
            vec![],
            false,
        ));
        shapes.analytic.push(Analytic::Sphere(Sphere::new(
            Transform::translate(Vec3::new(0.5, 0.5, 0.5)),
            0.3,
            false,
        )));
        let accel = Accel::build(&shapes);
        for _ in 0..2000 {
            let o = Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 8.0 - 4.0;
            let d = (Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 2.0 - 1.0).normalize();
            let ray = Ray::new(o, d);
            let got = accel.intersect(&shapes, &ray, f32::INFINITY).map(|h| h.t);
            let tri_ray = WatertightRay::new(o, d);
            let mut want: Option<f32> = None;
            for t in 0..500 {
                let [a, b, c] = shapes.meshes[0].vertices(t);
                if let Some((tt, _, _)) = tri_ray.intersect(a, b, c, want.unwrap_or(f32::INFINITY))
                {
                    want = Some(tt);
                }
            }
            if let Some(ts) = shapes.analytic[0].intersect(&ray, want.unwrap_or(f32::INFINITY)) {
                want = Some(ts);
            }
            assert_eq!(got, want);
            assert_eq!(accel.occluded(&shapes, &ray, f32::INFINITY), want.is_some());
        }
    }

    /// The bits of a hit, for comparing hierarchies exactly.
    fn key(h: Option<Hit>) -> Option<(u32, ShapeRef, u32, u32)> {
        h.map(|h| (h.t.to_bits(), h.shape, h.b1.to_bits(), h.b2.to_bits()))
    }

    /// Ray `i` of a random set through the box [-4, 4]^3: every other one unbounded,
    /// the others ending at a random distance up to 6.
    fn random_ray(r: &mut Pcg32, i: usize) -> (Ray, f32) {
        let o = Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 8.0 - 4.0;
        let d = (Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 2.0 - 1.0).normalize();
        let t_max = if i.is_multiple_of(2) {
            f32::INFINITY
        } else {
            6.0 * r.uniform()
        };
        (Ray::new(o, d), t_max)
    }

    fn brute_force(shapes: &Shapes, ray: &Ray, t_max: f32) -> Option<(f32, ShapeRef)> {
        let tri_ray = WatertightRay::new(ray.o, ray.d);
        let mut want: Option<(f32, ShapeRef)> = None;
        for (m, mesh) in shapes.meshes.iter().enumerate() {
            for t in 0..mesh.triangle_count() {
                let [a, b, c] = mesh.vertices(t);
                if let Some((tt, _, _)) = tri_ray.intersect(a, b, c, want.map_or(t_max, |w| w.0)) {
                    want = Some((
                        tt,
                        ShapeRef::Triangle {
                            mesh: m as u32,
                            tri: t as u32,
                        },
                    ));
                }
            }
        }
        for (i, s) in shapes.analytic.iter().enumerate() {
            if let Some(ts) = s.intersect(ray, want.map_or(t_max, |w| w.0)) {
                want = Some((ts, ShapeRef::Analytic(i as u32)));
            }
        }
        want
    }

    /// Random triangles and `analytic` analytic shapes: full and partial spheres, disks
    /// (some annular or cut) and cylinders, randomly turned.
    fn random_scene(r: &mut Pcg32, tris: u32, analytic: usize) -> Shapes {
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for t in 0..tris {
            let c = Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 4.0 - 2.0;
            for _ in 0..3 {
                p.push(c + Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 0.6 - 0.3);
            }
            idx.extend([3 * t, 3 * t + 1, 3 * t + 2]);
        }
        let mut shapes = Shapes::default();
        shapes.meshes.push(TriangleMesh::new(
            &Transform::IDENTITY,
            idx,
            p,
            vec![],
            vec![],
            false,
        ));
        for k in 0..analytic {
            let c = Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 4.0 - 2.0;
            let axis = Vec3::new(r.uniform(), r.uniform(), r.uniform()) - 0.5;
            let turn = Transform::rotate(360.0 * r.uniform(), axis).unwrap();
            let m = Transform::translate(c).compose(&turn);
            let radius = 0.05 + 0.2 * r.uniform();
            let phi_max = 90.0 + 270.0 * r.uniform();
            shapes.analytic.push(match k % 4 {
                0 => Analytic::Sphere(Sphere::new(m, radius, false)),
                1 => Analytic::Sphere(Sphere::partial(
                    m,
                    radius,
                    -radius * r.uniform(),
                    radius * r.uniform(),
                    phi_max,
                    false,
                )),
                2 => Analytic::Disk(Disk::new(
                    m,
                    r.uniform() - 0.5,
                    radius,
                    radius * r.uniform() * 0.5,
                    phi_max,
                    false,
                )),
                _ => Analytic::Cylinder(Cylinder::new(
                    m,
                    radius,
                    -radius * r.uniform(),
                    radius * r.uniform(),
                    phi_max,
                    false,
                )),
            });
        }
        shapes
    }

    /// Both hierarchies return the brute-force closest hit (distance and, barring exact
    /// ties, primitive) and agree on occlusion, for unbounded and bounded rays.
    #[test]
    fn both_kinds_match_brute_force() {
        let mut r = Pcg32::new(4, 2);
        let shapes = random_scene(&mut r, 3000, 40);
        for kind in [AccelKind::Bvh2, AccelKind::Bvh4] {
            let accel = Accel::build_with(&shapes, kind);
            assert_eq!(accel.kind(), kind);
            assert_eq!(accel.primitive_count(), 3040);
            let (mut hits, mut ties) = (0, 0);
            for i in 0..4000 {
                let o = Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 8.0 - 4.0;
                let d = (Vec3::new(r.uniform(), r.uniform(), r.uniform()) * 2.0 - 1.0).normalize();
                let ray = Ray::new(o, d);
                let t_max = if i % 2 == 0 {
                    f32::INFINITY
                } else {
                    4.0 * r.uniform()
                };
                let want = brute_force(&shapes, &ray, t_max);
                let got = accel.intersect(&shapes, &ray, t_max);
                assert_eq!(got.map(|h| h.t), want.map(|w| w.0), "{kind:?} ray {i}");
                if let (Some(g), Some(w)) = (got, want) {
                    hits += 1;
                    if g.shape != w.1 {
                        ties += 1;
                    }
                }
                assert_eq!(
                    accel.occluded(&shapes, &ray, t_max),
                    want.is_some(),
                    "{kind:?} ray {i}"
                );
            }
            assert!(
                hits > 500 && ties == 0,
                "{kind:?}: {hits} hits, {ties} ties"
            );
        }
    }

    /// The BVH4's grouped leaves return bit-identical hits to the binary BVH's scalar
    /// leaves: everything on random rays; on rays aimed exactly at the shared edges and
    /// vertices of a grid (where two triangles can tie), the same distance and
    /// occlusion, and no ray falls through the grid.
    #[test]
    fn grouped_leaves_match_scalar_leaves() {
        let mut r = Pcg32::new(11, 5);
        let mut shapes = random_scene(&mut r, 2000, 10);
        let g = 24u32;
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for j in 0..=g {
            for i in 0..=g {
                p.push(Vec3::new(
                    i as f32 * 0.25 - 3.0,
                    2.5 + 0.1 * ((i * j) % 3) as f32,
                    j as f32 * 0.25 - 3.0,
                ));
            }
        }
        for j in 0..g {
            for i in 0..g {
                let a = j * (g + 1) + i;
                idx.extend([a, a + 1, a + g + 2, a, a + g + 2, a + g + 1]);
            }
        }
        shapes.meshes.push(TriangleMesh::new(
            &Transform::IDENTITY,
            idx,
            p.clone(),
            vec![],
            vec![],
            false,
        ));
        let (a2, a4) = (
            Accel::build_with(&shapes, AccelKind::Bvh2),
            Accel::build_with(&shapes, AccelKind::Bvh4),
        );
        for i in 0..6000 {
            let (ray, t_max) = random_ray(&mut r, i);
            let h4 = a4.intersect(&shapes, &ray, t_max);
            assert_eq!(key(h4), key(a2.intersect(&shapes, &ray, t_max)), "ray {i}");
            if let Some(h) = h4 {
                if let ShapeRef::Triangle { mesh, tri } = h.shape {
                    assert_eq!(
                        a4.triangle_vertices(h.prim),
                        Some(shapes.meshes[mesh as usize].vertices(tri as usize))
                    );
                } else {
                    assert_eq!(a4.triangle_vertices(h.prim), None);
                }
            }
            assert_eq!(
                a4.occluded(&shapes, &ray, t_max),
                a2.occluded(&shapes, &ray, t_max),
                "ray {i}"
            );
        }
        let (mut through, mut differ, mut exact_vs_brute) = (0, 0, [0, 0]);
        for i in 0..6000 {
            // A grid vertex or a point on a grid edge, from above (sometimes straight down).
            // Away from the border, where a slanted ray may pass outside the grid.
            let (a, b) = (r.uniform() * (g - 2) as f32, r.uniform() * (g - 2) as f32);
            let (gi, gj) = (1 + (a as u32).min(g - 3), 1 + (b as u32).min(g - 3));
            let v = |i: u32, j: u32| p[(j * (g + 1) + i) as usize];
            let s = r.uniform();
            let target = match i % 4 {
                0 => v(gi, gj),
                1 => v(gi, gj) + (v(gi + 1, gj) - v(gi, gj)) * s,
                2 => v(gi, gj) + (v(gi, gj + 1) - v(gi, gj)) * s,
                _ => v(gi, gj) + (v(gi + 1, gj + 1) - v(gi, gj)) * s,
            };
            let o = if i % 3 == 0 {
                target + Vec3::new(0.0, 4.0, 0.0)
            } else {
                target + Vec3::new(r.uniform() - 0.5, 3.0 + r.uniform(), r.uniform() - 0.5)
            };
            let ray = Ray::new(o, (target - o).normalize());
            let (h2, h4) = (
                a2.intersect(&shapes, &ray, f32::INFINITY),
                a4.intersect(&shapes, &ray, f32::INFINITY),
            );
            assert_eq!(h4.is_some(), h2.is_some(), "edge ray {i}");
            differ += (h4.map(|h| h.t.to_bits()) != h2.map(|h| h.t.to_bits())) as usize;
            // A ray along an edge may graze the box of one of the two triangles so that it
            // is culled: a hierarchy may keep the other one's hit, an ulp or so farther.
            let want = brute_force(&shapes, &ray, f32::INFINITY).map(|w| w.0);
            assert_eq!(h4.is_some(), want.is_some(), "edge ray {i}");
            if let (Some(a), Some(b), Some(w)) = (h4, h2, want) {
                assert!(
                    (a.t - w).abs() <= 4.0 * f32::EPSILON * w,
                    "edge ray {i}: {} vs {w}",
                    a.t
                );
                exact_vs_brute[0] += (a.t == w) as usize;
                exact_vs_brute[1] += (b.t == w) as usize;
            }
            through += h4.is_none() as usize;
            assert_eq!(
                a4.occluded(&shapes, &ray, f32::INFINITY),
                a2.occluded(&shapes, &ray, f32::INFINITY)
            );
        }
        assert_eq!(through, 0);
        // Both trees are as exact as each other (measured: 33 of 6000 differ, 5973 and
        // 5942 exactly the brute-force distance).
        assert!(
            differ < 120 && exact_vs_brute[0] > 5800 && exact_vs_brute[1] > 5800,
            "{differ} {exact_vs_brute:?}"
        );
    }

    #[test]
    fn degenerate_scenes() {
        let ray = Ray::new(Vec3::new(0.1, 0.2, -5.0), Vec3::Z);
        for kind in [AccelKind::Bvh2, AccelKind::Bvh4] {
            // Empty.
            let empty = Shapes::default();
            let accel = Accel::build_with(&empty, kind);
            assert_eq!(accel.primitive_count(), 0);
            assert!(accel.bounds().is_empty());
            assert!(accel.intersect(&empty, &ray, f32::INFINITY).is_none());
            assert!(!accel.occluded(&empty, &ray, f32::INFINITY));

            // One triangle.
            let tri = vec![
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ];
            let mut one = Shapes::default();
            one.meshes.push(TriangleMesh::new(
                &Transform::IDENTITY,
                vec![0, 1, 2],
                tri.clone(),
                vec![],
                vec![],
                false,
            ));
            let accel = Accel::build_with(&one, kind);
            let h = accel.intersect(&one, &ray, f32::INFINITY).unwrap();
            assert_eq!(h.t, 5.0);
            assert_eq!(h.shape, ShapeRef::Triangle { mesh: 0, tri: 0 });
            assert!(accel.intersect(&one, &ray, 4.0).is_none());
            assert!(accel.occluded(&one, &ray, f32::INFINITY));
            assert!(!accel.occluded(&one, &Ray::new(ray.o, -Vec3::Z), f32::INFINITY));

            // One sphere.
            let mut ball = Shapes::default();
            ball.analytic.push(Analytic::Sphere(Sphere::new(
                Transform::IDENTITY,
                1.0,
                false,
            )));
            let accel = Accel::build_with(&ball, kind);
            assert!(
                (accel.intersect(&ball, &ray, f32::INFINITY).unwrap().t - (5.0 - 0.95f32.sqrt()))
                    .abs()
                    < 1e-5
            );

            // Many copies of one triangle (identical boxes and centroids), at several depths
            // along the ray: the nearest copy wins.
            let mut p = Vec::new();
            let mut idx = Vec::new();
            for k in 0..200u32 {
                let z = (k % 7) as f32;
                p.extend(tri.iter().map(|v| *v + Vec3::new(0.0, 0.0, z)));
                idx.extend([3 * k, 3 * k + 1, 3 * k + 2]);
            }
            let mut same = Shapes::default();
            same.meshes.push(TriangleMesh::new(
                &Transform::IDENTITY,
                idx.clone(),
                p.clone(),
                vec![],
                vec![],
                false,
            ));
            let accel = Accel::build_with(&same, kind);
            assert_eq!(accel.intersect(&same, &ray, f32::INFINITY).unwrap().t, 5.0);
            let back = Ray::new(Vec3::new(0.1, 0.2, 20.0), -Vec3::Z);
            assert_eq!(
                accel.intersect(&same, &back, f32::INFINITY).unwrap().t,
                14.0
            );
            // All at exactly the same place.
            let p0: Vec<Vec3> = (0..200).flat_map(|_| tri.clone()).collect();
            let mut stack = Shapes::default();
            stack.meshes.push(TriangleMesh::new(
                &Transform::IDENTITY,
                idx,
                p0,
                vec![],
                vec![],
                false,
            ));
            let accel = Accel::build_with(&stack, kind);
            assert_eq!(accel.intersect(&stack, &ray, f32::INFINITY).unwrap().t, 5.0);
            assert!(accel.occluded(&stack, &ray, 6.0));
            assert!(!accel.occluded(&stack, &ray, 5.0));
        }
    }

    /// With alpha masks on some meshes and analytic shapes, the BVH4 (which tests the
    /// masked triangles one at a time) and the binary BVH agree bit for bit, closest
    /// and any hit, and both agree with testing every primitive with its alpha test.
    #[test]
    fn alpha_masked_shapes_match_across_hierarchies() {
        let mut r = Pcg32::new(5, 17);
        let mut shapes = random_scene(&mut r, 600, 12);
        let more = random_scene(&mut r, 600, 0);
        shapes.meshes.extend(more.meshes);
        let half = Arc::new(FloatTexture::Constant(0.5));
        shapes.set_alpha(ShapeRef::Triangle { mesh: 1, tri: 0 }, half.clone());
        for i in (0..12).step_by(3) {
            shapes.set_alpha(ShapeRef::Analytic(i), half.clone());
        }
        let (a2, a4) = (
            Accel::build_with(&shapes, AccelKind::Bvh2),
            Accel::build_with(&shapes, AccelKind::Bvh4),
        );
        let mut masked_hits = 0;
        for i in 0..6000 {
            let (ray, t_max) = random_ray(&mut r, i);
            let h4 = a4.intersect(&shapes, &ray, t_max);
            assert_eq!(key(h4), key(a2.intersect(&shapes, &ray, t_max)), "ray {i}");
            let want = brute_force_alpha(&shapes, &ray, t_max);
            assert_eq!(h4.map(|h| (h.t, h.shape)), want, "ray {i}");
            if let Some(h) = h4 {
                if shapes.alpha(h.shape).is_some() {
                    masked_hits += 1;
                }
            }
            let occluded = a4.occluded(&shapes, &ray, t_max);
            assert_eq!(occluded, a2.occluded(&shapes, &ray, t_max), "ray {i}");
            assert_eq!(occluded, want.is_some(), "ray {i}");
        }
        assert!(masked_hits > 100, "{masked_hits}");
    }

    /// `brute_force` with each hit's alpha test, an analytic shape's masked hit going on
    /// to its farther one.
    fn brute_force_alpha(shapes: &Shapes, ray: &Ray, t_max: f32) -> Option<(f32, ShapeRef)> {
        let tri_ray = WatertightRay::new(ray.o, ray.d);
        let mut want: Option<(f32, ShapeRef)> = None;
        for (m, mesh) in shapes.meshes.iter().enumerate() {
            for t in 0..mesh.triangle_count() {
                let s = ShapeRef::Triangle {
                    mesh: m as u32,
                    tri: t as u32,
                };
                let [a, b, c] = mesh.vertices(t);
                if let Some((tt, b1, b2)) = tri_ray.intersect(a, b, c, want.map_or(t_max, |w| w.0))
                {
                    if shapes.alpha_passes(s, ray, tt, b1, b2) {
                        want = Some((tt, s));
                    }
                }
            }
        }
        for i in 0..shapes.analytic.len() {
            if let Some(ts) = analytic_hit(shapes, i as u32, ray, want.map_or(t_max, |w| w.0)) {
                want = Some((ts, ShapeRef::Analytic(i as u32)));
            }
        }
        want
    }

    /// pbrt-v4's stochastic alpha: a triangle of constant alpha 0.4 stops 40 % of the
    /// rays through it (binomial over n = 20000 rays: standard deviation 0.0035; the
    /// bound is 4 of them), alpha 0 none, and the same ray always gets the same answer.
    /// A sphere of alpha 0.5 shows its front half to 50 % of the rays through its centre
    /// and its back half to another 25 % (the masked front's second test is independent
    /// of the first, as pbrt-v4's new ray from the masked point).
    #[test]
    fn constant_alpha_passes_that_fraction_of_rays() {
        let mut shapes = Shapes::default();
        shapes.meshes.push(TriangleMesh::new(
            &Transform::IDENTITY,
            vec![0, 1, 2],
            vec![
                Vec3::new(-10.0, -10.0, 0.0),
                Vec3::new(10.0, -10.0, 0.0),
                Vec3::new(0.0, 10.0, 0.0),
            ],
            vec![],
            vec![],
            false,
        ));
        shapes.analytic.push(Analytic::Sphere(Sphere::new(
            Transform::translate(Vec3::new(0.0, 0.0, 5.0)),
            1.0,
            false,
        )));
        let tri = ShapeRef::Triangle { mesh: 0, tri: 0 };
        let sphere = ShapeRef::Analytic(0);
        shapes.set_alpha(tri, Arc::new(FloatTexture::Constant(0.4)));
        shapes.set_alpha(sphere, Arc::new(FloatTexture::Constant(0.5)));
        let accel = Accel::build(&shapes);
        let mut r = Pcg32::new(3, 3);
        let n = 20000;
        let (mut tri_hits, mut front, mut back) = (0, 0, 0);
        for _ in 0..n {
            let o = Vec3::new(r.uniform() - 0.5, r.uniform() - 0.5, -1.0);
            let ray = Ray::new(o, Vec3::Z);
            let h = accel.intersect(&shapes, &ray, 2.0);
            assert_eq!(h.is_some(), accel.occluded(&shapes, &ray, 2.0));
            let again = accel.intersect(&shapes, &ray, 2.0);
            assert_eq!(h.map(|h| h.t), again.map(|h| h.t));
            tri_hits += h.is_some() as u32;
            let ray = Ray::new(o + Vec3::new(0.0, 0.0, 2.0), Vec3::Z);
            match accel.intersect(&shapes, &ray, f32::INFINITY) {
                Some(h) if h.t < 4.0 => front += 1,
                Some(_) => back += 1,
                None => {}
            }
        }
        let frac = |k: u32| k as f64 / n as f64;
        assert!((frac(tri_hits) - 0.4).abs() < 0.014, "{}", frac(tri_hits));
        // Binomial standard deviations: 0.0035 for 0.5 and 0.0031 for 0.25.
        assert!((frac(front) - 0.5).abs() < 0.014, "{}", frac(front));
        assert!((frac(back) - 0.25).abs() < 0.0124, "{}", frac(back));
        shapes.set_alpha(tri, Arc::new(FloatTexture::Constant(0.0)));
        let accel = Accel::build(&shapes);
        let ray = Ray::new(Vec3::new(0.1, 0.2, -1.0), Vec3::Z);
        assert!(accel.intersect(&shapes, &ray, 2.0).is_none());
        assert!(!accel.occluded(&shapes, &ray, 2.0));
    }
}
