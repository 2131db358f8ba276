//! Motion blur against its kinematics (issue 4): streak length and flatness of a
//! translating emitter, arcs of a rotating one, N keyframes, an instantaneous shutter,
//! moving point and area lights against closed-form time averages, and the static part
//! of a scene left unchanged by a moving object. Plus the `TransformTimes` /
//! `ActiveTransform` directives and their errors.
//!
//! Most renders look orthographically at emitters (Film box filter, `maxdepth 0`): a
//! pixel's value is then the emitted radiance times the fraction of pixel area and
//! shutter time the emitter covers, which the motion fixes exactly.

use crate::common::{assert_error_at, load, render_seeded, try_load};
use prism::scene::builder::LoadOptions;
use prism::scene::Scene;
use prism::spectrum::color::luminance;

/// Per-pixel luminance of a render of `scene` (its crop) and the image width.
fn render_lum(scene: &Scene, seed: u64) -> (Vec<f64>, usize) {
    let film = render_seeded(scene, seed);
    let w = scene.settings.image_size().0 as usize;
    let lum = film
        .to_rgb(1.0)
        .iter()
        .map(|&p| luminance(p) as f64)
        .collect();
    (lum, w)
}

/// An orthographic camera looking along +z at the z = 0 plane (screen x = world x,
/// screen y = world y), `px` pixels per unit over the window `[-hw, hw] x [-hh, hh]`.
fn ortho(hw: f32, hh: f32, px: f32, spp: u32, extra_film: &str) -> String {
    format!(
        "LookAt 0 0 -5  0 0 0  0 1 0\n\
         Camera \"orthographic\" \"float screenwindow\" [ {} {hw} {} {hh} ]\n\
         Film \"rgb\" \"integer xresolution\" {} \"integer yresolution\" {} {extra_film}\n\
         PixelFilter \"box\"\n\
         Sampler \"zsobol\" \"integer pixelsamples\" {spp}\n\
         Integrator \"path\" \"integer maxdepth\" 0\n",
        -hw,
        -hh,
        (2.0 * hw * px).round() as u32,
        (2.0 * hh * px).round() as u32,
    )
}

/// An emissive sphere of radius `r` under the transform directives `motion`.
fn emitter(motion: &str, r: f32) -> String {
    format!(
        "AttributeBegin\n{motion}\nAreaLightSource \"diffuse\" \"rgb L\" [ 1 1 1 ]\n\
         Shape \"sphere\" \"float radius\" {r}\nAttributeEnd\n"
    )
}

/// A two-sided emissive square of half-size `a` centred on (1, 0, 0) in its object
/// space, under the transform directives `motion`: rotating keyframes turn it about the
/// object's origin, so its points move on circles.
fn emitter_on_arm(motion: &str, a: f32) -> String {
    let (x0, x1) = (1.0 - a, 1.0 + a);
    format!(
        "AttributeBegin\n{motion}\nAreaLightSource \"diffuse\" \"rgb L\" [ 1 1 1 ] \"bool twosided\" true\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2  0 2 3 ]\n\
           \"point3 P\" [ {x0} {} 0  {x1} {} 0  {x1} {a} 0  {x0} {a} 0 ]\nAttributeEnd\n",
        -a, -a
    )
}

/// Asserts that `a` renders as `b` within noise: their summed absolute difference is
/// under a tenth of that between `b` and `c`, an independent render (another seed) of
/// the same scene as `b`.
fn assert_within_noise(a: &[f64], b: &[f64], c: &[f64], what: &str) {
    let l1 = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| (p - q).abs()).sum::<f64>();
    let noise = l1(b, c);
    assert!(noise > 0.0, "{what}: the two seeds agree exactly");
    assert!(
        l1(a, b) < 0.1 * noise,
        "{what} differ by {} (noise {noise})",
        l1(a, b)
    );
}

