//! The tracking solver (thesis 6.2.5): rigid motions recovered exactly, an articulated toy's
//! joint angle, determinism, bad input.

use animate::track::synthetic::{bend, ellipsoid_samples, moved, nearest_centre_template};
use animate::track::{Kind, Observation, Sample, Template, TrackError, TrackOptions, Tracker};
use animate::Rigid;
use glam::{DQuat, DVec3};

const AXES: DVec3 = DVec3::new(3.0, 2.0, 1.2);

/// Cell size of `n` cells in the ellipsoid.
fn cell_size(n: usize) -> f64 {
    let v = 4.0 / 3.0 * std::f64::consts::PI * AXES.x * AXES.y * AXES.z;
    (v / n as f64).cbrt()
}

fn ellipsoid_template(n: usize, patches: usize) -> Template {
    let h = cell_size(n);
    nearest_centre_template(ellipsoid_samples(AXES, n, n, 7), patches, h, 11)
}

fn observe(t: &Template, motion: &Rigid) -> Observation {
    Observation {
        samples: t.samples.iter().map(|s| moved(s, motion)).collect(),
    }
}

/// Rotation angle between two rotations.
fn angle_between(a: DQuat, b: DQuat) -> f64 {
    (a.conjugate() * b)
        .normalize()
        .to_axis_angle()
        .1
        .min(std::f64::consts::TAU)
}

fn assert_all_equal(pose: &[Rigid], truth: &Rigid, tol: f64) {
    for (k, t) in pose.iter().enumerate() {
        let da = angle_between(t.rot, truth.rot);
        let da = da.min(std::f64::consts::TAU - da);
        let dt = (t.trans - truth.trans).length();
        assert!(
            da < tol && dt < tol,
            "patch {k}: rotation off by {da:e}, translation by {dt:e}"
        );
    }
}

fn motion(deg: f64, h: f64, scale: f64) -> Rigid {
    let axis = DVec3::new(1.0, 2.0, 0.5).normalize();
    Rigid::new(
        DQuat::from_axis_angle(axis, deg.to_radians()),
        DVec3::new(2.0, -1.5, 1.0) * h * scale,
    )
}

fn tight(h: f64) -> TrackOptions {
    TrackOptions {
        tolerance: 1e-13 * h,
        max_iterations: 100,
        ..TrackOptions::for_cell_size(h)
    }
}

#[test]
fn rigid_motion_is_recovered() {
    let n = 800;
    let h = cell_size(n);
    let template = ellipsoid_template(n, 16);
    let truth = motion(20.0, h, 1.0);
    let mut tracker = Tracker::new(template.clone(), tight(h)).unwrap();
    let pose = tracker.track(&observe(&template, &truth)).unwrap();
    assert_all_equal(&pose, &truth, 1e-9);
}

#[test]
fn rigid_sequence_of_growing_motion() {
    let n = 600;
    let h = cell_size(n);
    let template = ellipsoid_template(n, 12);
    let mut tracker = Tracker::new(template.clone(), tight(h)).unwrap();
    for f in 1..=5 {
        let truth = motion(6.0 * f as f64, h, 0.4 * f as f64);
        let pose = tracker.track(&observe(&template, &truth)).unwrap();
        assert_all_equal(&pose, &truth, 1e-9);
    }
}

/// A constant screw motion (the same rigid step every frame): after two tracked frames, the
/// constant-velocity start of the third is its true pose; without `predict`, the last pose.
#[test]
fn constant_velocity_start_is_exact_for_a_screw_motion() {
    let n = 600;
    let h = cell_size(n);
    let template = ellipsoid_template(n, 12);
    let step = motion(7.0, h, 0.5);
    let power = |f: usize| (0..f).fold(Rigid::IDENTITY, |t, _| step.compose(&t));
    for predict in [true, false] {
        let opts = TrackOptions {
            predict,
            ..tight(h)
        };
        let mut tracker = Tracker::new(template.clone(), opts).unwrap();
        for f in 1..=2 {
            tracker.track(&observe(&template, &power(f))).unwrap();
        }
        let expected = if predict { power(3) } else { power(2) };
        assert_all_equal(&tracker.start_pose(), &expected, 1e-9);
        let pose = tracker.track(&observe(&template, &power(3))).unwrap();
        assert_all_equal(&pose, &power(3), 1e-9);
    }
}

/// A bar of points along x, cut at x = 0 into two patches.
fn bar(n: usize) -> Template {
    let samples = ellipsoid_samples(DVec3::new(3.0, 0.6, 0.6), n, n, 5);
    let patch = samples.iter().map(|s| u32::from(s.p.x > 0.0)).collect();
    Template {
        samples,
        patch,
        patches: 2,
        neighbours: vec![[0, 1]],
    }
}

/// The joint angle of a two-patch pose: the rotation angle of `T_0^{-1} ∘ T_1`.
fn joint_angle(pose: &[Rigid]) -> f64 {
    let rel = pose[0].inverse().compose(&pose[1]);
    let (axis, angle) = rel.rot.to_axis_angle();
    if axis.z < 0.0 {
        -angle
    } else {
        angle
    }
}

