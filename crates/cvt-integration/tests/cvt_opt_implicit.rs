//! The optimiser on an implicit shape (`implicit_clip::ImplicitDomain` through
//! [`Tessellated`]).

use cvt_opt::{evaluate, lbfgs, Domain, Stop, Tessellated};
use glam::DVec3;
use implicit_clip::{AnalyticShape, ClipOptions, ImplicitDomain, Sphere};
use regularity::Dim;
use std::sync::Arc;

#[test]
fn lbfgs_on_a_sphere() {
    let s = Sphere {
        center: DVec3::ZERO,
        r: 1.0,
    };
    let v = s.exact_volume();
    let d = Tessellated::new(
        ImplicitDomain::new(Arc::new(s), ClipOptions::default(), v).expect("domain"),
    );
    let x = d.sample(1000, 1);
    assert_eq!(x.len(), 3000);
    assert!(x.chunks(3).all(|p| d.contains(p)));
    let e0 = evaluate(&d, &x).expect("eval");
    let g0 = e0.g_mean(Dim::Three);
    let out = lbfgs(&d, &x, Stop::iterations(8), |_| true).expect("lbfgs");
    let g1 = out.progress.g_mean;
    println!(
        "energy {:.6e} -> {:.6e}, Gmean {g0:.5} -> {g1:.5}",
        e0.energy, out.eval.energy
    );
    assert!(out.eval.energy < e0.energy);
    // G of a cube 1/12 = 0.0833, of the BCC (truncated octahedron) cell 0.0785
    assert!(g1 > 0.078 && g1 < g0 && g1 < 0.095, "Gmean {g1}");
}

#[test]
fn bad_sites_and_clip_errors_are_typed() {
    let s = Sphere {
        center: DVec3::ZERO,
        r: 1.0,
    };
    let d = Tessellated::new(
        ImplicitDomain::new(Arc::new(s), ClipOptions::default(), Some(1.0)).expect("domain"),
    );
    assert!(matches!(
        d.cells(&[0.0; 4]),
        Err(cvt_opt::CvtError::BadSites { .. })
    ));
    // one site: no Delaunay triangulation; the clipper's error is the source
    let e = d.cells(&[0.0; 3]).expect_err("one site");
    let src = std::error::Error::source(&e).expect("source");
    assert!(
        src.downcast_ref::<implicit_clip::ClipError>().is_some(),
        "{e}"
    );
    assert_eq!(e.to_string(), format!("clip: {src}"));
}
