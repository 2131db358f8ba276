//! Semantic tests of the pbrt-v4 scene builder: each directive, through `load_str`, checked
//! on the built `Scene`; and one test per kind of bad input, checking the error's
//! `file:line:col:` prefix and that it names the offending token.

use glam::{Vec2, Vec3};
use prism::camera::CameraSample;
use prism::film::Filter;
use prism::light::Light;
use prism::material::{ConductorSpectra, Material, Roughness};
use prism::sampling::SamplerKind;
use prism::scene::builder::{load_file, load_str, LoadOptions};
use prism::scene::Scene;
use prism::shape::ShapeRef;
use prism::spectrum::data::cie::{CIE_LAMBDA_MIN, CIE_SAMPLES, CIE_Y, CIE_Y_INTEGRAL};
use prism::spectrum::named::named_spectrum;
use prism::spectrum::Spectrum;
use prism::texture::SpectrumTexture;
use std::path::{Path, PathBuf};

use crate::common::*;

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/// A triangle in the z = 0 plane, given without indices (3 vertices).
const TRI: &str = r#"Shape "trianglemesh" "point3 P" [ 0 0 0  1 0 0  0 1 0 ]"#;

fn approx(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn assert_vec(a: Vec3, b: Vec3) {
    assert!((a - b).length() < 1e-4, "expected {b:?}, got {a:?}");
}

fn assert_verts(s: &Scene, mesh: usize, want: &[[f32; 3]]) {
    let m = &s.shapes.meshes[mesh];
    assert_eq!(m.p.len(), want.len(), "vertex count");
    for (p, w) in m.p.iter().zip(want) {
        assert_vec(*p, Vec3::from_array(*w));
    }
}

fn ray_dir(s: &Scene, x: f32, y: f32) -> (Vec3, Vec3) {
    let r = s.camera.generate_ray(&CameraSample {
        p_film: Vec2::new(x, y),
        p_lens: Vec2::new(0.5, 0.5),
        time: 0.5,
    });
    (r.o, r.d)
}

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.normalize()
        .dot(b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// Integral of CIE Y times `f` at 1 nm over 360-830 nm (pbrt-v4's `InnerProduct(Y, s)`).
fn integral_y(f: impl Fn(f32) -> f32) -> f32 {
    (0..CIE_SAMPLES)
        .map(|i| CIE_Y[i] as f64 * f(CIE_LAMBDA_MIN + i as f32) as f64)
        .sum::<f64>() as f32
}

fn area_light(s: &Scene, i: usize) -> &prism::light::DiffuseAreaLight {
    match &s.lights[i] {
        Light::DiffuseArea(a) => a,
        other => panic!("light {i} should be an area light, got {other:?}"),
    }
}

fn point_light(s: &Scene, i: usize) -> &prism::light::PointLight {
    match &s.lights[i] {
        Light::Point(p) => p,
        other => panic!("light {i} should be a point light, got {other:?}"),
    }
}

/// A fresh directory under the system temp dir, removed on drop.
// ---------------------------------------------------------------------------------------
// Transforms
// ---------------------------------------------------------------------------------------

#[test]
fn directive_translate_moves_meshes() {
    let s = world(&format!("Translate 1 2 3\n{TRI}"));
    assert_verts(&s, 0, &[[1.0, 2.0, 3.0], [2.0, 2.0, 3.0], [1.0, 3.0, 3.0]]);
}

#[test]
fn directive_scale_scales_meshes() {
    let s = world(&format!("Scale 2 3 4\n{TRI}"));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]]);
}

#[test]
fn directive_rotate_turns_meshes_counterclockwise_about_the_axis() {
    let s = world(&format!("Rotate 90 0 0 1\n{TRI}"));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]);
    // The axis need not be normalised.
    let s = world(&format!("Rotate 90 0 0 5\n{TRI}"));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]);
    let s = world(&format!("Rotate 90 1 0 0\n{TRI}"));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
}

#[test]
fn directive_transforms_compose_last_applied_first() {
    // pbrt post-multiplies: the directive nearest the shape acts on it first.
    let s = world(&format!("Translate 1 0 0\nScale 2 2 2\n{TRI}"));
    assert_verts(&s, 0, &[[1.0, 0.0, 0.0], [3.0, 0.0, 0.0], [1.0, 2.0, 0.0]]);
    let s = world(&format!("Scale 2 2 2\nTranslate 1 0 0\n{TRI}"));
    assert_verts(&s, 0, &[[2.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 2.0, 0.0]]);
}

#[test]
fn directive_transform_replaces_the_ctm_with_a_column_major_matrix() {
    // The last four numbers are the translation column, and the earlier Translate is gone.
    let s = world(&format!(
        "Translate 5 5 5\nTransform [ 1 0 0 0  0 1 0 0  0 0 1 0  1 2 3 1 ]\n{TRI}"
    ));
    assert_verts(&s, 0, &[[1.0, 2.0, 3.0], [2.0, 2.0, 3.0], [1.0, 3.0, 3.0]]);
    // A non-symmetric linear part: the first four numbers are the image of +x.
    let s = world(&format!(
        "Transform [ 0 1 0 0  -1 0 0 0  0 0 1 0  0 0 0 1 ]\n{TRI}"
    ));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]);
}

#[test]
fn directive_concat_transform_post_multiplies_the_ctm() {
    let s = world(&format!(
        "Translate 1 0 0\nConcatTransform [ 2 0 0 0  0 2 0 0  0 0 2 0  0 0 0 1 ]\n{TRI}"
    ));
    assert_verts(&s, 0, &[[1.0, 0.0, 0.0], [3.0, 0.0, 0.0], [1.0, 2.0, 0.0]]);
    let s = world(&format!(
        "Scale 2 2 2\nConcatTransform [ 1 0 0 0  0 1 0 0  0 0 1 0  0 0 1 1 ]\n{TRI}"
    ));
    assert_verts(&s, 0, &[[0.0, 0.0, 2.0], [2.0, 0.0, 2.0], [0.0, 2.0, 2.0]]);
}

#[test]
fn directive_identity_resets_the_ctm() {
    let s = world(&format!(
        "Translate 1 1 1\nRotate 30 0 1 0\nIdentity\n{TRI}"
    ));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
}

#[test]
fn directive_world_begin_resets_the_ctm() {
    let s = scene(&format!("Translate 7 7 7\nWorldBegin\n{TRI}"));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
}

