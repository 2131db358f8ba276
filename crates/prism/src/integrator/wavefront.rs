//! The path tracer of `path::li` as a wavefront: [`W`] paths of a tile advance together,
//! a bounce per [`Lanes::step`], their state in structure-of-arrays form, and a lane
//! whose path ends takes the tile's next camera sample (Laine, Karras and Aila 2013,
//! "Megakernels Considered Harmful"; Mitsuba 3's `llvm` variants run the same way).
//! Each stage but the traversal is a loop over the lanes, written for the compiler to
//! turn into SIMD instructions; the traversal stays one ray at a time.
//!
//! It covers the scenes the estimator's parts exist for here (see [`Wavefront::new`]):
//! triangle meshes (with or without vertex normals), constant diffuse and smooth
//! dielectric materials, constant diffuse area lights on flat triangles, the independent
//! sampler, any camera, and the RGB film. Other scenes render with `path::li`. The estimator
//! is `path::li`'s, with the same random numbers in the same order (each sample keeps
//! its own stream), so both give the same image up to floating-point rounding (the
//! tests compare them pixel by pixel).

// Lane loops index several arrays by lane: the form the compiler vectorises.
// The reflectance is clamped as `Material::bxdf` does (max, then min: NaN becomes 0).
#![allow(clippy::needless_range_loop, clippy::manual_clamp)]

use crate::film::{FilterSampler, Pixel};
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::{Frame, Ray};
use crate::integrator::RayCounter;
use crate::light::Light;
use crate::material::{DielectricBxdf, Material, TransportMode};
use crate::render::{camera_ray, film_position};
use crate::sampling::rng::SplitMix64;
use crate::sampling::warp::{power_heuristic, sample_cosine_hemisphere, sample_uniform_triangle};
use crate::sampling::{Sampler, SamplerKind};
use crate::scene::{IntegratorKind, Scene};
use crate::shape::{uniform_area_pdf_to_solid_angle, ShapeRef};
use crate::spectrum::rgb::SigmoidPolynomial;
use crate::spectrum::spectra::DenseSpectrum;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use crate::texture::{FloatTexture, SpectrumTexture, TextureEvalContext};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Paths advanced together.
pub const W: usize = 16;
type F = [f32; W];
const ALL_LANES: u32 = u32::MAX >> (32 - W);

/// A material as the lanes evaluate it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// Reflectance `a + b sigmoid(c0 l^2 + c1 l + c2)`, clamped to [0, 1]: a constant
    /// (`b` = 0) or an RGB albedo's sigmoid polynomial (`a` = 0, `b` = 1).
    Diffuse { a: f32, b: f32, c: [f32; 3] },
    /// A smooth dielectric (of relative index other than 1), sampled by its BxDF.
    Dielectric(DielectricBxdf),
}

/// A diffuse area light on a flat triangle, emitting an RGB illuminant spectrum:
/// `scale * d65(l) * sigmoid(poly(l))`.
#[derive(Clone, Copy, Debug)]
struct TriLight {
    v: [Vec3; 3],
    n: Vec3,
    area: f32,
    c: [f32; 3],
    scale: f32,
    two_sided: bool,
    pmf: f32,
}

/// The scene data the lanes read: flat tables indexed by material, mesh and light.
#[derive(Clone, Debug)]
pub struct Wavefront {
    kinds: Vec<Kind>,
    mesh_material: Vec<u32>,
    /// Index of a mesh's first light (one per triangle), or -1.
    mesh_light: Vec<i64>,
    lights: Vec<TriLight>,
    /// Some mesh has vertex normals (interpolated shading normals).
    any_normals: bool,
    /// The illuminant of the lights' RGB spectra (the colour space's).
    illuminant: &'static DenseSpectrum,
    max_depth: u32,
}

