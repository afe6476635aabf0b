//! `cargo xtask bench cvt`: random initialisation + L-BFGS (`cvt_opt::lbfgs`) to the thesis's
//! stop rule `||g|| / ||X|| < 1e-10`, timed in-process on the shapes of thesis Table 4.7
//! (square, five-branch star, ball) beside the thesis's C++/CGAL/libLBFGS seconds, the quality
//! rows of Tables 4.4 and 4.6 (Gmean with random initialisation), geogram's volumetric CVT
//! run side by side ([`crate::bench_cvt_geogram`]: time to each other's final Gmean), and the
//! hierarchical rows (`hier_cvt`, every level to the same stop rule): Table 4.7's
//! hierarchical times, Tables 4.4-4.6's hierarchical + lattice Gmean.

use std::path::PathBuf;

use cvt_opt::{lbfgs, Domain, GradStop, Stop, Tessellated};
use regularity::Criteria;
use serde::Serialize;
use voronoi_clip::clip2::Polygon;
use voronoi_clip::mesh::load_validated;
use voronoi_clip::{MeshDomain, PolygonDomain};

use crate::bench_cvt_geogram;
use crate::harness::{
    self, format_targets, markdown_table, target, workspace_root, QuietWait, Result, TargetResult,
};

/// Options of `cargo xtask bench cvt`.
#[derive(Debug, Clone, clap::Args)]
pub struct CvtArgs {
    /// 1/5 the sites of every row: checks the harness, not the targets.
    #[arg(long)]
    pub quick: bool,
    /// Only this row (repeatable; case-insensitive key): square-1000, square-5000, star-2000,
    /// star-10000, ball-1000, ball-5000, square-1033, geogram-1000, geogram-5000,
    /// geogram-armadillo-50000 (only when named), hier-ball-1000, hier-ball-5000,
    /// hier-homer-50000, hier-lattice-square-1033, hier-lattice-star-10025,
    /// hier-lattice-ball-5000.
    #[arg(long)]
    pub only: Vec<String>,
    /// Timed runs per row (the median is reported; each run starts from the same sites).
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// Scratch directory for cvt.json.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Do not wait for an idle machine before each timing.
    #[arg(long)]
    pub no_wait: bool,
}

/// Rows run only when named by `--only` (about 20 minutes each).
const OPT_IN: [&str; 1] = ["geogram-armadillo-50000"];

