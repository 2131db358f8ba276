//! Disks, cylinders, partial spheres and bilinear meshes through the scene builder, and
//! as emitters through the full render path.
//!
//! Emission: a diffuse floor of constant reflectance rho = 0.5 at z = 0 is seen from
//! straight above through a 1-degree field of view, so every pixel sees (to 1e-4) the
//! floor point at the origin, whose radiance with maxdepth 1 is rho E / pi for the
//! irradiance E the emitter (luminance L = 1) gives it. E has a closed form for each:
//!
//! - a disk of radius R at height h, on the axis: E = pi L R^2 / (h^2 + R^2);
//! - a spherical cap of polar half-angle t0 seen from the sphere's centre: E = pi L
//!   sin^2 t0, and half of it for phimax 180;
//! - a cylinder band of radius R from z1 to z2 around the normal: E = pi L (R^2 / (R^2 +
//!   z1^2) - R^2 / (R^2 + z2^2));
//! - a square of half-side a at height h, centred: E = 4 L (a / s) atan(a / s) with
//!   s = sqrt(a^2 + h^2) (four corner rectangles).
//!
//! Light sampling and BSDF sampling are combined by MIS, so both the samplers and their
//! pdfs are exercised. Tolerance: 4 standard errors of the image mean (from the spread
//! of the independent pixel values) plus 2e-3 relative for the RGB emitter's luminance
//! normalisation (the tables put D65 at sRGB white within 0.1%).

use glam::{Vec2, Vec3};
use prism::geometry::Ray;
use prism::light::Light;
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions, Loaded};
use prism::scene::Scene;
use prism::shape::{Analytic, ShapeRef};
use prism::spectrum::color::luminance;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::common::{grey_png, render_seeded, TempDir};

const FILE: &str = "shapes.pbrt";

fn try_load(src: &str) -> Result<Loaded, String> {
    load_str(src, FILE, Path::new("."), LoadOptions::default()).map_err(|e| e.to_string())
}

fn world(body: &str) -> Loaded {
    let src = format!("WorldBegin\n{body}\n");
    try_load(&src).unwrap_or_else(|e| panic!("scene should load, got {e}\n{src}"))
}

