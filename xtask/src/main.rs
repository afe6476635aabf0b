//! Workspace automation: `cargo xtask bench delaunay` (ours against CGAL, side by side),
//! `cargo xtask bench clip` (clipped Voronoi cells against the thesis, geogram and
//! meshless_voronoi), `cargo xtask reproduce <chapter>` (the thesis experiments) and
//! `cargo xtask tidy` (the crate layering and the function length, see [`tidy`]).

mod bench;
mod bench_animate;
mod bench_clip;
mod bench_cvt;
mod bench_cvt_geogram;
mod bench_implicit;
mod bench_poisson;
// the Box shape, `surface_accuracy` and `check_mesh` are used by the tests only
#[allow(dead_code)]
mod cgal_mesh3;
mod ch5_data;
mod figures;
mod fuzz;
mod geogram;
mod harness;
mod measure;
mod points;
mod reproduce;
mod reproduce_ch3;
mod reproduce_ch4;
mod reproduce_ch4_run;
mod reproduce_ch5;
mod reproduce_ch6;
mod reproduce_ch6_clip;
mod reproduce_ch6_sim;
mod run_cache;
mod spread;
mod tidy;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Workspace automation for vcvt.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Benchmarks against the peer programs, on the same machine and the same inputs.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// Reproduce the experiments of one thesis chapter from `xtask/configs/<chapter>.ron`
    /// (implemented: ch3, ch4).
    Reproduce {
        /// ch3, ch4, ch5 or ch6
        chapter: String,
        /// Reduced sizes and runs (a check of the harness; ch4 writes to target/ then).
        #[arg(long)]
        quick: bool,
        /// Only this experiment (repeatable), e.g. table4_4.
        #[arg(long)]
        only: Vec<String>,
        /// Recompute every run instead of reading the run cache of earlier invocations of the
        /// same code (ch4 caches its seeded runs in target/reproduce-cache/ and, compact, in
        /// docs/results/ch4-runs/).
        #[arg(long)]
        fresh: bool,
    },
    /// Fuzz the readers and the clip (`fuzz/`): `cargo xtask fuzz [TARGET] --iters N`.
    Fuzz(fuzz::FuzzArgs),
    /// House rules beyond fmt and clippy: the crate layering of `docs/architecture.md` (fails
    /// on a violation) and the function length (warns).
    Tidy(tidy::TidyArgs),
}

#[derive(Debug, Subcommand)]
enum BenchWhat {
    /// 3D Delaunay: `vcvt delaunay` against CGAL's Delaunay_triangulation_3 (seq and TBB).
    Delaunay(bench::DelaunayArgs),
    /// Clipped Voronoi cells: `voronoi_clip::clip` on the thesis's Table 6.1 models (target:
    /// 100x its C++/CGAL times), against one geogram Lloyd iteration and meshless_voronoi.
    Clip(bench_clip::ClipArgs),
    /// CVT: random initialisation + L-BFGS on the shapes of thesis Table 4.7 (targets: 20x
    /// in 2D, 200x in 3D), Tables 4.4/4.6 quality, and geogram's volumetric CVT run side by
    /// side (built from ../shared/anchors/geogram on first use).
    Cvt(bench_cvt::CvtArgs),
    /// Implicit shapes: CVT1 / CVT2 clips and 10 Lloyd iterations at the site counts of thesis
    /// Table 5.4 (target: 50x faster), the gargoyle CVT, Figure 5.3's sharp features.
    Implicit(bench_implicit::ImplicitArgs),
    /// Shape animation (issue 18): each Fox frame's CVT (target 0.6 s a frame, thesis 6.27 s),
    /// the template's, and the tracking (target 1 s a frame, thesis 45 s).
    Animate(bench_animate::AnimateArgs),
    /// Screened Poisson reconstruction of the gargoyle: ours against Kazhdan's (geogram's
    /// PoissonReconstruction) at the same depth, times, distances and watertightness.
    Poisson(bench_poisson::PoissonArgs),
}

fn exit(r: harness::Result<()>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Bench {
            what: BenchWhat::Delaunay(args),
        } => exit(bench::delaunay(&args)),
        Cmd::Bench {
            what: BenchWhat::Clip(args),
        } => exit(bench_clip::clip(&args)),
        Cmd::Bench {
            what: BenchWhat::Cvt(args),
        } => exit(bench_cvt::cvt(&args)),
        Cmd::Bench {
            what: BenchWhat::Implicit(args),
        } => exit(bench_implicit::implicit(&args)),
        Cmd::Bench {
            what: BenchWhat::Animate(args),
        } => exit(bench_animate::animate(&args)),
        Cmd::Bench {
            what: BenchWhat::Poisson(args),
        } => exit(bench_poisson::poisson(&args)),
        Cmd::Reproduce {
            chapter,
            quick,
            only,
            fresh,
        } => exit(reproduce::reproduce(&chapter, quick, fresh, &only)),
        Cmd::Fuzz(args) => exit(fuzz::fuzz(&args)),
        Cmd::Tidy(args) => exit(tidy::tidy(&args)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_well_formed() {
        Cli::command().debug_assert();
        let c =
            Cli::try_parse_from(["xtask", "bench", "delaunay", "--quick", "--runs", "1"]).unwrap();
        match c.cmd {
            Cmd::Bench {
                what: BenchWhat::Delaunay(a),
            } => {
                assert!(a.quick);
                assert_eq!(a.runs, 1);
                assert_eq!(a.out, std::path::PathBuf::from("bench-out"));
            }
            other => panic!("parsed {other:?}"),
        }
        let c = Cli::try_parse_from([
            "xtask",
            "bench",
            "clip",
            "--quick",
            "--runs",
            "2",
            "--only",
            "ball",
            "--no-wait",
        ])
        .unwrap();
        match c.cmd {
            Cmd::Bench {
                what: BenchWhat::Clip(a),
            } => {
                assert!(a.quick && a.no_wait);
                assert_eq!(a.runs, 2);
                assert_eq!(a.only, ["ball"]);
                assert_eq!(a.out, std::path::PathBuf::from("bench-out"));
            }
            other => panic!("parsed {other:?}"),
        }
    }
}