/// Seed of the random initial sites.
const SEED: u64 = 0x5EED_C7C7;
/// Iteration cap (the gradient rule stops long before on every row measured).
const MAX_ITERS: usize = 100_000;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Square,
    Star,
    Model(&'static str),
    Anchor(&'static str),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Goal {
    /// Thesis Table 4.7 seconds; ours must be `speedup` times faster.
    Speed { thesis_s: f64, speedup: f64 },
    /// Tables 4.4 / 4.6: Gmean at convergence at most this.
    Quality { g_mean: f64, table: &'static str },
    /// geogram run side by side ([`crate::bench_cvt_geogram`]): reach its final Gmean in at
    /// most a fifth of its time, and end at most at its Gmean.
    Geogram,
}

#[derive(Debug, Clone)]
struct Spec {
    key: &'static str,
    shape: Shape,
    n: usize,
    goal: Goal,
    how: How,
}

/// How a row computes its CVT.
#[derive(Debug, Clone, Copy, PartialEq)]
enum How {
    /// Random initial sites + L-BFGS (thesis Table 4.7 "Standard").
    Standard,
    /// `hier_cvt::hierarchical` with this start and subdivisions (`u32::MAX`: the cap).
    Hier(hier_cvt::Start, u32),
}

fn specs() -> Vec<Spec> {
    let speed = |thesis_s, speedup| Goal::Speed { thesis_s, speedup };
    vec![
        Spec {
            key: "square-1000",
            shape: Shape::Square,
            n: 1000,
            goal: speed(2.84, 20.0),
            how: How::Standard,
        },
        Spec {
            key: "square-5000",
            shape: Shape::Square,
            n: 5000,
            goal: speed(10.85, 20.0),
            how: How::Standard,
        },
        Spec {
            key: "star-2000",
            shape: Shape::Star,
            n: 2000,
            goal: speed(3.56, 20.0),
            how: How::Standard,
        },
        Spec {
            key: "star-10000",
            shape: Shape::Star,
            n: 10000,
            goal: speed(26.94, 20.0),
            how: How::Standard,
        },
        Spec {
            key: "ball-1000",
            shape: Shape::Model("ball.obj"),
            n: 1000,
            goal: speed(521.86, 200.0),
            how: How::Standard,
        },
        Spec {
            key: "ball-5000",
            shape: Shape::Model("ball.obj"),
            n: 5000,
            goal: speed(1484.69, 200.0),
            how: How::Standard,
        },
        Spec {
            key: "square-1033",
            shape: Shape::Square,
            n: 1033,
            goal: Goal::Quality {
                g_mean: 8.101e-2,
                table: "4.4",
            },
            how: How::Standard,
        },
        Spec {
            key: "geogram-1000",
            shape: Shape::Anchor("ball-icosphere4.obj"),
            n: 1000,
            goal: Goal::Geogram,
            how: How::Standard,
        },
        Spec {
            key: "geogram-5000",
            shape: Shape::Anchor("ball-icosphere4.obj"),
            n: 5000,
            goal: Goal::Geogram,
            how: How::Standard,
        },
        Spec {
            key: "geogram-armadillo-50000",
            shape: Shape::Model("armadillo.obj"),
            n: 50000,
            goal: Goal::Geogram,
            how: How::Standard,
        },
        // thesis chapter 4, hierarchical (issue 6): Table 4.7's hierarchical rows (random start,
        // the most subdivisions) and Tables 4.4-4.6's hierarchical + lattice (one subdivision
        // after the lattice, as the thesis does for the star)
        Spec {
            key: "hier-ball-1000",
            shape: Shape::Model("ball.obj"),
            n: 1000,
            goal: speed(205.82, 200.0),
            how: How::Hier(hier_cvt::Start::Random, u32::MAX),
        },
        Spec {
            key: "hier-ball-5000",
            shape: Shape::Model("ball.obj"),
            n: 5000,
            goal: speed(665.01, 200.0),
            how: How::Hier(hier_cvt::Start::Random, u32::MAX),
        },
        Spec {
            key: "hier-homer-50000",
            shape: Shape::Model("homer.obj"),
            n: 50000,
            goal: speed(7860.0, 200.0),
            how: How::Hier(hier_cvt::Start::Random, u32::MAX),
        },
        Spec {
            key: "hier-lattice-square-1033",
            shape: Shape::Square,
            n: 1033,
            goal: Goal::Quality {
                g_mean: 8.077e-2,
                table: "4.4 (e)",
            },
            how: How::Hier(hier_cvt::Start::Lattice, 1),
        },
        Spec {
            key: "hier-lattice-star-10025",
            shape: Shape::Star,
            n: 10025,
            goal: Goal::Quality {
                g_mean: 8.049e-2,
                table: "4.5 (i), the clipped lattice",
            },
            how: How::Hier(hier_cvt::Start::Lattice, 1),
        },
        Spec {
            key: "hier-lattice-ball-5000",
            shape: Shape::Model("ball.obj"),
            n: 5000,
            goal: Goal::Quality {
                g_mean: 7.965e-2,
                table: "4.6 (h)",
            },
            how: How::Hier(hier_cvt::Start::Lattice, 1),
        },
    ]
}

/// Thesis Table 4.6 (random + L-BFGS in the ball): Gmean at most this, checked on the
/// ball-1000 / ball-5000 speed rows.
const BALL_QUALITY: [(usize, f64); 2] = [(1000, 8.025e-2), (5000, 7.980e-2)];

/// One row's measurement.
#[derive(Debug, Clone, Serialize)]
struct RowOut {
    key: &'static str,
    sites: usize,
    /// Median seconds to the stop rule.
    seconds: f64,
    iterations: usize,
    clips: usize,
    stop: String,
    grad_rel: f64,
    rel_error: f64,
    g_mean: f64,
    g_std: f64,
    g_rmse: f64,
}

fn domain(shape: Shape, root: &std::path::Path) -> Result<Box<dyn Domain>> {
    Ok(match shape {
        Shape::Square => Box::new(Tessellated::new(PolygonDomain::new(Polygon::try_square(
            1.0,
        )?))),
        // the thesis's five-branch star (see `Polygon::star`)
        Shape::Star => Box::new(Tessellated::new(PolygonDomain::new(Polygon::try_star(
            5, 1.0, 0.382,
        )?))),
        Shape::Model(f) | Shape::Anchor(f) => {
            let dir = if matches!(shape, Shape::Model(_)) {
                "models"
            } else {
                "anchors"
            };
            let path = root.join("../shared").join(dir).join(f);
            let (mesh, _) =
                load_validated(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            Box::new(Tessellated::new(MeshDomain::new(mesh, 0)))
        }
    })
}

fn run_row(spec: &Spec, n: usize, runs: usize, quiet: &QuietWait) -> Result<RowOut> {
    let root = workspace_root();
    let d = domain(spec.shape, &root)?;
    let x0 = d.sample(n, SEED);
    if x0.len() != n * d.dim().m() as usize {
        return Err(format!(
            "{}: sampled {} coordinates for {n} sites",
            spec.key,
            x0.len()
        )
        .into());
    }
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        quiet.wait(spec.key);
        let t0 = std::time::Instant::now();
        let stop = Stop {
            max_iters: MAX_ITERS,
            grad: GradStop::Thesis(cvt_opt::THESIS_TOL),
            rel_error: None,
        };
        let mut watch = |_: &cvt_opt::Progress| true;
        let out = match spec.how {
            How::Standard => lbfgs(d.as_ref(), &x0, stop, &mut watch)?,
            How::Hier(start, s) => {
                let h = hier_cvt::hierarchical(
                    d.as_ref(),
                    n,
                    hier_cvt::HierOptions {
                        subdivisions: s,
                        start,
                        seed: SEED,
                        coarse: stop,
                        last: stop,
                        top_up: hier_cvt::TopUp::Largest,
                    },
                    |_, p| watch(p),
                )?;
                let mut o = h.outcome;
                // the iterations of the last level; the clips of all levels
                o.progress.evals = h.clips;
                o
            }
        };
        times.push(t0.elapsed().as_secs_f64());
        last = Some(out);
    }
    let out = last.expect("runs >= 1");
    let gs: Vec<f64> = out.eval.cells.iter().map(|c| c.g).collect();
    let c = Criteria::of(&gs, d.dim()).ok_or("no non-empty cell")?;
    Ok(RowOut {
        key: spec.key,
        sites: n,
        seconds: harness::median(&times).expect("runs >= 1"),
        iterations: out.progress.iter,
        clips: out.progress.evals,
        stop: format!("{:?}", out.reason),
        grad_rel: out.progress.grad_rel,
        rel_error: out.progress.rel_error,
        g_mean: c.g_mean,
        g_std: c.g_std,
        g_rmse: c.g_rmse,
    })
}

/// Runs the benchmark; prints the table and the targets and writes `OUT/cvt.json`.
pub fn cvt(args: &CvtArgs) -> Result<()> {
    if args.runs == 0 {
        return Err("--runs must be at least 1".into());
    }
    let root = workspace_root();
    let all = specs();
    if let Some(bad) = args
        .only
        .iter()
        .find(|o| !all.iter().any(|s| s.key.eq_ignore_ascii_case(o)))
    {
        let keys: Vec<&str> = all.iter().map(|s| s.key).collect();
        return Err(format!("--only {bad}: no such row (rows: {})", keys.join(", ")).into());
    }
    if cfg!(debug_assertions) {
        return harness::rerun_in_release(&root);
    }
    let rows: Vec<Spec> = all
        .into_iter()
        .filter(|s| match args.only.is_empty() {
            true => !OPT_IN.contains(&s.key),
            false => args.only.iter().any(|o| s.key.eq_ignore_ascii_case(o)),
        })
        .collect();
    let quiet = QuietWait::new(&root, !args.no_wait);
    let mut outs = Vec::new();
    let mut targets: Vec<TargetResult> = Vec::new();
    let mut table = Vec::new();
    let mut geogram_rows = Vec::new();
    for spec in &rows {
        let n = if args.quick { spec.n / 5 } else { spec.n };
        eprintln!("{}: {n} sites ...", spec.key);
        if spec.goal == Goal::Geogram {
            let mesh = model_path(spec.shape, &root);
            match bench_cvt_geogram::row(spec.key, &mesh, n, args.runs, &quiet) {
                Ok(r) => geogram_rows.push(r),
                Err(e) => {
                    eprintln!("  {}: {e}", spec.key);
                    targets.push(target(
                        format!("{}: geogram run ({e})", spec.key),
                        None,
                        0.0,
                    ));
                }
            }
            continue;
        }
        let r = match run_row(spec, n, args.runs, &quiet) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("  {}: {e}", spec.key);
                table.push(vec![
                    spec.key.to_string(),
                    n.to_string(),
                    format!("failed: {e}"),
                ]);
                continue;
            }
        };
        eprintln!(
            "  {:.3} s, {} iterations, {} clips, Gmean {:.4e}, stop {}",
            r.seconds, r.iterations, r.clips, r.g_mean, r.stop
        );
        let (peer, ratio) = row_targets(spec, &r, n, args.quick, &mut targets);
        table.push(vec![
            r.key.to_string(),
            n.to_string(),
            format!("{:.3}", r.seconds),
            r.iterations.to_string(),
            r.clips.to_string(),
            r.stop.clone(),
            format!("{:.4e}", r.g_mean),
            format!("{:.3e}", r.g_std),
            format!("{:.4e}", r.rel_error),
            peer,
            ratio,
        ]);
        outs.push(r);
    }
    let header: Vec<String> = [
        "row",
        "sites",
        "seconds",
        "iters",
        "clips",
        "stop",
        "Gmean",
        "Gstd",
        "rel. error",
        "peer",
        "ratio / note",
    ]
    .map(String::from)
    .to_vec();
    if !table.is_empty() {
        println!(
            "\nrandom initialisation + L-BFGS to ||g||/||X|| < 1e-10 (median of {} run(s)):\n",
            args.runs
        );
        print!("{}", markdown_table(&header, &table));
    }
    let out = harness::under_root(&root, &args.out);
    std::fs::create_dir_all(&out)?;
    geogram_report(&geogram_rows, args, &out, &mut targets)?;
    print!("{}", format_targets(&targets));
    for b in quiet.take_busy() {
        println!("note: {b}");
    }
    let json = serde_json::json!({ "rows": outs, "geogram": geogram_rows, "targets": targets });
    std::fs::write(out.join("cvt.json"), serde_json::to_string_pretty(&json)?)?;
    eprintln!("wrote {}", out.join("cvt.json").display());
    Ok(())
}

