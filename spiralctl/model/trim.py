"""The equilibrium gliding turn, Eqs. (9)-(10) of [1]_ (the model reference, section Trim).

Given speed V, bank phi0 and flight-path angle gamma0, find alpha, beta,
theta, psi_dot and the three controls such that Eqs. (1)-(5) have zero
derivative with the turn kinematics

.. math::

    p = -\\dot\\psi \\sin\\theta, \\quad q = \\dot\\psi \\sin\\phi_0 \\cos\\theta,
    \\quad r = \\dot\\psi \\cos\\phi_0 \\cos\\theta,

the side force vanishes (coordinated turn, Eq. 10) and Eq. (8) gives gamma0.
Eqs. (6)-(7) then vanish identically. The 7 equations and their exact
Jacobian come from the sympy model; Newton's method runs vectorised over
any number of conditions at once (:func:`solve_trim`), from a physically
motivated guess (steady coordinated turn at load factor cos(gamma)/cos(phi)),
falling back on continuation in bank from wings level.

The longitudinal quasi-equilibrium of Sec. V (solve alpha' = q' = 0 with the
lateral states frozen) is :func:`longitudinal_quasi_equilibrium`.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. II, Eqs. (9)-(10); Sec. V (full reference: the model reference, section
   The paper).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..aircraft.aircraft_file import Aircraft, AircraftWarning
from ..errors import InputError, StallError, TrimError
from . import numeric as model

__all__ = [
    "GlidingTurn",
    "trim",
    "solve_trim",
    "initial_guess",
    "check_condition",
    "longitudinal_quasi_equilibrium",
    "stall_bank",
    "SteadyState",
    "steady_state",
    "check_elevator_step",
    "unphysical",
    "TRIM_TOL",
    "V_MAX",
    "SpeedFreeTurn",
    "trim_speed_free",
    "trim_power_off",
    "speed_free_turn",
]

#: Trim residual (max abs of the 7 equations) to reach.
TRIM_TOL = 1e-10
#: Highest speed accepted [m/s]: the aerodynamics are incompressible (about Mach 1).
V_MAX = 340.0


@dataclass(frozen=True)
class GlidingTurn:
    """An equilibrium gliding turn (all SI, radians).

    Attributes
    ----------
    V, phi, gamma : float
        Speed [m/s], bank [rad], flight-path angle [rad] asked for.
    alpha, beta, theta : float
        Angle of attack, sideslip, pitch attitude [rad].
    psi_dot : float
        Turn rate [rad/s].
    p, q, r : float
        Body rates [rad/s].
    delta_e, delta_a, delta_r : float
        Trim elevator, aileron, rudder [rad].
    load_factor : float
        Lift over weight [-].
    turn_radius : float
        V cos(gamma) / |psi_dot| [m] (inf wings level).
    Cs : float
        Spiral stability coefficient at the trim alpha, Eq. (17) [-].
    Cl_alpha : float
        Cross-coupling derivative at the trim, Eq. (13) [1/rad].
    residual : float
        Max abs residual of the 7 trim equations.
    iterations : int
        Newton iterations used.
    """

    aircraft: Aircraft = field(repr=False, compare=False)
    V: float
    phi: float
    gamma: float
    alpha: float
    beta: float
    theta: float
    psi_dot: float
    p: float
    q: float
    r: float
    delta_e: float
    delta_a: float
    delta_r: float
    load_factor: float
    turn_radius: float
    Cs: float
    Cl_alpha: float
    residual: float
    iterations: int

    @property
    def x(self) -> np.ndarray:
        """State [alpha, beta, p, q, r, phi, theta], shape (7,)."""
        return np.array([self.alpha, self.beta, self.p, self.q, self.r, self.phi, self.theta])

    @property
    def u(self) -> np.ndarray:
        """Controls [delta_e, delta_a, delta_r], shape (3,)."""
        return np.array([self.delta_e, self.delta_a, self.delta_r])

    def as_dict(self, degrees: bool = False) -> dict:
        """Plain dict of the numbers; if `degrees`, angles and rates in deg, deg/s and every
        dimensional key named with its unit (``V_m_s``, ``phi_deg``, ``p_deg_s``,
        ``turn_radius_m``), as the command line's JSON gives them."""
        angles = {"phi", "gamma", "alpha", "beta", "theta", "delta_e", "delta_a", "delta_r"}
        rates = {"psi_dot", "p", "q", "r"}
        units = {"V": "_m_s", "turn_radius": "_m"}
        out = {}
        for k in ("V", "phi", "gamma", "alpha", "beta", "theta", "psi_dot", "p", "q", "r",
                  "delta_e", "delta_a", "delta_r", "load_factor", "turn_radius", "Cs",
                  "Cl_alpha", "residual", "iterations"):
            v = getattr(self, k)
            if degrees and (k in angles or k in rates):
                v = math.degrees(v)
                k += "_deg" if k in angles else "_deg_s"  # (as every other command names them)
            elif degrees:
                k += units.get(k, "")
            out[k] = v
        return out