/// Asserts that `body` (after WorldBegin) fails at the first `needle` with an error
/// mentioning each of `mentions`.
fn assert_error_at(body: &str, needle: &str, mentions: &[&str]) {
    let src = format!("WorldBegin\n{body}\n");
    let e = match try_load(&src) {
        Ok(_) => panic!("should fail:\n{src}"),
        Err(e) => e,
    };
    let at = src.find(needle).expect("needle in source");
    let line = src[..at].matches('\n').count() + 1;
    let col = at - src[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    let prefix = format!("{FILE}:{line}:{col}: ");
    assert!(e.starts_with(&prefix), "want {prefix:?}, got {e:?}");
    for m in mentions {
        assert!(e.contains(m), "{e:?} should mention {m:?}");
    }
}

fn hit(s: &Scene, o: Vec3, d: Vec3) -> Option<prism::scene::SurfaceInteraction> {
    s.intersect(&Ray::new(o, d.normalize()), f32::INFINITY)
}

fn assert_vec(a: Vec3, b: Vec3) {
    assert!((a - b).length() < 1e-4, "expected {b:?}, got {a:?}");
}

// ---------------------------------------------------------------------------------------
// Builder
// ---------------------------------------------------------------------------------------

#[test]
fn disk_parameters_and_defaults() {
    let l = world(
        "Translate 0 0 1\nShape \"disk\" \"float height\" 0.5 \"float radius\" 2 \"float innerradius\" 1 \"float phimax\" 180\nShape \"disk\"",
    );
    let s = &l.scene;
    assert_eq!(s.shapes.analytic.len(), 2);
    assert_eq!(s.analytic_info.len(), 2);
    let d = s.shapes.analytic[0].as_disk().unwrap();
    assert_eq!(
        (d.height, d.radius, d.inner_radius),
        (0.5, 2.0, 1.0),
        "parameters"
    );
    assert!((d.phi_max - std::f32::consts::PI).abs() < 1e-6);
    assert!((d.area() - std::f32::consts::PI * 0.5 * 3.0).abs() < 1e-5);
    let d = s.shapes.analytic[1].as_disk().unwrap();
    assert_eq!((d.height, d.radius, d.inner_radius), (0.0, 1.0, 0.0));
    assert!((d.phi_max - 2.0 * std::f32::consts::PI).abs() < 1e-6);
    // The first disk is at z = 1.5 in world space, y >= 0 only, with a hole.
    let h = hit(s, Vec3::new(0.0, 1.5, 5.0), Vec3::NEG_Z).expect("hits the annulus");
    assert!((h.t - 3.5).abs() < 1e-5);
    assert_vec(h.hit.n, Vec3::Z);
    // phi = 270 degrees is cut away, and beyond the second disk's rim.
    assert!(hit(s, Vec3::new(0.0, -1.5, 5.0), Vec3::NEG_Z).is_none());
    // Through the hole to the second disk (radius 1 at z = 1).
    let h = hit(s, Vec3::new(0.0, 0.5, 5.0), Vec3::NEG_Z).expect("hits the second disk");
    assert!((h.t - 4.0).abs() < 1e-5);
}

#[test]
fn cylinder_parameters_and_defaults() {
    let l = world(
        "Shape \"cylinder\" \"float radius\" 0.5 \"float zmin\" 0 \"float zmax\" 2 \"float phimax\" 90\nShape \"cylinder\"",
    );
    let c = l.scene.shapes.analytic[0].as_cylinder().unwrap();
    assert_eq!((c.radius, c.z_min, c.z_max), (0.5, 0.0, 2.0));
    assert!((c.area() - std::f32::consts::FRAC_PI_2 * 0.5 * 2.0).abs() < 1e-5);
    let c = l.scene.shapes.analytic[1].as_cylinder().unwrap();
    assert_eq!((c.radius, c.z_min, c.z_max), (1.0, -1.0, 1.0));
    // The default cylinder is hit from outside with an outward normal.
    let h = hit(&l.scene, Vec3::new(5.0, 0.0, 0.0), Vec3::NEG_X).unwrap();
    assert!((h.t - 4.0).abs() < 1e-5);
    assert_vec(h.hit.n, Vec3::X);
}

#[test]
fn partial_sphere_parameters() {
    let l = world(
        "Shape \"sphere\" \"float radius\" 2 \"float zmin\" -1 \"float zmax\" 5 \"float phimax\" 270",
    );
    let sp = l.scene.shapes.analytic[0].as_sphere().unwrap();
    // zmax clamps to the radius, as in pbrt-v4.
    assert_eq!((sp.radius, sp.z_min, sp.z_max), (2.0, -1.0, 2.0));
    assert!(!sp.is_full());
    let want = 1.5 * std::f32::consts::PI * 2.0 * 3.0;
    assert!((sp.area() - want).abs() < 1e-4);
    // From below, the bottom (z = -2) is cut away: the ray reaches the top's inside.
    let h = hit(&l.scene, Vec3::new(0.0, 0.0, -5.0), Vec3::Z).unwrap();
    assert!((h.t - 7.0).abs() < 1e-4, "t = {}", h.t);
    assert_vec(h.hit.n, Vec3::Z);
}

#[test]
fn analytic_shapes_take_reverse_orientation_material_and_area_light() {
    let l = world(
        "Material \"diffuse\"\nAttributeBegin\nReverseOrientation\nAreaLightSource \"diffuse\" \"float power\" 10\nShape \"disk\" \"float radius\" 2\nAttributeEnd\nShape \"cylinder\"",
    );
    let s = &l.scene;
    assert_eq!(s.lights.len(), 1);
    assert_eq!(s.analytic_info[0].area_light, Some(0));
    assert_eq!(s.analytic_info[1].area_light, None);
    let Light::DiffuseArea(al) = &s.lights[0] else {
        panic!("an area light")
    };
    assert_eq!(al.shape, ShapeRef::Analytic(0));
    assert!((al.area - 4.0 * std::f32::consts::PI).abs() < 1e-5);
    let d = s.shapes.analytic[0].as_disk().unwrap();
    assert!(d.flip_normals);
    assert_eq!(d.surface(Vec3::new(0.5, 0.0, 0.0)).n, Vec3::NEG_Z);
}

#[test]
fn bilinear_planar_patch_is_two_triangles() {
    let l = world(
        "Shape \"bilinearmesh\" \"point3 P\" [ 0 0 0  2 0 0  0 1 0  2 1 0 ] \"point2 uv\" [ 0 0  1 0  0 1  1 1 ]",
    );
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let m = &l.scene.shapes.meshes[0];
    assert_eq!(m.triangle_count(), 2);
    assert!(m.n.is_empty());
    // The surface faces pbrt-v4's cross(dp/du, dp/dv) = +z, and uv is the patch's.
    let h = hit(&l.scene, Vec3::new(1.5, 0.25, 3.0), Vec3::NEG_Z).unwrap();
    assert!((h.t - 3.0).abs() < 1e-5);
    assert_vec(h.hit.n, Vec3::Z);
    assert!((h.hit.uv - Vec2::new(0.75, 0.25)).length() < 1e-5);
    // Several patches by index; ReverseOrientation flips them.
    let l = world(
        "ReverseOrientation\nShape \"bilinearmesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0  1 1 0  2 0 0  2 1 0 ] \"integer indices\" [ 0 1 2 3  1 4 3 5 ]",
    );
    let m = &l.scene.shapes.meshes[0];
    assert_eq!(m.triangle_count(), 4);
    let h = hit(&l.scene, Vec3::new(1.5, 0.5, 1.0), Vec3::NEG_Z).unwrap();
    assert_vec(h.hit.n, Vec3::NEG_Z);
}

#[test]
fn bilinear_twisted_patch_is_tessellated_with_one_warning() {
    // A saddle: p11 lifted by 1 over a unit square.
    let patch = "Shape \"bilinearmesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0  1 1 1 ] \"integer indices\" [ 0 1 2 3  0 1 2 3 ]";
    let l = world(patch);
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    let w = l.warnings[0].to_string();
    assert!(
        w.starts_with(&format!("{FILE}:2:1: ")) && w.contains("2 of 2 patches are not planar"),
        "{w}"
    );
    let m = &l.scene.shapes.meshes[0];
    assert!(m.triangle_count() > 2 * 2 * 4);
    // A ray at (u, v) = (0.3, 0.6) meets the surface near z = u v.
    let h = hit(&l.scene, Vec3::new(0.3, 0.6, 5.0), Vec3::NEG_Z).unwrap();
    assert!((5.0 - h.t - 0.18).abs() < 1e-3, "z = {}", 5.0 - h.t);
    assert!((h.hit.uv - Vec2::new(0.3, 0.6)).length() < 1e-5);
    // The shading normal is the patch's: cross(dp/du, dp/dv) = (-v, -u, 1).
    let want = Vec3::new(-0.6, -0.3, 1.0).normalize();
    assert!((h.hit.ns - want).length() < 2e-2, "{:?}", h.hit.ns);
    assert!(h.hit.n.dot(want) > 0.9);
}

#[test]
fn bilinear_power_is_per_patch_as_pbrt() {
    // pbrt-v4 gives each patch the light's "power"; prism's triangles share it.
    let light = "AreaLightSource \"diffuse\" \"float power\" 10";
    let twisted = world(&format!(
        "{light}\nShape \"bilinearmesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0  1 1 1 ]"
    ));
    let one = world(&format!(
        "{light}\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0 ]"
    ));
    let emitted = |s: &Scene| -> f64 {
        s.lights
            .iter()
            .map(|l| match l {
                Light::DiffuseArea(a) => (a.scale * a.area) as f64,
                _ => 0.0,
            })
            .sum()
    };
    assert!(twisted.scene.lights.len() > 2);
    let (a, b) = (emitted(&twisted.scene), emitted(&one.scene));
    assert!((a - b).abs() < 1e-5 * b, "{a} vs {b}");
}

#[test]
fn bad_shape_parameters_are_located_errors() {
    assert_error_at(
        "Shape \"disk\" \"float radius\" -1",
        "\"float radius\"",
        &["radius", "positive"],
    );
    assert_error_at(
        "Shape \"sphere\" \"float radius\" 0",
        "\"float radius\"",
        &["radius", "positive"],
    );
    assert_error_at(
        "Shape \"cylinder\" \"float radius\" -2",
        "\"float radius\"",
        &["radius", "positive"],
    );
    assert_error_at(
        "Shape \"disk\" \"float innerradius\" 1.5",
        "\"float innerradius\"",
        &["innerradius"],
    );
    assert_error_at(
        "Shape \"cylinder\" \"float zmin\" 1 \"float zmax\" 0",
        "\"float zmin\"",
        &["zmin", "zmax"],
    );
    assert_error_at(
        "Shape \"sphere\" \"float zmin\" 0.5 \"float zmax\" -0.5",
        "\"float zmin\"",
        &["zmin", "zmax"],
    );
    assert_error_at(
        "Shape \"sphere\" \"float zmin\" 2 \"float zmax\" 3",
        "\"float zmin\"",
        &["no surface"],
    );
    assert_error_at(
        "Shape \"disk\" \"float phimax\" 0",
        "\"float phimax\"",
        &["phimax"],
    );
    assert_error_at(
        "Shape \"cylinder\" \"float phimax\" 400",
        "\"float phimax\"",
        &["phimax"],
    );
    assert_error_at(
        "Shape \"disk\" \"float zmin\" 0",
        "\"float zmin\"",
        &["unknown parameter", "zmin"],
    );
}

#[test]
fn bad_bilinear_meshes_are_located_errors() {
    let p = "\"point3 P\" [ 0 0 0  1 0 0  0 1 0  1 1 0  2 0 0 ]";
    assert_error_at(
        &format!("Shape \"bilinearmesh\" {p} \"integer indices\" [ 0 1 2 3 4 ]"),
        "\"integer indices\"",
        &["5 indices", "multiple of 4"],
    );
    assert_error_at(
        &format!("Shape \"bilinearmesh\" {p} \"integer indices\" [ 0 1 2 5 ]"),
        "\"integer indices\"",
        &["index 5", "out of range"],
    );
    assert_error_at(
        &format!("Shape \"bilinearmesh\" {p} \"integer indices\" [ 0 1 -1 3 ]"),
        "\"integer indices\"",
        &["index -1"],
    );
    assert_error_at(
        &format!("Shape \"bilinearmesh\" {p}"),
        "Shape",
        &["indices"],
    );
    assert_error_at(
        &format!(
            "Shape \"bilinearmesh\" {p} \"integer indices\" [ 0 1 2 3 ] \"normal N\" [ 0 0 1 ]"
        ),
        "\"normal N\"",
        &["1 normals for 5 vertices"],
    );
    assert_error_at(
        "Shape \"bilinearmesh\" \"integer indices\" [ 0 1 2 3 ]",
        "Shape",
        &["P"],
    );
}

// ---------------------------------------------------------------------------------------
// Emission through the render path
// ---------------------------------------------------------------------------------------

/// The mean luminance of the floor's image under `light` (scene text after
/// WorldBegin), with its standard error.
fn floor_luminance(light: &str) -> (f64, f64) {
    let src = format!(
        r#"
LookAt 0 0 0.3  0 0 0  0 1 0
Camera "perspective" "float fov" 1
Film "rgb" "integer xresolution" 24 "integer yresolution" 24
Sampler "independent" "integer pixelsamples" 64
Integrator "path" "integer maxdepth" 1
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 1 1 1 ]
  {light}
AttributeEnd
Material "diffuse" "spectrum reflectance" [ 300 0.5  900 0.5 ]
Shape "trianglemesh" "integer indices" [ 0 1 2  0 2 3 ] "point3 P" [ -0.5 -0.5 0  0.5 -0.5 0  0.5 0.5 0  -0.5 0.5 0 ]
"#
    );
    let scene = try_load(&src).expect("scene loads").scene;
    let film = render_seeded(&scene, 11);
    let y: Vec<f64> = film
        .to_rgb(1.0)
        .iter()
        .map(|p| luminance(*p) as f64)
        .collect();
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn assert_irradiance(name: &str, light: &str, e_over_pi: f64) {
    let want = 0.5 * e_over_pi;
    let (mean, se) = floor_luminance(light);
    eprintln!("{name}: {mean:.5} +- {se:.5}, want {want:.5}");
    assert!(
        (mean - want).abs() < 4.0 * se + 2e-3 * want,
        "{name}: {mean} +- {se}, want {want}"
    );
    assert!(se < 0.01 * want, "{name}: standard error {se} too large");
}

#[test]
fn disk_light_irradiance_on_axis() {
    let (h, r) = (1.0f64, 1.0f64);
    assert_irradiance(
        "disk",
        "Translate 0 0 1\nReverseOrientation\nShape \"disk\"",
        r * r / (h * h + r * r),
    );
    // A narrower disk higher up, facing down by a rotation instead.
    let (h, r) = (2.0f64, 0.7f64);
    assert_irradiance(
        "rotated disk",
        "Translate 0 0 2\nRotate 180 1 0 0\nShape \"disk\" \"float radius\" 0.7",
        r * r / (h * h + r * r),
    );
}

#[test]
fn spherical_cap_irradiance_at_its_centre() {
    // Cap above z = 0.5 of the unit sphere: t0 = 60 degrees, sin^2 = 3/4.
    let cap = "ReverseOrientation\nShape \"sphere\" \"float zmin\" 0.5";
    assert_irradiance("cap", cap, 0.75);
    assert_irradiance("half cap", &format!("{cap} \"float phimax\" 180"), 0.375);
}

#[test]
fn cylinder_band_irradiance_on_its_axis() {
    let s2 = |z: f64| 1.0 / (1.0 + z * z);
    assert_irradiance(
        "cylinder",
        "ReverseOrientation\nShape \"cylinder\" \"float zmin\" 0.5 \"float zmax\" 1.5",
        s2(0.5) - s2(1.5),
    );
}

#[test]
fn bilinear_square_light_irradiance_at_its_centre() {
    let (a, h) = (1.0f64, 1.0f64);
    let s = (a * a + h * h).sqrt();
    assert_irradiance(
        "square",
        "ReverseOrientation\nShape \"bilinearmesh\" \"point3 P\" [ -1 -1 1  1 -1 1  -1 1 1  1 1 1 ]",
        4.0 * (a / s) * (a / s).atan() / PI,
    );
}

#[test]
fn analytic_shapes_are_in_the_scene_table() {
    let l = world("Shape \"sphere\"\nShape \"disk\"\nShape \"cylinder\"");
    let kinds: Vec<&str> = l
        .scene
        .shapes
        .analytic
        .iter()
        .map(|a| match a {
            Analytic::Sphere(_) => "sphere",
            Analytic::Disk(_) => "disk",
            Analytic::Cylinder(_) => "cylinder",
        })
        .collect();
    assert_eq!(kinds, ["sphere", "disk", "cylinder"]);
    assert_eq!(l.scene.accel.primitive_count(), 3);
}

/// pbrt-v4's alpha cut-outs: a black quad masked by an image (alpha 0 where u < 1/2, at
/// world x < 0, which pbrt's camera shows on the image's right; 1 elsewhere) hides the
/// emitter behind it only on the image's left, for camera rays and for shadow rays alike; with a constant alpha of 0.25 it lets 75 % of the light
/// through. The emitter (L = 1, facing the camera) fills the view of an orthographic
/// camera, maxdepth 1; pixels two columns away from the mask's edge are checked (the
/// box filter reaches half a pixel). A second scene lights a
/// diffuse floor (rho 0.5) through the same masked quad from a distant light straight
/// above: the floor's radiance is rho E / pi on the open half and 0 under the opaque one.
#[test]
fn alpha_cut_outs_hide_and_reveal() {
    let d = TempDir::new("alpha");
    grey_png(&d.join("mask.png"), 2, 1, &[0, 255]);
    let render_lum = |body: &str| -> (Vec<f64>, usize) {
        let src = format!(
            r#"LookAt 0 0 5  0 0 0  0 1 0
Camera "orthographic"
Film "rgb" "integer xresolution" 16 "integer yresolution" 16
PixelFilter "box"
Sampler "independent" "integer pixelsamples" 16
Integrator "path" "integer maxdepth" 1
WorldBegin
{body}
"#
        );
        let scene = load_str(&src, FILE, &d, LoadOptions::default())
            .unwrap_or_else(|e| panic!("{e}\n{src}"))
            .scene;
        let film = render_seeded(&scene, 5);
        let lum = film
            .to_rgb(1.0)
            .iter()
            .map(|c| luminance(*c) as f64)
            .collect();
        (lum, film.width as usize)
    };
    let quad = |alpha: &str, z: f32| {
        format!(
            "Shape \"trianglemesh\" {alpha} \"integer indices\" [0 1 2 0 2 3]\n\
             \"point3 P\" [-1 -1 {z}  1 -1 {z}  1 1 {z}  -1 1 {z}]\n\
             \"point2 uv\" [0 0  1 0  1 1  0 1]"
        )
    };
    let emitter = "AttributeBegin\nAreaLightSource \"diffuse\" \"rgb L\" [1 1 1]\n\
         Shape \"trianglemesh\" \"integer indices\" [0 1 2 0 2 3]\n\
         \"point3 P\" [-9 -9 -1  9 -9 -1  9 9 -1  -9 9 -1]\nAttributeEnd";
    let mask = "Texture \"m\" \"float\" \"imagemap\" \"string filename\" \"mask.png\" \
                \"string filter\" \"point\"\nMaterial \"diffuse\" \"rgb reflectance\" [0 0 0]";
    // Emission seen through the mask: 0 on the image's left, 1 on its right (alpha 0).
    let (lum, w) = render_lum(&format!(
        "{emitter}\n{mask}\n{}",
        quad("\"texture alpha\" \"m\"", 0.0)
    ));
    check_halves(&lum, w, 1.0);
    // Constant alpha 0.25: the mean over the view is 0.75 (binomial per camera ray,
    // n = 16 * 16 * 16: standard deviation 0.0068; bound 4 of them plus the emitter's
    // 2e-3 normalisation).
    let (lum, _) = render_lum(&format!(
        "{emitter}\n{mask}\n{}",
        quad("\"float alpha\" 0.25", 0.0)
    ));
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    assert!((mean - 0.75).abs() < 0.0292, "{mean}");
    // Shadows: a distant light of irradiance E = pi onto a floor at z = -1 (rho 0.5)
    // through the masked quad at z = 0. The camera, from above, sees the quad's opaque
    // half as black and the floor through the other half. Straight down, the light
    // reaches that floor through the open half (radiance 0.5); from 45 degrees over +x
    // it comes through the opaque half (a floor point at x reaches z = 0 at x + 1), so
    // the same floor is in shadow: exactly 0.
    let shadow_scene = |from: &str| {
        format!(
            "LightSource \"distant\" \"point3 from\" [{from}] \"point3 to\" [0 0 0] \
             \"rgb L\" [{pi} {pi} {pi}]\n\
             Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5]\n\
             Shape \"trianglemesh\" \"integer indices\" [0 1 2 0 2 3]\n\
             \"point3 P\" [-9 -9 -1  9 -9 -1  9 9 -1  -9 9 -1]\n{mask}\n{}",
            quad("\"texture alpha\" \"m\"", 0.0),
            pi = std::f32::consts::PI
        )
    };
    let (lum, w) = render_lum(&shadow_scene("0 0 1"));
    check_halves(&lum, w, 0.5);
    let (lum, _) = render_lum(&shadow_scene("1 0 1"));
    assert!(lum.iter().all(|&l| l == 0.0), "{lum:?}");
}

/// Pixels in columns 0-5 of a `w`-wide image must be exactly 0; those in columns 10-15
/// must have the mean `want` within 4 standard errors (from their spread: the
/// wavelength samples make each pixel's estimate noisy) plus 2e-3 relative.
fn check_halves(lum: &[f64], w: usize, want: f64) {
    let mut open = Vec::new();
    for (i, &l) in lum.iter().enumerate() {
        match i % w {
            0..=5 => assert_eq!(l, 0.0, "pixel {i}"),
            10..=15 => open.push(l),
            _ => {}
        }
    }
    let n = open.len() as f64;
    let mean = open.iter().sum::<f64>() / n;
    let var = open.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let tol = 4.0 * (var / n).sqrt() + 2e-3 * want;
    assert!((mean - want).abs() < tol, "{mean} +- {tol}, want {want}");
}

/// An alpha of 1 (the default) masks nothing; an alpha from a spectrum texture is an
/// error at the parameter.
#[test]
fn alpha_parameter_errors() {
    let tri = "\"point3 P\" [0 0 0 1 0 0 0 1 0]";
    let l = world(&format!("Shape \"trianglemesh\" \"float alpha\" 1 {tri}"));
    assert!(l
        .scene
        .shapes
        .alpha(ShapeRef::Triangle { mesh: 0, tri: 0 })
        .is_none());
    let l = world(&format!(
        "Shape \"trianglemesh\" \"float alpha\" 0.5 {tri}\nShape \"sphere\" \"float alpha\" 0.5"
    ));
    assert!(l
        .scene
        .shapes
        .alpha(ShapeRef::Triangle { mesh: 0, tri: 0 })
        .is_some());
    assert!(l.scene.shapes.alpha(ShapeRef::Analytic(0)).is_some());
    // An area light on a masked shape is masked by the same texture.
    let l = world(&format!(
        "AreaLightSource \"diffuse\"\nShape \"trianglemesh\" \"float alpha\" 0.5 {tri}"
    ));
    let Light::DiffuseArea(al) = &l.scene.lights[0] else {
        panic!("{:?}", l.scene.lights[0])
    };
    assert!(al.alpha.is_some());
    assert_error_at(
        &format!("Texture \"s\" \"spectrum\" \"constant\"\nShape \"trianglemesh\" \"texture alpha\" \"s\" {tri}"),
        "\"texture alpha\"",
        &["float texture"],
    );
}

// ---------------------------------------------------------------------------------------
// Loop subdivision surfaces
// ---------------------------------------------------------------------------------------

/// A tetrahedron's control mesh, wound clockwise seen from outside, so that pbrt's limit
/// normals (opposite the winding's right-handed normal) face out.
const TETRAHEDRON: &str = "\"point3 P\" [ 1 1 1  1 -1 -1  -1 1 -1  -1 -1 1 ] \
                           \"integer indices\" [ 0 2 1  0 1 3  0 3 2  1 2 3 ]";

#[test]
fn loopsubdiv_is_a_triangle_mesh_with_limit_normals() {
    let l = world(&format!(
        "Shape \"loopsubdiv\" \"integer levels\" 2 {TETRAHEDRON}\n\
         AttributeBegin\nTranslate 10 0 0\nReverseOrientation\n\
         Shape \"loopsubdiv\" {TETRAHEDRON} \"string scheme\" \"loop\"\nAttributeEnd"
    ));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let meshes = &l.scene.shapes.meshes;
    assert_eq!(meshes.len(), 2);
    // 4 triangles, 4^levels each; pbrt-v4's default is 3 levels.
    assert_eq!(meshes[0].triangle_count(), 4 * 16);
    assert_eq!(meshes[1].triangle_count(), 4 * 64);
    for m in meshes {
        assert_eq!(m.n.len(), m.p.len());
        assert!(m.uv.is_empty());
    }
    // From outside, the surface faces the ray. The z axis is an axis of 2-fold symmetry
    // of the tetrahedron through the middle of the edge from (1, 1, 1) to (-1, -1, 1):
    // the vertex added on that edge has its limit point on the axis, below z = 1 (the
    // limit surface is inside the control mesh), with the limit normal +z. A limit point
    // does not move with more levels, so both meshes have it.
    let h = hit(&l.scene, Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z).expect("hits the surface");
    let z = 5.0 - h.t;
    assert!(z > 0.0 && z < 1.0, "z = {z}");
    assert!(h.hit.ns.z > 0.999, "{:?}", h.hit.ns);
    assert!(h.hit.n.z > 0.8, "{:?}", h.hit.n);
    // The second is moved by the CTM and turned inside out by ReverseOrientation.
    let h = hit(&l.scene, Vec3::new(10.0, 0.0, 5.0), Vec3::NEG_Z).expect("hits the second");
    assert!(((5.0 - h.t) - z).abs() < 1e-4, "z = {} vs {z}", 5.0 - h.t);
    assert!(h.hit.ns.z < -0.999, "{:?}", h.hit.ns);
    assert!(h.hit.n.z < -0.8, "{:?}", h.hit.n);
}

/// The mean luminance of an image of a loopsubdiv tetrahedron lit by another (out of
/// view) that emits, after `light_attributes`; asserts that no sample is non-finite.
fn loopsubdiv_lit_by_loopsubdiv(light_attributes: &str) -> f32 {
    let src = format!(
        r#"
LookAt 0 0 3  0 0 0  0 1 0
Camera "perspective" "float fov" 20
Film "rgb" "integer xresolution" 24 "integer yresolution" 24
Sampler "independent" "integer pixelsamples" 16
Integrator "path" "integer maxdepth" 3
WorldBegin
AttributeBegin
  Translate 0 2 2
  {light_attributes}
  AreaLightSource "diffuse" "rgb L" [ 10 10 10 ]
  Shape "loopsubdiv" "integer levels" 1 {TETRAHEDRON}
AttributeEnd
Material "diffuse" "rgb reflectance" [ 0.5 0.5 0.5 ]
Shape "loopsubdiv" {TETRAHEDRON}
"#
    );
    let scene = try_load(&src).expect("scene loads").scene;
    // Each of the light's 16 triangles is a light.
    assert_eq!(scene.lights.len(), 16);
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: 5,
        time_limit: None,
    };
    let (film, stats) = render(&scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0, "non-finite samples");
    let rgb = film.to_rgb(1.0);
    assert!(rgb.iter().all(|p| p.iter().all(|c| c.is_finite())));
    rgb.iter().map(|p| luminance(*p)).sum::<f32>() / rgb.len() as f32
}

