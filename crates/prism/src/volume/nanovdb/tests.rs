//! Reader tests against files laid out by the fixture writer.

use std::collections::BTreeMap;

use glam::{IVec3, Vec3};

use super::writer::{grid_buffer, segment_file, GridSpec, VERSION};
use super::*;
use crate::geometry::Bounds3;
use crate::volume::{DensityField, MajorantGrid};

/// A deterministic stream of values in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn int(&mut self, lo: i32, hi: i32) -> i32 {
        lo + ((self.next() * (hi - lo) as f32) as i32).min(hi - lo - 1)
    }
}

/// Voxels spread over several leaves, lower and upper nodes and two root tiles,
/// on both sides of zero, plus a dense 12^3 block for interpolation tests.
fn sparse_spec(name: &str, t: GridType) -> GridSpec {
    let mut s = GridSpec::new(name, t);
    let mut r = Lcg(7);
    for _ in 0..400 {
        let c = (r.int(-300, 300), r.int(-40, 200), r.int(-5000, 5000));
        s.voxels.insert(c, 0.5 + r.next() * 4.0);
    }
    for x in 2..14 {
        for y in -6..6 {
            for z in 60..72 {
                s.voxels.insert(
                    (x, y, z),
                    1.0 + 0.25 * x as f32 - 0.5 * y as f32 + 0.125 * z as f32,
                );
            }
        }
    }
    s
}

fn file_of(specs: &[&GridSpec], codec: Codec) -> Vec<u8> {
    let bufs: Vec<(&str, Vec<u8>)> = specs
        .iter()
        .map(|s| (s.name.as_str(), grid_buffer(s)))
        .collect();
    segment_file(&bufs, codec)
}

#[test]
fn float_values_tiles_and_background() {
    let mut spec = sparse_spec("density", GridType::FLOAT);
    spec.background = 0.25;
    spec.tiles.push((1, IVec3::new(800, 8, 16), 7.0)); // an 8^3 tile in a lower node
    spec.tiles.push((2, IVec3::new(-1280, 128, 0), 9.0)); // a 128^3 tile in an upper node
    spec.tiles.push((3, IVec3::new(8192, 0, 0), 11.0)); // a root tile
    let f = NanoVdbFile::from_bytes(file_of(&[&spec], Codec::None), "test.nvdb").unwrap();
    let g = f.float_grid("density").unwrap();
    for (&(x, y, z), &v) in &spec.voxels {
        assert_eq!(g.value(IVec3::new(x, y, z)), v, "({x},{y},{z})");
    }
    assert_eq!(g.value(IVec3::new(803, 15, 16)), 7.0);
    assert_eq!(g.value(IVec3::new(808, 8, 16)), 0.25);
    assert_eq!(g.value(IVec3::new(-1200, 255, 127)), 9.0);
    assert_eq!(g.value(IVec3::new(8192 + 4095, 17, 4095)), 11.0);
    assert_eq!(g.value(IVec3::new(8192 + 4096, 17, 4095)), 0.25);
    assert_eq!(g.value(IVec3::new(i32::MIN, i32::MAX, 0)), 0.25);
    assert_eq!(g.background(), 0.25);
    // Unset voxels inside allocated leaves are the background too.
    let mut misses = 0;
    let mut r = Lcg(99);
    for _ in 0..2000 {
        let c = (r.int(-300, 300), r.int(-40, 200), r.int(-5000, 5000));
        if !spec.voxels.contains_key(&c) {
            assert_eq!(g.value(IVec3::new(c.0, c.1, c.2)), 0.25);
            misses += 1;
        }
    }
    assert!(misses > 1000);
    let (up, lo, leaf) = g.node_counts();
    assert!(up >= 2 && lo > 10 && leaf > 100, "{up} {lo} {leaf}");
}

