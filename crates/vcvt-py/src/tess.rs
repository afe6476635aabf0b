//! The clipped tessellation (`clip`), its arrays, and `regularity`.

use std::path::PathBuf;

use ::regularity::{Criteria, Dim};
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tessellation::{Cells, Tessellation as Cells3Or2, Tessellator};
use voronoi_clip::{ClipOptions, PolygonDomain};

use crate::arrays::{array2, as_points3, flat_sites};
use crate::shape::{Kind, Shape};
use crate::value_error;

/// The clip options of an implicit shape for `n` sites: CVT1 (thesis 5.2), bisection to
/// `1e-6` of the box diagonal, as `vcvt --implicit` does by default.
pub(crate) fn implicit_options(
    shape: &dyn geometry::Implicit,
    meshes: bool,
) -> implicit_clip::ClipOptions {
    let (lo, hi) = shape.bbox();
    implicit_clip::ClipOptions {
        tolerance: 1e-6 * (hi - lo).length(),
        meshes,
        ..implicit_clip::ClipOptions::default()
    }
}

/// The clipped Voronoi tessellation of `sites` (flat) in `shape`, with each cell's closed
/// boundary when `meshes` (3D). Runs without the GIL; errors are the clippers' (bad input).
pub(crate) fn clip_shape(shape: &Shape, sites: &[f64], meshes: bool) -> Result<Cells3Or2, String> {
    let named = |e: &dyn std::fmt::Display| format!("{}: {e}", shape.name);
    match &shape.kind {
        Kind::Mesh { mesh, .. } => {
            let pts = as_points3(sites);
            let opts = ClipOptions {
                threads: 0,
                meshes,
                winding: false,
            };
            let c = voronoi_clip::clip(mesh, pts, &opts).map_err(|e| named(&e))?;
            Ok(Cells3Or2 {
                moments: c.cells.iter().map(tessellation::Cell::moments).collect(),
                cells: Cells::Three(c.cells),
                meshes: c.meshes,
                adjacency: Some(c.adjacency),
            })
        }
        Kind::Polygon(p) => {
            let mut d = PolygonDomain::new(p.clone());
            d.update(sites).cloned().map_err(|e| named(&e))
        }
        Kind::Implicit { f, analytic } => {
            let pts = as_points3(sites);
            let c = implicit_clip::clip_implicit(
                f.as_ref(),
                pts,
                &implicit_options(f.as_ref(), meshes),
            )
            .map_err(|e| named(&e))?;
            if let Some(exact) = analytic.exact_volume() {
                implicit_clip::check_coverage(c.volume(), exact).map_err(|e| named(&e))?;
            }
            Ok(Cells3Or2 {
                moments: c.cells.iter().map(tessellation::Cell::moments).collect(),
                cells: Cells::Three(c.cells),
                meshes: c.meshes,
                adjacency: None,
            })
        }
    }
}

/// The cells and their meshes in order of vertex count (stable), for the VTU writer: meshio
/// (5.3.5) reads polyhedra into blocks by vertex count and splits the cell data assuming the
/// blocks appear in that order (its pull request #1463); the `site` column of the file keeps
/// each cell's site.
fn by_vertex_count(
    cells: &[tessellation::Cell],
    meshes: &[tessellation::CellMesh],
) -> (Vec<tessellation::Cell>, Vec<tessellation::CellMesh>) {
    let mut order: Vec<usize> = (0..cells.len().min(meshes.len())).collect();
    order.sort_by_key(|&i| meshes[i].vertices.len());
    order
        .into_iter()
        .map(|i| (cells[i].clone(), meshes[i].clone()))
        .unzip()
}

/// Compressed sparse rows: `(indptr, indices)`.
type Csr<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i32>>);

/// A clipped Voronoi tessellation: one cell per site, in input order; arrays are computed on
/// access.
#[pyclass(module = "vcvt._vcvt", frozen)]
pub struct Tessellation {
    pub(crate) inner: Cells3Or2,
    /// The sites: the array `clip` was given (not copied), or the CVT's result.
    pub(crate) sites: Py<PyArray2<f64>>,
    pub(crate) m: usize,
}

impl Tessellation {
    /// Per cell: (measure, centroid, second moment, G, boundary).
    fn per_cell<T>(
        &self,
        f3: impl Fn(&tessellation::Cell) -> T,
        f2: impl Fn(&tessellation::Cell2) -> T,
    ) -> Vec<T> {
        match &self.inner.cells {
            Cells::Three(c) => c.iter().map(f3).collect(),
            Cells::Two(c) => c.iter().map(f2).collect(),
        }
    }
}

