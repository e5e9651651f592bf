"""Robustness of the recovery law to the aerodynamic data.

Every aerodynamic derivative of the Appendix A aircraft is scaled by its own
random factor in [0.8, 1.2] (all polynomial coefficients of one derivative by
the same factor) and Cnb, the least certain number (the model reference, section Data), is
drawn anywhere in [0.04, 0.09]; fixed seed. The law is designed ONCE on the
nominal aircraft at the Fig. 4 case and never retuned. For each draw the
perturbed aircraft is trimmed at the Fig. 4 case and at each cell of a coarse
map, the law flies the nonlinear model, and the criterion of the model
reference, section Criterion (Eq. 21, T = 20 s, alpha < alpha_stall throughout) decides.

Run: ``python benchmarks/law_robustness.py [--draws 200] [--seed 1] [--jobs 2]``
"""

from __future__ import annotations

import argparse
import math
import time
from multiprocessing import Pool

import numpy as np

from spiralctl.aircraft.aircraft_file import AERO_NAMES, default_aircraft
from spiralctl.errors import SpiralctlError
from spiralctl.law.law import WINGS_LEVEL, design, fly
from spiralctl.model.trim import trim

FIG4 = (35.0, 40.0, -11.5)
#: Coarse map: V = 30 and 35 m/s, phi 0..60 step 20 deg, gamma -25..-5 step 10 deg.
COARSE = [(V, ph, g) for V in (30.0, 35.0) for ph in range(0, 61, 20) for g in range(-25, -4, 10)]


def perturbed(ac, rng, spread=0.2, cnb=(0.04, 0.09)):
    """A copy of `ac` with every derivative scaled by U(1-spread, 1+spread), Cnb ~ U(cnb)."""
    new = {}
    for n in AERO_NAMES:
        f = 1.0 + rng.uniform(-spread, spread)
        new[n] = [f * c for c in ac.aero[n]]
    new["Cnb"] = [rng.uniform(*cnb)]
    return ac.with_derivatives(**new)


def run_case(ac, law, case):
    """'recovered', 'not_recovered' (with the status) or 'trim_infeasible'."""
    V, ph, g = case
    try:
        turn = trim(ac, V, math.radians(ph), math.radians(g))
    except SpiralctlError:
        return "trim_infeasible", None
    r = fly(law, turn)
    lvl = bool(np.any(np.abs(r.phi) < WINGS_LEVEL))
    return ("recovered" if r.recovered else f"not_recovered:{r.status}"), (r.height_lost, lvl)


_LAW = None


def _init():
    # Each worker designs the same law from the same nominal data (Aircraft does
    # not pickle); the design is deterministic, so every worker flies one law.
    global _LAW
    _LAW = design(default_aircraft())


def one_draw(args):
    k, seed = args
    law = _LAW
    rng = np.random.default_rng([seed, k])
    ac = perturbed(default_aircraft(), rng)
    return [run_case(ac, law, FIG4)[0]] + [run_case(ac, law, c)[0] for c in COARSE]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    t0 = time.perf_counter()
    with Pool(a.jobs, initializer=_init) as pool:  # designed once: nominal data, Fig. 4 case
        rows = pool.map(one_draw, [(k, a.seed) for k in range(a.draws)])
    dt = time.perf_counter() - t0
    fig4 = [r[0] for r in rows]
    cells = [c for r in rows for c in r[1:]]

    def frac(xs):
        feas = [x for x in xs if x != "trim_infeasible"]
        rec = sum(x == "recovered" for x in feas)
        return rec, len(feas), len(xs) - len(feas)

    rec, n, inf = frac(fig4)
    print(f"{a.draws} draws, seed {a.seed}, {dt:.0f} s")
    print(f"Fig. 4 case: recovered {rec}/{n} = {rec / max(n, 1):.3f} of the trimmable draws "
          f"({inf} draws not trimmable)")
    rec, n, inf = frac(cells)
    print(f"coarse map ({len(COARSE)} cells x {a.draws} draws): recovered {rec}/{n} = "
          f"{rec / max(n, 1):.4f} of the trimmable cells ({inf} not trimmable)")
    fails = {}
    for r in rows:
        for c, x in zip([FIG4] + COARSE, r):
            if x.startswith("not_recovered"):
                fails.setdefault((c, x), 0)
                fails[(c, x)] += 1
    for (c, x), m in sorted(fails.items(), key=lambda kv: -kv[1]):
        print(f"  not recovered: V = {c[0]:g} m/s, phi0 = {c[1]:g} deg, gamma0 = {c[2]:g} deg: "
              f"{m} draws ({x.split(':')[1]})")


if __name__ == "__main__":
    main()
