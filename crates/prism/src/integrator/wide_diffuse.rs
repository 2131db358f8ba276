//! The scattering step of up to eight paths at diffuse vertices at once
//! ([`PathState::scatter`] for a Lambertian BxDF): next-event estimation and cosine
//! sampling with the geometry of the eight lanes in structure-of-arrays registers
//! ([`V3x8`]). Each lane performs exactly the scalar step's floating-point operations in
//! the scalar order (the vectors mirror glam's), so a path's result is bit-identical to
//! the one-path-at-a-time integrator's; the parts that differ from lane to lane in kind
//! (choosing a light and sampling one that is not a flat triangle, the spectra, the
//! shadow rays' traversal, the sampler) stay scalar, lane by lane.

use super::path::{power_heuristic, PathState, PrevVertex};
use super::RayCounter;
use crate::geometry::wide::{F32x8, M32x8, V3x8};
use crate::geometry::Ray;
use crate::light::Light;
use crate::sampling::Sampler;
use crate::scene::{Scene, SurfaceInteraction};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, FRAC_PI_4};

/// Lanes per step.
pub const LANES: usize = 8;

/// One lane's part: its path, the vertex (position, geometric and shading normals,
/// direction back along the ray), the BxDF's albedo (not zero), the path's wavelengths
/// and sampler.
pub struct DiffuseLane<'a> {
    pub path: &'a mut PathState,
    pub vertex: [Vec3; 4],
    pub r: SampledSpectrum,
    pub lambda: &'a SampledWavelengths,
    pub sampler: &'a mut Sampler,
}

impl DiffuseLane<'_> {
    /// The vertex of interaction `si`, as `vertex` holds it.
    #[inline(always)]
    pub fn vertex_of(si: &SurfaceInteraction) -> [Vec3; 4] {
        [si.hit.p, si.hit.n, si.hit.ns, si.wo]
    }
}

