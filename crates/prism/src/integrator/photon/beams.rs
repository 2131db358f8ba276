//! Photon beams: the volume photons' paths kept as segments rather than points
//! (Jarosz, Nowrouzezahrai, Sadeghi and Jensen 2011, "A comprehensive theory of
//! volumetric radiance estimation using photon points and beams"), gathered along
//! camera rays by their "Beam x Beam 1D" estimate, made progressive as in Jarosz et al.
//! 2011, "Progressive photon beams".
//!
//! A beam is the stretch of medium a photon crosses between two events: from where it
//! was emitted, scattered or entered the medium, to its next real collision (where it
//! was absorbed or scattered, as delta tracking found it), a surface or the medium's
//! end. These are "short" beams: the photon's power is constant along the beam, and
//! the beam reaches distance t with probability T(t), the transmittance, so the beam's
//! own attenuation is in where beams end, for grids as for homogeneous media.
//!
//! A camera ray o + t w in a medium passes a beam x_b + s w_b at the distance u of the
//! two lines' closest approach, at t = t_c and s = s_b. Blurring each beam by a 1D
//! kernel of radius r across that common perpendicular, the radiance the ray receives
//! is
//!
//!   L = sum over beams with |u| < r, 0 <= t_c <= t_max, 0 <= s_b <= len:
//!       Phi sigma_s(x(t_c)) p(-w, -w_b) T(t_c) / (2 r sin theta)
//!
//! at each photon's wavelength, theta the angle between the two directions and Phi the
//! beam's power over the number of photon paths (1 / sin theta is the Jacobian from
//! the ray's and beam's parameters to the kernel's). Pairs closer to parallel than
//! `MIN_SIN` are left out: 1 / sin theta has a logarithmically infinite variance
//! there, and they carry a fraction of about 2 MIN_SIN / pi of isotropically spread
//! light (6e-4).
//!
//! A beam is indexed in pieces of at most a given length (`pieces`), so that a long beam
//! does not give the tree a box the size of the scene; a crossing is counted by the one
//! piece whose stretch [s0, s1) holds s_b.

use super::tree::{Bounded, BoxTree};
use super::Photon;
use crate::spectrum::SampledSpectrum;
use glam::Vec3;
use rayon::prelude::*;

/// Pairs of a camera ray and a beam more nearly parallel than this (sine of the angle)
/// are not counted.
pub const MIN_SIN: f32 = 1e-3;

/// Most pieces a beam is cut into.
const MAX_PIECES: u32 = 64;

/// A photon beam.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// The four photons at the beam's start: `p` the start, `d` the unit direction,
    /// their powers, wavelengths, depth, medium and extinction per unit density.
    pub photon: Photon,
    /// The medium's scattering coefficient per unit density at the four wavelengths.
    pub sigma_s: SampledSpectrum,
    pub len: f32,
}

/// A piece of a beam, as the tree stores it: the beam's line (start and unit
/// direction), the stretch [s0, s1) of it the piece covers, and the beam's index. The
/// crossing test needs nothing else, so only the beams a ray crosses are read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamPiece {
    pub p: Vec3,
    pub d: Vec3,
    pub s0: f32,
    pub s1: f32,
    pub beam: u32,
}

impl Bounded for BeamPiece {
    #[inline]
    fn bounds(&self) -> [Vec3; 2] {
        let (a, b) = (self.p + self.d * self.s0, self.p + self.d * self.s1);
        [a.min(b), a.max(b)]
    }
    #[inline]
    fn centre(&self) -> Vec3 {
        self.p + self.d * (0.5 * (self.s0 + self.s1))
    }
}

/// The beams of a photon pass and the tree over their pieces.
#[derive(Clone, Debug)]
pub struct BeamMap {
    beams: Vec<Beam>,
    tree: BoxTree<BeamPiece>,
}

impl BeamMap {
    /// The map of `beams`, indexed in pieces of at most `piece_len` (`pieces`).
    pub fn build(beams: Vec<Beam>, piece_len: f32) -> Self {
        let pieces: Vec<BeamPiece> = beams
            .par_iter()
            .enumerate()
            .flat_map_iter(|(i, b)| pieces(b, i as u32, piece_len))
            .collect();
        Self {
            beams,
            tree: BoxTree::build(pieces),
        }
    }

    /// Bytes held.
    pub fn memory(&self) -> usize {
        self.beams.capacity() * std::mem::size_of::<Beam>() + self.tree.memory()
    }

