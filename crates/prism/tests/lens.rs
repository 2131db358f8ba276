//! The realistic camera (pbrt-v4's `RealisticCamera`) against first-order optics.
//!
//! A thick lens of index n, radii R1 (front) and R2 (rear) and centre thickness t has
//! 1/f = (n - 1) (1/R1 - 1/R2 + (n - 1) t / (n R1 R2)) (lensmaker's equation); its
//! principal planes lie h1 = -f (n - 1) t / (n R2) behind the front vertex and
//! h2 = -f (n - 1) t / (n R1) from the rear vertex (negative: towards the object), so
//! parallel light focuses a back focal distance f + h2 behind the rear vertex, and an
//! object at u from the front principal plane is imaged at v from the rear one,
//! 1/u + 1/v = 1/f, magnified v / u. Camera space: film at z = 0, lens towards +z.

use glam::{DVec3, Vec2};
use prism::camera::realistic::parse_lens_file;
use prism::camera::{CameraSample, LensSystem};
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions};
use prism::spectrum::color::luminance;
use prism::spectrum::SampledWavelengths;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use crate::common::*;

/// BK7's Sellmeier equation, n^2 = 1 + sum B l^2 / (l^2 - C), l in micrometres.
fn bk7(lambda_nm: f64) -> f64 {
    let b = [1.03961212, 0.231792344, 1.01046945];
    let c = [0.00600069867, 0.0200179144, 103.560653];
    let l2 = (lambda_nm * 1e-3).powi(2);
    (1.0 + (0..3).map(|i| b[i] * l2 / (l2 - c[i])).sum::<f64>()).sqrt()
}

/// BK7 as an inline lens-file spectrum, every 5 nm.
fn bk7_inline() -> String {
    let pairs: Vec<String> = (72..=166)
        .map(|k| format!("{} {:.7}", k * 5, bk7(k as f64 * 5.0)))
        .collect();
    format!("[ {} ]", pairs.join(" "))
}

/// The thick singlet's focal length and principal-plane offsets (h1, h2), in mm.
fn thick(n: f64, r1: f64, r2: f64, t: f64) -> (f64, f64, f64) {
    let f = 1.0 / ((n - 1.0) * (1.0 / r1 - 1.0 / r2 + (n - 1.0) * t / (n * r1 * r2)));
    (
        f,
        -f * (n - 1.0) * t / (n * r2),
        -f * (n - 1.0) * t / (n * r1),
    )
}

fn lens(text: &str, focus: f64) -> LensSystem {
    LensSystem::new(parse_lens_file(text).unwrap(), focus, 0.035, (256, 256)).unwrap()
}

fn lens_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/lenses")
}

fn shipped(name: &str, focus: f64) -> LensSystem {
    lens(
        &std::fs::read_to_string(lens_dir().join(name)).unwrap(),
        focus,
    )
}

/// Where a paraxial ray parallel to the axis, at height 0.1 mm, crosses the axis.
fn paraxial_focus_z(l: &LensSystem, lambda: f32) -> f64 {
    let (o, d) = l
        .trace_from_scene(
            DVec3::new(1e-4, 0.0, l.front_z() + 0.1),
            DVec3::NEG_Z,
            lambda,
        )
        .expect("paraxial ray passes");
    o.z + (-o.x / d.x) * d.z
}

