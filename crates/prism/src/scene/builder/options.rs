//! The scene-wide options read at the end: Film, Camera, Sampler, PixelFilter and
//! Integrator, with pbrt-v4's defaults.

use super::*;

impl Builder {
    pub(super) fn finish(mut self) -> SceneResult<Loaded> {
        let eof = Loc::new("<end of input>", 0, 0);
        if let Some((_, loc, block)) = self.stack.last() {
            let end = match block {
                Block::Attribute => "AttributeEnd",
                Block::Transform => "TransformEnd",
                Block::Object => "ObjectEnd",
            };
            return Err(SceneError::at(
                loc,
                format!("{} without a matching {end}", block.begin()),
            ));
        }
        let cam = self.camera.clone().unwrap_or(CameraDesc {
            name: "perspective".into(),
            params: ParamSet::new(),
            camera_from_world: TransformSet::fixed(Transform::IDENTITY, 2),
            loc: eof.clone(),
        });

        // Film.
        let (film_name, film_params, film_loc) =
            self.film
                .clone()
                .unwrap_or(("rgb".into(), ParamSet::new(), eof.clone()));
        if film_name != "rgb" && film_name != "spectral" {
            if film_name != "gbuffer" {
                return Err(SceneError::at(
                    &film_loc,
                    format!("unknown film \"{film_name}\" (prism has \"rgb\", \"spectral\")"),
                ));
            }
            // Surveying, the scene is read on as if the film were "rgb".
            self.on_unsupported(self.unsupported(&film_loc, &format!("Film \"{film_name}\"")))?;
        }
        let xres = film_params.get_one_int("xresolution", 1280)?;
        let yres = film_params.get_one_int("yresolution", 720)?;
        if xres <= 0 || yres <= 0 {
            return Err(SceneError::at(
                &film_loc,
                "film resolution must be positive",
            ));
        }
        let filename = PathBuf::from(film_params.get_one_string("filename", "pbrt.exr")?);
        let iso = film_params.get_one_float("iso", 100.0)?;
        let max_component = film_params.get_one_float("maxcomponentvalue", f32::INFINITY)?;
        // prism extension: splat samples over the filter's footprint (Mitsuba's film).
        let splat = film_params.get_one_bool("splat", false)?;
        if splat && film_name == "spectral" {
            return Err(SceneError::at(
                &film_params.loc_of("splat").unwrap_or(film_loc.clone()),
                "\"splat\" is for Film \"rgb\" only",
            ));
        }
        let sensor = film_params.get_one_string("sensor", "cie1931")?;
        if sensor != "cie1931" {
            return Err(self.unsupported(
                &film_params.loc_of("sensor").unwrap_or(film_loc.clone()),
                &format!("sensor \"{sensor}\""),
            ));
        }
        let wb = film_params.get_one_float("whitebalance", 0.0)?;
        if wb != 0.0 {
            return Err(self.unsupported(
                &film_params
                    .loc_of("whitebalance")
                    .unwrap_or(film_loc.clone()),
                "white balancing",
            ));
        }
        let spectral = if film_name == "spectral" {
            Some(self.spectral_film(&film_params, &film_loc)?)
        } else {
            None
        };
        let diagonal_mm = film_params.get_one_float("diagonal", 35.0)?;
        if !(diagonal_mm > 0.0 && diagonal_mm.is_finite()) {
            return Err(SceneError::at(
                &film_params.loc_of("diagonal").unwrap_or(film_loc.clone()),
                format!("\"diagonal\" must be positive (got {diagonal_mm} mm)"),
            ));
        }
        let _ = film_params.get_one_bool("savefp16", true)?;
        let resolution = self.opts.resolution.unwrap_or((xres as u32, yres as u32));
        if resolution.0 == 0 || resolution.1 == 0 {
            return Err(SceneError::new("resolution must be positive"));
        }
        if resolution.0 as u64 * resolution.1 as u64 > MAX_PIXELS {
            return Err(SceneError::at(
                &film_loc,
                format!(
                    "resolution {}x{} exceeds prism's limit of {MAX_PIXELS} pixels",
                    resolution.0, resolution.1
                ),
            ));
        }

        let pixel_bounds = self.pixel_bounds(&film_params, resolution, &film_loc)?;
        self.check_unused(&film_params, "Film \"rgb\"")?;

        // Camera.
        let camera_medium = match self.camera_medium.clone() {
            Some((medium, at)) => self.medium_id("Camera", &medium, Some(&at), &cam.loc)?,
            None => MediumId::VACUUM,
        };
        if !matches!(
            cam.name.as_str(),
            "perspective" | "orthographic" | "realistic" | "spherical"
        ) {
            return Err(SceneError::at(
                &cam.loc,
                format!(
                    "unknown camera \"{}\" (prism has \"perspective\", \"orthographic\", \"realistic\", \"spherical\")",
                    cam.name
                ),
            ));
        }
        let cp = &cam.params;
        let mut shutter_open = cp.get_one_float("shutteropen", 0.0)?;
        let mut shutter_close = cp.get_one_float("shutterclose", 1.0)?;
        // pbrt-v4 scales the image by the shutter's length and stops with an error when
        // it is not positive. prism swaps reversed times, and renders an instantaneous
        // shutter with the default exposure: the image of the scene frozen at that time.
        if shutter_close < shutter_open {
            self.warn(
                &cam.loc,
                format!(
                    "shutterclose {shutter_close} < shutteropen {shutter_open}: swapped \
                     (pbrt-v4 stops with an error)"
                ),
            );
            std::mem::swap(&mut shutter_open, &mut shutter_close);
        }
        let mut exposure_time = shutter_close - shutter_open;
        if exposure_time == 0.0 {
            self.warn(
                &cam.loc,
                format!(
                    "shutteropen = shutterclose = {shutter_open}: the scene is rendered at that \
                     instant with exposure time 1 (pbrt-v4 stops with an error)"
                ),
            );
            exposure_time = 1.0;
        }
        let perspective = cam.name != "orthographic";
        let realistic = if cam.name == "realistic" {
            Some(self.realistic_lens(cp, &cam.loc, diagonal_mm, resolution)?)
        } else {
            None
        };
        let spherical = if cam.name == "spherical" {
            // pbrt-v4 reads a spherical camera's lens and screen parameters and ignores
            // them.
            let _ = cp.get_one_float("lensradius", 0.0)?;
            let _ = cp.get_one_float("focaldistance", 1e30)?;
            let m = cp.get_one_string("mapping", "equalarea")?;
            Some(match m.as_str() {
                "equalarea" => SphericalMapping::EqualArea,
                "equirectangular" => SphericalMapping::EquiRectangular,
                _ => {
                    return Err(SceneError::at(
                        &cp.loc_of("mapping").unwrap_or(cam.loc.clone()),
                        format!(
                            "unknown spherical mapping \"{m}\" (pbrt-v4 has \"equalarea\" and \"equirectangular\")"
                        ),
                    ))
                }
            })
        } else {
            None
        };
        let lens = if realistic.is_some() || spherical.is_some() {
            super::camera::Lens::pinhole()
        } else {
            self.camera_lens(cp, &cam.loc, &cam.name)?
        };
        let mut screen = Camera::default_screen(resolution);
        let frame = cp.get_one_float("frameaspectratio", -1.0)?;
        if frame > 0.0 {
            screen = if frame > 1.0 {
                [-frame, frame, -1.0, 1.0]
            } else {
                [-1.0, 1.0, -1.0 / frame, 1.0 / frame]
            };
        }
        let sw = cp.get_floats("screenwindow")?;
        if !sw.is_empty() {
            if sw.len() != 4 {
                return Err(SceneError::at(
                    &cp.loc_of("screenwindow").unwrap_or(cam.loc.clone()),
                    "\"screenwindow\" needs 4 values",
                ));
            }
            screen = [sw[0], sw[1], sw[2], sw[3]];
        }
        self.check_unused(&cam.params, &format!("Camera \"{}\"", cam.name))?;
        let world_from_camera = cam.camera_from_world.inverse().start();
        let mut camera = if let Some(mapping) = spherical {
            Camera::spherical(world_from_camera, resolution, mapping)
        } else if let Some(lens) = realistic {
            Camera::realistic(world_from_camera, resolution, lens)
        } else if let Some(physical) = &lens.physical {
            // The frame's aspect: the image's, or frameaspectratio's.
            let aspect = (screen[1] - screen[0]) / (screen[3] - screen[2]);
            Camera::physical(world_from_camera, resolution, physical, aspect)
        } else if perspective {
            Camera::perspective(
                world_from_camera,
                resolution,
                lens.fov,
                screen,
                lens.lens_radius,
                lens.focal_distance,
            )
        } else {
            Camera::orthographic(
                world_from_camera,
                resolution,
                screen,
                lens.lens_radius,
                lens.focal_distance,
            )
        };
        camera.aperture = lens.aperture;
        camera.shutter_open = shutter_open;
        camera.shutter_close = shutter_close;
        camera.motion = self
            .motion_of(&cam.camera_from_world.inverse())
            .map(Arc::new);

        let instances = self.finish_instances((shutter_open, shutter_close))?;

        // Sampler.
        let (s_name, s_params, s_loc) =
            self.sampler
                .clone()
                .unwrap_or(("zsobol".into(), ParamSet::new(), eof.clone()));
        let (kind, spp) = match s_name.as_str() {
            "independent" => (
                SamplerKind::Independent,
                s_params.get_one_int("pixelsamples", 4)?,
            ),
            "stratified" => {
                let mut x = s_params.get_one_int("xsamples", 4)?.max(1) as u32;
                let mut y = s_params.get_one_int("ysamples", 4)?.max(1) as u32;
                if let Some(n) = self.opts.spp {
                    // pbrt-v4: the most square factorisation of the requested count.
                    let mut div = (n as f64).sqrt() as u32;
                    while div > 1 && n % div != 0 {
                        div -= 1;
                    }
                    y = div.max(1);
                    x = n.max(1) / y;
                }
                let jitter = s_params.get_one_bool("jitter", true)?;
                (SamplerKind::Stratified { x, y, jitter }, (x * y) as i32)
            }
            "sobol" | "zsobol" | "paddedsobol" | "halton" | "pmj02bn" => {
                let spp = s_params.get_one_int("pixelsamples", 16)?;
                let r = s_params.get_one_string("randomization", "fastowen")?;
                if !matches!(r.as_str(), "fastowen" | "owen") {
                    self.warn(
                        &s_loc,
                        format!("sampler randomization \"{r}\": prism uses Owen scrambling"),
                    );
                }
                if matches!(s_name.as_str(), "halton" | "pmj02bn") {
                    self.warn(&s_loc, format!("sampler \"{s_name}\" is rendered with prism's Owen-scrambled Sobol sampler"));
                }
                (SamplerKind::Sobol, spp)
            }
            other => {
                return Err(SceneError::at(
                    &s_loc,
                    format!("unknown sampler \"{other}\""),
                ));
            }
        };
        let spp = self
            .opts
            .spp
            .map(|n| n as i32)
            .filter(|_| !matches!(kind, SamplerKind::Stratified { .. }))
            .unwrap_or(spp);
        let seed = s_params.get_one_int("seed", self.seed.unwrap_or(0))?;
        let seed = self.opts.seed.unwrap_or(seed as u64);
        self.check_unused(&s_params, &format!("Sampler \"{s_name}\""))?;
        if spp <= 0 {
            return Err(SceneError::at(&s_loc, "pixelsamples must be positive"));
        }

        // Pixel filter.
        let (f_name, f_params, f_loc) =
            self.filter
                .clone()
                .unwrap_or(("gaussian".into(), ParamSet::new(), eof.clone()));
        let radius = |p: &ParamSet, d: f32| -> SceneResult<Vec2> {
            Ok(Vec2::new(
                p.get_one_float("xradius", d)?,
                p.get_one_float("yradius", d)?,
            ))
        };
        let filter = match f_name.as_str() {
            "box" => Filter::Box {
                radius: radius(&f_params, 0.5)?,
            },
            "triangle" => Filter::Triangle {
                radius: radius(&f_params, 2.0)?,
            },
            "gaussian" => Filter::Gaussian {
                radius: radius(&f_params, 1.5)?,
                sigma: f_params.get_one_float("sigma", 0.5)?,
            },
            "mitchell" => Filter::Mitchell {
                radius: radius(&f_params, 2.0)?,
                b: f_params.get_one_float("B", 1.0 / 3.0)?,
                c: f_params.get_one_float("C", 1.0 / 3.0)?,
            },
            "sinc" => Filter::LanczosSinc {
                radius: radius(&f_params, 4.0)?,
                tau: f_params.get_one_float("tau", 3.0)?,
            },
            other => {
                return Err(SceneError::at(
                    &f_loc,
                    format!("unknown pixel filter \"{other}\""),
                ))
            }
        };
        self.check_unused(&f_params, &format!("PixelFilter \"{f_name}\""))?;
        camera.film_margin = (filter.radius() - 0.5).max(glam::Vec2::ZERO);

        // Integrator.
        let (i_name, i_params, i_loc) =
            self.integrator
                .clone()
                .unwrap_or(("volpath".into(), ParamSet::new(), eof.clone()));
        let mut integrator = IntegratorKind::Path;
        match i_name.as_str() {
            "path" => {
                if let Some((medium, at)) = &self.first_medium_use {
                    return Err(SceneError::at(
                        &i_loc,
                        format!(
                            "Integrator \"path\" cannot render participating media (medium \"{medium}\" is used at {at}); use \"volpath\""
                        ),
                    ));
                }
            }
            // Without media volpath converges to the same image as path, which is faster.
            "volpath" => {
                if self.first_medium_use.is_some() {
                    integrator = IntegratorKind::VolPath;
                } else if self.integrator.is_some() {
                    self.warn(&i_loc, "Integrator \"volpath\" is rendered with prism's \"path\" integrator (the scene has no media)");
                }
            }
            "lightpath" => {
                if let Some((medium, at)) = &self.first_medium_use {
                    return Err(SceneError::at(
                        &i_loc,
                        format!(
                            "Integrator \"lightpath\" cannot render participating media (medium \"{medium}\" is used at {at}); use \"volpath\""
                        ),
                    ));
                }
                integrator = IntegratorKind::LightPath;
            }
            "sppm" => integrator = IntegratorKind::Sppm,
            "photonmap" => integrator = IntegratorKind::PhotonMap,
            "volmap" => integrator = IntegratorKind::VolMap,
            "ambientocclusion" | "aov" | "bdpt" | "mlt" | "randomwalk"
            | "simplepath" | "simplevolpath" => {
                // Surveying, the scene is read on as if it asked for "path".
                self.on_unsupported(self.unsupported(&i_loc, &format!("Integrator \"{i_name}\"")))?;
            }
            other => {
                return Err(SceneError::at(
                    &i_loc,
                    format!("unknown integrator \"{other}\" (prism has \"path\", \"volpath\", \"lightpath\", \"sppm\", \"photonmap\", \"volmap\")"),
                ))
            }
        }
        let max_depth = i_params.get_one_int("maxdepth", 5)?.max(0) as u32;
        let photon = self.photon_settings(integrator, &i_params, &i_loc, seed)?;
        let volmap = self.volmap_settings(integrator, &i_params, &i_loc)?;
        let regularize = i_params.get_one_bool("regularize", false)?;
        // prism extension: emissive media as lights for next-event estimation (volpath).
        let volume_lights = i_params.get_one_bool("volumelights", true)?;
        let ls = i_params.get_one_string("lightsampler", "bvh")?;
        match ls.as_str() {
            "power" => {}
            "bvh" | "uniform" => {
                if i_params.has("lightsampler") {
                    self.warn(
                        &i_loc,
                        format!("light sampler \"{ls}\": prism selects lights by power"),
                    );
                }
            }
            _ => {
                return Err(SceneError::at(
                    &i_loc,
                    format!("unknown light sampler \"{ls}\""),
                ))
            }
        }
        if splat && filter.radius().max_element() > (crate::render::MAX_SPLAT / 2 - 1) as f32 {
            return Err(SceneError::at(
                &film_loc,
                format!(
                    "\"splat\" takes pixel filters of radius up to {} pixels",
                    crate::render::MAX_SPLAT / 2 - 1
                ),
            ));
        }
        self.check_unused(&i_params, &format!("Integrator \"{i_name}\""))?;

        let settings = RenderSettings {
            resolution,
            pixel_bounds,
            filename,
            filter,
            sampler: kind,
            spp: spp as u32,
            seed,
            integrator,
            max_depth,
            regularize,
            volume_lights,
            max_component,
            splat,
            exposure: exposure_time * iso / 100.0,
            spectral,
            wavefront: true,
            photon,
            volmap,
        };
        if integrator == IntegratorKind::LightPath {
            // pbrt-v4's limits: camera importance exists for the perspective camera only;
            // prism's own: RGB film, and lights that can start light paths.
            let why = if !camera.has_importance() {
                Some("a perspective camera with a pinhole or a circular lens".to_owned())
            } else if spectral.is_some() {
                Some("Film \"rgb\" (the spectral film is not supported)".to_owned())
            } else {
                self.lights.iter().find(|l| !l.can_sample_le()).map(|l| {
                    format!(
                        "point, spot, distant and area lights only (the scene has {})",
                        l.kind_name()
                    )
                })
            };
            if let Some(why) = why {
                return Err(SceneError::at(
                    &i_loc,
                    format!("Integrator \"lightpath\" needs {why}"),
                ));
            }
        }
        if integrator == IntegratorKind::VolMap && !self.media.is_empty() {
            if let Some(l) = self
                .lights
                .iter()
                .find(|l| !matches!(l, Light::Point(_) | Light::Spot(_) | Light::Distant(_)))
            {
                let msg = format!(
                    "Integrator \"volmap\" maps point, spot and distant lights only: the {} lights surfaces but not the media",
                    l.kind_name()
                );
                self.warn(&i_loc, msg);
            }
        }
        if matches!(integrator, IntegratorKind::Sppm | IntegratorKind::PhotonMap) {
            self.check_photon_scene(&i_name, &i_loc, spectral.is_some())?;
        }
        let mut scene = Scene::new(
            self.shapes,
            self.mesh_info,
            self.analytic_info,
            self.materials,
            self.lights,
            instances,
            camera,
            settings,
        );
        scene.set_media(self.media, camera_medium);
        scene.light_media = vec![MediumId::VACUUM; scene.lights.len()];
        for (i, m) in self.light_media {
            scene.light_media[i] = m;
        }
        Ok(Loaded {
            scene,
            warnings: self.warnings,
            missing: self.missing,
        })
    }

