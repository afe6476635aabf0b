//! The data sets of `cargo xtask reproduce ch5` (thesis 5.3.1.2) and how each method sees them.
//!
//! - **Analytic** forms (the unit sphere, the torus R = 1, r = 0.4): MC samples the exact
//!   function on its grid; CGAL and the CVT evaluate the exact function.
//! - **Meshes** (the Princeton segmentation benchmark, `../shared/models/psb`): the implicit
//!   form is the mesh's signed distance ([`implicit_clip::mesh_sdf::MeshSdf`], sign by the
//!   generalised winding number), the mesh centred and scaled to a largest box side of 2. The
//!   thesis used Poisson reconstructions of these meshes; with the signed distance the
//!   reference surface of the accuracy measures is the mesh itself.
//! - **Point clouds** (`../shared/pointclouds/gargoyle.ply`, the thesis's GARGOYLE): the
//!   implicit form is the cloud's reconstruction ([`Reconstruction`]: screened Poisson, crate
//!   `poisson`, as the thesis; or IMLS, [`implicit_clip::points::ImlsSurface`]), the cloud
//!   centred and scaled to a largest side of 2. IMLS has spurious small components away from
//!   the data (Poisson is watertight), so the table is kept as one solid
//!   ([`GridField::keep_largest_solid`]: the largest inside component, cavities filled); the
//!   reference surface is the zero set of that cleaned table's interpolant, the function all
//!   three methods see.
//!
//! For meshes and point clouds the implicit form is tabulated once, on a grid twice as fine as
//! MC's (spacing `h / 2`, every MC node a node of it), and CGAL (which cannot call our code:
//! [`CgalShape::Grid`]) and the CVT both evaluate its trilinear interpolant; MC takes its node
//! values from the same table. The interpolation error of the fine grid (`~ kappa (h/2)^2 / 8`)
//! is well below every method's own error at cube edge `h`, and all three methods see the same
//! function. MC's grid has cubic cells of edge `h` over the shape's box padded by two cubes;
//! "N^3" names the node count on the box's longest axis.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use glam::DVec3;
use implicit_clip::grid::GridField;
use implicit_clip::Implicit;
use regularity::surface::{ImplicitSurface, Surface, SurfacePoint, TriSurface};

use crate::cgal_mesh3::{self, CgalShape};

/// One sentence for the report: how each method sees a data set (the module docs).
pub const SUMMARY: &str = "analytic forms are evaluated exactly by CGAL and the CVT and sampled on MC's grid; \
a mesh is its signed distance (winding-number sign) and a point cloud its reconstruction (screened Poisson, or IMLS), each \
tabulated once on a grid twice as fine as MC's, whose trilinear interpolant CGAL and the CVT both \
evaluate and whose even nodes MC takes (a point cloud's table kept as one solid: its largest inside \
component, cavities filled); accuracy is measured against the mesh itself, or the zero set of the \
cloud's cleaned table.";
use crate::harness::{target_dir, Result};

/// A data set ready for the methods.
pub struct Prepared {
    /// Its name in the tables.
    pub name: String,
    /// What the CVT clips (and, as a grid file or analytically, what CGAL meshes).
    pub f: Arc<dyn Implicit>,
    /// CGAL's view of `f`.
    pub cgal: CgalShape,
    /// MC's node values, x fastest.
    pub mc_values: Vec<f64>,
    /// MC's node counts.
    pub mc_dims: [usize; 3],
    /// MC's first node.
    pub origin: DVec3,
    /// MC's cube edge.
    pub h: f64,
    /// The surface the accuracy is measured against.
    pub reference: Box<dyn Surface>,
    /// The exact volume when known (analytic forms, meshes).
    pub volume: Option<f64>,
    /// Seconds spent building the implicit form and its grids.
    pub prepare_s: f64,
    /// How the implicit form was made, for the report.
    pub describe: String,
    /// The reference's evaluation points, sampled on first use.
    ref_points: OnceLock<std::result::Result<Vec<SurfacePoint>, String>>,
}

impl Prepared {
    /// `n` evaluation points on the reference surface, the ones
    /// [`regularity::surface::accuracy`] with seed 0 would take, sampled once (later calls
    /// return the first call's points).
    pub fn reference_points(&self, n: usize) -> Result<&[SurfacePoint]> {
        self.ref_points
            .get_or_init(|| {
                self.reference
                    .sample(n, regularity::surface::reference_seed(0))
                    .map_err(|e| format!("{}: sampling the reference surface: {e}", self.name))
            })
            .as_deref()
            .map_err(|e| e.clone().into())
    }
}