#[test]
fn directive_coordinate_system_and_coord_sys_transform_restore_a_named_ctm() {
    let s = world(&format!(
        "Translate 1 0 0\nCoordinateSystem \"a\"\nIdentity\nTranslate 0 5 0\nCoordSysTransform \"a\"\n{TRI}\n\
         CoordSysTransform \"world\"\n{TRI}"
    ));
    assert_verts(&s, 0, &[[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 0.0]]);
    assert_verts(&s, 1, &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
}

#[test]
fn directive_coord_sys_transform_camera_is_the_camera_frame() {
    // pbrt's camera space: +z forward, +y up, +x = up x forward (world -x here).
    let s = scene(&format!("LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\"\nWorldBegin\nCoordSysTransform \"camera\"\n{TRI}"));
    assert_verts(&s, 0, &[[0.0, 0.0, 5.0], [-1.0, 0.0, 5.0], [0.0, 1.0, 5.0]]);
}

#[test]
fn directive_transform_begin_end_restores_only_the_transform() {
    let s = world(&format!(
        "TransformBegin\nTranslate 1 0 0\nMaterial \"conductor\"\nTransformEnd\n{TRI}"
    ));
    assert_verts(&s, 0, &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let m = s.mesh_info[0].material as usize;
    assert!(
        matches!(s.materials[m], Material::Conductor { .. }),
        "the material set inside TransformBegin stays: {:?}",
        s.materials[m]
    );
}

#[test]
fn directive_attribute_begin_end_restores_transform_material_light_and_orientation() {
    let s = world(&format!(
        "AttributeBegin\n  Translate 1 0 0\n  Material \"conductor\"\n  ReverseOrientation\n  \
         AreaLightSource \"diffuse\"\n  {TRI}\nAttributeEnd\n{TRI}"
    ));
    assert_verts(&s, 0, &[[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 0.0]]);
    assert!(s.shapes.meshes[0].flip_normals);
    assert!(s.mesh_info[0].area_light.is_some());
    assert!(matches!(
        s.materials[s.mesh_info[0].material as usize],
        Material::Conductor { .. }
    ));
    // After AttributeEnd: all restored.
    assert_verts(&s, 1, &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert!(!s.shapes.meshes[1].flip_normals);
    assert_eq!(s.mesh_info[1].area_light, None);
    assert_eq!(
        s.materials[s.mesh_info[1].material as usize],
        Material::Diffuse {
            reflectance: Spectrum::Constant(0.5).into()
        }
    );
    assert_eq!(s.lights.len(), 1);
}

#[test]
fn directive_attribute_end_keeps_named_materials_and_coordinate_systems() {
    let s = world(&format!(
        "AttributeBegin\n Translate 0 0 3\n CoordinateSystem \"up3\"\n \
         MakeNamedMaterial \"m\" \"string type\" \"conductor\"\nAttributeEnd\n\
         CoordSysTransform \"up3\"\nNamedMaterial \"m\"\n{TRI}"
    ));
    assert_verts(&s, 0, &[[0.0, 0.0, 3.0], [1.0, 0.0, 3.0], [0.0, 1.0, 3.0]]);
    assert!(matches!(
        s.materials[s.mesh_info[0].material as usize],
        Material::Conductor { .. }
    ));
}

// ---------------------------------------------------------------------------------------
// Camera
// ---------------------------------------------------------------------------------------

#[test]
fn directive_lookat_perspective_centre_ray_points_at_look() {
    let s = scene(
        "LookAt 1 2 3  1 2 0  0 1 0\nCamera \"perspective\" \"float fov\" 60\n\
         Film \"rgb\" \"integer xresolution\" 100 \"integer yresolution\" 100\nWorldBegin\n",
    );
    let (o, d) = ray_dir(&s, 50.0, 50.0);
    assert_vec(o, Vec3::new(1.0, 2.0, 3.0));
    assert_vec(d, Vec3::new(0.0, 0.0, -1.0));
    assert!(approx(d.length(), 1.0, 1e-6), "camera rays are normalised");
    // An oblique LookAt: the centre ray still goes to the look point.
    let s = scene("LookAt 1 1 1  4 5 1  0 0 1\nCamera \"perspective\"\nWorldBegin\n");
    let (w, h) = s.camera.resolution();
    let (o, d) = ray_dir(&s, w as f32 / 2.0, h as f32 / 2.0);
    assert_vec(o, Vec3::new(1.0, 1.0, 1.0));
    assert_vec(d, Vec3::new(3.0, 4.0, 0.0) / 5.0);
}

#[test]
fn directive_lookat_perspective_corner_rays_follow_pbrt_conventions() {
    // Square film, fov 60: corners at (+-t, +-t, 1) in camera space, t = tan 30.
    // Camera +x is up x forward = world -x, so the image's left edge sees world +x.
    let s = scene(
        "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 60\n\
         Film \"rgb\" \"integer xresolution\" 100 \"integer yresolution\" 100\nWorldBegin\n",
    );
    let t = 30f32.to_radians().tan();
    let (_, d) = ray_dir(&s, 0.0, 0.0);
    assert_vec(d, Vec3::new(t, t, -1.0).normalize());
    let (_, d) = ray_dir(&s, 100.0, 100.0);
    assert_vec(d, Vec3::new(-t, -t, -1.0).normalize());
    let (_, d) = ray_dir(&s, 100.0, 0.0);
    assert_vec(d, Vec3::new(-t, t, -1.0).normalize());
    let (_, d) = ray_dir(&s, 50.0, 0.0);
    assert!(
        approx(angle_deg(d, Vec3::NEG_Z), 30.0, 1e-4),
        "top edge is fov/2 from the axis"
    );
    // With the usual `Scale -1 1 1` in front, the image is mirrored to right-handed.
    let s = scene(
        "Scale -1 1 1\nLookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 60\n\
         Film \"rgb\" \"integer xresolution\" 100 \"integer yresolution\" 100\nWorldBegin\n",
    );
    let (_, d) = ray_dir(&s, 0.0, 0.0);
    assert_vec(d, Vec3::new(-t, t, -1.0).normalize());
}

#[test]
fn camera_fov_spans_the_shorter_image_axis() {
    // Landscape: fov is vertical.
    let s = scene(
        "LookAt 0 0 0  0 0 1  0 1 0\nCamera \"perspective\" \"float fov\" 90\n\
         Film \"rgb\" \"integer xresolution\" 200 \"integer yresolution\" 100\nWorldBegin\n",
    );
    let (_, top) = ray_dir(&s, 100.0, 0.0);
    assert!(
        approx(angle_deg(top, Vec3::Z), 45.0, 1e-4),
        "top edge at 45 degrees, got {top:?}"
    );
    let (_, left) = ray_dir(&s, 0.0, 50.0);
    assert!(
        approx(angle_deg(left, Vec3::Z), 2f32.atan().to_degrees(), 1e-4),
        "left edge at atan(2), got {left:?}"
    );
    // Portrait: fov is horizontal.
    let s = scene(
        "LookAt 0 0 0  0 0 1  0 1 0\nCamera \"perspective\" \"float fov\" 90\n\
         Film \"rgb\" \"integer xresolution\" 100 \"integer yresolution\" 200\nWorldBegin\n",
    );
    let (_, left) = ray_dir(&s, 0.0, 100.0);
    assert!(
        approx(angle_deg(left, Vec3::Z), 45.0, 1e-4),
        "left edge at 45 degrees, got {left:?}"
    );
    let (_, top) = ray_dir(&s, 50.0, 0.0);
    assert!(
        approx(angle_deg(top, Vec3::Z), 2f32.atan().to_degrees(), 1e-4),
        "top edge at atan(2), got {top:?}"
    );
}

#[test]
fn camera_default_fov_is_90_degrees() {
    let s =
        scene("Film \"rgb\" \"integer xresolution\" 10 \"integer yresolution\" 10\nWorldBegin\n");
    let (o, d) = ray_dir(&s, 5.0, 0.0);
    assert_vec(o, Vec3::ZERO);
    assert!(approx(angle_deg(d, Vec3::Z), 45.0, 1e-4));
}

#[test]
fn load_options_resolution_overrides_the_film_and_keeps_the_framing_rule() {
    let src = "Camera \"perspective\" \"float fov\" 90\nFilm \"rgb\" \"integer xresolution\" 10 \"integer yresolution\" 10\nWorldBegin\n";
    let s = try_load(
        src,
        LoadOptions {
            resolution: Some((40, 20)),
            ..Default::default()
        },
    )
    .unwrap()
    .scene;
    assert_eq!(s.settings.resolution, (40, 20));
    assert_eq!(s.camera.resolution(), (40, 20));
    let (_, top) = ray_dir(&s, 20.0, 0.0);
    assert!(approx(angle_deg(top, Vec3::Z), 45.0, 1e-4));
}

// ---------------------------------------------------------------------------------------
// Film, PixelFilter, Sampler, Integrator
// ---------------------------------------------------------------------------------------

#[test]
fn directive_film_sets_resolution_and_filename() {
    let s = scene(
        "Film \"rgb\" \"integer xresolution\" 40 \"integer yresolution\" 30 \"string filename\" \"out/foo.png\"\nWorldBegin\n",
    );
    assert_eq!(s.settings.resolution, (40, 30));
    assert_eq!(s.camera.resolution(), (40, 30));
    assert_eq!(s.settings.filename, PathBuf::from("out/foo.png"));
}

#[test]
fn film_defaults_are_pbrt_v4s() {
    let s = scene("WorldBegin\n");
    assert_eq!(s.settings.resolution, (1280, 720));
    assert_eq!(s.settings.filename, PathBuf::from("pbrt.exr"));
    assert_eq!(s.settings.max_component, f32::INFINITY);
    assert!(approx(s.settings.exposure, 1.0, 1e-6));
}

#[test]
fn film_iso_and_shutter_set_the_exposure() {
    let s = scene("Camera \"perspective\" \"float shutteropen\" 0 \"float shutterclose\" 0.5\nFilm \"rgb\" \"float iso\" 400 \"float maxcomponentvalue\" 10\nWorldBegin\n");
    assert!(
        approx(s.settings.exposure, 2.0, 1e-6),
        "exposure = iso/100 * shutter time, got {}",
        s.settings.exposure
    );
    assert_eq!(s.settings.max_component, 10.0);
}

#[test]
fn directive_pixel_filter_types_and_radii() {
    let f = |src: &str| scene(&format!("{src}\nWorldBegin\n")).settings.filter;
    assert_eq!(
        f(""),
        Filter::Gaussian {
            radius: Vec2::splat(1.5),
            sigma: 0.5
        },
        "default filter"
    );
    assert_eq!(
        f("PixelFilter \"box\""),
        Filter::Box {
            radius: Vec2::splat(0.5)
        }
    );
    assert_eq!(
        f("PixelFilter \"box\" \"float xradius\" 1 \"float yradius\" 2"),
        Filter::Box {
            radius: Vec2::new(1.0, 2.0)
        }
    );
    assert_eq!(
        f("PixelFilter \"triangle\""),
        Filter::Triangle {
            radius: Vec2::splat(2.0)
        }
    );
    assert_eq!(
        f("PixelFilter \"gaussian\" \"float xradius\" 3 \"float sigma\" 0.8"),
        Filter::Gaussian {
            radius: Vec2::new(3.0, 1.5),
            sigma: 0.8
        }
    );
    assert_eq!(
        f("PixelFilter \"mitchell\""),
        Filter::Mitchell {
            radius: Vec2::splat(2.0),
            b: 1.0 / 3.0,
            c: 1.0 / 3.0
        }
    );
    assert_eq!(
        f("PixelFilter \"mitchell\" \"float B\" 0.5 \"float C\" 0.25 \"float yradius\" 1"),
        Filter::Mitchell {
            radius: Vec2::new(2.0, 1.0),
            b: 0.5,
            c: 0.25
        }
    );
    assert_eq!(
        f("PixelFilter \"sinc\""),
        Filter::LanczosSinc {
            radius: Vec2::splat(4.0),
            tau: 3.0
        }
    );
    assert_eq!(
        f("PixelFilter \"sinc\" \"float tau\" 2"),
        Filter::LanczosSinc {
            radius: Vec2::splat(4.0),
            tau: 2.0
        }
    );
}

#[test]
fn directive_sampler_types_spp_and_seed() {
    let st = |src: &str| scene(&format!("{src}\nWorldBegin\n")).settings;
    let s = st("");
    assert_eq!(
        (s.sampler, s.spp, s.seed),
        (SamplerKind::Sobol, 16, 0),
        "default is zsobol, 16 spp"
    );
    let s = st("Sampler \"independent\" \"integer pixelsamples\" 7 \"integer seed\" 3");
    assert_eq!((s.sampler, s.spp, s.seed), (SamplerKind::Independent, 7, 3));
    let s = st("Sampler \"stratified\" \"integer xsamples\" 2 \"integer ysamples\" 3 \"bool jitter\" false");
    assert_eq!(
        (s.sampler, s.spp),
        (
            SamplerKind::Stratified {
                x: 2,
                y: 3,
                jitter: false
            },
            6
        )
    );
    let s = st("Sampler \"stratified\"");
    assert_eq!(
        (s.sampler, s.spp),
        (
            SamplerKind::Stratified {
                x: 4,
                y: 4,
                jitter: true
            },
            16
        )
    );
    for name in ["sobol", "zsobol", "paddedsobol"] {
        let s = st(&format!("Sampler \"{name}\" \"integer pixelsamples\" 32"));
        assert_eq!((s.sampler, s.spp), (SamplerKind::Sobol, 32), "{name}");
    }
    // Option "seed" is the default for the sampler's seed.
    let s = st("Option \"integer seed\" 9\nSampler \"independent\"");
    assert_eq!(s.seed, 9);
}

#[test]
fn load_options_override_spp_and_seed() {
    let opts = LoadOptions {
        spp: Some(12),
        seed: Some(77),
        ..Default::default()
    };
    let s = try_load(
        "Sampler \"independent\" \"integer pixelsamples\" 4 \"integer seed\" 1\nWorldBegin\n",
        opts,
    )
    .unwrap()
    .scene;
    assert_eq!((s.settings.spp, s.settings.seed), (12, 77));
    // Stratified: the most square factorisation of the requested count.
    let s = try_load("Sampler \"stratified\"\nWorldBegin\n", opts)
        .unwrap()
        .scene;
    assert_eq!(
        (s.settings.sampler, s.settings.spp),
        (
            SamplerKind::Stratified {
                x: 4,
                y: 3,
                jitter: true
            },
            12
        )
    );
}

#[test]
fn directive_integrator_path_maxdepth_and_regularize() {
    let s =
        scene("Integrator \"path\" \"integer maxdepth\" 3 \"bool regularize\" true\nWorldBegin\n");
    assert_eq!((s.settings.max_depth, s.settings.regularize), (3, true));
    let s = scene("Integrator \"path\"\nWorldBegin\n");
    assert_eq!((s.settings.max_depth, s.settings.regularize), (5, false));
    let s = scene("WorldBegin\n");
    assert_eq!(
        (s.settings.max_depth, s.settings.regularize),
        (5, false),
        "no Integrator: pbrt's defaults"
    );
}

// ---------------------------------------------------------------------------------------
// Materials
// ---------------------------------------------------------------------------------------

fn material_of_mesh(s: &Scene, mesh: usize) -> &Material {
    &s.materials[s.mesh_info[mesh].material as usize]
}

#[test]
fn default_material_is_diffuse_half_reflectance() {
    let s = world(TRI);
    assert_eq!(
        material_of_mesh(&s, 0),
        &Material::Diffuse {
            reflectance: Spectrum::Constant(0.5).into()
        }
    );
}

#[test]
fn directive_material_diffuse_rgb_reflectance() {
    let s = world(&format!(
        "Material \"diffuse\" \"rgb reflectance\" [ 0.5 0.5 0.5 ]\n{TRI}"
    ));
    let Material::Diffuse {
        reflectance: SpectrumTexture::Constant(reflectance),
    } = material_of_mesh(&s, 0)
    else {
        panic!("diffuse expected")
    };
    assert!(
        matches!(reflectance, Spectrum::RgbAlbedo(_)),
        "{reflectance:?}"
    );
    for l in [400.0, 550.0, 700.0] {
        assert!(
            approx(reflectance.eval(l), 0.5, 1e-4),
            "grey RGB is a flat spectrum: {} at {l}",
            reflectance.eval(l)
        );
    }
    // A red reflectance is higher at long wavelengths.
    let s = world(&format!(
        "Material \"diffuse\" \"rgb reflectance\" [ 0.8 0.1 0.1 ]\n{TRI}"
    ));
    let Material::Diffuse {
        reflectance: SpectrumTexture::Constant(reflectance),
    } = material_of_mesh(&s, 0)
    else {
        panic!("diffuse expected")
    };
    assert!(reflectance.eval(650.0) > 0.5 && reflectance.eval(450.0) < 0.3);
}

#[test]
fn directive_material_diffuse_default_reflectance() {
    let s = world(&format!("Material \"diffuse\"\n{TRI}"));
    assert_eq!(
        material_of_mesh(&s, 0),
        &Material::Diffuse {
            reflectance: Spectrum::Constant(0.5).into()
        }
    );
}

#[test]
fn directive_material_conductor_named_eta_k_and_roughness() {
    let s = world(&format!(
        "Material \"conductor\" \"spectrum eta\" \"metal-Au-eta\" \"spectrum k\" \"metal-Au-k\" \"float roughness\" 0.2\n{TRI}"
    ));
    assert_eq!(
        material_of_mesh(&s, 0),
        &Material::Conductor {
            spectra: ConductorSpectra::EtaK {
                eta: named_spectrum("metal-Au-eta").unwrap().into(),
                k: named_spectrum("metal-Au-k").unwrap().into()
            },
            roughness: Roughness::constant(0.2, 0.2, true),
        }
    );
}

#[test]
fn directive_material_conductor_defaults_to_smooth_copper() {
    let s = world(&format!("Material \"conductor\"\n{TRI}"));
    assert_eq!(
        material_of_mesh(&s, 0),
        &Material::Conductor {
            spectra: ConductorSpectra::EtaK {
                eta: named_spectrum("metal-Cu-eta").unwrap().into(),
                k: named_spectrum("metal-Cu-k").unwrap().into()
            },
            roughness: Roughness::constant(0.0, 0.0, true),
        }
    );
}

#[test]
fn directive_material_conductor_anisotropic_roughness_without_remap() {
    let s = world(&format!(
        "Material \"conductor\" \"float uroughness\" 0.1 \"float vroughness\" 0.3 \"bool remaproughness\" false\n{TRI}"
    ));
    let Material::Conductor { roughness, .. } = material_of_mesh(&s, 0) else {
        panic!("conductor expected")
    };
    assert_eq!(*roughness, Roughness::constant(0.1, 0.3, false));
}

#[test]
fn directive_material_conductor_reflectance() {
    let s = world(&format!(
        "Material \"conductor\" \"rgb reflectance\" [ 0.9 0.6 0.2 ]\n{TRI}"
    ));
    let Material::Conductor {
        spectra: ConductorSpectra::Reflectance(SpectrumTexture::Constant(r)),
        ..
    } = material_of_mesh(&s, 0)
    else {
        panic!(
            "conductor by reflectance expected, got {:?}",
            material_of_mesh(&s, 0)
        )
    };
    assert!(matches!(r, Spectrum::RgbAlbedo(_)));
    assert!(r.eval(650.0) > r.eval(450.0));
}

#[test]
fn directive_material_conductor_eta_k_as_spectrum_pairs() {
    let s = world(&format!(
        "Material \"conductor\" \"spectrum eta\" [ 400 0.2  700 0.4 ] \"spectrum k\" [ 400 3  700 5 ]\n{TRI}"
    ));
    let Material::Conductor {
        spectra:
            ConductorSpectra::EtaK {
                eta: SpectrumTexture::Constant(eta),
                k: SpectrumTexture::Constant(k),
            },
        ..
    } = material_of_mesh(&s, 0)
    else {
        panic!("conductor expected")
    };
    assert!(approx(eta.eval(550.0), 0.3, 1e-4) && approx(k.eval(550.0), 4.0, 1e-4));
}

#[test]
fn directive_material_dielectric_eta_and_roughness() {
    let s = world(&format!("Material \"dielectric\"\n{TRI}"));
    assert_eq!(
        material_of_mesh(&s, 0),
        &Material::Dielectric {
            eta: 1.5,
            roughness: Roughness::constant(0.0, 0.0, true)
        }
    );
    let s = world(&format!(
        "Material \"dielectric\" \"float eta\" 1.33 \"float roughness\" 0.1\n{TRI}"
    ));
    assert_eq!(
        material_of_mesh(&s, 0),
        &Material::Dielectric {
            eta: 1.33,
            roughness: Roughness::constant(0.1, 0.1, true)
        }
    );
    // A constant spectrum is not dispersion.
    let s = world(&format!(
        "Material \"dielectric\" \"spectrum eta\" [ 300 1.4  800 1.4 ]\n{TRI}"
    ));
    assert!(matches!(material_of_mesh(&s, 0), Material::Dielectric { eta, .. } if *eta == 1.4));
}

#[test]
fn directive_material_interface() {
    let s = world(&format!("Material \"interface\"\n{TRI}"));
    assert_eq!(material_of_mesh(&s, 0), &Material::Interface);
}

#[test]
fn directive_make_named_material_and_named_material() {
    let s = world(&format!(
        "MakeNamedMaterial \"gold\" \"string type\" \"conductor\" \"spectrum eta\" \"metal-Au-eta\" \"spectrum k\" \"metal-Au-k\"\n\
         MakeNamedMaterial \"glass\" \"string type\" \"dielectric\" \"float eta\" 1.7\n\
         {TRI}\nNamedMaterial \"glass\"\n{TRI}\nNamedMaterial \"gold\"\n{TRI}\nMaterial \"diffuse\" \"rgb reflectance\" [ 0.1 0.1 0.1 ]\n{TRI}"
    ));
    assert_eq!(
        material_of_mesh(&s, 0),
        &Material::Diffuse {
            reflectance: Spectrum::Constant(0.5).into()
        },
        "MakeNamedMaterial does not select"
    );
    assert!(matches!(material_of_mesh(&s, 1), Material::Dielectric { eta, .. } if *eta == 1.7));
    assert!(matches!(
        material_of_mesh(&s, 2),
        Material::Conductor { spectra: ConductorSpectra::EtaK { eta, .. }, .. } if *eta == named_spectrum("metal-Au-eta").unwrap().into()
    ));
    assert!(matches!(material_of_mesh(&s, 3), Material::Diffuse { .. }));
}

// ---------------------------------------------------------------------------------------
// Lights
// ---------------------------------------------------------------------------------------

#[test]
fn directive_area_light_source_makes_one_light_per_triangle() {
    let s = world(&format!(
        "Translate 0 0 2\nScale 2 2 1\nAreaLightSource \"diffuse\"\n{QUAD}"
    ));
    assert_eq!(s.lights.len(), 2);
    assert_eq!(s.mesh_info[0].area_light, Some(0));
    for tri in 0..2u32 {
        let al = area_light(&s, tri as usize);
        assert_eq!(al.shape, ShapeRef::Triangle { mesh: 0, tri });
        assert!(
            approx(al.area, 2.0, 1e-5),
            "world-space area of half a 2x2 square: {}",
            al.area
        );
        assert!(!al.two_sided, "one-sided by default");
    }
}

#[test]
fn area_light_default_spectrum_is_d65_with_unit_luminance() {
    let s = world(&format!("AreaLightSource \"diffuse\"\n{TRI}"));
    let al = area_light(&s, 0);
    let y = integral_y(|l| al.l.eval(l));
    assert!(
        approx(y, CIE_Y_INTEGRAL, 1e-3),
        "default L is D65 normalised to luminance 1: integral {y}"
    );
    assert!(
        approx(al.scale, 1.0 / y, 1e-4),
        "scale {} vs 1/integral {}",
        al.scale,
        1.0 / y
    );
}

#[test]
fn area_light_scale_is_divided_by_the_spectrum_luminance_integral() {
    // Blackbody: pbrt's normalised Planck spectrum, then scale / integral(Y * B).
    let s = world(&format!(
        "AreaLightSource \"diffuse\" \"blackbody L\" 4000 \"float scale\" 14\n{TRI}"
    ));
    let al = area_light(&s, 0);
    let planck = |l: f32| {
        let (h, c, k) = (6.626_069_57e-34f64, 299_792_458.0f64, 1.380_648_8e-23f64);
        let m = l as f64 * 1e-9;
        2.0 * h * c * c / (m.powi(5) * ((h * c / (m * k * 4000.0)).exp() - 1.0))
    };
    let peak = 2.897_772_1e-3 / 4000.0 * 1e9;
    let bb = |l: f32| (planck(l) / planck(peak as f32)) as f32;
    assert!(
        approx(al.l.eval(550.0), bb(550.0), 1e-3),
        "blackbody normalised to 1 at its peak"
    );
    let want = 14.0 / integral_y(bb);
    assert!(approx(al.scale, want, 1e-3), "scale {} vs {want}", al.scale);

    // A sampled spectrum, zero outside its range (pbrt's PiecewiseLinearSpectrum).
    let s = world(&format!(
        "AreaLightSource \"diffuse\" \"spectrum L\" [ 500 2  600 2 ] \"float scale\" 3\n{TRI}"
    ));
    let al = area_light(&s, 0);
    let want = 3.0
        / integral_y(|l| {
            if (500.0..=600.0).contains(&l) {
                2.0
            } else {
                0.0
            }
        });
    assert!(approx(al.scale, want, 2e-3), "scale {} vs {want}", al.scale);

    // A named spectrum.
    let s = world(&format!(
        "AreaLightSource \"diffuse\" \"spectrum L\" \"stdillum-D65\" \"float scale\" 5\n{TRI}"
    ));
    assert!(approx(area_light(&s, 0).scale, 5.0 / CIE_Y_INTEGRAL, 1e-3));
}

#[test]
fn area_light_rgb_is_normalised_by_the_d65_illuminant_only() {
    // pbrt-v4: for RGB, SpectrumToPhotometric looks at the colour space's illuminant
    // alone, so the RGB's magnitude scales the emission.
    let s = world(&format!(
        "AttributeBegin\nAreaLightSource \"diffuse\" \"rgb L\" [ 1 1 1 ] \"float scale\" 2\n{TRI}\nAttributeEnd\n\
         AreaLightSource \"diffuse\" \"rgb L\" [ 8 4 2 ] \"float scale\" 2\n{TRI}"
    ));
    let (a, b) = (area_light(&s, 0), area_light(&s, 1));
    assert!(matches!(a.l, Spectrum::RgbIlluminant(_)));
    assert!(
        approx(a.scale, 2.0 / CIE_Y_INTEGRAL, 1e-4),
        "scale {} vs {}",
        a.scale,
        2.0 / CIE_Y_INTEGRAL
    );
    assert_eq!(a.scale, b.scale, "scale does not depend on the RGB");
    // RGB (1,1,1) emits exactly the illuminant.
    let d65 = named_spectrum("stdillum-D65").unwrap();
    for l in [420.0, 550.0, 680.0] {
        assert!(
            approx(a.l.eval(l), d65.eval(l), 1e-3),
            "at {l}: {} vs {}",
            a.l.eval(l),
            d65.eval(l)
        );
    }
    assert!(
        b.l.eval(650.0) > 4.0 * a.l.eval(650.0),
        "a brighter RGB emits more"
    );
}

#[test]
fn area_light_twosided() {
    let s = world(&format!(
        "AreaLightSource \"diffuse\" \"bool twosided\" true\n{TRI}"
    ));
    assert!(area_light(&s, 0).two_sided);
}

#[test]
fn area_light_on_a_sphere_is_one_light() {
    let s = world(
        "Translate 0 0 4\nAreaLightSource \"diffuse\"\nShape \"sphere\" \"float radius\" 0.5",
    );
    assert_eq!(s.lights.len(), 1);
    assert_eq!(s.analytic_info[0].area_light, Some(0));
    let al = area_light(&s, 0);
    assert_eq!(al.shape, ShapeRef::Analytic(0));
    assert!(
        approx(al.area, std::f32::consts::PI, 1e-5),
        "4 pi r^2 = pi, got {}",
        al.area
    );
}

#[test]
fn area_lights_of_later_meshes_index_past_earlier_lights() {
    let s = world(&format!(
        "AreaLightSource \"diffuse\"\n{QUAD}\n{TRI}\nLightSource \"point\"\n{QUAD}"
    ));
    assert_eq!(s.lights.len(), 2 + 1 + 1 + 2);
    assert_eq!(
        s.mesh_info.iter().map(|m| m.area_light).collect::<Vec<_>>(),
        vec![Some(0), Some(2), Some(4)]
    );
    assert_eq!(
        area_light(&s, 5).shape,
        ShapeRef::Triangle { mesh: 2, tri: 1 }
    );
}

#[test]
fn directive_light_source_point_position_intensity_and_scale() {
    let s = world("Translate 10 0 0\nScale 2 2 2\nLightSource \"point\" \"point3 from\" [ 1 2 3 ] \"rgb I\" [ 0.5 0.5 0.5 ] \"float scale\" 2");
    let pl = point_light(&s, 0);
    assert_vec(pl.p, Vec3::new(12.0, 4.0, 6.0));
    assert!(matches!(pl.i, Spectrum::RgbIlluminant(_)));
    assert!(
        approx(pl.scale, 2.0 / CIE_Y_INTEGRAL, 1e-4),
        "RGB I normalised by D65 only: {}",
        pl.scale
    );
    assert!(approx(
        pl.i.eval(550.0),
        0.5 * named_spectrum("stdillum-D65").unwrap().eval(550.0),
        1e-3
    ));
}

#[test]
fn point_light_defaults_to_d65_at_the_origin() {
    let s = world("LightSource \"point\"");
    let pl = point_light(&s, 0);
    assert_vec(pl.p, Vec3::ZERO);
    assert!(approx(pl.scale, 1.0 / CIE_Y_INTEGRAL, 1e-3));
    let s = world("LightSource \"point\" \"blackbody I\" 3000");
    let pl = point_light(&s, 0);
    assert!(approx(pl.scale, 1.0 / integral_y(|l| pl.i.eval(l)), 1e-4));
}

// ---------------------------------------------------------------------------------------
// Shapes
// ---------------------------------------------------------------------------------------

#[test]
fn directive_shape_trianglemesh_indices_p_n_uv() {
    let s = world(
        "Translate 0 0 1\nScale 2 1 1\nShape \"trianglemesh\" \"integer indices\" [ 0 1 2  2 3 0 ]\n\
         \"point3 P\" [ 0 0 0  1 0 0  1 1 0  0 1 0 ]\n\"normal N\" [ 1 1 0  0 0 1  0 0 1  0 0 1 ]\n\
         \"point2 uv\" [ 0 0  1 0  1 1  0 1 ]",
    );
    let m = &s.shapes.meshes[0];
    assert_eq!(m.indices, vec![0, 1, 2, 2, 3, 0]);
    assert_eq!(m.triangle_count(), 2);
    assert_verts(
        &s,
        0,
        &[
            [0.0, 0.0, 1.0],
            [2.0, 0.0, 1.0],
            [2.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ],
    );
    assert_eq!(m.n.len(), 4);
    // Normals by the inverse transpose, kept unnormalised as pbrt-v4 (the interpolated
    // normal is normalised): (1,1,0) under Scale 2 1 1 -> (0.5,1,0).
    assert_vec(m.n[0], Vec3::new(0.5, 1.0, 0.0));
    assert_vec(m.n[1], Vec3::Z);
    assert_eq!(
        m.uv,
        vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0)
        ]
    );
    assert!(!m.flip_normals);
    assert_eq!(s.mesh_info.len(), 1);
}

#[test]
fn shape_trianglemesh_with_three_vertices_needs_no_indices() {
    let s = world(TRI);
    assert_eq!(s.shapes.meshes[0].indices, vec![0, 1, 2]);
}

#[test]
fn shape_trianglemesh_geometric_normal_faces_counterclockwise_side() {
    let s = world(TRI);
    let n = s.shapes.meshes[0].surface(0, 0.25, 0.25).n;
    assert_vec(n, Vec3::Z);
}

#[test]
fn directive_shape_sphere_radius_and_placement() {
    let s = world("Translate 1 2 3\nShape \"sphere\" \"float radius\" 2\nShape \"sphere\"");
    assert_eq!(s.shapes.analytic.len(), 2);
    assert_eq!(s.analytic_info.len(), 2);
    let sp = s.shapes.analytic[0].as_sphere().unwrap();
    assert_eq!(sp.radius, 2.0);
    assert_vec(
        sp.world_from_object.point(Vec3::ZERO),
        Vec3::new(1.0, 2.0, 3.0),
    );
    assert!(approx(sp.area(), 16.0 * std::f32::consts::PI, 1e-5));
    assert_eq!(
        s.shapes.analytic[1].as_sphere().unwrap().radius,
        1.0,
        "default radius"
    );
    // The sphere is where the scene's ray queries find it.
    let hit = s
        .intersect(
            &prism::geometry::Ray::new(Vec3::new(1.0, 2.0, -10.0), Vec3::Z),
            f32::INFINITY,
        )
        .expect("hits the sphere");
    assert!(approx(hit.t, 11.0, 1e-4), "t = {}", hit.t);
    assert_vec(hit.hit.n, Vec3::NEG_Z);
}

#[test]
fn directive_reverse_orientation_flips_mesh_and_sphere_normals() {
    let s = world(&format!(
        "ReverseOrientation\n{TRI}\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0 ] \"normal N\" [ 0 0 1  0 0 1  0 0 1 ]\nShape \"sphere\""
    ));
    let m = &s.shapes.meshes[0];
    assert!(m.flip_normals);
    assert_vec(m.surface(0, 0.25, 0.25).n, Vec3::NEG_Z);
    let m = &s.shapes.meshes[1];
    assert_vec(m.n[0], Vec3::NEG_Z);
    let h = m.surface(0, 0.25, 0.25);
    assert_vec(h.ns, Vec3::NEG_Z);
    assert_vec(h.n, Vec3::NEG_Z);
    let sp = s.shapes.analytic[0].as_sphere().unwrap();
    assert!(sp.flip_normals);
    assert_vec(sp.surface(Vec3::X).n, Vec3::NEG_X);
    // Twice is the identity.
    let s = world(&format!("ReverseOrientation\nReverseOrientation\n{TRI}"));
    assert!(!s.shapes.meshes[0].flip_normals);
}

#[test]
fn mirroring_transform_keeps_the_object_space_normal_side() {
    // Scale -1 1 1 swaps handedness; the world normal is the transformed object normal (+z).
    let s = world(&format!("Scale -1 1 1\n{TRI}"));
    assert_vec(s.shapes.meshes[0].surface(0, 0.25, 0.25).n, Vec3::Z);
    let s = world(&format!("Scale -1 1 1\nReverseOrientation\n{TRI}"));
    assert_vec(s.shapes.meshes[0].surface(0, 0.25, 0.25).n, Vec3::NEG_Z);
}

// ---------------------------------------------------------------------------------------
// Parameter types
// ---------------------------------------------------------------------------------------

#[test]
fn param_types_integer_float_point3_normal_string_bool() {
    // integer, float (written as an integer), point3 alias "point", normal alias, string, bool.
    let s = scene(
        "Film \"rgb\" \"integer xresolution\" [ 24 ] \"integer yresolution\" 12 \"string filename\" [ \"x.exr\" ]\n\
         Camera \"perspective\" \"float fov\" 45\nIntegrator \"path\" \"bool regularize\" \"true\"\nWorldBegin\n\
         Shape \"trianglemesh\" \"point P\" [ 0 0 0 1 0 0 0 1 0 ] \"normal3 N\" [ 0 0 1 0 0 1 0 0 1 ]\n\
         LightSource \"point\" \"point from\" [ 1 2 3 ]",
    );
    assert_eq!(s.settings.resolution, (24, 12));
    assert_eq!(s.settings.filename, PathBuf::from("x.exr"));
    assert!(s.settings.regularize, "a quoted \"true\" is a bool");
    assert_eq!(s.shapes.meshes[0].n.len(), 3);
    assert_vec(point_light(&s, 0).p, Vec3::new(1.0, 2.0, 3.0));
}

#[test]
fn param_types_rgb_color_alias() {
    let s = world(&format!(
        "Material \"diffuse\" \"color reflectance\" [ 0.5 0.5 0.5 ]\n{TRI}"
    ));
    assert!(matches!(
        material_of_mesh(&s, 0),
        Material::Diffuse {
            reflectance: SpectrumTexture::Constant(Spectrum::RgbAlbedo(_))
        }
    ));
}

#[test]
fn param_types_spectrum_pairs_for_a_reflectance() {
    let s = world(&format!(
        "Material \"diffuse\" \"spectrum reflectance\" [ 400 0.2  700 0.8 ]\n{TRI}"
    ));
    let Material::Diffuse {
        reflectance: SpectrumTexture::Constant(reflectance),
    } = material_of_mesh(&s, 0)
    else {
        panic!("diffuse expected")
    };
    assert!(
        approx(reflectance.eval(550.0), 0.5, 1e-4),
        "{}",
        reflectance.eval(550.0)
    );
    assert!(approx(reflectance.eval(400.0), 0.2, 1e-4));
}

#[test]
fn param_types_spectrum_named_and_from_a_file() {
    let dir = TempDir::new("spd");
    dir.write("refl.spd", "# wavelength value\n400 0.1\n700 0.9\n");
    let src =
        format!("WorldBegin\nMaterial \"diffuse\" \"spectrum reflectance\" \"refl.spd\"\n{TRI}\n");
    let s = load_str(&src, FILE, &dir.0, LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    let Material::Diffuse {
        reflectance: SpectrumTexture::Constant(reflectance),
    } = material_of_mesh(&s, 0)
    else {
        panic!("diffuse expected")
    };
    assert!(
        approx(reflectance.eval(550.0), 0.5, 1e-4),
        "{}",
        reflectance.eval(550.0)
    );
    // A name neither registered nor a file.
    let src = format!(
        "WorldBegin\nMaterial \"diffuse\" \"spectrum reflectance\" \"nosuch.spd\"\n{TRI}\n"
    );
    let e = load_str(&src, FILE, &dir.0, LoadOptions::default())
        .err()
        .expect("unknown spectrum name")
        .to_string();
    assert!(
        e.starts_with(&format!("{}: ", loc_of(&src, "\"spectrum reflectance\"")))
            && e.contains("nosuch.spd"),
        "{e}"
    );
}

#[test]
fn param_types_blackbody_for_a_light() {
    let s = world(&format!(
        "AreaLightSource \"diffuse\" \"blackbody L\" 6500\n{TRI}"
    ));
    let al = area_light(&s, 0);
    assert!(matches!(al.l, Spectrum::Dense(..)));
    assert!(
        al.l.max_value() <= 1.0 + 1e-3,
        "normalised to 1 at the peak"
    );
    assert!(al.l.eval(450.0) > 0.9, "6500 K peaks near 446 nm");
}

// ---------------------------------------------------------------------------------------
// The demo scene and Include
// ---------------------------------------------------------------------------------------

#[test]
fn demo_scene_loads_without_warnings() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/demo.pbrt"
    ));
    let loaded =
        load_file(path, LoadOptions::default()).unwrap_or_else(|e| panic!("demo scene: {e}"));
    let msgs: Vec<String> = loaded.warnings.iter().map(|w| w.to_string()).collect();
    assert!(msgs.is_empty(), "warnings: {msgs:?}");
    let s = loaded.scene;
    assert!(!s.lights.is_empty() && !s.shapes.meshes.is_empty());
    assert_eq!(s.settings.resolution, (512, 512));
}

