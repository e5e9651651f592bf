"""Aircraft data: the :class:`Aircraft`, loaded from a TOML data file.

The file format is the contract with users (the model reference, section Data file). A
dimensional value is a string ``"number unit"`` in any unit pint knows
(``"121.4 kgf*m*s**2"``, ``"1048 slug*ft**2"``, ``"15 deg"``); a bare number
means SI (radians for angles). An aerodynamic derivative is a number or a
list of polynomial coefficients in alpha [rad], lowest order first
(``Clr = [0.1, 1.2]``). Nothing read from a file is ever evaluated as code:
numbers are parsed with :func:`float`, units with pint's unit parser.

The package ships the aircraft of Appendix A of the paper [1]_ as
:func:`default_aircraft`, each value with its provenance note.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a
   Spiral Dive, Appendix A (full reference: the model reference, section The paper).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
import tomllib
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from .. import validate
from ..errors import AircraftFileError, InputError
from ..io.output import escape

__all__ = [
    "Aircraft",
    "AircraftWarning",
    "AERO_NAMES",
    "OPTIONAL_AERO",
    "MAX_POLY_TERMS",
    "PHYSICAL_NAMES",
    "PARAM_NAMES",
    "MAX_FILE_BYTES",
    "PLAUSIBLE",
    "AERO_MAX",
    "check_physical",
    "load_aircraft",
    "default_aircraft",
    "default_aircraft_path",
    "DRAG_KEYS",
    "DRAG_BETA_KEY",
    "DRAG_BETA_MAX",
    "PROPULSION_KEYS",
    "THRUST_MODELS",
    "N_LIMIT_DEFAULT",
]

#: Aerodynamic derivatives, in the order of the model reference, section Data file.
AERO_NAMES = (
    "CL0", "CLa", "CLq", "CLde", "CLadot",
    "Cm0", "Cma", "Cmq", "Cmde", "Cmadot",
    "Cyb", "Cyp", "Cyr", "Cydr",
    "Clb", "Clp", "Clr", "Clda", "Cldr",
    "Cnb", "Cnp", "Cnr", "Cnda", "Cndr",
    # Constant side force and moments of an asymmetric aircraft (a store, a
    # rigging offset): zero for a symmetric one.
    "Cy0", "Cl0", "Cn0",
)
#: Derivatives the paper's aircraft does not have; they default to 0.
OPTIONAL_AERO = ("CLadot", "Cmadot", "Cyp", "Cyr", "Cy0", "Cl0", "Cn0")
#: Longest polynomial in alpha accepted for a derivative (cubic).
MAX_POLY_TERMS = 4
#: Physical parameters of the model, SI.
PHYSICAL_NAMES = ("m", "Ix", "Iy", "Iz", "S", "b", "cbar", "rho", "g", "Ixz")
#: Order of the numeric parameter vector fed to the generated model:
#: the physical parameters, then coefficient k of derivative D as ``D_k``.
PARAM_NAMES = PHYSICAL_NAMES + tuple(
    f"{name}_{k}" for name in AERO_NAMES for k in range(MAX_POLY_TERMS)
)
#: Optional [aero] keys of the drag model (the speed-free model only): a
#: polynomial ``CD`` in alpha, or ``CD0`` with ``span_efficiency`` (Oswald e)
#: or ``induced_drag_factor`` (k in CD = CD0 + k CL^2).
DRAG_KEYS = ("CD", "CD0", "span_efficiency", "induced_drag_factor")
#: Optional [aero] key of the drag due to sideslip (the speed-free model only): the
#: term ``CD_beta |beta|`` added to the drag coefficient [1/rad, >= 0]; 0 if absent.
DRAG_BETA_KEY = "CD_beta"
#: Largest plausible drag due to sideslip [1/rad]: a whole fuselage side on to the flow
#: has a drag coefficient of order 1 on the wing area of a light aircraft, reached at
#: beta = 90 deg (JSBSim's Cessnas carry 0.17; a value of tens is a unit error).
DRAG_BETA_MAX = 5.0
#: Keys of [aero] that say in which axes the lateral-directional derivatives are
#: given: ``axes = "body"`` (default) or ``"stability"`` at ``axes_alpha``.
AXES_KEYS = ("axes", "axes_alpha")
#: Keys of the optional [propulsion] table (the speed-free model only).
PROPULSION_KEYS = ("thrust", "idle_thrust", "max_thrust", "max_thrust_speed")
#: Thrust models of [propulsion] ``thrust``.
THRUST_MODELS = ("trim", "idle", "max")
#: Limit load factor when [limits] has none: CS-23.337 / 14 CFR 23.337, normal
#: category (n = 2.1 + 24000 / (W + 10000), W in lb, need not exceed 3.8).
N_LIMIT_DEFAULT = 3.8
#: Larger files are refused unread (the default of the limit ``file_bytes`` of
#: :mod:`spiralctl.validate`; ``--limit file_bytes=N`` raises it).
MAX_FILE_BYTES = validate.LIMITS["file_bytes"]
#: Plausible ranges (SI) of the physical parameters: wide enough for any real
#: aircraft, from a small drone (1 kg) to the largest transport (about 600 t),
#: on Earth or another planet; outside them a value is surely a typing or unit
#: error (``m = "1 g"``). Radii of gyration sqrt(I/m) must lie in
#: ``PLAUSIBLE["gyration"]`` [m].
PLAUSIBLE = {
    "m": (1.0, 1e6, "kg"), "S": (0.01, 2000.0, "m^2"), "b": (0.1, 150.0, "m"),
    "cbar": (0.01, 50.0, "m"), "rho": (1e-3, 2.0, "kg/m^3"), "g": (0.1, 30.0, "m/s^2"),
    "gyration": (0.01, 100.0, "m"),
}
#: Largest full-power static thrust of an aircraft per its weight [-] (fighters with
#: afterburner reach about 1.3, aerobatic light aircraft 0.6), and the largest idle
#: thrust, or windmilling drag when negative, per weight (an airframe's whole drag in
#: a glide is about a tenth of its weight).
THRUST_WEIGHT_MAX = 2.0
IDLE_WEIGHT_MAX = 0.5
#: Range of the speed at which the full-power thrust falls to 0 [m/s].
THRUST_SPEED_RANGE = (1.0, 1000.0)
#: Largest magnitude of any aerodynamic coefficient (real derivatives are O(0.01-50)).
AERO_MAX = 1000.0
#: Relative slack of the inertia triangle inequality (rounding of published data);
#: a violation up to _TRIANGLE_REFUSE is a warning (estimated inertias of real
#: aircraft files, JSBSim's c310 among them, miss it by a few tenths of a per
#: cent), beyond it an error.
_TRIANGLE_SLACK = 1e-3
_TRIANGLE_REFUSE = 1e-2


class AircraftWarning(UserWarning):
    """Data that loads but deserves a second look (e.g. unstable in pitch)."""


# (table, key) -> (pint dimensionality or "angle"/"angular rate", required,
#                  default as a string, check, description of the check)
def _positive(v):
    return v > 0


_DIMENSIONAL = {
    ("mass", "m"): ("[mass]", True, None, _positive, "must be > 0"),
    ("mass", "Ix"): ("[mass]*[length]**2", True, None, _positive, "must be > 0"),
    ("mass", "Iy"): ("[mass]*[length]**2", True, None, _positive, "must be > 0"),
    ("mass", "Iz"): ("[mass]*[length]**2", True, None, _positive, "must be > 0"),
    ("mass", "Ixz"): ("[mass]*[length]**2", False, "0 kg*m**2", math.isfinite,
                      "must be finite"),
    ("geometry", "S"): ("[length]**2", True, None, _positive, "must be > 0"),
    ("geometry", "b"): ("[length]", True, None, _positive, "must be > 0"),
    ("geometry", "cbar"): ("[length]", True, None, _positive, "must be > 0"),
    ("environment", "rho"): ("[mass]/[length]**3", True, None, _positive, "must be > 0"),
    ("environment", "g"): ("[length]/[time]**2", True, None, _positive, "must be > 0"),
    ("limits", "alpha_stall"): (
        "angle", True, None, lambda v: 0 < v < math.pi / 2, "must be in (0, 90) deg"),
    ("limits", "delta_e_min"): (
        "angle", False, "-28 deg", lambda v: -math.pi / 2 < v < 0, "must be in (-90, 0) deg"),
    ("limits", "delta_e_max"): (
        "angle", False, "23 deg", lambda v: 0 < v < math.pi / 2, "must be in (0, 90) deg"),
    ("limits", "delta_a_max"): (
        "angle", False, "20 deg", lambda v: 0 < v < math.pi / 2, "must be in (0, 90) deg"),
    ("limits", "delta_r_max"): (
        "angle", False, "25 deg", lambda v: 0 < v < math.pi / 2, "must be in (0, 90) deg"),
    ("limits", "surface_rate_max"): (
        "angular rate", False, "60 deg/s", _positive, "must be > 0"),
    # The alpha range the aerodynamic data hold over (both or neither; no default).
    ("limits", "alpha_data_min"): (
        "angle", False, None, lambda v: -math.pi / 2 < v < math.pi / 2,
        "must be in (-90, 90) deg"),
    ("limits", "alpha_data_max"): (
        "angle", False, None, lambda v: -math.pi / 2 < v < math.pi / 2,
        "must be in (-90, 90) deg"),
}
_TEXT = {("aircraft", "name"): True, ("aircraft", "source"): True}
_TABLES = ("aircraft", "mass", "geometry", "environment", "limits", "aero", "notes")
_OPTIONAL_TABLES = ("propulsion",)  # the speed-free model's thrust
# Optional keys of the speed-free model: (table, key) -> (dimension, check, why).
_SPEED_FREE_KEYS = {
    ("limits", "V_NE"): ("[length]/[time]", lambda v: v > 0, "must be > 0"),
    ("limits", "n_limit"): (None, lambda v: v > 1, "must be > 1"),
    ("propulsion", "idle_thrust"): ("[mass]*[length]/[time]**2", math.isfinite, "must be finite"),
    ("propulsion", "max_thrust"): ("[mass]*[length]/[time]**2", lambda v: v > 0, "must be > 0"),
    ("propulsion", "max_thrust_speed"): ("[length]/[time]", lambda v: v > 0, "must be > 0"),
}

_NUMBER_UNIT = re.compile(
    r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d{1,3})?)\s*([A-Za-z_][A-Za-z0-9_ */().^-]*)?\s*$"
)
_UNIT_MAX_LEN = 80

_UREG = None


def _ureg():
    """The pint registry, made on first use (it costs ~0.3 s to build)."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


