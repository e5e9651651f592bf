"""Nonlinear responses to an elevator step from a gliding turn (Sec. III of [1]_).

From a trimmed :class:`~spiralctl.model.trim.GlidingTurn`, the elevator steps by
``d_delta_e`` at t = 0 while aileron and rudder stay at their trim values
(controls fixed; the model reference, responses). The dynamics of Eqs.
(1)-(5) are integrated with :func:`scipy.integrate.solve_ivp` (DOP853,
``rtol = 1e-8``, ``atol = 1e-10`` by default) with the attitude as a unit
quaternion (:func:`spiralctl.model.numeric.rhs_q`), which has no singularity: a pull
that loops the aircraft through theta = 90 deg is an ordinary trajectory.
phi, theta and the heading psi are outputs, and the 3-D position (north,
east, height up) is integrated for the flight path of paper Fig. 2.

The integration stops, with its own status, when alpha reaches
alpha_stall: past it the model says nothing true. The verdicts are those of
:mod:`spiralctl.analysis.criteria`.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Secs. III-IV, Eqs. (1)-(8), (21) (full reference: the model reference, section
   The paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..codes import BATCH_STATUS, COMPLETED, STALLED
from ..errors import InputError, NumericalError
from ..model import numeric as model
from ..model.trim import GlidingTurn, turn_of
from . import criteria

__all__ = [
    "Response",
    "simulate",
    "RTOL",
    "ATOL",
    "STATUS",
    "BatchResult",
    "BATCH_STATUS",
]

RTOL = 1e-8
ATOL = 1e-10
#: The integrator's largest step [s]. Unbounded, DOP853's steps on a held
#: turn (a response that barely moves) grew to seconds, and its interpolant
#: between them put excursions of 1e-8 to 1e-6 into sin(gamma): a level 45
#: deg turn held by no pull read as recovered at t* = 9.4 s (V = 35 m/s, the
#: paper's aircraft). Within 0.5 s steps sin(gamma) stays at round-off (1e-13).
H_MAX = 0.5
#: Meaning of each ``Response.status``.
STATUS = {
    "completed": "integrated to the horizon",
    "stalled": "alpha reached alpha_stall; integration stopped",
    "failed": "the integrator failed",
}
#: scipy's solve_ivp, imported on the first call of :func:`simulate`.
solve_ivp = None
#: Largest number of output samples of one response (T / dt + 1).
MAX_SAMPLES = 2_000_000


#: The methods of :func:`scipy.integrate.solve_ivp` (a class of its own may be given too).
METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


def _check_method(method) -> None:
    if isinstance(method, type):  # an OdeSolver subclass: solve_ivp checks it
        return
    from ..validate import choice

    choice(method, "method", METHODS)


@dataclass(frozen=True)
class Response:
    """A nonlinear response (SI, radians).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time [s].
    x : ndarray, shape (7, N)
        alpha, beta, p, q, r, phi, theta [rad, rad/s]; phi and theta are
        the 3-2-1 Euler angles of the integrated quaternion (phi unwrapped
        along the history).
    u : ndarray, shape (3, N)
        delta_e, delta_a, delta_r [rad].
    gamma, gamma_dot : ndarray, shape (N,)
        Flight-path angle, Eq. (8) [rad], and its rate [rad/s].
    load_factor : ndarray, shape (N,)
        Lift over weight [-].
    psi : ndarray, shape (N,)
        Heading [rad] (unwrapped).
    position : ndarray, shape (3, N)
        North, east, height (up) from the start [m].
    quaternion : ndarray, shape (4, N)
        Attitude e0..e3, body to north-east-down (as integrated).
    status : str
        One of :data:`STATUS`.
    t_recovery : float or None
        First t* with gamma > 0 and gamma_dot > 0 (Eq. 21) [s], or None.
    recovered : bool
        The Eq. (21) verdict (:mod:`spiralctl.analysis.criteria`): t* met and alpha
        below alpha_stall throughout.
    sustained : bool
        The ``sustained`` verdict (:mod:`spiralctl.analysis.criteria`).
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
    quaternion: np.ndarray | None = field(default=None, repr=False)
    sustained: bool = False
    #: Speed history [m/s], shape (N,) (constant for the constant-speed model).
    V: np.ndarray | None = field(default=None, repr=False)
    #: The flight model integrated (:mod:`spiralctl.model.flight`).
    model: str = "constant-speed"
    #: Thrust history [N] (speed-free model), else None.
    thrust: np.ndarray | None = field(default=None, repr=False)
    #: gamma at t* [rad], from the integrator's dense output (None if no t*).
    gamma_recovery: float | None = None
    #: North, east, height at t* [m], from the integrator's dense output (None if no t*).
    position_recovery: np.ndarray | None = field(default=None, repr=False)
    #: Lowest height over [0, t*] [m] (None if no t*): the samples, and the dense
    #: output at t* and at each upward crossing of gamma = 0 before it (where the
    #: height has its minima).
    height_min_recovery: float | None = None

    @property
    def overspeed(self) -> bool:
        """V exceeded the aircraft's never-exceed speed V_NE somewhere."""
        return self.V is not None and bool(np.max(self.V) > self.turn.aircraft.V_NE)

    @property
    def overstress(self) -> bool:
        """The load factor exceeded the aircraft's limit load factor somewhere."""
        return bool(np.max(self.load_factor) > self.turn.aircraft.n_limit)

    def __getattr__(self, name):
        # Named access to the state histories: resp.alpha, resp.phi, ...
        if name in model.STATE_NAMES:
            return self.x[model.STATE_NAMES.index(name)]
        if name in model.INPUT_NAMES:
            return self.u[model.INPUT_NAMES.index(name)]
        raise AttributeError(name)

    @property
    def height_lost(self) -> float:
        """Height lost from the start to t* (or to the end if no t*) [m]; at t* from
        the integrator's dense output (:attr:`height_min_recovery`)."""
        if self.t_recovery is not None and self.height_min_recovery is not None:
            return float(-min(self.height_min_recovery, 0.0))
        tend = self.t_recovery if self.t_recovery is not None else self.t[-1]
        h = np.interp(tend, self.t, self.position[2])
        return float(-min(np.min(self.position[2][self.t <= tend], initial=0.0), h))

    @property
    def height_lost_total(self) -> float:
        """Height lost from the start to the lowest point of the whole run [m]."""
        return float(-min(np.min(self.position[2]), 0.0))

    @property
    def verdicts(self) -> dict:
        """Both verdicts by criterion name (:data:`spiralctl.analysis.criteria.CRITERIA`)."""
        return {"eq21": bool(self.recovered), "sustained": bool(self.sustained)}

    @property
    def dives_after_recovery(self) -> bool:
        """Eq. (21) met, but the glide later gets steeper than at the start (by more
        than :data:`spiralctl.analysis.criteria.SIGN_TOL`)."""
        if self.t_recovery is None:
            return False
        g_star = self.gamma_recovery if self.gamma_recovery is not None else float(
            np.interp(self.t_recovery, self.t, self.gamma))
        return bool(np.min(self.gamma[self.t >= self.t_recovery], initial=g_star)
                    < self.turn.gamma - criteria.SIGN_TOL)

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
        if self.model != "constant-speed":
            cols["V_m_s"] = self.V
            cols["thrust_N"] = self.thrust
        return cols


