//! Object instancing (pbrt-v4 `ObjectBegin`/`ObjectInstance`, section 7.1.4): a two-level
//! hierarchy. Each prototype keeps its shapes and its own BVH once; an instance is a
//! prototype and a world-from-instance transform. A top-level 4-wide BVH over the
//! instances' world bounds finds the candidates, and each is tested by transforming the
//! ray into instance space, where the direction is not renormalised so that distances
//! along the ray stay those of world space. Shared geometry costs memory once, whatever
//! the number of instances.
//!
//! Motion blur rides on the same hierarchy: a moving instance has a keyframed
//! world-from-instance transform, evaluated at each ray's time, and enters the top level
//! with its bounds swept over the shutter interval; a shape whose CTM moves becomes a
//! prototype of its own with one moving instance, and a deforming mesh is a prototype
//! whose geometry itself moves. Static geometry outside instances pays nothing for them.

use super::{surface_of, DeferredHit, ShapeInfo, SurfaceInteraction};
use crate::accel::{Accel, Bvh4, Hit};
use crate::geometry::{AnimatedTransform, Bounds3, Ray, Transform};
use crate::shape::{DeformingMesh, Differentials, ShapeRef, Shapes};
use glam::Vec3;
use std::sync::Arc;

/// The geometry of an `ObjectBegin`/`ObjectEnd` block, in the space its shapes were
/// defined in (their CTMs applied).
#[derive(Clone, Debug, Default)]
pub struct Prototype {
    /// Shared with the lights of moving emitters, which sample them.
    pub shapes: Arc<Shapes>,
    pub mesh_info: Vec<ShapeInfo>,
    pub analytic_info: Vec<ShapeInfo>,
    pub accel: Accel,
    /// A mesh whose vertices move (deformation blur), with its shape information; a
    /// prototype holds either this or `shapes`.
    pub deforming: Option<(Arc<DeformingMesh>, ShapeInfo)>,
}

impl Prototype {
    /// A prototype over these shapes (builds its BVH).
    pub fn new(shapes: Shapes, mesh_info: Vec<ShapeInfo>, analytic_info: Vec<ShapeInfo>) -> Self {
        let accel = Accel::build(&shapes);
        Self {
            shapes: Arc::new(shapes),
            mesh_info,
            analytic_info,
            accel,
            deforming: None,
        }
    }

    /// A prototype holding one deforming mesh (in world space: its instance does not
    /// move).
    pub fn deforming(mesh: Arc<DeformingMesh>, info: ShapeInfo) -> Self {
        Self {
            deforming: Some((mesh, info)),
            ..Self::default()
        }
    }

    pub fn bounds(&self) -> Bounds3 {
        match &self.deforming {
            Some((d, _)) => d.bounds(),
            None => self.accel.bounds(),
        }
    }

    /// Primitives held (the deforming mesh's triangles, or the BVH's primitives).
    pub fn primitive_count(&self) -> usize {
        match &self.deforming {
            Some((d, _)) => d.triangle_count(),
            None => self.accel.primitive_count(),
        }
    }

    fn is_empty(&self) -> bool {
        self.primitive_count() == 0
    }

    #[inline]
    fn intersect(&self, r: &Ray, t_max: f32) -> Option<Hit> {
        match &self.deforming {
            None => self.accel.intersect(&self.shapes, r, t_max),
            Some((d, _)) => d.intersect(r, t_max).map(|h| Hit {
                t: h.t,
                shape: ShapeRef::Triangle {
                    mesh: 0,
                    tri: h.tri,
                },
                b1: h.b1,
                b2: h.b2,
                prim: h.tri,
            }),
        }
    }

    #[inline]
    fn occluded(&self, r: &Ray, t_max: f32) -> bool {
        match &self.deforming {
            None => self.accel.occluded(&self.shapes, r, t_max),
            Some((d, _)) => d.occluded(r, t_max),
        }
    }

    /// Bytes held by the prototype's geometry and hierarchy (an estimate from the lengths
    /// of its arrays).
    pub fn memory_bytes(&self) -> usize {
        self.shapes.memory_bytes()
            + self.accel.memory_bytes()
            + self.deforming.as_ref().map_or(0, |(d, _)| d.memory_bytes())
    }
}

/// One use of a prototype.
#[derive(Clone, Debug)]
pub struct Instance {
    pub prototype: u32,
    /// The transform at the first keyframe (or the only one).
    pub world_from_instance: Transform,
    /// The keyframed transform of a moving instance.
    pub motion: Option<Arc<AnimatedTransform>>,
}

impl Instance {
    /// A use of `prototype` that does not move.
    pub fn fixed(prototype: u32, world_from_instance: Transform) -> Self {
        Self {
            prototype,
            world_from_instance,
            motion: None,
        }
    }

    /// A use of `prototype` that moves by `motion`.
    pub fn moving(prototype: u32, motion: Arc<AnimatedTransform>) -> Self {
        Self {
            prototype,
            world_from_instance: motion.keys()[0],
            motion: Some(motion),
        }
    }
}

/// All instances and the top-level hierarchy over them.
#[derive(Clone, Debug, Default)]
pub struct Instances {
    pub prototypes: Vec<Prototype>,
    /// In the top-level BVH's leaf order.
    pub instances: Vec<Instance>,
    bvh: Bvh4,
}

