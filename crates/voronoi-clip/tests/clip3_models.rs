//! Conservation on the real meshes of `../shared/models` (skipped with a note when absent) and on
//! the generated shapes: with 1k, 10k and 100k sites sampled inside, the cell volumes sum to
//! the mesh volume within 1e-9 relative, and (1k sites) every cell boundary is closed,
//! outward-oriented, and has the volume of the cell's moments.
use std::path::{Path, PathBuf};
use std::time::Instant;
use voronoi_clip::mesh::{load_validated_with, sample_inside, Checks, TriMesh};
use voronoi_clip::{clip, ClipOptions};

fn models() -> Option<Vec<PathBuf>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models");
    if !dir.is_dir() {
        let why = format!("{} not found, real-mesh cases skipped", dir.display());
        test_skip::skip_or_fail("shared", &why);
        return None;
    }
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .chain(std::fs::read_dir(dir.join("psb")).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        // the original scan with holes is not a closed mesh (validation rejects it)
        .filter(|p| p.file_name().unwrap() != "stanford-bunny.obj")
        .collect();
    v.sort();
    Some(v)
}

/// The checks of the real meshes: all but the self-intersection test (`dragon.obj` and
/// `horse.obj` fold through themselves in a few places and are refused by `load_validated`;
/// the clip's volume conservation is still tested on them).
const CHECKS: Checks = Checks {
    self_intersections: false,
};

fn check(name: &str, mesh: &TriMesh, counts: &[usize]) {
    let vol0 = mesh.volume();
    for &n in counts {
        let sites = sample_inside(mesh, n, 7);
        let t0 = Instant::now();
        let c = clip(
            mesh,
            &sites,
            &ClipOptions {
                threads: 0,
                meshes: n <= 1000,
                winding: false,
            },
        )
        .unwrap_or_else(|e| panic!("{name}, {n} sites: {e}"));
        let dt = t0.elapsed().as_secs_f64();
        let vol: f64 = c.cells.iter().map(|c| c.volume).sum();
        let rel = (vol - vol0).abs() / vol0;
        println!(
            "{name}: {} triangles, {n} sites, {} boundary cells, {:.3} s, volume error {rel:.1e}",
            mesh.triangles.len(),
            c.stats.boundary_cells,
            dt
        );
        assert!(
            rel < 1e-9,
            "{name}, {n} sites: relative volume error {rel:e}"
        );
        for (cell, m) in c.cells.iter().zip(&c.meshes) {
            assert!(
                cell.volume > 0.0,
                "{name}: empty cell {} (site inside)",
                cell.site
            );
            if let Err(e) = m.check_closed() {
                panic!("{name}, cell {}: boundary not closed at {e:?}", cell.site);
            }
            let mv = m.volume();
            assert!(
                (mv - cell.volume).abs() <= 1e-9 * cell.volume,
                "{name}, cell {}: mesh volume {mv} vs {}",
                cell.site,
                cell.volume
            );
        }
    }
}

#[test]
fn generated_shapes_conserve_volume() {
    check(
        "cube",
        &TriMesh::cube(glam::DVec3::ZERO, glam::DVec3::ONE),
        &[1000, 10_000],
    );
    check("icosphere", &TriMesh::icosphere(4, 1.0), &[1000, 10_000]);
    check("torus", &TriMesh::torus(1.0, 0.4, 48, 24), &[1000, 10_000]);
    check("l-shape", &TriMesh::l_shape(), &[1000, 10_000]);
}

#[test]
fn real_meshes_conserve_volume() {
    let Some(paths) = models() else { return };
    // 100k sites on every mesh would dominate the suite: 1k and 10k on all, 100k on a few
    let big = [
        "ball.obj",
        "homer.obj",
        "armadillo-173k-loop.obj",
        "horse.obj",
    ];
    for p in paths {
        let (mesh, report) = load_validated_with(&p, CHECKS).unwrap_or_else(|e| panic!("{e}"));
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name == "horse.obj" {
            assert!(report.flipped, "horse is inward and must be flipped");
        }
        let counts: &[usize] = if big.contains(&name.as_str()) {
            &[1000, 10_000, 100_000]
        } else {
            &[1000, 10_000]
        };
        check(&name, &mesh, counts);
    }
}

/// Every real mesh with 100k sites (slow in the test profile: run with
/// `cargo test --release -p voronoi-clip --test clip3_models -- --ignored --nocapture`).
#[test]
#[ignore]
fn real_meshes_conserve_volume_100k() {
    let Some(paths) = models() else { return };
    for p in paths {
        let (mesh, _) = load_validated_with(&p, CHECKS).unwrap_or_else(|e| panic!("{e}"));
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        check(&name, &mesh, &[100_000]);
    }
}