#[test]
fn directive_include_reads_relative_files_and_reports_their_locations() {
    let dir = TempDir::new("include");
    std::fs::create_dir_all(dir.0.join("sub")).unwrap();
    dir.write("sub/geom.pbrt", &format!("Translate 0 0 1\n{TRI}\n"));
    let main = dir.write(
        "main.pbrt",
        "WorldBegin\nAttributeBegin\nInclude \"sub/geom.pbrt\"\nAttributeEnd\n",
    );
    let s = load_file(&main, LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    assert_verts(&s, 0, &[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]);
    // An error inside the included file is located in it.
    dir.write("sub/bad.pbrt", "\n  Bogus\n");
    let main = dir.write("main2.pbrt", "WorldBegin\nInclude \"sub/bad.pbrt\"\n");
    let e = load_file(&main, LoadOptions::default())
        .err()
        .expect("bad include")
        .to_string();
    let want = format!("{}:2:3: ", dir.0.join("sub/bad.pbrt").display());
    assert!(
        e.starts_with(&want) && e.contains("Bogus"),
        "want prefix {want:?}, got {e:?}"
    );
}

// ---------------------------------------------------------------------------------------
// Bad input: one test per error kind
// ---------------------------------------------------------------------------------------

#[test]
fn error_unknown_directive() {
    let src = "WorldBegin\n  Shpae \"sphere\"\n";
    assert_error_at(src, "Shpae", &["unknown directive", "Shpae"]);
    // Lenient: a warning, the rest loads.
    let l = try_load(
        &format!("{src}Shape \"sphere\"\n"),
        LoadOptions {
            lenient: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(l.scene.shapes.analytic.len(), 1);
    assert!(
        l.warnings
            .iter()
            .any(|w| w.to_string().starts_with("t.pbrt:2:3: ") && w.message.contains("Shpae")),
        "{:?}",
        l.warnings
    );
}

#[test]
fn error_unknown_parameter_and_lenient_warning() {
    let src = "Camera \"perspective\" \"float fvo\" 45\nWorldBegin\n";
    assert_error_at(src, "\"float fvo\"", &["unknown parameter", "fvo"]);
    let l = try_load(
        src,
        LoadOptions {
            lenient: true,
            ..Default::default()
        },
    )
    .expect("lenient loads");
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    assert!(
        l.warnings[0].to_string().starts_with("t.pbrt:1:22: ")
            && l.warnings[0].message.contains("fvo"),
        "{}",
        l.warnings[0]
    );
    // On a shape, too.
    let src = format!("WorldBegin\n{TRI} \"float radius\" 1\n");
    assert_error_at(
        &src,
        "\"float radius\"",
        &["unknown parameter", "radius", "trianglemesh"],
    );
    let l = try_load(
        &src,
        LoadOptions {
            lenient: true,
            ..Default::default()
        },
    )
    .expect("lenient loads");
    assert_eq!(l.scene.shapes.meshes.len(), 1);
    assert!(l.warnings.iter().any(|w| w.message.contains("radius")));
}

#[test]
fn error_wrong_parameter_type() {
    let src = "Camera \"perspective\" \"string fov\" \"wide\"\nWorldBegin\n";
    assert_error_at(src, "\"string fov\"", &["fov", "string", "float"]);
    // A value that does not fit the declared type.
    let src = "Film \"rgb\"\n  \"integer xresolution\" 2.5\nWorldBegin\n";
    assert_error_at(src, "2.5", &["xresolution", "2.5", "integer"]);
    let src = "WorldBegin\nShape \"sphere\" \"float radius\" \"big\"\n";
    assert_error_at(src, "\"big\"", &["radius", "float"]);
}

#[test]
fn error_unknown_shape_type() {
    let src = "WorldBegin\nShape \"teapot\"\n";
    assert_error_at(src, "Shape", &["teapot"]);
    let l = try_load(
        src,
        LoadOptions {
            lenient: true,
            ..Default::default()
        },
    )
    .expect("lenient: an unknown shape is skipped");
    assert!(l.warnings.iter().any(|w| w.message.contains("teapot")));
}

#[test]
fn error_unknown_material_type() {
    let src = "WorldBegin\n\n   Material \"velvet\"\n";
    assert_error_at(src, "Material", &["velvet"]);
    let src = "WorldBegin\nMakeNamedMaterial \"m\" \"string type\" \"velvet\"\n";
    assert_error_at(src, "MakeNamedMaterial", &["velvet"]);
}

#[test]
fn error_unknown_light_type() {
    let src = "WorldBegin\nLightSource \"laser\"\n";
    assert_error_at(src, "LightSource", &["laser"]);
}

#[test]
fn error_unknown_area_light_type() {
    let src = format!("WorldBegin\nAreaLightSource \"glow\"\n{TRI}\n");
    assert_error_at(&src, "AreaLightSource", &["glow"]);
}

#[test]
fn error_unknown_camera_type() {
    let src = "\nCamera \"fisheye\"\nWorldBegin\n";
    assert_error_at(src, "Camera", &["fisheye"]);
}

#[test]
fn error_unknown_film_type() {
    let src = "Film \"polaroid\"\nWorldBegin\n";
    assert_error_at(src, "Film", &["polaroid"]);
}

#[test]
fn error_unknown_sampler_type() {
    let src = "Sampler \"dice\"\nWorldBegin\n";
    assert_error_at(src, "Sampler", &["dice"]);
}

#[test]
fn error_unknown_pixel_filter_type() {
    let src = "PixelFilter \"blur\"\nWorldBegin\n";
    assert_error_at(src, "PixelFilter", &["blur"]);
}

#[test]
fn error_unknown_integrator_type() {
    let src = "Integrator \"whitted\"\nWorldBegin\n";
    assert_error_at(src, "Integrator", &["whitted"]);
}

#[test]
fn error_undefined_named_material() {
    let src = "WorldBegin\nNamedMaterial \"nope\"\n";
    assert_error_at(src, "NamedMaterial", &["nope", "not defined"]);
}

#[test]
fn error_named_material_redefined() {
    let src = "WorldBegin\nMakeNamedMaterial \"m\" \"string type\" \"diffuse\"\nMakeNamedMaterial \"m\" \"string type\" \"conductor\"\n";
    let e = load_err(src);
    assert!(e.starts_with("t.pbrt:3:1: ") && e.contains("\"m\""), "{e}");
}

#[test]
fn error_attribute_end_without_attribute_begin() {
    let src = "WorldBegin\nAttributeBegin\nAttributeEnd\nAttributeEnd\n";
    let e = load_err(src);
    assert!(
        e.starts_with("t.pbrt:4:1: ") && e.contains("AttributeEnd"),
        "{e}"
    );
}

#[test]
fn error_unclosed_attribute_begin() {
    let src = "WorldBegin\nAttributeBegin\n  AttributeBegin\n  AttributeEnd\n";
    assert_error_at(src, "AttributeBegin", &["AttributeBegin", "AttributeEnd"]);
}

#[test]
fn error_mismatched_transform_end_and_attribute_end() {
    let src = "WorldBegin\nAttributeBegin\nTransformEnd\n";
    let e = load_err(src);
    assert!(
        e.starts_with("t.pbrt:3:1: ") && e.contains("TransformEnd") && e.contains("t.pbrt:2:1"),
        "{e}"
    );
    let src = "WorldBegin\nTransformBegin\nAttributeEnd\n";
    let e = load_err(src);
    assert!(
        e.starts_with("t.pbrt:3:1: ") && e.contains("AttributeEnd"),
        "{e}"
    );
}

#[test]
fn error_material_before_world_begin() {
    let src = "Film \"rgb\"\nMaterial \"diffuse\"\nWorldBegin\n";
    assert_error_at(src, "Material", &["Material", "WorldBegin"]);
    let src = format!("{TRI}\nWorldBegin\n");
    assert_error_at(&src, "Shape", &["Shape", "WorldBegin"]);
}

#[test]
fn error_camera_after_world_begin() {
    let src = "WorldBegin\nCamera \"perspective\"\n";
    assert_error_at(src, "Camera", &["Camera", "WorldBegin"]);
    let src = "WorldBegin\nWorldBegin\n";
    let e = load_err(src);
    assert!(
        e.starts_with("t.pbrt:2:1: ") && e.contains("WorldBegin"),
        "{e}"
    );
}

#[test]
fn error_rgb_reflectance_above_one() {
    let src =
        format!("WorldBegin\nMaterial \"diffuse\" \"rgb reflectance\" [ 1.5 0.2 0.2 ]\n{TRI}\n");
    assert_error_at(&src, "\"rgb reflectance\"", &["reflectance", "1.5"]);
    let src = "WorldBegin\nMaterial \"diffuse\" \"rgb reflectance\" [ 0.5 -0.1 0.2 ]\n";
    assert_error_at(src, "\"rgb reflectance\"", &["-0.1", "negative"]);
}

#[test]
fn error_index_out_of_range() {
    let src = "WorldBegin\nShape \"trianglemesh\" \"integer indices\" [ 0 1 3 ] \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ]\n";
    assert_error_at(src, "\"integer indices\"", &["3", "out of range"]);
    let src = "WorldBegin\nShape \"trianglemesh\" \"integer indices\" [ 0 -1 2 ] \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ]\n";
    assert_error_at(src, "\"integer indices\"", &["-1", "out of range"]);
}

#[test]
fn error_indices_not_a_multiple_of_three() {
    let src = "WorldBegin\nShape \"trianglemesh\" \"integer indices\" [ 0 1 2 0 ] \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ]\n";
    assert_error_at(src, "\"integer indices\"", &["4", "multiple of 3"]);
    // More than 3 vertices and no indices.
    let src = "WorldBegin\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 0 1 1 0 ]\n";
    assert_error_at(src, "Shape", &["indices"]);
}

#[test]
fn error_missing_p() {
    let src = "WorldBegin\n Shape \"trianglemesh\" \"integer indices\" [ 0 1 2 ]\n";
    assert_error_at(src, "Shape", &["trianglemesh", "P"]);
}

#[test]
fn error_normals_and_uvs_count_mismatch() {
    let src = "WorldBegin\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ] \"normal N\" [ 0 0 1 ]\n";
    assert_error_at(src, "\"normal N\"", &["1 normals", "3 vertices"]);
    let src = "WorldBegin\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ] \"point2 uv\" [ 0 0 1 1 ]\n";
    assert_error_at(src, "\"point2 uv\"", &["2 uvs", "3 vertices"]);
}

#[test]
fn error_singular_transform() {
    let src = "WorldBegin\nTranslate 1 0 0\nScale 0 0 0\n";
    assert_error_at(src, "Scale", &["Scale", "singular"]);
    let src = "WorldBegin\nTransform [ 0 0 0 0  0 0 0 0  0 0 0 0  0 0 0 0 ]\n";
    assert_error_at(src, "Transform", &["singular"]);
    let src = "WorldBegin\nConcatTransform [ 1 0 0 0  1 0 0 0  0 0 1 0  0 0 0 1 ]\n";
    assert_error_at(src, "ConcatTransform", &["singular"]);
    let src = "WorldBegin\nRotate 30 0 0 0\n";
    assert_error_at(src, "Rotate", &["axis"]);
}

#[test]
fn error_lookat_degenerate() {
    let src = "LookAt 1 2 3  1 2 3  0 1 0\nCamera \"perspective\"\nWorldBegin\n";
    assert_error_at(src, "LookAt", &["LookAt"]);
    let src = "\nLookAt 0 0 0  0 5 0  0 1 0\n";
    assert_error_at(src, "LookAt", &["LookAt", "parallel"]);
}

#[test]
fn error_unknown_coordinate_system() {
    let src = "WorldBegin\nCoordSysTransform \"nowhere\"\n";
    assert_error_at(src, "CoordSysTransform", &["nowhere"]);
}

#[test]
fn error_unsupported_features_say_not_supported() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "WorldBegin\nTexture \"t\" \"spectrum\" \"ptex\"\n",
            "Texture",
            "ptex",
        ),
        ("WorldBegin\nShape \"cone\"\n", "Shape", "cone"),
        (
            "WorldBegin\nLightSource \"goniometric\"\n",
            "LightSource",
            "goniometric",
        ),
        (
            "WorldBegin\nShape \"bilinearmesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0  1 1 0 ] \"string emissionfilename\" \"e.exr\"\n",
            "\"string emissionfilename\"",
            "image-textured emission",
        ),
        (
            "WorldBegin\nMaterial \"coateddiffuse\" \"spectrum eta\" [ 400 1.5  700 1.4 ]\n",
            "\"spectrum eta\"",
            "dispersion",
        ),
        (
            "ColorSpace \"aces2065-1\"\nWorldBegin\n",
            "ColorSpace",
            "aces2065-1",
        ),
    ];
    for (src, at, what) in cases {
        let e = assert_error_at(src, at, &[what, "not supported"]);
        // Not supported is an error even when lenient.
        let l = try_load(
            src,
            LoadOptions {
                lenient: true,
                ..Default::default()
            },
        );
        assert_eq!(
            l.err().as_deref(),
            Some(e.as_str()),
            "lenient must not hide {what}"
        );
    }
}

