//! Named light spectra and spectrum files in scenes.
//!
//! pbrt-v4 normalises a light's spectrum to unit luminance before its `scale`
//! (`scale /= SpectrumToPhotometric(L)`), and its "cie1931" sensor records
//! Y = E[ybar(lambda) L(lambda) / pdf(lambda)]. So an area light seen directly renders
//! with luminance `scale` whatever its spectrum: `stdillum-F4` as bright as
//! `stdillum-D65`, only its colour differs. Tolerances are 4 standard errors of the
//! image mean, from the spread of the pixel values (fixed seed).

use crate::common::{self, assert_error_at, try_load_in, TempDir, FILE};
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions};
use prism::spectrum::color::luminance;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// A camera looking straight at a large diffuse area light with emission `l`.
fn light_scene(l: &str) -> String {
    format!(
        r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" 30
Film "rgb" "integer xresolution" 32 "integer yresolution" 32
Sampler "independent" "integer pixelsamples" 16
Integrator "path" "integer maxdepth" 0
WorldBegin
AreaLightSource "diffuse" {l}
ReverseOrientation
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -5 -5 3  5 -5 3  5 5 3  -5 5 3 ]
"#
    )
}

/// Mean linear-sRGB colour, mean luminance and the luminance's standard error.
fn render_light(src: &str, dir: &Path) -> ([f64; 3], f64, f64) {
    let scene = load_str(src, FILE, dir, LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene loads: {e}\n{src}"))
        .scene;
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: 7,
        time_limit: None,
    };
    let (film, stats) = render(&scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0);
    let px = film.to_rgb(1.0);
    let n = px.len() as f64;
    let mean = |f: &dyn Fn(&[f32; 3]) -> f64| px.iter().map(f).sum::<f64>() / n;
    let rgb = [
        mean(&|p| p[0] as f64),
        mean(&|p| p[1] as f64),
        mean(&|p| p[2] as f64),
    ];
    let y = mean(&|p| luminance(*p) as f64);
    let var = px
        .iter()
        .map(|p| (luminance(*p) as f64 - y).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    (rgb, y, (var / n).sqrt())
}

fn assert_luminance(l: &str, want: f64) -> [f64; 3] {
    let (rgb, y, se) = render_light(&light_scene(l), Path::new("."));
    assert!(
        (y - want).abs() < 4.0 * se + 1e-3,
        "{l}: luminance {y} vs {want} (se {se})"
    );
    rgb
}

#[test]
fn every_named_illuminant_renders_with_unit_luminance() {
    for name in prism::spectrum::named::ILLUMINANTS {
        assert_luminance(&format!("\"spectrum L\" \"{name}\""), 1.0);
    }
}

#[test]
fn scale_multiplies_a_named_light_and_colour_follows_the_spectrum() {
    let d65 = assert_luminance("\"spectrum L\" \"stdillum-D65\"", 1.0);
    let f4 = assert_luminance("\"spectrum L\" \"stdillum-F4\" \"float scale\" 3", 3.0);
    let a = assert_luminance("\"spectrum L\" \"stdillum-A\"", 1.0);
    let lps = assert_luminance("\"spectrum L\" \"prism-lps\"", 1.0);
    // D65 is sRGB's white; F4 (2940 K) and A (2856 K) are warm; sodium is orange.
    assert!((d65[0] / d65[2] - 1.0).abs() < 0.05, "{d65:?}");
    assert!(f4[0] / f4[2] > 2.0, "{f4:?}");
    assert!(a[0] / a[2] > 3.0, "{a:?}");
    assert!(
        lps[0] > lps[1] && lps[1] > 0.0 && lps[2] < 0.01 * lps[0],
        "{lps:?}"
    );
}

#[test]
fn blackbody_light_renders_with_unit_luminance() {
    let warm = assert_luminance("\"blackbody L\" [ 3000 ]", 1.0);
    assert!(warm[0] > warm[2], "{warm:?}");
}

#[test]
fn spectrum_file_with_comments_and_blank_lines() {
    // A flat spectrum from a file renders like the equal-energy illuminant: unit
    // luminance after normalisation, whatever the file's magnitude.
    let dir = TempDir::new("spectra-file");
    dir.write(
        "flat.spd",
        "# equal energy\n\n360 40.0   # first\n  600, 40.0\n\n830 40 # last\n",
    );
    let src = light_scene("\"spectrum L\" \"flat.spd\"");
    let (rgb, y, se) = render_light(&src, &dir);
    assert!((y - 1.0).abs() < 4.0 * se + 1e-3, "luminance {y} (se {se})");
    assert!(rgb.iter().all(|c| *c > 0.5), "{rgb:?}");
}

fn file_error(contents: &str) -> String {
    let dir = TempDir::new("spectra-bad");
    dir.write("bad.spd", contents);
    let src = format!(
        "WorldBegin\nAreaLightSource \"diffuse\" \"spectrum L\" \"bad.spd\"\n{}\n",
        common::QUAD
    );
    let e = try_load_in(&src, &dir, LoadOptions::default())
        .err()
        .unwrap_or_else(|| panic!("{contents:?} should not load"));
    let at = common::loc_of(&src, "\"spectrum L\"");
    assert!(e.starts_with(&format!("{at}: ")), "{e}");
    assert!(e.contains("bad.spd"), "{e}");
    e
}

#[test]
fn spectrum_file_errors_name_the_file_line() {
    let e = file_error("400 1\n500 2\n450 3\n");
    assert!(
        e.contains("line 3") && e.contains("does not increase"),
        "{e}"
    );
    let e = file_error("400 1\n# note\n500\n");
    assert!(e.contains("line 3") && e.contains("no value"), "{e}");
    let e = file_error("400 1\n500 x2\n");
    assert!(e.contains("line 2") && e.contains("x2"), "{e}");
    let e = file_error("400 1\n500 nan\n");
    assert!(e.contains("line 2") && e.contains("nan"), "{e}");
    let e = file_error("# nothing\n");
    assert!(e.contains("at least two"), "{e}");
}

#[test]
fn unknown_named_spectrum_is_a_located_error() {
    assert_error_at(
        "WorldBegin\nLightSource \"point\" \"spectrum I\" \"stdillum-F13\"\n",
        "\"spectrum I\"",
        &["stdillum-F13"],
    );
}

#[test]
fn inline_pairs_must_increase() {
    assert_error_at(
        "WorldBegin\nLightSource \"point\" \"spectrum I\" [ 500 1  400 2 ]\n",
        "\"spectrum I\"",
        &["increase"],
    );
}

#[test]
fn light_selection_finds_line_spectra() {
    // pbrt-v4 estimates a light's power for light selection at the four wavelengths of
    // one sample, which miss a line lamp (power 0: next-event estimation would never pick
    // it). prism averages over 256 stratified wavelengths: two point lights of equal
    // luminance get probabilities in the ratio of their spectra's radiant power (sums of
    // the 1 nm tables), within 25% for lines 4 nm wide.
    let src = "WorldBegin\nLightSource \"point\" \"spectrum I\" \"prism-lps\"\n\
               LightSource \"point\" \"spectrum I\" \"stdillum-D65\"\n\
               LightSource \"point\" \"spectrum I\" \"prism-red-green\"\n";
    let scene = common::scene(src);
    let power = |n: &str| {
        let s = prism::spectrum::named::named_spectrum(n).unwrap();
        (360..=830).map(|l| s.eval(l as f32) as f64).sum::<f64>()
    };
    let pmf = |i: usize| scene.light_sampler.pmf(i) as f64;
    let d65 = power("stdillum-D65");
    for (i, n) in [(0, "prism-lps"), (2, "prism-red-green")] {
        let want = power(n) / d65;
        let got = pmf(i) / pmf(1);
        assert!(
            (got / want - 1.0).abs() < 0.25,
            "{n}: pmf ratio to D65 {got}, power ratio {want}"
        );
    }
}
