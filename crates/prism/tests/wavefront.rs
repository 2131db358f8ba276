//! The wavefront integrator (`integrator::wavefront`) against `path::li`, pixel by pixel:
//! both compute the same estimator from the same random numbers, so they differ only by
//! floating-point rounding (the order of a few products and sums). Any difference in
//! what is sampled, weighted or counted (a light's pdf, an MIS weight, a Fresnel term,
//! a Russian roulette decision, a lost dimension of the sampler stream) changes whole
//! samples, by a good part of a pixel's value at these sample counts.

use crate::common::{render_seeded, scene};
use prism::film::Film;
use prism::integrator::wavefront::Wavefront;
use prism::scene::Scene;

/// A box of quads lit by `lights`, with `objects` inside, seen by `camera`.
fn room(camera: &str, sampler: &str, lights: &str, objects: &str) -> String {
    format!(
        r#"
Scale -1 1 1
LookAt 0 0 3.9  0 0 0  0 1 0
{camera}
Film "rgb" "integer xresolution" 24 "integer yresolution" 24
PixelFilter "gaussian"
{sampler}
Integrator "path" "integer maxdepth" 6
WorldBegin
MakeNamedMaterial "white" "string type" "diffuse" "rgb reflectance" [ 0.8 0.75 0.7 ]
MakeNamedMaterial "red" "string type" "diffuse" "rgb reflectance" [ 0.6 0.05 0.05 ]
MakeNamedMaterial "green" "string type" "diffuse" "rgb reflectance" [ 0.1 0.4 0.08 ]
MakeNamedMaterial "glass" "string type" "dielectric" "float eta" 1.5
NamedMaterial "white"
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 1 -1  1 1 -1  1 1 1  -1 1 1 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1 ]
AttributeBegin
  NamedMaterial "green"
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ 1 -1 -1  1 -1 1  1 1 1  1 1 -1 ]
AttributeEnd
AttributeBegin
  NamedMaterial "red"
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 1  -1 -1 -1  -1 1 -1  -1 1 1 ]
AttributeEnd
{lights}
{objects}
"#
    )
}

const PINHOLE: &str = r#"Camera "perspective" "float fov" 39.3"#;
const INDEPENDENT: &str = r#"Sampler "independent" "integer pixelsamples" 8"#;
const CEILING_LIGHT: &str = r#"
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 17 12 4 ]
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]
    "point3 P" [ -0.25 0.99 -0.2  0.25 0.99 -0.2  0.25 0.99 0.2  -0.25 0.99 0.2 ]
AttributeEnd
"#;

/// A glass octahedron (flat facets: the wavefront covers meshes without normals).
const GLASS: &str = r#"
AttributeBegin
  NamedMaterial "glass"
  Translate 0.3 -0.55 0.2
  Shape "trianglemesh" "point3 P" [ 0.4 0 0  -0.4 0 0  0 0.4 0  0 -0.4 0  0 0 0.4  0 0 -0.4 ]
    "integer indices" [ 0 2 4  2 1 4  1 3 4  3 0 4  2 0 5  1 2 5  3 1 5  0 3 5 ]
AttributeEnd
"#;

/// What the kernel has branches for: a second light of another colour and power that
/// is one-sided and faces away from part of the room (its back is seen), a two-sided
/// one, a black and a default (constant 0.5) diffuse, a wall with reversed orientation,
/// and glass with total internal reflection.
const FEATURES_LIGHTS: &str = r#"
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 6 9 14 ] "bool twosided" true
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]
    "point3 P" [ -0.9 0.6 -0.9  -0.5 0.6 -0.9  -0.5 0.6 -0.5  -0.9 0.6 -0.5 ]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 30 25 20 ] "float scale" 0.5
  ReverseOrientation
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]
    "point3 P" [ 0.5 -0.2 -0.95  0.9 -0.2 -0.95  0.9 0.2 -0.95  0.5 0.2 -0.95 ]
AttributeEnd
"#;

const FEATURES_OBJECTS: &str = r#"
AttributeBegin
  Material "diffuse" "rgb reflectance" [ 0 0 0 ]
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]
    "point3 P" [ -0.8 -0.99 0.2  -0.3 -0.99 0.2  -0.3 -0.99 0.7  -0.8 -0.99 0.7 ]