#[test]
fn error_missing_include_file() {
    let dir = TempDir::new("missing-include");
    let main = dir.write("main.pbrt", "WorldBegin\n  Include \"missing.pbrt\"\n");
    let e = load_file(&main, LoadOptions::default())
        .err()
        .expect("missing include")
        .to_string();
    let want = format!("{}:2:3: ", main.display());
    assert!(e.starts_with(&want), "want prefix {want:?}, got {e:?}");
    assert!(e.contains("missing.pbrt"), "{e}");
    // Via load_str: relative to base_dir.
    let e = load_str(
        "WorldBegin\nInclude \"missing.pbrt\"\n",
        FILE,
        &dir.0,
        LoadOptions::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.starts_with("t.pbrt:2:1: ") && e.contains("missing.pbrt"),
        "{e}"
    );
}

#[test]
fn error_missing_scene_file() {
    let dir = TempDir::new("missing-file");
    let e = load_file(&dir.0.join("nothere.pbrt"), LoadOptions::default())
        .err()
        .expect("missing file")
        .to_string();
    assert!(e.contains("nothere.pbrt"), "{e}");
}

#[test]
fn error_syntax_unterminated_string() {
    // At the end of the input.
    let src = "WorldBegin\nShape \"sphere\" \"float radius";
    assert_error_at(
        src,
        "\"float radius",
        &["unterminated string", "missing closing"],
    );
    // At the end of the line (pbrt strings cannot span lines).
    let src = "WorldBegin\nShape \"sphere\" \"float radius\n 2\n";
    let e = load_err(src);
    assert!(
        e.starts_with("t.pbrt:2:") && e.contains("quoted string") && e.contains("missing closing"),
        "{e}"
    );
}

