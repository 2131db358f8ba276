//! Colorimetry: spectra to CIE 1931 XYZ and XYZ to linear sRGB / Rec.709 (IEC 61966-2-1).

use super::data::cie::{CIE_LAMBDA_MIN, CIE_SAMPLES, CIE_X, CIE_Y, CIE_Y_INTEGRAL, CIE_Z};
use super::DenseSpectrum;
use super::{SampledSpectrum, SampledWavelengths, N_LAMBDA};
use std::sync::OnceLock;

/// Linear sRGB from XYZ (D65 white).
pub const XYZ_TO_SRGB: [[f32; 3]; 3] = [
    [3.240_454_2, -1.537_138_5, -0.498_531_4],
    [-0.969_266, 1.876_010_8, 0.041_556],
    [0.055_643_4, -0.204_025_9, 1.057_225_2],
];

#[inline]
pub fn xyz_to_linear_srgb(xyz: [f32; 3]) -> [f32; 3] {
    let m = &XYZ_TO_SRGB;
    [
        m[0][0] * xyz[0] + m[0][1] * xyz[1] + m[0][2] * xyz[2],
        m[1][0] * xyz[0] + m[1][1] * xyz[1] + m[1][2] * xyz[2],
        m[2][0] * xyz[0] + m[2][1] * xyz[1] + m[2][2] * xyz[2],
    ]
}

/// XYZ from linear sRGB (D65 white), the inverse of `XYZ_TO_SRGB`.
pub const SRGB_TO_XYZ: [[f32; 3]; 3] = [
    [0.412_456_4, 0.357_576_1, 0.180_437_5],
    [0.212_672_9, 0.715_152_2, 0.072_175],
    [0.019_333_9, 0.119_192, 0.950_304_1],
];

#[inline]
pub fn linear_srgb_to_xyz(rgb: [f32; 3]) -> [f32; 3] {
    let m = &SRGB_TO_XYZ;
    [
        m[0][0] * rgb[0] + m[0][1] * rgb[1] + m[0][2] * rgb[2],
        m[1][0] * rgb[0] + m[1][1] * rgb[1] + m[1][2] * rgb[2],
        m[2][0] * rgb[0] + m[2][1] * rgb[1] + m[2][2] * rgb[2],
    ]
}

/// Rec.709 luminance of linear RGB.
#[inline]
pub fn luminance(rgb: [f32; 3]) -> f32 {
    0.212_671 * rgb[0] + 0.715_160 * rgb[1] + 0.072_169 * rgb[2]
}

/// The colour matching functions as dense spectra: the reference form of the film's
/// sample-to-RGB conversion, which `sampled_to_linear_srgb` must match, and what
/// tests weigh single wavelengths by.
pub struct Cmf {
    pub x: DenseSpectrum,
    pub y: DenseSpectrum,
    pub z: DenseSpectrum,
}

pub fn cmf() -> &'static Cmf {
    static C: OnceLock<Cmf> = OnceLock::new();
    C.get_or_init(|| {
        let at = |t: &[f32; CIE_SAMPLES], l: f32| {
            t[((l - CIE_LAMBDA_MIN) as usize).min(CIE_SAMPLES - 1)]
        };
        Cmf {
            x: DenseSpectrum::from_fn(|l| at(&CIE_X, l)),
            y: DenseSpectrum::from_fn(|l| at(&CIE_Y, l)),
            z: DenseSpectrum::from_fn(|l| at(&CIE_Z, l)),
        }
    })
}

/// Monte Carlo estimate of XYZ = integral of cmf(lambda) L(lambda) for one path's sample,
/// the sensor response of pbrt-v4's default "cie1931" sensor (no 1/integral(Y) factor:
/// emitters carry the photometric normalisation instead, as in pbrt-v4).
#[cfg(test)]
pub fn sampled_to_xyz(l: SampledSpectrum, lambda: &SampledWavelengths) -> [f32; 3] {
    let c = cmf();
    let w = l.safe_div(lambda.pdf());
    [
        (c.x.eval_sampled(lambda) * w).average(),
        (c.y.eval_sampled(lambda) * w).average(),
        (c.z.eval_sampled(lambda) * w).average(),
    ]
}

