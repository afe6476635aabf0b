//! Each frame's CVT: volumes, adjacency, determinism, both routes.

use animate::decompose::{decompose, decompose_points, DecomposeError, DecomposeOptions};
use geometry::TriMesh;
use glam::DVec3;

fn opts(cells: usize, iterations: usize, seed: u64) -> DecomposeOptions {
    DecomposeOptions {
        cells,
        iterations,
        seed,
        threads: 0,
        meshes: false,
    }
}

fn assert_symmetric(a: &tessellation::Adjacency) {
    for i in 0..a.len() as u32 {
        for &j in a.of(i) {
            assert_ne!(i, j, "cell {i} lists itself");
            assert!(a.of(j).contains(&i), "{i} lists {j} but {j} not {i}");
        }
    }
}

#[test]
fn cube_volumes_sum_to_the_mesh_volume_and_adjacency_is_symmetric() {
    let mesh = TriMesh::cube(DVec3::splat(-1.0), DVec3::new(1.0, 2.0, 0.5));
    let f = decompose(&mesh, &opts(300, 5, 7)).expect("decompose");
    assert_eq!(f.sites.len(), 300);
    assert_eq!(f.cells.len(), 300);
    assert_eq!(f.adjacency.len(), 300);
    assert!(f.meshes.is_empty());
    let rel = (f.volume() - mesh.volume()).abs() / mesh.volume();
    println!(
        "cube, 300 cells: volume rel. error {rel:.2e}, {} iterations, {} evaluations, {:.3} s",
        f.iterations, f.evaluations, f.seconds
    );
    assert!(rel < 1e-12, "volume {} vs {}", f.volume(), mesh.volume());
    assert_eq!(f.iterations, 5);
    assert!(f.evaluations > 5);
    assert_symmetric(&f.adjacency);
    assert!(f.energy > 0.0 && f.energy.is_finite());
}

#[test]
fn the_iterations_lower_the_energy() {
    let mesh = TriMesh::icosphere(2, 1.0);
    let e0 = decompose(&mesh, &opts(200, 0, 3)).expect("start").energy;
    let e10 = decompose(&mesh, &opts(200, 10, 3))
        .expect("optimised")
        .energy;
    println!("energy: start {e0:.6e}, after 10 iterations {e10:.6e}");
    assert!(e10 < 0.9 * e0, "{e10} vs {e0}");
}

#[test]
fn deterministic_for_a_seed_and_thread_count_independent() {
    let mesh = TriMesh::icosphere(2, 1.0);
    let a = decompose(&mesh, &opts(150, 3, 11)).expect("a");
    let mut o = opts(150, 3, 11);
    o.threads = 1;
    let b = decompose(&mesh, &o).expect("b");
    assert_eq!(a.sites, b.sites);
    assert_eq!(a.adjacency, b.adjacency);
    assert_eq!(a.cells, b.cells);
    let c = decompose(&mesh, &opts(150, 3, 12)).expect("c");
    assert_ne!(a.sites, c.sites, "another seed, another start");
}

#[test]
fn meshes_on_request_close_and_carry_the_surface() {
    let mesh = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let mut o = opts(60, 2, 1);
    o.meshes = true;
    let f = decompose(&mesh, &o).expect("decompose");
    assert_eq!(f.meshes.len(), 60);
    let mut surface = 0.0;
    for (c, m) in f.cells.iter().zip(&f.meshes) {
        assert!(m.check_closed().is_ok(), "cell {} not closed", c.site);
        assert!((m.volume() - c.volume).abs() < 1e-12);
        for (t, s) in m.triangles.iter().zip(&m.support) {
            if *s == tessellation::Support::Surface {
                let [a, b, cc] = t.map(|v| m.vertices[v as usize]);
                surface += (b - a).cross(cc - a).length() / 2.0;
            }
        }
    }
    assert!((surface - 6.0).abs() < 1e-9, "surface pieces {surface}");
}

