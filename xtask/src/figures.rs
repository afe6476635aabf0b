//! The pictures of `cargo xtask reproduce`: tessellations coloured by G (2D cells filled, 3D a
//! cut), G histograms and convergence curves, drawn by `cvt-render` and written as PNG files
//! next to the chapter's markdown.

use std::path::{Path, PathBuf};

use cvt_opt::{Domain, Tessellated};
use cvt_render::{curves, histogram, save_png, tessellation};
use glam::{DVec2, DVec3};
use regularity::criteria::{Criteria, Dim, Histogram};
use voronoi_clip::clip2::{clip_voronoi_2d, Polygon};
use voronoi_clip::mesh::{load_validated, TriMesh};
use voronoi_clip::ClipOptions;
use voronoi_clip::{MeshDomain, PolygonDomain};

use crate::harness::{workspace_root, Result};

/// A shape of the experiments, kept so that the final tessellation can be drawn.
pub enum Shape {
    /// A simple polygon (2D).
    Polygon(Polygon),
    /// A closed triangle mesh (3D).
    Mesh(TriMesh),
}

impl Shape {
    /// The shape called `name` in the RON configs: `square` (unit square), `star` (the
    /// thesis's five-branch star, `Polygon::try_star(5, 1.0, 0.382)`), `ball` (the thesis's
    /// ball.obj, or the generated icosphere of the same size when `../shared` is absent),
    /// or a file of `../shared/models` (`None` with a note when it is absent), centred at the
    /// origin and scaled to a largest bounding-box side of 2 (the ball's). The scaling matters:
    /// the thesis's stop rule `||g|| / ||X|| < 1e-10` has units of length^m, so without it a
    /// model in millimetres would never stop and one in metres would stop at once.
    pub fn named(name: &str, notes: &mut Vec<String>) -> Result<Option<Shape>> {
        Ok(Some(match name {
            "square" => Shape::Polygon(Polygon::try_square(1.0)?),
            "star" => Shape::Polygon(Polygon::try_star(5, 1.0, 0.382)?),
            "ball" => {
                let p = workspace_root().join("../shared/models/ball.obj");
                if p.exists() {
                    Shape::Mesh(load(&p)?)
                } else {
                    let note = format!(
                        "{} is absent: the ball is the generated icosphere of the same size \
                         (TriMesh::icosphere(3, 1.0), 1280 triangles)",
                        p.display()
                    );
                    if !notes.contains(&note) {
                        notes.push(note);
                    }
                    Shape::Mesh(TriMesh::icosphere(3, 1.0))
                }
            }
            file => {
                let p = workspace_root().join("../shared/models").join(file);
                if !p.exists() {
                    notes.push(format!("{} is absent: skipped", p.display()));
                    return Ok(None);
                }
                let mesh = load(&p)?;
                Shape::Mesh(normalised(mesh))
            }
        }))
    }

    /// The optimiser's domain over this shape (clips on all threads).
    pub fn domain(&self) -> Box<dyn Domain> {
        match self {
            Shape::Polygon(p) => Box::new(Tessellated::new(PolygonDomain::new(p.clone()))),
            Shape::Mesh(m) => Box::new(Tessellated::new(MeshDomain::new(m.clone(), 0))),
        }
    }

    /// 2 or 3.
    pub fn dim(&self) -> Dim {
        match self {
            Shape::Polygon(_) => Dim::Two,
            Shape::Mesh(_) => Dim::Three,
        }
    }
}

/// `mesh` centred at the origin (its box's centre) and scaled to a largest box side of 2.
pub(crate) fn normalised(mut mesh: TriMesh) -> TriMesh {
    normalise_points(&mut mesh.vertices);
    mesh
}

/// `points` centred at the origin (their box's centre) and scaled to a largest box side of 2
/// (left as they are when the box is empty or not finite).
pub(crate) fn normalise_points(points: &mut [DVec3]) {
    let (lo, hi) = points
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let c = 0.5 * (lo + hi);
    let side = (hi - lo).max_element();
    if side > 0.0 && side.is_finite() {
        let k = 2.0 / side;
        for v in points {
            *v = (*v - c) * k;
        }
    }
}

