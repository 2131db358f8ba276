//! Dense voxel grids over the unit cube with pbrt-v4's `SampledGrid` semantics
//! (pbrt-v4 `util/containers.h`; the book, 4th ed., section 11.4.3).
//!
//! Values are stored x fastest, then y, then z. Sample `(x, y, z)` sits at the centre
//! of its cell, `((x + 0.5) / nx, ...)`, so `lookup(p)` interpolates trilinearly between
//! the eight samples around `p * res - 0.5`; samples outside the grid count as zero,
//! which makes the density fall off to zero over the half cell at the boundary.

use std::ops::{Add, Mul};

use glam::{IVec3, Vec3};

use crate::geometry::Bounds3;

/// A value a grid can hold and interpolate: `f32` densities or `Vec3` RGB triples.
pub trait GridValue: Copy + Default + Add<Output = Self> + Mul<f32, Output = Self> {}
impl GridValue for f32 {}
impl GridValue for Vec3 {}

/// Why a grid could not be built from a list of values.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GridError {
    #[error("grid resolution {nx}x{ny}x{nz} must be at least 1 on every axis")]
    EmptyResolution { nx: i64, ny: i64, nz: i64 },
    #[error("grid has {got} values; expected nx*ny*nz = {expected}")]
    WrongCount { got: usize, expected: usize },
}

/// A dense `nx * ny * nz` grid of samples over `[0,1]^3`.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledGrid<T> {
    values: Vec<T>,
    res: IVec3,
}

#[inline]
fn lerp<T: GridValue>(t: f32, a: T, b: T) -> T {
    a * (1.0 - t) + b * t
}

impl<T: GridValue> SampledGrid<T> {
    /// A grid from `values` in x-fastest order; the count must be `nx * ny * nz`.
    pub fn new(values: Vec<T>, nx: i64, ny: i64, nz: i64) -> Result<Self, GridError> {
        if nx < 1 || ny < 1 || nz < 1 || nx > i32::MAX as i64 || ny > i32::MAX as i64 {
            return Err(GridError::EmptyResolution { nx, ny, nz });
        }
        let expected = (nx as u128) * (ny as u128) * (nz as u128);
        if expected != values.len() as u128 || nz > i32::MAX as i64 {
            return Err(GridError::WrongCount {
                got: values.len(),
                expected: usize::try_from(expected).unwrap_or(usize::MAX),
            });
        }
        Ok(Self {
            values,
            res: IVec3::new(nx as i32, ny as i32, nz as i32),
        })
    }

    /// A 1x1x1 grid holding `v` (pbrt-v4's default `Lescale` grid).
    pub fn constant(v: T) -> Self {
        Self {
            values: vec![v],
            res: IVec3::ONE,
        }
    }

    /// The number of samples along x, y and z.
    pub fn resolution(&self) -> IVec3 {
        self.res
    }

    /// The samples in x-fastest order.
    pub fn values(&self) -> &[T] {
        &self.values
    }

    /// The sample at integer coordinates; zero (`T::default()`) outside the grid.
    #[inline]
    pub fn voxel(&self, p: IVec3) -> T {
        if p.cmplt(IVec3::ZERO).any() || p.cmpge(self.res).any() {
            return T::default();
        }
        let i = (p.z as usize * self.res.y as usize + p.y as usize) * self.res.x as usize
            + p.x as usize;
        self.values[i]
    }

    /// The trilinearly interpolated value at `p` in `[0,1]^3` (zero far outside).
    #[inline]
    pub fn lookup(&self, p: Vec3) -> T {
        let s = p * self.res.as_vec3() - Vec3::splat(0.5);
        let f = s.floor();
        // Points far outside (or NaN) would overflow the integer conversion.
        if !(f.is_finite() && f.abs().max_element() < 1.0e9) {
            return T::default();
        }
        let pi = f.as_ivec3();
        let d = s - f;
        let v = |dx: i32, dy: i32, dz: i32| self.voxel(pi + IVec3::new(dx, dy, dz));
        let d00 = lerp(d.x, v(0, 0, 0), v(1, 0, 0));
        let d10 = lerp(d.x, v(0, 1, 0), v(1, 1, 0));
        let d01 = lerp(d.x, v(0, 0, 1), v(1, 0, 1));
        let d11 = lerp(d.x, v(0, 1, 1), v(1, 1, 1));
        lerp(d.z, lerp(d.y, d00, d10), lerp(d.y, d01, d11))
    }

