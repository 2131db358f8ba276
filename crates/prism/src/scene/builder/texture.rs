//! Textures (pbrt-v4 `FloatTexture::Create`, `SpectrumTexture::Create` and the
//! `TextureParameterDictionary` lookups): the `Texture` directive, texture-valued
//! material parameters, and the cache that shares one decoded image among every
//! texture that reads the same file with the same encoding.
//!
//! A spectrum texture's RGB values are upsampled according to the parameter that uses
//! it (albedo or unbounded), as in pbrt-v4, so its description is kept and built once
//! per kind on first use; it is also built once at definition, so that bad parameters
//! are reported there.

use super::*;
use crate::imageio::read_image;
use crate::scene::pbrt::{FloatOrTexture, SpectrumOrTexture};
use crate::texture::{
    Checkerboard, ColorEncoding, Dots, FloatBilerp, FloatTexture, ImageFilter, ImageLookup, Marble,
    NoiseTexture, SpectrumBilerp, SpectrumTexture, TexImage, TextureMapping2D, TextureMapping3D,
    WrapMode,
};

const TEXTURE_CLASSES: &[&str] = &[
    "constant",
    "scale",
    "mix",
    "directionmix",
    "checkerboard",
    "imagemap",
    "bilerp",
    "dots",
    "fbm",
    "wrinkled",
    "windy",
    "marble",
];

/// pbrt-v4 texture classes prism does not have yet.
const UNSUPPORTED_CLASSES: &[&str] = &["ptex"];

/// pbrt-v4's float-only classes (`FloatTexture::Create` has them, `SpectrumTexture::Create`
/// does not).
const FLOAT_ONLY_CLASSES: &[&str] = &["fbm", "wrinkled", "windy"];

/// pbrt-v4's spectrum-only class.
const SPECTRUM_ONLY_CLASSES: &[&str] = &["marble"];

#[derive(Clone, Debug)]
struct SpectrumDesc {
    class: String,
    params: ParamSet,
    render_from_texture: Transform,
    loc: Loc,
}

/// The named textures and the decoded images.
#[derive(Default)]
pub(super) struct Textures {
    float: HashMap<String, FloatTexture>,
    spectrum: HashMap<String, SpectrumDesc>,
    built: HashMap<(String, SpectrumKind), SpectrumTexture>,
    images: HashMap<(PathBuf, Option<String>), Arc<TexImage>>,
}

impl Builder {
    /// `Texture "name" "float"|"spectrum" "class" params`.
    pub(super) fn texture_from(
        &mut self,
        name: &str,
        ty: &str,
        class: &str,
        params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        match self.define_texture(name, ty, class, params, loc) {
            // Surveying (`prism info`), an unsupported texture's name still resolves, to a
            // constant, so the materials that use it can be read and what else they lack
            // listed.
            Err(e) if e.unsupported && self.opts.survey => {
                let at = loc.clone();
                let ctm = self.ctm();
                match ty {
                    "float" => {
                        self.textures
                            .float
                            .entry(name.to_owned())
                            .or_insert(FloatTexture::Constant(1.0));
                    }
                    "spectrum" => {
                        self.textures
                            .spectrum
                            .entry(name.to_owned())
                            .or_insert(SpectrumDesc {
                                class: "constant".into(),
                                params: ParamSet::new(),
                                render_from_texture: ctm,
                                loc: at,
                            });
                    }
                    _ => {}
                }
                Err(e)
            }
            r => r,
        }
    }

