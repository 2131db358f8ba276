//! Decoding a NanoVDB float grid's tree and looking values up in it.
//!
//! The buffer holds the root (background, then a table of tiles keyed by the top bits
//! of their coordinates, each a constant value or a byte offset to a 4096^3 upper node),
//! upper nodes of 32^3 entries, lower nodes of 16^3 entries (each entry a tile value or
//! a byte offset to a child) and leaves of 8^3 voxels. Offsets are relative to the
//! node holding them. The nodes are decoded once into arrays here, with every offset
//! checked, so lookups afterwards are plain indexing and cannot fail.

use std::collections::HashMap;

use glam::{IVec3, Mat3, Vec3};

use super::{grid_off, Bytes, GridInfo, GridType, Problem, MAGIC_FILE};
use crate::geometry::Bounds3;
use crate::volume::DensityField;

const TREE_SIZE: usize = 64;
const ROOT_SIZE: usize = 64;
const ROOT_TILE_SIZE: usize = 32;
const UPPER_CHILD_MASK: usize = 4128;
const UPPER_TABLE: usize = 8256;
const UPPER_SIZE: usize = 270_400;
const LOWER_CHILD_MASK: usize = 544;
const LOWER_TABLE: usize = 1088;
const LOWER_SIZE: usize = 33_856;
const LEAF_FLAGS: usize = 12;
const LEAF_TABLE: usize = 96;

/// A table entry of an internal node or root tile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Slot {
    Tile(f32),
    Child(u32),
}

/// How leaf values are stored.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LeafCodec {
    Float,
    Half,
    /// Fixed-width quantised codes: value = code * quantum + minimum.
    Fixed(u32),
    /// Per-leaf code width in the leaf's flags (FpN).
    Variable,
}

/// A NanoVDB scalar grid decoded to f32 (from Float, Half, Fp4, Fp8, Fp16 or FpN).
#[derive(Clone, Debug)]
pub struct NanoVdbGrid {
    info: GridInfo,
    background: f32,
    /// Root tiles sorted by key.
    root: Vec<(u64, Slot)>,
    uppers: Vec<Box<[Slot]>>,
    lowers: Vec<Box<[Slot]>>,
    leaves: Vec<[f32; 512]>,
    world_from_index: (Mat3, Vec3),
    index_from_world: Mat3,
    world_bounds: Bounds3,
}

/// A 5-4-3 tree decoded by another reader (OpenVDB's `.vdb`), in this module's form.
pub(crate) struct TreeParts {
    pub background: f32,
    /// Root entries by the origin of their 4096^3 region.
    pub root: Vec<(IVec3, Slot)>,
    pub uppers: Vec<Box<[Slot]>>,
    pub lowers: Vec<Box<[Slot]>>,
    pub leaves: Vec<[f32; 512]>,
}

impl NanoVdbGrid {
    /// A grid from parts decoded elsewhere and its index-to-world map (`M * ijk + t`).
    pub(crate) fn from_parts(
        info: GridInfo,
        parts: TreeParts,
        world_from_index: (Mat3, Vec3),
    ) -> Result<Self, String> {
        let det = world_from_index.0.determinant();
        if !(det.is_finite() && det.abs() > 1e-30) {
            return Err(format!("singular index-to-world map (determinant {det})"));
        }
        let mut root: Vec<(u64, Slot)> =
            parts.root.iter().map(|&(o, s)| (root_key(o), s)).collect();
        root.sort_by_key(|t| t.0);
        if root.windows(2).any(|w| w[0].0 == w[1].0) {
            return Err("two root entries cover the same region".into());
        }
        let (lo, hi) = info.world_bbox;
        Ok(Self {
            world_bounds: Bounds3 {
                min: lo.as_vec3(),
                max: hi.as_vec3(),
            },
            info,
            background: parts.background,
            root,
            uppers: parts.uppers,
            lowers: parts.lowers,
            leaves: parts.leaves,
            index_from_world: world_from_index.0.inverse(),
            world_from_index,
        })
    }
}

/// The root key of the 4096^3 region holding `c` (NanoVDB's 64-bit `CoordToKey`).
#[inline]
fn root_key(c: IVec3) -> u64 {
    let (x, y, z) = (c.x as u32 >> 12, c.y as u32 >> 12, c.z as u32 >> 12);
    (z as u64) | ((y as u64) << 21) | ((x as u64) << 42)
}

