//! Shapes (pbrt-v4 `Shape::Create`).

use super::*;
use crate::shape::obj::read_obj;
use crate::shape::ply::read_ply;
use crate::shape::{bilinear, loopsubdiv, Analytic, Cylinder, DeformingMesh, Disk};
use crate::texture::FloatTexture;

/// An error unless `value` is positive (and finite).
fn positive(value: f32, what: &str, loc: &Loc) -> SceneResult<()> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(SceneError::at(
            loc,
            format!("{what} must be positive, got {value}"),
        ))
    }
}

/// An error unless `phimax` (degrees) is in (0, 360]; pbrt-v4 clamps it to [0, 360],
/// where 0 leaves no surface.
fn check_phimax(phimax: f32, shape: &str, loc: &Loc) -> SceneResult<()> {
    if phimax > 0.0 && phimax <= 360.0 {
        Ok(())
    } else {
        Err(SceneError::at(
            loc,
            format!("{shape} \"phimax\" {phimax} must be in (0, 360] degrees"),
        ))
    }
}

/// An error at `at` unless `idx` is whole faces of `per` vertices, each index naming one
/// of `vertices` vertices.
fn check_indices(idx: &[i32], per: usize, vertices: usize, at: &Loc) -> SceneResult<()> {
    if !idx.len().is_multiple_of(per) {
        return Err(SceneError::at(
            at,
            format!("{} indices is not a multiple of {per}", idx.len()),
        ));
    }
    if let Some(bad) = idx.iter().find(|&&i| i < 0 || i as usize >= vertices) {
        return Err(SceneError::at(
            at,
            format!("vertex index {bad} out of range (the mesh has {vertices} vertices)"),
        ));
    }
    Ok(())
}

impl Builder {
    pub(super) fn shape_from(
        &mut self,
        class: &str,
        params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        // A deforming mesh places each keyframe by that keyframe's CTM itself.
        match self.ctm_motion() {
            Some(motion) if !params.has("Pkeys") => self.moving_shape(motion, class, params, loc),
            _ => self.static_shape(class, params, loc),
        }
    }

    /// A shape under the CTM's first keyframe, with its alpha cut-out (pbrt-v4's
    /// `"float alpha"` or `"texture alpha"`, 1 by default: a constant of 1 or more
    /// masks nothing and is dropped, as pbrt-v4 does).
    pub(super) fn static_shape(
        &mut self,
        class: &str,
        params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        let alpha = match self.float_tex(&params, "alpha", 1.0)? {
            FloatTexture::Constant(a) if a >= 1.0 => None,
            t => Some(Arc::new(t)),
        };
        let Some(alpha) = alpha else {
            return self.unmasked_shape(class, params, loc);
        };
        let at = params.loc_of("alpha").unwrap_or(loc.clone());
        let (meshes, analytic, deforming, lights) = (
            self.shapes.meshes.len(),
            self.shapes.analytic.len(),
            self.prototype_count(),
            self.lights.len(),
        );
        self.unmasked_shape(class, params, loc)?;
        if self.prototype_count() != deforming {
            return Err(self.unsupported(&at, "an alpha cut-out on a deforming mesh"));
        }
        for mesh in meshes..self.shapes.meshes.len() {
            let s = ShapeRef::Triangle {
                mesh: mesh as u32,
                tri: 0,
            };
            self.shapes.set_alpha(s, alpha.clone());
        }
        for i in analytic..self.shapes.analytic.len() {
            self.shapes
                .set_alpha(ShapeRef::Analytic(i as u32), alpha.clone());
        }
        // The shape's area lights are masked by the same texture (pbrt-v4 gives the
        // light the shape's alpha).
        for light in &mut self.lights[lights..] {
            if let Light::DiffuseArea(al) = light {
                al.alpha = Some(alpha.clone());
            }
        }
        Ok(())
    }

