"""Nonlinear responses to an elevator step from a gliding turn (Sec. III of [1]_).

From a trimmed :class:`~spiralctl.trim.GlidingTurn`, the elevator steps by
``d_delta_e`` at t = 0 while aileron and rudder stay at their trim values
(controls fixed, model-spec section 5). Eqs. (1)-(7) are integrated with
:func:`scipy.integrate.solve_ivp` (DOP853, ``rtol = 1e-8``, ``atol = 1e-10``
by default), together with the heading psi and the 3-D position (north,
east, height up) for the flight path of paper Fig. 2.

The integration stops, with its own status, when theta nears +-90 deg (the
Euler-angle singularity of Eq. 6) or alpha reaches alpha_stall: past either
the model says nothing true.

References
----------
.. [1] Seed paper, Secs. III-IV, Eqs. (1)-(8), (21).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from . import model
from .errors import InputError, NumericalError
from .trim import GlidingTurn

__all__ = [
    "Response",
    "simulate",
    "THETA_MAX",
    "RTOL",
    "ATOL",
    "STATUS",
]

#: Integration stops when |theta| reaches this [rad] (Euler singularity at 90 deg).
THETA_MAX = math.radians(85.0)
RTOL = 1e-8
ATOL = 1e-10
#: Meaning of each ``Response.status``.
STATUS = {
    "completed": "integrated to the horizon",
    "stalled": "alpha reached alpha_stall; integration stopped",
    "euler_singularity": "|theta| reached theta_max (85 deg: Euler singularity near 90 deg); "
                         "integration stopped",
    "failed": "the integrator failed",
}


@dataclass(frozen=True)
class Response:
    """A nonlinear response (SI, radians).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time [s].
    x : ndarray, shape (7, N)
        alpha, beta, p, q, r, phi, theta [rad, rad/s].
    u : ndarray, shape (3, N)
        delta_e, delta_a, delta_r [rad].
    gamma, gamma_dot : ndarray, shape (N,)
        Flight-path angle, Eq. (8) [rad], and its rate [rad/s].
    load_factor : ndarray, shape (N,)
        Lift over weight [-].
    psi : ndarray, shape (N,)
        Heading [rad].
    position : ndarray, shape (3, N)
        North, east, height (up) from the start [m].
    status : str
        One of :data:`STATUS`.
    t_recovery : float or None
        First t* with gamma > 0 and gamma_dot > 0 (Eq. 21) [s], or None.
    recovered : bool
        Eq. (21) met with alpha < alpha_stall throughout [0, T].
    """

    turn: GlidingTurn = field(repr=False)
    d_delta_e: float
    T: float
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    gamma: np.ndarray = field(repr=False)
    gamma_dot: np.ndarray = field(repr=False)
    load_factor: np.ndarray = field(repr=False)
    psi: np.ndarray = field(repr=False)
    position: np.ndarray = field(repr=False)
    status: str
    message: str
    t_recovery: float | None
    recovered: bool
    #: Controller states (e.g. actuator positions) when a controller flew, else None.
    xc: np.ndarray | None = field(default=None, repr=False)

    def __getattr__(self, name):
        # Named access to the state histories: resp.alpha, resp.phi, ...
        if name in model.STATE_NAMES:
            return self.x[model.STATE_NAMES.index(name)]
        if name in model.INPUT_NAMES:
            return self.u[model.INPUT_NAMES.index(name)]
        raise AttributeError(name)

    @property
    def height_lost(self) -> float:
        """Height lost from the start to t* (or to the end if no t*) [m]."""
        tend = self.t_recovery if self.t_recovery is not None else self.t[-1]
        h = np.interp(tend, self.t, self.position[2])
        return float(-min(np.min(self.position[2][self.t <= tend], initial=0.0), h))

    def columns(self, degrees: bool = True) -> dict:
        """Time histories as named columns (deg, deg/s if `degrees`), for CSV."""
        k = (180 / math.pi) if degrees else 1.0
        suf = "_deg" if degrees else ""
        cols = {"t": self.t}
        for i, n in enumerate(model.STATE_NAMES):
            cols[n + (suf if n in ("alpha", "beta", "phi", "theta") else
                      ("_deg_s" if degrees else ""))] = self.x[i] * k
        for i, n in enumerate(model.INPUT_NAMES):
            cols[n + suf] = self.u[i] * k
        cols["gamma" + suf] = self.gamma * k
        cols["gamma_dot" + ("_deg_s" if degrees else "")] = self.gamma_dot * k
        cols["load_factor"] = self.load_factor
        cols["psi" + suf] = self.psi * k
        cols["north_m"], cols["east_m"], cols["height_m"] = self.position
        return cols


def simulate(turn: GlidingTurn, d_delta_e: float, T: float = 20.0, *,
             dt: float = 0.02, rtol: float = RTOL, atol: float = ATOL,
             control: Callable | None = None, method: str = "DOP853",
             theta_max: float = THETA_MAX, controller=None) -> Response:
    """Response of the nonlinear model to an elevator step from a gliding turn.

    Parameters
    ----------
    turn : GlidingTurn
        The trim (initial state and controls).
    d_delta_e : float
        Elevator step [rad]; negative is a nose-up pull.
    T : float
        Horizon [s].
    dt : float
        Output sample interval [s] (the integrator picks its own steps).
    rtol, atol : float
        Integrator tolerances.
    control : callable, optional
        ``control(t, x) -> u`` replacing the fixed controls (a recovery law).
    controller : object, optional
        A dynamic controller integrated with the airframe (e.g.
        :class:`spiralctl.law.LawController`: a law flying rate-limited
        servos). It has ``n_states``, ``x0`` (shape (n_states,)),
        ``derivative(t, x, xc) -> xc_dot`` and ``output(t, x, xc) -> u``;
        ``x`` is the airframe state (7,), ``xc`` the controller state. It
        flies all three surfaces, so `d_delta_e` must then be 0. Its states
        are returned as ``Response.xc``.
    method : str
        :func:`scipy.integrate.solve_ivp` method.
    theta_max : float
        Stop when |theta| reaches this [rad] (Euler singularity guard).

    Returns
    -------
    Response

    Raises
    ------
    InputError
        Non-finite or out-of-travel step, or a non-positive horizon.
    """
    ac = turn.aircraft
    if not math.isfinite(d_delta_e):
        raise InputError(f"elevator step must be a finite number, got {d_delta_e}")
    if not (math.isfinite(T) and T > 0):
        raise InputError(f"horizon T must be a finite number > 0 s, got {T}")
    if not (math.isfinite(dt) and 0 < dt <= T):
        raise InputError(f"output interval dt must be in (0, T], got {dt}")
    de = turn.delta_e + d_delta_e
    if not ac.delta_e_min <= de <= ac.delta_e_max:
        raise InputError(
            f"elevator step {math.degrees(d_delta_e):g} deg puts the elevator at "
            f"{math.degrees(de):.1f} deg, beyond its travel [{math.degrees(ac.delta_e_min):g}, "
            f"{math.degrees(ac.delta_e_max):g}] deg")
    if controller is not None and (control is not None or d_delta_e != 0):
        raise InputError("a controller flies the elevator itself: pass d_delta_e = 0 "
                         "and no control function with it")
    P = ac.param_vector()
    V = turn.V
    u0 = np.array([de, turn.delta_a, turn.delta_r])
    ufun = control if control is not None else (lambda t, x: u0)
    nc = 0 if controller is None else int(controller.n_states)

    def uof(t, y):  # controls at the full state y = [x, psi, position, controller states]
        return controller.output(t, y[:7], y[11:]) if nc else ufun(t, y[:7])

    def f(t, y):
        x = y[:7]
        xd = model.rhs(x, uof(t, y), V, P)
        kd = model.kinematics(x, y[7], V)
        if nc:
            return np.concatenate([xd, kd, controller.derivative(t, x, y[11:])])
        return np.concatenate([xd, kd])

    def stall(t, y):
        return y[0] - ac.alpha_stall
    stall.terminal, stall.direction = True, 1

    def euler(t, y):
        return abs(y[6]) - theta_max
    euler.terminal, euler.direction = True, 1

    def climb(t, y):  # sin(gamma), Eq. (8): recovery when it crosses 0 upwards
        return model.outputs(y[:7], uof(t, y), V, P)[0]
    climb.terminal, climb.direction = False, 1

    y0 = np.concatenate([turn.x, [0.0, 0.0, 0.0, 0.0]]
                        + ([np.asarray(controller.x0, float)] if nc else []))
    t_eval = np.arange(0.0, T + 0.5 * dt, dt)
    t_eval = t_eval[t_eval <= T]
    sol = solve_ivp(f, (0.0, T), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                    events=[stall, euler, climb])
    if sol.status == -1:
        status, msg = "failed", f"integrator failed: {sol.message}"
    elif sol.status == 1 and sol.t_events[0].size:
        status, msg = "stalled", (f"alpha reached alpha_stall = {math.degrees(ac.alpha_stall):g}"
                                  f" deg at t = {sol.t_events[0][0]:.2f} s")
    elif sol.status == 1 and sol.t_events[1].size:
        status, msg = "euler_singularity", (f"|theta| reached {math.degrees(theta_max):g} deg "
                                            f"at t = {sol.t_events[1][0]:.2f} s")
    else:
        status, msg = "completed", STATUS["completed"]
    t, y = sol.t, sol.y
    # Append the terminal event's point so the history ends where it stopped.
    for k in (0, 1):
        if sol.t_events[k].size:
            t = np.append(t, sol.t_events[k][0])
            y = np.concatenate([y, sol.y_events[k][0][:, None]], axis=1)
    if t.size == 0:
        raise NumericalError(f"integration produced no output: {sol.message}")
    x = y[:7]
    u = np.stack([np.asarray(uof(ti, y[:, i]), float) for i, ti in enumerate(t)], axis=1) \
        if control is not None or nc else np.repeat(u0[:, None], t.size, axis=1)
    gamma, gamma_dot, nz, _cy = model.outputs(x, u, V, P)
    # Eq. (21): first t* with gamma > 0 and gamma_dot > 0.
    cand = [float(tt) for tt in sol.t_events[2]]
    hit = np.flatnonzero((gamma > 0) & (gamma_dot > 0))
    if hit.size:
        cand.append(float(t[hit[0]]))
    t_rec = min(cand) if cand else None
    recovered = t_rec is not None and status == "completed"
    return Response(turn=turn, d_delta_e=float(d_delta_e), T=float(T), t=t, x=x, u=u,
                    gamma=gamma, gamma_dot=gamma_dot, load_factor=nz, psi=y[7],
                    position=y[8:11], status=status, message=msg, t_recovery=t_rec,
                    recovered=recovered, xc=y[11:] if nc else None)