impl Wavefront {
    /// The wavefront's tables, or `None` if the scene uses something it does not cover.
    pub fn new(scene: &Scene) -> Option<Self> {
        let s = &scene.settings;
        let plain = s.integrator == IntegratorKind::Path
            && s.sampler == SamplerKind::Independent
            && !s.regularize
            && !s.splat
            && s.spectral.is_none()
            && scene.instances.is_empty()
            && scene.shapes.analytic.is_empty()
            && scene.infinite_lights.is_empty()
            && scene.media.is_empty()
            && !scene.lights.is_empty();
        if !plain {
            return None;
        }
        let no_tex = TextureEvalContext {
            p: Vec3::ZERO,
            n: Vec3::Z,
            uv: Vec2::ZERO,
        };
        // Only the materials some mesh uses must have a kind.
        let mut used = vec![false; scene.materials.len()];
        for info in &scene.mesh_info {
            used[info.material as usize] = true;
        }
        let unused = Kind::Diffuse {
            a: 0.0,
            b: 0.0,
            c: [0.0; 3],
        };
        let kinds = scene
            .materials
            .iter()
            .zip(&used)
            .map(|(m, &used)| match m {
                _ if !used => Some(unused),
                Material::Diffuse {
                    reflectance: SpectrumTexture::Constant(Spectrum::Constant(v)),
                } => Some(Kind::Diffuse {
                    a: *v,
                    b: 0.0,
                    c: [0.0; 3],
                }),
                Material::Diffuse {
                    reflectance: SpectrumTexture::Constant(Spectrum::RgbAlbedo(r)),
                } => Some(Kind::Diffuse {
                    a: 0.0,
                    b: 1.0,
                    c: r.rsp.c,
                }),
                Material::Dielectric { eta, roughness }
                    if *eta != 0.0
                        && *eta != 1.0
                        && matches!(roughness.u, FloatTexture::Constant(_))
                        && matches!(roughness.v, FloatTexture::Constant(_)) =>
                {
                    let distrib = roughness.distribution(&no_tex);
                    (distrib.effectively_smooth())
                        .then(|| Kind::Dielectric(DielectricBxdf::new(*eta, distrib)))
                }
                _ => None,
            })
            .collect::<Option<Vec<_>>>()?;
        let mut any_normals = false;
        let mut mesh_material = Vec::with_capacity(scene.shapes.meshes.len());
        let mut mesh_light = Vec::with_capacity(scene.shapes.meshes.len());
        for (i, m) in scene.shapes.meshes.iter().enumerate() {
            let any_tri = ShapeRef::Triangle {
                mesh: i as u32,
                tri: 0,
            };
            let info = scene.mesh_info[i];
            // Emitters with vertex normals are sampled by `Shapes::sample_from`, which
            // the lanes do not follow.
            let normals_on_light = !m.n.is_empty() && info.area_light.is_some();
            if normals_on_light || scene.shapes.alpha(any_tri).is_some() {
                return None;
            }
            any_normals |= !m.n.is_empty();
            mesh_material.push(info.material);
            mesh_light.push(info.area_light.map_or(-1, i64::from));
        }
        let mut illuminant = None;
        let mut lights = Vec::with_capacity(scene.lights.len());
        for (i, l) in scene.lights.iter().enumerate() {
            let Light::DiffuseArea(al) = l else {
                return None;
            };
            let (Some((v, n)), None, Spectrum::RgbIlluminant(sp)) =
                (al.flat_triangle, &al.alpha, &al.l)
            else {
                return None;
            };
            // One illuminant table for all lights (the colour space's).
            match illuminant {
                None => illuminant = Some(sp.illuminant),
                Some(d) if std::ptr::eq(d, sp.illuminant) => {}
                Some(_) => return None,
            }
            lights.push(TriLight {
                v,
                n,
                area: al.area,
                c: sp.base.rsp.c,
                scale: sp.base.scale * al.scale,
                two_sided: al.two_sided,
                pmf: scene.light_sampler.pmf(i),
            });
        }
        let illuminant = illuminant?;
        Some(Self {
            kinds,
            mesh_material,
            mesh_light,
            lights,
            any_normals,
            illuminant,
            max_depth: s.max_depth,
        })
    }
}

/// Three coordinates of every lane.
#[derive(Clone, Copy, Default)]
struct V3 {
    x: F,
    y: F,
    z: F,
}

impl V3 {
    #[inline(always)]
    fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.x[i], self.y[i], self.z[i])
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: Vec3) {
        self.x[i] = v.x;
        self.y[i] = v.y;
        self.z[i] = v.z;
    }
}