#[test]
fn metadata_and_named_grids() {
    let mut d = sparse_spec("density", GridType::FLOAT);
    d.voxel_size = 0.5;
    d.translation = Vec3::new(1.0, -2.0, 3.0);
    let mut t = GridSpec::new("temperature", GridType::FLOAT);
    t.voxels.insert((0, 0, 0), 1500.0);
    t.class = GridClass::UNKNOWN;
    let f = NanoVdbFile::from_bytes(file_of(&[&d, &t], Codec::None), "two.nvdb").unwrap();
    let infos = f.grids();
    assert_eq!(infos.len(), 2);
    assert_eq!(infos[0].name, "density");
    assert_eq!(infos[0].grid_type, GridType::FLOAT);
    assert_eq!(infos[0].grid_class, GridClass::FOG_VOLUME);
    assert_eq!(infos[0].voxel_count, d.voxels.len() as u64);
    assert_eq!(infos[0].voxel_size, DVec3::splat(0.5));
    assert_eq!(infos[0].version, Version(VERSION));
    assert_eq!(infos[0].version.to_string(), "32.6.0");
    assert_eq!(infos[1].name, "temperature");
    assert_eq!(infos[1].grid_class.name(), "Unknown");
    let min = d
        .voxels
        .keys()
        .fold(IVec3::splat(i32::MAX), |m, &(x, y, z)| {
            m.min(IVec3::new(x, y, z))
        });
    assert_eq!(infos[0].index_bbox.0, min);
    let want_min = min.as_dvec3() * 0.5 + DVec3::new(1.0, -2.0, 3.0);
    assert!((infos[0].world_bbox.0 - want_min).abs().max_element() < 1e-6);

    let temp = f.float_grid("temperature").unwrap();
    assert_eq!(temp.value(IVec3::ZERO), 1500.0);
    assert!(f.float_grid_if_present("Le").unwrap().is_none());
    let err = f.float_grid("Le").unwrap_err().to_string();
    assert!(
        err.contains("two.nvdb") && err.contains("\"Le\"") && err.contains("\"density\" (Float)"),
        "{err}"
    );

    // World mapping: index (2, -6, 60) sits at 0.5 * index + translation.
    let g = f.float_grid("density").unwrap();
    let p = g.index_to_world(Vec3::new(2.0, -6.0, 60.0));
    assert!((p - Vec3::new(2.0, -5.0, 33.0)).abs().max_element() < 1e-5);
    assert!(
        (g.world_to_index(p) - Vec3::new(2.0, -6.0, 60.0))
            .abs()
            .max_element()
            < 1e-4
    );
    let wb = g.world_bounds();
    assert!((wb.min - want_min.as_vec3()).abs().max_element() < 1e-4);
}

#[test]
fn codecs_give_identical_grids() {
    let spec = sparse_spec("density", GridType::FLOAT);
    let plain = NanoVdbFile::from_bytes(file_of(&[&spec], Codec::None), "none.nvdb").unwrap();
    let raw = plain.grid_buffer(0).unwrap();
    for codec in [Codec::Zip, Codec::Blosc] {
        let bytes = file_of(&[&spec], codec);
        assert!(bytes.len() < raw.len() / 2, "{codec:?} did not compress");
        let f = NanoVdbFile::from_bytes(bytes, "c.nvdb").unwrap();
        assert_eq!(f.grids()[0].codec, codec);
        assert_eq!(f.grid_buffer(0).unwrap(), raw, "{codec:?}");
        let g = f.float_grid("density").unwrap();
        for (&(x, y, z), &v) in spec.voxels.iter().step_by(7) {
            assert_eq!(g.value(IVec3::new(x, y, z)), v);
        }
    }
}

#[test]
fn raw_grid_buffers_without_segments() {
    let a = grid_buffer(&sparse_spec("density", GridType::FLOAT));
    let mut t = GridSpec::new("temperature", GridType::FLOAT);
    t.voxels.insert((1, 2, 3), 4.0);
    let mut bytes = a.clone();
    bytes.extend_from_slice(&grid_buffer(&t));
    let f = NanoVdbFile::from_bytes(bytes, "raw.nvdb").unwrap();
    assert_eq!(f.grids().len(), 2);
    assert_eq!(f.grids()[1].name, "temperature");
    assert_eq!(
        f.float_grid("temperature")
            .unwrap()
            .value(IVec3::new(1, 2, 3)),
        4.0
    );
    // The legacy magic ("NanoVDB0") on a raw grid is recognised by its version field.
    let mut legacy = a;
    legacy[..8].copy_from_slice(&MAGIC_LEGACY.to_le_bytes());
    let f = NanoVdbFile::from_bytes(legacy, "legacy.nvdb").unwrap();
    assert!(f.float_grid("density").is_ok());
}