#[test]
fn error_syntax_missing_numbers() {
    let src = "WorldBegin\nTranslate 1 2 Shape \"sphere\"\n";
    assert_error_at(src, "Shape", &["Translate", "number"]);
}

#[test]
fn error_unknown_option() {
    let src = "Option \"bool fancy\" true\nWorldBegin\n";
    assert_error_at(src, "Option", &["fancy"]);
    let l = try_load(
        src,
        LoadOptions {
            lenient: true,
            ..Default::default()
        },
    )
    .expect("lenient");
    assert!(l.warnings.iter().any(|w| w.message.contains("fancy")));
}

// ---------------------------------------------------------------------------------------
// Known library bugs (ignored until fixed)
// ---------------------------------------------------------------------------------------

#[test]

fn single_pair_spectrum_loads_or_errors_without_panicking() {
    for src in [
        "WorldBegin\nMaterial \"diffuse\" \"spectrum reflectance\" [ 500 0.5 ]\nShape \"sphere\"\n",
        "WorldBegin\nAreaLightSource \"diffuse\" \"spectrum L\" [ 500 1 ]\nShape \"sphere\"\n",
    ] {
        let r = std::panic::catch_unwind(|| try_load(src, LoadOptions::default()).map(|_| ()));
        match r {
            Err(_) => panic!("loading panicked:\n{src}"),
            Ok(Ok(())) => {}
            Ok(Err(e)) => assert!(e.starts_with("t.pbrt:2:") && e.contains("spectrum"), "{e}"),
        }
    }
}