/// `Sampler::get_1d` of every lane: the independent sampler's SplitMix64, one stream
/// per lane (the state is the lane's, so the loop vectorises).
#[inline(always)]
fn get_1d(st: &mut [u64; W]) -> F {
    let mut o = [0.0; W];
    for i in 0..W {
        let mut r = SplitMix64::new(st[i]);
        o[i] = r.uniform();
        st[i] = r.state();
    }
    o
}

/// `Sampler::get_2d` of every lane.
#[inline(always)]
fn get_2d(st: &mut [u64; W]) -> (F, F) {
    let (mut a, mut b) = ([0.0; W], [0.0; W]);
    for i in 0..W {
        let mut r = SplitMix64::new(st[i]);
        (a[i], b[i]) = r.uniform2();
        st[i] = r.state();
    }
    (a, b)
}

/// Per-lane light data, gathered from the tables by a scalar loop so the arithmetic
/// that follows reads plain arrays.
#[derive(Default)]
struct LightLanes {
    v0: V3,
    v1: V3,
    v2: V3,
    n: V3,
    area: F,
    c0: F,
    c1: F,
    c2: F,
    scale: F,
    two_sided: [bool; W],
    pmf: F,
}

impl LightLanes {
    #[inline(always)]
    fn set(&mut self, i: usize, l: &TriLight) {
        self.v0.set(i, l.v[0]);
        self.v1.set(i, l.v[1]);
        self.v2.set(i, l.v[2]);
        self.n.set(i, l.n);
        self.area[i] = l.area;
        [self.c0[i], self.c1[i], self.c2[i]] = l.c;
        self.scale[i] = l.scale;
        self.two_sided[i] = l.two_sided;
        self.pmf[i] = l.pmf;
    }

    /// Emitted radiance of lane `i`'s light at wavelength `l` (illuminant value `d`).
    #[inline(always)]
    fn le(&self, i: usize, l: f32, d: f32) -> f32 {
        d * self.scale[i]
            * SigmoidPolynomial {
                c: [self.c0[i], self.c1[i], self.c2[i]],
            }
            .eval(l)
    }
}

/// The path state of [`W`] lanes, structure of arrays.
struct Lanes {
    o: V3,
    d: V3,
    beta: [F; 4],
    l: [F; 4],
    lambda: [F; 4],
    /// The illuminant at the lane's wavelengths, fixed for its path.
    illum: [F; 4],
    prev_p: V3,
    prev_pdf: F,
    prev_specular: [bool; W],
    eta_scale: F,
    depth: [u32; W],
    rng: [u64; W],
    /// Bit i: lane i's path goes on.
    active: u32,
    rays: RayCounter,
}

impl Default for Lanes {
    fn default() -> Self {
        Self {
            o: V3::default(),
            d: V3::default(),
            beta: [[0.0; W]; 4],
            l: [[0.0; W]; 4],
            lambda: [[550.0; W]; 4],
            illum: [[0.0; W]; 4],
            prev_p: V3::default(),
            prev_pdf: [1.0; W],
            prev_specular: [true; W],
            eta_scale: [1.0; W],
            depth: [0; W],
            rng: [0; W],
            active: 0,
            rays: RayCounter::default(),
        }
    }
}

impl Lanes {
    /// Starts lane `i` on a camera ray, drawing from the sampler stream `rng`.
    fn start(
        &mut self,
        wf: &Wavefront,
        i: usize,
        ray: &Ray,
        lambda: &SampledWavelengths,
        rng: u64,
    ) {
        self.o.set(i, ray.o);
        self.d.set(i, ray.d);
        let lam = lambda.lambda();
        let illum = wf.illuminant.eval_sampled(lambda);
        for k in 0..4 {
            self.lambda[k][i] = lam[k];
            self.illum[k][i] = illum.0[k];
            self.beta[k][i] = 1.0;
            self.l[k][i] = 0.0;
        }
        self.prev_pdf[i] = 1.0;
        self.prev_specular[i] = true;
        self.eta_scale[i] = 1.0;
        self.depth[i] = 0;
        self.rng[i] = rng;
        self.active |= 1 << i;
    }

