//! `cargo xtask reproduce ch4 [--quick] [--only NAME]`: thesis chapter 4 from
//! `xtask/configs/ch4.ron`, our numbers beside the thesis's, the claims of 4.2 checked, and the
//! figures as PNG files, written to `docs/results/ch4.md` and `docs/results/ch4/` (`--quick`:
//! `target/reproduce/ch4/`).
//!
//! - Tables 4.4-4.6 (regularity by method) with Figures 4.5-4.7 (each method's tessellation,
//!   2D with its G histogram);
//! - Tables 4.1 and 4.2 (the levels of a hierarchy: sites after each subdivision, sites added
//!   in boundary cells, criteria) with Figure 4.4 (the levels' tessellations);
//! - Table 4.3 (the number of subdivisions);
//! - Table 4.7 (times, standard against hierarchical);
//! - Figure 4.10 (Gmean and energy against the L-BFGS iterations);
//! - Figures 4.8 and 4.9 (larger models from `../shared/models`, skipped with a note when
//!   absent).
//!
//! Random methods run `runs` seeds; the run whose Gmean is the median is reported (the thesis
//! takes the median of 10 random runs) with the median time. Energies are compared as ratios
//! to the table's first method, since the thesis's absolute energies depend on its (unstated)
//! scale.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use cvt_opt::Domain;
use cvt_render::curves::{CurvePlot, Series};
use hier_cvt::{hierarchical, HierOptions, Start, TopUp};
use regularity::Criteria;
use serde::{Deserialize, Serialize};

use crate::reproduce_ch4_run::{run_method, Params, RunOut, STOP};
use crate::run_cache::RunCache;

use crate::figures::{self, Shape};
use crate::harness::{workspace_root, Result};
use crate::spread::{self, Spread};

#[derive(Debug, Deserialize)]
struct Config {
    runs: usize,
    quick_runs: usize,
    perturbations: usize,
    quick_perturbations: usize,
    lattice_levels: u32,
    tables: Vec<TableCfg>,
    #[serde(default)]
    levels: Vec<LevelsCfg>,
    subdivisions: Option<SubdivCfg>,
    times: Option<TimesCfg>,
    convergence: Option<ConvCfg>,
    #[serde(default)]
    models: Vec<ModelCfg>,
}

#[derive(Debug, Deserialize)]
struct TableCfg {
    name: String,
    title: String,
    shape: String,
    sites: usize,
    quick_sites: usize,
    methods: Vec<String>,
    labels: Vec<String>,
    /// Per method: Gmax, Gmean, Gmedian (x1e-2), Grmse (x1e-3), energy (thesis units).
    thesis: Vec<Vec<f64>>,
    /// The thesis's figure of these tessellations.
    figure: String,
}

/// One hierarchy shown level by level (Tables 4.1, 4.2; Figure 4.4).
#[derive(Debug, Deserialize)]
struct LevelsCfg {
    name: String,
    title: String,
    figure: String,
    shape: String,
    sites: usize,
    quick_sites: usize,
    subdivisions: u32,
    /// "random" or "lattice".
    start: String,
    seed: u64,
    /// Draw every level (Figure 4.4).
    pictures: bool,
    /// The thesis's Table 4.1 row: k_0, then (k_i, b_i - k_i) for i = 1..s.
    thesis_counts: Vec<usize>,
    /// The thesis's Table 4.2 per level: Gmax, Gmean, Gmedian (x1e-2), Grmse (x1e-3).
    #[serde(default)]
    thesis_criteria: Vec<Vec<f64>>,
}

/// Table 4.3: the number of subdivisions.
#[derive(Debug, Deserialize)]
struct SubdivCfg {
    name: String,
    title: String,
    shape: String,
    sites: usize,
    quick_sites: usize,
    s: Vec<u32>,
    /// Per s: Gmax, Gmean, Gmedian (x1e-2), Grmse (x1e-4).
    thesis: Vec<Vec<f64>>,
}

/// Table 4.7: times.
#[derive(Debug, Deserialize)]
struct TimesCfg {
    name: String,
    title: String,
    /// Subdivisions of the hierarchical rows (the thesis: 4, capped by `floor(log_a n)`).
    subdivisions: u32,
    rows: Vec<TimeRow>,
}

#[derive(Debug, Deserialize)]
struct TimeRow {
    shape: String,
    sites: usize,
    /// `None`: skipped by `--quick`.
    quick_sites: Option<usize>,
    /// Runs of each method (default: the config's `runs`).
    #[serde(default)]
    runs: Option<usize>,
    thesis_standard: f64,
    thesis_hier: f64,
}

/// Figure 4.10: convergence curves.
#[derive(Debug, Deserialize)]
struct ConvCfg {
    name: String,
    title: String,
    shape: String,
    sites: usize,
    quick_sites: usize,
    methods: Vec<String>,
}

/// Figures 4.8, 4.9: larger models.
#[derive(Debug, Deserialize)]
struct ModelCfg {
    name: String,
    title: String,
    model: String,
    sites: usize,
    /// `None`: skipped by `--quick`.
    quick_sites: Option<usize>,
    methods: Vec<String>,
    /// Subdivisions of the hierarchical methods (default: the most, or `lattice_levels`).
    subdivisions: Option<u32>,
    /// Draw every level of the (first) hierarchical method (Figure 4.8).
    level_pictures: bool,
}

/// One method's result.
#[derive(Debug, Clone, Serialize)]
struct MethodOut {
    method: String,
    label: String,
    sites: usize,
    g_max: f64,
    g_mean: f64,
    g_median: f64,
    g_rmse: f64,
    g_std: f64,
    energy: f64,
    rel_error: f64,
    seconds: f64,
    clips: usize,
    runs: usize,
}

/// One run of `method` on `shape` with `seed`, from the run cache when this code ran it before.
fn cached_run(
    ctx: &mut Ctx<'_>,
    shape: &str,
    d: &dyn Domain,
    method: &str,
    n: usize,
    seed: u64,
    subdivisions: Option<u32>,
) -> Result<RunOut> {
    let p = ctx.params();
    let key = ctx.run_key(shape, method, n, seed, subdivisions);
    ctx.cache.get_or_run(&key, RunOut::compact, || {
        run_method(d, method, n, seed, p, subdivisions)
    })
}

/// `runs` seeded runs of `method`; the run of median Gmean, with the median time of all runs.
fn median_run(
    ctx: &mut Ctx<'_>,
    shape: &str,
    d: &dyn Domain,
    method: &str,
    n: usize,
    runs: usize,
    subdivisions: Option<u32>,
) -> Result<RunOut> {
    let mut rs = Vec::new();
    for r in 0..runs.max(1) {
        rs.push(cached_run(
            ctx,
            shape,
            d,
            method,
            n,
            r as u64,
            subdivisions,
        )?);
    }
    let secs: Vec<f64> = rs.iter().map(|r| r.seconds).collect();
    rs.sort_by(|a, b| a.criteria.g_mean.total_cmp(&b.criteria.g_mean));
    let k = rs.len() / 2;
    let mut out = rs.swap_remove(k);
    out.seconds = crate::harness::median(&secs).unwrap_or(f64::NAN);
    Ok(out)
}

