"""Where the speed-free phugoid differs from JSBSim's, by experiment on JSBSim (skipped without it).

spiralctl's speed-free model has no drag due to sideslip and no coefficient
that changes with the speed (its drag is qbar S CD(alpha), its derivatives
are constants). JSBSim's c172p has a drag 0.17 |beta| and the J3Cub's
coefficients are tables in the Reynolds number. Removing each from a copy of
the JSBSim aircraft (:func:`spiralctl.jsbsim.flight.edited_root`), importing
and linearising again, must close the gap it causes; and the imported drag
and thrust terms must be JSBSim's where the model has them (dV'/dalpha,
dV'/dV, JSBSim's engine-off propulsive force zero at every speed, as the
file's thrust law). The numbers are measured by
``benchmarks/jsbsim_phugoid_gap.py`` (docs/validation_phugoid_gap.csv).
"""

import math
import re
import warnings

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.aircraft.aircraft_file import parse_aircraft  # noqa: E402
from spiralctl.analysis.linear import about_turn  # noqa: E402
from spiralctl.analysis.modes import modes  # noqa: E402
from spiralctl.jsbsim import flight  # noqa: E402
from spiralctl.jsbsim.crosscheck import mode_gaps  # noqa: E402
from spiralctl.jsbsim.importer import import_jsbsim, loader_knows_new_terms  # noqa: E402
from spiralctl.model.trim import trim  # noqa: E402

pytestmark = pytest.mark.skipif(not loader_knows_new_terms(),
                                reason="needs the drag and the new terms in the model")


