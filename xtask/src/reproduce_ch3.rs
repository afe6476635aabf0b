//! The CVT experiments of thesis chapter 3 for `cargo xtask reproduce ch3`: the 2D examples of
//! Table 3.2 / Figure 3.6, the 3D tessellation with its histogram of Figure 3.7, and
//! Algorithm 1 (a CVT stopped by its relative error to the optimal energy E_m, eq. 3.5) in 2D
//! (Figure 3.8) and 3D (Figure 3.9). Pictures go next to the markdown (`docs/results/ch3/`,
//! `--quick`: `target/reproduce/ch3/`).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use cvt_opt::{initial_sites, lbfgs, lloyd, GradStop, Init, Stop};
use regularity::{Criteria, Dim};
use serde::Deserialize;

use crate::figures::{self, Shape};
use crate::harness::Result;
use crate::spread;

/// One tessellation of Table 3.2.
#[derive(Debug, Deserialize)]
pub struct Example {
    label: String,
    shape: String,
    sites: usize,
    /// `lloyd` (with `iterations`) or `lbfgs` (to `||g||/||X|| < 1e-10`), from random sites.
    method: String,
    #[serde(default)]
    iterations: usize,
    seed: u64,
    /// The thesis's row: Gmax, Gmean, Gmedian (x1e-2), Grmse (x1e-3).
    thesis: Vec<f64>,
}

/// One run of Algorithm 1.
#[derive(Debug, Deserialize)]
pub struct Algorithm1 {
    name: String,
    title: String,
    shape: String,
    sites: usize,
    quick_sites: usize,
    /// The relative errors to stop at, in decreasing order.
    errors: Vec<f64>,
    seed: u64,
}

/// The chapter 3 CVT part of `xtask/configs/ch3.ron`.
#[derive(Debug, Deserialize)]
pub struct Ch3Cvt {
    examples: Vec<Example>,
    /// Figure 3.7: a 3D tessellation with its histogram (shape, sites, quick sites).
    histogram_3d: (String, usize, usize),
    algorithm1: Vec<Algorithm1>,
}

const STOP: Stop = Stop {
    max_iters: 100_000,
    grad: GradStop::Thesis(cvt_opt::THESIS_TOL),
    rel_error: None,
};

/// Runs the CVT experiments and appends their sections to `md`; pictures under `fig_dir`,
/// linked relative to `md_dir`.
pub fn run(
    cfg: &Ch3Cvt,
    quick: bool,
    md_dir: &Path,
    fig_dir: &Path,
    md: &mut String,
) -> Result<Vec<String>> {
    let mut notes = Vec::new();
    table_3_2(cfg, md_dir, fig_dir, md, &mut notes)?;
    figure_3_7(cfg, quick, md_dir, fig_dir, md, &mut notes)?;
    for a in &cfg.algorithm1 {
        algorithm_1(a, quick, md_dir, fig_dir, md, &mut notes)?;
    }
    Ok(notes)
}

/// Table 3.2 / Figure 3.6: the 2D tessellations beside the thesis's rows.
fn table_3_2(
    cfg: &Ch3Cvt,
    md_dir: &Path,
    fig_dir: &Path,
    md: &mut String,
    notes: &mut Vec<String>,
) -> Result<()> {
    writeln!(md, "\n## Table 3.2 and Figure 3.6: 2D tessellations\n")?;
    writeln!(md, "The thesis does not say how its four tessellations were made; ours are named in the table (random sites, seeded; `lbfgs` runs to `||g||/||X|| < 1e-10`). Ours / thesis: Gmax, Gmean, Gmedian ×1e-2; our printed-formula Grmse and our Gstd ×1e-3 beside the thesis's \"Grmse\" (which of the two the thesis printed: below the table).\n")?;
    writeln!(md, "| | shape | sites | how | Gmax | Gmean | Gmedian | Grmse (ours, printed formula) | Gstd (ours) | thesis \"Grmse\" |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|")?;
    let mut pics = Vec::new();
    let mut fits = Vec::new();
    for e in &cfg.examples {
        let Some(shape) = Shape::named(&e.shape, notes)? else {
            continue;
        };
        let d = shape.domain();
        let x = initial_sites(d.as_ref(), e.sites, Init::Random, e.seed)?.sites;
        let (sites, how) = match e.method.as_str() {
            "lloyd" => (
                lloyd(d.as_ref(), &x, Stop::iterations(e.iterations), |_| true)?.sites,
                format!("random, {} Lloyd iterations", e.iterations),
            ),
            "lbfgs" => (
                lbfgs(d.as_ref(), &x, STOP, |_| true)?.sites,
                "random + L-BFGS".to_string(),
            ),
            o => return Err(format!("ch3.ron: unknown method {o:?}").into()),
        };
        let title = format!("{} {} {} sites, {how}", e.label, e.shape, e.sites);
        let png = fig_dir.join(format!("table3_2-{}.png", e.label.trim_matches(['(', ')'])));
        let (gs, _) = figures::tessellation_png(&shape, &sites, &title, &png)?;
        let c = Criteria::of(&gs, shape.dim()).ok_or("no cell")?;
        let th = |k: usize| e.thesis.get(k).map_or("–".into(), |v| format!("{v:.3}"));
        writeln!(
            md,
            "| {} | {} | {} | {how} | {:.3} / {} | {:.3} / {} | {:.3} / {} | {:.3} | {:.3} | {} |",
            e.label,
            e.shape,
            e.sites,
            c.g_max * 100.0,
            th(0),
            c.g_mean * 100.0,
            th(1),
            c.g_median * 100.0,
            th(2),
            c.g_rmse * 1000.0,
            c.g_std * 1000.0,
            th(3),
        )?;
        fits.extend(spread::Fit::of_row(
            e.label.clone(),
            &e.thesis,
            1e-3,
            (c.g_rmse, c.g_std),
            false,
        ));
        pics.push(format!("![{title}]({})", figures::link(md_dir, &png)));
    }
    let d = spread::decide(&fits, Dim::Two.g_optimal(), 1e-5, 1e-6);
    writeln!(
        md,
        "\nThe thesis's \"Grmse\" here is **{}**: {}.\n",
        d.spread, d.why
    )?;
    for p in pics {
        writeln!(md, "{p}\n")?;
    }
    Ok(())
}

