//! Scenes: the pbrt-v4 reader (`pbrt`), the builder that turns a parsed description into
//! render objects (`builder`), and the render-ready `Scene` itself.

pub mod builder;
pub mod error;
pub mod info;
pub mod instance;
pub mod pbrt;

pub use error::{Loc, SceneError, SceneResult, Warning};

use crate::accel::{Accel, Hit};
use crate::camera::Camera;
use crate::film::{Filter, SpectralFilmSettings};
use crate::geometry::Ray;
use crate::light::{Light, PowerLightSampler, VolumeLight};
use crate::material::Material;
use crate::medium::{Medium, MediumId, MediumInterface, MediumModel};
use crate::sampling::SamplerKind;
use crate::shape::{Differentials, ShapeRef, Shapes, SurfaceHit};
use glam::Vec3;
use instance::Instances;
use std::path::PathBuf;

/// What each shape entity is made of and whether it emits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShapeInfo {
    pub material: u32,
    /// Index of the entity's first area light (one light per triangle for meshes).
    pub area_light: Option<u32>,
    /// The media inside and outside (4 bytes per entity, not per triangle).
    pub media: MediumInterface,
}

/// The light transport algorithm a scene is rendered with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Surfaces only (`integrator::path`).
    #[default]
    Path,
    /// Surfaces and participating media (`integrator::volpath`).
    VolPath,
    /// Light tracing, paths from the lights splatted onto the film
    /// (`integrator::lightpath`).
    LightPath,
    /// Stochastic progressive photon mapping, on surfaces and in media
    /// (`integrator::photon::sppm`).
    Sppm,
    /// The classic two-pass photon map (prism's "photonmap"; the same module).
    PhotonMap,
    /// Single scattering in media marched through a precomputed light map (prism's
    /// "volmap", `integrator::volmap`).
    VolMap,
}

/// Output and sampling settings (pbrt's Film, Sampler and Integrator directives).
#[derive(Clone, Debug)]
pub struct RenderSettings {
    pub resolution: (u32, u32),
    /// The pixels rendered, `[x0, y0, x1, y1)` within the full resolution (pbrt-v4's
    /// Film "cropwindow" / "pixelbounds"); the output image has their size.
    pub pixel_bounds: [u32; 4],
    pub filename: PathBuf,
    pub filter: Filter,
    pub sampler: SamplerKind,
    pub spp: u32,
    pub seed: u64,
    pub integrator: IntegratorKind,
    pub max_depth: u32,
    pub regularize: bool,
    /// Emissive media are sampled as lights by `volpath` (prism's `"bool volumelights"`
    /// integrator parameter; on by default).
    pub volume_lights: bool,
    /// pbrt's Film "maxcomponentvalue": clamp of each sample's RGB.
    pub max_component: f32,
    /// ISO / 100 * exposure time, pbrt-v4's imaging ratio.
    pub exposure: f32,
    /// Mitsuba-style reconstruction (prism's `Film "rgb" "bool splat"`): every sample adds
    /// to all pixels its filter reaches, instead of pbrt-v4's filter importance sampling.
    pub splat: bool,
    /// `Film "spectral"`: wavelength buckets beside RGB (and uniform wavelength sampling).
    pub spectral: Option<SpectralFilmSettings>,
    /// Render with the wavefront form of the path tracer where it covers the scene
    /// (`integrator::wavefront`; the same estimator). On by default; the command
    /// line's `--scalar` turns it off.
    pub wavefront: bool,
    /// Photon counts, radius and seed of "sppm" and "photonmap".
    pub photon: crate::integrator::photon::sppm::PhotonSettings,
    /// The light map's resolution and the march's step ("volmap").
    pub volmap: crate::integrator::volmap::VolMapSettings,
}

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    pub shapes: Shapes,
    pub accel: Accel,
    pub mesh_info: Vec<ShapeInfo>,
    /// Per entry of `shapes.analytic`.
    pub analytic_info: Vec<ShapeInfo>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// Indices of the lights at infinity, which rays leaving the scene see.
    pub infinite_lights: Vec<u32>,
    pub light_sampler: PowerLightSampler,
    /// Object instances (`ObjectInstance`), beside the world's own shapes.
    pub instances: Instances,
    pub camera: Camera,
    pub settings: RenderSettings,
    /// Participating media; `MediumId(i)` is `media[i - 1]`.
    pub media: Vec<Medium>,
    /// The medium the camera sits in.
    pub camera_medium: MediumId,
    /// Per medium (`media[i]`), the index of its volume light in `lights`, or
    /// `NO_LIGHT`.
    pub volume_light_of: Vec<u32>,
    /// Per light, the medium a `LightSource` sits in (vacuum for area and volume
    /// lights, whose media come from their shape or are their own): where photons
    /// from it start.
    pub light_media: Vec<MediumId>,
    /// The volumetric light maps ("volmap"), built by the first render that needs them.
    pub volmap: std::sync::OnceLock<crate::integrator::volmap::VolMaps>,
}