/// One level of a hierarchy: (level, sites, criteria).
type LevelRow = (usize, usize, Option<Criteria>);

/// Everything measured, for the claims.
#[derive(Default)]
struct Measured {
    tables: Vec<(String, Vec<MethodOut>)>,
    /// Per table (Tables 4.4-4.6 by name, Table 4.2's hierarchies, "table4_3"): the spread of
    /// G the thesis printed as "Grmse" there ([`spread::decide`]).
    spreads: Vec<(String, Spread)>,
    /// Per hierarchy of Table 4.2 (one with the thesis's criteria): its name and (level,
    /// sites, criteria).
    levels: Vec<(String, Vec<LevelRow>)>,
    /// Table 4.3: (s, criteria).
    subdivisions: Vec<(u32, Criteria)>,
    /// Table 4.7: (shape, sites, dimension, standard s, hierarchical s, thesis standard,
    /// thesis hierarchical).
    times: Vec<(String, usize, u32, f64, f64, f64, f64)>,
    /// Figure 4.10: (method, iterations, final Gmean, final energy, iterations to come within
    /// 1e-4 relative of the final energy).
    convergence: Vec<(String, usize, f64, f64, usize)>,
}

/// The context shared by the sections.
struct Ctx<'a> {
    cfg: &'a Config,
    quick: bool,
    runs: usize,
    /// The markdown file's folder (links are relative to it).
    md_dir: PathBuf,
    /// The figures' folder.
    fig_dir: PathBuf,
    notes: Vec<String>,
    /// Seeded runs already computed by this code (disabled by `--quick` and `--fresh`).
    cache: RunCache,
    /// The last run recomputed for its pictures (its key and whole result).
    whole: Option<(String, RunOut)>,
}

/// Where a picture's sites come from.
enum Sites<'a> {
    /// Sites at hand (a run that is not cached).
    Here(&'a [f64]),
    /// A cached run's (its final sites or one level's).
    Run(RunRef<'a>),
}

/// A cached run, with what it takes to recompute it.
struct RunRef<'a> {
    r: &'a RunOut,
    key: String,
    /// The hierarchy level whose sites are drawn (`None`: the final sites).
    level: Option<usize>,
    d: &'a dyn Domain,
    method: &'a str,
    n: usize,
    subdivisions: Option<u32>,
}

impl Ctx<'_> {
    /// The configuration every run depends on beyond method, size and seed.
    fn params(&self) -> Params {
        Params {
            perturbations: if self.quick {
                self.cfg.quick_perturbations
            } else {
                self.cfg.perturbations
            },
            lattice_levels: self.cfg.lattice_levels,
        }
    }

    /// The run cache's key of one run.
    fn run_key(&self, shape: &str, method: &str, n: usize, seed: u64, sub: Option<u32>) -> String {
        let p = self.params();
        let sub = sub.map_or("default".to_string(), |s| s.to_string());
        format!(
            "{shape}-{method}-n{n}-seed{seed}-sub{sub}-mc{}-lat{}",
            p.perturbations, p.lattice_levels
        )
    }

    /// The sites `src` names: a cached run's own when the cache kept them (borrowed), else
    /// recomputed (same code, same seed) and checked against the cached result.
    fn sites_of<'a>(&mut self, src: &Sites<'a>) -> Result<Cow<'a, [f64]>> {
        let run = match src {
            Sites::Here(s) => return Ok(Cow::Borrowed(s)),
            Sites::Run(run) => run,
        };
        if run.r.has_sites() {
            return Ok(Cow::Borrowed(sites_in(run.r, run.level)));
        }
        let whole = self.rerun(run)?;
        Ok(Cow::Owned(sites_in(&whole, run.level).to_vec()))
    }

    /// `run` recomputed for its pictures (the cache kept it without its sites); a result that
    /// differs from the cached one is said on the page.
    fn rerun(&mut self, run: &RunRef<'_>) -> Result<RunOut> {
        if let Some((k, w)) = &self.whole {
            if *k == run.key {
                return Ok(w.clone());
            }
        }
        eprintln!(
            "  re-running {} for its picture (cached without its sites)",
            run.key
        );
        let p = self.params();
        let w = run_method(run.d, run.method, run.n, run.r.seed, p, run.subdivisions)?;
        let (a, b) = (w.criteria.g_mean, run.r.criteria.g_mean);
        if a.to_bits() != b.to_bits() {
            self.notes.push(format!(
                "the picture of run {} is drawn from a re-run that did not repeat the cached result bit for bit (Gmean {a:.9e} against {b:.9e})",
                run.key
            ));
        }
        self.whole = Some((run.key.clone(), w.clone()));
        Ok(w)
    }

    /// Draws `src`'s sites in `shape` to `<fig_dir>/<file>.png` (and the G histogram to
    /// `<file>-hist.png` when `hist`), returning the markdown image links. With the run cache,
    /// the pictures are drawn into the kept layer's `pictures/` (copied to `fig_dir` when the
    /// chapter is complete) beside the key of the run they show, and a cached run's picture
    /// that is there already is not drawn again.
    fn picture(
        &mut self,
        shape: &Shape,
        src: Sites<'_>,
        title: &str,
        file: &str,
        hist: bool,
    ) -> Result<String> {
        let png_name = format!("{file}.png");
        let hist_name = format!("{file}-hist.png");
        let mut md = format!(
            "![{title}]({})",
            figures::link(&self.md_dir, &self.fig_dir.join(&png_name))
        );
        if hist {
            md += &format!(
                " ![G histogram of {title}]({})",
                figures::link(&self.md_dir, &self.fig_dir.join(&hist_name))
            );
        }
        let into = self
            .cache
            .kept_dir()
            .map_or(self.fig_dir.clone(), |k| k.join("pictures"));
        let (png, h) = (into.join(&png_name), into.join(&hist_name));
        let stamp_file = into.join(format!("{file}.key"));
        let stamp = match &src {
            Sites::Run(r) => format!("{} level {:?} {title} hist {hist}", r.key, r.level),
            Sites::Here(_) => String::new(),
        };
        let drawn = !stamp.is_empty()
            && std::fs::read_to_string(&stamp_file).is_ok_and(|s| s == stamp)
            && png.exists()
            && (!hist || h.exists());
        if drawn {
            return Ok(md);
        }
        let sites = self.sites_of(&src)?;
        std::fs::create_dir_all(&into)?;
        let (gs, bd) = figures::tessellation_png(shape, &sites, title, &png)?;
        if hist {
            figures::histogram_png(&gs, &bd, shape.dim(), &h)?;
        }
        if self.cache.kept_dir().is_some() {
            std::fs::write(&stamp_file, &stamp)?;
        }
        Ok(md)
    }

    /// Copies the pictures drawn into the run cache's kept layer to the figures' folder.
    fn publish_pictures(&self) -> Result<()> {
        let Some(k) = self.cache.kept_dir() else {
            return Ok(());
        };
        let from = k.join("pictures");
        std::fs::create_dir_all(&self.fig_dir)?;
        for e in std::fs::read_dir(&from).into_iter().flatten().flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "png") {
                std::fs::copy(&p, self.fig_dir.join(e.file_name()))
                    .map_err(|err| format!("{}: {err}", p.display()))?;
            }
        }
        Ok(())
    }
}

