//! `cargo xtask bench poisson [--depth 8] [--runs 3]`: screened Poisson reconstruction of the
//! gargoyle (`../shared/pointclouds/gargoyle.ply`), ours (`poisson::PoissonSurface`) against
//! Kazhdan's as geogram wraps it (`GEO::PoissonReconstruction`, driver
//! `xtask/cpp/geogram_poisson.cpp`, built into `bench-out/` on first use), side by side at the
//! same depth: median seconds of `--runs` runs each, our surface extracted by marching cubes of
//! our function on the finest-depth grid (`2^depth` cells over the reconstruction cube, iso 0),
//! then Dmean / Drmse of ours against Kazhdan's (`regularity::surface::accuracy`), the mean /
//! RMS distance from the input points to each surface, all also as a fraction of the bounding
//! box diagonal of the points, and whether each surface is a closed oriented manifold.
//! Writes the table to stdout and `bench-out/poisson.md`, and a picture of both surfaces
//! (coloured by the distance to the other one) to `bench-out/poisson.png`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use glam::DVec3;
use poisson::{PoissonParams, PoissonSurface};
use rayon::prelude::*;
use regularity::surface::{accuracy, TriSurface};

use crate::harness::{median, workspace_root, Result};

/// Options of `cargo xtask bench poisson`.
#[derive(Debug, Clone, clap::Args)]
pub struct PoissonArgs {
    /// Octree depth of both reconstructions.
    #[arg(long, default_value_t = 8)]
    pub depth: u32,
    /// Timed runs of each (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Evaluation points per surface of the accuracy metrics.
    #[arg(long, default_value_t = 200_000)]
    pub samples: usize,
}

/// The goal of the comparison: within this fraction of the diagonal of Kazhdan's surface.
const GOAL: f64 = 1e-3;

/// The driver's source, relative to the workspace root.
const SOURCE: &str = "xtask/cpp/geogram_poisson.cpp";

/// `bench-out/geogram_poisson`, compiled against the geogram library when missing or older
/// than its source (`geogram::ensure_program`).
fn ensure_poisson_driver(root: &Path) -> Result<PathBuf> {
    crate::geogram::ensure_program(root, SOURCE, "geogram_poisson")
}

/// One run of the driver: its seconds (reconstruction only) and the surface it wrote.
fn run_kazhdan(bin: &Path, cloud: &Path, depth: u32, out: &Path) -> Result<f64> {
    // Passive waiting: geogram runs OpenMP on every core, and on a shared machine spinning
    // threads measure the neighbours' load rather than the algorithm.
    let o = Command::new(bin)
        .env("OMP_WAIT_POLICY", "passive")
        .arg(cloud)
        .arg(depth.to_string())
        .arg(out)
        .output()?;
    if !o.status.success() {
        return Err(format!(
            "{} failed: {}",
            bin.display(),
            String::from_utf8_lossy(&o.stderr)
        )
        .into());
    }
    let line = String::from_utf8_lossy(&o.stdout);
    let v: serde_json::Value = serde_json::from_str(line.trim())?;
    v["seconds"]
        .as_f64()
        .ok_or_else(|| "driver printed no seconds".into())
}

/// Our surface: the reconstruction and its marching-cubes mesh on the finest-depth grid.
fn extract(s: &PoissonSurface, depth: u32) -> Result<marching_cubes::Mesh> {
    let n = 1usize << depth;
    let (values, origin, h) = s.sample_grid(n);
    let grid = marching_cubes::Grid::new(&values, [n + 1; 3]).with_frame(origin, DVec3::splat(h));
    Ok(marching_cubes::marching_cubes(&grid, 0.0)?)
}