/// No volume light (`Scene::volume_light_of`).
pub const NO_LIGHT: u32 = u32::MAX;

/// A ray's closest hit whose interaction is not computed yet.
#[derive(Clone, Copy, Debug)]
pub struct DeferredHit {
    pub hit: Hit,
    /// The object instance hit, if not the world's own geometry.
    instance: Option<u32>,
}

/// What a shadow ray meets first (`Scene::intersect_shadow`).
#[derive(Clone, Copy, Debug)]
pub enum ShadowHit {
    None,
    /// An opaque surface (its material is neither an interface nor a mix).
    Blocked,
    /// A surface that may only bound media (the caller resolves its material).
    Surface(SurfaceInteraction),
}

/// A ray's hit, with what is needed to shade it.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    pub hit: SurfaceHit,
    pub t: f32,
    pub wo: Vec3,
    pub material: u32,
    pub area_light: Option<u32>,
    /// The media on both sides of the surface.
    pub media: MediumInterface,
    /// The hit it was made from, for what only some materials need
    /// ([`Scene::differentials`]).
    pub source: DeferredHit,
}

impl RenderSettings {
    /// Size of the output image: the pixel bounds' extent.
    pub fn image_size(&self) -> (u32, u32) {
        let [x0, y0, x1, y1] = self.pixel_bounds;
        (x1 - x0, y1 - y0)
    }
}