/// The final sites of `r`, or those of its hierarchy level `level` (none when it has no such
/// level).
fn sites_in(r: &RunOut, level: Option<usize>) -> &[f64] {
    match level {
        Some(i) => r.levels.get(i).map_or(&[], |l| l.sites.as_slice()),
        None => &r.sites,
    }
}

fn selected(only: &[String], name: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o.eq_ignore_ascii_case(name))
}

/// Tables 4.4-4.6 with their figures.
fn method_table(
    ctx: &mut Ctx<'_>,
    t: &TableCfg,
    md: &mut String,
    got: &mut Measured,
) -> Result<()> {
    if t.methods.len() != t.labels.len()
        || t.methods.len() != t.thesis.len()
        || t.thesis.iter().any(|r| r.len() != 5)
    {
        return Err(format!(
            "ch4.ron: {}: methods, labels and thesis rows (5 numbers each) differ in length",
            t.name
        )
        .into());
    }
    let n = if ctx.quick { t.quick_sites } else { t.sites };
    let Some(shape) = Shape::named(&t.shape, &mut ctx.notes)? else {
        return Ok(());
    };
    let d = shape.domain();
    eprintln!("{}: {n} sites", t.title);
    let mut outs = Vec::new();
    let mut pics = Vec::new();
    for (k, method) in t.methods.iter().enumerate() {
        let runs = ctx.runs;
        let r = median_run(ctx, &t.shape, d.as_ref(), method, n, runs, None)?;
        let c = r.criteria;
        let o = MethodOut {
            method: method.clone(),
            label: t.labels[k].clone(),
            sites: r.n,
            g_max: c.g_max,
            g_mean: c.g_mean,
            g_median: c.g_median,
            g_rmse: c.g_rmse,
            g_std: c.g_std,
            energy: r.energy,
            rel_error: r.rel_error,
            seconds: r.seconds,
            clips: r.clips,
            runs: ctx.runs,
        };
        eprintln!(
            "  {} {method}: Gmean {:.4e}, {:.2} s (median of {})",
            o.label, o.g_mean, o.seconds, ctx.runs
        );
        let title = format!("{} {method}, {} sites", o.label, r.n);
        let file = format!("{}-{}", t.name, method);
        let key = ctx.run_key(&t.shape, method, n, r.seed, None);
        let src = Sites::Run(RunRef {
            r: &r,
            key,
            level: None,
            d: d.as_ref(),
            method,
            n,
            subdivisions: None,
        });
        pics.push(ctx.picture(&shape, src, &title, &file, shape.dim().m() == 2)?);
        outs.push(o);
    }
    writeln!(
        md,
        "\n## {} ({n} sites{})\n",
        t.title,
        if ctx.quick { ", --quick" } else { "" }
    )?;
    writeln!(md, "Ours / thesis. Gmax, Gmean, Gmedian ×1e-2; our printed-formula Grmse and our Gstd ×1e-3 beside the thesis's \"Grmse\" (which of the two the thesis printed: below the table); energy as the ratio to method {} (the thesis's absolute energies are in its own scale); seconds as measured on the machine that ran each seed (the page header names them), median of {} run(s).\n", outs[0].label, ctx.runs)?;
    writeln!(md, "| | method | sites | Gmax | Gmean | Gmedian | Grmse (ours, printed formula) | Gstd (ours) | thesis \"Grmse\" | E / E(first) | rel. error to E_m | seconds |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|")?;
    let (e0, th0) = (outs[0].energy, t.thesis[0][4]);
    for (o, th) in outs.iter().zip(&t.thesis) {
        writeln!(
            md,
            "| {} | {} | {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} | {:.3} | {:.3} | {:.5} / {:.5} | {:.4e} | {:.2} |",
            o.label, o.method, o.sites,
            o.g_max * 100.0, th[0],
            o.g_mean * 100.0, th[1],
            o.g_median * 100.0, th[2],
            o.g_rmse * 1000.0,
            o.g_std * 1000.0, th[3],
            o.energy / e0, th[4] / th0,
            o.rel_error, o.seconds
        )?;
    }
    writeln!(
        md,
        "\n{} with our numbers (the median run of each method; G colour-coded from blue, regular, to red{}):\n",
        t.figure,
        if shape.dim().m() == 3 {
            "; a cut: the cells whose centroid lies below the middle plane z = const, seen from above"
        } else {
            ""
        }
    )?;
    for p in pics {
        writeln!(md, "{p}\n")?;
    }
    let fits: Vec<spread::Fit> = outs
        .iter()
        .zip(&t.thesis)
        .filter_map(|(o, th)| {
            let det = matches!(o.method.as_str(), "lattice" | "hier-lattice");
            spread::Fit::of_row(o.label.clone(), th, 1e-3, (o.g_rmse, o.g_std), det)
        })
        .collect();
    decided(&t.name, &fits, shape.dim().g_optimal(), 1e-6, md, got)?;
    got.tables.push((t.name.clone(), outs));
    Ok(())
}

