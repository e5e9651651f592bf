"""Handling-qualities levels of the lateral-directional modes (MIL-F-8785C).

The named modes of the linear model about the gliding turn
(:func:`spiralctl.analysis.modes.mode_table`, the exact Jacobians of Eqs. (1)-(7) of
[1]_: constant speed, so no phugoid) are judged against the flying-qualities
requirements of MIL-F-8785C [2]_ for a chosen aircraft class and flight-phase
category:

=====================  ==============================  ==========================
quantity               requirement                     bound
=====================  ==============================  ==========================
roll-mode time         3.3.1.2, Table VII              maximum tau_R [s]
constant tau_R
spiral time to         3.3.1.3, Table VIII             minimum T2 [s] (unstable
double T2                                              spiral only)
Dutch-roll zeta,       3.3.1.1, Table VI               minimum zeta_d [-],
zeta*wn, wn                                            zeta_d*wn_d, wn_d [rad/s]
=====================  ==============================  ==========================

Levels (MIL-F-8785C 1.5): Level 1 "clearly adequate for the mission flight
phase", Level 2 adequate with an increase in pilot workload or degradation of
mission effectiveness, Level 3 controllable. A value that meets no Level 3
limit is reported as level 4, "worse than Level 3". A value exactly at a limit
meets it (the tables give minima and maxima).

Classes (MIL-F-8785C 1.3): I small light airplanes (the paper's light
aircraft); II medium weight, low-to-medium manoeuvrability (II-L land-based,
II-C carrier-based: the distinction matters in category C); III large, heavy;
IV high manoeuvrability. Flight-phase categories (1.5): A non-terminal,
rapid manoeuvring or precision tracking; B non-terminal, gradual manoeuvres
(climb, cruise, descent: the default here, as a gliding turn is a descent);
C terminal (take-off, approach, landing).

How the spiral requirement is judged in a bank
    3.3.1.3 is stated for the airplane trimmed wings level (a bank disturbance
    of up to 20 deg from wings-level, zero-yaw-rate flight). In a steady bank
    the spiral of this model couples with the kinematic flight-path mode and
    the two merge into one slow oscillatory pair (``"spiral-path"``,
    :mod:`spiralctl.analysis.modes`). That pair is not the roll-spiral oscillation of
    3.3.1.4 (the roll subsidence stays a separate real mode), so 3.3.1.4 is
    not applied. Off wings level the time to double of the slow lateral mode
    (the real spiral, or the envelope ln 2 / Re(lambda) of the spiral-path
    pair when it grows) is compared with the Table VIII numbers as an
    *extension* of the requirement, flagged ``wings_level=False`` in every
    result: it says how fast the bank of the steady turn diverges, not whether
    the aircraft meets 3.3.1.3. A stable slow mode meets any minimum time to
    double (Level 1).

MIL-STD-1797A [3]_ carries the same three criteria (4.5.1.2 roll mode,
4.5.1.3 spiral stability, 4.6.1.1 Dutch roll) as its recommended values;
only the MIL-F-8785C numbers are implemented here.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Eqs. (1)-(8), Sec. III (full reference: the model reference, section The
   paper).
.. [2] MIL-F-8785C, Military Specification: Flying Qualities of Piloted
   Airplanes, 5 November 1980: 1.3 (classes), 1.5 (categories and levels),
   3.3.1.1 (Table VI), 3.3.1.2 (Table VII), 3.3.1.3 (Table VIII).
.. [3] MIL-STD-1797A, Flying Qualities of Piloted Aircraft, 30 January 1990.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, TrimError

__all__ = [
    "CLASSES",
    "CATEGORIES",
    "LEVEL_NAMES",
    "QUANTITIES",
    "Limit",
    "Judgement",
    "Assessment",
    "HQGrid",
    "normalise_class",
    "roll_mode_limit",
    "spiral_limit",
    "dutch_roll_limits",
    "phi_beta_increment",
    "level_of",
    "assess_modes",
    "assess",
    "assess_grid",
]

#: Aircraft classes of MIL-F-8785C 1.3 ("II" alone is taken as "II-L").
CLASSES = ("I", "II-L", "II-C", "III", "IV")
#: Flight-phase categories of MIL-F-8785C 1.5.
CATEGORIES = ("A", "B", "C")
#: Level number -> name; 4 is "worse than Level 3".
LEVEL_NAMES = {1: "Level 1", 2: "Level 2", 3: "Level 3", 4: "worse than Level 3"}
#: The judged quantities, in report order: key -> (mode, label, unit).
QUANTITIES = {
    "roll_tau": ("roll subsidence", "roll-mode time constant tau_R", "s"),
    "spiral_t2": ("spiral", "spiral time to double T2", "s"),
    "dr_zeta": ("Dutch roll", "Dutch-roll damping zeta_d", "-"),
    "dr_wn": ("Dutch roll", "Dutch-roll frequency wn_d", "rad/s"),
    "dr_zeta_wn": ("Dutch roll", "Dutch-roll zeta_d*wn_d", "rad/s"),
}

_LN2 = math.log(2.0)


@dataclass(frozen=True)
class Limit:
    """The Level 1, 2, 3 limits of one quantity.

    Attributes
    ----------
    quantity : str
        A key of :data:`QUANTITIES`.
    bound : str
        ``"min"`` (the value must be at least the limit) or ``"max"`` (at most).
    values : tuple of float
        Limits of Levels 1, 2, 3 (``None``: no limit at that level).
    unit : str
    source : str
        The requirement, e.g. ``"MIL-F-8785C 3.3.1.3, Table VIII"``.
    """

    quantity: str
    bound: str
    values: tuple
    unit: str
    source: str

    def text(self, level: int) -> str:
        """The limit of `level` (1-3) as text, e.g. ``"T2 >= 20 s"``."""
        v = self.values[level - 1]
        if v is None:
            return "no limit"
        op = ">=" if self.bound == "min" else "<="
        u = "" if self.unit == "-" else f" {self.unit}"
        return f"{op} {v:g}{u}"


def normalise_class(cls: str) -> str:
    """Canonical class name (one of :data:`CLASSES`) from user text.

    Accepts I, II, II-L, II-C, III, IV (any case; "II" is "II-L", the
    land-based airplane) and the digits 1-4.

    Raises
    ------
    InputError
        Any other text.
    """
    if isinstance(cls, bool) or not isinstance(cls, (str, int)):
        raise InputError(f"aircraft class must be one of I, II, II-L, II-C, III, IV, got "
                         f"{type(cls).__name__}")
    t = str(cls).strip().upper().replace("_", "-")
    t = {"1": "I", "2": "II-L", "3": "III", "4": "IV", "II": "II-L"}.get(t, t)
    if t not in CLASSES:
        raise InputError(f"aircraft class must be one of I, II, II-L, II-C, III, IV, got {cls!r}")
    return t


def _category(cat: str) -> str:
    t = str(cat).strip().upper() if isinstance(cat, str) else None
    if t not in CATEGORIES:
        raise InputError(f"flight-phase category must be A, B or C, got {cat!r}")
    return t


def roll_mode_limit(cls: str, cat: str) -> Limit:
    """Maximum roll-mode time constant, MIL-F-8785C 3.3.1.2, Table VII [s].

    Class I and IV in categories A and C, and II-C in C: 1.0 / 1.4 / 10 s;
    otherwise (II and III in A, all classes in B, II-L and III in C):
    1.4 / 3.0 / 10 s.
    """
    cls, cat = normalise_class(cls), _category(cat)
    fast = (cat == "A" and cls in ("I", "IV")) or (cat == "C" and cls in ("I", "II-C", "IV"))
    vals = (1.0, 1.4, 10.0) if fast else (1.4, 3.0, 10.0)
    return Limit("roll_tau", "max", vals, "s", "MIL-F-8785C 3.3.1.2, Table VII")


def spiral_limit(cls: str, cat: str) -> Limit:
    """Minimum spiral time to double amplitude, MIL-F-8785C 3.3.1.3, Table VIII [s].

    Categories A and C: 12 / 8 / 4 s; category B: 20 / 8 / 4 s (all classes).
    """
    normalise_class(cls)
    cat = _category(cat)
    vals = (20.0, 8.0, 4.0) if cat == "B" else (12.0, 8.0, 4.0)
    return Limit("spiral_t2", "min", vals, "s", "MIL-F-8785C 3.3.1.3, Table VIII")


def phi_beta_increment(wn: float, phi_beta: float) -> tuple:
    """Increase of the minimum zeta_d*wn_d for a large roll-sideslip ratio [rad/s].

    MIL-F-8785C 3.3.1.1 (note to Table VI): when wn_d^2 \\|phi/beta\\|_d exceeds
    20 (rad/s)^2 the minimum zeta_d*wn_d is raised by 0.014, 0.009, 0.005
    times (wn_d^2 \\|phi/beta\\|_d - 20) for Levels 1, 2, 3.

    Returns
    -------
    tuple of float
        The increments of Levels 1, 2, 3 (zeros below 20 (rad/s)^2).
    """
    from ..validate import real

    wn = real(wn, "wn", lo=0.0, unit="rad/s")
    phi_beta = real(phi_beta, "phi_beta", lo=0.0, finite=False)  # inf: beta = 0
    x = wn * wn * phi_beta - 20.0
    if not (x > 0):
        return (0.0, 0.0, 0.0)
    return (0.014 * x, 0.009 * x, 0.005 * x)


def dutch_roll_limits(cls: str, cat: str, wn: float | None = None,
                      phi_beta: float | None = None) -> dict:
    """Minimum Dutch-roll damping and frequency, MIL-F-8785C 3.3.1.1, Table VI.

    ============  ================  ======  ===========  ==========
    Level         category, class   zeta_d  zeta_d*wn_d  wn_d
    ============  ================  ======  ===========  ==========
    1             A: I, IV          0.19    0.35         1.0
    1             A: II, III        0.19    0.35         0.4
    1             B: all            0.08    0.15         0.4
    1             C: I, II-C, IV    0.08    0.15         1.0
    1             C: II-L, III      0.08    0.10         0.4
    2             all               0.02    0.05         0.4
    3             all               0       --           0.4
    ============  ================  ======  ===========  ==========

    The governing damping is the larger of zeta_d and (zeta_d*wn_d)/wn_d:
    both are judged. With `wn` and `phi_beta` (|phi/beta| of the Dutch-roll
    eigenvector) the zeta_d*wn_d minima include :func:`phi_beta_increment`.

    Returns
    -------
    dict
        ``"dr_zeta"``, ``"dr_zeta_wn"``, ``"dr_wn"`` -> :class:`Limit`.
    """
    cls, cat = normalise_class(cls), _category(cat)
    if cat == "A":
        l1 = (0.19, 0.35, 1.0 if cls in ("I", "IV") else 0.4)
    elif cat == "B":
        l1 = (0.08, 0.15, 0.4)
    elif cls in ("I", "II-C", "IV"):
        l1 = (0.08, 0.15, 1.0)
    else:
        l1 = (0.08, 0.10, 0.4)
    l2, l3 = (0.02, 0.05, 0.4), (0.0, None, 0.4)
    inc = (0.0, 0.0, 0.0)
    if wn is not None and phi_beta is not None:
        inc = phi_beta_increment(wn, phi_beta)
    zw = tuple(None if lim[1] is None else lim[1] + d for lim, d in zip((l1, l2, l3), inc))
    if inc[2] > 0:  # Level 3 has no tabulated zeta*wn; the increment applies from 0
        zw = zw[:2] + (inc[2],)
    src = "MIL-F-8785C 3.3.1.1, Table VI"
    return {"dr_zeta": Limit("dr_zeta", "min", (l1[0], l2[0], l3[0]), "-", src),
            "dr_zeta_wn": Limit("dr_zeta_wn", "min", zw, "rad/s",
                                src + (" (+ |phi/beta| increment)" if inc[0] > 0 else "")),
            "dr_wn": Limit("dr_wn", "min", (l1[2], l2[2], l3[2]), "rad/s", src)}


def level_of(value: float, limit: Limit) -> int:
    """Level (1-3, or 4: worse than Level 3) of `value` against `limit`.

    A value exactly at a limit meets it. NaN is level 4. A level without a
    limit (``None``) is met by any value that meets no better level.
    """
    from ..validate import instance, real

    instance(limit, "limit", Limit)
    if value is None:
        return 4
    value = real(value, "value", finite=False, nan=True)
    if math.isnan(value):
        return 4
    if math.isinf(value) and not (limit.bound == "min" and value > 0):
        return 4  # only +inf (a stable spiral) meets a minimum
    for k, lim in enumerate(limit.values, start=1):
        if lim is None:
            return k
        if (value >= lim) if limit.bound == "min" else (value <= lim):
            return k
    return 4


@dataclass(frozen=True)
class Judgement:
    """One quantity judged against its requirement.

    Attributes
    ----------
    quantity : str
        A key of :data:`QUANTITIES`.
    mode : str or None
        The mode it was read from (None: no such mode at this condition).
    value : float
        The value in SI (inf: a stable spiral, whose time to double is
        infinite; nan: not available) [s, -, rad/s].
    level : int
        1-3, or 4 (worse than Level 3).
    limit : Limit
    wings_level : bool
        False where the requirement is applied outside its stated condition
        (the spiral requirement in a bank, see the module docstring).
    note : str
    """

    quantity: str
    mode: str | None
    value: float
    level: int
    limit: Limit
    wings_level: bool = True
    note: str = ""

    @property
    def met(self) -> str:
        """The limit of the level reached (``"-"`` at level 4)."""
        return self.limit.text(self.level) if self.level <= 3 else "-"

    def as_dict(self) -> dict:
        """Plain dict (JSON-ready; inf as the string "inf")."""
        v = self.value
        return {"quantity": self.quantity, "label": QUANTITIES[self.quantity][1],
                "unit": self.limit.unit, "mode": self.mode,
                "value": None if v is None or math.isnan(v) else (
                    "inf" if math.isinf(v) else v),
                "level": self.level, "level_name": LEVEL_NAMES[self.level],
                "limits": {f"level_{k}": lim for k, lim in enumerate(self.limit.values, 1)},
                "bound": self.limit.bound, "limit_met": self.met,
                "requirement": self.limit.source, "wings_level": self.wings_level,
                "note": self.note}


@dataclass(frozen=True)
class Assessment:
    """The judged quantities at one condition.

    Attributes
    ----------
    cls, category : str
    judgements : tuple of Judgement
        In the order of :data:`QUANTITIES`.
    V, phi, gamma, alpha : float or None
        The condition [m/s, rad].
    modes : ModeTable or None
    """

    cls: str
    category: str
    judgements: tuple
    V: float | None = None
    phi: float | None = None
    gamma: float | None = None
    alpha: float | None = None
    modes: object = field(default=None, repr=False)

    def __getitem__(self, quantity: str) -> Judgement:
        for j in self.judgements:
            if j.quantity == quantity:
                return j
        raise KeyError(quantity)

    @property
    def dutch_roll_level(self) -> int:
        """Worst level of zeta_d, wn_d and zeta_d*wn_d (all three are required)."""
        return max(self[q].level for q in ("dr_zeta", "dr_wn", "dr_zeta_wn"))

    @property
    def level(self) -> int:
        """Worst level over every judged quantity."""
        return max(j.level for j in self.judgements)

    def as_dict(self, degrees: bool = True) -> dict:
        """Plain dict (JSON-ready); the condition in degrees if `degrees`."""
        k = 180 / math.pi if degrees else 1.0
        s = "_deg" if degrees else ""
        out = {"class": self.cls, "category": self.category}
        if self.V is not None:
            out.update({"V" + ("_m_s" if degrees else ""): self.V, "phi" + s: self.phi * k,
                        "gamma" + s: self.gamma * k,
                        "alpha" + s: self.alpha * k})
        out.update({"judgements": [j.as_dict() for j in self.judgements],
                    "dutch_roll_level": self.dutch_roll_level, "worst_level": self.level})
        return out


def _find(mt, base):
    for m in mt.modes:
        if m.name == base or m.name.startswith(base + " "):
            return m
    return None


def assess_modes(mt, cls: str = "I", category: str = "B", *,
                 wings_level_tol: float = 1e-9) -> Assessment:
    """Judge the modes of a :class:`spiralctl.analysis.modes.ModeTable`.

    Parameters
    ----------
    mt : ModeTable
        From :func:`spiralctl.analysis.modes.mode_table` (its ``phi`` decides whether
        the spiral requirement is applied in its stated, wings-level condition).
    cls, category : str
        Aircraft class and flight-phase category.
    wings_level_tol : float
        |phi| at or below this is wings level [rad].

    Returns
    -------
    Assessment
    """
    from ..validate import instance, real

    from .modes import ModeTable

    instance(mt, "mt", ModeTable, "a ModeTable (from mode_table())")
    wings_level_tol = real(wings_level_tol, "wings_level_tol", lo=0.0)
    cls, category = normalise_class(cls), _category(category)
    level_flight = mt.phi is None or abs(mt.phi) <= wings_level_tol
    out = []
    # Roll mode, 3.3.1.2: tau_R = 1/|lambda| of the real, stable roll subsidence.
    lim = roll_mode_limit(cls, category)
    m = _find(mt, "roll subsidence")
    if m is None or m.oscillatory or not m.stable:
        out.append(Judgement("roll_tau", None if m is None else m.name, math.nan, 4, lim,
                             note="no stable real roll subsidence at this condition"))
    else:
        tau = m.time_constant
        out.append(Judgement("roll_tau", m.name, tau, level_of(tau, lim), lim))
    # Spiral, 3.3.1.3: time to double of the unstable real spiral (or, in a bank, the
    # envelope of the spiral-path pair); a stable one has T2 = inf.
    lim = spiral_limit(cls, category)
    m = _find(mt, "spiral") or _find(mt, "spiral-path")
    if m is None:
        out.append(Judgement("spiral_t2", None, math.nan, 4, lim, level_flight,
                             note="no spiral mode found"))
    else:
        sig = m.eigenvalue.real
        t2 = _LN2 / sig if sig > 0 else math.inf
        note = "stable: meets any minimum time to double" if sig <= 0 else ""
        if not level_flight:
            note = ("in a bank: Table VIII applied to the "
                    + ("spiral-path pair's envelope" if m.oscillatory else "real spiral")
                    + " as an extension (3.3.1.3 is stated wings level)"
                    + ("; stable" if sig <= 0 else ""))
        out.append(Judgement("spiral_t2", m.name, t2, level_of(t2, lim), lim, level_flight,
                             note))
    # Dutch roll, 3.3.1.1.
    m = _find(mt, "Dutch roll")
    if m is None or not m.oscillatory:
        lims = dutch_roll_limits(cls, category)
        for q in ("dr_zeta", "dr_wn", "dr_zeta_wn"):
            out.append(Judgement(q, None, math.nan, 4, lims[q],
                                 note="no oscillatory Dutch roll at this condition"))
    else:
        from ..model import numeric as model

        v = m.eigenvector
        ib, ip = model.STATE_NAMES.index("beta"), model.STATE_NAMES.index("phi")
        pb = abs(v[ip]) / abs(v[ib]) if abs(v[ib]) > 0 else math.inf
        lims = dutch_roll_limits(cls, category, m.wn, pb)
        note = f"|phi/beta|_d = {pb:.3g}, wn_d^2 |phi/beta|_d = {m.wn**2 * pb:.3g} (rad/s)^2"
        vals = {"dr_zeta": m.zeta, "dr_wn": m.wn, "dr_zeta_wn": m.zeta * m.wn}
        for q in ("dr_zeta", "dr_wn", "dr_zeta_wn"):
            out.append(Judgement(q, m.name, vals[q], level_of(vals[q], lims[q]), lims[q],
                                 note=note if q == "dr_zeta_wn" else ""))
    return Assessment(cls=cls, category=category, judgements=tuple(out), V=mt.V, phi=mt.phi,
                      gamma=mt.gamma, alpha=mt.alpha, modes=mt)


def assess(turn, cls: str = "I", category: str = "B") -> Assessment:
    """Levels of the modes about a gliding turn (:func:`assess_modes` of its mode table).

    Parameters
    ----------
    turn : GlidingTurn
    cls, category : str

    Returns
    -------
    Assessment

    Examples
    --------
    >>> from spiralctl.aircraft.aircraft_file import default_aircraft
    >>> from spiralctl.model.trim import trim
    >>> a = assess(trim(default_aircraft(), 35.0, 0.0, 0.0), "I", "B")
    >>> a["roll_tau"].level
    1
    """
    from .modes import mode_table

    cls, category = normalise_class(cls), _category(category)
    return assess_modes(mode_table(turn), cls, category)


@dataclass(frozen=True)
class HQGrid:
    """Levels and values over a (V, phi) grid at one flight-path angle.

    Attributes
    ----------
    V : ndarray, shape (nV,)
        Speeds [m/s].
    phi : ndarray, shape (nphi,)
        Banks [rad].
    gamma : float
        Flight-path angle [rad].
    cls, category : str
    values, levels : dict
        Quantity key -> ndarray (nV, nphi): the value (SI; nan where the
        turn does not trim) and the level (0 where the turn does not trim).
    limits : dict
        Quantity key -> :class:`Limit` (the phi/beta increment, where it
        applies, varies by cell and is in the levels, not here).
    """

    V: np.ndarray
    phi: np.ndarray
    gamma: float
    cls: str
    category: str
    values: dict
    levels: dict
    limits: dict

    def rows(self, degrees: bool = True):
        """One dict per cell (V, phi, then each quantity's value and level), for a CSV; with
        `degrees` every dimensional key named with its unit (``V_m_s``, ``phi_deg``,
        ``roll_tau_s``, ``dr_wn_rad_s``)."""
        k = 180 / math.pi if degrees else 1.0
        unit = {"s": "_s", "rad/s": "_rad_s", "-": ""}
        for i, v in enumerate(self.V):
            for j, p in enumerate(self.phi):
                r = {("V_m_s" if degrees else "V"): float(v),
                     ("phi_deg" if degrees else "phi"): float(p) * k}
                for q, (_mode, _label, u) in QUANTITIES.items():
                    r[q + (unit[u] if degrees else "")] = float(self.values[q][i, j])
                    r[q + "_level"] = int(self.levels[q][i, j])
                yield r


def assess_grid(aircraft, V, phi, gamma: float = 0.0, cls: str = "I",
                category: str = "B") -> HQGrid:
    """:func:`assess` over the grid V x phi at flight-path angle `gamma`.

    Parameters
    ----------
    aircraft : Aircraft
    V : array_like
        Speeds [m/s].
    phi : array_like
        Banks [rad].
    gamma : float
        Flight-path angle [rad].
    cls, category : str

    Returns
    -------
    HQGrid
        Cells whose turn does not trim have level 0 and value nan.
    """
    from ..aircraft.aircraft_file import Aircraft
    from ..model.trim import check_condition, trim
    from ..validate import instance, reals

    instance(aircraft, "aircraft", Aircraft)
    cls, category = normalise_class(cls), _category(category)
    V = np.atleast_1d(reals(V, "V"))
    phi = np.atleast_1d(reals(phi, "phi"))
    check_condition(V, phi, gamma)
    if np.ndim(gamma):
        raise InputError(f"gamma must be one number, got shape {np.shape(gamma)}")
    from ..validate import check_size

    check_size(V.size * phi.size, "hq_cells")
    vals = {q: np.full((V.size, phi.size), np.nan) for q in QUANTITIES}
    lev = {q: np.zeros((V.size, phi.size), int) for q in QUANTITIES}
    lims = {}
    for i, v in enumerate(V):
        for j, p in enumerate(phi):
            try:
                a = assess(trim(aircraft, float(v), float(p), float(gamma)), cls, category)
            except TrimError:
                continue
            for jd in a.judgements:
                vals[jd.quantity][i, j] = jd.value
                lev[jd.quantity][i, j] = jd.level
                lims.setdefault(jd.quantity, jd.limit)
    if not lims:
        raise InputError("no cell of the (V, phi) grid trims: nothing to judge")
    return HQGrid(V=V, phi=phi, gamma=float(gamma), cls=cls, category=category, values=vals,
                  levels=lev, limits=lims)
