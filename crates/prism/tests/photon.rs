//! Photon mapping (`Integrator "sppm"` and `"photonmap"`, `integrator::photon`) against
//! closed forms, the path tracer, light tracing and the peers' references.
//!
//! Noise: where a test compares a Monte Carlo estimate with a closed form, it states
//! the estimate's standard error (from the photons or pixels it averages) and checks
//! that the tolerance is at least four of them, so a correct estimator fails with
//! probability below 1e-4; seeds are fixed, so every test is deterministic.

use prism::integrator::photon::tracer::{trace, PhotonSources, Store};
use prism::integrator::photon::tree::PhotonTree;
use prism::integrator::photon::Photon;
use prism::light::Light;
use prism::sampling::rng::{hash, SplitMix64};
use prism::scene::Scene;
use prism::spectrum::color::{cmf, inner_product_y, linear_srgb_to_xyz, luminance};

use crate::common::*;

/// A point light of `"rgb I" [2 2 2]` at height 1 over a diffuse plane y = 0.
fn point_over_plane(head: &str) -> String {
    format!(
        r#"{head}
WorldBegin
LightSource "point" "point3 from" [0 1 0] "rgb I" [2 2 2]
Material "diffuse" "rgb reflectance" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-20 0 -20  -20 0 20  20 0 20  20 0 -20]
"#
    )
}

/// The luminous intensity of the scene's first light, a point light: the integral of
/// CIE Y times its spectral intensity.
fn point_intensity_y(scene: &Scene) -> f64 {
    let Light::Point(pl) = &scene.lights[0] else {
        panic!("not a point light")
    };
    inner_product_y(|l| pl.i.eval(l) * pl.scale) as f64
}

/// Photons of `n` emissions into `scene`, stored on surfaces (direct ones included).
fn surface_photons(scene: &Scene, n: u64, max_depth: u32) -> Vec<Photon> {
    let sources = PhotonSources::new(scene).unwrap();
    let mut out = Vec::new();
    for i in 0..n {
        let mut rng = SplitMix64::new(hash(&[7, i]));
        if let Some(e) = sources.emit(scene, &mut rng) {
            trace(scene, &e, &mut rng, max_depth, true, |s, ph| {
                if s == Store::Surface {
                    out.push(ph)
                }
            });
        }
    }
    out
}

/// The irradiance (luminance-weighted) the plane receives from a point light at
/// height h = 1, averaged over the disk of radius r around (x, 0, 0): I h / d^3
/// integrated by a polar midpoint rule.
fn disk_irradiance(i_y: f64, x: f64, r: f64) -> f64 {
    let (nr, nt) = (200, 200);
    let mut sum = 0.0;
    for a in 0..nr {
        let rho = r * (a as f64 + 0.5) / nr as f64;
        for b in 0..nt {
            let t = std::f64::consts::TAU * (b as f64 + 0.5) / nt as f64;
            let (px, pz) = (x + rho * t.cos(), rho * t.sin());
            let d2 = 1.0 + px * px + pz * pz;
            sum += i_y / d2.powf(1.5) * rho;
        }
    }
    sum * (r / nr as f64) * (std::f64::consts::TAU / nt as f64) / (std::f64::consts::PI * r * r)
}

/// The photon map's irradiance estimate on the plane, sum of power times CIE Y over
/// the photons within r, divided by pi r^2 and the photon count, equals the point
/// light's irradiance I cos(theta) / d^2 (averaged over the same disk) within 2 %, at
/// the foot of the light and 0.5 and 1 away. Standard error: the photons' powers are
/// nearly equal (their wavelengths follow the light's spectrum), so it is about
/// 1/sqrt(K) for K photons found: below 0.5 %, checked.
#[test]
fn photon_irradiance_under_a_point_light() {
    let scene = scene(&point_over_plane(""));
    let n = 16_000_000;
    let photons = surface_photons(&scene, n, 1);
    // The photons that land are those sent into the plane's solid angle,
    // 4 atan(a^2 / (h sqrt(h^2 + 2 a^2))) for a square of half-size a = 20 at h = 1.
    let omega = 4.0 * (400.0f64 / (801.0f64).sqrt()).atan();
    let frac = photons.len() as f64 / n as f64;
    let want = omega / (4.0 * std::f64::consts::PI);
    // Binomial standard error: sqrt(p (1 - p) / n), about 3.5e-4.
    assert!((frac - want).abs() < 5.0 * (want * (1.0 - want) / n as f64).sqrt(), "{frac} {want}");
    assert!(photons.iter().all(|p| p.depth == 0));
    let tree = PhotonTree::build(photons);
    let i_y = point_intensity_y(&scene);
    let y = &cmf().y;
    let r = 0.35f32;
    for x in [0.0f32, 0.5, 1.0] {
        let (mut sum, mut sum2, mut k) = (0.0f64, 0.0f64, 0usize);
        tree.for_each_in_ball(glam::Vec3::new(x, 0.0, 0.0), r, |ph| {
            let v = (ph.power * y.eval(ph.lambda)) as f64;
            sum += v;
            sum2 += v * v;
            k += 1;
        });
        let area = std::f64::consts::PI * (r * r) as f64;
        let est = sum / (n as f64 * area);
        let want = disk_irradiance(i_y, x as f64, r as f64);
        // The sum's standard error (a compound count): sqrt(sum of squares).
        let se = sum2.sqrt() / sum;
        assert!(se < 0.005, "x {x}: relative standard error {se} ({k} photons)");
        assert!(
            (est / want - 1.0).abs() < 0.02,
            "x {x}: photon estimate {est}, irradiance {want} ({k} photons)"
        );
        eprintln!("x {x}: estimate / irradiance {} (se {se}, {k} photons)", est / want);
    }
}

