//! Seconds a simulation step of rigid CVT cells (issue 19's target: 5000 cells with contacts,
//! <= 35 ms a step): the CVT of a ball of radius 1 (built in), every cell held at its pose by
//! the recall force under gravity above a ground, the ball resting on it.
//!
//! `cargo run --release -p animate --example sim_speed -- [CELLS] [STEPS] [EVERY] [ITERATIONS]
//! [MARGIN%] [--heat]`: every `EVERY`-th cell released at the start (0: none), the released ones falling
//! onto the ground and onto each other; `ITERATIONS` solver substeps a step; `--heat` also
//! times the heat diffusion's spectral decomposition of the cell graph.

use animate::decompose::{decompose, DecomposeOptions};
use animate::simulate::{
    bodies, cell_scale, CellTarget, EngineTimes, Heat, SimOptions, Simulation, SOLVER_ITERATIONS,
};
use animate::Rigid;
use geometry::mesh::TriMesh;
use glam::{DQuat, DVec3};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let heat_too = std::env::args().any(|a| a == "--heat");
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter(|a| a != "--heat")
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let cells = args.first().copied().unwrap_or(5000);
    let steps = args.get(1).copied().unwrap_or(100);
    // every `release`-th cell released at the start (0: none)
    let release = args.get(2).copied().unwrap_or(0);

    let mesh = TriMesh::icosphere(4, 1.0);
    let opts = DecomposeOptions {
        cells,
        iterations: 10,
        meshes: true,
        ..DecomposeOptions::default()
    };
    let cvt = decompose(&mesh, &opts)?;
    let bodies: Vec<_> = bodies(&cvt.cells, &cvt.meshes, 1.0)
        .into_iter()
        .flatten()
        .collect();
    let targets: Vec<CellTarget> = bodies
        .iter()
        .map(|b| CellTarget {
            position: b.centroid,
            rotation: DQuat::IDENTITY,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            acceleration: DVec3::ZERO,
        })
        .collect();
    let dt = 1.0 / 120.0;
    let iterations = args.get(3).copied().unwrap_or(SOLVER_ITERATIONS);
    let sim_opts = SimOptions {
        ground: Some(-1.0),
        solver_iterations: iterations,
        // the collider rounding in percent of the cell size
        margin: args
            .get(4)
            .map_or(animate::simulate::MARGIN, |&p| p as f64 / 100.0),
        ..SimOptions::new(dt, DVec3::new(0.0, -9.81, 0.0), cell_scale(&bodies))
    };
    let start = vec![Rigid::IDENTITY; bodies.len()];
    let n = bodies.len();
    let mut sim = Simulation::new(bodies, &start, &targets, sim_opts)?;
    if release > 0 {
        for i in (0..n).step_by(release) {
            sim.release(i);
        }
    }
    sim.count_engine(true);
    let mut times = Vec::with_capacity(steps);
    let mut stages = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t0 = Instant::now();
        sim.step(&targets);
        times.push(t0.elapsed().as_secs_f64());
        stages.push(sim.engine_times());
    }
    println!("engine (medians): {}", EngineTimes::median(&stages));
    times.sort_by(f64::total_cmp);
    if heat_too {
        let clock = Instant::now();
        let mut hot = vec![0.0; cvt.cells.len()];
        hot[0] = 1.0;
        let heat = Heat::new(&cvt.adjacency, &hot, 1.0).ok_or("heat: eigensolver failed")?;
        let setup = clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let _ = heat.at(0.5);
        println!(
            "heat of {} cells: decomposition {setup:.2} s, temperatures {:.1} ms",
            cvt.cells.len(),
            clock.elapsed().as_secs_f64() * 1e3
        );
    }
    let median = times[times.len() / 2];
    println!(
        "{n} cells, every {release}-th released, {steps} steps: median {:.2} ms a step",
        median * 1e3
    );
    Ok(())
}