    fn unmasked_shape(&mut self, class: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        match class {
            "trianglemesh" => {
                let p = params.get_point3s("P")?;
                let mut idx = params.get_ints("indices")?;
                let n = params.get_normals("N")?;
                let uv = params.get_point2s("uv")?;
                let _ = params.get_vector3s("S")?;
                let _ = params.get_ints("faceIndices")?;
                let p_keys = params.get_point3s("Pkeys")?;
                if p.is_empty() {
                    return Err(SceneError::at(loc, "trianglemesh needs \"point3 P\""));
                }
                if idx.is_empty() {
                    if p.len() == 3 {
                        idx = vec![0, 1, 2];
                    } else {
                        return Err(SceneError::at(
                            loc,
                            "trianglemesh needs \"integer indices\" (or exactly 3 vertices)",
                        ));
                    }
                }
                let at_indices = params.loc_of("indices").unwrap_or(loc.clone());
                check_indices(&idx, 3, p.len(), &at_indices)?;
                if !n.is_empty() && n.len() != p.len() {
                    return Err(SceneError::at(
                        &params.loc_of("N").unwrap_or(loc.clone()),
                        format!("{} normals for {} vertices", n.len(), p.len()),
                    ));
                }
                if !uv.is_empty() && uv.len() != p.len() {
                    return Err(SceneError::at(
                        &params.loc_of("uv").unwrap_or(loc.clone()),
                        format!("{} uvs for {} vertices", uv.len(), p.len()),
                    ));
                }
                self.check_unused(&params, "Shape \"trianglemesh\"")?;
                if !p_keys.is_empty() {
                    let keys = p_keys.into_iter().map(v3).collect();
                    let at = params.loc_of("Pkeys").unwrap_or(loc.clone());
                    return self.deforming_mesh(idx, p, keys, n, uv, &at);
                }
                self.push_mesh(
                    idx.into_iter().map(|i| i as u32).collect(),
                    p.into_iter().map(v3).collect(),
                    n.into_iter().map(v3).collect(),
                    uv.into_iter().map(Vec2::from_array).collect(),
                )
            }
            "sphere" => {
                let radius = params.get_one_float("radius", 1.0)?;
                let zmin = params.get_one_float("zmin", -radius)?;
                let zmax = params.get_one_float("zmax", radius)?;
                let phimax = params.get_one_float("phimax", 360.0)?;
                let at = |name: &str| params.loc_of(name).unwrap_or(loc.clone());
                positive(radius, "sphere \"radius\"", &at("radius"))?;
                if zmin > zmax {
                    return Err(SceneError::at(
                        &at("zmin"),
                        format!("sphere \"zmin\" {zmin} is above \"zmax\" {zmax}"),
                    ));
                }
                if zmin.max(-radius) >= zmax.min(radius) {
                    return Err(SceneError::at(
                        &at("zmin"),
                        format!(
                            "sphere \"zmin\" {zmin} and \"zmax\" {zmax} leave no surface \
                             of a sphere of radius {radius}"
                        ),
                    ));
                }
                check_phimax(phimax, "sphere", &at("phimax"))?;
                self.check_unused(&params, "Shape \"sphere\"")?;
                let s = Sphere::partial(
                    self.ctm(),
                    radius,
                    zmin,
                    zmax,
                    phimax,
                    self.gs.reverse_orientation,
                );
                self.push_analytic(Analytic::Sphere(s))
            }
            "plymesh" | "objmesh" => self.mesh_file(class, params, loc),
            "disk" => {
                let height = params.get_one_float("height", 0.0)?;
                let radius = params.get_one_float("radius", 1.0)?;
                let inner = params.get_one_float("innerradius", 0.0)?;
                let phimax = params.get_one_float("phimax", 360.0)?;
                let at = |name: &str| params.loc_of(name).unwrap_or(loc.clone());
                positive(radius, "disk \"radius\"", &at("radius"))?;
                if !(0.0..radius).contains(&inner) {
                    return Err(SceneError::at(
                        &at("innerradius"),
                        format!(
                            "disk \"innerradius\" {inner} must be at least 0 and below \
                             \"radius\" {radius}"
                        ),
                    ));
                }
                check_phimax(phimax, "disk", &at("phimax"))?;
                self.check_unused(&params, "Shape \"disk\"")?;
                let d = Disk::new(
                    self.ctm(),
                    height,
                    radius,
                    inner,
                    phimax,
                    self.gs.reverse_orientation,
                );
                self.push_analytic(Analytic::Disk(d))
            }
            "cylinder" => {
                let radius = params.get_one_float("radius", 1.0)?;
                let zmin = params.get_one_float("zmin", -1.0)?;
                let zmax = params.get_one_float("zmax", 1.0)?;
                let phimax = params.get_one_float("phimax", 360.0)?;
                let at = |name: &str| params.loc_of(name).unwrap_or(loc.clone());
                positive(radius, "cylinder \"radius\"", &at("radius"))?;
                if zmin >= zmax {
                    return Err(SceneError::at(
                        &at("zmin"),
                        format!("cylinder \"zmin\" {zmin} must be below \"zmax\" {zmax}"),
                    ));
                }
                check_phimax(phimax, "cylinder", &at("phimax"))?;
                self.check_unused(&params, "Shape \"cylinder\"")?;
                let c = Cylinder::new(
                    self.ctm(),
                    radius,
                    zmin,
                    zmax,
                    phimax,
                    self.gs.reverse_orientation,
                );
                self.push_analytic(Analytic::Cylinder(c))
            }
            "bilinearmesh" => self.bilinear_mesh(params, loc),
            "loopsubdiv" => self.loop_subdiv(params, loc),
            "curve" | "cone" | "paraboloid" | "hyperboloid" => {
                Err(self.unsupported(loc, &format!("Shape \"{class}\"")))
            }
            other => self.unknown_type(
                "shape",
                other,
                &[
                    "trianglemesh",
                    "sphere",
                    "disk",
                    "cylinder",
                    "bilinearmesh",
                    "loopsubdiv",
                ],
                loc,
            ),
        }
    }
}

