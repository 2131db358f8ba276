//! The heterogeneous media of `MakeNamedMedium` (pbrt-v4's `GridMedium::Create`,
//! `RGBGridMedium::Create`, `CloudMedium::Create` and `NanoVDBMedium::Create`, with their
//! parameter names and defaults):
//!
//! - `uniformgrid`: `density` (nx*ny*nz floats, x fastest), `nx`/`ny`/`nz` (1), `p0`
//!   (0,0,0), `p1` (1,1,1), `sigma_a`/`sigma_s` (spectra, 1), `scale` (1), and emission
//!   from either `Le` (an illuminant spectrum) or `temperature` (nx*ny*nz kelvin, with
//!   `temperatureoffset` (alias `temperaturecutoff`, 0) and `temperaturescale` (1)),
//!   times `Lescale` (one float, or nx*ny*nz of them).
//! - `rgbgrid`: `sigma_a`, `sigma_s`, `Le` as nx*ny*nz `rgb` triples (sigma_a or sigma_s
//!   required; Le needs sigma_a), `scale`, `Lescale`, `p0`, `p1`.
//! - `cloud`: `density` (1), `wispiness` (1), `frequency` (5), `sigma_a`, `sigma_s`,
//!   `p0`, `p1`.
//! - `nanovdb`: `filename` (NanoVDB; a `.vdb` name is read as OpenVDB, a prism
//!   extension), `gridname` ("density"), `temperaturename` ("temperature";
//!   used if the file has it), `Lescale`, `temperatureoffset`/`temperaturecutoff`,
//!   `temperaturescale`, `sigma_a`, `sigma_s`, `scale`.
//!
//! All take pbrt-v4's `g` and prism's `"string phase"`. The medium's space is the CTM at
//! `MakeNamedMedium`.

use super::*;
use crate::geometry::Bounds3;
use crate::medium;
use crate::medium::grid::{
    grid_density, Density, DensityMedium, DensityMediumDesc, Emission, EmissionScale, Temperature,
};
use crate::medium::rgbgrid::{RgbGrid, RgbGridMedium};
use crate::volume::{CloudDensity, NanoVdbFile, VdbFile};
use glam::IVec3;

