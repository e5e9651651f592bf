"""A sweep's definition: the aircraft variants (a family in one derivative, Monte
Carlo draws) times a grid of gliding turns (:class:`SweepSpec`), and one chunk
of it classified (:func:`chunk_table`, :func:`chunk_rows`: pure, on any worker).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from ..aircraft.aircraft_file import AERO_NAMES, Aircraft, PARAM_NAMES, parse_coefficients
from ..errors import InputError
from ..io.output import escape

__all__ = [
    "Variant",
    "SweepSpec",
    "variants_vary",
    "variants_monte_carlo",
    "chunk_table",
    "COLUMNS",
    "chunk_rows",
    "FORMAT",
]


#: Columns of every part file, in order (angles in degrees, as ``spiralctl map --out``).
COLUMNS = ("cell", "variant", "label", "V_m_s", "phi0_deg", "gamma0_deg", "class", "step_deg",
           "t_star_s", "height_lost_m", "gamma_min_deg", "stall_step_deg", "reason")


#: Format of the manifest (2: with the SHA-256 and row count of every part).
FORMAT = "spiralctl-sweep-2"


#: Reason the engine gives a batched cell whose trim did not converge.
_NO_FALLBACK = "no continuation fallback"


@dataclass(frozen=True)
class Variant:
    """One aircraft of a sweep: a label and the derivatives it replaces.

    Attributes
    ----------
    label : str
        E.g. ``"Cnb=0.065"`` or ``"mc-0012"``.
    overrides : tuple of (str, tuple of float)
        Derivatives replaced: name and polynomial coefficients in alpha
        (lowest order first) [1/rad, 1/rad^2, ...].
    """

    label: str
    overrides: tuple = ()

    def __post_init__(self):
        # The checks of a data file's derivatives: finite, 1..4 coefficients, plausible.
        ov = []
        for item in self.overrides:
            try:
                name, coeffs = item
            except (TypeError, ValueError):
                raise InputError(f"variant {self.label!r}: an override must be (name, "
                                 "coefficients)") from None
            if name not in AERO_NAMES:
                raise InputError(f"variant {self.label!r}: unknown derivative {name!r}")
            ov.append((name, parse_coefficients(coeffs, f"variant {self.label}: aero.{name}")))
        object.__setattr__(self, "overrides", tuple(ov))

    def apply(self, aircraft: Aircraft) -> Aircraft:
        """The aircraft with this variant's derivatives."""
        return aircraft.with_derivatives(**dict(self.overrides)) if self.overrides else aircraft


def variants_vary(aircraft: Aircraft, name: str, values: Iterable[float]) -> list[Variant]:
    """A family: the constant term of derivative `name` set to each of `values`.

    Higher polynomial coefficients of the derivative (its alpha dependence)
    are kept. The values are in the derivative's own unit [1/rad].

    Raises
    ------
    InputError
        Unknown derivative, or no value.
    """
    from ..validate import instance, reals

    instance(aircraft, "aircraft", Aircraft)
    if not isinstance(name, str) or name not in AERO_NAMES:
        raise InputError(f"--vary: unknown derivative {name!r} (one of {', '.join(AERO_NAMES)})")
    from ..validate import check_size

    values = reals(values, f"--vary {name}: values", empty=True, finite=False).ravel()
    if not values.size:
        raise InputError(f"--vary {name}: no values")
    check_size(values.size, "variants", f"--vary {name}: variants")
    values = [float(v) for v in values]
    base = tuple(aircraft.aero[name])
    return [Variant(f"{name}={v:.6g}", ((name, (v,) + base[1:]),)) for v in values]


