//! Depth of field against closed forms (thin-lens optics), rendering small emissive
//! spheres on black with `maxdepth 0` (camera rays see emission only) and a box pixel
//! filter, each in a crop window around the optical axis.
//!
//! The blur of a point at distance s, for a lens of diameter d focused at u: the cone of
//! rays from the lens disk to the point meets the plane of focus in a disk of diameter
//! d |s - u| / s (similar triangles from the point), and the lens images that plane onto
//! the sensor, at v with 1/f = 1/u + 1/v, magnified by v / u. So the circle of confusion
//! on the sensor is c = d |s - u| / s * v / u, in pixels c * (image width / sensor width).
//! (Without the 1/u the "diameter" would be a length times u / 1 m, 1.5 times too large
//! at u = 1.5 m; the renders below match the v / u form to about 1%.)
//!
//! Measuring a blur: the image of a sphere through the lens is the CoC disk convolved
//! with the sphere's own (pinhole) image, a smaller disk. Their convolution is flat in the
//! middle, at L * (smaller area / larger area), and holds L * (sphere image area) in total,
//! so total / plateau is the area of the larger disk, whatever the smaller one's size:
//! the measured diameter is max(CoC, sphere image). Noise: a pixel's value is a fraction
//! of hits times the spectral estimate Y of luminance, so its variance is at most
//! mean * E[Y^2] / spp, which the plateau's spread bounds; the diameter's standard error
//! follows, and each test asserts that 4 of them are well inside the 5% tolerance.

use prism::imageio::{write_png, RgbImage};
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions};
use prism::spectrum::color::luminance;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::common::*;

/// A rendered crop: luminance per pixel, with each pixel centre's offset in pixels from
/// the optical axis (x right, y up).
struct Crop {
    lum: Vec<f64>,
    offset: Vec<(f64, f64)>,
    spp: u32,
}

fn render_crop(src: &str, dir: &Path, seed: u64) -> Crop {
    let scene = load_str(src, "dof.pbrt", dir, LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene should load: {e}\n{src}"))
        .scene;
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed,
        time_limit: None,
    };
    let (film, stats) = render(&scene, &opts, &|_, _| {}, &AtomicBool::new(false));
    assert_eq!(stats.non_finite, 0);
    let (fw, fh) = scene.settings.resolution;
    let [x0, y0, x1, _] = scene.settings.pixel_bounds;
    let w = x1 - x0;
    let rgb = film.to_rgb(1.0);
    let offset = (0..rgb.len() as u32)
        .map(|i| {
            let (x, y) = (x0 + i % w, y0 + i / w);
            (
                x as f64 + 0.5 - fw as f64 / 2.0,
                fh as f64 / 2.0 - (y as f64 + 0.5),
            )
        })
        .collect();
    Crop {
        lum: rgb.iter().map(|p| luminance(*p) as f64).collect(),
        offset,
        spp: scene.settings.spp,
    }
}

impl Crop {
    /// The bound k on a pixel's variance per unit mean (Var <= k * mean), from the pixels
    /// within `r` of `centre`, where the image is flat: k = s^2 / m + m / spp (see the
    /// module's notes). Also the plateau's mean and pixel count.
    fn variance_per_mean(&self, centre: (f64, f64), r: f64) -> (f64, f64, usize) {
        let v: Vec<f64> = self
            .lum
            .iter()
            .zip(&self.offset)
            .filter(|(_, o)| (o.0 - centre.0).hypot(o.1 - centre.1) <= r)
            .map(|(l, _)| *l)
            .collect();
        let n = v.len();
        assert!(n >= 10, "plateau of {n} pixels");
        let m = v.iter().sum::<f64>() / n as f64;
        let s2 = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        (m, s2 / m + m / self.spp as f64, n)
    }