#[test]
fn quantised_and_half_grids_decode_within_their_precision() {
    let base = sparse_spec("density", GridType::FLOAT);
    for (t, bits) in [
        (GridType::FP4, 4u32),
        (GridType::FP8, 8),
        (GridType::FP16, 16),
        (GridType::FPN, 1),
        (GridType::HALF, 11),
    ] {
        let mut spec = base.clone();
        spec.grid_type = t;
        spec.name = format!("g{}", t.0);
        let f = NanoVdbFile::from_bytes(file_of(&[&spec], Codec::Zip), "q.nvdb").unwrap();
        let g = f.float_grid(&spec.name).unwrap();
        assert_eq!(g.info().grid_type, t);
        // Leaf value ranges are at most [0, 5] here (background 0 included).
        let range = base.voxels.values().copied().fold(0.0f32, f32::max);
        let mut worst = 0.0f32;
        for (&(x, y, z), &v) in &spec.voxels {
            worst = worst.max((g.value(IVec3::new(x, y, z)) - v).abs());
        }
        let tol = if t == GridType::HALF {
            range * 2f32.powi(-(bits as i32))
        } else if t == GridType::FPN {
            // The coarsest leaves use 1-bit codes.
            range / 2.0
        } else {
            0.5 * range / ((1u32 << bits) - 1) as f32
        };
        assert!(
            worst <= tol * 1.0001 + 1e-6,
            "{}: error {worst} > {tol}",
            t.name()
        );
        assert!(
            worst > 0.0 || t == GridType::FP16,
            "{}: suspiciously exact",
            t.name()
        );
    }
    // FpN with 16-bit leaves only is nearly exact.
    let mut spec = base.clone();
    spec.grid_type = GridType::FPN;
    spec.fpn_log_bits = vec![4];
    let f = NanoVdbFile::from_bytes(file_of(&[&spec], Codec::None), "q.nvdb").unwrap();
    let g = f.float_grid("density").unwrap();
    for (&(x, y, z), &v) in &spec.voxels {
        assert!((g.value(IVec3::new(x, y, z)) - v).abs() < 1e-3);
    }
}

#[test]
fn trilinear_sampling_reproduces_linear_fields() {
    let spec = sparse_spec("density", GridType::FLOAT);
    let f = NanoVdbFile::from_bytes(file_of(&[&spec], Codec::None), "lin.nvdb").unwrap();
    let g = f.float_grid("density").unwrap();
    let field = |p: Vec3| 1.0 + 0.25 * p.x - 0.5 * p.y + 0.125 * p.z;
    let mut r = Lcg(3);
    let mut across_leaves = 0;
    for _ in 0..3000 {
        // Inside the dense block, whose stencils straddle leaf boundaries at x=8, y=0, z=64.
        let p = Vec3::new(
            2.0 + r.next() * 11.0,
            -6.0 + r.next() * 11.0,
            60.0 + r.next() * 11.0,
        );
        let got = g.sample_index(p);
        assert!((got - field(p)).abs() < 1e-4, "{p}: {got} vs {}", field(p));
        across_leaves += ((p.floor().as_ivec3() & 7).cmpeq(IVec3::splat(7))).any() as usize;
    }
    assert!(across_leaves > 300);
    // At voxel centres the sample is the voxel; half-way it is the mean by hand.
    assert_eq!(
        g.sample_index(Vec3::new(5.0, 1.0, 63.0)),
        g.value(IVec3::new(5, 1, 63))
    );
    let mid = g.sample_index(Vec3::new(7.5, -0.5, 63.5));
    let mut sum = 0.0;
    for c in [
        (7, -1, 63),
        (8, -1, 63),
        (7, 0, 63),
        (8, 0, 63),
        (7, -1, 64),
        (8, -1, 64),
        (7, 0, 64),
        (8, 0, 64),
    ] {
        sum += g.value(IVec3::new(c.0, c.1, c.2));
    }
    assert!((mid - sum / 8.0).abs() < 1e-5);
    // Outside all nodes: the background.
    assert_eq!(g.sample_index(Vec3::new(1.0e6, 0.5, 0.5)), 0.0);
    assert_eq!(g.sample_index(Vec3::splat(f32::NAN)), 0.0);
    // World sampling is index sampling after the map.
    let mut s2 = spec.clone();
    s2.voxel_size = 0.1;
    s2.translation = Vec3::new(-1.0, 0.0, 2.0);
    let f = NanoVdbFile::from_bytes(file_of(&[&s2], Codec::None), "w.nvdb").unwrap();
    let g = f.float_grid("density").unwrap();
    let pi = Vec3::new(6.3, -2.2, 66.6);
    let pw = pi * 0.1 + Vec3::new(-1.0, 0.0, 2.0);
    assert!((g.sample_world(pw) - field(pi)).abs() < 1e-3);
}