def check_condition(V, phi, gamma):
    """Refuse a condition that is not a number or out of the model's range.

    Raises
    ------
    InputError
        V not finite or <= 0, |phi| >= 90 deg, |gamma| >= 90 deg, or NaN.
    """
    from ..validate import reals

    for name, v in (("V", V), ("phi", phi), ("gamma", gamma)):
        reals(v, name, empty=True)  # real numbers: not a str, a bool, a complex, None
        if not np.all(np.isfinite(v)):
            raise InputError(f"{name} must be a finite number, got {v}")
    if np.any(np.asarray(V) <= 0):
        raise InputError(f"speed V must be > 0 m/s, got {np.min(V):g} m/s")
    if np.any(np.asarray(V) >= V_MAX):
        raise InputError(f"speed V must be below {V_MAX:g} m/s (the model is incompressible, "
                         f"constant density), got {np.max(V):g} m/s")
    for name, what, v in (("phi", "bank", phi), ("gamma", "flight-path angle", gamma)):
        bad = np.abs(np.atleast_1d(v)) >= math.pi / 2
        if bad.any():
            raise InputError(f"{what} {name} must be within (-90, 90) deg, got "
                             f"{math.degrees(np.atleast_1d(v)[bad][0]):g} deg")


def _scalars(**values) -> None:
    """Refuse an array (or a list) where one condition is expected."""
    for name, v in values.items():
        if isinstance(v, (list, tuple, dict, set)) or np.ndim(v):
            raise InputError(f"{name} must be one number (classify_cells trims many), got "
                             f"{type(v).__name__}")


def unphysical(z, V, phi, gamma, P, *, climb=False):
    """Why each solution `z` of the trim equations is not a gliding turn ("" if it is).

    Refused, vectorised over n solutions: a climb (gamma > 0: the model has no
    thrust, so a steady climbing turn cannot exist), a load factor at or
    below zero (an inverted, spurious root of the trim equations), and a turn
    rate against the bank (a coordinated turn turns toward the lower wing:
    sign(psi_dot) = sign(phi)).

    Parameters
    ----------
    z : ndarray, shape (7, n)
        alpha, beta, theta, psi_dot, delta_e, delta_a, delta_r.
    V, phi, gamma : ndarray, shape (n,)
    P : ndarray, shape (P,) or (P, n)
    climb : bool
        Accept gamma > 0 (see :func:`trim`).

    Returns
    -------
    ndarray of object, shape (n,)
    """
    z = np.asarray(z, float).reshape(7, -1)
    V, phi, gamma = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float))
                                          for a in (V, phi, gamma)))
    alpha, beta, theta, psi_dot, de, da, dr = z
    p = -psi_dot * np.sin(theta)
    q = psi_dot * np.sin(phi) * np.cos(theta)
    r = psi_dot * np.cos(phi) * np.cos(theta)
    with np.errstate(all="ignore"):
        n = np.asarray(model.outputs(np.stack([alpha, beta, p, q, r, phi, theta]),
                                     np.stack([de, da, dr]), V, P)[2], float)
    out = np.full(V.shape, "", dtype=object)
    against = (phi * psi_dot < 0)
    out[against] = "the solution turns against the bank (a spurious root of the trim equations)"
    low = ~(n > 0)
    out[low] = [f"the solution has load factor {v:.3g} <= 0 (a spurious, inverted root of the "
                "trim equations)" for v in n[low]]
    wild = ~(np.abs(alpha) < math.pi / 2)
    out[wild] = [f"the solution has alpha = {math.degrees(v):.5g} deg, beyond +-90 deg (a "
                 "spurious root of the trim equations)" for v in alpha[wild]]
    up = (gamma > 0) & (not climb)
    out[up] = CLIMB_REFUSED
    return out


#: Why a climb (gamma > 0) is refused, in the words of the error.
CLIMB_REFUSED = ("a steady climbing turn (gamma > 0) needs thrust: spiralctl trims gliding "
                 "turns only (the constant-speed model has no thrust, and the speed-free "
                 "model starts from the same trims); give gamma <= 0")


def initial_guess(aircraft: Aircraft, V, phi, gamma) -> np.ndarray:
    """Steady coordinated turn guess of the 7 trim unknowns, shape (7, n).

    Load factor n = cos(gamma)/cos(phi); alpha and delta_e from the lift and
    pitching-moment balance at alpha = 0 derivatives; theta = gamma + alpha
    cos(phi); psi_dot = g tan(phi) cos(gamma) / V; lateral unknowns 0.
    """
    V, phi, gamma = np.broadcast_arrays(*(np.asarray(a, float) for a in (V, phi, gamma)))
    ac = aircraft
    nz = np.cos(gamma) / np.cos(phi)
    CL = nz * ac.m * ac.g / (0.5 * ac.rho * V**2 * ac.S)
    d = lambda n: ac.deriv(n, 0.0)  # noqa: E731
    # [CLa CLde; Cma Cmde] [alpha; de] = [CL - CL0; -Cm0]
    M = np.array([[d("CLa"), d("CLde")], [d("Cma"), d("Cmde")]])
    rhs = np.stack([CL - d("CL0"), -d("Cm0") + 0 * CL])
    alpha, de = np.linalg.solve(M, rhs.reshape(2, -1)).reshape((2,) + CL.shape)
    theta = gamma + alpha * np.cos(phi)
    psi_dot = ac.g * np.tan(phi) * np.cos(gamma) / V
    zero = np.zeros_like(alpha)
    return np.stack([alpha, zero, theta, psi_dot, de, zero, zero])