#[test]

fn zero_luminance_emission_is_rejected_not_infinite() {
    for (src, needle) in [
        ("WorldBegin\nAreaLightSource \"diffuse\" \"spectrum L\" [ 200 1  300 1 ]\nShape \"sphere\"\n", "AreaLightSource"),
        ("WorldBegin\nLightSource \"point\" \"spectrum I\" [ 900 1  1000 1 ]\n", "LightSource"),
        ("WorldBegin\nLightSource \"spot\" \"spectrum I\" [ 900 1  1000 1 ]\n", "LightSource"),
        ("WorldBegin\nLightSource \"distant\" \"spectrum L\" [ 900 1  1000 1 ]\n", "LightSource"),
        ("WorldBegin\nLightSource \"infinite\" \"spectrum L\" [ 900 1  1000 1 ]\n", "LightSource"),
        ("WorldBegin\nAreaLightSource \"diffuse\" \"spectrum L\" [ 400 0  700 0 ]\nShape \"sphere\"\n", "AreaLightSource"),
    ] {
        match try_load(src, LoadOptions::default()) {
            Ok(l) => {
                for light in &l.scene.lights {
                    let scale = match light {
                        Light::DiffuseArea(a) => a.scale,
                        Light::Point(p) => p.scale,
                        Light::Spot(l) => l.scale,
                        Light::Distant(l) => l.scale,
                        Light::UniformInfinite(l) => l.scale,
                        Light::ImageInfinite(l) => l.scale,
                        Light::MovingArea(l) => l.scale,
                        Light::Moving(_) => 1.0,
                        Light::Volume(v) => v.power,
                    };
                    assert!(scale.is_finite(), "light scale {scale} for:\n{src}");
                }
            }
            Err(e) => assert!(e.starts_with(&format!("{}: ", loc_of(src, needle))) || e.starts_with("t.pbrt:2:"), "{e}"),
        }
    }
}

