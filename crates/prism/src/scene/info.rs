//! `prism info`: what a loaded scene holds (geometry, instances, lights, materials,
//! bounds, memory, render settings) and which of its pbrt-v4 features prism lacks.

use super::builder::Loaded;
use super::Scene;
use crate::geometry::Bounds3;
use std::collections::BTreeMap;
use std::fmt::{self, Write};

/// The name of an enum value's variant, from its `Debug` form (`Diffuse { .. }` gives
/// `Diffuse`), so the counts follow the enums as they grow.
fn variant(dbg: String) -> String {
    dbg.split(|c: char| !c.is_alphanumeric() && c != '_')
        .next()
        .unwrap_or("")
        .to_owned()
}

fn counts<T: fmt::Debug>(items: &[T]) -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    for it in items {
        *m.entry(variant(format!("{it:?}"))).or_insert(0) += 1;
    }
    m
}

fn list(m: &BTreeMap<String, usize>) -> String {
    if m.is_empty() {
        return "none".into();
    }
    m.iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Everything in the world: the world's own shapes and all instances.
pub fn world_bounds(scene: &Scene) -> Bounds3 {
    scene.accel.bounds().union(scene.instances.bounds())
}

/// A human-readable report of a loaded scene.
pub fn describe(loaded: &Loaded) -> String {
    let s = &loaded.scene;
    let mut out = String::new();
    let st = &s.settings;
    let (w, h) = st.image_size();
    let (fw, fh) = st.resolution;
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "image:      {w}x{h}{} -> {}",
        if (w, h) != (fw, fh) {
            format!(" (crop of {fw}x{fh})")
        } else {
            String::new()
        },
        st.filename.display()
    );
    let _ = writeln!(
        out,
        "rendering:  {} spp, {:?} sampler, seed {}, max depth {}, {:?} camera",
        st.spp, st.sampler, st.seed, st.max_depth, s.camera.projection
    );
    let traced = match st.integrator {
        super::IntegratorKind::Sppm | super::IntegratorKind::PhotonMap => {
            let ph = &st.photon;
            let paths = if ph.photons == 0 {
                format!("{} (one per pixel)", w as u64 * h as u64)
            } else {
                ph.photons.to_string()
            };
            let mut line = if ph.progressive {
                format!(
                    "by photon mapping (sppm): {} iterations of {paths} photon paths, initial radius {}",
                    st.spp, ph.radius
                )
            } else {
                let gather = if ph.nearest > 0 {
                    format!("the {} nearest within {}", ph.nearest, ph.radius)
                } else {
                    format!("radius {}", ph.radius)
                };
                let fg = match ph.final_gather {
                    0 => String::new(),
                    n => format!(", with a final gather of {n} rays per sample"),
                };
                format!("by photon mapping (photonmap): one map of {paths} photon paths, gathered at {gather}{fg}")
            };
            if ph.volume == crate::integrator::photon::sppm::VolumeEstimator::Beams
                && !s.media.is_empty()
            {
                let share = match ph.beam_paths {
                    0 => "every path".to_owned(),
                    n => format!("the first {n} paths of each pass"),
                };
                line.push_str(&format!("; in media by photon beams from {share}"));
            }
            line
        }
        super::IntegratorKind::LightPath => "from the lights (lightpath)".to_owned(),
        super::IntegratorKind::VolMap => format!(
            "by the volumetric light map (volmap): single scattering marched through grids of {} cells along each medium's longest side",
            st.volmap.resolution
        ),
        _ if crate::integrator::wavefront::Wavefront::new(s).is_some() => {
            "16 paths at a time (the wavefront integrator covers the scene)".to_owned()
        }
        _ => "one path at a time".to_owned(),
    };
    let _ = writeln!(out, "traced:     {traced}");
    let tris: usize = s.shapes.meshes.iter().map(|m| m.triangle_count()).sum();
    let _ = writeln!(
        out,
        "shapes:     {} meshes ({tris} triangles); analytic: {}",
        s.shapes.meshes.len(),
        list(&counts(&s.shapes.analytic))
    );
    let inst = &s.instances;
    if !inst.is_empty() {
        let stored: Vec<usize> = inst
            .prototypes
            .iter()
            .map(|p| p.primitive_count())
            .collect();
        let instanced: usize = inst
            .instances
            .iter()
            .map(|i| stored[i.prototype as usize])
            .sum();
        let _ = writeln!(
            out,
            "instances:  {} of {} objects ({} primitives stored, {instanced} instanced)",
            inst.instances.len(),
            inst.prototypes.len(),
            stored.iter().sum::<usize>()
        );
    }
    let moving = inst.instances.iter().filter(|i| i.motion.is_some()).count();
    let deforming: Vec<usize> = inst
        .prototypes
        .iter()
        .filter_map(|p| p.deforming.as_ref().map(|(d, _)| d.triangle_count()))
        .collect();
    if moving > 0 || !deforming.is_empty() || s.camera.motion.is_some() {
        let _ = writeln!(
            out,
            "motion:     {moving} moving instances, {} deforming meshes ({} triangles){}",
            deforming.len(),
            deforming.iter().sum::<usize>(),
            if s.camera.motion.is_some() {
                ", moving camera"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(out, "lights:     {}", list(&counts(&s.lights)));
    let _ = writeln!(out, "materials:  {}", list(&counts(&s.materials)));
    if !s.media.is_empty() {
        let _ = writeln!(
            out,
            "media:      {}{}",
            list(&counts(&s.media)),
            if s.camera_medium.is_vacuum() {
                ""
            } else {
                "; the camera is in one"
            }
        );
    }
    let b = world_bounds(s);
    if b.is_empty() {
        let _ = writeln!(out, "bounds:     empty");
    } else {
        let _ = writeln!(out, "bounds:     {} to {}", b.min, b.max);
    }
    let _ = writeln!(
        out,
        "memory:     {:.1} MiB of geometry and BVHs",
        s.memory_bytes() as f64 / (1 << 20) as f64
    );
    if !loaded.warnings.is_empty() {
        let _ = writeln!(out, "warnings:   {}", loaded.warnings.len());
        for wn in &loaded.warnings {
            let _ = writeln!(out, "  {wn}");
        }
    }
    if loaded.missing.is_empty() {
        let _ = writeln!(
            out,
            "missing:    nothing: prism renders every feature this scene uses"
        );
    } else {
        let _ = writeln!(
            out,
            "missing:    {} uses of features prism lacks (skipped above):",
            loaded.missing.len()
        );
        for e in &loaded.missing {
            let _ = writeln!(out, "  {e}");
        }
    }
    out
}