/// Tables 4.1 and 4.2 and Figure 4.4: one hierarchy, level by level.
fn levels_section(
    ctx: &mut Ctx<'_>,
    l: &LevelsCfg,
    md: &mut String,
    got: &mut Measured,
) -> Result<()> {
    let n = if ctx.quick { l.quick_sites } else { l.sites };
    let Some(shape) = Shape::named(&l.shape, &mut ctx.notes)? else {
        return Ok(());
    };
    let d = shape.domain();
    let start = match l.start.as_str() {
        "random" => Start::Random,
        "lattice" => Start::Lattice,
        o => return Err(format!("ch4.ron: {}: unknown start {o:?}", l.name).into()),
    };
    eprintln!("{}: {n} sites", l.title);
    let t0 = Instant::now();
    let h = hierarchical(
        d.as_ref(),
        n,
        HierOptions {
            subdivisions: l.subdivisions,
            start,
            seed: l.seed,
            coarse: STOP,
            last: STOP,
            top_up: TopUp::Largest,
        },
        |_, _| true,
    )?;
    let secs = t0.elapsed().as_secs_f64();
    writeln!(
        md,
        "\n## {} ({n} sites, s = {}, {} start, seed {}{})\n",
        l.title,
        h.subdivisions,
        l.start,
        l.seed,
        if ctx.quick { ", --quick" } else { "" }
    )?;
    writeln!(md, "Table 4.1 columns (ours / thesis) and Table 4.2 criteria per level (ours / thesis; Gmax, Gmean, Gmedian ×1e-2, our Gstd and printed-formula Grmse ×1e-3, the thesis's \"Grmse\" beside the one it matches: below the table). k_i counts the sites after the i-th subdivision (the previous sites plus the Delaunay-edge midpoints inside the shape), b_i - k_i the sites added in distinct boundary cells. {secs:.2} s in all.\n")?;
    writeln!(md, "| level | b_i | k_i | b_i - k_i | midpoints outside | iterations | Gmax | Gmean | Gmedian | Gstd (ours) | Grmse (ours, printed formula) | thesis \"Grmse\" | seconds |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|")?;
    let th_count = |i: usize| -> (String, String) {
        let tc = &l.thesis_counts;
        if i == 0 {
            (tc.first().map_or("–".into(), |k| k.to_string()), "–".into())
        } else {
            (
                tc.get(2 * i - 1).map_or("–".into(), |k| k.to_string()),
                tc.get(2 * i).map_or("–".into(), |k| k.to_string()),
            )
        }
    };
    let mut rec = Vec::new();
    let mut pics = Vec::new();
    for lv in &h.levels {
        let (tk, ta) = th_count(lv.level);
        let th = l.thesis_criteria.get(lv.level);
        let pair = |ours: Option<f64>, k: usize, scale: f64| -> String {
            let o = ours.map_or("–".into(), |v| format!("{:.3}", v * scale));
            match th {
                Some(t) if t.len() > k => format!("{o} / {:.3}", t[k]),
                _ => o,
            }
        };
        let c = lv.criteria;
        writeln!(
            md,
            "| {} | {} | {} / {tk} | {} / {ta} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} |",
            lv.level,
            lv.target,
            lv.subdivided,
            lv.added,
            lv.outside,
            lv.iterations,
            pair(c.map(|c| c.g_max), 0, 100.0),
            pair(c.map(|c| c.g_mean), 1, 100.0),
            pair(c.map(|c| c.g_median), 2, 100.0),
            c.map_or("–".into(), |c| format!("{:.3}", c.g_std * 1000.0)),
            c.map_or("–".into(), |c| format!("{:.3}", c.g_rmse * 1000.0)),
            th.and_then(|t| t.get(3))
                .map_or("–".into(), |v| format!("{v:.3}")),
            lv.seconds
        )?;
        let sites = lv.sites.len() / shape.dim().m() as usize;
        rec.push((lv.level, sites, c));
        if l.pictures {
            let title = format!("level {}: {sites} sites", lv.level);
            let file = format!("{}-level{}", l.name, lv.level);
            pics.push(ctx.picture(&shape, Sites::Here(&lv.sites), &title, &file, false)?);
        }
    }
    if !pics.is_empty() {
        writeln!(md, "\n{} with our numbers, level by level:\n", l.figure)?;
        for p in pics {
            writeln!(md, "{p}\n")?;
        }
    }
    if !l.thesis_criteria.is_empty() {
        let fits = level_fits(&rec, &l.thesis_criteria, l.start == "lattice");
        decided(&l.name, &fits, shape.dim().g_optimal(), 1e-6, md, got)?;
        got.levels.push((l.name.clone(), rec));
    }
    Ok(())
}

/// Table 4.3: more subdivisions.
fn subdivisions_section(
    ctx: &mut Ctx<'_>,
    t: &SubdivCfg,
    md: &mut String,
    got: &mut Measured,
) -> Result<()> {
    let n = if ctx.quick { t.quick_sites } else { t.sites };
    let Some(shape) = Shape::named(&t.shape, &mut ctx.notes)? else {
        return Ok(());
    };
    let d = shape.domain();
    eprintln!("{}: {n} sites", t.title);
    writeln!(
        md,
        "\n## {} ({n} sites{})\n",
        t.title,
        if ctx.quick { ", --quick" } else { "" }
    )?;
    writeln!(md, "Hierarchical, random start, median of {} run(s) per s. Ours / thesis: Gmax, Gmean, Gmedian ×1e-2; our Gstd and printed-formula Grmse ×1e-4 beside the thesis's \"Grmse\" (×1e-4; which of the two it is: below the table).\n", ctx.runs)?;
    writeln!(
        md,
        "| s | k_0 | Gmax | Gmean | Gmedian | Gstd (ours) | Grmse (ours, printed formula) | thesis \"Grmse\" | seconds |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|")?;
    let mut fits = Vec::new();
    for (k, &s) in t.s.iter().enumerate() {
        let runs = ctx.runs;
        let r = median_run(ctx, &t.shape, d.as_ref(), "hier-random", n, runs, Some(s))?;
        let c = r.criteria;
        let k0 = r.levels.first().map_or(0, |l| l.subdivided);
        let th = t.thesis.get(k);
        let f = |v: f64, i: usize, sc: f64| match th {
            Some(t) if t.len() > i => format!("{:.3} / {:.3}", v * sc, t[i]),
            _ => format!("{:.3}", v * sc),
        };
        eprintln!("  s = {s}: Gmean {:.4e}, {:.2} s", c.g_mean, r.seconds);
        writeln!(
            md,
            "| {s} | {k0} | {} | {} | {} | {:.3} | {:.3} | {} | {:.2} |",
            f(c.g_max, 0, 100.0),
            f(c.g_mean, 1, 100.0),
            f(c.g_median, 2, 100.0),
            c.g_std * 1e4,
            c.g_rmse * 1e4,
            th.and_then(|t| t.get(3))
                .map_or("–".into(), |v| format!("{v:.3}")),
            r.seconds
        )?;
        if let Some(t) = th {
            let (label, pair) = (format!("s = {s}"), (c.g_rmse, c.g_std));
            fits.extend(spread::Fit::of_row(label, t, 1e-4, pair, false));
        }
        got.subdivisions.push((s, c));
    }
    decided("table4_3", &fits, shape.dim().g_optimal(), 1e-7, md, got)?;
    Ok(())
}

