//! What NanoVDB files say about their grids: versions, codecs, grid types and
//! classes (NanoVDB's `Version`, `io::Codec`, `GridType`, `GridClass`), and the
//! per-grid metadata of a file (`io::FileMetaData`).

use glam::{DVec3, IVec3};

/// A packed `major.minor.patch` NanoVDB version (11, 11 and 10 bits from the top).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Version(pub u32);

impl Version {
    pub fn major(self) -> u32 {
        self.0 >> 21
    }
    pub fn minor(self) -> u32 {
        (self.0 >> 10) & 0x7ff
    }
    pub fn patch(self) -> u32 {
        self.0 & 0x3ff
    }
}

impl std::fmt::Display for Version {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}.{}", self.major(), self.minor(), self.patch())
    }
}

/// How a segment's grid buffers are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Codec {
    None,
    Zip,
    Blosc,
}

/// NanoVDB's `GridType`: the value type of a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridType(pub u32);

impl GridType {
    pub const FLOAT: Self = Self(1);
    pub const DOUBLE: Self = Self(2);
    pub const HALF: Self = Self(9);
    pub const FP4: Self = Self(13);
    pub const FP8: Self = Self(14);
    pub const FP16: Self = Self(15);
    pub const FPN: Self = Self(16);

    /// NanoVDB's name for the type.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 27] = [
            "Unknown",
            "Float",
            "Double",
            "Int16",
            "Int32",
            "Int64",
            "Vec3f",
            "Vec3d",
            "Mask",
            "Half",
            "UInt32",
            "Boolean",
            "RGBA8",
            "Fp4",
            "Fp8",
            "Fp16",
            "FpN",
            "Vec4f",
            "Vec4d",
            "Index",
            "OnIndex",
            "IndexMask",
            "OnIndexMask",
            "PointIndex",
            "Vec3u8",
            "Vec3u16",
            "UInt8",
        ];
        NAMES
            .get(self.0 as usize)
            .copied()
            .unwrap_or("(unknown type)")
    }
}

/// NanoVDB's `GridClass`: what a grid represents.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridClass(pub u32);

impl GridClass {
    pub const UNKNOWN: Self = Self(0);
    pub const LEVEL_SET: Self = Self(1);
    pub const FOG_VOLUME: Self = Self(2);

    /// NanoVDB's name for the class.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 10] = [
            "Unknown",
            "LevelSet",
            "FogVolume",
            "Staggered",
            "PointIndex",
            "PointData",
            "Topology",
            "VoxelVolume",
            "IndexGrid",
            "TensorGrid",
        ];
        NAMES
            .get(self.0 as usize)
            .copied()
            .unwrap_or("(unknown class)")
    }
}

/// What a file says about one of its grids, before the grid is decoded.
#[derive(Clone, Debug, PartialEq)]
pub struct GridInfo {
    pub name: String,
    pub grid_type: GridType,
    pub grid_class: GridClass,
    /// World-space bounds of the active voxels, `(min, max)`.
    pub world_bbox: (DVec3, DVec3),
    /// Index-space bounds of the active voxels (inclusive), `(min, max)`.
    pub index_bbox: (IVec3, IVec3),
    pub voxel_size: DVec3,
    pub voxel_count: u64,
    pub version: Version,
    pub codec: Codec,
    /// Uncompressed size of the grid buffer.
    pub grid_size: u64,
    /// Where the (possibly compressed) buffer starts in the file, and its length.
    pub(super) stored_at: usize,
    pub(super) stored_len: usize,
}

impl GridInfo {
    /// Metadata for a float grid that came from another format (OpenVDB).
    pub(crate) fn external(
        name: String,
        grid_class: GridClass,
        index_bbox: (IVec3, IVec3),
        world_bbox: (DVec3, DVec3),
        voxel_size: DVec3,
        voxel_count: u64,
    ) -> Self {
        Self {
            name,
            grid_type: GridType::FLOAT,
            grid_class,
            world_bbox,
            index_bbox,
            voxel_size,
            voxel_count,
            version: Version(0),
            codec: Codec::None,
            grid_size: 0,
            stored_at: 0,
            stored_len: 0,
        }
    }
}
