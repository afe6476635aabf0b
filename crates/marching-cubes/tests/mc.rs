//! Topology, volume and tessellation tests.

use glam::DVec3;
use marching_cubes::{marching_cubes, sdf, tessellate, Grid, McError};
use regularity::rng::SplitMix64;

fn grid_of(v: &[f64], n: usize) -> Grid<'_> {
    Grid::new(v, [n, n, n])
}

#[test]
fn sphere_and_torus_closed_with_right_euler_and_converging_volume() {
    for (shape, chi, exact) in [
        ("sphere", 2, 4.0 / 3.0 * std::f64::consts::PI),
        ("torus", 0, 2.0 * std::f64::consts::PI.powi(2) * 1.0 * 0.16),
    ] {
        let mut errs = vec![];
        for n in [20, 40, 80, 160] {
            let (v, o, h) = sdf::chapter5_grid(shape, n);
            let g = Grid::new(&v, [n, n, n]).with_frame(o, h);
            let m = marching_cubes(&g, 0.0).unwrap();
            let t = m.topology();
            assert!(t.is_closed_oriented_manifold(), "{shape} {n}: {t:?}");
            assert_eq!(t.euler_characteristic(), chi, "{shape} {n}");
            assert_eq!(t.vertices, m.vertices.len(), "unused vertices");
            let vol = m.volume();
            assert!(vol > 0.0);
            let err = (vol - exact).abs() / exact;
            println!(
                "{shape} n={n}: tris {} volume {vol:.6} exact {exact:.6} rel err {err:.2e}",
                m.triangles.len()
            );
            errs.push(err);
        }
        for w in errs.windows(2) {
            assert!(w[1] < w[0] * 0.6, "{shape}: {errs:?}");
        }
        assert!(errs[3] < 2e-3, "{shape}: {errs:?}");
    }
}

/// All 256 sign patterns of one cube, with random magnitudes (many draws, to hit both
/// answers of every face and interior test): no edge in more than 2 triangles, consistent
/// orientation; the open surface's border lies on the cube's boundary.
#[test]
fn all_256_configurations_single_cube() {
    let mut rng = SplitMix64::new(7);
    for index in 0..256usize {
        for draw in 0..200 {
            let mut v = [0.0f64; 8];
            // node order x fastest: (0,0,0) (1,0,0) (0,1,0) (1,1,0) (0,0,1) ...
            for node in 0..8 {
                // skimage corner numbering of this node
                let (x, y, z) = (node & 1, (node >> 1) & 1, node >> 2);
                let corner = [[0, 3], [1, 2]][x][y] + 4 * z;
                let mag = if draw == 0 { 1.0 } else { rng.range(0.01, 1.0) };
                v[node] = if index >> corner & 1 == 1 { mag } else { -mag };
            }
            let m = marching_cubes(&Grid::new(&v, [2, 2, 2]), 0.0).unwrap();
            let t = m.topology();
            assert_eq!(t.nonmanifold_edges, 0, "index {index} draw {draw}");
            assert_eq!(t.misoriented_edges, 0, "index {index} draw {draw}");
            assert_eq!(m.triangles.is_empty(), index == 0 || index == 255);
            // border edges lie on cube faces
            for p in &m.vertices {
                assert!(p.min_element() >= 0.0 && p.max_element() <= 1.0);
            }
        }
    }
}

fn random_closed_grid(rng: &mut SplitMix64, n: usize, quantised: bool) -> Vec<f64> {
    let mut v = vec![0.0; n * n * n];
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let border = x == 0 || y == 0 || z == 0 || x == n - 1 || y == n - 1 || z == n - 1;
                v[x + n * (y + n * z)] = if border {
                    1.0
                } else if quantised {
                    [-3.0, -1.0, 1.0, 3.0][rng.below(4)]
                } else {
                    rng.range(-1.0, 1.0)
                };
            }
        }
    }
    v
}

/// Random grids whose border is outside: the surface is closed, so neighbouring cubes agree
/// (with quantised values, where face tests tie, only without border or misoriented edges);
/// and the tessellation's cells sum to
/// the enclosed volume.
#[test]
fn random_grids_closed_and_tessellation_volume() {
    let mut rng = SplitMix64::new(11);
    for trial in 0..300 {
        let n = 8;
        let v = random_closed_grid(&mut rng, n, trial % 3 == 2);
        let g = grid_of(&v, n);
        let m = marching_cubes(&g, 0.0).unwrap();
        let t = m.topology();
        if trial % 3 == 2 {
            // exact ties (saddles exactly at the iso level) can pinch two sheets along an
            // edge; scikit-image gives the same triangles (see tests/skimage_compare.rs)
            assert_eq!(
                (t.boundary_edges, t.misoriented_edges),
                (0, 0),
                "trial {trial}: {t:?}"
            );
        } else {
            assert!(t.is_closed_oriented_manifold(), "trial {trial}: {t:?}");
        }
        let tess = tessellate(&g, 0.0).unwrap();
        assert_eq!(tess.failed, 0, "trial {trial}");
        let mv = regularity::mesh_moments(&m.vertices, &m.triangles, DVec3::ZERO).volume;
        let tv = tess.volume();
        assert!(
            (mv - tv).abs() < 1e-10 * mv.abs().max(1.0),
            "trial {trial}: {mv} vs {tv}"
        );
        for c in &tess.boundary {
            assert!(c.volume() >= -1e-12 && c.volume() <= 1.0 + 1e-12, "{c:?}");
        }
    }
}

