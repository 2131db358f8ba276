//! Lights: LightSource and AreaLightSource (pbrt-v4 `Light::Create`), with pbrt-v4's
//! photometric normalisation.

use super::*;
use crate::geometry::Frame;
use crate::light::infinite::pbrt_illuminance;
use crate::light::{
    DistantLight, EnvMapping, ImageInfiniteLight, MovingLight, SpotLight, UniformInfiniteLight,
};
use glam::Mat4;

/// sRGB's transfer function, decoding to linear (8-bit images are sRGB-encoded).
fn srgb_decode(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The colour space's standard illuminant, D65.
fn d65() -> Spectrum {
    Spectrum::Dense(Arc::new(std_illuminant_d65().clone()), 1.0)
}

impl Builder {
    pub(super) fn light_source_from(
        &mut self,
        class: &str,
        params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        let Some(motion) = self.ctm_motion() else {
            return self.static_light(class, params, loc);
        };
        // A moving light (beyond pbrt-v4, which uses the start transform): made in light
        // space, placed at each sample's time.
        if class == "infinite" {
            return Err(self.unsupported(loc, "a moving infinite light"));
        }
        let first = self.lights.len();
        self.in_object_space(|b| b.static_light(class, params, loc))?;
        for light in &mut self.lights[first..] {
            *light = Light::Moving(Arc::new(MovingLight {
                world_from_light: motion.clone(),
                light: light.clone(),
            }));
        }
        Ok(())
    }

    /// A light under the CTM's first keyframe.
    fn static_light(&mut self, class: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        match class {
            "point" => {
                let i = self
                    .spectrum(&params, "I", SpectrumKind::Illuminant)?
                    .unwrap_or_else(|| {
                        Spectrum::Dense(Arc::new(std_illuminant_d65().clone()), 1.0)
                    });
                let mut scale = params.get_one_float("scale", 1.0)?;
                let from = params.get_one_point3("from", [0.0; 3])?;
                let power = params.get_one_float("power", -1.0)?;
                self.check_unused(&params, "LightSource \"point\"")?;
                scale *= photometric_scale(
                    &i,
                    "the point light's \"I\"",
                    &params.loc_of("I").unwrap_or(loc.clone()),
                )?;
                if power > 0.0 {
                    // pbrt-v4: a unit-luminance isotropic source of intensity k emits 4 pi k.
                    scale *= power / (4.0 * std::f32::consts::PI);
                }
                let p = self.ctm().point(v3(from));
                self.lights.push(Light::Point(PointLight { p, i, scale }));
                Ok(())
            }
            "spot" => self.spot_light(params, loc),
            "distant" => self.distant_light(params, loc),
            "infinite" => self.infinite_light(params, loc),
            "goniometric" | "projection" => {
                Err(self.unsupported(loc, &format!("LightSource \"{class}\"")))
            }
            other => self.unknown_type(
                "light",
                other,
                &["point", "spot", "distant", "infinite"],
                loc,
            ),
        }
    }

    /// pbrt-v4 `SpotLight::Create`: the cone's axis runs from `from` to `to`.
    fn spot_light(&mut self, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        let i = self.illuminant_or_d65(&params, "I")?;
        let mut scale = params.get_one_float("scale", 1.0)?;
        let cone_angle = params.get_one_float("coneangle", 30.0)?;
        let cone_delta = params.get_one_float("conedeltaangle", 5.0)?;
        let from = v3(params.get_one_point3("from", [0.0; 3])?);
        let to = v3(params.get_one_point3("to", [0.0, 0.0, 1.0])?);
        let power = params.get_one_float("power", -1.0)?;
        self.check_unused(&params, "LightSource \"spot\"")?;
        let dir = (to - from).normalize_or_zero();
        if dir == Vec3::ZERO || !dir.is_finite() {
            return Err(SceneError::at(loc, "spot light: \"from\" equals \"to\""));
        }
        if !(0.0..=180.0).contains(&cone_angle) {
            return Err(SceneError::at(
                &params.loc_of("coneangle").unwrap_or(loc.clone()),
                format!("spot light \"coneangle\" {cone_angle} must be in [0, 180] degrees"),
            ));
        }
        // pbrt-v4 takes the cosine of `coneangle - conedeltaangle` as it is, so a delta
        // above the cone angle (a small cone with the default delta of 5) starts the
        // falloff at |coneangle - delta|, which is what prism does. Beyond twice the cone
        // angle pbrt-v4's falloff would invert (dark inside the cone, full intensity
        // outside it), and a negative delta fails its check: those are clamped here.
        let mut start = (cone_angle - cone_delta).abs();
        if cone_delta < 0.0 || start > cone_angle {
            start = (cone_angle - cone_delta).clamp(0.0, cone_angle);
            self.warn(
                &params.loc_of("conedeltaangle").unwrap_or(loc.clone()),
                format!(
                    "spot light: \"conedeltaangle\" {cone_delta} outside [0, 2 coneangle \
                     = {}]; the falloff starts at {start} degrees",
                    2.0 * cone_angle
                ),
            );
        }
        scale *= photometric_scale(
            &i,
            "the spot light's \"I\"",
            &params.loc_of("I").unwrap_or(loc.clone()),
        )?;
        if power > 0.0 {
            let (cs, ce) = (start.to_radians().cos(), cone_angle.to_radians().cos());
            scale *= power / SpotLight::falloff_integral(cs, ce);
        }
        // Light space has +z along the axis (pbrt-v4: Translate(from) * Inverse(dirToZ)).
        let f = Frame::from_z(dir);
        let light_to_from = Transform::from_mat4(Mat4::from_cols(
            f.x.extend(0.0),
            f.y.extend(0.0),
            f.z.extend(0.0),
            from.extend(1.0),
        ))
        .expect("an orthonormal frame is invertible");
        let world_from_light = self.ctm().compose(&light_to_from);
        self.lights.push(Light::Spot(SpotLight::new(
            world_from_light,
            i,
            scale,
            cone_angle,
            start,
        )));
        Ok(())
    }

    /// pbrt-v4 `DistantLight::Create`: light arriving from `from` towards `to`.
    fn distant_light(&mut self, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        let l = self.illuminant_or_d65(&params, "L")?;
        let mut scale = params.get_one_float("scale", 1.0)?;
        let from = v3(params.get_one_point3("from", [0.0; 3])?);
        let to = v3(params.get_one_point3("to", [0.0, 0.0, 1.0])?);
        let illuminance = params.get_one_float("illuminance", -1.0)?;
        self.check_unused(&params, "LightSource \"distant\"")?;
        let w = self.ctm().vector(from - to).normalize_or_zero();
        if w == Vec3::ZERO || !w.is_finite() {
            return Err(SceneError::at(loc, "distant light: \"from\" equals \"to\""));
        }
        scale *= photometric_scale(
            &l,
            "the distant light's \"L\"",
            &params.loc_of("L").unwrap_or(loc.clone()),
        )?;
        if illuminance > 0.0 {
            // A unit-luminance distant light gives illuminance 1 on a surface facing it.
            scale *= illuminance;
        }
        self.lights.push(Light::Distant(DistantLight {
            w,
            l,
            scale,
            scene_center: glam::Vec3::ZERO,
            scene_radius: 0.0,
        }));
        Ok(())
    }

    /// pbrt-v4's "infinite" light: uniform (`L`, default the illuminant) or an
    /// environment image (`filename`), oriented by the CTM.
    fn infinite_light(&mut self, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        let l = self.spectrum(&params, "L", SpectrumKind::Illuminant)?;
        let mut scale = params.get_one_float("scale", 1.0)?;
        let filename = params.get_one_string("filename", "")?;
        let illuminance = params.get_one_float("illuminance", -1.0)?;
        if params.has("portal") {
            return Err(self.unsupported(
                &params.loc_of("portal").unwrap_or(loc.clone()),
                "an infinite light's \"portal\"",
            ));
        }
        let world_from_light = self.ctm();
        if filename.is_empty() {
            self.check_unused(&params, "LightSource \"infinite\"")?;
            let l = l.unwrap_or_else(d65);
            scale *= photometric_scale(
                &l,
                "the infinite light's \"L\"",
                &params.loc_of("L").unwrap_or(loc.clone()),
            )?;
            if illuminance > 0.0 {
                // Uniform radiance L gives illuminance pi L on any surface.
                scale *= illuminance / std::f32::consts::PI;
            }
            self.lights
                .push(Light::UniformInfinite(UniformInfiniteLight {
                    l,
                    scale,
                    scene_center: glam::Vec3::ZERO,
                    scene_radius: 0.0,
                }));
            return Ok(());
        }
        let file_loc = params.loc_of("filename").unwrap_or(loc.clone());
        if l.is_some() {
            return Err(SceneError::at(
                loc,
                "infinite light: \"L\" and \"filename\" cannot both be given",
            ));
        }
        let mapping_name = params.get_one_string("mapping", "")?;
        let mapping_loc = params.loc_of("mapping").unwrap_or(loc.clone());
        self.check_unused(&params, "LightSource \"infinite\"")?;
        let path = self.base_dir.join(&filename);
        let loaded = crate::imageio::read_image(&path)
            .map_err(|e| SceneError::at(&file_loc, e.to_string()))?;
        let mut image = loaded.image;
        if loaded.encoded {
            for p in &mut image.pixels {
                *p = p.map(srgb_decode);
            }
        }
        let (w, h) = (image.width, image.height);
        let mapping = match mapping_name.as_str() {
            "" if w == h => EnvMapping::EqualArea,
            "" if w == 2 * h => EnvMapping::Equirect,
            "" => {
                return Err(SceneError::at(
                    &file_loc,
                    format!(
                        "{filename}: a {w}x{h} environment map is neither square (equal-area) \
                         nor 2:1 (lat-long); give \"string mapping\""
                    ),
                ))
            }
            "equalarea" if w == h => EnvMapping::EqualArea,
            "equalarea" => {
                return Err(SceneError::at(
                    &file_loc,
                    format!(
                        "{filename}: an equal-area environment map must be square, not {w}x{h}"
                    ),
                ))
            }
            "equirect" => EnvMapping::Equirect,
            other => {
                return Err(SceneError::at(
                    &mapping_loc,
                    format!("unknown environment mapping \"{other}\" (known: equalarea, equirect)"),
                ))
            }
        };
        // The image's RGB is an illuminant spectrum: scale it to 1 nit per unit RGB.
        scale *= photometric_scale(&d65(), "the illuminant", loc)?;
        if illuminance > 0.0 {
            let k_e = pbrt_illuminance(&image, mapping) as f32;
            if !(k_e > 0.0) || !k_e.is_finite() {
                return Err(SceneError::at(
                    &params.loc_of("illuminance").unwrap_or(loc.clone()),
                    format!("{filename}: the map's upper hemisphere is black, so \"illuminance\" cannot scale it"),
                ));
            }
            scale *= illuminance / k_e;
        }
        self.lights
            .push(Light::ImageInfinite(Arc::new(ImageInfiniteLight::new(
                world_from_light,
                &image,
                mapping,
                scale,
            ))));
        Ok(())
    }

    /// An illuminant spectrum parameter, by default the colour space's illuminant (D65).
    fn illuminant_or_d65(&self, params: &ParamSet, name: &str) -> SceneResult<Spectrum> {
        Ok(self
            .spectrum(params, name, SpectrumKind::Illuminant)?
            .unwrap_or_else(d65))
    }

    /// Area lights for a new shape entity, one per triangle / sphere.
    pub(super) fn area_lights_for(&mut self, shapes: &[ShapeRef]) -> SceneResult<Option<u32>> {
        let Some((class, params, loc)) = self.gs.area_light.clone() else {
            return Ok(None);
        };
        if class != "diffuse" {
            return Err(SceneError::at(
                &loc,
                format!("unsupported area light \"{class}\" (prism has \"diffuse\")"),
            ));
        }
        let l = self
            .spectrum(&params, "L", SpectrumKind::Illuminant)?
            .unwrap_or_else(|| Spectrum::Dense(Arc::new(std_illuminant_d65().clone()), 1.0));
        let mut scale = params.get_one_float("scale", 1.0)?;
        let two_sided = params.get_one_bool("twosided", false)?;
        let power = params.get_one_float("power", -1.0)?;
        if params.has("filename") {
            return Err(self.unsupported(
                &params.loc_of("filename").unwrap_or(loc.clone()),
                "image area lights",
            ));
        }
        self.check_unused(&params, "AreaLightSource \"diffuse\"")?;
        scale *= photometric_scale(
            &l,
            "the area light's \"L\"",
            &params.loc_of("L").unwrap_or(loc.clone()),
        )?;
        let first = self.lights.len() as u32;
        for &s in shapes {
            let mut k = scale;
            if power > 0.0 {
                // pbrt-v4 sets each shape's radiance so that shape emits `power`:
                // phi = pi (2 if two-sided) area L.
                let sides = if two_sided { 2.0 } else { 1.0 };
                k *= power / (std::f32::consts::PI * sides * self.shapes.area(s));
            }
            self.lights.push(Light::DiffuseArea(DiffuseAreaLight::new(
                &self.shapes,
                s,
                l.clone(),
                k,
                two_sided,
            )));
        }
        Ok(Some(first))
    }
}