def _gamma_and_rate(sg, sg_dot):
    """gamma = asin(sin gamma) and gamma_dot = (sin gamma)' / cos(gamma) (inf at 90 deg)."""
    sg = np.clip(sg, -1.0, 1.0)
    cg = np.sqrt(1.0 - sg**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        gd = np.where(cg > 0, sg_dot / np.where(cg > 0, cg, 1.0), np.sign(sg_dot) * np.inf)
    return np.arcsin(sg), gd


def simulate(turn: GlidingTurn, d_delta_e: float, T: float = 20.0, *,
             dt: float = 0.02, rtol: float = RTOL, atol: float = ATOL,
             control: Callable | None = None, method: str = "DOP853",
             controller=None, model=None, thrust: str | None = None,
             max_step: float = H_MAX) -> Response:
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
        ``control(t, x) -> u`` replacing the fixed controls (a recovery law);
        ``x`` is the 7-state Euler form (alpha, beta, p, q, r, phi, theta).
    controller : object, optional
        A dynamic controller integrated with the airframe (e.g.
        :class:`spiralctl.law.law.LawController`: a law flying rate-limited
        servos). It has ``n_states``, ``x0`` (shape (n_states,)),
        ``derivative(t, x, xc) -> xc_dot`` and ``output(t, x, xc) -> u``;
        ``x`` is the airframe state in its 7-state Euler form, ``xc`` the
        controller state. It flies all three surfaces, so `d_delta_e` must
        then be 0. Its states are returned as ``Response.xc``.
    method : str
        :func:`scipy.integrate.solve_ivp` method.
    max_step : float
        The integrator's largest step [s] (:data:`H_MAX`, as the batch
        engine's and the compiled kernel's).
    model : str or FlightModel, optional
        ``"constant-speed"`` (default, Eqs. 1-8 of [1]_) or ``"speed-free"``
        (:mod:`spiralctl.model.flight`: V a state). With speed free `turn` may be a
        :class:`~spiralctl.model.trim.SpeedFreeTurn` or a
        :class:`~spiralctl.model.trim.GlidingTurn` (the same states and controls);
        ``x`` given to `control` and `controller` then has 8 rows (V last).
    thrust : str, optional
        Speed free: the thrust law (``"trim"``, ``"idle"``, ``"max"``; default
        the turn's, or the aircraft's ``[propulsion] thrust``).

    Returns
    -------
    Response

    Raises
    ------
    InputError
        Non-finite or out-of-travel step, a non-positive horizon, or more
        output samples than :data:`MAX_SAMPLES`.
    """
    rtol, atol, max_step, dt = _check_options(turn, rtol, atol, max_step, dt, thrust, method,
                                              control, controller)
    _import_solver()
    mdl, turn, law = _flight(turn, model, thrust)
    _check_run(turn, d_delta_e, T, dt, max_step, control, controller)
    prob = _problem(mdl, turn, law, d_delta_e, T, control, controller)
    sol = _solve(prob, T, dt, method, rtol, atol, max_step)
    status, msg = _status(sol, prob, T)
    t, y = _history(sol)
    return _response(prob, sol, t, y, status, msg, d_delta_e, T)


def _check_options(turn, rtol, atol, max_step, dt, thrust, method, control, controller):
    """The checks of :func:`simulate`'s options that need no model; the tolerances,
    `max_step` and `dt` as checked."""
    from ..model.trim import SpeedFreeTurn
    from ..validate import instance, positive, tolerance

    instance(turn, "turn", (GlidingTurn, SpeedFreeTurn))
    rtol, atol = tolerance(rtol, "rtol"), tolerance(atol, "atol")
    max_step = positive(max_step, "max_step", unit="s")
    dt = positive(dt, "output interval dt", unit="s")
    if thrust is not None:
        from ..aircraft.aircraft_file import THRUST_MODELS
        from ..validate import choice

        choice(thrust, "thrust", THRUST_MODELS)
    _check_method(method)
    for nm, fn in (("control", control), ("controller", controller)):
        if fn is not None and not (callable(fn) if nm == "control" else
                                   hasattr(fn, "derivative") and hasattr(fn, "output")):
            raise InputError(f"{nm} must be {'a function' if nm == 'control' else 'a controller'}"
                             f" or None, got {type(fn).__name__}")
    return rtol, atol, max_step, dt


def _import_solver() -> None:
    """Bind :data:`solve_ivp` on the first call."""
    global solve_ivp
    if solve_ivp is None:  # scipy.integrate costs 0.4 s to import: only when needed
        from scipy.integrate import solve_ivp


def _flight(turn, model, thrust):
    """(the flight model, the GlidingTurn it starts from, the thrust law or None)."""
    from ..model.flight import get_model
    from ..model.trim import SpeedFreeTurn, speed_free_turn

    mdl = get_model(model)
    law = None
    if mdl.speed_free:
        sft = turn if isinstance(turn, SpeedFreeTurn) and thrust is None else \
            speed_free_turn(turn_of(turn), thrust)
        turn, law = sft.turn, sft.thrust_law
    else:
        turn = turn_of(turn)  # a SpeedFreeTurn's states and controls
    return mdl, turn, law


def _check_run(turn, d_delta_e, T, dt, max_step, control, controller) -> None:
    """The checks of the step, the horizon and the samples, and of the controls flown."""
    from ..model.trim import check_elevator_step
    from ..validate import check_finite, check_horizon

    check_elevator_step(turn, d_delta_e)
    # T finite and > 0, 0 < dt <= T, horizon and samples within the limits, before
    # any allocation
    check_horizon(T, dt)
    if not check_finite(max_step, "max_step") > 0:
        raise InputError(f"max_step must be a positive number of seconds, got {max_step!r}")
    if T / dt + 1 > MAX_SAMPLES:
        raise InputError(f"T / dt = {T / dt:.3g} output samples; at most {MAX_SAMPLES} "
                         "(raise dt or shorten T)")
    if controller is not None and (control is not None or d_delta_e != 0):
        raise InputError("a controller flies the elevator itself: pass d_delta_e = 0 "
                         "and no control function with it")


@dataclass(frozen=True)
class _Problem:
    """One response's integration: the model and its numbers, and what solve_ivp is given."""

    mdl: object                 # the flight model (spiralctl.model.flight)
    turn: GlidingTurn           # the start
    P: object                   # the model's parameters
    V: float                    # the trim speed [m/s]
    NQ: int                     # alpha, beta, p, q, r, e0..e3 (, V); then north, east, h; then xc
    nc: int                     # controller states
    flown: bool                 # the controls vary (a control function or a controller)
    uof: Callable               # uof(t, y) -> u
    f: Callable                 # the right-hand side f(t, y)
    events: list                # stall, climb, pull_up, spent
    y0: np.ndarray
    budget: int                 # the limit 'evaluations'
    u0: np.ndarray              # the fixed controls (trim and the elevator step)


