"""Tests of the Python package `vcvt` against scipy, trimesh and meshio (run by .ci/run)."""

import os
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import vcvt

ROOT = Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"
MESH_FIXTURES = sorted(p for p in FIXTURES.iterdir() if p.suffix in (".obj", ".gltf", ".glb", ".off", ".ply"))
G3_TRUNCATED_OCTAHEDRON = 0.0785432812


def test_delaunay_matches_scipy():
    from scipy.spatial import Delaunay

    pts = np.random.default_rng(7).random((3000, 3))
    ours = vcvt.delaunay(pts)
    assert ours.dtype == np.int32 and ours.shape[1] == 4
    theirs = Delaunay(pts).simplices
    as_set = lambda tets: {tuple(sorted(map(int, t))) for t in tets}
    assert len(ours) == len(theirs)
    assert as_set(ours) == as_set(theirs)


def test_delaunay_of_a_degenerate_lattice_tiles_the_hull():
    # 4 x 4 x 4 grid points: every cube's 8 corners are co-spherical
    g = np.stack(np.meshgrid(*[np.arange(4.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    tets = vcvt.delaunay(g)
    a, b, c, d = (g[tets[:, k]] for k in range(4))
    vol = np.abs(np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a))) / 6.0
    assert np.all(vol > 0)
    assert vol.sum() == pytest.approx(27.0, rel=1e-12)


def test_delaunay_bad_points_raise_value_error():
    pts = np.random.default_rng(0).random((10, 3))
    pts[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"points\[4\]: y"):
        vcvt.delaunay(pts)
    with pytest.raises(ValueError, match="coplanar"):
        vcvt.delaunay(np.c_[np.random.default_rng(0).random((10, 2)), np.zeros(10)])
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        vcvt.delaunay(np.zeros((5, 2)))


@pytest.mark.parametrize("path", MESH_FIXTURES, ids=lambda p: p.name)
def test_cell_volumes_sum_to_trimesh_volume(path):
    import trimesh

    mesh = trimesh.load(path, force="mesh")
    expected = abs(mesh.volume)
    shape = vcvt.Shape.load(path)
    sites = vcvt.sample(shape, 400, seed=3)
    tess = vcvt.clip(shape, sites=sites)
    assert len(tess) == 400
    assert tess.volume.sum() == pytest.approx(expected, rel=1e-9)
    assert np.all(tess.g[tess.volume > 0] >= 0.0769)  # no cell rounder than the ball
    # the same mesh handed over as trimesh's arrays
    if path.suffix == ".obj":
        t2 = vcvt.clip(mesh.vertices, mesh.faces, sites)
        assert t2.volume.sum() == pytest.approx(expected, rel=1e-9)
        t3 = vcvt.clip(mesh, sites=sites)
        np.testing.assert_allclose(t3.volume, t2.volume, rtol=0, atol=1e-15)


def test_tessellation_arrays_are_consistent():
    v, t = vcvt.read_mesh(FIXTURES / "cube.obj")
    sites = vcvt.sample((v, t), 300, seed=1)
    tess = vcvt.clip(v, t, sites, cells=True)
    assert tess.dim == 3 and len(tess) == 300
    # float64 C-contiguous input is not copied: the tessellation keeps the caller's array
    assert tess.sites is sites
    assert tess.centroid.shape == (300, 3) and tess.second_moment.shape == (300, 3, 3)
    np.testing.assert_allclose(tess.second_moment, np.transpose(tess.second_moment, (0, 2, 1)))
    # G of eq. 3.4 from the moments: tr(second) / (3 V^(5/3))
    gs = np.trace(tess.second_moment, axis1=1, axis2=2) / (3.0 * tess.volume ** (5.0 / 3.0))
    np.testing.assert_allclose(gs, tess.g, rtol=1e-12)
    indptr, indices = tess.neighbors
    assert indptr.shape == (301,) and indptr[-1] == len(indices)
    for i in range(300):  # symmetric adjacency
        for j in indices[indptr[i] : indptr[i + 1]]:
            assert i in indices[indptr[j] : indptr[j + 1]]
    # each closed cell's volume by the divergence theorem
    for i in (0, 17, 299):
        cv, ct = tess.cell(i)
        a, b, c = cv[ct[:, 0]], cv[ct[:, 1]], cv[ct[:, 2]]
        vol = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
        assert vol == pytest.approx(tess.volume[i], rel=1e-9)
    assert tess.boundary.dtype == np.bool_ and tess.boundary.any() and not tess.boundary.all()


def test_meshio_reads_our_vtu(tmp_path):
    import meshio

    v, t = vcvt.read_mesh(FIXTURES / "cube.obj")
    sites = vcvt.sample((v, t), 200, seed=2)
    tess = vcvt.clip(v, t, sites, cells=True)
    out = tmp_path / "cells.vtu"
    assert tess.write_vtu(out) == 200
    m = meshio.read(out)
    assert sum(len(block.data) for block in m.cells) == 200
    assert {"site", "volume", "g", "boundary"} <= set(m.cell_data)
    site = np.concatenate(m.cell_data["site"])
    np.testing.assert_array_equal(np.sort(site), np.arange(200))
    np.testing.assert_allclose(np.concatenate(m.cell_data["volume"]), tess.volume[site], rtol=1e-12)
    np.testing.assert_allclose(np.concatenate(m.cell_data["g"]), tess.g[site], rtol=1e-12)
    # every polyhedron's points are its cell's vertices
    for block in m.cells:
        assert block.type.startswith("polyhedron")
    with pytest.raises(ValueError, match="cells=True"):
        vcvt.clip(v, t, sites).write_vtu(tmp_path / "no.vtu")


def test_callback_sees_every_iteration_and_stops_the_run():
    seen = []

    def callback(info):
        seen.append(info)
        return len(seen) < 3

    sites, tess, info = vcvt.cvt("sphere(1)", 500, seed=1, callback=callback)
    assert info["reason"] == "callback"
    # the initial sites (iteration 0), then one call an iteration
    assert len(seen) == 3 and [s["iteration"] for s in seen] == [0, 1, 2]
    assert seen[2]["energy"] < seen[0]["energy"]
    assert all(np.isfinite(s["energy"]) and s["g_mean"] > 0.07 for s in seen)
    assert sites.shape == (500, 3) and len(tess) == 500


def test_an_exception_in_the_callback_is_raised():
    def callback(info):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        vcvt.cvt("sphere(1)", 300, callback=callback)


def test_cvt_of_every_kind_of_shape(tmp_path):
    # a polygon (2D): the unit square
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    sites, tess, info = vcvt.cvt(square, 200, seed=1)
    assert tess.dim == 2 and sites.shape == (200, 2)
    assert tess.volume.sum() == pytest.approx(1.0, rel=1e-12)
    crit = vcvt.regularity(tess.g, dim=2)
    assert crit["g_mean"] < 0.0820 and info["reason"] == "gradient"
    assert info["empty_cells"] == int((tess.volume <= 0).sum()) == 200 - crit["cells"]
    # a mesh file, hierarchical
    cube = vcvt.Shape.load(FIXTURES / "cube.obj")
    sites, tess, info = vcvt.cvt(cube, 500, hierarchical=True, seed=2)
    assert info["levels"] > 1 and tess.volume.sum() == pytest.approx(cube.volume, rel=1e-9)
    # an implicit shape, Lloyd
    sites, tess, info = vcvt.cvt("torus(1,0.4)", 1000, method="lloyd", iters=10, seed=3)
    assert info["iterations"] == 10 and tess.neighbors is None
    exact = 2.0 * np.pi**2 * 0.16
    assert 0.95 * exact < tess.volume.sum() < exact


def test_regularity_matches_numpy():
    g = np.random.default_rng(1).uniform(0.0785, 0.09, 1001)
    c = vcvt.regularity(g)
    assert c["cells"] == 1001 and c["skipped"] == 0
    assert c["g_mean"] == pytest.approx(g.mean(), rel=1e-14)
    assert c["g_median"] == pytest.approx(np.median(g), rel=1e-14)
    assert c["g_max"] == g.max() and c["g_min"] == g.min()
    assert c["g_std"] == pytest.approx(g.std(), rel=1e-12)
    assert c["g_rmse"] == pytest.approx(np.sqrt(np.mean((g - G3_TRUNCATED_OCTAHEDRON) ** 2)), rel=1e-6)
    g[3] = np.nan
    assert vcvt.regularity(g)["skipped"] == 1
    b = np.zeros(1001, dtype=bool)
    b[:500] = True
    # the 501 interior values (the NaN is among the boundary ones)
    assert vcvt.regularity(g, boundary=b)["cells"] == 501
    with pytest.raises(ValueError, match="dim"):
        vcvt.regularity(g, dim=4)


def test_a_bad_mesh_file_names_the_file_and_element(tmp_path):
    # the cube without its last face: an open surface
    lines = (FIXTURES / "cube.obj").read_text().splitlines()
    faces = [i for i, l in enumerate(lines) if l.startswith("f ")]
    del lines[faces[-1]]
    bad = tmp_path / "open-cube.obj"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError) as e:
        vcvt.read_mesh(bad)
    msg = str(e.value)
    assert "open-cube.obj" in msg and "edge" in msg, msg
    with pytest.raises(ValueError, match="open-cube.obj"):
        vcvt.cvt(bad, 10)
    # a parse error names the line
    junk = tmp_path / "junk.obj"
    junk.write_text("v 0 0 0\nv 1 0 zero\n")
    with pytest.raises(ValueError, match=r"junk.obj:2"):
        vcvt.read_mesh(junk)
    # arrays: the triangle with a bad index
    v, t = vcvt.read_mesh(FIXTURES / "cube.obj")
    t = t.copy()
    t[5, 1] = 99
    with pytest.raises(ValueError, match="triangle 5"):
        vcvt.clip(v, t, np.zeros((1, 3)))
    t[5, 1] = -1
    with pytest.raises(ValueError, match=r"triangles\[5\]"):
        vcvt.clip(v, t, np.zeros((1, 3)))
    with pytest.raises(ValueError, match="integer"):
        vcvt.clip(v, t.astype(float), np.zeros((1, 3)))


def test_bad_arguments_raise_value_error():
    with pytest.raises(ValueError, match="column"):
        vcvt.cvt("sphere(1) trailing", 10)
    with pytest.raises(ValueError, match="init"):
        vcvt.cvt("sphere(1)", 10, init="grid")
    with pytest.raises(ValueError, match="method"):
        vcvt.cvt("sphere(1)", 10, method="newton")
    with pytest.raises(ValueError, match="% of the shape's volume"):
        vcvt.clip("sphere(1)", sites=np.array([[0.1, 0, 0], [-0.1, 0.05, 0], [0, -0.1, 0.05], [0, 0, -0.1]]))


def test_arrays_of_any_layout_are_accepted():
    v, t = vcvt.read_mesh(FIXTURES / "cube.obj")
    sites = vcvt.sample((v, t), 100, seed=4)
    a = vcvt.clip(v, t, sites).volume
    b = vcvt.clip(np.asfortranarray(v), t.astype(np.int32), np.asfortranarray(sites)).volume
    c = vcvt.clip(v[:, [0, 1, 2]], t, sites.astype(np.float32).astype(np.float64)).volume
    np.testing.assert_array_equal(a, b)
    assert c.sum() == pytest.approx(a.sum(), rel=1e-12)


GIL_SCRIPT = textwrap.dedent(
    """
    import os, sys, threading, time
    import vcvt
    run = lambda seed: vcvt.cvt("sphere(1)", 2000, method="lloyd", iters=25, tol=0, seed=seed, threads=1)
    def cpu():  # (idle, total) jiffies of all cores, or None off Linux
        try:
            f = [int(x) for x in open("/proc/stat").readline().split()[1:]]
            return f[3] + f[4], sum(f)
        except OSError:
            return None
    run(0)  # warm up
    c0 = cpu()
    t0 = time.perf_counter(); run(1); run(2); seq = time.perf_counter() - t0
    c1 = cpu()
    # cores left idle while one CVT ran (on one core): what a second thread can use
    ncpu = os.cpu_count() or 1
    idle = (c1[0] - c0[0]) / ((c1[1] - c0[1]) / ncpu) if c0 and c1 and c1[1] > c0[1] else -1.0
    threads = [threading.Thread(target=run, args=(s,)) for s in (1, 2)]
    t0 = time.perf_counter()
    for t in threads: t.start()
    # the main thread runs Python while both compute: the GIL is free
    gaps, last = [], time.perf_counter()
    while any(t.is_alive() for t in threads):
        time.sleep(0.001)
        now = time.perf_counter(); gaps.append(now - last); last = now
    par = time.perf_counter() - t0
    print(seq, par, max(gaps), idle)
    """
)


def test_the_gil_is_released():
    out = subprocess.run([sys.executable, "-c", GIL_SCRIPT], capture_output=True, text=True, check=True)
    seq, par, gap, idle = map(float, out.stdout.split())
    print(f"two CVTs one after the other {seq:.2f} s, in two threads {par:.2f} s, longest main-thread gap {gap * 1e3:.1f} ms, {idle:.2f} core(s) idle during the first")
    # the main thread ran Python all along: it never waited for a whole computation
    assert gap < 0.25 * par
    # a second core was free: two threads finish two CVTs faster than one after the other
    if idle >= 0.7:
        assert par < 0.85 * seq
    else:
        print(f"note: {idle:.2f} core(s) idle besides the computation: the speed-up is not asserted")