    /// Blur diameter in pixels, 2 sqrt(total / (pi plateau)), and its standard error; the
    /// plateau is the mean over pixels whose centres lie within `r_plateau` of the axis.
    fn diameter(&self, r_plateau: f64) -> (f64, f64) {
        let total: f64 = self.lum.iter().sum();
        let (m, k, n) = self.variance_per_mean((0.0, 0.0), r_plateau);
        let rel_total = (k / total).sqrt();
        let rel_plateau = (k / (m * n as f64)).sqrt();
        let d = 2.0 * (total / (PI * m)).sqrt();
        (d, 0.5 * d * rel_total.hypot(rel_plateau))
    }
}

/// A film of `w` x `h` pixels cropped to a square of half-size `half` pixels around the
/// centre, a box filter, `spp` independent samples, emission only.
fn options(w: u32, h: u32, half: f64, spp: u32) -> String {
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    format!(
        "Film \"rgb\" \"integer xresolution\" {w} \"integer yresolution\" {h}
    \"float cropwindow\" [{} {} {} {}]
Sampler \"independent\" \"integer pixelsamples\" {spp}
PixelFilter \"box\"
Integrator \"path\" \"integer maxdepth\" 0
",
        (cx - half) / w as f64,
        (cx + half) / w as f64,
        (cy - half) / h as f64,
        (cy + half) / h as f64,
    )
}

/// A white emissive sphere of radius `rho` on the axis at distance `s`.
fn sphere(s: f64, rho: f64) -> String {
    format!(
        "WorldBegin
AttributeBegin
AreaLightSource \"diffuse\" \"rgb L\" [1 1 1]
Material \"diffuse\" \"rgb reflectance\" [0 0 0]
Translate 0 0 {s}
Shape \"sphere\" \"float radius\" {rho}
AttributeEnd
"
    )
}

/// A physical 36 x 24 mm camera; the circle of confusion in mm at distance s
/// (c = d |s - u| / s * v / u), and the pixels per unit of the z = 1 screen plane.
struct Lens {
    f_mm: f64,
    n: f64,
    u: f64,
}

impl Lens {
    fn v(&self) -> f64 {
        let f = self.f_mm / 1000.0;
        f * self.u / (self.u - f)
    }
    fn coc_mm(&self, s: f64) -> f64 {
        let d = self.f_mm / self.n;
        d * (s - self.u).abs() / s * self.v() / self.u
    }
    /// Pixels per screen unit for an image `w` pixels wide: w * v / sensor width.
    fn px_per_unit(&self, w: u32) -> f64 {
        w as f64 * self.v() * 1000.0 / 36.0
    }
    fn camera(&self) -> String {
        format!(
            "Camera \"perspective\" \"float focallength\" {} \"float fstop\" {} \"float focusdistance\" {}\n",
            self.f_mm, self.n, self.u
        )
    }
}

/// Renders a sphere at `s` through `lens` on a film sized so `c_target_mm` on the sensor
/// is 48 pixels, the sphere's own image `a_px` across; returns the predicted diameter
/// max(CoC, a_px) and the measured one with its standard error, in pixels.
fn measure_blur(lens: &Lens, s: f64, c_target_mm: f64, a_px: f64, spp: u32) -> (f64, f64, f64) {
    // 48 pixels across c_target_mm; the width a multiple of 6 keeps the image at 3:2.
    let w = ((48.0 * 36.0 / c_target_mm / 6.0).round() as u32) * 6;
    let h = w / 3 * 2;
    let ppu = lens.px_per_unit(w);
    let c_px = lens.coc_mm(s) * w as f64 / 36.0;
    let rho = 0.5 * a_px / ppu * s;
    let half = (c_px.max(a_px) / 2.0 + 4.0).ceil();
    let src = format!(
        "{}{}{}",
        options(w, h, half, spp),
        lens.camera(),
        sphere(s, rho)
    );
    let img = render_crop(&src, Path::new("."), 7);
    // Flat where the smaller disk lies wholly inside the larger, less a pixel.
    let r_plateau = (c_px - a_px).abs() / 2.0 - 1.0;
    assert!(r_plateau >= 2.0, "no plateau at s = {s}");
    let (d, se) = img.diameter(r_plateau);
    (c_px.max(a_px), d, se)
}

