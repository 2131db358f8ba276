//! pbrt-v4's `RealisticCamera` (PBR book 4th ed. section 5.3; pbrt-v4
//! `src/pbrt/cameras.cpp`): a stack of spherical lens interfaces and aperture stops in
//! front of the film, traced exactly. The film sits at z = 0 of camera space with the
//! lens towards +z; lengths are in metres (lens files give millimetres). The film is
//! placed by pbrt's thick-lens focusing, rays are aimed at the exit pupil's bounds for
//! the film point's radial segment, and a ray's weight is cos^4(theta) / (pdf z_rear^2)
//! (the film's irradiance, E = integral L cos^4 theta / z_rear^2 dA over the rear plane).
//!
//! prism extension: an element's index of refraction may be a spectrum (a named
//! spectrum or `[lambda eta ...]` pairs in place of the eta number); such a lens is
//! dispersive and is traced at the path's hero wavelength.

use crate::spectrum::named::named_spectrum;
use crate::spectrum::Spectrum;
use glam::{DVec2, DVec3, Vec2, Vec3};

/// Radial film segments with their own exit-pupil bounds (pbrt-v4 uses 64).
const PUPIL_SEGMENTS: usize = 64;
/// Rays traced per segment to find its exit-pupil bounds.
const PUPIL_SAMPLES: u32 = 1 << 14;
/// The wavelength (nm) a dispersive lens is focused and framed at: the peak of Y.
pub const DESIGN_WAVELENGTH: f32 = 550.0;

/// The index of refraction of the medium behind an interface (towards the film).
#[derive(Clone, Debug)]
pub enum LensEta {
    /// pbrt-v4's scalar eta; 0 means air (as the aperture stops' entries).
    Constant(f32),
    /// A dispersive glass: eta as a function of wavelength (nm).
    Spectrum(Spectrum),
}

impl LensEta {
    /// eta at `lambda` nm, with 0 read as air.
    #[inline]
    pub fn at(&self, lambda: f32) -> f64 {
        let v = match self {
            LensEta::Constant(c) => *c,
            LensEta::Spectrum(s) => s.eval(lambda),
        };
        if v == 0.0 {
            1.0
        } else {
            v as f64
        }
    }
}

/// One interface of the lens system, in metres.
#[derive(Clone, Debug)]
pub struct LensElement {
    /// Signed radius of curvature (positive: centre towards the film); 0 for a stop.
    pub curvature_radius: f64,
    /// Distance along the axis to the next interface (to the film for the last one).
    pub thickness: f64,
    pub eta: LensEta,
    pub aperture_radius: f64,
}

impl LensElement {
    /// Whether this is an aperture stop (a flat opening, no refraction).
    pub fn is_stop(&self) -> bool {
        self.curvature_radius == 0.0
    }
}

/// A lens-file error at a 1-based line and column.
#[derive(Clone, Debug, PartialEq)]
pub struct LensFileError {
    pub line: u32,
    pub col: u32,
    pub message: String,
}

/// A lens file's token: its text and where it starts.
struct Token<'a> {
    text: &'a str,
    line: u32,
    col: u32,
}

fn tokens(text: &str) -> Vec<Token<'_>> {
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        let mut start = None;
        let mut col = 0u32;
        for (i, c) in line.char_indices() {
            col += 1;
            let sep = c.is_whitespace() || c == '[' || c == ']';
            if sep {
                if let Some((s, sc)) = start.take() {
                    out.push(Token {
                        text: &line[s..i],
                        line: ln as u32 + 1,
                        col: sc,
                    });
                }
                if c != ' ' && !c.is_whitespace() {
                    out.push(Token {
                        text: &line[i..i + 1],
                        line: ln as u32 + 1,
                        col,
                    });
                }
            } else if start.is_none() {
                start = Some((i, col));
            }
        }
        if let Some((s, sc)) = start {
            out.push(Token {
                text: &line[s..],
                line: ln as u32 + 1,
                col: sc,
            });
        }
    }
    out
}

