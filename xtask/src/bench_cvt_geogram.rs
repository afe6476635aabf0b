//! The geogram rows of `cargo xtask bench cvt` (issue 20, item 1): geogram's volumetric CVT
//! (its own tetrahedralisation of the surface, random sampling, 10 Lloyd + 300 L-BFGS
//! iterations, 2 threads; [`crate::geogram`]) and ours (`cvt_opt::lbfgs` with the default stop
//! rule of `vcvt cvt`, from geogram's initial sampling) run one after the other in the same
//! process, every recorded iterate of both measured with our exact clipper on the same surface
//! (Gmean, energy). Reports each side's total time and final Gmean, and the time each needs to
//! reach the other's final Gmean; draws both curves, Gmean against seconds, into one PNG.

use std::path::{Path, PathBuf};

use cvt_opt::{evaluate, lbfgs, Domain, Stop, Tessellated};
use serde::Serialize;
use voronoi_clip::mesh::{load_validated, TriMesh};
use voronoi_clip::MeshDomain;

use crate::geogram::{self, Job};
use crate::harness::{self, QuietWait, Result};

/// geogram's schedule (its `vorpalite` defaults for a volumetric CVT).
const LLOYD: usize = 10;
const NEWTON: usize = 300;
/// geogram's seed of the first run; run `r` uses `SEED + r` (both sides start from geogram's
/// sampling, so the medians are over different starts).
const SEED: u32 = 3;

/// One convergence curve: `(seconds, Gmean, energy)` per iterate.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Curve {
    pub points: Vec<(f64, f64, f64)>,
}

impl Curve {
    /// The first time the curve's Gmean is at most `g`.
    pub fn time_to(&self, g: f64) -> Option<f64> {
        self.points.iter().find(|p| p.1 <= g).map(|p| p.0)
    }
    /// The last point's seconds and Gmean.
    pub fn last(&self) -> (f64, f64) {
        self.points
            .last()
            .map_or((f64::NAN, f64::NAN), |p| (p.0, p.1))
    }
}

/// One run of both sides.
#[derive(Debug, Clone, Serialize)]
pub struct Pair {
    /// Tetrahedra of geogram's tetrahedralisation.
    pub tets: usize,
    pub geogram: Curve,
    /// geogram's own total (sampling + iterations), recording excluded.
    pub geogram_seconds: f64,
    pub ours: Curve,
    pub ours_iterations: usize,
    pub ours_clips: usize,
    pub ours_stop: String,
}

impl Pair {
    /// Our time to geogram's final Gmean.
    pub fn ours_to_geogram(&self) -> Option<f64> {
        self.ours.time_to(self.geogram.last().1)
    }
    /// geogram's time to our final Gmean.
    pub fn geogram_to_ours(&self) -> Option<f64> {
        self.geogram.time_to(self.ours.last().1)
    }
}

/// A row's result: the medians over the runs and the last run's curves.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub key: &'static str,
    pub mesh: String,
    pub sites: usize,
    pub tets: usize,
    pub runs: usize,
    pub geogram_seconds: f64,
    pub geogram_g_mean: f64,
    pub ours_seconds: f64,
    pub ours_g_mean: f64,
    /// Median over the runs (a run that never reached it counts as infinitely late; None when
    /// the median run never did).
    pub ours_to_geogram: Option<f64>,
    pub geogram_to_ours: Option<f64>,
    /// Each run: seed, geogram's seconds and final Gmean, ours to that Gmean (None: never),
    /// our seconds and final Gmean.
    pub each: Vec<RunSummary>,
    pub last: Pair,
}

/// One run of a row.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub seed: u32,
    pub geogram_seconds: f64,
    pub geogram_g_mean: f64,
    pub ours_to_geogram: Option<f64>,
    pub ours_seconds: f64,
    pub ours_g_mean: f64,
}

impl Row {
    /// Our time to geogram's final Gmean over geogram's total time.
    pub fn ratio(&self) -> Option<f64> {
        self.ours_to_geogram.map(|t| t / self.geogram_seconds)
    }
}

/// geogram's iterates measured with our clipper in `d`: `(seconds, Gmean, energy)` each.
fn measure(d: &dyn Domain, run: &geogram::Run) -> Result<Curve> {
    let mut points = Vec::with_capacity(run.iterates.len());
    for it in &run.iterates {
        let e =
            evaluate(d, &it.sites).map_err(|e| format!("geogram iterate {}: {e}", it.iteration))?;
        points.push((it.seconds, e.g_mean(d.dim()), e.energy));
    }
    Ok(Curve { points })
}

/// Ours from `x0`, the default stop rule of `vcvt cvt`, every iterate's Gmean and energy (from
/// the evaluation the optimiser does anyway: the same exact clipper).
fn ours(d: &dyn Domain, x0: &[f64]) -> Result<(Curve, cvt_opt::Outcome)> {
    let mut points = vec![];
    let out = lbfgs(d, x0, Stop::default(), |p| {
        points.push((p.seconds, p.g_mean, p.energy));
        true
    })?;
    Ok((Curve { points }, out))
}