/// The position along a profile where it crosses `level`, searching from `from` in
/// steps of `step` (+1 or -1), linearly interpolated between pixel centres.
fn crossing(v: &[f64], level: f64, from: usize, step: isize) -> f64 {
    let mut i = from as isize;
    loop {
        let j = i + step;
        assert!(j >= 0 && (j as usize) < v.len(), "no crossing of {level}");
        let (a, b) = (v[i as usize], v[j as usize]);
        if (a - level) * (b - level) <= 0.0 && a != b {
            return i as f64 + (level - a) / (b - a) * step as f64;
        }
        i = j;
    }
}

/// A sphere of radius r translating by v T = 2 leaves a streak of length v T + 2r whose
/// half-maximum width is v T and whose plateau is flat at 2r / (v T) of the unblurred
/// radiance.
#[test]
fn translating_sphere_streak_matches_its_speed() {
    let (r, vt, px) = (0.1f32, 2.0f32, 100.0f32);
    let film = r#""float cropwindow" [ 0 1 0.48 0.52 ]"#;
    let motion = "ActiveTransform StartTime\nTranslate -1 0 0\n\
                  ActiveTransform EndTime\nTranslate 1 0 0\nActiveTransform All";
    let src = format!(
        "{}WorldBegin\n{}",
        ortho(1.3, 0.26, px, 1024, film),
        emitter(motion, r)
    );
    let (lum, w) = render_lum(&load(&src).scene, 3);
    // Rows 25 and 26 of 52 lie within 0.01 of the sphere's centre line, where its chord
    // is within 0.5 % of the diameter.
    let prof: Vec<f64> = (0..w).map(|x| 0.5 * (lum[x] + lum[w + x])).collect();

    // The unblurred radiance: the same sphere at rest.
    let still = format!(
        "{}WorldBegin\n{}",
        ortho(1.3, 0.26, px, 64, film),
        emitter("", r)
    );
    let (s, _) = render_lum(&load(&still).scene, 3);
    let full = 0.5 * (s[w / 2] + s[w + w / 2]);
    assert!(full > 0.0);

    let to_px = |x: f32| ((x + 1.3) * px) as usize;
    // The plateau: where the sphere covers the pixel for exactly 2r of the travel.
    let plateau: Vec<f64> = prof[to_px(-1.0 + r + 0.05)..to_px(1.0 - r - 0.05)].to_vec();
    let n = plateau.len() as f64;
    let mean = plateau.iter().sum::<f64>() / n;
    let want = full * (2.0 * r / vt) as f64;
    // Stratified time samples leave the plateau's per-pixel noise near 0.3 %; the
    // plateau height is checked to 1 % (the chord at the rows used is 0.25 % short).
    assert!(
        (mean / want - 1.0).abs() < 0.01,
        "plateau {mean} against 2r/(vT) of the still radiance {want}"
    );
    // Flat: no trend and no pixel far off. The slope's standard error comes from the
    // residuals; its tolerance is 4 of them.
    let xs: Vec<f64> = (0..plateau.len()).map(|i| i as f64).collect();
    let xm = xs.iter().sum::<f64>() / n;
    let sxx: f64 = xs.iter().map(|x| (x - xm) * (x - xm)).sum();
    let slope: f64 = xs
        .iter()
        .zip(&plateau)
        .map(|(x, y)| (x - xm) * (y - mean))
        .sum::<f64>()
        / sxx;
    let resid: f64 = xs
        .iter()
        .zip(&plateau)
        .map(|(x, y)| (y - mean - slope * (x - xm)).powi(2))
        .sum::<f64>()
        / (n - 2.0);
    let sd = resid.sqrt();
    assert!(sd / mean < 0.02, "plateau noise {} of its mean", sd / mean);
    assert!(
        slope.abs() < 4.0 * sd / sxx.sqrt(),
        "plateau slope {slope} per pixel (standard error {})",
        sd / sxx.sqrt()
    );

    let centre = w / 2;
    let half = crossing(&prof, 0.5 * mean, centre, 1) - crossing(&prof, 0.5 * mean, centre, -1);
    let ramp = |step: isize| {
        (crossing(&prof, 0.75 * mean, centre, step) - crossing(&prof, 0.25 * mean, centre, step))
            .abs()
            * 2.0
    };
    let ramps = 0.5 * (ramp(1) + ramp(-1));
    let length = (half + ramps) / px as f64;
    let fwhm = half / px as f64;
    let expect = (vt + 2.0 * r) as f64;
    assert!(
        (length / expect - 1.0).abs() < 0.03,
        "streak length {length} against vT + 2r = {expect}"
    );
    assert!(
        (fwhm / vt as f64 - 1.0).abs() < 0.03,
        "half-maximum width {fwhm} against vT = {vt}"
    );
}

