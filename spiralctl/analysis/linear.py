"""State-space models of the spiral dive (Sec. V of [1]_; the model reference, section
Linearisations).

Two linearizations of Eqs. (1)-(7), both made of the exact Jacobians that
the one sympy model generates (:func:`spiralctl.model.numeric.jacobians`); nothing is
differenced or re-derived at run time:

1. About the equilibrium gliding turn (paper Fig. 8):

   .. math:: \\Delta\\dot x = A_0 \\Delta x + B_0 \\Delta u .

2. About the longitudinal quasi-equilibrium (paper Fig. 9): with beta, p, r,
   phi, theta frozen at the trim and the stepped elevator, solve
   alpha' = q' = 0 for (alpha1, q1)
   (:func:`spiralctl.model.trim.longitudinal_quasi_equilibrium`), then integrate the
   first-order model about that point x1, u1, which is not an equilibrium:

   .. math:: \\dot x = f(x_1, u_1) + A_1 (x - x_1) + B_1 (u - u_1) .

Each is a :class:`LinearModel`, itself a ``control.StateSpace`` (a subclass) in
deviation variables with named states (alpha, beta, p, q, r, phi, theta), inputs
(delta_e, delta_a, delta_r) and outputs (the seven states and gamma, the
linearised Eq. 8 from :func:`spiralctl.model.numeric.gamma_gradient`), that
carries the operating point and the constant forcing f(x1, u1) beside its
matrices: python-control's functions take it as it is
(``control.step_response(about_turn(turn))``, ``control.bode_plot``,
``control.lqr``, ``control.feedback``). The signal names are the symbols
of the paper, in the SI units of :data:`SIGNAL_UNITS` (rad, rad/s, m/s).

:func:`nonlinear_system` is the nonlinear model as a ``control.nlsys``
(update function ``(t, x, u, params)`` from :func:`spiralctl.model.numeric.rhs`, the
same outputs), so that python-control's own tools apply to it.
:func:`compare_linear` runs the nonlinear model and both linear models from
the same trim and elevator step and measures how far each linear model is
from the nonlinear one.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. V, Figs. 8-9; Eqs. (1)-(8) (full reference: the model reference, section
   The paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from ..aircraft.aircraft_file import Aircraft
from ..errors import InputError
from ..model import numeric as _cs  # the module, where a `model=` argument shadows it
from ..model import numeric as model
from ..model.trim import V_MAX, GlidingTurn, longitudinal_quasi_equilibrium, turn_of
from .simulate import Response, simulate

__all__ = [
    "OUTPUT_NAMES",
    "NONLINEAR_OUTPUT_NAMES",
    "LinearModel",
    "SIGNAL_UNITS",
    "LinearResponse",
    "LinearComparison",
    "linearize",
    "about_turn",
    "about_quasi_equilibrium",
    "nonlinear_system",
    "compare_linear",
    "COMPARE_TOLERANCES",
    "RMS_WINDOW",
    "output_names",
]

#: Outputs of the linear models of this module: the seven states and gamma (Eq. 8).
OUTPUT_NAMES = tuple(model.STATE_NAMES) + ("gamma",)

#: Outputs of :func:`nonlinear_system`: those of the linear models, then
#: gamma_dot [rad/s], the load factor L/W [-] and the side-force coefficient
#: C_y [-] (:func:`spiralctl.model.numeric.outputs`), enough to pose the gliding-turn
#: trim of Eqs. (9)-(10) with ``control.find_operating_point``.
NONLINEAR_OUTPUT_NAMES = OUTPUT_NAMES + ("gamma_dot", "load_factor", "Cy")

#: Default tolerances [rad, rad/s] within which a linear model is said to
#: follow the nonlinear one (:func:`compare_linear`): 2 deg in phi and gamma,
#: 2 deg/s in p.
COMPARE_TOLERANCES = {"phi": math.radians(2.0), "gamma": math.radians(2.0),
                      "p": math.radians(2.0)}

#: Window of the RMS error metrics of :func:`compare_linear` [s].
#: Windows [0, w] of the RMS errors reported side by side [s].
RMS_WINDOWS = (5.0, 10.0, 20.0)
RMS_WINDOW = 10.0


#: Units of every signal name of this module's systems (SI, radians), the
#: convention of their python-control names: the states, inputs and outputs of
#: :class:`LinearModel` and of :func:`nonlinear_system` are named by these
#: symbols and measured in these units (so ``control.step_response`` of
#: phi to delta_a is in rad per rad, which is deg per deg too).
SIGNAL_UNITS = {
    "alpha": "rad", "beta": "rad", "p": "rad/s", "q": "rad/s", "r": "rad/s",
    "phi": "rad", "theta": "rad", "V": "m/s",
    "delta_e": "rad", "delta_a": "rad", "delta_r": "rad",
    "gamma": "rad", "gamma_dot": "rad/s", "load_factor": "-", "Cy": "-",
    "thrust": "N", "drag": "N",
}


class LinearModel(control.StateSpace):
    """A linear model about an operating point (SI, radians): a ``control.StateSpace``.

    .. math:: \\dot x = f_0 + A (x - x_0) + B (u - u_0), \\quad
              \\gamma \\approx \\gamma(x_0) + \\nabla\\gamma(x_0) (x - x_0)

    The object is the system (A, B, C, D) in deviation variables ``x - x0``,
    ``u - u0``, so python-control takes it as it is:
    ``control.step_response``, ``control.bode_plot``,
    ``control.frequency_response``, ``control.lqr``, ``control.feedback``,
    ``control.series``, ``control.ss2tf``, ``control.damp``,
    ``control.poles``. Its named signals are the states alpha, beta, p, q, r,
    phi, theta (and V, speed free), the inputs delta_e, delta_a, delta_r and
    the outputs :data:`OUTPUT_NAMES` (the states, then gamma; ``C = [I; d
    gamma/dx]``, ``D = 0``), each in the unit of :data:`SIGNAL_UNITS` (rad,
    rad/s, m/s; :attr:`units`). The operating point is kept beside the
    matrices.

    The results of python-control's operations (``feedback``, ``series``,
    ``*``, ``+``, indexing a subsystem, ``sample``) are plain
    ``control.StateSpace``: the operating point belongs to this model, not
    to a loop built from it (python-control names a loop's signals
    ``u[i]``, ``y[i]``, ``x[i]`` unless given ``inputs=lm.input_labels``,
    ``outputs=lm.output_labels``, ``states=lm.state_labels``). ``copy()``
    and pickling keep the class and the point.

    Parameters
    ----------
    sys : control.StateSpace
        (A, B, C, D) with the named signals above; its name is kept.
    x0, u0, f0, gamma0, V, kind, model
        The attributes below.
    turn : GlidingTurn, optional
        The trim, for a model about a gliding turn.

    Attributes
    ----------
    x0 : ndarray, shape (7,)
        Operating point [rad, rad/s] (speed free: shape (8,), V [m/s] last).
    u0 : ndarray, shape (3,)
        Controls at the operating point [rad].
    f0 : ndarray, shape (7,)
        f(x0, u0) [rad/s, rad/s^2]: zero about the gliding turn (by
        definition of the first linearization), the constant forcing about
        the quasi-equilibrium.
    gamma0 : float
        gamma(x0), Eq. (8) [rad].
    V : float
        Speed [m/s].
    kind : str
        ``"gliding turn"``, ``"quasi-equilibrium"`` or ``"operating point"``.
    model : str
        The flight model linearised (:mod:`spiralctl.model.flight`):
        ``"constant-speed"`` (7 states) or ``"speed-free"`` (8, V last).
    turn : GlidingTurn or None
        The trim the model was derived from (:func:`about_turn`,
        :func:`about_quasi_equilibrium`); None from :func:`linearize`.
    """

    def __init__(self, sys, *, x0, u0, f0, gamma0, V, kind, model="constant-speed",
                 turn=None):
        if not isinstance(sys, control.StateSpace):
            raise TypeError(f"LinearModel needs a control.StateSpace, got {type(sys).__name__}")
        super().__init__(sys.A, sys.B, sys.C, sys.D, name=sys.name,
                         states=list(sys.state_labels), inputs=list(sys.input_labels),
                         outputs=list(sys.output_labels))
        self.x0 = np.asarray(x0, float)
        self.u0 = np.asarray(u0, float)
        self.f0 = np.asarray(f0, float)
        self.gamma0 = float(gamma0)
        self.V = float(V)
        self.kind = str(kind)
        self.model = str(model)
        self.turn = turn

    @property
    def sys(self) -> "LinearModel":
        """The model itself (it is the ``control.StateSpace``; kept for code that
        wrote ``lm.sys``)."""
        return self

    @property
    def units(self) -> dict:
        """Signal name -> unit of every state, input and output (:data:`SIGNAL_UNITS`)."""
        names = list(self.state_labels) + list(self.input_labels) + list(self.output_labels)
        return {n: SIGNAL_UNITS[n] for n in names}

    @property
    def operating_point(self) -> tuple:
        """``(x0, u0)``: the absolute state and controls the deviations are taken from."""
        return self.x0, self.u0

    def __reduce__(self):
        # python-control's StateSpace keeps lambdas and does not pickle; the model is
        # rebuilt from its matrices, names and operating point (for process pools).
        return (_rebuild_linear_model,
                (self.A, self.B, self.C, self.D, self.name, list(self.state_labels),
                 list(self.input_labels), list(self.output_labels),
                 {"x0": self.x0, "u0": self.u0, "f0": self.f0, "gamma0": self.gamma0,
                  "V": self.V, "kind": self.kind, "model": self.model, "turn": self.turn}))

    def __str__(self):
        return (super().__str__() + f"\nOperating point: {self.kind}, {self.model}, "
                f"V = {self.V:g} m/s, gamma0 = {math.degrees(self.gamma0):.4g} deg")

    def response(self, x_init, u, T, dt=0.02) -> "LinearResponse":
        """Response of the linear model to constant controls from `x_init`.

        Parameters
        ----------
        x_init : array_like, shape (7,)
            Initial state (absolute, not a deviation) [rad, rad/s].
        u : array_like, shape (3,)
            Constant controls (absolute) [rad].
        T : float
            Horizon [s].
        dt : float
            Sample interval [s].

        Returns
        -------
        LinearResponse

        Notes
        -----
        The constant forcing f0 and the control deviation enter as inputs of
        an augmented ``control.StateSpace``; ``control.forced_response``
        integrates it exactly for inputs constant over each sample
        (zero-order hold), so the only error is that of the linear model.
        """
        from ..validate import reals

        n = self.A.shape[0]
        x_init = reals(x_init, "x_init", size=n).reshape(n)
        u = reals(u, "u", size=3).reshape(3)
        if isinstance(T, (bool, np.bool_)) or isinstance(dt, (bool, np.bool_)):
            raise InputError(f"T and dt must be numbers, got T = {T!r}, dt = {dt!r}")
        from ..validate import real

        T, dt = real(T, "horizon T", unit="s"), real(dt, "output interval dt", unit="s")
        if not (math.isfinite(T) and T > 0 and math.isfinite(dt) and 0 < dt <= T):
            raise InputError(f"need 0 < dt <= T finite, got T = {T}, dt = {dt}")
        from ..validate import check_horizon

        check_horizon(T, dt)
        t = np.arange(0.0, T + 0.5 * dt, dt)
        t = t[t <= T + 1e-12]
        aug = control.ss(self.A, np.column_stack([self.B, self.f0]), self.C,
                         np.column_stack([self.D, np.zeros(n + 1)]))
        w = np.concatenate([u - self.u0, [1.0]])
        res = control.forced_response(aug, t, np.repeat(w[:, None], t.size, axis=1),
                                      initial_state=x_init - self.x0)
        y = np.asarray(res.outputs)
        x = y[:n] + self.x0[:, None]
        gamma = y[n] + self.gamma0
        return LinearResponse(model=self, t=np.asarray(res.time), x=x, gamma=gamma)


def _rebuild_linear_model(A, B, C, D, name, states, inputs, outputs, fields):
    """A :class:`LinearModel` from what ``LinearModel.__reduce__`` keeps."""
    sys = control.ss(A, B, C, D, name=name, states=states, inputs=inputs, outputs=outputs)
    return LinearModel(sys, **fields)


@dataclass(frozen=True)
class LinearResponse:
    """Time history of a :class:`LinearModel` (SI, radians).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time [s].
    x : ndarray, shape (7, N)
        alpha ... theta (absolute) [rad, rad/s].
    gamma : ndarray, shape (N,)
        Linearised flight-path angle, Eq. (8) [rad].
    """

    model: LinearModel = field(repr=False)
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    gamma: np.ndarray = field(repr=False)

    def __getattr__(self, name):
        if name in model.STATE_NAMES:
            return self.x[model.STATE_NAMES.index(name)]
        if name == "V" and self.x.shape[0] == 8:  # speed free
            return self.x[7]
        raise AttributeError(name)


def output_names(mdl=None) -> tuple:
    """Outputs of a model's systems: its states and gamma (Eq. 8)."""
    from ..model.flight import get_model

    return tuple(get_model(mdl).state_names) + ("gamma",)


