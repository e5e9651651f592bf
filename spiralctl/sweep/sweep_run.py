"""A sweep from its options to its report (``spiralctl sweep``): :func:`sweep_spec` builds
the definition from ranges, :func:`sweep_run` runs it (:func:`spiralctl.sweep.executors.run_sweep`),
reads it back and summarises it (:func:`spiralctl.sweep.summary.sweep_summary`) into a
:class:`SweepRun`, whose ``to_dict()`` is the command's ``--json`` and ``to_text()`` its text.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..errors import InputError
from ..io.output import escape
from .variants import SweepSpec

__all__ = ["SWEEP_COLUMNS_PER_BLOCK", "SWEEP_MAX_COLUMNS", "SweepRun", "sweep_run", "sweep_spec"]


#: Most columns of the sweep's boundary table per block of text (wrapped beyond,
#: into blocks of equal size).
SWEEP_COLUMNS_PER_BLOCK = 13


#: At most this many gamma0 columns are printed; with more, an evenly spaced
#: subset (both ends included) is printed and the header says which.
SWEEP_MAX_COLUMNS = 26


def sweep_spec(aircraft, V: Sequence[float], phi, gamma, *, T: float = 20.0,
               criterion: str = "eq21", model: str = "constant-speed", alpha_stall=None,
               vary=None, monte_carlo: int | None = None, perturb: float | None = None,
               seed: int | None = None, chunk_size: int = 1024) -> SweepSpec:
    """The definition of a sweep from the ranges of its grid and of its variants.

    Its sizes (variants, cells, chunks) are checked from the range arithmetic alone,
    before any grid or variant is built.

    Parameters
    ----------
    aircraft : Aircraft
        The nominal aircraft.
    V : sequence of float
        Speeds [m/s], each once.
    phi, gamma : tuple of float
        ``(start, stop, step)`` of the banks and flight-path angles [deg]
        (:func:`spiralctl.maps.recovery.grid`).
    T : float
        Horizon of every cell [s].
    criterion : str
        ``"eq21"`` (default) or ``"sustained"``: the verdict of the ``class`` column.
    model : str
        ``"constant-speed"`` (default) or ``"speed-free"``.
    alpha_stall : float, optional
        Stall angle of attack [rad] (default: the aircraft's).
    vary : list of (str, tuple of float), optional
        Families, one derivative at a time: its name and the ``(start, stop, step)`` of
        its constant term [1/rad]; the nominal aircraft comes first.
    monte_carlo : int, optional
        Instead of `vary`: this many random aircraft
        (:func:`spiralctl.sweep.variants.variants_monte_carlo`).
    perturb, seed : float, int, optional
        The Monte Carlo draws' relative half-width (default 0.2) and seed (default 0).
    chunk_size : int
        Cells per chunk.

    Returns
    -------
    SweepSpec

    Raises
    ------
    InputError
        A range that is not one, a size above its limit (:mod:`spiralctl.validate`), a
        derivative varied twice, or a bad option of the variants or the criterion.
    """
    from ..maps.recovery import grid
    from ..validate import check_size, range_count
    from .variants import Variant, variants_monte_carlo, variants_vary

    mc = monte_carlo is not None
    if vary and mc:
        raise InputError("sweep: vary and monte_carlo exclude each other")
    try:
        # Sizes from the arithmetic alone, checked before anything is built.
        n_grid = len(V) * range_count(*phi) * range_count(*gamma)
        n_var = (1 + sum(range_count(*rg) for _name, rg in vary) if vary else
                 monte_carlo if mc and monte_carlo >= 1 else 1)
        check_size(n_var, "variants", "sweep variants")
        check_size(n_var * n_grid, "sweep_cells", f"sweep of {n_var} variant(s) x {n_grid} "
                                                  "cells")
        check_size(math.ceil(n_var * n_grid / chunk_size), "chunks",
                   f"sweep in chunks of {chunk_size} cells: chunks")
        phi_grid = grid(*phi)
        gamma_grid = grid(*gamma)
        values = [(name, grid(*rg)) for name, rg in (vary or [])]
    except InputError as e:
        raise InputError(f"sweep: {e}") from None
    if values:
        variants = [Variant("nominal")]
        seen = set()
        for name, vals in values:
            if name in seen:
                raise InputError(f"sweep: --vary {name} given twice")
            seen.add(name)
            variants += variants_vary(aircraft, name, vals)
    elif mc:
        variants = variants_monte_carlo(aircraft, monte_carlo, 0.2 if perturb is None else perturb,
                                        0 if seed is None else seed)
    else:
        variants = [Variant("nominal")]
    crit = {"T": T}
    if model != "constant-speed":
        crit["model"] = model
    if criterion != "eq21":  # (eq21 left implicit: the same definition as before)
        crit["criterion"] = criterion
    if alpha_stall is not None:
        crit["alpha_stall"] = alpha_stall
    return SweepSpec(aircraft, np.array(V), np.radians(phi_grid), np.radians(gamma_grid),
                     variants=variants, criterion=crit, chunk_size=chunk_size)


@dataclass
class SweepRun:
    """A sweep run (or resumed), read back and summarised (``spiralctl sweep``).

    Attributes
    ----------
    spec : SweepSpec
        Its definition.
    out : str
        The output directory.
    info : dict
        What :func:`spiralctl.sweep.executors.run_sweep` returned (chunks run, skipped).
    result : SweepResult
        Every cell, read back (:func:`spiralctl.sweep.store.load`).
    summary : dict
        :func:`spiralctl.sweep.summary.sweep_summary`.
    executor : str
        Where the chunks ran ("this process", "N local worker processes", "Dask cluster
        ADDRESS").
    seconds : float
        Wall time of the run [s] (not the reading back).
    """

    spec: SweepSpec
    out: str
    info: dict
    result: object
    summary: dict
    executor: str
    seconds: float

    def to_dict(self) -> dict:
        """Sizes, chunks, executor, time, counts per class and the summary: the JSON of
        ``sweep``."""
        spec, info = self.spec, self.info
        out = {"aircraft": spec.aircraft.name, "variants": len(spec.variants),
               "cells_per_variant": spec.n_grid, "cells": spec.n_cells,
               "chunks": spec.n_chunks, "chunk_size": spec.chunk_size,
               "chunks_run": info["chunks_run"], "chunks_skipped": info["chunks_skipped"],
               "executor": self.executor, "time_s": self.seconds,
               "counts": self.result.counts()}
        out.update(self.summary)
        return out

    def to_text(self) -> str:
        """The sizes and counts, then per speed the boundary table and the fractions
        recovered: the text of ``sweep``."""
        spec, info = self.spec, self.info
        lines = [f"sweep: {len(spec.variants)} variant(s) x {spec.n_grid} cells = "
                 f"{spec.n_cells} cells in {spec.n_chunks} chunks of <= {spec.chunk_size} "
                 f"({info['chunks_run']} run on {self.executor} in {self.seconds:.1f} s, "
                 f"{info['chunks_skipped']} already done) -> {escape(self.out)}",
                 "  classes: " + ", ".join(f"{k} {v}" for k, v in self.result.counts().items())]
        for d in self.summary["boundary"]:
            lines += _speed_lines(d, len(spec.variants))
        return "\n".join(lines)


def _cols9(values, spec=".4g"):
    return "".join(f"{v:>9{spec}}" if v is not None and math.isfinite(v) else f"{'-':>9}"
                   for v in values)


def _every_kth(m: int, most: int) -> list[int]:
    """Indices 0, k, 2k, ... and m - 1 of `m` columns, with at most about `most` of them;
    k divides m - 1 when a divisor is near, so that the columns stay evenly spaced."""
    k0 = -(-(m - 1) // (most - 1))
    k = next((k for k in range(k0, 2 * k0 + 1) if (m - 1) % k == 0), k0)
    return sorted(set(range(0, m, k)) | {m - 1})


def _speed_lines(d, nv):
    """The boundary table and the fractions recovered at one speed (an entry of the
    summary's ``boundary``), for `nv` variants."""
    V, g = d["V_m_s"], d["gamma0_deg"]
    m = len(g)
    if m <= SWEEP_MAX_COLUMNS:
        pick = list(range(m))
        which = f"all {m} gamma0 of the grid"
    else:
        pick = _every_kth(m, SWEEP_MAX_COLUMNS)
        k = pick[1] - pick[0]
        which = (f"{len(pick)} of the {m} gamma0 of the grid (one in {k}"
                 f"{'' if (m - 1) % k == 0 else ', and the last'}); --json gives all")
    labels = list(d["phi_b_deg"])
    rows = [(lab, [d["phi_b_deg"][lab][j] for j in pick], ".4g") for lab in
            (labels if nv <= 25 else [])]
    tail = ""
    for name, sl in d.get("slope_deg_per_unit", {}).items():
        rows.append((f"d phi_b/d {name}", [round(sl[j], 1) + 0.0 if math.isfinite(sl[j])
                                           else math.nan for j in pick], ".1f"))
        tail = ("; slopes in deg per 1/rad, least squares over the family, '-' if a "
                "member has none")
    for q, v in d.get("percentiles", {}).items():
        rows.append((f"percentile {q}", [v[j] for j in pick], ".4g"))
    w = max([len(r[0]) for r in rows] + [len("gamma0 [deg]")])
    lines = [f"  boundary of non-recovery phi_b [deg] at V = {V:g} m/s (smallest bank not "
             f"recovered; '-': none in the grid)", f"    ({which}{tail})"]
    nblk = -(-len(pick) // SWEEP_COLUMNS_PER_BLOCK)
    step = -(-len(pick) // nblk)
    for b in range(0, len(pick), step):
        cols = slice(b, b + step)
        lines.append(f"    {'gamma0 [deg]':<{w}}" + _cols9([g[j] for j in pick[cols]]))
        for label, vals, fmt in rows:
            lines.append(f"    {label:<{w}}" + _cols9(vals[cols], fmt))
    f = d["fraction_recovered"]
    lines.append(f"  fraction recovered at V = {V:g} m/s (of the cells with a trim and a verdict): "
                 f"{f['all']:.4f} over all variants; per variant min {f['min']:.4f}, median "
                 f"{f['median']:.4f}, max {f['max']:.4f}")
    return lines


def sweep_run(aircraft, V: Sequence[float], phi, gamma, out, *, T: float = 20.0,
              criterion: str = "eq21", model: str = "constant-speed", alpha_stall=None,
              vary=None, monte_carlo: int | None = None, perturb: float | None = None,
              seed: int | None = None, chunk_size: int = 1024, workers: int = 0,
              scheduler: str | None = None, resume: bool = False,
              progress: Callable[[int, int], None] | None = None,
              connect_timeout: float = 10.0) -> SweepRun:
    """Run (or resume) the sweep of :func:`sweep_spec` into `out`, read it back and
    summarise it.

    Parameters
    ----------
    aircraft, V, phi, gamma
        As :func:`sweep_spec`.
    out : path
        Output directory (:func:`spiralctl.sweep.executors.run_sweep`).
    T, criterion, model, alpha_stall, vary, monte_carlo, perturb, seed, chunk_size
        As :func:`sweep_spec`.
    workers, scheduler, resume, connect_timeout
        As :func:`spiralctl.sweep.executors.run_sweep`.
    progress : callable, optional
        Called with the cells done now and the sweep's cells in all (first the cells
        already done, 0 unless resuming, then those of each chunk as it finishes).

    Returns
    -------
    SweepRun
    """
    from .executors import run_sweep
    from .store import load
    from .summary import sweep_summary

    spec = sweep_spec(aircraft, V, phi, gamma, T=T, criterion=criterion, model=model,
                      alpha_stall=alpha_stall, vary=vary, monte_carlo=monte_carlo,
                      perturb=perturb, seed=seed, chunk_size=chunk_size)
    t0 = time.perf_counter()
    info = run_sweep(spec, out, workers=workers, scheduler=scheduler, resume=resume,
                     progress=None if progress is None else
                     (lambda n: progress(n, spec.n_cells)),
                     connect_timeout=connect_timeout)
    wall = time.perf_counter() - t0
    res = load(out)
    executor = (f"Dask cluster {scheduler}" if scheduler is not None else
                f"{workers} local worker processes" if workers else "this process")
    summary = sweep_summary(res, spec, [name for name, _rg in vary or ()])
    return SweepRun(spec, str(out), info, res, summary, executor, wall)
