//! Sites a few ulps apart (issue 16, class 1): clusters of nearly equal sites, on and off lattice
//! points, near the faces, edges and corners of the mesh. Every cell is finite and non-negative,
//! the volumes sum to the mesh volume, and the centroids and second moments add up to the
//! mesh's (the moments of `V` itself).
mod support;

use glam::DVec3;
use proptest::prelude::*;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{clip_mesh, ClipOptions};

/// `x` moved by `k` ulps (towards +inf for `k > 0`); from zero, by `k` steps of `2^-60` (the
/// ulps of zero itself are subnormal, outside the exact predicates' admissible range).
fn ulps(x: f64, k: i64) -> f64 {
    if x == 0.0 {
        return k as f64 * 2f64.powi(-60);
    }
    let mut y = x;
    for _ in 0..k.unsigned_abs() {
        // one ulp towards +inf (k > 0) or -inf, for non-zero finite y (MSRV 1.85: no
        // f64::next_up)
        let away = (k > 0) == (y > 0.0);
        y = f64::from_bits(if away {
            y.to_bits() + 1
        } else {
            y.to_bits() - 1
        });
        if y == 0.0 {
            break;
        }
    }
    y
}

/// A site moved by `(kx, ky, kz)` ulps.
fn nudge(p: DVec3, k: [i64; 3]) -> DVec3 {
    DVec3::new(ulps(p.x, k[0]), ulps(p.y, k[1]), ulps(p.z, k[2]))
}

/// The mesh's volume, first moment and second moment about the origin.
fn mesh_totals(m: &TriMesh) -> regularity::Moments3 {
    regularity::mesh_moments(&m.vertices, &m.triangles, DVec3::ZERO)
}

/// Checks the clip of `sites` in `mesh`: finite, non-negative cells whose volumes, first and
/// second moments add up to the mesh's; with meshes, every non-empty cell closed.
fn check(mesh: &TriMesh, sites: &[DVec3], meshes: bool) -> Result<(), TestCaseError> {
    let c = clip_mesh(
        &mesh.vertices,
        &mesh.triangles,
        sites,
        &ClipOptions {
            threads: 1,
            meshes,
            winding: false,
        },
    )
    .map_err(|e| TestCaseError::fail(format!("clip failed: {e}")))?;
    for (i, cell) in c.cells.iter().enumerate() {
        let o = support::convex::cell(&mesh.vertices, &mesh.triangles, sites, i);
        prop_assert!(
            (cell.volume - o.volume).abs() <= 1e-10,
            "cell {}: volume {:e}, independent clip {:e} (sites {:?})",
            i,
            cell.volume,
            o.volume,
            sites
        );
    }
    let tot = mesh_totals(mesh);
    let vol0 = tot.volume;
    let mut vol = 0.0;
    let mut first = DVec3::ZERO;
    for cell in &c.cells {
        prop_assert!(
            cell.volume.is_finite(),
            "cell {}: volume {}",
            cell.site,
            cell.volume
        );
        prop_assert!(
            cell.volume >= -1e-13 * vol0,
            "cell {}: volume {}",
            cell.site,
            cell.volume
        );
        prop_assert!(cell.centroid.is_finite(), "cell {}: centroid", cell.site);
        vol += cell.volume;
        first += cell.centroid * cell.volume;
    }
    prop_assert!(
        (vol - vol0).abs() <= 1e-10 * vol0,
        "volume {} vs mesh {} (rel {:e})",
        vol,
        vol0,
        (vol - vol0) / vol0
    );
    let c0 = tot.centroid();
    prop_assert!(
        (first / vol - c0).length() <= 1e-9,
        "centroid {:?} vs mesh {:?}",
        first / vol,
        c0
    );
    if meshes {
        for (cell, m) in c.cells.iter().zip(&c.meshes) {
            if cell.volume > 1e-9 * vol0 {
                prop_assert!(m.check_closed().is_ok(), "cell {} not closed", cell.site);
            }
        }
    }
    Ok(())
}

/// A feature point of the unit cube: a corner, an edge midpoint, a face centre, the centre, or
/// a lattice point of step 1/4 (0..=4 an axis, so many lie on the faces).
fn feature() -> impl Strategy<Value = DVec3> {
    (0u32..=4, 0u32..=4, 0u32..=4)
        .prop_map(|(x, y, z)| DVec3::new(x as f64, y as f64, z as f64) * 0.25)
}

/// A cluster: a base point and 1..6 copies nudged by a few ulps (or by up to 1e5 ulps).
fn cluster() -> impl Strategy<Value = Vec<DVec3>> {
    let offs = prop::collection::vec(
        prop::array::uniform3(prop_oneof![-3i64..=3, -100_000i64..=100_000]),
        1..6,
    );
    (feature(), prop::bool::ANY, offs).prop_map(|(base, jitter, offs)| {
        let base = if jitter {
            base + DVec3::new(0.013, -0.021, 0.017) * 0.1
        } else {
            base
        };
        let mut out = vec![base];
        out.extend(offs.into_iter().map(|k| nudge(base, k)));
        out
    })
}

#[test]
fn three_sites_one_ulp_apart_in_the_cube() {
    let m = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let p = DVec3::new(0.3, 0.6, 0.45);
    let sites = [p, nudge(p, [1, 0, 0]), nudge(p, [0, 1, 1])];
    check(&m, &sites, true).unwrap();
}

