//! The thesis's claims, checked on each data set.

use std::fmt::Write as _;

use super::rows::{Dataset, Row, METHODS};
use crate::harness::Result;

pub(super) fn claims(md: &mut String, d: &Dataset) -> Result<()> {
    let held = |b: bool| if b { "held" } else { "not held" };
    let shape = &d.name;
    let rows = &d.rows;
    let by = |m: &str| rows.iter().find(|r| r.method == m && r.failed.is_none());
    let dm = |r: &Row| r.acc.map_or(f64::INFINITY, |a| a.d_mean);
    if let Some(c2) = by("CVT2 (10 it.)") {
        let best = rows.iter().all(|r| dm(c2) <= dm(r));
        writeln!(
            md,
            "- CVT2 is the most accurate ({shape}): **{}** — Dmean CVT2 {:.4e}; {}.",
            held(best),
            dm(c2),
            rows.iter()
                .filter(|r| r.method != c2.method)
                .map(|r| format!("{} {:.4e}", r.method, dm(r)))
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    if let (Some(mc), Some(c1)) = (by("MC"), by("CVT1 (10 it.)")) {
        if let (Some(a), Some(b)) = (mc.g, c1.g) {
            writeln!(md, "- CVT cells are far more regular than MC's ({shape}): **{}** — Gmax {:.4} against MC's {:.4}, Gmean {:.5} against {:.5}.", held(b.0 < a.0 && b.1 < a.1), b.0, a.0, b.1, a.1)?;
        }
    }
    if let (Some(c1), Some(c0)) = (by("CVT1 (10 it.)"), by("CVT1 (0 it.)")) {
        if let (Some(a), Some(b)) = (c1.g, c0.g) {
            writeln!(md, "- Optimising the sites makes the cells more regular ({shape}): **{}** — Gmean {:.5} after 10 iterations, {:.5} before.", held(a.1 < b.1), a.1, b.1)?;
        }
    }
    match (by("CGAL (10 it.)"), by("CVT1 (10 it.)")) {
        (Some(cg), Some(c1)) => {
            if let (Some(a), Some(b), Some(sa), Some(sb)) = (cg.vq, c1.vq, cg.sq, c1.sq) {
                // VQ1, SQ1: larger smallest angle is better; VQ2, SQ2: smaller largest angle is
                // better; 3 and 4: larger is better
                let v = b[0] >= a[0] && b[1] <= a[1] && b[2] >= a[2] && b[3] >= a[3];
                let s = sb[0] >= sa[0] && sb[1] <= sa[1] && sb[2] >= sa[2] && sb[3] >= sa[3];
                let dual_s = d.duals.last().map_or(0.0, |v| v.seconds);
                writeln!(md, "- The CVT's dual tetrahedra and boundary triangles beat CGAL's (VQ, SQ; {shape}; equal work): **{}** — VQ1-4 {:.2}/{:.2}/{:.3}/{:.3} against CGAL's {:.2}/{:.2}/{:.3}/{:.3}; SQ1-4 {:.2}/{:.2}/{:.3}/{:.3} against {:.2}/{:.2}/{:.3}/{:.3} (the dual: boundary sites projected onto S, then 10 iterations of Yan et al.'s constrained optimisation moving the surface sites only, {dual_s:.2} s: the interior sites keep CVT1's 10 Lloyd iterations, as CGAL's vertices have its 10).",
                    held(v && s), b[0], b[1], b[2], b[3], a[0], a[1], a[2], a[3], sb[0], sb[1], sb[2], sb[3], sa[0], sa[1], sa[2], sa[3])?;
                // beside it: every site moving, 20 steps in all for the interior sites
                if let Some(all) = d
                    .duals
                    .iter()
                    .find(|x| x.label == super::methods::ALL_SITES)
                {
                    let (cv, cs) = (all.vq, all.sq);
                    let v2 = cv[0] >= a[0] && cv[1] <= a[1] && cv[2] >= a[2] && cv[3] >= a[3];
                    let s2 = cs[0] >= sa[0] && cs[1] <= sa[1] && cs[2] >= sa[2] && cs[3] >= sa[3];
                    writeln!(md, "  - Beside it, every site moving in the dual's optimisation (Yan et al.; the interior sites 20 steps in all against CGAL's 10; {shape}): VQ {}, SQ {} — VQ1-4 {:.2}/{:.2}/{:.3}/{:.3}, SQ1-4 {:.2}/{:.2}/{:.3}/{:.3}.",
                        if v2 { "beats CGAL" } else { "does not beat CGAL" }, if s2 { "beats CGAL" } else { "does not beat CGAL" }, cv[0], cv[1], cv[2], cv[3], cs[0], cs[1], cs[2], cs[3])?;
                }
            }
            writeln!(md, "- CVT is faster than CGAL ({shape}): **{}** — CVT1 (10 it.) {:.2} s, CGAL (10 it.) {:.2} s.", held(c1.seconds < cg.seconds), c1.seconds, cg.seconds)?;
        }
        (None, Some(c1)) => {
            if let Some(why) = rows
                .iter()
                .find(|r| r.method == "CGAL (10 it.)")
                .and_then(|r| r.failed.as_ref())
            {
                writeln!(md, "- CVT is faster than CGAL ({shape}): **held** — CVT1 (10 it.) {:.2} s; CGAL {why} (the thesis's CGAL did not finish GARGOYLE in 18 hours).", c1.seconds)?;
            }
        }
        _ => {}
    }
    if let Some(mc) = by("MC") {
        let fastest = rows
            .iter()
            .filter(|r| r.failed.is_none())
            .all(|r| mc.seconds <= r.seconds);
        writeln!(
            md,
            "- MC is the fastest ({shape}): **{}** — {:.3} s.",
            held(fastest),
            mc.seconds
        )?;
    }
    let man: Vec<String> = rows
        .iter()
        .filter(|r| r.failed.is_none())
        .map(|r| {
            format!(
                "{} {}",
                r.method,
                r.manifold.map_or("–".into(), |(ok, chi)| format!(
                    "{} (χ {chi})",
                    if ok { "manifold" } else { "NOT manifold" }
                ))
            )
        })
        .collect();
    let cvt_ok = rows
        .iter()
        .filter(|r| r.method.starts_with("CVT") && r.failed.is_none())
        .all(|r| r.manifold.is_some_and(|m| m.0));
    writeln!(
        md,
        "- CVT is manifold by construction ({shape}): **{}** — {}.",
        held(cvt_ok),
        man.join(", ")
    )?;
    Ok(())
}

/// The claims counted over the benchmark meshes, one line each.
pub(super) fn benchmark(psb_sets: &[Dataset]) -> Result<String> {
    let mut agg = String::new();
    let count = |f: &dyn Fn(&Dataset) -> Option<bool>| -> (usize, usize) {
        let v: Vec<bool> = psb_sets.iter().filter_map(f).collect();
        (v.iter().filter(|&&b| b).count(), v.len())
    };
    let by = |d: &Dataset, m: &str| {
        d.rows
            .iter()
            .find(|r| r.method == m && r.failed.is_none())
            .map(|r| (r.acc, r.g, r.seconds, r.manifold))
    };
    let (a, n) = count(&|d| {
        let c2 = by(d, "CVT2 (10 it.)")?.0?.d_mean;
        Some(
            METHODS
                .iter()
                .all(|m| by(d, m).and_then(|r| r.0).is_none_or(|x| c2 <= x.d_mean)),
        )
    });
    writeln!(
        agg,
        "- Benchmark meshes, CVT2 the most accurate (Dmean): on {a} of {n}."
    )?;
    let (a, n) = count(&|d| {
        let (mc, c1) = (by(d, "MC")?.1?, by(d, "CVT1 (10 it.)")?.1?);
        Some(c1.0 < mc.0 && c1.1 < mc.1)
    });
    writeln!(
        agg,
        "- Benchmark meshes, CVT cells more regular than MC's (Gmax and Gmean): on {a} of {n}."
    )?;
    let (a, n) = count(&|d| Some(by(d, "CVT1 (10 it.)")?.2 < by(d, "CGAL (10 it.)")?.2));
    writeln!(
        agg,
        "- Benchmark meshes, CVT1 (10 it.) faster than CGAL (10 it.): on {a} of {n}."
    )?;
    let (a, n) = count(&|d| {
        let mc = by(d, "MC")?.2;
        Some(METHODS.iter().all(|m| by(d, m).is_none_or(|r| mc <= r.2)))
    });
    writeln!(agg, "- Benchmark meshes, MC the fastest: on {a} of {n}.")?;
    let man = |m: &'static str| count(&|d| Some(by(d, m)?.3?.0));
    writeln!(
        agg,
        "- Benchmark meshes, closed oriented 2-manifold surfaces: {}.",
        METHODS
            .iter()
            .map(|m| {
                let (a, n) = man(m);
                format!("{m} {a} of {n}")
            })
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    Ok(agg)
}
