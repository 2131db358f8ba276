//! A reader for NanoVDB `.nvdb` files (Museth 2021, "NanoVDB: A GPU-friendly and
//! portable VDB data structure"; layout from NanoVDB's `NanoVDB.h` and `io/IO.h`).
//!
//! A file is either a sequence of segments, each a 16-byte `FileHeader` (magic,
//! version, grid count, codec), one 176-byte `FileMetaData` plus NUL-terminated name
//! per grid, then the grids' buffers (raw, ZIP = u64 size + zlib stream, or BLOSC =
//! per GiB a u64 size + Blosc chunk); or, since NanoVDB 32.6, a raw dump of grid
//! buffers back to back. A grid buffer is a 672-byte `GridData`, a 64-byte `TreeData`
//! and the nodes (root, 32^3 upper, 16^3 lower internal nodes, 8^3 leaves) that the
//! tree in [`tree`] decodes. Only little-endian files of major version 32 exist.
//!
//! pbrt-v4's `nanovdb` medium reads the grid named "density" (and optionally
//! "temperature") with [`NanoVdbFile::float_grid`].

pub(crate) mod blosc;
mod meta;
mod tree;
#[cfg(test)]
pub(crate) mod writer;

use std::io::Read;
use std::path::Path;

use glam::{DVec3, IVec3};

pub use meta::{Codec, GridClass, GridInfo, GridType, Version};
pub use tree::NanoVdbGrid;
pub(crate) use tree::{Slot, TreeParts};

/// Why a NanoVDB file could not be read; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum NanoVdbError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not a valid NanoVDB file: {what}")]
    Corrupt { file: String, what: String },
    #[error("{file}: unsupported NanoVDB content: {what}")]
    Unsupported { file: String, what: String },
    #[error("{file}: no grid named \"{name}\" (grids in the file: {available})")]
    GridNotFound {
        file: String,
        name: String,
        available: String,
    },
}

/// "NanoVDB0": the original magic of files and grids.
pub(crate) const MAGIC_LEGACY: u64 = 0x3042_4456_6f6e_614e;
/// "NanoVDB1": a grid buffer (NanoVDB 32.6 on).
pub(crate) const MAGIC_GRID: u64 = 0x3142_4456_6f6e_614e;
/// "NanoVDB2": a segmented file (NanoVDB 32.6 on).
pub(crate) const MAGIC_FILE: u64 = 0x3242_4456_6f6e_614e;
/// The only major version of the format.
pub(crate) const MAJOR_VERSION: u32 = 32;

/// A NanoVDB file held in memory with its grid metadata parsed.
pub struct NanoVdbFile {
    name: String,
    bytes: Vec<u8>,
    grids: Vec<GridInfo>,
}

/// Bounds-checked little-endian reads that turn running off the end into an error.
pub(crate) struct Bytes<'a> {
    pub buf: &'a [u8],
}

impl<'a> Bytes<'a> {
    pub fn slice(&self, off: usize, len: usize) -> Result<&'a [u8], String> {
        off.checked_add(len)
            .and_then(|end| self.buf.get(off..end))
            .ok_or_else(|| {
                format!(
                    "needs bytes {off}..{} but has {}",
                    off.saturating_add(len),
                    self.buf.len()
                )
            })
    }
    pub fn u16(&self, off: usize) -> Result<u16, String> {
        Ok(u16::from_le_bytes(self.slice(off, 2)?.try_into().unwrap()))
    }
    pub fn u32(&self, off: usize) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.slice(off, 4)?.try_into().unwrap()))
    }
    pub fn i32(&self, off: usize) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.slice(off, 4)?.try_into().unwrap()))
    }
    pub fn u64(&self, off: usize) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.slice(off, 8)?.try_into().unwrap()))
    }
    pub fn i64(&self, off: usize) -> Result<i64, String> {
        Ok(i64::from_le_bytes(self.slice(off, 8)?.try_into().unwrap()))
    }
    pub fn f32(&self, off: usize) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32(off)?))
    }
    pub fn f64(&self, off: usize) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64(off)?))
    }
    pub fn dvec3(&self, off: usize) -> Result<DVec3, String> {
        Ok(DVec3::new(
            self.f64(off)?,
            self.f64(off + 8)?,
            self.f64(off + 16)?,
        ))
    }
    pub fn ivec3(&self, off: usize) -> Result<IVec3, String> {
        Ok(IVec3::new(
            self.i32(off)?,
            self.i32(off + 4)?,
            self.i32(off + 8)?,
        ))
    }
    /// A NUL-terminated string in a fixed field of `len` bytes.
    pub fn c_str(&self, off: usize, len: usize) -> Result<String, String> {
        let s = self.slice(off, len)?;
        let end = s.iter().position(|&c| c == 0).unwrap_or(s.len());
        Ok(String::from_utf8_lossy(&s[..end]).into_owned())
    }
}

