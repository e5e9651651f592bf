"""The numeric model, made from the one sympy model (``spiralctl/_generated.py``).

Thin wrappers that stack the generated tuples into arrays. All functions
broadcast over a batch: pass states of shape ``(7,)`` for one condition or
``(7, n)`` for n at once (inputs ``(3,)`` or ``(3, n)``, ``V`` a scalar or
``(n,)``, parameters ``(P,)`` or ``(P, n)`` for per-case aircraft data).

The python-control system (``control.nlsys``) built on :func:`rhs` lives in
:mod:`spiralctl.linear`.
"""

from __future__ import annotations

import numpy as np

from . import _generated as _g
from .aircraft import Aircraft

__all__ = [
    "STATE_NAMES",
    "INPUT_NAMES",
    "N_STATES",
    "N_INPUTS",
    "rhs",
    "jacobians",
    "outputs",
    "gamma_gradient",
    "kinematics",
    "trim_residual",
    "trim_jacobian",
    "trim_dphi",
    "params_of",
]

STATE_NAMES = _g.STATE_NAMES
INPUT_NAMES = _g.INPUT_NAMES
N_STATES = len(STATE_NAMES)
N_INPUTS = len(INPUT_NAMES)


def params_of(aircraft_or_params):
    """Parameter vector of an :class:`Aircraft`, or the array given, unchanged."""
    if isinstance(aircraft_or_params, Aircraft):
        return aircraft_or_params.param_vector()
    return aircraft_or_params


def _stack(parts):
    return np.stack(np.broadcast_arrays(*[np.asarray(p, dtype=float) for p in parts]))


def rhs(x, u, V, P):
    """State derivatives, Eqs. (1)-(7) of [1]_, shape like `x`.

    Parameters
    ----------
    x : array_like, shape (7,) or (7, n)
        alpha, beta, p, q, r, phi, theta [rad, rad/s].
    u : array_like, shape (3,) or (3, n)
        delta_e, delta_a, delta_r [rad].
    V : float or ndarray, shape (n,)
        Speed [m/s].
    P : Aircraft or ndarray, shape (P,) or (P, n)
        Aircraft parameters (:meth:`Aircraft.param_vector`).

    References
    ----------
    .. [1] Seed paper, Eqs. (1)-(7).
    """
    return _stack(_g.rhs(x, u, V, params_of(P)))


def jacobians(x, u, V, P):
    """Exact A = df/dx (7x7) and B = df/du (7x3) from the sympy model.

    For a batch, the shapes are (7, 7, n) and (7, 3, n).
    """
    P = params_of(P)
    A = _stack(_g.jac_x(x, u, V, P))
    B = _stack(_g.jac_u(x, u, V, P))
    return A.reshape((7, 7) + A.shape[1:]), B.reshape((7, 3) + B.shape[1:])


def outputs(x, u, V, P):
    """gamma (Eq. 8) [rad], gamma_dot [rad/s], load factor L/W [-], C_y [-]."""
    return _stack(_g.outputs(x, u, V, params_of(P)))


def gamma_gradient(x):
    """d gamma / dx, the linearised Eq. (8), shape (7,) or (7, n)."""
    return _stack(_g.gamma_jac(x))


def kinematics(x, psi, V):
    """psi_dot [rad/s], north_dot, east_dot, h_dot [m/s] (h up)."""
    return _stack(_g.kinematics(x, psi, V))


def trim_residual(z, phi0, gamma0, V, P):
    """Residual of the gliding-turn equations (model-spec section 4), shape (7, ...)."""
    return _stack(_g.trim_residual(z, phi0, gamma0, V, params_of(P)))


def trim_jacobian(z, phi0, gamma0, V, P):
    """Jacobian of :func:`trim_residual` w.r.t. the unknowns, shape (7, 7, ...)."""
    J = _stack(_g.trim_jacobian(z, phi0, gamma0, V, params_of(P)))
    return J.reshape((7, 7) + J.shape[1:])


def trim_dphi(z, phi0, gamma0, V, P):
    """d :func:`trim_residual` / d phi0, shape (7, ...)."""
    return _stack(_g.trim_dphi(z, phi0, gamma0, V, params_of(P)))
