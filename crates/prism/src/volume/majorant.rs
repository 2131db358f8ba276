//! Majorant grids and the DDA that walks a ray through them (pbrt-v4 `media.h`,
//! `MajorantGrid` and `DDAMajorantIterator`; the book, 4th ed., section 11.4.3).
//!
//! A majorant grid is a coarse grid (pbrt-v4 uses 16^3) over a medium's bounds whose
//! cells hold an upper bound of the density inside them. Delta tracking then samples
//! tentative collisions with a piecewise-constant majorant along the ray instead of one
//! global maximum, which keeps the null-collision count low in sparse media.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::DensityField;
use crate::geometry::Bounds3;

/// pbrt-v4's majorant grid resolution for grid and NanoVDB media.
pub const DEFAULT_MAJORANT_RES: i32 = 16;

/// Per-cell density bounds over `bounds`, cells indexed x fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct MajorantGrid {
    bounds: Bounds3,
    res: IVec3,
    voxels: Vec<f32>,
}

/// One piece of a ray's majorant: over `t_min..t_max` the density is at most
/// `max_density` (multiply by sigma_t for the majorant coefficient).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MajorantSegment {
    pub t_min: f32,
    pub t_max: f32,
    pub max_density: f32,
}

impl MajorantGrid {
    /// A grid of `res` cells over `bounds` (medium space); `max_over(cell)` gets each
    /// cell's box in medium space and returns an upper bound of the density inside.
    /// Cells are evaluated in parallel.
    pub fn build(bounds: Bounds3, res: IVec3, max_over: impl Fn(Bounds3) -> f32 + Sync) -> Self {
        let res = res.max(IVec3::ONE);
        let n = res.x as usize * res.y as usize * res.z as usize;
        let voxels = (0..n)
            .into_par_iter()
            .map(|i| {
                let x = (i % res.x as usize) as i32;
                let y = ((i / res.x as usize) % res.y as usize) as i32;
                let z = (i / (res.x as usize * res.y as usize)) as i32;
                let u = unit_cell_bounds(res, IVec3::new(x, y, z));
                max_over(lerp_bounds(&bounds, u))
            })
            .collect();
        Self {
            bounds,
            res,
            voxels,
        }
    }

    /// A majorant grid of `field` (whose space is the medium space of `bounds`).
    pub fn from_field(field: &(impl DensityField + ?Sized), bounds: Bounds3, res: IVec3) -> Self {
        Self::build(bounds, res, |b| field.max_density(b))
    }

    /// The medium-space box the grid covers.
    pub fn bounds(&self) -> Bounds3 {
        self.bounds
    }
    /// Cells along x, y and z.
    pub fn resolution(&self) -> IVec3 {
        self.res
    }
    /// The bound stored for cell `(x, y, z)`; `None` outside the grid.
    pub fn lookup(&self, c: IVec3) -> Option<f32> {
        if c.cmplt(IVec3::ZERO).any() || c.cmpge(self.res).any() {
            return None;
        }
        Some(
            self.voxels[(c.z as usize * self.res.y as usize + c.y as usize) * self.res.x as usize
                + c.x as usize],
        )
    }
    /// Cell `c`'s box in the unit cube of the grid.
    pub fn cell_bounds(&self, c: IVec3) -> Bounds3 {
        unit_cell_bounds(self.res, c)
    }
    /// The largest bound of all cells.
    pub fn max(&self) -> f32 {
        self.voxels.iter().copied().fold(0.0, f32::max)
    }

    /// The majorant segments of the ray `o + t d` (medium space) over its overlap with
    /// the grid's bounds within `[0, t_max]`; empty when it misses.
    pub fn ray_segments(&self, o: Vec3, d: Vec3, t_max: f32) -> DdaMajorantIterator<'_> {
        match intersect_bounds(&self.bounds, o, d, t_max) {
            Some((t0, t1)) => DdaMajorantIterator::new(self, o, d, t0, t1),
            None => DdaMajorantIterator::empty(self),
        }
    }
}

fn unit_cell_bounds(res: IVec3, c: IVec3) -> Bounds3 {
    let r = res.as_vec3();
    Bounds3 {
        min: c.as_vec3() / r,
        max: (c + IVec3::ONE).as_vec3() / r,
    }
}

fn lerp_bounds(b: &Bounds3, u: Bounds3) -> Bounds3 {
    let d = b.max - b.min;
    Bounds3 {
        min: b.min + d * u.min,
        max: b.min + d * u.max,
    }
}

