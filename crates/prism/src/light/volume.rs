//! Emissive media as lights (a prism extension; pbrt-v4 and Mitsuba 3 find volume
//! emission only where paths happen to cross it).
//!
//! A [`VolumeLight`] covers one emissive medium over a box (a parallelepiped in world
//! space: the image of the unit cube under `world_from_unit`). The box is cut into cells
//! and each cell weighted by its emitted power, the integral of sigma_a Le over the
//! cell, estimated at stratified points and wavelengths when the scene is built. A light
//! sample picks a cell in proportion to that weight and a point uniformly in it; its
//! density per unit volume is then `pmf(cell) / cell volume`, and per unit solid angle and
//! length as seen from a point at distance r, that times r^2 (dV = r^2 dr dw).
//!
//! The cell distribution is three nested piecewise-constant distributions (z, then y
//! given z, then x given y and z), each of at most 64 bins, drawn from three random
//! numbers, so that single-precision CDFs keep every cell reachable; the probability of
//! a cell is computed from the same CDF widths sampling uses, so sampling and the
//! density that MIS evaluates agree exactly. A cell whose estimated power is zero is
//! never sampled; emission there is still found by the paths themselves, whose MIS
//! weight is then 1 (the estimator stays unbiased however coarse the estimate).

use crate::geometry::Transform;
use crate::medium::{Medium, MediumId, MediumModel};
use crate::spectrum::SampledWavelengths;
use glam::{IVec3, Vec3};
use rayon::prelude::*;
use std::f32::consts::PI;

/// Largest number of cells along an axis.
pub const MAX_CELLS_PER_AXIS: i32 = 64;
/// Points per axis at which each cell's emission is estimated.
const POINTS_PER_AXIS: usize = 2;
/// Sets of four wavelengths the emission is averaged over.
const WAVELENGTH_SETS: usize = 4;

/// One level of the nested distribution: `n` bins, CDF from 0 to 1.
#[derive(Clone, Debug)]
struct Cdf {
    cdf: Vec<f32>,
}

impl Cdf {
    /// None if all weights are zero.
    fn new(w: &[f64]) -> Option<Self> {
        let total: f64 = w.iter().sum();
        if !(total > 0.0) || !total.is_finite() {
            return None;
        }
        let mut cdf = Vec::with_capacity(w.len() + 1);
        let mut acc = 0.0f64;
        cdf.push(0.0f32);
        for &x in w {
            acc += x;
            cdf.push((acc / total) as f32);
        }
        *cdf.last_mut().unwrap() = 1.0;
        Some(Self { cdf })
    }

    /// A bin, its probability and `u` remapped within it. The bin is the last whose CDF
    /// start is at most `u`, so it has non-zero width (its end exceeds `u`).
    #[inline]
    fn sample(&self, u: f32) -> (usize, f32, f32) {
        let n = self.cdf.len() - 1;
        let i = self.cdf[..n].partition_point(|&c| c <= u).saturating_sub(1);
        let w = self.cdf[i + 1] - self.cdf[i];
        let du = if w > 0.0 {
            ((u - self.cdf[i]) / w).clamp(0.0, 1.0 - f32::EPSILON)
        } else {
            0.5
        };
        (i, w, du)
    }

    #[inline]
    fn pmf(&self, i: usize) -> f32 {
        self.cdf[i + 1] - self.cdf[i]
    }
}

/// A point sampled in a volume light.
#[derive(Clone, Copy, Debug)]
pub struct VolumePointSample {
    pub p: Vec3,
    /// Density per unit world volume.
    pub pdf: f32,
}

/// The light of one emissive medium (see the module docs).
#[derive(Clone, Debug)]
pub struct VolumeLight {
    pub medium: MediumId,
    world_from_unit: Transform,
    unit_from_world: Transform,
    res: IVec3,
    /// World volume of one cell.
    cell_volume: f32,
    z: Cdf,
    /// Per z slice (None if the slice emits nothing).
    y: Vec<Option<Cdf>>,
    /// Per (y, z) row.
    x: Vec<Option<Cdf>>,
    /// Emitted power averaged over the visible wavelengths (as `PowerLightSampler`
    /// weighs other lights: phi(lambda) / pdf(lambda)), 4 pi times the integral of
    /// sigma_a Le.
    pub power: f32,
}