    fn define_texture(
        &mut self,
        name: &str,
        ty: &str,
        class: &str,
        params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        let what = format!("Texture \"{name}\"");
        let ctm = self.static_ctm(&what, loc);
        match ty {
            "float" => {
                if self.textures.float.contains_key(name) {
                    return Err(SceneError::at(
                        loc,
                        format!("float texture \"{name}\" redefined"),
                    ));
                }
                let Some(t) = self.float_texture_from(class, &params, &ctm, loc)? else {
                    return Ok(());
                };
                self.warn_filter(class, &params, loc)?;
                self.check_unused(&params, &what)?;
                self.textures.float.insert(name.to_owned(), t);
            }
            "spectrum" => {
                if self.textures.spectrum.contains_key(name) {
                    return Err(SceneError::at(
                        loc,
                        format!("spectrum texture \"{name}\" redefined"),
                    ));
                }
                if self
                    .spectrum_texture_from(class, &params, &ctm, SpectrumKind::Unbounded, loc)?
                    .is_none()
                {
                    return Ok(());
                }
                self.warn_filter(class, &params, loc)?;
                self.check_unused(&params, &what)?;
                self.textures.spectrum.insert(
                    name.to_owned(),
                    SpectrumDesc {
                        class: class.to_owned(),
                        params,
                        render_from_texture: ctm,
                        loc: loc.clone(),
                    },
                );
            }
            "color" => {
                return Err(SceneError::at(
                    loc,
                    format!("{what}: pbrt-v3's \"color\" textures are \"spectrum\" in pbrt-v4"),
                ))
            }
            other => {
                return Err(SceneError::at(
                    loc,
                    format!(
                        "{what}: texture type \"{other}\" is neither \"float\" nor \"spectrum\""
                    ),
                ))
            }
        }
        Ok(())
    }

    /// prism has no ray differentials, so pbrt's footprint-based filters reduce to
    /// bilinear lookups; say so once, where the texture is defined.
    fn warn_filter(&mut self, class: &str, params: &ParamSet, loc: &Loc) -> SceneResult<()> {
        if class != "imagemap" {
            return Ok(());
        }
        let f = params.get_one_string("filter", "bilinear")?;
        if matches!(f.as_str(), "trilinear" | "ewa" | "EWA") {
            let at = params.loc_of("filter").unwrap_or_else(|| loc.clone());
            self.warn(
                &at,
                format!("filter \"{f}\": prism has no ray differentials and filters bilinearly"),
            );
        }
        Ok(())
    }

    /// A class that `float_texture_from` (`spectrum` false) or `spectrum_texture_from`
    /// does not build: unsupported, of the other type only, or unknown (the last two are
    /// warnings when lenient, as pbrt-v4 does not know the class for that type).
    fn class_error(&mut self, class: &str, spectrum: bool, loc: &Loc) -> SceneResult<()> {
        if UNSUPPORTED_CLASSES.contains(&class) {
            return Err(self.unsupported(loc, &format!("the \"{class}\" texture")));
        }
        let (this, other, other_only) = if spectrum {
            ("spectrum", "float", FLOAT_ONLY_CLASSES)
        } else {
            ("float", "spectrum", SPECTRUM_ONLY_CLASSES)
        };
        if other_only.contains(&class) {
            let msg = format!(
                "the \"{class}\" texture is a {other} texture in pbrt-v4 (it has no {this} \"{class}\")"
            );
            if self.opts.lenient {
                self.warn(loc, format!("{msg}; ignored"));
                return Ok(());
            }
            return Err(SceneError::at(loc, msg));
        }
        self.unknown_type("texture", class, TEXTURE_CLASSES, loc)
    }

