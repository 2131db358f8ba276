//! A reader for OpenVDB `.vdb` files, for the common case: float grids with the
//! standard 5-4-3 tree (`Tree_float_5_4_3`, optionally stored as half floats), file
//! format version 222 (OpenVDB 3.0) or later, data uncompressed, ZIP or BLOSC, with
//! or without active-mask compression. Layout from OpenVDB's `io/Archive.cc`,
//! `io/Compression.h`, `tree/RootNode.h`, `InternalNode.h`, `LeafNode.h` and the map
//! classes of `math/Maps.h`.
//!
//! A file is a header (magic, format and library versions, a grid-offsets flag, a
//! 36-character UUID), file metadata, a grid count, then per grid a descriptor (name,
//! type, instance parent, and the stream positions of its data and of the next
//! descriptor) followed by the grid: compression flags, grid metadata, the transform,
//! the topology (root tiles and children; per internal node its child and value masks
//! and compressed tile values; per leaf its value mask) and the leaf buffers.
//!
//! The grid is decoded into the same tree as NanoVDB grids ([`NanoVdbGrid`]), so media
//! use one type for both formats.
//!
//! Why not the `vdb-rs` crate (0.6): it panics (`todo!`/`panic!`) on unsupported input,
//! builds the C Blosc library, and pins glam <= 0.24 beside prism's 0.30.

use std::io::Read;
use std::path::Path;

use glam::{DMat4, DVec3, IVec3, Mat3, Vec3};

use super::nanovdb::{blosc, GridClass, GridInfo, NanoVdbGrid, Slot, TreeParts};

/// Why an OpenVDB file could not be read; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum VdbError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not a valid OpenVDB file: {what}")]
    Corrupt { file: String, what: String },
    #[error("{file}: unsupported OpenVDB content: {what}")]
    Unsupported { file: String, what: String },
    #[error("{file}: no grid named \"{name}\" (grids in the file: {available})")]
    GridNotFound {
        file: String,
        name: String,
        available: String,
    },
}

const MAGIC: u64 = 0x5644_4220;
/// Per-grid compression flags and node-mask compression (OpenVDB 3.0).
const VERSION_NODE_MASK_COMPRESSION: u32 = 222;
/// The newest format version this reader was written against.
const VERSION_NEWEST_KNOWN: u32 = 224;

const COMPRESS_ZIP: u32 = 0x1;
const COMPRESS_ACTIVE_MASK: u32 = 0x2;
const COMPRESS_BLOSC: u32 = 0x4;

/// The per-node metadata byte of `readCompressedValues`.
mod meta {
    pub const NO_MASK_OR_INACTIVE_VALS: u8 = 0;
    pub const NO_MASK_AND_MINUS_BG: u8 = 1;
    pub const NO_MASK_AND_ONE_INACTIVE_VAL: u8 = 2;
    pub const MASK_AND_NO_INACTIVE_VALS: u8 = 3;
    pub const MASK_AND_ONE_INACTIVE_VAL: u8 = 4;
    pub const MASK_AND_TWO_INACTIVE_VALS: u8 = 5;
    pub const NO_MASK_AND_ALL_VALS: u8 = 6;
}

enum Problem {
    Corrupt(String),
    Unsupported(String),
}

impl From<String> for Problem {
    fn from(s: String) -> Self {
        Problem::Corrupt(s)
    }
}

impl Problem {
    fn into_error(self, file: &str) -> VdbError {
        match self {
            Problem::Corrupt(what) => VdbError::Corrupt {
                file: file.into(),
                what,
            },
            Problem::Unsupported(what) => VdbError::Unsupported {
                file: file.into(),
                what,
            },
        }
    }
}

/// A bounds-checked little-endian cursor.
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| {
                format!(
                    "truncated: needs {n} bytes at byte {} of {}",
                    self.pos,
                    self.buf.len()
                )
            })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn i64(&mut self) -> Result<i64, String> {
        Ok(i64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32()?))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn dvec3(&mut self) -> Result<DVec3, String> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn ivec3(&mut self) -> Result<IVec3, String> {
        Ok(IVec3::new(self.i32()?, self.i32()?, self.i32()?))
    }
    fn string(&mut self) -> Result<String, String> {
        let n = self.u32()? as usize;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
    fn seek(&mut self, pos: i64) -> Result<(), String> {
        match usize::try_from(pos) {
            Ok(p) if p <= self.buf.len() => {
                self.pos = p;
                Ok(())
            }
            _ => Err(format!(
                "stream position {pos} outside the file ({} bytes)",
                self.buf.len()
            )),
        }
    }
}