def solve_trim(aircraft: Aircraft, V, phi, gamma, z0=None, *, tol=TRIM_TOL, max_iter=40,
               P=None):
    """Vectorised Newton solve of the gliding-turn equations.

    Parameters
    ----------
    aircraft : Aircraft
    V, phi, gamma : float or ndarray, shape (n,)
        Speed [m/s], bank [rad], flight-path angle [rad].
    z0 : ndarray, shape (7, n), optional
        Starting point (e.g. a neighbour's solution); :func:`initial_guess`
        if omitted.
    P : ndarray, shape (P,) or (P, n), optional
        Parameter vector(s) instead of the aircraft's own.

    Returns
    -------
    z : ndarray, shape (7, n)
        alpha, beta, theta, psi_dot, delta_e, delta_a, delta_r.
    residual : ndarray, shape (n,)
        Max abs residual.
    iterations : ndarray of int, shape (n,)
    """
    with np.errstate(all="ignore"):
        return _solve_trim(aircraft, V, phi, gamma, z0, tol, max_iter, P)


def _solve_trim(aircraft, V, phi, gamma, z0, tol, max_iter, P):
    V, phi, gamma = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float))
                                          for a in (V, phi, gamma)))
    P = aircraft.param_vector() if P is None else P
    z = initial_guess(aircraft, V, phi, gamma) if z0 is None else np.array(z0, float).reshape(7, -1)
    z = np.broadcast_to(z, (7,) + V.shape).copy()
    # The residual vector at z is kept (that of the last accepted trial): Newton's
    # right-hand side is not computed again.
    Rz = np.array(model.trim_residual(z, phi, gamma, V, P), float)
    res = np.max(np.abs(Rz), axis=0)
    its = np.zeros(V.shape, int)
    with np.errstate(all="ignore"):
        for _ in range(max_iter):
            active = ~(res < tol)  # a NaN residual stays active
            if not active.any():
                break
            idx = np.flatnonzero(active)
            R = Rz[:, idx]
            J = model.trim_jacobian(z[:, idx], phi[idx], gamma[idx], V[idx], _cols(P, idx))
            step = np.full((7, idx.size), np.nan)
            fin = np.all(np.isfinite(J), axis=(0, 1)) & np.all(np.isfinite(R), axis=0)
            if fin.any():
                Jb = np.moveaxis(J[..., fin], -1, 0)
                Rb = np.moveaxis(R[:, fin], -1, 0)[..., None]
                try:
                    step[:, fin] = -np.linalg.solve(Jb, Rb)[..., 0].T
                except np.linalg.LinAlgError:  # a singular matrix in the batch
                    for j, k in enumerate(np.flatnonzero(fin)):
                        try:
                            step[:, k] = -np.linalg.solve(Jb[j], Rb[j])[:, 0]
                        except np.linalg.LinAlgError:
                            pass
            # Damped Newton: halve the step until the residual falls.
            lam = np.ones(idx.size)
            taken = np.zeros(idx.size, bool)
            for _ls in range(15):
                trial = z[:, idx] + lam * step
                Rt = model.trim_residual(trial, phi[idx], gamma[idx], V[idx], _cols(P, idx))
                tres = np.max(np.abs(Rt), axis=0)
                good = ~taken & np.isfinite(tres) & ~(tres >= res[idx])
                sel = idx[good]
                z[:, sel] = trial[:, good]
                Rz[:, sel] = Rt[:, good]
                res[sel] = tres[good]
                taken |= good
                if taken.all():
                    break
                lam = np.where(taken, lam, lam / 2)
            its[idx] += 1
            if not taken.any():
                break
    return z, res, its


def _cols(P, idx):
    """Columns `idx` of a per-case parameter array; a shared vector unchanged."""
    P = np.asarray(P)
    return P[:, idx] if P.ndim == 2 else P


def trim(aircraft: Aircraft, V: float, phi: float, gamma: float, *, tol: float = TRIM_TOL,
         climb: bool = False) -> GlidingTurn:
    """Trim the equilibrium gliding turn, Eqs. (9)-(10) of [1]_.

    Parameters
    ----------
    aircraft : Aircraft
    V : float
        Speed [m/s].
    phi : float
        Bank angle [rad].
    gamma : float
        Flight-path angle [rad] (negative: descending).
    tol : float
        Residual to reach, in (0, 1e-6].
    climb : bool
        Accept gamma > 0. By default a climb is refused: the model has no
        thrust, so no steady climbing flight exists. With ``climb=True`` the
        solution is an equilibrium of the constant-speed model (speed held,
        as in Eqs. 1-7) that is not a steady flight; the recovery law uses it
        as the point where the pull-up ends (wings level at gamma_ref).

    Returns
    -------
    GlidingTurn

    Raises
    ------
    InputError
        The condition is out of range.
    StallError
        The turn needs an angle of attack at or above alpha_stall.
    TrimError
        No solution (reports the best residual), or it needs a control
        beyond its travel.

    Warns
    -----
    AircraftWarning
        The trim alpha lies outside the alpha range of the aerodynamic data
        (``[limits] alpha_data_min``, ``alpha_data_max``, when the file gives
        them): the derivatives are extrapolated there.

    Examples
    --------
    >>> from spiralctl.aircraft.aircraft_file import default_aircraft
    >>> import math
    >>> t = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5))
    >>> t.residual < 1e-10
    True
    """
    from ..validate import flag, instance

    instance(aircraft, "aircraft", Aircraft)
    flag(climb, "climb")
    turn = trim_quiet(aircraft, V, phi, gamma, tol=tol, climb=climb)
    _warn_outside_data(turn)
    return turn