/// A square on a radius-R arm turned 90 degrees about the view axis (the rotation is
/// slerped, so its points move on circles) paints a quarter circle: every lit pixel
/// lies within the square's half-diagonal of the circle of radius R (a chord would pass
/// R cos 45 = 0.71 R from the centre), and the arc is evenly lit.
#[test]
fn rotating_object_leaves_an_arc() {
    let (a, big_r, px) = (0.05f32, 1.0f32, 80.0f32);
    let r = a * 2f32.sqrt();
    let motion = "ActiveTransform EndTime\nRotate 90 0 0 1\nActiveTransform All";
    let src = format!(
        "{}WorldBegin\n{}",
        ortho(1.2, 1.2, px, 256, ""),
        emitter_on_arm(motion, a)
    );
    let (lum, w) = render_lum(&load(&src).scene, 5);
    let h = lum.len() / w;
    let max = lum.iter().cloned().fold(0.0, f64::max);
    assert!(max > 0.0);
    let pixel = 1.0 / px;
    let mut lit = 0;
    for y in 0..h {
        for x in 0..w {
            if lum[y * w + x] > 0.02 * max {
                lit += 1;
                // Raster y grows downwards, world y upwards.
                let (wx, wy) = (
                    -1.2 + (x as f32 + 0.5) * pixel,
                    1.2 - (y as f32 + 0.5) * pixel,
                );
                let rho = (wx * wx + wy * wy).sqrt();
                assert!(
                    (rho - big_r).abs() < r + pixel,
                    "lit pixel ({x}, {y}) at radius {rho}, off the arc of radius {big_r}"
                );
                let ang = wy.atan2(wx).to_degrees();
                assert!((-10.0..=100.0).contains(&ang), "lit pixel at {ang} degrees");
            }
        }
    }
    assert!(lit > 100);
    // Evenly lit along the arc: pixels within a/2 of the arc's centre line, binned by
    // angle in 10-degree bins from 10 to 80 degrees, each see the square for the time
    // it takes to turn through 2a / rho of the quarter turn. With about 50 pixels per
    // bin and a per-pixel noise near 5 %, a bin's mean has a standard error under 1 %;
    // the bins must agree within 3 % and the whole with the kinematics within 2 %.
    let mut bins = [(0.0f64, 0usize); 7];
    for y in 0..h {
        for x in 0..w {
            let (wx, wy) = (
                -1.2 + (x as f32 + 0.5) * pixel,
                1.2 - (y as f32 + 0.5) * pixel,
            );
            let rho = (wx * wx + wy * wy).sqrt();
            let ang = wy.atan2(wx).to_degrees();
            if (rho - big_r).abs() < 0.5 * a && (10.0..80.0).contains(&ang) {
                let k = ((ang - 10.0) / 10.0) as usize;
                // Scaled by rho: the sweep time of a pixel is proportional to 1 / rho.
                bins[k].0 += lum[y * w + x] * rho as f64;
                bins[k].1 += 1;
            }
        }
    }
    let means: Vec<f64> = bins.iter().map(|&(s, n)| s / n as f64).collect();
    let all = means.iter().sum::<f64>() / means.len() as f64;
    for m in &means {
        assert!(
            (m / all - 1.0).abs() < 0.03,
            "arc radiance by angle {means:?}"
        );
    }
    let still = format!(
        "{}WorldBegin\n{}",
        ortho(1.2, 1.2, px, 16, ""),
        emitter_on_arm("", a)
    );
    let (s, _) = render_lum(&load(&still).scene, 5);
    let full = s[(1.2 * px) as usize * w + ((1.0 + 1.2) * px) as usize];
    let want = full * (2.0 * a) as f64 / std::f64::consts::FRAC_PI_2;
    assert!(
        (all / want - 1.0).abs() < 0.02,
        "arc radiance {all} against the kinematics' {want}"
    );
    // The chord's midpoint stays dark.
    let x = ((0.5 + 1.2) * px) as usize;
    let y = ((1.2 - 0.5) * px) as usize;
    assert_eq!(lum[y * w + x], 0.0);
}

