//! numpy arrays in and out, and `delaunay`.

use std::borrow::Cow;

use delaunay3::{BuildError, BuildOptions, Triangulation};
use glam::{DVec2, DVec3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::value_error;

// `DVec3` is `#[repr(C)] { x, y, z: f64 }`: a C-contiguous (n, 3) float64 array is `n` of them.
const _: () = assert!(std::mem::size_of::<DVec3>() == 24 && std::mem::align_of::<DVec3>() == 8);
const _: () = assert!(std::mem::size_of::<DVec2>() == 16 && std::mem::align_of::<DVec2>() == 8);

/// Checks that `a` is `(n, m)`; the error names `what`.
fn check_columns(a: &PyReadonlyArray2<'_, f64>, m: usize, what: &str) -> PyResult<usize> {
    let s = a.shape();
    if s[1] != m {
        return Err(value_error(format!(
            "{what}: expected an (n, {m}) array of coordinates, got shape ({}, {})",
            s[0], s[1]
        )));
    }
    Ok(s[0])
}

/// An `(n, 3)` float64 array as points, read in place when C-contiguous.
pub(crate) fn points3<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    what: &str,
) -> PyResult<Cow<'a, [DVec3]>> {
    let n = check_columns(a, 3, what)?;
    if let Ok(flat) = a.as_slice() {
        // SAFETY: `flat` holds 3 n contiguous, aligned f64s; `DVec3` is three f64s, repr(C)
        // (checked above), so the cast reads the same memory, borrowed for as long as `a`.
        let pts = unsafe { std::slice::from_raw_parts(flat.as_ptr().cast::<DVec3>(), n) };
        return Ok(Cow::Borrowed(pts));
    }
    let v = a.as_array();
    Ok(Cow::Owned(
        v.rows()
            .into_iter()
            .map(|r| DVec3::new(r[0], r[1], r[2]))
            .collect(),
    ))
}

/// An `(n, 2)` float64 array as points, read in place when C-contiguous.
pub(crate) fn points2<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    what: &str,
) -> PyResult<Cow<'a, [DVec2]>> {
    let n = check_columns(a, 2, what)?;
    if let Ok(flat) = a.as_slice() {
        // SAFETY: as in `points3`, with `DVec2` two f64s, repr(C).
        let pts = unsafe { std::slice::from_raw_parts(flat.as_ptr().cast::<DVec2>(), n) };
        return Ok(Cow::Borrowed(pts));
    }
    let v = a.as_array();
    Ok(Cow::Owned(
        v.rows()
            .into_iter()
            .map(|r| DVec2::new(r[0], r[1]))
            .collect(),
    ))
}

/// Flat sites (`m` coordinates each) of an `(n, m)` array, read in place when C-contiguous.
pub(crate) fn flat_sites<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    m: usize,
    what: &str,
) -> PyResult<Cow<'a, [f64]>> {
    check_columns(a, m, what)?;
    Ok(match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    })
}

/// Flat coordinates, three a point, as points (no copy; a trailing partial point is ignored).
pub(crate) fn as_points3(flat: &[f64]) -> &[DVec3] {
    // SAFETY: `DVec3` is three f64s, repr(C), with the alignment of f64 (checked above); the
    // slice covers `len / 3` whole points of `flat`, borrowed for as long as `flat`.
    unsafe { std::slice::from_raw_parts(flat.as_ptr().cast::<DVec3>(), flat.len() / 3) }
}

/// A mesh as numpy arrays: vertices `(n, 3)` float64, triangles `(k, 3)` int64.
pub(crate) type MeshArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>);

/// `vertices` and `triangles` (indices into them) as numpy arrays.
pub(crate) fn mesh_arrays<'py>(
    py: Python<'py>,
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
) -> MeshArrays<'py> {
    let v: Vec<f64> = vertices.iter().flat_map(DVec3::to_array).collect();
    let t: Vec<i64> = triangles.iter().flat_map(|t| t.map(i64::from)).collect();
    (array2(py, v, 3), array2(py, t, 3))
}

/// `rows x cols` values as a new numpy array.
pub(crate) fn array2<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
    cols: usize,
) -> Bound<'py, PyArray2<T>> {
    let rows = values.len().checked_div(cols).unwrap_or(0);
    Array2::from_shape_vec((rows, cols), values)
        .expect("rows * cols values")
        .into_pyarray(py)
}

/// A Delaunay build error on array input, named as the array's element.
fn build_error(e: &BuildError) -> String {
    match e {
        BuildError::InvalidCoordinate { index, axis, error } => {
            let axis = ["x", "y", "z"].get(*axis).copied().unwrap_or("a");
            format!("points[{index}]: {axis} {error}")
        }
        BuildError::AllCoplanar => {
            "points: all points are coplanar: a 3D triangulation needs points that span a volume"
                .into()
        }
        BuildError::AllCollinear => {
            "points: all points are collinear: a 3D triangulation needs points that span a volume"
                .into()
        }
        e => format!("points: {e}"),
    }
}

/// The Delaunay tetrahedra of `points` (an `(n, 3)` float64 array) as an `(k, 4)` int32 array of
/// point indices. Degenerate input (co-spherical lattices, coplanar
/// points) is decided exactly, with a symbolic perturbation: the tetrahedra always tile the
/// convex hull. Repeated points are triangulated once (the first occurrence); the others
/// appear in no tetrahedron.
///
/// Raises `ValueError` for a non-finite or too large coordinate (naming `points[i]`) and for
/// points that do not span a volume.
#[pyfunction]
#[pyo3(signature = (points, seed = 0))]
pub(crate) fn delaunay<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    seed: u64,
) -> PyResult<Bound<'py, PyArray2<i32>>> {
    let pts = points3(&points, "points")?;
    if pts.len() > i32::MAX as usize {
        return Err(value_error("points: more than 2^31 - 1 points"));
    }
    let opts = BuildOptions { threads: 0, seed };
    let tets = py.detach(|| {
        Triangulation::from_slice(&pts, &opts).map(|t| {
            t.finite_tets()
                .flat_map(|t| t.map(|v| v as i32))
                .collect::<Vec<i32>>()
        })
    });
    let tets = tets.map_err(|e| value_error(build_error(&e)))?;
    Ok(array2(py, tets, 4))
}