/// What the file says about one grid.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VdbGridInfo {
    /// The grid's name (OpenVDB's unique-name suffix for duplicates removed).
    pub name: String,
    /// The tree type, e.g. `Tree_float_5_4_3` (`_HalfFloat` when stored as halves).
    pub grid_type: String,
    /// Set when the grid shares another grid's tree.
    pub instance_parent: String,
    grid_pos: i64,
    end_pos: i64,
}

/// An OpenVDB file held in memory with its grid descriptors parsed.
pub struct VdbFile {
    name: String,
    bytes: Vec<u8>,
    version: u32,
    grids: Vec<VdbGridInfo>,
}

impl VdbFile {
    /// Reads `path` and parses its header and grid descriptors.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, VdbError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| VdbError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_bytes(bytes, &file)
    }

    /// Parses a file already in memory; `name` is used in error messages.
    pub fn from_bytes(bytes: Vec<u8>, name: &str) -> Result<Self, VdbError> {
        let (version, grids) = parse_descriptors(&bytes).map_err(|e| e.into_error(name))?;
        Ok(Self {
            name: name.into(),
            bytes,
            version,
            grids,
        })
    }

    /// The file format version (222 to 224 in practice).
    pub fn format_version(&self) -> u32 {
        self.version
    }

    /// The grids' descriptors, in file order.
    pub fn grids(&self) -> &[VdbGridInfo] {
        &self.grids
    }

    /// The first float grid named `name`, decoded (pbrt-v4-style lookup by name).
    pub fn float_grid(&self, name: &str) -> Result<NanoVdbGrid, VdbError> {
        let g =
            self.grids
                .iter()
                .find(|g| g.name == name)
                .ok_or_else(|| VdbError::GridNotFound {
                    file: self.name.clone(),
                    name: name.into(),
                    available: if self.grids.is_empty() {
                        "none".into()
                    } else {
                        self.grids
                            .iter()
                            .map(|g| format!("\"{}\" ({})", g.name, g.grid_type))
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                })?;
        read_grid(&self.bytes, g).map_err(|e| e.into_error(&self.name))
    }

    /// Like [`Self::float_grid`] but `Ok(None)` when no grid has that name.
    pub fn float_grid_if_present(&self, name: &str) -> Result<Option<NanoVdbGrid>, VdbError> {
        if self.grids.iter().any(|g| g.name == name) {
            self.float_grid(name).map(Some)
        } else {
            Ok(None)
        }
    }
}

fn parse_descriptors(bytes: &[u8]) -> Result<(u32, Vec<VdbGridInfo>), Problem> {
    let mut c = Cursor { buf: bytes, pos: 0 };
    let magic = c
        .u64()
        .map_err(|_| Problem::Corrupt("file is shorter than an OpenVDB header".into()))?;
    if magic != MAGIC {
        if magic & 0x00ff_ffff_ffff_ffff == 0x0042_4456_6f6e_614e {
            return Err(Problem::Corrupt(
                "this is a NanoVDB (.nvdb) file, not OpenVDB".into(),
            ));
        }
        return Err(Problem::Corrupt(format!(
            "magic number {magic:#x}, not OpenVDB's"
        )));
    }
    let version = c.u32()?;
    if version < VERSION_NODE_MASK_COMPRESSION {
        return Err(Problem::Unsupported(format!(
            "file format version {version}; versions {VERSION_NODE_MASK_COMPRESSION} (OpenVDB 3.0) and later are read"
        )));
    }
    if version > VERSION_NEWEST_KNOWN + 20 {
        return Err(Problem::Unsupported(format!(
            "file format version {version}"
        )));
    }
    let _library = (c.u32()?, c.u32()?);
    let has_offsets = c.u8()? != 0;
    if !has_offsets {
        return Err(Problem::Unsupported(
            "a stream without grid offsets (written by Stream, not File)".into(),
        ));
    }
    c.take(36)?; // UUID as text
    skip_metadata(&mut c)?;
    let count = c.u32()? as usize;
    let mut grids = Vec::new();
    for i in 0..count {
        let unique = c.string()?;
        let grid_type = c.string()?;
        let instance_parent = c.string()?;
        let grid_pos = c.i64()?;
        let _block_pos = c.i64()?;
        let end_pos = c.i64()?;
        if grid_pos < c.pos as i64 || end_pos < grid_pos || end_pos as u64 > bytes.len() as u64 {
            return Err(Problem::Corrupt(format!(
                "grid #{i} \"{unique}\" spans bytes {grid_pos}..{end_pos} of {}",
                bytes.len()
            )));
        }
        // Duplicate names carry a suffix after the ASCII record separator.
        let name = unique.split('\u{1e}').next().unwrap_or("").to_string();
        grids.push(VdbGridInfo {
            name,
            grid_type,
            instance_parent,
            grid_pos,
            end_pos,
        });
        c.seek(end_pos)?;
    }
    Ok((version, grids))
}

