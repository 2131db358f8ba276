//! OpenVDB reader tests on files laid out by a fixture writer that follows OpenVDB's
//! stream format (`Archive::write`, `writeCompressedValues`, node `writeTopology` and
//! `writeBuffers`).

use std::collections::BTreeMap;
use std::io::Write;

use glam::{IVec3, Vec3};

use super::*;
use crate::volume::nanovdb::blosc::compress_chunk;
use crate::volume::nanovdb::GridClass;
use crate::volume::DensityField;

#[derive(Clone)]
struct Spec {
    name: String,
    half: bool,
    compression: u32,
    background: f32,
    voxels: BTreeMap<(i32, i32, i32), f32>,
    /// Inactive voxels with other values than the background, to exercise the
    /// inactive-value metadata of mask compression.
    inactive: BTreeMap<(i32, i32, i32), f32>,
    root_tiles: Vec<(IVec3, f32, bool)>,
    lower_tiles: Vec<(IVec3, f32)>,
    affine: Option<[f64; 16]>,
    scale: f64,
    translation: DVec3,
}

impl Spec {
    fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            half: false,
            compression: COMPRESS_ZIP | COMPRESS_ACTIVE_MASK,
            background: 0.0,
            voxels: BTreeMap::new(),
            inactive: BTreeMap::new(),
            root_tiles: Vec::new(),
            lower_tiles: Vec::new(),
            affine: None,
            scale: 1.0,
            translation: DVec3::ZERO,
        }
    }
}

