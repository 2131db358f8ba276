//! pbrt-v4's procedural textures (`textures.h`, `textures.cpp`): bilinear corners
//! (`bilerp`), polka dots (`dots`), and the noise textures `fbm`, `wrinkled`, `windy`
//! and `marble`.
//!
//! The noise sums take zero differentials (prism traces none), which in pbrt's
//! antialiasing means every octave is summed; see [`super::noise`].

use super::noise::{fbm, noise2, turbulence};
use super::{TextureEvalContext, TextureMapping2D, TextureMapping3D};
use crate::spectrum::rgb::RgbAlbedoSpectrum;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use glam::{Vec2, Vec3};

/// pbrt's `Bilerp` weights of the corners (0,0), (1,0), (0,1), (1,1) at (s, t).
#[inline]
fn bilerp_weights(st: Vec2) -> [f32; 4] {
    let (s, t) = (st.x, st.y);
    [(1.0 - s) * (1.0 - t), s * (1.0 - t), (1.0 - s) * t, s * t]
}

/// pbrt-v4 `FloatBilerpTexture`: `v00` at (s, t) = (0, 0), `v10` at (1, 0), `v01` at
/// (0, 1) and `v11` at (1, 1), bilinear in between and extrapolated outside.
#[derive(Clone, Debug, PartialEq)]
pub struct FloatBilerp {
    pub mapping: TextureMapping2D,
    pub v00: f32,
    pub v01: f32,
    pub v10: f32,
    pub v11: f32,
}

impl FloatBilerp {
    /// Out of line, as every procedural case, so that the float texture's `evaluate`
    /// (and its constant case) keeps its size.
    #[inline(never)]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> f32 {
        let w = bilerp_weights(self.mapping.map(ctx));
        w[0] * self.v00 + w[1] * self.v10 + w[2] * self.v01 + w[3] * self.v11
    }
}

/// pbrt-v4 `SpectrumBilerpTexture`: the same over four spectra (each of the parameter's
/// kind), blended per wavelength.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrumBilerp {
    pub mapping: TextureMapping2D,
    pub v00: Spectrum,
    pub v01: Spectrum,
    pub v10: Spectrum,
    pub v11: Spectrum,
}

impl SpectrumBilerp {
    pub fn evaluate(
        &self,
        ctx: &TextureEvalContext,
        lambda: &SampledWavelengths,
    ) -> SampledSpectrum {
        let w = bilerp_weights(self.mapping.map(ctx));
        self.v00.sample(lambda) * w[0]
            + self.v10.sample(lambda) * w[1]
            + self.v01.sample(lambda) * w[2]
            + self.v11.sample(lambda) * w[3]
    }
}

/// The layout of pbrt-v4's polka dots over a 2D mapping.
#[derive(Clone, Debug, PartialEq)]
pub struct Dots {
    pub mapping: TextureMapping2D,
}

impl Dots {
    /// True inside a dot (pbrt-v4 `InsidePolkaDot`); out of line as [`FloatBilerp`]'s.
    #[inline(never)]
    pub fn inside(&self, ctx: &TextureEvalContext) -> bool {
        inside_polka_dot(self.mapping.map(ctx))
    }
}

/// pbrt-v4's `InsidePolkaDot`: unit cells centred on the integer points; the noise at
/// the cell's (s + 0.5, t + 0.5) decides whether it has a dot (where positive), and two
/// further noise values shift the dot's centre by up to 0.15 on each axis. Dots have a
/// radius of 0.35, so a dotted cell always covers its centre and never its corners.
pub fn inside_polka_dot(st: Vec2) -> bool {
    let s_cell = (st.x + 0.5).floor();
    let t_cell = (st.y + 0.5).floor();
    if noise2(s_cell + 0.5, t_cell + 0.5) > 0.0 {
        const RADIUS: f32 = 0.35;
        const MAX_SHIFT: f32 = 0.5 - RADIUS;
        let s_center = s_cell + MAX_SHIFT * noise2(s_cell + 1.5, t_cell + 2.8);
        let t_center = t_cell + MAX_SHIFT * noise2(s_cell + 4.5, t_cell + 9.8);
        let d = st - Vec2::new(s_center, t_center);
        return d.length_squared() < RADIUS * RADIUS;
    }
    false
}

/// pbrt-v4's float noise textures over a 3D mapping.
#[derive(Clone, Debug, PartialEq)]
pub enum NoiseTexture {
    /// `fbm`: `FBm` of `octaves` octaves with `roughness` omega.
    Fbm {
        mapping: TextureMapping3D,
        octaves: i32,
        omega: f32,
    },
    /// `wrinkled`: `Turbulence` with the same parameters.
    Wrinkled {
        mapping: TextureMapping3D,
        octaves: i32,
        omega: f32,
    },
    /// `windy`: |FBm(0.1 p, omega 0.5, 3 octaves)| (the wind's strength) times
    /// FBm(p, 0.5, 6) (the wave height).
    Windy { mapping: TextureMapping3D },
}

