"""Sweeps that outgrow one map: chunks, executors, resumable results, sensitivity.

A sweep is a list of aircraft *variants* (the aircraft itself, a family in one
derivative such as ``Cnb = 0.04 ... 0.09``, or Monte Carlo draws with every
derivative perturbed) times a grid of gliding turns V x phi0 x gamma0. Its
cells are numbered variant-major (variant, then V, then phi0, then gamma0,
as :func:`spiralctl.maps.recovery.recovery_map` orders one map) and cut into
chunks of consecutive cells; a chunk may hold cells of several variants.
Each chunk is classified by the map engine,
:func:`spiralctl.maps.recovery.classify_cells`, in ONE batched call with per-cell
parameter vectors (``params`` of shape (P, n)), on an executor:

- in-process (the default),
- a local process pool (``workers=N``),
- a Dask distributed cluster (``scheduler="tcp://HOST:PORT"``, the optional
  extra ``spiralctl[distributed]``); the scheduler re-runs on another worker
  the chunk of a worker that dies.

Why one batched call per chunk: the batch integrator's cost per call is
dominated by a fixed Python overhead per integration step, so a chunk of 16
cells costs about as much as one of 256 (``benchmarks/bench_sweep.py``
prints the fixed cost per chunk). Batching 8 Monte Carlo variants of a
165-cell grid into one call took 4.0 s against 22.6 s for one call per
variant, with the same class in every cell (measured on the 2-core project
machine while choosing this design).

Results are written chunk by chunk, in the client process, as they finish:
CSV part files in the output directory (``parts/part-000012.csv``, each
written to a temporary name, flushed to disk and renamed, so a part is
whole or absent), next to a ``manifest.json`` that pins the sweep's
definition (aircraft, grid, variants, criterion, chunk size) by its SHA-256.
``resume=True`` continues an interrupted sweep of the same definition: the
finished parts are kept, the missing ones computed, none twice. The
executor is not part of the definition: a sweep started in-process may be
resumed on a cluster. :func:`load` reads the parts back in cell order.

Integrity. Each part's SHA-256 and row count are recorded when it is
written: first appended (and flushed to disk) to the manifest's part journal
``manifest.parts.jsonl``, then the part is renamed into place, so a part on
disk always has its entry; a finished sweep folds the journal into
``manifest.json`` (key ``parts``). Both ``resume=True`` and :func:`load`
verify every part against its entry and against the schema the definition
implies (header, row count, the chunk's cell numbers in order, variant index
and label of each cell, its V, phi0, gamma0 on the grid, a known class,
numbers where numbers belong). A part that fails is reported: ``resume``
recomputes it (or, on a read-only store, refuses with the part named);
:func:`load` refuses with the part named. A damaged ``manifest.json`` is
refused with its name.

Every chunk is a pure function of the definition and the executors run the
same function, so the result is the same, cell for cell and bit for bit
(parts store floats with 17 significant digits), whichever executor runs it.

Exactness notes. A cell's verdict depends only on the cell (the engine's
trims and integrations are per trajectory), so how cells are cut into chunks
does not change the nominal aircraft's cells. For a variant, the batched
trim starts Newton from the nominal aircraft's initial guess: its numbers
agree with a stand-alone ``classify_cells(variant, ...)`` to the trim
tolerance (differences of order 1e-9 s in t* and 1e-11 rad in the step
were measured), not bit for bit. A cell whose batched trim does not
converge is re-run with its own aircraft (``params=None``), so that it gets
the continuation fallback of :func:`spiralctl.model.trim.trim` exactly as in a
map.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Iterator, Sequence

import numpy as np

from ..aircraft.aircraft_file import AERO_NAMES, PARAM_NAMES, Aircraft, parse_coefficients
from ..errors import InputError
from ..io.output import OutputError, escape, write_atomic
from .cluster import close, connect, lost_cluster, shorten

__all__ = [
    "Variant",
    "SweepSpec",
    "SweepResult",
    "variants_vary",
    "variants_monte_carlo",
    "run_sweep",
    "chunk_table",
    "load",
    "boundary",
    "fraction_recovered",
    "COLUMNS",
    "NON_RECOVERY",
]

#: Columns of every part file, in order (angles in degrees, as ``spiralctl map --out``).
COLUMNS = ("cell", "variant", "label", "V_m_s", "phi0_deg", "gamma0_deg", "class", "step_deg",
           "t_star_s", "height_lost_m", "gamma_min_deg", "stall_step_deg", "reason")
#: Classes that form the non-recovery domain (as the map's boundary, Figs. 6-7).
from ..maps.recovery import NON_RECOVERY  # noqa: E402 (one definition of the domain)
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
    if name not in AERO_NAMES:
        raise InputError(f"--vary: unknown derivative {name!r} (one of {', '.join(AERO_NAMES)})")
    from ..validate import check_size

    values = np.asarray(values, dtype=float).ravel()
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
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"--monte-carlo must be an integer >= 1, got {n}")
    from ..validate import check_size

    check_size(n, "variants", "--monte-carlo: variants")
    if not (math.isfinite(perturb) and 0 <= perturb < 1):
        raise InputError(f"--perturb must be in [0, 1), got {perturb:g}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"--seed must be an integer >= 0, got {seed}")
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
        for k in ("V", "phi", "gamma"):
            a = np.atleast_1d(np.asarray(getattr(self, k), float)).ravel()
            if a.size == 0:
                raise InputError(f"sweep grid: no {k} values")
            object.__setattr__(self, k, a)
        object.__setattr__(self, "variants", tuple(self.variants))
        if not self.variants:
            raise InputError("sweep: no variants")
        if isinstance(self.chunk_size, bool) or int(self.chunk_size) != self.chunk_size \
                or self.chunk_size < 1:
            raise InputError(f"--chunk-size must be an integer >= 1, got {self.chunk_size}")
        object.__setattr__(self, "chunk_size", int(self.chunk_size))
        from ..validate import check_horizon, check_size

        if "T" in self.criterion:  # the horizon within its limit, before the store is made
            check_horizon(self.criterion["T"])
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


# -- one chunk (pure; runs on any worker) ----------------------------------------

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


# -- running -------------------------------------------------------------------

def _part_path(out: Path, k: int) -> Path:
    return out / "parts" / f"part-{k:06d}.csv"


_JOURNAL = "manifest.parts.jsonl"
#: Largest size of a part per row [bytes] (rows are about 250 bytes): a bigger file
#: is damaged and is not read.
_PART_BYTES_PER_ROW = 4096


class SweepWarning(UserWarning):
    """A damaged part found (and recomputed) on resume."""


def _part_bytes(rows: list[list[str]]) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(COLUMNS)
    w.writerows(rows)
    return buf.getvalue().encode()


def _write_part(out: Path, k: int, rows: list[list[str]]) -> dict:
    """Write chunk `k`'s part; its entry (SHA-256, rows) first goes to the journal."""
    data = _part_bytes(rows)
    entry = {"part": _part_path(out, k).name, "sha256": hashlib.sha256(data).hexdigest(),
             "rows": len(rows)}
    jpath = out / _JOURNAL
    try:
        with open(jpath, "a") as fh:
            fh.write(json.dumps(entry) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as e:
        raise OutputError(f"--out {escape(jpath)}: cannot write ({e.strerror})") from None
    write_atomic(_part_path(out, k), data, "--out")  # atomic: a part is whole or absent
    return entry


def _read_entries(out: Path, man: dict) -> dict:
    """{part name: entry} from the manifest, updated by the journal (last line wins)."""
    entries = {}
    for e in (man.get("parts") or {}).items() if isinstance(man.get("parts"), dict) else ():
        if isinstance(e[1], dict):
            entries[e[0]] = e[1]
    try:
        with open(out / _JOURNAL, "rb") as fh:
            lines = fh.read().splitlines()
    except OSError:
        lines = []
    for ln in lines:
        try:
            e = json.loads(ln)
        except ValueError:  # a torn or damaged line: its part is recomputed
            continue
        if isinstance(e, dict) and isinstance(e.get("part"), str):
            entries[e["part"]] = {"sha256": e.get("sha256"), "rows": e.get("rows")}
    return entries


@dataclass(frozen=True)
class _Layout:
    """What a sweep's definition implies about its parts (from the manifest alone)."""

    V: tuple
    phi: tuple
    gamma: tuple
    labels: tuple
    chunk_size: int

    @property
    def n_grid(self):
        return len(self.V) * len(self.phi) * len(self.gamma)

    @property
    def n_cells(self):
        return self.n_grid * len(self.labels)

    @property
    def n_chunks(self):
        return math.ceil(self.n_cells / self.chunk_size)

    def cells(self, k):
        return range(k * self.chunk_size, min((k + 1) * self.chunk_size, self.n_cells))


def _read_manifest(out: Path) -> dict:
    """The manifest, checked against itself (the definition's SHA-256, the counts)."""
    mpath = out / "manifest.json"
    try:
        with open(mpath, "rb") as fh:
            raw = fh.read(64 << 20)
        man = json.loads(raw)
    except FileNotFoundError:
        raise InputError(f"{escape(out)}: no sweep here (manifest.json missing)") from None
    except (OSError, ValueError) as e:
        raise InputError(f"{escape(mpath)}: damaged or unreadable manifest "
                         f"({escape(' '.join(str(e).split())[:120])})") from None
    try:
        lay = _layout(man)
        body = man["definition"]
        digest = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()
        bad = ("sha256" if man.get("sha256") != digest else
               "format" if man.get("format") not in (FORMAT, "spiralctl-sweep-1") else
               "n_cells" if man.get("n_cells") != lay.n_cells else
               "n_chunks" if man.get("n_chunks") != lay.n_chunks else
               "columns" if man.get("columns") != list(COLUMNS) else None)
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise InputError(f"{escape(mpath)}: damaged manifest ({type(e).__name__}: "
                         f"{escape(str(e))[:80]})") from None
    if bad:
        raise InputError(f"{escape(mpath)}: damaged manifest ({bad} does not match the "
                         "sweep's definition)")
    return man


def _layout(man: dict) -> _Layout:
    d = man["definition"]
    g = d["grid"]
    axes = [tuple(float(x) for x in g[k]) for k in ("V", "phi", "gamma")]
    labels = tuple(str(v[0]) for v in d["variants"])
    cs = d["chunk_size"]
    if not (isinstance(cs, int) and cs >= 1) or not all(axes) or not labels:
        raise ValueError("bad grid, variants or chunk_size")
    return _Layout(*axes, labels, cs)


def _spec_layout(spec: SweepSpec) -> _Layout:
    return _layout({"definition": spec.definition()})


_NUMERIC = ("step_deg", "t_star_s", "height_lost_m", "gamma_min_deg", "stall_step_deg")


def _read_part(out: Path, lay: _Layout, k: int, entry: dict | None):
    """(rows, None) for a sound part, (None, reason) for a damaged one.

    `entry` is the part's recorded SHA-256 and row count; None (a store of the
    first format) checks the schema alone.
    """
    from ..maps.recovery import CLASSES

    path = _part_path(out, k)
    expect = lay.cells(k)
    try:
        st = os.stat(path, follow_symlinks=False)
        import stat as _st

        if not _st.S_ISREG(st.st_mode):
            return None, "not a regular file"
        if st.st_size > _PART_BYTES_PER_ROW * (len(expect) + 1):
            return None, f"{st.st_size} bytes, too large for {len(expect)} rows"
        data = path.read_bytes()
    except OSError as e:
        return None, f"unreadable ({e.strerror})"
    if entry is not None:
        if not isinstance(entry, dict) or data and hashlib.sha256(data).hexdigest() != \
                entry.get("sha256"):
            return None, "checksum mismatch"
        if not data:
            return None, "empty file"
        if entry.get("rows") != len(expect):
            return None, f"the manifest records {entry.get('rows')!r} rows, the chunk has " \
                         f"{len(expect)}"
    try:
        text = data.decode("utf-8")
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except (UnicodeDecodeError, csv.Error) as e:
        return None, f"not a CSV part ({type(e).__name__})"
    if not rows:
        return None, "empty file"
    if rows[0] != list(COLUMNS):
        return None, "unexpected columns"
    rows = rows[1:]
    if len(rows) != len(expect):
        return None, f"{len(rows)} rows, the chunk has {len(expect)}"
    ng, npg, ng_ = lay.n_grid, len(lay.phi) * len(lay.gamma), len(lay.gamma)
    for j, (row, cell) in enumerate(zip(rows, expect)):
        if len(row) != len(COLUMNS):
            return None, f"row {j + 1}: {len(row)} fields, expected {len(COLUMNS)}"
        r = dict(zip(COLUMNS, row))
        if r["cell"] != str(cell):
            return None, f"row {j + 1}: cell {r['cell'][:20]!r}, expected {cell}"
        vi, rest = divmod(cell, ng)
        iv, rest = divmod(rest, npg)
        ip, ig = divmod(rest, ng_)
        if r["variant"] != str(vi) or r["label"] != lay.labels[vi]:
            return None, f"row {j + 1}: variant {r['variant'][:20]!r} / label " \
                         f"{r['label'][:30]!r}, expected {vi} / {lay.labels[vi]!r}"
        if r["class"] not in CLASSES:
            return None, f"row {j + 1}: unknown class {r['class'][:30]!r}"
        try:
            got = (float(r["V_m_s"]), float(r["phi0_deg"]), float(r["gamma0_deg"]))
            for c in _NUMERIC:
                if r[c] and not math.isfinite(float(r[c])):
                    raise ValueError(c)
        except ValueError:
            return None, f"row {j + 1}: not a number where one belongs"
        want = (lay.V[iv], math.degrees(lay.phi[ip]), math.degrees(lay.gamma[ig]))
        if any(not abs(a - b) <= 1e-9 * max(1.0, abs(b)) for a, b in zip(got, want)):
            return None, f"row {j + 1}: V, phi0, gamma0 are not those of cell {cell}"
    return rows, None


def _differs(old: dict, new: dict) -> str:
    for k in new:
        if old.get(k) != new[k]:
            if k == "chunk_size":
                return f"chunk_size (the sweep has {old.get(k)}, the options give {new[k]})"
            return k
    return "format"


def _prepare(spec: SweepSpec, out: Path, resume: bool) -> list[int]:
    """Create or check `out`; the chunks still to run (damaged parts included)."""
    man = spec.manifest()
    mpath = out / "manifest.json"
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {escape(out)}: exists and is not a directory")
    if mpath.exists() or mpath.is_symlink():
        if not resume:
            raise InputError(f"--out {escape(out)}: holds a sweep already; pass --resume to "
                             "continue it, or choose another directory")
        try:
            with open(mpath, "rb") as fh:
                old = json.loads(fh.read(64 << 20))
            if not isinstance(old, dict):
                raise ValueError("not a JSON object")
        except (OSError, ValueError) as e:
            raise InputError(f"--resume: {escape(mpath)}: damaged or unreadable manifest "
                             f"({escape(' '.join(str(e).split())[:120])}); nothing "
                             "recomputed") from None
        if old.get("sha256") != man["sha256"]:
            od = old.get("definition")
            what = _differs(od if isinstance(od, dict) else {}, man["definition"])
            raise InputError(f"--resume: {escape(out)} holds a different sweep (it differs in "
                             f"{what})")
        return _resume_todo(spec, out, old, man)
    if out.exists() and any(out.iterdir()):
        raise InputError(f"--out {escape(out)}: directory is not empty and holds no sweep")
    try:
        (out / "parts").mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"--out {escape(out)}: cannot write ({e.strerror or e})") from None
    write_atomic(mpath, json.dumps(man, indent=1), "--out")
    return list(range(spec.n_chunks))