impl Instances {
    /// Builds the top level, with moving instances bounded over the shutter interval
    /// `shutter`; instances of empty prototypes are dropped.
    pub fn new(prototypes: Vec<Prototype>, instances: Vec<Instance>, shutter: (f32, f32)) -> Self {
        let instances: Vec<Instance> = instances
            .into_iter()
            .filter(|i| !prototypes[i.prototype as usize].is_empty())
            .collect();
        let bounds: Vec<Bounds3> = instances
            .iter()
            .map(|i| {
                let b = prototypes[i.prototype as usize].bounds();
                match &i.motion {
                    Some(m) => m.motion_bounds(&b, shutter.0, shutter.1),
                    None => i.world_from_instance.bounds(&b),
                }
            })
            .collect();
        let bvh = Bvh4::build(&bounds);
        let instances = bvh
            .order
            .iter()
            .map(|&k| instances[k as usize].clone())
            .collect();
        Self {
            prototypes,
            instances,
            bvh,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.instances.is_empty()
    }

    /// World bounds of all instances.
    pub fn bounds(&self) -> Bounds3 {
        if self.is_empty() {
            Bounds3::EMPTY
        } else {
            self.bvh.bounds()
        }
    }

    /// Bytes held by the prototypes, the instances and the top-level hierarchy.
    pub fn memory_bytes(&self) -> usize {
        self.prototypes
            .iter()
            .map(Prototype::memory_bytes)
            .sum::<usize>()
            + self.instances.len() * std::mem::size_of::<Instance>()
            + self.bvh.memory_bytes()
    }

    /// The closest instance hit in (0, t_max): the instance and the hit in its prototype.
    pub fn intersect(&self, ray: &Ray, mut t_max: f32) -> Option<(u32, Hit)> {
        if self.is_empty() {
            return None;
        }
        let mut best = None;
        self.bvh
            .traverse::<false>(ray.o, ray.d, &mut t_max, |payload, t_max| {
                let (first, count) = Bvh4::leaf_range(payload);
                for k in first..first + count {
                    let (proto, r) = self.in_instance(k, ray);
                    if let Some(h) = proto.intersect(&r, *t_max) {
                        *t_max = h.t;
                        best = Some((k as u32, h));
                    }
                }
                false
            });
        best
    }

    /// True if any instance blocks the ray in (0, t_max).
    pub fn occluded(&self, ray: &Ray, mut t_max: f32) -> bool {
        if self.is_empty() {
            return false;
        }
        let mut blocked = false;
        self.bvh
            .traverse::<true>(ray.o, ray.d, &mut t_max, |payload, t_max| {
                let (first, count) = Bvh4::leaf_range(payload);
                blocked = (first..first + count).any(|k| {
                    let (proto, r) = self.in_instance(k, ray);
                    proto.occluded(&r, *t_max)
                });
                blocked
            });
        blocked
    }

    /// Instance `k`'s prototype and the ray in its space; the direction is not
    /// renormalised, so distances along it are world distances.
    #[inline]
    fn in_instance(&self, k: usize, ray: &Ray) -> (&Prototype, Ray) {
        let inst = &self.instances[k];
        let r = match &inst.motion {
            Some(motion) => to_instance(&motion.at(ray.time), ray),
            None => to_instance(&inst.world_from_instance, ray),
        };
        (&self.prototypes[inst.prototype as usize], r)
    }

    /// The world-space interaction of a hit found by [`Instances::intersect`].
    pub fn interaction(&self, instance: u32, ray: &Ray, h: &Hit) -> SurfaceInteraction {
        // A moving instance's transform is interpolated once for the ray and the surface.
        let inst = &self.instances[instance as usize];
        let moved;
        let m = match &inst.motion {
            Some(motion) => {
                moved = motion.at(ray.time);
                &moved
            }
            None => &inst.world_from_instance,
        };
        let proto = &self.prototypes[inst.prototype as usize];
        let r = to_instance(m, ray);
        let (mut s, info, light) = match &proto.deforming {
            Some((d, info)) => {
                let tri = h.prim;
                let light = info.area_light.map(|l| l + tri);
                (d.surface(tri as usize, ray.time, h.b1, h.b2), *info, light)
            }
            None => surface_of(
                &proto.shapes,
                &proto.accel,
                &proto.mesh_info,
                &proto.analytic_info,
                &r,
                h,
            ),
        };
        s.p = m.point(s.p);
        s.n = m.normal(s.n).normalize();
        let ns = m.normal(s.ns).normalize();
        // The shading normal stays on the geometric normal's side.
        s.ns = if ns.dot(s.n) < 0.0 { -ns } else { ns };
        s.dpdu = m.vector(s.dpdu);
        SurfaceInteraction {
            hit: s,
            t: h.t,
            wo: -ray.d,
            material: info.material,
            // Only the single-use prototypes of moving shapes carry area lights.
            area_light: light,
            media: info.media,
            source: DeferredHit {
                hit: *h,
                instance: Some(instance),
            },
        }
    }

    /// The shading differentials (in world space) of hit `h` on `instance` at world
    /// point `p`, for a ray at `time`.
    pub fn differentials(&self, instance: u32, h: &Hit, p: Vec3, time: f32) -> Differentials {
        let inst = &self.instances[instance as usize];
        let m = match &inst.motion {
            Some(motion) => motion.at(time),
            None => inst.world_from_instance,
        };
        let proto = &self.prototypes[inst.prototype as usize];
        let d = match &proto.deforming {
            Some((d, _)) => d.differentials(h.prim as usize, time, h.b1, h.b2),
            None => proto
                .shapes
                .differentials(h.shape, h.b1, h.b2, m.inverse().point(p)),
        };
        d.transformed(&m)
    }
}

/// `ray` in the space `world_from_instance` maps from, direction not renormalised.
#[inline]
fn to_instance(world_from_instance: &Transform, ray: &Ray) -> Ray {
    let m = &world_from_instance.m_inv;
    Ray {
        o: m.transform_point3(ray.o),
        d: m.transform_vector3(ray.d),
        time: ray.time,
    }
}
