//! End-to-end tests of the `prism` command: exit codes, diagnostics on stderr, the images
//! it writes and the options that shape them. Each test runs the built binary in its own
//! temporary directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const PRISM: &str = env!("CARGO_BIN_EXE_prism");

/// A small lit scene (the Film asks for more than the tests render).
const OK_SCENE: &str = r#"LookAt 0 0 3  0 0 0  0 1 0
Camera "perspective" "float fov" 45
Film "rgb" "integer xresolution" 64 "integer yresolution" 64 "string filename" "film.png"
Sampler "independent" "integer pixelsamples" 4
Integrator "path" "integer maxdepth" 3
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 4 4 4 ]
  Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ]
    "point3 P" [ -0.5 0.9 -0.5  0.5 0.9 -0.5  0.5 0.9 0.5  -0.5 0.9 0.5 ]
AttributeEnd
Material "diffuse" "rgb reflectance" [ 0.7 0.7 0.7 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1 ]
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1 ]
Shape "sphere" "float radius" 0.4
"#;

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let d = std::env::temp_dir().join(format!("prism-cli-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    /// File names in the directory.
    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn prism(dir: &TempDir, args: &[&str]) -> Output {
    Command::new(PRISM)
        .args(args)
        .current_dir(&dir.0)
        .output()
        .expect("run prism")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn assert_exit(o: &Output, code: i32) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "exit status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        stdout(o),
        stderr(o)
    );
}

fn read_exr(p: &Path) -> prism::imageio::RgbImage {
    prism::imageio::read_exr(p).unwrap_or_else(|e| panic!("{e}"))
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert!(b.len() > 24, "PNG too short");
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&b[12..16], b"IHDR");
    (
        u32::from_be_bytes(b[16..20].try_into().unwrap()),
        u32::from_be_bytes(b[20..24].try_into().unwrap()),
    )
}

fn no_temp_files(dir: &TempDir) {
    let names = dir.names();
    assert!(
        !names.iter().any(|n| n.contains(".tmp")),
        "temporary files left behind: {names:?}"
    );
}

#[test]
fn help_prints_usage_and_exits_zero() {
    let dir = TempDir::new("help");
    let o = prism(&dir, &["--help"]);
    assert_exit(&o, 0);
    let out = stdout(&o);
    assert!(out.contains("Usage") && out.contains("render"), "{out}");
    let o = prism(&dir, &["render", "--help"]);
    assert_exit(&o, 0);
    let out = stdout(&o);
    for opt in [
        "--output",
        "--spp",
        "--threads",
        "--seed",
        "--resolution",
        "--time",
        "--lenient",
        "--quiet",
    ] {
        assert!(out.contains(opt), "render --help should list {opt}:\n{out}");
    }
    assert!(dir.names().is_empty(), "--help writes nothing");
}

#[test]
fn scene_error_exits_2_with_file_line_col_on_stderr() {
    let dir = TempDir::new("bad");
    dir.write("bad.pbrt", "WorldBegin\nShape \"sphere\"\n  Bogus 1 2 3\n");
    let o = prism(&dir, &["render", "bad.pbrt", "-o", "out.exr"]);
    assert_exit(&o, 2);
    let err = stderr(&o);
    assert!(
        err.contains("bad.pbrt:3:3: unknown directive 'Bogus'"),
        "{err}"
    );
    assert!(!dir.path("out.exr").exists(), "no image for a bad scene");
    // A semantic (builder) error too.
    dir.write("bad2.pbrt", "WorldBegin\nNamedMaterial \"nope\"\n");
    let o = prism(&dir, &["render", "bad2.pbrt", "-o", "out.exr"]);
    assert_exit(&o, 2);
    let err = stderr(&o);
    assert!(
        err.contains("bad2.pbrt:2:1: ") && err.contains("nope"),
        "{err}"
    );
}