def variants_monte_carlo(aircraft: Aircraft, n: int, perturb: float, seed: int,
                         names: Sequence[str] | None = None) -> list[Variant]:
    """`n` random aircraft: each derivative scaled by a factor 1 + U(-perturb, perturb).

    One factor per derivative and draw, applied to all its polynomial
    coefficients; a derivative that is zero stays zero. The draws come from
    ``numpy.random.default_rng(seed)`` in variant order, so they are
    reproducible and the first k draws of a larger sweep are the k draws of
    a smaller one.

    Parameters
    ----------
    aircraft : Aircraft
    n : int
        Number of draws (>= 1).
    perturb : float
        Half-width of the relative perturbation, in [0, 1) [-].
    seed : int
        Seed of the generator.
    names : sequence of str, optional
        Derivatives perturbed (default: all of :data:`spiralctl.aircraft.aircraft_file.AERO_NAMES`).
    """
    from ..validate import instance, real

    instance(aircraft, "aircraft", Aircraft)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"--monte-carlo must be an integer >= 1, got {n!r}")
    real(perturb, "--perturb", finite=False, nan=True)  # a number (its range below)
    if names is not None and (not isinstance(names, (list, tuple))
                              or not all(isinstance(k, str) for k in names)):
        raise InputError(f"names must be a list of derivative names or None, got {names!r}")
    from ..validate import check_size

    check_size(n, "variants", "--monte-carlo: variants")
    if not (math.isfinite(perturb) and 0 <= perturb < 1):
        raise InputError(f"--perturb must be in [0, 1), got {perturb:g}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"--seed must be an integer >= 0, got {seed!r}")
    names = list(names or AERO_NAMES)
    for k in names:
        if k not in AERO_NAMES:
            raise InputError(f"unknown derivative {k!r}")
    rng = np.random.default_rng(seed)
    out = []
    for i in range(int(n)):
        f = 1 + rng.uniform(-perturb, perturb, len(names))
        out.append(Variant(f"mc-{i:04d}", tuple(
            (k, tuple(float(c * fk) for c in aircraft.aero[k])) for k, fk in zip(names, f))))
    return out


@dataclass(frozen=True)
class SweepSpec:
    """Definition of a sweep: what the manifest pins.

    Attributes
    ----------
    aircraft : Aircraft
        The nominal aircraft (its limits hold for every variant).
    V, phi, gamma : ndarray, shape (nV,), (nphi,), (ngamma,)
        Grid axes: speed [m/s], bank [rad], flight-path angle [rad].
    variants : tuple of Variant
    criterion : dict
        Keyword arguments of :func:`spiralctl.maps.recovery.classify_cells`
        (``T`` [s], ``alpha_stall`` [rad]).
    chunk_size : int
        Cells per chunk.
    """

    aircraft: Aircraft
    V: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    variants: tuple = (Variant("nominal"),)
    criterion: dict = field(default_factory=dict)
    chunk_size: int = 1024

    def __post_init__(self):
        from ..validate import instance, reals

        instance(self.aircraft, "aircraft", Aircraft)
        if isinstance(self.variants, (str, bytes, dict)) or not hasattr(self.variants,
                                                                        "__iter__"):
            raise InputError(f"variants must be a list of Variant, got "
                             f"{type(self.variants).__name__}")
        if not all(isinstance(v, Variant) for v in self.variants):
            raise InputError("variants must be a list of Variant (variants_vary(), "
                             "variants_monte_carlo())")
        instance(self.criterion, "criterion", dict,
                 "a dict of keyword arguments of classify_cells (T, alpha_stall, ...)")
        for k in ("V", "phi", "gamma"):
            a = np.atleast_1d(reals(getattr(self, k), k, empty=True)).ravel()
            if a.size == 0:
                raise InputError(f"sweep grid: no {k} values")
            object.__setattr__(self, k, a)
        object.__setattr__(self, "variants", tuple(self.variants))
        if not self.variants:
            raise InputError("sweep: no variants")
        if isinstance(self.chunk_size, bool) or not isinstance(self.chunk_size, (int, np.integer)) \
                or self.chunk_size < 1:
            raise InputError(f"--chunk-size must be an integer >= 1, got {self.chunk_size}")
        object.__setattr__(self, "chunk_size", int(self.chunk_size))
        from ..validate import check_horizon, check_size

        if "T" in self.criterion:  # the horizon within its limit, before the store is made
            check_horizon(self.criterion["T"])
        self._check_criterion()
        check_size(len(self.variants), "variants", "sweep variants")
        for v in self.variants:  # each variant is a physical aircraft, checked before any work
            try:
                v.apply(self.aircraft)
            except InputError as e:
                raise InputError(f"variant {escape(v.label)}: {e}") from None
        check_size(self.n_cells, "sweep_cells", f"sweep of {len(self.variants)} variant(s) x "
                                                f"{self.n_grid} cells")
        check_size(self.n_chunks, "chunks", f"sweep in chunks of {self.chunk_size} cells: "
                                            "chunks")

    def _check_criterion(self) -> None:
        """The criterion's options, checked as classify_cells checks them (on no cells)."""
        import inspect

        from ..maps.recovery import classify_cells

        known = [k for k, p in inspect.signature(classify_cells).parameters.items()
                 if p.kind is p.KEYWORD_ONLY and k != "params"]
        for k in self.criterion:
            if k not in known:
                raise InputError(f"criterion: unknown option {k!r} (one of {', '.join(known)})")
        empty = np.zeros(0)
        classify_cells(self.aircraft, empty, empty, empty, **self.criterion)

    @property
    def n_grid(self) -> int:
        """Cells of one variant."""
        return self.V.size * self.phi.size * self.gamma.size

    @property
    def n_cells(self) -> int:
        """All cells."""
        return self.n_grid * len(self.variants)

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.n_cells / self.chunk_size)

    def chunk_cells(self, k: int) -> range:
        """Cell numbers of chunk `k`."""
        return range(k * self.chunk_size, min((k + 1) * self.chunk_size, self.n_cells))

    def cell_conditions(self, cells) -> tuple[np.ndarray, ...]:
        """(variant index, V [m/s], phi [rad], gamma [rad]) of cell numbers `cells`."""
        cells = np.asarray(cells, int)
        vi, g = np.divmod(cells, self.n_grid)
        iv, rest = np.divmod(g, self.phi.size * self.gamma.size)
        ip, ig = np.divmod(rest, self.gamma.size)
        return vi, self.V[iv], self.phi[ip], self.gamma[ig]

    def definition(self) -> dict:
        """JSON-able definition (floats as exact repr strings)."""
        ac = self.aircraft
        r = lambda v: repr(float(v))  # noqa: E731
        return {
            "aircraft": {"name": ac.name,
                         "params": {n: r(v) for n, v in zip(PARAM_NAMES,
                                                            ac.param_vector())},
                         "limits": {k: r(getattr(ac, k)) for k in (
                             "alpha_stall", "delta_e_min", "delta_e_max", "delta_a_max",
                             "delta_r_max")}},
            "grid": {k: [r(v) for v in getattr(self, k)] for k in ("V", "phi", "gamma")},
            "variants": [[v.label, [[k, [r(c) for c in cs]] for k, cs in v.overrides]]
                         for v in self.variants],
            "criterion": {k: (v if isinstance(v, str) else r(v))
                          for k, v in sorted(self.criterion.items())},
            "chunk_size": self.chunk_size,
        }

    def manifest(self) -> dict:
        """The definition with its SHA-256 (identifies the sweep for resume)."""
        body = self.definition()
        digest = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()
        return {"format": FORMAT, "sha256": digest, "n_cells": self.n_cells,
                "n_chunks": self.n_chunks, "columns": list(COLUMNS), "definition": body}