#[test]
fn tessellation_of_sphere_and_inner_g() {
    let n = 40;
    let (v, o, h) = sdf::chapter5_grid("sphere", n);
    let g = Grid::new(&v, [n, n, n]).with_frame(o, h);
    let m = marching_cubes(&g, 0.0).unwrap();
    let t = tessellate(&g, 0.0).unwrap();
    assert_eq!(t.failed, 0);
    let mv = m.volume();
    assert!(
        (t.volume() - mv).abs() < 1e-12 * mv,
        "{} vs {mv}",
        t.volume()
    );
    assert!((t.inner_g() - 1.0 / 12.0).abs() < 1e-14);
    let gs = t.g_values();
    assert_eq!(
        gs.len(),
        t.inner.len() + t.boundary.iter().filter(|c| c.volume() > 0.0).count()
    );
    for c in &t.boundary {
        let cc = c.centroid();
        assert!(
            (cc - c.corner).min_element() >= -1e-12 && (cc - c.corner - h).max_element() <= 1e-12
        );
    }
    println!(
        "inner {} boundary {} mean G {}",
        t.inner.len(),
        t.boundary.len(),
        gs.iter().sum::<f64>() / gs.len() as f64
    );
}

/// A linear field crossing the grid boundary: the cells are exact (volume of the slab).
#[test]
fn tessellation_exact_for_a_plane_touching_the_border() {
    let n = 7;
    let mut v = vec![0.0; n * n * n];
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                v[x + n * (y + n * z)] = 0.3 * x as f64 + 0.2 * y as f64 + 0.1 * z as f64 - 1.7;
            }
        }
    }
    let g = grid_of(&v, n);
    let t = tessellate(&g, 0.0).unwrap();
    assert_eq!(t.failed, 0);
    // exact volume of {0.3x + 0.2y + 0.1z <= 1.7} in [0,6]^3 by fine sampling of a 2D integral:
    // integrate over (y,z) the x-extent clamp((1.7 - 0.2y - 0.1z)/0.3, 0, 6)
    let k = 4000;
    let mut exact = 0.0;
    for j in 0..k {
        for i in 0..k {
            let y = 6.0 * (j as f64 + 0.5) / k as f64;
            let z = 6.0 * (i as f64 + 0.5) / k as f64;
            exact += ((1.7 - 0.2 * y - 0.1 * z) / 0.3).clamp(0.0, 6.0);
        }
    }
    exact *= 36.0 / (k * k) as f64;
    assert!(
        (t.volume() - exact).abs() < 1e-5,
        "{} vs {exact}",
        t.volume()
    );
}

#[test]
fn errors_not_panics() {
    let v = vec![0.0; 8];
    assert_eq!(
        marching_cubes(&Grid::new(&v[..4], [1, 2, 2]), 0.0).unwrap_err(),
        McError::DimsTooSmall { dims: [1, 2, 2] }
    );
    assert!(matches!(
        marching_cubes(&Grid::new(&v[..7], [2, 2, 2]), 0.0),
        Err(McError::LenMismatch { .. })
    ));
    let mut w = v.clone();
    w[5] = f64::NAN;
    assert_eq!(
        marching_cubes(&Grid::new(&w, [2, 2, 2]), 0.0).unwrap_err(),
        McError::NonFinite { index: 5 }
    );
    assert!(tessellate(&Grid::new(&w, [2, 2, 2]), 0.0).is_err());
    assert_eq!(
        marching_cubes(&Grid::new(&v, [2, 2, 2]), f64::NAN).unwrap_err(),
        McError::BadParameter
    );
    assert!(marching_cubes(&Grid::new(&[], [0, 0, 0]), 0.0).is_err());
    // all values on the iso level: everything inside, no surface
    let m = marching_cubes(&Grid::new(&v, [2, 2, 2]), 0.0).unwrap();
    assert!(m.triangles.is_empty());
}

/// A plane through the middle of one cube: the cell is the half box, exactly.
#[test]
fn half_cube_cell_moments() {
    let h = DVec3::new(1.0, 2.0, 3.0);
    let v: Vec<f64> = (0..8)
        .map(|i| if i & 1 == 1 { 0.5 } else { -0.5 })
        .collect();
    let g = Grid::new(&v, [2, 2, 2]).with_frame(DVec3::new(1.0, -1.0, 2.0), h);
    let t = tessellate(&g, 0.0).unwrap();
    assert_eq!((t.inner.len(), t.boundary.len(), t.failed), (0, 1, 0));
    let c = t.boundary[0];
    let b = DVec3::new(0.5, 2.0, 3.0);
    let vol = b.x * b.y * b.z;
    assert!((c.volume() - vol).abs() < 1e-14);
    assert!((c.centroid() - (DVec3::new(1.0, -1.0, 2.0) + b / 2.0)).length() < 1e-14);
    let g_exact = vol * b.length_squared() / 12.0 / (3.0 * vol.powf(5.0 / 3.0));
    assert!((c.g() - g_exact).abs() < 1e-14, "{} vs {g_exact}", c.g());
}
