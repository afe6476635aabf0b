//! The methods on one data set: Marching Cubes, CGAL (10 it.), the CVT rows.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use cvt_opt::{lloyd, Stop, Tessellated};
use glam::DVec3;
use implicit_clip::{clip_implicit, ClipOptions, Implicit, ImplicitClip, ImplicitDomain, Method};
use regularity::surface::Surface;

use super::metrics::{
    acc_of, acc_or_note, cell_g_per_surface_triangle, distances, g_stats, quality, topology,
};
use super::rows::{
    CutCells, Dataset, DualVariant, FigureSurfaces, Painted, Row, METHODS, MIN_PIECE,
};
use crate::cgal_mesh3;
use crate::ch5_data::Prepared;
use crate::harness::{workspace_root, Result};

/// vertices merged by position, triangles on a cube face supported by that face, the others
/// on the surface), for the cut picture.
pub(super) fn mc_cut_cells(
    grid: &marching_cubes::Grid<'_>,
    tess: &marching_cubes::Tessellation,
) -> CutCells {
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
            m.support
                .push(face.map_or(voronoi_clip::ON_SURFACE, voronoi_clip::Support::Bisector));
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

pub(super) fn mc_row(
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
pub(super) fn cgal_row(d: &Prepared, samples: usize, timeout: Option<Duration>) -> Result<Row> {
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
pub(super) fn cvt_rows(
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
        let dom = Tessellated::new(ImplicitDomain::new(f.clone(), opts(method), d.volume)?);
        let t0 = Instant::now();
        let out = lloyd(&dom, &flat, Stop::iterations(10), |_| true)?;
        let sites: Vec<DVec3> = out
            .sites
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let c = clip_implicit(f.as_ref(), &sites, &opts(method))?;
        let secs = t0.elapsed().as_secs_f64();
        let dual = if method == Method::Cvt1 {
            dual_variants(d, &sites, &c, opts(Method::Cvt1), surf)?
        } else {
            None
        };
        rows.push(row_of(name, &c, secs, dual)?);
        if figures {
            cvt_figures(&c, method, reference, surf);
        }
    }
    Ok(())
}

/// All methods on one data set.
pub(super) fn run_dataset(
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

/// The dual tetrahedralisation of 5.3.4 of the CVT1 (10 it.) `sites` (their clip `c`): boundary
/// sites projected onto S, then 10 iterations of Yan et al.'s constrained optimisation, once
/// with every site moving (Yan et al.: 20 steps in all for the interior sites, against CGAL's 10
/// Lloyd iterations) and once with only the surface sites moving (equal work, and the thesis's
/// wording: "projecting the sites of the boundary Voronoi cells on the surface and then
/// optimizing their position"; issue 21, item 3); on the analytic forms also the plain
/// projection (decision 0010). Each variant goes to `surf.duals`; returns the (VQ, SQ) of the
/// last, the equal-work one, which the tables and the verdicts use.
/// The dual variant with every site moving in the optimisation.
pub(super) const ALL_SITES: &str = "10 it., all sites (Yan et al.; 20 steps in all)";
/// The dual variant the verdicts use: only the surface sites move.
pub(super) const EQUAL_WORK: &str = "10 it., surface sites only (equal work)";

fn dual_variants(
    d: &Prepared,
    sites: &[DVec3],
    c: &ImplicitClip,
    clip: ClipOptions,
    surf: &mut FigureSurfaces,
) -> Result<Option<([f64; 4], [f64; 4])>> {
    let f: &Arc<dyn Implicit> = &d.f;
    let flags: Vec<bool> = c.cells.iter().map(|c| c.boundary).collect();
    let variants: &[(&str, usize, bool)] = if d.describe == "analytic" {
        &[
            ("projected, not optimised", 0, true),
            (ALL_SITES, 10, true),
            (EQUAL_WORK, 10, false),
        ]
    } else {
        &[(ALL_SITES, 10, true), (EQUAL_WORK, 10, false)]
    };
    let mut last = None;
    for &(label, iterations, move_interior) in variants {
        let t0 = Instant::now();
        let o = implicit_clip::dual::DualOptions {
            iterations,
            clip: clip.clone(),
            keep: if iterations == 0 {
                implicit_clip::dual::TetSelection::Centroid
            } else {
                implicit_clip::dual::TetSelection::SurfaceCircumcentre
            },
            move_interior,
        };
        let dm =
            implicit_clip::dual::dual_tetrahedralisation_optimised(f.as_ref(), sites, &flags, &o)?;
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
    Ok(last)
}

/// The surfaces and cells of Figures 5.5 and 5.6 from the CVT's clip `c`: CVT1's cut cells and
/// G per surface triangle, CVT2's distance per surface triangle.
fn cvt_figures(
    c: &ImplicitClip,
    method: Method,
    reference: &dyn Surface,
    surf: &mut FigureSurfaces,
) {
    let (bv, bt) = c.boundary_surface();
    if method == Method::Cvt1 {
        surf.cvt1_cells = Some(CutCells {
            cells: c.cells.clone(),
            meshes: c.meshes.clone(),
        });
        let g = cell_g_per_surface_triangle(c);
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