/// The parametric range `[t0, t1]` within `[0, t_max]` where `o + t d` is inside `b`,
/// with pbrt-v4's conservative widening of the far slab distance against round-off.
pub fn intersect_bounds(b: &Bounds3, o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, f32)> {
    const GAMMA3: f32 = 3.0 * f32::EPSILON * 0.5 / (1.0 - 3.0 * f32::EPSILON * 0.5);
    let (mut t0, mut t1) = (0.0f32, t_max);
    for a in 0..3 {
        let inv = 1.0 / d[a];
        let mut tn = (b.min[a] - o[a]) * inv;
        let mut tf = (b.max[a] - o[a]) * inv;
        if tn > tf {
            std::mem::swap(&mut tn, &mut tf);
        }
        tf *= 1.0 + 2.0 * GAMMA3;
        // NaN (a zero direction on a slab face) keeps the current interval, as pbrt.
        if tn > t0 {
            t0 = tn;
        }
        if tf < t1 {
            t1 = tf;
        }
        if t0 > t1 {
            return None;
        }
    }
    (t0 <= t1 && t0.is_finite() && t1 >= 0.0).then_some((t0, t1))
}

/// Walks a ray through a [`MajorantGrid`] cell by cell (Amanatides and Woo's DDA),
/// yielding [`MajorantSegment`]s that tile `[t_min, t_max]` in order without gaps.
#[derive(Clone, Debug)]
pub struct DdaMajorantIterator<'a> {
    grid: &'a MajorantGrid,
    t_min: f32,
    t_max: f32,
    next_crossing_t: [f32; 3],
    delta_t: [f32; 3],
    step: [i32; 3],
    voxel_limit: [i32; 3],
    voxel: [i32; 3],
}

impl<'a> DdaMajorantIterator<'a> {
    /// An iterator yielding nothing.
    pub fn empty(grid: &'a MajorantGrid) -> Self {
        Self {
            grid,
            t_min: 1.0,
            t_max: 0.0,
            next_crossing_t: [f32::INFINITY; 3],
            delta_t: [0.0; 3],
            step: [0; 3],
            voxel_limit: [0; 3],
            voxel: [0; 3],
        }
    }

    /// The DDA of ray `o + t d` (medium space) over `[t_min, t_max]`, which the caller
    /// has already clipped to the grid's bounds (see [`intersect_bounds`]).
    pub fn new(grid: &'a MajorantGrid, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Self {
        let mut it = Self::empty(grid);
        if t_min.is_nan() || t_max.is_nan() || t_min >= t_max || !o.is_finite() || !d.is_finite() {
            return it;
        }
        let diag = grid.bounds.max - grid.bounds.min;
        let safe = |x: f32| if x > 0.0 { x } else { 1.0 };
        let diag = Vec3::new(safe(diag.x), safe(diag.y), safe(diag.z));
        let og = (o - grid.bounds.min) / diag;
        let dg = d / diag;
        let pg = og + dg * t_min;
        it.t_min = t_min;
        it.t_max = t_max;
        for a in 0..3 {
            let res = grid.res[a];
            let r = res as f32;
            it.voxel[a] = ((pg[a] * r).clamp(0.0, (res - 1) as f32)) as i32;
            if dg[a] == 0.0 {
                // Never crosses a plane on this axis.
                it.next_crossing_t[a] = f32::INFINITY;
                it.delta_t[a] = f32::INFINITY;
                it.step[a] = 1;
                it.voxel_limit[a] = res;
            } else if dg[a] > 0.0 {
                let next = (it.voxel[a] + 1) as f32 / r;
                it.next_crossing_t[a] = t_min + (next - pg[a]) / dg[a];
                it.delta_t[a] = 1.0 / (dg[a] * r);
                it.step[a] = 1;
                it.voxel_limit[a] = res;
            } else {
                let next = it.voxel[a] as f32 / r;
                it.next_crossing_t[a] = t_min + (next - pg[a]) / dg[a];
                it.delta_t[a] = -1.0 / (dg[a] * r);
                it.step[a] = -1;
                it.voxel_limit[a] = -1;
            }
        }
        it
    }
}

