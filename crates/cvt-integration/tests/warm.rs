//! The warm-started tessellation (`voronoi_clip::WarmStart`, issue 20) inside an optimisation:
//! the same L-BFGS run on a warm and on a cold `MeshDomain` must give bitwise-equal energies
//! and cells at every iterate, while the warm one keeps or repairs the triangulation.

use cvt_opt::{lbfgs, Domain, GradStop, Stop, Tessellated};
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::MeshDomain;

fn trajectory(d: &Tessellated<MeshDomain>, x0: &[f64]) -> (Vec<u64>, Vec<u64>) {
    let mut energies = vec![];
    let stop = Stop {
        max_iters: 40,
        grad: GradStop::Off,
        rel_error: None,
    };
    let out = lbfgs(d, x0, stop, |p| {
        energies.push(p.energy.to_bits());
        true
    })
    .unwrap();
    let cells = out
        .eval
        .cells
        .iter()
        .flat_map(|c| {
            [
                c.mass,
                c.centroid[0],
                c.centroid[1],
                c.centroid[2],
                c.polar,
                c.g,
            ]
        })
        .map(f64::to_bits)
        .collect();
    (energies, cells)
}

#[test]
fn warm_and_cold_runs_are_bitwise_equal() {
    let cube = TriMesh::cube(glam::DVec3::ZERO, glam::DVec3::ONE);
    let warm = Tessellated::new(MeshDomain::new(cube.clone(), 2));
    let cold = Tessellated::new(MeshDomain::new(cube, 2).cold());
    let x0 = warm.sample(500, 3);
    let (ew, cw) = trajectory(&warm, &x0);
    let (ec, cc) = trajectory(&cold, &x0);
    assert_eq!(ew, ec, "energies differ");
    assert_eq!(cw, cc, "final cells differ");
    let w = warm.lock();
    let s = w.warm_start().expect("warm");
    assert!(
        s.kept + s.repaired > 0,
        "the warm start was never used: {s:?}"
    );
}