/// Byte offsets of `GridData` fields.
pub(crate) mod grid_off {
    pub const MAGIC: usize = 0;
    pub const VERSION: usize = 16;
    pub const GRID_SIZE: usize = 32;
    pub const NAME: usize = 40;
    pub const NAME_LEN: usize = 256;
    pub const MAP: usize = 296;
    pub const WORLD_BBOX: usize = 560;
    pub const VOXEL_SIZE: usize = 608;
    pub const CLASS: usize = 632;
    pub const TYPE: usize = 636;
    pub const SIZE: usize = 672;
}

const FILE_HEADER_SIZE: usize = 16;
const FILE_META_SIZE: usize = 176;

impl NanoVdbFile {
    /// Reads `path` and parses its headers.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, NanoVdbError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| NanoVdbError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_bytes(bytes, &file)
    }

    /// Parses a file already in memory; `name` is used in error messages.
    pub fn from_bytes(bytes: Vec<u8>, name: &str) -> Result<Self, NanoVdbError> {
        let grids = parse_layout(&bytes).map_err(|e| e.into_error(name))?;
        Ok(Self {
            name: name.to_string(),
            bytes,
            grids,
        })
    }

    /// The file name used in messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Metadata of every grid in the file, in file order.
    pub fn grids(&self) -> &[GridInfo] {
        &self.grids
    }

    /// The uncompressed buffer of grid `index`.
    pub fn grid_buffer(&self, index: usize) -> Result<Vec<u8>, NanoVdbError> {
        let info = self
            .grids
            .get(index)
            .ok_or_else(|| NanoVdbError::GridNotFound {
                file: self.name.clone(),
                name: format!("#{index}"),
                available: self.available(),
            })?;
        decode_buffer(&self.bytes, info).map_err(|e| e.into_error(&self.name))
    }

    /// The first grid named `name` as a float grid (pbrt-v4's `readGrid` by name).
    /// Float, Half and the quantised Fp4/Fp8/Fp16/FpN grids are read as f32.
    pub fn float_grid(&self, name: &str) -> Result<NanoVdbGrid, NanoVdbError> {
        let index = self
            .grids
            .iter()
            .position(|g| g.name == name)
            .ok_or_else(|| NanoVdbError::GridNotFound {
                file: self.name.clone(),
                name: name.to_string(),
                available: self.available(),
            })?;
        let info = self.grids[index].clone();
        let buf = self.grid_buffer(index)?;
        NanoVdbGrid::parse(&buf, info).map_err(|e| e.into_error(&self.name))
    }

    /// Like [`Self::float_grid`] but `Ok(None)` when no grid has that name (pbrt-v4's
    /// optional "temperature" grid).
    pub fn float_grid_if_present(&self, name: &str) -> Result<Option<NanoVdbGrid>, NanoVdbError> {
        if self.grids.iter().any(|g| g.name == name) {
            self.float_grid(name).map(Some)
        } else {
            Ok(None)
        }
    }

    fn available(&self) -> String {
        if self.grids.is_empty() {
            return "none".into();
        }
        let names: Vec<String> = self
            .grids
            .iter()
            .map(|g| format!("\"{}\" ({})", g.name, g.grid_type.name()))
            .collect();
        names.join(", ")
    }
}

/// An error before the file name is attached.
pub(crate) enum Problem {
    Corrupt(String),
    Unsupported(String),
}

impl Problem {
    pub fn into_error(self, file: &str) -> NanoVdbError {
        match self {
            Problem::Corrupt(what) => NanoVdbError::Corrupt {
                file: file.to_string(),
                what,
            },
            Problem::Unsupported(what) => NanoVdbError::Unsupported {
                file: file.to_string(),
                what,
            },
        }
    }
}

