//! Sampling rays of emitted light (pbrt-v4's `Light::SampleLe` and `PDF_Le`, PBR book
//! 4th ed. sections 12.2-12.5): the start of a light path for light tracing and photon
//! emission. A sample is a point on the light and a direction, with the densities of
//! both; `l * |cos| / (pdf_pos * pdf_dir)` (the cosine with the light's normal, 1 for
//! point and distant lights) estimates the light's power `Light::phi`.
//!
//! Point lights emit uniformly over the sphere, spot lights uniformly within their outer
//! cone (the falloff stays in `l`, as pbrt-v4), distant lights along parallel rays
//! through a disk that covers the scene's bounding sphere, and diffuse area lights from
//! a point uniform by area in a cosine-distributed direction (either side, each half of
//! the time, for two-sided emitters). Lights at infinity send parallel rays through a
//! disk of the scene's bounding sphere, as distant lights do, in a direction sampled
//! from their own distribution (uniform over the sphere, or the environment map's
//! light-sampling distribution), pbrt-v4's `SampleLe` for them. Moving lights and
//! emissive media are not sampled here (`sample_le` returns `None` for them; the photon
//! tracer emits from media itself, `integrator::photon`).

use super::{DiffuseAreaLight, DistantLight, Light, PointLight, SpotLight};
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::{Frame, Ray};
use crate::sampling::warp::{
    cosine_hemisphere_pdf, sample_cosine_hemisphere, sample_uniform_cone,
    sample_uniform_disk_concentric, sample_uniform_sphere, uniform_cone_pdf, uniform_sphere_pdf,
};
use crate::shape::Shapes;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// A sampled ray of emitted light.
#[derive(Clone, Copy, Debug)]
pub struct LightLeSample {
    /// Leaves the light (offset off an area light's surface), unit direction.
    pub ray: Ray,
    /// Emitted radiance (area and distant lights) or intensity (point and spot lights)
    /// along the ray.
    pub l: SampledSpectrum,
    /// Density of the ray's origin: by area for area and distant lights, 1 for a point.
    pub pdf_pos: f32,
    /// Solid-angle density of the direction (1 for a distant light).
    pub pdf_dir: f32,
    /// The emitting surface's normal (zero for point and distant lights).
    pub n: Vec3,
    /// The point on the light (the ray's origin before its offset off a surface).
    pub p: Vec3,
}

impl LightLeSample {
    /// `l |cos| / (pdf_pos pdf_dir)`: the sample's share of the light's power, which
    /// starts a light path's throughput (before the light selection probability).
    #[inline]
    pub fn beta(&self) -> SampledSpectrum {
        let cos = if self.n == Vec3::ZERO {
            1.0
        } else {
            self.n.dot(self.ray.d).abs()
        };
        self.l * (cos / (self.pdf_pos * self.pdf_dir))
    }
}

impl Light {
    /// A ray of emitted light from the samples `u_pos` (the point) and `u_dir` (the
    /// direction) at `time`; `None` where this light emits nothing for them, or for the
    /// lights not sampled here (see the module documentation).
    pub fn sample_le(
        &self,
        shapes: &Shapes,
        u_pos: Vec2,
        u_dir: Vec2,
        lambda: &SampledWavelengths,
        time: f32,
    ) -> Option<LightLeSample> {
        let s = match self {
            Light::Point(pl) => point_le(pl, u_dir, lambda, time),
            Light::Spot(sl) => spot_le(sl, u_dir, lambda, time)?,
            Light::Distant(dl) => distant_le(dl, u_pos, lambda, time)?,
            Light::DiffuseArea(al) => area_le(al, shapes, u_pos, u_dir, lambda, time)?,
            Light::UniformInfinite(il) => {
                let ls = il.sample_li(il.scene_center, u_dir, lambda, false)?;
                infinite_le(ls, il.scene_center, il.scene_radius, u_pos, time)?
            }
            Light::ImageInfinite(il) => {
                let ls = il.sample_li(il.scene_center, u_dir, lambda, false)?;
                infinite_le(ls, il.scene_center, il.scene_radius, u_pos, time)?
            }
            Light::Moving(_) | Light::MovingArea(_) | Light::Volume(_) => return None,
        };
        (s.pdf_pos > 0.0 && s.pdf_dir > 0.0 && !s.l.is_zero()).then_some(s)
    }