    /// A float texture of `class`, or `None` for an unknown class in lenient mode.
    fn float_texture_from(
        &mut self,
        class: &str,
        params: &ParamSet,
        render_from_texture: &Transform,
        loc: &Loc,
    ) -> SceneResult<Option<FloatTexture>> {
        let tex = |b: &Self, name: &str, default: f32| -> SceneResult<Arc<FloatTexture>> {
            Ok(Arc::new(b.float_tex(params, name, default)?))
        };
        Ok(Some(match class {
            "constant" => FloatTexture::Constant(params.get_one_float("value", 1.0)?),
            "scale" => float_scaled(tex(self, "tex", 1.0)?, tex(self, "scale", 1.0)?),
            "mix" => FloatTexture::Mix {
                tex1: tex(self, "tex1", 0.0)?,
                tex2: tex(self, "tex2", 1.0)?,
                amount: tex(self, "amount", 0.5)?,
            },
            "directionmix" => FloatTexture::DirectionMix {
                tex1: tex(self, "tex1", 0.0)?,
                tex2: tex(self, "tex2", 1.0)?,
                dir: direction(params, render_from_texture, loc)?,
            },
            "checkerboard" => FloatTexture::Checkerboard {
                board: Box::new(checkerboard(params, render_from_texture, loc)?),
                tex1: tex(self, "tex1", 1.0)?,
                tex2: tex(self, "tex2", 0.0)?,
            },
            "imagemap" => FloatTexture::Image(Box::new(self.image_lookup(
                params,
                render_from_texture,
                loc,
            )?)),
            "bilerp" => FloatTexture::Bilerp(Box::new(FloatBilerp {
                mapping: mapping_2d(params, render_from_texture, loc)?,
                v00: params.get_one_float("v00", 0.0)?,
                v01: params.get_one_float("v01", 1.0)?,
                v10: params.get_one_float("v10", 0.0)?,
                v11: params.get_one_float("v11", 1.0)?,
            })),
            "dots" => FloatTexture::Dots {
                dots: Box::new(Dots {
                    mapping: mapping_2d(params, render_from_texture, loc)?,
                }),
                inside: tex(self, "inside", 1.0)?,
                outside: tex(self, "outside", 0.0)?,
            },
            "fbm" => FloatTexture::Noise(Box::new(NoiseTexture::Fbm {
                mapping: mapping_3d(render_from_texture),
                octaves: params.get_one_int("octaves", 8)?,
                omega: params.get_one_float("roughness", 0.5)?,
            })),
            "wrinkled" => FloatTexture::Noise(Box::new(NoiseTexture::Wrinkled {
                mapping: mapping_3d(render_from_texture),
                octaves: params.get_one_int("octaves", 8)?,
                omega: params.get_one_float("roughness", 0.5)?,
            })),
            "windy" => FloatTexture::Noise(Box::new(NoiseTexture::Windy {
                mapping: mapping_3d(render_from_texture),
            })),
            other => {
                self.class_error(other, false, loc)?;
                return Ok(None);
            }
        }))
    }

    /// A spectrum texture of `class` whose values are of `kind`.
    fn spectrum_texture_from(
        &mut self,
        class: &str,
        params: &ParamSet,
        render_from_texture: &Transform,
        kind: SpectrumKind,
        loc: &Loc,
    ) -> SceneResult<Option<SpectrumTexture>> {
        let tex = |b: &mut Self, name: &str, default: f32| -> SceneResult<Arc<SpectrumTexture>> {
            Ok(Arc::new(b.spectrum_tex(params, name, kind)?.unwrap_or(
                SpectrumTexture::Constant(Spectrum::Constant(default)),
            )))
        };
        let ftex = |b: &Self, name: &str, default: f32| -> SceneResult<Arc<FloatTexture>> {
            Ok(Arc::new(b.float_tex(params, name, default)?))
        };
        Ok(Some(match class {
            "constant" => self
                .spectrum_tex(params, "value", kind)?
                .unwrap_or(SpectrumTexture::Constant(Spectrum::Constant(1.0))),
            "scale" => spectrum_scaled(tex(self, "tex", 1.0)?, ftex(self, "scale", 1.0)?),
            "mix" => SpectrumTexture::Mix {
                tex1: tex(self, "tex1", 0.0)?,
                tex2: tex(self, "tex2", 1.0)?,
                amount: ftex(self, "amount", 0.5)?,
            },
            "directionmix" => SpectrumTexture::DirectionMix {
                tex1: tex(self, "tex1", 0.0)?,
                tex2: tex(self, "tex2", 1.0)?,
                dir: direction(params, render_from_texture, loc)?,
            },
            "checkerboard" => SpectrumTexture::Checkerboard {
                board: Box::new(checkerboard(params, render_from_texture, loc)?),
                tex1: tex(self, "tex1", 1.0)?,
                tex2: tex(self, "tex2", 0.0)?,
            },
            "imagemap" => SpectrumTexture::Image {
                lookup: Box::new(self.image_lookup(params, render_from_texture, loc)?),
                kind,
            },
            "bilerp" => {
                let corner = |b: &Self, name: &str, default: f32| -> SceneResult<Spectrum> {
                    Ok(b.spectrum(params, name, kind)?
                        .unwrap_or(Spectrum::Constant(default)))
                };
                SpectrumTexture::Bilerp(Box::new(SpectrumBilerp {
                    mapping: mapping_2d(params, render_from_texture, loc)?,
                    v00: corner(self, "v00", 0.0)?,
                    v01: corner(self, "v01", 1.0)?,
                    v10: corner(self, "v10", 0.0)?,
                    v11: corner(self, "v11", 1.0)?,
                }))
            }
            "dots" => SpectrumTexture::Dots {
                dots: Box::new(Dots {
                    mapping: mapping_2d(params, render_from_texture, loc)?,
                }),
                inside: tex(self, "inside", 1.0)?,
                outside: tex(self, "outside", 0.0)?,
            },
            "marble" => SpectrumTexture::Marble(Box::new(Marble {
                mapping: mapping_3d(render_from_texture),
                octaves: params.get_one_int("octaves", 8)?,
                omega: params.get_one_float("roughness", 0.5)?,
                scale: params.get_one_float("scale", 1.0)?,
                variation: params.get_one_float("variation", 0.2)?,
            })),
            other => {
                self.class_error(other, true, loc)?;
                return Ok(None);
            }
        }))
    }

