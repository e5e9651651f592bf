"""JSBSim import and cross-check, against a real JSBSim (skipped without it).

References that cannot be tuned: the constants written in the bundled
JSBSim files (a derivative the probe must recover to rounding), the rigid
body identity behind the sign of Ixz, the force along the velocity that
must leave alpha-dot, beta-dot and every moment unchanged, and the
mirror image of a symmetric loading.
"""

import math
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

from spiralctl.aircraft.aircraft_file import AERO_NAMES, parse_aircraft
from spiralctl.jsbsim.importer import loader_knows_new_terms

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.jsbsim import crosscheck as cc  # noqa: E402
from spiralctl.jsbsim.fdm import FDM, FT, SLUG, JSBSimError  # noqa: E402
from spiralctl.jsbsim.importer import import_jsbsim  # noqa: E402

#: Does the loader know the terms for asymmetric aircraft yet?
NEW_TERMS = loader_knows_new_terms()
#: c172p with the pilot and a co-pilot of the same weight: symmetric.
SYMMETRIC = {"Pilot": 81.65, "Co-Pilot": 81.65}


def _import(name, **kw):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = import_jsbsim(name, None, new_terms=NEW_TERMS, **kw)
    return r, [str(x.message) for x in w]


@pytest.fixture(scope="module")
def c172p():
    return _import("c172p")


def test_constant_derivatives_recovered(c172p):
    """Terms the c172p file gives as constants, independent of the CG, come back exactly."""
    r, _ = c172p
    f = r.fits
    # c172p.xml: CLadot 1.7, CLq 3.9, CLDe 0.43, CYdr 0.187, ClDa 0.229, Cnda -0.0053.
    for name, want in (("CLadot", 1.7), ("CLq", 3.9), ("CLde", 0.43), ("Cydr", 0.187),
                       ("Clda", 0.229), ("Cnda", -0.0053)):
        assert f[name].coeffs == pytest.approx((want,), abs=2e-6), name
        assert f[name].residual < 1e-6


def test_file_loads_and_notes_every_key(c172p):
    r, _ = c172p
    ac = parse_aircraft(r.text, "c172p.toml")
    for name in AERO_NAMES:
        assert name in ac.notes and "fit residual" in ac.notes[name], name
    assert ac.alpha_stall == pytest.approx(math.radians(16.0), abs=math.radians(0.3))
    assert math.radians(-28.1) < ac.delta_e_min < math.radians(-27.9)


def test_asymmetric_loading_warns_symmetric_does_not(c172p):
    _, warns = c172p
    assert any("Cl0" in w and "aileron" in w for w in warns)  # the pilot sits left
    r, warns = _import("c172p", loading=SYMMETRIC)
    assert not any("asymmetric" in w for w in warns)
    assert abs(r.probe.mass["cg_in"][1]) < 1e-6
    assert np.max(np.abs(r.probe.static["Cl"])) < 1e-6


def test_c172x_store_names_cl0_and_aileron():
    r, warns = _import("c172x")
    asym = [w for w in warns if "asymmetric" in w]
    assert asym and "Cl0" in asym[0] and "deg of aileron" in asym[0]
    # The store is 4.2 in right of the centre line: right wing heavy, Cl0 > 0.
    assert r.probe.mass["cg_in"][1] == pytest.approx(4.23, abs=0.05)
    assert np.polynomial.polynomial.polyval(0.15, r.fits["Cl0"].coeffs) > 0


def test_kink_and_residual_warnings_name_the_key():
    # c172p's Clr table is held flat above alpha = 0.094 rad: over 0..16 deg
    # the kink is inside and a cubic misses it.
    _r, warns = _import("c172p", alpha_range_deg=(0.0, 16.0))
    assert any(w.startswith("aero.Clr: a table kink at alpha = 5.") for w in warns)
    assert any(w.startswith("aero.Clr: the polynomial fit misses") for w in warns)


def test_ixz_convention_from_jsbsim_accelerations():
    """The Ixz written obeys L = Ix p' - Ixy q' - Ixz r', N = Iz r' - Ixz p' - Iyz q'.

    (Ixz = integral of x z dm; JSBSim's own ixz property has the other sign.)
    """
    f = FDM("c172x")
    f.command(0.0, 0.4, 0.3)
    f.state(0.12, 0.05, V=35.0, hold=False)
    g = f.get
    pd, qd, rd = (g(f"accelerations/{a}dot-rad_sec2") for a in "pqr")
    mp = f.mass_properties()
    k = SLUG * FT**2
    Ix, Iz, Ixz, Ixy, Iyz = (mp[n] / k for n in ("Ix", "Iz", "Ixz", "Ixy", "Iyz"))
    assert abs(Ixz) > 5  # c172x: a product of inertia large enough to tell the sign
    L, N = g("moments/l-total-lbsft"), g("moments/n-total-lbsft")
    assert Ix * pd - Ixy * qd - Ixz * rd == pytest.approx(L, rel=1e-4)
    assert Iz * rd - Ixz * pd - Iyz * qd == pytest.approx(N, rel=1e-4)