#[pymethods]
impl Tessellation {
    /// 2 or 3.
    #[getter]
    fn dim(&self) -> usize {
        self.m
    }

    fn __len__(&self) -> usize {
        self.inner.cells.len()
    }

    /// The sites, `(n, dim)`: the array given to `clip` (the same object), or the CVT's.
    #[getter]
    fn sites<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.sites.bind(py).clone()
    }

    /// Each cell's volume (area in 2D); 0 for an empty cell.
    #[getter]
    fn volume<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_cell(|c| c.volume, |c| c.area).into_pyarray(py)
    }

    /// Each cell's centroid, `(n, dim)` (the site for an empty cell).
    #[getter]
    fn centroid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = match &self.inner.cells {
            Cells::Three(c) => c.iter().flat_map(|c| c.centroid.to_array()).collect(),
            Cells::Two(c) => c.iter().flat_map(|c| c.centroid.to_array()).collect(),
        };
        array2(py, v, self.m)
    }

    /// Each cell's second moment about its centroid, `∫ (x - c)(x - c)^T`, `(n, dim, dim)`.
    #[getter]
    fn second_moment<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let m = self.m;
        let v: Vec<f64> = match &self.inner.cells {
            Cells::Three(c) => c
                .iter()
                .flat_map(|c| c.second.transpose().to_cols_array())
                .collect(),
            Cells::Two(c) => c
                .iter()
                .flat_map(|c| c.second.transpose().to_cols_array())
                .collect(),
        };
        let n = v.len() / (m * m);
        Array3::from_shape_vec((n, m, m), v)
            .expect("n m m values")
            .into_pyarray(py)
    }

    /// Each cell's G (thesis eq. 3.4); NaN for an empty cell.
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_cell(|c| c.g, |c| c.g).into_pyarray(py)
    }

    /// Whether each cell meets the shape's boundary.
    #[getter]
    fn boundary<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.per_cell(|c| c.boundary, |c| c.boundary)
            .into_pyarray(py)
    }

    /// The cell adjacency as compressed sparse rows `(indptr, indices)`: the neighbours of
    /// cell `i` are `indices[indptr[i]:indptr[i + 1]]`, sorted (the sites' Delaunay graph);
    /// `None` for an implicit shape (its clipper does not keep it).
    #[getter]
    fn neighbors<'py>(&self, py: Python<'py>) -> Option<Csr<'py>> {
        let a = self.inner.adjacency.as_ref()?;
        let indptr: Vec<i64> = a.offsets.iter().map(|&o| i64::from(o)).collect();
        let indices: Vec<i32> = a.neighbours.iter().map(|&v| v as i32).collect();
        Some((indptr.into_pyarray(py), indices.into_pyarray(py)))
    }

    /// Whether the cells' closed boundaries were kept (`clip(..., cells=True)`, 3D).
    #[getter]
    fn has_cells(&self) -> bool {
        !self.inner.meshes.is_empty()
    }

    /// Cell `i`'s closed boundary: vertices `(k, 3)` and triangles `(t, 3)`, counter-clockwise
    /// seen from outside (3D, `cells=True`); in 2D, its boundary loops as a list of `(k, 2)`
    /// arrays.
    fn cell<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.cells.len();
        if i >= n {
            return Err(value_error(format!("cell {i}: there are {n} cells")));
        }
        if let Cells::Two(c) = &self.inner.cells {
            let loops: Vec<Bound<'py, PyArray2<f64>>> = c[i]
                .loops
                .iter()
                .map(|l| array2(py, l.iter().flat_map(|p| p.to_array()).collect(), 2))
                .collect();
            return Ok(loops.into_pyobject(py)?.into_any());
        }
        let Some(mesh) = self.inner.meshes.get(i) else {
            return Err(value_error(
                "the cells' boundaries were not kept: clip with cells=True",
            ));
        };
        Ok(
            crate::arrays::mesh_arrays(py, &mesh.vertices, &mesh.triangles)
                .into_pyobject(py)?
                .into_any(),
        )
    }

    /// Writes the cells as a VTK unstructured grid (`.vtu`, readable by meshio, pyvista,
    /// ParaView): polyhedra in 3D (needs `cells=True`), polygons at z = 0 in 2D, with the
    /// per-cell volume, G and boundary flag. Returns the number of VTK cells written.
    fn write_vtu(&self, py: Python<'_>, path: PathBuf) -> PyResult<usize> {
        if self.m == 3 && self.inner.meshes.is_empty() {
            return Err(value_error(
                "write_vtu: the cells' boundaries were not kept: clip with cells=True",
            ));
        }
        py.detach(|| {
            let file = std::fs::File::create(&path)?;
            match &self.inner.cells {
                Cells::Three(c) => {
                    let (cells, meshes) = by_vertex_count(c, &self.inner.meshes);
                    mesh_io::write::write_vtu3(file, &cells, &meshes)
                }
                Cells::Two(c) => mesh_io::write::write_vtu2(file, c),
            }
        })
        .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))
    }

    fn __repr__(&self) -> String {
        let vol: f64 = self.per_cell(|c| c.volume, |c| c.area).iter().sum();
        format!(
            "Tessellation({} cells in {}D, total {} {vol:.6})",
            self.inner.cells.len(),
            self.m,
            if self.m == 2 { "area" } else { "volume" }
        )
    }
}

