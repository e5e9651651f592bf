"""The exact Jacobians of a flight model against central differences (the tests'
one copy of the check)."""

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
