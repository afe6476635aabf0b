//! The clipped tessellation of closed meshes: conservation, known answers, degenerate contacts.
use glam::DVec3;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{clip_mesh, ClipOptions};

/// 12-triangle box, outward.
fn cube(lo: DVec3, hi: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let m = TriMesh::cube(lo, hi);
    (m.vertices, m.triangles)
}

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn total(c: &voronoi_clip::Clipped) -> f64 {
    c.cells.iter().map(|c| c.volume).sum()
}

#[test]
fn random_sites_in_unit_cube_conserve_volume() {
    let (v, t) = cube(DVec3::ZERO, DVec3::ONE);
    let mut r = Rng(12345);
    for n in [1usize, 5, 100, 2000] {
        let sites: Vec<DVec3> = (0..n).map(|_| DVec3::new(r.f(), r.f(), r.f())).collect();
        let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
        let vol = total(&c);
        assert!((vol - 1.0).abs() < 1e-12, "n={n}: volume {vol}");
        for cell in &c.cells {
            assert!(
                cell.volume > 0.0,
                "n={n}: cell {} volume {}",
                cell.site,
                cell.volume
            );
        }
    }
}

#[test]
fn sites_outside_and_non_convex_conserve() {
    // a cube domain with sites in a larger box (many outside)
    let (v, t) = cube(DVec3::splat(-1.0), DVec3::splat(1.0));
    let mut r = Rng(777);
    let sites: Vec<DVec3> = (0..500)
        .map(|_| DVec3::new(r.f(), r.f(), r.f()) * 4.0 - DVec3::splat(2.0))
        .collect();
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    let vol = total(&c);
    assert!((vol - 8.0).abs() < 1e-11, "volume {vol}");
    assert!(c.cells.iter().all(|c| c.volume >= -1e-15));
}

#[test]
fn cubic_lattice_gives_unit_cubes() {
    // sites at integer + 0.5 in [0, k]^3: the box faces lie on the lattice's bisector planes,
    // every Voronoi vertex is degenerate (8 sites co-spherical) and lies on the surface
    // when it is on the box boundary
    let k = 4;
    let (v, t) = cube(DVec3::ZERO, DVec3::splat(k as f64));
    let mut sites = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                sites.push(DVec3::new(x as f64, y as f64, z as f64) + 0.5);
            }
        }
    }
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    for cell in &c.cells {
        assert!(
            (cell.volume - 1.0).abs() < 1e-12,
            "cell {} volume {}",
            cell.site,
            cell.volume
        );
        assert!((cell.centroid - sites[cell.site as usize]).length() < 1e-12);
        assert!(
            (cell.g - 1.0 / 12.0).abs() < 1e-12,
            "cell {} G {}",
            cell.site,
            cell.g
        );
    }
}

/// An L-shaped prism (non-convex), volume 3: ([0,2]x[0,1] ∪ [0,1]x[0,2]) x [0,1].
fn l_prism() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let m = TriMesh::l_shape();
    (m.vertices, m.triangles)
}

/// Icosphere of radius 1 (outward).
fn icosphere(sub: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let m = TriMesh::icosphere(sub, 1.0);
    (m.vertices, m.triangles)
}

fn mesh_volume(v: &[DVec3], t: &[[u32; 3]]) -> f64 {
    regularity::mesh_moments(v, t, DVec3::ZERO).volume
}

#[test]
fn l_prism_random_sites_conserve_volume() {
    let (v, t) = l_prism();
    assert!((mesh_volume(&v, &t) - 3.0).abs() < 1e-14);
    let mut r = Rng(99);
    for n in [3usize, 50, 1000] {
        let sites: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(r.f() * 2.4 - 0.2, r.f() * 2.4 - 0.2, r.f() * 1.2 - 0.1))
            .collect();
        let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
        let vol = total(&c);
        assert!((vol - 3.0).abs() < 1e-12 * 3.0, "n={n}: {vol}");
        // centroid of the whole = centroid of the L: (5/6, 5/6, 1/2)
        let cm: DVec3 = c.cells.iter().map(|c| c.centroid * c.volume).sum::<DVec3>() / vol;
        assert!(
            (cm - DVec3::new(5.0 / 6.0, 5.0 / 6.0, 0.5)).length() < 1e-12,
            "{cm}"
        );
    }
}