def _statespace(A, B, x0, name, mdl=None):
    from ..model.flight import get_model

    mdl = get_model(mdl)
    n = mdl.n_states
    C = np.vstack([np.eye(n), mdl.gamma_gradient(x0)[None, :]])  # [1] Eq. (8), linearised
    D = np.zeros((n + 1, 3))
    return control.ss(A, B, C, D, states=list(mdl.state_names),
                      inputs=list(mdl.input_names), outputs=list(output_names(mdl)), name=name)


def _free_law(aircraft, x0, u0, law):
    """The speed-free thrust law at an operating point: `law`, or the thrust that
    holds V' = 0 there."""
    from ..model.flight import ThrustLaw, free_params, trim_thrust

    if law is not None:
        return law
    return ThrustLaw("trim", float(trim_thrust(x0[:7], u0, x0[7], free_params(aircraft))))


def linearize(aircraft: Aircraft, x0, u0, V: float, *, kind: str = "operating point",
              name: str | None = None, model=None, thrust_law=None) -> LinearModel:
    """Exact linear model of Eqs. (1)-(8) of [1]_ about any point x0, u0.

    A = df/dx and B = df/du come from the generated sympy Jacobians; the
    point need not be an equilibrium (f(x0, u0) is kept as the forcing f0).

    Parameters
    ----------
    aircraft : Aircraft
    x0 : array_like, shape (7,)
        alpha, beta, p, q, r, phi, theta [rad, rad/s].
    u0 : array_like, shape (3,)
        delta_e, delta_a, delta_r [rad].
    V : float
        Speed [m/s].
    kind : str
        Label stored in the result.
    name : str, optional
        Name of the ``control.StateSpace``.
    model : str or FlightModel, optional
        ``"constant-speed"`` (default) or ``"speed-free"`` (then `x0` has 8
        entries, V last, and `V` is ignored).
    thrust_law : ThrustLaw, optional
        Speed free: the thrust law; default the thrust that holds V' = 0 at x0.

    Returns
    -------
    LinearModel
    """
    from ..model.flight import get_model
    from ..validate import instance, positive, reals

    instance(aircraft, "aircraft", Aircraft)
    mdl = get_model(model)
    x0 = reals(x0, "x0", size=mdl.n_states).reshape(mdl.n_states)
    u0 = reals(u0, "u0", size=3).reshape(3)
    V = positive(V, "V", hi=V_MAX, unit="m/s")
    for nm, v in (("kind", kind), ("name", name)):
        if not (isinstance(v, str) or (nm == "name" and v is None)):
            raise InputError(f"{nm} must be a str, got {type(v).__name__}")
    if mdl.speed_free:
        V = float(x0[7])
        P = mdl.params(aircraft, _free_law(aircraft, x0, u0, thrust_law))
    else:
        P = aircraft.param_vector()
    A, B = mdl.jacobians(x0, u0, V, P)
    f0 = mdl.rhs(x0, u0, V, P)
    gamma0 = float(mdl.outputs(x0, u0, V, P)[0])
    sys = _statespace(A, B, x0, name or f"linear about the {kind}", mdl)
    return LinearModel(sys, x0=x0, u0=u0, f0=f0, gamma0=gamma0, V=float(V), kind=kind,
                       model=mdl.name)


