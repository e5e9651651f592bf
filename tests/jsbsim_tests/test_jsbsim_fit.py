"""The importer's fit and kink finder on synthetic tables (no JSBSim needed)."""

import math

import numpy as np
import pytest

from spiralctl.jsbsim.importer import KINK_ISOLATION, _kinks, _polyfit

A = np.radians(np.arange(-2.0, 20.0 + 1e-9, 0.5))


def _interp(bp, val):
    """A JSBSim table: linear between breakpoints, held flat beyond the ends."""
    return np.interp(A, bp, val)


def test_flat_topped_table_has_one_kink_where_it_flattens():
    y = _interp([0.0, 0.094], [0.0798, 0.1869])  # c172p's Clr, flaps up
    lo, hi = math.radians(0.0), math.radians(16.0)
    (k,) = _kinks(A, y, lo, hi)
    assert abs(k - 0.094) <= math.radians(0.5)
    # The kink at alpha = 0 is on the edge of the range, not inside it.
    assert _kinks(A, y, math.radians(6.0), hi) == ()


def test_smooth_curve_and_dense_table_have_none():
    lo, hi = math.radians(0.0), math.radians(16.0)
    assert _kinks(A, 0.25 + 5.5 * A - 8 * A**2, lo, hi) == ()
    bp = np.radians(np.arange(-2.0, 21.0, 1.0))  # a breakpoint every degree
    assert _kinks(A, _interp(bp, 0.25 + 5.5 * bp - 8 * bp**2), lo, hi) == ()
    assert KINK_ISOLATION > 1.0


def test_polyfit_takes_the_lowest_degree_that_fits():
    c, res = _polyfit(A, np.full(A.size, -0.484), 3)
    assert c == (pytest.approx(-0.484),) and res < 1e-12
    c, res = _polyfit(A, 0.1 + 1.2 * A, 3)
    assert len(c) == 2 and c == pytest.approx((0.1, 1.2)) and res < 1e-12
    y = _interp([0.0, 0.094], [0.0798, 0.1869])
    sel = (A >= 0) & (A <= math.radians(16))
    c, res = _polyfit(A[sel], y[sel], 3)
    assert len(c) == 4 and res > 0.05  # the cubic cannot follow the flat top


def _probe(CL):
    """A Probe built by hand: a light aircraft, linear in alpha, lift `CL` on A."""
    from spiralctl.jsbsim.importer import _DERIVS, Probe

    lin = {"Cyb": (-0.3, 0.0), "Clb": (-0.09, -0.1), "Cnb": (0.07, 0.0), "Cyp": (0.0, 0.0),
           "Clp": (-0.48, 0.0), "Cnp": (-0.03, -0.5), "CLq": (3.9, 0.0), "Cmq": (-12.0, 0.0),
           "Cyr": (0.2, 0.0), "Clr": (0.08, 1.0), "Cnr": (-0.09, 0.0), "CLde": (0.43, 0.0),
           "Cmde": (-1.1, 0.0), "Clda": (0.23, 0.0), "Cnda": (-0.005, 0.0),
           "Cydr": (0.19, 0.0), "Cldr": (0.015, 0.0), "Cndr": (-0.07, 0.0),
           "CLadot": (1.7, 0.0), "Cmadot": (-5.2, 0.0)}
    derivs = {k: lin[k][0] + lin[k][1] * A for k in _DERIVS}
    zero = np.zeros(A.size)
    static = {"CL": np.asarray(CL, float), "CD": 0.03 + 0.5 * A**2, "Cy": zero, "Cl": zero,
              "Cm": 0.05 - 0.9 * A, "Cn": zero}
    sides = {k: np.stack([derivs[k], derivs[k]], axis=1) for k, (_c, v) in _DERIVS.items()
             if v in ("de", "da", "dr")}
    slug_ft2 = 14.593902937206364 * 0.3048**2
    mass = {"m": 1000.0, "Ix": 1285 * slug_ft2, "Iy": 1825 * slug_ft2, "Iz": 2667 * slug_ft2,
            "Ixz": 0.0, "Ixy": 0.0, "Iyz": 0.0, "cg_in": (41.0, 0.0, 36.5)}
    lim = {"delta_e_min": math.radians(-28), "delta_e_max": math.radians(23),
           "delta_a_max": math.radians(15), "delta_r_max": math.radians(16)}
    return Probe(aircraft="test", V=35.0, altitude=1000.0, alpha=A, static=static,
                 derivs=derivs, unmodelled={}, mass=mass,
                 geometry={"S": 16.2, "b": 11.0, "cbar": 1.5}, limits=lim, rho=1.112,
                 g=9.8, one_sided=sides)


