//! RGB to spectrum by the sigmoid-polynomial model of Jakob and Hanika 2019, "A
//! Low-Dimensional Function Space for Efficient Spectral Upsampling"; the albedo,
//! unbounded and illuminant variants follow pbrt-v4 section 4.6.6.
//!
//! The coefficient table for sRGB is optimised at build time (see build.rs) and embedded.

use super::{DenseSpectrum, SampledSpectrum, SampledWavelengths};
use std::sync::OnceLock;

static TABLE_BYTES: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/srgb_sigmoid.coeff"));

/// The three polynomial coefficients of a sigmoid spectrum, for wavelength in nm:
/// s(lambda) = S(c0 lambda^2 + c1 lambda + c2), S(x) = 1/2 + x / (2 sqrt(1 + x^2)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SigmoidPolynomial {
    pub c: [f32; 3],
}

impl SigmoidPolynomial {
    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        let x = (self.c[0] * lambda + self.c[1]) * lambda + self.c[2];
        sigmoid(x)
    }
    /// All four wavelengths at once.
    #[inline]
    pub fn eval_sampled(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        let l = glam::Vec4::from_array(lambda.lambda());
        let x = (l * self.c[0] + self.c[1]) * l + self.c[2];
        let inf = x.is_finite_mask();
        let s = glam::Vec4::splat(0.5) + x * 0.5 / (glam::Vec4::ONE + x * x).map(f32::sqrt);
        // An infinite x (the table's saturated corners) is a step to 0 or 1.
        let step = glam::Vec4::select(x.cmpgt(glam::Vec4::ZERO), glam::Vec4::ONE, glam::Vec4::ZERO);
        SampledSpectrum(glam::Vec4::select(inf, s, step))
    }
    /// Maximum over 360-830 nm: at an end point or at the parabola's vertex.
    pub fn max_value(&self) -> f32 {
        let mut m = self.eval(360.0).max(self.eval(830.0));
        if self.c[0] != 0.0 {
            let l = -self.c[1] / (2.0 * self.c[0]);
            if (360.0..=830.0).contains(&l) {
                m = m.max(self.eval(l));
            }
        }
        m
    }
}

#[inline]
fn sigmoid(x: f32) -> f32 {
    let s = 0.5 + x / (2.0 * (1.0 + x * x).sqrt());
    // Selections, not branches, so lane loops over it vectorise.
    let limit = if x > 0.0 { 1.0 } else { 0.0 };
    if x.is_infinite() {
        limit
    } else {
        s
    }
}

/// The sRGB coefficient table: for the largest component index, its value z (on a
/// smoothstep-warped grid) and the other two relative to it.
pub struct RgbToSpectrumTable {
    res: usize,
    z_nodes: Vec<f32>,
    /// The coefficients as stored (little-endian f32), read where a lookup needs them:
    /// decoding all 9 MiB up front was two thirds of a small scene's start-up.
    coeffs: &'static [u8],
}