impl VolumeLight {
    /// The light of `medium` (with id `id`) over the box `world_from_unit([0,1]^3)` cut
    /// into `res` cells, or None if nothing in it is found to emit.
    pub fn new(
        id: MediumId,
        medium: &Medium,
        world_from_unit: Transform,
        res: IVec3,
    ) -> Option<Self> {
        let res = res.clamp(IVec3::ONE, IVec3::splat(MAX_CELLS_PER_AXIS));
        let det = world_from_unit.m.determinant().abs();
        let n_cells = (res.x * res.y * res.z) as usize;
        let cell_volume = det / n_cells as f32;
        if !(cell_volume > 0.0) || !cell_volume.is_finite() {
            return None;
        }
        let sets: Vec<SampledWavelengths> = (0..WAVELENGTH_SETS)
            .map(|k| SampledWavelengths::sample_visible((k as f32 + 0.5) / WAVELENGTH_SETS as f32))
            .collect();
        let inv_res = Vec3::ONE / res.as_vec3();
        let k = POINTS_PER_AXIS;
        // Mean over the cell of sigma_a Le / pdf(lambda), averaged over wavelengths.
        let weights: Vec<f64> = (0..n_cells)
            .into_par_iter()
            .map(|i| {
                let c = IVec3::new(
                    (i % res.x as usize) as i32,
                    ((i / res.x as usize) % res.y as usize) as i32,
                    (i / (res.x * res.y) as usize) as i32,
                );
                let mut sum = 0.0f64;
                for s in 0..k * k * k {
                    let o = Vec3::new(
                        ((s % k) as f32 + 0.5) / k as f32,
                        (((s / k) % k) as f32 + 0.5) / k as f32,
                        ((s / (k * k)) as f32 + 0.5) / k as f32,
                    );
                    let p = world_from_unit.point((c.as_vec3() + o) * inv_res);
                    let lambda = &sets[s % WAVELENGTH_SETS];
                    let mp = medium.properties(p, lambda);
                    let e = (mp.sigma_a * mp.le).safe_div(lambda.pdf()).average();
                    if e.is_finite() && e > 0.0 {
                        sum += e as f64;
                    }
                }
                sum / (k * k * k) as f64
            })
            .collect();
        let total: f64 = weights.iter().sum();
        if !(total > 0.0) || !total.is_finite() {
            return None;
        }
        let (nx, ny, nz) = (res.x as usize, res.y as usize, res.z as usize);
        let x: Vec<Option<Cdf>> = weights.chunks(nx).map(Cdf::new).collect();
        let row_sums: Vec<f64> = weights.chunks(nx).map(|r| r.iter().sum()).collect();
        let y: Vec<Option<Cdf>> = row_sums.chunks(ny).map(Cdf::new).collect();
        let slice_sums: Vec<f64> = row_sums.chunks(ny).map(|r| r.iter().sum()).collect();
        debug_assert_eq!(slice_sums.len(), nz);
        let z = Cdf::new(&slice_sums)?;
        Some(Self {
            medium: id,
            world_from_unit,
            unit_from_world: world_from_unit.inverse(),
            res,
            cell_volume,
            z,
            y,
            x,
            power: (4.0 * PI) as f32 * (total as f32) * cell_volume,
        })
    }

    /// The number of cells along each axis.
    pub fn resolution(&self) -> IVec3 {
        self.res
    }

    /// A point with density proportional to the estimated emission, from three
    /// uniform numbers; None if a degenerate bin is hit.
    #[inline]
    pub fn sample_point(&self, u: [f32; 3]) -> Option<VolumePointSample> {
        let (iz, pz, dz) = self.z.sample(u[2]);
        let ycdf = self.y[iz].as_ref()?;
        let (iy, py, dy) = ycdf.sample(u[1]);
        let row = iz * self.res.y as usize + iy;
        let xcdf = self.x[row].as_ref()?;
        let (ix, px, dx) = xcdf.sample(u[0]);
        let pmf = pz * py * px;
        if !(pmf > 0.0) {
            return None;
        }
        let unit = (Vec3::new(ix as f32, iy as f32, iz as f32) + Vec3::new(dx, dy, dz))
            / self.res.as_vec3();
        Some(VolumePointSample {
            p: self.world_from_unit.point(unit),
            pdf: pmf / self.cell_volume,
        })
    }