def _problem(mdl, turn, law, d_delta_e, T, control, controller) -> _Problem:
    """The right-hand side, the controls flown, the events and the initial state."""
    from ..validate import limit

    ac = turn.aircraft
    de = turn.delta_e + d_delta_e
    P = mdl.params(ac, law)
    V = turn.V
    u0 = np.array([de, turn.delta_a, turn.delta_r])
    nc = 0 if controller is None else int(controller.n_states)
    NQ = mdl.n_qstates  # alpha, beta, p, q, r, e0..e3 (, V); then north, east, h; then xc

    def xe(y):  # the Euler view of the integrated state (7 states, or 8 with V)
        return mdl.euler_state(y[:NQ])[0]

    if nc:
        def uof(t, y):
            return controller.output(t, xe(y), y[NQ + 3:])
    elif control is not None:
        def uof(t, y):
            return control(t, xe(y))
    else:
        def uof(t, y):
            return u0

    # The work of one response is bounded (the limit "evaluations"): a response
    # that runs away (a rate growing without damping, an aircraft file with a
    # sign error) would otherwise take the integrator's steps down for minutes.
    # Once the budget is spent, the terminal event `spent` stops the run at the
    # time of that evaluation, and the response is "failed" up to there.
    budget = int(limit("evaluations"))
    calls = [0, T + 1.0]  # evaluations so far; the time at which the budget ran out

    def f(t, y):
        calls[0] += 1
        if calls[0] >= budget:  # (the earliest time evaluated since: within the next step)
            calls[1] = min(calls[1], t)
        u = uof(t, y)
        xd = mdl.rhs_q(y[:NQ], u, V, P)
        kd = mdl.ned_q(y[:NQ], V)
        if nc:
            return np.concatenate([xd, kd, controller.derivative(t, xe(y), y[NQ + 3:])])
        return np.concatenate([xd, kd])

    def stall(t, y):
        return y[0] - ac.alpha_stall
    stall.terminal, stall.direction = True, 1

    tol = criteria.SIGN_TOL

    def climb(t, y):  # sin(gamma), Eq. (8): crosses SIGN_TOL upwards
        return mdl.outputs_q(y[:NQ], uof(t, y), V, P)[0] - tol
    climb.terminal, climb.direction = False, 1

    def pull_up(t, y):  # d sin(gamma)/dt crosses SIGN_TOL upwards (t* if gamma > 0 then)
        return mdl.outputs_q(y[:NQ], uof(t, y), V, P)[1] - tol
    pull_up.terminal, pull_up.direction = False, 1

    def spent(t, y):  # > 0 until the evaluation budget runs out, then 0 at its time
        return calls[1] - t
    spent.terminal, spent.direction = True, -1

    y0 = np.concatenate([mdl.quaternion_state(mdl.state(turn)), [0.0, 0.0, 0.0]]
                        + ([np.asarray(controller.x0, float)] if nc else []))
    return _Problem(mdl=mdl, turn=turn, P=P, V=V, NQ=NQ, nc=nc,
                    flown=control is not None or bool(nc), uof=uof, f=f,
                    events=[stall, climb, pull_up, spent], y0=y0, budget=budget, u0=u0)