/// Parses a lens file: pbrt-v4's format (whitespace-separated numbers, `#` comments, 4
/// per interface from the object side: curvature radius, thickness, eta, aperture
/// diameter, in mm; radius 0 for an aperture stop), where prism also accepts, in place
/// of the eta number, a named spectrum (`glass-BK7`) or `[lambda eta lambda eta ...]`
/// pairs (nm), which make the element dispersive.
pub fn parse_lens_file(text: &str) -> Result<Vec<LensElement>, LensFileError> {
    let toks = tokens(text);
    let err = |t: &Token, m: String| LensFileError {
        line: t.line,
        col: t.col,
        message: m,
    };
    let number = |t: &Token, what: &str| -> Result<f64, LensFileError> {
        match t.text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(err(
                t,
                format!("expected a number ({what}), found \"{}\"", t.text),
            )),
        }
    };
    let mut elements = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        let first = &toks[i];
        let field = |i: &mut usize, what: &str| -> Result<&Token, LensFileError> {
            let t = toks.get(*i).ok_or_else(|| {
                err(
                    toks.last().unwrap_or(first),
                    format!("the last lens element is incomplete: missing its {what} (each element has 4 values)"),
                )
            })?;
            *i += 1;
            Ok(t)
        };
        let t = field(&mut i, "curvature radius")?;
        let radius = number(t, "curvature radius")?;
        let t = field(&mut i, "thickness")?;
        let thickness = number(t, "thickness")?;
        if thickness < 0.0 {
            return Err(err(
                t,
                format!("thickness {thickness} must not be negative"),
            ));
        }
        let t = field(&mut i, "eta")?;
        let eta = if t.text == "[" {
            let open = t;
            let mut pairs = Vec::new();
            let mut vals = Vec::new();
            loop {
                let t = toks
                    .get(i)
                    .ok_or_else(|| err(open, "unterminated '[' (missing ']')".into()))?;
                i += 1;
                if t.text == "]" {
                    break;
                }
                vals.push((number(t, "wavelength or eta")?, t));
            }
            if vals.len() < 2 || vals.len() % 2 != 0 {
                return Err(err(
                    open,
                    format!(
                        "an inline eta spectrum needs (wavelength, eta) pairs, found {} values",
                        vals.len()
                    ),
                ));
            }
            for w in vals.chunks(2) {
                if w[1].0 <= 0.0 {
                    return Err(err(w[1].1, format!("eta {} must be positive", w[1].0)));
                }
                if let Some(&(prev, _)) = pairs.last() {
                    if (w[0].0 as f32) <= prev {
                        return Err(err(w[0].1, "wavelengths must increase".into()));
                    }
                }
                pairs.push((w[0].0 as f32, w[1].0 as f32));
            }
            LensEta::Spectrum(Spectrum::from_pairs(&pairs))
        } else if t.text.starts_with(|c: char| c.is_ascii_alphabetic()) {
            match named_spectrum(t.text) {
                Some(s) => LensEta::Spectrum(s),
                None => {
                    return Err(err(
                        t,
                        format!(
                            "no named spectrum \"{}\" for the index of refraction; give eta as a number or as [wavelength eta ...] pairs",
                            t.text
                        ),
                    ))
                }
            }
        } else {
            let v = number(t, "eta")?;
            if v < 0.0 {
                return Err(err(t, format!("eta {v} must not be negative")));
            }
            LensEta::Constant(v as f32)
        };
        let t = field(&mut i, "aperture diameter")?;
        let diameter = number(t, "aperture diameter")?;
        if diameter <= 0.0 {
            return Err(err(
                t,
                format!("aperture diameter {diameter} must be positive"),
            ));
        }
        elements.push(LensElement {
            curvature_radius: radius * 1e-3,
            thickness: thickness * 1e-3,
            eta,
            aperture_radius: diameter * 0.5e-3,
        });
    }
    Ok(elements)
}

/// The refracted direction of unit `d` at a surface with normal `n` facing against
/// `d`, going from index `eta_i` to `eta_t`; `None` at total internal reflection.
#[inline]
fn refract(d: DVec3, n: DVec3, eta_i: f64, eta_t: f64) -> Option<DVec3> {
    let eta = eta_i / eta_t;
    let cos_i = -n.dot(d);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(eta * d + (eta * cos_i - cos_t) * n)
}

/// The hit of a lens-space ray with the sphere of `radius` centred on the axis at
/// `z_centre`: the cap the lens uses (the vertex side), with the normal facing the ray.
#[inline]
fn hit_sphere(radius: f64, z_centre: f64, o: DVec3, d: DVec3) -> Option<(f64, DVec3)> {
    let oc = o - DVec3::new(0.0, 0.0, z_centre);
    let a = d.length_squared();
    let b = 2.0 * d.dot(oc);
    let c = oc.length_squared() - radius * radius;
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    // The numerically stable pair of roots.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (mut t0, mut t1) = (q / a, c / q);
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    let closer = (d.z > 0.0) ^ (radius < 0.0);
    let t = if closer { t0 } else { t1 };
    if !(t > 0.0) {
        return None;
    }
    let n = (oc + t * d).normalize();
    Some((t, if n.dot(d) > 0.0 { -n } else { n }))
}