/// Figure 3.7: a 3D tessellation and its histogram of G.
fn figure_3_7(
    cfg: &Ch3Cvt,
    quick: bool,
    md_dir: &Path,
    fig_dir: &Path,
    md: &mut String,
    notes: &mut Vec<String>,
) -> Result<()> {
    let (name, n_full, n_quick) = &cfg.histogram_3d;
    let n = if quick { *n_quick } else { *n_full };
    if let Some(shape) = Shape::named(name, notes)? {
        let d = shape.domain();
        let t0 = Instant::now();
        let x = initial_sites(d.as_ref(), n, Init::Random, 0)?.sites;
        let out = lbfgs(d.as_ref(), &x, STOP, |_| true)?;
        let secs = t0.elapsed().as_secs_f64();
        let title = format!("{name}, {n} sites, random + L-BFGS");
        let png = fig_dir.join("fig3_7.png");
        let hist = fig_dir.join("fig3_7-hist.png");
        let (gs, bd) = figures::tessellation_png(&shape, &out.sites, &title, &png)?;
        figures::histogram_png(&gs, &bd, shape.dim(), &hist)?;
        writeln!(
            md,
            "\n## Figure 3.7: a 3D tessellation and its histogram of G ({name}, {n} sites)\n"
        )?;
        writeln!(md, "Random + L-BFGS to `||g||/||X|| < 1e-10`, {} iterations, {secs:.2} s; the cut shows the cells whose centroid lies below the middle plane.\n", out.progress.iter)?;
        writeln!(
            md,
            "![{title}]({}) ![histogram of G]({})\n",
            figures::link(md_dir, &png),
            figures::link(md_dir, &hist)
        )?;
    }
    Ok(())
}

/// One run of Algorithm 1: L-BFGS from random sites to each target error in turn.
fn algorithm_1(
    a: &Algorithm1,
    quick: bool,
    md_dir: &Path,
    fig_dir: &Path,
    md: &mut String,
    notes: &mut Vec<String>,
) -> Result<()> {
    let n = if quick { a.quick_sites } else { a.sites };
    let Some(shape) = Shape::named(&a.shape, notes)? else {
        return Ok(());
    };
    let d = shape.domain();
    let dim = shape.dim();
    eprintln!("{}: {n} sites", a.title);
    writeln!(
        md,
        "\n## {} ({n} sites{})\n",
        a.title,
        if quick { ", --quick" } else { "" }
    )?;
    writeln!(md, "Algorithm 1: random sites (seed {}), then L-BFGS iterations while `Error(X) = (E - E_m) / E_m` exceeds the target (E_m of eq. 3.5 for the sites obtained); each target continues from the previous one. Gmax, Gmean, Gmedian ×1e-2, Gstd ×1e-3.\n", a.seed)?;
    writeln!(md, "| target Error | reached Error | iterations (total) | seconds (total) | Gmax | Gmean | Gmedian | Gstd |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    let t0 = Instant::now();
    let mut x = initial_sites(d.as_ref(), n, Init::Random, a.seed)?.sites;
    let mut iters = 0;
    let mut pics = Vec::new();
    for &e in &a.errors {
        let out = lbfgs(
            d.as_ref(),
            &x,
            Stop {
                max_iters: 100_000,
                grad: GradStop::Thesis(cvt_opt::THESIS_TOL),
                rel_error: Some(e),
            },
            |_| true,
        )?;
        iters += out.progress.iter;
        x = out.sites;
        let title = format!(
            "{} {n} sites, Error(X) = {:.4}",
            a.shape, out.progress.rel_error
        );
        let png = fig_dir.join(format!("{}-error{e}.png", a.name));
        let (gs, _) = figures::tessellation_png(&shape, &x, &title, &png)?;
        let c = Criteria::of(&gs, dim).ok_or("no cell")?;
        writeln!(
            md,
            "| {e} | {:.4} | {iters} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} |",
            out.progress.rel_error,
            t0.elapsed().as_secs_f64(),
            c.g_max * 100.0,
            c.g_mean * 100.0,
            c.g_median * 100.0,
            c.g_std * 1000.0
        )?;
        if out.progress.rel_error > e {
            notes.push(format!(
                "{}: Error {e} was not reached ({:?} at Error {:.4})",
                a.name, out.reason, out.progress.rel_error
            ));
        }
        pics.push(format!("![{title}]({})", figures::link(md_dir, &png)));
    }
    writeln!(md)?;
    for p in pics {
        writeln!(md, "{p}\n")?;
    }
    Ok(())
}