    /// The maximum of `key(sample)` over every sample whose trilinear footprint touches
    /// `bounds` (a box in `[0,1]^3`), so it bounds `key(lookup(p))` for `p` in the box
    /// whenever `key` is convex (the identity, a component, the largest component) and
    /// the samples are non-negative. As pbrt-v4, the index range is clamped to the grid.
    pub fn max_value_by(&self, bounds: Bounds3, key: impl Fn(T) -> f32) -> f32 {
        let res = self.res.as_vec3();
        let lo = (bounds.min * res - Vec3::splat(0.5)).floor();
        let hi = (bounds.max * res - Vec3::splat(0.5)).floor() + Vec3::ONE;
        let ok = |v: Vec3| v.is_finite() && v.abs().max_element() < 1.0e9;
        if !(ok(lo) && ok(hi)) {
            return self.values.iter().map(|&v| key(v)).fold(f32::MIN, f32::max);
        }
        let lo = lo.as_ivec3().max(IVec3::ZERO).min(self.res - 1);
        let hi = hi.as_ivec3().min(self.res - 1).max(IVec3::ZERO);
        let mut m = key(self.voxel(lo));
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    m = m.max(key(self.voxel(IVec3::new(x, y, z))));
                }
            }
        }
        m
    }
}

impl SampledGrid<f32> {
    /// The largest sample whose footprint touches `bounds` (see [`Self::max_value_by`]).
    pub fn max_value(&self, bounds: Bounds3) -> f32 {
        self.max_value_by(bounds, |v| v)
    }
}