#[test]
fn path_integrator_on_a_scene_with_media_exits_2_naming_both_places() {
    let dir = TempDir::new("media");
    dir.write(
        "fog.pbrt",
        "Integrator \"path\"\nMakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\n\
         WorldBegin\nMediumInterface \"fog\" \"\"\nShape \"sphere\"\n",
    );
    let o = prism(&dir, &["render", "fog.pbrt", "-o", "out.exr"]);
    assert_exit(&o, 2);
    let err = stderr(&o);
    assert!(
        err.contains("fog.pbrt:1:1: ") && err.contains("fog.pbrt:5:1") && err.contains("volpath"),
        "{err}"
    );
    assert!(!dir.path("out.exr").exists());
    // prism info lists the media.
    dir.write(
        "ok.pbrt",
        "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\nMediumInterface \"\" \"fog\"\n\
         Camera \"perspective\"\nWorldBegin\n",
    );
    let o = prism(&dir, &["info", "ok.pbrt"]);
    assert_exit(&o, 0);
    let out = stdout(&o);
    assert!(
        out.contains("media:      1 Homogeneous; the camera is in one"),
        "{out}"
    );
}

#[test]
fn missing_scene_file_exits_2() {
    let dir = TempDir::new("missing");
    let o = prism(&dir, &["render", "nothere.pbrt", "-o", "out.exr"]);
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("nothere.pbrt"), "{}", stderr(&o));
}

#[test]
fn render_writes_an_exr_of_the_requested_size_quietly() {
    let dir = TempDir::new("exr");
    dir.write("ok.pbrt", OK_SCENE);
    let o = prism(
        &dir,
        &[
            "render",
            "ok.pbrt",
            "-o",
            "out.exr",
            "--spp",
            "2",
            "--resolution",
            "16x12",
            "--threads",
            "2",
            "--seed",
            "3",
            "-q",
        ],
    );
    assert_exit(&o, 0);
    let err = stderr(&o);
    assert!(
        !err.contains("Msamples/s") && !err.contains("samples)"),
        "-q prints no progress or summary:\n{err}"
    );
    let img = read_exr(&dir.path("out.exr"));
    assert_eq!((img.width, img.height), (16, 12));
    assert_eq!(img.pixels.len(), 16 * 12);
    assert!(img
        .pixels
        .iter()
        .all(|p| p.iter().all(|v| v.is_finite() && *v >= 0.0)));
    assert!(
        img.pixels.iter().any(|p| p.iter().any(|v| *v > 0.0)),
        "the lit scene is not black"
    );
    no_temp_files(&dir);
}

#[test]
fn render_is_reproducible_for_a_seed_and_any_thread_count() {
    let dir = TempDir::new("repro");
    dir.write("ok.pbrt", OK_SCENE);
    let common = [
        "render",
        "ok.pbrt",
        "--spp",
        "2",
        "--resolution",
        "16x12",
        "-q",
    ];
    let run = |out: &str, extra: &[&str]| {
        let mut args: Vec<&str> = common.to_vec();
        args.extend_from_slice(&["-o", out]);
        args.extend_from_slice(extra);
        assert_exit(&prism(&dir, &args), 0);
        read_exr(&dir.path(out))
    };
    let a = run("a.exr", &["--seed", "3", "--threads", "1"]);
    let b = run("b.exr", &["--seed", "3", "--threads", "3"]);
    let c = run("c.exr", &["--seed", "4", "--threads", "3"]);
    assert_eq!(a, b, "same seed, different thread counts");
    assert_ne!(a, c, "different seeds");
}

#[test]
fn render_writes_a_png_by_extension() {
    let dir = TempDir::new("png");
    dir.write("ok.pbrt", OK_SCENE);
    let o = prism(
        &dir,
        &[
            "render",
            "ok.pbrt",
            "-o",
            "out.png",
            "--spp",
            "1",
            "--resolution",
            "16x12",
            "-q",
        ],
    );
    assert_exit(&o, 0);
    assert_eq!(png_size(&dir.path("out.png")), (16, 12));
    no_temp_files(&dir);
}

#[test]
fn render_without_output_writes_the_film_filename() {
    let dir = TempDir::new("film-filename");
    dir.write("ok.pbrt", OK_SCENE);
    let o = prism(
        &dir,
        &[
            "render",
            "ok.pbrt",
            "--spp",
            "1",
            "--resolution",
            "8x8",
            "-q",
        ],
    );
    assert_exit(&o, 0);
    assert_eq!(png_size(&dir.path("film.png")), (8, 8));
    no_temp_files(&dir);
}

