//! `cargo xtask bench implicit`: clipped Voronoi tessellations of implicit shapes
//! (`implicit_clip`, thesis 5.2) at the site counts of thesis Table 5.4 — CVT1 (0 it.) one clip,
//! CVT1 (10 it.) and CVT2 (10 it.) ten Lloyd iterations (`cvt_opt::lloyd` over
//! `implicit_clip::ImplicitDomain`) — beside the thesis's C++/CGAL seconds (target: 50x faster), the
//! gargoyle CVT with 100k sites and its picture, and the sharp-feature pictures of Figure 5.3.
//!
//! The thesis's rows are Poisson reconstructions of scans (DANCER LOW 2365 sites, DANCER
//! 14474, AQUARIUS 64588, SKULL 225034); of these data we have only the gargoyle's point cloud
//! (`../shared/pointclouds/gargoyle.ply`, the thesis's GARGOYLE), so every row uses its screened
//! Poisson reconstruction (`poisson::PoissonSurface`, Kazhdan's defaults, as the thesis's rows
//! were Poisson reconstructions; its time is not in the rows, as the thesis's is not) at the
//! row's site count, or the unit
//! sphere when `../shared` is absent (said in the output). Sites: uniform random inside the
//! shape, seed 0.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use cvt_opt::{lloyd, Domain, Stop, Tessellated};
use glam::DVec3;
use implicit_clip::ImplicitDomain;
use implicit_clip::{clip_implicit, AnalyticShape, ClipOptions, Implicit, Method};
use regularity::Criteria;

use crate::figures;
use crate::harness::{median, workspace_root, Result};

/// Options of `cargo xtask bench implicit`.
#[derive(Debug, Clone, clap::Args)]
pub struct ImplicitArgs {
    /// 1/10 of the sites of every row, one run: checks the harness, not the targets.
    #[arg(long)]
    pub quick: bool,
    /// Only these rows (repeatable): 2365, 14474, 64588, 225034, gargoyle, features.
    #[arg(long)]
    pub only: Vec<String>,
    /// Timed runs of the one-clip column (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
}

/// (sites, thesis CVT1 (0 it.), CVT1 (10 it.), CVT2 (10 it.)) of Table 5.4.
const ROWS: [(usize, &str, f64, f64, f64); 4] = [
    (2365, "Dancer Low", 0.4, 4.9, 5.1),
    (14474, "DANCER", 1.4, 25.0, 25.0),
    (64588, "AQUARIUS", 7.2, 135.0, 136.0),
    (225034, "SKULL", 18.0, 342.0, 363.0),
];

/// The speed-up asked for by issue 7.
const TARGET: f64 = 50.0;

fn wanted(only: &[String], key: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o.eq_ignore_ascii_case(key))
}

/// The gargoyle's reconstruction, or the unit sphere with a note.
fn shape(notes: &mut Vec<String>) -> Result<(Arc<dyn Implicit>, String)> {
    let p = workspace_root().join("../shared/pointclouds/gargoyle.ply");
    if p.exists() {
        let cloud = implicit_clip::points::read_points(&p)?;
        let t0 = Instant::now();
        let p = poisson::PoissonSurface::new(
            &cloud.points,
            &cloud.normals,
            &poisson::PoissonParams::default(),
        )?;
        notes.push(format!(
            "the gargoyle's screened Poisson reconstruction (depth 8): {:.2} s, not in the rows",
            t0.elapsed().as_secs_f64()
        ));
        Ok((Arc::new(p), "gargoyle Poisson".into()))
    } else {
        notes.push(format!(
            "{} is absent: the rows use the unit sphere",
            p.display()
        ));
        Ok((
            Arc::new(implicit_clip::Sphere {
                center: DVec3::ZERO,
                r: 1.0,
            }),
            "unit sphere".into(),
        ))
    }
}

fn sites(shape: &dyn Implicit, n: usize) -> Result<Vec<DVec3>> {
    let s = implicit_clip::sample_inside(shape, n, 0, n.saturating_mul(10_000));
    if s.len() < n {
        return Err(format!("only {} of {n} sites fell inside the shape", s.len()).into());
    }
    Ok(s)
}

fn flat(s: &[DVec3]) -> Vec<f64> {
    s.iter().flat_map(|p| p.to_array()).collect()
}

