//! Photon mapping (`Integrator "sppm"` and `"photonmap"`, `integrator::photon`) against
//! closed forms, the path tracer, light tracing and the peers' references.
//!
//! Noise: where a test compares a Monte Carlo estimate with a closed form, it states
//! the estimate's standard error (from the photons or pixels it averages) and checks
//! that the tolerance is at least four of them, so a correct estimator fails with
//! probability below 1e-4; seeds are fixed, so every test is deterministic.

use prism::integrator::photon::tracer::{trace, MediaStore, PhotonSources, Store};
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
            trace(
                scene,
                &e,
                &mut rng,
                max_depth,
                true,
                MediaStore::Nothing,
                |s, ph| {
                    if s == Store::Surface {
                        out.push(ph)
                    }
                },
            );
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
/// summed with their luminance weights, which vary with their wavelengths: its
/// relative standard error is sqrt(sum v^2) / sum v over the photon paths found (the
/// four photons of a path are one sample), below 0.5 % (checked), so 2 % is over four
/// of them.
#[test]
fn photon_irradiance_under_a_point_light() {
    let scene = scene(&point_over_plane(""));
    let n = 8_000_000;
    let photons = surface_photons(&scene, n, 1);
    // The photons that land are those sent into the plane's solid angle,
    // 4 atan(a^2 / (h sqrt(h^2 + 2 a^2))) for a square of half-size a = 20 at h = 1.
    let omega = 4.0 * (400.0f64 / (801.0f64).sqrt()).atan();
    let frac = photons.len() as f64 / n as f64;
    let want = omega / (4.0 * std::f64::consts::PI);
    // Binomial standard error: sqrt(p (1 - p) / n), about 3.5e-4.
    assert!(
        (frac - want).abs() < 5.0 * (want * (1.0 - want) / n as f64).sqrt(),
        "{frac} {want}"
    );
    assert!(photons.iter().all(|p| p.depth == 0));
    let tree = PhotonTree::build(photons);
    let i_y = point_intensity_y(&scene);
    let y = &cmf().y;
    let r = 0.35f32;
    for x in [0.0f32, 0.5, 1.0] {
        let (mut sum, mut sum2, mut k) = (0.0f64, 0.0f64, 0usize);
        tree.for_each_in_ball(glam::Vec3::new(x, 0.0, 0.0), r, |ph| {
            // The four photons of a path together: one sample of the estimator.
            let v: f64 = (0..4)
                .map(|i| (ph.power[i] * y.eval(ph.lambda[i])) as f64)
                .sum();
            sum += v;
            sum2 += v * v;
            k += 1;
        });
        let area = std::f64::consts::PI * (r * r) as f64;
        let est = sum / (n as f64 * area);
        let want = disk_irradiance(i_y, x as f64, r as f64);
        // The sum's standard error (a compound count): sqrt(sum of squares).
        let se = sum2.sqrt() / sum;
        assert!(
            se < 0.005,
            "x {x}: relative standard error {se} ({k} photons)"
        );
        assert!(
            (est / want - 1.0).abs() < 0.02,
            "x {x}: photon estimate {est}, irradiance {want} ({k} photons)"
        );
        eprintln!(
            "x {x}: estimate / irradiance {} (se {se}, {k} photons)",
            est / want
        );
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

/// The classic photon map ("photonmap": one map, gathered by every pixel sample) at a
/// fixed radius and from the 50 nearest photons: the radiance of the plane under the
/// point light within 2 % on average over the image (both are biased by their radius,
/// by the irradiance's curvature over the disk; the k-nearest estimate sums the k - 1
/// photons strictly inside the k-th's distance, without which it reads k / (k - 1) =
/// 2 % high).
#[test]
fn the_photon_map_estimates_the_plane_under_a_point_light() {
    let res = 32;
    for gather in [
        r#""float radius" 0.05"#,
        r#""float radius" 0.5 "integer nearest" 50"#,
    ] {
        let head = format!(
            r#"LookAt 0 3 0  0 0 0  0 0 1
Camera "orthographic" "float screenwindow" [-1 1 -1 1]
Film "rgb" "integer xresolution" {res} "integer yresolution" {res}
PixelFilter "box" "float xradius" 0.5 "float yradius" 0.5
Sampler "independent" "integer pixelsamples" 8
Integrator "photonmap" "integer maxdepth" 1 "integer photons" 1000000 "bool directphotons" true {gather}"#
        );
        let scene = scene(&point_over_plane(&head));
        let rgb = render_seeded(&scene, 3).to_rgb(1.0);
        let i_y = point_intensity_y(&scene);
        let mut sum = 0.0;
        for j in 0..res {
            for i in 0..res {
                let x = 1.0 - 2.0 * (i as f64 + 0.5) / res as f64;
                let z = 1.0 - 2.0 * (j as f64 + 0.5) / res as f64;
                let e = i_y / (1.0 + x * x + z * z).powf(1.5);
                sum += luminance(rgb[j * res + i]) as f64 / (0.5 / std::f64::consts::PI * e);
            }
        }
        let mean = sum / (res * res) as f64;
        eprintln!("photonmap {gather}: mean ratio {mean:.4}");
        assert!((mean - 1.0).abs() < 0.02, "{gather}: mean ratio {mean}");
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

/// The peer harness (`$PRISM_PEERS`, default `<repo>/../shared/peers`).
fn peers_dir() -> std::path::PathBuf {
    std::env::var_os("PRISM_PEERS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/peers")
        })
}

/// Linear RGB pixels, row-major.
type Pixels = Vec<[f32; 3]>;

/// A peer scene rendered by SPPM at 64x64 (box filter) with `iterations`, and the
/// reference box-filtered down to 64x64; None without the peer harness.
fn peer_sppm(name: &str, iterations: u32) -> Option<(Pixels, Pixels)> {
    let peers = peers_dir();
    let (file, reference) = (
        peers.join(format!("scenes/{name}.pbrt")),
        peers.join(format!("refs/{name}.exr")),
    );
    if !file.exists() || !reference.exists() {
        eprintln!(
            "skipped: no peer harness at {} (set PRISM_PEERS)",
            peers.display()
        );
        return None;
    }
    let text = std::fs::read_to_string(&file).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("Integrator") {
                "Integrator \"sppm\" \"integer maxdepth\" 8 \"integer photonsperiteration\" 100000 \"float radius\" 0.02".to_owned()
            } else if l.starts_with("PixelFilter") {
                "PixelFilter \"box\" \"float xradius\" 0.5 \"float yradius\" 0.5".to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let opts = prism::scene::builder::LoadOptions {
        spp: Some(iterations),
        resolution: Some((64, 64)),
        ..Default::default()
    };
    let scene = try_load_in(&text, &peers.join("scenes"), opts)
        .unwrap()
        .scene;
    let film = render_seeded(&scene, 0);
    let r = prism::imageio::read_exr(&reference).unwrap();
    assert_eq!((r.width, r.height), (256, 256));
    let down = (0..64 * 64)
        .map(|k| {
            let (x, y) = (k % 64, k / 64);
            let mut s = [0.0f32; 3];
            for j in 0..4 {
                for i in 0..4 {
                    let p = r.pixels[(4 * y + j) * 256 + 4 * x + i];
                    for c in 0..3 {
                        s[c] += p[c] / 16.0;
                    }
                }
            }
            s
        })
        .collect();
    Some((film.to_rgb(1.0), down))
}

/// Mean luminance ratio and relMSE of `img` to `reference` over the pixels whose
/// reference holds no emitter (luminance above 1): those pixels' partial coverage of
/// the light is anti-aliasing noise at 64 samples, and half of the image's mean.
fn compare(img: &[[f32; 3]], reference: &[[f32; 3]]) -> (f64, f64) {
    let keep: Vec<usize> = (0..img.len())
        .filter(|&i| luminance(reference[i]) < 0.5)
        .collect();
    let (mut a, mut b, mut e) = (0.0f64, 0.0f64, 0.0f64);
    for &i in &keep {
        a += luminance(img[i]) as f64;
        b += luminance(reference[i]) as f64;
        for c in 0..3 {
            let (x, y) = (img[i][c] as f64, reference[i][c] as f64);
            e += (x - y).powi(2) / (y * y + 1e-2);
        }
    }
    (a / b, e / (3 * keep.len()) as f64)
}

/// SPPM converges to Mitsuba 3's 4096-spp references of the peer Cornell box and its
/// fog-filled form: after 64 iterations of 100,000 photons the mean luminance is within
/// 1 %, and on the Cornell box the relMSE falls by more than half from 16 to 64
/// iterations (measured: 0.0075 to 0.0020, a rate of N^-0.95 while the noise still
/// dominates the radius's bias; SPPM's asymptotic rate is N^-2/3).
#[test]
fn sppm_converges_to_the_peer_references() {
    let Some((c16, reference)) = peer_sppm("cornell", 16) else {
        return;
    };
    let (c64, _) = peer_sppm("cornell", 64).unwrap();
    let (r16, e16) = compare(&c16, &reference);
    let (r64, e64) = compare(&c64, &reference);
    eprintln!("cornell: 16 iterations {r16:.4} relMSE {e16:.5}; 64: {r64:.4} relMSE {e64:.5}");
    assert!(
        (r64 - 1.0).abs() < 0.01,
        "cornell mean luminance ratio {r64}"
    );
    assert!(
        e64 < 0.5 * e16,
        "relMSE {e16} at 16 iterations, {e64} at 64"
    );
    let (f64_, fog_ref) = peer_sppm("cornell-fog", 64).unwrap();
    let (rf, ef) = compare(&f64_, &fog_ref);
    eprintln!("cornell-fog: 64 iterations {rf:.4} relMSE {ef:.5}");
    assert!(
        (rf - 1.0).abs() < 0.01,
        "cornell-fog mean luminance ratio {rf}"
    );
}

/// The same scene, seed and iterations give the same SPPM image for 1 and 3 threads
/// (photons are traced in chunks whose results are concatenated in order, and each
/// pixel's gathering sums in the photon tree's fixed order), with media too.
#[test]
fn sppm_is_thread_independent() {
    let src = r#"LookAt 0 0.5 3  0 0 0  0 1 0
Camera "perspective" "float fov" 40
Film "rgb" "integer xresolution" 24 "integer yresolution" 20
Sampler "independent" "integer pixelsamples" 3
Integrator "sppm" "integer maxdepth" 5 "integer photonsperiteration" 20000 "float radius" 0.1
MakeNamedMedium "fog" "string type" "homogeneous" "rgb sigma_a" [0.05 0.05 0.05] "rgb sigma_s" [0.3 0.3 0.3]
MediumInterface "" "fog"
WorldBegin
LightSource "spot" "point3 from" [0 2 0] "point3 to" [0 0 0] "float coneangle" 30 "rgb I" [5 5 5]
Material "diffuse" "rgb reflectance" [0.6 0.5 0.4]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-3 -1 -3  -3 -1 3  3 -1 3  3 -1 -3]
AttributeBegin
  Material "dielectric" "float eta" 1.5
  Shape "sphere" "float radius" 0.5
AttributeEnd
"#;
    let scene = scene(src);
    let render_on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_seeded(&scene, 4))
    };
    let bits = |f: &prism::film::Film| {
        f.pixels
            .iter()
            .map(|p| p.rgb_sum.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    let (a, b) = (render_on(1), render_on(3));
    assert!(a.pixels.iter().any(|p| p.rgb_sum[0] > 0.0));
    assert!(bits(&a) == bits(&b), "films differ between 1 and 3 threads");
}

/// What the photon integrators refuse, with the location of the offending directive.
#[test]
fn photon_integrators_report_what_they_cannot_render() {
    let grid = r#"MakeNamedMedium "smoke" "string type" "rgbgrid" "integer nx" 1 "integer ny" 1 "integer nz" 1 "rgb sigma_s" [1 1 1]
MediumInterface "" "smoke"
Integrator "sppm"
WorldBegin
LightSource "point"
"#;
    assert_error_at(grid, "Integrator", &["sppm", "rgbgrid"]);
    let spectral =
        "Film \"spectral\"\nIntegrator \"photonmap\"\nWorldBegin\nLightSource \"point\"\n";
    assert_error_at(spectral, "Integrator", &["photonmap", "spectral film"]);
    let moving = "Integrator \"sppm\"\nWorldBegin\nActiveTransform EndTime\nTranslate 1 0 0\nActiveTransform All\nLightSource \"point\"\n";
    assert_error_at(moving, "Integrator", &["sppm", "moving light"]);
    let radius = "Integrator \"sppm\" \"float radius\" -1\nWorldBegin\n";
    assert_error_at(radius, "\"float radius\"", &["radius", "positive"]);
    let count = "Integrator \"sppm\" \"integer photonsperiteration\" 0\nWorldBegin\n";
    assert_error_at(
        count,
        "\"integer photonsperiteration\"",
        &["photonsperiteration"],
    );
    // pbrt-v4's parameters are taken, and photonmap's are its own.
    load("Integrator \"sppm\" \"integer maxdepth\" 3 \"integer photonsperiteration\" -1 \"float radius\" 0.5 \"integer seed\" 7\nWorldBegin\n");
    load("Integrator \"photonmap\" \"integer photons\" 1000 \"float radius\" 0.5\nWorldBegin\n");
    let wrong = "Integrator \"photonmap\" \"integer photonsperiteration\" 5\nWorldBegin\n";
    assert_error_at(
        wrong,
        "\"integer photonsperiteration\"",
        &["unknown parameter"],
    );
    // prism's own: the volume estimator, the beams' share of photon paths, the final
    // gather (the photon map's only).
    load("Integrator \"sppm\" \"string volumeestimator\" \"beams\" \"integer beampaths\" 100\nWorldBegin\n");
    load("Integrator \"photonmap\" \"string volumeestimator\" \"points\" \"integer finalgather\" 16\nWorldBegin\n");
    let est = "Integrator \"sppm\" \"string volumeestimator\" \"rays\"\nWorldBegin\n";
    assert_error_at(est, "\"string volumeestimator\"", &["points", "beams"]);
    let paths = "Integrator \"sppm\" \"integer beampaths\" -2\nWorldBegin\n";
    assert_error_at(paths, "\"integer beampaths\"", &["beampaths"]);
    let fg = "Integrator \"photonmap\" \"integer finalgather\" -1\nWorldBegin\n";
    assert_error_at(fg, "\"integer finalgather\"", &["finalgather"]);
    let fg = "Integrator \"sppm\" \"integer finalgather\" 4\nWorldBegin\n";
    assert_error_at(fg, "\"integer finalgather\"", &["unknown parameter"]);
}

/// A floor, a glass ball under a point light, and `extra` (the mirror, or the mirror
/// images of everything); 64x64 pixels.
fn caustic_scene(camera: &str, integrator: &str, spp: u32, extra: &str) -> String {
    format!(
        r#"LookAt {camera}  0 1 0
Camera "perspective" "float fov" 40
Film "rgb" "integer xresolution" 64 "integer yresolution" 64
Sampler "independent" "integer pixelsamples" {spp}
Integrator {integrator}
WorldBegin
LightSource "point" "point3 from" [0 2 0] "rgb I" [3 3 3]
Material "diffuse" "rgb reflectance" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1.5 0 -3  -1.5 0 3  3 0 3  3 0 -3]
AttributeBegin
  Material "dielectric" "float eta" 1.5
  Translate 0 0.9 0
  Shape "sphere" "float radius" 0.4
AttributeEnd
{extra}
"#
    )
}

/// A glass ball's caustic seen only in a mirror. The mirror is the plane x = -1.5 (a
/// conductor of eta 0.001 and k 1000: reflectance 1 - 4e-6), and the camera looks into
/// it, away from the ball. Reflecting everything but the mirror in that plane gives a
/// world without the mirror in which the camera's image sees, directly, what the
/// camera sees in the mirror: the same floor and ball lit by the lamp and by its image
/// (the mirror lights the floor too), beside their own images. Light tracing renders
/// that world's caustic (it cannot render a caustic seen in a mirror); SPPM renders the
/// mirror scene. Their images, one flipped left to right, agree in the caustic's
/// brightness relative to the lit floor.
///
/// Noise: each is rendered with 4 seeds; the ratio's mean and standard error come from
/// their spread, and the two must agree within 4 combined standard errors (the
/// standard error is checked to be below 2 %, so a 8 % error fails).
#[test]
fn a_caustic_seen_in_a_mirror_matches_light_tracing_of_the_mirror_image() {
    let mirror = r#"AttributeBegin
  Material "conductor" "spectrum eta" [300 0.001 900 0.001] "spectrum k" [300 1000 900 1000] "float roughness" 0
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1.5 0 -3  -1.5 4 -3  -1.5 4 3  -1.5 0 3]
AttributeEnd"#;
    let images = r#"LightSource "point" "point3 from" [-3 2 0] "rgb I" [3 3 3]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-6 0 -3  -6 0 3  -1.5 0 3  -1.5 0 -3]
AttributeBegin
  Material "dielectric" "float eta" 1.5
  Translate -3 0.9 0
  Shape "sphere" "float radius" 0.4
AttributeEnd"#;
    let sppm = scene(&caustic_scene(
        "-0.5 2.5 0  -3 0 0",
        r#""sppm" "integer maxdepth" 8 "integer photonsperiteration" 25000 "float radius" 0.02"#,
        256,
        mirror,
    ));
    let light = scene(&caustic_scene(
        "-2.5 2.5 0  0 0 0",
        r#""lightpath" "integer maxdepth" 8"#,
        512,
        images,
    ));
    // Mean luminance of the caustic (the image centre, where the camera looks) and of
    // a lit stretch of floor near the top of the image, left of the ball (which light
    // tracing renders black); `flip` mirrors the columns.
    let regions = |scene: &Scene, seed: u64, flip: bool| {
        let rgb = render_seeded(scene, seed).to_rgb(1.0);
        let mean = |(x0, x1): (usize, usize), (y0, y1): (usize, usize)| {
            let mut s = 0.0;
            for y in y0..y1 {
                for x in x0..x1 {
                    let x = if flip { 63 - x } else { x };
                    s += luminance(rgb[y * 64 + x]) as f64;
                }
            }
            s / ((x1 - x0) * (y1 - y0)) as f64
        };
        (mean((29, 35), (29, 35)), mean((2, 20), (2, 10)))
    };
    let stats = |v: &[f64]| {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, (var / n).sqrt())
    };
    let (mut ra, mut rb) = (Vec::new(), Vec::new());
    for seed in 0..4 {
        let (c, l) = regions(&sppm, seed, false);
        ra.push(c / l);
        let (c, l) = regions(&light, seed, true);
        rb.push(c / l);
    }
    let ((a, sa), (b, sb)) = (stats(&ra), stats(&rb));
    let se = (sa * sa + sb * sb).sqrt();
    eprintln!("caustic / lit floor: sppm in the mirror {a:.3} +- {sa:.3}, light tracing {b:.3} +- {sb:.3}");
    // The caustic is tens of times brighter than the floor around it.
    assert!(b > 20.0, "light tracing's caustic ratio {b}");
    assert!(se < 0.02 * b, "standard error {se} of {b}");
    assert!(
        (a - b).abs() < 4.0 * se,
        "sppm {a} +- {sa}, lightpath {b} +- {sb}"
    );
}

