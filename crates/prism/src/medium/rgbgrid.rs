//! pbrt-v4's `rgbgrid` medium (`RGBGridMedium`, 4th ed. section 11.4.3): sigma_a,
//! sigma_s and Le given per voxel as RGB over the box p0..p1. Each voxel's RGB becomes a
//! spectrum (unbounded for the coefficients, illuminant for Le) and a lookup
//! interpolates the eight neighbouring voxels' spectra at the sampled wavelengths, as
//! pbrt-v4 does (interpolating the RGB first would not be the same: the spectra are not
//! linear in RGB). A missing sigma_a or sigma_s grid is 1 everywhere.

use super::grid::GridMajorants;
use super::{MediumModel, MediumProperties, PhaseFunction};
use crate::geometry::{Bounds3, Transform};
use crate::spectrum::named::std_illuminant_d65;
use crate::spectrum::rgb::RgbUnboundedSpectrum;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use crate::volume::{MajorantGrid, SampledGrid};
use glam::{IVec3, Vec3};

/// Voxels of RGB spectra (x fastest) over `[0,1]^3`, zero outside.
#[derive(Clone, Debug)]
pub struct RgbGrid {
    res: IVec3,
    values: Vec<RgbUnboundedSpectrum>,
    /// Each voxel's spectrum maximum, for the majorants.
    max: SampledGrid<f32>,
}

impl RgbGrid {
    /// `rgb.len()` must be `res.x * res.y * res.z` (the builder checks it).
    pub fn new(rgb: &[[f32; 3]], res: IVec3) -> Result<Self, crate::volume::GridError> {
        let values: Vec<_> = rgb.iter().map(|&c| RgbUnboundedSpectrum::new(c)).collect();
        let max = SampledGrid::new(
            values.iter().map(|s| s.scale * s.rsp.max_value()).collect(),
            res.x as i64,
            res.y as i64,
            res.z as i64,
        )?;
        Ok(Self { res, values, max })
    }

    #[inline]
    fn voxel(&self, p: IVec3, lambda: &SampledWavelengths) -> SampledSpectrum {
        if p.cmplt(IVec3::ZERO).any() || p.cmpge(self.res).any() {
            return SampledSpectrum::ZERO;
        }
        let i = (p.z as usize * self.res.y as usize + p.y as usize) * self.res.x as usize
            + p.x as usize;
        self.values[i].eval_sampled(lambda)
    }

    /// The trilinear interpolation of the voxels' spectra at `p` in `[0,1]^3`.
    pub fn lookup(&self, p: Vec3, lambda: &SampledWavelengths) -> SampledSpectrum {
        let s = p * self.res.as_vec3() - Vec3::splat(0.5);
        let f = s.floor();
        if !(f.abs().max_element() < 1.0e9) {
            return SampledSpectrum::ZERO;
        }
        let pi = f.as_ivec3();
        let d = s - f;
        let v = |x: i32, y: i32, z: i32| self.voxel(pi + IVec3::new(x, y, z), lambda);
        let lerp = |t: f32, a: SampledSpectrum, b: SampledSpectrum| a * (1.0 - t) + b * t;
        let d00 = lerp(d.x, v(0, 0, 0), v(1, 0, 0));
        let d10 = lerp(d.x, v(0, 1, 0), v(1, 1, 0));
        let d01 = lerp(d.x, v(0, 0, 1), v(1, 0, 1));
        let d11 = lerp(d.x, v(0, 1, 1), v(1, 1, 1));
        lerp(d.z, lerp(d.y, d00, d10), lerp(d.y, d01, d11))
    }

    /// An upper bound of `lookup` over the box `b` of `[0,1]^3` (every wavelength).
    pub fn max_value(&self, b: Bounds3) -> f32 {
        self.max.max_value(b)
    }
}

/// pbrt-v4's `RGBGridMedium`.
#[derive(Clone, Debug)]
pub struct RgbGridMedium {
    medium_from_world: Transform,
    bounds: Bounds3,
    sigma_a: Option<RgbGrid>,
    sigma_s: Option<RgbGrid>,
    sigma_scale: f32,
    /// Emission as RGB illuminant spectra: the voxel spectra times D65.
    le: Option<RgbGrid>,
    le_scale: f32,
    majorant: MajorantGrid,
    phase: PhaseFunction,
}

