"""Benchmark: the sweep engine on 1 vs 2 local workers, and the cost of a chunk.

1. One Monte Carlo sweep (8 variants, perturbation 0.2, seed 0, of the grid
   V = 35 m/s, phi0 0:70:2.5 deg, gamma0 -25:0:1.25 deg, T = 20 s: 4872 cells
   in 8 chunks of 609) run four times in this one run: in-process on one kernel
   thread (counting the right-hand-side calls of the compiled kernel's
   search) and on every core, on a pool of 1 worker process and on a pool
   of 2; prints the wall times, the speed-up 1 -> 2 workers, the cost per
   cell on one core and per right-hand-side call, and checks that the four
   runs wrote the same parts byte for byte.
2. Chunk overhead: the 609 cells of the nominal aircraft on the same grid
   in chunks of 16 and in one chunk, in-process on one kernel thread; prints
   both times and the fixed cost per chunk, (t16 - t1) / (chunks of 16 - 1).
3. From the measured cost: the estimated wall time of a Monte Carlo of one
   million cells on N workers (ideal scaling), next to a control: the
   speed-up that 1 vs 2 processes give a pure-Python CPU-bound task on the
   machine at that moment (other jobs may share it; the load average is
   printed).

Run: ``python benchmarks/bench_sweep.py``
"""

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.maps import kernel
from spiralctl.maps.recovery import classify_cells, grid
from spiralctl.sweep.executors import run_sweep
from spiralctl.sweep.variants import SweepSpec, variants_monte_carlo


def parts(out):
    return {p.name: p.read_bytes() for p in sorted((Path(out) / "parts").glob("part-*.csv"))}


def _burn(_):
    s = 0
    for i in range(6_000_000):
        s += i
    return s


def control():
    """Parallelism the machine gives now: 4 CPU-bound tasks on 1 vs 2 processes."""
    from concurrent.futures import ProcessPoolExecutor

    out = {}
    for w in (1, 2):
        with ProcessPoolExecutor(w) as pool:
            list(pool.map(_burn, range(w)))  # start the workers
            t0 = time.perf_counter()
            list(pool.map(_burn, range(4)))
            out[w] = time.perf_counter() - t0
    return out[1] / out[2]


def main():
    ac = default_aircraft()
    load = os.getloadavg()[0]
    ctl = control()
    print(f"control (pure-Python CPU-bound tasks, 1 vs 2 processes): speed-up {ctl:.2f}x; "
          f"load average before the run {load:.2f} (other jobs share the machine when > 0.5)")
    phi, gam = np.radians(grid(0, 70, 2.5)), np.radians(grid(-25, 0, 1.25))
    spec = SweepSpec(ac, [35.0], phi, gam, variants=variants_monte_carlo(ac, 8, 0.2, 0),
                     criterion={"T": 20.0}, chunk_size=phi.size * gam.size)
    classify_cells(ac, [35.0], phi[16:17], gam[8:9])  # load the kernel before timing
    print(f"machine: {os.cpu_count()} cores; sweep: {len(spec.variants)} Monte Carlo variants "
          f"x {spec.n_grid} cells = {spec.n_cells} cells in {spec.n_chunks} chunks of "
          f"{spec.chunk_size}, T = 20 s")
    count = {"cells": 0, "rhs": 0.0}
    orig = kernel.classify_chunk

    def counted(*a, **k):
        out = orig(*a, **k)
        count["cells"] += out.shape[0]
        count["rhs"] += float(out[:, 4].sum())  # the right-hand-side calls of each cell
        return out

    with tempfile.TemporaryDirectory() as d:
        kernel.classify_chunk = counted
        threads = kernel.cores()  # the default: every core
        kernel.set_threads(1)  # the cost on one core: one kernel thread
        try:
            t0 = time.perf_counter()
            run_sweep(spec, Path(d) / "inproc")
            t_one = time.perf_counter() - t0
        finally:
            kernel.classify_chunk = orig
            kernel.set_threads(threads)
        t0 = time.perf_counter()
        run_sweep(spec, Path(d) / "inproc2")
        t_in = time.perf_counter() - t0
        times = {}
        for w in (1, 2):
            t0 = time.perf_counter()
            run_sweep(spec, Path(d) / f"w{w}", workers=w)
            times[w] = time.perf_counter() - t0
        same = (parts(Path(d) / "inproc") == parts(Path(d) / "inproc2") == parts(Path(d) / "w1")
                == parts(Path(d) / "w2"))
        from spiralctl.sweep.store import load

        res = load(Path(d) / "inproc")
    n = spec.n_cells
    trimmable = int(np.sum(res.classification != "trim_infeasible"))
    if not count["cells"]:
        raise SystemExit("the sweep did not run in the compiled kernel (is numba installed?)")
    print(f"in-process: {t_one:.2f} s on one kernel thread, {t_in:.2f} s on {threads}; pool of "
          f"1 worker process: {times[1]:.2f} s; of 2: {times[2]:.2f} s (a pool's start-up is its "
          f"workers' imports and kernel loading)")
    print(f"speed-up 1 -> 2 workers: {times[1] / times[2]:.2f}x "
          f"(parallel efficiency {times[1] / times[2] / 2 * 100:.0f} %)")
    print(f"parts identical in-process (1 and {threads} threads) / 1 worker / 2 workers: {same}")
    print(f"right-hand-side calls: {count['rhs'] / 1e6:.2f} M for the {count['cells']} cells "
          f"with a trim ({trimmable} of {n}) = {count['rhs'] / n:.0f} per cell")
    print("  classes: " + ", ".join(f"{k} {v}" for k, v in res.counts().items()))
    c_cell = t_one / n
    print(f"cost on one core: {c_cell * 1e3:.2f} ms per cell, "
          f"{t_one / count['rhs'] * 1e9:.0f} ns per right-hand-side call (all included)")

    # the nominal aircraft on the same grid
    spec16 = SweepSpec(ac, [35.0], phi, gam, criterion={"T": 20.0}, chunk_size=16)
    nc = spec16.n_cells
    spec_big = SweepSpec(ac, [35.0], phi, gam, criterion={"T": 20.0}, chunk_size=nc)
    kernel.set_threads(1)  # both on one thread: a chunk of 16 cells is one thread's block
    try:
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            run_sweep(spec16, Path(d) / "c16")
            t16 = time.perf_counter() - t0
            t0 = time.perf_counter()
            run_sweep(spec_big, Path(d) / "cbig")
            tbig = time.perf_counter() - t0
    finally:
        kernel.set_threads(threads)
    k16 = spec16.n_chunks
    fixed = (t16 - tbig) / (k16 - 1)
    print(f"chunk overhead: {nc} cells in {k16} chunks of 16: {t16:.2f} s; in 1 chunk of {nc}: "
          f"{tbig:.2f} s; ratio {t16 / tbig:.1f}x; fixed cost per chunk "
          f"{fixed * 1e3:.1f} ms (= {fixed / (tbig / nc) :.0f} cells' worth at {nc} cells a chunk)")

    print(f"1 million cells at {c_cell * 1e3:.2f} ms per cell on one core, with chunks "
          f"independent (one core per worker, scaling ideal; this run measured "
          f"{times[1] / times[2]:.2f}x on 2 workers against {ctl:.2f}x for the CPU-bound "
          f"control):")
    for N in (1, 2, 8, 32, 128):
        print(f"  N = {N:>3} workers: {1e6 * c_cell / N / 60:8.1f} min")


if __name__ == "__main__":
    main()