impl Builder {
    /// Builds a medium of one of the grid types from its `MakeNamedMedium` parameters.
    pub(super) fn grid_medium(
        &mut self,
        class: &str,
        name: &str,
        params: &ParamSet,
        world_from_medium: Transform,
        loc: &Loc,
    ) -> SceneResult<medium::Medium> {
        let at = |n: &str| params.loc_of(n).unwrap_or_else(|| loc.clone());
        let what = format!("MakeNamedMedium \"{name}\" ({class})");
        let bounds = || -> SceneResult<Bounds3> {
            let p0 = Vec3::from(params.get_one_point3("p0", [0.0; 3])?);
            let p1 = Vec3::from(params.get_one_point3("p1", [1.0; 3])?);
            let b = Bounds3 {
                min: p0.min(p1),
                max: p0.max(p1),
            };
            if !(b.max - b.min).cmpgt(Vec3::ZERO).all() {
                return Err(SceneError::at(
                    &at("p1"),
                    format!("{what}: the box p0..p1 is empty ({p0} to {p1})"),
                ));
            }
            Ok(b)
        };
        let res = || -> SceneResult<IVec3> {
            let r = IVec3::new(
                params.get_one_int("nx", 1)?,
                params.get_one_int("ny", 1)?,
                params.get_one_int("nz", 1)?,
            );
            if r.cmplt(IVec3::ONE).any() || r.as_i64vec3().element_product() > (1 << 31) {
                return Err(SceneError::at(
                    &at("nx"),
                    format!("{what}: the grid resolution {r} is not valid"),
                ));
            }
            Ok(r)
        };
        let count = |v: usize, r: IVec3, p: &str| -> SceneResult<()> {
            let n = r.as_i64vec3().element_product() as usize;
            if v != n {
                return Err(SceneError::at(
                    &at(p),
                    format!(
                        "{what}: \"{p}\" has {v} values; expected nx*ny*nz = {}*{}*{} = {n}",
                        r.x, r.y, r.z
                    ),
                ));
            }
            Ok(())
        };
        let scale = params.get_one_float("scale", 1.0)?;
        let non_negative = |v: f32, p: &str| -> SceneResult<()> {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(SceneError::at(
                    &at(p),
                    format!("{what}: \"{p}\" must be finite and non-negative (got {v})"),
                ));
            }
            Ok(())
        };
        non_negative(scale, "scale")?;
        let phase = self.phase_function(params, loc)?;
        let medium = match class {
            "rgbgrid" => {
                let r = res()?;
                let b = bounds()?;
                let grid = |p: &str| -> SceneResult<Option<RgbGrid>> {
                    let v = params.get_rgbs(p)?;
                    if v.is_empty() {
                        return Ok(None);
                    }
                    count(v.len(), r, p)?;
                    if v.iter().flatten().any(|c| !(*c >= 0.0 && c.is_finite())) {
                        return Err(SceneError::at(
                            &at(p),
                            format!("{what}: \"{p}\" has a negative or non-finite value"),
                        ));
                    }
                    RgbGrid::new(&v, r)
                        .map(Some)
                        .map_err(|e| SceneError::at(&at(p), format!("{what}: {e}")))
                };
                let (sa, ss, le) = (grid("sigma_a")?, grid("sigma_s")?, grid("Le")?);
                if sa.is_none() && ss.is_none() {
                    return Err(SceneError::at(
                        loc,
                        format!("{what} needs \"rgb sigma_a\" and/or \"rgb sigma_s\""),
                    ));
                }
                if le.is_some() && sa.is_none() {
                    return Err(SceneError::at(
                        &at("Le"),
                        format!("{what}: \"Le\" needs \"sigma_a\" (emission is sigma_a Le)"),
                    ));
                }
                let le_scale = params.get_one_float("Lescale", 1.0)?;
                non_negative(le_scale, "Lescale")?;
                self.check_unused(params, &what)?;
                medium::Medium::Rgb(Box::new(RgbGridMedium::new(
                    world_from_medium,
                    b,
                    sa,
                    ss,
                    scale,
                    le,
                    le_scale,
                    phase,
                )))
            }
            _ => {
                let sigma_a = self
                    .spectrum(params, "sigma_a", SpectrumKind::Unbounded)?
                    .unwrap_or(Spectrum::Constant(1.0));
                let sigma_s = self
                    .spectrum(params, "sigma_s", SpectrumKind::Unbounded)?
                    .unwrap_or(Spectrum::Constant(1.0));
                let t_offset = params.get_one_float(
                    "temperatureoffset",
                    params.get_one_float("temperaturecutoff", 0.0)?,
                )?;
                let t_scale = params.get_one_float("temperaturescale", 1.0)?;
                let (density, emission, le_scale) = match class {
                    "uniformgrid" => {
                        let r = res()?;
                        let b = bounds()?;
                        let d = params.get_floats("density")?;
                        if d.is_empty() {
                            return Err(SceneError::at(
                                loc,
                                format!("{what} needs \"float density\" values"),
                            ));
                        }
                        count(d.len(), r, "density")?;
                        let mk = |v: Vec<f32>, p: &str| {
                            grid_density(v, r, b)
                                .map_err(|e| SceneError::at(&at(p), format!("{what}: {e}")))
                        };
                        let density = Density::Grid(mk(d, "density")?);
                        let temp = params.get_floats("temperature")?;
                        let le = self.spectrum(params, "Le", SpectrumKind::Illuminant)?;
                        if le.is_some() && !temp.is_empty() {
                            return Err(SceneError::at(
                                &at("temperature"),
                                format!("{what}: both \"Le\" and \"temperature\" were given"),
                            ));
                        }
                        let mut le_norm = 1.0;
                        let emission = if !temp.is_empty() {
                            count(temp.len(), r, "temperature")?;
                            Emission::Blackbody {
                                temperature: Temperature::Grid(mk(temp, "temperature")?),
                                offset: t_offset,
                                scale: t_scale,
                            }
                        } else {
                            match le {
                                Some(le) if le.max_value() > 0.0 => {
                                    le_norm = photometric_scale(&le, "\"Le\"", &at("Le"))?;
                                    Emission::Spectrum(le)
                                }
                                _ => Emission::None,
                            }
                        };
                        let ls = params.get_floats("Lescale")?;
                        let le_scale = match ls.len() {
                            0 => EmissionScale::Constant(le_norm),
                            1 => EmissionScale::Constant(ls[0] * le_norm),
                            n => {
                                count(n, r, "Lescale")?;
                                EmissionScale::Grid(mk(
                                    ls.iter().map(|v| v * le_norm).collect(),
                                    "Lescale",
                                )?)
                            }
                        };
                        (density, emission, le_scale)
                    }
                    "cloud" => {
                        let c = CloudDensity {
                            density: params.get_one_float("density", 1.0)?,
                            wispiness: params.get_one_float("wispiness", 1.0)?,
                            frequency: params.get_one_float("frequency", 5.0)?,
                            bounds: bounds()?,
                        };
                        (
                            Density::Cloud(c),
                            Emission::None,
                            EmissionScale::Constant(0.0),
                        )
                    }
                    _ => {
                        // nanovdb
                        let file = params.get_one_string("filename", "")?;
                        if file.is_empty() {
                            return Err(SceneError::at(
                                loc,
                                format!("{what} needs a \"string filename\""),
                            ));
                        }
                        let path = self.base_dir.join(&file);
                        let gridname = params.get_one_string("gridname", "density")?;
                        let tname = params.get_one_string("temperaturename", "temperature")?;
                        let err =
                            |e: String| SceneError::at(&at("filename"), format!("{what}: {e}"));
                        // A .vdb file is read as OpenVDB (a prism extension; pbrt-v4 reads
                        // NanoVDB only), anything else as NanoVDB.
                        let is_vdb = path
                            .extension()
                            .is_some_and(|e| e.eq_ignore_ascii_case("vdb"));
                        let (density, temp) = if is_vdb {
                            let f = VdbFile::open(&path).map_err(|e| err(e.to_string()))?;
                            (
                                f.float_grid(&gridname).map_err(|e| err(e.to_string()))?,
                                f.float_grid_if_present(&tname)
                                    .map_err(|e| err(e.to_string()))?,
                            )
                        } else {
                            let f = NanoVdbFile::open(&path).map_err(|e| err(e.to_string()))?;
                            (
                                f.float_grid(&gridname).map_err(|e| err(e.to_string()))?,
                                f.float_grid_if_present(&tname)
                                    .map_err(|e| err(e.to_string()))?,
                            )
                        };
                        let le_scale = params.get_one_float("Lescale", 1.0)?;
                        non_negative(le_scale, "Lescale")?;
                        let emission = match temp {
                            Some(t) => Emission::Blackbody {
                                temperature: Temperature::NanoVdb(Box::new(t)),
                                offset: t_offset,
                                scale: t_scale,
                            },
                            None => Emission::None,
                        };
                        (
                            Density::NanoVdb(Box::new(density)),
                            emission,
                            EmissionScale::Constant(le_scale),
                        )
                    }
                };
                self.check_unused(params, &what)?;
                medium::Medium::Density(Box::new(DensityMedium::new(DensityMediumDesc {
                    world_from_medium,
                    density,
                    sigma_a,
                    sigma_s,
                    sigma_scale: scale,
                    emission,
                    le_scale,
                    phase,
                })))
            }
        };
        Ok(medium)
    }
}