/// Scalar-eta singlet: the back focal distance is the thick lensmaker's f + h2 within
/// 1 %, and thick-lens focusing images the focus plane's on-axis point onto the film.
#[test]
fn singlet_focuses_where_the_lensmaker_equation_says() {
    let (r, t, n) = (50.0, 6.0, 1.5);
    let text = format!("{r} {t} {n} 30\n{} 40 1 30\n", -r);
    let l = lens(&text, 1000.0);
    let (f, _, h2) = thick(n, r, -r, t);
    let bfd_mm = (l.rear_z() - paraxial_focus_z(&l, 550.0)) * 1e3;
    assert!(
        (bfd_mm - (f + h2)).abs() < 0.01 * (f + h2),
        "{bfd_mm} vs {}",
        f + h2
    );
    // Focused at 0.8 m: rays from (0, 0, 0.8) at small angles meet the axis on the film.
    let l = lens(&text, 0.8);
    for angle in [1e-4, 5e-4] {
        let (o, d) = l
            .trace_from_scene(
                DVec3::new(0.0, 0.0, 0.8),
                DVec3::new(f64::sin(angle), 0.0, -f64::cos(angle)),
                550.0,
            )
            .unwrap();
        let z = o.z - o.x / d.x * d.z;
        // Paraxially exact; at 0.5 mrad (0.4 mm on the lens) spherical aberration, of
        // order h^2 / f, moves it by about 3 um, under 0.01 % of the image distance.
        assert!(z.abs() < 1e-3 * l.rear_z(), "angle {angle}: film at {z}");
    }
    // And the placement matches the closed form: v = 1 / (1/f - 1/u) from H'.
    let (_, h1, h2) = thick(n, r, -r, t);
    let z_h = l.rear_z() * 1e3 + t - h1;
    let v = 1.0 / (1.0 / f - 1.0 / (800.0 - z_h));
    let z_h2 = l.rear_z() * 1e3 - h2;
    assert!((z_h2 - v).abs() < 1e-3 * v, "{z_h2} vs {v}");
}

/// Dispersive BK7 singlet: blue focuses nearer the lens than red by what the
/// lensmaker's equation gives for n(450) and n(650), within 5 %.
#[test]
fn dispersion_splits_the_focus_by_the_lensmaker_amount() {
    let (r, t) = (50.0, 6.0);
    let text = format!("{r} {t} {} 30\n{} 40 1 30\n", bk7_inline(), -r);
    let l = lens(&text, 1000.0);
    assert!(l.is_dispersive());
    let measured = (paraxial_focus_z(&l, 450.0) - paraxial_focus_z(&l, 650.0)) * 1e3;
    let bfd = |n: f64| {
        let (f, _, h2) = thick(n, r, -r, t);
        f + h2
    };
    let predicted = bfd(bk7(650.0)) - bfd(bk7(450.0));
    assert!(
        predicted > 0.9,
        "BK7's focal shift is about 1 mm: {predicted}"
    );
    assert!(
        (measured - predicted).abs() < 0.05 * predicted,
        "{measured} mm vs {predicted} mm"
    );
}

/// Lateral colour: the film positions of the 450 and 650 nm chief rays (through the
/// stop's centre) at 10 degrees off axis.
fn lateral_colour(l: &LensSystem) -> f64 {
    let a = 10f64.to_radians();
    let d = DVec3::new(-a.sin(), 0.0, -a.cos());
    let stop = DVec3::new(0.0, 0.0, l.front_z());
    let x = |lambda: f32| {
        let (o, d) = l.trace_from_scene(stop - 0.01 * d, d, lambda).unwrap();
        o.x - o.z / d.z * d.x
    };
    (x(450.0) - x(650.0)).abs()
}

/// The achromat (BK7 + SF5) cuts the singlet's lateral colour at least five-fold.
#[test]
fn achromat_reduces_lateral_colour() {
    let single = lateral_colour(&shipped("singlet-bk7-50mm.dat", 10.0));
    let doublet = lateral_colour(&shipped("achromat-bk7-sf5-50mm.dat", 10.0));
    eprintln!("lateral colour: singlet {single:e} m, doublet {doublet:e} m");
    assert!(single > 5e-6, "the singlet shows lateral colour: {single}");
    assert!(doublet * 5.0 < single, "{doublet} vs {single}");
}

fn render_rgb(src: &str, dir: &Path) -> (Vec<[f32; 3]>, u32, u32) {
    let scene = load_str(src, "lens.pbrt", dir, LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: 7,
        time_limit: None,
    };
    let (film, stats) = render(&scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0);
    let [x0, y0, x1, y1] = scene.settings.pixel_bounds;
    (film.to_rgb(1.0), x1 - x0, y1 - y0)
}