def chunk_table(spec: SweepSpec, k: int):
    """Classify the cells of chunk `k` in one batched call of the map engine.

    Returns
    -------
    cells : ndarray of int, shape (n,)
        Cell numbers.
    variant : ndarray of int, shape (n,)
        Variant index of each cell.
    table : spiralctl.maps.recovery.CellTable
    """
    from ..maps.recovery import CellTable, classify_cells

    cells = np.fromiter(spec.chunk_cells(k), int)
    vi, V, phi, gamma = spec.cell_conditions(cells)
    used = np.unique(vi)
    acs = {int(i): spec.variants[i].apply(spec.aircraft) for i in used}
    pv = {i: a.param_vector() for i, a in acs.items()}
    P = np.stack([pv[int(i)] for i in vi], axis=1)
    tab = classify_cells(spec.aircraft, V, phi, gamma, params=P, **spec.criterion)
    redo = np.flatnonzero([_NO_FALLBACK in str(s) for s in tab.reason])
    if redo.size:
        # Trims that did not converge from the batched start: each cell again with
        # its own aircraft, which gives it trim()'s continuation fallback.
        parts = {}
        for i in np.unique(vi[redo]):
            sel = redo[vi[redo] == i]
            parts[int(i)] = (sel, classify_cells(acs[int(i)], V[sel], phi[sel], gamma[sel],
                                                 **spec.criterion))
        cols = {f: getattr(tab, f).copy() for f in _TABLE_FIELDS}
        for sel, t in parts.values():
            for f in _TABLE_FIELDS:
                cols[f][sel] = getattr(t, f)
        tab = CellTable(**cols, T=tab.T, alpha_stall=tab.alpha_stall)
    return cells, vi, tab


_TABLE_FIELDS = ("V", "phi", "gamma", "classification", "step", "stall_step", "t_recovery",
                 "gamma_min", "height_lost", "reason")


def chunk_rows(spec: SweepSpec, k: int) -> list[list[str]]:
    """The rows (strings, :data:`COLUMNS`) of chunk `k`'s part file."""
    cells, vi, t = chunk_table(spec, k)
    deg = math.degrees
    rows = []
    for j in range(cells.size):
        rows.append([str(cells[j]), str(vi[j]), spec.variants[vi[j]].label, _fmt(t.V[j]),
                     _fmt(deg(t.phi[j])), _fmt(deg(t.gamma[j])), t.classification[j],
                     _fmt(deg(t.step[j])), _fmt(t.t_recovery[j]), _fmt(t.height_lost[j]),
                     _fmt(deg(t.gamma_min[j])), _fmt(deg(t.stall_step[j])),
                     " ".join(str(t.reason[j]).split())])
    return rows


def _fmt(v) -> str:
    v = float(v)
    return repr(v) if math.isfinite(v) else ""  # repr: the float round-trips exactly
