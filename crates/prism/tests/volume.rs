//! The volume data layer through its public API, on committed fixtures: the same
//! linear density field `1 + x/2 + y/4 - z/8` (index space, 16^3 voxels, voxel size
//! 0.1, translated by (1, 2, 3)) stored as NanoVDB (ZIP, with an Fp16 "temperature"
//! grid) and as OpenVDB (BLOSC, active-mask compression). Trilinear interpolation
//! reproduces a linear field exactly, so samples inside the block have a closed form.

use glam::{IVec3, Vec3};
use prism::geometry::Bounds3;
use prism::volume::nanovdb::{GridClass, GridType};
use prism::volume::{
    CloudDensity, DensityField, MajorantGrid, NanoVdbError, NanoVdbFile, VdbFile,
    DEFAULT_MAJORANT_RES,
};

fn fixture(name: &str) -> String {
    format!(
        "{}/tests/fixtures/volume/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn field_at_world(p: Vec3) -> f32 {
    let i = (p - Vec3::new(1.0, 2.0, 3.0)) / 0.1;
    1.0 + 0.5 * i.x + 0.25 * i.y - 0.125 * i.z
}

/// Deterministic points strictly inside the block's voxel centres (index 0..15).
fn inner_points(n: usize) -> Vec<Vec3> {
    let mut s = 42u64;
    let mut u = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| Vec3::new(1.0, 2.0, 3.0) + Vec3::new(u(), u(), u()) * 1.5)
        .collect()
}

#[test]
fn nanovdb_fixture_reads_as_written() {
    let f = NanoVdbFile::open(fixture("linear.nvdb")).unwrap();
    let names: Vec<_> = f
        .grids()
        .iter()
        .map(|g| (g.name.as_str(), g.grid_type))
        .collect();
    assert_eq!(
        names,
        [
            ("density", GridType::FLOAT),
            ("temperature", GridType::FP16)
        ]
    );
    assert_eq!(f.grids()[0].grid_class, GridClass::FOG_VOLUME);
    assert_eq!(f.grids()[0].voxel_count, 16 * 16 * 16);
    let d = f.float_grid("density").unwrap();
    assert_eq!(d.index_bbox(), (IVec3::ZERO, IVec3::splat(15)));
    let b = d.world_bounds();
    assert!((b.min - Vec3::new(1.0, 2.0, 3.0)).abs().max_element() < 1e-5);
    assert!((b.max - Vec3::new(2.6, 3.6, 4.6)).abs().max_element() < 1e-5);
    for p in inner_points(500) {
        assert!((d.density(p) - field_at_world(p)).abs() < 1e-4, "{p}");
    }
    let t = f.float_grid_if_present("temperature").unwrap().unwrap();
    assert!((t.sample_world(Vec3::new(1.15, 2.15, 3.15)) - 1500.0).abs() < 0.1);
    assert!(f.float_grid_if_present("Le").unwrap().is_none());
}

#[test]
fn openvdb_fixture_matches_the_nanovdb_one() {
    let v = VdbFile::open(fixture("linear.vdb")).unwrap();
    assert_eq!(v.grids().len(), 1);
    let a = v.float_grid("density").unwrap();
    let n = NanoVdbFile::open(fixture("linear.nvdb"))
        .unwrap()
        .float_grid("density")
        .unwrap();
    assert_eq!(a.index_bbox(), n.index_bbox());
    for p in inner_points(500) {
        assert!((a.density(p) - n.density(p)).abs() < 1e-5, "{p}");
    }
    for x in -1..17 {
        let c = IVec3::new(x, 7, 3);
        assert_eq!(a.value(c), n.value(c));
    }
}

