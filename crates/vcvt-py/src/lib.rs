//! `vcvt._vcvt`: the native half of the Python package `vcvt` (the Python half,
//! `python/vcvt/__init__.py`, turns trimesh objects, paths and spec strings into a [`Shape`]
//! and documents the API; `python/vcvt/__init__.pyi` types it).
//!
//! Over the library crates, never the CLI: `delaunay3` for [`delaunay`], the clippers of
//! `voronoi-clip` and `implicit-clip` for [`clip`], `cvt-opt` and `hier-cvt` for [`cvt`],
//! `regularity` for [`regularity`], `mesh-io` for [`read_mesh`] and the VTU writer.
//!
//! Conventions: float64 C-contiguous arrays are read in place (no copy; anything else is
//! converted once); every computation runs with the GIL released (`Python::detach`), so two
//! threads compute two tessellations at once; bad input raises `ValueError` with the library's
//! typed error as its message (the same text the `vcvt` command line prints), a failed write
//! `OSError`, anything else `RuntimeError`.

mod arrays;
mod cvt;
mod shape;
mod tess;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pub use shape::Shape;
pub use tess::Tessellation;

/// Bad input: a `ValueError` with `msg`.
pub(crate) fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A failure that is not the input's: a `RuntimeError` with `msg`.
pub(crate) fn runtime_error(msg: impl Into<String>) -> PyErr {
    PyRuntimeError::new_err(msg.into())
}

/// Runs `f` on a pool of `threads` threads (0: rayon's global pool, every core): two Python
/// threads that ask for one thread each compute at once instead of queueing on one pool.
pub(crate) fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> Result<T, String> {
    if threads == 0 {
        return Ok(f());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("threads {threads}: {e}"))?;
    Ok(pool.install(f))
}

/// The module `vcvt._vcvt`.
#[pymodule]
fn _vcvt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Shape>()?;
    m.add_class::<Tessellation>()?;
    m.add_function(wrap_pyfunction!(arrays::delaunay, m)?)?;
    m.add_function(wrap_pyfunction!(shape::read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(shape::sample, m)?)?;
    m.add_function(wrap_pyfunction!(tess::clip, m)?)?;
    m.add_function(wrap_pyfunction!(tess::regularity, m)?)?;
    m.add_function(wrap_pyfunction!(tess::_time_clip, m)?)?;
    m.add_function(wrap_pyfunction!(cvt::cvt, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
