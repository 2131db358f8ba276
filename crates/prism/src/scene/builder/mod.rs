//! From pbrt-v4 directives to a render-ready `Scene` (pbrt-v4's `BasicSceneBuilder` and
//! the objects' `Create` factories). The builder keeps the graphics state (transforms,
//! material, area light, orientation, attribute stack), reads each directive's parameters
//! with pbrt-v4's defaults, and rejects unknown parameters unless lenient.

use super::pbrt::{
    parse_file, parse_str, ActiveTransform, Param, ParamSet, ParamType, ParseOptions, ParserTarget,
    SpectrumValue,
};
use super::{
    IntegratorKind, Loc, RenderSettings, Scene, SceneError, SceneResult, ShapeInfo, Warning,
};
use crate::camera::{Camera, SphericalMapping};
use crate::film::Filter;
use crate::geometry::Transform;
use crate::light::{spectrum_to_photometric, DiffuseAreaLight, Light, PointLight};
use crate::material::{ConductorSpectra, Material, Roughness};
use crate::medium::MediumId;
use crate::sampling::SamplerKind;
use crate::shape::{ShapeRef, Shapes, Sphere, TriangleMesh};
use crate::spectrum::named::{named_spectrum, std_illuminant_d65};
use crate::spectrum::rgb::{RgbAlbedoSpectrum, RgbIlluminantSpectrum, RgbUnboundedSpectrum};
use crate::spectrum::Spectrum;
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use media::{MediumInterface, NamedMedium};
use transforms::TransformSet;

mod camera;
mod grid_media;
mod instance;
mod light;
mod material;
mod media;
mod options;
mod shape;
mod texture;
mod transforms;

pub use crate::texture::SpectrumKind;

/// The largest image prism renders (2^30 pixels, 24 GiB of film).
pub const MAX_PIXELS: u64 = 1 << 30;

/// An emitter's photometric normalisation, 1 / integral(Y s); an error for a spectrum
/// with no luminance, which would otherwise become an infinite scale.
fn photometric_scale(s: &Spectrum, what: &str, loc: &Loc) -> SceneResult<f32> {
    let y = spectrum_to_photometric(s);
    if !(y > 0.0) || !y.is_finite() {
        return Err(SceneError::at(
            loc,
            format!("{what} has no luminance (zero over 360-830 nm)"),
        ));
    }
    Ok(1.0 / y)
}

/// Load-time options.
#[derive(Clone, Copy, Debug, Default)]
pub struct LoadOptions {
    /// Unknown directives and parameters become warnings.
    pub lenient: bool,
    /// Replaces the Film's resolution (the framing follows, as in pbrt).
    pub resolution: Option<(u32, u32)>,
    /// Replaces the Sampler's samples per pixel.
    pub spp: Option<u32>,
    /// Replaces the sampler's seed.
    pub seed: Option<u64>,
    /// Skip directives that use features prism lacks and list them in
    /// [`Loaded::missing`], instead of failing at the first (for `prism info`).
    pub survey: bool,
}

/// A loaded scene and what loading had to say.
pub struct Loaded {
    pub scene: Scene,
    pub warnings: Vec<Warning>,
    /// With [`LoadOptions::survey`]: every use of a pbrt-v4 feature prism lacks (the
    /// directives were skipped, so the scene is incomplete). Otherwise empty: the first
    /// such use is an error.
    pub missing: Vec<SceneError>,
}

/// Reads and builds a pbrt-v4 scene file.
pub fn load_file(path: &Path, opts: LoadOptions) -> SceneResult<Loaded> {
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut b = Builder::new(opts, dir);
    parse_file(
        path,
        &mut b,
        &ParseOptions {
            lenient: opts.lenient,
        },
    )?;
    b.finish()
}

/// Builds a scene from pbrt-v4 text; `Include`s are relative to `base_dir`.
pub fn load_str(
    src: &str,
    filename: &str,
    base_dir: &Path,
    opts: LoadOptions,
) -> SceneResult<Loaded> {
    let mut b = Builder::new(opts, base_dir.to_path_buf());
    parse_str(
        src,
        filename,
        base_dir,
        &mut b,
        &ParseOptions {
            lenient: opts.lenient,
        },
    )?;
    b.finish()
}

