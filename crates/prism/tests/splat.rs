//! `Film "rgb" "bool splat" true` (prism extension, Mitsuba's reconstruction): each
//! sample lands uniformly in its pixel and adds to every pixel its filter reaches.
//!
//! - It estimates the same filtered image as pbrt-v4's filter importance sampling: on a
//!   lit plane whose brightness varies across the image, the two agree pixel by pixel
//!   within noise (the mean of (splat - fis) / se over the pixels, and its spread).
//! - With pbrt-v4's default Gaussian (radius 1.5, sigma 0.5) each pixel averages about
//!   pi pixels' worth of samples, so its variance at equal spp is about a third: at least
//!   2x lower here.
//! - The image is bit-identical on 1 and 3 threads (overlapping tiles are added in tile
//!   order).

use prism::film::Film;
use prism::render::{render, RenderOptions};
use prism::scene::builder::{load_str, LoadOptions};
use prism::scene::Scene;
use std::path::Path;
use std::sync::atomic::AtomicBool;

const RES: u32 = 40;

fn scene(splat: bool, spp: u32) -> Scene {
    let src = format!(
        "LookAt 0 3 -4  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 40\n\
         Film \"rgb\" \"integer xresolution\" {RES} \"integer yresolution\" {RES} \"bool splat\" {splat}\n\
         PixelFilter \"gaussian\"\n\
         Sampler \"independent\" \"integer pixelsamples\" {spp}\n\
         Integrator \"path\" \"integer maxdepth\" 3\nWorldBegin\n\
         AttributeBegin\n AreaLightSource \"diffuse\" \"blackbody L\" 4000 \"float scale\" 4\n\
         Translate 1.5 1.5 0\n Shape \"sphere\" \"float radius\" 0.3\nAttributeEnd\n\
         Material \"diffuse\" \"rgb reflectance\" [ 0.6 0.5 0.4 ]\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ] \
         \"point3 P\" [ -5 0 -5  5 0 -5  5 0 5  -5 0 5 ]\n"
    );
    load_str(&src, "splat.pbrt", Path::new("."), LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

fn render_with(scene: &Scene, seed: u64, threads: usize) -> Film {
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed,
        time_limit: None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (film, st) =
        pool.install(|| render(scene, &opts, &|_: u64, _: u64| {}, &AtomicBool::new(false)));
    assert_eq!(st.non_finite, 0);
    assert_eq!(st.samples, (RES * RES * scene.settings.spp) as u64);
    film
}

fn lum(f: &Film) -> Vec<f64> {
    f.to_rgb(1.0)
        .iter()
        .map(|c| (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]) as f64)
        .collect()
}

/// Per-pixel mean over `n` seeds and the variance of one render.
fn stats(scene: &Scene, seed0: u64, n: u64) -> (Vec<f64>, Vec<f64>) {
    let runs: Vec<Vec<f64>> = (0..n)
        .map(|k| lum(&render_with(scene, seed0 + k, 2)))
        .collect();
    let px = runs[0].len();
    let mean: Vec<f64> = (0..px)
        .map(|i| runs.iter().map(|r| r[i]).sum::<f64>() / n as f64)
        .collect();
    let var: Vec<f64> = (0..px)
        .map(|i| runs.iter().map(|r| (r[i] - mean[i]).powi(2)).sum::<f64>() / (n - 1) as f64)
        .collect();
    (mean, var)
}

#[test]
fn splatting_estimates_the_same_image_with_less_noise() {
    let n = 8;
    let (m_fis, v_fis) = stats(&scene(false, 16), 1, n);
    let (m_spl, v_spl) = stats(&scene(true, 16), 101, n);
    // Away from the border (where pixels outside the image would have contributed to a
    // splat), each pixel's difference in units of its standard error: mean ~0, spread ~1.
    let mut z = Vec::new();
    for y in 2..RES - 2 {
        for x in 2..RES - 2 {
            let i = (y * RES + x) as usize;
            let se = ((v_fis[i] + v_spl[i]) / n as f64).sqrt();
            if se > 0.0 {
                z.push((m_spl[i] - m_fis[i]) / se);
            }
        }
    }
    let k = z.len() as f64;
    let z_mean = z.iter().sum::<f64>() / k;
    let z_rms = (z.iter().map(|v| v * v).sum::<f64>() / k).sqrt();
    let ratio = v_fis.iter().sum::<f64>() / v_spl.iter().sum::<f64>();
    eprintln!("z mean {z_mean:.3}, z rms {z_rms:.3} over {k} pixels; variance ratio {ratio:.2}");
    // The mean of k standardized differences has standard deviation 1/sqrt(k) (about
    // 0.03; neighbouring splatted pixels are correlated, so allow 0.2); with 8 runs the
    // spread of a t-statistic is about 1.2, and a biased image would push it well above.
    assert!(z_mean.abs() < 0.2, "{z_mean}");
    assert!(z_rms < 1.6, "{z_rms}");
    assert!(ratio > 2.0, "variance ratio {ratio}");
}

#[test]
fn splatting_is_independent_of_the_thread_count() {
    let s = scene(true, 4);
    let a = render_with(&s, 7, 1);
    let b = render_with(&s, 7, 3);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        assert_eq!(p.rgb_sum.map(f64::to_bits), q.rgb_sum.map(f64::to_bits));
        assert_eq!(p.weight_sum.to_bits(), q.weight_sum.to_bits());
    }
}