#[test]
fn region_maxima_bound_the_samples() {
    let mut spec = sparse_spec("density", GridType::FLOAT);
    spec.tiles.push((1, IVec3::new(800, 8, 16), 7.0));
    let f = NanoVdbFile::from_bytes(file_of(&[&spec], Codec::None), "m.nvdb").unwrap();
    let g = f.float_grid("density").unwrap();
    // Exact maxima of small index boxes, by brute force.
    let mut r = Lcg(11);
    for _ in 0..200 {
        let lo = IVec3::new(r.int(-40, 40), r.int(-10, 10), r.int(50, 80));
        let hi = lo + IVec3::new(r.int(0, 12), r.int(0, 12), r.int(0, 12));
        let mut want = g.background();
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    want = want.max(g.value(IVec3::new(x, y, z)));
                }
            }
        }
        assert_eq!(g.max_in_index_box(lo, hi), want, "{lo} {hi}");
    }
    assert_eq!(
        g.max_in_index_box(IVec3::new(801, 9, 17), IVec3::new(801, 9, 17)),
        7.0
    );
    // World boxes bound the interpolated density, and a majorant grid over the world
    // bounds bounds it along rays.
    let b = g.world_bounds();
    let m = MajorantGrid::from_field(&g, b, IVec3::splat(16));
    assert!(m.max() >= 7.0);
    for _ in 0..200 {
        let o = b.min + (b.max - b.min) * Vec3::new(r.next(), r.next(), r.next());
        let d = Vec3::new(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5).normalize();
        for s in m.ray_segments(o, d, 1.0e4) {
            for k in 0..=4 {
                let t = s.t_min + (s.t_max - s.t_min) * k as f32 / 4.0;
                let rho = g.density(o + d * t);
                assert!(rho <= s.max_density + 1e-4, "{rho} > {}", s.max_density);
            }
        }
    }
    let tight = g.max_density(Bounds3 {
        min: Vec3::new(2.0, -6.0, 60.0),
        max: Vec3::new(3.0, -5.0, 61.0),
    });
    let want = (1..=4)
        .flat_map(|x| (-7..=-4).flat_map(move |y| (59..=62).map(move |z| (x, y, z))))
        .map(|(x, y, z)| g.value(IVec3::new(x, y, z)))
        .fold(0.0f32, f32::max);
    assert_eq!(tight, want);
}

#[test]
fn unsupported_content_is_reported() {
    let spec = sparse_spec("density", GridType::FLOAT);
    let mut buf = grid_buffer(&spec);
    buf[636..640].copy_from_slice(&GridType::DOUBLE.0.to_le_bytes());
    let f =
        NanoVdbFile::from_bytes(segment_file(&[("density", buf)], Codec::None), "d.nvdb").unwrap();
    let e = f.float_grid("density").unwrap_err();
    assert!(matches!(e, NanoVdbError::Unsupported { .. }));
    assert!(
        e.to_string().contains("Double") && e.to_string().contains("d.nvdb"),
        "{e}"
    );

    let good = file_of(&[&spec], Codec::None);
    let mut v31 = good.clone();
    v31[8..12].copy_from_slice(&((31u32 << 21) | (5 << 10)).to_le_bytes());
    let e = NanoVdbFile::from_bytes(v31, "old.nvdb")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("31.5.0") && e.contains("old.nvdb"), "{e}");

    let mut codec = good.clone();
    codec[14] = 7;
    assert!(matches!(
        NanoVdbFile::from_bytes(codec, "c.nvdb"),
        Err(NanoVdbError::Unsupported { .. })
    ));

    let mut be = good.clone();
    be[..8].copy_from_slice(&MAGIC_FILE.to_be_bytes());
    let e = NanoVdbFile::from_bytes(be, "be.nvdb")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("big-endian"), "{e}");

    let mut vdb = vec![0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0];
    vdb.extend_from_slice(&[0; 64]);
    let e = NanoVdbFile::from_bytes(vdb, "x.vdb")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("OpenVDB"), "{e}");

    assert!(matches!(
        NanoVdbFile::open("/nonexistent/dir/a.nvdb"),
        Err(NanoVdbError::Io { .. })
    ));
}

