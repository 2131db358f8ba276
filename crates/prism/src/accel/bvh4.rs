//! A 4-wide BVH collapsed from the binary SAH BVH of [`super::bvh`], after Wald, Benthin
//! and Boulos 2008 ("Getting Rid of Packets: Efficient SIMD Single-Ray Traversal using
//! Multi-branching BVHs") and Dammertz et al. 2008 ("Shallow Bounding Volume Hierarchies
//! for Fast SIMD Ray Tracing of Incoherent Rays"), as Embree's BVH4 does it.
//!
//! Construction: every binary interior node becomes a 4-wide node by repeatedly
//! replacing its interior child of largest surface area with that child's two children,
//! until it has four children or only leaves are left; the binary leaves stay leaves,
//! so the primitive order of the binary BVH carries over. What a leaf slot holds is
//! up to the caller: a 31-bit payload made from the leaf's primitive range
//! ([`Bvh4::from_binary_with`]); `Accel` points it at its groups of eight triangles.
//!
//! Layout: a node keeps its four child boxes in structure-of-arrays form
//! (`bounds[axis][min/max][lane]`) so one ray is tested against all four with 4-lane
//! arithmetic (glam's `Vec4`, SSE2 on x86-64). Unused lanes hold an inverted box
//! (min = +inf, max = -inf), which the sign-selected slab test below always misses.
//! Nodes are 64-byte aligned and laid out depth first.
//!
//! Traversal: the ray's direction signs pick each axis's near and far planes once per
//! ray (Williams et al. 2005); the hit children are visited nearest first by their entry
//! distance, and the distance stays on the stack so entries beyond the current closest
//! hit are dropped when popped. The any-hit mode skips the ordering.

use super::bvh::{Bvh, Node};
use crate::geometry::Bounds3;
use glam::{BVec4A, Vec3, Vec4};

/// Marks a child slot as a leaf: `LEAF | payload`, the payload (31 bits) being chosen
/// by whoever builds the tree (by default `first << COUNT_BITS | count`).
pub const LEAF: u32 = 1 << 31;
const COUNT_BITS: u32 = 5;
/// Largest primitive index the default leaf encoding can address.
pub const MAX_PRIMS: usize = 1 << (31 - COUNT_BITS);
/// Entries of the traversal stack kept on the call stack; a hierarchy that may need more
/// (see `Bvh4::stack_need`) traverses with a heap-allocated one.
pub const STACK: usize = 64;

/// Four child boxes, structure of arrays, and their child slots.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Node4 {
    /// `bounds[axis][0]` are the four minima along `axis`, `bounds[axis][1]` the maxima.
    pub bounds: [[[f32; 4]; 2]; 3],
    /// An interior child's node index, or `LEAF | payload`.
    pub child: [u32; 4],
}

impl Node4 {
    const EMPTY: Self = Self {
        bounds: [[[f32::INFINITY; 4], [f32::NEG_INFINITY; 4]]; 3],
        child: [LEAF; 4],
    };

    fn set_lane(&mut self, lane: usize, n: &Node, child: u32) {
        for a in 0..3 {
            self.bounds[a][0][lane] = n.min[a];
            self.bounds[a][1][lane] = n.max[a];
        }
        self.child[lane] = child;
    }
}

/// The 4-wide hierarchy and the order in which it stores primitive indices.
#[derive(Clone, Debug, Default)]
pub struct Bvh4 {
    pub nodes: Vec<Node4>,
    /// `order[i]` is the caller's index of the i-th primitive in leaf order.
    pub order: Vec<u32>,
    bounds: Bounds3,
    /// The most stack entries a traversal can hold: over root-to-leaf paths, the
    /// largest sum of each node's child count less one, plus one.
    stack_need: usize,
}

/// The default leaf payload: the leaf's primitive range.
#[inline]
fn range_payload(first: u32, count: u32) -> u32 {
    assert!(
        (first as usize) < MAX_PRIMS && count < 1 << COUNT_BITS,
        "leaf out of range of the default encoding"
    );
    (first << COUNT_BITS) | count
}

