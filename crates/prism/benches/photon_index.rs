//! The photon map's spatial index, chosen by this benchmark (bench/README.md, "Photon
//! index"): prism's balanced box tree (`integrator::photon::tree`), kiddo's immutable
//! kd-tree and a hashed grid (cells of twice the radius, photons sorted by cell), on the
//! photons of the peer Cornell box and of its fog-filled form.
//!
//! For each: the build time over one SPPM iteration's photons, and the time of one
//! iteration's ball queries (one per pixel of a 256x256 image, at points where photons
//! land) at two radii. The box tree also answers the beam estimate's capsule queries,
//! which neither of the others does.
//!
//! `cargo bench -p prism --bench photon_index`; the peer scenes come from
//! `$PRISM_PEERS/scenes` (default `<repo>/../shared/peers/scenes`) and are skipped if
//! absent.

use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use prism::integrator::photon::tracer::{trace, MediaStore, PhotonSources, Store};
use prism::integrator::photon::tree::PhotonTree;
use prism::integrator::photon::Photon;
use prism::sampling::rng::{hash, SplitMix64};
use prism::scene::builder::{load_file, LoadOptions};
use prism::scene::Scene;
use rayon::prelude::*;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

/// Photon paths emitted per iteration (the SPPM tests' count at 256x256 is 100,000 to
/// 1,000,000).
const PATHS: u64 = 1_000_000;
/// Queries per iteration: one per pixel of 256x256.
const QUERIES: usize = 65_536;

fn photons(scene: &Scene, seed: u64) -> (Vec<Photon>, Vec<Photon>) {
    let sources = PhotonSources::new(scene).unwrap();
    let chunks: Vec<(Vec<Photon>, Vec<Photon>)> = (0..PATHS.div_ceil(4096))
        .into_par_iter()
        .map(|c| {
            let (mut s, mut v) = (Vec::new(), Vec::new());
            for i in c * 4096..((c + 1) * 4096).min(PATHS) {
                let mut rng = SplitMix64::new(hash(&[seed, i]));
                if let Some(e) = sources.emit(scene, &mut rng) {
                    trace(
                        scene,
                        &e,
                        &mut rng,
                        8,
                        false,
                        MediaStore::Points,
                        |store, ph| match store {
                            Store::Surface => s.push(ph),
                            Store::Volume => v.push(ph),
                            Store::Beam { .. } => {}
                        },
                    );
                }
            }
            (s, v)
        })
        .collect();
    let mut s = Vec::new();
    let mut v = Vec::new();
    for (a, b) in chunks {
        s.extend(a);
        v.extend(b);
    }
    (s, v)
}

/// Photons sorted by a hashed cell of side `cell`, with the sorted keys.
struct HashGrid {
    cell: f32,
    keys: Vec<u64>,
    photons: Vec<Photon>,
}

fn cell_key(c: [i32; 3]) -> u64 {
    hash(&[c[0] as u32 as u64, c[1] as u32 as u64, c[2] as u32 as u64])
}

impl HashGrid {
    fn build(mut photons: Vec<Photon>, cell: f32) -> Self {
        let key = |p: Vec3| cell_key((p / cell).floor().as_ivec3().to_array());
        photons.par_sort_unstable_by_key(|ph| key(ph.p));
        let keys = photons.iter().map(|ph| key(ph.p)).collect();
        Self {
            cell,
            keys,
            photons,
        }
    }

    /// The photons within `r` (at most half a cell) of `p`: the 2x2x2 cells around it.
    fn for_each_in_ball(&self, p: Vec3, r: f32, mut f: impl FnMut(&Photon)) {
        let g = p / self.cell - 0.5;
        let base = g.floor().as_ivec3();
        for dz in 0..2 {
            for dy in 0..2 {
                for dx in 0..2 {
                    let k = cell_key((base + glam::IVec3::new(dx, dy, dz)).to_array());
                    let lo = self.keys.partition_point(|&x| x < k);
                    for (i, ph) in self.photons[lo..].iter().enumerate() {
                        if self.keys[lo + i] != k {
                            break;
                        }
                        if (ph.p - p).length_squared() <= r * r {
                            f(ph);
                        }
                    }
                }
            }
        }
    }
}

