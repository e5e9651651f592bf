"""A designed roll-levelling recovery law: level the wings, then pull.

The pilot's rule against the spiral dive of [1]_ is "level the wings, then
pull": pulling in a bank raises alpha, and through Clr(alpha) (the
cross-coupling derivative, Eq. (13) in [1]_) feeds the spiral divergence
that Sec. IV of [1]_ shows. This module makes the rule a control law.

Lateral part (aileron and rudder)
    Linear-quadratic regulator on the lateral states (beta, p, r, phi) of the
    linear model about the gliding turn (the model reference, section Linearisations, item 1: the
    exact Jacobians of Eqs. (1)-(7)), inputs (delta_a, delta_r):
    ``[delta_a, delta_r] = -K [beta, p, r, phi]`` drives the bank, the
    sideslip and the turn rates to the wings-level values (all zero by the
    mirror symmetry of the aircraft). See :func:`design` for why LQR and
    why these weights.
Longitudinal part (elevator)
    A pull-up on alpha, blended with the roll-out by a schedule on |phi|:
    the alpha command goes from the trim alpha (no pull while the bank is
    steep) to the pull-up command (full pull once |phi| is small). The
    pull-up command is ``alpha_level + k_gamma (gamma_ref - gamma)`` (gamma
    from Eq. (8)), capped at ``alpha_stall - alpha_margin``: full pull in the
    dive, levelling off at a small climb instead of looping (the speed is
    constant in the model of [1]_, so a held pull would loop). The elevator
    tracks the alpha command with a second LQR, on the short-period part
    (alpha, q) of the same linear model augmented with the integral of the
    alpha error, plus the static feed-forward ``k_ff = -Cma/Cmde``. The
    integral makes alpha reach its command whatever the true Cm derivatives
    are: that is how the law bounds alpha below the stall (the "stall-limited
    step" is not a fixed elevator deflection but the alpha command cap).
Actuators
    Each surface is a rate-limited first-order servo,
    ``delta' = clip((delta_cmd - delta)/tau, -rate, rate)``, integrated with
    the airframe by :func:`spiralctl.analysis.simulate.simulate` (its ``controller``
    argument). Commands are clipped to the travel: aileron +-delta_a_max,
    rudder +-delta_r_max, elevator within [delta_e_min, delta_e_max]; the
    alpha-error integrator is bled while the elevator command is clipped
    (back-calculation anti-windup, time constant 0.1 s). Defaults come from the
    Aircraft (``delta_a_max``, ``delta_r_max``, ``surface_rate_max``);
    :class:`LawParameters` can override them.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Secs. III-V, Eqs. (1)-(8), (13), (17), (21) (full reference: the model
   reference, section The paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import control
import numpy as np

from ..aircraft.aircraft_file import Aircraft
from ..analysis import linear
from ..codes import (COMPLETED, FAILED, NOT_RECOVERED, NUMERICAL_FAULT, RECOVERED,
                     STALLED)
from ..errors import InputError
from ..model import numeric as model
from ..model.trim import GlidingTurn, check_condition, trim, turn_of
from . import rates
from .design_point import DESIGN_POINT

__all__ = [
    "LawParameters",
    "RecoveryLaw",
    "LawController",
    "law_vectors",
    "kernel_flights",
    "TAU_AW",
    "LAW_CLASSES",
    "LAW_THRUST",
    "LAW_THRUSTS",
    "law_thrust",
    "LawMap",
    "law_cells",
    "law_map",
    "LATERAL_STATES",
    "LATERAL_INPUTS",
    "lateral_model",
    "design",
    "short_period_model",
    "flight_path_angle",
    "Engagement",
    "closed_loop_eigenvalues",
    "fly",
    "DESIGN_POINT",
    "WINGS_LEVEL",
    "summary",
    "DelayedController",
    "elevator_only",
    "held_controls",
    "fly_delayed",
    "delayed_cells",
    "delay_map",
    "DELAY_RECOVERERS",
    "stalled_before_recovery",
    "minimum_altitude",
]

#: Indices of beta, p, r, phi in the state, and their names.
LATERAL_STATES = ("beta", "p", "r", "phi")
_LAT = [model.STATE_NAMES.index(n) for n in LATERAL_STATES]
#: Lateral inputs, and their indices in u.
LATERAL_INPUTS = ("delta_a", "delta_r")
_LAT_U = [model.INPUT_NAMES.index(n) for n in LATERAL_INPUTS]
#: |phi| below this is "wings level" in the reports [rad].
WINGS_LEVEL = math.radians(5.0)
#: Time constant of the elevator loop's back-calculation anti-windup [s].
TAU_AW = 0.1


@dataclass(frozen=True)
class LawParameters:
    """Design parameters of the recovery law (SI, radians).

    Attributes
    ----------
    beta_max, p_max, r_max, phi_max : float
        Bryson's-rule scales of the lateral LQR state weights,
        Q = diag(1/x_max^2) [rad, rad/s, rad/s, rad].
    alpha_err_max, q_max, z_max, delta_e_scale : float
        Bryson's-rule scales of the elevator LQR: alpha error [rad], pitch
        rate [rad/s], integral of the alpha error [rad s], elevator [rad].
    delta_a_max, delta_r_max : float or None
        Aileron and rudder travel +- [rad], also the Bryson scales of the
        lateral R; None: the aircraft's values.
    rate_max : float or None
        Rate limit of every surface [rad/s]; None: the aircraft's
        ``surface_rate_max``.
    tau : float
        Servo time constant [s].
    alpha_margin : float
        The alpha command never exceeds alpha_stall minus this [rad].
    phi_pull_full, phi_pull_none : float
        Pull schedule: full pull for |phi| <= phi_pull_full, none for
        |phi| >= phi_pull_none, a cosine blend between [rad].
    gamma_ref : float
        Flight-path angle the pull-up levels off at [rad].
    k_gamma : float
        Alpha command per radian of flight-path error [-]: the pull-up is
        alpha_level + k_gamma (gamma_ref - gamma), capped at the full pull.
    use_rudder : bool
        Design with rudder (coordination, yaw damping) or aileron only.
    """

    beta_max: float = math.radians(5.0)
    p_max: float = math.radians(30.0)
    r_max: float = math.radians(20.0)
    phi_max: float = math.radians(10.0)
    alpha_err_max: float = math.radians(1.0)
    q_max: float = math.radians(10.0)
    z_max: float = math.radians(1.0)
    delta_e_scale: float = math.radians(5.0)
    delta_a_max: float | None = None
    delta_r_max: float | None = None
    rate_max: float | None = None
    tau: float = 0.05
    alpha_margin: float = math.radians(1.0)
    phi_pull_full: float = math.radians(30.0)
    phi_pull_none: float = math.radians(60.0)
    gamma_ref: float = math.radians(5.0)
    k_gamma: float = 1.0
    use_rudder: bool = True

    def __post_init__(self):
        for name in ("beta_max", "p_max", "r_max", "phi_max", "alpha_err_max", "q_max",
                     "z_max", "delta_e_scale", "tau"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                           and v > 0):
                raise InputError(f"law parameter {name} must be a finite number > 0, got {v!r}")
        from ..validate import real

        for name in ("delta_a_max", "delta_r_max", "rate_max", "alpha_margin", "k_gamma"):
            v = getattr(self, name)
            if v is not None or name in ("alpha_margin", "k_gamma"):
                real(v, f"law parameter {name}")
        for name in ("delta_a_max", "delta_r_max", "rate_max"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise InputError(f"law parameter {name} must be > 0 (or None), got {v}")
        for name in ("alpha_margin", "k_gamma"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"law parameter {name} must be a finite number >= 0, got {v}")
        if not math.isfinite(self.gamma_ref) or abs(self.gamma_ref) >= math.pi / 4:
            raise InputError(f"law parameter gamma_ref must be within (-45, 45) deg, got "
                             f"{math.degrees(self.gamma_ref):g} deg")
        if not 0 <= self.phi_pull_full < self.phi_pull_none <= math.pi / 2:
            raise InputError("law parameters need 0 <= phi_pull_full < phi_pull_none <= 90 deg")


def _jacobians(turn: GlidingTurn):
    # The one place the linear model is taken: spiralctl.analysis.linear's model about the
    # gliding turn (exact Jacobians of Eqs. (1)-(7) from the sympy model).
    lm = linear.about_turn(turn)
    return lm.A, lm.B


def lateral_model(turn: GlidingTurn) -> control.StateSpace:
    """Lateral part of the linear model about the gliding turn.

    The (beta, p, r, phi) rows and columns of A0 = df/dx and the (delta_a,
    delta_r) columns of B0 = df/du, the exact Jacobians of Eqs. (1)-(7) of
    [1]_ from the sympy model (the model reference, section Linearisations, item 1), as a
    python-control system with named states and inputs; outputs are the
    states. The longitudinal-lateral coupling terms (alpha, q, theta
    columns) are left out of the design model: the law is judged on the full
    nonlinear model, and :func:`closed_loop_eigenvalues` keeps them.

    Parameters
    ----------
    turn : GlidingTurn
        The design trim.

    Returns
    -------
    control.StateSpace
        4 states, 2 inputs, 4 outputs.
    """
    from ..validate import instance

    A, B = _jacobians(instance(turn, "turn", GlidingTurn))
    return control.ss(A[np.ix_(_LAT, _LAT)], B[np.ix_(_LAT, _LAT_U)], np.eye(4),
                      np.zeros((4, 2)), states=list(LATERAL_STATES),
                      inputs=list(LATERAL_INPUTS), outputs=list(LATERAL_STATES),
                      name="lateral")


def short_period_model(turn: GlidingTurn) -> control.StateSpace:
    """Short-period part (alpha, q; input delta_e) of the linear model, with
    the integral z of alpha as a third state (z' = alpha): the elevator design model.

    Parameters
    ----------
    turn : GlidingTurn
        The design trim.

    Returns
    -------
    control.StateSpace
        States alpha, q, z; input delta_e; outputs the states.
    """
    from ..validate import instance

    A, B = _jacobians(instance(turn, "turn", GlidingTurn))
    i = [0, 3]
    Aa = np.zeros((3, 3))
    Aa[:2, :2] = A[np.ix_(i, i)]
    Aa[2, 0] = 1.0
    Ba = np.zeros((3, 1))
    Ba[:2, 0] = B[i, 0]
    return control.ss(Aa, Ba, np.eye(3), np.zeros((3, 1)), states=["alpha", "q", "z"],
                      inputs=["delta_e"], outputs=["alpha", "q", "z"], name="short_period")


@dataclass(frozen=True)
class Engagement:
    """The law's memory of the trim it engaged at (all [rad], [rad/s]).

    ``alpha0``, ``q0``, ``delta_e0``: trim angle of attack, pitch rate and
    elevator (the servos start there; the pull is measured from there).
    ``alpha_level``: the wings-level alpha of the DESIGN aircraft (nominal
    data, never the true one) at the turn's speed and flight-path angle
    gamma_ref, where the pull-up levels off.
    """

    alpha0: float
    q0: float
    delta_e0: float
    alpha_level: float


@dataclass(frozen=True)
class RecoveryLaw:
    """A designed recovery law (gains and limits), made by :func:`design`.

    Attributes
    ----------
    aircraft : Aircraft
        The aircraft the law was designed for (nominal data).
    design_turn : GlidingTurn
        The trim of the design.
    params : LawParameters
    K : ndarray, shape (2, 4)
        Lateral LQR gain: [delta_a, delta_r] = -K [beta, p, r, phi].
    K_lon : ndarray, shape (1, 3)
        Elevator LQR gain on [alpha - alpha_ref, q - q0, z].
    Q, R, Q_lon, R_lon : ndarray
        LQR weights.
    plant, plant_lon : control.StateSpace
        The design models (:func:`lateral_model`, :func:`short_period_model`).
    k_ff : float
        Static elevator per alpha, -Cma/Cmde at the design alpha [-].
    delta_a_max, delta_r_max, rate_max : float
        Limits in force [rad, rad, rad/s].
    """

    aircraft: Aircraft = field(repr=False)
    design_turn: GlidingTurn = field(repr=False)
    params: LawParameters
    K: np.ndarray = field(repr=False)
    K_lon: np.ndarray = field(repr=False)
    Q: np.ndarray = field(repr=False)
    R: np.ndarray = field(repr=False)
    Q_lon: np.ndarray = field(repr=False)
    R_lon: np.ndarray = field(repr=False)
    plant: control.StateSpace = field(repr=False)
    plant_lon: control.StateSpace = field(repr=False)
    k_ff: float
    delta_a_max: float
    delta_r_max: float
    rate_max: float

    @property
    def alpha_pull(self) -> float:
        """Cap of the alpha command, alpha_stall - alpha_margin [rad]."""
        return self.aircraft.alpha_stall - self.params.alpha_margin

    def numbers(self, engage: Engagement) -> dict:
        """The law's numbers engaged at `engage`: the named parameters of
        :func:`spiralctl.law.rates.law_rates` after the state (floats; arrays
        of :class:`Engagement` fields give arrays)."""
        p = self.params
        lo, hi = self.limits()
        K, k = np.asarray(self.K, float), np.asarray(self.K_lon, float)[0]
        return {"alpha0": engage.alpha0, "q0": engage.q0, "delta_e0": engage.delta_e0,
                "alpha_level": engage.alpha_level, "k_gamma": float(p.k_gamma),
                "gamma_ref": float(p.gamma_ref), "alpha_pull": float(self.alpha_pull),
                "phi_pull_full": float(p.phi_pull_full),
                "phi_pull_none": float(p.phi_pull_none),
                **{f"k_{s}_{x}": float(K[i, j]) for i, s in enumerate("ar")
                   for j, x in enumerate(LATERAL_STATES)},
                "k_alpha": float(k[0]), "k_q": float(k[1]), "k_z": float(k[2]),
                "k_ff": float(self.k_ff),
                **{f"{u}_min": float(v) for u, v in zip(("delta_e", "delta_a", "delta_r"), lo)},
                **{f"{u}_max": float(v) for u, v in zip(("delta_e", "delta_a", "delta_r"), hi)},
                "rate_max": float(self.rate_max), "tau": float(p.tau), "tau_aw": TAU_AW}

    def alpha_command(self, x, engage: Engagement) -> float:
        """Alpha command [rad] at airframe state `x`: pull-up blended on |phi|, capped
        (:func:`spiralctl.law.rates.law_rates`)."""
        return _law_at(x, (0.0, 0.0, 0.0, 0.0), self.numbers(engage))[4]

    def raw_command(self, x, z: float, engage: Engagement) -> np.ndarray:
        """Surface commands [delta_e, delta_a, delta_r] [rad] before the travel limits.

        Parameters
        ----------
        x : ndarray, shape (7,)
            Airframe state [rad, rad/s].
        z : float
            Integral of the alpha error [rad s].
        engage : Engagement
            Where the law took over.
        """
        return np.array(_law_at(x, (0.0, 0.0, 0.0, z), self.numbers(engage))[5:8])

    def limits(self):
        """(lower, upper) travel of [delta_e, delta_a, delta_r] [rad]."""
        ac = self.aircraft
        return (np.array([ac.delta_e_min, -self.delta_a_max, -self.delta_r_max]),
                np.array([ac.delta_e_max, self.delta_a_max, self.delta_r_max]))

    def engage(self, turn: GlidingTurn) -> Engagement:
        """What the law remembers from the trim it takes over at."""
        lvl = trim(self.aircraft, turn.V, 0.0, self.params.gamma_ref, climb=True)
        return Engagement(alpha0=float(turn.alpha), q0=float(turn.q),
                          delta_e0=float(turn.delta_e), alpha_level=float(lvl.alpha))

    def controller(self, turn: GlidingTurn) -> "LawController":
        """The law engaged at trim `turn`, with its servos, for :func:`simulate`."""
        return LawController(self, turn)


def flight_path_angle(x) -> float:
    """Flight-path angle gamma [rad] from the state, Eq. (8) in [1]_."""
    alpha, beta, _p, _q, _r, phi, theta = (float(v) for v in x[:7])
    sg = (math.sin(theta) * math.cos(beta) * math.cos(alpha)  # [1] Eq. (8)
          - math.sin(phi) * math.cos(theta) * math.sin(beta)
          - math.cos(phi) * math.cos(theta) * math.cos(beta) * math.sin(alpha))
    return math.asin(max(-1.0, min(1.0, sg)))


def _law_at(x, xc, numbers: dict):
    """:func:`spiralctl.law.rates.law_rates` at airframe state `x` (Euler form) and
    controller states `xc` (servo positions, alpha-error integral)."""
    alpha, beta, p, q, r, phi, theta = (float(v) for v in x[:7])
    de, da, dr, z = (float(v) for v in xc[:4])
    return rates.law_rates(alpha, beta, p, q, r, phi, theta, de, da, dr, z, **numbers)


class LawController:
    """The law flying three rate-limited servos: the ``controller`` of :func:`simulate`.

    States ``xc = [delta_e, delta_a, delta_r, z]``: the surface positions
    [rad], starting at the trim, and the integral of the alpha error
    [rad s], starting at 0. The output (what the airframe sees) is the
    surface positions. The arithmetic is :func:`spiralctl.law.rates.law_rates`,
    the function the compiled kernel flies the law's maps with.
    """

    n_states = rates.LAW_STATES

    def __init__(self, law: RecoveryLaw, turn: GlidingTurn):
        self.law = law
        self.turn = turn
        self.x0 = np.concatenate([np.array(turn.u, float), [0.0]])
        self.engagement = law.engage(turn)
        self.numbers = law.numbers(self.engagement)

    def derivative(self, t, x, xc):
        """Servo rates clip((cmd - delta)/tau, -rate, rate) [rad/s] and z' [rad]."""
        return np.array(_law_at(x, xc, self.numbers)[:4])

    def output(self, t, x, xc):
        """Surface positions [rad]."""
        return xc[:3]


def _levels(ac: Aircraft, V, gamma_ref: float) -> np.ndarray:
    """The wings-level alpha at `gamma_ref` of `ac` at each speed of `V` (one trim a speed)."""
    lvl = {v: float(trim(ac, v, 0.0, gamma_ref, climb=True).alpha)
           for v in np.unique(V).tolist()}
    return np.array([lvl[v] for v in np.asarray(V, float).tolist()])


def law_vectors(law: RecoveryLaw, x0, u0, V, tau=None) -> np.ndarray:
    """The law engaged at each of n trims, as the kernel's law vectors.

    Parameters
    ----------
    law : RecoveryLaw
    x0 : ndarray, shape (7, n)
        Trim states [rad, rad/s] (where the law engages, :meth:`RecoveryLaw.engage`).
    u0 : ndarray, shape (3, n)
        Trim controls [rad].
    V : float or ndarray, shape (n,)
        Speed [m/s].
    tau : float or ndarray, shape (n,), optional
        Engage at t = tau, the surfaces held before (a clock state follows
        the law's); None: at once, no clock.

    Returns
    -------
    ndarray, shape (N_LAW, n)
        Slots named in :mod:`spiralctl.law.rates` (:func:`spiralctl.maps.kernel.fly_chunk`).
    """
    x0 = np.asarray(x0, float).reshape(7, -1)
    u0 = np.asarray(u0, float).reshape(3, -1)
    n = x0.shape[1]
    V = np.broadcast_to(np.asarray(V, float), (n,))
    eng = Engagement(alpha0=x0[0], q0=x0[3], delta_e0=u0[0],
                     alpha_level=_levels(law.aircraft, V, law.params.gamma_ref))
    return rates.vectors(law.numbers(eng), rates.LAW_NUMBERS, n, controller=rates.LAW,
                    n_states=rates.LAW_STATES, phi0=x0[5], tau=tau)


#: Classes of a cell of the law's map.
LAW_CLASSES = ("recovered", "not_recovered", "trim_infeasible", "numerical_fault",
               "overspeed", "overstress")

#: Thrusts of the law's flights with speed free, set as the law engages and
#: then held: ``"clean"`` (the default, :data:`LAW_THRUST`), the trim thrust
#: with any drag device retracted -- a glide steeper than the natural one
#: trims only with a negative thrust, which becomes the idle thrust -- and the
#: throttle not moved; ``"idle"``, the throttle closed (the idle thrust in
#: every cell); ``"trim"``, the trim thrust, drag device included.
LAW_THRUSTS = ("clean", "idle", "trim")
#: The law's thrust with speed free. Pilots are taught power off, wings level,
#: then pull; flown here, closing the throttle leaves 70 slow cells of the
#: 30 m/s map (30-38 deg of bank, gamma0 -6 to -0.5 deg) without the energy to
#: climb within the horizon, so the law keeps the power it has and only sheds
#: the drag device (``benchmarks/law_speed_free.py`` measures all three).
LAW_THRUST = "clean"


@dataclass(frozen=True)
class LawMap:
    """Verdicts of the recovery law on n cells (SI, radians).

    Attributes
    ----------
    cells : CellTable
        The cells as the elevator-only map has them
        (:class:`spiralctl.maps.recovery.CellTable`, same order), classification
        one of :data:`LAW_CLASSES`; ``t_recovery`` (t* of Eq. (21) [s]),
        ``gamma_min`` [rad] and ``height_lost`` (to t* [m]) for recovered
        cells, NaN otherwise; ``step`` and ``stall_step`` NaN (the law has no
        step); ``reason`` says why a cell is not recovered.
    t_wings_level : ndarray, shape (n,)
        First time |phi| < :data:`WINGS_LEVEL` [s] (NaN: never, or not flown).
    alpha_max : ndarray, shape (n,)
        Peak alpha over the flight [rad].
    load_factor_max : ndarray, shape (n,)
        Peak load factor (at the integrator's step ends) [-].
    """

    cells: "object"
    t_wings_level: np.ndarray
    alpha_max: np.ndarray
    load_factor_max: np.ndarray

    def __len__(self) -> int:
        return len(self.cells)

    def counts(self) -> dict:
        """Number of cells in each of :data:`LAW_CLASSES`."""
        return {c: int(np.sum(self.cells.classification == c)) for c in LAW_CLASSES}

    def columns(self, degrees: bool = True) -> dict:
        """Named columns for a CSV (deg if `degrees`)."""
        k = 180 / math.pi if degrees else 1.0
        s = "_deg" if degrees else ""
        cols = {n: v for n, v in self.cells.columns(degrees).items()
                if not n.startswith(("step", "stall_step"))}
        reason = cols.pop("reason")
        cols.update({"t_wings_level_s": self.t_wings_level, "alpha_max" + s: self.alpha_max * k,
                     "load_factor_max": self.load_factor_max, "reason": reason})
        return cols

    @staticmethod
    def concatenate(maps) -> "LawMap":
        """Join maps (chunks), in order."""
        from ..maps.recovery import CellTable

        maps = list(maps)
        return LawMap(cells=CellTable.concatenate([m.cells for m in maps]),
                      **{k: np.concatenate([getattr(m, k) for m in maps])
                         for k in ("t_wings_level", "alpha_max", "load_factor_max")})


def _checked_flights(law, aircraft, V, phi, gamma, T, rtol, atol, h_max, criterion):
    """The arguments of the law's batch flights (:func:`law_cells`, :func:`delayed_cells`)
    checked (InputError naming the first that is wrong); the cells as flat arrays."""
    from ..analysis.criteria import CRITERIA
    from ..validate import cells, choice, instance, positive, tolerance

    instance(law, "law", RecoveryLaw, "a RecoveryLaw (from design())")
    if aircraft is not None:
        instance(aircraft, "aircraft", Aircraft)
    positive(T, "horizon T", unit="s")
    tolerance(rtol, "rtol"), tolerance(atol, "atol"), positive(h_max, "h_max", unit="s")
    choice(criterion, "criterion", CRITERIA)
    return cells(V, phi, gamma)


def law_cells(law: RecoveryLaw, aircraft: Aircraft | None, V, phi, gamma, *, T: float = 20.0,
              rtol: float = 1e-8, atol: float = 1e-10, h_max: float = 0.5,
              criterion: str = "eq21", model=None, thrust: str = LAW_THRUST,
              flights=None) -> LawMap:
    """Fly the law from n cells at once on the compiled kernel.

    Each cell is trimmed (:func:`spiralctl.maps.recovery.trim_cells`, the trims of
    the elevator-only map), the law engages at its trim (:func:`law_vectors`),
    and all flights are integrated by :func:`kernel_flights` (the compiled
    kernel, :func:`spiralctl.maps.kernel.fly_chunk`, flying
    :func:`spiralctl.law.rates.law_rates`) over [0, T], stopping only at the
    stall or a failure. A cell is ``recovered`` by the verdict of `criterion`
    (:mod:`spiralctl.analysis.criteria`, the verdicts of :func:`fly`): for ``eq21``,
    Eq. (21) of [1]_ met at some t* in [0, T] with alpha < alpha_stall over
    all of [0, T]; both verdicts are kept (``class_eq21``,
    ``class_sustained``).

    Parameters
    ----------
    law : RecoveryLaw
        Designed once (on the nominal aircraft); never retuned here.
    aircraft : Aircraft or None
        The aircraft flown (its data, trims, stall); None: ``law.aircraft``.
    V, phi, gamma : float or array_like, shape (n,)
        Speed [m/s], bank [rad], flight-path angle [rad] (broadcast together).
    T : float
        Horizon [s].
    rtol, atol, h_max : float
        Batch integrator tolerances and largest step [s]. With the defaults
        t* agrees with :func:`fly` (scipy DOP853, rtol 1e-8) to better than
        1e-3 s and the height lost to better than 1e-2 m (tests/law/test_law.py).
    criterion : {"eq21", "sustained"}
        The verdict reported as the class.
    model : str or FlightModel, optional
        The flight model (:mod:`spiralctl.model.flight`); default constant speed.
        Speed free, each cell starts from its trim with the trim thrust, the
        thrust becomes `thrust` as the law engages, and a recovered flight
        that exceeds the never-exceed speed ``V_NE`` or the
        limit load factor ``n_limit`` anywhere in [0, T] is classed
        ``overspeed`` or ``overstress`` instead.
    thrust : str
        Speed free: the thrust of the flights, one of :data:`LAW_THRUSTS`
        (default :data:`LAW_THRUST`).
    flights : callable, optional
        The integrator of the flights, called as :func:`kernel_flights` (the
        default). The tests pass the numpy batch engine's
        (``integrate_batch`` (``tests/batch_integrator.py``)) as a cross-check:
        the same classes (tests/maps/test_kernel.py).

    Returns
    -------
    LawMap

    Notes
    -----
    Recovery, Eq. (21) in [1]_:

    .. math:: \\operatorname{sign}\\dot\\gamma(t^*) = \\operatorname{sign}\\gamma(t^*) = +1
    """
    V, phi, gamma = _checked_flights(law, aircraft, V, phi, gamma, T, rtol, atol, h_max,
                                     criterion)
    if not isinstance(thrust, str) or thrust not in LAW_THRUSTS:
        raise InputError(f"unknown thrust of the law's flights {thrust!r} (one of "
                         f"{', '.join(LAW_THRUSTS)})")
    ac = law.aircraft if aircraft is None else aircraft

    def make(x0, u0, v, ok):
        return law_vectors(law, x0, u0, v), np.concatenate([u0, np.zeros((1, v.size))])

    return _controller_cells(make, ac, V, phi, gamma, T=T, rtol=rtol, atol=atol, h_max=h_max,
                             criterion=criterion, model=model, thrust=thrust,
                             flights=flights)


def law_thrust(ac: Aircraft, T_trim, thrust: str = LAW_THRUST):
    """The thrust [N] of the law's flights (one of :data:`LAW_THRUSTS`) from the
    trim thrust `T_trim` [N] (float or array), for the aircraft `ac`."""
    from ..validate import instance, reals

    instance(ac, "ac", Aircraft)
    T_trim = reals(T_trim, "T_trim", empty=True)
    if thrust == "idle":
        return np.full_like(np.asarray(T_trim, float), float(ac.idle_thrust))
    if thrust == "clean":
        return np.maximum(T_trim, float(ac.idle_thrust))
    if thrust == "trim":
        return np.asarray(T_trim, float)
    raise InputError(f"unknown thrust of the law's flights {thrust!r} (one of "
                     f"{', '.join(LAW_THRUSTS)})")


def _flight_params(ac, mdl, x0, u0, V, thrust):
    """Parameters of the batch flights: the aircraft's, or speed free per cell, the
    thrust of `thrust` (:func:`law_thrust`) from each cell's trim."""
    if not mdl.speed_free:
        return ac.param_vector()
    from ..model.flight import batch_params

    P = batch_params(ac, x0, u0, V, kind="trim")
    P[-2] = law_thrust(ac, P[-2], thrust)
    return P


def kernel_flights(y0, V, P, C, *, T, alpha_stop, rtol, atol, h_max, phi_level):
    """Fly n cells with their controllers on the compiled kernel.

    Parameters
    ----------
    y0 : ndarray, shape (9 or 10 + controller states, n)
        Initial states, as :func:`spiralctl.maps.kernel.fly_chunk` takes them.
    V, P, C
        Speeds [m/s], model parameters, law vectors (:func:`law_vectors`).
    T, alpha_stop, rtol, atol, h_max, phi_level : float
        As :func:`spiralctl.maps.kernel.fly_chunk`.

    Returns
    -------
    BatchResult
        :class:`spiralctl.analysis.simulate.BatchResult` of the flights.
    """
    from .. import codes as k
    from ..analysis import simulate as sim
    from ..maps import kernel

    if not kernel.available():
        raise InputError("the law's maps fly on the compiled kernel: they need numba "
                         "(and SPIRALCTL_NO_KERNEL unset)")
    res = kernel.fly_chunk(y0, V, P, C, T=T, alpha_stop=alpha_stop, rtol=rtol, atol=atol,
                           h_max=h_max, phi_level=phi_level)
    asin = lambda v: np.arcsin(np.clip(v, -1.0, 1.0))  # noqa: E731
    return sim.BatchResult(status=res[:, k.RES_STATUS].astype(int), t_end=res[:, k.RES_T_END],
                           t_recovery=res[:, k.RES_T_STAR],
                           gamma_min=asin(res[:, k.RES_SIN_GAMMA_MIN]),
                           height_lost=np.maximum(0.0, -res[:, k.RES_HEIGHT_AT_T_STAR]),
                           alpha_max=res[:, k.RES_ALPHA_MAX],
                           steps=res[:, k.RES_STEPS].astype(int),
                           load_factor_max=res[:, k.RES_N_MAX], t_level=res[:, k.RES_T_LEVEL],
                           gamma_min_after=asin(res[:, k.RES_SIN_GAMMA_AFTER]),
                           gamma_end=asin(res[:, k.RES_SIN_GAMMA_END]),
                           phi_end=res[:, k.RES_PHI_END],
                           height_lost_total=np.maximum(0.0, -res[:, k.RES_HEIGHT_MIN]),
                           V_max=res[:, k.RES_V_MAX])


def _controller_cells(make_controller, ac, V, phi, gamma, *, T, rtol, atol, h_max,
                      criterion="eq21", tau=0.0, model=None, thrust="trim",
                      flights=None) -> LawMap:
    """Trim n cells and fly from each the controller of ``make_controller(x0, u0, V,
    ok)`` (its law vectors and initial states; ``ok``: the indices of the cells that
    trim) by `flights` (:func:`kernel_flights`): the body of :func:`law_cells`,
    shared with :func:`delayed_cells`, whose recovery engages at `tau` (scalar or (n,)):
    a stall before it is said to be one."""
    from ..maps import recovery as rec
    from ..model.flight import get_model

    mdl = get_model(model)
    from ..validate import check_horizon

    check_horizon(T)
    V, phi, gamma = (np.array(a, float).ravel() for a in np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, float)) for a in (V, phi, gamma))))
    n = V.size
    check_condition(V, phi, gamma)
    z, cls, reason = rec.trim_cells(ac, V, phi, gamma)
    ok = np.flatnonzero(cls < 0)
    nan = lambda: np.full(n, np.nan)  # noqa: E731
    t_rec, g_min, h_lost, h_tot, t_lvl, a_max, n_max, v_max = (nan() for _ in range(8))
    by = {c: cls.copy() for c in ("eq21", "sustained")}
    if ok.size:
        alpha, beta, theta, psid, de0, da0, dr0 = z[:, ok]
        ph = phi[ok]
        x0 = np.stack([alpha, beta, -psid * np.sin(theta), psid * np.sin(ph) * np.cos(theta),
                       psid * np.cos(ph) * np.cos(theta), ph, theta])
        u0 = np.stack([de0, da0, dr0])
        C, xc0 = make_controller(x0, u0, V[ok], ok)
        P = _flight_params(ac, mdl, x0, u0, V[ok], thrust)
        xs = np.concatenate([x0, V[ok][None]]) if mdl.speed_free else x0
        r = (flights or kernel_flights)(
            np.concatenate([mdl.quaternion_state(xs), xc0]), V[ok], P, C, T=T,
            alpha_stop=ac.alpha_stall, rtol=rtol, atol=atol, h_max=h_max,
            phi_level=WINGS_LEVEL)
        st = r.status
        verdict = {"eq21": r.eq21(), "sustained": r.sustained(gamma[ok])}
        lr = np.full(ok.size, "", dtype=object)
        s = st == STALLED
        tau_ok = np.broadcast_to(np.asarray(tau, float), (n,))[ok]
        lr[s] = [f"alpha reached alpha_stall at t = {t:.2f} s"
                 + (f", before the recovery engaged at {tc:g} s" if t < tc else "")
                 for t, tc in zip(r.t_end[s], tau_ok[s])]
        f = (st == FAILED) & ~verdict["eq21"]
        lr[f] = [f"{nm} at t = {t:.2f} s" for nm, t in zip(r.status_names()[f], r.t_end[f])]
        lr[(st == COMPLETED) & ~verdict[criterion]] = (
            "no t* with gamma > 0 and rising within T" if criterion == "eq21"
            else "Eq. (21) not met, or the dive resumed after t*")
        over_v = over_n = np.zeros(ok.size, bool)
        if mdl.speed_free:  # the limits hold over the whole flight
            over_v = r.V_max > ac.V_NE
            over_n = r.load_factor_max > ac.n_limit
        for c, got in verdict.items():
            lc = np.where(got, RECOVERED, NOT_RECOVERED)
            lc[f & ~got] = NUMERICAL_FAULT
            lc[got & over_n] = rec.OVERSTRESS
            lc[got & over_v] = rec.OVERSPEED
            by[c][ok] = lc
        lr[over_n] = [f"recovers, but the load factor reaches {v:.2f} (limit {ac.n_limit:g})"
                      for v in r.load_factor_max[over_n]]
        lr[over_v] = [f"recovers, but the speed reaches {v:.1f} m/s (V_NE {ac.V_NE:.1f} m/s)"
                      for v in r.V_max[over_v]]
        got = verdict[criterion] & ~over_v & ~over_n
        reason[ok] = np.where(got, "", lr)
        t_rec[ok] = np.where(got, r.t_recovery, np.nan)
        g_min[ok] = np.where(got, r.gamma_min, np.nan)
        h_lost[ok] = np.where(got, r.height_lost, np.nan)
        h_tot[ok] = np.where(got, r.height_lost_total, np.nan)
        t_lvl[ok], a_max[ok], n_max[ok] = r.t_level, r.alpha_max, r.load_factor_max
        v_max[ok] = r.V_max
    names = np.asarray(rec.CLASSES, dtype=object)
    cells = rec.CellTable(V=V, phi=phi, gamma=gamma,
                          classification=names[by[criterion]],
                          step=nan(), stall_step=nan(), t_recovery=t_rec, gamma_min=g_min,
                          height_lost=h_lost, reason=reason, T=float(T),
                          alpha_stall=float(ac.alpha_stall), height_lost_total=h_tot,
                          alpha_max=a_max, load_factor_max=n_max, V_max=v_max,
                          class_eq21=names[by["eq21"]], class_sustained=names[by["sustained"]],
                          criterion=criterion)
    return LawMap(cells=cells, t_wings_level=t_lvl, alpha_max=a_max, load_factor_max=n_max)


