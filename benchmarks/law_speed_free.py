"""The recovery law on the speed-free model: the thrust it flies with, measured.

For each of the law's thrusts (spiralctl.law.law.LAW_THRUSTS) the law flies every
cell of the 30 and 35 m/s maps (phi0 0:70:1 deg, gamma0 -25:0:0.5 deg) on the
speed-free model; printed: the classes, the range of the cells it does not
recover, peak speed, load factor and alpha, and the height lost against the
elevator-only map of the same model. The numbers quoted in the docs (page
"What the constant-speed assumption costs") come from this script.

    python benchmarks/law_speed_free.py [--step 1]
"""

import argparse
import math
import time

import numpy as np

from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.law import law as lawmod
from spiralctl.maps.recovery import grid, recovery_map


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=1.0, help="bank step [deg] (gamma: half)")
    args = ap.parse_args()
    ac = default_aircraft()
    law = lawmod.design(ac)
    phi = np.radians(grid(0, 70, args.step))
    gam = np.radians(grid(-25, 0, args.step / 2))
    for V in (30.0, 35.0):
        el = recovery_map(ac, V, phi, gam, model="speed-free")
        erec = el.classification == "recovered"
        print(f"V = {V:g} m/s, {len(el)} cells; elevator only (speed free, thrust at trim): "
              f"recovered {int(erec.sum())}")
        for thrust in lawmod.LAW_THRUSTS:
            t0 = time.perf_counter()
            m = lawmod.law_map(law, ac, V, phi, gam, model="speed-free", thrust=thrust)
            dt = time.perf_counter() - t0
            c = m.cells
            trimmable = c.classification != "trim_infeasible"
            rec = c.classification == "recovered"
            counts = {k: v for k, v in m.counts().items() if v}
            print(f"  law, thrust {thrust:5s} ({dt:5.1f} s): {counts}")
            bad = trimmable & ~rec
            if bad.any():
                print(f"    not recovered: phi0 {math.degrees(c.phi[bad].min()):g} to "
                      f"{math.degrees(c.phi[bad].max()):g} deg, gamma0 "
                      f"{math.degrees(c.gamma[bad].min()):g} to "
                      f"{math.degrees(c.gamma[bad].max()):g} deg; e.g. {c.reason[bad][0]}")
            print(f"    peak speed {np.nanmax(c.V_max[trimmable]):.1f} m/s (V_NE "
                  f"{ac.V_NE:.1f}), load factor {np.nanmax(m.load_factor_max[trimmable]):.2f} "
                  f"(limit {ac.n_limit:g}), alpha "
                  f"{math.degrees(np.nanmax(m.alpha_max[trimmable])):.2f} deg")
            both = rec & erec
            if both.any():
                hl, he = c.height_lost_total[both], el.height_lost_total[both]
                print(f"    height lost over the run, {int(both.sum())} cells both recover: "
                      f"law median {np.median(hl):.1f} m (max {hl.max():.1f}), elevator only "
                      f"median {np.median(he):.1f} m (max {he.max():.1f})")


if __name__ == "__main__":
    main()
