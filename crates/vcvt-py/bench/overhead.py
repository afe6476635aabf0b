"""The binding's overhead: `vcvt.clip` called from Python against the same clip timed inside
Rust (`vcvt._vcvt._time_clip`: the library's clip with no array conversion), alternated in one
process, medians of `--runs`. Target (issue 22): within 5 % at 100k sites.

    python crates/vcvt-py/bench/overhead.py [--mesh PATH] [--sites N] [--runs R] [--out FILE.md]

The mesh defaults to ../shared/models/armadillo-173k-loop.obj (thesis Table 6.1's Armadillo)
when present, else fixtures/cube.obj. The mesh is validated once (`vcvt.Shape`); both sides
clip the same validated mesh and sites.
"""

import argparse
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import vcvt
from vcvt import _vcvt

ROOT = Path(__file__).resolve().parents[3]


def default_mesh() -> Path:
    armadillo = ROOT.parent / "shared" / "models" / "armadillo-173k-loop.obj"
    return armadillo if armadillo.exists() else ROOT / "fixtures" / "cube.obj"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", type=Path, default=default_mesh())
    ap.add_argument("--sites", type=int, default=100_000)
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    shape = vcvt.Shape.load(a.mesh)
    sites = vcvt.sample(shape, a.sites, seed=1)
    vcvt.clip(shape, sites=sites)  # warm up (page cache, allocator)
    py, rs = [], []
    for _ in range(a.runs):
        t0 = time.perf_counter()
        tess = vcvt.clip(shape, sites=sites)
        _ = (tess.volume, tess.centroid, tess.g, tess.boundary)  # the arrays a caller reads
        py.append(time.perf_counter() - t0)
        rs.append(_vcvt._time_clip(shape, sites, False, 1)[0])
    mp, mr = statistics.median(py), statistics.median(rs)
    ratio = mp / mr
    verdict = "held" if ratio <= 1.05 else "not held"
    lines = [
        "# The Python package's overhead",
        "",
        f"`python crates/vcvt-py/bench/overhead.py --sites {a.sites} --runs {a.runs}` on "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"vcvt {vcvt.__version__}: {a.mesh.name} ({shape.volume:.6g} volume), {a.sites} sites, "
        f"medians of {a.runs} alternated runs.",
        "",
        "| call | median s | all runs (s) |",
        "|---|---|---|",
        f"| `vcvt.clip(shape, sites=...)` from Python, with the volume, centroid, G and boundary arrays | {mp:.4f} | {', '.join(f'{t:.4f}' for t in py)} |",
        f"| the same clip timed inside Rust (`_vcvt._time_clip`) | {mr:.4f} | {', '.join(f'{t:.4f}' for t in rs)} |",
        "",
        f"Python / Rust: **{ratio:.3f}** (target at most 1.05: {verdict}).",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if a.out:
        a.out.write_text(text)


if __name__ == "__main__":
    main()
