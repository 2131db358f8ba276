//! Cameras: pbrt-v4's perspective and orthographic cameras (section 5.2). Camera space is
//! left-handed (+x right, +y up, +z forward); a perspective camera's field of view spans
//! the shorter image axis; an optional thin lens gives depth of field, parametrised as
//! pbrt's (lens radius, focal distance) or physically (`physical.rs`), with a circular,
//! polygonal or image aperture (`aperture.rs`); and pbrt-v4's realistic camera, a traced
//! lens system (`realistic.rs`, section 5.3); and pbrt-v4's spherical camera, which maps
//! the image to all directions around a point.

mod aperture;
mod physical;
pub mod realistic;

pub use aperture::{Aperture, ApertureImage, Polygon};
pub use physical::PhysicalLens;
pub use realistic::LensSystem;

use crate::geometry::{AnimatedTransform, Ray, Transform};
use crate::light::mapping::equal_area_square_to_sphere;
use crate::spectrum::SampledWavelengths;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::sync::Arc;

/// Film-plane and lens samples for one camera ray.
#[derive(Clone, Copy, Debug)]
pub struct CameraSample {
    /// Raster position in pixels (continuous; pixel (x, y) covers [x, x+1) x [y, y+1)).
    pub p_film: Vec2,
    pub p_lens: Vec2,
    pub time: f32,
}

/// A camera ray and the weight its radiance is multiplied by (1 for the projective
/// cameras; the film irradiance factor for the realistic camera).
#[derive(Clone, Copy, Debug)]
pub struct CameraRay {
    pub ray: Ray,
    pub weight: f32,
}

/// A point of the lens seen from a point of the scene ([`Camera::sample_wi`]).
#[derive(Clone, Copy, Debug)]
pub struct CameraWiSample {
    /// Unit direction from the scene point towards the lens point.
    pub wi: Vec3,
    /// Importance arriving along `wi` (pbrt-v4's `We`).
    pub we: f32,
    /// Where the ray from the lens point through the scene point lands on the film.
    pub p_raster: Vec2,
    /// Solid-angle density of `wi` at the scene point (pbrt-v4's convention for a
    /// pinhole: distance^2 / cos, as if the lens had unit area).
    pub pdf: f32,
    pub p_lens: Vec3,
}

/// How camera space maps to rays (pbrt-v4's `PerspectiveCamera` and
/// `OrthographicCamera`, sections 5.2.1 and 5.2.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    /// Rays leave the origin through the screen window on the z = 1 plane, which is
    /// scaled by tan(fov / 2).
    Perspective,
    /// Rays leave the screen window on the z = 0 plane along +z.
    Orthographic,
    /// pbrt-v4's `SphericalCamera`: rays leave the origin in every direction, the image
    /// being a map of the sphere of directions.
    Spherical(SphericalMapping),
}

/// How a spherical camera's image maps to directions (pbrt-v4's `"string mapping"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SphericalMapping {
    /// Clarberg's equal-area octahedral map of the (square) image (`"equalarea"`).
    EqualArea,
    /// Longitude along x (phi = 2 pi u), colatitude down y (theta = pi v)
    /// (`"equirectangular"`).
    EquiRectangular,
}

impl SphericalMapping {
    /// The camera-space direction of image point `uv` (in [0, 1]^2 from the top left,
    /// beyond it by the filter's margin), pbrt-v4's `SphericalCamera::GenerateRay`: the
    /// map's z axis is camera space's y (up), so the image's top is up.
    pub fn direction(self, uv: Vec2) -> Vec3 {
        let d = match self {
            SphericalMapping::EquiRectangular => {
                let (theta, phi) = (PI * uv.y, 2.0 * PI * uv.x);
                let (sin_t, cos_t) = theta.sin_cos();
                let (sin_p, cos_p) = phi.sin_cos();
                Vec3::new(sin_t * cos_p, sin_t * sin_p, cos_t)
            }
            SphericalMapping::EqualArea => equal_area_square_to_sphere(wrap_equal_area_square(uv)),
        };
        Vec3::new(d.x, d.z, d.y)
    }
}

