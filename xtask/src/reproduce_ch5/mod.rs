//! `cargo xtask reproduce ch5 [--quick] [--only NAME]`: thesis chapter 5's comparison of
//! Marching Cubes, CGAL's Delaunay refinement (Mesh_3 + 10 Lloyd iterations, "CGAL (10 it.)")
//! and CVT (CVT1 0 / 10 iterations, CVT2 10 iterations) on the same implicit forms, with the
//! metrics of 5.3.3-5.3.4: Dmean, Drmse, Nmean, Nrmse of the boundary surface against the
//! implicit form; Gmax and Gmean of the cells (MC's clipped cubes, the CVT's clipped Voronoi
//! cells); VQ1-4 of the tetrahedra (CGAL's, and the CVT's dual tetrahedralisation) and SQ1-4
//! of the boundary triangles; manifoldness; times. Sizes as in 5.3.1.1: MC with cube edge h,
//! CGAL with circumradius sqrt(3)/2 h, the CVT with as many sites as MC has inner cubes.
//!
//! Data sets (`xtask/configs/ch5.ron`, built by [`crate::ch5_data`]): the analytic sphere and
//! torus; the gargoyle point cloud (the thesis's GARGOYLE) through its screened Poisson
//! reconstruction (as the thesis) and, beside it, its IMLS reconstruction;
//! the Princeton benchmark meshes through their signed distances (Figure 5.7's accuracy
//! ranking). Also our MC's speed beside scikit-image's. Pictures: Figure 5.5 (distance to the
//! implicit form on the MC and CVT2 surfaces), Figure 5.6 (the G of the cell under each
//! surface triangle, MC and CVT1), Figure 5.7 (mean ranks). Written to `docs/results/ch5.md`
//! and `docs/results/ch5/` (`--quick`: `target/reproduce/`).

mod claims;
mod config;
mod figures;
mod mc_speed;
mod methods;
mod metrics;
mod rows;
mod stats;
mod tables;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use config::Config;
use figures::figures_of;
use methods::run_dataset;
use rows::Dataset;

use crate::ch5_data;
use crate::harness::{workspace_root, Result};

fn wanted(only: &[String], name: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o.eq_ignore_ascii_case(name))
}

/// What every phase of the chapter reads.
struct Run<'a> {
    cfg: Config,
    quick: bool,
    only: &'a [String],
    /// Evaluation points per surface for the accuracy.
    samples: usize,
    fig_dir: PathBuf,
    root: PathBuf,
}

/// What the phases collect: the report's body, its notes and timings, the data sets.
#[derive(Default)]
struct Collected {
    md: String,
    notes: Vec<String>,
    timing: Vec<(String, f64)>,
    /// The analytic forms and the point clouds.
    main_sets: Vec<Dataset>,
    /// The Princeton benchmark meshes.
    psb_sets: Vec<Dataset>,
    /// Markdown image lines of Figures 5.5 and 5.6.
    pictures: Vec<String>,
}

/// Runs chapter 5.
pub fn ch5(quick: bool, only: &[String]) -> Result<()> {
    let t_all = Instant::now();
    let (cfg_path, cfg): (_, Config) = crate::reproduce::load_config("ch5.ron")?;
    let samples = if quick {
        cfg.quick_samples
    } else {
        cfg.samples
    };
    let fig_dir = crate::figures::figure_dir("ch5", quick);
    std::fs::create_dir_all(&fig_dir)?;
    let run = Run {
        cfg,
        quick,
        only,
        samples,
        fig_dir,
        root: workspace_root(),
    };
    let mut out = Collected::default();
    analytic_sets(&run, &mut out)?;
    cloud_sets(&run, &mut out)?;
    tables::main_sections(&mut out.md, &out.main_sets, &out.pictures, samples)?;
    kazhdan_section(&run, &mut out)?;
    psb_sets(&run, &mut out)?;
    if !out.psb_sets.is_empty() {
        let grid = if quick {
            run.cfg.psb.quick_grid
        } else {
            run.cfg.psb.grid
        };
        tables::psb_section(
            &mut out.md,
            &out.psb_sets,
            &run.cfg.psb.dir,
            grid,
            &run.fig_dir,
        )?;
    }
    mc_speed_section(&run, &mut out)?;
    thesis_section(&run, &mut out)?;
    if !out.psb_sets.is_empty() {
        let agg = claims::benchmark(&out.psb_sets)?;
        out.md.push_str(&agg);
    }
    let head = report_head(&run, &mut out, t_all.elapsed().as_secs_f64(), &cfg_path)?;
    write_report(&run, head + &out.md)
}