/// Mean and standard error.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// On axis the film's irradiance from a uniform sky is L times the projected solid
/// angle of the stop, pi a^2 / (a^2 + d^2) for a stop of radius a at d from the film
/// (here behind the lens, whose wide rims do not vignette the centre): the realistic
/// camera's centre pixels over a pinhole's, within 4 standard errors.
#[test]
fn brightness_is_the_pupil_solid_angle() {
    let dir = TempDir::new("lens-brightness");
    dir.write("l.dat", "50 6 1.5 40\n-50 3 1 40\n0 40 0 8\n");
    let body = r#"
        Film "rgb" "integer xresolution" 256 "integer yresolution" 256
            "float cropwindow" [0.484375 0.515625 0.484375 0.515625]
        Sampler "independent" "integer pixelsamples" 64
        PixelFilter "box"
        Integrator "path" "integer maxdepth" 1
        WorldBegin
        LightSource "infinite" "rgb L" [1 1 1]
    "#;
    let cam = r#"Camera "realistic" "string lensfile" "l.dat" "float aperturediameter" 8 "float focusdistance" 2"#;
    let (real, _, _) = render_rgb(&format!("{cam}\n{body}"), &dir);
    let (pin, _, _) = render_rgb(&format!("Camera \"perspective\"\n{body}"), &dir);
    let lum = |v: &[[f32; 3]]| v.iter().map(|p| luminance(*p) as f64).collect::<Vec<_>>();
    let (mr, sr) = mean_se(&lum(&real));
    let (mp, sp) = mean_se(&lum(&pin));
    let l = lens("50 6 1.5 40\n-50 3 1 40\n0 40 0 8\n", 2.0);
    let (a, d) = (0.004, l.rear_z());
    let want = std::f64::consts::PI * a * a / (a * a + d * d);
    let ratio = mr / mp;
    let se = ratio * ((sr / mr).powi(2) + (sp / mp).powi(2)).sqrt();
    assert!(
        (ratio - want).abs() < 4.0 * se + 1e-3 * want,
        "{ratio} vs {want} (se {se})"
    );
}

/// Framing: a 0.2 m wide emissive square at the focus distance images to
/// w * v / u on the film (thick-lens magnification), so to that many pixels across, within
/// 2 %; measured as the row's total over the plateau (blur-independent).
#[test]
fn framing_follows_the_thick_lens_magnification() {
    let dir = TempDir::new("lens-framing");
    let (r, t, n) = (50.0, 6.0, 1.5);
    let text = format!("0 2 0 10\n{r} {t} {n} 30\n{} 40 1 30\n", -r);
    dir.write("l.dat", &text);
    let (res, dist, w) = (200u32, 1.5, 0.2);
    let src = format!(
        r#"
        LookAt 0 0 0  0 0 1  0 1 0
        Camera "realistic" "string lensfile" "l.dat" "float aperturediameter" 4 "float focusdistance" {dist}
        Film "rgb" "integer xresolution" {res} "integer yresolution" {res}
            "float cropwindow" [0 1 0.49 0.51]
        Sampler "independent" "integer pixelsamples" 256
        PixelFilter "box"
        Integrator "path" "integer maxdepth" 1
        WorldBegin
        AttributeBegin
        AreaLightSource "diffuse" "rgb L" [1 1 1]
        Shape "bilinearmesh" "point3 P" [-0.1 -0.1 {dist} -0.1 0.1 {dist} 0.1 -0.1 {dist} 0.1 0.1 {dist}]
        AttributeEnd
    "#
    );
    let (rgb, width, height) = render_rgb(&src, &dir);
    let lum: Vec<f64> = rgb.iter().map(|p| luminance(*p) as f64).collect();
    // The rows' mean profile; its total over the plateau (the central 30 pixels) is
    // the image's width whatever the blur. A pixel's relative noise at 256 spp is about
    // 10 %, so the plateau's mean (120 pixels) is good to about 1 %.
    let profile: Vec<f64> = (0..width)
        .map(|x| {
            (0..height)
                .map(|y| lum[(y * width + x) as usize])
                .sum::<f64>()
                / height as f64
        })
        .collect();
    let plateau: Vec<f64> = (0..height)
        .flat_map(|y| (width / 2 - 15..width / 2 + 15).map(move |x| (y, x)))
        .map(|(y, x)| lum[(y * width + x) as usize])
        .collect();
    let (p, p_se) = mean_se(&plateau);
    assert!(p_se < 0.01 * p, "plateau {p} +- {p_se}");
    let measured = profile.iter().sum::<f64>() / p;
    let l = lens(&text, dist);
    let (f, h1, h2) = thick(n, r, -r, t);
    let z_h = l.rear_z() * 1e3 + t - h1;
    let (u, v) = (dist * 1e3 - z_h, l.rear_z() * 1e3 - h2);
    assert!((1.0 / u + 1.0 / v - 1.0 / f).abs() < 1e-3 / f);
    let film_w = 35.0 / 2f64.sqrt();
    let predicted = w * 1e3 * v / u / film_w * res as f64;
    assert!(
        (measured - predicted).abs() < 0.02 * predicted,
        "{measured} px vs {predicted} px"
    );
}