/// The origin of the region with root key `k`.
fn key_origin(k: u64) -> IVec3 {
    let part = |s: u32| ((((k >> s) & 0x1f_ffff) as u32) << 12) as i32;
    IVec3::new(part(42), part(21), part(0))
}

#[inline]
fn upper_index(c: IVec3) -> usize {
    ((((c.x & 4095) >> 7) << 10) | (((c.y & 4095) >> 7) << 5) | ((c.z & 4095) >> 7)) as usize
}
#[inline]
fn lower_index(c: IVec3) -> usize {
    ((((c.x & 127) >> 3) << 8) | (((c.y & 127) >> 3) << 4) | ((c.z & 127) >> 3)) as usize
}
#[inline]
fn leaf_index(c: IVec3) -> usize {
    (((c.x & 7) << 6) | ((c.y & 7) << 3) | (c.z & 7)) as usize
}

fn bit(mask: &[u8], n: usize) -> bool {
    mask[n >> 3] & (1 << (n & 7)) != 0
}

fn half_to_f32(h: u16) -> f32 {
    let sign = ((h >> 15) as u32) << 31;
    let exp = ((h >> 10) & 0x1f) as u32;
    let man = (h & 0x3ff) as u32;
    let bits = match exp {
        0 if man == 0 => sign,
        0 => {
            // Subnormal: normalise.
            let mut e = 127 - 15 + 1;
            let mut m = man;
            while m & 0x400 == 0 {
                m <<= 1;
                e -= 1;
            }
            sign | ((e as u32) << 23) | ((m & 0x3ff) << 13)
        }
        31 => sign | 0x7f80_0000 | (man << 13),
        _ => sign | ((exp + 127 - 15) << 23) | (man << 13),
    };
    f32::from_bits(bits)
}

/// The root's index bounding box, if the buffer has one.
pub(super) fn root_bbox(g: &Bytes) -> Result<(IVec3, IVec3), String> {
    let tree = grid_off::SIZE;
    let root = tree + usize::try_from(g.u64(tree + 24)?).map_err(|e| e.to_string())?;
    Ok((g.ivec3(root)?, g.ivec3(root + 12)?))
}

/// Decodes nodes, deduplicating by offset and capping the decoded total by the
/// buffer size so a hostile file cannot make the reader allocate without bound.
struct Decoder<'a> {
    g: Bytes<'a>,
    codec: LeafCodec,
    value_size: usize,
    uppers: Vec<Box<[Slot]>>,
    lowers: Vec<Box<[Slot]>>,
    leaves: Vec<[f32; 512]>,
    seen_upper: HashMap<usize, u32>,
    seen_lower: HashMap<usize, u32>,
    seen_leaf: HashMap<usize, u32>,
    budget: usize,
}