def test_speed_hold_force_is_along_the_velocity():
    m = cc.JSBSimModel("c172p", 1000.0)
    out = []
    for F in (0.0, 800.0):
        m.set_trim_state(35.0, 0.5, 0.15, 0.03, 0.0, 0.2, (-0.2, 0.1, 0.1), F)
        g = m.fdm.get
        u, v, w = (g(f"velocities/{k}-fps") for k in "uvw")
        ud, vd, wd, pd, qd, rd = m.accelerations()
        V = math.sqrt(u * u + v * v + w * w)
        Vd = (u * ud + v * vd + w * wd) / V
        ad = (u * wd - w * ud) / (u * u + w * w)
        bd = (vd * V - v * Vd) / (V * math.sqrt(u * u + w * w))
        out.append((ad, bd, pd, qd, rd, Vd))
    a, b = np.array(out)
    assert np.allclose(a[:5], b[:5], rtol=1e-6, atol=1e-9)
    dV = (b[5] - a[5]) * FT  # m/s^2
    assert dV == pytest.approx(800.0 / (m.mass * SLUG), rel=1e-3)


@pytest.fixture(scope="module")
def check40(c172p):
    r, _ = c172p
    ac = parse_aircraft(r.text, "c172p.toml")
    return cc.crosscheck(ac, "c172p", 35.0, math.radians(40), None, math.radians(-5), 20.0)


def test_crosscheck_modes_within_10_percent(check40):
    for a, b in cc.match_modes(check40.modes_jsbsim, check40.modes_spiralctl):
        assert b is not None and a.name == b.name
        la, lb = a.eigenvalue, b.eigenvalue
        assert abs(lb.real - la.real) <= 0.1 * abs(la.real), a.name
        assert abs(abs(lb.imag) - abs(la.imag)) <= 0.1 * abs(la.imag) + 1e-12, a.name


def test_crosscheck_peak_bank_and_gamma_min_within_2_deg(check40):
    s = check40.summaries
    held, sp = s["JSBSim, speed held"], s["spiralctl (constant speed)"]
    assert abs(held["bank_max_deg"] - sp["bank_max_deg"]) < 2.0
    assert abs(held["gamma_min_deg"] - sp["gamma_min_deg"]) < 2.0
    assert abs(check40.actual_step - math.radians(-5)) < math.radians(1e-3)
    assert abs(held["V_min"] - 35.0) < 0.05 and abs(held["V_max"] - 35.0) < 0.05
    assert s["JSBSim, speed free"]["V_min"] < 34.0  # the free one slows in the pull


def test_jsbsim_trim_is_an_equilibrium(check40):
    """Flown without a step, the JSBSim trim stays put (residual is not self-reported only)."""
    m = cc.JSBSimModel("c172p", 1000.0)
    jt = cc.jsbsim_trim(m, 35.0, math.radians(40))
    h = cc.fly_jsbsim(m, jt, 0.0, 2.0, hold_speed=False, label="trim")
    assert np.ptp(h.alpha) < math.radians(0.01) and np.ptp(h.phi) < math.radians(0.02)
    assert jt.gamma == pytest.approx(check40.jsbsim_trim.gamma, abs=1e-9)


def test_mirror_turn_symmetric_loading():
    r, _ = _import("c172p", loading=SYMMETRIC)
    m = cc.JSBSimModel("c172p", 1000.0, loading=SYMMETRIC)
    right = cc.jsbsim_trim(m, 35.0, math.radians(30))
    left = cc.jsbsim_trim(m, 35.0, math.radians(-30))
    # The engine is off but the propeller windmills: its torque is the only
    # asymmetry left, so the mirror holds to a small tolerance.
    assert left.alpha == pytest.approx(right.alpha, abs=math.radians(0.05))
    assert left.gamma == pytest.approx(right.gamma, abs=math.radians(0.05))
    assert left.psi_dot == pytest.approx(-right.psi_dot, rel=2e-3)