/// The colour matching functions mapped to linear sRGB, r_bar g_bar b_bar = M (x_bar
/// y_bar z_bar), interleaved per nm, so a sample's RGB costs one lookup per wavelength.
struct RgbCmf {
    v: [glam::Vec4; CIE_SAMPLES],
}

fn rgb_cmf() -> &'static RgbCmf {
    static C: OnceLock<RgbCmf> = OnceLock::new();
    C.get_or_init(|| RgbCmf {
        v: std::array::from_fn(|i| {
            let rgb = xyz_to_linear_srgb([CIE_X[i], CIE_Y[i], CIE_Z[i]]);
            glam::Vec4::new(rgb[0], rgb[1], rgb[2], 0.0)
        }),
    })
}

/// Linear sRGB of one path sample, the same as `xyz_to_linear_srgb(sampled_to_xyz(..))`.
#[inline]
pub fn sampled_to_linear_srgb(l: SampledSpectrum, lambda: &SampledWavelengths) -> [f32; 3] {
    let t = &rgb_cmf().v;
    let w = l.safe_div(lambda.pdf());
    let last = (CIE_SAMPLES - 1) as f32;
    let mut acc = glam::Vec4::ZERO;
    for (i, &lam) in lambda.lambda().iter().enumerate() {
        let x = lam - CIE_LAMBDA_MIN;
        // Outside the table the weight is forced to zero, so no branch on the range.
        let wi = if (0.0..=last).contains(&x) { w[i] } else { 0.0 };
        // The last segment takes x = last itself (f = 1), as `DenseSpectrum` does.
        let x = x.clamp(0.0, last);
        // Through u32 (f32 to usize costs a dozen instructions) and capped, so the reads
        // need no bounds checks.
        let k = (x as u32 as usize).min(CIE_SAMPLES - 2);
        let f = x - k as f32;
        acc += (t[k] + (t[k + 1] - t[k]) * f) * wi;
    }
    let acc = acc * (1.0 / N_LAMBDA as f32);
    [acc.x, acc.y, acc.z]
}

/// Linear sRGB of unit spectral radiance at the single wavelength `lambda` (nm): the
/// colour matching functions mapped to sRGB, interpolated as `sampled_to_linear_srgb`
/// does; zero outside the table. A photon's contribution (one wavelength, its value
/// already divided by its wavelength density) is this times its value.
#[inline]
pub fn wavelength_to_linear_srgb(lambda: f32) -> [f32; 3] {
    let t = &rgb_cmf().v;
    let last = (CIE_SAMPLES - 1) as f32;
    let x = lambda - CIE_LAMBDA_MIN;
    if !(0.0..=last).contains(&x) {
        return [0.0; 3];
    }
    let k = (x as u32 as usize).min(CIE_SAMPLES - 2);
    let f = x - k as f32;
    let v = t[k] + (t[k + 1] - t[k]) * f;
    [v.x, v.y, v.z]
}

/// Integral of CIE Y times `s` over 360-830 nm at 1 nm (pbrt-v4 `SpectrumToPhotometric`
/// without the illuminant special case, which callers apply).
pub fn inner_product_y(s: impl Fn(f32) -> f32) -> f32 {
    (0..CIE_SAMPLES)
        .map(|i| CIE_Y[i] * s(CIE_LAMBDA_MIN + i as f32))
        .sum()
}

/// XYZ of a reflectance spectrum under D65, normalised so a perfect white has Y = 1:
/// the colour an albedo spectrum shows in sRGB.
pub fn spectrum_to_xyz_reflectance_d65(r: impl Fn(f32) -> f32) -> [f32; 3] {
    let d65 = super::named::std_illuminant_d65();
    let mut xyz = [0.0f64; 3];
    let mut norm = 0.0f64;
    for i in 0..CIE_SAMPLES {
        let l = CIE_LAMBDA_MIN + i as f32;
        let e = d65.eval(l) as f64;
        let v = r(l) as f64 * e;
        xyz[0] += CIE_X[i] as f64 * v;
        xyz[1] += CIE_Y[i] as f64 * v;
        xyz[2] += CIE_Z[i] as f64 * v;
        norm += CIE_Y[i] as f64 * e;
    }
    [
        (xyz[0] / norm) as f32,
        (xyz[1] / norm) as f32,
        (xyz[2] / norm) as f32,
    ]
}