    /// "volmap"'s parameters (prism extension): "integer resolution" (grid vertices
    /// along a medium's longest side) and "float stepsize" (the march's step, world
    /// units; 0 for half a grid cell). Media whose spectrum varies from voxel to voxel
    /// ("rgbgrid") are refused.
    fn volmap_settings(
        &mut self,
        integrator: IntegratorKind,
        params: &ParamSet,
        loc: &Loc,
    ) -> SceneResult<crate::integrator::volmap::VolMapSettings> {
        use crate::integrator::volmap::{VolMapSettings, DEFAULT_RESOLUTION};
        if integrator != IntegratorKind::VolMap {
            return Ok(VolMapSettings::default());
        }
        let res = params.get_one_int("resolution", DEFAULT_RESOLUTION as i32)?;
        if !(2..=1024).contains(&res) {
            return Err(SceneError::at(
                &params.loc_of("resolution").unwrap_or(loc.clone()),
                format!("\"resolution\" must be 2 to 1024 grid vertices (got {res})"),
            ));
        }
        let step = params.get_one_float("stepsize", 0.0)?;
        if !(step >= 0.0 && step.is_finite()) {
            return Err(SceneError::at(
                &params.loc_of("stepsize").unwrap_or(loc.clone()),
                format!("\"stepsize\" must be positive, or 0 for half a grid cell (got {step})"),
            ));
        }
        if self
            .media
            .iter()
            .any(|m| matches!(m, crate::medium::Medium::Rgb(_)))
        {
            return Err(SceneError::at(
                loc,
                "Integrator \"volmap\" renders homogeneous and density-grid media (\"rgbgrid\" is not supported yet)".to_owned(),
            ));
        }
        Ok(VolMapSettings {
            resolution: res as u32,
            step,
        })
    }