#[derive(Clone, Debug)]
struct GraphicsState {
    /// The CTM at each keyframe time.
    ctm: TransformSet,
    /// Which keyframes transform directives change.
    active: ActiveTransform,
    reverse_orientation: bool,
    material: u32,
    area_light: Option<(String, ParamSet, Loc)>,
    /// pbrt-v4 `Attribute` defaults, by target.
    attributes: Attributes,
    /// The current `MediumInterface` (inside, outside) and where it was set.
    media: MediumInterface,
}

/// Default parameters set by `Attribute "shape" | "light" | "material" | "medium" |
/// "texture"`, applied to the entities created after it in the same attribute block.
#[derive(Clone, Debug, Default)]
struct Attributes {
    shape: ParamSet,
    light: ParamSet,
    material: ParamSet,
    medium: ParamSet,
    texture: ParamSet,
}

/// What opened a block of the graphics-state stack.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Block {
    Attribute,
    /// The deprecated `TransformBegin`: restores only the CTM.
    Transform,
    Object,
}

impl Block {
    fn begin(self) -> &'static str {
        match self {
            Block::Attribute => "AttributeBegin",
            Block::Transform => "TransformBegin",
            Block::Object => "ObjectBegin",
        }
    }
}

#[derive(Clone, Debug)]
struct CameraDesc {
    name: String,
    params: ParamSet,
    camera_from_world: TransformSet,
    loc: Loc,
}

struct Builder {
    opts: LoadOptions,
    base_dir: PathBuf,
    gs: GraphicsState,
    /// Open blocks: the state to restore, where they began, and which directive.
    stack: Vec<(GraphicsState, Loc, Block)>,
    named_coord: HashMap<String, TransformSet>,
    /// `TransformTimes`: the time of each keyframe of the CTM.
    key_times: Vec<f32>,
    named_materials: HashMap<String, u32>,
    in_world: bool,
    camera: Option<CameraDesc>,
    film: Option<(String, ParamSet, Loc)>,
    sampler: Option<(String, ParamSet, Loc)>,
    filter: Option<(String, ParamSet, Loc)>,
    integrator: Option<(String, ParamSet, Loc)>,
    seed: Option<i32>,
    shapes: Shapes,
    mesh_info: Vec<ShapeInfo>,
    analytic_info: Vec<ShapeInfo>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    /// `MakeNamedMedium` declarations by name.
    named_media: HashMap<String, NamedMedium>,
    /// The media built (`MediumId(i)` is `media[i - 1]`).
    media: Vec<crate::medium::Medium>,
    /// The first entity placed in a medium (the medium's name and the entity's location),
    /// which makes the scene need a volumetric integrator.
    first_medium_use: Option<(String, Loc)>,
    /// The media of the shape being built.
    shape_media: crate::medium::MediumInterface,
    /// The camera's medium (the `MediumInterface` outside at `Camera`), if any.
    camera_medium: Option<(String, Loc)>,
    /// Object instancing: prototypes, the one being defined, and the instances.
    objects: instance::Objects,
    warnings: Vec<Warning>,
    missing: Vec<SceneError>,
    /// The medium each `LightSource` sits in (light index, medium): where photons from
    /// it start. Area lights take the medium on their emitting side from their shape.
    light_media: Vec<(usize, MediumId)>,
    textures: texture::Textures,
}

impl Builder {
    fn new(opts: LoadOptions, base_dir: PathBuf) -> Self {
        Self {
            opts,
            base_dir,
            gs: GraphicsState {
                ctm: TransformSet::fixed(Transform::IDENTITY, 2),
                active: ActiveTransform::All,
                reverse_orientation: false,
                material: 0,
                area_light: None,
                attributes: Attributes::default(),
                media: MediumInterface::default(),
            },
            stack: Vec::new(),
            named_coord: HashMap::new(),
            key_times: vec![0.0, 1.0],
            named_materials: HashMap::new(),
            in_world: false,
            camera: None,
            film: None,
            sampler: None,
            filter: None,
            integrator: None,
            seed: None,
            shapes: Shapes::default(),
            mesh_info: Vec::new(),
            analytic_info: Vec::new(),
            // pbrt-v4's default material: diffuse with reflectance 0.5.
            materials: vec![Material::Diffuse {
                reflectance: Spectrum::Constant(0.5).into(),
            }],
            lights: Vec::new(),
            named_media: HashMap::new(),
            media: Vec::new(),
            first_medium_use: None,
            shape_media: crate::medium::MediumInterface::default(),
            camera_medium: None,
            objects: instance::Objects::default(),
            warnings: Vec::new(),
            missing: Vec::new(),
            light_media: Vec::new(),
            textures: texture::Textures::default(),
        }
    }

