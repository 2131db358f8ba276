//! The photons' spatial index: a balanced binary tree of bounding boxes, built by
//! median splits of the items' centres on the longest axis (the photon kd-tree's split
//! rule, Jensen 2001, kept as boxes so that one tree answers every query the photon
//! estimates ask). Over points (`PhotonTree`):
//!
//! - a ball (`for_each_in_ball`): the photons within a radius of a surface gather point;
//! - a capsule (`for_each_near_segment`): the photons within a radius of a camera ray's
//!   stretch of medium, each with its distance along the ray (the beam radiance
//!   estimate's query).
//!
//! Over pieces of photon beams (`BeamTree`, items with boxes of their own):
//! `for_each_box_near_segment`, the pieces whose box, grown by a radius, a camera ray's
//! stretch of medium crosses (the photon-beam estimate's query, `beams.rs`).
//!
//! The tree is implicit: node `k` has children `2k + 1` and `2k + 2`, every leaf is at
//! the same level, and a node's photons are the range its parent's range splits into
//! halves, so nodes store only their boxes. Leaves hold at most `LEAF` photons. The
//! build partitions the two halves of each node in parallel (rayon); it is
//! deterministic, so the photons' order, and every sum over them, is the same for any
//! thread count.

use super::beams::BeamPiece;
use super::Photon;
use glam::Vec3;

/// What a tree holds: an item with a box and a centre to split by.
pub trait Bounded: Copy + Send + Sync {
    /// The item's bounding box [min, max].
    fn bounds(&self) -> [Vec3; 2];
    fn centre(&self) -> Vec3;
}

impl Bounded for Photon {
    #[inline]
    fn bounds(&self) -> [Vec3; 2] {
        [self.p, self.p]
    }
    #[inline]
    fn centre(&self) -> Vec3 {
        self.p
    }
}

/// The photon map: a tree over photons (points).
pub type PhotonTree = BoxTree<Photon>;

/// The photon-beam map: a tree over pieces of beams.
pub type BeamTree = BoxTree<BeamPiece>;

/// Most photons in a leaf.
const LEAF: usize = 8;

/// Ranges below this many photons are partitioned on one thread.
const PARALLEL_MIN: usize = 1 << 14;

/// A tree of boxes over items (see the module documentation).
#[derive(Clone, Debug, Default)]
pub struct BoxTree<T> {
    photons: Vec<T>,
    /// Per node, the box of its photons (empty boxes have min > max).
    bounds: Vec<[Vec3; 2]>,
    /// The leaves' level (0 for a single leaf).
    levels: u32,
}