/// The surface file of a mesh row.
fn model_path(shape: Shape, root: &std::path::Path) -> PathBuf {
    match shape {
        Shape::Model(f) => root.join("../shared/models").join(f),
        Shape::Anchor(f) => root.join("../shared/anchors").join(f),
        Shape::Square | Shape::Star => unreachable!("geogram rows are meshes"),
    }
}

/// The targets of a thesis row; returns the table's peer and ratio columns.
fn row_targets(
    spec: &Spec,
    r: &RowOut,
    n: usize,
    quick: bool,
    targets: &mut Vec<TargetResult>,
) -> (String, String) {
    match spec.goal {
        Goal::Speed { thesis_s, speedup } => {
            let ratio = thesis_s / r.seconds;
            targets.push(harness::target_at_least(
                format!(
                    "{}: {speedup}x faster than thesis Table 4.7 ({thesis_s} s)",
                    spec.key
                ),
                (!quick).then_some(ratio),
                speedup,
            ));
            if let Some(&(_, g)) = BALL_QUALITY.iter().find(|(m, _)| {
                *m == n && matches!(spec.shape, Shape::Model(_)) && spec.how == How::Standard
            }) {
                targets.push(target(
                    format!(
                        "{}: Gmean <= {g:e} (thesis Table 4.6, random + L-BFGS)",
                        spec.key
                    ),
                    Some(r.g_mean),
                    g,
                ));
            }
            (format!("thesis {thesis_s} s"), format!("{ratio:.1}x"))
        }
        Goal::Quality { g_mean, table } => {
            targets.push(target(
                format!(
                    "{}: Gmean <= {g_mean:e} (thesis Table {table}, random + L-BFGS)",
                    spec.key
                ),
                (!quick).then_some(r.g_mean),
                g_mean,
            ));
            (format!("thesis Gmean {g_mean:.4e}"), "—".into())
        }
        Goal::Geogram => unreachable!("geogram rows are measured by bench_cvt_geogram"),
    }
}