impl Decoder<'_> {
    fn charge(&mut self, bytes: usize) -> Result<(), Problem> {
        self.budget = self.budget.checked_sub(bytes).ok_or_else(|| {
            Problem::Corrupt(
                "the tree's nodes overlap (more node bytes than the grid holds)".into(),
            )
        })?;
        Ok(())
    }

    fn value(&self, off: usize) -> Result<f32, String> {
        if self.value_size == 2 {
            Ok(half_to_f32(self.g.u16(off)?))
        } else {
            self.g.f32(off)
        }
    }

    fn child_offset(&self, node: usize, rel: i64, what: &str) -> Result<usize, Problem> {
        let off = (node as i64)
            .checked_add(rel)
            .filter(|&o| o > 0)
            .and_then(|o| usize::try_from(o).ok())
            .filter(|&o| o < self.g.buf.len())
            .ok_or_else(|| {
                Problem::Corrupt(format!(
                    "{what} child offset {rel} at byte {node} points outside the grid"
                ))
            })?;
        Ok(off)
    }

    fn upper(&mut self, off: usize) -> Result<u32, Problem> {
        if let Some(&i) = self.seen_upper.get(&off) {
            return Ok(i);
        }
        self.charge(UPPER_SIZE)?;
        let node = self
            .g
            .slice(off, UPPER_TABLE + 8 * 32768)
            .map_err(|e| format!("upper node: {e}"))?;
        let mut slots = Vec::with_capacity(32768);
        for n in 0..32768 {
            let entry = off + UPPER_TABLE + 8 * n;
            if bit(&node[UPPER_CHILD_MASK..], n) {
                let child = self.child_offset(off, self.g.i64(entry)?, "upper node")?;
                slots.push(Slot::Child(self.lower(child)?));
            } else {
                slots.push(Slot::Tile(self.value(entry)?));
            }
        }
        let i = self.uppers.len() as u32;
        self.uppers.push(slots.into_boxed_slice());
        self.seen_upper.insert(off, i);
        Ok(i)
    }

    fn lower(&mut self, off: usize) -> Result<u32, Problem> {
        if let Some(&i) = self.seen_lower.get(&off) {
            return Ok(i);
        }
        self.charge(LOWER_SIZE)?;
        let node = self
            .g
            .slice(off, LOWER_TABLE + 8 * 4096)
            .map_err(|e| format!("lower node: {e}"))?;
        let mut slots = Vec::with_capacity(4096);
        for n in 0..4096 {
            let entry = off + LOWER_TABLE + 8 * n;
            if bit(&node[LOWER_CHILD_MASK..], n) {
                let child = self.child_offset(off, self.g.i64(entry)?, "lower node")?;
                slots.push(Slot::Child(self.leaf(child)?));
            } else {
                slots.push(Slot::Tile(self.value(entry)?));
            }
        }
        let i = self.lowers.len() as u32;
        self.lowers.push(slots.into_boxed_slice());
        self.seen_lower.insert(off, i);
        Ok(i)
    }

    fn leaf(&mut self, off: usize) -> Result<u32, Problem> {
        if let Some(&i) = self.seen_leaf.get(&off) {
            return Ok(i);
        }
        let bits = match self.codec {
            LeafCodec::Float => 32,
            LeafCodec::Half => 16,
            LeafCodec::Fixed(b) => b,
            LeafCodec::Variable => {
                let flags = self.g.u32(off + LEAF_FLAGS)? >> 24;
                let log = flags >> 5;
                if log > 4 {
                    return Err(Problem::Corrupt(format!(
                        "FpN leaf at byte {off} has code width 2^{log}"
                    )));
                }
                1 << log
            }
        };
        let table_bytes = 512 * bits as usize / 8;
        self.charge(LEAF_TABLE + table_bytes)?;
        let t = self
            .g
            .slice(off + LEAF_TABLE, table_bytes)
            .map_err(|e| format!("leaf node: {e}"))?;
        let mut values = [0f32; 512];
        match self.codec {
            LeafCodec::Float => {
                for (v, b) in values.iter_mut().zip(t.chunks_exact(4)) {
                    *v = f32::from_le_bytes(b.try_into().unwrap());
                }
            }
            LeafCodec::Half => {
                for (v, b) in values.iter_mut().zip(t.chunks_exact(2)) {
                    *v = half_to_f32(u16::from_le_bytes(b.try_into().unwrap()));
                }
            }
            LeafCodec::Fixed(_) | LeafCodec::Variable => {
                let minimum = self.g.f32(off + LEAF_TABLE - 16)?;
                let quantum = self.g.f32(off + LEAF_TABLE - 12)?;
                let mask = if bits == 32 {
                    u32::MAX
                } else {
                    (1u32 << bits) - 1
                };
                let per_word = 32 / bits as usize;
                for (n, v) in values.iter_mut().enumerate() {
                    let w = n / per_word;
                    let word = u32::from_le_bytes(t[4 * w..4 * w + 4].try_into().unwrap());
                    let code = (word >> ((n % per_word) as u32 * bits)) & mask;
                    *v = code as f32 * quantum + minimum;
                }
            }
        }
        let i = self.leaves.len() as u32;
        self.leaves.push(values);
        self.seen_leaf.insert(off, i);
        Ok(i)
    }
}

/// A 3x3 float matrix of the grid's `Map`; NanoVDB stores them row-major and
/// applies them as `M * v`.
fn read_mat(g: &Bytes, off: usize) -> Result<Mat3, String> {
    let mut m = [0f32; 9];
    for (i, v) in m.iter_mut().enumerate() {
        *v = g.f32(off + 4 * i)?;
    }
    Ok(Mat3::from_cols_array(&m).transpose())
}