#[inline]
fn area(n: &Node) -> f32 {
    let d = Vec3::from(n.max) - Vec3::from(n.min);
    d.x * d.y + d.y * d.z + d.z * d.x
}

impl Bvh4 {
    /// Builds the binary SAH BVH over the boxes and collapses it.
    pub fn build(bounds: &[Bounds3]) -> Self {
        Self::from_binary(Bvh::build(bounds))
    }

    /// Collapses a binary BVH into a 4-wide one whose leaf payloads are the leaves'
    /// primitive ranges (decoded by [`Bvh4::leaf_range`]).
    pub fn from_binary(bvh: Bvh) -> Self {
        Self::from_binary_with(bvh, range_payload)
    }

    /// The primitive range `(first, count)` of a payload made by [`Bvh4::from_binary`].
    #[inline]
    pub fn leaf_range(payload: u32) -> (usize, usize) {
        (
            (payload >> COUNT_BITS) as usize,
            (payload & ((1 << COUNT_BITS) - 1)) as usize,
        )
    }

    /// Collapses a binary BVH into a 4-wide one; `payload(first, count)` is called once
    /// per leaf, depth first, and returns the 31-bit payload the traversal hands back.
    pub fn from_binary_with(bvh: Bvh, payload: impl FnMut(u32, u32) -> u32) -> Self {
        let Bvh { nodes, order } = bvh;
        Self {
            order,
            ..Self::collapse_with(&nodes, payload)
        }
    }

    /// [`Bvh4::from_binary_with`] from the binary nodes alone, for a caller that keeps
    /// the primitive order itself (the result's `order` is empty).
    pub fn collapse_with(bin: &[Node], mut payload: impl FnMut(u32, u32) -> u32) -> Self {
        let mut leaf_code = |n: &Node| {
            let p = payload(n.offset, n.count as u32);
            assert!(p & LEAF == 0, "leaf payload wider than 31 bits");
            LEAF | p
        };
        let mut nodes = Vec::with_capacity(bin.len() / 2 + 1);
        let root = &bin[0];
        // An empty binary BVH is its root alone, marked interior (it has no children).
        if root.count == 0 && bin.len() == 1 {
            nodes.push(Node4::EMPTY);
            return Self {
                nodes,
                order: vec![],
                bounds: Bounds3::EMPTY,
                stack_need: 0,
            };
        }
        let bounds = Bounds3 {
            min: Vec3::from(root.min),
            max: Vec3::from(root.max),
        };
        let mut stack_need = 0;
        if root.count > 0 {
            let mut n = Node4::EMPTY;
            n.set_lane(0, root, leaf_code(root));
            nodes.push(n);
        } else {
            stack_need = collapse(bin, 0, &mut nodes, &mut leaf_code).1;
        }
        Self {
            nodes,
            order: vec![],
            bounds,
            stack_need,
        }
    }

    pub fn bounds(&self) -> Bounds3 {
        self.bounds
    }

    /// Bytes held by the nodes and the primitive order.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(&self.nodes[..]) + std::mem::size_of_val(&self.order[..])
    }

    pub fn stack_need(&self) -> usize {
        self.stack_need
    }

    /// Visits the leaves the ray `o + t d`, t in [0, t_max], may hit: `leaf(payload,
    /// &mut t_max)` tests the leaf's primitives, lowers `t_max` to a hit it finds and
    /// returns true to end the traversal (an any-hit query). With `ANY` false the leaves
    /// come nearest box first and subtrees beyond `t_max` are skipped.
    #[inline(always)]
    pub fn traverse<const ANY: bool>(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: &mut f32,
        mut leaf: impl FnMut(u32, &mut f32) -> bool,
    ) {
        // The stack is zeroed per ray, which costs as much as a few node tests on a small
        // scene, so it is sized to the hierarchy (a closest-hit push writes three slots,
        // whatever it keeps). The slice is chosen first, so the walk is compiled once.
        let need = self.stack_need + 2;
        let (mut s16, mut s40, mut s64, mut heap);
        let stack: &mut [(u32, f32)] = if need <= 16 {
            s16 = [(0, 0.0); 16];
            &mut s16
        } else if need <= 40 {
            s40 = [(0, 0.0); 40];
            &mut s40
        } else if need <= STACK {
            s64 = [(0, 0.0); STACK];
            &mut s64
        } else {
            heap = vec![(0, 0.0); need];
            &mut heap
        };
        let mut walk = Walk::new(o, d, stack);
        while walk.step::<ANY>(&self.nodes, t_max, &mut leaf) {}
    }
}