/// The analytic forms (sphere, torus).
fn analytic_sets(run: &Run<'_>, out: &mut Collected) -> Result<()> {
    let n_grid = if run.quick {
        run.cfg.analytic.quick_grid
    } else {
        run.cfg.analytic.grid
    };
    for shape in &run.cfg.analytic.shapes {
        if !wanted(run.only, shape) {
            continue;
        }
        let t0 = Instant::now();
        let d = ch5_data::analytic(shape, n_grid)?;
        let (set, _) = run_dataset(&d, "analytic", run.samples, None, false)?;
        out.timing.push((shape.clone(), t0.elapsed().as_secs_f64()));
        out.main_sets.push(set);
    }
    Ok(())
}

/// The point clouds through their reconstructions (each its own data set), with Figures 5.5
/// and 5.6 of the first.
fn cloud_sets(run: &Run<'_>, out: &mut Collected) -> Result<()> {
    for c in &run.cfg.clouds {
        if !wanted(run.only, &c.name) {
            continue;
        }
        let path = run.root.join(&c.path);
        if !path.exists() {
            out.notes
                .push(format!("{}: {} not found, skipped", c.name, path.display()));
            continue;
        }
        let n = if run.quick { c.quick_grid } else { c.grid };
        for (k, how) in c.reconstructions.iter().enumerate() {
            let t0 = Instant::now();
            let recon = ch5_data::Reconstruction::named(how)?;
            let key = format!("{}-{}", c.name, how.to_lowercase());
            let d = ch5_data::points(&path, &key, n, recon)?;
            let name = format!("{} ({})", c.name, recon.label());
            let figures = c.figures && k == 0;
            let (mut set, surf) = run_dataset(
                &d,
                "point cloud",
                run.samples,
                Some(Duration::from_secs(c.cgal_timeout_s)),
                figures,
            )?;
            set.name = name.clone();
            out.notes.push(format!("{name}: {}", d.describe));
            if figures {
                out.pictures.extend(figures_of(&key, surf, &run.fig_dir)?);
            }
            out.timing.push((name, t0.elapsed().as_secs_f64()));
            out.main_sets.push(set);
        }
    }
    Ok(())
}

/// The Princeton benchmark meshes through their signed distances.
fn psb_sets(run: &Run<'_>, out: &mut Collected) -> Result<()> {
    let psb = &run.cfg.psb;
    let psb_dir = run.root.join(&psb.dir);
    if !wanted(run.only, "psb") {
        return Ok(());
    }
    if !psb_dir.is_dir() {
        out.notes.push(format!(
            "Princeton benchmark: {} not found, skipped",
            psb_dir.display()
        ));
        return Ok(());
    }
    let t0 = Instant::now();
    let n = if run.quick { psb.quick_grid } else { psb.grid };
    for (model, category, path) in ch5_data::psb_models(&psb_dir)? {
        if run.quick && !psb.quick_models.contains(&model) {
            continue;
        }
        let d = ch5_data::mesh(&path, n)?;
        let (mut set, _) = run_dataset(
            &d,
            "signed distance of a mesh",
            run.samples,
            Some(Duration::from_secs(psb.cgal_timeout_s)),
            false,
        )?;
        set.name = format!("{model} ({category})");
        out.psb_sets.push(set);
    }
    out.timing
        .push(("Princeton benchmark".into(), t0.elapsed().as_secs_f64()));
    Ok(())
}

/// MC against scikit-image.
fn mc_speed_section(run: &Run<'_>, out: &mut Collected) -> Result<()> {
    if !wanted(run.only, "mc-speed") {
        return Ok(());
    }
    let t0 = Instant::now();
    let sizes = if run.quick {
        &run.cfg.quick_mc_speed_sizes
    } else {
        &run.cfg.mc_speed_sizes
    };
    writeln!(out.md, "\n## Our Marching Cubes against scikit-image's\n")?;
    out.md.push_str(&mc_speed::mc_speed(sizes)?);
    out.timing
        .push(("MC speed".into(), t0.elapsed().as_secs_f64()));
    Ok(())
}

/// Our screened Poisson against Kazhdan's own on the gargoyle (issue 21, item 1), through
/// `cargo xtask bench poisson`'s comparison; not in `--quick` (geogram is built on first use,
/// 6-15 minutes).
fn kazhdan_section(run: &Run<'_>, out: &mut Collected) -> Result<()> {
    if !wanted(run.only, "kazhdan") {
        return Ok(());
    }
    if run.quick {
        out.notes.push(
            "Kazhdan's Poisson reconstruction: not compared in --quick (`cargo xtask bench poisson`)"
                .into(),
        );
        return Ok(());
    }
    if !run.root.join("../shared/pointclouds/gargoyle.ply").exists() {
        out.notes
            .push("Kazhdan's Poisson reconstruction: the gargoyle is absent, not compared".into());
        return Ok(());
    }
    let t0 = Instant::now();
    let args = crate::bench_poisson::PoissonArgs {
        depth: 8,
        runs: 3,
        samples: 200_000,
    };
    let pic = run.fig_dir.join("poisson-vs-kazhdan.png");
    let md = crate::bench_poisson::compare(&args, &pic, "ch5/poisson-vs-kazhdan.png")?;
    let md = md.replacen(
        "# Screened Poisson reconstruction: ours against Kazhdan's (geogram)",
        "## Screened Poisson reconstruction of the gargoyle: ours against Kazhdan's (geogram)",
        1,
    );
    writeln!(out.md, "\n{md}")?;
    out.timing.push((
        "Poisson against Kazhdan's".into(),
        t0.elapsed().as_secs_f64(),
    ));
    Ok(())
}

