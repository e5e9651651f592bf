"""Benchmark: the 3621-cell non-recovery map of paper Fig. 6 against the per-case reference.

Times the whole map (V = 35 m/s, phi 0:70:1 deg, gamma -25:0:0.5 deg, full
criterion of Eq. (21), trims included) with the batch engine
(:func:`spiralctl.recovery.recovery_map`), then, in the same run, the per-case
reference (:func:`spiralctl.recovery.recovery_at`: ``trim`` + ``simulate``,
scipy ``solve_ivp`` DOP853, rtol 1e-8) on a random sample of cells,
extrapolated per cell. Prints both times, the ratio, and the agreement of
the classes on the sampled cells (cells next to the boundary counted, and
also reported separately).

Targets (issue 4, 2-core machine): map <= 10 s wall, >= 100x faster per
cell, >= 99.5 % agreement.

Run: ``python benchmarks/bench_map.py [--sample 60] [--seed 0]``
"""

import argparse
import math
import os
import time

import numpy as np

from spiralctl.aircraft import default_aircraft
from spiralctl.recovery import grid, recovery_at, recovery_map


def near_boundary(cls2d):
    """Cells with a 4-neighbour (one grid step away) of another class."""
    c = np.asarray(cls2d)
    nb = np.zeros(c.shape, bool)
    nb[1:, :] |= c[1:, :] != c[:-1, :]
    nb[:-1, :] |= c[:-1, :] != c[1:, :]
    nb[:, 1:] |= c[:, 1:] != c[:, :-1]
    nb[:, :-1] |= c[:, :-1] != c[:, 1:]
    return nb


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=60, help="reference cells (>= 50)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    ac = default_aircraft()
    V = 35.0
    phi_deg, gam_deg = grid(0, 70, 1), grid(-25, 0, 0.5)
    phi, gam = np.radians(phi_deg), np.radians(gam_deg)
    print(f"machine: {os.cpu_count()} cores; grid {phi.size} x {gam.size} = "
          f"{phi.size * gam.size} cells at V = {V:g} m/s, T = 20 s")

    t0 = time.perf_counter()
    tab = recovery_map(ac, V, phi, gam)
    t_map = time.perf_counter() - t0
    n = len(tab)
    print(f"batch map: {n} cells in {t_map:.2f} s wall ({t_map / n * 1e3:.3f} ms/cell)")
    print("  classes: " + ", ".join(f"{k} {v}" for k, v in tab.counts().items()))

    cls2d = tab.classification.reshape(phi.size, gam.size)
    nb = near_boundary(cls2d).ravel()
    rng = np.random.default_rng(a.seed)
    idx = np.sort(rng.choice(n, size=a.sample, replace=False))
    t0 = time.perf_counter()
    ref = [recovery_at(ac, V, float(tab.phi[i]), float(tab.gamma[i])) for i in idx]
    t_ref = time.perf_counter() - t0
    per_ref = t_ref / idx.size
    per_map = t_map / n
    print(f"reference (trim + solve_ivp DOP853 rtol 1e-8): {idx.size} sampled cells in "
          f"{t_ref:.1f} s ({per_ref * 1e3:.1f} ms/cell; extrapolated to the map: "
          f"{per_ref * n:.0f} s)")
    print(f"speed-up per cell: {per_ref / per_map:.0f}x")
    agree = np.array([r.classification == tab.classification[i] for r, i in zip(ref, idx)])
    print(f"agreement on sampled cells: {agree.sum()}/{idx.size} = {100 * agree.mean():.1f} % "
          f"({int(nb[idx].sum())} of the sampled cells lie next to the boundary; "
          f"disagreements there: {int((~agree & nb[idx]).sum())}, "
          f"elsewhere: {int((~agree & ~nb[idx]).sum())})")
    sampled_classes = {}
    for r in ref:
        sampled_classes[r.classification] = sampled_classes.get(r.classification, 0) + 1
    print("  sampled reference classes: " +
          ", ".join(f"{k} {v}" for k, v in sorted(sampled_classes.items())))
    for r, i in zip(ref, idx):
        if r.classification != tab.classification[i]:
            print(f"  differs: phi0 {math.degrees(r.phi):g} deg, gamma0 {math.degrees(r.gamma):g} "
                  f"deg: batch {tab.classification[i]}, reference {r.classification}")
    ok = (t_map <= 10, per_ref / per_map >= 100, agree.mean() >= 0.995)
    print(f"targets: map <= 10 s {'MET' if ok[0] else 'MISSED'}; >= 100x "
          f"{'MET' if ok[1] else 'MISSED'}; >= 99.5 % agreement {'MET' if ok[2] else 'MISSED'}")


if __name__ == "__main__":
    main()