impl From<String> for Problem {
    fn from(s: String) -> Self {
        Problem::Corrupt(s)
    }
}

fn check_version(v: Version, what: &str) -> Result<(), Problem> {
    if v.major() != MAJOR_VERSION {
        return Err(Problem::Unsupported(format!(
            "{what} has NanoVDB version {v}; only major version {MAJOR_VERSION} is supported"
        )));
    }
    Ok(())
}

fn check_magic(magic: u64, what: &str) -> Result<(), Problem> {
    if magic == MAGIC_LEGACY || magic == MAGIC_GRID || magic == MAGIC_FILE {
        return Ok(());
    }
    if magic.swap_bytes() == MAGIC_LEGACY
        || magic.swap_bytes() == MAGIC_GRID
        || magic.swap_bytes() == MAGIC_FILE
    {
        return Err(Problem::Unsupported(format!("{what} is big-endian")));
    }
    // OpenVDB files start with the magic number 0x56444220 ("VDB ").
    if magic as u32 == 0x5644_4220 {
        return Err(Problem::Corrupt(format!(
            "{what} is an OpenVDB (.vdb) file, not NanoVDB"
        )));
    }
    Err(Problem::Corrupt(format!(
        "{what} has magic number {magic:#018x}, not NanoVDB's"
    )))
}

fn parse_layout(bytes: &[u8]) -> Result<Vec<GridInfo>, Problem> {
    let b = Bytes { buf: bytes };
    let magic = b
        .u64(0)
        .map_err(|_| Problem::Corrupt("file is shorter than a NanoVDB header".into()))?;
    check_magic(magic, "the file")?;
    // A raw grid buffer carries its version at byte 16, a segment header at byte 8.
    let raw = magic == MAGIC_GRID
        || (magic == MAGIC_LEGACY
            && Version(b.u32(8)?).major() != MAJOR_VERSION
            && b.u32(grid_off::VERSION).map(|v| Version(v).major()) == Ok(MAJOR_VERSION));
    if raw {
        parse_raw_grids(&b)
    } else {
        parse_segments(&b)
    }
}

fn parse_segments(b: &Bytes) -> Result<Vec<GridInfo>, Problem> {
    let mut grids = Vec::new();
    let mut pos = 0usize;
    while pos < b.buf.len() {
        let magic = b.u64(pos)?;
        check_magic(magic, &format!("segment at byte {pos}"))?;
        let version = Version(b.u32(pos + 8)?);
        check_version(version, &format!("segment at byte {pos}"))?;
        let count = b.u16(pos + 12)? as usize;
        let codec = match b.u16(pos + 14)? {
            0 => Codec::None,
            1 => Codec::Zip,
            2 => Codec::Blosc,
            c => {
                return Err(Problem::Unsupported(format!(
                    "codec {c} in segment at byte {pos}"
                )))
            }
        };
        if count == 0 {
            return Err(Problem::Corrupt(format!(
                "segment at byte {pos} holds no grids"
            )));
        }
        pos += FILE_HEADER_SIZE;
        let mut metas = Vec::with_capacity(count);
        for _ in 0..count {
            let m = b.slice(pos, FILE_META_SIZE)?;
            let m = Bytes { buf: m };
            let name_size = m.u32(136)? as usize;
            let name = b.c_str(pos + FILE_META_SIZE, name_size)?;
            metas.push(GridInfo {
                name,
                grid_type: GridType(m.u32(32)?),
                grid_class: GridClass(m.u32(36)?),
                world_bbox: (m.dvec3(40)?, m.dvec3(64)?),
                index_bbox: (m.ivec3(88)?, m.ivec3(100)?),
                voxel_size: m.dvec3(112)?,
                voxel_count: m.u64(24)?,
                version,
                codec,
                grid_size: m.u64(0)?,
                stored_at: 0,
                stored_len: usize::try_from(m.u64(8)?).unwrap_or(usize::MAX),
            });
            pos += FILE_META_SIZE + name_size;
        }
        for mut g in metas {
            g.stored_at = pos;
            b.slice(pos, g.stored_len)
                .map_err(|e| Problem::Corrupt(format!("grid \"{}\" is truncated: {e}", g.name)))?;
            pos += g.stored_len;
            grids.push(g);
        }
    }
    Ok(grids)
}