def outside_data(aircraft: Aircraft, alpha) -> np.ndarray:
    """Where alpha [rad] lies outside the alpha range of the aircraft's aerodynamic
    data (all False when the aircraft has none; NaN is not outside)."""
    a = np.asarray(alpha, float)
    lo, hi = aircraft.alpha_data_min, aircraft.alpha_data_max
    if lo is None or hi is None:
        return np.zeros(a.shape, bool)
    with np.errstate(invalid="ignore"):
        return (a < lo) | (a > hi)


def data_range_text(aircraft: Aircraft) -> str:
    lo, hi = (math.degrees(a) for a in (aircraft.alpha_data_min, aircraft.alpha_data_max))
    return (f"the alpha range of its aerodynamic data, {lo:.2f}..{hi:.2f} deg "
            "(limits.alpha_data_min, alpha_data_max)")


def _warn_outside_data(turn: "GlidingTurn") -> None:
    """An AircraftWarning if the trim alpha lies outside the aircraft's data range."""
    ac = turn.aircraft
    if outside_data(ac, turn.alpha):
        warnings.warn(f"{ac.path or ac.name}: the gliding turn at V = {turn.V:g} m/s, phi = "
                      f"{math.degrees(turn.phi):g} deg, gamma = {math.degrees(turn.gamma):g} "
                      f"deg trims at alpha = {math.degrees(turn.alpha):.2f} deg, outside "
                      f"{data_range_text(ac)}: the derivatives are extrapolated there",
                      AircraftWarning, stacklevel=3)


def trim_quiet(aircraft: Aircraft, V: float, phi: float, gamma: float, *,
               tol: float = TRIM_TOL, climb: bool = False) -> GlidingTurn:
    """:func:`trim` without its warning of a trim outside the data range (the batch
    trims count such trims and warn once)."""
    _scalars(V=V, phi=phi, gamma=gamma)
    check_condition(V, phi, gamma)
    from ..validate import check_tolerance

    tol = check_tolerance(tol)
    phi, gamma = float(phi) + 0.0, float(gamma) + 0.0  # no -0.0 in reports
    where = (f"V = {V:g} m/s, phi = {math.degrees(phi):g} deg, "
             f"gamma = {math.degrees(gamma):g} deg")
    if gamma > 0 and not climb:
        raise TrimError(f"no gliding turn at {where}: {CLIMB_REFUSED}")
    if stall_bank(aircraft, V, gamma) == 0.0:
        raise StallError(f"no gliding turn below the stall at {where}: even wings level this "
                         f"speed is below the stall speed ({_stall_speed(aircraft, gamma):.1f} m/s"
                         f" at this glide angle)")
    P = aircraft.param_vector()
    z, res, its = solve_trim(aircraft, V, phi, gamma, tol=tol)
    bad = unphysical(z, V, phi, gamma, P, climb=climb)[0] if res[0] < tol else ""
    if bad:
        res = np.array([np.inf])  # a spurious root: try the continuation from wings level
    if not res[0] < tol:
        # Continuation in bank from wings level, each step from the last.
        zc = None
        for ph in np.linspace(0.0, phi, 16)[1:] if phi != 0 else [phi]:
            zc, rc, ic = solve_trim(aircraft, V, ph, gamma, z0=zc, tol=tol)
            if not rc[0] < tol:
                break
        if zc is not None and rc[0] < tol and ph == phi:
            if not unphysical(zc, V, phi, gamma, P, climb=climb)[0]:
                z, res, its, bad = zc, rc, its + ic, ""
    if bad or not res[0] < tol:
        # Is the turn beyond the stall? Find the bank at which this V and gamma
        # reach alpha_stall; a larger bank needs more lift than the stall gives.
        phi_s = stall_bank(aircraft, V, gamma)
        if phi_s is not None and abs(phi) >= phi_s:
            raise StallError(
                f"no gliding turn below the stall at {where}: at this speed and glide angle "
                f"alpha reaches alpha_stall = {math.degrees(aircraft.alpha_stall):g} deg at "
                f"a bank of {math.degrees(phi_s):.2f} deg")
    if bad:
        raise TrimError(f"no physical gliding turn found at {where}: {bad}")
    if not res[0] < tol:
        raise TrimError(f"no gliding turn found at {where}: best residual {res[0]:.3g} "
                        f"after {its[0]} Newton iterations (the turn may not exist: past a "
                        "fold of the trim equations)")
    return _finish(aircraft, V, phi, gamma, z[:, 0], res[0], int(its[0]), where)


def stall_bank(aircraft: Aircraft, V: float, gamma: float, *, tol=TRIM_TOL, max_iter=40):
    """Bank angle [rad] at which the gliding turn at V, gamma needs alpha_stall.

    Solves the trim equations with alpha fixed at alpha_stall and the bank
    as the unknown. Returns 0.0 if even wings level needs alpha_stall, or
    None if no such turn is found.
    """
    from ..validate import check_tolerance, instance, integer

    instance(aircraft, "aircraft", Aircraft)
    _scalars(V=V, gamma=gamma)
    check_condition(V, 0.0, gamma)
    tol = check_tolerance(tol)
    max_iter = integer(max_iter, "max_iter", lo=1, hi=10_000)
    ac = aircraft
    P = ac.param_vector()
    a_s = ac.alpha_stall
    de, CL = _stall_lift(ac)
    if not (ac.delta_e_min <= de <= ac.delta_e_max) or not CL > 0:
        return None  # the stall cannot be trimmed in pitch: no such bank
    n_s = 0.5 * ac.rho * V**2 * ac.S * CL / (ac.m * ac.g)
    if n_s <= math.cos(gamma):
        return 0.0
    phi = math.acos(min(1.0, math.cos(gamma) / n_s))
    z = initial_guess(ac, V, phi, gamma).reshape(7).copy()
    z[0], z[4] = a_s, de
    for _ in range(max_iter):
        R = model.trim_residual(z, phi, gamma, V, P)
        if np.max(np.abs(R)) < tol:
            return abs(phi) if abs(phi) < math.pi / 2 else None
        J = model.trim_jacobian(z, phi, gamma, V, P).copy()
        J[:, 0] = model.trim_dphi(z, phi, gamma, V, P)  # bank replaces alpha as unknown
        try:
            step = -np.linalg.solve(J, R)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(step)):
            return None
        phi += step[0]
        z[1:] += step[1:]
    return None