@dataclass(frozen=True)
class Aircraft:
    """Mass, geometry, environment, limits and aerodynamics of one aircraft.

    All values SI and radians. Each aerodynamic derivative is a tuple of
    polynomial coefficients in alpha [rad], lowest order first. Make variants
    with :func:`dataclasses.replace` or :meth:`with_derivatives`.
    """

    name: str
    source: str
    m: float  #: Mass [kg].
    Ix: float  #: Roll moment of inertia, body axes [kg m^2].
    Iy: float  #: Pitch moment of inertia [kg m^2].
    Iz: float  #: Yaw moment of inertia [kg m^2].
    S: float  #: Wing area [m^2].
    b: float  #: Wing span [m].
    cbar: float  #: Mean aerodynamic chord [m].
    rho: float  #: Air density [kg/m^3].
    g: float  #: Acceleration of gravity [m/s^2].
    alpha_stall: float  #: Stall angle of attack [rad].
    delta_e_min: float  #: Elevator travel, nose-up end [rad] (negative).
    delta_e_max: float  #: Elevator travel, nose-down end [rad].
    delta_a_max: float  #: Aileron travel, +- [rad].
    delta_r_max: float  #: Rudder travel, +- [rad].
    surface_rate_max: float  #: Control-surface rate limit [rad/s].
    aero: Mapping[str, tuple[float, ...]] = field(repr=False)
    #: Product of inertia, body axes, integral of x z dm [kg m^2] (0: principal axes).
    Ixz: float = 0.0
    notes: Mapping[str, str] = field(default_factory=dict, repr=False, compare=False)
    path: str | None = field(default=None, compare=False)
    #: Drag coefficient as polynomial coefficients in alpha [rad] (None: no drag
    #: model; the speed-free model needs one).
    drag: tuple | None = None
    #: Drag due to sideslip: the term ``CD_beta |beta|`` of the drag coefficient [1/rad]
    #: (speed-free model; 0: none).
    drag_beta: float = 0.0
    #: Thrust model of the speed-free model: "trim", "idle" or "max" (THRUST_MODELS).
    thrust_model: str = "trim"
    idle_thrust: float = 0.0  #: Thrust at idle [N].
    max_thrust: float | None = None  #: Full-power thrust at V = 0 [N].
    #: Speed at which the full-power thrust, linear in V, falls to 0 [m/s].
    max_thrust_speed: float | None = None
    V_NE: float = math.inf  #: Never-exceed speed [m/s] (inf: not given).
    n_limit: float = N_LIMIT_DEFAULT  #: Limit load factor [-].
    #: Alpha range the aerodynamic data hold over [rad] (None: not given); a trim
    #: outside it warns: the derivatives are extrapolated there.
    alpha_data_min: float | None = None
    alpha_data_max: float | None = None

    def __post_init__(self):
        aero = {}
        for k, v in dict(self.aero).items():
            aero[k] = parse_coefficients(v, f"aero.{k}")
        object.__setattr__(self, "aero", MappingProxyType(aero))
        object.__setattr__(self, "notes", MappingProxyType(dict(self.notes)))
        check_physical(self)

    def __reduce__(self):
        # Read-only mappings do not pickle; rebuild from plain dicts (process
        # pools and Dask workers receive aircraft this way).
        kw = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        kw["aero"], kw["notes"] = dict(self.aero), dict(self.notes)
        return (_rebuild_aircraft, (kw,))

    # -- derivatives as functions of alpha ---------------------------------
    def deriv(self, name: str, alpha=0.0):
        """Value of derivative `name` at angle of attack `alpha` [rad]."""
        c = self.aero[self._aero_name(name)]
        return np.polynomial.polynomial.polyval(_alpha(alpha), c)

    def _aero_name(self, name) -> str:
        """`name` if it names a derivative of the aircraft, else an InputError."""
        if not isinstance(name, str) or name not in self.aero:
            raise InputError(f"unknown derivative {name!r} (one of {', '.join(self.aero)})")
        return name

    def deriv_dalpha(self, name: str, alpha=0.0):
        """d(derivative)/d(alpha) at `alpha` [rad] [1/rad]."""
        c = np.polynomial.polynomial.polyder(np.asarray(self.aero[self._aero_name(name)], float))
        alpha = _alpha(alpha)
        return np.polynomial.polynomial.polyval(alpha, c) if c.size else 0.0 * alpha

    def spiral_coefficient(self, alpha=0.0):
        """Spiral stability coefficient Cs = Clb Cnr - Cnb Clr, Eq. (17) in [1]_.

        Negative means a divergent spiral. Evaluated at `alpha` [rad] since
        the derivatives may depend on it.
        """
        alpha = _alpha(alpha)
        d = lambda n: self.deriv(n, alpha)  # noqa: E731
        return d("Clb") * d("Cnr") - d("Cnb") * d("Clr")  # [1] Eq. (17)

    def cross_coupling(self, alpha, r, V):
        """Cross-coupling derivative Cl_alpha = (dClr/dalpha)_0 r_0 b / 2V, Eq. (13).

        Parameters
        ----------
        alpha : float
            Reference angle of attack [rad].
        r : float
            Reference yaw rate [rad/s].
        V : float
            Speed [m/s].

        Returns
        -------
        float
            Cl_alpha [1/rad].
        """
        r = _alpha(r, "r")
        V = _alpha(V, "V")
        if np.any(np.asarray(V) <= 0):
            raise InputError(f"V must be > 0 m/s, got {np.min(V):g}")
        return self.deriv_dalpha("Clr", alpha) * r * self.b / (2 * V)  # [1] Eq. (13)

    def param_vector(self) -> np.ndarray:
        """Numeric parameters in the order of :data:`PARAM_NAMES`, shape (P,)."""
        out = [getattr(self, n) for n in PHYSICAL_NAMES]
        for n in AERO_NAMES:
            c = list(self.aero[n]) + [0.0] * (MAX_POLY_TERMS - len(self.aero[n]))
            out.extend(c)
        return np.array(out, dtype=float)

    def with_derivatives(self, **derivs) -> "Aircraft":
        """A copy with some derivatives replaced (numbers or coefficient lists)."""
        aero = dict(self.aero)
        for k, v in derivs.items():
            if k not in aero:
                raise InputError(f"unknown derivative {k!r} (one of {', '.join(aero)})")
            aero[k] = parse_coefficients(v, f"aero.{k}")
        return dataclasses.replace(self, aero=aero)

    def stall_lift(self, trimmed: bool = True) -> tuple[float, float]:
        """Elevator [rad] and lift coefficient at alpha_stall, rates neglected.

        ``trimmed``: the elevator that holds the pitching moment at zero
        (Cm = 0), and its lift (CLde delta_e) counted; else the elevator at 0
        (the untrimmed CLmax of the wing-body, CL0 + CLa alpha_stall).
        """
        validate.flag(trimmed, "trimmed")
        a_s = self.alpha_stall
        d = lambda n: float(self.deriv(n, a_s))  # noqa: E731
        de = -(d("Cm0") + d("Cma") * a_s) / d("Cmde") if trimmed else 0.0
        return de, d("CL0") + d("CLa") * a_s + d("CLde") * de

    def stall_speed(self, n: float = 1.0, gamma: float = 0.0, *, trimmed: bool = True) -> float:
        """Stall speed [m/s]: where a lift of ``n m g cos(gamma)`` needs alpha_stall.

        Parameters
        ----------
        n : float
            Load factor over that of the steady glide [-] (1: the wings-level
            glide; 1/cos(phi): a steady turn at bank phi).
        gamma : float
            Flight-path angle [rad] (a steady glide at gamma has L = W cos(gamma)).
        trimmed : bool
            With the pitch-trimmed elevator and its lift CLde delta_e (the
            stall speed that a trimmed glide meets, as
            :func:`spiralctl.model.trim.trim` refuses it; default), or with the
            elevator at 0 (the untrimmed CL_max = CL0 + CLa alpha_stall).
            For the shipped aircraft: 26.8 m/s trimmed, 25.3 m/s untrimmed
            (wings level, gamma = 0).
        """
        n = validate.positive(n, "load factor n")
        gamma = validate.check_angle(gamma, "flight-path angle gamma")
        _de, CL = self.stall_lift(trimmed)
        return math.sqrt(2 * n * math.cos(gamma) * self.m * self.g / (self.rho * self.S * CL))