#[test]
fn render_uses_the_film_resolution_without_override() {
    let dir = TempDir::new("film-res");
    dir.write(
        "ok.pbrt",
        &OK_SCENE.replace(
            "64 \"integer yresolution\" 64",
            "20 \"integer yresolution\" 10",
        ),
    );
    let o = prism(
        &dir,
        &["render", "ok.pbrt", "-o", "out.exr", "--spp", "1", "-q"],
    );
    assert_exit(&o, 0);
    let img = read_exr(&dir.path("out.exr"));
    assert_eq!((img.width, img.height), (20, 10));
}

#[test]
fn summary_line_reports_sample_and_ray_rates() {
    let dir = TempDir::new("summary");
    dir.write("ok.pbrt", OK_SCENE);
    let o = prism(
        &dir,
        &[
            "render",
            "ok.pbrt",
            "-o",
            "out.exr",
            "--spp",
            "2",
            "--resolution",
            "16x12",
            "--threads",
            "2",
        ],
    );
    assert_exit(&o, 0);
    let err = stderr(&o);
    let line = err
        .lines()
        .find(|l| l.contains("Msamples/s"))
        .unwrap_or_else(|| panic!("no summary line:\n{err}"));
    assert!(line.contains("Mrays/s"), "{line}");
    assert!(
        line.contains("16x12")
            && line.contains(&format!("{} samples", 16 * 12 * 2))
            && line.contains("(2 spp"),
        "{line}"
    );
    assert!(err.contains("wrote out.exr"), "{err}");
}

#[test]
fn time_limit_stops_early_and_still_writes_a_valid_image() {
    let dir = TempDir::new("time");
    dir.write("ok.pbrt", OK_SCENE);
    let t0 = Instant::now();
    let o = prism(
        &dir,
        &[
            "render",
            "ok.pbrt",
            "-o",
            "out.exr",
            "--spp",
            "1000000",
            "--resolution",
            "16x12",
            "--time",
            "0.001",
        ],
    );
    let elapsed = t0.elapsed();
    assert_exit(&o, 0);
    assert!(elapsed < Duration::from_secs(20), "took {elapsed:?}");
    let err = stderr(&o);
    let line = err
        .lines()
        .find(|l| l.contains("Msamples/s"))
        .unwrap_or_else(|| panic!("no summary line:\n{err}"));
    // "(N spp": far fewer than asked for.
    let spp: u64 = line
        .split('(')
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!((1..1000).contains(&spp), "stopped after {spp} spp: {line}");
    let img = read_exr(&dir.path("out.exr"));
    assert_eq!((img.width, img.height), (16, 12));
    assert!(img.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())));
    assert!(
        img.pixels.iter().any(|p| p.iter().any(|v| *v > 0.0)),
        "every pixel has samples"
    );
    no_temp_files(&dir);
}

#[test]
fn lenient_turns_an_unknown_parameter_into_a_warning() {
    let dir = TempDir::new("lenient");
    let scene = OK_SCENE.replace(
        "Camera \"perspective\" \"float fov\" 45",
        "Camera \"perspective\" \"float fov\" 45 \"float fancy\" 1",
    );
    dir.write("ok.pbrt", &scene);
    let args = [
        "render",
        "ok.pbrt",
        "-o",
        "out.exr",
        "--spp",
        "1",
        "--resolution",
        "8x8",
        "-q",
    ];
    let o = prism(&dir, &args);
    assert_exit(&o, 2);
    assert!(
        stderr(&o).contains("ok.pbrt:2:") && stderr(&o).contains("fancy"),
        "{}",
        stderr(&o)
    );
    let mut lenient = args.to_vec();
    lenient.push("--lenient");
    let o = prism(&dir, &lenient);
    assert_exit(&o, 0);
    let err = stderr(&o);
    assert!(
        err.contains("warning") && err.contains("ok.pbrt:2:") && err.contains("fancy"),
        "{err}"
    );
    assert_eq!(read_exr(&dir.path("out.exr")).width, 8);
}

#[test]
fn unwritable_output_fails_with_exit_1_and_leaves_no_temp_file() {
    let dir = TempDir::new("unwritable");
    dir.write("ok.pbrt", OK_SCENE);
    let o = prism(
        &dir,
        &[
            "render",
            "ok.pbrt",
            "-o",
            "no/such/dir/out.exr",
            "--spp",
            "1",
            "--resolution",
            "8x8",
            "-q",
        ],
    );
    assert_exit(&o, 1);
    assert!(stderr(&o).contains("out.exr"), "{}", stderr(&o));
    let o = prism(
        &dir,
        &[
            "render",
            "ok.pbrt",
            "-o",
            "out.bmp",
            "--spp",
            "1",
            "--resolution",
            "8x8",
            "-q",
        ],
    );
    assert_exit(&o, 1);
    assert!(stderr(&o).contains("out.bmp"), "{}", stderr(&o));
    assert_eq!(dir.names(), vec!["ok.pbrt".to_string()]);
}