def law_map(law: RecoveryLaw, aircraft: Aircraft | None, V, phi, gamma, *, T: float = 20.0,
            chunk_size: int = 4096, progress=None, **kw) -> LawMap:
    """The law's map on the grid V x phi x gamma, cells in the order of
    :func:`spiralctl.maps.recovery.recovery_map` (V, then phi, then gamma).

    Parameters
    ----------
    law : RecoveryLaw
    aircraft : Aircraft or None
        The aircraft flown; None: ``law.aircraft``.
    V : float or array_like
        Speeds [m/s].
    phi, gamma : array_like
        Bank and flight-path angle grids [rad].
    T : float
        Horizon [s].
    chunk_size : int
        Cells per call of :func:`law_cells`.
    progress : callable, optional
        Called with the number of cells finished after each chunk.
    **kw
        Passed to :func:`law_cells`.

    Returns
    -------
    LawMap
    """
    from ..maps.recovery import grid_chunks
    from ..validate import instance, positive

    instance(law, "law", RecoveryLaw, "a RecoveryLaw (from design())")
    positive(T, "horizon T", unit="s")
    return LawMap.concatenate(grid_chunks(
        lambda v, p, g: law_cells(law, aircraft, v, p, g, T=T, **kw), V, phi, gamma,
        chunk_size, progress))


