//! Same RGB, different spectra: low-pressure sodium (`prism-lps`, the Na D doublet at
//! 589 nm) and prism's red+green lamp (`prism-red-green`, narrow lines at 555 and 620 nm)
//! have the same colour, yet light coloured objects differently.
//!
//! The scene: five diffuse patches side by side, each with a band reflectance, under a
//! uniform infinite light of one lamp (unit luminance, as every light normalises its
//! spectrum), seen by an orthographic camera that the patches fill. A patch facing the
//! sky reflects radiance rho(lambda) L(lambda) exactly, so every patch's expected colour
//! is `spectrum_to_xyz(rho L)`; the renders are checked against it and against each
//! other.
//!
//! The lamps are metamers of each other, the objects are not: a grey patch matches under
//! both, a green patch (520-560 nm) is black under sodium and lit by the 555 nm line, an
//! amber patch (580-600 nm) is lit only by sodium and a red one (610-700 nm) only by the
//! 620 nm line. The issue's example, "an object that reflects only short wavelengths is
//! black under sodium and not under red+green", does not hold with any red+green pair
//! that matches sodium: both lamps emit nothing below 550 nm, so a 400-500 nm reflector
//! is black under both (asserted below: exactly zero in both renders).
//!
//! Tolerances: the film uses a box filter of radius 0.5 and the independent sampler, so
//! pixels are independent means of `SPP` samples. A patch's mean over its N pixels has
//! standard error s / sqrt(N), s the pixels' spread (measured, fixed seed). N = 224 and
//! each pixel averages 256 samples, so the mean is close to normal (CLT) even though a
//! line spectrum makes single samples heavy-tailed (a wavelength lands on a line in
//! about one path in 25); "agrees" is within 4 combined standard errors (a false failure
//! about once in 16000), "differs" is more than 10.

use crate::common::FILE;
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions};
use prism::spectrum::color::{luminance, spectrum_to_xyz, xyz_to_linear_srgb};
use prism::spectrum::named::named_spectrum;
use prism::spectrum::Spectrum;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Pixels per patch side, and samples per pixel.
const N: u32 = 16;
const SPP: u32 = 256;

/// The patches' reflectances as (wavelength nm, value) pairs, left to right.
const PATCHES: [(&str, &[(f32, f32)]); 5] = [
    ("grey", &[(360.0, 0.5), (830.0, 0.5)]),
    (
        "blue 400-500 nm",
        &[
            (360.0, 0.0),
            (399.0, 0.0),
            (400.0, 0.8),
            (500.0, 0.8),
            (501.0, 0.0),
            (830.0, 0.0),
        ],
    ),
    (
        "green 520-560 nm",
        &[
            (360.0, 0.0),
            (519.0, 0.0),
            (520.0, 0.8),
            (560.0, 0.8),
            (561.0, 0.0),
            (830.0, 0.0),
        ],
    ),
    (
        "amber 580-600 nm",
        &[
            (360.0, 0.0),
            (579.0, 0.0),
            (580.0, 0.8),
            (600.0, 0.8),
            (601.0, 0.0),
            (830.0, 0.0),
        ],
    ),
    (
        "red 610-700 nm",
        &[
            (360.0, 0.0),
            (609.0, 0.0),
            (610.0, 0.8),
            (700.0, 0.8),
            (701.0, 0.0),
            (830.0, 0.0),
        ],
    ),
];

fn pairs(p: &[(f32, f32)]) -> String {
    p.iter().map(|(l, v)| format!("{l} {v} ")).collect()
}

fn scene(lamp: &str) -> String {
    let n = PATCHES.len() as u32;
    let mut s = format!(
        r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "orthographic" "float screenwindow" [ -{h} {h} -0.5 0.5 ]
Film "rgb" "integer xresolution" {w} "integer yresolution" {N}
PixelFilter "box"
Sampler "independent" "integer pixelsamples" {SPP}
Integrator "path" "integer maxdepth" 1
WorldBegin
LightSource "infinite" "spectrum L" "{lamp}"
"#,
        h = n as f32 / 2.0,
        w = n * N,
    );
    for (i, (_, rho)) in PATCHES.iter().enumerate() {
        // Patch i spans x in [x0, x0 + 1] at z = 1, facing the camera, whose +x (pbrt's
        // LookAt: up x direction) is the image's right.
        let x0 = i as f32 - n as f32 / 2.0;
        s += &format!(
            "AttributeBegin\nMaterial \"diffuse\" \"spectrum reflectance\" [ {} ]\n\
             Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ] \
             \"point3 P\" [ {x0} -0.5 1  {x1} -0.5 1  {x1} 0.5 1  {x0} 0.5 1 ]\nAttributeEnd\n",
            pairs(rho),
            x1 = x0 + 1.0,
        );
    }
    s
}

/// Per patch: mean linear sRGB, mean luminance and their standard errors.
struct Patch {
    rgb: [f64; 3],
    rgb_se: [f64; 3],
    y: f64,
    y_se: f64,
}

