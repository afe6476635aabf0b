//! `cargo xtask reproduce ch5 [--quick]`: thesis chapter 5's comparison of Marching Cubes, CGAL's
//! Delaunay refinement (Mesh_3 + 10 Lloyd iterations, "CGAL (10 it.)") and CVT (CVT1 0 / 10
//! iterations, CVT2 10 iterations) on the same implicit forms, with the metrics of 5.3.3-5.3.4:
//! Dmean, Drmse, Nmean, Nrmse of the boundary surface against the implicit form; Gmax and Gmean
//! of the cells (MC's clipped cubes, the CVT's clipped Voronoi cells); VQ1-4 of the tetrahedra
//! (CGAL's, and the CVT's dual tetrahedralisation) and SQ1-4 of the boundary triangles;
//! manifoldness; times. Sizes as in 5.3.1.1: MC on an N^3 grid over [-1.5, 1.5]^3 with cube
//! edge h, CGAL with circumradius sqrt(3)/2 h, the CVT with as many sites as MC has inner cubes.
//!
//! This first version runs the analytic forms (the unit sphere, the torus R = 1, r = 0.4); the
//! thesis's data sets (DANCER, AQUARIUS, ... reconstructions; the Princeton benchmark of
//! Figure 5.7) are not run yet, so its Table 5.1 numbers have no row of ours to sit beside:
//! the claims are checked on our shapes. Written to `docs/results/ch5.md` (`--quick`:
//! `target/reproduce/ch5.md`).

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use cvt_opt::{lloyd, ImplicitDomain, Stop};
use glam::DVec3;
use implicit_clip::{clip_implicit, ClipOptions, Implicit, ImplicitClip, Method};
use regularity::surface::{Accuracy, ImplicitSurface, Surface};

use crate::cgal_mesh3;
use crate::harness::{workspace_root, Result};

/// One method's row.
struct Row {
    method: &'static str,
    acc: Option<Accuracy>,
    /// (Gmax, Gmean) of the cells.
    g: Option<(f64, f64)>,
    vq: Option<[f64; 4]>,
    sq: Option<[f64; 4]>,
    /// Closed oriented 2-manifold boundary, Euler characteristic.
    manifold: Option<(bool, i64)>,
    seconds: f64,
    size: String,
}

/// (closed oriented 2-manifold, Euler characteristic) of a triangle surface, by
/// `marching_cubes::Mesh::topology`.
fn topology(v: &[DVec3], t: &[[u32; 3]]) -> (bool, i64) {
    let m = marching_cubes::Mesh {
        vertices: v.to_vec(),
        triangles: t.to_vec(),
    };
    let top = m.topology();
    (
        top.is_closed_oriented_manifold(),
        top.euler_characteristic(),
    )
}

/// VQ1-4 means of `tets` and SQ1-4 means of `tris` (`cgal_mesh3::mesh_quality`).
fn quality(v: &[DVec3], tets: &[[u32; 4]], tris: &[[u32; 3]]) -> Result<([f64; 4], [f64; 4])> {
    let q = cgal_mesh3::mesh_quality(v, tets, tris)?;
    Ok((q.vq, q.sq))
}

fn acc_of(
    v: &[DVec3],
    t: &[[u32; 3]],
    reference: &dyn Surface,
    samples: usize,
) -> Result<Accuracy> {
    cgal_mesh3::surface_accuracy(v, t, reference, samples, 0)
}

fn g_stats(gs: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut max, mut sum, mut n) = (f64::NEG_INFINITY, 0.0, 0usize);
    for g in gs.filter(|g| g.is_finite()) {
        max = max.max(g);
        sum += g;
        n += 1;
    }
    (n > 0).then(|| (max, sum / n as f64))
}

