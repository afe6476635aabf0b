//! The rigid-cell simulation (thesis 6.2.6) in small scenes whose answer is known.

use animate::simulate::{CellBody, CellTarget, RecallGains, SimError, SimOptions, Simulation};
use animate::Rigid;
use glam::{DMat3, DQuat, DVec3};

/// A cube cell of side `a`, density 1, corner at the origin.
fn cube(a: f64) -> CellBody {
    CellBody {
        mass: a * a * a,
        centroid: DVec3::splat(a / 2.0),
        inertia: DMat3::from_diagonal(DVec3::splat(a.powi(5) / 6.0)),
        hull: (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64) * a)
            .collect(),
    }
}

fn still(p: DVec3) -> CellTarget {
    CellTarget {
        position: p,
        rotation: DQuat::IDENTITY,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
        acceleration: DVec3::ZERO,
    }
}

fn options(dt: f64, gravity: DVec3, ground: Option<f64>) -> SimOptions {
    SimOptions {
        ground,
        ..SimOptions::new(dt, gravity, 1.0)
    }
}

#[test]
fn a_released_cell_falls_and_rests_on_the_ground() {
    let dt = 1.0 / 240.0;
    let start = Rigid::new(DQuat::IDENTITY, DVec3::new(0.0, 3.0, 0.0));
    let targets = [still(start.apply(DVec3::splat(0.5)))];
    let opts = options(dt, DVec3::new(0.0, -9.81, 0.0), Some(0.0));
    let mut sim = Simulation::new(vec![cube(1.0)], &[start], &targets, opts).unwrap();
    sim.release(0);
    for _ in 0..480 {
        sim.step(&targets);
    }
    let (c, v) = sim.motion(0);
    // the cube's centre rests half a side above the ground (within the contact's slop)
    assert!((c.y - 0.5).abs() < 0.02, "centre at {c:?}");
    assert!(v.length() < 1e-2, "still moving at {v:?}");
    assert_eq!(sim.recall_force(0), 0.0);
}

#[test]
fn a_held_cell_follows_its_moving_target_against_gravity() {
    let dt = 1.0 / 240.0;
    let speed = DVec3::new(2.0, 0.0, 0.0);
    let turn = DVec3::new(0.0, 0.0, 1.5);
    let c0 = DVec3::splat(0.5);
    let target_at = |t: f64| CellTarget {
        position: c0 + speed * t,
        rotation: DQuat::from_scaled_axis(turn * t),
        velocity: speed,
        angular_velocity: turn,
        acceleration: DVec3::ZERO,
    };
    let opts = options(dt, DVec3::new(0.0, -9.81, 0.0), None);
    let mut sim =
        Simulation::new(vec![cube(1.0)], &[Rigid::IDENTITY], &[target_at(0.0)], opts).unwrap();
    let mut worst: f64 = 0.0;
    for step in 0..480 {
        let t = step as f64 * dt;
        sim.step(&[target_at(t)]);
        if step > 240 {
            let want = target_at(t + dt);
            let (c, _) = sim.motion(0);
            worst = worst.max((c - want.position).length());
            let angle = sim.pose(0).rot.angle_between(want.rotation);
            assert!(angle < 0.05, "rotation off by {angle} rad at step {step}");
        }
    }
    // the weight is compensated: far less than a spring's sag g / omega^2 = 9.81 / 60^2 m
    let sag = 9.81 / RecallGains::for_step(dt).omega.powi(2);
    println!("worst {worst} sag {sag}");
    assert!(worst < 0.1 * sag, "off by {worst} (sag {sag})");
    assert!(sim.recall_force(0) > 0.0);
}

#[test]
fn bad_parameters_are_named() {
    let bad_dt = options(0.0, DVec3::ZERO, None);
    let e = Simulation::new(vec![], &[], &[], bad_dt).err().unwrap();
    assert!(e.to_string().contains("--dt"), "{e}");
    let mut stiff = options(0.01, DVec3::ZERO, None);
    stiff.gains.omega = 500.0;
    let e = Simulation::new(vec![], &[], &[], stiff).err().unwrap();
    assert!(e.to_string().contains("unstable"), "{e}");
    let mut flat = cube(1.0);
    for v in &mut flat.hull {
        v.z = 0.0;
    }
    let opts = options(0.01, DVec3::ZERO, None);
    let e = Simulation::new(vec![flat], &[Rigid::IDENTITY], &[still(DVec3::ZERO)], opts)
        .err()
        .unwrap();
    assert_eq!(e, SimError::Hull { cell: 0 });
}

