"""Where the speed-free phugoid differs from JSBSim's, by experiment on JSBSim (skipped without it).

spiralctl's speed-free model has a drag due to sideslip, qbar S CD_beta |beta|,
imported from JSBSim, and no coefficient that changes with the speed (its
derivatives are constants). JSBSim's c172p has a drag 0.17 |beta|: imported, its
phugoid is JSBSim's, as it is with that drag removed from a copy of the JSBSim
aircraft (:func:`spiralctl.jsbsim.flight.edited_root`). The J3Cub's
coefficients are tables in the Reynolds number: removing them and its sideslip
drag from a copy, importing and linearising again, must close the gap they
cause; and the imported drag and thrust terms must be JSBSim's where the model
has them (dV'/dalpha, dV'/dbeta, dV'/dV, JSBSim's engine-off propulsive force zero
at every speed, as the file's thrust law). The numbers are measured by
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


def test_c172p_phugoid_matches_jsbsim_with_its_sideslip_drag():
    """With JSBSim's drag 0.17 |beta| imported (aero.CD_beta) the c172p's speed-free
    phugoid is 0.3 % off in its real part (6.3 % without the term); dV'/dbeta at the
    trim sideslip of -1.1 deg is JSBSim's within 2 % (8.62 against 8.53 m/s^2/rad,
    6.44 without the term). Every other element of the V' row is JSBSim's within 0.5 %
    (measured 0.05 %): the imported drag's slope in alpha and in V are JSBSim's, and
    JSBSim's engine-off propulsive force is 0 at V - 5, V and V + 5 m/s, as the file's
    thrust law (T_1 = 0). JSBSim without that drag imports CD_beta = 0 and stays within
    2 % (0.8 % measured)."""
    As, Aj, jm, jt = pair("c172p", 35.0, 40.0)
    assert math.degrees(jt.beta) < -1.0
    for j in (0, 5, 6, 7):  # alpha, phi, theta, V
        assert As[7, j] == pytest.approx(Aj[7, j], rel=5e-3), j
    assert As[7, 1] == pytest.approx(Aj[7, 1], rel=0.02)
    for V in (30.0, 35.0, 40.0):
        jm.set_trim_state(V, jt.phi, jt.alpha, jt.beta, jt.theta, jt.psi_dot, jt.cmd, 0.0)
        assert jm.fdm.get("forces/fbx-prop-lbs") == 0.0
    assert slow_modes(As, Aj)["phugoid"][2] < 0.01
    root, keep, n = flight.edited_root("c172p", drop_sideslip_drag=True)
    As2, Aj2, _jm, _jt = pair("c172p", 35.0, 40.0, root)
    assert Aj2[7, 1] == pytest.approx(As2[7, 1], rel=0.02)
    assert Aj[7, 1] - Aj2[7, 1] > 1.5  # JSBSim's drag falls as beta rises towards 0
    assert slow_modes(As2, Aj2)["phugoid"][2] < 0.02


@pytest.mark.slow  # (three imports and trims of the J3Cub, about 8 s)
def test_j3cub_slow_mode_gaps_are_reynolds_number():
    """As bundled the J3Cub's speed-free spiral is 41.5 % off and its phugoid's real part
    0.0136 1/s (JSBSim +0.0083, slightly unstable); JSBSim's dp'/dV is -0.035 against
    spiralctl's -0.009. With JSBSim's Reynolds number frozen at the trim's (its sideslip
    drag imported): spiral 1.9 %, phugoid 0.00002 1/s apart; with that drag removed from
    JSBSim as well: spiral 2.7 %, phugoid 0.0008 1/s apart."""
    As, Aj, jm, jt = pair("J3Cub", 30.0, 30.0)
    g = slow_modes(As, Aj)
    assert g["spiral"][2] > 0.3
    assert abs(g["phugoid"][0].real - g["phugoid"][1].real) > 0.01
    assert Aj[2, 7] < 2 * As[2, 7] < 0
    jm.set_trim_state(30.0, jt.phi, jt.alpha, jt.beta, jt.theta, jt.psi_dot, jt.cmd, 0.0)
    re = jm.fdm.get("aero/Re")
    root, keep, n = flight.edited_root("J3Cub", frozen={"aero/Re": re})
    As1, Aj1, _jm, _jt = pair("J3Cub", 30.0, 30.0, root)
    g1 = slow_modes(As1, Aj1)
    assert g1["spiral"][2] < 0.03
    assert abs(g1["phugoid"][0].real - g1["phugoid"][1].real) < 2e-4
    root, keep, n = flight.edited_root("J3Cub", drop_sideslip_drag=True,
                                       frozen={"aero/Re": re})
    As2, Aj2, _jm, _jt = pair("J3Cub", 30.0, 30.0, root)
    g2 = slow_modes(As2, Aj2)
    assert g2["spiral"][2] < 0.05
    assert abs(g2["phugoid"][0].real - g2["phugoid"][1].real) < 0.002
    assert Aj2[2, 7] == pytest.approx(As2[2, 7], rel=0.1)


def _imported(name, V, phi_deg, root=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim(name, None, V=V, new_terms=True,
                          match_turn=(math.radians(phi_deg), None), root=root)
    speed = [w for w in r.warnings if "coefficients change with the speed" in w]
    return parse_aircraft(r.text, f"<{name}>"), speed, r


def _note_slopes(ac):
    return [float(x) for x in re.findall(r"([-+.\d]+) /rad below, ([-+.\d]+) /rad above",
                                         ac.notes["CD_beta"])[0]]


def test_import_writes_the_sideslip_drag_and_warns_of_the_speed_dependence():
    """The c172p's drag 0.17 |beta| is imported as CD_beta (0.1692 measured at the matched
    turn), its note giving JSBSim's one-sided slopes at beta = 0 (-0.1796, +0.1588: the
    corner, and a smooth slope -0.0104 of the turn's rates and surfaces on both sides)
    and no warning of it; its coefficients do not change with V, and
    nothing says they do. The J3Cub's table in beta is imported (0.192 near zero) and
    its Reynolds-number tables are warned; a JSBSim copy without either has CD_beta 0
    and no warning."""
    ac, speed, r = _imported("c172p", 35.0, 40.0)
    assert ac.drag_beta == pytest.approx(0.17, rel=0.01) and not speed
    down, up = _note_slopes(ac)
    assert (up - down) / 2 == pytest.approx(ac.drag_beta, rel=1e-3)
    assert abs(up + down) / 2 < 0.1 * ac.drag_beta
    assert "matched turn's alpha" in ac.notes["CD_beta"]
    assert not any("sideslip" in w and w.startswith("aero.CD:") for w in r.warnings)
    ac, speed, _r = _imported("J3Cub", 30.0, 30.0)
    assert ac.drag_beta == pytest.approx(0.19, rel=0.03)
    assert len(speed) == 1 and " Cl -0.00" in speed[0]
    m = flight.JSBSimModel("J3Cub", 1000.0)
    m.fdm.state(0.0, 0.0, V=30.0)
    root, keep, n = flight.edited_root("J3Cub", drop_sideslip_drag=True,
                                       frozen={"aero/Re": m.fdm.get("aero/Re")})
    ac, speed, _r = _imported("J3Cub", 30.0, 30.0, root)
    assert ac.drag_beta == 0.0 and not speed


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
