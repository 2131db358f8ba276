//! The render is a function of (scene, seed, spp) only: the same image, bit for bit, on a
//! rayon pool of 1 thread and of 3 threads, for every sampler; and a different seed gives
//! a different image.

use prism::film::Film;
use prism::render::{render, RenderOptions, RenderStats};
use prism::scene::builder::{load_str, LoadOptions};
use prism::scene::Scene;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// A small Cornell-like box: coloured walls, a ceiling light, a glass and a rough metal
/// sphere, 32x32 at 8 spp.
fn cornell(sampler: &str) -> String {
    format!(
        r#"
Scale -1 1 1
LookAt 0 0 3.9  0 0 0  0 1 0
Camera "perspective" "float fov" 39.3
Film "rgb" "integer xresolution" 32 "integer yresolution" 32
PixelFilter "gaussian"
{sampler}
Integrator "path" "integer maxdepth" 5
WorldBegin
MakeNamedMaterial "white" "string type" "diffuse" "rgb reflectance" [ 0.73 0.73 0.73 ]
MakeNamedMaterial "red" "string type" "diffuse" "rgb reflectance" [ 0.63 0.065 0.05 ]
MakeNamedMaterial "green" "string type" "diffuse" "rgb reflectance" [ 0.14 0.45 0.091 ]
NamedMaterial "white"
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 1 -1  1 1 -1  1 1 1  -1 1 1 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1 ]
NamedMaterial "green"
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ 1 -1 -1  1 -1 1  1 1 1  1 1 -1 ]
NamedMaterial "red"
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 1  -1 -1 -1  -1 1 -1  -1 1 1 ]
AttributeBegin
  AreaLightSource "diffuse" "blackbody L" 5000 "float scale" 10
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]
    "point3 P" [ -0.3 0.99 -0.3  0.3 0.99 -0.3  0.3 0.99 0.3  -0.3 0.99 0.3 ]
AttributeEnd
AttributeBegin
  Material "dielectric" "float eta" 1.5
  Translate 0.4 -0.6 0.2
  Shape "sphere" "float radius" 0.35
AttributeEnd
AttributeBegin
  Material "conductor" "float roughness" 0.2
  Translate -0.4 -0.7 -0.3
  Shape "sphere" "float radius" 0.3
AttributeEnd
"#
    )
}

const SAMPLERS: &[(&str, &str)] = &[
    (
        "independent",
        r#"Sampler "independent" "integer pixelsamples" 8 "integer seed" 5"#,
    ),
    (
        "stratified",
        r#"Sampler "stratified" "integer xsamples" 4 "integer ysamples" 2 "integer seed" 5"#,
    ),
    (
        "sobol",
        r#"Sampler "sobol" "integer pixelsamples" 8 "integer seed" 5"#,
    ),
];

