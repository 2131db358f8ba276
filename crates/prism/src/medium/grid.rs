//! Heterogeneous media whose extinction is a spectrum times a scalar density field
//! (pbrt-v4 4th ed. section 11.4.3): `uniformgrid` (pbrt-v4's `GridMedium`, a dense grid
//! over the box p0..p1), `nanovdb` (`NanoVDBMedium`, a sparse NanoVDB float grid in its
//! own world space) and `cloud` (`CloudMedium`, pbrt-v4's procedural cloud).
//!
//! A point's coefficients are sigma_{a,s}(lambda) * scale * density(p); emission is
//! either a spectrum `Le` times a (grid of) `Lescale`, or, given a temperature grid, a
//! normalised blackbody at (T - temperatureoffset) * temperaturescale (none at or below
//! 100 K), times `Lescale`, as pbrt-v4. Delta tracking runs against a 16^3 majorant grid
//! (64^3 for NanoVDB, as pbrt-v4) walked by DDA; the cloud, whose density never exceeds
//! 1, uses one majorant for its whole box.

use super::{MajorantSegment, MediumModel, MediumProperties, PhaseFunction};
use crate::geometry::{Bounds3, Transform};
use crate::spectrum::spectra::planck;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use crate::volume::{
    intersect_bounds, CloudDensity, DdaMajorantIterator, DensityField, GridDensity, MajorantGrid,
    NanoVdbGrid, SampledGrid,
};
use glam::{IVec3, Vec3};

/// The scalar density field of a [`DensityMedium`], in medium space.
#[derive(Clone, Debug)]
pub enum Density {
    Grid(GridDensity),
    NanoVdb(Box<NanoVdbGrid>),
    Cloud(CloudDensity),
}

impl Density {
    #[inline]
    fn at(&self, p: Vec3) -> f32 {
        match self {
            Density::Grid(g) => g.density(p),
            Density::NanoVdb(g) => g.density(p),
            Density::Cloud(c) => c.density(p),
        }
    }
}

/// A temperature field (kelvin before offset and scale), in medium space.
#[derive(Clone, Debug)]
pub enum Temperature {
    /// `uniformgrid`'s `temperature` values over the medium's box.
    Grid(GridDensity),
    /// `nanovdb`'s temperature grid.
    NanoVdb(Box<NanoVdbGrid>),
}

impl Temperature {
    #[inline]
    fn at(&self, p: Vec3) -> f32 {
        match self {
            Temperature::Grid(g) => g.density(p),
            Temperature::NanoVdb(g) => g.density(p),
        }
    }
}

/// What a [`DensityMedium`] emits.
#[derive(Clone, Debug)]
pub enum Emission {
    None,
    /// A spectrum (`Le`, already photometrically normalised into `le_scale`).
    Spectrum(Spectrum),
    /// A normalised blackbody at `(T - offset) * scale`.
    Blackbody {
        temperature: Temperature,
        offset: f32,
        scale: f32,
    },
}

/// `Lescale`: one value, or (`uniformgrid`) a grid over the medium's box.
#[derive(Clone, Debug)]
pub enum EmissionScale {
    Constant(f32),
    Grid(GridDensity),
}

impl EmissionScale {
    #[inline]
    fn at(&self, p: Vec3) -> f32 {
        match self {
            EmissionScale::Constant(s) => *s,
            EmissionScale::Grid(g) => g.density(p),
        }
    }
    fn max(&self) -> f32 {
        match self {
            EmissionScale::Constant(s) => *s,
            EmissionScale::Grid(g) => g.grid.values().iter().copied().fold(0.0, f32::max),
        }
    }
}

/// A medium with extinction sigma_t(lambda) * density(p) (see the module docs).
#[derive(Clone, Debug)]
pub struct DensityMedium {
    medium_from_world: Transform,
    /// The medium-space box outside which the density is zero.
    bounds: Bounds3,
    density: Density,
    sigma_a: Spectrum,
    sigma_s: Spectrum,
    sigma_scale: f32,
    emission: Emission,
    le_scale: EmissionScale,
    /// `None`: the density is at most 1 everywhere in `bounds` (the cloud).
    majorant: Option<MajorantGrid>,
    phase: PhaseFunction,
}

/// The construction parameters of a [`DensityMedium`], as the scene gives them.
pub struct DensityMediumDesc {
    pub world_from_medium: Transform,
    pub density: Density,
    pub sigma_a: Spectrum,
    pub sigma_s: Spectrum,
    pub sigma_scale: f32,
    pub emission: Emission,
    pub le_scale: EmissionScale,
    pub phase: PhaseFunction,
}