def _import_text(pr, rng):
    from spiralctl.jsbsim.importer import _checks, _file_text, alpha_stall, fit_probe

    fits, rng = fit_probe(pr, rng)
    warns = _checks(pr, fits, rng, True)
    return _file_text(pr, fits, rng, alpha_stall(pr), True, None, warns), warns, rng


def test_stall_at_the_top_of_the_probe_warns_that_it_is_only_the_edge():
    from spiralctl.aircraft.aircraft_file import parse_aircraft
    from spiralctl.jsbsim.importer import alpha_stall, stall_beyond_probe

    rising = _probe(0.3 + 5.0 * A - 3.0 * A**2)  # still rising at 20 deg (top at 47.7 deg)
    assert stall_beyond_probe(rising) and alpha_stall(rising) == A[-1]
    text, warns, _rng = _import_text(rising, (math.radians(4.0), A[-1]))
    (w,) = [x for x in warns if x.startswith("limits.alpha_stall:")]
    assert "stall lies beyond the probe and alpha_stall is only the probe's edge" in w
    assert "at alpha = 20 deg" in w and "cannot be raised from the command line" in w
    assert f"# WARNING: {w}" in text
    ac = parse_aircraft(text, "rising.toml")
    assert ac.alpha_stall == pytest.approx(math.radians(20.0), rel=1e-12)
    assert "only the probe's edge" in ac.notes["alpha_stall"]
    # a lift that peaks inside the probe: its top, no warning
    peak = _probe(0.3 + 5.0 * A - 9.0 * A**2)  # top at 15.9 deg
    assert not stall_beyond_probe(peak)
    assert alpha_stall(peak) == pytest.approx(5.0 / 18.0, abs=math.radians(0.05))
    text, warns, _rng = _import_text(peak, (math.radians(4.0), alpha_stall(peak)))
    assert not any(x.startswith("limits.alpha_stall") for x in warns)
    assert "largest static CL" in parse_aircraft(text, "peak.toml").notes["alpha_stall"]


def test_the_file_carries_the_fitted_alpha_range():
    from spiralctl.aircraft.aircraft_file import parse_aircraft
    from spiralctl.jsbsim.importer import alpha_stall

    pr = _probe(0.3 + 5.0 * A - 9.0 * A**2)
    a_s = alpha_stall(pr)
    text, _w, rng = _import_text(pr, (math.radians(4.5), a_s))
    assert 'alpha_data_min = "4.5000 deg"' in text
    assert f'alpha_data_max = "{math.degrees(a_s):.4f} deg"' in text
    ac = parse_aircraft(text, "fitted.toml")
    assert ac.alpha_data_min == pytest.approx(rng[0], rel=1e-12)
    assert ac.alpha_data_max == pytest.approx(rng[1], abs=math.radians(5e-5))  # 4 decimals
    assert ac.alpha_data_max == ac.alpha_stall  # fitted up to the stall: the same text
    assert "4.5..15.9 deg" in ac.notes["alpha_data_min"]
    text, _w, rng = _import_text(pr, (math.radians(-1.0), math.radians(12.0)))
    ac = parse_aircraft(text, "chosen.toml")
    assert (ac.alpha_data_min, ac.alpha_data_max) == pytest.approx(rng, rel=1e-12)
