"""The recovery verdicts, defined once: Eq. (21) of [1]_ and the ``sustained`` criterion.

Every command and engine (:func:`spiralctl.analysis.simulate.simulate`, the per-case
:func:`spiralctl.maps.recovery.recovery`, the batch map
:func:`spiralctl.maps.recovery.classify_cells`, the law and its map) calls the
functions of this module, so one trim and one elevator step get one verdict.

``eq21`` (the paper's, the default)
    A response recovers when some t* in [0, T] has

    .. math:: \\operatorname{sign}\\dot\\gamma(t^*) = \\operatorname{sign}\\gamma(t^*) = +1
       \\qquad (21)

    and alpha stays below alpha_stall over [0, T] (the admissibility of
    Sec. IV). A run that meets Eq. (21) and later stops for any reason other
    than the stall (an integrator failure) is still recovered: t* was seen.

``sustained`` (stricter: what a pilot calls a recovery)
    Eq. (21) is met at t*, the run reaches T without stall, and

    1. after t* the glide never again gets steeper than the one the pilot
       started from: gamma(t) >= gamma0 for every t in [t*, T];
    2. at T the aircraft is not descending, or its wings are level:
       gamma(T) >= 0 or |phi(T)| <= :data:`PHI_LEVEL` (15 deg).

    Why these bounds: condition 1 is the plain meaning of "the pull stopped
    the descent" -- a recovery after which the dive resumes steeper than
    before is the Fig. 5 case, which Eq. (21) counts at t* = 0.37 s although
    the aircraft then banks to 69 deg and dives to gamma = -28 deg. gamma0
    is the one bound that needs no tuning: it is where the manoeuvre began.
    Condition 2 asks that the manoeuvre end in a state a pilot would accept
    as recovered -- climbing or level, or wings level from which a normal
    pull-out follows. (With the controls fixed and speed constant, a
    wings-level pull keeps looping: such a response fails condition 1 on the
    back of the loop, and the constant-speed model can say no more.)

Signs and bounds are read beyond round-off: a sign of sin(gamma) or of its
rate counts only beyond :data:`SIGN_TOL` (1e-9), and gamma is below gamma0
(or below 0 at T) only by more than SIGN_TOL. The trim is solved to a
residual of 1e-10, which leaves sin(gamma) and its rate of order 1e-11 at a
level trim; read literally, Eq. (21) would then "recover" a level turn held
by no pull at whatever time both signs of that noise were positive. A real
recovery crosses the tolerance within nanoseconds of crossing zero.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. IV, Eq. (21) (full reference: the model reference, section The paper).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CRITERIA", "PHI_LEVEL", "SIGN_TOL", "eq21_time", "sustained",
           "sustained_from_summary"]

#: The criteria by name.
CRITERIA = ("eq21", "sustained")
#: Bank within which the wings count as level at T for the sustained verdict [rad].
PHI_LEVEL = math.radians(15.0)
#: Below this, sin(gamma) [-] and its rate [1/s] have no sign for Eq. (21), and a
#: flight-path angle [rad] is below a bound of the sustained verdict only by more. A
#: trim is solved to a residual of 1e-10, which leaves sin(gamma) and its rate of
#: order 1e-11 at a level trim: held there by no pull, a response would otherwise
#: meet Eq. (21) whenever both signs of that round-off happened to be positive.
SIGN_TOL = 1e-9


def eq21_time(t, sin_gamma, sin_gamma_dot, events=()):
    """First t* with gamma > 0 and gamma_dot > 0, Eq. (21), or None.

    A sign counts beyond :data:`SIGN_TOL` only: sin(gamma) and its rate must
    both exceed it.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s].
    sin_gamma, sin_gamma_dot : ndarray, shape (N,)
        sin(gamma) and its rate at the samples (their signs are those of
        gamma and gamma_dot for |gamma| < 90 deg; at a vertical climb gamma_dot
        itself is undefined, its sign is not).
    events : iterable of float
        Exact crossing times found by the integrator's event location (sin
        gamma crossing SIGN_TOL upwards, or d sin gamma/dt crossing SIGN_TOL
        upwards while sin gamma > SIGN_TOL); the earliest of these and the
        samples is returned.
    """
    cand = [float(e) for e in events]
    hit = np.flatnonzero((np.asarray(sin_gamma) > SIGN_TOL)
                         & (np.asarray(sin_gamma_dot) > SIGN_TOL))
    if hit.size:
        cand.append(float(np.asarray(t)[hit[0]]))
    return min(cand) if cand else None


def sustained(t, gamma, phi, t_star, gamma0, T, *, stalled=False, reached_T=True,
              phi_level=PHI_LEVEL):
    """The ``sustained`` verdict of one time history (module docstring).

    Parameters
    ----------
    t, gamma, phi : ndarray, shape (N,)
        Time [s], flight-path angle [rad], bank [rad].
    t_star : float or None
        t* of Eq. (21) [s].
    gamma0 : float
        Flight-path angle of the trim [rad].
    T : float
        Horizon [s].
    stalled : bool
        alpha reached alpha_stall within [0, T].
    reached_T : bool
        The integration reached T.
    """
    t, gamma, phi = (np.asarray(a, float) for a in (t, gamma, phi))
    if t_star is None or stalled or not reached_T:
        return False
    after = gamma[t >= t_star]
    gmin = float(after.min()) if after.size else float(np.interp(t_star, t, gamma))
    return sustained_from_summary(gmin, float(gamma[-1]), float(phi[-1]), gamma0,
                                  phi_level=phi_level)


def sustained_from_summary(gamma_min_after, gamma_end, phi_end, gamma0, *,
                           phi_level=PHI_LEVEL):
    """The sustained conditions 1-2 from a run's summary (arrays broadcast).

    Parameters
    ----------
    gamma_min_after : float or ndarray
        Lowest gamma over [t*, T] [rad].
    gamma_end, phi_end : float or ndarray
        gamma(T), phi(T) [rad].
    gamma0 : float or ndarray
        Trim flight-path angle [rad].
    """
    phi_end = np.mod(np.asarray(phi_end, float) + math.pi, 2 * math.pi) - math.pi  # the bank
    with np.errstate(invalid="ignore"):
        ok = (np.asarray(gamma_min_after) >= np.asarray(gamma0) - SIGN_TOL) & (
            (np.asarray(gamma_end) >= -SIGN_TOL) | (np.abs(phi_end) <= phi_level))
    return ok if np.ndim(ok) else bool(ok)