def _stall_lift(ac):
    """Elevator and lift coefficient of the pitch-trimmed stall (rates neglected)."""
    return ac.stall_lift(trimmed=True)


def _stall_speed(ac, gamma):
    """Wings-level trimmed stall speed at flight-path angle gamma [m/s], rates neglected."""
    return ac.stall_speed(1.0, gamma)


def _finish(aircraft, V, phi, gamma, z, res, its, where):
    alpha, beta, theta, psi_dot, de, da, dr = (float(v) for v in z)
    ac = aircraft
    if alpha >= ac.alpha_stall:
        raise StallError(f"the gliding turn at {where} needs alpha = {math.degrees(alpha):.2f} "
                         f"deg, at or above alpha_stall = {math.degrees(ac.alpha_stall):g} deg")
    if not abs(theta) < math.pi / 2:
        raise TrimError(f"no gliding turn at {where}: pitch attitude {math.degrees(theta):.1f} "
                        "deg is beyond +-90 deg")
    for name, val, lo, hi in (("elevator", de, ac.delta_e_min, ac.delta_e_max),
                              ("aileron", da, -ac.delta_a_max, ac.delta_a_max),
                              ("rudder", dr, -ac.delta_r_max, ac.delta_r_max)):
        if not lo <= val <= hi:
            raise TrimError(f"the gliding turn at {where} needs {name} {math.degrees(val):.1f} "
                            f"deg, beyond its travel [{math.degrees(lo):g}, "
                            f"{math.degrees(hi):g}] deg")
    p = -psi_dot * math.sin(theta)
    q = psi_dot * math.sin(phi) * math.cos(theta)
    r = psi_dot * math.cos(phi) * math.cos(theta)
    x = np.array([alpha, beta, p, q, r, phi, theta])
    u = np.array([de, da, dr])
    n = float(model.outputs(x, u, V, ac.param_vector())[2])
    radius = V * math.cos(gamma) / abs(psi_dot) if psi_dot != 0 else math.inf
    return GlidingTurn(
        aircraft=ac, V=float(V), phi=float(phi), gamma=float(gamma), alpha=alpha, beta=beta,
        theta=theta, psi_dot=psi_dot, p=p, q=q, r=r, delta_e=de, delta_a=da, delta_r=dr,
        load_factor=n, turn_radius=radius, Cs=float(ac.spiral_coefficient(alpha)),
        Cl_alpha=float(ac.cross_coupling(alpha, r, V)), residual=float(res), iterations=its)


def longitudinal_quasi_equilibrium(aircraft: Aircraft, x, u, V, *, tol=1e-12, max_iter=50):
    """Solve alpha' = q' = 0 for (alpha, q), the other states frozen (Sec. V of [1]_).

    Step (a) of the second linearisation (the model reference, section Linearisations).

    Parameters
    ----------
    x : ndarray, shape (7,)
        State whose beta, p, r, phi, theta are frozen; its alpha, q start Newton.
    u : ndarray, shape (3,)
        Controls (with the stepped elevator) [rad].
    V : float
        Speed [m/s].

    Returns
    -------
    ndarray, shape (7,)
        x1: x with alpha, q replaced by the quasi-equilibrium values.

    Raises
    ------
    TrimError
        Newton did not converge.
    """
    P = aircraft.param_vector()
    x1 = np.array(x, float)
    idx = [0, 3]
    for _ in range(max_iter):
        f = model.rhs(x1, u, V, P)[idx]
        if np.max(np.abs(f)) < tol:
            return x1
        A, _B = model.jacobians(x1, u, V, P)
        x1[idx] -= np.linalg.solve(A[np.ix_(idx, idx)], f)
    raise TrimError(f"longitudinal quasi-equilibrium not found: residual "
                    f"{np.max(np.abs(model.rhs(x1, u, V, P)[idx])):.3g}")


# -- the post-pull equilibrium (Sec. III.C of [1]_) ------------------------------