/// Refraction of the unit direction `d` at a surface of unit normal `n` (facing the
/// side `d` arrives from) from index `n1` into `n2`; None at total internal reflection.
fn snell(d: [f64; 2], n: [f64; 2], n1: f64, n2: f64) -> Option<[f64; 2]> {
    let cos_i = -(d[0] * n[0] + d[1] * n[1]);
    let r = n1 / n2;
    let k = 1.0 - r * r * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return None;
    }
    let c = r * cos_i - k.sqrt();
    Some([r * d[0] + c * n[0], r * d[1] + c * n[1]])
}

/// Where `o + t d` meets the line through `a` and `b` (2D), as a point.
fn meet(o: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let e = [b[0] - a[0], b[1] - a[1]];
    let den = d[0] * e[1] - d[1] * e[0];
    let t = ((a[0] - o[0]) * e[1] - (a[1] - o[1]) * e[0]) / den;
    [o[0] + t * d[0], o[1] + t * d[1]]
}

/// A narrow beam from a spot light through an equilateral prism of strongly dispersive
/// glass (n = 1.60 at 450 nm, 1.50 at 650 nm, linear in between) onto a screen: the
/// photons, each refracted at its own wavelength, land where Snell's law puts the
/// beam of each colour. Each colour is rendered alone (a lamp of an 8 nm band around
/// it), and the brightness-weighted centroid of its spot on the screen is within one
/// pixel (1/64 of the 0.6-unit field) of the traced height; the two spots lie 18
/// pixels apart.
#[test]
fn a_prism_spreads_the_beam_where_snells_law_puts_each_colour() {
    let eta = |l: f64| 1.60 - 0.10 * (l - 450.0) / 200.0;
    // The prism's cross-section (x, y), extruded over z in [-0.3, 0.3].
    let (b1, b2, apex) = (
        [-0.25, -0.2],
        [0.25, -0.2],
        [0.0, -0.2 + 0.25 * 3f64.sqrt()],
    );
    let mid = [(b1[0] + apex[0]) / 2.0, (b1[1] + apex[1]) / 2.0];
    let a20 = 20f64.to_radians();
    let d0 = [a20.cos(), a20.sin()];
    let from = [mid[0] - 0.8 * d0[0], mid[1] - 0.8 * d0[1]];
    let screen_x = 1.0;
    let traced = |l: f64| {
        let n_left = [-(30f64.to_radians().cos()), 30f64.to_radians().sin()];
        let d1 = snell(d0, n_left, 1.0, eta(l)).unwrap();
        let p1 = meet(mid, d1, apex, b2);
        // Leaving through the right face, whose outward normal is (cos 30, sin 30):
        // the normal facing the arriving side points inwards.
        let n_right = [-(30f64.to_radians().cos()), -(30f64.to_radians().sin())];
        let d2 = snell(d1, n_right, eta(l), 1.0).unwrap();
        p1[1] + (screen_x - p1[0]) * d2[1] / d2[0]
    };
    let (y450, y650) = (traced(450.0), traced(650.0));
    let yc = 0.5 * (y450 + y650);
    let w = 0.3;
    let src = |band: (f64, f64)| {
        format!(
            r#"LookAt 0.9 {yc} 0  1 {yc} 0  0 1 0
Camera "orthographic" "float screenwindow" [-{w} {w} -{w} {w}]
Film "rgb" "integer xresolution" 64 "integer yresolution" 64
Sampler "independent" "integer pixelsamples" 16
Integrator "sppm" "integer maxdepth" 4 "integer photonsperiteration" 50000 "float radius" 0.004
WorldBegin
LightSource "spot" "point3 from" [{fx} {fy} 0] "point3 to" [{tx} {ty} 0] "float coneangle" 0.15 "float conedeltaangle" 0
  "spectrum I" [350 0 {l0} 0 {l1} 1 {l2} 1 {l3} 0 850 0]
AttributeBegin
  Material "diffuse" "rgb reflectance" [0.8 0.8 0.8]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [1 -1 -1  1 -1 1  1 2 1  1 2 -1]
AttributeEnd
AttributeBegin
  Material "dielectric" "spectrum eta" [350 1.65 450 1.60 650 1.50 850 1.40]
  Shape "trianglemesh" "point3 P" [{ax} {ay} -0.3  {bx} {by} -0.3  {cx} {cy} -0.3  {ax} {ay} 0.3  {bx} {by} 0.3  {cx} {cy} 0.3]
    "integer indices" [0 2 1  3 4 5  0 1 4 0 4 3  1 2 5 1 5 4  2 0 3 2 3 5]
AttributeEnd
"#,
            fx = from[0],
            fy = from[1],
            tx = mid[0],
            ty = mid[1],
            l0 = band.0 - 6.0,
            l1 = band.0 - 4.0,
            l2 = band.0 + 4.0,
            l3 = band.0 + 6.0,
            ax = b1[0],
            ay = b1[1],
            bx = b2[0],
            by = b2[1],
            cx = apex[0],
            cy = apex[1],
        )
    };
    // Pixel row j images the screen height yc + w - 2 w (j + 0.5) / 64.
    let row_of = |y: f64| ((yc + w - y) / (2.0 * w)) * 64.0 - 0.5;
    for (l, y) in [(450.0, y450), (650.0, y650)] {
        let scene = scene(&src((l, l)));
        let rgb = render_seeded(&scene, 2).to_rgb(1.0);
        let lum: Vec<f64> = rgb.iter().map(|&p| luminance(p) as f64).collect();
        let (imax, max) = lum
            .iter()
            .enumerate()
            .fold((0, 0.0), |m, (i, &v)| if v > m.1 { (i, v) } else { m });
        assert!(max > 0.0, "{l} nm: no light on the screen");
        let (jm, im) = ((imax / 64) as i64, (imax % 64) as i64);
        let (mut s, mut sj) = (0.0, 0.0);
        for j in (jm - 5).max(0)..(jm + 6).min(64) {
            for i in (im - 5).max(0)..(im + 6).min(64) {
                let v = lum[(j * 64 + i) as usize];
                if v > 0.2 * max {
                    s += v;
                    sj += v * j as f64;
                }
            }
        }
        let (got, want) = (sj / s, row_of(y));
        eprintln!("{l} nm: spot at row {got:.2}, Snell's law {want:.2} (column {im})");
        assert!(
            (got - want).abs() < 1.0,
            "{l} nm: row {got}, Snell's law {want}"
        );
        assert!((im - 32).abs() <= 1, "{l} nm: column {im}");
    }
    assert!((row_of(y450) - row_of(y650)).abs() > 15.0);
}