impl SampledGrid<Vec3> {
    /// The largest RGB component over the samples touching `bounds`.
    pub fn max_component(&self, bounds: Bounds3) -> f32 {
        self.max_value_by(bounds, |v| v.max_element())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Bounds3 {
        Bounds3 {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        }
    }

    #[test]
    fn rejects_wrong_counts() {
        assert_eq!(
            SampledGrid::new(vec![1.0f32; 7], 2, 2, 2),
            Err(GridError::WrongCount {
                got: 7,
                expected: 8
            })
        );
        assert!(SampledGrid::new(Vec::<f32>::new(), 0, 1, 1).is_err());
        assert!(SampledGrid::new(vec![0.0f32], -1, -1, 1).is_err());
    }

    #[test]
    fn x_is_the_fastest_index() {
        let v: Vec<f32> = (0..24).map(|i| i as f32).collect();
        let g = SampledGrid::new(v, 2, 3, 4).unwrap();
        assert_eq!(g.voxel(IVec3::new(1, 0, 0)), 1.0);
        assert_eq!(g.voxel(IVec3::new(0, 1, 0)), 2.0);
        assert_eq!(g.voxel(IVec3::new(0, 0, 1)), 6.0);
        assert_eq!(g.voxel(IVec3::new(1, 2, 3)), 23.0);
        assert_eq!(g.voxel(IVec3::new(2, 0, 0)), 0.0);
        assert_eq!(g.voxel(IVec3::new(0, -1, 0)), 0.0);
    }

    #[test]
    fn cell_centres_return_the_samples() {
        let v: Vec<f32> = (0..24).map(|i| (i * i) as f32 + 1.0).collect();
        let g = SampledGrid::new(v.clone(), 2, 3, 4).unwrap();
        for z in 0..4 {
            for y in 0..3 {
                for x in 0..2 {
                    let p = Vec3::new(
                        (x as f32 + 0.5) / 2.0,
                        (y as f32 + 0.5) / 3.0,
                        (z as f32 + 0.5) / 4.0,
                    );
                    let want = v[(z * 3 + y) * 2 + x];
                    assert!((g.lookup(p) - want).abs() < 1e-4 * want, "{p}");
                }
            }
        }
    }

    #[test]
    fn interpolation_by_hand() {
        // 2x1x1 grid [a, b]: samples at x = 0.25 and 0.75.
        let g = SampledGrid::new(vec![2.0f32, 6.0], 2, 1, 1).unwrap();
        let at = |x: f32| g.lookup(Vec3::new(x, 0.5, 0.5));
        // Halfway between the samples.
        assert!((at(0.5) - 4.0).abs() < 1e-6);
        // x = 0.375: pSamples = 0.25, so 0.75 * 2 + 0.25 * 6 = 3.
        assert!((at(0.375) - 3.0).abs() < 1e-6);
        // x = 0.125: pSamples = -0.25 -> between the zero outside and a: 0.75 * 2.
        assert!((at(0.125) - 1.5).abs() < 1e-6);
        // x = 0: half-way to zero at the boundary.
        assert!((at(0.0) - 1.0).abs() < 1e-6);
        assert!((at(1.0) - 3.0).abs() < 1e-6);
        // y and z also fall off at the faces: at y = 0 only half the weight remains.
        assert!((g.lookup(Vec3::new(0.5, 0.0, 0.5)) - 2.0).abs() < 1e-6);
        assert!((g.lookup(Vec3::new(0.5, 0.0, 0.0)) - 1.0).abs() < 1e-6);
        assert_eq!(at(-3.0), 0.0);
        assert_eq!(g.lookup(Vec3::splat(f32::NAN)), 0.0);
    }

    #[test]
    fn trilinear_by_hand() {
        // 2x2x2 corners; p = (0.5, 0.5, 0.5) -> d = (0.5, 0.5, 0.5): the mean.
        let v: Vec<f32> = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let g = SampledGrid::new(v, 2, 2, 2).unwrap();
        assert!((g.lookup(Vec3::splat(0.5)) - 4.5).abs() < 1e-6);
        // p = (0.625, 0.375, 0.5): d = (0.75, 0.25, 0.5).
        // z0: x-lerp rows (1,2)->1.75, (3,4)->3.75, y 0.25 -> 2.25; z1 = 2.25 + 4.
        let want = 0.5 * 2.25 + 0.5 * 6.25;
        assert!((g.lookup(Vec3::new(0.625, 0.375, 0.5)) - want).abs() < 1e-5);
    }

    #[test]
    fn rgb_grids_interpolate_per_channel() {
        let g = SampledGrid::new(
            vec![Vec3::new(1.0, 0.0, 2.0), Vec3::new(3.0, 4.0, 2.0)],
            2,
            1,
            1,
        )
        .unwrap();
        let v = g.lookup(Vec3::splat(0.5));
        assert!((v - Vec3::new(2.0, 2.0, 2.0)).abs().max_element() < 1e-6);
        assert_eq!(g.max_component(unit()), 4.0);
    }

    #[test]
    fn max_value_covers_the_footprint() {
        let mut v = vec![0.0f32; 8 * 8 * 8];
        v[(3 * 8 + 3) * 8 + 3] = 5.0; // sample (3,3,3), centre 3.5/8
        let g = SampledGrid::new(v, 8, 8, 8).unwrap();
        let b = |lo: f32, hi: f32| Bounds3 {
            min: Vec3::splat(lo),
            max: Vec3::splat(hi),
        };
        assert_eq!(g.max_value(unit()), 5.0);
        // A box just past the sample's centre still sees it (lookup there is > 0) ...
        assert_eq!(g.max_value(b(0.5, 0.55)), 5.0);
        assert!(g.lookup(Vec3::splat(0.5)) > 0.0);
        // ... one past its footprint (beyond the next centre, 4.5/8) does not.
        assert_eq!(g.max_value(b(0.6, 0.9)), 0.0);
        assert_eq!(g.lookup(Vec3::splat(0.6)), 0.0);
        // Below it: footprint ends at the previous centre, 2.5/8.
        assert_eq!(g.max_value(b(0.0, 0.3)), 0.0);
        assert_eq!(g.max_value(b(0.0, 0.32)), 5.0);
    }
}