#[test]
fn loopsubdiv_renders_lit_by_a_loopsubdiv_light() {
    // The light emits on the side of its limit normals, outwards, and lights the
    // surface in view.
    let lit = loopsubdiv_lit_by_loopsubdiv("");
    assert!(lit > 1e-3, "mean luminance {lit}");
    // Turned inside out, it emits into itself, and nothing else is lit.
    let dark = loopsubdiv_lit_by_loopsubdiv("ReverseOrientation");
    assert_eq!(dark, 0.0);
}

#[test]
fn bad_loopsubdiv_shapes_are_located_errors() {
    let p = "\"point3 P\" [ 1 1 1  1 -1 -1  -1 1 -1  -1 -1 1 ]";
    assert_error_at(
        &format!("Shape \"loopsubdiv\" {p}"),
        "Shape",
        &["loopsubdiv", "indices"],
    );
    assert_error_at(
        "Shape \"loopsubdiv\" \"integer indices\" [ 0 1 2 ]",
        "Shape",
        &["loopsubdiv", "P"],
    );
    assert_error_at(
        &format!("Shape \"loopsubdiv\" {p} \"integer indices\" [ 0 1 2  1 0 3  0 1 3 ]"),
        "\"integer indices\"",
        &["vertices 0 and 1", "more than two triangles"],
    );
    assert_error_at(
        &format!("Shape \"loopsubdiv\" {p} \"integer indices\" [ 0 1 2  0 1 3 ]"),
        "\"integer indices\"",
        &["not consistently oriented"],
    );
    assert_error_at(
        &format!("Shape \"loopsubdiv\" {p} \"integer indices\" [ 0 1 4 ]"),
        "\"integer indices\"",
        &["index 4", "out of range"],
    );
    assert_error_at(
        &format!("Shape \"loopsubdiv\" {p} \"integer indices\" [ 0 1 2 3 ]"),
        "\"integer indices\"",
        &["multiple of 3"],
    );
    assert_error_at(
        &format!("Shape \"loopsubdiv\" {TETRAHEDRON} \"integer levels\" -1"),
        "\"integer levels\"",
        &["levels", "at least 0"],
    );
    // pbrt-v3's "nlevels" is not pbrt-v4's.
    assert_error_at(
        &format!("Shape \"loopsubdiv\" {TETRAHEDRON} \"integer nlevels\" 2"),
        "\"integer nlevels\"",
        &["unknown parameter", "nlevels"],
    );
}

