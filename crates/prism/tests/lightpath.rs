//! Light tracing (`Integrator "lightpath"`) against path tracing: both integrate the same
//! paths (up to `maxdepth` scattering vertices), so on diffuse scenes they must agree
//! within noise; and light tracing renders the caustic of a glass sphere under a point
//! light, which the path tracer cannot find.
//!
//! Noise: each integrator renders the scene with 8 independent seeds; a region's mean
//! luminance is compared through the mean over seeds and its standard error from their
//! spread (the t statistic with 7 degrees of freedom: a true difference of zero exceeds 5
//! standard errors with probability 0.16 %; five regions per scene). The seeds are
//! fixed, so the test is deterministic.

use prism::scene::Scene;
use prism::spectrum::color::luminance;

use crate::common::*;

const RES: u32 = 48;

/// A closed white box with a red and a green wall, two blocks, and `lights`.
fn box_scene(integrator: &str, spp: u32, lights: &str) -> String {
    format!(
        r#"LookAt 0 0 3.9  0 0 0  0 1 0
Camera "perspective" "float fov" 39.3
Film "rgb" "integer xresolution" {RES} "integer yresolution" {RES}
PixelFilter "gaussian" "float sigma" 0.5 "float xradius" 1.5 "float yradius" 1.5
Sampler "independent" "integer pixelsamples" {spp}
Integrator "{integrator}" "integer maxdepth" 5
WorldBegin
Material "diffuse" "rgb reflectance" [0.7 0.7 0.7]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 -1 4  1 -1 4  1 -1 -1  -1 -1 -1]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 1 -1  1 1 -1  1 1 4  -1 1 4]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 -1 4  -1 1 4  1 1 4  1 -1 4]
AttributeBegin
  Material "diffuse" "rgb reflectance" [0.1 0.6 0.1]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [1 -1 -1  1 -1 4  1 1 4  1 1 -1]
AttributeEnd
AttributeBegin
  Material "diffuse" "rgb reflectance" [0.6 0.1 0.1]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 -1 4  -1 -1 -1  -1 1 -1  -1 1 4]
AttributeEnd
AttributeBegin
  Translate -0.35 -0.6 -0.3
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3  4 5 6 4 6 7  0 1 5 0 5 4  1 2 6 1 6 5  2 3 7 2 7 6  3 0 4 3 4 7]
    "point3 P" [-0.3 -0.4 -0.3  0.3 -0.4 -0.3  0.3 -0.4 0.3  -0.3 -0.4 0.3  -0.3 0.4 -0.3  0.3 0.4 -0.3  0.3 0.4 0.3  -0.3 0.4 0.3]
AttributeEnd
AttributeBegin
  Translate 0.4 -0.8 0.3
  Shape "sphere" "float radius" 0.2
AttributeEnd
{lights}
"#
    )
}

const AREA: &str = r#"AttributeBegin
  AreaLightSource "diffuse" "rgb L" [12 10 8]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-0.3 0.99 -0.3  0.3 0.99 -0.3  0.3 0.99 0.3  -0.3 0.99 0.3]
AttributeEnd"#;

const DELTA: &str = r#"LightSource "point" "point3 from" [0.3 0.7 0.2] "rgb I" [1.5 1.2 1.0]
AttributeBegin
  Translate -0.5 0.8 0.5
  LightSource "spot" "point3 from" [0 0 0] "point3 to" [0.2 -1 -0.6] "float coneangle" 35 "float conedeltaangle" 10 "rgb I" [2 2 3]
AttributeEnd"#;

/// Per-region mean luminance of `src` rendered with `seed`: the whole image and its
/// four quadrants.
fn regions(scene: &Scene, seed: u64) -> [f64; 5] {
    let film = render_seeded(scene, seed);
    let rgb = film.to_rgb(1.0);
    let mut sums = [0.0f64; 5];
    let mut counts = [0usize; 5];
    for (i, p) in rgb.iter().enumerate() {
        let (x, y) = (i as u32 % RES, i as u32 / RES);
        let q = 1 + (x >= RES / 2) as usize + 2 * (y >= RES / 2) as usize;
        let l = luminance(*p) as f64;
        for r in [0, q] {
            sums[r] += l;
            counts[r] += 1;
        }
    }
    std::array::from_fn(|r| sums[r] / counts[r] as f64)
}