    /// Pops the innermost block, which must be of `kind`; returns the state to restore.
    fn end_block(&mut self, kind: Block, end: &str, loc: &Loc) -> SceneResult<GraphicsState> {
        match self.stack.pop() {
            Some((gs, _, k)) if k == kind => Ok(gs),
            Some((_, begin, k)) => Err(SceneError::at(
                loc,
                format!("{end} closes the {} at {begin}", k.begin()),
            )),
            None => Err(SceneError::at(
                loc,
                format!("{end} without a matching {}", kind.begin()),
            )),
        }
    }

    fn warn(&mut self, loc: &Loc, msg: impl Into<String>) {
        self.warnings.push(Warning::new(loc, msg));
    }

    /// Unknown (never looked-up) parameters: errors, or warnings when lenient.
    fn check_unused(&mut self, params: &ParamSet, what: &str) -> SceneResult<()> {
        let unused: Vec<(Loc, String)> = params
            .unused()
            .into_iter()
            .map(|p: &Param| {
                (
                    p.loc.clone(),
                    format!(
                        "unknown parameter \"{} {}\" for {what}",
                        p.ty.name(),
                        p.name
                    ),
                )
            })
            .collect();
        for (loc, msg) in unused {
            if self.opts.lenient {
                self.warn(&loc, msg);
            } else {
                return Err(SceneError::at(&loc, msg));
            }
        }
        Ok(())
    }

    /// An unknown type name for a directive (e.g. `Shape "teapot"`).
    fn unknown_type(
        &mut self,
        what: &str,
        name: &str,
        known: &[&str],
        loc: &Loc,
    ) -> SceneResult<()> {
        let msg = format!(
            "unknown {what} type \"{name}\" (known: {})",
            known.join(", ")
        );
        if self.opts.lenient {
            self.warn(loc, format!("{msg}; ignored"));
            Ok(())
        } else {
            Err(SceneError::at(loc, msg))
        }
    }

    fn require_world(&self, directive: &str, loc: &Loc) -> SceneResult<()> {
        if !self.in_world {
            return Err(SceneError::at(
                loc,
                format!("{directive} is only allowed after WorldBegin"),
            ));
        }
        Ok(())
    }

    fn require_options(&self, directive: &str, loc: &Loc) -> SceneResult<()> {
        if self.in_world {
            return Err(SceneError::at(
                loc,
                format!("{directive} is only allowed before WorldBegin"),
            ));
        }
        Ok(())
    }

    /// A feature pbrt-v4 has and prism does not yet: always an error, lenient or not,
    /// since ignoring it would render a different scene.
    fn unsupported(&self, loc: &Loc, what: &str) -> SceneError {
        SceneError::unsupported_at(loc, format!("{what} is not supported by prism yet"))
    }

    fn spectrum(
        &self,
        params: &ParamSet,
        name: &str,
        kind: SpectrumKind,
    ) -> SceneResult<Option<Spectrum>> {
        let Some(v) = params.get_spectrum(name)? else {
            return Ok(None);
        };
        let loc = params
            .loc_of(name)
            .expect("a parameter that was found has a location");
        Ok(Some(spectrum_from_value(v, kind, &loc, &self.base_dir)?))
    }
}

