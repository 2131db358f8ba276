//! CIE daylight illuminants (D series) from the daylight basis: S(l) = S0(l) + M1 S1(l) +
//! M2 S2(l), with M1 and M2 from the chromaticity of the correlated colour temperature
//! (CIE 015:2018 "Colorimetry, 4th Edition", doi:10.25039/TR.015.2018, the daylight
//! illuminants; the same procedure as CIE 015:2004 and ISO/CIE 11664-2).
//!
//! S0, S1, S2: the CIE's basis table, 300-830 nm at 10 nm; the CIE obtains 5 nm values by
//! linear interpolation, which `cie_daylight` does at any wavelength. Transcribed via
//! colour-science's `colour/colorimetry/datasets/illuminants/d_illuminants_s_sds.py`
//! (commit 60679360c3990bc549b5f947bfeb621383e18b5e, after Wyszecki and Stiles 2000,
//! "Color Science", pp. 145-146); pbrt-v4 (`spectrum.cpp`, `CIE_S0`/`CIE_S1`/`CIE_S2`,
//! commit 47dfd935914d8e936c350e55ce33c2ce7c5ebbf9) has the same values.
//!
//! Why prism computes D50 instead of taking pbrt-v4's `CIE_Illum_D5000` table: that table
//! equals S0 + M1 max(S1, 0) + M2 max(S2, 0) with M1 = -1.040, M2 = 0.367 (every sample
//! checked, e.g. 600 nm: 90.5 + 0.367 * 3.2 = 91.6744), i.e. the basis' negative values
//! were clamped to zero when it was generated. Its chromaticity is (0.3368, 0.3580)
//! instead of D50's (0.34567, 0.35850).
#![allow(clippy::excessive_precision)]

/// First wavelength (nm) of the basis tables; samples are 10 nm apart.
pub const S_LAMBDA_MIN: f64 = 300.0;

/// S0, the mean daylight spectrum, 300..=830 nm at 10 nm.
#[rustfmt::skip]
pub static S0: [f64; 54] = [
    0.04, 6.00, 29.60, 55.30, 57.30, 61.80, 61.50, 68.80, 63.40, 65.80,
    94.80, 104.80, 105.90, 96.80, 113.90, 125.60, 125.50, 121.30, 121.30, 113.50,
    113.10, 110.80, 106.50, 108.80, 105.30, 104.40, 100.00, 96.00, 95.10, 89.10,
    90.50, 90.30, 88.40, 84.00, 85.10, 81.90, 82.60, 84.90, 81.30, 71.90,
    74.30, 76.40, 63.30, 71.70, 77.00, 65.20, 47.70, 68.60, 65.00, 66.00,
    61.00, 53.30, 58.90, 61.90,
];

/// S1, the first characteristic vector (yellow-blue), 300..=830 nm at 10 nm.
#[rustfmt::skip]
pub static S1: [f64; 54] = [
    0.02, 4.50, 22.40, 42.00, 40.60, 41.60, 38.00, 42.40, 38.50, 35.00,
    43.40, 46.30, 43.90, 37.10, 36.70, 35.90, 32.60, 27.90, 24.30, 20.10,
    16.20, 13.20, 8.60, 6.10, 4.20, 1.90, 0.00, -1.60, -3.50, -3.50,
    -5.80, -7.20, -8.60, -9.50, -10.90, -10.70, -12.00, -14.00, -13.60, -12.00,
    -13.30, -12.90, -10.60, -11.60, -12.20, -10.20, -7.80, -11.20, -10.40, -10.60,
    -9.70, -8.30, -9.30, -9.80,
];

/// S2, the second characteristic vector (pink-green), 300..=830 nm at 10 nm.
#[rustfmt::skip]
pub static S2: [f64; 54] = [
    0.00, 2.00, 4.00, 8.50, 7.80, 6.70, 5.30, 6.10, 3.00, 1.20,
    -1.10, -0.50, -0.70, -1.20, -2.60, -2.90, -2.80, -2.60, -2.60, -1.80,
    -1.50, -1.30, -1.20, -1.00, -0.50, -0.30, 0.00, 0.20, 0.50, 2.10,
    3.20, 4.10, 4.70, 5.10, 6.70, 7.30, 8.60, 9.80, 10.20, 8.30,
    9.60, 8.50, 7.00, 7.60, 8.00, 6.70, 5.20, 7.40, 6.80, 7.00,
    6.40, 5.50, 6.10, 6.50,
];