def design(aircraft: Aircraft, turn: GlidingTurn | None = None,
           params: LawParameters | None = None) -> RecoveryLaw:
    """Design the recovery law on the linear model about a gliding turn.

    Parameters
    ----------
    aircraft : Aircraft
    turn : GlidingTurn, optional
        Design trim; the paper's Fig. 4 case (:data:`DESIGN_POINT`) of
        `aircraft` if omitted.
    params : LawParameters, optional

    Returns
    -------
    RecoveryLaw

    Notes
    -----
    Why LQR (``control.lqr``) rather than pole placement: the lateral plant
    has two inputs for four states, so placement leaves the eigenvectors
    (which input does what) free and unguided; LQR fixes them by trading
    the state excursions against the control effort, and its guaranteed
    margins (gain margin from 1/2 to infinity, phase margin 60 deg in each
    input loop) cover the change of the plant from the design turn to the
    other turns of the map and to the perturbed aircraft, with one design.

    Why these weights: Bryson's rule, Q = diag(1/x_max^2), R = diag(1/u_max^2),
    with u_max the aileron and rudder travel, so that the gains are sized to
    the actuator limits rather than to arbitrary numbers. phi_max = 10 deg
    makes bank the dominant error (the law's job is to level the wings);
    beta_max = 5 deg asks for coordination; p_max = 30 deg/s and r_max =
    20 deg/s are rates a light aircraft tolerates in a roll-out. For the
    elevator, alpha_err_max = 1 deg (the stall margin) and z_max = 1 deg s
    make the alpha tracking tight and without steady error, q_max = 10 deg/s
    damps the pitch, and delta_e_scale = 5 deg (the paper's step) sizes the
    elevator. The design is made at the Fig. 4 case because that is the
    spiral dive the law must beat.

    .. math::

        \\min_u \\int_0^\\infty (x^T Q x + u^T R u)\\, dt, \\quad
        \\dot x = A_0 x + B_0 u, \\quad u = -K x
    """
    from ..validate import instance

    instance(aircraft, "aircraft", Aircraft)
    if turn is not None:
        instance(turn, "turn", GlidingTurn)
    if params is not None:
        instance(params, "params", LawParameters)
    p = params or LawParameters()
    if turn is None:
        turn = trim(aircraft, *DESIGN_POINT)
    da_max = p.delta_a_max if p.delta_a_max is not None else aircraft.delta_a_max
    dr_max = p.delta_r_max if p.delta_r_max is not None else aircraft.delta_r_max
    rate = p.rate_max if p.rate_max is not None else aircraft.surface_rate_max
    plant = lateral_model(turn)
    Q = np.diag([1 / p.beta_max**2, 1 / p.p_max**2, 1 / p.r_max**2, 1 / p.phi_max**2])
    if p.use_rudder:
        R = np.diag([1 / da_max**2, 1 / dr_max**2])
        K, _S, _E = control.lqr(plant, Q, R)
    else:
        R = np.array([[1 / da_max**2]])
        K1, _S, _E = control.lqr(plant.A, plant.B[:, :1], Q, R)
        K = np.vstack([K1, np.zeros((1, 4))])
    plant_lon = short_period_model(turn)
    Q_lon = np.diag([1 / p.alpha_err_max**2, 1 / p.q_max**2, 1 / p.z_max**2])
    R_lon = np.array([[1 / p.delta_e_scale**2]])
    K_lon, _S, _E = control.lqr(plant_lon, Q_lon, R_lon)
    a0 = turn.alpha
    k_ff = -float(aircraft.deriv("Cma", a0)) / float(aircraft.deriv("Cmde", a0))
    return RecoveryLaw(aircraft=aircraft, design_turn=turn, params=p, K=np.asarray(K),
                       K_lon=np.asarray(K_lon), Q=Q, R=R, Q_lon=Q_lon, R_lon=R_lon,
                       plant=plant, plant_lon=plant_lon, k_ff=k_ff, delta_a_max=da_max,
                       delta_r_max=dr_max, rate_max=rate)