#[test]
fn icosphere_random_sites_conserve_volume() {
    let (v, t) = icosphere(3);
    let vol0 = mesh_volume(&v, &t);
    let mut r = Rng(5);
    let sites: Vec<DVec3> = (0..3000)
        .map(|_| DVec3::new(r.f(), r.f(), r.f()) * 2.2 - DVec3::splat(1.1))
        .collect();
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    let vol = total(&c);
    assert!((vol - vol0).abs() < 1e-12 * vol0, "{vol} vs {vol0}");
    // surface area adds up too
    let area: f64 = c.cells.iter().map(|c| c.surface_area).sum();
    let area0: f64 = t
        .iter()
        .map(|&[a, b, c]| {
            0.5 * (v[b as usize] - v[a as usize])
                .cross(v[c as usize] - v[a as usize])
                .length()
        })
        .sum();
    assert!((area - area0).abs() < 1e-12 * area0, "{area} vs {area0}");
}

#[test]
fn interior_cells_equal_the_voronoi_cells() {
    let (v, t) = cube(DVec3::ZERO, DVec3::ONE);
    let mut r = Rng(31);
    let sites: Vec<DVec3> = (0..800).map(|_| DVec3::new(r.f(), r.f(), r.f())).collect();
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    let tri = delaunay3::Triangulation::from_slice(&sites, &Default::default()).unwrap();
    let mut checked = 0;
    for cell in c.cells.iter().filter(|c| !c.boundary) {
        let vc = tri.voronoi_cell(cell.site).unwrap();
        assert!(vc.bounded);
        let xi = sites[cell.site as usize];
        let mut m = regularity::Moments3::ZERO;
        for f in &vc.faces {
            let p = &vc.vertices;
            let f0 = p[f.vertices[0] as usize] - xi;
            for w in f.vertices[1..].windows(2) {
                m.add_tet(f0, p[w[0] as usize] - xi, p[w[1] as usize] - xi);
            }
        }
        assert!((m.volume - cell.volume).abs() < 1e-12, "cell {}", cell.site);
        assert!((xi + m.centroid() - cell.centroid).length() < 1e-12);
        checked += 1;
    }
    assert!(checked > 100, "{checked} interior cells");
}

#[test]
fn bcc_lattice_gives_truncated_octahedra_inside() {
    // BCC lattice (two interleaved cubic lattices) in a box; cells away from the boundary
    // are truncated octahedra of volume 4 (lattice constant 2, 2 sites a cube of volume 8)
    let k = 5;
    let (v, t) = cube(DVec3::splat(-0.5), DVec3::splat(2.0 * k as f64 - 0.5));
    let mut sites = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                let p = DVec3::new(x as f64, y as f64, z as f64) * 2.0;
                sites.push(p);
                sites.push(p + 1.0);
            }
        }
    }
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    let vol0 = (2.0 * k as f64).powi(3);
    assert!((total(&c) - vol0).abs() < 1e-11 * vol0);
    let mut inner = 0;
    // sites whose 14 lattice neighbours all exist
    let full = |p: DVec3| (0..3).all(|a| p[a] >= 2.0 && p[a] <= 2.0 * k as f64 - 3.0);
    for cell in c.cells.iter().filter(|c| full(sites[c.site as usize])) {
        assert!(!cell.boundary);
        assert!(
            (cell.volume - 4.0).abs() < 1e-12,
            "cell {} {}",
            cell.site,
            cell.volume
        );
        assert!(
            (cell.g - regularity::G3_TRUNCATED_OCTAHEDRON).abs() < 1e-12,
            "cell {} G {}",
            cell.site,
            cell.g
        );
        assert_eq!(cell.faces, 14);
        inner += 1;
    }
    assert!(inner >= 27, "{inner}");
}

#[test]
fn sites_on_mesh_vertices_edges_and_faces() {
    let (v, t) = cube(DVec3::ZERO, DVec3::splat(2.0));
    let mut sites: Vec<DVec3> = v.clone(); // on every corner
    sites.push(DVec3::new(1.0, 0.0, 0.0)); // on an edge
    sites.push(DVec3::new(1.0, 1.0, 0.0)); // on a face (on the diagonal of its two triangles)
    sites.push(DVec3::new(0.5, 1.5, 2.0)); // on a face
    sites.push(DVec3::splat(1.0)); // centre
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    assert!((total(&c) - 8.0).abs() < 1e-13, "{}", total(&c));
    // by symmetry the eight corner cells... all cells non-empty
    assert!(c.cells.iter().all(|c| c.volume > 0.0));
}

#[test]
fn mesh_faces_coplanar_with_bisectors_and_vertices_on_them() {
    // sites mirrored across the faces of the box: every box face is a bisector plane
    let (v, t) = cube(DVec3::ZERO, DVec3::ONE);
    let mut sites = vec![DVec3::splat(0.5)];
    for a in 0..3 {
        for s in [-0.5, 1.5] {
            let mut p = DVec3::splat(0.5);
            p[a] = s;
            sites.push(p);
        }
    }
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    assert!(
        (c.cells[0].volume - 1.0).abs() < 1e-14,
        "{}",
        c.cells[0].volume
    );
    for cell in &c.cells[1..] {
        assert!(cell.volume.abs() < 1e-14, "{}", cell.volume);
    }
}