impl NanoVdbGrid {
    /// Decodes grid buffer `buf` whose file metadata is `info`.
    pub(super) fn parse(buf: &[u8], mut info: GridInfo) -> Result<Self, Problem> {
        let g = Bytes { buf };
        let magic = g.u64(grid_off::MAGIC)?;
        if magic == MAGIC_FILE || super::check_magic(magic, "grid").is_err() {
            return Err(Problem::Corrupt(format!(
                "grid \"{}\" does not start with a grid magic number",
                info.name
            )));
        }
        let grid_type = GridType(g.u32(grid_off::TYPE)?);
        info.grid_type = grid_type;
        let (codec, value_size) = match grid_type {
            GridType::FLOAT => (LeafCodec::Float, 4),
            GridType::HALF => (LeafCodec::Half, 2),
            GridType::FP4 => (LeafCodec::Fixed(4), 4),
            GridType::FP8 => (LeafCodec::Fixed(8), 4),
            GridType::FP16 => (LeafCodec::Fixed(16), 4),
            GridType::FPN => (LeafCodec::Variable, 4),
            t => {
                return Err(Problem::Unsupported(format!(
                    "grid \"{}\" has value type {} ({}); only Float, Half and Fp4/Fp8/Fp16/FpN scalar grids are read",
                    info.name,
                    t.name(),
                    t.0
                )))
            }
        };
        // Map: matf (index to world), invmatf, vecf (translation), then doubles.
        let m = grid_off::MAP;
        let world_from_index = (
            read_mat(&g, m)?,
            Vec3::new(g.f32(m + 72)?, g.f32(m + 76)?, g.f32(m + 80)?),
        );
        let index_from_world = read_mat(&g, m + 36)?;
        let wmin = g.dvec3(grid_off::WORLD_BBOX)?;
        let wmax = g.dvec3(grid_off::WORLD_BBOX + 24)?;
        info.world_bbox = (wmin, wmax);

        let tree = grid_off::SIZE;
        g.slice(tree, TREE_SIZE)?;
        let root = tree
            .checked_add(usize::try_from(g.u64(tree + 24)?).unwrap_or(usize::MAX))
            .filter(|&r| r < buf.len())
            .ok_or_else(|| Problem::Corrupt("root offset points outside the grid".into()))?;
        info.index_bbox = (g.ivec3(root)?, g.ivec3(root + 12)?);
        let tile_count = g.u32(root + 24)? as usize;
        g.slice(root, ROOT_SIZE + tile_count.saturating_mul(ROOT_TILE_SIZE))
            .map_err(|e| format!("root with {tile_count} tiles: {e}"))?;
        let mut dec = Decoder {
            g: Bytes { buf },
            codec,
            value_size,
            uppers: Vec::new(),
            lowers: Vec::new(),
            leaves: Vec::new(),
            seen_upper: HashMap::new(),
            seen_lower: HashMap::new(),
            seen_leaf: HashMap::new(),
            budget: buf.len(),
        };
        let background = dec.value(root + 28)?;
        let mut tiles = Vec::with_capacity(tile_count);
        for i in 0..tile_count {
            let t = root + ROOT_SIZE + ROOT_TILE_SIZE * i;
            let key = g.u64(t)?;
            let child = g.i64(t + 8)?;
            let slot = if child == 0 {
                Slot::Tile(dec.value(t + 20)?)
            } else {
                let off = dec.child_offset(root, child, "root tile")?;
                Slot::Child(dec.upper(off)?)
            };
            tiles.push((key, slot));
        }
        tiles.sort_by_key(|t| t.0);
        if tiles.windows(2).any(|w| w[0].0 == w[1].0) {
            return Err(Problem::Corrupt("two root tiles share a key".into()));
        }
        let lo = wmin.as_vec3();
        let hi = wmax.as_vec3();
        Ok(Self {
            info,
            background,
            root: tiles,
            uppers: dec.uppers,
            lowers: dec.lowers,
            leaves: dec.leaves,
            world_from_index,
            index_from_world,
            world_bounds: Bounds3 { min: lo, max: hi },
        })
    }
}

impl NanoVdbGrid {
    /// The file's metadata of this grid (name, type, class, bounds, version...).
    pub fn info(&self) -> &GridInfo {
        &self.info
    }
    /// The value of voxels no tile or node covers.
    pub fn background(&self) -> f32 {
        self.background
    }
    /// World-space bounds of the active voxels (the medium's bounds in pbrt-v4).
    pub fn world_bounds(&self) -> Bounds3 {
        self.world_bounds
    }
    /// Index-space bounds of the active voxels, inclusive.
    pub fn index_bbox(&self) -> (IVec3, IVec3) {
        self.info.index_bbox
    }
    /// Node counts: (upper, lower, leaf).
    pub fn node_counts(&self) -> (usize, usize, usize) {
        (self.uppers.len(), self.lowers.len(), self.leaves.len())
    }