/// The circle of confusion of a sphere three distances in front of and three behind the
/// plane of focus (f = 50 mm, f/2, focused at 1.5 m) matches c = d |s - u| / s * v / u
/// within 5% (without the 1/u it would be 1.5 times larger).
#[test]
fn blur_is_the_circle_of_confusion() {
    let lens = Lens {
        f_mm: 50.0,
        n: 2.0,
        u: 1.5,
    };
    for s in [0.8, 1.0, 1.2, 1.9, 2.5, 4.5] {
        let (want, got, se) = measure_blur(&lens, s, lens.coc_mm(s), 14.4, 256);
        eprintln!("s = {s}: CoC {want:.2} px, measured {got:.2} +- {se:.2}");
        assert!(4.0 * se < 0.025 * want, "too noisy: se {se} at s = {s}");
        assert!(
            (got - want).abs() < 0.05 * want,
            "s = {s}: blur {got:.2} px, CoC {want:.2} px"
        );
    }
}

/// Spheres at the near and far limits of acceptable sharpness (f = 50 mm, f/4, focused
/// at 2 m, C = 0.2 mm; H = f^2 / (N C) + f, near = u (H - f) / (H + u - 2f),
/// far = u (H - f) / (H - u)) blur by C within 5%; spheres between them are sharper.
#[test]
fn depth_of_field_limits() {
    let lens = Lens {
        f_mm: 50.0,
        n: 4.0,
        u: 2.0,
    };
    let c = 0.2;
    let f = lens.f_mm / 1000.0;
    let h = (lens.f_mm * lens.f_mm / (lens.n * c) + lens.f_mm) / 1000.0;
    let near = lens.u * (h - f) / (h + lens.u - 2.0 * f);
    let far = lens.u * (h - f) / (h - lens.u);
    let c_px = 48.0;
    for s in [near, far] {
        let (_, got, se) = measure_blur(&lens, s, c, 14.4, 256);
        eprintln!("limit {s:.4} m: measured {got:.2} +- {se:.2} px, C = {c_px} px");
        assert!(4.0 * se < 0.025 * c_px, "too noisy: se {se}");
        assert!((got - c_px).abs() < 0.05 * c_px, "at {s}: {got} vs {c_px}");
    }
    // A smaller sphere, so that the measurement (the larger of CoC and sphere image)
    // resolves blurs well below C.
    for s in [0.5 * (near + lens.u), lens.u, 0.5 * (lens.u + far)] {
        let (_, got, se) = measure_blur(&lens, s, c, 7.2, 256);
        eprintln!("inside {s:.4} m: measured {got:.2} +- {se:.2} px");
        assert!(
            got + 4.0 * se < c_px,
            "at {s}: {got} px is not sharper than C"
        );
    }
}

