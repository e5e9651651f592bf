"""The speed-free model: generated file, derivation, t = 0 identity, energy, phugoid, symmetry."""

import dataclasses
import math

import numpy as np
import pytest

from spiralctl.aircraft.aircraft_file import parse_aircraft, default_aircraft_path
from spiralctl.analysis.modes import mode_table, phugoid_periods
from spiralctl.analysis.simulate import simulate
from spiralctl.errors import AircraftFileError, InputError
from spiralctl.model import numeric as model, flight as models, symbolic
from spiralctl.model.trim import speed_free_turn, trim, trim_power_off, trim_speed_free

from model_checks import assert_jacobians_are_central_differences, mirrored_speed_free_responses

F = models.SPEED_FREE
DE = math.radians(-5.0)


@pytest.mark.slow  # (a whole derivation; the scalar module's check stays quick)
def test_generated_free_module_is_what_the_model_gives():
    assert symbolic.GENERATED_FREE.read_text() == symbolic.generate_free()


def test_generated_scalar_free_module_is_what_the_model_gives(ac, fig4):
    """The scalar form (for a compiled kernel) is current and equals the numpy form."""
    from spiralctl.model import generated_scalar_free as gs

    assert symbolic.GENERATED_SCALAR_FREE.read_text() == symbolic.generate_scalar_free()
    sft = speed_free_turn(fig4)
    P = F.params(ac, sft.thrust_law)
    assert gs.N_PARAMS == P.size
    rng = np.random.default_rng(6)
    for _ in range(5):
        x = F.quaternion_state(_random_states(rng, 1)[:, 0], 0.3)
        u = np.radians(rng.uniform(-10, 10, 3))
        np.testing.assert_allclose(gs.rhs_q(x, u, P), F.rhs_q(x, u, None, P), rtol=1e-13,
                                   atol=1e-13)
        np.testing.assert_allclose(gs.outputs_q(x, u, P),
                                   F.outputs_q(x, u, None, P)[[0, 1, 2, 4, 5]],
                                   rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(gs.ned_q(x), F.ned_q(x), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(gs.rhs_outputs_q(x, u, P),
                                   np.r_[gs.rhs_q(x, u, P), gs.outputs_q(x, u, P)[:3]],
                                   rtol=1e-12, atol=1e-13)


def test_body_axis_derivation_reduces_to_the_paper_at_constant_speed():
    """alpha', beta', V' from u, v, w equal the model's; with V' = 0 beta' is Eq. (2)."""
    import sympy as sp

    d = symbolic.body_axis_derivation()
    for derived, written in zip(d["derived"], d["model"]):
        assert sp.simplify(derived - written) == 0
    alpha_d, beta_d, Vd = d["model"]
    assert sp.simplify(alpha_d - d["paper"][0]) == 0  # Eq. (1) unchanged, any V'
    s = d["symbols"]
    # beta' differs from Eq. (2) by exactly -tan(beta) V'/V ...
    assert sp.simplify(beta_d - d["paper"][1] + sp.tan(s["beta"]) * Vd / s["V"]) == 0
    # ... and alpha' does not depend on the along-path force F at all.
    assert sp.diff(d["derived"][0], s["F"]) == 0


def _random_states(rng, n):
    lo = np.radians([-5, -10, -40, -20, -40, -70, -60])
    hi = np.radians([18, 10, 40, 20, 40, 70, 60])
    X = lo[:, None] + (hi - lo)[:, None] * rng.random((7, n))
    return np.vstack([X, rng.uniform(25, 70, n)])


def test_rows_equal_the_constant_speed_model_but_beta_dot(ac):
    """At any state: alpha', p', q', r', phi', theta' are Eqs. (1), (3)-(7) at the
    state's V; beta' is Eq. (2) - tan(beta) V'/V."""
    rng = np.random.default_rng(3)
    X = _random_states(rng, 200)
    U = np.radians(rng.uniform(-15, 15, (3, 200)))
    P = F.params(ac, models.ThrustLaw("trim", 400.0, -3.0))
    f = F.rhs(X, U, None, P)
    fc = model.rhs(X[:7], U, X[7], ac)
    rows = [0, 2, 3, 4, 5, 6]
    np.testing.assert_allclose(f[rows], fc[rows], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(f[1], fc[1] - np.tan(X[1]) * f[7] / X[7], rtol=1e-12, atol=1e-13)
    # V' by hand: ((T - D) cos b + Y sin b)/m - g sin(gamma)
    gamma, _gd, _n, cy = model.outputs(X[:7], U, X[7], ac)
    qS = 0.5 * ac.rho * X[7] ** 2 * ac.S
    D = qS * np.polynomial.polynomial.polyval(X[0], ac.drag)
    T = 400.0 - 3.0 * X[7]
    want = ((T - D) * np.cos(X[1]) + qS * cy * np.sin(X[1])) / ac.m - ac.g * np.sin(gamma)
    np.testing.assert_allclose(f[7], want, rtol=1e-12, atol=1e-12)


def test_quaternion_form_equals_euler_form(ac):
    rng = np.random.default_rng(4)
    X = _random_states(rng, 50)
    U = np.radians(rng.uniform(-15, 15, (3, 50)))
    P = F.params(ac, models.ThrustLaw("trim", -300.0))
    fe = F.rhs(X, U, None, P)
    xq = F.quaternion_state(X, 0.4)
    fq = F.rhs_q(xq, U, None, P)
    np.testing.assert_allclose(fq[:5], fe[:5], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fq[9], fe[7], rtol=1e-12, atol=1e-12)


def test_jacobians_match_central_differences(fig4, ac):
    sft = speed_free_turn(fig4)
    P = F.params(ac, sft.thrust_law)
    assert_jacobians_are_central_differences(F, sft.x, fig4.u, None, P, inputs=False)


@pytest.mark.parametrize("case", [(35, 40, -11.5), (35, 40, -0.5), (30, 20, -6.0), (45, -30, -3)])
def test_identical_derivatives_at_t0_with_thrust_at_trim(ac, case):
    """From the same trim, with thrust at its trim value: V' = 0 and every other
    derivative equals the constant-speed one (with and without the elevator step)."""
    from spiralctl.analysis.compare_models import derivatives_at_trim

    V, ph, g = case
    sft = trim_speed_free(ac, V, math.radians(ph), math.radians(g))
    for step in (0.0, DE):
        fc, ff = derivatives_at_trim(sft, step)
        assert abs(ff[9]) < 1e-12
        np.testing.assert_allclose(ff[:9], fc, rtol=0, atol=1e-12)
    # The thrust: T = D + m g sin(gamma) / cos(beta) (C_y = 0 at the trim, Eq. 10).
    want = sft.drag + ac.m * ac.g * math.sin(sft.gamma) / math.cos(sft.beta)
    assert sft.thrust == pytest.approx(want, rel=1e-10)


def test_fig4_glide_needs_a_drag_device(ac, fig4):
    sft = speed_free_turn(fig4)
    assert sft.needs_drag_device and sft.thrust < -500
    p = trim_power_off(ac, 35.0, math.radians(40))
    assert not p.needs_drag_device and abs(p.thrust) < 1e-6
    assert p.gamma > fig4.gamma  # the natural glide is shallower than -11.5 deg


def test_power_off_glide_balances_drag_with_weight(ac):
    """Wings level, idle thrust 0: sin(gamma) = -D / (m g) and L = m g cos(gamma)."""
    p = trim_power_off(ac, 35.0, 0.0)
    assert math.sin(p.gamma) == pytest.approx(-p.drag / (ac.m * ac.g), rel=1e-9)
    assert p.load_factor == pytest.approx(math.cos(p.gamma), rel=1e-6)


def _no_drag_no_side_force(ac):
    ac = ac.with_derivatives(Cyb=0.0, Cyp=0.0, Cyr=0.0, Cydr=0.0, Cy0=0.0)
    return dataclasses.replace(ac, drag=(0.0,), idle_thrust=0.0)


def test_energy_is_conserved_without_thrust_drag_and_side_force(ac):
    """Lift is normal to the path: with T = D = Y = 0, V^2/2 + g h is constant
    (to 1e-8 relative over 60 s; h integrated with the state)."""
    a = _no_drag_no_side_force(ac)
    # Start from the nominal aircraft's trim (without C_y the coordinated-turn
    # condition, Eq. 10, is void); it need not be an equilibrium here.
    t = dataclasses.replace(trim(ac, 35.0, math.radians(10), 0.0), aircraft=a)
    r = simulate(t, math.radians(-2), 60.0, model="speed-free", thrust="idle", dt=0.1,
                 rtol=1e-11, atol=1e-12)
    assert r.status == "completed" and r.t[-1] == pytest.approx(60.0)
    assert np.ptp(r.V) > 2.0  # the speed does change (a phugoid)
    E = 0.5 * r.V**2 + a.g * r.position[2]
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-8


def test_side_force_power_accounts_for_the_energy_change(ac):
    """With the side force back on (drag and thrust still 0), d(V^2/2 + g h)/dt =
    V Y sin(beta) / m: the model's V' is exactly the power balance."""
    a = dataclasses.replace(ac, drag=(0.0,))
    rng = np.random.default_rng(5)
    X = _random_states(rng, 40)
    U = np.radians(rng.uniform(-10, 10, (3, 40)))
    P = F.params(a, (0.0, 0.0))
    Vd = F.rhs(X, U, None, P)[7]
    gamma, _gd, _n, cy = model.outputs(X[:7], U, X[7], a)
    hd = X[7] * np.sin(gamma)
    Y = 0.5 * a.rho * X[7] ** 2 * a.S * cy
    np.testing.assert_allclose(X[7] * Vd + a.g * hd, X[7] * Y * np.sin(X[1]) / a.m,
                               rtol=1e-10, atol=1e-9)


def test_phugoid_period(ac):
    """Wings level, power off: the phugoid is named; with the pitch-rate lift terms
    (CLq, Cmq) removed its period is Lanchester's 2 pi V / (g sqrt 2) within 1 %;
    with them it is the pitch-rate-corrected estimate within 1 % (about 12 % above
    Lanchester's for this aircraft: measured, see docs/speed_free.rst)."""
    for V in (30.0, 35.0, 50.0):
        p = trim_power_off(ac, V, 0.0)
        mt = mode_table(p, "speed-free")
        assert "phugoid" in mt and mt["phugoid"].oscillatory
        T_l, T_c = phugoid_periods(p)
        assert T_l == pytest.approx(2 * math.pi * V / (ac.g * math.sqrt(2)))
        assert mt["phugoid"].period == pytest.approx(T_c, rel=0.01)
        bare = ac.with_derivatives(CLq=0.0, Cmq=0.0)
        pb = trim_power_off(bare, V, 0.0)
        assert mode_table(pb, "speed-free")["phugoid"].period == pytest.approx(T_l, rel=0.01)


def test_mode_tables_of_both_models(fig4):
    c = mode_table(fig4)
    f = mode_table(fig4, "speed-free")
    assert "phugoid" not in c and "phugoid" in f
    assert f.Cs == c.Cs and math.isfinite(f.separation) and math.isfinite(c.separation)
    assert len(f.eigenvalues) == 8
    # The fast modes hardly move when the speed is freed.
    for name in ("short period", "roll subsidence", "Dutch roll"):
        assert f[name].eigenvalue == pytest.approx(c[name].eigenvalue, rel=0.05)


def test_mirror_bank_mirrors_the_speed_free_response(ac):
    """Symmetric aircraft: the response from -phi is the mirror of that from +phi;
    the speed history is the same."""
    mirrored_speed_free_responses(ac, DE)


def test_fig4_on_both_models(fig4):
    from spiralctl.analysis.compare_models import compare_models

    c = compare_models(fig4, DE, 20.0)
    assert c.derivative_mismatch < 1e-12
    assert c.constant.V.min() == c.constant.V.max() == 35.0
    assert c.free.V.min() < 34 and c.free.V.max() > 36  # the speed swings
    assert c.t_depart is not None and 0 < c.t_depart < 20
    # gamma stays together until then
    n = np.searchsorted(c.free.t, c.t_depart)
    assert np.max(np.abs(c.free.gamma[:n] - c.constant.gamma[:n])) <= math.radians(2)
    assert not c.free.overspeed and not c.free.overstress


def test_overspeed_and_overstress_flags(ac, fig4):
    low = dataclasses.replace(ac, V_NE=36.0, n_limit=1.5)
    t = dataclasses.replace(fig4, aircraft=low)
    r = simulate(t, DE, 10.0, model="speed-free")
    assert r.overspeed and r.overstress
    assert r.V.max() > 36.0 and r.load_factor.max() > 1.5


def test_no_drag_model_is_an_error(ac, fig4):
    a = dataclasses.replace(ac, drag=None)
    with pytest.raises(InputError, match="drag model"):
        trim_speed_free(a, 35.0, 0.5, -0.1)
    with pytest.raises(InputError, match="unknown model"):
        models.get_model("speed_fre")
    assert models.get_model("speed_free") is F and models.get_model(None).name == "constant-speed"


def _with(text_old, text_new):
    src = default_aircraft_path().read_text()
    assert text_old in src
    return src.replace(text_old, text_new)


def test_drag_and_propulsion_data():
    a = parse_aircraft(_with('CD0 = 0.03\nspan_efficiency = 0.8', 'CD = [0.03, 0.0, 1.2]'))
    assert a.drag == (0.03, 0.0, 1.2)
    a = parse_aircraft(_with('span_efficiency = 0.8', 'induced_drag_factor = 0.05'))
    cl0, cla = 0.2, 5.1
    assert a.drag == pytest.approx((0.03 + 0.05 * cl0**2, 2 * 0.05 * cl0 * cla, 0.05 * cla**2))
    a = parse_aircraft(_with('V_NE = "163 knot"', 'V_NE = "300 km/h"'))
    assert a.V_NE == pytest.approx(300 / 3.6)
    for old, new, msg in (
            ('CD0 = 0.03', 'CD0 = 0.03\nCD = 0.04', "not both"),
            ('span_efficiency = 0.8', 'span_efficiency = -1', "span_efficiency"),
            ('thrust = "trim"', 'thrust = "full"', "propulsion.thrust"),
            ('thrust = "trim"', 'thrust = "trim"\nthrottle = 1', "unknown key"),
            ('n_limit = 3.8', 'n_limit = 0.5', "n_limit"),
            ('V_NE = "163 knot"', 'V_NE = "163 kg"', "V_NE")):
        with pytest.raises(AircraftFileError, match=msg):
            parse_aircraft(_with(old, new))


def _cli(*args):
    """The command line in a forked child (tests/forked.py), as a completed process."""
    from types import SimpleNamespace

    from forked import run_forked

    code, out, err = run_forked(list(args))
    return SimpleNamespace(returncode=code, stdout=out, stderr=err)


def test_cli_simulate_speed_free():
    p = _cli("simulate", "--model", "speed-free", "--V", "35", "--phi", "40", "--gamma", "-11.5")
    assert p.returncode == 0, p.stderr
    for word in ("V min", "V max", "load factor max", "overspeed", "overstress",
                 "leaves constant speed", "Eq. (21)", "NEEDS A DRAG DEVICE"):
        assert word in p.stdout


def _main(capsys, *args):
    from spiralctl.cli import main

    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_simulate_speed_free_json(capsys):
    import json

    code, out, _err = _main(capsys, "simulate", "--model", "speed-free", "--json")
    d = json.loads(out)
    assert code == 0 and d["model"] == "speed-free" and d["V_min_m_s"] < 35 < d["V_max_m_s"]
    assert d["derivative_mismatch_t0"] < 1e-12 and d["t_depart_constant_speed_s"] > 0
    assert set(d["verdicts"]) == {"eq21", "sustained"}
    assert d["constant_speed"]["V_min_m_s"] == d["constant_speed"]["V_max_m_s"] == 35.0


@pytest.mark.parametrize("args, msg", [
    (("trim", "--model", "speedfree"), "invalid choice"),
    (("trim", "--power-off"), "--power-off needs --model speed-free"),
    (("simulate", "--thrust", "max"), "--thrust needs --model speed-free"),
    (("trim", "--model", "speed-free", "--de", "-5"), "not yet supported"),
])
def test_cli_model_errors_are_one_line(capsys, args, msg):
    code, out, err = _main(capsys, *args)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("spiralctl: error:") and msg in lines[0]


def test_cli_map_speed_free_names_its_model(capsys):
    code, out, err = _main(capsys, "map", "--model", "speed-free", "--V", "35", "--phi", "10",
                           "--gamma", "-5", "--no-progress")
    assert code == 0, err
    assert "1 cells (V = 35 m/s, T = 20 s, speed-free model), criterion eq21:" in out
    code, out, err = _main(capsys, "map", "--V", "35", "--phi", "10", "--gamma", "-5",
                           "--no-progress")
    assert code == 0 and "speed-free" not in out


def test_cli_trim_power_off_and_eig(capsys):
    code, out, err = _main(capsys, "trim", "--model", "speed-free", "--power-off", "--phi", "0")
    assert code == 0, err
    assert "power-off glide" in out and "DRAG DEVICE" not in out
    code, out, err = _main(capsys, "eig", "--model", "speed-free", "--phi", "0", "--gamma", "-5")
    assert code == 0 and "phugoid" in out


def test_batch_params_trim_every_cell(ac):
    """The batch engine's per-cell parameters: V' = 0 at each cell's trim, and the
    columns equal the scalar trims' parameter vectors."""
    cells = [(30.0, 10.0, -5.0), (35.0, 40.0, -11.5), (40.0, -25.0, -2.0)]
    turns = [trim(ac, V, math.radians(p), math.radians(g)) for V, p, g in cells]
    X = np.stack([t.x for t in turns], axis=1)
    U = np.stack([t.u for t in turns], axis=1)
    Vs = np.array([c[0] for c in cells])
    P = models.batch_params(ac, X, U, Vs)
    assert P.shape == (len(models.FREE_PARAM_NAMES), 3)
    f = F.rhs_q(F.quaternion_state(np.vstack([X, Vs])), U, None, P)
    assert np.max(np.abs(f[9])) < 1e-12
    for j, t in enumerate(turns):
        np.testing.assert_allclose(P[:, j], F.params(ac, speed_free_turn(t).thrust_law),
                                   rtol=1e-12, atol=1e-9)


def test_cli_compare_linear_and_recover_take_the_model(capsys):
    import json

    code, out, err = _main(capsys, "compare-linear", "--model", "speed-free", "--T", "10",
                           "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["model"] == "speed-free" and d["t_end_s"] == pytest.approx(10.0)
    code, out, err = _main(capsys, "recover", "--model", "speed-free", "--T", "10")
    assert code == 0, err
    assert "V min / max" in out and "overspeed / overstress" in out
