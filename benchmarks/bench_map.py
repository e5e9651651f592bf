"""Benchmark: the 3621-cell map of paper Fig. 6, compiled kernel against the references.

In one run, on this machine:

1. the compiled kernel (:mod:`spiralctl.maps.kernel`, numba, every core): the
   first call's compile-or-cache-load time, then the whole map in-process
   (trims included) and through the command line (``spiralctl map``, a fresh
   process: start-up, trims, kernel, CSV); the search alone, four cells in
   lockstep (the median of a few runs);
2. the tests' numpy batch search (``tests/reference_batch.py``) on the same
   map, and the cell-for-cell agreement of the two;
3. the per-case ``solve_ivp`` reference (:func:`spiralctl.maps.recovery.recovery_at`,
   DOP853, rtol 1e-8) on a sample, its time per cell and the ratio;
4. the agreement of the classes with a tight reference (the same per-case
   search at rtol 1e-10) on a sample that includes a cell on each side of
   every kind of class boundary of the map (each ordered pair of neighbouring
   classes);
5. the right-hand-side calls per cell, the flops of one call (its arithmetic
   counted on the generated expressions; each of its sines and cosines as
   the flops the kernel's vector sine and cosine do per lane, counted in
   their machine code: a sine is not one operation), and the ratio of the
   measured time to the arithmetic bound (flops x calls / the machine's
   measured peak: a float64 matrix product on every core); and the same
   ratio with a sine or cosine counted as one operation.

Targets (2-core machine): CLI map <= 1.0 s wall (the median of a few runs); >= 1000x faster per cell
than the per-case reference; within 4x of the arithmetic bound; >= 99.5 %
agreement with the rtol 1e-10 reference.

Run: ``python benchmarks/bench_map.py [--sample 40] [--tight 30] [--seed 0]
[--cli-runs 7] [--search-runs 7]``
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.maps.recovery import classify_cells, grid, recovery_at, trim_cells

# The class boundaries of a map, as the tests find them.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
from boundaries import boundary_sides, near_boundary  # noqa: E402
import reference_batch  # noqa: E402


def flops_per_call():
    """Operations of one right-hand-side call (sympy count_ops on the cse'd form)."""
    import sympy as sp

    from spiralctl.model.symbolic import build_model

    M = build_model()
    rep, red = sp.cse(list(M.fq), optimizations="basic")
    exprs = [e for _, e in rep] + list(red)
    ops = sum(sp.count_ops(e, visual=False) for e in exprs)
    funcs = sum(sum(isinstance(a, (sp.sin, sp.cos, sp.tan)) for a in sp.preorder_traversal(e))
                for e in exprs)
    return int(ops), int(funcs)


#: Floating-point arithmetic of packed double instructions, in flops per lane.
_FLOPS = {"vfmadd": 2, "vfmsub": 2, "vfnmadd": 2, "vfnmsub": 2, "vmulpd": 1, "vaddpd": 1,
          "vsubpd": 1, "vdivpd": 1, "vsqrtpd": 1}


def vector_trig_flops():
    """Flops per lane of the sine and the cosine that the lane search calls
    (libmvec's four-lane AVX2 ``_ZGVdN4v_sin`` and ``_ZGVdN4v_cos``, as this
    process resolves them), counted in their machine code from the entry to
    the first return (the path of every argument below the functions' large
    range: a fused multiply-add 2 flops, another arithmetic instruction 1);
    {} where the kernel does not call them here or objdump is missing."""
    import ctypes
    import re
    import shutil

    from spiralctl.maps import _kernel_jit, kernel

    lib = kernel.vector_math().split(" ")[0]
    if not (lib and _kernel_jit._VECTOR_TRIG and shutil.which("objdump")):
        return {}
    dll = ctypes.CDLL(lib)
    maps = [ln.split() for ln in open("/proc/self/maps") if ln.rstrip().endswith(lib)]
    base = min(int(m[0].split("-")[0], 16) for m in maps if int(m[2], 16) == 0)
    path = maps[0][5]
    out = {}
    for name, sym in (("sin", "_ZGVdN4v_sin"), ("cos", "_ZGVdN4v_cos")):
        at = ctypes.cast(getattr(dll, sym), ctypes.c_void_p).value - base
        asm = subprocess.run(["objdump", "-d", "--no-show-raw-insn", f"--start-address={at}",
                              f"--stop-address={at + 1024}", path], capture_output=True,
                             text=True, check=True).stdout
        fl = 0
        for ln in asm.splitlines():
            m = re.match(r"\s*[0-9a-f]+:\s+(\S+)", ln)
            if not m:
                continue
            ins = m.group(1)
            if ins.startswith("ret"):
                break
            fl += next((v for k, v in _FLOPS.items() if ins.startswith(k) and
                        ins.endswith("pd")), 0)
        out[name] = fl
    return out


def bound_flops():
    """(flop-equivalents of one right-hand-side call, operations counting a
    sine or cosine as one, the description): the right-hand side's arithmetic
    (flops_per_call) with each sine and cosine it reads counted as the flops
    that the kernel's vector sine and cosine do per lane (vector_trig_flops),
    as one operation where they cannot be counted."""
    from spiralctl.model import generated_scalar as gs

    ops, funcs = flops_per_call()
    tf = vector_trig_flops()
    n_sin, n_cos = len(gs.LANE_SIN), len(gs.LANE_COS)
    if not tf or funcs != n_sin + n_cos:
        return ops, ops, f"{ops} operations (each of its {funcs} sines and cosines as one)"
    fe = ops - funcs + n_sin * tf["sin"] + n_cos * tf["cos"]
    return fe, ops, (f"{fe} flops: {ops - funcs} of its arithmetic, {n_sin} sines at "
                     f"{tf['sin']} and {n_cos} cosines at {tf['cos']} flops (libmvec's, counted "
                     f"in its machine code)")


def map_search(ac, Vg, Pg, Gg, *, seeded=True):
    """The kernel's search of the map's trimmable cells, as classify_cells
    runs it (kernel.classify_chunk, Eq. 21): its rows, the cells', and its
    time [s] (the search's only: the trims are not timed)."""
    from spiralctl.analysis import criteria
    from spiralctl.maps import kernel
    from spiralctl.maps.recovery import _NO_STALL, _neighbours, _travel_step

    z, cls, _r = trim_cells(ac, Vg, Pg, Gg)
    ok = np.flatnonzero(cls < 0)
    al, be, th, psid, de0, da0, dr0 = z[:, ok]
    x0 = np.stack([al, be, -psid * np.sin(th), psid * np.sin(Pg[ok]) * np.cos(th),
                   psid * np.cos(Pg[ok]) * np.cos(th), Pg[ok], th])
    t0 = time.perf_counter()
    res = kernel.classify_chunk(
        x0, np.stack([de0, da0, dr0]), Vg[ok], ac.param_vector(), Gg[ok], T=20.0,
        alpha_stall=ac.alpha_stall, alpha_none=_NO_STALL, dT=_travel_step(ac, de0),
        step_tol=math.radians(0.05), step_spacing=math.radians(1), rtol=1e-6, atol=1e-8,
        phi_level=criteria.PHI_LEVEL, sustained=False,
        neighbours=_neighbours(Vg[ok], Pg[ok], Gg[ok], ac.param_vector()) if seeded
        else None)
    return res, ok, time.perf_counter() - t0


def steal_seconds():
    """CPU time the hypervisor has taken from this machine's cores so far [s]
    (the steal column of /proc/stat), or None where it is not reported."""
    try:
        with open("/proc/stat") as f:
            return int(f.readline().split()[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def stolen(s0, t0):
    """', the hypervisor took N % of the cores' time': the steal since the
    reading s0 of steal_seconds(), at time.perf_counter() t0 ('' unknown)."""
    s1 = steal_seconds()
    if s0 is None or s1 is None:
        return ""
    share = (s1 - s0) / ((time.perf_counter() - t0) * os.cpu_count())
    return f"; the hypervisor took {100 * share:.0f} % of the cores' time meanwhile"


def machine_peak():
    """Measured float64 peak of this machine [flop/s]: a large matrix product."""
    n = 2000
    a = np.random.default_rng(0).random((n, n))
    a @ a
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        a @ a
        best = min(best, time.perf_counter() - t0)
    return 2 * n**3 / best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=40, help="rtol 1e-8 reference cells")
    ap.add_argument("--tight", type=int, default=30, help="rtol 1e-10 reference cells")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cli-runs", type=int, default=7, help="timed runs of the CLI")
    ap.add_argument("--search-runs", type=int, default=7, help="timed runs of the search")
    a = ap.parse_args()
    from spiralctl.maps import kernel

    ac = default_aircraft()
    V = 35.0
    phi, gam = np.radians(grid(0, 70, 1)), np.radians(grid(-25, 0, 0.5))
    Vg, Pg, Gg = (x.ravel() for x in np.meshgrid([V], phi, gam, indexing="ij"))
    n = Vg.size
    import numba
    print(f"machine: {os.cpu_count()} cores, numba {numba.__version__}, the kernel on "
          f"{kernel.cores()} threads; grid {phi.size} x {gam.size} = {n} cells at "
          f"V = {V:g} m/s, T = 20 s, criterion Eq. (21)")

    t0 = time.perf_counter()
    classify_cells(ac, Vg[:4], Pg[:4], Gg[:4])
    print(f"kernel first call (compile, or load its cache): "
          f"{time.perf_counter() - t0:.2f} s; numba's cache {kernel.cache_folder()}")
    t0 = time.perf_counter()
    tab = classify_cells(ac, Vg, Pg, Gg)
    t_k = time.perf_counter() - t0
    print(f"kernel: {n} cells in {t_k:.3f} s wall ({t_k / n * 1e3:.3f} ms/cell)")
    print("  classes: " + ", ".join(f"{k} {v}" for k, v in tab.counts().items()))

    t0 = time.perf_counter()
    tbis = classify_cells(ac, Vg, Pg, Gg, seed=False)
    t_bis = time.perf_counter() - t0
    cols = tab.columns(degrees=False)
    differ = [k for k, c in tbis.columns(degrees=False).items()
              if not np.array_equal(c, cols[k], equal_nan=c.dtype.kind == "f")]
    print(f"kernel, stall limit by bisection of the whole travel (no neighbour seeding): "
          f"{t_bis:.3f} s ({t_bis / t_k:.2f}x the seeded search); every column equal on "
          f"every cell: {'yes' if not differ else 'NO, ' + ', '.join(differ)}")

    with tempfile.TemporaryDirectory() as d:
        cmd = [sys.executable, "-m", "spiralctl", "map", "--V", "35", "--phi", "0:70:1",
               "--gamma", "-25:0:0.5", "--out", os.path.join(d, "m.csv"), "--no-progress"]
        # As after an install, which compiles the package's bytecode: the first run
        # writes it (and warms the OS's and the kernel's caches), the others are timed.
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        subprocess.run(cmd, capture_output=True, check=True, env=env)
        runs = []
        s0, w0 = steal_seconds(), time.perf_counter()
        for _ in range(a.cli_runs):
            t0 = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=True, env=env)
            runs.append(time.perf_counter() - t0)
        t_cli = float(np.median(runs))
    print(f"CLI 'spiralctl map ... --out m.csv' (a fresh process each, the kernel "
          f"from numba's cache): median {t_cli:.2f} s wall of {a.cli_runs} runs "
          f"(fastest {min(runs):.2f} s, slowest {max(runs):.2f} s){stolen(s0, w0)}")

    t0 = time.perf_counter()
    tnp = reference_batch.classify_cells(ac, Vg, Pg, Gg)
    t_np = time.perf_counter() - t0
    same = int(np.sum(tnp.classification == tab.classification))
    print(f"numpy batch search (the tests'): {t_np:.2f} s ({t_np / t_k:.1f}x the kernel); classes equal on "
          f"{same}/{n} cells; max |t* difference| "
          f"{np.nanmax(np.abs(tnp.t_recovery - tab.t_recovery)):.2g} s")

    # right-hand-side calls of the kernel's search
    # (the default search, seeded in four lanes, timed over a few runs: its median)
    searches = {}
    s0, w0 = steal_seconds(), time.perf_counter()
    for seeded in (False,) + (True,) * a.search_runs:
        res, ok, t = map_search(ac, Vg, Pg, Gg, seeded=seeded)
        searches.setdefault(seeded, []).append((t, float(res[:, 4].sum())))
    steal = stolen(s0, w0)
    runs = [t for t, _ in searches[True]]
    t_search = float(np.median(runs))
    calls = searches[True][0][1]
    bis = searches[False][0][1]
    print(f"rhs calls of the search: {bis / 1e6:.2f} M with bisection, {calls / 1e6:.2f} M "
          f"seeded from the neighbours ({100 * (1 - calls / bis):.0f} % fewer)")
    print(f"the search ({ok.size} trimmed cells): {t_search:.3f} s with four cells in lockstep "
          f"(median of {len(runs)} runs, {min(runs):.3f}-{max(runs):.3f} s){steal}")
    fl, ops, what = bound_flops()
    peak = machine_peak()
    bound = fl * calls / peak
    print(f"rhs calls: {calls / 1e6:.2f} M in all, {calls / n:.0f} per cell "
          f"({calls / ok.size:.0f} per trimmable cell); one call {what}")
    print(f"measured peak (float64 matmul, all cores): {peak / 1e9:.1f} GFlop/s; arithmetic "
          f"bound {bound:.3f} s; the search took {t_search:.3f} s = {t_search / bound:.1f}x "
          f"the bound")
    if ops != fl:
        print(f"  (a sine or cosine counted as one operation, {ops} per call: bound "
              f"{ops * calls / peak:.3f} s, the search {t_search * peak / (ops * calls):.1f}x)")

    cls2d = tab.classification.reshape(phi.size, gam.size)
    nb = near_boundary(cls2d).ravel() & (tab.classification != "trim_infeasible")
    rng = np.random.default_rng(a.seed)
    idx = np.sort(rng.choice(n, size=a.sample, replace=False))
    t0 = time.perf_counter()
    ref = [recovery_at(ac, V, float(tab.phi[i]), float(tab.gamma[i])) for i in idx]
    t_ref = (time.perf_counter() - t0) / idx.size
    print(f"per-case reference (trim + solve_ivp DOP853 rtol 1e-8): {t_ref * 1e3:.0f} ms/cell; "
          f"extrapolated to the map {t_ref * n:.0f} s; kernel speed-up per cell "
          f"{t_ref / (t_k / n):.0f}x")
    agree8 = np.mean([r.classification == tab.classification[i] for r, i in zip(ref, idx)])
    print(f"  classes equal to it on {100 * agree8:.1f} % of {idx.size} cells")

    # Half the sample next to a class boundary: first a cell on each side of every
    # kind of boundary (drawn among that side's cells), the rest of the half drawn
    # among all the boundary cells; the other half drawn over the whole map.
    sides = {k: np.ravel_multi_index(tuple(np.array(v).T), cls2d.shape)
             for k, v in boundary_sides(cls2d).items()}  # flat indices
    each = [int(rng.choice(v)) for _, v in sorted(sides.items())]
    cand = np.setdiff1d(np.flatnonzero(nb), each)
    half = max(0, min(cand.size, a.tight // 2 - len(each)))
    pick = np.unique(np.concatenate([each, rng.choice(cand, size=half, replace=False),
                                     rng.choice(n, size=max(0, a.tight - len(each) - half),
                                                replace=False)]).astype(int))
    t0 = time.perf_counter()
    tight = [recovery_at(ac, V, float(tab.phi[i]), float(tab.gamma[i]), rtol=1e-10,
                         atol=1e-12) for i in pick]
    t_tight = time.perf_counter() - t0
    agree = np.array([r.classification == tab.classification[i] for r, i in zip(tight, pick)])
    print(f"tight reference (rtol 1e-10) on {pick.size} cells ({int(nb[pick].sum())} next to a "
          f"class boundary, a cell on each of the map's {len(sides)} sides of a boundary "
          f"among them) in {t_tight:.0f} s: classes equal on {100 * agree.mean():.1f} %")
    hit = {k: bool(np.isin(v, pick).any()) for k, v in sides.items()}
    print("  sides of the boundaries sampled: " + ", ".join(
        f"{x} next to {y}" + ("" if h else " (NOT)") for (x, y), h in sorted(hit.items())))
    for r, i in zip(tight, pick):
        if r.classification != tab.classification[i]:
            print(f"  differs: phi0 {math.degrees(r.phi):g} deg, gamma0 {math.degrees(r.gamma):g}"
                  f" deg: kernel {tab.classification[i]}, tight reference {r.classification}")
    ok_ = (t_cli <= 1.0, t_ref / (t_k / n) >= 1000, t_search / bound <= 4,
           agree.mean() >= 0.995)
    print("targets: CLI <= 1.0 s {}; >= 1000x {}; within 4x of the bound {}; >= 99.5 % "
          "agreement {}".format(*("MET" if o else "MISSED" for o in ok_)))


if __name__ == "__main__":
    main()