@dataclass(frozen=True)
class SteadyState:
    """A steady turn with the controls fixed at given values (all SI, radians).

    The "new equilibrium" of Sec. III.C of [1]_: after the elevator step, with
    aileron and rudder held, the aircraft tends to a steady spiral (if this
    equilibrium is stable) with its own alpha, bank and glide angle.

    Attributes
    ----------
    V : float
        Speed [m/s].
    u : ndarray, shape (3,)
        The fixed controls delta_e, delta_a, delta_r [rad].
    x : ndarray, shape (7,)
        alpha, beta, p, q, r, phi, theta [rad, rad/s].
    psi_dot : float
        Turn rate [rad/s].
    gamma : float
        Flight-path angle, Eq. (8) [rad].
    load_factor : float
        Lift over weight [-].
    eigenvalues : ndarray, shape (7,)
        Of the exact Jacobian df/dx there [1/s].
    residual : float
        Max abs of the 5 equations solved.
    """

    V: float
    u: np.ndarray
    x: np.ndarray
    psi_dot: float
    gamma: float
    load_factor: float
    eigenvalues: np.ndarray
    residual: float

    @property
    def stable(self) -> bool:
        """All eigenvalues in the open left half-plane."""
        return bool(np.all(self.eigenvalues.real < 0))

    @property
    def alpha(self) -> float:
        return float(self.x[0])

    @property
    def phi(self) -> float:
        return float(self.x[5])

    @property
    def theta(self) -> float:
        return float(self.x[6])

    def slow_mode(self):
        """(damping ratio, natural frequency [rad/s]) of the least damped eigenvalue."""
        lam = self.eigenvalues[np.argmax(self.eigenvalues.real)]
        wn = abs(lam)
        return (-lam.real / wn if wn > 0 else math.nan), wn

    def as_dict(self, degrees: bool = True) -> dict:
        """The numbers, angles in deg (and rates in deg/s) if `degrees`."""
        k = 180 / math.pi if degrees else 1.0
        s = "_deg" if degrees else ""
        zeta, wn = self.slow_mode()
        return {"V" + ("_m_s" if degrees else ""): self.V,
                "delta_e" + s: self.u[0] * k, "delta_a" + s: self.u[1] * k,
                "delta_r" + s: self.u[2] * k, "alpha" + s: self.x[0] * k,
                "beta" + s: self.x[1] * k, "phi" + s: self.x[5] * k, "theta" + s: self.x[6] * k,
                "gamma" + s: self.gamma * k, "psi_dot" + ("_deg_s" if degrees else ""):
                self.psi_dot * k, "load_factor": self.load_factor, "stable": self.stable,
                "slow_mode_zeta": zeta, "slow_mode_wn" + ("_rad_s" if degrees else ""): wn,
                "eigenvalues" + ("_1_s" if degrees else ""):
                [[float(v.real), float(v.imag)] for v in self.eigenvalues],
                "residual": self.residual}


def _steady_x(z):
    alpha, beta, theta, phi, psid = z
    return np.array([alpha, beta, -psid * math.sin(theta),
                     psid * math.sin(phi) * math.cos(theta),
                     psid * math.cos(phi) * math.cos(theta), phi, theta])


def _steady_newton(P, V, u, z, tol, max_iter):
    """Newton on Eqs. (1)-(5) = 0 in z = (alpha, beta, theta, phi, psi_dot)."""
    for _ in range(max_iter):
        x = _steady_x(z)
        R = model.rhs(x, u, V, P)[:5]
        res = float(np.max(np.abs(R)))
        if not math.isfinite(res):
            return z, math.inf
        if res < tol:
            return z, res
        A, _B = model.jacobians(x, u, V, P)
        alpha, beta, theta, phi, psid = z
        # dx/dz, columns (alpha, beta, theta, phi, psi_dot)
        dx = np.zeros((7, 5))
        dx[0, 0] = dx[1, 1] = 1.0
        dx[2, 2], dx[2, 4] = -psid * math.cos(theta), -math.sin(theta)
        dx[3, 2] = -psid * math.sin(phi) * math.sin(theta)
        dx[3, 3] = psid * math.cos(phi) * math.cos(theta)
        dx[3, 4] = math.sin(phi) * math.cos(theta)
        dx[4, 2] = -psid * math.cos(phi) * math.sin(theta)
        dx[4, 3] = -psid * math.sin(phi) * math.cos(theta)
        dx[4, 4] = math.cos(phi) * math.cos(theta)
        dx[5, 3] = dx[6, 2] = 1.0
        try:
            step = -np.linalg.solve(A[:5] @ dx, R)
        except np.linalg.LinAlgError:
            return z, res
        lam = 1.0
        for _ls in range(20):
            trial = z + lam * step
            tr = float(np.max(np.abs(model.rhs(_steady_x(trial), u, V, P)[:5])))
            if tr < res:
                break
            lam /= 2
        z = trial
    x = _steady_x(z)
    return z, float(np.max(np.abs(model.rhs(x, u, V, P)[:5])))


def check_elevator_step(turn: GlidingTurn, d_delta_e: float) -> None:
    """Refuse an elevator step [rad] that is not finite or puts the elevator beyond
    its travel from `turn` (an InputError naming both, in degrees)."""
    from ..validate import instance, real

    instance(turn, "turn", GlidingTurn)
    d_delta_e = real(d_delta_e, "elevator step d_delta_e", unit="rad")
    ac = turn.aircraft
    de = turn.delta_e + d_delta_e
    if not ac.delta_e_min <= de <= ac.delta_e_max:
        raise InputError(
            f"elevator step {math.degrees(d_delta_e):g} deg puts the elevator at "
            f"{math.degrees(de):.4g} deg, beyond its travel [{math.degrees(ac.delta_e_min):g}, "
            f"{math.degrees(ac.delta_e_max):g}] deg")