#[test]
fn duplicate_and_single_sites() {
    let (v, t) = cube(DVec3::ZERO, DVec3::ONE);
    let c = clip_mesh(&v, &t, &[DVec3::splat(0.3)], &ClipOptions::default()).unwrap();
    assert!((c.cells[0].volume - 1.0).abs() < 1e-14);
    let s = [DVec3::splat(0.3), DVec3::splat(0.7), DVec3::splat(0.3)];
    let c = clip_mesh(&v, &t, &s, &ClipOptions::default()).unwrap();
    assert_eq!(c.cells.len(), 3);
    assert_eq!(c.stats.duplicate_sites, 1);
    assert_eq!(c.cells[2].volume, 0.0);
    assert!((c.cells[0].volume - 0.5).abs() < 1e-14);
    assert!(clip_mesh(
        &v,
        &t,
        &[DVec3::new(f64::NAN, 0.0, 0.0)],
        &ClipOptions::default()
    )
    .is_err());
}

fn check_meshes(v: &[DVec3], t: &[[u32; 3]], sites: &[DVec3]) {
    let c = clip_mesh(
        v,
        t,
        sites,
        &ClipOptions {
            threads: 0,
            meshes: true,
            winding: false,
        },
    )
    .unwrap();
    assert_eq!(c.meshes.len(), sites.len());
    for (cell, m) in c.cells.iter().zip(&c.meshes) {
        if cell.volume == 0.0 {
            continue;
        }
        if let Err(e) = m.check_closed() {
            for (k, tr) in m.triangles.iter().enumerate() {
                if tr.contains(&e[0]) || tr.contains(&e[1]) {
                    eprintln!("tri {k} {:?} support {:?}", tr, m.support[k]);
                }
            }
            eprintln!(
                "{:?} {:?}",
                m.vertices[e[0] as usize], m.vertices[e[1] as usize]
            );
            panic!(
                "cell {}: boundary not closed at edge {:?} (boundary {})",
                cell.site, e, cell.boundary
            );
        }
        let mv = m.volume();
        assert!(
            (mv - cell.volume).abs() < 1e-11 * cell.volume.max(1e-3),
            "cell {}: mesh volume {mv} vs moments {}",
            cell.site,
            cell.volume
        );
        // surface triangles iff boundary cell
        let on_s = m.support.contains(&voronoi_clip::ON_SURFACE);
        assert_eq!(
            on_s,
            cell.boundary && cell.surface_area > 0.0,
            "cell {}",
            cell.site
        );
    }
}

#[test]
fn triangulated_cells_are_closed_and_agree_with_moments() {
    let mut r = Rng(2024);
    let (v, t) = cube(DVec3::ZERO, DVec3::ONE);
    let sites: Vec<DVec3> = (0..300).map(|_| DVec3::new(r.f(), r.f(), r.f())).collect();
    check_meshes(&v, &t, &sites);
    let (v, t) = l_prism();
    let sites: Vec<DVec3> = (0..300)
        .map(|_| DVec3::new(r.f() * 2.4 - 0.2, r.f() * 2.4 - 0.2, r.f() * 1.2 - 0.1))
        .collect();
    check_meshes(&v, &t, &sites);
    let (v, t) = icosphere(2);
    let sites: Vec<DVec3> = (0..400)
        .map(|_| DVec3::new(r.f(), r.f(), r.f()) * 2.2 - DVec3::splat(1.1))
        .collect();
    check_meshes(&v, &t, &sites);
}

#[test]
fn result_does_not_depend_on_threads() {
    // enough sites for delaunay3's parallel insertion rounds (4096 points a thread)
    let (v, t) = icosphere(3);
    let mut r = Rng(8);
    let sites: Vec<DVec3> = (0..40_000)
        .map(|_| DVec3::new(r.f(), r.f(), r.f()) * 2.2 - DVec3::splat(1.1))
        .collect();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                clip_mesh(
                    &v,
                    &t,
                    &sites,
                    &ClipOptions {
                        threads,
                        meshes: false,
                        winding: false,
                    },
                )
                .unwrap()
            })
    };
    let (a, b) = (run(1), run(3));
    // bitwise (NaN G of empty cells included)
    let bits = |c: &voronoi_clip::Clipped| -> Vec<u64> {
        c.cells
            .iter()
            .flat_map(|c| {
                [
                    c.volume,
                    c.centroid.x,
                    c.centroid.y,
                    c.centroid.z,
                    c.g,
                    c.surface_area,
                ]
                .map(f64::to_bits)
            })
            .collect()
    };
    assert!(
        bits(&a) == bits(&b),
        "results differ between 1 and 3 threads"
    );
}