/// [`PathState::scatter`] for each lane that is `Some`; bit `i` of the result is set if
/// lane `i`'s path goes on.
pub fn scatter_diffuse(
    scene: &Scene,
    lanes: &mut [Option<DiffuseLane>; LANES],
    rays: &mut RayCounter,
) -> u32 {
    let used = lanes
        .iter()
        .enumerate()
        .fold(0u32, |m, (i, l)| m | (l.is_some() as u32) << i);
    if used == 0 {
        return 0;
    }
    let active = M32x8::from_bits(used);
    // Unused lanes repeat the first used one, so they compute harmless values.
    let first = used.trailing_zeros() as usize;
    let mut vertex = [[Vec3::ZERO; LANES]; 4];
    for i in 0..LANES {
        let v = lanes[i]
            .as_ref()
            .or(lanes[first].as_ref())
            .map_or([Vec3::ZERO; 4], |l| l.vertex);
        for k in 0..4 {
            vertex[k][i] = v[k];
        }
    }
    let [p, ng, ns, wo_render] = vertex.map(|v| V3x8::from_lanes(&v));

    // The sampler's numbers for the whole step, in the scalar step's order: light
    // choice, light point, BSDF (uc unused by a diffuse lobe), roulette.
    let mut u_light = [0.0f32; LANES];
    let mut u_lp = [[0.0f32; 2]; LANES];
    let mut u_bsdf = [[0.0f32; 2]; LANES];
    let mut u_rr = [0.0f32; LANES];
    for (i, l) in lanes.iter_mut().enumerate() {
        let Some(l) = l else { continue };
        u_light[i] = l.sampler.get_1d();
        u_lp[i] = l.sampler.get_2d().to_array();
        l.sampler.get_1d();
        u_bsdf[i] = l.sampler.get_2d().to_array();
        u_rr[i] = l.sampler.get_1d();
    }

    // Bsdf::new: a diffuse lobe is isotropic, so the frame is Frame::from_z(ns).
    let frame = Frame8::from_z(ns);
    let wo = frame.to_local(wo_render);
    let zero = F32x8::splat(0.0);
    let wo_ok = !wo.z.cmpeq(zero);

    // Next-event estimation (path::sample_ld). The reference point: a reflective lobe
    // sees light from wo's side.
    let p_ref = offset_ray_origin(p, ng, wo_render);
    let p_ref_l = p_ref.to_lanes();
    let ns_l = ns.to_lanes();
    // Per lane: the light's sample, or None; flat triangles come back as their
    // vertices for the vector step below.
    let mut pmf = [0.0f32; LANES];
    let mut tri = [[Vec3::ZERO; 4]; LANES];
    let mut tri_area = [1.0f32; LANES];
    let mut light_of: [Option<&Light>; LANES] = [None; LANES];
    let mut scalar_ls = [None; LANES];
    let mut tri_mask = 0u32;
    for (i, lane) in lanes.iter().enumerate() {
        let Some(lane) = lane else { continue };
        let Some((li, pm)) = scene.light_sampler.sample(u_light[i]) else {
            continue;
        };
        pmf[i] = pm;
        let light = &scene.lights[li];
        light_of[i] = Some(light);
        match light {
            Light::DiffuseArea(al) if al.flat_triangle.is_some() => {
                let (v, nl) = al.flat_triangle.unwrap();
                tri[i] = [v[0], v[1], v[2], nl];
                tri_area[i] = al.area;
                tri_mask |= 1 << i;
            }
            _ => {
                let u = glam::Vec2::from_array(u_lp[i]);
                let time = lane.path.ray.time;
                scalar_ls[i] = light.sample_li(
                    &scene.shapes,
                    p_ref_l[i],
                    ns_l[i],
                    u,
                    lane.lambda,
                    true,
                    time,
                );
            }
        }
    }

    // Light::sample_li for flat triangles: a uniform point by area, converted to solid angle.
    let ux = F32x8::from_array(&u_lp.map(|u| u[0]));
    let uy = F32x8::from_array(&u_lp.map(|u| u[1]));
    let (b0, b1, b2) = sample_uniform_triangle(ux, uy);
    let corner = |k: usize| V3x8::from_lanes(&std::array::from_fn(|i| tri[i][k]));
    let (v0, v1, v2, nl) = (corner(0), corner(1), corner(2), corner(3));
    let p_tri = v0 * b0 + v1 * b1 + v2 * b2;
    let area = F32x8::from_array(&tri_area);
    let pdf_tri = uniform_area_pdf_to_solid_angle(p_ref, p_tri, nl, area);
    let wi_tri = (p_tri - p_ref).normalize_or_zero();
    let tri_ok = M32x8::from_bits(tri_mask)
        & !pdf_tri.cmpeq(zero)
        & pdf_tri.is_finite()
        & !wi_tri.cmpeq_zero();
    // DiffuseAreaLight::radiance's one-sided test, n . w < 0 with w = -wi.
    let back = nl.dot(-wi_tri).cmplt(zero);

    // The light samples of all lanes, side by side.
    let mut ls_l = [SampledSpectrum::ZERO; LANES];
    let mut ls_ok = 0u32;
    let (wi_tri_l, p_tri_l, nl_l) = (wi_tri.to_lanes(), p_tri.to_lanes(), nl.to_lanes());
    let pdf_tri_l = pdf_tri.to_array();
    let mut wi_l = wi_tri_l;
    let mut pl_l = p_tri_l;
    let mut nll_l = nl_l;
    let mut pdf_l = pdf_tri_l;
    let mut delta = 0u32;
    for (i, lane) in lanes.iter().enumerate() {
        let Some(lane) = lane else { continue };
        if tri_ok.lane(i) {
            let Some(Light::DiffuseArea(al)) = light_of[i] else {
                unreachable!("a triangle lane has an area light")
            };
            if !al.two_sided && back.lane(i) {
                continue;
            }
            let l = al.l.sample(lane.lambda) * al.scale;
            if l.is_zero() {
                continue;
            }
            ls_l[i] = l;
            ls_ok |= 1 << i;
        } else if let Some(ls) = &scalar_ls[i] {
            ls_l[i] = ls.l;
            wi_l[i] = ls.wi;
            pl_l[i] = ls.p_light;
            nll_l[i] = ls.n_light;
            pdf_l[i] = ls.pdf;
            ls_ok |= 1 << i;
            if light_of[i].is_some_and(Light::is_delta) {
                delta |= 1 << i;
            }
        }
    }
    let wi = V3x8::from_lanes(&wi_l);
    let p_light = V3x8::from_lanes(&pl_l);
    let n_light = V3x8::from_lanes(&nll_l);

    // Bsdf::eval_with_local_wo for the light's direction.
    let wi_local = frame.to_local(wi);
    let same = (wo.z * wi_local.z).cmpgt(zero);
    let cos_l = wi_local.z.abs();
    let p_b = F32x8::select(same, cos_l * F32x8::splat(FRAC_1_PI), zero);
    // The shadow ray between the two offset end points.
    let o = offset_ray_origin(p, ng, wi);
    let target = V3x8::select(
        M32x8::from_bits(delta),
        p_light,
        offset_ray_origin(p_light, n_light, -wi),
    );
    let d = target - o;
    let (o_l, d_l) = (o.to_lanes(), d.to_lanes());
    let (cos_l, p_b, same) = (
        cos_l.to_array(),
        p_b.to_array(),
        same.bitmask() & wo_ok.bitmask(),
    );
    for (i, lane) in lanes.iter_mut().enumerate() {
        let Some(lane) = lane else { continue };
        let time = lane.path.ray.time;
        let ld = 'ld: {
            if ls_ok & (1 << i) == 0 {
                break 'ld SampledSpectrum::ZERO;
            }
            let f = if same & (1 << i) != 0 {
                lane.r * FRAC_1_PI
            } else {
                SampledSpectrum::ZERO
            };
            // With wo in the shading plane the scalar step's value, density and cosine
            // are 0.
            let (p_b, cos) = if wo_ok.lane(i) {
                (p_b[i], cos_l[i])
            } else {
                (0.0, 0.0)
            };
            let f = f * cos;
            if f.is_zero() {
                break 'ld SampledSpectrum::ZERO;
            }
            rays.shadow += 1;
            let ray = Ray {
                o: o_l[i],
                d: d_l[i],
                time,
            };
            if scene.occluded(&ray, 1.0 - 1e-4) {
                break 'ld SampledSpectrum::ZERO;
            }
            let p_l = pmf[i] * pdf_l[i];
            if delta & (1 << i) != 0 {
                ls_l[i] * f / p_l
            } else {
                ls_l[i] * f * (power_heuristic(1.0, p_l, 1.0, p_b) / p_l)
            }
        };
        let path = &mut *lane.path;
        path.l += path.beta * ld;
    }

    // Bsdf::sample_f_with_local_wo: cosine-weighted, mirrored onto wo's side.
    let bx = F32x8::from_array(&u_bsdf.map(|u| u[0]));
    let by = F32x8::from_array(&u_bsdf.map(|u| u[1]));
    let mut wi_s = sample_cosine_hemisphere(bx, by);
    wi_s.z = F32x8::select(wo.z.cmplt(zero), -wi_s.z, wi_s.z);
    let pdf = wi_s.z.abs() * F32x8::splat(FRAC_1_PI);
    let ok = active & wo_ok & !pdf.cmpeq(zero) & !wi_s.z.cmpeq(zero);
    let cos = wi_s.z.abs();
    let wi_render = frame.from_local(wi_s);
    let next_o = offset_ray_origin(p, ng, wi_render);
    let (pdf, cos) = (pdf.to_array(), cos.to_array());
    let (wi_render, next_o) = (wi_render.to_lanes(), next_o.to_lanes());
    let mut go_on = 0u32;
    for (i, l) in lanes.iter_mut().enumerate() {
        let Some(l) = l else { continue };
        let f = l.r * FRAC_1_PI;
        if !ok.lane(i) || f.is_zero() {
            continue;
        }
        let path = &mut *l.path;
        path.beta *= f * (cos[i] / pdf[i]);
        path.any_non_specular = true;
        path.prev = PrevVertex {
            p: l.vertex[0],
            n: l.vertex[2],
            pdf_bsdf: pdf[i],
            specular: false,
        };
        path.ray = Ray {
            o: next_o[i],
            d: wi_render[i],
            time: path.ray.time,
        };
        if path.roulette(u_rr[i]) {
            go_on |= 1 << i;
        }
    }
    go_on
}

