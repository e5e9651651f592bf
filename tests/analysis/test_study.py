"""The missing-data study: readings judged against the paper's statements."""

import math

import numpy as np

from spiralctl.analysis.study import STATEMENTS, UNKNOWNS, Reading, draw_readings, study


def test_readings_cover_the_ranges():
    rs = draw_readings(40, seed=2)
    for k, (lo, hi, _u) in UNKNOWNS.items():
        v = np.array([getattr(r, k) for r in rs])
        if k == "alpha_stall":
            v = np.degrees(v)
        assert lo <= v.min() and v.max() <= hi
        # Latin hypercube: every tenth of each range holds exactly 4 of the 40 draws
        counts = np.histogram(v, bins=10, range=(lo, hi))[0]
        assert np.all(counts == 4), (k, counts)


def test_reading_applies_only_the_unknowns(ac):
    r = Reading(Cnb=0.05, Cnr_1=-0.2, alpha_stall=math.radians(16), T=30.0)
    a = r.apply(ac)
    assert a.aero["Cnb"][0] == 0.05 and a.aero["Cnr"][:2] == (ac.aero["Cnr"][0], -0.2)
    assert a.alpha_stall == math.radians(16)
    changed = {k for k in ac.aero if a.aero[k] != ac.aero[k]}
    assert changed == {"Cnb", "Cnr"}


def test_shipped_reading_is_consistent_and_a_low_stall_is_not(ac):
    shipped = Reading(Cnb=0.065, Cnr_1=0.0, alpha_stall=ac.alpha_stall, T=20.0)
    low = Reading(Cnb=0.065, Cnr_1=0.0, alpha_stall=math.radians(13.0), T=20.0)
    res = study(ac, [shipped, low], phi_deg=(0.0, 70.0, 10.0), gamma_deg=(-25.0, 0.0, 5.0))
    assert res.holds.shape == (2, len(STATEMENTS))
    assert res.consistent[0]
    # with the stall at 13 deg the Fig. 5 pull (alpha to 14.4 deg) stalls: S2 fails
    assert not res.holds[1, 1]
    assert not res.fig5_sustained[0]  # Fig. 5 meets Eq. (21) but dives again
    assert 5.0 < res.t_double[0] < 15.0  # the wings-level spiral doubles in ~10 s
    lo, hi = res.ranges()["Cnb"]
    assert lo == hi == 0.065
