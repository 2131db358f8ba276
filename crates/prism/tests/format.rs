//! The pbrt-v4 format beyond the foundation: cameras, crop windows, Attribute, media
//! declarations, object instancing. Each directive is checked on the built `Scene`, and
//! each kind of bad input by its located error.

use crate::common::*;
use glam::{Vec2, Vec3};
use prism::camera::{CameraSample, Projection};
use prism::medium::{MediumId, MediumInterface};
use prism::scene::IntegratorKind;

fn ray_at(s: &prism::scene::Scene, x: f32, y: f32) -> prism::geometry::Ray {
    s.camera.generate_ray(&CameraSample {
        p_film: Vec2::new(x, y),
        p_lens: Vec2::splat(0.5),
        time: 0.0,
    })
}

#[test]
fn orthographic_camera_casts_parallel_rays_over_the_screen_window() {
    let s = scene(
        "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"orthographic\" \"float screenwindow\" [-2 2 -1 1]\n\
         Film \"rgb\" \"integer xresolution\" 40 \"integer yresolution\" 20\nWorldBegin\n",
    );
    assert_eq!(s.camera.projection, Projection::Orthographic);
    // The top-left corner is at screen (-2, 1); camera +x is world -x here.
    let r = ray_at(&s, 0.0, 0.0);
    assert!((r.o - Vec3::new(2.0, 1.0, 5.0)).length() < 1e-5, "{}", r.o);
    assert!((r.d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
    let r = ray_at(&s, 40.0, 20.0);
    assert!(
        (r.o - Vec3::new(-2.0, -1.0, 5.0)).length() < 1e-5,
        "{}",
        r.o
    );
    assert!((r.d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
}

#[test]
fn orthographic_default_window_and_thin_lens_focus() {
    let s = scene(
        "Camera \"orthographic\" \"float lensradius\" 0.2 \"float focaldistance\" 3\n\
         Film \"rgb\" \"integer xresolution\" 20 \"integer yresolution\" 10\nWorldBegin\n",
    );
    // pbrt's default screen window: [-aspect, aspect] x [-1, 1].
    let mut hits = Vec::new();
    for lens in [
        Vec2::new(0.1, 0.9),
        Vec2::new(0.8, 0.3),
        Vec2::new(0.5, 0.5),
    ] {
        let r = s.camera.generate_ray(&CameraSample {
            p_film: Vec2::new(5.0, 2.5),
            p_lens: lens,
            time: 0.0,
        });
        hits.push(r.at((3.0 - r.o.z) / r.d.z));
    }
    for h in &hits {
        assert!((*h - Vec3::new(-1.0, 0.5, 3.0)).length() < 1e-5, "{h}");
    }
}

#[test]
fn orthographic_rejects_fov_and_unknown_cameras_are_located() {
    assert_error_at(
        "Camera \"orthographic\" \"float fov\" 30\nWorldBegin\n",
        "\"float fov\"",
        &["fov"],
    );
    assert_error_at(
        "\nCamera \"pinhole\"\nWorldBegin\n",
        "Camera",
        &["pinhole", "orthographic"],
    );
}

#[test]
fn pixel_bounds_errors_and_clamping() {
    let film = |p: &str| {
        format!(
            "Film \"rgb\" \"integer xresolution\" 10 \"integer yresolution\" 10 {p}\nWorldBegin\n"
        )
    };
    assert_error_at(
        &film("\"float cropwindow\" [ 0 0.5 0 ]"),
        "\"float cropwindow\"",
        &["4 values"],
    );
    assert_error_at(
        &film("\"integer pixelbounds\" [ 0 5 0 ]"),
        "\"integer pixelbounds\"",
        &["4 values"],
    );
    assert_error_at(
        &film("\"float cropwindow\" [ 0.5 0.5 0 1 ]"),
        "\"float cropwindow\"",
        &["no pixels"],
    );
    // Beyond the image: clamped, with a warning.
    let l = load(&film("\"integer pixelbounds\" [ -2 5 3 20 ]"));
    assert_eq!(l.scene.settings.pixel_bounds, [0, 3, 5, 10]);
    assert_eq!(l.scene.settings.image_size(), (5, 7));
    assert!(l.warnings.iter().any(|w| w.to_string().contains("clamped")));
    // No crop: the whole image.
    assert_eq!(scene(&film("")).settings.pixel_bounds, [0, 0, 10, 10]);
}

#[test]
fn attribute_sets_defaults_that_the_directive_overrides() {
    let s = world(
        "AttributeBegin\nAttribute \"shape\" \"float radius\" 2\nShape \"sphere\"\n\
         Shape \"sphere\" \"float radius\" 3\nAttributeEnd\nShape \"sphere\"\n",
    );
    let r: Vec<f32> = s
        .shapes
        .analytic
        .iter()
        .map(|sp| sp.bounds().max.x)
        .collect();
    assert_eq!(
        r,
        vec![2.0, 3.0, 1.0],
        "attribute, own parameter, after AttributeEnd"
    );
    // Attributes do not count as unknown parameters of entities that ignore them, and a
    // later Attribute replaces an earlier one.
    let s = world(
        "Attribute \"shape\" \"float radius\" 2\nAttribute \"shape\" \"float radius\" 0.5\n{QUAD}\nShape \"sphere\"\n"
            .replace("{QUAD}", QUAD)
            .as_str(),
    );
    assert_eq!(s.shapes.analytic[0].bounds().max.x, 0.5);
    // Material and light attributes.
    let s = world(
        "Attribute \"material\" \"rgb reflectance\" [ 0.2 0.2 0.2 ]\nMaterial \"diffuse\"\n\
         Attribute \"light\" \"float scale\" 4\nLightSource \"point\" \"rgb I\" [ 1 1 1 ]\n",
    );
    let plain = world("Material \"diffuse\" \"rgb reflectance\" [ 0.2 0.2 0.2 ]\nLightSource \"point\" \"rgb I\" [ 1 1 1 ] \"float scale\" 4\n");
    assert_eq!(s.materials.last(), plain.materials.last());
    assert_eq!(format!("{:?}", s.lights), format!("{:?}", plain.lights));
}

#[test]
fn attribute_errors_are_located() {
    assert_error_at(
        "WorldBegin\nAttribute \"camera\" \"float fov\" 3\n",
        "Attribute",
        &["camera", "shape"],
    );
    // A bad attribute value is reported where it was written, when it is used.
    assert_error_at(
        "WorldBegin\nAttribute \"shape\" \"string radius\" \"big\"\nShape \"sphere\"\n",
        "\"string radius\"",
        &["radius"],
    );
}

#[test]
fn media_are_resolved_to_ids_and_bad_grids_are_errors() {
    // Declared but unused media, and an explicit vacuum interface, render as before.
    let s = world(
        "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\" \"rgb sigma_a\" [ 1 1 1 ]\n\
         MediumInterface \"\" \"\"\nShape \"sphere\"\n",
    );
    assert_eq!(s.shapes.analytic.len(), 1);
    assert_eq!(s.settings.integrator, IntegratorKind::Path);
    assert!(s.analytic_info[0].media == MediumInterface::default());
    // A shape inside a homogeneous medium gets its id; the scene renders with volpath.
    let decl = "MakeNamedMedium \"fog\" \"string type\" \"homogeneous\"\n";
    let s = world(&format!(
        "{decl}MediumInterface \"fog\" \"\"\nShape \"sphere\"\n"
    ));
    assert_eq!(s.media.len(), 1);
    assert_eq!(s.analytic_info[0].media.inside, MediumId(1));
    assert_eq!(s.analytic_info[0].media.outside, MediumId::VACUUM);
    assert_eq!(s.settings.integrator, IntegratorKind::VolPath);
    // The camera's medium is the outside one at Camera.
    let s = scene(&format!(
        "{decl}MediumInterface \"\" \"fog\"\nCamera \"perspective\"\nWorldBegin\n"
    ));
    assert_eq!(s.camera_medium, MediumId(1));
    // A grid medium without its data is an error at its declaration.
    assert_error_at(
        "WorldBegin\nMakeNamedMedium \"g\" \"string type\" \"uniformgrid\"\n",
        "MakeNamedMedium",
        &["\"g\"", "uniformgrid", "density"],
    );
    // A grid medium on a shape, a light and the camera gets its id.
    let grid = "MakeNamedMedium \"g\" \"string type\" \"uniformgrid\" \"float density\" [ 1 ]\n";
    let s = scene(&format!(
        "{grid}MediumInterface \"\" \"g\"\nCamera \"perspective\"\nWorldBegin\n\
         MediumInterface \"g\" \"\"\nShape \"sphere\"\nLightSource \"point\"\n"
    ));
    assert_eq!(s.camera_medium, MediumId(1));
    assert_eq!(s.analytic_info[0].media.inside, MediumId(1));
    assert_error_at(
        "WorldBegin\nMediumInterface \"smoke\" \"\"\nShape \"sphere\"\n",
        "Shape",
        &["smoke", "not defined"],
    );
    assert_error_at(
        "WorldBegin\nMakeNamedMedium \"m\" \"string type\" \"soup\"\n",
        "\"string type\"",
        &["soup", "homogeneous"],
    );
    assert_error_at(
        "WorldBegin\nMakeNamedMedium \"m\"\n",
        "MakeNamedMedium",
        &["type"],
    );
    let e = assert_error_at(
        &format!("WorldBegin\nMakeNamedMedium \"fog\" \"string type\" \"cloud\"\n{decl}"),
        decl,
        &["redefined"],
    );
    assert!(e.contains("first at t.pbrt:2:1"), "{e}");
}

/// A grid mesh of `n` x `n` quads (2 n^2 triangles) over [0, 1]^2 at z = 0, as pbrt text.
fn grid_mesh(n: usize) -> String {
    let mut p = String::new();
    let mut idx = String::new();
    for j in 0..=n {
        for i in 0..=n {
            p += &format!("{} {} 0 ", i as f32 / n as f32, j as f32 / n as f32);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 2, a + n + 1);
            idx += &format!("{a} {b} {c} {a} {c} {d} ");
        }
    }
    format!("Shape \"trianglemesh\" \"integer indices\" [ {idx}] \"point3 P\" [ {p}]")
}

/// The camera rays through every pixel centre: what they hit (distance, normal,
/// material) in the instanced scene equals what they hit in the same scene written out.
#[test]
fn instances_hit_like_the_geometry_they_stand_for() {
    let header = "LookAt 0.5 -2 4  0.5 0.5 0  0 0 1\nCamera \"perspective\" \"float fov\" 50\n\
                  Film \"rgb\" \"integer xresolution\" 48 \"integer yresolution\" 32\nWorldBegin\n\
                  Material \"diffuse\"\n";
    let placements = [
        "Translate 0 0 0",
        "Translate 1.2 0.3 0.1 Rotate 30 0 0 1",
        "Translate -0.8 0.9 0.4 Scale 0.5 1.5 1 Rotate 40 1 0 0",
    ];
    let body = format!(
        "AttributeBegin\nMaterial \"conductor\"\nTranslate 0.2 0 0\nShape \"sphere\" \"float radius\" 0.15\nAttributeEnd\n{}",
        grid_mesh(3)
    );
    // A mirroring instance of a mesh: its normals are those of the mesh written out
    // mirrored. (Not of a sphere: pbrt-v4 flips a mirrored sphere's normal when the
    // mirror is in its own transform, not when it is the instance's, and prism does the
    // same.)
    let mirror = "Translate 0.4 1.4 -0.3 Scale -1 1 1";
    let flat_mesh = grid_mesh(3);
    // Uses before the definition are fine (pbrt-v4 resolves them at the end).
    let mut inst = String::from(header);
    for p in &placements {
        inst += &format!("AttributeBegin\n{p}\nObjectInstance \"thing\"\nAttributeEnd\n");
    }
    inst += &format!("AttributeBegin\n{mirror}\nObjectInstance \"mesh\"\nAttributeEnd\n");
    inst += &format!(
        "ObjectBegin \"thing\"\n{body}\nObjectEnd\nObjectBegin \"mesh\"\n{flat_mesh}\nObjectEnd\n"
    );
    let mut flat = String::from(header);
    for p in &placements {
        flat += &format!("AttributeBegin\n{p}\n{body}\nAttributeEnd\n");
    }
    flat += &format!("AttributeBegin\n{mirror}\n{flat_mesh}\nAttributeEnd\n");
    let (si, sf) = (scene(&inst), scene(&flat));
    assert!(si.shapes.meshes.is_empty() && si.instances.instances.len() == 4);
    assert_eq!(si.instances.prototypes.len(), 2);
    let mut hits = 0;
    for y in 0..32 {
        for x in 0..48 {
            let r = ray_at(&sf, x as f32 + 0.5, y as f32 + 0.5);
            let (a, b) = (
                si.intersect(&r, f32::INFINITY),
                sf.intersect(&r, f32::INFINITY),
            );
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert!(
                        (a.t - b.t).abs() <= 1e-4 * b.t,
                        "pixel ({x}, {y}): t {} vs {}",
                        a.t,
                        b.t
                    );
                    assert!((a.hit.p - b.hit.p).length() < 1e-4, "({x}, {y})");
                    assert!(
                        a.hit.n.dot(b.hit.n) > 0.9999,
                        "({x}, {y}): n {} vs {}",
                        a.hit.n,
                        b.hit.n
                    );
                    assert!(a.hit.ns.dot(b.hit.ns) > 0.9999, "({x}, {y})");
                    assert_eq!(
                        si.materials[a.material as usize],
                        sf.materials[b.material as usize]
                    );
                    let o = r.at(a.t * 0.5);
                    assert_eq!(
                        si.occluded(
                            &prism::geometry::Ray {
                                o,
                                d: a.hit.p - o,
                                time: 0.0
                            },
                            0.999
                        ),
                        false
                    );
                    assert!(si.occluded(&r, f32::INFINITY) && sf.occluded(&r, f32::INFINITY));
                }
                (a, b) => panic!(
                    "pixel ({x}, {y}): instanced {:?} vs flat {:?}",
                    a.map(|h| h.t),
                    b.map(|h| h.t)
                ),
            }
        }
    }
    assert!(hits > 100, "{hits} pixels see the objects");
}

#[test]
fn instancing_errors_are_located() {
    assert_error_at(
        "WorldBegin\nObjectInstance \"ghost\"\n",
        "ObjectInstance",
        &["ghost", "not defined"],
    );
    assert_error_at(
        "WorldBegin\nObjectBegin \"a\"\nObjectBegin \"b\"\n",
        "ObjectBegin \"b\"",
        &["inside", "\"a\""],
    );
    assert_error_at(
        "WorldBegin\nObjectBegin \"a\"\nObjectInstance \"a\"\n",
        "ObjectInstance",
        &["inside"],
    );
    let e = assert_error_at(
        "WorldBegin\nObjectBegin \"a\" ObjectEnd\nObjectBegin \"a\"\n",
        "ObjectBegin \"a\"\n",
        &["redefined"],
    );
    assert!(e.contains("first at t.pbrt:2:1"), "{e}");
    assert_error_at(
        "WorldBegin\nObjectEnd\n",
        "ObjectEnd",
        &["without", "ObjectBegin"],
    );
    assert_error_at(
        "WorldBegin\nObjectBegin \"a\"\nAttributeEnd\n",
        "AttributeEnd",
        &["closes the ObjectBegin"],
    );
    assert_error_at(
        "WorldBegin\nObjectBegin \"a\"\n",
        "ObjectBegin",
        &["without a matching ObjectEnd"],
    );
    assert_error_at(
        &format!(
            "WorldBegin\nObjectBegin \"lamp\"\nAreaLightSource \"diffuse\"\n{QUAD}\nObjectEnd\n"
        ),
        "Shape",
        &["lamp", "not supported"],
    );
    assert_error_at(
        "ObjectBegin \"a\"\nWorldBegin\n",
        "ObjectBegin",
        &["after WorldBegin"],
    );
    // An empty definition is allowed and draws nothing.
    let s = world("ObjectBegin \"none\"\nObjectEnd\nObjectInstance \"none\"\n");
    assert!(s.instances.is_empty());
}

/// The instancing check: 10,000 instances of a 100k-triangle mesh hold about the
/// memory of one mesh (the geometry and its BVH once, plus a transform and a top-level
/// BVH entry per instance), and render.
#[test]
fn ten_thousand_instances_of_a_100k_triangle_mesh_cost_one_mesh() {
    let mesh = grid_mesh(224); // 100,352 triangles
    let header = "LookAt 50 -60 80  50 50 0  0 0 1\nCamera \"perspective\" \"float fov\" 60\n\
                  Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\n\
                  Sampler \"independent\" \"integer pixelsamples\" 1\nWorldBegin\n\
                  LightSource \"point\" \"point3 from\" [ 50 50 30 ] \"float power\" 1000\n";
    let one = scene(&format!("{header}{mesh}\n"));
    let mut src = format!("{header}ObjectBegin \"tile\"\n{mesh}\nObjectEnd\n");
    for j in 0..100 {
        for i in 0..100 {
            src += &format!(
                "AttributeBegin\nTranslate {i} {j} 0\nObjectInstance \"tile\"\nAttributeEnd\n"
            );
        }
    }
    let many = scene(&src);
    assert_eq!(many.instances.instances.len(), 10_000);
    let (m1, m) = (one.memory_bytes(), many.memory_bytes());
    let per_instance = (m - m1) as f64 / 10_000.0;
    println!("one mesh {m1} B, 10k instances {m} B ({per_instance:.0} B per instance)");
    // The mesh's arrays and BVH are a few MB; a copy per instance would be 10,000 times.
    assert!(m1 > 5_000_000, "{m1}");
    assert!(
        m < m1 + m1 / 10 + 10_000 * 256,
        "{m} B for 10k instances vs {m1} B for one mesh"
    );
    // Every instance is reachable: rays straight down hit the instance below them.
    for (x, y) in [(0.5, 0.5), (99.3, 0.2), (37.7, 81.1), (99.9, 99.9)] {
        let r = prism::geometry::Ray {
            o: Vec3::new(x, y, 5.0),
            d: Vec3::new(0.0, 0.0, -1.0),
            time: 0.0,
        };
        let h = many
            .intersect(&r, f32::INFINITY)
            .expect("an instance below");
        assert!((h.t - 5.0).abs() < 1e-4 && (h.hit.p - Vec3::new(x, y, 0.0)).length() < 1e-3);
    }
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let opts = prism::render::RenderOptions {
        spp: 1,
        seed: 0,
        time_limit: None,
    };
    let (film, stats) = prism::render::render(&many, &opts, &|_: u64, _: u64| {}, &cancel);
    assert_eq!(stats.samples, 256);
    assert!(
        film.pixels.iter().any(|p| p.rgb()[0] > 0.0),
        "the lit tiles show"
    );
}

#[test]
fn pbrt_types_prism_lacks_are_unsupported_not_unknown() {
    for (src, at, what) in [
        ("Film \"gbuffer\"\nWorldBegin\n", "Film", "Film \"gbuffer\""),
        (
            "Integrator \"bdpt\"\nWorldBegin\n",
            "Integrator",
            "Integrator \"bdpt\"",
        ),
    ] {
        let e = assert_error_at(src, at, &[what, "not supported"]);
        // Surveying (prism info), they are listed and the scene is read on.
        let opts = prism::scene::builder::LoadOptions {
            survey: true,
            ..Default::default()
        };
        let l = try_load(src, opts).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            l.missing.iter().map(|m| m.to_string()).collect::<Vec<_>>(),
            vec![e]
        );
    }
    assert_error_at("Film \"negative\"\nWorldBegin\n", "Film", &["unknown film"]);
    assert_error_at(
        "Integrator \"magic\"\nWorldBegin\n",
        "Integrator",
        &["unknown integrator"],
    );
}