    /// Whether `sample_le` can start light paths from this light.
    pub fn can_sample_le(&self) -> bool {
        matches!(
            self,
            Light::Point(_)
                | Light::Spot(_)
                | Light::Distant(_)
                | Light::DiffuseArea(_)
                | Light::UniformInfinite(_)
                | Light::ImageInfinite(_)
        )
    }

    /// The light's kind, for messages.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Light::Point(_) => "a point light",
            Light::Spot(_) => "a spot light",
            Light::Distant(_) => "a distant light",
            Light::DiffuseArea(_) => "an area light",
            Light::UniformInfinite(_) | Light::ImageInfinite(_) => "an infinite light",
            Light::Moving(_) => "a moving light",
            Light::MovingArea(_) => "a moving area light",
            Light::Volume(_) => "an emissive medium",
        }
    }

    /// The densities `(pdf_pos, pdf_dir)` with which `sample_le` gives a ray leaving the
    /// light in the unit direction `w` (from a point with normal `n` on an area light).
    /// As pbrt-v4's `PDF_Le`, a point or spot light's position density is 0 (it is a
    /// delta distribution) and a distant light's direction density is 0.
    pub fn pdf_le(&self, n: Vec3, w: Vec3) -> (f32, f32) {
        match self {
            Light::Point(_) => (0.0, uniform_sphere_pdf()),
            Light::Spot(sl) => {
                let wl = sl.light_from_world.vector(w).normalize_or_zero();
                let pdf = if wl.z >= sl.cos_falloff_end {
                    uniform_cone_pdf(sl.cos_falloff_end)
                } else {
                    0.0
                };
                (0.0, pdf)
            }
            Light::Distant(dl) if dl.scene_radius > 0.0 => {
                (1.0 / (PI * dl.scene_radius * dl.scene_radius), 0.0)
            }
            Light::Distant(_) => (0.0, 0.0),
            Light::DiffuseArea(al) => {
                let cos = n.dot(w);
                let pdf_dir = if al.two_sided {
                    0.5 * cosine_hemisphere_pdf(cos.abs())
                } else if cos > 0.0 {
                    cosine_hemisphere_pdf(cos)
                } else {
                    0.0
                };
                (1.0 / al.area, pdf_dir)
            }
            Light::UniformInfinite(il) if il.scene_radius > 0.0 => (
                1.0 / (PI * il.scene_radius * il.scene_radius),
                il.pdf_li(false),
            ),
            Light::ImageInfinite(il) if il.scene_radius > 0.0 => (
                1.0 / (PI * il.scene_radius * il.scene_radius),
                il.pdf_li(-w, false),
            ),
            Light::UniformInfinite(_)
            | Light::ImageInfinite(_)
            | Light::Moving(_)
            | Light::MovingArea(_)
            | Light::Volume(_) => (0.0, 0.0),
        }
    }
}

/// A ray of light from infinity arriving from the sampled direction `ls.wi`: it starts
/// on the disk of the scene's bounding sphere (centre `c`, radius `r`) facing that
/// direction, just outside the sphere, so every ray that can reach the scene is drawn.
fn infinite_le(
    ls: super::LightLiSample,
    c: Vec3,
    r: f32,
    u: Vec2,
    time: f32,
) -> Option<LightLeSample> {
    if r <= 0.0 || ls.pdf <= 0.0 {
        return None;
    }
    let f = Frame::from_z(ls.wi);
    let p = sample_uniform_disk_concentric(u);
    let o = c + r * (ls.wi + p.x * f.x + p.y * f.y);
    Some(LightLeSample {
        ray: Ray { o, d: -ls.wi, time },
        l: ls.l,
        pdf_pos: 1.0 / (PI * r * r),
        pdf_dir: ls.pdf,
        n: Vec3::ZERO,
        p: o,
    })
}

fn point_le(pl: &PointLight, u: Vec2, lambda: &SampledWavelengths, time: f32) -> LightLeSample {
    LightLeSample {
        ray: Ray {
            o: pl.p,
            d: sample_uniform_sphere(u),
            time,
        },
        l: pl.i.sample(lambda) * pl.scale,
        pdf_pos: 1.0,
        pdf_dir: uniform_sphere_pdf(),
        n: Vec3::ZERO,
        p: pl.p,
    }
}

