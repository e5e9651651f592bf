"""A human pilot's sequenced recovery technique: level the wings, then pull.

The technique taught against the spiral dive (relax the back pressure, roll
the wings level with aileron, then pull out) flown with human limits, to set
beside the designed law of :mod:`spiralctl.law.law`:

Roll-out (aileron, rudder)
    The pilot commands a roll rate towards wings level,
    ``p_cmd = -clip(k_phi phi, -p_max, p_max)`` (``p_max`` 30 deg/s by
    default: a brisk but not aerobatic roll-out), and moves the aileron by a
    feed-forward on the roll damping plus a proportional correction,
    ``delta_a = delta_a0 + (-L_p / L_da) p_cmd + k_p (p_cmd - p) / L_da``,
    with L_p, L_da the roll damping and aileron power of the linear model
    about the design turn (the pilot knows the aircraft's roll response).
    The rudder keeps the ball centred: ``delta_r = delta_r0 + k_beta beta /
    N_dr`` (N_dr the yaw power; ``k_beta = 0``: feet still).
Pull (elevator)
    While the bank is steep the elevator returns to trim (the pull of the
    dive is relaxed); as the wings come level (|phi| from ``phi_pull_none``
    down to ``phi_pull_full``, a cosine blend) the pilot pulls to an alpha
    command ``alpha_level + k_gamma (gamma_ref - gamma)`` (gamma of Eq. (8)
    of [1]_), capped at the alpha of the load-factor limit ``n_max`` at the
    flight speed and at ``alpha_stall - alpha_margin``. The stick follows the
    command through the static elevator per alpha, ``-Cma/Cmde``, and a
    short-period proportional loop on (alpha, q) (LQR on the (alpha, q)
    part of the linear model, no integrator: a pilot has none).
Neuromuscular lag and surface limits
    Every surface follows the pilot's command through a first-order lag of
    time constant ``tau_nm`` (the neuromuscular lag, 0.25 s by default),
    rate-limited by the aircraft's ``surface_rate_max`` and clipped to the
    travel. The recognition delay before the pilot acts at all is the delay
    of :func:`spiralctl.law.law.delayed_cells` (a separate parameter).

The arithmetic is :func:`spiralctl.law.rates.pilot_rates`, run as it is by
:class:`PilotController` (the controller of
:func:`spiralctl.analysis.simulate.simulate`, states ``xc = [delta_e, delta_a,
delta_r]``, the surface positions, and output them) and compiled by the map
kernel, which flies it from :meth:`SequencedPilot.vectors`.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Eqs. (1)-(8), (21) (full reference: the model reference, section The paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.optimize import brentq

from ..aircraft.aircraft_file import Aircraft
from ..analysis import linear
from ..errors import InputError
from ..model.trim import GlidingTurn, trim
from . import rates

__all__ = ["PilotParameters", "SequencedPilot", "PilotController", "alpha_for_load_factor"]


@dataclass(frozen=True)
class PilotParameters:
    """Limits and gains of the sequenced pilot (SI, radians).

    Attributes
    ----------
    p_max : float
        Roll-rate command limit [rad/s] (30 deg/s).
    k_phi : float
        Roll-rate command per radian of bank [1/s].
    k_p : float
        Roll-rate error gain, as a multiple of |L_p| [-].
    k_beta : float
        Sideslip gain of the rudder [1/s^2] (0: feet still).
    n_max : float
        Load factor the pilot pulls to at most [-].
    alpha_margin : float
        The alpha command stays this far below alpha_stall [rad].
    phi_pull_full, phi_pull_none : float
        Full pull for |phi| <= phi_pull_full, none for |phi| >= phi_pull_none [rad].
    gamma_ref : float
        Flight-path angle the pull-out levels off at [rad].
    k_gamma : float
        Alpha command per radian of flight-path error [-].
    tau_nm : float
        Neuromuscular lag of every surface [s].
    q_max, alpha_err_max, delta_e_scale : float
        Bryson's-rule scales of the (alpha, q) loop [rad/s, rad, rad].
    """

    p_max: float = math.radians(30.0)
    k_phi: float = 1.0
    k_p: float = 2.0
    k_beta: float = 4.0
    n_max: float = 2.5
    alpha_margin: float = math.radians(2.0)
    phi_pull_full: float = math.radians(10.0)
    phi_pull_none: float = math.radians(20.0)
    gamma_ref: float = math.radians(5.0)
    k_gamma: float = 1.0
    tau_nm: float = 0.25
    q_max: float = math.radians(10.0)
    alpha_err_max: float = math.radians(2.0)
    delta_e_scale: float = math.radians(5.0)

    def __post_init__(self):
        for name in ("p_max", "k_phi", "n_max", "tau_nm", "q_max", "alpha_err_max",
                     "delta_e_scale"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                           and v > 0):
                raise InputError(f"pilot parameter {name} must be a finite number > 0, got {v!r}")
        from ..validate import real

        for name in ("k_p", "k_beta", "alpha_margin", "k_gamma", "phi_pull_full",
                     "phi_pull_none", "gamma_ref"):
            real(getattr(self, name), f"pilot parameter {name}")
        for name in ("k_p", "k_beta", "alpha_margin", "k_gamma"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"pilot parameter {name} must be a finite number >= 0, got {v}")
        if not 0 <= self.phi_pull_full < self.phi_pull_none <= math.pi / 2:
            raise InputError("pilot parameters need 0 <= phi_pull_full < phi_pull_none <= 90 deg")


def alpha_for_load_factor(aircraft: Aircraft, V: float, n: float) -> float:
    """Alpha [rad] at which the lift CL0(alpha) + CLa(alpha) alpha gives load factor `n` at `V`.

    The pilot's feel for "how far to pull for n g" (pitch rate and elevator
    lift neglected). Returns alpha_stall if even the stall gives less.
    """
    from ..validate import instance, positive

    instance(aircraft, "aircraft", Aircraft)
    V, n = positive(V, "V", unit="m/s"), positive(n, "load factor n")
    need = n * aircraft.m * aircraft.g / (0.5 * aircraft.rho * V * V * aircraft.S)

    def f(a):
        return float(aircraft.deriv("CL0", a) + aircraft.deriv("CLa", a) * a) - need

    hi = aircraft.alpha_stall
    if f(hi) <= 0:
        return float(hi)
    lo = -0.3
    if f(lo) >= 0:
        return float(lo)
    return float(brentq(f, lo, hi, xtol=1e-12))


@dataclass(frozen=True)
class SequencedPilot:
    """The sequenced technique with its gains, made from an aircraft by :meth:`design`.

    Attributes
    ----------
    aircraft : Aircraft
        The aircraft the pilot knows (nominal data).
    params : PilotParameters
    design_turn : GlidingTurn
        Where the roll and pitch responses were read (the Fig. 4 case).
    L_p, L_da, N_dr : float
        Roll damping [1/s], aileron power [1/s^2], rudder yaw power [1/s^2]
        of the linear model about the design turn.
    K_sp : ndarray, shape (2,)
        (alpha, q) gains of the elevator loop [-, s].
    k_ff : float
        Static elevator per alpha, -Cma/Cmde [-].
    """

    aircraft: Aircraft = field(repr=False)
    params: PilotParameters
    design_turn: GlidingTurn = field(repr=False)
    L_p: float
    L_da: float
    N_dr: float
    K_sp: np.ndarray = field(repr=False)
    k_ff: float

    @classmethod
    def design(cls, aircraft: Aircraft, params: PilotParameters | None = None,
               turn: GlidingTurn | None = None) -> "SequencedPilot":
        """Read the pilot's gains off the linear model about `turn` (default: the Fig. 4 case)."""
        from .design_point import DESIGN_POINT

        from ..validate import instance

        instance(aircraft, "aircraft", Aircraft)
        if params is not None:
            instance(params, "params", PilotParameters)
        if turn is not None:
            instance(turn, "turn", GlidingTurn)
        p = params or PilotParameters()
        turn = trim(aircraft, *DESIGN_POINT) if turn is None else turn
        lm = linear.about_turn(turn)
        A, B = lm.A, lm.B
        L_p, L_da, N_dr = float(A[2, 2]), float(B[2, 1]), float(B[4, 2])
        if L_da == 0 or N_dr == 0:
            raise InputError("the aircraft has no aileron roll power or no rudder yaw power")
        i = [0, 3]
        K, _S, _E = control.lqr(A[np.ix_(i, i)], B[i, :1],
                                np.diag([1 / p.alpha_err_max**2, 1 / p.q_max**2]),
                                np.array([[1 / p.delta_e_scale**2]]))
        a0 = turn.alpha
        k_ff = -float(aircraft.deriv("Cma", a0)) / float(aircraft.deriv("Cmde", a0))
        return cls(aircraft=aircraft, params=p, design_turn=turn, L_p=L_p, L_da=L_da,
                   N_dr=N_dr, K_sp=np.asarray(K, float)[0], k_ff=k_ff)

    def numbers(self, x0, u0, V) -> dict:
        """The pilot taking over at states `x0` (7,) or (7, n) with trim controls
        `u0` (3,) or (3, n) at speed `V`: the named parameters of
        :func:`spiralctl.law.rates.pilot_rates` after the state (floats, or
        arrays of n)."""
        ac, p = self.aircraft, self.params
        x0, u0 = np.asarray(x0, float), np.asarray(u0, float)
        V = np.broadcast_to(np.asarray(V, float), np.shape(x0[0]))
        cap = ac.alpha_stall - p.alpha_margin
        per_v = {}
        for v in np.unique(V).tolist():
            lvl = float(trim(ac, v, 0.0, p.gamma_ref, climb=True).alpha)
            per_v[v] = (lvl, min(cap, alpha_for_load_factor(ac, v, p.n_max)))
        lvl = np.array([per_v[v][0] for v in V.ravel().tolist()]).reshape(V.shape)
        amax = np.array([per_v[v][1] for v in V.ravel().tolist()]).reshape(V.shape)
        return {"delta_e0": u0[0], "delta_a0": u0[1], "delta_r0": u0[2], "alpha0": x0[0],
                "q0": x0[3], "alpha_level": lvl, "alpha_max": amax, "k_phi": p.k_phi,
                "p_max": p.p_max, "L_p": self.L_p, "L_da": self.L_da, "k_p": p.k_p,
                "N_dr": self.N_dr, "k_beta": p.k_beta, "k_gamma": p.k_gamma,
                "gamma_ref": p.gamma_ref, "k_ff": self.k_ff, "k_alpha": float(self.K_sp[0]),
                "k_q": float(self.K_sp[1]), "phi_pull_full": p.phi_pull_full,
                "phi_pull_none": p.phi_pull_none, "tau_nm": p.tau_nm,
                "delta_e_min": ac.delta_e_min, "delta_a_min": -ac.delta_a_max,
                "delta_r_min": -ac.delta_r_max, "delta_e_max": ac.delta_e_max,
                "delta_a_max": ac.delta_a_max, "delta_r_max": ac.delta_r_max,
                "rate_max": ac.surface_rate_max}

    def vectors(self, x0, u0, V, tau=None) -> np.ndarray:
        """The pilot taking over at each of n trims (`x0` (7, n), `u0` (3, n), `V`), as
        the kernel's law vectors (N_LAW, n) (:func:`spiralctl.law.law.law_vectors`;
        `tau`: engaged then, with a clock)."""
        x0 = np.asarray(x0, float).reshape(7, -1)
        u0 = np.asarray(u0, float).reshape(3, -1)
        n = x0.shape[1]
        return rates.vectors(self.numbers(x0, u0, np.broadcast_to(np.asarray(V, float), (n,))),
                        rates.PILOT_NUMBERS, n, controller=rates.PILOT,
                        n_states=rates.PILOT_STATES, phi0=x0[5], tau=tau)

    def controller(self, turn: GlidingTurn) -> "PilotController":
        """The pilot taking over at trim `turn`, for :func:`spiralctl.analysis.simulate.simulate`."""
        return PilotController(self, turn)


class PilotController:
    """The pilot flying one flight: the ``controller`` of
    :func:`spiralctl.analysis.simulate.simulate` (``derivative(t, x, xc)``,
    ``output(t, x, xc)``), states the surface positions, starting at the trim.
    The arithmetic is :func:`spiralctl.law.rates.pilot_rates`."""

    n_states = rates.PILOT_STATES

    def __init__(self, pilot: SequencedPilot, turn: GlidingTurn):
        u0 = np.asarray(turn.u, float)
        self.numbers = {k: float(v) for k, v in
                        pilot.numbers(np.asarray(turn.x, float), u0, float(turn.V)).items()}
        self.x0 = u0.copy()

    def derivative(self, t, x, xc):
        """Surface rates (3,) [rad/s]: lag ``tau_nm`` towards the clipped command,
        rate-limited."""
        alpha, beta, p, q, r, phi, theta = (float(v) for v in x[:7])
        de, da, dr = (float(v) for v in xc[:3])
        return np.array(rates.pilot_rates(alpha, beta, p, q, r, phi, theta, de, da, dr,
                                          **self.numbers)[:3])

    def output(self, t, x, xc):
        """Surface positions (3,) [rad]."""
        return np.asarray(xc, float)[:3]