def test_unknown_aircraft_is_a_one_line_error(tmp_path):
    with pytest.raises(JSBSimError, match="unknown JSBSim aircraft 'c172q'.*c172p"):
        FDM("c172q")
    out = tmp_path / "x.toml"
    p = subprocess.run([sys.executable, "-m", "spiralctl", "import-jsbsim", "nope", "--out",
                        str(out)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stderr.count("\n") == 1
    assert p.stderr.startswith("spiralctl: error: unknown JSBSim aircraft 'nope'")


def test_cli_import_then_eig(tmp_path):
    out = tmp_path / "c172p.toml"
    args = ["import-jsbsim", "c172p", "--out", str(out)] + ([] if NEW_TERMS else
                                                           ["--no-new-terms"])
    p = subprocess.run([sys.executable, "-m", "spiralctl", *args], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "wrote" in p.stdout and "warning: aero.Cl0" in p.stderr
    p = subprocess.run([sys.executable, "-m", "spiralctl", "eig", "--aircraft", str(out),
                        "--gamma", "-10.58", "--json"], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stderr


@pytest.mark.slow  # (two flights in JSBSim and the model, a figure)
def test_cli_crosscheck_json_and_plot(tmp_path):
    import json

    png = tmp_path / "cc.png"
    p = subprocess.run([sys.executable, "-m", "spiralctl", "crosscheck", "--jsbsim", "c172p",
                        "--phi", "-30", "--de", "-4", "--T", "8", "--json", "--plot", str(png)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert set(d["summaries"]) == {"JSBSim, speed held", "JSBSim, speed free",
                                   "spiralctl (constant speed)"}
    assert d["jsbsim_actual_step_deg"] == pytest.approx(-4.0, abs=1e-6)
    assert d["summaries"]["JSBSim, speed held"]["bank_max_deg"] < -30  # a left turn steepens
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(not NEW_TERMS, reason="needs Cl0, Cn0 and Ixz in the model")
@pytest.mark.parametrize("phi", [40.0, -40.0])
def test_c172x_with_its_store_agrees_in_both_turn_directions(phi):
    r, _ = _import("c172x")
    ac = parse_aircraft(r.text, "c172x.toml")
    c = cc.crosscheck(ac, "c172x", 35.0, math.radians(phi), None, math.radians(-5), 20.0)
    held, sp = c.summaries["JSBSim, speed held"], c.summaries["spiralctl (constant speed)"]
    assert abs(held["bank_max_deg"] - sp["bank_max_deg"]) < 2.0
    assert abs(held["gamma_min_deg"] - sp["gamma_min_deg"]) < 2.0
    # The store needs aileron in the trim, and Cl0 gives spiralctl the same.
    assert c.jsbsim_trim.delta_a == pytest.approx(c.turn.delta_a, abs=math.radians(0.5))
    # The FCS's actuators (hysteresis, bias) do not shrink the step: it is held.
    assert abs(c.actual_step - math.radians(-5)) < math.radians(0.01)


def test_c172x_actuators_are_held_at_the_step():
    """c172x's elevator actuator has a hysteresis of 0.05 rad: the servo holds the position."""
    m = cc.JSBSimModel("c172x", 1000.0)
    jt = cc.jsbsim_trim(m, 35.0, math.radians(30))
    h = cc.fly_jsbsim(m, jt, math.radians(-5), 1.0, hold_speed=True, label="x")
    late = h.t > 0.1
    assert np.max(np.abs(h.delta_e[late] - jt.delta_e - math.radians(-5))) < math.radians(0.01)


def test_nonlinear_surface_warns_naming_the_key():
    """The pa28's rolling moment follows the left aileron only, whose travel differs up and down."""
    _r, warns = _import("pa28", V=45.0)
    assert any(w.startswith("aero.Clda: JSBSim is not linear in the surface") for w in warns)
    _r, warns = _import("c172p")
    assert not any("not linear" in w for w in warns)


def test_ixz_warning_names_the_key():
    """Baggage and rear passengers put the c172p's Ixz/Ixx beyond 2 %."""
    load = {"Baggage": 120.0, "Left Passenger": 90.0, "Right Passenger": 90.0}
    r, warns = _import("c172p", loading=load)
    mp = r.probe.mass
    assert abs(mp["Ixz"]) > 0.02 * mp["Ix"]
    assert any(w.startswith("mass.Ixz: Ixz/Ixx = ") for w in warns)
    _r, warns = _import("c172p")
    assert not any(w.startswith("mass.Ixz") for w in warns)


def test_file_carries_the_fitted_alpha_range_and_trims_outside_warn(c172p, tmp_path):
    from spiralctl.aircraft.aircraft_file import AircraftWarning, load_aircraft
    from spiralctl.model.trim import trim

    r, _ = c172p
    lo, hi = r.alpha_range
    assert math.radians(5.0) <= lo < math.radians(6.5) and hi == r.alpha_stall
    f = tmp_path / "c172p.toml"
    f.write_text(r.text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (the asymmetry of the pilot's seat)
        ac = load_aircraft(f)
    assert ac.alpha_data_min == pytest.approx(lo, abs=math.radians(5e-5))  # 4 decimals in deg
    assert ac.alpha_data_max == pytest.approx(hi, abs=math.radians(5e-5))
    assert ac.alpha_data_max == ac.alpha_stall
    # 55 m/s trims near 1 deg (JSBSim: 0.75), below the data; 35 m/s inside
    with pytest.warns(AircraftWarning, match=re.escape(f"{f}: the gliding turn at V = 55 m/s")
                      + r".* trims at alpha = [0-4]\.\d\d deg, outside .*extrapolated"):
        trim(ac, 55.0, math.radians(30), math.radians(-8))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        trim(ac, 35.0, math.radians(30), math.radians(-8))


def test_no_new_terms_leaves_out_every_newer_key():
    """A file for a loader that does not know the newer keys has none of them
    (Ixz, Cy0, Cl0, Cn0 and the data's alpha range) and still loads here."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = import_jsbsim("c172p", None, new_terms=False)
    for k in ("Ixz", "Cy0", "Cl0", "Cn0", "alpha_data_min", "alpha_data_max"):
        assert not re.search(rf"^{k} = ", r.text, re.M), k
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ac = parse_aircraft(r.text, "c172p.toml")
    assert ac.alpha_data_min is None and ac.alpha_data_max is None