fn spot_le(
    sl: &SpotLight,
    u: Vec2,
    lambda: &SampledWavelengths,
    time: f32,
) -> Option<LightLeSample> {
    // Uniform over the outer cone, light space +z its axis.
    let wl = sample_uniform_cone(u, sl.cos_falloff_end);
    let d = sl.light_from_world.inverse().vector(wl).normalize_or_zero();
    if d == Vec3::ZERO {
        return None;
    }
    Some(LightLeSample {
        ray: Ray { o: sl.p, d, time },
        l: sl.i.sample(lambda) * (sl.scale * sl.falloff(wl)),
        pdf_pos: 1.0,
        pdf_dir: uniform_cone_pdf(sl.cos_falloff_end),
        n: Vec3::ZERO,
        p: sl.p,
    })
}

fn distant_le(
    dl: &DistantLight,
    u: Vec2,
    lambda: &SampledWavelengths,
    time: f32,
) -> Option<LightLeSample> {
    let r = dl.scene_radius;
    if r <= 0.0 {
        return None;
    }
    // A disk of the bounding sphere's radius, facing the light, just outside the sphere.
    let f = Frame::from_z(dl.w);
    let p = sample_uniform_disk_concentric(u);
    let o = dl.scene_center + r * (dl.w + p.x * f.x + p.y * f.y);
    Some(LightLeSample {
        ray: Ray { o, d: -dl.w, time },
        l: dl.l.sample(lambda) * dl.scale,
        pdf_pos: 1.0 / (PI * r * r),
        pdf_dir: 1.0,
        n: Vec3::ZERO,
        p: o,
    })
}

