//! Textures (pbrt-v4 chapter 10, `textures.h`): float and spectrum textures as closed
//! enums evaluated at a shading point, with their coordinate mappings and image maps.
//!
//! Classes: constant, scale, mix, directionmix, checkerboard (2D and 3D), imagemap, and
//! the procedural bilerp, dots, fbm, wrinkled, windy and marble ([`procedural`], over
//! pbrt's Perlin noise in [`noise`]).
//! A constant texture costs one branch over evaluating its `Spectrum`, so untextured
//! materials stay on the old fast path. prism has no ray differentials: every lookup is
//! a point lookup (pbrt's filters with a zero footprint).

pub mod image;
pub mod mapping;
pub mod noise;
pub mod procedural;

pub use image::{ColorEncoding, ImageFilter, TexImage, WrapMode};
pub use mapping::{TextureMapping2D, TextureMapping3D};
pub use procedural::{Dots, FloatBilerp, Marble, NoiseTexture, SpectrumBilerp};

use crate::spectrum::rgb::{RgbAlbedoSpectrum, RgbIlluminantSpectrum, RgbUnboundedSpectrum};
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// How a spectrum parameter is meant (pbrt-v4 `SpectrumType`): it decides how RGB is
/// upsampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SpectrumKind {
    Albedo,
    Unbounded,
    Illuminant,
}

/// What a texture sees of a shading point (pbrt-v4 `TextureEvalContext`, less the
/// differentials).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureEvalContext {
    /// Position in render (world) space.
    pub p: Vec3,
    /// Geometric normal.
    pub n: Vec3,
    /// Surface (u, v) parameterisation.
    pub uv: Vec2,
}

/// An image lookup as pbrt's image textures do it: map, flip t (images start at the
/// top row), filter, then scale and optionally invert.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageLookup {
    pub image: Arc<TexImage>,
    pub mapping: TextureMapping2D,
    pub filter: ImageFilter,
    pub wrap: WrapMode,
    pub scale: f32,
    pub invert: bool,
}

impl ImageLookup {
    #[inline]
    fn st(&self, ctx: &TextureEvalContext) -> [f32; 2] {
        let st = self.mapping.map(ctx);
        [st.x, 1.0 - st.y]
    }

    #[inline]
    pub fn rgb(&self, ctx: &TextureEvalContext) -> [f32; 3] {
        let v = self.image.lookup_rgb(self.st(ctx), self.filter, self.wrap);
        let v = v.map(|c| self.scale * c);
        if self.invert {
            v.map(|c| (1.0 - c).max(0.0))
        } else {
            v.map(|c| c.max(0.0))
        }
    }

    #[inline]
    pub fn float(&self, ctx: &TextureEvalContext) -> f32 {
        let v = self.scale
            * self
                .image
                .lookup_float(self.st(ctx), self.filter, self.wrap);
        if self.invert {
            (1.0 - v).max(0.0)
        } else {
            v
        }
    }
}

/// Where a checkerboard's squares are laid out.
#[derive(Clone, Debug, PartialEq)]
pub enum Checkerboard {
    /// Unit squares in (s, t).
    Planar(TextureMapping2D),
    /// Unit cubes in texture space.
    Solid(TextureMapping3D),
}

impl Checkerboard {
    /// True where the second texture shows: cells whose integer coordinates sum to an
    /// odd number (pbrt-v4 `Checkerboard` with a zero filter width).
    #[inline]
    pub fn odd(&self, ctx: &TextureEvalContext) -> bool {
        let sum = match self {
            Checkerboard::Planar(m) => {
                let st = m.map(ctx).floor();
                st.x as i64 + st.y as i64
            }
            Checkerboard::Solid(m) => {
                let p = m.map(ctx).floor();
                p.x as i64 + p.y as i64 + p.z as i64
            }
        };
        sum & 1 == 1
    }
}

/// A scalar-valued texture (roughness, amounts, thickness).
#[derive(Clone, Debug, PartialEq)]
pub enum FloatTexture {
    Constant(f32),
    Image(Box<ImageLookup>),
    /// `tex * scale`.
    Scaled {
        tex: Arc<FloatTexture>,
        scale: Arc<FloatTexture>,
    },
    /// `(1 - amount) tex1 + amount tex2`.
    Mix {
        tex1: Arc<FloatTexture>,
        tex2: Arc<FloatTexture>,
        amount: Arc<FloatTexture>,
    },
    /// `a tex1 + (1 - a) tex2` with a = |n . dir|.
    DirectionMix {
        tex1: Arc<FloatTexture>,
        tex2: Arc<FloatTexture>,
        dir: Vec3,
    },
    Checkerboard {
        board: Box<Checkerboard>,
        tex1: Arc<FloatTexture>,
        tex2: Arc<FloatTexture>,
    },
    /// pbrt-v4 `bilerp`.
    Bilerp(Box<FloatBilerp>),
    /// pbrt-v4 `dots`: `inside` in the polka dots, `outside` elsewhere.
    Dots {
        dots: Box<Dots>,
        inside: Arc<FloatTexture>,
        outside: Arc<FloatTexture>,
    },
    /// pbrt-v4 `fbm`, `wrinkled` and `windy`.
    Noise(Box<NoiseTexture>),
}

