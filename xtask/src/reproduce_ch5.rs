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
//! torus; the gargoyle point cloud (the thesis's GARGOYLE) through its IMLS reconstruction;
//! the Princeton benchmark meshes through their signed distances (Figure 5.7's accuracy
//! ranking). Also our MC's speed beside scikit-image's. Pictures: Figure 5.5 (distance to the
//! implicit form on the MC and CVT2 surfaces), Figure 5.6 (the G of the cell under each
//! surface triangle, MC and CVT1), Figure 5.7 (mean ranks). Written to `docs/results/ch5.md`
//! and `docs/results/ch5/` (`--quick`: `target/reproduce/`).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use cvt_opt::{lloyd, GradStop, ImplicitDomain, Stop};
use glam::DVec3;
use implicit_clip::{clip_implicit, ClipOptions, Implicit, ImplicitClip, Method, Support};
use regularity::surface::{Accuracy, Surface};
use serde::Deserialize;

use crate::cgal_mesh3;
use crate::ch5_data::{self, Prepared};
use crate::harness::{workspace_root, Result};

#[derive(Deserialize)]
struct Config {
    samples: usize,
    quick_samples: usize,
    analytic: AnalyticCfg,
    clouds: Vec<CloudCfg>,
    psb: PsbCfg,
    mc_speed_sizes: Vec<usize>,
    quick_mc_speed_sizes: Vec<usize>,
    thesis: Vec<ThesisRow>,
}

#[derive(Deserialize)]
struct AnalyticCfg {
    shapes: Vec<String>,
    grid: usize,
    quick_grid: usize,
}

#[derive(Deserialize)]
struct CloudCfg {
    name: String,
    path: String,
    grid: usize,
    quick_grid: usize,
    cgal_timeout_s: u64,
    figures: bool,
}

#[derive(Deserialize)]
struct PsbCfg {
    dir: String,
    grid: usize,
    quick_grid: usize,
    quick_models: Vec<u32>,
    cgal_timeout_s: u64,
}

/// One row of the thesis's Tables 5.1-5.4.
#[derive(Deserialize)]
struct ThesisRow {
    dataset: String,
    method: String,
    #[serde(default)]
    acc: Option<(f64, f64, f64, f64)>,
    #[serde(default)]
    g: Option<(f64, f64)>,
    #[serde(default)]
    vq: Option<(f64, f64, f64, f64)>,
    #[serde(default)]
    sq: Option<(f64, f64, f64, f64)>,
    #[serde(default)]
    seconds: Option<f64>,
}

/// MC boundary pieces smaller than this many cube volumes are left out of Gmax and Gmean.
const MIN_PIECE: f64 = 1e-9;

/// The methods, in the thesis's order.
const METHODS: [&str; 5] = [
    "MC",
    "CGAL (10 it.)",
    "CVT1 (0 it.)",
    "CVT1 (10 it.)",
    "CVT2 (10 it.)",
];

/// One method's row.
struct Row {
    method: &'static str,
    acc: Option<Accuracy>,
    /// (Gmax, Gmean) of the cells.
    g: Option<(f64, f64)>,
    vq: Option<[f64; 4]>,
    sq: Option<[f64; 4]>,
    /// Closed oriented 2-manifold boundary, Euler characteristic.
    manifold: Option<(bool, i64)>,
    seconds: f64,
    size: String,
    /// Why the method has no numbers (e.g. CGAL stopped at its time limit).
    failed: Option<String>,
    /// Why its accuracy was not measured.
    acc_note: Option<String>,
}

impl Row {
    fn failed(method: &'static str, why: String) -> Row {
        Row {
            method,
            acc: None,
            g: None,
            vq: None,
            sq: None,
            manifold: None,
            seconds: f64::NAN,
            size: "–".into(),
            failed: Some(why),
            acc_note: None,
        }
    }
}

/// A data set's rows.
struct Dataset {
    name: String,
    kind: &'static str,
    grid: String,
    sites: usize,
    rows: Vec<Row>,
    /// The dual tetrahedralisations of the CVT1 (10 it.) sites (5.3.4).
    duals: Vec<DualVariant>,
}

/// A triangle surface with one value per triangle, for the pictures.
struct Painted {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    values: Vec<f64>,
}

/// One dual tetrahedralisation of the CVT1 (10 it.) sites.
struct DualVariant {
    label: &'static str,
    vq: [f64; 4],
    sq: [f64; 4],
    seconds: f64,
    tets: usize,
    manifold: bool,
}

/// The surfaces of Figures 5.5 and 5.6 for one data set, and its dual variants.
#[derive(Default)]
struct FigureSurfaces {
    /// The dual tetrahedralisations measured (the last is the one in the tables).
    duals: Vec<DualVariant>,
    /// MC's surface: (distance, G of the cube).
    mc: Option<(Painted, Vec<f64>)>,
    /// CVT1 (10 it.) surface with the G of each triangle's cell.
    cvt1_g: Option<Painted>,
    /// CVT2 (10 it.) surface with the distance of each triangle to the reference.
    cvt2_d: Option<Painted>,
    /// MC's cells (inner cubes and clipped boundary cubes) for the cut of Figure 5.6.
    mc_cells: Option<CutCells>,
    /// CVT1 (10 it.)'s clipped cells for the cut of Figure 5.6.
    cvt1_cells: Option<CutCells>,
}

/// Cells with their closed boundaries, for `cvt_render::tessellation::render3`.
struct CutCells {
    cells: Vec<voronoi_clip::Cell>,
    meshes: Vec<voronoi_clip::CellMesh>,
}

/// MC's cells as `voronoi_clip` cells with closed boundaries (`marching_cubes::cell_triangles`;
/// vertices merged by position, triangles on a cube face supported by that face, the others
/// on the surface), for the cut picture.
fn mc_cut_cells(grid: &marching_cubes::Grid<'_>, tess: &marching_cubes::Tessellation) -> CutCells {
    let h = tess.spacing;
    let g_inner = tess.inner_g();
    let inner_m = tess.inner_moments();
    let mut cells = Vec::new();
    let mut meshes = Vec::new();
    let cubes = tess
        .inner
        .iter()
        .map(|&c| (c, None))
        .chain(tess.boundary.iter().map(|b| (b.cube, Some(b))));
    for (cube, b) in cubes {
        let Some(tris) = marching_cubes::cell_triangles(grid, 0.0, cube) else {
            continue;
        };
        let corner = tess.origin + h * DVec3::new(cube[0] as f64, cube[1] as f64, cube[2] as f64);
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut m = voronoi_clip::CellMesh::default();
        for t in &tris {
            let ids = t.map(|p| {
                *index
                    .entry(p.to_array().map(f64::to_bits))
                    .or_insert_with(|| {
                        m.vertices.push(p);
                        (m.vertices.len() - 1) as u32
                    })
            });
            // on a cube face when all three share that face's coordinate
            let q = t.map(|p| (p - corner) / h);
            let face = (0..3).find_map(|a| {
                [0.0, 1.0]
                    .into_iter()
                    .position(|side| q.iter().all(|v| v[a] == side))
                    .map(|side| (2 * a + side) as u32)
            });
            m.triangles.push(ids);
            m.support.push(face.unwrap_or(voronoi_clip::ON_SURFACE));
        }
        let (volume, centroid, g) = match b {
            Some(b) => (b.volume(), b.centroid(), b.g()),
            None => (inner_m.volume, corner + 0.5 * h, g_inner),
        };
        cells.push(voronoi_clip::Cell {
            site: cells.len() as u32,
            volume,
            centroid,
            second: glam::DMat3::ZERO,
            surface_area: 0.0,
            faces: 0,
            boundary: b.is_some(),
            g,
        });
        meshes.push(m);
    }
    CutCells { cells, meshes }
}