    /// The density per unit world volume with which `sample_point` returns `p`.
    #[inline]
    pub fn pdf_point(&self, p: Vec3) -> f32 {
        let u = self.unit_from_world.point(p) * self.res.as_vec3();
        if !(u.cmpge(Vec3::ZERO).all() && u.cmplt(self.res.as_vec3()).all()) {
            return 0.0;
        }
        let c = u.as_ivec3().min(self.res - IVec3::ONE);
        let (ix, iy, iz) = (c.x as usize, c.y as usize, c.z as usize);
        let pz = self.z.pmf(iz);
        if pz == 0.0 {
            return 0.0;
        }
        let Some(ycdf) = self.y[iz].as_ref() else {
            return 0.0;
        };
        let py = ycdf.pmf(iy);
        let Some(xcdf) = self.x[iz * self.res.y as usize + iy].as_ref() else {
            return 0.0;
        };
        pz * py * xcdf.pmf(ix) / self.cell_volume
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Bounds3;
    use crate::medium::grid::{
        grid_density, Density, DensityMedium, DensityMediumDesc, Emission, EmissionScale,
    };
    use crate::medium::PhaseFunction;
    use crate::sampling::rng::SplitMix64;
    use crate::spectrum::Spectrum;

    /// A uniformgrid medium whose emission sigma_a * Le is the density, a random sparse
    /// field, over the box [-1,2] x [0,1] x [0,0.5] (rotated to test the transform).
    fn medium(seed: u64, emission: Emission) -> (Medium, Transform) {
        let mut rng = SplitMix64::new(seed);
        let res = IVec3::new(6, 5, 4);
        let values: Vec<f32> = (0..120)
            .map(|_| {
                let u = rng.uniform();
                if u < 0.6 {
                    0.0
                } else {
                    u
                }
            })
            .collect();
        let bounds = Bounds3 {
            min: Vec3::new(-1.0, 0.0, 0.0),
            max: Vec3::new(2.0, 1.0, 0.5),
        };
        let world_from_medium = Transform::rotate(30.0, Vec3::new(1.0, 1.0, 0.0)).unwrap();
        let m = DensityMedium::new(DensityMediumDesc {
            world_from_medium,
            density: Density::Grid(grid_density(values, res, bounds).unwrap()),
            sigma_a: Spectrum::Constant(1.0),
            sigma_s: Spectrum::Constant(0.0),
            sigma_scale: 1.0,
            emission,
            le_scale: EmissionScale::Constant(1.0),
            phase: PhaseFunction::Isotropic,
        });
        let world_from_unit = world_from_medium
            .compose(&Transform::translate(bounds.min))
            .compose(&Transform::scale(bounds.max - bounds.min).unwrap());
        (Medium::Density(Box::new(m)), world_from_unit)
    }

    #[test]
    fn pdf_matches_sampling_and_integrates_to_one() {
        let (m, w) = medium(7, Emission::Spectrum(Spectrum::Constant(1.0)));
        let light = VolumeLight::new(MediumId(1), &m, w, IVec3::new(12, 10, 8)).unwrap();
        let mut rng = SplitMix64::new(1);
        // E[1 / pdf] over the samples is the volume of the support; and each sample's
        // reported pdf is what pdf_point says.
        for _ in 0..2000 {
            let s = light
                .sample_point([rng.uniform(), rng.uniform(), rng.uniform()])
                .unwrap();
            let q = light.pdf_point(s.p);
            assert!((q - s.pdf).abs() <= 1e-4 * s.pdf, "{q} vs {}", s.pdf);
        }
        // The density integrates to 1 over the box (midpoint rule on a fine lattice:
        // the density is constant per cell, and the lattice has 4 points per cell and axis).
        let n = [48usize, 40, 32];
        let det = w.m.determinant().abs();
        let mut sum = 0.0f64;
        let total = n[0] * n[1] * n[2];
        for i in 0..total {
            let u = Vec3::new(
                ((i % n[0]) as f32 + 0.5) / n[0] as f32,
                (((i / n[0]) % n[1]) as f32 + 0.5) / n[1] as f32,
                ((i / (n[0] * n[1])) as f32 + 0.5) / n[2] as f32,
            );
            sum += light.pdf_point(w.point(u)) as f64;
        }
        let integral = sum * det as f64 / total as f64;
        assert!((integral - 1.0).abs() < 1e-3, "{integral}");
        // Outside the box: zero.
        assert_eq!(light.pdf_point(w.point(Vec3::new(1.01, 0.5, 0.5))), 0.0);
    }

    #[test]
    fn importance_sampling_estimates_the_emitted_power() {
        // The Monte Carlo estimate of the integral of sigma_a Le with the light's own
        // samples equals the midpoint-rule value; the estimator's relative standard error
        // at 20000 samples is about 1%, so 4% is four standard errors.
        let (m, w) = medium(11, Emission::Spectrum(Spectrum::Constant(1.0)));
        let light = VolumeLight::new(MediumId(1), &m, w, IVec3::new(12, 10, 8)).unwrap();
        let lambda = SampledWavelengths::sample_visible(0.3);
        let f = |p: Vec3| {
            let mp = m.properties(p, &lambda);
            (mp.sigma_a * mp.le)[0] as f64
        };
        let mut rng = SplitMix64::new(5);
        let n = 20000;
        let mut est = 0.0f64;
        let mut missed = 0;
        for _ in 0..n {
            if let Some(s) = light.sample_point([rng.uniform(), rng.uniform(), rng.uniform()]) {
                est += f(s.p) / s.pdf as f64;
            } else {
                missed += 1;
            }
        }
        est /= n as f64;
        assert_eq!(missed, 0);
        let k = 64;
        let det = w.m.determinant().abs() as f64;
        let mut reference = 0.0f64;
        for i in 0..k * k * k {
            let u = Vec3::new(
                ((i % k) as f32 + 0.5) / k as f32,
                (((i / k) % k) as f32 + 0.5) / k as f32,
                ((i / (k * k)) as f32 + 0.5) / k as f32,
            );
            reference += f(w.point(u));
        }
        reference *= det / (k * k * k) as f64;
        assert!((est / reference - 1.0).abs() < 0.04, "{est} vs {reference}");
    }

    #[test]
    fn nothing_emitted_gives_no_light() {
        let (m, w) = medium(3, Emission::None);
        assert!(VolumeLight::new(MediumId(1), &m, w, IVec3::splat(4)).is_none());
    }
}