def _rebuild_aircraft(kw):
    return Aircraft(**kw)


def parse_coefficients(v, key: str) -> tuple:
    """Polynomial coefficients of a derivative, checked: 1 to MAX_POLY_TERMS finite
    numbers of magnitude at most AERO_MAX (a number is one coefficient)."""
    if isinstance(v, (str, bytes, dict)) or isinstance(v, bool):
        raise InputError(f"{key}: must be a number or a list of numbers, not "
                         f"{type(v).__name__}")
    try:
        kind = np.asarray(v).dtype.kind
        c = None if kind in "bcSUV" else np.atleast_1d(np.asarray(v, dtype=float))
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{key}: must be a number or a list of numbers") from None
    if c is None:  # a bool, a complex (its imaginary part would be dropped), text
        raise InputError(f"{key}: must be a number or a list of numbers (real), got "
                         f"{escape(repr(v))[:60]}")
    if c.ndim != 1:
        raise InputError(f"{key}: must be a number or a flat list of numbers")
    if c.size == 0:
        raise InputError(f"{key}: empty list; give a number or 1 to {MAX_POLY_TERMS} "
                         "polynomial coefficients")
    if c.size > MAX_POLY_TERMS:
        raise InputError(f"{key}: polynomial of {c.size} coefficients; at most "
                         f"{MAX_POLY_TERMS} (cubic in alpha) are supported")
    if not np.all(np.isfinite(c)):
        raise InputError(f"{key}: coefficient {c[~np.isfinite(c)][0]} is not a finite number")
    if np.any(np.abs(c) > AERO_MAX):
        raise InputError(f"{key}: coefficient {c[np.abs(c) > AERO_MAX][0]:.4g} is implausible "
                         f"(|coefficient| must be at most {AERO_MAX:g}; real derivatives are "
                         "of order 0.01 to 50)")
    return tuple(float(x) for x in c)


