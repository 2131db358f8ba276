//! Decoding one OpenVDB float grid: its transform, the topology of its 5-4-3 tree
//! (root tiles and children; per internal node the child and value masks and the
//! compressed tile values; per leaf its value mask) and the leaf buffers, with
//! OpenVDB's `readCompressedValues` (active-mask compression and its seven
//! inactive-value encodings) over raw, ZIP or Blosc data blocks.

use std::io::Read;

use glam::{DMat4, DVec3, IVec3, Mat3, Vec3};

use super::{
    meta, skip_metadata, Cursor, Problem, VdbGridInfo, COMPRESS_ACTIVE_MASK, COMPRESS_BLOSC,
    COMPRESS_ZIP,
};
use crate::volume::nanovdb::{blosc, GridClass, GridInfo, NanoVdbGrid, Slot, TreeParts};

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

pub(super) fn read_grid(bytes: &[u8], g: &VdbGridInfo) -> Result<NanoVdbGrid, Problem> {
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