impl Scene {
    /// Assembles a scene, building the acceleration structure and light sampler.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        shapes: Shapes,
        mesh_info: Vec<ShapeInfo>,
        analytic_info: Vec<ShapeInfo>,
        materials: Vec<Material>,
        mut lights: Vec<Light>,
        instances: Instances,
        camera: Camera,
        settings: RenderSettings,
    ) -> Self {
        let accel = Accel::build(&shapes);
        // Lights that reach infinitely far (distant, infinite) need the whole world's
        // bounding sphere for their power.
        let bounds = accel.bounds().union(instances.bounds());
        for l in &mut lights {
            l.preprocess(&bounds);
        }
        let infinite_lights = (0..lights.len() as u32)
            .filter(|&i| lights[i as usize].is_infinite())
            .collect();
        let light_sampler = PowerLightSampler::new(&lights);
        Self {
            shapes,
            accel,
            mesh_info,
            analytic_info,
            materials,
            lights,
            infinite_lights,
            light_sampler,
            instances,
            camera,
            settings,
            media: Vec::new(),
            camera_medium: MediumId::VACUUM,
            volume_light_of: Vec::new(),
            light_media: Vec::new(),
            volmap: std::sync::OnceLock::new(),
        }
    }

    /// Installs the scene's media and the camera's medium, and (with
    /// `settings.volume_lights`) a volume light for each emissive medium with bounds: a
    /// grid medium over its box; a homogeneous medium over the bounding box of the shapes
    /// it is inside of, if it is outside of none and the camera is not in it (otherwise
    /// it may fill unbounded space, and only paths find its emission). The light sampler
    /// is rebuilt with them.
    pub fn set_media(&mut self, media: Vec<Medium>, camera_medium: MediumId) {
        self.media = media;
        self.camera_medium = camera_medium;
        self.volume_light_of = vec![NO_LIGHT; self.media.len()];
        if !self.settings.volume_lights {
            return;
        }
        let mut added = false;
        for i in 0..self.media.len() {
            let id = MediumId(i as u16 + 1);
            let m = &self.media[i];
            if !m.is_emissive() {
                continue;
            }
            let region = match m {
                Medium::Homogeneous(_) => self.enclosing_box(id).map(|t| (t, glam::IVec3::ONE)),
                _ => m.emission_region(),
            };
            let Some((world_from_unit, res)) = region else {
                continue;
            };
            if let Some(vl) = VolumeLight::new(id, m, world_from_unit, res) {
                self.volume_light_of[i] = self.lights.len() as u32;
                self.lights.push(Light::Volume(std::sync::Arc::new(vl)));
                added = true;
            }
        }
        if added {
            self.light_sampler = PowerLightSampler::new(&self.lights);
        }
    }

    /// The world box (as the image of the unit cube) of the shapes that have medium `id`
    /// inside, if the medium is bounded by them: no shape has it outside and the camera
    /// is not in it.
    fn enclosing_box(&self, id: MediumId) -> Option<crate::geometry::Transform> {
        use crate::geometry::{Bounds3, Transform};
        if self.camera_medium == id {
            return None;
        }
        let mut b: Option<Bounds3> = None;
        let mut add = |x: Bounds3| b = Some(b.map_or(x, |a| a.union(x)));
        for (k, info) in self.mesh_info.iter().enumerate() {
            if info.media.outside == id && info.media.inside != id {
                return None;
            }
            if info.media.inside == id && info.media.outside != id {
                for &p in &self.shapes.meshes[k].p {
                    add(Bounds3::from_point(p));
                }
            }
        }
        for (k, info) in self.analytic_info.iter().enumerate() {
            if info.media.outside == id && info.media.inside != id {
                return None;
            }
            if info.media.inside == id && info.media.outside != id {
                add(self.shapes.analytic[k].bounds());
            }
        }
        let b = b?;
        let scale = Transform::scale(b.max - b.min)?;
        Some(Transform::translate(b.min).compose(&scale))
    }

    /// The medium of an id, `None` for vacuum.
    #[inline]
    pub fn medium(&self, id: MediumId) -> Option<&Medium> {
        id.index().map(|i| &self.media[i])
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<SurfaceInteraction> {
        let hit = self.accel.intersect(&self.shapes, ray, t_max);
        if !self.instances.is_empty() {
            let t = hit.map_or(t_max, |h| h.t);
            if let Some((i, h)) = self.instances.intersect(ray, t) {
                return Some(self.instances.interaction(i, ray, &h));
            }
        }
        hit.map(|h| self.interaction(ray, &h))
    }

    /// The closest hit along `ray` without its surface interaction, which
    /// [`Scene::interaction_at`] computes when it is needed (in a medium the ray usually
    /// scatters before it gets there).
    #[inline]
    pub fn intersect_deferred(&self, ray: &Ray, t_max: f32) -> Option<DeferredHit> {
        let hit = self.accel.intersect(&self.shapes, ray, t_max);
        if !self.instances.is_empty() {
            let t = hit.map_or(t_max, |h| h.t);
            if let Some((i, h)) = self.instances.intersect(ray, t) {
                return Some(DeferredHit {
                    hit: h,
                    instance: Some(i),
                });
            }
        }
        hit.map(|h| DeferredHit {
            hit: h,
            instance: None,
        })
    }

    /// The interaction of a hit of [`Scene::intersect_deferred`] for the same ray.
    #[inline]
    pub fn interaction_at(&self, ray: &Ray, h: &DeferredHit) -> SurfaceInteraction {
        match h.instance {
            Some(i) => self.instances.interaction(i, ray, &h.hit),
            None => self.interaction(ray, &h.hit),
        }
    }

    /// The closest hit of a shadow ray that may cross surfaces which only bound media:
    /// `Blocked` by any other surface, without computing its interaction (the common
    /// case); the interaction only for a possible interface.
    #[inline]
    pub fn intersect_shadow(&self, ray: &Ray, t_max: f32) -> ShadowHit {
        let hit = self.accel.intersect(&self.shapes, ray, t_max);
        if !self.instances.is_empty() {
            let t = hit.map_or(t_max, |h| h.t);
            if let Some((i, h)) = self.instances.intersect(ray, t) {
                return ShadowHit::Surface(self.instances.interaction(i, ray, &h));
            }
        }
        let Some(h) = hit else {
            return ShadowHit::None;
        };
        let material = match h.shape {
            ShapeRef::Triangle { mesh, .. } => self.mesh_info[mesh as usize].material,
            ShapeRef::Analytic(i) => self.analytic_info[i as usize].material,
        };
        match self.materials[material as usize] {
            Material::Interface | Material::Mix(_) => ShadowHit::Surface(self.interaction(ray, &h)),
            _ => ShadowHit::Blocked,
        }
    }

    /// pbrt-v4's shading differentials (dp/du, dp/dv, dn/du, dn/dv, in world space) at
    /// `si`, made by a ray at `time`: bump mapping needs them, so they are computed
    /// only then.
    pub fn differentials(&self, si: &SurfaceInteraction, time: f32) -> Differentials {
        let h = &si.source.hit;
        match si.source.instance {
            None => self.shapes.differentials(h.shape, h.b1, h.b2, si.hit.p),
            Some(i) => self.instances.differentials(i, h, si.hit.p, time),
        }
    }

    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.accel.occluded(&self.shapes, ray, t_max) || self.instances.occluded(ray, t_max)
    }

    fn interaction(&self, ray: &Ray, h: &Hit) -> SurfaceInteraction {
        // Every ray prism traces carries a unit direction.
        let make = |hit, info: ShapeInfo, area_light| SurfaceInteraction {
            hit,
            t: h.t,
            wo: -ray.d,
            material: info.material,
            area_light,
            media: info.media,
            source: DeferredHit {
                hit: *h,
                instance: None,
            },
        };
        // One construction per kind of shape, so the triangle's surface data goes from
        // registers to the result: merged with the analytic arm's first, it would land
        // in a temporary, and copying that with wide loads of the narrow stores that
        // just wrote it stalls store forwarding (a fifth of this function's `perf` samples).
        match h.shape {
            ShapeRef::Triangle { mesh, tri } => {
                let (hit, info, light) =
                    triangle_surface(&self.shapes, &self.accel, &self.mesh_info, mesh, tri, h);
                make(hit, info, light)
            }
            ShapeRef::Analytic(i) => {
                let (hit, info, light) =
                    analytic_surface(&self.shapes, &self.analytic_info, i, ray, h);
                make(hit, info, light)
            }
        }
    }

    /// Bytes held by the geometry and the hierarchies (an estimate from array lengths;
    /// materials, lights and textures are not counted).
    pub fn memory_bytes(&self) -> usize {
        self.shapes.memory_bytes() + self.accel.memory_bytes() + self.instances.memory_bytes()
    }
}

