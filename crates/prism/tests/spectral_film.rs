//! `Film "spectral"` (pbrt-v4's SpectralFilm): wavelength buckets beside RGB. A camera
//! looking straight at a diffuse emitter sees its spectral radiance in the buckets,
//! scaled as pbrt-v4 scales them (by CIE_Y_INTEGRAL, undoing the emitter's photometric
//! normalisation), and the EXR carries them as `S0.<centre>nm` channels.

use crate::common::{assert_error_at, load, TempDir};
use prism::imageio::{write_exr_spectral, RgbImage, SpectralLayers};
use prism::render::{render, RenderOptions};
use prism::spectrum::color::{inner_product_y, luminance};
use prism::spectrum::data::cie::CIE_Y_INTEGRAL;
use std::sync::atomic::AtomicBool;

/// A 4x4 orthographic view filled by a one-sided emitter of spectrum `l`.
fn scene(film: &str, l: &str) -> String {
    format!(
        "LookAt 0 0 -5  0 0 0  0 1 0\n\
         Camera \"orthographic\" \"float screenwindow\" [ -0.5 0.5 -0.5 0.5 ]\n\
         Film \"spectral\" \"integer xresolution\" 4 \"integer yresolution\" 4 {film}\n\
         Sampler \"zsobol\" \"integer pixelsamples\" 256\n\
         Integrator \"path\" \"integer maxdepth\" 0\n\
         WorldBegin\n\
         AreaLightSource \"diffuse\" \"spectrum L\" {l} \"bool twosided\" true\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ]\n\
           \"point3 P\" [ -2 -2 0  2 -2 0  2 2 0  -2 2 0 ]\n"
    )
}

fn render_buckets(src: &str) -> (Vec<f32>, Vec<[f32; 3]>, usize) {
    let s = load(src).scene;
    let sp = s.settings.spectral.expect("a spectral film");
    let opts = RenderOptions {
        spp: s.settings.spp,
        seed: 1,
        time_limit: None,
    };
    let (film, stats) = render(&s, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0);
    let b = film.spectral.as_ref().expect("buckets");
    (b.values(), film.to_rgb(1.0), sp.buckets as usize)
}

#[test]
fn a_flat_spectrum_fills_every_bucket_with_one() {
    // A constant spectrum's photometric normalisation divides by integral(Y) =
    // CIE_Y_INTEGRAL, which the film multiplies back: every bucket reads 1, and the
    // luminance is 1 (uniform wavelength sampling keeps RGB unbiased).
    let (v, rgb, n) = render_buckets(&scene("", "[ 360 1  830 1 ]"));
    assert_eq!(n, 16);
    for x in &v {
        assert!((x - 1.0).abs() < 1e-4, "bucket {x}");
    }
    let y: f32 = rgb.iter().map(|&p| luminance(p)).sum::<f32>() / rgb.len() as f32;
    // 16 pixels x 256 uniform wavelength samples: the luminance estimate's relative
    // standard error is under 1 %; 4 of them are allowed.
    assert!((y - 1.0).abs() < 0.04, "luminance {y}");
}

/// The exposure (ISO / 100 times the shutter's length) is the sensor's: pbrt-v4's
/// `SpectralFilm::AddSample` applies it to the RGB only, so the buckets keep the
/// radiance while the luminance doubles at ISO 200.
#[test]
fn the_exposure_scales_the_rgb_and_not_the_buckets() {
    let (v, rgb, _) = render_buckets(&scene("\"float iso\" 200", "[ 360 1  830 1 ]"));
    for x in &v {
        assert!((x - 1.0).abs() < 1e-4, "bucket {x}");
    }
    let y: f32 = rgb.iter().map(|&p| luminance(p)).sum::<f32>() / rgb.len() as f32;
    // As above: 4 relative standard errors of under 1 % each.
    assert!((y - 2.0).abs() < 0.08, "luminance {y}");
}

#[test]
fn a_step_spectrum_shows_in_the_buckets() {
    // 8 buckets of 50 nm over 400-800 nm; the emitter radiates only below 600 nm.
    let film = r#""integer nbuckets" 8 "float lambdamin" 400 "float lambdamax" 800"#;
    let (v, _, n) = render_buckets(&scene(film, "[ 360 1  600 1  600.01 0  830 0 ]"));
    assert_eq!(n, 8);
    // Normalised to unit luminance: 1 / integral(Y s), times CIE_Y_INTEGRAL.
    let want = CIE_Y_INTEGRAL / inner_product_y(|l| if l <= 600.0 { 1.0 } else { 0.0 });
    for px in v.chunks(n) {
        for &b in &px[..4] {
            assert!((b / want - 1.0).abs() < 0.01, "{px:?} against {want}");
        }
        // The 1 nm table ramps from 1 to 0 over 600-601 nm: on average half a
        // nanometre of the 50 nm bucket above (1 %), estimated from the two or so
        // wavelength samples per pixel that land in that nanometre.
        assert!(px[4] < 0.05 * want, "{px:?}");
        for &b in &px[5..] {
            assert_eq!(b, 0.0, "{px:?}");
        }
    }
}

#[test]
fn spectral_exr_has_the_bucket_channels() {
    let dir = TempDir::new("spectral-film");
    let path = dir.join("s.exr");
    let img = RgbImage {
        width: 2,
        height: 1,
        pixels: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
    };
    let layers = SpectralLayers {
        names: vec!["S0.450,000nm".into(), "S0.650,000nm".into()],
        values: vec![0.1, 0.2, 0.3, 0.4],
    };
    write_exr_spectral(&path, &img, &layers).unwrap();
    let read = exr::prelude::read_all_flat_layers_from_file(&path).unwrap();
    let layer = &read.layer_data[0];
    let names: Vec<String> = layer
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for want in ["R", "G", "B", "S0.450,000nm", "S0.650,000nm"] {
        assert!(names.iter().any(|n| n == want), "channels {names:?}");
    }
    let ch = |name: &str| {
        let c = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .unwrap();
        (0..2)
            .map(|i| c.sample_data.value_by_flat_index(i).to_f32())
            .collect::<Vec<_>>()
    };
    assert_eq!(ch("S0.450,000nm"), vec![0.1, 0.3]);
    assert_eq!(ch("S0.650,000nm"), vec![0.2, 0.4]);
    assert_eq!(ch("G"), vec![2.0, 5.0]);
}

#[test]
fn spectral_film_errors_are_located() {
    assert_error_at(
        "Film \"spectral\" \"integer nbuckets\" 0\nWorldBegin\n",
        "\"integer nbuckets\"",
        &["nbuckets"],
    );
    assert_error_at(
        "Film \"spectral\" \"float lambdamin\" 300\nWorldBegin\n",
        "\"float lambdamin\"",
        &["360, 830"],
    );
}