impl NoiseTexture {
    /// Kept out of line: the noise sums are long, and the float texture enum's other
    /// cases should not grow around them.
    #[inline(never)]
    pub fn evaluate(&self, ctx: &TextureEvalContext) -> f32 {
        let z = Vec3::ZERO;
        match self {
            NoiseTexture::Fbm {
                mapping,
                octaves,
                omega,
            } => fbm(mapping.map(ctx), z, z, *omega, *octaves),
            NoiseTexture::Wrinkled {
                mapping,
                octaves,
                omega,
            } => turbulence(mapping.map(ctx), z, z, *omega, *octaves),
            NoiseTexture::Windy { mapping } => {
                let p = mapping.map(ctx);
                let wind_strength = fbm(0.1 * p, z, z, 0.5, 3);
                let wave_height = fbm(p, z, z, 0.5, 6);
                wind_strength.abs() * wave_height
            }
        }
    }
}

/// pbrt-v4's marble colours, the control points of its spline.
pub const MARBLE_COLORS: [[f32; 3]; 9] = [
    [0.58, 0.58, 0.6],
    [0.58, 0.58, 0.6],
    [0.58, 0.58, 0.6],
    [0.5, 0.5, 0.5],
    [0.6, 0.59, 0.58],
    [0.58, 0.58, 0.6],
    [0.58, 0.58, 0.6],
    [0.2, 0.2, 0.33],
    [0.58, 0.58, 0.6],
];

/// pbrt-v4 `MarbleTexture`: stripes along texture-space y, perturbed by FBm, coloured
/// by a cubic Bezier segment of [`MARBLE_COLORS`] and scaled by 1.5.
#[derive(Clone, Debug, PartialEq)]
pub struct Marble {
    pub mapping: TextureMapping3D,
    pub octaves: i32,
    /// `roughness`.
    pub omega: f32,
    pub scale: f32,
    pub variation: f32,
}

impl Marble {
    /// The marble's linear sRGB colour at the shading point.
    pub fn rgb(&self, ctx: &TextureEvalContext) -> [f32; 3] {
        let p = self.scale * self.mapping.map(ctx);
        let z = Vec3::ZERO;
        let marble = p.y + self.variation * fbm(p, z, z, self.omega, self.octaves);
        marble_spline(0.5 + 0.5 * marble.sin())
    }

    /// As pbrt-v4, the colour is upsampled as an albedo whatever the parameter using the
    /// texture (its components are at most 0.9; they are clamped to [0, 1] all the same,
    /// as a non-finite point's NaN would be).
    #[inline(never)]
    pub fn evaluate(
        &self,
        ctx: &TextureEvalContext,
        lambda: &SampledWavelengths,
    ) -> SampledSpectrum {
        let rgb = self
            .rgb(ctx)
            .map(|c| if c > 0.0 { c.min(1.0) } else { 0.0 });
        RgbAlbedoSpectrum::new(rgb).rsp.eval_sampled(lambda)
    }
}

/// pbrt's marble spline at t in [0, 1]: six segments of four consecutive colours, each
/// evaluated as a cubic Bezier curve (de Casteljau with pbrt's `Lerp`), times 1.5.
pub fn marble_spline(t: f32) -> [f32; 3] {
    const N_SEG: usize = MARBLE_COLORS.len() - 3;
    let x = t * N_SEG as f32;
    // A NaN t casts to 0; t is at most 1, whose segment is the last.
    let first = (x.floor().max(0.0) as usize).min(N_SEG - 1);
    let u = x - first as f32;
    let lerp = |a: [f32; 3], b: [f32; 3]| [0, 1, 2].map(|i| (1.0 - u) * a[i] + u * b[i]);
    let cp = &MARBLE_COLORS[first..first + 4];
    let a = [lerp(cp[0], cp[1]), lerp(cp[1], cp[2]), lerp(cp[2], cp[3])];
    let b = [lerp(a[0], a[1]), lerp(a[1], a[2])];
    lerp(b[0], b[1]).map(|c| 1.5 * c)
}

#[cfg(test)]
mod tests {
    use super::super::noise::noise;
    use super::*;
    use crate::geometry::Transform;

    fn at_uv(uv: Vec2) -> TextureEvalContext {
        TextureEvalContext {
            p: Vec3::new(uv.x, uv.y, 0.0),
            n: Vec3::Z,
            uv,
        }
    }