def steady_state(turn: GlidingTurn, d_delta_e: float, *, tol: float = 1e-11,
                 n_steps: int = 20) -> SteadyState:
    """The steady turn with the controls fixed after an elevator step (Sec. III.C of [1]_).

    With the elevator at ``turn.delta_e + d_delta_e`` and aileron and rudder
    at their trim values, solve Eqs. (1)-(5) = 0 with the steady-turn
    kinematics (p, q, r from the turn rate, as in the trim) for alpha, beta,
    theta, phi and the turn rate; the glide angle follows from Eq. (8). The
    solution is continued from the trim (d = 0, where it is the trim
    itself) in `n_steps` steps of the elevator, so that it is the branch the
    response can reach.

    Parameters
    ----------
    turn : GlidingTurn
        The trim before the step.
    d_delta_e : float
        Elevator step [rad].

    Returns
    -------
    SteadyState

    Raises
    ------
    InputError
        A non-finite step, or one beyond the elevator's travel.
    TrimError
        The continuation lost the branch (no steady turn near it).
    """
    from ..validate import integer, positive

    check_elevator_step(turn, d_delta_e)
    tol = positive(tol, "tol", hi=1e-6)
    n_steps = integer(n_steps, "n_steps", lo=1, hi=10_000)
    ac = turn.aircraft
    P = ac.param_vector()
    V = turn.V
    z = np.array([turn.alpha, turn.beta, turn.theta, turn.phi, turn.psi_dot])
    res = 0.0
    for k in range(1, n_steps + 1):
        u = np.array([turn.delta_e + d_delta_e * k / n_steps, turn.delta_a, turn.delta_r])
        z, res = _steady_newton(P, V, u, z, tol, 50)
        if not res < tol or not abs(z[3]) < math.pi / 2 or not abs(z[2]) < math.pi / 2:
            raise TrimError(
                f"no steady turn found with the elevator at "
                f"{math.degrees(u[0]):.2f} deg and aileron, rudder held (residual {res:.3g} "
                f"at {100 * k / n_steps:.0f} % of the step)")
    x = _steady_x(z)
    A, _B = model.jacobians(x, u, V, P)
    gamma, _gd, nz, _cy = (float(v) for v in model.outputs(x, u, V, P))
    return SteadyState(V=float(V), u=u, x=x, psi_dot=float(z[4]), gamma=gamma,
                       load_factor=nz, eigenvalues=np.linalg.eigvals(A), residual=res)


def turn_of(start) -> GlidingTurn:
    """The :class:`GlidingTurn` of `start`: itself, or the states and controls
    (:attr:`SpeedFreeTurn.turn`) of a speed-free trim."""
    return getattr(start, "turn", start)


# -- the gliding turn with speed free ---------------------------------------------

@dataclass(frozen=True)
class SpeedFreeTurn:
    """A gliding turn of the speed-free model (:data:`spiralctl.model.flight.SPEED_FREE`).

    Forces along the stability x-axis (drag, thrust) enter only the
    along-path force equation, so the states and controls are those of the
    constant-speed trim (:attr:`turn`, Eqs. 9-10 of [1]_), and the thrust
    is the one more unknown, fixed by V' = 0:
    ``T = D - Y tan(beta) + m g sin(gamma) / cos(beta)``. A descent steeper
    than the natural glide needs T < 0: a drag device (air brake, spoilers),
    which a light aircraft does not have. Such a trim is returned, flagged by
    :attr:`needs_drag_device` (the CLI says so), not refused: it is the
    starting point of the paper's Fig. 4 case.

    Attributes
    ----------
    turn : GlidingTurn
        States, controls and everything else of the trim (its attributes are
        also reachable on this object: ``sft.alpha``, ``sft.x7``...).
    thrust : float
        Thrust that trims the turn [N] (negative: a drag device).
    drag : float
        Drag D [N].
    thrust_law : ThrustLaw
        The law flown from this trim (``"trim"``: T held at :attr:`thrust`).
    power_off : bool
        gamma was solved for with the idle thrust (:func:`trim_power_off`).
    """

    turn: GlidingTurn
    thrust: float
    drag: float
    thrust_law: object
    power_off: bool = False

    def __getattr__(self, name):
        if name == "turn":  # not yet set (unpickling)
            raise AttributeError(name)
        return getattr(self.turn, name)

    @property
    def needs_drag_device(self) -> bool:
        """The trim needs negative thrust (T < 0, beyond rounding: 1e-9 of the weight)."""
        ac = self.turn.aircraft
        return self.thrust < -1e-9 * ac.m * ac.g

    @property
    def x(self) -> np.ndarray:
        """State [alpha, beta, p, q, r, phi, theta, V], shape (8,)."""
        return np.append(self.turn.x, self.turn.V)

    @property
    def x7(self) -> np.ndarray:
        """The constant-speed state (7,)."""
        return self.turn.x

    def as_dict(self, degrees: bool = False) -> dict:
        """:meth:`GlidingTurn.as_dict` with thrust, drag and the flags."""
        d = self.turn.as_dict(degrees)
        d.update(model="speed-free", thrust_N=self.thrust, drag_N=self.drag,
                 needs_drag_device=self.needs_drag_device, power_off=self.power_off,
                 thrust_model=self.thrust_law.kind,
                 thrust_law={"T_0_N": self.thrust_law.T_0, "T_1_N_s_m": self.thrust_law.T_1})
        return d