/// A pinhole (lensradius 0) renders spheres at 0.5, 2 and 8 units with the edge of their
/// analytic image (radius rho / sqrt(s^2 - rho^2) screen units): every pixel whose
/// square lies outside the image is exactly black, every pixel inside it is the
/// emitter's luminance 1 (within 4 standard errors of the mean), so the edge is one pixel
/// wide; and the measured diameter matches within half a pixel.
#[test]
fn pinhole_is_sharp_at_every_distance() {
    let (w, fov) = (512u32, 20.0f64);
    let ppu = w as f64 / (2.0 * (fov.to_radians() / 2.0).tan());
    for s in [0.5f64, 2.0, 8.0] {
        let rho = 0.02 * s;
        let r = rho / (s * s - rho * rho).sqrt() * ppu;
        let src = format!(
            "{}Camera \"perspective\" \"float fov\" {fov}\n{}",
            options(w, w, (r + 5.0).ceil(), 16),
            sphere(s, rho)
        );
        let img = render_crop(&src, Path::new("."), 3);
        let half_diag = std::f64::consts::FRAC_1_SQRT_2;
        let mut inside = Vec::new();
        for (l, o) in img.lum.iter().zip(&img.offset) {
            let dist = o.0.hypot(o.1);
            if dist > r + half_diag {
                assert_eq!(*l, 0.0, "s = {s}: light outside the image at {o:?}");
            } else if dist < r - half_diag {
                inside.push(*l);
            }
        }
        let n = inside.len() as f64;
        let m = inside.iter().sum::<f64>() / n;
        let sd = (inside.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!(
            (m - 1.0).abs() < 4.0 * sd / n.sqrt(),
            "s = {s}: inside mean {m}"
        );
        assert!(
            inside.iter().all(|&l| l > 0.5),
            "s = {s}: a dark pixel inside"
        );
        let (d, se) = img.diameter(r - 2.0);
        eprintln!(
            "pinhole s = {s}: diameter {d:.2} +- {se:.2} px, analytic {:.2}",
            2.0 * r
        );
        assert!((d - 2.0 * r).abs() < 0.5, "s = {s}: {d} vs {}", 2.0 * r);
    }
}

/// The bokeh of a sphere 2 units away, or 2/3 with `front` (the same blur in front of
/// the focus plane), through `aperture` (pbrt's parameters: fov 30, lens radius 0.02,
/// focused at 1), 100 pixels across per lens diameter; the sphere's own image is `a_px`
/// across. Returns the crop and the bokeh's radius per unit lens radius, in pixels.
fn bokeh(aperture: &str, front: bool, dir: &Path, a_px: f64, spp: u32) -> (Crop, f64) {
    let (r, u) = (0.02f64, 1.0f64);
    let s = if front { 2.0 / 3.0 } else { 2.0 };
    // Blur per unit lens radius on the screen: r |s - u| / (s u).
    let per_radius = r * (s - u).abs() / (s * u);
    let tan = (15.0f64).to_radians().tan();
    // An even width puts the axis on a pixel corner.
    let w = (50.0 / per_radius * tan).round() as u32 * 2;
    let ppu = w as f64 / (2.0 * tan);
    let rho = 0.5 * a_px / ppu * s;
    let half = (50.0 + a_px / 2.0 + 4.0).ceil();
    let src = format!(
        "{}Camera \"perspective\" \"float fov\" 30 \"float lensradius\" {r} \"float focaldistance\" {u} {aperture}\n{}",
        options(w, w, half, spp),
        sphere(s, rho)
    );
    (render_crop(&src, dir, 11), per_radius * ppu)
}

/// Membership of a point (x, y) of the unit lens in an aperture.
type Inside<'a> = &'a dyn Fn(f64, f64) -> bool;

/// Whether the wedge of `sector` / 2 around a vertex direction holds the direction of
/// (x, y) (the other half of each sector is around an edge normal).
fn in_vertex_wedge(x: f64, y: f64, vertex_angle: f64, sector: f64) -> bool {
    let phi = (y.atan2(x) - vertex_angle).rem_euclid(sector);
    !(sector / 4.0..3.0 * sector / 4.0).contains(&phi)
}

/// Energy in the wedges around the polygon's vertex directions over that in the wedges
/// around its edge normals (each wedge pi / n wide, so they tile the plane), with its
/// standard error. For a regular n-gon with circumradius R the boundary in the sector
/// of a vertex (at angle 0) is R cos(pi/n) / cos(phi - pi/n), so the ratio is
/// (tan(pi/n) - tan(pi/2n)) / tan(pi/2n) = 1 / cos(pi/n): the ratio of the polygon's
/// extent along a vertex direction to that along an edge normal. A circle gives 1.
fn vertex_edge_ratio(img: &Crop, n: u32, vertex_angle: f64) -> (f64, f64) {
    let sector = 2.0 * PI / n as f64;
    let (mut ev, mut ee) = (0.0, 0.0);
    for (l, o) in img.lum.iter().zip(&img.offset) {
        if in_vertex_wedge(o.0, o.1, vertex_angle, sector) {
            ev += l;
        } else {
            ee += l;
        }
    }
    let (_, k, _) = img.variance_per_mean((0.0, 0.0), 20.0);
    let ratio = ev / ee;
    (ratio, ratio * (k / ev + k / ee).sqrt())
}

/// The same ratio for the ideal image: the aperture (`inside`, on the unit lens) scaled
/// by `scale` pixels (turned by 180 degrees in front of focus), convolved with the
/// sphere's image (a disk `a_px` across), binned into pixels with the axis on a pixel
/// corner. By Monte Carlo over 2^21 points, rejection-sampled independently of prism.
fn ideal_ratio(
    inside: &dyn Fn(f64, f64) -> bool,
    front: bool,
    scale: f64,
    a_px: f64,
    n: u32,
    vertex_angle: f64,
) -> (f64, f64) {
    let mut rng = prism::sampling::Pcg32::new(5, 1);
    let mut uniform = || 2.0 * rng.uniform() as f64 - 1.0;
    let sector = 2.0 * PI / n as f64;
    let (mut nv, mut ne) = (0u64, 0u64);
    for _ in 0..1 << 21 {
        let (x, y) = loop {
            let (x, y) = (uniform(), uniform());
            if inside(x, y) {
                break (x, y);
            }
        };
        let (dx, dy) = loop {
            let (x, y) = (uniform(), uniform());
            if x * x + y * y <= 1.0 {
                break (x, y);
            }
        };
        let flip = if front { -1.0 } else { 1.0 };
        let px = (flip * x * scale + 0.5 * a_px * dx).floor() + 0.5;
        let py = (flip * y * scale + 0.5 * a_px * dy).floor() + 0.5;
        if in_vertex_wedge(px, py, vertex_angle, sector) {
            nv += 1;
        } else {
            ne += 1;
        }
    }
    let r = nv as f64 / ne as f64;
    (r, r * (1.0 / nv as f64 + 1.0 / ne as f64).sqrt())
}

/// A pentagonal aperture with a vertex straight up makes pentagonal bokeh: behind the
/// focus plane the vertex wedges hold about 1 / cos(36 deg) = 1.236 times the energy of
/// the edge wedges; in front of it, where the bokeh is the aperture turned by 180
/// degrees (which swaps a pentagon's vertices and edge normals), about cos(36 deg); a
/// circular aperture gives 1. The sphere's own image (24 pixels across, so that enough
/// samples hit it) rounds the 100-pixel bokeh's corners, so the render is compared with
/// the ideal image's ratio computed with that blur, within 4 combined standard errors.
#[test]
fn polygonal_aperture_makes_polygonal_bokeh() {
    let polygon = "\"string aperture\" \"polygon\" \"integer blades\" 5 \"float bladerotation\" 90";
    let vertex = |k: u32| {
        let phi = PI / 2.0 + 2.0 * PI * k as f64 / 5.0;
        (phi.cos(), phi.sin())
    };
    let pentagon = move |x: f64, y: f64| {
        (0..5).all(|k| {
            let (a, b) = (vertex(k), vertex(k + 1));
            (b.0 - a.0) * (y - a.1) - (b.1 - a.1) * (x - a.0) >= 0.0
        })
    };
    let circle = |x: f64, y: f64| x * x + y * y <= 1.0;
    let a_px = 24.0;
    let cos = (PI / 5.0).cos();
    let cases: [(&str, Inside, bool, f64); 3] = [
        (polygon, &pentagon, false, 1.0 / cos),
        (polygon, &pentagon, true, cos),
        ("", &circle, false, 1.0),
    ];
    for (aperture, inside, front, nominal) in cases {
        let (img, scale) = bokeh(aperture, front, Path::new("."), a_px, 256);
        let (ratio, se) = vertex_edge_ratio(&img, 5, PI / 2.0);
        let (want, se_want) = ideal_ratio(inside, front, scale, a_px, 5, PI / 2.0);
        eprintln!(
            "{aperture:?} front {front}: ratio {ratio:.4} +- {se:.4}, ideal {want:.4} +- {se_want:.4}, sharp {nominal:.4}"
        );
        assert!(se < 0.01 * want, "too noisy: se {se}");
        assert!(
            (ratio - want).abs() < 4.0 * se.hypot(se_want),
            "{aperture:?} (front {front}): vertex/edge energy {ratio} vs {want}"
        );
    }
}

/// An aperture image (an L: the left three columns and bottom three rows of 8 x 8
/// pixels) reproduces its shape: behind the focus plane the bokeh, mapped back to lens
/// coordinates, has the image's centroid, covariance and anisotropy var x - var y
/// (moments the sphere's round image and the square pixels, which convolve the bokeh
/// isotropically, leave unchanged), within 4 standard errors; and no light falls where
/// the image is opaque.
#[test]
fn aperture_image_shapes_the_bokeh() {
    let dir = TempDir::new("dof-aperture");
    let open = |col: usize, row: usize| col < 3 || row >= 5;
    let pixels = (0..64)
        .map(|i| {
            if open(i % 8, i / 8) {
                [1.0; 3]
            } else {
                [0.0; 3]
            }
        })
        .collect();
    write_png(
        &dir.join("l.png"),
        &RgbImage {
            width: 8,
            height: 8,
            pixels,
        },
    )
    .expect("write aperture");
    let a_px = 24.0;
    let (img, scale) = bokeh("\"string aperture\" \"l.png\"", false, &dir, a_px, 256);
    // The image's moments in lens coordinates (x right, y up; pixels 1/4 wide, and
    // uniform within a pixel, which adds the same 1/192 to both variances).
    let cells: Vec<(f64, f64, f64)> = (0..64)
        .filter(|i| open(i % 8, i / 8))
        .map(|i| {
            (
                (i % 8) as f64 * 0.25 - 0.875,
                0.875 - (i / 8) as f64 * 0.25,
                1.0,
            )
        })
        .collect();
    let moments = |v: &[(f64, f64, f64)]| {
        let w: f64 = v.iter().map(|p| p.2).sum();
        let mx = v.iter().map(|p| p.0 * p.2).sum::<f64>() / w;
        let my = v.iter().map(|p| p.1 * p.2).sum::<f64>() / w;
        let cxy = v.iter().map(|p| (p.0 - mx) * (p.1 - my) * p.2).sum::<f64>() / w;
        let aniso = v
            .iter()
            .map(|p| ((p.0 - mx).powi(2) - (p.1 - my).powi(2)) * p.2)
            .sum::<f64>()
            / w;
        [mx, my, cxy, aniso]
    };
    let want = moments(&cells);
    let pts: Vec<(f64, f64, f64)> = img
        .lum
        .iter()
        .zip(&img.offset)
        .map(|(l, o)| (o.0 / scale, o.1 / scale, *l))
        .collect();
    let got = moments(&pts);
    // Standard errors: Var(sum l g) <= k sum l g^2 for each moment's summand g; k from
    // the flat middle of the L's open corner block, centred at (-0.625, -0.625).
    let (_, k, _) = img.variance_per_mean((-0.625 * scale, -0.625 * scale), 10.0);
    let total: f64 = img.lum.iter().sum();
    let se = |g: &dyn Fn(f64, f64) -> f64| {
        let s2: f64 = pts.iter().map(|p| p.2 * g(p.0, p.1).powi(2)).sum();
        (k * s2).sqrt() / total
    };
    let ses = [
        se(&|x, _| x - got[0]),
        se(&|_, y| y - got[1]),
        se(&|x, y| (x - got[0]) * (y - got[1]) - got[2]),
        se(&|x, y| (x - got[0]).powi(2) - (y - got[1]).powi(2) - got[3]),
    ];
    for i in 0..4 {
        eprintln!(
            "moment {i}: {:.4} +- {:.4}, image {:.4}",
            got[i], ses[i], want[i]
        );
        assert!(ses[i] < 0.01, "moment {i} too noisy");
        assert!(
            (got[i] - want[i]).abs() < 4.0 * ses[i],
            "moment {i}: bokeh {} vs image {}",
            got[i],
            want[i]
        );
    }
    // The opaque top-right block, a pixel (of the bokeh) clear of the sphere's image.
    let margin = (a_px / 2.0 + 1.5) / scale;
    let mut checked = 0;
    for p in &pts {
        if p.0.min(p.1) > -0.25 + margin && p.0.max(p.1) < 1.0 - margin {
            assert_eq!(
                p.2, 0.0,
                "light behind the opaque part at {:.2}, {:.2}",
                p.0, p.1
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} pixels checked");
}

/// tan of the half-angles to the right and top edges' centres of a `w` x `h` film
/// through the lens centre.
fn half_angles(camera: &str, w: u32, h: u32) -> (f64, f64) {
    let s = scene(&format!(
        "Film \"rgb\" \"integer xresolution\" {w} \"integer yresolution\" {h}\n{camera}\nWorldBegin\n"
    ));
    let dir = |x: f32, y: f32| {
        let r = s.camera.generate_ray(&prism::camera::CameraSample {
            p_film: glam::Vec2::new(x, y),
            p_lens: glam::Vec2::splat(0.5),
            time: 0.0,
        });
        (r.d.x as f64 / r.d.z as f64, r.d.y as f64 / r.d.z as f64)
    };
    (dir(w as f32, h as f32 / 2.0).0, dir(w as f32 / 2.0, 0.0).1)
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-5 * b.abs().max(1e-3)
}

/// The physical lens frames as a camera with its sensor at v = f u / (u - f): the half
/// width spans (sensor width / 2) / v, so focusing closer narrows the view by v (focus
/// breathing), and so does a longer lens. The image is the largest centred crop of the
/// sensor with the image's aspect.
#[test]
fn physical_lens_field_of_view() {
    let cam = |f: f64, u: f64, extra: &str| {
        format!("Camera \"perspective\" \"float focallength\" {f} \"float fstop\" 2.8 \"float focusdistance\" {u} {extra}")
    };
    let v = |f: f64, u: f64| f * u * 1000.0 / (u * 1000.0 - f);
    // 3:2 film on the 36 x 24 mm sensor: both edges are the sensor's.
    let (tx, ty) = half_angles(&cam(50.0, 1000.0, ""), 300, 200);
    assert!(near(tx, 18.0 / v(50.0, 1000.0)) && near(ty, 12.0 / v(50.0, 1000.0)));
    let (close, _) = half_angles(&cam(50.0, 0.3, ""), 300, 200);
    assert!(near(close, 18.0 / v(50.0, 0.3)), "{close}");
    assert!(
        close < tx * 0.86,
        "focusing at 0.3 m moves the sensor from 50 to 60 mm"
    );
    let (long, _) = half_angles(&cam(100.0, 1000.0, ""), 300, 200);
    assert!(near(long, 18.0 / v(100.0, 1000.0)) && long < 0.51 * tx);
    // A square film uses the sensor's height in both directions; a 2:1 film its width.
    let (sx, sy) = half_angles(&cam(50.0, 2.0, ""), 200, 200);
    assert!(near(sx, 12.0 / v(50.0, 2.0)) && near(sy, sx));
    let (wx, wy) = half_angles(&cam(50.0, 2.0, ""), 400, 200);
    assert!(near(wx, 18.0 / v(50.0, 2.0)) && near(wy, 9.0 / v(50.0, 2.0)));
    // A custom sensor.
    let (cx, cy) = half_angles(
        &cam(
            35.0,
            5.0,
            "\"float sensorwidth\" 23.6 \"float sensorheight\" 15.6",
        ),
        236,
        156,
    );
    assert!(near(cx, 11.8 / v(35.0, 5.0)) && near(cy, 7.8 / v(35.0, 5.0)));
    // Lens radius f / 2N and focus distance carry over to the thin lens.
    let s = scene(&format!("{}\nWorldBegin\n", cam(50.0, 2.0, "")));
    assert!((s.camera.lens_radius - 0.05 / 5.6).abs() < 1e-7);
    assert_eq!(s.camera.focal_distance, 2.0);
    // No f-number: a pinhole with the physical framing.
    let s = scene("Camera \"perspective\" \"float focallength\" 50\nWorldBegin\n");
    assert_eq!(s.camera.lens_radius, 0.0);
}

/// Bad lens and aperture parameters fail at the offending parameter.
#[test]
fn lens_errors_are_located() {
    let cases: [(&str, &str, &[&str]); 10] = [
        (
            "Camera \"perspective\" \"float focallength\" 50 \"float focusdistance\" 0.04",
            "\"float focusdistance\"",
            &["focusdistance", "focal length"],
        ),
        (
            "Camera \"perspective\" \"float focallength\" 50 \"float fstop\" 0",
            "\"float fstop\"",
            &["fstop", "positive"],
        ),
        (
            "Camera \"perspective\" \"float focallength\" -5",
            "\"float focallength\"",
            &["focallength", "positive"],
        ),
        (
            "Camera \"perspective\" \"float focallength\" 50 \"float fov\" 40",
            "\"float fov\"",
            &["fov", "physical"],
        ),
        (
            "Camera \"perspective\" \"float fstop\" 2 \"float lensradius\" 0.1",
            "\"float lensradius\"",
            &["lensradius", "fstop"],
        ),
        (
            "Camera \"perspective\" \"float fstop\" 2",
            "\"float fstop\"",
            &["focallength"],
        ),
        (
            "Camera \"orthographic\" \"float focallength\" 50",
            "\"float focallength\"",
            &["perspective"],
        ),
        (
            "Camera \"perspective\" \"float lensradius\" 0.1 \"string aperture\" \"polygon\" \"integer blades\" 2",
            "\"integer blades\"",
            &["blades", "3"],
        ),
        (
            "Camera \"perspective\" \"float lensradius\" 0.1 \"integer blades\" 6",
            "\"integer blades\"",
            &["polygon"],
        ),
        (
            "Camera \"perspective\" \"float lensradius\" 0.1 \"string aperture\" \"hexagon\"",
            "\"string aperture\"",
            &["hexagon", "circle", "polygon"],
        ),
    ];
    for (camera, at, mentions) in cases {
        assert_error_at(&format!("{camera}\nWorldBegin\n"), at, mentions);
    }
}

/// An aperture shape on a pinhole has no effect: a warning, not an error.
#[test]
fn aperture_on_a_pinhole_warns() {
    let l = load("Camera \"perspective\" \"string aperture\" \"polygon\"\nWorldBegin\n");
    assert!(l.warnings.iter().any(|w| w.to_string().contains("pinhole")));
}

/// A realistic camera's own `focusdistance` and `aperturediameter` are the traced
/// lens's (tests/lens.rs), not the start of prism's physical thin lens.
#[test]
fn realistic_camera_is_not_the_physical_lens() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/lenses");
    let src = "Camera \"realistic\" \"string lensfile\" \"singlet-bk7-50mm.dat\" \"float focusdistance\" 3 \"float aperturediameter\" 2\nWorldBegin\n";
    let l = try_load_in(src, &dir, LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(l.missing.is_empty());
    assert_eq!(l.scene.camera.lens_radius, 0.0);
    assert!(l.scene.camera.realistic.is_some());
}