def closed_loop_eigenvalues(law: RecoveryLaw, turn: GlidingTurn | None = None) -> dict:
    """Closed-loop eigenvalues [1/s] of the law about a gliding turn.

    Parameters
    ----------
    law : RecoveryLaw
    turn : GlidingTurn, optional
        Where to evaluate; the design turn if omitted. (Wings level at
        gamma_ref, ``trim(ac, V, 0, law.params.gamma_ref, climb=True)``, is where the
        recovery ends.)

    Returns
    -------
    dict
        ``"open_lateral"`` (4): the lateral design model at `turn`;
        ``"lateral"`` (4): A - B K on it;
        ``"open_short_period"`` (2) and ``"short_period"`` (3): the elevator
        design model without and with its loop (A - B K_lon, integrator
        included);
        ``"open_full"`` (7): the full linear airframe A0;
        ``"full"`` (11): the full 7-state linear airframe (all couplings)
        with the three servos in their linear range (no clipping, no rate
        limit), the integrator and every loop of the law closed, including
        the alpha command's dependence on phi and gamma, linearised at
        `turn`. Each sorted by real part.
    """
    from ..validate import instance

    instance(law, "law", RecoveryLaw, "a RecoveryLaw (from design())")
    if turn is not None:
        instance(turn, "turn", GlidingTurn)
    turn = law.design_turn if turn is None else turn
    A, B = _jacobians(turn)
    lat = lateral_model(turn)
    sp = short_period_model(turn)
    eng = law.engage(turn)
    # x' = A x + B d, d' = (G x + g z - d)/tau, z' = alpha - alpha_ref(x): Jacobians
    # of the law by central differences at the turn (the law is piecewise smooth).
    G = np.zeros((3, 7))
    E = np.zeros(7)
    h = 1e-7
    for j in range(7):
        e = np.zeros(7)
        e[j] = h
        G[:, j] = (law.raw_command(turn.x + e, 0.0, eng)
                   - law.raw_command(turn.x - e, 0.0, eng)) / (2 * h)
        E[j] = ((turn.x[0] + e[0] - law.alpha_command(turn.x + e, eng))
                - (turn.x[0] - e[0] - law.alpha_command(turn.x - e, eng))) / (2 * h)
    gz = np.array([-law.K_lon[0, 2], 0.0, 0.0])
    tau = law.params.tau
    Af = np.zeros((11, 11))
    Af[:7, :7], Af[:7, 7:10] = A, B
    Af[7:10, :7], Af[7:10, 7:10], Af[7:10, 10] = G / tau, -np.eye(3) / tau, gz / tau
    Af[10, :7] = E

    def srt(ev):
        return np.array(sorted(ev, key=lambda z: (z.real, z.imag)))

    return {"open_lateral": srt(np.linalg.eigvals(lat.A)),
            "lateral": srt(np.linalg.eigvals(lat.A - lat.B @ law.K)),
            "open_short_period": srt(np.linalg.eigvals(sp.A[:2, :2])),
            "short_period": srt(np.linalg.eigvals(sp.A - sp.B @ law.K_lon)),
            "open_full": srt(np.linalg.eigvals(A)),
            "full": srt(np.linalg.eigvals(Af))}