fn string(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

fn set(mask: &mut [u8], n: usize) {
    mask[n / 8] |= 1 << (n % 8);
}

fn data(out: &mut Vec<u8>, spec: &Spec, vals: &[f32]) {
    let raw: Vec<u8> = if spec.half {
        vals.iter().flat_map(|&v| half(v).to_le_bytes()).collect()
    } else {
        vals.iter().flat_map(|&v| v.to_le_bytes()).collect()
    };
    if spec.compression & COMPRESS_BLOSC != 0 {
        if raw.len() < 48 {
            out.extend_from_slice(&(-(raw.len() as i64)).to_le_bytes());
            out.extend_from_slice(&raw);
        } else {
            let c = compress_chunk(&raw, if spec.half { 2 } else { 4 }, 1 << 12, true);
            out.extend_from_slice(&(c.len() as i64).to_le_bytes());
            out.extend_from_slice(&c);
        }
    } else if spec.compression & COMPRESS_ZIP != 0 {
        let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        e.write_all(&raw).unwrap();
        let z = e.finish().unwrap();
        out.extend_from_slice(&(z.len() as i64).to_le_bytes());
        out.extend_from_slice(&z);
    } else {
        out.extend_from_slice(&raw);
    }
}

fn half(v: f32) -> u16 {
    if v == 0.0 {
        return 0;
    }
    let b = v.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    let m = (((b & 0x7f_ffff) + 0x1000) >> 13) as u16;
    if m & 0x400 != 0 {
        return sign | (((exp + 1) as u16) << 10);
    }
    sign | ((exp as u16) << 10) | m
}

/// `writeCompressedValues`: the metadata byte, inactive values, selection mask, data.
fn compressed(out: &mut Vec<u8>, spec: &Spec, vals: &[f32], mask: &[u8]) {
    let bg = spec.background;
    let inactive: Vec<f32> = (0..vals.len())
        .filter(|&i| mask[i / 8] & (1 << (i % 8)) == 0)
        .map(|i| vals[i])
        .collect();
    let masked = spec.compression & COMPRESS_ACTIVE_MASK != 0;
    let mut distinct: Vec<f32> = Vec::new();
    for &v in &inactive {
        if !distinct.contains(&v) {
            distinct.push(v);
        }
    }
    if !masked || distinct.len() > 2 {
        out.push(meta::NO_MASK_AND_ALL_VALS);
        data(out, spec, vals);
        return;
    }
    if distinct.len() <= 1 && distinct.first().is_none_or(|&v| v == bg) {
        out.push(meta::NO_MASK_OR_INACTIVE_VALS);
    } else if distinct == [-bg] {
        out.push(meta::NO_MASK_AND_MINUS_BG);
    } else if distinct.len() == 1 {
        out.push(meta::NO_MASK_AND_ONE_INACTIVE_VAL);
        out.extend_from_slice(&distinct[0].to_le_bytes());
    } else {
        out.push(meta::MASK_AND_TWO_INACTIVE_VALS);
        out.extend_from_slice(&distinct[0].to_le_bytes());
        out.extend_from_slice(&distinct[1].to_le_bytes());
        let mut sel = vec![0u8; vals.len() / 8];
        for i in 0..vals.len() {
            if mask[i / 8] & (1 << (i % 8)) == 0 && vals[i] == distinct[1] {
                set(&mut sel, i);
            }
        }
        out.extend_from_slice(&sel);
    }
    let active: Vec<f32> = (0..vals.len())
        .filter(|&i| mask[i / 8] & (1 << (i % 8)) != 0)
        .map(|i| vals[i])
        .collect();
    data(out, spec, &active);
}

/// A voxel of the writer: coordinate, value, active.
type Voxel = (IVec3, f32, bool);

fn key(c: IVec3, bits: i32) -> (i32, i32, i32) {
    let m = c & IVec3::splat(!((1 << bits) - 1));
    (m.x, m.y, m.z)
}

fn grid(spec: &Spec) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&spec.compression.to_le_bytes());
    out.extend_from_slice(&1u32.to_le_bytes());
    string(&mut out, "class");
    string(&mut out, "string");
    string(&mut out, "fog volume");
    if let Some(m) = spec.affine {
        string(&mut out, "AffineMap");
        for v in m {
            out.extend_from_slice(&v.to_le_bytes());
        }
    } else {
        string(&mut out, "ScaleTranslateMap");
        let s = DVec3::splat(spec.scale);
        for v in [spec.translation, s, s, 1.0 / s, 1.0 / (s * s), 0.5 / s] {
            for c in v.to_array() {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    out.extend_from_slice(&1i32.to_le_bytes());
    out.extend_from_slice(&spec.background.to_le_bytes());

    let all: BTreeMap<(i32, i32, i32), (f32, bool)> = spec
        .inactive
        .iter()
        .map(|(&k, &v)| (k, (v, false)))
        .chain(spec.voxels.iter().map(|(&k, &v)| (k, (v, true))))
        .collect();
    let mut leaves: BTreeMap<(i32, i32, i32), Vec<Voxel>> = BTreeMap::new();
    for (&(x, y, z), &(v, a)) in &all {
        let c = IVec3::new(x, y, z);
        leaves.entry(key(c, 3)).or_default().push((c, v, a));
    }
    let mut lowers: BTreeMap<(i32, i32, i32), ()> = leaves
        .keys()
        .map(|&(x, y, z)| (key(IVec3::new(x, y, z), 7), ()))
        .collect();
    for &(o, _) in &spec.lower_tiles {
        lowers.insert(key(o, 7), ());
    }
    let uppers: BTreeMap<(i32, i32, i32), ()> = lowers
        .keys()
        .map(|&(x, y, z)| (key(IVec3::new(x, y, z), 12), ()))
        .collect();

    out.extend_from_slice(&(spec.root_tiles.len() as u32).to_le_bytes());
    out.extend_from_slice(&(uppers.len() as u32).to_le_bytes());
    for &(o, v, a) in &spec.root_tiles {
        for c in o.to_array() {
            out.extend_from_slice(&c.to_le_bytes());
        }
        out.extend_from_slice(&v.to_le_bytes());
        out.push(a as u8);
    }
    let mut leaf_order = Vec::new();
    for &(ux, uy, uz) in uppers.keys() {
        let uo = IVec3::new(ux, uy, uz);
        for c in uo.to_array() {
            out.extend_from_slice(&c.to_le_bytes());
        }
        let mut child = vec![0u8; 4096];
        let value = vec![0u8; 4096];
        let mut kids = Vec::new();
        for &(lx, ly, lz) in lowers.keys() {
            let l = IVec3::new(lx, ly, lz);
            if key(l, 12) == (ux, uy, uz) {
                let r = (l - uo) / 128;
                let n = ((r.x << 10) | (r.y << 5) | r.z) as usize;
                set(&mut child, n);
                kids.push((n, l));
            }
        }
        kids.sort_by_key(|k| k.0);
        out.extend_from_slice(&child);
        out.extend_from_slice(&value);
        compressed(&mut out, spec, &vec![spec.background; 32768], &value);
        for (_, lo) in kids {
            let mut child = vec![0u8; 512];
            let mut value = vec![0u8; 512];
            let mut vals = vec![spec.background; 4096];
            let mut kids = Vec::new();
            for &(fx, fy, fz) in leaves.keys() {
                let f = IVec3::new(fx, fy, fz);
                if key(f, 7) == key(lo, 7) {
                    let r = (f - lo) / 8;
                    let n = ((r.x << 8) | (r.y << 4) | r.z) as usize;
                    set(&mut child, n);
                    kids.push((n, (fx, fy, fz)));
                }
            }
            for &(t, v) in &spec.lower_tiles {
                if key(t, 7) == key(lo, 7) {
                    let r = (t - lo) / 8;
                    let n = ((r.x << 8) | (r.y << 4) | r.z) as usize;
                    set(&mut value, n);
                    vals[n] = v;
                }
            }
            kids.sort();
            out.extend_from_slice(&child);
            out.extend_from_slice(&value);
            compressed(&mut out, spec, &vals, &value);
            for (_, f) in kids {
                let mut mask = [0u8; 64];
                for &(c, _, a) in &leaves[&f] {
                    if a {
                        set(
                            &mut mask,
                            (((c.x & 7) << 6) | ((c.y & 7) << 3) | (c.z & 7)) as usize,
                        );
                    }
                }
                out.extend_from_slice(&mask);
                leaf_order.push((f, mask));
            }
        }
    }
    for (f, mask) in leaf_order {
        out.extend_from_slice(&mask);
        let mut vals = [spec.background; 512];
        for &(c, v, _) in &leaves[&f] {
            vals[(((c.x & 7) << 6) | ((c.y & 7) << 3) | (c.z & 7)) as usize] = v;
        }
        compressed(&mut out, spec, &vals, &mask);
    }
    out
}

fn file(specs: &[&Spec]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&MAGIC.to_le_bytes());
    out.extend_from_slice(&224u32.to_le_bytes());
    out.extend_from_slice(&9u32.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.push(1);
    out.extend_from_slice(b"01234567-89ab-cdef-0123-456789abcdef");
    out.extend_from_slice(&1u32.to_le_bytes());
    string(&mut out, "creator");
    string(&mut out, "string");
    string(&mut out, "prism tests");
    out.extend_from_slice(&(specs.len() as u32).to_le_bytes());
    for s in specs {
        string(&mut out, &s.name);
        string(
            &mut out,
            if s.half {
                "Tree_float_5_4_3_HalfFloat"
            } else {
                "Tree_float_5_4_3"
            },
        );
        string(&mut out, "");
        let at = out.len();
        out.extend_from_slice(&[0u8; 24]);
        let g = grid(s);
        let start = out.len() as i64;
        out.extend_from_slice(&g);
        let end = out.len() as i64;
        out[at..at + 8].copy_from_slice(&start.to_le_bytes());
        out[at + 8..at + 16].copy_from_slice(&start.to_le_bytes());
        out[at + 16..at + 24].copy_from_slice(&end.to_le_bytes());
    }
    out
}

fn sample_spec(name: &str) -> Spec {
    let mut s = Spec::new(name);
    let mut r = 17u64;
    let mut next = || {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (r >> 40) as f32 / (1u64 << 24) as f32
    };
    for _ in 0..300 {
        let c = (
            (next() * 600.0) as i32 - 300,
            (next() * 200.0) as i32 - 50,
            (next() * 9000.0) as i32 - 4500,
        );
        s.voxels.insert(c, 0.25 + next() * 3.0);
    }
    for x in 0..10 {
        for y in 0..10 {
            for z in 0..10 {
                s.voxels.insert(
                    (x, y, z),
                    1.0 + 0.5 * x as f32 + 0.25 * y as f32 - 0.125 * z as f32,
                );
            }
        }
    }
    s
}

#[test]
fn float_grids_in_every_compression() {
    for compression in [
        0,
        COMPRESS_ACTIVE_MASK,
        COMPRESS_ZIP,
        COMPRESS_ZIP | COMPRESS_ACTIVE_MASK,
        COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK,
    ] {
        let mut s = sample_spec("density");
        s.compression = compression;
        s.background = 0.5;
        s.inactive.insert((1, 1, 20), 0.5); // the background: no metadata needed
                                            // Two distinct inactive values in one leaf (background and 2.0): a selection mask.
        s.inactive.insert((41, 3, 3), 2.0);
        s.inactive.insert((42, 3, 5), 2.0);
        s.voxels.insert((40, 3, 3), 1.5);
        // Leaves whose inactive voxels all hold minus the background, or one other value.
        s.voxels.insert((200, 200, 200), 3.0);
        s.voxels.insert((200, 208, 200), 3.0);
        for n in 1..512 {
            let (x, y, z) = (n >> 6, (n >> 3) & 7, n & 7);
            s.inactive.insert((200 + x, 200 + y, 200 + z), -0.5);
            s.inactive.insert((200 + x, 208 + y, 200 + z), 4.0);
        }
        s.lower_tiles.push((IVec3::new(800, 16, 8), 6.0));
        s.root_tiles.push((IVec3::new(-8192, 0, 0), 9.0, true));
        let f = VdbFile::from_bytes(file(&[&s]), "t.vdb").unwrap();
        assert_eq!(f.format_version(), 224);
        assert_eq!(f.grids()[0].grid_type, "Tree_float_5_4_3");
        let g = f.float_grid("density").unwrap();
        for (&(x, y, z), &v) in &s.voxels {
            assert_eq!(
                g.value(IVec3::new(x, y, z)),
                v,
                "{compression:#x} ({x},{y},{z})"
            );
        }
        for (&(x, y, z), &v) in &s.inactive {
            assert_eq!(
                g.value(IVec3::new(x, y, z)),
                v,
                "{compression:#x} inactive ({x},{y},{z})"
            );
        }
        assert_eq!(g.value(IVec3::new(43, 3, 3)), 0.5);
        assert_eq!(g.value(IVec3::new(207, 215, 207)), 4.0);
        assert_eq!(g.value(IVec3::new(805, 20, 15)), 6.0);
        assert_eq!(g.value(IVec3::new(-8000, 100, 4000)), 9.0);
        assert_eq!(g.value(IVec3::new(100_000, 0, 0)), 0.5);
        assert_eq!(g.background(), 0.5);
        assert_eq!(g.info().grid_class, GridClass::FOG_VOLUME);
        // Active count: voxels plus the 8^3 lower tile plus the 4096^3 root tile.
        assert_eq!(
            g.info().voxel_count,
            s.voxels.len() as u64 + 512 + 4096u64.pow(3)
        );
    }
}

#[test]
fn half_grids_maps_and_sampling() {
    let mut s = sample_spec("density");
    s.half = true;
    s.compression = COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK;
    s.scale = 0.25;
    s.translation = DVec3::new(1.0, 2.0, -3.0);
    let mut t = Spec::new("temperature");
    t.voxels.insert((0, 0, 0), 1200.0);
    let f = VdbFile::from_bytes(file(&[&s, &t]), "h.vdb").unwrap();
    let g = f.float_grid("density").unwrap();
    for (&(x, y, z), &v) in &s.voxels {
        let got = g.value(IVec3::new(x, y, z));
        assert!((got - v).abs() <= v.abs() * 2f32.powi(-11), "{got} vs {v}");
    }
    assert_eq!(
        f.float_grid("temperature").unwrap().value(IVec3::ZERO),
        1200.0
    );
    assert!(f.float_grid_if_present("Le").unwrap().is_none());
    // The linear block interpolates exactly (up to half precision) in world space.
    let pi = Vec3::new(3.3, 4.6, 2.2);
    let pw = pi * 0.25 + Vec3::new(1.0, 2.0, -3.0);
    let want = 1.0 + 0.5 * pi.x + 0.25 * pi.y - 0.125 * pi.z;
    assert!(
        (g.density(pw) - want).abs() < 5e-3,
        "{} vs {want}",
        g.density(pw)
    );
    assert!(
        (g.info().voxel_size - DVec3::splat(0.25))
            .abs()
            .max_element()
            < 1e-12
    );
    let b = g.world_bounds();
    assert!(b.min.cmple(pw).all() && b.max.cmpge(pw).all());

    // An affine map (row-vector convention): scale 2 on x, 1 on y, 0.5 on z, translate.
    let mut a = sample_spec("density");
    a.affine = Some([
        2.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 10.0, 20.0, 30.0, 1.0,
    ]);
    let f = VdbFile::from_bytes(file(&[&a]), "a.vdb").unwrap();
    let g = f.float_grid("density").unwrap();
    let p = g.index_to_world(Vec3::new(1.0, 2.0, 4.0));
    assert!(
        (p - Vec3::new(12.0, 22.0, 32.0)).abs().max_element() < 1e-5,
        "{p}"
    );
    assert_eq!(
        g.sample_world(Vec3::new(12.0, 22.0, 32.0)),
        g.value(IVec3::new(1, 2, 4))
    );
}

#[test]
fn unsupported_and_broken_files() {
    let s = sample_spec("density");
    let good = file(&[&s]);
    let e = VdbFile::from_bytes(good.clone(), "x.vdb")
        .unwrap()
        .float_grid("smoke")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("x.vdb") && e.contains("\"density\" (Tree_float_5_4_3)"),
        "{e}"
    );

    let mut old = good.clone();
    old[8..12].copy_from_slice(&221u32.to_le_bytes());
    let e = VdbFile::from_bytes(old, "old.vdb")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("221") && e.contains("old.vdb"), "{e}");

    // A double grid: rename the type in place (same length keeps offsets valid).
    let mut dbl = good.clone();
    let at = dbl
        .windows(16)
        .position(|w| w == b"Tree_float_5_4_3")
        .unwrap();
    dbl[at..at + 16].copy_from_slice(b"Tree_doubl_5_4_3");
    let e = VdbFile::from_bytes(dbl, "d.vdb")
        .unwrap()
        .float_grid("density")
        .unwrap_err();
    assert!(matches!(e, VdbError::Unsupported { .. }), "{e}");

    let mut frustum = good.clone();
    let at = frustum
        .windows(17)
        .position(|w| w == b"ScaleTranslateMap")
        .unwrap();
    frustum[at..at + 17].copy_from_slice(b"NonlinearFrustumM");
    let e = VdbFile::from_bytes(frustum, "f.vdb")
        .unwrap()
        .float_grid("density")
        .unwrap_err()
        .to_string();
    assert!(e.contains("NonlinearFrustumM"), "{e}");

    let nano = 0x3242_4456_6f6e_614eu64.to_le_bytes().to_vec();
    assert!(VdbFile::from_bytes(nano, "n.vdb")
        .err()
        .unwrap()
        .to_string()
        .contains("NanoVDB"));

    // Truncations and corruptions: errors, never panics.
    for i in 0..150 {
        let cut = good.len() * i / 150;
        let r = VdbFile::from_bytes(good[..cut].to_vec(), "cut.vdb")
            .and_then(|f| f.float_grid("density"));
        assert!(r.is_err(), "cut at {cut}");
    }
    let mut x = 3u64;
    for _ in 0..400 {
        let mut bad = good.clone();
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let i = (x >> 33) as usize % bad.len();
        bad[i] = (x >> 20) as u8;
        if let Ok(f) = VdbFile::from_bytes(bad, "bad.vdb") {
            if let Ok(g) = f.float_grid("density") {
                let _ = g.max_in_world_box(g.world_bounds());
            }
        }
    }
}