#[test]
fn many_interleaved_duplicates() {
    let (v, t) = icosphere(2);
    let mut r = Rng(77);
    let base: Vec<DVec3> = (0..300)
        .map(|_| DVec3::new(r.f(), r.f(), r.f()) * 2.0 - DVec3::ONE)
        .collect();
    // every site three times, the copies spread through the input
    let mut sites = base.clone();
    sites.extend(base.iter().rev());
    sites.extend(base.iter().step_by(2));
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    let vol0 = mesh_volume(&v, &t);
    assert!((total(&c) - vol0).abs() < 1e-12 * vol0);
    assert_eq!(c.stats.duplicate_sites, 300 + 150);
    for k in 300..sites.len() {
        assert_eq!(c.cells[k].volume, 0.0, "copy {k} must be empty");
    }
}

#[test]
fn thin_sliver_meshes() {
    // a box 1e-6 thick, and a nearly flat tetrahedron, with sites inside, around and far away
    let mut r = Rng(4242);
    for h in [1e-6, 1e-9] {
        let (v, t) = cube(DVec3::ZERO, DVec3::new(1.0, 1.0, h));
        let sites: Vec<DVec3> = (0..400)
            .map(|_| DVec3::new(r.f(), r.f(), (r.f() - 0.5) * 4.0 * h))
            .collect();
        let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
        assert!((total(&c) - h).abs() < 1e-10 * h, "h={h}: {}", total(&c));
    }
    let v = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.3, 0.3, 1e-7),
    ];
    let t = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
    let vol0 = mesh_volume(&v, &t);
    assert!(vol0 > 0.0);
    let sites: Vec<DVec3> = (0..200)
        .map(|_| DVec3::new(r.f(), r.f(), (r.f() - 0.5) * 1e-6))
        .collect();
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    assert!(
        (total(&c) - vol0).abs() < 1e-9 * vol0,
        "{} vs {vol0}",
        total(&c)
    );
}

#[test]
fn an_open_surface_is_an_error_not_a_panic() {
    let (v, mut t) = icosphere(2);
    t.truncate(t.len() - 3); // three triangles missing: a hole
    let mut r = Rng(3);
    let sites: Vec<DVec3> = (0..500)
        .map(|_| DVec3::new(r.f(), r.f(), r.f()) * 2.0 - DVec3::ONE)
        .collect();
    match clip_mesh(&v, &t, &sites, &ClipOptions::default()) {
        Err(voronoi_clip::ClipError::NotClosed { site }) => assert!((site as usize) < sites.len()),
        other => panic!("expected NotClosed, got {:?}", other.map(|c| c.stats)),
    }
}

/// Found by the fuzzer (`fuzz/crashes/clip/fail-51d573a5476ff31f`): three sites whose Voronoi
/// edge is parallel to a face of the octahedron, one site an ulp outside that face. The side
/// tests decide the crossing by the symbolic perturbation; no intersection point exists, and the
/// constructed one was infinite, making three cells NaN. Now: finite cells that sum to the
/// volume and close.
#[test]
fn voronoi_edge_parallel_to_a_face() {
    let m = TriMesh::octahedron(DVec3::splat(0.1), 1.0);
    // the crash file's vertices, bit for bit
    assert_eq!(m.vertices[0], DVec3::new(1.1, 0.1, 0.1));
    assert_eq!(m.vertices[1], DVec3::new(-0.9, 0.1, 0.1));
    let (v, t) = (&m.vertices, &m.triangles);
    let sites = [
        DVec3::new(0.1, 0.6000000000000001, 0.6000000000000001),
        DVec3::new(-0.9, 0.1, 0.1),
        DVec3::new(0.09999999999999991, 0.0999999999999999, 0.09999999999999987),
    ];
    let c = clip_mesh(
        v,
        t,
        &sites,
        &ClipOptions {
            threads: 1,
            meshes: true,
            winding: false,
        },
    )
    .unwrap();
    let vol: f64 = c.cells.iter().map(|c| c.volume).sum();
    assert!((vol - 4.0 / 3.0).abs() < 1e-12, "{vol}");
    for (cell, m) in c.cells.iter().zip(&c.meshes) {
        assert!(
            cell.volume.is_finite() && cell.centroid.is_finite(),
            "{cell:?}"
        );
        if cell.volume > 0.0 {
            assert!(m.check_closed().is_ok(), "cell {} not closed", cell.site);
        }
    }
}
