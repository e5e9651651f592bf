"""A sweep's results on disk: the part files, their journal and the manifest,
verified on every read (:func:`verify`, :func:`load`), and what is read back
(:class:`SweepResult`, :func:`boundary`, :func:`fraction_recovered`).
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

import numpy as np

from ..errors import InputError
from ..io.output import OutputError, escape, write_atomic
from ..maps.recovery import NON_RECOVERY  # (the non-recovery domain: one definition)
from .variants import COLUMNS, FORMAT, SweepSpec

__all__ = [
    "verify",
    "SweepResult",
    "load",
    "boundary",
    "fraction_recovered",
    "NON_RECOVERY",
]


def part_path(out: Path, k: int) -> Path:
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


def write_part(out: Path, k: int, rows: list[list[str]]) -> dict:
    """Write chunk `k`'s part; its entry (SHA-256, rows) first goes to the journal."""
    data = _part_bytes(rows)
    entry = {"part": part_path(out, k).name, "sha256": hashlib.sha256(data).hexdigest(),
             "rows": len(rows)}
    jpath = out / _JOURNAL
    try:
        with open(jpath, "a") as fh:
            fh.write(json.dumps(entry) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as e:
        raise OutputError(f"--out {escape(jpath)}: cannot write ({e.strerror})") from None
    write_atomic(part_path(out, k), data, "--out")  # atomic: a part is whole or absent
    return entry


def read_entries(out: Path, man: dict) -> dict:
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

    path = part_path(out, k)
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


def prepare(spec: SweepSpec, out: Path, resume: bool) -> list[int]:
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
    entries = read_entries(out, old)
    first_format = old.get("format") == "spiralctl-sweep-1"
    todo, damaged = [], []
    for k in range(spec.n_chunks):
        path = part_path(out, k)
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
        nm = part_path(out, k).name
        if nm in bad_names or k in todo:
            continue
        e = entries.get(nm)
        if e is None:  # first format: adopt the part that passed the schema check
            e = {"sha256": hashlib.sha256(part_path(out, k).read_bytes()).hexdigest(),
                 "rows": len(spec.chunk_cells(k))}
        keep[nm] = e
    write_manifest(out, man, keep)
    return todo


def write_manifest(out: Path, man: dict, parts: dict):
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


def _folder(out):
    """`out` if it can name a folder (a str or a Path, no NUL), else an InputError."""
    if not isinstance(out, (str, os.PathLike)) or "\0" in str(out):
        raise InputError(f"out must be a sweep folder (a str or a Path), got {out!r}"[:200])
    return out


def verify(out: str | Path) -> list[tuple[str, str]]:
    """The damaged parts of the sweep in `out`: [(part file name, reason)].

    Missing parts (a sweep still running) are not damage.

    Raises
    ------
    InputError
        No sweep in `out`, or a damaged manifest.
    """
    out = Path(_folder(out))
    man = _read_manifest(out)
    lay = _layout(man)
    entries = read_entries(out, man)
    first_format = man.get("format") == "spiralctl-sweep-1"
    bad = []
    for k in range(lay.n_chunks):
        p = part_path(out, k)
        if not (p.exists() or p.is_symlink()):
            continue
        e = entries.get(p.name)
        if e is None and not first_format:
            continue  # being written (its entry lands first; see write_part)
        _rows, reason = _read_part(out, lay, k, e)
        if reason:
            bad.append((p.name, reason))
    return bad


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
    out = Path(_folder(out))
    man = _read_manifest(out)
    lay = _layout(man)
    entries = read_entries(out, man)
    first_format = man.get("format") == "spiralctl-sweep-1"
    cols = {c: [] for c in COLUMNS}
    for k in range(lay.n_chunks):
        part = part_path(out, k)
        if not (part.exists() or part.is_symlink()):
            continue
        e = entries.get(part.name)
        if e is None and not first_format:
            continue  # being written: its entry lands first (see write_part)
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
    from ..maps.recovery import boundary_bank
    from ..validate import instance, integer, real

    instance(res, "res", SweepResult, "a SweepResult (from load())")
    variant = integer(variant, "variant", lo=0, hi=max(0, len(res.labels) - 1))
    V = None if V is None else real(V, "V", unit="m/s")
    sel = res.variant == variant
    V = np.unique(res.V[sel])[0] if V is None else V
    return boundary_bank(res.V[sel], res.phi[sel], res.gamma[sel], res.classification[sel], V)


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
    from ..validate import instance, real

    instance(res, "res", SweepResult, "a SweepResult (from load())")
    V = None if V is None else real(V, "V", unit="m/s")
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