impl<T: Bounded> BoxTree<T> {
    /// The tree over `photons`.
    pub fn build(photons: Vec<T>) -> Self {
        let n = photons.len();
        let mut levels = 0u32;
        while n.div_ceil(1 << levels) > LEAF {
            levels += 1;
        }
        // The median splits move (position, index) pairs, a fifth of a photon's bytes,
        // and the photons once at the end (the build took 1.7x as long moving photons).
        let mut keys: Vec<(Vec3, u32)> = {
            use rayon::prelude::*;
            photons
                .par_iter()
                .enumerate()
                .map(|(i, ph)| (ph.centre(), i as u32))
                .collect()
        };
        partition(&mut keys, levels);
        let photons: Vec<T> = {
            use rayon::prelude::*;
            keys.par_iter().map(|&(_, i)| photons[i as usize]).collect()
        };
        let nodes = (1usize << (levels + 1)) - 1;
        let empty = [Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)];
        let mut bounds = vec![empty; nodes];
        // Leaves from their ranges, then the inner nodes bottom-up.
        let first_leaf = (1usize << levels) - 1;
        let mut ranges = vec![(0usize, n)];
        for _ in 0..levels {
            ranges = ranges
                .iter()
                .flat_map(|&(lo, hi)| {
                    let mid = lo + (hi - lo) / 2;
                    [(lo, mid), (mid, hi)]
                })
                .collect();
        }
        for (k, &(lo, hi)) in ranges.iter().enumerate() {
            let b = &mut bounds[first_leaf + k];
            for ph in &photons[lo..hi] {
                let [lo, hi] = ph.bounds();
                b[0] = b[0].min(lo);
                b[1] = b[1].max(hi);
            }
        }
        for k in (0..first_leaf).rev() {
            let (l, r) = (bounds[2 * k + 1], bounds[2 * k + 2]);
            bounds[k] = [l[0].min(r[0]), l[1].max(r[1])];
        }
        Self {
            photons,
            bounds,
            levels,
        }
    }

    pub fn len(&self) -> usize {
        self.photons.len()
    }

    pub fn is_empty(&self) -> bool {
        self.photons.is_empty()
    }

    /// Bytes held (photons and boxes).
    pub fn memory(&self) -> usize {
        self.photons.capacity() * std::mem::size_of::<T>()
            + self.bounds.capacity() * std::mem::size_of::<[Vec3; 2]>()
    }

    /// Depth-first over the nodes whose box passes `enter`, calling `leaf` on their
    /// items.
    #[inline]
    fn walk(&self, enter: impl Fn(&[Vec3; 2]) -> bool, mut leaf: impl FnMut(&T)) {
        if self.photons.is_empty() {
            return;
        }
        let mut stack = [(0usize, 0usize, 0usize, 0u32); 64];
        stack[0] = (0, 0, self.photons.len(), 0);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (k, lo, hi, level) = stack[top];
            if lo == hi || !enter(&self.bounds[k]) {
                continue;
            }
            if level == self.levels {
                for ph in &self.photons[lo..hi] {
                    leaf(ph);
                }
                continue;
            }
            let mid = lo + (hi - lo) / 2;
            stack[top] = (2 * k + 2, mid, hi, level + 1);
            stack[top + 1] = (2 * k + 1, lo, mid, level + 1);
            top += 2;
        }
    }

    /// Calls `f` with every item whose box, grown by `r`, the segment `o + t d`,
    /// t in [0, t_max], crosses.
    #[inline]
    pub fn for_each_box_near_segment(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        r: f32,
        mut f: impl FnMut(&T),
    ) {
        let inv = d.recip();
        let crosses = |b: &[Vec3; 2]| segment_crosses(o, inv, t_max, r, b);
        self.walk(crosses, |item| {
            if crosses(&item.bounds()) {
                f(item)
            }
        });
    }
}

impl PhotonTree {
    /// Calls `f` with every photon within distance `r` of `p`.
    #[inline]
    pub fn for_each_in_ball(&self, p: Vec3, r: f32, mut f: impl FnMut(&Photon)) {
        let r2 = r * r;
        self.walk(
            |b| {
                let d = (b[0] - p).max(p - b[1]).max(Vec3::ZERO);
                d.length_squared() <= r2
            },
            |ph| {
                if (ph.p - p).length_squared() <= r2 {
                    f(ph);
                }
            },
        );
    }

    /// Calls `f(photon, t)` with every photon within distance `r` of the segment
    /// `o + t d`, t in [0, t_max] (`d` a unit vector), whose projection onto the line
    /// falls inside the segment; `t` is that projection's distance.
    #[inline]
    pub fn for_each_near_segment(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        r: f32,
        mut f: impl FnMut(&Photon, f32),
    ) {
        let inv = d.recip();
        let r2 = r * r;
        self.walk(
            |b| segment_crosses(o, inv, t_max, r, b),
            |ph| {
                let v = ph.p - o;
                let t = v.dot(d);
                if (0.0..=t_max).contains(&t) && (v - d * t).length_squared() <= r2 {
                    f(ph, t);
                }
            },
        );
    }
}

/// Whether the segment `o + t d`, t in [0, t_max] (`inv` = 1 / d), crosses the box `b`
/// grown by `r` (the slab test).
#[inline]
fn segment_crosses(o: Vec3, inv: Vec3, t_max: f32, r: f32, b: &[Vec3; 2]) -> bool {
    let t0 = (b[0] - Vec3::splat(r) - o) * inv;
    let t1 = (b[1] + Vec3::splat(r) - o) * inv;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(t_max);
    near <= far
}