#[test]
fn too_few_cells_and_bad_points_are_refused() {
    let mesh = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let e = decompose(&mesh, &opts(3, 1, 0)).unwrap_err();
    assert!(
        matches!(e, DecomposeError::BadOption { name: "cells", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("3 cells"), "{e}");
    let p = [DVec3::ZERO, DVec3::X];
    let e = decompose_points(&p, &[DVec3::X], &opts(10, 1, 0)).unwrap_err();
    assert!(matches!(e, DecomposeError::Points(_)), "{e}");
    assert!(std::error::Error::source(&e).is_some());
    let e = decompose_points(&[], &[], &opts(10, 1, 0)).unwrap_err();
    assert!(matches!(e, DecomposeError::Points(_)), "{e}");
}

/// The points route on the vertices of an icosphere (radius 1, 2562 points, normals radial).
/// Two effects move the volume from the sphere's `4/3 pi`: the IMLS zero set of points on a
/// sphere bulges outward between the points (the tangent planes lie outside the sphere),
/// by `O((s/r)^2)` for the point spacing `s` (~0.07 here); the CVT1 clip's cells are the hull of
/// their inside vertices and edge crossings, which cuts the boundary cells' curved part and
/// loses `O((h/r)^2)` of the volume for the cell size `h` (~0.2 for 600 cells; 0.3 % at 20000
/// cells per `implicit_clip::domain`'s test, about 20 times that at 600). Hence 3 %.
#[test]
fn points_route_on_a_sphere() {
    let sphere = TriMesh::icosphere(4, 1.0);
    let points = sphere.vertices.clone();
    let normals: Vec<DVec3> = points.iter().map(|p| p.normalize()).collect();
    let f = decompose_points(&points, &normals, &opts(600, 3, 5)).expect("points");
    let exact = 4.0 / 3.0 * std::f64::consts::PI;
    let rel = (f.volume() - exact) / exact;
    println!(
        "sphere from {} points, 600 cells: volume rel. error {rel:+.3e}, {:.2} s",
        points.len(),
        f.seconds
    );
    assert!(rel.abs() < 0.03, "volume {} vs {exact}", f.volume());
    assert_eq!(f.cells.len(), 600);
    assert_eq!(f.adjacency.len(), 600);
    assert_symmetric(&f.adjacency);
    let isolated = (0..600u32)
        .filter(|&i| f.adjacency.of(i).is_empty())
        .count();
    assert_eq!(isolated, 0, "cells without neighbours");
    let g = decompose_points(&points, &normals, &opts(600, 3, 5)).expect("again");
    assert_eq!(f.sites, g.sites);
}

/// Without meshes the cells are the optimiser's last clip: they must be those of a fresh clip
/// of the final sites, and the same as with meshes (a clip of its own).
#[test]
fn the_kept_last_clip_is_the_clip_of_the_final_sites() {
    let mesh = TriMesh::torus(1.0, 0.4, 24, 12);
    let f = decompose(&mesh, &opts(250, 4, 2)).expect("decompose");
    let c =
        voronoi_clip::clip(&mesh, &f.sites, &voronoi_clip::ClipOptions::default()).expect("clip");
    assert_eq!(f.cells, c.cells);
    assert_eq!(f.adjacency, c.adjacency);
    let mut o = opts(250, 4, 2);
    o.meshes = true;
    let g = decompose(&mesh, &o).expect("with meshes");
    assert_eq!(f.sites, g.sites);
    assert_eq!(f.cells, g.cells);
    assert_eq!(g.meshes.len(), 250);
}

/// Two overlapping unit cubes as one self-intersecting mesh (what linear blend skinning makes
/// of a bent limb): the exact clipper with the winding number counts the overlap twice, so the
/// cells add up to the signed volume 2 exactly (the union is 1.5), no cell is lost, and
/// `pipeline::decompose_frame` takes that route.
#[test]
fn a_self_intersecting_mesh_goes_through_the_winding_number() {
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::cube(DVec3::new(0.5, 0.0, 0.0), DVec3::new(1.5, 1.0, 1.0));
    let mesh = TriMesh::concat(&[&a, &b]);
    assert!((mesh.volume() - 2.0).abs() < 1e-12);
    assert!(!geometry::mesh::self_intersections(&mesh, 1).is_empty());
    let o = opts(300, 10, 1);
    let f = animate::decompose::decompose_overlapping(&mesh, &o).expect("winding route");
    let empty = f.cells.iter().filter(|c| c.volume <= 0.0).count();
    assert_eq!(empty, 0, "{empty} empty cells");
    assert!((f.volume() - 2.0).abs() < 1e-10, "volume {}", f.volume());
    let g = animate::pipeline::decompose_frame(&mesh, &o).expect("pipeline route");
    assert_eq!(f.sites, g.sites);
    // the clipper without the winding number refuses it (the reason for the option)
    assert!(decompose(&mesh, &o).is_err());
}

/// The template's surface of a self-intersecting frame: the pieces that bound the volume. Two
/// overlapping boxes (areas 6 and 1.9; 0.15 of the first and 0.95 of the second buried in the
/// other): all pieces sum to 7.9, the bounding ones to the union's 6.8, up to the pieces that
/// straddle an intersection curve (each kept or dropped by its centroid).
#[test]
fn buried_pieces_are_dropped_from_the_template_surface() {
    use animate::pipeline::observe::{bounding, pieces};
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::cube(DVec3::new(0.5, 0.2, 0.3), DVec3::new(1.5, 0.7, 0.6));
    let mesh = TriMesh::concat(&[&a, &b]);
    let mut o = opts(400, 0, 3);
    o.meshes = true;
    let f = animate::decompose::decompose_overlapping(&mesh, &o).expect("winding route");
    let area = |p: &animate::pipeline::observe::Pieces| {
        TriMesh::new(p.vertices.clone(), p.triangles.clone())
            .expect("pieces")
            .area()
    };
    let all = pieces(&f);
    assert!((area(&all) - 7.9).abs() < 1e-9, "all pieces {}", area(&all));
    let outer = bounding(all, &geometry::mesh::Inside::new(&mesh), 1e-6);
    assert!(
        (area(&outer) - 6.8).abs() < 0.1,
        "bounding pieces {}",
        area(&outer)
    );
    assert_eq!(outer.triangles.len(), outer.cell.len());
    assert!(outer
        .triangles
        .iter()
        .flatten()
        .all(|&v| (v as usize) < outer.vertices.len()));
}
