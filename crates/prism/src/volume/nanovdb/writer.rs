//! A NanoVDB writer for test fixtures: lays out grid buffers and segmented files byte
//! for byte as NanoVDB's `NanoVDB.h` and `io/IO.h` define them (root, upper, lower and
//! leaf nodes breadth-first, 32-byte aligned), for Float, Half and Fp4/8/16/N grids.

use std::collections::BTreeMap;
use std::io::Write;

use glam::{IVec3, Vec3};

use super::{blosc, Codec, GridClass, GridType, MAGIC_FILE, MAGIC_GRID};

pub const VERSION: u32 = (32 << 21) | (6 << 10);

/// What to write into one grid.
#[derive(Clone, Debug)]
pub struct GridSpec {
    pub name: String,
    pub grid_type: GridType,
    pub class: GridClass,
    pub background: f32,
    /// Active voxels by index coordinate.
    pub voxels: BTreeMap<(i32, i32, i32), f32>,
    /// Constant tiles: (level, origin, value) with level 1 = 8^3 (in a lower node),
    /// 2 = 128^3 (in an upper node), 3 = 4096^3 (a root tile).
    pub tiles: Vec<(u8, IVec3, f32)>,
    pub voxel_size: f32,
    pub translation: Vec3,
    /// FpN code widths (log2 bits) cycled over the leaves.
    pub fpn_log_bits: Vec<u32>,
}

impl GridSpec {
    pub fn new(name: &str, grid_type: GridType) -> Self {
        Self {
            name: name.to_string(),
            grid_type,
            class: GridClass::FOG_VOLUME,
            background: 0.0,
            voxels: BTreeMap::new(),
            tiles: Vec::new(),
            voxel_size: 1.0,
            translation: Vec3::ZERO,
            fpn_log_bits: vec![4, 3, 2, 1, 0],
        }
    }
}

fn key(c: IVec3) -> (i32, i32, i32) {
    (c.x, c.y, c.z)
}
fn mask(c: IVec3, bits: i32) -> IVec3 {
    c & IVec3::splat(!((1 << bits) - 1))
}

fn put(buf: &mut [u8], off: usize, bytes: &[u8]) {
    buf[off..off + bytes.len()].copy_from_slice(bytes);
}
fn put_ivec(buf: &mut [u8], off: usize, v: IVec3) {
    for (i, c) in v.to_array().iter().enumerate() {
        put(buf, off + 4 * i, &c.to_le_bytes());
    }
}
fn set_bit(buf: &mut [u8], off: usize, n: usize) {
    buf[off + n / 8] |= 1 << (n % 8);
}
fn f32_to_half(v: f32) -> u16 {
    // Enough for fixtures: normal numbers and zero, rounding to nearest.
    if v == 0.0 {
        return 0;
    }
    let b = v.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    let man = b & 0x7f_ffff;
    let m = ((man + 0x1000) >> 13) as u16;
    if m & 0x400 != 0 {
        return sign | (((exp + 1) as u16) << 10);
    }
    sign | ((exp as u16) << 10) | m
}

/// Leaf value storage for the grid type: (bits per value, is quantised).
fn leaf_bits(t: GridType, fpn_log: u32) -> (u32, bool) {
    match t {
        GridType::FLOAT => (32, false),
        GridType::HALF => (16, false),
        GridType::FP4 => (4, true),
        GridType::FP8 => (8, true),
        GridType::FP16 => (16, true),
        GridType::FPN => (1 << fpn_log, true),
        _ => (32, false),
    }
}

fn align32(n: usize) -> usize {
    n.div_ceil(32) * 32
}

