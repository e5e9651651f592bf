"""Bounds and checks shared by the command line and the Python API.

Every size a request implies (grid points, cells, variants, chunks, output
samples, the horizon, file bytes) is computed from the request and checked
against :data:`LIMITS` *before* anything is allocated, so that a small input
cannot ask for gigabytes or hours. The limits are generous for the analyses
of the paper and documented in ``docs/errors.rst``; each can be raised, for
one call or one command, with :func:`raised` (at the command line:
``--limit NAME=VALUE``). The same functions check the values the command
line refuses (angles in radians, tolerances, finite numbers), so that the
API refuses what the CLI refuses.

Each check raises :class:`spiralctl.errors.InputError` with a one-line
message naming the value, the limit and how to raise it.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import numbers
from typing import Iterator

import numpy as np

from .errors import InputError

__all__ = [
    "LIMITS",
    "LIMIT_HELP",
    "limit",
    "raised",
    "check_size",
    "range_count",
    "check_horizon",
    "T_MIN",
    "check_finite",
    "check_angle",
    "check_tolerance",
    "TOL_MAX",
    "real",
    "positive",
    "tolerance",
    "integer",
    "flag",
    "choice",
    "instance",
    "reals",
    "cells",
    "triple",
]

#: The shortest horizon T of a response, a map or a sweep [s], the one lower bound of
#: every command and function. 0.1 s is five output samples at the command line's
#: 0.02 s, and under a tenth of the fastest motion the recovery involves (the
#: short-period mode of a light aircraft, 1 to 3 s): within it an elevator step
#: has barely moved alpha and gamma has not yet turned, so no run can meet Eq. (21)
#: and every one would be classed not recovered. A shorter T is a slip of units
#: (milliseconds for seconds), refused rather than answered.
T_MIN = 0.1

#: Default limits. Raise one with ``raised(NAME=value)`` or ``--limit NAME=VALUE``.
LIMITS = {
    "grid_points": 1_000_000,
    "cells": 20_000,
    "hq_cells": 2_000,
    "sweep_cells": 1_000_000,
    "variants": 10_000,
    "chunks": 20_000,
    "samples": 1_000_000,
    "horizon": 600.0,
    "evaluations": 100_000,
    "file_bytes": 1 << 20,
    "workers": 256,
    "scheduler_timeout": 600.0,
}

#: What each limit bounds (for the docs and ``--help``).
LIMIT_HELP = {
    "grid_points": "points of one range start:stop:step (one axis of a map or a --vary family)",
    "cells": "cells of one map (V x phi0 x gamma0); '--limit cells=N' raises it",
    "hq_cells": "cells of one handling-qualities grid (hq: V x phi0)",
    "sweep_cells": "cells of one sweep (variants x V x phi0 x gamma0)",
    "variants": "aircraft variants of one sweep (Monte Carlo draws or family members)",
    "chunks": "chunks (part files) of one sweep",
    "samples": "output samples of one response (horizon T / sample interval dt + 1)",
    "horizon": "horizon T of one response or of the runs of a map [s]",
    "evaluations": "right-hand-side evaluations of one response (simulate, recover, "
                   "compare-linear): a response that runs away stops there, failed",
    "file_bytes": "bytes of an aircraft data file",
    "workers": "local worker processes of one sweep (--workers)",
    "scheduler_timeout": "seconds to wait for a Dask scheduler [s] (--scheduler-timeout)",
}

#: Largest trim tolerance accepted (max abs residual of the 7 trim equations).
TOL_MAX = 1e-6

_OVERRIDES: contextvars.ContextVar[dict] = contextvars.ContextVar("spiralctl_limits",
                                                                 default={})


def limit(name: str) -> float:
    """The limit `name` in force (a default of :data:`LIMITS`, or raised)."""
    return _OVERRIDES.get().get(name, LIMITS[name])


@contextlib.contextmanager
def raised(**limits) -> Iterator[None]:
    """Context in which some limits of :data:`LIMITS` take other values.

    Examples
    --------
    >>> with raised(horizon=3600):
    ...     limit("horizon")
    3600
    """
    for k, v in limits.items():
        if k not in LIMITS:
            raise InputError(f"unknown limit {k!r} (one of {', '.join(LIMITS)})")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 \
                or (isinstance(v, float) and not math.isfinite(v)):
            raise InputError(f"limit {k} must be a number > 0, got {v!r}")
    token = _OVERRIDES.set({**_OVERRIDES.get(), **limits})
    try:
        yield
    finally:
        _OVERRIDES.reset(token)


def _how(name: str) -> str:
    return f"raise it with --limit {name}=N (Python: spiralctl.validate.raised({name}=N))"


def check_size(n: float, name: str, what: str | None = None) -> int:
    """Refuse a size above the limit `name`; returns it as an int.

    `n` may be a float (e.g. a count computed from a range) and is checked
    before any conversion, so an astronomically large count is refused, not
    overflowed.
    """
    lim = limit(name)
    if not n <= lim:  # also NaN
        shown = f"{n:.4g}" if isinstance(n, float) else f"{n}"
        raise InputError(f"{what or LIMIT_HELP[name]}: {shown} is more than the limit of "
                         f"{lim:g}; {_how(name)}")
    return int(n)


def range_count(start: float, stop: float, step: float) -> int:
    """Points of the range start, start + step, ..., stop (as :func:`spiralctl.maps.recovery.grid`).

    Computed from the arithmetic alone and checked against the limit
    ``grid_points`` before the grid is built.

    Raises
    ------
    InputError
        Non-finite bound, step <= 0, reversed range, or too many points.
    """
    for nm, v in (("start", start), ("stop", stop), ("step", step)):
        if not math.isfinite(v):
            raise InputError(f"range {nm} must be a finite number, got {v}")
    if not step > 0:
        raise InputError(f"range step must be > 0, got {step:g}")
    if stop < start:
        raise InputError(f"range {start:g}:{stop:g}:{step:g} is reversed (stop < start)")
    q = (stop - start) / step + 1e-9  # may be inf (a step of 1e-300): refused, not floored
    what = f"range {start:g}:{stop:g}:{step:g} has too many points"
    check_size(q + 1.0, "grid_points", what)
    return check_size(math.floor(q) + 1.0, "grid_points", what)


def check_horizon(T: float, dt: float | None = None) -> int:
    """Check a response's horizon `T` [s] and sample interval `dt` [s]; the sample count.

    Without `dt` (the runs of a map, which keep no samples), the horizon only;
    the count is then 0.

    Raises
    ------
    InputError
        Not finite, T below :data:`T_MIN`, not 0 < dt <= T, T above the limit ``horizon``, or more
        output samples than the limit ``samples``.
    """
    for nm, v in (("horizon T", T), ("output interval dt", dt)):
        if isinstance(v, (bool, np.bool_)):  # not a number here (True is not 1 s)
            raise InputError(f"{nm} must be a finite number > 0 s, got {v!r} (bool)")
    if not (isinstance(T, (int, float, np.floating, np.integer)) and math.isfinite(T)
            and T >= T_MIN):
        raise InputError(f"horizon T must be a finite number of at least {T_MIN:g} s "
                         f"(spiralctl.validate.T_MIN), got {T}")
    if dt is not None and not (isinstance(dt, (int, float, np.floating, np.integer))
                               and math.isfinite(dt) and 0 < dt <= T):
        raise InputError(f"output interval dt must be in (0, T], got {dt}")
    lim = limit("horizon")
    if T > lim:
        raise InputError(f"horizon T = {T:g} s is more than the limit of {lim:g} s; "
                         f"{_how('horizon')}")
    if dt is None:
        return 0
    what = f"T = {T:g} s at dt = {dt:g} s gives too many output samples"
    check_size(T / dt + 1.0, "samples", what)  # T / dt may be inf: refused, not floored
    return check_size(math.floor(T / dt) + 1.0, "samples", what)


def check_finite(value, name: str) -> float:
    """A finite real number (not bool, NaN or inf), as float."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a number, got {type(value).__name__}")
    try:
        v = float(value)
    except OverflowError:
        raise InputError(f"{name} is too large") from None
    if not math.isfinite(v):
        raise InputError(f"{name} must be a finite number, got {v}")
    return v


