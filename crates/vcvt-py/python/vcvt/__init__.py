"""Volumetric centroidal Voronoi tessellations (CVT), after Li Wang's thesis (2016).

Exact clipped Voronoi cells of closed triangle meshes, simple polygons and implicit shapes;
CVTs by Lloyd, L-BFGS or the thesis's hierarchical subdivision; the thesis's regularity
criteria (G of eq. 3.4, Gmax / Gmean / Gmedian / Grmse). numpy arrays in and out:

>>> import numpy as np, vcvt
>>> sites, tess, info = vcvt.cvt("sphere(1)", 200, seed=1)
>>> tess.volume.sum()                     # the cells tile the ball (CVT1 hull, thesis 5.2)
>>> vcvt.regularity(tess.g)["g_mean"]     # 0.0785 is the truncated octahedron's G

A shape is any of: a ``(vertices, triangles)`` pair of arrays, an object with ``vertices``
and ``faces`` (a ``trimesh.Trimesh``), an ``(n, 2)`` polygon array, an implicit spec string
(``"torus(1,0.4)"``, the language of ``vcvt --implicit``), a path to a mesh (OBJ, OFF, PLY,
glTF) or polygon file, or a :class:`Shape`.

Every computation releases the GIL. Bad input raises ``ValueError`` with the message the
``vcvt`` command line prints (naming the file and line, or the array element).
"""

from __future__ import annotations

import os
from typing import Any, Callable, Optional, Tuple

import numpy as np

from . import _vcvt
from ._vcvt import Shape, Tessellation, __version__

__all__ = [
    "Shape",
    "Tessellation",
    "as_shape",
    "clip",
    "cvt",
    "delaunay",
    "read_mesh",
    "regularity",
    "sample",
    "__version__",
]


def _f64(a: Any, name: str) -> np.ndarray:
    """`a` as a C-contiguous float64 array (no copy when it already is one)."""
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected a 2D array, got {arr.ndim} dimension(s)")
    return arr


def _indices(a: Any, name: str) -> np.ndarray:
    """`a` as a C-contiguous int64 array of indices (integers only: no silent rounding)."""
    arr = np.asarray(a)
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name}: expected integer vertex indices, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.int64)
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected a 2D array, got {arr.ndim} dimension(s)")
    return arr


def as_shape(shape: Any) -> Shape:
    """The :class:`Shape` of any accepted form (see the module documentation)."""
    if isinstance(shape, Shape):
        return shape
    if isinstance(shape, os.PathLike):
        return Shape.load(os.fspath(shape))
    if isinstance(shape, str):
        if os.path.exists(shape):
            return Shape.load(shape)
        return Shape.implicit(shape)
    if hasattr(shape, "vertices") and hasattr(shape, "faces"):
        return Shape.mesh(_f64(shape.vertices, "vertices"), _indices(shape.faces, "faces"))
    if isinstance(shape, tuple) and len(shape) == 2:
        return Shape.mesh(_f64(shape[0], "vertices"), _indices(shape[1], "triangles"))
    arr = np.asarray(shape)
    if arr.ndim == 2 and arr.shape[1] == 2:
        return Shape.polygon(_f64(arr, "polygon"))
    raise ValueError(
        "shape: expected (vertices, triangles), a trimesh.Trimesh, an (n, 2) polygon, "
        f"an implicit spec, a path or a vcvt.Shape, got {type(shape).__name__}"
    )


def delaunay(points: Any, seed: int = 0) -> np.ndarray:
    """The Delaunay tetrahedra of ``points`` (``(n, 3)``) as a ``(k, 4)`` int32 array.

    Exact predicates with a symbolic perturbation: degenerate input (co-spherical lattices,
    coplanar points) gets a valid triangulation of the convex hull. ``seed`` only changes the
    insertion order, never the result.
    """
    return _vcvt.delaunay(_f64(points, "points"), seed)


def read_mesh(path: "str | os.PathLike[str]") -> Tuple[np.ndarray, np.ndarray]:
    """``(vertices, triangles)`` of a closed mesh file, validated and oriented outward."""
    return _vcvt.read_mesh(os.fspath(path))


def clip(
    vertices: Any, triangles: Any = None, sites: Any = None, cells: bool = False, threads: int = 0
) -> Tessellation:
    """The Voronoi cells of ``sites`` clipped to a shape.

    ``clip(vertices, triangles, sites)`` clips to the closed mesh ``(vertices, triangles)``;
    ``clip(shape, sites=sites)`` to any shape. ``cells=True`` keeps each cell's closed
    boundary (:meth:`Tessellation.cell`, :meth:`Tessellation.write_vtu`). ``threads``: a pool
    of its own with that many threads (0: every core).
    """
    if sites is None:
        raise ValueError("sites: required")
    shape = as_shape(vertices if triangles is None else (vertices, triangles))
    return _vcvt.clip(shape, _f64(sites, "sites"), cells, int(threads))


def cvt(
    shape: Any,
    n: int,
    init: str = "random",
    method: str = "lbfgs",
    hierarchical: bool = False,
    iters: int = 1000,
    tol: float = 1e-7,
    seed: int = 0,
    callback: Optional[Callable[[dict], Optional[bool]]] = None,
    cells: bool = False,
    threads: int = 0,
) -> Tuple[np.ndarray, Tessellation, dict]:
    """A CVT of ``n`` sites in ``shape``: ``(sites, tessellation, info)``.

    ``init``: ``"random"``, ``"hammersley"`` or ``"lattice"``; ``method``: ``"lbfgs"`` or
    ``"lloyd"``; ``hierarchical``: the thesis's hierarchical CVT (chapter 4). Stops when the
    dimensionless gradient is below ``tol`` (0: never) or after ``iters`` iterations.
    ``callback(info)`` is called after every iteration with ``iteration``, ``evaluations``,
    ``energy``, ``g_mean``, ``grad_scaled``, ``rel_error``, ``seconds`` and ``level``; returning
    ``False`` stops the run (``info["reason"] == "callback"``). ``cells=True`` keeps the cells'
    closed boundaries; ``threads``: the run's own pool of that many threads (0: every core), so
    that CVTs in several Python threads compute at once. ``info`` holds ``iterations``,
    ``evaluations``, ``energy``, ``g_mean``, ``rel_error``, ``reason``, ``levels``, ``seconds``
    and ``empty_cells``: sites whose cell the optimiser emptied (moved outside the shape, their
    energy term 0; ``regularity`` skips them).
    """
    return _vcvt.cvt(
        as_shape(shape), int(n), init, method, hierarchical, int(iters), float(tol), int(seed),
        callback, cells, int(threads),
    )


def regularity(g: Any, dim: int = 3, boundary: Any = None) -> dict:
    """The regularity criteria (thesis 3.3) of the G values ``g``; interior cells only when
    ``boundary`` (one flag per value) is given."""
    g = np.ascontiguousarray(g, dtype=np.float64).ravel()
    b = None if boundary is None else np.ascontiguousarray(boundary, dtype=bool).ravel()
    return _vcvt.regularity(g, dim, b)


def sample(shape: Any, n: int, seed: int = 0) -> np.ndarray:
    """``n`` uniform random points inside ``shape`` (``(n, dim)``), reproducible for ``seed``."""
    return _vcvt.sample(as_shape(shape), int(n), int(seed))