def _solve(prob: _Problem, T, dt, method, rtol, atol, max_step):
    """The solve_ivp run of `prob` over [0, T], sampled every `dt`, with dense output."""
    return solve_ivp(prob.f, (0.0, T), prob.y0, method=method, t_eval=_sample_times(T, dt),
                     rtol=rtol, atol=atol, max_step=max_step, events=prob.events,
                     dense_output=True)


def _status(sol, prob: _Problem, T) -> tuple:
    """(status, message) of a solve_ivp run (:data:`STATUS`)."""
    if sol.status == -1:
        return "failed", f"integrator failed: {sol.message}"
    if sol.status == 1 and sol.t_events[3].size:
        rates = np.degrees(np.max(np.abs(np.column_stack([sol.y[2:5], sol.y_events[3][0][2:5]])),
                                  axis=1))
        return "failed", (
            f"integrator stopped at t = {sol.t_events[3][0]:.3g} s of {T:g} s after "
            f"{prob.budget} right-hand-side evaluations (the limit 'evaluations'): the response "
            f"runs away (largest |p|, |q|, |r| {rates[0]:.3g}, {rates[1]:.3g}, {rates[2]:.3g}"
            f" deg/s)")
    if sol.status == 1 and sol.t_events[0].size:
        return "stalled", (f"alpha reached alpha_stall = "
                           f"{math.degrees(prob.turn.aircraft.alpha_stall):g}"
                           f" deg at t = {sol.t_events[0][0]:.2f} s")
    return "completed", STATUS["completed"]