def check_angle(value, name: str, lo: float = -math.pi / 2, hi: float = math.pi / 2,
                *, closed: bool = False) -> float:
    """A finite angle [rad] within (lo, hi) (or [lo, hi] if `closed`); the message in deg.

    An angle given in degrees where radians are expected (e.g. -5 for a
    -5 deg elevator step) is out of range and refused this way.
    """
    v = check_finite(value, name)
    ok = lo <= v <= hi if closed else lo < v < hi
    if not ok:
        b = "[]" if closed else "()"
        raise InputError(f"{name} must be within {b[0]}{math.degrees(lo):g}, "
                         f"{math.degrees(hi):g}{b[1]} deg (radians in the Python API), got "
                         f"{v:g} rad = {math.degrees(v):g} deg")
    return v


def check_tolerance(tol, name: str = "tol", hi: float = TOL_MAX) -> float:
    """A tolerance in (0, hi]."""
    v = check_finite(tol, name)
    if not 0 < v <= hi:
        raise InputError(f"{name} must be in (0, {hi:g}], got {v:g}")
    return v


# -- The checks at the top of each public function --------------------------------------
#
# One mechanism for the Python API: each public function checks its arguments
# with these, first thing, so that a wrong type or a bad value is refused with an
# InputError naming the argument and the value ("rtol must be a finite number in
# (0, 1), got nan"), before any work. bool is not a number here (True for a
# horizon is a mistake, not 1 s), nor is a complex, a string or None.


