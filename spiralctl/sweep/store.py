"""A sweep's results on disk: the part files, their journal and the manifest,
verified on every read (:func:`verify`, :func:`load`), and what is read back
(:class:`SweepResult`, :func:`boundary`, :func:`fraction_recovered`).
"""

from __future__ import annotations

import csv
import errno
import hashlib
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.output import OutputError, cannot_write, escape, write_atomic
from ..io.read import CAPS, kind_of, load_json, read_bytes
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


def check_folders(out: Path, create: bool = False) -> Path:
    """`out`'s ``parts`` folder, checked to be a real folder inside the store.

    A ``parts`` that is a symbolic link (to another folder, to ``/dev``), a file
    or anything but a folder is refused: nothing outside the store is ever
    written or removed. With `create`, a missing ``parts`` is made.

    Raises
    ------
    InputError
        ``out`` or ``parts`` is not a folder of the store.
    """
    import stat

    try:
        st = os.stat(out)
    except FileNotFoundError:
        raise InputError(f"{escape(out)}: no sweep here (folder missing)") from None
    except OSError as e:
        raise InputError(f"{escape(out)}: cannot read the sweep's folder ({e.strerror})") \
            from None
    if not stat.S_ISDIR(st.st_mode):
        raise InputError(f"--out {escape(out)}: exists and is not a directory")
    parts = out / "parts"
    try:
        pst = os.lstat(parts)
    except FileNotFoundError:
        if not create:
            return parts
        try:
            parts.mkdir()
        except OSError as e:
            raise cannot_write(parts, e, "--out") from None
        pst = os.lstat(parts)
    except OSError as e:
        raise InputError(f"{escape(parts)}: cannot read the sweep's parts folder "
                         f"({e.strerror})") from None
    if not stat.S_ISDIR(pst.st_mode):
        raise InputError(f"{escape(parts)}: is {kind_of(pst.st_mode)}, not a folder; a sweep's "
                         "parts must be in a real folder inside it (nothing was written)")
    return parts


def _part_bytes(rows: list[list[str]]) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(COLUMNS)
    w.writerows(rows)
    return buf.getvalue().encode()