def _history(sol) -> tuple:
    """(t, y): the samples, and the terminal event's point last so the history ends
    where it stopped."""
    t, y = sol.t, sol.y
    k = 3 if sol.t_events[3].size else 0
    if sol.t_events[k].size:
        t = np.append(t, sol.t_events[k][0])
        y = np.concatenate([y, sol.y_events[k][0][:, None]], axis=1)
    if t.size == 0:
        raise NumericalError(f"integration produced no output: {sol.message}")
    return t, y


def _response(prob: _Problem, sol, t, y, status, msg, d_delta_e, T) -> Response:
    """The outputs and the verdicts of the history (t, y) of `sol`."""
    mdl, uof, V, P, NQ, nc = prob.mdl, prob.uof, prob.V, prob.P, prob.NQ, prob.nc
    xq = y[:NQ]
    x, psi = mdl.euler_state(xq)
    x[5] = np.unwrap(x[5])
    psi = np.unwrap(psi)
    if prob.flown:
        u = np.stack([np.asarray(uof(ti, y[:, i]), float) for i, ti in enumerate(t)], axis=1)
    else:
        u = np.repeat(prob.u0[:, None], t.size, axis=1)
    sg, sgd, nz, _cy = mdl.outputs_q(xq, u, V, P)[:4]
    gamma, gamma_dot = _gamma_and_rate(sg, sgd)
    t_rec, at, sus = _verdicts(prob, sol, t, y, sg, sgd, gamma, x[5], status, T)
    return Response(turn=prob.turn, d_delta_e=float(d_delta_e), T=float(T), t=t, x=x, u=u,
                    gamma=gamma, gamma_dot=gamma_dot, load_factor=nz, psi=psi,
                    position=y[NQ:NQ + 3], status=status, message=msg, t_recovery=t_rec,
                    recovered=t_rec is not None and status != "stalled",
                    xc=y[NQ + 3:] if nc else None, quaternion=xq[5:9],
                    sustained=bool(sus),
                    V=xq[9].copy() if mdl.speed_free else np.full(t.size, float(V)),
                    model=mdl.name,
                    thrust=mdl.outputs_q(xq, u, V, P)[4] if mdl.speed_free else None,
                    gamma_recovery=None if at is None else at[0],
                    position_recovery=None if at is None else at[1],
                    height_min_recovery=None if at is None else at[2])