impl FloatTexture {
    /// The value, if it is the same everywhere.
    pub fn as_constant(&self) -> Option<f32> {
        match self {
            FloatTexture::Constant(c) => Some(*c),
            _ => None,
        }
    }

    pub fn evaluate(&self, ctx: &TextureEvalContext) -> f32 {
        match self {
            FloatTexture::Constant(c) => *c,
            FloatTexture::Image(l) => l.float(ctx),
            FloatTexture::Scaled { tex, scale } => {
                let s = scale.evaluate(ctx);
                if s == 0.0 {
                    0.0
                } else {
                    tex.evaluate(ctx) * s
                }
            }
            FloatTexture::Mix { tex1, tex2, amount } => {
                let a = amount.evaluate(ctx);
                let t1 = if a != 1.0 { tex1.evaluate(ctx) } else { 0.0 };
                let t2 = if a != 0.0 { tex2.evaluate(ctx) } else { 0.0 };
                (1.0 - a) * t1 + a * t2
            }
            FloatTexture::DirectionMix { tex1, tex2, dir } => {
                let a = ctx.n.dot(*dir).abs();
                let t1 = if a != 0.0 { tex1.evaluate(ctx) } else { 0.0 };
                let t2 = if a != 1.0 { tex2.evaluate(ctx) } else { 0.0 };
                a * t1 + (1.0 - a) * t2
            }
            FloatTexture::Checkerboard { board, tex1, tex2 } => {
                if board.odd(ctx) {
                    tex2.evaluate(ctx)
                } else {
                    tex1.evaluate(ctx)
                }
            }
            FloatTexture::Bilerp(b) => b.evaluate(ctx),
            FloatTexture::Dots {
                dots,
                inside,
                outside,
            } => {
                if dots.inside(ctx) {
                    inside.evaluate(ctx)
                } else {
                    outside.evaluate(ctx)
                }
            }
            FloatTexture::Noise(t) => t.evaluate(ctx),
        }
    }
}

/// A spectrum-valued texture (reflectances, conductor constants).
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumTexture {
    Constant(Spectrum),
    /// An RGB image, upsampled per lookup according to `kind` as pbrt-v4's
    /// `SpectrumImageTexture` does (albedo clamped to [0, 1]).
    Image {
        lookup: Box<ImageLookup>,
        kind: SpectrumKind,
    },
    Scaled {
        tex: Arc<SpectrumTexture>,
        scale: Arc<FloatTexture>,
    },
    Mix {
        tex1: Arc<SpectrumTexture>,
        tex2: Arc<SpectrumTexture>,
        amount: Arc<FloatTexture>,
    },
    DirectionMix {
        tex1: Arc<SpectrumTexture>,
        tex2: Arc<SpectrumTexture>,
        dir: Vec3,
    },
    Checkerboard {
        board: Box<Checkerboard>,
        tex1: Arc<SpectrumTexture>,
        tex2: Arc<SpectrumTexture>,
    },
    /// pbrt-v4 `bilerp` over four spectra of the parameter's kind.
    Bilerp(Box<SpectrumBilerp>),
    /// pbrt-v4 `dots`.
    Dots {
        dots: Box<Dots>,
        inside: Arc<SpectrumTexture>,
        outside: Arc<SpectrumTexture>,
    },
    /// pbrt-v4 `marble`, always upsampled as an albedo (as pbrt-v4 does).
    Marble(Box<Marble>),
}

impl From<Spectrum> for SpectrumTexture {
    fn from(s: Spectrum) -> Self {
        SpectrumTexture::Constant(s)
    }
}

impl From<f32> for FloatTexture {
    fn from(v: f32) -> Self {
        FloatTexture::Constant(v)
    }
}

