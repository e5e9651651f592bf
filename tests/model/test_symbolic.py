"""The one sympy model: generated code is current, and equals a hand transcription."""

import dataclasses
import math

import numpy as np
import pytest

import reference_model as ref
from spiralctl.aircraft.aircraft_file import AERO_NAMES
from spiralctl.model import numeric as model, symbolic


@pytest.mark.slow  # (a whole derivation; the scalar module's check stays quick)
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
                                 Cyr=[0.2, 0.1, 0.0, 0.4], Clr=[0.1, 1.2, -0.5, 0.8],
                                 Cy0=[0.01, -0.02], Cl0=[0.003, 0.01, -0.02],
                                 Cn0=[-0.002, 0.0, 0.0, 0.05])
        ac = dataclasses.replace(ac, Ixz=0.08 * ac.Ix)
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


def _quat_states(X, psi):
    return np.vstack([X[:5], model.quaternion_from_euler(X[5], X[6], psi)])


@pytest.mark.parametrize("scale", [1.0, 0.7, 1.6])
def test_quaternion_form_equals_euler_form(ac, scale):
    """The two attitude forms share one set of forces and moments: the dynamics,
    sin(gamma), its rate and the load factor agree at any attitude, and a
    quaternion of any norm gives the same physics (the gravity direction is
    divided by |e|^2)."""
    rng = np.random.default_rng(5)
    ac = dataclasses.replace(ac.with_derivatives(Cl0=0.004, Cn0=-0.002),
                             Ixz=0.05 * ac.Ix)
    X = _random_states(rng, 200)
    U = np.radians(rng.uniform(-20, 20, (3, 200)))
    V = rng.uniform(25, 60, 200)
    XQ = _quat_states(X, rng.uniform(-3, 3, 200))
    XQ[5:] *= scale
    fe, fq = model.rhs(X, U, V, ac), model.rhs_q(XQ, U, V, ac)
    np.testing.assert_allclose(fq[:5], fe[:5], rtol=1e-12, atol=1e-12)
    g, gd, n, cy = model.outputs(X, U, V, ac)
    sg, sgd, nq, cyq = model.outputs_q(XQ, U, V, ac)
    np.testing.assert_allclose(sg, np.sin(g), atol=1e-13)
    np.testing.assert_allclose(sgd, np.cos(g) * gd, atol=1e-12)
    np.testing.assert_allclose(nq, n, rtol=1e-13)
    np.testing.assert_allclose(cyq, cy, atol=1e-14)


def test_generated_scalar_module_is_what_the_model_gives(ac):
    """The scalar form (the compiled kernel's) is current, equals the numpy form,
    and its one-call last stage (rhs_outputs_q) equals rhs_q and outputs_q."""
    from spiralctl.model import generated_scalar as gs

    assert symbolic.GENERATED_SCALAR.read_text() == symbolic.generate_scalar()
    rng = np.random.default_rng(8)
    ac = dataclasses.replace(ac.with_derivatives(Cl0=0.004, Cn0=-0.002),
                             Ixz=0.05 * ac.Ix)
    P = ac.param_vector()
    assert gs.N_PARAMS == P.size
    X = _random_states(rng, 20)
    XQ = _quat_states(X, rng.uniform(-3, 3, 20)) * np.r_[np.ones(5), 1.1 * np.ones(4)][:, None]
    U = np.radians(rng.uniform(-20, 20, (3, 20)))
    V = rng.uniform(25, 60, 20)
    fq = model.rhs_q(XQ, U, V, ac)
    oq = model.outputs_q(XQ, U, V, ac)
    for i in range(20):
        x, u = XQ[:, i].copy(), U[:, i].copy()
        f, o = np.array(gs.rhs_q(x, u, V[i], P)), np.array(gs.outputs_q(x, u, V[i], P))
        np.testing.assert_allclose(f, fq[:, i], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(o, [a[i] for a in oq[:3]], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(gs.rhs_outputs_q(x, u, V[i], P), np.r_[f, o],
                                   rtol=1e-12, atol=1e-13)
        # one state goes through the scalar form (model.rhs_q, ned_q): the batch's column
        np.testing.assert_allclose(model.rhs_q(x, u, V[i], P), fq[:, i], rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(model.ned_q(x, V[i]), model.ned_q(XQ, V)[:, i],
                                   rtol=1e-12, atol=1e-12)


def test_quaternion_kinematics_give_the_euler_rates(ac):
    """d/dt of the Euler angles of the quaternion equals Eqs. (6)-(7) and psi_dot
    (central differences along e' = Omega e / 2), away from theta = 90 deg."""
    rng = np.random.default_rng(6)
    X = _random_states(rng, 50)
    psi = rng.uniform(-3, 3, 50)
    U = np.zeros((3, 50))
    XQ = _quat_states(X, psi)
    ed = model.rhs_q(XQ, U, 35.0, ac)[5:]
    h = 1e-6
    ang = lambda e: model.euler_from_quaternion(e)  # noqa: E731
    rates = (ang(XQ[5:] + h * ed) - ang(XQ[5:] - h * ed)) / (2 * h)
    fe = model.rhs(X, U, 35.0, ac)
    psid = model.kinematics(X, psi, 35.0)[0]
    np.testing.assert_allclose(rates[0], fe[5], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(rates[1], fe[6], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(rates[2], psid, rtol=1e-6, atol=1e-7)
    # and the quaternion's norm is conserved by its kinematics
    np.testing.assert_allclose(np.sum(XQ[5:] * ed, axis=0), 0.0, atol=1e-14)


def test_quaternion_position_rates_equal_euler_ones(ac):
    rng = np.random.default_rng(7)
    X = _random_states(rng, 100)
    psi = rng.uniform(-3, 3, 100)
    V = rng.uniform(25, 60, 100)
    k = model.kinematics(X, psi, V)
    np.testing.assert_allclose(model.ned_q(_quat_states(X, psi), V), k[1:], atol=1e-11)


def test_euler_round_trip():
    rng = np.random.default_rng(8)
    phi, theta, psi = (rng.uniform(-3.1, 3.1, 100), rng.uniform(-1.5, 1.5, 100),
                       rng.uniform(-3.1, 3.1, 100))
    e = model.quaternion_from_euler(phi, theta, psi)
    np.testing.assert_allclose(np.sum(e**2, axis=0), 1.0, rtol=1e-15)
    np.testing.assert_allclose(model.euler_from_quaternion(e), [phi, theta, psi], atol=1e-12)