/// Converts a parsed spectrum parameter to a spectrum of the given kind.
pub fn spectrum_from_value(
    v: SpectrumValue,
    kind: SpectrumKind,
    loc: &Loc,
    base_dir: &Path,
) -> SceneResult<Spectrum> {
    Ok(match v {
        SpectrumValue::Rgb(rgb) => {
            if rgb.iter().any(|c| *c < 0.0) {
                return Err(SceneError::at(
                    loc,
                    format!("RGB value {rgb:?} has a negative component"),
                ));
            }
            match kind {
                SpectrumKind::Albedo => {
                    if rgb.iter().any(|c| *c > 1.0) {
                        return Err(SceneError::at(
                            loc,
                            format!("RGB reflectance {rgb:?} has a component above 1"),
                        ));
                    }
                    Spectrum::RgbAlbedo(RgbAlbedoSpectrum::new(rgb))
                }
                SpectrumKind::Unbounded => Spectrum::RgbUnbounded(RgbUnboundedSpectrum::new(rgb)),
                SpectrumKind::Illuminant => {
                    Spectrum::RgbIlluminant(RgbIlluminantSpectrum::new(rgb))
                }
            }
        }
        SpectrumValue::Blackbody(t) => {
            if t <= 0.0 {
                return Err(SceneError::at(
                    loc,
                    format!("blackbody temperature {t} K must be positive"),
                ));
            }
            Spectrum::blackbody(t)
        }
        SpectrumValue::Sampled(pairs) => {
            check_pairs(&pairs, loc)?;
            Spectrum::from_pairs(&pairs)
        }
        SpectrumValue::Named(name) => match named_spectrum(&name) {
            Some(s) => s,
            None => {
                let path = base_dir.join(&name);
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    SceneError::at(
                        loc,
                        format!("\"{name}\" is neither a named spectrum nor a readable file: {e}"),
                    )
                })?;
                let pairs = parse_spectrum_file(&text)
                    .map_err(|m| SceneError::at(loc, format!("{}: {m}", path.display())))?;
                check_pairs(&pairs, loc)?;
                Spectrum::from_pairs(&pairs)
            }
        },
    })
}

fn check_pairs(pairs: &[(f32, f32)], loc: &Loc) -> SceneResult<()> {
    if pairs.len() < 2 {
        return Err(SceneError::at(
            loc,
            "a sampled spectrum needs at least two (wavelength, value) pairs",
        ));
    }
    if pairs.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err(SceneError::at(
            loc,
            "sampled spectrum wavelengths must increase",
        ));
    }
    Ok(())
}

/// A spectrum file (pbrt-v4's `"spectrum L" "file.spd"`): (wavelength nm, value) pairs
/// separated by whitespace or commas, `#` commenting to the end of the line. Errors name
/// the file's line: a token that is not a finite number, a wavelength left without its
/// value, or wavelengths that do not increase (pbrt-v4 rejects those too).
pub fn parse_spectrum_file(text: &str) -> Result<Vec<(f32, f32)>, String> {
    let mut nums: Vec<(f32, usize)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let body = line.split('#').next().unwrap_or("");
        for t in body
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
        {
            match t.parse::<f32>() {
                Ok(v) if v.is_finite() => nums.push((v, i + 1)),
                _ => return Err(format!("line {}: not a finite number: \"{t}\"", i + 1)),
            }
        }
    }
    if nums.len() % 2 != 0 {
        let (l, line) = nums[nums.len() - 1];
        return Err(format!(
            "line {line}: wavelength {l} has no value (odd number of values)"
        ));
    }
    let mut pairs: Vec<(f32, f32)> = Vec::with_capacity(nums.len() / 2);
    for c in nums.chunks(2) {
        if let Some(&(prev, _)) = pairs.last() {
            if c[0].0 <= prev {
                return Err(format!(
                    "line {}: wavelength {} does not increase (after {prev})",
                    c[0].1, c[0].0
                ));
            }
        }
        pairs.push((c[0].0, c[1].0));
    }
    if pairs.len() < 2 {
        return Err("needs at least two (wavelength, value) pairs".into());
    }
    Ok(pairs)
}

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