    /// The radiance lane `i`'s path brought (once it has ended).
    fn radiance(&self, i: usize) -> SampledSpectrum {
        SampledSpectrum::new(std::array::from_fn(|k| self.l[k][i]))
    }

    /// One vertex of every active lane's path; returns the lanes whose paths ended.
    fn step(&mut self, scene: &Scene, wf: &Wavefront) -> u32 {
        let started = self.active;
        let mut b1 = [0.0f32; W];
        let mut b2 = [0.0f32; W];
        let mut v = [V3::default(), V3::default(), V3::default()];
        let mut light = [-1i64; W];
        // Lanes without a hit keep a black diffuse kind; their results are discarded.
        let mut kind = [Kind::Diffuse {
            a: 0.0,
            b: 0.0,
            c: [0.0; 3],
        }; W];
        let mut flip = [false; W];
        // Vertex normals where the mesh has them (zero otherwise, which leaves the
        // shading normal the geometric one, as for a degenerate interpolation).
        let mut vn = [V3::default(), V3::default(), V3::default()];
        // Closest hits, one ray at a time, and the gathers.
        let mut m = self.active;
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            self.rays.camera_or_bounce += 1;
            let ray = Ray {
                o: self.o.get(i),
                d: self.d.get(i),
                time: 0.0,
            };
            let hit = scene.accel.intersect(&scene.shapes, &ray, f32::INFINITY);
            let Some((h, ShapeRef::Triangle { mesh, tri })) = hit.map(|h| (h, h.shape)) else {
                // Escaped: nothing at infinity in the scenes covered.
                self.active &= !(1 << i);
                continue;
            };
            b1[i] = h.b1;
            b2[i] = h.b2;
            let vs = scene
                .accel
                .triangle_vertices(h.prim)
                .unwrap_or_else(|| scene.shapes.meshes[mesh as usize].vertices(tri as usize));
            for k in 0..3 {
                v[k].set(i, vs[k]);
            }
            let first = wf.mesh_light[mesh as usize];
            light[i] = if first < 0 { -1 } else { first + tri as i64 };
            kind[i] = wf.kinds[wf.mesh_material[mesh as usize] as usize];
            let m = &scene.shapes.meshes[mesh as usize];
            flip[i] = m.flip_normals;
            if !m.n.is_empty() {
                let t = &m.indices[3 * tri as usize..3 * tri as usize + 3];
                for k in 0..3 {
                    vn[k].set(i, m.n[t[k] as usize]);
                }
            }
        }
        let act: [bool; W] = std::array::from_fn(|i| self.active & (1 << i) != 0);

        // The interaction (`TriangleMesh::surface_with_vertices`): position, geometric
        // normal `n`, shading normal `ns`, wo.
        let mut p = V3::default();
        let mut n = V3::default();
        let mut wo = V3::default();
        for i in 0..W {
            let (p0, p1, p2) = (v[0].get(i), v[1].get(i), v[2].get(i));
            let b0 = 1.0 - b1[i] - b2[i];
            p.set(i, p0 * b0 + p1 * b1[i] + p2 * b2[i]);
            let ng = (p0 - p2).cross(p1 - p2).normalize_or_zero();
            n.set(i, if flip[i] { -ng } else { ng });
            wo.set(i, -self.d.get(i));
        }
        let mut ns = n;
        if wf.any_normals {
            for i in 0..W {
                let b0 = 1.0 - b1[i] - b2[i];
                let s = vn[0].get(i) * b0 + vn[1].get(i) * b1[i] + vn[2].get(i) * b2[i];
                let s = s.normalize_or_zero();
                let ng = n.get(i);
                // The geometric normal follows the shading normal's side (pbrt-v4).
                let smooth = s != Vec3::ZERO;
                n.set(i, if smooth & (ng.dot(s) < 0.0) { -ng } else { ng });
                ns.set(i, if smooth { s } else { ng });
            }
        }