#[test]
#[ignore = "writes tests/fixtures/volume/linear.vdb; run once with --ignored"]
fn write_vdb_fixture() {
    let mut d = Spec::new("density");
    d.voxels = crate::volume::nanovdb::tests::fixture_voxels();
    d.compression = COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK;
    d.scale = 0.1;
    d.translation = DVec3::new(1.0, 2.0, 3.0);
    let bytes = file(&[&d]);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/volume/linear.vdb"
    );
    std::fs::write(path, bytes).unwrap();
}

#[test]
#[ignore = "long fuzz run: cargo test --release -p prism --lib fuzz_long -- --ignored"]
fn fuzz_long_vdb() {
    let mut s = sample_spec("density");
    s.voxels = s.voxels.into_iter().take(50).collect();
    s.lower_tiles.push((IVec3::new(800, 16, 8), 6.0));
    let mut x = 99u64;
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        x >> 20
    };
    let mut ok = 0;
    for compression in [
        0,
        COMPRESS_ZIP | COMPRESS_ACTIVE_MASK,
        COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK,
    ] {
        s.compression = compression;
        let good = file(&[&s]);
        for _ in 0..4000 {
            let mut bad = good.clone();
            for _ in 0..1 + next() % 8 {
                let i = next() as usize % bad.len();
                bad[i] = next() as u8;
            }
            if next() % 5 == 0 {
                bad.truncate(next() as usize % bad.len());
            }
            if let Ok(f) = VdbFile::from_bytes(bad, "fuzz.vdb") {
                if let Ok(g) = f.float_grid("density") {
                    let _ = g.max_in_world_box(g.world_bounds());
                    let _ = g.sample_world(Vec3::new(0.5, 0.5, 0.5));
                    ok += 1;
                }
            }
        }
    }
    println!("{ok} of 12000 mutated files still decoded");
}