impl DensityMedium {
    /// The extinction per unit density at `lambda`: sigma_t(p) = density(p) times it.
    #[inline]
    pub fn extinction_per_density(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        (self.sigma_a.sample(lambda) + self.sigma_s.sample(lambda)) * self.sigma_scale
    }

    /// sigma_s over the density, the same everywhere.
    #[inline]
    pub fn scattering_per_density(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        self.sigma_s.sample(lambda) * self.sigma_scale
    }

    /// The density at the world point `p`.
    #[inline]
    pub fn density_at(&self, p: Vec3) -> f32 {
        self.density.at(self.medium_from_world.point(p))
    }

    pub fn new(d: DensityMediumDesc) -> Self {
        let (bounds, majorant) = match &d.density {
            Density::Grid(g) => (
                g.bounds,
                Some(MajorantGrid::from_field(g, g.bounds, IVec3::splat(16))),
            ),
            Density::NanoVdb(g) => {
                let mut b = g.world_bounds();
                if let Emission::Blackbody {
                    temperature: Temperature::NanoVdb(t),
                    ..
                } = &d.emission
                {
                    b = b.union(t.world_bounds());
                }
                (
                    b,
                    Some(MajorantGrid::from_field(g.as_ref(), b, IVec3::splat(64))),
                )
            }
            Density::Cloud(c) => (c.bounds, None),
        };
        Self {
            medium_from_world: d.world_from_medium.inverse(),
            bounds,
            density: d.density,
            sigma_a: d.sigma_a,
            sigma_s: d.sigma_s,
            sigma_scale: d.sigma_scale,
            emission: d.emission,
            le_scale: d.le_scale,
            majorant,
            phase: d.phase,
        }
    }

    /// The medium-space box the medium occupies.
    pub fn bounds(&self) -> Bounds3 {
        self.bounds
    }

    /// The world-space box around it.
    pub fn world_bounds(&self) -> Bounds3 {
        self.medium_from_world.inverse().bounds(&self.bounds)
    }

    /// Where the medium may emit, as the image of the unit cube, and the resolution of
    /// its emission data (the cells a volume light would use): None if it emits nothing.
    pub fn emission_region(&self) -> Option<(Transform, IVec3)> {
        if !self.is_emissive() {
            return None;
        }
        let grid_res = |g: &GridDensity| g.grid.resolution();
        let mut res = match &self.density {
            Density::Grid(g) => grid_res(g),
            Density::NanoVdb(_) => IVec3::splat(64),
            Density::Cloud(_) => IVec3::splat(32),
        };
        if let Emission::Blackbody {
            temperature: Temperature::Grid(t),
            ..
        } = &self.emission
        {
            res = res.max(grid_res(t));
        }
        if let EmissionScale::Grid(g) = &self.le_scale {
            res = res.max(grid_res(g));
        }
        unit_box(&self.medium_from_world.inverse(), &self.bounds).map(|t| (t, res))
    }
}

/// `world_from_medium` after the map of the unit cube onto `bounds`; None if the box is
/// flat.
pub fn unit_box(world_from_medium: &Transform, bounds: &Bounds3) -> Option<Transform> {
    let scale = Transform::scale(bounds.max - bounds.min)?;
    Some(
        world_from_medium
            .compose(&Transform::translate(bounds.min))
            .compose(&scale),
    )
}

/// A normalised blackbody (pbrt-v4's `BlackbodySpectrum`: 1 at the peak) at `lambda`.
#[inline]
pub fn blackbody_normalised(t: f32, lambda: &SampledWavelengths) -> SampledSpectrum {
    let peak = 2.897_772_1e-3 / t * 1e9;
    let norm = 1.0 / planck(peak, t);
    SampledSpectrum::new(lambda.lambda().map(|l| planck(l, t) * norm))
}

/// The majorant segments of a [`DensityMedium`] or an RGB grid medium: a DDA over its
/// majorant grid scaled by `sigma_t`, or one segment.
pub enum GridMajorants<'a> {
    Dda(DdaMajorantIterator<'a>, SampledSpectrum),
    One(Option<MajorantSegment>),
}

