//! The registry of named spectra: pbrt-v4's names (`stdillum-D65`, `metal-Au-eta`...,
//! from pbrt-v4 `src/pbrt/util/spectrum.cpp`, `Spectra::Init`), the CIE's lamp
//! illuminants (`stdillum-HP1`, `stdillum-LED-B1`..) and prism's lamps (`prism-lps`,
//! `prism-mercury`, `prism-red-green`).
//!
//! As in pbrt-v4, every illuminant (`stdillum-*`, and here the lamps too) is normalised
//! to luminance Y = 1, integral(Y s) = CIE_Y_INTEGRAL over 360-830 nm at 1 nm; the
//! optical constants (`metal-*`) are not scaled. Lights normalise their spectrum again
//! (to unit luminance before `scale`), so every named illuminant gives a light the same
//! luminance and differs only in colour.

use super::color::{inner_product_y, spectrum_to_xyz, xyz_to_linear_srgb};
use super::data::cie::CIE_Y_INTEGRAL;
use super::data::{daylight, illuminants, lamp_tables, lamps, metals};
use super::spectra::piecewise_linear;
use super::{DenseSpectrum, Spectrum};
use std::sync::{Arc, OnceLock};

/// Illuminant names: pbrt-v4's `stdillum-*`, the CIE's lamp illuminants under CIE-style
/// names (prism extensions: `stdillum-HP1`, `stdillum-LED-B1`..`B5`) and prism's lamps
/// (`prism-*`). `illuminant_tables` holds them in this order.
pub const ILLUMINANTS: [&str; 24] = [
    "stdillum-A",
    "stdillum-D50",
    "stdillum-D65",
    "stdillum-F1",
    "stdillum-F2",
    "stdillum-F3",
    "stdillum-F4",
    "stdillum-F5",
    "stdillum-F6",
    "stdillum-F7",
    "stdillum-F8",
    "stdillum-F9",
    "stdillum-F10",
    "stdillum-F11",
    "stdillum-F12",
    "stdillum-HP1",
    "stdillum-LED-B1",
    "stdillum-LED-B2",
    "stdillum-LED-B3",
    "stdillum-LED-B4",
    "stdillum-LED-B5",
    "prism-lps",
    "prism-mercury",
    "prism-red-green",
];

/// The optical constants' names (pbrt-v4's).
pub const METALS: [&str; 14] = [
    "metal-Ag-eta",
    "metal-Ag-k",
    "metal-Al-eta",
    "metal-Al-k",
    "metal-Au-eta",
    "metal-Au-k",
    "metal-Cu-eta",
    "metal-Cu-k",
    "metal-CuZn-eta",
    "metal-CuZn-k",
    "metal-MgO-eta",
    "metal-MgO-k",
    "metal-TiO2-eta",
    "metal-TiO2-k",
];

/// Names the registry knows besides the glasses (`dispersion::named_glass`), for error
/// messages and documentation.
pub fn names() -> impl Iterator<Item = &'static str> {
    ILLUMINANTS.into_iter().chain(METALS)
}

/// CIE D65 normalised as pbrt-v4's named illuminants: integral(Y * D65) = CIE_Y_INTEGRAL,
/// so that it has luminance Y = 1 through `spectrum_to_xyz`.
pub fn std_illuminant_d65() -> &'static DenseSpectrum {
    &illuminant_tables()[2]
}

/// Every illuminant of `ILLUMINANTS`, resampled to 1 nm and normalised to Y = 1, built
/// once.
fn illuminant_tables() -> &'static [Arc<DenseSpectrum>] {
    static T: OnceLock<Vec<Arc<DenseSpectrum>>> = OnceLock::new();
    T.get_or_init(|| {
        ILLUMINANTS
            .iter()
            .map(|n| Arc::new(unit_luminance(illuminant_table(n))))
            .collect()
    })
}

fn unit_luminance(d: DenseSpectrum) -> DenseSpectrum {
    let y = inner_product_y(|l| d.eval(l));
    d.scaled(CIE_Y_INTEGRAL / y)
}

/// (wavelength, value) pairs of a table sampled every 5 nm from `start`.
fn five_nm(start: f32, values: &[f32]) -> Vec<(f32, f32)> {
    (0..values.len())
        .map(|i| (start + 5.0 * i as f32, values[i]))
        .collect()
}