def check_physical(ac: "Aircraft") -> None:
    """Refuse data that no real aircraft can have; the message names key and reason.

    Checks (each refusal is fixed by physics or by a range no aircraft leaves,
    :data:`PLAUSIBLE`): mass, area, span, chord, density, gravity in their
    plausible ranges; inertias > 0 with radii of gyration in range; the inertia
    tensor (with the product ``Ixz`` when the aircraft has one) positive
    definite and its principal moments obeying the triangle inequality of a
    rigid body (each at most the sum of the other two, to 0.1 % for rounded
    data); a positive lift slope ``CLa`` from alpha = 0 to the stall; the
    alpha range of the data (``alpha_data_min``, ``alpha_data_max``) both or
    neither given, finite, min < max; the thrust terms of the speed-free model
    within what an aircraft can have: a full-power static thrust ``max_thrust`` in
    (0, :data:`THRUST_WEIGHT_MAX`] weights, an idle thrust ``idle_thrust`` within
    +-:data:`IDLE_WEIGHT_MAX` weights and not above the full-power thrust, a
    ``max_thrust_speed`` within :data:`THRUST_SPEED_RANGE`.

    Raises
    ------
    InputError
        ``"table.key: reason"``.
    """
    where = {"m": "mass", "S": "geometry", "b": "geometry", "cbar": "geometry",
             "rho": "environment", "g": "environment"}
    for k, t in where.items():
        v = getattr(ac, k)
        lo, hi, unit = PLAUSIBLE[k]
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"{t}.{k}: must be a finite number > 0, got {v!r}")
        if not lo <= v <= hi:
            raise InputError(f"{t}.{k}: {v:.4g} {unit} is implausible for an aircraft "
                             f"(must be within [{lo:g}, {hi:g}] {unit})")
    Ix, Iy, Iz = ac.Ix, ac.Iy, ac.Iz
    Ixz = float(getattr(ac, "Ixz", 0.0) or 0.0)
    lo, hi, _u = PLAUSIBLE["gyration"]
    for k, v in (("Ix", Ix), ("Iy", Iy), ("Iz", Iz), ("Ixz", Ixz)):
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise InputError(f"mass.{k}: must be a finite number, got {v!r}")
        if k != "Ixz":
            if not v > 0:
                raise InputError(f"mass.{k}: must be > 0, got {v:.6g} kg m^2")
            kr = math.sqrt(v / ac.m)
            if not lo <= kr <= hi:
                raise InputError(f"mass.{k}: {v:.4g} kg m^2 is implausible for a mass of "
                                 f"{ac.m:.4g} kg (radius of gyration {kr:.3g} m, must be "
                                 f"within [{lo:g}, {hi:g}] m)")
    if Ix * Iz - Ixz**2 <= 0:
        raise InputError(f"mass.Ixz: {Ixz:.6g} kg m^2 makes the inertia tensor not positive "
                         f"definite (need Ixz^2 < Ix Iz = {Ix * Iz:.6g})")
    # Principal moments: Iy, and the eigenvalues of the x-z block.
    c, d = (Ix + Iz) / 2, math.hypot((Ix - Iz) / 2, Ixz)
    principal = {"Ix": c - d if Ix <= Iz else c + d, "Iy": Iy,
                 "Iz": c + d if Ix <= Iz else c - d}
    total = sum(principal.values())
    for k, v in principal.items():
        others = total - v
        if v > others * (1 + _TRIANGLE_SLACK):
            names = " + ".join(n for n in principal if n != k)
            what = "principal moments " if Ixz else ""
            msg = (f"mass.{k}: {what}{names} = {others:.6g} < {k} = {v:.6g} kg m^2: no rigid "
                   "body has these inertias (triangle inequality; check the units and the "
                   "axes)")
            if v > others * (1 + _TRIANGLE_REFUSE):
                raise InputError(msg)
            warnings.warn(f"{msg}; by {100 * (v / others - 1):.2f} %, taken as rounding of "
                          "the data", AircraftWarning, stacklevel=4)
    lo, hi = getattr(ac, "alpha_data_min", None), getattr(ac, "alpha_data_max", None)
    if (lo is None) != (hi is None) or lo is not None and not (
            math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"limits.alpha_data_min: the alpha range of the data needs both "
                         f"ends or neither, finite, min < max; got {lo!r}, {hi!r} rad")
    _check_thrust(ac)
    a = np.linspace(0.0, ac.alpha_stall, 16)
    cla = np.polynomial.polynomial.polyval(a, ac.aero["CLa"]) if "CLa" in ac.aero else None
    if cla is not None and not np.all(cla > 0):
        j = int(np.argmax(~(cla > 0)))
        raise InputError(f"aero.CLa: the lift slope must be > 0 below the stall, got "
                         f"{cla[j]:.4g} 1/rad at alpha = {math.degrees(a[j]):.3g} deg")


def _check_thrust(ac) -> None:
    """The thrust terms of :func:`check_physical`."""
    W = ac.m * ac.g
    idle = getattr(ac, "idle_thrust", 0.0)
    top = getattr(ac, "max_thrust", None)
    vmax = getattr(ac, "max_thrust_speed", None)
    for k, v in (("idle_thrust", idle), ("max_thrust", top), ("max_thrust_speed", vmax)):
        if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise InputError(f"propulsion.{k}: must be a finite number, got {v!r}")
    if top is not None and not 0 < top <= THRUST_WEIGHT_MAX * W:
        raise InputError(f"propulsion.max_thrust: {top:.4g} N is implausible for a weight of "
                         f"{W:.4g} N (must be > 0 and at most {THRUST_WEIGHT_MAX:g} weights)")
    if abs(idle) > IDLE_WEIGHT_MAX * W:
        raise InputError(f"propulsion.idle_thrust: {idle:.4g} N is implausible for a weight "
                         f"of {W:.4g} N (must be within +-{IDLE_WEIGHT_MAX:g} weights = "
                         f"+-{IDLE_WEIGHT_MAX * W:.4g} N)")
    if top is not None and idle > top:
        raise InputError(f"propulsion.idle_thrust: {idle:.4g} N is more than the full-power "
                         f"thrust propulsion.max_thrust = {top:.4g} N")
    lo, hi = THRUST_SPEED_RANGE
    if vmax is not None and not lo <= vmax <= hi:
        raise InputError(f"propulsion.max_thrust_speed: {vmax:.4g} m/s is implausible (must "
                         f"be within [{lo:g}, {hi:g}] m/s)")


# -- loading ---------------------------------------------------------------

def default_aircraft_path() -> Path:
    """Path of the shipped Appendix A aircraft file."""
    return Path(str(resources.files("spiralctl") / "data" / "appendix_a.toml"))


_DEFAULT = None


