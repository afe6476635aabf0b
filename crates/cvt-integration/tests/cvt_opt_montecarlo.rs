//! The global Monte-Carlo minimisation of Lu et al. 2012 (thesis 2.4.4, 4.2.3): monotone
//! acceptance, a real improvement on a small square, determinism, typed errors.

use cvt_opt::{evaluate, lbfgs, monte_carlo, CvtError, Domain, MonteCarlo, Stop, Tessellated};
use voronoi_clip::clip2::Polygon;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{MeshDomain, PolygonDomain};

fn square() -> Tessellated<PolygonDomain> {
    Tessellated::new(PolygonDomain::new(Polygon::try_square(1.0).unwrap()))
}

fn opts(perturbations: usize, seed: u64) -> MonteCarlo {
    MonteCarlo {
        perturbations,
        seed,
        ..MonteCarlo::default()
    }
}

/// The kept energy never rises, starts at the first local minimum's, and the returned sites
/// have the returned energy.
fn check_monotone(d: &dyn Domain, x: &[f64], o: &cvt_opt::MonteCarloOutcome, k: usize) {
    let first = lbfgs(d, x, Stop::default(), |_| true).unwrap();
    assert_eq!(o.first_energy, first.eval.energy);
    assert_eq!(o.rounds, k);
    assert_eq!(o.trial_energies.len(), k);
    assert_eq!(o.best_energies.len(), k);
    let mut prev = o.first_energy;
    for (t, b) in o.trial_energies.iter().zip(&o.best_energies) {
        assert!(*b <= prev, "{b} > {prev}");
        // kept: the round's minimum; rejected: the previous one
        assert!(*b == prev || *b == *t, "{b} is neither {prev} nor {t}");
        prev = *b;
    }
    assert!(o.eval.energy <= o.first_energy);
    assert_eq!(o.eval.energy, prev);
    assert_eq!(evaluate(d, &o.sites).unwrap().energy, o.eval.energy);
    let kept = o
        .best_energies
        .iter()
        .scan(o.first_energy, |p, &b| {
            let changed = b < *p;
            *p = b;
            Some(changed)
        })
        .filter(|&c| c)
        .count();
    assert_eq!(kept, o.accepted);
}

#[test]
fn monte_carlo_lowers_the_energy_on_the_square() {
    let d = square();
    let k = 20;
    for seed in 0..4 {
        let x = d.sample(50, seed + 10);
        let o = monte_carlo(&d, &x, opts(k, seed), |_| true).unwrap();
        check_monotone(&d, &x, &o, k);
        let gain = (o.first_energy - o.eval.energy) / o.first_energy;
        eprintln!(
            "seed {seed}: first {:.8e} final {:.8e} (-{gain:.3e}), {} of {k} kept, {} clips",
            o.first_energy, o.eval.energy, o.accepted, o.evals
        );
        assert!(o.accepted >= 1);
        assert!(gain > 1e-6, "seed {seed}: {gain:e}");
        // the result is a CVT too: a local minimum to the local (default, dimensionless) rule
        let g = cvt_opt::grad_scaled(&d, 50, evaluate(&d, &o.sites).unwrap().grad_norm());
        assert!(g < cvt_opt::SCALED_TOL, "{g:e}");
    }
}

#[test]
fn monte_carlo_never_raises_the_energy_in_3d() {
    let d = Tessellated::new(MeshDomain::new(
        TriMesh::cube(glam::DVec3::ZERO, glam::DVec3::ONE),
        1,
    ));
    let x = d.sample(40, 4);
    let o = monte_carlo(&d, &x, opts(4, 1), |_| true).unwrap();
    check_monotone(&d, &x, &o, 4);
}

#[test]
fn monte_carlo_is_deterministic() {
    let d = square();
    let x = d.sample(30, 2);
    let a = monte_carlo(&d, &x, opts(6, 5), |_| true).unwrap();
    let b = monte_carlo(&d, &x, opts(6, 5), |_| true).unwrap();
    assert_eq!(a.sites, b.sites);
    assert_eq!(a.trial_energies, b.trial_energies);
    assert_eq!(a.accepted, b.accepted);
    let c = monte_carlo(&d, &x, opts(6, 6), |_| true).unwrap();
    assert_ne!(a.trial_energies, c.trial_energies);
}

#[test]
fn the_callback_sees_each_round_and_can_stop() {
    let d = square();
    let x = d.sample(30, 3);
    let mut seen = Vec::new();
    let o = monte_carlo(&d, &x, opts(10, 1), |s| {
        seen.push((s.round, s.trial_energy, s.best_energy, s.accepted_total));
        s.round < 3
    })
    .unwrap();
    assert_eq!(o.rounds, 3);
    assert_eq!(seen.len(), 3);
    for (i, &(round, trial, best, acc)) in seen.iter().enumerate() {
        assert_eq!(round, i + 1);
        assert_eq!(trial, o.trial_energies[i]);
        assert_eq!(best, o.best_energies[i]);
        assert!(acc <= round);
    }
    assert_eq!(seen[2].3, o.accepted);
}

#[test]
fn bad_parameters_are_typed_errors() {
    let d = square();
    let x = d.sample(10, 1);
    for amplitude in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let o = MonteCarlo {
            amplitude,
            ..MonteCarlo::default()
        };
        assert!(matches!(
            monte_carlo(&d, &x, o, |_| true),
            Err(CvtError::BadParameter {
                name: "amplitude",
                ..
            })
        ));
    }
    assert!(matches!(
        monte_carlo(&d, &[0.1, 0.2, 0.3], MonteCarlo::default(), |_| true),
        Err(CvtError::BadSites { .. })
    ));
    assert!(matches!(
        monte_carlo(&d, &[], MonteCarlo::default(), |_| true),
        Err(CvtError::BadSites { .. })
    ));
}