/// The daylight chromaticity (x_D, y_D) of correlated colour temperature `t` (4000 K to
/// 25000 K), the CIE 015 polynomials.
pub fn daylight_chromaticity(t: f64) -> (f64, f64) {
    let x = if t <= 7000.0 {
        -4.6070e9 / t.powi(3) + 2.9678e6 / t.powi(2) + 0.09911e3 / t + 0.244063
    } else {
        -2.0064e9 / t.powi(3) + 1.9018e6 / t.powi(2) + 0.24748e3 / t + 0.237040
    };
    (x, -3.0 * x * x + 2.870 * x - 0.275)
}

/// The basis weights (M1, M2) for daylight of correlated colour temperature `t`, rounded
/// to three decimals as the CIE did for its tabulated D illuminants (CIE 015:2004), which
/// reproduces the CIE's D50 table to its last digit (`d50_matches_the_cie_table`).
pub fn daylight_weights(t: f64) -> (f64, f64) {
    let (x, y) = daylight_chromaticity(t);
    let m = 0.0241 + 0.2562 * x - 0.7341 * y;
    let m1 = (-1.3515 - 1.7703 * x + 5.9114 * y) / m;
    let m2 = (0.0300 - 31.4424 * x + 30.0717 * y) / m;
    let round3 = |v: f64| (v * 1000.0).round() / 1000.0;
    (round3(m1), round3(m2))
}

/// The CIE daylight illuminant with basis weights (M1, M2) at `lambda_nm` (linear between
/// the 10 nm samples, zero outside 300-830 nm), 100 at 560 nm.
pub fn cie_daylight(weights: (f64, f64), lambda_nm: f64) -> f64 {
    let x = (lambda_nm - S_LAMBDA_MIN) / 10.0;
    if !(0.0..=(S0.len() - 1) as f64).contains(&x) {
        return 0.0;
    }
    let i = (x as usize).min(S0.len() - 2);
    let t = x - i as f64;
    let at = |k: usize| S0[k] + weights.0 * S1[k] + weights.1 * S2[k];
    at(i) * (1.0 - t) + at(i + 1) * t
}

/// The nominal colour temperature of D50, corrected from c2 = 1.4380e-2 m K to the
/// current 1.4388e-2 m K as CIE 015 does: 5002.78 K, "5003 K".
pub const D50_CCT: f64 = 5000.0 * 1.4388 / 1.4380;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d50_matches_the_cie_table() {
        // D50 as tabulated by the CIE (CIE 015:2004 tables, three decimals; as carried
        // by colour-science's `sds.py`): 300, 400, 450, 600, 700 and 780 nm.
        let w = daylight_weights(D50_CCT);
        assert_eq!(w, (-1.039, 0.363));
        for (l, v) in [
            (300.0, 0.019),
            (400.0, 49.308),
            (455.0, 88.930),
            (600.0, 97.688),
            (700.0, 91.604),
            (780.0, 78.274),
        ] {
            let d = cie_daylight(w, l);
            assert!((d - v).abs() < 1e-3, "D50({l}) = {d}, CIE {v}");
        }
        assert_eq!(cie_daylight(w, 560.0), 100.0);
        assert_eq!(cie_daylight(w, 299.0), 0.0);
    }

    #[test]
    fn d50_chromaticity_from_the_formula() {
        // The CIE's D50 chromaticity is (0.34567, 0.35850) (from its table); the
        // polynomial gives it to 1e-4.
        let (x, y) = daylight_chromaticity(D50_CCT);
        assert!(
            (x - 0.34567).abs() < 2e-4 && (y - 0.35850).abs() < 2e-4,
            "({x}, {y})"
        );
    }
}