/// Skips a `MetaMap` and returns its "class" entry, if any.
fn skip_metadata(c: &mut Cursor) -> Result<Option<String>, String> {
    let n = c.u32()? as usize;
    let mut class = None;
    for _ in 0..n {
        let name = c.string()?;
        let ty = c.string()?;
        let size = c.u32()? as usize;
        let data = c.take(size)?;
        if name == "class" && ty == "string" {
            class = Some(String::from_utf8_lossy(data).into_owned());
        }
    }
    Ok(class)
}

/// Reads the map and returns (index-to-world matrix acting on column vectors,
/// translation).
fn read_transform(c: &mut Cursor) -> Result<(Mat3, Vec3, DVec3), Problem> {
    let ty = c.string()?;
    let diag = |s: DVec3| Mat3::from_diagonal(s.as_vec3());
    Ok(match ty.as_str() {
        "ScaleTranslateMap" | "UniformScaleTranslateMap" => {
            let t = c.dvec3()?;
            let s = c.dvec3()?;
            let voxel = c.dvec3()?;
            for _ in 0..3 {
                c.dvec3()?;
            }
            (diag(s), t.as_vec3(), voxel)
        }
        "ScaleMap" | "UniformScaleMap" => {
            let s = c.dvec3()?;
            let voxel = c.dvec3()?;
            for _ in 0..3 {
                c.dvec3()?;
            }
            (diag(s), Vec3::ZERO, voxel)
        }
        "TranslationMap" => (Mat3::IDENTITY, c.dvec3()?.as_vec3(), DVec3::ONE),
        "AffineMap" => {
            let mut m = [0f64; 16];
            for v in m.iter_mut() {
                *v = c.f64()?;
            }
            // OpenVDB matrices act on row vectors: world = [i j k 1] * M, rows stored
            // in order, so M's transpose acts on columns.
            let rows = DMat4::from_cols_array(&m); // its columns are M's rows
            let a = Mat3::from_cols(
                rows.col(0).truncate().as_vec3(),
                rows.col(1).truncate().as_vec3(),
                rows.col(2).truncate().as_vec3(),
            );
            let t = rows.col(3).truncate();
            let voxel = DVec3::new(
                rows.col(0).truncate().length(),
                rows.col(1).truncate().length(),
                rows.col(2).truncate().length(),
            );
            (a, t.as_vec3(), voxel)
        }
        other => {
            return Err(Problem::Unsupported(format!(
                "transform \"{other}\" (scale, translation and affine maps are read)"
            )))
        }
    })
}

