"""A sweep's summary: the boundary of every variant, its sensitivities, the fractions recovered."""

from __future__ import annotations

import math
import warnings

import numpy as np

from .store import NON_RECOVERY, boundary

__all__ = ["sweep_summary"]


def sweep_summary(res, spec, vary=()) -> dict:
    """What a sweep found, per speed: the boundary of each variant at every
    gamma0 of the grid [deg], its slope in each derivative varied one at a
    time (`vary`, their names) [deg per unit] or, for a sample, its
    percentiles [deg], and the fraction of the verdicts that recover (the
    whole, and its minimum, median and maximum over the variants).

    Returns ``{"boundary": [per speed: {"V_m_s", "gamma0_deg", "phi_b_deg",
    "slope_deg_per_unit" or "percentiles", "fraction_recovered"}]}``
    (the JSON of ``spiralctl sweep``)."""

    deg = 180 / math.pi
    nv = len(spec.variants)
    verdict = np.isin(res.classification, ("recovered",) + NON_RECOVERY)
    rec = res.classification == "recovered"
    per_speed = []
    for V in spec.V:
        bnd = np.array([boundary(res, i, V)[1] for i in range(nv)]) * deg
        d = {"V_m_s": float(V), "gamma0_deg": [float(g * deg) for g in spec.gamma],
             "phi_b_deg": {spec.variants[i].label: bnd[i] for i in range(nv)}}
        if vary:
            d["slope_deg_per_unit"] = {}
            for name in vary:
                idx = [i for i, v in enumerate(spec.variants)
                       if len(v.overrides) == 1 and v.overrides[0][0] == name]
                x = np.array([spec.variants[i].overrides[0][1][0] for i in idx])
                slopes = []
                for c in range(spec.gamma.size):
                    # Only where every member has a boundary in the grid: where one
                    # has none ('-'), the boundary leaves the grid there, and a fit
                    # over the others (often all at the grid's edge) would read 0.
                    y = bnd[idx, c]
                    slopes.append(float(np.polyfit(x, y, 1)[0]) if len(idx) >= 2
                                  and np.all(np.isfinite(y)) and np.ptp(x) > 0 else math.nan)
                d["slope_deg_per_unit"][name] = slopes
        elif nv > 1:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                d["percentiles"] = {str(q): np.nanpercentile(bnd, q, axis=0)
                                    for q in (0, 10, 50, 90, 100)}
        sel = res.V == V
        per_var = np.array([rec[sel & (res.variant == i)].sum() /
                            max(1, verdict[sel & (res.variant == i)].sum()) for i in range(nv)])
        d["fraction_recovered"] = {
            "all": rec[sel].sum() / max(1, verdict[sel].sum()),
            "min": per_var.min(), "median": float(np.median(per_var)), "max": per_var.max()}
        per_speed.append(d)
    return {"boundary": per_speed}