/// pbrt-v4's `WrapEqualAreaSquare`: a point beyond the square's edge, folded back in
/// where the octahedral map continues across that edge.
fn wrap_equal_area_square(mut uv: Vec2) -> Vec2 {
    if uv.x < 0.0 {
        uv.x = -uv.x;
        uv.y = 1.0 - uv.y;
    } else if uv.x > 1.0 {
        uv.x = 2.0 - uv.x;
        uv.y = 1.0 - uv.y;
    }
    if uv.y < 0.0 {
        uv.x = 1.0 - uv.x;
        uv.y = -uv.y;
    } else if uv.y > 1.0 {
        uv.x = 1.0 - uv.x;
        uv.y = 2.0 - uv.y;
    }
    uv
}

/// A projective camera (perspective or orthographic) with an optional thin lens.
#[derive(Clone, Debug)]
pub struct Camera {
    pub world_from_camera: Transform,
    pub projection: Projection,
    resolution: (u32, u32),
    /// Screen window [x0, x1] x [y0, y1] in camera space: on the z = 1 plane and already
    /// scaled by tan(fov/2) for a perspective camera, on z = 0 for an orthographic one.
    window: [f32; 4],
    pub lens_radius: f32,
    pub focal_distance: f32,
    /// The lens opening's shape, scaled by `lens_radius`.
    pub aperture: Aperture,
    pub shutter_open: f32,
    pub shutter_close: f32,
    /// The keyframed world-from-camera transform of a moving camera (`world_from_camera`
    /// is then its first keyframe).
    pub motion: Option<Arc<AnimatedTransform>>,
    /// How far beyond the image (in pixels) film samples reach: the pixel filter's
    /// radius less half a pixel (set with the film). Importance ([`Camera::we`]) covers
    /// this margin too, as pbrt-v4's film sample bounds do, so that light tracing reaches
    /// the same film positions as camera samples.
    pub film_margin: Vec2,
    /// The traced lens system of a realistic camera (`projection` is then Perspective
    /// and `window` the paraxial pinhole equivalent, used only by `generate_ray`).
    pub realistic: Option<Arc<LensSystem>>,
}

impl Camera {
    /// A perspective camera; `screen` is pbrt's screen window ([-aspect, aspect] x
    /// [-1, 1] by default) and `fov_deg` spans its shorter side.
    pub fn perspective(
        world_from_camera: Transform,
        resolution: (u32, u32),
        fov_deg: f32,
        screen: [f32; 4],
        lens_radius: f32,
        focal_distance: f32,
    ) -> Self {
        let t = (fov_deg.to_radians() * 0.5).tan();
        Self::perspective_window(
            world_from_camera,
            resolution,
            screen.map(|v| v * t),
            lens_radius,
            focal_distance,
        )
    }

    /// A perspective camera whose screen window is given on the z = 1 plane directly
    /// (the tangents of the half-angles it spans).
    pub fn perspective_window(
        world_from_camera: Transform,
        resolution: (u32, u32),
        window: [f32; 4],
        lens_radius: f32,
        focal_distance: f32,
    ) -> Self {
        Self {
            world_from_camera,
            projection: Projection::Perspective,
            resolution,
            window,
            lens_radius,
            focal_distance,
            aperture: Aperture::Circle,
            shutter_open: 0.0,
            shutter_close: 1.0,
            motion: None,
            film_margin: Vec2::ZERO,
            realistic: None,
        }
    }

    /// A perspective thin-lens camera from a physical lens, for an image of `aspect`
    /// (width / height; see `PhysicalLens::frame_mm`).
    pub fn physical(
        world_from_camera: Transform,
        resolution: (u32, u32),
        lens: &PhysicalLens,
        aspect: f32,
    ) -> Self {
        Self::perspective_window(
            world_from_camera,
            resolution,
            lens.screen_window(aspect),
            lens.lens_radius(),
            lens.focus_distance,
        )
    }