    /// Calls `f(beam, crossing)` for every beam the camera ray `o + t d` (t in
    /// [0, t_max], `d` unit) passes within `r` of.
    #[inline]
    pub fn for_each_crossing(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        r: f32,
        mut f: impl FnMut(&Beam, Crossing),
    ) {
        self.tree
            .for_each_box_near_segment(o, d, t_max, r, |piece| {
                if let Some(x) = crossing(o, d, t_max, piece, r) {
                    f(&self.beams[piece.beam as usize], x);
                }
            });
    }
}

/// The pieces of beam `b` (index `index`), each at most `piece_len` long (or a
/// `MAX_PIECES`th of the beam).
fn pieces(b: &Beam, index: u32, piece_len: f32) -> impl Iterator<Item = BeamPiece> + '_ {
    let len = b.len;
    let n = if len > 0.0 && len.is_finite() && piece_len > 0.0 {
        (len / piece_len).ceil().clamp(1.0, MAX_PIECES as f32) as u32
    } else {
        0
    };
    let step = len / n.max(1) as f32;
    (0..n).map(move |k| {
        let s0 = k as f32 * step;
        let s1 = if k + 1 == n {
            len
        } else {
            (k + 1) as f32 * step
        };
        BeamPiece {
            p: b.photon.p,
            d: b.photon.d,
            s0,
            s1,
            beam: index,
        }
    })
}

/// Where a camera ray passes a beam within the kernel's radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Distance along the camera ray of the closest approach.
    pub t: f32,
    /// 1 / sin theta.
    pub inv_sin: f32,
}