/// The analytic form `shape` ("sphere" or "torus") with MC on `n^3` nodes over `[-1.5, 1.5]^3`.
pub fn analytic(shape: &str, n: usize) -> Result<Prepared> {
    let t0 = Instant::now();
    let (f, reference, volume, cgal): (Arc<dyn Implicit>, ImplicitSurface, f64, _) = match shape {
        "sphere" => (
            Arc::new(implicit_clip::Sphere {
                center: DVec3::ZERO,
                r: 1.0,
            }),
            ImplicitSurface::sphere(DVec3::ZERO, 1.0)?,
            4.0 / 3.0 * std::f64::consts::PI,
            CgalShape::Sphere { r: 1.0 },
        ),
        "torus" => (
            Arc::new(implicit_clip::Torus { big_r: 1.0, r: 0.4 }),
            ImplicitSurface::torus(DVec3::ZERO, 1.0, 0.4)?,
            2.0 * std::f64::consts::PI.powi(2) * 0.16,
            CgalShape::Torus { big_r: 1.0, r: 0.4 },
        ),
        other => return Err(format!("unknown analytic form {other:?}").into()),
    };
    let (values, origin, spacing) = marching_cubes::sdf::chapter5_grid(shape, n);
    Ok(Prepared {
        name: shape.to_string(),
        f,
        cgal,
        mc_values: values,
        mc_dims: [n; 3],
        origin,
        h: spacing.x,
        reference: Box::new(reference),
        volume: Some(volume),
        prepare_s: t0.elapsed().as_secs_f64(),
        describe: "analytic".into(),
        ref_points: OnceLock::new(),
    })
}

/// MC's grid for a shape in the box `[lo, hi]`: `n` nodes on the longest axis, two cubes of
/// padding on every side; returns (origin, h, dims).
fn mc_frame(lo: DVec3, hi: DVec3, n: usize) -> Result<(DVec3, f64, [usize; 3])> {
    if n < 8 {
        return Err(format!("MC grid of {n} nodes: need at least 8").into());
    }
    let ext = hi - lo;
    let h = ext.max_element() / (n - 5) as f64;
    if !(h > 0.0 && h.is_finite()) {
        return Err(format!("empty or non-finite box {lo} .. {hi}").into());
    }
    let dims = [0, 1, 2].map(|a| (ext[a] / h).ceil() as usize + 5);
    let span = DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64) - 1.0;
    let origin = 0.5 * (lo + hi) - 0.5 * h * span;
    Ok((origin, h, dims))
}

/// An implicit form tabulated for the three methods ([`tabulate`]).
struct Tabulated {
    /// The fine grid (CGAL's and the CVT's function).
    fine: Arc<GridField>,
    /// CGAL's grid file.
    cgal: CgalShape,
    /// MC's node values.
    mc_values: Vec<f64>,
    /// MC's node counts.
    mc_dims: [usize; 3],
    /// MC's first node.
    origin: DVec3,
    /// MC's cube edge.
    h: f64,
    /// What [`GridField::keep_largest_solid`] changed, when asked.
    cleaning: Option<implicit_clip::grid::SolidCleaning>,
}

/// Tabulates `f_true` on the fine grid of MC's frame and takes MC's values from it (see the
/// module docs); `name` names the grid file written for CGAL.
fn tabulate(
    name: &str,
    f_true: &dyn Implicit,
    lo: DVec3,
    hi: DVec3,
    n: usize,
    clean: bool,
) -> Result<Tabulated> {
    let (origin, h, dims) = mc_frame(lo, hi, n)?;
    let fine_dims = dims.map(|d| 2 * d - 1);
    let upper =
        origin + h * (DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64) - DVec3::ONE);
    let mut fine = GridField::sample(f_true, origin, upper, fine_dims)
        .map_err(|e| format!("{name}: sampling the implicit form: {e}"))?;
    let mut cleaning = None;
    if clean {
        let (c, r) = fine.keep_largest_solid();
        fine = c;
        cleaning = Some(r);
    }
    let mut mc = Vec::with_capacity(dims[0] * dims[1] * dims[2]);
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                mc.push(
                    fine.node_value(2 * i, 2 * j, 2 * k)
                        .ok_or_else(|| format!("{name}: node ({i}, {j}, {k}) off the grid"))?,
                );
            }
        }
    }
    let dir = target_dir(&crate::harness::workspace_root()).join("cgal");
    std::fs::create_dir_all(&dir)?;
    let file = dir.join(format!("ch5-{name}-{n}.grid"));
    let vals = fine.values();
    let [fx, fy, _] = fine_dims;
    let inv = 2.0 / h;
    cgal_mesh3::write_grid(&file, fine_dims, origin, upper, |p| {
        let q = ((p - origin) * inv).round();
        vals[q.x as usize + fx * (q.y as usize + fy * q.z as usize)]
    })?;
    Ok(Tabulated {
        fine: Arc::new(fine),
        cgal: CgalShape::Grid(file),
        mc_values: mc,
        mc_dims: dims,
        origin,
        h,
        cleaning,
    })
}