/// The paraxial cardinal points of one side of a lens, as camera-space z (distance in
/// front of the film).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cardinal {
    /// The principal plane.
    pub principal: f64,
    /// The focal point.
    pub focal: f64,
}

/// The thick-lens approximation: cardinal points on the film side and the scene side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThickLens {
    pub film: Cardinal,
    pub scene: Cardinal,
}

impl ThickLens {
    /// The effective focal length (film side).
    pub fn focal_length(&self) -> f64 {
        self.film.principal - self.film.focal
    }
}

/// A focused lens system with its film and exit-pupil bounds.
#[derive(Clone, Debug)]
pub struct LensSystem {
    elements: Vec<LensElement>,
    dispersive: bool,
    /// Half the film's physical size (m).
    film_half: DVec2,
    resolution: (u32, u32),
    /// Per radial segment of [0, film diagonal / 2]: [x0, x1, y0, y1] on the rear plane.
    pupils: Vec<[f64; 4]>,
}

/// Why a lens system cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum LensError {
    NoElements,
    /// No paraxial ray makes it through the lens.
    Blocked,
    /// The lens cannot image the focus distance onto a film behind it.
    CannotFocus(f64),
}

impl std::fmt::Display for LensError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            LensError::NoElements => write!(f, "the lens file has no elements"),
            LensError::Blocked => write!(
                f,
                "no paraxial ray passes the lens system (a stop or element blocks the axis, or the lens has no power)"
            ),
            LensError::CannotFocus(d) => write!(
                f,
                "the lens cannot focus at {d} m (closer than it can image onto the film)"
            ),
        }
    }
}

impl LensSystem {
    /// Focuses `elements` (from the object side; the last one's thickness is the first
    /// guess of the film distance) at `focus_distance` m from the film by pbrt-v4's
    /// thick-lens placement, for a film of diagonal `film_diagonal` m and `resolution`.
    pub fn new(
        mut elements: Vec<LensElement>,
        focus_distance: f64,
        film_diagonal: f64,
        resolution: (u32, u32),
    ) -> Result<Self, LensError> {
        if elements.is_empty() {
            return Err(LensError::NoElements);
        }
        let aspect = resolution.1 as f64 / resolution.0 as f64;
        let x = (film_diagonal * film_diagonal / (1.0 + aspect * aspect)).sqrt();
        let dispersive = elements
            .iter()
            .any(|e| matches!(e.eta, LensEta::Spectrum(_)));
        let mut lens = Self {
            elements: Vec::new(),
            dispersive,
            film_half: DVec2::new(x, x * aspect) * 0.5,
            resolution,
            pupils: Vec::new(),
        };
        std::mem::swap(&mut lens.elements, &mut elements);
        let rear = lens.focus_thick_lens(focus_distance, DESIGN_WAVELENGTH)?;
        lens.elements.last_mut().expect("non-empty").thickness = rear;
        let r_max = lens.film_half.length();
        let mut lambdas = vec![DESIGN_WAVELENGTH];
        if dispersive {
            lambdas.extend([360.0, 830.0]);
        }
        lens.pupils = (0..PUPIL_SEGMENTS)
            .map(|i| {
                let r0 = r_max * i as f64 / PUPIL_SEGMENTS as f64;
                let r1 = r_max * (i + 1) as f64 / PUPIL_SEGMENTS as f64;
                lens.bound_exit_pupil(r0, r1, &lambdas)
            })
            .collect();
        Ok(lens)
    }

    /// The elements, focused (the last one's thickness is the film distance).
    pub fn elements(&self) -> &[LensElement] {
        &self.elements
    }

    /// Whether an element's eta varies with wavelength.
    pub fn is_dispersive(&self) -> bool {
        self.dispersive
    }

    /// The distance from the film to the rear element's vertex.
    pub fn rear_z(&self) -> f64 {
        self.elements.last().map_or(0.0, |e| e.thickness)
    }

    /// The distance from the film to the front element's vertex.
    pub fn front_z(&self) -> f64 {
        self.elements.iter().map(|e| e.thickness).sum()
    }

    /// Half the film's physical width and height (m).
    pub fn film_half_extent(&self) -> DVec2 {
        self.film_half
    }