    /// A `float` parameter that may name a float texture.
    pub(super) fn float_tex(
        &self,
        params: &ParamSet,
        name: &str,
        default: f32,
    ) -> SceneResult<FloatTexture> {
        match params.get_float_or_texture(name)? {
            None => Ok(FloatTexture::Constant(default)),
            Some(FloatOrTexture::Value(v)) => Ok(FloatTexture::Constant(v)),
            Some(FloatOrTexture::Texture(n)) => {
                let loc = params
                    .loc_of(name)
                    .expect("a found parameter has a location");
                if let Some(t) = self.textures.float.get(&n) {
                    Ok(t.clone())
                } else if self.textures.spectrum.contains_key(&n) {
                    Err(SceneError::at(
                        &loc,
                        format!("\"{name}\" needs a float texture; \"{n}\" is a spectrum texture"),
                    ))
                } else {
                    Err(SceneError::at(
                        &loc,
                        format!("unknown float texture \"{n}\""),
                    ))
                }
            }
        }
    }

    /// A spectrum parameter that may name a spectrum texture; `None` when absent.
    pub(super) fn spectrum_tex(
        &mut self,
        params: &ParamSet,
        name: &str,
        kind: SpectrumKind,
    ) -> SceneResult<Option<SpectrumTexture>> {
        let Some(v) = params.get_spectrum_or_texture(name)? else {
            return Ok(None);
        };
        let loc = params
            .loc_of(name)
            .expect("a found parameter has a location");
        match v {
            SpectrumOrTexture::Value(v) => Ok(Some(SpectrumTexture::Constant(
                spectrum_from_value(v, kind, &loc, &self.base_dir)?,
            ))),
            SpectrumOrTexture::Texture(n) => self.named_spectrum_texture(&n, kind, &loc).map(Some),
        }
    }

    fn named_spectrum_texture(
        &mut self,
        n: &str,
        kind: SpectrumKind,
        loc: &Loc,
    ) -> SceneResult<SpectrumTexture> {
        let key = (n.to_owned(), kind);
        if let Some(t) = self.textures.built.get(&key) {
            return Ok(t.clone());
        }
        let Some(d) = self.textures.spectrum.get(n).cloned() else {
            let msg = if self.textures.float.contains_key(n) {
                format!("a spectrum texture is needed; \"{n}\" is a float texture")
            } else {
                format!("unknown spectrum texture \"{n}\"")
            };
            return Err(SceneError::at(loc, msg));
        };
        let t = self
            .spectrum_texture_from(&d.class, &d.params, &d.render_from_texture, kind, &d.loc)?
            .expect("a defined texture has a known class");
        self.textures.built.insert(key, t.clone());
        Ok(t)
    }