def _resume_todo(spec, out, old, man) -> list[int]:
    """Verify every part of a sweep being resumed; the chunks to (re)compute."""
    lay = _spec_layout(spec)
    entries = _read_entries(out, old)
    first_format = old.get("format") == "spiralctl-sweep-1"
    todo, damaged = [], []
    for k in range(spec.n_chunks):
        path = _part_path(out, k)
        if not (path.exists() or path.is_symlink()):
            todo.append(k)
            continue
        entry = entries.get(path.name)
        if entry is None and not first_format:
            reason = "not recorded in the manifest"
        else:
            _rows, reason = _read_part(out, lay, k, entry)
        if reason:
            damaged.append((path, reason))
            todo.append(k)
    header_bad = [k for k in ("format", "n_cells", "n_chunks", "columns", "definition")
                  if old.get(k) != man.get(k) and not (k == "format" and first_format)]
    writable = os.access(out, os.W_OK | os.X_OK) and os.access(out / "parts", os.W_OK | os.X_OK)
    if (damaged or header_bad) and not writable:
        what = "; ".join(f"{p.name} ({r})" for p, r in damaged[:5]) + \
            (f"; and {len(damaged) - 5} more" if len(damaged) > 5 else "")
        if header_bad:
            what = (what + "; " if what else "") + f"manifest.json ({', '.join(header_bad)})"
        raise InputError(f"--resume: {escape(out)} is read-only and holds damaged data: "
                         f"{what}; nothing recomputed")
    if not todo and not damaged and not header_bad:
        return todo
    if not writable:
        raise OutputError(f"--out {escape(out)}: cannot write (read-only store, "
                          f"{len(todo)} chunk(s) still to run)")
    import warnings

    for p, r in damaged:
        warnings.warn(f"sweep: {p.name} is damaged ({r}); recomputing it", SweepWarning,
                      stacklevel=3)
        try:
            p.unlink()
        except OSError as e:
            raise OutputError(f"--out {escape(p)}: cannot remove the damaged part "
                              f"({e.strerror})") from None
    if header_bad:
        warnings.warn(f"sweep: {out / 'manifest.json'} was damaged "
                      f"({', '.join(header_bad)}); rewritten from the sweep's definition",
                      SweepWarning, stacklevel=3)
    try:
        for stale in (out / "parts").glob(".tmp-*"):
            stale.unlink()  # a part being written when the sweep was killed
    except OSError:
        pass
    # The manifest again, from the definition, with the entries of the sound parts.
    bad_names = {p.name for p, _r in damaged}
    keep = {}
    for k in range(spec.n_chunks):
        nm = _part_path(out, k).name
        if nm in bad_names or k in todo:
            continue
        e = entries.get(nm)
        if e is None:  # first format: adopt the part that passed the schema check
            e = {"sha256": hashlib.sha256(_part_path(out, k).read_bytes()).hexdigest(),
                 "rows": len(spec.chunk_cells(k))}
        keep[nm] = e
    _write_manifest(out, man, keep)
    return todo