def summary(resp, wings_level: float = WINGS_LEVEL) -> dict:
    """What a recovery achieved: the numbers ``spiralctl recover`` compares.

    Parameters
    ----------
    resp : Response
        Elevator-only or law-flown response.
    wings_level : float
        |phi| below which the wings count as level [rad].

    Returns
    -------
    dict
        status, recovered (Eq. 21), sustained, verdicts (both by name),
        t_recovery [s], t_wings_level [s] (None: never), height_lost_m (to t*),
        height_lost_total_m (whole run), load_factor_max, alpha_max_deg, phi_final_deg,
        gamma_final_deg, message.
    """
    from ..analysis.simulate import Response
    from ..validate import instance, positive

    instance(resp, "resp", Response, "a Response (from simulate() or fly())")
    wings_level = positive(wings_level, "wings_level", unit="rad")
    lvl = np.flatnonzero(np.abs(resp.phi) < wings_level)
    return {"status": resp.status, "recovered": bool(resp.recovered),
            "sustained": bool(resp.sustained), "verdicts": resp.verdicts,
            "height_lost_total_m": resp.height_lost_total,
            "t_recovery": resp.t_recovery,
            "t_wings_level": float(resp.t[lvl[0]]) if lvl.size else None,
            "height_lost_m": resp.height_lost, "load_factor_max": float(resp.load_factor.max()),
            "alpha_max_deg": math.degrees(float(resp.alpha.max())),
            "phi_final_deg": math.degrees(float(resp.phi[-1])),
            "gamma_final_deg": math.degrees(float(resp.gamma[-1])), "message": resp.message}