AttributeEnd
AttributeBegin
  Material "diffuse"
  ReverseOrientation
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]
    "point3 P" [ -0.7 -1 -0.6  -0.2 -1 -0.6  -0.2 -0.2 -0.3  -0.7 -0.2 -0.3 ]
AttributeEnd
"#;

/// Renders `src` with the wavefront and with `path::li` (same seed) and checks that
/// every pixel agrees to rounding; returns the wavefront's film.
fn assert_matches_path_li(src: &str, what: &str) -> Film {
    let mut s: Scene = scene(src);
    assert!(
        Wavefront::new(&s).is_some(),
        "{what}: the wavefront should cover the scene"
    );
    assert!(s.settings.wavefront, "on by default");
    let wave = render_seeded(&s, 11);
    s.settings.wavefront = false;
    let one = render_seeded(&s, 11);
    let (mut total, mut worst) = (0.0f64, 0.0f64);
    for (i, (a, b)) in wave.pixels.iter().zip(&one.pixels).enumerate() {
        assert_eq!(
            a.weight_sum, b.weight_sum,
            "{what}: pixel {i}'s filter weights"
        );
        assert_eq!(a.samples, b.samples, "{what}: pixel {i}'s sample count");
        for c in 0..3 {
            let (x, y) = (a.rgb_sum[c], b.rgb_sum[c]);
            let d = (x - y).abs() / (1.0 + y.abs());
            worst = worst.max(d);
            total += y;
        }
    }
    // Observed: below 1e-6 (the films hold sums of 8 samples of values near 1).
    assert!(
        worst < 1e-5,
        "{what}: a pixel differs by {worst:e} (relative)"
    );
    assert!(
        total > 10.0,
        "{what}: the image should be lit (sum {total})"
    );
    wave
}

#[test]
fn diffuse_room_matches_path_li() {
    assert_matches_path_li(
        &room(PINHOLE, INDEPENDENT, CEILING_LIGHT, ""),
        "diffuse room",
    );
}

#[test]
fn glass_in_the_room_matches_path_li() {
    assert_matches_path_li(&room(PINHOLE, INDEPENDENT, CEILING_LIGHT, GLASS), "glass");
}

#[test]
fn two_lights_black_default_and_reversed_surfaces_match_path_li() {
    let lights = format!("{CEILING_LIGHT}{FEATURES_LIGHTS}");
    let objects = format!("{GLASS}{FEATURES_OBJECTS}");
    assert_matches_path_li(&room(PINHOLE, INDEPENDENT, &lights, &objects), "features");
}

