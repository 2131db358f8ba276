//! Object instancing directives (pbrt-v4 `ObjectBegin`, `ObjectEnd`, `ObjectInstance`):
//! the shapes of a definition go to a prototype of their own instead of the world, and
//! each use records the CTM as its world-from-instance transform. Uses may come before
//! the definition (pbrt-v4 resolves them at the end). A use under a moving CTM is a
//! moving instance; a shape under a moving CTM becomes a prototype of its own with one
//! moving instance (pbrt-v4's `AnimatedPrimitive`).

use super::*;
use crate::geometry::AnimatedTransform;
use crate::light::MovingAreaLight;
use crate::scene::instance::{Instance, Instances, Prototype};
use crate::shape::DeformingMesh;

/// The builder's instancing state.
#[derive(Debug, Default)]
pub(super) struct Objects {
    /// Finished definitions: prototype index and where each was defined.
    defined: HashMap<String, (u32, Loc)>,
    prototypes: Vec<Prototype>,
    /// The definition in progress: its name and location, and the world's shapes set
    /// aside meanwhile.
    active: Option<(String, Loc, Shapes, Vec<ShapeInfo>, Vec<ShapeInfo>)>,
    uses: Vec<(String, TransformSet, Loc)>,
    /// Instances of the prototypes made for moving shapes and deforming meshes.
    own: Vec<Instance>,
}

impl Builder {
    pub(super) fn begin_object(&mut self, name: &str, loc: &Loc) -> SceneResult<()> {
        if let Some((outer, at, ..)) = &self.objects.active {
            return Err(SceneError::at(
                loc,
                format!("ObjectBegin \"{name}\" inside the definition of \"{outer}\" (at {at})"),
            ));
        }
        if let Some((_, at)) = self.objects.defined.get(name) {
            return Err(SceneError::at(
                loc,
                format!("object \"{name}\" redefined (first at {at})"),
            ));
        }
        let shapes = std::mem::take(&mut self.shapes);
        let meshes = std::mem::take(&mut self.mesh_info);
        let analytic = std::mem::take(&mut self.analytic_info);
        self.objects.active = Some((name.to_owned(), loc.clone(), shapes, meshes, analytic));
        Ok(())
    }

    /// Ends the definition in progress (the stack check has already matched the block).
    pub(super) fn end_object(&mut self) {
        let Some((name, loc, shapes, meshes, analytic)) = self.objects.active.take() else {
            return;
        };
        let proto = Prototype::new(
            std::mem::replace(&mut self.shapes, shapes),
            std::mem::replace(&mut self.mesh_info, meshes),
            std::mem::replace(&mut self.analytic_info, analytic),
        );
        self.objects
            .defined
            .insert(name, (self.objects.prototypes.len() as u32, loc));
        self.objects.prototypes.push(proto);
    }

    pub(super) fn use_object(&mut self, name: &str, loc: &Loc) -> SceneResult<()> {
        if let Some((outer, ..)) = &self.objects.active {
            return Err(SceneError::at(
                loc,
                format!("ObjectInstance inside the definition of \"{outer}\""),
            ));
        }
        self.objects
            .uses
            .push((name.to_owned(), self.gs.ctm.clone(), loc.clone()));
        Ok(())
    }

    /// Shapes with area lights cannot go into a prototype (pbrt-v4 drops the light with
    /// a warning; prism says so as an error rather than render a different scene).
    pub(super) fn check_shape_in_object(&self, loc: &Loc) -> SceneResult<()> {
        match (&self.objects.active, &self.gs.area_light) {
            (Some((name, ..)), Some(_)) => Err(self.unsupported(
                loc,
                &format!("an area light in the object definition \"{name}\" (instanced emitters)"),
            )),
            _ => Ok(()),
        }
    }

    /// Resolves every use against the definitions; moving instances are bounded over
    /// the shutter interval.
    pub(super) fn finish_instances(&mut self, shutter: (f32, f32)) -> SceneResult<Instances> {
        let objects = std::mem::take(&mut self.objects);
        let mut instances = objects.own;
        for (name, set, loc) in objects.uses {
            let Some(&(prototype, _)) = objects.defined.get(&name) else {
                return Err(SceneError::at(
                    &loc,
                    format!("object \"{name}\" is not defined (ObjectBegin \"{name}\")"),
                ));
            };
            instances.push(match self.motion_of(&set) {
                Some(m) => Instance::moving(prototype, Arc::new(m)),
                None => Instance::fixed(prototype, set.start()),
            });
        }
        Ok(Instances::new(objects.prototypes, instances, shutter))
    }

    /// A shape under a moving CTM: made in object space into a prototype of its own,
    /// used once by an instance that moves with the CTM. Its area lights sample the
    /// prototype's shapes at each sample's time.
    pub(super) fn moving_shape(
        &mut self,
        motion: AnimatedTransform,
        class: &str,
        params: ParamSet,
        loc: &Loc,
    ) -> SceneResult<()> {
        if let Some((name, ..)) = &self.objects.active {
            return Err(SceneError::at(
                loc,
                format!(
                    "a moving shape inside the object definition \"{name}\": move the \
                     ObjectInstance instead"
                ),
            ));
        }
        let world = (
            std::mem::take(&mut self.shapes),
            std::mem::take(&mut self.mesh_info),
            std::mem::take(&mut self.analytic_info),
        );
        let first_light = self.lights.len();
        let made = self.in_object_space(|b| b.static_shape(class, params, loc));
        let shapes = std::mem::replace(&mut self.shapes, world.0);
        let mesh_info = std::mem::replace(&mut self.mesh_info, world.1);
        let analytic_info = std::mem::replace(&mut self.analytic_info, world.2);
        made?;
        let proto = Prototype::new(shapes, mesh_info, analytic_info);
        let motion = Arc::new(motion);
        for light in &mut self.lights[first_light..] {
            if let Light::DiffuseArea(al) = light {
                if al.alpha.is_some() {
                    return Err(self.unsupported(loc, "an alpha cut-out on a moving area light"));
                }
                *light = Light::MovingArea(Arc::new(MovingAreaLight::new(
                    proto.shapes.clone(),
                    al.shape,
                    motion.clone(),
                    al.l.clone(),
                    al.scale,
                    al.two_sided,
                )));
            }
        }
        let index = self.objects.prototypes.len() as u32;
        self.objects.prototypes.push(proto);
        self.objects.own.push(Instance::moving(index, motion));
        Ok(())
    }

    /// True inside an `ObjectBegin`/`ObjectEnd` definition.
    pub(super) fn objects_active(&self) -> bool {
        self.objects.active.is_some()
    }

    /// The number of prototypes (objects, moving shapes and deforming meshes) so far.
    pub(super) fn prototype_count(&self) -> usize {
        self.objects.prototypes.len()
    }

    /// A deforming mesh: a prototype of its own, used once without a transform.
    pub(super) fn add_deforming(&mut self, mesh: DeformingMesh, info: ShapeInfo) {
        let index = self.objects.prototypes.len() as u32;
        self.objects
            .prototypes
            .push(Prototype::deforming(Arc::new(mesh), info));
        self.objects
            .own
            .push(Instance::fixed(index, Transform::IDENTITY));
    }
}