/// Reads one data block as OpenVDB's `readData`: `count` values of `width` bytes,
/// raw or as a length-prefixed ZIP or Blosc block (a non-positive length means raw).
fn read_data(
    c: &mut Cursor,
    compression: u32,
    count: usize,
    width: usize,
) -> Result<Vec<u8>, Problem> {
    let bytes = count * width;
    if compression & (COMPRESS_ZIP | COMPRESS_BLOSC) == 0 {
        return Ok(c.take(bytes)?.to_vec());
    }
    let n = c.i64()?;
    if n <= 0 {
        if n.unsigned_abs() as usize != bytes {
            return Err(Problem::Corrupt(format!(
                "raw block of {} bytes, expected {bytes}",
                n.unsigned_abs()
            )));
        }
        return Ok(c.take(bytes)?.to_vec());
    }
    let packed = c.take(usize::try_from(n).unwrap_or(usize::MAX))?;
    if compression & COMPRESS_BLOSC != 0 {
        let (out, _) = blosc::decompress_chunk(packed, bytes).map_err(|e| {
            if e.contains("bit-shuffle") || e.contains("codec") || e.contains("version") {
                Problem::Unsupported(e)
            } else {
                Problem::Corrupt(e)
            }
        })?;
        Ok(out)
    } else {
        let mut out = Vec::with_capacity(bytes);
        flate2::read::ZlibDecoder::new(packed)
            .take(bytes as u64 + 1)
            .read_to_end(&mut out)
            .map_err(|e| format!("ZIP block: {e}"))?;
        if out.len() != bytes {
            return Err(Problem::Corrupt(format!(
                "ZIP block expanded to {} bytes, expected {bytes}",
                out.len()
            )));
        }
        Ok(out)
    }
}

fn half_to_f32(h: u16) -> f32 {
    let sign = ((h >> 15) as u32) << 31;
    let exp = ((h >> 10) & 0x1f) as i32;
    let man = (h & 0x3ff) as u32;
    let v = match exp {
        0 => man as f32 * 2f32.powi(-24),
        31 => {
            if man == 0 {
                f32::INFINITY
            } else {
                f32::NAN
            }
        }
        _ => f32::from_bits(((exp + 127 - 15) as u32) << 23 | (man << 13)),
    };
    f32::from_bits(v.to_bits() | sign)
}

/// Bit `n` of a node mask stored as little-endian u64 words.
fn bit(mask: &[u8], n: usize) -> bool {
    mask[n >> 3] & (1 << (n & 7)) != 0
}

struct GridReader<'a> {
    c: Cursor<'a>,
    compression: u32,
    half: bool,
    background: f32,
    uppers: Vec<Box<[Slot]>>,
    lowers: Vec<Box<[Slot]>>,
    leaves: Vec<[f32; 512]>,
    /// Leaves in topology order with their value masks, filled by the buffers.
    leaf_masks: Vec<[u8; 64]>,
    leaf_origins: Vec<IVec3>,
    active_tiles: Vec<(IVec3, i32)>,
}