def fly(law: RecoveryLaw, turn: GlidingTurn, T: float = 20.0, **kw):
    """Nonlinear response with the law flying from trim `turn`.

    Parameters
    ----------
    law : RecoveryLaw
    turn : GlidingTurn
        The initial trim (the law engages at t = 0).
    T : float
        Horizon [s].
    **kw
        Passed to :func:`spiralctl.analysis.simulate.simulate`; with the speed-free
        model, ``thrust="clean"`` flies the law's default thrust of
        :func:`law_cells` (:data:`LAW_THRUST`).

    Returns
    -------
    Response
        With ``xc`` the servo positions and the alpha-error integral.
    """
    from ..analysis.simulate import simulate
    from ..model.trim import SpeedFreeTurn
    from ..validate import instance

    instance(law, "law", RecoveryLaw, "a RecoveryLaw (from design())")
    instance(turn, "turn", (GlidingTurn, SpeedFreeTurn))
    if kw.get("thrust") == "clean":  # (the law's thrust of law_cells; see LAW_THRUSTS)
        import dataclasses

        from ..model.flight import ThrustLaw, get_model
        from ..model.trim import speed_free_turn

        if not get_model(kw.get("model")).speed_free:
            raise InputError("thrust 'clean' is a thrust of the speed-free model")
        turn = turn_of(turn)
        sft = speed_free_turn(turn, "trim")
        sft = dataclasses.replace(sft, thrust_law=ThrustLaw(
            "clean", float(law_thrust(turn.aircraft, sft.thrust, "clean")), 0.0))
        return simulate(sft, 0.0, T, controller=law.controller(turn),
                        **{k: v for k, v in kw.items() if k != "thrust"})
    return simulate(turn, 0.0, T, controller=law.controller(turn), **kw)


