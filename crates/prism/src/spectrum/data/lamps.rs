//! Emission-line lamps for prism's own named spectra (`prism-lps`, `prism-red-green`), as
//! line lists with a line profile, and the bin integration that puts a line narrower than
//! 1 nm into the 1 nm `DenseSpectrum` table without losing its power.
//!
//! Low-pressure sodium: the sodium D doublet, D2 (3p ²P₃/₂ → 3s) at 588.995 nm and D1
//! (3p ²P₁/₂ → 3s) at 589.592 nm, air wavelengths from the NIST Atomic Spectra Database
//! (Na I). In an optically thin discharge the two lines are in the ratio of their upper
//! levels' statistical weights, 2J+1 = 4 : 2, i.e. their oscillator strengths
//! (f = 0.641 and 0.320, NIST ASD), so D2 : D1 = 2 : 1. A real LPS lamp is not optically
//! thin: resonance self-absorption and pressure broadening widen each line to a few
//! tenths of a nm and flatten the ratio towards 1 : 1. prism models each line as a
//! Gaussian of 0.5 nm FWHM, an effective width for those broadened lines; the width only
//! decides how the power spreads over the two or three 1 nm bins it falls in (the film's
//! colour-matching functions barely change over 1 nm), so the colour is that of a
//! monochromatic 589 nm source whichever width in 0.1-1 nm is chosen. The weak Na lines
//! (568.3/568.8 nm, 615.4/616.1 nm, the 819 nm infrared doublet) carry a few percent of a
//! real lamp's visible power; no tabulated strengths were at hand, so they are left out.

/// One emission line: air wavelength in nm and relative power (area under its profile).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Air wavelength, nm.
    pub lambda: f64,
    /// Relative radiant power of the line.
    pub power: f64,
}

/// The sodium D doublet (D2, D1) of a low-pressure sodium lamp, 2 : 1 (see the module).
pub static SODIUM_D: [Line; 2] = [
    Line {
        lambda: 588.995,
        power: 2.0,
    },
    Line {
        lambda: 589.592,
        power: 1.0,
    },
];

/// Full width at half maximum (nm) of each line of `SODIUM_D` (see the module).
pub const LPS_LINE_FWHM_NM: f64 = 0.5;

/// The two lines of prism's red+green lamp `prism-red-green` (nm): a green line and a red
/// line whose mixture matches low-pressure sodium's colour (`named::red_green_lines`
/// solves their power ratio). Any pair of narrow lines whose chord of the spectral locus
/// passes near 589 nm would do; 555 and 620 nm keep the sRGB mismatch at 6.8e-4 of the
/// colour's norm with one line clearly green-yellow and the other clearly red (550/630 nm
/// would miss by 1.3e-3).
pub const RED_GREEN_NM: [f64; 2] = [555.0, 620.0];

/// Full width at half maximum (nm) of each line of `RED_GREEN_NM`: narrow-band emitters
/// (filtered discharge lines or lasers would be narrower; the colour does not change).
pub const RED_GREEN_FWHM_NM: f64 = 1.0;

/// The power of Gaussian lines of the given FWHM that falls in the 1 nm bin centred on
/// `lambda_nm`: the value a 1 nm table holds there so that its sum keeps each line's
/// power, however narrow the line.
pub fn gaussian_lines_in_bin(lines: &[Line], fwhm_nm: f64, lambda_nm: f64) -> f64 {
    let sigma = fwhm_nm / (8.0 * std::f64::consts::LN_2).sqrt();
    let cdf = |x: f64, mu: f64| 0.5 * (1.0 + erf((x - mu) / (sigma * std::f64::consts::SQRT_2)));
    lines
        .iter()
        .map(|l| l.power * (cdf(lambda_nm + 0.5, l.lambda) - cdf(lambda_nm - 0.5, l.lambda)))
        .sum()
}

/// The error function, Abramowitz and Stegun 7.1.26 (absolute error below 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let y = 1.0 - poly * (-x * x).exp();
    if x < 0.0 {
        -y
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_reference_values() {
        // erf(0.5) = 0.5204998778, erf(1) = 0.8427007929, erf(2) = 0.9953222650.
        assert!((erf(0.5) - 0.520_499_877_8).abs() < 2e-7);
        assert!((erf(1.0) - 0.842_700_792_9).abs() < 2e-7);
        assert!((erf(-2.0) + 0.995_322_265_0).abs() < 2e-7);
        assert!(erf(0.0).abs() < 1e-8);
    }

    #[test]
    fn bins_keep_a_narrow_line_power() {
        // A 0.05 nm line between two sample wavelengths would be missed by point
        // sampling; the bins hold all of it.
        let lines = [Line {
            lambda: 600.3,
            power: 3.0,
        }];
        let total: f64 = (590..610)
            .map(|l| gaussian_lines_in_bin(&lines, 0.05, l as f64))
            .sum();
        assert!((total - 3.0).abs() < 1e-6, "{total}");
        assert!(gaussian_lines_in_bin(&lines, 0.05, 600.0) > 2.99);
    }
}