/// The dispersive singlet renders coloured fringes: an off-axis white square's red and
/// blue images are displaced radially (lateral colour), by many standard errors, while
/// with a constant eta the two coincide within noise.
#[test]
fn dispersive_lens_renders_colour_fringes() {
    let dir = TempDir::new("lens-fringes");
    let glass = std::fs::read_to_string(lens_dir().join("singlet-bk7-50mm.dat")).unwrap();
    dir.write("d.dat", &glass);
    let plain: String = glass
        .lines()
        .map(|l| match l.find('[') {
            Some(i) => format!("{} 1.5185 {}", &l[..i], &l[l.find(']').unwrap() + 1..]),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    dir.write("c.dat", &plain);
    let shift = |file: &str| {
        let src = format!(
            r#"
            LookAt 0 0 0  0 0 1  0 1 0
            Camera "realistic" "string lensfile" "{file}" "float aperturediameter" 12 "float focusdistance" 3
            Film "rgb" "integer xresolution" 160 "integer yresolution" 160
                "float cropwindow" [0.75 1 0.4 0.6]
            Sampler "independent" "integer pixelsamples" 64
            PixelFilter "box"
            Integrator "path" "integer maxdepth" 1
            WorldBegin
            AttributeBegin
            AreaLightSource "diffuse" "rgb L" [1 1 1]
            Shape "bilinearmesh" "point3 P" [0.44 -0.04 3 0.44 0.04 3 0.52 -0.04 3 0.52 0.04 3]
            AttributeEnd
        "#
        );
        let (rgb, w, _) = render_rgb(&src, &dir);
        // Centroids in x of the red and blue channels (the square, at +x in camera
        // space, is imaged upright at the image's right, inside the crop).
        let centroid = |c: usize| {
            let (mut s, mut sx) = (0.0, 0.0);
            for (i, p) in rgb.iter().enumerate() {
                let v = p[c].max(0.0) as f64;
                s += v;
                sx += v * (i as u32 % w) as f64;
            }
            sx / s
        };
        centroid(0) - centroid(2)
    };
    let disp = shift("d.dat");
    let cons = shift("c.dat");
    eprintln!("red - blue centroid: dispersive {disp} px, constant eta {cons} px");
    assert!(cons.abs() < 0.1, "{cons}");
    assert!(disp.abs() > 0.25 && disp.abs() > 5.0 * cons.abs(), "{disp}");
}

/// Rays generated through the camera interface: a non-dispersive lens keeps all four
/// wavelengths, a dispersive one only the hero; the projective cameras have weight 1.
#[test]
fn dispersive_lens_keeps_only_the_hero_wavelength() {
    let dir = TempDir::new("lens-hero");
    dir.write(
        "d.dat",
        std::fs::read_to_string(lens_dir().join("singlet-bk7-50mm.dat")).unwrap(),
    );
    let s = |cam: &str| {
        load_str(
            &format!("{cam}\nWorldBegin\n"),
            "t.pbrt",
            &dir,
            LoadOptions::default(),
        )
        .unwrap()
        .scene
    };
    let real = s(r#"Camera "realistic" "string lensfile" "d.dat" "float aperturediameter" 8"#);
    let pin = s(r#"Camera "perspective""#);
    let sample = CameraSample {
        p_film: Vec2::new(640.0, 360.0),
        p_lens: Vec2::new(0.5, 0.5),
        time: 0.0,
    };
    let mut lambda = SampledWavelengths::sample_visible(0.3);
    let r = real.camera.sample_ray(&sample, &mut lambda).unwrap();
    assert!(lambda.secondary_terminated() && r.weight > 0.0 && r.weight < 1.0);
    let mut lambda = SampledWavelengths::sample_visible(0.3);
    let r = pin.camera.sample_ray(&sample, &mut lambda).unwrap();
    assert!(!lambda.secondary_terminated() && r.weight == 1.0);
}

/// Lens-file errors name the lens file's own line and column; a missing file names
/// the scene's parameter.
#[test]
fn lens_file_errors_name_the_lens_file() {
    let dir = TempDir::new("lens-errors");
    dir.write(
        "bad.dat",
        "# comment\n50 5 1.5 20\n-50 40 glass-nonesuch 20\n",
    );
    let e = try_load_in(
        r#"Camera "realistic" "string lensfile" "bad.dat""#,
        &dir,
        LoadOptions::default(),
    )
    .err()
    .expect("an error");
    assert!(
        e.contains("bad.dat:3:8:") && e.contains("glass-nonesuch"),
        "{e}"
    );
    let e = try_load_in(
        r#"Camera "realistic" "string lensfile" "none.dat""#,
        &dir,
        LoadOptions::default(),
    )
    .err()
    .expect("an error");
    assert!(e.contains("none.dat"), "{e}");
}

/// Paraxial (y, n u) ray-transfer matrices of a lens file's interfaces, object side
/// first: refraction by power (n' - n) / R, then transfer by t / n'. Returns the system
/// matrix's effective focal length -1/C and back focal distance -A/C (mm).
fn paraxial_efl_bfd(elements: &[(f64, f64, f64)]) -> (f64, f64) {
    let mul = |a: [[f64; 2]; 2], b: [[f64; 2]; 2]| {
        let mut m = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                m[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
            }
        }
        m
    };
    let mut sys = [[1.0, 0.0], [0.0, 1.0]];
    let mut n = 1.0;
    for (k, &(r, t, eta)) in elements.iter().enumerate() {
        // A stop (radius 0, eta 0) is a plane in air.
        let n2 = if eta == 0.0 { 1.0 } else { eta };
        let power = if r == 0.0 { 0.0 } else { (n2 - n) / r };
        sys = mul([[1.0, 0.0], [-power, 1.0]], sys);
        if k + 1 < elements.len() {
            sys = mul([[1.0, t / n2], [0.0, 1.0]], sys);
        }
        n = n2;
    }
    let (a, c) = (sys[0][0], sys[1][0]);
    (-1.0 / c, -a / c)
}

/// pbrt-v4's own double-Gauss lens file (tabs, a stop with eta 0, a last element of
/// thickness 0) parses, and prism's ray-traced thick lens has the focal length and back
/// focal distance of the paraxial matrix calculation within 1e-4 (the traced rays sit at
/// h = 1/1000 of the film diagonal, about 0.04 mm, so spherical aberration moves the
/// focus by the order of h^2/f, about 1e-6 relative; measured: 1e-7).
#[test]
fn pbrt_double_gauss_matches_paraxial_optics() {
    let text = std::fs::read_to_string(lens_dir().join("dgauss.50mm.dat")).unwrap();
    let rows: Vec<(f64, f64, f64)> = text
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|s| s.parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .collect();
    assert_eq!(rows.len(), 11);
    let (efl, bfd) = paraxial_efl_bfd(&rows);
    let l = shipped("dgauss.50mm.dat", 1e3);
    assert_eq!(l.elements().len(), 11);
    let tl = l.thick_lens(550.0).unwrap();
    let efl_prism = tl.focal_length() * 1e3;
    let bfd_prism = (l.rear_z() - tl.film.focal) * 1e3;
    eprintln!("double Gauss: efl {efl_prism} mm (paraxial {efl}), bfd {bfd_prism} mm ({bfd})");
    assert!((efl_prism - efl).abs() < 1e-4 * efl, "{efl_prism} vs {efl}");
    assert!((bfd_prism - bfd).abs() < 1e-4 * bfd, "{bfd_prism} vs {bfd}");
    assert!((efl - 50.0).abs() < 2.0, "a 50 mm lens: {efl}");
}

/// pbrt-v4's spherical camera: every pixel looks along its direction of the map, with
/// the map's z axis turned to camera space's up. A camera at the origin looking along
/// world +z (up +y) sees a two-sided emitter filling the half-space beyond the plane at
/// distance 1 along `axis`: pixels whose direction (the pixel centre's, recomputed here
/// from pbrt-v4's formulas) points into that half-space by more than `margin` (which
/// covers the pixel's footprint) see the emitter (luminance above 0.5), and those
/// pointing away by as much see nothing (exactly 0).
#[test]
fn spherical_camera_maps_pixels_to_pbrt_directions() {
    use prism::light::mapping::equal_area_square_to_sphere;
    use std::f32::consts::PI;
    let equirect = |uv: Vec2| {
        let (theta, phi) = (PI * uv.y, 2.0 * PI * uv.x);
        glam::Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        )
    };
    let equal_area = |uv: Vec2| {
        let d = equal_area_square_to_sphere(uv);
        glam::Vec3::new(d.x, d.z, d.y)
    };
    let cases: [(&str, (u32, u32), &dyn Fn(Vec2) -> glam::Vec3, f32); 2] = [
        ("equirectangular", (64, 32), &equirect, 0.2),
        ("equalarea", (32, 32), &equal_area, 0.3),
    ];
    for (mapping, (w, h), dir, margin) in cases {
        for axis in [
            [0.0f32, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0],
        ] {
            let a = glam::Vec3::from_array(axis);
            // The emitter: a square of half-side 1000 on the plane d . a = 1.
            let f = prism::geometry::Frame::from_z(a);
            let corner = |sx: f32, sy: f32| a + (f.x * sx + f.y * sy) * 1000.0;
            let quad: Vec<String> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .iter()
                .map(|&(sx, sy)| {
                    let p = corner(sx, sy);
                    format!("{} {} {}", p.x, p.y, p.z)
                })
                .collect();
            let src = format!(
                r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "spherical" "string mapping" "{mapping}"
Film "rgb" "integer xresolution" {w} "integer yresolution" {h}
PixelFilter "box"
Sampler "independent" "integer pixelsamples" 16
Integrator "path" "integer maxdepth" 1
WorldBegin
AreaLightSource "diffuse" "rgb L" [1 1 1] "bool twosided" true
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point3 P" [{}]
"#,
                quad.join("  ")
            );
            let scene = load_str(&src, "s.pbrt", Path::new("."), LoadOptions::default())
                .unwrap_or_else(|e| panic!("{e}"))
                .scene;
            let opts = RenderOptions {
                spp: scene.settings.spp,
                seed: 1,
                time_limit: None,
            };
            let (film, _) = render(&scene, &opts, &|_, _| {}, &AtomicBool::new(false));
            let rgb = film.to_rgb(1.0);
            let (mut lit, mut dark) = (0, 0);
            for y in 0..h {
                for x in 0..w {
                    let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                    let c = dir(uv).dot(a);
                    let l = luminance(rgb[(y * w + x) as usize]);
                    if c > margin {
                        assert!(l > 0.5, "{mapping} axis {axis:?} pixel ({x}, {y}): {l}");
                        lit += 1;
                    } else if c < -margin {
                        assert_eq!(l, 0.0, "{mapping} axis {axis:?} pixel ({x}, {y})");
                        dark += 1;
                    }
                }
            }
            assert!(
                lit > (w * h / 4) as usize && dark > (w * h / 4) as usize,
                "{lit} {dark}"
            );
        }
    }
}

/// An unknown mapping is an error at its parameter; pbrt-v4's ignored lens and screen
/// parameters are accepted, `fov` is not (pbrt-v4 leaves it unused).
#[test]
fn spherical_camera_parameters() {
    let load = |cam: &str| {
        load_str(
            &format!("Camera \"spherical\" {cam}\nWorldBegin\n"),
            "s.pbrt",
            Path::new("."),
            LoadOptions::default(),
        )
        .map(|_| ())
        .map_err(|e| e.to_string())
    };
    let e = load("\"string mapping\" \"cubemap\"").unwrap_err();
    assert!(
        e.starts_with("s.pbrt:1:20: ") && e.contains("cubemap"),
        "{e}"
    );
    load("\"float lensradius\" 0.1 \"float focaldistance\" 3 \"float frameaspectratio\" 2 \"float screenwindow\" [-1 1 -1 1]")
        .unwrap();
    let e = load("\"float fov\" 45").unwrap_err();
    assert!(e.contains("fov"), "{e}");
}