/// Orders the photons' (position, index) pairs so that each node's range holds those
/// below the median of its longest axis in its first half, down `levels` levels.
fn partition(photons: &mut [(Vec3, u32)], levels: u32) {
    if levels == 0 || photons.len() <= 1 {
        return;
    }
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for ph in photons.iter() {
        lo = lo.min(ph.0);
        hi = hi.max(ph.0);
    }
    let e = hi - lo;
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = photons.len() / 2;
    photons.select_nth_unstable_by(mid, |a, b| a.0[axis].total_cmp(&b.0[axis]));
    let (left, right) = photons.split_at_mut(mid);
    if left.len() + right.len() >= PARALLEL_MIN {
        rayon::join(
            || partition(left, levels - 1),
            || partition(right, levels - 1),
        );
    } else {
        partition(left, levels - 1);
        partition(right, levels - 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::rng::SplitMix64;

    fn photons(n: usize, seed: u64) -> Vec<Photon> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|i| {
                let (a, b) = rng.uniform2();
                // A flattened cloud with a dense cluster, so the splits are uneven.
                let c = rng.uniform();
                let p = if i % 5 == 0 {
                    Vec3::new(0.3 + 0.01 * a, 0.2 + 0.01 * b, 0.5 * c)
                } else {
                    Vec3::new(4.0 * a - 2.0, b, 0.1 * c)
                };
                Photon {
                    p,
                    d: Vec3::Z,
                    lambda: [500.0; 4],
                    power: crate::spectrum::SampledSpectrum::splat(i as f32),
                    depth: 0,
                    caustic: false,
                    medium: crate::medium::MediumId::VACUUM,
                    sigma_t: crate::spectrum::SampledSpectrum::ZERO,
                }
            })
            .collect()
    }

    /// Both queries return exactly the photons a brute-force scan does, for trees from
    /// empty to many levels.
    #[test]
    fn queries_match_brute_force() {
        let mut rng = SplitMix64::new(99);
        for n in [0, 1, 7, 8, 9, 100, 5000] {
            let all = photons(n, n as u64 + 1);
            let tree = PhotonTree::build(all.clone());
            assert_eq!(tree.len(), n);
            for _ in 0..50 {
                let (a, b) = rng.uniform2();
                let p = Vec3::new(4.0 * a - 2.0, b, 0.2 * rng.uniform());
                let r = 0.02 + 0.5 * rng.uniform();
                let mut got = Vec::new();
                tree.for_each_in_ball(p, r, |ph| got.push(ph.power[0] as usize));
                got.sort_unstable();
                let mut want: Vec<usize> = all
                    .iter()
                    .filter(|ph| (ph.p - p).length_squared() <= r * r)
                    .map(|ph| ph.power[0] as usize)
                    .collect();
                want.sort_unstable();
                assert_eq!(got, want);

                let d = Vec3::new(
                    rng.uniform() - 0.5,
                    rng.uniform() - 0.5,
                    rng.uniform() - 0.5,
                )
                .normalize();
                let t_max = 3.0 * rng.uniform();
                let mut got = Vec::new();
                tree.for_each_near_segment(p, d, t_max, r, |ph, t| {
                    assert!((t - (ph.p - p).dot(d)).abs() < 1e-6);
                    got.push(ph.power[0] as usize)
                });
                got.sort_unstable();
                let mut want: Vec<usize> = all
                    .iter()
                    .filter(|ph| {
                        let v = ph.p - p;
                        let t = v.dot(d);
                        (0.0..=t_max).contains(&t) && (v - d * t).length_squared() <= r * r
                    })
                    .map(|ph| ph.power[0] as usize)
                    .collect();
                want.sort_unstable();
                assert_eq!(got, want);
            }
        }
    }

    /// The build is deterministic (the parallel partition gives the sequential order).
    #[test]
    fn build_is_deterministic() {
        let all = photons(100_000, 5);
        let a = PhotonTree::build(all.clone());
        let b = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| PhotonTree::build(all));
        assert!(a.photons == b.photons);
    }
}
