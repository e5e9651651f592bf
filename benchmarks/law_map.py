"""The recovery law on the full maps (issue 5 acceptance): V = 30 and 35 m/s,
phi0 0..70 deg step 1, gamma0 -25..0 deg step 0.5.

For every trimmable cell the law (designed once, at the Fig. 4 case) flies
the nonlinear model through :func:`spiralctl.simulate.simulate`; "recovers"
is the criterion of model-spec section 5 (gamma > 0 and gamma_dot > 0 at some
t* in [0, 20 s], alpha < alpha_stall throughout). Also reported: wings level
(|phi| < 5 deg), the worst height loss and where, the peak alpha, and the
comparison of height lost with the -5 deg elevator-only step in every cell
where both recover.

Run: ``python benchmarks/law_map.py [--phi-step 1] [--gamma-step 0.5] [--jobs 2] [--csv F]``
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from multiprocessing import Pool

import numpy as np

from spiralctl.aircraft import default_aircraft
from spiralctl.errors import SpiralctlError
from spiralctl.law import WINGS_LEVEL, design, fly
from spiralctl.simulate import simulate
from spiralctl.trim import trim

_LAW = None


def _init():
    global _LAW
    _LAW = design(default_aircraft())  # deterministic: every worker flies the same law


def cell(c):
    V, ph, g = c
    ac = default_aircraft()
    try:
        t = trim(ac, V, math.radians(ph), math.radians(g))
    except SpiralctlError:
        return None
    r = fly(_LAW, t)
    e = simulate(t, math.radians(-5.0))
    lvl = np.flatnonzero(np.abs(r.phi) < WINGS_LEVEL)
    return dict(V=V, phi=ph, gamma=g, alpha0=math.degrees(t.alpha), law_recovered=r.recovered,
                law_status=r.status, law_t=r.t_recovery, law_h=r.height_lost,
                law_alpha_max=math.degrees(r.alpha.max()), law_n_max=float(r.load_factor.max()),
                law_t_level=float(r.t[lvl[0]]) if lvl.size else None,
                elev_recovered=e.recovered, elev_status=e.status, elev_h=e.height_lost,
                elev_alpha_max=math.degrees(e.alpha.max()))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phi-step", type=float, default=1.0)
    ap.add_argument("--gamma-step", type=float, default=0.5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--csv", default=None, help="write the per-cell results here")
    ap.add_argument("--from-csv", default=None,
                    help="summarise the results of an earlier run instead of computing")
    a = ap.parse_args()
    if a.from_csv:
        with open(a.from_csv) as fh:
            rows = [_typed(r) for r in csv.DictReader(fh)]
        print(f"{len(rows)} trimmable cells read from {a.from_csv}")
        summarise(rows)
        return
    phis = np.round(np.arange(0.0, 70.0 + 1e-9, a.phi_step), 6)
    gammas = np.round(np.arange(-25.0, 1e-9, a.gamma_step), 6)
    cells = [(V, float(p), float(g)) for V in (30.0, 35.0) for p in phis for g in gammas]
    t0 = time.perf_counter()
    with Pool(a.jobs, initializer=_init) as pool:
        rows = [r for r in pool.map(cell, cells, chunksize=16) if r]
    dt = time.perf_counter() - t0
    print(f"{len(cells)} cells, {len(rows)} trimmable, {dt:.0f} s with {a.jobs} processes")
    if a.csv:
        with open(a.csv, "w", newline="") as fh:
            wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
            wr.writeheader()
            wr.writerows(rows)
    summarise(rows)


def _typed(r):
    out = {}
    for k, v in r.items():
        if v in ("True", "False"):
            out[k] = v == "True"
        elif v == "":
            out[k] = None
        else:
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return out


def summarise(rows):
    """Print the acceptance numbers of the per-cell results `rows`."""
    law = design(default_aircraft())
    for V in (30.0, 35.0):
        rv = [r for r in rows if r["V"] == V]
        rec = [r for r in rv if r["law_recovered"]]
        lvl = [r for r in rv if r["law_t_level"] is not None]
        w = max(rv, key=lambda r: r["law_h"])
        print(f"V = {V:g} m/s: {len(rv)} trimmable cells; law recovers {len(rec)}, wings level "
              f"in {len(lvl)}; worst height lost {w['law_h']:.1f} m at phi0 = {w['phi']:g} deg, "
              f"gamma0 = {w['gamma']:g} deg (t* = {w['law_t']:.2f} s); peak alpha "
              f"{max(r['law_alpha_max'] for r in rv):.4f} deg (highest trim alpha "
              f"{max(r['alpha0'] for r in rv):.4f} deg); latest wings level "
              f"{max(r['law_t_level'] for r in lvl):.2f} s; elevator-only (-5 deg) recovers "
              f"{sum(r['elev_recovered'] for r in rv)}")
        for r in rv:
            if not r["law_recovered"]:
                print(f"    NOT recovered: phi0 = {r['phi']:g}, gamma0 = {r['gamma']:g}: "
                      f"{r['law_status']}")
    # how far above its own alpha cap the law's transients go (trim alpha excluded)
    cap = math.degrees(law.alpha_pull)
    over = max(rows, key=lambda r: r["law_alpha_max"] - max(r["alpha0"], cap))
    print(f"largest peak alpha above max(trim alpha, cap {cap:g} deg): "
          f"{over['law_alpha_max'] - max(over['alpha0'], cap):.3f} deg (peak "
          f"{over['law_alpha_max']:.3f} deg) at V = {over['V']:g}, phi0 = {over['phi']:g}, "
          f"gamma0 = {over['gamma']:g}")
    both = [r for r in rows if r["law_recovered"] and r["elev_recovered"]]
    lose = [r for r in both if not r["law_h"] < r["elev_h"]]
    # (a) shallow glides: both recover within ~1 s and lose centimetres; the
    # elevator-only step is ideal (instantaneous), the law's servos are rate-limited
    ideal = [r for r in lose if r["gamma"] >= -1.0 and r["law_h"] - r["elev_h"] < 0.05]
    closer = [r for r in lose if r not in ideal
              and r["elev_alpha_max"] > math.degrees(law.alpha_pull)]
    other = [r for r in lose if r not in ideal and r not in closer]
    print(f"both recover in {len(both)} cells; the law loses less height in "
          f"{len(both) - len(lose)}; not in {len(lose)}: {len(ideal)} at gamma0 >= -1 deg, < 5 cm "
          f"more (ideal step vs rate-limited servo), {len(closer)} where the -5 deg step flies "
          f"above the law's alpha cap (peak alpha > {math.degrees(law.alpha_pull):g} deg), "
          f"{len(other)} other")
    if closer:
        d = max(r["law_h"] - r["elev_h"] for r in closer)
        print(f"    above the cap: law loses at most {d:.2f} m more, at "
              f"V = {sorted({r['V'] for r in closer})} m/s, phi0 "
              f"{min(r['phi'] for r in closer):g}..{max(r['phi'] for r in closer):g} deg")
    for r in other:
        print(f"    V = {r['V']:g}, phi0 = {r['phi']:g}, gamma0 = {r['gamma']:g}: law "
              f"{r['law_h']:.2f} m, elevator {r['elev_h']:.2f} m (elevator peak alpha "
              f"{r['elev_alpha_max']:.2f} deg)")
    gain = [r["elev_h"] - r["law_h"] for r in both]
    print(f"height saved by the law where both recover: median {np.median(gain):.2f} m, "
          f"max {max(gain):.1f} m, min {min(gain):.2f} m")
    print(f"the law recovers {sum(r['law_recovered'] and not r['elev_recovered'] for r in rows)} "
          "cells the -5 deg step does not")


if __name__ == "__main__":
    main()