/// One ray's walk through the hierarchy, a node or a leaf per [`Walk::step`].
struct Walk<'s> {
    ray: RayBox4,
    stack: &'s mut [(u32, f32)],
    sp: usize,
    /// The node or leaf the next step visits.
    cur: u32,
}

impl<'s> Walk<'s> {
    #[inline(always)]
    fn new(o: Vec3, d: Vec3, stack: &'s mut [(u32, f32)]) -> Self {
        Self {
            ray: RayBox4::new(o, d),
            stack,
            sp: 0,
            cur: 0,
        }
    }

    /// Visits the current node (pushing its hit children but the nearest, which comes
    /// next) or tests the current leaf; false once the walk is over.
    #[inline(always)]
    fn step<const ANY: bool>(
        &mut self,
        nodes: &[Node4],
        t_max: &mut f32,
        leaf: &mut impl FnMut(u32, &mut f32) -> bool,
    ) -> bool {
        let stack = &mut *self.stack;
        let cur = self.cur;
        if cur & LEAF == 0 {
            let n = &nodes[cur as usize];
            let (hit, tnear) = self.ray.hit(n, *t_max);
            let mask = hit.bitmask();
            if mask != 0 {
                if mask & (mask - 1) == 0 {
                    self.cur = n.child[mask.trailing_zeros() as usize & 3];
                    return true;
                }
                if ANY {
                    // Any hit ends the query, so the order is free: the hit lanes in
                    // turn, without sorting (the distances are not needed).
                    let mut rest = mask & (mask - 1);
                    self.cur = n.child[mask.trailing_zeros() as usize & 3];
                    while rest != 0 {
                        stack[self.sp].0 = n.child[rest.trailing_zeros() as usize & 3];
                        self.sp += 1;
                        rest &= rest - 1;
                    }
                    return true;
                }
                // Sort keys of entry distance (t >= 0, so its bits order like it) with
                // the lane in the two low bits; missed lanes sort last as +inf.
                let t = Vec4::select(hit, tnear, Vec4::INFINITY).to_array();
                let mut k = [0u32; 4];
                for i in 0..4 {
                    k[i] = (t[i].to_bits() & !3) | i as u32;
                }
                let cx = |k: &mut [u32; 4], a: usize, b: usize| {
                    let (lo, hi) = (k[a].min(k[b]), k[a].max(k[b]));
                    k[a] = lo;
                    k[b] = hi;
                };
                // A sorting network for four keys.
                cx(&mut k, 0, 1);
                cx(&mut k, 2, 3);
                cx(&mut k, 0, 2);
                cx(&mut k, 1, 3);
                cx(&mut k, 1, 2);
                // Push the hit children but the nearest, farthest first, without
                // branches: three slots are written, `hits - 1` kept. The stored
                // distance is rounded down, so the culling stays conservative.
                let hits = mask.count_ones() as usize;
                let entry = |key: u32| (n.child[(key & 3) as usize], f32::from_bits(key & !3));
                let sp = self.sp;
                stack[sp] = entry(k[(hits - 1) & 3]);
                stack[sp + 1] = entry(k[hits.wrapping_sub(2) & 3]);
                stack[sp + 2] = entry(k[hits.wrapping_sub(3) & 3]);
                self.sp = sp + hits - 1;
                self.cur = n.child[(k[0] & 3) as usize];
                return true;
            }
        } else if leaf(cur & !LEAF, t_max) {
            return false;
        }
        // Pop the next entry that can still hold a closer hit.
        loop {
            if self.sp == 0 {
                return false;
            }
            self.sp -= 1;
            if ANY || stack[self.sp].1 <= *t_max {
                self.cur = stack[self.sp].0;
                return true;
            }
        }
    }
}

