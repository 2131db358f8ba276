//! Scene-level checks of the spot, distant and infinite lights against closed forms.
//!
//! - A convex diffuse sphere of reflectance rho under a uniform infinite light L renders
//!   as rho L (it sees the whole environment and never itself), the background as L.
//! - A spot light seen from its own position on a diffuse plane: irradiance
//!   I falloff(alpha) cos^3(alpha) / d^2 at angle alpha off the axis, exactly zero
//!   outside the cone.
//! - A distant light on a diffuse plane: radiance rho E cos(theta) / pi.
//! - An image infinite light with a small bright sun: a diffuse plane's radiance is
//!   rho / pi times the map's irradiance integrated numerically; light sampling alone
//!   and cosine (BSDF) sampling alone estimate the same irradiance.
//!
//! Renders are compared through the image mean (or the mean of pixel residuals from the
//! closed form) within 4 standard errors estimated from the spread of the independent
//! pixels, and each test must resolve a 1% error. Images use grey spectra (constant
//! reflectance, grey RGB emission), whose luminance is exact.

use glam::{Vec2, Vec3};
use prism::camera::CameraSample;
use prism::imageio::{write_exr, RgbImage};
use prism::light::{EnvMapping, Light};
use prism::render::{render, RenderOptions};
use prism::sampling::warp::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use prism::sampling::Pcg32;
use prism::scene::builder::{load_str, LoadOptions};
use prism::scene::Scene;
use prism::spectrum::color::{inner_product_y, luminance};
use prism::spectrum::SampledWavelengths;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn load(src: &str, dir: &Path) -> Scene {
    load_str(src, "lights.pbrt", dir, LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene loads: {e}\n{src}"))
        .scene
}

fn load_err(src: &str) -> String {
    match load_str(src, "lights.pbrt", Path::new("."), LoadOptions::default()) {
        Ok(_) => panic!("scene should fail to load:\n{src}"),
        Err(e) => e.to_string(),
    }
}

/// Per-pixel luminance of a render.
fn render_luminance(scene: &Scene) -> Vec<f64> {
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: 11,
        time_limit: None,
    };
    let (film, stats) = render(scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0);
    film.to_rgb(1.0)
        .iter()
        .map(|&p| luminance(p) as f64)
        .collect()
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// `mean` within 4 standard errors of `want`, and the test resolving 1% of it.
fn assert_close(what: &str, (mean, se): (f64, f64), want: f64) {
    eprintln!("{what}: {mean:.6} +- {se:.6}, expected {want:.6}");
    assert!(
        (mean - want).abs() < 4.0 * se.max(1e-6 * want),
        "{what}: mean {mean}, standard error {se}, expected {want}"
    );
    assert!(se < 0.01 * want, "{what}: standard error {se} too large");
}

/// The options block; `look_at` is pbrt's nine LookAt numbers.
fn header(look_at: &str, fov: f32, spp: u32, depth: u32) -> String {
    format!(
        "LookAt {look_at}
Camera \"perspective\" \"float fov\" {fov}
Film \"rgb\" \"integer xresolution\" 32 \"integer yresolution\" 32
PixelFilter \"box\"
Sampler \"independent\" \"integer pixelsamples\" {spp}
Integrator \"path\" \"integer maxdepth\" {depth}
WorldBegin
"
    )
}

const RHO: f64 = 0.5;
const DIFFUSE: &str = r#"Material "diffuse" "spectrum reflectance" [ 300 0.5 900 0.5 ]"#;
/// The plane z = 0, facing +z.
const FLOOR: &str = r#"Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -50 -50 0  50 -50 0  50 50 0  -50 50 0 ]"#;

#[test]
fn uniform_infinite_light_on_a_convex_object() {
    let light = r#"LightSource "infinite" "rgb L" [ 0.8 0.8 0.8 ]"#;
    // The sphere fills the view (it subtends 19.5 degrees, the view 10).
    let sphere = format!(
        "{}{light}\n{DIFFUSE}\nShape \"sphere\" \"float radius\" 1\n",
        header("0 0 -3  0 0 0  0 1 0", 20.0, 16, 5)
    );
    let lum = render_luminance(&load(&sphere, Path::new(".")));
    assert_close("sphere", mean_se(&lum), RHO * 0.8);
    // Looking away from it: the environment itself.
    let away = format!(
        "{}{light}\n{DIFFUSE}\nShape \"sphere\" \"float radius\" 1\n",
        header("0 0 -3  0 0 -4  0 1 0", 20.0, 16, 5)
    );
    let lum = render_luminance(&load(&away, Path::new(".")));
    assert_close("background", mean_se(&lum), 0.8);
    // `illuminance` E: L = E / pi.
    let src = format!(
        "{}LightSource \"infinite\" \"float illuminance\" 2\n{DIFFUSE}\nShape \"sphere\" \"float radius\" 1\n",
        header("0 0 -3  0 0 0  0 1 0", 20.0, 16, 5)
    );
    let lum = render_luminance(&load(&src, Path::new(".")));
    assert_close("illuminance", mean_se(&lum), RHO * 2.0 / PI);
}

/// The camera at the spot light, looking along its axis at the floor 2 below: pixel
/// (x, y) sees the floor at angle alpha off the axis, where the irradiance is
/// I smoothstep(cos alpha) cos^3(alpha) / d^2. Each pixel's expectation (box filter:
/// the pixel's average) is integrated over 8 x 8 points through the camera.
#[test]
fn spot_light_irradiance_and_falloff() {
    let (d, i, cone, delta) = (2.0f64, 10.0f64, 20.0f64, 5.0f64);
    let src = format!(
        "{}LightSource \"spot\" \"point3 from\" [0 0 2] \"point3 to\" [0 0 0] \
         \"float coneangle\" {cone} \"float conedeltaangle\" {delta} \"float scale\" {i}\n{DIFFUSE}\n{FLOOR}\n",
        header("0 0 2  0 0 0  0 1 0", 60.0, 64, 1)
    );
    let scene = load(&src, Path::new("."));
    let lum = render_luminance(&scene);
    let (ce, cs) = (cone.to_radians().cos(), (cone - delta).to_radians().cos());
    let smooth = |c: f64| {
        let t = ((c - ce) / (cs - ce)).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let (w, h) = scene.camera.resolution();
    let (mut inner, mut ring) = (vec![], vec![]);
    for y in 0..h {
        for x in 0..w {
            let cos_at = |fx: f32, fy: f32| {
                let ray = scene.camera.generate_ray(&CameraSample {
                    p_film: Vec2::new(x as f32 + fx, y as f32 + fy),
                    p_lens: Vec2::splat(0.5),
                    time: 0.0,
                });
                (-ray.d.z as f64).clamp(0.0, 1.0)
            };
            let mut sum = 0.0;
            for k in 0..64 {
                let c = cos_at(((k % 8) as f32 + 0.5) / 8.0, ((k / 8) as f32 + 0.5) / 8.0);
                sum += RHO / PI * i * smooth(c) * c.powi(3) / (d * d) / 64.0;
            }
            // The range of cos(alpha) over the pixel, from a grid that includes its edges.
            let (mut min_c, mut max_c) = (1.0f64, 0.0f64);
            for k in 0..81 {
                let c = cos_at((k % 9) as f32 / 8.0, (k / 9) as f32 / 8.0);
                min_c = min_c.min(c);
                max_c = max_c.max(c);
            }
            let v = lum[(y * w + x) as usize];
            if max_c < ce - 1e-4 {
                assert_eq!(v, 0.0, "pixel ({x}, {y}) outside the cone is lit");
            } else if min_c > cs {
                inner.push((v - sum, sum));
            } else if min_c > ce && max_c < cs {
                ring.push((v - sum, sum));
            }
        }
    }
    for (name, px) in [("inside the cone", &inner), ("falloff", &ring)] {
        assert!(px.len() > 20, "{name}: {} pixels", px.len());
        let res: Vec<f64> = px.iter().map(|p| p.0).collect();
        let want = px.iter().map(|p| p.1).sum::<f64>() / px.len() as f64;
        let (m, se) = mean_se(&res);
        assert_close(name, (m + want, se), want);
    }
}

/// pbrt-v4 takes cos(coneangle - conedeltaangle) of a negative difference too: a 3 degree
/// cone with the default delta of 5 is at full intensity out to 2 degrees, and its
/// `power` normalisation uses that. Past twice the cone angle the falloff is clamped to
/// start on the axis instead of inverting.
#[test]
fn spot_light_delta_above_the_cone_angle_is_pbrt_v4s() {
    let spot = |cone: f32, delta: f32| {
        let src = format!(
            "WorldBegin\nLightSource \"spot\" \"float power\" 100 \"float coneangle\" {cone} \
             \"float conedeltaangle\" {delta} \"blackbody I\" 3000"
        );
        let scene = load(&src, Path::new("."));
        let Light::Spot(s) = &scene.lights[0] else {
            panic!("a spot light")
        };
        s.clone()
    };
    let s = spot(3.0, 5.0);
    assert_eq!(s.cos_falloff_start, 2f32.to_radians().cos());
    assert_eq!(s.cos_falloff_end, 3f32.to_radians().cos());
    let (cs, ce) = (2f64.to_radians().cos(), 3f64.to_radians().cos());
    let k = 2.0 * PI * ((1.0 - cs) + (cs - ce) / 2.0);
    let phi = s.scale as f64 * inner_product_y(|l| s.i.eval(l)) as f64 * k;
    // 1 - cos(2 degrees) in f32 keeps about 4 digits; the clamped start (0 degrees)
    // would give 144.
    assert!((phi - 100.0).abs() < 0.1, "{phi}");
    let s = spot(2.0, 5.0);
    assert_eq!(s.cos_falloff_start, 1.0);
}

#[test]
fn spot_light_power_is_pbrt_v4s() {
    let src = r#"WorldBegin
LightSource "spot" "float power" 100 "float coneangle" 40 "float conedeltaangle" 10 "blackbody I" 3000"#;
    let scene = load(src, Path::new("."));
    let Light::Spot(s) = &scene.lights[0] else {
        panic!("a spot light")
    };
    // Luminous power: scale * integral(Y I) * 2 pi ((1 - cos 30) + (cos 30 - cos 40) / 2).
    let (cs, ce) = (30f64.to_radians().cos(), 40f64.to_radians().cos());
    let k = 2.0 * PI * ((1.0 - cs) + (cs - ce) / 2.0);
    let phi = s.scale as f64 * inner_product_y(|l| s.i.eval(l)) as f64 * k;
    assert!((phi - 100.0).abs() < 1e-3, "{phi}");
}

#[test]
fn distant_light_on_a_diffuse_plane() {
    let cos = 1.0 / 3f64.sqrt();
    for (params, e) in [
        (r#""float illuminance" 3"#, 3.0),
        (r#""blackbody L" 5000 "float scale" 2"#, 2.0),
    ] {
        let src = format!(
            "{}LightSource \"distant\" \"point3 from\" [1 1 1] \"point3 to\" [0 0 0] {params}\n{DIFFUSE}\n{FLOOR}\n",
            header("0 0 2  0 0 0  0 1 0", 30.0, 16, 3)
        );
        let lum = render_luminance(&load(&src, Path::new(".")));
        assert_close(params, mean_se(&lum), RHO * e * cos / PI);
    }
}

/// A grey sky map: 0.3 + 0.5 max(z, 0) plus a sun of 100 within ~5.7 degrees of `sun`.
fn sky_map(w: u32, h: u32, mapping: EnvMapping, sun: Vec3) -> RgbImage {
    let pixels = (0..w * h)
        .map(|i| {
            let uv = Vec2::new(
                ((i % w) as f32 + 0.5) / w as f32,
                ((i / w) as f32 + 0.5) / h as f32,
            );
            let (d, _) = mapping.uv_to_dir(uv);
            let v = 0.3 + 0.5 * d.z.max(0.0) + if d.dot(sun) > 0.995 { 100.0 } else { 0.0 };
            [v; 3]
        })
        .collect();
    RgbImage {
        width: w,
        height: h,
        pixels,
    }
}

/// The map's irradiance on a light-space surface with normal +z: each pixel's grey
/// value times its cosine-weighted solid angle, integrated over 16 x 16 sub-cells.
fn map_irradiance(img: &RgbImage, mapping: EnvMapping) -> f64 {
    let (w, h, k) = (img.width as usize, img.height as usize, 16usize);
    let mut e = 0.0;
    for y in 0..h * k {
        let omega = mapping.pixel_solid_angle(y, w * k, h * k);
        for x in 0..w * k {
            let uv = Vec2::new(
                (x as f32 + 0.5) / (w * k) as f32,
                (y as f32 + 0.5) / (h * k) as f32,
            );
            let (d, _) = mapping.uv_to_dir(uv);
            e += img.pixels[(y / k) * w + x / k][0] as f64 * (d.z.max(0.0) as f64) * omega;
        }
    }
    e
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("prism-lights-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An equal-area and a lat-long map (the latter with `Rotate -90 1 0 0`, so light-space
/// +z is world +y, lighting a plane facing +y): the rendered plane has radiance
/// rho E / pi; E is also estimated on the scene's light by light sampling alone and by
/// cosine sampling alone.
#[test]
fn image_infinite_light_on_a_diffuse_plane() {
    let dir = temp_dir("image");
    let sun = Vec3::new(0.5, 0.2, 0.8).normalize();
    let cases = [
        (
            64,
            64,
            EnvMapping::EqualArea,
            "",
            "",
            FLOOR,
            "0 0 2  0 0 0  0 1 0",
        ),
        (
            128,
            64,
            EnvMapping::Equirect,
            r#""string mapping" "equirect""#,
            "Rotate -90 1 0 0",
            r#"Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -50 0 -50  -50 0 50  50 0 50  50 0 -50 ]"#,
            "0 2 0  0 0 0  0 0 1",
        ),
        (
            128,
            64,
            EnvMapping::Equirect,
            "",
            "",
            FLOOR,
            "0 0 2  0 0 0  0 1 0",
        ),
    ];
    for (i, (w, h, mapping, param, rotate, plane, eye)) in cases.into_iter().enumerate() {
        let img = sky_map(w, h, mapping, sun);
        let file = format!("sky{i}.exr");
        write_exr(&dir.join(&file), &img).unwrap();
        let e = map_irradiance(&img, mapping);
        let src = format!(
            "{}AttributeBegin\n{rotate}\nLightSource \"infinite\" \"string filename\" \"{file}\" {param}\nAttributeEnd\n{DIFFUSE}\n{plane}\n",
            header(eye, 40.0, 64, 1)
        );
        let scene = load(&src, &dir);
        let lum = render_luminance(&scene);
        assert_close(&format!("{mapping:?} render"), mean_se(&lum), RHO * e / PI);

        // The light alone, at the wavelengths' average: irradiance on the plane.
        let n = if rotate.is_empty() { Vec3::Z } else { Vec3::Y };
        let light = &scene.lights[0];
        let lambda = SampledWavelengths::sample_visible(0.37);
        let frame = prism::geometry::Frame::from_z(n);
        let mut rng = Pcg32::new(2, 5);
        let (mut by_light, mut by_bsdf) = (vec![], vec![]);
        for _ in 0..1_000_000 {
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let ls = light.sample_li(
                &scene.shapes,
                Vec3::ZERO,
                Vec3::ZERO,
                u,
                &lambda,
                false,
                0.0,
            );
            by_light.push(match ls {
                Some(s) => s.l.average() as f64 * n.dot(s.wi).max(0.0) as f64 / s.pdf as f64,
                None => 0.0,
            });
            let wb = frame.from_local(sample_cosine_hemisphere(u));
            let pb = cosine_hemisphere_pdf(n.dot(wb)) as f64;
            by_bsdf.push(if pb > 0.0 {
                light.le(wb, &lambda).average() as f64 * n.dot(wb) as f64 / pb
            } else {
                0.0
            });
        }
        // Both estimate E times the spectral radiance per unit grey value at lambda.
        let unit = {
            let grey = light.le(n, &lambda).average() as f64;
            // Every pixel is grey, so the spectrum per unit grey value is the zenith's.
            let (zenith_uv, _) = mapping.dir_to_uv(Vec3::Z);
            let (px, py) = mapping.pixel(zenith_uv, w as usize, h as usize);
            grey / img.pixels[py * w as usize + px][0] as f64
        };
        assert_close(
            &format!("{mapping:?} light sampling"),
            mean_se(&by_light),
            e * unit,
        );
        assert_close(
            &format!("{mapping:?} BSDF sampling"),
            mean_se(&by_bsdf),
            e * unit,
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn infinite_light_errors() {
    let dir = temp_dir("errors");
    write_exr(
        &dir.join("wide.exr"),
        &RgbImage {
            width: 6,
            height: 2,
            pixels: vec![[1.0; 3]; 12],
        },
    )
    .unwrap();
    let path = dir.join("wide.exr");
    let p = path.display();
    for (body, needle) in [
        (
            format!(r#"LightSource "infinite" "string filename" "{p}""#),
            "neither square",
        ),
        (
            format!(
                r#"LightSource "infinite" "string filename" "{p}" "string mapping" "equalarea""#
            ),
            "must be square",
        ),
        (
            format!(r#"LightSource "infinite" "string filename" "{p}" "string mapping" "cube""#),
            "unknown environment mapping \"cube\"",
        ),
        (
            format!(r#"LightSource "infinite" "string filename" "{p}" "rgb L" [1 1 1]"#),
            "cannot both",
        ),
        (
            r#"LightSource "infinite" "point3 portal" [0 0 0 1 0 0 1 1 0 0 1 0]"#.to_string(),
            "\"portal\" is not supported",
        ),
        (
            r#"LightSource "infinite" "string filename" "missing.exr""#.to_string(),
            "missing.exr",
        ),
        (
            r#"LightSource "infinite" "string mapping" "equirect""#.to_string(),
            "unknown parameter \"string mapping\"",
        ),
        (
            r#"LightSource "spot" "float conedelta" 3"#.to_string(),
            "unknown parameter \"float conedelta\"",
        ),
        (
            r#"LightSource "distant" "point3 from" [1 1 1] "point3 to" [1 1 1]"#.to_string(),
            "\"from\" equals \"to\"",
        ),
    ] {
        let e = load_err(&format!("WorldBegin\n{body}\n"));
        assert!(e.contains(needle), "{e}");
        assert!(e.starts_with("lights.pbrt:2:"), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