/// pbrt-v4 masks an area light's emission by its shape's alpha: a two-sided emitter over
/// a diffuse floor, with the mask's alpha 0 on its half at x < 0, lights the floor as an
/// emitter of only the other half does (light samples on the masked half emit nothing,
/// and BSDF-sampled rays pass through it), and the camera above sees the same in both:
/// the emitting half, and the floor through the masked half. The floor's mean over the
/// pixel columns that see it must agree within 4 standard errors of the difference.
#[test]
fn alpha_masks_an_area_lights_emission() {
    let d = TempDir::new("alpha-light");
    grey_png(&d.join("mask.png"), 2, 1, &[0, 255]);
    let render_floor = |emitter: &str| -> (f64, f64) {
        let src = format!(
            r#"LookAt 0 0 5  0 0 0  0 1 0
Camera "orthographic"
Film "rgb" "integer xresolution" 16 "integer yresolution" 16
PixelFilter "box"
Sampler "independent" "integer pixelsamples" 64
Integrator "path" "integer maxdepth" 1
WorldBegin
Material "diffuse" "rgb reflectance" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
  "point3 P" [-9 -9 -1  9 -9 -1  9 9 -1  -9 9 -1]
Texture "m" "float" "imagemap" "string filename" "mask.png" "string filter" "point"
AttributeBegin
AreaLightSource "diffuse" "rgb L" [1 1 1] "bool twosided" true
{emitter}
AttributeEnd
"#
        );
        let scene = load_str(&src, FILE, &d, LoadOptions::default())
            .unwrap_or_else(|e| panic!("{e}\n{src}"))
            .scene;
        let film = render_seeded(&scene, 9);
        let w = film.width as usize;
        // Image columns 10-15 see x < -0.25 (pbrt's camera puts -x on the right).
        let floor: Vec<f64> = film
            .to_rgb(1.0)
            .iter()
            .enumerate()
            .filter(|(i, _)| i % w >= 10)
            .map(|(_, c)| luminance(*c) as f64)
            .collect();
        let n = floor.len() as f64;
        let mean = floor.iter().sum::<f64>() / n;
        let var = floor.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var / n)
    };
    let masked = render_floor(
        "Shape \"trianglemesh\" \"texture alpha\" \"m\" \"integer indices\" [0 1 2 0 2 3]\n\
         \"point3 P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] \"point2 uv\" [0 0  1 0  1 1  0 1]",
    );
    let half = render_floor(
        "Shape \"trianglemesh\" \"integer indices\" [0 1 2 0 2 3]\n\
         \"point3 P\" [0 -1 0  1 -1 0  1 1 0  0 1 0]",
    );
    let tol = 4.0 * (masked.1 + half.1).sqrt();
    assert!(masked.0 > 0.01, "{masked:?}");
    assert!(
        (masked.0 - half.0).abs() < tol,
        "masked {masked:?}, half {half:?}, tol {tol}"
    );
}
