//! Thesis section 6.1 for `cargo xtask reproduce ch6`: Table 6.1 (computation times of
//! clipped Voronoi diagrams) and Figures 6.1-6.3 (clipped cells), from
//! `xtask/configs/ch6-clip.ron`.
//!
//! Each row samples its sites uniformly at random inside the shape
//! (`voronoi_clip::mesh::sample_inside`, seeded), then times one clip of all cells by the exact
//! mesh clipper (`voronoi_clip::clip`, what `vcvt clip --mesh` runs) `runs` times, and checks
//! that the cell volumes add up to the mesh's volume. The pictures clip a row's sites again
//! with the cells' boundary meshes (not timed) and draw the cells behind a plane through the
//! middle, shrunk and flat-shaded in distinct colours, with `cvt_render::surface`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use cvt_render::surface::{render_surface, SurfacePlot, View};
use glam::DVec3;
use serde::Deserialize;
use voronoi_clip::mesh::{self, TriMesh};
use voronoi_clip::{ClipOptions, Clipped};

use crate::harness::{median, workspace_root, Result};

/// One row of Table 6.1 in the config.
#[derive(Debug, Deserialize)]
struct RowSpec {
    /// The row's name, referred to by [`PictureSpec::row`].
    key: String,
    /// The thesis's shape name.
    shape: String,
    /// The thesis figure that shows the shape.
    figure: String,
    /// The mesh, relative to the workspace root.
    mesh: String,
    /// The thesis mesh's vertices and triangles, thousands.
    thesis_vertices_k: f64,
    thesis_triangles_k: f64,
    /// Random sites inside the shape.
    sites: usize,
    /// Table 6.1's time; `None` for a row the thesis does not have.
    thesis_seconds: Option<f64>,
    /// Also run by `--quick`.
    #[serde(default)]
    quick: bool,
}

/// One picture (Figures 6.1-6.3) in the config.
#[derive(Debug, Deserialize)]
struct PictureSpec {
    /// The file name without `.png`.
    name: String,
    /// The [`RowSpec::key`] whose mesh and sites are drawn.
    row: String,
    /// Azimuth and elevation in degrees (`cvt_render::surface::View`).
    view: (f64, f64),
    /// The model's up axis is `y`: turned to `z` up for the picture.
    y_up: bool,
    /// Each cell is shrunk towards its centroid by this factor.
    shrink: f64,
    /// The sentence under the picture.
    caption: String,
}

/// `xtask/configs/ch6-clip.ron`.
#[derive(Debug, Deserialize)]
struct Config {
    seed: u64,
    runs: usize,
    quick_runs: usize,
    volume_tolerance: f64,
    thesis_machine: String,
    rows: Vec<RowSpec>,
    absent: Vec<String>,
    pictures: Vec<PictureSpec>,
}

/// A row's loaded mesh and sampled sites, kept for its pictures.
struct Loaded {
    mesh: TriMesh,
    sites: Vec<DVec3>,
}

/// A measured row.
struct Measured {
    vertices: usize,
    triangles: usize,
    seconds: f64,
    rel_volume_error: f64,
    /// What loading the mesh said (kept warnings).
    warnings: Vec<String>,
}

/// A row's outcome: measured, or why not.
enum Outcome {
    Done(Measured),
    Skipped(String),
}

/// Runs Table 6.1 and Figures 6.1-6.3 (`quick`: the rows marked `quick`, `quick_runs` runs),
/// writes the pictures into `fig_dir` and returns the Markdown section; its image links are
/// relative to `fig_dir`'s parent (where `ch6.md` lives), e.g. `ch6/clip-dragon-1k.png`.
pub fn clip_section(quick: bool, fig_dir: &Path) -> Result<String> {
    let (cfg_path, cfg): (PathBuf, Config) = crate::reproduce::load_config("ch6-clip.ron")?;
    std::fs::create_dir_all(fig_dir).map_err(|e| format!("{}: {e}", fig_dir.display()))?;
    let runs = if quick { cfg.quick_runs } else { cfg.runs }.max(1);
    let rows: Vec<&RowSpec> = cfg.rows.iter().filter(|r| !quick || r.quick).collect();
    let mut loaded: Vec<(String, Loaded)> = Vec::new();
    let mut outcomes = Vec::with_capacity(rows.len());
    for spec in &rows {
        let (outcome, kept) = run_row(spec, cfg.seed, runs)?;
        outcomes.push(outcome);
        if let Some(l) = kept.filter(|_| wanted(&cfg, &spec.key)) {
            loaded.push((spec.key.clone(), l));
        }
    }
    let pictures = draw_pictures(&cfg, &loaded, fig_dir)?;
    let md_dir = fig_dir.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(section(
        &cfg, &cfg_path, quick, runs, &rows, &outcomes, &pictures, &md_dir,
    ))
}