pub(crate) fn load(p: &Path) -> Result<TriMesh> {
    Ok(load_validated(p)
        .map_err(|e| format!("{}: {e}", p.display()))?
        .0)
}

/// Where a chapter's figures go: `docs/results/<chapter>/` for a full run,
/// `target/reproduce/<chapter>/` for `--quick`.
pub fn figure_dir(chapter: &str, quick: bool) -> PathBuf {
    if quick {
        workspace_root().join("target/reproduce").join(chapter)
    } else {
        workspace_root().join("docs/results").join(chapter)
    }
}

/// The cells' G values and boundary flags of `sites` (flat coordinates) in `shape`, after
/// drawing the tessellation to `png` with `title` (2D: every cell; 3D: the cut of
/// `cvt_render::tessellation::render3`).
pub fn tessellation_png(
    shape: &Shape,
    sites: &[f64],
    title: &str,
    png: &Path,
) -> Result<(Vec<f64>, Vec<bool>)> {
    let (mut rgb, gs, bd) = match shape {
        Shape::Polygon(poly) => {
            let pts: Vec<DVec2> = sites
                .chunks_exact(2)
                .map(|c| DVec2::new(c[0], c[1]))
                .collect();
            let cells = clip_voronoi_2d(poly, &pts)?;
            let (rgb, _) = tessellation::render2(&cells, poly)?;
            (
                rgb,
                cells.iter().map(|c| c.g).collect(),
                cells.iter().map(|c| c.boundary).collect(),
            )
        }
        Shape::Mesh(mesh) => {
            let pts: Vec<DVec3> = sites
                .chunks_exact(3)
                .map(|c| DVec3::new(c[0], c[1], c[2]))
                .collect();
            let clipped = voronoi_clip::clip(
                mesh,
                &pts,
                &ClipOptions {
                    threads: 0,
                    meshes: true,
                    winding: false,
                },
            )?;
            let (rgb, _) = tessellation::render3(&clipped.cells, &clipped.meshes)?;
            (
                rgb,
                clipped.cells.iter().map(|c| c.g).collect(),
                clipped.cells.iter().map(|c| c.boundary).collect(),
            )
        }
    };
    tessellation::draw_title(&mut rgb, title)?;
    save_png(png, &rgb, tessellation::WIDTH, tessellation::HEIGHT)
        .map_err(|e| format!("{}: {e}", png.display()))?;
    Ok((gs, bd))
}

/// The histogram of G over the fixed bins of `dim`, to `png`.
pub fn histogram_png(gs: &[f64], boundary: &[bool], dim: Dim, png: &Path) -> Result<()> {
    let finite: Vec<f64> = gs.iter().copied().filter(|g| g.is_finite()).collect();
    let hist = Histogram::fixed(dim).filled(&finite);
    let all = Criteria::of(gs, dim);
    let interior = Criteria::of_interior(gs, boundary, dim);
    let rgb = histogram::render(&histogram::HistogramPlot {
        hist: &hist,
        dim,
        cells: gs.len(),
        empty_cells: gs.len() - finite.len(),
        boundary_cells: boundary.iter().filter(|&&b| b).count(),
        all: all.as_ref(),
        interior: interior.as_ref(),
    })?;
    save_png(png, &rgb, histogram::WIDTH, histogram::HEIGHT)
        .map_err(|e| format!("{}: {e}", png.display()).into())
}

/// A line chart to `png`.
pub fn curves_png(plot: &curves::CurvePlot<'_>, png: &Path) -> Result<()> {
    let rgb = curves::render(plot)?;
    save_png(png, &rgb, curves::WIDTH, curves::HEIGHT)
        .map_err(|e| format!("{}: {e}", png.display()).into())
}

/// `path` relative to `dir` for a markdown link (forward slashes).
pub fn link(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir)
        .unwrap_or(path)
        .to_string_lossy()
        .replace('\\', "/")
}