/// A Princeton benchmark mesh (OBJ) as a signed distance (see the module docs).
pub fn mesh(path: &Path, n: usize) -> Result<Prepared> {
    let t0 = Instant::now();
    let m = crate::figures::normalised(crate::figures::load(path)?);
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    let sdf = implicit_clip::mesh_sdf::MeshSdf::new(&m.vertices, &m.triangles)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let (lo, hi) = bbox(&m.vertices);
    let Tabulated {
        fine,
        cgal,
        mc_values,
        mc_dims,
        origin,
        h,
        ..
    } = tabulate(&format!("psb{name}"), &sdf, lo, hi, n, false)?;
    let volume = regularity::mesh_moments(&m.vertices, &m.triangles, DVec3::ZERO).volume;
    let reference = TriSurface::new(m.vertices, m.triangles)?;
    Ok(Prepared {
        name,
        f: fine,
        cgal,
        mc_values,
        mc_dims,
        origin,
        h,
        reference: Box::new(reference),
        volume: Some(volume),
        prepare_s: t0.elapsed().as_secs_f64(),
        describe: "signed distance of the mesh (winding-number sign), fine grid".into(),
        ref_points: OnceLock::new(),
    })
}

/// How a point cloud becomes an implicit form.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Reconstruction {
    /// Screened Poisson (crate `poisson`, Kazhdan's defaults: depth 8), the thesis's.
    Poisson,
    /// Implicit moving least squares ([`implicit_clip::points::ImlsSurface`]).
    Imls,
}

impl Reconstruction {
    /// `"poisson"` or `"imls"` (any case).
    pub fn named(word: &str) -> Result<Reconstruction> {
        match word.to_ascii_lowercase().as_str() {
            "poisson" => Ok(Reconstruction::Poisson),
            "imls" => Ok(Reconstruction::Imls),
            o => Err(format!("ch5.ron: unknown reconstruction {o:?} (poisson or imls)").into()),
        }
    }

    /// Its name in the tables.
    pub fn label(self) -> &'static str {
        match self {
            Reconstruction::Poisson => "Poisson",
            Reconstruction::Imls => "IMLS",
        }
    }
}

/// The implicit form of `cloud` by `how`, the box its surface lies in, and a description.
fn reconstruct(
    cloud: &implicit_clip::points::OrientedPoints,
    how: Reconstruction,
    path: &Path,
) -> Result<(Arc<dyn Implicit>, DVec3, DVec3, String)> {
    let (lo, hi) = bbox(&cloud.points);
    let t0 = Instant::now();
    let bad = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let (f, grow, what): (Arc<dyn Implicit>, f64, String) = match how {
        Reconstruction::Imls => {
            let imls = implicit_clip::points::ImlsSurface::new(cloud).map_err(|e| bad(&e))?;
            // the surface lies within the cloud's box grown by the kernel's reach
            let (grow, h) = (3.0 * imls.h(), imls.h());
            (
                Arc::new(imls),
                grow,
                format!("IMLS reconstruction (h = {h:.4})"),
            )
        }
        Reconstruction::Poisson => {
            let params = poisson::PoissonParams::default();
            let p = poisson::PoissonSurface::new(&cloud.points, &cloud.normals, &params)
                .map_err(|e| bad(&e))?;
            let what = format!(
                "screened Poisson reconstruction (depth {}, {} octree nodes, iso-value {:.4})",
                params.depth,
                p.node_count(),
                p.iso_value()
            );
            // Kazhdan's cube: 1.1 times the largest side, so 5 % of it on every side
            let grow = 0.05 * (hi - lo).max_element();
            (Arc::new(p), grow, what)
        }
    };
    let secs = t0.elapsed().as_secs_f64();
    let (blo, bhi) = f.bbox();
    let (slo, shi) = (
        (lo - DVec3::splat(grow)).max(blo),
        (hi + DVec3::splat(grow)).min(bhi),
    );
    Ok((
        f,
        slo,
        shi,
        format!("{what} of {} points in {secs:.2} s", cloud.len()),
    ))
}

