//! Participating media against closed forms (fixed seeds; every tolerance is a few
//! standard errors of the estimator, measured from the independent pixels of the
//! image, and each test also checks that those errors are small enough for the
//! tolerance it states to mean something):
//!
//! - Beer's law per wavelength through an absorbing slab (chromatic sigma_a);
//! - a furnace for media: an albedo-1 chromatic medium inside an emitting black sphere
//!   leaves the radiance at Le; an emitting albedo-0 medium gives Le (1 - exp(-sigma_a d));
//! - shadows: a scattering slab between a distant light and a floor scales the direct
//!   light by its transmittance (ratio tracking across interface surfaces);
//! - absorbing glass: a dielectric slab filled with an absorbing medium;
//! - the scene errors of media (integrator, types, phase parameters);
//! - cornell-fog against the Mitsuba 3 reference of the peer harness.

use crate::common::*;
use prism::film::Film;
use prism::imageio::read_exr;
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_file, load_str, LoadOptions};
use prism::scene::{IntegratorKind, Scene};
use prism::spectrum::color::luminance;
use prism::spectrum::Spectrum;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn load_scene(src: &str) -> Scene {
    load_str(src, "media.pbrt", Path::new("."), LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene should load: {e}\n{src}"))
        .scene
}

/// Renders with `seed`, offset by `$MEDIA_SEED` (default 0) to rerun with other seeds.
fn render_scene(scene: &Scene, seed: u64) -> Film {
    let offset: u64 = std::env::var("MEDIA_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: seed + offset * 100,
        time_limit: None,
    };
    let (film, stats) = render(scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0, "non-finite samples");
    film
}

/// Mean and standard error over pixels of `values` (one value per pixel).
fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn pixel_luminance(film: &Film) -> Vec<f64> {
    film.to_rgb(1.0)
        .iter()
        .map(|&p| luminance(p) as f64)
        .collect()
}

/// Asserts |mean / expected - 1| within 4 standard errors, and that 4 standard errors
/// are within `rel` (so the test can detect an error of that size).
fn assert_ratio(what: &str, mean: f64, se: f64, expected: f64, rel: f64) {
    eprintln!(
        "{what}: {mean:.5} +- {se:.5} (se), expected {expected:.5}, error {:+.3}%",
        (mean / expected - 1.0) * 100.0
    );
    assert!(
        4.0 * se <= rel * expected,
        "{what}: standard error {se} too large for a {rel} test"
    );
    assert!(
        (mean - expected).abs() <= 4.0 * se && (mean / expected - 1.0).abs() <= rel,
        "{what}: {mean} +- {se} vs {expected}"
    );
}

/// Orthographic camera looking down +z from z = 0 over [-1, 1]^2, box filter (pixels
/// independent), independent sampler.
fn ortho_header(res: u32, spp: u32, maxdepth: u32, film: &str) -> String {
    let buckets = if film == "spectral" {
        "\"integer nbuckets\" 4 \"float lambdamin\" 400 \"float lambdamax\" 800"
    } else {
        ""
    };
    format!(
        "LookAt 0 0 0  0 0 1  0 1 0\n\
         Camera \"orthographic\"\n\
         Film \"{film}\" \"integer xresolution\" {res} \"integer yresolution\" {res} {buckets}\n\
         PixelFilter \"box\" \"float xradius\" 0.5 \"float yradius\" 0.5\n\
         Sampler \"independent\" \"integer pixelsamples\" {spp}\n\
         Integrator \"volpath\" \"integer maxdepth\" {maxdepth}\n"
    )
}

/// A quad at depth z over [-s, s]^2 facing -z (towards the camera) or +z.
fn quad_z(z: f32, s: f32, facing_camera: bool) -> String {
    let idx = if facing_camera {
        "0 2 1 0 3 2"
    } else {
        "0 1 2 0 2 3"
    };
    format!(
        "Shape \"trianglemesh\" \"integer indices\" [ {idx} ] \"point3 P\" \
         [ {m} {m} {z}  {s} {m} {z}  {s} {s} {z}  {m} {s} {z} ]\n",
        m = -s
    )
}

/// Sigma_a constant over each 100 nm film bucket (400-500, ..., 700-800 nm).
const SIGMA_BUCKETS: [f32; 4] = [0.1, 0.3, 0.6, 1.0];

/// (wavelength, sigma_a) pairs of a spectrum stepping between the bucket values.
fn stepped_pairs(v: [f32; 4]) -> Vec<(f32, f32)> {
    vec![
        (360.0, v[0]),
        (499.99, v[0]),
        (500.0, v[1]),
        (599.99, v[1]),
        (600.0, v[2]),
        (699.99, v[2]),
        (700.0, v[3]),
        (830.0, v[3]),
    ]
}

fn stepped_spectrum(v: [f32; 4]) -> String {
    let pairs: Vec<String> = stepped_pairs(v)
        .iter()
        .map(|(l, s)| format!("{l} {s}"))
        .collect();
    format!("[ {} ]", pairs.join(" "))
}

/// The transmittance over thickness `d` averaged over bucket `b` (100 nm from 400 nm) of
/// the spectrum as prism tabulates it (1 nm samples, so each step is a 1 nm ramp).
fn bucket_transmittance(b: usize, d: f32) -> f64 {
    let s = Spectrum::from_pairs(&stepped_pairs(SIGMA_BUCKETS));
    let n = 100_000;
    (0..n)
        .map(|i| {
            let l = 400.0 + 100.0 * b as f64 + 100.0 * (i as f64 + 0.5) / n as f64;
            (-(s.eval(l as f32) * d) as f64).exp()
        })
        .sum::<f64>()
        / n as f64
}

/// Camera -> slab of `medium` between z = 2 and z = 2 + d -> emitter at z = 10.
fn beer_scene(medium: &str, d: f32, spp: u32) -> String {
    format!(
        "{header}WorldBegin\n\
         MakeNamedMedium \"absorber\" \"string type\" \"homogeneous\" \
         \"spectrum sigma_a\" {sa} \"rgb sigma_s\" [ 0 0 0 ]\n\
         AttributeBegin\n Material \"diffuse\" \"rgb reflectance\" [ 0 0 0 ]\n AreaLightSource \"diffuse\" \"spectrum L\" [ 360 1 830 1 ]\n {emitter}AttributeEnd\n\
         AttributeBegin\n Material \"interface\"\n MediumInterface \"{medium}\" \"\"\n\
         {entry}{exit}AttributeEnd\n",
        header = ortho_header(32, spp, 5, "spectral"),
        sa = stepped_spectrum(SIGMA_BUCKETS),
        emitter = quad_z(10.0, 5.0, true),
        entry = quad_z(2.0, 5.0, true),
        exit = quad_z(2.0 + d, 5.0, false),
    )
}

/// Per-pixel values of bucket `b` of a spectral film.
fn bucket(film: &Film, b: usize) -> Vec<f64> {
    let sb = film.spectral.as_ref().expect("a spectral film");
    let nb = sb.settings.buckets as usize;
    sb.values()
        .iter()
        .skip(b)
        .step_by(nb)
        .map(|&v| v as f64)
        .collect()
}

#[test]
fn beer_law_per_wavelength_through_an_absorbing_slab() {
    // The slab's sigma_a differs per film bucket, so the four wavelengths of a sample
    // see four transmittances. Delta tracking's estimate of T is binary at the hero
    // wavelength (relative standard deviation sqrt((1 - T) / T) <= 1.3 per sample), so
    // 32x32 pixels x 1024 spp give a standard error below 0.1 % per bucket; the
    // tolerance is 4 of them and at most 0.5 %. The expected value averages exp(-sigma d)
    // over the bucket (prism tabulates spectra at 1 nm, so each step is a 1 nm ramp, a
    // 0.1 % effect).
    let d = 1.0;
    let clear = render_scene(&load_scene(&beer_scene("", d, 16)), 1);
    let slab_scene = load_scene(&beer_scene("absorber", d, 1024));
    assert_eq!(slab_scene.settings.integrator, IntegratorKind::VolPath);
    let slab = render_scene(&slab_scene, 2);
    for (b, &sigma) in SIGMA_BUCKETS.iter().enumerate() {
        // The clear view is noise-free per bucket (a constant emitter): its mean is L.
        let (l0, se0) = mean_se(&bucket(&clear, b));
        assert!(se0 < 1e-4 * l0, "clear view should be exact: {se0}");
        let ratio: Vec<f64> = bucket(&slab, b).iter().map(|v| v / l0).collect();
        let (m, se) = mean_se(&ratio);
        assert_ratio(
            &format!("T at bucket {b} (sigma_a {sigma})"),
            m,
            se,
            bucket_transmittance(b, d),
            0.005,
        );
    }
}

/// The camera at the centre of a unit sphere (every ray travels 1 to the wall).
fn sphere_header(medium_outside_camera: &str, spp: u32, maxdepth: u32) -> String {
    format!(
        "MediumInterface \"\" \"{medium_outside_camera}\"\n\
         LookAt 0 0 0  0 0 1  0 1 0\n\
         Camera \"perspective\" \"float fov\" 90\n\
         Film \"rgb\" \"integer xresolution\" 24 \"integer yresolution\" 24\n\
         PixelFilter \"box\" \"float xradius\" 0.5 \"float yradius\" 0.5\n\
         Sampler \"independent\" \"integer pixelsamples\" {spp}\n\
         Integrator \"volpath\" \"integer maxdepth\" {maxdepth}\n"
    )
}

#[test]
fn furnace_an_albedo_one_medium_in_an_emitting_black_sphere_keeps_the_radiance_le() {
    // Radiance Le everywhere solves the transfer equation when the walls emit Le and
    // absorb all, and the medium only scatters: whatever sigma_s(lambda) is. A strongly
    // chromatic sigma_s (0.5 to 4 per unit, optical radius 0.5 to 4) tests the spectral
    // MIS of all four wavelengths. Estimated standard error (from the pixels) about
    // 0.1 %; tolerance 4 of them, at most 1 %.
    let fog = "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\" \
               \"rgb sigma_a\" [ 0 0 0 ] \"spectrum sigma_s\" [ 360 0.5 830 4 ] \
               \"string phase\" \"rayleigh\"\n";
    let sphere = "AttributeBegin\n Material \"diffuse\" \"rgb reflectance\" [ 0 0 0 ]\n \
                  MediumInterface \"fog\" \"\"\n \
                  AreaLightSource \"diffuse\" \"spectrum L\" [ 360 1 830 1 ] \"bool twosided\" true\n \
                  Shape \"sphere\" \"float radius\" 1\nAttributeEnd\n";
    let vacuum = load_scene(&format!(
        "{}{fog}WorldBegin\n{}",
        sphere_header("", 256, 1),
        sphere.replace("MediumInterface \"fog\" \"\"", "")
    ));
    // The reference's noise is the film's wavelength sampling only.
    let (le, se0) = mean_se(&pixel_luminance(&render_scene(&vacuum, 1)));
    let foggy = load_scene(&format!(
        "{fog}{}WorldBegin\n{sphere}",
        sphere_header("fog", 256, 1000)
    ));
    let (m, se) = mean_se(&pixel_luminance(&render_scene(&foggy, 3)));
    let se_ratio = (m / le) * ((se / m).powi(2) + (se0 / le).powi(2)).sqrt();
    assert_ratio("albedo-1 furnace L / Le", m / le, se_ratio, 1.0, 0.01);
}

#[test]
fn an_emitting_absorbing_medium_gives_le_times_one_minus_the_transmittance() {
    // sigma_a = 0.7, sigma_s = 0, Le inside a black unit sphere seen from its centre:
    // L = Le (1 - exp(-0.7)). Le is measured as the sphere's wall emitting the same
    // spectrum. Delta tracking scores sigma_a Le / sigma_maj at every collision before
    // the absorption ends the path: one collision, value Le, with probability
    // 1 - T, so the standard deviation per sample is Le sqrt(T (1 - T)); 24x24 x 256
    // spp give 0.2 %; tolerance 4 standard errors and at most 1 %.
    let glow = "MakeNamedMedium \"glow\" \"string type\" \"homogeneous\" \
                \"rgb sigma_a\" [ 0.7 0.7 0.7 ] \"rgb sigma_s\" [ 0 0 0 ] \
                \"spectrum Le\" [ 360 1 830 1 ]\n";
    let wall = |emit: bool, medium: &str| {
        format!(
            "AttributeBegin\n Material \"diffuse\" \"rgb reflectance\" [ 0 0 0 ]\n \
             MediumInterface \"{medium}\" \"\"\n{} Shape \"sphere\" \"float radius\" 1\nAttributeEnd\n",
            if emit {
                " AreaLightSource \"diffuse\" \"spectrum L\" [ 360 1 830 1 ] \"bool twosided\" true\n"
            } else {
                ""
            }
        )
    };
    let reference = load_scene(&format!(
        "{}WorldBegin\n{}",
        sphere_header("", 4, 1),
        wall(true, "")
    ));
    let (le, _) = mean_se(&pixel_luminance(&render_scene(&reference, 1)));
    let scene = load_scene(&format!(
        "{glow}{}WorldBegin\n{}",
        sphere_header("glow", 256, 5),
        wall(false, "glow")
    ));
    let (m, se) = mean_se(&pixel_luminance(&render_scene(&scene, 4)));
    let expected = 1.0 - (-0.7f64).exp();
    assert_ratio("emissive medium L / Le", m / le, se / le, expected, 0.01);
}

/// A floor at y = 0 lit by a distant light straight down, seen from below a slab
/// between y = 2 and y = 3 (camera at y = 1: its rays never enter the slab).
fn shadow_scene(slab_medium: Option<&str>) -> String {
    let plane = |y: f32, up: bool| {
        let idx = if up { "0 2 1 0 3 2" } else { "0 1 2 0 2 3" };
        format!(
            "Shape \"trianglemesh\" \"integer indices\" [ {idx} ] \"point3 P\" \
             [ -20 {y} -20  20 {y} -20  20 {y} 20  -20 {y} 20 ]\n"
        )
    };
    format!(
        "MakeNamedMedium \"slab\" \"string type\" \"homogeneous\" \
         \"spectrum sigma_a\" [ 360 0.2 830 0.2 ] \"spectrum sigma_s\" [ 360 0.5 830 0.5 ] \"float g\" 0.6\n\
         LookAt 0 1 0  0 0 0.5  0 0 1\n\
         Camera \"perspective\" \"float fov\" 40\n\
         Film \"rgb\" \"integer xresolution\" 32 \"integer yresolution\" 32\n\
         PixelFilter \"box\" \"float xradius\" 0.5 \"float yradius\" 0.5\n\
         Sampler \"independent\" \"integer pixelsamples\" 1024\n\
         Integrator \"volpath\" \"integer maxdepth\" 1\n\
         WorldBegin\n\
         LightSource \"distant\" \"point3 from\" [ 0 1 0 ] \"point3 to\" [ 0 0 0 ] \"spectrum L\" [ 360 1 830 1 ]\n\
         AttributeBegin\n Material \"diffuse\" \"spectrum reflectance\" [ 360 0.5 830 0.5 ]\n {floor}AttributeEnd\n\
         {slab}",
        floor = plane(0.0, true),
        slab = match slab_medium {
            Some(m) => format!(
                "AttributeBegin\n Material \"interface\"\n MediumInterface \"{m}\" \"\"\n {} {}AttributeEnd\n",
                plane(2.0, false),
                plane(3.0, true)
            ),
            None => String::new(),
        },
    )
}

#[test]
fn a_scattering_slab_darkens_the_floor_by_its_transmittance() {
    // Direct light only (maxdepth 1): the floor's radiance is scaled by the slab's
    // transmittance exp(-(0.2 + 0.5) 1) = 0.497 along the vertical shadow rays, which
    // cross the slab's two interface planes and take the homogeneous medium's
    // transmittance in closed form. The ratio's error is then mostly that of the lit
    // image's mean it divides by (32x32 x 1024 spp), so the two standard errors are
    // combined; 4 of them, at most 0.5 %. (Constant spectra: an RGB grey upsamples to a
    // spectrum flat only to about 1e-3, which this test would see.)
    let lit = load_scene(&shadow_scene(None));
    let (l0, se0) = mean_se(&pixel_luminance(&render_scene(&lit, 1)));
    assert!(l0 > 0.0 && se0 < 1e-3 * l0);
    let shaded = load_scene(&shadow_scene(Some("slab")));
    let ratio: Vec<f64> = pixel_luminance(&render_scene(&shaded, 2))
        .iter()
        .map(|v| v / l0)
        .collect();
    let (m, se_shaded) = mean_se(&ratio);
    let se = m * ((se_shaded / m).powi(2) + (se0 / l0).powi(2)).sqrt();
    assert_ratio("floor behind slab", m, se, (-0.7f64).exp(), 0.005);
}

#[test]
fn absorbing_glass_attenuates_by_beer_law_between_fresnel_reflections() {
    // A dielectric slab (eta 1.5, thickness 1) filled with sigma_a = 0.5, seen at normal
    // incidence in front of an emitter of radiance L. With R = ((eta - 1) / (eta + 1))^2
    // and tau = exp(-0.5), the slab transmits (1 - R)^2 tau / (1 - R^2 tau^2) of L (all
    // internal reflections summed). Specular choices and absorption make each sample
    // binary (relative deviation about 1.3); 32x32 x 1024 spp give 0.13 %; 4 standard
    // errors, at most 0.6 %.
    let scene = |glass: bool| {
        format!(
            "{header}WorldBegin\n\
             MakeNamedMedium \"ink\" \"string type\" \"homogeneous\" \
             \"rgb sigma_a\" [ 0.5 0.5 0.5 ] \"rgb sigma_s\" [ 0 0 0 ]\n\
             AttributeBegin\n Material \"diffuse\" \"rgb reflectance\" [ 0 0 0 ]\n AreaLightSource \"diffuse\" \"spectrum L\" [ 360 1 830 1 ]\n {emitter}AttributeEnd\n\
             {glass}",
            header = ortho_header(32, 1024, 100, "rgb"),
            emitter = quad_z(10.0, 5.0, true),
            glass = if glass {
                format!(
                    "AttributeBegin\n Material \"dielectric\" \"float eta\" 1.5\n \
                     MediumInterface \"ink\" \"\"\n{}{}AttributeEnd\n",
                    quad_z(2.0, 5.0, true),
                    quad_z(3.0, 5.0, false)
                )
            } else {
                String::new()
            },
        )
    };
    let (l, se0) = mean_se(&pixel_luminance(&render_scene(
        &load_scene(&scene(false)),
        1,
    )));
    assert!(se0 < 1e-4 * l);
    let inked: Vec<f64> = pixel_luminance(&render_scene(&load_scene(&scene(true)), 2))
        .iter()
        .map(|v| v / l)
        .collect();
    let (m, se) = mean_se(&inked);
    let r = (0.5f64 / 2.5).powi(2);
    let tau = (-0.5f64).exp();
    let expected = (1.0 - r).powi(2) * tau / (1.0 - r * r * tau * tau);
    assert_ratio("absorbing glass transmission", m, se, expected, 0.006);
}

#[test]
fn a_point_light_inside_an_absorbing_medium_is_seen_through_it() {
    // A point light and the camera at the centre of a diffuse unit sphere filled with
    // sigma_a = 0.4: direct light only (maxdepth 1) crosses the medium twice (light to
    // wall, wall to camera), so the image is exp(-0.8) times the vacuum one. Each
    // camera path survives with probability exp(-0.4) (delta tracking) and its shadow
    // ray with exp(-0.4) (ratio tracking, binary here): relative deviation 1.5 per
    // sample; 24x24 x 1024 spp give 0.2 %; 4 standard errors, at most 1 %.
    let scene = |medium: &str| {
        format!(
            "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \
             \"rgb sigma_a\" [ 0.4 0.4 0.4 ] \"rgb sigma_s\" [ 0 0 0 ]\n{}WorldBegin\n\
             MediumInterface \"{medium}\" \"\"\n\
             LightSource \"point\" \"spectrum I\" [ 360 1 830 1 ]\n\
             Material \"diffuse\" \"spectrum reflectance\" [ 360 0.5 830 0.5 ]\n\
             Shape \"sphere\" \"float radius\" 1\n",
            sphere_header(medium, if medium.is_empty() { 256 } else { 1024 }, 1)
        )
    };
    // The vacuum image's noise is the film's wavelength sampling only.
    let (l0, se0) = mean_se(&pixel_luminance(&render_scene(&load_scene(&scene("")), 1)));
    let s = load_scene(&scene("m"));
    assert_eq!(s.settings.integrator, IntegratorKind::VolPath);
    let (m, se) = mean_se(&pixel_luminance(&render_scene(&s, 2)));
    let se_ratio = (m / l0) * ((se / m).powi(2) + (se0 / l0).powi(2)).sqrt();
    assert_ratio(
        "point light in a medium",
        m / l0,
        se_ratio,
        (-0.8f64).exp(),
        0.01,
    );
}

#[test]
fn media_errors_name_the_place() {
    let fog = "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\n";
    assert_error_at(
        &format!("Integrator \"path\"\n{fog}WorldBegin\nMediumInterface \"fog\" \"\"\nShape \"sphere\"\n"),
        "Integrator",
        &["\"path\"", "\"fog\"", "t.pbrt:5:1", "volpath"],
    );
    assert_error_at(
        &format!("Integrator \"path\"\n{fog}MediumInterface \"\" \"fog\"\nCamera \"perspective\"\nWorldBegin\n"),
        "Integrator",
        &["participating media"],
    );
    assert_error_at(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"string phase\" \"mie\"\n",
        "\"string phase\"",
        &["mie", "rayleigh"],
    );
    assert_error_at(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"float g\" 1\n",
        "\"float g\"",
        &["(-1, 1)"],
    );
    assert_error_at(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"string phase\" \"isotropic\" \"float g\" 0.3\n",
        "\"float g\"",
        &["hg"],
    );
    assert_error_at(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"float density\" 3\n",
        "\"float density\"",
        &["unknown parameter"],
    );
    assert_error_at(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"string preset\" \"Skin1\"\n",
        "\"string preset\"",
        &["preset", "not supported"],
    );
    assert_error_at(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"spectrum sigma_s\" [ 400 1 700 -1 ]\n",
        "\"spectrum sigma_s\"",
        &["non-negative"],
    );
    // Lenient: an unknown parameter is a warning.
    let l = try_load(
        "MakeNamedMedium \"m\" \"string type\" \"homogeneous\" \"float density\" 3\nWorldBegin\n",
        LoadOptions {
            lenient: true,
            ..LoadOptions::default()
        },
    )
    .expect("lenient load");
    assert!(l.warnings.iter().any(|w| w.to_string().contains("density")));
    // Without media, volpath is rendered by path.
    let s = scene("Integrator \"volpath\"\nWorldBegin\nShape \"sphere\"\n");
    assert_eq!(s.settings.integrator, IntegratorKind::Path);
}

/// The peer harness (`$PRISM_PEERS`, default `<repo>/../shared/peers`).
fn peers_dir() -> PathBuf {
    std::env::var_os("PRISM_PEERS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/peers"))
}

