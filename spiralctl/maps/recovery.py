"""Recovery by elevator only: the criterion of Eq. (21) of [1]_ and the maps of Figs. 6-7.

From an equilibrium gliding turn (gamma0 <= 0) the elevator steps by
``d`` at t = 0, aileron and rudder held at trim (the model reference, section Responses). After
Sec. IV of [1]_ a step is *admissible* when it is smaller in magnitude than
the step that stalls,

.. math:: |\\Delta\\delta_e| < |\\Delta\\delta_e(\\alpha_{stall})| \\quad \\forall t \\in [0, T],

and the turn is *recovered* if an admissible step gives some t* in [0, T] with

.. math:: \\operatorname{sign}\\dot\\gamma(t^*) = \\operatorname{sign}\\gamma(t^*) = +1.
   \\qquad (21)

The search, written once for each engine: the per-case reference
(:func:`recovery`, each response by :func:`spiralctl.analysis.simulate.simulate`),
its executable specification, and the map's compiled kernel
(:func:`classify_cells`, by :func:`spiralctl.maps.kernel.classify_chunk`):

1. Only nose-up pulls (d < 0) are searched, down to the elevator's travel:
   ``d_T = delta_e_min - delta_e0``.
2. The stall-limit step ``d_s``: if the travel step ``d_T`` keeps
   alpha < alpha_stall over [0, T], ``d_s = d_T``. Otherwise bisect between
   0 and ``d_T`` on "alpha reaches alpha_stall within [0, T]" until the
   bracket is at most ``step_tol`` (0.05 deg) wide; ``d_s`` is the admissible
   end of the bracket. (Bisection assumes that a larger pull reaches a larger
   alpha, which the short-period response makes so.)
3. The admissible steps tested: the stall-limit step ``d_s`` itself and
   the grid ``d_s k / m``, k = 1..m - 1, m = ceil(|d_s| / step_spacing)
   (1 deg by default). The other runs of the bisection only find ``d_s``:
   the verdict is the same whichever search finds the limit (the map's
   kernel starts its search from a neighbouring cell's limit).
4. Classes, exactly one per cell (:data:`CLASSES`):

   ``recovered``
       some admissible step meets Eq. (21); the reported step is the largest
       such pull, with its t*, the lowest gamma and the height lost up to t*.
   ``stall_limited``
       no admissible step recovers, the stall is reachable within the travel,
       and some larger pull would recover but every such pull stalls first:
       one of the steps ``d_s + (d_T - d_s) k / m``, k = 1..m, m =
       ceil(|d_T - d_s| / step_spacing), meets Eq. (21) in the model continued
       past alpha_stall (linear aerodynamics extrapolated: a what-if, not a
       flight prediction). The reported step is the smallest such pull; t*,
       gamma_min and height lost are NaN (the what-if is not a recovery).
   ``not_recovered``
       no admissible step recovers, and no pull up to the travel would
       recover even ignoring the stall.
   ``trim_infeasible``
       no gliding turn below the stall, or one that needs a control beyond
       its travel (:func:`spiralctl.model.trim.trim` refuses it).
   ``numerical_fault``
       the answer depends on a trajectory the integrator could not follow
       (a step-size collapse or a non-finite state), or the trim did not
       converge without the stall explaining it. A failed probe of the stall
       search is taken as inadmissible and never decides a cell by itself:
       the cell is a fault only if no tested step recovers. Not guessed; the
       reason is kept in the result. (The attitude is integrated as a
       quaternion, so a pull that loops the aircraft is an ordinary
       trajectory, not a fault.)

Both verdicts of :mod:`spiralctl.analysis.criteria` come from the one search: each
tested step is judged by Eq. (21) and by the ``sustained`` criterion, and
each criterion has its own class (``class_eq21``, ``class_sustained``);
``criterion`` chooses the one reported as ``classification``, with its step,
t*, height lost (to t* and over the whole run), peak alpha and load factor.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. IV, Eq. (21), Figs. 6-7 (full reference: the model reference, section The
   paper).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from ..aircraft.aircraft_file import Aircraft
from ..analysis import criteria
from ..analysis import simulate as _sim
from ..codes import (CLASSES, NON_RECOVERY, NOT_RECOVERED,
                     NUMERICAL_FAULT, OUT_CLASS_EQ21, OUT_STALL_STEP, OVERSPEED, OVERSTRESS,
                     RECOVERED, STALL_LIMITED, TRIM_INFEASIBLE, VERDICT_FIELDS,
                     verdict_column)
from ..errors import InputError, StallError, TrimError
from ..model.trim import (GlidingTurn, TRIM_TOL, check_condition, initial_guess, solve_trim,
                          stall_bank, trim, unphysical)
from ..validate import cells

__all__ = [
    "CLASSES",
    "NON_RECOVERY",
    "Recovery",
    "CellTable",
    "recovery",
    "recovery_at",
    "classify_cells",
    "trim_cells",
    "recovery_map",
    "grid_chunks",
    "grid",
    "STEP_TOL",
    "STEP_SPACING",
    "T_DEFAULT",
]

#: The cell classes, in the order used for codes and plots.
# (CLASSES, and NON_RECOVERY, the classes of the non-recovery domain whose edge is
# the boundary of Figs. 6-7: defined in spiralctl.codes)

#: Bisection tolerance on the stall-limit step [rad] (0.05 deg).
STEP_TOL = math.radians(0.05)
#: Spacing of the admissible (and beyond-stall) steps tested [rad] (1 deg).
STEP_SPACING = math.radians(1.0)
#: Default horizon [s].
T_DEFAULT = 20.0
#: Stall angle used for the beyond-stall what-if [rad]: in effect no stall.
_NO_STALL = math.radians(89.0)


@dataclass(frozen=True)
class Recovery:
    """The recovery verdict of one cell (SI, radians).

    Attributes
    ----------
    V, phi, gamma : float
        Speed [m/s], bank [rad], flight-path angle [rad] of the trim.
    classification : str
        One of :data:`CLASSES`, by the criterion ``criterion``.
    step : float
        ``recovered``: the largest admissible pull that recovers [rad];
        ``stall_limited``: the smallest pull beyond the stall limit that
        would recover [rad]; otherwise NaN.
    stall_step : float
        Stall-limit step d_s (or the travel step if the stall is out of
        reach) [rad]; NaN if not found.
    t_recovery : float
        t* of Eq. (21) for ``step`` [s] (``recovered`` only, else NaN).
    gamma_min : float
        Lowest gamma up to t* [rad] (``recovered`` only, else NaN).
    height_lost : float
        Height lost up to t* [m] (``recovered`` only, else NaN).
    reason : str
        Why (for ``trim_infeasible``, ``numerical_fault``, edge cases); "".
    height_lost_total : float
        Height lost over the whole run [0, T] of ``step`` [m] (``recovered``
        only, else NaN).
    alpha_max, load_factor_max : float
        Peak alpha [rad] and load factor [-] of the run of ``step``
        (``recovered`` only, else NaN).
    V_max : float
        Peak speed of the run of ``step`` [m/s] (the speed itself at
        constant speed; ``recovered`` only, else NaN).
    class_eq21, class_sustained : str
        The class by each criterion (:mod:`spiralctl.analysis.criteria`).
    criterion : str
        The criterion of ``classification`` and of the step's numbers.
    """

    V: float
    phi: float
    gamma: float
    classification: str
    step: float = math.nan
    stall_step: float = math.nan
    t_recovery: float = math.nan
    gamma_min: float = math.nan
    height_lost: float = math.nan
    reason: str = ""
    height_lost_total: float = math.nan
    alpha_max: float = math.nan
    load_factor_max: float = math.nan
    V_max: float = math.nan
    class_eq21: str = ""
    class_sustained: str = ""
    criterion: str = "eq21"


RECOVERY_FIELDS = tuple(f.name for f in dataclasses.fields(Recovery) if f.name != "criterion")
_OPTIONAL = ("height_lost_total", "alpha_max", "load_factor_max", "V_max", "class_eq21",
             "class_sustained")


@dataclass(frozen=True)
class CellTable:
    """Verdicts of n cells as arrays (the batch engine's result).

    Attributes are the fields of :class:`Recovery` as arrays of shape (n,)
    (``classification``, ``class_eq21``, ``class_sustained`` and ``reason``
    of dtype object).
    """

    V: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    classification: np.ndarray
    step: np.ndarray
    stall_step: np.ndarray
    t_recovery: np.ndarray
    gamma_min: np.ndarray
    height_lost: np.ndarray
    reason: np.ndarray
    T: float = 20.0
    alpha_stall: float = field(default=math.nan)
    height_lost_total: np.ndarray | None = None
    alpha_max: np.ndarray | None = None
    load_factor_max: np.ndarray | None = None
    V_max: np.ndarray | None = None
    class_eq21: np.ndarray | None = None
    class_sustained: np.ndarray | None = None
    criterion: str = "eq21"

    def __post_init__(self):
        n = self.V.size
        for k in _OPTIONAL:
            if getattr(self, k) is None:
                fill = (np.full(n, "", dtype=object) if k.startswith("class")
                        else np.full(n, np.nan))
                object.__setattr__(self, k, fill)

    def __len__(self) -> int:
        return int(self.V.size)

    def record(self, i: int) -> Recovery:
        """Cell `i` as a :class:`Recovery`."""
        return Recovery(criterion=self.criterion, **{
            k: (getattr(self, k)[i].item() if hasattr(getattr(self, k)[i], "item")
                else getattr(self, k)[i]) for k in RECOVERY_FIELDS})

    def records(self) -> list[Recovery]:
        """All cells as :class:`Recovery` objects."""
        return [self.record(i) for i in range(len(self))]

    def counts(self, criterion: str | None = None) -> dict:
        """Number of cells in each class (by `criterion`, default the table's)."""
        cl = self.classes(criterion)
        return {c: int(np.sum(cl == c)) for c in CLASSES}

    def classes(self, criterion: str | None = None) -> np.ndarray:
        """The classes by `criterion` (``eq21`` or ``sustained``; default the table's)."""
        if criterion is None or criterion == self.criterion:
            return self.classification
        if criterion not in criteria.CRITERIA:
            raise InputError(f"criterion must be one of {', '.join(criteria.CRITERIA)}, "
                             f"got {criterion!r}")
        return getattr(self, "class_" + criterion)

    def codes(self, criterion: str | None = None) -> np.ndarray:
        """Classes as integer codes (index into :data:`CLASSES`)."""
        return np.array([CLASSES.index(c) for c in self.classes(criterion)], int)

    @staticmethod
    def concatenate(tables: Iterable["CellTable"]) -> "CellTable":
        """Join tables (e.g. chunks computed separately), in order."""
        tables = list(tables)
        kw = {k: np.concatenate([getattr(t, k) for t in tables]) for k in RECOVERY_FIELDS}
        return CellTable(**kw, T=tables[0].T, alpha_stall=tables[0].alpha_stall,
                         criterion=tables[0].criterion)

    def columns(self, degrees: bool = True) -> dict:
        """Named columns for a CSV: V, phi0, gamma0, class, step, t*, height lost, ..."""
        k = 180 / math.pi if degrees else 1.0
        s = "_deg" if degrees else ""
        return {"V_m_s": self.V, "phi0" + s: self.phi * k, "gamma0" + s: self.gamma * k,
                "class": self.classification, "step" + s: self.step * k,
                "t_star_s": self.t_recovery, "height_lost_m": self.height_lost,
                "height_lost_total_m": self.height_lost_total,
                "gamma_min" + s: self.gamma_min * k, "alpha_max" + s: self.alpha_max * k,
                "load_factor_max": self.load_factor_max, "V_max_m_s": self.V_max,
                "stall_step" + s: self.stall_step * k,
                "class_eq21": self.class_eq21, "class_sustained": self.class_sustained,
                "reason": self.reason}


# -- the per-case reference (scipy solve_ivp through simulate) ------------------

def _with_stall(aircraft: Aircraft, alpha_stall):
    from ..validate import instance, real

    instance(aircraft, "aircraft", Aircraft)
    if alpha_stall is not None:
        real(alpha_stall, "alpha_stall", unit="rad")
    if alpha_stall is None or alpha_stall == aircraft.alpha_stall:
        return aircraft
    if not (math.isfinite(alpha_stall) and 0 < alpha_stall < math.pi / 2):
        raise InputError(f"alpha_stall must be in (0, 90) deg, got {math.degrees(alpha_stall):g} deg")
    return dataclasses.replace(aircraft, alpha_stall=float(alpha_stall))


def _check_search(T, step_tol, step_spacing, rtol=1e-6, atol=1e-8):
    from ..validate import positive, tolerance

    tolerance(rtol, "rtol")
    tolerance(atol, "atol")
    positive(T, "horizon T", unit="s")
    positive(step_tol, "step_tol", unit="rad")
    positive(step_spacing, "step_spacing", unit="rad")
    if not (math.isfinite(rtol) and rtol >= 0):
        raise InputError(f"rtol must be a finite number >= 0, got {rtol}")
    if not (math.isfinite(atol) and atol > 0):
        raise InputError(f"atol must be a finite number > 0 (the error scale of a state "
                         f"that is 0), got {atol}")
    from ..validate import check_horizon

    check_horizon(T)  # finite, > 0 and within the limit 'horizon'
    if not (math.isfinite(step_tol) and step_tol > 0):
        raise InputError(f"step_tol must be > 0 rad, got {step_tol}")
    if not (math.isfinite(step_spacing) and step_spacing > 0):
        raise InputError(f"step_spacing must be > 0 rad, got {step_spacing}")


def _travel_step(aircraft, delta_e0):
    # The full nose-up pull, shrunk by a hair so that rounding cannot put it
    # beyond the travel (simulate() refuses such a step).
    return (aircraft.delta_e_min - delta_e0) * (1 - 1e-12)


def _n_between(span, spacing):
    return max(1, int(math.ceil(abs(span) / spacing - 1e-9)))


def recovery_at(aircraft: Aircraft, V: float, phi: float, gamma: float, **kw) -> Recovery:
    """Trim and apply :func:`recovery`; trim failures become their class.

    Parameters
    ----------
    aircraft : Aircraft
    V : float
        Speed [m/s].
    phi : float
        Bank angle [rad].
    gamma : float
        Flight-path angle [rad].
    **kw
        Passed to :func:`recovery` (T, alpha_stall, step_tol, ...).
    """
    ac = _with_stall(aircraft, kw.pop("alpha_stall", None))
    check_condition(V, phi, gamma)
    if np.ndim(V) or np.ndim(phi) or np.ndim(gamma):
        raise InputError("recovery_at takes one condition (numbers V, phi, gamma); "
                         "classify_cells takes arrays")
    try:
        turn = trim(ac, V, phi, gamma)
    except TrimError as e:
        cls = TRIM_INFEASIBLE if _trim_infeasible(e) else NUMERICAL_FAULT
        return Recovery(V=float(V), phi=float(phi), gamma=float(gamma),
                        classification=CLASSES[cls], reason=str(e))
    return recovery(turn, **kw)


def _trim_infeasible(e: TrimError) -> bool:
    # trim() raises StallError below the stall, TrimError naming a control
    # "beyond its travel" or a pitch "beyond +-90 deg" for a turn that exists
    # but is not flyable, and TrimError with the "best residual" when Newton
    # (and continuation) did not converge: that is a numerical fault.
    return isinstance(e, StallError) or "best residual" not in str(e)


def _check_criterion(criterion):
    if not isinstance(criterion, str) or criterion not in criteria.CRITERIA:
        raise InputError(f"criterion must be one of {', '.join(criteria.CRITERIA)}, "
                         f"got {criterion!r}")


def _check_model(model):
    """The flight model of a search: the names of :mod:`spiralctl.model.flight`, as written."""
    if not isinstance(model, str) or model not in ("constant-speed", "speed-free"):
        raise InputError(f"model must be constant-speed or speed-free, got {model!r}")


def recovery(turn: GlidingTurn, *, T: float = T_DEFAULT, alpha_stall: float | None = None,
             step_tol: float = STEP_TOL, step_spacing: float = STEP_SPACING,
             rtol: float = _sim.RTOL, atol: float = _sim.ATOL,
             criterion: str = "eq21", model: str = "constant-speed") -> Recovery:
    """Recovery by elevator only from one gliding turn, Eq. (21) of [1]_ (per-case reference).

    Each response is :func:`spiralctl.analysis.simulate.simulate` (scipy ``solve_ivp``,
    DOP853). The search and the classes are those of the module docstring;
    both verdicts (:mod:`spiralctl.analysis.criteria`) are found in the one search.
    With the speed free, a step that meets Eq. (21) only by exceeding the
    aircraft's V_NE or its limit load factor before t* (the output samples up
    to t*, and t* itself) is refused, as in the map's kernel: a cell that no
    step recovers but one was refused so is ``overspeed`` (or ``overstress``).

    Parameters
    ----------
    turn : GlidingTurn
        The trim.
    T : float
        Horizon [s].
    alpha_stall : float, optional
        Stall angle of attack [rad]; default the aircraft's.
    step_tol : float
        Bisection tolerance on the stall-limit step [rad].
    step_spacing : float
        Largest spacing of the steps tested [rad].
    rtol, atol : float
        Integrator tolerances.
    criterion : {"eq21", "sustained"}
        The criterion of ``classification`` and of the reported step.
    model : {"constant-speed", "speed-free"}
        The flight model of every response (speed free: from the same trim,
        the thrust law of the aircraft's ``[propulsion]``).

    Returns
    -------
    Recovery

    Examples
    --------
    >>> import math
    >>> from spiralctl.aircraft.aircraft_file import default_aircraft
    >>> from spiralctl.model.trim import trim
    >>> t = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-0.5))
    >>> r = recovery(t)
    >>> r.classification, r.class_sustained
    ('recovered', 'not_recovered')
    """
    from ..validate import instance

    instance(turn, "turn", GlidingTurn)
    _check_search(T, step_tol, step_spacing, rtol, atol)
    _check_criterion(criterion)
    _check_model(model)
    ac = _with_stall(turn.aircraft, alpha_stall)
    if ac is not turn.aircraft:
        turn = dataclasses.replace(turn, aircraft=ac)
    base = dict(V=turn.V, phi=turn.phi, gamma=turn.gamma, criterion=criterion)
    if turn.alpha >= ac.alpha_stall:
        return Recovery(**base, classification=CLASSES[TRIM_INFEASIBLE], class_eq21=CLASSES[TRIM_INFEASIBLE],
                        class_sustained=CLASSES[TRIM_INFEASIBLE],
                        reason="trim angle of attack at or above alpha_stall")
    dT = _travel_step(ac, turn.delta_e)
    if not dT < 0:
        return Recovery(**base, classification=CLASSES[NOT_RECOVERED], class_eq21=CLASSES[NOT_RECOVERED],
                        class_sustained=CLASSES[NOT_RECOVERED], stall_step=0.0,
                        reason="trim elevator at its nose-up travel limit")
    s = _Search(turn, T, rtol, atol, model)
    r = s.run(dT)
    if r.status == "failed":
        s.faults.append(f"travel step {math.degrees(dT):.2f} deg: {r.message}")
    stall_reachable = r.status != "completed"
    if not stall_reachable:
        s.consider(dT, r)
        ds = dT
    else:
        ds = s.stall_limit(dT, step_tol)
    base["stall_step"] = ds
    if ds < 0:
        s.admissible(ds, step_spacing)
    cls = s.classes(stall_reachable)
    limit_step = {}
    what = [c for c in s.best if c not in cls]
    if what:
        limit_step = s.beyond_stall(what, ds, dT, step_spacing)
        for c in what:
            cls[c] = STALL_LIMITED if c in limit_step else (
                NUMERICAL_FAULT if s.wfault else NOT_RECOVERED)
        if s.wfault:
            s.faults.append(s.wfault)
    return s.result(base, cls, limit_step, criterion)


class _Search:
    """The runs and findings of one cell's search in :func:`recovery`: each
    response by :func:`spiralctl.analysis.simulate.simulate`, the largest pull
    meeting each criterion, the limits that refused a step, the faults."""

    def __init__(self, turn, T, rtol, atol, model):
        self.turn, self.T, self.rtol, self.atol = turn, T, rtol, atol
        self.free = model == "speed-free"
        self.model = model if self.free else None
        self.best = {c: None for c in criteria.CRITERIA}  # (step, response) of the largest pull
        self.over = set()  # the limits that refused a step (speed free)
        self.faults = []
        self.wfault = ""  # a fault of the beyond-stall what-if

    def run(self, d, tr=None):
        return _sim.simulate(self.turn if tr is None else tr, d, self.T, rtol=self.rtol,
                             atol=self.atol, model=self.model)

    def refused(self, r):
        """OVERSPEED or OVERSTRESS if `r` meets Eq. (21) only beyond V_NE or the limit
        load factor before t* (speed free), else None."""
        if not (self.free and r.recovered):
            return None
        ac = self.turn.aircraft
        ts, upto = r.t_recovery, r.t <= r.t_recovery
        for k, y, lim in ((OVERSPEED, r.V, ac.V_NE), (OVERSTRESS, r.load_factor, ac.n_limit)):
            if max(float(np.max(y[upto], initial=-np.inf)), float(np.interp(ts, r.t, y))) > lim:
                return k
        return None

    @staticmethod
    def verdict(r, c, k):
        """Criterion c's verdict of `r`, whose refusal (:meth:`refused`) is `k`."""
        if k is not None:
            return False
        return r.recovered if c == "eq21" else r.sustained

    def consider(self, d, r):
        k = self.refused(r)
        if k is not None:
            self.over.add(k)
        for c in self.best:
            if self.verdict(r, c, k) and (self.best[c] is None or d < self.best[c][0]):
                self.best[c] = (d, r)

    def stall_limit(self, dT, step_tol):
        """The stall-limit step by bisection of [0, dT]. Its runs find the limit;
        only the last safe one, that of the stall-limit step, is judged (with
        the grid below it), so that the verdict does not depend on which
        search found the limit."""
        lo, hi, r_lo = 0.0, dT, None
        while lo - hi > step_tol:
            mid = 0.5 * (lo + hi)
            r = self.run(mid)
            if r.status == "completed":
                lo, r_lo = mid, r
            else:  # stalled; or failed, taken as inadmissible (never decides alone)
                hi = mid
                if r.status == "failed":
                    self.faults.append(f"stall search at step {math.degrees(mid):.2f} deg: "
                                       f"{r.message}")
        if r_lo is not None:
            self.consider(lo, r_lo)
        return lo

    def admissible(self, ds, step_spacing):
        """The admissible grid ds k / m below the stall-limit step, judged."""
        m = _n_between(ds, step_spacing)
        for k in range(1, m):
            d = ds * k / m
            if all(b is not None and d >= b[0] for b in self.best.values()):
                continue  # a larger pull already recovers by both criteria
            r = self.run(d)
            self.consider(d, r)
            if r.status == "failed" and r.t_recovery is None:
                self.faults.append(f"step {math.degrees(d):.2f} deg: {r.message}")

    def classes(self, stall_reachable):
        """The classes decided without the beyond-stall what-if."""
        cls = {}
        for c in self.best:
            if self.best[c] is not None:
                cls[c] = RECOVERED
            elif self.over:
                cls[c] = min(self.over)  # overspeed before overstress
            elif self.faults:
                cls[c] = NUMERICAL_FAULT
            elif not stall_reachable:
                cls[c] = NOT_RECOVERED
        return cls

    def beyond_stall(self, what, ds, dT, step_spacing):
        """Would a larger pull recover, were it not for the stall? The smallest
        such pull of each criterion of `what` (absent: none)."""
        ac = self.turn.aircraft
        what_if = dataclasses.replace(self.turn, aircraft=dataclasses.replace(
            ac, alpha_stall=_NO_STALL))
        m = _n_between(dT - ds, step_spacing)
        limit_step = {}
        for k in range(1, m + 1):
            d = ds + (dT - ds) * k / m
            r = self.run(d, what_if)
            k_r = self.refused(r)
            for c in what:
                if c not in limit_step and self.verdict(r, c, k_r):
                    limit_step[c] = d
            if r.status == "failed" and r.t_recovery is None:
                self.wfault = self.wfault or (f"beyond-stall step {math.degrees(d):.2f} deg: "
                                              f"{r.message}")
            if all(c in limit_step for c in what):
                break
        return limit_step

    def result(self, base, cls, limit_step, c):
        """The cell's :class:`Recovery` by criterion `c`."""
        out = dict(base, classification=CLASSES[cls[c]], class_eq21=CLASSES[cls["eq21"]],
                   class_sustained=CLASSES[cls["sustained"]])
        if cls[c] in (NUMERICAL_FAULT,):
            out["reason"] = self.faults[0]
        if cls[c] == RECOVERED:
            d, r = self.best[c]
            tr = r.t_recovery
            out.update(step=d, t_recovery=tr, height_lost=r.height_lost,
                       gamma_min=float(np.min(np.append(r.gamma[r.t <= tr],
                                                        np.interp(tr, r.t, r.gamma)))),
                       height_lost_total=r.height_lost_total, alpha_max=float(r.alpha.max()),
                       load_factor_max=float(r.load_factor.max()),
                       V_max=float(np.max(r.V)) if self.free else float(self.turn.V))
        elif cls[c] == STALL_LIMITED:
            out["step"] = limit_step[c]
        return Recovery(**out)


# -- the batch engine ------------------------------------------------------------

def check_engine(engine):
    """The engine of a batch of trims (see :func:`trim_cells`)."""
    if not isinstance(engine, str) or engine not in ("auto", "kernel", "numpy"):
        raise InputError(f"engine must be auto, kernel or numpy, got {engine!r}")


def _solve_trims(ac, V, phi, gamma, P, engine):
    """:func:`spiralctl.model.trim.solve_trim` of n cells (z, residual): by the compiled
    kernel (:func:`spiralctl.maps.kernel.solve_trims`, the same method, on every core
    without holding the interpreter) for ``engine="kernel"``, or ``"auto"`` where
    it runs; else by numpy."""
    from . import kernel

    if engine == "kernel" or (engine == "auto" and kernel.available()):
        return kernel.solve_trims(initial_guess(ac, V, phi, gamma), phi, gamma, V, P,
                                  tol=TRIM_TOL)
    z, res, _its = solve_trim(ac, V, phi, gamma, P=P)
    return z, res


def trim_cells(aircraft: Aircraft, V, phi, gamma, *, params=None, P=None, engine="auto"):
    """Trim n cells together and classify the ones that cannot be flown.

    The trims of the maps (:func:`classify_cells`, and the law's map in
    :mod:`spiralctl.law.law`): :func:`spiralctl.model.trim.solve_trim` for all cells (or
    its method compiled, :func:`spiralctl.maps.kernel.solve_trims`; see `engine`), a
    per-cell :func:`spiralctl.model.trim.trim` (its continuation in bank) where that
    did not converge, and the checks of the model reference, section Trim
    (alpha below the stall, controls within their travel, |theta| < 90 deg).

    Parameters
    ----------
    aircraft : Aircraft
        Gives the limits (and the data unless `params`).
    V, phi, gamma : ndarray, shape (n,)
        Speed [m/s], bank [rad], flight-path angle [rad].
    params : ndarray, shape (P, n), optional
        Per-cell parameter vectors; a trim that does not converge directly
        is then a ``numerical_fault`` (no continuation fallback).
    P : ndarray, optional
        The parameter vector(s) used (default `params`, else the aircraft's).
    engine : {"auto", "kernel", "numpy"}
        Who solves the trims: the compiled kernel (``auto``: where numba is
        installed) or numpy. Both run the same method; their solutions agree
        to round-off (within 3e-12 where they converge to the same root), but
        where Newton wanders far from its starting point before it converges
        (a cell at the edge of the envelope, banked beyond 80 deg or at a very
        low speed: 2 of 130,000 cells in a test over the default aircraft's
        envelope) round-off can send the two to different roots, and the cell's
        reason for being infeasible may then differ.

    Returns
    -------
    z : ndarray, shape (7, n)
        alpha, beta, theta, psi_dot, delta_e, delta_a, delta_r [rad, rad/s].
    cls : ndarray of int, shape (n,)
        -1 for a flyable trim, else the index in :data:`CLASSES`
        (``trim_infeasible`` or ``numerical_fault``).
    reason : ndarray of object, shape (n,)
        Why a cell is not flyable ("" otherwise).

    Warns
    -----
    AircraftWarning
        Once per call, with their number, when flyable trims lie outside the
        alpha range of the aircraft's data (``[limits] alpha_data_min``,
        ``alpha_data_max``): their derivatives are extrapolated.
    """
    from ..model.trim import trim_quiet

    check_engine(engine)
    _with_stall(aircraft, None)  # an Aircraft
    V, phi, gamma = cells(V, phi, gamma)
    ac = aircraft
    a_s = ac.alpha_stall
    n = V.size
    if P is None:
        P = ac.param_vector() if params is None else np.asarray(params, float)
    Pfull = P
    cls = np.full(n, -1)
    reason = np.full(n, "", dtype=object)

    # ---- trims ----
    z = np.full((7, n), np.nan)
    if n:
        z, res = _solve_trims(ac, V, phi, gamma, Pfull, engine)
    else:
        res = np.zeros(0)
    conv = res < TRIM_TOL
    # Climbs (no thrust) and spurious roots (n <= 0, turning against the bank).
    sp = unphysical(z, V, phi, gamma, Pfull) if n else np.zeros(0, dtype=object)
    spur = conv & (sp != "")
    reason[spur] = sp[spur]
    with np.errstate(invalid="ignore"):
        bad_trim = conv & ~spur & ~(z[0] < a_s)
        reason[bad_trim] = "trim angle of attack at or above alpha_stall"
        bad_trim |= spur
        for j, lo, hi, nm in ((2, -math.pi / 2, math.pi / 2, "pitch attitude"),
                              (4, ac.delta_e_min, ac.delta_e_max, "elevator"),
                              (5, -ac.delta_a_max, ac.delta_a_max, "aileron"),
                              (6, -ac.delta_r_max, ac.delta_r_max, "rudder")):
            b = conv & ~bad_trim & ~((z[j] >= lo) & (z[j] <= hi)) if j != 2 else \
                conv & ~bad_trim & ~(np.abs(z[j]) < hi)
            reason[b] = f"trim {nm} beyond its travel" if j != 2 else "pitch beyond +-90 deg"
            bad_trim |= b
    cls[bad_trim] = TRIM_INFEASIBLE
    if params is not None:
        cls[~conv] = NUMERICAL_FAULT
        reason[~conv] = "trim did not converge (per-cell params: no continuation fallback)"
    else:
        # As trim(), for the cells not converged and the spurious roots (not the
        # refused climbs): beyond the stall bank -> infeasible; else retry the one
        # cell with trim()'s continuation in bank.
        phis = {}
        for i in np.flatnonzero(~conv | (spur & ~(gamma > 0))):
            key = (V[i], gamma[i])
            if key not in phis:
                phis[key] = stall_bank(ac, V[i], gamma[i])
            ps = phis[key]
            if ps is not None and abs(phi[i]) >= ps:
                cls[i], reason[i] = TRIM_INFEASIBLE, "no gliding turn below the stall"
                continue
            try:
                t_i = trim_quiet(ac, V[i], phi[i], gamma[i])  # (counted below, not warned each)
            except TrimError as e:
                cls[i] = TRIM_INFEASIBLE if _trim_infeasible(e) else NUMERICAL_FAULT
                reason[i] = str(e)
                continue
            cls[i], reason[i] = -1, ""  # (a spurious root that the continuation replaced)
            z[:, i] = [t_i.alpha, t_i.beta, t_i.theta, t_i.psi_dot, t_i.delta_e, t_i.delta_a,
                       t_i.delta_r]
    _warn_cells_outside_data(ac, z[0], cls < 0)
    return z, cls, reason


def _warn_cells_outside_data(ac: Aircraft, alpha, flyable):
    """One AircraftWarning for the flyable cells trimmed outside the data's alpha range."""
    import warnings

    from ..aircraft.aircraft_file import AircraftWarning
    from ..model.trim import data_range_text, outside_data

    out = flyable & outside_data(ac, alpha)
    if out.any():
        a = np.degrees(alpha[out])
        warnings.warn(f"{ac.path or ac.name}: {int(out.sum())} of {int(flyable.sum())} trimmed "
                      f"cells trim at alpha {a.min():.2f}..{a.max():.2f} deg, outside "
                      f"{data_range_text(ac)}: the derivatives are extrapolated there",
                      AircraftWarning, stacklevel=2)  # (one location: the same text shows once)


def classify_cells(aircraft: Aircraft, V, phi, gamma, *, T: float = T_DEFAULT,
                   alpha_stall: float | None = None, params=None,
                   step_tol: float = STEP_TOL, step_spacing: float = STEP_SPACING,
                   rtol: float = 1e-6, atol: float = 1e-8,
                   criterion: str = "eq21", both: bool | None = None,
                   model: str = "constant-speed", seed: bool = True) -> CellTable:
    """Classify n cells at once by the criteria of :mod:`spiralctl.analysis.criteria` (the map's engine).

    The same search and classes as :func:`recovery` (module docstring), with
    the trims solved together and the search compiled
    (:func:`spiralctl.maps.kernel.classify_chunk`, on the threads of
    :func:`spiralctl.maps.kernel.set_threads`). Both verdicts (Eq. 21 of
    [1]_ and ``sustained``) come from the one search. Deterministic, and each
    cell is independent of the others: a chunk of cells can be computed
    anywhere and the chunks joined with :meth:`CellTable.concatenate`.

    Parameters
    ----------
    aircraft : Aircraft
    V, phi, gamma : float or array_like, shape (n,)
        Speed [m/s], bank [rad], flight-path angle [rad] of each cell
        (broadcast together).
    T : float
        Horizon [s].
    alpha_stall : float, optional
        Stall angle of attack [rad]; default the aircraft's.
    params : ndarray, shape (P, n), optional
        Per-cell parameter vectors (Monte Carlo); the aircraft still gives
        the limits. A trim that does not converge directly is then a
        ``numerical_fault`` (no per-cell continuation fallback).
    step_tol, step_spacing : float
        As in :func:`recovery` [rad].
    rtol, atol : float
        Tolerances of the integrator (Dormand-Prince 5(4)).
    criterion : {"eq21", "sustained"}
        The criterion of ``classification`` and of the reported numbers.
    model : {"constant-speed", "speed-free"}
        The flight model (:mod:`spiralctl.model.flight`). With ``speed-free``
        the thrust follows the aircraft's thrust model (held at each cell's
        trim value by default) and a step that meets Eq. (21) only by
        exceeding ``V_NE`` or the limit load factor ``n_limit`` before t* is
        refused: such cells are ``overspeed`` or ``overstress`` when no other
        step recovers.
    both : bool, optional
        Search for both verdicts (default: only with ``criterion =
        "sustained"``, which needs Eq. (21) anyway). Without it the
        ``class_sustained`` column is empty and the runs below the stall
        limit stop at t* (cheaper).
    seed : bool
        The stall-limit search of a cell starts from the limit of the cell
        before it when that is its neighbour (same speed, bank and aircraft,
        the next flight-path angle), instead of bisecting the whole travel;
        the limit is the same wherever the stall is monotone in the pull (see
        :func:`spiralctl.maps.kernel.classify_chunk`).

    Returns
    -------
    CellTable
    """
    _check_search(T, step_tol, step_spacing, rtol, atol)
    _check_criterion(criterion)
    _check_model(model)
    want_sus = (criterion == "sustained") if both is None else bool(both) or (
        criterion == "sustained")
    ac = _with_stall(aircraft, alpha_stall)
    V, phi, gamma, Pfull = cells_of(ac, V, phi, gamma, params)
    z, cls, reason = trim_cells(ac, V, phi, gamma, params=params, P=Pfull, engine="kernel")
    ok = np.flatnonzero(cls < 0)
    x0, u0 = trim_states(z[:, ok], phi[ok])
    Vok, g0 = V[ok], gamma[ok]
    Pok = Pfull[:, ok] if Pfull.ndim == 2 else Pfull
    return _classify_kernel(V, phi, gamma, cls, reason, ok, x0, u0, Vok, Pok, g0,
                            _travel_step(ac, u0[0]), T=T, a_s=ac.alpha_stall,
                            step_tol=step_tol, step_spacing=step_spacing, rtol=rtol,
                            atol=atol, criterion=criterion, want_sus=want_sus,
                            speed_free=model == "speed-free", aircraft=ac,
                            neighbours=_neighbours(Vok, phi[ok], g0, Pok) if seed else None)


def cells_of(aircraft: Aircraft, V, phi, gamma, params=None):
    """The cells of a batch search: V, phi and gamma broadcast together and
    flattened (shape (n,), checked), and the parameter vector(s) (the
    aircraft's, or `params` of shape (P, n))."""
    V, phi, gamma = cells(V, phi, gamma)
    n = V.size
    check_condition(V, phi, gamma)
    Pfull = aircraft.param_vector() if params is None else np.asarray(params, float)
    if Pfull.ndim == 2 and Pfull.shape != (aircraft.param_vector().size, n):
        raise InputError(f"params must have shape (P, n) = ({aircraft.param_vector().size}, "
                         f"{n}), got {Pfull.shape}")
    return V, phi, gamma, Pfull


def trim_states(z, phi):
    """The trim states (Euler form, shape (7, n)) and controls (3, n) of the
    trims `z` (:func:`trim_cells`'s rows) at the banks `phi`."""
    alpha, beta, theta, psid, de0, da0, dr0 = z
    x0 = np.stack([alpha, beta, -psid * np.sin(theta), psid * np.sin(phi) * np.cos(theta),
                   psid * np.cos(phi) * np.cos(theta), phi, theta])
    return x0, np.stack([de0, da0, dr0])


#: The farthest flight-path angle step between two cells that seed each other [rad].
_SEED_REACH = math.radians(2.0)


def _neighbours(V, phi, gamma, P):
    """The seeding chains of the kernel's stall-limit search: cell i continues
    the chain of cell i - 1 if it is its neighbour (same speed, bank and
    parameters, the flight-path angle at most :data:`_SEED_REACH` away: the
    map's order), and a chain restarts every :data:`spiralctl.maps.kernel.BLOCK`
    cells of a run of neighbours, counted from the run's first cell. The
    chains of a row of the map thus depend on that row only (maps are chunked
    in whole rows, :func:`grid_chunks`)."""
    from .kernel import BLOCK

    nb = np.zeros(V.size, bool)
    if V.size > 1:
        same = (V[1:] == V[:-1]) & (phi[1:] == phi[:-1]) & (
            np.abs(gamma[1:] - gamma[:-1]) <= _SEED_REACH)
        if np.ndim(P) == 2:
            same &= np.all(P[:, 1:] == P[:, :-1], axis=0)
        nb[1:] = same
        # position of each cell in its run of neighbours
        start = np.flatnonzero(~nb)
        run = np.arange(V.size) - start[np.searchsorted(start, np.arange(V.size),
                                                        side="right") - 1]
        nb &= run % BLOCK != 0
    return nb


def _classify_kernel(V, phi, gamma, cls, reason, ok, x0, u0, Vok, Pok, g0, dT, *, T, a_s,
                     step_tol, step_spacing, rtol, atol, criterion, want_sus,
                     speed_free=False, aircraft=None, neighbours=None):
    """The search of :func:`classify_cells` by the compiled kernel (both criteria)."""
    from . import kernel

    n = V.size
    lim = {}
    if speed_free:
        from ..model import flight as models

        # Per-cell speed-free parameters: each cell's own data, the drag and thrust of
        # the aircraft, the thrust that trims each cell where it is held at trim.
        extra = models.batch_params(aircraft, x0, u0, Vok)
        base = np.broadcast_to(np.asarray(Pok, float).reshape(Pok.shape[0], -1),
                               (Pok.shape[0], Vok.size))
        Pok = np.concatenate([base, extra[base.shape[0]:]])
        if aircraft.thrust_model == "trim":
            Pok[-2] = models.trim_thrust(x0, u0, Vok, Pok)
        lim = {"speed_free": True, "v_ne": aircraft.V_NE, "n_limit": aircraft.n_limit}
    res = kernel.classify_chunk(x0, u0, Vok, Pok, g0, T=T, alpha_stall=a_s,
                                alpha_none=_NO_STALL, dT=dT, step_tol=step_tol,
                                step_spacing=step_spacing, rtol=rtol, atol=atol,
                                phi_level=criteria.PHI_LEVEL, sustained=want_sus,
                                neighbours=neighbours, **lim)
    names = np.asarray(CLASSES, dtype=object)
    by = {}
    for j, c in enumerate(criteria.CRITERIA):
        cc = cls.copy()
        cc[ok] = res[:, OUT_CLASS_EQ21 + j].astype(int)
        by["class_" + c] = names[cc]
    if not want_sus:
        by["class_sustained"] = np.full(n, "", dtype=object)
    j = criteria.CRITERIA.index(criterion)
    main = cls.copy()
    main[ok] = res[:, OUT_CLASS_EQ21 + j].astype(int)
    out = {k: np.full(n, np.nan) for k in ("step", "stall_step", "t_recovery", "gamma_min",
                                           "height_lost", "height_lost_total", "alpha_max",
                                           "load_factor_max", "V_max")}
    out["stall_step"][ok] = res[:, OUT_STALL_STEP]
    for i, key in enumerate(VERDICT_FIELDS):
        out[key][ok] = res[:, verdict_column(j, i)]
    lreason = np.full(ok.size, "", dtype=object)
    cls_j = res[:, OUT_CLASS_EQ21 + j]
    lreason[cls_j == NUMERICAL_FAULT] = "a tested step: integrator failed"
    lreason[(res[:, OUT_STALL_STEP] == 0.0) & (cls_j == NOT_RECOVERED)] = (
        "trim elevator at its nose-up travel limit")
    reason = reason.copy()
    reason[ok] = lreason
    return CellTable(V=V, phi=phi, gamma=gamma, classification=names[main], reason=reason,
                     T=float(T), alpha_stall=float(a_s), criterion=criterion, **by, **out)


def grid(start: float, stop: float, step: float) -> np.ndarray:
    """start, start + step, ... up to stop (included when it lies on the grid).

    Raises
    ------
    InputError
        step <= 0 or not finite, stop < start, or a non-finite bound.
    """
    from ..validate import real

    for nm, v in (("start", start), ("stop", stop), ("step", step)):
        v = real(v, f"range {nm}")
        if not math.isfinite(v):
            raise InputError(f"range {nm} must be a finite number, got {v}")
    if not step > 0:
        raise InputError(f"range step must be > 0, got {step:g}")
    if stop < start:
        raise InputError(f"range {start:g}:{stop:g}:{step:g} is reversed (stop < start)")
    from ..validate import range_count

    k = range_count(start, stop, step) - 1  # checked against the limit before allocating
    return start + step * np.arange(k + 1)


def recovery_map(aircraft: Aircraft, V, phi, gamma, *, chunk_size: int = 4096,
                 progress: Callable[[int], None] | None = None,
                 scheduler: str | None = None, connect_timeout: float = 10.0,
                 **kw) -> CellTable:
    """The classified grid V x phi x gamma (paper Figs. 6-7), in chunks.

    Parameters
    ----------
    aircraft : Aircraft
    V : float or array_like
        Speeds [m/s].
    phi, gamma : array_like
        Bank and flight-path angle grids [rad].
    chunk_size : int
        Cells per call of :func:`classify_cells` (each chunk is independent).
    progress : callable, optional
        Called with the number of cells finished after each chunk.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://HOST:PORT``, as for
        :func:`spiralctl.sweep.executors.run_sweep`): the chunks run on its workers, each
        a call of :func:`classify_cells`; the table is the same as in-process.
    connect_timeout : float
        Seconds to wait for the scheduler [s].
    **kw
        Passed to :func:`classify_cells`.

    Returns
    -------
    CellTable
        Cells ordered by V, then phi, then gamma.
    """
    from ..validate import positive

    _with_stall(aircraft, None)  # an Aircraft
    if scheduler is not None and not isinstance(scheduler, str):
        raise InputError(f"scheduler must be an address such as 'tcp://host:8786' or None, "
                         f"got {type(scheduler).__name__}")
    positive(connect_timeout, "connect_timeout", unit="s")
    if scheduler is None:
        return CellTable.concatenate(grid_chunks(
            lambda v, p, g: classify_cells(aircraft, v, p, g, **kw), V, phi, gamma,
            chunk_size, progress))
    from ..sweep.cluster import close, completed, connect, lost_cluster, lost_error, result, scatter

    client = connect(scheduler, connect_timeout)
    try:
        ac_f = scatter(client, aircraft)
        futs = grid_chunks(lambda v, p, g: client.submit(_map_chunk, ac_f, v, p, g, kw,
                                                         pure=False, retries=2),
                           V, phi, gamma, chunk_size)
        parts = [None] * len(futs)
        index = {f.key: i for i, f in enumerate(futs)}
        try:
            for f in completed(client, futs):
                parts[index[f.key]] = result(client, f)
                if progress is not None:
                    progress(len(parts[index[f.key]]))
        except Exception as e:  # noqa: BLE001 - a lost cluster raises many kinds
            if not lost_cluster(e):
                raise
            raise lost_error(scheduler, "the map", e) from None
    finally:
        close(client)
    return CellTable.concatenate(parts)


def _map_chunk(aircraft, V, phi, gamma, kw):
    """One chunk of :func:`recovery_map` on a Dask worker (one kernel thread: the
    cluster's parallelism is its workers, as many as the machines have cores)."""
    from . import kernel

    kernel.set_threads(1)
    return classify_cells(aircraft, V, phi, gamma, **kw)


def grid_chunks(cell_fn: Callable, V, phi, gamma, chunk_size: int = 4096,
                progress: Callable[[int], None] | None = None) -> list:
    """Apply ``cell_fn(V, phi, gamma)`` to the grid V x phi x gamma, chunk by chunk.

    The cells are ordered by V, then phi, then gamma (the order of every map);
    the results of the chunks are returned in order, for the caller to join.
    A chunk holds whole rows (all the gamma of one V and phi): `chunk_size`
    is rounded down to a multiple of the row, and is one row at least, so
    that what the kernel's search shares between neighbouring cells of a row
    (:func:`spiralctl.maps.kernel.classify_chunk`) does not depend on it.

    Parameters
    ----------
    cell_fn : callable
        Classifies cells given as 1-D arrays [m/s, rad, rad].
    V : float or array_like
        Speeds [m/s].
    phi, gamma : array_like
        Bank and flight-path angle grids [rad].
    chunk_size : int
        Cells per call of `cell_fn`.
    progress : callable, optional
        Called with the number of cells finished after each chunk.
    """
    from ..validate import integer, reals

    chunk_size = integer(chunk_size, "chunk_size", lo=1)
    if progress is not None and not callable(progress):
        raise InputError(f"progress must be a function (called with the cells done) or None, "
                         f"got {type(progress).__name__}")
    Vg, Pg, Gg = (a.ravel() for a in np.meshgrid(np.atleast_1d(reals(V, "V", empty=True)),
                                                 np.atleast_1d(reals(phi, "phi", empty=True)),
                                                 np.atleast_1d(reals(gamma, "gamma",
                                                                     empty=True)),
                                                 indexing="ij"))
    parts = []
    row = max(1, np.atleast_1d(gamma).size)
    step = max(1, int(chunk_size) // row) * row
    for s0 in range(0, max(Vg.size, 1), step):
        sl = slice(s0, min(Vg.size, s0 + step))
        parts.append(cell_fn(Vg[sl], Pg[sl], Gg[sl]))
        if progress is not None:
            progress(sl.stop - sl.start)
    return parts


def boundary_bank(V, phi, gamma, classification, at_V: float):
    """The boundary of the non-recovery domain as the maps draw it (Figs. 6-7):
    for each flight-path angle of the cells at speed `at_V`, the smallest
    |phi0| of a cell whose class is in :data:`NON_RECOVERY`.

    Parameters
    ----------
    V, phi, gamma : ndarray, shape (n,)
        The cells' speed [m/s], bank and flight-path angle [rad].
    classification : ndarray, shape (n,)
        Their classes (names of :data:`CLASSES`).
    at_V : float
        The speed [m/s].

    Returns
    -------
    gamma : ndarray, shape (m,)
        The flight-path angles of the cells at `at_V`, ascending [rad].
    phi_b : ndarray, shape (m,)
        The boundary bank [rad]; NaN where no cell is in the domain.
    """
    sel = np.asarray(V) == at_V
    g = np.unique(np.asarray(gamma)[sel])
    out = np.full(g.size, np.nan)
    bad = sel & np.isin(classification, NON_RECOVERY)
    for j, gj in enumerate(g):
        m = bad & (gamma == gj)
        if m.any():
            out[j] = np.min(np.abs(np.asarray(phi)[m]))
    return g, out


def map_boundary(table: CellTable, V: float):
    """:func:`boundary_bank` of a map's cells at speed `V`: (gamma, phi_b) [rad]."""
    return boundary_bank(table.V, table.phi, table.gamma, table.classification, V)