fn render_patches(lamp: &str) -> Vec<Patch> {
    let src = scene(lamp);
    let scene = load_str(&src, FILE, Path::new("."), LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene loads: {e}\n{src}"))
        .scene;
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: 11,
        time_limit: None,
    };
    let (film, stats) = render(&scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0);
    let px = film.to_rgb(1.0);
    let w = film.width as usize;
    let mean_se = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (m, (var / v.len() as f64).sqrt())
    };
    (0..PATCHES.len())
        .map(|i| {
            // The patch's columns, leaving out one at each edge.
            let sel: Vec<[f32; 3]> = (0..N as usize)
                .flat_map(|row| {
                    let c0 = i * N as usize + 1;
                    let c1 = (i + 1) * N as usize - 1;
                    (c0..c1).map(move |c| row * w + c)
                })
                .map(|k| px[k])
                .collect();
            let chan = |c: usize| mean_se(&sel.iter().map(|p| p[c] as f64).collect::<Vec<_>>());
            let (y, y_se) = mean_se(&sel.iter().map(|p| luminance(*p) as f64).collect::<Vec<_>>());
            let ch = [chan(0), chan(1), chan(2)];
            Patch {
                rgb: ch.map(|c| c.0),
                rgb_se: ch.map(|c| c.1),
                y,
                y_se,
            }
        })
        .collect()
}

/// The exact linear sRGB of patch `rho` under `lamp` (unit luminance).
fn expected(lamp: &str, rho: &[(f32, f32)]) -> [f64; 3] {
    let l = named_spectrum(lamp).unwrap();
    let r = Spectrum::from_pairs(rho);
    xyz_to_linear_srgb(spectrum_to_xyz(|x| l.eval(x) * r.eval(x))).map(|c| c as f64)
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn the_lamps_have_the_same_srgb() {
    // Both are normalised to luminance 1, so equal Y is given; their colours agree to
    // 1e-3 of the colour's norm. (Sodium lies on the spectral locus, which any mixture of
    // other wavelengths only approaches from inside: the match cannot be exact, and 555 +
    // 620 nm gets within 6.8e-4; `spectrum::named::red_green_lines`.)
    let rgb = |n: &str| {
        let s = named_spectrum(n).unwrap();
        let xyz = spectrum_to_xyz(|l| s.eval(l));
        assert!((xyz[1] - 1.0).abs() < 1e-4, "{n}: Y = {}", xyz[1]);
        xyz_to_linear_srgb(xyz).map(|c| c as f64)
    };
    let (a, b) = (rgb("prism-lps"), rgb("prism-red-green"));
    let rel = norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]]) / norm(a);
    assert!(rel < 1e-3, "sodium {a:?} vs red+green {b:?}: {rel:e}");
    // And they are far from each other spectrally: no wavelength carries both.
    let (lps, rg) = (
        named_spectrum("prism-lps").unwrap(),
        named_spectrum("prism-red-green").unwrap(),
    );
    assert!((360..=830).all(|l| lps.eval(l as f32) * rg.eval(l as f32) == 0.0));
}

#[test]
fn coloured_patches_tell_the_lamps_apart() {
    let lps = render_patches("prism-lps");
    let rg = render_patches("prism-red-green");
    for (i, (name, rho)) in PATCHES.iter().enumerate() {
        // Each render against the exact value: 4 standard errors plus 1e-3 of the
        // value for the 1 nm tables (the renderer interpolates between their samples,
        // the reference sums them).
        for (lamp, p) in [("prism-lps", &lps[i]), ("prism-red-green", &rg[i])] {
            let want = expected(lamp, rho);
            for c in 0..3 {
                let tol = 4.0 * p.rgb_se[c] + 1e-3 * norm(want) + 1e-6;
                assert!(
                    (p.rgb[c] - want[c]).abs() < tol,
                    "{name} under {lamp}, channel {c}: {} vs exact {} (se {})",
                    p.rgb[c],
                    want[c],
                    p.rgb_se[c]
                );
            }
        }
        let z = |a: &Patch, b: &Patch| (a.y - b.y) / (a.y_se.powi(2) + b.y_se.powi(2)).sqrt();
        eprintln!(
            "{name}: Y sodium {:.4} (se {:.4}), red+green {:.4} (se {:.4})",
            lps[i].y, lps[i].y_se, rg[i].y, rg[i].y_se
        );
        match i {
            0 => {
                // Grey: the same colour under both lamps, channel by channel.
                for c in 0..3 {
                    let se = (lps[i].rgb_se[c].powi(2) + rg[i].rgb_se[c].powi(2)).sqrt();
                    assert!(
                        (lps[i].rgb[c] - rg[i].rgb[c]).abs() < 4.0 * se,
                        "grey, channel {c}: {} vs {} (se {se})",
                        lps[i].rgb[c],
                        rg[i].rgb[c]
                    );
                }
                assert!(lps[i].y > 0.4 && rg[i].y > 0.4);
            }
            1 => {
                // Short wavelengths only: black under both lamps.
                assert!(
                    lps[i].y == 0.0 && rg[i].y == 0.0,
                    "{} {}",
                    lps[i].y,
                    rg[i].y
                );
            }
            2 | 4 => {
                // Green and red: black under sodium, lit under red+green.
                assert_eq!(lps[i].y, 0.0, "{name} under sodium");
                assert!(
                    z(&rg[i], &lps[i]) > 10.0,
                    "{name}: z = {}",
                    z(&rg[i], &lps[i])
                );
            }
            3 => {
                // Amber around 589 nm: lit under sodium only.
                assert_eq!(rg[i].y, 0.0, "{name} under red+green");
                assert!(
                    z(&lps[i], &rg[i]) > 10.0,
                    "{name}: z = {}",
                    z(&lps[i], &rg[i])
                );
            }
            _ => unreachable!(),
        }
    }
}