def default_aircraft() -> Aircraft:
    """The Appendix A aircraft of [1]_ (the model reference, section Data)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = load_aircraft(default_aircraft_path())
    return _DEFAULT


def _alpha(x, name: str = "alpha"):
    """A real argument of the derivative functions: a float array passes as it is
    (the batch callers' NaN of a failed trim gives NaN), anything else is checked."""
    if type(x) is np.ndarray and x.dtype.kind == "f":
        return x
    if type(x) is float:
        if not math.isfinite(x):
            raise InputError(f"{name} must be a finite number, got {x}")
        return x
    if isinstance(x, (list, tuple, np.ndarray)):
        return validate.reals(x, name, empty=True)
    return validate.real(x, name)


def load_aircraft(path: str | Path | None = None) -> Aircraft:
    """Load an aircraft from a TOML data file (the model reference, section Data file).

    Parameters
    ----------
    path : str or Path, optional
        The file; the shipped Appendix A aircraft if omitted.

    Returns
    -------
    Aircraft

    Raises
    ------
    AircraftFileError
        The file is missing, too large, not TOML, or a key is missing,
        unknown, of the wrong type, in a wrong unit or non-physical. The
        message names the file, the key and the reason.
    """
    if path is None:
        return default_aircraft()
    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes):
        raise InputError(f"path must be a str or a Path (or None: the shipped aircraft), got "
                         f"{type(path).__name__}")
    where = str(path)
    data = read_limited(path, "aircraft file")
    try:
        raw = data.decode("utf-8")
    except UnicodeDecodeError:
        raise AircraftFileError(f"{escape(where)}: not a UTF-8 text file") from None
    return parse_aircraft(raw, where)


def read_limited(path, what: str = "file") -> bytes:
    """The bytes of a regular file, at most the limit ``file_bytes``.

    Symbolic links are followed (the user named the file) and their target
    checked; FIFOs, devices, sockets and directories are refused without being
    read (:func:`spiralctl.io.read.read_bytes`: a FIFO would block, a device be
    endless); at most limit + 1 bytes are read, so a file that grows or lies
    about its size is refused too.

    Raises
    ------
    AircraftFileError
        Missing, not a regular file, unreadable or too large.
    """
    from ..io.read import read_bytes

    return read_bytes(path, limit=int(validate.limit("file_bytes")), what=f"an {what}",
                      error=AircraftFileError, hint=" (--limit file_bytes=N)")


def parse_aircraft(text: str, where: str = "<string>") -> Aircraft:
    """Build an :class:`Aircraft` from the text of a TOML data file.

    A file parsed before is read from the verified cache of
    :mod:`spiralctl.aircraft.cache` (same text, same parser), which skips
    the unit conversions; its checks and warnings are the same.
    """
    from . import cache as aircraft_cache

    where = escape(where)
    hit = aircraft_cache.get(text)
    if hit is not None:
        try:
            ac = Aircraft(path=where, **hit)
        except TypeError:  # fields of another version: parse again
            ac = None
        if ac is not None:
            _warn_if_odd(ac, where)
            return ac
    ac = _parse_aircraft(text, where)
    fields = {f.name: getattr(ac, f.name) for f in dataclasses.fields(ac) if f.name != "path"}
    aircraft_cache.put(text, fields)
    return ac


def _parse_aircraft(text: str, where: str) -> Aircraft:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise AircraftFileError(f"{where}: not valid TOML ({escape(e)})") from None
    except ValueError as e:  # e.g. an integer of more than 4300 digits
        raise AircraftFileError(f"{where}: not valid TOML ({escape(e)})") from None
    except RecursionError:
        raise AircraftFileError(f"{where}: not valid TOML (nested too deeply)") from None

    def fail(key, reason):
        raise AircraftFileError(f"{where}: {escape(key)}: {reason}")

    for table in doc:
        if table not in _TABLES + _OPTIONAL_TABLES:
            fail(f"[{table}]", "unknown table" + _suggest(table, _TABLES + _OPTIONAL_TABLES)
                 + f" (tables: {', '.join(_TABLES + _OPTIONAL_TABLES)})")
        if not isinstance(doc[table], dict):
            fail(table, f"must be a table [{escape(table)}], not a "
                 f"{type(doc[table]).__name__}")
    for table in _TABLES[:-1]:
        if table not in doc:
            fail(f"[{table}]", "missing table")

    known = {t: set() for t in _TABLES}
    for (t, k) in list(_DIMENSIONAL) + list(_TEXT):
        known[t].add(k)
    known["aero"] = set(AERO_NAMES)
    _speed_free_known(known)
    for table in ("aircraft", "mass", "geometry", "environment", "limits", "aero"):
        for key in doc[table]:
            if key not in known[table]:
                fail(f"{table}.{key}", "unknown key" + _suggest(key, known[table]))

    values: dict[str, Any] = {}
    for (t, k), required in _TEXT.items():
        v = doc[t].get(k)
        if v is None:
            fail(f"{t}.{k}", "missing key")
        if not isinstance(v, str):
            fail(f"{t}.{k}", f"must be a string, not {type(v).__name__}")
        values[k] = v

    for (t, k), (dim, required, default, check, why) in _DIMENSIONAL.items():
        if k in doc[t]:
            v = parse_quantity(doc[t][k], dim, f"{t}.{k}", fail)
        elif required:
            fail(f"{t}.{k}", "missing key")
        elif default is None:  # optional, no default: not given
            values[k] = None
            continue
        else:
            v = parse_quantity(default, dim, f"{t}.{k}", fail)
        if not check(v):
            shown = f"{math.degrees(v):.6g} deg" if dim == "angle" else f"{v:.6g} (SI)"
            hint = _radians_hint(doc[t][k]) if dim == "angle" and k in doc[t] else ""
            fail(f"{t}.{k}", f"{why}, got {shown}{hint}")
        values[k] = v
    if values["delta_e_min"] >= values["delta_e_max"]:
        fail("limits.delta_e_min", "must be below limits.delta_e_max")
    lo, hi = values["alpha_data_min"], values["alpha_data_max"]
    if (lo is None) != (hi is None):
        given, other = ("alpha_data_min", "alpha_data_max") if hi is None else \
            ("alpha_data_max", "alpha_data_min")
        fail(f"limits.{given}", f"needs limits.{other} (the alpha range of the data: both "
             "or neither)")
    if lo is not None and lo >= hi:
        fail("limits.alpha_data_min", f"must be below limits.alpha_data_max, got "
             f"{math.degrees(lo):.6g} deg >= {math.degrees(hi):.6g} deg")

    aero = {}
    for name in AERO_NAMES:
        if name not in doc["aero"]:
            if name in OPTIONAL_AERO:
                aero[name] = (0.0,)
                continue
            fail(f"aero.{name}", "missing key")
        aero[name] = _polynomial(doc["aero"][name], f"aero.{name}", fail)
    aero = _body_axes(doc["aero"], aero, fail)
    values.update(_speed_free_data(doc, values, aero, fail))

    notes = doc.get("notes", {})
    all_keys = set().union(*(known[t] for t in known))
    for k, v in notes.items():
        if k not in all_keys:
            fail(f"notes.{k}", "note for an unknown key" + _suggest(k, all_keys))
        if not isinstance(v, str):
            fail(f"notes.{k}", f"must be a string, not {type(v).__name__}")

    try:
        ac = Aircraft(aero=aero, notes=notes, path=where, **values)
    except InputError as e:  # check_physical: "table.key: reason"
        raise AircraftFileError(f"{where}: {e}") from None
    _warn_if_odd(ac, where)
    return ac