def _write_manifest(out: Path, man: dict, parts: dict):
    """manifest.json with the entries of `parts`; the journal emptied."""
    m = dict(man, parts=dict(sorted(parts.items())))
    write_atomic(out / "manifest.json", json.dumps(m, indent=1), "--out")
    try:
        (out / _JOURNAL).unlink()
    except FileNotFoundError:
        pass
    except OSError as e:
        raise OutputError(f"--out {escape(out / _JOURNAL)}: cannot write ({e.strerror})") \
            from None


def verify(out: str | Path) -> list[tuple[str, str]]:
    """The damaged parts of the sweep in `out`: [(part file name, reason)].

    Missing parts (a sweep still running) are not damage.

    Raises
    ------
    InputError
        No sweep in `out`, or a damaged manifest.
    """
    out = Path(out)
    man = _read_manifest(out)
    lay = _layout(man)
    entries = _read_entries(out, man)
    first_format = man.get("format") == "spiralctl-sweep-1"
    bad = []
    for k in range(lay.n_chunks):
        p = _part_path(out, k)
        if not (p.exists() or p.is_symlink()):
            continue
        e = entries.get(p.name)
        if e is None and not first_format:
            continue  # being written (its entry lands first; see _write_part)
        _rows, reason = _read_part(out, lay, k, e)
        if reason:
            bad.append((p.name, reason))
    return bad


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int = 0,
              scheduler: str | None = None, resume: bool = False,
              progress: Callable[[int], None] | None = None,
              connect_timeout: float = 10.0) -> dict:
    """Run (or resume) a sweep, writing one part file per finished chunk.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory (created; must be new or empty unless `resume`).
    workers : int
        0: in-process; N >= 1: a local pool of N processes.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); overrides `workers`.
    resume : bool
        Continue the sweep already in `out` (same definition).
    progress : callable, optional
        Called with a number of cells: first, once the output is ready, those
        already done (0 unless resuming), then those of each chunk as it
        finishes.
    connect_timeout : float
        Seconds to wait for the Dask scheduler [s].

    Returns
    -------
    dict
        ``chunks_total``, ``chunks_run``, ``chunks_skipped``, ``n_cells``, ``out``.
    """
    out = Path(out)
    if isinstance(workers, bool) or int(workers) != workers or workers < 0:
        raise InputError(f"--workers must be an integer >= 1, got {workers}")
    from ..validate import check_size

    check_size(workers, "workers", "--workers: processes")
    client = connect(scheduler, connect_timeout) if scheduler is not None else None
    try:
        todo = _prepare(spec, out, resume)
        done = spec.n_cells - sum(len(spec.chunk_cells(k)) for k in todo)
        if progress:
            progress(done)  # also 0: the sweep has started
        if client is not None:
            results = _run_dask(client, spec, todo)
        elif workers:
            results = _run_pool(spec, todo, int(workers))
        else:
            results = ((k, chunk_rows(spec, k)) for k in todo)
        for k, rows in results:
            _write_part(out, k, rows)
            if progress:
                progress(len(rows))
        if todo:  # fold the journal into the manifest
            man = spec.manifest()
            names = {_part_path(out, k).name for k in range(spec.n_chunks)}
            try:
                old = json.loads((out / "manifest.json").read_bytes())
            except (OSError, ValueError):
                old = {}
            entries = {n: e for n, e in _read_entries(out, old).items() if n in names}
            _write_manifest(out, man, entries)
    finally:
        if client is not None:
            close(client)
    return {"chunks_total": spec.n_chunks, "chunks_run": len(todo),
            "chunks_skipped": spec.n_chunks - len(todo), "n_cells": spec.n_cells,
            "out": str(out)}