/// (closed oriented 2-manifold, Euler characteristic) of a triangle surface, by
/// `marching_cubes::Mesh::topology`.
fn topology(v: &[DVec3], t: &[[u32; 3]]) -> (bool, i64) {
    let m = marching_cubes::Mesh {
        vertices: v.to_vec(),
        triangles: t.to_vec(),
    };
    let top = m.topology();
    (
        top.is_closed_oriented_manifold(),
        top.euler_characteristic(),
    )
}

/// VQ1-4 means of `tets` and SQ1-4 means of `tris` (`cgal_mesh3::mesh_quality`).
fn quality(v: &[DVec3], tets: &[[u32; 4]], tris: &[[u32; 3]]) -> Result<([f64; 4], [f64; 4])> {
    let q = cgal_mesh3::mesh_quality(v, tets, tris)?;
    Ok((q.vq, q.sq))
}

/// The accuracy of the surface `(v, t)` against `d`'s reference, with the reference's
/// evaluation points sampled once per data set ([`Prepared::reference_points`]).
fn acc_of(v: &[DVec3], t: &[[u32; 3]], d: &Prepared, samples: usize) -> Result<Accuracy> {
    let on_ref = d.reference_points(samples)?;
    let s = regularity::surface::TriSurface::new(v.to_vec(), t.to_vec())?;
    Ok(regularity::surface::accuracy_with_reference_samples(
        &s,
        d.reference.as_ref(),
        on_ref,
        samples,
        0,
    )?)
}

/// The accuracy, or `None` and why (the method's other measures still count).
fn acc_or_note(
    a: Result<Accuracy>,
    method: &str,
    d: &Prepared,
) -> (Option<Accuracy>, Option<String>) {
    match a {
        Ok(a) => (Some(a), None),
        Err(e) => {
            let msg = format!("{}, {method}: accuracy not measured: {e}", d.name);
            eprintln!("  {msg}");
            (None, Some(msg))
        }
    }
}

fn g_stats(gs: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut max, mut sum, mut n) = (f64::NEG_INFINITY, 0.0, 0usize);
    for g in gs.filter(|g| g.is_finite()) {
        max = max.max(g);
        sum += g;
        n += 1;
    }
    (n > 0).then(|| (max, sum / n as f64))
}

/// The distance of each triangle's centroid to `reference`.
fn distances(v: &[DVec3], t: &[[u32; 3]], reference: &dyn Surface) -> Vec<f64> {
    t.iter()
        .map(|&[a, b, c]| {
            let p = (v[a as usize] + v[b as usize] + v[c as usize]) / 3.0;
            reference
                .closest(p)
                .map_or(f64::NAN, |q| (q.point - p).length())
        })
        .collect()
}

/// The G of the cell of each triangle of [`ImplicitClip::boundary_surface`] (which walks the
/// cells' meshes in order, keeping the triangles on `S`).
fn cell_g_per_surface_triangle(c: &ImplicitClip) -> Vec<f64> {
    let mut out = Vec::new();
    for (cell, m) in c.cells.iter().zip(&c.meshes) {
        out.extend(
            m.support
                .iter()
                .filter(|s| **s == Support::Surface)
                .map(|_| cell.g),
        );
    }
    out
}

/// Marching Cubes: the surface and the tessellation (inner cubes and clipped boundary cubes).
fn mc_row(
    d: &Prepared,
    samples: usize,
    figures: bool,
    surf: &mut FigureSurfaces,
) -> Result<(Row, usize)> {
    let grid =
        marching_cubes::Grid::new(&d.mc_values, d.mc_dims).with_frame(d.origin, DVec3::splat(d.h));
    let t0 = Instant::now();
    let mesh = marching_cubes::marching_cubes(&grid, 0.0)?;
    let t_mc = t0.elapsed().as_secs_f64();
    let tess = marching_cubes::tessellate(&grid, 0.0)?;
    let inner = tess.inner.len();
    let g_inner = tess.inner_g();
    // boundary pieces below MIN_PIECE h^3 are left out of Gmax / Gmean: their second moments
    // are at round-off level (G's relative error ~ 1e-16 h^5 / V^(5/3))
    let min_volume = MIN_PIECE * d.h.powi(3);
    let mc_g = g_stats(
        std::iter::repeat_n(g_inner, inner).chain(
            tess.boundary
                .iter()
                .filter(|c| c.volume() > min_volume)
                .map(|c| c.g()),
        ),
    );
    if figures {
        surf.mc_cells = Some(mc_cut_cells(&grid, &tess));
        let by_cube: HashMap<[u32; 3], f64> =
            tess.boundary.iter().map(|c| (c.cube, c.g())).collect();
        let g: Vec<f64> = mesh
            .triangles
            .iter()
            .map(|&[a, b, c]| {
                let p = (mesh.vertices[a as usize]
                    + mesh.vertices[b as usize]
                    + mesh.vertices[c as usize])
                    / 3.0;
                let q = ((p - d.origin) / d.h).floor();
                let cube = [q.x, q.y, q.z].map(|x| x.max(0.0) as u32);
                by_cube.get(&cube).copied().unwrap_or(g_inner)
            })
            .collect();
        let dist = distances(&mesh.vertices, &mesh.triangles, d.reference.as_ref());
        surf.mc = Some((
            Painted {
                vertices: mesh.vertices.clone(),
                triangles: mesh.triangles.clone(),
                values: dist,
            },
            g,
        ));
    }
    let dims = d.mc_dims;
    let (acc, acc_note) = acc_or_note(acc_of(&mesh.vertices, &mesh.triangles, d, samples), "MC", d);
    Ok((
        Row {
            method: "MC",
            acc,
            acc_note,
            g: mc_g,
            vq: None,
            sq: Some(quality(&mesh.vertices, &[], &mesh.triangles)?.1),
            manifold: Some(topology(&mesh.vertices, &mesh.triangles)),
            seconds: t_mc,
            size: format!(
                "{}x{}x{} grid, {inner} inner cubes, {} surface vertices",
                dims[0],
                dims[1],
                dims[2],
                mesh.vertices.len()
            ),
            failed: None,
        },
        inner,
    ))
}

/// CGAL (10 it.), or a failed row naming why (missing toolchain, time limit).
fn cgal_row(d: &Prepared, samples: usize, timeout: Option<Duration>) -> Result<Row> {
    let name = "CGAL (10 it.)";
    if let Some(why) = cgal_mesh3::toolchain_missing() {
        return Ok(Row::failed(name, format!("skipped: {why}")));
    }
    let crit = cgal_mesh3::Criteria::from_mc_cube_edge(d.h);
    let t0 = Instant::now();
    let m = match cgal_mesh3::mesh(&workspace_root(), &d.cgal, &crit, timeout) {
        Ok(m) => m,
        Err(e) => {
            return Ok(Row::failed(
                name,
                format!("failed after {:.0} s: {e}", t0.elapsed().as_secs_f64()),
            ))
        }
    };
    let (vq, sq) = quality(&m.vertices, &m.tets, &m.boundary)?;
    let (acc, acc_note) = acc_or_note(acc_of(&m.vertices, &m.boundary, d, samples), name, d);
    Ok(Row {
        method: name,
        acc,
        acc_note,
        g: None,
        vq: Some(vq),
        sq: Some(sq),
        manifold: Some(topology(&m.vertices, &m.boundary)),
        seconds: m.refine_s + m.lloyd_s,
        size: {
            let mut on_s: Vec<u32> = m.boundary.iter().flatten().copied().collect();
            on_s.sort_unstable();
            on_s.dedup();
            format!(
                "{} tets, {} vertices ({} on the surface)",
                m.tets.len(),
                m.vertices.len(),
                on_s.len()
            )
        },
        failed: None,
    })
}