def _radians_hint(v) -> str:
    """For an angle out of range given without a unit (read as radians): the hint."""
    if isinstance(v, str) and (_NUMBER_UNIT.match(v).group(2) or "").strip():
        return ""
    return f"; a bare number is read as radians, write e.g. \"{v} deg\""


def stability_to_body(d: dict, alpha: float) -> dict:
    """Lateral-directional derivatives in stability axes -> body axes.

    The stability axes are the body axes turned by the reference angle of
    attack `alpha` [rad] about y (x along the reference velocity); published
    derivatives are usually given in them (e.g. NASA CR-2144), while the
    model's moments and rates are body-axis. With c = cos alpha, s = sin
    alpha: ``p_s = c p + s r``, ``r_s = c r - s p``, ``Cl = c Cl_s - s Cn_s``,
    ``Cn = c Cn_s + s Cl_s`` (Etkin & Reid, Dynamics of Flight, Sec. 4.7).

    Parameters
    ----------
    d : dict
        Constants (floats) of Cyb, Cyp, Cyr, Cydr, Clb, Clp, Clr, Clda, Cldr,
        Cnb, Cnp, Cnr, Cnda, Cndr, Cy0, Cl0, Cn0; missing ones are 0.
    alpha : float
        Reference angle of attack [rad].

    Returns
    -------
    dict
        The same keys in body axes.
    """
    c, s = math.cos(alpha), math.sin(alpha)
    g = {k: float(d.get(k, 0.0)) for k in _LATERAL}
    # the derivatives of (Cl_s, Cn_s) with respect to the body rates (p, r)
    lp, lr = g["Clp"] * c - g["Clr"] * s, g["Clp"] * s + g["Clr"] * c
    np_, nr = g["Cnp"] * c - g["Cnr"] * s, g["Cnp"] * s + g["Cnr"] * c
    out = {"Cyb": g["Cyb"], "Cydr": g["Cydr"], "Cy0": g["Cy0"],
           "Cyp": g["Cyp"] * c - g["Cyr"] * s, "Cyr": g["Cyp"] * s + g["Cyr"] * c,
           "Clp": c * lp - s * np_, "Clr": c * lr - s * nr,
           "Cnp": c * np_ + s * lp, "Cnr": c * nr + s * lr}
    for x in ("b", "da", "dr", "0"):
        out["Cl" + x] = c * g["Cl" + x] - s * g["Cn" + x]
        out["Cn" + x] = c * g["Cn" + x] + s * g["Cl" + x]
    return out


_LATERAL = ("Cyb", "Cyp", "Cyr", "Cydr", "Clb", "Clp", "Clr", "Clda", "Cldr", "Cnb", "Cnp",
            "Cnr", "Cnda", "Cndr", "Cy0", "Cl0", "Cn0")


def _body_axes(given, aero, fail):
    """`aero` with its lateral-directional derivatives in body axes ([aero] axes)."""
    axes = given.get("axes", "body")
    if axes not in ("body", "stability"):
        fail("aero.axes", f"must be \"body\" or \"stability\", got {axes!r}")
    if "axes_alpha" in given and axes != "stability":
        fail("aero.axes_alpha", "only with axes = \"stability\"")
    if axes == "body":
        return aero
    if "axes_alpha" not in given:
        fail("aero.axes_alpha", "missing key (the angle of attack of the stability axes, "
                                "e.g. \"2.2 deg\")")
    v = given["axes_alpha"]
    alpha = parse_quantity(v, "angle", "aero.axes_alpha", fail)
    if not abs(alpha) < math.radians(30):
        fail("aero.axes_alpha", f"must be within +-30 deg, got {math.degrees(alpha):.6g} deg"
                                f"{_radians_hint(v)}")
    for k in _LATERAL:
        if any(c != 0 for c in aero[k][1:]):
            fail(f"aero.{k}", "a polynomial in alpha cannot be given in stability axes (the "
                              "axes turn with alpha): give body-axis derivatives")
    body = stability_to_body({k: aero[k][0] for k in _LATERAL}, alpha)
    return {**aero, **{k: (v,) for k, v in body.items()}}


def _speed_free_known(known):
    """Add the speed-free model's optional keys to the known keys of each table."""
    known["aero"] |= set(DRAG_KEYS) | set(AXES_KEYS) | {DRAG_BETA_KEY}
    known["propulsion"] = set(PROPULSION_KEYS)
    for (t, k) in _SPEED_FREE_KEYS:
        known[t].add(k)


def _speed_free_data(doc, values, aero, fail):
    """Drag, thrust and the limits V_NE, n_limit of the speed-free model (all optional).

    The drag is ``aero.CD`` (a polynomial in alpha), or the parabolic polar
    CD = CD0 + k CL^2 on the linear lift curve CL = CL0 + CLa alpha (the
    alpha = 0 coefficients), expanded as a quadratic in alpha; k is
    ``induced_drag_factor`` or 1 / (pi e AR) from ``span_efficiency`` e and
    the aspect ratio AR = b^2 / S. ``aero.CD_beta`` adds the drag due to
    sideslip ``CD_beta |beta|`` (per rad, in [0, DRAG_BETA_MAX]) to either.
    """
    out = {}
    for (t, k), (dim, check, why) in _SPEED_FREE_KEYS.items():
        if k in doc.get(t, {}):
            v = doc[t][k]
            if dim is None:
                if not _finite_number(v):
                    fail(f"{t}.{k}", f"must be a number, not {v!r}")
                v = float(v)
            else:
                v = parse_quantity(v, dim, f"{t}.{k}", fail)
            if not check(v):
                fail(f"{t}.{k}", f"{why}, got {v:.6g} (SI)")
            out[k] = v
    prop = doc.get("propulsion", {})
    for key in prop:
        if key not in PROPULSION_KEYS:
            fail(f"propulsion.{key}", "unknown key" + _suggest(key, PROPULSION_KEYS))
    model = prop.get("thrust", "trim")
    if model not in THRUST_MODELS:
        fail("propulsion.thrust", f"must be one of {', '.join(THRUST_MODELS)}, got {model!r}")
    if model == "max" and ("max_thrust" not in out or "max_thrust_speed" not in out):
        fail("propulsion.thrust", "\"max\" needs propulsion.max_thrust and "
             "propulsion.max_thrust_speed")
    out["thrust_model"] = model
    a = doc["aero"]
    given = [k for k in DRAG_KEYS if k in a]
    if "CD" in a:
        if len(given) > 1:
            fail("aero.CD", f"give either CD or CD0 with its induced drag, not both "
                 f"({', '.join(given)})")
        out["drag"] = _polynomial(a["CD"], "aero.CD", fail)
    elif given:
        if "CD0" not in a:
            fail(f"aero.{given[0]}", "needs aero.CD0")
        cd0 = _polynomial(a["CD0"], "aero.CD0", fail)
        if len(cd0) != 1 or cd0[0] < 0:
            fail("aero.CD0", f"must be one number >= 0, got {a['CD0']!r}")
        if "span_efficiency" in a and "induced_drag_factor" in a:
            fail("aero.span_efficiency", "give span_efficiency or induced_drag_factor, not both")
        if "span_efficiency" in a:
            e = a["span_efficiency"]
            if not _finite_number(e) or not 0 < e <= 1.5:
                fail("aero.span_efficiency", f"must be a number in (0, 1.5], got {e!r}")
            k = 1.0 / (math.pi * e * values["b"] ** 2 / values["S"])
        elif "induced_drag_factor" in a:
            k = a["induced_drag_factor"]
            if not _finite_number(k) or k < 0:
                fail("aero.induced_drag_factor", f"must be a number >= 0, got {k!r}")
        else:
            k = 0.0
        cl0, cla = aero["CL0"][0], aero["CLa"][0]
        for key, v in (("aero.CL0", cl0), ("aero.CLa", cla)):
            if abs(v) > AERO_MAX:  # (refused by the physical checks as well; before the square)
                fail(key, f"coefficient {v:.6g} is implausible (at most {AERO_MAX:g} in "
                          "magnitude)")
        out["drag"] = (cd0[0] + k * cl0**2, 2 * k * cl0 * cla, k * cla**2)
    if "drag" in out and any(c != 0 for c in out["drag"]) and np.polynomial.polynomial.polyval(
            0.0, out["drag"]) < 0:
        fail("aero.CD", "drag coefficient at alpha = 0 is negative")
    if DRAG_BETA_KEY in a:
        out["drag_beta"] = _drag_beta(a[DRAG_BETA_KEY], "drag" in out, fail)
    return out