/// Three keyframes (prism's extension): the sphere goes right, then up. Its streak
/// turns the corner instead of cutting across it, and a full turn in four keys draws a
/// whole circle (slerp takes the shorter arc between neighbouring keys; the centre of a
/// sphere orbiting at an offset would follow the keys' chords, as pbrt-v4's
/// decomposition interpolates translation linearly, so the spinning object is a square
/// off its object-space origin).
#[test]
fn n_keyframes_follow_the_path() {
    let (r, px) = (0.06f32, 60.0f32);
    let motion = "ActiveTransform Keyframe 1\nTranslate 1 0 0\n\
                  ActiveTransform Keyframe 2\nTranslate 1 1 0\nActiveTransform All";
    let src = format!(
        "TransformTimes 0 0.5 1\n{}WorldBegin\n{}",
        ortho(1.5, 1.5, px, 64, ""),
        emitter(motion, r)
    );
    let (lum, w) = render_lum(&load(&src).scene, 7);
    let at = |wx: f32, wy: f32| lum[((1.5 - wy) * px) as usize * w + ((wx + 1.5) * px) as usize];
    assert!(at(0.5, 0.0) > 0.0 && at(1.0, 0.5) > 0.0 && at(1.0, 0.0) > 0.0);
    assert_eq!(
        at(0.5, 0.5),
        0.0,
        "the chord from the first to the last key is dark"
    );

    let spin = "ActiveTransform Keyframe 1\nRotate 120 0 0 1\n\
                ActiveTransform Keyframe 2\nRotate 240 0 0 1\n\
                ActiveTransform Keyframe 3\nRotate 360 0 0 1\n\
                ActiveTransform All";
    let src = format!(
        "TransformTimes 0 0.333333 0.666667 1\n{}WorldBegin\n{}",
        ortho(1.5, 1.5, px, 64, ""),
        emitter_on_arm(spin, r)
    );
    let (lum, w) = render_lum(&load(&src).scene, 7);
    let at = |wx: f32, wy: f32| lum[((1.5 - wy) * px) as usize * w + ((wx + 1.5) * px) as usize];
    for deg in [30.0f32, 100.0, 170.0, 200.0, 290.0, 340.0] {
        let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
        assert!(at(c, s) > 0.0, "no light at {deg} degrees on the circle");
    }
    assert_eq!(at(0.0, 0.0), 0.0);
}

/// With shutteropen = shutterclose the moving scene renders as the scene frozen at
/// that time: against the static scene built at that position, the difference is far
/// below the noise of two independent renders.
#[test]
fn instant_shutter_equals_the_still_scene_at_that_time() {
    let scene = |shutter: &str, sphere: &str| {
        format!(
            "LookAt 0 3 -6  0 0.5 0  0 1 0\n\
             Camera \"perspective\" \"float fov\" 35 {shutter}\n\
             Film \"rgb\" \"integer xresolution\" 48 \"integer yresolution\" 32\n\
             Sampler \"zsobol\" \"integer pixelsamples\" 32\n\
             Integrator \"path\" \"integer maxdepth\" 3\n\
             WorldBegin\n\
             LightSource \"distant\" \"point3 from\" [ 1 4 -2 ] \"point3 to\" [ 0 0 0 ]\n\
             AttributeBegin\n{sphere}\n\
             Material \"diffuse\" \"rgb reflectance\" [ 0.7 0.3 0.2 ]\n\
             Shape \"sphere\" \"float radius\" 0.5\nAttributeEnd\n\
             Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ]\n\
               \"point3 P\" [ -5 0 -5  5 0 -5  5 0 5  -5 0 5 ]\n"
        )
    };
    let moving = "Translate 0 0.5 0\nActiveTransform StartTime\nTranslate -2 0 0\n\
                  ActiveTransform EndTime\nTranslate 2 0 0\nActiveTransform All";
    let instant = load(&scene(
        r#""float shutteropen" 0.25 "float shutterclose" 0.25"#,
        moving,
    ))
    .scene;
    // At t = 0.25 the sphere is a quarter of the way from x = -2 to x = 2.
    let still = load(&scene("", "Translate -1 0.5 0")).scene;
    let (a, _) = render_lum(&instant, 9);
    let (b, _) = render_lum(&still, 9);
    let (c, _) = render_lum(&still, 10);
    assert_within_noise(&a, &b, &c, "the instant shutter and the still scene");
}