def _verdicts(prob: _Problem, sol, t, y, sg, sgd, gamma, phi, status, T) -> tuple:
    """(t* or None, :func:`_at_recovery`'s values at t* or None, the sustained verdict)."""
    mdl, uof, V, P, NQ = prob.mdl, prob.uof, prob.V, prob.P, prob.NQ
    # Eq. (21): the first t* with gamma > 0 and gamma_dot > 0 (events and samples).
    ev = list(sol.t_events[1])
    for te, ye in zip(sol.t_events[2], sol.y_events[2]):
        if mdl.outputs_q(ye[:NQ], uof(te, ye), V, P)[0] > criteria.SIGN_TOL:
            ev.append(te)
    t_rec = criteria.eq21_time(t, sg, sgd, ev)
    at = None if t_rec is None else _at_recovery(sol, t_rec, mdl, uof, V, P, NQ, t, y)
    # (the sustained verdict's lowest gamma over [t*, T] includes gamma(t*) itself,
    # inserted in time order: the last sample stays gamma(T))
    k = None if at is None else int(np.searchsorted(t, t_rec))
    ts, gs = (t, gamma) if at is None else (np.insert(t, k, t_rec), np.insert(gamma, k, at[0]))
    sus = criteria.sustained(ts, gs, phi, t_rec, prob.turn.gamma, T, stalled=status == "stalled",
                             reached_T=status == "completed")
    return t_rec, at, sus


def _sample_times(T, dt):
    """The output samples 0, dt, 2 dt, ... and T itself as the last (T need not be a
    multiple of dt; a last multiple within round-off of T becomes T)."""
    t_eval = np.arange(0.0, T + 0.5 * dt, dt)
    t_eval = t_eval[t_eval <= T]
    if T - t_eval[-1] > 1e-9 * dt:
        return np.append(t_eval, T)
    t_eval[-1] = T
    return t_eval


def _at_recovery(sol, t_rec, mdl, uof, V, P, NQ, t, y):
    """(gamma [rad], position [m], lowest height over [0, t*] [m]) at t* from the
    integrator's dense output, not interpolated between the output samples."""
    yr = sol.sol(t_rec)
    sg = mdl.outputs_q(yr[:NQ], uof(t_rec, yr), V, P)[0]
    gamma = float(np.arcsin(np.clip(sg, -1.0, 1.0)))
    pos = np.array(yr[NQ:NQ + 3], float)
    # the height's minima before t* are where gamma crosses 0 upwards: the
    # integrator's located 'climb' events (and the start, a sample)
    hs = [pos[2], *y[NQ + 2][t <= t_rec]]
    hs += [float(ye[NQ + 2]) for te, ye in zip(sol.t_events[1], sol.y_events[1]) if te <= t_rec]
    return gamma, pos, float(min(hs))