def about_turn(turn: GlidingTurn, model=None) -> LinearModel:
    """First linearization of Sec. V of [1]_: about the equilibrium gliding turn.

    ``dx' = A0 dx + B0 du`` (Fig. 8 of [1]_). The forcing f0 is set to zero
    (the trim residual, below ``spiralctl.model.trim.TRIM_TOL``, is dropped), so
    that the model is exactly the first one of the model reference, section Linearisations.

    Parameters
    ----------
    turn : GlidingTurn or SpeedFreeTurn
        The trim.
    model : str or FlightModel, optional
        ``"constant-speed"`` (default) or ``"speed-free"`` (thrust held at
        its trim value unless `turn` is a SpeedFreeTurn with another law).

    Returns
    -------
    LinearModel
        ``kind == "gliding turn"``.

    Examples
    --------
    >>> import math
    >>> from spiralctl.aircraft.aircraft_file import default_aircraft
    >>> from spiralctl.model.trim import trim
    >>> import control
    >>> lm = about_turn(trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5)))
    >>> isinstance(lm, control.StateSpace), lm.nstates, lm.ninputs, lm.output_labels[-1]
    (True, 7, 3, 'gamma')
    >>> resp = control.step_response(lm, 5.0, input=lm.input_index["delta_a"],
    ...                              output=lm.output_index["phi"])
    >>> round(float(resp.outputs[-1]), 2)  # phi per rad of aileron after 5 s [rad/rad]
    3.14
    """
    from ..model.flight import get_model
    from ..model.trim import SpeedFreeTurn
    from ..validate import instance

    instance(turn, "turn", (GlidingTurn, SpeedFreeTurn))
    mdl = get_model(model)
    law = getattr(turn, "thrust_law", None) if mdl.speed_free else None
    trim_point = turn
    turn = turn_of(turn)
    lm = linearize(turn.aircraft, mdl.state(turn), turn.u, turn.V, kind="gliding turn",
                   model=mdl, thrust_law=law)
    return LinearModel(lm, x0=lm.x0, u0=lm.u0, f0=np.zeros(mdl.n_states),
                       gamma0=lm.gamma0, V=lm.V, kind=lm.kind, model=mdl.name,
                       turn=trim_point)


