//! The shapes a tessellation lives in: a closed triangle mesh, a simple polygon (2D) or an
//! implicit shape; `read_mesh` and `sample`.

use std::path::PathBuf;
use std::sync::Arc;

use geometry::mesh::{validate, TriMesh};
use geometry::Implicit;
use implicit_clip::AnalyticShape;
use numpy::{PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use tessellation::Tessellator;
use voronoi_clip::clip2::Polygon;
use voronoi_clip::PolygonDomain;

use crate::arrays::{array2, points2, points3, MeshArrays};
use crate::value_error;

/// What a [`Shape`] is.
pub(crate) enum Kind {
    /// A validated closed, oriented, non-self-intersecting triangle mesh and its volume.
    Mesh { mesh: TriMesh, volume: f64 },
    /// A validated simple polygon.
    Polygon(Polygon),
    /// An implicit shape (negative inside) and its exact volume when known.
    Implicit {
        f: Arc<dyn Implicit>,
        analytic: Arc<dyn AnalyticShape>,
    },
}

/// A shape, validated once when made: `Shape.mesh(vertices, triangles)`,
/// `Shape.polygon(vertices)`, `Shape.implicit(spec)` or `Shape.load(path)`.
#[pyclass(module = "vcvt._vcvt", frozen)]
pub struct Shape {
    pub(crate) kind: Kind,
    /// What it is, for messages: the file, "mesh", "polygon" or the spec.
    pub(crate) name: String,
}

/// Mesh formats `Shape.load` reads as meshes (anything else is read as a polygon file).
const MESH_EXTENSIONS: [&str; 5] = ["obj", "off", "ply", "gltf", "glb"];

impl Shape {
    /// The dimension (2 for a polygon, else 3).
    pub(crate) fn m(&self) -> usize {
        match self.kind {
            Kind::Polygon(_) => 2,
            _ => 3,
        }
    }

    /// A mesh shape from a validated mesh.
    fn from_mesh(mesh: TriMesh, name: String) -> Shape {
        let volume = mesh.volume();
        Shape {
            kind: Kind::Mesh { mesh, volume },
            name,
        }
    }

    /// `n` uniform random points inside (flat, `m` coordinates each), reproducible for `seed`.
    pub(crate) fn sample_flat(&self, n: usize, seed: u64) -> Result<Vec<f64>, String> {
        let pts = match &self.kind {
            Kind::Mesh { mesh, .. } => geometry::mesh::sample_inside(mesh, n, seed)
                .iter()
                .flat_map(|p| p.to_array())
                .collect(),
            Kind::Polygon(p) => PolygonDomain::new(p.clone()).sample(n, seed),
            Kind::Implicit { f, .. } => {
                implicit_clip::sample_inside(f.as_ref(), n, seed, n.max(1000) * 10_000)
                    .iter()
                    .flat_map(|p| p.to_array())
                    .collect()
            }
        };
        if pts.len() < n * self.m() {
            return Err(format!(
                "{}: only {} of {n} random points fell inside the shape (is it empty?)",
                self.name,
                pts.len() / self.m()
            ));
        }
        Ok(pts)
    }
}

/// Triangle indices (an `(k, 3)` int64 array) as `u32`, each checked to be an index.
fn index_triangles(t: &PyReadonlyArray2<'_, i64>) -> PyResult<Vec<[u32; 3]>> {
    if t.shape()[1] != 3 {
        return Err(value_error(format!(
            "triangles: expected a (k, 3) array of vertex indices, got shape ({}, {})",
            t.shape()[0],
            t.shape()[1]
        )));
    }
    let mut out = Vec::with_capacity(t.shape()[0]);
    for (i, row) in t.as_array().rows().into_iter().enumerate() {
        let mut tri = [0u32; 3];
        for (k, &v) in row.iter().enumerate() {
            tri[k] = u32::try_from(v).map_err(|_| {
                value_error(format!(
                    "triangles[{i}]: vertex index {v} is not an index (0 to 2^32 - 1)"
                ))
            })?;
        }
        out.push(tri);
    }
    Ok(out)
}

#[pymethods]
impl Shape {
    /// A closed triangle mesh: `vertices` an `(n, 3)` float64 array, `triangles` a `(k, 3)`
    /// int64 array of vertex indices. Validated exactly (closed, manifold, consistently
    /// oriented, no self-intersection, non-zero volume; an inward mesh is flipped); a bad
    /// mesh raises `ValueError` naming the triangle, edge or vertex.
    #[staticmethod]
    fn mesh(
        py: Python<'_>,
        vertices: PyReadonlyArray2<'_, f64>,
        triangles: PyReadonlyArray2<'_, i64>,
    ) -> PyResult<Shape> {
        let mesh = TriMesh {
            vertices: points3(&vertices, "vertices")?.into_owned(),
            triangles: index_triangles(&triangles)?,
        };
        let (mesh, _) = py
            .detach(|| validate(mesh))
            .map_err(|e| value_error(format!("mesh: {e}")))?;
        Ok(Shape::from_mesh(mesh, "mesh".into()))
    }

    /// A simple polygon (2D): `vertices` an `(n, 2)` float64 array in either orientation.
    /// Raises `ValueError` naming the vertex or edges for a polygon that is not simple.
    #[staticmethod]
    fn polygon(vertices: PyReadonlyArray2<'_, f64>) -> PyResult<Shape> {
        let v = points2(&vertices, "polygon")?.into_owned();
        let p = Polygon::new(v).map_err(|e| value_error(format!("polygon: {e}")))?;
        Ok(Shape {
            kind: Kind::Polygon(p),
            name: "polygon".into(),
        })
    }

    /// An implicit shape from the spec language of `vcvt --implicit` (e.g. `"sphere(1)"`,
    /// `"torus(1,0.4)"`, CSG of them). Raises `ValueError` with the column for a bad spec.
    #[staticmethod]
    fn implicit(spec: &str) -> PyResult<Shape> {
        let analytic: Arc<dyn AnalyticShape> =
            Arc::from(implicit_clip::parse(spec).map_err(|e| {
                let shown = implicit_clip::spec::excerpt(spec, e.column, 60);
                value_error(format!("implicit {shown:?}: {e}"))
            })?);
        let f: Arc<dyn Implicit> = analytic.clone();
        Ok(Shape {
            kind: Kind::Implicit { f, analytic },
            name: spec.to_string(),
        })
    }

    /// A mesh file (OBJ, OFF, PLY, glTF / GLB) or a polygon file (two numbers a line),
    /// validated. Raises `ValueError` naming the file and line, or the element.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Shape> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let name = path.display().to_string();
        if MESH_EXTENSIONS.contains(&ext.as_str()) {
            let (mesh, _) = py
                .detach(|| mesh_io::load_validated(&path))
                .map_err(|e| value_error(e.to_string()))?;
            return Ok(Shape::from_mesh(mesh, name));
        }
        let file = mesh_io::read_polygon(&path).map_err(|e| value_error(e.to_string()))?;
        let p = Polygon::new(file.vertices).map_err(|e| value_error(format!("{name}: {e}")))?;
        Ok(Shape {
            kind: Kind::Polygon(p),
            name,
        })
    }

    /// 2 for a polygon, 3 otherwise.
    #[getter]
    fn dim(&self) -> usize {
        self.m()
    }

    /// The file, `"mesh"`, `"polygon"` or the implicit spec.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The volume (area of a polygon); `None` for an implicit shape without a closed form.
    #[getter]
    fn volume(&self) -> Option<f64> {
        match &self.kind {
            Kind::Mesh { volume, .. } => Some(*volume),
            Kind::Polygon(p) => Some(p.area()),
            Kind::Implicit { analytic, .. } => analytic.exact_volume(),
        }
    }

    /// The vertices and triangles of a mesh shape (after validation: oriented outward).
    fn mesh_arrays<'py>(&self, py: Python<'py>) -> PyResult<MeshArrays<'py>> {
        let Kind::Mesh { mesh, .. } = &self.kind else {
            return Err(value_error(format!("{}: not a mesh shape", self.name)));
        };
        Ok(crate::arrays::mesh_arrays(
            py,
            &mesh.vertices,
            &mesh.triangles,
        ))
    }

    fn __repr__(&self) -> String {
        let what = match &self.kind {
            Kind::Mesh { mesh, volume } => format!(
                "mesh, {} vertices, {} triangles, volume {volume:.6}",
                mesh.vertices.len(),
                mesh.triangles.len()
            ),
            Kind::Polygon(p) => format!("polygon, {} vertices", p.vertices.len()),
            Kind::Implicit { .. } => "implicit".to_string(),
        };
        format!("Shape({:?}: {what})", self.name)
    }
}

/// Reads and validates a closed triangle mesh file (OBJ, OFF, PLY, glTF / GLB): its vertices
/// (`(n, 3)` float64) and triangles (`(k, 3)` int64), oriented outward. Raises `ValueError`
/// naming the file and line (a parse error) or the element (an open edge, a self-intersection).
#[pyfunction]
pub(crate) fn read_mesh<'py>(py: Python<'py>, path: PathBuf) -> PyResult<MeshArrays<'py>> {
    let (mesh, _) = py
        .detach(|| mesh_io::load_validated(&path))
        .map_err(|e| value_error(e.to_string()))?;
    Shape::from_mesh(mesh, path.display().to_string()).mesh_arrays(py)
}

/// `n` uniform random points inside `shape` (`(n, m)` float64), reproducible for `seed`.
#[pyfunction]
#[pyo3(signature = (shape, n, seed = 0))]
pub(crate) fn sample<'py>(
    py: Python<'py>,
    shape: &Shape,
    n: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = py
        .detach(|| shape.sample_flat(n, seed))
        .map_err(value_error)?;
    Ok(array2(py, pts, shape.m()))
}