impl Iterator for DdaMajorantIterator<'_> {
    type Item = MajorantSegment;

    fn next(&mut self) -> Option<MajorantSegment> {
        if self.t_min.is_nan() || self.t_max.is_nan() || self.t_min >= self.t_max {
            return None;
        }
        let n = &self.next_crossing_t;
        let axis = if n[0] < n[1] {
            if n[0] < n[2] {
                0
            } else {
                2
            }
        } else if n[1] < n[2] {
            1
        } else {
            2
        };
        let crossing = self.next_crossing_t[axis];
        let max_density = self
            .grid
            .lookup(IVec3::from_array(self.voxel))
            .unwrap_or(0.0);
        let t0 = self.t_min;
        let mut t1 = crossing.min(self.t_max);

        self.voxel[axis] += self.step[axis];
        self.next_crossing_t[axis] += self.delta_t[axis];
        if crossing >= self.t_max || self.voxel[axis] == self.voxel_limit[axis] {
            // Leaving the grid: the last cell takes the round-off remainder, so the
            // segments tile the whole interval.
            t1 = self.t_max;
        }
        self.t_min = t1;
        Some(MajorantSegment {
            t_min: t0,
            t_max: t1,
            max_density,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::grid::SampledGrid;
    use crate::volume::GridDensity;
    use proptest::prelude::*;

    fn unit() -> Bounds3 {
        Bounds3 {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        }
    }

    fn check_tiling(segs: &[MajorantSegment], t0: f32, t1: f32) {
        assert!(!segs.is_empty());
        assert_eq!(segs[0].t_min, t0);
        assert_eq!(segs.last().unwrap().t_max, t1);
        for w in segs.windows(2) {
            assert_eq!(w[0].t_max, w[1].t_min);
        }
        for s in segs {
            assert!(s.t_min <= s.t_max, "{s:?}");
        }
    }

    /// Contiguous segments whose ends match hand-computed ones (the box's far distance
    /// is widened by a few ulps, so these are approximate).
    fn check_tiling_approx(segs: &[MajorantSegment], t0: f32, t1: f32) {
        check_tiling(segs, segs[0].t_min, segs.last().unwrap().t_max);
        assert!(
            (segs[0].t_min - t0).abs() < 1e-5 * (1.0 + t0.abs()),
            "{segs:?}"
        );
        let end = segs.last().unwrap().t_max;
        assert!((end - t1).abs() < 1e-5 * (1.0 + t1.abs()), "{segs:?}");
    }

    /// A grid whose cell (x,y,z) holds x + 10 y + 100 z, to see which cells a ray visits.
    fn labelled(res: i32) -> MajorantGrid {
        MajorantGrid::build(unit(), IVec3::splat(res), |b| {
            let c = (b.centroid() * res as f32).floor();
            c.x + 10.0 * c.y + 100.0 * c.z
        })
    }

    #[test]
    fn axis_aligned_ray_visits_each_cell_once() {
        let g = labelled(4);
        let o = Vec3::new(-1.0, 0.3, 0.6);
        let segs: Vec<_> = g.ray_segments(o, Vec3::X, 10.0).collect();
        check_tiling_approx(&segs, 1.0, 2.0);
        let labels: Vec<f32> = segs.iter().map(|s| s.max_density).collect();
        assert_eq!(labels, vec![210.0, 211.0, 212.0, 213.0]);
        for (i, s) in segs.iter().enumerate() {
            assert!((s.t_min - (1.0 + i as f32 * 0.25)).abs() < 1e-6);
        }
        // Backwards along -z from inside.
        let segs: Vec<_> = g
            .ray_segments(Vec3::new(0.1, 0.1, 0.9), -Vec3::Z, 10.0)
            .collect();
        check_tiling_approx(&segs, 0.0, 0.9);
        let labels: Vec<f32> = segs.iter().map(|s| s.max_density).collect();
        assert_eq!(labels, vec![300.0, 200.0, 100.0, 0.0]);
    }

    #[test]
    fn diagonal_ray_steps_through_the_main_diagonal() {
        let g = labelled(4);
        let d = Vec3::ONE.normalize();
        let o = Vec3::splat(-0.5);
        let segs: Vec<_> = g.ray_segments(o, d, 100.0).collect();
        let len = 3f32.sqrt();
        check_tiling(&segs, segs[0].t_min, segs.last().unwrap().t_max);
        assert!((segs[0].t_min - 0.5 * len).abs() < 1e-5);
        assert!((segs.last().unwrap().t_max - 1.5 * len).abs() < 1e-4);
        // Exact corner crossings may produce zero-length steps, but every cell visited
        // lies on the diagonal or next to it, in increasing order of x + y + z.
        let cells: Vec<f32> = segs
            .iter()
            .filter(|s| s.t_max > s.t_min)
            .map(|s| s.max_density)
            .collect();
        assert!(cells.contains(&0.0) && cells.contains(&333.0));
        let sum = |v: f32| (v % 10.0) + ((v / 10.0).floor() % 10.0) + (v / 100.0).floor();
        for w in cells.windows(2) {
            assert!(sum(w[0]) <= sum(w[1]));
        }
    }

    #[test]
    fn rays_that_miss_or_stop_short() {
        let g = labelled(4);
        assert_eq!(
            g.ray_segments(Vec3::new(2.0, 2.0, 2.0), Vec3::X, 10.0)
                .count(),
            0
        );
        assert_eq!(
            g.ray_segments(Vec3::new(-1.0, 0.5, 0.5), Vec3::X, 0.5)
                .count(),
            0
        );
        // Stops inside the second cell.
        let segs: Vec<_> = g
            .ray_segments(Vec3::new(0.0, 0.5, 0.5), Vec3::X, 0.3)
            .collect();
        check_tiling_approx(&segs, 0.0, 0.3);
        assert_eq!(segs.len(), 2);
        // A ray with zero direction components along two axes.
        let segs: Vec<_> = g
            .ray_segments(Vec3::new(0.5, 0.5, -3.0), Vec3::new(0.0, 0.0, 2.0), 9.0)
            .collect();
        check_tiling_approx(&segs, 1.5, 2.0);
        assert_eq!(segs.len(), 4);
    }

    #[test]
    fn from_field_scales_to_the_medium_bounds() {
        let mut v = vec![0.0f32; 4 * 4 * 4];
        v[0] = 3.0;
        let grid = SampledGrid::new(v, 4, 4, 4).unwrap();
        let b = Bounds3 {
            min: Vec3::splat(-2.0),
            max: Vec3::splat(2.0),
        };
        let field = GridDensity { grid, bounds: b };
        let m = MajorantGrid::from_field(&field, b, IVec3::splat(4));
        assert_eq!(m.lookup(IVec3::ZERO), Some(3.0));
        assert_eq!(m.lookup(IVec3::new(1, 0, 0)), Some(3.0)); // the footprint reaches it
        assert_eq!(m.lookup(IVec3::new(2, 0, 0)), Some(0.0));
        assert_eq!(m.lookup(IVec3::new(4, 0, 0)), None);
        assert_eq!(m.max(), 3.0);
    }

    fn random_field(seed: u64, n: i32) -> SampledGrid<f32> {
        // A small LCG keeps the fixture deterministic without another dependency.
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let v = (0..n * n * n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (s >> 40) as f32 / (1u64 << 24) as f32;
                // Sparse: most voxels empty, some dense.
                if u < 0.6 {
                    0.0
                } else {
                    u * 10.0
                }
            })
            .collect();
        SampledGrid::new(v, n as i64, n as i64, n as i64).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        #[test]
        fn segments_tile_and_bound_the_density(
            seed in 0u64..1000,
            res in 1i32..17,
            o in prop::array::uniform3(-1.5f32..2.5),
            d in prop::array::uniform3(-1.0f32..1.0),
            t_max in 0.1f32..10.0,
        ) {
            let d = Vec3::from_array(d);
            prop_assume!(d.length() > 1e-3);
            let o = Vec3::from_array(o);
            let b = Bounds3 { min: Vec3::new(-0.5, 0.0, 0.25), max: Vec3::new(1.5, 1.0, 2.0) };
            let field = GridDensity { grid: random_field(seed, 8), bounds: b };
            let m = MajorantGrid::from_field(&field, b, IVec3::splat(res));
            let segs: Vec<_> = m.ray_segments(o, d, t_max).collect();
            if let Some((t0, t1)) = intersect_bounds(&b, o, d, t_max) {
                if t0 < t1 {
                    check_tiling(&segs, t0, t1);
                }
                prop_assert!(segs.len() <= 3 * res as usize + 3);
                for s in &segs {
                    for k in 0..=8 {
                        let t = s.t_min + (s.t_max - s.t_min) * k as f32 / 8.0;
                        let rho = field.density(o + d * t);
                        prop_assert!(rho <= s.max_density * (1.0 + 1e-4) + 1e-4,
                            "density {} above majorant {} at t {} in {:?}", rho, s.max_density, t, s);
                    }
                }
            } else {
                prop_assert!(segs.is_empty());
            }
        }
    }
}
