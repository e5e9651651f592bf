"""The recovery law on the full maps : V = 30 and 35 m/s,
phi0 0..70 deg step 1, gamma0 -25..0 deg step 0.5, on the compiled kernel.

The law (designed once, at the Fig. 4 case) flies every trimmable cell
through :func:`spiralctl.law.law.law_map` (the kernel's
:func:`spiralctl.maps.kernel.fly_chunk` flying :func:`spiralctl.law.rates.law_rates`);
"recovers" is the criterion
of the model reference, section Criterion (gamma > 0 and gamma_dot > 0 at some t* in [0, 20 s],
alpha < alpha_stall throughout). Also reported: wings level (|phi| < 5 deg),
the worst height loss and where, the peak alpha, the comparison of height
lost with the -5 deg elevator-only step (batch engine, same tolerances) in
every cell where both recover, and a cross-check of a random sample of cells
against the per-case :func:`spiralctl.law.law.fly` (scipy DOP853 through
:func:`spiralctl.analysis.simulate.simulate`), with the measured speed-up.

Run: ``python benchmarks/law_map.py [--phi-step 1] [--gamma-step 0.5] [--sample 40] [--csv F]``
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time

import numpy as np

from spiralctl import codes
from spiralctl.aircraft.aircraft_file import default_aircraft

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
from batch_integrator import integrate_batch  # noqa: E402  (the tests' numpy integrator)
from spiralctl.law.law import WINGS_LEVEL, design, fly, law_map
from spiralctl.maps.recovery import trim_cells
from spiralctl.model.trim import trim

DE = math.radians(-5.0)


def elevator_only(ac, V, phi, gamma, z):
    """The -5 deg elevator-only step from the trims z (7, m), batch engine, rtol 1e-8."""
    alpha, beta, theta, psid, de0, da0, dr0 = z
    x0 = np.stack([alpha, beta, -psid * np.sin(theta), psid * np.sin(phi) * np.cos(theta),
                   psid * np.cos(phi) * np.cos(theta), phi, theta])
    return integrate_batch(x0, np.stack([de0 + DE, da0, dr0]), V, ac.param_vector(), 20.0,
                               alpha_stop=ac.alpha_stall, rtol=1e-8, atol=1e-10)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phi-step", type=float, default=1.0)
    ap.add_argument("--gamma-step", type=float, default=0.5)
    ap.add_argument("--sample", type=int, default=40,
                    help="trimmable cells cross-checked against per-case fly() (default 40)")
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--csv", default=None, help="write the per-cell results here")
    a = ap.parse_args()
    ac = default_aircraft()
    law = design(ac)
    phis = np.round(np.arange(0.0, 70.0 + 1e-9, a.phi_step), 6)
    gammas = np.round(np.arange(-25.0, 1e-9, a.gamma_step), 6)

    t0 = time.perf_counter()
    m = law_map(law, ac, [30.0, 35.0], np.radians(phis), np.radians(gammas))
    t_batch = time.perf_counter() - t0
    c = m.cells
    n = len(m)
    print(f"batch law map: {n} cells in {t_batch:.1f} s wall ({1e3 * t_batch / n:.2f} ms/cell)")
    print(f"  counts: {m.counts()}")

    z, tcls, _r = trim_cells(ac, c.V, c.phi, c.gamma)  # the same trims law_map flew
    ok = np.flatnonzero(tcls < 0)
    z = z[:, ok]
    t0 = time.perf_counter()
    e = elevator_only(ac, c.V[ok], c.phi[ok], c.gamma[ok], z)
    t_elev = time.perf_counter() - t0
    elev_rec = (e.status == codes.COMPLETED) & ~np.isnan(e.t_recovery)
    alpha0 = z[0]
    print(f"  elevator-only -5 deg step on the {ok.size} trimmable cells (batch): "
          f"{t_elev:.1f} s wall")

    rows = []
    for j, i in enumerate(ok):
        rows.append(dict(V=float(c.V[i]), phi=round(math.degrees(c.phi[i]), 6),
                         gamma=round(math.degrees(c.gamma[i]), 6),
                         alpha0=math.degrees(alpha0[j]),
                         law_recovered=bool(c.classification[i] == "recovered"),
                         law_class=c.classification[i], law_reason=c.reason[i],
                         law_t=float(c.t_recovery[i]), law_h=float(c.height_lost[i]),
                         law_alpha_max=math.degrees(m.alpha_max[i]),
                         law_n_max=float(m.load_factor_max[i]),
                         law_t_level=float(m.t_wings_level[i]),
                         elev_recovered=bool(elev_rec[j]), elev_status=e.status_names()[j],
                         elev_h=float(e.height_lost[j]),
                         elev_alpha_max=math.degrees(e.alpha_max[j])))
    if a.csv:
        with open(a.csv, "w", newline="") as fh:
            wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
            wr.writeheader()
            wr.writerows(rows)
    summarise(rows, law)
    cross_check(law, ac, m, ok, a.sample, a.seed, t_batch)


def summarise(rows, law):
    """Print the acceptance numbers of the per-cell results `rows`."""
    for V in (30.0, 35.0):
        rv = [r for r in rows if r["V"] == V]
        rec = [r for r in rv if r["law_recovered"]]
        lvl = [r for r in rv if math.isfinite(r["law_t_level"])]
        w = max(rec, key=lambda r: r["law_h"])
        print(f"V = {V:g} m/s: {len(rv)} trimmable cells; law recovers {len(rec)}, wings level "
              f"in {len(lvl)}; worst height lost {w['law_h']:.1f} m at phi0 = {w['phi']:g} deg, "
              f"gamma0 = {w['gamma']:g} deg (t* = {w['law_t']:.2f} s); peak alpha "
              f"{max(r['law_alpha_max'] for r in rv):.4f} deg (highest trim alpha "
              f"{max(r['alpha0'] for r in rv):.4f} deg); peak load factor "
              f"{max(r['law_n_max'] for r in rv):.2f}; latest wings level "
              f"{max(r['law_t_level'] for r in lvl):.2f} s; elevator-only (-5 deg) recovers "
              f"{sum(r['elev_recovered'] for r in rv)}")
        for r in rv:
            if not r["law_recovered"]:
                print(f"    NOT recovered: phi0 = {r['phi']:g}, gamma0 = {r['gamma']:g}: "
                      f"{r['law_class']}: {r['law_reason']}")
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


def cross_check(law, ac, m, ok, k, seed, t_batch):
    """Fly a random sample of k trimmable cells per case with fly() and compare."""
    c = m.cells
    pick = np.sort(np.random.default_rng(seed).choice(ok, size=min(k, ok.size), replace=False))
    agree, dts, dhs, dls = 0, [], [], []
    t0 = time.perf_counter()
    for i in pick:
        r = fly(law, trim(ac, float(c.V[i]), float(c.phi[i]), float(c.gamma[i])))
        same = (c.classification[i] == "recovered") == r.recovered
        agree += same
        if r.recovered and same:
            dts.append(abs(c.t_recovery[i] - r.t_recovery))
            dhs.append(abs(c.height_lost[i] - r.height_lost))
        lv = np.flatnonzero(np.abs(r.phi) < WINGS_LEVEL)
        if lv.size and math.isfinite(m.t_wings_level[i]):
            dls.append(r.t[lv[0]] - m.t_wings_level[i])
    t_fly = time.perf_counter() - t0
    print(f"cross-check against per-case fly() on {pick.size} random trimmable cells "
          f"(seed {seed}): verdict agrees in {agree}/{pick.size} ({agree / pick.size:.3f})")
    if dts:
        j = int(np.argmax(dts))
        print(f"  recovered in both: {len(dts)}; |t* batch - t* fly| max {max(dts):.2e} s "
              f"(median {np.median(dts):.1e}); |height lost| diff max {max(dhs):.2e} m "
              f"(median {np.median(dhs):.1e}); worst t* at V = {c.V[pick[j]]:g}, phi0 = "
              f"{math.degrees(c.phi[pick[j]]):g}, gamma0 = {math.degrees(c.gamma[pick[j]]):g}")
    if dls:
        print(f"  wings-level time, fly (0.02 s samples) - batch: {min(dls):.3f}..{max(dls):.3f} s")
    per = t_fly / pick.size
    print(f"  fly(): {per:.3f} s/cell measured, i.e. ~{per * len(ok):.0f} s for the "
          f"{len(ok)} flyable cells one process; batch {t_batch:.1f} s for all {len(m)}: "
          f"ratio {per * len(ok) / t_batch:.0f}x")


if __name__ == "__main__":
    main()