_WORKER_SPEC = None


def _pool_init(spec):
    global _WORKER_SPEC
    _WORKER_SPEC = spec
    from ..maps import kernel

    kernel.set_threads(1)  # one process per core: no threads on top


def _pool_chunk(k):
    return k, chunk_rows(_WORKER_SPEC, k)


def _run_pool(spec, todo, workers) -> Iterator:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    import multiprocessing

    # The spec goes to each worker once (initializer), not with every chunk. The
    # workers are started by a fork server: forking a process whose compiled map
    # kernel already runs OpenMP threads is unsafe.
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_pool_init, initargs=(spec,),
                               mp_context=multiprocessing.get_context("forkserver"))
    try:
        futs = [pool.submit(_pool_chunk, k) for k in todo]
        for f in as_completed(futs):
            yield f.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask_chunk(spec, k):
    from ..maps import kernel

    kernel.set_threads(1)  # the cluster's parallelism is its workers
    return k, chunk_rows(spec, k)


def _run_dask(client, spec, todo) -> Iterator:
    from distributed import as_completed

    if not todo:
        return
    tag = spec.manifest()["sha256"][:16]
    # One copy of the definition on every worker; the tasks refer to it. A worker
    # that dies takes its running chunk with it and the scheduler runs that
    # chunk again elsewhere (the task is pure); retries also re-run a chunk
    # that raised.
    [spec_f] = client.scatter([spec], broadcast=True, hash=False)
    futs = [client.submit(_dask_chunk, spec_f, k, key=f"spiralctl-chunk-{tag}-{k}",
                          retries=2) for k in todo]
    try:
        for f in as_completed(futs, loop=client.loop):
            try:
                yield f.result()
            except Exception as e:  # noqa: BLE001 - a lost cluster raises many kinds
                if lost_cluster(e):
                    msg = escape(shorten(str(e))) or type(e).__name__
                    raise InputError(f"--scheduler {escape(client.scheduler.address)}: the "
                                     f"cluster was lost during the sweep ({type(e).__name__}: "
                                     f"{msg}); the finished parts are kept, run again with "
                                     "--resume") from None
                raise
    finally:
        try:
            client.cancel(futs)
        except Exception:  # noqa: BLE001 - the scheduler may be gone
            pass