impl RgbToSpectrumTable {
    /// The embedded sRGB table.
    pub fn srgb() -> &'static Self {
        static T: OnceLock<RgbToSpectrumTable> = OnceLock::new();
        T.get_or_init(|| {
            Self::from_bytes(TABLE_BYTES).expect("embedded sigmoid table is well formed")
        })
    }

    /// Reads the binary format of the original `rgb2spec` ("SPEC", u32 res, res floats of
    /// z nodes, 3 * res^3 * 3 coefficient floats, little-endian).
    fn from_bytes(b: &'static [u8]) -> Option<Self> {
        if b.len() < 8 || &b[0..4] != b"SPEC" {
            return None;
        }
        let res = u32::from_le_bytes(b[4..8].try_into().ok()?) as usize;
        // res z nodes and 9 res^3 coefficients, checked so no header can overflow it.
        let bytes = res
            .checked_pow(3)
            .and_then(|r3| r3.checked_mul(9))
            .and_then(|c| c.checked_add(res))
            .and_then(|f| f.checked_mul(4))
            .and_then(|n| n.checked_add(8));
        if res < 2 || bytes != Some(b.len()) {
            return None;
        }
        let (z, coeffs) = b[8..].split_at(4 * res);
        Some(Self {
            res,
            z_nodes: z.chunks_exact(4).map(le_f32).collect(),
            coeffs,
        })
    }

    /// Coefficient `i` of the table.
    #[inline]
    fn coeff(&self, i: usize) -> f32 {
        le_f32(&self.coeffs[4 * i..4 * i + 4])
    }

    /// Coefficients of the sigmoid spectrum whose reflectance under the colour space's
    /// illuminant has the given RGB (each component in [0, 1]).
    pub fn lookup(&self, rgb: [f32; 3]) -> SigmoidPolynomial {
        let rgb = rgb.map(|v| v.clamp(0.0, 1.0));
        if rgb[0] == rgb[1] && rgb[1] == rgb[2] {
            // Grey: a constant, exactly representable as c0 = c1 = 0.
            let v = rgb[0];
            let c2 = (v - 0.5) / (v * (1.0 - v)).sqrt();
            return SigmoidPolynomial { c: [0.0, 0.0, c2] };
        }
        let maxc = if rgb[0] > rgb[1] {
            if rgb[0] > rgb[2] {
                0
            } else {
                2
            }
        } else if rgb[1] > rgb[2] {
            1
        } else {
            2
        };
        let res = self.res;
        let z = rgb[maxc];
        let scale = (res - 1) as f32 / z;
        let x = rgb[(maxc + 1) % 3] * scale;
        let y = rgb[(maxc + 2) % 3] * scale;
        let xi = (x as usize).min(res - 2);
        let yi = (y as usize).min(res - 2);
        let zi = find_interval(&self.z_nodes, z);
        let dx = x - xi as f32;
        let dy = y - yi as f32;
        let dz = (z - self.z_nodes[zi]) / (self.z_nodes[zi + 1] - self.z_nodes[zi]);
        let at = |xo: usize, yo: usize, zo: usize, c: usize| {
            self.coeff(3 * ((((maxc * res) + zi + zo) * res + yi + yo) * res + xi + xo) + c)
        };
        let mut c = [0.0; 3];
        for (i, ci) in c.iter_mut().enumerate() {
            let lerp = |t: f32, a: f32, b: f32| (1.0 - t) * a + t * b;
            *ci = lerp(
                dz,
                lerp(
                    dy,
                    lerp(dx, at(0, 0, 0, i), at(1, 0, 0, i)),
                    lerp(dx, at(0, 1, 0, i), at(1, 1, 0, i)),
                ),
                lerp(
                    dy,
                    lerp(dx, at(0, 0, 1, i), at(1, 0, 1, i)),
                    lerp(dx, at(0, 1, 1, i), at(1, 1, 1, i)),
                ),
            );
        }
        SigmoidPolynomial { c }
    }
}

fn le_f32(b: &[u8]) -> f32 {
    f32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

/// Largest index i with nodes[i] <= x, clamped to [0, len - 2].
fn find_interval(nodes: &[f32], x: f32) -> usize {
    let n = nodes.partition_point(|&v| v <= x);
    n.saturating_sub(1).min(nodes.len() - 2)
}

/// A reflectance in [0, 1] given as RGB (pbrt-v4 `RGBAlbedoSpectrum`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RgbAlbedoSpectrum {
    pub rsp: SigmoidPolynomial,
}

impl RgbAlbedoSpectrum {
    pub fn new(rgb: [f32; 3]) -> Self {
        Self {
            rsp: RgbToSpectrumTable::srgb().lookup(rgb),
        }
    }
}

/// An unbounded positive quantity given as RGB: a scaled sigmoid (pbrt-v4
/// `RGBUnboundedSpectrum`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RgbUnboundedSpectrum {
    pub scale: f32,
    pub rsp: SigmoidPolynomial,
}

impl RgbUnboundedSpectrum {
    pub fn new(rgb: [f32; 3]) -> Self {
        let m = rgb[0].max(rgb[1]).max(rgb[2]);
        let scale = 2.0 * m;
        let rsp = if scale > 0.0 {
            RgbToSpectrumTable::srgb().lookup(rgb.map(|v| v / scale))
        } else {
            RgbToSpectrumTable::srgb().lookup([0.0; 3])
        };
        Self { scale, rsp }
    }
    #[inline]
    pub fn eval_sampled(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        self.rsp.eval_sampled(lambda) * self.scale
    }
}