#[test]

fn film_resolution_whose_pixel_count_overflows_is_rejected() {
    let src =
        "Film \"rgb\" \"integer xresolution\" 65536 \"integer yresolution\" 65537\nWorldBegin\n";
    let e = try_load(src, LoadOptions::default())
        .err()
        .expect("a 4.3 gigapixel film should be rejected at load");
    assert!(
        e.starts_with("t.pbrt:1:1: ") && e.contains("resolution"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------
// pbrt-v4 behaviours added after review
// ---------------------------------------------------------------------------------------

#[test]
fn point_light_power_sets_the_emitted_power() {
    // pbrt-v4: scale *= power / (4 pi) after the photometric normalisation.
    let plain = world("LightSource \"point\" \"blackbody I\" 3000");
    let powered = world("LightSource \"point\" \"blackbody I\" 3000 \"float power\" 100");
    let ratio = point_light(&powered, 0).scale / point_light(&plain, 0).scale;
    assert!(
        (ratio - 100.0 / (4.0 * std::f32::consts::PI)).abs() < 1e-4,
        "{ratio}"
    );
}

#[test]
fn area_light_power_is_per_shape_by_area_and_sides() {
    // A unit quad as two triangles of area 1/2 each: pbrt-v4 scales each shape to emit
    // `power` through pi * sides * area.
    let body = |extra: &str| {
        format!("AttributeBegin\nAreaLightSource \"diffuse\" \"rgb L\" [1 1 1] {extra}\n{QUAD}\nAttributeEnd")
    };
    let plain = world(&body(""));
    let one = world(&body("\"float power\" 10"));
    let two = world(&body("\"float power\" 10 \"bool twosided\" true"));
    let pi = std::f32::consts::PI;
    let r1 = area_light(&one, 0).scale / area_light(&plain, 0).scale;
    let r2 = area_light(&two, 1).scale / area_light(&plain, 1).scale;
    assert!((r1 - 10.0 / (pi * 0.5)).abs() < 1e-3 * r1, "{r1}");
    assert!((r2 - 10.0 / (pi * 2.0 * 0.5)).abs() < 1e-3 * r2, "{r2}");
}

#[test]
fn volpath_without_media_renders_as_path() {
    let l = load("Integrator \"volpath\" \"integer maxdepth\" 7\nWorldBegin\n");
    assert_eq!(l.scene.settings.max_depth, 7);
    assert!(l.warnings.iter().any(|w| w.to_string().contains("volpath")));
}

#[test]
fn independent_sampler_defaults_to_four_samples() {
    let s = scene("Sampler \"independent\"\nWorldBegin\n");
    assert_eq!(s.settings.spp, 4);
}

#[test]
fn reversed_shutter_is_swapped_and_an_instant_shutter_keeps_unit_exposure() {
    let l = load(
        "Camera \"perspective\" \"float shutteropen\" 1 \"float shutterclose\" 0\nWorldBegin\n",
    );
    assert_eq!(
        (l.scene.camera.shutter_open, l.scene.camera.shutter_close),
        (0.0, 1.0)
    );
    assert!(l.warnings.iter().any(|w| w.to_string().contains("swapped")));
    // pbrt-v4 would scale the image by the zero exposure time; prism renders the
    // instant with the default exposure.
    let l = load(
        "Camera \"perspective\" \"float shutteropen\" 0.5 \"float shutterclose\" 0.5\nWorldBegin\n",
    );
    assert_eq!(
        (l.scene.camera.shutter_open, l.scene.camera.shutter_close),
        (0.5, 0.5)
    );
    assert_eq!(l.scene.settings.exposure, 1.0);
    assert!(l.warnings.iter().any(|w| w.to_string().contains("instant")));
}

#[test]
fn material_none_is_a_pass_through_interface() {
    let s = world(&format!("Material \"none\"\n{TRI}"));
    assert_eq!(
        s.materials[s.mesh_info[0].material as usize],
        Material::Interface
    );
    assert_error_at(
        "WorldBegin\nMakeNamedMaterial \"m\"\n",
        "MakeNamedMaterial",
        &["\"m\"", "type"],
    );
}
