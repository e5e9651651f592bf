"""The speed-free model's drag due to sideslip, CD_beta |beta|: the equations, the exact
Jacobian (off beta = 0 and at it), python-control's linearisation, mirror symmetry,
and the aircraft file's key."""

import dataclasses
import math

import control
import numpy as np
import pytest

from spiralctl.aircraft.aircraft_file import (AircraftFileError, DRAG_BETA_MAX,
                                              default_aircraft_path, parse_aircraft)
from spiralctl.analysis.linear import about_turn, nonlinear_system
from spiralctl.analysis.simulate import simulate
from spiralctl.model import flight as models, numeric as model, symbolic
from spiralctl.model.trim import speed_free_turn, trim

from model_checks import assert_jacobians_are_central_differences, mirrored_speed_free_responses

F = models.SPEED_FREE
CD_BETA = 0.17  # JSBSim's Cessnas


@pytest.fixture(scope="module")
def acb(ac):
    return dataclasses.replace(ac, drag_beta=CD_BETA)


def _states(rng, n, beta_min=0.0):
    """Random Euler states (alpha ... theta, V) with |beta| >= beta_min [rad]."""
    lo = np.radians([-5, -10, -40, -20, -40, -70, -60])
    hi = np.radians([18, 10, 40, 20, 40, 70, 60])
    X = lo[:, None] + (hi - lo)[:, None] * rng.random((7, n))
    b = np.abs(X[1])
    X[1] = np.sign(X[1]) * np.maximum(b, beta_min)
    return np.vstack([X, rng.uniform(25, 70, n)])


def test_parameter_sits_before_the_thrust(ac, acb):
    """CD_beta follows CD_0..CD_3; the thrust law stays last (read as P[-2], P[-1])."""
    names = models.FREE_PARAM_NAMES
    assert names[-3:] == ("CD_beta", "T_0", "T_1")
    assert names == symbolic.FREE_PARAM_NAMES
    assert ac.drag_beta == 0.0
    P = F.params(acb, models.ThrustLaw("trim", 400.0, -3.0))
    assert P[names.index("CD_beta")] == CD_BETA and list(P[-2:]) == [400.0, -3.0]


def test_speed_row_carries_the_sideslip_drag(ac, acb):
    """V' = ((T - D) cos b + Y sin b)/m - g sin(gamma) with D = qbar S (CD(alpha) +
    CD_beta |beta|), at any state on either side of beta = 0; the other rows do not
    change."""
    rng = np.random.default_rng(11)
    X = _states(rng, 300)
    U = np.radians(rng.uniform(-15, 15, (3, 300)))
    law = models.ThrustLaw("trim", 400.0, -3.0)
    f = F.rhs(X, U, None, F.params(acb, law))
    f0 = F.rhs(X, U, None, F.params(ac, law))
    gamma, _gd, _n, cy = model.outputs(X[:7], U, X[7], ac)
    qS = 0.5 * ac.rho * X[7] ** 2 * ac.S
    D = qS * (np.polynomial.polynomial.polyval(X[0], ac.drag) + CD_BETA * np.abs(X[1]))
    T = 400.0 - 3.0 * X[7]
    want = ((T - D) * np.cos(X[1]) + qS * cy * np.sin(X[1])) / ac.m - ac.g * np.sin(gamma)
    np.testing.assert_allclose(f[7], want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f[[0, 2, 3, 4, 5, 6]], f0[[0, 2, 3, 4, 5, 6]], rtol=0, atol=0)
    # beta' = Eq. (2) - tan(beta) V'/V: the drag reaches it through V' alone.
    np.testing.assert_allclose(f[1] - f0[1], -np.tan(X[1]) * (f[7] - f0[7]) / X[7],
                               rtol=1e-9, atol=1e-13)
    # The drag output is the same D.
    xq = F.quaternion_state(X, 0.3)
    np.testing.assert_allclose(F.outputs_q(xq, U, None, F.params(acb, law))[5], D, rtol=1e-12)