/// The camera is the scalar code's, one lane at a time: a thin lens works as well.
/// Smooth meshes: interpolated shading normals (the frame, the BSDF's cosines), the
/// geometric normal turned to their side (the offsets), on diffuse and glass objects.
#[test]
fn vertex_normals_match_path_li() {
    let smooth = |material: &str, at: &str| {
        format!(
            r#"
AttributeBegin
  {material}
  Translate {at}
  Shape "trianglemesh" "point3 P" [ 0.35 0 0  -0.35 0 0  0 0.35 0  0 -0.35 0  0 0 0.35  0 0 -0.35 ]
    "normal N" [ 1 0 0  -1 0 0  0 1 0  0 -1 0  0 0 1  0 0 -1 ]
    "integer indices" [ 0 2 4  2 1 4  1 3 4  3 0 4  2 0 5  1 2 5  3 1 5  0 3 5 ]
AttributeEnd
"#
        )
    };
    let objects = smooth(r#"NamedMaterial "white""#, "-0.4 -0.6 -0.2")
        + &smooth(r#"NamedMaterial "glass""#, "0.4 -0.6 0.3");
    let src = room(PINHOLE, INDEPENDENT, CEILING_LIGHT, &objects);
    assert_matches_path_li(&src, "vertex normals");
}

#[test]
fn thin_lens_camera_matches_path_li() {
    let cam = r#"Camera "perspective" "float fov" 39.3 "float lensradius" 0.08 "float focaldistance" 3.2"#;
    assert_matches_path_li(&room(cam, INDEPENDENT, CEILING_LIGHT, GLASS), "thin lens");
}

/// The lanes of a tile are refilled in a fixed order, so the film does not depend on
/// the thread count either.
#[test]
fn films_are_bit_identical_on_one_and_three_threads() {
    let s = scene(&room(PINHOLE, INDEPENDENT, CEILING_LIGHT, GLASS));
    assert!(Wavefront::new(&s).is_some());
    crate::determinism::assert_thread_independent(&s, "wavefront");
}

/// Scenes with anything the lanes do not evaluate render one path at a time.
#[test]
fn other_scenes_are_left_to_path_li() {
    let covered = room(PINHOLE, INDEPENDENT, CEILING_LIGHT, "");
    assert!(Wavefront::new(&scene(&covered)).is_some());
    // A material that no shape uses does not matter.
    let unused = r#"MakeNamedMaterial "gold" "string type" "conductor""#;
    assert!(Wavefront::new(&scene(&room(PINHOLE, INDEPENDENT, CEILING_LIGHT, unused))).is_some());
    let sphere = r#"Shape "sphere" "float radius" 0.3"#;
    let textured = r#"
Texture "checks" "spectrum" "checkerboard" "rgb tex1" [ 1 1 1 ] "rgb tex2" [ 0 0 0 ]
Material "diffuse" "texture reflectance" "checks"
Shape "trianglemesh" "integer indices" [ 0 1 2 ] "point3 P" [ 0 0 0  0.2 0 0  0 0.2 0 ]"#;
    let smooth_light = r#"AreaLightSource "diffuse" "rgb L" [ 1 1 1 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 ] "point3 P" [ 0 0 0  0.2 0 0  0 0.2 0 ]
  "normal N" [ 0 0 1  0 0 1  0 0 1 ]"#;
    let metal = r#"Material "conductor"
Shape "trianglemesh" "integer indices" [ 0 1 2 ] "point3 P" [ 0 0 0  0.2 0 0  0 0.2 0 ]"#;
    let rough_glass = r#"Material "dielectric" "float roughness" 0.3
Shape "trianglemesh" "integer indices" [ 0 1 2 ] "point3 P" [ 0 0 0  0.2 0 0  0 0.2 0 ]"#;
    let point = r#"LightSource "point" "rgb I" [ 1 1 1 ]"#;
    let sky = r#"LightSource "infinite" "rgb L" [ 0.1 0.1 0.1 ]"#;
    for (what, src) in [
        ("sphere", room(PINHOLE, INDEPENDENT, CEILING_LIGHT, sphere)),
        (
            "texture",
            room(PINHOLE, INDEPENDENT, CEILING_LIGHT, textured),
        ),
        (
            "an emitter with vertex normals",
            room(PINHOLE, INDEPENDENT, CEILING_LIGHT, smooth_light),
        ),
        (
            "conductor",
            room(PINHOLE, INDEPENDENT, CEILING_LIGHT, metal),
        ),
        (
            "rough dielectric",
            room(PINHOLE, INDEPENDENT, CEILING_LIGHT, rough_glass),
        ),
        (
            "point light",
            room(PINHOLE, INDEPENDENT, CEILING_LIGHT, point),
        ),
        (
            "infinite light",
            room(PINHOLE, INDEPENDENT, CEILING_LIGHT, sky),
        ),
        (
            "stratified sampler",
            room(PINHOLE, r#"Sampler "stratified""#, CEILING_LIGHT, ""),
        ),
        (
            "sobol sampler",
            room(PINHOLE, r#"Sampler "zsobol""#, CEILING_LIGHT, ""),
        ),
        (
            "light tracer",
            room(PINHOLE, INDEPENDENT, CEILING_LIGHT, "")
                .replace(r#"Integrator "path""#, r#"Integrator "lightpath""#),
        ),
        (
            "blackbody light",
            room(
                PINHOLE,
                INDEPENDENT,
                &CEILING_LIGHT.replace(r#""rgb L" [ 17 12 4 ]"#, r#""blackbody L" 4000"#),
                "",
            ),
        ),
    ] {
        assert!(
            Wavefront::new(&scene(&src)).is_none(),
            "{what}: the wavefront should not take this scene"
        );
    }
}