def pair(name, V, phi_deg, root=None):
    """spiralctl's and JSBSim's speed-free A at JSBSim's free glide, both from `root`."""
    phi = math.radians(phi_deg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim(name, None, V=V, new_terms=True, match_turn=(phi, None), root=root)
        ac = parse_aircraft(r.text, f"<{name}>")
    jm = flight.JSBSimModel(name, 1000.0, root=root)
    jt = flight.jsbsim_trim(jm, V, phi, None)
    As = np.asarray(about_turn(trim(ac, V, phi, jt.gamma), model="speed-free").A, float)
    return As, flight.jsbsim_linearize(jm, jt, speed_free=True), jm, jt


def slow_modes(As, Aj):
    """{name: (JSBSim's eigenvalue, spiralctl's, real-part gap)} of the phugoid and spiral."""
    return {a.name: (a.eigenvalue, b.eigenvalue, gre)
            for a, b, gre, _gim in mode_gaps(modes(Aj), modes(As))
            if b is not None and a.name in ("phugoid", "spiral")}


def test_import_reads_every_jsbsim_model_from_its_root(monkeypatch):
    """import_jsbsim(root=R) trims the turn it matches and measures the idle thrust on R's
    aircraft, not on the bundled one of the same name."""
    roots = []
    real = flight.JSBSimModel

    def spy(*a, **k):
        roots.append(k.get("root"))
        return real(*a, **k)
    monkeypatch.setattr(flight, "JSBSimModel", spy)
    root, keep, n = flight.edited_root("c172p", drop_sideslip_drag=True)
    assert n == 1  # the c172p's CDbeta
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import_jsbsim("c172p", None, V=35.0, new_terms=True, match_turn=(math.radians(40), None),
                      root=root)
    assert len(roots) == 2 and all(r == root for r in roots), roots


def test_edited_root_freezes_the_reynolds_number():
    """Every aero/Re lookup of the J3Cub reads the constant: its pitching-moment and drag
    coefficients no longer change with V at fixed alpha (as bundled, from 25 to 35 m/s,
    by 0.4 % in CD and 17 % in Cm)."""
    def coefs(root, V):
        f = flight.JSBSimModel("J3Cub", 1000.0, root=root).fdm
        f.state(0.05, 0.0, V=V, hold=True)
        return f.coefficients()[[1, 4]]
    assert np.all(np.abs(coefs(None, 25.0) / coefs(None, 35.0) - 1) > [0.003, 0.05])
    root, keep, n = flight.edited_root("J3Cub", frozen={"aero/Re": 3.0e6})
    assert n == 8
    assert coefs(root, 25.0) == pytest.approx(coefs(root, 35.0), rel=1e-9)


def test_c172p_phugoid_gap_is_jsbsim_sideslip_drag():
    """As bundled the c172p's speed-free phugoid is 6.3 % off in its real part; JSBSim
    without its drag 0.17 |beta| (trim sideslip -1.1 deg) is 0.8 % off. Every other
    element of the V' row is JSBSim's within 0.5 % (measured 0.05 %): the imported
    drag's slope in alpha and in V are JSBSim's, and JSBSim's engine-off propulsive
    force is 0 at V - 5, V and V + 5 m/s, as the file's thrust law (T_1 = 0)."""
    As, Aj, jm, jt = pair("c172p", 35.0, 40.0)
    assert math.degrees(jt.beta) < -1.0
    for j in (0, 5, 6, 7):  # alpha, phi, theta, V
        assert As[7, j] == pytest.approx(Aj[7, j], rel=5e-3), j
    assert Aj[7, 1] - As[7, 1] > 1.5  # JSBSim's drag falls as beta rises towards 0
    for V in (30.0, 35.0, 40.0):
        jm.set_trim_state(V, jt.phi, jt.alpha, jt.beta, jt.theta, jt.psi_dot, jt.cmd, 0.0)
        assert jm.fdm.get("forces/fbx-prop-lbs") == 0.0
    assert slow_modes(As, Aj)["phugoid"][2] > 0.04
    root, keep, n = flight.edited_root("c172p", drop_sideslip_drag=True)
    As2, Aj2, _jm, _jt = pair("c172p", 35.0, 40.0, root)
    assert Aj2[7, 1] == pytest.approx(As2[7, 1], rel=0.02)
    assert slow_modes(As2, Aj2)["phugoid"][2] < 0.02


@pytest.mark.slow  # (two imports and trims of the J3Cub, about 5 s)
def test_j3cub_slow_mode_gaps_are_reynolds_number_and_sideslip_drag():
    """As bundled the J3Cub's speed-free spiral is 43 % off and its phugoid's real part
    0.019 1/s (JSBSim +0.0083, slightly unstable); JSBSim's dp'/dV is -0.035 against
    spiralctl's -0.009. With JSBSim's Reynolds number frozen at the trim's and its
    sideslip drag removed: spiral 2.7 %, phugoid 0.0008 1/s apart."""
    As, Aj, jm, jt = pair("J3Cub", 30.0, 30.0)
    g = slow_modes(As, Aj)
    assert g["spiral"][2] > 0.3
    assert abs(g["phugoid"][0].real - g["phugoid"][1].real) > 0.01
    assert Aj[2, 7] < 2 * As[2, 7] < 0
    jm.set_trim_state(30.0, jt.phi, jt.alpha, jt.beta, jt.theta, jt.psi_dot, jt.cmd, 0.0)
    root, keep, n = flight.edited_root("J3Cub", drop_sideslip_drag=True,
                                       frozen={"aero/Re": jm.fdm.get("aero/Re")})
    As2, Aj2, _jm, _jt = pair("J3Cub", 30.0, 30.0, root)
    g2 = slow_modes(As2, Aj2)
    assert g2["spiral"][2] < 0.05
    assert abs(g2["phugoid"][0].real - g2["phugoid"][1].real) < 0.002
    assert Aj2[2, 7] == pytest.approx(As2[2, 7], rel=0.1)


def _limit_warnings(name, V, phi_deg, root=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim(name, None, V=V, new_terms=True,
                          match_turn=(math.radians(phi_deg), None), root=root)
    side = [w for w in r.warnings if w.startswith("aero.CD: JSBSim's drag changes with sideslip")]
    speed = [w for w in r.warnings if "coefficients change with the speed" in w]
    return side, speed, r


def test_import_warns_of_the_sideslip_drag_and_the_speed_dependence_it_cannot_write():
    """The c172p's drag 0.17 |beta| is warned with its one-sided slopes (-0.16 /rad either
    side of the trim's -1.12 deg: the slope along the velocity); its coefficients do not
    change with V, and nothing says they do. The J3Cub's Reynolds-number tables are
    warned, and the warnings go with the features: not for a JSBSim copy without them."""
    side, speed, r = _limit_warnings("c172p", 35.0, 40.0)
    assert len(side) == 1 and not speed
    slopes = [float(x) for x in re.findall(r"dCD/dbeta ([-+.\d]+) /rad below, "
                                           r"([-+.\d]+) /rad above", side[0])[0]]
    assert slopes == pytest.approx([-0.17, -0.17], rel=0.1)
    assert f"# WARNING: {side[0]}" in r.text
    side, speed, _r = _limit_warnings("J3Cub", 30.0, 30.0)
    assert len(side) == 1 and len(speed) == 1 and " Cl -0.00" in speed[0]
    m = flight.JSBSimModel("J3Cub", 1000.0)
    m.fdm.state(0.0, 0.0, V=30.0)
    root, keep, n = flight.edited_root("J3Cub", drop_sideslip_drag=True,
                                       frozen={"aero/Re": m.fdm.get("aero/Re")})
    side, speed, _r = _limit_warnings("J3Cub", 30.0, 30.0, root)
    assert not side and not speed


@pytest.mark.slow  # (two imports and trims of the sgs126, about 3 s)
def test_sgs126_phugoid_gap_is_its_mach_number_tables():
    """The sgs126's phugoid is 5.3 % off as bundled (its drag, aileron and elevator terms are
    tables in Mach number); with the Mach number frozen at the trim's, 0.3 %."""
    As, Aj, jm, jt = pair("sgs126", 25.0, 30.0)
    assert slow_modes(As, Aj)["phugoid"][2] > 0.03
    jm.set_trim_state(25.0, jt.phi, jt.alpha, jt.beta, jt.theta, jt.psi_dot, jt.cmd, 0.0)
    root, keep, n = flight.edited_root("sgs126", frozen={"velocities/mach":
                                                         jm.fdm.get("velocities/mach")})
    assert n == 3
    As2, Aj2, _jm, _jt = pair("sgs126", 25.0, 30.0, root)
    assert slow_modes(As2, Aj2)["phugoid"][2] < 0.01