/// [`crate::geometry::Frame`] of eight lanes.
struct Frame8 {
    x: V3x8,
    y: V3x8,
    z: V3x8,
}

impl Frame8 {
    /// `Frame::from_z`, lane by lane.
    #[inline(always)]
    fn from_z(n: V3x8) -> Self {
        let one = F32x8::splat(1.0);
        let sign = one.copysign(n.z);
        let a = -one / (sign + n.z);
        let b = n.x * n.y * a;
        let x = V3x8::new(one + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let y = V3x8::new(b, sign + n.y * n.y * a, -n.y);
        Self { x, y, z: n }
    }

    #[inline(always)]
    fn to_local(&self, v: V3x8) -> V3x8 {
        V3x8::new(v.dot(self.x), v.dot(self.y), v.dot(self.z))
    }

    #[inline(always)]
    fn from_local(&self, v: V3x8) -> V3x8 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }
}

/// `geometry::ray::offset_ray_origin`, lane by lane.
#[inline(always)]
fn offset_ray_origin(p: V3x8, n: V3x8, w: V3x8) -> V3x8 {
    let scale = F32x8::splat(1e-4) * (F32x8::splat(1.0) + p.abs().max_element());
    let below = n.dot(w).cmplt(F32x8::splat(0.0));
    let offset = V3x8::select(below, -n * scale, n * scale);
    p + offset
}