def about_quasi_equilibrium(turn: GlidingTurn, d_delta_e: float, model=None) -> LinearModel:
    """Second linearization of Sec. V of [1]_: about the longitudinal quasi-equilibrium.

    (a) With beta, p, r, phi, theta frozen at the trim and the elevator at
    ``delta_e0 + d_delta_e``, solve alpha' = q' = 0 for (alpha1, q1);
    (b) linearize about that point x1, keeping ``f(x1, u1) != 0`` as the
    constant forcing (Fig. 9 of [1]_; the second of the model reference, section
    Linearisations).

    Parameters
    ----------
    turn : GlidingTurn
        The trim.
    d_delta_e : float
        Elevator step [rad].

    Returns
    -------
    LinearModel
        ``kind == "quasi-equilibrium"``; ``x0`` is x1, ``f0`` is f(x1, u1).

    Raises
    ------
    TrimError
        Step (a) did not converge.
    """
    from ..model.flight import ThrustLaw, free_params, get_model, trim_thrust
    from ..model.trim import SpeedFreeTurn
    from ..validate import instance

    instance(turn, "turn", (GlidingTurn, SpeedFreeTurn))
    mdl = get_model(model)
    law = getattr(turn, "thrust_law", None) if mdl.speed_free else None
    trim_point = turn
    turn = turn_of(turn)
    from ..validate import check_angle

    ac = turn.aircraft
    check_angle(d_delta_e, "elevator step d_delta_e")
    check_angle(turn.delta_e + d_delta_e, "elevator after the step", ac.delta_e_min,
                ac.delta_e_max, closed=True)
    u1 = turn.u + np.array([d_delta_e, 0.0, 0.0])
    # alpha' and q' (Eqs. 1, 4) are the same expressions in both models: with V
    # frozen too, the quasi-equilibrium (alpha1, q1) is the same point.
    x1 = longitudinal_quasi_equilibrium(turn.aircraft, turn.x, u1, turn.V)
    if mdl.speed_free:
        if law is None:  # the thrust of the trim, held
            law = ThrustLaw("trim", float(trim_thrust(turn.x, turn.u, turn.V,
                                                      free_params(turn.aircraft))))
        x1 = np.append(x1, turn.V)
    lm = linearize(turn.aircraft, x1, u1, turn.V, kind="quasi-equilibrium", model=mdl,
                   thrust_law=law)
    lm.turn = trim_point
    return lm


