//! Textures through the scene builder: each `Texture` class, texture-valued material
//! parameters, the errors for bad references and files, and a render of an
//! image-textured quad.

use glam::{Vec2, Vec3};
use prism::material::{ConductorSpectra, Material};
use prism::scene::builder::{load_str, LoadOptions, Loaded};
use prism::spectrum::SampledWavelengths;
use prism::texture::{FloatTexture, SpectrumTexture, TextureEvalContext};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::common::{grey_png, render_seeded};

const FILE: &str = "t.pbrt";
const TRI: &str = r#"Shape "trianglemesh" "point3 P" [ 0 0 0  1 0 0  0 1 0 ]"#;

/// A fresh directory for this test's image files.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("prism-textures-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes an 8-bit RGB PNG of `w` x `h` pixels (row-major from the top).
fn png(dir: &Path, name: &str, w: u32, h: u32, bytes: &[u8]) {
    image::save_buffer_with_format(
        dir.join(name),
        bytes,
        w,
        h,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .unwrap();
}

fn try_world(body: &str, base: &Path) -> Result<Loaded, String> {
    load_str(
        &format!("WorldBegin\n{body}\n"),
        FILE,
        base,
        LoadOptions::default(),
    )
    .map_err(|e| e.to_string())
}

fn world(body: &str, base: &Path) -> Loaded {
    try_world(body, base).unwrap_or_else(|e| panic!("scene should load: {e}\n{body}"))
}

fn err(body: &str, base: &Path) -> String {
    match try_world(body, base) {
        Ok(_) => panic!("scene should fail:\n{body}"),
        Err(e) => e,
    }
}

fn ctx(uv: Vec2) -> TextureEvalContext {
    TextureEvalContext {
        p: Vec3::new(uv.x, uv.y, 0.0),
        n: Vec3::Z,
        uv,
    }
}

fn lambda() -> SampledWavelengths {
    SampledWavelengths::sample_visible(0.37)
}

/// The diffuse reflectance texture of the first mesh.
fn reflectance(l: &Loaded) -> SpectrumTexture {
    match &l.scene.materials[l.scene.mesh_info[0].material as usize] {
        Material::Diffuse { reflectance } => reflectance.clone(),
        m => panic!("diffuse expected, got {m:?}"),
    }
}

/// Evaluates a grey spectrum texture (all four wavelengths must agree).
fn grey(t: &SpectrumTexture, uv: Vec2) -> f32 {
    let v = t.evaluate(&ctx(uv), &lambda());
    for i in 1..4 {
        assert!((v[i] - v[0]).abs() < 1e-4, "not grey: {v:?}");
    }
    v[0]
}

fn srgb_decode(b: u8) -> f32 {
    let v = b as f32 / 255.0;
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn constant_scale_and_mix_textures() {
    let d = Path::new(".");
    let l = world(
        &format!(
            "Texture \"a\" \"spectrum\" \"constant\" \"rgb value\" [0.2 0.2 0.2]\n\
             Texture \"s\" \"float\" \"constant\" \"float value\" 0.5\n\
             Texture \"b\" \"spectrum\" \"scale\" \"texture tex\" \"a\" \"texture scale\" \"s\"\n\
             Texture \"m\" \"spectrum\" \"mix\" \"texture tex1\" \"a\" \"rgb tex2\" [0.6 0.6 0.6] \"float amount\" 0.25\n\
             Material \"diffuse\" \"texture reflectance\" \"b\"\n{TRI}\n\
             Material \"diffuse\" \"texture reflectance\" \"m\"\n{TRI}"
        ),
        d,
    );
    assert!((grey(&reflectance(&l), Vec2::ZERO) - 0.1).abs() < 1e-4);
    let m = &l.scene.materials[l.scene.mesh_info[1].material as usize];
    let Material::Diffuse { reflectance: m } = m else {
        panic!()
    };
    assert!((grey(m, Vec2::ZERO) - (0.75 * 0.2 + 0.25 * 0.6)).abs() < 1e-4);
}

#[test]
fn checkerboard_2d_uses_the_uv_mapping_and_3d_the_transform() {
    let d = Path::new(".");
    let l = world(
        &format!(
            "Texture \"c\" \"spectrum\" \"checkerboard\" \"float uscale\" 4 \"float vscale\" 2 \
             \"float udelta\" 0.5 \"rgb tex1\" [0.1 0.1 0.1] \"rgb tex2\" [0.9 0.9 0.9]\n\
             Material \"diffuse\" \"texture reflectance\" \"c\"\n{TRI}"
        ),
        d,
    );
    let t = reflectance(&l);
    // s = 4u + 0.5, t = 2v: (0.05, 0.1) -> cell (0, 0); (0.2, 0.1) -> (1, 0); (0.2, 0.6) -> (1, 1).
    assert!((grey(&t, Vec2::new(0.05, 0.1)) - 0.1).abs() < 1e-4);
    assert!((grey(&t, Vec2::new(0.2, 0.1)) - 0.9).abs() < 1e-4);
    assert!((grey(&t, Vec2::new(0.2, 0.6)) - 0.1).abs() < 1e-4);
    // 3D: cells of texture space, here scaled by 2 when the texture is defined.
    let l = world(
        &format!(
            "AttributeBegin\nScale 2 2 2\nTexture \"c\" \"float\" \"checkerboard\" \"integer dimension\" 3\nAttributeEnd\n\
             Material \"conductor\" \"texture roughness\" \"c\"\n{TRI}"
        ),
        d,
    );
    let Material::Conductor { roughness, .. } =
        &l.scene.materials[l.scene.mesh_info[0].material as usize]
    else {
        panic!()
    };
    let at = |p: Vec3| {
        roughness.u.evaluate(&TextureEvalContext {
            p,
            n: Vec3::Z,
            uv: Vec2::ZERO,
        })
    };
    assert_eq!(at(Vec3::new(1.5, 0.5, 0.5)), 1.0);
    assert_eq!(at(Vec3::new(2.5, 0.5, 0.5)), 0.0);
    assert!(err(
        "Texture \"c\" \"float\" \"checkerboard\" \"integer dimension\" 4",
        d
    )
    .contains("dimension"));
}

#[test]
fn directionmix_weights_by_the_normal() {
    let l = world(
        &format!(
            "Texture \"d\" \"float\" \"directionmix\" \"float tex1\" 1 \"float tex2\" 0 \"vector3 dir\" [0 0 5]\n\
             Material \"conductor\" \"texture roughness\" \"d\"\n{TRI}"
        ),
        Path::new("."),
    );
    let Material::Conductor { roughness, .. } =
        &l.scene.materials[l.scene.mesh_info[0].material as usize]
    else {
        panic!()
    };
    let c = |n: Vec3| TextureEvalContext {
        p: Vec3::ZERO,
        n,
        uv: Vec2::ZERO,
    };
    assert!((roughness.v.evaluate(&c(Vec3::Z)) - 1.0).abs() < 1e-6);
    assert!((roughness.v.evaluate(&c(Vec3::new(0.6, 0.0, 0.8))) - 0.8).abs() < 1e-6);
}

#[test]
fn imagemap_decodes_srgb_wraps_and_shares_images() {
    let d = dir("imagemap");
    // 2x1: grey 64 and grey 192 (sRGB-encoded bytes).
    png(&d, "g.png", 2, 1, &[64, 64, 64, 192, 192, 192]);
    let body = format!(
        "Texture \"t\" \"spectrum\" \"imagemap\" \"string filename\" \"g.png\" \"string filter\" \"point\"\n\
         Texture \"lin\" \"spectrum\" \"imagemap\" \"string filename\" \"g.png\" \"string encoding\" \"linear\" \"string wrap\" \"clamp\"\n\
         Texture \"f\" \"float\" \"imagemap\" \"string filename\" \"g.png\" \"float scale\" 2 \"bool invert\" true\n\
         Texture \"u\" \"spectrum\" \"imagemap\" \"string filename\" \"g.png\" \"float uscale\" 2\n\
         Material \"diffuse\" \"texture reflectance\" \"t\"\n{TRI}\n\
         Material \"diffuse\" \"texture reflectance\" \"lin\"\n{TRI}\n\
         Material \"conductor\" \"texture roughness\" \"f\"\n{TRI}\n\
         Material \"diffuse\" \"texture reflectance\" \"u\"\n{TRI}"
    );
    let l = world(&body, &d);
    let mat = |i: usize| l.scene.materials[l.scene.mesh_info[i].material as usize].clone();
    let (lo, hi) = (srgb_decode(64), srgb_decode(192));
    let Material::Diffuse { reflectance: t } = mat(0) else {
        panic!()
    };
    assert!((grey(&t, Vec2::new(0.25, 0.5)) - lo).abs() < 1e-4);
    assert!((grey(&t, Vec2::new(0.75, 0.5)) - hi).abs() < 1e-4);
    // Repeat wrap: u = 1.25 is u = 0.25.
    assert!((grey(&t, Vec2::new(1.25, 0.5)) - lo).abs() < 1e-4);
    let Material::Diffuse { reflectance: lin } = mat(1) else {
        panic!()
    };
    // Linear encoding: bytes / 255; bilinear midway between the texel centres; clamp.
    assert!((grey(&lin, Vec2::new(0.5, 0.5)) - 128.0 / 255.0).abs() < 1e-4);
    assert!((grey(&lin, Vec2::new(0.0, 0.5)) - 64.0 / 255.0).abs() < 1e-4);
    let Material::Conductor { roughness, .. } = mat(2) else {
        panic!()
    };
    // Float view: max(0, 1 - 2 v).
    let f = roughness.u.evaluate(&ctx(Vec2::new(0.25, 0.5)));
    assert!((f - (1.0 - 2.0 * lo).max(0.0)).abs() < 1e-5, "{f}");
    let Material::Diffuse { reflectance: u } = mat(3) else {
        panic!()
    };
    // uscale 2: u = 0.125 maps to s = 0.25.
    assert!((grey(&u, Vec2::new(0.125, 0.5)) - lo).abs() < 1e-3);
    // The sRGB textures share one decoded image.
    let image = |t: &SpectrumTexture| match t {
        SpectrumTexture::Image { lookup, .. } => lookup.image.clone(),
        _ => panic!("image texture expected"),
    };
    assert!(Arc::ptr_eq(&image(&t), &image(&u)));
    assert!(!Arc::ptr_eq(&image(&t), &image(&lin)));
    let FloatTexture::Image(fl) = &roughness.u else {
        panic!()
    };
    assert!(Arc::ptr_eq(&fl.image, &image(&t)));
    std::fs::remove_dir_all(&d).unwrap();
}

/// pbrt-v4 folds a constant `scale` texture over an image into the image's own scale,
/// which applies before `invert` and the albedo clamp: a reflectance map of 0.5 times 3
/// is an albedo of 1 (not 1.5), and `invert` of a float map times 0.5 is 1 - 0.5 v (not
/// 0.5 (1 - v)). The constant may be either argument of a float `scale`.
#[test]
fn constant_scale_folds_into_an_image_texture() {
    let d = dir("scale-fold");
    png(&d, "g.png", 1, 1, &[188, 188, 188]);
    let body = format!(
        "Texture \"img\" \"spectrum\" \"imagemap\" \"string filename\" \"g.png\"\n\
         Texture \"bright\" \"spectrum\" \"scale\" \"texture tex\" \"img\" \"float scale\" 3\n\
         Texture \"inv\" \"float\" \"imagemap\" \"string filename\" \"g.png\" \"bool invert\" true\n\
         Texture \"half\" \"float\" \"scale\" \"float tex\" 0.5 \"texture scale\" \"inv\"\n\
         Texture \"same\" \"spectrum\" \"scale\" \"texture tex\" \"img\" \"float scale\" 1\n\
         Material \"diffuse\" \"texture reflectance\" \"bright\"\n{TRI}\n\
         Material \"conductor\" \"texture roughness\" \"half\"\n{TRI}\n\
         Material \"diffuse\" \"texture reflectance\" \"same\"\n{TRI}"
    );
    let l = world(&body, &d);
    let mat = |i: usize| l.scene.materials[l.scene.mesh_info[i].material as usize].clone();
    let v = srgb_decode(188);
    assert!((v - 0.5).abs() < 0.01, "{v}");
    let Material::Diffuse {
        reflectance: bright,
    } = mat(0)
    else {
        panic!()
    };
    assert!(
        matches!(bright, SpectrumTexture::Image { .. }),
        "{bright:?}"
    );
    assert!((grey(&bright, Vec2::splat(0.5)) - 1.0).abs() < 1e-3);
    let Material::Conductor { roughness, .. } = mat(1) else {
        panic!()
    };
    let f = roughness.u.evaluate(&ctx(Vec2::splat(0.5)));
    assert!((f - (1.0 - 0.5 * v)).abs() < 1e-5, "{f}");
    let Material::Diffuse { reflectance: same } = mat(2) else {
        panic!()
    };
    assert!((grey(&same, Vec2::splat(0.5)) - v).abs() < 1e-4);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn rgb_texture_values_follow_the_parameter_kind() {
    // The same texture as an albedo (clamped to 1) and as an unbounded conductor eta.
    let l = world(
        &format!(
            "Texture \"c\" \"spectrum\" \"constant\" \"rgb value\" [2 2 2]\n\
             Material \"conductor\" \"texture eta\" \"c\"\n{TRI}"
        ),
        Path::new("."),
    );
    let Material::Conductor {
        spectra: ConductorSpectra::EtaK { eta, .. },
        ..
    } = &l.scene.materials[l.scene.mesh_info[0].material as usize]
    else {
        panic!()
    };
    assert!((grey(eta, Vec2::ZERO) - 2.0).abs() < 1e-3);
    let e = err(
        &format!(
            "Texture \"c\" \"spectrum\" \"constant\" \"rgb value\" [2 2 2]\n\
             Material \"diffuse\" \"texture reflectance\" \"c\"\n{TRI}"
        ),
        Path::new("."),
    );
    assert!(e.contains("above 1"), "{e}");
}

#[test]
fn texture_reference_errors_are_located() {
    let d = Path::new(".");
    let e = err(
        &format!("Material \"diffuse\" \"texture reflectance\" \"nope\"\n{TRI}"),
        d,
    );
    assert!(
        e.starts_with("t.pbrt:2:20: ") && e.contains("unknown spectrum texture \"nope\""),
        "{e}"
    );
    let e = err(
        "Texture \"f\" \"float\" \"constant\"\nMaterial \"diffuse\" \"texture reflectance\" \"f\"",
        d,
    );
    assert!(
        e.starts_with("t.pbrt:3:20: ") && e.contains("float texture"),
        "{e}"
    );
    let e = err(
        "Texture \"s\" \"spectrum\" \"constant\"\nMaterial \"conductor\" \"texture roughness\" \"s\"",
        d,
    );
    assert!(
        e.starts_with("t.pbrt:3:22: ") && e.contains("spectrum texture"),
        "{e}"
    );
    let e = err(
        "Texture \"m\" \"spectrum\" \"imagemap\" \"string filename\" \"missing.png\"",
        d,
    );
    assert!(
        e.starts_with("t.pbrt:2:35: ") && e.contains("missing.png"),
        "{e}"
    );
    let e = err(
        "Texture \"a\" \"float\" \"constant\"\nTexture \"a\" \"float\" \"constant\"",
        d,
    );
    assert!(
        e.starts_with("t.pbrt:3:1: ") && e.contains("redefined"),
        "{e}"
    );
    let e = err("Texture \"a\" \"color\" \"constant\"", d);
    assert!(e.contains("\"spectrum\""), "{e}");
    let e = err("Texture \"a\" \"float\" \"ptex\"", d);
    assert!(e.contains("not supported by prism yet"), "{e}");
    let e = err("Texture \"a\" \"float\" \"wobbly\"", d);
    assert!(e.contains("unknown texture type \"wobbly\""), "{e}");
    let e = err("Texture \"a\" \"float\" \"constant\" \"float valeu\" 2", d);
    assert!(
        e.contains("unknown parameter") && e.contains("valeu"),
        "{e}"
    );
    let e = err(
        "Texture \"a\" \"float\" \"scale\" \"string mapping\" \"uv\"",
        d,
    );
    assert!(e.contains("mapping"), "{e}");
    let dd = dir("errors");
    png(&dd, "g.png", 1, 1, &[1, 2, 3]);
    for (p, want) in [
        ("\"string wrap\" \"mirror\"", "wrap mode"),
        ("\"string encoding\" \"gamma\"", "encoding"),
        ("\"string filter\" \"lanczos\"", "filter"),
        ("\"string mapping\" \"cubic\"", "mapping"),
    ] {
        let e = err(
            &format!("Texture \"a\" \"float\" \"imagemap\" \"string filename\" \"g.png\" {p}"),
            &dd,
        );
        assert!(e.starts_with("t.pbrt:2:") && e.contains(want), "{e}");
    }
    // Texture is a world-block directive.
    let e = load_str(
        "Texture \"a\" \"float\" \"constant\"\n",
        FILE,
        d,
        LoadOptions::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("WorldBegin"), "{e}");
    std::fs::remove_dir_all(&dd).unwrap();
}

/// A 2x2 image on a quad that fills the view, lit by a uniform white (D65, unit
/// luminance) sphere with direct lighting only: each pixel's expected value is the
/// texel's linear RGB. Each image quadrant's mean (pixels more than two filter radii
/// from the edges) must match within 4 standard errors plus 0.5% for the RGB -> spectrum
/// -> RGB round trip (the bound the spectrum::rgb tests check).
#[test]
fn render_shows_the_image_texture() {
    let d = dir("render");
    // Texels, top row first: reddish, greenish / bluish, grey.
    let texels: [[u8; 3]; 4] = [
        [200, 90, 80],
        [70, 180, 100],
        [80, 100, 200],
        [150, 150, 150],
    ];
    png(&d, "q.png", 2, 2, &texels.concat());
    let src = r#"
LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" 90
Film "rgb" "integer xresolution" 32 "integer yresolution" 32
Sampler "independent" "integer pixelsamples" 64
Integrator "path" "integer maxdepth" 1
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [1 1 1] "bool twosided" true
  Shape "sphere" "float radius" 50
AttributeEnd
Texture "img" "spectrum" "imagemap" "string filename" "q.png" "string filter" "point"
Material "diffuse" "texture reflectance" "img"
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
  "point3 P" [-1.5 -1.5 1  1.5 -1.5 1  1.5 1.5 1  -1.5 1.5 1]
  "point2 uv" [0 0  1 0  1 1  0 1]
"#;
    let scene = load_str(src, FILE, &d, LoadOptions::default())
        .unwrap()
        .scene;
    let film = render_seeded(&scene, 3);
    let rgb = film.to_rgb(1.0);
    let (w, h) = (film.width as usize, film.height as usize);
    for (q, texel) in texels.iter().enumerate() {
        let (qx, qy) = (q % 2, q / 2);
        let want = texel.map(srgb_decode);
        for c in 0..3 {
            let vals: Vec<f64> = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    let inner = |i: usize, n: usize, half: usize| {
                        let lo = half * n / 2;
                        i >= lo + 3 && i + 3 < lo + n / 2
                    };
                    inner(x, w, qx) && inner(y, h, qy)
                })
                .map(|(x, y)| rgb[y * w + x][c] as f64)
                .collect();
            let n = vals.len() as f64;
            let mean = vals.iter().sum::<f64>() / n;
            let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
            let se = (var / n).sqrt();
            let tol = 4.0 * se + 0.005 * want[c] as f64;
            assert!(
                (mean - want[c] as f64).abs() < tol,
                "quadrant {q} channel {c}: {mean} +- {se}, want {}",
                want[c]
            );
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Renders a unit-reflectance quad in z = 0 (u along +x, v along +y, (0, 0) to (1, 1)
/// in the view, so dp/du = (2, 0, 0)) seen straight on by an orthographic camera and lit
/// by a distant light from `from`, direct light only. `texture` is declared before the
/// quad's material, and `extra` is the material's extra parameter text.
fn lit_quad(d: &Path, from: [f32; 3], texture: &str, extra: &str) -> (Vec<[f32; 3]>, usize) {
    lit_quad_placed(d, from, texture, extra, false)
}

/// `lit_quad`, with the quad defined turned by 90 degrees in an object and placed by an
/// instance turned back if `instanced` (the same surface, reached through the
/// instance's transforms).
fn lit_quad_placed(
    d: &Path,
    from: [f32; 3],
    texture: &str,
    extra: &str,
    instanced: bool,
) -> (Vec<[f32; 3]>, usize) {
    let (before, after) = if instanced {
        (
            "ObjectBegin \"q\"\nRotate 90 0 0 1",
            "ObjectEnd\nRotate -90 0 0 1\nObjectInstance \"q\"",
        )
    } else {
        ("", "")
    };
    let src = format!(
        r#"
LookAt 0 0 5  0 0 0  0 1 0
Camera "orthographic"
Film "rgb" "integer xresolution" 16 "integer yresolution" 16
PixelFilter "box"
Sampler "independent" "integer pixelsamples" 4
Integrator "path" "integer maxdepth" 1
WorldBegin
LightSource "distant" "point3 from" [{} {} {}] "point3 to" [0 0 0] "blackbody L" 5000
{texture}
Material "diffuse" "rgb reflectance" [1 1 1] {extra}
{before}
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
  "point3 P" [-1.5 -1.5 0  1.5 -1.5 0  1.5 1.5 0  -1.5 1.5 0]
  "point2 uv" [-0.25 -0.25  1.25 -0.25  1.25 1.25  -0.25 1.25]
{after}
"#,
        from[0], from[1], from[2]
    );
    let scene = load_str(&src, FILE, d, LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let film = render_seeded(&scene, 11);
    (film.to_rgb(1.0), film.width as usize)
}

/// A texel's tangent-space normal as pbrt-v4 reads a linear 8-bit normal map.
fn texel_normal(t: [u8; 3]) -> Vec3 {
    Vec3::from_array(t.map(|c| 2.0 * c as f32 / 255.0 - 1.0)).normalize()
}

/// pbrt-v4's `"string normalmap"`: the texel (read linearly, 2c - 1) is the shading
/// normal in the frame (dp/du, n x dp/du, n), and the image's top row is v = 1. A
/// Lambertian quad lit by a distant light shows cos(light, shading normal), so with the
/// same seed (the map draws no samples) each pixel over the unmapped render is
/// cos(light, mapped normal) / cos(light, n), exactly but for float rounding (1e-3).
/// The light is 45 degrees over the +u side, then over the +v side; the map's top half
/// (4 of 8 rows) tilts the normal 45 degrees to +u, its bottom half 45 degrees to +v.
/// Only pixel rows whose box footprint sees a single texel value through the bilinear
/// lookup (which blends across half a texel, and wraps) are checked.
#[test]
fn normal_map_tilts_the_shading_normal_in_the_tangent_frame() {
    let d = dir("normalmap");
    let top = [218, 128, 218];
    let bottom = [128, 218, 218];
    let rows: Vec<u8> = [[top; 4], [bottom; 4]].concat().concat();
    png(&d, "n.png", 1, 8, &rows);
    let map = r#""string normalmap" "n.png""#;
    for from in [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]] {
        let light = Vec3::from_array(from).normalize();
        let (plain, w) = lit_quad(&d, from, "", "");
        let (mapped, _) = lit_quad(&d, from, "", map);
        for (i, (p, m)) in plain.iter().zip(&mapped).enumerate() {
            // Pixel row r covers image rows [r / 2, (r + 1) / 2] of 8, from the top.
            let texel = match i / w {
                1..=6 => top,
                9..=14 => bottom,
                _ => continue,
            };
            let want = texel_normal(texel).dot(light) / light.z;
            assert!(p[1] > 0.05, "pixel {i}: {p:?}");
            for c in 0..3 {
                let got = m[c] / p[c];
                assert!(
                    (got - want).abs() < 1e-3,
                    "light from {from:?}, pixel {i}, channel {c}: {got} over the plain quad, want {want}"
                );
            }
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// A map that cannot be read is an error at its parameter, on any material (pbrt-v4
/// loads every material's normal map); "mix" and "interface" then ignore it (with a
/// warning), and they take no "displacement", which is an unused parameter there.
#[test]
fn normal_map_errors_and_mix_materials() {
    let d = dir("normalmap-errors");
    png(&d, "n.png", 1, 1, &[128, 128, 255]);
    let e = err(
        "Material \"diffuse\" \"string normalmap\" \"missing.png\"",
        &d,
    );
    assert!(
        e.starts_with("t.pbrt:2:20: ") && e.contains("missing.png"),
        "{e}"
    );
    for m in [
        "Material \"interface\" \"float displacement\" 0.1",
        "MakeNamedMaterial \"a\" \"string type\" \"diffuse\"\n\
         Material \"mix\" \"string materials\" [\"a\" \"a\"] \"float displacement\" 0.1",
    ] {
        let e = err(m, &d);
        assert!(
            e.contains("unknown parameter") && e.contains("displacement"),
            "{e}"
        );
    }
    for m in [
        "Material \"interface\" \"string normalmap\" \"n.png\"",
        "MakeNamedMaterial \"a\" \"string type\" \"diffuse\"\n\
         Material \"mix\" \"string materials\" [\"a\" \"a\"] \"string normalmap\" \"n.png\"",
    ] {
        let l = world(&format!("{m}\n{TRI}"), &d);
        assert!(
            l.warnings
                .iter()
                .any(|w| w.to_string().contains("ignores \"normalmap\"")),
            "{:?}",
            l.warnings
        );
        let mat = &l.scene.materials[l.scene.mesh_info[0].material as usize];
        assert!(
            matches!(mat, Material::Interface | Material::Mix(_)),
            "{mat:?}"
        );
    }
    let e = err(
        "Material \"interface\" \"string normalmap\" \"missing.png\"",
        &d,
    );
    assert!(e.contains("missing.png"), "{e}");
    let l = world(
        &format!("Material \"coateddiffuse\" \"string normalmap\" \"n.png\"\n{TRI}"),
        &d,
    );
    let m = &l.scene.materials[l.scene.mesh_info[0].material as usize];
    let Material::Perturbed(nm) = m else {
        panic!("normal-mapped expected, got {m:?}")
    };
    assert!(
        matches!(nm.base, Material::CoatedDiffuse(_)),
        "{:?}",
        nm.base
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// pbrt-v4's bump map (`"texture displacement"`): the quad of `lit_quad`
/// (u = (x + 1) / 2 over the view, so dp/du = (2, 0, 0)) displaced by 0.1 times a
/// 2 x 1 image of 0 and 1, bilinear: between the texel centres (u from 1/4 to 3/4) the
/// displacement is 0.2 u + const, a slope of 0.1 in x, so the bumped normal is
/// (-0.1, 0, 1) / |.|, and with the light 45 degrees over +x each pixel over the
/// unbumped render is 0.9 / sqrt(1.01) (same seed; float rounding and the forward
/// difference of a linear function: 1e-3). A 1 x 2 image with 1 on top (v = 1) gives
/// (0, -0.1, 1) / |.| under the light over +y. Only pixel columns (or rows) 5-10, whose
/// footprints lie between the texel centres, are checked. The same holds for the quad
/// reached through an instance.
#[test]
fn bump_map_tilts_the_normal_by_the_displacement_slope() {
    let d = dir("bump");
    grey_png(&d.join("du.png"), 2, 1, &[0, 255]);
    grey_png(&d.join("dv.png"), 1, 2, &[255, 0]);
    let want = 0.9 / 1.01f32.sqrt();
    for (file, from, along_x) in [
        ("du.png", [1.0, 0.0, 1.0], true),
        ("dv.png", [0.0, 1.0, 1.0], false),
    ] {
        let tex = format!(
            "Texture \"b\" \"float\" \"imagemap\" \"string filename\" \"{file}\" \
             \"string encoding\" \"linear\" \"string wrap\" \"clamp\" \"float scale\" 0.1"
        );
        let (plain, w) = lit_quad(&d, from, &tex, "");
        // Also through an instance whose transforms cancel (its differentials are
        // transformed into the object's space and back).
        for instanced in [false, true] {
            let bump = r#""texture displacement" "b""#;
            let (bumped, _) = lit_quad_placed(&d, from, &tex, bump, instanced);
            let mut checked = 0;
            for (i, (p, b)) in plain.iter().zip(&bumped).enumerate() {
                let k = if along_x { i % w } else { i / w };
                if !(5..=10).contains(&k) {
                    continue;
                }
                for c in 0..3 {
                    let got = b[c] / p[c];
                    assert!(
                        (got - want).abs() < 1e-3,
                        "{file} (instanced {instanced}), pixel {i}, channel {c}: {got} over \
                         the plain quad, want {want}"
                    );
                }
                checked += 1;
            }
            assert_eq!(checked, 6 * 16);
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// The float texture a conductor's `roughness` names (`"texture roughness" "f"`), on
/// the first mesh.
fn roughness_texture(l: &Loaded) -> FloatTexture {
    match &l.scene.materials[l.scene.mesh_info[0].material as usize] {
        Material::Conductor { roughness, .. } => roughness.u.clone(),
        m => panic!("conductor expected, got {m:?}"),
    }
}

/// Loads `Texture "f" "float" <class> <params>` (after `prefix`, e.g. a transform) as a
/// conductor's roughness.
fn float_class(prefix: &str, class: &str, params: &str) -> FloatTexture {
    let l = world(
        &format!(
            "AttributeBegin\n{prefix}\nTexture \"f\" \"float\" \"{class}\" {params}\nAttributeEnd\n\
             Material \"conductor\" \"texture roughness\" \"f\"\n{TRI}"
        ),
        Path::new("."),
    );
    roughness_texture(&l)
}

/// Loads `Texture "s" "spectrum" <class> <params>` as a diffuse reflectance.
fn spectrum_class(prefix: &str, class: &str, params: &str) -> SpectrumTexture {
    let l = world(
        &format!(
            "AttributeBegin\n{prefix}\nTexture \"s\" \"spectrum\" \"{class}\" {params}\nAttributeEnd\n\
             Material \"diffuse\" \"texture reflectance\" \"s\"\n{TRI}"
        ),
        Path::new("."),
    );
    reflectance(&l)
}

/// Shading points spread over a few texture cells, with uv and p apart.
fn spread() -> Vec<TextureEvalContext> {
    (0..64)
        .map(|k| {
            let f = k as f32;
            TextureEvalContext {
                p: Vec3::new(0.37 * f - 5.0, 0.23 * f - 3.0, 1.1 - 0.07 * f),
                n: Vec3::Z,
                uv: Vec2::new((0.13 * f) % 3.0 - 1.0, (0.29 * f) % 2.0),
            }
        })
        .collect()
}

#[test]
fn procedural_float_textures_load_with_pbrt_defaults_and_parameters() {
    use prism::texture::noise::{fbm, turbulence};
    let z = Vec3::ZERO;
    // Every class with its defaults gives finite values everywhere.
    for class in ["bilerp", "dots", "fbm", "wrinkled", "windy"] {
        let t = float_class("", class, "");
        for c in spread() {
            assert!(t.evaluate(&c).is_finite(), "{class} at {c:?}");
        }
    }
    // bilerp: v00 0, v01 1, v10 0, v11 1 by default, so the value is t = v.
    let t = float_class("", "bilerp", "");
    assert!((t.evaluate(&ctx(Vec2::new(0.3, 0.7))) - 0.7).abs() < 1e-6);
    let t = float_class(
        "",
        "bilerp",
        "\"float v00\" 0.1 \"float v01\" 0.2 \"float v10\" 0.3 \"float v11\" 0.4 \"float uscale\" 2",
    );
    // (s, t) = (2u, v): the corners, and halfway along s = 0.
    assert!((t.evaluate(&ctx(Vec2::new(0.0, 0.0))) - 0.1).abs() < 1e-6);
    assert!((t.evaluate(&ctx(Vec2::new(0.5, 0.0))) - 0.3).abs() < 1e-6);
    assert!((t.evaluate(&ctx(Vec2::new(0.0, 1.0))) - 0.2).abs() < 1e-6);
    assert!((t.evaluate(&ctx(Vec2::new(0.5, 1.0))) - 0.4).abs() < 1e-6);
    assert!((t.evaluate(&ctx(Vec2::new(0.25, 0.5))) - 0.25).abs() < 1e-6);
    // A planar mapping reads the point instead of (u, v): s = p . v1 = x, t = p . v2.
    let t = float_class("", "bilerp", "\"string mapping\" \"planar\"");
    let c = TextureEvalContext {
        p: Vec3::new(0.9, 0.4, 0.0),
        n: Vec3::Z,
        uv: Vec2::ZERO,
    };
    assert!((t.evaluate(&c) - 0.4).abs() < 1e-6);

    // dots: inside 1 and outside 0 by default; both show over a few cells.
    for (params, inside, outside) in [
        ("", 1.0, 0.0),
        (
            "\"float inside\" 0.25 \"float outside\" 0.75 \"float uscale\" 3 \"float vscale\" 3",
            0.25,
            0.75,
        ),
    ] {
        let t = float_class("", "dots", params);
        let (mut ins, mut outs) = (0, 0);
        for i in 0..40 {
            for j in 0..40 {
                let v = t.evaluate(&ctx(Vec2::new(i as f32 * 0.1, j as f32 * 0.1)));
                if v == inside {
                    ins += 1;
                } else {
                    assert_eq!(v, outside);
                    outs += 1;
                }
            }
        }
        assert!(ins > 50 && outs > 50, "{params}: {ins} in, {outs} out");
    }
    // The inside and outside values may be textures.
    let l = world(
        &format!(
            "Texture \"b\" \"float\" \"bilerp\"\n\
             Texture \"d\" \"float\" \"dots\" \"texture outside\" \"b\"\n\
             Material \"conductor\" \"texture roughness\" \"d\"\n{TRI}"
        ),
        Path::new("."),
    );
    let t = roughness_texture(&l);
    assert!(spread()
        .iter()
        .all(|c| { t.evaluate(c) == 1.0 || (t.evaluate(c) - c.uv.y).abs() < 1e-6 }));

    // fbm and wrinkled: 8 octaves of roughness 0.5 by default, in the texture space of
    // the CTM at the Texture directive (here points scale by 1/2 into it).
    let f = float_class("", "fbm", "");
    let w = float_class("", "wrinkled", "");
    let f2 = float_class(
        "Scale 2 2 2",
        "fbm",
        "\"integer octaves\" 3 \"float roughness\" 0.3",
    );
    let w2 = float_class(
        "Scale 2 2 2",
        "wrinkled",
        "\"integer octaves\" 3 \"float roughness\" 0.3",
    );
    let y = float_class("Translate 1 2 3", "windy", "");
    for c in spread() {
        let p = c.p;
        let near = |a: f32, b: f32| (a - b).abs() <= 1e-5 * (1.0 + b.abs());
        assert!(near(f.evaluate(&c), fbm(p, z, z, 0.5, 8)), "{p}");
        assert!(near(w.evaluate(&c), turbulence(p, z, z, 0.5, 8)), "{p}");
        assert!(near(f2.evaluate(&c), fbm(p / 2.0, z, z, 0.3, 3)), "{p}");
        assert!(
            near(w2.evaluate(&c), turbulence(p / 2.0, z, z, 0.3, 3)),
            "{p}"
        );
        let q = p - Vec3::new(1.0, 2.0, 3.0);
        let windy = fbm(0.1 * q, z, z, 0.5, 3).abs() * fbm(q, z, z, 0.5, 6);
        assert!(near(y.evaluate(&c), windy), "{p}");
    }
}

#[test]
fn procedural_spectrum_textures_load_with_pbrt_defaults_and_parameters() {
    let lambda = lambda();
    for class in ["bilerp", "dots", "marble"] {
        let t = spectrum_class("", class, "");
        for c in spread() {
            let v = t.evaluate(&c, &lambda);
            assert!((0..4).all(|i| v[i].is_finite()), "{class} at {c:?}: {v:?}");
        }
    }
    // bilerp of grey albedo corners: the corners themselves and the bilinear blend.
    let t = spectrum_class("", "bilerp", "");
    assert!((grey(&t, Vec2::new(0.2, 0.3)) - 0.3).abs() < 1e-4);
    let t = spectrum_class(
        "",
        "bilerp",
        "\"rgb v00\" [0.4 0.4 0.4] \"rgb v01\" [0.2 0.2 0.2] \"rgb v10\" [0.8 0.8 0.8] \"rgb v11\" [0.6 0.6 0.6]",
    );
    assert!((grey(&t, Vec2::new(0.0, 0.0)) - 0.4).abs() < 1e-3);
    assert!((grey(&t, Vec2::new(1.0, 0.0)) - 0.8).abs() < 1e-3);
    assert!((grey(&t, Vec2::new(0.0, 1.0)) - 0.2).abs() < 1e-3);
    assert!((grey(&t, Vec2::new(0.5, 0.5)) - 0.5).abs() < 1e-3);
    // The corners are of the parameter's kind: above 1 is an unbounded eta, not an
    // albedo.
    let src = |m: &str| {
        format!(
            "Texture \"s\" \"spectrum\" \"bilerp\" \"rgb v11\" [2 2 2]\n\
             Material {m} \"texture {}\" \"s\"\n{TRI}",
            if m.contains("conductor") {
                "eta"
            } else {
                "reflectance"
            }
        )
    };
    let l = world(&src("\"conductor\""), Path::new("."));
    let Material::Conductor {
        spectra: ConductorSpectra::EtaK { eta, .. },
        ..
    } = &l.scene.materials[l.scene.mesh_info[0].material as usize]
    else {
        panic!()
    };
    assert!((grey(eta, Vec2::new(1.0, 1.0)) - 2.0).abs() < 1e-3);
    let e = err(&src("\"diffuse\""), Path::new("."));
    assert!(e.contains("above 1"), "{e}");

    // dots, with constant and texture values.
    let t = spectrum_class(
        "",
        "dots",
        "\"rgb inside\" [0.8 0.8 0.8] \"rgb outside\" [0.2 0.2 0.2]",
    );
    let (mut ins, mut outs) = (0, 0);
    for i in 0..30 {
        for j in 0..30 {
            let v = grey(&t, Vec2::new(i as f32 * 0.13, j as f32 * 0.11));
            if (v - 0.8).abs() < 1e-3 {
                ins += 1;
            } else {
                assert!((v - 0.2).abs() < 1e-3, "{v}");
                outs += 1;
            }
        }
    }
    assert!(ins > 30 && outs > 30, "{ins} in, {outs} out");

    // marble: pbrt's defaults and parameters reach the texture, in texture space.
    let marble = |t: &SpectrumTexture| match t {
        SpectrumTexture::Marble(m) => (**m).clone(),
        t => panic!("marble expected, got {t:?}"),
    };
    let m = marble(&spectrum_class("", "marble", ""));
    assert_eq!(
        (m.octaves, m.omega, m.scale, m.variation),
        (8, 0.5, 1.0, 0.2)
    );
    let m = marble(&spectrum_class(
        "Scale 2 2 2",
        "marble",
        "\"integer octaves\" 4 \"float roughness\" 0.6 \"float scale\" 3 \"float variation\" 0.5",
    ));
    assert_eq!(
        (m.octaves, m.omega, m.scale, m.variation),
        (4, 0.6, 3.0, 0.5)
    );
    let p = m.mapping.map(&TextureEvalContext {
        p: Vec3::new(2.0, 4.0, 6.0),
        n: Vec3::Z,
        uv: Vec2::ZERO,
    });
    assert!((p - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6, "{p}");
    // As pbrt-v4, marble is upsampled as an albedo whatever uses it: as a conductor's
    // eta it is the same spectrum as a diffuse reflectance.
    let l = world(
        &format!(
            "Texture \"m\" \"spectrum\" \"marble\" \"float scale\" 2\n\
             Material \"diffuse\" \"texture reflectance\" \"m\"\n{TRI}\n\
             Material \"conductor\" \"texture eta\" \"m\"\n{TRI}"
        ),
        Path::new("."),
    );
    let r = reflectance(&l);
    let Material::Conductor {
        spectra: ConductorSpectra::EtaK { eta, .. },
        ..
    } = &l.scene.materials[l.scene.mesh_info[1].material as usize]
    else {
        panic!()
    };
    for c in spread() {
        let (a, b) = (r.evaluate(&c, &lambda), eta.evaluate(&c, &lambda));
        assert!((0..4).all(|i| a[i] == b[i] && (0.0..=1.0).contains(&a[i])));
    }
}

#[test]
fn procedural_texture_parameter_errors() {
    let d = Path::new(".");
    for (ty, class) in [
        ("float", "bilerp"),
        ("float", "dots"),
        ("float", "fbm"),
        ("float", "wrinkled"),
        ("float", "windy"),
        ("spectrum", "bilerp"),
        ("spectrum", "dots"),
        ("spectrum", "marble"),
    ] {
        let e = err(
            &format!("Texture \"a\" \"{ty}\" \"{class}\" \"float bogus\" 1"),
            d,
        );
        assert!(
            e.starts_with("t.pbrt:2:") && e.contains("unknown parameter") && e.contains("bogus"),
            "{ty} {class}: {e}"
        );
    }
    // pbrt-v4's windy takes no parameters; the 3D textures take no 2D mapping.
    let e = err("Texture \"a\" \"float\" \"windy\" \"integer octaves\" 3", d);
    assert!(e.contains("octaves"), "{e}");
    let e = err(
        "Texture \"a\" \"float\" \"fbm\" \"string mapping\" \"planar\"",
        d,
    );
    assert!(e.contains("mapping"), "{e}");
    // 2D mappings are checked as for the other 2D textures.
    let e = err(
        "Texture \"a\" \"float\" \"dots\" \"string mapping\" \"cubic\"",
        d,
    );
    assert!(e.contains("unknown 2D texture mapping"), "{e}");
    // A bilerp corner is a spectrum value, not a texture.
    let e = err(
        "Texture \"b\" \"spectrum\" \"constant\"\n\
         Texture \"a\" \"spectrum\" \"bilerp\" \"texture v00\" \"b\"",
        d,
    );
    assert!(e.contains("v00"), "{e}");
    // pbrt-v4 has fbm, wrinkled and windy as float textures only and marble as a
    // spectrum texture only.
    for class in ["fbm", "wrinkled", "windy"] {
        let e = err(&format!("Texture \"a\" \"spectrum\" \"{class}\""), d);
        assert!(
            e.starts_with("t.pbrt:2:1: ") && e.contains("is a float texture"),
            "{e}"
        );
    }
    let e = err("Texture \"a\" \"float\" \"marble\"", d);
    assert!(
        e.starts_with("t.pbrt:2:1: ") && e.contains("is a spectrum texture"),
        "{e}"
    );
}

/// A quad under a uniform white sphere light, its diffuse reflectance 0.8 times a
/// 3D fbm (negative values clamp to black, as pbrt-v4's diffuse material does), beside
/// a conductor sphere of wrinkled roughness and a marble sphere: every sample is
/// finite, and the fbm varies over the quad.
#[test]
fn render_of_noise_textures_is_finite() {
    let src = r#"
LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" 90
Film "rgb" "integer xresolution" 24 "integer yresolution" 24
Sampler "independent" "integer pixelsamples" 16
Integrator "path" "integer maxdepth" 3
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [1 1 1] "bool twosided" true
  Shape "sphere" "float radius" 50
AttributeEnd
AttributeBegin
  Scale 3 3 3
  Texture "n" "float" "fbm"
AttributeEnd
Texture "r" "spectrum" "scale" "rgb tex" [0.8 0.8 0.8] "texture scale" "n"
Material "diffuse" "texture reflectance" "r"
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
  "point3 P" [-3 -3 2  3 -3 2  3 3 2  -3 3 2]
  "point2 uv" [0 0  1 0  1 1  0 1]
Texture "w" "float" "wrinkled" "float roughness" 0.7
Material "conductor" "texture roughness" "w"
AttributeBegin
  Translate 0.5 0 1.5
  Shape "sphere" "float radius" 0.3
AttributeEnd
Texture "m" "spectrum" "marble" "float scale" 4
Material "diffuse" "texture reflectance" "m"
AttributeBegin
  Translate -0.5 0 1.5
  Shape "sphere" "float radius" 0.3
AttributeEnd
"#;
    let scene = load_str(src, FILE, Path::new("."), LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let film = render_seeded(&scene, 5);
    let rgb = film.to_rgb(1.0);
    assert!(rgb.iter().flatten().all(|c| c.is_finite() && *c >= 0.0));
    // The top four rows see only the quad (which fills the view): the fbm makes them
    // differ well beyond the noise.
    let w = film.width as usize;
    let row: Vec<f32> = rgb[..4 * w].iter().map(|p| p[1]).collect();
    let (lo, hi) = row
        .iter()
        .fold((f32::MAX, 0.0f32), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    assert!(hi > 0.05 && hi - lo > 0.05, "{row:?}");
}