impl ParserTarget for Builder {
    fn identity(&mut self, _loc: &Loc) -> SceneResult<()> {
        self.set_ctm(Transform::IDENTITY);
        Ok(())
    }
    fn translate(&mut self, d: [f32; 3], _loc: &Loc) -> SceneResult<()> {
        self.apply(Transform::translate(v3(d)));
        Ok(())
    }
    fn scale(&mut self, s: [f32; 3], loc: &Loc) -> SceneResult<()> {
        let t = Transform::scale(v3(s))
            .ok_or_else(|| SceneError::at(loc, "Scale by zero makes a singular transform"))?;
        self.apply(t);
        Ok(())
    }
    fn rotate(&mut self, angle: f32, axis: [f32; 3], loc: &Loc) -> SceneResult<()> {
        let t = Transform::rotate(angle, v3(axis))
            .ok_or_else(|| SceneError::at(loc, "Rotate about a zero axis"))?;
        self.apply(t);
        Ok(())
    }
    fn look_at(
        &mut self,
        eye: [f32; 3],
        look: [f32; 3],
        up: [f32; 3],
        loc: &Loc,
    ) -> SceneResult<()> {
        let t = Transform::look_at(v3(eye), v3(look), v3(up)).ok_or_else(|| {
            SceneError::at(
                loc,
                "LookAt: eye equals look, or up is parallel to the viewing direction",
            )
        })?;
        self.apply(t);
        Ok(())
    }
    fn transform(&mut self, m: [f32; 16], loc: &Loc) -> SceneResult<()> {
        let t = Transform::from_pbrt_array(m)
            .ok_or_else(|| SceneError::at(loc, "Transform matrix is singular"))?;
        self.set_ctm(t);
        Ok(())
    }
    fn concat_transform(&mut self, m: [f32; 16], loc: &Loc) -> SceneResult<()> {
        let t = Transform::from_pbrt_array(m)
            .ok_or_else(|| SceneError::at(loc, "ConcatTransform matrix is singular"))?;
        self.apply(t);
        Ok(())
    }
    fn coordinate_system(&mut self, name: &str, _loc: &Loc) -> SceneResult<()> {
        self.named_coord
            .insert(name.to_owned(), self.gs.ctm.clone());
        Ok(())
    }
    fn coord_sys_transform(&mut self, name: &str, loc: &Loc) -> SceneResult<()> {
        match self.named_coord.get(name).cloned() {
            Some(t) => self.set_ctm_from(&t, loc),
            None => Err(SceneError::at(
                loc,
                format!("unknown coordinate system \"{name}\""),
            )),
        }
    }
    fn active_transform(&mut self, which: ActiveTransform, loc: &Loc) -> SceneResult<()> {
        self.set_active_transform(which, loc)
    }
    fn transform_times(&mut self, times: &[f32], loc: &Loc) -> SceneResult<()> {
        self.set_transform_times(times, loc)
    }
    fn reverse_orientation(&mut self, _loc: &Loc) -> SceneResult<()> {
        self.gs.reverse_orientation = !self.gs.reverse_orientation;
        Ok(())
    }
    fn option(&mut self, name: &str, value: &Param, loc: &Loc) -> SceneResult<()> {
        match name {
            "seed" => {
                let mut ps = ParamSet::new();
                ps.push(value.clone());
                self.seed = Some(ps.get_one_int("seed", 0)?);
                Ok(())
            }
            "disablepixeljitter"
            | "disablewavelengthjitter"
            | "disabletexturefiltering"
            | "forcediffuse"
            | "pixelstats"
            | "wavefront"
            | "displacementedgescale"
            | "msereferenceimage"
            | "msereferenceout"
            | "rendercoordsys" => {
                self.warn(loc, format!("Option \"{name}\" is ignored by prism"));
                Ok(())
            }
            other => {
                let msg = format!("unknown option \"{other}\"");
                if self.opts.lenient {
                    self.warn(loc, msg);
                    Ok(())
                } else {
                    Err(SceneError::at(loc, msg))
                }
            }
        }
    }
    fn color_space(&mut self, name: &str, loc: &Loc) -> SceneResult<()> {
        if name == "srgb" {
            Ok(())
        } else {
            Err(self.unsupported(loc, &format!("color space \"{name}\" (prism has \"srgb\")")))
        }
    }
    fn camera(&mut self, name: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_options("Camera", loc)?;
        if !self.gs.media.outside.is_empty() {
            self.camera_medium = Some((self.gs.media.outside.clone(), loc.clone()));
        }
        let camera_from_world = self.gs.ctm.clone();
        self.named_coord
            .insert("camera".into(), camera_from_world.inverse());
        self.camera = Some(CameraDesc {
            name: name.to_owned(),
            params,
            camera_from_world,
            loc: loc.clone(),
        });
        Ok(())
    }
    fn sampler(&mut self, name: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_options("Sampler", loc)?;
        self.sampler = Some((name.to_owned(), params, loc.clone()));
        Ok(())
    }
    fn film(&mut self, name: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_options("Film", loc)?;
        self.film = Some((name.to_owned(), params, loc.clone()));
        Ok(())
    }
    fn pixel_filter(&mut self, name: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_options("PixelFilter", loc)?;
        self.filter = Some((name.to_owned(), params, loc.clone()));
        Ok(())
    }
    fn integrator(&mut self, name: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_options("Integrator", loc)?;
        self.integrator = Some((name.to_owned(), params, loc.clone()));
        Ok(())
    }
    fn accelerator(&mut self, name: &str, _params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_options("Accelerator", loc)?;
        self.warn(
            loc,
            format!("Accelerator \"{name}\" ignored: prism always builds its own SAH BVH"),
        );
        Ok(())
    }
    fn make_named_medium(
        &mut self,
        name: &str,
        mut params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        params.add_defaults(&self.gs.attributes.medium);
        self.declare_medium(name, params, loc)
    }
    fn medium_interface(&mut self, inside: &str, outside: &str, loc: &Loc) -> SceneResult<()> {
        self.gs.media = MediumInterface {
            inside: inside.to_owned(),
            outside: outside.to_owned(),
            loc: Some(loc.clone()),
        };
        Ok(())
    }
    fn world_begin(&mut self, loc: &Loc) -> SceneResult<()> {
        if self.in_world {
            return Err(SceneError::at(loc, "WorldBegin appears twice"));
        }
        self.in_world = true;
        self.gs.ctm = TransformSet::fixed(Transform::IDENTITY, self.keyframes());
        self.gs.active = ActiveTransform::All;
        self.named_coord.insert(
            "world".into(),
            TransformSet::fixed(Transform::IDENTITY, self.keyframes()),
        );
        Ok(())
    }
    fn attribute_begin(&mut self, loc: &Loc) -> SceneResult<()> {
        self.stack
            .push((self.gs.clone(), loc.clone(), Block::Attribute));
        Ok(())
    }
    fn attribute_end(&mut self, loc: &Loc) -> SceneResult<()> {
        let gs = self.end_block(Block::Attribute, "AttributeEnd", loc)?;
        self.gs = gs;
        Ok(())
    }
    fn attribute(&mut self, target: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        let a = &mut self.gs.attributes;
        let set = match target {
            "shape" => &mut a.shape,
            "light" => &mut a.light,
            "material" => &mut a.material,
            "medium" => &mut a.medium,
            "texture" => &mut a.texture,
            other => {
                return Err(SceneError::at(
                    loc,
                    format!("unknown Attribute target \"{other}\" (expected shape, light, material, medium or texture)"),
                ))
            }
        };
        for p in params.iter() {
            set.set(p.clone());
        }
        Ok(())
    }
    fn texture(
        &mut self,
        name: &str,
        ty: &str,
        class: &str,
        mut params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        self.require_world("Texture", loc)?;
        params.add_defaults(&self.gs.attributes.texture);
        self.texture_from(name, ty, class, params, loc)
    }
    fn material(&mut self, class: &str, mut params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_world("Material", loc)?;
        params.add_defaults(&self.gs.attributes.material);
        let m = self.material_from(class, &params, loc)?;
        self.check_unused(&params, &format!("Material \"{class}\""))?;
        self.materials.push(m);
        self.gs.material = self.materials.len() as u32 - 1;
        Ok(())
    }
    fn make_named_material(
        &mut self,
        name: &str,
        mut params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        self.require_world("MakeNamedMaterial", loc)?;
        params.add_defaults(&self.gs.attributes.material);
        if !params.has("type") {
            return Err(SceneError::at(
                loc,
                format!("MakeNamedMaterial \"{name}\" needs a \"string type\""),
            ));
        }
        let class = params.get_one_string("type", "")?;
        let m = match self.material_from(&class, &params, loc) {
            // Surveying: the name still resolves (to the default material), so the rest
            // of the scene can be read.
            Err(e) if e.unsupported && self.opts.survey => {
                self.named_materials.insert(name.to_owned(), 0);
                return Err(e);
            }
            m => m?,
        };
        self.check_unused(&params, &format!("MakeNamedMaterial \"{name}\""))?;
        if self.named_materials.contains_key(name) {
            return Err(SceneError::at(
                loc,
                format!("named material \"{name}\" redefined"),
            ));
        }
        self.materials.push(m);
        self.named_materials
            .insert(name.to_owned(), self.materials.len() as u32 - 1);
        Ok(())
    }
    fn named_material(&mut self, name: &str, loc: &Loc) -> SceneResult<()> {
        self.require_world("NamedMaterial", loc)?;
        match self.named_materials.get(name) {
            Some(&m) => {
                self.gs.material = m;
                Ok(())
            }
            None => Err(SceneError::at(
                loc,
                format!("named material \"{name}\" not defined"),
            )),
        }
    }
    fn light_source(&mut self, class: &str, mut params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_world("LightSource", loc)?;
        params.add_defaults(&self.gs.attributes.light);
        // Shadow rays start at the receiving point, so only photons ask where a light
        // sits: in the current interface's outside medium (pbrt-v4's convention).
        let media = self.current_media("LightSource", loc)?;
        let first = self.lights.len();
        self.light_source_from(class, params, loc)?;
        for i in first..self.lights.len() {
            self.light_media.push((i, media.outside));
        }
        Ok(())
    }
    fn area_light_source(
        &mut self,
        class: &str,
        mut params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        self.require_world("AreaLightSource", loc)?;
        params.add_defaults(&self.gs.attributes.light);
        self.gs.area_light = Some((class.to_owned(), params, loc.clone()));
        Ok(())
    }
    fn shape(&mut self, class: &str, mut params: ParamSet, loc: &Loc) -> SceneResult<()> {
        self.require_world("Shape", loc)?;
        params.add_defaults(&self.gs.attributes.shape);
        self.shape_media = self.current_media("Shape", loc)?;
        self.check_shape_in_object(loc)?;
        self.shape_from(class, params, loc)
    }
    fn object_begin(&mut self, name: &str, loc: &Loc) -> SceneResult<()> {
        self.require_world("ObjectBegin", loc)?;
        self.begin_object(name, loc)?;
        self.stack
            .push((self.gs.clone(), loc.clone(), Block::Object));
        Ok(())
    }
    fn object_end(&mut self, loc: &Loc) -> SceneResult<()> {
        self.require_world("ObjectEnd", loc)?;
        let gs = self.end_block(Block::Object, "ObjectEnd", loc)?;
        self.gs = gs;
        self.end_object();
        Ok(())
    }
    fn object_instance(&mut self, name: &str, loc: &Loc) -> SceneResult<()> {
        self.require_world("ObjectInstance", loc)?;
        self.use_object(name, loc)
    }
    fn transform_begin(&mut self, loc: &Loc) -> SceneResult<()> {
        self.stack
            .push((self.gs.clone(), loc.clone(), Block::Transform));
        Ok(())
    }
    fn transform_end(&mut self, loc: &Loc) -> SceneResult<()> {
        let gs = self.end_block(Block::Transform, "TransformEnd", loc)?;
        self.gs.ctm = gs.ctm;
        self.gs.active = gs.active;
        Ok(())
    }
    fn end_of_files(&mut self) -> SceneResult<()> {
        Ok(())
    }
    fn on_unsupported(&mut self, e: SceneError) -> SceneResult<()> {
        if !self.opts.survey {
            return Err(e);
        }
        self.missing.push(e);
        Ok(())
    }
    fn warning(&mut self, w: Warning) {
        self.warnings.push(w);
    }
}