def nonlinear_system(aircraft: Aircraft, V: float, *, name: str = "spiralctl", model=None,
                     thrust_law=None) -> control.NonlinearIOSystem:
    """The nonlinear model, Eqs. (1)-(8) of [1]_, as a ``control.nlsys``.

    Parameters
    ----------
    aircraft : Aircraft
    V : float
        Speed [m/s]; also the default of the system parameter ``"V"``,
        which ``params={"V": ...}`` overrides in python-control calls.
    name : str
        System name.
    model : str or FlightModel, optional
        ``"constant-speed"`` (default) or ``"speed-free"``: states alpha ...
        theta, V; `V` is then only the default speed of nothing (the speed
        is a state).
    thrust_law : ThrustLaw, optional
        Speed free: the thrust law (:func:`spiralctl.model.flight.thrust_law`);
        default the aircraft's ``[propulsion] thrust`` unless that is
        ``"trim"``, which needs a trim: then pass it.

    Returns
    -------
    control.NonlinearIOSystem
        States alpha ... theta [rad, rad/s], inputs delta_e, delta_a,
        delta_r [rad] (absolute deflections, not deviations), outputs
        :data:`NONLINEAR_OUTPUT_NAMES` (the states, gamma [rad], gamma_dot
        [rad/s], load_factor [-], Cy [-]); the units of every name are
        :data:`SIGNAL_UNITS`. ``control.input_output_response`` integrates
        it for any input signal, and ``control.linearize`` at a trim gives
        the model of :func:`about_turn` to within its finite-difference
        error (its outputs after gamma left out).

    Notes
    -----
    The gliding turn of Eqs. (9)-(10) as a square problem for
    ``control.find_operating_point`` (9 unknowns, 9 equations): the bank is
    fixed (``state_indices=["phi"]``), all seven state derivatives vanish
    (``deriv_indices``: Eqs. 1-5 at rest, and phi_dot = theta_dot = 0 make
    p, q, r the rates of a turn about the vertical), and two outputs are set
    (``output_indices=["gamma", "Cy"]``: Eq. 8 gives gamma0, Eq. 10
    coordinates the turn). Pass ``root_method="hybr"`` so that the square
    system is solved as such (the documentation's gallery example
    "python-control: trim and linearise" runs it).

    Examples
    --------
    >>> import math, control
    >>> from spiralctl.aircraft.aircraft_file import default_aircraft
    >>> from spiralctl.model.trim import trim
    >>> ac = default_aircraft()
    >>> t = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
    >>> sys = nonlinear_system(ac, t.V)
    >>> lin = control.linearize(sys, t.x, t.u, copy_names=True)
    >>> lin.A.shape, lin.output_labels[-3:]
    ((7, 7), ['gamma_dot', 'load_factor', 'Cy'])
    """
    from ..model.flight import get_model, thrust_law as _law
    from ..validate import instance, positive

    instance(aircraft, "aircraft", Aircraft)
    V = positive(V, "V", hi=V_MAX, unit="m/s")
    if not isinstance(name, str):
        raise InputError(f"name must be a str, got {type(name).__name__}")
    mdl = get_model(model)
    if mdl.speed_free:
        if thrust_law is None:
            if aircraft.thrust_model == "trim":
                raise InputError("the speed-free system with the thrust held at its trim "
                                 "value needs the trim's thrust law: pass thrust_law="
                                 "spiralctl.model.flight.thrust_law(aircraft, turn)")
            thrust_law = _law(aircraft)
        P = mdl.params(aircraft, thrust_law)

        def upd_free(t, x, u, params):
            return mdl.rhs(x, u, None, P)

        def out_free(t, x, u, params):  # as the constant-speed outputs, then T and D
            return np.concatenate([np.asarray(x, float), mdl.outputs(x, u, None, P)])

        return control.nlsys(upd_free, out_free, states=list(mdl.state_names),
                             inputs=list(mdl.input_names),
                             outputs=list(mdl.state_names) + list(NONLINEAR_OUTPUT_NAMES[7:])
                             + ["thrust", "drag"], name=name)
    P = aircraft.param_vector()

    def updfcn(t, x, u, params):
        return _cs.rhs(x, u, params.get("V", V), P)  # [1] Eqs. (1)-(7)

    def outfcn(t, x, u, params):
        # [1] Eq. (8) gamma, its time derivative, load factor, C_y (Eq. 10)
        y = _cs.outputs(x, u, params.get("V", V), P)
        return np.concatenate([np.asarray(x, float), y[:4]])

    return control.nlsys(updfcn, outfcn, states=list(_cs.STATE_NAMES),
                         inputs=list(_cs.INPUT_NAMES), outputs=list(NONLINEAR_OUTPUT_NAMES),
                         params={"V": float(V)}, name=name)