/// The prior pulls the joint towards the window's mean pose and the template's (straight) pose,
/// a bias proportional to `prior_weight` (measured with exact observations: 7e-3 rad on the first
/// frame at 1e-2, 8e-5 rad a frame's 0.08 rad at 1e-4): at 1e-4 it stays below the 1e-3 rad
/// asked over the six frames (0.48 rad). The default weight (1) is for noisy observations.
#[test]
fn articulated_bar_recovers_its_joint_angle() {
    let template = bar(600);
    let h = (4.0 / 3.0 * std::f64::consts::PI * 3.0 * 0.36 / 600.0f64).cbrt();
    let opts = TrackOptions {
        prior_weight: 1e-4,
        max_iterations: 100,
        ..TrackOptions::for_cell_size(h)
    };
    let mut tracker = Tracker::new(template.clone(), opts).unwrap();
    let global = Rigid::new(DQuat::from_rotation_y(0.05), DVec3::new(0.1, 0.0, 0.0));
    for f in 1..=6 {
        let angle = 0.08 * f as f64;
        let obs = Observation {
            samples: bend(&template.samples, angle, &global),
        };
        let pose = tracker.track(&obs).unwrap();
        let err = (joint_angle(&pose) - angle).abs();
        eprintln!("frame {f}: joint angle error {err:.2e} rad");
        assert!(
            err < 1e-3,
            "frame {f}: joint angle {} for {angle}",
            joint_angle(&pose)
        );
    }
}

#[test]
fn tracking_is_deterministic() {
    let n = 500;
    let h = cell_size(n);
    let template = ellipsoid_template(n, 10);
    let run = || {
        let mut tracker = Tracker::new(template.clone(), TrackOptions::for_cell_size(h)).unwrap();
        let obs: Vec<Observation> = (1..=3)
            .map(|f| Observation {
                samples: bend(
                    &ellipsoid_samples(AXES, n, n, 100 + f),
                    0.1 * f as f64,
                    &motion(3.0 * f as f64, h, 0.3),
                ),
            })
            .collect();
        obs.iter()
            .map(|o| tracker.track(o).unwrap())
            .collect::<Vec<_>>()
    };
    let (a, b) = (run(), run());
    let bits = |p: &Vec<Vec<Rigid>>| -> Vec<u64> {
        p.iter()
            .flatten()
            .flat_map(|t| {
                let q = t.rot.to_array();
                let v = t.trans.to_array();
                q.into_iter().chain(v).map(f64::to_bits).collect::<Vec<_>>()
            })
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    // and it moved: the poses are not the identity
    assert!(a[2].iter().any(|t| t.trans.length() > 0.1 * h));
}

fn err_of(t: Template) -> TrackError {
    Tracker::new(t, TrackOptions::default()).unwrap_err()
}

#[test]
fn bad_templates_are_refused_with_the_element_named() {
    let good = bar(20);
    let mut t = good.clone();
    t.patch[3] = 2;
    let e = err_of(t);
    assert!(
        matches!(
            e,
            TrackError::PatchLabel {
                sample: 3,
                label: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("sample 3"), "{e}");

    let mut t = good.clone();
    t.patches = 3;
    let e = err_of(t);
    assert!(matches!(e, TrackError::EmptyPatch { patch: 2 }), "{e}");
    assert!(e.to_string().contains("patch 2"), "{e}");

    let mut t = good.clone();
    t.neighbours.push([1, 5]);
    let e = err_of(t);
    assert!(matches!(e, TrackError::BadNeighbour { pair: 1, .. }), "{e}");
    assert!(e.to_string().contains("pair 1"), "{e}");

    let mut t = good.clone();
    t.samples[4].p.y = f64::NAN;
    let e = err_of(t);
    assert!(
        matches!(
            e,
            TrackError::BadSample {
                of: "template",
                sample: 4
            }
        ),
        "{e}"
    );

    let mut t = good.clone();
    t.patch.pop();
    assert!(matches!(err_of(t), TrackError::PatchLength { .. }));

    let mut t = good.clone();
    t.patches = 0;
    assert!(matches!(err_of(t), TrackError::NoPatches));

    let opts = TrackOptions {
        window: 0,
        ..TrackOptions::default()
    };
    let e = Tracker::new(good, opts).unwrap_err();
    assert!(e.to_string().contains("window"), "{e}");
}

#[test]
fn bad_observations_are_refused() {
    let t = bar(20);
    let mut tracker = Tracker::new(t.clone(), TrackOptions::default()).unwrap();
    let e = tracker.track(&Observation::default()).unwrap_err();
    assert!(
        matches!(e, TrackError::EmptyObservation { frame: 0 }),
        "{e}"
    );
    let mut obs = observe(&t, &Rigid::IDENTITY);
    obs.samples[7].kind = Kind::Surface {
        normal: DVec3::new(f64::INFINITY, 0.0, 0.0),
    };
    let e = tracker.track(&obs).unwrap_err();
    assert!(
        matches!(
            e,
            TrackError::BadSample {
                of: "observation",
                sample: 7
            }
        ),
        "{e}"
    );
    // an observation no template sample is compatible with: inner points far deeper
    let deep = Observation {
        samples: vec![Sample {
            p: DVec3::ZERO,
            kind: Kind::Inner { depth: 1e3 },
        }],
    };
    let opts = TrackOptions {
        bidirectional: false,
        ..TrackOptions::default()
    };
    let mut tracker = Tracker::new(t, opts).unwrap();
    let e = tracker.track(&deep).unwrap_err();
    assert!(matches!(e, TrackError::NoAssociation { frame: 0 }), "{e}");
}
