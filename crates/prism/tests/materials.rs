//! The pbrt-v4 materials through the scene builder: parameters and defaults of each,
//! texture-valued parameters, mix materials, and the errors.

use glam::{Vec2, Vec3};
use prism::material::{Bxdf, ConductorSpectra, Material, MaterialEvalContext};
use prism::scene::builder::{load_str, LoadOptions, Loaded};
use prism::spectrum::SampledWavelengths;
use prism::texture::{FloatTexture, SpectrumTexture};
use std::path::Path;

const TRI: &str = r#"Shape "trianglemesh" "point3 P" [ 0 0 0  1 0 0  0 1 0 ]"#;

fn try_world(body: &str) -> Result<Loaded, String> {
    load_str(
        &format!("WorldBegin\n{body}\n"),
        "t.pbrt",
        Path::new("."),
        LoadOptions::default(),
    )
    .map_err(|e| e.to_string())
}

/// The material of the only mesh after `body` (which sets it).
fn material(body: &str) -> Material {
    let l = try_world(&format!("{body}\n{TRI}")).unwrap_or_else(|e| panic!("{e}\n{body}"));
    l.scene.materials[l.scene.mesh_info[0].material as usize].clone()
}

fn err(body: &str) -> String {
    match try_world(body) {
        Ok(_) => panic!("should fail:\n{body}"),
        Err(e) => e,
    }
}

fn ctx() -> MaterialEvalContext {
    MaterialEvalContext::new(Vec3::ZERO, Vec3::Z, Vec2::new(0.3, 0.6), Vec3::Z)
}

fn lambda() -> SampledWavelengths {
    SampledWavelengths::sample_visible(0.41)
}

fn constant(t: &SpectrumTexture) -> f32 {
    t.evaluate(&ctx().tex, &lambda())[0]
}

#[test]
fn thindielectric_takes_eta_as_float_or_constant_spectrum() {
    assert_eq!(
        material("Material \"thindielectric\""),
        Material::ThinDielectric { eta: 1.5 }
    );
    assert_eq!(
        material("Material \"thindielectric\" \"float eta\" 1.33"),
        Material::ThinDielectric { eta: 1.33 }
    );
    assert_eq!(
        material("Material \"thindielectric\" \"spectrum eta\" [300 1.4 800 1.4]"),
        Material::ThinDielectric { eta: 1.4 }
    );
    // A varying one is dispersion; the coatings of the layered materials lack it.
    assert!(matches!(
        material("Material \"thindielectric\" \"spectrum eta\" [300 1.4 800 1.6]"),
        Material::DispersiveThinDielectric { .. }
    ));
    let e = err("Material \"coateddiffuse\" \"spectrum eta\" [300 1.4 800 1.6]");
    assert!(
        e.starts_with("t.pbrt:2:26: ") && e.contains("dispersion"),
        "{e}"
    );
    let Some(Bxdf::ThinDielectric(b)) =
        material("Material \"thindielectric\"").bxdf(&ctx(), &lambda())
    else {
        panic!()
    };
    assert_eq!(b.eta, 1.5);
}

#[test]
fn diffusetransmission_defaults_and_scale() {
    let m = material("Material \"diffusetransmission\"");
    let Some(Bxdf::DiffuseTransmission(b)) = m.bxdf(&ctx(), &lambda()) else {
        panic!("{m:?}")
    };
    assert!((b.r[0] - 0.25).abs() < 1e-6 && (b.t[2] - 0.25).abs() < 1e-6);
    // scale multiplies both, then each is clamped to [0, 1].
    let m = material(
        "Material \"diffusetransmission\" \"rgb reflectance\" [0.5 0.5 0.5] \"spectrum transmittance\" [300 0.3 800 0.3] \"float scale\" 3",
    );
    let Some(Bxdf::DiffuseTransmission(b)) = m.bxdf(&ctx(), &lambda()) else {
        panic!()
    };
    assert!(
        (b.r[1] - 1.0).abs() < 1e-5 && (b.t[1] - 0.9).abs() < 1e-5,
        "{b:?}"
    );
}