def _drag_beta(v, has_drag, fail):
    """The value of ``aero.CD_beta`` [1/rad], checked (a plain number, per rad)."""
    key = f"aero.{DRAG_BETA_KEY}"
    if not has_drag:
        fail(key, "needs a drag model (aero.CD, or aero.CD0 with its induced drag)")
    if not _finite_number(v):
        fail(key, f"must be a number (per rad), not {v!r}")
    v = float(v)
    if v < 0:
        fail(key, f"must be >= 0 (drag grows with sideslip either way), got {v:.6g}")
    if v > DRAG_BETA_MAX:
        fail(key, f"{v:.6g} per rad is implausible (at most {DRAG_BETA_MAX:g}; is it per "
                  "degree?)")
    return v


def _suggest(word, choices):
    same_but_case = [c for c in choices if c.lower() == word.lower()]
    # A close key of the same coefficient first (its first two letters: Cnbeta is Cnb,
    # not CD_beta), then any close key.
    same_coef = sorted(c for c in choices if c[:2] == word[:2])
    close = (same_but_case or difflib.get_close_matches(word, same_coef, n=1)
             or difflib.get_close_matches(word, sorted(choices), n=1))
    return f" (did you mean {escape(repr(close[0]))}?)" if close else ""


def _finite_number(v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer of hundreds of digits
        return False


def parse_quantity(v, dim, key, fail):
    """Parse a dimensional value to SI, checking its dimension.

    The magnitude is read by a regular expression and :func:`float`, the
    unit separately: its text is first checked against a small grammar
    (:func:`_unit_syntax`: names, ``*``, ``/``, parentheses, one small
    integer exponent per factor) so that pint only ever sees expressions it
    evaluates in bounded time, then converted with pint's root units, which
    must be exactly those of the expected SI unit (an angle must be an angle
    unit: ``"15 percent"`` or ``"1 Hz"`` are refused, not read as radians).
    """
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        fail(key, f"must be a number or a string \"number unit\", not {type(v).__name__}")
    if not isinstance(v, str):
        if isinstance(v, float) and not math.isfinite(v):
            fail(key, f"must be finite, got {v}")
        if not _finite_number(v):
            fail(key, f"must be a finite number of reasonable size, got {_short(v)}")
        return float(v)
    if len(v) > _UNIT_MAX_LEN + 32:
        fail(key, f"value of {len(v)} characters is too long (at most {_UNIT_MAX_LEN + 32})")
    m = _NUMBER_UNIT.match(v)
    if not m:
        fail(key, f"cannot read {v!r} as \"number unit\" (e.g. \"16.25 m**2\")")
    number = float(m.group(1))
    if not math.isfinite(number):
        fail(key, f"must be finite, got {v!r}")
    unit_text = (m.group(2) or "").strip()
    if not unit_text:
        return number
    why = _unit_syntax(unit_text)
    if why:
        fail(key, f"unit {unit_text!r}: {why}")
    ureg = _ureg()
    try:
        unit = ureg.parse_units(unit_text)
        factor, root = ureg.get_root_units(unit)
        dimensionality = ureg.get_dimensionality(unit)
    except Exception as e:  # pint raises several classes for bad units
        fail(key, f"unknown unit {unit_text!r} ({type(e).__name__})")
    want = {"angle": "radian", "angular rate": "radian/second"}.get(dim)
    si = {"[mass]": "kilogram", "[mass]*[length]**2": "kilogram*meter**2",
          "[length]**2": "meter**2", "[length]": "meter", "[mass]/[length]**3":
          "kilogram/meter**3", "[length]/[time]**2": "meter/second**2",
          # the speed-free model's V_NE, speeds and thrusts
          "[length]/[time]": "meter/second",
          "[mass]*[length]/[time]**2": "kilogram*meter/second**2"}.get(dim, want)
    ref_factor, ref_root = ureg.get_root_units(ureg.parse_units(si))
    if root != ref_root:
        if want == "radian":
            hint = "not an angle unit (write e.g. \"15 deg\" or \"0.26 rad\")"
        elif want:
            hint = ("not an angular rate (a hertz is a cycle per second, not a radian per "
                    "second: write e.g. \"60 deg/s\", \"10 rpm\")"
                    if ureg.get_dimensionality(unit) == ureg.get_dimensionality("1/s") else
                    "not an angular rate (write e.g. \"60 deg/s\")")
        elif dimensionality == ureg.get_dimensionality(dim):
            hint = f"holds a dimensionless unit (an angle?) that {_dim_text(dim)} cannot have"
        else:
            hint = f"is {dimensionality}, expected {_dim_text(dim)}"
        fail(key, f"unit {unit_text!r} {hint}")
    try:  # the conversion pint has always made (the same bits as before the root check)
        q = number * unit
        out = float(q.to(want).magnitude if want else q.to_base_units().magnitude)
    except Exception as e:  # noqa: BLE001 - e.g. an offset unit in a product
        fail(key, f"unit {unit_text!r} cannot be converted ({type(e).__name__})")
    if not math.isclose(out, number * float(factor) / float(ref_factor), rel_tol=1e-9,
                        abs_tol=1e-300):
        fail(key, f"unit {unit_text!r} converts inconsistently")  # not seen; a guard
    if not math.isfinite(out):
        fail(key, f"must be finite, got {v!r}")
    return out


def _short(v) -> str:
    t = str(v) if not isinstance(v, int) or abs(v) < 10**30 else \
        f"an integer of {len(str(abs(v)))} digits"
    return t


_UNIT_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<pow>\*\*|\^)|"
                         r"(?P<op>[*/])|(?P<lp>\()|(?P<rp>\))|(?P<num>[-+]?\d+(?:\.\d*)?))")