    /// The screen window [x0, x1, y0, y1] (on z = 1 for a perspective camera).
    pub fn screen_window(&self) -> [f32; 4] {
        self.window
    }

    /// An orthographic camera; `screen` is the window in camera-space units.
    pub fn orthographic(
        world_from_camera: Transform,
        resolution: (u32, u32),
        screen: [f32; 4],
        lens_radius: f32,
        focal_distance: f32,
    ) -> Self {
        Self {
            world_from_camera,
            projection: Projection::Orthographic,
            resolution,
            window: screen,
            lens_radius,
            focal_distance,
            aperture: Aperture::Circle,
            shutter_open: 0.0,
            shutter_close: 1.0,
            motion: None,
            film_margin: Vec2::ZERO,
            realistic: None,
        }
    }

    /// pbrt-v4's spherical camera, at the origin of camera space.
    pub fn spherical(
        world_from_camera: Transform,
        resolution: (u32, u32),
        mapping: SphericalMapping,
    ) -> Self {
        Self {
            projection: Projection::Spherical(mapping),
            ..Self::orthographic(
                world_from_camera,
                resolution,
                Self::default_screen(resolution),
                0.0,
                1.0,
            )
        }
    }

    /// pbrt-v4's realistic camera with the focused `lens`. Its `generate_ray` is the
    /// paraxial pinhole equivalent (the film seen from the film-side principal plane at
    /// the design wavelength); rendering uses `sample_ray`.
    pub fn realistic(
        world_from_camera: Transform,
        resolution: (u32, u32),
        lens: Arc<LensSystem>,
    ) -> Self {
        let half = lens.film_half_extent();
        let v = lens
            .thick_lens(realistic::DESIGN_WAVELENGTH)
            .map_or(lens.rear_z(), |t| t.film.principal);
        let (hx, hy) = ((half.x / v) as f32, (half.y / v) as f32);
        let mut c =
            Self::perspective_window(world_from_camera, resolution, [-hx, hx, -hy, hy], 0.0, 1.0);
        c.realistic = Some(lens);
        c
    }

    /// pbrt's default screen window for a film of the given size.
    pub fn default_screen(resolution: (u32, u32)) -> [f32; 4] {
        let aspect = resolution.0 as f32 / resolution.1 as f32;
        if aspect > 1.0 {
            [-aspect, aspect, -1.0, 1.0]
        } else {
            [-1.0, 1.0, -1.0 / aspect, 1.0 / aspect]
        }
    }

    /// The full film resolution the framing is defined on.
    pub fn resolution(&self) -> (u32, u32) {
        self.resolution
    }

    /// The camera ray for a film sample with its weight; `None` if the lens blocks it. A
    /// dispersive realistic lens traces the hero wavelength and terminates the others.
    #[inline]
    pub fn sample_ray(
        &self,
        s: &CameraSample,
        lambda: &mut SampledWavelengths,
    ) -> Option<CameraRay> {
        let Some(lens) = &self.realistic else {
            return Some(CameraRay {
                ray: self.generate_ray(s),
                weight: 1.0,
            });
        };
        let l = if lens.is_dispersive() {
            lambda.terminate_secondary();
            lambda.lambda()[0]
        } else {
            realistic::DESIGN_WAVELENGTH
        };
        let (o, d, weight) = lens.generate(s.p_film, s.p_lens, l)?;
        let time = self.shutter_open + s.time * (self.shutter_close - self.shutter_open);
        Some(CameraRay {
            ray: self.to_world(o, d, time),
            weight,
        })
    }