impl GridReader<'_> {
    /// OpenVDB's `readCompressedValues` for a node of `n` values with `mask`.
    fn compressed_values(&mut self, n: usize, mask: &[u8]) -> Result<Vec<f32>, Problem> {
        let m = self.c.u8()?;
        if m > meta::NO_MASK_AND_ALL_VALS {
            return Err(Problem::Corrupt(format!("node compression metadata {m}")));
        }
        let bg = self.background;
        // Inactive values are the background, or minus it (level-set outsides), unless
        // given explicitly; MASK_AND_NO_INACTIVE_VALS selects between -bg and bg.
        #[allow(clippy::match_same_arms)]
        let mut inactive0 = match m {
            meta::NO_MASK_OR_INACTIVE_VALS => bg,
            meta::NO_MASK_AND_MINUS_BG => -bg,
            _ => -bg,
        };
        let mut inactive1 = bg;
        if matches!(
            m,
            meta::NO_MASK_AND_ONE_INACTIVE_VAL
                | meta::MASK_AND_ONE_INACTIVE_VAL
                | meta::MASK_AND_TWO_INACTIVE_VALS
        ) {
            inactive0 = self.c.f32()?;
            if m == meta::MASK_AND_TWO_INACTIVE_VALS {
                inactive1 = self.c.f32()?;
            }
        }
        let selection = if matches!(
            m,
            meta::MASK_AND_NO_INACTIVE_VALS
                | meta::MASK_AND_ONE_INACTIVE_VAL
                | meta::MASK_AND_TWO_INACTIVE_VALS
        ) {
            Some(self.c.take(n / 8)?.to_vec())
        } else {
            None
        };
        let masked =
            self.compression & COMPRESS_ACTIVE_MASK != 0 && m != meta::NO_MASK_AND_ALL_VALS;
        let active = if masked {
            (0..n).filter(|&i| bit(mask, i)).count()
        } else {
            n
        };
        let width = if self.half { 2 } else { 4 };
        let raw = read_data(&mut self.c, self.compression, active, width)?;
        let vals: Vec<f32> = if self.half {
            raw.chunks_exact(2)
                .map(|b| half_to_f32(u16::from_le_bytes([b[0], b[1]])))
                .collect()
        } else {
            raw.chunks_exact(4)
                .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                .collect()
        };
        if active == n {
            return Ok(vals);
        }
        let mut out = Vec::with_capacity(n);
        let mut k = 0;
        for i in 0..n {
            if bit(mask, i) {
                out.push(vals[k]);
                k += 1;
            } else if selection.as_ref().is_some_and(|s| bit(s, i)) {
                out.push(inactive1);
            } else {
                out.push(inactive0);
            }
        }
        Ok(out)
    }

    /// An internal node's topology: `log2` 5 (upper) or 4 (lower) children per axis.
    fn internal(&mut self, origin: IVec3, log2: u32) -> Result<u32, Problem> {
        let n = 1usize << (3 * log2);
        let child_mask = self.c.take(n / 8)?.to_vec();
        let value_mask = self.c.take(n / 8)?.to_vec();
        let values = self.compressed_values(n, &value_mask)?;
        let child_size = if log2 == 5 { 128 } else { 8 };
        let mut slots: Vec<Slot> = values.iter().map(|&v| Slot::Tile(v)).collect();
        for (i, slot) in slots.iter_mut().enumerate() {
            let dim = 1usize << log2;
            let local = IVec3::new(
                (i / (dim * dim)) as i32,
                ((i / dim) % dim) as i32,
                (i % dim) as i32,
            );
            let o = origin + local * child_size;
            if bit(&child_mask, i) {
                *slot = Slot::Child(if log2 == 5 {
                    self.internal(o, 4)?
                } else {
                    self.leaf_topology(o)?
                });
            } else if bit(&value_mask, i) {
                self.active_tiles.push((o, child_size));
            }
        }
        if log2 == 5 {
            self.uppers.push(slots.into_boxed_slice());
            Ok(self.uppers.len() as u32 - 1)
        } else {
            self.lowers.push(slots.into_boxed_slice());
            Ok(self.lowers.len() as u32 - 1)
        }
    }

    fn leaf_topology(&mut self, origin: IVec3) -> Result<u32, Problem> {
        let mask: [u8; 64] = self.c.take(64)?.try_into().unwrap();
        self.leaf_masks.push(mask);
        self.leaf_origins.push(origin);
        self.leaves.push([self.background; 512]);
        Ok(self.leaves.len() as u32 - 1)
    }
}