impl Builder {
    /// `Shape "plymesh"` (pbrt-v4) and `Shape "objmesh"` (a prism extension): a triangle
    /// mesh read from `filename`, relative to the scene file's directory.
    fn mesh_file(&mut self, class: &str, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        let what = format!("Shape \"{class}\"");
        if class == "plymesh" {
            if let Some(dloc) = params.loc_of("displacement") {
                return Err(self.unsupported(&dloc, "plymesh \"displacement\""));
            }
            // pbrt-v4 reads it always and uses it only with a displacement.
            let _ = params.get_one_float("displacement.edgelength", 1.0)?;
        }
        let name = params.get_one_string("filename", "")?;
        if name.is_empty() {
            return Err(SceneError::at(
                loc,
                format!("{what} needs a \"string filename\""),
            ));
        }
        self.check_unused(&params, &what)?;
        let path = self.base_dir.join(&name);
        let data = if class == "plymesh" {
            read_ply(&path)
        } else {
            read_obj(&path)
        }
        .map_err(|e| SceneError::at(loc, format!("{}: {e}", path.display())))?;
        for w in &data.warnings {
            self.warn(loc, format!("{}: {w}", path.display()));
        }
        let power = self.gs.area_light.as_ref().map(|(_, p, _)| p.has("power"));
        if data.quads > 0 && power == Some(true) {
            // pbrt-v4 gives each quad's patch the power; prism's two triangles would
            // each get it.
            return Err(self.unsupported(loc, "an area light's \"power\" on PLY quads"));
        }
        self.push_mesh(data.indices, data.p, data.n, data.uv)
    }

    /// pbrt-v4's "loopsubdiv": the control mesh `P`, `indices` refined `levels` times and
    /// pushed to its limit surface (`shape::loopsubdiv`), then a triangle mesh with the
    /// limit normals as its `N`, as pbrt-v4 makes it.
    fn loop_subdiv(&mut self, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        let levels = params.get_one_int("levels", 3)?;
        let idx = params.get_ints("indices")?;
        let p = params.get_point3s("P")?;
        // pbrt-v4 reads the scheme and ignores it: Loop's is its only one.
        let scheme = params.get_one_string("scheme", "loop")?;
        let at = |name: &str| params.loc_of(name).unwrap_or(loc.clone());
        if idx.is_empty() {
            return Err(SceneError::at(loc, "loopsubdiv needs \"integer indices\""));
        }
        if p.is_empty() {
            return Err(SceneError::at(loc, "loopsubdiv needs \"point3 P\""));
        }
        check_indices(&idx, 3, p.len(), &at("indices"))?;
        if levels < 0 {
            return Err(SceneError::at(
                &at("levels"),
                format!("loopsubdiv \"levels\" must be at least 0, got {levels}"),
            ));
        }
        self.check_unused(&params, "Shape \"loopsubdiv\"")?;
        if scheme != "loop" {
            self.warn(
                &at("scheme"),
                format!(
                    "loopsubdiv \"scheme\" \"{scheme}\" is ignored: pbrt-v4 always uses Loop's"
                ),
            );
        }
        let idx: Vec<u32> = idx.into_iter().map(|i| i as u32).collect();
        let p: Vec<Vec3> = p.into_iter().map(v3).collect();
        let s = loopsubdiv::subdivide(&p, &idx, levels as u32)
            .map_err(|e| SceneError::at(&at("indices"), format!("loopsubdiv: {e}")))?;
        self.push_mesh(s.indices, s.p, s.n, Vec::new())
    }