    /// The world-space ray through a film sample (normalised direction), for the
    /// projective cameras (a realistic camera's paraxial pinhole equivalent).
    #[inline]
    pub fn generate_ray(&self, s: &CameraSample) -> Ray {
        let [x0, x1, y0, y1] = self.window;
        let fx = s.p_film.x / self.resolution.0 as f32;
        let fy = s.p_film.y / self.resolution.1 as f32;
        // Raster y grows downwards, screen y upwards.
        let (sx, sy) = (x0 + fx * (x1 - x0), y1 - fy * (y1 - y0));
        let time = self.shutter_open + s.time * (self.shutter_close - self.shutter_open);
        let (mut o, mut d) = match self.projection {
            Projection::Perspective => (Vec3::ZERO, Vec3::new(sx, sy, 1.0)),
            Projection::Orthographic => (Vec3::new(sx, sy, 0.0), Vec3::Z),
            // No lens (lens_radius is 0).
            Projection::Spherical(m) => (Vec3::ZERO, m.direction(Vec2::new(fx, fy))),
        };
        if self.lens_radius > 0.0 {
            // Every ray through this film point meets the others on the plane of focus,
            // z = focal_distance in camera space; d.z = 1 for both projections.
            let lens = self.lens_radius * self.aperture.sample(s.p_lens);
            let p_focus = o + d * self.focal_distance;
            o = Vec3::new(o.x + lens.x, o.y + lens.y, 0.0);
            d = p_focus - o;
        }
        self.to_world(o, d, time)
    }

    /// Whether the camera's importance ([`Camera::we`], [`Camera::sample_wi`]) is
    /// available, as pbrt-v4 has it: a perspective camera with a pinhole or a circular
    /// thin lens (not the orthographic or realistic cameras, nor shaped apertures).
    pub fn has_importance(&self) -> bool {
        self.projection == Projection::Perspective
            && self.realistic.is_none()
            && (self.lens_radius == 0.0 || matches!(self.aperture, Aperture::Circle))
    }

    /// pbrt-v4's `PerspectiveCamera::We` (PBR book 4th ed. section 16.1.1): the
    /// importance a world-space ray leaving a point of the lens carries, normalised so
    /// that its integral over the lens area and the directions towards the film,
    /// weighted by cos(theta), is 1, with the raster position the ray images to; `None`
    /// off the film (beyond `film_margin`) or behind the camera. Only for cameras with [`Camera::has_importance`].
    pub fn we(&self, ray: &Ray) -> Option<(f32, Vec2)> {
        self.with_world_from_camera(ray.time, |t| self.we_from(t, ray))
    }

    /// `we` with the world-from-camera transform at the ray's time given.
    fn we_from(&self, world_from_camera: &Transform, ray: &Ray) -> Option<(f32, Vec2)> {
        debug_assert!(self.has_importance());
        let camera_from_world = world_from_camera.inverse();
        let o = camera_from_world.point(ray.o);
        let d = camera_from_world.vector(ray.d).normalize_or_zero();
        let cos = d.z;
        if cos <= 0.0 {
            return None;
        }
        // Where the ray meets the plane of focus (z = 1 for a pinhole), and that point
        // seen from the lens centre on the z = 1 plane: the screen position.
        let z_focus = if self.lens_radius > 0.0 {
            self.focal_distance
        } else {
            1.0
        };
        let p_focus = o + d * ((z_focus - o.z) / cos);
        let (sx, sy) = (p_focus.x / z_focus, p_focus.y / z_focus);
        let [x0, x1, y0, y1] = self.window;
        let raster = Vec2::new(
            (sx - x0) / (x1 - x0) * self.resolution.0 as f32,
            (y1 - sy) / (y1 - y0) * self.resolution.1 as f32,
        );
        let (w, h) = (self.resolution.0 as f32, self.resolution.1 as f32);
        let m = self.film_margin;
        if !(raster.x >= -m.x && raster.x < w + m.x && raster.y >= -m.y && raster.y < h + m.y) {
            return None;
        }
        let area = ((x1 - x0) * (y1 - y0)).abs();
        let cos2 = cos * cos;
        Some((1.0 / (area * self.lens_area() * cos2 * cos2), raster))
    }