#[test]
fn coateddiffuse_parameters_and_defaults() {
    let Material::CoatedDiffuse(c) = material("Material \"coateddiffuse\"") else {
        panic!()
    };
    assert!((constant(&c.reflectance) - 0.5).abs() < 1e-6);
    assert_eq!(c.eta, 1.5);
    assert_eq!(c.layer.thickness, FloatTexture::Constant(0.01));
    assert_eq!(c.layer.g, FloatTexture::Constant(0.0));
    assert_eq!((c.layer.max_depth, c.layer.n_samples), (10, 1));
    assert_eq!(constant(&c.layer.albedo), 0.0);
    let Material::CoatedDiffuse(c) = material(
        "Texture \"r\" \"float\" \"constant\" \"float value\" 0.3\n\
         Material \"coateddiffuse\" \"rgb reflectance\" [0.2 0.2 0.2] \"texture uroughness\" \"r\" \
         \"float vroughness\" 0.1 \"float thickness\" 0.5 \"float eta\" 1.2 \"integer maxdepth\" 4 \
         \"integer nsamples\" 2 \"float g\" 0.3 \"rgb albedo\" [0.5 0.5 0.5] \"bool remaproughness\" false",
    ) else {
        panic!()
    };
    assert_eq!(c.roughness.u, FloatTexture::Constant(0.3));
    assert_eq!(c.roughness.v, FloatTexture::Constant(0.1));
    assert!(!c.roughness.remap);
    assert_eq!((c.eta, c.layer.max_depth, c.layer.n_samples), (1.2, 4, 2));
    let m = Material::CoatedDiffuse(c);
    let Some(Bxdf::CoatedDiffuse(b)) = m.bxdf(&ctx(), &lambda()) else {
        panic!()
    };
    assert_eq!((b.thickness, b.g, b.top.eta), (0.5, 0.3, 1.2));
    assert!((b.albedo[0] - 0.5).abs() < 1e-4 && (b.bottom.r[3] - 0.2).abs() < 1e-4);
    assert!(err("Material \"coateddiffuse\" \"integer maxdepth\" 0").contains("maxdepth"));
}

#[test]
fn coatedconductor_prefixed_parameters() {
    let Material::CoatedConductor(c) = material("Material \"coatedconductor\"") else {
        panic!()
    };
    assert_eq!(c.interface_eta, 1.5);
    assert!(matches!(c.conductor, ConductorSpectra::EtaK { .. }));
    let Material::CoatedConductor(c) = material(
        "Material \"coatedconductor\" \"float interface.roughness\" 0.2 \"float interface.eta\" 1.3 \
         \"spectrum conductor.eta\" \"metal-Au-eta\" \"spectrum conductor.k\" \"metal-Au-k\" \
         \"float conductor.uroughness\" 0.4 \"float conductor.vroughness\" 0.1",
    ) else {
        panic!()
    };
    assert_eq!(c.interface_roughness.u, FloatTexture::Constant(0.2));
    assert_eq!(c.interface_eta, 1.3);
    assert_eq!(c.conductor_roughness.u, FloatTexture::Constant(0.4));
    assert_eq!(c.conductor_roughness.v, FloatTexture::Constant(0.1));
    let Material::CoatedConductor(c) =
        material("Material \"coatedconductor\" \"rgb reflectance\" [0.9 0.5 0.3]")
    else {
        panic!()
    };
    assert!(matches!(c.conductor, ConductorSpectra::Reflectance(_)));
    let e = err("Material \"coatedconductor\" \"rgb reflectance\" [0.9 0.5 0.3] \"spectrum conductor.eta\" \"metal-Au-eta\"");
    assert!(e.contains("not both"), "{e}");
    // Unprefixed names are not coatedconductor's.
    let e = err("Material \"coatedconductor\" \"float roughness\" 0.1");
    assert!(
        e.contains("unknown parameter") && e.contains("roughness"),
        "{e}"
    );
}

