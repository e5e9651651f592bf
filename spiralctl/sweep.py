"""Sweeps that outgrow one map: chunks, executors, resumable results, sensitivity.

A sweep is a list of aircraft *variants* (the shipped aircraft, a family in
one derivative such as ``Cnb = 0.04 ... 0.09``, or Monte Carlo draws with
every derivative perturbed) times a grid of gliding turns (V, phi0, gamma0).
It is cut into chunks of cells of one variant; each chunk is classified by
the map engine (:func:`spiralctl.recovery.classify_cells`) on an executor:

- in-process (the default),
- a local process pool (``workers=N``),
- a Dask distributed cluster (``scheduler="tcp://HOST:PORT"``, the optional
  extra ``spiralctl[distributed]``); Dask re-runs the chunk of a worker that
  dies.

Results are written chunk by chunk, as they finish, as CSV part files in
the output directory (``parts/part-000012.csv``, each written to a
temporary name and renamed, so a part is either whole or absent), next to
a ``manifest.json`` that pins the sweep's definition. ``resume=True``
continues an interrupted sweep: the finished parts are kept, the missing
ones computed, none twice. :func:`combine` reads the parts back in cell
order. Every chunk is a pure function of the manifest, so the result is the
same cell for cell whichever executor runs it.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from .aircraft import AERO_NAMES, Aircraft
from .errors import InputError

__all__ = [
    "Variant",
    "SweepSpec",
    "variants_vary",
    "variants_monte_carlo",
    "run_sweep",
    "combine",
    "chunk_rows",
    "boundary",
    "COLUMNS",
]

#: Columns of every part file, in order.
COLUMNS = ("cell", "variant", "label", "V", "phi0_deg", "gamma0_deg", "class", "step_deg",
           "t_star", "height_lost_m", "gamma_min_deg")


@dataclass(frozen=True)
class Variant:
    """One aircraft of a sweep: a label and the derivatives it changes.

    Attributes
    ----------
    label : str
        E.g. ``"Cnb=0.065"`` or ``"mc-0012"``.
    overrides : dict of str to tuple of float
        Derivatives replaced (polynomial coefficients in alpha).
    """

    label: str
    overrides: dict = field(default_factory=dict)

    def apply(self, aircraft: Aircraft) -> Aircraft:
        return aircraft.with_derivatives(**self.overrides) if self.overrides else aircraft


def variants_vary(aircraft: Aircraft, name: str, values: Iterable[float]) -> list[Variant]:
    """A family: derivative `name` set to each of `values` (its constant term).

    Higher polynomial coefficients of the derivative are kept.
    """
    if name not in AERO_NAMES:
        raise InputError(f"--vary: unknown derivative {name!r} (one of {', '.join(AERO_NAMES)})")
    base = aircraft.aero[name]
    return [Variant(f"{name}={v:.6g}", {name: (float(v),) + tuple(base[1:])}) for v in values]


def variants_monte_carlo(aircraft: Aircraft, n: int, perturb: float, seed: int,
                         names: Sequence[str] | None = None) -> list[Variant]:
    """`n` random aircraft: each derivative scaled by (1 + U(-perturb, perturb)).

    Every polynomial coefficient of a derivative is scaled by the same
    factor; zero derivatives stay zero. Draws are reproducible from `seed`.
    """
    if n < 1:
        raise InputError(f"--monte-carlo must be >= 1, got {n}")
    if not (0 <= perturb < 1):
        raise InputError(f"--perturb must be in [0, 1), got {perturb}")
    names = list(names or AERO_NAMES)
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        f = 1 + rng.uniform(-perturb, perturb, len(names))
        out.append(Variant(f"mc-{i:04d}", {k: tuple(c * fk for c in aircraft.aero[k])
                                           for k, fk in zip(names, f)}))
    return out


@dataclass(frozen=True)
class SweepSpec:
    """Definition of a sweep: what the manifest pins.

    Attributes
    ----------
    aircraft : Aircraft
    V, phi, gamma : ndarray, shape (n,)
        The grid of gliding turns [m/s, rad, rad], flattened.
    variants : list of Variant
    criterion : dict
        Keyword arguments of the map engine (e.g. ``T``).
    chunk_size : int
        Cells per chunk.
    """

    aircraft: Aircraft
    V: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    variants: list
    criterion: dict = field(default_factory=dict)
    chunk_size: int = 256

    @property
    def n_grid(self) -> int:
        return int(self.V.size)

    @property
    def n_cells(self) -> int:
        return self.n_grid * len(self.variants)

    def chunks(self) -> list[tuple[int, int, int]]:
        """(chunk id, variant index, first grid cell) of every chunk, in order."""
        per = math.ceil(self.n_grid / self.chunk_size)
        return [(vi * per + k, vi, k * self.chunk_size)
                for vi in range(len(self.variants)) for k in range(per)]

    def manifest(self) -> dict:
        """JSON-able description; its hash identifies the sweep for --resume."""
        body = {
            "aircraft": {"name": self.aircraft.name,
                         "params": [repr(float(v)) for v in self.aircraft.param_vector()],
                         "alpha_stall": repr(self.aircraft.alpha_stall)},
            "grid": {k: [repr(float(v)) for v in getattr(self, k)] for k in ("V", "phi", "gamma")},
            "variants": [[v.label, {k: list(c) for k, c in v.overrides.items()}]
                         for v in self.variants],
            "criterion": {k: repr(v) for k, v in sorted(self.criterion.items())},
            "chunk_size": self.chunk_size,
        }
        digest = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()
        return {"sha256": digest, "n_cells": self.n_cells, "n_chunks": len(self.chunks()),
                "columns": list(COLUMNS), "definition": body}


def chunk_rows(spec: SweepSpec, chunk: tuple[int, int, int],
               cell_fn: Callable | None = None) -> list[list]:
    """Classify one chunk; the rows of its part file (pure, runs on any worker)."""
    _cid, vi, start = chunk
    stop = min(start + spec.chunk_size, spec.n_grid)
    variant = spec.variants[vi]
    ac = variant.apply(spec.aircraft)
    sl = slice(start, stop)
    fn = cell_fn or _default_cell_fn
    res = fn(ac, spec.V[sl], spec.phi[sl], spec.gamma[sl], **spec.criterion)
    rows = []
    for j, i in enumerate(range(start, stop)):
        rows.append([vi * spec.n_grid + i, vi, variant.label, _fmt(spec.V[i]),
                     _fmt(math.degrees(spec.phi[i])), _fmt(math.degrees(spec.gamma[i])),
                     res["class"][j], _fmt(_deg(res["step"][j])), _fmt(res["t_star"][j]),
                     _fmt(res["height_lost"][j]), _fmt(_deg(res["gamma_min"][j]))])
    return rows


def _deg(v):
    return math.degrees(v) if v is not None and np.isfinite(v) else v


def _fmt(v):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return f"{float(v):.10g}"


def _default_cell_fn(aircraft, V, phi, gamma, **criterion):
    """The map engine of :mod:`spiralctl.recovery`, as columns."""
    from .recovery import classify_cells

    return classify_cells(aircraft, V, phi, gamma, **criterion)


# -- running -----------------------------------------------------------------

def _part_path(out: Path, cid: int) -> Path:
    return out / "parts" / f"part-{cid:06d}.csv"


def _write_part(out: Path, cid: int, rows: list[list]):
    path = _part_path(out, cid)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".csv")
    with os.fdopen(fd, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        w.writerows(rows)
    os.replace(tmp, path)  # atomic: a part is whole or absent


def _prepare(spec: SweepSpec, out: Path, resume: bool) -> list[tuple[int, int, int]]:
    man = spec.manifest()
    mpath = out / "manifest.json"
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    if mpath.exists():
        old = json.loads(mpath.read_text())
        if not resume:
            raise InputError(f"--out {out}: holds a sweep already; pass --resume to continue "
                             "it or choose another directory")
        if old.get("sha256") != man["sha256"]:
            raise InputError(f"--out {out}: holds a different sweep (its manifest differs); "
                             "--resume needs the same options")
    elif out.exists() and any(out.iterdir()) and not resume:
        raise InputError(f"--out {out}: directory is not empty")
    try:
        (out / "parts").mkdir(parents=True, exist_ok=True)
        if not mpath.exists():
            mpath.write_text(json.dumps(man, indent=1))
    except OSError as e:
        raise InputError(f"--out {out}: cannot write ({e.strerror})") from None
    for stale in (out / "parts").glob(".tmp-*"):
        stale.unlink()
    return [c for c in spec.chunks() if not _part_path(out, c[0]).exists()]


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int = 0,
              scheduler: str | None = None, resume: bool = False,
              progress: Callable[[int], None] | None = None,
              cell_fn: Callable | None = None) -> dict:
    """Run (or resume) a sweep, writing one part file per finished chunk.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory (created).
    workers : int
        0: in-process; N >= 1: a local pool of N processes.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); overrides `workers`.
    resume : bool
        Continue the sweep already in `out` (same definition).
    progress : callable, optional
        Called with the number of cells of each finished chunk.
    cell_fn : callable, optional
        The map engine (for tests); :func:`spiralctl.recovery.classify_cells`.

    Returns
    -------
    dict
        ``chunks_total``, ``chunks_run``, ``chunks_skipped``, ``n_cells``.
    """
    out = Path(out)
    todo = _prepare(spec, out, resume)
    total = len(spec.chunks())
    done_cells = (spec.n_cells - sum(_chunk_len(spec, c) for c in todo))
    if progress and done_cells:
        progress(done_cells)

    def finished(chunk, rows):
        _write_part(out, chunk[0], rows)
        if progress:
            progress(len(rows))

    if scheduler:
        _run_dask(spec, todo, scheduler, finished, cell_fn)
    elif workers and workers > 0:
        _run_pool(spec, todo, workers, finished, cell_fn)
    else:
        for c in todo:
            finished(c, chunk_rows(spec, c, cell_fn))
    return {"chunks_total": total, "chunks_run": len(todo),
            "chunks_skipped": total - len(todo), "n_cells": spec.n_cells}


def _chunk_len(spec, chunk):
    return min(spec.chunk_size, spec.n_grid - chunk[2])


def _run_pool(spec, todo, workers, finished, cell_fn):
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(chunk_rows, spec, c, cell_fn): c for c in todo}
        for f in as_completed(futs):
            finished(futs[f], f.result())


def _run_dask(spec, todo, scheduler, finished, cell_fn):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError("--scheduler needs dask.distributed: pip install "
                         "'spiralctl[distributed]'") from None
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as e:
        raise InputError(f"--scheduler {scheduler}: cannot connect ({e})") from None
    try:
        [spec_f] = client.scatter([spec], broadcast=True)
        futs = {}
        for c in todo:
            f = client.submit(chunk_rows, spec_f, c, cell_fn, key=f"spiralctl-chunk-{c[0]}-"
                              f"{spec.manifest()['sha256'][:12]}", retries=3, pure=False)
            futs[f] = c
        for f in as_completed(list(futs)):
            finished(futs[f], f.result())
    finally:
        client.close()


# -- reading back --------------------------------------------------------------

def combine(out: str | Path) -> list[dict]:
    """All rows of a finished (or partial) sweep, in cell order."""
    out = Path(out)
    rows = []
    for part in sorted((out / "parts").glob("part-*.csv")):
        with part.open(newline="") as fh:
            rows.extend(csv.DictReader(fh))
    rows.sort(key=lambda r: int(r["cell"]))
    return rows


def boundary(rows: list[dict], label: str | None = None) -> dict[float, float]:
    """Non-recovery boundary of one variant: gamma0 [deg] -> smallest bank [deg] that
    is not recovered (NaN if every trimmable bank recovers)."""
    by_gamma: dict[float, list] = {}
    for r in rows:
        if label is not None and r["label"] != label:
            continue
        by_gamma.setdefault(float(r["gamma0_deg"]), []).append(r)
    out = {}
    for g, rs in sorted(by_gamma.items()):
        bad = [abs(float(r["phi0_deg"])) for r in rs
               if r["class"] in ("not_recovered", "stall_limited")]
        out[g] = min(bad) if bad else math.nan
    return out