#[test]
fn bad_command_line_arguments_are_usage_errors() {
    let dir = TempDir::new("usage");
    dir.write("ok.pbrt", OK_SCENE);
    for bad in [
        &["render", "ok.pbrt", "--resolution", "0x5"][..],
        &["render", "ok.pbrt", "--resolution", "big"],
        &["render", "ok.pbrt", "--spp", "-1"],
        &["frobnicate"],
    ] {
        let o = prism(&dir, bad);
        assert_exit(&o, 2);
        assert!(!stderr(&o).is_empty());
    }
    assert_eq!(dir.names(), vec!["ok.pbrt".to_string()]);
}

/// Ctrl-C (SIGINT) stops the render and the image rendered so far is written.
#[test]
fn interrupt_writes_the_image_rendered_so_far() {
    let dir = TempDir::new("sigint");
    dir.write("ok.pbrt", OK_SCENE);
    let child = Command::new(PRISM)
        .args([
            "render",
            "ok.pbrt",
            "-o",
            "out.exr",
            "--spp",
            "1000000",
            "--resolution",
            "16x12",
        ])
        .current_dir(&dir.0)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run prism");
    // Wait until it has rendered a first pass, then interrupt it as a terminal would.
    std::thread::sleep(Duration::from_millis(500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("run kill");
    assert!(kill.success());
    let o = child.wait_with_output().expect("wait for prism");
    assert_exit(&o, 0);
    let err = stderr(&o);
    assert!(err.contains("interrupted"), "{err}");
    let img = read_exr(&dir.path("out.exr"));
    assert_eq!((img.width, img.height), (16, 12));
    assert!(img.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())));
    assert!(img.pixels.iter().any(|p| p.iter().any(|v| *v > 0.0)));
    no_temp_files(&dir);
}

#[test]
fn info_describes_the_scene_and_lists_what_prism_lacks() {
    let dir = TempDir::new("info");
    dir.write(
        "s.pbrt",
        "Film \"rgb\" \"integer xresolution\" 64 \"integer yresolution\" 32\nWorldBegin\n\
         LightSource \"point\" \"rgb I\" [ 1 1 1 ]\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 ] \"point3 P\" [ 0 0 0  1 0 0  0 1 0 ]\n\
         Shape \"sphere\" \"float bogus\" 1\n\
         ObjectBegin \"o\"\nShape \"sphere\"\nObjectEnd\nObjectInstance \"o\"\nTranslate 5 0 0\nObjectInstance \"o\"\n\
         MakeNamedMedium \"fog\" \"string type\" \"cloud\"\nMediumInterface \"fog\" \"\"\nShape \"sphere\"\n\
         MediumInterface \"\" \"\"\nShape \"curve\"\n",
    );
    let o = prism(&dir, &["info", "s.pbrt"]);
    assert_exit(&o, 0);
    let out = stdout(&o);
    for want in [
        "image:      64x32",
        "1 meshes (1 triangles); analytic: 2 Sphere",
        "instances:  2 of 1 objects (1 primitives stored, 2 instanced)",
        "lights:     1 Point",
        "traced:     one path at a time",
        "bounds:     [-1, -1, -1] to [6, 1, 1]",
        "memory:",
        // Unknown parameters are warnings here, and every missing feature is listed.
        "s.pbrt:5:16: unknown parameter \"float bogus\"",
        "missing:    1 use",
        "s.pbrt:16:1: Shape \"curve\" is not supported",
    ] {
        assert!(out.contains(want), "want {want:?} in:\n{out}");
    }
    // A scene the wavefront integrator covers says so, and renders with and without it.
    dir.write(
        "box.pbrt",
        "Film \"rgb\" \"integer xresolution\" 8 \"integer yresolution\" 8\n\
         Sampler \"independent\" \"integer pixelsamples\" 2\nWorldBegin\n\
         AttributeBegin\nAreaLightSource \"diffuse\" \"rgb L\" [ 1 1 1 ]\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 ] \"point3 P\" [ -1 -1 2  1 -1 2  0 1 2 ]\n\
         AttributeEnd\n",
    );
    let o = prism(&dir, &["info", "box.pbrt"]);
    assert_exit(&o, 0);
    assert!(stdout(&o).contains("traced:     16 paths at a time"));
    for extra in [&[][..], &["--scalar"][..]] {
        let mut args = vec!["render", "box.pbrt", "-o", "box.exr", "-q"];
        args.extend_from_slice(extra);
        assert_exit(&prism(&dir, &args), 0);
    }
    // A broken scene is still an error.
    dir.write(
        "bad.pbrt",
        "WorldBegin\nShape \"sphere\" \"float radius\" \"x\"\n",
    );
    assert_exit(&prism(&dir, &["info", "bad.pbrt"]), 2);
}