/// 10 Lloyd iterations with `method`: seconds, final criteria and the final sites.
fn ten(
    shape: &Arc<dyn Implicit>,
    x: &[DVec3],
    method: Method,
    volume: f64,
) -> Result<(f64, Criteria, Vec<f64>)> {
    let opts = ClipOptions {
        method,
        tolerance: tolerance(shape.as_ref()),
        ..ClipOptions::default()
    };
    let d = Tessellated::new(ImplicitDomain::new(shape.clone(), opts, Some(volume))?);
    let t0 = Instant::now();
    let out = lloyd(&d, &flat(x), Stop::iterations(10), |_| true)?;
    let secs = t0.elapsed().as_secs_f64();
    let gs: Vec<f64> = out.eval.cells.iter().map(|c| c.g).collect();
    Ok((
        secs,
        Criteria::of(&gs, d.dim()).ok_or("no cell")?,
        out.sites,
    ))
}

/// The root tolerance: 1e-6 of the bounding box's diagonal (`vcvt`'s default).
fn tolerance(shape: &dyn Implicit) -> f64 {
    let (lo, hi) = shape.bbox();
    1e-6 * (hi - lo).length()
}

/// Runs the benchmark.
pub fn implicit(args: &ImplicitArgs) -> Result<()> {
    let mut notes = Vec::new();
    let mut md = String::new();
    let (f, name) = shape(&mut notes)?;
    let scale = if args.quick { 10 } else { 1 };
    writeln!(md, "## Table 5.4 site counts: {name}\n")?;
    writeln!(md, "Seconds on this machine ({}), sites uniform at random inside the shape (seed 0), tolerance 1e-6 of the box diagonal, bisection. \"0 it.\": one CVT1 clip (median of {} runs); \"10 it.\": 10 Lloyd iterations (11 clips). Speed-up = thesis / ours; target {TARGET}x. The thesis's rows are other reconstructions (named) at these site counts.\n", crate::reproduce_ch4::machine(), args.runs.max(1))?;
    writeln!(md, "| sites | thesis data | CVT1 (0 it.) ours / thesis | speed-up | CVT1 (10 it.) ours / thesis | speed-up | CVT2 (10 it.) ours / thesis | speed-up | Gmean after CVT1 (10 it.) |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|")?;
    let held = |r: f64| if r >= TARGET { "held" } else { "not held" };
    for (n, data, t0th, t1th, t2th) in ROWS {
        if !wanted(&args.only, &n.to_string()) {
            continue;
        }
        let n = n / scale;
        eprintln!("{name}: {n} sites");
        let x = sites(f.as_ref(), n)?;
        let opts = ClipOptions {
            tolerance: tolerance(f.as_ref()),
            ..ClipOptions::default()
        };
        let mut t = Vec::new();
        let mut volume = 0.0;
        for _ in 0..args.runs.max(1) {
            let t0 = Instant::now();
            let c = clip_implicit(f.as_ref(), &x, &opts)?;
            t.push(t0.elapsed().as_secs_f64());
            volume = c.volume();
        }
        let t0 = median(&t).unwrap_or(f64::NAN);
        let (t1, c1, _) = ten(&f, &x, Method::Cvt1, volume)?;
        let (t2, _, _) = ten(&f, &x, Method::Cvt2, volume)?;
        eprintln!("  0 it. {t0:.3} s, CVT1 10 it. {t1:.2} s, CVT2 10 it. {t2:.2} s");
        writeln!(
            md,
            "| {n} | {data} | {t0:.3} / {t0th} | {:.1}x ({}) | {t1:.2} / {t1th} | {:.1}x ({}) | {t2:.2} / {t2th} | {:.1}x ({}) | {:.5} |",
            t0th / t0,
            held(t0th / t0),
            t1th / t1,
            held(t1th / t1),
            t2th / t2,
            held(t2th / t2),
            c1.g_mean
        )?;
    }
    let fig_dir = if args.quick {
        workspace_root().join("bench-out/implicit")
    } else {
        workspace_root().join("docs/results/implicit")
    };
    let md_dir = fig_dir.parent().map(PathBuf::from).unwrap_or_default();
    if wanted(&args.only, "gargoyle") {
        let n = 100_000 / scale;
        eprintln!("gargoyle CVT: {n} sites");
        let x = sites(f.as_ref(), n)?;
        let opts = ClipOptions {
            tolerance: tolerance(f.as_ref()),
            ..ClipOptions::default()
        };
        let volume = clip_implicit(f.as_ref(), &x, &opts)?.volume();
        let (t1, c1, xs) = ten(&f, &x, Method::Cvt2, volume)?;
        let png = fig_dir.join("gargoyle-cvt2.png");
        let title = format!("{name}, {n} sites, CVT2, 10 Lloyd iterations");
        implicit_picture(f.as_ref(), &xs, Method::Cvt2, &[], &title, &png)?;
        writeln!(md, "\n## {name}: a CVT with {n} sites\n")?;
        writeln!(md, "Random sites, 10 Lloyd iterations with CVT2 clipping: {t1:.2} s; Gmean {:.5}, Gmax {:.5}.\n", c1.g_mean, c1.g_max)?;
        writeln!(md, "![{title}]({})\n", figures::link(&md_dir, &png))?;
    }
    if wanted(&args.only, "features") {
        // Figure 5.3: the characteristic box, CVT1 without and with sharp-feature points
        let b = implicit_clip::BoxShape {
            half: DVec3::new(1.0, 1.0, 1.0),
        };
        let n = 2000 / scale.min(4);
        let x = sites(&b, n)?;
        let spacing = (8.0 / n as f64).cbrt();
        let feats = b.feature_points(spacing);
        writeln!(
            md,
            "\n## Figure 5.3: a box, CVT1 without and with sharp-feature points ({n} sites)\n"
        )?;
        writeln!(md, "Random sites inside the box [-1, 1]^3 (seed 0), 10 Lloyd iterations with CVT1, then the final clip drawn without and with the box's {} edge and corner points (spacing {spacing:.3}). Volume error: exact 8.\n", feats.len())?;
        let bf: Arc<dyn Implicit> = Arc::new(b);
        let (_, _, xs) = ten(&bf, &x, Method::Cvt1, 8.0)?;
        for (label, fp) in [("without", Vec::new()), ("with", feats)] {
            let png = fig_dir.join(format!("fig5_3-{label}-features.png"));
            let title = format!("box, {n} sites, CVT1 {label} feature points");
            let v = implicit_picture(bf.as_ref(), &xs, Method::Cvt1, &fp, &title, &png)?;
            writeln!(
                md,
                "- {label} feature points: volume {v:.5} ({:+.3}%) ![{title}]({})",
                (v - 8.0) / 8.0 * 100.0,
                figures::link(&md_dir, &png)
            )?;
        }
    }
    for n in &notes {
        writeln!(md, "\nNote: {n}")?;
    }
    print!("{md}");
    std::fs::create_dir_all(&md_dir)?;
    // `--only` writes its rows apart, leaving the full run's file as it is
    let file = md_dir.join(if args.quick {
        "implicit-quick.md".to_string()
    } else if args.only.is_empty() {
        "implicit.md".to_string()
    } else {
        format!("implicit-{}.md", args.only.join("-"))
    });
    std::fs::write(
        &file,
        format!(
            "# `cargo xtask bench implicit`{}\n\n{md}",
            if args.quick { " --quick" } else { "" }
        ),
    )?;
    eprintln!("wrote {}", file.display());
    Ok(())
}

/// Clips `sites` (flat) with `method` and `features` and draws the 3D cut; returns the volume.
fn implicit_picture(
    shape: &dyn Implicit,
    sites: &[f64],
    method: Method,
    features: &[DVec3],
    title: &str,
    png: &std::path::Path,
) -> Result<f64> {
    let pts: Vec<DVec3> = sites
        .chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect();
    let c = clip_implicit(
        shape,
        &pts,
        &ClipOptions {
            method,
            tolerance: tolerance(shape),
            features: features.to_vec(),
            meshes: true,
            ..ClipOptions::default()
        },
    )?;
    let meshes = &c.meshes;
    let cells = &c.cells;
    let (mut rgb, _) = cvt_render::tessellation::render3(cells, meshes)?;
    cvt_render::tessellation::draw_title(&mut rgb, title)?;
    cvt_render::save_png(
        png,
        &rgb,
        cvt_render::tessellation::WIDTH,
        cvt_render::tessellation::HEIGHT,
    )?;
    Ok(c.volume())
}