/// Mean and RMS distance from `points` to `surface`.
fn point_distances(points: &[DVec3], surface: &TriSurface) -> Result<(f64, f64)> {
    let d: Vec<f64> = points
        .par_iter()
        .map(|p| surface.closest_face(*p).map(|(_, c)| (c - *p).length()))
        .collect::<std::result::Result<_, _>>()?;
    let n = d.len() as f64;
    Ok((
        d.iter().sum::<f64>() / n,
        (d.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
    ))
}

/// Distance from each triangle's centroid of `a` to the surface `b` (the picture's colour).
fn triangle_distances(a: &TriSurface, b: &TriSurface) -> Vec<f64> {
    a.triangles()
        .par_iter()
        .map(|t| {
            let v = a.vertices();
            let c = (v[t[0] as usize] + v[t[1] as usize] + v[t[2] as usize]) / 3.0;
            b.closest_face(c)
                .map_or(f64::NAN, |(_, q)| (q - c).length())
        })
        .collect()
}

/// Both surfaces side by side, each coloured by its distance to the other.
fn picture(path: &Path, ours: &TriSurface, his: &TriSurface, diag: f64) -> Result<()> {
    use cvt_render::surface::{render_surface, SurfacePlot, View};
    let range = (0.0, 2.0 * GOAL * diag);
    let view = View {
        azimuth: 200.0,
        elevation: 10.0,
    };
    let mut frames = Vec::new();
    for (s, other, title) in [
        (his, ours, "Kazhdan (geogram)"),
        (ours, his, "ours (poisson crate)"),
    ] {
        let values = triangle_distances(s, other);
        let plot = SurfacePlot {
            vertices: s.vertices(),
            triangles: s.triangles(),
            values: &values,
            range,
            label: "distance to the other surface",
            title,
            view,
        };
        frames.push(render_surface(&plot)?);
    }
    let (rgb, w, h) = cvt_render::sheet::contact_sheet(&frames, 2, 1)?;
    cvt_render::save_png(path, &rgb, w, h)?;
    Ok(())
}

/// The benchmark: the comparison's page to stdout and `bench-out/poisson.md`, its picture in
/// `bench-out/poisson.png`.
pub fn poisson(args: &PoissonArgs) -> Result<()> {
    let root = workspace_root();
    let pic = root.join("bench-out/poisson.png");
    let md = compare(args, &pic, "poisson.png")?;
    print!("{md}");
    std::fs::write(root.join("bench-out/poisson.md"), &md)?;
    Ok(())
}

/// Ours and Kazhdan's on the gargoyle side by side (the module docs): the markdown of the
/// comparison, its picture written to `pic` and linked as `link`. Used by `bench poisson` and
/// by `reproduce ch5`.
pub fn compare(args: &PoissonArgs, pic: &Path, link: &str) -> Result<String> {
    let root = workspace_root();
    let cloud_path = root.join("../shared/pointclouds/gargoyle.ply");
    if !cloud_path.exists() {
        return Err(format!("{}: the gargoyle is missing", cloud_path.display()).into());
    }
    let cloud = mesh_io::points::read_points(&cloud_path)?;
    let bin = ensure_poisson_driver(&root)?;
    let his_obj = root.join("bench-out/poisson-kazhdan.obj");
    let runs = args.runs.max(1);
    let params = PoissonParams {
        depth: args.depth,
        ..Default::default()
    };
    let (mut t_his, mut t_ours, mut t_mc) = (Vec::new(), Vec::new(), Vec::new());
    let mut ours = None;
    for _ in 0..runs {
        t_his.push(run_kazhdan(&bin, &cloud_path, args.depth, &his_obj)?);
        let t = Instant::now();
        let s = PoissonSurface::new(&cloud.points, &cloud.normals, &params)?;
        t_ours.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let mesh = extract(&s, args.depth)?;
        t_mc.push(t.elapsed().as_secs_f64());
        ours = Some((s, mesh));
    }
    let (surface, mesh) = ours.expect("at least one run");
    let his = mesh_io::load(&his_obj)?;
    let his_mc = marching_cubes::Mesh {
        vertices: his.vertices.clone(),
        triangles: his.triangles.clone(),
    };
    let ours_tri = TriSurface::new(mesh.vertices.clone(), mesh.triangles.clone())?;
    let his_tri = TriSurface::new(his.vertices.clone(), his.triangles.clone())?;
    let acc = accuracy(&ours_tri, &his_tri, args.samples, 0)?;
    let (lo, hi) = cloud
        .points
        .iter()
        .fold((cloud.points[0], cloud.points[0]), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let diag = (hi - lo).length();
    let (p_ours, p_his) = (
        point_distances(&cloud.points, &ours_tri)?,
        point_distances(&cloud.points, &his_tri)?,
    );
    let med = |v: &[f64]| median(v).unwrap_or(f64::NAN);
    let mut md = String::new();
    writeln!(
        md,
        "# Screened Poisson reconstruction: ours against Kazhdan's (geogram)\n"
    )?;
    writeln!(md, "`cargo xtask bench poisson --depth {} --runs {runs}`; gargoyle, {} oriented points, bounding-box diagonal {diag:.4}; median of {runs} runs.\n", args.depth, cloud.points.len())?;
    writeln!(md, "| | Kazhdan (geogram) | ours |")?;
    writeln!(md, "|---|---|---|")?;
    writeln!(md, "| seconds, reconstruction | {:.3} (incl. its marching cubes) | {:.3} (+ {:.3} marching cubes on {}^3) |", med(&t_his), med(&t_ours), med(&t_mc), 1u32 << args.depth)?;
    writeln!(
        md,
        "| vertices / triangles | {} / {} | {} / {} |",
        his.vertices.len(),
        his.triangles.len(),
        mesh.vertices.len(),
        mesh.triangles.len()
    )?;
    writeln!(
        md,
        "| closed oriented manifold | {} | {} |",
        his_mc.topology().is_closed_oriented_manifold(),
        mesh.topology().is_closed_oriented_manifold()
    )?;
    writeln!(
        md,
        "| points to surface, mean | {:.5} ({:.4} % diag) | {:.5} ({:.4} % diag) |",
        p_his.0,
        100.0 * p_his.0 / diag,
        p_ours.0,
        100.0 * p_ours.0 / diag
    )?;
    writeln!(
        md,
        "| points to surface, RMS | {:.5} ({:.4} % diag) | {:.5} ({:.4} % diag) |",
        p_his.1,
        100.0 * p_his.1 / diag,
        p_ours.1,
        100.0 * p_ours.1 / diag
    )?;
    writeln!(md, "\nOurs against Kazhdan's ({} evaluation points, both surfaces together): Dmean {:.5} ({:.4} % diag), Drmse {:.5} ({:.4} % diag), Dmax {:.4} ({:.3} % diag), Nmean {:.2} deg.", acc.samples, acc.d_mean, 100.0 * acc.d_mean / diag, acc.d_rmse, 100.0 * acc.d_rmse / diag, acc.d_max, 100.0 * acc.d_max / diag, acc.n_mean)?;
    let within = acc.d_mean / diag <= GOAL;
    let faster = med(&t_ours) <= med(&t_his);
    writeln!(md, "\nGoal: Dmean within {:.1} % of the diagonal: **{}**; at most Kazhdan's time (reconstruction): **{}**.", 100.0 * GOAL, if within { "met" } else { "not met" }, if faster { "met" } else { "not met" })?;
    let tm = surface.timings();
    writeln!(md, "\nOur phases (last run): tree {:.3} s, divergence {:.3} s, solve {:.3} s, iso-value {:.3} s; {} nodes {:?}; iso-value {:.5}; finest depth reached {}.", tm.tree.as_secs_f64(), tm.divergence.as_secs_f64(), tm.solve.as_secs_f64(), tm.iso.as_secs_f64(), surface.node_count(), surface.nodes_per_depth(), surface.iso_value(), surface.finest_depth())?;
    match picture(pic, &ours_tri, &his_tri, diag) {
        Ok(()) => writeln!(md, "\n![both surfaces, coloured by the distance to the other one (left Kazhdan's, right ours)]({link})")?,
        Err(e) => writeln!(md, "\n(no picture: {e})")?,
    }
    Ok(md)
}