/// The static part of a scene with one moving object renders as the scene with the
/// object at rest: a window that sees only static geometry agrees within noise.
#[test]
fn static_part_is_unchanged_by_a_moving_object() {
    let scene = |motion: &str| {
        format!(
            "LookAt 0 4 -8  0 0.5 0  0 1 0\n\
             Camera \"perspective\" \"float fov\" 40\n\
             Film \"rgb\" \"integer xresolution\" 64 \"integer yresolution\" 32\n\
             Sampler \"zsobol\" \"integer pixelsamples\" 32\n\
             Integrator \"path\" \"integer maxdepth\" 3\n\
             WorldBegin\n\
             LightSource \"distant\" \"point3 from\" [ 0 5 0 ] \"point3 to\" [ 0 0 0 ]\n\
             AttributeBegin\nTranslate 2.5 0.5 0\n{motion}\n\
             Shape \"sphere\" \"float radius\" 0.5\nAttributeEnd\n\
             AttributeBegin\nTranslate -2.5 0.5 0\n\
             Shape \"sphere\" \"float radius\" 0.5\nAttributeEnd\n\
             Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ]\n\
               \"point3 P\" [ -6 0 -6  6 0 -6  6 0 6  -6 0 6 ]\n"
        )
    };
    let moving = "ActiveTransform EndTime\nTranslate 1 0 0\nActiveTransform All";
    let (a, w) = render_lum(&load(&scene(moving)).scene, 13);
    let (b, _) = render_lum(&load(&scene("")).scene, 13);
    let (c, _) = render_lum(&load(&scene("")).scene, 14);
    // The left third of the image sees the static sphere and the floor around it.
    let left =
        |v: &[f64]| -> Vec<f64> { v.chunks(w).flat_map(|row| row[..w / 3].to_vec()).collect() };
    let (a, b, c) = (left(&a), left(&b), left(&c));
    assert_within_noise(&a, &b, &c, "the static window with and without motion");
}