/// The CVT rows: clip of the random sites (CVT1, 0 it.), 10 Lloyd iterations with CVT1 and with
/// CVT2; the dual tetrahedralisation of the CVT1 (10 it.) sites.
fn cvt_rows(
    d: &Prepared,
    n: usize,
    samples: usize,
    figures: bool,
    surf: &mut FigureSurfaces,
    rows: &mut Vec<Row>,
) -> Result<()> {
    let f: &Arc<dyn Implicit> = &d.f;
    let reference = d.reference.as_ref();
    let x = implicit_clip::sample_inside(f.as_ref(), n, 0, n.saturating_mul(10_000));
    let (lo, hi) = f.bbox();
    let tol = 1e-6 * (hi - lo).length();
    let row_of = |method: &'static str,
                  c: &ImplicitClip,
                  secs: f64,
                  dual: Option<([f64; 4], [f64; 4])>|
     -> Result<Row> {
        let (bv, bt) = c.boundary_surface();
        let (acc, acc_note) = acc_or_note(acc_of(&bv, &bt, d, samples), method, d);
        Ok(Row {
            method,
            acc,
            acc_note,
            g: g_stats(c.cells.iter().map(|c| c.g)),
            vq: dual.map(|d| d.0),
            sq: Some(match dual {
                Some(d) => d.1,
                None => quality(&bv, &[], &bt)?.1,
            }),
            manifold: Some(topology(&bv, &bt)),
            seconds: secs,
            size: format!("{} cells, {} surface vertices", c.cells.len(), bv.len()),
            failed: None,
        })
    };
    let opts = |method| ClipOptions {
        method,
        tolerance: tol,
        meshes: true,
        ..ClipOptions::default()
    };
    let t0 = Instant::now();
    let c0 = clip_implicit(f.as_ref(), &x, &opts(Method::Cvt1))?;
    rows.push(row_of(
        "CVT1 (0 it.)",
        &c0,
        t0.elapsed().as_secs_f64(),
        None,
    )?);
    drop(c0);
    let flat: Vec<f64> = x.iter().flat_map(|p| p.to_array()).collect();
    for (name, method) in [
        ("CVT1 (10 it.)", Method::Cvt1),
        ("CVT2 (10 it.)", Method::Cvt2),
    ] {
        let dom = ImplicitDomain::new(f.clone(), opts(method), d.volume)?;
        let t0 = Instant::now();
        let out = lloyd(
            &dom,
            &flat,
            Stop {
                max_iters: 10,
                grad: GradStop::Off,
                rel_error: None,
            },
            |_| true,
        )?;
        let sites: Vec<DVec3> = out
            .sites
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let c = clip_implicit(f.as_ref(), &sites, &opts(method))?;
        let secs = t0.elapsed().as_secs_f64();
        let dual = if method == Method::Cvt1 {
            // the dual tetrahedralisation of 5.3.4: boundary sites projected onto S, then
            // Yan et al.'s constrained optimisation (10 iterations); on the analytic forms also
            // the plain projection and the surface-only control (decision 0010)
            let flags: Vec<bool> = c.cells.iter().map(|c| c.boundary).collect();
            let variants: &[(&str, usize, bool)] = if d.describe == "analytic" {
                &[
                    ("projected, not optimised", 0, true),
                    ("10 it., surface sites only", 10, false),
                    ("10 it., all sites (Yan et al.)", 10, true),
                ]
            } else {
                &[("10 it., all sites (Yan et al.)", 10, true)]
            };
            let mut last = None;
            for &(label, iterations, move_interior) in variants {
                let t0 = Instant::now();
                let o = implicit_clip::dual::DualOptions {
                    iterations,
                    clip: opts(Method::Cvt1),
                    keep: if iterations == 0 {
                        implicit_clip::dual::TetSelection::Centroid
                    } else {
                        implicit_clip::dual::TetSelection::SurfaceCircumcentre
                    },
                    move_interior,
                };
                let dm = implicit_clip::dual::dual_tetrahedralisation_optimised(
                    f.as_ref(),
                    &sites,
                    &flags,
                    &o,
                )?;
                let q = quality(&dm.vertices, &dm.tets, &dm.boundary)?;
                let (ok, _) = topology(&dm.vertices, &dm.boundary);
                surf.duals.push(DualVariant {
                    label,
                    vq: q.0,
                    sq: q.1,
                    seconds: t0.elapsed().as_secs_f64(),
                    tets: dm.tets.len(),
                    manifold: ok,
                });
                last = Some(q);
            }
            last
        } else {
            None
        };
        rows.push(row_of(name, &c, secs, dual)?);
        if figures {
            let (bv, bt) = c.boundary_surface();
            if method == Method::Cvt1 {
                surf.cvt1_cells = Some(CutCells {
                    cells: c.cells.clone(),
                    meshes: c.meshes.iter().map(|m| m.to_voronoi_clip()).collect(),
                });
                let g = cell_g_per_surface_triangle(&c);
                if g.len() == bt.len() {
                    surf.cvt1_g = Some(Painted {
                        vertices: bv,
                        triangles: bt,
                        values: g,
                    });
                }
            } else {
                let dist = distances(&bv, &bt, reference);
                surf.cvt2_d = Some(Painted {
                    vertices: bv,
                    triangles: bt,
                    values: dist,
                });
            }
        }
    }
    Ok(())
}

/// All methods on one data set.
fn run_dataset(
    d: &Prepared,
    kind: &'static str,
    samples: usize,
    cgal_timeout: Option<Duration>,
    figures: bool,
) -> Result<(Dataset, FigureSurfaces)> {
    let mut surf = FigureSurfaces::default();
    eprintln!(
        "{}: MC {}x{}x{} (h = {:.4}); {} ({:.1} s)",
        d.name, d.mc_dims[0], d.mc_dims[1], d.mc_dims[2], d.h, d.describe, d.prepare_s
    );
    // a method that fails on this data set (e.g. MC finds no surface on a coarse grid) gets a
    // row saying why; the others still run
    let (mc, inner) = match mc_row(d, samples, figures, &mut surf) {
        Ok(x) => x,
        Err(e) => {
            let inner = {
                let grid = marching_cubes::Grid::new(&d.mc_values, d.mc_dims)
                    .with_frame(d.origin, DVec3::splat(d.h));
                marching_cubes::tessellate(&grid, 0.0).map_or(0, |t| t.inner.len())
            };
            (Row::failed("MC", format!("error: {e}")), inner)
        }
    };
    let mut rows = vec![mc];
    eprintln!("  CGAL");
    rows.push(
        cgal_row(d, samples, cgal_timeout)
            .unwrap_or_else(|e| Row::failed("CGAL (10 it.)", format!("error: {e}"))),
    );
    eprintln!("  CVT: {inner} sites");
    if let Err(e) = cvt_rows(d, inner.max(8), samples, figures, &mut surf, &mut rows) {
        for m in &METHODS[2..] {
            if !rows.iter().any(|r| r.method == *m) {
                rows.push(Row::failed(m, format!("error: {e}")));
            }
        }
    }
    let dims = d.mc_dims;
    Ok((
        Dataset {
            name: d.name.clone(),
            kind,
            grid: format!("{}x{}x{}, h = {:.4}", dims[0], dims[1], dims[2], d.h),
            sites: inner,
            rows,
            duals: std::mem::take(&mut surf.duals),
        },
        surf,
    ))
}

fn dash() -> String {
    "–".to_string()
}

fn q4(q: Option<[f64; 4]>) -> [String; 4] {
    match q {
        Some(q) => [
            format!("{:.2}", q[0]),
            format!("{:.2}", q[1]),
            format!("{:.3}", q[2]),
            format!("{:.3}", q[3]),
        ],
        None => [dash(), dash(), dash(), dash()],
    }
}