    fn eta_behind(&self, i: usize, lambda: f32) -> f64 {
        self.elements[i].eta.at(lambda)
    }

    fn eta_before(&self, i: usize, lambda: f32) -> f64 {
        if i == 0 {
            1.0
        } else {
            self.elements[i - 1].eta.at(lambda)
        }
    }

    /// Traces a camera-space ray leaving the film towards the lens (+z) out into the
    /// scene, at `lambda` nm; `None` if an aperture blocks it or it reflects totally.
    pub fn trace_from_film(&self, o: DVec3, d: DVec3, lambda: f32) -> Option<(DVec3, DVec3)> {
        let flip = DVec3::new(1.0, 1.0, -1.0);
        let (mut o, mut d) = (o * flip, (d * flip).normalize());
        let mut z = 0.0;
        for i in (0..self.elements.len()).rev() {
            z -= self.elements[i].thickness;
            (o, d) = self.cross(i, z, o, d, lambda, true)?;
        }
        Some((o * flip, d * flip))
    }

    /// Traces a camera-space ray coming from the scene (towards -z) through the lens to
    /// its rear, at `lambda` nm.
    pub fn trace_from_scene(&self, o: DVec3, d: DVec3, lambda: f32) -> Option<(DVec3, DVec3)> {
        let flip = DVec3::new(1.0, 1.0, -1.0);
        let (mut o, mut d) = (o * flip, (d * flip).normalize());
        let mut z = -self.front_z();
        for i in 0..self.elements.len() {
            (o, d) = self.cross(i, z, o, d, lambda, false)?;
            z += self.elements[i].thickness;
        }
        Some((o * flip, d * flip))
    }

    /// The ray (in lens space, film at z = 0 and the lens along -z) across element `i`,
    /// whose vertex is at `z`: to the stop's plane or the element's sphere, clipped by
    /// its aperture, and refracted there; `towards_scene` says which way it travels.
    fn cross(
        &self,
        i: usize,
        z: f64,
        o: DVec3,
        d: DVec3,
        lambda: f32,
        towards_scene: bool,
    ) -> Option<(DVec3, DVec3)> {
        let e = &self.elements[i];
        let (t, n) = if e.is_stop() {
            let t = (z - o.z) / d.z;
            if !(t > 0.0) {
                return None;
            }
            (t, DVec3::ZERO)
        } else {
            hit_sphere(e.curvature_radius, z + e.curvature_radius, o, d)?
        };
        let o = o + t * d;
        if o.x * o.x + o.y * o.y > e.aperture_radius * e.aperture_radius {
            return None;
        }
        if e.is_stop() {
            return Some((o, d));
        }
        let (before, behind) = (self.eta_before(i, lambda), self.eta_behind(i, lambda));
        let d = if towards_scene {
            refract(d, n, behind, before)?
        } else {
            refract(d, n, before, behind)?
        };
        Some((o, d))
    }

    /// The cardinal points from a ray parallel to the axis at height `x` (`o_in`) and
    /// what the lens made of it: where it crosses the axis (the focal point) and where
    /// it reaches the incoming height (the principal plane).
    fn cardinal(x: f64, out: (DVec3, DVec3)) -> Option<Cardinal> {
        let (o, d) = out;
        if d.x == 0.0 {
            return None;
        }
        let tf = -o.x / d.x;
        let tp = (x - o.x) / d.x;
        Some(Cardinal {
            focal: o.z + tf * d.z,
            principal: o.z + tp * d.z,
        })
    }

    /// pbrt-v4's thick-lens approximation at `lambda`, from paraxial rays at a height of
    /// 1/1000 of the film's diagonal.
    pub fn thick_lens(&self, lambda: f32) -> Option<ThickLens> {
        let x = 1e-3 * 2.0 * self.film_half.length();
        let from_scene = self.trace_from_scene(
            DVec3::new(x, 0.0, self.front_z() + 1.0),
            DVec3::NEG_Z,
            lambda,
        )?;
        let from_film =
            self.trace_from_film(DVec3::new(x, 0.0, self.rear_z() - 1.0), DVec3::Z, lambda)?;
        Some(ThickLens {
            film: Self::cardinal(x, from_scene)?,
            scene: Self::cardinal(x, from_film)?,
        })
    }

