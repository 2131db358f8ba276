//! Materials (pbrt-v4 `Material::Create` and each material's `Create`), with textures
//! wherever pbrt-v4 takes them.

use super::*;
use crate::material::{
    CoatedConductor, CoatedDiffuse, LayerParams, MixMaterial, Perturbation, Perturbed,
};
use crate::sampling::rng::hash;
use crate::spectrum::dispersion::IorModel;
use crate::texture::{ColorEncoding, SpectrumTexture};

const MATERIALS: &[&str] = &[
    "diffuse",
    "conductor",
    "dielectric",
    "thindielectric",
    "diffusetransmission",
    "coateddiffuse",
    "coatedconductor",
    "mix",
    "interface",
];

fn constant(v: f32) -> SpectrumTexture {
    SpectrumTexture::Constant(Spectrum::Constant(v))
}

/// A dielectric's index of refraction as the scene gives it.
enum Eta {
    Constant(f32),
    /// n(lambda).
    Dispersive(Spectrum),
}

/// pbrt-v4's default conductor: copper's (eta, k).
fn copper() -> (SpectrumTexture, SpectrumTexture) {
    (
        named_spectrum("metal-Cu-eta")
            .expect("registry has copper")
            .into(),
        named_spectrum("metal-Cu-k")
            .expect("registry has copper")
            .into(),
    )
}

impl Builder {
    pub(super) fn material_from(
        &mut self,
        class: &str,
        params: &ParamSet,
        loc: &Loc,
    ) -> SceneResult<Material> {
        let m = self.material_class(class, params, loc)?;
        // pbrt-v4 loads every material's "normalmap" (a missing file is an error), and
        // "mix" and "interface" then ignore it; only the scattering materials read
        // "displacement", so on those two it stays unused and is reported as such.
        let filename = params.get_one_string("normalmap", "")?;
        let map_loc = params.loc_of("normalmap").unwrap_or_else(|| loc.clone());
        let map = if filename.is_empty() {
            None
        } else {
            Some(self.texture_image(&filename, Some(ColorEncoding::Linear), &map_loc)?)
        };
        if matches!(m, Material::Mix(_) | Material::Interface) {
            if map.is_some() {
                self.warn(
                    &map_loc,
                    format!("Material \"{class}\" ignores \"normalmap\" (as pbrt-v4 does)"),
                );
            }
            return Ok(m);
        }
        let displacement = match params.get_float_or_texture("displacement")? {
            None => None,
            Some(_) => Some(self.float_tex(params, "displacement", 0.0)?),
        };
        let by = if let Some(image) = map {
            Perturbation::normal_map(image)
        } else if let Some(d) = displacement {
            Perturbation::Bump(d)
        } else {
            return Ok(m);
        };
        Ok(Material::Perturbed(Box::new(Perturbed { base: m, by })))
    }