fn area_le(
    al: &DiffuseAreaLight,
    shapes: &Shapes,
    u_pos: Vec2,
    u_dir: Vec2,
    lambda: &SampledWavelengths,
    time: f32,
) -> Option<LightLeSample> {
    let ss = shapes.sample_area(al.shape, u_pos)?;
    if al.alpha_masked(ss.p, || shapes.uv_at(al.shape, ss.p)) {
        return None;
    }
    // A two-sided emitter picks its side with the first direction sample, reused.
    let (mut u, mut side, mut pdf_scale) = (u_dir, 1.0, 1.0);
    if al.two_sided {
        pdf_scale = 0.5;
        if u.x < 0.5 {
            u.x = (2.0 * u.x).min(1.0 - f32::EPSILON / 2.0);
        } else {
            u.x = (2.0 * (u.x - 0.5)).min(1.0 - f32::EPSILON / 2.0);
            side = -1.0;
        }
    }
    let w_local = sample_cosine_hemisphere(u);
    let n = ss.n * side;
    let d = Frame::from_z(n).from_local(w_local).normalize_or_zero();
    let cos = w_local.z;
    if cos <= 0.0 || d == Vec3::ZERO {
        return None;
    }
    Some(LightLeSample {
        ray: Ray {
            o: offset_ray_origin(ss.p, ss.n, d),
            d,
            time,
        },
        l: al.radiance(ss.n, d, lambda),
        pdf_pos: ss.pdf,
        pdf_dir: pdf_scale * cosine_hemisphere_pdf(cos),
        n: ss.n,
        p: ss.p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Bounds3, Transform};
    use crate::sampling::Pcg32;
    use crate::shape::triangle::TriangleMesh;
    use crate::shape::ShapeRef;
    use crate::spectrum::Spectrum;

    fn lambda() -> SampledWavelengths {
        SampledWavelengths::sample_visible(0.37)
    }

    /// Monte Carlo mean and standard error of `beta()`'s hero lane over `n` samples, and
    /// the fraction of samples the light returned.
    fn power_estimate(light: &Light, shapes: &Shapes, n: usize) -> (f64, f64, f64) {
        let lambda = lambda();
        let mut rng = Pcg32::new(7, 11);
        let (mut sum, mut sum2, mut got) = (0.0f64, 0.0f64, 0usize);
        for _ in 0..n {
            let u1 = Vec2::new(rng.uniform(), rng.uniform());
            let u2 = Vec2::new(rng.uniform(), rng.uniform());
            if let Some(s) = light.sample_le(shapes, u1, u2, &lambda, 0.0) {
                let b = s.beta()[0] as f64;
                sum += b;
                sum2 += b * b;
                got += 1;
                // The densities it reports are the ones pdf_le gives for the ray.
                // (pbrt-v4: a point or spot light's position density and a distant
                // light's direction density are 0.)
                let (pp, pd) = light.pdf_le(s.n, s.ray.d);
                if matches!(light, Light::Point(_) | Light::Spot(_)) {
                    assert_eq!(pp, 0.0);
                } else {
                    assert!((pp - s.pdf_pos).abs() <= 1e-5 * pp, "{pp} {}", s.pdf_pos);
                }
                if matches!(light, Light::Distant(_)) {
                    assert_eq!(pd, 0.0);
                } else {
                    assert!((pd - s.pdf_dir).abs() <= 1e-4 * pd, "{pd} {}", s.pdf_dir);
                }
                assert!((s.ray.d.length() - 1.0).abs() < 1e-5);
            }
        }
        let mean = sum / n as f64;
        let var = (sum2 / n as f64 - mean * mean).max(0.0);
        (mean, (var / n as f64).sqrt(), got as f64 / n as f64)
    }

    /// The estimator's mean equals `phi` within 4 standard errors (the standard error
    /// measured from the same samples), or to 1e-5 when it has no variance.
    fn check_power(light: &Light, shapes: &Shapes) {
        let phi = light.phi(&lambda())[0] as f64;
        let (mean, se, _) = power_estimate(light, shapes, 200_000);
        let tol = (4.0 * se).max(1e-5 * phi);
        assert!((mean - phi).abs() <= tol, "mean {mean} phi {phi} se {se}");
    }

    #[test]
    fn point_light_power() {
        let l = Light::Point(PointLight {
            p: Vec3::new(1.0, 2.0, 3.0),
            i: Spectrum::Constant(2.0),
            scale: 1.5,
        });
        check_power(&l, &Shapes::default());
    }

    #[test]
    fn spot_light_power_includes_its_falloff() {
        let t = Transform::translate(Vec3::new(0.0, 1.0, 0.0))
            .compose(&Transform::rotate(70.0, Vec3::X).unwrap());
        let l = Light::Spot(SpotLight::new(t, Spectrum::Constant(1.0), 3.0, 30.0, 20.0));
        check_power(&l, &Shapes::default());
        // Every direction is inside the outer cone around the light's axis.
        let Light::Spot(sl) = &l else { unreachable!() };
        let axis = sl.light_from_world.inverse().vector(Vec3::Z).normalize();
        let mut rng = Pcg32::new(3, 4);
        for _ in 0..1000 {
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let s = l
                .sample_le(&Shapes::default(), u, u, &lambda(), 0.0)
                .unwrap_or_else(|| panic!("nothing emitted at {u}"));
            assert!(s.ray.d.dot(axis) >= sl.cos_falloff_end - 1e-5);
        }
        assert_eq!(l.pdf_le(Vec3::ZERO, -axis), (0.0, 0.0));
    }

    #[test]
    fn distant_light_rays_cross_the_scene_disk() {
        let mut l = Light::Distant(DistantLight {
            w: Vec3::new(0.3, 0.9, -0.2).normalize(),
            l: Spectrum::Constant(1.0),
            scale: 2.0,
            scene_center: Vec3::ZERO,
            scene_radius: 0.0,
        });
        l.preprocess(
            &Bounds3::from_point(Vec3::new(-1.0, 0.0, 2.0)).union_point(Vec3::new(3.0, 1.0, 4.0)),
        );
        check_power(&l, &Shapes::default());
        let Light::Distant(dl) = &l else {
            unreachable!()
        };
        // The bounds' sphere: centre (1, 0.5, 3), radius sqrt(4 + 0.25 + 1).
        assert!((dl.scene_center - Vec3::new(1.0, 0.5, 3.0)).length() < 1e-6);
        assert!((dl.scene_radius - 5.25f32.sqrt()).abs() < 1e-6);
        let mut rng = Pcg32::new(5, 6);
        for _ in 0..1000 {
            let u = Vec2::new(rng.uniform(), rng.uniform());
            let s = l
                .sample_le(&Shapes::default(), u, u, &lambda(), 0.0)
                .unwrap();
            assert_eq!(s.ray.d, -dl.w);
            // The ray starts outside the bounding sphere and passes within its radius of
            // the centre.
            let c = dl.scene_center - s.ray.o;
            assert!((c.dot(s.ray.d) - dl.scene_radius).abs() < 1e-4);
            assert!((c - s.ray.d * c.dot(s.ray.d)).length() <= dl.scene_radius * (1.0 + 1e-5));
        }
    }

    fn quad_shapes() -> Shapes {
        let mut shapes = Shapes::default();
        shapes.meshes.push(TriangleMesh::new(
            &Transform::IDENTITY,
            vec![0, 1, 2, 0, 2, 3],
            vec![
                Vec3::new(-0.5, 1.0, -0.2),
                Vec3::new(0.5, 1.0, -0.2),
                Vec3::new(0.5, 1.2, 0.6),
                Vec3::new(-0.5, 1.2, 0.6),
            ],
            vec![],
            vec![],
            false,
        ));
        shapes
    }

    #[test]
    fn area_light_power_one_and_two_sided() {
        let shapes = quad_shapes();
        for two_sided in [false, true] {
            let l = Light::DiffuseArea(DiffuseAreaLight::new(
                &shapes,
                ShapeRef::Triangle { mesh: 0, tri: 1 },
                Spectrum::Constant(3.0),
                0.5,
                two_sided,
            ));
            check_power(&l, &shapes);
            // Rays leave the emitting side(s) only: one-sided, along the normal.
            let Light::DiffuseArea(al) = &l else {
                unreachable!()
            };
            let n = al.flat_triangle.unwrap().1;
            let mut rng = Pcg32::new(9, 1);
            let mut back = 0;
            for _ in 0..2000 {
                let u1 = Vec2::new(rng.uniform(), rng.uniform());
                let u2 = Vec2::new(rng.uniform(), rng.uniform());
                let s = l.sample_le(&shapes, u1, u2, &lambda(), 0.0).unwrap();
                back += (s.ray.d.dot(n) < 0.0) as usize;
            }
            if two_sided {
                assert!((800..1200).contains(&back), "{back}");
                assert!(l.pdf_le(n, -n).1 > 0.0);
            } else {
                assert_eq!(back, 0);
                assert_eq!(l.pdf_le(n, -n).1, 0.0);
            }
        }
    }

    /// Lights at infinity: the rays through the scene's disk carry the power pbrt-v4's
    /// `phi` gives (pi r^2 times the radiance over the sphere), and each passes within
    /// the bounding sphere.
    #[test]
    fn infinite_lights_emit_their_power_through_the_scene_disk() {
        use crate::imageio::RgbImage;
        let bounds =
            Bounds3::from_point(Vec3::new(-1.0, 0.0, 2.0)).union_point(Vec3::new(3.0, 1.0, 4.0));
        let mut uniform = Light::UniformInfinite(super::super::UniformInfiniteLight {
            l: Spectrum::Constant(0.7),
            scale: 2.0,
            scene_center: Vec3::ZERO,
            scene_radius: 0.0,
        });
        // A map with a bright corner, so its sampling distribution is far from uniform.
        let (w, h) = (16, 8);
        let pixels = (0..w * h)
            .map(|i| {
                let v = if i % w < 3 && i / w < 2 {
                    40.0
                } else {
                    0.5 + (i % 7) as f32 * 0.1
                };
                [v, 0.8 * v, 0.6 * v]
            })
            .collect();
        let image = RgbImage {
            width: w as u32,
            height: h as u32,
            pixels,
        };
        let mut map =
            Light::ImageInfinite(std::sync::Arc::new(super::super::ImageInfiniteLight::new(
                Transform::rotate(-90.0, Vec3::X).unwrap(),
                &image,
                super::super::EnvMapping::Equirect,
                1.5,
            )));
        for l in [&mut uniform, &mut map] {
            l.preprocess(&bounds);
            check_power(l, &Shapes::default());
            let (c, r) = bounds.bounding_sphere();
            let mut rng = Pcg32::new(2, 8);
            for _ in 0..1000 {
                let u1 = Vec2::new(rng.uniform(), rng.uniform());
                let u2 = Vec2::new(rng.uniform(), rng.uniform());
                let Some(s) = l.sample_le(&Shapes::default(), u1, u2, &lambda(), 0.0) else {
                    continue;
                };
                let to_c = c - s.ray.o;
                assert!((to_c.dot(s.ray.d) - r).abs() < 1e-4 * r);
                assert!((to_c - s.ray.d * to_c.dot(s.ray.d)).length() <= r * (1.0 + 1e-5));
            }
        }
    }
}