    /// The rear element's distance from the film that images the plane `focus_distance`
    /// in front of the film sharply (paraxially), at `lambda`. Moving the lens by delta
    /// towards the scene, the object distance from the scene-side principal plane is
    /// u = D - p_s - delta and the image distance v = p_f + delta; 1/u + 1/v = 1/f is a
    /// quadratic in delta whose smaller root keeps the film near the focal plane.
    pub fn focus_thick_lens(&self, focus_distance: f64, lambda: f32) -> Result<f64, LensError> {
        let tl = self.thick_lens(lambda).ok_or(LensError::Blocked)?;
        let f = tl.focal_length();
        if !(f > 0.0) {
            return Err(LensError::Blocked);
        }
        let (a, b) = (focus_distance - tl.scene.principal, tl.film.principal);
        let c = (a + b) * (a + b - 4.0 * f);
        if !(c >= 0.0) || !(a + b > 0.0) {
            return Err(LensError::CannotFocus(focus_distance));
        }
        let delta = 0.5 * ((a - b) - c.sqrt());
        let rear = self.rear_z() + delta;
        if !(rear > 0.0) {
            return Err(LensError::CannotFocus(focus_distance));
        }
        Ok(rear)
    }

    /// The bounds on the rear plane of the rays from film points at radii [r0, r1] on
    /// the +x axis that pass the lens at any of `lambdas` (pbrt-v4's `BoundExitPupil`).
    fn bound_exit_pupil(&self, r0: f64, r1: f64, lambdas: &[f32]) -> [f64; 4] {
        let rear_r = self.elements.last().map_or(0.0, |e| e.aperture_radius);
        let h = 1.5 * rear_r;
        let z = self.rear_z();
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for k in 0..PUPIL_SAMPLES {
            let p_film = DVec3::new(
                r0 + (r1 - r0) * (k as f64 + 0.5) / PUPIL_SAMPLES as f64,
                0.0,
                0.0,
            );
            let (u0, u1) = (radical_inverse(2, k), radical_inverse(3, k));
            let p = DVec2::new(-h + 2.0 * h * u0, -h + 2.0 * h * u1);
            let inside = p.x >= b[0] && p.x <= b[1] && p.y >= b[2] && p.y <= b[3];
            if inside
                || lambdas.iter().any(|&l| {
                    self.trace_from_film(p_film, DVec3::new(p.x, p.y, z) - p_film, l)
                        .is_some()
                })
            {
                b = [b[0].min(p.x), b[1].max(p.x), b[2].min(p.y), b[3].max(p.y)];
            }
        }
        if !(b[1] > b[0] && b[3] > b[2]) {
            return [-h, h, -h, h];
        }
        // Grow by two sample spacings, as the samples only approach the true bounds.
        let grow = 2.0 * (2.0 * h * std::f64::consts::SQRT_2) / (PUPIL_SAMPLES as f64).sqrt();
        [b[0] - grow, b[1] + grow, b[2] - grow, b[3] + grow]
    }

    /// The exit-pupil bounds of the radial segment holding the film point at radius `r`.
    pub fn pupil_bounds(&self, r: f64) -> [f64; 4] {
        let i = (r / self.film_half.length() * PUPIL_SEGMENTS as f64) as usize;
        self.pupils[i.min(PUPIL_SEGMENTS - 1)]
    }

    /// The camera-space point of the film at raster position `p_raster`: pbrt-v4 flips x,
    /// so that the lens's inverted image comes out upright.
    pub fn film_point(&self, p_raster: Vec2) -> DVec3 {
        let s = DVec2::new(
            p_raster.x as f64 / self.resolution.0 as f64,
            p_raster.y as f64 / self.resolution.1 as f64,
        );
        let p = -self.film_half + 2.0 * self.film_half * s;
        DVec3::new(-p.x, p.y, 0.0)
    }

    /// A camera-space ray leaving the lens for film position `p_raster` (pixels) and
    /// lens sample `u`, at `lambda` nm, with its weight cos^4(theta) A / z_rear^2 (A the
    /// area of the exit-pupil bounds sampled uniformly); `None` when the ray is blocked.
    pub fn generate(&self, p_raster: Vec2, u: Vec2, lambda: f32) -> Option<(Vec3, Vec3, f32)> {
        let p_film = self.film_point(p_raster);
        let r = p_film.truncate().length();
        let [x0, x1, y0, y1] = self.pupil_bounds(r);
        let area = (x1 - x0) * (y1 - y0);
        let q = DVec2::new(x0 + (x1 - x0) * u.x as f64, y0 + (y1 - y0) * u.y as f64);
        // The bounds are for film points on +x: rotate them to the film point's angle.
        let (sin, cos) = if r > 0.0 {
            (p_film.y / r, p_film.x / r)
        } else {
            (0.0, 1.0)
        };
        let z = self.rear_z();
        let p_rear = DVec3::new(cos * q.x - sin * q.y, sin * q.x + cos * q.y, z);
        let d_film = (p_rear - p_film).normalize();
        let (o, d) = self.trace_from_film(p_film, d_film, lambda)?;
        let cos_theta = d_film.z;
        let w = cos_theta.powi(4) * area / (z * z);
        Some((o.as_vec3(), d.as_vec3(), w as f32))
    }
}