fn seconds(f: impl FnOnce()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

fn main() {
    let peers = std::env::var_os("PRISM_PEERS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/peers"));
    println!("| scene | photons | index | build ms | queries r=0.01 ms | found | queries r=0.04 ms | found |");
    println!("|---|---|---|---|---|---|---|---|");
    for name in ["cornell", "cornell-fog"] {
        let file = peers.join(format!("scenes/{name}.pbrt"));
        if !file.exists() {
            eprintln!("skipped {name}: no peer harness at {}", peers.display());
            continue;
        }
        let scene = load_file(&file, LoadOptions::default()).unwrap().scene;
        let (surface, _) = photons(&scene, 1);
        // Query points: where a second pass's photons land (on the surfaces, like
        // visible points), one per pixel.
        let (others, _) = photons(&scene, 2);
        let step = (others.len() / QUERIES).max(1);
        let queries: Vec<Vec3> = others
            .iter()
            .step_by(step)
            .take(QUERIES)
            .map(|p| p.p)
            .collect();
        let n = surface.len();
        let sum_tree = |t: &PhotonTree, r: f32| -> (f64, usize) {
            queries
                .par_iter()
                .map(|&q| {
                    let (mut s, mut k) = (0.0f64, 0usize);
                    t.for_each_in_ball(q, r, |ph| {
                        s += ph.power[0] as f64;
                        k += 1;
                    });
                    (s, k)
                })
                .reduce(|| (0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
        };
        // Best of three for each timing.
        let best = |f: &dyn Fn() -> f64| (0..3).map(|_| f()).fold(f64::INFINITY, f64::min);

        // prism's box tree.
        let build = best(&|| seconds(|| drop(black_box(PhotonTree::build(surface.clone())))));
        let tree = PhotonTree::build(surface.clone());
        let mut row = format!("| {name} | {n} | box tree (prism) | {:.1} |", build * 1e3);
        for r in [0.01f32, 0.04] {
            let t = best(&|| {
                seconds(|| {
                    black_box(sum_tree(&tree, r));
                })
            });
            row += &format!(" {:.1} | {} |", t * 1e3, sum_tree(&tree, r).1);
        }
        println!("{row}");

        // kiddo.
        let points: Vec<[f32; 3]> = surface.iter().map(|p| p.p.to_array()).collect();
        let build = best(&|| {
            seconds(|| {
                drop(black_box(
                    ImmutableKdTree::<f32, 3>::new_from_slice(&points).unwrap(),
                ))
            })
        });
        let kd = ImmutableKdTree::<f32, 3>::new_from_slice(&points).unwrap();
        let mut row = format!(
            "| {name} | {n} | kiddo ImmutableKdTree | {:.1} |",
            build * 1e3
        );
        for r in [0.01f32, 0.04] {
            let run = || -> (f64, usize) {
                queries
                    .par_iter()
                    .map(|q| {
                        let found = kd
                            .query(&q.to_array())
                            .within::<SquaredEuclidean<f32>>(r * r)
                            .unsorted()
                            .execute();
                        let s: f64 = found
                            .iter()
                            .map(|x| surface[x.item as usize].power[0] as f64)
                            .sum();
                        (s, found.len())
                    })
                    .reduce(|| (0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
            };
            let t = best(&|| {
                seconds(|| {
                    black_box(run());
                })
            });
            row += &format!(" {:.1} | {} |", t * 1e3, run().1);
        }
        println!("{row}");

        // The hashed grid, built for each radius (its cells follow the radius).
        let mut row = format!("| {name} | {n} | hashed grid (cells 2r) |");
        let mut builds = Vec::new();
        let mut cols = String::new();
        for r in [0.01f32, 0.04] {
            builds.push(best(&|| {
                seconds(|| drop(black_box(HashGrid::build(surface.clone(), 2.0 * r))))
            }));
            let grid = HashGrid::build(surface.clone(), 2.0 * r);
            let run = || -> (f64, usize) {
                queries
                    .par_iter()
                    .map(|&q| {
                        let (mut s, mut k) = (0.0f64, 0usize);
                        grid.for_each_in_ball(q, r, |ph| {
                            s += ph.power[0] as f64;
                            k += 1;
                        });
                        (s, k)
                    })
                    .reduce(|| (0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
            };
            let t = best(&|| {
                seconds(|| {
                    black_box(run());
                })
            });
            cols += &format!(" {:.1} | {} |", t * 1e3, run().1);
        }
        row += &format!(" {:.1} / {:.1} |{cols}", builds[0] * 1e3, builds[1] * 1e3);
        println!("{row}");
    }
}