    fn material_class(
        &mut self,
        class: &str,
        params: &ParamSet,
        loc: &Loc,
    ) -> SceneResult<Material> {
        Ok(match class {
            "diffuse" => Material::Diffuse {
                reflectance: self
                    .spectrum_tex(params, "reflectance", SpectrumKind::Albedo)?
                    .unwrap_or(constant(0.5)),
            },
            "conductor" => Material::Conductor {
                spectra: self.conductor_spectra(params, "", loc)?,
                roughness: self.roughness(params, "")?,
            },
            "dielectric" => {
                let roughness = self.roughness(params, "")?;
                match self.dielectric_eta(params, loc)? {
                    Eta::Constant(eta) => Material::Dielectric { eta, roughness },
                    Eta::Dispersive(eta) => Material::DispersiveDielectric { eta, roughness },
                }
            }
            "thindielectric" => match self.dielectric_eta(params, loc)? {
                Eta::Constant(eta) => Material::ThinDielectric { eta },
                Eta::Dispersive(eta) => Material::DispersiveThinDielectric { eta },
            },
            "diffusetransmission" => Material::DiffuseTransmission {
                reflectance: self
                    .spectrum_tex(params, "reflectance", SpectrumKind::Albedo)?
                    .unwrap_or(constant(0.25)),
                transmittance: self
                    .spectrum_tex(params, "transmittance", SpectrumKind::Albedo)?
                    .unwrap_or(constant(0.25)),
                scale: params.get_one_float("scale", 1.0)?,
            },
            "coateddiffuse" => Material::CoatedDiffuse(Box::new(CoatedDiffuse {
                reflectance: self
                    .spectrum_tex(params, "reflectance", SpectrumKind::Albedo)?
                    .unwrap_or(constant(0.5)),
                roughness: self.roughness(params, "")?,
                eta: self.eta(params, "eta", loc)?,
                layer: self.layer_params(params)?,
            })),
            "coatedconductor" => Material::CoatedConductor(Box::new(CoatedConductor {
                interface_roughness: self.roughness(params, "interface.")?,
                interface_eta: self.eta(params, "interface.eta", loc)?,
                conductor: self.conductor_spectra(params, "conductor.", loc)?,
                conductor_roughness: self.roughness(params, "conductor.")?,
                layer: self.layer_params(params)?,
            })),
            "mix" => self.mix_material(params, loc)?,
            // pbrt-v4: "" and "none" mean no material, a surface light passes straight through.
            "interface" | "none" | "" => Material::Interface,
            "hair" | "measured" | "subsurface" => {
                return Err(self.unsupported(loc, &format!("Material \"{class}\"")));
            }
            other => {
                return Err(SceneError::at(
                    loc,
                    format!(
                        "unknown material type \"{other}\" (prism has {})",
                        MATERIALS.join(", ")
                    ),
                ))
            }
        })
    }

    /// `roughness` / `uroughness` / `vroughness` (float or texture, default 0) and
    /// `remaproughness`, with an optional prefix (`interface.`, `conductor.`).
    fn roughness(&self, params: &ParamSet, prefix: &str) -> SceneResult<Roughness> {
        let p = |n: &str| format!("{prefix}{n}");
        let r = self.float_tex(params, &p("roughness"), 0.0)?;
        let u = if params.has(&p("uroughness")) {
            self.float_tex(params, &p("uroughness"), 0.0)?
        } else {
            r.clone()
        };
        let v = if params.has(&p("vroughness")) {
            self.float_tex(params, &p("vroughness"), 0.0)?
        } else {
            r
        };
        Ok(Roughness {
            u,
            v,
            remap: params.get_one_bool("remaproughness", true)?,
        })
    }

    /// A conductor's `eta`/`k` (default copper) or `reflectance`; `prefix` applies to
    /// eta and k (coatedconductor's `conductor.eta`), not to reflectance, as in pbrt-v4.
    fn conductor_spectra(
        &mut self,
        params: &ParamSet,
        prefix: &str,
        loc: &Loc,
    ) -> SceneResult<ConductorSpectra> {
        let (eta_name, k_name) = (format!("{prefix}eta"), format!("{prefix}k"));
        if let Some(r) = self.spectrum_tex(params, "reflectance", SpectrumKind::Albedo)? {
            if params.has(&eta_name) || params.has(&k_name) {
                return Err(SceneError::at(
                    loc,
                    format!("give either \"reflectance\" or \"{eta_name}\"/\"{k_name}\", not both"),
                ));
            }
            return Ok(ConductorSpectra::Reflectance(r));
        }
        let (cu_eta, cu_k) = copper();
        Ok(ConductorSpectra::EtaK {
            eta: self
                .spectrum_tex(params, &eta_name, SpectrumKind::Unbounded)?
                .unwrap_or(cu_eta),
            k: self
                .spectrum_tex(params, &k_name, SpectrumKind::Unbounded)?
                .unwrap_or(cu_k),
        })
    }