/// An oriented point cloud (PLY / xyz) through its reconstruction `how` (see the module
/// docs); `name` names its grid file.
pub fn points(path: &Path, name: &str, n: usize, how: Reconstruction) -> Result<Prepared> {
    let t0 = Instant::now();
    let mut cloud = implicit_clip::points::read_points(path)?;
    crate::figures::normalise_points(&mut cloud.points);
    let (f, slo, shi, what) = reconstruct(&cloud, how, path)?;
    let Tabulated {
        fine,
        cgal,
        mc_values,
        mc_dims,
        origin,
        h,
        cleaning,
    } = tabulate(name, f.as_ref(), slo, shi, n, true)?;
    // the reference is the field every method sees: the cleaned table's interpolant
    let (fv, fg) = (fine.clone(), fine.clone());
    let reference = ImplicitSurface::new(
        move |x| fv.value(x),
        move |x| fg.gradient(x).unwrap_or(DVec3::ZERO),
        fine.origin(),
        fine.upper(),
    )?;
    Ok(Prepared {
        name: name.to_string(),
        f: fine,
        cgal,
        mc_values,
        mc_dims,
        origin,
        h,
        reference: Box::new(reference),
        volume: None,
        prepare_s: t0.elapsed().as_secs_f64(),
        describe: format!(
            "{what}, fine grid, kept as one solid ({})",
            cleaning.map_or("-".to_string(), |r| format!(
                "{} inside components, {} nodes of the smaller ones set outside, {} cavities \
                 ({} nodes) filled",
                r.inside_components, r.nodes_to_outside, r.cavities, r.nodes_to_inside
            ))
        ),
        ref_points: OnceLock::new(),
    })
}

/// The meshes of the Princeton benchmark directory `dir`, by model number, with their
/// categories from `MANIFEST.csv` ("?" when absent).
pub fn psb_models(dir: &Path) -> Result<Vec<(u32, String, PathBuf)>> {
    let manifest = std::fs::read_to_string(dir.join("MANIFEST.csv")).unwrap_or_default();
    let category = |m: u32| -> String {
        manifest
            .lines()
            .find_map(|l| {
                let mut it = l.split(',');
                (it.next()?.trim().parse::<u32>().ok()? == m)
                    .then(|| it.next().unwrap_or("?").to_string())
            })
            .unwrap_or_else(|| "?".into())
    };
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "obj") {
            if let Some(m) = p
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.parse().ok())
            {
                out.push((m, category(m), p));
            }
        }
    }
    out.sort_by_key(|x| x.0);
    Ok(out)
}

fn bbox(v: &[DVec3]) -> (DVec3, DVec3) {
    v.iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mc_frame_pads_and_covers_the_box() {
        let (lo, hi) = (DVec3::new(-1.0, -0.5, -0.2), DVec3::new(1.0, 0.5, 0.2));
        let (o, h, d) = mc_frame(lo, hi, 50).unwrap();
        assert_eq!(d[0], 50);
        let top = o + h * DVec3::new(d[0] as f64 - 1.0, d[1] as f64 - 1.0, d[2] as f64 - 1.0);
        assert!((lo - o).min_element() >= 2.0 * h - 1e-12, "{o} {lo}");
        assert!((top - hi).min_element() >= 2.0 * h - 1e-12, "{top} {hi}");
        assert!(mc_frame(lo, hi, 4).is_err());
        assert!(mc_frame(lo, lo, 50).is_err());
    }

    #[test]
    fn tabulated_mc_values_are_the_true_values_at_the_nodes() {
        let s = implicit_clip::Sphere {
            center: DVec3::ZERO,
            r: 0.7,
        };
        let t = tabulate(
            "test-sphere",
            &s,
            DVec3::splat(-0.7),
            DVec3::splat(0.7),
            12,
            false,
        )
        .unwrap();
        let (fine, mc, dims, o, h) = (t.fine, t.mc_values, t.mc_dims, t.origin, t.h);
        for (idx, &v) in mc.iter().enumerate() {
            let (i, j, k) = (
                idx % dims[0],
                (idx / dims[0]) % dims[1],
                idx / (dims[0] * dims[1]),
            );
            let p = o + h * DVec3::new(i as f64, j as f64, k as f64);
            assert!((v - s.value(p)).abs() < 1e-12);
            assert!((fine.value(p) - v).abs() < 1e-12);
        }
    }
}