    /// pbrt-v4's `PerspectiveCamera::SampleWi`: a point of the lens seen from the
    /// world-space point `p_ref` at `time`, from `u`, with the importance arriving along
    /// it and its solid-angle density at `p_ref`. Only for cameras with
    /// [`Camera::has_importance`].
    pub fn sample_wi(&self, p_ref: Vec3, u: Vec2, time: f32) -> Option<CameraWiSample> {
        self.with_world_from_camera(time, |t| self.sample_wi_from(t, p_ref, u, time))
    }

    /// `sample_wi` with the world-from-camera transform at `time` given.
    fn sample_wi_from(
        &self,
        world_from_camera: &Transform,
        p_ref: Vec3,
        u: Vec2,
        time: f32,
    ) -> Option<CameraWiSample> {
        let lens = self.lens_radius * self.aperture.sample(u);
        let p_lens = world_from_camera.point(Vec3::new(lens.x, lens.y, 0.0));
        let n_lens = world_from_camera.vector(Vec3::Z).normalize_or_zero();
        let to_lens = p_lens - p_ref;
        let dist2 = to_lens.length_squared();
        if dist2 == 0.0 {
            return None;
        }
        let wi = to_lens / dist2.sqrt();
        let cos = n_lens.dot(wi).abs();
        if cos == 0.0 {
            return None;
        }
        let (we, p_raster) = self.we_from(
            world_from_camera,
            &Ray {
                o: p_lens,
                d: -wi,
                time,
            },
        )?;
        Some(CameraWiSample {
            wi,
            we,
            p_raster,
            pdf: dist2 / (cos * self.lens_area()),
            p_lens,
        })
    }

    /// The lens's area (1 for a pinhole, pbrt-v4's convention).
    fn lens_area(&self) -> f32 {
        if self.lens_radius > 0.0 {
            std::f32::consts::PI * self.lens_radius * self.lens_radius
        } else {
            1.0
        }
    }

    /// The world-from-camera transform at `time`.
    /// Calls `f` with the world-from-camera transform at `time` (interpolated once for
    /// a moving camera, borrowed otherwise).
    #[inline]
    fn with_world_from_camera<R>(&self, time: f32, f: impl FnOnce(&Transform) -> R) -> R {
        match &self.motion {
            Some(m) => f(&m.at(time)),
            None => f(&self.world_from_camera),
        }
    }