/// The surface a hit found in `accel` over `shapes` lands on, what it is made of, and its
/// area light. (`Scene::interaction` dispatches on the shape kind itself, so that each
/// arm builds its interaction in place.)
#[inline(always)]
pub(crate) fn surface_of(
    shapes: &Shapes,
    accel: &Accel,
    mesh_info: &[ShapeInfo],
    analytic_info: &[ShapeInfo],
    ray: &Ray,
    h: &Hit,
) -> (SurfaceHit, ShapeInfo, Option<u32>) {
    match h.shape {
        ShapeRef::Triangle { mesh, tri } => {
            triangle_surface(shapes, accel, mesh_info, mesh, tri, h)
        }
        ShapeRef::Analytic(i) => analytic_surface(shapes, analytic_info, i, ray, h),
    }
}

/// [`surface_of`] for a triangle.
#[inline(always)]
fn triangle_surface(
    shapes: &Shapes,
    accel: &Accel,
    mesh_info: &[ShapeInfo],
    mesh: u32,
    tri: u32,
    h: &Hit,
) -> (SurfaceHit, ShapeInfo, Option<u32>) {
    let info = mesh_info[mesh as usize];
    let m = &shapes.meshes[mesh as usize];
    let v = accel
        .triangle_vertices(h.prim)
        .unwrap_or_else(|| m.vertices(tri as usize));
    let s = m.surface_with_vertices(tri as usize, v, h.b1, h.b2);
    (s, info, info.area_light.map(|l| l + tri))
}

/// [`surface_of`] for an analytic shape (rare, so out of line).
#[inline(never)]
fn analytic_surface(
    shapes: &Shapes,
    analytic_info: &[ShapeInfo],
    i: u32,
    ray: &Ray,
    h: &Hit,
) -> (SurfaceHit, ShapeInfo, Option<u32>) {
    let info = analytic_info[i as usize];
    (
        shapes.analytic[i as usize].surface(ray.at(h.t)),
        info,
        info.area_light,
    )
}
