"""The numeric model, made from the one sympy model (``spiralctl/model/generated.py``).

Thin wrappers that stack the generated tuples into arrays. All functions
broadcast over a batch: pass states of shape ``(7,)`` for one condition or
``(7, n)`` for n at once (inputs ``(3,)`` or ``(3, n)``, ``V`` a scalar or
``(n,)``, parameters ``(P,)`` or ``(P, n)`` for per-case aircraft data).

The python-control system (``control.nlsys``) built on :func:`rhs` lives in
:mod:`spiralctl.analysis.linear`.
"""

from __future__ import annotations

import numpy as np

from ..aircraft.aircraft_file import Aircraft
from . import generated as _g
from . import generated_scalar as _gs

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
    "QSTATE_NAMES",
    "N_QSTATES",
    "rhs_q",
    "outputs_q",
    "ned_q",
    "quaternion_from_euler",
    "euler_from_quaternion",
    "euler_state",
    "quaternion_state",
]

STATE_NAMES = _g.STATE_NAMES
INPUT_NAMES = _g.INPUT_NAMES
N_STATES = len(STATE_NAMES)
N_INPUTS = len(INPUT_NAMES)
#: States of every nonlinear integration (attitude as a quaternion).
QSTATE_NAMES = _g.QSTATE_NAMES
N_QSTATES = len(QSTATE_NAMES)


def params_of(aircraft_or_params):
    """Parameter vector of an :class:`Aircraft`, or the array given, unchanged."""
    if isinstance(aircraft_or_params, Aircraft):
        return aircraft_or_params.param_vector()
    return aircraft_or_params


def _stack(parts):
    """The generated functions' tuple of values as one array, the parts broadcast
    against each other. Parts of one shape (every part a scalar, for the one
    response of a per-case integration) are stacked by np.array alone, 25 times
    faster than broadcasting."""
    try:
        return np.array(parts, dtype=float)
    except ValueError:  # parts of different shapes
        return np.stack(np.broadcast_arrays(*[np.asarray(p, dtype=float) for p in parts]))


def _floats(a, n: int) -> bool:
    """`a` a float64 array of n values (one state, control or parameter vector)."""
    return isinstance(a, np.ndarray) and a.shape == (n,) and a.dtype == np.float64


def _one_state(x, u, V, P) -> bool:
    """One quaternion state: x, u and P float arrays of the model's lengths, V a scalar."""
    return (_floats(x, 9) and _floats(u, 3) and _floats(P, _gs.N_PARAMS)
            and np.ndim(V) == 0)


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
    .. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
       Dive, Eqs. (1)-(7) (full reference: the model reference, section The paper).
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
    """Residual of the gliding-turn equations (the model reference, section Trim), shape (7, ...)."""
    return _stack(_g.trim_residual(z, phi0, gamma0, V, params_of(P)))


def trim_jacobian(z, phi0, gamma0, V, P):
    """Jacobian of :func:`trim_residual` w.r.t. the unknowns, shape (7, 7, ...)."""
    J = _stack(_g.trim_jacobian(z, phi0, gamma0, V, params_of(P)))
    return J.reshape((7, 7) + J.shape[1:])


def trim_dphi(z, phi0, gamma0, V, P):
    """d :func:`trim_residual` / d phi0, shape (7, ...)."""
    return _stack(_g.trim_dphi(z, phi0, gamma0, V, params_of(P)))


# -- quaternion attitude (every nonlinear integration) -------------------------