/// Collapses the binary subtree at interior node `i`; returns its BVH4 node index and
/// the stack entries its traversal may need.
fn collapse(
    bin: &[Node],
    i: usize,
    out: &mut Vec<Node4>,
    leaf_code: &mut impl FnMut(&Node) -> u32,
) -> (u32, usize) {
    let mut kids = [i + 1, bin[i].offset as usize, 0, 0];
    let mut n = 2;
    while n < 4 {
        // Open the interior child of largest surface area.
        let mut best = None;
        let mut best_area = f32::NEG_INFINITY;
        for (k, &c) in kids[..n].iter().enumerate() {
            let c = &bin[c];
            if c.count == 0 && area(c) > best_area {
                best_area = area(c);
                best = Some(k);
            }
        }
        let Some(k) = best else { break };
        let c = kids[k];
        kids[k] = c + 1;
        kids[n] = bin[c].offset as usize;
        n += 1;
    }
    let index = out.len();
    out.push(Node4::EMPTY);
    let mut node = Node4::EMPTY;
    // All hit children are pushed before the nearest is popped again.
    let mut below = 1;
    for (lane, &c) in kids[..n].iter().enumerate() {
        let cn = &bin[c];
        let code = if cn.count > 0 {
            leaf_code(cn)
        } else {
            let (code, need) = collapse(bin, c, out, leaf_code);
            below = below.max(need);
            code
        };
        node.set_lane(lane, cn, code);
    }
    out[index] = node;
    (index as u32, n - 1 + below)
}

/// Per-ray constants of the 4-box slab test.
#[derive(Clone, Copy, Debug)]
struct RayBox4 {
    o: [Vec4; 3],
    inv_d: [Vec4; 3],
    /// Per axis: the direction is negative, so the near plane is the box's maximum.
    neg: [bool; 3],
}