/// One grid buffer in NanoVDB's in-memory layout.
pub fn grid_buffer(spec: &GridSpec) -> Vec<u8> {
    // Group voxels into leaves, leaves and 8^3 tiles into lower nodes, and so on.
    let mut leaves: BTreeMap<(i32, i32, i32), Vec<(IVec3, f32)>> = BTreeMap::new();
    for (&(x, y, z), &v) in &spec.voxels {
        let c = IVec3::new(x, y, z);
        leaves.entry(key(mask(c, 3))).or_default().push((c, v));
    }
    let mut lowers: BTreeMap<(i32, i32, i32), ()> = BTreeMap::new();
    let mut uppers: BTreeMap<(i32, i32, i32), ()> = BTreeMap::new();
    for &(x, y, z) in leaves.keys() {
        let c = IVec3::new(x, y, z);
        lowers.insert(key(mask(c, 7)), ());
    }
    for &(level, o, _) in &spec.tiles {
        if level == 1 {
            lowers.insert(key(mask(o, 7)), ());
        } else if level == 2 {
            uppers.insert(key(mask(o, 12)), ());
        }
    }
    for &(x, y, z) in lowers.keys() {
        uppers.insert(key(mask(IVec3::new(x, y, z), 12)), ());
    }
    let root_tiles: Vec<(IVec3, f32)> = spec
        .tiles
        .iter()
        .filter(|t| t.0 == 3)
        .map(|t| (t.1, t.2))
        .collect();

    let leaf_list: Vec<_> = leaves.keys().copied().collect();
    let lower_list: Vec<_> = lowers.keys().copied().collect();
    let upper_list: Vec<_> = uppers.keys().copied().collect();
    let fpn = |i: usize| spec.fpn_log_bits[i % spec.fpn_log_bits.len()];
    let leaf_size = |i: usize| {
        let (bits, _) = leaf_bits(spec.grid_type, fpn(i));
        align32(96 + 512 * bits as usize / 8)
    };

    const GRID: usize = 672;
    const TREE: usize = 64;
    let root_off = GRID + TREE;
    let n_root_tiles = upper_list.len() + root_tiles.len();
    let upper0 = root_off + align32(64 + 32 * n_root_tiles);
    let lower0 = upper0 + 270_400 * upper_list.len();
    let leaf0 = lower0 + 33_856 * lower_list.len();
    let mut leaf_offs = Vec::new();
    let mut off = leaf0;
    for i in 0..leaf_list.len() {
        leaf_offs.push(off);
        off += leaf_size(i);
    }
    let total = off;
    let mut b = vec![0u8; total];

    // Active bounds.
    let mut imin = IVec3::splat(i32::MAX);
    let mut imax = IVec3::splat(i32::MIN);
    for &(x, y, z) in spec.voxels.keys() {
        imin = imin.min(IVec3::new(x, y, z));
        imax = imax.max(IVec3::new(x, y, z));
    }
    for &(level, o, _) in &spec.tiles {
        let size = [1, 8, 128, 4096][level as usize];
        imin = imin.min(o);
        imax = imax.max(o + IVec3::splat(size - 1));
    }
    if imin.x > imax.x {
        imin = IVec3::ZERO;
        imax = IVec3::ZERO;
    }

    // GridData.
    put(&mut b, 0, &MAGIC_GRID.to_le_bytes());
    put(&mut b, 16, &VERSION.to_le_bytes());
    put(&mut b, 20, &(1u32 << 1).to_le_bytes());
    put(&mut b, 28, &1u32.to_le_bytes());
    put(&mut b, 32, &(total as u64).to_le_bytes());
    let name = spec.name.as_bytes();
    put(&mut b, 40, &name[..name.len().min(255)]);
    let s = spec.voxel_size;
    let t = spec.translation;
    let mat = [s, 0.0, 0.0, 0.0, s, 0.0, 0.0, 0.0, s];
    let inv = [1.0 / s, 0.0, 0.0, 0.0, 1.0 / s, 0.0, 0.0, 0.0, 1.0 / s];
    for i in 0..9 {
        put(&mut b, 296 + 4 * i, &mat[i].to_le_bytes());
        put(&mut b, 332 + 4 * i, &inv[i].to_le_bytes());
        put(&mut b, 384 + 8 * i, &(mat[i] as f64).to_le_bytes());
        put(&mut b, 456 + 8 * i, &(inv[i] as f64).to_le_bytes());
    }
    for i in 0..3 {
        put(&mut b, 368 + 4 * i, &t[i].to_le_bytes());
        put(&mut b, 528 + 8 * i, &(t[i] as f64).to_le_bytes());
    }
    put(&mut b, 380, &1f32.to_le_bytes());
    put(&mut b, 552, &1f64.to_le_bytes());
    let wmin = imin.as_vec3() * s + t;
    let wmax = (imax + IVec3::ONE).as_vec3() * s + t;
    for i in 0..3 {
        put(&mut b, 560 + 8 * i, &(wmin[i] as f64).to_le_bytes());
        put(&mut b, 584 + 8 * i, &(wmax[i] as f64).to_le_bytes());
        put(&mut b, 608 + 8 * i, &(s as f64).to_le_bytes());
    }
    put(&mut b, 632, &spec.class.0.to_le_bytes());
    put(&mut b, 636, &spec.grid_type.0.to_le_bytes());

    // TreeData: node offsets (leaf, lower, upper, root) relative to the tree.
    let rel = |o: usize, n: usize| if n == 0 { 0u64 } else { (o - GRID) as u64 };
    put(&mut b, GRID, &rel(leaf0, leaf_list.len()).to_le_bytes());
    put(
        &mut b,
        GRID + 8,
        &rel(lower0, lower_list.len()).to_le_bytes(),
    );
    put(
        &mut b,
        GRID + 16,
        &rel(upper0, upper_list.len()).to_le_bytes(),
    );
    put(&mut b, GRID + 24, &((root_off - GRID) as u64).to_le_bytes());
    put(&mut b, GRID + 32, &(leaf_list.len() as u32).to_le_bytes());
    put(&mut b, GRID + 36, &(lower_list.len() as u32).to_le_bytes());
    put(&mut b, GRID + 40, &(upper_list.len() as u32).to_le_bytes());
    put(&mut b, GRID + 56, &(spec.voxels.len() as u64).to_le_bytes());

    let half = spec.grid_type == GridType::HALF;
    let put_value = |b: &mut [u8], off: usize, v: f32| {
        if half {
            put(b, off, &f32_to_half(v).to_le_bytes());
        } else {
            put(b, off, &v.to_le_bytes());
        }
    };

    // Root.
    put_ivec(&mut b, root_off, imin);
    put_ivec(&mut b, root_off + 12, imax);
    put(&mut b, root_off + 24, &(n_root_tiles as u32).to_le_bytes());
    put_value(&mut b, root_off + 28, spec.background);
    let root_key = |c: IVec3| {
        ((c.z as u32 >> 12) as u64)
            | (((c.y as u32 >> 12) as u64) << 21)
            | (((c.x as u32 >> 12) as u64) << 42)
    };
    // Children first, then constant tiles (the reader must not rely on order).
    for (i, &(x, y, z)) in upper_list.iter().enumerate() {
        let t = root_off + 64 + 32 * i;
        put(&mut b, t, &root_key(IVec3::new(x, y, z)).to_le_bytes());
        put(
            &mut b,
            t + 8,
            &((upper0 + 270_400 * i - root_off) as i64).to_le_bytes(),
        );
    }
    for (j, &(o, v)) in root_tiles.iter().enumerate() {
        let t = root_off + 64 + 32 * (upper_list.len() + j);
        put(&mut b, t, &root_key(o).to_le_bytes());
        put(&mut b, t + 16, &1u32.to_le_bytes());
        put_value(&mut b, t + 20, v);
    }

    // Upper nodes: bbox, flags, value mask @32, child mask @4128, table @8256.
    for (i, &(x, y, z)) in upper_list.iter().enumerate() {
        let node = upper0 + 270_400 * i;
        let o = IVec3::new(x, y, z);
        put_ivec(&mut b, node, o);
        put_ivec(&mut b, node + 12, o + IVec3::splat(4095));
        for n in 0..32768 {
            put_value(&mut b, node + 8256 + 8 * n, spec.background);
        }
        for (j, &(lx, ly, lz)) in lower_list.iter().enumerate() {
            let l = IVec3::new(lx, ly, lz);
            if mask(l, 12) != o {
                continue;
            }
            let r = (l - o) / 128;
            let n = ((r.x << 10) | (r.y << 5) | r.z) as usize;
            set_bit(&mut b, node + 4128, n);
            put(
                &mut b,
                node + 8256 + 8 * n,
                &((lower0 + 33_856 * j - node) as i64).to_le_bytes(),
            );
        }
        for &(level, to, v) in &spec.tiles {
            if level == 2 && mask(to, 12) == o {
                let r = (to - o) / 128;
                let n = ((r.x << 10) | (r.y << 5) | r.z) as usize;
                set_bit(&mut b, node + 32, n);
                put_value(&mut b, node + 8256 + 8 * n, v);
            }
        }
    }

    // Lower nodes: value mask @32, child mask @544, table @1088.
    for (j, &(x, y, z)) in lower_list.iter().enumerate() {
        let node = lower0 + 33_856 * j;
        let o = IVec3::new(x, y, z);
        put_ivec(&mut b, node, o);
        put_ivec(&mut b, node + 12, o + IVec3::splat(127));
        for n in 0..4096 {
            put_value(&mut b, node + 1088 + 8 * n, spec.background);
        }
        for (k, &(fx, fy, fz)) in leaf_list.iter().enumerate() {
            let f = IVec3::new(fx, fy, fz);
            if mask(f, 7) != o {
                continue;
            }
            let r = (f - o) / 8;
            let n = ((r.x << 8) | (r.y << 4) | r.z) as usize;
            set_bit(&mut b, node + 544, n);
            put(
                &mut b,
                node + 1088 + 8 * n,
                &((leaf_offs[k] - node) as i64).to_le_bytes(),
            );
        }
        for &(level, to, v) in &spec.tiles {
            if level == 1 && mask(to, 7) == o {
                let r = (to - o) / 8;
                let n = ((r.x << 8) | (r.y << 4) | r.z) as usize;
                set_bit(&mut b, node + 32, n);
                put_value(&mut b, node + 1088 + 8 * n, v);
            }
        }
    }

    // Leaves: origin, bbox dif and flags @12, value mask @16, stats @80, values @96.
    for (k, &(x, y, z)) in leaf_list.iter().enumerate() {
        let node = leaf_offs[k];
        put_ivec(&mut b, node, IVec3::new(x, y, z));
        let mut vals = [spec.background; 512];
        for &(c, v) in &leaves[&(x, y, z)] {
            let n = (((c.x & 7) << 6) | ((c.y & 7) << 3) | (c.z & 7)) as usize;
            vals[n] = v;
            set_bit(&mut b, node + 16, n);
        }
        let log = fpn(k);
        let (bits, quantised) = leaf_bits(spec.grid_type, log);
        if spec.grid_type == GridType::FPN {
            put(&mut b, node + 12, &(log << 29).to_le_bytes());
        }
        if quantised {
            let lo = vals.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = vals.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let q = (hi - lo) / ((1u64 << bits) - 1) as f32;
            put(&mut b, node + 80, &lo.to_le_bytes());
            put(&mut b, node + 84, &q.to_le_bytes());
            let per_word = 32 / bits as usize;
            for (n, &v) in vals.iter().enumerate() {
                let code = if q > 0.0 {
                    ((v - lo) / q).round() as u32
                } else {
                    0
                };
                let w = node + 96 + 4 * (n / per_word);
                let mut word = u32::from_le_bytes(b[w..w + 4].try_into().unwrap());
                word |= code << ((n % per_word) as u32 * bits);
                put(&mut b, w, &word.to_le_bytes());
            }
        } else {
            for (n, &v) in vals.iter().enumerate() {
                let step = bits as usize / 8;
                put_value(&mut b, node + 96 + step * n, v);
            }
        }
    }
    b
}