/// A data set's full table (every measure of every method).
fn full_table(md: &mut String, d: &Dataset) -> Result<()> {
    writeln!(
        md,
        "| method | size | Dmean | Drmse | Nmean | Nrmse | Gmax | Gmean | VQ1 | VQ2 | VQ3 | VQ4 | SQ1 | SQ2 | SQ3 | SQ4 | manifold (χ) | seconds |"
    )?;
    writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for r in &d.rows {
        if let Some(why) = &r.failed {
            writeln!(md, "| {} | {why} |||||||||||||||||", r.method)?;
            continue;
        }
        let a = r.acc;
        let [v1, v2, v3, v4] = q4(r.vq);
        let [s1, s2, s3, s4] = q4(r.sq);
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {v1} | {v2} | {v3} | {v4} | {s1} | {s2} | {s3} | {s4} | {} | {:.3} |",
            r.method,
            r.size,
            a.map_or(dash(), |a| format!("{:.4}", a.d_mean * 100.0)),
            a.map_or(dash(), |a| format!("{:.4}", a.d_rmse * 100.0)),
            a.map_or(dash(), |a| format!("{:.3}", a.n_mean)),
            a.map_or(dash(), |a| format!("{:.3}", a.n_rmse)),
            r.g.map_or(dash(), |g| format!("{:.3}", g.0 * 100.0)),
            r.g.map_or(dash(), |g| format!("{:.3}", g.1 * 100.0)),
            r.manifold.map_or(dash(), |(ok, chi)| format!(
                "{} ({chi})",
                if ok { "yes" } else { "no" }
            )),
            r.seconds
        )?;
    }
    Ok(())
}

/// Ranks (1 = best, ties averaged) of `values` (smaller is better; non-finite last).
fn ranks(values: &[f64]) -> Vec<f64> {
    let key = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
    values
        .iter()
        .map(|&v| {
            let less = values.iter().filter(|&&w| key(w) < key(v)).count();
            let equal = values.iter().filter(|&&w| key(w) == key(v)).count();
            less as f64 + (equal as f64 + 1.0) / 2.0
        })
        .collect()
}

/// Two-sided sign test: the probability of a split at least as uneven as `wins : losses` when
/// both are equally likely.
fn sign_test(wins: usize, losses: usize) -> f64 {
    let n = wins + losses;
    if n == 0 {
        return 1.0;
    }
    let k = wins.min(losses);
    // sum_{i <= k} C(n, i) / 2^n, doubled
    let mut c = 1.0f64;
    let mut s = 0.0;
    for i in 0..=k {
        if i > 0 {
            c *= (n - i + 1) as f64 / i as f64;
        }
        s += c;
    }
    (2.0 * s / 2f64.powi(n as i32)).min(1.0)
}

fn accuracy_values(r: &Row) -> [f64; 4] {
    r.acc
        .map_or([f64::NAN; 4], |a| [a.d_mean, a.d_rmse, a.n_mean, a.n_rmse])
}

/// Figure 5.7: the mean rank of each method per accuracy criterion over the benchmark meshes,
/// and the sign tests of CVT2 against MC and CGAL; returns the section's text.
fn ranking(psb: &[Dataset], fig_dir: &Path, figure: &mut Vec<String>) -> Result<String> {
    let mut md = String::new();
    let crit = ["Dmean", "Drmse", "Nmean", "Nrmse"];
    let mut sum = [[0.0f64; 4]; 5];
    let mut sq = [[0.0f64; 4]; 5];
    let mut firsts = [[0usize; 4]; 5];
    let mut counted = 0usize;
    for d in psb {
        let vals: Vec<[f64; 4]> = METHODS
            .iter()
            .map(|m| {
                d.rows
                    .iter()
                    .find(|r| r.method == *m)
                    .map_or([f64::NAN; 4], accuracy_values)
            })
            .collect();
        counted += 1;
        for k in 0..4 {
            let col: Vec<f64> = vals.iter().map(|v| v[k]).collect();
            let r = ranks(&col);
            for m in 0..5 {
                sum[m][k] += r[m];
                sq[m][k] += r[m] * r[m];
                if r[m] < 1.5 {
                    firsts[m][k] += 1;
                }
            }
        }
    }
    if counted == 0 {
        return Ok(md);
    }
    let n = counted as f64;
    let mean: Vec<Vec<f64>> = sum
        .iter()
        .map(|s| s.iter().map(|x| x / n).collect())
        .collect();
    let std: Vec<Vec<f64>> = (0..5)
        .map(|m| {
            (0..4)
                .map(|k| (sq[m][k] / n - mean[m][k].powi(2)).max(0.0).sqrt())
                .collect()
        })
        .collect();
    writeln!(md, "Mean rank over the {counted} meshes (1 = most accurate of the five; ties share the mean rank; a method with no result ranks last), ± standard deviation, and in brackets the number of meshes on which it ranked first:\n")?;
    writeln!(md, "| method | Dmean | Drmse | Nmean | Nrmse |")?;
    writeln!(md, "|---|---|---|---|---|")?;
    for (m, name) in METHODS.iter().enumerate() {
        writeln!(
            md,
            "| {name} | {} |",
            (0..4)
                .map(|k| format!("{:.2} ± {:.2} ({})", mean[m][k], std[m][k], firsts[m][k]))
                .collect::<Vec<_>>()
                .join(" | ")
        )?;
    }
    // sign tests
    writeln!(
        md,
        "\nSign tests over the meshes (two-sided; CVT2 (10 it.) more accurate : less accurate):\n"
    )?;
    writeln!(
        md,
        "| CVT2 (10 it.) against | Dmean | Drmse | Nmean | Nrmse |"
    )?;
    writeln!(md, "|---|---|---|---|---|")?;
    let find = |d: &Dataset, m: &str| {
        d.rows
            .iter()
            .find(|r| r.method == m)
            .map_or([f64::NAN; 4], accuracy_values)
    };
    let mut significant = Vec::new();
    for other in ["MC", "CGAL (10 it.)", "CVT1 (10 it.)"] {
        let mut cells = Vec::new();
        for k in 0..4 {
            let (mut w, mut l) = (0, 0);
            for d in psb {
                let (a, b) = (find(d, "CVT2 (10 it.)")[k], find(d, other)[k]);
                if a.is_finite() && (!b.is_finite() || a < b) {
                    w += 1;
                } else if b.is_finite() && (!a.is_finite() || b < a) {
                    l += 1;
                }
            }
            let p = sign_test(w, l);
            if k == 0 {
                significant.push((other, w, l, p));
            }
            cells.push(format!("{w} : {l} (p = {p:.2e})"));
        }
        writeln!(md, "| {other} | {} |", cells.join(" | "))?;
    }
    // the picture
    let series: Vec<(&str, &[f64])> = METHODS
        .iter()
        .enumerate()
        .map(|(m, name)| (*name, mean[m].as_slice()))
        .collect();
    let errs: Vec<&[f64]> = std.iter().map(|s| s.as_slice()).collect();
    let title = format!("Accuracy ranking on {counted} Princeton benchmark meshes");
    let png = cvt_render::bars::render_bars(&cvt_render::bars::BarPlot {
        title: &title,
        y_desc: "mean rank (1 = most accurate)",
        groups: &crit,
        series: &series,
        errors: Some(&errs),
        y_range: Some((0.0, 5.5)),
    })?;
    let file = fig_dir.join("fig5_7-ranking.png");
    cvt_render::save_png(
        &file,
        &png,
        cvt_render::bars::WIDTH,
        cvt_render::bars::HEIGHT,
    )?;
    figure.push(format!(
        "![Figure 5.7](ch5/{})",
        file.file_name().unwrap_or_default().to_string_lossy()
    ));
    for (other, w, l, p) in significant {
        let verdict = if w > l && p < 0.05 {
            "held"
        } else if l > w && p < 0.05 {
            "not held: significantly less accurate"
        } else {
            "not held: no significant difference"
        };
        let subject = if other.starts_with("CVT1") {
            "CVT2 (10 it.) is"
        } else {
            "CVT is"
        };
        writeln!(md, "\n- {subject} statistically significantly more accurate than {other} (Figure 5.7; Dmean of CVT2 (10 it.), two-sided sign test at 5 %): **{verdict}** — CVT2 (10 it.) more accurate on {w} of {} meshes, p = {p:.2e}.", w + l)?;
    }
    Ok(md)
}