impl RayBox4 {
    #[inline(always)]
    fn new(o: Vec3, d: Vec3) -> Self {
        let inv = Vec3::ONE / d;
        Self {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            inv_d: [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)],
            neg: [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0],
        }
    }

    /// The lanes whose box the ray enters before `t_max`, and the entry distances.
    #[inline(always)]
    fn hit(&self, n: &Node4, t_max: f32) -> (BVec4A, Vec4) {
        let slab = |a: usize| {
            let b = &n.bounds[a];
            let near = Vec4::from_array(b[self.neg[a] as usize]);
            let far = Vec4::from_array(b[!self.neg[a] as usize]);
            (
                (near - self.o[a]) * self.inv_d[a],
                (far - self.o[a]) * self.inv_d[a],
            )
        };
        let (nx, fx) = slab(0);
        let (ny, fy) = slab(1);
        let (nz, fz) = slab(2);
        let tnear = nx.max(ny).max(nz.max(Vec4::ZERO));
        // The 1 + 2 gamma(3) factor of pbrt-v4 keeps the far bound conservative.
        let tfar = (fx.min(fy).min(fz) * 1.000_000_4).min(Vec4::splat(t_max));
        (tnear.cmple(tfar), tnear)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::bvh::tests::random_boxes;

    /// Every primitive sits in exactly one leaf, inside every box on its path.
    fn check(bvh: &Bvh4, boxes: &[Bounds3]) {
        let mut seen = vec![0; boxes.len()];
        fn walk(bvh: &Bvh4, boxes: &[Bounds3], node: usize, outer: Bounds3, seen: &mut [i32]) {
            let n = &bvh.nodes[node];
            for lane in 0..4 {
                let min = Vec3::new(
                    n.bounds[0][0][lane],
                    n.bounds[1][0][lane],
                    n.bounds[2][0][lane],
                );
                let max = Vec3::new(
                    n.bounds[0][1][lane],
                    n.bounds[1][1][lane],
                    n.bounds[2][1][lane],
                );
                if min.x > max.x {
                    continue;
                }
                let b = Bounds3 { min, max };
                assert_eq!(outer.union(b), outer);
                let c = n.child[lane];
                if c & LEAF != 0 {
                    let (first, count) = Bvh4::leaf_range(c & !LEAF);
                    assert!(count > 0);
                    for k in first..first + count {
                        let p = bvh.order[k] as usize;
                        seen[p] += 1;
                        assert_eq!(b.union(boxes[p]), b);
                    }
                } else {
                    assert!(c as usize > node);
                    walk(bvh, boxes, c as usize, b, seen);
                }
            }
        }
        walk(bvh, boxes, 0, bvh.bounds(), &mut seen);
        assert!(seen.iter().all(|&s| s == 1));
    }

    #[test]
    fn collapse_keeps_every_primitive_once() {
        for n in [1, 2, 3, 5, 17, 1000] {
            let boxes = random_boxes(n, n as u64);
            let bvh = Bvh4::build(&boxes);
            check(&bvh, &boxes);
        }
    }

    #[test]
    fn collapse_is_shallower_and_fills_nodes() {
        let boxes = random_boxes(4000, 7);
        let bin = Bvh::build(&boxes);
        let bvh = Bvh4::from_binary(bin.clone());
        let interior2 = bin.nodes.iter().filter(|n| n.count == 0).count();
        // A full collapse makes one 4-wide node per three binary interior nodes.
        assert!(
            bvh.nodes.len() * 2 < interior2,
            "{} vs {}",
            bvh.nodes.len(),
            interior2
        );
    }

    #[test]
    fn empty_and_identical_boxes() {
        let bvh = Bvh4::build(&[]);
        assert_eq!(bvh.nodes.len(), 1);
        let mut visited = 0;
        bvh.traverse::<false>(Vec3::ZERO, Vec3::X, &mut f32::INFINITY.clone(), |_, _| {
            visited += 1;
            false
        });
        assert_eq!(visited, 0);

        let b = Bounds3 {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        };
        let boxes = vec![b; 100];
        let bvh = Bvh4::build(&boxes);
        check(&bvh, &boxes);
        // A ray through the box reaches every primitive.
        let mut count = 0;
        bvh.traverse::<false>(
            Vec3::new(0.5, 0.5, -1.0),
            Vec3::Z,
            &mut f32::INFINITY.clone(),
            |p, _| {
                count += Bvh4::leaf_range(p).1;
                false
            },
        );
        assert_eq!(count, 100);
    }

    /// A degenerate (chain-shaped) binary tree deeper than the fixed stack still
    /// traverses completely, with the heap stack.
    #[test]
    fn deep_chain_uses_a_heap_stack() {
        let m = 200u32;
        let node = |count: u16, offset: u32| Node {
            min: [0.0; 3],
            offset,
            max: [1.0; 3],
            count,
            axis: 0,
        };
        let mut nodes = Vec::new();
        for j in 0..m {
            nodes.push(node(0, 2 * j + 2));
            nodes.push(node(1, j));
        }
        nodes.push(node(1, m));
        let bvh = Bvh4::from_binary(Bvh {
            nodes,
            order: (0..=m).collect(),
        });
        assert!(bvh.stack_need() > STACK, "{}", bvh.stack_need());
        for any in [false, true] {
            let mut seen = vec![false; m as usize + 1];
            let mut visit = |p: u32, _: &mut f32| {
                let (first, count) = Bvh4::leaf_range(p);
                for s in &mut seen[first..first + count] {
                    *s = true;
                }
                false
            };
            let (o, d, mut t) = (Vec3::new(0.5, 0.5, -1.0), Vec3::Z, f32::INFINITY);
            if any {
                bvh.traverse::<true>(o, d, &mut t, &mut visit);
            } else {
                bvh.traverse::<false>(o, d, &mut t, &mut visit);
            }
            assert!(seen.iter().all(|&s| s));
        }
    }

    #[test]
    fn empty_lanes_are_never_hit() {
        // Axis-parallel directions (infinite inverse components) included.
        let ray_dirs = [
            Vec3::X,
            -Vec3::Y,
            Vec3::Z,
            Vec3::new(1.0, -2.0, 0.5),
            Vec3::new(-0.0, 0.0, -1.0),
        ];
        for d in ray_dirs {
            let r = RayBox4::new(Vec3::new(0.3, -0.2, 0.1), d);
            assert_eq!(r.hit(&Node4::EMPTY, f32::INFINITY).0.bitmask(), 0, "{d}");
        }
    }
}