#: Largest exponent of a unit factor, most factors and deepest nesting of parentheses.
_UNIT_MAX_EXP, _UNIT_MAX_FACTORS, _UNIT_MAX_DEPTH = 4, 12, 3


def _unit_syntax(text: str) -> str | None:
    """Why `text` is not a unit expression of the accepted grammar (None if it is).

    ``unit := factor ((* | / | space) factor)*``, ``factor := (name | ( unit ))
    [(** | ^) exponent]``, ``exponent := integer | ( integer )`` with
    |exponent| <= 4; at most 12 factors and 3 levels of parentheses. Exponent
    towers (``kg**9**9``) and numbers outside exponents are refused.
    """
    if len(text) > _UNIT_MAX_LEN:
        return f"too long ({len(text)} characters, at most {_UNIT_MAX_LEN})"
    toks, pos = [], 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _UNIT_TOKEN.match(text, pos)
        if not m or m.end() == pos:
            return f"unexpected character {text[pos:].strip()[:1]!r}"
        kind = m.lastgroup
        toks.append((kind, m.group(kind)))
        pos = m.end()
    i, depth, factors = 0, 0, 0

    def exponent():
        nonlocal i
        par = i < len(toks) and toks[i][0] == "lp"
        if par:
            i += 1
        if not (i < len(toks) and toks[i][0] == "num"):
            return "an exponent must be an integer"
        e = toks[i][1]
        i += 1
        if par:
            if not (i < len(toks) and toks[i][0] == "rp"):
                return "unbalanced parentheses in an exponent"
            i += 1
        try:
            ev = float(e)
        except ValueError:
            return f"bad exponent {e!r}"
        if ev != int(ev) or abs(ev) > _UNIT_MAX_EXP:
            return f"exponent too large: {e} (integers of magnitude at most {_UNIT_MAX_EXP})"
        if i < len(toks) and toks[i][0] == "pow":
            return "exponent too large: an exponent of an exponent is not allowed"
        return None

    def unit():
        nonlocal i, depth, factors
        first = True
        while True:
            if not first:
                if i >= len(toks) or toks[i][0] == "rp":
                    return None
                if toks[i][0] == "op":
                    i += 1
            first = False
            if i >= len(toks):
                return "expression ends with an operator"
            kind, val = toks[i]
            if kind == "name":
                i += 1
            elif kind == "lp":
                depth += 1
                if depth > _UNIT_MAX_DEPTH:
                    return f"parentheses nested more than {_UNIT_MAX_DEPTH} deep"
                i += 1
                why = unit()
                if why:
                    return why
                if not (i < len(toks) and toks[i][0] == "rp"):
                    return "unbalanced parentheses"
                depth -= 1
                i += 1
            else:
                return f"unexpected {val!r}"
            factors += 1
            if factors > _UNIT_MAX_FACTORS:
                return f"more than {_UNIT_MAX_FACTORS} factors"
            if i < len(toks) and toks[i][0] == "pow":
                i += 1
                why = exponent()
                if why:
                    return why

    why = unit()
    if why:
        return why
    if i != len(toks):
        return f"unexpected {toks[i][1]!r}"
    return None


def _dim_text(dim):
    return {"angle": "an angle (e.g. deg)", "angular rate": "an angular rate (e.g. deg/s)"}.get(
        dim, dim)


def _polynomial(v, key, fail):
    if _finite_number(v):
        return (float(v),)
    if isinstance(v, list):
        if not v:
            fail(key, "empty list; give a number or 1 to "
                 f"{MAX_POLY_TERMS} polynomial coefficients")
        if len(v) > MAX_POLY_TERMS:
            fail(key, f"polynomial of {len(v)} coefficients; at most {MAX_POLY_TERMS} "
                 "(cubic in alpha) are supported")
        for c in v:
            if not _finite_number(c):
                fail(key, f"coefficient {_short(c)!r} is not a finite number of reasonable "
                     "size")
        return tuple(float(c) for c in v)
    if isinstance(v, float):
        fail(key, f"must be finite, got {v}")
    if isinstance(v, int) and not isinstance(v, bool):
        fail(key, f"must be a finite number of reasonable size, got {_short(v)}")
    fail(key, f"must be a number or a list of numbers (polynomial in alpha), "
         f"not {type(v).__name__}")


def _warn_if_odd(ac: Aircraft, where: str):
    if ac.deriv("Cma", 0.0) >= 0:
        warnings.warn(f"{where}: aero.Cma = {ac.deriv('Cma', 0.0):.4g} >= 0: the aircraft is "
                      "statically unstable in pitch", AircraftWarning, stacklevel=3)
    if ac.deriv("Cnb", 0.0) <= 0:
        warnings.warn(f"{where}: aero.Cnb = {ac.deriv('Cnb', 0.0):.4g} <= 0: the aircraft is "
                      "directionally unstable", AircraftWarning, stacklevel=3)
    # The controls' signs (spiralctl's conventions: a negative elevator is the
    # nose-up pull, a positive aileron rolls right, a positive rudder yaws left).
    for name, bad, what in (("Cmde", lambda v: v >= 0, ">= 0: a pull (negative elevator) "
                             "pitches the nose down"),
                            ("Clda", lambda v: v <= 0, "<= 0: a positive aileron rolls left; "
                             "spiralctl's positive aileron rolls right"),
                            ("Cndr", lambda v: v >= 0, ">= 0: a positive rudder yaws right; "
                             "spiralctl's positive rudder yaws left")):
        v = float(ac.deriv(name, 0.0))
        if bad(v):
            warnings.warn(f"{where}: aero.{name} = {v:.4g} {what} (a sign error in the data?)",
                          AircraftWarning, stacklevel=3)
    # The damping derivatives: >= 0 is almost always a sign error in the data (a
    # negative Clp, Cmq, Cnr damps the rates); with one of them >= 0 the rate
    # grows on its own and a response can run away (the integrators then stop
    # at their step limits: numerical faults in a map, a failed response).
    alphas = np.linspace(0.0, max(ac.alpha_stall, 0.0), 16)
    for name, axis in (("Clp", "roll"), ("Cmq", "pitch"), ("Cnr", "yaw")):
        vals = np.asarray(ac.deriv(name, alphas), float)
        if np.any(vals >= 0):
            i = int(np.argmax(vals >= 0))
            warnings.warn(f"{where}: aero.{name} = {vals[i]:.4g} >= 0 at alpha = "
                          f"{math.degrees(alphas[i]):.3g} deg: no {axis} damping (a sign "
                          f"error in the data?)", AircraftWarning, stacklevel=3)