# -- reading back ----------------------------------------------------------------

@dataclass(frozen=True)
class SweepResult:
    """The cells of a sweep read back from its parts, in cell order.

    Attributes
    ----------
    cell, variant : ndarray of int, shape (n,)
        Cell number and variant index.
    labels : tuple of str
        Label of each variant (indexed by ``variant``).
    V, phi, gamma : ndarray, shape (n,)
        Speed [m/s], bank [rad], flight-path angle [rad].
    classification, reason : ndarray of object, shape (n,)
    step, t_recovery, height_lost, gamma_min, stall_step : ndarray, shape (n,)
        As :class:`spiralctl.maps.recovery.CellTable` [rad, s, m, rad, rad].
    n_cells : int
        Cells of the whole sweep (``len(cell) < n_cells`` while it runs).
    """

    cell: np.ndarray
    variant: np.ndarray
    labels: tuple
    V: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    classification: np.ndarray
    step: np.ndarray
    t_recovery: np.ndarray
    height_lost: np.ndarray
    gamma_min: np.ndarray
    stall_step: np.ndarray
    reason: np.ndarray
    n_cells: int
    definition: dict = field(default_factory=dict, repr=False)

    def __len__(self):
        return int(self.cell.size)

    @property
    def complete(self) -> bool:
        return len(self) == self.n_cells

    def counts(self, variant: int | None = None) -> dict:
        """Cells of each class (of one variant, or all)."""
        from ..maps.recovery import CLASSES

        c = self.classification if variant is None else \
            self.classification[self.variant == variant]
        return {k: int(np.sum(c == k)) for k in CLASSES}