impl Iterator for GridMajorants<'_> {
    type Item = MajorantSegment;
    #[inline]
    fn next(&mut self) -> Option<MajorantSegment> {
        match self {
            GridMajorants::Dda(it, sigma_t) => it.next().map(|s| MajorantSegment {
                t_min: s.t_min,
                t_max: s.t_max,
                sigma_maj: *sigma_t * s.max_density,
            }),
            GridMajorants::One(s) => s.take(),
        }
    }
}

impl GridMajorants<'_> {
    /// One segment of `sigma_maj` where the ray overlaps `bounds`.
    pub fn single(
        bounds: &Bounds3,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        sigma_maj: SampledSpectrum,
    ) -> Self {
        GridMajorants::One(intersect_bounds(bounds, o, d, t_max).map(|(t_min, t_max)| {
            MajorantSegment {
                t_min,
                t_max,
                sigma_maj,
            }
        }))
    }
}

impl MediumModel for DensityMedium {
    type Majorants<'a> = GridMajorants<'a>;

    fn majorants<'a>(
        &'a self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        lambda: &SampledWavelengths,
    ) -> GridMajorants<'a> {
        // The medium-space ray keeps the world ray's parametrisation (t is unchanged by
        // the affine map), so the segments' t are world distances along the unit `d`.
        let (o, d) = (
            self.medium_from_world.point(o),
            self.medium_from_world.vector(d),
        );
        let sigma_t =
            (self.sigma_a.sample(lambda) + self.sigma_s.sample(lambda)) * self.sigma_scale;
        match &self.majorant {
            Some(grid) => GridMajorants::Dda(grid.ray_segments(o, d, t_max), sigma_t),
            None => GridMajorants::single(&self.bounds, o, d, t_max, sigma_t),
        }
    }

    #[inline]
    fn properties(&self, p: Vec3, lambda: &SampledWavelengths) -> MediumProperties {
        let p = self.medium_from_world.point(p);
        let d = self.density.at(p) * self.sigma_scale;
        let le = match &self.emission {
            Emission::None => SampledSpectrum::ZERO,
            e => {
                let scale = self.le_scale.at(p);
                if scale > 0.0 {
                    match e {
                        Emission::Spectrum(le) => le.sample(lambda) * scale,
                        Emission::Blackbody {
                            temperature,
                            offset,
                            scale: t_scale,
                        } => {
                            let t = (temperature.at(p) - offset) * t_scale;
                            if t > 100.0 {
                                blackbody_normalised(t, lambda) * scale
                            } else {
                                SampledSpectrum::ZERO
                            }
                        }
                        Emission::None => unreachable!(),
                    }
                } else {
                    SampledSpectrum::ZERO
                }
            }
        };
        MediumProperties {
            sigma_a: self.sigma_a.sample(lambda) * d,
            sigma_s: self.sigma_s.sample(lambda) * d,
            le,
            phase: self.phase,
        }
    }

    fn is_emissive(&self) -> bool {
        let on = self.le_scale.max() > 0.0;
        match &self.emission {
            Emission::None => false,
            Emission::Spectrum(le) => on && le.max_value() > 0.0,
            Emission::Blackbody { .. } => on,
        }
    }
}

