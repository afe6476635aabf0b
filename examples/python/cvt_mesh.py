"""A 10k-cell CVT of a mesh with `vcvt`, its G histogram, and the cells handed to pyvista / meshio.

    pip install ./crates/vcvt-py trimesh matplotlib meshio pyvista
    python examples/python/cvt_mesh.py [MESH] [N]

MESH defaults to ../shared/models/bunny-3k.obj when present, else fixtures/cube.obj; N to 10000.
Writes cvt-g.png (the histogram), cvt-cells.vtu (the cells, for ParaView / meshio / pyvista)
and, when pyvista can render off screen, cvt-cells.png.
"""

import sys
import time
from pathlib import Path

import numpy as np
import trimesh

import vcvt

ROOT = Path(__file__).resolve().parents[2]


def default_mesh() -> Path:
    shared = ROOT.parent / "shared" / "models" / "bunny-3k.obj"
    return shared if shared.exists() else ROOT / "fixtures" / "cube.obj"


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else default_mesh()
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 10_000
    mesh = trimesh.load(path, force="mesh")
    print(f"{path.name}: {len(mesh.vertices)} vertices, {len(mesh.faces)} triangles, volume {mesh.volume:.6g}")

    def progress(info):
        if info["iteration"] % 20 == 0:
            print(f"  iteration {info['iteration']}: energy {info['energy']:.6e}, Gmean {info['g_mean']:.5f}")

    t0 = time.perf_counter()
    sites, tess, info = vcvt.cvt(mesh, n, seed=1, callback=progress, cells=True)
    print(f"CVT of {n} sites: {info['iterations']} L-BFGS iterations ({info['reason']}) in {time.perf_counter() - t0:.1f} s, {info['empty_cells']} empty cell(s)")
    print(f"cell volumes sum to {tess.volume.sum():.6g} (trimesh: {mesh.volume:.6g})")
    crit = vcvt.regularity(tess.g)
    print({k: round(v, 6) if isinstance(v, float) else v for k, v in crit.items()})

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(tess.g[~tess.boundary], bins=80, alpha=0.8, label="interior cells")
    ax.hist(tess.g[tess.boundary], bins=80, alpha=0.6, label="boundary cells")
    ax.axvline(0.0785433, color="k", lw=1, label="truncated octahedron")
    ax.set_xlabel("G (thesis eq. 3.4)")
    ax.set_ylabel("cells")
    ax.legend()
    fig.tight_layout()
    fig.savefig("cvt-g.png", dpi=120)
    print("wrote cvt-g.png")

    written = tess.write_vtu("cvt-cells.vtu")
    print(f"wrote cvt-cells.vtu ({written} polyhedra)")
    import meshio

    m = meshio.read("cvt-cells.vtu")
    print(f"meshio reads {sum(len(b.data) for b in m.cells)} cells, cell data {sorted(m.cell_data)}")
    try:
        import pyvista as pv

        grid = pv.read("cvt-cells.vtu")
        clipped = grid.clip(normal="x")
        pl = pv.Plotter(off_screen=True)
        pl.add_mesh(clipped, scalars=np.asarray(clipped.cell_data[next(k for k in clipped.cell_data if k.lower().startswith("g"))]), show_edges=True)
        pl.screenshot("cvt-cells.png")
        print("wrote cvt-cells.png")
    except Exception as e:  # no pyvista, or no off-screen rendering here
        print(f"pyvista picture skipped: {e}")


if __name__ == "__main__":
    main()