/// The CVT rows: clip of the random sites (CVT1, 0 it.), 10 Lloyd iterations with CVT1 and with
/// CVT2; the dual tetrahedralisation of the CVT1 (10 it.) sites.
fn cvt_rows(
    f: &Arc<dyn Implicit>,
    n: usize,
    volume: f64,
    reference: &dyn Surface,
    samples: usize,
    rows: &mut Vec<Row>,
) -> Result<()> {
    let x = implicit_clip::sample_inside(f.as_ref(), n, 0, n.saturating_mul(10_000));
    let (lo, hi) = f.bbox();
    let tol = 1e-6 * (hi - lo).length();
    let row_of = |method: &'static str,
                  c: &ImplicitClip,
                  secs: f64,
                  dual: Option<([f64; 4], [f64; 4])>|
     -> Result<Row> {
        let (bv, bt) = c.boundary_surface();
        Ok(Row {
            method,
            acc: Some(acc_of(&bv, &bt, reference, samples)?),
            g: g_stats(c.cells.iter().map(|c| c.g)),
            vq: dual.map(|d| d.0),
            sq: Some(match dual {
                Some(d) => d.1,
                None => quality(&bv, &[], &bt)?.1,
            }),
            manifold: Some(topology(&bv, &bt)),
            seconds: secs,
            size: format!("{} cells", c.cells.len()),
        })
    };
    let opts = |method| ClipOptions {
        method,
        tolerance: tol,
        meshes: true,
        ..ClipOptions::default()
    };
    let t0 = Instant::now();
    let c0 = clip_implicit(f.as_ref(), &x, &opts(Method::Cvt1))?;
    rows.push(row_of(
        "CVT1 (0 it.)",
        &c0,
        t0.elapsed().as_secs_f64(),
        None,
    )?);
    let flat: Vec<f64> = x.iter().flat_map(|p| p.to_array()).collect();
    for (name, method) in [
        ("CVT1 (10 it.)", Method::Cvt1),
        ("CVT2 (10 it.)", Method::Cvt2),
    ] {
        let d = ImplicitDomain::new(f.clone(), opts(method), Some(volume))?;
        let t0 = Instant::now();
        let out = lloyd(
            &d,
            &flat,
            Stop {
                max_iters: 10,
                grad_rel: 0.0,
                rel_error: None,
            },
            |_| true,
        )?;
        let sites: Vec<DVec3> = out
            .sites
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let c = clip_implicit(f.as_ref(), &sites, &opts(method))?;
        let secs = t0.elapsed().as_secs_f64();
        let dual = if method == Method::Cvt1 {
            let flags: Vec<bool> = c.cells.iter().map(|c| c.boundary).collect();
            let dm = implicit_clip::dual::dual_tetrahedralisation(f.as_ref(), &sites, &flags)?;
            Some(quality(&dm.vertices, &dm.tets, &dm.boundary)?)
        } else {
            None
        };
        rows.push(row_of(name, &c, secs, dual)?);
    }
    Ok(())
}

