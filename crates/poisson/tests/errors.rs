//! Bad inputs give their typed error, naming the offending sample.

use glam::DVec3;
use poisson::{PoissonError, PoissonParams, PoissonSurface};

fn cloud() -> (Vec<DVec3>, Vec<DVec3>) {
    let p: Vec<DVec3> = (0..20)
        .map(|i| DVec3::new(i as f64, (i * i % 7) as f64, (i % 3) as f64))
        .collect();
    let n = vec![DVec3::Z; 20];
    (p, n)
}

fn err(p: &[DVec3], n: &[DVec3], params: PoissonParams) -> PoissonError {
    PoissonSurface::new(p, n, &params).expect_err("must be refused")
}

#[test]
fn each_bad_input_names_its_problem_and_index() {
    let d = PoissonParams::default();
    assert_eq!(err(&[], &[], d), PoissonError::EmptyCloud);
    let (p, n) = cloud();
    assert_eq!(
        err(&p, &n[..19], d),
        PoissonError::LengthMismatch {
            points: 20,
            normals: 19
        }
    );
    for (i, bad) in [(3, f64::NAN), (11, f64::INFINITY), (19, f64::NEG_INFINITY)] {
        let (mut p, n) = cloud();
        p[i].y = bad;
        assert_eq!(err(&p, &n, d), PoissonError::NonFinitePoint { index: i });
        let (p, mut n) = cloud();
        n[i].z = bad;
        assert_eq!(err(&p, &n, d), PoissonError::NonFiniteNormal { index: i });
    }
    let (p, mut n) = cloud();
    n[7] = DVec3::ZERO;
    assert_eq!(err(&p, &n, d), PoissonError::ZeroNormal { index: 7 });
    let (p, n) = cloud();
    for depth in [0, poisson::MAX_DEPTH + 1, 99] {
        assert_eq!(
            err(&p, &n, PoissonParams { depth, ..d }),
            PoissonError::DepthOutOfRange { depth }
        );
    }
    let same = vec![DVec3::new(1.0, 2.0, 3.0); 5];
    assert_eq!(
        err(&same, &[DVec3::X; 5], d),
        PoissonError::AllPointsCoincident
    );
    assert!(matches!(
        err(&p, &n, PoissonParams { scale: 0.9, ..d }),
        PoissonError::InvalidParameter { name: "scale", .. }
    ));
    assert!(matches!(
        err(
            &p,
            &n,
            PoissonParams {
                samples_per_node: 0.0,
                ..d
            }
        ),
        PoissonError::InvalidParameter {
            name: "samples_per_node",
            ..
        }
    ));
    assert!(matches!(
        err(
            &p,
            &n,
            PoissonParams {
                point_weight: -1.0,
                ..d
            }
        ),
        PoissonError::InvalidParameter {
            name: "point_weight",
            ..
        }
    ));
    assert!(matches!(
        err(&p, &n, PoissonParams { iterations: 0, ..d }),
        PoissonError::InvalidParameter {
            name: "iterations",
            ..
        }
    ));
    // The messages say it too.
    assert_eq!(
        PoissonError::ZeroNormal { index: 7 }.to_string(),
        "normal 7 has zero length"
    );
    assert!(PoissonError::NonFinitePoint { index: 3 }
        .to_string()
        .contains('3'));
}

#[test]
fn a_good_cloud_of_few_points_is_accepted() {
    let (p, n) = cloud();
    let s = PoissonSurface::new(
        &p,
        &n,
        &PoissonParams {
            depth: 4,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(s.iso_value().is_finite());
}

/// Degenerate but valid inputs reconstruct without panicking: every depth, a flat cloud, two
/// points, one repeated point with another, unnormalised normals.
#[test]
fn degenerate_valid_inputs_do_not_panic() {
    let (p, n) = cloud();
    for depth in 1..=poisson::MAX_DEPTH {
        let s = PoissonSurface::new(
            &p,
            &n,
            &PoissonParams {
                depth,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(s.iso_value().is_finite(), "depth {depth}");
        assert!(s.finest_depth() <= depth);
    }
    let flat: Vec<DVec3> = (0..100)
        .map(|i| DVec3::new((i % 10) as f64, (i / 10) as f64, 0.0))
        .collect();
    let s =
        PoissonSurface::new(&flat, &vec![DVec3::Z * 3.0; 100], &PoissonParams::default()).unwrap();
    assert!(s.iso_value().is_finite());
    use geometry::Implicit;
    assert!(s.value(DVec3::new(4.5, 4.5, 0.3)).is_finite());
    let two = [DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0)];
    let s = PoissonSurface::new(&two, &[DVec3::X, -DVec3::X], &PoissonParams::default()).unwrap();
    assert!(s.iso_value().is_finite());
    let rep = [DVec3::ONE, DVec3::ONE, DVec3::ONE, DVec3::ZERO];
    let s = PoissonSurface::new(&rep, &[DVec3::Y; 4], &PoissonParams::default()).unwrap();
    assert!(s.value(DVec3::splat(0.5)).is_finite());
}