def load(out: str | Path) -> SweepResult:
    """Read the parts of a sweep (finished or not) back, in cell order.

    Every part is verified first (its SHA-256 and row count against the
    manifest, its rows against the definition: see the module notes); a part
    not yet recorded (being written) is left out, as a missing one.

    Raises
    ------
    InputError
        No sweep in `out`, a damaged manifest, or a damaged part (named, with
        the reason; ``run_sweep(..., resume=True)`` recomputes it).
    """
    out = Path(out)
    man = _read_manifest(out)
    lay = _layout(man)
    entries = _read_entries(out, man)
    first_format = man.get("format") == "spiralctl-sweep-1"
    cols = {c: [] for c in COLUMNS}
    for k in range(lay.n_chunks):
        part = _part_path(out, k)
        if not (part.exists() or part.is_symlink()):
            continue
        e = entries.get(part.name)
        if e is None and not first_format:
            continue  # being written: its entry lands first (see _write_part)
        rows, reason = _read_part(out, lay, k, e)
        if reason:
            raise InputError(f"{escape(part)}: damaged part ({escape(reason)}); 'spiralctl "
                             "sweep ... --resume' recomputes it")
        for row in rows:
            for c, v in zip(COLUMNS, row):
                cols[c].append(v)
    cell = np.array(cols["cell"], int)
    order = np.argsort(cell, kind="stable")
    cell = cell[order]
    if np.any(np.diff(cell) == 0):
        raise InputError(f"{out}: a cell appears in two parts")
    labels = tuple(v[0] for v in man["definition"]["variants"])

    def num(c, k=1.0):
        return np.array([float(v) if v else math.nan for v in cols[c]])[order] * k

    r = math.pi / 180
    return SweepResult(
        cell=cell, variant=np.array(cols["variant"], int)[order], labels=labels,
        V=num("V_m_s"), phi=num("phi0_deg", r), gamma=num("gamma0_deg", r),
        classification=np.array(cols["class"], dtype=object)[order],
        step=num("step_deg", r), t_recovery=num("t_star_s"), height_lost=num("height_lost_m"),
        gamma_min=num("gamma_min_deg", r), stall_step=num("stall_step_deg", r),
        reason=np.array(cols["reason"], dtype=object)[order], n_cells=int(man["n_cells"]),
        definition=man["definition"])