/// The thesis's tables beside ours, and its claims checked on our data sets.
fn thesis_section(run: &Run<'_>, out: &mut Collected) -> Result<()> {
    let ours: Vec<&Dataset> = out.main_sets.iter().collect();
    if ours.is_empty() {
        return Ok(());
    }
    let md = &mut out.md;
    writeln!(md, "\n## The thesis's Tables 5.1-5.4 beside ours\n\nThe thesis's DANCER, AQUARIUS, KNEELING LADY and SKULL reconstructions are not available to us; its GARGOYLE is our gargoyle point cloud, reconstructed by our screened Poisson (crate `poisson`, Kazhdan's defaults; measured against Kazhdan's own in the section above) and, beside it, by IMLS.")?;
    tables::thesis_tables(md, &ours, &run.cfg.thesis)?;
    writeln!(md, "\n## The thesis's claims, checked\n")?;
    for d in &ours {
        claims::claims(md, d)?;
    }
    Ok(())
}

/// The report's title, command line, timings and notes.
fn report_head(run: &Run<'_>, out: &mut Collected, secs: f64, cfg_path: &Path) -> Result<String> {
    let (quick, only) = (run.quick, run.only);
    let mut head = format!(
        "# Thesis chapter 5, reproduced{}\n\n",
        if quick { " (--quick)" } else { "" }
    );
    writeln!(
        head,
        "`cargo xtask reproduce ch5{}`{}: {secs:.0} s on {} ({}); config `{}`.",
        if quick { " --quick" } else { "" },
        if only.is_empty() {
            String::new()
        } else {
            format!(" --only {}", only.join(","))
        },
        crate::reproduce_ch4::machine(),
        out.timing
            .iter()
            .map(|(n, s)| format!("{n} {s:.0} s"))
            .collect::<Vec<_>>()
            .join(", "),
        cfg_path
            .strip_prefix(&run.root)
            .unwrap_or(cfg_path)
            .display()
    )?;
    writeln!(
        head,
        "\nHow each method sees a data set: {}",
        ch5_data::SUMMARY
    )?;
    let acc_notes: Vec<String> = out
        .main_sets
        .iter()
        .chain(&out.psb_sets)
        .flat_map(|d| &d.rows)
        .filter_map(|r| r.acc_note.clone())
        .collect();
    out.notes.extend(acc_notes);
    for n in &out.notes {
        writeln!(head, "\nNote: {n}")?;
    }
    Ok(head)
}

/// Writes the report to `docs/results/ch5.md` (`--quick`: `target/reproduce/`) and prints it.
fn write_report(run: &Run<'_>, text: String) -> Result<()> {
    let dir = run.root.join(if run.quick {
        "target/reproduce"
    } else {
        "docs/results"
    });
    std::fs::create_dir_all(&dir)?;
    let file = dir.join(if run.only.is_empty() {
        "ch5.md".to_string()
    } else {
        format!("ch5-{}.md", run.only.join("-"))
    });
    std::fs::write(&file, &text)?;
    print!("{text}");
    eprintln!("wrote {}", file.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::rows::METHODS;
    use super::stats::{ranks, sign_test};
    use super::*;

    #[test]
    fn ranks_average_ties_and_put_missing_last() {
        assert_eq!(ranks(&[3.0, 1.0, 2.0]), vec![3.0, 1.0, 2.0]);
        assert_eq!(ranks(&[1.0, 1.0, 2.0]), vec![1.5, 1.5, 3.0]);
        assert_eq!(ranks(&[f64::NAN, 1.0, 2.0]), vec![3.0, 1.0, 2.0]);
    }

    #[test]
    fn sign_test_matches_the_binomial() {
        // 10 : 0 -> 2 / 1024
        assert!((sign_test(10, 0) - 2.0 / 1024.0).abs() < 1e-15);
        // 5 : 5 -> 1
        assert!((sign_test(5, 5) - 1.0).abs() < 1e-12);
        // 8 : 2 -> 2 * (1 + 10 + 45) / 1024
        assert!((sign_test(8, 2) - 112.0 / 1024.0).abs() < 1e-12);
        assert_eq!(sign_test(0, 0), 1.0);
    }

    #[test]
    fn the_config_parses() {
        let (_, c): (_, Config) = crate::reproduce::load_config("ch5.ron").unwrap();
        assert!(c.thesis.iter().any(|t| t.dataset.starts_with("GARGOYLE")));
        assert!(c
            .thesis
            .iter()
            .all(|t| METHODS.contains(&t.method.as_str())));
    }
}