/// An emitter's RGB: the unbounded sigmoid times the colour space's illuminant, so that
/// RGB (1,1,1) emits the illuminant's spectrum (pbrt-v4 `RGBIlluminantSpectrum`).
#[derive(Clone, Debug, PartialEq)]
pub struct RgbIlluminantSpectrum {
    pub base: RgbUnboundedSpectrum,
    pub illuminant: &'static DenseSpectrum,
}

impl RgbIlluminantSpectrum {
    pub fn new(rgb: [f32; 3]) -> Self {
        Self {
            base: RgbUnboundedSpectrum::new(rgb),
            illuminant: super::named::std_illuminant_d65(),
        }
    }
    #[inline]
    pub fn eval_sampled(&self, lambda: &SampledWavelengths) -> SampledSpectrum {
        self.base.eval_sampled(lambda) * self.illuminant.eval_sampled(lambda)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::color::{spectrum_to_xyz_reflectance_d65, xyz_to_linear_srgb};

    /// The embedded table is accepted; a short one, a long one, a wrong magic and a
    /// resolution whose size overflows are not.
    #[test]
    fn only_a_well_formed_table_is_read() {
        assert!(RgbToSpectrumTable::from_bytes(TABLE_BYTES).is_some());
        assert!(RgbToSpectrumTable::from_bytes(&TABLE_BYTES[..TABLE_BYTES.len() - 4]).is_none());
        let longer: &'static [u8] = Vec::leak([TABLE_BYTES, &[0; 4]].concat());
        assert!(RgbToSpectrumTable::from_bytes(longer).is_none());
        let mut magic = TABLE_BYTES.to_vec();
        magic[0] = b'X';
        assert!(RgbToSpectrumTable::from_bytes(Vec::leak(magic)).is_none());
        let mut huge = TABLE_BYTES[..64].to_vec();
        huge[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(RgbToSpectrumTable::from_bytes(Vec::leak(huge)).is_none());
    }

    #[test]
    fn grey_is_constant() {
        let s = RgbToSpectrumTable::srgb().lookup([0.5, 0.5, 0.5]);
        assert!((s.eval(400.0) - 0.5).abs() < 1e-6 && (s.eval(700.0) - 0.5).abs() < 1e-6);
        let s = RgbToSpectrumTable::srgb().lookup([0.2, 0.2, 0.2]);
        assert!((s.eval(550.0) - 0.2).abs() < 1e-5);
    }

    /// Reflectance spectra from the table, seen under D65 through our 1 nm CIE tables,
    /// give back their sRGB within 0.5%: relative to each channel where it is at least
    /// 0.2, and relative to the colour's largest channel everywhere (a dark channel of a
    /// saturated colour carries ~1e-3 absolute error from the table's own 5 nm fit).
    #[test]
    fn albedo_round_trip_in_gamut() {
        let (mut worst_rel, mut worst_max) = (0.0f32, 0.0f32);
        let steps = [0.05f32, 0.2, 0.35, 0.5, 0.65, 0.8, 0.95];
        for &r in &steps {
            for &g in &steps {
                for &b in &steps {
                    let rgb = [r, g, b];
                    let s = RgbAlbedoSpectrum::new(rgb);
                    let xyz = spectrum_to_xyz_reflectance_d65(|l| s.rsp.eval(l));
                    let back = xyz_to_linear_srgb(xyz);
                    let m = r.max(g).max(b);
                    for c in 0..3 {
                        let e = (back[c] - rgb[c]).abs();
                        if rgb[c] >= 0.2 {
                            worst_rel = worst_rel.max(e / rgb[c]);
                        }
                        worst_max = worst_max.max(e / m);
                    }
                }
            }
        }
        assert!(worst_rel < 0.005, "worst relative error {worst_rel}");
        assert!(
            worst_max < 0.005,
            "worst error relative to the largest channel {worst_max}"
        );
    }

    #[test]
    fn unbounded_scales() {
        let lambda = SampledWavelengths::sample_visible(0.4);
        let s = RgbUnboundedSpectrum::new([4.0, 4.0, 4.0]).eval_sampled(&lambda);
        for i in 0..4 {
            assert!((s[i] - 4.0).abs() < 1e-4);
        }
    }
}