/// Runs chapter 5 (the analytic forms).
pub fn ch5(quick: bool, only: &[String]) -> Result<()> {
    let t_all = Instant::now();
    let n_grid = if quick { 24 } else { 60 };
    let samples = if quick { 2000 } else { 20_000 };
    let mut md = String::new();
    let mut notes = Vec::new();
    let mut all: Vec<(String, Vec<Row>)> = Vec::new();
    for shape in ["sphere", "torus"] {
        if !only.is_empty() && !only.iter().any(|o| o.eq_ignore_ascii_case(shape)) {
            continue;
        }
        eprintln!("{shape}: MC grid {n_grid}^3");
        let (f, reference, exact, cgal): (Arc<dyn Implicit>, ImplicitSurface, f64, _) =
            if shape == "sphere" {
                (
                    Arc::new(implicit_clip::Sphere {
                        center: DVec3::ZERO,
                        r: 1.0,
                    }),
                    ImplicitSurface::sphere(DVec3::ZERO, 1.0)?,
                    4.0 / 3.0 * std::f64::consts::PI,
                    cgal_mesh3::CgalShape::Sphere { r: 1.0 },
                )
            } else {
                (
                    Arc::new(implicit_clip::Torus { big_r: 1.0, r: 0.4 }),
                    ImplicitSurface::torus(DVec3::ZERO, 1.0, 0.4)?,
                    2.0 * std::f64::consts::PI.powi(2) * 0.16,
                    cgal_mesh3::CgalShape::Torus { big_r: 1.0, r: 0.4 },
                )
            };
        let mut rows = Vec::new();
        // Marching Cubes
        let (values, origin, spacing) = marching_cubes::sdf::chapter5_grid(shape, n_grid);
        let grid = marching_cubes::Grid::new(&values, [n_grid; 3]).with_frame(origin, spacing);
        let t0 = Instant::now();
        let mesh = marching_cubes::marching_cubes(&grid, 0.0)?;
        let t_mc = t0.elapsed().as_secs_f64();
        let tess = marching_cubes::tessellate(&grid, 0.0)?;
        let inner = tess.inner.len();
        let g_inner = tess.inner_g();
        let mc_g = g_stats(
            std::iter::repeat_n(g_inner, inner).chain(
                tess.boundary
                    .iter()
                    .filter(|c| c.volume() > 0.0)
                    .map(|c| c.g()),
            ),
        );
        rows.push(Row {
            method: "MC",
            acc: Some(acc_of(
                &mesh.vertices,
                &mesh.triangles,
                &reference,
                samples,
            )?),
            g: mc_g,
            vq: None,
            sq: Some(quality(&mesh.vertices, &[], &mesh.triangles)?.1),
            manifold: Some(topology(&mesh.vertices, &mesh.triangles)),
            seconds: t_mc,
            size: format!("{n_grid}^3 grid, {inner} inner cubes"),
        });
        // CGAL (10 it.)
        match cgal_mesh3::toolchain_missing() {
            Some(why) => notes.push(format!("CGAL rows skipped: {why}")),
            None => {
                let crit = cgal_mesh3::Criteria::from_mc_cube_edge(spacing.x);
                let m = cgal_mesh3::mesh(&workspace_root(), &cgal, &crit)?;
                let (vq, sq) = quality(&m.vertices, &m.tets, &m.boundary)?;
                rows.push(Row {
                    method: "CGAL (10 it.)",
                    acc: Some(acc_of(&m.vertices, &m.boundary, &reference, samples)?),
                    g: None,
                    vq: Some(vq),
                    sq: Some(sq),
                    manifold: Some(topology(&m.vertices, &m.boundary)),
                    seconds: m.refine_s + m.lloyd_s,
                    size: format!("{} tets", m.tets.len()),
                });
            }
        }
        // CVT with MC's inner cube count
        eprintln!("  CVT: {inner} sites");
        cvt_rows(&f, inner.max(8), exact, &reference, samples, &mut rows)?;
        // the table
        writeln!(
            md,
            "\n## {shape} (MC grid {n_grid}^3, cube edge {:.4}; {} CVT sites)\n",
            spacing.x, inner
        )?;
        writeln!(md, "Dmean, Drmse ×1e-2 (units of the shape), Nmean, Nrmse in degrees ({samples} evaluation points a surface, both directions); Gmax, Gmean of the cells; VQ1-4 means of the tetrahedra (CGAL's; the CVT's dual tetrahedralisation, 5.3.4, without Yan et al.'s optimisation); SQ1-4 means of the boundary triangles; manifold = every edge in two triangles, oppositely oriented (Euler characteristic); seconds on {}.\n", crate::reproduce_ch4::machine())?;
        writeln!(md, "| method | size | Dmean | Drmse | Nmean | Nrmse | Gmax | Gmean | VQ1 | VQ2 | VQ3 | VQ4 | SQ1 | SQ2 | SQ3 | SQ4 | manifold (χ) | seconds |")?;
        writeln!(
            md,
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        )?;
        let dash = || "–".to_string();
        for r in &rows {
            let a = r.acc;
            let q4 = |q: Option<[f64; 4]>| -> [String; 4] {
                match q {
                    Some(q) => [
                        format!("{:.2}", q[0]),
                        format!("{:.2}", q[1]),
                        format!("{:.3}", q[2]),
                        format!("{:.3}", q[3]),
                    ],
                    None => [dash(), dash(), dash(), dash()],
                }
            };
            let [v1, v2, v3, v4] = q4(r.vq);
            let [s1, s2, s3, s4] = q4(r.sq);
            writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {v1} | {v2} | {v3} | {v4} | {s1} | {s2} | {s3} | {s4} | {} | {:.3} |",
                r.method,
                r.size,
                a.map_or(dash(), |a| format!("{:.4}", a.d_mean * 100.0)),
                a.map_or(dash(), |a| format!("{:.4}", a.d_rmse * 100.0)),
                a.map_or(dash(), |a| format!("{:.3}", a.n_mean)),
                a.map_or(dash(), |a| format!("{:.3}", a.n_rmse)),
                r.g.map_or(dash(), |g| format!("{:.5}", g.0)),
                r.g.map_or(dash(), |g| format!("{:.5}", g.1)),
                r.manifold.map_or(dash(), |(ok, chi)| format!("{} ({chi})", if ok { "yes" } else { "no" })),
                r.seconds
            )?;
        }
        all.push((shape.to_string(), rows));
    }
    // claims
    writeln!(md, "\n## The thesis's claims, checked on these shapes\n")?;
    let held = |b: bool| if b { "held" } else { "not held" };
    for (shape, rows) in &all {
        let by = |m: &str| rows.iter().find(|r| r.method == m);
        let d = |r: &Row| r.acc.map_or(f64::INFINITY, |a| a.d_mean);
        if let Some(c2) = by("CVT2 (10 it.)") {
            let best = rows.iter().all(|r| d(c2) <= d(r));
            writeln!(
                md,
                "- CVT2 is the most accurate ({shape}): **{}** — Dmean CVT2 {:.4e}; {}.",
                held(best),
                d(c2),
                rows.iter()
                    .filter(|r| r.method != c2.method)
                    .map(|r| format!("{} {:.4e}", r.method, d(r)))
                    .collect::<Vec<_>>()
                    .join(", ")
            )?;
        }
        if let (Some(mc), Some(c1)) = (by("MC"), by("CVT1 (10 it.)")) {
            if let (Some(a), Some(b)) = (mc.g, c1.g) {
                writeln!(md, "- CVT cells are far more regular than MC's ({shape}): **{}** — Gmax {:.4} against MC's {:.4}, Gmean {:.5} against {:.5}.", held(b.0 < a.0 && b.1 < a.1), b.0, a.0, b.1, a.1)?;
            }
        }
        if let (Some(cg), Some(c1)) = (by("CGAL (10 it.)"), by("CVT1 (10 it.)")) {
            if let (Some(a), Some(b), Some(sa), Some(sb)) = (cg.vq, c1.vq, cg.sq, c1.sq) {
                // VQ1, SQ1: larger smallest angle is better; VQ3, VQ4, SQ3, SQ4: larger is better
                let v = b[0] >= a[0] && b[2] >= a[2] && b[3] >= a[3];
                let s = sb[0] >= sa[0] && sb[2] >= sa[2] && sb[3] >= sa[3];
                writeln!(md, "- The CVT's dual tetrahedra and boundary triangles beat CGAL's (VQ, SQ; {shape}): **{}** — VQ1/VQ3/VQ4 {:.2}/{:.3}/{:.3} against CGAL's {:.2}/{:.3}/{:.3}; SQ1/SQ3/SQ4 {:.2}/{:.3}/{:.3} against {:.2}/{:.3}/{:.3} (our dual is not optimised as Yan et al. 2013's).",
                    held(v && s), b[0], b[2], b[3], a[0], a[2], a[3], sb[0], sb[2], sb[3], sa[0], sa[2], sa[3])?;
            }
            writeln!(md, "- CVT is faster than CGAL ({shape}): **{}** — CVT1 (10 it.) {:.2} s, CGAL (10 it.) {:.2} s.", held(c1.seconds < cg.seconds), c1.seconds, cg.seconds)?;
        }
        if let Some(mc) = by("MC") {
            let fastest = rows.iter().all(|r| mc.seconds <= r.seconds);
            writeln!(
                md,
                "- MC is the fastest ({shape}): **{}** — {:.3} s.",
                held(fastest),
                mc.seconds
            )?;
        }
        let man: Vec<String> = rows
            .iter()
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
        writeln!(
            md,
            "- CVT is manifold by construction ({shape}): {}.",
            man.join(", ")
        )?;
    }
    let secs = t_all.elapsed().as_secs_f64();
    let mut head = format!(
        "# Thesis chapter 5, reproduced{} (analytic forms only)\n\n",
        if quick { " (--quick)" } else { "" }
    );
    writeln!(head, "`cargo xtask reproduce ch5{}`: {secs:.0} s on {}. Not run yet: the thesis's data sets (vision reconstructions, the Princeton segmentation benchmark of Figure 5.7), the gargoyle, the accuracy and regularity pictures of Figures 5.5-5.6, the comparison of our MC speed with scikit-image (see `crates/marching-cubes/examples/mc_bench.rs`).", if quick { " --quick" } else { "" }, crate::reproduce_ch4::machine())?;
    for n in &notes {
        writeln!(head, "\nNote: {n}")?;
    }
    let text = head + &md;
    let dir = workspace_root().join(if quick {
        "target/reproduce"
    } else {
        "docs/results"
    });
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("ch5.md");
    std::fs::write(&file, &text)?;
    print!("{text}");
    eprintln!("wrote {}", file.display());
    Ok(())
}