# -- reaction time: the recovery engaged after a delay -------------------------------
#
# The scenario: from the trimmed gliding turn the controls are "as flown" -- the
# elevator stepped by d_delta_e at t = 0 (the paper's pull of Fig. 4, -5 deg, by
# default), aileron and rudder at trim -- until the recovery engages at t = tau.
# From tau on a recoverer flies the surfaces from where they are: the designed law,
# the alpha-command pull (:func:`elevator_only`), or the sequenced pilot
# (:mod:`spiralctl.law.pilot`). tau = 0 is the law engaged at t = 0 from trim, as
# :func:`fly` and :func:`law_cells`. Heights lost count from t = 0.

#: The recoverers of :func:`delayed_cells` and ``spiralctl recover --delay``.
DELAY_RECOVERERS = ("law", "elevator", "pilot")


def elevator_only(law: RecoveryLaw) -> RecoveryLaw:
    """The alpha-command pull: `law` with its lateral loop removed and no bank schedule.

    Aileron and rudder stay where they are (the lateral gain K is zero); the
    elevator pulls at once, whatever the bank, to the law's alpha command
    (the level-off command capped at alpha_stall - alpha_margin), tracked by
    the law's own elevator loop. It is the "just pull" pilot, with the same
    servos and alpha protection as the law, so that the difference to the
    law is the roll-out alone.
    """
    from ..validate import instance

    instance(law, "law", RecoveryLaw, "a RecoveryLaw (from design())")
    p = replace(law.params, phi_pull_full=math.radians(89.0), phi_pull_none=math.pi / 2)
    return replace(law, params=p, K=np.zeros_like(law.K))


def held_controls(aircraft: Aircraft, u_trim, d_delta_e: float, tau: float) -> np.ndarray:
    """The controls as flown before the recovery: trim with the elevator stepped.

    Parameters
    ----------
    aircraft : Aircraft
    u_trim : array_like, shape (3,) or (3, n)
        Trim [delta_e, delta_a, delta_r] [rad].
    d_delta_e : float
        Elevator step at t = 0 [rad] (negative: pull).
    tau : float
        Delay [s]; for tau = 0 there is no "as flown" interval and the trim
        controls are returned unchanged.

    Returns
    -------
    ndarray
        Same shape as `u_trim`; the elevator clipped to its travel.
    """
    from ..validate import instance, real, reals

    instance(aircraft, "aircraft", Aircraft)
    u = reals(u_trim, "u_trim").copy()  # (3,) or (3, n)
    if u.shape[:1] != (3,):
        raise InputError(f"u_trim must have 3 rows (delta_e, delta_a, delta_r), got shape "
                         f"{u.shape}")
    d_delta_e = real(d_delta_e, "d_delta_e", unit="rad")
    tau = reals(tau, "tau", lo=0.0, unit="s")
    if tau.shape not in ((), u.shape[1:]):
        raise InputError(f"tau must be one delay or one per case (shape {u.shape[1:]}), got "
                         f"shape {tau.shape}")
    u[0] = np.where(np.asarray(tau) > 0,
                    np.clip(u[0] + d_delta_e, aircraft.delta_e_min, aircraft.delta_e_max), u[0])
    return u


def _check_delay(tau, d_delta_e):
    from ..validate import real, reals

    reals(tau, "delay tau", lo=0.0, unit="s")
    real(d_delta_e, "elevator step d_delta_e", unit="rad")
    try:
        t = np.asarray(tau, float)
    except (TypeError, ValueError):
        raise InputError(f"delay must be a finite number >= 0 s, got {tau!r}") from None
    if t.size == 0 or not (np.all(np.isfinite(t)) and np.all(t >= 0)):
        raise InputError(f"delay must be a finite number >= 0 s, got {tau}")
    if not math.isfinite(d_delta_e):
        raise InputError(f"elevator step must be a finite number, got {d_delta_e}")


class DelayedController:
    """A :func:`spiralctl.analysis.simulate.simulate` controller engaged at t = tau.

    Before tau the surfaces are held at `u_held` (all state derivatives
    zero); from tau on `inner` flies from there. `inner` is a per-case
    controller whose first three states are the surface positions and whose
    output is those positions (:class:`LawController`,
    :class:`spiralctl.law.pilot.PilotController`); its other states start at its
    own ``x0`` when it engages.

    Parameters
    ----------
    inner : controller
    tau : float
        Engagement time [s].
    u_held : array_like, shape (3,)
        Surface positions before tau [rad].
    """

    def __init__(self, inner, tau: float, u_held):
        self.inner, self.tau = inner, float(tau)
        self.n_states = int(inner.n_states)
        self.x0 = np.concatenate([np.asarray(u_held, float),
                                  np.asarray(inner.x0, float)[3:]])

    def derivative(self, t, x, xc):
        """Zero before tau, the inner controller's from tau on."""
        if t < self.tau:
            return np.zeros(self.n_states)
        return self.inner.derivative(t, x, xc)

    def output(self, t, x, xc):
        """The surface positions."""
        return self.inner.output(t, x, xc)


def _inner_per_case(recoverer, law, pilot, turn):
    from ..validate import choice, instance

    instance(law, "law", RecoveryLaw, "a RecoveryLaw (from design())")
    instance(turn, "turn", GlidingTurn)
    choice(recoverer, "recoverer", DELAY_RECOVERERS)
    if pilot is not None:
        from .pilot import SequencedPilot

        instance(pilot, "pilot", SequencedPilot, "a SequencedPilot or None")
    if recoverer == "law":
        return LawController(law, turn)
    if recoverer == "elevator":
        return LawController(elevator_only(law), turn)
    if recoverer == "pilot":
        from .pilot import PilotController, SequencedPilot

        return PilotController(pilot or SequencedPilot.design(law.aircraft), turn)
    raise InputError(f"recoverer must be one of {', '.join(DELAY_RECOVERERS)}, got {recoverer!r}")