#[test]
fn cornell_fog_matches_the_mitsuba_reference_in_mean_luminance() {
    // cornell-fog at the reference's 256x256 and 8 bounces, but 128 spp (the bench
    // renders 64 and 4096-spp comparisons in bench/fog.sh): the mean luminance over the
    // independent pixels has a standard error of about 0.5 % (measured from the pixels;
    // the paths that find the light after scattering near it make the per-pixel
    // distribution heavy-tailed), against the reference's 4096 spp. Tolerance: 4 standard
    // errors, and the standard error must be below 0.6 % (so a 2.4 % bias fails).
    let peers = peers_dir();
    let (file, reference) = (
        peers.join("scenes/cornell-fog.pbrt"),
        peers.join("refs/cornell-fog.exr"),
    );
    if !file.exists() || !reference.exists() {
        eprintln!(
            "skipped: no peer harness at {} (set PRISM_PEERS)",
            peers.display()
        );
        return;
    }
    let opts = LoadOptions {
        spp: Some(128),
        ..LoadOptions::default()
    };
    let scene = load_file(&file, opts).expect("cornell-fog loads").scene;
    assert_eq!(scene.settings.integrator, IntegratorKind::VolPath);
    assert_eq!(scene.settings.max_depth, 8);
    let film = render_scene(&scene, 0);
    let lum = pixel_luminance(&film);
    let ref_img = read_exr(&reference).expect("reference EXR");
    let ref_lum: Vec<f64> = ref_img
        .pixels
        .iter()
        .map(|&p| luminance(p) as f64)
        .collect();
    assert_eq!(ref_lum.len(), lum.len());
    // The pixels that see the light through the fog (reference luminance above 1, under
    // 1 % of the image) hold most of the variance at low spp: delta tracking reaches the
    // light with probability T ~ 0.1. The cheap test leaves them out (the same pixels of
    // both images); the bench compares whole 64-spp images.
    let keep: Vec<usize> = (0..lum.len()).filter(|&i| ref_lum[i] < 1.0).collect();
    assert!(keep.len() > lum.len() * 99 / 100);
    let (m, se) = mean_se(&keep.iter().map(|&i| lum[i]).collect::<Vec<_>>());
    let (r, _) = mean_se(&keep.iter().map(|&i| ref_lum[i]).collect::<Vec<_>>());
    let (ratio, se) = (m / r, se / r);
    eprintln!("cornell-fog mean luminance / Mitsuba 3: {ratio:.4} +- {se:.4} (se)");
    assert!(se < 0.006, "standard error {se} too large");
    assert!((ratio - 1.0).abs() <= 4.0 * se, "{ratio} +- {se}");
}