/// One run of geogram then ours: geogram's iterates measured in a domain of `mesh`, ours in a
/// fresh one (no warm start carried over from the measurement, as for a user's run).
fn pair(mesh: &TriMesh, bin: &Path, job: Job<'_>, record: &Path, q: &QuietWait) -> Result<Pair> {
    q.wait("geogram");
    let run = geogram::run(bin, job, record)?;
    let x0 = run.iterates[0].sites.clone();
    let geogram = measure(&Tessellated::new(MeshDomain::new(mesh.clone(), 0)), &run)?;
    q.wait("ours");
    let (curve, out) = ours(&Tessellated::new(MeshDomain::new(mesh.clone(), 0)), &x0)?;
    Ok(Pair {
        tets: run.tets,
        geogram,
        geogram_seconds: run.seconds,
        ours: curve,
        ours_iterations: out.progress.iter,
        ours_clips: out.progress.evals,
        ours_stop: format!("{:?}", out.reason),
    })
}

/// The median of the runs' values, a run that never got there counted as infinitely late;
/// None when the median run never got there.
fn median_all(v: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = v.map(|x| x.unwrap_or(f64::INFINITY)).collect();
    harness::median(&v).filter(|m| m.is_finite())
}

/// Runs a row: `runs` pairs on `mesh` with `n` sites; the domain is our clipper on the same
/// surface geogram tetrahedralises.
pub fn row(key: &'static str, mesh: &Path, n: usize, runs: usize, q: &QuietWait) -> Result<Row> {
    let root = harness::workspace_root();
    let bin = geogram::ensure_driver(&root)?;
    let (tri, _) = load_validated(mesh).map_err(|e| format!("{}: {e}", mesh.display()))?;
    let mut job = Job {
        mesh,
        n,
        seed: SEED,
        lloyd: LLOYD,
        newton: NEWTON,
        threads: 2,
    };
    let record = root.join("bench-out").join(format!("geogram-{key}.bin"));
    std::fs::create_dir_all(root.join("bench-out"))?;
    let mut pairs = Vec::new();
    let mut each = Vec::new();
    let mut tets = 0;
    for r in 0..runs {
        eprintln!("  {key}: run {} of {runs} (geogram, then ours) ...", r + 1);
        job.seed = SEED + r as u32;
        let p = pair(&tri, &bin, job, &record, q)?;
        tets = p.tets;
        eprintln!(
            "    geogram {:.2} s to Gmean {:.5e}; ours {:.2} s to {:.5e}, at geogram's Gmean after {}",
            p.geogram_seconds,
            p.geogram.last().1,
            p.ours.last().0,
            p.ours.last().1,
            harness::fmt_s(p.ours_to_geogram())
        );
        each.push(RunSummary {
            seed: job.seed,
            geogram_seconds: p.geogram_seconds,
            geogram_g_mean: p.geogram.last().1,
            ours_to_geogram: p.ours_to_geogram(),
            ours_seconds: p.ours.last().0,
            ours_g_mean: p.ours.last().1,
        });
        pairs.push(p);
    }
    let _ = std::fs::remove_file(&record);
    let med = |f: &dyn Fn(&Pair) -> f64| harness::median(&pairs.iter().map(f).collect::<Vec<_>>());
    Ok(Row {
        key,
        mesh: mesh.display().to_string(),
        sites: n,
        tets,
        runs,
        geogram_seconds: med(&|p| p.geogram_seconds).expect("runs >= 1"),
        geogram_g_mean: med(&|p| p.geogram.last().1).expect("runs >= 1"),
        ours_seconds: med(&|p| p.ours.last().0).expect("runs >= 1"),
        ours_g_mean: med(&|p| p.ours.last().1).expect("runs >= 1"),
        ours_to_geogram: median_all(pairs.iter().map(Pair::ours_to_geogram)),
        geogram_to_ours: median_all(pairs.iter().map(Pair::geogram_to_ours)),
        each,
        last: pairs.pop().expect("runs >= 1"),
    })
}

/// Both curves of `row` (Gmean against seconds) into `png`, each side's final Gmean as a
/// reference line.
pub fn curves_png(row: &Row, png: &Path) -> Result<()> {
    use cvt_render::curves::{CurvePlot, Series};
    let g: Vec<(f64, f64)> = row.last.geogram.points.iter().map(|p| (p.0, p.1)).collect();
    let o: Vec<(f64, f64)> = row.last.ours.points.iter().map(|p| (p.0, p.1)).collect();
    // the first iterates (random sites, Gmean ~0.1) would flatten the converged part
    let cap = 1.04 * row.geogram_g_mean.max(row.ours_g_mean);
    let clip = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        v.iter().map(|&(s, gm)| (s, gm.min(cap))).collect()
    };
    let (g, o) = (clip(&g), clip(&o));
    let title = format!(
        "{} sites in {}: Gmean against seconds (our exact clipper on both)",
        row.sites,
        Path::new(&row.mesh)
            .file_name()
            .map_or(row.mesh.clone(), |f| f.to_string_lossy().into_owned())
    );
    let series = [
        Series {
            name: "geogram (10 Lloyd + 300 L-BFGS)",
            points: &g,
        },
        Series {
            name: "ours (vcvt cvt default)",
            points: &o,
        },
    ];
    let references = [
        ("geogram final", row.geogram_g_mean),
        ("ours final", row.ours_g_mean),
    ];
    crate::figures::curves_png(
        &CurvePlot {
            title: &title,
            x_desc: "seconds",
            y_desc: "Gmean",
            series: &series,
            references: &references,
            log_y: false,
        },
        png,
    )
}

/// Where the PNG of `row` goes.
pub fn png_path(out: &Path, key: &str) -> PathBuf {
    out.join(format!("cvt-{key}.png"))
}