def test_jacobians_match_central_differences_off_zero_sideslip(acb):
    """With CD_beta != 0, at random states with |beta| >= 0.5 deg (the difference steps do
    not cross the corner at 0) and at the Fig. 4 turn (beta -0.56 deg)."""
    rng = np.random.default_rng(12)
    X = _states(rng, 12, beta_min=math.radians(0.5))
    U = np.radians(rng.uniform(-10, 10, (3, 12)))
    P = F.params(acb, models.ThrustLaw("trim", 300.0, -2.0))
    sft = speed_free_turn(trim(acb, 35.0, math.radians(40), math.radians(-11.5)))
    cases = [(X[:, i], U[:, i], P) for i in range(12)]
    cases.append((sft.x, sft.u, F.params(acb, sft.thrust_law)))
    assert abs(sft.x[1]) > math.radians(0.5)
    for x, u, Pc in cases:
        assert_jacobians_are_central_differences(F, x, u, None, Pc)


def test_jacobian_at_zero_sideslip_is_the_central_difference(ac, acb):
    """At beta = 0 the Jacobian takes d|beta|/dbeta = 0: the central difference (the mean
    of the one-sided slopes), so A there is A without the term; the one-sided
    differences of V' straddle it by -+ qbar S CD_beta / m."""
    t = trim(ac, 35.0, 0.0, math.radians(-6.0))  # wings level: beta = 0 exactly
    sft = speed_free_turn(t)
    x, u = sft.x.copy(), sft.u
    x[1] = 0.0
    law = sft.thrust_law
    Pb, P0 = F.params(acb, law), F.params(ac, law)
    A, _ = F.jacobians(x, u, None, Pb)
    A0, _ = F.jacobians(x, u, None, P0)
    np.testing.assert_array_equal(A, A0)
    h = 1e-7
    e = np.zeros(8)
    e[1] = h
    up = (F.rhs(x + e, u, None, Pb) - F.rhs(x, u, None, Pb)) / h
    down = (F.rhs(x, u, None, Pb) - F.rhs(x - e, u, None, Pb)) / h
    np.testing.assert_allclose((up + down) / 2, A[:, 1], rtol=1e-5, atol=1e-6)
    kink = 0.5 * ac.rho * x[7] ** 2 * ac.S * CD_BETA / ac.m
    assert (down[7] - up[7]) / 2 == pytest.approx(kink, rel=1e-5)
    # The wings-level linear model stays decoupled: V' does not depend on the lateral states.
    assert np.all(A[7, [1, 2, 4, 5]] == 0.0)


def test_jacobian_within_round_off_of_zero_sideslip_is_the_one_at_zero(ac, acb):
    """A symmetric aircraft trims at beta = 0 only to round-off (1e-16 rad): there, as
    within BETA_CORNER, the Jacobian is that of beta = 0, not one side's; beyond it
    (1e-6 rad, far below any real trim's sideslip) it is the exact one-sided slope."""
    from spiralctl.model import generated_free as gf

    assert gf.BETA_CORNER == symbolic.BETA_CORNER
    sft = speed_free_turn(trim(ac, 35.0, 0.0, math.radians(-6.0)))
    x, u = sft.x.copy(), sft.u
    Pb = F.params(acb, sft.thrust_law)
    x[1] = 0.0
    A0, _ = F.jacobians(x, u, None, Pb)
    kink = 0.5 * ac.rho * x[7] ** 2 * ac.S * CD_BETA / ac.m
    P0 = F.params(ac, sft.thrust_law)
    # (the corner adds nothing; the term itself, CD_beta |beta|, moves dV'/dV by 1e-9)
    for b in (1e-16, -1e-16, 0.5 * symbolic.BETA_CORNER):
        x[1] = b
        np.testing.assert_allclose(F.jacobians(x, u, None, Pb)[0],
                                   F.jacobians(x, u, None, P0)[0], rtol=1e-8, atol=1e-15)
    for b in (1e-6, -1e-6):
        x[1] = b
        A, _ = F.jacobians(x, u, None, Pb)
        assert A[7, 1] - A0[7, 1] == pytest.approx(-math.copysign(kink, b), rel=1e-5)
    assert list(gf.corner_sign(np.array([-1.0, -1e-12, 0.0, 1e-12, 1.0]))) == [-1, 0, 0, 0, 1]