#[test]
fn truncated_or_corrupted_files_are_errors_not_panics() {
    let mut spec = sparse_spec("density", GridType::FP8);
    spec.voxels = spec.voxels.into_iter().take(60).collect::<BTreeMap<_, _>>();
    for codec in [Codec::None, Codec::Zip, Codec::Blosc] {
        let good = file_of(&[&spec], codec);
        let mut r = Lcg(5);
        let try_read = |bytes: Vec<u8>| -> Result<(), NanoVdbError> {
            let f = NanoVdbFile::from_bytes(bytes, "fuzz.nvdb")?;
            let g = f.float_grid("density")?;
            // Queries on whatever decoded must not panic either.
            let _ = g.sample_world(Vec3::new(0.3, 0.2, 0.1));
            let _ = g.max_in_world_box(g.world_bounds());
            Ok(())
        };
        let mut errors = 0;
        for i in 0..120 {
            let cut = (good.len() as f32 * i as f32 / 120.0) as usize;
            let e = try_read(good[..cut].to_vec());
            if let Err(e) = &e {
                assert!(e.to_string().starts_with("fuzz.nvdb: "), "{e}");
            }
            errors += e.is_err() as usize;
        }
        assert_eq!(errors, 120, "{codec:?}: every truncation must fail");
        for _ in 0..300 {
            let mut bad = good.clone();
            for _ in 0..1 + r.int(0, 4) {
                let i = r.int(0, bad.len() as i32) as usize;
                bad[i] = (r.next() * 256.0) as u8;
            }
            let _ = try_read(bad);
        }
        // Flip the fields that steer the parse: counts, sizes and node offsets.
        for off in [12usize, 14, 16, 24, 136, 196, 212, 240, 248] {
            for v in [0u8, 1, 0x7f, 0xff] {
                let mut bad = good.clone();
                if off < bad.len() {
                    bad[off] = v;
                    let _ = try_read(bad);
                }
            }
        }
    }
}