impl SpectrumTexture {
    #[inline]
    pub fn evaluate(
        &self,
        ctx: &TextureEvalContext,
        lambda: &SampledWavelengths,
    ) -> SampledSpectrum {
        match self {
            SpectrumTexture::Constant(s) => s.sample(lambda),
            _ => self.evaluate_varying(ctx, lambda),
        }
    }

    /// Everything but the constant case, kept out of line so that the constant case
    /// inlines into the material code.
    #[inline(never)]
    fn evaluate_varying(
        &self,
        ctx: &TextureEvalContext,
        lambda: &SampledWavelengths,
    ) -> SampledSpectrum {
        match self {
            SpectrumTexture::Constant(s) => s.sample(lambda),
            SpectrumTexture::Image { lookup, kind } => {
                let rgb = lookup.rgb(ctx);
                match kind {
                    SpectrumKind::Albedo => RgbAlbedoSpectrum::new(rgb.map(|c| c.min(1.0)))
                        .rsp
                        .eval_sampled(lambda),
                    SpectrumKind::Unbounded => RgbUnboundedSpectrum::new(rgb).eval_sampled(lambda),
                    SpectrumKind::Illuminant => {
                        RgbIlluminantSpectrum::new(rgb).eval_sampled(lambda)
                    }
                }
            }
            SpectrumTexture::Scaled { tex, scale } => {
                let s = scale.evaluate(ctx);
                if s == 0.0 {
                    SampledSpectrum::ZERO
                } else {
                    tex.evaluate(ctx, lambda) * s
                }
            }
            SpectrumTexture::Mix { tex1, tex2, amount } => {
                let a = amount.evaluate(ctx);
                let mut v = SampledSpectrum::ZERO;
                if a != 1.0 {
                    v += tex1.evaluate(ctx, lambda) * (1.0 - a);
                }
                if a != 0.0 {
                    v += tex2.evaluate(ctx, lambda) * a;
                }
                v
            }
            SpectrumTexture::DirectionMix { tex1, tex2, dir } => {
                let a = ctx.n.dot(*dir).abs();
                let mut v = SampledSpectrum::ZERO;
                if a != 0.0 {
                    v += tex1.evaluate(ctx, lambda) * a;
                }
                if a != 1.0 {
                    v += tex2.evaluate(ctx, lambda) * (1.0 - a);
                }
                v
            }
            SpectrumTexture::Checkerboard { board, tex1, tex2 } => {
                if board.odd(ctx) {
                    tex2.evaluate(ctx, lambda)
                } else {
                    tex1.evaluate(ctx, lambda)
                }
            }
            SpectrumTexture::Bilerp(b) => b.evaluate(ctx, lambda),
            SpectrumTexture::Dots {
                dots,
                inside,
                outside,
            } => {
                if dots.inside(ctx) {
                    inside.evaluate(ctx, lambda)
                } else {
                    outside.evaluate(ctx, lambda)
                }
            }
            SpectrumTexture::Marble(m) => m.evaluate(ctx, lambda),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(uv: Vec2) -> TextureEvalContext {
        TextureEvalContext {
            p: Vec3::new(uv.x, uv.y, 0.0),
            n: Vec3::Z,
            uv,
        }
    }

    fn c(v: f32) -> Arc<FloatTexture> {
        Arc::new(FloatTexture::Constant(v))
    }

    #[test]
    fn checkerboard_alternates_by_cell_parity() {
        let board = Box::new(Checkerboard::Planar(TextureMapping2D::Uv {
            scale: Vec2::splat(4.0),
            delta: Vec2::ZERO,
        }));
        let t = FloatTexture::Checkerboard {
            board,
            tex1: c(1.0),
            tex2: c(0.0),
        };
        // Cells of 1/4 in uv: (0,0) even, (1,0) odd, (1,1) even, negative cells too.
        assert_eq!(t.evaluate(&at(Vec2::new(0.1, 0.1))), 1.0);
        assert_eq!(t.evaluate(&at(Vec2::new(0.3, 0.1))), 0.0);
        assert_eq!(t.evaluate(&at(Vec2::new(0.3, 0.3))), 1.0);
        assert_eq!(t.evaluate(&at(Vec2::new(-0.1, 0.1))), 0.0);
        let solid = FloatTexture::Checkerboard {
            board: Box::new(Checkerboard::Solid(TextureMapping3D {
                texture_from_render: crate::geometry::Transform::IDENTITY,
            })),
            tex1: c(1.0),
            tex2: c(0.0),
        };
        let mut ctx = at(Vec2::ZERO);
        ctx.p = Vec3::new(0.5, 0.5, 0.5);
        assert_eq!(solid.evaluate(&ctx), 1.0);
        ctx.p = Vec3::new(0.5, 0.5, 1.5);
        assert_eq!(solid.evaluate(&ctx), 0.0);
        ctx.p = Vec3::new(1.5, -0.5, 0.5);
        assert_eq!(solid.evaluate(&ctx), 1.0);
    }

    #[test]
    fn scale_mix_and_direction_mix() {
        let ctx = at(Vec2::new(0.5, 0.5));
        let s = FloatTexture::Scaled {
            tex: c(3.0),
            scale: c(0.5),
        };
        assert_eq!(s.evaluate(&ctx), 1.5);
        let m = FloatTexture::Mix {
            tex1: c(2.0),
            tex2: c(4.0),
            amount: c(0.25),
        };
        assert_eq!(m.evaluate(&ctx), 2.5);
        // |n . dir| = cos 60 degrees = 0.5 weights tex1.
        let d = FloatTexture::DirectionMix {
            tex1: c(2.0),
            tex2: c(4.0),
            dir: Vec3::new(0.0, 3f32.sqrt() / 2.0, 0.5),
        };
        assert!((d.evaluate(&ctx) - 3.0).abs() < 1e-6);
        let lambda = SampledWavelengths::sample_visible(0.3);
        let sm = SpectrumTexture::Mix {
            tex1: Arc::new(Spectrum::Constant(0.2).into()),
            tex2: Arc::new(Spectrum::Constant(0.6).into()),
            amount: c(0.5),
        };
        let v = sm.evaluate(&ctx, &lambda);
        assert!((0..4).all(|i| (v[i] - 0.4).abs() < 1e-6));
    }

    #[test]
    fn image_texture_flips_t_and_converts_rgb() {
        // 1x2: top row red, bottom row grey 0.5.
        let image = Arc::new(TexImage {
            width: 1,
            height: 2,
            rgb: vec![[1.0, 0.0, 0.0], [0.5, 0.5, 0.5]],
            alpha: None,
        });
        let lookup = |scale, invert| {
            Box::new(ImageLookup {
                image: image.clone(),
                mapping: TextureMapping2D::default(),
                filter: ImageFilter::Point,
                wrap: WrapMode::Clamp,
                scale,
                invert,
            })
        };
        let lambda = SampledWavelengths::sample_visible(0.6);
        let t = SpectrumTexture::Image {
            lookup: lookup(1.0, false),
            kind: SpectrumKind::Albedo,
        };
        // v = 0.25 is the bottom row: grey.
        let v = t.evaluate(&at(Vec2::new(0.5, 0.25)), &lambda);
        assert!((0..4).all(|i| (v[i] - 0.5).abs() < 1e-5), "{v:?}");
        // Albedo RGB is clamped to 1; unbounded keeps the scale.
        let t = SpectrumTexture::Image {
            lookup: lookup(4.0, false),
            kind: SpectrumKind::Albedo,
        };
        let v = t.evaluate(&at(Vec2::new(0.5, 0.25)), &lambda);
        assert!((0..4).all(|i| (v[i] - 1.0).abs() < 1e-5), "{v:?}");
        let t = SpectrumTexture::Image {
            lookup: lookup(4.0, false),
            kind: SpectrumKind::Unbounded,
        };
        let v = t.evaluate(&at(Vec2::new(0.5, 0.25)), &lambda);
        assert!((0..4).all(|i| (v[i] - 2.0).abs() < 1e-3), "{v:?}");
        // Point lookups read the first channel (red = 1, inverted to 0); bilinear
        // ones average RGB (1/3, inverted to 2/3).
        let f = FloatTexture::Image(lookup(1.0, true));
        assert_eq!(f.evaluate(&at(Vec2::new(0.5, 0.75))), 0.0);
        let f = FloatTexture::Image(Box::new(ImageLookup {
            filter: ImageFilter::Bilinear,
            ..*lookup(1.0, true)
        }));
        assert!((f.evaluate(&at(Vec2::new(0.5, 0.75))) - 2.0 / 3.0).abs() < 1e-6);
    }

    /// The procedural cases are boxed so that the enums, and with them every
    /// material's constant case, keep the size they had without them.
    #[test]
    fn procedural_cases_do_not_grow_the_enums() {
        use std::mem::size_of;
        // A float texture is as large as its direction mix (two pointers and a vector);
        // a spectrum texture as its constant spectrum, plus the tag.
        assert!(
            size_of::<FloatTexture>() <= 32,
            "{}",
            size_of::<FloatTexture>()
        );
        assert!(size_of::<SpectrumTexture>() <= size_of::<Spectrum>() + 8);
    }
}