/// The clipped Voronoi cells of `sites` (`(n, dim)` float64) in `shape`; `cells` keeps each
/// cell's closed boundary (3D: for `Tessellation.cell` and `write_vtu`); `threads` as in
/// `cvt`.
#[pyfunction]
#[pyo3(signature = (shape, sites, cells = false, threads = 0))]
pub(crate) fn clip(
    py: Python<'_>,
    shape: &Shape,
    sites: PyReadonlyArray2<'_, f64>,
    cells: bool,
    threads: usize,
) -> PyResult<Tessellation> {
    let flat = flat_sites(&sites, shape.m(), "sites")?;
    let inner = py
        .detach(|| crate::in_pool(threads, || clip_shape(shape, &flat, cells)).and_then(|r| r))
        .map_err(value_error)?;
    Ok(Tessellation {
        inner,
        sites: (*sites).clone().unbind(),
        m: shape.m(),
    })
}

/// Seconds of `repeats` clips of `sites` in `shape` timed inside Rust (no conversion, no
/// arrays): the reference of the binding's overhead benchmark (`bench/overhead.py`).
#[pyfunction]
#[pyo3(signature = (shape, sites, cells = false, repeats = 1))]
pub(crate) fn _time_clip(
    py: Python<'_>,
    shape: &Shape,
    sites: PyReadonlyArray2<'_, f64>,
    cells: bool,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    let flat = flat_sites(&sites, shape.m(), "sites")?;
    py.detach(|| {
        (0..repeats)
            .map(|_| {
                let t0 = std::time::Instant::now();
                let t = clip_shape(shape, &flat, cells)?;
                let secs = t0.elapsed().as_secs_f64();
                drop(t);
                Ok(secs)
            })
            .collect::<Result<Vec<f64>, String>>()
    })
    .map_err(value_error)
}

/// The thesis's regularity criteria (section 3.3) of the values `g` (non-finite ones are
/// skipped and counted): a dict of `cells`, `skipped`, `g_max`, `g_min`, `g_mean`,
/// `g_median`, `g_rmse` (as printed in the thesis, about `G_m`), `g_std` (about the mean),
/// `g_optimal` (`G_m`). With `boundary` (one flag a value), the interior cells only.
#[pyfunction]
#[pyo3(signature = (g, dim = 3, boundary = None))]
pub(crate) fn regularity<'py>(
    py: Python<'py>,
    g: PyReadonlyArray1<'_, f64>,
    dim: usize,
    boundary: Option<PyReadonlyArray1<'_, bool>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = match dim {
        2 => Dim::Two,
        3 => Dim::Three,
        _ => return Err(value_error(format!("dim {dim}: must be 2 or 3"))),
    };
    let gs = g.as_array().to_vec();
    let c = match &boundary {
        None => Criteria::of(&gs, d),
        Some(b) => {
            let b = b.as_array().to_vec();
            if b.len() != gs.len() {
                return Err(value_error(format!(
                    "boundary: {} flags for {} values of g",
                    b.len(),
                    gs.len()
                )));
            }
            Criteria::of_interior(&gs, &b, d)
        }
    };
    let c = c.ok_or_else(|| value_error("g: no finite value"))?;
    let out = PyDict::new(py);
    out.set_item("cells", c.cells)?;
    out.set_item("skipped", c.skipped)?;
    out.set_item("g_max", c.g_max)?;
    out.set_item("g_min", c.g_min)?;
    out.set_item("g_mean", c.g_mean)?;
    out.set_item("g_median", c.g_median)?;
    out.set_item("g_rmse", c.g_rmse)?;
    out.set_item("g_std", c.g_std)?;
    out.set_item("g_optimal", c.g_optimal)?;
    Ok(out)
}
