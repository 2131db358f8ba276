//! Measured spectral data tables: CIE colour-matching functions, CIE
//! illuminants and metal optical constants. Each submodule's header names its
//! primary source and how the values were transcribed.

pub mod cie;
pub mod daylight;
pub mod illuminants;
pub mod lamp_tables;
pub mod lamps;
pub mod metals;

#[cfg(test)]
#[allow(clippy::excessive_precision, clippy::type_complexity)]
mod tests {
    use super::cie::*;
    use super::illuminants::*;
    use super::metals::*;

    fn assert_strictly_increasing(name: &str, table: &[(f32, f32)]) {
        for w in table.windows(2) {
            assert!(w[0].0 < w[1].0, "{name}: {} !< {}", w[0].0, w[1].0);
        }
    }

    #[test]
    fn cie_layout() {
        assert_eq!(CIE_X.len(), CIE_SAMPLES);
        assert_eq!(CIE_Y.len(), CIE_SAMPLES);
        assert_eq!(CIE_Z.len(), CIE_SAMPLES);
        // 1 nm spacing covering CIE_LAMBDA_MIN..=CIE_LAMBDA_MAX; the implied
        // wavelengths 360 + i therefore strictly increase.
        assert_eq!(CIE_LAMBDA_MAX - CIE_LAMBDA_MIN + 1.0, CIE_SAMPLES as f32);
    }

    #[test]
    fn cie_y_integral() {
        // Plain sum at 1 nm spacing (what pbrt's CIE_Y_integral is).
        let sum: f64 = CIE_Y.iter().map(|&v| v as f64).sum();
        let rel = (sum - CIE_Y_INTEGRAL as f64).abs() / CIE_Y_INTEGRAL as f64;
        assert!(rel < 1e-4, "sum {sum} vs {CIE_Y_INTEGRAL} (rel {rel})");
        let sum32: f32 = CIE_Y.iter().sum();
        assert!(((sum32 - CIE_Y_INTEGRAL) / CIE_Y_INTEGRAL).abs() < 1e-4);
    }

    #[test]
    fn cie_y_peak() {
        let (i, &peak) = CIE_Y
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.partial_cmp(b.1).unwrap())
            .unwrap();
        assert_eq!(CIE_LAMBDA_MIN + i as f32, 555.0);
        assert!((peak - 1.0).abs() < 1e-3);
    }

    #[test]
    fn cie_spot_values() {
        // Spot checks against the source tables.
        assert_eq!(CIE_X[0], 0.0001299000);
        assert_eq!(CIE_X[CIE_SAMPLES - 1], 0.000001251141);
        assert_eq!(CIE_Y[0], 0.000003917000);
        assert_eq!(CIE_Y[CIE_SAMPLES - 1], 0.0000004518100);
        assert_eq!(CIE_Z[0], 0.0006061000);
        assert_eq!(CIE_Z[289], 0.000001333333); // 649 nm
        assert!(CIE_Z[290..].iter().all(|&v| v == 0.0)); // 650..=830 nm
    }

    #[test]
    fn d65() {
        assert_eq!(CIE_D65.len(), 107);
        assert_strictly_increasing("CIE_D65", &CIE_D65);
        assert_eq!(CIE_D65[0].0, 300.0);
        assert_eq!(CIE_D65[CIE_D65.len() - 1].0, 830.0);
        for w in CIE_D65.windows(2) {
            assert_eq!(w[1].0 - w[0].0, 5.0);
        }
        // Normalised to 100 at 560 nm.
        let at560 = CIE_D65.iter().find(|p| p.0 == 560.0).unwrap();
        assert_eq!(at560.1, 100.0);
    }

    #[test]
    fn a_and_f_series() {
        // Illuminant A's formula against the CIE table (as printed in pbrt-v4's
        // CIE_Illum_A): 300, 500, 560, 780 nm.
        for (l, v) in [
            (300.0, 0.930483),
            (500.0, 59.8611),
            (560.0, 100.0),
            (780.0, 241.675),
        ] {
            let a = cie_illuminant_a(l);
            assert!((a - v).abs() < 1e-4 * v.max(1.0), "A({l}) = {a}, table {v}");
        }
        // F tables: F1 at 380 nm, F4's 435 nm mercury line, F11's 545 nm peak, F12 at 780.
        let at = |f: usize, l: f32| CIE_F[f - 1][((l - F_LAMBDA_MIN) / 5.0) as usize];
        assert_eq!(at(1, 380.0), 1.87);
        assert_eq!(at(4, 435.0), 30.28);
        assert_eq!(at(11, 545.0), 72.84);
        assert_eq!(at(10, 610.0), 44.12);
        assert_eq!(at(12, 780.0), 0.05);
        assert_eq!(at(2, 525.0), 7.47);
    }

    #[test]
    fn metals() {
        let pairs: [(&str, &[(f32, f32)], &[(f32, f32)]); 4] = [
            ("Ag", &AG_ETA, &AG_K),
            ("Al", &AL_ETA, &AL_K),
            ("Au", &AU_ETA, &AU_K),
            ("Cu", &CU_ETA, &CU_K),
        ];
        for (name, eta, k) in pairs {
            // Source arrays in pbrt-v4 spectrum.cpp hold 56 (lambda, value) pairs each.
            assert_eq!(eta.len(), 56, "{name} eta");
            assert_eq!(k.len(), 56, "{name} k");
            assert_strictly_increasing(name, eta);
            assert_strictly_increasing(name, k);
            for (e, kk) in eta.iter().zip(k.iter()) {
                assert_eq!(e.0, kk.0, "{name}: eta/k wavelength grids differ");
            }
            assert!(eta.iter().chain(k.iter()).all(|p| p.1 > 0.0), "{name}");
        }
        assert_eq!(CU_K[0], (298.757050, 1.662125));
        // pbrt-v4's MgO_eta / TiO2_eta, TiO2_k spot values.
        assert_eq!(MGO.len(), 30);
        assert_eq!(TIO2.len(), 34);
        assert_eq!(MGO[22], (589.258972, 1.737370, 0.0));
        assert_eq!(TIO2[0], (305.972015, 3.84, 1.95));
        assert_eq!(TIO2[7], (412.031006, 3.24, 0.022));
        for t in [&MGO[..], &TIO2[..]] {
            for w in t.windows(2) {
                assert!(w[0].0 < w[1].0);
            }
        }
        assert_eq!(AU_ETA[55], (885.601257, 0.210000));
    }
}
