"""Benchmark: the sweep engine on 1 vs 2 local workers, and the cost of a chunk.

1. One Monte Carlo sweep (8 variants, perturbation 0.2, seed 0, of the grid
   V = 35 m/s, phi0 0:70:5 deg, gamma0 -25:0:2.5 deg, T = 20 s: 1320 cells in
   8 chunks of 165) run three times in this one run: in-process (counting
   the responses the engine integrates), on a pool of 1 worker process and
   on a pool of 2; prints the wall times, the speed-up 1 -> 2 workers, the
   cost per cell and per response, the responses per cell, and checks that
   the three runs wrote the same parts byte for byte.
2. Chunk overhead: the 165 cells of the nominal aircraft on the same grid
   in 11 chunks of 16 and in one chunk of 165, in-process; prints both times
   and the fixed cost per chunk, (t16 - t165) / (11 - 1).
3. From the measured cost: the estimated wall time of a Monte Carlo of one
   million responses on N workers (ideal scaling), next to a control: the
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

from spiralctl import simulate as sim
from spiralctl.aircraft import default_aircraft
from spiralctl.recovery import grid
from spiralctl.sweep import SweepSpec, run_sweep, variants_monte_carlo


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
    phi, gam = np.radians(grid(0, 70, 5)), np.radians(grid(-25, 0, 2.5))
    spec = SweepSpec(ac, [35.0], phi, gam, variants=variants_monte_carlo(ac, 8, 0.2, 0),
                     criterion={"T": 20.0}, chunk_size=165)
    print(f"machine: {os.cpu_count()} cores; sweep: {len(spec.variants)} Monte Carlo variants "
          f"x {spec.n_grid} cells = {spec.n_cells} cells in {spec.n_chunks} chunks of "
          f"{spec.chunk_size}, T = 20 s")
    count = {"calls": 0, "responses": 0}
    orig = sim.integrate_batch

    def counted(x0, *a, **k):
        count["calls"] += 1
        count["responses"] += np.asarray(x0).shape[1]
        return orig(x0, *a, **k)

    with tempfile.TemporaryDirectory() as d:
        sim.integrate_batch = counted
        try:
            t0 = time.perf_counter()
            run_sweep(spec, Path(d) / "inproc")
            t_in = time.perf_counter() - t0
        finally:
            sim.integrate_batch = orig
        times = {}
        for w in (1, 2):
            t0 = time.perf_counter()
            run_sweep(spec, Path(d) / f"w{w}", workers=w)
            times[w] = time.perf_counter() - t0
        same = parts(Path(d) / "inproc") == parts(Path(d) / "w1") == parts(Path(d) / "w2")
        from spiralctl.sweep import load

        res = load(Path(d) / "inproc")
    n = spec.n_cells
    trimmable = int(np.sum(res.classification != "trim_infeasible"))
    R = count["responses"] / n
    print(f"in-process: {t_in:.2f} s; 1 worker: {times[1]:.2f} s; 2 workers: {times[2]:.2f} s")
    print(f"speed-up 1 -> 2 workers: {times[1] / times[2]:.2f}x "
          f"(parallel efficiency {times[1] / times[2] / 2 * 100:.0f} %)")
    print(f"parts identical in-process / 1 worker / 2 workers: {same}")
    print(f"responses integrated: {count['responses']} in {count['calls']} batch calls = "
          f"{R:.2f} per cell ({count['responses'] / trimmable:.2f} per cell with a trim; "
          f"{n - trimmable} of {n} cells have none)")
    print("  classes: " + ", ".join(f"{k} {v}" for k, v in res.counts().items()))
    c_cell = times[1] / n
    print(f"cost on one worker: {c_cell * 1e3:.2f} ms per cell, "
          f"{times[1] / count['responses'] * 1e3:.3f} ms per response")

    # the nominal aircraft on the same grid
    spec16 = SweepSpec(ac, [35.0], phi, gam, criterion={"T": 20.0}, chunk_size=16)
    nc = spec16.n_cells
    spec_big = SweepSpec(ac, [35.0], phi, gam, criterion={"T": 20.0}, chunk_size=nc)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        run_sweep(spec16, Path(d) / "c16")
        t16 = time.perf_counter() - t0
        t0 = time.perf_counter()
        run_sweep(spec_big, Path(d) / "cbig")
        tbig = time.perf_counter() - t0
    k16 = spec16.n_chunks
    fixed = (t16 - tbig) / (k16 - 1)
    print(f"chunk overhead: {nc} cells in {k16} chunks of 16: {t16:.2f} s; in 1 chunk of {nc}: "
          f"{tbig:.2f} s; ratio {t16 / tbig:.1f}x; fixed cost per chunk "
          f"{fixed:.2f} s (= {fixed / (tbig / nc) :.0f} cells' worth at {nc} cells a chunk)")

    cells_1m = 1e6 / R
    print(f"1 million responses = {cells_1m:.0f} cells at {R:.2f} responses per cell; at "
          f"{c_cell * 1e3:.2f} ms per cell on one worker, with chunks independent (one core "
          f"per worker, scaling ideal; this run measured {times[1] / times[2]:.2f}x on 2 workers "
          f"against {ctl:.2f}x for the CPU-bound control):")
    for N in (1, 2, 8, 32, 128):
        print(f"  N = {N:>3} workers: {cells_1m * c_cell / N / 60:8.1f} min")


if __name__ == "__main__":
    main()