/// The closest approach of the camera ray `o + t d` (t in [0, t_max], `d` unit) to
/// the beam of `piece`, if within `r` and inside both the ray's stretch and the
/// piece's.
#[inline]
pub fn crossing(o: Vec3, d: Vec3, t_max: f32, piece: &BeamPiece, r: f32) -> Option<Crossing> {
    let (ob, db, s0, s1) = (piece.p, piece.d, piece.s0, piece.s1);
    let w0 = o - ob;
    let b = d.dot(db);
    let sin2 = 1.0 - b * b;
    if !(sin2 > MIN_SIN * MIN_SIN) {
        return None;
    }
    let (dd, e) = (d.dot(w0), db.dot(w0));
    let t = (b * e - dd) / sin2;
    let s = (e - b * dd) / sin2;
    if !(0.0..=t_max).contains(&t) || !(s0..s1).contains(&s) {
        return None;
    }
    if (w0 + d * t - db * s).length_squared() >= r * r {
        return None;
    }
    Some(Crossing {
        t,
        inv_sin: sin2.sqrt().recip(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::MediumId;

    fn beam(p: Vec3, d: Vec3, len: f32) -> Beam {
        Beam {
            photon: Photon {
                p,
                d,
                lambda: [550.0; 4],
                power: SampledSpectrum::ONE,
                depth: 0,
                caustic: false,
                medium: MediumId::VACUUM,
                sigma_t: SampledSpectrum::ZERO,
            },
            sigma_s: SampledSpectrum::ONE,
            len,
        }
    }

    fn crossings(map: &BeamMap, o: Vec3, d: Vec3, t_max: f32, r: f32) -> Vec<Crossing> {
        let mut v = Vec::new();
        map.for_each_crossing(o, d, t_max, r, |_, x| v.push(x));
        v
    }

    /// Pieces tile the beam exactly; the map finds a crossing once, at the closest
    /// approach, with 1 / sin theta.
    #[test]
    fn pieces_tile_and_crossings_are_counted_once() {
        let b = beam(Vec3::new(0.0, -1.0, 0.3), Vec3::Y, 2.0);
        let out: Vec<BeamPiece> = pieces(&b, 0, 0.3).collect();
        assert_eq!(out.len(), 7);
        assert_eq!(out[0].s0, 0.0);
        assert_eq!(out[6].s1, 2.0);
        for w in out.windows(2) {
            assert_eq!(w[0].s1, w[1].s0);
        }
        for p in &out {
            let [lo, hi] = p.bounds();
            assert!((lo.y - (-1.0 + p.s0)).abs() < 1e-6 && (hi.y - (-1.0 + p.s1)).abs() < 1e-6);
        }
        let map = BeamMap::build(vec![b], 0.3);
        // Rays through (0, 0.05, 0.3), on the beam where s = 1.05, one unit from o.
        for (dir, sin) in [
            (Vec3::X, 1.0f32),
            (Vec3::new(1.0, 1.0, 0.0).normalize(), 0.5f32.sqrt()),
        ] {
            let o = Vec3::new(0.0, 0.05, 0.3) - dir;
            let found = crossings(&map, o, dir, 5.0, 0.01);
            assert_eq!(found.len(), 1, "{dir}");
            assert!((found[0].t - 1.0).abs() < 1e-5);
            assert!((found[0].inv_sin - 1.0 / sin).abs() < 1e-4);
            // Beyond the radius, or with the ray too short, nothing.
            assert!(crossings(&map, o + Vec3::Z * 0.02, dir, 5.0, 0.01).is_empty());
            assert!(crossings(&map, o, dir, 0.9, 0.01).is_empty());
        }
        // Parallel rays are left out.
        assert!(crossings(&map, Vec3::new(0.0, -2.0, 0.3), Vec3::Y, 5.0, 0.01).is_empty());
    }

    /// The map finds exactly the crossings a scan of every beam finds.
    #[test]
    fn the_map_finds_what_a_scan_finds() {
        use crate::sampling::rng::SplitMix64;
        let mut rng = SplitMix64::new(11);
        let dir = |rng: &mut SplitMix64| {
            Vec3::new(
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            )
            .normalize()
        };
        let beams: Vec<Beam> = (0..3000)
            .map(|_| {
                let p = Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 2.0 - 1.0;
                beam(p, dir(&mut rng), 1.5 * rng.uniform())
            })
            .collect();
        let map = BeamMap::build(beams.clone(), 0.1);
        for _ in 0..200 {
            let o = Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 2.0 - 1.0;
            let d = dir(&mut rng);
            let (t_max, r) = (3.0 * rng.uniform(), 0.01 + 0.05 * rng.uniform());
            let mut got = Vec::new();
            map.for_each_crossing(o, d, t_max, r, |b, x| {
                got.push((b.photon.p.x.to_bits(), x.t.to_bits()))
            });
            got.sort_unstable();
            let mut want: Vec<(u32, u32)> = beams
                .iter()
                .filter_map(|b| {
                    let whole = BeamPiece {
                        p: b.photon.p,
                        d: b.photon.d,
                        s0: 0.0,
                        s1: b.len,
                        beam: 0,
                    };
                    crossing(o, d, t_max, &whole, r).map(|x| (b.photon.p.x.to_bits(), x.t))
                })
                .map(|(p, t)| (p, t.to_bits()))
                .collect();
            want.sort_unstable();
            assert_eq!(got.len(), want.len());
            for (g, w) in got.iter().zip(&want) {
                assert_eq!(g.0, w.0);
                assert!((f32::from_bits(g.1) - f32::from_bits(w.1)).abs() < 1e-5);
            }
        }
    }

    /// The kernel and its Jacobian: over a family of parallel rays, K / sin theta
    /// weighted by the area each ray stands for (perpendicular to the rays) integrates
    /// to the beam's length, the volume integral of a line's density, at any angle.
    #[test]
    fn kernel_integrates_to_the_beam() {
        use crate::sampling::rng::SplitMix64;
        let map = BeamMap::build(vec![beam(Vec3::ZERO, Vec3::Y, 1.0)], 0.25);
        let mut rng = SplitMix64::new(3);
        let r = 0.05;
        let n = 400_000;
        let z_range = 0.2;
        for &angle in &[0.0f32, 0.6, 1.2] {
            // The rays tilt out of the xz plane by `angle`, so sin theta = cos(angle).
            let dir = Vec3::new(angle.cos(), angle.sin(), 0.0);
            let mut sum = 0.0f64;
            for _ in 0..n {
                let (a, c) = rng.uniform2();
                // Rays through (0, y0, z0): y0 over [-1, 2], so the beam's [0, 1] is
                // inside the rays' reach, z0 over [-z_range/2, z_range/2].
                let y0 = -1.0 + 3.0 * a;
                let z0 = (c - 0.5) * z_range;
                let o = Vec3::new(0.0, y0, z0) - dir * 2.0;
                for x in crossings(&map, o, dir, 4.0, r) {
                    sum += (x.inv_sin / (2.0 * r)) as f64;
                }
            }
            // The rays cross the plane x = 0 at (y0, z0), an area element cos(angle)
            // dy dz perpendicular to them.
            let area_per_ray = 3.0 * z_range as f64 / n as f64 * angle.cos() as f64;
            let est = sum * area_per_ray;
            // A ray adds 0 or 1 / (2 r sin theta): hits are binomial with p = (2 r /
            // z_range) / 3 = 1/6, relative standard error sqrt((1 - p) / (n p)) = 0.35 %;
            // the tolerance is 5.7 of them.
            assert!((est - 1.0).abs() < 0.02, "angle {angle}: {est}");
        }
    }
}
