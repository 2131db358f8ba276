//! Emissive media as lights: a floor lit only by a small glowing volume renders the
//! same with volume-light sampling (next-event estimation of the emissive voxels, MIS
//! against emission found along paths) as without it (emission found only where paths
//! cross the volume), and at equal samples with at least 5x lower variance.
//!
//! Each configuration is rendered twice with different seeds: per pixel, half the
//! squared difference of the two renders estimates the variance of one render, so the
//! image mean's standard error and the summed pixel variance come from the renders
//! themselves. The means must agree within 4 combined standard errors (and that error
//! must be below 1% of the mean, so the check means something: without volume-light
//! sampling this takes 16x the samples); the variance per sample with volume-light
//! sampling must be at most a fifth of that without (measured: 29x and 49x lower).
//!
//! The media scatter little (albedo 0.1): light scattered inside a glowing medium before
//! it reaches the floor is found only by paths that enter the medium, with either
//! strategy, as light from a bright diffuse object would be.
//!
//! Cases: a temperature grid (uniformgrid, blackbody emission), whose
//! grid box pokes out of the sphere bounding the medium (light samples there are in
//! vacuum and must count nothing); and a homogeneous emissive medium inside a sphere
//! (its light covers the sphere's bounding box).

use prism::film::Film;
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions};
use prism::scene::Scene;
use std::path::Path;
use std::sync::atomic::AtomicBool;

const RES: u32 = 32;
/// Samples per pixel with volume-light sampling, and without (which needs many more for
/// its mean to be known as well).
const SPP_ON: u32 = 1024;
const SPP_OFF: u32 = 16384;

fn scene(medium: &str, volume_lights: bool, spp: u32) -> Scene {
    let src = format!(
        "LookAt 0 0.5 -3  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 30\n\
         Film \"rgb\" \"integer xresolution\" {RES} \"integer yresolution\" {RES}\n\
         PixelFilter \"box\" \"float xradius\" 0.5 \"float yradius\" 0.5\n\
         Sampler \"independent\" \"integer pixelsamples\" {spp}\n\
         Integrator \"volpath\" \"integer maxdepth\" 4 \"bool volumelights\" {volume_lights}\n\
         WorldBegin\n{medium}\n\
         AttributeBegin\n Material \"diffuse\" \"rgb reflectance\" [ 0.5 0.5 0.5 ]\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ] \
         \"point3 P\" [ -4 0 -4  4 0 -4  4 0 4  -4 0 4 ]\nAttributeEnd\n\
         AttributeBegin\n Material \"interface\"\n MediumInterface \"glow\" \"\"\n \
         Translate 0 1.5 0\n Shape \"sphere\" \"float radius\" 0.2\nAttributeEnd\n"
    );
    load_str(
        &src,
        "volume_lights.pbrt",
        Path::new("."),
        LoadOptions::default(),
    )
    .unwrap_or_else(|e| panic!("scene should load: {e}\n{src}"))
    .scene
}

/// A blob of density and temperature on 8^3 voxels over a box of half-width 0.16 around
/// (0, 1.5, 0): its corners (0.277 from the centre) lie outside the radius-0.2 sphere.
fn temperature_grid() -> String {
    let n = 8;
    let mut density = Vec::new();
    let mut temperature = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let c = |i: i32| (i as f32 + 0.5) / n as f32 - 0.5;
                let r2 = c(x) * c(x) + c(y) * c(y) + c(z) * c(z);
                let blob = (-r2 / 0.08).exp();
                density.push(format!("{:.4}", 0.2 + blob));
                temperature.push(format!("{:.1}", 1500.0 + 1000.0 * blob));
            }
        }
    }
    format!(
        "MakeNamedMedium \"glow\" \"string type\" \"uniformgrid\" \
         \"integer nx\" {n} \"integer ny\" {n} \"integer nz\" {n} \
         \"point3 p0\" [ -0.16 1.34 -0.16 ] \"point3 p1\" [ 0.16 1.66 0.16 ] \
         \"float density\" [ {} ] \"float temperature\" [ {} ] \
         \"spectrum sigma_a\" [ 360 4 830 4 ] \"spectrum sigma_s\" [ 360 0.5 830 0.5 ] \
         \"float Lescale\" 40",
        density.join(" "),
        temperature.join(" ")
    )
}

fn homogeneous() -> String {
    "MakeNamedMedium \"glow\" \"string type\" \"homogeneous\" \
     \"spectrum sigma_a\" [ 360 3 830 3 ] \"spectrum sigma_s\" [ 360 0.3 830 0.3 ] \
     \"blackbody Le\" 3000 \"float Lescale\" 20"
        .to_string()
}

fn luminance(film: &Film) -> Vec<f64> {
    film.to_rgb(1.0)
        .iter()
        .map(|c| (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]) as f64)
        .collect()
}

/// Mean over the image, its standard error, and the summed per-pixel variance of one
/// sample (a render's pixel variance times its spp), from two renders with different
/// seeds.
fn stats(scene: &Scene, seed: u64) -> (f64, f64, f64) {
    let spp = scene.settings.spp;
    let go = |s: u64| {
        let opts = RenderOptions {
            spp,
            seed: s,
            time_limit: None,
        };
        let (film, st) = render(scene, &opts, &|_, _| {}, &AtomicBool::new(false));
        assert_eq!(st.non_finite, 0, "non-finite samples");
        luminance(&film)
    };
    let (a, b) = (go(seed), go(seed + 1));
    let n = a.len() as f64;
    let mean = a.iter().chain(&b).sum::<f64>() / (2.0 * n);
    let var_sum: f64 = a.iter().zip(&b).map(|(x, y)| 0.5 * (x - y).powi(2)).sum();
    // The mean of 2n pixel values, each of variance var_i: var = sum var_i * 2 / (2n)^2.
    let se = (2.0 * var_sum).sqrt() / (2.0 * n);
    (mean, se, var_sum * spp as f64)
}

fn check(what: &str, medium: &str) {
    let (m_on, se_on, v_on) = stats(&scene(medium, true, SPP_ON), 10);
    let (m_off, se_off, v_off) = stats(&scene(medium, false, SPP_OFF), 20);
    let se = (se_on * se_on + se_off * se_off).sqrt();
    eprintln!(
        "{what}: with volume lights {m_on:.5} +- {se_on:.5}, without {m_off:.5} +- {se_off:.5}; \
         variance per sample {:.1}x lower",
        v_off / v_on
    );
    assert!(
        m_on > 0.0 && 4.0 * se < 0.04 * m_on,
        "{what}: se {se} too large for the check"
    );
    assert!(
        (m_on - m_off).abs() <= 4.0 * se,
        "{what}: {m_on} vs {m_off} (se {se})"
    );
    assert!(
        v_off >= 5.0 * v_on,
        "{what}: variance per sample {v_on} vs {v_off} without"
    );
}

#[test]
fn temperature_grid_lights_the_floor_the_same_with_less_noise() {
    check("temperature grid", &temperature_grid());
}

#[test]
fn homogeneous_emitter_lights_the_floor_the_same_with_less_noise() {
    check("homogeneous", &homogeneous());
}
