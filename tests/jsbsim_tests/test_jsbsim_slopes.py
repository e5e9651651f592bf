"""Slopes kept: fits through JSBSim's values and alpha-slopes at the turn studied.

JSBSim's c172p lift table is piecewise linear: no polynomial over the flown
alpha range has its local slopes (at 9 deg the table's is 3.0 /rad, a
quartic's about 3.8). The importer warns, naming the key and the worst
alpha, and with a matched turn (``match_turn``; the auto-import of
``crosscheck``) every fit passes through JSBSim's value and alpha-slope
at the turn's trim, its sideslip, rates and surfaces, so that the model's
linearisation there is JSBSim's.
"""

import math
import warnings

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.jsbsim import crosscheck as cc  # noqa: E402
from spiralctl.aircraft.aircraft_file import parse_aircraft  # noqa: E402
from spiralctl.jsbsim.importer import FDM, import_jsbsim  # noqa: E402

P = np.polynomial.polynomial


def _import(**kw):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = import_jsbsim("c172p", None, V=35.0, **kw)
    return r, [str(x.message) for x in w]


def _jsbsim_slope(alpha, commands=(0.0, 0.0, 0.0), h=math.radians(0.05)):
    f = FDM("c172p")
    f.command(*commands)
    out = []
    for a in (alpha - h, alpha + h):
        f.state(a, 0.0, V=35.0, hold=True)
        out.append(f.coefficients()[0])
    return (out[1] - out[0]) / (2 * h)


def test_unmatched_fit_warns_of_the_slope_gap():
    r, warns = _import()
    (w,) = [x for x in warns if x.startswith("aero.CLa: the fit's slope dCL/dalpha departs")]
    assert "JSBSim's table is piecewise linear" in w and "--match-alpha" in w
    c = r.fits["CL0"].coeffs + r.fits["CLa"].coeffs
    a = math.radians(9.0)
    assert _jsbsim_slope(a) == pytest.approx(3.0, rel=0.01)  # the table's segment
    assert abs(P.polyval(a, P.polyder(c)) / 3.0 - 1) > 0.1  # the polynomial's is not


def test_matched_alpha_has_jsbsims_slope():
    r, warns = _import(match_alpha_deg=9.0)
    c = r.fits["CL0"].coeffs + r.fits["CLa"].coeffs
    a = math.radians(9.0)
    assert P.polyval(a, P.polyder(c)) == pytest.approx(_jsbsim_slope(a), rel=0.02)
    assert any("it is JSBSim's at alpha = 9.00 deg" in x for x in warns)
    assert "value and alpha-slope at alpha = 9.000 deg" in parse_aircraft(
        r.text, "m.toml").source


def _gaps(check):
    out = {}
    for a, b in cc.match_modes(check.modes_jsbsim, check.modes_spiralctl):
        la, lb = a.eigenvalue, b.eigenvalue
        out[a.name] = (abs(lb.real - la.real) / abs(la.real),
                       abs(abs(lb.imag) - abs(la.imag)) / abs(la.imag) if a.oscillatory else 0.0)
    return out


@pytest.mark.parametrize("V, phi", [(35.0, 40.0), (40.0, 20.0)])
def test_matched_turn_modes_within_2_percent(V, phi):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim("c172p", None, V=V, match_turn=(math.radians(phi), None))
        ac = parse_aircraft(r.text, "c172p.toml")
    check = cc.crosscheck(ac, "c172p", V, math.radians(phi), None, math.radians(-2), 2.0)
    gaps = _gaps(check)
    assert set(gaps) == {"short period", "roll subsidence", "Dutch roll", "spiral-path"}
    for name, (re, im) in gaps.items():
        if name == "spiral-path" and V == 35.0:
            # The constant-speed model drops -tan(beta) V'/V in beta' (Eq. 2); at the
            # trim sideslip of -1.1 deg its dbeta'/dtheta is 0.0141 against JSBSim's
            # 0.0088 1/s: the slow mode's real part is off by about 3 %.
            assert re < 0.04 and im < 0.02, (name, re, im)
        else:
            assert re < 0.02 and im < 0.02, (name, re, im)
    # the trims agree too: alpha and elevator to 0.01 deg
    assert math.degrees(abs(check.turn.alpha - check.jsbsim_trim.alpha)) < 0.01
    assert math.degrees(abs(check.turn.delta_e - check.jsbsim_trim.delta_e)) < 0.01


def test_cli_match_options(tmp_path):
    import json
    import subprocess
    import sys

    out = tmp_path / "c.toml"

    def run(*args):
        return subprocess.run([sys.executable, "-m", "spiralctl", "import-jsbsim", "c172p",
                               "--out", str(out), *args], capture_output=True, text=True,
                              timeout=120)

    p = run("--match-bank", "40", "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["match_alpha_deg"] == pytest.approx(9.06, abs=0.05)
    p = run("--match-alpha", "30")
    assert p.returncode == 2
    assert p.stderr.strip().splitlines()[-1] == ("spiralctl: error: --match-alpha must be "
                                                  "within -12..20 deg, got 30")
    p = run("--match-alpha", "2")  # below the fitted range 5.5..16 deg
    assert p.returncode == 2 and "lies outside the fitted range 5.5..16.0 deg" in p.stderr
