"""Benchmark: an atlas of a million cells through the compiled map kernel.

Classifies V 25:55:1 m/s x phi0 0:70:0.5 deg x gamma0 -25:0:0.1 deg
(31 x 141 x 251 = 1,097,121 cells, Eq. 21, T = 20 s) in chunks, on every
core, and prints the time, the cells per second per core, the classes, and
the same numbers for the trimmable cells alone (cells without a gliding turn
cost a trim only).

Target (2-core machine): 1,000,000 cells in at most 5 minutes.

Run: ``python benchmarks/bench_atlas.py [--chunk 20000] [--limit N]``
(``--limit N``, for a quick look: about N cells, whole gamma0 columns of
(V, phi0) spread evenly over the atlas, so that the sample has its mix of
cells that trim and cells that do not, and its chains of neighbouring cells).
"""

import argparse
import os
import time

import numpy as np

from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.maps.recovery import CLASSES, classify_cells, grid


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chunk", type=int, default=20000)
    ap.add_argument("--limit", type=int, default=None)
    a = ap.parse_args()
    from spiralctl.maps import kernel

    ac = default_aircraft()
    V, phi, gam = grid(25, 55, 1), np.radians(grid(0, 70, 0.5)), np.radians(grid(-25, 0, 0.1))
    Vg, Pg, Gg = (x.ravel() for x in np.meshgrid(V, phi, gam, indexing="ij"))
    total = Vg.size
    if a.limit is not None:
        if a.limit < 1:
            ap.error("--limit must be >= 1")
        cols = V.size * phi.size  # (V, phi0) columns of gam.size cells each
        take = np.unique(np.linspace(0, cols - 1, min(cols, -(-a.limit // gam.size)))
                         .round().astype(int))
        keep = (take[:, None] * gam.size + np.arange(gam.size)).ravel()
        Vg, Pg, Gg = Vg[keep], Pg[keep], Gg[keep]
    n = Vg.size
    cores = kernel.set_threads(kernel.cores())
    print(f"machine: {os.cpu_count()} cores, kernel on {cores} threads "
          f"(numba's cache: {kernel.cache_folder()}); atlas "
          f"{V.size} x {phi.size} x {gam.size} = {total} cells; classifying {n}")
    classify_cells(ac, 35.0, np.radians(40.0), np.radians(-11.5))  # compile or load the cache
    counts = dict.fromkeys(CLASSES, 0)
    t0 = time.perf_counter()
    for s in range(0, n, a.chunk):
        sl = slice(s, min(n, s + a.chunk))
        tab = classify_cells(ac, Vg[sl], Pg[sl], Gg[sl])
        for k, v in tab.counts().items():
            counts[k] += v
        done = sl.stop
        el = time.perf_counter() - t0
        print(f"  {done:>8} cells, {el:7.1f} s, {done / el:8.0f} cells/s", flush=True)
    el = time.perf_counter() - t0
    trimmable = n - counts["trim_infeasible"]
    print("classes: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    print(f"{n} cells in {el:.1f} s: {n / el:.0f} cells/s, {n / el / cores:.0f} cells/s per "
          f"core ({trimmable / el / cores:.0f} trimmable cells/s per core)")
    if n >= 1_000_000:
        print(f"target: 1,000,000 cells in <= 300 s: {'MET' if el * 1e6 / n <= 300 else 'MISSED'}"
              f" ({el * 1e6 / n:.0f} s per million)")


if __name__ == "__main__":
    main()