#[test]
fn conductor_and_dielectric_take_textures() {
    let m = material(
        "Texture \"r\" \"float\" \"scale\" \"float tex\" 0.5 \"float scale\" 0.4\n\
         Texture \"k\" \"spectrum\" \"constant\" \"spectrum value\" [300 3 800 3]\n\
         Material \"conductor\" \"texture roughness\" \"r\" \"texture k\" \"k\"",
    );
    let Some(Bxdf::Conductor(b)) = m.bxdf(&ctx(), &lambda()) else {
        panic!()
    };
    assert!((b.k[0] - 3.0).abs() < 1e-4);
    // roughness 0.2 remapped: alpha = sqrt(0.2).
    assert!((b.distrib.alpha_x() - 0.2f32.sqrt()).abs() < 1e-6);
    let m = material(
        "Texture \"r\" \"float\" \"constant\" \"float value\" 0.09\n\
         Material \"dielectric\" \"texture uroughness\" \"r\" \"bool remaproughness\" false",
    );
    let Some(Bxdf::Dielectric(b)) = m.bxdf(&ctx(), &lambda()) else {
        panic!()
    };
    // vroughness defaults to 0; a rough lobe keeps both alphas at least 1e-4 (pbrt-v4).
    assert_eq!((b.distrib.alpha_x(), b.distrib.alpha_y()), (0.09, 1e-4));
    let e =
        err("Texture \"r\" \"float\" \"constant\"\nMaterial \"dielectric\" \"texture eta\" \"r\"");
    assert!(e.contains("cannot be a texture"), "{e}");
}

#[test]
fn mix_material_picks_named_materials() {
    let l = try_world(&format!(
        "MakeNamedMaterial \"a\" \"string type\" \"diffuse\" \"rgb reflectance\" [0.1 0.1 0.1]\n\
         MakeNamedMaterial \"b\" \"string type\" \"interface\"\n\
         Material \"mix\" \"string materials\" [\"a\" \"b\"] \"float amount\" 0.4\n{TRI}"
    ))
    .unwrap();
    let Material::Mix(m) = &l.scene.materials[l.scene.mesh_info[0].material as usize] else {
        panic!()
    };
    assert!(matches!(m.materials[0], Material::Diffuse { .. }));
    assert_eq!(m.materials[1], Material::Interface);
    assert_eq!(m.amount, FloatTexture::Constant(0.4));
    let mix = Material::Mix(m.clone());
    let (mut a, mut b) = (0, 0);
    for i in 0..1000 {
        let c =
            MaterialEvalContext::new(Vec3::new(i as f32, 0.5, 0.0), Vec3::Z, Vec2::ZERO, Vec3::Z);
        match mix.resolve(&c) {
            Material::Interface => {
                b += 1;
                assert!(mix.bxdf(&c, &lambda()).is_none());
            }
            _ => a += 1,
        }
    }
    // Binomial(1000, 0.4): standard deviation 15.5; 4 of them.
    assert!((b as f64 - 400.0).abs() < 62.0, "{a} {b}");
    let e = err("Material \"mix\" \"string materials\" [\"a\"]");
    assert!(
        e.starts_with("t.pbrt:2:16: ") && e.contains("two named materials"),
        "{e}"
    );
    let e = err("MakeNamedMaterial \"a\" \"string type\" \"diffuse\"\nMaterial \"mix\" \"string materials\" [\"a\" \"zz\"]");
    assert!(e.contains("\"zz\" not defined"), "{e}");
}

#[test]
fn unknown_material_lists_the_known_ones() {
    let e = err("Material \"velvet\"");
    assert!(
        e.contains("unknown") && e.contains("coateddiffuse") && e.contains("mix"),
        "{e}"
    );
    // pbrt-v4 materials prism lacks say so.
    for m in ["hair", "measured", "subsurface"] {
        let e = err(&format!("Material \"{m}\""));
        assert!(e.contains(m) && e.contains("not supported"), "{e}");
    }
}