/// XYZ of an emission spectrum: integral(cmf s) / CIE_Y_INTEGRAL, so a spectrum
/// normalised like pbrt's named illuminants has Y = 1.
pub fn spectrum_to_xyz(s: impl Fn(f32) -> f32) -> [f32; 3] {
    let mut xyz = [0.0f64; 3];
    for i in 0..CIE_SAMPLES {
        let v = s(CIE_LAMBDA_MIN + i as f32) as f64;
        xyz[0] += CIE_X[i] as f64 * v;
        xyz[1] += CIE_Y[i] as f64 * v;
        xyz[2] += CIE_Z[i] as f64 * v;
    }
    xyz.map(|v| (v / CIE_Y_INTEGRAL as f64) as f32)
}

/// sRGB transfer function (IEC 61966-2-1) from linear to encoded, clamped to [0, 1].
#[inline]
pub fn srgb_encode(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One wavelength's colour is the film's conversion of a sample whose four lanes
    /// all carry that wavelength with density 1.
    #[test]
    fn wavelength_colour_is_the_films_conversion() {
        for l in [360.0, 412.3, 555.0, 589.4, 700.9, 829.99, 830.0] {
            let lambda = SampledWavelengths::from_parts([l; 4], [1.0; 4]);
            let want = sampled_to_linear_srgb(SampledSpectrum::splat(2.5), &lambda);
            let got = wavelength_to_linear_srgb(l).map(|c| c * 2.5);
            for c in 0..3 {
                assert!(
                    (want[c] - got[c]).abs() <= 1e-6 * want[c].abs().max(1e-3),
                    "{l}"
                );
            }
        }
        assert_eq!(wavelength_to_linear_srgb(359.0), [0.0; 3]);
    }

    #[test]
    fn cie_y_integral() {
        let s: f64 = CIE_Y.iter().map(|&v| v as f64).sum();
        assert!((s / CIE_Y_INTEGRAL as f64 - 1.0).abs() < 1e-3, "{s}");
        assert!((inner_product_y(|_| 1.0) / 106.856_895 - 1.0).abs() < 1e-3);
    }

    #[test]
    fn d65_is_srgb_white() {
        let d65 = super::super::named::std_illuminant_d65();
        let rgb = xyz_to_linear_srgb(spectrum_to_xyz(|l| d65.eval(l)));
        for c in rgb {
            assert!((c - 1.0).abs() < 0.01, "{rgb:?}");
        }
    }

    #[test]
    fn rgb_table_matches_xyz_path() {
        let lambda = SampledWavelengths::sample_visible(0.37);
        let l = SampledSpectrum::new([0.3, 1.2, 0.0, 2.5]);
        let a = sampled_to_linear_srgb(l, &lambda);
        let b = xyz_to_linear_srgb(sampled_to_xyz(l, &lambda));
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() < 1e-4 * (1.0 + b[c].abs()),
                "{a:?} {b:?}"
            );
        }
    }

    /// At the table's two ends a sample reads exactly the end rows.
    #[test]
    fn rgb_table_ends_are_its_end_rows() {
        let t = &rgb_cmf().v;
        let max = super::super::data::cie::CIE_LAMBDA_MAX;
        for (l, row) in [(CIE_LAMBDA_MIN, t[0]), (max, t[CIE_SAMPLES - 1])] {
            let lambda = SampledWavelengths::from_parts([l; 4], [1.0; 4]);
            let rgb = sampled_to_linear_srgb(SampledSpectrum::ONE, &lambda);
            assert_eq!(rgb, [row.x, row.y, row.z], "{l} nm");
        }
    }

    #[test]
    fn srgb_xyz_matrices_are_inverses() {
        for rgb in [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.2, 0.5, 0.9]] {
            let back = xyz_to_linear_srgb(linear_srgb_to_xyz(rgb));
            for c in 0..3 {
                assert!((back[c] - rgb[c]).abs() < 1e-4, "{rgb:?} {back:?}");
            }
        }
    }

    #[test]
    fn srgb_curve_end_points() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.5) - 0.735_356_9).abs() < 1e-4);
    }
}