/// `Film "spectral"` end to end: the written EXR holds RGB and pbrt-v4's bucket layers,
/// and a flat emitter reads 1 in every bucket (its photometric normalisation divided by
/// the film's, as in the library's spectral-film tests).
#[test]
fn spectral_film_writes_its_buckets_as_exr_layers() {
    let dir = TempDir::new("spectral");
    dir.write(
        "s.pbrt",
        r#"LookAt 0 0 -5  0 0 0  0 1 0
Camera "orthographic" "float screenwindow" [ -0.5 0.5 -0.5 0.5 ]
Film "spectral" "integer xresolution" 4 "integer yresolution" 4 "integer nbuckets" 8
Sampler "zsobol" "integer pixelsamples" 64
Integrator "path" "integer maxdepth" 0
WorldBegin
AreaLightSource "diffuse" "spectrum L" [ 360 1  830 1 ] "bool twosided" true
Shape "trianglemesh" "integer indices" [ 0 1 2 0 2 3 ] "point3 P" [ -2 -2 0  2 -2 0  2 2 0  -2 2 0 ]
"#,
    );
    let o = prism(&dir, &["render", "s.pbrt", "-o", "s.exr", "-q"]);
    assert_exit(&o, 0);
    let read = exr::prelude::read_all_flat_layers_from_file(dir.path("s.exr")).unwrap();
    let layer = &read.layer_data[0];
    let names: Vec<String> = layer
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    let buckets: Vec<&String> = names.iter().filter(|n| n.starts_with("S0.")).collect();
    assert_eq!(buckets.len(), 8, "channels {names:?}");
    for c in ["R", "G", "B"] {
        assert!(names.iter().any(|n| n == c), "channels {names:?}");
    }
    for c in &layer.channel_data.list {
        if c.name.to_string().starts_with("S0.") {
            for i in 0..16 {
                let v = c.sample_data.value_by_flat_index(i).to_f32();
                assert!((v - 1.0).abs() < 1e-3, "{}: {v}", c.name);
            }
        }
    }
    no_temp_files(&dir);
}

/// A photon-mapped scene: `prism info` says how it is traced, and a render's summary
/// reports the photon passes.
#[test]
fn sppm_scenes_are_described_and_their_photons_reported() {
    let dir = TempDir::new("sppm");
    dir.write(
        "s.pbrt",
        "Film \"rgb\" \"integer xresolution\" 8 \"integer yresolution\" 8\n\
         Sampler \"independent\" \"integer pixelsamples\" 2\n\
         Integrator \"sppm\" \"integer photonsperiteration\" 1000 \"float radius\" 0.1\nWorldBegin\n\
         LightSource \"point\" \"point3 from\" [ 0 0 1 ] \"rgb I\" [ 1 1 1 ]\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 ] \"point3 P\" [ -1 -1 3  1 -1 3  0 1 3 ]\n",
    );
    let o = prism(&dir, &["info", "s.pbrt"]);
    assert_exit(&o, 0);
    let out = stdout(&o);
    assert!(
        out.contains("traced:     by photon mapping (sppm): 2 iterations of 1000 photon paths, initial radius 0.1"),
        "{out}"
    );
    let o = prism(&dir, &["render", "s.pbrt", "-o", "s.exr"]);
    assert_exit(&o, 0);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("photons: 2000 emitted"), "{err}");
}