    /// World position of index-space point `p` (voxel centres at integers).
    pub fn index_to_world(&self, p: Vec3) -> Vec3 {
        self.world_from_index.0 * p + self.world_from_index.1
    }
    /// Index-space position of world point `p` (NanoVDB's `worldToIndexF`).
    pub fn world_to_index(&self, p: Vec3) -> Vec3 {
        self.index_from_world * (p - self.world_from_index.1)
    }

    #[inline]
    fn root_slot(&self, c: IVec3) -> Option<Slot> {
        let key = root_key(c);
        self.root
            .binary_search_by_key(&key, |t| t.0)
            .ok()
            .map(|i| self.root[i].1)
    }

    /// The leaf holding `c`, if `c` is not in a tile or the background.
    #[inline]
    fn leaf_at(&self, c: IVec3) -> Result<&[f32; 512], f32> {
        let Some(slot) = self.root_slot(c) else {
            return Err(self.background);
        };
        let upper = match slot {
            Slot::Tile(v) => return Err(v),
            Slot::Child(u) => &self.uppers[u as usize],
        };
        let lower = match upper[upper_index(c)] {
            Slot::Tile(v) => return Err(v),
            Slot::Child(l) => &self.lowers[l as usize],
        };
        match lower[lower_index(c)] {
            Slot::Tile(v) => Err(v),
            Slot::Child(f) => Ok(&self.leaves[f as usize]),
        }
    }

    /// The value at index coordinate `c`: a voxel, a tile's value or the background.
    #[inline]
    pub fn value(&self, c: IVec3) -> f32 {
        match self.leaf_at(c) {
            Ok(leaf) => leaf[leaf_index(c)],
            Err(v) => v,
        }
    }

    /// Trilinear interpolation in index space, voxel centres at integer coordinates
    /// (NanoVDB's `SampleFromVoxels<Tree, 1>` as pbrt-v4 uses it).
    #[inline]
    pub fn sample_index(&self, p: Vec3) -> f32 {
        let f = p.floor();
        if !in_range(f, 2.0e9) {
            return self.background;
        }
        let c = f.as_ivec3();
        let u = p - f;
        let mut v = [0f32; 8];
        if (c & 7).cmplt(IVec3::splat(7)).all() {
            // All eight corners in one leaf (or one tile): one tree descent.
            match self.leaf_at(c) {
                Ok(leaf) => {
                    let n = leaf_index(c);
                    v = [
                        leaf[n],
                        leaf[n + 1],
                        leaf[n + 8],
                        leaf[n + 9],
                        leaf[n + 64],
                        leaf[n + 65],
                        leaf[n + 72],
                        leaf[n + 73],
                    ];
                }
                Err(t) => return t,
            }
        } else {
            // Corners share a leaf unless their axis crosses a leaf boundary: descend
            // once per distinct leaf (2 or 4 times, 8 only at leaf corners).
            let cross = (c & 7).cmpeq(IVec3::splat(7));
            let (cx, cy, cz) = (cross.x as usize, cross.y as usize, cross.z as usize);
            let mut leaves: [Option<Result<&[f32; 512], f32>>; 8] = [None; 8];
            for (i, v) in v.iter_mut().enumerate() {
                let (dx, dy, dz) = ((i >> 2) & 1, (i >> 1) & 1, i & 1);
                let p = c + IVec3::new(dx as i32, dy as i32, dz as i32);
                let slot = ((dx & cx) << 2) | ((dy & cy) << 1) | (dz & cz);
                *v = match *leaves[slot].get_or_insert_with(|| self.leaf_at(p)) {
                    Ok(leaf) => leaf[leaf_index(p)],
                    Err(t) => t,
                };
            }
        }
        // v is ordered x-major: index (dx << 2) | (dy << 1) | dz.
        let lerp = |a: f32, b: f32, w: f32| a + w * (b - a);
        let x0 = lerp(lerp(v[0], v[1], u.z), lerp(v[2], v[3], u.z), u.y);
        let x1 = lerp(lerp(v[4], v[5], u.z), lerp(v[6], v[7], u.z), u.y);
        lerp(x0, x1, u.x)
    }