/// The unnormalised 1 nm table of an `ILLUMINANTS` name.
fn illuminant_table(name: &str) -> DenseSpectrum {
    let tabulated = |p: &[(f32, f32)]| DenseSpectrum::from_fn(|l| piecewise_linear(p, l));
    let lamp = |t: &[f32]| tabulated(&five_nm(lamp_tables::LAMP_LAMBDA_MIN, t));
    let lines = |lines: &[lamps::Line], fwhm: f64| {
        DenseSpectrum::from_fn(|l| lamps::gaussian_lines_in_bin(lines, fwhm, l as f64) as f32)
    };
    match name {
        // pbrt-v4 interpolates A's 5 nm table linearly; sample the formula the same way.
        "stdillum-A" => tabulated(
            &(0..=106)
                .map(|i| {
                    let l = 300.0 + 5.0 * i as f32;
                    (l, illuminants::cie_illuminant_a(l as f64) as f32)
                })
                .collect::<Vec<_>>(),
        ),
        "stdillum-D50" => {
            let w = daylight::daylight_weights(daylight::D50_CCT);
            DenseSpectrum::from_fn(|l| daylight::cie_daylight(w, l as f64) as f32)
        }
        "stdillum-D65" => tabulated(&illuminants::CIE_D65),
        "stdillum-HP1" => lamp(&lamp_tables::CIE_HP1),
        "stdillum-LED-B1" => lamp(&lamp_tables::CIE_LED_B1),
        "stdillum-LED-B2" => lamp(&lamp_tables::CIE_LED_B2),
        "stdillum-LED-B3" => lamp(&lamp_tables::CIE_LED_B3),
        "stdillum-LED-B4" => lamp(&lamp_tables::CIE_LED_B4),
        "stdillum-LED-B5" => lamp(&lamp_tables::CIE_LED_B5),
        "prism-lps" => lines(&lamps::SODIUM_D, lamps::LPS_LINE_FWHM_NM),
        "prism-mercury" => lamp(&lamp_tables::NIST_MERCURY),
        "prism-red-green" => lines(&red_green_lines(), lamps::RED_GREEN_FWHM_NM),
        f => {
            let i: usize = f["stdillum-F".len()..].parse().expect("an F illuminant");
            tabulated(&five_nm(
                illuminants::F_LAMBDA_MIN,
                &illuminants::CIE_F[i - 1],
            ))
        }
    }
}

/// The lines of `prism-red-green`: `lamps::RED_GREEN_NM` with the power ratio whose linear
/// sRGB at luminance 1 comes closest (least squares) to `prism-lps`'s. Two lines mix to
/// the chord between their points of the spectral locus, which passes within 1e-3 of
/// sodium's 589 nm point (the locus is nearly straight from 550 to 630 nm), so the two
/// lamps look alike and light coloured objects differently (`tests/metamer.rs`).
pub fn red_green_lines() -> [lamps::Line; 2] {
    let fwhm = lamps::RED_GREEN_FWHM_NM;
    // Linear sRGB per unit luminance, and luminance per unit power, of one line.
    let unit = |lines: &[lamps::Line], w: f64| {
        let d = DenseSpectrum::from_fn(|l| lamps::gaussian_lines_in_bin(lines, w, l as f64) as f32);
        let xyz = spectrum_to_xyz(|l| d.eval(l));
        let rgb = xyz_to_linear_srgb(xyz).map(|c| (c / xyz[1]) as f64);
        (rgb, xyz[1] as f64)
    };
    let line = |nm: f64| lamps::Line {
        lambda: nm,
        power: 1.0,
    };
    let (g, yg) = unit(&[line(lamps::RED_GREEN_NM[0])], fwhm);
    let (r, yr) = unit(&[line(lamps::RED_GREEN_NM[1])], fwhm);
    let (s, _) = unit(&lamps::SODIUM_D, lamps::LPS_LINE_FWHM_NM);
    // Minimise |t g + (1 - t) r - s|^2 over the green line's share t of the luminance.
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let t = dot(sub(s, r), sub(g, r)) / dot(sub(g, r), sub(g, r));
    [
        lamps::Line {
            lambda: lamps::RED_GREEN_NM[0],
            power: t / yg,
        },
        lamps::Line {
            lambda: lamps::RED_GREEN_NM[1],
            power: (1.0 - t) / yr,
        },
    ]
}