    /// pbrt-v4's image texture parameters; the image itself comes from the cache.
    fn image_lookup(
        &mut self,
        params: &ParamSet,
        render_from_texture: &Transform,
        loc: &Loc,
    ) -> SceneResult<ImageLookup> {
        let at = |name: &str| params.loc_of(name).unwrap_or_else(|| loc.clone());
        let mapping = mapping_2d(params, render_from_texture, loc)?;
        let filename = params.get_one_string("filename", "")?;
        if filename.is_empty() {
            return Err(SceneError::at(loc, "imagemap needs a \"string filename\""));
        }
        // Only EWA filtering uses it, which prism does not have.
        params.get_one_float("maxanisotropy", 8.0)?;
        let filter = match params.get_one_string("filter", "bilinear")?.as_str() {
            "point" => ImageFilter::Point,
            "bilinear" | "trilinear" | "ewa" | "EWA" => ImageFilter::Bilinear,
            other => {
                return Err(SceneError::at(
                    &at("filter"),
                    format!("unknown filter \"{other}\" (point, bilinear, trilinear, ewa)"),
                ))
            }
        };
        let wrap_name = params.get_one_string("wrap", "repeat")?;
        let wrap = match WrapMode::parse(&wrap_name) {
            Some(w) => w,
            None if wrap_name == "octahedralsphere" => {
                return Err(self.unsupported(&at("wrap"), "wrap mode \"octahedralsphere\""))
            }
            None => {
                return Err(SceneError::at(
                    &at("wrap"),
                    format!("unknown wrap mode \"{wrap_name}\" (repeat, black, clamp)"),
                ))
            }
        };
        let scale = params.get_one_float("scale", 1.0)?;
        let invert = params.get_one_bool("invert", false)?;
        let encoding = if params.has("encoding") {
            let e = params.get_one_string("encoding", "")?;
            Some(ColorEncoding::parse(&e).ok_or_else(|| {
                SceneError::at(
                    &at("encoding"),
                    format!("unknown encoding \"{e}\" (sRGB, linear, \"gamma g\")"),
                )
            })?)
        } else {
            None
        };
        let image = self.texture_image(&filename, encoding, &at("filename"))?;
        Ok(ImageLookup {
            image,
            mapping,
            filter,
            wrap,
            scale,
            invert,
        })
    }

    /// The decoded image for `filename`, read once per (file, encoding). Integer
    /// images are decoded as sRGB unless told otherwise; float images are linear.
    pub(super) fn texture_image(
        &mut self,
        filename: &str,
        encoding: Option<ColorEncoding>,
        loc: &Loc,
    ) -> SceneResult<Arc<TexImage>> {
        let path = self.base_dir.join(filename);
        let key = (path.clone(), encoding.map(|e| format!("{e:?}")));
        if let Some(img) = self.textures.images.get(&key) {
            return Ok(img.clone());
        }
        let loaded = read_image(&path).map_err(|e| SceneError::at(loc, e.to_string()))?;
        if loaded.image.width == 0 || loaded.image.height == 0 {
            return Err(SceneError::at(
                loc,
                format!("{}: empty image", path.display()),
            ));
        }
        let enc = if loaded.encoded {
            encoding.unwrap_or(ColorEncoding::Srgb)
        } else {
            ColorEncoding::Linear
        };
        let img = Arc::new(TexImage::from_loaded(loaded, enc));
        self.textures.images.insert(key, img.clone());
        Ok(img)
    }
}