impl RgbGridMedium {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        world_from_medium: Transform,
        bounds: Bounds3,
        sigma_a: Option<RgbGrid>,
        sigma_s: Option<RgbGrid>,
        sigma_scale: f32,
        le: Option<RgbGrid>,
        le_scale: f32,
        phase: PhaseFunction,
    ) -> Self {
        let to_unit =
            |p: Vec3| (p - bounds.min) / (bounds.max - bounds.min).max(Vec3::splat(1e-30));
        let majorant = MajorantGrid::build(bounds, IVec3::splat(16), |cell| {
            let u = Bounds3 {
                min: to_unit(cell.min),
                max: to_unit(cell.max),
            };
            let m = |g: &Option<RgbGrid>| g.as_ref().map_or(1.0, |g| g.max_value(u));
            sigma_scale * (m(&sigma_a) + m(&sigma_s))
        });
        Self {
            medium_from_world: world_from_medium.inverse(),
            bounds,
            sigma_a,
            sigma_s,
            sigma_scale,
            le,
            le_scale,
            majorant,
            phase,
        }
    }

    /// Where the medium may emit, as the image of the unit cube, and its emission grid's
    /// resolution: None if it emits nothing.
    pub fn emission_region(&self) -> Option<(Transform, IVec3)> {
        if !self.is_emissive() {
            return None;
        }
        let res = self.le.as_ref()?.res;
        super::grid::unit_box(&self.medium_from_world.inverse(), &self.bounds).map(|t| (t, res))
    }

    #[inline]
    fn unit(&self, p: Vec3) -> Vec3 {
        (p - self.bounds.min) / (self.bounds.max - self.bounds.min).max(Vec3::splat(1e-30))
    }
}

impl MediumModel for RgbGridMedium {
    type Majorants<'a> = GridMajorants<'a>;

    fn majorants<'a>(
        &'a self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        _lambda: &SampledWavelengths,
    ) -> GridMajorants<'a> {
        let (o, d) = (
            self.medium_from_world.point(o),
            self.medium_from_world.vector(d),
        );
        // The grid holds sigma_t bounds already (scale included).
        GridMajorants::Dda(
            self.majorant.ray_segments(o, d, t_max),
            SampledSpectrum::ONE,
        )
    }

    #[inline]
    fn properties(&self, p: Vec3, lambda: &SampledWavelengths) -> MediumProperties {
        let u = self.unit(self.medium_from_world.point(p));
        let coeff = |g: &Option<RgbGrid>| {
            g.as_ref()
                .map_or(SampledSpectrum::ONE, |g| g.lookup(u, lambda))
                * self.sigma_scale
        };
        let le = match &self.le {
            Some(g) if self.le_scale > 0.0 => {
                g.lookup(u, lambda) * std_illuminant_d65().eval_sampled(lambda) * self.le_scale
            }
            _ => SampledSpectrum::ZERO,
        };
        MediumProperties {
            sigma_a: coeff(&self.sigma_a),
            sigma_s: coeff(&self.sigma_s),
            le,
            phase: self.phase,
        }
    }

    fn is_emissive(&self) -> bool {
        self.le.is_some() && self.le_scale > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_spectra_and_bounds_them() {
        let rgb: Vec<[f32; 3]> = (0..8)
            .map(|i| [0.1 * i as f32, 0.5, 1.0 - 0.1 * i as f32])
            .collect();
        let g = RgbGrid::new(&rgb, IVec3::new(2, 2, 2)).unwrap();
        let lambda = SampledWavelengths::sample_visible(0.7);
        // At a voxel centre the lookup is that voxel's spectrum.
        let c = g.lookup(Vec3::splat(0.25), &lambda);
        let v0 = RgbUnboundedSpectrum::new(rgb[0]).eval_sampled(&lambda);
        for i in 0..4 {
            assert!((c[i] - v0[i]).abs() < 1e-5);
        }
        let b = g.max_value(Bounds3 {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        });
        for k in 0..50 {
            let p = Vec3::new(k as f32 / 49.0, 0.3, 0.8);
            assert!(g.lookup(p, &lambda).max_component() <= b * (1.0 + 1e-5));
        }
        let m = RgbGridMedium::new(
            Transform::translate(Vec3::ZERO),
            Bounds3 {
                min: Vec3::ZERO,
                max: Vec3::ONE,
            },
            Some(g),
            None,
            2.0,
            None,
            0.0,
            PhaseFunction::Isotropic,
        );
        let p = m.properties(Vec3::splat(0.25), &lambda);
        for i in 0..4 {
            assert!((p.sigma_a[i] - 2.0 * v0[i]).abs() < 1e-4);
            assert_eq!(p.sigma_s[i], 2.0);
        }
        for s in m.majorants(Vec3::new(-1.0, 0.25, 0.25), Vec3::X, 5.0, &lambda) {
            let t = 0.5 * (s.t_min + s.t_max);
            let q = m.properties(Vec3::new(-1.0 + t, 0.25, 0.25), &lambda);
            assert!(((q.sigma_a + q.sigma_s) - s.sigma_maj).max_component() <= 1e-4);
        }
    }
}