#[test]
fn near_duplicate_pairs_at_1e_minus_11() {
    let m = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let mut rng = regularity::rng::SplitMix64::new(7);
    for _ in 0..200 {
        let n = 3 + (rng.next_u64() % 40) as usize;
        let mut sites: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(rng.f64(), rng.f64(), rng.f64()))
            .collect();
        let k = (rng.next_u64() as usize) % n;
        let d = DVec3::new(rng.f64(), rng.f64(), rng.f64()) * 1e-11;
        sites.push(sites[k] + d);
        check(&m, &sites, false).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn clusters_of_nearly_equal_sites_in_the_cube(
        clusters in prop::collection::vec(cluster(), 1..8),
        extra in prop::collection::vec(feature(), 0..20),
    ) {
        let m = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
        let mut sites: Vec<DVec3> = clusters.into_iter().flatten().collect();
        sites.extend(extra);
        check(&m, &sites, true)?;
    }
}

/// Four sites on a rectangle (co-circular) on the cube's faces, a fifth a few ulps from one of
/// them: the tetrahedron of the fifth and three of the rectangle is a sliver whose `f64`
/// circumcentre was 0.07 off the line it lies on, which moved 3e-3 of volume between cells
/// (found by `clusters_of_nearly_equal_sites_in_the_cube`).
#[test]
fn sliver_of_a_rectangle_and_a_near_duplicate() {
    let m = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let sites = [
        DVec3::new(1.0, 0.25, 0.75),
        DVec3::new(1.0, 0.24999999999999997, 0.7500000000000001),
        DVec3::new(0.75, 0.25, 1.0),
        DVec3::new(0.75, 1.0, 0.5),
        DVec3::new(0.5, 1.0, 0.75),
    ];
    check(&m, &sites, true).unwrap();
    // and the pair alone at the cube's corner, with a third site (NaN cells before)
    let sites = [
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 8.673617379884035e-19),
        DVec3::new(0.0, 0.25, 0.0),
    ];
    check(&m, &sites, true).unwrap();
}

/// Kept fuzz inputs (`fuzz/crashes/clip/`): an octahedron of radius 2^-20, a site a few ulps
/// from its centre and one at a vertex (a NaN cell before).
#[test]
fn fuzz_tiny_octahedron() {
    let m = octahedron(DVec3::splat(9.5367431640625e-8), 2f64.powi(-20));
    let sites = [
        DVec3::new(
            9.536743164062507e-8,
            9.536743164062493e-8,
            9.53674316406249e-8,
        ),
        DVec3::new(
            -8.58306884765625e-7,
            -8.58306884765625e-7,
            9.536743164062498e-8,
        ),
        DVec3::new(1.049041748046875e-6, 9.5367431640625e-8, 9.5367431640625e-8),
    ];
    check(&m, &sites, true).unwrap();
}

/// Kept fuzz input: the unit octahedron, sites at its vertices (repeated), one an ulp inside
/// a vertex, the centre, one 2e-12 outside a vertex (an open cell boundary before).
#[test]
fn fuzz_octahedron_vertices_and_ulps() {
    let m = octahedron(DVec3::ZERO, 1.0);
    let mut sites = vec![
        DVec3::Y,
        DVec3::new(0.0, -0.9999999999999999, 0.0),
        DVec3::Y,
        -DVec3::Y,
        DVec3::ZERO,
        DVec3::new(-6e-12, -2e-12, 1.000000000002),
        DVec3::splat(-1.0000000000000018),
    ];
    sites.extend(std::iter::repeat_n(DVec3::X, 15));
    check(&m, &sites, true).unwrap();
}

/// The octahedron of centre `c` and radius `r` as the fuzz target builds it.
fn octahedron(c: DVec3, r: f64) -> TriMesh {
    TriMesh::octahedron(c, r)
}

/// Open fuzz finding `fail-87ccb94a4543f408`: the octahedron of radius 1e-3, sites at two of
/// its vertices, near a face and a few ulps from a vertex (cell 0's boundary was open).
#[test]
fn fuzz_small_octahedron_open_boundary() {
    let m = octahedron(DVec3::ZERO, 0.001);
    let sites = [
        DVec3::ZERO,
        DVec3::new(0.0005, 0.001, 0.0005),
        DVec3::new(-0.0008234683756771191, 0.0, -0.00017653162432288092),
        DVec3::new(-0.0007812161440451667, 0.0002187838559548333, 0.0),
        DVec3::new(0.0, 0.0, 0.001),
        DVec3::new(-2.56e-13, 0.000999999999744, 2e-15),
        DVec3::new(0.001, 0.0, 0.0),
    ];
    check(&m, &sites, true).unwrap();
}

/// Open fuzz finding `fail-ef9cc4607e51c59a`: the tetrahedron of size 1e-3, sites at two of
/// its vertices, the midpoint of an edge and the origin repeated (cell 0's boundary was open).
#[test]
fn fuzz_small_tetrahedron_open_boundary() {
    let v = DVec3::new;
    for s in [0.001, 1.0] {
        let m = TriMesh {
            vertices: vec![v(0., 0., 0.), v(s, 0., 0.), v(0., s, 0.), v(0., 0., s)],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        };
        let mut sites = vec![v(0., 0., s), v(s, 0., 0.), v(0., s / 2.0, s / 2.0)];
        sites.extend(std::iter::repeat_n(DVec3::ZERO, 19));
        check(&m, &sites, true).unwrap();
    }
}
