"""scikit-image's marching_cubes(method="lewiner") timing (median of 5) on the chapter 5
sphere (R=1) and torus (R=1, r=0.4) SDF grids, n^3 over [-1.5, 1.5]^3: the grid definition
of ../shared/anchors/skimage_mc.py, and the same grids as `examples/mc_bench.rs`.

    python3 crates/marching-cubes/tools/skimage_bench.py [n ...]   (default: 50 100 200)
"""
import statistics
import sys
import time

import numpy as np
import skimage
from skimage.measure import marching_cubes

sizes = [int(a) for a in sys.argv[1:]] or [50, 100, 200]
for shape in ["sphere", "torus"]:
    for n in sizes:
        x = np.linspace(-1.5, 1.5, n)
        h = x[1] - x[0]
        X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
        if shape == "sphere":
            f = np.sqrt(X * X + Y * Y + Z * Z) - 1.0
        else:
            q = np.sqrt(X * X + Y * Y) - 1.0
            f = np.sqrt(q * q + Z * Z) - 0.4
        f = np.ascontiguousarray(f, dtype=np.float64)
        ts = []
        for r in range(5):
            t0 = time.perf_counter()
            v, fc, nrm, val = marching_cubes(f, level=0.0, spacing=(h, h, h), method="lewiner")
            ts.append(time.perf_counter() - t0)
        print(f"RESULT skimage_mc {shape} n={n}^3 median={statistics.median(ts):.4f} "
              f"runs={[round(t, 4) for t in ts]} verts={len(v)} tris={len(fc)} "
              f"(scikit-image {skimage.__version__}, float64 volume)", flush=True)