@dataclass(frozen=True)
class LinearComparison:
    """Nonlinear response against both linear models (paper Figs. 8-9).

    Attributes
    ----------
    nonlinear : Response
        The nonlinear response (:func:`spiralctl.analysis.simulate.simulate`).
    turn_model, qe_model : LinearModel
        The linear models about the gliding turn and about the quasi-equilibrium.
    linear_turn, linear_qe : LinearResponse
        Their responses, sampled at ``t``.
    t : ndarray, shape (N,)
        Common time grid (where the nonlinear response exists) [s].
    tolerances : dict
        Signal -> tolerance [rad or rad/s] used for ``t_depart``.
    rms : dict
        ``rms[model][signal]``: RMS error of phi, gamma [rad] and p [rad/s]
        against the nonlinear response over ``[0, min(RMS_WINDOW, t_end)]``;
        ``model`` is ``"turn"`` or ``"qe"``.
    t_depart : dict
        ``t_depart[model]``: first time [s] at which any of phi, gamma, p
        differs from the nonlinear response by more than its tolerance, or
        None if it never does on ``t``; ``t_depart_signal[model]`` names it.
    t_depart_signal : dict
    rms_window : float
        The RMS window actually used [s].
    rms_by_window : dict
        ``rms_by_window[w][model][signal]``: the same RMS errors over
        ``[0, w]`` for each w of :data:`RMS_WINDOWS` (5, 10, 20 s) that the
        responses cover.
    gamma_min : dict
        Lowest gamma [rad] of ``"nonlinear"``, ``"turn"`` and ``"qe"`` on ``t``.
    """

    nonlinear: Response = field(repr=False)
    turn_model: LinearModel = field(repr=False)
    qe_model: LinearModel = field(repr=False)
    linear_turn: LinearResponse = field(repr=False)
    linear_qe: LinearResponse = field(repr=False)
    t: np.ndarray = field(repr=False)
    tolerances: dict
    rms: dict
    t_depart: dict
    t_depart_signal: dict
    rms_window: float
    rms_by_window: dict = field(default_factory=dict)
    gamma_min: dict = field(default_factory=dict)

    def rms_ratio(self, signal: str) -> float:
        """RMS error about the turn over RMS error about the quasi-equilibrium [-]."""
        a, b = self.rms["turn"][signal], self.rms["qe"][signal]
        if b == 0:  # e.g. no elevator step: both linear models are exact
            return math.nan if a == 0 else math.inf
        return a / b

    def as_dict(self, degrees: bool = True) -> dict:
        """Plain dict of the metrics (deg, deg/s if `degrees`)."""
        k = 180 / math.pi if degrees else 1.0
        sfx = {"phi": "_deg", "gamma": "_deg", "p": "_deg_s"} if degrees else \
            {"phi": "", "gamma": "", "p": ""}
        tr = self.nonlinear.turn
        return {
            "V" + ("_m_s" if degrees else ""): tr.V, "phi0" + ("_deg" if degrees else ""):
            tr.phi * k,
            "gamma0" + ("_deg" if degrees else ""): tr.gamma * k,
            "d_delta_e" + ("_deg" if degrees else ""): self.nonlinear.d_delta_e * k,
            "nonlinear_status": self.nonlinear.status,
            "t_end" + ("_s" if degrees else ""): float(self.t[-1]),
            "rms_window" + ("_s" if degrees else ""): self.rms_window,
            "tolerances": {s + sfx[s]: v * k for s, v in self.tolerances.items()},
            "rms_error": {m: {s + sfx[s]: v * k for s, v in d.items()}
                          for m, d in self.rms.items()},
            "rms_ratio_turn_over_qe": {s: _json_number(self.rms_ratio(s))
                                       for s in self.rms["turn"]},
            "t_depart" + ("_s" if degrees else ""): dict(self.t_depart),
            "t_depart_signal": dict(self.t_depart_signal),
            "rms_error_by_window": {
                f"0-{w:g}s": {m: {s + sfx[s]: v * k for s, v in d.items()}
                              for m, d in byw.items()}
                for w, byw in self.rms_by_window.items()},
            "gamma_min" + ("_deg" if degrees else ""): {m: v * k
                                                        for m, v in self.gamma_min.items()},
        }


