//! The volumetric light map (`Integrator "volmap"`, `integrator::volmap`) against the
//! single-scattering integral and the volumetric path tracer limited to one scattering
//! event.

use prism::light::Light;
use prism::scene::Scene;
use prism::spectrum::color::{inner_product_y, luminance};

use crate::common::*;

/// A box of fog [-1, 1]^2 x [-0.5, 0.5] (sigma_s 0.5, sigma_a 0.1, Henyey-Greenstein g
/// 0.3) under a point light of `"rgb I" [3 3 3]` at (0.8, 1.5, 0.5), seen by `camera`
/// with `integrator`.
fn slab(camera: &str, integrator: &str, spp: u32, res: u32) -> String {
    format!(
        r#"{camera}
Film "rgb" "integer xresolution" {res} "integer yresolution" {res}
Sampler "independent" "integer pixelsamples" {spp}
Integrator {integrator}
WorldBegin
LightSource "point" "point3 from" [0.8 1.5 0.5] "rgb I" [3 3 3]
MakeNamedMedium "fog" "string type" "homogeneous" "rgb sigma_a" [0.1 0.1 0.1] "rgb sigma_s" [0.5 0.5 0.5] "float g" 0.3
AttributeBegin
  MediumInterface "fog" ""
  Material "interface"
  Shape "trianglemesh" "integer indices" [ 0 2 1 0 3 2  4 5 6 4 6 7  0 1 5 0 5 4  2 3 7 2 7 6  1 2 6 1 6 5  0 4 7 0 7 3 ]
    "point3 P" [ -1 -1 -0.5  1 -1 -0.5  1 1 -0.5  -1 1 -0.5  -1 -1 0.5  1 -1 0.5  1 1 0.5  -1 1 0.5 ]
AttributeEnd
"#
    )
}

/// The single-scattering integral along the ray x = (x0, y0), z from 0.5 to -0.5 through
/// the slab, towards +z: the integral of T(camera) sigma_s p(theta) I / r^2 T(light) by
/// the midpoint rule (100,000 steps), in units of the light's luminous intensity.
fn single_scattering(x0: f64, y0: f64) -> f64 {
    let (sigma_s, sigma_t, g) = (0.5f64, 0.6f64, 0.3f64);
    let light = [0.8f64, 1.5, 0.5];
    let n = 100_000;
    let h = 1.0 / n as f64;
    let mut sum = 0.0;
    for k in 0..n {
        let t = (k as f64 + 0.5) * h;
        let p = [x0, y0, 0.5 - t];
        let v = [light[0] - p[0], light[1] - p[1], light[2] - p[2]];
        let r2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let r = r2.sqrt();
        let wi = [v[0] / r, v[1] / r, v[2] / r];
        // The length of the shadow ray inside the box: to where it leaves it.
        let mut exit = f64::INFINITY;
        for a in 0..3 {
            let (lo, hi) = if a == 2 { (-0.5, 0.5) } else { (-1.0, 1.0) };
            if wi[a] > 0.0 {
                exit = exit.min((hi - p[a]) / wi[a]);
            } else if wi[a] < 0.0 {
                exit = exit.min((lo - p[a]) / wi[a]);
            }
        }
        let inside = exit.min(r);
        // pbrt-v4's Henyey-Greenstein, wo = +z (towards the camera), wi towards the light.
        let cos = wi[2];
        let denom = 1.0 + g * g + 2.0 * g * cos;
        let phase = (1.0 - g * g) / (4.0 * std::f64::consts::PI * denom * denom.sqrt());
        sum += (-sigma_t * t).exp() * sigma_s * phase / r2 * (-sigma_t * inside).exp() * h;
    }
    sum
}

fn intensity_y(scene: &Scene) -> f64 {
    let Light::Point(pl) = &scene.lights[0] else {
        panic!("not a point light")
    };
    inner_product_y(|l| pl.i.eval(l) * pl.scale) as f64
}