fn read_grid(bytes: &[u8], g: &VdbGridInfo) -> Result<NanoVdbGrid, Problem> {
    let half = match g.grid_type.as_str() {
        "Tree_float_5_4_3" => false,
        "Tree_float_5_4_3_HalfFloat" => true,
        t => {
            return Err(Problem::Unsupported(format!(
                "grid \"{}\" has tree type {t}; only Tree_float_5_4_3 grids are read",
                g.name
            )))
        }
    };
    if !g.instance_parent.is_empty() {
        return Err(Problem::Unsupported(format!(
            "grid \"{}\" is an instance of \"{}\"",
            g.name, g.instance_parent
        )));
    }
    let end = usize::try_from(g.end_pos)
        .unwrap_or(usize::MAX)
        .min(bytes.len());
    let mut c = Cursor {
        buf: &bytes[..end],
        pos: 0,
    };
    c.seek(g.grid_pos)?;
    let compression = c.u32()?;
    if compression & !(COMPRESS_ZIP | COMPRESS_ACTIVE_MASK | COMPRESS_BLOSC) != 0 {
        return Err(Problem::Unsupported(format!(
            "compression flags {compression:#x}"
        )));
    }
    let class = skip_metadata(&mut c)?;
    let (mat, t, voxel) = read_transform(&mut c)?;
    let buffer_count = c.i32()?;
    if buffer_count != 1 {
        return Err(Problem::Unsupported(format!(
            "a tree with {buffer_count} buffers"
        )));
    }
    let background = c.f32()?;
    let (tiles, children) = (c.u32()? as usize, c.u32()? as usize);
    let mut r = GridReader {
        c,
        compression,
        half,
        background,
        uppers: Vec::new(),
        lowers: Vec::new(),
        leaves: Vec::new(),
        leaf_masks: Vec::new(),
        leaf_origins: Vec::new(),
        active_tiles: Vec::new(),
    };
    let mut root = Vec::new();
    // Each tile takes 17 bytes and each child at least 12 + 8 KiB: bounded by the file.
    if tiles > r.c.buf.len() / 17 || children > r.c.buf.len() / 8192 + 1 {
        return Err(Problem::Corrupt(format!(
            "root claims {tiles} tiles and {children} children"
        )));
    }
    for _ in 0..tiles {
        let o = r.c.ivec3()?;
        let v = r.c.f32()?;
        let active = r.c.u8()? != 0;
        if active {
            r.active_tiles.push((o, 4096));
        }
        root.push((o, Slot::Tile(v)));
    }
    for _ in 0..children {
        let o = r.c.ivec3()?;
        if o & IVec3::splat(4095) != IVec3::ZERO {
            return Err(Problem::Corrupt(format!(
                "root child origin {o} is not a multiple of 4096"
            )));
        }
        let u = r.internal(o, 5)?;
        root.push((o, Slot::Child(u)));
    }
    // Leaf buffers, in topology order: value mask again, then the 512 values.
    for i in 0..r.leaves.len() {
        // OpenVDB reloads the mask here; it matches the topology's in valid files.
        let mask: [u8; 64] = r.c.take(64)?.try_into().unwrap();
        r.leaf_masks[i] = mask;
        let vals = r.compressed_values(512, &mask)?;
        r.leaves[i].copy_from_slice(&vals);
    }
    // Active bounds from leaf masks and active tiles.
    let (mut lo, mut hi) = (IVec3::splat(i32::MAX), IVec3::splat(i32::MIN));
    let mut count = 0u64;
    for (m, &o) in r.leaf_masks.iter().zip(&r.leaf_origins) {
        for n in (0..512).filter(|&n| bit(m, n)) {
            let p = o + IVec3::new((n >> 6) as i32, ((n >> 3) & 7) as i32, (n & 7) as i32);
            lo = lo.min(p);
            hi = hi.max(p);
            count += 1;
        }
    }
    for &(o, size) in &r.active_tiles {
        lo = lo.min(o);
        hi = hi.max(o.saturating_add(IVec3::splat(size - 1)));
        count = count.saturating_add((size as u64).pow(3));
    }
    if lo.x > hi.x {
        (lo, hi) = (IVec3::ZERO, IVec3::ZERO);
    }
    // World bounds of the index box [lo, hi + 1] through the map (all corners).
    let mut wlo = DVec3::splat(f64::INFINITY);
    let mut whi = DVec3::splat(f64::NEG_INFINITY);
    for k in 0..8 {
        let (l, h) = (lo.as_vec3(), hi.as_vec3() + Vec3::ONE);
        let p = Vec3::new(
            if k & 1 == 0 { l.x } else { h.x },
            if k & 2 == 0 { l.y } else { h.y },
            if k & 4 == 0 { l.z } else { h.z },
        );
        let w = (mat * p + t).as_dvec3();
        wlo = wlo.min(w);
        whi = whi.max(w);
    }
    let grid_class = match class.as_deref() {
        Some("fog volume") => GridClass::FOG_VOLUME,
        Some("level set") => GridClass::LEVEL_SET,
        _ => GridClass::UNKNOWN,
    };
    let info = GridInfo::external(
        g.name.clone(),
        grid_class,
        (lo, hi),
        (wlo, whi),
        voxel,
        count,
    );
    let parts = TreeParts {
        background,
        root,
        uppers: r.uppers,
        lowers: r.lowers,
        leaves: r.leaves,
    };
    NanoVdbGrid::from_parts(info, parts, (mat, t)).map_err(Problem::Corrupt)
}

#[cfg(test)]
mod tests;