    /// Adds a triangle mesh in object space (placed by the CTM, flipped by
    /// ReverseOrientation) with the current material, media and area light: the common
    /// end of the mesh shapes.
    fn push_mesh(
        &mut self,
        indices: Vec<u32>,
        p: Vec<Vec3>,
        n: Vec<Vec3>,
        uv: Vec<Vec2>,
    ) -> SceneResult<()> {
        let mesh = TriangleMesh::new(&self.ctm(), indices, p, n, uv, self.gs.reverse_orientation);
        let m = self.shapes.meshes.len() as u32;
        // Only an area light needs the list of triangles.
        let tris: Vec<ShapeRef> = match self.gs.area_light {
            Some(_) => (0..mesh.triangle_count() as u32)
                .map(|tri| ShapeRef::Triangle { mesh: m, tri })
                .collect(),
            None => Vec::new(),
        };
        self.shapes.meshes.push(mesh);
        let area_light = self.area_lights_for(&tris)?;
        self.mesh_info.push(ShapeInfo {
            material: self.gs.material,
            media: self.shape_media,
            area_light,
        });
        Ok(())
    }

    /// Adds an analytic shape with the current material and area light.
    fn push_analytic(&mut self, shape: Analytic) -> SceneResult<()> {
        let i = self.shapes.analytic.len() as u32;
        self.shapes.analytic.push(shape);
        let area_light = self.area_lights_for(&[ShapeRef::Analytic(i)])?;
        self.analytic_info.push(ShapeInfo {
            material: self.gs.material,
            media: self.shape_media,
            area_light,
        });
        Ok(())
    }

    /// pbrt-v4's "bilinearmesh", tessellated into a triangle mesh (`shape::bilinear`);
    /// one warning per shape if any patch is not planar.
    fn bilinear_mesh(&mut self, params: ParamSet, loc: &Loc) -> SceneResult<()> {
        let p = params.get_point3s("P")?;
        let mut idx = params.get_ints("indices")?;
        let n = params.get_normals("N")?;
        let uv = params.get_point2s("uv")?;
        // Face indices only select ptex faces, which prism does not read.
        let _ = params.get_ints("faceIndices")?;
        let at = |name: &str| params.loc_of(name).unwrap_or(loc.clone());
        if params.has("emissionfilename") {
            return Err(self.unsupported(&at("emissionfilename"), "image-textured emission"));
        }
        if p.is_empty() {
            return Err(SceneError::at(loc, "bilinearmesh needs \"point3 P\""));
        }
        if idx.is_empty() {
            if p.len() == 4 {
                idx = vec![0, 1, 2, 3];
            } else {
                return Err(SceneError::at(
                    loc,
                    "bilinearmesh needs \"integer indices\" (or exactly 4 vertices)",
                ));
            }
        }
        check_indices(&idx, 4, p.len(), &at("indices"))?;
        if !n.is_empty() && n.len() != p.len() {
            return Err(SceneError::at(
                &at("N"),
                format!("{} normals for {} vertices", n.len(), p.len()),
            ));
        }
        if !uv.is_empty() && uv.len() != p.len() {
            return Err(SceneError::at(
                &at("uv"),
                format!("{} uvs for {} vertices", uv.len(), p.len()),
            ));
        }
        self.check_unused(&params, "Shape \"bilinearmesh\"")?;
        let idx: Vec<u32> = idx.into_iter().map(|i| i as u32).collect();
        let p: Vec<Vec3> = p.into_iter().map(v3).collect();
        let n: Vec<Vec3> = n.into_iter().map(v3).collect();
        let uv: Vec<Vec2> = uv.into_iter().map(Vec2::from_array).collect();
        let t = bilinear::tessellate(&p, &idx, &n, &uv);
        if t.non_planar > 0 {
            self.warn(
                loc,
                format!(
                    "bilinearmesh: {} of {} patches are not planar; prism tessellates them \
                     into grids of up to {g} x {g} (pbrt-v4 intersects them exactly)",
                    t.non_planar,
                    idx.len() / 4,
                    g = t.max_grid
                ),
            );
        }
        let mesh = TriangleMesh::new(
            &self.ctm(),
            t.indices,
            t.p,
            t.n,
            t.uv,
            self.gs.reverse_orientation,
        );
        let m = self.shapes.meshes.len() as u32;
        let tris: Vec<ShapeRef> = (0..mesh.triangle_count() as u32)
            .map(|tri| ShapeRef::Triangle { mesh: m, tri })
            .collect();
        self.shapes.meshes.push(mesh);
        let area_light = self.area_lights_for(&tris)?;
        if let Some(first) = area_light {
            self.spread_power_over_patches(first as usize, m as usize, &t.patch_triangles)?;
        }
        self.mesh_info.push(ShapeInfo {
            material: self.gs.material,
            media: self.shape_media,
            area_light,
        });
        Ok(())
    }