/// The marched single scattering along rays through the slab equals the integral by
/// quadrature within 0.5 %, at three points (near the side the light shines in from, the
/// middle, the far corner). An orthographic camera with a screen window 1e-4 wide sees
/// one ray. The film's conversion of the lamp's spectrum to luminance is calibrated
/// out: the same camera renders a diffuse plane under the lamp (no fog), whose radiance
/// rho / pi I cos / r^2 is known, and the slab's ratio to the quadrature is taken
/// relative to the plane's (itself within 1 % of one). Noise, measured over 24 seeds at
/// 64 spp: 0.21 % per render at the middle point (the wavelengths' sampling; the 24
/// seeds' mean was 1.001 of a 4096-spp render, within 2.2 standard errors), so at the
/// 4096 spp used here 0.026 %, the plane's 0.021 %: four combined standard deviations
/// are 0.13 %, inside the issue's 0.5 %.
#[test]
fn the_march_equals_the_single_scattering_integral() {
    for (x0, y0) in [(0.7, 0.8), (0.0, 0.0), (-0.8, -0.8)] {
        let camera = format!(
            r#"LookAt {x0} {y0} 5  {x0} {y0} 0  0 1 0
Camera "orthographic" "float screenwindow" [-1e-4 1e-4 -1e-4 1e-4]"#
        );
        let mean = |s: &Scene| image_mean(s, 1);
        let s = scene(&slab(&camera, r#""volmap" "integer maxdepth" 1"#, 4096, 2));
        let i_y = intensity_y(&s);
        let ratio = mean(&s) / (i_y * single_scattering(x0, y0));
        // The plane z = 0 alone, rho = 0.5.
        let plane = scene(&format!(
            r#"{camera}
Film "rgb" "integer xresolution" 2 "integer yresolution" 2
Sampler "independent" "integer pixelsamples" 4096
Integrator "volmap" "integer maxdepth" 1
WorldBegin
LightSource "point" "point3 from" [0.8 1.5 0.5] "rgb I" [3 3 3]
Material "diffuse" "rgb reflectance" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-3 -3 0  3 -3 0  3 3 0  -3 3 0]
"#
        ));
        let (dx, dy, dz) = (0.8 - x0, 1.5 - y0, 0.5f64);
        let r2 = dx * dx + dy * dy + dz * dz;
        let plane_want = 0.5 / std::f64::consts::PI * i_y * dz / r2.sqrt() / r2;
        let film = mean(&plane) / plane_want;
        eprintln!("({x0}, {y0}): volmap / quadrature {ratio:.5}, the plane's {film:.5}");
        assert!((film - 1.0).abs() < 0.01, "the plane: {film}");
        assert!(
            (ratio / film - 1.0).abs() < 0.005,
            "({x0}, {y0}): {ratio} against {film}"
        );
    }
}

/// The whole slab seen in perspective: volmap against volpath with one scattering event
/// (maxdepth 1), mean luminance within 1 %. Noise, measured over four seeds: volmap at
/// 16 spp varies by 0.24 % and volpath at 1024 spp by 0.22 %, so at the 64 and 4096 spp
/// used here by 0.12 % and 0.11 %: four combined standard deviations are 0.65 %.
#[test]
fn volmap_matches_single_scattering_volpath() {
    let camera = r#"LookAt 0 0 5  0 0 0  0 1 0
Camera "perspective" "float fov" 30"#;
    let mean =
        |integrator: &str, spp: u32| image_mean(&scene(&slab(camera, integrator, spp, 32)), 1);
    let a = mean(r#""volmap" "integer maxdepth" 1"#, 64);
    let b = mean(r#""volpath" "integer maxdepth" 1"#, 4096);
    eprintln!("volmap {a:.6}, volpath {b:.6}, ratio {:.4}", a / b);
    assert!((a / b - 1.0).abs() < 0.01, "volmap {a}, volpath {b}");
}

/// The smoke plume (chromatic: sigma_s 3, 2.5, 2) under a spot light.
fn smoke(integrator: &str, spp: u32) -> String {
    let spot = r#"LightSource "spot" "point3 from" [-2 3 1] "point3 to" [0 0.6 0] "float coneangle" 25 "float conedeltaangle" 5 "blackbody I" [4500] "float scale" 30"#;
    smoke_plume(integrator, spp, spot, "3 2.5 2")
}

/// A chromatic density grid under a spot light: volmap at its default resolution
/// against volpath with one scattering event (the floor takes its direct light through
/// the smoke in both), per-pixel relMSE at most 1 % (the issue's target; it reads 9e-4,
/// volpath's own noise included) and the mean within 1 %. Noise, measured over four
/// seeds: the means vary by 0.12 % (volmap, 64 spp) and 0.06 % (volpath, 2048 spp),
/// four combined standard deviations 0.53 %; the four seeds' means were 0.9985 of
/// volpath's.
#[test]
fn volmap_renders_a_smoke_grid_as_single_scattering_volpath() {
    let a = render_seeded(&scene(&smoke(r#""volmap" "integer maxdepth" 1"#, 64)), 1).to_rgb(1.0);
    let b = render_seeded(&scene(&smoke(r#""volpath" "integer maxdepth" 1"#, 2048)), 1).to_rgb(1.0);
    let (mut e, mut la, mut lb) = (0.0f64, 0.0f64, 0.0f64);
    for (p, q) in a.iter().zip(&b) {
        for c in 0..3 {
            let (x, y) = (p[c] as f64, q[c] as f64);
            e += (x - y).powi(2) / (y * y + 0.01);
        }
        la += luminance(*p) as f64;
        lb += luminance(*q) as f64;
    }
    let rel_mse = e / (3 * a.len()) as f64;
    eprintln!("relMSE {rel_mse:.2e}, mean ratio {:.4}", la / lb);
    assert!(rel_mse < 0.01, "relMSE {rel_mse}");
    assert!((la / lb - 1.0).abs() < 0.01, "mean ratio {}", la / lb);
}

/// volmap's parameters are checked where they are written; media it cannot map are
/// refused, and lights it does not map yet are named in a warning.
#[test]
fn volmap_reports_what_it_cannot_render() {
    let res = "Integrator \"volmap\" \"integer resolution\" 1\nWorldBegin\n";
    assert_error_at(res, "\"integer resolution\"", &["resolution"]);
    let step = "Integrator \"volmap\" \"float stepsize\" -1\nWorldBegin\n";
    assert_error_at(step, "\"float stepsize\"", &["stepsize"]);
    let grid = r#"MakeNamedMedium "smoke" "string type" "rgbgrid" "integer nx" 1 "integer ny" 1 "integer nz" 1 "rgb sigma_s" [1 1 1]
MediumInterface "" "smoke"
Integrator "volmap"
WorldBegin
LightSource "point"
"#;
    assert_error_at(grid, "Integrator", &["volmap", "rgbgrid"]);
    let area = r#"MakeNamedMedium "fog" "string type" "homogeneous"
MediumInterface "" "fog"
Integrator "volmap" "integer resolution" 8 "float stepsize" 0.1
WorldBegin
AttributeBegin
  AreaLightSource "diffuse"
  Shape "sphere"
AttributeEnd
"#;
    let loaded = load(area);
    let msgs: Vec<String> = loaded.warnings.iter().map(|w| w.to_string()).collect();
    assert!(
        msgs.iter()
            .any(|m| m.contains("volmap") && m.contains("not the media")),
        "{msgs:?}"
    );
}