def _shown(value) -> str:
    """The bad value for a message: short, with its type when it is not a number."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        try:
            v = float(value)
            return repr(v) if v == 0 else f"{v:g}"  # -0.0 shown as such
        except OverflowError:
            return "a number too large for a float"
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{text} ({type(value).__name__})"


def _interval(lo, hi, lo_open: bool, hi_open: bool) -> str:
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" {'>' if lo_open else '>='} {lo:g}"
    if lo is None:
        return f" {'<' if hi_open else '<='} {hi:g}"
    return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def _as_real(value):
    """`value` as a float, or None if it is not a real number (bool, str, complex, ...)."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "fiu":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None
    try:
        return float(value)
    except (OverflowError, ValueError, TypeError):
        return math.inf if value > 0 else -math.inf


def real(value, name: str, *, lo: float | None = None, hi: float | None = None,
         lo_open: bool = False, hi_open: bool = False, finite: bool = True,
         nan: bool = False, unit: str = "") -> float:
    """`value` as a float: a real number (not bool, str, complex, None, a list...),
    finite unless ``finite=False`` (then +-inf pass; NaN only with ``nan=True``), within
    [lo, hi] (open ends by `lo_open`, `hi_open`).

    Raises
    ------
    InputError
        Naming the argument, what it must be and the value, e.g. ``rtol must be
        a finite number in (0, 1), got nan``.
    """
    v = _as_real(value)
    if nan and v is not None and math.isnan(v):
        return v
    ok = v is not None and not (finite and not math.isfinite(v)) and not math.isnan(v)
    if ok and lo is not None:
        ok = v > lo if lo_open else v >= lo
    if ok and hi is not None:
        ok = v < hi if hi_open else v <= hi
    if not ok:
        u = f" {unit}" if unit else ""
        raise InputError(f"{name} must be a {'finite ' if finite else ''}number"
                         f"{_interval(lo, hi, lo_open, hi_open)}{u}, got {_shown(value)}")
    return v


def positive(value, name: str, *, hi: float | None = None, unit: str = "") -> float:
    """A finite real number > 0 (and <= `hi`), as float."""
    return real(value, name, lo=0.0, lo_open=True, hi=hi, unit=unit)


def tolerance(value, name: str, hi: float = 1.0) -> float:
    """An integration tolerance (rtol, atol): a finite number in (0, hi).

    NaN, inf, 0 and -0.0 are refused: with them an adaptive step size never
    satisfies its error test, or always does, and the integration hangs.
    """
    return real(value, name, lo=0.0, lo_open=True, hi=hi, hi_open=True)