        // Emission found by the path, MIS-weighted against light sampling at the
        // previous vertex (area sampling's density, as `Light::pdf_li` from a surface).
        let mut em = LightLanes::default();
        let mut emitter = [false; W];
        for i in 0..W {
            if act[i] && light[i] >= 0 {
                em.set(i, &wf.lights[light[i] as usize]);
                emitter[i] = true;
            }
        }
        for i in 0..W {
            let nl = n.get(i);
            let cos = nl.dot(wo.get(i));
            let facing = em.two_sided[i] | (cos >= 0.0);
            let pdf_light = em.pmf[i]
                * uniform_area_pdf_to_solid_angle(self.prev_p.get(i), p.get(i), nl, em.area[i]);
            let mis = power_heuristic(1.0, self.prev_pdf[i], 1.0, pdf_light);
            let w = if (self.depth[i] == 0) | self.prev_specular[i] {
                1.0
            } else {
                mis
            };
            let on = emitter[i] & facing;
            for k in 0..4 {
                let le = em.le(i, self.lambda[k][i], self.illum[k][i]);
                let add = self.beta[k][i] * le * w;
                self.l[k][i] += if on { add } else { 0.0 };
            }
        }

        // Paths at the depth limit end here.
        for i in 0..W {
            if act[i] && self.depth[i] == wf.max_depth {
                self.active &= !(1 << i);
            }
        }
        let act: [bool; W] = std::array::from_fn(|i| self.active & (1 << i) != 0);
        for i in 0..W {
            self.depth[i] += act[i] as u32;
        }

        // The BSDF: the reflectance over pi of diffuse lanes, the frame around n (as
        // `Frame::from_z`, the frame of isotropic lobes) and wo in it.
        let mut diffuse = [false; W];
        let (mut ra, mut rb, mut c0, mut c1, mut c2) =
            ([0.0; W], [0.0; W], [0.0; W], [0.0; W], [0.0; W]);
        for i in 0..W {
            match kind[i] {
                Kind::Diffuse { a, b, c } => {
                    diffuse[i] = true;
                    (ra[i], rb[i]) = (a, b);
                    [c0[i], c1[i], c2[i]] = c;
                }
                Kind::Dielectric(_) => {}
            }
        }
        let mut r = [[0.0f32; W]; 4];
        let mut black = [true; W];
        for k in 0..4 {
            for i in 0..W {
                let sig = SigmoidPolynomial {
                    c: [c0[i], c1[i], c2[i]],
                };
                let s = ra[i] + rb[i] * sig.eval(self.lambda[k][i]);
                let s = s.max(0.0).min(1.0);
                black[i] &= s == 0.0;
                r[k][i] = s * FRAC_1_PI;
            }
        }
        let mut sx = V3::default();
        let mut sy = V3::default();
        let mut wo_l = V3::default();
        for i in 0..W {
            let f = Frame::from_z(ns.get(i));
            sx.set(i, f.x);
            sy.set(i, f.y);
            wo_l.set(i, f.to_local(wo.get(i)));
        }

