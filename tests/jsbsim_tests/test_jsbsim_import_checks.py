"""The importer writes files that load and trim where it says they fly, or refuses with the reason.

Cases from the bundled set: fits that the loader used to refuse (p51d at
70 m/s: a CLa coefficient of -3675; DHC6 at 50 m/s: a Clb coefficient of
-1016), a glider that did not trim (SGS at 25 m/s) or whose 1-g alpha lies
below the old -2 deg probe edge (sgs126 at 65 m/s), an FCS that gives both
ailerons the sign of the command (Camel), and an asymmetry that is not the
CG's (pc7: a propeller-wash rolling moment).
"""

import math
import warnings

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.aircraft.aircraft_file import parse_aircraft  # noqa: E402
from spiralctl.errors import SpiralctlError  # noqa: E402
from spiralctl.jsbsim.importer import COEFF_MAX, import_jsbsim, one_g_alpha  # noqa: E402
from spiralctl.model.trim import trim  # noqa: E402


def _import(name, V, **kw):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = import_jsbsim(name, None, V=V, **kw)
    return r, [str(x.message) for x in w]


def _loads_and_trims(r, V):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ac = parse_aircraft(r.text, f"{r.probe.aircraft}.toml")
        lo, hi = r.alpha_range
        t = trim(ac, V, 0.0, math.radians(-5))
        assert lo - math.radians(0.5) <= t.alpha <= hi
        # where JSBSim flies 1 g at this speed, within half a degree
        assert t.alpha == pytest.approx(one_g_alpha(r.probe), abs=math.radians(0.5))
    for f in r.fits.values():
        assert max(abs(c) for c in f.coeffs) <= COEFF_MAX
    return ac


@pytest.mark.parametrize("name, V", [("p51d", 70.0), ("DHC6", 50.0), ("SGS", 25.0),
                                     ("Camel", 35.0), ("sgs126", 65.0), ("c172p", 35.0)])
def test_imported_file_loads_and_trims_in_its_range(name, V):
    r, _w = _import(name, V)
    _loads_and_trims(r, V)


def test_glider_probe_reaches_below_minus_2_deg():
    r, _w = _import("sgs126", 65.0)
    assert r.probe.alpha[0] == pytest.approx(math.radians(-12.0))
    assert r.alpha_range[0] < math.radians(-2.0)
    assert "(-12..20 deg" in parse_aircraft(r.text, "s.toml").notes["alpha_stall"]


def test_glider_whose_lift_never_falls_low_enough_is_refused_with_the_reason():
    with pytest.raises(SpiralctlError, match=r"SGS: V = 35 m/s is too fast for the probe: the "
                                             r"lift of 1 g needs CL = 0\.35\d, below the lowest "
                                             r".* from alpha = -12 deg"):
        _import("SGS", 35.0)



def test_below_the_stall_speed_says_so():
    with pytest.raises(SpiralctlError, match=r"c310: V = 30 m/s is below the stall speed.*1-g "
                                             r"stall speed about \d+ m/s"):
        _import("c310", 30.0)


def test_camel_aileron_convention_read_from_the_fcs():
    r, _w = _import("Camel", 35.0)
    ac = parse_aircraft(r.text, "camel.toml")
    assert "gives both ailerons the sign of the command" in ac.notes["delta_a_max"]
    clda = r.fits["Clda"].coeffs[0]
    assert abs(clda) > 0.01  # the aileron rolls the aircraft
    # the sign convention of c172p's FCS is kept: (left - right)/2
    r, _w = _import("c172p", 35.0)
    assert "(left - right)/2" in parse_aircraft(r.text, "c.toml").notes["delta_a_max"]


def test_asymmetry_names_the_jsbsim_term_not_the_cg():
    r, warns = _import("pc7", 60.0)
    (w,) = [x for x in warns if "asymmetric" in x]
    assert w.startswith("aero.Cl0: ")
    assert "aero/moment/Roll_differential_propwash" in w and "CG" not in w
    assert abs(r.probe.mass["cg_in"][1]) < 1e-6
    # the c172p's pilot sits left: there the CG is named
    _r, warns = _import("c172p", 35.0)
    (w,) = [x for x in warns if "asymmetric" in x]
    assert "the CG -1.34 in off the centre line" in w
    assert np.isfinite(r.alpha_stall)