/// Does a picture draw row `key`?
fn wanted(cfg: &Config, key: &str) -> bool {
    cfg.pictures.iter().any(|p| p.row == key)
}

/// Loads the mesh (a self-intersecting one as it is, with a warning), `None` when absent.
fn load_mesh(path: &Path) -> Result<Option<(TriMesh, Vec<String>)>> {
    if !path.exists() {
        return Ok(None);
    }
    let (m, report) = match mesh::load_validated(path) {
        Err(e @ mesh::MeshError::SelfIntersection { .. }) => {
            let checks = mesh::Checks {
                self_intersections: false,
            };
            let (m, mut r) = mesh::load_validated_with(path, checks)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            r.warnings.push(format!("{e}: clipped as it is"));
            (m, r)
        }
        other => other.map_err(|e| format!("{}: {e}", path.display()))?,
    };
    Ok(Some((m, report.warnings)))
}

/// One row: load, sample, time the clip, check the volumes. The mesh and sites come back too.
fn run_row(spec: &RowSpec, seed: u64, runs: usize) -> Result<(Outcome, Option<Loaded>)> {
    let path = workspace_root().join(&spec.mesh);
    let Some((mesh, warnings)) = load_mesh(&path)? else {
        let why = format!("skipped: {} absent", spec.mesh);
        return Ok((Outcome::Skipped(why), None));
    };
    let sites = mesh::sample_inside(&mesh, spec.sites, seed);
    if sites.len() != spec.sites {
        let why = format!("skipped: sampling gave {} sites", sites.len());
        return Ok((Outcome::Skipped(why), None));
    }
    eprintln!("ch6 clip: {} ({} sites) ...", spec.key, spec.sites);
    let (seconds, sum) = time_clip(&mesh, &sites, runs)?;
    let volume = mesh.volume();
    let m = Measured {
        vertices: mesh.vertices.len(),
        triangles: mesh.triangles.len(),
        seconds,
        rel_volume_error: (sum - volume).abs() / volume.abs(),
        warnings,
    };
    eprintln!("ch6 clip: {}: {:.4} s", spec.key, m.seconds);
    Ok((Outcome::Done(m), Some(Loaded { mesh, sites })))
}

/// The clip without cell meshes on all cores: the median seconds of `runs` and the
/// (compensated) sum of the cell volumes of the first run.
fn time_clip(mesh: &TriMesh, sites: &[DVec3], runs: usize) -> Result<(f64, f64)> {
    let opts = ClipOptions {
        threads: 0,
        meshes: false,
        winding: false,
    };
    let mut secs = Vec::with_capacity(runs);
    let mut sum = None;
    for _ in 0..runs {
        let t = Instant::now();
        let c = voronoi_clip::clip(mesh, sites, &opts)?;
        secs.push(t.elapsed().as_secs_f64());
        sum.get_or_insert_with(|| volume_sum(&c));
    }
    Ok((median(&secs).unwrap_or(f64::NAN), sum.unwrap_or(f64::NAN)))
}

/// The cells' volumes summed with compensation.
fn volume_sum(c: &Clipped) -> f64 {
    c.cells
        .iter()
        .map(|c| c.volume)
        .collect::<regularity::CompensatedSum>()
        .value()
}

/// A drawn picture: its file and caption.
struct Picture {
    path: PathBuf,
    caption: String,
    title: String,
}

/// Draws the pictures whose rows ran.
fn draw_pictures(
    cfg: &Config,
    loaded: &[(String, Loaded)],
    fig_dir: &Path,
) -> Result<Vec<Picture>> {
    let mut out = Vec::new();
    for p in &cfg.pictures {
        let Some((_, l)) = loaded.iter().find(|(k, _)| *k == p.row) else {
            continue;
        };
        let path = fig_dir.join(format!("{}.png", p.name));
        let title = format!("{}: {} clipped cells, cut", p.row, l.sites.len());
        cut_png(l, p, &title, &path)?;
        out.push(Picture {
            path,
            caption: p.caption.clone(),
            title,
        });
    }
    Ok(out)
}

/// `p` with `z` up for the pictures.
fn up(p: DVec3, y_up: bool) -> DVec3 {
    if y_up {
        DVec3::new(p.x, -p.z, p.y)
    } else {
        p
    }
}

/// A well-spread value in `[0, 1)` for cell `k` (neighbouring indices far apart in colour).
fn scramble(k: usize) -> f64 {
    ((k as f64) * 0.618_033_988_749_895).fract()
}

/// The direction towards the viewer of `view` (azimuth, elevation in degrees), as in
/// `cvt_render::surface`.
fn towards_viewer(view: (f64, f64)) -> DVec3 {
    let (a, e) = (view.0.to_radians(), view.1.to_radians());
    DVec3::new(a.sin() * e.cos(), -a.cos() * e.cos(), e.sin())
}