#[test]
fn surveying_reads_past_unsupported_textures() {
    let src = "WorldBegin\nTexture \"n\" \"spectrum\" \"ptex\"\nTexture \"f\" \"float\" \"ptex\"\n\
               Material \"conductor\" \"texture reflectance\" \"n\" \"texture roughness\" \"f\"\n\
               Shape \"sphere\"\nShape \"curve\"\n";
    let opts = prism::scene::builder::LoadOptions {
        survey: true,
        ..Default::default()
    };
    let l = try_load(src, opts).unwrap_or_else(|e| panic!("{e}"));
    let missing: Vec<String> = l.missing.iter().map(|e| e.to_string()).collect();
    assert_eq!(missing.len(), 3, "{missing:?}");
    assert!(
        missing[0].starts_with("t.pbrt:2:1: ") && missing[0].contains("ptex"),
        "{missing:?}"
    );
    assert!(
        missing[1].starts_with("t.pbrt:3:1: ") && missing[1].contains("ptex"),
        "{missing:?}"
    );
    assert!(
        missing[2].starts_with("t.pbrt:6:1: ") && missing[2].contains("curve"),
        "{missing:?}"
    );
    assert_eq!(l.scene.shapes.analytic.len(), 1);
    // Rendering, the first is an error.
    assert_error_at(src, "Texture", &["ptex", "not supported"]);
}