/// The radical inverse of `i` in `base` (van der Corput sequence).
fn radical_inverse(base: u32, mut i: u32) -> f64 {
    let inv = 1.0 / base as f64;
    let (mut f, mut r) = (inv, 0.0);
    while i > 0 {
        r += (i % base) as f64 * f;
        i /= base;
        f *= inv;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    const SINGLET: &str = "# biconvex\n 50 5 1.5 20\n-50 45 1 20\n";

    #[test]
    fn parses_pbrt_format_and_extensions() {
        let e = parse_lens_file(SINGLET).unwrap();
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].curvature_radius, 0.05);
        assert!((e[1].aperture_radius - 0.01).abs() < 1e-12);
        let e = parse_lens_file("50 5 [400 1.53 700 1.51] 20\n0 1 0 10").unwrap();
        assert!((e[0].eta.at(550.0) - 1.52).abs() < 1e-5);
        assert!(e[1].is_stop() && e[1].eta.at(500.0) == 1.0);
        let bad = parse_lens_file("50 5 1.5 20\n-50 45\n").unwrap_err();
        assert_eq!((bad.line, bad.col), (2, 5));
        // A named glass (prism extension): the glass's own index at every wavelength.
        let e = parse_lens_file("50 5 glass-BK7 20\n-50 45 glass-SF5 20").unwrap();
        let bk7 = crate::spectrum::dispersion::glass("glass-BK7")
            .unwrap()
            .model();
        let sf5 = crate::spectrum::dispersion::glass("glass-SF5")
            .unwrap()
            .model();
        for l in [420.0, 550.0, 680.0] {
            assert!((e[0].eta.at(l) - bk7.eval(l)).abs() < 1e-6, "{l}");
            assert!((e[1].eta.at(l) - sf5.eval(l)).abs() < 1e-6, "{l}");
        }
        assert!(e[0].eta.at(450.0) > e[0].eta.at(650.0) + 0.005);
        let bad = parse_lens_file("50 5 glass-nonesuch 20").unwrap_err();
        assert_eq!((bad.line, bad.col), (1, 6));
        assert!(bad.message.contains("glass-nonesuch"));
        let bad = parse_lens_file("50 x 1.5 20").unwrap_err();
        assert_eq!((bad.line, bad.col), (1, 4));
        assert!(parse_lens_file("50 5 [400 1.5 700] 20").is_err());
    }

    /// Refraction obeys Snell's law and keeps the direction unit.
    #[test]
    fn refraction_follows_snell() {
        let d = DVec3::new(0.6, 0.0, -0.8);
        let t = refract(d, DVec3::Z, 1.0, 1.5).unwrap();
        assert!((t.length() - 1.0).abs() < 1e-12);
        assert!((0.6 - 1.5 * t.x).abs() < 1e-12);
        assert!(refract(DVec3::new(0.8, 0.0, -0.6), DVec3::Z, 1.5, 1.0).is_none());
    }

    /// The exit-pupil bounds contain every film-to-rear ray that passes.
    #[test]
    fn exit_pupil_bounds_hold_the_passing_rays() {
        let lens =
            LensSystem::new(parse_lens_file(SINGLET).unwrap(), 2.0, 0.035, (64, 36)).unwrap();
        let z = lens.rear_z();
        for k in 0..20_000u32 {
            let r = lens.film_half_extent().length() * radical_inverse(5, k);
            let p = DVec2::new(radical_inverse(2, k), radical_inverse(3, k)) * 0.03 - 0.015;
            let o = DVec3::new(r, 0.0, 0.0);
            if lens
                .trace_from_film(o, DVec3::new(p.x, p.y, z) - o, 550.0)
                .is_some()
            {
                let b = lens.pupil_bounds(r);
                assert!(p.x >= b[0] && p.x <= b[1] && p.y >= b[2] && p.y <= b[3]);
            }
        }
    }
}
