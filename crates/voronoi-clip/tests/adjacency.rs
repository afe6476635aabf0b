//! The cell adjacency of the mesh and polygon domains (`Tessellation::adjacency`): the Delaunay
//! neighbour graph of the sites, holding every pair of cells that share a face.
use delaunay3::Triangulation;
use geometry::rng::SplitMix64;
use glam::{DVec2, DVec3};
use std::collections::{BTreeSet, HashMap};
use tessellation::{Adjacency, Support, Tessellator};
use voronoi_clip::clip2::Polygon;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{MeshDomain, PolygonDomain};

fn flat3(p: &[DVec3]) -> Vec<f64> {
    p.iter().flat_map(|q| q.to_array()).collect()
}

/// The adjacency is symmetric, its pairs as a set.
fn pairs(a: &Adjacency) -> BTreeSet<[u32; 2]> {
    for i in 0..a.len() as u32 {
        for &j in a.of(i) {
            assert!(a.of(j).contains(&i), "{i} -> {j} but not back");
        }
    }
    a.pairs().into_iter().collect()
}

/// 3D: the pairs of the sites' own Delaunay triangulation, but for some between two hull
/// sites (the clipper's far ghost sites cut those whose Voronoi face lies far outside the
/// domain); and every cell pair sharing a `Bisector` face of the cell meshes.
#[test]
fn mesh_domain_adjacency_is_the_delaunay_graph() {
    let mut r = SplitMix64::new(17);
    // sites inside and a few outside the cube, plus a repeated one (no neighbours)
    let mut sites: Vec<DVec3> = (0..400)
        .map(|_| r.in_box(DVec3::splat(-0.1), DVec3::splat(1.1)))
        .collect();
    sites.push(sites[5]);
    let rho: tessellation::Density = std::sync::Arc::new(|_| 1.0);
    let mut d = MeshDomain::new(TriMesh::cube(DVec3::ZERO, DVec3::ONE), 1).with_density(rho);
    let tess = d.update(&flat3(&sites)).unwrap();
    let a = tess
        .adjacency
        .as_ref()
        .expect("the mesh domain fills the adjacency");
    assert_eq!(a.len(), sites.len());
    assert!(a.of(400).is_empty(), "a duplicate site has no neighbours");
    let got = pairs(a);

    let tri = Triangulation::from_slice(&sites, &Default::default()).unwrap();
    let delaunay: BTreeSet<[u32; 2]> = tri.edges().into_iter().collect();
    assert!(got.is_subset(&delaunay));
    for &[i, j] in delaunay.difference(&got) {
        assert!(
            tri.is_hull_vertex(i) && tri.is_hull_vertex(j),
            "Delaunay edge {i}-{j} missing"
        );
    }
    assert!(got.len() * 10 > delaunay.len() * 9, "few edges missing");

    let mut shared = 0;
    for (i, m) in tess.meshes.iter().enumerate() {
        for s in &m.support {
            if let Support::Bisector(j) = *s {
                assert!(got.contains(&[(i as u32).min(j), (i as u32).max(j)]));
                shared += 1;
            }
        }
    }
    assert!(shared > 0);
}

/// 2D: exactly the pairs of the sites' Delaunay triangulation (the polygon clipper has no
/// ghost sites).
#[test]
fn polygon_domain_adjacency_is_the_delaunay_graph() {
    use spade::{DelaunayTriangulation, Point2, Triangulation as _};
    let mut r = SplitMix64::new(3);
    let mut sites: Vec<DVec2> = (0..300)
        .map(|_| DVec2::new(r.range(-0.2, 1.2), r.range(-0.2, 1.2)))
        .collect();
    sites.push(sites[7]);
    let mut d = PolygonDomain::new(Polygon::try_square(1.0).unwrap());
    let flat: Vec<f64> = sites.iter().flat_map(|p| p.to_array()).collect();
    let tess = d.update(&flat).unwrap();
    let a = tess
        .adjacency
        .as_ref()
        .expect("the polygon domain fills the adjacency");
    assert_eq!(a.len(), sites.len());
    assert!(a.of(300).is_empty(), "a duplicate site has no neighbours");
    let got = pairs(a);

    // spade numbers its vertices in its own order: back to the sites by position
    let index: HashMap<[u64; 2], u32> = (0..300u32)
        .map(|i| (sites[i as usize].to_array().map(f64::to_bits), i))
        .collect();
    let points = sites[..300].iter().map(|p| Point2::new(p.x, p.y)).collect();
    let dt: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::bulk_load(points).unwrap();
    let delaunay: BTreeSet<[u32; 2]> = dt
        .undirected_edges()
        .map(|e| {
            let [u, v] = e
                .vertices()
                .map(|v| index[&[v.position().x, v.position().y].map(f64::to_bits)]);
            [u.min(v), u.max(v)]
        })
        .collect();
    assert_eq!(got, delaunay);
}

/// The mesh domain keeps its last update: `last_at` gives it for those sites only, and the
/// summed clip phases grow with each update.
#[test]
fn mesh_domain_keeps_its_last_update() {
    let mut rng = SplitMix64::new(3);
    let pts: Vec<DVec3> = (0..60)
        .map(|_| DVec3::new(rng.f64(), rng.f64(), rng.f64()))
        .collect();
    let sites = flat3(&pts);
    let mut d = MeshDomain::new(TriMesh::cube(DVec3::ZERO, DVec3::ONE), 1);
    assert!(
        d.last_at(&sites).is_none(),
        "nothing before the first update"
    );
    let first = d.update(&sites).expect("clip").clone();
    let kept = d.last_at(&sites).expect("kept");
    assert_eq!(kept.moments, first.moments);
    assert_eq!(kept.adjacency, first.adjacency);
    let t1 = d.clip_times().delaunay + d.clip_times().cells;
    let mut moved = sites.clone();
    moved[0] *= 0.5;
    d.update(&moved).expect("clip");
    assert!(d.last_at(&sites).is_none(), "other sites");
    assert!(d.last_at(&moved).is_some());
    assert!(d.clip_times().delaunay + d.clip_times().cells > t1);
    assert!(d.into_last_at(&moved).is_some());
}