/// Irradiance at the origin of the z = 0 plane from a point light at height 1, seen
/// orthographically from above the plane's diffuse surface.
fn point_light_scene(motion: &str) -> String {
    format!(
        "LookAt 0 0 5  0 0 0  0 1 0\n\
         Camera \"orthographic\" \"float screenwindow\" [ -0.02 0.02 -0.02 0.02 ]\n\
         Film \"rgb\" \"integer xresolution\" 4 \"integer yresolution\" 4\n\
         PixelFilter \"box\"\n\
         Sampler \"zsobol\" \"integer pixelsamples\" 256\n\
         Integrator \"path\" \"integer maxdepth\" 1\n\
         WorldBegin\n\
         AttributeBegin\n{motion}\nLightSource \"point\" \"point3 from\" [ 0 0 1 ]\nAttributeEnd\n\
         Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ]\n\
           \"point3 P\" [ -5 -5 0  5 -5 0  5 5 0  -5 5 0 ]\n"
    )
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// A point light moving from x = -1 to x = 1 at height 1 over a diffuse floor gives the
/// origin the time average of I cos / d^2: I / sqrt(2) of the light held above it.
#[test]
fn moving_point_light_gives_the_time_averaged_irradiance() {
    let moving = "ActiveTransform StartTime\nTranslate -1 0 0\n\
                  ActiveTransform EndTime\nTranslate 1 0 0\nActiveTransform All";
    let (m, _) = render_lum(&load(&point_light_scene(moving)).scene, 1);
    let (s, _) = render_lum(&load(&point_light_scene("")).scene, 1);
    let ratio = mean(&m) / mean(&s);
    // The integrand is smooth in time and the time samples stratified: the estimate's
    // error is far below the 0.5 % allowed, which also covers the 0.04-wide pixel
    // window (the irradiance varies by 0.1 % across it).
    let want = 1.0 / 2f64.sqrt();
    assert!(
        (ratio / want - 1.0).abs() < 0.005,
        "moving/still irradiance {ratio}, want {want}"
    );
}

/// An emissive sphere growing from radius 0.2 to 0.4 at height 2 (a scaling motion:
/// the area density goes through the transform's Jacobian) lights the point below it
/// with E = pi L (r(t) / h)^2 averaged over time: 7/3 of the small sphere's. The camera
/// looks at that point obliquely, past the sphere (a diffuse floor's radiance does not
/// depend on the view).
#[test]
fn growing_area_light_gives_the_time_averaged_irradiance() {
    let scene = |motion: &str| {
        format!(
            "LookAt 3 0 3  0 0 0  0 0 1\n\
             Camera \"orthographic\" \"float screenwindow\" [ -0.02 0.02 -0.02 0.02 ]\n\
             Film \"rgb\" \"integer xresolution\" 4 \"integer yresolution\" 4\n\
             PixelFilter \"box\"\n\
             Sampler \"zsobol\" \"integer pixelsamples\" 1024\n\
             Integrator \"path\" \"integer maxdepth\" 1\n\
             WorldBegin\n\
             AttributeBegin\nTranslate 0 0 2\n{motion}\n\
             AreaLightSource \"diffuse\" \"rgb L\" [ 1 1 1 ]\n\
             Shape \"sphere\" \"float radius\" 0.2\nAttributeEnd\n\
             Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 2 3 ]\n\
               \"point3 P\" [ -5 -5 0  5 -5 0  5 5 0  -5 5 0 ]\n"
        )
    };
    let grow = "ActiveTransform EndTime\nScale 2 2 2\nActiveTransform All";
    let (m, _) = render_lum(&load(&scene(grow)).scene, 2);
    let (s, _) = render_lum(&load(&scene("")).scene, 2);
    let ratio = mean(&m) / mean(&s);
    // Both estimates sample the sphere by area with MIS; at 16 x 1024 samples their
    // relative standard errors are below 0.3 %, so 1 % is about 3 of them combined.
    let want = 7.0 / 3.0;
    assert!(
        (ratio / want - 1.0).abs() < 0.01,
        "growing/still irradiance {ratio}, want {want}"
    );
}

#[test]
fn transform_times_and_active_transform_make_keyframes() {
    let l = load(
        "TransformTimes 0 0.5 1\nWorldBegin\nAttributeBegin\n\
         ActiveTransform Keyframe 1\nTranslate 1 0 0\n\
         ActiveTransform EndTime\nTranslate 2 0 0\nActiveTransform All\n\
         Shape \"sphere\"\nAttributeEnd\nShape \"sphere\"\n",
    );
    let inst = &l.scene.instances.instances;
    assert_eq!(inst.len(), 1, "only the moving sphere becomes an instance");
    let m = inst[0].motion.as_ref().expect("the instance moves");
    assert_eq!(m.times(), &[0.0, 0.5, 1.0]);
    let xs: Vec<f32> = m
        .keys()
        .iter()
        .map(|k| k.point(glam::Vec3::ZERO).x)
        .collect();
    assert_eq!(xs, vec![0.0, 1.0, 2.0]);
    assert_eq!(
        l.scene.shapes.analytic.len(),
        1,
        "the still sphere stays in the world"
    );

    // A two-key CTM whose keys agree does not move.
    let l = load("WorldBegin\nActiveTransform StartTime\nTranslate 1 0 0\nActiveTransform EndTime\nTranslate 1 0 0\nActiveTransform All\nShape \"sphere\"\n");
    assert!(l.scene.instances.instances.is_empty());
}

#[test]
fn motion_errors_are_located() {
    assert_error_at(
        "ActiveTransform Keyframe 2\nWorldBegin\n",
        "ActiveTransform",
        &["Keyframe 2", "2 keyframes"],
    );
    assert_error_at(
        "ActiveTransform EndTime\nTranslate 1 0 0\nTransformTimes 0 0.5 1\nWorldBegin\n",
        "TransformTimes",
        &["put TransformTimes first"],
    );
    assert_error_at(
        "TransformTimes 1 0\nWorldBegin\n",
        "TransformTimes",
        &["nondecreasing"],
    );
    assert_error_at(
        "WorldBegin\nTransformTimes 0 1\n",
        "TransformTimes",
        &["before WorldBegin"],
    );
    assert_error_at(
        "WorldBegin\nObjectBegin \"o\"\nActiveTransform EndTime\nTranslate 1 0 0\nShape \"sphere\"\nObjectEnd\n",
        "Shape",
        &["ObjectInstance"],
    );
    assert_error_at(
        "WorldBegin\nActiveTransform EndTime\nRotate 30 0 0 1\nLightSource \"infinite\"\n",
        "LightSource",
        &["moving infinite light"],
    );
    assert_error_at(
        "WorldBegin\nShape \"trianglemesh\" \"integer indices\" [ 0 1 2 ] \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ] \"point3 Pkeys\" [ 0 0 0 ]\n",
        "\"point3 Pkeys\"",
        &["has 1 points", "need 3"],
    );
    // A moving instance is fine; so is a moving light.
    assert!(try_load(
        "WorldBegin\nObjectBegin \"o\"\nShape \"sphere\"\nObjectEnd\nActiveTransform EndTime\nTranslate 1 0 0\nObjectInstance \"o\"\nLightSource \"spot\"\n",
        LoadOptions::default()
    )
    .is_ok());
}

/// Deformation blur: a mesh whose keyframe positions ("point3 Pkeys") translate it
/// renders as the same mesh moved rigidly by keyframed transforms (both interpolate
/// the vertices linearly); and a mesh that only deforms blurs where it moves and stays
/// sharp where it does not.
#[test]
fn deforming_mesh_blurs_like_its_vertices_move() {
    let quad = |extra: &str| {
        format!(
            "Material \"diffuse\"\nShape \"trianglemesh\" \"integer indices\" [ 0 1 2  0 2 3 ]\n\
             \"point3 P\" [ -0.2 -0.2 0  0.2 -0.2 0  0.2 0.2 0  -0.2 0.2 0 ] {extra}\n"
        )
    };
    let scene = |body: &str| {
        format!(
            "LookAt 0 0 -5  0 0 0  0 1 0\n\
             Camera \"orthographic\" \"float screenwindow\" [ -1 1 -0.5 0.5 ]\n\
             Film \"rgb\" \"integer xresolution\" 80 \"integer yresolution\" 40\n\
             Sampler \"zsobol\" \"integer pixelsamples\" 64\n\
             Integrator \"path\" \"integer maxdepth\" 1\n\
             WorldBegin\nLightSource \"distant\" \"point3 from\" [ 0 0 -1 ] \"point3 to\" [ 0 0 0 ]\n\
             AttributeBegin\n{body}AttributeEnd\n"
        )
    };
    let deforming = scene(&quad(
        "\"point3 Pkeys\" [ 0.4 -0.2 0  0.8 -0.2 0  0.8 0.2 0  0.4 0.2 0 ]",
    ));
    let rigid = scene(&format!(
        "ActiveTransform EndTime\nTranslate 0.6 0 0\nActiveTransform All\n{}",
        quad("")
    ));
    let d = load(&deforming).scene;
    assert_eq!(d.instances.instances.len(), 1);
    let (a, _) = render_lum(&d, 21);
    let (b, _) = render_lum(&load(&rigid).scene, 21);
    let (c, _) = render_lum(&load(&rigid).scene, 22);
    assert_within_noise(&a, &b, &c, "deforming and rigid motion");

    // Only the right edge moves (to x = 0.6): the left edge stays sharp, the right
    // one spreads into a ramp over 0.4.
    let stretch = scene(&quad(
        "\"point3 Pkeys\" [ -0.2 -0.2 0  0.6 -0.2 0  0.6 0.2 0  -0.2 0.2 0 ]",
    ));
    let (s, w) = render_lum(&load(&stretch).scene, 23);
    let row = &s[20 * w..21 * w];
    // Pixel i's centre is at x = -1 + (i + 0.5) / 40.
    let centre = |i: usize| -1.0 + (i as f32 + 0.5) / 40.0;
    let full = row[40];
    assert!(full > 0.0);
    assert_eq!(
        row[30],
        0.0,
        "nothing left of the fixed edge (x = {})",
        centre(30)
    );
    assert!(
        (row[34] / full - 1.0).abs() < 0.02,
        "the fixed edge's side is fully covered"
    );
    // The moving edge is at 0.2 + 0.4 t: it covers x in (0.2, 0.6) for the fraction
    // (0.6 - x) / 0.4 of the shutter. 64 stratified time samples per pixel leave an
    // error of a few 0.1 %; the allowance is 3 %.
    for i in [50, 54, 58, 62] {
        let x = centre(i);
        let want = ((0.6 - x) / 0.4) as f64;
        assert!(
            (row[i] / full - want).abs() < 0.03,
            "coverage at x = {x}: {} against {want}",
            row[i] / full
        );
    }
}

/// A camera translating by +d over the shutter sees a still emitter as a camera at rest
/// sees the emitter moving by -d.
#[test]
fn moving_camera_blurs_like_the_opposite_object_motion() {
    let (r, px) = (0.1f32, 40.0f32);
    let camera = |motion: &str| {
        format!(
            "{motion}\nLookAt 0 0 -5  0 0 0  0 1 0\n\
             ActiveTransform All\n\
             Camera \"orthographic\" \"float screenwindow\" [ -1.5 1.5 -0.5 0.5 ]\n\
             Film \"rgb\" \"integer xresolution\" {} \"integer yresolution\" {}\n\
             PixelFilter \"box\"\n\
             Sampler \"zsobol\" \"integer pixelsamples\" 64\n\
             Integrator \"path\" \"integer maxdepth\" 0\nWorldBegin\n",
            (3.0 * px) as u32,
            px as u32
        )
    };
    // The camera's CTM is camera-from-world: moving the camera by +1 in x prepends
    // Translate -1 0 0 at the end keyframe.
    let moving_camera = format!(
        "{}{}",
        camera("ActiveTransform EndTime\nTranslate -1 0 0\nActiveTransform All"),
        emitter("", r)
    );
    let moving_object = format!(
        "{}{}",
        camera(""),
        emitter(
            "ActiveTransform EndTime\nTranslate -1 0 0\nActiveTransform All",
            r
        )
    );
    let scene = load(&moving_camera).scene;
    assert!(scene.camera.motion.is_some());
    let (a, _) = render_lum(&scene, 31);
    let (b, _) = render_lum(&load(&moving_object).scene, 31);
    let (c, _) = render_lum(&load(&moving_object).scene, 32);
    assert_within_noise(&a, &b, &c, "moving camera and moving object");
}

/// The top-level BVH bounds a moving object over the shutter interval only: a sphere
/// translating by 4 over the keyframes' [0, 1] but seen through a shutter of [0, 0.25]
/// is bounded over its first unit of travel.
#[test]
fn moving_bounds_cover_the_shutter_interval() {
    let src = |shutter: &str| {
        format!(
            "Camera \"perspective\" {shutter}\nWorldBegin\nAttributeBegin\n\
             ActiveTransform EndTime\nTranslate 4 0 0\nActiveTransform All\n\
             Shape \"sphere\" \"float radius\" 0.5\nAttributeEnd\n"
        )
    };
    let full = load(&src("")).scene.instances.bounds();
    let quarter = load(&src(r#""float shutterclose" 0.25"#))
        .scene
        .instances
        .bounds();
    // The sampled bound is padded by the farthest a point travels between samples
    // (isotropically), a few thousandths here.
    assert!((full.min.x + 0.5).abs() < 1e-2 && (full.max.x - 4.5).abs() < 1e-2);
    assert!(
        (quarter.min.x + 0.5).abs() < 1e-2 && (quarter.max.x - 1.5).abs() < 1e-2,
        "bounds {quarter:?} over the shutter [0, 0.25]"
    );
}