/// A segmented `.nvdb` file with one segment holding `grids` (name, buffer).
pub fn segment_file(grids: &[(&str, Vec<u8>)], codec: Codec) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&MAGIC_FILE.to_le_bytes());
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(grids.len() as u16).to_le_bytes());
    let c: u16 = match codec {
        Codec::None => 0,
        Codec::Zip => 1,
        Codec::Blosc => 2,
    };
    out.extend_from_slice(&c.to_le_bytes());
    let stored: Vec<Vec<u8>> = grids
        .iter()
        .map(|(_, g)| match codec {
            Codec::None => g.clone(),
            Codec::Zip => {
                let mut e =
                    flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                e.write_all(g).unwrap();
                let z = e.finish().unwrap();
                let mut s = (z.len() as u64).to_le_bytes().to_vec();
                s.extend_from_slice(&z);
                s
            }
            Codec::Blosc => {
                let z = blosc::compress_chunk(g, 4, 1 << 16, false);
                let mut s = (z.len() as u64).to_le_bytes().to_vec();
                s.extend_from_slice(&z);
                s
            }
        })
        .collect();
    for ((name, g), s) in grids.iter().zip(&stored) {
        let mut m = [0u8; 176];
        put(&mut m, 0, &(g.len() as u64).to_le_bytes());
        put(&mut m, 8, &(s.len() as u64).to_le_bytes());
        put(&mut m, 24, &g[GRID_VOXELS..GRID_VOXELS + 8]);
        put(&mut m, 32, &g[636..640]);
        put(&mut m, 36, &g[632..636]);
        put(&mut m, 40, &g[560..608]);
        put(&mut m, 88, &g[736..760]); // the root's index bbox
        put(&mut m, 112, &g[608..632]);
        put(&mut m, 136, &((name.len() + 1) as u32).to_le_bytes());
        put(&mut m, 168, &c.to_le_bytes());
        put(&mut m, 172, &VERSION.to_le_bytes());
        out.extend_from_slice(&m);
        out.extend_from_slice(name.as_bytes());
        out.push(0);
    }
    for s in stored {
        out.extend_from_slice(&s);
    }
    out
}

const GRID_VOXELS: usize = 672 + 56;