    /// A camera-space ray at `time` in world space.
    #[inline]
    fn to_world(&self, o: Vec3, d: Vec3, time: f32) -> Ray {
        self.with_world_from_camera(time, |t| Ray {
            o: t.point(o),
            d: t.vector(d).normalize(),
            time,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fov_spans_the_shorter_axis() {
        let c = Camera::perspective(
            Transform::IDENTITY,
            (200, 100),
            90.0,
            Camera::default_screen((200, 100)),
            0.0,
            1.0,
        );
        // Top edge centre: 45 degrees up.
        let r = c.generate_ray(&CameraSample {
            p_film: Vec2::new(100.0, 0.0),
            p_lens: Vec2::ZERO,
            time: 0.0,
        });
        assert!((r.d.y / r.d.z - 1.0).abs() < 1e-5);
        // Left edge centre: x = -aspect.
        let r = c.generate_ray(&CameraSample {
            p_film: Vec2::new(0.0, 50.0),
            p_lens: Vec2::ZERO,
            time: 0.0,
        });
        assert!((r.d.x / r.d.z + 2.0).abs() < 1e-5);
    }

    #[test]
    fn thin_lens_rays_meet_on_the_focal_plane() {
        let c = Camera::perspective(
            Transform::IDENTITY,
            (64, 64),
            40.0,
            Camera::default_screen((64, 64)),
            0.1,
            3.0,
        );
        let mut pts = Vec::new();
        for lens in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.9, 0.7),
            Vec2::new(0.5, 0.5),
        ] {
            let r = c.generate_ray(&CameraSample {
                p_film: Vec2::new(10.0, 20.0),
                p_lens: lens,
                time: 0.0,
            });
            let t = (3.0 - r.o.z) / r.d.z;
            pts.push(r.at(t));
        }
        assert!((pts[0] - pts[1]).length() < 1e-4 && (pts[0] - pts[2]).length() < 1e-4);
    }

    fn importance_cameras() -> Vec<Camera> {
        // pbrt scenes mirror x (Scale -1 1 1) before a LookAt; the importance must not care.
        let look = Transform::look_at(Vec3::new(0.5, 1.0, -3.0), Vec3::new(0.0, 0.2, 0.0), Vec3::Y)
            .unwrap()
            .inverse();
        let mirrored = look.compose(&Transform::scale(Vec3::new(-1.0, 1.0, 1.0)).unwrap());
        let mut cams = Vec::new();
        for t in [look, mirrored] {
            for (lens, focus) in [(0.0, 1.0), (0.15, 2.5)] {
                cams.push(Camera::perspective(
                    t,
                    (120, 80),
                    35.0,
                    Camera::default_screen((120, 80)),
                    lens,
                    focus,
                ));
            }
        }
        cams
    }

    #[test]
    fn importance_finds_the_raster_point_of_camera_rays() {
        let mut rng = crate::sampling::Pcg32::new(1, 2);
        for c in importance_cameras() {
            assert!(c.has_importance());
            for _ in 0..2000 {
                let s = CameraSample {
                    p_film: Vec2::new(rng.uniform() * 120.0, rng.uniform() * 80.0),
                    p_lens: Vec2::new(rng.uniform(), rng.uniform()),
                    time: 0.0,
                };
                let r = c.generate_ray(&s);
                let (we, raster) = c.we(&r).expect("a camera ray has importance");
                assert!(we > 0.0);
                assert!((raster - s.p_film).length() < 2e-3, "{raster} {}", s.p_film);
            }
            // Backwards rays carry none.
            let r = c.generate_ray(&CameraSample {
                p_film: Vec2::new(60.0, 40.0),
                p_lens: Vec2::splat(0.5),
                time: 0.0,
            });
            assert!(c.we(&Ray { d: -r.d, ..r }).is_none());
        }
    }

    /// pbrt-v4's normalisation: the integral of We cos(theta) over the lens area and all
    /// directions is 1. Uniform directions over the sphere (and lens points by area);
    /// the tolerance is 4 standard errors of the estimate, measured from its samples.
    #[test]
    fn importance_integrates_to_one() {
        let mut rng = crate::sampling::Pcg32::new(3, 4);
        for c in importance_cameras() {
            let wfc = c.world_from_camera;
            let n = 400_000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let u = Vec2::new(rng.uniform(), rng.uniform());
                let lens = c.lens_radius * crate::sampling::warp::sample_uniform_disk_concentric(u);
                let o = wfc.point(Vec3::new(lens.x, lens.y, 0.0));
                let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(
                    rng.uniform(),
                    rng.uniform(),
                ));
                let d = wfc.vector(d).normalize();
                let v = match c.we(&Ray { o, d, time: 0.0 }) {
                    Some((we, _)) => {
                        let cos = wfc.vector(Vec3::Z).normalize().dot(d);
                        (we * cos) as f64 * 4.0 * std::f64::consts::PI * c.lens_area() as f64
                    }
                    None => 0.0,
                };
                sum += v;
                sum2 += v * v;
            }
            let mean = sum / n as f64;
            let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
            assert!((mean - 1.0).abs() < 4.0 * se, "mean {mean} se {se}");
        }
    }

    #[test]
    fn sampled_lens_points_image_the_reference_point() {
        let mut rng = crate::sampling::Pcg32::new(5, 6);
        for c in importance_cameras() {
            let mut seen = 0;
            for _ in 0..2000 {
                // Points around the look-at target, most of them in view.
                let p = Vec3::new(
                    rng.uniform() * 2.0 - 1.0,
                    rng.uniform() * 1.4 - 0.5,
                    rng.uniform() * 2.0 - 1.0,
                );
                let u = Vec2::new(rng.uniform(), rng.uniform());
                let Some(s) = c.sample_wi(p, u, 0.0) else {
                    continue;
                };
                seen += 1;
                assert!((s.p_lens + -s.wi * (s.p_lens - p).length() - p).length() < 1e-4);
                // The camera ray through that raster point and lens sample passes p.
                let r = c.generate_ray(&CameraSample {
                    p_film: s.p_raster,
                    p_lens: u,
                    time: 0.0,
                });
                assert!((r.o - s.p_lens).length() < 1e-4);
                let t = (p - r.o).dot(r.d);
                assert!(
                    (r.at(t) - p).length() < 1e-3 * t.max(1.0),
                    "{} vs {p}",
                    r.at(t)
                );
            }
            assert!(seen > 500, "{seen}");
        }
    }

    /// `sample_wi`'s density is a solid-angle density: the mean of 1 / pdf over lens
    /// samples is the solid angle of the lens seen from the point, here on the axis at
    /// distance d: 2 pi (1 - d / sqrt(d^2 + r^2)).
    #[test]
    fn lens_sampling_density_is_per_solid_angle() {
        for c in importance_cameras()
            .into_iter()
            .filter(|c| c.lens_radius > 0.0)
        {
            let wfc = c.world_from_camera;
            let d = 0.4;
            let p = wfc.point(Vec3::new(0.0, 0.0, d));
            let n = 64;
            let mut sum = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                    let s = c.sample_wi(p, u, 0.0).expect("the axis point is in view");
                    sum += 1.0 / s.pdf as f64;
                }
            }
            let r = c.lens_radius as f64;
            let want = 2.0
                * std::f64::consts::PI
                * (1.0 - d as f64 / (d as f64 * d as f64 + r * r).sqrt());
            let got = sum / (n * n) as f64;
            assert!((got / want - 1.0).abs() < 2e-3, "{got} vs {want}");
        }
    }

    /// A moving camera images its rays by the transform at the ray's time, and film
    /// samples up to `film_margin` beyond the image keep their importance.
    #[test]
    fn importance_follows_camera_motion_and_the_film_margin() {
        let a = Transform::look_at(Vec3::new(0.0, 0.0, -3.0), Vec3::ZERO, Vec3::Y)
            .unwrap()
            .inverse();
        let b = Transform::look_at(Vec3::new(1.0, 0.5, -3.0), Vec3::new(0.3, 0.0, 0.0), Vec3::Y)
            .unwrap()
            .inverse();
        let mut c = Camera::perspective(
            a,
            (64, 48),
            40.0,
            Camera::default_screen((64, 48)),
            0.1,
            2.0,
        );
        c.motion = Some(Arc::new(AnimatedTransform::new(&[0.0, 1.0], &[a, b])));
        c.film_margin = Vec2::splat(1.0);
        let mut rng = crate::sampling::Pcg32::new(8, 9);
        for _ in 0..1000 {
            let s = CameraSample {
                p_film: Vec2::new(rng.uniform() * 66.0 - 1.0, rng.uniform() * 50.0 - 1.0),
                p_lens: Vec2::new(rng.uniform(), rng.uniform()),
                time: rng.uniform(),
            };
            let r = c.generate_ray(&s);
            let (_, raster) = c.we(&r).expect("within the margin");
            assert!((raster - s.p_film).length() < 2e-3, "{raster} {}", s.p_film);
        }
        let r = c.generate_ray(&CameraSample {
            p_film: Vec2::new(-1.5, 10.0),
            p_lens: Vec2::splat(0.5),
            time: 0.3,
        });
        assert!(c.we(&r).is_none());
    }
}