    fn at_p(p: Vec3) -> TextureEvalContext {
        TextureEvalContext {
            p,
            n: Vec3::Z,
            uv: Vec2::ZERO,
        }
    }

    fn identity3() -> TextureMapping3D {
        TextureMapping3D {
            texture_from_render: Transform::IDENTITY,
        }
    }

    #[test]
    fn bilerp_corners_and_centre() {
        let b = FloatBilerp {
            mapping: TextureMapping2D::default(),
            v00: 1.0,
            v01: 2.0,
            v10: 4.0,
            v11: 8.0,
        };
        assert_eq!(b.evaluate(&at_uv(Vec2::new(0.0, 0.0))), 1.0);
        assert_eq!(b.evaluate(&at_uv(Vec2::new(0.0, 1.0))), 2.0);
        assert_eq!(b.evaluate(&at_uv(Vec2::new(1.0, 0.0))), 4.0);
        assert_eq!(b.evaluate(&at_uv(Vec2::new(1.0, 1.0))), 8.0);
        assert_eq!(b.evaluate(&at_uv(Vec2::new(0.5, 0.5))), 15.0 / 4.0);
        // Linear along an edge; the mapping applies (uscale 2 puts v10 at u = 0.5).
        assert_eq!(b.evaluate(&at_uv(Vec2::new(0.25, 0.0))), 1.75);
        let scaled = FloatBilerp {
            mapping: TextureMapping2D::Uv {
                scale: Vec2::new(2.0, 1.0),
                delta: Vec2::ZERO,
            },
            ..b.clone()
        };
        assert_eq!(scaled.evaluate(&at_uv(Vec2::new(0.5, 0.0))), 4.0);

        let lambda = SampledWavelengths::sample_visible(0.42);
        let s = SpectrumBilerp {
            mapping: TextureMapping2D::default(),
            v00: Spectrum::Constant(0.0),
            v01: Spectrum::Constant(0.25),
            v10: Spectrum::Constant(0.5),
            v11: Spectrum::Constant(1.0),
        };
        let corners = [
            (Vec2::new(0.0, 0.0), 0.0),
            (Vec2::new(0.0, 1.0), 0.25),
            (Vec2::new(1.0, 0.0), 0.5),
            (Vec2::new(1.0, 1.0), 1.0),
            (Vec2::new(0.5, 0.5), 1.75 / 4.0),
        ];
        for (uv, want) in corners {
            let v = s.evaluate(&at_uv(uv), &lambda);
            assert!((0..4).all(|i| v[i] == want), "{uv}: {v:?}");
        }
    }

    #[test]
    fn dots_cover_dotted_cell_centres_and_miss_corners() {
        let dots = Dots {
            mapping: TextureMapping2D::default(),
        };
        let (mut dotted, mut empty) = (0, 0);
        for i in -6..6 {
            for j in -6..6 {
                let (s, t) = (i as f32, j as f32);
                let has_dot = noise(Vec3::new(s + 0.5, t + 0.5, 0.5)) > 0.0;
                let centre = dots.inside(&at_uv(Vec2::new(s, t)));
                // pbrt puts a dot (of radius 0.35, shifted at most 0.15 per axis) in
                // the cells where that noise value is positive.
                assert_eq!(centre, has_dot, "cell ({i}, {j})");
                if has_dot {
                    dotted += 1;
                } else {
                    empty += 1;
                    // No point of an empty cell is inside.
                    for (ds, dt) in [(0.2, 0.1), (-0.3, 0.3), (0.1, -0.45)] {
                        assert!(!dots.inside(&at_uv(Vec2::new(s + ds, t + dt))));
                    }
                }
                // A dot never reaches its cell's corners.
                for (ds, dt) in [(0.49, 0.49), (-0.49, 0.49), (0.49, -0.49), (-0.49, -0.49)] {
                    assert!(!dots.inside(&at_uv(Vec2::new(s + ds, t + dt))));
                }
            }
        }
        assert!(dotted > 20 && empty > 20, "{dotted} dotted, {empty} empty");
        // The centre of a dot follows pbrt's two shift noises: just inside its radius
        // from the shifted centre is in, just outside is out (both taken across the
        // cell's centre, so that they stay in the cell).
        let (s, t) = (0..)
            .map(|i| (i as f32, 2.0))
            .find(|&(s, t)| noise(Vec3::new(s + 0.5, t + 0.5, 0.5)) > 0.0)
            .unwrap();
        let sc = s + 0.15 * noise(Vec3::new(s + 1.5, t + 2.8, 0.5));
        let tc = t + 0.15 * noise(Vec3::new(s + 4.5, t + 9.8, 0.5));
        let c = Vec2::new(sc, tc);
        let dir = (Vec2::new(s, t) - c).try_normalize().unwrap_or(Vec2::X);
        assert!(inside_polka_dot(c + 0.349 * dir));
        assert!(!inside_polka_dot(c + 0.351 * dir));
    }

