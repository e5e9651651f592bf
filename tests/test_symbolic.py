"""The one sympy model: generated code is current, and equals a hand transcription."""

import math

import numpy as np
import pytest

import reference_model as ref
from spiralctl import model, symbolic
from spiralctl.aircraft import AERO_NAMES


def test_generated_module_is_what_the_model_gives():
    assert symbolic.GENERATED.read_text() == symbolic.generate()


def _random_states(rng, n):
    lo = np.radians([-10, -15, -60, -30, -60, -85, -80])
    hi = np.radians([25, 15, 60, 30, 60, 85, 80])
    return lo[:, None] + (hi - lo)[:, None] * rng.random((7, n))


@pytest.mark.parametrize("with_optional", [False, True])
def test_generated_rhs_equals_hand_transcription(ac, with_optional):
    rng = np.random.default_rng(1)
    if with_optional:  # exercise alpha-dot, Cyp, Cyr and cubic polynomials
        ac = ac.with_derivatives(CLadot=[1.7, 0.3], Cmadot=[-5.2, 1.0, 2.0], Cyp=-0.05,
                                 Cyr=[0.2, 0.1, 0.0, 0.4], Clr=[0.1, 1.2, -0.5, 0.8])
    X = _random_states(rng, 300)
    U = np.radians(rng.uniform(-20, 20, (3, 300)))
    Vs = rng.uniform(25, 60, 300)
    batch = model.rhs(X, U, Vs, ac)
    for i in range(300):
        want = np.array(ref.rhs(X[:, i], U[:, i], Vs[i], ac))
        one = model.rhs(X[:, i], U[:, i], Vs[i], ac)
        np.testing.assert_allclose(one, want, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch[:, i], one, rtol=1e-15, atol=0)
        gamma = model.outputs(X[:, i], U[:, i], Vs[i], ac)[0]
        assert math.sin(gamma) == pytest.approx(ref.sin_gamma(X[:, i]), rel=1e-12, abs=1e-14)


def test_per_case_parameters_broadcast(ac):
    """A (P, n) parameter array gives each case its own aircraft."""
    rng = np.random.default_rng(2)
    X = _random_states(rng, 5)
    U = np.zeros((3, 5))
    acs = [ac.with_derivatives(Cnb=c) for c in np.linspace(0.04, 0.09, 5)]
    P = np.stack([a.param_vector() for a in acs], axis=1)
    batch = model.rhs(X, U, 35.0, P)
    for i, a in enumerate(acs):
        np.testing.assert_array_equal(batch[:, i], model.rhs(X[:, i], U[:, i], 35.0, a))


def test_gamma_is_height_rate_over_speed(ac, fig4):
    """Eq. (8) is the elevation of the velocity: h_dot = V sin(gamma)."""
    x, V = fig4.x, fig4.V
    gamma = model.outputs(x, fig4.u, V, ac)[0]
    psid, nd, ed, hd = model.kinematics(x, 0.3, V)
    assert hd == pytest.approx(V * math.sin(gamma), rel=1e-13)
    # speed is preserved by the rotation to earth axes
    assert math.hypot(nd, ed, hd) == pytest.approx(V, rel=1e-13)
    assert psid == pytest.approx(fig4.psi_dot, rel=1e-12)


def test_param_vector_covers_every_derivative(ac):
    P = ac.param_vector()
    assert P.shape == (len(model._g.PARAM_NAMES),)
    assert set(ac.aero) == set(AERO_NAMES)