def speed_free_turn(turn: GlidingTurn, thrust: str | None = None, *,
                    power_off: bool = False) -> SpeedFreeTurn:
    """The speed-free trim of a constant-speed trim: the thrust that holds V' = 0.

    Parameters
    ----------
    turn : GlidingTurn
    thrust : str, optional
        Thrust law flown from it (``"trim"``, ``"idle"``, ``"max"``); default
        the aircraft's ``[propulsion] thrust``.
    """
    from ..aircraft.aircraft_file import THRUST_MODELS
    from ..validate import choice, flag, instance
    from . import flight as models

    instance(turn, "turn", GlidingTurn)
    if thrust is not None:
        choice(thrust, "thrust", THRUST_MODELS)
    flag(power_off, "power_off")
    ac = turn.aircraft
    P = models.free_params(ac)
    T_req = float(models.trim_thrust(turn.x, turn.u, turn.V, P))
    kind = ac.thrust_model if thrust is None else thrust
    law = models.ThrustLaw("trim", T_req, 0.0) if kind == "trim" else \
        models.thrust_law(ac, turn, kind)
    drag = float(models.SPEED_FREE.outputs(np.append(turn.x, turn.V), turn.u, None, P)[5])
    return SpeedFreeTurn(turn=turn, thrust=T_req, drag=drag, thrust_law=law,
                         power_off=power_off)


def trim_speed_free(aircraft: Aircraft, V: float, phi: float, gamma: float, *,
                    thrust: str | None = None, tol: float = TRIM_TOL) -> SpeedFreeTurn:
    """Trim the gliding turn of the speed-free model; the thrust is a trim unknown.

    Parameters
    ----------
    aircraft : Aircraft
        Needs a drag model.
    V, phi, gamma : float
        Speed [m/s], bank [rad], flight-path angle [rad].
    thrust : str, optional
        The thrust law to fly from the trim (default ``[propulsion] thrust``).

    Returns
    -------
    SpeedFreeTurn
        Its ``thrust`` [N] is the trim thrust; ``needs_drag_device`` flags
        T < 0 (a glide steeper than the natural one at this V and bank).

    Raises
    ------
    InputError, StallError, TrimError
        As :func:`trim`; InputError also if the aircraft has no drag model.
    """
    from ..aircraft.aircraft_file import THRUST_MODELS
    from ..validate import choice, instance
    from . import flight as models

    instance(aircraft, "aircraft", Aircraft)
    if thrust is not None:
        choice(thrust, "thrust", THRUST_MODELS)
    models.free_params(aircraft)  # a drag model, or a clear error
    return speed_free_turn(trim(aircraft, V, phi, gamma, tol=tol), thrust)


def trim_power_off(aircraft: Aircraft, V: float, phi: float, *, tol: float = TRIM_TOL,
                   gamma_tol: float = 1e-11) -> SpeedFreeTurn:
    """The power-off gliding turn: gamma such that the idle thrust trims (V, phi).

    The trim thrust ``T(gamma)`` of :func:`trim_speed_free` falls as the
    glide steepens (weight's along-path component ``m g sin(gamma)``);
    the root of ``T(gamma) = idle_thrust`` is bracketed from the estimate
    ``gamma = -atan(D / L)`` and solved by Brent's method
    (:func:`scipy.optimize.brentq`), each evaluation a full trim.

    Parameters
    ----------
    aircraft : Aircraft
    V, phi : float
        Speed [m/s] and bank [rad].

    Returns
    -------
    SpeedFreeTurn
        ``power_off`` True; the thrust law flown from it is the idle thrust.

    Raises
    ------
    StallError, TrimError
        No power-off glide at this speed and bank (e.g. beyond the stall).
    """
    from scipy.optimize import brentq

    from ..validate import check_tolerance, instance, positive
    from . import flight as models

    instance(aircraft, "aircraft", Aircraft)
    _scalars(V=V, phi=phi)
    check_condition(V, phi, 0.0)
    tol = check_tolerance(tol)
    gamma_tol = positive(gamma_tol, "gamma_tol", hi=0.1)
    T_idle = float(aircraft.idle_thrust)
    P = models.free_params(aircraft)
    where = f"V = {V:g} m/s, phi = {math.degrees(phi):g} deg"

    def excess(g):
        t = trim_quiet(aircraft, V, phi, g, tol=tol)  # (the final trim warns, once)
        return float(models.trim_thrust(t.x, t.u, t.V, P)) - T_idle

    # First estimate: the wings-level polar at the lift of the turn.
    n = 1.0 / math.cos(phi)
    CL = n * aircraft.m * aircraft.g / (0.5 * aircraft.rho * V**2 * aircraft.S)
    alpha = (CL - aircraft.deriv("CL0")) / aircraft.deriv("CLa")
    CD = float(np.polynomial.polynomial.polyval(alpha, aircraft.drag))
    g0 = -math.atan(CD / CL)
    lo, hi = g0 - math.radians(2), g0 + math.radians(2)
    try:
        flo, fhi = excess(lo), excess(hi)
        for _ in range(20):
            if flo <= 0 <= fhi:
                break
            if flo > 0:
                lo = max(lo - math.radians(5), -math.radians(89))
                flo = excess(lo)
            if fhi < 0:
                hi = min(hi + math.radians(5), math.radians(89))
                fhi = excess(hi)
        else:
            raise TrimError(f"no power-off gliding turn at {where}: the idle thrust "
                            f"{T_idle:g} N is not bracketed")
    except TrimError as e:
        raise type(e)(f"no power-off gliding turn at {where}: {e}") from None
    gamma = brentq(excess, lo, hi, xtol=gamma_tol)
    t = trim(aircraft, V, phi, gamma, tol=tol)
    return speed_free_turn(t, "idle", power_off=True)
