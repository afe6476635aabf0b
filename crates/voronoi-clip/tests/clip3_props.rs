//! Property: the clipped cell volumes sum to the mesh volume, for random sites in random convex
//! and non-convex closed meshes (and every cell mesh is closed).
use glam::DVec3;
use proptest::prelude::*;
use voronoi_clip::{clip_mesh, ClipOptions};

fn mesh_volume(v: &[DVec3], t: &[[u32; 3]]) -> f64 {
    regularity::mesh_moments(v, t, DVec3::ZERO).volume
}

/// The convex hull of `pts` as an outward triangle mesh (hull facets of the Delaunay
/// triangulation: the finite faces of its infinite tetrahedra).
fn hull(pts: &[DVec3]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let tri = delaunay3::Triangulation::from_slice(pts, &Default::default()).unwrap();
    let c = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    let mut t = Vec::new();
    for k in 0..tri.num_tets() as u32 {
        let q = tri.tet(k);
        if let Some(pos) = q.iter().position(|&x| x == delaunay3::INF) {
            let f: Vec<u32> = (0..4).filter(|&m| m != pos).map(|m| q[m]).collect();
            let (a, b, cc) = (pts[f[0] as usize], pts[f[1] as usize], pts[f[2] as usize]);
            if (b - a).cross(cc - a).dot(a - c) > 0.0 {
                t.push([f[0], f[1], f[2]]);
            } else {
                t.push([f[0], f[2], f[1]]);
            }
        }
    }
    (pts.to_vec(), t)
}

/// A star-shaped, generally non-convex closed mesh: a subdivided octahedron with radii `r`.
fn bumpy(r: &[f64]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    // latitude-longitude grid: nu x nv quads plus two poles
    let (nu, nv) = (6usize, 8usize);
    let mut v = vec![DVec3::new(0.0, 0.0, r[0])];
    for i in 1..nu {
        let th = std::f64::consts::PI * i as f64 / nu as f64;
        for j in 0..nv {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / nv as f64;
            let rr = r[(i * nv + j) % r.len()];
            v.push(DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * rr);
        }
    }
    v.push(DVec3::new(0.0, 0.0, -r[1]));
    let south = v.len() as u32 - 1;
    let id = |i: usize, j: usize| (1 + (i - 1) * nv + j % nv) as u32;
    let mut t = Vec::new();
    for j in 0..nv {
        t.push([0, id(1, j), id(1, j + 1)]);
        t.push([south, id(nu - 1, j + 1), id(nu - 1, j)]);
    }
    for i in 1..nu - 1 {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i, j + 1), id(i + 1, j), id(i + 1, j + 1));
            t.push([a, c, b]);
            t.push([b, c, d]);
        }
    }
    (v, t)
}

fn check(v: &[DVec3], t: &[[u32; 3]], sites: &[DVec3]) -> Result<(), TestCaseError> {
    let vol0 = mesh_volume(v, t);
    prop_assert!(vol0 > 0.0);
    let c = clip_mesh(
        v,
        t,
        sites,
        &ClipOptions {
            threads: 1,
            meshes: true,
            winding: false,
        },
    )
    .unwrap();
    let vol: f64 = c.cells.iter().map(|c| c.volume).sum();
    prop_assert!((vol - vol0).abs() <= 1e-10 * vol0, "{} vs {}", vol, vol0);
    for (cell, m) in c.cells.iter().zip(&c.meshes) {
        prop_assert!(cell.volume >= -1e-14 * vol0);
        if cell.volume > 1e-9 * vol0 {
            prop_assert!(m.check_closed().is_ok(), "cell {} not closed", cell.site);
        }
    }
    Ok(())
}

fn pt() -> impl Strategy<Value = DVec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn volumes_sum_in_random_convex_meshes(
        hull_pts in prop::collection::vec(pt(), 8..40),
        sites in prop::collection::vec(pt(), 1..120),
    ) {
        let (v, t) = hull(&hull_pts);
        check(&v, &t, &sites)?;
    }

    #[test]
    fn volumes_sum_in_random_non_convex_meshes(
        radii in prop::collection::vec(0.3..1.0f64, 48),
        sites in prop::collection::vec(pt(), 1..120),
    ) {
        let (v, t) = bumpy(&radii);
        check(&v, &t, &sites)?;
    }

    #[test]
    fn volumes_sum_for_sites_snapped_to_a_coarse_grid(
        sites in prop::collection::vec((-4i32..=4, -4i32..=4, -4i32..=4), 1..80),
    ) {
        // sites on a grid of step 1/4 in the cube [-1, 1]^3 (many on its faces, co-spherical
        // and coplanar configurations everywhere), domain the cube itself
        let mut sites: Vec<DVec3> = sites
            .into_iter()
            .map(|(x, y, z)| DVec3::new(x as f64, y as f64, z as f64) * 0.25)
            .collect();
        sites.dedup();
        let v: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            ))
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let t: Vec<[u32; 3]> = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        check(&v, &t, &sites)?;
    }
}
