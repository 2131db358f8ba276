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

mod grid;

use std::path::Path;

use glam::{DVec3, IVec3};

use super::nanovdb::NanoVdbGrid;
use grid::read_grid;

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

pub(crate) const COMPRESS_ZIP: u32 = 0x1;
pub(crate) const COMPRESS_ACTIVE_MASK: u32 = 0x2;
pub(crate) const COMPRESS_BLOSC: u32 = 0x4;

/// The per-node metadata byte of `readCompressedValues`.
pub(crate) mod meta {
    pub const NO_MASK_OR_INACTIVE_VALS: u8 = 0;
    pub const NO_MASK_AND_MINUS_BG: u8 = 1;
    pub const NO_MASK_AND_ONE_INACTIVE_VAL: u8 = 2;
    pub const MASK_AND_NO_INACTIVE_VALS: u8 = 3;
    pub const MASK_AND_ONE_INACTIVE_VAL: u8 = 4;
    pub const MASK_AND_TWO_INACTIVE_VALS: u8 = 5;
    pub const NO_MASK_AND_ALL_VALS: u8 = 6;
}

pub(crate) enum Problem {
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
pub(crate) struct Cursor<'a> {
    pub buf: &'a [u8],
    pub pos: usize,
}

impl<'a> Cursor<'a> {
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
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
    pub fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    pub fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    pub fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    pub fn i64(&mut self) -> Result<i64, String> {
        Ok(i64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32()?))
    }
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub fn dvec3(&mut self) -> Result<DVec3, String> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    pub fn ivec3(&mut self) -> Result<IVec3, String> {
        Ok(IVec3::new(self.i32()?, self.i32()?, self.i32()?))
    }
    pub fn string(&mut self) -> Result<String, String> {
        let n = self.u32()? as usize;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
    pub fn seek(&mut self, pos: i64) -> Result<(), String> {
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
    pub(crate) grid_pos: i64,
    pub(crate) end_pos: i64,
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
pub(crate) fn skip_metadata(c: &mut Cursor) -> Result<Option<String>, String> {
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

#[cfg(test)]
mod tests;