def fly_delayed(law: RecoveryLaw, turn: GlidingTurn, tau: float, d_delta_e: float,
                T: float = 20.0, *, recoverer: str = "law", pilot=None, **kw):
    """Nonlinear response: the controls as flown until tau, then the recovery.

    Parameters
    ----------
    law : RecoveryLaw
    turn : GlidingTurn
        The initial trim.
    tau : float
        Reaction time: the recovery engages at t = tau [s]. 0: it flies from
        t = 0 from trim (the elevator step never happens), as :func:`fly`.
    d_delta_e : float
        Elevator step of the controls as flown on [0, tau) [rad].
    T : float
        Horizon [s].
    recoverer : str
        ``"law"`` (the designed law), ``"elevator"`` (:func:`elevator_only`)
        or ``"pilot"`` (:class:`spiralctl.law.pilot.SequencedPilot`).
    pilot : SequencedPilot, optional
        The pilot (default: designed on ``law.aircraft``).
    **kw
        Passed to :func:`spiralctl.analysis.simulate.simulate`.

    Returns
    -------
    Response
        Eq. (21) and the height lost over the whole flight from t = 0.
    """
    from ..analysis.simulate import simulate
    from ..validate import real

    real(tau, "delay tau", lo=0.0, unit="s")  # one response: one delay
    _check_delay(tau, d_delta_e)
    inner = _inner_per_case(recoverer, law, pilot, turn)
    ctl = DelayedController(inner, tau, held_controls(turn.aircraft, turn.u, d_delta_e, tau))
    return simulate(turn, 0.0, T, controller=ctl, **kw)


def delayed_cells(law: RecoveryLaw, aircraft: Aircraft | None, V, phi, gamma, tau: float,
                  d_delta_e: float, *, recoverer: str = "law", pilot=None, T: float = 20.0,
                  rtol: float = 1e-8, atol: float = 1e-10, h_max: float = 0.5,
                  criterion: str = "eq21", flights=None) -> LawMap:
    """:func:`fly_delayed` from n cells at once on the compiled kernel.

    As :func:`law_cells` (same trims, same verdict: Eq. (21) at some t* in
    [0, T] with alpha below alpha_stall throughout), with the recovery engaged
    at tau: its law vectors carry the time of engagement and a clock state.

    Parameters
    ----------
    law : RecoveryLaw
    aircraft : Aircraft or None
        The aircraft flown; None: ``law.aircraft``.
    V, phi, gamma : float or array_like, shape (n,)
        Cells [m/s, rad, rad].
    tau : float or array_like, shape (n,)
        Reaction time [s] (one per cell, broadcast with the cells).
    d_delta_e : float
        Elevator step flown on [0, tau) [rad].
    recoverer : str
        One of :data:`DELAY_RECOVERERS`.
    pilot : SequencedPilot, optional
    T, rtol, atol, h_max : float
        Horizon [s] and batch integrator settings (as :func:`law_cells`).
    criterion : {"eq21", "sustained"}
        The verdict reported as the class (both are kept, as :func:`law_cells`).
    flights
        As :func:`law_cells`.

    Returns
    -------
    LawMap
    """
    from ..validate import choice, instance

    V, phi, gamma = _checked_flights(law, aircraft, V, phi, gamma, T, rtol, atol, h_max,
                                     criterion)
    choice(recoverer, "recoverer", DELAY_RECOVERERS)
    if pilot is not None:
        from .pilot import SequencedPilot

        instance(pilot, "pilot", SequencedPilot, "a SequencedPilot or None")
    _check_delay(tau, d_delta_e)
    ac = law.aircraft if aircraft is None else aircraft
    if recoverer in ("law", "elevator"):
        flown = law if recoverer == "law" else elevator_only(law)

        def vectors(x0, u0, v, t):
            return law_vectors(flown, x0, u0, v, tau=t), 1
    elif recoverer == "pilot":
        from .pilot import SequencedPilot

        pl = pilot or SequencedPilot.design(law.aircraft)

        def vectors(x0, u0, v, t):
            return pl.vectors(x0, u0, v, tau=t), 0
    else:
        raise InputError(f"recoverer must be one of {', '.join(DELAY_RECOVERERS)}, "
                         f"got {recoverer!r}")

    V, phi, gamma, tau_all = (np.array(a, float).ravel() for a in np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, float)) for a in (V, phi, gamma, tau))))

    def make(x0, u0, v, ok):
        # the surfaces start where they are held, the law's integral and the clock at 0
        t = tau_all[ok]
        C, more = vectors(x0, u0, v, t)
        return C, np.concatenate([held_controls(ac, u0, d_delta_e, t),
                                  np.zeros((more + 1, v.size))])

    return _controller_cells(make, ac, V, phi, gamma, T=T, rtol=rtol, atol=atol, h_max=h_max,
                             criterion=criterion, tau=tau_all, flights=flights)


def delay_map(law: RecoveryLaw, aircraft: Aircraft | None, V, phi, gamma, tau: float,
              d_delta_e: float, *, chunk_size: int = 4096, progress=None, **kw) -> LawMap:
    """:func:`delayed_cells` on the grid V x phi x gamma (cells in the order of
    :func:`law_map`).

    Parameters
    ----------
    law : RecoveryLaw
    aircraft : Aircraft or None
    V, phi, gamma : array_like
        Grids [m/s, rad, rad].
    tau, d_delta_e : float
        Reaction time [s] and the elevator step flown before it [rad].
    chunk_size : int
    progress : callable, optional
    **kw
        Passed to :func:`delayed_cells` (``recoverer``, ``pilot``, ``T``, ...).

    Returns
    -------
    LawMap
    """
    from ..maps.recovery import grid_chunks
    from ..validate import instance

    instance(law, "law", RecoveryLaw, "a RecoveryLaw (from design())")
    _check_delay(tau, d_delta_e)
    return LawMap.concatenate(grid_chunks(
        lambda v, p, g: delayed_cells(law, aircraft, v, p, g, tau, d_delta_e, **kw), V, phi,
        gamma, chunk_size, progress))


def stalled_before_recovery(m: LawMap) -> np.ndarray:
    """Cells of a :func:`delay_map` lost to the stall before the recovery engaged (bool, (n,))."""
    return np.array(["before the recovery engaged" in r for r in m.cells.reason], bool)


def minimum_altitude(maps: dict, banks_deg) -> list:
    """The "minimum altitude for recovery" table an instructor reads.

    For each bank limit in `banks_deg` and each delay, the largest height lost
    (from t = 0 to t*, Eq. 21) over every recovered cell with |phi0| up to that
    bank and any glide angle of the map: the height above the ground needed to
    recover from any of those spiral dives with that reaction time. Cells the
    recovery does not save are counted beside it (a height cannot be given
    for them).

    Parameters
    ----------
    maps : dict
        Delay tau [s] -> :class:`LawMap` (:func:`delay_map`, one speed, the
        same grid for every tau).
    banks_deg : sequence of float
        Bank limits [deg].

    Returns
    -------
    list of dict
        One per bank limit: ``bank_max_deg``, and for each tau
        ``height_m[tau]`` (nan if no cell recovered), ``lost[tau]`` (cells not
        recovered), ``stalled[tau]`` (of them, stalled before the recovery),
        ``cells`` (trimmable cells under the limit).
    """
    rows = []
    for b in banks_deg:
        row = {"bank_max_deg": float(b), "height_m": {}, "lost": {}, "stalled": {}, "cells": 0}
        for tau, m in maps.items():
            c = m.cells
            under = np.abs(np.degrees(c.phi)) <= b + 1e-9
            trimmed = under & (c.classification != "trim_infeasible")
            rec = under & (c.classification == "recovered")
            row["cells"] = int(trimmed.sum())
            row["height_m"][tau] = float(np.max(c.height_lost[rec])) if rec.any() else math.nan
            row["lost"][tau] = int(np.sum(trimmed & ~rec))
            row["stalled"][tau] = int(np.sum(under & stalled_before_recovery(m)))
        rows.append(row)
    return rows