/// The spectrum registered under `name`, or `None`.
pub fn named_spectrum(name: &str) -> Option<Spectrum> {
    if let Some(i) = ILLUMINANTS.iter().position(|n| *n == name) {
        return Some(Spectrum::Dense(illuminant_tables()[i].clone(), 1.0));
    }
    let pairs = |p: &[(f32, f32)]| Spectrum::from_pairs(p);
    let column = |t: &[(f32, f32, f32)], k: bool| {
        let p: Vec<(f32, f32)> = t.iter().map(|r| (r.0, if k { r.2 } else { r.1 })).collect();
        Spectrum::from_pairs(&p)
    };
    Some(match name {
        "metal-Ag-eta" => pairs(&metals::AG_ETA),
        "metal-Ag-k" => pairs(&metals::AG_K),
        "metal-Al-eta" => pairs(&metals::AL_ETA),
        "metal-Al-k" => pairs(&metals::AL_K),
        "metal-Au-eta" => pairs(&metals::AU_ETA),
        "metal-Au-k" => pairs(&metals::AU_K),
        "metal-Cu-eta" => pairs(&metals::CU_ETA),
        "metal-Cu-k" => pairs(&metals::CU_K),
        "metal-CuZn-eta" => column(&metals::CUZN, false),
        "metal-CuZn-k" => column(&metals::CUZN, true),
        "metal-MgO-eta" => column(&metals::MGO, false),
        "metal-MgO-k" => column(&metals::MGO, true),
        "metal-TiO2-eta" => column(&metals::TIO2, false),
        "metal-TiO2-k" => column(&metals::TIO2, true),
        _ => return super::dispersion::named_glass(name),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::color::spectrum_to_xyz;

    fn chromaticity(name: &str) -> (f32, f32) {
        let s = named_spectrum(name).unwrap();
        let [x, y, z] = spectrum_to_xyz(|l| s.eval(l));
        (x / (x + y + z), y / (x + y + z))
    }

    #[test]
    fn every_name_resolves() {
        for n in names() {
            let s = named_spectrum(n).unwrap_or_else(|| panic!("{n}"));
            // MgO and TiO2 do not absorb at 550 nm (k = 0); everything else is positive.
            let at = match n {
                "prism-lps" => 589.0,
                "prism-red-green" => 555.0,
                _ => 550.0,
            };
            let v = s.eval(at);
            let zero_k = ["metal-MgO-k", "metal-TiO2-k"].contains(&n);
            assert!(if zero_k { v == 0.0 } else { v > 0.0 }, "{n}: {v}");
        }
        assert!(named_spectrum("nope").is_none());
        assert!(named_spectrum("stdillum-F13").is_none());
    }

    #[test]
    fn gold_is_reddish() {
        // Gold's k is larger at long wavelengths (it reflects red and yellow).
        let k = named_spectrum("metal-Au-k").unwrap();
        assert!(k.eval(650.0) > k.eval(450.0));
    }

    #[test]
    fn illuminants_have_unit_luminance() {
        for n in ILLUMINANTS {
            let s = named_spectrum(n).unwrap();
            let y = spectrum_to_xyz(|l| s.eval(l))[1];
            assert!((y - 1.0).abs() < 1e-4, "{n}: Y = {y}");
        }
    }

    #[test]
    fn illuminant_chromaticities_match_cie() {
        // CIE 1931 2-degree chromaticities published with the tables (CIE 015:2004
        // Table T.8 / CIE 015:2018 Table 11 for F1-F12; A, D50, D65 from CIE 015).
        let published = [
            ("stdillum-A", 0.44757, 0.40745),
            ("stdillum-D50", 0.34567, 0.35850),
            ("stdillum-D65", 0.31271, 0.32902),
            ("stdillum-F1", 0.31310, 0.33727),
            ("stdillum-F2", 0.37208, 0.37529),
            ("stdillum-F3", 0.40910, 0.39430),
            ("stdillum-F4", 0.44018, 0.40329),
            ("stdillum-F5", 0.31379, 0.34531),
            ("stdillum-F6", 0.37790, 0.38835),
            ("stdillum-F7", 0.31292, 0.32933),
            ("stdillum-F8", 0.34588, 0.35875),
            ("stdillum-F9", 0.37417, 0.37281),
            ("stdillum-F10", 0.34609, 0.35986),
            ("stdillum-F11", 0.38052, 0.37713),
            ("stdillum-F12", 0.43695, 0.40441),
        ];
        for (n, px, py) in published {
            let (x, y) = chromaticity(n);
            assert!(
                (x - px).abs() < 1e-3 && (y - py).abs() < 1e-3,
                "{n}: ({x}, {y}) vs ({px}, {py})"
            );
        }
    }

    #[test]
    fn lamp_chromaticities_match_their_sources() {
        // CIE 015:2018's x, y for HP1 and LED-B1..B5 (four decimals, as carried by
        // colour-science's `chromaticity_coordinates.py`) and colour-science's value for
        // NIST's mercury lamp. The CIE sums the 5 nm tables against 5 nm colour-matching
        // functions; prism integrates their linear interpolant at 1 nm, which moves these
        // by at most 3.1e-4 (measured: HP1 2.2e-4, LED-B5 2.5e-4, mercury 3.1e-4), so the
        // tolerance is 1e-3 (the published values' rounding is 5e-5).
        let published = [
            ("stdillum-HP1", 0.5330, 0.4150),
            ("stdillum-LED-B1", 0.4560, 0.4078),
            ("stdillum-LED-B2", 0.4357, 0.4012),
            ("stdillum-LED-B3", 0.3756, 0.3723),
            ("stdillum-LED-B4", 0.3422, 0.3502),
            ("stdillum-LED-B5", 0.3118, 0.3236),
            ("prism-mercury", 0.392018, 0.383777),
        ];
        for (n, px, py) in published {
            let (x, y) = chromaticity(n);
            assert!(
                (x - px).abs() < 1e-3 && (y - py).abs() < 1e-3,
                "{n}: ({x}, {y}) vs ({px}, {py})"
            );
        }
    }

    #[test]
    fn brass_is_yellow() {
        // Normal-incidence reflectance ((n-1)^2 + k^2) / ((n+1)^2 + k^2) of pbrt-v4's
        // CuZn: about 0.43 at 450 nm and 0.89 at 650 nm (spot values 1.094/1.829 and
        // 0.444/3.695 of its table).
        let r = |l: f32| {
            let n = named_spectrum("metal-CuZn-eta").unwrap().eval(l);
            let k = named_spectrum("metal-CuZn-k").unwrap().eval(l);
            ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k)
        };
        assert!((named_spectrum("metal-CuZn-eta").unwrap().eval(450.0) - 1.094).abs() < 1e-5);
        assert!((named_spectrum("metal-CuZn-k").unwrap().eval(655.0) - 3.7365).abs() < 1e-4);
        assert!((r(450.0) - 0.434).abs() < 2e-3 && (r(650.0) - 0.887).abs() < 2e-3);
    }

    #[test]
    fn red_green_lamp_is_two_lines() {
        // All its power lies within 2 nm of 555 and 620 nm, and both lines carry some.
        let s = named_spectrum("prism-red-green").unwrap();
        let total: f32 = (360..=830).map(|l| s.eval(l as f32)).sum();
        let near = |c: i32| (c - 2..=c + 2).map(|l| s.eval(l as f32)).sum::<f32>();
        assert!((near(555) + near(620)) / total > 0.999);
        assert!(near(555) > 0.1 * total && near(620) > 0.1 * total);
    }

    #[test]
    fn low_pressure_sodium_is_near_monochromatic_589() {
        // A real LPS lamp sits on the spectral locus at the D lines, about (0.575, 0.424).
        let (x, y) = chromaticity("prism-lps");
        assert!(
            (x - 0.575).abs() < 0.01 && (y - 0.424).abs() < 0.01,
            "({x}, {y})"
        );
        // Power (the 1 nm table's sum, which integrates its linear interpolant) lies
        // within 1 nm of the doublet.
        let s = named_spectrum("prism-lps").unwrap();
        let total: f32 = (360..=830).map(|l| s.eval(l as f32)).sum();
        let near: f32 = (588..=591).map(|l| s.eval(l as f32)).sum();
        assert!(near / total > 0.999, "{}", near / total);
        // D2 (588.995 nm) is twice D1 (589.592 nm): the 589 nm bin outweighs 590 nm.
        assert!(s.eval(589.0) > s.eval(590.0) && s.eval(590.0) > 0.0);
    }

    #[test]
    fn metal_columns_are_separate() {
        let eta = named_spectrum("metal-TiO2-eta").unwrap();
        let k = named_spectrum("metal-TiO2-k").unwrap();
        assert!((eta.eval(500.0) - 3.03).abs() < 0.01);
        assert_eq!(k.eval(600.0), 0.0);
        // 360 nm lies just past the 359.988 nm sample (k = 0.251), before 388.044 (k = 0).
        assert!((k.eval(360.0) - 0.251).abs() < 1e-3, "{}", k.eval(360.0));
    }
}
