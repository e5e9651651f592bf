"""Checks of the flight models that several test files make (one copy each): the
exact Jacobians against central differences, the mirror symmetry in bank."""

import numpy as np


def assert_jacobians_are_central_differences(model, x, u, V, P, *, inputs=True, rtol=1e-6,
                                            atol=1e-7):
    """``model.jacobians(x, u, V, P)`` (A, B) equal the central differences of
    ``model.rhs`` in each state (a step of 1e-6 relative, at least 1e-6) and, with
    `inputs`, in each control (a step of 1e-6)."""
    A, B = model.jacobians(x, u, V, P)
    for j in range(x.size):
        h = 1e-6 * max(1.0, abs(x[j]))
        e = np.zeros(x.size)
        e[j] = h
        fd = (model.rhs(x + e, u, V, P) - model.rhs(x - e, u, V, P)) / (2 * h)
        np.testing.assert_allclose(A[:, j], fd, rtol=rtol, atol=atol)
    if inputs:
        for j in range(u.size):
            e = np.zeros(u.size)
            e[j] = 1e-6
            fd = (model.rhs(x, u + e, V, P) - model.rhs(x, u - e, V, P)) / 2e-6
            np.testing.assert_allclose(B[:, j], fd, rtol=rtol, atol=atol)


def mirrored_speed_free_responses(aircraft, d_delta_e, T=10.0):
    """The speed-free responses to the elevator step `d_delta_e` [rad] from the
    Fig. 4 turn (35 m/s, gamma0 -11.5 deg) banked +40 and -40 deg, of `aircraft`
    made symmetric (Cy0 = Cl0 = Cn0 = 0), after checking that the second mirrors
    the first: the same speed, flight path and load factor, bank (and sideslip)
    of the opposite sign."""
    import math

    from spiralctl.analysis.simulate import simulate
    from spiralctl.model.trim import trim

    a = aircraft.with_derivatives(Cy0=0.0, Cl0=0.0, Cn0=0.0)
    rp, rm = (simulate(trim(a, 35.0, math.radians(s * 40), math.radians(-11.5)), d_delta_e, T,
                       model="speed-free") for s in (1, -1))
    np.testing.assert_allclose(rm.V, rp.V, rtol=1e-6)
    np.testing.assert_allclose(rm.phi, -rp.phi, atol=1e-6)
    np.testing.assert_allclose(rm.beta, -rp.beta, atol=1e-7)
    np.testing.assert_allclose(rm.gamma, rp.gamma, atol=1e-7)
    np.testing.assert_allclose(rm.load_factor, rp.load_factor, rtol=1e-6)
    return a, rp, rm