/// `sampling::warp::sample_uniform_triangle`, lane by lane.
#[inline(always)]
fn sample_uniform_triangle(ux: F32x8, uy: F32x8) -> (F32x8, F32x8, F32x8) {
    let half = F32x8::splat(0.5);
    let first = ux.cmplt(uy);
    let b0_a = half * ux;
    let b1_a = uy - b0_a;
    let b1_b = half * uy;
    let b0_b = ux - b1_b;
    let b0 = F32x8::select(first, b0_a, b0_b);
    let b1 = F32x8::select(first, b1_a, b1_b);
    (b0, b1, F32x8::splat(1.0) - b0 - b1)
}

/// `shape::uniform_area_pdf_to_solid_angle`, lane by lane.
#[inline(always)]
fn uniform_area_pdf_to_solid_angle(p_ref: V3x8, p: V3x8, n: V3x8, area: F32x8) -> F32x8 {
    let zero = F32x8::splat(0.0);
    let wi = p - p_ref;
    let d2 = wi.length_squared();
    let n_dot = n.dot(wi).abs();
    let degenerate = n_dot.cmpeq(zero) | d2.cmpeq(zero) | area.cmpeq(zero);
    F32x8::select(degenerate, zero, d2 * d2.sqrt() / (n_dot * area))
}

/// `sampling::warp::sample_cosine_hemisphere`, lane by lane.
#[inline(always)]
fn sample_cosine_hemisphere(ux: F32x8, uy: F32x8) -> V3x8 {
    let (dx, dy) = sample_uniform_disk_concentric(ux, uy);
    let one = F32x8::splat(1.0);
    let z = (one - dx * dx - dy * dy).max(F32x8::splat(0.0)).sqrt();
    V3x8::new(dx, dy, z)
}

/// `sampling::warp::sample_uniform_disk_concentric`, lane by lane.
#[inline(always)]
fn sample_uniform_disk_concentric(ux: F32x8, uy: F32x8) -> (F32x8, F32x8) {
    let (two, one, zero) = (F32x8::splat(2.0), F32x8::splat(1.0), F32x8::splat(0.0));
    let ox = two * ux - one;
    let oy = two * uy - one;
    let x_major = ox.abs().cmpgt(oy.abs());
    let r = F32x8::select(x_major, ox, oy);
    let num = F32x8::select(x_major, oy, ox);
    let den = r;
    let (s, c) = sin_cos_quarter_pi(F32x8::splat(FRAC_PI_4) * (num / den));
    let dx = F32x8::select(x_major, r * c, r * s);
    let dy = F32x8::select(x_major, r * s, r * c);
    let centre = den.cmpeq(zero);
    (
        F32x8::select(centre, zero, dx),
        F32x8::select(centre, zero, dy),
    )
}

/// `sampling::warp::sin_cos_quarter_pi`, lane by lane.
#[inline(always)]
fn sin_cos_quarter_pi(x: F32x8) -> (F32x8, F32x8) {
    let k = F32x8::splat;
    let x2 = x * x;
    let s = x
        * (k(1.0)
            + x2 * (k(-1.0 / 6.0)
                + x2 * (k(1.0 / 120.0) + x2 * (k(-1.0 / 5040.0) + x2 * k(1.0 / 362_880.0)))));
    let c = k(1.0)
        + x2 * (k(-0.5) + x2 * (k(1.0 / 24.0) + x2 * (k(-1.0 / 720.0) + x2 * k(1.0 / 40_320.0))));
    (s, c)
}