    /// The photon integrators' parameters: pbrt-v4's SPPM "photonsperiteration",
    /// "radius" and "seed", and prism's "photonmap" "photons", "radius" and "seed".
    fn photon_settings(
        &mut self,
        integrator: IntegratorKind,
        params: &ParamSet,
        loc: &Loc,
        seed: u64,
    ) -> SceneResult<crate::integrator::photon::sppm::PhotonSettings> {
        use crate::integrator::photon::sppm::{PhotonSettings, VolumeEstimator};
        let progressive = match integrator {
            IntegratorKind::Sppm => true,
            IntegratorKind::PhotonMap => false,
            _ => return Ok(PhotonSettings::default()),
        };
        let count_name = if progressive {
            "photonsperiteration"
        } else {
            "photons"
        };
        let photons = params.get_one_int(count_name, if progressive { -1 } else { 1_000_000 })?;
        if photons == 0 || photons < -1 {
            return Err(SceneError::at(
                &params.loc_of(count_name).unwrap_or(loc.clone()),
                format!("\"{count_name}\" must be positive (or -1: one per pixel)"),
            ));
        }
        let radius = params.get_one_float("radius", 1.0)?;
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(SceneError::at(
                &params.loc_of("radius").unwrap_or(loc.clone()),
                format!("\"radius\" must be positive and finite (got {radius})"),
            ));
        }
        let seed = params.get_one_int("seed", seed as i32)? as u64;
        // prism extension: the photon map seen as it is, direct light included.
        let direct_photons = params.get_one_bool("directphotons", false)?;
        // photonmap: the gather radius from the k nearest photons, at most "radius".
        let nearest = if progressive {
            0
        } else {
            let k = params.get_one_int("nearest", 0)?;
            if k < 0 {
                return Err(SceneError::at(
                    &params.loc_of("nearest").unwrap_or(loc.clone()),
                    format!("\"nearest\" must be 0 (a fixed radius) or positive (got {k})"),
                ));
            }
            k as u32
        };
        // prism extension: how light in media is gathered.
        let volume = match params.get_one_string("volumeestimator", "points")?.as_str() {
            "points" => VolumeEstimator::Points,
            "beams" => VolumeEstimator::Beams,
            other => {
                return Err(SceneError::at(
                    &params.loc_of("volumeestimator").unwrap_or(loc.clone()),
                    format!(
                        "\"volumeestimator\" must be \"points\" or \"beams\" (got \"{other}\")"
                    ),
                ))
            }
        };
        // prism extension: the photon paths per pass that leave beams.
        let beam_paths = params.get_one_int("beampaths", 0)?;
        if beam_paths < 0 {
            return Err(SceneError::at(
                &params.loc_of("beampaths").unwrap_or(loc.clone()),
                format!(
                    "\"beampaths\" must be 0 (every photon path) or positive (got {beam_paths})"
                ),
            ));
        }
        // prism extension: the photon map's final gather, rays per camera sample.
        let final_gather = if progressive {
            0
        } else {
            let n = params.get_one_int("finalgather", 0)?;
            if !(0..=65536).contains(&n) {
                return Err(SceneError::at(
                    &params.loc_of("finalgather").unwrap_or(loc.clone()),
                    format!("\"finalgather\" must be 0 (none) to 65536 rays (got {n})"),
                ));
            }
            n as u32
        };
        Ok(PhotonSettings {
            photons: photons.max(0) as u64,
            radius,
            seed,
            progressive,
            direct_photons,
            nearest,
            volume,
            beam_paths: beam_paths as u64,
            final_gather,
        })
    }

    /// What the photon integrators need of a scene: lights that emit photons, media
    /// whose extinction is a density times a spectrum (homogeneous and density grids),
    /// an RGB film.
    fn check_photon_scene(&self, name: &str, loc: &Loc, spectral: bool) -> SceneResult<()> {
        let why = if spectral {
            Some("Film \"rgb\" (the spectral film is not supported)".to_owned())
        } else if let Some(l) = self
            .lights
            .iter()
            .find(|l| !(l.can_sample_le() || matches!(l, Light::Volume(_))))
        {
            Some(format!(
                "point, spot, distant, area, infinite and volume lights (the scene has {})",
                l.kind_name()
            ))
        } else {
            self.media
                .iter()
                .find(|m| matches!(m, crate::medium::Medium::Rgb(_)))
                .map(|_| {
                    "homogeneous and density-grid media (\"rgbgrid\" is not supported yet)"
                        .to_owned()
                })
        };
        match why {
            Some(why) => Err(SceneError::at(
                loc,
                format!("Integrator \"{name}\" needs {why}"),
            )),
            None => Ok(()),
        }
    }

    /// pbrt-v4's film pixel bounds: "pixelbounds" [x0 x1 y0 y1] in pixels, or
    /// "cropwindow" [x0 x1 y0 y1] in [0, 1] of the full resolution (which wins if both are
    /// given), clamped to the image with a warning.
    fn pixel_bounds(
        &mut self,
        p: &ParamSet,
        (w, h): (u32, u32),
        film_loc: &Loc,
    ) -> SceneResult<[u32; 4]> {
        let full = [0, 0, w as i64, h as i64];
        let pb = p.get_ints("pixelbounds")?;
        let cr = p.get_floats("cropwindow")?;
        let at = |name: &str| p.loc_of(name).unwrap_or_else(|| film_loc.clone());
        let mut b = full;
        if !pb.is_empty() {
            if pb.len() != 4 {
                return Err(SceneError::at(
                    &at("pixelbounds"),
                    format!("\"pixelbounds\" needs 4 values, got {}", pb.len()),
                ));
            }
            let want = [pb[0] as i64, pb[2] as i64, pb[1] as i64, pb[3] as i64];
            b = [
                want[0].max(0),
                want[1].max(0),
                want[2].min(full[2]),
                want[3].min(full[3]),
            ];
            if b != want {
                self.warn(
                    &at("pixelbounds"),
                    "\"pixelbounds\" extend beyond the image: clamped",
                );
            }
        }
        if !cr.is_empty() {
            if cr.len() != 4 {
                return Err(SceneError::at(
                    &at("cropwindow"),
                    format!("\"cropwindow\" needs 4 values, got {}", cr.len()),
                ));
            }
            if !pb.is_empty() {
                self.warn(
                    &at("cropwindow"),
                    "both \"pixelbounds\" and \"cropwindow\" given: using the crop window",
                );
            }
            let c = |v: f32| v.clamp(0.0, 1.0);
            let (x0, x1) = (c(cr[0].min(cr[1])), c(cr[0].max(cr[1])));
            let (y0, y1) = (c(cr[2].min(cr[3])), c(cr[2].max(cr[3])));
            let px = |f: f32, n: u32| (n as f32 * f).ceil() as i64;
            b = [px(x0, w), px(y0, h), px(x1, w), px(y1, h)];
        }
        if b[2] <= b[0] || b[3] <= b[1] {
            let name = if !cr.is_empty() {
                "cropwindow"
            } else {
                "pixelbounds"
            };
            return Err(SceneError::at(
                &at(name),
                format!("\"{name}\" selects no pixels"),
            ));
        }
        Ok(b.map(|v| v as u32))
    }

    /// pbrt-v4's `SpectralFilm::Create` parameters: `nbuckets` (16), `lambdamin` (360),
    /// `lambdamax` (830), within prism's 360-830 nm.
    fn spectral_film(
        &self,
        params: &ParamSet,
        loc: &Loc,
    ) -> SceneResult<crate::film::SpectralFilmSettings> {
        let buckets = params.get_one_int("nbuckets", 16)?;
        let lambda_min = params.get_one_float("lambdamin", 360.0)?;
        let lambda_max = params.get_one_float("lambdamax", 830.0)?;
        let at = |n: &str| params.loc_of(n).unwrap_or(loc.clone());
        if !(1..=1024).contains(&buckets) {
            return Err(SceneError::at(
                &at("nbuckets"),
                format!("\"nbuckets\" {buckets} must be in 1..=1024"),
            ));
        }
        if !(lambda_min >= 360.0 && lambda_max <= 830.0 && lambda_min < lambda_max) {
            return Err(SceneError::at(
                &at("lambdamin"),
                format!(
                    "the spectral film's range [{lambda_min}, {lambda_max}] nm must lie \
                     within [360, 830] nm and not be empty"
                ),
            ));
        }
        Ok(crate::film::SpectralFilmSettings {
            buckets: buckets as u32,
            lambda_min,
            lambda_max,
        })
    }
}