/// Mean and standard error over 8 seeds, per region.
fn estimate(src: &str) -> [(f64, f64); 5] {
    let scene = scene(src);
    let runs: Vec<[f64; 5]> = (0..8).map(|s| regions(&scene, 100 + s)).collect();
    std::array::from_fn(|r| {
        let n = runs.len() as f64;
        let mean = runs.iter().map(|v| v[r]).sum::<f64>() / n;
        let var = runs.iter().map(|v| (v[r] - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, (var / n).sqrt())
    })
}

fn assert_agree(lights: &str) {
    let path = estimate(&box_scene("path", 16, lights));
    let light = estimate(&box_scene("lightpath", 16, lights));
    for (r, ((a, sa), (b, sb))) in path.iter().zip(&light).enumerate() {
        let se = (sa * sa + sb * sb).sqrt();
        assert!(
            (a - b).abs() < 5.0 * se,
            "region {r}: path {a} +- {sa}, lightpath {b} +- {sb}"
        );
        // The comparison is sharp: the noise is a small fraction of the signal.
        assert!(se < 0.02 * a, "region {r}: standard error {se} of {a}");
    }
}

#[test]
fn light_tracing_matches_path_tracing_under_an_area_light() {
    assert_agree(AREA);
}

#[test]
fn light_tracing_matches_path_tracing_under_point_and_spot_lights() {
    assert_agree(DELTA);
}

/// A glass sphere under a point light focuses it onto the floor: light tracing renders
/// the bright spot; the path tracer's shadow rays stop at the glass, so it sees a shadow.
#[test]
fn light_tracing_renders_a_caustic_the_path_tracer_cannot() {
    let src = |integrator: &str| {
        format!(
            r#"LookAt 0 2 2.5  0 0 0  0 1 0
Camera "perspective" "float fov" 40
Film "rgb" "integer xresolution" 64 "integer yresolution" 64
Sampler "independent" "integer pixelsamples" 256
Integrator "{integrator}" "integer maxdepth" 5
WorldBegin
LightSource "point" "point3 from" [0 2 0] "rgb I" [3 3 3]
Material "diffuse" "rgb reflectance" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-3 0 -3  3 0 -3  3 0 3  -3 0 3]
AttributeBegin
  Material "dielectric" "float eta" 1.5
  Translate 0 0.9 0
  Shape "sphere" "float radius" 0.4
AttributeEnd
"#
        )
    };
    let lum = |integrator: &str| {
        let scene = scene(&src(integrator));
        render_seeded(&scene, 1)
            .to_rgb(1.0)
            .iter()
            .map(|p| luminance(*p) as f64)
            .collect::<Vec<_>>()
    };
    let (path, light) = (lum("path"), lum("lightpath"));
    // The floor below the sphere, where the focus falls: project the floor point
    // (0, 0, 0) to the image (the camera looks at it: the image centre), and compare
    // with a directly lit floor point well off the sphere's shadow.
    // Mean luminance over the pixels [x0, x1) x [y0, y1).
    let at = |img: &[f64], (x0, x1): (u32, u32), (y0, y1): (u32, u32)| {
        let mut s = 0.0;
        for y in y0..y1 {
            for x in x0..x1 {
                s += img[(y * 64 + x) as usize];
            }
        }
        s / ((x1 - x0) * (y1 - y0)) as f64
    };
    let (focus, lit) = (((30, 34), (30, 34)), ((16, 48), (52, 60)));
    let (focus_light, focus_path) = (at(&light, focus.0, focus.1), at(&path, focus.0, focus.1));
    let (lit_light, lit_path) = (at(&light, lit.0, lit.1), at(&path, lit.0, lit.1));
    // Off the caustic both see the same directly lit floor.
    assert!(
        (lit_light / lit_path - 1.0).abs() < 0.1,
        "{lit_light} {lit_path}"
    );
    // In it, light tracing sees the focused light, the path tracer a shadow.
    assert!(
        focus_light > 3.0 * lit_light,
        "{focus_light} vs lit floor {lit_light}"
    );
    assert!(
        focus_path < 0.5 * lit_path,
        "{focus_path} vs lit floor {lit_path}"
    );
}

#[test]
fn lightpath_needs_a_camera_and_lights_it_can_trace() {
    let body = "WorldBegin\nLightSource \"point\" \"point3 from\" [0 1 0]\n";
    let src = format!("Camera \"orthographic\"\nIntegrator \"lightpath\"\n{body}");
    assert_error_at(&src, "Integrator", &["lightpath", "perspective camera"]);
    let src = "Integrator \"lightpath\"\nWorldBegin\nActiveTransform EndTime\nTranslate 1 0 0\nActiveTransform All\nLightSource \"point\"\n";
    assert_error_at(src, "Integrator", &["lightpath", "moving light"]);
    // Lights at infinity start light paths from the scene's disk.
    load("Integrator \"lightpath\"\nWorldBegin\nLightSource \"infinite\"\n");
    let src = "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\nMediumInterface \"fog\" \"\"\nIntegrator \"lightpath\"\nWorldBegin\nLightSource \"point\"\n";
    assert_error_at(src, "Integrator", &["lightpath", "media"]);
}