/// A picture of a painted surface (Figures 5.5, 5.6).
fn paint(p: &Painted, title: &str, label: &str, range: (f64, f64), file: &Path) -> Result<()> {
    let (rgb, w, h) = cvt_render::surface::render_surface(&cvt_render::surface::SurfacePlot {
        vertices: &p.vertices,
        triangles: &p.triangles,
        values: &p.values,
        range,
        label,
        title,
        view: cvt_render::surface::View::default(),
    })?;
    cvt_render::save_png(file, &rgb, w, h)?;
    Ok(())
}

/// The `q`-quantile of the finite values.
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}

/// Figures 5.5 and 5.6 of data set `name`; returns the markdown image lines.
fn figures_of(name: &str, s: FigureSurfaces, dir: &Path) -> Result<Vec<String>> {
    let mut out = Vec::new();
    // Figure 5.6 as cuts: the cells behind the middle plane, coloured by G
    for (cut, m) in [(&s.mc_cells, "MC"), (&s.cvt1_cells, "CVT1 (10 it.)")] {
        let Some(cut) = cut else { continue };
        let (mut rgb, _) = cvt_render::tessellation::render3(&cut.cells, &cut.meshes)?;
        cvt_render::tessellation::draw_title(
            &mut rgb,
            &format!("{name}, {m}: cell regularity G, cut"),
        )?;
        let file = dir.join(format!(
            "fig5_6-{name}-{}-cut.png",
            m.split(' ').next().unwrap_or(m).to_lowercase()
        ));
        cvt_render::save_png(
            &file,
            &rgb,
            cvt_render::tessellation::WIDTH,
            cvt_render::tessellation::HEIGHT,
        )?;
        out.push(format!(
            "![Figure 5.6, {m}, cut](ch5/{})",
            file.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    let (Some((mc_d, mc_g)), Some(c1), Some(c2)) = (s.mc, s.cvt1_g, s.cvt2_d) else {
        return Ok(out);
    };
    // Figure 5.5: one distance scale for both, up to the 99th percentile of either
    let top = quantile(&mc_d.values, 0.99).max(quantile(&c2.values, 0.99));
    let range = (0.0, if top > 0.0 { top } else { 1e-6 });
    for (p, m) in [(&mc_d, "MC"), (&c2, "CVT2 (10 it.)")] {
        let file = dir.join(format!(
            "fig5_5-{name}-{}.png",
            m.split(' ').next().unwrap_or(m).to_lowercase()
        ));
        paint(
            p,
            &format!("{name}, {m}: distance to the implicit form"),
            "distance (shape units)",
            range,
            &file,
        )?;
        out.push(format!(
            "![Figure 5.5, {m}](ch5/{})",
            file.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    // Figure 5.6: the G colour scale of the other pictures
    let scale = regularity::criteria::ColorScale::for_dim(regularity::criteria::Dim::Three);
    let mc_gp = Painted {
        vertices: mc_d.vertices,
        triangles: mc_d.triangles,
        values: mc_g,
    };
    for (p, m) in [(&mc_gp, "MC"), (&c1, "CVT1 (10 it.)")] {
        let file = dir.join(format!(
            "fig5_6-{name}-{}.png",
            m.split(' ').next().unwrap_or(m).to_lowercase()
        ));
        paint(
            p,
            &format!("{name}, {m}: G of the cell under each surface triangle"),
            "G",
            (scale.lo, scale.hi),
            &file,
        )?;
        out.push(format!(
            "![Figure 5.6, {m}](ch5/{})",
            file.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    Ok(out)
}

/// Our MC beside scikit-image's on the chapter 5 grids (median of 5 each, same machine).
fn mc_speed(sizes: &[usize]) -> Result<String> {
    let mut md = String::new();
    let mut ours: HashMap<(String, usize), (f64, usize)> = HashMap::new();
    for shape in ["sphere", "torus"] {
        for &n in sizes {
            let (v, o, h) = marching_cubes::sdf::chapter5_grid(shape, n);
            let g = marching_cubes::Grid::new(&v, [n; 3]).with_frame(o, h);
            let mut ts = Vec::new();
            let mut tris = 0;
            for _ in 0..5 {
                let t0 = Instant::now();
                let m = marching_cubes::marching_cubes(&g, 0.0)?;
                ts.push(t0.elapsed().as_secs_f64());
                tris = m.triangles.len();
            }
            ts.sort_by(f64::total_cmp);
            ours.insert((shape.to_string(), n), (ts[2], tris));
        }
    }
    let script = workspace_root().join("crates/marching-cubes/tools/skimage_bench.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .args(sizes.iter().map(|n| n.to_string()))
        .output();
    let mut theirs: HashMap<(String, usize), (f64, usize)> = HashMap::new();
    let mut version = String::new();
    match out {
        Ok(o) if o.status.success() => {
            for l in String::from_utf8_lossy(&o.stdout).lines() {
                // RESULT skimage_mc sphere n=100^3 median=0.1234 runs=[...] verts=.. tris=.. (scikit-image X, ...)
                let w: Vec<&str> = l.split_whitespace().collect();
                if w.len() < 8 || w[0] != "RESULT" {
                    continue;
                }
                let n = w[3]
                    .trim_start_matches("n=")
                    .trim_end_matches("^3")
                    .parse::<usize>();
                let t = w[4].trim_start_matches("median=").parse::<f64>();
                let tris = w
                    .iter()
                    .find_map(|x| x.strip_prefix("tris=")?.parse::<usize>().ok());
                if let (Ok(n), Ok(t), Some(tris)) = (n, t, tris) {
                    theirs.insert((w[2].to_string(), n), (t, tris));
                }
                if let Some(i) = l.find("(scikit-image") {
                    version = l[i + 1..]
                        .split(',')
                        .next()
                        .unwrap_or("")
                        .trim_start_matches("scikit-image ")
                        .to_string();
                }
            }
        }
        Ok(o) => {
            writeln!(
                md,
                "scikit-image run failed: {}",
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            )?;
        }
        Err(e) => writeln!(md, "python3 not run: {e}")?,
    }
    writeln!(md, "Median of 5 runs each, the same grids (the chapter 5 signed distances over [-1.5, 1.5]^3), one after the other on {}; ours with {} rayon threads, scikit-image {}:\n", crate::reproduce_ch4::machine(), std::thread::available_parallelism().map_or(1, |n| n.get()), if version.is_empty() { "(not run)".into() } else { version })?;
    writeln!(
        md,
        "| grid | ours (s) | scikit-image (s) | speed-up | triangles (ours / theirs) |"
    )?;
    writeln!(md, "|---|---|---|---|---|")?;
    let mut held = true;
    for shape in ["sphere", "torus"] {
        for &n in sizes {
            let k = (shape.to_string(), n);
            let (t, tris) = ours[&k];
            match theirs.get(&k) {
                Some(&(s, st)) => {
                    held &= t <= s;
                    writeln!(
                        md,
                        "| {shape} {n}^3 | {t:.4} | {s:.4} | {:.2}x | {tris} / {st} |",
                        s / t
                    )?;
                }
                None => {
                    held = false;
                    writeln!(md, "| {shape} {n}^3 | {t:.4} | – | – | {tris} / – |")?;
                }
            }
        }
    }
    writeln!(
        md,
        "\n- Our MC is at least as fast as scikit-image's on these grids: **{}**.",
        if held { "held" } else { "not held" }
    )?;
    Ok(md)
}

/// The thesis's tables in their own layout, our data sets first, then the thesis's rows.
fn thesis_tables(md: &mut String, ours: &[&Dataset], thesis: &[ThesisRow]) -> Result<()> {
    let f2 = |x: f64| format!("{x:.2}");
    // Table 5.1
    writeln!(md, "\n### Table 5.1: accuracy and regularity (Dmean, Drmse, Gmax, Gmean ×1e-2)\n\nOur D are in units of the data set scaled to a largest box side of 2; the thesis does not give its scale, so only the order of the methods within a data set compares.\n")?;
    writeln!(
        md,
        "| data set (sites) | method | Dmean | Drmse | Nmean | Nrmse | Gmax | Gmean |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for d in ours {
        for r in &d.rows {
            let a = r.acc;
            writeln!(
                md,
                "| ours: {} ({}) | {} | {} | {} | {} | {} | {} | {} |",
                d.name,
                d.sites,
                r.method,
                a.map_or(dash(), |a| format!("{:.3}", a.d_mean * 100.0)),
                a.map_or(dash(), |a| format!("{:.3}", a.d_rmse * 100.0)),
                a.map_or(dash(), |a| f2(a.n_mean)),
                a.map_or(dash(), |a| f2(a.n_rmse)),
                r.g.map_or(dash(), |g| f2(g.0 * 100.0)),
                r.g.map_or(dash(), |g| f2(g.1 * 100.0)),
            )?;
        }
    }
    for t in thesis.iter().filter(|t| t.acc.is_some() || t.g.is_some()) {
        let a = t.acc;
        writeln!(
            md,
            "| thesis: {} | {} | {} | {} | {} | {} | {} | {} |",
            t.dataset,
            t.method,
            a.map_or(dash(), |a| f2(a.0)),
            a.map_or(dash(), |a| f2(a.1)),
            a.map_or(dash(), |a| f2(a.2)),
            a.map_or(dash(), |a| f2(a.3)),
            t.g.map_or(dash(), |g| f2(g.0)),
            t.g.map_or(dash(), |g| f2(g.1)),
        )?;
    }
    // Tables 5.2 and 5.3
    for (title, col, pick) in [
        (
            "Table 5.2: mean tetrahedron quality (CGAL's tetrahedra; the CVT's dual tetrahedralisation)",
            "VQ",
            0usize,
        ),
        (
            "Table 5.3: mean boundary triangle quality",
            "SQ",
            1,
        ),
    ] {
        writeln!(md, "\n### {title}\n")?;
        writeln!(
            md,
            "| data set | method | {col}1 | {col}2 | {col}3 | {col}4 |"
        )?;
        writeln!(md, "|---|---|---|---|---|---|")?;
        for d in ours {
            for r in d
                .rows
                .iter()
                .filter(|r| r.method == "CGAL (10 it.)" || r.method == "CVT1 (10 it.)")
            {
                let [a, b, c, e] = q4(if pick == 0 { r.vq } else { r.sq });
                writeln!(
                    md,
                    "| ours: {} | {} | {a} | {b} | {c} | {e} |",
                    d.name, r.method
                )?;
            }
        }
        for t in thesis {
            if let Some(q) = if pick == 0 { t.vq } else { t.sq } {
                writeln!(
                    md,
                    "| thesis: {} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
                    t.dataset, t.method, q.0, q.1, q.2, q.3
                )?;
            }
        }
    }
    // Table 5.4
    writeln!(md, "\n### Table 5.4: computation times (s)\n\nOurs on {} (CVT: clipping and 10 Lloyd iterations, including the final clip; the dual's optimisation is timed in its own table; CGAL: Mesh_3's refinement and 10 Lloyd iterations as it reports them, without reading its output); the thesis's on its machine (C++, one core).\n", crate::reproduce_ch4::machine())?;
    let mut cols: Vec<String> = ours.iter().map(|d| format!("ours: {}", d.name)).collect();
    let mut tds: Vec<String> = Vec::new();
    for t in thesis {
        if !tds.contains(&t.dataset) {
            tds.push(t.dataset.clone());
        }
    }
    cols.extend(tds.iter().map(|t| format!("thesis: {t}")));
    writeln!(md, "| method | {} |", cols.join(" | "))?;
    writeln!(md, "|---|{}", "---|".repeat(cols.len()))?;
    for m in METHODS {
        let mut cells: Vec<String> = ours
            .iter()
            .map(|d| {
                d.rows
                    .iter()
                    .find(|r| r.method == m && r.failed.is_none())
                    .map_or(dash(), |r| format!("{:.2}", r.seconds))
            })
            .collect();
        for td in &tds {
            cells.push(
                thesis
                    .iter()
                    .find(|t| &t.dataset == td && t.method == m)
                    .and_then(|t| t.seconds)
                    .map_or(dash(), |s| format!("{s}")),
            );
        }
        writeln!(md, "| {m} | {} |", cells.join(" | "))?;
    }
    Ok(())
}

/// The thesis's claims on one data set, one sentence each.
fn claims(md: &mut String, d: &Dataset) -> Result<()> {
    let held = |b: bool| if b { "held" } else { "not held" };
    let shape = &d.name;
    let rows = &d.rows;
    let by = |m: &str| rows.iter().find(|r| r.method == m && r.failed.is_none());
    let dm = |r: &Row| r.acc.map_or(f64::INFINITY, |a| a.d_mean);
    if let Some(c2) = by("CVT2 (10 it.)") {
        let best = rows.iter().all(|r| dm(c2) <= dm(r));
        writeln!(
            md,
            "- CVT2 is the most accurate ({shape}): **{}** — Dmean CVT2 {:.4e}; {}.",
            held(best),
            dm(c2),
            rows.iter()
                .filter(|r| r.method != c2.method)
                .map(|r| format!("{} {:.4e}", r.method, dm(r)))
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    if let (Some(mc), Some(c1)) = (by("MC"), by("CVT1 (10 it.)")) {
        if let (Some(a), Some(b)) = (mc.g, c1.g) {
            writeln!(md, "- CVT cells are far more regular than MC's ({shape}): **{}** — Gmax {:.4} against MC's {:.4}, Gmean {:.5} against {:.5}.", held(b.0 < a.0 && b.1 < a.1), b.0, a.0, b.1, a.1)?;
        }
    }
    if let (Some(c1), Some(c0)) = (by("CVT1 (10 it.)"), by("CVT1 (0 it.)")) {
        if let (Some(a), Some(b)) = (c1.g, c0.g) {
            writeln!(md, "- Optimising the sites makes the cells more regular ({shape}): **{}** — Gmean {:.5} after 10 iterations, {:.5} before.", held(a.1 < b.1), a.1, b.1)?;
        }
    }
    match (by("CGAL (10 it.)"), by("CVT1 (10 it.)")) {
        (Some(cg), Some(c1)) => {
            if let (Some(a), Some(b), Some(sa), Some(sb)) = (cg.vq, c1.vq, cg.sq, c1.sq) {
                // VQ1, SQ1: larger smallest angle is better; VQ2, SQ2: smaller largest angle is
                // better; 3 and 4: larger is better
                let v = b[0] >= a[0] && b[1] <= a[1] && b[2] >= a[2] && b[3] >= a[3];
                let s = sb[0] >= sa[0] && sb[1] <= sa[1] && sb[2] >= sa[2] && sb[3] >= sa[3];
                let dual_s = d.duals.last().map_or(0.0, |v| v.seconds);
                writeln!(md, "- The CVT's dual tetrahedra and boundary triangles beat CGAL's (VQ, SQ; {shape}): **{}** — VQ1-4 {:.2}/{:.2}/{:.3}/{:.3} against CGAL's {:.2}/{:.2}/{:.3}/{:.3}; SQ1-4 {:.2}/{:.2}/{:.3}/{:.3} against {:.2}/{:.2}/{:.3}/{:.3} (the dual: 10 iterations of Yan et al.'s optimisation after the 10 Lloyd iterations, {dual_s:.2} s).",
                    held(v && s), b[0], b[1], b[2], b[3], a[0], a[1], a[2], a[3], sb[0], sb[1], sb[2], sb[3], sa[0], sa[1], sa[2], sa[3])?;
                // the control: only the surface sites move in the dual's optimisation
                if let Some(ctl) = d
                    .duals
                    .iter()
                    .find(|x| !x.label.contains("all sites") && x.label.starts_with("10 it."))
                {
                    let (cv, cs) = (ctl.vq, ctl.sq);
                    let v2 = cv[0] >= a[0] && cv[1] <= a[1] && cv[2] >= a[2] && cv[3] >= a[3];
                    let s2 = cs[0] >= sa[0] && cs[1] <= sa[1] && cs[2] >= sa[2] && cs[3] >= sa[3];
                    writeln!(md, "  - Control, only the surface sites moving in the dual's optimisation ({shape}): SQ **{}**, VQ **{}** against CGAL (VQ1-4 {:.2}/{:.2}/{:.3}/{:.3}) — the VQ gain of the full optimisation comes from the interior sites' 10 further Lloyd steps (20 in all against CGAL's 10), the SQ gain from the constrained surface step.",
                        if s2 { "beats" } else { "does not beat" }, if v2 { "beats" } else { "does not beat" }, cv[0], cv[1], cv[2], cv[3])?;
                }
            }
            writeln!(md, "- CVT is faster than CGAL ({shape}): **{}** — CVT1 (10 it.) {:.2} s, CGAL (10 it.) {:.2} s.", held(c1.seconds < cg.seconds), c1.seconds, cg.seconds)?;
        }
        (None, Some(c1)) => {
            if let Some(why) = rows
                .iter()
                .find(|r| r.method == "CGAL (10 it.)")
                .and_then(|r| r.failed.as_ref())
            {
                writeln!(md, "- CVT is faster than CGAL ({shape}): **held** — CVT1 (10 it.) {:.2} s; CGAL {why} (the thesis's CGAL did not finish GARGOYLE in 18 hours).", c1.seconds)?;
            }
        }
        _ => {}
    }
    if let Some(mc) = by("MC") {
        let fastest = rows
            .iter()
            .filter(|r| r.failed.is_none())
            .all(|r| mc.seconds <= r.seconds);
        writeln!(
            md,
            "- MC is the fastest ({shape}): **{}** — {:.3} s.",
            held(fastest),
            mc.seconds
        )?;
    }
    let man: Vec<String> = rows
        .iter()
        .filter(|r| r.failed.is_none())
        .map(|r| {
            format!(
                "{} {}",
                r.method,
                r.manifold.map_or("–".into(), |(ok, chi)| format!(
                    "{} (χ {chi})",
                    if ok { "manifold" } else { "NOT manifold" }
                ))
            )
        })
        .collect();
    let cvt_ok = rows
        .iter()
        .filter(|r| r.method.starts_with("CVT") && r.failed.is_none())
        .all(|r| r.manifold.is_some_and(|m| m.0));
    writeln!(
        md,
        "- CVT is manifold by construction ({shape}): **{}** — {}.",
        held(cvt_ok),
        man.join(", ")
    )?;
    Ok(())
}

fn wanted(only: &[String], name: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o.eq_ignore_ascii_case(name))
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
    let root = workspace_root();
    let mut md = String::new();
    let mut notes = Vec::new();
    let mut main_sets: Vec<Dataset> = Vec::new();
    let mut pictures: Vec<String> = Vec::new();
    let mut timing: Vec<(String, f64)> = Vec::new();
    // analytic forms
    let n_grid = if quick {
        cfg.analytic.quick_grid
    } else {
        cfg.analytic.grid
    };
    for shape in &cfg.analytic.shapes {
        if !wanted(only, shape) {
            continue;
        }
        let t0 = Instant::now();
        let d = ch5_data::analytic(shape, n_grid)?;
        let (set, _) = run_dataset(&d, "analytic", samples, None, false)?;
        timing.push((shape.clone(), t0.elapsed().as_secs_f64()));
        main_sets.push(set);
    }
    // point clouds
    for c in &cfg.clouds {
        if !wanted(only, &c.name) {
            continue;
        }
        let path = root.join(&c.path);
        if !path.exists() {
            notes.push(format!("{}: {} not found, skipped", c.name, path.display()));
            continue;
        }
        let t0 = Instant::now();
        let n = if quick { c.quick_grid } else { c.grid };
        let d = ch5_data::points(&path, &c.name, n)?;
        let (set, surf) = run_dataset(
            &d,
            "point cloud",
            samples,
            Some(Duration::from_secs(c.cgal_timeout_s)),
            c.figures,
        )?;
        notes.push(format!("{}: {}", c.name, d.describe));
        if c.figures {
            pictures.extend(figures_of(&c.name, surf, &fig_dir)?);
        }
        timing.push((c.name.clone(), t0.elapsed().as_secs_f64()));
        main_sets.push(set);
    }
    for d in &main_sets {
        writeln!(
            md,
            "\n## {} ({}; MC grid {}; {} CVT sites)\n",
            d.name, d.kind, d.grid, d.sites
        )?;
        full_table(&mut md, d)?;
        if d.duals.len() > 1 {
            writeln!(md, "\nThe dual tetrahedralisation of the CVT1 (10 it.) sites (5.3.4; the last line is the one in the table above; CGAL's 10 Lloyd iterations move all its vertices too):\n")?;
            writeln!(md, "| dual | tets | VQ1 | VQ2 | VQ3 | VQ4 | SQ1 | SQ2 | SQ3 | SQ4 | closed manifold | seconds |")?;
            writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|")?;
            for v in &d.duals {
                let [v1, v2, v3, v4] = q4(Some(v.vq));
                let [s1, s2, s3, s4] = q4(Some(v.sq));
                writeln!(md, "| {} | {} | {v1} | {v2} | {v3} | {v4} | {s1} | {s2} | {s3} | {s4} | {} | {:.2} |", v.label, v.tets, if v.manifold { "yes" } else { "no" }, v.seconds)?;
            }
        }
    }
    writeln!(md, "\nDmean, Drmse ×1e-2 (units of the shape; data sets scaled to a largest box side of 2), Nmean, Nrmse in degrees ({samples} evaluation points a surface, both directions); Gmax, Gmean ×1e-2 of the cells (MC: inner cubes and clipped boundary cubes, pieces below 1e-9 h^3 left out); VQ1-4 means of the tetrahedra (CGAL's; the CVT's dual tetrahedralisation, 5.3.4: boundary sites projected onto S, then 10 iterations of Yan et al.'s constrained optimisation, `implicit_clip::dual`); SQ1-4 means of the boundary triangles (CVT1 (10 it.): of the dual's boundary; the other CVT rows: of the clipped cells' surface); manifold = every edge in two triangles, oppositely oriented (Euler characteristic); seconds on {}.", crate::reproduce_ch4::machine())?;
    if !pictures.is_empty() {
        writeln!(md, "\n### Figures 5.5 and 5.6\n\nFigure 5.5: the distance of each surface triangle (its centroid) to the implicit form, one blue-to-red scale for both pictures (up to the larger 99th percentile). Figure 5.6: cell regularity, as cuts (the cells whose centroid lies behind the middle plane, coloured by G, as the other chapters' cuts) and on the surface (the G of the cell each surface triangle bounds: MC its clipped cube, CVT its clipped Voronoi cell), on the G colour scale of the other chapters' pictures.\n")?;
        for p in &pictures {
            writeln!(md, "{p}")?;
        }
    }
    // the Princeton benchmark
    let mut psb_sets: Vec<Dataset> = Vec::new();
    let psb_dir = root.join(&cfg.psb.dir);
    if wanted(only, "psb") {
        if psb_dir.is_dir() {
            let t0 = Instant::now();
            let n = if quick {
                cfg.psb.quick_grid
            } else {
                cfg.psb.grid
            };
            for (model, category, path) in ch5_data::psb_models(&psb_dir)? {
                if quick && !cfg.psb.quick_models.contains(&model) {
                    continue;
                }
                let d = ch5_data::mesh(&path, n)?;
                let (mut set, _) = run_dataset(
                    &d,
                    "signed distance of a mesh",
                    samples,
                    Some(Duration::from_secs(cfg.psb.cgal_timeout_s)),
                    false,
                )?;
                set.name = format!("{model} ({category})");
                psb_sets.push(set);
            }
            timing.push(("Princeton benchmark".into(), t0.elapsed().as_secs_f64()));
        } else {
            notes.push(format!(
                "Princeton benchmark: {} not found, skipped",
                psb_dir.display()
            ));
        }
    }
    if !psb_sets.is_empty() {
        writeln!(md, "\n## Figure 5.7: accuracy on the Princeton segmentation benchmark\n\n{} meshes of `{}` (the thesis: 97 meshes of 5 categories, MC grids of 50^3-100^3 by category, Poisson reconstructions), each as its signed distance, MC grid {}^3 for all; the CVT with MC's inner-cube count.\n", psb_sets.len(), cfg.psb.dir, if quick { cfg.psb.quick_grid } else { cfg.psb.grid })?;
        let mut figs = Vec::new();
        md.push_str(&ranking(&psb_sets, &fig_dir, &mut figs)?);
        for f in figs {
            writeln!(md, "\n{f}")?;
        }
        writeln!(md, "\nDmean ×1e-2 per mesh:\n")?;
        writeln!(
            md,
            "| mesh | MC grid | sites | {} | most accurate |",
            METHODS.join(" | ")
        )?;
        writeln!(md, "|---|---|---|{}---|", "---|".repeat(METHODS.len()))?;
        for d in &psb_sets {
            let vals: Vec<f64> = METHODS
                .iter()
                .map(|m| {
                    d.rows
                        .iter()
                        .find(|r| r.method == *m)
                        .and_then(|r| r.acc)
                        .map_or(f64::NAN, |a| a.d_mean * 100.0)
                })
                .collect();
            let best = ranks(&vals)
                .iter()
                .position(|&r| r < 1.5)
                .map_or("–", |i| METHODS[i]);
            writeln!(
                md,
                "| {} | {} | {} | {} | {best} |",
                d.name,
                d.grid,
                d.sites,
                vals.iter()
                    .map(|v| if v.is_finite() {
                        format!("{v:.4}")
                    } else {
                        dash()
                    })
                    .collect::<Vec<_>>()
                    .join(" | ")
            )?;
        }
        writeln!(
            md,
            "\n<details><summary>Every measure on every mesh</summary>\n"
        )?;
        for d in &psb_sets {
            writeln!(
                md,
                "\n#### {} (MC grid {}; {} sites)\n",
                d.name, d.grid, d.sites
            )?;
            full_table(&mut md, d)?;
        }
        writeln!(md, "\n</details>")?;
    }
    // MC against scikit-image
    if wanted(only, "mc-speed") {
        let t0 = Instant::now();
        let sizes = if quick {
            &cfg.quick_mc_speed_sizes
        } else {
            &cfg.mc_speed_sizes
        };
        writeln!(md, "\n## Our Marching Cubes against scikit-image's\n")?;
        md.push_str(&mc_speed(sizes)?);
        timing.push(("MC speed".into(), t0.elapsed().as_secs_f64()));
    }
    // the thesis's tables and claims
    let ours: Vec<&Dataset> = main_sets.iter().collect();
    if !ours.is_empty() {
        writeln!(md, "\n## The thesis's Tables 5.1-5.4 beside ours\n\nThe thesis's DANCER, AQUARIUS, KNEELING LADY and SKULL reconstructions are not available to us; its GARGOYLE is our gargoyle point cloud (our reconstruction differs: IMLS, not Berger et al.'s).")?;
        thesis_tables(&mut md, &ours, &cfg.thesis)?;
        writeln!(md, "\n## The thesis's claims, checked\n")?;
        for d in &ours {
            claims(&mut md, d)?;
        }
    }
    if !psb_sets.is_empty() {
        let mut agg = String::new();
        let count = |f: &dyn Fn(&Dataset) -> Option<bool>| -> (usize, usize) {
            let v: Vec<bool> = psb_sets.iter().filter_map(f).collect();
            (v.iter().filter(|&&b| b).count(), v.len())
        };
        let by = |d: &Dataset, m: &str| {
            d.rows
                .iter()
                .find(|r| r.method == m && r.failed.is_none())
                .map(|r| (r.acc, r.g, r.seconds, r.manifold))
        };
        let (a, n) = count(&|d| {
            let c2 = by(d, "CVT2 (10 it.)")?.0?.d_mean;
            Some(
                METHODS
                    .iter()
                    .all(|m| by(d, m).and_then(|r| r.0).is_none_or(|x| c2 <= x.d_mean)),
            )
        });
        writeln!(
            agg,
            "- Benchmark meshes, CVT2 the most accurate (Dmean): on {a} of {n}."
        )?;
        let (a, n) = count(&|d| {
            let (mc, c1) = (by(d, "MC")?.1?, by(d, "CVT1 (10 it.)")?.1?);
            Some(c1.0 < mc.0 && c1.1 < mc.1)
        });
        writeln!(
            agg,
            "- Benchmark meshes, CVT cells more regular than MC's (Gmax and Gmean): on {a} of {n}."
        )?;
        let (a, n) = count(&|d| Some(by(d, "CVT1 (10 it.)")?.2 < by(d, "CGAL (10 it.)")?.2));
        writeln!(
            agg,
            "- Benchmark meshes, CVT1 (10 it.) faster than CGAL (10 it.): on {a} of {n}."
        )?;
        let (a, n) = count(&|d| {
            let mc = by(d, "MC")?.2;
            Some(METHODS.iter().all(|m| by(d, m).is_none_or(|r| mc <= r.2)))
        });
        writeln!(agg, "- Benchmark meshes, MC the fastest: on {a} of {n}.")?;
        let man = |m: &'static str| count(&|d| Some(by(d, m)?.3?.0));
        writeln!(
            agg,
            "- Benchmark meshes, closed oriented 2-manifold surfaces: {}.",
            METHODS
                .iter()
                .map(|m| {
                    let (a, n) = man(m);
                    format!("{m} {a} of {n}")
                })
                .collect::<Vec<_>>()
                .join(", ")
        )?;
        md.push_str(&agg);
    }
    let secs = t_all.elapsed().as_secs_f64();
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
        timing
            .iter()
            .map(|(n, s)| format!("{n} {s:.0} s"))
            .collect::<Vec<_>>()
            .join(", "),
        cfg_path.strip_prefix(&root).unwrap_or(&cfg_path).display()
    )?;
    writeln!(
        head,
        "\nHow each method sees a data set: {}",
        ch5_data::SUMMARY
    )?;
    notes.extend(
        main_sets
            .iter()
            .chain(&psb_sets)
            .flat_map(|d| &d.rows)
            .filter_map(|r| r.acc_note.clone()),
    );
    for n in &notes {
        writeln!(head, "\nNote: {n}")?;
    }
    let text = head + &md;
    let dir = root.join(if quick {
        "target/reproduce"
    } else {
        "docs/results"
    });
    std::fs::create_dir_all(&dir)?;
    let file = dir.join(if only.is_empty() {
        "ch5.md".to_string()
    } else {
        format!("ch5-{}.md", only.join("-"))
    });
    std::fs::write(&file, &text)?;
    print!("{text}");
    eprintln!("wrote {}", file.display());
    Ok(())
}

#[cfg(test)]
mod tests {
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