#[test]
fn majorants_bound_the_fixture_along_rays() {
    let g = NanoVdbFile::open(fixture("linear.nvdb"))
        .unwrap()
        .float_grid("density")
        .unwrap();
    let b = g.world_bounds();
    let m = MajorantGrid::from_field(&g, b, IVec3::splat(DEFAULT_MAJORANT_RES));
    // The largest voxel is at index (15, 15, 0): 1 + 7.5 + 3.75.
    assert!((m.max() - 12.25).abs() < 1e-4, "{}", m.max());
    let pts = inner_points(400);
    for w in pts.windows(2) {
        let o = w[0] + (w[0] - w[1]) * 3.0;
        let d = (w[1] - w[0]).normalize();
        let segs: Vec<_> = m.ray_segments(o, d, 100.0).collect();
        assert!(!segs.is_empty());
        for s in segs.windows(2) {
            assert_eq!(s[0].t_max, s[1].t_min);
        }
        for s in &segs {
            for k in 0..=6 {
                let t = s.t_min + (s.t_max - s.t_min) * k as f32 / 6.0;
                assert!(g.density(o + d * t) <= s.max_density + 1e-4);
            }
        }
    }
}

#[test]
fn cloud_density_through_the_public_api() {
    let c = CloudDensity::default();
    assert_eq!((c.density, c.wispiness, c.frequency), (1.0, 1.0, 5.0));
    let unit = Bounds3 {
        min: Vec3::ZERO,
        max: Vec3::ONE,
    };
    let m = MajorantGrid::from_field(&c, unit, IVec3::splat(4));
    assert_eq!(m.max(), 1.0);
    for p in inner_points(200) {
        let d = c.density(p - Vec3::new(1.0, 2.0, 3.0));
        assert!((0.0..=1.0).contains(&d));
    }
}

#[test]
fn each_reader_rejects_the_other_format_by_name() {
    let e = NanoVdbFile::open(fixture("linear.vdb")).err().unwrap();
    assert!(matches!(e, NanoVdbError::Corrupt { .. }));
    assert!(
        e.to_string().contains("linear.vdb") && e.to_string().contains("OpenVDB"),
        "{e}"
    );
    let e = VdbFile::open(fixture("linear.nvdb"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("linear.nvdb") && e.contains("NanoVDB"), "{e}");
}

/// The same field written by the OpenVDB and NanoVDB tools themselves (fixtures/volume/
/// tools/, made by OpenVDB 10.0.1 and nanovdb_convert 32.4.2; see its README): prism's
/// readers give the field's values, from OpenVDB's own BLOSC-compressed file and from
/// NanoVDB's ZIP, BLOSC and 16-bit quantised files.
#[test]
fn files_written_by_the_vdb_libraries_read_as_their_field() {
    let dir = |name: &str| fixture(&format!("tools/{name}"));
    let check =
        |what: &str, d: &prism::volume::NanoVdbGrid, t: &prism::volume::NanoVdbGrid, tol: f32| {
            assert_eq!(d.index_bbox(), (IVec3::ZERO, IVec3::splat(15)), "{what}");
            for p in inner_points(500) {
                let (got, want) = (d.density(p), field_at_world(p));
                assert!(
                    (got - want).abs() <= tol * want.abs().max(1.0),
                    "{what} at {p}: {got} vs {want}"
                );
            }
            // Temperature 1000 + 10 i at voxel centres (index i at world 1 + 0.1 i).
            for i in 0..16 {
                let p = Vec3::new(1.0 + 0.1 * i as f32, 2.7, 3.4);
                let want = 1000.0 + 10.0 * i as f32;
                assert!(
                    (t.sample_world(p) - want).abs() <= tol * want,
                    "{what} temperature at {p}"
                );
            }
        };
    let v = VdbFile::open(dir("openvdb10.vdb")).unwrap();
    let (d, t) = (
        v.float_grid("density").unwrap(),
        v.float_grid("temperature").unwrap(),
    );
    check("openvdb10.vdb", &d, &t, 1e-5);
    for (name, tol) in [
        ("nanovdb_zip.nvdb", 1e-5),
        ("nanovdb_blosc.nvdb", 1e-5),
        // 16-bit quantisation over the grid's value range (about 13 for the density).
        ("nanovdb_fp16.nvdb", 1e-3),
    ] {
        let f = NanoVdbFile::open(dir(name)).unwrap();
        let d = f.float_grid("density").unwrap();
        let t = f.float_grid_if_present("temperature").unwrap().unwrap();
        check(name, &d, &t, tol);
    }
}