def test_control_linearize_agrees_with_the_exact_jacobian(acb):
    """python-control's forward-difference linearisation of the speed-free nlsys (eps 1e-6,
    far from the corner: beta -0.56 deg) agrees with about_turn's exact A, B."""
    t = trim(acb, 35.0, math.radians(40), math.radians(-11.5))
    sft = speed_free_turn(t)
    lm = about_turn(t, model="speed-free")
    sys = nonlinear_system(acb, 35.0, model="speed-free", thrust_law=sft.thrust_law)
    lin6 = control.linearize(sys, sft.x, sft.u)
    lin7 = control.linearize(sys, sft.x, sft.u, eps=1e-7)
    # (forward differences: the largest error is dV'/dalpha's, 1.7e-5, from the drag
    # polar's curvature; it shrinks tenfold with eps, so it is the difference's error)
    e6 = np.max(np.abs(lin6.A - lm.A))
    assert e6 < 5e-5
    assert np.max(np.abs(lin7.A - lm.A)) < e6 / 5
    assert np.max(np.abs(lin6.B - lm.B)) < 1e-8
    # The term is in both: without it the V' row's beta entry is another number.
    lm0 = about_turn(trim(dataclasses.replace(acb, drag_beta=0.0), 35.0, math.radians(40),
                          math.radians(-11.5)), model="speed-free")
    assert abs(lm.A[7, 1] - lm0.A[7, 1]) > 1.0


def test_mirror_bank_mirrors_the_response_with_sideslip_drag(acb):
    """Symmetric aircraft with CD_beta != 0: the response from -phi mirrors that from +phi
    (beta changes sign, |beta| and the drag do not); the speed history is the same."""
    de = math.radians(-5.0)
    a, rp, _rm = mirrored_speed_free_responses(acb, de)
    # ... and the term acts: the speed history differs from the one without it.
    r0 = simulate(trim(dataclasses.replace(a, drag_beta=0.0), 35.0, math.radians(40),
                       math.radians(-11.5)), de, 10.0, model="speed-free")
    assert r0.t[-1] == rp.t[-1] and abs(r0.V[-1] - rp.V[-1]) > 1e-3


def _file(aero_line):
    text = default_aircraft_path().read_text()
    assert "\n[aero]\n" in text
    return text.replace("\n[aero]\n", f"\n[aero]\n{aero_line}\n", 1)


def test_aircraft_file_key():
    """aero.CD_beta is read per rad; absent it is 0."""
    ac = parse_aircraft(_file("CD_beta = 0.17"), "<t>")
    assert ac.drag_beta == 0.17
    assert F.params(ac)[models.FREE_PARAM_NAMES.index("CD_beta")] == 0.17
    assert parse_aircraft(default_aircraft_path().read_text(), "<t>").drag_beta == 0.0


@pytest.mark.parametrize("value, msg", [
    ("-0.1", r"aero\.CD_beta: must be >= 0"),
    ('"0.17 deg"', r"aero\.CD_beta: must be a number \(per rad\)"),
    ("nan", r"aero\.CD_beta: must be a number"),
    (f"{10 * DRAG_BETA_MAX:g}", r"aero\.CD_beta: .* implausible .*per degree"),
    ("[0.1, 0.2]", r"aero\.CD_beta: must be a number"),
])
def test_aircraft_file_bad_values_are_one_line_errors(value, msg):
    with pytest.raises(AircraftFileError, match=msg) as e:
        parse_aircraft(_file(f"CD_beta = {value}"), "<t>")
    assert "\n" not in str(e.value)


def test_aircraft_file_key_needs_a_drag_model():
    text = _file("CD_beta = 0.1")
    for key in ("CD0", "CD", "span_efficiency", "induced_drag_factor"):
        text = "\n".join(ln for ln in text.splitlines() if not ln.startswith(f"{key} "))
    with pytest.raises(AircraftFileError, match=r"aero\.CD_beta: needs a drag model"):
        parse_aircraft(text, "<t>")


def test_typo_of_a_derivative_suggests_that_coefficient():
    """'Cnbeta' suggests Cnb (the yawing moment's), not CD_beta."""
    with pytest.raises(AircraftFileError, match=r"did you mean 'Cnb'"):
        parse_aircraft(_file("Cnbeta = 0.1"), "<t>")