# -- batch integration (recovery maps) ------------------------------------------
#
# The maps of Figs. 6-7 of [1]_ (spiralctl.maps.recovery). ``simulate`` above stays
# the per-case reference (scipy solve_ivp, rtol 1e-8).
#
# The generated model broadcasts, so one call of the right-hand side serves a
# few thousand trajectories and amortises numpy's per-call overhead; each
# trajectory keeps its own adaptive Dormand-Prince step and stops as soon as
# its question is answered (see benchmarks/bench_map.py for the measured times).

# (the names of the codes in BatchResult.status: spiralctl.codes.BATCH_STATUS)

@dataclass(frozen=True)
class BatchResult:
    """Summary of n responses integrated together (SI, radians).

    Attributes
    ----------
    status : ndarray of int, shape (n,)
        Index into :data:`BATCH_STATUS`: ``completed`` (reached T), ``stalled``
        (alpha reached the stall limit), ``failed`` (step-size collapse or a
        non-finite state), ``recovered`` (stopped at t* because asked to).
    t_end : ndarray, shape (n,)
        Time the trajectory stopped [s].
    t_recovery : ndarray, shape (n,)
        First t* with gamma > 0 and gamma_dot > 0, Eq. (21) [s]; NaN if none
        before the trajectory stopped.
    gamma_min : ndarray, shape (n,)
        Lowest gamma up to t* (or to the end if no t*) [rad].
    height_lost : ndarray, shape (n,)
        Height lost from the start to t* (or to the end) [m], as
        :attr:`Response.height_lost`.
    alpha_max : ndarray, shape (n,)
        Largest alpha seen (step ends and a cubic interpolant inside steps) [rad].
    steps : ndarray of int, shape (n,)
        Accepted steps.
    load_factor_max : ndarray, shape (n,) or None
        Largest load factor (lift over weight) at the step ends [-].
    t_level : ndarray, shape (n,) or None
        First time |phi| < ``phi_level`` (linear interpolation inside the
        step) [s], NaN if never; None unless ``phi_level`` was given.
    xc_end : ndarray, shape (nc, n) or None
        Controller states where each trajectory stopped; None without a
        controller.
    gamma_min_after : ndarray, shape (n,) or None
        Lowest gamma from t* to the end [rad] (step ends and a cubic
        interpolant of sin gamma inside steps); NaN without t*.
    gamma_end, phi_end : ndarray, shape (n,) or None
        gamma and phi where the trajectory stopped [rad].
    height_lost_total : ndarray, shape (n,) or None
        Height lost from the start to the lowest point of the run [m].
    V_max : ndarray, shape (n,) or None
        Largest speed of the run (step ends) [m/s]: the speed itself at
        constant speed.
    """

    status: np.ndarray
    t_end: np.ndarray
    t_recovery: np.ndarray
    gamma_min: np.ndarray
    height_lost: np.ndarray
    alpha_max: np.ndarray
    steps: np.ndarray
    load_factor_max: np.ndarray | None = None
    t_level: np.ndarray | None = None
    xc_end: np.ndarray | None = None
    gamma_min_after: np.ndarray | None = None
    gamma_end: np.ndarray | None = None
    phi_end: np.ndarray | None = None
    height_lost_total: np.ndarray | None = None
    V_max: np.ndarray | None = None

    def status_names(self) -> np.ndarray:
        """:attr:`status` as strings."""
        return np.asarray(BATCH_STATUS, dtype=object)[self.status]

    def eq21(self) -> np.ndarray:
        """The Eq. (21) verdict of each run (:mod:`spiralctl.criteria`)."""
        return ~np.isnan(self.t_recovery) & (self.status != STALLED)

    def sustained(self, gamma0) -> np.ndarray:
        """The ``sustained`` verdict of each run (:mod:`spiralctl.analysis.criteria`);
        `gamma0` [rad], shape (n,) or scalar, the trim flight-path angles."""
        return self.eq21() & (self.status == COMPLETED) & criteria.sustained_from_summary(
            self.gamma_min_after, self.gamma_end, self.phi_end, gamma0)