    /// Trilinear interpolation at world point `p`.
    #[inline]
    pub fn sample_world(&self, p: Vec3) -> f32 {
        self.sample_index(self.world_to_index(p))
    }

    /// The largest value (voxel, tile or background) in the inclusive index box
    /// `lo..=hi`. The background always counts, as a conservative bound for parts of
    /// the box no tile covers.
    pub fn max_in_index_box(&self, lo: IVec3, hi: IVec3) -> f32 {
        let mut m = self.background;
        if lo.cmpgt(hi).any() {
            return m;
        }
        for &(key, slot) in &self.root {
            let o = key_origin(key);
            let Some((a, b)) = overlap(o, 4096, lo, hi) else {
                continue;
            };
            match slot {
                Slot::Tile(v) => m = m.max(v),
                Slot::Child(u) => {
                    let upper = &self.uppers[u as usize];
                    for_cells(o, 128, a, b, |n, co| match upper[upper_n(n)] {
                        Slot::Tile(v) => m = m.max(v),
                        Slot::Child(l) => {
                            let lower = &self.lowers[l as usize];
                            let (a2, b2) = (a.max(co), b.min(co + 127));
                            for_cells(co, 8, a2, b2, |n2, lo2| match lower[lower_n(n2)] {
                                Slot::Tile(v) => m = m.max(v),
                                Slot::Child(f) => {
                                    let leaf = &self.leaves[f as usize];
                                    let (a3, b3) = (a2.max(lo2), b2.min(lo2 + 7));
                                    for x in a3.x..=b3.x {
                                        for y in a3.y..=b3.y {
                                            for z in a3.z..=b3.z {
                                                m = m.max(leaf[leaf_index(IVec3::new(x, y, z))]);
                                            }
                                        }
                                    }
                                }
                            });
                        }
                    });
                }
            }
        }
        m
    }

    /// An upper bound of [`Self::sample_world`] over the world box `b`: the maximum
    /// over every voxel the trilinear stencil can reach from the box's index-space
    /// bounds (all eight corners mapped, so rotated grids are covered too).
    pub fn max_in_world_box(&self, b: Bounds3) -> f32 {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for i in 0..8 {
            let p = Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            let q = self.world_to_index(p);
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let lim = 2.0e9;
        if !(in_range(lo, lim) && in_range(hi, lim)) {
            return self.max_in_index_box(IVec3::splat(i32::MIN / 2), IVec3::splat(i32::MAX / 2));
        }
        self.max_in_index_box(lo.floor().as_ivec3(), hi.floor().as_ivec3() + IVec3::ONE)
    }
}

/// Whether every component of `v` is finite and below `lim` in magnitude.
#[inline]
fn in_range(v: Vec3, lim: f32) -> bool {
    v.is_finite() && v.abs().max_element() < lim
}

/// Table index of the upper child with local cell `n` (in units of 128 voxels).
#[inline]
fn upper_n(n: IVec3) -> usize {
    ((n.x << 10) | (n.y << 5) | n.z) as usize
}
#[inline]
fn lower_n(n: IVec3) -> usize {
    ((n.x << 8) | (n.y << 4) | n.z) as usize
}

/// The part of the node at `origin` of edge `size` inside `lo..=hi`.
fn overlap(origin: IVec3, size: i32, lo: IVec3, hi: IVec3) -> Option<(IVec3, IVec3)> {
    let a = lo.max(origin);
    let b = hi.min(origin + IVec3::splat(size - 1));
    (a.cmple(b).all()).then_some((a, b))
}

/// Calls `f(local cell, cell origin)` for each child cell of edge `cell` of the node at
/// `origin` that overlaps `a..=b` (already clipped to the node).
fn for_cells(origin: IVec3, cell: i32, a: IVec3, b: IVec3, mut f: impl FnMut(IVec3, IVec3)) {
    let na = (a - origin) / cell;
    let nb = (b - origin) / cell;
    for x in na.x..=nb.x {
        for y in na.y..=nb.y {
            for z in na.z..=nb.z {
                let n = IVec3::new(x, y, z);
                f(n, origin + n * cell);
            }
        }
    }
}

impl DensityField for NanoVdbGrid {
    #[inline]
    fn density(&self, p: Vec3) -> f32 {
        self.sample_world(p)
    }
    fn max_density(&self, b: Bounds3) -> f32 {
        self.max_in_world_box(b)
    }
}
