//! Dispersion through a 60-degree BK7 prism, against Snell's law with BK7's Sellmeier
//! index (`spectrum::dispersion`).
//!
//! A pinhole camera at the origin looks along +z through the prism, which bends light
//! towards +x by about 38.6 degrees; a thin vertical emissive slit stands 50 units beyond
//! it across the bent beam. Two forms of the check: a white slit rendered once into the
//! spectral film, each 10 nm bucket's image measured on its own; and, independently of
//! the spectral film, one render per wavelength whose slit emits only a narrow band
//! (445-455 nm, resp. 645-655 nm) into the RGB film. Either way a wavelength's image of
//! the slit is a vertical line, and its brightness-weighted centroid column gives the
//! camera angle theta at which that wavelength is seen. The expected
//! angle comes from tracing the ray of angle theta analytically (in the plane y = 0)
//! through both faces with Snell's law and solving for the ray that meets the slit's
//! centre. The film's columns are 0.0094 degrees apart and the slit is 0.05 degrees
//! wide, so 0.2 degrees is ~20 columns: the tolerance the issue asks for is far above
//! the centroid's noise (a few hundredths of a column at 64 spp).

use prism::material::Material;
use prism::scene::builder::{load_str, LoadOptions};
use prism::scene::Scene;
use prism::spectrum::color::luminance;
use prism::spectrum::dispersion::{glass, LAMBDA_D};
use prism::spectrum::Spectrum;
use std::path::Path;

use crate::common::*;

const W: u32 = 640;
const H: u32 = 32;
/// Vertical field of view (the shorter axis), degrees.
const FOV: f64 = 0.3;
/// Distance from the prism's exit face to the slit, and the slit's width.
const L: f64 = 50.0;
const SLIT_W: f64 = 0.044;

type V2 = [f64; 2]; // (x, z)

fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn add(a: V2, b: V2, s: f64) -> V2 {
    [a[0] + b[0] * s, a[1] + b[1] * s]
}
fn dot(a: V2, b: V2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The setup: prism vertices (x, z), slit centre and its lateral direction.
struct Setup {
    tri: [V2; 3],
    slit: V2,
    slit_t: V2,
}

/// An equilateral prism placed at minimum deviation for n_d (inside, the ray runs
/// parallel to the base), the camera's axis meeting the entrance face at its middle.
fn setup() -> Setup {
    let n = glass("glass-BK7").unwrap().model().eval(LAMBDA_D);
    let a = 60f64.to_radians();
    let dev = 2.0 * (n * (a / 2.0).sin()).asin() - a;
    let s = 2.0;
    let u = [(dev / 2.0).sin(), (dev / 2.0).cos()];
    let v = [-(dev / 2.0).cos(), (dev / 2.0).sin()];
    let local = |pu: f64, pv: f64| [u[0] * pu + v[0] * pv, u[1] * pu + v[1] * pv];
    // Base corners and apex in (u along the internal ray, v towards the apex).
    let (b0, b1, apex) = (
        local(-s / 2.0, 0.0),
        local(s / 2.0, 0.0),
        local(0.0, s * 3f64.sqrt() / 2.0),
    );
    let entry_mid = local(-s / 4.0, s * 3f64.sqrt() / 4.0);
    let shift = sub([0.0, 5.0], entry_mid);
    let tri = [b0, b1, apex].map(|p| add(p, shift, 1.0));
    let exit_mid = add(local(s / 4.0, s * 3f64.sqrt() / 4.0), shift, 1.0);
    let e = [dev.sin(), dev.cos()];
    Setup {
        tri,
        slit: add(exit_mid, e, L),
        slit_t: [dev.cos(), -dev.sin()],
    }
}

/// Refracts unit `d` at a surface of unit normal `nrm` (either side) from index `n1`
/// into `n2`.
fn refract(d: V2, nrm: V2, n1: f64, n2: f64) -> V2 {
    let nrm = if dot(d, nrm) > 0.0 {
        [-nrm[0], -nrm[1]]
    } else {
        nrm
    };
    let eta = n1 / n2;
    let ci = -dot(d, nrm);
    let ct = (1.0 - eta * eta * (1.0 - ci * ci)).sqrt();
    assert!(ct.is_finite(), "total internal reflection");
    add([d[0] * eta, d[1] * eta], nrm, eta * ci - ct)
}

/// Where the line o + t d meets the line through `p` along `q`: t.
fn hit(o: V2, d: V2, p: V2, q: V2) -> f64 {
    let nq = [-q[1], q[0]];
    dot(sub(p, o), nq) / dot(d, nq)
}

/// The lateral offset on the slit's line of the camera ray at angle `theta` (radians,
/// towards +x) through the prism of index `n`.
fn slit_offset(s: &Setup, theta: f64, n: f64) -> f64 {
    let [b0, b1, apex] = s.tri;
    let face = |p: V2, q: V2| {
        let t = sub(q, p);
        let l = dot(t, t).sqrt();
        [-t[1] / l, t[0] / l]
    };
    let mut o = [0.0, 0.0];
    let mut d = [theta.sin(), theta.cos()];
    for (p, q, n1, n2) in [(b0, apex, 1.0, n), (apex, b1, n, 1.0)] {
        o = add(o, d, hit(o, d, p, sub(q, p)));
        d = refract(d, face(p, q), n1, n2);
    }
    let t = hit(o, d, s.slit, s.slit_t);
    dot(sub(add(o, d, t), s.slit), s.slit_t)
}

/// The camera angle at which the slit's centre is seen at index `n`, by bisection.
fn expected_theta(s: &Setup, n: f64) -> f64 {
    let (mut lo, mut hi) = ((-3f64).to_radians(), 3f64.to_radians());
    let f_lo = slit_offset(s, lo, n);
    assert!(f_lo * slit_offset(s, hi, n) < 0.0, "the slit is in view");
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if (slit_offset(s, mid, n) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn xyz(p: V2, y: f64) -> String {
    format!("{} {} {}", p[0], y, p[1])
}

/// The prism scene; the slit emits a 10 nm band around `band` nm, or white light.
fn scene_text(s: &Setup, band: Option<f64>) -> String {
    let [b0, b1, apex] = s.tri;
    // Each triangle wound so cross(p0 - p2, p1 - p2) points out of the prism.
    let centre = [
        (b0[0] + b1[0] + apex[0]) / 3.0,
        (b0[1] + b1[1] + apex[1]) / 3.0,
    ];
    let mut p = Vec::new();
    for v in [b0, b1, apex] {
        p.push(xyz(v, -5.0));
    }
    for v in [b0, b1, apex] {
        p.push(xyz(v, 5.0));
    }
    let pos = |i: usize| {
        let v = s.tri[i % 3];
        [v[0], if i < 3 { -5.0 } else { 5.0 }, v[1]]
    };
    let mut idx = Vec::new();
    let mut tri = |a: usize, b: usize, c: usize, out: [f64; 3]| {
        let (pa, pb, pc) = (pos(a), pos(b), pos(c));
        let e1 = [pa[0] - pc[0], pa[1] - pc[1], pa[2] - pc[2]];
        let e2 = [pb[0] - pc[0], pb[1] - pc[1], pb[2] - pc[2]];
        let nrm = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let outward = nrm[0] * out[0] + nrm[1] * out[1] + nrm[2] * out[2] > 0.0;
        idx.push(if outward { [a, b, c] } else { [a, c, b] });
    };
    tri(0, 1, 2, [0.0, -1.0, 0.0]);
    tri(3, 4, 5, [0.0, 1.0, 0.0]);
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        let m = [
            (s.tri[i][0] + s.tri[j][0]) / 2.0,
            (s.tri[i][1] + s.tri[j][1]) / 2.0,
        ];
        let out = [m[0] - centre[0], 0.0, m[1] - centre[1]];
        tri(i, j, j + 3, out);
        tri(i, j + 3, i + 3, out);
    }
    let idx: Vec<String> = idx.iter().flatten().map(|i| i.to_string()).collect();
    let h = SLIT_W / 2.0;
    let corner = |a: f64, y: f64| xyz(add(s.slit, s.slit_t, a), y);
    format!(
        "LookAt 0 0 0  0 0 1  0 1 0
Camera \"perspective\" \"float fov\" {FOV}
Film \"rgb\" \"integer xresolution\" {W} \"integer yresolution\" {H} \"string filename\" \"p.exr\"
Sampler \"independent\" \"integer pixelsamples\" 64
PixelFilter \"box\"
Integrator \"path\" \"integer maxdepth\" 4
WorldBegin
AttributeBegin
Material \"dielectric\" \"spectrum eta\" \"glass-BK7\"
Shape \"trianglemesh\" \"point3 P\" [ {} ] \"integer indices\" [ {} ]
AttributeEnd
AttributeBegin
AreaLightSource \"diffuse\" \"bool twosided\" true \"spectrum L\" [ {} ]
Material \"diffuse\" \"rgb reflectance\" [ 0 0 0 ]
Shape \"trianglemesh\" \"point3 P\" [ {} {} {} {} ] \"integer indices\" [ 0 1 2  0 2 3 ]
AttributeEnd
",
        p.join("  "),
        idx.join(" "),
        match band {
            Some(b) => format!("{} 0 {} 1 {} 1 {} 0", b - 5.0, b - 1.0, b + 1.0, b + 5.0),
            None => "360 1 830 1".to_owned(),
        },
        corner(-h, -20.0),
        corner(h, -20.0),
        corner(h, 20.0),
        corner(-h, 20.0),
    )
}

/// The prism scene `src` (from `scene_text`), loaded.
fn prism_scene(src: &str) -> Scene {
    load_str(src, "prism.pbrt", Path::new("."), LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene should load: {e}\n{src}"))
        .scene
}

/// The measured camera angle (radians) of the slit's image for emission around `band` nm.
fn measured_theta(s: &Setup, band: f64) -> f64 {
    let src = scene_text(s, Some(band));
    let film = render_seeded(&prism_scene(&src), 5);
    let rgb = film.to_rgb(1.0);
    let col: Vec<f64> = (0..W as usize)
        .map(|x| {
            (0..H as usize)
                .map(|y| luminance(rgb[y * W as usize + x]) as f64)
                .sum()
        })
        .collect();
    assert!(
        col.iter().any(|&c| c > 0.0),
        "the slit is seen at {band} nm"
    );
    centroid_theta(&col)
}

/// The camera angle (radians) of the centroid of a slit's image, from its column sums:
/// the brightness-weighted mean column within 15 of the brightest.
fn centroid_theta(col: &[f64]) -> f64 {
    let peak = (0..col.len())
        .max_by(|&a, &b| col[a].total_cmp(&col[b]))
        .unwrap();
    // The line is ~5 columns wide; 15 either side holds it and nothing else.
    let (lo, hi) = (peak.saturating_sub(15), (peak + 16).min(col.len()));
    let (mut sum, mut wsum) = (0.0, 0.0);
    for (x, &c) in col.iter().enumerate().take(hi).skip(lo) {
        sum += c * (x as f64 + 0.5);
        wsum += c;
    }
    let c = sum / wsum;
    // One screen unit is H/2 pixels; the screen spans tan(fov/2) per unit.
    ((c - W as f64 / 2.0) / (H as f64 / 2.0) * (FOV.to_radians() / 2.0).tan()).atan()
}

#[test]
fn bk7_prism_separates_450_and_650_nm_by_snells_law() {
    let s = setup();
    let bk7 = glass("glass-BK7").unwrap().model();
    let mut seen = Vec::new();
    for band in [450.0, 650.0] {
        let want = expected_theta(&s, bk7.eval(band as f32)).to_degrees();
        let got = measured_theta(&s, band).to_degrees();
        assert!(
            (got - want).abs() < 0.2,
            "{band} nm: seen at {got:.3} deg, Snell's law says {want:.3} deg"
        );
        eprintln!("{band} nm: seen at {got:.4} deg, expected {want:.4} deg");
        seen.push((got, want));
    }
    // The prism bends light towards +x, so more deviated light is seen at smaller theta:
    // blue is deviated most, red least, and the spread is BK7's (~0.9 degrees).
    let (blue, red) = (seen[0], seen[1]);
    assert!(red.0 > blue.0, "red {red:?} blue {blue:?}");
    assert!(
        ((red.0 - blue.0) - (red.1 - blue.1)).abs() < 0.1,
        "spread {} vs {}",
        red.0 - blue.0,
        red.1 - blue.1
    );
}

/// The form of the check: one render of a *white* slit, with the spectral film
/// (10 nm buckets over 445-655 nm, centred on 450, 460, ... 650 nm). The slit's image spreads into a spectrum (each
/// bucket's image lies at its own angle, in order, red deviated least), and the buckets
/// around 450 and 650 nm sit where Snell's law with BK7's Sellmeier index puts them,
/// within 0.2 degrees. (A bucket's image is the slit seen over 10 nm of wavelengths, as
/// in the narrow-band renders above; 512 spp give each bucket about 24 samples a pixel.)
#[test]
fn white_slit_spreads_into_a_spectrum_in_the_spectral_film() {
    let s = setup();
    let bk7 = glass("glass-BK7").unwrap().model();
    let src = scene_text(&s, None).replace(
        "Film \"rgb\"",
        "Film \"spectral\" \"integer nbuckets\" 21 \"float lambdamin\" 445 \"float lambdamax\" 655",
    );
    let src = src.replace(
        "\"integer pixelsamples\" 64",
        "\"integer pixelsamples\" 512",
    );
    let film = render_seeded(&prism_scene(&src), 7);
    let b = film.spectral.as_ref().expect("a spectral film");
    let nb = b.settings.buckets as usize;
    assert_eq!(nb, 21);
    // Each bucket's column sums (every pixel took the same samples, so the sums weigh
    // the columns as the radiance does).
    let theta = |bucket: usize| {
        let col: Vec<f64> = (0..W as usize)
            .map(|x| {
                (0..H as usize)
                    .map(|y| b.sums[(y * W as usize + x) * nb + bucket])
                    .sum()
            })
            .collect();
        centroid_theta(&col)
    };
    let angles: Vec<f64> = (0..nb).map(|k| theta(k).to_degrees()).collect();
    // A spectrum: every bucket's image lies beyond the bluer one's (less deviated).
    for k in 1..nb {
        assert!(
            angles[k] > angles[k - 1],
            "bucket {k} ({} nm) at {:.3} deg, not beyond {:.3}",
            b.settings.centre(k),
            angles[k],
            angles[k - 1]
        );
    }
    for lambda in [450.0f32, 650.0] {
        let k = b.settings.bucket(lambda);
        assert!((b.settings.centre(k) - lambda).abs() < 1e-3);
        let want = expected_theta(&s, bk7.eval(lambda) as f64).to_degrees();
        eprintln!(
            "white slit, {lambda} nm bucket: seen at {:.4} deg, expected {want:.4} deg",
            angles[k]
        );
        assert!(
            (angles[k] - want).abs() < 0.2,
            "{lambda} nm: seen at {:.3} deg, Snell's law says {want:.3} deg",
            angles[k]
        );
    }
}

/// The material of the scene's first mesh, `body` given after WorldBegin.
fn material(body: &str) -> Material {
    let s = world(&format!("{body}\n{QUAD}"));
    s.materials[s.mesh_info[0].material as usize].clone()
}

/// The dispersive dielectric's n(lambda), or panic.
fn dispersive_eta(body: &str) -> Spectrum {
    match material(body) {
        Material::DispersiveDielectric { eta, .. } => eta,
        m => panic!("{body}: expected a dispersive dielectric, got {m:?}"),
    }
}

#[test]
fn eta_syntax_named_glasses_pairs_and_prism_models() {
    let bk7 = glass("glass-BK7").unwrap().model();
    for name in ["glass-BK7", "glass-N-BK7"] {
        let eta = dispersive_eta(&format!(
            "Material \"dielectric\" \"spectrum eta\" \"{name}\""
        ));
        assert!((eta.eval(450.0) as f64 - bk7.eval(450.0)).abs() < 1e-5);
    }
    for name in [
        "glass-BAF10",
        "glass-FK51A",
        "glass-LASF9",
        "glass-F5",
        "glass-F10",
    ] {
        dispersive_eta(&format!(
            "Material \"dielectric\" \"spectrum eta\" \"{name}\""
        ));
    }
    let eta = dispersive_eta("Material \"dielectric\" \"spectrum eta\" [ 400 1.53  700 1.51 ]");
    assert!((eta.eval(550.0) - 1.52).abs() < 1e-5);
    let eta = dispersive_eta(
        "Material \"dielectric\" \"float cauchyA\" 1.5 \"float cauchyB\" 0.004 \"float roughness\" 0.2",
    );
    assert!((eta.eval(500.0) - (1.5 + 0.004 / 0.25)).abs() < 1e-5);
    let eta = dispersive_eta("Material \"dielectric\" \"float eta\" 1.5168 \"float abbe\" 64.17");
    assert!((eta.eval(LAMBDA_D) - 1.5168).abs() < 1e-5);
    let (nf, nc) = (eta.eval(486.13), eta.eval(656.27));
    assert!(((1.5168 - 1.0) / (nf - nc) - 64.17).abs() < 0.05);
    let eta = dispersive_eta(
        "Material \"dielectric\" \"float sellmeier\" [ 1.03961212 0.231792344 1.01046945 0.00600069867 0.0200179144 103.560653 ]",
    );
    assert!((eta.eval(650.0) as f64 - bk7.eval(650.0)).abs() < 1e-5);
    // A thin dielectric takes the same forms.
    assert!(matches!(
        material("Material \"thindielectric\" \"spectrum eta\" \"glass-F11\""),
        Material::DispersiveThinDielectric { .. }
    ));
    // A float stays the non-dispersive material.
    assert!(matches!(
        material("Material \"dielectric\" \"float eta\" 1.5"),
        Material::Dielectric { eta, .. } if eta == 1.5
    ));
}

#[test]
fn eta_syntax_errors_are_located() {
    let cases = [
        (
            "Material \"dielectric\" \"spectrum eta\" \"glass-BK7\" \"float cauchyA\" 1.5",
            "\"float cauchyA\"",
            "use one form",
        ),
        (
            "Material \"dielectric\" \"float abbe\" 60 \"float sellmeier\" [ 1 0 0 0.01 0 100 ]",
            "\"float sellmeier\"",
            "use one form",
        ),
        (
            "Material \"dielectric\" \"float cauchyB\" 0.01",
            "\"float cauchyB\"",
            "needs \"cauchyA\"",
        ),
        (
            "Material \"dielectric\" \"float sellmeier\" [ 1 2 3 ]",
            "\"float sellmeier\"",
            "6 values",
        ),
        (
            "Material \"dielectric\" \"float sellmeier\" [ 1 0 0 0.25 0 0 ]",
            "\"float sellmeier\"",
            "not finite and positive",
        ),
        (
            "Material \"dielectric\" \"spectrum eta\" \"glass-BK7\" \"float abbe\" 60",
            "\"spectrum eta\"",
            "n_d",
        ),
        (
            "Material \"dielectric\" \"float eta\" 1.5 \"float abbe\" -3",
            "\"float abbe\"",
            "Abbe number",
        ),
        (
            "Material \"coatedconductor\" \"float cauchyA\" 1.5",
            "\"float cauchyA\"",
            "cauchyA",
        ),
    ];
    for (body, at, what) in cases {
        assert_error_at(&format!("WorldBegin\n{body}\n{QUAD}\n"), at, &[what]);
    }
}