/// A dense grid of `values` (x fastest) stretched over `bounds`, as a density field.
pub fn grid_density(
    values: Vec<f32>,
    res: IVec3,
    bounds: Bounds3,
) -> Result<GridDensity, crate::volume::GridError> {
    Ok(GridDensity {
        grid: SampledGrid::new(values, res.x as i64, res.y as i64, res.z as i64)?,
        bounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(n: i32) -> GridDensity {
        // Density x along x, at the voxel centres (i + 0.5) / n.
        let mut v = Vec::new();
        for _z in 0..2 {
            for _y in 0..2 {
                for x in 0..n {
                    v.push((x as f32 + 0.5) / n as f32);
                }
            }
        }
        grid_density(
            v,
            IVec3::new(n, 2, 2),
            Bounds3 {
                min: Vec3::ZERO,
                max: Vec3::ONE,
            },
        )
        .unwrap()
    }

    fn medium(world_from_medium: Transform) -> DensityMedium {
        DensityMedium::new(DensityMediumDesc {
            world_from_medium,
            density: Density::Grid(ramp(8)),
            sigma_a: Spectrum::Constant(1.0),
            sigma_s: Spectrum::Constant(3.0),
            sigma_scale: 0.5,
            emission: Emission::None,
            le_scale: EmissionScale::Constant(1.0),
            phase: PhaseFunction::Isotropic,
        })
    }

    #[test]
    fn majorants_bound_the_extinction_along_the_ray() {
        let lambda = SampledWavelengths::sample_visible(0.4);
        let world_from_medium = Transform::translate(Vec3::new(2.0, 0.0, 0.0))
            .compose(&Transform::scale(Vec3::new(2.0, 1.0, 1.0)).unwrap());
        let m = medium(world_from_medium);
        let o = Vec3::new(0.0, 0.5, 0.5);
        let d = Vec3::X;
        let segs: Vec<_> = m.majorants(o, d, 10.0, &lambda).collect();
        // The box spans world x in [2, 4]: the segments tile it.
        assert!((segs[0].t_min - 2.0).abs() < 1e-5, "{:?}", segs[0]);
        assert!((segs.last().unwrap().t_max - 4.0).abs() < 1e-5);
        for w in segs.windows(2) {
            assert_eq!(w[0].t_max, w[1].t_min);
        }
        for s in &segs {
            for k in 0..=10 {
                let t = s.t_min + (s.t_max - s.t_min) * k as f32 / 10.0;
                let p = m.properties(o + t * d, &lambda);
                let st = p.sigma_a + p.sigma_s;
                for i in 0..4 {
                    assert!(
                        st[i] <= s.sigma_maj[i] * (1.0 + 1e-5),
                        "t {t}: {st:?} > {s:?}"
                    );
                }
            }
        }
        // In the middle of the box (medium x = 0.5) the density is 0.5: sigma_t = 4 * 0.5 * 0.5.
        let p = m.properties(Vec3::new(3.0, 0.5, 0.5), &lambda);
        assert!(((p.sigma_a + p.sigma_s)[0] - 1.0).abs() < 1e-5);
    }

    #[test]
    fn blackbody_is_one_at_its_peak() {
        let t = 1500.0;
        let peak = 2.897_772_1e-3 / t * 1e9;
        let lambda = SampledWavelengths::from_parts([peak, 500.0, 600.0, 700.0], [1.0; 4]);
        let b = blackbody_normalised(t, &lambda);
        assert!((b[0] - 1.0).abs() < 1e-5);
        assert!(b[1] < b[2] && b[2] < b[3]);
    }
}

#[cfg(test)]
mod random_grid_tests {
    use super::*;
    use crate::sampling::rng::SplitMix64;

    #[test]
    fn majorants_bound_a_random_grid_along_random_rays() {
        let mut rng = SplitMix64::new(3);
        let res = IVec3::new(20, 24, 18);
        let n = (res.x * res.y * res.z) as usize;
        let values: Vec<f32> = (0..n)
            .map(|_| {
                let u = rng.uniform();
                if u < 0.7 {
                    0.0
                } else {
                    u * 3.0
                }
            })
            .collect();
        let bounds = Bounds3 {
            min: Vec3::new(-0.45, -0.99, -0.45),
            max: Vec3::new(0.45, 0.6, 0.45),
        };
        let m = DensityMedium::new(DensityMediumDesc {
            world_from_medium: Transform::default(),
            density: Density::Grid(grid_density(values, res, bounds).unwrap()),
            sigma_a: Spectrum::Constant(1.0),
            sigma_s: Spectrum::Constant(2.0),
            sigma_scale: 1.0,
            emission: Emission::None,
            le_scale: EmissionScale::Constant(1.0),
            phase: PhaseFunction::Isotropic,
        });
        let lambda = SampledWavelengths::sample_visible(0.4);
        for _ in 0..300 {
            let o = Vec3::new(
                rng.uniform() * 3.0 - 1.5,
                rng.uniform() * 3.0 - 1.5,
                rng.uniform() * 3.0 - 1.5,
            );
            let target = bounds.min
                + (bounds.max - bounds.min)
                    * Vec3::new(rng.uniform(), rng.uniform(), rng.uniform());
            let d = (target - o).normalize();
            for s in m.majorants(o, d, 10.0, &lambda) {
                for k in 0..=20 {
                    let t = s.t_min + (s.t_max - s.t_min) * k as f32 / 20.0;
                    let p = m.properties(o + t * d, &lambda);
                    let st = (p.sigma_a + p.sigma_s)[0];
                    assert!(
                        st <= s.sigma_maj[0] * (1.0 + 1e-4) + 1e-6,
                        "t {t}: {st} > {:?}",
                        s
                    );
                }
            }
        }
    }
}