/// pbrt-v4 `TextureMapping2D::Create`.
fn mapping_2d(
    params: &ParamSet,
    render_from_texture: &Transform,
    loc: &Loc,
) -> SceneResult<TextureMapping2D> {
    let texture_from_render = render_from_texture.inverse();
    let ty = params.get_one_string("mapping", "uv")?;
    Ok(match ty.as_str() {
        "uv" => TextureMapping2D::Uv {
            scale: Vec2::new(
                params.get_one_float("uscale", 1.0)?,
                params.get_one_float("vscale", 1.0)?,
            ),
            delta: Vec2::new(
                params.get_one_float("udelta", 0.0)?,
                params.get_one_float("vdelta", 0.0)?,
            ),
        },
        "spherical" => TextureMapping2D::Spherical {
            texture_from_render,
        },
        "cylindrical" => TextureMapping2D::Cylindrical {
            texture_from_render,
        },
        "planar" => TextureMapping2D::Planar {
            texture_from_render,
            vs: v3(params.get_one_vector3("v1", [1.0, 0.0, 0.0])?),
            vt: v3(params.get_one_vector3("v2", [0.0, 1.0, 0.0])?),
            delta: Vec2::new(
                params.get_one_float("udelta", 0.0)?,
                params.get_one_float("vdelta", 0.0)?,
            ),
        },
        other => {
            return Err(SceneError::at(
                &params.loc_of("mapping").unwrap_or_else(|| loc.clone()),
                format!(
                    "unknown 2D texture mapping \"{other}\" (uv, spherical, cylindrical, planar)"
                ),
            ))
        }
    })
}

/// pbrt-v4 `TextureMapping3D::Create`: texture space is the space of the CTM at the
/// `Texture` directive.
fn mapping_3d(render_from_texture: &Transform) -> TextureMapping3D {
    TextureMapping3D {
        texture_from_render: render_from_texture.inverse(),
    }
}

fn checkerboard(
    params: &ParamSet,
    render_from_texture: &Transform,
    loc: &Loc,
) -> SceneResult<Checkerboard> {
    match params.get_one_int("dimension", 2)? {
        2 => Ok(Checkerboard::Planar(mapping_2d(
            params,
            render_from_texture,
            loc,
        )?)),
        3 => Ok(Checkerboard::Solid(mapping_3d(render_from_texture))),
        d => Err(SceneError::at(
            &params.loc_of("dimension").unwrap_or_else(|| loc.clone()),
            format!("{d}-dimensional checkerboard (pbrt has 2 and 3)"),
        )),
    }
}

/// directionmix's `dir`, in render space.
fn direction(params: &ParamSet, render_from_texture: &Transform, loc: &Loc) -> SceneResult<Vec3> {
    let d = render_from_texture.vector(v3(params.get_one_vector3("dir", [0.0, 1.0, 0.0])?));
    if d.length_squared() <= 0.0 || !d.is_finite() {
        return Err(SceneError::at(
            &params.loc_of("dir").unwrap_or_else(|| loc.clone()),
            "directionmix \"dir\" must be a non-zero vector",
        ));
    }
    Ok(d.normalize())
}

/// pbrt-v4's `FloatScaledTexture::Create`: a constant factor of 1 on either side gives
/// the other texture, and a constant factor on an image texture is folded into the
/// image's own `scale`, which applies before `invert` (so `max(0, 1 - s v)`, not
/// `s max(0, 1 - v)`).
fn float_scaled(tex: Arc<FloatTexture>, scale: Arc<FloatTexture>) -> FloatTexture {
    for (t, s) in [(&tex, &scale), (&scale, &tex)] {
        if let FloatTexture::Constant(cs) = **s {
            if cs == 1.0 {
                return (**t).clone();
            }
            if let FloatTexture::Image(lookup) = &**t {
                let mut lookup = lookup.clone();
                lookup.scale *= cs;
                return FloatTexture::Image(lookup);
            }
        }
    }
    FloatTexture::Scaled { tex, scale }
}

/// pbrt-v4's `SpectrumScaledTexture::Create`: a constant factor of 1 gives the texture,
/// and a constant factor on an image texture is folded into the image's `scale`, which
/// applies before `invert` and the albedo clamp (so a reflectance map times 3 is clamped
/// to 1, not tripled).
fn spectrum_scaled(tex: Arc<SpectrumTexture>, scale: Arc<FloatTexture>) -> SpectrumTexture {
    if let FloatTexture::Constant(cs) = *scale {
        if cs == 1.0 {
            return (*tex).clone();
        }
        if let SpectrumTexture::Image { lookup, kind } = &*tex {
            let mut lookup = lookup.clone();
            lookup.scale *= cs;
            return SpectrumTexture::Image {
                lookup,
                kind: *kind,
            };
        }
    }
    SpectrumTexture::Scaled { tex, scale }
}