def _json_number(v):
    """A float for JSON: None for NaN or an infinity (JSON has neither)."""
    return v if math.isfinite(v) else None


def compare_linear(turn: GlidingTurn, d_delta_e: float, T: float = 20.0, *, dt: float = 0.02,
                   tolerances: dict | None = None, rms_window: float = RMS_WINDOW,
                   model=None) -> LinearComparison:
    """Nonlinear response vs both linear models of Sec. V of [1]_ (Figs. 8-9).

    All three start from the trim with the elevator stepped by `d_delta_e`
    and aileron, rudder fixed at their trim values.

    Parameters
    ----------
    turn : GlidingTurn
        The trim.
    d_delta_e : float
        Elevator step [rad].
    T : float
        Horizon [s].
    dt : float
        Sample interval [s].
    tolerances : dict, optional
        Signal ("phi", "gamma", "p") -> tolerance [rad, rad/s] for the
        departure times; default :data:`COMPARE_TOLERANCES`.
    rms_window : float
        RMS errors are taken over ``[0, rms_window]`` [s] (cut to where
        the nonlinear response ends, if it stops early).
    model : str or FlightModel, optional
        ``"constant-speed"`` (default) or ``"speed-free"``: the nonlinear
        response and both linear models of that model (thrust held at trim).

    Returns
    -------
    LinearComparison
    """
    from ..model.trim import SpeedFreeTurn
    from ..validate import instance, positive

    instance(turn, "turn", (GlidingTurn, SpeedFreeTurn))
    if tolerances is not None:
        instance(tolerances, "tolerances", dict, "a dict (signal -> tolerance) or None")
    tol = dict(COMPARE_TOLERANCES if tolerances is None else tolerances)
    for s, v in tol.items():
        if s not in ("phi", "gamma", "p"):
            raise InputError(f"tolerance for unknown signal {s!r} (phi, gamma or p)")
        positive(v, f"tolerance for {s}")
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"tolerance for {s} must be a finite number > 0, got {v}")
    positive(rms_window, "rms_window", unit="s")
    if not (math.isfinite(rms_window) and rms_window > 0):
        raise InputError(f"RMS window must be a finite number > 0 s, got {rms_window}")
    from ..model.flight import get_model

    mdl = get_model(model)
    nl = simulate(turn, d_delta_e, T, dt=dt, model=mdl)
    m0 = about_turn(turn, mdl)
    m1 = about_quasi_equilibrium(turn, d_delta_e, mdl)
    u = nl.u[:, 0]
    x_init = mdl.state(turn_of(turn))
    l0 = m0.response(x_init, u, T, dt)
    l1 = m1.response(x_init, u, T, dt)
    # Common grid: the regular samples up to where the nonlinear response ends.
    t = l0.t[l0.t <= nl.t[-1] + 1e-12]

    def nl_sig(s):
        return np.interp(t, nl.t, nl.gamma if s == "gamma" else getattr(nl, s))

    def lin_sig(lr, s):
        return (lr.gamma if s == "gamma" else getattr(lr, s))[: t.size]

    win = t <= rms_window + 1e-12
    rms, t_dep, t_sig = {}, {}, {}
    for key, lr in (("turn", l0), ("qe", l1)):
        rms[key] = {s: float(np.sqrt(np.mean((lin_sig(lr, s)[win] - nl_sig(s)[win]) ** 2)))
                    for s in ("phi", "gamma", "p")}
        first, which = None, None
        for s, v in tol.items():
            out = np.flatnonzero(np.abs(lin_sig(lr, s) - nl_sig(s)) > v)
            if out.size and (first is None or t[out[0]] < first):
                first, which = float(t[out[0]]), s
        t_dep[key], t_sig[key] = first, which
    byw = {}
    for w in RMS_WINDOWS:
        if t[-1] + 1e-9 < w:
            continue
        ww = t <= w + 1e-12
        byw[w] = {key: {s: float(np.sqrt(np.mean((lin_sig(lr, s)[ww] - nl_sig(s)[ww]) ** 2)))
                        for s in ("phi", "gamma", "p")} for key, lr in (("turn", l0), ("qe", l1))}
    gmin = {"nonlinear": float(nl_sig("gamma").min()), "turn": float(lin_sig(l0, "gamma").min()),
            "qe": float(lin_sig(l1, "gamma").min())}
    return LinearComparison(nonlinear=nl, turn_model=m0, qe_model=m1, linear_turn=l0,
                            linear_qe=l1, t=t, tolerances=tol, rms=rms, t_depart=t_dep,
                            t_depart_signal=t_sig, rms_window=float(min(rms_window, t[-1])),
                            rms_by_window=byw, gamma_min=gmin)