/// The geogram side-by-side table, its targets and one PNG a row (`OUT/cvt-KEY.png`).
fn geogram_report(
    rows: &[bench_cvt_geogram::Row],
    args: &CvtArgs,
    out: &std::path::Path,
    targets: &mut Vec<TargetResult>,
) -> Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    let mut table = Vec::new();
    for r in rows {
        let png = bench_cvt_geogram::png_path(out, r.key);
        bench_cvt_geogram::curves_png(r, &png)?;
        eprintln!("wrote {}", png.display());
        let full = (!args.quick).then_some(());
        targets.push(target(
            format!(
                "{}: our time to geogram's final Gmean <= 0.2x geogram's total",
                r.key
            ),
            full.map(|_| r.ratio().unwrap_or(f64::INFINITY)),
            0.2,
        ));
        targets.push(target(
            format!("{}: our final Gmean <= geogram's", r.key),
            full.map(|_| r.ours_g_mean),
            r.geogram_g_mean,
        ));
        table.push(vec![
            r.key.to_string(),
            r.sites.to_string(),
            r.tets.to_string(),
            format!("{:.2}", r.geogram_seconds),
            format!("{:.5e}", r.geogram_g_mean),
            format!("{:.2}", r.ours_seconds),
            format!("{:.5e}", r.ours_g_mean),
            format!("{} ({})", r.last.ours_iterations, r.last.ours_stop),
            harness::fmt_s(r.ours_to_geogram),
            harness::fmt_ratio(r.ratio()),
            harness::fmt_s(r.geogram_to_ours),
        ]);
    }
    let header: Vec<String> = [
        "row",
        "sites",
        "geogram tets",
        "geogram s",
        "geogram final Gmean",
        "ours s",
        "ours final Gmean",
        "ours iterations (stop)",
        "ours to geogram's Gmean",
        "ratio to geogram's total",
        "geogram to ours",
    ]
    .map(String::from)
    .to_vec();
    println!(
        "\ngeogram's volumetric CVT (10 Lloyd + 300 L-BFGS, 2 threads) and ours (vcvt cvt's \
         default stop, from geogram's initial sampling), every iterate measured with our exact \
         clipper; median of {} run(s), seconds:\n",
        args.runs
    );
    print!("{}", markdown_table(&header, &table));
    let mut runs = Vec::new();
    for r in rows {
        for e in &r.each {
            runs.push(vec![
                r.key.to_string(),
                e.seed.to_string(),
                format!("{:.2}", e.geogram_seconds),
                format!("{:.5e}", e.geogram_g_mean),
                harness::fmt_s(e.ours_to_geogram),
                harness::fmt_ratio(e.ours_to_geogram.map(|t| t / e.geogram_seconds)),
                format!("{:.2}", e.ours_seconds),
                format!("{:.5e}", e.ours_g_mean),
            ]);
        }
    }
    let header: Vec<String> = [
        "row",
        "seed",
        "geogram s",
        "geogram final Gmean",
        "ours to it",
        "ratio",
        "ours s",
        "ours final Gmean",
    ]
    .map(String::from)
    .to_vec();
    println!("\neach run (both sides from geogram's sampling with this seed):\n");
    print!("{}", markdown_table(&header, &runs));
    Ok(())
}