/// The cells' triangles as one surface: the cells whose centroid lies behind the plane through
/// the mesh's box centre facing the viewer, each shrunk by `shrink` about its centroid, one
/// scrambled value per cell.
fn cut_cells(c: &Clipped, p: &PictureSpec, centre: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<f64>) {
    let w = towards_viewer(p.view);
    let (mut verts, mut tris, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    for (i, (cell, m)) in c.cells.iter().zip(&c.meshes).enumerate() {
        let g = up(cell.centroid, p.y_up);
        if m.triangles.is_empty() || (g - centre).dot(w) > 0.0 {
            continue;
        }
        let base = verts.len() as u32;
        verts.extend(
            m.vertices
                .iter()
                .map(|&v| g + p.shrink * (up(v, p.y_up) - g)),
        );
        tris.extend(m.triangles.iter().map(|t| t.map(|k| k + base)));
        vals.extend(std::iter::repeat_n(scramble(i), m.triangles.len()));
    }
    (verts, tris, vals)
}

/// Clips `l`'s sites with their cell meshes and draws the cut to `png`.
fn cut_png(l: &Loaded, p: &PictureSpec, title: &str, png: &Path) -> Result<()> {
    let opts = ClipOptions {
        threads: 0,
        meshes: true,
        winding: false,
    };
    let c = voronoi_clip::clip(&l.mesh, &l.sites, &opts)?;
    let (lo, hi) = l
        .mesh
        .vertices
        .iter()
        .map(|&v| up(v, p.y_up))
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let (verts, tris, vals) = cut_cells(&c, p, 0.5 * (lo + hi));
    let (rgb, w, h) = render_surface(&SurfacePlot {
        vertices: &verts,
        triangles: &tris,
        values: &vals,
        range: (0.0, 1.0),
        label: "cell (colours scrambled)",
        title,
        view: View {
            azimuth: p.view.0,
            elevation: p.view.1,
        },
    })?;
    cvt_render::save_png(png, &rgb, w, h).map_err(|e| format!("{}: {e}", png.display()))?;
    Ok(())
}

/// Seconds: four decimals below 10 s, else two.
fn secs(x: f64) -> String {
    if x < 10.0 {
        format!("{x:.4}")
    } else {
        format!("{x:.2}")
    }
}

/// A ratio as `41x`, `6.2x` below 10.
fn times(r: f64) -> String {
    if r < 10.0 {
        format!("{r:.1}x")
    } else {
        format!("{r:.0}x")
    }
}

/// Thousands with one decimal (`0.6`, `100.0`).
fn kilo(n: usize) -> String {
    format!("{:.1}", n as f64 / 1000.0)
}

/// A thesis number in thousands, as few decimals as it has.
fn thesis_k(x: f64) -> String {
    format!("{x}")
}

/// The table's cells of one row.
fn table_row(spec: &RowSpec, o: &Outcome, tol: f64) -> Vec<String> {
    let mut v = vec![
        spec.shape.clone(),
        spec.figure.clone(),
        String::new(),
        String::new(),
        kilo(spec.sites),
        spec.thesis_seconds
            .map_or("—".into(), |s| format!("{s:.2}")),
    ];
    match o {
        Outcome::Skipped(why) => {
            v[2] = format!("— / {}", thesis_k(spec.thesis_vertices_k));
            v[3] = format!("— / {}", thesis_k(spec.thesis_triangles_k));
            v.extend([why.clone(), "—".into(), "—".into()]);
        }
        Outcome::Done(m) => {
            v[2] = format!(
                "{} / {}",
                kilo(m.vertices),
                thesis_k(spec.thesis_vertices_k)
            );
            v[3] = format!(
                "{} / {}",
                kilo(m.triangles),
                thesis_k(spec.thesis_triangles_k)
            );
            let ratio = spec
                .thesis_seconds
                .map_or("—".into(), |t| times(t / m.seconds));
            let held = if m.rel_volume_error < tol {
                "held"
            } else {
                "**not held**"
            };
            v.extend([
                secs(m.seconds),
                ratio,
                format!("{:.1e}: {held}", m.rel_volume_error),
            ]);
        }
    }
    v
}

/// Table 6.1 beside ours, as Markdown.
fn table(cfg: &Config, rows: &[&RowSpec], outcomes: &[Outcome], runs: usize) -> String {
    let header: Vec<String> = [
        "shape".to_string(),
        "thesis figure".into(),
        "vertices (k): ours / thesis".into(),
        "triangles (k): ours / thesis".into(),
        "sites (k)".into(),
        "thesis time (s)".into(),
        format!("our time (s, median of {runs})"),
        "ratio thesis / ours".into(),
        format!("volume check: rel. diff. < {:.0e}", cfg.volume_tolerance),
    ]
    .into();
    let body: Vec<Vec<String>> = rows
        .iter()
        .zip(outcomes)
        .map(|(s, o)| table_row(s, o, cfg.volume_tolerance))
        .collect();
    crate::harness::markdown_table(&header, &body)
}

/// The notes under the table: mesh files, absent shapes, mesh warnings (once a mesh).
fn notes(cfg: &Config, rows: &[&RowSpec], outcomes: &[Outcome], quick: bool) -> String {
    let mut md = String::new();
    let root = format!("{}/", workspace_root().display());
    let mut seen: Vec<&str> = Vec::new();
    for (s, o) in rows.iter().zip(outcomes) {
        if seen.contains(&s.mesh.as_str()) {
            continue;
        }
        seen.push(&s.mesh);
        let _ = write!(md, "- {}: `{}`", s.shape, s.mesh);
        if let Outcome::Done(m) = o {
            for w in &m.warnings {
                let _ = write!(md, "; {}", w.replace(&root, ""));
            }
        }
        md.push('\n');
    }
    for a in &cfg.absent {
        let _ = writeln!(md, "- {a}: the shape is not available here, no row.");
    }
    if quick {
        md.push_str("- `--quick`: only the rows marked `quick` in the config, one run each.\n");
    }
    md
}

/// The section's opening paragraph.
fn intro(cfg: &Config, cfg_path: &Path, runs: usize) -> String {
    let threads = rayon::current_num_threads();
    let build = if cfg!(debug_assertions) {
        "a build with debug assertions (times only indicative)"
    } else {
        "a release build"
    };
    format!(
        "From `{}`. Sites uniformly random inside the shape \
         (`voronoi_clip::mesh::sample_inside`, seed {}); the time is one clip of all cells by \
         the exact mesh clipper (`voronoi_clip::clip`, what `vcvt clip --mesh` runs, without \
         cell meshes), the median of {runs} run(s), on {threads} thread(s), {build}; the \
         thesis's on one core ({}). Loading the mesh and sampling the sites are not timed. \
         The check: the cells' volumes (compensated sum) against the mesh's volume.\n",
        cfg_path
            .strip_prefix(workspace_root())
            .unwrap_or(cfg_path)
            .display(),
        cfg.seed,
        cfg.thesis_machine
    )
}

/// The whole section.
fn section(
    cfg: &Config,
    cfg_path: &Path,
    quick: bool,
    runs: usize,
    rows: &[&RowSpec],
    outcomes: &[Outcome],
    pictures: &[Picture],
    md_dir: &Path,
) -> String {
    let mut md =
        String::from("## Clipped Voronoi diagrams (thesis 6.1, Table 6.1, Figures 6.1-6.3)\n\n");
    md.push_str(&intro(cfg, cfg_path, runs));
    md.push('\n');
    md.push_str(&table(cfg, rows, outcomes, runs));
    md.push('\n');
    md.push_str(&notes(cfg, rows, outcomes, quick));
    for p in pictures {
        let link = crate::figures::link(md_dir, &p.path);
        let _ = writeln!(md, "\n![{}]({link})\n\n{}", p.title, p.caption);
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quick section on the shared models: the table and a held volume check.
    #[test]
    fn quick_section_has_table_and_volume_check() {
        let ball = workspace_root().join("../shared/models/ball.obj");
        if !ball.exists() {
            eprintln!("note: {} absent, test skipped", ball.display());
            return;
        }
        let dir = std::env::temp_dir().join(format!("xtask-ch6-clip-{}", std::process::id()));
        let fig_dir = dir.join("ch6");
        let md = clip_section(true, &fig_dir).unwrap();
        println!("{md}");
        assert!(md.starts_with("## Clipped Voronoi diagrams (thesis 6.1"));
        assert!(md.contains("| shape"), "no table header");
        assert!(md.contains("thesis time (s)"));
        assert!(md.contains(": held"), "no held volume check");
        assert!(!md.contains("not held"));
        assert!(md.contains("](ch6/clip-ball-1k.png)"));
        assert!(fig_dir.join("clip-ball-1k.png").exists());
        if std::env::var_os("XTASK_KEEP").is_none() {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }

    /// The full run (every row, the config's runs), by hand (`XTASK_KEEP=1` keeps the
    /// pictures in the temporary folder):
    /// `cargo test -p xtask --profile test reproduce_ch6_clip -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn full_section() {
        let dir = std::env::temp_dir().join(format!("xtask-ch6-clip-full-{}", std::process::id()));
        let t = Instant::now();
        let md = clip_section(false, &dir.join("ch6")).unwrap();
        println!("{md}\n{:.1} s in all", t.elapsed().as_secs_f64());
        assert!(!md.contains("not held"));
        if std::env::var_os("XTASK_KEEP").is_none() {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}
