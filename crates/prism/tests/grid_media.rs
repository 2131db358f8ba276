//! Heterogeneous media (uniformgrid, rgbgrid) against closed forms, rendered through
//! the volpath integrator. Fixed seeds; each tolerance is a few standard errors measured
//! from the image's independent pixels (box filter), and each test checks that those
//! errors are small enough for its tolerance to mean something.
//!
//! - Beer's law through a grid whose density ramps linearly along the ray, placed by a
//!   transform at MakeNamedMedium: T = exp(-sigma_t * integral of the interpolated
//!   density), per wavelength;
//! - a temperature grid emits a blackbody at (T - offset) * scale: its spectrum has the
//!   shape of `"blackbody Le"` at that temperature, and it scales with (1 - transmittance);
//! - an RGB grid absorbs per colour;
//! - grid errors name the place.

use crate::common::render_seeded;
use prism::film::Film;
use prism::scene::builder::{load_str, LoadOptions};
use prism::scene::Scene;
use std::path::Path;

fn load(src: &str) -> Scene {
    load_str(src, "grid.pbrt", Path::new("."), LoadOptions::default())
        .unwrap_or_else(|e| panic!("scene should load: {e}\n{src}"))
        .scene
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Per-pixel values of bucket `b` of a spectral film.
fn bucket(film: &Film, b: usize) -> Vec<f64> {
    let sb = film.spectral.as_ref().expect("a spectral film");
    let nb = sb.settings.buckets as usize;
    sb.values()
        .iter()
        .skip(b)
        .step_by(nb)
        .map(|&v| v as f64)
        .collect()
}

fn check(what: &str, m: f64, se: f64, expected: f64, rel: f64) {
    eprintln!(
        "{what}: {m:.5} +- {se:.5}, expected {expected:.5} ({:+.3} %)",
        (m / expected - 1.0) * 100.0
    );
    assert!(
        4.0 * se <= rel * expected.abs(),
        "{what}: se {se} too large"
    );
    assert!(
        (m - expected).abs() <= 4.0 * se && (m / expected - 1.0).abs() <= rel,
        "{what}: {m} +- {se} vs {expected}"
    );
}

/// Orthographic camera down +z over [-1,1]^2, box filter, spectral film of 4 buckets of
/// 100 nm from 400 nm.
fn header(res: u32, spp: u32, maxdepth: u32) -> String {
    format!(
        "LookAt 0 0 0  0 0 1  0 1 0\nCamera \"orthographic\"\n\
         Film \"spectral\" \"integer xresolution\" {res} \"integer yresolution\" {res} \
         \"integer nbuckets\" 4 \"float lambdamin\" 400 \"float lambdamax\" 800\n\
         PixelFilter \"box\" \"float xradius\" 0.5 \"float yradius\" 0.5\n\
         Sampler \"independent\" \"integer pixelsamples\" {spp}\n\
         Integrator \"volpath\" \"integer maxdepth\" {maxdepth}\nWorldBegin\n"
    )
}

fn quad_z(z: f32, s: f32, facing_camera: bool) -> String {
    let idx = if facing_camera {
        "0 2 1 0 3 2"
    } else {
        "0 1 2 0 2 3"
    };
    format!(
        "Shape \"trianglemesh\" \"integer indices\" [ {idx} ] \"point3 P\" \
         [ {m} {m} {z}  {s} {m} {z}  {s} {s} {z}  {m} {s} {z} ]\n",
        m = -s
    )
}

/// An interface box around world z in [z0, z1] (and |x|, |y| < 5) holding `medium`.
fn slab(medium: &str, z0: f32, z1: f32) -> String {
    format!(
        "AttributeBegin\n Material \"interface\"\n MediumInterface \"{medium}\" \"\"\n{}{}AttributeEnd\n",
        quad_z(z0, 5.0, true),
        quad_z(z1, 5.0, false)
    )
}

/// A constant emitter at z = 10 (1 at every wavelength).
fn emitter() -> String {
    format!(
        "AttributeBegin\n Material \"diffuse\" \"rgb reflectance\" [ 0 0 0 ]\n \
         AreaLightSource \"diffuse\" \"spectrum L\" [ 360 1 830 1 ]\n{}AttributeEnd\n",
        quad_z(10.0, 5.0, true)
    )
}

const NZ: usize = 8;

/// The integral over [0, 1] of pbrt-v4's interpolation of samples `v` (at (k + 0.5) / n,
/// zero beyond the grid), which is piecewise linear: exact by the trapezoid rule on the
/// knots 0, the sample points and 1.
fn interpolated_integral(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let at = |z: f64| {
        let s = z * n - 0.5;
        let k = s.floor();
        let f = s - k;
        let get = |i: f64| {
            if i < 0.0 || i >= n {
                0.0
            } else {
                v[i as usize]
            }
        };
        get(k) * (1.0 - f) + get(k + 1.0) * f
    };
    let mut knots = vec![0.0];
    knots.extend((0..v.len()).map(|k| (k as f64 + 0.5) / n));
    knots.push(1.0);
    knots
        .windows(2)
        .map(|w| 0.5 * (at(w[0]) + at(w[1])) * (w[1] - w[0]))
        .sum()
}

#[test]
fn beer_law_through_a_density_ramp() {
    // Density k + 0.5 over nz = 8 voxels along the medium's z, mapped by
    // Translate/Scale onto world z in [2, 3.5] (x, y in [-3, 3], whose voxel centres at
    // +-1.5 put the whole view in the grid's interior); sigma_a differs
    // per film bucket. Along each camera ray T = exp(-sigma_a * scale * 1.5 * I), with I
    // the integral of the interpolated density over the unit grid. Delta tracking's
    // estimate is binary per sample; 24x24 pixels x 512 spp give a relative standard
    // error under 0.2 % per bucket; tolerance 4 of them and at most 0.7 %.
    let sigma: [f64; 4] = [0.05, 0.1, 0.2, 0.3];
    let scale: f64 = 0.25;
    let density: Vec<f64> = (0..NZ).map(|k| k as f64 + 0.5).collect();
    let values: Vec<String> = (0..NZ)
        .flat_map(|k| std::iter::repeat_n(format!("{}", density[k]), 4))
        .collect();
    let medium = format!(
        "AttributeBegin\n Translate -3 -3 2\n Scale 6 6 1.5\n\
         MakeNamedMedium \"ramp\" \"string type\" \"uniformgrid\" \
         \"integer nx\" 2 \"integer ny\" 2 \"integer nz\" {NZ} \"float density\" [ {} ] \
         \"spectrum sigma_a\" [ 360 {a} 499.99 {a} 500 {b} 599.99 {b} 600 {c} 699.99 {c} 700 {d} 830 {d} ] \
         \"rgb sigma_s\" [ 0 0 0 ] \"float scale\" {scale}\nAttributeEnd\n",
        values.join(" "),
        a = sigma[0],
        b = sigma[1],
        c = sigma[2],
        d = sigma[3],
    );
    let clear = render_seeded(&load(&format!("{}{}", header(24, 4, 5), emitter())), 1);
    let scene = load(&format!(
        "{medium}{}{}{}",
        header(24, 512, 5),
        emitter(),
        slab("ramp", 2.0, 3.5)
    ));
    let film = render_seeded(&scene, 2);
    let integral = interpolated_integral(&density);
    for (b, s) in sigma.iter().enumerate() {
        let (l0, _) = mean_se(&bucket(&clear, b));
        let t: Vec<f64> = bucket(&film, b).iter().map(|v| v / l0).collect();
        let (m, se) = mean_se(&t);
        let expected = (-s * scale * 1.5 * integral).exp();
        check(&format!("ramp T, bucket {b}"), m, se, expected, 0.007);
    }
}

fn glow_scene(temperature: &str, density: f32, spp: u32) -> String {
    // A 2x2x2 grid over world z in [1.5, 3.5] (x, y in [-3, 3]) that absorbs and emits,
    // bounded by an interface slab at z in [2, 3]: between the voxel centres, so the
    // density and temperature are uniform along every camera ray (near the grid's own
    // faces the interpolation falls towards zero, and a falling temperature glows redder).
    let d = vec![format!("{density}"); 8].join(" ");
    format!(
        "AttributeBegin\n Translate -3 -3 1.5\n Scale 6 6 2\n\
         MakeNamedMedium \"glow\" \"string type\" \"uniformgrid\" \
         \"integer nx\" 2 \"integer ny\" 2 \"integer nz\" 2 \"float density\" [ {d} ] \
         \"rgb sigma_a\" [ 1 1 1 ] \"rgb sigma_s\" [ 0 0 0 ] {temperature}\nAttributeEnd\n\
         {}{}",
        header(16, spp, 5),
        slab("glow", 2.0, 3.0)
    )
}

#[test]
fn a_temperature_grid_glows_as_a_blackbody() {
    // Temperature 2000 K with offset 500 gives 1500 K: the emitted spectrum has the
    // shape of "blackbody Le" [1500] (which pbrt-v4 normalises photometrically, so only
    // the ratio between buckets is compared); without the offset it would be 2000 K and
    // the blue/red ratio some 3x off. Estimates are one-collision binary (sd / mean =
    // sqrt(T / (1 - T)), about 2.2 here); 16x16 x 4096 spp keep the standard error of
    // each bucket mean near 0.5 % (the dim 400-500 nm bucket of a 1500 K body, 1.5 %);
    // the shape tolerance is 4 standard errors and at most 3 %, the glow ratio's 2 %.
    let temps = vec!["2000"; 8].join(" ");
    let hot = format!(
        "\"float temperature\" [ {temps} ] \"float temperatureoffset\" 500 \"float Lescale\" 3"
    );
    let grid = render_seeded(&load(&glow_scene(&hot, 0.2, 4096)), 3);
    let grid2 = render_seeded(&load(&glow_scene(&hot, 0.4, 4096)), 4);
    let bb = render_seeded(
        &load(&glow_scene("\"blackbody Le\" [ 1500 ]", 0.2, 4096)),
        5,
    );
    let mean = |f: &Film, b: usize| mean_se(&bucket(f, b));
    // The pixels near the image border see the faces of the grid box (the density falls
    // to zero within half a voxel there), which the ratios below cancel.
    let (g3, g3se) = mean(&grid, 3);
    let (r3, r3se) = mean(&bb, 3);
    for b in 0..3 {
        let (g, gse) = mean(&grid, b);
        let (r, rse) = mean(&bb, b);
        let ratio = (g / g3) / (r / r3);
        let rel = [gse / g, rse / r, g3se / g3, r3se / r3];
        let se = ratio * rel.iter().map(|x| x * x).sum::<f64>().sqrt();
        check(
            &format!("blackbody shape, bucket {b} / bucket 3"),
            ratio,
            se,
            1.0,
            0.03,
        );
    }
    // Uniform density d over the unit length: L = Le (1 - exp(-sigma_a d)), sigma_a = 1.
    let (l1, se1) = mean(&grid, 2);
    let (l2, se2) = mean(&grid2, 2);
    let optical = |d: f64| d;
    let expected = (1.0 - (-optical(0.4)).exp()) / (1.0 - (-optical(0.2)).exp());
    let ratio = l2 / l1;
    let se = ratio * ((se1 / l1).powi(2) + (se2 / l2).powi(2)).sqrt();
    check("doubled density glow ratio", ratio, se, expected, 0.02);
}

#[test]
fn an_rgb_grid_absorbs_per_colour() {
    // A homogeneous rgbgrid (one voxel value everywhere inside) with sigma_a rgb
    // (0.1, 0.1, 2) absorbs the blue end far more than the red: the 400-500 nm bucket's
    // transmittance is well under the 600-700 nm one. The red end's T is compared with a
    // homogeneous medium of the same rgb sigma_a.
    let rgb = vec!["0.1 0.1 2"; 8].join(" ");
    let medium = format!(
        "MakeNamedMedium \"tint\" \"string type\" \"rgbgrid\" \"integer nx\" 2 \"integer ny\" 2 \
         \"integer nz\" 2 \"rgb sigma_a\" [ {rgb} ] \"rgb sigma_s\" [ {zeros} ] \
         \"point3 p0\" [ -5 -5 1.5 ] \"point3 p1\" [ 5 5 3.5 ]\n\
         MakeNamedMedium \"same\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [ 0.1 0.1 2 ] \
         \"rgb sigma_s\" [ 0 0 0 ]\n",
        zeros = vec!["0 0 0"; 8].join(" ")
    );
    let film = |m: &str, seed| {
        render_seeded(
            &load(&format!(
                "{medium}{}{}{}",
                header(16, 256, 5),
                emitter(),
                slab(m, 2.0, 3.0)
            )),
            seed,
        )
    };
    let (grid, homo) = (film("tint", 1), film("same", 2));
    for b in 0..4 {
        let (g, gse) = mean_se(&bucket(&grid, b));
        let (h, hse) = mean_se(&bucket(&homo, b));
        let se = (gse * gse + hse * hse).sqrt();
        eprintln!("bucket {b}: rgbgrid {g:.4} +- {gse:.4}, homogeneous {h:.4} +- {hse:.4}");
        assert!(
            (g - h).abs() <= 4.0 * se.max(1e-4),
            "bucket {b}: {g} vs {h}"
        );
    }
    assert!(mean_se(&bucket(&grid, 0)).0 < 0.5 * mean_se(&bucket(&grid, 2)).0);
}

#[test]
fn nanovdb_and_openvdb_files_attenuate_as_their_density() {
    // The committed fixtures hold the same field (1 + x/2 + y/4 - z/8 in index space,
    // 16^3 voxels of 0.1 at (1, 2, 3)), as NanoVDB and as OpenVDB. Under Scale 2 2 1
    // after Translate -1.75 -2.75 0 the view's x, y in [-1, 1] map to the grid's
    // 1.75 +- 0.5, 2.75 +- 0.5, inside its block. The image mean is the view's average of
    // T = exp(-sigma_a * integral of the density along z over the medium's bounds),
    // computed here from the grid's own lookup (tests/volume.rs checks the lookup against
    // the closed form), per pixel. Delta tracking is binary per sample: 24x24 pixels x 512
    // spp give a standard error of the mean ratio under 0.25 %; tolerance 4 of them and
    // at most 1 %.
    use prism::volume::NanoVdbFile;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/volume");
    let grid = NanoVdbFile::open(format!("{dir}/linear.nvdb"))
        .unwrap()
        .float_grid("density")
        .unwrap();
    let b = grid.world_bounds();
    let sigma = 0.05f64;
    // Per pixel (row-major from the top; pbrt's raster x runs along camera +x, raster y
    // down camera y), T averaged over its footprint (4x4 points).
    let res = 24usize;
    let nz = 200;
    let expected: Vec<f64> = (0..res * res)
        .map(|p| {
            let (px, py) = ((p % res) as f32, (p / res) as f32);
            let mut t = 0.0f64;
            for s in 0..16 {
                let (sx, sy) = ((s % 4) as f32 + 0.5, (s / 4) as f32 + 0.5);
                let cx = -1.0 + 2.0 * (px + sx / 4.0) / res as f32;
                let cy = 1.0 - 2.0 * (py + sy / 4.0) / res as f32;
                // Medium space: x_m = x / 2 + 1.75, y_m = y / 2 + 2.75.
                let (x, y) = (cx / 2.0 + 1.75, cy / 2.0 + 2.75);
                let dz = (b.max.z - b.min.z) / nz as f32;
                let tau: f64 = (0..nz)
                    .map(|k| {
                        let z = b.min.z + (k as f32 + 0.5) * dz;
                        grid.sample_world(glam::Vec3::new(x, y, z)) as f64 * dz as f64
                    })
                    .sum();
                t += (-sigma * tau).exp();
            }
            t / 16.0
        })
        .collect();
    let clear = render_seeded(&load(&format!("{}{}", header(24, 4, 5), emitter())), 1);
    for file in ["linear.nvdb", "linear.vdb"] {
        let medium = format!(
            "AttributeBegin\n Scale 2 2 1\n Translate -1.75 -2.75 0\n\
             MakeNamedMedium \"vdb\" \"string type\" \"nanovdb\" \
             \"string filename\" \"{dir}/{file}\" \
             \"spectrum sigma_a\" [ 360 {sigma} 830 {sigma} ] \"rgb sigma_s\" [ 0 0 0 ]\n\
             AttributeEnd\n"
        );
        let scene = load(&format!(
            "{medium}{}{}{}",
            header(24, 512, 5),
            emitter(),
            slab("vdb", 2.5, 5.0)
        ));
        let film = render_seeded(&scene, 3);
        let (l0, _) = mean_se(&bucket(&clear, 1));
        // Each pixel's T over its expected value: 1 on average, the spread only noise.
        let r: Vec<f64> = bucket(&film, 1)
            .iter()
            .zip(&expected)
            .map(|(v, e)| v / l0 / e)
            .collect();
        let (m, se) = mean_se(&r);
        check(&format!("{file} T / expected"), m, se, 1.0, 0.01);
    }
}

#[test]
fn grid_errors_name_the_place() {
    let cases = [
        (
            "MakeNamedMedium \"m\" \"string type\" \"uniformgrid\" \"integer nx\" 2 \"float density\" [ 1 ]\n",
            "grid.pbrt:1:",
            "expected nx*ny*nz",
        ),
        (
            "MakeNamedMedium \"m\" \"string type\" \"uniformgrid\"\n",
            "grid.pbrt:1:1",
            "needs \"float density\"",
        ),
        (
            "MakeNamedMedium \"m\" \"string type\" \"rgbgrid\" \"float scale\" 2\n",
            "grid.pbrt:1:1",
            "sigma_a\" and/or",
        ),
        (
            "MakeNamedMedium \"m\" \"string type\" \"nanovdb\" \"string filename\" \"nope.nvdb\"\n",
            "grid.pbrt:1:",
            "nope.nvdb",
        ),
        (
            "MakeNamedMedium \"m\" \"string type\" \"cloud\" \"float wispy\" 2\n",
            "grid.pbrt:1:",
            "wispy",
        ),
    ];
    for (src, at, what) in cases {
        let src = format!("{src}WorldBegin\n");
        let e = match load_str(&src, "grid.pbrt", Path::new("."), LoadOptions::default()) {
            Ok(_) => panic!("should fail: {src}"),
            Err(e) => e.to_string(),
        };
        assert!(e.starts_with(at) && e.contains(what), "{src}: {e}");
    }
}