    /// The IOR of `dielectric` and `thindielectric`: pbrt-v4's `eta` (a float or any
    /// spectrum, default 1.5), or one of prism's dispersion models: `cauchyA`
    /// (required), `cauchyB`, `cauchyC`; `abbe` with `eta` as n_d; `sellmeier`
    /// (B1 B2 B3 C1 C2 C3, C in µm²). A constant spectrum is a constant IOR.
    fn dielectric_eta(&self, params: &ParamSet, loc: &Loc) -> SceneResult<Eta> {
        let at = |n: &str| params.loc_of(n).unwrap_or_else(|| loc.clone());
        let cauchy = ["cauchyA", "cauchyB", "cauchyC"];
        let given: Vec<&str> = ["eta", "abbe", "sellmeier"]
            .into_iter()
            .chain(cauchy)
            .filter(|n| params.has(n))
            .collect();
        let form = |n: &str| match n {
            "eta" => "eta",
            "abbe" => "abbe",
            "sellmeier" => "sellmeier",
            _ => "cauchy",
        };
        let mut forms: Vec<&str> = given.iter().map(|n| form(n)).collect();
        forms.dedup();
        // `abbe` takes `eta` as n_d; every other pair of forms conflicts.
        if forms.len() > 1 && forms != ["eta", "abbe"] {
            return Err(SceneError::at(
                &at(given[1]),
                format!(
                    "\"{}\" and \"{}\" both give the index of refraction: use one form \
                     (\"eta\"; \"abbe\" with \"float eta\" as n_d; \"cauchyA\"/\"cauchyB\"/\"cauchyC\"; \"sellmeier\")",
                    given[0], given[1]
                ),
            ));
        }
        let model = match forms.last().copied() {
            None | Some("eta") => return self.eta_param(params, "eta", loc),
            Some("abbe") => {
                let n_d = match self.eta_param(params, "eta", loc)? {
                    Eta::Constant(n) => n,
                    Eta::Dispersive(_) => {
                        return Err(SceneError::at(
                            &at("eta"),
                            "with \"abbe\", \"eta\" is n_d: a float, not a spectrum",
                        ))
                    }
                };
                let v_d = params.get_one_float("abbe", 0.0)?;
                if v_d.is_nan() || v_d <= 0.0 || n_d.is_nan() || n_d <= 1.0 {
                    return Err(SceneError::at(
                        &at("abbe"),
                        format!("\"abbe\" {v_d} needs a positive Abbe number and n_d (\"eta\") {n_d} above 1"),
                    ));
                }
                IorModel::abbe(n_d as f64, v_d as f64)
            }
            Some("sellmeier") => {
                let v = params.get_floats("sellmeier")?;
                if v.len() != 6 {
                    return Err(SceneError::at(
                        &at("sellmeier"),
                        format!(
                            "\"sellmeier\" takes 6 values (B1 B2 B3 C1 C2 C3), not {}",
                            v.len()
                        ),
                    ));
                }
                let v: Vec<f64> = v.iter().map(|&x| x as f64).collect();
                IorModel::Sellmeier {
                    b: [v[0], v[1], v[2]],
                    c: [v[3], v[4], v[5]],
                }
            }
            Some(_) => {
                if !params.has("cauchyA") {
                    return Err(SceneError::at(
                        &at(given[0]),
                        "a Cauchy index of refraction needs \"cauchyA\"",
                    ));
                }
                let f = |n| params.get_one_float(n, 0.0).map(|v| v as f64);
                IorModel::Cauchy {
                    a: f("cauchyA")?,
                    b: f("cauchyB")?,
                    c: f("cauchyC")?,
                }
            }
        };
        let name = given.last().copied().unwrap_or("eta");
        model.to_spectrum().map(Eta::Dispersive).ok_or_else(|| {
            SceneError::at(
                &at(name),
                "this index of refraction is not finite and positive over 360-830 nm",
            )
        })
    }