    /// A triangle mesh with positions per keyframe (prism's extension for deformation
    /// blur): `P` at the first keyframe time and `Pkeys` the positions at the others, one
    /// set after another. Each keyframe's positions are placed by that keyframe's CTM.
    fn deforming_mesh(
        &mut self,
        idx: Vec<i32>,
        p: Vec<[f32; 3]>,
        p_keys: Vec<Vec3>,
        n: Vec<[f32; 3]>,
        uv: Vec<[f32; 2]>,
        loc: &Loc,
    ) -> SceneResult<()> {
        let nv = p.len();
        let want = nv * (self.keyframes() - 1);
        if p_keys.len() != want {
            return Err(SceneError::at(
                loc,
                format!(
                    "\"Pkeys\" has {} points; {} keyframes of {nv} vertices after \"P\" need {want}",
                    p_keys.len(),
                    self.keyframes() - 1
                ),
            ));
        }
        if self.gs.area_light.is_some() {
            return Err(self.unsupported(loc, "an area light on a deforming mesh"));
        }
        if self.objects_active() {
            return Err(self.unsupported(loc, "a deforming mesh inside an object definition"));
        }
        if !n.is_empty() {
            self.warn(
                loc,
                "a deforming mesh's \"N\" is ignored: it is shaded with its geometric normals",
            );
        }
        let set = self.gs.ctm.clone();
        let mut keys: Vec<Vec<Vec3>> = Vec::with_capacity(self.keyframes());
        keys.push(p.into_iter().map(|q| set.0[0].point(v3(q))).collect());
        for (k, chunk) in p_keys.chunks(nv.max(1)).enumerate() {
            keys.push(chunk.iter().map(|&q| set.0[k + 1].point(q)).collect());
        }
        let mesh = TriangleMesh::new(
            &Transform::IDENTITY,
            idx.into_iter().map(|i| i as u32).collect(),
            keys[0].clone(),
            Vec::new(),
            uv.into_iter().map(Vec2::from_array).collect(),
            self.gs.reverse_orientation ^ set.start().swaps_handedness(),
        );
        let mesh = DeformingMesh::new(mesh, self.key_times.clone(), keys)
            .map_err(|e| SceneError::at(loc, format!("deforming mesh: {e}")))?;
        let info = ShapeInfo {
            material: self.gs.material,
            media: self.shape_media,
            area_light: None,
        };
        self.add_deforming(mesh, info);
        Ok(())
    }

    /// With an area light's "power", pbrt-v4 makes each patch emit that power; the
    /// lights of a patch's triangles (from `first`, one per triangle of mesh `mesh`)
    /// were each given it, so they are rescaled by their share of the patch's area.
    fn spread_power_over_patches(
        &mut self,
        first: usize,
        mesh: usize,
        patch_triangles: &[u32],
    ) -> SceneResult<()> {
        let power = match &self.gs.area_light {
            Some((_, params, _)) => params.get_one_float("power", -1.0)?,
            None => -1.0,
        };
        if power.is_nan() || power <= 0.0 {
            return Ok(());
        }
        let m = &self.shapes.meshes[mesh];
        let mut tri = 0usize;
        for &count in patch_triangles {
            let range = tri..tri + count as usize;
            let patch_area: f32 = range.clone().map(|k| m.area(k)).sum();
            for k in range {
                if let Light::DiffuseArea(al) = &mut self.lights[first + k] {
                    // A degenerate triangle (of a triangle-shaped patch) emits nothing.
                    let a = m.area(k);
                    al.scale = if a > 0.0 {
                        al.scale * (a / patch_area)
                    } else {
                        0.0
                    };
                }
            }
            tri += count as usize;
        }
        Ok(())
    }
}
