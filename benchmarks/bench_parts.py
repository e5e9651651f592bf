"""Benchmark: where the lane search's time goes, part by part, against the arithmetic bound.

The search of the 3621-cell map (paper Fig. 6 at V = 35 m/s, Eq. 21, as
``bench_map.py`` runs it) on one thread, twice:

1. the kernel as installed: its time per right-hand-side call, and the
   ratio to the arithmetic bound of one core (the flops of one call, as
   ``bench_map.py`` counts them, at the machine's measured peak divided by
   its cores); and its time on every core, for the threads' cost;
2. a profile build of the same code (``spiralctl.maps._kernel_jit`` compiled
   anew, in a process of its own with ``SPIRALCTL_KERNEL_PROFILE=1``, with
   the processor's cycle counter read at the end of each part of the lane
   search, ``PARTS``; never cached): each part's share, and its time per
   call (the shares of the profile build's time; reading the counter costs
   a few per cent, so the parts add up to a little more than 1).

Run: ``python benchmarks/bench_parts.py`` (the profile build compiles for
about a minute).
"""

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_map import bound_flops, machine_peak, map_search  # noqa: E402

from spiralctl.aircraft.aircraft_file import default_aircraft  # noqa: E402
from spiralctl.maps import kernel  # noqa: E402
from spiralctl.maps.recovery import grid  # noqa: E402



def same_search(a, b):
    """Two searches' rows (bench_map.map_search) compared: the same classes,
    stall-limit steps, faults, calls and reported steps on every cell; the
    largest difference of the other numbers (relative, absolute below 1)."""
    same = all(np.array_equal(a[:, c], b[:, c], equal_nan=True) for c in (0, 1, 2, 3, 4, 5, 13))
    return same, float(np.nanmax(np.abs(a - b) / np.maximum(np.abs(b), 1)))

def _cells():
    phi, gam = np.radians(grid(0, 70, 1)), np.radians(grid(-25, 0, 0.5))
    return [x.ravel() for x in np.meshgrid([35.0], phi, gam, indexing="ij")]


def main():
    ac = default_aircraft()
    Vg, Pg, Gg = _cells()
    map_search(ac, Vg[:8], Pg[:8], Gg[:8])  # (compile, or load the kernel)
    times, every = [], []
    for _ in range(5):  # one thread and every core, alternately
        kernel.set_threads(1)
        res, ok, t = map_search(ac, Vg, Pg, Gg)
        times.append(t)
        kernel.set_threads(kernel.cores())
        every.append(map_search(ac, Vg, Pg, Gg)[2])
    kernel.set_threads(1)
    calls = float(res[:, 4].sum())
    t_call = min(times) / calls
    fl, ops, what = bound_flops()
    peak = machine_peak() / kernel.cores()
    bound = fl / peak
    print(f"lane search of the {Vg.size}-cell map ({ok.size} trimmable cells), one thread, "
          f"{calls / 1e6:.2f} M right-hand-side "
          f"calls; fastest of {len(times)} runs {min(times):.3f} s = {t_call * 1e9:.1f} ns per "
          f"call")
    print(f"arithmetic bound of one core: one call {what}, at {peak / 1e9:.1f} GFlop/s "
          f"(the measured peak over {kernel.cores()} cores) = {bound * 1e9:.1f} ns per call; "
          f"the search {t_call / bound:.1f}x the bound" + (
              f" ({t_call * peak / ops:.1f}x counting a sine or cosine as one operation)"
              if ops != fl else ""))
    print(f"on {kernel.cores()} threads: fastest {min(every):.3f} s, "
          f"{min(times) / min(every):.2f}x faster than one")

    with tempfile.TemporaryDirectory() as d:
        np.save(os.path.join(d, "plain.npy"), res)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, os.path.abspath(__file__), "--profile", d,
                            repr(calls), repr(min(times)), repr(bound)],
                           env=dict(os.environ, SPIRALCTL_KERNEL_PROFILE="1"))
    print(f"(the profile build's process: {time.perf_counter() - t0:.0f} s, its compilation "
          f"included)")
    sys.exit(r.returncode)


def profile(d, calls, t_plain, bound):
    """The profile build's part (a process of its own, SPIRALCTL_KERNEL_PROFILE=1)."""
    ac = default_aircraft()
    Vg, Pg, Gg = _cells()
    kernel.set_threads(1)
    kj = kernel._load()
    assert kj._PARTS, "run with SPIRALCTL_KERNEL_PROFILE=1"
    counts = np.zeros(kj._N_PARTS)

    def run(name, *args):  # kernel._run, the lane search's by the profile build
        if not name.startswith("_classify_lanes"):
            return plain(name, *args)
        *rest, F, LW = args  # (its F longer by the counts)
        F2 = np.zeros(F.size + kj._N_PARTS)
        kj.entry(name)(*rest, F2, LW)
        counts[:] += F2[F.size:]

    plain = kernel._run
    kernel._run = run
    t0 = time.perf_counter()
    map_search(ac, Vg[:8], Pg[:8], Gg[:8])  # (compile)
    print(f"profile build compiled in {time.perf_counter() - t0:.0f} s")
    try:
        best = math.inf
        for _ in range(3):
            counts[:] = 0.0
            res2, _ok, t = map_search(ac, Vg, Pg, Gg)
            if t < best:
                best, shares = t, counts / counts.sum()
    finally:
        kernel._run = plain
    same, diff = same_search(res2, np.load(os.path.join(d, "plain.npy")))
    print(f"profile build: fastest of 3 runs {best:.3f} s = {best / calls * 1e9:.1f} ns per call "
          f"({best / t_plain:.2f}x the kernel's: the counter's cost); the same classes, "
          f"steps and calls as the kernel's on every cell: {'yes' if same else 'NO'}, other "
          f"numbers within {diff:.1g}")
    print(f"  {'part':32s} {'share':>7s} {'ns per call':>12s} {'x the bound':>12s}")
    for name, f in zip(kj.PARTS, shares):
        tp = f * best / calls
        print(f"  {name:32s} {100 * f:6.1f} % {tp * 1e9:12.1f} {tp / bound:12.2f}")
    print(f"within 4x of the bound: {4 * bound * 1e9:.1f} ns per call")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--profile"]:
        profile(sys.argv[2], *(float(x) for x in sys.argv[3:6]))
    else:
        main()