fn parse_raw_grids(b: &Bytes) -> Result<Vec<GridInfo>, Problem> {
    let mut grids = Vec::new();
    let mut pos = 0usize;
    while pos < b.buf.len() {
        let what = format!("grid at byte {pos}");
        check_magic(b.u64(pos + grid_off::MAGIC)?, &what)?;
        let version = Version(b.u32(pos + grid_off::VERSION)?);
        check_version(version, &what)?;
        let size = b.u64(pos + grid_off::GRID_SIZE)?;
        let len = usize::try_from(size).unwrap_or(usize::MAX);
        if len < grid_off::SIZE {
            return Err(Problem::Corrupt(format!("{what} claims {size} bytes")));
        }
        let g = Bytes {
            buf: b
                .slice(pos, len)
                .map_err(|e| format!("{what} is truncated: {e}"))?,
        };
        let tree = Bytes {
            buf: g.slice(grid_off::SIZE, 64)?,
        };
        grids.push(GridInfo {
            name: g.c_str(grid_off::NAME, grid_off::NAME_LEN)?,
            grid_type: GridType(g.u32(grid_off::TYPE)?),
            grid_class: GridClass(g.u32(grid_off::CLASS)?),
            world_bbox: (
                g.dvec3(grid_off::WORLD_BBOX)?,
                g.dvec3(grid_off::WORLD_BBOX + 24)?,
            ),
            index_bbox: tree::root_bbox(&g).unwrap_or((IVec3::ZERO, IVec3::ZERO)),
            voxel_size: g.dvec3(grid_off::VOXEL_SIZE)?,
            voxel_count: tree.u64(56)?,
            version,
            codec: Codec::None,
            grid_size: size,
            stored_at: pos,
            stored_len: len,
        });
        pos += len;
    }
    Ok(grids)
}

/// The grid's uncompressed buffer, exactly `grid_size` bytes.
fn decode_buffer(bytes: &[u8], info: &GridInfo) -> Result<Vec<u8>, Problem> {
    let b = Bytes { buf: bytes };
    let stored = b.slice(info.stored_at, info.stored_len)?;
    let size = usize::try_from(info.grid_size)
        .map_err(|_| Problem::Corrupt(format!("grid \"{}\" size {}", info.name, info.grid_size)))?;
    let what = |e: String| Problem::Corrupt(format!("grid \"{}\": {e}", info.name));
    // A compressed grid cannot plausibly expand by more than zlib's 1032:1 limit.
    if info.codec != Codec::None && size / 1100 > stored.len() {
        return Err(what(format!(
            "{size} bytes cannot come from {} compressed",
            stored.len()
        )));
    }
    let out = match info.codec {
        Codec::None => {
            if stored.len() != size {
                return Err(what(format!(
                    "stored {} bytes, expected {size}",
                    stored.len()
                )));
            }
            stored.to_vec()
        }
        Codec::Zip => {
            let s = Bytes { buf: stored };
            let n = usize::try_from(s.u64(0)?).unwrap_or(usize::MAX);
            let z = s.slice(8, n).map_err(what)?;
            let mut out = Vec::with_capacity(size);
            flate2::read::ZlibDecoder::new(z)
                .take(size as u64 + 1)
                .read_to_end(&mut out)
                .map_err(|e| what(format!("ZIP: {e}")))?;
            if out.len() != size {
                return Err(what(format!(
                    "ZIP expanded to {} bytes, expected {size}",
                    out.len()
                )));
            }
            out
        }
        Codec::Blosc => {
            const CHUNK: usize = 1 << 30;
            let s = Bytes { buf: stored };
            let mut out = Vec::with_capacity(size);
            let mut pos = 0;
            while out.len() < size {
                let n = usize::try_from(s.u64(pos)?).unwrap_or(usize::MAX);
                let chunk = s.slice(pos + 8, n).map_err(what)?;
                let want = (size - out.len()).min(CHUNK);
                let (data, _) = blosc::decompress_chunk(chunk, want).map_err(|e| {
                    if e.contains("bit-shuffle") || e.contains("codec") || e.contains("version") {
                        Problem::Unsupported(format!("grid \"{}\": {e}", info.name))
                    } else {
                        what(e)
                    }
                })?;
                out.extend_from_slice(&data);
                pos += 8 + n;
            }
            out
        }
    };
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests;