fn load(sampler: &str, seed: Option<u64>) -> Scene {
    let opts = LoadOptions {
        seed,
        ..Default::default()
    };
    load_str(&cornell(sampler), "cornell.pbrt", Path::new("."), opts)
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

fn load_src(src: &str, name: &str) -> Scene {
    load_str(src, name, Path::new("."), LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

fn render_on(scene: &Scene, threads: usize) -> (Film, RenderStats) {
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: scene.settings.seed,
        time_limit: None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let cancel = AtomicBool::new(false);
    pool.install(|| render(scene, &opts, &|_: u64, _: u64| {}, &cancel))
}

/// Every pixel's sums, as bits.
fn bits(film: &Film) -> Vec<[u64; 4]> {
    film.pixels
        .iter()
        .map(|p| {
            [
                p.rgb_sum[0].to_bits(),
                p.rgb_sum[1].to_bits(),
                p.rgb_sum[2].to_bits(),
                p.weight_sum.to_bits(),
            ]
        })
        .collect()
}

/// Renders `scene` on 1 and 3 threads: a lit image, the same rays, no non-finite
/// sample, bit-identical films. Returns the one-thread statistics.
pub(crate) fn assert_thread_independent(scene: &Scene, what: &str) -> RenderStats {
    let (f1, s1) = render_on(scene, 1);
    let (f3, s3) = render_on(scene, 3);
    assert_lit(&f1, what);
    assert_eq!(s1.rays, s3.rays, "{what}: the same rays are traced");
    assert_eq!(s1.non_finite, 0, "{what}");
    assert!(bits(&f1) == bits(&f3), "{what}: 1 and 3 threads differ");
    s1
}

fn assert_lit(film: &Film, what: &str) {
    let total: f64 = film
        .pixels
        .iter()
        .map(|p| p.rgb_sum.iter().sum::<f64>())
        .sum();
    assert!(
        total.is_finite() && total > 0.0,
        "{what}: the image should not be black (sum {total})"
    );
}

#[test]
fn one_and_three_threads_give_bit_identical_films_for_every_sampler() {
    for (name, sampler) in SAMPLERS {
        let scene = load(sampler, None);
        assert_eq!(scene.settings.spp, 8, "{name}");
        let (f1, s1) = render_on(&scene, 1);
        let (f3, s3) = render_on(&scene, 3);
        assert_lit(&f1, name);
        assert_eq!((f1.width, f1.height), (32, 32));
        assert_eq!(s1.samples, 32 * 32 * 8, "{name}: samples taken");
        assert_eq!((s1.spp_done, s3.spp_done), (8, 8), "{name}");
        assert_eq!(s1.rays, s3.rays, "{name}: the same rays are traced");
        let (b1, b3) = (bits(&f1), bits(&f3));
        let differing = b1.iter().zip(&b3).filter(|(a, b)| a != b).count();
        assert_eq!(
            differing, 0,
            "{name}: {differing} pixels differ between 1 and 3 threads"
        );
        let sum1: f64 = f1
            .pixels
            .iter()
            .map(|p| p.rgb_sum.iter().sum::<f64>())
            .sum();
        let sum3: f64 = f3
            .pixels
            .iter()
            .map(|p| p.rgb_sum.iter().sum::<f64>())
            .sum();
        assert_eq!(
            sum1.to_bits(),
            sum3.to_bits(),
            "{name}: total {sum1} vs {sum3}"
        );
    }
}

#[test]
fn different_seeds_give_different_images_for_every_sampler() {
    for (name, sampler) in SAMPLERS {
        let a = load(sampler, Some(1));
        let b = load(sampler, Some(2));
        assert_eq!((a.settings.seed, b.settings.seed), (1, 2));
        let (fa, _) = render_on(&a, 3);
        let (fb, _) = render_on(&b, 3);
        assert_lit(&fa, name);
        let (ba, bb) = (bits(&fa), bits(&fb));
        let differing = ba.iter().zip(&bb).filter(|(x, y)| x != y).count();
        assert!(
            differing > ba.len() / 2,
            "{name}: only {differing} of {} pixels differ between seeds 1 and 2",
            ba.len()
        );
    }
}

#[test]
fn the_scene_seed_is_the_render_seed() {
    // The seed from the file and the same seed from LoadOptions give the same image.
    let (_, sampler) = SAMPLERS[2];
    let from_file = load(sampler, None);
    let from_opts = load(&sampler.replace("\"integer seed\" 5", ""), Some(5));
    assert_eq!(from_file.settings.seed, 5);
    let (fa, _) = render_on(&from_file, 2);
    let (fb, _) = render_on(&from_opts, 2);
    assert_eq!(bits(&fa), bits(&fb));
}

/// A crop window renders exactly the pixels of the full render that it covers (pbrt-v4's
/// Film "cropwindow" and "pixelbounds": same framing, same samples).
#[test]
fn crop_window_and_pixel_bounds_render_the_same_pixels_as_the_full_image() {
    let sampler = SAMPLERS[2].1;
    let full = load(sampler, None);
    let (ff, _) = render_on(&full, 2);
    let film_line = r#"Film "rgb" "integer xresolution" 32 "integer yresolution" 32"#;
    // x: ceil(32 * 0.2) = 7 to ceil(32 * 0.75) = 24; y: 0 to ceil(32 * 0.51) = 17.
    let crops = [
        (r#""float cropwindow" [ 0.75 0.2 0 0.51 ]"#, [7, 0, 24, 17]),
        (r#""integer pixelbounds" [ 3 30 10 12 ]"#, [3, 10, 30, 12]),
    ];
    for (param, bounds) in crops {
        let src = cornell(sampler).replace(film_line, &format!("{film_line} {param}"));
        let scene = load_src(&src, "crop.pbrt");
        assert_eq!(scene.settings.pixel_bounds, bounds, "{param}");
        let (cf, stats) = render_on(&scene, 2);
        let (w, h) = (bounds[2] - bounds[0], bounds[3] - bounds[1]);
        assert_eq!((cf.width, cf.height), (w, h));
        assert_eq!(stats.samples, (w * h * 8) as u64);
        let (fb, cb) = (bits(&ff), bits(&cf));
        for y in 0..h {
            for x in 0..w {
                let full_px = fb[((y + bounds[1]) * 32 + x + bounds[0]) as usize];
                assert_eq!(
                    cb[(y * w + x) as usize],
                    full_px,
                    "{param}: pixel ({x}, {y})"
                );
            }
        }
    }
}

#[test]
fn volpath_gives_bit_identical_films_on_one_and_three_threads() {
    // The cornell box filled with chromatic fog (camera inside it) and an absorbing
    // glass sphere: delta tracking's and ratio tracking's generators are seeded from
    // the sampler and the ray, so the image does not depend on the thread count.
    let src = cornell("Sampler \"independent\" \"integer pixelsamples\" 8")
        .replace("Integrator \"path\"", "Integrator \"volpath\"")
        .replace(
            "Camera \"perspective\"",
            "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [ 0.05 0.1 0.2 ] \
             \"rgb sigma_s\" [ 0.6 0.4 0.3 ] \"float g\" 0.3\n\
             MakeNamedMedium \"ink\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [ 2 0.5 0.1 ] \
             \"rgb sigma_s\" [ 0 0 0 ]\n\
             MediumInterface \"fog\" \"fog\"\nCamera \"perspective\"",
        )
        .replace(
            "Material \"dielectric\" \"float eta\" 1.5\n",
            "Material \"dielectric\" \"float eta\" 1.5\n  MediumInterface \"ink\" \"fog\"\n",
        );
    let scene = load_src(&src, "fog.pbrt");
    assert_eq!(
        scene.settings.integrator,
        prism::scene::IntegratorKind::VolPath
    );
    assert_thread_independent(&scene, "volpath");
}

#[test]
fn lightpath_gives_bit_identical_films_on_one_and_three_threads() {
    // Light tracing splats anywhere on the film; its bands of pixel samples are added in
    // a fixed order, so the image does not depend on the thread count either. (The glass
    // sphere gives the light paths a caustic to carry.)
    let src = cornell("Sampler \"independent\" \"integer pixelsamples\" 8")
        .replace("Integrator \"path\"", "Integrator \"lightpath\"");
    let scene = load_src(&src, "lightpath.pbrt");
    assert_eq!(
        scene.settings.integrator,
        prism::scene::IntegratorKind::LightPath
    );
    let stats = assert_thread_independent(&scene, "lightpath");
    assert_eq!(
        stats.samples,
        32 * 32 * 8,
        "one light path per pixel sample"
    );
}
