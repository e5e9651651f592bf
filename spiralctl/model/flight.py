"""The flight models: constant speed (the paper's) and speed free, one object each.

Both come from the one sympy derivation of :mod:`spiralctl.model.symbolic`:

``constant-speed`` (:data:`CONSTANT_SPEED`, the default)
    Eqs. (1)-(8) of [1]_: seven states (Euler form) ``alpha, beta, p, q, r,
    phi, theta``, or nine with the attitude as a quaternion; the speed V is
    a parameter. Generated into ``spiralctl/model/generated.py``.
``speed-free`` (:data:`SPEED_FREE`)
    The same dynamics with V the last state, the along-path force equation
    ``V' = ((T - D) cos(beta) + Y sin(beta)) / m - g sin(gamma)`` and the
    term ``-tan(beta) V'/V`` that Eq. (2) drops at constant speed
    (:class:`spiralctl.model.symbolic.FreeModel`): eight states (Euler) or ten
    (quaternion). Drag ``D = qbar S CD(alpha)`` (the aircraft's drag model)
    and thrust ``T = T_0 + T_1 V`` (:class:`ThrustLaw`) act along the
    stability x-axis. With thrust at its trim value V' = 0 at the trim and
    every other derivative equals the constant-speed one. Generated into
    ``spiralctl/model/generated_free.py``.

Every layer takes a :class:`FlightModel`: its state names and sizes, its
right-hand side, Jacobians and outputs (all broadcasting over a batch, as
:mod:`spiralctl.model.numeric`) and its parameter vector; its trim is
:func:`spiralctl.model.trim.trim`, or, speed free,
:func:`spiralctl.model.trim.trim_speed_free` (thrust a trim unknown). The callables
have one signature for both models, ``f(x, u, V, P)``; the speed-free model
ignores ``V`` (the speed is its last state) and takes the longer parameter
vector of :meth:`FlightModel.params`.

Batch engines
-------------
The speed-free model for a batch (or compiled) integrator: states
``alpha, beta, p, q, r, e0, e1, e2, e3, V`` (:data:`SPEED_FREE` ``.qstate_names``,
V at index 9), right-hand side ``spiralctl.model.generated_free.rhs_q(x, u, P)``
(numpy, broadcasting) or ``spiralctl.model.generated_scalar_free.rhs_q(x, u, P)``
(scalar, for numba), outputs ``outputs_q(x, u, P)`` (sin gamma, its rate, load
factor, ...), height rate ``ned_q(x)[2]`` (= V sin gamma with V from the
state); per-cell parameters ``P`` of shape (P + 7, n) from
:func:`batch_params` (the aircraft's parameters, the drag polynomial, and the
thrust law ``T = T_0 + T_1 V`` whose ``T_0`` is each cell's trim thrust when
the thrust is held at trim). The initial state of a cell is its constant-speed
trim with V appended (the trims of both models are the same).

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. II, Eqs. (1)-(8) (full reference: the model reference, section The paper).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..aircraft.aircraft_file import MAX_POLY_TERMS, Aircraft
from ..errors import InputError
from . import generated as _gc
from . import generated_free as _gf
from . import numeric as _model

__all__ = [
    "FlightModel",
    "ThrustLaw",
    "CONSTANT_SPEED",
    "SPEED_FREE",
    "MODELS",
    "MODEL_NAMES",
    "get_model",
    "thrust_law",
    "free_params",
    "trim_thrust",
    "batch_params",
    "FREE_PARAM_NAMES",
]

#: Parameter vector of the speed-free model: ``PARAM_NAMES``, then CD_0..CD_3, CD_beta,
#: T_0, T_1.
FREE_PARAM_NAMES = _gf.PARAM_NAMES
_N_BASE = len(_gc.PARAM_NAMES)


def _stack(parts):
    return np.stack(np.broadcast_arrays(*[np.asarray(p, dtype=float) for p in parts]))


@dataclass(frozen=True)
class ThrustLaw:
    """Thrust of the speed-free model, ``T = T_0 + T_1 V`` [N], along the stability x-axis.

    Attributes
    ----------
    kind : str
        ``"trim"`` (held at the value that trims the turn: T_1 = 0),
        ``"idle"`` or ``"max"`` (full power, falling linearly with speed).
    T_0 : float
        Thrust at V = 0 [N].
    T_1 : float
        dT/dV [N s/m].
    """

    kind: str
    T_0: float
    T_1: float = 0.0

    def __call__(self, V):
        """Thrust [N] at speed V [m/s]."""
        return self.T_0 + self.T_1 * np.asarray(V, float)


def free_params(aircraft: Aircraft, law: ThrustLaw | tuple = (0.0, 0.0)) -> np.ndarray:
    """Parameter vector of the speed-free model (:data:`FREE_PARAM_NAMES`), shape (P + 7,).

    Parameters
    ----------
    aircraft : Aircraft
        Needs a drag model (``[aero] CD`` or ``CD0``).
    law : ThrustLaw or (T_0, T_1)
        The thrust law.

    Raises
    ------
    InputError
        The aircraft has no drag model.
    """
    from ..validate import instance

    instance(aircraft, "aircraft", Aircraft)
    if not isinstance(law, ThrustLaw):
        from ..validate import reals

        reals(law, "law (T_0, T_1)", size=2)
    if aircraft.drag is None:
        raise InputError(f"the speed-free model needs a drag model: aircraft "
                         f"{aircraft.name!r} has none (give [aero] CD, or CD0 with "
                         "span_efficiency or induced_drag_factor)")
    T0, T1 = (law.T_0, law.T_1) if isinstance(law, ThrustLaw) else law
    cd = list(aircraft.drag) + [0.0] * (MAX_POLY_TERMS - len(aircraft.drag))
    return np.concatenate([aircraft.param_vector(), cd, [float(aircraft.drag_beta)],
                           [float(T0), float(T1)]])


def trim_thrust(x, u, V, P):
    """Thrust [N] that makes V' = 0 at the Euler states x (7 or 8 rows), speed V.

    ``V'`` is linear in T with slope ``cos(beta) / m``, so the thrust is
    ``-m V'(T = 0) / cos(beta)``. Broadcasts over a batch: x (7, n), u
    (3, n), V (n,), P a speed-free parameter vector (its thrust terms are
    ignored) of shape (P + 7,) or (P + 7, n).
    """
    x = np.asarray(x, float)
    V = np.asarray(V, float)
    x8 = np.concatenate([x[:7], np.broadcast_to(V, x.shape[1:])[None] if x.ndim > 1
                         else np.atleast_1d(V)])
    P0 = np.array(P, float, copy=True)
    P0[-2:] = 0.0
    vdot = _gf.rhs(x8, u, P0)[-1]
    m = P0[0]
    return -m * np.asarray(vdot) / np.cos(x8[1])


def batch_params(aircraft: Aircraft, x, u, V, kind: str | None = None) -> np.ndarray:
    """Per-case speed-free parameter vectors for n trims at once, shape (P + 7, n).

    For the batch engine: each column is :func:`free_params` with the
    thrust law of `kind` (default ``aircraft.thrust_model``); for ``"trim"``
    each column's T_0 is the thrust that trims its own cell
    (:func:`trim_thrust`), so that V' = 0 at t = 0 in every cell.

    Parameters
    ----------
    aircraft : Aircraft
    x : ndarray, shape (7, n)
        Trim states (Euler form, as :func:`spiralctl.model.trim.solve_trim` gives
        them after the kinematics).
    u : ndarray, shape (3, n)
        Trim controls [rad].
    V : float or ndarray, shape (n,)
        Trim speeds [m/s].
    kind : str, optional
        ``"trim"``, ``"idle"`` or ``"max"``.
    """
    x = np.asarray(x, float).reshape(7, -1)
    n = x.shape[1]
    kind = aircraft.thrust_model if kind is None else kind
    law = ThrustLaw("trim", 0.0) if kind == "trim" else thrust_law(aircraft, kind=kind)
    P = np.repeat(free_params(aircraft, law)[:, None], n, axis=1)
    if kind == "trim":
        P[-2] = trim_thrust(x, np.asarray(u, float).reshape(3, -1),
                            np.broadcast_to(np.asarray(V, float), (n,)), P)
    return P


def thrust_law(aircraft: Aircraft, turn=None, kind: str | None = None) -> ThrustLaw:
    """The thrust law of an aircraft's ``[propulsion]`` table (or `kind`).

    Parameters
    ----------
    aircraft : Aircraft
    turn : GlidingTurn, optional
        The trim; needed for ``"trim"`` (T_0 = the thrust that trims it).
    kind : str, optional
        ``"trim"``, ``"idle"`` or ``"max"``; default ``aircraft.thrust_model``.
    """
    from ..validate import instance

    instance(aircraft, "aircraft", Aircraft)
    if kind is not None and not isinstance(kind, str):
        raise InputError(f"unknown thrust model {kind!r} (trim, idle or max)")
    kind = aircraft.thrust_model if kind is None else kind
    if kind == "trim":
        if turn is None:
            raise InputError("the thrust held at its trim value needs the trim")
        P = free_params(aircraft)
        return ThrustLaw("trim", float(trim_thrust(turn.x, turn.u, turn.V, P)), 0.0)
    if kind == "idle":
        return ThrustLaw("idle", float(aircraft.idle_thrust), 0.0)
    if kind == "max":
        if aircraft.max_thrust is None or aircraft.max_thrust_speed is None:
            raise InputError(f"thrust 'max' needs [propulsion] max_thrust and "
                             f"max_thrust_speed; aircraft {aircraft.name!r} has none")
        return ThrustLaw("max", float(aircraft.max_thrust),
                         -float(aircraft.max_thrust) / float(aircraft.max_thrust_speed))
    raise InputError(f"unknown thrust model {kind!r} (trim, idle or max)")


@dataclass(frozen=True)
class FlightModel:
    """One flight model: names, sizes and the generated callables.

    Attributes
    ----------
    name : str
        ``"constant-speed"`` or ``"speed-free"``.
    description : str
    state_names : tuple of str
        Euler form (trim, linear models).
    qstate_names : tuple of str
        Quaternion form (every nonlinear integration).
    input_names : tuple of str
    param_names : tuple of str
    speed_free : bool
        V is a state (the last one, in both forms).
    """

    name: str
    description: str
    state_names: tuple
    qstate_names: tuple
    input_names: tuple
    param_names: tuple
    speed_free: bool

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_qstates(self) -> int:
        return len(self.qstate_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    def __repr__(self):
        return f"FlightModel({self.name!r}, states={self.state_names})"

    # -- parameters and states ---------------------------------------------------
    def params(self, aircraft: Aircraft, law: ThrustLaw | None = None) -> np.ndarray:
        """Parameter vector: :meth:`Aircraft.param_vector`, or :func:`free_params`."""
        if not self.speed_free:
            return aircraft.param_vector()
        return free_params(aircraft, law if law is not None else (0.0, 0.0))

    def state(self, turn) -> np.ndarray:
        """Euler state of a trim (the 7 states, and V if speed free)."""
        x = np.asarray(turn.x, float)[:7]
        return np.append(x, turn.V) if self.speed_free else x

    def speed(self, x, V=None):
        """Speed [m/s]: the last state if speed free, else `V`."""
        return np.asarray(x)[-1] if self.speed_free else V

    def quaternion_state(self, x, psi=0.0) -> np.ndarray:
        """Quaternion form of an Euler state (:data:`qstate_names`)."""
        x = np.asarray(x, float)
        xq = _model.quaternion_state(x[:7], psi)
        return np.concatenate([xq, x[7:8]]) if self.speed_free else xq

    def euler_state(self, xq):
        """Euler form of a quaternion state, and psi [rad]."""
        xq = np.asarray(xq, float)
        x, psi = _model.euler_state(xq[:9])
        return (np.concatenate([x, xq[9:10]]) if self.speed_free else x), psi

    # -- the generated model -------------------------------------------------------
    # The constant-speed model goes through spiralctl.model.numeric (looked up at each
    # call, so that the package has one entry point to it); the speed-free one
    # through its generated module.
    def rhs(self, x, u, V, P):
        """State derivatives (Euler form), shape like `x`."""
        if not self.speed_free:
            return _model.rhs(x, u, V, P)
        return _stack(_gf.rhs(x, u, P))

    def jacobians(self, x, u, V, P):
        """Exact A = df/dx (n x n) and B = df/du (n x 3)."""
        if not self.speed_free:
            return _model.jacobians(x, u, V, P)
        n = self.n_states
        A = _stack(_gf.jac_x(x, u, P))
        B = _stack(_gf.jac_u(x, u, P))
        return A.reshape((n, n) + A.shape[1:]), B.reshape((n, 3) + B.shape[1:])

    def outputs(self, x, u, V, P):
        """gamma [rad], gamma_dot [rad/s], load factor [-], C_y [-] (and, speed
        free, thrust [N] and drag [N])."""
        if not self.speed_free:
            return _model.outputs(x, u, V, P)
        return _stack(_gf.outputs(x, u, P))

    def gamma_gradient(self, x):
        """d gamma / dx (linearised Eq. 8)."""
        if not self.speed_free:
            return _model.gamma_gradient(x)
        return _stack(_gf.gamma_jac(x))

    def rhs_q(self, x, u, V, P):
        """State derivatives, quaternion form."""
        if not self.speed_free:
            return _model.rhs_q(x, u, V, P)
        return _stack(_gf.rhs_q(x, u, P))

    def outputs_q(self, x, u, V, P):
        """sin(gamma), its rate, load factor, C_y (and thrust, drag if speed free)."""
        if not self.speed_free:
            return _model.outputs_q(x, u, V, P)
        return _stack(_gf.outputs_q(x, u, P))

    def ned_q(self, x, V=None):
        """north_dot, east_dot, h_dot [m/s] (h up)."""
        if not self.speed_free:
            return _model.ned_q(x, V)
        return _stack(_gf.ned_q(x))


CONSTANT_SPEED = FlightModel(
    name="constant-speed",
    description="Eqs. (1)-(8) of the paper: speed held constant (7 states)",
    state_names=tuple(_gc.STATE_NAMES), qstate_names=tuple(_gc.QSTATE_NAMES),
    input_names=tuple(_gc.INPUT_NAMES), param_names=tuple(_gc.PARAM_NAMES),
    speed_free=False)

SPEED_FREE = FlightModel(
    name="speed-free",
    description="speed a state: the along-path force equation with drag and thrust (8 states)",
    state_names=tuple(_gf.STATE_NAMES), qstate_names=tuple(_gf.QSTATE_NAMES),
    input_names=tuple(_gf.INPUT_NAMES), param_names=tuple(_gf.PARAM_NAMES),
    speed_free=True)

#: The models by name.
MODELS = {m.name: m for m in (CONSTANT_SPEED, SPEED_FREE)}
MODEL_NAMES = tuple(MODELS)


def get_model(model=None) -> FlightModel:
    """The :class:`FlightModel` of a name (or the model itself); None: constant speed.

    Raises
    ------
    InputError
        An unknown name.
    """
    if model is None:
        return CONSTANT_SPEED
    if isinstance(model, FlightModel):
        return model
    if not isinstance(model, str):
        raise InputError(f"model must be a name (one of {', '.join(MODEL_NAMES)}) or a "
                         f"FlightModel, got {type(model).__name__}")
    key = str(model).replace("_", "-").lower()
    if key not in MODELS:
        raise InputError(f"unknown model {model!r} (one of {', '.join(MODEL_NAMES)})")
    return MODELS[key]