def write_part(out: Path, k: int, rows: list[list[str]]) -> dict:
    """Write chunk `k`'s part; its entry (SHA-256, rows) first goes to the journal.

    The journal is appended to only if it is a regular file of the store (opened
    with ``O_NOFOLLOW``), the part written only into a real ``parts`` folder
    (:func:`check_folders`), atomically.
    """
    import stat

    data = _part_bytes(rows)
    entry = {"part": part_path(out, k).name, "sha256": hashlib.sha256(data).hexdigest(),
             "rows": len(rows)}
    check_folders(out)
    jpath = out / _JOURNAL
    flags = (os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
             | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        fd = os.open(jpath, flags, 0o666)
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise InputError(f"{escape(jpath)}: is a symbolic link, not a regular file; a "
                             "sweep's journal must be a regular file inside its folder") \
                from None
        if e.errno == errno.ENXIO:  # a FIFO nobody reads
            raise InputError(f"{escape(jpath)}: is a FIFO, not a regular file; a sweep's "
                             "journal must be a regular file") from None
        raise cannot_write(jpath, e, "--out") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise InputError(f"{escape(jpath)}: is {kind_of(mode)}, not a regular file; a "
                             "sweep's journal must be a regular file")
        line = (json.dumps(entry) + "\n").encode()
        if os.write(fd, line) != len(line):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        os.fsync(fd)
    except OSError as e:
        raise cannot_write(jpath, e, "--out") from None
    finally:
        os.close(fd)
    # atomic: a part is whole or absent; whatever is at its name is replaced, not followed
    write_atomic(part_path(out, k), data, "--out", follow=False)
    return entry


def manifest_doc(out: Path) -> dict:
    """The manifest on disk as it is (read as :func:`verify` reads it), or {} if it
    cannot be read or is not a JSON object."""
    try:
        doc = _manifest_json(out / "manifest.json")
    except InputError:
        return {}
    return doc if isinstance(doc, dict) else {}


def _manifest_json(mpath: Path):
    """The JSON of the manifest `mpath`: a regular file of the store (no link), at most
    ``CAPS["manifest"]`` bytes, nested at most ``JSON_DEPTH`` deep."""
    raw = read_bytes(mpath, limit=CAPS["manifest"], what="a sweep's manifest", follow=False)
    return load_json(raw, what="or unreadable manifest", where=mpath)


def read_entries(out: Path, man: dict, n_chunks: int | None = None) -> dict:
    """{part name: entry} from the manifest, updated by the journal (last line wins).

    The journal is read as the manifest is (a regular file of the store, no link),
    capped at ``CAPS["journal_per_part"]`` bytes per part of the sweep (`n_chunks`,
    by default the manifest's).

    Raises
    ------
    InputError
        The journal is not a regular file, or larger than its cap.
    """
    entries = {}
    for e in (man.get("parts") or {}).items() if isinstance(man.get("parts"), dict) else ():
        if isinstance(e[1], dict):
            entries[e[0]] = e[1]
    if n_chunks is None:
        n = man.get("n_chunks")
        n_chunks = n if isinstance(n, int) and 0 <= n else 0
    cap = CAPS["journal_per_part"] * (int(n_chunks) + 16)
    try:
        raw = read_bytes(out / _JOURNAL, limit=cap, what="a sweep's journal", follow=False,
                         hint=f" for {n_chunks} parts")
    except InputError as e:
        if not getattr(e, "missing", False):
            raise
        raw = b""
    for ln in raw.splitlines():
        if not ln.strip():
            continue
        try:
            e = json.loads(ln) if ln.lstrip()[:1] == b"{" and ln.count(b"{") == 1 else None
        except (ValueError, RecursionError):  # a torn or damaged line: its part is recomputed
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
        man = _manifest_json(mpath)
    except InputError as e:
        if getattr(e, "missing", False):
            raise InputError(f"{escape(out)}: no sweep here (manifest.json missing)") from None
        raise
    check_folders(out)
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
    data, reason = read_part_bytes(path, len(expect))
    if reason:
        return None, reason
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


def read_part_bytes(path: Path, rows: int):
    """(bytes, None) of the part `path` of `rows` rows, or (None, reason): the part
    must be a regular file in ``parts`` (no link), at most ``_PART_BYTES_PER_ROW``
    bytes per row."""
    cap = _PART_BYTES_PER_ROW * (rows + 1)
    try:
        return read_bytes(path, limit=cap, what="a sweep's part", follow=False,
                          hint=f" for {rows} rows"), None
    except InputError as e:
        text = str(e)
        where = escape(path) + ": "
        return None, text[len(where):] if text.startswith(where) else text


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
    _check_manifest_size(man, spec.n_chunks)
    if mpath.exists() or mpath.is_symlink():
        if not resume:
            raise InputError(f"--out {escape(out)}: holds a sweep already; pass --resume to "
                             "continue it, or choose another directory")
        try:
            old = _manifest_json(mpath)
            if not isinstance(old, dict):
                raise InputError(f"{escape(mpath)}: damaged or unreadable manifest (not a "
                                 "JSON object)")
        except InputError as e:
            raise InputError(f"--resume: {e}; nothing recomputed") from None
        if old.get("sha256") != man["sha256"]:
            od = old.get("definition")
            what = _differs(od if isinstance(od, dict) else {}, man["definition"])
            raise InputError(f"--resume: {escape(out)} holds a different sweep (it differs in "
                             f"{what})")
        return _resume_todo(spec, out, old, man)
    if out.exists() and any(out.iterdir()):
        raise InputError(f"--out {escape(out)}: directory is not empty and holds no sweep")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise cannot_write(out, e, "--out") from None
    check_folders(out, create=True)
    write_atomic(mpath, json.dumps(man, indent=1), "--out", follow=False)
    return list(range(spec.n_chunks))


def _check_manifest_size(man: dict, n_chunks: int):
    """Refuse, before any work, a sweep whose manifest (with an entry per part) would be
    larger than ``CAPS["manifest"]``: every manifest spiralctl writes it can read."""
    size = len(json.dumps(man, indent=1)) + 160 * n_chunks
    if size > CAPS["manifest"]:
        raise InputError(f"the sweep's manifest would be about {size} bytes, more than the "
                         f"{CAPS['manifest']} bytes a manifest may have (fewer grid points, "
                         "variants or chunks)")


def _resume_todo(spec, out, old, man) -> list[int]:
    """Verify every part of a sweep being resumed; the chunks to (re)compute."""
    check_folders(out, create=True)
    lay = _spec_layout(spec)
    entries = read_entries(out, old, spec.n_chunks)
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
            data, reason = read_part_bytes(part_path(out, k), len(spec.chunk_cells(k)))
            if reason:
                raise InputError(f"{escape(part_path(out, k))}: {reason}")
            e = {"sha256": hashlib.sha256(data).hexdigest(), "rows": len(spec.chunk_cells(k))}
        keep[nm] = e
    write_manifest(out, man, keep)
    return todo


def write_manifest(out: Path, man: dict, parts: dict):
    """manifest.json with the entries of `parts`; the journal emptied."""
    m = dict(man, parts=dict(sorted(parts.items())))
    write_atomic(out / "manifest.json", json.dumps(m, indent=1), "--out", follow=False)
    try:
        (out / _JOURNAL).unlink()
    except FileNotFoundError:
        pass
    except OSError as e:
        raise cannot_write(out / _JOURNAL, e, "--out") from None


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