    #[test]
    fn noise_textures_follow_fbm_and_turbulence() {
        let z = Vec3::ZERO;
        let scale2 = TextureMapping3D {
            texture_from_render: Transform::scale(Vec3::splat(2.0)).unwrap(),
        };
        let f = NoiseTexture::Fbm {
            mapping: scale2.clone(),
            octaves: 8,
            omega: 0.5,
        };
        let w = NoiseTexture::Wrinkled {
            mapping: scale2,
            octaves: 8,
            omega: 0.5,
        };
        let windy = NoiseTexture::Windy {
            mapping: identity3(),
        };
        let mut fmax = 0.0f32;
        for k in 0..200 {
            let p = Vec3::new(
                0.137 * k as f32,
                0.71 - 0.05 * k as f32,
                0.3 + 0.011 * k as f32,
            );
            let c = at_p(p);
            let vf = f.evaluate(&c);
            assert_eq!(vf, fbm(2.0 * p, z, z, 0.5, 8));
            let vw = w.evaluate(&c);
            assert_eq!(vw, turbulence(2.0 * p, z, z, 0.5, 8));
            // Turbulence is a sum of non-negative terms, at least pbrt's 0.2 omega^8.
            assert!(vw >= 0.2 / 256.0, "{vw}");
            let vy = windy.evaluate(&c);
            assert_eq!(vy, fbm(0.1 * p, z, z, 0.5, 3).abs() * fbm(p, z, z, 0.5, 6));
            assert!(vf.is_finite() && vw.is_finite() && vy.is_finite());
            // Bounded by the sum of octave weights (noise is within about [-1, 1]).
            assert!(vf.abs() < 2.0 && vw < 2.0 && vy.abs() < 4.0);
            fmax = fmax.max(vf.abs());
        }
        assert!(fmax > 0.05, "{fmax}");
    }

    #[test]
    fn marble_spline_stays_within_its_colour_table() {
        // The Bezier segments stay in the control points' convex hull, so each channel
        // is within 1.5 times the table's range.
        let lo = [0.2f32, 0.2, 0.33].map(|c| 1.5 * c);
        let hi = [0.6f32, 0.59, 0.6].map(|c| 1.5 * c);
        // At t = 0 and 1 the spline is at the first and last control point.
        for (t, k) in [(0.0, 0), (1.0, 8)] {
            for (i, c) in marble_spline(t).iter().enumerate() {
                assert!((c - 1.5 * MARBLE_COLORS[k][i]).abs() < 1e-6);
            }
        }
        // Segment 5 (control points 5 to 8, the dark vein at 7) at u = 2/3, worked by
        // hand: 0.58 - 0.38 * 3 (1 - u) u^2 = 0.58 - 0.38 * 4/9 in red, times 1.5.
        let v = marble_spline((5.0 + 2.0 / 3.0) / 6.0);
        assert!(
            (v[0] - 1.5 * (0.58 - 0.38 * 4.0 / 9.0)).abs() < 1e-5,
            "{v:?}"
        );
        for k in 0..=1000 {
            let rgb = marble_spline(k as f32 / 1000.0);
            for c in 0..3 {
                assert!(
                    rgb[c] >= lo[c] - 1e-6 && rgb[c] <= hi[c] + 1e-6,
                    "{k}: {rgb:?}"
                );
            }
        }
        let m = Marble {
            mapping: identity3(),
            octaves: 8,
            omega: 0.5,
            scale: 1.0,
            variation: 0.2,
        };
        let lambda = SampledWavelengths::sample_visible(0.55);
        let (mut darkest, mut lightest) = (f32::MAX, 0.0f32);
        for k in 0..400 {
            let p = Vec3::new(0.3 * k as f32, 0.05 * k as f32 - 7.0, 0.2);
            let rgb = m.rgb(&at_p(p));
            for c in 0..3 {
                assert!(
                    rgb[c] >= lo[c] - 1e-6 && rgb[c] <= hi[c] + 1e-6,
                    "{p}: {rgb:?}"
                );
            }
            darkest = darkest.min(rgb[0]);
            lightest = lightest.max(rgb[0]);
            let v = m.evaluate(&at_p(p), &lambda);
            assert!(
                (0..4).all(|i| v[i].is_finite() && (0.0..=1.0).contains(&v[i])),
                "{v:?}"
            );
        }
        // Veins: the stripes reach both the dark vein (red at least 0.617) and the
        // light colours.
        assert!(darkest < 0.7 && lightest > 0.85, "{darkest} {lightest}");
    }
}