        // Light sampling (diffuse lanes; the others draw the same numbers unused).
        let ul = get_1d(&mut self.rng);
        let (lu0, lu1) = get_2d(&mut self.rng);
        let mut ll = LightLanes::default();
        let mut chosen = [false; W];
        for i in 0..W {
            if let Some((li, _)) = scene.light_sampler.sample(ul[i]) {
                ll.set(i, &wf.lights[li]);
                chosen[i] = true;
            }
        }
        let mut sh_o = V3::default();
        let mut sh_d = V3::default();
        let mut direct = [[0.0f32; W]; 4];
        let mut shadow = [false; W];
        for i in 0..W {
            // Area sampling, as `shape::sample_triangle_from` from a surface.
            let b = sample_uniform_triangle(Vec2::new(lu0[i], lu1[i]));
            let pl = ll.v0.get(i) * b[0] + ll.v1.get(i) * b[1] + ll.v2.get(i) * b[2];
            let (pi, ni, woi) = (p.get(i), n.get(i), wo.get(i));
            let p_ref = offset_ray_origin(pi, ni, woi);
            let nl = ll.n.get(i);
            let pdf = uniform_area_pdf_to_solid_angle(p_ref, pl, nl, ll.area[i]);
            let wi = (pl - p_ref).normalize_or_zero();
            let facing = ll.two_sided[i] | (nl.dot(-wi) >= 0.0);
            // The BSDF's value and density (`Bsdf::eval_with_local_wo`).
            let wi_z = ns.get(i).dot(wi);
            let same = wi_z * wo_l.z[i] > 0.0;
            let cos = wi_z.abs();
            let p_l = ll.pmf[i] * pdf;
            let p_b = if same { cos * FRAC_1_PI } else { 0.0 };
            let g = power_heuristic(1.0, p_l, 1.0, p_b) / p_l;
            let good = act[i]
                & chosen[i]
                & diffuse[i]
                & (wo_l.z[i] != 0.0)
                & (pdf != 0.0)
                & pdf.is_finite()
                & (wi != Vec3::ZERO)
                & facing
                & same
                & !black[i];
            for k in 0..4 {
                let le = ll.le(i, self.lambda[k][i], self.illum[k][i]);
                let c = le * (r[k][i] * cos) * g;
                direct[k][i] = if good { self.beta[k][i] * c } else { 0.0 };
            }
            let so = offset_ray_origin(pi, ni, wi);
            let target = offset_ray_origin(pl, nl, -wi);
            sh_o.set(i, so);
            sh_d.set(i, target - so);
            shadow[i] = good;
        }
        // The unoccluded lanes as bits: rebuilding a lane array from the one-byte stores
        // of the loop below would stall the vector loads on store forwarding.
        let mut todo = (0..W).fold(0u32, |m, i| m | (shadow[i] as u32) << i);
        let mut lit = todo;
        while todo != 0 {
            let i = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            self.rays.shadow += 1;
            let ray = Ray {
                o: sh_o.get(i),
                d: sh_d.get(i),
                time: 0.0,
            };
            if scene.accel.occluded(&scene.shapes, &ray, 1.0 - 1e-4) {
                lit &= !(1 << i);
            }
        }
        for k in 0..4 {
            for i in 0..W {
                let on = (lit >> i) & 1 != 0;
                self.l[k][i] += if on { direct[k][i] } else { 0.0 };
            }
        }

        // BSDF sampling and Russian roulette.
        let uc = get_1d(&mut self.rng);
        let (bu0, bu1) = get_2d(&mut self.rng);
        let u_rr = get_1d(&mut self.rng);
        // Diffuse lanes: cosine-weighted on wo's side; weight f cos / pdf.
        let mut wi_l = V3::default();
        let mut weight = [[0.0f32; W]; 4];
        let mut pdf = [0.0f32; W];
        let mut ok = [false; W];
        for i in 0..W {
            // `DiffuseBxdf::sample_f`: cosine-weighted, mirrored onto wo's side.
            let h = sample_cosine_hemisphere(Vec2::new(bu0[i], bu1[i]));
            let z = if wo_l.z[i] < 0.0 { -h.z } else { h.z };
            wi_l.set(i, Vec3::new(h.x, h.y, z));
            let q = z.abs() * FRAC_1_PI;
            pdf[i] = q;
            for k in 0..4 {
                weight[k][i] = r[k][i] * (z.abs() / q);
            }
            ok[i] = diffuse[i] & !black[i] & (q != 0.0) & (z != 0.0);
        }
        let mut specular = [false; W];
        // Dielectric lanes, one at a time with the BxDF's own sampling (the checks are
        // `Bsdf::sample_f_with_local_wo`'s).
        for i in 0..W {
            let Kind::Dielectric(bxdf) = &kind[i] else {
                continue;
            };
            if !act[i] {
                continue;
            }
            (ok[i], specular[i]) = (false, true);
            let u = Vec2::new(bu0[i], bu1[i]);
            let Some(bs) = bxdf.sample_f(wo_l.get(i), uc[i], u, TransportMode::Radiance) else {
                continue;
            };
            if bs.f.is_zero() || bs.pdf == 0.0 || bs.wi.z == 0.0 {
                continue;
            }
            wi_l.set(i, bs.wi);
            pdf[i] = bs.pdf;
            let w = bs.f * (bs.wi.z.abs() / bs.pdf);
            for k in 0..4 {
                weight[k][i] = w.0[k];
            }
            if bs.is_transmission() {
                self.eta_scale[i] *= bs.eta * bs.eta;
            }
            ok[i] = true;
        }
        let mut alive = [false; W];
        for i in 0..W {
            let frame = Frame {
                x: sx.get(i),
                y: sy.get(i),
                z: ns.get(i),
            };
            let wi = frame.from_local(wi_l.get(i));
            let mut mx = f32::MIN;
            for k in 0..4 {
                self.beta[k][i] *= weight[k][i];
                mx = mx.max(self.beta[k][i] * self.eta_scale[i]);
            }
            let (pi, ni) = (p.get(i), n.get(i));
            self.prev_p.set(i, pi);
            self.prev_pdf[i] = pdf[i];
            self.prev_specular[i] = specular[i];
            self.o.set(i, offset_ray_origin(pi, ni, wi));
            self.d.set(i, wi);
            let roulette = (mx < 1.0) & (self.depth[i] > 1);
            let q = (1.0 - mx).max(0.0);
            let killed = roulette & (u_rr[i] < q);
            let div = if roulette { 1.0 - q } else { 1.0 };
            let mut zero = true;
            for k in 0..4 {
                self.beta[k][i] /= div;
                zero &= self.beta[k][i] == 0.0;
            }
            alive[i] = act[i] & ok[i] & (wo_l.z[i] != 0.0) & !killed & !zero;
        }
        self.active = (0..W).fold(0, |m, i| m | (alive[i] as u32) << i);
        started & !self.active
    }
}