/// Table 4.7: times of the standard method (random + L-BFGS) and the hierarchical one.
fn times_section(
    ctx: &mut Ctx<'_>,
    t: &TimesCfg,
    md: &mut String,
    got: &mut Measured,
) -> Result<()> {
    writeln!(
        md,
        "\n## {}{}\n",
        t.title,
        if ctx.quick { " (--quick)" } else { "" }
    )?;
    writeln!(md, "Standard = random + L-BFGS; hierarchical = random start, s = {} subdivisions (capped at floor(log_a n)); both to `||g||/||X|| < 1e-10`. Seconds on the machines named in the page header (the thesis: one 3.3 GHz core), median of the runs. Speed-up = thesis seconds / ours (issue targets: 20x in 2D, 200x in 3D).\n", t.subdivisions)?;
    writeln!(md, "The stop rule is the thesis's, `||g|| / ||X||` with `g_i = 2 m_i (x_i - c_i)`: it has units of length^m (m_i is a volume), so the same 1e-10 is a tighter rule on a large shape than on a small one. Models from `../shared/models` are therefore centred and scaled to a largest box side of 2, the ball's (homer.obj as stored is 0.47 x 0.84 x 0.27: its runs would stop after a few iterations). Iterations: standard; hierarchical all levels / the last one.\n")?;
    writeln!(md, "| shape | sites | runs | standard (ours / thesis) | speed-up | iterations | hierarchical (ours / thesis) | speed-up | iterations (all / last level) | hierarchical / standard (ours / thesis) |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|")?;
    for row in &t.rows {
        let n = match (ctx.quick, row.quick_sites) {
            (false, _) => row.sites,
            (true, Some(q)) => q,
            (true, None) => continue,
        };
        let Some(shape) = Shape::named(&row.shape, &mut ctx.notes)? else {
            continue;
        };
        let d = shape.domain();
        let runs = if ctx.quick {
            1
        } else {
            row.runs.unwrap_or(ctx.runs)
        };
        eprintln!("{}: {} {n} sites, {runs} run(s)", t.title, row.shape);
        let std = median_run(ctx, &row.shape, d.as_ref(), "random", n, runs, None)?;
        let sub = Some(t.subdivisions);
        let hier = median_run(ctx, &row.shape, d.as_ref(), "hier-random", n, runs, sub)?;
        eprintln!(
            "  standard {:.2} s, hierarchical {:.2} s",
            std.seconds, hier.seconds
        );
        let target = if shape.dim().m() == 2 { 20.0 } else { 200.0 };
        let speed = |ours: f64, th: f64| {
            let r = th / ours;
            format!(
                "{r:.1}x ({})",
                if r >= target { "held" } else { "not held" }
            )
        };
        let it_std = std.trace.last().map_or(0, |p| p.0 as usize);
        let it_all: usize = hier.levels.iter().map(|l| l.iterations).sum();
        let it_last = hier.levels.last().map_or(0, |l| l.iterations);
        writeln!(
            md,
            "| {} | {n} | {runs} | {:.2} / {:.2} | {} | {it_std} | {:.2} / {:.2} | {} | {it_all} / {it_last} | {:.2} / {:.2} |",
            row.shape,
            std.seconds,
            row.thesis_standard,
            speed(std.seconds, row.thesis_standard),
            hier.seconds,
            row.thesis_hier,
            speed(hier.seconds, row.thesis_hier),
            hier.seconds / std.seconds,
            row.thesis_hier / row.thesis_standard
        )?;
        got.times.push((
            row.shape.clone(),
            n,
            shape.dim().m(),
            std.seconds,
            hier.seconds,
            row.thesis_standard,
            row.thesis_hier,
        ));
    }
    Ok(())
}

/// Figure 4.10: Gmean and energy against the iterations of the (last) L-BFGS update.
fn convergence_section(
    ctx: &mut Ctx<'_>,
    c: &ConvCfg,
    md: &mut String,
    got: &mut Measured,
) -> Result<()> {
    let n = if ctx.quick { c.quick_sites } else { c.sites };
    let Some(shape) = Shape::named(&c.shape, &mut ctx.notes)? else {
        return Ok(());
    };
    let d = shape.domain();
    eprintln!("{}: {n} sites", c.title);
    let mut traces = Vec::new();
    for method in &c.methods {
        let r = cached_run(ctx, &c.shape, d.as_ref(), method, n, 0, None)?;
        traces.push((method.clone(), r));
    }
    let dim = shape.dim();
    let e_opt = |r: &RunOut| regularity::optimal_energy(dim, r.n, d.volume());
    let g_series: Vec<Vec<(f64, f64)>> = traces
        .iter()
        .map(|(_, r)| r.trace.iter().map(|&(i, g, _)| (i, g)).collect())
        .collect();
    // the energy as its relative error to E_m (eq. 3.5) of the run's own site count, so that
    // runs with different counts (lattice, Hammersley) compare; log scale
    let e_series: Vec<Vec<(f64, f64)>> = traces
        .iter()
        .map(|(_, r)| {
            let em = e_opt(r);
            r.trace
                .iter()
                .map(|&(i, _, e)| (i, regularity::relative_error(e, em)))
                .collect()
        })
        .collect();
    let names: Vec<String> = traces
        .iter()
        .map(|(m, r)| format!("{m} ({} sites)", r.n))
        .collect();
    let sg: Vec<Series<'_>> = names
        .iter()
        .zip(&g_series)
        .map(|(n, p)| Series { name: n, points: p })
        .collect();
    let se: Vec<Series<'_>> = names
        .iter()
        .zip(&e_series)
        .map(|(n, p)| Series { name: n, points: p })
        .collect();
    let gm = dim.g_optimal();
    let title_g = format!("{}: Gmean against L-BFGS iterations", c.title);
    let title_e = format!(
        "{}: energy (relative error to E_m) against L-BFGS iterations",
        c.title
    );
    let fg = ctx.fig_dir.join(format!("{}-gmean.png", c.name));
    let fe = ctx.fig_dir.join(format!("{}-energy.png", c.name));
    let g_ref = format!("G{} = {gm:.5}", dim.m());
    figures::curves_png(
        &CurvePlot {
            title: &title_g,
            x_desc: "L-BFGS iteration (last level for the hierarchical methods)",
            y_desc: "Gmean",
            series: &sg,
            references: &[(&g_ref, gm)],
            log_y: false,
        },
        &fg,
    )?;
    figures::curves_png(
        &CurvePlot {
            title: &title_e,
            x_desc: "L-BFGS iteration (last level for the hierarchical methods)",
            y_desc: "(E - E_m) / E_m",
            series: &se,
            references: &[],
            log_y: true,
        },
        &fe,
    )?;
    writeln!(
        md,
        "\n## {} ({n} sites{})\n",
        c.title,
        if ctx.quick { ", --quick" } else { "" }
    )?;
    writeln!(md, "Seed 0 of each method. The energy is drawn as its relative error to the optimum E_m of eq. 3.5 (for the run's own site count), so that runs with different site counts compare (the thesis plots E itself). \"Iterations to 1e-4\" counts the iterations until the energy is within 1e-4 (relative) of its final value.\n")?;
    writeln!(md, "| method | sites | iterations | iterations to 1e-4 | final Gmean | final energy | rel. error to E_m |")?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    for (method, r) in &traces {
        let fin = r.trace.last().map_or(f64::NAN, |p| p.2);
        let to = r
            .trace
            .iter()
            .find(|p| (p.2 - fin).abs() <= 1e-4 * fin.abs())
            .map_or(0, |p| p.0 as usize);
        let iters = r.trace.last().map_or(0, |p| p.0 as usize);
        writeln!(
            md,
            "| {method} | {} | {iters} | {to} | {:.5e} | {fin:.6e} | {:.4e} |",
            r.n,
            r.criteria.g_mean,
            regularity::relative_error(r.energy, e_opt(r))
        )?;
        got.convergence
            .push((method.clone(), iters, r.criteria.g_mean, fin, to));
    }
    writeln!(
        md,
        "\n![{title_g}]({}) ![{title_e}]({})\n",
        figures::link(&ctx.md_dir, &fg),
        figures::link(&ctx.md_dir, &fe)
    )?;
    Ok(())
}