    /// `eta` (default 1.5) as pbrt-v4 gives it: a float or a spectrum.
    fn eta_param(&self, params: &ParamSet, name: &str, loc: &Loc) -> SceneResult<Eta> {
        if !matches!(
            params.iter().find(|p| p.name == name).map(|p| p.ty),
            Some(ParamType::Spectrum | ParamType::Rgb | ParamType::Blackbody)
        ) {
            return self.eta(params, name, loc).map(Eta::Constant);
        }
        let s = self
            .spectrum(params, name, SpectrumKind::Unbounded)?
            .expect("the parameter is present");
        Ok(match params.get_spectrum(name)? {
            Some(SpectrumValue::Sampled(p)) if p.iter().all(|q| q.1 == p[0].1) => {
                Eta::Constant(p[0].1)
            }
            _ => match s {
                Spectrum::Constant(c) => Eta::Constant(c),
                s => Eta::Dispersive(s),
            },
        })
    }

    /// A dielectric IOR (default 1.5): a float, or a spectrum that is constant over
    /// wavelength; the coated materials' coatings are not dispersive in prism.
    fn eta(&self, params: &ParamSet, name: &str, loc: &Loc) -> SceneResult<f32> {
        let dispersion = || {
            self.unsupported(
                &params.loc_of(name).unwrap_or_else(|| loc.clone()),
                &format!("a wavelength-dependent \"{name}\" (dispersion)"),
            )
        };
        match params.iter().find(|p| p.name == name).map(|p| p.ty) {
            None => Ok(1.5),
            Some(ParamType::Float) => Ok(params.get_floats(name)?.first().copied().unwrap_or(1.5)),
            Some(ParamType::Texture) => Err(SceneError::at(
                &params.loc_of(name).unwrap_or_else(|| loc.clone()),
                format!("\"{name}\" cannot be a texture (pbrt-v4 takes a float or a spectrum)"),
            )),
            Some(_) => match params.get_spectrum(name)? {
                Some(SpectrumValue::Sampled(p)) if p.iter().all(|q| q.1 == p[0].1) => Ok(p[0].1),
                Some(SpectrumValue::Named(n)) => match named_spectrum(&n) {
                    Some(Spectrum::Constant(c)) => Ok(c),
                    _ => Err(dispersion()),
                },
                _ => Err(dispersion()),
            },
        }
    }

    /// The shared parameters of the two layered materials.
    fn layer_params(&mut self, params: &ParamSet) -> SceneResult<LayerParams> {
        let positive = |name: &str, default: i32| -> SceneResult<u32> {
            let v = params.get_one_int(name, default)?;
            if v < 1 {
                return Err(SceneError::at(
                    &params
                        .loc_of(name)
                        .expect("a read parameter has a location"),
                    format!("\"{name}\" must be at least 1"),
                ));
            }
            Ok(v as u32)
        };
        Ok(LayerParams {
            thickness: self.float_tex(params, "thickness", 0.01)?,
            albedo: self
                .spectrum_tex(params, "albedo", SpectrumKind::Albedo)?
                .unwrap_or(constant(0.0)),
            g: self.float_tex(params, "g", 0.0)?,
            max_depth: positive("maxdepth", 10)?,
            n_samples: positive("nsamples", 1)?,
        })
    }

    /// `mix`: two named materials and the probability `amount` of the second.
    fn mix_material(&mut self, params: &ParamSet, loc: &Loc) -> SceneResult<Material> {
        let names = params.get_strings("materials")?;
        let at = params.loc_of("materials").unwrap_or_else(|| loc.clone());
        if names.len() != 2 {
            return Err(SceneError::at(
                &at,
                "mix needs \"string materials\" with two named materials",
            ));
        }
        let mut idx = [0u32; 2];
        for (i, n) in names.iter().enumerate() {
            idx[i] = *self.named_materials.get(n).ok_or_else(|| {
                SceneError::at(&at, format!("named material \"{n}\" not defined"))
            })?;
        }
        let amount = self.float_tex(params, "amount", 0.5)?;
        Ok(Material::Mix(Box::new(MixMaterial {
            materials: idx.map(|i| self.materials[i as usize].clone()),
            amount,
            salt: hash(&[idx[0] as u64, idx[1] as u64, self.materials.len() as u64]),
        })))
    }
}