def integer(value, name: str, *, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (int or numpy integer, not bool nor a float), within [lo, hi]."""
    ok = isinstance(value, (numbers.Integral, np.integer)) and not isinstance(value, (bool,
                                                                                     np.bool_))
    if ok:
        value = int(value)
        ok = (lo is None or value >= lo) and (hi is None or value <= hi)
    if not ok:
        raise InputError(f"{name} must be an integer{_interval(lo, hi, False, False)}, "
                         f"got {_shown(value)}")
    return value


def flag(value, name: str) -> bool:
    """A bool (or numpy bool): a flag is not a number nor a string ("no" is true)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name} must be True or False, got {_shown(value)}")
    return bool(value)


def choice(value, name: str, options) -> str:
    """One of the strings `options`."""
    options = tuple(options)
    if not isinstance(value, str) or value not in options:
        raise InputError(f"{name} must be one of {', '.join(map(repr, options))}, "
                         f"got {_shown(value)}")
    return value


def instance(value, name: str, cls, what: str | None = None):
    """`value` itself if it is an instance of `cls` (a class or a tuple of them)."""
    if not isinstance(value, cls):
        if what is None:
            classes = cls if isinstance(cls, tuple) else (cls,)
            what = " or ".join(("an " if c.__name__[0] in "AEIOU" else "a ") + c.__name__
                               for c in classes)
        raise InputError(f"{name} must be {what}, got {_shown(value)}")
    return value


def reals(value, name: str, *, lo: float | None = None, hi: float | None = None,
          lo_open: bool = False, hi_open: bool = False, ndim: int | None = None,
          size: int | None = None, empty: bool = False, finite: bool = True,
          unit: str = "") -> np.ndarray:
    """`value` as a float array: real numbers (a number, a list or an array of them;
    no bool, complex, str or object element), finite (unless ``finite=False``: then
    the caller checks the values), within [lo, hi], of `ndim` dimensions and `size`
    elements if given, not empty unless `empty`.
    """
    u = f" {unit}" if unit else ""
    what = (f"{name} must be a finite number or an array of them"
            f"{_interval(lo, hi, lo_open, hi_open)}{u}")
    if isinstance(value, (str, bytes, dict, set)) or value is None:
        raise InputError(f"{what}, got {_shown(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError, OverflowError):  # ragged nesting, ...
        raise InputError(f"{what}, got {_shown(value)}") from None
    if arr.dtype.kind not in "fiu":  # bool, complex, str, object
        shown = _shown(value) if arr.ndim == 0 else f"an array of {arr.dtype} {_shown(value)}"
        raise InputError(f"{what}, got {shown}")
    if ndim is not None and arr.ndim != ndim:
        raise InputError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if size is not None and arr.size != size:
        raise InputError(f"{name} must have {size} element(s), got {arr.size}")
    if arr.size == 0 and not empty:
        raise InputError(f"{name} must not be empty")
    with np.errstate(over="ignore"):
        arr = arr.astype(float)
    if not finite:
        return arr
    bad = ~np.isfinite(arr)
    if lo is not None:
        bad |= ~(arr > lo) if lo_open else ~(arr >= lo)
    if hi is not None:
        bad |= ~(arr < hi) if hi_open else ~(arr <= hi)
    if bad.any():
        raise InputError(f"{what}, got {arr[bad].flat[0]:g}")
    return arr


def cells(V, phi, gamma) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The conditions of n cells as flat float arrays of one size (broadcast), checked:
    real numbers (a wrong type, a ragged list or arrays that do not broadcast are an
    InputError naming the argument; the ranges are the trim's to check)."""
    arrs = [np.atleast_1d(reals(a, nm, empty=True)) for nm, a in
            (("V", V), ("phi", phi), ("gamma", gamma))]
    try:
        arrs = np.broadcast_arrays(*arrs)
    except ValueError:
        raise InputError(f"V, phi, gamma must broadcast to one shape, got shapes "
                         f"{', '.join(str(a.shape) for a in arrs)}") from None
    return tuple(np.array(a, float).ravel() for a in arrs)


def triple(value, name: str) -> tuple[float, float, float]:
    """A range (start, stop, step) of three finite numbers, as floats (its points are
    :func:`range_count`'s to check)."""
    if not (isinstance(value, (tuple, list)) and len(value) == 3):
        raise InputError(f"{name} must be (start, stop, step), got {_shown(value)}")
    return tuple(real(v, f"{name} {k}") for v, k in zip(value, ("start", "stop", "step")))
