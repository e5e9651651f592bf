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
    "check_finite",
    "check_angle",
    "check_tolerance",
    "TOL_MAX",
]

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
        Not finite, not 0 < dt <= T, T above the limit ``horizon``, or more
        output samples than the limit ``samples``.
    """
    if not (isinstance(T, (int, float, np.floating, np.integer)) and math.isfinite(T) and T > 0):
        raise InputError(f"horizon T must be a finite number > 0 s, got {T}")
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
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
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