def boundary(res: SweepResult, variant: int, V: float | None = None):
    """Non-recovery boundary of one variant: for each gamma0, the smallest |phi0|
    whose cell is ``not_recovered`` or ``stall_limited`` (as the map's, Figs. 6-7).

    Parameters
    ----------
    res : SweepResult
    variant : int
        Variant index.
    V : float, optional
        Speed [m/s] (default: the first of the grid).

    Returns
    -------
    gamma : ndarray, shape (m,)
        Flight-path angles of the grid [rad].
    phi_b : ndarray, shape (m,)
        Boundary bank [rad]; NaN where no cell is in the non-recovery domain.
    """
    sel = res.variant == variant
    Vs = np.unique(res.V[sel])
    V = Vs[0] if V is None else V
    sel &= res.V == V
    g = np.unique(res.gamma[sel])
    out = np.full(g.size, np.nan)
    bad = sel & np.isin(res.classification, NON_RECOVERY)
    for j, gj in enumerate(g):
        m = bad & (res.gamma == gj)
        if m.any():
            out[j] = np.min(np.abs(res.phi[m]))
    return g, out


def fraction_recovered(res: SweepResult, V: float | None = None):
    """Fraction of the variants recovered at each (phi0, gamma0), at one speed.

    The fraction is taken over the variants for which the cell has a verdict
    on recovery (``recovered``, ``not_recovered`` or ``stall_limited``);
    NaN where none has (no trim, or a numerical fault, for every variant).

    Returns
    -------
    phi : ndarray, shape (p,)
        Bank angles [rad].
    gamma : ndarray, shape (q,)
        Flight-path angles [rad].
    frac : ndarray, shape (p, q)
        Fraction recovered [-].
    n : ndarray of int, shape (p, q)
        Variants with a verdict.
    """
    Vs = np.unique(res.V)
    V = Vs[0] if V is None else V
    sel = res.V == V
    phi, gamma = np.unique(res.phi[sel]), np.unique(res.gamma[sel])
    ip = np.searchsorted(phi, res.phi[sel])
    ig = np.searchsorted(gamma, res.gamma[sel])
    c = res.classification[sel]
    rec = np.zeros((phi.size, gamma.size))
    n = np.zeros((phi.size, gamma.size), int)
    np.add.at(rec, (ip, ig), c == "recovered")
    np.add.at(n, (ip, ig), np.isin(c, ("recovered",) + NON_RECOVERY))
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(n > 0, rec / np.maximum(n, 1), np.nan)
    return phi, gamma, frac, n