#[test]
#[ignore = "timing only: cargo test --release -p prism --lib volume -- --ignored --nocapture"]
fn lookup_speed() {
    use crate::volume::{GridDensity, SampledGrid};
    use std::hint::black_box;
    use std::time::Instant;
    let n = 96;
    let mut spec = GridSpec::new("density", GridType::FLOAT);
    let mut r = Lcg(1);
    let mut dense = Vec::with_capacity(n * n * n);
    for z in 0..n as i32 {
        for y in 0..n as i32 {
            for x in 0..n as i32 {
                let v = r.next();
                spec.voxels.insert((x, y, z), v);
                dense.push(v);
            }
        }
    }
    let f = NanoVdbFile::from_bytes(file_of(&[&spec], Codec::None), "speed.nvdb").unwrap();
    let t = Instant::now();
    let g = f.float_grid("density").unwrap();
    println!(
        "decode {} voxels: {:.1} ms",
        n * n * n,
        t.elapsed().as_secs_f64() * 1e3
    );
    let pts: Vec<Vec3> = (0..1_000_000)
        .map(|_| Vec3::new(r.next(), r.next(), r.next()) * (n as f32 - 1.0))
        .collect();
    let t = Instant::now();
    let mut s = 0.0;
    for p in &pts {
        s += g.value(black_box(p.as_ivec3()));
    }
    black_box(s);
    println!(
        "NanoVdbGrid::value: {:.1} ns",
        t.elapsed().as_nanos() as f64 / pts.len() as f64
    );
    let t = Instant::now();
    for p in &pts {
        s += g.sample_index(black_box(*p));
    }
    black_box(s);
    println!(
        "NanoVdbGrid::sample_index: {:.1} ns",
        t.elapsed().as_nanos() as f64 / pts.len() as f64
    );
    let grid = SampledGrid::new(dense, n as i64, n as i64, n as i64).unwrap();
    let t = Instant::now();
    for p in &pts {
        s += grid.lookup(black_box(*p / n as f32));
    }
    black_box(s);
    println!(
        "SampledGrid::lookup: {:.1} ns",
        t.elapsed().as_nanos() as f64 / pts.len() as f64
    );
    let b = g.world_bounds();
    let t = Instant::now();
    let m = MajorantGrid::from_field(&g, b, IVec3::splat(16));
    println!(
        "16^3 majorant over the NanoVDB grid: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    let field = GridDensity { grid, bounds: b };
    let t = Instant::now();
    let m2 = MajorantGrid::from_field(&field, b, IVec3::splat(16));
    println!(
        "16^3 majorant over the dense grid: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(m.max(), m2.max());
    let t = Instant::now();
    let mut segs = 0;
    for i in 0..100_000 {
        let o = pts[i] - Vec3::splat(n as f32);
        let d = (pts[i + 1] - o).normalize();
        segs += m.ray_segments(black_box(o), d, 1e4).count();
    }
    println!(
        "DDA: {:.1} ns per ray, {:.1} segments per ray",
        t.elapsed().as_nanos() as f64 / 1e5,
        segs as f64 / 1e5
    );
}

/// The linear field of the committed fixtures `tests/fixtures/volume/linear.*`.
pub(crate) fn fixture_field(p: Vec3) -> f32 {
    1.0 + 0.5 * p.x + 0.25 * p.y - 0.125 * p.z
}

/// A 16^3 block of [`fixture_field`] at index 0..16, voxel size 0.1, translated by
/// (1, 2, 3), plus a 4^3 "temperature" grid of 1500.
pub(crate) fn fixture_voxels() -> BTreeMap<(i32, i32, i32), f32> {
    let mut v = BTreeMap::new();
    for x in 0..16 {
        for y in 0..16 {
            for z in 0..16 {
                v.insert(
                    (x, y, z),
                    fixture_field(Vec3::new(x as f32, y as f32, z as f32)),
                );
            }
        }
    }
    v
}

#[test]
#[ignore = "writes tests/fixtures/volume/linear.nvdb; run once with --ignored"]
fn write_nanovdb_fixture() {
    let mut d = GridSpec::new("density", GridType::FLOAT);
    d.voxels = fixture_voxels();
    d.voxel_size = 0.1;
    d.translation = Vec3::new(1.0, 2.0, 3.0);
    let mut t = GridSpec::new("temperature", GridType::FP16);
    for x in 0..4 {
        for y in 0..4 {
            for z in 0..4 {
                t.voxels.insert((x, y, z), 1500.0);
            }
        }
    }
    t.voxel_size = 0.1;
    t.translation = d.translation;
    let bytes = file_of(&[&d, &t], Codec::Zip);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/volume/linear.nvdb"
    );
    std::fs::write(path, bytes).unwrap();
}

#[test]
#[ignore = "long fuzz run: cargo test --release -p prism --lib fuzz_long -- --ignored"]
fn fuzz_long() {
    let mut spec = sparse_spec("density", GridType::FPN);
    spec.voxels = spec.voxels.into_iter().take(40).collect::<BTreeMap<_, _>>();
    spec.tiles.push((1, IVec3::new(800, 8, 16), 7.0));
    let mut r = Lcg(12345);
    let mut ok = 0;
    for codec in [Codec::None, Codec::Zip, Codec::Blosc] {
        let good = file_of(&[&spec], codec);
        for _ in 0..6000 {
            let mut bad = good.clone();
            for _ in 0..1 + r.int(0, 8) {
                let i = r.int(0, bad.len() as i32) as usize;
                bad[i] = (r.next() * 256.0) as u8;
            }
            if r.next() < 0.2 {
                bad.truncate(r.int(0, bad.len() as i32) as usize);
            }
            if let Ok(f) = NanoVdbFile::from_bytes(bad, "fuzz.nvdb") {
                if let Ok(g) = f.float_grid("density") {
                    let _ = g.sample_world(Vec3::new(1.5, 2.5, 3.5));
                    let _ = g.max_in_world_box(g.world_bounds());
                    ok += 1;
                }
            }
        }
    }
    println!("{ok} of 18000 mutated files still decoded");
}