/// A 2×2×2 block of unit cubes resting 0.5 above the ground, held still.
fn block() -> (Vec<CellBody>, Vec<f64>) {
    let mut bodies = Vec::new();
    let mut depth = Vec::new();
    for i in 0..8 {
        let corner = DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64 + 0.5, (i >> 2) as f64);
        let mut b = cube(1.0);
        b.centroid += corner;
        for v in &mut b.hull {
            *v += corner;
        }
        bodies.push(b);
        // the top layer first
        depth.push(1.0 - ((i >> 1) & 1) as f64);
    }
    (bodies, depth)
}

#[test]
fn erosion_drops_the_block_layer_by_layer_and_hold_keeps_it() {
    use animate::simulate::{run, Acquired, Effect, Erosion, Scene};
    let acquired = Acquired::new(0.0, 1.0, vec![vec![Rigid::IDENTITY]; 2]).unwrap();
    let dt = 1.0 / 240.0;
    let opts = options(dt, DVec3::new(0.0, -9.81, 0.0), Some(0.0));
    let (bodies, depth) = block();
    let scene = |bodies: Vec<CellBody>| Scene {
        patch: vec![0; bodies.len()],
        bodies,
        acquired: &acquired,
    };
    let held = run(scene(bodies.clone()), opts, Effect::Hold, 1.0, 30.0).unwrap();
    assert_eq!(held.poses.len(), 31);
    assert!(held.released_at.iter().all(Option::is_none));
    let last = held.poses.last().unwrap();
    for (b, p) in bodies.iter().zip(last) {
        assert!((p.apply(b.centroid) - b.centroid).length() < 0.01);
    }
    let erosion = Effect::Erosion(Erosion::new(&depth, 0.1, 0.5));
    let rec = run(scene(bodies.clone()), opts, erosion, 2.0, 30.0).unwrap();
    for (i, r) in rec.released_at.iter().enumerate() {
        let want = 0.1 + 0.5 * depth[i];
        assert!(
            (r.unwrap() - want).abs() <= dt + 1e-12,
            "cell {i}: {r:?}, {want}"
        );
    }
    // all fell: the bottom layer onto the ground, the top layer onto it
    let last = rec.poses.last().unwrap();
    for (i, (b, p)) in bodies.iter().zip(last).enumerate() {
        let y = p.apply(b.centroid).y;
        let want = if (i >> 1) & 1 == 0 { 0.5 } else { 1.5 };
        assert!(
            (y - want).abs() < 0.05,
            "cell {i} at height {y}, want {want}"
        );
    }
}

#[test]
fn a_pendulum_breaks_the_cells_it_hits_and_spares_the_others() {
    use animate::simulate::{run, Acquired, Effect, Pendulum, Scene};
    // a row of 6 cubes along x, 0.5 apart, held; a ball swings along z through the first two
    // (touching cubes would pass the rupture on: a released cube pushes its held neighbour)
    let mut bodies = Vec::new();
    for i in 0..6 {
        let corner = DVec3::new(1.5 * i as f64, 0.5, 0.0);
        let mut b = cube(1.0);
        b.centroid += corner;
        for v in &mut b.hull {
            *v += corner;
        }
        bodies.push(b);
    }
    let acquired = Acquired::new(0.0, 1.0, vec![vec![Rigid::IDENTITY]; 2]).unwrap();
    let pendulum = Pendulum {
        pivot: DVec3::new(1.0, 6.0, 0.5),
        length: 5.0,
        radius: 0.6,
        swing: DVec3::Z,
        amplitude: 1.0,
        period: 2.0,
    };
    let dt = 1.0 / 240.0;
    let opts = options(dt, DVec3::new(0.0, -9.81, 0.0), Some(0.0));
    let scene = Scene {
        patch: vec![0; 6],
        bodies,
        acquired: &acquired,
    };
    let effect = Effect::Rupture {
        threshold: 3.0,
        pendulum,
    };
    let rec = run(scene, opts, effect, 1.0, 30.0).unwrap();
    let broken: Vec<usize> = (0..6).filter(|&i| rec.released_at[i].is_some()).collect();
    assert!(!broken.is_empty(), "nothing ruptured");
    assert!(
        broken.iter().all(|&i| i <= 2),
        "broken far from the ball: {broken:?}"
    );
    // the hit happens when the ball comes down, about a quarter period in
    let first = broken
        .iter()
        .filter_map(|&i| rec.released_at[i])
        .fold(f64::INFINITY, f64::min);
    assert!(first > 0.3 && first < 0.7, "first rupture at {first} s");
}