def rhs_q(x, u, V, P):
    """State derivatives with the attitude as a quaternion, shape like `x` (9, ...).

    The dynamics of Eqs. (1)-(5) of [1]_ are the same expressions as in
    :func:`rhs`, with the direction of gravity in body axes taken from the
    quaternion ``e0..e3`` (body to north-east-down) instead of (phi, theta);
    the kinematics ``e' = Omega(p, q, r) e / 2`` replace Eqs. (6)-(7) and have
    no singularity at theta = +-90 deg.

    One state (a per-case integration) is evaluated by the scalar form of the
    same model (``spiralctl/model/generated_scalar.py``) on Python floats, about
    three times faster than numpy's arithmetic on scalars; where Python's
    arithmetic raises (an overflow, a division by zero), numpy's inf or NaN
    is returned instead, as for a batch.
    """
    P = params_of(P)
    if _one_state(x, u, V, P):
        try:
            return np.array(_gs.rhs_q(x.tolist(), u.tolist(), float(V), P.tolist()))
        except (ArithmeticError, ValueError):
            pass  # an overflow or a division by zero: numpy's inf or NaN, below
    return _stack(_g.rhs_q(x, u, V, P))


def outputs_q(x, u, V, P):
    """sin(gamma) (Eq. 8), d sin(gamma)/dt [1/s], load factor [-], C_y [-] (quaternion form)."""
    return _stack(_g.outputs_q(x, u, V, params_of(P)))


def ned_q(x, V):
    """north_dot, east_dot, h_dot [m/s] (h up) from a quaternion state."""
    if _floats(x, 9) and np.ndim(V) == 0:
        try:
            return np.array(_gs.ned_q(x.tolist(), float(V)))  # one state: as rhs_q
        except (ArithmeticError, ValueError):
            pass
    return _stack(_g.ned_q(x, V))


def quaternion_from_euler(phi, theta, psi=0.0):
    """Unit quaternion (e0, e1, e2, e3), body to north-east-down, of 3-2-1 Euler angles."""
    cf, sf = np.cos(np.asarray(phi, float) / 2), np.sin(np.asarray(phi, float) / 2)
    ct, st = np.cos(np.asarray(theta, float) / 2), np.sin(np.asarray(theta, float) / 2)
    cp, sp_ = np.cos(np.asarray(psi, float) / 2), np.sin(np.asarray(psi, float) / 2)
    return _stack([cf * ct * cp + sf * st * sp_, sf * ct * cp - cf * st * sp_,
                   cf * st * cp + sf * ct * sp_, cf * ct * sp_ - sf * st * cp])


def euler_from_quaternion(e):
    """3-2-1 Euler angles (phi, theta, psi) [rad] of a quaternion (any norm), shape (3, ...).

    phi and psi are in (-pi, pi]; theta in [-pi/2, pi/2]. Over the top of a
    loop theta passes through 90 deg and phi, psi jump by pi: unwrap them
    along a time history (:func:`numpy.unwrap`) where continuity matters.
    """
    e0, e1, e2, e3 = np.asarray(e, float)
    n2 = e0**2 + e1**2 + e2**2 + e3**2
    phi = np.arctan2(2 * (e2 * e3 + e0 * e1), e0**2 - e1**2 - e2**2 + e3**2)
    theta = np.arcsin(np.clip(-2 * (e1 * e3 - e0 * e2) / n2, -1.0, 1.0))
    psi = np.arctan2(2 * (e1 * e2 + e0 * e3), e0**2 + e1**2 - e2**2 - e3**2)
    return _stack([phi, theta, psi])


def quaternion_state(x, psi=0.0):
    """The 9-state quaternion form (:data:`QSTATE_NAMES`) of a 7-state Euler state."""
    x = np.asarray(x, float)
    return np.concatenate([x[:5], quaternion_from_euler(x[5], x[6], psi)])


def euler_state(xq):
    """The 7-state Euler form (:data:`STATE_NAMES`) of a quaternion state, and psi.

    Returns
    -------
    x : ndarray, shape (7, ...)
        alpha, beta, p, q, r, phi, theta.
    psi : ndarray, shape (...)
        Heading [rad], in (-pi, pi].
    """
    xq = np.asarray(xq, float)
    ang = euler_from_quaternion(xq[5:9])
    return np.concatenate([xq[:5], ang[:2]]), ang[2]