/// The smoke plume under a warm area light and a dim sky.
fn smoke_scene(integrator: &str, spp: u32) -> String {
    let lights = r#"LightSource "infinite" "rgb L" [ 0.10 0.12 0.16 ]
AttributeBegin
  AreaLightSource "diffuse" "blackbody L" [ 4500 ] "float scale" 14
  Translate -3.2 2.6 1.2
  Rotate 60 0 0 1
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -0.6 0 -0.6  0.6 0 -0.6  0.6 0 0.6  -0.6 0 0.6 ]
AttributeEnd"#;
    smoke_plume(integrator, spp, lights, "4 4 4")
}

/// SPPM with `params` (4 seeds) against volpath (256 spp), the mean luminance of the
/// image within 2.4 % and of its lower half within 4.4 %.
fn smoke_against_volpath(params: &str) {
    let mean = mean_luminance;
    let sppm = scene(&smoke_scene(
        &format!(r#""sppm" "integer maxdepth" 8 {params}"#),
        32,
    ));
    let vol = scene(&smoke_scene(r#""volpath" "integer maxdepth" 8"#, 256));
    let runs: Vec<prism::film::Film> = (1..5).map(|seed| render_seeded(&sppm, seed)).collect();
    let b = render_seeded(&vol, 1);
    for (what, rows, tol) in [("image", 0..32, 0.024), ("lower half", 16..32, 0.044)] {
        let ma = runs.iter().map(|a| mean(a, rows.clone())).sum::<f64>() / runs.len() as f64;
        let mb = mean(&b, rows);
        eprintln!(
            "{what}: sppm {ma:.5}, volpath {mb:.5}, ratio {:.4}",
            ma / mb
        );
        assert!(
            (ma / mb - 1.0).abs() < tol,
            "{what}: sppm {ma}, volpath {mb}"
        );
    }
}

/// A density grid (a smoke plume over a ground plane, under an area light and a sky):
/// SPPM, whose camera rays integrate the grid's density numerically, agrees with the
/// volumetric path tracer in mean luminance over the image (within 2.4 %) and over its
/// lower half, the plume and its shadow (within 4.4 %). Noise, measured over six seeds:
/// one SPPM render's means vary by 1.04 % (image) and 2.0 % (lower half), one volpath
/// render's by 0.22 % and 0.40 %; the test averages four SPPM seeds, so the tolerances
/// are four combined standard deviations (0.56 % and 1.07 %). The six seeds' means sat
/// 0.5 % and 0.3 % below volpath's.
#[test]
fn sppm_renders_a_density_grid_as_volpath_does() {
    smoke_against_volpath(r#""integer photonsperiteration" 200000 "float radius" 0.03"#);
}

/// The same with photon beams: short beams (to the next collision that delta tracking
/// finds), the scattering coefficient taken at the camera ray's point of closest
/// approach, a fifth of the photon paths leaving beams. Noise over six seeds: 0.95 %
/// and 1.7 % per render, so four combined standard deviations are 2.1 % and 3.8 %; the
/// means sat 0.3 % and 0.2 % below volpath's.
#[test]
fn photon_beams_render_a_density_grid_as_volpath_does() {
    smoke_against_volpath(
        r#""integer photonsperiteration" 200000 "float radius" 0.03 "string volumeestimator" "beams" "integer beampaths" 40000"#,
    );
}

/// A glowing gas (a homogeneous medium with emission, inside a sphere of interface, so
/// prism makes it a volume light) over a floor is a photon source: with the direct light
/// left to the photons, SPPM's floor agrees with the volumetric path tracer's (which
/// samples the gas as a volume light) in mean luminance within 4 %. (Before the photon
/// source checked that its point lay in the gas, and not just in the box around the
/// sphere, SPPM read 50 % high.) Noise, measured over six seeds: one render's floor
/// varies by 1.0 % (SPPM) and 1.5 % (volpath); the test averages four seeds of each, so
/// 4 % is over four combined standard deviations (0.9 %).
#[test]
fn an_emissive_medium_emits_photons() {
    emissive_gas_over(
        "Material \"diffuse\" \"rgb reflectance\" [0.6 0.6 0.6]",
        true,
        16,
        0.04,
    );
}

/// The same gas over a rough metal floor, with the direct light left to next-event
/// estimation: the camera sees the gas reflected in the glossy floor, where the camera
/// path (which counts the emission it crosses) and light sampling of the volume light
/// must not both count it. (Before the volume light was left out of the light samples
/// at glossy vertices, SPPM read it 1.85 times too bright.) Noise, measured over eight
/// seeds at 16 iterations: one SPPM render varies by 4.8 % (the reflection is found by
/// BSDF sampling alone), volpath's by 1.2 %; at 64 iterations (if the noise falls as
/// one over the root of the iterations) and four seeds SPPM's mean has about 1.2 %, so
/// 6 % is over four combined standard deviations (1.4 %).
#[test]
fn an_emissive_medium_seen_in_a_glossy_floor_is_counted_once() {
    emissive_gas_over(
        "Material \"conductor\" \"spectrum eta\" \"metal-Ag-eta\" \"spectrum k\" \"metal-Ag-k\" \"float roughness\" 0.2",
        false,
        64,
        0.06,
    );
}

/// A glowing gas (a homogeneous medium with emission in a sphere of interface) over a
/// floor of material `floor`, 32x24 pixels.
fn gas_scene(floor: &str, integrator: &str, spp: u32) -> String {
    format!(
        r#"LookAt 0 2.5 3  0 0 0  0 1 0
Camera "perspective" "float fov" 35
Film "rgb" "integer xresolution" 32 "integer yresolution" 24
Sampler "independent" "integer pixelsamples" {spp}
Integrator {integrator}
WorldBegin
MakeNamedMedium "gas" "string type" "homogeneous" "rgb sigma_a" [1 1 1] "rgb sigma_s" [0.5 0.5 0.5]
  "rgb Le" [4 3 2]
{floor}
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-4 0 -4  -4 0 4  4 0 4  4 0 -4]
AttributeBegin
  MediumInterface "gas" ""
  Material "interface"
  Translate 0 0.8 0
  Shape "sphere" "float radius" 0.5
AttributeEnd
"#
    )
}

/// The glowing gas over `floor`: SPPM (with `iterations`) against volpath, the floor's
/// mean luminance within `tol`.
fn emissive_gas_over(floor: &str, direct_photons: bool, iterations: u32, tol: f64) {
    let src = |integrator: &str, spp: u32| gas_scene(floor, integrator, spp);
    // The lower third of the image: floor only, in front of the gas.
    let floor_mean = |film: &prism::film::Film| mean_luminance(film, 16..24);
    let sppm = scene(&src(
        &format!(
            r#""sppm" "integer maxdepth" 3 "integer photonsperiteration" 100000 "float radius" 0.05 "bool directphotons" {direct_photons}"#
        ),
        iterations,
    ));
    assert!(sppm.lights.iter().any(|l| matches!(l, Light::Volume(_))));
    let vol = scene(&src(r#""volpath" "integer maxdepth" 3"#, 64));
    let mean = |scene: &Scene| {
        (1..5)
            .map(|s| floor_mean(&render_seeded(scene, s)))
            .sum::<f64>()
            / 4.0
    };
    let (a, b) = (mean(&sppm), mean(&vol));
    eprintln!("floor: sppm {a:.5}, volpath {b:.5}, ratio {:.4}", a / b);
    assert!(
        b > 0.0 && (a / b - 1.0).abs() < tol,
        "sppm {a}, volpath {b}"
    );
}

/// A smooth coating over a diffuse base (`coateddiffuse`, roughness 0) is a gather
/// point whose BSDF also has a specular lobe: the light it reflects specularly must take
/// the full weight (light sampling cannot find that direction). Before it did, SPPM
/// read 0.103 against path's 0.129. SPPM against path within 2 %; measured noise over
/// three seeds below 0.3 % for SPPM (the light is found by the BSDF sample and NEE) and
/// the path tracer's 1,024 samples about the same.
#[test]
fn a_smooth_coating_reflects_the_light_at_full_weight() {
    let src = |integrator: &str, spp: u32| {
        format!(
            r#"LookAt 0 1 -1  0 0 0.5  0 1 0
Camera "perspective" "float fov" 40
Film "rgb" "integer xresolution" 16 "integer yresolution" 16
Sampler "independent" "integer pixelsamples" {spp}
Integrator {integrator}
WorldBegin
AttributeBegin
Material "diffuse" "rgb reflectance" [0 0 0]
AreaLightSource "diffuse" "rgb L" [4 4 4]
Shape "trianglemesh" "integer indices" [0 2 1 0 3 2] "point3 P" [-1 2 0  -1 2 2  1 2 2  1 2 0]
AttributeEnd
Material "coateddiffuse" "rgb reflectance" [0.3 0.3 0.3] "float roughness" 0
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-50 0 -50  -50 0 50  50 0 50  50 0 -50]
"#
        )
    };
    let mean = |scene: &Scene| image_mean(scene, 1);
    let a = mean(&scene(&src(
        r#""sppm" "integer maxdepth" 5 "integer photonsperiteration" 20000 "float radius" 0.1"#,
        256,
    )));
    let b = mean(&scene(&src(r#""path" "integer maxdepth" 5"#, 1024)));
    eprintln!("coated floor: sppm {a:.5}, path {b:.5}");
    assert!((a / b - 1.0).abs() < 0.02, "sppm {a}, path {b}");
}

/// Emission from a medium counts on paths of fewer than maxdepth scattering events, as
/// in volpath: at maxdepth 1 the glowing gas lights the floor only directly. (Before,
/// SPPM counted one level deeper and read 0.244 against volpath's 0.165.)
#[test]
fn emission_from_a_medium_counts_below_maxdepth() {
    let diffuse = r#"Material "diffuse" "rgb reflectance" [0.6 0.6 0.6]"#;
    let src = |integrator: &str, spp: u32| gas_scene(diffuse, integrator, spp);
    let mean = |scene: &Scene| image_mean(scene, 1);
    let a = mean(&scene(&src(
        r#""sppm" "integer maxdepth" 1 "integer photonsperiteration" 100000 "float radius" 0.05"#,
        64,
    )));
    let b = mean(&scene(&src(r#""volpath" "integer maxdepth" 1"#, 256)));
    eprintln!("glowing gas at maxdepth 1: sppm {a:.5}, volpath {b:.5}");
    assert!((a / b - 1.0).abs() < 0.03, "sppm {a}, volpath {b}");
}

/// The render seed changes the photons as well as the camera samples (renders with
/// different seeds are independent and can be averaged).
#[test]
fn the_render_seed_changes_the_photons() {
    let s = scene(&point_over_plane(
        r#"Sampler "independent" "integer pixelsamples" 1
Integrator "sppm" "integer maxdepth" 3 "integer photonsperiteration" 5000 "float radius" 0.1 "bool directphotons" true"#,
    ));
    let stored = |seed: u64| {
        let opts = prism::render::RenderOptions {
            spp: 1,
            seed,
            time_limit: None,
        };
        let (film, stats) = prism::render::render(
            &s,
            &opts,
            &|_, _| {},
            &std::sync::atomic::AtomicBool::new(false),
        );
        (film.pixels.len(), stats.photons.unwrap().surface_photons)
    };
    // The scene's own seed is 0: rendering with seeds 0, 1 and 2 gives three photon maps.
    let (a, b, c) = (stored(0), stored(1), stored(2));
    assert!(
        a.1 != b.1 || b.1 != c.1,
        "photon counts {} {} {}",
        a.1,
        b.1,
        c.1
    );
    // And the same seed gives the same photons.
    assert_eq!(stored(1).1, b.1);
}

/// A small Cornell box with a glass ball under an area light; 32x32 pixels.
fn glass_box(integrator: &str, spp: u32) -> String {
    format!(
        r#"LookAt 0 0 3.9  0 0 0  0 1 0
Camera "perspective" "float fov" 39
Film "rgb" "integer xresolution" 32 "integer yresolution" 32
Sampler "independent" "integer pixelsamples" {spp}
Integrator {integrator}
WorldBegin
Material "diffuse" "rgb reflectance" [0.8 0.7 0.65]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1]
AttributeBegin
  Material "diffuse" "rgb reflectance" [0.6 0.05 0.05]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-1 -1 1  -1 -1 -1  -1 1 -1  -1 1 1]
AttributeEnd
AttributeBegin
  Material "diffuse" "rgb reflectance" [0.1 0.4 0.08]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [1 -1 -1  1 -1 1  1 1 1  1 1 -1]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [12 12 12]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [-0.25 0.99 -0.25  0.25 0.99 -0.25  0.25 0.99 0.25  -0.25 0.99 0.25]
AttributeEnd
AttributeBegin
  Material "dielectric" "float eta" 1.5
  Translate 0.2 -0.6 0.1
  Shape "sphere" "float radius" 0.4
AttributeEnd
"#
    )
}

/// The photon map's final gather splits the light at its gather point three ways:
/// direct light by next-event estimation, caustics (light through the ball) from the
/// caustic photons there, and everything else through gather rays to the photons at
/// the next diffuse surface (direct photons included). A glass ball in a box renders as
/// the path tracer does, with the final gather and without it, in mean luminance below
/// the light (at the light's edge 16 samples per pixel are too few for a mean) and on
/// the floor, where the ball's caustic is.
///
/// Noise, measured over six seeds: one photon-map render's mean
/// varies by 0.55 % there and by 1.0 % on the floor (with or without the final gather),
/// one path-traced render's (1024 spp) by 0.30 % and 0.47 %; the test averages two
/// photon-map seeds, so four combined standard deviations are 2.0 % and 3.4 %. The six
/// seeds' means agreed with the path tracer's within 0.3 %.
#[test]
fn the_final_gather_counts_each_path_once() {
    let lum = mean_luminance;
    let path = render_seeded(
        &scene(&glass_box(r#""path" "integer maxdepth" 8"#, 1024)),
        1,
    );
    for fg in [0, 8] {
        let pm = scene(&glass_box(
            &format!(
                r#""photonmap" "integer maxdepth" 8 "integer photons" 400000 "float radius" 0.03 "integer finalgather" {fg}"#
            ),
            16,
        ));
        let runs: Vec<prism::film::Film> = (1..3).map(|s| render_seeded(&pm, s)).collect();
        for (what, rows, tol) in [("below the light", 8..32, 0.02), ("floor", 24..32, 0.034)] {
            let a = runs.iter().map(|f| lum(f, rows.clone())).sum::<f64>() / 2.0;
            let b = lum(&path, rows);
            eprintln!(
                "final gather {fg}, {what}: photonmap {a:.5}, path {b:.5}, ratio {:.4}",
                a / b
            );
            assert!(
                (a / b - 1.0).abs() < tol,
                "final gather {fg}, {what}: {a} against {b}"
            );
        }
    }
}
