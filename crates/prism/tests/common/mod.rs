//! Helpers shared by the scene-level tests: load a scene from text, and check that a bad
//! one fails with an error located at the offending token.
#![allow(dead_code)]

use prism::film::Film;
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions, Loaded};
use prism::scene::Scene;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// The file name scenes given as text are reported under.
pub const FILE: &str = "t.pbrt";

/// A unit square (two triangles) in the z = 0 plane.
pub const QUAD: &str = r#"Shape "trianglemesh" "integer indices" [ 0 1 2  0 2 3 ] "point3 P" [ 0 0 0  1 0 0  1 1 0  0 1 0 ]"#;

pub fn try_load_in(src: &str, dir: &Path, opts: LoadOptions) -> Result<Loaded, String> {
    load_str(src, FILE, dir, opts).map_err(|e| e.to_string())
}

pub fn try_load(src: &str, opts: LoadOptions) -> Result<Loaded, String> {
    try_load_in(src, Path::new("."), opts)
}

pub fn load(src: &str) -> Loaded {
    try_load(src, LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene should load, got: {e}\n--- scene ---\n{src}"))
}

pub fn scene(src: &str) -> Scene {
    load(src).scene
}

/// A scene with default options and `body` after WorldBegin.
pub fn world(body: &str) -> Scene {
    scene(&format!("WorldBegin\n{body}\n"))
}

pub fn load_err(src: &str) -> String {
    match try_load(src, LoadOptions::default()) {
        Ok(_) => panic!("scene should fail to load:\n{src}"),
        Err(e) => e,
    }
}

/// `t.pbrt:L:C` of the first occurrence of `needle` in `src` (1-based, in characters).
pub fn loc_of(src: &str, needle: &str) -> String {
    let at = src
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in source"));
    let before = &src[..at];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    format!("{FILE}:{line}:{col}")
}

/// Asserts that `src` fails with an error located at `needle` that mentions every one of
/// `mentions`; returns the message.
pub fn assert_error_at(src: &str, needle: &str, mentions: &[&str]) -> String {
    let e = load_err(src);
    let prefix = format!("{}: ", loc_of(src, needle));
    assert!(
        e.starts_with(&prefix),
        "error should start with {prefix:?}, got {e:?}"
    );
    for m in mentions {
        assert!(e.contains(m), "error should mention {m:?}, got {e:?}");
    }
    e
}

/// A fresh directory under the system temp dir, removed when dropped.
pub struct TempDir(pub std::path::PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("prism-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create temp dir");
        Self(p)
    }
}

impl TempDir {
    /// Writes `contents` to `name` in the directory; returns its path.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> std::path::PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, contents).expect("write test file");
        p
    }
}

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Renders `scene` at its own samples per pixel with `seed`, checking that no sample
/// was dropped as non-finite.
pub fn render_seeded(scene: &Scene, seed: u64) -> Film {
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed,
        time_limit: None,
    };
    let (film, stats) = render(scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0, "non-finite samples");
    film
}

/// Writes an 8-bit grey PNG of `w` x `h` pixels (row-major from the top) to `path`.
pub fn grey_png(path: &Path, w: u32, h: u32, bytes: &[u8]) {
    image::save_buffer_with_format(
        path,
        bytes,
        w,
        h,
        image::ColorType::L8,
        image::ImageFormat::Png,
    )
    .unwrap();
}

/// The mean luminance of the rows `rows` of `film` (all of them: `0..film.height`).
pub fn mean_luminance(film: &Film, rows: std::ops::Range<usize>) -> f64 {
    let rgb = film.to_rgb(1.0);
    let w = film.width as usize;
    let px = &rgb[rows.start * w..rows.end * w];
    px.iter()
        .map(|&p| prism::spectrum::color::luminance(p) as f64)
        .sum::<f64>()
        / px.len() as f64
}

/// The mean luminance of `scene` rendered with `seed`.
pub fn image_mean(scene: &Scene, seed: u64) -> f64 {
    let film = render_seeded(scene, seed);
    mean_luminance(&film, 0..film.height as usize)
}

/// The smoke plume of the media tests (no lights; 40x32 pixels, seen from the front): a
/// grey floor, and a uniform grid of 2x3x2 varying densities (sigma_a 0.5, sigma_s
/// `sigma_s`, Henyey-Greenstein g 0.3) over [-0.5, 0.5] x [0, 1.8] x [-0.5, 0.5] in a box
/// of interface, rendered by `integrator` with `spp` samples.
pub fn smoke_plume(integrator: &str, spp: u32, lights: &str, sigma_s: &str) -> String {
    format!(
        r#"LookAt 0.2 1.1 4.6  0 0.8 0  0 1 0
Camera "perspective" "float fov" 38
Film "rgb" "integer xresolution" 40 "integer yresolution" 32
Sampler "independent" "integer pixelsamples" {spp}
Integrator {integrator}
WorldBegin
{lights}
Material "diffuse" "rgb reflectance" [ 0.55 0.55 0.52 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -8 0 -8  -8 0 8  8 0 8  8 0 -8 ]
MakeNamedMedium "smoke" "string type" "uniformgrid" "integer nx" 2 "integer ny" 3 "integer nz" 2
  "point3 p0" [ -0.5 0 -0.5 ] "point3 p1" [ 0.5 1.8 0.5 ]
  "float density" [ 0.2 1 1 0.3  2 0.5 0.8 1.5  1 1 0.1 0.7 ]
  "rgb sigma_a" [ 0.5 0.5 0.5 ] "rgb sigma_s" [ {sigma_s} ] "float g" 0.3
AttributeBegin
  MediumInterface "smoke" ""
  Material "interface"
  Translate 0 0.9 0
  Scale 0.5 0.9 0.5
  Shape "trianglemesh" "integer indices" [ 0 2 1 0 3 2  4 5 6 4 6 7  0 1 5 0 5 4  2 3 7 2 7 6  1 2 6 1 6 5  0 4 7 0 7 3 ]
    "point3 P" [ -1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1  -1 -1 1  1 -1 1  1 1 1  -1 1 1 ]
AttributeEnd
"#
    )
}