/// Figures 4.8 and 4.9: larger models.
fn model_section(ctx: &mut Ctx<'_>, mc: &ModelCfg, md: &mut String) -> Result<()> {
    let n = match (ctx.quick, mc.quick_sites) {
        (false, _) => mc.sites,
        (true, Some(q)) => q,
        (true, None) => return Ok(()),
    };
    let Some(shape) = Shape::named(&mc.model, &mut ctx.notes)? else {
        return Ok(());
    };
    let d = shape.domain();
    eprintln!("{}: {} {n} sites", mc.title, mc.model);
    writeln!(
        md,
        "\n## {} ({}, {n} sites{})\n",
        mc.title,
        mc.model,
        if ctx.quick { ", --quick" } else { "" }
    )?;
    writeln!(
        md,
        "Seed 0; every CVT to `||g||/||X|| < 1e-10`. Gmax, Gmean, Gmedian ×1e-2, Gstd ×1e-3.\n"
    )?;
    writeln!(
        md,
        "| method | sites | Gmax | Gmean | Gmedian | Gstd | rel. error to E_m | seconds |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    let mut pics = Vec::new();
    let mut levels_drawn = false;
    for method in &mc.methods {
        let r = cached_run(ctx, &mc.model, d.as_ref(), method, n, 0, mc.subdivisions)?;
        let c = r.criteria;
        eprintln!("  {method}: Gmean {:.4e}, {:.2} s", c.g_mean, r.seconds);
        writeln!(
            md,
            "| {method} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.4e} | {:.2} |",
            r.n,
            c.g_max * 100.0,
            c.g_mean * 100.0,
            c.g_median * 100.0,
            c.g_std * 1000.0,
            r.rel_error,
            r.seconds
        )?;
        let key = ctx.run_key(&mc.model, method, n, 0, mc.subdivisions);
        let run = |level| {
            Sites::Run(RunRef {
                r: &r,
                key: key.clone(),
                level,
                d: d.as_ref(),
                method,
                n,
                subdivisions: mc.subdivisions,
            })
        };
        if mc.level_pictures && !levels_drawn && !r.levels.is_empty() {
            levels_drawn = true;
            for (i, lv) in r.levels.iter().enumerate() {
                let k = r.level_counts.get(i).copied().unwrap_or_default();
                let title = format!("{} {method}, level {}: {k} sites", mc.model, lv.level);
                let file = format!("{}-{method}-level{}", mc.name, lv.level);
                pics.push(ctx.picture(&shape, run(Some(i)), &title, &file, false)?);
            }
        } else {
            let title = format!("{} {method}, {} sites", mc.model, r.n);
            let file = format!("{}-{method}", mc.name);
            pics.push(ctx.picture(&shape, run(None), &title, &file, false)?);
        }
    }
    writeln!(md, "\nOur pictures (cuts, G colour-coded):\n")?;
    for p in pics {
        writeln!(md, "{p}\n")?;
    }
    Ok(())
}

/// Which spread the thesis printed as "Grmse" in table `name` (from `fits`, the thesis's
/// "Grmse" printed to `spread_unit`, its Gmean to 1e-5): said under the table, kept in `got`.
fn decided(
    name: &str,
    fits: &[spread::Fit],
    g_opt: f64,
    spread_unit: f64,
    md: &mut String,
    got: &mut Measured,
) -> Result<()> {
    let d = spread::decide(fits, g_opt, 1e-5, spread_unit);
    writeln!(
        md,
        "The thesis's \"Grmse\" here is **{}** (the verdicts on this table use it): {}.\n",
        d.spread, d.why
    )?;
    got.spreads.push((name.to_string(), d.spread));
    Ok(())
}

/// The levels of a hierarchy beside the thesis's Table 4.2 row per level.
fn level_fits(rec: &[LevelRow], thesis: &[Vec<f64>], lattice: bool) -> Vec<spread::Fit> {
    rec.iter()
        .filter_map(|&(level, _, c)| {
            let (c, t) = (c?, thesis.get(level)?);
            let label = format!("level {level}");
            spread::Fit::of_row(label, t, 1e-3, (c.g_rmse, c.g_std), lattice)
        })
        .collect()
}

/// The claims of 4.2, one sentence each.
fn claims(got: &Measured, quick: bool, md: &mut String) -> Result<()> {
    let get = |table: &str, method: &str| -> Option<MethodOut> {
        got.tables
            .iter()
            .find(|(n, _)| n == table)
            .and_then(|(_, v)| v.iter().find(|o| o.method == method).cloned())
    };
    writeln!(md, "\n## The thesis's claims, checked\n")?;
    let mut claim = |text: String| -> Result<()> { Ok(writeln!(md, "- {text}")?) };
    let held = |b: bool| if b { "held" } else { "not held" };
    let spread_of = |table: &str| {
        got.spreads
            .iter()
            .find(|(n, _)| n == table)
            .map_or(Spread::Std, |(_, s)| *s)
    };
    for table in ["table4_5", "table4_6_5000"] {
        if let (Some(r), Some(h), Some(l)) = (
            get(table, "random"),
            get(table, "hier-random"),
            get(table, "hier-lattice"),
        ) {
            let sp = spread_of(table);
            let v = |o: &MethodOut| sp.pick(o.g_rmse, o.g_std);
            let other = |o: &MethodOut| {
                let alt = if sp == Spread::Std {
                    Spread::Rmse
                } else {
                    Spread::Std
                };
                alt.pick(o.g_rmse, o.g_std)
            };
            let ok = h.g_mean < r.g_mean && v(&h) < v(&r) && l.g_mean < r.g_mean && v(&l) < v(&r);
            let ok_other = h.g_mean < r.g_mean
                && other(&h) < other(&r)
                && l.g_mean < r.g_mean
                && other(&l) < other(&r);
            claim(format!(
                "Hierarchical beats random in Gmean and Grmse when n is large ({table}; \"Grmse\" = {sp}, decided under the table): **{}** — random Gmean {:.4e} / {:.3e}, hierarchical random {:.4e} / {:.3e}, hierarchical lattice {:.4e} / {:.3e} (with the other spread: {}).",
                held(ok), r.g_mean, v(&r), h.g_mean, v(&h), l.g_mean, v(&l), held(ok_other)
            ))?;
        }
    }
    for (name, rec) in &got.levels {
        let sp = spread_of(name);
        let gm: Vec<f64> = rec.iter().filter_map(|r| r.2.map(|c| c.g_mean)).collect();
        let gs: Vec<f64> = rec
            .iter()
            .filter_map(|r| r.2.map(|c| sp.pick(c.g_rmse, c.g_std)))
            .collect();
        let dec = |v: &[f64]| v.windows(2).all(|w| w[1] < w[0]);
        claim(format!(
            "The tessellation becomes more regular over the subdivisions (Table 4.2, {name}): **{}** — Gmean by level {}; {sp} {}.",
            held(dec(&gm) && dec(&gs)),
            gm.iter().map(|g| format!("{g:.4e}")).collect::<Vec<_>>().join(", "),
            gs.iter().map(|g| format!("{g:.3e}")).collect::<Vec<_>>().join(", ")
        ))?;
    }
    if got.subdivisions.len() >= 2 {
        let v = &got.subdivisions;
        let mono = v.windows(2).all(|w| w[1].1.g_mean <= w[0].1.g_mean);
        let first = v[0].1.g_mean;
        let last = v[v.len() - 1].1.g_mean;
        claim(format!(
            "More subdivisions give more regular CVTs (Table 4.3): **{}** — Gmean {} for s = {}{}.",
            held(mono && last < first),
            v.iter()
                .map(|(_, c)| format!("{:.4e}", c.g_mean))
                .collect::<Vec<_>>()
                .join(", "),
            v.iter()
                .map(|(s, _)| s.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            if mono { "" } else { " (not monotone)" }
        ))?;
    }
    for (name, outs) in &got.tables {
        let opt: Vec<&MethodOut> = outs.iter().filter(|o| o.method != "lattice").collect();
        if let Some(l) = opt.iter().find(|o| o.method == "hier-lattice") {
            let best = opt.iter().map(|o| o.g_mean).fold(f64::INFINITY, f64::min);
            claim(format!(
                "Lattice initialisation is best ({name}): **{}** — hierarchical + lattice Gmean {:.4e}, best optimised method {:.4e}.",
                held(l.g_mean <= best), l.g_mean, best
            ))?;
        }
    }
    if let (Some(mc), Some(h)) = (
        get("table4_4", "montecarlo"),
        get("table4_4", "hier-random"),
    ) {
        let ratio = mc.seconds / h.seconds;
        claim(format!(
            "Monte Carlo is about 100x slower than hierarchical for similar quality (Table 4.4): **{}** — {:.1}x slower ({:.2} s against {:.2} s), Gmean {:.4e} against {:.4e}{}.",
            held(ratio > 30.0), ratio, mc.seconds, h.seconds, mc.g_mean, h.g_mean,
            if quick { " (--quick: few perturbations)" } else { "" }
        ))?;
    }
    for (shape, n, m, s, h, ts, th) in &got.times {
        let ratio = s / h;
        if *m == 3 {
            claim(format!(
                "Hierarchical is about 2x faster than standard in 3D (Table 4.7, {shape} {n}): **{}** — standard {s:.2} s, hierarchical {h:.2} s ({ratio:.2}x; the thesis {:.2}x).",
                held(ratio >= 1.5), ts / th
            ))?;
        } else {
            claim(format!(
                "Standard and hierarchical are computationally equivalent in 2D (Table 4.7, {shape} {n}): **{}** — standard {s:.2} s, hierarchical {h:.2} s ({ratio:.2}x; the thesis {:.2}x).",
                held((0.67..=1.5).contains(&ratio)), ts / th
            ))?;
        }
    }
    if !got.convergence.is_empty() {
        let c = &got.convergence;
        let by = |m: &str| c.iter().find(|x| x.0 == m);
        if let Some(lat) = by("lattice") {
            let smallest = c.iter().all(|x| lat.2 <= x.2);
            let fastest = c.iter().all(|x| lat.4 <= x.4);
            claim(format!(
                "The hexagonal lattice converges the fastest and to the smallest Gmean (Figure 4.10): **{}** — lattice {} iterations to 1e-4, Gmean {:.4e}; others {}.",
                held(smallest && fastest),
                lat.4,
                lat.2,
                c.iter().filter(|x| x.0 != "lattice").map(|x| format!("{} {} / {:.4e}", x.0, x.4, x.2)).collect::<Vec<_>>().join(", ")
            ))?;
        }
        if let Some(hl) = by("hier-lattice") {
            let next = c.iter().filter(|x| x.0 != "lattice").all(|x| hl.2 <= x.2);
            claim(format!(
                "Then hierarchical + lattice gives the best results (Figure 4.10): **{}** — Gmean {:.4e}; {}.",
                held(next),
                hl.2,
                c.iter().filter(|x| x.0 != "lattice" && x.0 != "hier-lattice").map(|x| format!("{} {:.4e}", x.0, x.2)).collect::<Vec<_>>().join(", ")
            ))?;
        }
    }
    Ok(())
}

/// The set-up of this run where it differs from the thesis's (issue 21, item 4), from the
/// configuration: said on the page, not only in `ch4.ron`.
fn differences(cfg: &Config, runs: usize, md: &mut String) -> Result<()> {
    writeln!(md, "\n## Differences from the thesis's set-up\n")?;
    let vs = if runs < 10 {
        "fewer than the thesis's 10"
    } else {
        "the thesis also took 10"
    };
    writeln!(md, "- Seeds: every random method (random, Hammersley's rotation, Monte Carlo, both hierarchies' top-up, the lattice's shift) is the run of median Gmean of {runs} seed(s) ({vs}).")?;
    let fig49: Vec<String> = cfg
        .models
        .iter()
        .filter(|m| m.name.starts_with("fig4_9"))
        .map(|m| format!("{} {} sites", m.model, m.sites))
        .collect();
    writeln!(md, "- Figure 4.9: {} (the thesis's Table 6.1 names its models and sizes: Bunny 50k, Kitten 80k, Armadillo 100k); one seed each, as the figure shows one tessellation a method.", fig49.join(", "))?;
    writeln!(md, "- The hierarchies' top-up sites go to the `b_i - k_i` largest boundary cells (`hier_cvt::TopUp::Largest`); the thesis samples them at random in distinct boundary cells without saying which (decision 0021).")?;
    writeln!(md, "- Models from `../shared/models` are centred and scaled to a largest box side of 2 (the stop rule `||g||/||X||` has units); the thesis does not give its scales.")?;
    writeln!(md, "- Energies are ratios to a table's first method (the thesis's absolute energies are in its own scale); seconds are those of the machines named above, each run with all its threads (the thesis: one 3.3 GHz core).")?;
    writeln!(md, "- The thesis's \"Grmse\" is decided per table (printed formula or Gstd, the sentence under each table); both are printed.")?;
    Ok(())
}

/// The run cache's version: bump it when what a cached run depends on changes outside the
/// hashed sources (see [`open_cache`]).
const CACHE_VERSION: &str = "ch4-runs-2";

/// The run cache of this chapter: keyed by the library crates the runs use, the run code
/// (`reproduce_ch4_run.rs`) and the shapes (`figures.rs`). Disabled by `--quick` (CI's check
/// of the harness always runs) and `--fresh`.
fn open_cache(quick: bool, fresh: bool) -> Result<RunCache> {
    if quick || fresh {
        return Ok(RunCache::disabled());
    }
    RunCache::open(
        "ch4",
        &["cvt-opt", "hier-cvt", "regularity", "voronoi-clip"],
        &["xtask/src/reproduce_ch4_run.rs", "xtask/src/figures.rs"],
        CACHE_VERSION,
        machine(),
    )
}

/// Runs chapter 4; `only` selects experiments by name; `fresh` ignores the run cache.
pub fn ch4(quick: bool, fresh: bool, only: &[String]) -> Result<()> {
    let (cfg_path, cfg): (PathBuf, Config) = crate::reproduce::load_config("ch4.ron")?;
    let t_all = Instant::now();
    let runs = if quick { cfg.quick_runs } else { cfg.runs }.max(1);
    let md_dir = if quick {
        workspace_root().join("target/reproduce")
    } else {
        workspace_root().join("docs/results")
    };
    let mut ctx = Ctx {
        cfg: &cfg,
        quick,
        runs,
        fig_dir: figures::figure_dir("ch4", quick),
        md_dir: md_dir.clone(),
        notes: Vec::new(),
        cache: open_cache(quick, fresh)?,
        whole: None,
    };
    let mut md = String::new();
    let mut got = Measured::default();
    // the partial results are written after every section (a long run stopped halfway keeps
    // what it measured)
    let partial = |md: &str| -> Result<()> {
        std::fs::create_dir_all(&md_dir)?;
        let text =
            format!("# Thesis chapter 4, reproduced (partial: the run is not finished)\n{md}");
        let name = if only.is_empty() {
            "ch4.md".to_string()
        } else {
            format!("ch4-{}.md", only.join("-"))
        };
        std::fs::write(md_dir.join(name), text)?;
        Ok(())
    };
    for t in &cfg.tables {
        if selected(only, &t.name) {
            method_table(&mut ctx, t, &mut md, &mut got)?;
            partial(&md)?;
        }
    }
    for l in &cfg.levels {
        if selected(only, &l.name) {
            levels_section(&mut ctx, l, &mut md, &mut got)?;
            partial(&md)?;
        }
    }
    if let Some(t) = cfg
        .subdivisions
        .as_ref()
        .filter(|t| selected(only, &t.name))
    {
        subdivisions_section(&mut ctx, t, &mut md, &mut got)?;
        partial(&md)?;
    }
    if let Some(t) = cfg.times.as_ref().filter(|t| selected(only, &t.name)) {
        times_section(&mut ctx, t, &mut md, &mut got)?;
        partial(&md)?;
    }
    if let Some(c) = cfg.convergence.as_ref().filter(|c| selected(only, &c.name)) {
        convergence_section(&mut ctx, c, &mut md, &mut got)?;
        partial(&md)?;
    }
    for mc in &cfg.models {
        if selected(only, &mc.name) {
            model_section(&mut ctx, mc, &mut md)?;
            partial(&md)?;
        }
    }
    claims(&got, quick, &mut md)?;
    let secs = t_all.elapsed().as_secs_f64();
    let mut head = String::new();
    writeln!(
        head,
        "# Thesis chapter 4, reproduced{}\n",
        if quick { " (--quick)" } else { "" }
    )?;
    writeln!(
        head,
        "`cargo xtask reproduce ch4{}{}` (config `{}`): {secs:.0} s on {}. Every CVT stops at `||g||/||X|| < 1e-10` (every level of the hierarchy too). Figures in `{}`.",
        if quick { " --quick" } else { "" },
        if only.is_empty() { String::new() } else { format!(" --only {}", only.join(" --only ")) },
        cfg_path.strip_prefix(workspace_root()).unwrap_or(&cfg_path).display(),
        machine(),
        figures::link(&md_dir, &ctx.fig_dir)
    )?;
    for n in &ctx.notes {
        writeln!(head, "\nNote: {n}")?;
    }
    if only.is_empty() {
        ctx.publish_pictures()?;
    }
    if let Some(dir) = ctx.cache.kept_dir() {
        let rel = dir.strip_prefix(workspace_root()).unwrap_or(dir);
        writeln!(
            head,
            "\nSeeded runs: {} computed by this invocation, {} read from the run cache (runs of the same code by earlier invocations, perhaps in other checkouts: their compact results are kept in `{}`; their seconds are as measured then). The page's total seconds above count this invocation only.",
            ctx.cache.misses,
            ctx.cache.hits,
            rel.display()
        )?;
        let machines: Vec<String> = ctx
            .cache
            .machines_used()
            .into_iter()
            .map(|(m, k)| format!("{} ({k})", m.as_deref().unwrap_or("not recorded")))
            .collect();
        writeln!(
            head,
            "\nThe seeded runs were computed on: {} (the seconds in the tables are those machines').",
            machines.join("; ")
        )?;
    }
    differences(&cfg, runs, &mut head)?;
    let text = head + &md;
    std::fs::create_dir_all(&md_dir)?;
    // a run of some experiments (--only) does not overwrite the full chapter's results
    let file = md_dir.join(if only.is_empty() {
        "ch4.md".to_string()
    } else {
        format!("ch4-{}.md", only.join("-"))
    });
    std::fs::write(&file, &text)?;
    print!("{text}");
    eprintln!("wrote {}", file.display());
    Ok(())
}

/// The CPU model and thread count, for the results' header.
pub(crate) fn machine() -> String {
    let host = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{host}, {cores} threads")
}