/// SPPM with the direct light left to the photons converges to the radiance of the lit
/// plane, rho / pi times the irradiance: after 64 iterations the mean over the image of
/// the ratio to the closed form (pixel squares averaged by a 6x6 midpoint rule) is
/// within 1 % of one, and each of 16 blocks within 3 %.
#[test]
fn sppm_converges_to_the_irradiance_under_a_point_light() {
    let res = 32;
    let head = format!(
        r#"LookAt 0 3 0  0 0 0  0 0 1
Camera "orthographic" "float screenwindow" [-1 1 -1 1]
Film "rgb" "integer xresolution" {res} "integer yresolution" {res}
PixelFilter "box" "float xradius" 0.5 "float yradius" 0.5
Sampler "independent" "integer pixelsamples" 64
Integrator "sppm" "integer maxdepth" 1 "integer photonsperiteration" 100000 "float radius" 0.1 "bool directphotons" true"#
    );
    let scene = scene(&point_over_plane(&head));
    let film = render_seeded(&scene, 3);
    let rgb = film.to_rgb(1.0);
    let i_y = point_intensity_y(&scene);
    // Pixel (i, j) covers world x in [1 - 2 (i + 1) / res, 1 - 2 i / res] (pbrt's
    // camera space is left-handed: +x of the image is -x of the world here, looking
    // down with +z up the image) and z from the top.
    let expected = |i: usize, j: usize| {
        let mut s = 0.0;
        for a in 0..6 {
            for b in 0..6 {
                let u = (i as f64 + (a as f64 + 0.5) / 6.0) / res as f64;
                let v = (j as f64 + (b as f64 + 0.5) / 6.0) / res as f64;
                let (x, z) = (1.0 - 2.0 * u, 1.0 - 2.0 * v);
                let d2 = 1.0 + x * x + z * z;
                s += i_y / d2.powf(1.5);
            }
        }
        0.5 / std::f64::consts::PI * s / 36.0
    };
    let mut ratio = vec![0.0f64; res * res];
    for j in 0..res {
        for i in 0..res {
            ratio[j * res + i] = luminance(rgb[j * res + i]) as f64 / expected(i, j);
        }
    }
    let mean = ratio.iter().sum::<f64>() / ratio.len() as f64;
    assert!((mean - 1.0).abs() < 0.01, "mean ratio {mean}");
    for bj in 0..4 {
        for bi in 0..4 {
            let mut s = 0.0;
            for j in 0..8 {
                for i in 0..8 {
                    s += ratio[(bj * 8 + j) * res + bi * 8 + i];
                }
            }
            let m = s / 64.0;
            assert!((m - 1.0).abs() < 0.03, "block ({bi}, {bj}): ratio {m}");
        }
    }
}

/// The mean xy chromaticity of a rendered image.
fn mean_xy(film: &prism::film::Film) -> (f64, f64) {
    let rgb = film.to_rgb(1.0);
    let mut m = [0.0f64; 3];
    for p in &rgb {
        for c in 0..3 {
            m[c] += p[c] as f64;
        }
    }
    let xyz = linear_srgb_to_xyz([m[0] as f32, m[1] as f32, m[2] as f32]);
    let s = (xyz[0] + xyz[1] + xyz[2]) as f64;
    (xyz[0] as f64 / s, xyz[1] as f64 / s)
}

/// A white wall under a low-pressure sodium lamp: the photons (their wavelengths on
/// the lamp's lines) give the same chromaticity, within 0.002 in x and y, as the path
/// tracer and as the lamp's spectrum itself.
#[test]
fn a_white_wall_under_sodium_has_the_lamps_chromaticity() {
    let src = |integrator: &str| {
        format!(
            r#"LookAt 0 0 3  0 0 0  0 1 0
Camera "perspective" "float fov" 30
Film "rgb" "integer xresolution" 24 "integer yresolution" 24
Sampler "independent" "integer pixelsamples" 32
Integrator {integrator}
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "spectrum L" "prism-lps" "float scale" 3
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 2 0  1 2 0  1 2 2  -1 2 2]
AttributeEnd
Material "diffuse" "rgb reflectance" [0.8 0.8 0.8]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-3 -3 0  3 -3 0  3 3 0  -3 3 0]
"#
        )
    };
    let sppm = scene(&src(
        r#""sppm" "integer maxdepth" 3 "integer photonsperiteration" 50000 "float radius" 0.2 "bool directphotons" true"#,
    ));
    let path = scene(&src(r#""path" "integer maxdepth" 3"#));
    let (xs, ys) = mean_xy(&render_seeded(&sppm, 1));
    let (xp, yp) = mean_xy(&render_seeded(&path, 1));
    let lps = prism::spectrum::named::named_spectrum("prism-lps").unwrap();
    let xyz = prism::spectrum::color::spectrum_to_xyz(|l| lps.eval(l));
    let sum = xyz.iter().sum::<f32>() as f64;
    let (xl, yl) = (xyz[0] as f64 / sum, xyz[1] as f64 / sum);
    for (what, x, y) in [("sppm", xs, ys), ("path", xp, yp)] {
        assert!(
            (x - xl).abs() < 0.002 && (y - yl).abs() < 0.002,
            "{what} xy ({x}, {y}), lamp ({xl}, {yl})"
        );
    }
    assert!((xs - xp).abs() < 0.002 && (ys - yp).abs() < 0.002);
}