/// Renders `count` samples (from `first`) of every pixel of the tile `x0..x1, y0..y1`
/// (film pixel coordinates; `offset` turns them into image ones) into `px`, in row
/// order, with the lanes of one [`Lanes`]; returns the number of non-finite samples.
#[allow(clippy::too_many_arguments)]
pub fn render_tile(
    scene: &Scene,
    wf: &Wavefront,
    filter: &FilterSampler,
    sampler: &mut Sampler,
    px: &mut [Pixel],
    (x0, y0, x1): (u32, u32, u32),
    (bx, by): (u32, u32),
    (first, count): (u32, u32),
    rays: &mut RayCounter,
) -> u64 {
    let mut lanes = Lanes::default();
    let width = x1 - x0;
    let mut job = [0usize; W];
    let mut filter_w = [0.0f32; W];
    let mut camera_w = [0.0f32; W];
    let mut lambdas = [SampledWavelengths::from_parts([550.0; 4], [1.0; 4]); W];
    let (mut next, jobs) = (0u64, px.len() as u64 * count as u64);
    let (exposure, max_c) = (scene.settings.exposure, scene.settings.max_component);
    let mut bad = 0;
    loop {
        // Refill the idle lanes with the next samples, pixel by pixel.
        let mut idle = !lanes.active & ALL_LANES;
        while idle != 0 && next < jobs {
            let i = idle.trailing_zeros() as usize;
            let k = (next / count as u64) as usize;
            let s = first + (next % count as u64) as u32;
            next += 1;
            let (x, y) = (x0 + k as u32 % width + bx, y0 + k as u32 / width + by);
            let (p_film, weight) = film_position(filter, (x, y), s, sampler);
            match camera_ray(scene, p_film, sampler) {
                (Some(c), lambda) => {
                    lanes.start(wf, i, &c.ray, &lambda, sampler.rng_state());
                    idle &= idle - 1;
                    (job[i], filter_w[i], camera_w[i], lambdas[i]) = (k, weight, c.weight, lambda);
                }
                // A ray the lens blocks is a sample of zero.
                (None, lambda) => px[k].add(SampledSpectrum::ZERO, &lambda, weight, max_c),
            }
        }
        if lanes.active == 0 {
            break;
        }
        let mut ended = lanes.step(scene, wf);
        while ended != 0 {
            let i = ended.trailing_zeros() as usize;
            ended &= ended - 1;
            let l = lanes.radiance(i) * camera_w[i];
            if l.is_finite() {
                px[job[i]].add(l * exposure, &lambdas[i], filter_w[i], max_c);
            } else {
                bad += 1;
                px[job[i]].add_dropped(filter_w[i]);
            }
        }
    }
    rays.add(&lanes.rays);
    bad
}
